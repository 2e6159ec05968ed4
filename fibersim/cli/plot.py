"""`fibersim plot TABLE --out DIR`: charts from a sweep table (docs/SWEEPS.md);
`fibersim plot RUN.h5 --strip --out FILE.png`: the paper's snapshot strip of a trajectory."""

from __future__ import annotations

import argparse
import csv
import os

from fibersim.io.atomic import save_figure
from fibersim.io.outpath import check_output_dir, check_output_file
from fibersim.studies.plot import plot_table


def check_csv_table(path: str | os.PathLike) -> None:
    """Refuse a CSV table whose rows do not match its header (a truncated or damaged
    file) with the line and what is wrong (``ValueError``: exit 2), before any chart."""
    shown = os.fspath(path)
    if not shown.lower().endswith(".csv") or not os.path.isfile(shown):
        return  # other tables, and a missing one, are refused by read_table
    try:
        with open(shown, newline="") as f:
            reader = csv.reader(f)
            header = next(reader, None)
            if not header:
                raise ValueError(f"table {shown!r} is empty (no header line)")
            for row in reader:
                if row and len(row) != len(header):
                    raise ValueError(
                        f"table {shown!r}, line {reader.line_num}: {len(row)} fields, the "
                        f"header has {len(header)} (a truncated or damaged table)"
                    )
    except (UnicodeDecodeError, csv.Error) as exc:
        raise ValueError(f"could not read table {shown!r}: {exc}") from None


def strip_of_trajectory(path: str, out: str) -> dict[str, object]:
    """Draw the snapshot strip of the last completed half period of the H5MD trajectory
    ``path`` into ``out`` (PNG); returns what it shows (the period's class and measures).

    The same drawing as the app's live strip (``fibersim.studies.strip.draw_strip``) on the
    same periods (``fibersim.science.periods``). ``ValueError`` (exit 2) for a trajectory
    without a completed period.
    """
    from fibersim.io.h5md import read_trajectory
    from fibersim.science.periods import describe_measures, periods_of_trajectory, strip_frames
    from fibersim.studies.strip import draw_strip

    traj = read_trajectory(path)
    times = traj["position"]["time"]
    tracker = periods_of_trajectory(times, traj["position"]["value"])
    if not tracker.periods or tracker.last_half is None:
        raise ValueError(
            f"{path}: no completed period to draw (the fiber flipped {tracker.crossings} "
            "times; a period is two flips after the first XZ crossing): run longer"
        )
    last = tracker.periods[-1]
    t0, t1 = float(tracker.last_half[0][0]), float(tracker.last_half[0][-1])
    title = (
        f"{os.path.basename(path)}: last half period t = {t0:.1f} to {t1:.1f}\nperiod "
        f"{last.index}: {last.label} ({describe_measures(last.measures)})"
    )
    save_figure(draw_strip(strip_frames(tracker.last_half), title), out, dpi=100)
    return {"label": last.label, "period": last.index, **last.measures}


def cmd_plot(args: argparse.Namespace) -> int:
    if args.strip:
        # before the work: the file (exit 2 naming --out, never the trajectory itself)
        check_output_file(args.out, "--out", suffixes=(".png",), inputs=(args.table,))
        strip_of_trajectory(args.table, args.out)
        print(args.out)
        return 0
    # before the work: the folder (exit 2 naming --out), then the table
    check_output_dir(args.out, "--out", inputs=(args.table,))
    check_csv_table(args.table)
    for path in plot_table(args.table, args.out, args.column, args.x, args.y, args.facet):
        print(path)
    return 0


def add_parser(subparsers) -> None:
    """Register ``fibersim plot TABLE --out DIR``."""
    p = subparsers.add_parser(
        "plot",
        help="charts from a sweep table",
        description="Draw coloured grids (like the paper's Table II) "
        "and rock-angle traces from a sweep table; with --strip, the paper's snapshot "
        "strip (YZ, XZ, XY) of a trajectory's last completed half period.",
    )
    p.add_argument(
        "table", help="results.parquet or results.csv of a sweep (with --strip: a RUN.h5)"
    )
    p.add_argument(
        "--out", required=True, help="folder for the PNG files (with --strip: a .png file)"
    )
    p.add_argument(
        "--strip",
        action="store_true",
        help="draw the snapshot strip of the H5MD trajectory TABLE into the file --out",
    )
    p.add_argument(
        "--column",
        action="append",
        default=None,
        help="summary column to grid (repeatable; default: drift, rates, period)",
    )
    p.add_argument("--x", default=None, help="parameter across (bending_stiffness)")
    p.add_argument("--y", default=None, help="parameter down (orbit_constant)")
    p.add_argument("--facet", default=None, help="one panel per value (flow)")
    p.set_defaults(func=cmd_plot)

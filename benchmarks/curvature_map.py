"""The class map of a slightly curved fiber: class of motion against k_b* and the intrinsic
curvature (docs/VALIDATION.md "Imperfect fibers").

    PYTHONPATH=. python benchmarks/curvature_map.py [--out DIR] [--periods P] [--quick]
        [--jobs J]

Standard fiber (N = 15, kappas 0.1, k_t/k_b = 2/3, F0 = 1), simple shear, started straight
in the XZ plane on orbit C0 (the simulate defaults: equivalent C0 mapping, projection twist,
rtol 1e-5), curvature 0, 0.05, 0.1, 0.2, 0.5, 1 degrees per joint at azimuth 0 (bent towards
+Y, in the plane of the fiber and the flow gradient) and 90 (normal to it), at C0 = inf and
at the Table III orbits 0.5, 0.2, 0.1. Each cell: the class of every full period; the table
shows the most frequent class of the last three periods (ties: the later one), with the
number of 3B periods among all. Prints the tables and writes ``curvature_map.csv`` and
``curvature_map.md`` (the tables, which docs/VALIDATION.md quotes) into ``--out``.
"""

from __future__ import annotations

import argparse
import csv
import io
import math
import os
import sys
from collections import Counter
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from fibersim.io.atomic import write_text
from fibersim.params import FiberParams, ModelParams
from fibersim.simulate import RunConfig, run
from fibersim.studies.cases import period_labels

STIFFNESSES = (10.0, 20.0, 30.0, 50.0, 70.0, 100.0, 200.0)
CURVATURES_DEG = (0.0, 0.05, 0.1, 0.2, 0.5, 1.0)
AZIMUTHS_DEG = (0.0, 90.0)
ORBITS = (math.inf, 0.5, 0.2, 0.1)


def one(cell: tuple[float, float, float, float, float]) -> dict:
    c0, az, deg, kb, periods = cell
    fiber = FiberParams(
        bending_stiffness=kb,
        intrinsic_curvature=math.radians(deg),
        curvature_azimuth=math.radians(az),
    )
    # the tolerances this map was made with (RunConfig's defaults before 0.3)
    res = run(
        RunConfig(
            model=ModelParams(fiber=fiber), orbit_constant=c0, periods=periods, rtol=1e-6, atol=1e-8
        )
    )
    labels = period_labels(res) if res.status == "ok" else []
    last3 = [x for x in labels[-3:] if x is not None]
    late = None
    if last3:
        counts = Counter(last3)
        late = next(x for x in reversed(last3) if counts[x] == max(counts.values()))
    rock = np.degrees(res.orbit.rock_angles)
    return {
        "orbit_constant": c0,
        "azimuth_deg": az,
        "curvature_deg": deg,
        "bending_stiffness": kb,
        "status": res.status,
        "late_class": late,
        "labels": " ".join(str(x) for x in labels),
        "u_turn_periods": labels.count("3B"),
        "periods": len(labels),
        "rock_angle_last_deg": float(rock[-1]) if rock.size else None,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="curvature-map", help="output folder (curvature-map)")
    p.add_argument("--periods", type=float, default=8.0, help="rigid periods per run (8)")
    p.add_argument(
        "--quick",
        action="store_true",
        help="C0 = inf and 0.5, azimuth 0 at 0.5, k_b* 20, 50, 100, 5 periods",
    )
    p.add_argument("--jobs", type=int, default=1, help="processes (1)")
    p.add_argument(
        "--stiffnesses",
        type=float,
        nargs="+",
        default=None,
        help=f"k_b* values ({' '.join(f'{k:g}' for k in STIFFNESSES)})",
    )
    p.add_argument(
        "--azimuths",
        type=float,
        nargs="+",
        default=None,
        help="curvature azimuths [deg] at every orbit (default: 0, and 90 at C0 = inf)",
    )
    p.add_argument(
        "--orbits", type=float, nargs="+", default=None, help="orbit constants (inf 0.5 0.2 0.1)"
    )
    args = p.parse_args(argv)
    if os.path.exists(args.out) and not os.path.isdir(args.out):
        p.error(f"--out {args.out!r} exists and is not a folder")
    os.makedirs(args.out, exist_ok=True)
    cells = []
    stiff = tuple(args.stiffnesses or ((20.0, 50.0, 100.0) if args.quick else STIFFNESSES))
    periods = 5.0 if args.quick else args.periods
    for c0 in tuple(args.orbits or ((math.inf, 0.5) if args.quick else ORBITS)):
        for az in tuple(args.azimuths or AZIMUTHS_DEG):
            if az and args.azimuths is None and (args.quick or not math.isinf(c0)):
                continue  # by default azimuth 90 at C0 = inf only (the full grid)
            for deg in CURVATURES_DEG:
                if az and deg == 0.0:
                    continue  # no direction without a curvature
                for kb in stiff:
                    cells.append((c0, az, deg, kb, periods))
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        rows = list(pool.map(one, cells))
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    write_text(os.path.join(args.out, "curvature_map.csv"), buf.getvalue())
    by = {
        (r["orbit_constant"], r["azimuth_deg"], r["curvature_deg"], r["bending_stiffness"]): r
        for r in rows
    }
    lines = ["# Class map of a slightly curved fiber (benchmarks/curvature_map.py)"]
    for c0, az in sorted(
        {(r["orbit_constant"], r["azimuth_deg"]) for r in rows}, key=lambda t: (-t[0], t[1])
    ):
        degs = sorted({k[2] for k in by if k[0] == c0 and k[1] == az})
        lines += ["", f"## C0 = {c0:g}, azimuth {az:g} deg: late class (3B periods / periods)", ""]
        lines.append("| k_b* \\ deg/joint | " + " | ".join(f"{d:g}" for d in degs) + " |")
        lines.append("|---" * (len(degs) + 1) + "|")
        for kb in stiff:
            cells_txt = []
            for d in degs:
                r = by[c0, az, d, kb]
                cells_txt.append(
                    f"{r['late_class'] or 'undecided'} ({r['u_turn_periods']}/{r['periods']})"
                )
            lines.append(f"| {kb:g} | " + " | ".join(cells_txt) + " |")
    text = "\n".join(lines) + "\n"
    print(text)
    write_text(os.path.join(args.out, "curvature_map.md"), text)
    print(f"wrote curvature_map.csv and .md to {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

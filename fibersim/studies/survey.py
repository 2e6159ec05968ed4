"""The classifier survey: classes and drift of the standard fiber over a grid (docs/CLASSIFY.md).

``python -m fibersim.studies.survey [periods] [--out DIR]`` prints one line per run; with
``--out`` it also writes ``survey.md`` (the class table and the drift of each orbit constant,
the text docs/CLASSIFY.md quotes) and ``survey.csv`` (every run's numbers) into DIR.
"""

from __future__ import annotations

import argparse
import math
import os
import time
from typing import Any

from fibersim.io.atomic import write_text
from fibersim.params import FiberParams, ModelParams
from fibersim.science.classify import classify_run
from fibersim.science.drift import drift_of_run
from fibersim.simulate import RunConfig, run
from fibersim.studies.reproduce.output import (
    check_out_dir,
    markdown_table,
    tolerance,
    write_rounded_csv,
)

ORBIT_CONSTANTS = (math.inf, 0.5, 0.2, 0.1, 0.05)
"""The survey's orbit constants ``C0``."""
STIFFNESSES = (10.0, 20.0, 30.0, 50.0, 70.0, 100.0, 200.0)
"""The survey's bending stiffnesses ``k_b*``."""
RTOL, ATOL, SAVE_EVERY = 1e-4, 1e-8, 0.5
"""The survey's tolerances and frame interval (strain units)."""
FEATURES = (
    "max_bend_deg",
    "max_end_turn_deg",
    "bend_vertical_fraction",
    "max_tilt_deg",
    "persistent_fraction",
    "half_travel_span",
    "symmetric_fraction",
    "max_shortening",
)
"""The classifier's features printed and written per run."""
EXTREMES = ("symmetric_fraction", "half_travel_span")
"""Features whose largest value over the runs ``survey.md`` states (docs/CLASSIFY.md: the
curvature profile of a straight start stays odd, and no bend travels in from an end)."""


def survey(
    orbit_constants: tuple[float, ...] = ORBIT_CONSTANTS,
    stiffnesses: tuple[float, ...] = STIFFNESSES,
    periods: float = 10.0,
) -> list[dict[str, Any]]:
    """Classify and decide the drift of standard-fiber runs in simple shear (docs/CLASSIFY.md).

    Each run: ``RunConfig(model=ModelParams(fiber=FiberParams(bending_stiffness=k)),
    orbit_constant=C0, periods=periods, rtol=1e-4, atol=1e-8, save_every=0.5)`` (method
    ``auto``; each row names the method it chose); about 0.5-2 s each.
    """
    rows = []
    for c0 in orbit_constants:
        for kb in stiffnesses:
            cfg = RunConfig(
                model=ModelParams(fiber=FiberParams(bending_stiffness=kb)),
                orbit_constant=c0,
                periods=periods,
                rtol=RTOL,
                atol=ATOL,
                save_every=SAVE_EVERY,
            )
            res = run(cfg)
            row: dict[str, Any] = {
                "C0": c0,
                "k_b": kb,
                "status": res.status,
                "method": res.method,
                "wall_time_s": res.wall_time,
            }
            if res.status == "ok":
                c, d = classify_run(res), drift_of_run(res)
                row.update(
                    label=c.label,
                    confidence=c.confidence,
                    drift=d.direction,
                    drift_rate_deg_per_period=d.rate_deg_per_period,
                    **{k: v for k, v in c.features.items() if k != "reason"},
                )
            rows.append(row)
    return rows


def _kb(x: float) -> str:
    return f"{x:g}"


def survey_markdown(rows: list[dict[str, Any]], periods: float) -> str:
    """``survey.md``: the class of each run (confidence below 1 in parentheses) and the drift
    of each orbit constant (direction and rate, deg of lambda_xz per period)."""
    c0s = list(dict.fromkeys(r["C0"] for r in rows))
    kbs = list(dict.fromkeys(r["k_b"] for r in rows))
    cell = {(r["C0"], r["k_b"]): r for r in rows}

    def label(r: dict[str, Any]) -> str:
        if r["status"] != "ok":
            return r["status"]
        # an undecided run (None) has confidence 0 by definition: no number to show
        conf = f" ({r['confidence']:.2f})" if r["label"] is not None and r["confidence"] < 1 else ""
        return f"{r['label']}{conf}"

    table = markdown_table(
        ["C0 \\ k_b*", *map(_kb, kbs)],
        [[f"{c0:g}", *(label(cell[c0, kb]) for kb in kbs)] for c0 in c0s],
    )
    drift = []
    for c0 in c0s:
        parts = []
        for direction in ("larger", "smaller", "intermediate", "none"):
            hits = [cell[c0, kb] for kb in kbs if cell[c0, kb].get("drift") == direction]
            if not hits:
                continue
            rates = ", ".join(f"{r['drift_rate_deg_per_period']:+.2f}" for r in hits)
            parts.append(f"{direction} for k_b* {', '.join(_kb(r['k_b']) for r in hits)} ({rates})")
        drift.append(f"- C0 = {c0:g}: " + "; ".join(parts))
    largest = []
    for k in EXTREMES:
        values = [r[k] for r in rows if isinstance(r.get(k), float)]
        largest.append(f"- largest {k}: {max(values):.3f}" if values else f"- largest {k}: none")
    methods = sorted({r["method"] for r in rows})
    wall = sum(r["wall_time_s"] for r in rows)
    return (
        f"# Classifier survey ({periods:g} periods)\n\n"
        f"Standard fiber, simple shear, rtol {tolerance(RTOL)}, atol {tolerance(ATOL)}, "
        f"frames every {SAVE_EVERY:g}; method auto ({', '.join(methods)}); {len(rows)} runs. "
        "The class of the last period (confidence below 1 in parentheses):\n\n"
        f"{table}\n"
        f"Wall time of the runs: {wall:.1f} s.\n\n"
        "## Drift\n\nDirection for each k_b* and rate [deg of lambda_xz per period]:\n\n"
        + "\n".join(drift)
        + "\n\n## Largest over the runs\n\n"
        + "\n".join(largest)
        + "\n"
    )


def write_survey(rows: list[dict[str, Any]], periods: float, out_dir: str) -> None:
    """Write ``survey.md`` and ``survey.csv`` (wall times in ``wall_time_s``) into ``out_dir``."""
    out_dir = check_out_dir(out_dir)
    write_text(os.path.join(out_dir, "survey.md"), survey_markdown(rows, periods))
    header = ["C0", "k_b", "status", "method", "label", "confidence", "drift"]
    header += ["drift_rate_deg_per_period", *FEATURES, "wall_time_s"]
    write_rounded_csv(
        os.path.join(out_dir, "survey.csv"),
        header,
        [[r.get(k, "") for k in header] for r in rows],
    )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m fibersim.studies.survey", description=__doc__)
    p.add_argument("periods", nargs="?", type=float, default=10.0, help="periods per run (10)")
    p.add_argument("--out", help="also write survey.md and survey.csv into this folder")
    args = p.parse_args(argv)
    if not (math.isfinite(args.periods) and 3 <= args.periods <= 1000):
        p.error(f"periods must be in [3, 1000], got {args.periods:g}")
    start = time.perf_counter()
    rows = survey(periods=args.periods)
    for r in rows:
        print(
            f"C0={r['C0']} k_b={r['k_b']:g} "
            + " ".join(
                f"{k}={r[k]:.3g}" if isinstance(r.get(k), float) else f"{k}={r.get(k)}"
                for k in ("label", "confidence", "drift", "drift_rate_deg_per_period", *FEATURES)
            ),
            flush=True,
        )
    if args.out:
        write_survey(rows, args.periods, args.out)
        print(
            f"wrote survey.md and survey.csv to {args.out} in {time.perf_counter() - start:.1f} s"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

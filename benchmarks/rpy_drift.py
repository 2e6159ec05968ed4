"""Orbit drift of a nearly rigid fiber with and without RPY interactions (docs/VALIDATION.md).

    .venv/bin/python benchmarks/rpy_drift.py        # ~3 min (the dopri5 run: 2 of them)
    .venv/bin/python benchmarks/rpy_drift.py --out docs/reproduce   # also rpy-drift.md

The standard fiber (N = 15) started straight in the XZ plane on C0 = 0.1 (nominal mapping,
the Table II/III reading), 4.2 rigid periods in simple shear, at k_b* = 200, 2000, 20000:
the rock angle lambda_xz at every XZ crossing and its mean rate [deg per period]. With
``rpy`` the k_b* = 200 run is repeated with dopri5 at a tight tolerance, so that the drift
is seen not to come from the stiff integrator. ``--out DIR`` also writes the table to
``DIR/rpy-drift.md`` (docs/VALIDATION.md quotes it).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

# this checkout's fibersim (not an installed one)
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from fibersim.io.atomic import write_text  # noqa: E402
from fibersim.params import FiberParams, ModelParams  # noqa: E402
from fibersim.simulate import RunConfig, run  # noqa: E402
from fibersim.studies.reproduce.output import check_out_dir  # noqa: E402

CASES = (
    ("free-draining", 200.0, "seulex3", 1e-6),
    ("free-draining", 2e3, "seulex3", 1e-6),
    ("free-draining", 2e4, "seulex3", 1e-7),
    ("rpy", 200.0, "seulex3", 1e-6),
    ("rpy", 200.0, "dopri5", 1e-8),
    ("rpy", 2e3, "seulex3", 1e-6),
    ("rpy", 2e4, "seulex3", 1e-7),
)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", help="also write rpy-drift.md into this folder")
    args = p.parse_args(argv)
    lines = [
        "# Orbit drift of the nearly rigid standard fiber (benchmarks/rpy_drift.py)",
        "",
        "C0 = 0.1 (nominal mapping), 4.2 rigid periods, simple shear, atol = rtol/100",
        "",
        "| hydrodynamics | k_b* | method, rtol | lambda_xz first, last (deg) | "
        "drift (deg per period) |",
        "|---|---|---|---|---|",
    ]
    print("\n".join(lines), flush=True)
    for hydro, kb, method, rtol in CASES:
        res = run(
            RunConfig(
                model=ModelParams(fiber=FiberParams(bending_stiffness=kb), hydrodynamics=hydro),
                orbit_constant=0.1,
                c0_mapping="nominal",
                periods=4.2,
                method=method,
                rtol=rtol,
                atol=rtol * 1e-2,
            )
        )
        rock = np.degrees(res.orbit.rock_angles)
        rate = (rock[-1] - rock[0]) / ((rock.size - 1) / 2)  # two crossings per period
        lines.append(
            f"| {hydro} | {kb:g} | {method}, {rtol:g} | {rock[0]:.3f}, {rock[-1]:.3f} | "
            f"{rate:+.4f} |"
        )
        print(lines[-1], flush=True)
    if args.out:
        write_text(os.path.join(check_out_dir(args.out), "rpy-drift.md"), "\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

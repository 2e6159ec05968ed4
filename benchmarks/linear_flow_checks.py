"""The checks behind docs/VALIDATION.md "General linear flows" (a few seconds).

    .venv/bin/python benchmarks/linear_flow_checks.py                       # print only
    .venv/bin/python benchmarks/linear_flow_checks.py --out docs/reproduce  # also the .md

1. Alignment: a stiff chain (k_b* = 1e4) started in a plane through X turns towards the
   stretching axis X; the rate fitted to ``log tan(phi)`` against time, divided by Jeffery's
   ``2 lambda`` (planar) or ``3/2 lambda`` (uniaxial) with ``lambda`` of the closed-form
   equivalent aspect ratio, and the largest angle error against the closed form.
2. Simple shear given as ``linear`` with G12 = 1 against ``--flow shear`` (N = 10,
   k_b* = 50, C0 = 0.8, strain 120): the largest differences of the periods, the rods and the
   positions less the ``H/2 t`` offset.

``--out DIR`` writes both to ``DIR/linear-flow-checks.md`` (docs/VALIDATION.md quotes it;
``make check-docs`` reruns it and compares).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

import numpy as np

# this checkout's fibersim (not an installed one)
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from fibersim.io.atomic import write_text  # noqa: E402
from fibersim.model import initial  # noqa: E402
from fibersim.params import FiberParams, FlowParams, ModelParams  # noqa: E402
from fibersim.science.orbits import end_to_end  # noqa: E402
from fibersim.simulate import RunConfig, run  # noqa: E402
from fibersim.studies.reproduce.output import check_out_dir  # noqa: E402

FACTORS = {"planar-extension": 2.0, "uniaxial-extension": 1.5}


def alignment() -> list[str]:
    """The alignment table's Markdown lines."""
    lines = [
        "| flow | N | `B` | fitted / Jeffery - 1 | max angle error |",
        "|---|---|---|---|---|",
    ]
    for kind, factor in FACTORS.items():
        for beads in (5, 10, 15):
            fib = FiberParams(beads=beads, bending_stiffness=1e4)
            theta0 = 90.0 if kind == "planar-extension" else 50.0
            cfg = RunConfig(
                model=ModelParams(fiber=fib, flow=FlowParams(kind=kind)),
                initial="angles",
                theta0=math.radians(theta0),
                phi0=math.radians(20.0),
                time=2.0,
                save_every=0.05,
                rtol=1e-9,
                atol=1e-11,
            )
            res = run(cfg).raise_for_status()
            p = end_to_end(res.positions)
            phi = np.arctan2(np.hypot(p[:, 1], p[:, 2]), p[:, 0])
            r = initial.rigid_equivalent_aspect_ratio(fib)
            lam = (r * r - 1) / (r * r + 1)
            fitted = -np.polyfit(res.times, np.log(np.tan(phi)), 1)[0] / factor
            closed = np.arctan(math.tan(phi[0]) * np.exp(-factor * lam * res.times))
            lines.append(
                f"| {kind.removesuffix('-extension')} | {beads} | {lam:.5f} | "
                f"{fitted / lam - 1:+.2e} | {np.max(np.abs(phi - closed)):.1e} |"
            )
    return lines


def shear_as_linear() -> str:
    """The line comparing ``linear`` with G12 = 1 against ``--flow shear``."""
    fib = FiberParams(beads=10, bending_stiffness=50.0)
    kw = {
        "initial": "orbit",
        "orbit_constant": 0.8,
        "time": 120.0,
        "save_every": 0.5,
        "rtol": 1e-8,
        "atol": 1e-10,
    }
    shear = run(RunConfig(model=ModelParams(fiber=fib, flow=FlowParams()), **kw))
    flow = FlowParams(kind="linear", velocity_gradient=[0, 1, 0, 0, 0, 0, 0, 0, 0])
    lin = run(RunConfig(model=ModelParams(fiber=fib, flow=flow), **kw))
    offset = np.zeros_like(lin.positions)
    offset[:, :, 0] = 0.5 * flow.channel_height * lin.times[:, None]
    return (
        f"shear as linear: periods {np.round(shear.orbit.periods, 4).tolist()}, largest "
        f"differences: periods {np.max(np.abs(lin.orbit.periods - shear.orbit.periods)):.1e},"
        f" rods {np.max(np.abs(lin.directors - shear.directors)):.1e}, positions less "
        f"H/2 t {np.max(np.abs(lin.positions + offset - shear.positions)):.1e}"
    )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", help="also write linear-flow-checks.md into this folder")
    args = p.parse_args(argv)
    text = (
        "# Linear flows: the checks against closed forms (benchmarks/linear_flow_checks.py)\n\n"
        "Alignment with the stretching axis (k_b* = 1e4, strain 2, rtol 1e-9, atol 1e-11): the\n"
        "rate fitted to log tan phi(t) against Jeffery's, the largest angle error [rad]\n\n"
        + "\n".join(alignment())
        + "\n\nSimple shear as a velocity gradient (N = 10, k_b* = 50, C0 = 0.8, strain 120, "
        "rtol 1e-8)\n\n" + shear_as_linear() + "\n"
    )
    print(text, end="")
    if args.out:
        write_text(os.path.join(check_out_dir(args.out), "linear-flow-checks.md"), text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

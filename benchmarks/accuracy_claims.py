"""The integration-accuracy numbers of docs/VALIDATION.md ("Fig. 4", "Table I"), as run.

    .venv/bin/python benchmarks/accuracy_claims.py                         # print (~10 s)
    .venv/bin/python benchmarks/accuracy_claims.py --out docs/reproduce    # also accuracy-claims.md

The standard fiber (``ModelParams()`` defaults: N = 15, kappas 0.1, k_b* = 2500), the
reproductions' integrator (``--method seulex3 --atol R/100``, as ``fibersim.studies.reproduce``
runs its rigid results), the same runs as the documented commands:

1. ``fibersim simulate --periods 3.2 --method seulex3 --rtol R --atol R/100 --json``, R = 1e-4
   and 1e-5: the relative error of the mean full period after the first against the
   closed-form rigid chain (``initial.rigid_period``).
2. ``fibersim simulate --orbit-constant 0.05 --periods 3.05 --method seulex3 --rtol R
   --atol R/100 --json``, R = 1e-5 and 1e-7: the mean difference of successive
   ``rock_angles_deg`` (the drift of ``lambda_xz`` per half period, degrees).
3. Jeffery's spheroid of the chain's aspect ratio: its period ``2 pi (a_r + 1/a_r)`` and how much
   longer it is than the rigid chain's (closed forms).

``make check-docs`` reruns this and compares it with the committed file; the docs quote it
through ``<!-- value: reproduce/accuracy-claims.md :: ... -->`` markers (tools/docgen.py).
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
from fibersim.params import ModelParams  # noqa: E402
from fibersim.simulate import RunConfig, run  # noqa: E402
from fibersim.studies.reproduce.output import check_out_dir, tolerance  # noqa: E402

PERIOD_RTOLS = (1e-4, 1e-5)
DRIFT_RTOLS = (1e-5, 1e-7)


def period_error(rtol: float) -> float:
    """|mean full period after the first / closed-form rigid period - 1| of a 3.2-period run."""
    res = run(RunConfig(periods=3.2, method="seulex3", rtol=rtol, atol=rtol / 100))
    periods = np.asarray(res.orbit.periods)
    exact = initial.rigid_period(res.config.model.fiber)
    return abs(float(np.mean(periods[1:])) / exact - 1.0)


def drift_per_half_period(rtol: float) -> float:
    """Mean change of ``rock_angles_deg`` between successive crossings [deg], C0 = 0.05."""
    res = run(
        RunConfig(orbit_constant=0.05, periods=3.05, method="seulex3", rtol=rtol, atol=rtol / 100)
    )
    return float(np.mean(np.diff(res.summary()["rock_angles_deg"])))


def claims() -> list[str]:
    """The lines of ``accuracy-claims.md`` (each ``- name: value``)."""
    fiber = ModelParams().fiber
    lines = [f"- period error, rtol {tolerance(r)}: {period_error(r):.2e}" for r in PERIOD_RTOLS]
    lines += [
        f"- drift per half period at C0 = 0.05, rtol {tolerance(r)}: "
        f"{drift_per_half_period(r):+.6f}"
        for r in DRIFT_RTOLS
    ]
    a_r = fiber.aspect_ratio
    spheroid = 2 * math.pi * (a_r + 1 / a_r)
    chain = initial.rigid_period(fiber)
    lines += [
        f"- aspect ratio a_r: {a_r:.4f}",
        f"- Jeffery spheroid period at a_r: {spheroid:.4f}",
        f"- rigid chain period (closed form): {chain:.4f}",
        f"- spheroid longer than the chain by (%): {100 * (spheroid / chain - 1):.2f}",
    ]
    return lines


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", help="also write accuracy-claims.md into this folder")
    args = p.parse_args(argv)
    text = (
        "# Integration accuracy of the standard fiber (benchmarks/accuracy_claims.py)\n\n"
        "seulex3, atol = rtol/100; period errors relative to the closed-form rigid chain.\n\n"
        + "\n".join(claims())
        + "\n"
    )
    print(text, end="")
    if args.out:
        write_text(os.path.join(check_out_dir(args.out), "accuracy-claims.md"), text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Where the time of an RPY stiff step goes, against N (docs/INTEGRATORS.md, "RPY").

    nice -n 10 env PYTHONPATH=. .venv/bin/python benchmarks/rpy_scaling.py \
        [--beads 5,10,15,30,60,100,200] [--chart rpy_scaling.png]

For each N, a bent standard fiber (k_b* = 2500) with RPY interactions; CPU time per call
of each compiled part alone, inside a compiled loop (median of 7): the O(N^2) assembly (the
dense grand mobility ``M``, the constraint products ``P = M G^T``, ``A = G P``), the O(N^3)
factorisations (the joint-force solve of one right-hand side; the state's terms, with
``Y = A^-1 P_r^T``, and the inverse of ``I - h gamma C K`` of one step), one right-hand side,
and one whole Rosenbrock step (stages and error filter: 5 right-hand sides, one factor).
Prints a Markdown table and, with ``--chart``, writes a log-log chart with N^2 and N^3
guides.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from numba import njit

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from fibersim.integrators.rosenbrock import ROS34PW2  # noqa: E402
from fibersim.model import _laws  # noqa: E402  (a benchmark may look inside)
from fibersim.model import _rpy as rpy_step  # noqa: E402
from fibersim.model import _stiff as stiff_step  # noqa: E402
from fibersim.model.fiber import FiberModel  # noqa: E402
from fibersim.model.initial import arc  # noqa: E402
from fibersim.params import FiberParams, ModelParams  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from profile_step import per_call  # noqa: E402  (the same timer)


@njit
def _loop_assembly(y, k, n):
    s = 0.0
    for _ in range(n):
        q = _laws.normalized_quats(y, k.n_beads)
        e, _u = _laws.axes(q)
        pos = _laws.positions(y, e, k.ball_arm, k.socket_arm)
        mob = rpy_step.grand_mobility(pos)
        p, a = rpy_step._constraint_products(mob, e, k.ball_arm, k.socket_arm)
        s += a[0, 0]
    return s


@njit
def _loop_solve(a, b, n):
    s = 0.0
    for _ in range(n):
        s += np.linalg.solve(a, b)[0]
    return s


@njit
def _loop_rhs(y, k, n):
    s = 0.0
    for _ in range(n):
        s += rpy_step.rhs(y, k)[0]
    return s


@njit
def _loop_terms(y, k, n):
    s = 0.0
    for _ in range(n):
        s += rpy_step._configuration_terms(y, k)[6][0, 0]
    return s


@njit
def _loop_factor(y, k, stiff, n):
    s = 0.0
    for _ in range(n):
        s += rpy_step.dense_w_factor(y, k, stiff, 0.01)[1][0, 0]
    return s


@njit
def _loop_step(y, k, stiff, n, gamma, a, c, w, e, rate):
    s = 0.0
    for _ in range(n):
        s += stiff_step.rosenbrock_stages(y, k, stiff, 0.01, gamma, a, c, w, e, rate, True)[0][0]
    return s


PARTS = (
    "assembly M, P, A (N^2)",
    "joint solve A (N^3)",
    "rhs",
    "state terms (N^3)",
    "step factor (N^3)",
    "whole step",
)


def measure(beads: int) -> dict[str, float]:
    """us per call of each part at ``beads``."""
    fiber = FiberParams(beads=beads, bending_stiffness=2500.0)
    model = FiberModel(ModelParams(fiber=fiber, hydrodynamics="rpy"))
    y, k = arc(fiber, 0.3, 0.0), model._kargs
    stiff = model.elastic_stiffness(y)
    rate = model.rhs(0.0, y)
    nm = 3 * (beads - 1)
    rng = np.random.default_rng(0)
    g = rng.standard_normal((nm, nm))
    a, b = g @ g.T + nm * np.eye(nm), rng.standard_normal(nm)
    reps = max(3, int(2e5 / beads**2))
    tab = ROS34PW2
    funcs = (
        lambda n: _loop_assembly(y, k, n),
        lambda n: _loop_solve(a, b, n),
        lambda n: _loop_rhs(y, k, n),
        lambda n: _loop_terms(y, k, n),
        lambda n: _loop_factor(y, k, stiff, n),
        lambda n: _loop_step(
            y,
            k,
            stiff,
            n,
            tab.gamma,
            tab.stage_a,
            tab.stage_c,
            tab.weights,
            tab.error_weights,
            rate,
        ),
    )
    return {name: per_call(f, reps, samples=7) * 1e6 for name, f in zip(PARTS, funcs)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--beads", default="5,10,15,30,60,100,200")
    parser.add_argument("--chart", type=Path, default=None)
    args = parser.parse_args()
    beads = [int(x) for x in args.beads.split(",")]
    print("| N | " + " | ".join(f"{p}, us" for p in PARTS) + " |")
    print("|---|" + "---|" * len(PARTS))
    rows = {}
    for n in beads:
        rows[n] = measure(n)
        print(f"| {n} | " + " | ".join(f"{rows[n][p]:.4g}" for p in PARTS) + " |", flush=True)
    if args.chart:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4.5))
        for p in PARTS:
            ax.loglog(beads, [rows[n][p] for n in beads], "o-", label=p)
        n0 = beads[-1]
        ref = rows[n0]["whole step"]
        xs = np.array(beads, float)
        ax.loglog(xs, ref * (xs / n0) ** 2, "k:", label="N^2")
        ax.loglog(xs, ref * (xs / n0) ** 3, "k--", label="N^3")
        ax.set_xlabel("beads N")
        ax.set_ylabel("CPU us per call")
        ax.set_title("RPY stiff step: parts against N")
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(args.chart, dpi=120)
        print(f"chart: {args.chart}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

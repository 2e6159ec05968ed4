"""Where the time of a stiff step goes (docs/INTEGRATORS.md, "Profile").

    .venv/bin/python benchmarks/profile_step.py                 # N = 15, k_b* = 2500
    .venv/bin/python benchmarks/profile_step.py --beads 100 --rtol 1e-4
    .venv/bin/python benchmarks/profile_step.py --out DIR       # also DIR/profile-step.md

For seulex3 and ros34pw2 on the stiff fiber: CPU time per accepted step of a whole
one-period run (``run()``, so everything a user pays), and the compiled parts timed alone
inside a compiled loop (no Python call overhead): one right-hand side, the elastic
Jacobian, seulex3's six implicit substeps, ros34pw2's stages. The rest is Python: the
adaptive loop, the calls into the kernels, the guards, the orbit observer and the frames.
CPU time (``time.process_time``), medians of 5, so that other jobs on the machine count less.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

from numba import njit

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from fibersim.integrators.rosenbrock import ROS34PW2  # noqa: E402
from fibersim.io.atomic import write_text  # noqa: E402
from fibersim.model import _kernels as kernels  # noqa: E402  (a benchmark may look inside)
from fibersim.model import _stiff as stiff_step  # noqa: E402
from fibersim.model.fiber import FiberModel  # noqa: E402
from fibersim.params import FiberParams, ModelParams  # noqa: E402
from fibersim.simulate import RunConfig, run  # noqa: E402
from fibersim.studies.reproduce.output import check_out_dir  # noqa: E402


@njit
def _loop_rhs(y, k, n):
    s = 0.0
    for _ in range(n):
        s += kernels.rhs(y, k)[0]
    return s


@njit
def _loop_stiffness(y, k, n):
    s = 0.0
    for _ in range(n):
        s += stiff_step.elastic_stiffness(y, k)[0, 0, 0, 0]
    return s


@njit
def _loop_fd_stiffness(y, k, n):
    s = 0.0
    for _ in range(n):
        s += stiff_step.finite_difference_stiffness(y, k)[0, 0, 0, 0]
    return s


@njit
def _loop_column(y, k, stiff, n):
    s = 0.0
    for _ in range(n):
        s += stiff_step.implicit_euler_column(y, k, stiff, 0.1, 3)[0, 0]
    return s


@njit
def _loop_stages(y, k, stiff, n, gamma, a, c, w, e, rate):
    s = 0.0
    for _ in range(n):
        s += stiff_step.rosenbrock_stages(y, k, stiff, 0.1, gamma, a, c, w, e, rate, False)[0][0]
    return s


def per_call(func, reps: int, samples: int = 5) -> float:
    """Median CPU seconds per call of ``func(reps)`` (``reps`` calls) over ``samples`` batches,
    after one warm-up call (also benchmarks/rpy_scaling.py)."""
    func(1)
    times = []
    for _ in range(samples):
        t0 = time.process_time()
        func(reps)
        times.append((time.process_time() - t0) / reps)
    return statistics.median(times)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--beads", type=int, default=15)
    parser.add_argument("--rtol", type=float, default=1e-6, help="run tolerance (1e-6)")
    parser.add_argument("--out", help="also write profile-step.md into this folder")
    args = parser.parse_args()
    load = os.getloadavg()
    before = f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f}"
    fiber = FiberParams(beads=args.beads, bending_stiffness=2500.0)
    model = FiberModel(ModelParams(fiber=fiber))
    base = RunConfig(
        model=ModelParams(fiber=fiber), periods=1.0, rtol=args.rtol, atol=args.rtol * 1e-2
    )
    y, k = base.initial_state(), model._kargs
    stiff = model.elastic_stiffness(y)
    rate = model.rhs(0.0, y)
    reps = max(200, 60000 // args.beads)
    tab = ROS34PW2
    parts = {
        "rhs": per_call(lambda n: _loop_rhs(y, k, n), reps),
        "elastic Jacobian": per_call(lambda n: _loop_stiffness(y, k, n), reps // 4),
        "elastic Jacobian by forward differences": per_call(
            lambda n: _loop_fd_stiffness(y, k, n), reps // 4
        ),
        "seulex3: 6 implicit substeps": per_call(lambda n: _loop_column(y, k, stiff, n), reps // 8),
        "ros34pw2: 4 stages": per_call(
            lambda n: _loop_stages(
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
            reps // 8,
        ),
    }
    out = [f"N = {args.beads}, k_b* = 2500, one period at rtol {args.rtol:g} (CPU time)", ""]
    out += ["| compiled part, alone | us per call |", "|---|---|"]
    out += [f"| {name} | {sec * 1e6:.1f} |" for name, sec in parts.items()]
    out += [
        "",
        "| method | steps (+ rejected) | ms per period | us per attempt | of which "
        "compiled | of which Python |",
        "|---|---|---|---|---|---|",
    ]
    for method, compiled_name in (
        ("seulex3", "seulex3: 6 implicit substeps"),
        ("ros34pw2", "ros34pw2: 4 stages"),
    ):
        cfg = RunConfig(
            model=base.model, periods=1.0, method=method, rtol=args.rtol, atol=args.rtol * 1e-2
        )
        run(cfg)
        walls = []
        for _ in range(5):
            t0 = time.process_time()
            res = run(cfg)
            walls.append(time.process_time() - t0)
        total = statistics.median(walls)
        c = res.counters
        attempts = c["steps"] + c["nrejected"]
        compiled = attempts * parts[compiled_name] + c["njev"] * parts["elastic Jacobian"]
        out.append(
            f"| {method} | {c['steps']} (+{c['nrejected']}) | {total * 1e3:.1f} | "
            f"{total / attempts * 1e6:.0f} | {compiled / attempts * 1e6:.0f} | "
            f"{(total - compiled) / attempts * 1e6:.0f} |"
        )
    load = os.getloadavg()
    out += [
        "",
        f"machine: {os.cpu_count()} cores, load average {before} (before), "
        f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f} (after)",
    ]
    text = "\n".join(out) + "\n"
    print(text)
    if args.out:
        title = "# Where the time of a stiff step goes (benchmarks/profile_step.py)\n\n"
        write_text(os.path.join(check_out_dir(args.out), "profile-step.md"), title + text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

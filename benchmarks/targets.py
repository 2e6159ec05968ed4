"""The speed targets of issue 26 at the library's defaults, in one run (docs/INTEGRATORS.md).

    nice -n 10 env PYTHONPATH=. .venv/bin/python benchmarks/targets.py \\
        [--repeats 7] [--quick] [--out DIR]

Every run is ``RunConfig``'s default run (method auto, the declared default ``rtol``,
``atol = rtol / 100``) of the stiff standard fiber (k_b* = 2500, C0 = inf, started
straight in the XZ plane), frames at the default rate. CPU time (``time.process_time``),
medians of ``--repeats``:

- ms per period as a whole-run difference: ``run()`` of 11 periods less ``run()`` of 1,
  over 10 (start-up, compilation and the first period's transient cancel), with the period
  error, the largest relative difference of the periods after the first from those of a
  run at rtol 1e-8;
- the same at N = 100 (3 periods less 1, over 2) and with RPY interactions at N = 15 (5
  periods less 1, over 4);
- CPU per step against N (40 time units less 20, N = 25 ... 400), divided by N: flat if
  linear.

Prints a Markdown table with the targets and the load average (``os.getloadavg``), and
writes it to ``DIR/targets.md`` with ``--out DIR``.
``--quick``: 3 repeats and N up to 200.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from fibersim.io.atomic import write_text  # noqa: E402
from fibersim.parameters import DEFAULT_RTOL  # noqa: E402
from fibersim.params import FiberParams, ModelParams  # noqa: E402
from fibersim.simulate import RunConfig, run  # noqa: E402
from fibersim.studies.reproduce.output import check_out_dir  # noqa: E402


def _config(beads: int, periods: float, hydrodynamics: str = "free-draining", **kw) -> RunConfig:
    fiber = FiberParams(beads=beads, bending_stiffness=2500.0)
    model = ModelParams(fiber=fiber, hydrodynamics=hydrodynamics)
    return RunConfig(model=model, orbit_constant=math.inf, periods=periods, **kw)


def _cpu(cfg: RunConfig):
    t0 = time.process_time()
    res = run(cfg)
    return time.process_time() - t0, res


def per_period(
    beads: int, long: float, repeats: int, hydrodynamics: str = "free-draining"
) -> dict[str, float]:
    """CPU per period (whole-run difference), steps per period and the period error."""
    cfg_long = _config(beads, long, hydrodynamics)
    cfg_short = _config(beads, 1.0, hydrodynamics)
    run(cfg_short)  # compile and warm up
    diffs, res = [], None
    for _ in range(repeats):
        t_long, res = _cpu(cfg_long)
        t_short, _ = _cpu(cfg_short)
        diffs.append((t_long - t_short) / (long - 1.0))
    assert res is not None
    ref = run(_config(beads, long, hydrodynamics, rtol=1e-8, atol=1e-10))
    got, want = np.asarray(res.orbit.periods[1:]), np.asarray(ref.orbit.periods[1:])
    n = min(got.size, want.size)
    return {
        "s_per_period": statistics.median(diffs),
        "steps_per_period": res.counters["steps"] / long,
        "period_error": float(np.max(np.abs(got[:n] / want[:n] - 1))) if n else math.nan,
    }


def per_step(beads: int, repeats: int) -> float:
    """CPU us per accepted step (median): ``run()`` over 40 time units less 20, over the
    difference in steps (the run's fixed costs cancel)."""
    fiber = FiberParams(beads=beads, bending_stiffness=2500.0)
    model = ModelParams(fiber=fiber)
    cfgs = [RunConfig(model=model, orbit_constant=math.inf, time=t) for t in (20.0, 40.0)]
    run(cfgs[0])
    samples = []
    for _ in range(repeats):
        (t1, r1), (t2, r2) = _cpu(cfgs[0]), _cpu(cfgs[1])
        samples.append((t2 - t1) / (r2.counters["steps"] - r1.counters["steps"]))
    return statistics.median(samples) * 1e6


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--out", help="also write targets.md into this folder")
    args = parser.parse_args()
    repeats = 3 if args.quick else args.repeats
    load0 = os.getloadavg()
    out = [
        f"default rtol {DEFAULT_RTOL:g}, CPU time, medians of {repeats}; "
        f"machine: {os.cpu_count()} cores, load average at start {load0[0]:.1f}",
        "",
        "| case | ms per period | steps per period | period error | target |",
        "|---|---|---|---|---|",
    ]
    print("\n".join(out), flush=True)
    for label, beads, long, hydro, target in (
        ("stiff N = 15", 15, 11.0, "free-draining", "<= 12 ms at error <= 1e-4"),
        ("stiff N = 100", 100, 3.0, "free-draining", "<= 250 ms"),
        ("stiff N = 15, RPY", 15, 5.0, "rpy", "<= 25 ms"),
    ):
        m = per_period(beads, long, repeats if beads < 50 else max(3, repeats // 2), hydro)
        out.append(
            f"| {label} | {m['s_per_period'] * 1e3:.1f} | {m['steps_per_period']:.0f} | "
            f"{m['period_error']:.1e} | {target} |"
        )
        print(out[-1], flush=True)
    out += ["", "| N | us per step | us per step / N |", "|---|---|---|"]
    print("\n".join(out[-3:]), flush=True)
    for beads in (25, 50, 100, 200) if args.quick else (25, 50, 100, 200, 400):
        us = per_step(beads, repeats)
        out.append(f"| {beads} | {us:.0f} | {us / beads:.2f} |")
        print(out[-1], flush=True)
    out += ["", f"load average at the end {os.getloadavg()[0]:.1f}"]
    print(out[-1])
    if args.out:
        title = "# The speed targets at the default tolerance (benchmarks/targets.py)\n\n"
        path = os.path.join(check_out_dir(args.out), "targets.md")
        write_text(path, title + "\n".join(out) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""CPU cost of the stiff methods where the docs compare them (docs/INTEGRATORS.md, docs/APP.md).

    .venv/bin/python benchmarks/method_costs.py [--calibration] [--out DIR]

1. Near a hard wall (the default rough wall, N = 15, C0 = 1, one period, rtol 1e-6): seulex3,
   ros34pw2 and what auto picks; there every adaptive method runs the Python step loop.
3. The automatic choice's calibration grid (docs/INTEGRATORS.md, "Which method to choose"):
   k_b* = 5-50, C0 = 0.5, one period at rtol 1e-4, 1e-6, 1e-8, dopri5 against ros34pw2, and
   whether ``choose_method`` picks the cheaper one (``--calibration``; ~3 min).
2. The app's simulation alone (``app.sim.Simulation.advance_time`` over 300 time units, its
   display settings and frame saving, N = 15, C0 = inf) with its display method ros34pw2
   and with seulex3: time units per CPU second.
CPU time (``time.process_time``) after a warm-up run. Prints Markdown tables; ``--out DIR``
also writes them to ``DIR/method-costs.md``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import app.sim as app_sim  # noqa: E402
from app.presets import AppSettings  # noqa: E402
from fibersim import FiberParams, FlowParams, ModelParams, RunConfig, WallParams, run  # noqa: E402
from fibersim.io.atomic import write_text  # noqa: E402
from fibersim.studies.reproduce.output import check_out_dir  # noqa: E402

LINES: list[str] = []
"""Everything printed, for ``--out``."""


def _print(text: str, flush: bool = False) -> None:
    print(text, flush=flush)
    LINES.extend(text.split("\n"))


def near_wall() -> None:
    _print("| k_b* | method | picked | CPU s per period | steps | rejected |")
    _print("|---|---|---|---|---|---|")
    for kb in (50.0, 2500.0):
        for method in ("seulex3", "ros34pw2", "auto"):
            model = ModelParams(
                fiber=FiberParams(bending_stiffness=kb),
                wall=WallParams(enabled=True),
                flow=FlowParams(channel_height=50.0),
            )
            cfg = RunConfig(
                model=model, orbit_constant=1.0, periods=1.0, method=method, rtol=1e-6, atol=1e-8
            )
            run(cfg)
            t0 = time.process_time()
            res = run(cfg)
            cpu = time.process_time() - t0
            _print(
                f"| {kb:g} | {method} | {res.method} | {cpu:.3f} | {res.counters['steps']} | "
                f"{res.counters['nrejected']} |",
                flush=True,
            )


def app_throughput() -> None:
    _print("\n| display method | k_b* = 10 | k_b* = 100 | k_b* = 2500 |\n|---|---|---|---|")
    chosen = app_sim.display_method
    for method in ("ros34pw2", "seulex3"):
        app_sim.display_method = lambda s, m=method: (m, app_sim.DISPLAY_RTOL, app_sim.DISPLAY_ATOL)
        cells = []
        for kb in (10.0, 100.0, 2500.0):
            sim = app_sim.Simulation(AppSettings(bending_stiffness=kb, orbit_constant=math.inf))
            sim.advance_time(5.0)
            t0 = time.process_time()
            sim.advance_time(300.0)
            cells.append(f"{300.0 / (time.process_time() - t0):.0f}")
        _print(f"| {method} | " + " | ".join(cells) + " |", flush=True)
    app_sim.display_method = chosen


def calibration() -> None:
    from fibersim.simulate import choose_method

    _print("\n| k_b* | rtol | dopri5 CPU s | ros34pw2 CPU s | auto picks | the cheaper |")
    _print("|---|---|---|---|---|---|")
    right = 0
    cases = [(kb, rtol) for kb in (5.0, 10.0, 20.0, 30.0, 50.0) for rtol in (1e-4, 1e-6, 1e-8)]
    for kb, rtol in cases:
        cost = {}
        for method in ("dopri5", "ros34pw2"):
            cfg = RunConfig(
                model=ModelParams(fiber=FiberParams(bending_stiffness=kb)),
                orbit_constant=0.5,
                periods=1.0,
                method=method,
                rtol=rtol,
                atol=rtol * 1e-2,
            )
            run(RunConfig(model=cfg.model, orbit_constant=0.5, periods=0.05, method=method))
            t0 = time.process_time()
            run(cfg)
            cost[method] = time.process_time() - t0
        picked = choose_method(
            RunConfig(model=cfg.model, orbit_constant=0.5, periods=1.0, rtol=rtol)
        ).method
        cheaper = min(cost, key=cost.get)
        right += picked == cheaper
        _print(
            f"| {kb:g} | {rtol:g} | {cost['dopri5']:.3f} | {cost['ros34pw2']:.3f} | {picked} |"
            f" {cheaper} |",
            flush=True,
        )
    _print(f"\nauto picks the cheaper method in {right} of {len(cases)} cases")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calibration", action="store_true", help="also the calibration grid")
    parser.add_argument("--out", help="also write method-costs.md into this folder")
    args = parser.parse_args()
    load = os.getloadavg()
    before = f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f}"
    _print("## Near a hard wall\n")
    near_wall()
    _print("\n## The app's simulation (time units per CPU second)")
    app_throughput()
    if args.calibration:
        _print("\n## The automatic choice's calibration")
        calibration()
    load = os.getloadavg()
    _print(
        f"\nmachine: {os.cpu_count()} cores, load average {before} (before), "
        f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f} (after)"
    )
    if args.out:
        title = "# CPU cost of the stiff methods (benchmarks/method_costs.py)\n\n"
        path = os.path.join(check_out_dir(args.out), "method-costs.md")
        write_text(path, title + "\n".join(LINES) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

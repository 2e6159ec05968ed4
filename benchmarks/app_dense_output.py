"""What dense output saves the app: steps and CPU per rigid period at the display's pace.

    nice -n 10 env PYTHONPATH=. .venv/bin/python benchmarks/app_dense_output.py \
        [--periods P] [--out DIR]

Drives ``app.sim.Simulation`` as the app's loop does (one ``advance`` per display frame of
``1 / app.render.FPS`` s, at x1 and x8, no deadline) over ``--periods`` rigid periods, for the
standard stiff fiber, a flexible one and the stiff one with RPY interactions (N = 15 and 60).
Prints, per case, the steps per rigid period and the CPU seconds per simulated time unit,
with the headroom at x1 (``app.presets.BASE_RATE`` time units per wall second over
the CPU it takes): above 1 the display keeps up on one core. With ``--out DIR`` the table is
written to ``DIR/app-dense-output.md`` too. Run it on a commit before dense output
(``git worktree``) for the comparison.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from app.presets import BASE_RATE  # noqa: E402
from app.render import FPS  # noqa: E402
from app.sim import AppSettings, Simulation  # noqa: E402
from fibersim.io.atomic import write_text  # noqa: E402

CASES = (  # (label, settings, share of --periods: the N = 60 RPY period is long and slow)
    ("stiff, N = 15", dict(bending_stiffness=2500.0, orbit_constant=float("inf")), 1.0),
    ("flexible, N = 15", dict(bending_stiffness=20.0, orbit_constant=0.5), 1.0),
    ("stiff, N = 15, RPY", dict(bending_stiffness=2500.0, hydrodynamics="rpy"), 1.0),
    ("stiff, N = 60, RPY", dict(bending_stiffness=2500.0, beads=60, hydrodynamics="rpy"), 0.1),
)


def shown_time(sim: Simulation) -> float:
    """The display time (``stepper.t`` on a commit before dense output)."""
    shown = getattr(sim, "shown_state", None)
    return shown()[0] if shown is not None else sim.stepper.t


def measure(settings: dict, speed: float, periods: float) -> tuple[float, float]:
    """(steps per rigid period, CPU s per simulated time unit) at ``speed``."""
    sim = Simulation(AppSettings(speed=speed, **settings))
    sim.advance(1.0 / FPS, None)  # compile and warm up
    t0, steps0, cpu0 = shown_time(sim), sim.stepper.stats.steps, time.process_time()
    while shown_time(sim) - t0 < periods * sim.rigid_period and sim.error is None:
        sim.advance(1.0 / FPS, None)
    if sim.error is not None:
        raise SystemExit(f"{settings}: {sim.error}")
    span = shown_time(sim) - t0
    cpu = time.process_time() - cpu0
    return (sim.stepper.stats.steps - steps0) * sim.rigid_period / span, cpu / span


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--periods", type=float, default=2.0)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    lines = [
        f"load average at start {os.getloadavg()[0]:.1f}; {args.periods:g} rigid periods per case",
        "",
        "| case | speed | steps per rigid period | CPU s per time unit | headroom at x1 |",
        "|---|---|---|---|---|",
    ]
    print("\n".join(lines), flush=True)
    for label, settings, share in CASES:
        for speed in (1.0, 8.0):
            steps, cpu = measure(settings, speed, share * args.periods)
            headroom = 1.0 / (cpu * BASE_RATE)
            row = f"| {label} | x{speed:g} | {steps:.0f} | {cpu:.4f} | {headroom:.2f} |"
            lines.append(row)
            print(row, flush=True)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        text = "# App: dense output\n\n" + "\n".join(lines) + "\n"
        write_text(args.out / "app-dense-output.md", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

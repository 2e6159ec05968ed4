"""The near-wall grid: does every start near the wall run to the end? (docs/VALIDATION.md)

    .venv/bin/python benchmarks/near_wall_grid.py            # the full grid (~1 min)
    .venv/bin/python benchmarks/near_wall_grid.py --out docs/reproduce   # also near-wall-grid.md
    .venv/bin/python benchmarks/near_wall_grid.py --quick    # the corners only
    .venv/bin/python benchmarks/near_wall_grid.py --wall-roughness 0   # the smooth wall

The paper's wall fiber (N = 15, kappas (0, 0.1), H = 50, C0 = inf, treatment (c) with
delta_shift = 0.05), started straight along the flow with its centre of mass at
``--wall-distance`` d (the lowest bead surface d - 0.5 clear of the wall), for 1.2 rigid
periods at the command line's defaults (method auto, ``fibersim.parameters.DEFAULT_RTOL``,
``atol = rtol / 100``; rtol 1e-5 before 0.4). Every start from
a bead surface 0.5 clear of the wall up to H/2, at every stiffness 10..2500, with and without
wall hydrodynamics. A run passes when it reaches its end time ("ok") and no bead surface was
ever inside the wall (the smallest surface-to-wall gap over every accepted step is > 0).

Prints one row per run: status, end time, smallest gap, steps, right-hand sides, seconds;
``--out DIR`` also writes the table to ``DIR/near-wall-grid.md`` (docs/VALIDATION.md quotes
it; ``make check-docs`` reruns it and compares everything but the seconds).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

from fibersim.integrators import StepFailure
from fibersim.io.atomic import write_text
from fibersim.model.fiber import FiberModel
from fibersim.parameters import ATOL_PER_RTOL, DEFAULT_RTOL
from fibersim.params import FiberParams, FlowParams, ModelParams, WallParams
from fibersim.simulate import RunConfig, Stepper, UnstableError, choose_method
from fibersim.studies.reproduce.output import check_out_dir

DISTANCES = (1.0, 2.0, 4.1, 8.2, 16.4, 25.0)
"""Centre-of-mass starts: bead surface 0.5 clear, 1.5, a quarter and half the fiber length
(a_r = 16.4), a full length and H/2."""
STIFFNESSES = (10.0, 20.0, 100.0, 2500.0)
QUICK = {"distances": (1.0, 4.1), "stiffnesses": (10.0, 2500.0)}


def grid_config(
    distance: float, kb: float, hydrodynamics: bool, periods: float = 1.2, **run_kw
) -> RunConfig:
    fiber = FiberParams(beads=15, kappa1=0.0, kappa2=0.1, bending_stiffness=kb)
    model = ModelParams(
        fiber=fiber,
        flow=FlowParams(kind="shear", channel_height=50.0),
        wall=WallParams(
            enabled=True, hydrodynamics=hydrodynamics, shift=0.05, **run_kw.pop("wall_kw", {})
        ),
    )
    return RunConfig(
        model=model,
        orbit_constant=math.inf,
        wall_distance=distance,
        periods=periods,
        rtol=run_kw.pop("rtol", DEFAULT_RTOL),
        atol=run_kw.pop("atol", DEFAULT_RTOL * ATOL_PER_RTOL),
        **run_kw,
    )


def grid_run(config: RunConfig) -> dict:
    """One start, stepped as ``run()`` steps it, with the smallest gap over every step."""
    model = FiberModel(config.model)
    choice = choose_method(config, model)
    stepper = Stepper(
        model,
        choice.method,
        config.initial_state(),
        dt=choice.dt,
        rtol=config.rtol,
        atol=config.atol,
    )
    t_end = config.duration()
    gap = model.wall_clearance(stepper.y)
    status, message = "ok", ""
    start = time.perf_counter()
    try:
        while stepper.t < t_end * (1 - 1e-12):
            stepper.step(t_end)
            gap = min(gap, model.wall_clearance(stepper.y))
    except UnstableError as exc:
        status, message = "unstable", str(exc)
    except StepFailure as exc:
        status, message = "failed", str(exc)
    stats = stepper.stats
    return {
        "status": status,
        "message": message,
        "method": choice.method,
        "t_end": t_end,
        "t": stepper.t,
        "min_gap": gap,
        "steps": stats.steps,
        "nfev": stats.nfev,
        "nrejected": stats.nrejected,
        "seconds": time.perf_counter() - start,
        "passed": status == "ok" and gap > 0,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the corners of the grid only")
    ap.add_argument("--periods", type=float, default=1.2)
    ap.add_argument(
        "--wall-roughness",
        type=float,
        default=None,
        help="delta_r (default: WallParams' default; 0: the smooth wall)",
    )
    ap.add_argument("--out", help="also write near-wall-grid.md into this folder")
    args = ap.parse_args(argv)
    wall_kw = {} if args.wall_roughness is None else {"roughness": args.wall_roughness}
    distances = QUICK["distances"] if args.quick else DISTANCES
    stiffnesses = QUICK["stiffnesses"] if args.quick else STIFFNESSES
    lines = [
        "| wall hydro | k_b* | d_cm | status | method | t reached / t end | smallest gap "
        "| steps | rhs | rejected | s |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    print(*lines, sep="\n")
    failures = 0
    total = time.perf_counter()
    for hydro in (True, False):
        for kb in stiffnesses:
            for d in distances:
                r = grid_run(grid_config(d, kb, hydro, periods=args.periods, wall_kw=wall_kw))
                failures += not r["passed"]
                lines.append(
                    f"| {'on' if hydro else 'off'} | {kb:g} | {d:g} | {r['status']} | "
                    f"{r['method']} | {r['t']:.4g} / {r['t_end']:.4g} | {r['min_gap']:.2g} | "
                    f"{r['steps']} | {r['nfev']} | {r['nrejected']} | {r['seconds']:.1f} |"
                )
                print(lines[-1], flush=True)
                if r["message"]:
                    print(f"<!-- {r['message']} -->", file=sys.stderr, flush=True)
    summary = f"{failures} of {len(distances) * len(stiffnesses) * 2} runs did not pass."
    print(f"\n{summary} Wall time {time.perf_counter() - total:.0f} s.")
    if args.out:
        title = "# Near-wall grid (benchmarks/near_wall_grid.py)"
        if args.wall_roughness is not None:
            title += f", wall roughness {args.wall_roughness:g}"
        write_text(
            os.path.join(check_out_dir(args.out), "near-wall-grid.md"),
            "\n".join([title, "", *lines, "", summary]) + "\n",
        )
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())

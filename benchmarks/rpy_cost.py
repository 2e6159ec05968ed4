"""Cost of the stiff standard fiber with RPY hydrodynamic interactions (docs/INTEGRATORS.md).

    .venv/bin/python benchmarks/rpy_cost.py             # ~1 min
    .venv/bin/python benchmarks/rpy_cost.py --repeats 3
    .venv/bin/python benchmarks/rpy_cost.py --out docs/reproduce   # also write rpy-cost.md
    .venv/bin/python benchmarks/rpy_cost.py --scaling --out DIR     # rpy-cost-scaling.md

The case of ``fibersim bench``'s speed target ("stiff"): N = 15, k_b* = 2500, C = inf,
started straight in the XZ plane, seulex3 and ros34pw2, no frames stored. Each model runs
1.6 of its own rigid periods; the measured period is the strain between the first and third
XZ crossing after t = 1. For each tolerance: the period error against a seulex3 run at rtol 1e-9 and
against the rigid chain's Jeffery period (``rpy.rigid_period``, the rigid-body RPY
calculation; the closed form for free-draining), and the wall time per period (median of
``--repeats``). Target: <= 0.2 s per period with rpy at a period error <= 1e-4. The load
average of the machine is printed with the table. ``--out DIR`` also writes the table and
the summary to ``DIR/rpy-cost.md`` (docs/INTEGRATORS.md quotes it; ``make check-docs``
reruns it with ``--repeats 1`` and compares everything but the wall times).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
from pathlib import Path

# this checkout's fibersim (not an installed one)
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from fibersim.io.atomic import write_text  # noqa: E402
from fibersim.model import rpy  # noqa: E402
from fibersim.params import FiberParams, ModelParams  # noqa: E402
from fibersim.simulate import RunConfig, run  # noqa: E402
from fibersim.studies.reproduce.output import check_out_dir, tolerance  # noqa: E402

RTOLS = (1e-3, 5e-4, 2e-4, 1e-4, 5e-5)
METHODS = ("seulex3", "ros34pw2")
ERROR_BOUND = 1e-4
TARGET_S = 0.2


def _config(hydrodynamics: str, rtol: float, method: str = "seulex3") -> tuple[RunConfig, float]:
    fiber = FiberParams(beads=15, bending_stiffness=2500.0)
    period = rpy.rigid_period(15, fiber.spacing, interactions=hydrodynamics == "rpy")
    cfg = RunConfig(
        model=ModelParams(fiber=fiber, hydrodynamics=hydrodynamics),
        orbit_constant=math.inf,
        time=1.6 * period,
        method=method,
        rtol=rtol,
        atol=rtol * 1e-2,
        save_every=1e9,
        check_stability=False,
    )
    return cfg, period


def measure(
    hydrodynamics: str, rtol: float, repeats: int, method: str = "seulex3"
) -> dict[str, float]:
    """Measured period, wall time per period (median) and counters of one setting."""
    cfg, period = _config(hydrodynamics, rtol, method)
    walls, res = [], None
    for _ in range(repeats):
        res = run(cfg)
        walls.append(res.wall_time)
    s = res.orbit.crossing_strains[res.orbit.crossing_times > 1.0]
    measured = float(s[2] - s[0]) if s.size >= 3 else math.nan
    return {
        "period": measured,
        "rigid_period": period,
        "wall_per_period_s": statistics.median(walls) / 1.6,
        "steps_per_period": res.counters["steps"] / 1.6,
        "substeps_per_period": res.counters["nfev"] / 1.6,
        "status": res.status,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=7, help="runs per setting (median) (7)")
    p.add_argument(
        "--scaling",
        action="store_true",
        help="only the cost against N: one rhs and one seulex3 step (N = 15..100)",
    )
    p.add_argument(
        "--out", help="also write rpy-cost.md (rpy-cost-scaling.md with --scaling) into this folder"
    )
    args = p.parse_args(argv)
    if args.scaling:
        return scaling(out_dir=args.out)
    load = os.getloadavg()
    before = (
        f"machine: {os.cpu_count()} cores, load average {load[0]:.2f} {load[1]:.2f} "
        f"{load[2]:.2f} (before)"
    )
    print(before)
    run(_config("rpy", 1e-3)[0])  # warm-up: load the compiled kernels
    rows = []
    for hydro in ("free-draining", "rpy"):
        ref = measure(hydro, 1e-9, 1)["period"]
        for method in METHODS:
            for rtol in RTOLS:
                m = measure(hydro, rtol, args.repeats, method)
                m.update(
                    hydrodynamics=hydro,
                    method=method,
                    rtol=rtol,
                    error=abs(m["period"] - ref) / ref,
                    error_rigid=abs(m["period"] - m["rigid_period"]) / m["rigid_period"],
                    reference=ref,
                )
                rows.append(m)
    out = [
        "| hydrodynamics | method | rtol | period | error vs rtol 1e-9 | error vs rigid | "
        "wall per period (s) | steps | rhs or substeps |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        out.append(
            f"| {r['hydrodynamics']} | {r['method']} | {tolerance(r['rtol'])} | "
            f"{r['period']:.5f} | "
            f"{r['error']:.1e} | {r['error_rigid']:.1e} | {r['wall_per_period_s']:.4f} | "
            f"{r['steps_per_period']:.0f} | {r['substeps_per_period']:.0f} |"
        )
    out.append("")
    for hydro in ("free-draining", "rpy"):
        for method in METHODS:
            ok = [
                r
                for r in rows
                if r["hydrodynamics"] == hydro
                and r["method"] == method
                and r["error"] <= ERROR_BOUND
            ]
            if ok:
                best = min(ok, key=lambda r: r["wall_per_period_s"])
                out.append(
                    f"{hydro}, {method}: cheapest period error <= {tolerance(ERROR_BOUND)}: rtol "
                    f"{tolerance(best['rtol'])}, error {best['error']:.1e}, "
                    f"{best['wall_per_period_s']:.4f} s per period"
                    + (f" (target {TARGET_S:g} s)" if hydro == "rpy" else "")
                )
        ref = next(r["reference"] for r in rows if r["hydrodynamics"] == hydro)
        rigid = next(r["rigid_period"] for r in rows if r["hydrodynamics"] == hydro)
        out.append(
            f"{hydro}: period at rtol 1e-9 {ref:.5f}, rigid chain {rigid:.5f}, "
            f"a_re from it {_aspect(ref):.4f}"
        )
    load = os.getloadavg()
    out += ["", before, f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} (after)"]
    print("\n" + "\n".join(out))
    if args.out:
        title = "# RPY cost of the stiff standard fiber (benchmarks/rpy_cost.py)\n\n"
        write_text(
            os.path.join(check_out_dir(args.out), "rpy-cost.md"), title + "\n".join(out) + "\n"
        )
    return 0


def scaling(beads=(15, 30, 50, 100), repeats: int = 5, out_dir: str | None = None) -> int:
    """Median CPU cost of one compiled right-hand side and of one seulex3 step (the elastic
    Jacobian plus the column of 1 + 2 + 3 linearly implicit substeps) of a bent chain;
    with ``out_dir``, also written to ``out_dir/rpy-cost-scaling.md``."""
    import time

    from fibersim.model.fiber import FiberModel

    def timed(f, n):
        samples = []
        for _ in range(repeats):
            t0 = time.process_time()
            for _ in range(n):
                f()
            samples.append((time.process_time() - t0) / n)
        return statistics.median(samples)

    load = os.getloadavg()
    before = f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f}"
    print(f"load average {before}")
    out = ["| N | hydrodynamics | rhs (us) | seulex3 step (us) |", "|---|---|---|---|"]
    print("\n".join(out))
    for n in beads:
        for hydro in ("free-draining", "rpy"):
            params = ModelParams(
                fiber=FiberParams(beads=n, bending_stiffness=2500.0), hydrodynamics=hydro
            )
            y = RunConfig(
                model=params, orbit_constant=0.5, periods=1.0, init_bend=0.2
            ).initial_state()
            model = FiberModel(params)
            k = model.elastic_stiffness(y)
            model.implicit_euler_column(y, k, 0.1, 3)
            model.rhs(0.0, y)
            reps = max(1, int(2000 / n))
            rhs = timed(lambda m=model, s=y: m.rhs(0.0, s), reps)
            step = timed(
                lambda m=model, s=y: m.implicit_euler_column(s, m.elastic_stiffness(s), 0.1, 3),
                max(1, reps // 10),
            )
            out.append(f"| {n} | {hydro} | {rhs * 1e6:.1f} | {step * 1e6:.0f} |")
            print(out[-1], flush=True)
    load = os.getloadavg()
    out += [
        "",
        f"CPU time (time.process_time), medians of {repeats} batches; machine: {os.cpu_count()} "
        f"cores, load average {before} (before), {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} "
        "(after)",
    ]
    if out_dir:
        title = "# RPY cost against N (benchmarks/rpy_cost.py --scaling)\n\n"
        path = os.path.join(check_out_dir(out_dir), "rpy-cost-scaling.md")
        write_text(path, title + "\n".join(out) + "\n")
    return 0


def _aspect(period: float) -> float:
    x = period / (2 * math.pi)
    return (x + math.sqrt(x * x - 4)) / 2


if __name__ == "__main__":
    raise SystemExit(main())

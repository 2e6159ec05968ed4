"""CPU time of one stiff period, this checkout against another version of fibersim.

    .venv/bin/python benchmarks/compare_versions.py --old /path/to/old/checkout
    # e.g. git worktree add --detach /tmp/fibersim-0.2.0 e76fba9
    .venv/bin/python benchmarks/compare_versions.py --old DIR --hydrodynamics rpy \
        --cases 15:1e-3,15:1e-4,15:1e-5,60:1e-4

For N = 15 and 100 beads (k_b* = 2500, C = inf, method auto) at two tolerances each, runs
``run()`` of one period in a fresh process per version and case, the versions
interleaved, and prints the CPU time (``time.process_time``, median of 7 after a warm-up
run; 1 run at N = 100), the steps and the measured period (docs/INTEGRATORS.md, "Profile").
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent
CASES = ((15, 1e-6), (15, 2e-4), (100, 1e-6), (100, 1e-4))
CODE = r"""
import json, sys, time
from fibersim import FiberParams, ModelParams, RunConfig, run
n, rtol, hydro = int(sys.argv[1]), float(sys.argv[2]), sys.argv[3]
cfg = RunConfig(model=ModelParams(fiber=FiberParams(bending_stiffness=2500.0, beads=n),
                                  hydrodynamics=hydro),
                periods=1.0, rtol=rtol, atol=rtol * 1e-2)
run(cfg)
cpus = []
for _ in range(7 if n < 50 else 1):
    t0 = time.process_time()
    res = run(cfg)
    cpus.append(time.process_time() - t0)
cpus.sort()
print(json.dumps({"cpu_s": cpus[len(cpus) // 2], "steps": res.counters["steps"],
                  "period": res.orbit.period_mean, "method": res.method}))
"""


def measure(tree: Path, beads: int, rtol: float, hydrodynamics: str = "free-draining") -> dict:
    out = subprocess.run(
        [sys.executable, "-c", CODE, str(beads), str(rtol), hydrodynamics],
        cwd=tree,
        capture_output=True,
        text=True,
        env={"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin"},
    )
    if out.returncode != 0:
        raise SystemExit(f"{tree}: {out.stderr[-500:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--old", type=Path, required=True, help="the other checkout")
    parser.add_argument("--hydrodynamics", default="free-draining", help="or rpy")
    parser.add_argument(
        "--cases",
        default=None,
        help="N:rtol,... (default: " + ",".join(f"{n}:{r:g}" for n, r in CASES) + ")",
    )
    args = parser.parse_args()
    cases = (
        CASES
        if args.cases is None
        else [(int(c.split(":")[0]), float(c.split(":")[1])) for c in args.cases.split(",")]
    )
    print(f"hydrodynamics: {args.hydrodynamics}")
    print("| N | rtol | old: method, CPU s, steps | this: method, CPU s, steps | ratio |")
    print("|---|---|---|---|---|")
    for beads, rtol in cases:
        old = measure(args.old, beads, rtol, args.hydrodynamics)
        new = measure(HERE, beads, rtol, args.hydrodynamics)
        print(
            f"| {beads} | {rtol:g} | {old['method']}, {old['cpu_s']:.3g}, {old['steps']} | "
            f"{new['method']}, {new['cpu_s']:.3g}, {new['steps']} | "
            f"{old['cpu_s'] / new['cpu_s']:.1f}x |",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Which tolerance each purpose needs: the answers per ``rtol`` against those at 1e-8.

    nice -n 15 env PYTHONPATH=. .venv/bin/python benchmarks/tolerance_study.py \
        [--out DIR] [--jobs J] [--tolerances 1e-3,1e-4,...] [--purposes period,class,...]

Every run is the library's default run (``RunConfig``: method auto, ``atol = rtol / 100``)
at one ``rtol``; only the tolerance changes. For each purpose, the cases and the answer
that must not move (docs/INTEGRATORS.md, "Default tolerance"):

- ``period`` (a period to 1e-4; Figs. 4-5): the quick period scan of ``fibersim reproduce
  fig4`` (N = 4, 12, 20; C0 = 0.05, inf; shear and parabolic; k_b* = 2500, 2.2 periods)
  and N = 100 (C0 = inf, shear): the mean period after the first, relative difference
  <= 1e-4.
- ``orbit`` (an orbit to 1e-4; Fig. 6, Table I): the stiff fiber on C0 = 0.05, 0.1, 0.5
  for 2 periods: the last apparent orbit constant as ``C/(1+C)``, difference <= 1e-4.
- ``wall`` (Figs. 7-9): the Fig. 7 fiber from d_cm = 7.5, treatments (a) repulsion only
  and (c) rough wall with wall hydrodynamics, 1 period: the final d_cm to 1e-4 of the
  fiber length and the XZ crossing times to 1e-4 of a period.
- ``drift`` (a drift direction as in Table II): the quick Table II grid (C0 = inf, 0.5,
  0.1, 0.05; k_b* = 30, 70; shear; 6 periods): the drift label.
- ``class`` (a class as in Table III): the quick Table III grid (C0 = inf, 0.5; k_b* = 20,
  50, 200; 5 periods) and a quick curved-fiber class map (0.1 and 0.5 deg per joint at
  azimuth 0 and 90, k_b* = 50, C0 = inf and 0.5, 5 periods): the class of every period.
- ``display`` (the app): k_b* = 20 and 2500 on C0 = 0.5, one period, frames every 0.5
  time units as the app draws them: the largest bead displacement from the reference
  frames, <= 0.05 bead diameters (a tenth of a bead radius: invisible at the app's scale).

Runs are cached in ``DIR/runs.json`` (an interrupted study resumes). Prints, and writes to
``DIR/tolerance-study.md``, one table per purpose (answers per tolerance, ``*`` where an
answer differs from rtol 1e-8; the steps and CPU seconds summed over its cases) and the
loosest tolerance whose answers all equal the reference's, and the loosest with a factor
``MARGIN`` = 2 to spare on every numeric bound (``!`` marks a cell within the bound but not
within half of it): the rule the defaults follow (docs/INTEGRATORS.md).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from fibersim.io.atomic import write_text  # noqa: E402
from fibersim.model import initial  # noqa: E402
from fibersim.params import FiberParams, FlowParams, ModelParams  # noqa: E402
from fibersim.simulate import RunConfig, run  # noqa: E402
from fibersim.simulate.config import run_config_from_flat  # noqa: E402
from fibersim.studies.cases import period_labels  # noqa: E402
from fibersim.studies.reproduce.core import stiff_fiber, wall_model  # noqa: E402
from fibersim.studies.reproduce.paper_data import STANDARD_FIBER, WALL_FIBER  # noqa: E402

REFERENCE = 1e-8
TOLERANCES = (1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 1e-6, 1e-7)
PERIOD_TOL = 1e-4
WALL_TOL = 1e-4
DISPLAY_TOL = 0.05
MARGIN = 2.0
"""The factor to spare on every numeric bound for a tolerance to be chosen."""
PURPOSES = ("period", "orbit", "wall", "drift", "class", "display")


def _cases() -> list[tuple[str, str, dict[str, Any]]]:
    """(purpose, case name, parameters) of every case."""
    out: list[tuple[str, str, dict[str, Any]]] = []
    for n in (4, 12, 20):
        for c0 in (0.05, math.inf):
            for flow in ("shear", "parabolic"):
                out.append(
                    ("period", f"N={n} C0={c0:g} {flow}", {"beads": n, "c0": c0, "flow": flow})
                )
    # beyond the paper's N <= 20: the long fiber of the speed targets (N = 100)
    out.append(("period", "N=100 C0=inf shear", {"beads": 100, "c0": math.inf, "flow": "shear"}))
    for c0 in (0.05, 0.1, 0.5):
        out.append(("orbit", f"C0={c0:g}", {"c0": c0}))
    for name in ("a", "c"):
        out.append(("wall", f"treatment ({name})", {"treatment": name}))
    for c0 in (math.inf, 0.5, 0.1, 0.05):
        for kb in (30.0, 70.0):
            out.append(("drift", f"C0={c0:g} kb={kb:g}", {"c0": c0, "kb": kb, "periods": 6.0}))
    for c0 in (math.inf, 0.5):
        for kb in (20.0, 50.0, 200.0):
            out.append(("class", f"C0={c0:g} kb={kb:g}", {"c0": c0, "kb": kb, "periods": 5.0}))
    for c0 in (math.inf, 0.5):
        for deg in (0.1, 0.5):
            for az in (0.0, 90.0):
                out.append(
                    (
                        "class",
                        f"curved {deg:g} deg az {az:g} C0={c0:g}",
                        {"c0": c0, "kb": 50.0, "periods": 5.0, "curv": deg, "az": az},
                    )
                )
    for kb in (20.0, 2500.0):
        out.append(("display", f"kb={kb:g}", {"kb": kb}))
    return out


def _flexible_config(p: dict[str, Any], rtol: float) -> RunConfig:
    """A Table II/III run as ``fibersim reproduce`` sets it up, at ``rtol``."""
    flat = dict(STANDARD_FIBER)
    flat.update(bending_stiffness=p["kb"], orbit_constant=p["c0"], flow="shear")
    if p.get("curv"):
        flat.update(
            intrinsic_curvature=math.radians(p["curv"]), curvature_azimuth=math.radians(p["az"])
        )
    period = initial.rigid_period(FiberParams(beads=15, kappa1=0.1, kappa2=0.1))
    flat.update(
        periods=p["periods"], method="auto", rtol=rtol, atol=rtol * 1e-2, save_every=period / 100
    )
    return run_config_from_flat(flat)


def _measure(job: tuple[str, str, dict[str, Any], float]) -> dict[str, Any]:
    """Run one case at one tolerance; return its answers and cost."""
    purpose, _, p, rtol = job
    tols = {"rtol": rtol, "atol": rtol * 1e-2}
    cpu = time.process_time()
    if purpose == "period":
        model = ModelParams(fiber=stiff_fiber(p["beads"]), flow=FlowParams(kind=p["flow"]))
        res = run(RunConfig(model=model, orbit_constant=p["c0"], periods=2.2, **tols))
        answer: Any = float(np.mean(res.orbit.periods[1:]))
    elif purpose == "orbit":
        model = ModelParams(fiber=stiff_fiber())
        res = run(RunConfig(model=model, orbit_constant=p["c0"], periods=2.0, **tols))
        c = float(res.summary()["apparent_orbit_constants"][-1])
        answer = c / (1 + c)
    elif purpose == "wall":
        fiber = stiff_fiber(WALL_FIBER["beads"], WALL_FIBER["kappa1"], WALL_FIBER["kappa2"])
        hydro = p["treatment"] == "c"
        model = wall_model(fiber, "shear", hydro, 0.05 if hydro else 0.0, 0.05 if hydro else 0.0)
        cfg = RunConfig(
            model=model, orbit_constant=math.inf, periods=1.0, wall_distance=7.5, **tols
        )
        res = run(cfg)
        height = float(res.positions[-1][:, 1].mean() + 0.5 * model.flow.channel_height)
        answer = {"d_cm": height, "crossings": [float(x) for x in res.orbit.crossing_times]}
    elif purpose in ("drift", "class"):
        res = run(_flexible_config(p, rtol))
        answer = res.summary()["drift"] if purpose == "drift" else period_labels(res)
    else:  # display
        model = ModelParams(fiber=FiberParams(bending_stiffness=p["kb"]))
        res = run(RunConfig(model=model, orbit_constant=0.5, periods=1.0, save_every=0.5, **tols))
        answer = res.positions.tolist()
    return {
        "answer": answer,
        "status": res.status,
        "steps": int(res.counters["steps"]),
        "cpu_s": time.process_time() - cpu,
    }


def _same(purpose: str, got: Any, ref: Any, margin: float = 1.0) -> tuple[bool, str]:
    """Whether an answer equals the reference's (within the purpose's bound divided by
    ``margin``), and a cell."""
    if purpose == "period":
        d = abs(got / ref - 1)
        return d <= PERIOD_TOL / margin, f"{d:.1e}"
    if purpose == "orbit":
        d = abs(got - ref)
        return d <= PERIOD_TOL / margin, f"{d:.1e}"
    if purpose == "wall":
        length = 16.4  # the Fig. 7 fiber's a_r (paper_data.WALL_FIBER): the scale of d_cm
        dh = abs(got["d_cm"] - ref["d_cm"]) / length
        n = min(len(got["crossings"]), len(ref["crossings"]))
        same_n = len(got["crossings"]) == len(ref["crossings"])
        period = initial.rigid_period(FiberParams(beads=15, kappa1=0.0, kappa2=0.1))
        dc = max(
            (abs(a - b) / period for a, b in zip(got["crossings"][:n], ref["crossings"][:n])),
            default=0.0,
        )
        return same_n and max(dh, dc) <= WALL_TOL / margin, f"{max(dh, dc):.1e}"
    if purpose == "display":
        a, b = np.asarray(got), np.asarray(ref)
        if a.shape != b.shape:
            return False, "frames differ"
        d = float(np.abs(a - b).max())
        return d <= DISPLAY_TOL / margin, f"{d:.1e}"
    if purpose == "class":
        return got == ref, "".join(x or "?" for x in got[-3:]) if got else "-"
    return got == ref, str(got)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("tolerance-study"))
    parser.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1))
    parser.add_argument("--tolerances", default=",".join(f"{t:g}" for t in TOLERANCES))
    parser.add_argument("--purposes", default=",".join(PURPOSES))
    args = parser.parse_args()
    tolerances = [float(x) for x in args.tolerances.split(",")]
    purposes = args.purposes.split(",")
    args.out.mkdir(parents=True, exist_ok=True)
    store = args.out / "runs.json"
    done: dict[str, Any] = json.loads(store.read_text()) if store.exists() else {}
    cases = [c for c in _cases() if c[0] in purposes]
    jobs = [
        (purpose, name, p, rtol)
        for purpose, name, p in cases
        for rtol in (REFERENCE, *tolerances)
        if f"{purpose}|{name}|{rtol:g}" not in done
    ]
    load = os.getloadavg()
    before = (
        f"machine: {os.cpu_count()} cores, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}"
    )
    with ProcessPoolExecutor(args.jobs) as pool:
        for job, rec in zip(jobs, pool.map(_measure, jobs)):
            done[f"{job[0]}|{job[1]}|{job[3]:g}"] = rec
            store.write_text(json.dumps(done))
            print(f"  {job[0]} {job[1]} rtol {job[3]:g}: {rec['cpu_s']:.1f} s", flush=True)
    out = [
        "# Which tolerance each purpose needs (benchmarks/tolerance_study.py)",
        "",
        f"Every case at each rtol against rtol {REFERENCE:g} (method auto, atol = rtol / 100); "
        f"`*` an answer that differs, `!` one within its bound but not within 1/{MARGIN:g} of it.",
    ]
    for purpose in purposes:
        names = [n for pu, n, _ in cases if pu == purpose]
        out += ["", f"## purpose: {purpose}", ""]
        out.append("| case | " + " | ".join(f"{t:g}" for t in tolerances) + " |")
        out.append("|---|" + "---|" * len(tolerances))
        ok_at = {t: True for t in tolerances}
        spare_at = {t: True for t in tolerances}
        cost = {t: 0.0 for t in tolerances}
        steps = {t: 0 for t in tolerances}
        for name in names:
            ref = done[f"{purpose}|{name}|{REFERENCE:g}"]
            cells = []
            for t in tolerances:
                rec = done[f"{purpose}|{name}|{t:g}"]
                same, text = _same(purpose, rec["answer"], ref["answer"])
                spare, _ = _same(purpose, rec["answer"], ref["answer"], MARGIN)
                same = same and rec["status"] == ref["status"]
                ok_at[t] &= same
                spare_at[t] &= same and spare
                cost[t] += rec["cpu_s"]
                steps[t] += rec["steps"]
                cells.append(text + ("" if spare and same else " !" if same else " *"))
            out.append(f"| {name} | " + " | ".join(cells) + " |")
        out.append("| steps (all cases) | " + " | ".join(f"{steps[t]}" for t in tolerances) + " |")
        out.append(
            "| CPU s (all cases) | " + " | ".join(f"{cost[t]:.1f}" for t in tolerances) + " |"
        )
        for words, ok in (("every answer equal to", ok_at), (f"x{MARGIN:g} to spare on", spare_at)):
            passing = [t for t in tolerances if all(ok[u] for u in tolerances if u <= t)]
            out.append(
                f"\n{purpose}: loosest tolerance with {words} rtol {REFERENCE:g}'s answers (and "
                f"every tighter one too): {max(passing):g}"
                if passing
                else f"\n{purpose}: no tolerance of the study with {words} every answer"
            )
    load = os.getloadavg()
    out += [
        "",
        f"CPU s: summed over the cases, as measured (the first run of each worker includes "
        f"compiling); runs cached in runs.json are not rerun. {before} (before), "
        f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f} (after).",
    ]
    text = "\n".join(out) + "\n"
    print(text)
    write_text(args.out / "tolerance-study.md", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

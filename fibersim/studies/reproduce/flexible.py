"""The paper's flexible-fiber results (Sec. III C): the runs and the measurements.

``fig10``, ``fig11``, ``fig12``, ``table2``, ``table3``, ``figs13_17`` and ``sensitivity`` each
compute here (``compute_*``: runs and measurements) and write in
``fibersim.studies.reproduce.flexible_write`` (chart(s), ``NAME.csv``, ``NAME.md``: the
comparison with the paper; outputs listed in docs/CLI.md); each returns a dict of the measured
numbers and takes ``reading=`` (a ``Reading``, default ``DEFAULT_READING``). The runs go
through the sweep runner (``fibersim.studies.sweep``) into ``DIR/runs/<result>/``: they use
all cores, every finished run is stored at once, and an interrupted reproduction resumes
where it stopped (runs are keyed by a hash of their parameters, so a rerun recomputes
nothing that finished ok).

Standard fiber (paper Sec. III C): N = 15, kappa1 = kappa2 = 0.1, k_t/k_b = 2/3, F0 = 1,
H = 25, unbounded, started straight in the XZ plane on orbit C0. Everything is
dimensionless; periods are strain units; "periods" on plot axes count rotations (two XZ
crossings each). The reading of the paper's scanned Tables II and III (``paper_data``), every
choice and every disagreement are in docs/VALIDATION.md ("Flexible fibers").
"""

from __future__ import annotations

import math
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from fibersim.io.jsonsafe import from_json_safe
from fibersim.model import initial
from fibersim.params import FiberParams
from fibersim.science.classify import LABELS
from fibersim.science.orbits import end_to_end
from fibersim.science.periods import PeriodClass, headline, periods_of_trajectory, strip_frames
from fibersim.studies import sweep
from fibersim.studies.reproduce import flexible_write as write
from fibersim.studies.reproduce.base import Job, Reproduction, Session
from fibersim.studies.reproduce.core import STIFF_BENDING
from fibersim.studies.reproduce.paper_data import (
    CALIBRATION_CELLS,
    EXAMPLES,
    FIG10_CASES,
    FIG11_CASES,
    FLOWS,
    PAPER_DRIFT_MATCHES,
    PAPER_TABLE2,
    PAPER_TABLE3,
    STANDARD_FIBER,
    TABLE2_ORBITS,
    TABLE2_PERIODS,
    TABLE2_STIFFNESSES,
    TABLE3_ORBITS,
    TABLE3_STIFFNESSES,
    TABLE3_STRAIN,
)
from fibersim.studies.reproduce.reading import (
    DEFAULT_READING,
    READING_OPTIONS,
    SENSITIVITY_READINGS,
    Reading,
)

RIGID_STIFFNESS = STIFF_BENDING
"""``k_b*`` of the stiff reference runs of Figs. 11-12 (the paper's rigid runs)."""
FRAMES_PER_PERIOD = 100
"""Saved frames per rigid period: the classifier's window (one period) gets ~100 frames."""
LATE_PERIODS = 5
"""Table III shows the classes of the last 5 periods (and Figs. 11-12 average their periods);
the headline class is the one of all of the last ``periods.RECENT_PERIODS``, else "changing"."""

TABLE2_QUICK: dict[str, Any] = {
    "name": "table2-quick",
    "periods": 6.0,
    "axes": {
        "orbit_constant": [math.inf, 0.5, 0.1, 0.05],
        "bending_stiffness": [30.0, 70.0],
        "flow": ["shear"],
    },
}
"""The quick Table II grid: cells that agree with the paper and the documented disagreement
of simple shear at C0 = 0.1 (docs/VALIDATION.md), so that a change that fixes or breaks
either is seen."""
TABLE2_FULL: dict[str, Any] = {
    "name": "table2",
    "periods": TABLE2_PERIODS,
    "axes": {
        "orbit_constant": list(TABLE2_ORBITS),
        "bending_stiffness": list(TABLE2_STIFFNESSES),
        "flow": list(FLOWS),
    },
}
TABLE3_QUICK: dict[str, Any] = {
    "name": "table3-quick",
    "periods": 5.0,
    "axes": {
        "orbit_constant": [math.inf, 0.5],
        "bending_stiffness": [20.0, 50.0, 200.0],
        "flow": ["shear"],
    },
}
"""The quick Table III grid (5 periods): agreeing cells and the documented disagreement at
C0 = 0.5, k_b* = 50 (the paper's U-turn, which a straight fiber does not make)."""
TABLE3_FULL: dict[str, Any] = {
    "name": "table3",
    "strain": TABLE3_STRAIN,
    "axes": {
        "orbit_constant": list(TABLE3_ORBITS),
        "bending_stiffness": list(TABLE3_STIFFNESSES),
        "flow": ["shear"],
    },
}


# ---------------------------------------------------------------------------------------
# The runs
# ---------------------------------------------------------------------------------------
def _fiber() -> FiberParams:
    return FiberParams(beads=15, kappa1=0.1, kappa2=0.1, bending_stiffness=1.0)


def rigid_period_time() -> float:
    """Jeffery period of the standard chain's rigid equivalent aspect ratio [strain]."""
    return initial.rigid_period(_fiber())


def _spec(
    name: str,
    reading: Reading,
    axes: dict[str, Any],
    duration: dict[str, float],
    record: str = "summary",
) -> dict[str, Any]:
    fixed = dict(STANDARD_FIBER)
    fixed.update(
        c0_mapping=reading.c0_mapping,
        twist_definition=reading.twist_definition,
        neighbour_repulsion=reading.neighbour_repulsion,
    )
    if reading.intrinsic_curvature_deg:  # only then: the straight runs keep their ids
        fixed["intrinsic_curvature"] = math.radians(reading.intrinsic_curvature_deg)
    if reading.hydrodynamics != "free-draining":  # likewise: free-draining ids unchanged
        fixed["hydrodynamics"] = reading.hydrodynamics
    return {
        "name": f"{name}-{reading.tag}",
        "folder": name,
        "record": record,
        **duration,
        "fixed": fixed,
        "integrator": {
            "method": "auto",
            "rtol": reading.rtol,
            "atol": reading.rtol * 1e-2,
            "save_every": rigid_period_time() / FRAMES_PER_PERIOD,
        },
        "axes": axes,
    }


def _run_grid(
    out_dir: str, spec: dict[str, Any], progress: bool = False
) -> dict[tuple, dict[str, Any]]:
    """Run (or resume) a spec under ``out_dir/runs/<folder>``; return records by axis values.

    The folder is the spec's name without the reading (``table2-equivalent`` -> ``table2``):
    runs are keyed by a hash of their parameters, so readings share one folder and a run
    two readings have in common is computed once. The folder's sweep table lists the
    last reading run there. Runs that did not finish ok are never reused (a rerun retries
    them), and any of them stops the result with the run's own message.
    """
    folder = Path(out_dir) / "runs" / spec["folder"]
    spec = {k: v for k, v in spec.items() if k != "folder"}  # not a sweep spec key
    sweep.run_sweep(spec, folder, progress=progress, retry_failed=True)
    names = list(spec["axes"])
    records = {}
    for run in sweep.expand(spec):
        rec = sweep.load_record(folder, run["run_id"])
        if rec is None or rec["status"] != "ok":
            status = None if rec is None else f"{rec['status']}: {rec['message']}"
            raise RuntimeError(
                f"run {run['params']} did not finish ok ({status}); "
                f"record: {folder}/runs/{run['run_id']}.json (rerunning the "
                "command retries it; a tighter rtol helps an unstable run)"
            )
        rec["summary"] = from_json_safe(rec["summary"])
        if rec.get("trajectory"):
            rec["trajectory_path"] = str(folder / rec["trajectory"])
        key = tuple(sweep.normalize_value(n, run["params"][n]) for n in names)
        records[key] = rec
    return records


def table2_spec(reading: Reading = DEFAULT_READING, quick: bool = False) -> dict[str, Any]:
    """The Table II sweep spec: C0 x k_b x flow, 20 rigid periods (quick: ``TABLE2_QUICK``,
    8 cells, 6 periods)."""
    s = TABLE2_QUICK if quick else TABLE2_FULL
    return _spec(s["name"], reading, s["axes"], {"periods": s["periods"]})


def table3_spec(reading: Reading = DEFAULT_READING, quick: bool = False) -> dict[str, Any]:
    """The Table III sweep spec: C0 x k_b, simple shear, strain 1000, trajectories kept
    (quick: ``TABLE3_QUICK``, 5 periods)."""
    s = TABLE3_QUICK if quick else TABLE3_FULL
    # simple shear at unit rate: time = strain
    duration = s["periods"] * rigid_period_time() if "periods" in s else s["strain"]
    return _spec(s["name"], reading, s["axes"], {"time": duration}, "trajectory")


def _first(values: Any) -> float | None:
    """First entry; None for a run without XZ crossings (too short, or parked on Z)."""
    return float(values[0]) if len(values) else None


def _last(values: Any) -> float | None:
    """Last entry; None for a run without XZ crossings."""
    return float(values[-1]) if len(values) else None


def _matches_drift(paper: str | None, ours: str) -> bool | None:
    return None if paper is None else ours in PAPER_DRIFT_MATCHES[paper]


def _trajectory(path: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(times, positions (T, N, 3), XZ crossing times) of a stored run (one file read)."""
    from fibersim.io.h5md import read_trajectory

    traj = read_trajectory(path)
    return (
        np.asarray(traj["position"]["time"], float),
        np.asarray(traj["position"]["value"], float),
        np.asarray(traj["summary"]["crossing_times"], float),
    )


# ---------------------------------------------------------------------------------------
# Table II: drift direction
# ---------------------------------------------------------------------------------------
def table2_cells(
    out_dir: str, reading: Reading = DEFAULT_READING, quick: bool = False
) -> list[dict[str, Any]]:
    """One dict per Table II cell: parameters, our drift and rate, the paper's symbol."""
    records = _run_grid(out_dir, table2_spec(reading, quick))
    cells = []
    for (c0, kb, flow), rec in records.items():
        paper, source = PAPER_TABLE2[flow, c0, kb]
        s = rec["summary"]
        cells.append(
            {
                "flow": flow,
                "orbit_constant": c0,
                "bending_stiffness": kb,
                "drift": s["drift"],
                "rate_deg_per_period": s["drift_rate_deg_per_period"],
                "rock_angle_first_deg": _first(s["rock_angles_deg"]),
                "rock_angle_last_deg": _last(s["rock_angles_deg"]),
                "classification": s["classification"],
                "paper": paper,
                "paper_source": source,
                "agrees": _matches_drift(paper, s["drift"]),
                "rock_angles_deg": s["rock_angles_deg"],
                "periods": s["periods"],
                "rigid_period": s["rigid_period"],
                "cpu_time_s": rec.get("cpu_time_s"),
            }
        )
    return cells


def agreement(cells: list[dict[str, Any]]) -> dict[str, Any]:
    """Counts of cells agreeing with the paper: all legible cells and the prose-backed ones."""
    legible = [c for c in cells if c["agrees"] is not None]
    text = [c for c in legible if c["paper_source"] == "text"]
    return {
        "matching": sum(bool(c["agrees"]) for c in legible),
        "compared": len(legible),
        "matching_text": sum(bool(c["agrees"]) for c in text),
        "compared_text": len(text),
        "cells": len(cells),
    }


def compute_table2(job: Job) -> dict[str, Any]:
    """The Table II cells of the job's reading and grid, with the agreement counts."""
    cells = table2_cells(job.out_dir, job.reading, job.quick)
    flows = [f for f in FLOWS if any(c["flow"] == f for c in cells)]
    return {
        "cells": cells,
        "flows": flows,
        "reading": job.reading,
        "quick": job.quick,
        "agreement": agreement(cells),
        "per_flow": {f: agreement([c for c in cells if c["flow"] == f]) for f in flows},
    }


# ---------------------------------------------------------------------------------------
# Table III and Figs. 13-17: classes of configurational dynamics
# ---------------------------------------------------------------------------------------
def period_labels(times: np.ndarray, positions: np.ndarray, last: int = LATE_PERIODS) -> list[str]:
    """Class of each of the ``last`` completed periods (``fibersim.science.periods``: two
    flips each, classed from the measures a person can check), oldest first."""
    return periods_of_trajectory(times, positions).labels()[-last:]


def table3_cells(
    out_dir: str, reading: Reading = DEFAULT_READING, quick: bool = False
) -> list[dict[str, Any]]:
    """One dict per Table III cell: our last-period class, late class, drift, the paper's."""
    records = _run_grid(out_dir, table3_spec(reading, quick))
    cells = []
    for (c0, kb, _flow), rec in records.items():
        times, pos, _ = _trajectory(rec["trajectory_path"])
        # classes come from the stored trajectory with the current per-period rule (the
        # summary's `classification` was computed by the window classifier of the run's day)
        labels = period_labels(times, pos)  # the late periods; the headline needs fewer
        last, held = (labels[-1] if labels else None), headline(labels)
        paper, source = PAPER_TABLE3.get((c0, kb), (None, "not in the quick grid"))
        s = rec["summary"]
        cells.append(
            {
                "orbit_constant": c0,
                "bending_stiffness": kb,
                "last_class": last,
                "headline_class": held,
                "late_labels": labels,
                "drift": s["drift"],
                "rock_angle_last_deg": _last(s["rock_angles_deg"]),
                "paper": sorted(paper) if paper else None,
                "paper_source": source,
                "agrees": None if paper is None else last in paper,
                "agrees_headline": None if paper is None else held in paper,
                "trajectory": rec["trajectory_path"],
            }
        )
    return cells


def _count(key: str, subset: list[dict[str, Any]]) -> tuple[int, int]:
    """(agreeing, compared) cells of ``subset`` by the boolean ``key`` (None: not compared)."""
    decided = [c for c in subset if c[key] is not None]
    return sum(bool(c[key]) for c in decided), len(decided)


def table3_agreement(cells: list[dict[str, Any]]) -> dict[str, dict[str, int]]:
    """Agreement of the last-period class, of the late class and without calibration cells."""
    independent = [
        c for c in cells if (c["orbit_constant"], c["bending_stiffness"]) not in CALIBRATION_CELLS
    ]
    matching, compared = _count("agrees", cells)
    return {
        "agreement": {"matching": matching, "compared": compared, "cells": len(cells)},
        "agreement_headline": dict(zip(("matching", "compared"), _count("agrees_headline", cells))),
        "agreement_independent": dict(zip(("matching", "compared"), _count("agrees", independent))),
    }


def compute_table3(job: Job) -> dict[str, Any]:
    """The Table III cells of the job's reading and grid, with the agreement counts."""
    cells = table3_cells(job.out_dir, job.reading, job.quick)
    return {"cells": cells, "reading": job.reading, "quick": job.quick, **table3_agreement(cells)}


def _example_spec(reading: Reading, quick: bool) -> dict[str, Any]:
    # one spec over the five cases would be a product; the examples share the table3 runs
    # where they can, so only the parabolic case is separate
    duration = {"time": 5 * rigid_period_time()} if quick else {"time": TABLE3_STRAIN}
    axes = {"orbit_constant": [0.5], "bending_stiffness": [20.0], "flow": ["parabolic"]}
    return _spec("fig14" + ("-quick" if quick else ""), reading, axes, duration, "trajectory")


def _last_half_period(path: str, what: str) -> tuple[np.ndarray, PeriodClass]:
    """The strip's frames (``periods.STRIP_SNAPSHOTS``) of a stored run's last completed half
    period and the last completed period's class."""
    times, pos, _ = _trajectory(path)
    tracker = periods_of_trajectory(times, pos)
    if not tracker.periods or tracker.last_half is None:
        raise RuntimeError(f"{what}: no completed period (fewer than three flips); run longer")
    return strip_frames(tracker.last_half), tracker.periods[-1]


def _gallery(
    table: dict[tuple[float, float], dict[str, Any]],
) -> list[tuple[str, float, float, np.ndarray]]:
    """One Table III run per class found, in ``LABELS`` order: (class, C0, k_b, frames)."""
    picks: dict[str, tuple[float, float]] = {}
    for (c0, kb), cell in sorted(table.items(), key=lambda kv: (kv[0][1], -kv[0][0])):
        if cell["last_class"] is not None and cell["last_class"] not in picks:
            picks[cell["last_class"]] = (c0, kb)
    out = []
    for label in (c for c in LABELS if c in picks):
        c0, kb = picks[label]
        frames, _ = _last_half_period(table[c0, kb]["trajectory"], f"class {label}")
        out.append((label, c0, kb, frames))
    return out


def compute_figs13_17(job: Job) -> dict[str, Any]:
    """The five examples (frames of the last half period, class of the last period) and one
    Table III run per class for the gallery."""
    table = {
        (c["orbit_constant"], c["bending_stiffness"]): c
        for c in table3_cells(job.out_dir, job.reading, job.quick)
    }
    extra = _run_grid(job.out_dir, _example_spec(job.reading, job.quick))
    examples = []
    for fig_name, paper_class, flow, c0, kb in EXAMPLES:
        if flow == "parabolic":
            path = extra[c0, kb, flow]["trajectory_path"]
        elif (c0, kb) in table:
            path = table[c0, kb]["trajectory"]
        else:  # the quick grid lacks this case
            continue
        frames, call = _last_half_period(path, fig_name)
        examples.append(
            {
                "figure": fig_name,
                "paper": paper_class,
                "flow": flow,
                "orbit_constant": c0,
                "bending_stiffness": kb,
                "frames": frames,
                "call": call,
            }
        )
    return {
        "examples": examples,
        "gallery": _gallery(table),
        "reading": job.reading,
        "quick": job.quick,
    }


# ---------------------------------------------------------------------------------------
# Figs. 10-12: trajectories, rock angle and period against time
# ---------------------------------------------------------------------------------------
def compute_fig10(job: Job) -> dict[str, Any]:
    """The two Fig. 10 runs: end-to-end vectors (upper hemisphere), rock angles and drift."""
    periods = job.settings["periods"]
    records = [
        _run_grid(
            job.out_dir,
            _spec(
                job.settings["name"],
                job.reading,
                {"orbit_constant": [c0], "bending_stiffness": [kb], "flow": ["shear"]},
                {"periods": periods},
                "trajectory",
            ),
        )[c0, kb, "shear"]
        for c0, kb in FIG10_CASES
    ]
    cases = []
    for (c0, kb), rec in zip(FIG10_CASES, records):
        times, pos, _ = _trajectory(rec["trajectory_path"])
        p = end_to_end(pos)
        p *= np.sign(p[:, 2:3] + 1e-300)  # sign-free axis: the upper hemisphere (Z >= 0)
        lam = rec["summary"]["rock_angles_deg"]
        cases.append(
            {
                "orbit_constant": c0,
                "bending_stiffness": kb,
                "times": times,
                "p": p,
                "rock_angle_first_deg": _first(lam),
                "rock_angle_last_deg": _last(lam),
                "drift": rec["summary"]["drift"],
                "rate_deg_per_period": rec["summary"]["drift_rate_deg_per_period"],
            }
        )
    return {"cases": cases, "periods": periods}


def _fig11_runs(
    out_dir: str, reading: Reading, quick: bool
) -> dict[tuple[str, float, float], dict[str, Any]]:
    """The Table II runs of the Fig. 11/12 panels, plus the stiff k_b* = 2500 references."""
    if quick:
        kbs = [30.0, RIGID_STIFFNESS]
        grid = _run_grid(
            out_dir,
            _spec(
                "fig11-quick",
                reading,
                {"orbit_constant": [math.inf, 0.1], "bending_stiffness": kbs, "flow": ["shear"]},
                {"periods": 4.0},
            ),
        )
        return {(flow, c0, kb): rec for (c0, kb, flow), rec in grid.items()}
    runs = {
        (flow, c0, kb): rec
        for (c0, kb, flow), rec in _run_grid(out_dir, table2_spec(reading)).items()
    }
    for flow, orbits in FIG11_CASES.items():
        spec = _spec(
            "fig11-rigid",
            reading,
            {
                "orbit_constant": list(orbits) + [math.inf],
                "bending_stiffness": [RIGID_STIFFNESS],
                "flow": [flow],
            },
            {"periods": TABLE2_PERIODS},
        )
        runs.update({(f, c0, kb): rec for (c0, kb, f), rec in _run_grid(out_dir, spec).items()})
    return runs


def _series(
    runs: dict[tuple[str, float, float], dict[str, Any]],
    flow: str,
    c0: float,
    key: str,
    step: float,
) -> list[tuple[float, dict, np.ndarray, np.ndarray]]:
    """Summary series ``key`` of every stiffness of one (flow, C0) panel against periods
    (``step`` periods per entry: 0.5 for crossings, 1 for periods): (k_b, record, x, y),
    by increasing k_b."""
    out = []
    for (f, c, kb), rec in sorted(runs.items(), key=lambda kv: kv[0][2]):
        if f != flow or c != c0:
            continue
        y = np.asarray(rec["summary"][key], float)
        out.append((kb, rec, step * (np.arange(y.size) + 1), y))
    return out


def compute_fig11(job: Job) -> dict[str, Any]:
    """Rock angle at every crossing per panel (flow, C0) and stiffness, with the drift."""
    runs = _fig11_runs(job.out_dir, job.reading, job.quick)
    panels = []
    for flow, c0 in job.settings["panels"]:
        panels.append(
            {
                "flow": flow,
                "orbit_constant": c0,
                "series": _series(runs, flow, c0, "rock_angles_deg", 0.5),
            }
        )
    return {"panels": panels}


def compute_fig12(job: Job) -> dict[str, Any]:
    """Period against periods per panel, the C0 = inf panels of every flow run, the mean of
    the last ``LATE_PERIODS`` periods at C0 = inf and the rigid chain's period."""
    runs = _fig11_runs(job.out_dir, job.reading, job.quick)
    flows = sorted({f for f, _, _ in runs}, key=FLOWS.index)
    keys = [(f, c) for f, c in job.settings["panels"] if c != math.inf]
    keys += [(f, math.inf) for f in flows]
    panels: list[dict[str, Any]] = []
    late: dict[str, dict[float, float]] = {f: {} for f in flows}
    for flow, c0 in keys:
        series = _series(runs, flow, c0, "periods", 1.0)
        for kb, _rec, _x, periods in series:
            if c0 == math.inf and periods.size:
                late[flow][kb] = float(periods[-LATE_PERIODS:].mean())
        panels.append({"flow": flow, "orbit_constant": c0, "series": series})
    return {
        "panels": panels,
        "flows": flows,
        "late": late,
        "late_periods": LATE_PERIODS,
        "rigid": rigid_period_time(),
    }


# ---------------------------------------------------------------------------------------
# Sensitivity study
# ---------------------------------------------------------------------------------------
def compute_sensitivity(job: Job) -> dict[str, Any]:
    """Tables II and III under each reading of ``settings["readings"]`` (plus the job's own
    reading when it is not the default: the curvature factor of the command line)."""
    readings = tuple(job.settings["readings"])
    if job.reading != DEFAULT_READING:
        readings += (job.reading,)
    results: dict[str, Any] = {}
    t2: dict[str, dict[tuple, str]] = {}
    t3: dict[str, dict[tuple, str | None]] = {}
    for reading in readings:
        cells2 = table2_cells(job.out_dir, reading, job.quick)
        cells3 = table3_cells(job.out_dir, reading, job.quick)
        a2, a3 = (
            agreement(cells2),
            {
                "matching": sum(bool(c["agrees"]) for c in cells3 if c["agrees"] is not None),
                "compared": sum(c["agrees"] is not None for c in cells3),
            },
        )
        results[reading.tag] = {
            "reading": asdict(reading),
            "table2": a2,
            "table3": a3,
            "cpu_time_s": sum(c["cpu_time_s"] or 0.0 for c in cells2),
        }
        t2[reading.tag] = {
            (c["flow"], c["orbit_constant"], c["bending_stiffness"]): c["drift"] for c in cells2
        }
        t3[reading.tag] = {
            (c["orbit_constant"], c["bending_stiffness"]): c["last_class"] for c in cells3
        }
    return {
        "results": results,
        "table2": t2,
        "table3": t3,
        "tags": [r.tag for r in readings],
        "default": asdict(DEFAULT_READING),
    }


# ---------------------------------------------------------------------------------------
# The specs and the Python entry points
# ---------------------------------------------------------------------------------------
_READINGS = frozenset(READING_OPTIONS)
_FIG11_PANELS = tuple((flow, c0) for flow, orbits in FIG11_CASES.items() for c0 in orbits)
FIG10 = Reproduction(
    "fig10",
    compute_fig10,
    write.write_fig10,
    quick={"name": "fig10-quick", "periods": 6.0},
    full={"name": "fig10", "periods": TABLE2_PERIODS},
    reading_options=_READINGS,
)
FIG11 = Reproduction(
    "fig11",
    compute_fig11,
    write.write_fig11,
    quick={"panels": (("shear", 0.1), ("shear", math.inf))},
    full={"panels": _FIG11_PANELS},
    reading_options=_READINGS,
)
FIG12 = Reproduction(
    "fig12",
    compute_fig12,
    write.write_fig12,
    quick=FIG11.quick,
    full=FIG11.full,
    reading_options=_READINGS,
)
TABLE2 = Reproduction(
    "table2",
    compute_table2,
    write.write_table2,
    quick=TABLE2_QUICK,
    full=TABLE2_FULL,
    reading_options=_READINGS,
)
TABLE3 = Reproduction(
    "table3",
    compute_table3,
    write.write_table3,
    quick=TABLE3_QUICK,
    full=TABLE3_FULL,
    reading_options=_READINGS,
)
FIGS13_17 = Reproduction(
    "figs13-17", compute_figs13_17, write.write_figs13_17, reading_options=_READINGS
)  # the Table III runs and Fig. 14's
SENSITIVITY = Reproduction(
    "sensitivity",
    compute_sensitivity,
    write.write_sensitivity,
    quick={"readings": SENSITIVITY_READINGS},
    full={"readings": SENSITIVITY_READINGS},
    paper=False,
    reading_options=frozenset({"intrinsic_curvature_deg"}),
)
SPECS = (FIG10, FIG11, FIG12, TABLE2, TABLE3, FIGS13_17, SENSITIVITY)
"""The flexible results and the sensitivity study, in the paper's order."""


def fig10(
    out_dir: str,
    quick: bool = False,
    reading: Reading = DEFAULT_READING,
    session: Session | None = None,
) -> dict[str, Any]:
    """Unit end-to-end vector on the unit sphere: C0 = 0.2, k_b* = 30 and C0 = 0.05, k_b* = 20.

    Returns per case the first and last rock angles and the drift.
    """
    return FIG10.run(out_dir, quick, reading, session)


def fig11(
    out_dir: str,
    quick: bool = False,
    reading: Reading = DEFAULT_READING,
    session: Session | None = None,
) -> dict[str, Any]:
    """Rock angle lambda_xz at every XZ crossing against periods, per stiffness and flow.

    Returns {panel: {k_b: drift, rate, first/last angle}}.
    """
    return FIG11.run(out_dir, quick, reading, session)


def fig12(
    out_dir: str,
    quick: bool = False,
    reading: Reading = DEFAULT_READING,
    session: Session | None = None,
) -> dict[str, Any]:
    """Orbit period against periods with the rigid value; the C0 = inf trend in k_b*.

    Returns ``inf_late_periods`` {flow: {k_b: mean of the last 5 periods}} and
    ``rigid_period`` (the closed-form rigid chain's Jeffery period), plus the panels.
    """
    return FIG12.run(out_dir, quick, reading, session)


def table2(
    out_dir: str,
    quick: bool = False,
    reading: Reading = DEFAULT_READING,
    session: Session | None = None,
) -> dict[str, Any]:
    """Table II: drift direction for every C0 x k_b, simple (parabolic) shear, 20 periods.

    Returns ``agreement`` (see ``agreement``), per-flow counts and the ``cells``.
    """
    return TABLE2.run(out_dir, quick, reading, session)


def table3(
    out_dir: str,
    quick: bool = False,
    reading: Reading = DEFAULT_READING,
    session: Session | None = None,
) -> dict[str, Any]:
    """Table III: class of the dynamics, simple shear, to a strain of 1000.

    Returns ``agreement`` (the class of the last completed period, ``science.periods``),
    ``agreement_headline`` (the class of all of the last three periods, else "changing"),
    ``agreement_independent`` (without the calibration cells) and the ``cells``.
    """
    return TABLE3.run(out_dir, quick, reading, session)


def figs13_17(
    out_dir: str,
    quick: bool = False,
    reading: Reading = DEFAULT_READING,
    session: Session | None = None,
) -> dict[str, Any]:
    """The paper's five snapshot strips: YZ, XZ and XY projections over the last half period.

    Writes ``fig13.png`` ... ``fig17.png`` and ``figs13-17.md`` with each case's class,
    confidence and deciding features. Returns ``{fig: {"paper", "ours", ...}}``.
    """
    return FIGS13_17.run(out_dir, quick, reading, session)


def sensitivity(
    out_dir: str,
    quick: bool = False,
    readings: tuple[Reading, ...] = SENSITIVITY_READINGS,
    session: Session | None = None,
) -> dict[str, Any]:
    """Tables II and III under each reading; agreement with the paper per reading.

    Writes ``sensitivity.md`` / ``.csv``: the counts per reading, and every cell whose
    drift or class changes with the reading. Returns {tag: counts}.
    """
    return SENSITIVITY.run(out_dir, quick, DEFAULT_READING, session, readings=readings)

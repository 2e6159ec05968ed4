"""The paper's flexible-fiber results (Sec. III C): ``fibersim reproduce NAME --out DIR``.

NAME is one of ``fig10``, ``fig11``, ``fig12``, ``table2``, ``table3``, ``figs13-17`` or
``sensitivity``. Each writes its chart(s), ``NAME.csv`` and ``NAME.md`` (the comparison
with the paper) into DIR atomically (outputs listed in docs/CLI.md), and returns a dict of
the measured numbers; each takes ``reading=`` (a ``Reading``, default ``DEFAULT_READING``).
The runs go through the sweep runner (``fibersim.sweep``) into ``DIR/runs/<result>/``: they
use all cores, every finished run is stored at once, and an interrupted reproduction resumes
where it stopped (runs are keyed by a hash of their parameters, so a rerun recomputes
nothing that finished ok).

Standard fiber (paper Sec. III C): N = 15, kappa1 = kappa2 = 0.1, k_t/k_b = 2/3, F0 = 1,
H = 25, unbounded, started straight in the XZ plane on orbit C0. Everything is
dimensionless; periods are strain units; "periods" on plot axes count rotations (two XZ
crossings each). The reading of the paper's scanned Tables II and III, every choice and
every disagreement are in docs/VALIDATION.md ("Flexible fibers").
"""

from __future__ import annotations

import math
import os
from collections import Counter
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fibersim.io.atomic import save_figure, write_text
from fibersim.io.jsonsafe import from_json_safe
from fibersim.model import initial
from fibersim.params import HYDRODYNAMICS, FiberParams
from fibersim.science.classify import classify_window
from fibersim.science.orbits import end_to_end, fmt_orbit
from fibersim.studies import sweep
from fibersim.studies.plot import DRIFT_STYLE
from fibersim.studies.reproduce_core import FIGURE_DPI, write_rounded_csv
from fibersim.studies.reproduce_core import check_out_dir as _check_out
from fibersim.studies.reproduce_core import markdown_table as _md_table
from fibersim.studies.reproduce_core import pyplot as _plt

# ---------------------------------------------------------------------------------------
# The paper's grids and its results, as read from the scan
# ---------------------------------------------------------------------------------------
STANDARD_FIBER: dict[str, Any] = {
    "beads": 15, "kappa1": 0.1, "kappa2": 0.1, "twist_ratio": 2.0 / 3.0,
    "repulsion_strength": 1.0, "channel_height": 25.0, "initial": "orbit"}
"""Fixed parameters of every flexible run (sweep parameter names)."""

TABLE2_ORBITS = (math.inf, 0.5, 0.2, 0.1, 0.06, 0.05, 0.01)
TABLE2_STIFFNESSES = (10.0, 20.0, 30.0, 50.0, 70.0, 100.0)
TABLE2_PERIODS = 20.0
TABLE3_ORBITS = (0.1, 0.2, 0.5, math.inf)
TABLE3_STIFFNESSES = (10.0, 20.0, 30.0, 50.0, 70.0, 100.0, 200.0)
TABLE3_STRAIN = 1000.0
FLOWS = ("shear", "parabolic")
RIGID_STIFFNESS = 2500.0
FRAMES_PER_PERIOD = 100
"""Saved frames per rigid period: the classifier's window (one period) gets ~100 frames."""
LATE_PERIODS = 5
"""Table III: the class is also taken as the most frequent label of the last 5 periods."""

UP, DOWN, FLAT = "larger", "smaller", "none"
PAPER_SYMBOL = {d: DRIFT_STYLE[d][1] for d in (UP, DOWN, FLAT)}
PAPER_DRIFT_MATCHES = {UP: {"larger"}, DOWN: {"smaller"}, FLAT: {"none", "intermediate"}}
"""The paper's three Table II symbols and the ``drift`` values each one covers: its
cross means "settled in an intermediate orbit, or no drift occurred (C = inf)"."""


def _paper_table2() -> dict[tuple[str, float, float], tuple[str | None, str]]:
    """(flow, C0, k_b) -> (paper symbol or None if illegible, source of the reading).

    ``text``: stated in the paper's prose (Sec. III C 1), which the scan keeps intact.
    ``scan``: only the table cell, read from a damaged scan (docs/VALIDATION.md).
    """
    cells: dict[tuple[str, float, float], tuple[str | None, str]] = {}
    for flow in FLOWS:
        for c0 in TABLE2_ORBITS:
            for kb in TABLE2_STIFFNESSES:
                if c0 == math.inf:  # every C0 = inf cell reads x(x)
                    cells[flow, c0, kb] = (FLAT, "scan" if kb > 50 else "text")
                elif kb <= 50:
                    # "For k_b <= 50 in simple shear ... for C0 <= 0.06 smaller, for C0 >= 0.1
                    # larger"; parabolic: "C0 <= 0.1 smaller, C0 >= 0.2 larger"
                    split = 0.1 if flow == "shear" else 0.2
                    cells[flow, c0, kb] = (UP if c0 >= split else DOWN, "text")
                else:
                    cells[flow, c0, kb] = (None, "illegible")
    # the legible k_b = 70, 100 cells of the scan: "xX(1)" and "1" (C0 = 0.5), "LX)" and
    # "T" (0.1). C0 = 0.2's lone "m" is left out: elsewhere "m" is the parenthesised
    # (parabolic) up-arrow, so the simple-shear symbol is lost. The small-C0 rows keep only
    # down-arrow fragments.
    legible = {("shear", 0.5, 70.0): FLAT, ("parabolic", 0.5, 70.0): DOWN,
               ("shear", 0.5, 100.0): DOWN,
               ("shear", 0.1, 70.0): DOWN, ("parabolic", 0.1, 70.0): FLAT,
               ("shear", 0.1, 100.0): UP}
    for key, symbol in legible.items():
        cells[key] = (symbol, "scan")
    return cells


def _paper_table3() -> dict[tuple[float, float], tuple[frozenset[str] | None, str]]:
    """(C0, k_b) -> (classes the paper gives, source); None: the paper lists no class.

    From the prose and figure captions (Sec. III C 3), with the table's cells where the
    scan is legible: C0 = inf is 3C1 up to k_b = 50 ("a gradual transition from the
    latter [3C1] to the former [3A] as k_b increases from about 50 to 70"; 50 accepts
    both) and 3A for 70-200; orbits drifting to larger C are 3C2 for k_b = 10, 20, 30
    ("Very flexible fibers ... S-loop turns", Fig. 15: k_b = 10, C0 = 0.5), 3B near 50
    (Fig. 16: k_b = 50, C0 = 0.5; the table's 3B row also lists 30 under C0 = 0.1), and
    Group 2 for k_b = 70 settling at intermediate orbits (the table's "2: 70, 70",
    placed under C0 = 0.2 and 0.5).
    """
    cells: dict[tuple[float, float], tuple[frozenset[str] | None, str]] = {}
    for kb in TABLE3_STIFFNESSES:
        inf_class = {"3C1"} if kb < 50 else {"3C1", "3A"} if kb == 50 else {"3A"}
        cells[math.inf, kb] = (frozenset(inf_class), "text")
        for c0 in (0.1, 0.2, 0.5):
            if kb <= 30:
                classes, source = {"3C2"}, "text"
            elif kb == 50:
                classes, source = {"3B"}, "text"
            elif kb == 70 and c0 in (0.2, 0.5):
                classes, source = {"2"}, "scan"
            else:
                classes, source = None, "not classified"
            cells[c0, kb] = (frozenset(classes) if classes else None, source)
    cells[0.1, 30.0] = (frozenset({"3B", "3C2"}), "scan")
    # the table's 3A row runs "70 - 200", the text: "Stiffer fibers (k_b* = 200) rotate like
    # rigid rods when C0 = inf": both readings are accepted
    cells[math.inf, 200.0] = (frozenset({"3A", "rigid"}), "text")
    return cells


PAPER_TABLE2 = _paper_table2()
PAPER_TABLE3 = _paper_table3()

CALIBRATION_CELLS: dict[tuple[float, float], str] = {
    (math.inf, 50.0): "end-turn threshold (3A vs 3C1) placed from the paper's 50-to-70 "
                      "transition; the cell accepts 3A or 3C1",
    (math.inf, 70.0): "end-turn threshold placed so that this cell (and Fig. 13) is 3A",
    (math.inf, 200.0): "reading chosen to accept 3A or rigid (table vs text)",
    (0.2, 10.0): "out-of-plane threshold OUT_OF_PLANE_Z set just below this S-loop run's 0.45",
}
"""Table III cells a classifier threshold or a lenient reading was tuned on
(``fibersim.science.classify``, docs/CLASSIFY.md): counted apart, so that the independent
agreement is visible. Fig. 13 (C0 = inf, k_b* = 70) is the same run as (inf, 70)."""


# ---------------------------------------------------------------------------------------
# Readings of the model (the sensitivity study's factors) and the runs
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Reading:
    """The choices the paper leaves open, as sweep parameters.

    Attributes
    ----------
    c0_mapping : {"equivalent", "nominal"}
        Aspect ratio that maps C0 to the start angle: the chain's rigid equivalent
        one (closed form) or the nominal ``a_r`` (docs/MODEL_CHOICES.md).
    twist_definition : {"projection", "swing-twist"}
        The paper's projection twist angle, or the energy-consistent one.
    neighbour_repulsion : bool
        Repulsion between neighbouring beads of the chain.
    rtol : float
        Integrator tolerance (``atol = rtol / 100``).
    intrinsic_curvature_deg : float
        A permanent curvature of the fiber, degrees per joint, bent towards +Y at the start
        (azimuth 0; docs/MODEL.md). 0, the default: the paper's straight fiber. Not an open
        choice of the paper but an imperfection (docs/VALIDATION.md, "Imperfect fibers").
    hydrodynamics : {"free-draining", "rpy"}
        Bead-bead hydrodynamic interactions (``ModelParams.hydrodynamics``): the paper's
        free-draining beads (default) or the Rotne-Prager-Yamakawa mobility. Not an open
        choice of the paper but the question it ends with (docs/VALIDATION.md,
        "Hydrodynamic interactions").
    """

    c0_mapping: str = "nominal"
    twist_definition: str = "projection"
    neighbour_repulsion: bool = False
    rtol: float = 1e-6
    intrinsic_curvature_deg: float = 0.0
    hydrodynamics: str = "free-draining"

    def __post_init__(self) -> None:
        if self.hydrodynamics not in HYDRODYNAMICS:
            raise ValueError(f"hydrodynamics must be one of {HYDRODYNAMICS}, "
                             f"got {self.hydrodynamics!r}")
        deg = float(self.intrinsic_curvature_deg)
        if not (math.isfinite(deg) and abs(deg) <= 90.0):
            raise ValueError(f"intrinsic-curvature must be in [-90, 90] degrees per joint, "
                             f"got {self.intrinsic_curvature_deg!r}")
        object.__setattr__(self, "intrinsic_curvature_deg", deg)

    @property
    def tag(self) -> str:
        """Short name of the reading, e.g. ``default`` or ``equivalent``."""
        diffs = [f"{k}={v}" for k, v in asdict(self).items()
                 if v != getattr(DEFAULT_READING, k)]
        if not diffs:
            return "default"
        return "_".join(d.replace("c0_mapping=", "").replace("twist_definition=", "")
                        .replace("neighbour_repulsion=True", "neighbour")
                        .replace("intrinsic_curvature_deg=", "curved")
                        .replace("hydrodynamics=", "")
                        .replace("rtol=", "rtol") for d in diffs)


DEFAULT_READING = Reading()
"""The reading that reproduces Tables II and III best (the sensitivity study,
docs/VALIDATION.md): nominal C0 mapping, the paper's projection twist, no neighbour
repulsion, rtol 1e-6 (at 1e-5 the integration error alone drifts a stiff fiber by
0.02-0.03 deg of lambda_xz per period, half the 0.05 deg/period drift threshold)."""
SENSITIVITY_READINGS = (
    DEFAULT_READING,
    Reading(c0_mapping="equivalent"),
    Reading(twist_definition="swing-twist"),
    Reading(neighbour_repulsion=True),
    Reading(rtol=1e-5),
    Reading(rtol=1e-4),
)
"""The default plus one factor changed at a time (open choices (a)-(d), docs/VALIDATION.md)."""


def _fiber() -> FiberParams:
    return FiberParams(beads=15, kappa1=0.1, kappa2=0.1, bending_stiffness=1.0)


def rigid_period_time() -> float:
    """Jeffery period of the standard chain's rigid equivalent aspect ratio [strain]."""
    return initial.rigid_period(_fiber())


def _spec(name: str, reading: Reading, axes: dict[str, list[Any]], duration: dict[str, float],
          record: str = "summary") -> dict[str, Any]:
    fixed = dict(STANDARD_FIBER)
    fixed.update(c0_mapping=reading.c0_mapping, twist_definition=reading.twist_definition,
                 neighbour_repulsion=reading.neighbour_repulsion)
    if reading.intrinsic_curvature_deg:  # only then: the straight runs keep their ids
        fixed["intrinsic_curvature"] = math.radians(reading.intrinsic_curvature_deg)
    if reading.hydrodynamics != "free-draining":  # likewise: free-draining ids unchanged
        fixed["hydrodynamics"] = reading.hydrodynamics
    return {"name": f"{name}-{reading.tag}", "folder": name, "record": record, **duration,
            "fixed": fixed,
            "integrator": {"method": "auto", "rtol": reading.rtol, "atol": reading.rtol * 1e-2,
                           "save_every": rigid_period_time() / FRAMES_PER_PERIOD},
            "axes": axes}


def _run_grid(out_dir: str, spec: dict[str, Any], progress: bool = False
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
            raise RuntimeError(f"run {run['params']} did not finish ok ({status}); "
                               f"record: {folder}/runs/{run['run_id']}.json (rerunning the "
                               "command retries it; a tighter rtol helps an unstable run)")
        rec["summary"] = from_json_safe(rec["summary"])
        if rec.get("trajectory"):
            rec["trajectory_path"] = str(folder / rec["trajectory"])
        key = tuple(sweep.normalize_value(n, run["params"][n]) for n in names)
        records[key] = rec
    return records


def table2_spec(reading: Reading = DEFAULT_READING, quick: bool = False) -> dict[str, Any]:
    """The Table II grid: C0 x k_b x flow, 20 rigid periods (quick: 8 cells, 6 periods).

    The quick grid holds cells that agree with the paper and the documented disagreement
    of simple shear at C0 = 0.1 (docs/VALIDATION.md), so that a change that fixes or
    breaks either is seen.
    """
    if quick:
        axes = {"orbit_constant": [math.inf, 0.5, 0.1, 0.05], "bending_stiffness": [30.0, 70.0],
                "flow": ["shear"]}
        return _spec("table2-quick", reading, axes, {"periods": 6.0})
    axes = {"orbit_constant": list(TABLE2_ORBITS),
            "bending_stiffness": list(TABLE2_STIFFNESSES), "flow": list(FLOWS)}
    return _spec("table2", reading, axes, {"periods": TABLE2_PERIODS})


def table3_spec(reading: Reading = DEFAULT_READING, quick: bool = False) -> dict[str, Any]:
    """The Table III grid: C0 x k_b, simple shear, strain 1000, trajectories kept.

    The quick grid (5 periods) holds agreeing cells and the documented disagreement at
    C0 = 0.5, k_b* = 50 (the paper's U-turn, which a straight fiber does not make).
    """
    if quick:
        axes = {"orbit_constant": [math.inf, 0.5], "bending_stiffness": [20.0, 50.0, 200.0],
                "flow": ["shear"]}
        return _spec("table3-quick", reading, axes, {"time": 5 * rigid_period_time()},
                     "trajectory")
    axes = {"orbit_constant": list(TABLE3_ORBITS),
            "bending_stiffness": list(TABLE3_STIFFNESSES), "flow": ["shear"]}
    # simple shear at unit rate: time = strain
    return _spec("table3", reading, axes, {"time": TABLE3_STRAIN}, "trajectory")


def _first(values: Any) -> float | None:
    """First entry; None for a run without XZ crossings (too short, or parked on Z)."""
    return float(values[0]) if len(values) else None


def _last(values: Any) -> float | None:
    """Last entry; None for a run without XZ crossings."""
    return float(values[-1]) if len(values) else None


def _deg(x: float | None, fmt: str = ".2f") -> str:
    """An angle for a table or title; "-" when there is none (never "nan")."""
    return "-" if x is None else format(x, fmt)


def _matches_drift(paper: str | None, ours: str) -> bool | None:
    return None if paper is None else ours in PAPER_DRIFT_MATCHES[paper]










# ---------------------------------------------------------------------------------------
# Table II: drift direction
# ---------------------------------------------------------------------------------------
def table2_cells(out_dir: str, reading: Reading = DEFAULT_READING, quick: bool = False
                 ) -> list[dict[str, Any]]:
    """One dict per Table II cell: parameters, our drift and rate, the paper's symbol."""
    spec = table2_spec(reading, quick)
    records = _run_grid(out_dir, spec)
    cells = []
    for (c0, kb, flow), rec in records.items():
        paper, source = PAPER_TABLE2[flow, c0, kb]
        s = rec["summary"]
        cells.append({"flow": flow, "orbit_constant": c0, "bending_stiffness": kb,
                      "drift": s["drift"], "rate_deg_per_period": s["drift_rate_deg_per_period"],
                      "rock_angle_first_deg": _first(s["rock_angles_deg"]),
                      "rock_angle_last_deg": _last(s["rock_angles_deg"]),
                      "classification": s["classification"], "paper": paper,
                      "paper_source": source, "agrees": _matches_drift(paper, s["drift"]),
                      "rock_angles_deg": s["rock_angles_deg"], "periods": s["periods"],
                      "rigid_period": s["rigid_period"], "cpu_time_s": rec.get("cpu_time_s")})
    return cells


def agreement(cells: list[dict[str, Any]]) -> dict[str, Any]:
    """Counts of cells agreeing with the paper: all legible cells and the prose-backed ones."""
    legible = [c for c in cells if c["agrees"] is not None]
    text = [c for c in legible if c["paper_source"] == "text"]
    return {"matching": sum(bool(c["agrees"]) for c in legible), "compared": len(legible),
            "matching_text": sum(bool(c["agrees"]) for c in text), "compared_text": len(text),
            "cells": len(cells)}


def _drift_label(direction: str) -> str:
    return DRIFT_STYLE[direction][1]


def table2(out_dir: str, quick: bool = False, reading: Reading = DEFAULT_READING
           ) -> dict[str, Any]:
    """Table II: drift direction for every C0 x k_b, simple (parabolic) shear, 20 periods.

    Returns ``agreement`` (see ``agreement``), per-flow counts and the ``cells``.
    """
    out_dir = _check_out(out_dir)
    cells = table2_cells(out_dir, reading, quick)
    by = {(c["flow"], c["orbit_constant"], c["bending_stiffness"]): c for c in cells}
    orbits = sorted({c["orbit_constant"] for c in cells}, reverse=True)
    kbs = sorted({c["bending_stiffness"] for c in cells})
    flows = [f for f in FLOWS if any(c["flow"] == f for c in cells)]

    def cell_text(flow: str, c0: float, kb: float) -> str:
        c = by[flow, c0, kb]
        ours = f"{_drift_label(c['drift'])} {c['rate_deg_per_period']:+.2f}"
        paper = PAPER_SYMBOL[c["paper"]] if c["paper"] else "?"
        mark = "" if c["agrees"] is None else (" ok" if c["agrees"] else " **no**")
        return f"{ours} / {paper}{mark}"

    md = [f"# Table II: drift of the orbit (reading: {reading.tag}, "
          f"{'quick' if quick else 'full'})\n",
          "Each cell: our drift (arrow) and rate [deg of lambda_xz per period] / the "
          "paper's symbol; ok or **no** where the paper's cell is legible, ? where it is not. "
          "\u2191 larger C, \u2193 smaller C, \u00d7 none (paper: none or settled), "
          "\u2194 settled at an intermediate orbit (counts as the paper's \u00d7).\n"]
    for flow in flows:
        md.append(f"\n## {'simple' if flow == 'shear' else flow} shear\n")
        md.append(_md_table(["C0 \\ k_b*"] + [f"{k:g}" for k in kbs],
                            [[fmt_orbit(c0)] + [cell_text(flow, c0, kb) for kb in kbs]
                             for c0 in orbits]))
    counts = agreement(cells)
    per_flow = {f: agreement([c for c in cells if c["flow"] == f]) for f in flows}
    md.append(f"\n**Agreement: {counts['matching']} / {counts['compared']} legible cells** "
              f"({counts['matching_text']} / {counts['compared_text']} of the cells the "
              f"paper's text states); "
              + "; ".join(f"{f}: {v['matching']} / {v['compared']}" for f, v in per_flow.items())
              + f". {counts['cells'] - counts['compared']} cells are illegible in the scan.\n")
    write_text(os.path.join(out_dir, "table2.md"), "\n".join(md) + "\n")
    header = ["flow", "orbit_constant", "bending_stiffness", "drift", "rate_deg_per_period",
              "rock_angle_first_deg", "rock_angle_last_deg", "classification", "paper",
              "paper_source", "agrees"]
    write_rounded_csv(os.path.join(out_dir, "table2.csv"), header,
              [[c[h] if c[h] is not None else "" for h in header] for c in cells])
    _grid_png(os.path.join(out_dir, "table2.png"), cells, flows, orbits, kbs)
    return {"agreement": counts, "per_flow": per_flow, "cells": cells, "reading": asdict(reading)}


def _grid_png(path: str, cells: list[dict[str, Any]], flows: list[str], orbits: list[float],
              kbs: list[float]) -> None:
    plt = _plt()
    fig, axes = plt.subplots(1, len(flows), figsize=(4.2 * len(flows), 0.55 * len(orbits) + 1.4),
                             squeeze=False)
    by = {(c["flow"], c["orbit_constant"], c["bending_stiffness"]): c for c in cells}
    for ax, flow in zip(axes[0], flows):
        for i, c0 in enumerate(orbits):
            for j, kb in enumerate(kbs):
                c = by[flow, c0, kb]
                ax.add_patch(plt.Rectangle((j, i), 1, 1, color=DRIFT_STYLE[c["drift"]][0]))
                paper = PAPER_SYMBOL[c["paper"]] if c["paper"] else "?"
                edge = "none" if c["agrees"] is None else ("#1a9850" if c["agrees"] else "k")
                ax.text(j + 0.5, i + 0.5, f"{_drift_label(c['drift'])} ({paper})",
                        ha="center", va="center", fontsize=9)
                if edge != "none":
                    ax.add_patch(plt.Rectangle((j + 0.04, i + 0.04), 0.92, 0.92, fill=False,
                                               ec=edge, lw=1.5 if c["agrees"] else 2.5))
        ax.set_xlim(0, len(kbs))
        ax.set_ylim(len(orbits), 0)
        ax.set_xticks(np.arange(len(kbs)) + 0.5, [f"{k:g}" for k in kbs])
        ax.set_yticks(np.arange(len(orbits)) + 0.5, [fmt_orbit(c) for c in orbits])
        ax.set_xlabel("k_b*")
        ax.set_ylabel("C0")
        ax.set_title(f"{flow}: ours (paper); green frame agrees, black differs", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=FIGURE_DPI)


# ---------------------------------------------------------------------------------------
# Table III and Figs. 13-17: classes of configurational dynamics
# ---------------------------------------------------------------------------------------
def _trajectory(path: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(times, positions (T, N, 3), XZ crossing times) of a stored run (one file read)."""
    from fibersim.io.h5md import read_trajectory

    traj = read_trajectory(path)
    return (np.asarray(traj["position"]["time"], float),
            np.asarray(traj["position"]["value"], float),
            np.asarray(traj["summary"]["crossing_times"], float))


def period_labels(times: np.ndarray, positions: np.ndarray, crossings: np.ndarray,
                  last: int = LATE_PERIODS) -> list[str | None]:
    """Class of each of the ``last`` full periods (crossing k-2 to k), oldest first.

    The newest window always ends at the last crossing; fewer windows come back when the run
    has fewer than ``2 last + 1`` crossings.
    """
    labels: list[str | None] = []
    ends = list(range(len(crossings) - 1, 1, -2))[:last][::-1]
    for k in ends:
        idx = np.nonzero((times >= crossings[k - 2]) & (times <= crossings[k]))[0]
        if idx.size >= 4:
            labels.append(classify_window(positions[idx]).label)
    return labels


def late_class(labels: list[str | None]) -> str | None:
    """Most frequent decided label (ties: the later one); None if none is decided."""
    decided = [x for x in labels if x is not None]
    if not decided:
        return None
    counts = Counter(decided)
    top = max(counts.values())
    return next(x for x in reversed(decided) if counts[x] == top)


def table3_cells(out_dir: str, reading: Reading = DEFAULT_READING, quick: bool = False
                 ) -> list[dict[str, Any]]:
    """One dict per Table III cell: our last-period class, late class, drift, the paper's."""
    records = _run_grid(out_dir, table3_spec(reading, quick))
    cells = []
    for (c0, kb, _flow), rec in records.items():
        times, pos, crossings = _trajectory(rec["trajectory_path"])
        # classes come from the stored trajectory with the current classifier (the summary's
        # `classification` was computed by the classifier of the run's day)
        labels = period_labels(times, pos, crossings)
        last, late = (labels[-1] if labels else None), late_class(labels)
        paper, source = PAPER_TABLE3.get((c0, kb), (None, "not in the quick grid"))
        s = rec["summary"]
        cells.append({"orbit_constant": c0, "bending_stiffness": kb, "last_class": last,
                      "late_class": late, "late_labels": labels, "drift": s["drift"],
                      "rock_angle_last_deg": _last(s["rock_angles_deg"]),
                      "paper": sorted(paper) if paper else None,
                      "paper_source": source,
                      "agrees": None if paper is None else last in paper,
                      "agrees_late": None if paper is None else late in paper,
                      "trajectory": rec["trajectory_path"]})
    return cells


def table3(out_dir: str, quick: bool = False, reading: Reading = DEFAULT_READING
           ) -> dict[str, Any]:
    """Table III: class of the dynamics, simple shear, to a strain of 1000.

    Returns ``agreement`` (last-period class, as ``classification`` in ``simulate --json``),
    ``agreement_late``
    (most frequent class of the last five periods) and the ``cells``.
    """
    out_dir = _check_out(out_dir)
    cells = table3_cells(out_dir, reading, quick)
    by = {(c["orbit_constant"], c["bending_stiffness"]): c for c in cells}
    orbits = sorted({c["orbit_constant"] for c in cells})
    kbs = sorted({c["bending_stiffness"] for c in cells})

    def cell_text(c0: float, kb: float) -> str:
        c = by[c0, kb]
        paper = "/".join(c["paper"]) if c["paper"] else "-"
        mark = "" if c["agrees"] is None else (" ok" if c["agrees"] else " **no**")
        seq = ",".join(x or "?" for x in c["late_labels"])
        return f"{c['last_class'] or 'undecided'} [{seq}] ({_drift_label(c['drift'])}) " \
               f"/ {paper}{mark}"

    def count(key: str, subset: list[dict[str, Any]]) -> tuple[int, int]:
        decided = [c for c in subset if c[key] is not None]
        return sum(bool(c[key]) for c in decided), len(decided)

    independent = [c for c in cells
                   if (c["orbit_constant"], c["bending_stiffness"]) not in CALIBRATION_CELLS]
    matching, compared = count("agrees", cells)
    counts = {"matching": matching, "compared": compared, "cells": len(cells)}
    late = dict(zip(("matching", "compared"), count("agrees_late", cells)))
    untuned = dict(zip(("matching", "compared"), count("agrees", independent)))
    md = [f"# Table III: class of the configurational dynamics (reading: {reading.tag}, "
          f"{'quick' if quick else 'full'})\n",
          "Simple shear, started straight in the XZ plane, run to a shear strain of "
          f"{TABLE3_STRAIN:g} (quick: 5 periods). Each cell: our class of the last period "
          "(the `classification` key) [classes of the last five periods, oldest first] "
          "(our drift over the run) / the paper's class; - where the paper lists none.\n",
          _md_table(["k_b* \\ C0"] + [fmt_orbit(c) for c in orbits],
                    [[f"{kb:g}"] + [cell_text(c0, kb) for c0 in orbits] for kb in kbs]),
          f"\n**Agreement (last period): {counts['matching']} / {counts['compared']}** cells "
          f"the paper classifies; most frequent class of the last five periods: "
          f"{late['matching']} / {late['compared']}.\n",
          f"**Independent of calibration: {untuned['matching']} / {untuned['compared']}** "
          "(the cells above without the ones a classifier threshold or reading was tuned on: "
          + "; ".join(f"C0 = {fmt_orbit(c0)}, k_b* = {kb:g}: {why}"
                      for (c0, kb), why in CALIBRATION_CELLS.items()) + ").\n"]
    write_text(os.path.join(out_dir, "table3.md"), "\n".join(md) + "\n")
    header = ["orbit_constant", "bending_stiffness", "last_class", "late_class", "drift",
              "rock_angle_last_deg", "paper", "paper_source", "agrees", "agrees_late"]
    write_rounded_csv(os.path.join(out_dir, "table3.csv"), header,
              [[("/".join(c[h]) if isinstance(c[h], list) else "" if c[h] is None else c[h])
                for h in header] for c in cells])
    _class_grid_png(os.path.join(out_dir, "table3.png"), cells, orbits, kbs)
    return {"agreement": counts, "agreement_late": late, "agreement_independent": untuned,
            "cells": cells, "reading": asdict(reading)}


CLASS_COLOURS = {"rigid": "#bdbdbd", "1": "#c7e9c0", "2": "#74c476", "3A": "#fdd0a2",
                 "3B": "#fd8d3c", "3C1": "#9ecae1", "3C2": "#3182bd", None: "#ffffff"}


def _class_grid_png(path: str, cells: list[dict[str, Any]], orbits: list[float],
                    kbs: list[float]) -> None:
    plt = _plt()
    by = {(c["orbit_constant"], c["bending_stiffness"]): c for c in cells}
    fig, ax = plt.subplots(figsize=(1.3 * len(orbits) + 1.5, 0.5 * len(kbs) + 1.3))
    for i, kb in enumerate(kbs):
        for j, c0 in enumerate(orbits):
            c = by[c0, kb]
            ax.add_patch(plt.Rectangle((j, i), 1, 1, color=CLASS_COLOURS[c["last_class"]]))
            paper = "/".join(c["paper"]) if c["paper"] else "-"
            ax.text(j + 0.5, i + 0.5, f"{c['last_class'] or '?'} ({paper})", ha="center",
                    va="center", fontsize=8)
            if c["agrees"] is not None:
                ax.add_patch(plt.Rectangle((j + 0.04, i + 0.04), 0.92, 0.92, fill=False,
                                           ec="#1a9850" if c["agrees"] else "k",
                                           lw=1.5 if c["agrees"] else 2.5))
    ax.set_xlim(0, len(orbits))
    ax.set_ylim(len(kbs), 0)
    ax.set_xticks(np.arange(len(orbits)) + 0.5, [fmt_orbit(c) for c in orbits])
    ax.set_yticks(np.arange(len(kbs)) + 0.5, [f"{k:g}" for k in kbs])
    ax.set_xlabel("C0")
    ax.set_ylabel("k_b*")
    ax.set_title("Table III: ours (paper)", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=FIGURE_DPI)


EXAMPLES = (
    # (figure, paper's class, flow, C0, k_b)
    ("fig13", "3A", "shear", math.inf, 70.0),
    ("fig14", "3C1", "parabolic", 0.5, 20.0),
    ("fig15", "3C2", "shear", 0.5, 10.0),
    ("fig16", "3B", "shear", 0.5, 50.0),
    ("fig17", "2", "shear", 0.5, 70.0),
)
"""The paper's five snapshot figures. Fig. 14 is "depicted for parabolic shear flow
(C0 = 0.5)"; Fig. 17's C0 is not in the scan: 0.5, where Table II's k_b = 70 fiber
settles at an intermediate orbit (the Group 2 case of the text)."""


def _example_spec(reading: Reading, quick: bool) -> dict[str, Any]:
    # one spec over the five cases would be a product; the examples share the table3 runs
    # where they can, so only the parabolic case is separate
    duration = {"time": 5 * rigid_period_time()} if quick else {"time": TABLE3_STRAIN}
    axes = {"orbit_constant": [0.5], "bending_stiffness": [20.0], "flow": ["parabolic"]}
    return _spec("fig14" + ("-quick" if quick else ""), reading, axes, duration, "trajectory")


def _snapshot_strip(ax, frames: np.ndarray, dims: tuple[int, int], label: str) -> None:
    """Draw frames (k, N, 3) projected on ``dims`` side by side, time increasing to the right.

    Every strip of a figure uses the same scale (the chain's straight length), so the
    three projections line up frame by frame, as in the paper's figures.
    """
    length = float(np.linalg.norm(frames[0, -1] - frames[0, 0]))
    length = max(length, float(np.max(np.linalg.norm(np.diff(frames, axis=1), axis=2).sum(1))))
    span = 1.08 * length
    for k, f in enumerate(frames):
        centre = f.mean(axis=0)
        x = f[:, dims[0]] - centre[dims[0]] + k * span
        y = f[:, dims[1]] - centre[dims[1]]
        ax.plot(x, y, "-", color="0.6", lw=0.8)
        ax.scatter(x, y, s=7, color="#08519c", zorder=3)
        ax.scatter(x[:1], y[:1], s=10, color="#d7301f", zorder=4)  # bead 1: follow the ends
    ax.set_xlim(-0.55 * span, (len(frames) - 0.45) * span)
    ax.set_ylim(-0.55 * length, 0.55 * length)
    ax.set_aspect("equal")
    ax.set_ylabel(label, rotation=0, labelpad=14)
    ax.set_xticks([])
    ax.set_yticks([])


def figs13_17(out_dir: str, quick: bool = False, reading: Reading = DEFAULT_READING
              ) -> dict[str, Any]:
    """The paper's five snapshot strips: YZ, XZ and XY projections over the last half period.

    Writes ``fig13.png`` ... ``fig17.png`` and ``figs13-17.md`` with each case's class,
    confidence and deciding features. Returns ``{fig: {"paper", "ours", ...}}``.
    """
    out_dir = _check_out(out_dir)
    plt = _plt()
    table = {(c["orbit_constant"], c["bending_stiffness"]): c
             for c in table3_cells(out_dir, reading, quick)}
    extra = _run_grid(out_dir, _example_spec(reading, quick))
    numbers: dict[str, Any] = {}
    md = [f"# Figs. 13-17: the paper's five examples (reading: {reading.tag}, "
          f"{'quick' if quick else 'full'})\n",
          "Snapshots of the last half period (between the last two XZ-plane crossings), "
          "time increasing to the right, each frame centred; bead 1 is red. The class is "
          "`classify_window` of the last full period.\n",
          "| figure | case | paper | ours | confidence | reason |", "|---|---|---|---|---|---|"]
    for fig_name, paper_class, flow, c0, kb in EXAMPLES:
        if flow == "parabolic":
            rec = extra[c0, kb, flow]
            path = rec["trajectory_path"]
        elif (c0, kb) in table:
            path = table[c0, kb]["trajectory"]
        else:  # the quick grid lacks this case
            continue
        frames, call = _last_half_period(path, fig_name)
        fig, axes = plt.subplots(3, 1, figsize=(12, 3.9))
        for ax, dims, label in zip(axes, ((1, 2), (0, 2), (0, 1)), ("YZ", "XZ", "XY")):
            _snapshot_strip(ax, frames, dims, label)
        fig.suptitle(f"{fig_name}: {flow}, C0 = {fmt_orbit(c0)}, k_b* = {kb:g}; paper "
                     f"{paper_class}, ours {call.label or 'undecided'} "
                     f"(confidence {call.confidence:.2f})", fontsize=10)
        fig.tight_layout()
        save_figure(fig, os.path.join(out_dir, f"{fig_name}.png"), dpi=FIGURE_DPI)
        numbers[fig_name] = {"paper": paper_class, "ours": call.label,
                             "confidence": call.confidence, "flow": flow, "orbit_constant": c0,
                             "bending_stiffness": kb,
                             "max_bend_deg": call.features["max_bend_deg"],
                             "max_end_turn_deg": call.features["max_end_turn_deg"],
                             "reason": call.features["reason"]}
        md.append(f"| {fig_name} | {flow}, C0 = {fmt_orbit(c0)}, k_b* = {kb:g} | {paper_class} | "
                  f"{call.label or 'undecided'} | {call.confidence:.2f} | "
                  f"{call.features['reason']} |")
    agree = sum(v["paper"] == v["ours"] for v in numbers.values())
    untuned = {k: v for k, v in numbers.items()
               if (v["orbit_constant"], v["bending_stiffness"]) not in CALIBRATION_CELLS
               or v["flow"] != "shear"}
    agree_untuned = sum(v["paper"] == v["ours"] for v in untuned.values())
    md.append(f"\n**Agreement: {agree} / {len(numbers)}** examples; independent of "
              f"calibration (without Fig. 13, on which the 3A/3C1 threshold was placed): "
              f"**{agree_untuned} / {len(untuned)}**.\n")
    shown = _class_gallery(os.path.join(out_dir, "classes.png"), table)
    missing = [c for c in CLASS_COLOURS if c is not None and c not in shown]
    md.append("`classes.png`: one Table III run per class this model produced (last half "
              "period, XY and XZ): " + ", ".join(f"{k} ({v})" for k, v in shown.items())
              + (f". Not produced by any run of this grid: {', '.join(missing)}" if missing
                 else "") + ".\n")
    write_text(os.path.join(out_dir, "figs13-17.md"), "\n".join(md) + "\n")
    write_rounded_csv(os.path.join(out_dir, "figs13-17.csv"),
              ["figure", "flow", "orbit_constant", "bending_stiffness", "paper", "ours",
               "confidence", "max_bend_deg", "max_end_turn_deg"],
              [[k, v["flow"], v["orbit_constant"], v["bending_stiffness"], v["paper"],
                v["ours"] or "", v["confidence"], v["max_bend_deg"], v["max_end_turn_deg"]]
               for k, v in numbers.items()])
    return numbers


def _last_half_period(path: str, what: str, count: int = 11
                      ) -> tuple[np.ndarray, Any]:
    """``count`` frames of a stored run's last half period and the last full period's class."""
    times, pos, crossings = _trajectory(path)
    if len(crossings) < 3:
        raise RuntimeError(f"{what}: fewer than three XZ crossings; run longer")
    call = classify_window(pos[(times >= crossings[-3]) & (times <= crossings[-1])])
    half = np.nonzero((times >= crossings[-2]) & (times <= crossings[-1]))[0]
    return pos[half[np.linspace(0, half.size - 1, count).round().astype(int)]], call


def _class_gallery(path: str, table: dict[tuple[float, float], dict[str, Any]]
                   ) -> dict[str, str]:
    """One strip pair (XY, XZ) per class found in the Table III grid; returns class -> case."""
    plt = _plt()
    picks: dict[str, tuple[float, float]] = {}
    for (c0, kb), cell in sorted(table.items(), key=lambda kv: (kv[0][1], -kv[0][0])):
        if cell["last_class"] is not None and cell["last_class"] not in picks:
            picks[cell["last_class"]] = (c0, kb)
    order = [c for c in CLASS_COLOURS if c in picks]
    if not order:
        return {}
    fig, axes = plt.subplots(2 * len(order), 1, figsize=(12, 1.35 * 2 * len(order)),
                             squeeze=False)
    shown = {}
    for i, label in enumerate(order):
        c0, kb = picks[label]
        frames, _ = _last_half_period(table[c0, kb]["trajectory"], f"class {label}")
        for j, (dims, name) in enumerate((((0, 1), "XY"), ((0, 2), "XZ"))):
            ax = axes[2 * i + j, 0]
            _snapshot_strip(ax, frames, dims, name)
            if j == 0:
                ax.set_title(f"{label}: C0 = {fmt_orbit(c0)}, k_b* = {kb:g}", fontsize=9,
                             loc="left")
        shown[label] = f"C0 = {fmt_orbit(c0)}, k_b* = {kb:g}"
    fig.tight_layout()
    save_figure(fig, path, dpi=FIGURE_DPI)
    return shown


# ---------------------------------------------------------------------------------------
# Figs. 10-12: trajectories, rock angle and period against time
# ---------------------------------------------------------------------------------------
FIG10_CASES = ((0.2, 30.0), (0.05, 20.0))
FIG11_CASES = {"shear": (0.1, 0.05), "parabolic": (0.2, 0.05)}
"""Fig. 11 (and 12) panels: the upper and lower C0 of each flow, as in the paper."""


def fig10(out_dir: str, quick: bool = False, reading: Reading = DEFAULT_READING
          ) -> dict[str, Any]:
    """Unit end-to-end vector on the unit sphere: C0 = 0.2, k_b* = 30 and C0 = 0.05, k_b* = 20.

    Returns per case the first and last rock angles and the drift.
    """
    out_dir = _check_out(out_dir)
    plt = _plt()
    periods = 6.0 if quick else TABLE2_PERIODS
    numbers: dict[str, Any] = {}
    records = [_run_grid(out_dir, _spec(
        "fig10" + ("-quick" if quick else ""), reading,
        {"orbit_constant": [c0], "bending_stiffness": [kb], "flow": ["shear"]},
        {"periods": periods}, "trajectory"))[c0, kb, "shear"] for c0, kb in FIG10_CASES]
    fig = plt.figure(figsize=(9, 4.5))  # after the runs: a failed run leaves no open figure
    rows = []
    for i, ((c0, kb), rec) in enumerate(zip(FIG10_CASES, records)):
        times, pos, _ = _trajectory(rec["trajectory_path"])
        p = end_to_end(pos)
        p *= np.sign(p[:, 2:3] + 1e-300)  # sign-free axis: the upper hemisphere (Z >= 0)
        ax = fig.add_subplot(1, 2, i + 1, projection="3d")
        u, v = np.mgrid[0:2 * np.pi:25j, 0:np.pi / 2:10j]
        ax.plot_wireframe(np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v),
                          color="0.85", lw=0.4)
        ax.plot(p[:, 0], p[:, 1], p[:, 2], lw=0.8, color="#08519c")
        ax.set_xlabel("X")
        ax.set_ylabel("Y")
        ax.set_zlabel("Z")
        ax.set_box_aspect((1, 1, 0.5))
        lam = rec["summary"]["rock_angles_deg"]
        ax.set_title(f"C0 = {c0:g}, k_b* = {kb:g}: drift {rec['summary']['drift']}\n"
                     f"lambda_xz {_deg(_first(lam), '.1f')} -> {_deg(_last(lam), '.1f')} deg",
                     fontsize=9)
        numbers[f"C0={c0:g},kb={kb:g}"] = {
            "rock_angle_first_deg": _first(lam), "rock_angle_last_deg": _last(lam),
            "drift": rec["summary"]["drift"],
            "rate_deg_per_period": rec["summary"]["drift_rate_deg_per_period"]}
        rows += [[c0, kb, float(t), *map(float, q)] for t, q in zip(times, p)]
    fig.tight_layout()
    save_figure(fig, os.path.join(out_dir, "fig10.png"), dpi=FIGURE_DPI)
    write_rounded_csv(os.path.join(out_dir, "fig10.csv"),
                      ["C0", "k_b", "time", "px", "py", "pz"], rows)
    md = [f"# Fig. 10: orbit trajectories of flexible fibers ({periods:g} periods)\n",
          "Paper: C0 = 0.2 (k_b* = 30) drifts towards the XY plane (lambda_xz -> 90 deg), "
          "C0 = 0.05 (k_b* = 20) slowly towards the Z axis (lambda_xz -> 0).\n"]
    md += [f"- {k}: lambda_xz {_deg(v['rock_angle_first_deg'])} -> "
           f"{_deg(v['rock_angle_last_deg'])} "
           f"deg, drift {v['drift']} ({v['rate_deg_per_period']:+.3f} deg/period)"
           for k, v in numbers.items()]
    write_text(os.path.join(out_dir, "fig10.md"), "\n".join(md) + "\n")
    return numbers


def _fig11_runs(out_dir: str, reading: Reading, quick: bool
                ) -> dict[tuple[str, float, float], dict[str, Any]]:
    """The Table II runs of the Fig. 11/12 panels, plus the stiff k_b* = 2500 references."""
    if quick:
        kbs = [30.0, RIGID_STIFFNESS]
        grid = _run_grid(out_dir, _spec("fig11-quick", reading, {
            "orbit_constant": [math.inf, 0.1], "bending_stiffness": kbs, "flow": ["shear"]},
            {"periods": 4.0}))
        return {(flow, c0, kb): rec for (c0, kb, flow), rec in grid.items()}
    runs = {(flow, c0, kb): rec for (c0, kb, flow), rec in
            _run_grid(out_dir, table2_spec(reading)).items()}
    for flow, orbits in FIG11_CASES.items():
        spec = _spec("fig11-rigid", reading, {"orbit_constant": list(orbits) + [math.inf],
                                              "bending_stiffness": [RIGID_STIFFNESS],
                                              "flow": [flow]}, {"periods": TABLE2_PERIODS})
        runs.update({(f, c0, kb): rec for (c0, kb, f), rec in _run_grid(out_dir, spec).items()})
    return runs


def _panels(quick: bool) -> list[tuple[str, float]]:
    if quick:
        return [("shear", 0.1), ("shear", math.inf)]
    return [(flow, c0) for flow, orbits in FIG11_CASES.items() for c0 in orbits]


def _plot_series(ax, runs: dict[tuple[str, float, float], dict[str, Any]], flow: str,
                 c0: float, key: str, step: float) -> list[tuple[float, dict, np.ndarray,
                                                                 np.ndarray]]:
    """Plot summary series ``key`` of every stiffness of one (flow, C0) panel against
    periods (``step`` periods per entry: 0.5 for crossings, 1 for periods); the stiff
    reference is the solid black line, as in the paper. Returns (k_b, record, x, y)."""
    out = []
    for (f, c, kb), rec in sorted(runs.items(), key=lambda kv: kv[0][2]):
        if f != flow or c != c0:
            continue
        y = np.asarray(rec["summary"][key], float)
        x = step * (np.arange(y.size) + 1)
        style = {"color": "k", "lw": 2} if kb == RIGID_STIFFNESS else {"lw": 1, "marker": "."}
        ax.plot(x, y, label=f"k_b* = {kb:g}", ms=3, **style)
        out.append((kb, rec, x, y))
    return out


def _finish_panel(ax, title: str, ylabel: str) -> None:
    """Title, axis labels (time in periods) and legend of a Fig. 11/12 panel."""
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("periods")
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7, ncol=2)


def fig11(out_dir: str, quick: bool = False, reading: Reading = DEFAULT_READING
          ) -> dict[str, Any]:
    """Rock angle lambda_xz at every XZ crossing against periods, per stiffness and flow.

    Returns {panel: {k_b: drift, rate, first/last angle}}.
    """
    out_dir = _check_out(out_dir)
    plt = _plt()
    runs = _fig11_runs(out_dir, reading, quick)
    panels = _panels(quick)
    fig, axes = plt.subplots(2, len(panels) // 2 if len(panels) > 2 else 1,
                             figsize=(5 * max(1, len(panels) // 2), 6.5), squeeze=False)
    numbers: dict[str, Any] = {}
    rows = []
    for idx, (flow, c0) in enumerate(panels):
        ax = axes[idx % 2, idx // 2]
        key = f"{flow} C0={fmt_orbit(c0)}"
        numbers[key] = {}
        for kb, rec, x, lam in _plot_series(ax, runs, flow, c0, "rock_angles_deg", 0.5):
            numbers[key][kb] = {"drift": rec["summary"]["drift"],
                                "rate_deg_per_period": rec["summary"]["drift_rate_deg_per_period"],
                                "first_deg": _first(lam), "last_deg": _last(lam)}
            rows += [[flow, c0, kb, float(xi), float(li)] for xi, li in zip(x, lam)]
        _finish_panel(ax, f"({'a' if flow == 'shear' else 'b'}) {flow}, C0 = {fmt_orbit(c0)}",
                      "lambda_xz [deg]")
    fig.tight_layout()
    save_figure(fig, os.path.join(out_dir, "fig11.png"), dpi=FIGURE_DPI)
    write_rounded_csv(os.path.join(out_dir, "fig11.csv"),
              ["flow", "C0", "k_b", "periods", "rock_angle_deg"], rows)
    md = ["# Fig. 11: rock angle against periods\n",
          "| panel | k_b* | first lambda_xz [deg] | last | drift | rate [deg/period] |",
          "|---|---|---|---|---|---|"]
    md += [f"| {p} | {kb:g} | {_deg(v['first_deg'])} | {_deg(v['last_deg'])} | {v['drift']} | "
           f"{v['rate_deg_per_period']:+.3f} |" for p, d in numbers.items() for kb, v in d.items()]
    write_text(os.path.join(out_dir, "fig11.md"), "\n".join(md) + "\n")
    return numbers


def fig12(out_dir: str, quick: bool = False, reading: Reading = DEFAULT_READING
          ) -> dict[str, Any]:
    """Orbit period against periods with the rigid value; the C0 = inf trend in k_b*.

    Returns ``inf_late_periods`` {flow: {k_b: mean of the last 5 periods}} and
    ``rigid_period`` (the closed-form rigid chain's Jeffery period), plus the panels.
    """
    out_dir = _check_out(out_dir)
    plt = _plt()
    runs = _fig11_runs(out_dir, reading, quick)
    rigid = rigid_period_time()
    panels = [(f, c) for f, c in _panels(quick) if c != math.inf]
    flows = sorted({f for f, _, _ in runs}, key=FLOWS.index)
    panels += [(f, math.inf) for f in flows]
    ncol = max(1, (len(panels) + 1) // 2)
    fig, axes = plt.subplots(2, ncol, figsize=(5 * ncol, 6.5), squeeze=False)
    late: dict[str, dict[float, float]] = {f: {} for f in flows}
    rows = []
    for idx, (flow, c0) in enumerate(panels):
        ax = axes[idx % 2, idx // 2]
        for kb, _rec, x, periods in _plot_series(ax, runs, flow, c0, "periods", 1.0):
            if c0 == math.inf and periods.size:
                late[flow][kb] = float(periods[-LATE_PERIODS:].mean())
            rows += [[flow, c0, kb, int(xi), float(pi)] for xi, pi in zip(x, periods)]
        ax.axhline(rigid, color="k", ls="--", lw=1, label="rigid (Jeffery)")
        _finish_panel(ax, f"{flow}, C0 = {fmt_orbit(c0)}", "period [strain]")
    fig.tight_layout()
    save_figure(fig, os.path.join(out_dir, "fig12.png"), dpi=FIGURE_DPI)
    write_rounded_csv(os.path.join(out_dir, "fig12.csv"), ["flow", "C0", "k_b", "period_index",
                                                     "period"], rows)
    md = ["# Fig. 12: orbit period against periods\n",
          f"Rigid chain (closed-form a_re, Jeffery): {rigid:.3f}. C0 = inf, mean of the last "
          f"{LATE_PERIODS} periods:\n",
          "| flow | " + " | ".join(f"k_b* = {kb:g}" for kb in sorted(late[flows[0]])) + " |",
          "|---|" + "---|" * len(late[flows[0]])]
    for flow in flows:
        md.append(f"| {flow} | " + " | ".join(f"{late[flow][kb]:.2f} ({late[flow][kb] / rigid:.3f})"
                                               for kb in sorted(late[flow])) + " |")
    md.append("\n(ratio to the rigid period in parentheses; the paper: periods at large C "
              "fall below the rigid one and decrease with decreasing k_b*)\n")
    write_text(os.path.join(out_dir, "fig12.md"), "\n".join(md) + "\n")
    return {"inf_late_periods": late, "rigid_period": rigid}


# ---------------------------------------------------------------------------------------
# Sensitivity study
# ---------------------------------------------------------------------------------------
def sensitivity(out_dir: str, quick: bool = False,
                readings: tuple[Reading, ...] = SENSITIVITY_READINGS) -> dict[str, Any]:
    """Tables II and III under each reading; agreement with the paper per reading.

    Writes ``sensitivity.md`` / ``.csv``: the counts per reading, and every cell whose
    drift or class changes with the reading. Returns {tag: counts}.
    """
    out_dir = _check_out(out_dir)
    results: dict[str, Any] = {}
    t2: dict[str, dict[tuple, str]] = {}
    t3: dict[str, dict[tuple, str | None]] = {}
    for reading in readings:
        cells2 = table2_cells(out_dir, reading, quick)
        cells3 = table3_cells(out_dir, reading, quick)
        a2, a3 = agreement(cells2), {
            "matching": sum(bool(c["agrees"]) for c in cells3 if c["agrees"] is not None),
            "compared": sum(c["agrees"] is not None for c in cells3)}
        results[reading.tag] = {"reading": asdict(reading), "table2": a2, "table3": a3,
                                "cpu_time_s": sum(c["cpu_time_s"] or 0.0 for c in cells2)}
        t2[reading.tag] = {(c["flow"], c["orbit_constant"], c["bending_stiffness"]): c["drift"]
                           for c in cells2}
        t3[reading.tag] = {(c["orbit_constant"], c["bending_stiffness"]): c["last_class"]
                           for c in cells3}
    tags = [r.tag for r in readings]
    md = ["# Sensitivity of Tables II and III to the open choices\n",
          "One factor changed at a time from the default reading "
          f"({', '.join(f'{k}={v}' for k, v in asdict(DEFAULT_READING).items())}).\n",
          "| reading | Table II agreeing / legible | (text-backed) | Table III agreeing / "
          "classified | Table II CPU [s] |", "|---|---|---|---|---|"]
    for tag in tags:
        r = results[tag]
        md.append(f"| {tag} | {r['table2']['matching']} / {r['table2']['compared']} | "
                  f"{r['table2']['matching_text']} / {r['table2']['compared_text']} | "
                  f"{r['table3']['matching']} / {r['table3']['compared']} | "
                  f"{r['cpu_time_s']:.0f} |")
    md.append("\n## Table II cells that change with the reading\n")
    changed2 = [k for k in t2[tags[0]] if len({t2[t][k] for t in tags}) > 1]
    md.append(_md_table(["flow, C0, k_b*", "paper"] + tags,
                        [[f"{f}, {fmt_orbit(c)}, {kb:g}",
                          PAPER_SYMBOL.get(PAPER_TABLE2[f, c, kb][0], "?")]
                         + [t2[t][(f, c, kb)] for t in tags] for f, c, kb in changed2])
              if changed2 else "None.")
    md.append("\n## Table III cells that change with the reading\n")
    changed3 = [k for k in t3[tags[0]] if len({t3[t][k] for t in tags}) > 1]
    md.append(_md_table(["C0, k_b*", "paper"] + tags,
                        [[f"{fmt_orbit(c)}, {kb:g}",
                          "/".join(sorted(PAPER_TABLE3.get((c, kb), (None,))[0] or ["-"]))]
                         + [t3[t][(c, kb)] or "undecided" for t in tags] for c, kb in changed3])
              if changed3 else "None.")
    write_text(os.path.join(out_dir, "sensitivity.md"), "\n".join(md) + "\n")
    write_rounded_csv(os.path.join(out_dir, "sensitivity.csv"),
              ["reading", "table2_matching", "table2_compared", "table2_matching_text",
               "table2_compared_text", "table3_matching", "table3_compared"],
              [[t, results[t]["table2"]["matching"], results[t]["table2"]["compared"],
                results[t]["table2"]["matching_text"], results[t]["table2"]["compared_text"],
                results[t]["table3"]["matching"], results[t]["table3"]["compared"]]
               for t in tags])
    return results


COMMANDS = {"fig10": fig10, "fig11": fig11, "fig12": fig12, "table2": table2,
            "table3": table3, "figs13-17": figs13_17, "sensitivity": sensitivity}
"""Registered into ``fibersim reproduce`` by ``fibersim.reproduce``."""


__all__ = ["CALIBRATION_CELLS", "COMMANDS", "DEFAULT_READING", "PAPER_TABLE2", "PAPER_TABLE3",
           "Reading", "SENSITIVITY_READINGS", "agreement", "fig10", "fig11", "fig12", "figs13_17",
           "late_class", "period_labels", "sensitivity", "table2", "table3"]

"""The writers of the flexible-fiber results (Sec. III C): Markdown, CSV and charts.

Each ``write_*(out_dir, data)`` takes what ``flexible.compute_*`` measured, writes
``NAME.md`` (the comparison with the paper), ``NAME.csv`` and the chart(s) atomically, and
returns the measured numbers. Nothing here runs a fiber. Angles in degrees, periods in
strain units.
"""

from __future__ import annotations

import os
from dataclasses import asdict
from typing import Any

import numpy as np

from fibersim.io.atomic import save_figure, write_text
from fibersim.science.orbits import fmt_orbit
from fibersim.science.periods import describe_measures
from fibersim.studies.plot import DRIFT_STYLE
from fibersim.studies.reproduce.core import STIFF_BENDING
from fibersim.studies.reproduce.output import (
    FIGURE_DPI,
    degrees,
    markdown_table,
    pyplot,
    save_chart,
    write_rounded_csv,
)
from fibersim.studies.reproduce.paper_data import (
    CALIBRATION_CELLS,
    DOWN,
    FLAT,
    PAPER_TABLE2,
    PAPER_TABLE3,
    TABLE3_STRAIN,
    UP,
)
from fibersim.studies.strip import draw_strip, snapshot_row

PAPER_SYMBOL = {d: DRIFT_STYLE[d][1] for d in (UP, DOWN, FLAT)}
"""The paper's Table II symbol of each drift direction (arrows and the cross)."""
CLASS_COLOURS = {
    "rigid": "#bdbdbd",
    "1": "#c7e9c0",
    "2": "#74c476",
    "3A": "#fdd0a2",
    "3B": "#fd8d3c",
    "3C1": "#9ecae1",
    "3C2": "#3182bd",
    None: "#ffffff",
}


def _drift_label(direction: str) -> str:
    return DRIFT_STYLE[direction][1]


# ---------------------------------------------------------------------------------------
# Table II
# ---------------------------------------------------------------------------------------
def write_table2(out_dir: str, data: dict[str, Any]) -> dict[str, Any]:
    """``table2.md`` (ours / the paper's per cell), ``table2.csv``, ``table2.png``."""
    cells, flows, reading, quick = data["cells"], data["flows"], data["reading"], data["quick"]
    by = {(c["flow"], c["orbit_constant"], c["bending_stiffness"]): c for c in cells}
    orbits = sorted({c["orbit_constant"] for c in cells}, reverse=True)
    kbs = sorted({c["bending_stiffness"] for c in cells})

    def cell_text(flow: str, c0: float, kb: float) -> str:
        c = by[flow, c0, kb]
        ours = f"{_drift_label(c['drift'])} {c['rate_deg_per_period']:+.2f}"
        paper = PAPER_SYMBOL[c["paper"]] if c["paper"] else "?"
        mark = "" if c["agrees"] is None else (" ok" if c["agrees"] else " **no**")
        return f"{ours} / {paper}{mark}"

    md = [
        f"# Table II: drift of the orbit (reading: {reading.tag}, "
        f"{'quick' if quick else 'full'})\n",
        "Each cell: our drift (arrow) and rate [deg of lambda_xz per period] / the "
        "paper's symbol; ok or **no** where the paper's cell is legible, ? where it is not. "
        "\u2191 larger C, \u2193 smaller C, \u00d7 none (paper: none or settled), "
        "\u2194 settled at an intermediate orbit (counts as the paper's \u00d7).\n",
    ]
    for flow in flows:
        md.append(f"\n## {'simple' if flow == 'shear' else flow} shear\n")
        md.append(
            markdown_table(
                ["C0 \\ k_b*"] + [f"{k:g}" for k in kbs],
                [[fmt_orbit(c0)] + [cell_text(flow, c0, kb) for kb in kbs] for c0 in orbits],
            )
        )
    counts, per_flow = data["agreement"], data["per_flow"]
    md.append(
        f"\n**Agreement: {counts['matching']} / {counts['compared']} legible cells** "
        f"({counts['matching_text']} / {counts['compared_text']} of the cells the "
        f"paper's text states); "
        + "; ".join(f"{f}: {v['matching']} / {v['compared']}" for f, v in per_flow.items())
        + f". {counts['cells'] - counts['compared']} cells are illegible in the scan.\n"
    )
    write_text(os.path.join(out_dir, "table2.md"), "\n".join(md) + "\n")
    header = [
        "flow",
        "orbit_constant",
        "bending_stiffness",
        "drift",
        "rate_deg_per_period",
        "rock_angle_first_deg",
        "rock_angle_last_deg",
        "classification",
        "paper",
        "paper_source",
        "agrees",
    ]
    write_rounded_csv(
        os.path.join(out_dir, "table2.csv"),
        header,
        [[c[h] if c[h] is not None else "" for h in header] for c in cells],
    )
    _grid_png(os.path.join(out_dir, "table2.png"), cells, flows, orbits, kbs)
    return {"agreement": counts, "per_flow": per_flow, "cells": cells, "reading": asdict(reading)}


def _grid_png(
    path: str, cells: list[dict[str, Any]], flows: list[str], orbits: list[float], kbs: list[float]
) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(
        1, len(flows), figsize=(4.2 * len(flows), 0.55 * len(orbits) + 1.4), squeeze=False
    )
    by = {(c["flow"], c["orbit_constant"], c["bending_stiffness"]): c for c in cells}
    for ax, flow in zip(axes[0], flows):
        for i, c0 in enumerate(orbits):
            for j, kb in enumerate(kbs):
                c = by[flow, c0, kb]
                ax.add_patch(plt.Rectangle((j, i), 1, 1, color=DRIFT_STYLE[c["drift"]][0]))
                paper = PAPER_SYMBOL[c["paper"]] if c["paper"] else "?"
                edge = "none" if c["agrees"] is None else ("#1a9850" if c["agrees"] else "k")
                ax.text(
                    j + 0.5,
                    i + 0.5,
                    f"{_drift_label(c['drift'])} ({paper})",
                    ha="center",
                    va="center",
                    fontsize=9,
                )
                if edge != "none":
                    ax.add_patch(
                        plt.Rectangle(
                            (j + 0.04, i + 0.04),
                            0.92,
                            0.92,
                            fill=False,
                            ec=edge,
                            lw=1.5 if c["agrees"] else 2.5,
                        )
                    )
        ax.set_xlim(0, len(kbs))
        ax.set_ylim(len(orbits), 0)
        ax.set_xticks(np.arange(len(kbs)) + 0.5, [f"{k:g}" for k in kbs])
        ax.set_yticks(np.arange(len(orbits)) + 0.5, [fmt_orbit(c) for c in orbits])
        ax.set_xlabel("k_b*")
        ax.set_ylabel("C0")
        ax.set_title(f"{flow}: ours (paper); green frame agrees, black differs", fontsize=9)
    save_chart(fig, path)


# ---------------------------------------------------------------------------------------
# Table III and Figs. 13-17
# ---------------------------------------------------------------------------------------
def write_table3(out_dir: str, data: dict[str, Any]) -> dict[str, Any]:
    """``table3.md`` (our classes / the paper's), ``table3.csv``, ``table3.png``."""
    cells, reading, quick = data["cells"], data["reading"], data["quick"]
    by = {(c["orbit_constant"], c["bending_stiffness"]): c for c in cells}
    orbits = sorted({c["orbit_constant"] for c in cells})
    kbs = sorted({c["bending_stiffness"] for c in cells})

    def cell_text(c0: float, kb: float) -> str:
        c = by[c0, kb]
        paper = "/".join(c["paper"]) if c["paper"] else "-"
        mark = "" if c["agrees"] is None else (" ok" if c["agrees"] else " **no**")
        seq = ",".join(x or "?" for x in c["late_labels"])
        return (
            f"{c['last_class'] or 'undecided'} [{seq}] ({_drift_label(c['drift'])}) / {paper}{mark}"
        )

    counts, late, untuned = (
        data["agreement"],
        data["agreement_headline"],
        data["agreement_independent"],
    )
    md = [
        f"# Table III: class of the configurational dynamics (reading: {reading.tag}, "
        f"{'quick' if quick else 'full'})\n",
        "Simple shear, started straight in the XZ plane, run to a shear strain of "
        f"{TABLE3_STRAIN:g} (quick: 5 periods). Each cell: our class of the last completed "
        "period [classes of the last five periods, oldest first] (our drift over the run) / "
        "the paper's class; - where the paper lists none. Classes per period from what the "
        "eye sees (`fibersim.science.periods`, docs/CLASSIFY.md): largest joint bend, how "
        "far the ends turn, one- or two-sided bend, out-of-plane share.\n",
        markdown_table(
            ["k_b* \\ C0"] + [fmt_orbit(c) for c in orbits],
            [[f"{kb:g}"] + [cell_text(c0, kb) for c0 in orbits] for kb in kbs],
        ),
        f"\n**Agreement (last period): {counts['matching']} / {counts['compared']}** cells "
        f"the paper classifies; the class that holds over the last three periods (else "
        f"changing): {late['matching']} / {late['compared']}.\n",
        f"**Independent of calibration: {untuned['matching']} / {untuned['compared']}** "
        "(the cells above without the ones a lenient reading of the paper was chosen for: "
        + "; ".join(
            f"C0 = {fmt_orbit(c0)}, k_b* = {kb:g}: {why}"
            for (c0, kb), why in CALIBRATION_CELLS.items()
        )
        + ").\n",
    ]
    write_text(os.path.join(out_dir, "table3.md"), "\n".join(md) + "\n")
    header = [
        "orbit_constant",
        "bending_stiffness",
        "last_class",
        "headline_class",
        "drift",
        "rock_angle_last_deg",
        "paper",
        "paper_source",
        "agrees",
        "agrees_headline",
    ]
    write_rounded_csv(
        os.path.join(out_dir, "table3.csv"),
        header,
        [
            [
                ("/".join(c[h]) if isinstance(c[h], list) else "" if c[h] is None else c[h])
                for h in header
            ]
            for c in cells
        ],
    )
    _class_grid_png(os.path.join(out_dir, "table3.png"), cells, orbits, kbs)
    return {
        "agreement": counts,
        "agreement_headline": late,
        "agreement_independent": untuned,
        "cells": cells,
        "reading": asdict(reading),
    }


def _class_grid_png(
    path: str, cells: list[dict[str, Any]], orbits: list[float], kbs: list[float]
) -> None:
    plt = pyplot()
    by = {(c["orbit_constant"], c["bending_stiffness"]): c for c in cells}
    fig, ax = plt.subplots(figsize=(1.3 * len(orbits) + 1.5, 0.5 * len(kbs) + 1.3))
    for i, kb in enumerate(kbs):
        for j, c0 in enumerate(orbits):
            c = by[c0, kb]
            ax.add_patch(plt.Rectangle((j, i), 1, 1, color=CLASS_COLOURS[c["last_class"]]))
            paper = "/".join(c["paper"]) if c["paper"] else "-"
            ax.text(
                j + 0.5,
                i + 0.5,
                f"{c['last_class'] or '?'} ({paper})",
                ha="center",
                va="center",
                fontsize=8,
            )
            if c["agrees"] is not None:
                ax.add_patch(
                    plt.Rectangle(
                        (j + 0.04, i + 0.04),
                        0.92,
                        0.92,
                        fill=False,
                        ec="#1a9850" if c["agrees"] else "k",
                        lw=1.5 if c["agrees"] else 2.5,
                    )
                )
    ax.set_xlim(0, len(orbits))
    ax.set_ylim(len(kbs), 0)
    ax.set_xticks(np.arange(len(orbits)) + 0.5, [fmt_orbit(c) for c in orbits])
    ax.set_yticks(np.arange(len(kbs)) + 0.5, [f"{k:g}" for k in kbs])
    ax.set_xlabel("C0")
    ax.set_ylabel("k_b*")
    ax.set_title("Table III: ours (paper)", fontsize=9)
    save_chart(fig, path)


def write_figs13_17(out_dir: str, data: dict[str, Any]) -> dict[str, Any]:
    """``fig13.png`` ... ``fig17.png``, ``classes.png``, ``figs13-17.md`` and ``.csv``."""
    reading, quick = data["reading"], data["quick"]
    numbers: dict[str, Any] = {}
    md = [
        f"# Figs. 13-17: the paper's five examples (reading: {reading.tag}, "
        f"{'quick' if quick else 'full'})\n",
        "Snapshots of the last completed half period (one flip, between the last two XZ-plane "
        "crossings), time increasing to the right, each frame centred; bead 1 is red (the "
        "app's strip, `fibersim plot RUN.h5 --strip`). The class is that of the last "
        "completed period, from what the eye sees (`fibersim.science.periods`, "
        "docs/CLASSIFY.md).\n",
        "| figure | case | paper | ours | largest joint bend (deg) | ends turned (deg) "
        "| one-sided | out of plane |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for ex in data["examples"]:
        fig_name, paper_class, flow = ex["figure"], ex["paper"], ex["flow"]
        c0, kb, call = ex["orbit_constant"], ex["bending_stiffness"], ex["call"]
        m = call.measures
        fig = draw_strip(
            ex["frames"],
            f"{fig_name}: {flow}, C0 = {fmt_orbit(c0)}, k_b* = {kb:g}; paper {paper_class}, "
            f"ours {call.label}\n(period {call.index}: {describe_measures(m)})",
        )
        # laid out by draw_strip (room for its two-line title): saved as drawn
        save_figure(fig, os.path.join(out_dir, f"{fig_name}.png"), dpi=FIGURE_DPI)
        numbers[fig_name] = {
            "paper": paper_class,
            "ours": call.label,
            "flow": flow,
            "orbit_constant": c0,
            "bending_stiffness": kb,
            **m,
        }
        md.append(
            f"| {fig_name} | {flow}, C0 = {fmt_orbit(c0)}, k_b* = {kb:g} | {paper_class} | "
            f"{call.label} | {m['largest_bend_deg']:.1f} | {m['ends_turned_deg']:.1f} | "
            f"{m['one_sided']:.2f} | {m['loop']:.2f} |"
        )
    agree = sum(v["paper"] == v["ours"] for v in numbers.values())
    untuned = {
        k: v
        for k, v in numbers.items()
        if (v["orbit_constant"], v["bending_stiffness"]) not in CALIBRATION_CELLS
        or v["flow"] != "shear"
    }
    agree_untuned = sum(v["paper"] == v["ours"] for v in untuned.values())
    md.append(
        f"\n**Agreement: {agree} / {len(numbers)}** examples; without the cells read "
        f"leniently in Table III: **{agree_untuned} / {len(untuned)}** (no cut of the "
        "classes was placed on a paper's figure).\n"
    )
    shown = _class_gallery(os.path.join(out_dir, "classes.png"), data["gallery"])
    missing = [c for c in CLASS_COLOURS if c is not None and c not in shown]
    md.append(
        "`classes.png`: one Table III run per class this model produced (last half "
        "period, XY and XZ): "
        + ", ".join(f"{k} ({v})" for k, v in shown.items())
        + (f". Not produced by any run of this grid: {', '.join(missing)}" if missing else "")
        + ".\n"
    )
    write_text(os.path.join(out_dir, "figs13-17.md"), "\n".join(md) + "\n")
    columns = ["largest_bend_deg", "ends_turned_deg", "one_sided", "loop", "max_tilt_deg"]
    write_rounded_csv(
        os.path.join(out_dir, "figs13-17.csv"),
        ["figure", "flow", "orbit_constant", "bending_stiffness", "paper", "ours", *columns],
        [
            [
                k,
                v["flow"],
                v["orbit_constant"],
                v["bending_stiffness"],
                v["paper"],
                v["ours"],
                *(v[c] for c in columns),
            ]
            for k, v in numbers.items()
        ],
    )
    return numbers


def _class_gallery(
    path: str, gallery: list[tuple[str, float, float, np.ndarray]]
) -> dict[str, str]:
    """One strip pair (XY, XZ) per class of ``gallery``; returns class -> case (no chart
    without any class)."""
    if not gallery:
        return {}
    plt = pyplot()
    fig, axes = plt.subplots(
        2 * len(gallery), 1, figsize=(12, 1.35 * 2 * len(gallery)), squeeze=False
    )
    shown = {}
    for i, (label, c0, kb, frames) in enumerate(gallery):
        for j, (dims, name) in enumerate((((0, 1), "XY"), ((0, 2), "XZ"))):
            ax = axes[2 * i + j, 0]
            snapshot_row(ax, frames, dims, name)
            if j == 0:
                ax.set_title(
                    f"{label}: C0 = {fmt_orbit(c0)}, k_b* = {kb:g}", fontsize=9, loc="left"
                )
        shown[label] = f"C0 = {fmt_orbit(c0)}, k_b* = {kb:g}"
    save_chart(fig, path)
    return shown


# ---------------------------------------------------------------------------------------
# Figs. 10-12
# ---------------------------------------------------------------------------------------
def write_fig10(out_dir: str, data: dict[str, Any]) -> dict[str, Any]:
    """``fig10.png`` (the end-to-end vector on the unit sphere), ``fig10.csv``, ``fig10.md``."""
    plt = pyplot()
    periods = data["periods"]
    numbers: dict[str, Any] = {}
    fig = plt.figure(figsize=(9, 4.5))
    rows = []
    for i, case in enumerate(data["cases"]):
        c0, kb, p = case["orbit_constant"], case["bending_stiffness"], case["p"]
        ax = fig.add_subplot(1, 2, i + 1, projection="3d")
        u, v = np.mgrid[0 : 2 * np.pi : 25j, 0 : np.pi / 2 : 10j]
        ax.plot_wireframe(
            np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v), color="0.85", lw=0.4
        )
        ax.plot(p[:, 0], p[:, 1], p[:, 2], lw=0.8, color="#08519c")
        ax.set_xlabel("X")
        ax.set_ylabel("Y")
        ax.set_zlabel("Z")
        ax.set_box_aspect((1, 1, 0.5))
        first, last = case["rock_angle_first_deg"], case["rock_angle_last_deg"]
        ax.set_title(
            f"C0 = {c0:g}, k_b* = {kb:g}: drift {case['drift']}\n"
            f"lambda_xz {degrees(first, '.1f')} -> {degrees(last, '.1f')} deg",
            fontsize=9,
        )
        numbers[f"C0={c0:g},kb={kb:g}"] = {
            "rock_angle_first_deg": first,
            "rock_angle_last_deg": last,
            "drift": case["drift"],
            "rate_deg_per_period": case["rate_deg_per_period"],
        }
        rows += [[c0, kb, float(t), *map(float, q)] for t, q in zip(case["times"], p)]
    save_chart(fig, os.path.join(out_dir, "fig10.png"))
    write_rounded_csv(
        os.path.join(out_dir, "fig10.csv"), ["C0", "k_b", "time", "px", "py", "pz"], rows
    )
    md = [
        f"# Fig. 10: orbit trajectories of flexible fibers ({periods:g} periods)\n",
        "Paper: C0 = 0.2 (k_b* = 30) drifts towards the XY plane (lambda_xz -> 90 deg), "
        "C0 = 0.05 (k_b* = 20) slowly towards the Z axis (lambda_xz -> 0).\n",
    ]
    md += [
        f"- {k}: lambda_xz {degrees(v['rock_angle_first_deg'])} -> "
        f"{degrees(v['rock_angle_last_deg'])} "
        f"deg, drift {v['drift']} ({v['rate_deg_per_period']:+.3f} deg/period)"
        for k, v in numbers.items()
    ]
    write_text(os.path.join(out_dir, "fig10.md"), "\n".join(md) + "\n")
    return numbers


def _plot_series(ax, series: list[tuple[float, dict, np.ndarray, np.ndarray]]) -> None:
    """One line per stiffness of a Fig. 11/12 panel; the stiff reference is the solid black
    line, as in the paper."""
    for kb, _rec, x, y in series:
        style = {"color": "k", "lw": 2} if kb == STIFF_BENDING else {"lw": 1, "marker": "."}
        ax.plot(x, y, label=f"k_b* = {kb:g}", ms=3, **style)


def _finish_panel(ax, title: str, ylabel: str) -> None:
    """Title, axis labels (time in periods) and legend of a Fig. 11/12 panel."""
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("periods")
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7, ncol=2)


def write_fig11(out_dir: str, data: dict[str, Any]) -> dict[str, Any]:
    """``fig11.png`` (rock angle against periods per panel), ``fig11.csv``, ``fig11.md``."""
    plt = pyplot()
    panels = data["panels"]
    fig, axes = plt.subplots(
        2,
        len(panels) // 2 if len(panels) > 2 else 1,
        figsize=(5 * max(1, len(panels) // 2), 6.5),
        squeeze=False,
    )
    numbers: dict[str, Any] = {}
    rows = []
    for idx, panel in enumerate(panels):
        flow, c0 = panel["flow"], panel["orbit_constant"]
        ax = axes[idx % 2, idx // 2]
        key = f"{flow} C0={fmt_orbit(c0)}"
        numbers[key] = {}
        _plot_series(ax, panel["series"])
        for kb, rec, x, lam in panel["series"]:
            numbers[key][kb] = {
                "drift": rec["summary"]["drift"],
                "rate_deg_per_period": rec["summary"]["drift_rate_deg_per_period"],
                "first_deg": float(lam[0]) if len(lam) else None,
                "last_deg": float(lam[-1]) if len(lam) else None,
            }
            rows += [[flow, c0, kb, float(xi), float(li)] for xi, li in zip(x, lam)]
        _finish_panel(
            ax,
            f"({'a' if flow == 'shear' else 'b'}) {flow}, C0 = {fmt_orbit(c0)}",
            "lambda_xz [deg]",
        )
    save_chart(fig, os.path.join(out_dir, "fig11.png"))
    write_rounded_csv(
        os.path.join(out_dir, "fig11.csv"), ["flow", "C0", "k_b", "periods", "rock_angle_deg"], rows
    )
    md = [
        "# Fig. 11: rock angle against periods\n",
        "| panel | k_b* | first lambda_xz [deg] | last | drift | rate [deg/period] |",
        "|---|---|---|---|---|---|",
    ]
    md += [
        f"| {p} | {kb:g} | {degrees(v['first_deg'])} | {degrees(v['last_deg'])} | "
        f"{v['drift']} | {v['rate_deg_per_period']:+.3f} |"
        for p, d in numbers.items()
        for kb, v in d.items()
    ]
    write_text(os.path.join(out_dir, "fig11.md"), "\n".join(md) + "\n")
    return numbers


def write_fig12(out_dir: str, data: dict[str, Any]) -> dict[str, Any]:
    """``fig12.png`` (period against periods per panel), ``fig12.csv``, ``fig12.md``."""
    plt = pyplot()
    panels, flows, late, rigid = data["panels"], data["flows"], data["late"], data["rigid"]
    ncol = max(1, (len(panels) + 1) // 2)
    fig, axes = plt.subplots(2, ncol, figsize=(5 * ncol, 6.5), squeeze=False)
    rows = []
    for idx, panel in enumerate(panels):
        flow, c0 = panel["flow"], panel["orbit_constant"]
        ax = axes[idx % 2, idx // 2]
        _plot_series(ax, panel["series"])
        for kb, _rec, x, periods in panel["series"]:
            rows += [[flow, c0, kb, int(xi), float(pi)] for xi, pi in zip(x, periods)]
        ax.axhline(rigid, color="k", ls="--", lw=1, label="rigid (Jeffery)")
        _finish_panel(ax, f"{flow}, C0 = {fmt_orbit(c0)}", "period [strain]")
    save_chart(fig, os.path.join(out_dir, "fig12.png"))
    write_rounded_csv(
        os.path.join(out_dir, "fig12.csv"), ["flow", "C0", "k_b", "period_index", "period"], rows
    )
    md = [
        "# Fig. 12: orbit period against periods\n",
        f"Rigid chain (closed-form a_re, Jeffery): {rigid:.3f}. C0 = inf, mean of the last "
        f"{data['late_periods']} periods:\n",
        "| flow | " + " | ".join(f"k_b* = {kb:g}" for kb in sorted(late[flows[0]])) + " |",
        "|---|" + "---|" * len(late[flows[0]]),
    ]
    for flow in flows:
        md.append(
            f"| {flow} | "
            + " | ".join(
                f"{late[flow][kb]:.2f} ({late[flow][kb] / rigid:.3f})" for kb in sorted(late[flow])
            )
            + " |"
        )
    md.append(
        "\n(ratio to the rigid period in parentheses; the paper: periods at large C "
        "fall below the rigid one and decrease with decreasing k_b*)\n"
    )
    write_text(os.path.join(out_dir, "fig12.md"), "\n".join(md) + "\n")
    return {"inf_late_periods": late, "rigid_period": rigid}


# ---------------------------------------------------------------------------------------
# Sensitivity study
# ---------------------------------------------------------------------------------------
def write_sensitivity(out_dir: str, data: dict[str, Any]) -> dict[str, Any]:
    """``sensitivity.md`` (counts per reading, the cells that change) and ``.csv``."""
    results, t2, t3, tags = data["results"], data["table2"], data["table3"], data["tags"]
    md = [
        "# Sensitivity of Tables II and III to the open choices\n",
        "One factor changed at a time from the default reading "
        f"({', '.join(f'{k}={v}' for k, v in data['default'].items())}).\n",
        "| reading | Table II agreeing / legible | (text-backed) | Table III agreeing / "
        "classified | Table II CPU [s] |",
        "|---|---|---|---|---|",
    ]
    for tag in tags:
        r = results[tag]
        md.append(
            f"| {tag} | {r['table2']['matching']} / {r['table2']['compared']} | "
            f"{r['table2']['matching_text']} / {r['table2']['compared_text']} | "
            f"{r['table3']['matching']} / {r['table3']['compared']} | "
            f"{r['cpu_time_s']:.0f} |"
        )
    md.append("\n## Table II cells that change with the reading\n")
    changed2 = [k for k in t2[tags[0]] if len({t2[t][k] for t in tags}) > 1]
    md.append(
        markdown_table(
            ["flow, C0, k_b*", "paper"] + tags,
            [
                [
                    f"{f}, {fmt_orbit(c)}, {kb:g}",
                    PAPER_SYMBOL.get(PAPER_TABLE2[f, c, kb][0] or "", "?"),
                ]
                + [t2[t][(f, c, kb)] for t in tags]
                for f, c, kb in changed2
            ],
        )
        if changed2
        else "None."
    )
    md.append("\n## Table III cells that change with the reading\n")
    changed3 = [k for k in t3[tags[0]] if len({t3[t][k] for t in tags}) > 1]
    md.append(
        markdown_table(
            ["C0, k_b*", "paper"] + tags,
            [
                [
                    f"{fmt_orbit(c)}, {kb:g}",
                    "/".join(sorted(PAPER_TABLE3.get((c, kb), (None,))[0] or ["-"])),
                ]
                + [t3[t][(c, kb)] or "undecided" for t in tags]
                for c, kb in changed3
            ],
        )
        if changed3
        else "None."
    )
    write_text(os.path.join(out_dir, "sensitivity.md"), "\n".join(md) + "\n")
    write_rounded_csv(
        os.path.join(out_dir, "sensitivity.csv"),
        [
            "reading",
            "table2_matching",
            "table2_compared",
            "table2_matching_text",
            "table2_compared_text",
            "table3_matching",
            "table3_compared",
        ],
        [
            [
                t,
                results[t]["table2"]["matching"],
                results[t]["table2"]["compared"],
                results[t]["table2"]["matching_text"],
                results[t]["table2"]["compared_text"],
                results[t]["table3"]["matching"],
                results[t]["table3"]["compared"],
            ]
            for t in tags
        ],
    )
    return results


__all__ = [
    "CLASS_COLOURS",
    "PAPER_SYMBOL",
    "write_fig10",
    "write_fig11",
    "write_fig12",
    "write_figs13_17",
    "write_sensitivity",
    "write_table2",
    "write_table3",
]

"""``fibersim reproduce NAME --out DIR``: the paper's results, rigid, near-wall and flexible.

NAME is one of fig4, fig5, fig6, table1, fig7, fig8, fig9 (Skjetne, Ross & Klingenberg
1997, Secs. III A-B, this module), fig10, fig11, fig12, table2, table3, figs13-17
(Sec. III C, ``fibersim.reproduce_flex``), sensitivity (the study of the choices the
paper leaves open), or all (every paper result, not the sensitivity study). Each writes
``NAME.png`` (matplotlib, Agg), ``NAME.csv`` (the plotted data) and ``NAME.md`` (the
comparison with the paper's numbers) into DIR, atomically. The same is available from Python::

    from fibersim import reproduce
    numbers = reproduce.fig4("out", quick=True)   # dict of the measured numbers

``quick=True`` (``--quick``) uses fewer points and shorter runs (the test suite's
reduced versions). Parameters, measurement definitions and the discussion of
every difference from the paper are in docs/VALIDATION.md. Everything is
dimensionless; periods are strain units.
"""

from __future__ import annotations

import argparse
import math
import os
import time
from collections.abc import Callable
from dataclasses import asdict
from typing import Any

import numpy as np

from fibersim.io.atomic import save_figure, write_text
from fibersim.model import initial, jeffery, rpy
from fibersim.params import DEFAULT_WALL_ROUGHNESS
from fibersim.science.orbits import end_to_end, fmt_orbit
from fibersim.studies.reproduce_core import (
    DEFAULT_RTOL,
    FIGURE_DPI,
    WALL_RTOL,
    WallRun,
    contact_distance,
    jeffery_rotation_rate,
    last_period,
    measured_orbit_constant,
    measured_period,
    measured_rock_angles,
    measured_spin_count,
    stiff_fiber,
    unbounded_run,
    wall_run,
    write_rounded_csv,
)
from fibersim.studies.reproduce_core import check_out_dir as _check_out
from fibersim.studies.reproduce_core import markdown_table as _md_table
from fibersim.studies.reproduce_core import pyplot as _plt
from fibersim.studies.reproduce_flex import COMMANDS as FLEX_COMMANDS
from fibersim.studies.reproduce_flex import DEFAULT_READING, Reading

KAPPA_PAIRS = ((0.1, 0.1), (0.1, 0.0))
"""``(kappa1, kappa2)`` of Figs. 4-5 (squares and circles of the paper)."""

FIG4_ORBITS = (0.05, 0.1, 0.2, 0.5, 2.0, 189.0)
"""The paper's orbit constants for the period scan (Sec. III A)."""

TABLE1_ORBITS = (math.inf, 2.0, 0.5, 0.1, 0.05)
FIG6_ORBITS = (0.05, 0.1, 0.5)
ORBIT_RTOL = 1e-7
"""Tolerance of the Fig. 6 / Table I runs. At 1e-5 the integration error alone drifts the
C0 = 0.05 orbit by -0.01 deg of lambda_xz per half period (0.998 in Table I's C column after
two periods); at 1e-7 the drift is below 1e-3 deg per half period (measured, N = 15)."""
WALL_FIBER = {"beads": 15, "kappa1": 0.0, "kappa2": 0.1}
"""Fig. 7 fiber (paper: N = 15, kappa1 = 0, kappa2 = 0.1); used for Figs. 8-9 as well."""

FIG7_START = 7.5
"""Initial centre-of-mass height of Fig. 7 (the paper does not state it): 0.915 of the
contact distance a_r/2 = 8.2, so the C = inf orbit would penetrate the wall by 0.7."""

FIG7_TREATMENTS = {
    # (a) has no lubrication, so the loose tolerance is converged (d_cm after 3 periods
    # 8.1055 at rtol 1e-5, 1e-6 and 1e-7, measured); (b) and (c) need WALL_RTOL.
    # (a) and (b) are the paper's smooth wall; (c) is the rough wall the paper reads its
    # delta_shift = 0.05 as (~500 nm): roughness 0.05 (docs/VALIDATION.md)
    "a": {"hydrodynamics": False, "shift": 0.0, "label": "(a) repulsion only",
          "rtol": DEFAULT_RTOL, "roughness": 0.0},
    "b": {"hydrodynamics": True, "shift": 0.0, "label": "(b) + wall hydrodynamics",
          "roughness": 0.0},
    "c": {"hydrodynamics": True, "shift": 0.05, "roughness": DEFAULT_WALL_ROUGHNESS,
          "label": f"(c) + delta_shift = 0.05, roughness {DEFAULT_WALL_ROUGHNESS:g}"},
}
FIG7_QUARTER = "c, d_cm(0) = a_r/4"
"""The fourth Fig. 7 run: treatment (c) from a quarter fiber length (d_cm(0) = a_r/4 = 4.1), a
start the smooth wall could not follow (docs/VALIDATION.md)."""
FIG8_ORBITS = (0.05, 0.1, 0.5, math.inf)
FIG8_CASES = (("shear", 30.0), ("shear", 2500.0), ("parabolic", 2500.0))


_CACHE: dict[tuple[str, bool], Any] = {}








def _num(x: float, fmt: str) -> str:
    """A number for a table; "-" for a missing (NaN) one, never the text 'nan'."""
    return "-" if isinstance(x, float) and math.isnan(x) else format(x, fmt)




# Fig. 4 and 5: period scan ------------------------------------------------------------
def _suffix(hydrodynamics: str) -> str:
    """File-name suffix of a result with bead interactions (``fig4-rpy``); none without."""
    return "" if hydrodynamics == "free-draining" else f"-{hydrodynamics}"


def _period_scan(quick: bool, hydrodynamics: str = "free-draining") -> dict[str, Any]:
    key = (f"scan{_suffix(hydrodynamics)}", quick)
    if key in _CACHE:
        return _CACHE[key]
    beads = (4, 12, 20) if quick else tuple(range(4, 21))
    orbits = (0.05, math.inf) if quick else FIG4_ORBITS
    periods = 2.2
    rows, start = [], time.perf_counter()
    for k1, k2 in KAPPA_PAIRS:
        for n in beads:
            fiber = stiff_fiber(n, k1, k2)
            closed = initial.rigid_equivalent_aspect_ratio(fiber)
            # run periods count the free-draining rigid period: cover as many of the model's
            run_periods = periods if hydrodynamics == "free-draining" else periods * (
                rpy.rigid_period(n, fiber.spacing) / initial.rigid_period(fiber))
            for c0 in orbits:
                for flow in ("shear", "parabolic"):
                    res = unbounded_run(fiber, flow, c0, run_periods,
                                        hydrodynamics=hydrodynamics)
                    rows.append({"kappa1": k1, "kappa2": k2, "beads": n,
                                 "aspect_ratio": fiber.aspect_ratio, "orbit_constant": c0,
                                 "flow": flow, "period": measured_period(res),
                                 "closed_form_a_re": closed,
                                 "closed_form_period": jeffery.period(closed),
                                 "wall_time_s": res.wall_time})
    scan = {"rows": rows, "wall_time_s": time.perf_counter() - start, "periods": periods}
    _CACHE[key] = scan
    return scan


def _per_fiber(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    fibers: dict[tuple[float, float, int], list[dict[str, Any]]] = {}
    for r in rows:
        fibers.setdefault((r["kappa1"], r["kappa2"], r["beads"]), []).append(r)
    out = []
    for (k1, k2, n), rs in fibers.items():
        p = np.array([r["period"] for r in rs])
        mean = float(p.mean())
        a_re = jeffery.aspect_ratio_from_period(mean)
        out.append({"kappa1": k1, "kappa2": k2, "beads": n,
                    "aspect_ratio": rs[0]["aspect_ratio"], "period_mean": mean,
                    "spread": float((p.max() - p.min()) / mean),
                    "shear_vs_parabolic": float(max(
                        abs(a["period"] - b["period"]) / mean
                        for a in rs for b in rs if a["flow"] == "shear"
                        and b["flow"] == "parabolic"
                        and a["orbit_constant"] == b["orbit_constant"])),
                    "a_re": a_re, "a_re_over_a_r": a_re / rs[0]["aspect_ratio"],
                    "closed_form_a_re": rs[0]["closed_form_a_re"]})
    return out


def fig4(out_dir: str, quick: bool = False, hydrodynamics: str = "free-draining"
         ) -> dict[str, Any]:
    """Orbit period against aspect ratio, N = 4..20, both kappa pairs, both flows.

    ``hydrodynamics="rpy"`` runs the same scan with bead interactions and writes
    ``fig4-rpy.*`` (the closed forms are then the free-draining references). Returns
    ``max_spread`` (largest relative spread of the period over C and flow for one
    fiber), ``max_shear_vs_parabolic``, ``max_closed_form_error`` (relative deviation
    from the closed-form rigid-chain period) and the per-fiber table.
    """
    out_dir = _check_out(out_dir)
    scan = _period_scan(quick, hydrodynamics)
    fibers = _per_fiber(scan["rows"])
    tag = _suffix(hydrodynamics)
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    grid = np.linspace(3.5, 25, 200)
    ax.plot(grid, [jeffery.period(r) for r in grid], "k-", label="Jeffery, spheroid r = a_r")
    for (k1, k2), marker in zip(KAPPA_PAIRS, ("s", "o")):
        fs = [f for f in fibers if (f["kappa1"], f["kappa2"]) == (k1, k2)]
        ax.plot([f["aspect_ratio"] for f in fs], [f["period_mean"] for f in fs], marker,
                mfc="none", label=f"chain, kappas ({k1:g}, {k2:g})")
    ax.set_xlabel("aspect ratio a_r")
    ax.set_ylabel("period T gammadot (strain)")
    ax.set_title(f"Fig. 4: orbit period (all C, shear and parabolic){tag}")
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, os.path.join(out_dir, f"fig4{tag}.png"), dpi=FIGURE_DPI)
    header = ["kappa1", "kappa2", "beads", "aspect_ratio", "orbit_constant", "flow", "period",
              "closed_form_period", "wall_time_s"]
    write_rounded_csv(os.path.join(out_dir, f"fig4{tag}.csv"), header,
              [[r[h] if not isinstance(r[h], float) or math.isfinite(r[h]) else "inf"
                for h in header] for r in scan["rows"]])
    max_spread = max(f["spread"] for f in fibers)
    max_flow = max(f["shear_vs_parabolic"] for f in fibers)
    closed_err = max(abs(r["period"] - r["closed_form_period"]) / r["closed_form_period"]
                     for r in scan["rows"])
    md = [f"# Fig. 4: orbit period against aspect ratio{' (quick)' if quick else ''}"
          f"{_hydro_title(hydrodynamics)}\n",
          "Paper: \"The period is independent of orbit constant, and identical for simple "
          "shear and parabolic velocity profiles.\" Target: within 1e-4.\n",
          f"- runs: {len(scan['rows'])} ({scan['periods']} periods each, seulex3, rtol "
          f"{DEFAULT_RTOL:g}), wall time {scan['wall_time_s']:.1f} s",
          f"- orbit constants: {', '.join(fmt_orbit(c) for c in sorted({r['orbit_constant'] for r in scan['rows']}))}",  # noqa: E501
          f"- largest relative spread of one fiber's period over C and flow: {max_spread:.2e}",
          f"- largest shear-vs-parabolic difference at equal C: {max_flow:.2e}",
          f"- largest deviation from the closed-form rigid-chain period: {closed_err:.2e}",
          f"- verdict: {'MATCH' if max_spread < 1e-4 else 'DIFFERS'} (spread < 1e-4)\n",
          _md_table(["kappas", "N", "a_r", "T (mean)", "spread", "a_re/a_r"],
                    [[f"({f['kappa1']:g}, {f['kappa2']:g})", str(f["beads"]),
                      f"{f['aspect_ratio']:.2f}", f"{f['period_mean']:.4f}",
                      f"{f['spread']:.1e}", f"{f['a_re_over_a_r']:.4f}"] for f in fibers])]
    if tag:
        md.append(_rpy_note(fibers))
    write_text(os.path.join(out_dir, f"fig4{tag}.md"), "\n".join(md))
    return {"max_spread": max_spread, "max_shear_vs_parabolic": max_flow,
            "max_closed_form_error": closed_err, "fibers": fibers,
            "runs": len(scan["rows"]), "wall_time_s": scan["wall_time_s"]}


def fig5(out_dir: str, quick: bool = False, hydrodynamics: str = "free-draining"
         ) -> dict[str, Any]:
    """``a_re/a_r`` against ``a_r`` for both kappa pairs, with Burgers' and Cox's references.

    ``hydrodynamics="rpy"``: the same from fig4's rpy scan, written as ``fig5-rpy.*``.

    Returns ``ratios`` {(kappa1, kappa2): [(a_r, a_re/a_r), ...]} sorted by a_r,
    ``min``/``max`` of all ratios and ``falling`` (True if each series decreases).
    """
    out_dir = _check_out(out_dir)
    fibers = _per_fiber(_period_scan(quick, hydrodynamics)["rows"])
    tag = _suffix(hydrodynamics)
    series = {}
    for pair in KAPPA_PAIRS:
        fs = sorted((f for f in fibers if (f["kappa1"], f["kappa2"]) == pair),
                    key=lambda f: f["aspect_ratio"])
        series[pair] = [(f["aspect_ratio"], f["a_re_over_a_r"], f["closed_form_a_re"]
                         / f["aspect_ratio"]) for f in fs]
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    for pair, marker in zip(KAPPA_PAIRS, ("s", "o")):
        ax.plot([s[0] for s in series[pair]], [s[1] for s in series[pair]], marker,
                mfc="none", label=f"chain, kappas ({pair[0]:g}, {pair[1]:g})")
    grid = np.linspace(4, 25, 100)
    ax.axhline(0.74, color="k", label="Burgers: 0.74")
    ax.plot(grid, 1.24 / np.sqrt(np.log(grid)), "k--", label="Cox: 1.24/sqrt(ln a_r)")
    ax.set_ylim(0.69, 0.90)
    ax.set_xlabel("aspect ratio a_r")
    ax.set_ylabel("a_re / a_r")
    ax.set_title(f"Fig. 5: equivalent aspect ratio{tag}")
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, os.path.join(out_dir, f"fig5{tag}.png"), dpi=FIGURE_DPI)
    rows = [[pair[0], pair[1], a, r, c] for pair in KAPPA_PAIRS for a, r, c in series[pair]]
    write_rounded_csv(os.path.join(out_dir, f"fig5{tag}.csv"),
              ["kappa1", "kappa2", "aspect_ratio", "a_re_over_a_r", "closed_form_ratio"], rows)
    values = [s[1] for pair in KAPPA_PAIRS for s in series[pair]]
    falling = all(all(b[1] < a[1] for a, b in zip(series[p], series[p][1:]))
                  for p in KAPPA_PAIRS)
    closed_dev = max(abs(s[1] - s[2]) for p in KAPPA_PAIRS for s in series[p])
    md = [f"# Fig. 5: a_re/a_r against a_r{' (quick)' if quick else ''}"
          f"{_hydro_title(hydrodynamics)}\n",
          "Paper: a_re/a_r about 0.71 to 0.75, decreasing with a_r; Burgers 0.74 for long "
          "cylinders.\n",
          f"- range measured: {min(values):.4f} to {max(values):.4f}",
          f"- falling with a_r in both series: {falling}",
          f"- largest deviation from the closed form sqrt(1 + l^2 (N^2-1)/2)/a_r: "
          f"{closed_dev:.1e}",
          f"- verdict: {'MATCH' if falling and 0.70 < min(values) and max(values) < 0.76 else 'DIFFERS'}\n",  # noqa: E501
          _md_table(["kappas", "a_r", "a_re/a_r", "closed form"],
                    [[f"({r[0]:g}, {r[1]:g})", f"{r[2]:.2f}", f"{r[3]:.5f}", f"{r[4]:.5f}"]
                     for r in rows])]
    write_text(os.path.join(out_dir, f"fig5{tag}.md"), "\n".join(md))
    return {"ratios": series, "min": min(values), "max": max(values), "falling": falling,
            "max_closed_form_deviation": closed_dev}


def _hydro_title(hydrodynamics: str) -> str:
    return "" if hydrodynamics == "free-draining" else (
        f", with {hydrodynamics} hydrodynamic interactions (not the paper's model: the "
        "closed forms and verdicts are the free-draining references)")


def _rpy_note(fibers: list[dict[str, Any]]) -> str:
    """The change of the equivalent aspect ratio against the free-draining closed form."""
    rows = [[f"({f['kappa1']:g}, {f['kappa2']:g})", str(f["beads"]), f"{f['aspect_ratio']:.2f}",
             f"{f['a_re']:.4f}",
             f"{rpy.rigid_equivalent_aspect_ratio(f['beads'], 1 + f['kappa1'] + f['kappa2']):.4f}",
             f"{f['closed_form_a_re']:.4f}",
             f"{f['a_re'] / f['closed_form_a_re'] - 1:+.4f}"] for f in fibers]
    return ("\n## Equivalent aspect ratio with interactions against free-draining\n\n"
            "Rigid RPY: the rigid straight chain's value from its RPY resistance "
            "(`fibersim.model.rpy.rigid_equivalent_aspect_ratio`); relative change: measured "
            "against the free-draining closed form.\n\n"
            + _md_table(["kappas", "N", "a_r", "a_re (measured)", "a_re rigid RPY",
                         "a_re free-draining (closed form)", "relative change"], rows))


# Fig. 6 and Table I: orbits of the standard stiff fiber ---------------------------------------
def _orbit_run(c0: float, quick: bool, periods: float, frames: int, flow: str = "shear"):
    key = (f"orbit-{c0}-{periods}-{frames}-{flow}", quick)
    if key not in _CACHE:
        _CACHE[key] = unbounded_run(stiff_fiber(), flow, c0, periods, rtol=ORBIT_RTOL,
                                    frames_per_period=frames)
    return _CACHE[key]


def fig6(out_dir: str, quick: bool = False) -> dict[str, Any]:
    """End-to-end trajectories (4th period) against Jeffery's orbits, C = 0.05, 0.1, 0.5.

    Jeffery's curves use the equivalent aspect ratio measured from the run's
    period and the orbit constant measured along the plotted period. Returns
    ``max_deviation_deg`` {C: largest |theta_sim - theta_Jeffery(phi_sim)|}.
    """
    out_dir = _check_out(out_dir)
    periods = 2.2 if quick else 4.05
    plt = _plt()
    fig = plt.figure(figsize=(9, 4.2))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    u, v = np.mgrid[0:2 * np.pi:30j, 0:np.pi:15j]
    ax3.plot_wireframe(np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v),
                       color="0.85", linewidth=0.4)
    deviations, rows, start = {}, [], time.perf_counter()
    for c0 in FIG6_ORBITS:
        res = _orbit_run(c0, quick, periods, 100)
        a_re = jeffery.aspect_ratio_from_period(measured_period(res))
        c_meas = measured_orbit_constant(res, a_re)
        t0, t1 = last_period(res)
        use = (res.times >= t0) & (res.times <= t1)
        p = end_to_end(res.positions)[use]
        p = p * np.sign(p[:, 2:3] + 1e-300)  # the axis p ~ -p: upper hemisphere
        theta = np.arccos(np.clip(p[:, 2], -1, 1))
        phi = np.arctan2(p[:, 0], p[:, 1])
        expected = jeffery.theta_of_phi(phi, a_re, c_meas)
        deviations[c0] = float(np.degrees(np.max(np.abs(theta - expected))))
        grid = np.linspace(-np.pi, np.pi, 400)
        th = jeffery.theta_of_phi(grid, a_re, c_meas)
        ax3.plot(p[:, 0], p[:, 1], p[:, 2], "o", mfc="none", ms=3)
        ax3.plot(np.sin(th) * np.sin(grid), np.sin(th) * np.cos(grid), np.cos(th), "k-", lw=1)
        ax2.plot(np.degrees(phi), np.degrees(theta), "o", mfc="none", ms=3,
                 label=f"C = {c0:g} (measured {c_meas:.4f})")
        ax2.plot(np.degrees(grid), np.degrees(th), "k-", lw=1)
        rows += [[c0, float(a), float(b), float(e)] for a, b, e in zip(phi, theta, expected)]
    ax3.set_xlabel("X (flow)")
    ax3.set_ylabel("Y")
    ax3.set_zlabel("Z (vorticity)")
    ax3.set_title("Fig. 6: end-to-end vector, last period")
    ax2.set_xlabel("phi (deg, from Y)")
    ax2.set_ylabel("theta (deg, from Z)")
    ax2.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, os.path.join(out_dir, "fig6.png"), dpi=FIGURE_DPI)
    write_rounded_csv(os.path.join(out_dir, "fig6.csv"),
              ["orbit_constant", "phi_rad", "theta_rad", "theta_jeffery_rad"], rows)
    md = [f"# Fig. 6: trajectories against Jeffery's orbits{' (quick)' if quick else ''}\n",
          "Paper: \"The agreement is excellent\" (N = 15, kappas 0.1, k_b* = 2500, the fourth "
          "full period).\n",
          f"- periods run: {periods}; plotted: the last full period; wall time "
          f"{time.perf_counter() - start:.1f} s (shared with Table I when cached)",
          _md_table(["C0", "max abs(theta - theta_Jeffery) (deg)"],
                    [[f"{c:g}", f"{d:.2e}"] for c, d in deviations.items()])]
    write_text(os.path.join(out_dir, "fig6.md"), "\n".join(md))
    return {"max_deviation_deg": deviations}


def table1(out_dir: str, quick: bool = False) -> dict[str, Any]:
    """Ratios of simulated to Jeffery quantities, N = 15, kappas 0.1, k_b* = 2500.

    Columns: period ``T`` (Jeffery at the closed-form rigid-chain ``a_re``), spin
    count ``n``, ``lambda_xz``, ``lambda_yz`` and the orbit constant ``C`` (Jeffery
    values at the same ``a_re`` and the start's ``C0``). Returns
    ``ratios`` {C0: {column: ratio}} and ``absolute`` (the measured values).
    """
    out_dir = _check_out(out_dir)
    periods = 2.2 if quick else 3.05
    fiber = stiff_fiber()
    a_re = initial.rigid_equivalent_aspect_ratio(fiber)
    ratios, absolute, rows, start = {}, {}, [], time.perf_counter()
    for c0 in TABLE1_ORBITS:
        res = _orbit_run(c0, quick, periods, 400)
        period = measured_period(res)
        spin = measured_spin_count(res)
        lam_xz, lam_yz = measured_rock_angles(res)
        c_meas = measured_orbit_constant(res, a_re)
        theory = {"T": jeffery.period(a_re), "n": jeffery.spin_count(a_re, c0),
                  "lambda_xz": jeffery.rock_angle_xz(a_re, c0),
                  "lambda_yz": jeffery.rock_angle_yz(c0), "C": c0}
        sim = {"T": period, "n": spin, "lambda_xz": lam_xz, "lambda_yz": lam_yz, "C": c_meas}
        ratio = {}
        for k in theory:
            if math.isinf(theory[k]):
                ratio[k] = 1.0 if math.isinf(sim[k]) else math.nan
            elif theory[k] == 0.0:
                ratio[k] = math.nan  # n = 0 at C = inf: a ratio has no meaning
            else:
                ratio[k] = sim[k] / theory[k]
        ratios[c0], absolute[c0] = ratio, {"sim": sim, "jeffery": theory}
        rows.append([c0] + [sim[k] for k in theory] + [theory[k] for k in theory]
                    + [ratio[k] for k in theory])
    wall = time.perf_counter() - start
    cols = ["T", "n", "lambda_xz", "lambda_yz", "C"]

    def cell(r: float) -> str:
        return "-" if math.isnan(r) else f"{r:.3f}"

    table_rows = [[fmt_orbit(c)] + [cell(ratios[c][k]) for k in cols] for c in TABLE1_ORBITS]
    fine_rows = [[fmt_orbit(c)] + ["-" if math.isnan(ratios[c][k]) else f"{ratios[c][k]:.6f}"
                                for k in cols] for c in TABLE1_ORBITS]
    inf_spin = absolute[math.inf]["sim"]["n"]
    md = [f"# Table I: simulation / Jeffery{' (quick)' if quick else ''}\n",
          "Paper: every ratio 1.00 (N = 15, kappas 0.1, k_b* = 2500). Jeffery values at the "
          f"closed-form a_re = {a_re:.6f} and the start's C0.\n",
          _md_table(["C0"] + cols, table_rows),
          "\nThe same ratios to six decimals:\n",
          _md_table(["C0"] + cols, fine_rows),
          f"\n- C0 = inf: Jeffery's n is 0; measured n = {inf_spin:.1e} (no ratio).",
          f"- runs of {periods} periods (rtol {ORBIT_RTOL:g}), frames every period/400; "
          f"wall time {wall:.1f} s",
          "- T: mean full period after the first; n: |integral of w_mid . p dt|/(2 pi) over "
          "the last period; lambda_xz: angle of p from Z at the last two XZ crossings; "
          "lambda_yz: largest YZ-projection angle over the last period; C: mean of Eq. 2 "
          "along the last period."]
    text = "\n".join(md)
    write_text(os.path.join(out_dir, "table1.md"), text)
    header = (["orbit_constant"] + [f"sim_{k}" for k in cols] + [f"jeffery_{k}" for k in cols]
              + [f"ratio_{k}" for k in cols])
    write_rounded_csv(os.path.join(out_dir, "table1.csv"), header,
              [[("inf" if isinstance(v, float) and math.isinf(v) else
                 "" if isinstance(v, float) and math.isnan(v) else v) for v in r] for r in rows])
    _table_png(os.path.join(out_dir, "table1.png"), ["C0"] + cols, table_rows)
    return {"ratios": ratios, "absolute": absolute, "a_re": a_re, "wall_time_s": wall,
            "text": _md_table(["C0"] + cols, table_rows)}


def _table_png(path: str, header: list[str], rows: list[list[str]]) -> None:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 0.4 * (len(rows) + 2)))
    ax.axis("off")
    ax.table(cellText=rows, colLabels=header, loc="center")
    ax.set_title("Table I: simulated / Jeffery (N = 15, kappas 0.1, k_b* = 2500)", fontsize=9)
    save_figure(fig, path, dpi=FIGURE_DPI)


# Fig. 7-9: the wall ----------------------------------------------------------------------
def _wall_fiber(bending_stiffness: float = 2500.0):
    return stiff_fiber(WALL_FIBER["beads"], WALL_FIBER["kappa1"], WALL_FIBER["kappa2"],
                       bending_stiffness)


def _fig7_runs(quick: bool) -> dict[str, WallRun]:
    key = ("fig7", quick)
    if key not in _CACHE:
        periods = 2.2 if quick else 6.05
        runs = {name: wall_run(_wall_fiber(), "shear", t["hydrodynamics"], t["shift"],
                               FIG7_START, math.inf, periods, rtol=t.get("rtol", WALL_RTOL),
                               roughness=t["roughness"])
                for name, t in FIG7_TREATMENTS.items()}
        c = FIG7_TREATMENTS["c"]
        runs[FIG7_QUARTER] = wall_run(_wall_fiber(), "shear", c["hydrodynamics"], c["shift"],
                                      0.25 * _wall_fiber().aspect_ratio, math.inf, periods,
                                      roughness=c["roughness"])
        _CACHE[key] = runs
    return _CACHE[key]


def _fig7_label(name: str) -> str:
    if name == FIG7_QUARTER:
        return f"(c) from d_cm(0) = a_r/4 = {0.25 * _wall_fiber().aspect_ratio:g}"
    return FIG7_TREATMENTS[name]["label"]


def fig7(out_dir: str, quick: bool = False) -> dict[str, Any]:
    """Pole-vaulting near the wall: treatments (a), (b), (c) (C = inf, H = 50, kappas (0, 0.1)).

    Returns, per treatment (keys ``a``, ``b``, ``c`` and ``FIG7_QUARTER``, treatment (c)
    from a quarter fiber length), ``status``, ``d_start``, ``d_half_period`` (the height
    half an unbounded period in), ``d_final`` (centre-of-mass height at the end),
    ``d_max``, ``period`` (mean after the first), ``period_unbounded`` and
    ``min_clearance``.
    """
    out_dir = _check_out(out_dir)
    runs = _fig7_runs(quick)
    fiber = _wall_fiber()
    unbounded = initial.rigid_period(fiber)
    plt = _plt()
    fig, axes = plt.subplots(2, len(runs), figsize=(13, 6),
                             gridspec_kw={"height_ratios": [1.3, 1]})
    numbers, rows = {}, []
    for col, (name, run_) in enumerate(runs.items()):
        ax = axes[0, col]
        # snapshots through the first flip, equally spaced in phi from 120 to 240 deg
        phi = np.degrees(np.unwrap(np.arctan2(run_.directions[:, 0], run_.directions[:, 1])))
        for j, target in enumerate(np.linspace(120.0, 240.0, 9)):
            k = int(np.argmin(np.abs(phi - target)))
            pos = run_.positions[k]
            ax.plot(pos[:, 0] - pos[:, 0].mean(), pos[:, 1], "-", lw=2,
                    color=plt.cm.viridis(j / 8))
        ax.axhline(0.0, color="k", lw=1.5)
        ax.set_aspect("equal")
        ax.set_ylim(-1, 19)
        ax.set_title(_fig7_label(name), fontsize=9)
        ax.set_xlabel("x - x_cm")
        axes[1, col].plot(run_.strains, run_.heights, "-")
        axes[1, col].axhline(0.5 * fiber.aspect_ratio, color="0.6", ls=":", label="a_r/2")
        axes[1, col].set_xlabel("strain")
        axes[1, col].set_ylabel("d_cm")
        if run_.status != "ok":
            axes[1, col].annotate("stopped: gap collapsed" if run_.status == "contact"
                                  else "unstable", (run_.strains[-1], run_.heights[-1]),
                                  fontsize=8)
        axes[1, col].legend(fontsize=7)
        period = run_.period_mean(1)
        numbers[name] = {"status": run_.status, "message": run_.message,
                         "d_start": float(run_.heights[0]), "d_final": float(run_.heights[-1]),
                         "d_max": float(run_.heights.max()), "period": period,
                         "d_half_period": float(np.interp(0.5 * unbounded, run_.strains,
                                                          run_.heights)),
                         "periods": run_.periods.tolist(), "period_unbounded": unbounded,
                         "min_clearance": float(run_.clearances.min()),
                         "strain_end": float(run_.strains[-1]), "wall_time_s": run_.wall_time}
        rows += [[name, float(s), float(t), float(h), float(c)] for s, t, h, c in
                 zip(run_.strains, run_.times, run_.heights, run_.clearances)]
    axes[0, 0].set_ylabel("y (wall at 0)")
    fig.suptitle(f"Fig. 7: pole-vault, N = 15, kappas (0, 0.1), k_b* = 2500, C = inf, "
                 f"d_cm(0) = {FIG7_START:g} (last: a_r/4); snapshots at phi = 120..240 deg "
                 "(first flip)",
                 fontsize=9)
    fig.tight_layout()
    save_figure(fig, os.path.join(out_dir, "fig7.png"), dpi=FIGURE_DPI)
    write_rounded_csv(os.path.join(out_dir, "fig7.csv"),
              ["treatment", "strain", "time", "d_cm", "min_clearance"], rows)
    md_rows = []
    for name, n in numbers.items():
        md_rows.append([_fig7_label(name), n["status"], f"{n['d_start']:.2f}",
                        f"{n['d_half_period']:.3f}",
                        f"{n['d_max']:.3f}", f"{n['d_final']:.3f}",
                        "-" if math.isnan(n["period"]) else f"{n['period']:.3f}",
                        "-" if math.isnan(n["period"]) else
                        f"{100 * (n['period'] / unbounded - 1):+.1f}",
                        f"{n['min_clearance']:.2g}", f"{n['strain_end']:.1f}",
                        f"{n['wall_time_s']:.1f}"])
    md = [f"# Fig. 7: pole-vaulting near a wall{' (quick)' if quick else ''}\n",
          "Paper: (a) pole-vaults, no period slow-down; (b) does not pole-vault irreversibly; "
          "(c) pole-vaults and slows down; the centre of mass ends about half a fiber length "
          f"(a_r/2 = {0.5 * fiber.aspect_ratio:.2f}) from the wall. Unbounded period "
          f"{unbounded:.3f}.\n",
          _md_table(["treatment", "status", "d_cm start", "d_cm after half a period",
                     "d_cm max", "d_cm end",
                     "period (after 1st)", "slow-down %", "min gap", "strain run", "wall s"],
                    md_rows)]
    md += [f"\n- {name}: {n['message']}" for name, n in numbers.items() if n["message"]]
    write_text(os.path.join(out_dir, "fig7.md"), "\n".join(md))
    return numbers


def fig8(out_dir: str, quick: bool = False) -> dict[str, Any]:
    """``a_re/a_r`` against ``d_cm/(a_r/2)`` near the wall (treatment (c)).

    Starts at the contact distance ``l(C0)`` and ``2 l`` (``contact_distance``);
    ``d_cm`` is the mean centre-of-mass height over the measured periods (after the
    first). Returns the list of points and the unbounded ratio.
    """
    out_dir = _check_out(out_dir)
    cases = FIG8_CASES[1:2] if quick else FIG8_CASES
    orbits = (0.5, math.inf) if quick else FIG8_ORBITS
    factors = (1.0,) if quick else (1.0, 2.0)
    periods = 2.2
    points, start = [], time.perf_counter()
    for flow, kb in cases:
        fiber = _wall_fiber(kb)
        for c0 in orbits:
            ell = contact_distance(fiber, c0)
            for f in factors:
                r = wall_run(fiber, flow, True, 0.05, f * ell, c0, periods)
                period = r.period_mean(1)
                a_re = jeffery.aspect_ratio_from_period(period)
                first = r.crossing_strains[2] if r.crossing_strains.size > 2 else 0.0
                use = r.strains >= first
                d_mean = float(np.mean(r.heights[use]))
                points.append({"flow": flow, "bending_stiffness": kb, "orbit_constant": c0,
                               "d_start": f * ell, "contact_distance": ell, "d_mean": d_mean,
                               "x": d_mean / (0.5 * fiber.aspect_ratio), "period": period,
                               "a_re_over_a_r": a_re / fiber.aspect_ratio,
                               "status": r.status, "wall_time_s": r.wall_time})
    fiber = _wall_fiber()
    unbounded = initial.rigid_equivalent_aspect_ratio(fiber) / fiber.aspect_ratio
    # the k_b* = 30 fiber bends in the compressional quadrants, so its own unbounded
    # value differs from the rigid one: measure it (shear, no wall)
    flexible = {}
    for flow, kb in cases:
        if kb < 1000:
            res = unbounded_run(_wall_fiber(kb), flow, math.inf, 2.2)
            flexible[kb] = (jeffery.aspect_ratio_from_period(measured_period(res))
                            / fiber.aspect_ratio)
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    for kb, value in flexible.items():
        ax.axhline(value, color="C0", ls="--", label=f"unbounded, k_b* = {kb:g}")
    styles = {("shear", 30.0): ("o", "simple shear, k_b* = 30"),
              ("shear", 2500.0): ("^", "simple shear, k_b* = 2500"),
              ("parabolic", 2500.0): ("s", "parabolic, k_b* = 2500")}
    for case in cases:
        ps = [p for p in points if (p["flow"], p["bending_stiffness"]) == case]
        ax.plot([p["x"] for p in ps], [p["a_re_over_a_r"] for p in ps], styles[case][0],
                mfc="none", label=styles[case][1])
    ax.axhline(unbounded, color="k", label="unbounded (rigid)")
    ax.set_xlabel("d_cm / (a_r/2)")
    ax.set_ylabel("a_re / a_r")
    ax.set_title("Fig. 8: near-wall equivalent aspect ratio (treatment c)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, os.path.join(out_dir, "fig8.png"), dpi=FIGURE_DPI)
    header = ["flow", "bending_stiffness", "orbit_constant", "contact_distance", "d_start",
              "d_mean", "x", "period", "a_re_over_a_r", "status", "wall_time_s"]
    write_rounded_csv(os.path.join(out_dir, "fig8.csv"), header,
              [[("inf" if isinstance(p[h], float) and math.isinf(p[h]) else
                 "" if isinstance(p[h], float) and math.isnan(p[h]) else p[h])
                for h in header] for p in points])
    md = [f"# Fig. 8: a_re/a_r near the wall{' (quick)' if quick else ''}\n",
          "Paper: near-wall a_re/a_r above the unbounded value, rising as d_cm falls "
          f"(agreeing fairly with experiments). Unbounded (rigid) a_re/a_r = {unbounded:.4f}"
          + "".join(f"; unbounded k_b* = {kb:g}: {v:.4f}" for kb, v in flexible.items())
          + ". "
          f"Wall time {time.perf_counter() - start:.1f} s.\n",
          _md_table(["flow", "k_b*", "C0", "l(C0)", "d start", "d mean", "d/(a_r/2)",
                     "period", "a_re/a_r", "status"],
                    [[p["flow"], f"{p['bending_stiffness']:g}", fmt_orbit(p["orbit_constant"]),
                      f"{p['contact_distance']:.3f}", f"{p['d_start']:.3f}",
                      f"{p['d_mean']:.3f}", f"{p['x']:.3f}", _num(p["period"], ".3f"),
                      _num(p["a_re_over_a_r"], ".4f"), p["status"]] for p in points])]
    write_text(os.path.join(out_dir, "fig8.md"), "\n".join(md))
    return {"points": points, "unbounded": unbounded, "unbounded_flexible": flexible,
            "wall_time_s": time.perf_counter() - start}


def fig9(out_dir: str, quick: bool = False) -> dict[str, Any]:
    """Rotation-rate deviation near the wall against ``phi`` (treatment (c), C = inf).

    Uses the last full period of the Fig. 7(c) run: ``dphi/dt`` from the frames
    against Jeffery's at the run's own equivalent aspect ratio (the paper's
    comparison) and at the unbounded one. Returns the mean deviations near
    alignment (|phi - 90 deg| < 20 deg) and across the flow (phi within 20 deg of
    0 or 180).
    """
    out_dir = _check_out(out_dir)
    run_ = _fig7_runs(quick)["c"]
    fiber = _wall_fiber()
    if run_.crossing_strains.size < 3:
        raise RuntimeError("the Fig. 7(c) run has no full period to analyse")
    t0, t1 = run_.crossing_strains[-3], run_.crossing_strains[-1]
    use = (run_.strains >= t0) & (run_.strains <= t1)
    p = run_.directions[use]
    strain = run_.strains[use]
    phi = np.unwrap(np.arctan2(p[:, 0], p[:, 1]))
    rate = np.gradient(phi, strain)
    a_wall = jeffery.aspect_ratio_from_period(t1 - t0)
    a_free = initial.rigid_equivalent_aspect_ratio(fiber)
    folded = np.mod(phi, np.pi)
    dev_same = rate - jeffery_rotation_rate(folded, a_wall)
    dev_free = rate - jeffery_rotation_rate(folded, a_free)
    deg = np.degrees(folded)
    aligned = np.abs(deg - 90) < 20
    across = (deg < 20) | (deg > 160)
    rel_free = rate / jeffery_rotation_rate(folded, a_free) - 1.0
    plt = _plt()
    fig, (ax, axr) = plt.subplots(1, 2, figsize=(9, 3.8))
    order = np.argsort(deg)
    axr.plot(deg[order], rel_free[order], ".", ms=3, color="C1")
    axr.axhline(0, color="k", lw=0.8)
    axr.set_xlabel("phi (deg)")
    axr.set_ylabel("rate / unbounded rate - 1")
    axr.set_title("relative to the unbounded fiber", fontsize=9)
    ax.plot(deg[order], dev_same[order], "o", mfc="none", ms=3,
            label=f"vs Jeffery at a_re = {a_wall:.3f} (same)")
    ax.plot(deg[order], dev_free[order], ".", ms=3,
            label=f"vs unbounded (a_re = {a_free:.3f})")
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xlabel("phi (deg; 90 = aligned with the flow)")
    ax.set_ylabel("dphi/dt - dphi/dt Jeffery")
    ax.set_title("Fig. 9: rotation-rate deviation near the wall (c), C = inf", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, os.path.join(out_dir, "fig9.png"), dpi=FIGURE_DPI)
    write_rounded_csv(os.path.join(out_dir, "fig9.csv"),
              ["phi_deg", "rate", "deviation_same_a_re", "deviation_unbounded",
               "relative_to_unbounded"],
              [[float(a), float(b), float(c), float(d), float(e)] for a, b, c, d, e in
               zip(deg, rate, dev_same, dev_free, rel_free)])
    numbers = {"a_re_wall": a_wall, "a_re_unbounded": a_free, "period": float(t1 - t0),
               "aligned_same": float(np.mean(dev_same[aligned])),
               "across_same": float(np.mean(dev_same[across])),
               "aligned_unbounded": float(np.mean(dev_free[aligned])),
               "across_unbounded": float(np.mean(dev_free[across])),
               "aligned_relative_unbounded": float(np.mean(rel_free[aligned])),
               "across_relative_unbounded": float(np.mean(rel_free[across])),
               "mean_relative_unbounded": float(np.mean(rel_free))}
    md = [f"# Fig. 9: rotation rate near the wall{' (quick)' if quick else ''}\n",
          "Paper: the rotation rate decreases as the fiber aligns with the flow, relative to "
          "the unbounded fiber; the slowdown is non-uniform.\n",
          f"- last full period of Fig. 7(c): {t1 - t0:.3f} (a_re = {a_wall:.4f}; unbounded "
          f"{a_free:.4f})",
          f"- mean deviation from the unbounded rate, aligned (|phi-90| < 20 deg): "
          f"{numbers['aligned_unbounded']:.3e} (relative "
          f"{100 * numbers['aligned_relative_unbounded']:.1f} %)",
          f"- ... across the flow (phi within 20 deg of 0/180): "
          f"{numbers['across_unbounded']:.3e} (relative "
          f"{100 * numbers['across_relative_unbounded']:.1f} %; mean over the period "
          f"{100 * numbers['mean_relative_unbounded']:.1f} %)",
          f"- mean deviation from Jeffery at the same a_re, aligned: "
          f"{numbers['aligned_same']:.3e}; across: {numbers['across_same']:.3e}"]
    write_text(os.path.join(out_dir, "fig9.md"), "\n".join(md))
    return numbers


COMMANDS: dict[str, Callable[..., dict[str, Any]]] = {
    "fig4": fig4, "fig5": fig5, "fig6": fig6, "table1": table1, "fig7": fig7, "fig8": fig8,
    "fig9": fig9, **{k: v for k, v in FLEX_COMMANDS.items() if k != "sensitivity"}}
"""The paper's results in order (``all``)."""
EXTRA_COMMANDS = {"sensitivity": FLEX_COMMANDS["sensitivity"]}
NAMES = (*COMMANDS, *EXTRA_COMMANDS)


FLEX_NAMES = frozenset(k for k in FLEX_COMMANDS if k != "sensitivity")
"""The results that take a ``reading`` (the flexible-fiber ones)."""


def reproduce_all(out_dir: str, quick: bool = False,
                  reading: Reading = DEFAULT_READING) -> dict[str, Any]:
    """Every result in order; returns {name: numbers} plus ``wall_times_s``.

    ``reading`` applies to the flexible results (docs/VALIDATION.md, "Sensitivity").
    """
    results, walls = {}, {}
    for name, func in COMMANDS.items():
        start = time.perf_counter()
        kw = {"reading": reading} if name in FLEX_NAMES else {}
        results[name] = func(out_dir, quick=quick, **kw)
        walls[name] = time.perf_counter() - start
    results["wall_times_s"] = walls
    lines = ["# Reproduction wall times (s)\n"] + [f"- {k}: {v:.1f}" for k, v in walls.items()]
    lines.append(f"- total: {sum(walls.values()):.1f}")
    write_text(os.path.join(out_dir, "timings.md"), "\n".join(lines) + "\n")
    return results


READING_OPTIONS = ("c0_mapping", "twist_definition", "neighbour_repulsion", "rtol",
                   "intrinsic_curvature_deg", "hydrodynamics")
HYDRODYNAMICS_NAMES = frozenset({"fig4", "fig5"}) | FLEX_NAMES
"""The results that take ``--hydrodynamics`` (the period scan and the flexible results)."""


def reading_from_args(name: str, args: argparse.Namespace) -> Reading:
    """The ``Reading`` the command line asks for (ValueError for a misplaced or bad option)."""
    given = {k: getattr(args, k) for k in READING_OPTIONS if getattr(args, k, None) is not None}
    if name == "sensitivity" and set(given) == {"intrinsic_curvature_deg"}:
        # the curvature is one more factor of the sensitivity study (sensitivity_readings)
        return Reading(**{**asdict(DEFAULT_READING), **given})
    if given.get("hydrodynamics", "free-draining") != "free-draining" and (
            name not in HYDRODYNAMICS_NAMES):
        raise ValueError(f"{name} takes no --hydrodynamics {given['hydrodynamics']} (only the "
                         "period scan and the flexible results run with bead interactions; "
                         "the wall results refuse them): name the results that take it: "
                         f"{', '.join(sorted(HYDRODYNAMICS_NAMES))}")
    if name in HYDRODYNAMICS_NAMES - FLEX_NAMES and set(given) <= {"hydrodynamics"}:
        return Reading(**{**asdict(DEFAULT_READING), **given})
    if given and name not in FLEX_NAMES and name != "all":
        options = ", ".join("--" + k.replace("_", "-") for k in given)
        raise ValueError(f"{name} takes no reading options (got {options}); they apply to "
                         f"the flexible results ({', '.join(sorted(FLEX_NAMES))}) and all")
    if "rtol" in given and not (1e-12 <= given["rtol"] <= 1e-2):
        raise ValueError(f"rtol must be in [1e-12, 1e-2], got {given['rtol']!r}")
    return Reading(**{**asdict(DEFAULT_READING), **given})

"""The readouts of one session: the numbers table, the live projections and the orbit plots.

``ReadoutPanel`` owns the HTML handles; the frame loop calls ``show_projections`` every
drawn frame and ``show`` for the numbers (at once for messages, at 5 Hz for numbers).
The orbit plots are redrawn only when a new XZ crossing arrives.
"""

from __future__ import annotations

import math

import numpy as np
import viser

from fibersim.model.elastoviscous import elastoviscous_number

from .classview import Strip, StripPanel
from .panels import fmt_number, readout_html, scatter_svg
from .presets import describe_settings
from .sim import MIN_CLASSIFY_BEADS, Simulation

APPARENT_INF = 100.0
"""Apparent orbit constants above this are shown as ``inf``: the rock angle is then within
0.05 degrees of 90 (the fiber turns in the flow plane) and ``tan`` of it is noise."""


def fmt_apparent_orbit_constant(c: float) -> str:
    if c is not None and not math.isnan(c) and c > APPARENT_INF:
        return "inf (turning in the flow plane)"
    return fmt_number(c, 3)


def fmt_setting(x: float) -> str:
    """A setting as typed: ``10000``, ``2500``, ``0.5`` (never ``1e+04``)."""
    return "inf" if math.isinf(x) else f"{x:.6g}"


def interactions_row(sim: Simulation) -> tuple[str, str]:
    """Whether the beads' hydrodynamic interactions are on."""
    on = sim.settings.hydrodynamics == "rpy"
    return (
        "hydrodynamic interactions",
        "on (Rotne-Prager-Yamakawa)" if on else "off (free-draining, the paper's)",
    )


def readout_content(sim: Simulation, real_time_factor: float, keeping_up: bool) -> str:
    """The readout table as HTML, with the can't-keep-up flag, the error and the notice."""
    flag = None
    if sim.playing and sim.error is None and not keeping_up:
        flag = (
            f"can't keep up: running at x{real_time_factor:.2f} instead of x{sim.settings.speed:g}"
        )
    return readout_html(readout_rows(sim, real_time_factor), flag, sim.error, sim.notice)


HIDDEN = "hidden (exercise)"
HIDDEN_ROWS = (
    "k_b*, k_t*/k_b*",
    "beads N, C0",
    "hydrodynamic interactions",
    "apparent orbit constant",
    "class of motion",
    "what the eye sees",
    "last periods' classes",
)


def readout_rows(sim: Simulation, real_time_factor: float) -> list[tuple[str, str]]:
    rows = _rows(sim, real_time_factor)
    if sim.hidden:
        rows = [(k, HIDDEN if k in HIDDEN_ROWS else v) for k, v in rows]
    return rows


def _rows(sim: Simulation, real_time_factor: float) -> list[tuple[str, str]]:
    r = sim.readouts()
    s = sim.settings
    wall = f"on, d_cm start {s.wall_distance:g}" if s.wall else "off"
    model = s.model_params()  # the field's number beside k_b* (fibersim.model.elastoviscous)
    mu_bar = elastoviscous_number(model.fiber, model.flow)
    mu_row = (
        "mu_bar (eps = d/L)",
        "none (no flow)" if mu_bar is None else f"{mu_bar:.4g} (B = k_b* l, L = N l)",
    )
    if s.extension:  # no rotation: no period, no orbit (the start is along Y, not on C0)
        none = "none: nothing turns"
        return [
            ("k_b*, k_t*/k_b*", f"{fmt_setting(s.bending_stiffness)}, {s.twist_ratio:.3g}"),
            mu_row,
            ("beads N, C0", f"{s.beads}, C0 unused (starts along Y)"),
            ("flow, wall", f"{s.flow}, {wall}"),
            interactions_row(sim),
            ("time t, strain", f"{r.time:.1f}, {r.strain:.1f}"),
            ("periods completed", none),
            ("last period (strain)", "none (no rotation)"),
            ("rigid Jeffery period", f"none here (in shear {r.rigid_period:.1f})"),
            ("apparent orbit constant", "none (no rotation)"),
            ("class of motion", r.class_label),
            ("integrator, step", f"{r.method}, dt = {fmt_number(r.dt or math.nan, 3)}"),
            (
                "real-time factor",
                f"x{real_time_factor:.2f} of x{s.speed:g} requested"
                if sim.playing and sim.error is None
                else "paused",
            ),
        ]
    return [
        ("k_b*, k_t*/k_b*", f"{fmt_setting(s.bending_stiffness)}, {s.twist_ratio:.3g}"),
        mu_row,
        ("beads N, C0", f"{s.beads}, {fmt_setting(s.orbit_constant)}"),
        ("flow, wall", f"{s.flow}, {wall}"),
        interactions_row(sim),
        ("time t, strain", f"{r.time:.1f}, {r.strain:.1f}"),
        ("periods completed", sim.eye.periods_text()),
        # the period row follows the flips the count above is made of: no number before
        # the first completed period (the start in the XZ plane is not a flip)
        (
            "last period (strain)",
            fmt_number(r.last_period) if sim.eye.completed else "none yet (no period completed)",
        ),
        ("rigid Jeffery period", f"{r.rigid_period:.1f} (a_re = {r.equivalent_aspect_ratio:.2f})"),
        ("apparent orbit constant", fmt_apparent_orbit_constant(r.apparent_orbit_constant)),
        ("class of motion", r.class_label),
        *class_rows(sim),
        ("integrator, step", f"{r.method}, dt = {fmt_number(r.dt or math.nan, 3)}"),
        (
            "real-time factor",
            f"x{real_time_factor:.2f} of x{s.speed:g} requested"
            if sim.playing and sim.error is None
            else "paused",
        ),
    ]


def class_rows(sim: Simulation) -> list[tuple[str, str]]:
    """Beside the class: the last period's measures and the row of the last periods."""
    if sim.settings.beads < MIN_CLASSIFY_BEADS:
        return []
    return [
        ("what the eye sees", sim.eye.measures_text()),
        ("last periods' classes", sim.eye.row_text()),
    ]


def strip_of(sim: Simulation) -> Strip | None:
    """The snapshot strip of the last completed half period (drawn once per period);
    while an exercise case plays its title names no parameters."""
    title = "snapshot strip" if sim.hidden else describe_settings(sim.settings)
    try:
        return sim.eye.strip(title)
    except Exception:  # a drawing failure must not stop the frame loop; no strip then
        return None


def orbit_plots(sim: Simulation) -> tuple[str, str, Strip | None]:
    """The live rock-angle and period plots (the paper's Figs. 11-12) as SVG, and the
    snapshot strip (redrawn by the caller at each XZ crossing, like the plots)."""
    r = sim.readouts()
    # both against the turns completed at the crossing (two XZ crossings per turn); a
    # period is measured from the crossing two before, so it starts at the third crossing
    x_hi = max(1.0, float(r.period_index[-1]) if r.period_index.size else 1.0)
    rock = scatter_svg(
        r.period_index,
        r.rock_angles_deg,
        "turns completed",
        "rock angle (deg)",
        y_range=(0.0, 90.0),
        x_range=(0.0, x_hi),
        title="rock angle lambda_xz at each XZ crossing",
    )
    period = scatter_svg(
        r.period_index[-r.periods.size :] if r.periods.size else r.periods,
        r.periods,
        "turns completed",
        "period (strain)",
        x_range=(0.0, x_hi),
        title="length of the last full turn, at each XZ crossing",
    )
    return rock, period, None if sim.settings.extension else strip_of(sim)


WALL_PLOT_POINTS = 300
"""Saved frames drawn in the wall-distance plot (evenly thinned)."""


def wall_distance_series(sim: Simulation) -> tuple[np.ndarray, np.ndarray]:
    """Times and centre-of-mass distances from the wall ``y_cm + H/2`` of the saved
    frames (thinned to ``WALL_PLOT_POINTS``); empty without the wall."""
    if not sim.settings.wall:
        return np.zeros(0), np.zeros(0)
    with sim.lock:
        frames = list(sim.history)
    step = max(1, len(frames) // WALL_PLOT_POINTS)
    kept = frames[::step]
    half = 0.5 * sim.settings.channel_height()
    return np.array([f[0] for f in kept]), np.array([f[3][1] + half for f in kept])


def wall_plot(sim: Simulation) -> str:
    """The pole vault seen as a number: the centre of mass's distance from the wall over
    time, which jumps when the fiber vaults off the wall; how high it gets is what the wall
    push range changes (measured: highest 8.9 at 0.05, 9.1 at 0.5 for the pole-vault
    example, ``tests/test_app_hands.py``)."""
    t, d = wall_distance_series(sim)
    if t.size == 0:
        return ""
    return scatter_svg(
        t,
        d,
        "time t",
        "d_cm",
        x_range=(float(t[0]), max(float(t[-1]), float(t[0]) + 1.0)),
        height=100,
        title=f"centre of mass from the wall: now {d[-1]:.2f}, highest {d.max():.2f}",
    )


class ReadoutPanel:
    """The readout, projection and orbit-plot handles of one view (contents made once
    per frame by the frame loop and shown on every view)."""

    def __init__(self) -> None:
        self.show_projection_panels = True

    # Layout (called by ``Controls`` where the panel wants them) -------------------
    def add_summary(self, gui: viser.GuiApi) -> None:
        self.readout = gui.add_html("")
        self.projections = gui.add_html("")
        self.wall_plot = gui.add_html("", visible=False)

    def add_orbit_plots(self, gui: viser.GuiApi) -> None:
        self.rock_plot = gui.add_html("")
        self.period_plot = gui.add_html("")
        self.strip = StripPanel(gui)

    # Showing -----------------------------------------------------------------------
    def set_projections_visible(self, visible: bool) -> None:
        # hidden projections are not computed at all
        self.show_projection_panels = bool(visible)
        self.projections.visible = self.show_projection_panels

    def show_projections(self, svg: str) -> None:
        if self.show_projection_panels:
            self.projections.content = svg

    def show(self, readout: str) -> None:
        self.readout.content = readout

    def show_wall(self, svg: str) -> None:
        """The wall-distance plot, shown only with the wall."""
        if self.wall_plot.visible != bool(svg):
            self.wall_plot.visible = bool(svg)
        if svg and self.wall_plot.content != svg:
            self.wall_plot.content = svg

    def show_plots(self, rock: str, period: str, strip: Strip | None = None) -> None:
        self.rock_plot.content = rock
        self.period_plot.content = period
        self.strip.show(strip)

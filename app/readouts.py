"""The readouts of one session: the numbers table, the live projections and the orbit plots.

``ReadoutPanel`` owns the HTML handles; the frame loop calls ``show_projections`` every
drawn frame and ``show`` for the numbers (at once for messages, at 5 Hz for numbers).
The orbit plots are redrawn only when a new XZ crossing arrives.
"""

from __future__ import annotations

import math

import numpy as np
import viser

from .panels import fmt_number, projection_svg, readout_html, scatter_svg
from .sim import Simulation


class ReadoutPanel:
    """Readout table, projections and orbit plots of one simulation."""

    def __init__(self, sim: Simulation) -> None:
        self.sim = sim
        self.show_projection_panels = True
        self._shown_crossings = -1

    # Layout (called by ``Controls`` where the panel wants them) -------------------
    def add_summary(self, gui: viser.GuiApi) -> None:
        self.readout = gui.add_html("")
        self.projections = gui.add_html("")

    def add_orbit_plots(self, gui: viser.GuiApi) -> None:
        self.rock_plot = gui.add_html("")
        self.period_plot = gui.add_html("")

    # Drawing ---------------------------------------------------------------------
    def set_projections_visible(self, visible: bool) -> None:
        # hidden projections are not computed at all
        self.show_projection_panels = bool(visible)
        self.projections.visible = self.show_projection_panels

    def show_projections(self, positions: np.ndarray, colors: np.ndarray,
                         half_width: float) -> None:
        if self.show_projection_panels:
            self.projections.content = projection_svg(positions, colors, half_width)

    def rows(self, real_time_factor: float) -> list[tuple[str, str]]:
        sim = self.sim
        r = sim.readouts()
        s = sim.settings
        wall = f"on, d_cm start {s.wall_distance:g}" if s.wall else "off"
        return [
            ("k_b*, k_t*/k_b*", f"{fmt_number(s.bending_stiffness)}, {s.twist_ratio:.3g}"),
            ("beads N, C0", f"{s.beads}, {fmt_number(s.orbit_constant)}"),
            ("flow, wall", f"{s.flow}, {wall}"),
            ("time t, strain", f"{r.time:.1f}, {r.strain:.1f}"),
            ("periods completed", str(r.periods_completed)),
            ("last period (strain)", fmt_number(r.last_period)),
            ("rigid Jeffery period", f"{r.rigid_period:.1f} (a_re = "
                                     f"{r.equivalent_aspect_ratio:.2f})"),
            ("apparent orbit constant", fmt_number(r.apparent_orbit_constant, 3)),
            ("class of motion", r.class_label),
            ("integrator, step", f"{r.method}, dt = {fmt_number(r.dt or math.nan, 3)}"),
            ("real-time factor", f"x{real_time_factor:.2f} of x{s.speed:g} requested"
             if sim.playing and sim.error is None else "paused"),
        ]

    def show(self, real_time_factor: float, keeping_up: bool) -> None:
        """The readout table (with the can't-keep-up flag) and, on a new crossing, the plots."""
        sim = self.sim
        flag = None
        if sim.playing and sim.error is None and not keeping_up:
            flag = (f"can't keep up: running at x{real_time_factor:.2f} instead of "
                    f"x{sim.settings.speed:g}")
        self.readout.content = readout_html(self.rows(real_time_factor), flag, sim.error,
                                            sim.notice)
        total = sim.crossing_count
        if total != self._shown_crossings:
            self._shown_crossings = total
            r = sim.readouts()
            self.rock_plot.content = scatter_svg(
                r.period_index, r.rock_angles_deg, "periods", "rock angle (deg)",
                y_range=(0.0, 90.0), title="rock angle lambda_xz at each XZ crossing")
            self.period_plot.content = scatter_svg(
                np.arange(1, r.periods.size + 1, dtype=float), r.periods, "periods",
                "period (strain)", title="period of each full turn")

"""The imperfect fiber in the app: the curvature slider, the U-turn preset, the exercise's 3B.

A perfectly straight fiber keeps the 180-degree symmetry of simple shear and never U-turns;
a permanent curvature of half a degree per joint makes it U-turn every period
(docs/CLASSIFY.md, docs/MODEL.md "Intrinsic curvature"). These tests run the app's own
display integrator and read the app's own class label.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import viser

from app.panels import help_markdown
from app.presets import (
    CURVED_BOW_PRESET,
    EXERCISE_POOL,
    GUI_RANGES,
    PRESETS,
    U_TURN_OUT_OF_PLANE_PRESET,
    U_TURN_PRESET,
    AppSettings,
    exercise_choices,
)
from app.server import FiberApp
from app.sim import Simulation
from fibersim.science.classify import classify_window

FRAME = 1.0 / 30.0


def _period_labels(sim: Simulation, periods: int) -> list[str | None]:
    labels = []
    for _ in range(periods):
        assert sim.advance_time(sim.config.rigid_period_time()), sim.error
        labels.append(classify_window(sim.positions_window(1.0)).label)
    return labels


@pytest.mark.parametrize(
    ("preset", "label"),
    [(U_TURN_PRESET, "3B"), (CURVED_BOW_PRESET, "3A"), (U_TURN_OUT_OF_PLANE_PRESET, "3B")],
)
def test_curved_presets_show_their_class_every_period(preset, label):
    sim = Simulation(PRESETS[preset])
    assert sim.settings.curvature > 0
    fiber = sim.stepper.model.params.fiber
    assert np.allclose(fiber.intrinsic_curvature, math.radians(sim.settings.curvature))
    assert _period_labels(sim, 3) == [label] * 3
    sim.class_label()  # the app's own per-period classes agree (the live row)
    assert sim.eye.tracker.labels()[-1] == label


def test_curvature_slider_applies_live_and_turns_an_s_turn_into_u_turns(tmp_path):
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    app = FiberApp(
        server, AppSettings(bending_stiffness=50.0, orbit_constant=math.inf), export_dir=tmp_path
    )
    try:
        sim = app.sim
        assert _period_labels(sim, 1) == ["3C1"]  # straight: an S-turn, never a U-turn
        t_before, restarts = sim.stepper.t, sim.restarts
        app.controls.curvature.value = 0.5
        app.tick(FRAME, None)
        assert sim.restarts == restarts and sim.stepper.t > t_before  # live: state kept
        assert "applied while it runs: fiber curvature" in sim.notice
        fiber = sim.stepper.model.params.fiber
        assert np.allclose(fiber.intrinsic_curvature, math.radians(0.5))
        # the running fiber was started straight: the azimuth that bends it towards +Y
        assert np.allclose(fiber.curvature_azimuth, -0.5 * math.pi)
        assert _period_labels(sim, 2)[-1] == "3B"
        # beyond the slider's range: refused with a message, nothing changes
        app.controls.curvature.value = GUI_RANGES["curvature"][1] + 1.0
        app.tick(FRAME, None)
        assert "fiber curvature" in sim.notice and "refused" in sim.notice
        assert np.allclose(sim.stepper.model.params.fiber.intrinsic_curvature, math.radians(0.5))
    finally:
        app.stop()
        server.stop()


def test_the_exercise_has_a_u_turn_case_and_the_help_says_why():
    assert "3B" in exercise_choices(EXERCISE_POOL)
    case = next(c for c in EXERCISE_POOL if c.answer == "3B")
    assert case.settings.curvature > 0
    text = help_markdown()
    assert "perfectly straight" in text and "U-turn" in text

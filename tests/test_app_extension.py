"""The app's extensional flows: the flow dropdown, the compression presets, the readouts.

The presets are checked without a browser (``app.sim.Simulation``, the display integrator);
the dropdown through a real viser server, as tests/test_app.py does.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.presets import (
    BUCKLING_PRESET,
    EXTENSION_BASE_RATE,
    PRESETS,
    STRAIGHT_COMPRESSION_PRESET,
    AppSettings,
)
from app.readouts import readout_rows
from app.sim import Simulation
from fibersim.science.classify import NO_ROTATION

FRAME = 1.0 / 30.0


def test_the_buckling_preset_buckles_and_the_stiff_one_stays_straight():
    """k_b* = 500 is below the critical 1764 of N = 15 (fibersim modes --flow
    planar-extension): its C bend grows at ~2.8 per strain unit from 0.2 degrees per joint
    and the end-to-end distance falls to 0.37 of the length by strain 5 (measured); at
    k_b* = 2500 the bend decays and the fiber stays straight (before round-off tilts it,
    after ~15 strain units)."""
    soft = Simulation(PRESETS[BUCKLING_PRESET])
    start = soft.end_to_end_fraction()
    assert start > 0.99
    p0 = soft.frame().end_to_end
    assert abs(p0[1]) == pytest.approx(1.0, abs=1e-12)  # the chord lies on the Y axis
    assert soft.advance_time(5.0), soft.error
    assert soft.end_to_end_fraction() < 0.6
    assert "buckled" in soft.class_label() and soft.class_code == NO_ROTATION
    stiff = Simulation(PRESETS[STRAIGHT_COMPRESSION_PRESET])
    assert stiff.advance_time(5.0), stiff.error
    assert stiff.end_to_end_fraction() > 0.9999
    assert "straight" in stiff.class_label()
    # the start is symmetric: nothing has tilted the fiber off the compressional axis yet
    assert abs(stiff.frame().end_to_end[1]) > 0.999


def test_readouts_say_no_rotation_in_extension():
    sim = Simulation(PRESETS[BUCKLING_PRESET])
    sim.advance_time(1.0)
    rows = dict(readout_rows(sim, 1.0))
    assert rows["periods completed"].startswith("none")
    assert rows["last period (strain)"] == "none (no rotation)"
    assert rows["apparent orbit constant"] == "none (no rotation)"
    assert "no rotation" in rows["class of motion"]
    assert math.isnan(sim.readouts().last_period)
    assert sim.base_rate == EXTENSION_BASE_RATE


def test_the_flow_dropdown_applies_extension_live_and_back(make_app):
    """Shear -> planar extension keeps the fiber (a live change), moves its centre to the
    origin of U = G r and turns the tumbling fiber towards the stretching axis X; the wall
    is refused with a message; back to shear it tumbles again."""
    app = make_app(AppSettings(bending_stiffness=2500.0, orbit_constant=math.inf))
    for _ in range(5):
        app.tick(FRAME, None)
    app.controls.flow.value = "planar extension (squeezed along Y)"
    app.tick(FRAME, None)
    st = app.sim.stepper
    assert st.model.params.flow.kind == "planar-extension" and app.sim.restarts == 1
    assert "applied while it runs: flow" in app.sim.notice
    assert np.allclose(st.y[:3], 0.0, atol=1e-9)
    assert app.sim.advance_time(6.0), app.sim.error
    assert abs(app.sim.frame().end_to_end[0]) > 0.99  # aligned with X
    app.controls.wall.value = True
    app.tick(FRAME, None)
    assert "not applied" in app.sim.notice and "wall must be off" in app.sim.notice
    assert app.sim.settings.wall is False
    app.controls.flow.value = "uniaxial extension (squeezed along Y and Z)"
    app.tick(FRAME, None)
    assert app.sim.stepper.model.params.flow.kind == "uniaxial-extension"
    app.controls.flow.value = "simple shear"
    app.tick(FRAME, None)
    assert app.sim.stepper.model.params.flow.kind == "shear"
    assert app.sim.base_rate > EXTENSION_BASE_RATE and "class of motion" in dict(
        readout_rows(app.sim, 1.0)
    )


def test_the_flow_arrows_show_the_extension(make_app):
    """In planar extension the arrows point outwards along X and inwards along Y."""
    app = make_app(PRESETS[BUCKLING_PRESET])
    app.tick(FRAME, None)
    arrows = app.server.scene._handle_from_node_name["/flow/arrows"].points
    base, tip = arrows[:, 0], arrows[:, 1]
    du = tip - base
    assert np.all(du[:, 0] * base[:, 0] >= 0) and np.all(du[:, 1] * base[:, 1] <= 0)
    assert np.max(np.abs(du[:, 0])) > 1.0 and np.max(np.abs(du[:, 1])) > 1.0

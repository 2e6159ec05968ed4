"""The app's hydrodynamic-interactions control: applied live, refused with the wall, and the
display keeps real time with the RPY model (no browser; the controls' real callbacks)."""

from __future__ import annotations

import time

import pytest

from app.controls import HYDRODYNAMICS_LABELS, hydrodynamics_label
from app.presets import BASE_RATE, AppSettings
from app.sim import Simulation

FRAME = 1.0 / 30.0
RPY = hydrodynamics_label("rpy")


@pytest.mark.slow
def test_interactions_switch_on_and_off_live(make_app) -> None:
    app = make_app(AppSettings())
    for _ in range(3):
        app.tick(FRAME, None)
    t0, y0 = app.sim.stepper.t, app.sim.stepper.y.copy()
    assert app.sim.stepper.model.params.hydrodynamics == "free-draining"
    app.controls.hydrodynamics.value = RPY
    app.tick(FRAME, None)
    model = app.sim.stepper.model
    assert model.params.hydrodynamics == "rpy" and model.interacting
    # live: the state is kept (no restart) and time goes on
    assert app.sim.restarts == 1 and app.sim.stepper.t > t0
    assert abs(app.sim.stepper.y[3:] - y0[3:]).max() < 0.1
    assert "applied while it runs: hydrodynamic interactions" in app.sim.notice
    app.controls.hydrodynamics.value = hydrodynamics_label("free-draining")
    app.tick(FRAME, None)
    assert app.sim.stepper.model.params.hydrodynamics == "free-draining"
    assert set(HYDRODYNAMICS_LABELS.values()) == {"free-draining", "rpy"}


def test_wall_with_interactions_is_refused_in_plain_words(make_app) -> None:
    app = make_app(AppSettings(hydrodynamics="rpy"))
    app.tick(FRAME, None)
    app.controls.wall.value = True
    app.tick(FRAME, None)
    assert "not applied" in app.sim.notice and "wall" in app.sim.notice
    assert not app.sim.settings.wall and app.sim.stepper.model.params.hydrodynamics == "rpy"
    app.tick(FRAME, None)
    assert app.controls.wall.value is False  # the control goes back to what runs
    with pytest.raises(ValueError, match="hydrodynamics must be one of"):
        AppSettings(hydrodynamics="stokesian")


def test_the_display_keeps_real_time_with_interactions(make_app) -> None:
    # the default fiber (k_b* = 2500, C0 = 1) with RPY: the simulation alone must sustain
    # x2 (16 time units per wall second; x1, 8 per second, is the app's real time) with the
    # display integrator. Measured 46-94 time units per second (x6-x12) with ros34pw2 on the
    # 2-core development machine at load 3.8-4.5 (the test suite and sweeps running), so
    # the bound leaves a factor ~3 for a busier machine and still fails a 6x slower model
    sim = Simulation(AppSettings(hydrodynamics="rpy"))
    sim.advance_time(2.0)  # warm-up
    start = time.perf_counter()
    sim.advance_time(80.0)
    rate = 80.0 / (time.perf_counter() - start)
    assert rate > 2 * BASE_RATE, rate
    # and the frame loop at x1 against a real frame deadline does not raise its flag
    app = make_app(AppSettings(hydrodynamics="rpy", speed=1.0))
    for _ in range(30):
        app.tick(FRAME, FRAME)
    assert app.loop.keeping_up and "can't keep up" not in app.readouts.readout.content


def test_the_rigid_readouts_are_the_interacting_chain_s() -> None:
    """With interactions the rigid chain turns more slowly: the readouts' rigid period and
    a_re (and the apparent orbit constants, which divide by it) are the RPY chain's, from its
    own rigid-body mobility problem, not the free-draining closed form."""
    import math

    from fibersim.model import jeffery, rpy
    from fibersim.model.initial import rigid_equivalent_aspect_ratio

    free = Simulation(AppSettings(bending_stiffness=2500.0, orbit_constant=math.inf))
    hydro = Simulation(
        AppSettings(bending_stiffness=2500.0, orbit_constant=math.inf, hydrodynamics="rpy")
    )
    fiber = hydro.config.model.fiber
    assert free.rigid_ratio == pytest.approx(rigid_equivalent_aspect_ratio(fiber), rel=1e-12)
    assert hydro.rigid_ratio == pytest.approx(
        rpy.rigid_equivalent_aspect_ratio(fiber.beads, fiber.spacing), rel=1e-12
    )
    assert hydro.rigid_period == pytest.approx(jeffery.period(hydro.rigid_ratio), rel=1e-12)
    assert hydro.rigid_period > 1.03 * free.rigid_period  # +5.7 % for the standard fiber

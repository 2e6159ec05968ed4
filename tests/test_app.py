"""The web app without a browser: controls, presets, threads, memory, exports, shutdown.

A real viser server runs on a free local port; no browser connects. Setting a
handle's ``.value`` from Python fires its ``on_update`` synchronously (viser
1.1.1), exactly as a browser change does, so every control is exercised through
the same callback. ``FiberApp.tick`` runs one display frame of the simulation
thread by hand, so most tests are deterministic; the thread tests start the real
simulation thread.
"""

from __future__ import annotations

import math
import os
import random
import signal
import subprocess
import sys
import threading
import time
import tracemalloc
from pathlib import Path

import h5py
import numpy as np
import pytest

from app.panels import bend_colors, projection_svg
from app.presets import BASE_RATE, PRESETS, SPEEDS, AppSettings
from app.server import FiberApp, c0_to_slider, parse_args, round_sig, slider_to_c0
from app.sim import STEP_FRACTION, Simulation, display_method
from fibersim.integrators import SimulationError
from fibersim.io.atomic import write_bytes
from fibersim.io.h5md import read_trajectory
from fibersim.model import flows, jeffery
from fibersim.model.initial import rigid_equivalent_aspect_ratio
from fibersim.simulate import UnstableError

FRAME = 1.0 / 30.0


def run_ticks(app: FiberApp, n: int, wall_dt: float = FRAME) -> None:
    for _ in range(n):
        app.tick(wall_dt, None)  # no deadline: deterministic sim time per tick


def end_to_end(app: FiberApp) -> np.ndarray:
    return app.sim.frame().end_to_end


# Controls --------------------------------------------------------------------


@pytest.mark.slow
def test_stiffness_box_and_log_slider_apply_live(make_app) -> None:
    app = make_app()
    run_ticks(app, 10)
    # a live change applies from the stepper's state (at most one step past the screen)
    t_before, y_before = app.sim.stepper.t, app.sim.stepper.y.copy()
    app.controls.kb_number.value = 70.0
    app.tick(FRAME, None)
    fiber = app.sim.stepper.model.params.fiber
    assert np.all(fiber.bending_stiffness == 70.0)
    # the twist ratio is kept, so k_t follows k_b
    assert np.allclose(fiber.twisting_stiffness, 70.0 * 2.0 / 3.0, rtol=1e-12)
    assert app.controls.kb_slider.value == pytest.approx(math.log10(70.0), abs=0.005)
    # live: the state was kept (no restart), time went on by one frame at x1
    assert app.sim.restarts == 1
    assert app.sim.shown_state()[0] == pytest.approx(t_before + BASE_RATE * FRAME, rel=1e-9)
    assert not np.array_equal(app.sim.stepper.y, y_before)
    app.controls.kb_slider.value = 2.0  # log10 k_b* = 2
    app.tick(FRAME, None)
    assert float(app.controls.kb_number.value) == 100.0
    assert np.all(app.sim.stepper.model.params.fiber.bending_stiffness == 100.0)


@pytest.mark.slow
def test_softening_a_stiff_fiber_makes_it_bend(make_app) -> None:
    """The stiffness change reaches the physics: a floppy fiber bends as it flips."""
    app = make_app(AppSettings(bending_stiffness=2500.0, orbit_constant=math.inf))
    run_ticks(app, 150)  # 40 time units: the first flip (period ~80)
    stiff_bend = float(np.max(app.sim.frame().bead_bend))
    app.controls.kb_number.value = 10.0
    bends = []
    for _ in range(300):  # 80 time units, at least one more flip
        app.tick(FRAME, None)
        bends.append(float(np.max(app.sim.frame().bead_bend)))
    # A rigid chain at k_b* = 2500 bends by ~ (viscous torque)/k_b ~ 1e-3 rad per joint;
    # at k_b* = 10 the paper's fibers bend visibly (tens of degrees) during a flip.
    assert stiff_bend < 0.02
    assert max(bends) > 0.15


def test_twist_ratio_and_wall_shift_apply_live(make_app) -> None:
    app = make_app(AppSettings(wall=True, wall_distance=9.0))
    run_ticks(app, 3)
    app.controls.twist.value = 1.5
    app.controls.wall_shift.value = 0.2
    app.tick(FRAME, None)
    params = app.sim.stepper.model.params
    assert np.allclose(params.fiber.twisting_stiffness, 1.5 * 2500.0, rtol=1e-12)
    assert params.wall.shift == 0.2
    assert app.sim.restarts == 1 and app.sim.stepper.t > 0


def test_parabolic_flow_applies_live_at_unit_shear_rate(make_app) -> None:
    app = make_app(AppSettings(bending_stiffness=2500.0, orbit_constant=math.inf))
    run_ticks(app, 5)
    app.controls.flow.value = "parabolic"
    app.tick(FRAME, None)
    st = app.sim.stepper
    flow = st.model.params.flow
    assert flow.kind == "parabolic" and app.sim.restarts == 1
    # moved to the height where the local shear rate is 1 (the paper's parabolic runs)
    assert st.y[1] == pytest.approx(-0.5 * flow.channel_height, abs=0.05)
    assert float(flows.local_shear_rate(flow, st.y[1])) == pytest.approx(1.0, abs=0.01)
    strain0, t0 = st.strain, st.t
    run_ticks(app, 30)
    # strain is the integral of the local rate at the centre: ~ time at rate ~1
    assert (st.strain - strain0) / (st.t - t0) == pytest.approx(1.0, abs=0.02)
    # the flow arrows now show a parabola: relative velocity is not linear in y
    arrows = app.server.scene._handle_from_node_name["/flow/arrows"].points
    du = arrows[:, 1, 0] - arrows[:, 0, 0]
    assert abs(du[0] + du[-1] - 2 * du[len(du) // 2]) > 0.1


def test_restart_controls_restart_with_the_new_initial_state(make_app) -> None:
    app = make_app()
    run_ticks(app, 5)
    app.controls.beads.value = 10
    app.tick(FRAME, None)
    assert app.sim.stepper.model.n_beads == 10
    assert app.scene.beads.batched_positions.shape == (10, 3)
    assert "restart" in app.sim.notice and app.sim.restarts == 2
    # C0 = 0.5 through the text box: the fiber starts in the XZ plane at
    # tan(theta0) = C0 a_re (fibersim.initial.start_angle_for_orbit)
    app.controls.c0_text.value = "0.5"
    app.tick(FRAME, None)
    assert app.sim.settings.orbit_constant == 0.5
    assert app.controls.c0_slider.value == pytest.approx(1.0 / 3.0, abs=0.001)
    a_re = rigid_equivalent_aspect_ratio(app.sim.config.model.fiber)
    theta0 = math.atan(0.5 * a_re)
    app.controls.reset_button.value = True  # a click
    app.sim.drain()
    assert app.sim.stepper.t == 0.0
    assert end_to_end(app)[2] == pytest.approx(math.cos(theta0), abs=1e-9)
    # the C0 slider: u = C0/(1+C0), 1 is inf
    app.controls.c0_slider.value = 1.0
    app.tick(FRAME, None)
    assert math.isinf(app.sim.settings.orbit_constant) and app.controls.c0_text.value == "inf"
    # the wall: on, H = 50, the centre of mass starts d_cm above y = -H/2
    app.controls.wall.value = True
    app.controls.wall_distance.value = 6.0
    app.tick(FRAME, None)
    params = app.sim.stepper.model.params
    assert params.wall.enabled and params.flow.channel_height == 50.0
    assert app.sim.history[0][3][1] == pytest.approx(-25.0 + 6.0, abs=1e-12)
    assert app.scene.wall.visible


def test_play_pause_step_speed(make_app) -> None:
    app = make_app()
    app.controls.speed.value = "x4"
    app.tick(FRAME, None)
    assert app.sim.settings.speed == 4.0
    t0 = app.sim.shown_state()[0]
    app.tick(FRAME, None)
    assert app.sim.shown_state()[0] - t0 == pytest.approx(4.0 * BASE_RATE * FRAME, rel=1e-9)
    app.controls.play_button.value = True  # pause
    app.tick(FRAME, None)
    assert not app.sim.playing and app.controls.play_button.label == "Play"
    t_paused = app.sim.shown_state()[0]
    run_ticks(app, 5)
    assert app.sim.shown_state()[0] == t_paused
    app.controls.step_button.value = True
    app.tick(FRAME, None)
    # one Step is 1/40 of the rigid period whatever the speed (a change one can see)
    assert app.sim.shown_state()[0] - t_paused == pytest.approx(
        STEP_FRACTION * app.sim.rigid_period, rel=1e-9
    )
    app.controls.play_button.value = True  # play again
    app.tick(FRAME, None)
    assert app.sim.playing and app.controls.play_button.label == "Pause"
    assert set(SPEEDS.values()) == {0.125, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0}


def test_view_toggles_skip_hidden_work(make_app) -> None:
    app = make_app()
    run_ticks(app, 3)
    app.controls.projection_box.value = False
    html = app.readouts.projections.content
    run_ticks(app, 10)
    assert app.readouts.projections.content == html and not app.readouts.projections.visible
    app.controls.projection_box.value = True
    run_ticks(app, 2)
    assert app.readouts.projections.content != html
    app.controls.sphere_box.value = False
    trail = app.scene.trail.points.copy()
    run_ticks(app, 5)
    assert not app.scene.trail.visible and np.array_equal(app.scene.trail.points, trail)


def test_bad_values_are_rejected_and_controls_revert(make_app) -> None:
    app = make_app()
    app.controls.kb_number.value = -5.0
    app.tick(FRAME, None)
    assert "not applied" in app.sim.notice and "bending stiffness (k_b*)" in app.sim.notice
    assert np.all(app.sim.stepper.model.params.fiber.bending_stiffness == 2500.0)
    assert float(app.controls.kb_number.value) == 2500.0  # reverted to what the simulation runs
    app.controls.c0_text.value = "lots"
    app.tick(FRAME, None)
    assert "orbit constant (C0)" in app.sim.notice and app.controls.c0_text.value == "1"
    # a wall distance that puts the beads (radius 0.5) into the wall
    app.controls.wall.value = True
    app.controls.wall_distance.value = 0.4
    app.tick(FRAME, None)
    assert "not applied" in app.sim.notice and not app.sim.settings.wall


# Presets ---------------------------------------------------------------------


@pytest.mark.parametrize("name", list(PRESETS))
def test_presets_load_exact_parameters(make_app, name: str) -> None:
    app = make_app()
    app.controls.speed.value = "x2"
    run_ticks(app, 2)
    app.controls.preset.value = name
    app.tick(FRAME, None)
    expected = PRESETS[name]
    assert app.sim.settings == expected.with_changes(speed=2.0)  # speed is the viewer's
    assert app.sim.stepper.model.params.to_dict() == expected.model_params().to_dict()
    assert app.sim.history[0][0] == 0.0
    assert np.array_equal(app.sim.history[0][3], expected.run_config().initial_state())
    # the controls show the exact values
    assert float(app.controls.kb_number.value) == expected.bending_stiffness
    assert app.controls.c0_text.value == (
        "inf" if math.isinf(expected.orbit_constant) else f"{expected.orbit_constant:g}"
    )
    assert app.controls.wall.value == expected.wall


def test_paper_presets_are_the_issue_cases() -> None:
    table = {(p.bending_stiffness, p.orbit_constant) for p in PRESETS.values()}
    # the paper's cases whose class holds over 15 periods here (issue 22: the others change
    # class as they drift and are no examples; docs/APP.md)
    for case in [(20.0, math.inf), (50.0, 0.5), (70.0, 0.1)]:
        assert case in table


def test_gallery_presets_are_examples_of_their_class() -> None:
    # the classroom recordings show examples whose class holds over 15 periods (tested with
    # the app's integrator in tests/test_eye.py): the file stem names that class
    from app.presets import EXAMPLE_CLASSES, GALLERY_PRESETS

    names = {"springy_rotation": "3A", "s_turn": "3C1", "u_turn": "3B", "s_loop_turn": "3C2"}
    assert {stem: EXAMPLE_CLASSES[n] for stem, n in GALLERY_PRESETS.items()} == names


# Physics through the app -------------------------------------------------------


def test_stiff_fiber_period_matches_jeffery(make_app) -> None:
    """The display integrator (rtol 1e-4, step cap) still measures Jeffery's period.

    A stiff chain's period equals Jeffery's for its rigid equivalent aspect ratio to 1e-4
    (tests/test_jeffery_rigid.py asserts that bound). The second full period is compared
    (the first holds the start-up transient of the straight start, -3e-4).
    """
    app = make_app(AppSettings(bending_stiffness=2500.0, orbit_constant=math.inf, speed=8.0))
    while app.sim.crossing_count < 5:
        app.tick(FRAME, None)
    r = app.sim.readouts()
    expected = jeffery.period(rigid_equivalent_aspect_ratio(app.sim.config.model.fiber))
    assert r.last_period == pytest.approx(expected, rel=1e-4)
    # crossings at T/2, T, 3T/2, 2T (the start in the XZ plane is no flip): one period
    assert r.periods_completed == 1
    assert math.isinf(r.apparent_orbit_constant) or r.apparent_orbit_constant > 5
    assert math.isinf(app.sim.stepper.integrator.dt_max)  # steps of their own size
    assert app.sim.stepper.integrator.dense_output  # frames interpolated
    assert display_method(app.sim.settings)[0] == app.sim.stepper.method == "ros34pw2"


def test_the_3d_scene_shows_the_simulated_fiber_frame_by_frame(make_app) -> None:
    """What the browser draws is the simulation: after every frame the scene's bead positions
    (centred on the centre of mass) and backbone are the Stepper's state at the display time
    (its dense output within the last step, which may reach past it), rebuilt here from the
    state vector by the model; the display time moves by the same amount every frame, and
    the fiber turns."""
    app = make_app(AppSettings(bending_stiffness=20.0, orbit_constant=math.inf, speed=4.0))
    shown, times = [], []
    for _ in range(12):
        app.tick(FRAME, None)
        st = app.sim.stepper
        t_shown = app.sim.shown_state()[0]
        times.append(t_shown)
        y = st.y if t_shown == st.t else st.integrator.interpolate(t_shown)
        conf = app.sim.stepper.model.configuration(y)
        r_cm = conf.positions.mean(axis=0)
        beads = app.scene.beads.batched_positions
        assert beads.shape == (15, 3)
        np.testing.assert_allclose(beads, conf.positions - r_cm, atol=1e-5)  # float32 scene
        np.testing.assert_allclose(app.scene.backbone.points[:, 0], beads[:-1], atol=1e-6)
        np.testing.assert_allclose(app.scene.backbone.points[:, 1], beads[1:], atol=1e-6)
        shown.append(beads.copy())
    assert np.allclose(np.diff(times), 4.0 * BASE_RATE * FRAME, rtol=1e-9)
    # the fiber turns in the flow: the drawn end-to-end direction changes from frame to frame
    ends = np.array([b[-1] - b[0] for b in shown])
    ends /= np.linalg.norm(ends, axis=1, keepdims=True)
    turned = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", ends[1:], ends[:-1]), -1, 1)))
    assert np.all(turned > 0.01) and turned.sum() > 5.0, turned


def test_simulation_error_pauses_and_never_streams_nan(make_app) -> None:
    app = make_app()
    run_ticks(app, 3)

    def blow_up(t_stop: float) -> None:
        raise UnstableError("unstable: test blow-up; reduce dt")

    app.sim.stepper.step = blow_up
    for _ in range(20):  # a frame within the last step needs no step: the next one fails
        shown = app.scene.beads.batched_positions.copy()
        app.tick(FRAME, None)
        if app.sim.error is not None:
            break
    assert not app.sim.playing and "test blow-up" in app.sim.error
    assert "paused: unstable: test blow-up" in app.readouts.readout.content
    assert np.all(np.isfinite(app.scene.beads.batched_positions))
    assert np.array_equal(app.scene.beads.batched_positions, shown)
    assert app.loop.nonfinite_blocked == 0
    assert issubclass(UnstableError, SimulationError)


def test_cant_keep_up_flag(make_app) -> None:
    app = make_app(AppSettings(speed=8.0))
    for _ in range(10):
        app.tick(FRAME, 1e-5)  # a deadline no step can meet: at most one step per frame
    assert not app.loop.keeping_up
    assert app.loop.real_time_factor < 0.9 * 8.0
    assert "can't keep up" in app.readouts.readout.content
    for _ in range(40):
        app.tick(FRAME, None)
    assert app.loop.keeping_up and app.loop.real_time_factor == pytest.approx(8.0, rel=1e-6)
    assert "can't keep up" not in app.readouts.readout.content


def test_class_label_and_what_the_eye_sees_in_the_readouts(make_app) -> None:
    app = make_app(AppSettings(speed=8.0))
    assert app.sim.readouts().class_label.startswith("watching the first full turn")
    while app.sim.eye.completed < 3:
        app.tick(FRAME, None)
    # the default k_b* = 2500 fiber: rigid in each period, so the headline holds
    assert app.sim.readouts().class_label.startswith("rigid rotation (rigid)")
    run_ticks(app, 8)  # the numbers refresh at 5 Hz
    content = app.readouts.readout.content
    assert "what the eye sees" in content and "largest joint bend 0 deg" in content
    assert "rigid rigid rigid" in content


# Threads, NaN, memory ----------------------------------------------------------


@pytest.mark.slow
def test_random_changes_from_threads(make_app) -> None:
    """1000 random control changes from 4 threads while the sim thread runs."""
    app = make_app(AppSettings(beads=8))
    app.start()
    errors: list[BaseException] = []
    presets = list(PRESETS)

    def actions(rng: random.Random) -> list:
        return [
            lambda: setattr(app.controls.kb_number, "value", round(10 ** rng.uniform(0.7, 4.2), 2)),
            lambda: setattr(app.controls.kb_slider, "value", round(rng.uniform(1.0, 4.0), 2)),
            lambda: setattr(app.controls.kb_number, "value", rng.choice([-1.0, 0.0])),  # rejected
            lambda: setattr(app.controls.twist, "value", round(rng.uniform(0.0, 2.0), 2)),
            lambda: setattr(app.controls.flow, "value", rng.choice(["simple shear", "parabolic"])),
            lambda: setattr(app.controls.wall_shift, "value", round(rng.uniform(0, 0.5), 2)),
            lambda: setattr(app.controls.beads, "value", rng.randint(2, 20)),
            lambda: setattr(app.controls.c0_slider, "value", round(rng.random(), 3)),
            lambda: setattr(app.controls.c0_text, "value", rng.choice(["0", "0.1", "inf", "x"])),
            lambda: setattr(app.controls.wall, "value", rng.random() < 0.5),
            lambda: setattr(app.controls.wall_distance, "value", round(rng.uniform(0.6, 24), 1)),
            lambda: setattr(app.controls.speed, "value", rng.choice(list(SPEEDS))),
            lambda: setattr(app.controls.play_button, "value", True),
            lambda: setattr(app.controls.step_button, "value", True),
            lambda: setattr(app.controls.reset_button, "value", True),
            lambda: setattr(app.controls.preset, "value", rng.choice(presets)),
        ]

    def worker(seed: int) -> None:
        rng = random.Random(seed)
        todo = actions(rng)
        try:
            for _ in range(250):
                rng.choice(todo)()
                time.sleep(rng.uniform(0.0, 0.02))
        except BaseException as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    start = time.perf_counter()
    threads = [threading.Thread(target=worker, args=(seed,)) for seed in range(4)]
    for th in threads:
        th.start()
    finite = True
    while any(th.is_alive() for th in threads):
        finite &= bool(np.all(np.isfinite(app.scene.beads.batched_positions)))
        time.sleep(0.01)
    elapsed = time.perf_counter() - start
    assert not errors, errors
    assert elapsed < 60.0
    loop = app.loop
    assert finite and loop.nonfinite_blocked == 0 and loop.loop_errors == 0, loop.last_loop_error
    # still alive and running
    app.sim.submit(beads=15, bending_stiffness=100.0, wall=False)
    app.sim.submit_action("play")
    time.sleep(0.5)
    t0 = app.sim.stepper.t
    time.sleep(0.5)
    assert app.sim.stepper.t > t0 and app.loop._thread.is_alive()
    assert np.all(np.isfinite(app.sim.stepper.y))


@pytest.mark.slow
def test_memory_flat_over_a_long_run(make_app) -> None:
    """Once the bounded stores are full, 700 more frames allocate almost nothing.

    Bound: 300 kB (measured ~20 kB before the class view; 190-230 kB with it, load ~6). A
    per-frame leak of the state (63 floats + tuple, ~600 B per frame) would add ~420 kB over
    700 frames, a new scene node name per frame ~0.7 MB of messages, and a new matplotlib
    figure per strip (what the first class view did) 2.9 MB. What does legitimately grow
    or swing: a few crossings (<= 400 kept), viser's per-property latest-message entries,
    the class view's period in progress (up to a period of frames, ~50 kB, nearly empty at
    one snapshot and full at the other; its bounds are tested in tests/test_eye.py), its
    period records (<= 16) and matplotlib's text and font caches of the strip's redraws.
    """
    app = make_app(AppSettings(speed=2.0), history_frames=100)
    run_ticks(app, 200)  # fills the 100-frame history (1 frame per 0.8 time units)
    assert len(app.sim.history) == 100
    tracemalloc.start()
    # a full turnover of the history under tracing, so "before" already holds its frames
    run_ticks(app, 160)
    before = tracemalloc.take_snapshot()
    run_ticks(app, 700)
    after = tracemalloc.take_snapshot()
    tracemalloc.stop()
    growth = sum(stat.size_diff for stat in after.compare_to(before, "filename"))
    assert growth < 300_000, growth
    assert len(app.sim.history) == 100 and app.sim.stepper.observer.crossings == []


# Exports -------------------------------------------------------------------------


def test_exports_h5md_csv_html(make_app, tmp_path) -> None:
    app = make_app(AppSettings(bending_stiffness=50.0, orbit_constant=0.5, speed=4.0))
    run_ticks(app, 60)  # 64 time units
    app.controls.kb_number.value = 60.0  # a live change, recorded in the file
    run_ticks(app, 10)
    path = app.exports.export("h5", None)
    data = read_trajectory(path)
    frames = list(app.sim.history)
    n_t = len(frames)
    assert data["position"]["value"].shape == (n_t, 15, 3)
    assert np.allclose(data["position"]["time"], [f[0] for f in frames])
    assert data["config"]["model"]["fiber"]["beads"] == 15
    expected = app.sim.stepper.model.configuration(frames[-1][3]).positions
    assert np.allclose(data["position"]["value"][-1], expected, atol=1e-12)
    with h5py.File(path) as f:
        assert "bending_stiffness" in f["parameters"].attrs["app.parameter_changes"]
    csv_path = app.exports.export("csv", None)
    rows = csv_path.read_text().splitlines()
    assert rows[0] == "time,strain,bead,x,y,z" and len(rows) == 1 + 15 * n_t
    last = np.array([[float(v) for v in r.split(",")[3:]] for r in rows[-15:]])
    assert np.allclose(last, expected, rtol=1e-5, atol=1e-5)  # 6 significant digits
    html_path = app.exports.export("html", None)
    page = html_path.read_text()
    assert "__VISER_EMBED_DATA__" in page and len(page) > 100_000
    assert app.exports.export("png", None) is None  # no browser connected
    assert "screenshot needs a connected browser" in app.controls.export_status.content
    assert not list(html_path.parent.glob(".tmp-*"))


def test_interrupted_export_leaves_no_file(tmp_path, monkeypatch) -> None:
    target = tmp_path / "out.csv"

    def interrupted(src, dst):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_bytes(target, b"x" * 1000)  # the writer every export uses
    assert not target.exists() and not list(tmp_path.iterdir())


# Helpers, command line, shutdown -------------------------------------------------


def test_helpers() -> None:
    assert round_sig(69.984, 3) == 70.0 and round_sig(123456.0, 3) == 123000.0
    for c0 in (0.0, 0.1, 0.5, 1.0, 7.0):
        assert slider_to_c0(c0_to_slider(c0)) == pytest.approx(c0, rel=2e-3)
    assert math.isinf(slider_to_c0(1.0)) and c0_to_slider(math.inf) == 1.0
    colors = bend_colors(np.array([0.0, 0.35, 1.0]))
    assert tuple(colors[0]) == (40, 110, 230) and tuple(colors[1]) == tuple(colors[2]) == (
        230,
        50,
        40,
    )
    pos = np.stack([np.linspace(-5, 5, 6), np.zeros(6), np.zeros(6)], axis=1)
    svg = projection_svg(pos, bend_colors(np.zeros(6)), 6.0)
    assert svg.count("<circle") == 18 and svg.count("<svg") == 3
    rotated = pos[:, [1, 0, 2]]
    assert projection_svg(rotated, bend_colors(np.zeros(6)), 6.0) != svg
    with pytest.raises(ValueError, match="flow"):
        AppSettings(flow="couette")
    with pytest.raises(ValueError, match="beads"):
        AppSettings(beads=1)
    with pytest.raises(ValueError, match="action"):
        Simulation().submit_action("fly")


def test_command_line_defaults_to_localhost() -> None:
    args = parse_args([])
    assert args.host == "127.0.0.1" and args.port == 8080
    assert PRESETS[args.preset].bending_stiffness == 20.0  # the S-turn
    assert parse_args(["--share"]).host == "0.0.0.0"
    with pytest.raises(SystemExit):
        parse_args(["--port", "70000"])


@pytest.mark.slow
def test_ctrl_c_shuts_down_cleanly(tmp_path) -> None:
    proc = subprocess.Popen(
        [sys.executable, "-m", "app", "--port", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        cwd=Path(__file__).resolve().parent.parent,
    )
    try:
        deadline = time.time() + 60
        lines = []
        while time.time() < deadline:
            line = proc.stdout.readline()
            lines.append(line)
            if "fibersim app at http://127.0.0.1:" in line:
                break
        else:
            pytest.fail("the app did not start: " + "".join(lines))
        time.sleep(1.0)  # the sim thread is running
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, out
    assert "fibersim app stopped" in out and "Traceback" not in out


@pytest.mark.slow
def test_the_icosphere_asset_is_trimesh_s_icosphere() -> None:
    """The app loads its bead and orientation-sphere mesh from static/ (trimesh's import
    would cost a third of the start); it must be exactly what trimesh builds."""
    import trimesh

    from app.scene import icosphere

    mesh = trimesh.creation.icosphere(subdivisions=2, radius=0.5)
    vertices, faces = icosphere(0.5)
    assert np.allclose(vertices, mesh.vertices, rtol=0, atol=1e-15)
    assert np.array_equal(faces, mesh.faces)


def test_apparent_orbit_constant_of_a_round_off_rock_angle_is_not_negative() -> None:
    """An in-plane crossing may report a rock angle of -1e-16 rad; its orbit constant is 0,
    not -1e-16, which jeffery.orientation refuses (seen in the threaded sessions test)."""
    from app.presets import GALLERY_PRESETS
    from fibersim.model import jeffery

    sim = Simulation(PRESETS[GALLERY_PRESETS["springy_rotation"]])
    c = sim._apparent(-1.25e-16)
    assert 0.0 <= c < 1e-15
    jeffery.orientation(np.zeros(1), sim.rigid_ratio, c)  # accepted downstream
    assert sim._apparent(0.3) == pytest.approx(math.tan(0.3) / sim.rigid_ratio)

"""The defects listed in issue "A classroom of visitors", one test each (no browser).

Each of these failed on the app before the fix (commit be12863): the views, the paired
boxes, out-of-range input, N = 2, N = 60 with the wall, presets and "custom", pause,
step, exports, recordings, the orbit plots' axes, the class names and the help.
"""

from __future__ import annotations

import math
import re
import time
import types

import numpy as np
import pytest
import viser
from helpers import wait

from app.camera import content_box, in_view
from app.controls import CUSTOM, LABELS
from app.panels import help_markdown
from app.presets import PRESETS, AppSettings
from app.readouts import orbit_plots
from app.server import FiberApp
from app.sim import STEP_FRACTION, Simulation, label_in_words
from app.visitors import VisitorSessions
from app.wsclient import HeadlessClient

FRAME = 1.0 / 30.0


def ticks(app: FiberApp, n: int) -> None:
    for _ in range(n):
        app.tick(FRAME, None)


def fiber_in_view(session, client) -> bool:
    cam = client.camera
    frame = session.sim.frame()
    beads = frame.positions - frame.r_cm  # drawn relative to the centre of mass
    lo, hi = content_box(session.scene.half_length, session.scene.sphere_beside)
    corners = np.array(
        [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    )
    points = np.concatenate([beads, corners])
    return bool(
        np.all(in_view(points, cam.position, cam.look_at, cam.up_direction, cam.fov, cam.aspect))
    )


def test_views_frame_the_fiber_reset_view_and_refit(tmp_path) -> None:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    manager = VisitorSessions(server, AppSettings(), export_dir=tmp_path)
    tab = HeadlessClient(server.get_port())
    try:
        wait(
            lambda: (
                manager.sessions
                and None not in manager.sessions.values()
                and "Reset view" in tab.gui_by_label
            ),
            what="a session",
        )
        session = next(iter(manager.sessions.values()))
        client = next(iter(server.get_clients().values()))
        assert fiber_in_view(session, client)  # the start view
        for axis in "XYZ":
            tab.set_value("Look along", axis)  # what the button sends
            wait(
                lambda axis=axis: session._view_axis.get(client.client_id) == axis,
                what=f"look along {axis}",
            )
            assert fiber_in_view(session, client), axis
            forward = client.camera.look_at - client.camera.position
            assert abs(forward["XYZ".index(axis)]) > 0.99 * np.linalg.norm(forward)
        tab.click("Reset view")
        wait(lambda: session._view_axis.get(client.client_id) == "reset", what="reset")
        assert fiber_in_view(session, client)
        # 60 beads: the fiber is four times longer and the camera re-fits
        tab.set_value(LABELS["beads"], 60)
        wait(lambda: session.scene.n_beads == 60, what="60 beads")
        wait(lambda: fiber_in_view(session, client), what="the re-fit")
    finally:
        tab.close()
        manager.stop()
        server.stop()


def test_paired_boxes_show_what_they_control(make_app) -> None:
    app = make_app(AppSettings(bending_stiffness=20.0, orbit_constant=math.inf, speed=8.0))
    c = app.controls
    # the sliders' own number boxes (log10 k_b* = 1.3, u = 1) are hidden; the boxes
    # beside show 20 and inf
    css = c.slider_css.content
    for slider in (c.kb_slider, c.c0_slider):
        assert f'[id="{slider._impl.uuid}"] ~ div {{ display: none; }}' in css
    assert c.kb_number.value == "20" and c.c0_text.value == "inf"
    assert "stiffness" in c.kb_slider.label and "C0" in c.c0_slider.label
    # the apparent orbit constant of a fiber turning in the flow plane reads inf
    while app.sim.crossing_count < 2:
        app.tick(FRAME, None)
    ticks(app, 6)
    assert "e+0" not in app.readouts.readout.content
    assert "inf (turning in the flow plane)" in app.readouts.readout.content


def test_out_of_range_input_is_refused_with_a_message_that_clears(make_app) -> None:
    app = make_app()
    for typed in (1.0, 1e6):
        app.controls.kb_number.value = typed
        ticks(app, 1)
        assert app.sim.settings.bending_stiffness == 2500.0
        assert np.all(app.sim.stepper.model.params.fiber.bending_stiffness == 2500.0)
        assert app.controls.kb_number.value == "2500"  # the box shows what runs
        assert "must be between 10 and 10000" in app.readouts.readout.content
    app.controls.kb_number.value = 100.0
    ticks(app, 1)
    assert app.sim.settings.bending_stiffness == 100.0
    assert "must be between" not in app.readouts.readout.content
    # a refusal also clears on the next valid change that is not a parameter
    app.controls.c0_text.value = "-3"
    ticks(app, 1)
    assert "not applied" in app.readouts.readout.content
    app.controls.speed.value = "x2"
    ticks(app, 1)
    assert "not applied" not in app.readouts.readout.content


def test_two_beads_give_no_classifier_error(make_app) -> None:
    app = make_app(AppSettings(beads=2, speed=8.0))
    while app.sim.crossing_count < 3:
        app.tick(FRAME, None)
    ticks(app, 6)
    label = app.sim.readouts().class_label
    assert "error" not in label and "rigid rotation" in label
    assert "error" not in app.readouts.readout.content


def test_sixty_beads_with_the_wall_grow_the_channel(make_app) -> None:
    app = make_app(AppSettings(wall=True, wall_distance=9.0))
    app.controls.beads.value = 60
    ticks(app, 1)
    assert app.sim.settings.beads == 60 and app.sim.stepper.model.n_beads == 60
    flow = app.sim.stepper.model.params.flow
    assert flow.channel_height > app.sim.stepper.model.params.fiber.length
    assert f"the channel grew to H = {flow.channel_height:g}" in app.sim.notice
    assert app.controls.beads.value == 60  # no jump back


def test_rechoosing_a_preset_reloads_it_and_custom_after_an_edit(make_app) -> None:
    app = make_app()
    name = "S-turn (k_b*=20, C0=inf)"
    app.controls.preset.value = name
    ticks(app, 30)
    assert app.controls.preset.value == name and app.sim.stepper.t > 5
    app.controls.kb_number.value = 30.0
    ticks(app, 1)
    assert app.controls.preset.value == CUSTOM  # no longer the preset's values
    app.controls.preset.value = name  # chosen again: loaded again
    ticks(app, 1)
    assert app.sim.settings.bending_stiffness == 20.0 and app.sim.stepper.t < 1.0
    assert app.controls.preset.value == name


def test_pause_acts_at_once(make_app) -> None:
    app = make_app()
    app.start()
    time.sleep(0.3)
    app.controls.play_button.value = True  # the click, in the callback thread
    assert not app.sim.playing  # before the frame loop ran again
    time.sleep(0.1)
    t = app.sim.stepper.t
    time.sleep(0.3)
    assert app.sim.stepper.t == t  # frozen where it was


def test_a_step_is_visible(make_app) -> None:
    app = make_app(AppSettings(bending_stiffness=20.0, orbit_constant=math.inf))
    ticks(app, 3)
    app.controls.play_button.value = True
    ticks(app, 1)
    t0, p0 = app.sim.shown_state()[0], app.sim.frame().end_to_end
    app.controls.step_button.value = True
    ticks(app, 1)
    dt = app.sim.shown_state()[0] - t0
    assert dt == pytest.approx(STEP_FRACTION * app.sim.rigid_period, rel=1e-9) and dt > 1.5
    turn = math.degrees(math.acos(np.clip(p0 @ app.sim.frame().end_to_end, -1, 1)))
    assert turn > 0.5  # degrees of the fiber's turn, even far from a flip


def test_exports_download_with_their_full_name(make_app) -> None:
    app = make_app(PRESETS["S-turn (k_b*=20, C0=inf)"].with_changes(speed=4.0))
    ticks(app, 40)
    sent = []
    client = types.SimpleNamespace(
        send_file_download=lambda name, data, **kw: sent.append((name, len(data), kw))
    )
    path = app.exports.export("csv", client)
    assert path is not None
    name, size, kwargs = sent[0]
    assert kwargs.get("save_immediately") is True  # a download, not a stacking pop-up
    assert re.fullmatch(r"fibersim-s-turn-\d{8}-\d{6}-[0-9a-f]{6}-1\.csv", name) and size > 1000
    assert name in app.controls.export_status.content  # the whole name, on one line


def test_recordings_carry_title_parameters_and_class(make_app) -> None:
    app = make_app(PRESETS["S-turn (k_b*=20, C0=inf)"].with_changes(speed=8.0))
    while app.sim.crossing_count < 2:
        app.tick(FRAME, None)
    path = app.exports.export("html", None)
    page = path.read_text()
    assert "<title>fibersim: S-turn (k_b*=20, C0=inf)</title>" in page
    assert "k_b* = 20, C0 = inf, N = 15" in page
    assert "class of motion (classifier):" in page


def test_orbit_plot_axes_are_labelled_by_what_they_show() -> None:
    sim = Simulation(AppSettings(bending_stiffness=2500.0, orbit_constant=math.inf))
    sim.advance_time(4.2 * sim.rigid_period)  # 4 turns, 8 crossings
    rock, period, _strip = orbit_plots(sim)
    for svg in (rock, period):
        assert ">turns completed<" in svg and ">periods<" not in svg
    # both x axes run to the same number of turns (not 4 and 8)
    x_max = [re.findall(r'text-anchor="end">([0-9.]+)</text>', svg)[-1] for svg in (rock, period)]
    assert x_max[0] == x_max[1] and 3.5 <= float(x_max[0]) <= 4.6


def test_classes_are_named_in_words_and_explained_in_the_help() -> None:
    assert label_in_words("3C1") == "pure S-turn (3C1)"
    assert label_in_words("rigid") == "rigid rotation (rigid)"
    text = help_markdown()
    for code in ("rigid", "2", "3A", "3B", "3C1", "3C2"):
        assert f"**{code}**" in text, code
    assert "docs/" not in text  # nothing a student cannot open


# "Name that motion" ------------------------------------------------------------------


def test_exercise_round_hides_reveals_and_scores(make_app) -> None:
    from app.presets import EXERCISE_POOL

    app = make_app(AppSettings(speed=8.0))
    ex = app.exercise
    s_turn = next(c for c in EXERCISE_POOL if c.answer == "3C1")
    ex.new_case(s_turn)
    ticks(app, 2)
    readout = app.readouts.readout.content
    assert readout.count("hidden (exercise)") == 7 and "20, 0.667" not in readout
    assert not app.controls.live_folder.visible and not app.controls.preset.visible
    ex.answer.value = "pure S-turn (3C1)"
    ex.check_button.value = True  # too early: no full turn watched yet, no score
    assert ex.rounds == 0 and "Watch at least one full turn" in ex.result.content
    while app.sim.eye.completed < 1:  # one full turn at x8
        app.tick(FRAME, None)
    ex.check_button.value = True  # click (the dropdown still says 3C1)
    assert ex.score == 1 and ex.rounds == 1
    assert "**Right!**" in ex.result.content and "k_b* = 20, C0 = inf" in ex.result.content
    assert "its periods: 3C1" in ex.result.content
    assert "1 of 1" in ex.score_text.content
    ticks(app, 8)  # the numbers refresh at 5 Hz
    assert "hidden" not in app.readouts.readout.content and app.controls.live_folder.visible
    # a second round, answered wrongly
    ex.new_case(next(c for c in EXERCISE_POOL if c.answer == "rigid"))
    ticks(app, 2)
    while app.sim.eye.completed < 1:
        app.tick(FRAME, None)
    ex.answer.value = "S-loop turn (3C2)"
    ex.check_button.value = True
    assert ex.score == 1 and ex.rounds == 2 and "**Not quite**" in ex.result.content
    assert "rigid rotation (rigid)" in ex.result.content


def test_exercise_pool_covers_the_classes_and_grows_by_one_entry() -> None:
    from app.presets import EXERCISE_POOL, ExerciseCase, exercise_choices

    # every class this model shows steadily, the U-turn by a slightly curved fiber (no
    # spin-rotation: its bend fades within 15 periods here; tests/test_eye.py runs each case)
    assert set(exercise_choices()) == {"rigid", "3A", "3B", "3C1", "3C2"}
    without_3b = tuple(c for c in EXERCISE_POOL if c.answer != "3B")
    assert "3B" not in exercise_choices(without_3b)
    curved = ExerciseCase("3B", AppSettings(bending_stiffness=50.0, curvature=0.5), 1.0, "a U")
    assert "3B" in exercise_choices((*without_3b, curved))  # one entry adds a class


def test_every_control_has_a_plain_label_and_a_hint(make_app) -> None:
    app = make_app()
    c, ex = app.controls, app.exercise
    widgets = [
        *c.inputs(),
        c.projection_box,
        c.view_buttons,
        c.reset_view,
        c.export_h5,
        c.export_csv,
        c.export_png,
        c.export_html,
        *ex.inputs(),
    ]
    for w in widgets:
        assert w.hint and len(w.hint) > 15, w.label
    assert c.kb_slider.label == "bending stiffness (k_b*)"
    assert "(orbit constant C0)" in c.c0_slider.label and "Keys:" in c.keys_help.content

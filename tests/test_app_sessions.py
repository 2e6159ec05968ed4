"""Sessions without a browser: one per tab, cleanup, the cap, idle pause, presenter mode.

Visitors are ``app.wsclient.HeadlessClient``: real websocket connections speaking
viser's protocol to a real server on a free local port, so ``on_client_connect``,
``client.gui``/``client.scene`` and the disconnect path are viser's own. A control
change is the same ``GuiUpdateMessage`` a browser sends.
"""

from __future__ import annotations

import gc
import random
import threading
import time
import tracemalloc

import numpy as np
import pytest
from helpers import wait

from app.controls import LABELS
from app.presets import AppSettings
from app.render import FrameLoop
from app.visitors import PresenterSession, VisitorSessions
from app.wsclient import HeadlessClient


@pytest.fixture
def visitors(server, tmp_path):
    made = []

    def factory(**kwargs) -> VisitorSessions:
        kwargs.setdefault("history_frames", 200)
        manager = VisitorSessions(server, AppSettings(beads=8), export_dir=tmp_path, **kwargs)
        made.append(manager)
        return manager

    yield factory
    for manager in made:
        manager.stop()


def ready(manager: VisitorSessions, n: int) -> bool:
    sessions = list(manager.sessions.values())
    return len(sessions) == n and None not in sessions


def session_of(manager: VisitorSessions, index: int):
    return list(manager.sessions.values())[index]


def test_a_new_tab_gets_the_fiber_moving_before_its_panel(visitors, server) -> None:
    """The panel (and the scene's axes, sphere and flow arrows) is sent only once the
    browser reports the camera pose the app set, i.e. has drawn the fiber's first frame:
    a page laying out the panel draws nothing for about a second (issue 23, item 11)."""
    manager = visitors()
    tab = HeadlessClient(server.get_port(), echo_camera=False)  # has not drawn yet
    try:
        wait(lambda: len(tab.frame_times) >= 6, what="fiber frames")
        first = tab.fiber_positions().copy()
        wait(lambda: not np.array_equal(tab.fiber_positions(), first), what="a moving fiber")
        time.sleep(0.5)
        assert "Pause" not in tab.gui_by_label  # no controls yet, the fiber moves
        assert "/orient/sphere" not in tab.scene_props and "/axes/arrows" not in tab.scene_props
        assert session_of(manager, 0) is None  # reserved while its panel waits
        assert "a flexible fiber in a flow" in tab.texts()  # the app's line, not viser's own
        tab.report_camera()  # the browser has drawn the pose
        wait(lambda: "Pause" in tab.gui_by_label, what="the panel")
        wait(lambda: "/orient/sphere" in tab.scene_props, what="the orientation sphere")
        wait(lambda: ready(manager, 1), what="the session")
        assert "/axes/arrows" in tab.scene_props and "/flow/arrows" in tab.scene_props
    finally:
        tab.close()


def test_a_tab_closed_before_its_panel_stops_its_session(visitors, server) -> None:
    """A tab that never reports its camera and closes: its session stops and nothing waits
    for the panel's time-out."""
    manager = visitors()

    def loops() -> int:
        return sum(t.name == FrameLoop.thread_name and t.is_alive() for t in threading.enumerate())

    before = loops()
    tab = HeadlessClient(server.get_port(), echo_camera=False)
    wait(lambda: len(tab.frame_times) >= 3, what="fiber frames")
    assert loops() == before + 1
    tab.close()
    start = time.perf_counter()
    wait(lambda: loops() == before, timeout=4.0, what="its frame loop stopped")
    assert time.perf_counter() - start < 2.0  # not after the 5-s wait for the panel
    assert not manager.sessions


def test_a_watcher_s_reset_leaves_the_owner_s_sphere_where_it_is(visitors, clients, server):
    """Looking along X puts the orientation sphere beside the fiber in that client's scene;
    a watcher joining (its view reset) moves the sphere in its own scene only."""
    manager = visitors(max_sessions=1)
    clients()
    wait(lambda: ready(manager, 1), what="the owner's session")
    session = session_of(manager, 0)
    owner = next(iter(server.get_clients().values()))
    session.look_along("X", owner)
    owner_scene = session.scene
    assert owner_scene.sphere_beside
    clients()
    wait(
        lambda: len(manager.watchers) == 1 and None not in manager.watchers.values(),
        what="the watcher",
    )
    (_, _, watcher_scene) = next(iter(manager.watchers.values()))
    assert watcher_scene is not owner_scene and not watcher_scene.sphere_beside
    assert owner_scene.sphere_beside  # before the fix the watcher's reset moved it back


def test_each_tab_gets_its_own_session(visitors, clients) -> None:
    manager = visitors()
    a = clients()
    wait(lambda: ready(manager, 1), what="the first session")
    b = clients()
    wait(lambda: ready(manager, 2), what="the second session")
    sa, sb = session_of(manager, 0), session_of(manager, 1)
    assert sa is not sb and sa.sim is not sb.sim
    wait(lambda: "Pause" in a.gui_by_label and "Pause" in b.gui_by_label, what="both panels")
    assert a.uuid("Pause") != b.uuid("Pause")  # two panels, not one shared
    # a change in tab A acts on A only
    a.set_value(LABELS["kb_number"], 70.0)
    wait(lambda: sa.sim.settings.bending_stiffness == 70.0, what="A's stiffness")
    a.click("Pause")
    wait(lambda: not sa.sim.playing, what="A paused")
    time.sleep(0.3)
    assert sb.sim.settings.bending_stiffness == AppSettings().bending_stiffness
    assert sb.sim.playing
    t_b = sb.sim.stepper.t
    wait(lambda: sb.sim.stepper.t > t_b + 1.0, what="B keeps running")
    # each tab's scene holds its own fiber
    wait(
        lambda: a.fiber_positions() is not None and b.fiber_positions() is not None,
        what="both scenes",
    )
    assert a.fiber_positions().shape == b.fiber_positions().shape == (8, 3)
    b.set_value(LABELS["beads"], 12)
    wait(
        lambda: b.fiber_positions() is not None and b.fiber_positions().shape == (12, 3),
        what="B's 12 beads",
    )
    assert a.fiber_positions().shape == (8, 3)


def test_closed_tab_frees_its_session(visitors, clients) -> None:
    manager = visitors(threads=False)  # one scheduler for all sessions
    a = clients()
    wait(lambda: ready(manager, 1), what="a session")
    session = session_of(manager, 0)
    assert session.loop.running and len(manager.scheduler) == 1
    a.close()
    wait(lambda: not manager.sessions and not session.loop.running, what="the session to be freed")
    assert len(manager.scheduler) == 0
    t = session.sim.stepper.t
    time.sleep(0.3)
    assert session.sim.stepper.t == t  # nothing steps it any more


def test_closed_tab_frees_its_thread(visitors, clients) -> None:
    manager = visitors()  # the default: a thread per session
    a = clients()
    wait(lambda: ready(manager, 1), what="a session")
    session = session_of(manager, 0)
    thread = session.loop._thread
    assert thread is not None and thread.is_alive()
    a.close()
    wait(lambda: not manager.sessions and not session.loop.running, what="the session to be freed")
    thread.join(5.0)
    assert not thread.is_alive()


@pytest.mark.slow
def test_cap_tells_the_extra_visitor_and_lets_them_watch(visitors, clients) -> None:
    manager = visitors(max_sessions=1)
    first = clients()
    wait(lambda: ready(manager, 1), what="the first session")
    extra = clients()
    wait(
        lambda: "This server is full" in extra.texts() and "Pause" in extra.gui_by_label,
        what="the plain message",
    )
    assert "at most 1 fibers" in extra.texts() and "watching" in extra.texts()
    assert len(manager.sessions) == 1 and manager.refused == 1
    session = session_of(manager, 0)
    # the extra visitor watches the first session: frames arrive, controls are disabled
    wait(lambda: extra.fiber_positions() is not None, what="the watched fiber")
    t0 = time.perf_counter()
    time.sleep(1.0)
    assert extra.frames_per_second(t0) > 5
    pause = extra.uuid("Pause")
    assert extra.gui_value(pause, "disabled") is True
    extra.click("Pause")  # a forged click from a watcher does nothing
    time.sleep(0.5)
    assert session.sim.playing
    first.click("Pause")
    wait(lambda: not session.sim.playing, what="the owner's pause")
    # the watcher leaving frees nothing of the owner's
    extra.close()
    wait(lambda: not manager.watchers, what="the watcher to go")
    assert len(session.views) == 1 and len(session.draw_targets()[0]) == 1


def test_idle_session_pauses(visitors, clients) -> None:
    manager = visitors(idle_seconds=0.5)
    a = clients()
    wait(lambda: ready(manager, 1), what="a session")
    session = session_of(manager, 0)
    wait(lambda: not session.sim.playing, timeout=10, what="the idle pause")
    assert "nobody used this page" in session.sim.notice
    t = session.sim.stepper.t
    frames = session.loop.frames_sent
    time.sleep(0.5)
    assert session.sim.stepper.t == t and session.loop.frames_sent == frames  # costs nothing
    a.click("Play")
    wait(lambda: session.sim.playing, what="play again")


@pytest.mark.slow
def test_many_sessions_change_at_once_from_threads(visitors, clients) -> None:
    """6 tabs, 4 threads sending random changes through the websockets for ~4 s: no
    exception in any frame loop, no non-finite frame sent, every session still runs;
    then memory is flat over rounds of tabs opening and closing."""
    manager = visitors(max_sessions=10)
    tabs = [clients() for _ in range(6)]
    wait(lambda: ready(manager, 6), what="6 sessions")
    for tab in tabs:
        wait(lambda tab=tab: "Pause" in tab.gui_by_label, what="every panel")
    errors: list[BaseException] = []

    def worker(seed: int) -> None:
        rng = random.Random(seed)
        try:
            for _ in range(120):
                tab = rng.choice(tabs)
                choice = rng.random()
                if choice < 0.3:
                    tab.set_value(
                        LABELS["kb_number"],
                        rng.choice([round(10 ** rng.uniform(0.7, 4.0), 2), -1.0]),
                    )
                elif choice < 0.5:
                    tab.set_value(LABELS["beads"], rng.randint(2, 20))
                elif choice < 0.7:
                    tab.click(rng.choice(["Reset", LABELS["step"]]))
                elif choice < 0.85:
                    tab.set_value(LABELS["c0_text"], rng.choice(["0", "0.3", "inf", "x"]))
                else:
                    tab.set_value(LABELS["wall"], rng.random() < 0.5)
                time.sleep(rng.uniform(0.0, 0.03))
        except BaseException as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    threads = [threading.Thread(target=worker, args=(seed,)) for seed in range(4)]
    for th in threads:
        th.start()
    finite = True
    while any(th.is_alive() for th in threads):
        for tab in tabs:
            pos = tab.fiber_positions()
            finite &= pos is None or bool(np.all(np.isfinite(pos)))
        time.sleep(0.02)
    assert not errors, errors
    sessions = list(manager.sessions.values())
    for s in sessions:
        assert s.loop.loop_errors == 0, s.loop.last_loop_error
        assert s.loop.nonfinite_blocked == 0
    assert finite
    for s in sessions:
        s.sim.submit_action("play")
    time.sleep(0.3)
    times = [s.sim.stepper.t for s in sessions]
    time.sleep(0.6)
    assert all(s.sim.stepper.t > t for s, t in zip(sessions, times))
    for tab in tabs:
        tab.close()
    wait(lambda: not manager.sessions, what="all sessions freed")

    # memory: rounds of 4 tabs opening and closing leave nothing behind
    port = tabs[0].port

    def round_trip() -> None:
        opened = [HeadlessClient(port) for _ in range(4)]
        wait(lambda: ready(manager, 4), what="4 sessions")
        running = list(manager.sessions.values())
        time.sleep(0.3)
        for tab in opened:
            tab.close()
        wait(
            lambda: not manager.sessions and not any(s.loop.running for s in running),
            what="4 sessions freed",
        )
        running.clear()
        time.sleep(0.2)
        gc.collect()

    round_trip()  # warm-up: caches, compiled kernels, the first warning's source lines
    round_trip()
    tracemalloc.start()
    before = tracemalloc.take_snapshot()
    for _ in range(3):
        round_trip()
    after = tracemalloc.take_snapshot()
    tracemalloc.stop()
    # the server side only (not the test's own websocket clients)
    server_side = [
        tracemalloc.Filter(False, "*wsclient.py"),
        tracemalloc.Filter(False, "*websockets*"),
        tracemalloc.Filter(False, "*linecache.py"),
        tracemalloc.Filter(False, "*tracemalloc.py"),
    ]
    after, before = after.filter_traces(server_side), before.filter_traces(server_side)
    growth = sum(stat.size_diff for stat in after.compare_to(before, "filename"))
    # measured: ~10-30 kB; one session with 200 saved frames holds ~275 kB (leaking them
    # on purpose, 12 leaked sessions added 3.3 MB); the bound allows about one
    assert growth < 300_000, growth


@pytest.mark.slow
def test_presenter_mode_watchers_follow_and_cannot_act(server, clients, tmp_path) -> None:
    shared = PresenterSession(server, AppSettings(beads=8), export_dir=tmp_path, history_frames=200)
    shared.start()
    try:
        presenter = clients()
        wait(lambda: len(shared.views) == 1, what="the presenter")
        watcher = clients()
        wait(lambda: len(shared.views) == 2, what="the watcher")
        wait(lambda: "You are presenting" in presenter.texts(), what="presenter banner")
        wait(lambda: "watching the presenter" in watcher.texts(), what="watcher banner")
        wait(
            lambda: (
                LABELS["kb_number"] in watcher.gui_by_label
                and LABELS["kb_number"] in presenter.gui_by_label
            ),
            what="both panels",
        )
        stiffness = LABELS["kb_number"]
        box = watcher.uuid(stiffness)
        assert watcher.gui_value(box, "disabled") is True
        assert presenter.gui_value(presenter.uuid(stiffness), "disabled") is False
        # the watcher's clicks and edits do nothing
        watcher.click("Pause")
        watcher.set_value(stiffness, 33.0)
        time.sleep(0.5)
        assert shared.session.sim.playing
        assert shared.session.sim.settings.bending_stiffness == 2500.0
        # the presenter's change shows on the watcher's controls
        presenter.set_value(stiffness, 70.0)
        # the exact box is a text box: it shows the value as text
        wait(lambda: str(watcher.gui_value(box, "value")) == "70", what="the watcher to follow")
        # one fiber for everyone: both see the same frames
        presenter.click("Pause")
        wait(lambda: not shared.session.sim.playing, what="pause")
        time.sleep(0.5)
        assert np.array_equal(presenter.fiber_positions(), watcher.fiber_positions())
        # the presenter leaves: the watcher presents
        presenter.close()
        wait(lambda: "You are presenting" in watcher.texts(), what="handover")
        wait(lambda: watcher.gui_value(box, "disabled") is False, what="enabled controls")
    finally:
        shared.stop()


def test_presenter_key(server, clients, tmp_path) -> None:
    shared = PresenterSession(
        server,
        AppSettings(beads=8),
        presenter_key="sesame",
        export_dir=tmp_path,
        history_frames=200,
    )
    shared.start()
    try:
        first = clients()
        wait(
            lambda: (
                "watching the presenter" in first.texts() and "presenter key" in first.gui_by_label
            ),
            what="no key: watcher",
        )
        first.set_value("presenter key", "wrong")
        time.sleep(0.3)
        assert shared.presenter is None
        first.set_value("presenter key", "sesame")
        wait(lambda: "You are presenting" in first.texts(), what="the key holder presents")
        first.click("Pause")
        wait(lambda: not shared.session.sim.playing, what="the presenter's pause")
    finally:
        shared.stop()


@pytest.mark.slow
def test_sessions_share_the_frame_budget(visitors, clients) -> None:
    """Many tabs: each session draws budget / N frames per second (at most 30); a tab that
    closes gives its share back."""
    from app.visitors import MIN_FPS, session_fps

    manager = visitors(frame_budget=60.0)
    tabs = [clients() for _ in range(4)]
    wait(lambda: ready(manager, 4), what="4 sessions")
    wait(
        lambda: all(s.loop.fps == 15.0 for s in manager.sessions.values()),
        what="60 / 4 frames per second each",
    )
    sessions = list(manager.sessions.values())
    t0 = [s.loop.frames_sent for s in sessions]
    time.sleep(1.0)
    rates = [s.loop.frames_sent - f for s, f in zip(sessions, t0)]
    assert all(8 <= r <= 17 for r in rates), rates  # drawn at ~15, not 30
    tabs[0].close()
    tabs[1].close()
    wait(
        lambda: ready(manager, 2) and all(s.loop.fps == 30.0 for s in manager.sessions.values()),
        what="2 sessions back at 30 frames per second",
    )
    assert session_fps(1000, 540.0) == MIN_FPS and session_fps(1, 540.0) == 30.0


def test_command_line_flags_of_the_classroom() -> None:
    from app.server import parse_args
    from app.visitors import default_max_sessions

    args = parse_args([])
    assert not args.shared and args.max_sessions is None and args.idle_minutes == 10
    assert default_max_sessions() >= 15 and args.frame_budget == 540.0
    args = parse_args(["--shared", "--presenter-key", "k3y"])
    assert args.shared and args.presenter_key == "k3y"
    assert parse_args(["--max-sessions", "3", "--scheduler"]).max_sessions == 3
    for bad in (
        ["--presenter-key", "k"],
        ["--max-sessions", "0"],
        ["--idle-minutes", "-1"],
        ["--frame-budget", "0"],
    ):
        with pytest.raises(SystemExit):
            parse_args(bad)

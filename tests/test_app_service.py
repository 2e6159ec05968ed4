"""Issue 28, items 12-17: the app as a network service, one visitor must not take it over.

Visitors are ``app.wsclient.HeadlessClient`` connections to a real viser server on
127.0.0.1 (a free port), as in test_app_sessions.py; every flood is bounded in messages
(<= 20 000) and time (<= 15 s).
"""

from __future__ import annotations

import errno
import gc
import logging
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
import types
from pathlib import Path

import msgspec
import pytest
from helpers import wait

from app import export as app_export
from app.controls import LABELS
from app.export import Exporter
from app.guard import UPDATE_BURST, UPDATE_RATE
from app.presets import AppSettings
from app.sim import Simulation
from app.visitors import KeyGuard, PresenterSession, VisitorSessions
from app.wsclient import HeadlessClient

ROOT = Path(__file__).resolve().parents[1]
NOT_HERE = "192.0.2.1"
"""TEST-NET-1 (RFC 5737): documentation only, never an address of this machine."""


@pytest.fixture
def managers():
    made: list = []
    yield made
    for manager in made:
        manager.stop()


def ready(manager: VisitorSessions, n: int) -> bool:
    sessions = list(manager.sessions.values())
    return len(sessions) == n and None not in sessions


def raw_update(client: HeadlessClient, uuid: str, value) -> None:
    client._ws.send(
        msgspec.msgpack.encode(
            {"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": value}}
        )
    )


# Item 12: a flood from one visitor --------------------------------------------------

FLOODER = """
import sys, time
import msgspec
from app.controls import LABELS
from app.guard import UPDATE_BURST, UPDATE_RATE
from app.wsclient import HeadlessClient
port, n = int(sys.argv[1]), int(sys.argv[2])
a = HeadlessClient(port)
a.wait_for(lambda: LABELS["kb_number"] in a.gui_by_label, 30, "the panel")
uuid = a.uuid(LABELS["kb_number"])
print("ready", flush=True)
sys.stdin.readline()
t0 = time.perf_counter()
i = 0
try:
    for i in range(n):
        a._ws.send(msgspec.msgpack.encode({"type": "GuiUpdateMessage", "uuid": uuid,
                                           "updates": {"value": 10.0 + i % 10}}))
        if time.perf_counter() - t0 > 8.0:  # bounded in time on a slow machine too
            break
    i += 1
except Exception as exc:  # the server cut the connection
    print(f"cut off after {i} updates ({type(exc).__name__}); ", end="")
print(f"{i} sent in {time.perf_counter() - t0:.2f} s", flush=True)
time.sleep(6)
try:
    a.close()
except Exception:
    pass
"""


@pytest.mark.slow
def test_a_flood_from_one_visitor_keeps_the_other_visitors_frame_rate(
    server, clients, managers, tmp_path
):
    """Visitor A (another process, as a flooding browser is) sends 20 000 stiffness
    updates as fast as it can while visitor B watches its own fiber. Measured on main: B
    fell from ~29 to ~1.3 frames per second in the 3 s from the flood's start and was
    still at 0.5 two seconds later (a backlog of queued callbacks); now ~18-21 and ~28.5
    (A is cut off past FLOOD_LIMIT updates over the limit)."""
    manager = VisitorSessions(server, AppSettings(beads=8), export_dir=tmp_path, history_frames=200)
    managers.append(manager)
    b = clients()
    wait(lambda: ready(manager, 1), what="B's session")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    flooder = subprocess.Popen(
        [sys.executable, "-c", FLOODER, str(server.get_port()), "20000"],
        env=env,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert flooder.stdout.readline().strip() == "ready"
        wait(lambda: ready(manager, 2), what="A's session")
        session_a = list(manager.sessions.values())[1]
        time.sleep(1.0)
        t0 = time.perf_counter()
        time.sleep(1.5)
        calm = b.frames_per_second(t0)
        t0 = time.perf_counter()
        flooder.stdin.write("go\n")
        flooder.stdin.flush()
        sent = flooder.stdout.readline().strip()
        time.sleep(max(0.0, 3.0 - (time.perf_counter() - t0)))
        flooded = b.frames_per_second(t0)
        t1 = time.perf_counter()
        time.sleep(2.0)
        after = b.frames_per_second(t1)
        print(
            f"{sent}; B: {calm:.1f} frames/s calm, {flooded:.1f} in the 3 s from the "
            f"flood's start, {after:.1f} after"
        )
        assert calm > 10, calm
        assert flooded > 0.4 * calm, (calm, flooded)
        assert after > 0.7 * calm, (calm, after)  # no backlog of queued callbacks
        # the flooder is cut off past FLOOD_LIMIT; its session is freed
        assert manager.gate.disconnected == 1
        wait(lambda: ready(manager, 1), what="A's session freed")
        assert not session_a.loop.running
    finally:
        flooder.kill()
        flooder.wait()


def test_updates_over_the_rate_are_coalesced_to_the_last_value(server, clients, managers, tmp_path):
    """A burst under the flood limit: held back, and the last value sent wins."""
    manager = VisitorSessions(server, AppSettings(beads=8), export_dir=tmp_path, history_frames=200)
    managers.append(manager)
    a = clients()
    wait(lambda: ready(manager, 1) and LABELS["kb_number"] in a.gui_by_label, what="a panel")
    session = list(manager.sessions.values())[0]
    uuid = a.uuid(LABELS["kb_number"])
    applied = []
    session.sim.submit = (lambda real: lambda **kw: (applied.append(kw), real(**kw)))(
        session.sim.submit
    )
    for i in range(499):
        raw_update(a, uuid, 10.0 + i % 10)
    raw_update(a, uuid, 42.0)
    # the held-back last value reaches the box; then Enter (the exact box's form submits)
    wait(lambda: float(session.controls.kb_number.value) == 42.0, what="the last value")
    form = a.gui_by_uuid[uuid]["container_uuid"]
    a._ws.send(msgspec.msgpack.encode({"type": "GuiFormSubmitMessage", "uuid": form}))
    wait(
        lambda: session.sim.settings.bending_stiffness == 42.0,
        timeout=10,
        what="the last value applied",
    )
    time.sleep(0.5)
    assert manager.gate.disconnected == 0 and a.closed_reason == ""
    assert manager.gate.coalesced >= 500 - UPDATE_BURST - 10 * UPDATE_RATE
    assert len(applied) <= UPDATE_BURST + 10 * UPDATE_RATE  # not 500 callbacks


# Item 13: the presenter key ----------------------------------------------------------


@pytest.mark.slow
def test_presenter_key_guess_loop_is_locked_out(server, clients, tmp_path):
    """On main a 4-digit guess loop found the key in seconds."""
    shared = PresenterSession(
        server, AppSettings(beads=8), presenter_key="0421", export_dir=tmp_path, history_frames=200
    )
    shared.start()
    try:
        guesser = clients()
        wait(lambda: "presenter key" in guesser.gui_by_label, what="the key box")
        uuid = guesser.uuid("presenter key")
        t0 = time.monotonic()
        for guess in range(1000):  # paced like a patient script: ~2 ms apart
            raw_update(guesser, uuid, f"{guess:04d}")
            time.sleep(0.002)
        wait(lambda: "Too many tries" in guesser.texts(), timeout=10, what="the lockout")
        time.sleep(1.0)
        assert shared.presenter is None
        assert time.monotonic() - t0 < 15
        assert shared.key_guard.refused > 0
        # a new connection from the same address does not reset the count
        again = clients()
        wait(lambda: "presenter key" in again.gui_by_label, what="the key box")
        again.set_value("presenter key", "0421")
        wait(lambda: "Too many tries" in again.texts(), timeout=10, what="still locked")
        assert shared.presenter is None
    finally:
        shared.stop()


def test_key_guard_counts_per_address_and_forgets_after_the_window():
    guard = KeyGuard("sesame", attempts=3, window=0.5)
    assert guard.check("a", "s") is False and guard.check("a", "se") is False
    assert guard.check("a", "sesame") is True
    locked = guard.check("a", "sesame")
    assert locked is not True and locked is not False and 0 < locked <= 0.5
    assert guard.check("b", "sesame") is True  # another address
    time.sleep(0.6)
    assert guard.check("a", "sesame") is True


# Item 14: exports --------------------------------------------------------------------


def test_watchers_cannot_export(server, clients, tmp_path):
    shared = PresenterSession(
        server, AppSettings(beads=8), export_dir=tmp_path / "exports", history_frames=200
    )
    shared.start()
    try:
        presenter = clients()
        wait(lambda: len([v for v in shared.views.values() if v]) == 1, what="presenter")
        watcher = clients()
        wait(
            lambda: (
                "Trajectory (CSV)" in watcher.gui_by_label
                and "watching the presenter" in watcher.texts()
            ),
            what="the watcher's panel",
        )
        assert watcher.gui_value(watcher.uuid("Trajectory (CSV)"), "disabled") is True
        time.sleep(0.5)
        for _ in range(3):  # the button is disabled; a hand-made click is refused
            watcher.click("Trajectory (CSV)")
        wait(lambda: "watchers cannot export" in watcher.texts(), what="the refusal")
        assert not (tmp_path / "exports").exists() or not list((tmp_path / "exports").iterdir())
        wait(lambda: "Trajectory (CSV)" in presenter.gui_by_label, what="presenter panel")
        presenter.click("Trajectory (CSV)")
        wait(lambda: "downloaded" in presenter.texts(), what="the presenter's export")
        assert len(list((tmp_path / "exports").glob("*.csv"))) == 1
    finally:
        shared.stop()


def _sim_with_frames() -> Simulation:
    sim = Simulation(AppSettings(beads=5), history_frames=50)
    for _ in range(30):
        sim.advance(0.05, None)
    return sim


@pytest.fixture(scope="module")
def sim():
    return _sim_with_frames()


def _sent():
    sent: list = []
    return sent, types.SimpleNamespace(
        send_file_download=lambda name, data, **kw: sent.append((name, len(data)))
    )


def test_two_sessions_exporting_in_the_same_second_keep_both_files(sim, tmp_path, monkeypatch):
    monkeypatch.setattr(app_export.time, "strftime", lambda fmt, *a: "20260101-120000")
    one, two = (Exporter(sim, tmp_path, lambda: []) for _ in range(2))
    sent, client = _sent()
    paths = [one.export("csv", client), two.export("csv", client), one.export("csv", client)]
    assert None not in paths and len({p.name for p in paths}) == 3
    assert len(list(tmp_path.glob("*.csv"))) == 3
    assert all(
        re.fullmatch(r"fibersim-[a-z0-9-]+-20260101-120000-[0-9a-f]{6}-\d+\.csv", name)
        for name, _ in sent
    )


def test_a_new_session_removes_only_dead_writers_temporaries(sim, tmp_path):
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    try:
        live = [
            tmp_path / f".tmp-{os.getpid()}-inprogress.h5",
            tmp_path / f".tmp-{sleeper.pid}-inprogress.h5",
        ]
        stale = tmp_path / f".tmp-{dead.pid}-killed.h5"
        for p in [*live, stale]:
            p.write_bytes(b"partial")
        Exporter(sim, tmp_path, lambda: [])  # a new session
        assert all(p.exists() for p in live) and not stale.exists()
    finally:
        sleeper.kill()
        sleeper.wait()


def test_export_folder_use_is_bounded_per_session(sim, tmp_path, monkeypatch):
    monkeypatch.setattr(app_export, "EXPORT_KEEP", 3)
    exporter = Exporter(sim, tmp_path, lambda: [])
    sent, client = _sent()
    for _ in range(5):
        assert exporter.export("csv", client) is not None
    assert len(sent) == 5 and len(list(tmp_path.glob("*.csv"))) == 3  # the 3 newest kept
    assert {p.name for p in tmp_path.glob("*.csv")} == {name for name, _ in sent[-3:]}
    monkeypatch.setattr(app_export, "EXPORT_QUOTA_BYTES", exporter.bytes_written + 1)
    assert exporter.export("csv", client) is not None  # the quota is not reached yet
    assert exporter.export("csv", client) is None
    assert len(sent) == 6


def test_rescue_copies_are_bounded_per_session(sim, tmp_path, monkeypatch):
    rescue = tmp_path / "rescue"
    rescue.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(rescue))
    exports = tmp_path / "exports"
    real = app_export.write_csv

    def full_disk(path, s):  # the export folder is full, the temporary one is not
        if Path(path).parent == exports:
            raise OSError(errno.ENOSPC, "No space left on device")
        real(path, s)

    monkeypatch.setattr(app_export, "write_csv", full_disk)
    exporter = Exporter(sim, exports, lambda: [])
    status = types.SimpleNamespace(content="")
    exporter.status_lines = lambda client: [status]
    sent, client = _sent()
    results = [exporter.export("csv", client) for _ in range(4)]
    assert [r is not None for r in results] == [True, True, False, False]
    assert len(list(rescue.iterdir())) == app_export.EXPORT_RESCUES == 2
    assert "disk is full" in status.content and "no rescue copy" in status.content


# Item 15: a limit on watchers --------------------------------------------------------


def test_watchers_beyond_the_limit_are_refused_with_a_message(server, clients, tmp_path):
    shared = PresenterSession(
        server, AppSettings(beads=8), export_dir=tmp_path, history_frames=200, max_watchers=2
    )
    shared.start()
    try:
        tabs = []
        for n in range(1, 4):
            tabs.append(clients())
            wait(lambda n=n: len([v for v in shared.views.values() if v]) == n, what=f"{n} panels")
        late = clients()
        wait(lambda: "server is full" in late.texts(), what="the refusal")
        assert "at most 2 watchers" in late.texts()
        time.sleep(0.3)
        assert len(shared.views) == 3 and shared.refused_watchers == 1
        assert LABELS["kb_number"] not in late.gui_by_label  # no panel at all
        tabs[1].close()  # a place frees: the next visitor watches
        wait(lambda: len(shared.views) == 2, what="the watcher gone")
        later = clients()
        wait(lambda: "watching the presenter" in later.texts(), what="a new watcher")
    finally:
        shared.stop()


def test_per_tab_overflow_watchers_are_limited_too(server, clients, managers, tmp_path):
    manager = VisitorSessions(
        server,
        AppSettings(beads=8),
        max_sessions=1,
        max_watchers=1,
        export_dir=tmp_path,
        history_frames=200,
    )
    managers.append(manager)
    clients()
    wait(lambda: ready(manager, 1), what="the session")
    watcher = clients()
    wait(lambda: "watching the first visitor" in watcher.texts(), what="the watcher")
    late = clients()
    wait(lambda: "at most 1 watchers" in late.texts(), what="the refusal")
    assert len(manager.watchers) == 1 and manager.refused_watchers == 1


# Item 16: wrongly typed messages -------------------------------------------------------


@pytest.mark.slow
def test_wrongly_typed_messages_log_one_line_not_a_traceback(
    server, clients, managers, tmp_path, caplog, capfd
):
    """On main each of them wrote a full traceback (5 000: 3.6 MB of log)."""
    manager = VisitorSessions(server, AppSettings(beads=8), export_dir=tmp_path, history_frames=200)
    managers.append(manager)
    a = clients()
    wait(lambda: ready(manager, 1) and LABELS["kb_number"] in a.gui_by_label, what="a panel")
    # a slider takes only numbers (the exact boxes are text boxes: any string is a draft)
    uuid = a.uuid(LABELS["speed"])
    caplog.set_level(logging.WARNING)
    flow = a.uuid(LABELS["flow"])
    for i in range(500):
        raw_update(a, uuid, ["not", "a", "number", i] if i % 2 else f"abc{i}")
        if i % 10 == 0:  # a dropdown value that is none of its options
            raw_update(a, flow, f"no such flow {i}")
        time.sleep(0.001)
    wait(lambda: manager.gate.bad >= 50, timeout=10, what="the bad updates handled")
    time.sleep(0.5)
    gc.collect()  # asyncio logs an unretrieved task exception when the task is collected
    out, err = capfd.readouterr()
    text = out + err + caplog.text
    assert "Traceback" not in text and "Task exception" not in text
    lines = [r for r in caplog.records if r.name == "fibersim.app"]
    assert len(lines) == 1, [r.getMessage() for r in lines]
    assert "cannot be used" in lines[0].getMessage()
    assert len(text) < 2000
    # the visitor's connection and session still work
    a.set_value(LABELS["kb_number"], 55.0)
    session = list(manager.sessions.values())[0]
    wait(lambda: session.sim.settings.bending_stiffness == 55.0, what="a good value")


# Item 17: --host not on this machine; real signals --------------------------------------


def _app(*args: str) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen(
        [sys.executable, "-m", "app", *args],
        env=env,
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def test_host_not_on_this_machine_exits_2_at_once(tmp_path):
    proc = _app("--host", NOT_HERE, "--port", "0", "--export-dir", str(tmp_path))
    try:
        out, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:  # on main: "Server stopped", then deaf to signals
        proc.kill()
        out, err = proc.communicate()
        pytest.fail(f"--host {NOT_HERE} hung: {out[-300:]} {err[-300:]}")
    assert proc.returncode == 2, (out, err)
    assert f"--host {NOT_HERE}: this machine cannot listen on it" in err
    assert "Traceback" not in err and "Server stopped" not in out + err


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_app_stops_cleanly_on_a_real_signal(tmp_path, signum):
    proc = _app("--host", "127.0.0.1", "--port", "0", "--export-dir", str(tmp_path))
    try:
        deadline = time.monotonic() + 120  # the first start may compile the kernels
        line = ""
        while time.monotonic() < deadline and "fibersim app at" not in line:
            line = proc.stdout.readline()
            if not line and proc.poll() is not None:
                break
        assert "fibersim app at http://127.0.0.1:" in line, proc.stderr.read()[-500:]
        proc.send_signal(signum)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err[-500:]
    assert "fibersim app stopped" in out and "Traceback" not in err

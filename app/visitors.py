"""Who gets which session: one per browser tab (the default) or one shared (presenter mode).

``VisitorSessions``: every browser tab that connects gets a ``Session`` of its own on
its ``client.gui``/``client.scene`` (own simulation, controls, scene and panels), and its
own frame-loop thread (or, with ``threads=False``, one scheduler thread steps and draws
every session in turn). A closed tab stops and frees its session; a tab nobody used for
``idle_seconds`` pauses (a paused session steps and draws nothing). Beyond
``max_sessions`` a visitor is told plainly why and watches the oldest session,
read-only.

``PresenterSession`` (``--shared``): one simulation drawn into the server's scene (one
message per frame for every browser); the presenter's panel acts, every other panel
shows the same values read-only. The presenter is the first visitor, or, with a
presenter key, whoever types the key.
"""

from __future__ import annotations

import hmac
import os
import threading
import time
from collections import deque
from pathlib import Path

import viser

from .controls import prepare_panel
from .exercise import prepare_in_background
from .export import EXPORT_DIR
from .guard import UpdateGate
from .presets import AppSettings
from .render import FIRST_FRAMES, FPS, Scheduler
from .scene import FiberScene
from .session import Session, View, initial_camera
from .sim import warm_rpy

IDLE_SECONDS = 600.0
"""A session nobody used for 10 minutes pauses."""


SESSIONS_PER_CORE = 15
"""Sessions per core (docs/APP.md, the load table: on this shared 2-core machine 30
visitors got ~17 frames per second each at real time with the frame budget)."""


FRAME_BUDGET = 540.0
"""Frames per second the server draws for all sessions together. Measured with 30 visitors
(docs/APP.md): a budget of 450 gave each 14.5 frames per second at real time, 540 gave
17.5, 720 only 14-15 (saturated) and no budget (30 each) 4.5 with the real-time factor at
0.8, the threads fighting over the interpreter lock. With more than 540 / 30 = 18
sessions each one's frame rate is lowered alike (not below ``MIN_FPS``): every visitor keeps
real time and a fair share."""
MIN_FPS = 8.0


MAX_WATCHERS = 20
"""Watchers at once (``--max-watchers``): read-only visitors of a presenter session, or of
the oldest session when the per-tab sessions are all taken. Every watcher's panel is updated
with every frame: 97 watchers brought the presenter from 29.7 to 4.2 frames per second
(issue 28). Beyond the limit a visitor is told why and shown nothing else."""

KEY_ATTEMPTS = 20
"""Presenter key comparisons one address may make per ``KEY_WINDOW`` (a key is compared
as it is typed, one comparison per keystroke); beyond them the box refuses until the window
has passed. A 4-digit key then takes hours to guess, not 6 s (issue 28)."""
KEY_WINDOW = 60.0
"""Seconds of the presenter key's attempt window."""


def refused_watcher_message(max_watchers: int) -> str:
    return (
        f"**This server is full.** It shows the fiber to at most {max_watchers} "
        "watchers at once and all places are taken. Reload the page later, or ask the "
        "teacher."
    )


PANEL_WAIT = 5.0
"""Seconds after which a new tab gets its panel even if its browser has not reported that it
drew the fiber (its camera at the pose the app set)."""
PANEL_AFTER_FIBER = 0.3
"""Seconds between that report and the panel: the browser's next frames (its first one,
with every shader compiled, takes about 0.25 s here in software WebGL) move the fiber
before the panel's layout holds the page."""


def remote_address(server: viser.ViserServer, client_id: int) -> str:
    """The visitor's IP address (the client id when unknown): limits that a reconnect
    must not reset are counted per address."""
    connection = server._websock_server._live_connections.get(client_id)
    if connection is None:  # gone already
        return f"client-{client_id}"
    try:
        return str(connection.remote_address[0])
    except (AttributeError, IndexError, TypeError):
        return f"client-{client_id}"


class KeyGuard:
    """At most ``attempts`` presenter key comparisons per ``window`` seconds per address.

    Parameters
    ----------
    key : str
    attempts : int
    window : float
        Seconds.
    """

    def __init__(self, key: str, attempts: int = KEY_ATTEMPTS, window: float = KEY_WINDOW) -> None:
        self._key = key.encode("utf-8")
        self.attempts, self.window = attempts, window
        self._tries: dict[str, deque[float]] = {}
        self._lock = threading.Lock()
        self.refused = 0

    def check(self, address: str, guess: str) -> bool | float:
        """True for the key, False for a wrong guess, or the seconds left of a lockout."""
        now = time.monotonic()
        with self._lock:
            tries = self._tries.setdefault(address, deque())
            while tries and now - tries[0] > self.window:
                tries.popleft()
            if len(tries) >= self.attempts:
                self.refused += 1
                return max(0.1, self.window - (now - tries[0]))
            tries.append(now)
        # constant time: how much of a guess is right must not show in the reply's timing
        return hmac.compare_digest(guess.encode("utf-8"), self._key)


def session_fps(n_sessions: int, budget: float = FRAME_BUDGET) -> float:
    """Frames per second of each of ``n_sessions`` sessions sharing ``budget``."""
    return max(MIN_FPS, min(FPS, budget / max(1, n_sessions)))


def default_max_sessions() -> int:
    """``SESSIONS_PER_CORE`` times the cores this process may use."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cores = os.cpu_count() or 1
    return max(1, SESSIONS_PER_CORE * cores)


def full_message(max_sessions: int) -> str:
    return (
        f"**This server is full.** It runs at most {max_sessions} fibers at once, one "
        "per open page, and all are in use, so you cannot start your own right now. "
        "You are **watching the first visitor's fiber** (the controls are read-only). "
        "Reload the page when someone closes theirs, or ask the teacher."
    )


WARM_WAIT = 20.0
"""Seconds the background warm-ups wait for a first visitor's frames before they start
anyway."""


def warm_later(settings: AppSettings | None) -> threading.Thread:
    """The exercise's start states and the interactions' kernels (``app.sim.warm_rpy``),
    computed in a daemon thread once a visitor's fiber moves (``FIRST_FRAMES``), or after
    ``WARM_WAIT`` seconds: their seconds of CPU no longer delay the first frames."""

    def run() -> None:
        FIRST_FRAMES.wait(WARM_WAIT)
        warm_rpy(settings)
        prepare_in_background()

    thread = threading.Thread(target=run, daemon=True, name="fibersim-warm-later")
    thread.start()
    return thread


class VisitorSessions:
    """One session per browser tab, at most ``max_sessions`` of them.

    Parameters
    ----------
    server : viser.ViserServer
    settings : AppSettings or None
        What a new session starts with.
    max_sessions : int or None
        Cap (None: ``default_max_sessions()``).
    idle_seconds : float or None
        Pause a session nobody used for this long (None: never).
    export_dir : Path
    history_frames : int or None
    frame_budget : float
        Frames per second for all sessions together (``session_fps``; threads only).
    max_watchers : int
        Visitors beyond ``max_sessions`` who may watch (``MAX_WATCHERS``); further ones
        are told the server is full.
    threads : bool
        One thread per session (the default) or, if False, one scheduler thread for all
        (``app.render.Scheduler``). Measured in docs/APP.md: on this shared 2-core machine
        threads delivered more frames per second at 10 and 30 visitors.
    panel_after : float
        Seconds between a new tab's browser reporting that it drew the fiber and its panel
        (``PANEL_AFTER_FIBER``; tests of other things may not wait).
    """

    def __init__(
        self,
        server: viser.ViserServer,
        settings: AppSettings | None = None,
        max_sessions: int | None = None,
        idle_seconds: float | None = IDLE_SECONDS,
        export_dir: Path = EXPORT_DIR,
        history_frames: int | None = None,
        threads: bool = True,
        frame_budget: float = FRAME_BUDGET,
        max_watchers: int = MAX_WATCHERS,
        panel_after: float = PANEL_AFTER_FIBER,
    ) -> None:
        self.server = server
        self.panel_after = panel_after
        if max_watchers < 0:
            raise ValueError(f"max_watchers must be >= 0, got {max_watchers}")
        self.max_watchers = max_watchers
        self.gate = UpdateGate(server)
        self.frame_budget = frame_budget
        self.scheduler = None if threads else Scheduler()
        if self.scheduler is not None:
            self.scheduler.start()
        self.settings = settings
        self.max_sessions = default_max_sessions() if max_sessions is None else max_sessions
        if self.max_sessions < 1:
            raise ValueError(f"max_sessions must be >= 1, got {self.max_sessions}")
        self.idle_seconds = idle_seconds
        self.export_dir = export_dir
        self.history_frames = history_frames
        self.sessions: dict[int, Session | None] = {}
        """Client id -> its session (None while it is built)."""
        self.watchers: dict[int, tuple[Session, View, FiberScene] | None] = {}
        """Client id of a visitor beyond the cap -> (the session watched, view, scene); None
        while it is built."""
        self._pending: dict[int, tuple[Session, FiberScene, threading.Timer]] = {}
        """Client id -> a new tab's running session, its scene and the panel's fallback
        timer, until its panel is sent (``_finish``)."""
        self.refused = 0
        self.refused_watchers = 0
        self._lock = threading.Lock()
        self._closed = False
        half = 0.5 * (settings or AppSettings()).model_params().fiber.length
        server.initial_camera.position, server.initial_camera.look_at = initial_camera(half)
        server.on_client_connect(self.connect)
        server.on_client_disconnect(self.disconnect)
        warm_later(settings)

    def connect(self, client: viser.ClientHandle) -> None:
        """A new tab: its own session, or (beyond the cap) a read-only view of the oldest."""
        self.gate.add_client(client)
        with self._lock:
            if self._closed:
                return None
            full = len(self.sessions) >= self.max_sessions
            if not full:
                self.sessions[client.client_id] = None  # reserved while it is built
        if full:
            self.refused += 1
            self._watch_oldest(client)
            return None
        session = Session(lambda: [client], self.settings, self.export_dir, self.history_frames)
        session.loop.idle_seconds = self.idle_seconds
        # The fiber first, moving, then the rest: on this machine a browser lays out the
        # panel for about a second with nothing else drawn, so the panel is sent once the
        # browser has drawn the fiber (docs/APP.md, "Start-up"). Nothing here waits: a
        # class connecting at once must not hold viser's callback threads.
        prepare_panel(client.gui)
        fiber_scene = session.add_scene(client.scene, client.atomic, decorated=False)
        fallback = threading.Timer(PANEL_WAIT, self._finish, (client,))
        fallback.daemon = True
        with self._lock:
            gone = self._closed or client.client_id not in self.sessions
            if not gone:
                self._pending[client.client_id] = (session, fiber_scene, fallback)
        if gone:  # the tab closed (or the server stopped) meanwhile
            return None
        # before the pose is sent: a browser may report it before this returns
        session.when_posed(client, lambda: self._finish_after(client, self.panel_after))
        session.look_along("reset", client)
        session.follow_viewport(client)
        session.loop.draw(force=True)
        session.start(self.scheduler)
        fallback.start()
        with self._lock:  # disconnect and stop drop the reservation with the pending entry
            gone = client.client_id not in self.sessions
        if gone:  # closed meanwhile: its disconnect stopped the session before it started
            session.stop()
        return None

    def _finish_after(self, client: viser.ClientHandle, seconds: float) -> None:
        timer = threading.Timer(seconds, self._finish, (client,))
        timer.daemon = True
        timer.start()

    def _finish(self, client: viser.ClientHandle) -> None:
        """A new tab's axes, sphere and flow arrows and its panel, once (then it counts)."""
        with self._lock:
            pending = self._pending.pop(client.client_id, None)
        if pending is None:  # finished already, or the tab closed
            return
        session, fiber_scene, fallback = pending
        fallback.cancel()
        session.decorate(fiber_scene)
        session.add_view(client.gui, client)
        with self._lock:
            gone = self._closed or client.client_id not in self.sessions
            if gone:
                self.sessions.pop(client.client_id, None)
            else:
                self.sessions[client.client_id] = session
        if gone:
            session.stop()
            return
        self._share_frames()

    def _share_frames(self) -> None:
        """Give every running session the same share of the frame budget."""
        with self._lock:
            sessions = [s for s in self.sessions.values() if s is not None]
        fps = session_fps(len(sessions), self.frame_budget)
        for session in sessions:
            session.loop.fps = fps

    def _watch_oldest(self, client: viser.ClientHandle) -> None:
        with self._lock:
            oldest = next((s for s in self.sessions.values() if s is not None), None)
            crowded = len(self.watchers) >= self.max_watchers
            if not crowded and oldest is not None:
                self.watchers[client.client_id] = None  # reserved while it is built
        if crowded:
            self.refused_watchers += 1
            client.gui.add_markdown(refused_watcher_message(self.max_watchers))
            return
        if oldest is None:
            client.gui.add_markdown(full_message(self.max_sessions))
            return
        scene = oldest.add_scene(client.scene, client.atomic)
        view = oldest.add_view(client.gui, client, read_only=True)
        oldest.look_along("reset", client)
        view.controls.banner.content = full_message(self.max_sessions)
        with self._lock:
            gone = client.client_id not in self.watchers
            if not gone:
                self.watchers[client.client_id] = (oldest, view, scene)
        if gone:  # the tab closed meanwhile
            oldest.remove_view(view)
            oldest.remove_scene(scene)

    def disconnect(self, client: viser.ClientHandle) -> None:
        """A closed tab: stop its session and free it (or stop watching)."""
        self.gate.remove_client(client.client_id)
        with self._lock:
            session = self.sessions.pop(client.client_id, None)
            pending = self._pending.pop(client.client_id, None)
            watching = self.watchers.pop(client.client_id, None)
            # the watchers of this session lose what they watch: they see a notice
            orphans = [
                (cid, w) for cid, w in self.watchers.items() if w is not None and w[0] is session
            ]
        if pending is not None:  # closed before its panel was sent
            pending[2].cancel()
            pending[0].stop()
        if watching is not None:
            watched, view, scene = watching
            watched.remove_view(view)
            watched.remove_scene(scene)
        if session is not None:
            session.stop()
            self._share_frames()
        for _, (_, view, _) in orphans:
            view.controls.banner.content = (
                "**The fiber you watched has closed.** Reload the page to start your own."
            )

    def stop(self) -> None:
        """Stop every session (server shutdown)."""
        with self._lock:
            self._closed = True
            sessions = [s for s in self.sessions.values() if s is not None]
            for session, _, fallback in self._pending.values():
                fallback.cancel()
                sessions.append(session)
            self._pending.clear()
            self.sessions.clear()
            self.watchers.clear()
        for session in sessions:
            session.stop()
        if self.scheduler is not None:
            self.scheduler.stop()


class PresenterSession:
    """One shared simulation; the presenter acts, everyone else watches.

    Parameters
    ----------
    server : viser.ViserServer
    settings : AppSettings or None
    presenter_key : str or None
        Without a key the first visitor presents (and, when they leave, the longest
        connected watcher); with a key only a visitor who types it presents.
    export_dir : Path
    history_frames : int or None
    max_watchers : int
        Watchers at once besides the presenter (``MAX_WATCHERS``); further visitors are
        told the server is full (with a key, a refused visitor can still type it).
    """

    def __init__(
        self,
        server: viser.ViserServer,
        settings: AppSettings | None = None,
        presenter_key: str | None = None,
        export_dir: Path = EXPORT_DIR,
        history_frames: int | None = None,
        max_watchers: int = MAX_WATCHERS,
    ) -> None:
        if max_watchers < 0:
            raise ValueError(f"max_watchers must be >= 0, got {max_watchers}")
        self.server = server
        self.max_watchers = max_watchers
        self.refused_watchers = 0
        self.gate = UpdateGate(server)
        self.presenter_key = presenter_key or None
        self.key_guard = KeyGuard(self.presenter_key) if self.presenter_key else None
        self.session = Session(
            lambda: list(server.get_clients().values()), settings, export_dir, history_frames
        )
        half = 0.5 * (settings or AppSettings()).model_params().fiber.length
        server.initial_camera.position, server.initial_camera.look_at = initial_camera(half)
        self.session.add_scene(server.scene, server.atomic)
        self.views: dict[int, View | None] = {}
        """Client id -> its panel (None while it is built)."""
        self.presenter: int | None = None
        self._lock = threading.Lock()
        self.session.loop.draw(force=True)
        server.on_client_connect(self.connect)
        server.on_client_disconnect(self.disconnect)
        warm_later(settings)

    def start(self) -> None:
        self.session.start()

    def connect(self, client: viser.ClientHandle) -> None:
        self.gate.add_client(client)
        with self._lock:
            present = self.presenter_key is None and self.presenter is None
            if present:
                self.presenter = client.client_id
            watchers = len(self.views) - (
                self.presenter is not None and self.presenter in self.views
            )
            crowded = not present and watchers >= self.max_watchers
            if not crowded:
                self.views[client.client_id] = None  # reserved while it is built
        if crowded:
            self.refused_watchers += 1
            client.gui.add_markdown(refused_watcher_message(self.max_watchers))
            self._add_key_box(client)
            return None
        view = self.session.add_view(client.gui, client, read_only=not present)
        self.session.look_along("reset", client)
        self.session.follow_viewport(client)
        with self._lock:
            gone = client.client_id not in self.views
            if not gone:
                self.views[client.client_id] = view
        if gone:
            self.session.remove_view(view)
            return None
        self._add_key_box(client)
        self._show_roles()
        self.session.loop.draw(force=True)

    def _add_key_box(self, client: viser.ClientHandle) -> None:
        if self.key_guard is None:
            return
        key = client.gui.add_text(
            "presenter key",
            "",
            hint="type the key from the command line to control the shared fiber",
        )
        status = client.gui.add_markdown("")
        guard = self.key_guard

        @key.on_update
        def _(_: object) -> None:
            verdict = guard.check(remote_address(self.server, client.client_id), key.value)
            if verdict is True:
                status.content = ""
                with self._lock:
                    refused = client.client_id not in self.views
                    if refused:
                        self.views[client.client_id] = None
                if refused:  # the presenter was refused as a watcher: give them a panel
                    view = self.session.add_view(client.gui, client, read_only=True)
                    self.session.look_along("reset", client)
                    with self._lock:
                        self.views[client.client_id] = view
                self.make_presenter(client.client_id)
            elif verdict is not False:  # locked out: the seconds left
                status.content = (
                    f"**Too many tries.** Wait {verdict:.0f} s before typing "
                    "the presenter key again."
                )

    def make_presenter(self, client_id: int) -> None:
        with self._lock:
            if self.views.get(client_id) is None:
                return
            self.presenter = client_id
        self._show_roles()

    def _show_roles(self) -> None:
        with self._lock:
            views = {cid: v for cid, v in self.views.items() if v is not None}
            presenter = self.presenter
        for cid, view in views.items():
            presenting = cid == presenter
            if view.read_only == presenting:
                view.set_read_only(not presenting)
            view.controls.banner.content = (
                "**You are presenting**: everyone on this server sees your fiber."
                if presenting
                else "**Presenter mode**: you are watching the presenter's fiber; the controls "
                "follow the presenter and are read-only."
            )

    def disconnect(self, client: viser.ClientHandle) -> None:
        self.gate.remove_client(client.client_id)
        with self._lock:
            view = self.views.pop(client.client_id, None)
            if self.presenter == client.client_id:
                self.presenter = None
                built = [cid for cid, v in self.views.items() if v is not None]
                if self.presenter_key is None and built:
                    self.presenter = built[0]  # the longest connected
        if view is not None:
            self.session.remove_view(view)
        self._show_roles()

    def stop(self) -> None:
        self.session.stop()

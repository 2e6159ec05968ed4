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

import os
import threading
from pathlib import Path

import viser

from .exercise import prepare_in_background
from .export import EXPORT_DIR
from .presets import AppSettings
from .render import FPS, Scheduler
from .session import Session, View, initial_camera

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
    return (f"**This server is full.** It runs at most {max_sessions} fibers at once, one "
            "per open page, and all are in use, so you cannot start your own right now. "
            "You are **watching the first visitor's fiber** (the controls are read-only). "
            "Reload the page when someone closes theirs, or ask the teacher.")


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
    threads : bool
        One thread per session (the default) or, if False, one scheduler thread for all
        (``app.render.Scheduler``). Measured in docs/APP.md: on this shared 2-core machine
        threads delivered more frames per second at 10 and 30 visitors.
    """

    def __init__(self, server: viser.ViserServer, settings: AppSettings | None = None,
                 max_sessions: int | None = None, idle_seconds: float | None = IDLE_SECONDS,
                 export_dir: Path = EXPORT_DIR, history_frames: int | None = None,
                 threads: bool = True, frame_budget: float = FRAME_BUDGET) -> None:
        self.server = server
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
        self.sessions: dict[int, Session] = {}
        """Client id -> its session."""
        self.watchers: dict[int, tuple[Session, View, object]] = {}
        """Client id of a visitor beyond the cap -> (the session watched, view, scene)."""
        self.refused = 0
        self._lock = threading.Lock()
        self._closed = False
        half = 0.5 * (settings or AppSettings()).model_params().fiber.length
        server.initial_camera.position, server.initial_camera.look_at = initial_camera(half)
        server.on_client_connect(self.connect)
        server.on_client_disconnect(self.disconnect)
        prepare_in_background()  # the exercise's start states

    def connect(self, client: viser.ClientHandle) -> Session | None:
        """A new tab: its own session, or (beyond the cap) a read-only view of the oldest."""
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
        session = Session(lambda: [client], self.settings, self.export_dir,
                          self.history_frames)
        session.loop.idle_seconds = self.idle_seconds
        session.add_scene(client.scene, client.atomic)
        session.add_view(client.gui, client)
        session.look_along("reset", client)
        session.follow_viewport(client)
        session.loop.draw(force=True)
        session.start(self.scheduler)
        with self._lock:
            gone = self._closed or client.client_id not in self.sessions
            if gone:  # the tab closed (or the server stopped) meanwhile
                self.sessions.pop(client.client_id, None)
            else:
                self.sessions[client.client_id] = session
        if gone:
            session.stop()
            return None
        self._share_frames()
        return session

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
        if oldest is None:
            client.gui.add_markdown(full_message(self.max_sessions))
            return
        scene = oldest.add_scene(client.scene, client.atomic)
        view = oldest.add_view(client.gui, client, read_only=True)
        oldest.look_along("reset", client)
        view.controls.banner.content = full_message(self.max_sessions)
        with self._lock:
            self.watchers[client.client_id] = (oldest, view, scene)

    def disconnect(self, client: viser.ClientHandle) -> None:
        """A closed tab: stop its session and free it (or stop watching)."""
        with self._lock:
            session = self.sessions.pop(client.client_id, None)
            watching = self.watchers.pop(client.client_id, None)
            # the watchers of this session lose what they watch: they see a notice
            orphans = [(cid, w) for cid, w in self.watchers.items() if w[0] is session]
        if watching is not None:
            watched, view, scene = watching
            watched.remove_view(view)
            watched.remove_scene(scene)
        if session is not None:
            session.stop()
            self._share_frames()
        for _, (_, view, _) in orphans:
            view.controls.banner.content = ("**The fiber you watched has closed.** Reload "
                                            "the page to start your own.")

    def stop(self) -> None:
        """Stop every session (server shutdown)."""
        with self._lock:
            self._closed = True
            sessions = [s for s in self.sessions.values() if s is not None]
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
    """

    def __init__(self, server: viser.ViserServer, settings: AppSettings | None = None,
                 presenter_key: str | None = None, export_dir: Path = EXPORT_DIR,
                 history_frames: int | None = None) -> None:
        self.server = server
        self.presenter_key = presenter_key or None
        self.session = Session(lambda: list(server.get_clients().values()), settings,
                               export_dir, history_frames)
        half = 0.5 * (settings or AppSettings()).model_params().fiber.length
        server.initial_camera.position, server.initial_camera.look_at = initial_camera(half)
        self.session.add_scene(server.scene, server.atomic)
        self.views: dict[int, View] = {}
        self.presenter: int | None = None
        self._lock = threading.Lock()
        self.session.loop.draw(force=True)
        server.on_client_connect(self.connect)
        server.on_client_disconnect(self.disconnect)
        prepare_in_background()  # the exercise's start states

    def start(self) -> None:
        self.session.start()

    def connect(self, client: viser.ClientHandle) -> View:
        with self._lock:
            present = self.presenter_key is None and self.presenter is None
            if present:
                self.presenter = client.client_id
        view = self.session.add_view(client.gui, client, read_only=not present)
        self.session.look_along("reset", client)
        self.session.follow_viewport(client)
        with self._lock:
            self.views[client.client_id] = view
        if self.presenter_key is not None:
            key = client.gui.add_text("presenter key", "", hint="type the key from the "
                                      "command line to control the shared fiber")

            @key.on_update
            def _(_: object) -> None:
                if key.value == self.presenter_key:
                    self.make_presenter(client.client_id)
        self._show_roles()
        self.session.loop.draw(force=True)
        return view

    def make_presenter(self, client_id: int) -> None:
        with self._lock:
            if client_id not in self.views:
                return
            self.presenter = client_id
        self._show_roles()

    def _show_roles(self) -> None:
        with self._lock:
            views = dict(self.views)
            presenter = self.presenter
        for cid, view in views.items():
            presenting = cid == presenter
            if view.read_only == presenting:
                view.set_read_only(not presenting)
            view.controls.banner.content = (
                "**You are presenting**: everyone on this server sees your fiber."
                if presenting else
                "**Presenter mode**: you are watching the presenter's fiber; the controls "
                "follow the presenter and are read-only.")

    def disconnect(self, client: viser.ClientHandle) -> None:
        with self._lock:
            view = self.views.pop(client.client_id, None)
            if self.presenter == client.client_id:
                self.presenter = None
                if self.presenter_key is None and self.views:
                    self.presenter = next(iter(self.views))  # the longest connected
        if view is not None:
            self.session.remove_view(view)
        self._show_roles()

    def stop(self) -> None:
        self.session.stop()

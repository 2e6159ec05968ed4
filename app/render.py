"""The frame loop of one session: simulated time against a render deadline.

Each frame (``FrameLoop.tick``): apply the queued commands, advance the simulation by
``speed x BASE_RATE x (wall time of the last frame)`` with at most
``SIM_SHARE_OF_FRAME`` of the frame period (the rest of the debt is dropped, mjviser
style), then draw the frame in one atomic block. The achieved rate over the last
``RTF_WINDOW`` frames is the real-time factor; below ``KEEP_UP_RATIO`` of the requested
speed the "can't keep up" flag is raised.

``run_forever`` is the body of a session's thread; ``tick`` is also called by hand in
the tests (deterministic simulated time per frame).
"""

from __future__ import annotations

import math
import threading
import time
import traceback
import weakref
from abc import ABC, abstractmethod
from collections import deque
from typing import Any

import numpy as np

from .panels import projection_svg
from .presets import BASE_RATE
from .readouts import orbit_plots, readout_content, wall_plot
from .scene import FiberScene
from .sim import Simulation

FPS = 30.0
"""Target display rate (frames per second)."""
SIM_SHARE_OF_FRAME = 0.6
"""Fraction of a frame's wall time the simulation may use before it yields to drawing."""
KEEP_UP_RATIO = 0.9
"""Flag "can't keep up" when the achieved rate is below this fraction of the requested."""
RTF_WINDOW = 30
"""Frames averaged for the real-time factor (1 s at 30 Hz)."""
READOUT_EVERY = 6
"""Readout numbers are rebuilt every 6th frame (5 Hz); messages at once."""
PROJECTION_EVERY = 2
"""The 2-D projections are redrawn every 2nd frame (15 Hz): a third of a frame's cost."""
SCHEDULER_CPU_SHARE = 0.6
"""Share of one core the scheduler's thread may keep busy: the rest of the interpreter
(viser's event loop encoding and sending every visitor's messages, the callbacks) needs
the GIL too. Over it, every session's frame rate drops alike."""


FIRST_FRAMES_COUNT = 30
"""Frames (about a second) after which a panel's deferred parts are sent (the Help text;
counted from the panel's first frame) and, once a session has sent as many, the process's
warm-ups may start (``FIRST_FRAMES``)."""
FIRST_FRAMES = threading.Event()
"""Set once any session of this process has sent ``FIRST_FRAMES_COUNT`` frames: the
background warm-ups (exercise states, the interactions' kernels) wait for it so that they
do not compete with the first visitor's first frames (issue 23, item 11)."""


class BackgroundLoop(ABC):
    """A loop that runs in its own daemon thread until ``stop``: subclasses give
    ``run_forever``, which returns once ``self._stop`` is set."""

    thread_name = "fibersim-loop"

    def __init__(self) -> None:
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self, name: str | None = None) -> None:
        """Start ``run_forever`` in its own thread (no-op if it runs)."""
        if self._thread is not None:
            return
        self._stop.clear()
        self._thread = threading.Thread(
            target=self.run_forever, name=name or self.thread_name, daemon=True
        )
        self._thread.start()

    def stop(self, timeout: float = 10.0) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)
            self._thread = None

    @abstractmethod
    def run_forever(self) -> None:
        """The loop body; return when ``self._stop`` is set."""


class FrameLoop(BackgroundLoop):
    """Advance one simulation and draw it on every scene and view of its session.

    Parameters
    ----------
    sim : Simulation
    session : object
        ``session.draw_targets()`` returns ``(scenes, views)``: the ``(FiberScene,
        atomic)`` pairs to draw the fiber into (``atomic`` is ``server.atomic`` or
        ``client.atomic``: one frame goes out as one message) and the views (each with
        ``controls``, ``readouts``, ``read_only`` and a ``shown`` dict for its state).
    """

    thread_name = "fibersim-sim"

    def __init__(self, sim: Simulation, session: Any) -> None:
        self.sim = sim
        self.session = session
        self.frames_sent = 0
        self.nonfinite_blocked = 0
        self.real_time_factor = 0.0
        self.keeping_up = True
        self.sim_cpu_seconds = 0.0
        self.loop_errors = 0
        self.last_loop_error = ""
        self._window: deque[tuple[float, float, float, bool]] = deque(maxlen=RTF_WINDOW)
        self._scene_version: weakref.WeakKeyDictionary[FiberScene, tuple[int, int]] = (
            weakref.WeakKeyDictionary()
        )
        self._shown_status: tuple = ()
        self._readout = ""
        self._plots: tuple[Any, ...] = ("", "")  # rock, period SVG and the snapshot strip
        self._wall = ""
        self._plots_at = -1
        self._frame_counter = 0
        self.fps = FPS
        """Frames per second of the own thread (``VisitorSessions`` shares a budget)."""
        self.idle_seconds: float | None = None
        """Pause when no command arrived for this long (None: never)."""
        BackgroundLoop.__init__(self)
        self.scheduler: Scheduler | None = None
        self.last_tick: float | None = None

    @property
    def running(self) -> bool:
        """Stepped by its own thread or by a scheduler."""
        return (self._thread is not None and self._thread.is_alive()) or (
            self.scheduler is not None and self.scheduler.has(self)
        )

    # Thread: start/stop from BackgroundLoop ----------------------------------------
    def run_forever(self) -> None:
        last = time.perf_counter()
        while not self._stop.is_set():
            period = 1.0 / self.fps  # may be lowered while it runs (many visitors)
            start = time.perf_counter()
            # the wall time of the last frame (capped: after a stall, do not try to catch up)
            wall_dt = min(start - last, 2.0 * period)
            last = start
            self.guarded_tick(wall_dt, SIM_SHARE_OF_FRAME * period)
            sleep = period - (time.perf_counter() - start)
            if sleep > 0:
                self._stop.wait(sleep)

    def guarded_tick(self, wall_dt: float, max_wall: float | None) -> None:
        """``tick``, with any unexpected exception shown, counted and the run paused."""
        cpu0 = time.thread_time()
        try:
            self.tick(wall_dt, max_wall)
        except Exception as exc:  # keep serving; show it, pause, count it (tests: 0)
            self.loop_errors += 1
            self.last_loop_error = traceback.format_exc()
            self.sim.playing = False
            self.sim.error = f"internal error: {exc!r}"
        self.sim_cpu_seconds += time.thread_time() - cpu0

    # One frame ---------------------------------------------------------------------
    def tick(self, wall_dt: float, max_wall: float | None) -> None:
        """One display frame: apply commands, advance, draw."""
        sim = self.sim
        sim.drain()
        if (
            self.idle_seconds is not None
            and sim.playing
            and time.monotonic() - sim.last_command > self.idle_seconds
        ):
            sim.playing = False  # an idle tab costs nothing
            sim.notice = (
                f"paused: nobody used this page for {self.idle_seconds / 60:g} "
                "minutes (press Play to go on)"
            )
        report = sim.advance(wall_dt, max_wall)
        if sim.playing and sim.error is None and report.requested > 0:
            self._window.append((wall_dt, report.requested, report.achieved, report.reached))
        elif not sim.playing:
            self._window.clear()
        if self._window:
            wall = sum(w for w, _, _, _ in self._window)
            achieved = sum(a for _, _, a, _ in self._window)
            requested = sum(r for _, r, _, _ in self._window)
            rate = getattr(sim, "base_rate", BASE_RATE)
            self.real_time_factor = achieved / wall / rate if wall > 0 else 0.0
            self.keeping_up = achieved >= KEEP_UP_RATIO * requested
        else:
            self.real_time_factor, self.keeping_up = 0.0, True
        self.draw()

    def draw(self, force: bool = False) -> None:
        """Send what changed to every scene and view."""
        sim = self.sim
        self._frame_counter += 1
        scenes, views = self.session.draw_targets()
        resync = sim.resync_controls
        sim.resync_controls = False
        for view in views:
            shown = view.shown
            if resync or (view.read_only and shown.get("settings") != sim.settings_version):
                # a rejected change: every view shows what runs; watchers follow always
                view.controls.show_settings(sim.settings)
            if shown.get("settings") != sim.settings_version:
                view.controls.show_preset(sim.settings)  # its name, or "custom"
                view.controls.show_pace(sim.settings.extension)
            shown["settings"] = sim.settings_version
            if shown.get("hidden") != sim.hidden:  # an exercise case hides the values
                shown["hidden"] = sim.hidden
                view.controls.set_exercise_mode(sim.hidden)
            if shown.get("playing") != sim.playing:
                shown["playing"] = sim.playing
                view.controls.show_playing(sim.playing)
        frame = None
        for scene, atomic in scenes:
            key = (sim.version, sim.settings_version)
            if not force and self._scene_version.get(scene) == key:
                continue
            frame = frame or sim.frame()
            if not (np.all(np.isfinite(frame.positions)) and np.all(np.isfinite(frame.r_cm))):
                # the Stepper's guards make this unreachable; never stream it anyway
                self.nonfinite_blocked += 1
                return
            if sim.settings.beads != scene.n_beads:
                refit = scene.n_beads > 0
                scene.build(sim.settings, frame.positions, frame.r_cm)
                if refit:  # a longer or shorter fiber: frame it again
                    self.session.refit()
            with atomic():
                colors = scene.update_fiber(frame.positions, frame.r_cm, frame.bead_bend)
                scene.update_wall(sim.settings, frame.r_cm)
                scene.update_flow(sim.settings, frame.r_cm)
                c_show = sim.apparent_orbit_constant()  # NaN before the first crossing
                if math.isnan(c_show):
                    c_show = sim.settings.orbit_constant
                scene.update_orientation(frame.end_to_end, sim.rigid_ratio, c_show)
            self._scene_version[scene] = key
            self.frames_sent += 1
        if self.frames_sent >= FIRST_FRAMES_COUNT:
            FIRST_FRAMES.set()
        for view in views:  # the parts nobody needs in a panel's first second (or paused)
            born = view.shown.setdefault("born", self._frame_counter)
            if not view.shown.get("deferred") and self._frame_counter - born >= FIRST_FRAMES_COUNT:
                view.shown["deferred"] = True
                view.controls.fill_deferred()
        # paused (a Step, a key): every new frame updates everything, the numbers and
        # the projections with the 3-D view; playing, they go at 15 and 5 Hz
        each = force or (frame is not None and not sim.playing)
        if frame is not None and (each or self.frames_sent % PROJECTION_EVERY == 0):
            panels = [v.readouts for v in views if v.readouts.show_projection_panels]
            if panels:
                svg = projection_svg(frame.positions, colors, scenes[0][0].half_length + 1.0)
                for panel in panels:
                    panel.show_projections(svg)
        status = (sim.error, sim.notice, sim.playing, self.keeping_up, sim.settings_version)
        if (
            each
            or status != self._shown_status
            or self._frame_counter % READOUT_EVERY == 0
            and frame is not None
        ):
            self._shown_status = status  # messages at once, numbers at 5 Hz
            self._readout = readout_content(sim, self.real_time_factor, self.keeping_up)
            self._wall = wall_plot(sim)
            if sim.crossing_count != self._plots_at:
                self._plots_at = sim.crossing_count
                self._plots = orbit_plots(sim)
        for view in views:  # unchanged contents are not sent again (viser compares)
            view.readouts.show(self._readout)
            view.readouts.show_wall(self._wall)
            view.readouts.show_plots(*self._plots)


class Scheduler(BackgroundLoop):
    """One thread that steps and draws many sessions in turn, fairly.

    Every round ticks each frame loop once (the wall time since its last tick, capped at
    two periods, is its simulated-time budget). The period adapts to the load: at least
    ``1/fps``, and long enough that the round uses at most ``cpu_share`` of the period, so
    with many sessions every one of them gets the same, lower frame rate while simulated
    time keeps up (each sim may use ``SIM_SHARE_OF_FRAME`` of its fair share of a round).
    Measured against one thread per session in docs/APP.md.
    """

    thread_name = "fibersim-scheduler"

    def __init__(self, fps: float = FPS, cpu_share: float = SCHEDULER_CPU_SHARE) -> None:
        if not 0 < cpu_share <= 1:
            raise ValueError(f"cpu_share must be in (0, 1], got {cpu_share}")
        self.min_period = 1.0 / fps
        self.cpu_share = cpu_share
        self.period = self.min_period
        self.rounds = 0
        self._loops: list[FrameLoop] = []
        self._lock = threading.Lock()
        self._tick_lock = threading.Lock()
        BackgroundLoop.__init__(self)

    def add(self, loop: FrameLoop) -> None:
        with self._lock:
            loop.scheduler = self
            loop.last_tick = None
            self._loops.append(loop)

    def remove(self, loop: FrameLoop) -> None:
        """Stop ticking ``loop``; returns after any tick of it in progress."""
        with self._tick_lock, self._lock:
            self._loops = [x for x in self._loops if x is not loop]

    def has(self, loop: FrameLoop) -> bool:
        with self._lock:
            return any(x is loop for x in self._loops)

    def __len__(self) -> int:
        with self._lock:
            return len(self._loops)

    def run_forever(self) -> None:
        while not self._stop.is_set():
            start = time.perf_counter()
            self.run_round()
            elapsed = time.perf_counter() - start
            self.period = max(self.min_period, elapsed / self.cpu_share)
            self._stop.wait(max(0.0, self.period - elapsed))

    def run_round(self) -> None:
        with self._lock:
            loops = list(self._loops)
        if not loops:
            return
        # each session's simulation may use its fair share of the round's busy time
        max_wall = SIM_SHARE_OF_FRAME * self.period / len(loops)
        for loop in loops:
            with self._tick_lock:
                if not any(x is loop for x in self._loops):
                    continue  # removed meanwhile
                now = time.perf_counter()
                wall_dt = (
                    self.period
                    if loop.last_tick is None
                    else min(now - loop.last_tick, 2.0 * self.period)
                )
                loop.last_tick = now
                loop.guarded_tick(wall_dt, max_wall)
        self.rounds += 1

"""One session: a simulation, its frame loop and exports, and the views that show it.

A *view* is what one panel shows: a ``Controls`` GUI and a ``ReadoutPanel`` on a viser
``GuiApi`` (the server's, seen by every browser, or one client's ``client.gui``), and,
if it has a scene of its own, a ``FiberScene`` on a ``SceneApi``. A session draws into
its scenes and its views; a per-visitor session has one view on one browser's
``client.gui``/``client.scene``; a presenter session draws one fiber into the
server's scene and has a view per browser, the presenter's active and every other one
read-only.

Threads: viser's callback pool runs the widget callbacks (they only queue commands);
the session's frame loop (``app.render.FrameLoop``) is the only code that steps the
simulation and draws; exports run in the callback pool on a copy of the saved frames.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from contextlib import AbstractContextManager as ContextManager
from pathlib import Path
from typing import Any

import numpy as np
import viser

from .camera import apply_pose, client_lens, view_pose
from .controls import Controls
from .exercise import Exercise
from .export import EXPORT_DIR, Exporter
from .presets import AppSettings
from .readouts import ReadoutPanel
from .render import FrameLoop, Scheduler
from .scene import FiberScene
from .sim import Simulation

ASPECT_REFIT = 0.1
"""Re-frame when the 3-D view's aspect changed by more than 10 %."""


def initial_camera(half_length: float) -> tuple[np.ndarray, np.ndarray]:
    """Position and look-at point (3,) of the start view (``app.camera``, ``reset``)."""
    position, look_at, _ = view_pose("reset", half_length)
    return position, look_at


def prepare_scene(scene: viser.SceneApi, decorated: bool = True) -> FiberScene:
    scene.configure_environment_map(None)  # the default map stalls software GL
    scene.set_up_direction("+y")
    return FiberScene(scene, decorated)


class View:
    """What one panel shows of a session: controls and readouts (and maybe a scene).

    Parameters
    ----------
    session : Session
    gui : viser.GuiApi
    client : viser.ClientHandle or None
        The browser of this panel (None: the server's panel, every browser).
    read_only : bool
        A watcher's view: the controls show the session's values but do not act.
    """

    def __init__(
        self,
        session: Session,
        gui: viser.GuiApi,
        client: viser.ClientHandle | None,
        read_only: bool = False,
    ) -> None:
        self.session = session
        self.client = client
        self.read_only = read_only
        self.shown: dict[str, Any] = {}
        self.readouts = ReadoutPanel()
        self.controls = Controls(
            gui,
            session.sim,
            self,
            self.readouts,
            self._export,
            str(session.exports.export_dir),
            read_only=read_only,
        )
        with self.controls.exercise_tab:
            self.exercise = Exercise(gui, session.sim, self.controls)
        self.set_read_only(read_only)

    def set_read_only(self, read_only: bool) -> None:
        self.read_only = read_only
        self.controls.set_read_only(read_only)
        for handle in self.exercise.inputs():
            handle.disabled = read_only
        for handle in self._export_buttons():
            handle.disabled = read_only
        self.shown.clear()  # show the session's state again

    def _export_buttons(self) -> list[Any]:
        return [
            b
            for b in (
                getattr(self.controls, name, None)
                for name in ("export_h5", "export_csv", "export_png", "export_html", "export_glb")
            )
            if b is not None
        ]

    def _export(self, kind: str, client: viser.ClientHandle | None) -> Any:
        """An export button: only the controlling visitor exports (a watcher's click,
        which a hand-made message can send though the button is disabled, is refused)."""
        if self.read_only:
            self.controls.export_status.content = (
                "export refused: watchers cannot export; the presenter (or the owner of "
                "this fiber) can"
            )
            return None
        return self.session.exports.export(kind, client if client is not None else self.client)

    # View folder -------------------------------------------------------------------
    def look_along(self, axis: str, client: viser.ClientHandle | None) -> None:
        self.session.look_along(axis, client or self.client)

    def set_sphere(self, visible: bool) -> None:
        self.session.set_sphere(visible)

    def set_projections(self, visible: bool) -> None:
        self.readouts.set_projections_visible(visible)


class Session:
    """A simulation with its frame loop, exports, scenes and views.

    Parameters
    ----------
    clients : Callable[[], list[viser.ClientHandle]]
        The browsers showing this session (camera buttons, screenshots).
    settings : AppSettings or None
        Initial settings (default: the rigid Jeffery orbit).
    export_dir : Path
        Folder the exports are written to (atomically).
    history_frames : int or None
        Saved frames kept for export (None: ``app.sim.HISTORY_FRAMES``).
    """

    def __init__(
        self,
        clients: Callable[[], list[viser.ClientHandle]],
        settings: AppSettings | None = None,
        export_dir: Path = EXPORT_DIR,
        history_frames: int | None = None,
    ) -> None:
        kwargs = {} if history_frames is None else {"history_frames": history_frames}
        self.sim = Simulation(settings, **kwargs)
        self.clients = clients
        self.exports = Exporter(self.sim, export_dir, clients, self._status_lines)
        self._lock = threading.Lock()
        self._scenes: list[tuple[FiberScene, Callable[[], ContextManager[None]]]] = []
        self._views: list[View] = []
        self._view_axis: dict[int, str] = {}
        self._fit_aspect: dict[int, float] = {}
        self._posed: dict[int, np.ndarray] = {}
        """Client id -> the camera position ``look_along`` set last."""
        self.loop = FrameLoop(self.sim, self)

    # Scenes and views --------------------------------------------------------------
    def add_scene(
        self,
        scene: viser.SceneApi,
        atomic: Callable[[], ContextManager[None]],
        decorated: bool = True,
    ) -> FiberScene:
        """Draw the fiber into ``scene`` too; its axes, orientation sphere and flow arrows
        with it, or (``decorated=False``) when ``decorate`` is called."""
        fiber_scene = prepare_scene(scene, decorated)
        frame = self.sim.frame()
        fiber_scene.build(self.sim.settings, frame.positions, frame.r_cm)
        with self._lock:
            self._scenes.append((fiber_scene, atomic))
        return fiber_scene

    def decorate(self, fiber_scene: FiberScene) -> None:
        """Add the axes, orientation sphere and flow arrows to a scene added without."""
        fiber_scene.decorate(self.sim.settings, self.sim.frame().r_cm)

    def remove_scene(self, fiber_scene: FiberScene) -> None:
        with self._lock:
            self._scenes = [(s, a) for s, a in self._scenes if s is not fiber_scene]

    def add_view(
        self, gui: viser.GuiApi, client: viser.ClientHandle | None = None, read_only: bool = False
    ) -> View:
        view = View(self, gui, client, read_only)
        with self._lock:
            self._views.append(view)
        return view

    def remove_view(self, view: View) -> None:
        with self._lock:
            self._views = [v for v in self._views if v is not view]

    def _status_lines(self, client: viser.ClientHandle | None) -> list[Any]:
        return [
            v.controls.export_status
            for v in self.views
            if client is None or v.client is None or v.client is client
        ]

    def draw_targets(
        self,
    ) -> tuple[list[tuple[FiberScene, Callable[[], ContextManager[None]]]], list[View]]:
        with self._lock:
            return list(self._scenes), list(self._views)

    @property
    def views(self) -> list[View]:
        with self._lock:
            return list(self._views)

    @property
    def scene(self) -> FiberScene:
        """The first scene the fiber is drawn into."""
        return self._scenes[0][0]

    @property
    def controls(self) -> Controls:
        """The first view's controls."""
        return self._views[0].controls

    @property
    def exercise(self) -> Exercise:
        """The first view's exercise."""
        return self._views[0].exercise

    @property
    def readouts(self) -> ReadoutPanel:
        """The first view's readouts."""
        return self._views[0].readouts

    # Running -----------------------------------------------------------------------
    def start(self, scheduler: Scheduler | None = None) -> None:
        """Run the frame loop: in a thread of its own, or on ``scheduler``."""
        if scheduler is not None:
            scheduler.add(self.loop)
        else:
            self.loop.start()

    def stop(self, timeout: float = 10.0) -> None:
        """Stop the frame loop and wait for running exports to finish."""
        if self.loop.scheduler is not None:
            self.loop.scheduler.remove(self.loop)
        self.loop.stop(timeout)
        self.exports.close(timeout)

    def tick(self, wall_dt: float, max_wall: float | None) -> None:
        """One display frame by hand (tests, benchmarks)."""
        self.loop.tick(wall_dt, max_wall)

    # Camera and scene options ------------------------------------------------------
    def look_along(self, axis: str, client: viser.ClientHandle | None) -> None:
        """Point ``client``'s camera (None: every client's) along ``axis`` (``X``, ``Y``,
        ``Z``, or ``reset``), framing the whole scene; remembered for ``refit``."""
        scenes = [s for s, _ in self.draw_targets()[0]]
        # only the posed client's scenes (a watcher's reset must not move the owner's
        # sphere); presenter mode draws one shared scene for all, which is then the one
        mine = [s for s in scenes if client is None or s.scene is client.scene] or scenes
        for scene in mine:
            # along X the sphere past the fiber's end would sit in front of it: beside it
            scene.place_sphere(axis == "X")
        for c in [client] if client is not None else self.clients():
            fov, aspect = client_lens(c)
            self._fit_aspect[c.client_id] = aspect
            pose = view_pose(axis, self.scene.half_length, fov, aspect)
            self._posed[c.client_id] = pose[0]
            apply_pose(c, *pose)
            self._view_axis[c.client_id] = axis  # after the pose: "axis shown" means shown

    def when_posed(self, client: viser.ClientHandle, callback: Callable[[], None]) -> None:
        """Call ``callback`` once, when ``client``'s browser reports the camera position
        ``look_along`` set last: it has applied the messages sent before it (a browser
        reports its camera after drawing a window of messages that moved it)."""
        once = threading.Lock()  # viser runs camera callbacks on a thread pool

        def check(camera: viser.CameraHandle) -> None:
            target = self._posed.get(client.client_id)
            if target is None or not np.allclose(camera.position, target, rtol=1e-4, atol=1e-4):
                return
            if once.acquire(blocking=False):  # never released: the first report only
                callback()

        client.camera.on_update(check)

    def follow_viewport(self, client: viser.ClientHandle) -> None:
        """Frame the view again when the browser's 3-D view changed shape (the panel
        docked, the window resized, a tablet turned); the user's own orbiting changes
        no shape and is left alone."""
        client.camera.on_update(lambda camera: self._viewport_changed(camera.client))

    def _viewport_changed(self, client: viser.ClientHandle) -> None:
        fitted = self._fit_aspect.get(client.client_id)
        _, aspect = client_lens(client)
        if fitted is not None and abs(aspect / fitted - 1.0) > ASPECT_REFIT:
            self.look_along(self._view_axis.get(client.client_id, "reset"), client)

    def refit(self) -> None:
        """Frame the scene again in every client's current view (the fiber's length
        changed)."""
        for c in self.clients():
            self.look_along(self._view_axis.get(c.client_id, "reset"), c)

    def set_sphere(self, visible: bool) -> None:
        for scene, _ in self.draw_targets()[0]:
            scene.set_sphere_visible(bool(visible))

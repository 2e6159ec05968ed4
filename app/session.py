"""One session: a simulation with its scene, controls, readouts, exports and frame loop.

A session is built on a pair of viser handles, ``gui`` and ``scene``: the server's
(every browser sees and drives the same session) or one client's ``client.gui`` and
``client.scene`` (a session of its own for each browser tab).

Threads: viser's callback pool runs the widget callbacks (they only queue commands);
the session's frame loop (``app.render.FrameLoop``) is the only code that steps the
simulation and draws; exports run in the callback pool on a copy of the saved frames.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import AbstractContextManager as ContextManager
from pathlib import Path

import numpy as np
import viser

from .controls import Controls
from .export import EXPORT_DIR, Exporter
from .presets import AppSettings
from .readouts import ReadoutPanel
from .render import FrameLoop
from .scene import FiberScene
from .sim import Simulation

CAMERA_POSITION = (6.0, 8.0, 36.0)
CAMERA_LOOK_AT = (2.0, 0.0, 0.0)


class Session:
    """Everything one viewer (or one shared panel) sees and drives.

    Parameters
    ----------
    gui : viser.GuiApi
    scene : viser.SceneApi
    clients : Callable[[], list[viser.ClientHandle]]
        The browsers showing this session (camera buttons, screenshots).
    atomic : Callable[[], ContextManager] or None
        ``server.atomic`` / ``client.atomic``: a frame goes out as one message.
    settings : AppSettings or None
        Initial settings (default: the rigid Jeffery orbit).
    export_dir : Path
        Folder the exports are written to (atomically).
    history_frames : int or None
        Saved frames kept for export (None: ``app.sim.HISTORY_FRAMES``).
    """

    def __init__(self, gui: viser.GuiApi, scene: viser.SceneApi,
                 clients: Callable[[], list[viser.ClientHandle]],
                 atomic: Callable[[], ContextManager[None]] | None = None,
                 settings: AppSettings | None = None, export_dir: Path = EXPORT_DIR,
                 history_frames: int | None = None) -> None:
        kwargs = {} if history_frames is None else {"history_frames": history_frames}
        self.sim = Simulation(settings, **kwargs)
        self.clients = clients
        self.exports = Exporter(self.sim, export_dir, clients)
        scene.configure_environment_map(None)  # the default map stalls software GL
        scene.set_up_direction("+y")
        self.scene = FiberScene(scene)
        self.readouts = ReadoutPanel(self.sim)
        self.controls = Controls(gui, self.sim, self, self.readouts, self.exports.export,
                                 str(self.exports.export_dir))
        self.exports.status = self.controls.export_status
        self.loop = FrameLoop(self.sim, self.scene, self.readouts, self.controls, atomic)
        frame = self.sim.frame()
        self.scene.build(self.sim.settings, frame.positions, frame.r_cm)
        self.loop.draw(force=True)

    # Running -----------------------------------------------------------------------
    def start(self) -> None:
        """Start the session's frame loop thread."""
        self.loop.start()

    def stop(self, timeout: float = 10.0) -> None:
        """Stop the frame loop and wait for running exports to finish."""
        self.loop.stop(timeout)
        self.exports.close(timeout)

    def tick(self, wall_dt: float, max_wall: float | None) -> None:
        """One display frame by hand (tests, benchmarks)."""
        self.loop.tick(wall_dt, max_wall)

    # View folder -------------------------------------------------------------------
    def look_along(self, axis: str, client: viser.ClientHandle | None) -> None:
        distance = 4.0 * self.scene.half_length + 10.0
        direction = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}[axis]
        up = (0.0, 0.0, -1.0) if axis == "Y" else (0.0, 1.0, 0.0)
        for c in [client] if client is not None else self.clients():
            with c.atomic():
                c.camera.up_direction = up
                c.camera.look_at = (0.0, 0.0, 0.0)
                c.camera.position = tuple(distance * np.array(direction))

    def set_sphere(self, visible: bool) -> None:
        self.scene.set_sphere_visible(bool(visible))

    def set_projections(self, visible: bool) -> None:
        self.readouts.set_projections_visible(visible)

"""Standalone HTML recordings (viser's scene serializer) that play without Python.

A private viser server on a free local port holds the same scene as the app
(``FiberScene``); each saved frame is drawn into it and a sleep is inserted, then
``as_html()`` gives one self-contained page with a playback bar. The live
server is not involved, so a recording never disturbs connected browsers.
"""

from __future__ import annotations

import contextlib
import html
import io
import threading
from collections.abc import Iterator

import numpy as np
import viser

from fibersim.model.elastic import bend_angles
from fibersim.model.fiber import FiberModel

from .camera import view_pose
from .presets import AppSettings
from .scene import FiberScene

_QUIET = threading.Lock()


@contextlib.contextmanager
def _silenced():
    """``sys.stdout`` and ``sys.stderr`` swallowed (one holder at a time)."""
    with (
        _QUIET,
        contextlib.redirect_stdout(io.StringIO()),
        contextlib.redirect_stderr(io.StringIO()),
    ):
        yield


@contextlib.contextmanager
def quiet_server() -> Iterator[viser.ViserServer]:
    """A private viser server that prints nothing.

    viser 1.1.1 prints its banner when a server starts and "(viser) Server stopped" when
    it stops, whatever ``verbose`` says; a teacher reads those in the app's terminal as
    the app restarting. The streams are swallowed only while the server starts and while
    it stops (``stop`` joins viser's thread, which prints), not while the recording is
    drawn."""
    with _silenced():
        server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        yield server
    finally:
        with _silenced():
            server.stop()


def record_html(
    settings: AppSettings,
    times: np.ndarray,
    states: list[np.ndarray],
    wall_seconds_per_time: float,
    title: str = "",
    details: tuple[str, ...] = (),
    camera: tuple | None = None,
) -> str:
    """HTML page replaying ``states`` (fibersim state vectors at ``times``).

    Parameters
    ----------
    settings : AppSettings
        Parameters of the fiber (for the model, the wall and the flow arrows).
    times : (T,) simulation times of the frames.
    states : T state vectors.
    wall_seconds_per_time : float
        Playback seconds per unit of simulated time.
    title : str
        The page's title, also shown over the scene with ``details`` (lines: the
        parameters, the class of motion).
    camera : (position, look_at, up) or None
        The view the page opens with (the visitor's camera); None: the start view.
    """
    if len(states) < 2:
        raise ValueError(f"a recording needs at least 2 frames, got {len(states)}")
    model = FiberModel(settings.model_params())
    with quiet_server() as server:
        server.scene.configure_environment_map(None)
        server.scene.set_up_direction("+y")
        if camera is None:
            camera = view_pose("reset", 0.5 * settings.model_params().fiber.length)
        position, look_at, up = ((float(c[0]), float(c[1]), float(c[2])) for c in camera)
        server.initial_camera.position = position
        server.initial_camera.look_at = look_at
        server.initial_camera.up = up
        scene = FiberScene(server.scene)
        confs = [model.configuration(y) for y in states]
        scene.build(settings, confs[0].positions, confs[0].r_cm)
        serializer = server.get_scene_serializer()
        for k, conf in enumerate(confs):
            joints = bend_angles(conf.axes)[0]
            per_bead = np.zeros(conf.positions.shape[0])
            per_bead[:-1] += joints
            per_bead[1:] += joints
            per_bead[1:-1] *= 0.5
            scene.update_fiber(conf.positions, conf.r_cm, per_bead)
            scene.update_wall(settings, conf.r_cm)
            d = conf.positions[-1] - conf.positions[0]
            scene.update_orientation(d / np.linalg.norm(d), np.nan, np.nan)
            if k + 1 < len(confs):
                serializer.insert_sleep(float(times[k + 1] - times[k]) * wall_seconds_per_time)
        return titled(serializer.as_html(), title, details)


def titled(page: str, title: str, details: tuple[str, ...] = ()) -> str:
    """``page`` with ``<title>`` set and a caption (title and detail lines) over the scene."""
    if not title:
        return page
    esc = html.escape
    if "<title>" in page:
        start, end = page.index("<title>"), page.index("</title>") + len("</title>")
        page = page[:start] + f"<title>{esc(title)}</title>" + page[end:]
    caption = (
        '<div id="fibersim-caption" style="position:fixed;top:8px;left:8px;z-index:10000;'
        "background:rgba(255,255,255,0.92);padding:6px 10px;border-radius:6px;"
        'font:13px sans-serif;max-width:60vw;pointer-events:none">'
        f"<b>{esc(title)}</b>" + "".join(f"<br>{esc(line)}" for line in details) + "</div>"
    )
    body = page.index("<body")
    body_end = page.index(">", body) + 1
    return page[:body_end] + caption + page[body_end:]

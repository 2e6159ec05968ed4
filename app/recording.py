"""Standalone HTML recordings (viser's scene serializer) that play without Python.

A private viser server on a free local port holds the same scene as the app
(``FiberScene``); each saved frame is drawn into it and a sleep is inserted, then
``as_html()`` gives one self-contained page with a playback bar. The live
server is not involved, so a recording never disturbs connected browsers.
"""

from __future__ import annotations

import numpy as np
import viser

from fibersim.model.elastic import bend_angles
from fibersim.model.fiber import FiberModel

from .presets import AppSettings
from .scene import FiberScene


def record_html(settings: AppSettings, times: np.ndarray, states: list[np.ndarray],
                wall_seconds_per_time: float) -> str:
    """HTML page replaying ``states`` (fibersim state vectors at ``times``).

    Parameters
    ----------
    settings : AppSettings
        Parameters of the fiber (for the model, the wall and the flow arrows).
    times : (T,) simulation times of the frames.
    states : T state vectors.
    wall_seconds_per_time : float
        Playback seconds per unit of simulated time.
    """
    if len(states) < 2:
        raise ValueError(f"a recording needs at least 2 frames, got {len(states)}")
    model = FiberModel(settings.model_params())
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        server.scene.configure_environment_map(None)
        server.scene.set_up_direction("+y")
        server.initial_camera.position = (6.0, 8.0, 30.0)
        server.initial_camera.look_at = (2.0, 0.0, 0.0)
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
        return serializer.as_html()
    finally:
        server.stop()

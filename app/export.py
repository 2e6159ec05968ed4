"""Exports: trajectory (H5MD, CSV), screenshot (PNG) and a standalone HTML recording.

Every file is written to a temporary name in the target folder and renamed into
place (``os.replace`` is atomic), so an interrupted export (Ctrl-C, a crash)
leaves either the previous file or none, never half a file.

The exports read a copy of the saved frames (``Simulation.snapshot_history``),
taken under the simulation's lock; they never touch the running Stepper.
"""

from __future__ import annotations

import io
import json
import os

import numpy as np

from fibersim.io.atomic import write_bytes
from fibersim.io.h5md import write_trajectory
from fibersim.model.fiber import FiberModel

from .sim import Simulation, build_result

RECORDING_PERIODS = 2.0
"""Rigid periods of the most recent motion in an HTML recording."""
RECORDING_MAX_FRAMES = 150
"""Frames in an HTML recording (about 1.4 MB; viser's player interpolates nothing)."""
RECORDING_SECONDS_PER_PERIOD = 6.0
"""Playback speed of a recording: one rigid period in 6 s."""


def write_h5md(path: str | os.PathLike, sim: Simulation) -> None:
    """The saved frames since the last restart in fibersim's H5MD layout (docs/H5MD.md).

    ``/parameters`` holds the settings at export time; live changes made during the
    run are listed in the attribute ``app.parameter_changes`` (JSON list of
    ``[time, {setting: value}]``).
    """
    settings, frames, crossings, changes, counters = sim.snapshot_history()
    result = build_result(settings, frames, crossings, counters, sim.stepper.method)
    extra = {"app.parameter_changes": json.dumps(changes, default=float),
             "app.source": "fibersim-app live session"}
    write_trajectory(path, result, extra)


def csv_text(sim: Simulation) -> str:
    """One row per saved frame and bead: ``time,strain,bead,x,y,z`` (lab frame)."""
    settings, frames, _, _, _ = sim.snapshot_history()
    model = FiberModel(settings.model_params())
    out = io.StringIO()
    out.write("time,strain,bead,x,y,z\n")
    for t, strain, _, y in frames:
        pos = model.configuration(y).positions
        for i, (x, yy, z) in enumerate(pos):
            out.write(f"{t:.6g},{strain:.6g},{i},{x:.6g},{yy:.6g},{z:.6g}\n")
    return out.getvalue()


def write_csv(path: str | os.PathLike, sim: Simulation) -> None:
    write_bytes(path, csv_text(sim).encode("utf-8"))


def write_screenshot(path: str | os.PathLike, client, height: int = 720,
                     width: int = 1280) -> None:
    """A PNG rendered by the connected browser (``client.get_render``)."""
    from PIL import Image

    image = client.get_render(height=height, width=width, transport_format="png")
    buf = io.BytesIO()
    Image.fromarray(np.asarray(image)).save(buf, format="PNG")
    write_bytes(path, buf.getvalue())


def recording_html(sim: Simulation, periods: float = RECORDING_PERIODS,
                   stride: int | None = None) -> tuple[str, int]:
    """A standalone HTML page replaying the last ``periods`` rigid periods (no Python
    needed), and its number of frames.

    ``stride`` keeps every k-th saved frame (default: at most ``RECORDING_MAX_FRAMES``).
    """
    from .recording import record_html

    settings, frames, _, _, _ = sim.snapshot_history()
    if len(frames) < 2:
        raise ValueError("nothing to record yet: let the fiber run for a moment")
    t_end = frames[-1][0]
    keep = [f for f in frames if f[0] >= t_end - periods * sim.rigid_period]
    keep = keep[::stride or max(1, len(keep) // RECORDING_MAX_FRAMES)]
    page = record_html(settings, np.array([f[0] for f in keep]), [f[3] for f in keep],
                       RECORDING_SECONDS_PER_PERIOD / sim.rigid_period)
    return page, len(keep)


def write_recording(path: str | os.PathLike, sim: Simulation,
                    periods: float = RECORDING_PERIODS) -> None:
    """``recording_html`` written atomically to ``path``."""
    write_bytes(path, recording_html(sim, periods)[0].encode("utf-8"))

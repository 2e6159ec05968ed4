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
import re
import secrets
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from fibersim.io.atomic import remove_stale_temporaries, write_bytes
from fibersim.io.export import write_gltf
from fibersim.io.h5md import write_trajectory
from fibersim.io.outpath import (
    OutputWriteError,
    check_output_dir,
    describe_os_error,
    write_or_rescue,
)
from fibersim.model.fiber import FiberModel

from .presets import AppSettings, describe_settings, matching_preset
from .sim import Simulation, build_result

EXPORT_DIR = Path("fibersim-exports")
"""Where exports are kept besides the browser's download (``fibersim-app --export-dir``):
relative to the folder the app was started in, never inside the installed package."""
EXPORT_KINDS = ("h5", "csv", "png", "html", "glb")

EXPORT_KEEP = 20
"""Files of one session kept in the export folder: a newer export removes the session's
oldest (it is in the visitor's downloads), so one visitor cannot fill the disk by clicking."""
EXPORT_QUOTA_BYTES = 200_000_000
"""Bytes one session may export in all (about 230 recordings); then exports are refused."""
EXPORT_RESCUES = 2
"""Rescue copies one session may write in the system's temporary folder when the export
folder cannot be written; further failed exports are reported without a copy."""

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
    extra = {
        "app.parameter_changes": json.dumps(changes, default=float),
        "app.source": "fibersim-app live session",
    }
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


def write_glb(path: str | os.PathLike, sim: Simulation, tube: bool = True) -> None:
    """The current frame as a binary glTF (``fibersim export --format gltf``'s writer):
    bead spheres and a backbone tube, coloured by bend as on screen (bead diameters)."""
    with sim.lock:  # a consistent state while the simulation thread steps
        t, _, y = sim.shown_state()
        conf = sim.stepper.model.configuration(y)
    data = {
        "position": conf.positions[None],
        "director": conf.axes[None],
        "time": np.array([t]),
    }
    write_gltf(data, path, frames=[0], tube=tube)


def write_screenshot(path: str | os.PathLike, client, height: int = 720, width: int = 1280) -> None:
    """A PNG rendered by the connected browser (``client.get_render``)."""
    from PIL import Image

    image = client.get_render(height=height, width=width, transport_format="png")
    buf = io.BytesIO()
    Image.fromarray(np.asarray(image)).save(buf, format="PNG")
    write_bytes(path, buf.getvalue())


def recording_title(
    sim: Simulation, settings: AppSettings | None = None
) -> tuple[str, tuple[str, ...]]:
    """Title (the case) and caption lines (parameters, class of motion) of a recording."""
    s = settings or sim.settings
    case = matching_preset(s) or "custom settings"
    return (
        f"fibersim: {case}",
        (describe_settings(s), f"class of motion (classifier): {sim.class_label()}"),
    )


def recording_html(
    sim: Simulation,
    periods: float = RECORDING_PERIODS,
    stride: int | None = None,
    camera: tuple | None = None,
) -> tuple[str, int]:
    """A standalone HTML page replaying the last ``periods`` rigid periods (no Python
    needed), with a title naming the case, its parameters and class, and its number of
    frames.

    ``stride`` keeps every k-th saved frame (default: at most ``RECORDING_MAX_FRAMES``);
    ``camera`` is the ``(position, look_at, up)`` the page opens with.
    """
    from .recording import record_html

    settings, frames, _, _, _ = sim.snapshot_history()
    if len(frames) < 2:
        raise ValueError("nothing to record yet: let the fiber run for a moment")
    t_end = frames[-1][0]
    keep = [f for f in frames if f[0] >= t_end - periods * sim.rigid_period]
    keep = keep[:: stride or max(1, len(keep) // RECORDING_MAX_FRAMES)]
    title, details = recording_title(sim, settings)
    page = record_html(
        settings,
        np.array([f[0] for f in keep]),
        [f[3] for f in keep],
        RECORDING_SECONDS_PER_PERIOD / sim.rigid_period,
        title,
        details,
        camera,
    )
    return page, len(keep)


def write_recording(
    path: str | os.PathLike,
    sim: Simulation,
    periods: float = RECORDING_PERIODS,
    camera: tuple | None = None,
) -> None:
    """``recording_html`` written atomically to ``path``."""
    write_bytes(path, recording_html(sim, periods, camera=camera)[0].encode("utf-8"))


def client_camera(client: Any) -> tuple | None:
    """``(position, look_at, up)`` of a browser's camera, None before it reported."""
    try:
        cam = client.camera
        return (tuple(cam.position), tuple(cam.look_at), tuple(cam.up_direction))
    except Exception:  # no camera message yet, or not a viser client
        return None


def export_name(sim: Simulation, kind: str, tag: str = "") -> str:
    """``fibersim-<case>-<time>[-<tag>].<kind>``: the whole name the browser saves.

    ``tag`` (the session's token and its export count) makes the names of two visitors
    exporting in the same second differ: the rename into place would otherwise replace
    one visitor's file by the other's.
    """
    case = matching_preset(sim.settings) or "custom"
    slug = re.sub(r"[^a-z0-9]+", "-", case.split("(")[0].lower()).strip("-")
    return f"fibersim-{slug}-{time.strftime('%Y%m%d-%H%M%S')}{'-' + tag if tag else ''}.{kind}"


class Exporter:
    """The export buttons of one session: write the file atomically, hand it to the browser.

    Parameters
    ----------
    sim : Simulation
    export_dir : Path
        Folder the files are written to.
    clients : Callable[[], list]
        The connected browsers of this session (a screenshot without a clicking
        client is rendered by the first of them).
    status_lines : Callable[[client or None], list]
        The status lines (markdown handles) that report an export for this client.
    """

    def __init__(
        self,
        sim: Simulation,
        export_dir: str | os.PathLike,
        clients: Callable[[], list[Any]],
        status_lines: Callable[[Any], list[Any]] = lambda client: [],
    ) -> None:
        self.sim = sim
        self.export_dir = Path(export_dir)
        self.clients = clients
        self.status_lines = status_lines
        self._running = 0
        self._closed = False
        self._cv = threading.Condition()
        self.tag = secrets.token_hex(3)
        """This session's token in its file names (six hex digits)."""
        self.count = 0
        self.bytes_written = 0
        self.rescues = 0
        self.kept: list[Path] = []
        """This session's files in the export folder, oldest first (at most EXPORT_KEEP)."""
        self.remove_stale_temporaries()

    def remove_stale_temporaries(self) -> None:
        """Remove temporaries of killed writers only (``fibersim.io.atomic``): another
        session's write in progress is never touched."""
        if self.export_dir.is_dir():
            remove_stale_temporaries(self.export_dir)

    def close(self, timeout: float = 10.0) -> None:
        """Refuse new exports, wait for running ones, remove stray temporary files."""
        with self._cv:
            self._closed = True
            self._cv.wait_for(lambda: self._running == 0, timeout)
        self.remove_stale_temporaries()

    def _show(self, client: Any, text: str) -> None:
        for line in self.status_lines(client):
            line.content = text

    def export(self, kind: str, client: Any | None) -> Path | None:
        """Write one export of ``kind`` and send it to ``client``; None if it failed."""
        with self._cv:
            if self._closed:
                return None
            busy = self._running > 0
            if not busy:
                self._running += 1
        if busy:  # one export at a time per session: a click flood queues no work
            self._show(client, "an export is already being written; try again in a moment")
            return None
        try:
            if kind not in EXPORT_KINDS:
                raise ValueError(f"export kind must be one of {EXPORT_KINDS}, got {kind!r}")
            if self.bytes_written >= EXPORT_QUOTA_BYTES:
                raise ValueError(
                    f"this session has exported {self.bytes_written / 1e6:.0f} "
                    f"MB, its quota ({EXPORT_QUOTA_BYTES / 1e6:.0f} MB); reload "
                    "the page for a new session"
                )
            # the destination is checked before the work (fibersim.io.outpath)
            check_output_dir(self.export_dir, "export folder")
            self.export_dir.mkdir(parents=True, exist_ok=True)
            self.count += 1
            name = export_name(self.sim, kind, f"{self.tag}-{self.count}")
            if kind == "png" and client is None:
                clients = self.clients()
                if not clients:
                    raise ValueError("a screenshot needs a connected browser")
                client = clients[0]
            camera = None if client is None else client_camera(client)
            writers = {
                "h5": lambda p: write_h5md(p, self.sim),
                "csv": lambda p: write_csv(p, self.sim),
                "html": lambda p: write_recording(p, self.sim, camera=camera),
                "png": lambda p: write_screenshot(p, client),
                "glb": lambda p: write_glb(p, self.sim),
            }
            rescued = None
            target = self.export_dir / name
            try:
                if self.rescues >= EXPORT_RESCUES:  # no more copies in the temporary folder
                    writers[kind](str(target))
                    path = target
                else:
                    path = Path(write_or_rescue(writers[kind], target, option="export"))
            except OutputWriteError as exc:  # the folder filled up or became read-only
                if exc.rescued is None:
                    raise
                self.rescues += 1
                path, rescued = Path(exc.rescued), str(exc)
            except OSError as exc:
                raise OSError(
                    f"could not write export {target}: {describe_os_error(exc)} (no "
                    f"rescue copy: this session already kept {self.rescues})"
                ) from None
            data = path.read_bytes()
            self.bytes_written += len(data)
            if rescued is None:
                self._keep(path)
            if client is not None:  # straight to the browser's downloads, no pop-up
                client.send_file_download(name, data, save_immediately=True)
            self._show(
                client,
                f"downloaded **{name}**; "
                + (rescued if rescued else f"also saved in `{self.export_dir}`"),
            )
            return path
        except Exception as exc:  # an export must never take the app down (OutputPathError:
            # the folder cannot be written; OutputWriteError: not even a rescue file)
            self._show(client, f"export failed: {exc}")
            return None
        finally:
            with self._cv:
                self._running -= 1
                self._cv.notify_all()

    def _keep(self, path: Path) -> None:
        """Remember ``path``; beyond ``EXPORT_KEEP`` remove this session's oldest file."""
        self.kept.append(path)
        while len(self.kept) > EXPORT_KEEP:
            self.kept.pop(0).unlink(missing_ok=True)

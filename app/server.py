"""The web app's server: sessions on a viser server, the command line.

Run ``fibersim-app`` (or ``python -m app``) and open http://127.0.0.1:8080.

``FiberApp`` is one session (``app.session.Session``) on the server's own GUI and scene:
every connected browser shows and drives the same fiber. The session's parts live in
``app.controls`` (the GUI and its callbacks), ``app.render`` (the frame loop),
``app.readouts`` (numbers, projections, orbit plots) and ``app.export`` (files).
"""

from __future__ import annotations

import argparse
import signal
import threading
from pathlib import Path
from typing import Any

import viser

from .controls import c0_to_slider, round_sig, slider_to_c0
from .export import EXPORT_DIR
from .presets import PRESETS, AppSettings
from .session import CAMERA_LOOK_AT, CAMERA_POSITION, Session

DEFAULT_PRESET = "S-turn (k_b*=20, C0=inf)"
"""What ``fibersim-app`` shows first: a flexible fiber that visibly bends as it flips."""


class FiberApp(Session):
    """One session on the server's GUI and scene, shared by every browser.

    Parameters
    ----------
    server : viser.ViserServer
    settings : AppSettings or None
        Initial settings (default: the rigid Jeffery orbit).
    export_dir : Path
        Folder the exports are written to (atomically).
    history_frames : int or None
        Saved frames kept for export (None: ``app.sim.HISTORY_FRAMES``).
    """

    def __init__(self, server: viser.ViserServer, settings: AppSettings | None = None,
                 export_dir: Path = EXPORT_DIR, history_frames: int | None = None) -> None:
        self.server = server
        server.initial_camera.position = CAMERA_POSITION
        server.initial_camera.look_at = CAMERA_LOOK_AT
        super().__init__(server.gui, server.scene,
                         lambda: list(server.get_clients().values()), server.atomic,
                         settings, export_dir, history_frames)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="fibersim-app", description="The fibersim web app: a live fiber in the browser.")
    parser.add_argument("--host", default="127.0.0.1",
                        help="interface to bind (default 127.0.0.1, this machine only; "
                             "0.0.0.0 shares on the network)")
    parser.add_argument("--port", type=int, default=8080, help="port (default 8080; "
                        "viser moves to the next free port if it is busy)")
    parser.add_argument("--share", action="store_true",
                        help="bind every interface (same as --host 0.0.0.0)")
    parser.add_argument("--preset", choices=sorted(PRESETS), default=DEFAULT_PRESET,
                        help=f"the paper's case to start with (default: {DEFAULT_PRESET})")
    args = parser.parse_args(argv)
    if not 0 <= args.port <= 65535:
        parser.error(f"--port must be in [0, 65535], got {args.port}")
    if args.share:
        args.host = "0.0.0.0"
    return args


def main(argv: list[str] | None = None) -> int:
    """Console entry point ``fibersim-app``: serve until Ctrl-C, then shut down cleanly."""
    args = parse_args(argv)
    # handlers first: a Ctrl-C that arrives while the app starts must still stop the
    # (non-daemon) simulation thread, never leave the process hanging
    stop = threading.Event()

    def on_signal(signum: int, _frame: Any) -> None:
        stop.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    server = viser.ViserServer(host=args.host, port=args.port, label="fibersim")
    app = FiberApp(server, PRESETS[args.preset])
    try:
        app.start()
        print(f"fibersim app at http://{args.host}:{server.get_port()}  (Ctrl-C to stop)",
              flush=True)
        while not stop.wait(0.5):
            pass
    finally:
        app.stop()
        server.stop()
        print("fibersim app stopped", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())


__all__ = ["FiberApp", "main", "parse_args", "round_sig", "c0_to_slider", "slider_to_c0"]

"""The web app's server: sessions on a viser server, the command line.

Run ``fibersim-app`` (or ``python -m app``) and open http://127.0.0.1:8080.

``fibersim-app`` gives every browser tab a session of its own (``app.visitors``);
``--shared`` runs one presenter session. ``FiberApp`` is one session
(``app.session.Session``) on the server's own GUI and scene, every connected browser
showing and driving the same fiber (tests, benchmarks, embedding). The session's parts live in
``app.controls`` (the GUI and its callbacks), ``app.render`` (the frame loop),
``app.readouts`` (numbers, projections, orbit plots) and ``app.export`` (files).
"""

from __future__ import annotations

import argparse
import signal
import socket
import threading
import warnings
from pathlib import Path
from typing import Any

import viser

from fibersim.io.outpath import OutputPathError, check_output_dir

from .controls import c0_to_slider, round_sig, slider_to_c0
from .export import EXPORT_DIR
from .presets import PRESETS, AppSettings
from .session import Session, initial_camera
from .sim import warm_up
from .visitors import (
    FRAME_BUDGET,
    IDLE_SECONDS,
    MAX_WATCHERS,
    PresenterSession,
    VisitorSessions,
    default_max_sessions,
)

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

    def __init__(
        self,
        server: viser.ViserServer,
        settings: AppSettings | None = None,
        export_dir: Path = EXPORT_DIR,
        history_frames: int | None = None,
    ) -> None:
        self.server = server
        half = 0.5 * (settings or AppSettings()).model_params().fiber.length
        server.initial_camera.position, server.initial_camera.look_at = initial_camera(half)
        super().__init__(
            lambda: list(server.get_clients().values()), settings, export_dir, history_frames
        )
        self.add_scene(server.scene, server.atomic)
        self.add_view(server.gui)
        self.loop.draw(force=True)


def check_host(host: str) -> str | None:
    """None if this machine can listen on ``host``, else why not (for ``--host``).

    viser binds in a thread of its own: an address not on this machine stopped that thread
    ("Server stopped") while the main thread waited for it forever, deaf to SIGTERM and
    Ctrl-C (issue 28). The address is tried here first (port 0: a busy port is viser's to
    move past).
    """
    try:
        infos = socket.getaddrinfo(host, None, type=socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError) as exc:
        return (
            f"--host {host}: not an address or a known host name "
            f"({getattr(exc, 'strerror', None) or exc})"
        )
    reason = "no address"
    for family, kind, proto, _, address in infos:
        try:
            with socket.socket(family, kind, proto) as probe:
                probe.bind((address[0], 0, *address[2:]))
            return None
        except OSError as exc:
            reason = exc.strerror or str(exc)
    return (
        f"--host {host}: this machine cannot listen on it ({reason}); give an address "
        "of this machine: 127.0.0.1 (this machine only) or 0.0.0.0 (every interface)"
    )


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="fibersim-app", description="The fibersim web app: a live fiber in the browser."
    )
    parser.add_argument(
        "--host",
        default="127.0.0.1",
        help="interface to bind (default 127.0.0.1, this machine only; "
        "0.0.0.0 shares on the network)",
    )
    parser.add_argument(
        "--port",
        type=int,
        default=8080,
        help="port (default 8080; viser moves to the next free port if it is busy)",
    )
    parser.add_argument(
        "--share", action="store_true", help="bind every interface (same as --host 0.0.0.0)"
    )
    parser.add_argument(
        "--preset",
        choices=sorted(PRESETS),
        default=DEFAULT_PRESET,
        metavar="NAME",
        help="the example case every session starts with: "
        f"one of {'; '.join(sorted(PRESETS))} (default: {DEFAULT_PRESET})",
    )
    parser.add_argument(
        "--shared",
        action="store_true",
        help="presenter mode: one fiber for everyone; the presenter (the "
        "first visitor, or whoever types --presenter-key) controls it, "
        "everyone else watches read-only",
    )
    parser.add_argument(
        "--presenter-key",
        default=None,
        metavar="KEY",
        help="with --shared: only a visitor who types KEY in the page presents",
    )
    parser.add_argument(
        "--max-sessions",
        type=int,
        default=None,
        metavar="N",
        help="one fiber per browser tab, at most N at once; further "
        "visitors are told why and watch the first one "
        f"(default: {default_max_sessions()}, from the cores)",
    )
    parser.add_argument(
        "--max-watchers",
        type=int,
        default=MAX_WATCHERS,
        metavar="N",
        help="read-only watchers at once (presenter mode, or beyond "
        "--max-sessions); further visitors are told the server is "
        f"full (default {MAX_WATCHERS})",
    )
    parser.add_argument(
        "--frame-budget",
        type=float,
        default=FRAME_BUDGET,
        metavar="F",
        help="frames per second drawn for all visitors together; with many "
        f"visitors each gets F/N, at most 30 (default {FRAME_BUDGET:g})",
    )
    parser.add_argument(
        "--scheduler",
        action="store_true",
        help="step every visitor's session from one scheduler thread "
        "instead of one thread per session (docs/APP.md compares them)",
    )
    parser.add_argument(
        "--export-dir",
        type=Path,
        default=EXPORT_DIR,
        metavar="DIR",
        help="folder the exports are also saved in (default: "
        f"./{EXPORT_DIR}, created on the first export)",
    )
    parser.add_argument(
        "--idle-minutes",
        type=float,
        default=IDLE_SECONDS / 60,
        help=f"a tab nobody used for this long pauses (default {IDLE_SECONDS / 60:g}; 0: never)",
    )
    args = parser.parse_args(argv)
    if not 0 <= args.port <= 65535:
        parser.error(f"--port must be in [0, 65535], got {args.port}")
    if args.max_sessions is not None and args.max_sessions < 1:
        parser.error(f"--max-sessions must be >= 1, got {args.max_sessions}")
    if args.max_watchers < 0:
        parser.error(f"--max-watchers must be >= 0, got {args.max_watchers}")
    if not args.frame_budget > 0:
        parser.error(f"--frame-budget must be > 0, got {args.frame_budget}")
    if args.idle_minutes < 0:
        parser.error(f"--idle-minutes must be >= 0, got {args.idle_minutes}")
    if args.presenter_key is not None and not args.shared:
        parser.error("--presenter-key needs --shared (presenter mode)")
    if args.share:
        args.host = "0.0.0.0"
    reason = check_host(args.host)
    if reason is not None:
        parser.error(reason)
    try:  # the destination is checked before the work, like every command's --out
        check_output_dir(args.export_dir, "--export-dir")
    except OutputPathError as exc:
        parser.error(str(exc))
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
    # a tab that closes mid-frame: viser warns that the frame's messages went nowhere
    warnings.filterwarnings("ignore", message="Queued a .* on a closed connection")
    settings = PRESETS[args.preset]
    warm_up(settings)  # compiles the kernels on the first start, with a message
    server = viser.ViserServer(host=args.host, port=args.port, label="fibersim")
    app: PresenterSession | VisitorSessions
    if args.shared:
        app = PresenterSession(
            server,
            settings,
            args.presenter_key,
            export_dir=args.export_dir,
            max_watchers=args.max_watchers,
        )
        app.start()
        mode = "presenter mode (one shared fiber)"
    else:
        app = VisitorSessions(
            server,
            settings,
            args.max_sessions,
            60.0 * args.idle_minutes or None,
            threads=not args.scheduler,
            frame_budget=args.frame_budget,
            export_dir=args.export_dir,
            max_watchers=args.max_watchers,
        )
        mode = f"one fiber per browser tab, at most {app.max_sessions}"
    try:
        print(
            f"fibersim app at http://{args.host}:{server.get_port()}  ({mode}; Ctrl-C to stop)",
            flush=True,
        )
        while not stop.wait(0.5):
            pass
    finally:
        app.stop()
        server.stop()
        print("fibersim app stopped", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())


__all__ = [
    "FiberApp",
    "c0_to_slider",
    "check_host",
    "main",
    "parse_args",
    "round_sig",
    "slider_to_c0",
]

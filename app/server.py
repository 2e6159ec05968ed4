"""The web app: a viser server, its GUI, and the simulation thread that feeds the scene.

Run ``fibersim-app`` (or ``python -m app``) and open http://127.0.0.1:8080.

Threads:

- viser's event loop and its callback pool run the GUI callbacks. They never touch
  the simulation: they call ``Simulation.submit*`` (a queue).
- one simulation thread (``FiberApp._loop``) drains the queue, advances the
  ``Stepper`` by ``speed x BASE_RATE x frame wall time`` within a deadline
  (``Stepper.advance_to(t, max_wall=...)``, mjviser style), and draws the frame in
  one ``server.atomic()`` block.
- exports run in the callback pool on a copy of the saved frames taken under the
  simulation's lock, and write atomically (temporary file + ``os.replace``).
"""

from __future__ import annotations

import argparse
import math
import signal
import threading
import time
import traceback
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np
import viser

from .panels import (
    STATIC_DIR,
    fmt_number,
    help_markdown,
    projection_svg,
    readout_html,
    scatter_svg,
    stylesheet_html,
)
from .presets import BASE_RATE, PRESETS, SPEEDS, AppSettings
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
KB_SLIDER = (1.0, 4.0, 0.01)
"""log10 k_b* slider: 10 to 10 000 (the paper's 10 to 2500 and beyond), 2.3 % per step."""
C0_SLIDER_STEP = 0.001
PRESET_PLACEHOLDER = "(choose a preset)"
FLOW_LABELS = {"simple shear": "shear", "parabolic": "parabolic"}
EXPORT_DIR = STATIC_DIR / "exports"
DEFAULT_PRESET = "S-turn (k_b*=20, C0=inf)"
"""What ``fibersim-app`` shows first: a flexible fiber that visibly bends as it flips."""


def round_sig(x: float, digits: int = 3) -> float:
    """``x`` rounded to ``digits`` significant figures."""
    if x == 0 or not math.isfinite(x):
        return x
    return round(x, digits - 1 - int(math.floor(math.log10(abs(x)))))


def c0_to_slider(c0: float) -> float:
    """Slider position ``u = C0 / (1 + C0)`` in [0, 1] (u = 1 is C0 = inf)."""
    return 1.0 if math.isinf(c0) else c0 / (1.0 + c0)


def slider_to_c0(u: float) -> float:
    """Inverse of ``c0_to_slider``, rounded to 3 significant figures."""
    return math.inf if u >= 1.0 else round_sig(u / (1.0 - u), 3)


def parse_c0(text: str) -> float:
    """``C0`` typed by the user: a number >= 0 or ``inf``."""
    value = float(text.strip())
    if math.isnan(value) or value < 0:
        raise ValueError(f"orbit_constant must be in [0, inf], got {text!r}")
    return value


class FiberApp:
    """The GUI, the scene and the simulation thread on one viser server.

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
        kwargs = {} if history_frames is None else {"history_frames": history_frames}
        self.sim = Simulation(settings, **kwargs)
        self.export_dir = Path(export_dir)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._exports_running = 0
        self._exports_cv = threading.Condition()
        self.frames_sent = 0
        self.nonfinite_blocked = 0
        self._window: deque[tuple[float, float, float, bool]] = deque(maxlen=RTF_WINDOW)
        self.real_time_factor = 0.0
        self.keeping_up = True
        self.sim_cpu_seconds = 0.0
        self.loop_errors = 0
        self.last_loop_error = ""
        self._shown_playing: bool | None = None
        self._shown_version = -1
        self._shown_settings_version = -1
        self._shown_crossings = -1
        self._shown_status: tuple = ()
        self._frame_counter = 0
        self.show_projections = True
        self._remove_stale_temporaries()
        server.scene.configure_environment_map(None)  # the default map stalls software GL
        server.scene.set_up_direction("+y")
        server.initial_camera.position = (6.0, 8.0, 36.0)
        server.initial_camera.look_at = (2.0, 0.0, 0.0)
        self.scene = FiberScene(server.scene)
        self._build_gui()
        frame = self.sim.frame()
        self.scene.build(self.sim.settings, frame.positions, frame.r_cm)
        self._render(force=True)

    # GUI ---------------------------------------------------------------------
    def _build_gui(self) -> None:
        gui = self.server.gui
        gui.configure_theme(control_width="large", dark_mode=False, show_logo=False)
        gui.add_html(stylesheet_html())
        gui.add_markdown("**fibersim**: one flexible fiber in shear flow (bead chain, "
                         "Skjetne, Ross & Klingenberg 1997). See the *Help* tab.")
        self.readout = gui.add_html("")
        self.projections = gui.add_html("")
        tabs = gui.add_tab_group()
        s = self.sim.settings
        with tabs.add_tab("Controls"):
            self.play_button = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE)
            self.step_button = gui.add_button("Step (one frame)",
                                              icon=viser.Icon.PLAYER_TRACK_NEXT)
            self.reset_button = gui.add_button("Reset", icon=viser.Icon.REFRESH)
            speed_label = min(SPEEDS, key=lambda k: abs(SPEEDS[k] - s.speed))
            self.speed = gui.add_dropdown("Speed", tuple(SPEEDS), initial_value=speed_label,
                                          hint=f"x1 = {BASE_RATE:g} strain units per second")
            self.preset = gui.add_dropdown("Preset", (PRESET_PLACEHOLDER, *PRESETS),
                                           initial_value=PRESET_PLACEHOLDER)
            with gui.add_folder("Live (applied at once)"):
                self.kb_slider = gui.add_slider(
                    "log10 k_b*", *KB_SLIDER, initial_value=round(math.log10(
                        s.bending_stiffness), 2),
                    marks=((1.0, "10"), (2.0, "100"), (3.0, "1000"), (4.0, "1e4")),
                    hint="bending stiffness, log scale")
                self.kb_number = gui.add_number("k_b* (bending)", s.bending_stiffness,
                                                min=1e-3, max=1e6, step=0.1)
                self.twist = gui.add_slider("k_t*/k_b* (twist ratio)", 0.0, 2.0, 0.01,
                                            round(s.twist_ratio, 2))
                self.flow = gui.add_dropdown(
                    "Flow", tuple(FLOW_LABELS),
                    initial_value=next(k for k, v in FLOW_LABELS.items() if v == s.flow))
                self.wall_shift = gui.add_slider("wall shift delta_shift", 0.0, 0.5, 0.01,
                                                 s.wall_shift, hint="range of the wall "
                                                 "repulsion; only with the wall on")
            with gui.add_folder("Restart (starts the fiber again)"):
                gui.add_markdown("*Changing these restarts the fiber from its initial "
                                 "straight state.*")
                self.beads = gui.add_slider("beads N (restarts)", 2, 60, 1, s.beads)
                self.c0_slider = gui.add_slider(
                    "C0 slider (restarts)", 0.0, 1.0, C0_SLIDER_STEP,
                    round(c0_to_slider(s.orbit_constant), 3),
                    marks=((0.0, "0"), (1 / 11, "0.1"), (1 / 3, "0.5"), (0.5, "1"),
                           (1.0, "inf")), hint="position u = C0/(1+C0)")
                self.c0_text = gui.add_text("C0 (restarts)", _c0_str(s.orbit_constant),
                                            hint="initial orbit constant, a number or inf")
                self.wall = gui.add_checkbox("wall at y = -H/2 (restarts)", s.wall)
                self.wall_distance = gui.add_slider("wall distance d_cm (restarts)", 0.6,
                                                    24.0, 0.1, s.wall_distance)
            with gui.add_folder("View"):
                self.view_buttons = gui.add_button_group("Look along", ("X", "Y", "Z"))
                self.sphere_box = gui.add_checkbox("orientation sphere + Jeffery orbit", True)
                self.projection_box = gui.add_checkbox("live projections", True)
        with tabs.add_tab("Orbit plots"):
            self.rock_plot = gui.add_html("")
            self.period_plot = gui.add_html("")
        with tabs.add_tab("Export"):
            gui.add_markdown(f"Files go to your browser and to `{self.export_dir}`.")
            self.export_h5 = gui.add_button("Trajectory (H5MD)", icon=viser.Icon.DOWNLOAD)
            self.export_csv = gui.add_button("Trajectory (CSV)", icon=viser.Icon.DOWNLOAD)
            self.export_png = gui.add_button("Screenshot (PNG)", icon=viser.Icon.CAMERA)
            self.export_html = gui.add_button("Recording of the last periods (HTML)",
                                              icon=viser.Icon.MOVIE)
            self.export_status = gui.add_markdown("")
        with tabs.add_tab("Help"):
            gui.add_markdown(help_markdown())
        self._wire_callbacks()

    def _wire_callbacks(self) -> None:
        sim = self.sim
        self.play_button.on_click(lambda _: sim.submit_action("toggle"))
        self.step_button.on_click(lambda _: sim.submit_action("step"))
        self.reset_button.on_click(lambda _: sim.submit_action("reset"))
        self.speed.on_update(lambda _: sim.submit(speed=SPEEDS[self.speed.value]))
        self.preset.on_update(lambda _: self._load_preset(self.preset.value))
        self.kb_slider.on_update(lambda _: self._on_kb_slider())
        self.kb_number.on_update(lambda _: self._on_kb_number())
        self.twist.on_update(lambda _: sim.submit(twist_ratio=float(self.twist.value)))
        self.flow.on_update(lambda _: sim.submit(flow=FLOW_LABELS[self.flow.value]))
        self.wall_shift.on_update(lambda _: sim.submit(wall_shift=float(self.wall_shift.value)))
        self.beads.on_update(lambda _: sim.submit(beads=int(self.beads.value)))
        self.c0_slider.on_update(lambda _: self._on_c0_slider())
        self.c0_text.on_update(lambda _: self._on_c0_text())
        self.wall.on_update(lambda _: sim.submit(wall=bool(self.wall.value)))
        self.wall_distance.on_update(
            lambda _: sim.submit(wall_distance=float(self.wall_distance.value)))
        self.view_buttons.on_click(lambda event: self._look_along(event.target.value,
                                                                  event.client))
        self.sphere_box.on_update(lambda _: self._set_sphere(self.sphere_box.value))
        self.projection_box.on_update(lambda _: self._set_projections(self.projection_box.value))
        self.export_h5.on_click(lambda event: self._export("h5", event.client))
        self.export_csv.on_click(lambda event: self._export("csv", event.client))
        self.export_png.on_click(lambda event: self._export("png", event.client))
        self.export_html.on_click(lambda event: self._export("html", event.client))

    # Paired controls: the slider is a view of the exact value in the box beside it.
    def _on_kb_slider(self) -> None:
        value = float(self.kb_slider.value)
        k = float(self.kb_number.value)
        if k > 0 and abs(math.log10(k) - value) <= 0.5005 * KB_SLIDER[2]:
            return  # already consistent (the box was set, then the slider followed)
        self.kb_number.value = round_sig(10.0 ** value, 3)

    def _on_kb_number(self) -> None:
        k = float(self.kb_number.value)
        self.sim.submit(bending_stiffness=k)
        if k > 0:
            s = min(max(round(math.log10(k), 2), KB_SLIDER[0]), KB_SLIDER[1])
            if abs(self.kb_slider.value - s) > 1e-9:
                self.kb_slider.value = s

    def _on_c0_slider(self) -> None:
        u = float(self.c0_slider.value)
        try:
            c0 = parse_c0(self.c0_text.value)
            if abs(c0_to_slider(c0) - u) <= 0.5005 * C0_SLIDER_STEP:
                return
        except ValueError:
            pass
        self.c0_text.value = _c0_str(slider_to_c0(u))

    def _on_c0_text(self) -> None:
        text = self.c0_text.value
        self.sim.submit(orbit_constant=text)  # the simulation validates (and may reject) it
        try:
            c0 = parse_c0(text)
        except ValueError:
            return
        u = round(c0_to_slider(c0), 3)
        if abs(self.c0_slider.value - u) > 1e-9:
            self.c0_slider.value = u

    def _load_preset(self, name: str) -> None:
        if name == PRESET_PLACEHOLDER:
            return
        self.sim.submit_preset(name)
        self._sync_controls(PRESETS[name])

    def _sync_controls(self, s: AppSettings) -> None:
        """Show ``s`` on the controls (their callbacks then submit the same values: no-ops)."""
        self.kb_number.value = s.bending_stiffness
        self.twist.value = round(s.twist_ratio, 2)
        self.flow.value = next(k for k, v in FLOW_LABELS.items() if v == s.flow)
        self.wall_shift.value = s.wall_shift
        self.beads.value = s.beads
        self.c0_text.value = _c0_str(s.orbit_constant)
        self.wall.value = s.wall
        self.wall_distance.value = s.wall_distance

    def _look_along(self, axis: str, client: viser.ClientHandle | None) -> None:
        distance = 4.0 * self.scene.half_length + 10.0
        direction = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}[axis]
        up = (0.0, 0.0, -1.0) if axis == "Y" else (0.0, 1.0, 0.0)
        clients = [client] if client is not None else list(self.server.get_clients().values())
        for c in clients:
            with c.atomic():
                c.camera.up_direction = up
                c.camera.look_at = (0.0, 0.0, 0.0)
                c.camera.position = tuple(distance * np.array(direction))

    def _set_sphere(self, visible: bool) -> None:
        self.scene.set_sphere_visible(bool(visible))

    def _set_projections(self, visible: bool) -> None:
        # "observers only for visible panels": hidden projections are not computed
        self.show_projections = bool(visible)
        self.projections.visible = self.show_projections

    # Simulation thread -------------------------------------------------------
    def start(self) -> None:
        """Start the simulation thread."""
        if self._thread is not None:
            return
        self._stop.clear()
        self._thread = threading.Thread(target=self._loop, name="fibersim-sim", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 10.0) -> None:
        """Stop the simulation thread and wait for running exports to finish."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)
            self._thread = None
        with self._exports_cv:
            self._exports_cv.wait_for(lambda: self._exports_running == 0, timeout)
        self._remove_stale_temporaries()

    def _loop(self) -> None:
        period = 1.0 / FPS
        last = time.perf_counter()
        while not self._stop.is_set():
            start = time.perf_counter()
            # the wall time of the last frame (capped: after a stall, do not try to catch up)
            wall_dt = min(start - last, 2.0 * period)
            last = start
            cpu0 = time.thread_time()
            try:
                self.tick(wall_dt, SIM_SHARE_OF_FRAME * period)
            except Exception as exc:  # keep serving; show it, pause, count it (tests: 0)
                self.loop_errors += 1
                self.last_loop_error = traceback.format_exc()
                self.sim.playing = False
                self.sim.error = f"internal error: {exc!r}"
            self.sim_cpu_seconds += time.thread_time() - cpu0
            sleep = period - (time.perf_counter() - start)
            if sleep > 0:
                self._stop.wait(sleep)

    def tick(self, wall_dt: float, max_wall: float | None) -> None:
        """One display frame: apply commands, advance, draw (the sim thread's body)."""
        sim = self.sim
        sim.drain()
        report = sim.advance(wall_dt, max_wall)
        if sim.playing and sim.error is None and report.requested > 0:
            self._window.append((wall_dt, report.requested, report.achieved, report.reached))
        elif not sim.playing:
            self._window.clear()
        if self._window:
            wall = sum(w for w, _, _, _ in self._window)
            achieved = sum(a for _, _, a, _ in self._window)
            requested = sum(r for _, r, _, _ in self._window)
            self.real_time_factor = achieved / wall / BASE_RATE if wall > 0 else 0.0
            self.keeping_up = achieved >= KEEP_UP_RATIO * requested
        else:
            self.real_time_factor, self.keeping_up = 0.0, True
        if sim.resync_controls:
            sim.resync_controls = False
            self._sync_controls(sim.settings)
        self._render()

    # Drawing -----------------------------------------------------------------
    def _render(self, force: bool = False) -> None:
        sim = self.sim
        self._frame_counter += 1
        if sim.settings_version != self._shown_settings_version:
            frame = sim.frame()
            if sim.settings.beads != self.scene.n_beads:
                self.scene.build(sim.settings, frame.positions, frame.r_cm)
            self._shown_settings_version = sim.settings_version
            force = True
        if sim.playing != self._shown_playing:
            self._shown_playing = sim.playing
            self.play_button.label = "Pause" if sim.playing else "Play"
            self.play_button.icon = (viser.Icon.PLAYER_PAUSE if sim.playing
                                     else viser.Icon.PLAYER_PLAY)
        if sim.version != self._shown_version or force:
            frame = sim.frame()
            if not (np.all(np.isfinite(frame.positions)) and np.all(np.isfinite(frame.r_cm))):
                # the Stepper's guards make this unreachable; never stream it anyway
                self.nonfinite_blocked += 1
                return
            with self.server.atomic():
                colors = self.scene.update_fiber(frame.positions, frame.r_cm, frame.bead_bend)
                self.scene.update_wall(sim.settings, frame.r_cm)
                self.scene.update_flow(sim.settings, frame.r_cm)
                c_show = sim.apparent_orbit_constant()  # NaN before the first crossing
                if math.isnan(c_show):
                    c_show = sim.settings.orbit_constant
                self.scene.update_orientation(frame.end_to_end, sim.rigid_ratio, c_show)
                if self.show_projections:
                    self.projections.content = projection_svg(
                        frame.positions, colors, self.scene.half_length + 1.0)
            self._shown_version = sim.version
            self.frames_sent += 1
        status = (sim.error, sim.notice, sim.playing, self.keeping_up)
        if force or status != self._shown_status or self._frame_counter % 6 == 0:
            self._shown_status = status  # messages at once, numbers at 5 Hz
            self._render_readouts()

    def readout_rows(self) -> list[tuple[str, str]]:
        sim = self.sim
        r = sim.readouts()
        s = sim.settings
        wall = f"on, d_cm start {s.wall_distance:g}" if s.wall else "off"
        return [
            ("k_b*, k_t*/k_b*", f"{fmt_number(s.bending_stiffness)}, {s.twist_ratio:.3g}"),
            ("beads N, C0", f"{s.beads}, {fmt_number(s.orbit_constant)}"),
            ("flow, wall", f"{s.flow}, {wall}"),
            ("time t, strain", f"{r.time:.1f}, {r.strain:.1f}"),
            ("periods completed", str(r.periods_completed)),
            ("last period (strain)", fmt_number(r.last_period)),
            ("rigid Jeffery period", f"{r.rigid_period:.1f} (a_re = "
                                     f"{r.equivalent_aspect_ratio:.2f})"),
            ("apparent orbit constant", fmt_number(r.apparent_orbit_constant, 3)),
            ("class of motion", r.class_label),
            ("integrator, step", f"{r.method}, dt = {fmt_number(r.dt or math.nan, 3)}"),
            ("real-time factor", f"x{self.real_time_factor:.2f} of x{s.speed:g} requested"
             if sim.playing and sim.error is None else "paused"),
        ]

    def _render_readouts(self) -> None:
        sim = self.sim
        flag = None
        if sim.playing and sim.error is None and not self.keeping_up:
            flag = (f"can't keep up: running at x{self.real_time_factor:.2f} instead of "
                    f"x{sim.settings.speed:g}")
        self.readout.content = readout_html(self.readout_rows(), flag, sim.error, sim.notice)
        total = sim.crossing_count
        if total != self._shown_crossings:
            self._shown_crossings = total
            r = sim.readouts()
            self.rock_plot.content = scatter_svg(
                r.period_index, r.rock_angles_deg, "periods", "rock angle (deg)",
                y_range=(0.0, 90.0), title="rock angle lambda_xz at each XZ crossing")
            self.period_plot.content = scatter_svg(
                np.arange(1, r.periods.size + 1, dtype=float), r.periods, "periods",
                "period (strain)", title="period of each full turn")

    # Export ------------------------------------------------------------------
    def _remove_stale_temporaries(self) -> None:
        if self.export_dir.is_dir():
            for tmp in self.export_dir.glob(".tmp-*"):
                tmp.unlink(missing_ok=True)

    def _export(self, kind: str, client: viser.ClientHandle | None) -> Path | None:
        from . import export

        with self._exports_cv:
            if self._stop.is_set():
                return None
            self._exports_running += 1
        try:
            stamp = time.strftime("%Y%m%d-%H%M%S")
            name = f"fibersim-{stamp}.{kind}"
            path = self.export_dir / name
            if kind == "h5":
                export.write_h5md(path, self.sim)
            elif kind == "csv":
                export.write_csv(path, self.sim)
            elif kind == "html":
                export.write_recording(path, self.sim)
            elif kind == "png":
                if client is None:
                    clients = list(self.server.get_clients().values())
                    if not clients:
                        raise ValueError("a screenshot needs a connected browser")
                    client = clients[0]
                export.write_screenshot(path, client)
            else:
                raise ValueError(f"export kind must be h5, csv, html or png, got {kind!r}")
            if client is not None:
                client.send_file_download(name, path.read_bytes())
            self.export_status.content = f"saved `{path}`"
            return path
        except Exception as exc:  # an export must never take the app down
            self.export_status.content = f"export failed: {exc}"
            return None
        finally:
            with self._exports_cv:
                self._exports_running -= 1
                self._exports_cv.notify_all()


def _c0_str(c0: float) -> str:
    return "inf" if math.isinf(c0) else f"{c0:g}"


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

"""Benchmarks of the web app (numbers quoted in docs/APP.md).

    .venv/bin/python benchmarks/app_bench.py            # everything but the load (~3 min)
    .venv/bin/python benchmarks/app_bench.py --no-browser
    .venv/bin/python benchmarks/app_bench.py --out docs/reproduce   # app-bench.md
    .venv/bin/python benchmarks/app_bench.py --visitors 1,5,10,30 --scheduler \
        --out docs/reproduce                                          # app-visitors.md

1. Real-time factor: the largest speed (multiple of x1 = 8 time units per wall
   second) the simulation alone sustains for k_b* = 10, 100, 2500 (N = 15, C0 = inf),
   and what the app's frame loop delivers at x8 against its render deadline; the same
   simulation with hydrodynamic interactions (RPY) at N = 15 and 30 (``RPY_SIM_TIME`` each).
   CPU time is the process's (all threads: the compiled kernels' too).
2. With one headless Chromium connected (software WebGL): frames the server sends
   per second, distinct fiber frames the browser receives per second, the browser's
   own render rate, and the simulation thread's share of one core (thread CPU time
   over wall time; the thread also builds the frame messages).
3. Latency from one slider key press in the browser to the new value shown in
   the page's readout.
4. ``--visitors 1,5,10,30``: N visitors, each with a session of its own (the app's
   default), connected through viser's real websocket protocol by headless clients
   (``app.wsclient``) running in a separate process, so the server process's CPU is the
   server's alone. Per session: server CPU (share of one core), frames per second
   delivered to each visitor (min and median), real-time factor, memory (RSS growth
   over the idle server, divided by N). Only 127.0.0.1; at most 60 clients; each run
   lasts ``--seconds`` and stops by itself.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import psutil
import viser

# this checkout's app (not an installed one): the script's folder comes first on sys.path
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from app.panels import fmt_number  # noqa: E402
from app.presets import BASE_RATE, AppSettings  # noqa: E402
from app.server import FiberApp, round_sig  # noqa: E402
from app.sim import Simulation  # noqa: E402
from app.visitors import FRAME_BUDGET  # noqa: E402
from fibersim.io.atomic import write_text  # noqa: E402

CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
FPS_JS = """() => { window.__fps = {frames: 0, changes: 0, last: null};
  const f = () => { const n = window.__viserSceneTree.getState()['/fiber/beads'];
    const p = n && n.message.props.batched_positions;
    if (p !== window.__fps.last) { window.__fps.changes++; window.__fps.last = p; }
    window.__fps.frames++; requestAnimationFrame(f); };
  requestAnimationFrame(f); }"""


def max_speed(
    kb: float, sim_time: float = 400.0, hydrodynamics: str = "free-draining", beads: int = 15
) -> dict[str, float]:
    """Simulated time per CPU second of the process (all its threads, the compiled kernels'
    included: what free cores sustain; a loaded machine changes it much less than it changes
    the wall time) and per wall second."""
    sim = Simulation(
        AppSettings(
            bending_stiffness=kb,
            orbit_constant=math.inf,
            hydrodynamics=hydrodynamics,
            beads=beads,
        )
    )
    sim.advance_time(5.0)  # warm-up (compiled kernels)
    start, cpu0 = time.perf_counter(), time.process_time()
    sim.advance_time(sim_time)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu0
    return {
        "kb": kb,
        "time_units_per_cpu_s": sim_time / cpu,
        "time_units_per_s": sim_time / wall,
        "max_speed_multiple": sim_time / cpu / BASE_RATE,
        "beads": beads,
        "steps_per_time": sim.stepper.stats.steps / (sim.stepper.t),
    }


def _machine() -> str:
    load = os.getloadavg()
    return (
        f"Machine: {os.cpu_count()} cores, load average {load[0]:.1f} {load[1]:.1f} "
        f"{load[2]:.1f} (after the run)."
    )


def sim_table(results: dict[str, Any]) -> str:
    """The Markdown tables of docs/APP.md ("Measured"): simulation alone and the app loop,
    and (when measured) the browser's."""
    speed, loop = results["max_speed"], results["loop_x8"]
    rows = [
        (
            "simulation alone: time units per CPU second (N = 15, C0 = inf)",
            [f"{r['time_units_per_cpu_s']:.0f}" for r in speed],
        ),
        (
            "largest sustainable speed on one free core (multiple of x1)",
            [f"x{r['max_speed_multiple']:.0f}" for r in speed],
        ),
        *(
            (
                f"with hydrodynamic interactions (RPY), N = {rows[0]['beads']}: time units per "
                "CPU second (multiple of x1)",
                [f"{r['time_units_per_cpu_s']:.0f} (x{r['max_speed_multiple']:.1f})" for r in rows],
            )
            for rows in results.get("max_speed_rpy", [])
        ),
        (
            "app loop at x8, no browser: real-time factor",
            [f"{r['real_time_factor']:.2f}" for r in loop],
        ),
        (
            "same: simulation thread's share of one core",
            [f"{100 * r['sim_thread_core_share']:.0f} %" for r in loop],
        ),
    ]
    head = "| quantity | " + " | ".join(f"k_b* = {r['kb']:g}" for r in speed) + " |"
    lines = [head, "|---|" + "---|" * len(speed)]
    lines += [f"| {name} | " + " | ".join(cells) + " |" for name, cells in rows]
    text = (
        "# App benchmark: simulation alone and the frame loop (benchmarks/app_bench.py)\n\n"
        + "\n".join(lines)
        + "\n"
    )
    if "browser_x1" in results:
        text += (
            "\n## One headless Chromium (software WebGL), default preset\n\n"
            + browser_table([results["browser_x1"], results["browser_x8"]])
            + "\n"
        )
    return text + f"\n{_machine()}\n"


def browser_table(runs: list[dict[str, float]]) -> str:
    """The browser's table (one column per speed): frames, render rate, CPU, latency."""
    rows = [
        ("frames sent by the server per second", "{server_frames_per_s:.1f}"),
        (
            "distinct fiber frames received by the browser per second",
            "{browser_fiber_frames_per_s:.1f}",
        ),
        ("browser render rate (requestAnimationFrame)", "{browser_render_fps:.1f} fps"),
        ("simulation thread's share of one core", "{sim_core:.0f} %"),
        ("whole Python process's share of one core", "{proc_core:.0f} %"),
        (
            "slider key press to new value in the readout, median (max)",
            "{latency_median_ms:.0f} ms ({latency_max_ms:.0f} ms)",
        ),
    ]
    cells = [
        {
            **r,
            "sim_core": 100 * r["sim_thread_core_share"],
            "proc_core": 100 * r["python_process_core_share"],
        }
        for r in runs
    ]
    lines = [
        "| quantity | " + " | ".join(f"x{r['speed']:g}" for r in runs) + " |",
        "|---|" + "---|" * len(runs),
    ]
    lines += [
        f"| {name} | " + " | ".join(fmt.format(**c) for c in cells) + " |" for name, fmt in rows
    ]
    return "\n".join(lines)


def loop_rtf(kb: float, speed: float = 8.0, seconds: float = 5.0) -> dict[str, float]:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    app = FiberApp(server, AppSettings(bending_stiffness=kb, orbit_constant=math.inf, speed=speed))
    app.start()
    time.sleep(1.0)
    t0, w0, c0 = app.sim.stepper.t, time.perf_counter(), app.loop.sim_cpu_seconds
    f0 = app.loop.frames_sent
    time.sleep(seconds)
    wall = time.perf_counter() - w0
    out = {
        "kb": kb,
        "speed": speed,
        "real_time_factor": (app.sim.stepper.t - t0) / wall / BASE_RATE,
        "keeping_up": app.loop.keeping_up,
        "frames_sent_per_s": (app.loop.frames_sent - f0) / wall,
        "sim_thread_core_share": (app.loop.sim_cpu_seconds - c0) / wall,
    }
    app.stop()
    server.stop()
    return out


def browser(seconds: float = 15.0, speed: float = 1.0) -> dict[str, float]:
    from playwright.sync_api import sync_playwright

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    app = FiberApp(server, AppSettings(speed=speed))
    app.start()
    proc = psutil.Process()
    out: dict[str, float] = {"speed": speed}
    try:
        with sync_playwright() as pw, tempfile.TemporaryDirectory() as profile:
            ctx = pw.chromium.launch_persistent_context(
                profile,
                executable_path="/usr/bin/chromium",
                headless=True,
                args=CHROMIUM_ARGS,
                viewport={"width": 1400, "height": 900},
            )
            page = ctx.new_page()
            page.goto(f"http://127.0.0.1:{server.get_port()}")
            page.wait_for_function(
                "!document.body.innerText.includes('Connecting')", timeout=60_000
            )
            page.wait_for_function(
                "window.__viserTestpoints?.rendererInfo?.render?.triangles > 0", timeout=60_000
            )
            for button in page.locator(".mantine-Notification-closeButton").all():
                button.click()
            time.sleep(3.0)
            page.evaluate(FPS_JS)
            f0, c0, w0 = app.loop.frames_sent, app.loop.sim_cpu_seconds, time.perf_counter()
            cpu0 = proc.cpu_times()
            time.sleep(seconds)
            wall = time.perf_counter() - w0
            cpu1 = proc.cpu_times()
            fps = page.evaluate("window.__fps")
            out.update(
                {
                    "server_frames_per_s": (app.loop.frames_sent - f0) / wall,
                    "browser_fiber_frames_per_s": fps["changes"] / wall,
                    "browser_render_fps": fps["frames"] / wall,
                    "sim_thread_core_share": (app.loop.sim_cpu_seconds - c0) / wall,
                    "python_process_core_share": (cpu1.user + cpu1.system - cpu0.user - cpu0.system)
                    / wall,
                }
            )
            # latency: one key press on the log k_b* slider -> the readout shows the value
            slider = f'[id="{app.controls.kb_slider._impl.uuid}"] [role=slider]'
            latencies = []
            for i in range(10):
                page.focus(slider)
                key = "ArrowLeft" if i % 2 == 0 else "ArrowRight"
                value = app.controls.kb_slider.value + (-0.01 if key == "ArrowLeft" else 0.01)
                text = f"{fmt_number(round_sig(10.0 ** round(value, 2), 3))}, 0.667"
                start = time.perf_counter()
                page.keyboard.press(key)
                page.wait_for_function(
                    f"document.body.innerText.includes({text!r})", polling="raf", timeout=30_000
                )
                latencies.append(time.perf_counter() - start)
                time.sleep(0.3)
            out.update(
                {
                    "latency_median_ms": 1e3 * statistics.median(latencies),
                    "latency_max_ms": 1e3 * max(latencies),
                }
            )
            ctx.close()
    finally:
        app.stop()
        server.stop()
    return out


RPY_SIM_TIME = 80.0
"""Simulated time of each RPY measurement (one rigid period of the standard fiber)."""

MAX_VISITORS = 60


def _visitor_process(port: int, n: int, seconds: float, out) -> None:
    """Child process: ``n`` headless visitors; report each one's frames per second."""
    from app.wsclient import HeadlessClient

    clients = [HeadlessClient(port) for _ in range(n)]
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not all(
            c.fiber_positions() is not None for c in clients
        ):
            time.sleep(0.05)
        out.send("ready")
        out.recv()  # the server's warm-up is over: measure
        t0 = time.perf_counter()
        time.sleep(seconds)
        out.send([c.frames_per_second(t0) for c in clients])
    finally:
        for c in clients:
            c.close()


def visitors(
    n: int,
    seconds: float = 10.0,
    speed: float = 1.0,
    threads: bool = True,
    frame_budget: float | None = None,
) -> dict[str, float]:
    """``n`` visitors of the standard fiber (the default rigid orbit, N = 15) at ``speed``."""
    import multiprocessing as mp

    from app.visitors import VisitorSessions

    if not 1 <= n <= MAX_VISITORS:
        raise ValueError(f"visitors must be in [1, {MAX_VISITORS}], got {n}")
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    manager = VisitorSessions(
        server,
        AppSettings(speed=speed),
        max_sessions=n,
        idle_seconds=None,
        threads=threads,
        frame_budget=frame_budget or FRAME_BUDGET,
    )
    proc = psutil.Process()
    rss0 = proc.memory_info().rss
    here, there = mp.Pipe()
    child = mp.get_context("spawn").Process(
        target=_visitor_process, args=(server.get_port(), n, seconds, there)
    )
    child.start()
    try:
        if not here.poll(120):
            raise TimeoutError("the visitors did not connect")
        here.recv()
        time.sleep(2.0)  # every session running
        deadline = time.monotonic() + 60  # a session is registered once built (None before)
        while time.monotonic() < deadline and (
            len(manager.sessions) < n or None in manager.sessions.values()
        ):
            time.sleep(0.1)
        sessions = [s for s in manager.sessions.values() if s is not None]
        if len(sessions) != n:
            raise TimeoutError(f"{len(sessions)} of {n} sessions built after a minute")
        t_sim0 = [s.sim.stepper.t for s in sessions]
        cpu0, w0 = proc.cpu_times(), time.perf_counter()
        here.send("go")
        fps = here.recv() if here.poll(seconds + 60) else []
        wall = time.perf_counter() - w0
        cpu1 = proc.cpu_times()
        rss1 = proc.memory_info().rss
        rtf = [(s.sim.stepper.t - t0) / wall / BASE_RATE / speed for s, t0 in zip(sessions, t_sim0)]
        cpu = (cpu1.user + cpu1.system - cpu0.user - cpu0.system) / wall
        return {
            "visitors": n,
            "sessions": len(sessions),
            "stepping": "thread per session" if threads else "one scheduler",
            "server_cpu_cores": cpu,
            "server_cpu_per_session": cpu / n,
            "fps_min": min(fps) if fps else math.nan,
            "fps_median": statistics.median(fps) if fps else math.nan,
            "rtf_min": min(rtf),
            "rtf_median": statistics.median(rtf),
            "memory_per_session_mb": (rss1 - rss0) / n / 1e6,
            "loop_errors": sum(s.loop.loop_errors for s in sessions),
        }
    finally:
        child.join(seconds + 60)
        if child.is_alive():
            child.terminate()
        manager.stop()
        server.stop()


def visitor_table(rows: list[dict[str, float]]) -> str:
    lines = [
        "| visitors | stepping | server CPU (cores) | CPU per session | frames/s per visitor, "
        "min (median) | real-time factor, min (median) | memory per session |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['visitors']} | {r['stepping']} | {r['server_cpu_cores']:.2f} | "
            f"{100 * r['server_cpu_per_session']:.1f} % | {r['fps_min']:.1f} "
            f"({r['fps_median']:.1f}) | {r['rtf_min']:.2f} ({r['rtf_median']:.2f}) | "
            f"{r['memory_per_session_mb']:.1f} MB |"
        )
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--no-browser", action="store_true")
    parser.add_argument(
        "--visitors",
        default=None,
        metavar="N,N,...",
        help="only the N-visitor load test, e.g. 1,5,10,30",
    )
    parser.add_argument(
        "--scheduler",
        action="store_true",
        help="with --visitors: also measure one scheduler thread for all "
        "sessions (the default is a thread per session)",
    )
    parser.add_argument(
        "--frame-budget",
        type=float,
        default=None,
        help="with --visitors: frames per second for all sessions together "
        "(default: app.visitors.FRAME_BUDGET)",
    )
    parser.add_argument(
        "--seconds",
        type=float,
        default=10.0,
        help="measured seconds per visitor count (default 10)",
    )
    parser.add_argument(
        "--out",
        default=None,
        help="also write app-bench.md (the simulation, frame-loop and browser tables) into "
        "this folder; with --visitors, app-visitors.md (the load table)",
    )
    args = parser.parse_args()
    if args.visitors:
        visitors(1, 2.0)  # warm-up (imports, compiled kernels): not reported
        counts = [int(n) for n in args.visitors.split(",")]
        rows = [visitors(n, args.seconds, frame_budget=args.frame_budget) for n in counts]
        if args.scheduler:
            rows += [visitors(n, args.seconds, threads=False) for n in counts]
        print(json.dumps(rows, indent=1))
        table = visitor_table(rows)
        print(table)
        if args.out:
            budget = args.frame_budget or FRAME_BUDGET
            text = (
                "# App benchmark: N visitors (benchmarks/app_bench.py --visitors)\n\n"
                f"Standard fiber (N = 15, k_b* = 2500, C0 = 1) at x1, {args.seconds:g} s per "
                f"visitor count, frame budget {budget:g} frames per second for all.\n\n"
                f"{table}\n\n{_machine()}\n"
            )
            os.makedirs(args.out, exist_ok=True)
            write_text(os.path.join(args.out, "app-visitors.md"), text)
        return 0
    results: dict[str, object] = {
        "max_speed": [max_speed(kb) for kb in (10.0, 100.0, 2500.0)],
        "loop_x8": [loop_rtf(kb) for kb in (10.0, 100.0, 2500.0)],
        # the display's cost with interactions (dense RPY, O(N^3) per step): N = 15 and 30
        "max_speed_rpy": [
            [max_speed(kb, RPY_SIM_TIME, "rpy", beads) for kb in (10.0, 100.0, 2500.0)]
            for beads in (15, 30)
        ],
    }
    if not args.no_browser:
        results["browser_x1"] = browser(speed=1.0)
        results["browser_x8"] = browser(speed=8.0, seconds=10.0)
    print(json.dumps(results, indent=1))
    table = sim_table(results)
    print(table)
    if args.out:
        os.makedirs(args.out, exist_ok=True)
        write_text(os.path.join(args.out, "app-bench.md"), table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

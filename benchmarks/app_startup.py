"""Time from starting the app to the first fiber frame in a visitor's tab (docs/APP.md).

    .venv/bin/python benchmarks/app_startup.py              # warm cache, median of 3
    .venv/bin/python benchmarks/app_startup.py --cold       # first run after install too
    .venv/bin/python benchmarks/app_startup.py --browser    # a real page: where it goes
    .venv/bin/python benchmarks/app_startup.py --cold --out docs/reproduce   # app-startup.md
    .venv/bin/python benchmarks/app_startup.py --browser --repeats 5 --out docs/reproduce
                                                    # app-startup-browser.md

``--browser`` opens the page in Chromium (``/usr/bin/chromium``, Playwright) once the app
serves and times the page's own script loaded (``DOMContentLoaded``, from ``page.goto``)
and then, from the navigation's start, each independently (``TIMES_JS``, in the page): the
websocket connected ("Connecting" gone), the panel (the readout table), the fiber's node in
the scene, and the first *moving* frame (the beads' positions changed); median of
``--repeats`` warm starts (``browser_start``).

Each start is a fresh ``python -m app`` process on a free port. Measured: seconds until
the server prints its address, and until a visitor (``app.wsclient.HeadlessClient``: the
websocket protocol a browser speaks, without the browser's own start-up) has received
the first frame of the fiber. ``--cold`` first empties this checkout's numba cache (the
``__pycache__`` files of the compiled kernels), so the first start compiles them, which is
what a first run after install pays, and shows the app's message while it compiles.
"""

from __future__ import annotations

import argparse
import os
import socket
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from app.wsclient import FIBER_NODE, HeadlessClient  # noqa: E402
from fibersim.io.atomic import write_text  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from app_bench import CHROMIUM_ARGS  # noqa: E402  (the browser flags, one place)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(proc: subprocess.Popen) -> None:
    """Stop the app as Ctrl-C would (SIGTERM), killing it if it hangs."""
    proc.terminate()
    try:
        proc.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()


def clear_numba_cache() -> int:
    """Remove the compiled-kernel cache files of this checkout; the number removed."""
    removed = 0
    for path in (ROOT / "fibersim").rglob("__pycache__/*.nb[ic]"):
        path.unlink()
        removed += 1
    return removed


def one_start(timeout: float = 600.0) -> dict[str, float | str]:
    """Start the app, connect a visitor, time both; stop the app."""
    port = _free_port()
    start = time.perf_counter()
    proc = subprocess.Popen(
        [sys.executable, "-m", "app", "--port", str(port)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    lines: list[str] = []
    try:
        assert proc.stdout is not None
        for line in proc.stdout:
            lines.append(line.rstrip())
            if "fibersim app at" in line:
                break
        else:
            raise RuntimeError("the app stopped before serving:\n" + "\n".join(lines))
        served = time.perf_counter() - start
        client = HeadlessClient(port)
        try:
            client.wait_for(
                lambda: bool(client.frame_times),
                timeout=timeout,
                what=f"a first frame of {FIBER_NODE}",
            )
            first_frame = client.frame_times[0] - start
        finally:
            client.close()
    finally:
        _stop(proc)
    return {"served_s": served, "first_frame_s": first_frame, "output": " | ".join(lines)}


# Installed before the page's own scripts: every 20 ms, the first time (seconds after the
# navigation started, ``performance.now``) each step of the start holds. The steps are timed
# independently, so a fiber that moves before the panel is laid out shows as such; a poll
# cannot run while the page's thread is busy, so each time is when the page could show it.
TIMES_JS = """(() => {
  const t = (window.__fsTimes = {});
  let first;
  const moved = () => {
    const node = window.__viserSceneTree?.getState()['/fiber/beads'];
    const p = node?.message?.props?.batched_positions;
    if (!p) return false;
    const now = Array.from(new Float32Array(p.buffer ?? p, p.byteOffset ?? 0, 6)).join(',');
    if (first === undefined) { first = now; return false; }
    return now !== first;
  };
  const steps = {
    websocket_s: () => document.body && document.body.innerText.length > 0 &&
      !document.body.innerText.includes('Connecting'),
    panel_s: () => document.querySelector('table.fs-readout') !== null,
    fiber_node_s: () => window.__viserSceneTree?.getState()['/fiber/beads'] !== undefined,
    first_moving_frame_s: moved,
  };
  const poll = setInterval(() => {
    for (const [name, holds] of Object.entries(steps)) {
      if (t[name] === undefined && holds()) t[name] = performance.now() / 1000;
    }
    if (Object.keys(t).length === Object.keys(steps).length) clearInterval(poll);
  }, 20);
})();"""
STEPS = ("websocket_s", "panel_s", "fiber_node_s", "first_moving_frame_s")
STEP_WORDS = {
    "page_loaded_s": "the page's own script loaded (from `page.goto`)",
    "websocket_s": "websocket open (the browser parsing viser's client)",
    "fiber_node_s": "the fiber's node in the scene",
    "first_moving_frame_s": "first moving frame",
    "panel_s": "panel shown",
}
"""The rows of the browser table, in the order of the page's start."""


def _load() -> str:
    return " ".join(f"{x:.1f}" for x in os.getloadavg())


def _write(out: Path | None, name: str, text: str) -> None:
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        write_text(str(out / name), text)


def browser_table(runs: dict[Path, list[dict[str, float]]]) -> str:
    """Median (min to max) seconds of each step, one column per checkout."""
    roots = list(runs)
    head = " | ".join(f"`{r.name}`" if len(roots) > 1 else "seconds" for r in roots)
    lines = [f"| from the navigation | {head} |", "|---|" + "---|" * len(roots)]
    for key, words in STEP_WORDS.items():
        cells = []
        for root in roots:
            values = [r[key] for r in runs[root]]
            cells.append(
                f"{statistics.median(values):.2f} ({min(values):.2f} to {max(values):.2f})"
            )
        lines.append(f"| {words} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def browser_start(profile: Path, timeout: float = 120.0, root: Path = ROOT) -> dict[str, float]:
    """Start the app of checkout ``root``, open the page in Chromium once it serves; the
    seconds after ``page.goto`` to each step of the page's start (module docstring)."""
    from playwright.sync_api import sync_playwright

    port = _free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "app", "--port", str(port)],
        cwd=root,
        env={**os.environ, "PYTHONPATH": str(root)},
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    times: dict[str, float] = {}
    try:
        assert proc.stdout is not None
        for line in proc.stdout:
            if "fibersim app at" in line:
                break
        with sync_playwright() as pw:
            ctx = pw.chromium.launch_persistent_context(
                str(profile),
                executable_path="/usr/bin/chromium",
                headless=True,
                args=CHROMIUM_ARGS,
                viewport={"width": 1280, "height": 720},
            )
            try:
                page = ctx.new_page()
                page.add_init_script(TIMES_JS)
                start = time.perf_counter()
                page.goto(f"http://127.0.0.1:{port}", wait_until="domcontentloaded")
                times["page_loaded_s"] = time.perf_counter() - start
                page.wait_for_function(
                    f"Object.keys(window.__fsTimes ?? {{}}).length >= {len(STEPS)}",
                    timeout=int(1000 * timeout),
                    polling=50,
                )
                page_times = page.evaluate("window.__fsTimes")
                times.update({name: float(page_times[name]) for name in STEPS})
            finally:
                ctx.close()
    finally:
        _stop(proc)
    return times


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="warm starts (median)")
    parser.add_argument(
        "--cold", action="store_true", help="empty the numba cache first and time that start too"
    )
    parser.add_argument(
        "--browser", action="store_true", help="time a real page in Chromium (module docstring)"
    )
    parser.add_argument(
        "--compare",
        type=Path,
        default=None,
        metavar="DIR",
        help="with --browser: also time the app of another checkout (e.g. /work/main), "
        "alternating starts, so both see the same load",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        metavar="DIR",
        help="also write the table into DIR: app-startup.md, or app-startup-browser.md "
        "with --browser",
    )
    args = parser.parse_args()
    load_before = _load()
    print(f"machine: {os.cpu_count()} cores, load {os.getloadavg()[0]:.2f}")
    if args.browser:
        import tempfile

        roots = [ROOT] + ([args.compare] if args.compare else [])
        runs: dict[Path, list[dict[str, float]]] = {r: [] for r in roots}
        for k in range(args.repeats):
            for root in roots:  # alternating: the same load for both
                with tempfile.TemporaryDirectory() as tmp:
                    runs[root].append(browser_start(Path(tmp) / f"profile{k}", root=root))
        for root in roots:
            print(f"{root}:")
            for key in runs[root][0]:
                values = ", ".join(f"{r[key]:.2f}" for r in runs[root])
                median = statistics.median(r[key] for r in runs[root])
                print(f"  {key}: median {median:.2f} s ({values})")
        print(f"load after: {os.getloadavg()[0]:.2f}")
        table = browser_table(runs)
        print(table)
        _write(
            args.out,
            "app-startup-browser.md",
            "# App start-up in a real browser (benchmarks/app_startup.py --browser)\n\n"
            f"Chromium (headless, software WebGL) at 1280 x 720; seconds from the navigation, "
            f"median (min to max) of {args.repeats} warm starts.\n\n{table}\n\n"
            f"Machine: {os.cpu_count()} cores, load average {load_before} (before), "
            f"{_load()} (after).\n",
        )
        return 0
    rows = []
    if args.cold:
        print(f"removed {clear_numba_cache()} numba cache files")
        cold = one_start()
        print(
            f"cold start (compiles the kernels): served after {cold['served_s']:.1f} s, "
            f"first frame after {cold['first_frame_s']:.1f} s"
        )
        print(f"  app output: {cold['output']}")
        rows.append(
            f"| cold: the numba cache emptied | {cold['served_s']:.1f} s | "
            f"{cold['first_frame_s']:.1f} s |"
        )
    warm = [one_start() for _ in range(args.repeats)]
    served = statistics.median(r["served_s"] for r in warm)
    first = statistics.median(r["first_frame_s"] for r in warm)
    print(
        f"warm start, median of {args.repeats}: served after {served:.2f} s, first frame "
        f"after {first:.2f} s (target 3 s)"
    )
    rows.insert(0, f"| warm, median of {args.repeats} | {served:.2f} s | {first:.2f} s |")
    table = "\n".join(["| start | served after | first frame after |", "|---|---|---|", *rows])
    _write(
        args.out,
        "app-startup.md",
        "# App start-up (benchmarks/app_startup.py)\n\n"
        "A fresh `python -m app`, a headless websocket visitor (`app.wsclient`); seconds from "
        f"the process's start.\n\n{table}\n\n"
        f"Machine: {os.cpu_count()} cores, load average {load_before} (before), "
        f"{_load()} (after).\n",
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

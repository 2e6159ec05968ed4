"""The one real-browser test: Debian Chromium driven by Playwright against the live app.

The page connects, the scene draws the fiber's beads, the projection panels move,
and moving the stiffness slider and picking parabolic flow in the browser change
the running simulation. A screenshot is saved for the record (``tmp_path``, or
the folder in ``FIBERSIM_SCREENSHOT_DIR``). Chromium missing is a failure, not a
skip: CI installs it (``apt-get install -y chromium``).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import pytest
import viser
from playwright.sync_api import sync_playwright

from app.presets import AppSettings
from app.server import FiberApp, round_sig

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]
TIMEOUT_MS = 60_000  # software WebGL: the first draw can take several seconds


def wait_until(condition, timeout: float = 20.0, what: str = "") -> None:
    deadline = time.time() + timeout
    while time.time() < deadline:
        if condition():
            return
        time.sleep(0.05)
    pytest.fail(f"timed out after {timeout} s waiting for {what}")


def test_browser_drives_the_running_simulation(tmp_path) -> None:
    assert CHROMIUM.exists(), "Debian chromium is missing: apt-get install -y chromium"
    shots = Path(os.environ.get("FIBERSIM_SCREENSHOT_DIR", tmp_path))
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    app = FiberApp(server, AppSettings(speed=4.0), export_dir=tmp_path / "exports")
    app.start()
    try:
        with sync_playwright() as pw:
            ctx = pw.chromium.launch_persistent_context(
                str(tmp_path / "profile"), executable_path=str(CHROMIUM), headless=True,
                args=CHROMIUM_ARGS, viewport={"width": 1400, "height": 900})
            try:
                page = ctx.new_page()
                page.goto(f"http://127.0.0.1:{server.get_port()}")
                page.wait_for_function("!document.body.innerText.includes('Connecting')",
                                       timeout=TIMEOUT_MS)
                page.wait_for_function(
                    "window.__viserSceneTree?.getState()['/fiber/beads'] !== undefined",
                    timeout=TIMEOUT_MS)
                page.wait_for_function(
                    "window.__viserTestpoints?.rendererInfo?.render?.triangles > 0",
                    timeout=TIMEOUT_MS)
                for button in page.locator(".mantine-Notification-closeButton").all():
                    button.click()  # the "software WebGL" notice covers the scene

                # the scene holds one batched mesh with one instance per bead
                n_drawn = page.evaluate(
                    "window.__viserSceneTree.getState()['/fiber/beads']"
                    ".message.props.batched_positions.length / 3")
                assert n_drawn == app.sim.settings.beads == 15

                # the projection panels change over time (the fiber rotates)
                xy = 'svg.proj[data-plane="XY"]'
                page.wait_for_selector(xy, timeout=TIMEOUT_MS)
                first = page.inner_html(xy)
                page.wait_for_function(
                    f"document.querySelector('{xy}').innerHTML !== {first!r}",
                    timeout=TIMEOUT_MS)
                assert page.locator("svg.proj").count() == 3

                # stiffness slider: 40 key presses left = log10 k_b* down by 0.4
                t_before = app.sim.stepper.t
                slider = f'[id="{app.controls.kb_slider._impl.uuid}"] [role=slider]'
                page.focus(slider)
                for _ in range(40):
                    page.keyboard.press("ArrowLeft")
                expected_kb = round_sig(10.0 ** 3.0, 3)
                wait_until(lambda: app.sim.settings.bending_stiffness == expected_kb,
                           what="k_b* = 1000 from the slider")
                wait_until(lambda: np.all(app.sim.stepper.model.params.fiber.bending_stiffness
                                          == expected_kb), what="the model to follow")
                assert app.sim.restarts == 1 and app.sim.stepper.t > t_before  # live
                page.wait_for_function(
                    "document.body.innerText.includes('applied live: bending_stiffness')",
                    timeout=TIMEOUT_MS)

                # flow dropdown: parabolic
                page.click(f'input[id="{app.controls.flow._impl.uuid}"]')
                page.get_by_role("option", name="parabolic").click()
                wait_until(lambda: app.sim.stepper.model.params.flow.kind == "parabolic",
                           what="parabolic flow in the model")
                assert app.sim.stepper.y[1] == pytest.approx(-12.5, abs=0.05)
                t_switch = app.sim.stepper.t
                wait_until(lambda: app.sim.stepper.t > t_switch + 1.0,
                           what="the simulation to keep running")
                page.wait_for_function(
                    "document.body.innerText.includes('parabolic, off')", timeout=TIMEOUT_MS)
                assert app.loop.loop_errors == 0 and app.loop.nonfinite_blocked == 0

                # screenshots: the page itself, and the app's export through get_render
                time.sleep(1.0)
                shots.mkdir(parents=True, exist_ok=True)
                page.screenshot(path=str(shots / "app_browser.png"))
                assert (shots / "app_browser.png").stat().st_size > 20_000
                client = next(iter(server.get_clients().values()))
                png = app.exports.export("png", client)
                assert png is not None and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", \
                    app.controls.export_status.content
            finally:
                ctx.close()
    finally:
        app.stop()
        server.stop()

"""The one real-browser test: Debian Chromium driven by Playwright against the live app.

The page connects, the scene draws the fiber's beads, the projection panels move,
and moving the stiffness slider and picking parabolic flow in the browser change
the running simulation. A screenshot is saved for the record (``tmp_path``, or
the folder in ``FIBERSIM_SCREENSHOT_DIR``). Chromium missing is a failure, not a
skip: CI installs it (``apt-get install -y chromium``).
"""

from __future__ import annotations

import math
import os
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
import viser
from helpers import wait
from playwright.sync_api import sync_playwright

from app.controls import LABELS
from app.presets import AppSettings
from app.server import FiberApp, round_sig

CHROMIUM = Path("/usr/bin/chromium")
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
TIMEOUT_MS = 60_000  # software WebGL: the first draw can take several seconds


def text_box(page, label: str):
    """The text box labelled ``label`` (viser's text inputs carry no id: found by label)."""
    handle = page.evaluate_handle(
        """(text) => {
          const label = [...document.querySelectorAll('label')]
            .find((l) => l.innerText.replace(/\\s+/g, ' ').trim() === text);
          let el = label;
          while (el && !el.querySelector('input')) el = el.parentElement;
          return el ? el.querySelector('input') : null;
        }""",
        label,
    )
    element = handle.as_element()
    assert element is not None, f"no box labelled {label!r}"
    return element


@contextmanager
def chromium(tmp_path: Path, viewport: dict | None = None):
    """Debian's Chromium, headless, with a fresh profile folder; closed on exit."""
    with sync_playwright() as pw:
        kwargs = {} if viewport is None else {"viewport": viewport}
        ctx = pw.chromium.launch_persistent_context(
            str(tmp_path / "profile"),
            executable_path=str(CHROMIUM),
            headless=True,
            args=CHROMIUM_ARGS,
            **kwargs,
        )
        try:
            yield ctx
        finally:
            ctx.close()


@pytest.mark.slow
def test_browser_drives_the_running_simulation(tmp_path) -> None:
    assert CHROMIUM.exists(), "Debian chromium is missing: apt-get install -y chromium"
    shots = Path(os.environ.get("FIBERSIM_SCREENSHOT_DIR", tmp_path))
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    app = FiberApp(server, AppSettings(speed=4.0), export_dir=tmp_path / "exports")
    app.start()
    try:
        with chromium(tmp_path, viewport={"width": 1400, "height": 900}) as ctx:
            page = ctx.new_page()
            page.goto(f"http://127.0.0.1:{server.get_port()}")
            page.wait_for_function(
                "!document.body.innerText.includes('Connecting')", timeout=TIMEOUT_MS
            )
            page.wait_for_function(
                "window.__viserSceneTree?.getState()['/fiber/beads'] !== undefined",
                timeout=TIMEOUT_MS,
            )
            page.wait_for_function(
                "window.__viserTestpoints?.rendererInfo?.render?.triangles > 0", timeout=TIMEOUT_MS
            )
            for button in page.locator(".mantine-Notification-closeButton").all():
                button.click()  # the "software WebGL" notice covers the scene

            # the scene holds one batched mesh with one instance per bead
            n_drawn = page.evaluate(
                "window.__viserSceneTree.getState()['/fiber/beads']"
                ".message.props.batched_positions.length / 3"
            )
            assert n_drawn == app.sim.settings.beads == 15

            # the projection panels change over time (the fiber rotates)
            xy = 'svg.proj[data-plane="XY"]'
            page.wait_for_selector(xy, timeout=TIMEOUT_MS)
            first = page.inner_html(xy)
            page.wait_for_function(
                f"document.querySelector('{xy}').innerHTML !== {first!r}", timeout=TIMEOUT_MS
            )
            assert page.locator("svg.proj").count() == 3

            # stiffness slider: 40 key presses left = log10 k_b* down by 0.4
            t_before = app.sim.stepper.t
            slider = f'[id="{app.controls.kb_slider._impl.uuid}"] [role=slider]'
            page.focus(slider)
            for _ in range(40):
                page.keyboard.press("ArrowLeft")
            expected_kb = round_sig(10.0**3.0, 3)
            wait(
                lambda: app.sim.settings.bending_stiffness == expected_kb,
                what="k_b* = 1000 from the slider",
            )
            wait(
                lambda: np.all(app.sim.stepper.model.params.fiber.bending_stiffness == expected_kb),
                what="the model to follow",
            )
            assert app.sim.restarts == 1 and app.sim.stepper.t > t_before  # live
            page.wait_for_function(
                "document.body.innerText.includes("
                "'applied while it runs: bending stiffness (k_b*)')",
                timeout=TIMEOUT_MS,
            )

            # flow dropdown: parabolic
            page.click(f'input[id="{app.controls.flow._impl.uuid}"]')
            page.get_by_role("option", name="parabolic").click()
            wait(
                lambda: app.sim.stepper.model.params.flow.kind == "parabolic",
                what="parabolic flow in the model",
            )
            assert app.sim.stepper.y[1] == pytest.approx(-12.5, abs=0.05)
            t_switch = app.sim.stepper.t
            wait(lambda: app.sim.stepper.t > t_switch + 1.0, what="the simulation to keep running")
            page.wait_for_function(
                "document.body.innerText.includes('parabolic, off')", timeout=TIMEOUT_MS
            )
            assert app.loop.loop_errors == 0 and app.loop.nonfinite_blocked == 0

            # screenshots: the page itself, and the app's export through get_render
            time.sleep(1.0)
            shots.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(shots / "app_browser.png"))
            assert (shots / "app_browser.png").stat().st_size > 20_000
            client = next(iter(server.get_clients().values()))
            png = app.exports.export("png", client)
            assert png is not None and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", (
                app.controls.export_status.content
            )
    finally:
        app.stop()
        server.stop()


# Classroom: sessions per tab, keys, presenter mode, the exercise ---------------------


def open_page(ctx, port: int, width: int = 1280, height: int = 720):
    page = ctx.new_page()
    page.set_viewport_size({"width": width, "height": height})
    page.goto(f"http://127.0.0.1:{port}")
    page.wait_for_function("!document.body.innerText.includes('Connecting')", timeout=TIMEOUT_MS)
    page.wait_for_function(
        "window.__viserSceneTree?.getState()['/fiber/beads'] !== undefined", timeout=TIMEOUT_MS
    )
    page.wait_for_function("document.body.innerText.includes('Keys:')", timeout=TIMEOUT_MS)
    for button in page.locator(".mantine-Notification-closeButton").all():
        button.click()
    return page


LAYOUT_JS = """() => {
  const r = (el) => el.getBoundingClientRect();
  const play = [...document.querySelectorAll('button')]
    .find((b) => b.innerText.includes('Pause') || b.innerText.includes('Play'));
  return {play: r(play).top, playBottom: r(play).bottom, playLeft: r(play).left,
          readout: r(document.querySelector('table.fs-readout')).top,
          canvasRight: r(document.querySelector('canvas')).right,
          height: window.innerHeight};
}"""


def layout(page) -> dict:
    """One read of the layout (the readout's HTML is replaced 5 times a second)."""
    page.get_by_role("button", name=LABELS["step"]).wait_for(timeout=TIMEOUT_MS)
    page.locator("table.fs-readout").wait_for(timeout=TIMEOUT_MS)
    return page.evaluate(LAYOUT_JS)


def newest_session(manager, known: set):
    wait(
        lambda: any(s is not None and id(s) not in known for s in manager.sessions.values()),
        what="a new session",
    )
    session = next(s for s in manager.sessions.values() if s is not None and id(s) not in known)
    known.add(id(session))
    return session


@pytest.mark.slow
def test_two_tabs_are_independent_and_the_keys_work(tmp_path) -> None:
    """Two tabs, two sessions: keys and clicks in one leave the other alone. A tablet-size
    screenshot is saved (``FIBERSIM_SCREENSHOT_DIR``: docs/app_tablet.png)."""
    from app.presets import PRESETS
    from app.visitors import VisitorSessions

    shots = Path(os.environ.get("FIBERSIM_SCREENSHOT_DIR", tmp_path))
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    manager = VisitorSessions(
        server, PRESETS["S-turn (k_b*=20, C0=inf)"], export_dir=tmp_path / "exports"
    )
    known: set = set()
    try:
        with chromium(tmp_path) as ctx:
            a = open_page(ctx, server.get_port(), 768, 1024)
            sa = newest_session(manager, known)
            # tablet: the run controls come before the readouts, the panel is docked
            a.get_by_role("button", name="Pause").wait_for(timeout=TIMEOUT_MS)
            a.locator("table.fs-readout").wait_for(timeout=TIMEOUT_MS)
            box = layout(a)
            assert box["play"] < box["readout"]
            assert box["canvasRight"] <= box["playLeft"] + 2  # the view is not covered
            time.sleep(1.0)
            shots.mkdir(parents=True, exist_ok=True)
            a.screenshot(path=str(shots / "app_tablet.png"))
            b = open_page(ctx, server.get_port())
            sb = newest_session(manager, known)
            assert sa is not sb and len(manager.sessions) == 2

            # keys in tab A: Space pauses A only, right arrow steps, R resets
            a.bring_to_front()
            a.mouse.click(150, 300)  # the 3-D view has the focus, not a text box
            a.keyboard.press("Space")
            wait(lambda: not sa.sim.playing, what="Space pauses tab A")
            assert sb.sim.playing
            t = sa.sim.stepper.t
            a.keyboard.press("ArrowRight")
            wait(lambda: sa.sim.stepper.t > t + 1.5, what="a visible step")
            assert not sa.sim.playing
            a.keyboard.press("r")
            wait(lambda: sa.sim.stepper.t == 0.0, what="R resets tab A")
            assert sb.sim.stepper.t > 1.0 and sb.sim.playing
            # a control in tab B acts on B only
            b.bring_to_front()
            box = text_box(b, LABELS["kb_number"])
            box.fill("130")
            box.press("Enter")
            wait(lambda: sb.sim.settings.bending_stiffness == 130.0, what="tab B's stiffness")
            assert sa.sim.settings.bending_stiffness == 20.0
            # an example chosen loads it; Reset (or R) starts the one shown again
            name = "S-turn (k_b*=20, C0=inf)"
            # (k_b* = 130 with C0 = inf is the springy-rotation example's values)
            wait(
                lambda: sb.controls.preset.value.startswith("springy rotation"),
                what="the dropdown names the example that runs",
            )
            restarts = sb.sim.restarts
            b.click(f'input[id="{sb.controls.preset._impl.uuid}"]')
            b.get_by_role("option", name=name).click()
            wait(
                lambda: sb.sim.settings.bending_stiffness == 20.0 and sb.sim.restarts > restarts,
                what=f"{name} loaded",
            )
            wait(lambda: sb.sim.stepper.t > 10.0, what="it runs")
            restarts = sb.sim.restarts
            b.get_by_role("button", name="Reset", exact=True).click()
            wait(lambda: sb.sim.restarts > restarts, what=f"{name} started again")
            assert sb.controls.preset.value == name
            assert sa.loop.loop_errors == sb.loop.loop_errors == 0
    finally:
        manager.stop()
        server.stop()


@pytest.mark.slow
def test_presenter_mode_watcher_follows_and_its_controls_do_not_act(tmp_path) -> None:
    from app.presets import AppSettings as Settings
    from app.visitors import PresenterSession

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    shared = PresenterSession(server, Settings(speed=4.0), export_dir=tmp_path / "exports")
    shared.start()
    try:
        with chromium(tmp_path) as ctx:
            presenter = open_page(ctx, server.get_port())  # a 1280 x 720 laptop
            wait(lambda: len(shared.views) == 1, what="the presenter")
            box = layout(presenter)  # run controls first and on screen, view uncovered
            assert box["play"] < box["readout"] and box["playBottom"] < box["height"]
            assert box["canvasRight"] <= box["playLeft"] + 2
            watcher = open_page(ctx, server.get_port())
            wait(lambda: len(shared.views) == 2, what="the watcher")
            watcher.wait_for_function(
                "document.body.innerText.includes('watching the presenter')", timeout=TIMEOUT_MS
            )
            w_pause = watcher.get_by_role("button", name="Pause")
            w_pause.wait_for(timeout=TIMEOUT_MS)
            assert w_pause.is_disabled()
            watcher.mouse.click(150, 300)
            watcher.keyboard.press("Space")  # a watcher's key does nothing either
            time.sleep(1.0)
            assert shared.session.sim.playing
            # the presenter changes the stiffness: the watcher's box follows
            presenter.bring_to_front()
            box = text_box(presenter, LABELS["kb_number"])
            box.fill("70")
            box.press("Enter")
            wait(
                lambda: shared.session.sim.settings.bending_stiffness == 70.0,
                what="the presenter's change",
            )
            w_box = text_box(watcher, LABELS["kb_number"])
            wait(lambda: w_box.input_value() == "70", what="the watcher's box follows")
            # the watcher's view follows the same fiber (one scene for everyone)
            get = (
                "window.__viserSceneTree.getState()['/fiber/beads'].message.props.batched_positions"
            )
            first = watcher.evaluate(f"Array.from({get}).slice(0, 3)")
            watcher.wait_for_function(
                f"Array.from({get}).slice(0, 3).join() !== {','.join(map(str, first))!r}",
                timeout=TIMEOUT_MS,
            )
            presenter.mouse.click(150, 300)
            presenter.keyboard.press("Space")
            wait(lambda: not shared.session.sim.playing, what="the presenter pauses")
    finally:
        shared.stop()
        server.stop()


@pytest.mark.slow
def test_one_round_of_the_exercise(tmp_path) -> None:
    from app.controls import LABELS
    from app.sim import label_in_words
    from app.visitors import VisitorSessions

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    manager = VisitorSessions(server, AppSettings(speed=8.0), export_dir=tmp_path / "exports")
    try:
        with chromium(tmp_path) as ctx:
            page = open_page(ctx, server.get_port())
            session = newest_session(manager, set())
            page.get_by_role("tab", name="Exercise").click()
            page.get_by_role("button", name="New case").click()
            wait(
                lambda: session.exercise.case is not None and session.sim.hidden,
                what="a hidden case",
            )
            page.wait_for_function(
                "document.body.innerText.includes('hidden (exercise)')", timeout=TIMEOUT_MS
            )
            assert page.get_by_text(LABELS["kb_slider"]).count() == 0  # values hidden
            answer = label_in_words(session.exercise.case.answer)
            page.click(f'input[id="{session.exercise.answer._impl.uuid}"]')
            page.get_by_role("option", name=answer).click()
            wait(lambda: session.exercise.answer.value == answer, what="the pick")
            page.get_by_role("button", name="Check my answer").click()
            page.wait_for_function(
                "document.body.innerText.includes('Score this session: 1 of 1')", timeout=TIMEOUT_MS
            )
            assert "Right!" in page.inner_text("body")
            assert "Values: k_b* =" in page.inner_text("body")
    finally:
        manager.stop()
        server.stop()


def connected_page(ctx, port: int):
    """A new page of ``ctx`` on the app at ``port``, connected, notices closed."""
    page = ctx.new_page()
    page.goto(f"http://127.0.0.1:{port}")
    page.wait_for_function("!document.body.innerText.includes('Connecting')", timeout=TIMEOUT_MS)
    for button in page.locator(".mantine-Notification-closeButton").all():
        button.click()
    return page


@pytest.mark.slow
def test_the_snapshot_strip_is_drawn_in_the_browser_and_downloads(tmp_path, make_app) -> None:
    """Issue 22: the Orbit plots tab shows the paper's snapshot strip of the last completed
    half period as a decoded PNG, and its button downloads that picture."""
    assert CHROMIUM.exists(), "Debian chromium is missing: apt-get install -y chromium"
    app = make_app(AppSettings(bending_stiffness=20.0, orbit_constant=math.inf, speed=8.0))
    app.start()
    with chromium(tmp_path, viewport={"width": 1280, "height": 720}) as ctx:
        page = connected_page(ctx, app.server.get_port())
        page.get_by_role("tab", name="Orbit plots").click()
        # the strip appears after the first flip and is a decoded image of three rows
        page.wait_for_function(
            "(() => { const i = document.querySelector('div.fibersim-strip img');"
            " return i && i.complete && i.naturalWidth > 0; })()",
            timeout=TIMEOUT_MS,
        )
        size = page.evaluate(
            "(() => { const i = document.querySelector('div.fibersim-strip img');"
            " return [i.naturalWidth, i.naturalHeight, i.src.slice(0, 22)]; })()"
        )
        assert size[2] == "data:image/png;base64,"
        assert size[0] == 900 and 250 <= size[1] <= 320  # 9 x 2.9 inches at 100 dpi
        assert app.sim.eye.tracker.crossings >= 2  # a half period between two flips
        app.sim.submit_action("pause")  # a still strip (it is redrawn after every flip)
        wait(lambda: not app.sim.playing, what="the pause")
        time.sleep(0.5)
        page.locator("div.fibersim-strip img").scroll_into_view_if_needed()
        shots = Path(os.environ.get("FIBERSIM_SCREENSHOT_DIR", tmp_path))
        page.screenshot(path=str(shots / "app_strip.png"))
        with page.expect_download(timeout=TIMEOUT_MS) as info:
            page.get_by_role("button", name="Download the strip (PNG)").click()
        path = info.value.path()
        assert path is not None and Path(path).read_bytes().startswith(b"\x89PNG")

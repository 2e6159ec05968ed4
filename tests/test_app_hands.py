"""The app in a person's hands (issue 23): a real browser typing key by key, and the app's
own process for what its terminal shows.

One app server (a session per tab, ``VisitorSessions``) and one Chromium serve the whole
module; every viewport gets one page (1280 x 720, 768 x 1024, 390 x 844), shared by the
tests. Keys are typed one at a time with ``KEY_GAP`` between them, as a person does, and
layouts are checked by bounding boxes against the viewport. Each test names the item of
the issue it covers; each fails on the main branch from before the issue (the box rewritten
while typing, no refusal message, panels left behind by Step, ...).
"""

from __future__ import annotations

import math
import os
import re
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import viser
from helpers import wait
from playwright.sync_api import sync_playwright
from test_app_browser import CHROMIUM, CHROMIUM_ARGS
from test_app_browser import text_box as box

from app.camera import in_view
from app.controls import LABELS
from app.presets import BUCKLING_PRESET, PRESETS
from app.readouts import wall_distance_series
from app.scene import SPHERE_RADIUS
from app.sim import Simulation
from app.visitors import VisitorSessions
from app.wsclient import FIBER_NODE, HeadlessClient

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parent.parent
TIMEOUT_MS = 90_000  # software WebGL on a shared, loaded machine
KEY_GAP = 0.15
"""Seconds between two keys: a person typing."""
START = "S-turn (k_b*=20, C0=inf)"
VIEWPORTS = {"desktop": (1280, 720), "tablet": (768, 1024), "phone": (390, 844)}


# One app, one browser, one page per viewport ------------------------------------------


class Hands:
    """The module's app server, browser and pages (each page with its own session)."""

    def __init__(self, tmp: Path) -> None:
        self.server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
        self.manager = VisitorSessions(self.server, PRESETS[START], export_dir=tmp / "exports")
        self._pw = sync_playwright().start()
        self.ctx = self._pw.chromium.launch_persistent_context(
            str(tmp / "profile"),
            executable_path=str(CHROMIUM),
            headless=True,
            args=CHROMIUM_ARGS,
        )
        self.pages: dict[str, tuple] = {}

    def page(self, name: str):
        """The page of viewport ``name`` and its session (opened on first use)."""
        if name not in self.pages:
            known = {id(s) for s in self.manager.sessions.values()}
            width, height = VIEWPORTS[name]
            page = self.ctx.new_page()
            page.set_viewport_size({"width": width, "height": height})
            page.goto(f"http://127.0.0.1:{self.server.get_port()}")
            page.wait_for_selector("table.fs-readout", timeout=TIMEOUT_MS)
            page.wait_for_function(
                f"window.__viserSceneTree?.getState()['{FIBER_NODE}'] !== undefined",
                timeout=TIMEOUT_MS,
            )
            for button in page.locator(".mantine-Notification-closeButton").all():
                button.click()  # the "software WebGL" notice
            wait(
                lambda: any(
                    s is not None and id(s) not in known for s in self.manager.sessions.values()
                ),
                timeout=60,
                what="the page's session",
            )
            session = next(
                s for s in self.manager.sessions.values() if s is not None and id(s) not in known
            )
            self.pages[name] = (page, session)
        page, session = self.pages[name]
        page.bring_to_front()
        return page, session

    def close(self) -> None:
        self.ctx.close()
        self._pw.stop()
        self.manager.stop()
        self.server.stop()


@pytest.fixture(scope="module")
def hands(tmp_path_factory):
    assert CHROMIUM.exists(), "Debian chromium is missing: apt-get install -y chromium"
    h = Hands(tmp_path_factory.mktemp("hands"))
    yield h
    h.close()


def type_keys(page, element, text: str, sim=None, setting: str | None = None) -> list:
    """Select the box's text and type ``text`` key by key; return, after every key, the
    box's text (and the value the simulation runs, if ``sim`` and ``setting`` are given)."""
    element.click()
    element.press("Control+a")
    seen = []
    for key in text:
        page.keyboard.press(key)
        time.sleep(KEY_GAP)
        running = getattr(sim.settings, setting) if sim is not None and setting else None
        seen.append((element.input_value(), running))
    return seen


def enter(page, label: str, text: str):
    """Type ``text`` key by key into the box labelled ``label`` and press Enter."""
    element = box(page, label)
    type_keys(page, element, text)
    page.keyboard.press("Enter")
    return element


def page_text(page) -> str:
    return page.evaluate("document.body.innerText")


def readout(page, row: str) -> str:
    """The value of one readout row as the page shows it."""
    return page.evaluate(
        """(row) => {
          const tr = [...document.querySelectorAll('table.fs-readout tr')]
            .find((r) => r.cells[0].innerText === row);
          return tr ? tr.cells[1].innerText : null;
        }""",
        row,
    )


def rect(page, selector: str) -> dict:
    return page.evaluate(
        "(s) => { const r = document.querySelector(s).getBoundingClientRect(); "
        "return {left: r.left, top: r.top, right: r.right, bottom: r.bottom}; }",
        selector,
    )


def notice(page) -> str:
    return page.evaluate("document.querySelector('.fs-notice')?.innerText ?? ''")


# Item 1: typed values run what was typed -------------------------------------------


def test_typed_stiffness_applies_on_enter_and_the_box_is_never_rewritten(hands) -> None:
    page, session = hands.page("desktop")
    sim = session.sim
    kb = box(page, LABELS["kb_number"])
    seen = type_keys(page, kb, "50", sim, "bending_stiffness")
    # every keystroke shows in the box as typed; nothing runs before Enter
    assert [s[0] for s in seen] == ["5", "50"], seen
    assert all(s[1] == 20.0 for s in seen), seen
    page.keyboard.press("Enter")
    wait(lambda: sim.settings.bending_stiffness == 50.0, what="50 runs after Enter")
    time.sleep(1.0)  # several frames and readout refreshes later, the box still says 50
    assert kb.input_value() == "50"
    page.wait_for_function(
        "document.querySelector('table.fs-readout').innerText.includes('50, 0.667')",
        timeout=TIMEOUT_MS,
    )
    # 1000, typed at a person's pace: 1, 10, 100 never run; leaving the box for another
    # control (Pause) applies it
    seen = type_keys(page, kb, "1000", sim, "bending_stiffness")
    assert [s[0] for s in seen] == ["1", "10", "100", "1000"], seen
    assert all(s[1] == 50.0 for s in seen), seen
    page.get_by_role("button", name="Pause").click()
    wait(lambda: sim.settings.bending_stiffness == 1000.0, what="1000 applied on leaving")
    wait(lambda: not sim.playing, what="and the pause")
    assert kb.input_value() == "1000"
    page.get_by_role("button", name="Play").click()
    wait(lambda: sim.playing, what="playing again")


# Item 2: inf can be typed ---------------------------------------------------------------


def test_inf_can_be_typed_into_the_orbit_constant(hands) -> None:
    page, session = hands.page("desktop")
    sim = session.sim
    c0 = enter(page, LABELS["c0_text"], "0.5")
    wait(lambda: sim.settings.orbit_constant == 0.5, what="C0 = 0.5 (a restart)")
    seen = type_keys(page, c0, "inf", sim, "orbit_constant")
    assert [s[0] for s in seen] == ["i", "in", "inf"], seen
    assert all(s[1] == 0.5 for s in seen), seen
    page.keyboard.press("Enter")
    wait(lambda: math.isinf(sim.settings.orbit_constant), what="C0 = inf")
    time.sleep(1.0)
    assert c0.input_value() == "inf"


# Item 3: refused values say why, and the message stays ---------------------------------


@pytest.mark.parametrize(
    "label,typed",
    [
        ("kb_number", "5"),
        ("kb_number", "1000000"),
        ("kb_number", "-3"),
        ("kb_number", "abc"),
        ("c0_text", "abc"),
        ("c0_text", "-1"),
    ],
)
def test_a_refused_value_shows_a_message_that_stays(hands, label, typed) -> None:
    page, session = hands.page("desktop")
    sim = session.sim
    before = sim.settings
    element = enter(page, LABELS[label], typed)
    page.wait_for_function(
        "document.querySelector('.fs-notice')?.innerText.startsWith('not applied')",
        timeout=TIMEOUT_MS,
    )
    text = notice(page)
    assert typed in text and "was refused" in text, text
    assert "bending_stiffness" not in text and "orbit_constant" not in text, text  # words
    time.sleep(1.5)  # 45 frames, 7 readout refreshes: still there
    assert notice(page) == text
    assert sim.settings == before  # nothing else changed
    # the box shows what runs again once the person finished
    running = (
        sim.settings.bending_stiffness if label == "kb_number" else sim.settings.orbit_constant
    )
    assert float(element.input_value()) == running
    # the next valid change (the speed) clears it
    page.click(f'input[id="{session.controls.speed._impl.uuid}"]')
    page.get_by_role("option", name="x2").click()
    wait(lambda: sim.settings.speed == 2.0, what="the speed change")
    page.wait_for_function(
        "!(document.querySelector('.fs-notice')?.innerText ?? '').startsWith('not applied')",
        timeout=TIMEOUT_MS,
    )
    page.click(f'input[id="{session.controls.speed._impl.uuid}"]')
    page.get_by_role("option", name="x1", exact=True).click()
    wait(lambda: sim.settings.speed == 1.0, what="the speed back")


def test_planar_extension_with_the_wall_is_refused_with_a_message(hands) -> None:
    page, session = hands.page("desktop")
    sim = session.sim
    page.get_by_role("checkbox", name=re.compile(re.escape(LABELS["wall"]))).click()
    wait(lambda: sim.settings.wall, what="the wall on")
    page.click(f'input[id="{session.controls.flow._impl.uuid}"]')
    page.get_by_role("option", name=re.compile("planar extension")).click()
    page.wait_for_function(
        "document.querySelector('.fs-notice')?.innerText.startsWith('not applied')",
        timeout=TIMEOUT_MS,
    )
    text = notice(page)
    assert "wall" in text and sim.settings.flow == "shear", text
    time.sleep(1.5)
    assert notice(page) == text
    wait(lambda: session.controls.flow.value == "simple shear", what="the dropdown back")
    page.get_by_role("checkbox", name=re.compile(re.escape(LABELS["wall"]))).click()
    wait(lambda: not sim.settings.wall, what="the wall off again")


# Item 4 (and the keys of item 10): every step updates everything -------------------------


def test_each_step_moves_the_scene_the_projections_and_the_numbers(hands) -> None:
    page, session = hands.page("desktop")
    sim = session.sim
    page.mouse.click(300, 650)  # the 3-D view has the focus, not a box
    page.keyboard.press("Space")  # viser's command hotkey (public API)
    wait(lambda: not sim.playing, what="Space pauses")
    time.sleep(0.5)
    xy = 'svg.proj[data-plane="XY"]'
    for _ in range(3):
        t0, panel0 = sim.stepper.t, page.inner_html(xy)
        beads0 = page.evaluate(
            f"Array.from(window.__viserSceneTree.getState()['{FIBER_NODE}']"
            ".message.props.batched_positions.slice(0, 6)).join(',')"
        )
        page.keyboard.press("ArrowRight")
        wait(lambda t0=t0: sim.stepper.t > t0 + 1.0, what="a step")
        t_shown, strain_shown, _ = sim.shown_state()
        shown = f"{t_shown:.1f}, {strain_shown:.1f}"
        page.wait_for_function(
            "(s) => [...document.querySelectorAll('table.fs-readout tr')]"
            ".some((r) => r.cells[0].innerText === 'time t, strain' && r.cells[1].innerText === s)",
            arg=shown,
            timeout=10_000,
        )
        page.wait_for_function(
            "([sel, old]) => document.querySelector(sel).innerHTML !== old",
            arg=[xy, panel0],
            timeout=10_000,
        )
        page.wait_for_function(
            f"(old) => Array.from(window.__viserSceneTree.getState()['{FIBER_NODE}']"
            ".message.props.batched_positions.slice(0, 6)).join(',') !== old",
            arg=beads0,
            timeout=10_000,
        )
    t = sim.stepper.t
    page.keyboard.press("r")  # R resets
    wait(lambda: sim.stepper.t < t, what="R resets")
    page.keyboard.press("Space")
    wait(lambda: sim.playing, what="Space plays")


# Item 5: the layout fits every screen ---------------------------------------------------

FOLD_JS = """() => {
  const bottom = (el) => el.getBoundingClientRect().bottom;
  const tabs = [...document.querySelectorAll('[role=tab]')];
  return {
    projections: Math.max(...[...document.querySelectorAll('svg.proj')].map(bottom)),
    tabs: Math.max(...tabs.map(bottom)),
    height: window.innerHeight,
  };
}"""


def test_desktop_keeps_projections_and_tabs_above_the_fold(hands) -> None:
    page, session = hands.page("desktop")
    sim = session.sim
    # a two-line message (a refusal) ...
    enter(page, LABELS["kb_number"], "5")
    page.wait_for_function(
        "document.querySelector('.fs-notice')?.innerText.startsWith('not applied')",
        timeout=TIMEOUT_MS,
    )
    assert page.evaluate("document.querySelector('.fs-notice').getClientRects().length") > 0
    fold = page.evaluate(FOLD_JS)
    assert fold["projections"] <= fold["height"] and fold["tabs"] <= fold["height"], fold
    # ... and the extension example's readouts
    page.click(f'input[id="{session.controls.preset._impl.uuid}"]')
    page.get_by_role("option", name=BUCKLING_PRESET).click()
    wait(lambda: sim.settings.extension, what="the buckling example")
    page.wait_for_function(
        "document.querySelector('table.fs-readout').innerText.includes('nothing turns')",
        timeout=TIMEOUT_MS,
    )
    fold = page.evaluate(FOLD_JS)
    assert fold["projections"] <= fold["height"] and fold["tabs"] <= fold["height"], fold
    page.click(f'input[id="{session.controls.preset._impl.uuid}"]')
    page.get_by_role("option", name=START).click()
    wait(lambda: not sim.settings.extension, what="back to the S-turn")


def screen_points(points: np.ndarray, cam) -> np.ndarray:
    """Normalised screen coordinates (x right, y up, both in [-1, 1] inside) of ``points``."""
    position = np.asarray(cam.position, float)
    forward = np.asarray(cam.look_at, float) - position
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, np.asarray(cam.up_direction, float))
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    rel = np.asarray(points, float) - position
    depth = rel @ forward
    tan_v = math.tan(0.5 * cam.fov)
    return np.stack(
        [(rel @ right) / (depth * tan_v * cam.aspect), (rel @ up) / (depth * tan_v)], axis=1
    )


def test_look_along_x_keeps_the_sphere_off_the_fiber(hands) -> None:
    page, session = hands.page("desktop")
    client = session.clients()[0]
    page.get_by_role("button", name="X", exact=True).click()
    wait(lambda: session._view_axis.get(client.client_id) == "X", what="the view along X")
    time.sleep(1.0)  # the browser reports its camera
    cam = client.camera
    frame = session.sim.frame()
    beads = screen_points(frame.positions - frame.r_cm, cam)
    centre = screen_points(session.scene.sphere_centre[None, :], cam)[0]
    # the sphere's disk on screen (its radius at its depth) misses every bead
    edge = screen_points(
        (session.scene.sphere_centre + SPHERE_RADIUS * np.asarray(cam.up_direction))[None, :], cam
    )[0]
    radius = float(np.hypot(*(edge - centre)))
    gaps = np.hypot(*(beads - centre).T)
    assert gaps.min() > radius, (gaps.min(), radius)
    assert np.all(np.abs(beads) <= 1.0) and np.all(np.abs(centre) + radius <= 1.0)
    page.get_by_role("button", name="Reset view").click()
    wait(lambda: session._view_axis.get(client.client_id) == "reset", what="the start view")


def test_tablet_panel_beside_the_scene_and_everything_in_view(hands) -> None:
    page, session = hands.page("tablet")
    client = session.clients()[0]
    canvas = rect(page, "canvas")
    play = page.get_by_role("button", name=re.compile("Pause|Play")).bounding_box()
    assert canvas["right"] <= play["x"] + 2  # the panel does not cover the view
    assert canvas["left"] >= 0 and canvas["bottom"] <= 1024
    time.sleep(1.0)
    cam = client.camera
    # the sphere and its label's room (app.camera.LABEL_ROOM) inside the picture
    from app.camera import content_box

    lo, hi = content_box(session.scene.half_length, session.scene.sphere_beside)
    corners = np.array(
        [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    )
    assert np.all(
        in_view(corners, cam.position, cam.look_at, cam.up_direction, cam.fov, cam.aspect)
    )


SHEET_JS = """() => {
  const sheet = [...document.querySelectorAll('div')].find(
    (d) => getComputedStyle(d).position === 'fixed' && d.querySelector('table.fs-readout'));
  const r = sheet.getBoundingClientRect();
  const c = document.querySelector('canvas').getBoundingClientRect();
  return {sheet: {left: r.left, top: r.top, right: r.right, bottom: r.bottom},
          canvas: {left: c.left, top: c.top, right: c.right, bottom: c.bottom},
          width: window.innerWidth, height: window.innerHeight};
}"""


def test_phone_sheet_leaves_the_scene_visible_and_collapsing_reframes(hands) -> None:
    page, session = hands.page("phone")
    client = session.clients()[0]
    box_ = page.evaluate(SHEET_JS)
    sheet, canvas, h = box_["sheet"], box_["canvas"], box_["height"]
    assert canvas["bottom"] <= sheet["top"] + 1, box_  # the sheet covers none of the scene
    assert canvas["bottom"] - canvas["top"] >= 0.5 * h, box_
    assert sheet["left"] <= 0.5 and sheet["right"] >= box_["width"] - 0.5, box_
    assert sheet["bottom"] <= h + 0.5, box_
    aspect = (canvas["right"] - canvas["left"]) / (canvas["bottom"] - canvas["top"])
    wait(lambda: abs(client.camera.aspect / aspect - 1) < 0.05, what="the camera's aspect")
    wait(
        lambda: abs(session._fit_aspect.get(client.client_id, 0) / aspect - 1) < 0.1,
        what="the scene framed for the visible view",
    )
    # collapse the sheet (its handle): the view grows and the scene is framed again
    page.mouse.click(sheet["left"] + 0.5 * (sheet["right"] - sheet["left"]), sheet["top"] + 20)
    page.wait_for_function(
        "(h) => document.querySelector('canvas').getBoundingClientRect().height > 0.85 * h",
        arg=h,
        timeout=TIMEOUT_MS,
    )
    canvas = page.evaluate(SHEET_JS)["canvas"]
    aspect = (canvas["right"] - canvas["left"]) / (canvas["bottom"] - canvas["top"])
    wait(
        lambda: abs(session._fit_aspect.get(client.client_id, 0) / aspect - 1) < 0.1,
        timeout=30,
        what="the scene framed again after collapsing",
    )


# Item 6: words -------------------------------------------------------------------------


def test_words_in_readouts_notices_scene_and_help(hands) -> None:
    page, session = hands.page("desktop")
    sim = session.sim
    enter(page, LABELS["kb_number"], "10000")
    wait(lambda: sim.settings.bending_stiffness == 10000.0, what="k_b* = 10000")
    page.wait_for_function(
        "document.querySelector('table.fs-readout').innerText.includes('10000, 0.667')",
        timeout=TIMEOUT_MS,
    )
    assert "e+0" not in page.inner_text("table.fs-readout")
    assert notice(page) == "applied while it runs: bending stiffness (k_b*) = 10000"
    assert readout(page, "hydrodynamic interactions") == "off (free-draining, the paper's)"
    # the extensional flows: nothing turns, the scene and the Step button say so
    page.click(f'input[id="{session.controls.preset._impl.uuid}"]')
    page.get_by_role("option", name=BUCKLING_PRESET).click()
    wait(lambda: sim.settings.extension, what="the buckling example")
    page.get_by_role("button", name="Step (0.25 strain)").wait_for(timeout=TIMEOUT_MS)
    label = "(n) => window.__viserSceneTree.getState()[n]?.message?.props?.text"
    page.wait_for_function(f"({label})('/axes/label_y') === 'Y squeezed'", timeout=TIMEOUT_MS)
    assert page.evaluate(label, "/axes/label_z") == "Z unchanged"
    assert "Jeffery" not in page.evaluate(label, "/orient/label")
    speed_hint = session.controls.speed.hint
    assert "extensional" in speed_hint
    page.click(f'input[id="{session.controls.preset._impl.uuid}"]')
    page.get_by_role("option", name=START).click()
    wait(lambda: not sim.settings.extension, what="back to the S-turn")
    page.get_by_role("button", name="Step (1/40 turn)").wait_for(timeout=TIMEOUT_MS)
    assert page.evaluate(label, "/axes/label_y") == "Y gradient"
    # the Help tab explains all four flows, the interactions, buckling and extension
    page.get_by_role("tab", name="Help").click()
    page.wait_for_function(
        "document.body.innerText.includes('Hydrodynamic interactions')", timeout=TIMEOUT_MS
    )
    text = page_text(page)
    for words in ("planar extension", "uniaxial extension", "parabolic", "buckl", "1 strain"):
        assert words in text, words
    page.get_by_role("tab", name="Controls").click()


# Item 8: the pole vault ----------------------------------------------------------------


def test_pole_vault_seen_from_the_side_with_the_wall_distance_plotted(hands) -> None:
    page, session = hands.page("desktop")
    sim = session.sim
    client = session.clients()[0]
    name = next(k for k in PRESETS if k.startswith("pole-vault"))
    page.click(f'input[id="{session.controls.preset._impl.uuid}"]')
    page.get_by_role("option", name=name).click()
    wait(lambda: sim.settings.wall, what="the pole-vault example")
    wait(lambda: session._view_axis.get(client.client_id) == "Z", what="the view from the side")
    page.wait_for_function(
        "document.body.innerText.includes('centre of mass from the wall')", timeout=TIMEOUT_MS
    )
    # it vaults: the plotted distance rises well above the start
    wait(
        lambda: (lambda d: d.size > 0 and d.max() - d[0] > 2.0)(wall_distance_series(sim)[1]),
        timeout=120,
        what="the vault",
    )
    page.click(f'input[id="{session.controls.preset._impl.uuid}"]')
    page.get_by_role("option", name=START).click()
    wait(lambda: not sim.settings.wall, what="back to the S-turn")


def test_the_wall_push_range_changes_how_high_it_vaults() -> None:
    name = next(k for k in PRESETS if k.startswith("pole-vault"))
    highest = {}
    for shift in (0.05, 0.5):
        sim = Simulation(PRESETS[name].with_changes(wall_shift=shift))
        sim.advance_time(80.0)
        _, d = wall_distance_series(sim)
        assert d.max() - d[0] > 3.0  # the vault
        highest[shift] = d.max()
    # the wider push range throws it higher (measured 8.86 and 9.11): shown in the plot
    assert highest[0.5] - highest[0.05] > 0.1, highest


# Item 10: the public API only ------------------------------------------------------------


def test_the_app_uses_no_viser_internals_and_the_floor_has_add_command() -> None:
    for path in (ROOT / "app").glob("*.py"):
        text = path.read_text(encoding="utf-8")
        for internal in ("RunJavascriptMessage", "_websock_interface", "__viserMutable"):
            assert internal not in text, (path.name, internal)
    floor = re.search(r'"viser>=([0-9.]+)"', (ROOT / "pyproject.toml").read_text())
    assert floor is not None
    assert tuple(int(x) for x in floor.group(1).split(".")) >= (1, 1, 1)
    assert hasattr(viser.GuiApi, "add_command")


# Items 7, 9, 11: the app's own process --------------------------------------------------


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_the_app_process_warms_up_exports_quietly_and_moves_soon(hands, tmp_path) -> None:
    """``python -m app``: the first moving frame after the page opens (item 11, measured
    and printed; the interactions' kernels are warmed only after it), the first switch to
    hydrodynamic interactions does not freeze the fiber (item 7), and the HTML recording
    prints nothing to the app's terminal (item 9)."""
    port = _free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "app", "--port", str(port), "--export-dir", str(tmp_path)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(proc.stdout or []), daemon=True)
    reader.start()
    try:
        wait(lambda: any("fibersim app at" in x for x in lines), timeout=120, what="serving")
        # item 11: a real page, from goto to the first frame that moves
        page = hands.ctx.new_page()  # the module's browser (one Playwright per process)
        try:
            page.set_viewport_size({"width": 1280, "height": 720})
            start = time.perf_counter()
            page.goto(f"http://127.0.0.1:{port}", wait_until="domcontentloaded")
            page.wait_for_function(
                f"window.__viserSceneTree?.getState()['{FIBER_NODE}'] !== undefined",
                timeout=TIMEOUT_MS,
                polling=20,
            )
            first = page.evaluate(
                f"Array.from(window.__viserSceneTree.getState()['{FIBER_NODE}']"
                ".message.props.batched_positions.slice(0, 6)).join(',')"
            )
            page.wait_for_function(
                f"(old) => Array.from(window.__viserSceneTree.getState()['{FIBER_NODE}']"
                ".message.props.batched_positions.slice(0, 6)).join(',') !== old",
                arg=first,
                timeout=TIMEOUT_MS,
                polling=20,
            )
            moving = time.perf_counter() - start
            print(
                f"first moving frame {moving:.2f} s after page.goto "
                f"(load {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)"
            )
            # the Help text follows the fiber (deferred), it is not lost
            page.get_by_role("tab", name="Help").click()
            page.wait_for_function(
                "document.body.innerText.includes('What am I seeing?')", timeout=TIMEOUT_MS
            )
        finally:
            page.close()
        # item 7: a visitor switches the interactions on: the fiber keeps moving
        client = HeadlessClient(port)
        try:
            client.wait_for(lambda: len(client.frame_times) > 30, 60, "frames")
            time.sleep(3.0)  # the warm-up runs behind the first frames
            switched = time.perf_counter()
            client.set_value(LABELS["hydrodynamics"], "on (Rotne-Prager-Yamakawa)")
            client.wait_for(
                lambda: "on (Rotne-Prager-Yamakawa)" in client.texts(), 30, "the readout"
            )
            time.sleep(2.0)
            times = np.array([t for t in client.frame_times if t >= switched - 0.5])
            gap = float(np.diff(times).max())
            print(f"largest frame gap after the first switch to the interactions: {gap:.2f} s")
            assert gap < 2.5, gap  # main: 5-8 s frozen
            # item 9: the HTML recording, exported from the page, prints nothing
            printed = len(lines)
            client.click("Recording of the last periods (HTML)")
            wait(lambda: any(tmp_path.rglob("*.html")), timeout=120, what="the recording file")
            time.sleep(1.0)
        finally:
            client.close()
        after = "".join(lines[printed:])
        # no second banner, no "(viser) Server stopped" (a closed tab's "(viser) Connection
        # closed" line is the live server's own and may come late)
        assert "Server stopped" not in after and "Websocket" not in after, after
        assert "HTTP" not in after, after
        assert "".join(lines).count("Websocket") == 1  # one banner: the app's own
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()

"""The GUI of one session: small per-tab builders, each callback beside its widget.

``Controls`` builds the panel on any viser ``GuiApi`` (the server's, shared by every
browser, or one client's ``client.gui``). Callbacks never touch the simulation: they
queue commands (``Simulation.submit*``); the frame loop applies them between steps.

Paired controls (a log slider and the exact number box; the C0 slider and its text
box) keep the exact value in the box; the slider is a view of it.

The parameters' widgets are built from their declarations (``app.presets.CONTROLS``, from
``fibersim.parameters.TABLE``): one builder per widget kind (``_build_control``), in the
table's order; ``inputs()`` and ``show_settings`` walk the same list.
"""

from __future__ import annotations

import math
import threading
import weakref
from collections.abc import Callable
from typing import Any, TypeVar

import viser

from fibersim.parameters import AppControl, Parameter
from fibersim.science.orbits import fmt_orbit

from .panels import help_markdown, stylesheet_html
from .presets import (
    BASE_RATE,
    CONTROLS,
    EXTENSION_BASE_RATE,
    GUI_RANGES,
    PRESETS,
    RANGE_WORDS,
    SPEEDS,
    AppSettings,
    matching_preset,
)
from .sim import RPY_READY, Simulation, step_label

_KB = CONTROLS["bending_stiffness"].app
assert _KB is not None and _KB.low is not None and _KB.high is not None and _KB.step is not None
KB_SLIDER = (math.log10(_KB.low), math.log10(_KB.high), _KB.step)
"""log10 k_b* slider: 10 to 10 000 (the paper's 10 to 2500 and beyond), 2.3 % per step."""
_C0 = CONTROLS["orbit_constant"].app
assert _C0 is not None and _C0.step is not None
C0_SLIDER_STEP = _C0.step
CUSTOM = "custom (your own settings)"
"""What the example dropdown shows when the settings are no preset's."""
PRESET_PLACEHOLDER = CUSTOM


def _app(p: Parameter) -> AppControl:
    assert p.app is not None
    return p.app


_T = TypeVar("_T")


def _set_value(handle: viser.GuiInputHandle[_T], value: _T) -> None:
    """``handle.value = value`` (sent to the browsers), the one place mypy is told that
    the property is writable."""
    # viser defines the value setter apart from its getter, so mypy sees it read-only
    handle.value = value  # type: ignore[misc]


LABELS = {"step": step_label(False), "preset": "example case (preset)", "speed": "speed"}
for _p in CONTROLS.values():
    LABELS[_app(_p).handle] = _app(_p).label
    if _app(_p).handle2:
        LABELS[_app(_p).handle2] = _app(_p).label2
"""The labels of the controls (tests and headless clients find widgets by label); those of
the parameters' controls come from ``fibersim.parameters.TABLE``."""
FLOW_LABELS = dict(_app(CONTROLS["flow"]).choices)
HYDRODYNAMICS_LABELS = dict(_app(CONTROLS["hydrodynamics"]).choices)
"""The interactions dropdown's entries and the ``AppSettings.hydrodynamics`` each sets."""


def hydrodynamics_label(value: str) -> str:
    """The dropdown entry of an ``AppSettings.hydrodynamics`` value."""
    return next(k for k, v in HYDRODYNAMICS_LABELS.items() if v == value)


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


KEYS_TEXT = "Keys: **Space** play/pause, **right arrow** step, **R** reset."
PANEL_WIDTH = 340
"""Pixels of the docked control panel: a 768-pixel tablet keeps 428 for the 3-D view."""
HOTKEYS = (
    ("play", "Play / pause", "space"),
    ("step", "Step", "arrowright"),
    ("reset", "Reset", "R"),
)
"""The keys (viser's command palette, ``GuiApi.add_command(hotkey=...)``): ignored while
the focus is in a text box."""


def preset_name(s: AppSettings) -> str:
    """The preset whose values ``s`` has (the speed is the viewer's), else ``CUSTOM``."""
    return matching_preset(s) or CUSTOM


def flow_label(flow: str) -> str:
    return next(k for k, v in FLOW_LABELS.items() if v == flow)


def _choice_label(c: AppControl, value: str) -> str:
    """The dropdown entry of ``value``."""
    return next(label for label, v in c.choices if v == value)


def _shown(c: AppControl, value: Any) -> Any:
    """What a slider shows of ``value``: rounded to ``c.digits`` decimals if declared."""
    return round(value, c.digits) if c.digits is not None else value


TYPED_HINT = "; applied when you press Enter (or use another control)"


def fmt_typed(x: float) -> str:
    """A number as an exact box shows it: ``50``, ``2500``, ``10000``, ``0.5`` (never
    ``1e+04``)."""
    if math.isinf(x):
        return "inf"
    return f"{x:.10g}" if abs(x) < 1e10 else f"{x:g}"


class TypedBox:
    """A text box whose value applies when the person has finished typing.

    viser sends every keystroke; a box that applied (and, refused, rewrote) each one ran
    values nobody typed ("5" on the way to "50") and reset the box under the person's
    fingers. Here a keystroke from a browser is only a draft: it applies on Enter (the box
    sits in a viser form, whose submit Enter sends) or when the person leaves the box for
    another control of the panel (``Controls`` applies the drafts before any other
    control's action). The box is never written to while its draft is pending. A value
    set from Python (a slider following, a preset, the tests) applies at once.

    Parameters
    ----------
    gui : viser.GuiApi
    label, initial, hint : str
    commit : Callable[[str], None]
        Called with the finished text (any thread).
    """

    def __init__(
        self, gui: viser.GuiApi, label: str, initial: str, hint: str, commit: Callable[[str], None]
    ) -> None:
        self.commit = commit
        self.form = gui.add_form(None)  # no header: a form only for Enter
        with self.form:
            self.handle = gui.add_text(label, initial, hint=hint)
        self.pending = False
        self._lock = threading.Lock()
        self.handle.on_update(self._typed)
        self.form.on_submit(lambda _: self.finish(force=True))

    def _typed(self, event: Any) -> None:
        if event.client is None:  # set from Python: at once
            with self._lock:
                self.pending = False
            self.commit(self.handle.value)
            return
        with self._lock:
            self.pending = True

    def finish(self, force: bool = False) -> None:
        """Apply the box if it holds a draft (Enter: ``force``, always)."""
        with self._lock:
            if not (self.pending or force):
                return
            self.pending = False
        self.commit(self.handle.value)


_PREPARED: weakref.WeakSet[viser.GuiApi] = weakref.WeakSet()


def prepare_panel(gui: viser.GuiApi) -> None:
    """The panel's theme, docked at the right edge with its width (the panel never covers
    the 3-D view on small screens), the stylesheet and the first line; once per panel.

    A new tab gets this before the fiber (``app.visitors``): the 3-D view then has its
    final shape when the fiber is first framed, and the panel shows the app's first line
    rather than viser's own developer panel until the controls follow."""
    if gui in _PREPARED:
        return
    _PREPARED.add(gui)
    gui.configure_theme(
        control_width="medium", dark_mode=False, show_logo=False, show_share_button=False
    )
    gui.main_panel.dock_right()
    gui.main_panel.set_width(PANEL_WIDTH)
    gui.add_html(stylesheet_html())
    gui.add_markdown("**fibersim**: a flexible fiber in a flow (see *Help*).")


class Controls:
    """Every widget of one session and its callback.

    Parameters
    ----------
    gui : viser.GuiApi
        ``server.gui`` (one panel for every browser) or ``client.gui`` (one browser).
    sim : Simulation
    view : object
        What the *View* folder drives: ``look_along(axis, client)``,
        ``set_sphere(visible)``, ``set_projections(visible)``.
    readouts : object
        Adds its panels where the layout wants them: ``add_summary(gui)`` (above the
        tabs) and ``add_orbit_plots(gui)`` (the *Orbit plots* tab).
    export : Callable[[str, viser.ClientHandle | None], Any]
        Called with the export kind (``h5``, ``csv``, ``png``, ``html``) and the client.
    export_dir : str
        Shown in the *Export* tab.
    read_only : bool
        A watcher's controls: they show the values that run and do not act.
    """

    def __init__(
        self,
        gui: viser.GuiApi,
        sim: Simulation,
        view: Any,
        readouts: Any,
        export: Callable[[str, viser.ClientHandle | None], Any],
        export_dir: str,
        read_only: bool = False,
    ) -> None:
        self.gui = gui
        self.sim = sim
        self.view = view
        self.export = export
        self.read_only = read_only
        prepare_panel(gui)
        self.banner = gui.add_markdown("")
        """Who controls this page (presenter mode, a full server); empty otherwise."""
        self._build_run()  # first: run controls and examples, before the readouts
        readouts.add_summary(gui)
        tabs = gui.add_tab_group()
        self.tabs = tabs
        with tabs.add_tab("Controls"):
            self.hidden_note = gui.add_markdown(
                "*The values are hidden while an exercise case plays (see the Exercise tab).*",
                visible=False,
            )
            self.live_folder = gui.add_folder("Change while it runs")
            with self.live_folder:
                self._build_live()
            self.restart_folder = gui.add_folder("Start again with (restarts the fiber)")
            with self.restart_folder:
                self._build_restart()
            with gui.add_folder("View"):
                self._build_view()
        with tabs.add_tab("Orbit plots"):
            readouts.add_orbit_plots(gui)
        with tabs.add_tab("Export"):
            self._build_export(export_dir)
        self.exercise_tab = tabs.add_tab("Exercise")
        with tabs.add_tab("Help"):
            # filled after the first second of frames (``fill_deferred``): the longest
            # text of the page, which the browser would otherwise lay out before the fiber
            self.help = gui.add_markdown("*(the help text follows in a moment)*")
        self.set_read_only(read_only)
        self.install_keys()

    def fill_deferred(self) -> None:
        """Send what the first frames need not wait for (the frame loop calls it once)."""
        self.help.content = help_markdown()

    # Keys: viser's command palette (public API), the same actions as the buttons ------
    def install_keys(self) -> None:
        """Space play/pause, right arrow one step, R reset (``GuiApi.add_command`` with a
        hotkey; viser ignores them while a text box has the focus)."""
        self.commands: list[Any] = []
        for action, label, key in HOTKEYS:
            command = self.gui.add_command(label, hotkey=key)  # type: ignore[arg-type]
            command.on_trigger(self._trigger(action))
            self.commands.append(command)

    def _trigger(self, action: str) -> Callable[[Any], None]:
        """The callback of one key: its button's action (Space toggles)."""
        return lambda _: self._action("toggle" if action == "play" else action)

    # What the callbacks do: queue a command (never for a read-only view) -------------
    def _submit(self, **changes: Any) -> None:
        if not self.read_only:
            self.finish_typing()
            self.sim.submit(**changes)

    def _action(self, action: str) -> None:
        if not self.read_only:
            self.finish_typing()
            self.sim.submit_action(action)

    def _preset(self, name: str) -> None:
        if not self.read_only:
            self.sim.submit_preset(name)

    def finish_typing(self) -> None:
        """The person left a box with a draft for another control: apply the draft first
        (viser 1.1.1 reports no blur; the drafts' own commits come through here too, and
        find nothing pending)."""
        for box in (getattr(self, "kb_box", None), getattr(self, "c0_box", None)):
            if box is not None:
                box.finish()

    def inputs(self) -> list[Any]:
        """The widgets that change the simulation (disabled in a read-only view)."""
        handles = [
            getattr(self, h)
            for p in CONTROLS.values()
            for h in (_app(p).handle, _app(p).handle2)
            if h
        ]
        return [
            self.play_button,
            self.step_button,
            self.reset_button,
            self.speed,
            self.preset,
            *handles,
            self.sphere_box,
        ]

    def set_read_only(self, read_only: bool) -> None:
        self.read_only = read_only
        for handle in self.inputs():
            handle.disabled = read_only

    # Run: play/pause, step, reset, speed, presets -------------------------------
    def _build_run(self) -> None:
        gui, s = self.gui, self.sim.settings
        self.play_button = gui.add_button(
            "Pause", icon=viser.Icon.PLAYER_PAUSE, hint="stop or go on (key: Space)"
        )
        self.play_button.on_click(lambda _: self._action("toggle"))
        self.step_button = gui.add_button(
            LABELS["step"],
            icon=viser.Icon.PLAYER_TRACK_NEXT,
            hint="move on a little, then stop (key: right arrow)",
        )
        self.step_button.on_click(lambda _: self._action("step"))
        self.reset_button = gui.add_button(
            "Reset", icon=viser.Icon.REFRESH, hint="start the fiber again, straight (key: R)"
        )
        self.reset_button.on_click(lambda _: self._action("reset"))
        self.keys_help = gui.add_markdown(KEYS_TEXT)
        # the three run buttons in one row (their wrappers side by side): 100 pixels of
        # panel height for the readouts and projections (1280 x 720, issue 23)
        widths = ((self.play_button, 26), (self.step_button, 44), (self.reset_button, 26))
        gui.add_html(
            "<style>"
            + "".join(
                f'div:has(> button[id="{b._impl.uuid}"]) {{ display: inline-block; '
                f"vertical-align: top; margin: 0 2px !important; width: calc({w}% - 4px); }}"
                for b, w in widths
            )
            + "</style>"
        )

        speed_label = min(SPEEDS, key=lambda k: abs(SPEEDS[k] - s.speed))
        self.speed = gui.add_dropdown(
            LABELS["speed"],
            tuple(SPEEDS),
            initial_value=speed_label,
            hint=f"how fast time runs: x1 = {BASE_RATE:g} time units (strain) per second in "
            f"shear, one turn in ~10 s; {EXTENSION_BASE_RATE:g} strain unit per second in the "
            "extensional flows",
        )
        self.speed.on_update(lambda _: self._submit(speed=SPEEDS[self.speed.value]))

        self._showing_preset = False
        self.preset = gui.add_dropdown(
            LABELS["preset"],
            (CUSTOM, *PRESETS),
            initial_value=preset_name(s),
            hint="load one of the paper's cases with its exact values; Reset starts it again",
        )

        @self.preset.on_update
        def _(event: Any) -> None:
            name = self.preset.value
            if self._showing_preset or self.read_only:
                return
            if name not in PRESETS:
                return
            self._preset(name)
            self.show_settings(PRESETS[name])
            self.show_preset(PRESETS[name])
            if PRESETS[name].wall:  # the wall seen from the side: the vault is a rise
                self.view.look_along("Z", event.client)

    # Live: applied at once (the model is swapped, the state kept) ----------------
    def _build_live(self) -> None:
        for p in CONTROLS.values():
            if _app(p).live:
                self._build_control(p)

    # Restart: the fiber starts again from its straight initial state -------------
    def _build_restart(self) -> None:
        gui = self.gui
        gui.add_markdown("*Changing these starts the fiber again, straight.*")
        for p in CONTROLS.values():
            if not _app(p).live:
                self._build_control(p)
        # the sliders' own number boxes would show u = C0/(1+C0) and log10 k_b*: hide
        # them, the exact boxes beside show what the sliders control
        self.slider_css = gui.add_html(
            "<style>"
            + "".join(
                f'[id="{h._impl.uuid}"] ~ div {{ display: none; }}'
                for h in (self.kb_slider, self.c0_slider)
            )
            + "</style>"
        )

    def _build_control(self, p: Parameter) -> None:
        """The widget of one parameter's control (``p.app``) and its callback beside it."""
        c, value = _app(p), getattr(self.sim.settings, _app(p).setting)
        if c.widget == "log-slider":
            self._build_log_slider(c, value)
            return
        if c.widget == "orbit-slider":
            self._build_orbit_slider(c, value)
            return
        gui, setting = self.gui, c.setting
        handle: viser.GuiInputHandle[Any]
        if c.widget == "slider":
            assert c.low is not None and c.high is not None and c.step is not None  # declared
            convert: Callable[[Any], Any] = int if p.type is int else float
            handle = gui.add_slider(c.label, c.low, c.high, c.step, _shown(c, value), hint=c.hint)
        elif c.widget == "checkbox":
            convert = bool
            handle = gui.add_checkbox(c.label, value, hint=c.hint)
        elif c.widget == "dropdown":
            entries = dict(c.choices)
            convert = entries.__getitem__
            handle = gui.add_dropdown(
                c.label, tuple(entries), initial_value=_choice_label(c, value), hint=c.hint
            )
        else:
            raise ValueError(f"unknown widget {c.widget!r} of control {setting!r}")
        setattr(self, c.handle, handle)
        handle.on_update(lambda _: self._submit(**{setting: convert(handle.value)}))
        if setting == "hydrodynamics":
            self._build_rpy_note(handle)

    def _build_rpy_note(self, handle: viser.GuiInputHandle[Any]) -> None:
        """A line under the interactions dropdown while their kernels load (the server
        warms them after it starts serving; a switch before that pauses the fiber)."""
        self.rpy_note = self.gui.add_markdown(
            "*Switching on the interactions: loading their kernels, the fiber waits a few "
            "seconds (only the first time) ...*",
            visible=False,
        )

        def changed(_: Any) -> None:
            if HYDRODYNAMICS_LABELS.get(handle.value) != "rpy" or RPY_READY.is_set():
                return
            if self.rpy_note.visible:  # shown, and a thread waits to hide it
                return
            self.rpy_note.visible = True

            def hide() -> None:
                RPY_READY.wait(600.0)
                self.rpy_note.visible = False

            threading.Thread(target=hide, daemon=True, name="fibersim-rpy-note").start()

        handle.on_update(changed)

    def _build_log_slider(self, c: AppControl, value: float) -> None:
        """A log10 slider (a view) and the exact number box beside it (what is submitted)."""
        gui = self.gui
        lo, hi, step = KB_SLIDER
        self.kb_slider = gui.add_slider(
            c.label,
            lo,
            hi,
            step,
            initial_value=round(math.log10(value), 2),
            marks=tuple((float(e), f"{10**e:g}") for e in range(math.ceil(lo), math.floor(hi) + 1)),
            hint=c.hint,
        )

        @self.kb_slider.on_update
        def _(_: Any) -> None:  # the slider is a view of the exact value in the box
            value = float(self.kb_slider.value)
            try:
                k = float(self.kb_number.value)
            except ValueError:  # a refused text: the slider's value replaces it
                k = -1.0
            if k > 0 and abs(math.log10(k) - value) <= 0.5005 * KB_SLIDER[2]:
                return  # already consistent (the box was set, then the slider followed)
            _set_value(self.kb_number, fmt_typed(round_sig(10.0**value, 3)))

        self.kb_box = TypedBox(
            gui, c.label2, fmt_typed(value), c.hint2 + TYPED_HINT, self._commit_kb
        )
        self.kb_number = self.kb_box.handle

    def _commit_kb(self, text: str) -> None:
        """The exact k_b* box, finished: submit it (the simulation validates, refuses with a
        message that stays), and move the slider to it."""
        setting = "bending_stiffness"
        try:
            k = float(str(text).strip())
        except ValueError:
            lo, hi = GUI_RANGES[setting]
            self._refuse(
                f"{RANGE_WORDS[setting]} must be a number from {lo:g} to {hi:g}; "
                f"{str(text).strip()!r} was refused"
            )
            return
        lo, hi = GUI_RANGES[setting]
        if not lo <= k <= hi:  # refused in the words typed (not fibersim's joint list)
            self._refuse(
                f"{RANGE_WORDS[setting]} must be between {lo:g} and {hi:g} in this app; "
                f"{str(text).strip()} was refused"
            )
            return
        self._submit(**{setting: k})
        u = min(max(round(math.log10(k), 2), KB_SLIDER[0]), KB_SLIDER[1])
        if abs(self.kb_slider.value - u) > 1e-9:
            _set_value(self.kb_slider, u)

    def _refuse(self, message: str) -> None:
        if not self.read_only:
            self.sim.submit_refusal(message)

    def _build_orbit_slider(self, c: AppControl, value: float) -> None:
        """A slider of ``C0/(1+C0)`` (a view) and the exact text box beside it ("inf")."""
        gui = self.gui
        self.c0_slider = gui.add_slider(
            c.label,
            0.0,
            1.0,
            C0_SLIDER_STEP,
            round(c0_to_slider(value), 3),
            marks=((0.0, "0"), (1 / 11, "0.1"), (1 / 3, "0.5"), (0.5, "1"), (1.0, "inf")),
            hint=c.hint,
        )

        @self.c0_slider.on_update
        def _(_: Any) -> None:  # the slider is a view of the exact value in the text box
            u = float(self.c0_slider.value)
            try:
                if abs(c0_to_slider(parse_c0(self.c0_text.value)) - u) <= 0.5005 * C0_SLIDER_STEP:
                    return
            except ValueError:
                pass
            _set_value(self.c0_text, fmt_orbit(slider_to_c0(u)))

        self.c0_box = TypedBox(
            gui, c.label2, fmt_orbit(value), c.hint2 + TYPED_HINT, self._commit_c0
        )
        self.c0_text = self.c0_box.handle

    def _commit_c0(self, text: str) -> None:
        """The C0 box, finished: a number >= 0 or inf (refused with a message otherwise)."""
        try:
            c0 = parse_c0(str(text))
        except ValueError:
            self._refuse(
                f"{RANGE_WORDS['orbit_constant']} must be a number >= 0 or inf; "
                f"{str(text).strip()!r} was refused"
            )
            return
        self._submit(orbit_constant=c0)
        u = round(c0_to_slider(c0), 3)
        if abs(self.c0_slider.value - u) > 1e-9:
            _set_value(self.c0_slider, u)

    # View: camera and what is drawn ----------------------------------------------
    def _build_view(self) -> None:
        gui, view = self.gui, self.view
        self.view_buttons = gui.add_button_group(
            "Look along",
            ("X", "Y", "Z"),
            hint="look along the flow (X), the gradient (Y) or the vorticity axis (Z)",
        )
        self.view_buttons.on_click(lambda event: view.look_along(event.target.value, event.client))
        self.reset_view = gui.add_button(
            "Reset view",
            icon=viser.Icon.FOCUS_CENTERED,
            hint="back to the start view, the whole scene in the picture",
        )
        self.reset_view.on_click(lambda event: view.look_along("reset", event.client))
        self.sphere_box = gui.add_checkbox(
            "orientation sphere + Jeffery orbit",
            True,
            hint="where the fiber points (red) and where a rigid rod would (blue)",
        )
        self.sphere_box.on_update(
            lambda _: None if self.read_only else view.set_sphere(bool(self.sphere_box.value))
        )
        self.projection_box = gui.add_checkbox(
            "live projections", True, hint="the fiber's shadows on the XY, XZ and YZ planes"
        )
        self.projection_box.on_update(
            lambda _: view.set_projections(bool(self.projection_box.value))
        )

    # Export --------------------------------------------------------------------
    def _build_export(self, export_dir: str) -> None:
        gui, export = self.gui, self.export
        gui.add_markdown(f"Files go to your browser and to `{export_dir}`.")
        self.export_h5 = gui.add_button(
            "Trajectory (H5MD)",
            icon=viser.Icon.DOWNLOAD,
            hint="every saved frame since the last restart, for Python or fibersim",
        )
        self.export_h5.on_click(lambda event: export("h5", event.client))
        self.export_csv = gui.add_button(
            "Trajectory (CSV)",
            icon=viser.Icon.DOWNLOAD,
            hint="bead positions frame by frame, for a spreadsheet",
        )
        self.export_csv.on_click(lambda event: export("csv", event.client))
        self.export_png = gui.add_button(
            "Screenshot (PNG)",
            icon=viser.Icon.CAMERA,
            hint="a picture of the 3-D view as you see it",
        )
        self.export_png.on_click(lambda event: export("png", event.client))
        self.export_html = gui.add_button(
            "Recording of the last periods (HTML)",
            icon=viser.Icon.MOVIE,
            hint="a web page that replays the last two turns without Python, from your camera",
        )
        self.export_html.on_click(lambda event: export("html", event.client))
        self.export_glb = gui.add_button(
            "Current frame (glTF .glb)",
            icon=viser.Icon.DOWNLOAD,
            hint="the fiber now as a 3-D model coloured by bend, for Blender (File > Import > "
            "glTF 2.0)",
        )
        self.export_glb.on_click(lambda event: export("glb", event.client))
        self.export_status = gui.add_markdown("")

    # Shown state -----------------------------------------------------------------
    def show_settings(self, s: AppSettings) -> None:
        """Show ``s`` on the controls (their callbacks then submit the same values: no-ops)."""
        for p in CONTROLS.values():
            c = _app(p)
            value = getattr(s, c.setting)
            if c.widget == "log-slider":
                _set_value(self.kb_number, fmt_typed(value))
            elif c.widget == "orbit-slider":
                _set_value(self.c0_text, fmt_orbit(value))
            elif c.widget == "dropdown":
                getattr(self, c.handle).value = _choice_label(c, value)
            else:
                getattr(self, c.handle).value = _shown(c, value)

    def set_exercise_mode(self, hidden: bool) -> None:
        """Hide what would give an exercise case away: the values and the example name."""
        self.live_folder.visible = not hidden
        self.restart_folder.visible = not hidden
        self.preset.visible = not hidden
        self.hidden_note.visible = hidden

    def show_preset(self, s: AppSettings) -> None:
        """The example dropdown names the preset that runs, or ``custom`` after an edit."""
        name = preset_name(s)
        if self.preset.value != name:
            self._showing_preset = True
            try:
                _set_value(self.preset, name)
            finally:
                self._showing_preset = False

    def show_pace(self, extension: bool) -> None:
        """The Step button says what a step is in this flow (nothing turns in extension)."""
        label = step_label(extension)
        if self.step_button.label != label:
            self.step_button.label = label

    def show_playing(self, playing: bool) -> None:
        self.play_button.label = "Pause" if playing else "Play"
        self.play_button.icon = viser.Icon.PLAYER_PAUSE if playing else viser.Icon.PLAYER_PLAY

"""The app's simulation: one fiber advanced against a wall-clock budget.

This module knows nothing about viser. Data flows one way:

    GUI callback -> ``Simulation.submit(...)`` (a thread-safe queue)
    simulation thread -> ``drain()`` (apply commands between steps)
                      -> ``advance(wall_dt, max_wall)`` (``Stepper.advance_to``)
                      -> ``frame()`` (an immutable snapshot the renderer draws)

Only the simulation thread touches the ``Stepper``. Readers on other threads
(exports) take ``snapshot_history()``, a copy made under ``lock``.

Memory is bounded: the trajectory store, the crossings and the live-plot series
are ``deque``s with a fixed ``maxlen``; the Stepper's observer list is emptied
into them after every advance.
"""

from __future__ import annotations

import math
import queue
import re
import threading
import time
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np

from fibersim.integrators import SimulationError
from fibersim.model import flows, jeffery, rpy
from fibersim.model.elastic import bend_angles
from fibersim.model.fiber import FiberModel
from fibersim.model.initial import rigid_equivalent_aspect_ratio
from fibersim.parameters import ATOL_PER_RTOL, DEFAULT_RTOL
from fibersim.science.bend import bead_bend
from fibersim.science.classify import BENT_JOINT_ANGLE, CLASS_NAMES, NO_ROTATION
from fibersim.science.orbits import Crossing, OrbitSummary, summarize_orbit
from fibersim.simulate import SimulationResult, Stepper, frame_arrays

from .classview import ClassView
from .presets import (
    BASE_RATE,
    EXTENSION_BASE_RATE,
    GUI_RANGES,
    PRESETS,
    RANGE_WORDS,
    AppSettings,
)

DISPLAY_RTOL = DEFAULT_RTOL
"""Relative tolerance of the display integrator: the one default (``fibersim.parameters``),
measured to keep every frame within 0.05 bead diameters of the rtol 1e-8 frames
(``benchmarks/tolerance_study.py``, docs/INTEGRATORS.md, "Default tolerance")."""
DISPLAY_ATOL = DEFAULT_RTOL * ATOL_PER_RTOL
HISTORY_FRAMES = 5000
"""Saved frames kept for export: 50 rigid periods at 100 frames per period."""
FRAMES_PER_PERIOD = 100
CROSSINGS_KEPT = 400
"""XZ-plane crossings kept (200 periods) for the live rock-angle and period plots."""
ACTIONS = ("play", "pause", "toggle", "step", "reset")
STEP_FRACTION = 1.0 / 40.0
"""One Step advances 1/40 of the rigid Jeffery period (about 2 time units for the
standard fiber, up to ~40 degrees of a flip): a change a student can see."""
EXTENSION_TIME_SCALE = 10.0
"""The extensional flows' stand-in for a rigid period [strain]: frames every 1/100 of it,
a Step 1/40 of it (growth and alignment rates there are ~1-3 per strain unit)."""
REFUSED = "not applied: "
"""How a refusal notice starts (it stays until the next valid change)."""
RPY_READY = threading.Event()
"""Set once the hydrodynamic-interaction kernels have run in this process (``warm_rpy``,
or a session that switched them on): before that, a first switch waits for numba."""


def step_label(extension: bool) -> str:
    """The Step button: a fortieth of a turn in shear; in the extensional flows, where
    nothing turns, the strain it advances."""
    if extension:
        return f"Step ({STEP_FRACTION * EXTENSION_TIME_SCALE:g} strain)"
    return "Step (1/40 turn)"


def in_words(message: str) -> str:
    """``message`` with the settings' field names (``bending_stiffness``) in words
    (``bending stiffness (k_b*)``)."""
    for name in sorted(RANGE_WORDS, key=len, reverse=True):
        if "_" in name:
            message = re.sub(rf"\b{name}\b", RANGE_WORDS[name], message)
    return message


def change_words(settings: AppSettings, names: list[str]) -> str:
    """``bending stiffness (k_b*) = 50, beads (N) = 20``: what changed, in words."""
    parts = []
    for name in names:
        value = getattr(settings, name)
        shown = f"{value:.6g}" if isinstance(value, float) else str(value)
        parts.append(f"{RANGE_WORDS.get(name, name)} = {shown}")
    return ", ".join(parts)


MIN_CLASSIFY_BEADS = 3
"""The classifier needs at least three beads (one joint between two bonds)."""


def label_in_words(code: str | None) -> str:
    """The class of motion for people: ``"pure S-turn (3C1)"``; ``"undecided"``."""
    if code is None:
        return "undecided (the classifier is not sure)"
    return f"{CLASS_NAMES[code]} ({code})" if code in CLASS_NAMES else str(code)


def display_rigid_ratio(model: Any) -> float:
    """The rigid chain's equivalent aspect ratio the readouts and the pace use: the closed
    form free-draining, the rigid chain's own RPY mobility problem with interactions (its
    period is longer: 85.1 against 80.5 for the standard fiber, docs/VALIDATION.md)."""
    fiber = model.fiber
    if model.hydrodynamics == "rpy":
        return rpy.rigid_equivalent_aspect_ratio(fiber.beads, fiber.spacing)
    return rigid_equivalent_aspect_ratio(fiber)


def display_method(settings: AppSettings) -> tuple[str, float, float]:
    """Integrator, ``rtol`` and ``atol`` used for the live display.

    The Rosenbrock-W method ``ros34pw2`` is stable at every stiffness, and with
    ``rtol = 1e-4`` it is the cheapest stable choice measured at ``k_b*`` from 10 to
    2500 (docs/APP.md). This is the one place to swap in a smarter rule (e.g.
    ``fibersim.simulate.choose_method``) later.
    """
    del settings  # the choice does not depend on the parameters yet
    return "ros34pw2", DISPLAY_RTOL, DISPLAY_ATOL


@dataclass(frozen=True)
class Frame:
    """One drawable state (everything in lab coordinates)."""

    version: int
    time: float
    strain: float
    positions: np.ndarray  # (N, 3) bead centres
    r_cm: np.ndarray  # (3,)
    bead_bend: np.ndarray  # (N,) mean bend angle of the joints next to each bead, radians
    end_to_end: np.ndarray  # (3,) unit vector p


@dataclass(frozen=True)
class AdvanceReport:
    """What one ``advance`` did: requested and achieved simulated time."""

    requested: float
    achieved: float
    reached: bool
    wall: float


@dataclass(frozen=True)
class Readouts:
    """Numbers for the readout panel."""

    time: float
    strain: float
    periods_completed: int
    last_period: float  # strain units, nan before the first full period
    apparent_orbit_constant: float  # nan before the first crossing
    rock_angles_deg: np.ndarray
    period_index: np.ndarray  # periods completed at each crossing
    periods: np.ndarray  # strain units, one per full period
    class_label: str
    method: str
    dt: float | None
    steps: int
    rigid_period: float
    equivalent_aspect_ratio: float


class Simulation:
    """The fiber, its settings, and the commands that change them.

    Parameters
    ----------
    settings : AppSettings
        Initial settings.
    history_frames : int
        Saved frames kept for export (bounded memory).
    """

    def __init__(
        self, settings: AppSettings | None = None, history_frames: int = HISTORY_FRAMES
    ) -> None:
        self.settings = settings if settings is not None else AppSettings()
        self.lock = threading.Lock()
        self._commands: queue.SimpleQueue[tuple[str, Any]] = queue.SimpleQueue()
        self.playing = True
        self.hidden = False
        """The exercise hides the parameters and the class from the readouts."""
        self.last_command = time.monotonic()
        """When a command last arrived (``time.monotonic``): idle sessions pause."""
        self.error: str | None = None
        self.notice = ""
        self.version = 0
        self.settings_version = 0
        self.resync_controls = False
        self.history: deque[tuple[float, float, int, np.ndarray]] = deque(maxlen=history_frames)
        self.crossings: deque[Crossing] = deque(maxlen=CROSSINGS_KEPT)
        self.changes: deque[tuple[float, dict[str, Any]]] = deque(maxlen=200)
        self.restarts = 0
        self.class_code: str | None = None
        """The headline class (``fibersim.science.periods``): None before it holds."""
        self._shown: tuple[float, float, np.ndarray, np.ndarray] | None = None
        """(time, strain, state) on screen and the stepper state it was interpolated in."""
        self._last_step: tuple[float, float] = (0.0, 0.0)
        """(time, strain) at the start of the stepper's last step."""
        self._restart(self.settings)

    # Commands (any thread) -------------------------------------------------
    def submit(self, **changes: Any) -> None:
        """Queue a settings change (applied by the simulation thread between steps)."""
        self.last_command = time.monotonic()
        self._commands.put(("settings", changes))

    def submit_action(self, action: str) -> None:
        """Queue ``play``, ``pause``, ``toggle``, ``step`` or ``reset``.

        A pause (or a toggle while playing) acts at once, from the calling thread: the
        running ``advance`` stops before its next integrator step, so a flip can be
        frozen where it is seen."""
        if action not in ACTIONS:
            raise ValueError(f"action must be one of {ACTIONS}, got {action!r}")
        self.last_command = time.monotonic()
        if action == "pause" or (action == "toggle" and self.playing):
            self.playing = False
            action = "pause"
        elif action == "toggle":
            action = "play"
        self._commands.put(("action", action))

    def submit_case(
        self, settings: AppSettings, state: np.ndarray | None = None, hidden: bool = True
    ) -> None:
        """Queue a restart with ``settings`` from ``state`` (None: the straight start),
        with its parameters and class ``hidden`` from the readouts (the exercise)."""
        self.last_command = time.monotonic()
        self._commands.put(("case", (settings, state, hidden)))

    def submit_refusal(self, message: str) -> None:
        """Queue a refusal found before the settings (text that is no number): shown the
        same way as the simulation's own, the controls put back to what runs."""
        self.last_command = time.monotonic()
        self._commands.put(("refused", message))

    def submit_preset(self, name: str) -> None:
        """Queue loading one of ``PRESETS`` (a restart with its exact parameters)."""
        if name not in PRESETS:
            raise ValueError(f"preset must be one of {sorted(PRESETS)}, got {name!r}")
        self.last_command = time.monotonic()
        self._commands.put(("preset", name))

    # Simulation thread -----------------------------------------------------
    def drain(self) -> None:
        """Apply every queued command: settings merged into one change, then actions."""
        changes: dict[str, Any] = {}
        actions: list[str] = []
        preset: str | None = None
        while True:
            try:
                kind, payload = self._commands.get_nowait()
            except queue.Empty:
                break
            if kind == "settings":
                changes.update(payload)
            elif kind == "case":
                settings, state, hidden = payload
                self._restart(settings, state)
                self.hidden = hidden
                self.notice = "a new case: watch it for a full turn, then name it"
                self.playing, self.resync_controls = True, True
            elif kind == "preset":
                preset, changes, actions = payload, {}, [a for a in actions if a != "reset"]
            elif kind == "refused":
                self._reject(payload)
            else:
                actions.append(payload)
        if preset is not None:
            new = PRESETS[preset].with_changes(speed=self.settings.speed)
            try:
                new = new.with_changes(**changes) if changes else new
            except (ValueError, TypeError) as exc:
                self._reject(exc)
                new = PRESETS[preset].with_changes(speed=self.settings.speed)
            self._restart(new)
            self.hidden = False
            self.notice = f"loaded preset: {preset}"
            self.playing = True
        elif changes:
            self._apply(changes)
        for action in actions:
            self._act(action)

    def _reject(self, exc: Exception | str) -> None:
        self.notice = f"{REFUSED}{in_words(str(exc))} (the fiber runs on unchanged)"
        self.resync_controls = True

    def _apply(self, changes: dict[str, Any]) -> None:
        old = self.settings
        try:
            new = old.with_changes(**changes)
        except (ValueError, TypeError) as exc:
            self._reject(exc)
            return
        changed = new.changed_fields(old)
        refused = new.out_of_range([k for k in changed if k in GUI_RANGES])
        if refused is not None:
            self._reject(refused)
            return
        if not changed:
            # the controls put back after a refusal submit what runs: that changes
            # nothing and must not clear the refusal's message
            return
        if self.notice.startswith(REFUSED):
            self.notice = ""  # a valid change clears the last refusal
        if new.needs_restart(old):
            self._restart(new)
            self.notice = f"restarted with {change_words(new, changed)} (a new start)"
            if new.channel_grown() and new.channel_height() != old.channel_height():
                self.notice += (
                    f"; the channel grew to H = {new.channel_height():g} so the "
                    f"{new.beads}-bead fiber fits between the walls"
                )
            return
        self.settings = new
        self.settings_version += 1
        self.changes.append((self.stepper.t, {k: getattr(new, k) for k in changed}))
        live = [k for k in changed if k != "speed"]
        if live:
            self._replace_model(old, new)
            self.notice = f"applied while it runs: {change_words(new, live)}"

    def _replace_model(self, old: AppSettings, new: AppSettings) -> None:
        st = self.stepper
        if new.extension != old.extension:
            self._set_pace(new)
        # the curvature's azimuth follows how the running fiber was started (straight or
        # curved), so that a curvature switched on live also bends it towards +Y
        started_curved = bool(np.any(self.config.model.fiber.intrinsic_curvature != 0))
        model = FiberModel(new.model_params(started_curved=started_curved))
        if new.flow != old.flow and not new.wall:
            # Without a wall the height of the centre of mass changes nothing in simple
            # shear, but in parabolic flow it sets the local shear rate; put the fiber
            # where that rate is 1 (the paper's parabolic runs), so periods stay comparable.
            y = st.y.copy()
            y[1] = flows.unit_rate_height(model.params.flow)
            if new.extension:  # U = G r about the origin: centre the fiber there, where the
                y[:3] = 0.0  # flow does not carry it away (only the frame changes)
            st.y = y
        method, _, _ = display_method(new)
        st.replace_model(model, method=method, dt=st.integrator.current_dt)
        self._shown = None  # the new integrator has no step to interpolate in
        self.version += 1

    def _restart(self, settings: AppSettings, state: np.ndarray | None = None) -> None:
        config = settings.run_config()
        method, rtol, atol = display_method(settings)
        model = FiberModel(config.model)
        y0 = config.initial_state() if state is None else np.array(state, dtype=float)
        # no cap on the step: the integrator's own turn limit (MAX_TURN_PER_STEP) resolves
        # the motion, and frames are interpolated (dense output), so the display costs the
        # steps the accuracy needs (docs/APP.md, "Integrator")
        stepper = Stepper(model, method, y0, rtol=rtol, atol=atol)
        with self.lock:
            self.settings = settings
            self.config = config
            self.stepper = stepper
            self.history.clear()
            self.crossings.clear()
            self.changes.clear()
            self.crossing_count = 0
            self.rigid_ratio = display_rigid_ratio(config.model)
            self.rigid_period = jeffery.period(self.rigid_ratio)
            self._set_pace(settings)
            self._next_save = 0.0
            self._shown = None
            self._last_step = (stepper.t, stepper.strain)
            self._save()
            self.error = None
            # periods and classes start again
            self.eye = ClassView(self.rigid_period, FRAMES_PER_PERIOD)
            self.class_code = None
        self.restarts += 1
        self.version += 1
        self.settings_version += 1

    def _set_pace(self, settings: AppSettings) -> None:
        """Frames, Step and speed for the flow: a rigid period in shear, the extension's
        own scale in the extensional flows (no period there)."""
        self.time_scale = EXTENSION_TIME_SCALE if settings.extension else self.rigid_period
        self.base_rate = EXTENSION_BASE_RATE if settings.extension else BASE_RATE
        self.save_every = self.time_scale / FRAMES_PER_PERIOD

    def _act(self, action: str) -> None:
        if action == "play":
            self.playing, self.error = True, None
        elif action == "pause":
            self.playing = False
        elif action == "toggle":
            self.playing = not self.playing
            if self.playing:
                self.error = None
        elif action == "reset":
            self._restart(self.settings)
            self.notice = "reset to the initial condition"
        elif action == "step":
            self.playing = False
            self.error = None
            self.advance_time(STEP_FRACTION * self.time_scale)

    def _save(self) -> None:
        st = self.stepper
        self.history.append((st.t, st.strain, st.stats.steps, st.y.copy()))
        self._next_save = st.t + self.save_every

    def _state_at(self, t: float) -> tuple[float, np.ndarray]:
        """Strain and state at ``t`` within the last step (dense output; the strain linear
        in time over the step, exact in simple shear)."""
        st = self.stepper
        t0, strain0 = self._last_step
        w = (t - t0) / (st.t - t0) if st.t > t0 else 1.0
        return strain0 + w * (st.strain - strain0), st.integrator.interpolate(t)

    def _dense_step(self) -> None:
        """One step of the integrator's own size, with the frames due within it
        interpolated: the display and the history need not end steps."""
        st = self.stepper
        t0, strain0 = st.t, st.strain
        st.step(math.inf)
        self._last_step = (t0, strain0)
        while self._next_save <= st.t * (1 + 1e-12):
            strain, y = self._state_at(self._next_save)
            with self.lock:
                self.history.append((self._next_save, strain, st.stats.steps, y))
            self._next_save += self.save_every

    def shown_state(self) -> tuple[float, float, np.ndarray]:
        """Time, strain and state of the fiber on screen: the display time, which the
        stepper's last step may have passed (interpolated within that step), or the
        stepper's own state (after a change of state or model, or an interrupted advance)."""
        st = self.stepper
        shown = self._shown
        if shown is not None and shown[3] is st.y:
            return shown[0], shown[1], shown[2]
        return st.t, st.strain, st.y

    def advance_time(
        self, sim_dt: float, max_wall: float | None = None, stepping: bool = True
    ) -> bool:
        """Advance the display time by ``sim_dt``, saving frames on the way; False if out of
        wall time, stopped by a ``SimulationError`` (then ``error`` is set and the run
        paused) or, unless ``stepping``, paused meanwhile.

        With dense output (the display method) steps keep their own size and the shown state
        and the saved frames are interpolated; otherwise steps end at frames."""
        st = self.stepper
        dense = st.integrator.dense_output
        t_target = self.shown_state()[0] + sim_dt
        start = time.perf_counter()
        reached = True
        before, self._shown = self._shown, None
        try:
            while st.t < t_target * (1 - 1e-12):
                if not self.playing and not stepping:
                    reached = False  # paused meanwhile (immediate pause)
                    break
                remaining = None if max_wall is None else max_wall - (time.perf_counter() - start)
                if remaining is not None and remaining <= 0:
                    reached = False
                    break
                if dense:
                    self._dense_step()
                    continue
                stop = min(t_target, self._next_save)
                if not st.advance_to(stop, max_wall=remaining):
                    reached = False
                    break
                if st.t >= self._next_save * (1 - 1e-12):
                    with self.lock:
                        self._save()
            if dense and reached and st.t > t_target:
                strain, y = self._state_at(t_target)
                self._shown = (t_target, strain, y, st.y)
        except SimulationError as exc:
            self.playing = False
            self.error = str(exc)
            reached = False
            self._shown = before  # the last good frame stays on screen
        self._collect_crossings()
        self.version += 1
        if reached and self.settings.hydrodynamics == "rpy":
            RPY_READY.set()  # this process has run the interactions' kernels
        return reached

    def advance(self, wall_dt: float, max_wall: float | None) -> AdvanceReport:
        """Advance by ``speed * base_rate * wall_dt`` within ``max_wall`` seconds
        (``base_rate``: ``BASE_RATE``, ``EXTENSION_BASE_RATE`` in the extensional flows).

        Never raises for an unstable fiber: a ``SimulationError`` pauses the run and
        sets ``error`` (the state stays at the last good, finite step).
        """
        if not self.playing or self.error is not None:
            return AdvanceReport(0.0, 0.0, True, 0.0)
        requested = self.settings.speed * self.base_rate * wall_dt
        t0, w0 = self.shown_state()[0], time.perf_counter()
        reached = self.advance_time(requested, max_wall, stepping=False)
        advanced = self.shown_state()[0] - t0
        return AdvanceReport(requested, advanced, reached, time.perf_counter() - w0)

    def _collect_crossings(self) -> None:
        found = self.stepper.observer.crossings
        if found:
            with self.lock:
                self.crossings.extend(found)
                self.crossing_count += len(found)
            del found[:]  # the observer only appends; emptying it keeps memory flat

    # Reading (simulation thread, or any thread under ``lock``) ---------------
    def frame(self) -> Frame:
        st = self.stepper
        t, strain, y = self.shown_state()
        conf = st.model.configuration(y)
        per_bead = bead_bend(conf.axes)
        d = conf.positions[-1] - conf.positions[0]
        return Frame(
            self.version,
            t,
            strain,
            conf.positions,
            conf.r_cm,
            per_bead,
            d / np.linalg.norm(d),
        )

    def readouts(self) -> Readouts:
        st = self.stepper
        with self.lock:
            crossings = list(self.crossings)
            total = self.crossing_count
        first_index = total - len(crossings)
        lam = np.array([c.rock_angle for c in crossings])
        strains = np.array([c.strain for c in crossings])
        periods = strains[2:] - strains[:-2] if strains.size >= 3 else np.zeros(0)
        index = (first_index + np.arange(len(crossings))) / 2.0 + 0.5
        apparent = self._apparent(lam[-1] if lam.size else None)
        shown_t, shown_strain, _ = self.shown_state()
        return Readouts(
            time=shown_t,
            strain=shown_strain,
            periods_completed=self.eye.completed,
            last_period=float(periods[-1]) if periods.size else math.nan,
            apparent_orbit_constant=apparent,
            rock_angles_deg=np.degrees(lam),
            period_index=index,
            periods=periods,
            class_label=self.class_label(),
            method=st.method,
            dt=st.integrator.current_dt,
            steps=st.stats.steps,
            rigid_period=self.rigid_period,
            equivalent_aspect_ratio=self.rigid_ratio,
        )

    def apparent_orbit_constant(self) -> float:
        """``tan(lambda_xz) / a_re`` of the last XZ crossing (NaN before the first); cheap
        enough for every display frame, unlike ``readouts``."""
        with self.lock:
            last = self.crossings[-1].rock_angle if self.crossings else None
        return self._apparent(last)

    def _apparent(self, rock_angle: float | None) -> float:
        if rock_angle is None:
            return math.nan
        if abs(rock_angle - 0.5 * math.pi) <= 1e-9:
            return math.inf
        # abs: a rock angle of -1e-16 rad (round-off at an in-plane crossing) is C = 0, and a
        # negative orbit constant is refused by jeffery.orientation downstream
        return abs(math.tan(rock_angle)) / self.rigid_ratio

    def class_label(self) -> str:
        """The class of motion: the one that holds over the recent completed periods
        (``app.classview``, docs/CLASSIFY.md "What the eye sees"), fed the saved frames."""
        if self.settings.extension:
            return self._extension_label()
        if self.settings.beads < MIN_CLASSIFY_BEADS:
            return (
                "rigid rotation as far as the classifier can tell (it needs three bead "
                "centres to see a bend; two beads have only one joint)"
            )
        with self.lock:
            frames, eye, model = list(self.history), self.eye, self.stepper.model
        try:  # the classifier is another module: show any failure in the label, never crash
            eye.feed(frames, lambda y: model.configuration(y).positions)
            code = eye.headline_code()
            self.class_code = code if code in CLASS_NAMES else None
            return eye.label()
        except Exception as exc:
            return f"classifier error: {exc}"

    def _extension_label(self) -> str:
        """The state in an extensional flow, where the classes of turns in shear do not
        apply: straight or buckled (a joint bent past the classifier's 2 degrees)."""
        self.class_code = NO_ROTATION
        bends = bend_angles(self.stepper.model.configuration(self.shown_state()[2]).axes)[0]
        largest = float(np.degrees(bends.max())) if bends.size else 0.0
        shape = "buckled" if largest > math.degrees(BENT_JOINT_ANGLE) else "straight"
        return (
            f"no rotation (extensional flow): {shape}, largest joint bend "
            f"{largest:.1f} deg, end-to-end {self.end_to_end_fraction():.2f} of the length"
        )

    def end_to_end_fraction(self) -> float:
        """End-to-end distance of the bead centres over that of the straight fiber."""
        pos = self.stepper.model.configuration(self.shown_state()[2]).positions
        straight = (self.settings.beads - 1) * self.config.model.fiber.spacing
        return float(np.linalg.norm(pos[-1] - pos[0]) / straight) if straight > 0 else 1.0

    def positions_window(self, periods: float = 1.0) -> np.ndarray:
        """Bead positions (T, N, 3) of the saved frames over the last ``periods``."""
        times, ys = self._recent(periods * self.rigid_period)
        model = self.stepper.model
        return np.array([model.configuration(y).positions for y in ys])

    def _recent(self, span: float) -> tuple[np.ndarray, list[np.ndarray]]:
        with self.lock:
            frames = list(self.history)
        if not frames:
            return np.zeros(0), []
        t_end = frames[-1][0]
        keep = [f for f in frames if f[0] >= t_end - span]
        return np.array([f[0] for f in keep]), [f[3] for f in keep]

    def snapshot_history(
        self,
    ) -> tuple[
        AppSettings,
        list[tuple[float, float, int, np.ndarray]],
        list[Crossing],
        list[tuple[float, dict[str, Any]]],
        dict[str, int],
    ]:
        """A consistent copy of what an export needs (safe from any thread)."""
        with self.lock:
            return (
                self.settings,
                list(self.history),
                list(self.crossings),
                list(self.changes),
                dict(self.stepper.stats.as_dict()),
            )


COMPILE_NOTICE_AFTER = 1.5
"""Seconds of warm-up after which ``warm_up`` says it is compiling (loading the cached
kernels takes well under a second; compiling them about a minute here,
docs/reproduce/app-startup.md)."""


def warm_up(
    settings: AppSettings, log: Any = print, notice_after: float = COMPILE_NOTICE_AFTER
) -> float:
    """Load (or, on the first start after an install, compile) the kernels the live view
    runs, by taking one display step of ``settings``; returns the seconds it took.

    Numba compiles the kernels once per machine and caches them; without this the first
    visitor would wait for that with a blank scene. A message says so while it happens
    (when it takes longer than ``notice_after`` seconds) and when it is done.
    """
    done = threading.Event()
    start = time.perf_counter()

    def notice() -> None:
        if not done.wait(notice_after):
            log(
                "compiling the simulation kernels (numba): the first start after an install "
                "takes about a minute, later starts load them from the cache ...",
                flush=True,
            )

    watcher = threading.Thread(target=notice, daemon=True, name="fibersim-compile-notice")
    watcher.start()
    try:
        sim = Simulation(settings)
        sim.advance_time(0.01 * sim.rigid_period)
        sim.frame()
    finally:
        done.set()
    elapsed = time.perf_counter() - start
    if elapsed > notice_after:
        log(f"simulation kernels ready after {elapsed:.0f} s", flush=True)
    return elapsed


def warm_rpy(settings: AppSettings | None = None) -> float:
    """Run the hydrodynamic-interaction path once (numba loads or compiles its kernels),
    then set ``RPY_READY``; returns the seconds it took. The server calls it in a thread
    once it serves, so a visitor's first switch to the interactions does not freeze the
    fiber (issue 23), and the first frame is not delayed by it."""
    start = time.perf_counter()
    if RPY_READY.is_set():  # this process has run them already
        return 0.0
    base = settings if settings is not None and not settings.wall else AppSettings()
    sim = Simulation(base.with_changes(hydrodynamics="rpy"))
    sim.advance_time(0.01 * sim.rigid_period)
    RPY_READY.set()
    return time.perf_counter() - start


def build_result(
    settings: AppSettings,
    frames: list[tuple[float, float, int, np.ndarray]],
    crossings: list[Crossing],
    counters: dict[str, int],
    method: str,
) -> SimulationResult:
    """A ``SimulationResult`` from saved ``(t, strain, steps, y)`` frames.

    The config is the current settings' run (live changes during the run are
    recorded separately by the exporter); ``time``-based duration = last frame.
    """
    config = settings.run_config()
    times = np.array([f[0] for f in frames])
    positions, quats, directors, gap = frame_arrays(
        FiberModel(config.model), [f[3] for f in frames]
    )
    orbit: OrbitSummary = summarize_orbit(
        crossings, rigid_equivalent_aspect_ratio(config.model.fiber)
    )
    return SimulationResult(
        config=config,
        method=method,
        times=times,
        positions=positions,
        quaternions=quats,
        directors=directors,
        steps=np.array([f[2] for f in frames]),
        orbit=orbit,
        counters=counters,
        wall_time=0.0,
        status="ok",
        message="",
        time_end=float(times[-1]),
        strain_end=float(frames[-1][1]),
        max_joint_gap=gap,
        dt_last=None,
    )

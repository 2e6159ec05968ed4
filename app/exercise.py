""" "Name that motion": a case plays with its parameters and class hidden; the student
names the class; the app reveals the answer, the classifier's view and the parameters,
and keeps the session's score.

The cases are ``app.presets.EXERCISE_POOL`` (one entry per case; a new class, e.g. 3B for
a slightly curved fiber, is one more entry). Cases whose class needs a few turns to show
start from a state computed once per process (``warm_state``, in a background thread at
start-up, the app's own ``Simulation``), so a student sees the class at once.
"""

from __future__ import annotations

import math
import random
import threading
from typing import Any

import numpy as np
import viser

from .presets import (
    EXERCISE_POOL,
    AppSettings,
    ExerciseCase,
    describe_settings,
    exercise_choices,
)
from .sim import Simulation, label_in_words

_WARM: dict[int, np.ndarray] = {}
_WARM_LOCK = threading.Lock()


def warm_state(case: ExerciseCase) -> np.ndarray | None:
    """The state after ``case.warmup_periods`` (None for none), computed once."""
    if case.warmup_periods <= 0:
        return None
    key = id(case)
    with _WARM_LOCK:
        if key in _WARM:
            return _WARM[key]
    sim = Simulation(case.settings, history_frames=10)
    if not sim.advance_time(case.warmup_periods * sim.rigid_period):
        return None  # unstable: start straight
    with _WARM_LOCK:
        _WARM[key] = sim.stepper.y.copy()
        return _WARM[key]


def watch(
    settings: AppSettings, rigid_periods: float, state: np.ndarray | None = None
) -> Simulation:
    """Run ``settings`` for ``rigid_periods`` rigid periods the way the app does (its
    ``Simulation``, display integrator), reading the class after every period as the
    readouts do; returns the simulation (its ``eye`` holds the periods and classes)."""
    sim = Simulation(settings)
    if state is not None:
        sim.submit_case(settings, state, hidden=False)
        sim.drain()
    for _ in range(math.ceil(rigid_periods)):
        if not sim.advance_time(sim.rigid_period):
            break
        sim.class_label()
    return sim


def prepare_in_background(pool: tuple[ExerciseCase, ...] = EXERCISE_POOL) -> threading.Thread:
    """Compute every case's start state in a daemon thread (a few CPU seconds, once)."""
    thread = threading.Thread(
        target=lambda: [warm_state(c) for c in pool], daemon=True, name="fibersim-exercise-warmup"
    )
    thread.start()
    return thread


class Exercise:
    """The *Exercise* tab of one view.

    Parameters
    ----------
    gui : viser.GuiApi
    sim : Simulation
    controls : Controls
        Its parameter folders and the example dropdown are hidden while a case runs.
    pool : tuple of ExerciseCase
    seed : int or None
    """

    def __init__(
        self,
        gui: viser.GuiApi,
        sim: Simulation,
        controls: Any,
        pool: tuple[ExerciseCase, ...] = EXERCISE_POOL,
        seed: int | None = None,
    ) -> None:
        self.sim = sim
        self.controls = controls
        self.pool = pool
        self.rng = random.Random(seed)
        self.case: ExerciseCase | None = None
        self.rounds = 0
        self.score = 0
        self._order: list[ExerciseCase] = []
        self.choices = {label_in_words(code): code for code in exercise_choices(pool)}
        gui.add_markdown(
            "**Name that motion.** Press *New case*: a fiber plays with its "
            "values and class hidden. Watch at least one full turn, pick the "
            "class, press *Check*. The classes are explained in *Help*."
        )
        self.new_button = gui.add_button(
            "New case", icon=viser.Icon.PLAYER_PLAY, hint="a hidden case from the pool"
        )
        self.new_button.on_click(self._on_new)
        self.answer = gui.add_dropdown(
            "your answer", ("(pick a class)", *self.choices), hint="the class of motion you see"
        )
        self.check_button = gui.add_button(
            "Check my answer",
            icon=viser.Icon.CHECK,
            hint="reveal the answer, the classifier's view and the values",
        )
        self.check_button.on_click(self._on_check)
        self.result = gui.add_markdown("")
        self.score_text = gui.add_markdown(self._score_line())

    # viser wants callbacks that return None (or a coroutine), not our results
    def _on_new(self, _event: viser.GuiEvent) -> None:
        self.new_case()

    def _on_check(self, _event: viser.GuiEvent) -> None:
        self.check()

    def inputs(self) -> list[Any]:
        return [self.new_button, self.answer, self.check_button]

    def _score_line(self) -> str:
        return f"Score this session: **{self.score} of {self.rounds}**"

    def new_case(self, case: ExerciseCase | None = None) -> ExerciseCase | None:
        """Play ``case`` (default: the next of a shuffled pool) with everything hidden.

        Returns the case playing: in a read-only view, the current one (None before any)."""
        if self.controls.read_only:
            return self.case
        if case is None:
            if not self._order:
                self._order = list(self.pool)
                self.rng.shuffle(self._order)
                if self.case is not None and len(self._order) > 1 and self._order[0] is self.case:
                    self._order.append(self._order.pop(0))  # never the same twice running
            case = self._order.pop(0)
        self.case = case
        settings = case.settings.with_changes(speed=self.sim.settings.speed)
        self.sim.submit_case(settings, warm_state(case), hidden=True)
        self.controls.set_exercise_mode(True)
        # viser defines the value setter apart from its getter, so mypy sees it read-only
        self.answer.value = "(pick a class)"  # type: ignore[misc]
        self.result.content = "*A new case is playing. What class of motion is it?*"
        return case

    def check(self) -> bool | None:
        """Reveal the answer for the chosen class; None if there is nothing to check."""
        if self.controls.read_only:
            return None
        if self.case is None:
            self.result.content = "Press *New case* first."
            return None
        picked = self.choices.get(self.answer.value)
        if picked is None:
            self.result.content = "Pick a class in *your answer* first."
            return None
        case, sim = self.case, self.sim
        sim.class_label()  # read the periods completed so far
        if sim.eye.completed < 1:
            self.result.content = (
                "Watch at least one full turn first: the fiber has not completed one yet "
                "(*periods completed* in the readouts)."
            )
            return None
        right = picked == case.answer
        self.rounds += 1
        self.score += int(right)
        code = sim.class_code
        machine = f"**{sim.class_label()}**; its periods: {sim.eye.row_text()}"
        machine += f" (last: {sim.eye.measures_text()})"
        if code is not None and code != case.answer:
            machine += "; it differs from the case's class here, so look again"
        self.result.content = (
            ("**Right!** " if right else f"**Not quite**: you said {label_in_words(picked)}. ")
            + f"This is **{label_in_words(case.answer)}**: {case.look_for}.  \n"
            f"The classifier says: {machine}.  \n"
            f"Values: {describe_settings(sim.settings)}."
        )
        self.score_text.content = self._score_line()
        self.case = None
        sim.hidden = False
        self.controls.set_exercise_mode(False)
        return right

"""The guarded stepping core shared by `run()` and the web app.

Guards: after every step the state must be finite, no bead may turn by more than
``MAX_ROTATION_PER_STEP`` radians in one step (an explicit method past its
stability limit does that long before NaN), and no bead may enter the wall.
A failed guard raises ``UnstableError`` with a message that says what to change;
the state stays at the last good step.

Interrupts: with ``interrupt`` set (a ``fibersim.simulate.signals.SignalFlag``, as ``run``
does), a SIGINT/SIGTERM that arrived is raised as ``Interrupted`` from Python before the
next step, never inside a compiled step.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable

import numpy as np

from fibersim.integrators import OdeSystem, SimulationError, StepFailure, make_integrator
from fibersim.integrators.base import Batch
from fibersim.model import flows
from fibersim.model.fiber import FiberModel
from fibersim.science.orbits import OrbitObserver
from fibersim.simulate.signals import SignalFlag

MAX_ROTATION_PER_STEP = 0.25
"""Radians a bead may turn in one step before the run counts as unstable."""


class UnstableError(SimulationError):
    """The integration went unstable (blow-up, non-finite state, wall penetration)."""


class Stepper:
    """One fiber advanced step by step, with the guards and the orbit observer.

    This is the single time-stepping core: ``run`` drives it to an end time and
    records frames; the web app drives it against a wall-clock budget. The model
    and integrator can be swapped between steps (``replace_model``) for live
    parameter changes that keep the state (stiffness, flow).

    Parameters
    ----------
    model : FiberModel
    method : str
        Integrator name.
    y0 : array
        Initial state.
    dt, rtol, atol : integrator settings (``dt``: fixed step or first trial step).
    dt_max : float
        Largest step of an adaptive method (kept across ``replace_model``).
    """

    def __init__(
        self,
        model: FiberModel,
        method: str,
        y0: np.ndarray,
        dt: float | None = None,
        rtol: float = 1e-5,
        atol: float = 1e-7,
        dt_max: float = math.inf,
    ) -> None:
        self.method = method
        self.dt, self.rtol, self.atol, self.dt_max = dt, rtol, atol, dt_max
        self.y = np.array(y0, dtype=float)
        self.t = 0.0
        self.strain = 0.0
        self.interrupt: SignalFlag | None = None  # checked before every step
        self._install(model)
        self.observer = OrbitObserver()
        self.observer.update(self.t, self.strain, model.end_to_end(self.y))

    def _install(self, model: FiberModel) -> None:
        self.model = model
        # A rough wall's asperity contact (roughness > 0) and the lubrication functions of a
        # smooth one diverge at contact, so a bead surface may never reach the wall; a smooth
        # wall with repulsion alone is soft and only a bead centre crossing it (clearance
        # below -a) is a failure.
        wall = model.params.wall
        self._wall_floor = 0.0 if (wall.hydrodynamics_on or wall.roughness > 0) else -0.5
        self.integrator = make_integrator(
            self.method, model, dt=self.dt, rtol=self.rtol, atol=self.atol, dt_max=self.dt_max
        )

    def replace_model(
        self, model: FiberModel, method: str | None = None, dt: float | None = None
    ) -> None:
        """Continue from the current state with new model parameters (same bead count)."""
        if model.n_beads != self.model.n_beads:
            raise ValueError("replace_model keeps the state: the bead count cannot change")
        old = self.integrator.stats
        if method is not None:
            self.method = method
        if dt is not None:
            self.dt = dt
        self._install(model)
        self.integrator.stats = old  # the counters run on across the change

    @property
    def stats(self):
        return self.integrator.stats

    def _rate(self, y: np.ndarray) -> float:
        return float(flows.local_shear_rate(self.model.params.flow, float(y[1])))

    def step(self, t_stop: float) -> None:
        """Take one accepted, guarded step towards ``t_stop`` (> ``t``).

        Raises ``UnstableError`` (blow-up, non-finite state, wall penetration) or
        ``StepFailure``; the state is left at the last good step. Raises ``Interrupted``
        (a ``KeyboardInterrupt``) before stepping when ``interrupt`` has caught a signal.
        """
        if self.interrupt is not None:
            self.interrupt.check()
        integ, model = self.integrator, self.model
        try:
            t_new, y_new = integ.step(self.t, self.y, t_stop)
        except StepFailure as exc:  # the integrator says what happened; the advice is ours
            raise _advised(exc, integ) from exc
        if not integ.adaptive:
            # adaptive methods already reject non-finite trials and turns above
            # MAX_TURN_PER_STEP (AdaptiveIntegrator.step); fixed steps have no such check
            turn = model.largest_turn(self.y, y_new)  # inf when any quaternion is non-finite
            if not (math.isfinite(turn) and math.isfinite(float(y_new[:3].sum()))):
                raise UnstableError(
                    _unstable_message(integ, self.t, "the state became non-finite (NaN/inf)")
                )
            if turn > MAX_ROTATION_PER_STEP:
                raise UnstableError(
                    _unstable_message(
                        integ, self.t, f"a bead turned {turn:.2f} rad in one step (blow-up)"
                    )
                )
        if model.params.wall.enabled:
            clearance = model.wall_clearance(y_new)
            if clearance <= self._wall_floor:
                raise UnstableError(
                    _unstable_message(
                        integ,
                        self.t,
                        f"a bead surface reached the wall (gap {clearance:.2g})",
                        wall=True,
                        roughness=model.params.wall.roughness,
                    )
                )
        self.strain += 0.5 * (self._rate(self.y) + self._rate(y_new)) * (t_new - self.t)
        self.t, self.y = t_new, y_new
        self.observer.update(self.t, self.strain, model.end_to_end(y_new))

    @property
    def can_advance(self) -> bool:
        """Whether ``advance`` may take several steps per call: the integrator can, and no
        wall needs its clearance checked after every step."""
        return self.integrator.can_advance and not self.model.params.wall.enabled

    def advance(
        self,
        t_stop: float,
        frames: tuple[float, float, float],
        max_steps: int,
        on_batch: Callable[[Batch], None],
    ) -> None:
        """Up to ``max_steps`` accepted steps towards ``t_stop`` in one compiled call (where
        ``can_advance``), with the frames due at ``frames = (next_save, save_every, done)``
        interpolated: the same steps, strain and orbit crossings as ``step`` in turn.
        ``on_batch`` takes the batch (its frames) before a failure is raised as ``step``
        raises it, the state left at the last accepted step.
        """
        if self.interrupt is not None:
            self.interrupt.check()
        integ = self.integrator
        batch = integ.advance(self.t, self.y, t_stop, frames, max_steps)
        if batch.step_t.size:
            times = np.concatenate(([self.t], batch.step_t))
            rates = np.asarray(
                flows.local_shear_rate(
                    self.model.params.flow, np.concatenate(([float(self.y[1])], batch.step_height))
                )
            )
            increments = 0.5 * (rates[:-1] + rates[1:]) * (times[1:] - times[:-1])
            strains = np.cumsum(np.concatenate(([self.strain], increments)))[1:]
            self.observer.update_many(batch.step_t, strains, batch.step_p)
            self.strain = float(strains[-1])
            self.t, self.y = batch.t, batch.y
        on_batch(batch)
        if batch.failure is not None:
            raise _advised(batch.failure, integ) from batch.failure

    def advance_to(self, t_target: float, max_wall: float | None = None) -> bool:
        """Step until ``t_target`` (or until ``max_wall`` seconds pass); True if reached."""
        deadline = None if max_wall is None else _time.perf_counter() + max_wall
        while self.t < t_target * (1 - 1e-12):
            self.step(t_target)
            if deadline is not None and _time.perf_counter() > deadline:
                return self.t >= t_target * (1 - 1e-12)
        return True


def _advised(failure: StepFailure, integ) -> StepFailure:
    """The integrator's ``StepFailure`` with the advice of ``_failure_advice`` added."""
    return StepFailure(
        f"{failure}; {_failure_advice(failure, integ)}",
        method=failure.method,
        reason=failure.reason,
        t=failure.t,
        dt_min=failure.dt_min,
    )


def _failure_advice(failure: StepFailure, integ) -> str:
    """One thing that helps after a ``StepFailure`` of ``integ``, in the command line's words
    (docs/CLI.md, "Status"): an explicit method whose error will not shrink meets a stiff
    fiber; a closing gap needs a rougher wall."""
    if failure.reason == "gap":
        return "raise the wall roughness (--wall-roughness)"
    if failure.reason == "error" and integ.requires is OdeSystem:
        return "use the stiff method ros34pw2 (--method ros34pw2)"
    return "loosen rtol/atol"


def _unstable_message(
    integ, t: float, what: str, wall: bool = False, roughness: float = 0.0
) -> str:
    """What happened and one thing that helps, for the method in use (docs/CLI.md)."""
    dt = integ.current_dt
    if not integ.adaptive:
        step = f" with dt = {dt:.3g}"
        advice = (
            f"reduce dt (try {0.25 * dt:.2g}), or let method auto choose an error-controlled step"
        )
    elif wall:  # adaptive methods reject steps that close a gap: a smooth wall's round-off
        step = ""
        advice = (
            "give the wall a roughness (--wall-roughness 0.05): on a smooth wall the "
            "lubrication gap closes below what double precision resolves"
            if roughness <= 0
            else "raise the wall roughness (--wall-roughness)"
        )
    else:
        step = ""
        advice = f"tighten rtol (try {0.1 * integ.rtol:.2g})"
    return f"unstable: {integ.name}{step} at t = {t:.6g}: {what}; {advice}"

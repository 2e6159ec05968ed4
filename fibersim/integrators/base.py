"""The integrator contract, its counters and the registry by name.

Every integrator advances a state ``y`` of a system that satisfies ``OdeSystem``
(``rhs(t, y)``, ``project(y)``, ``largest_turn(y0, y1)``, ``size``; stiff methods
need ``StiffOdeSystem``, which adds the elastic Jacobian and the linearly implicit
substep; ``FiberModel`` is both) by one accepted step at a time:

``step(t, y, t_stop) -> (t_new, y_new)``
    ``t < t_new <= t_stop``; ``y_new`` is projected back onto unit quaternions.
    Raises ``StepFailure`` when no acceptable step exists (an adaptive method's
    step fell below ``dt_min``; never a hang).

``interpolate(t) -> y`` (methods with ``dense_output``)
    The state at any ``t`` within the last accepted step, to the method's order, so
    that saved frames need not shorten steps.

``advance(t, y, t_stop, frames, max_steps) -> Batch`` (optional: ``can_advance``)
    Up to ``max_steps`` accepted steps in one call, the frames due at ``frames =
    (next_save, save_every, done)`` interpolated: the same steps and numbers as calling
    ``step`` and ``interpolate`` in turn, without a return to Python per step.

Class attributes declare what an integrator is: ``name``, ``order``,
``adaptive`` (error-controlled steps), ``implicit`` (uses a Jacobian), and for
explicit methods ``stability_bound``: the largest ``dt |lambda|`` that is stable
for a real negative eigenvalue ``lambda`` (2 for Euler, 2.785 for RK4).
Counters live in ``stats`` (``steps``, ``nfev``, ``njev``, ``nrejected``, ``nlu``).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from fibersim.numerics import weighted_rms_norm


class SimulationError(RuntimeError):
    """A run that cannot go on (unstable, a step that cannot be made)."""


class StepFailure(SimulationError):
    """An adaptive or implicit integrator could not make an acceptable step.

    The message says what happened; the attributes say it for the layer above, which adds
    the advice in its own words (``fibersim.simulate.stepper``).

    Attributes
    ----------
    method : str
        The integrator's name.
    reason : {"error", "gap", "turn"}
        Why every trial down to ``dt_min`` was rejected: the error estimate above
        tolerance, a closing gap to a wall, a bead turning too far.
    t : float
        Time of the last accepted step.
    dt_min : float
        The smallest step tried.
    """

    def __init__(
        self,
        message: str,
        method: str = "",
        reason: str = "error",
        t: float = math.nan,
        dt_min: float = math.nan,
    ) -> None:
        super().__init__(message)
        self.method, self.reason, self.t, self.dt_min = method, reason, t, dt_min


@runtime_checkable
class OdeSystem(Protocol):
    """What every integrator needs of the system it advances."""

    size: int

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """``dy/dt``."""

    def project(self, y: np.ndarray) -> np.ndarray:
        """``y`` put back on its manifold (unit quaternions) after a step."""

    def largest_turn(self, y0: np.ndarray, y1: np.ndarray) -> float:
        """Largest rotation of any body between two states [rad]; inf if non-finite."""


@runtime_checkable
class StiffOdeSystem(OdeSystem, Protocol):
    """What the linearly implicit methods need in addition."""

    def elastic_stiffness(self, y: np.ndarray) -> np.ndarray:
        """The Jacobian of the stiff (elastic) part, in the system's own block layout."""

    def implicit_euler_column(
        self, y: np.ndarray, stiffness: np.ndarray, h: float, order: int
    ) -> np.ndarray:
        """Linearly implicit Euler over ``h`` with ``1 .. order`` equal substeps, using
        ``stiffness``: row ``j`` of the ``(order, size)`` result is the state after ``j + 1``
        substeps (the first column of an extrapolation table)."""


@runtime_checkable
class RosenbrockSystem(OdeSystem, Protocol):
    """What the Rosenbrock-W methods need in addition: the elastic Jacobian and the
    system's own structured stage loop (one factorisation of ``I - h gamma W`` per step)."""

    def elastic_stiffness(self, y: np.ndarray) -> np.ndarray:
        """The Jacobian of the stiff (elastic) part, in the system's own block layout."""

    def rosenbrock_stages(
        self,
        y: np.ndarray,
        stiffness: np.ndarray,
        h: float,
        gamma: float,
        stage_a: np.ndarray,
        stage_c: np.ndarray,
        weights: np.ndarray,
        error_weights: np.ndarray,
        rate0: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, int, np.ndarray, np.ndarray]:
        """One step of the transformed Rosenbrock-W scheme from ``y`` (``rate0``: ``f(y)``
        if known): the new state, its error estimate, the number of right-hand sides
        evaluated, ``f(y)`` and ``f`` at the new state."""


@runtime_checkable
class CompiledRosenbrockSystem(RosenbrockSystem, Protocol):
    """Optional: a system that runs a whole adaptive Rosenbrock-W step, trials and step
    control included, in compiled code (``FiberModel``: ``fibersim.model._stepping``)."""

    compiled_rosenbrock: bool
    """Whether the compiled step applies to this system (False: use the Python loop)."""

    def rosenbrock_step(
        self,
        y: np.ndarray,
        t: float,
        t_stop: float,
        h: float,
        tableau: Any,
        rate0: np.ndarray | None,
        control: tuple,
    ) -> tuple:
        """``(status, t_new, y_new, h_next, f0, f1, trials, nfev, err, h_accepted,
        err_accepted)``; ``status`` 0 accepted, 1/2 failed at ``dt_min`` for the error/turn."""

    def rosenbrock_advance(
        self,
        y: np.ndarray,
        t: float,
        t_stop: float,
        h: float,
        tableau: Any,
        rate0: np.ndarray | None,
        control: tuple,
        max_steps: int,
        frames: tuple[float, float, float],
    ) -> tuple:
        """Up to ``max_steps`` of ``rosenbrock_step`` in one call, the frames they pass
        interpolated (``RosenbrockW.advance``)."""


@runtime_checkable
class GapSystem(OdeSystem, Protocol):
    """A system with gaps that must stay open (a fiber near a wall): optional.

    Adaptive methods given such a system control their local error on the gaps as well,
    relative to the gaps themselves (so that the tolerances apply to the distance from
    the wall, not to a coordinate measured from the channel centre), and reject a step
    that closes a gap or shrinks one by more than ``MAX_GAP_SHRINK`` (like the turn limit).
    """

    def wall_gaps(self, y: np.ndarray) -> np.ndarray:
        """The gaps of a state (any length, empty when there are none)."""


@dataclass(frozen=True)
class Batch:
    """What ``advance`` did: several accepted steps and the frames they passed.

    ``step_t``, ``step_height`` and ``step_p`` hold, per accepted step, its end time, the
    centre's height ``y[1]`` and the end-to-end unit vector (what the run loop's strain and
    orbit observer take); ``frame_t``, ``frame_y`` the frames at the due times
    (interpolated), ``frame_step`` the step counter (``stats.steps``) when each was due, and
    ``next_save`` the next frame time. ``failure``: the ``StepFailure`` that ended the
    batch (``t``, ``y`` are then the last accepted state), else None.
    """

    t: float
    y: np.ndarray
    step_t: np.ndarray
    step_height: np.ndarray
    step_p: np.ndarray
    frame_t: np.ndarray
    frame_y: np.ndarray
    frame_step: np.ndarray
    next_save: float
    failure: StepFailure | None = None


@dataclass
class Stats:
    """Work counters of one integrator (cumulative)."""

    steps: int = 0
    nfev: int = 0
    njev: int = 0
    nrejected: int = 0
    nlu: int = 0

    def as_dict(self) -> dict[str, int]:
        return asdict(self)


class Integrator(ABC):
    """Base class: holds the model, the counters and the step settings.

    Parameters
    ----------
    model : OdeSystem
    dt : float or None
        Fixed step (fixed-step methods, required) or the first trial step
        (adaptive methods; None picks one).
    rtol, atol : float
        Error tolerances of adaptive methods (relative, absolute).
    dt_min, dt_max : float
        Step-size bounds of adaptive methods.
    """

    name: ClassVar[str] = ""
    order: ClassVar[int] = 0
    adaptive: ClassVar[bool] = False
    implicit: ClassVar[bool] = False

    @property
    def can_advance(self) -> bool:
        """Whether ``advance`` (several steps per call) runs for this integrator and system."""
        return False

    stability_bound: ClassVar[float | None] = None
    dense_output: ClassVar[bool] = False
    description: ClassVar[str] = ""
    requires: ClassVar[type] = OdeSystem
    """The protocol the system must satisfy (checked once, at construction)."""

    def __init__(
        self,
        model: OdeSystem,
        dt: float | None = None,
        rtol: float = 1e-6,
        atol: float = 1e-8,
        dt_min: float = 1e-10,
        dt_max: float = math.inf,
    ) -> None:
        if not isinstance(model, self.requires):
            raise ValueError(
                f"method {self.name!r} needs a system with the methods of "
                f"{self.requires.__name__} (docs/ARCHITECTURE.md)"
            )
        self.model = model
        self.stats = Stats()
        if not self.adaptive and (dt is None or not (math.isfinite(dt) and dt > 0)):
            raise ValueError(
                f"dt must be a finite number in (0, inf) for method {self.name!r}, got {dt!r}"
            )
        if dt is not None and not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a finite number in (0, inf), got {dt!r}")
        for label, value in (("rtol", rtol), ("atol", atol)):
            if not (math.isfinite(value) and 0 < value < 1):
                raise ValueError(f"{label} must be in (0, 1), got {value!r}")
        if not (dt_min > 0 and dt_max > dt_min):
            raise ValueError(
                f"step bounds must satisfy 0 < dt_min < dt_max, got {dt_min!r}, {dt_max!r}"
            )
        self.dt = dt
        self.rtol, self.atol = rtol, atol
        self.dt_min, self.dt_max = dt_min, dt_max

    def f(self, t: float, y: np.ndarray) -> np.ndarray:
        """Counted right-hand-side evaluation."""
        self.stats.nfev += 1
        return self.model.rhs(t, y)

    def advance(
        self,
        t: float,
        y: np.ndarray,
        t_stop: float,
        frames: tuple[float, float, float],
        max_steps: int,
    ) -> Batch:
        """Several accepted steps in one call, where ``can_advance`` (the contract above)."""
        raise NotImplementedError(f"{self.name} takes one step per call (can_advance False)")

    @abstractmethod
    def step(self, t: float, y: np.ndarray, t_stop: float) -> tuple[float, np.ndarray]:
        """One accepted step towards ``t_stop`` (the contract above)."""

    @abstractmethod
    def fixed_step(self, t: float, y: np.ndarray, h: float) -> np.ndarray:
        """One step of exactly ``h`` without error control (convergence tests, benchmarks)."""

    def interpolate(self, t: float) -> np.ndarray:
        """The state at ``t`` within the last accepted step (``dense_output`` methods)."""
        raise NotImplementedError(f"method {self.name!r} has no dense output")

    def reset(self) -> None:  # noqa: B027  (a hook: most methods cache nothing)
        """Forget cached stage values (call after the state was changed from outside)."""

    @property
    def current_dt(self) -> float | None:
        """The step size the next step will try."""
        return self.dt


class FixedStepIntegrator(Integrator):
    """Fixed-step explicit method: subclasses give ``increment(t, y, h)``."""

    dt: float  # never None here: Integrator.__init__ requires it of fixed-step methods

    @abstractmethod
    def increment(self, t: float, y: np.ndarray, h: float) -> np.ndarray:
        """``y(t + h) - y(t)`` of one step."""

    def fixed_step(self, t: float, y: np.ndarray, h: float) -> np.ndarray:
        return self.model.project(y + self.increment(t, y, h))

    def step(self, t: float, y: np.ndarray, t_stop: float) -> tuple[float, np.ndarray]:
        h = min(self.dt, t_stop - t)
        # a sliver of a step at the end is merged into the last full one
        if t_stop - (t + h) < 1e-9 * self.dt:
            h = t_stop - t
        y_new = self.model.project(y + self.increment(t, y, h))
        self.stats.steps += 1
        return t + h, y_new


MAX_GAP_SHRINK = 0.5
"""An adaptive step may close a gap to no less than this fraction of its start (and
never to zero): a contact is approached in steps that resolve it."""

MAX_TURN_PER_STEP = 0.12
"""Radians any bead may turn in one adaptive step: the error estimate of a stiff method can
be small while a step skips over the tumbling it should resolve, so adaptive methods also
reject steps that turn a bead further than this (half the run guard's 0.25 rad)."""


TURN_AHEAD_SAFETY = 0.9
"""Fraction of the turn limit a ``turn_ahead`` method aims its next step at."""


class AdaptiveIntegrator(Integrator):
    """Error-controlled stepping shared by every adaptive method.

    Subclasses give ``_attempt(t, y, h) -> (y_new, err_vec)`` (one trial step and
    its local error estimate) and may override ``_begin_step`` (work done once per
    accepted step, e.g. a Jacobian), ``_on_accept`` and ``_first_step``. The loop
    here accepts or rejects with the PI controller, enforces the step bounds and
    the per-step turn limit, and raises ``StepFailure`` at ``dt_min``.
    """

    adaptive = True
    controller_name: ClassVar[str] = "PIController"
    """The step-size controller (a class in ``fibersim.integrators.controller``)."""
    turn_ahead: ClassVar[bool] = False
    """Also cap the next step by the turn limit at the last step's turn rate (fewer steps
    rejected for turning too far where the turn, not the error, limits the step)."""

    def __init__(self, model: OdeSystem, **kwargs) -> None:
        super().__init__(model, **kwargs)
        from fibersim.integrators import controller

        self.controller = getattr(controller, self.controller_name)(order=self.order)
        self._h = self.dt
        # checked once: a system with gaps (GapSystem) gets them controlled
        self._gaps: Callable[[np.ndarray], np.ndarray] | None = (
            model.wall_gaps if isinstance(model, GapSystem) else None
        )
        self._rejected_for = "error"

    def _gap_check(
        self, g0: np.ndarray, y_new: np.ndarray, err_vec: np.ndarray, h: float
    ) -> tuple[float, float | None]:
        """The error norm on the gaps and, for a step that closes a gap, a shorter step
        (``g0``: the gaps at the start of the step)."""
        assert self._gaps is not None  # step calls this only for a system with gaps
        g1 = self._gaps(y_new)
        if not np.all(np.isfinite(g1)):
            return math.inf, 0.25 * h
        ratio = float(np.min(g1 / g0)) if np.all(g0 > 0) else 1.0
        if ratio < MAX_GAP_SHRINK:
            # the gap closes about linearly over the step: aim at closing it by half
            return 0.0, 0.7 * h * (1 - MAX_GAP_SHRINK) / max(1.0 - ratio, 1e-12)
        g_low = self._gaps(y_new - err_vec)  # the embedded solution's gaps
        scale = self.atol + self.rtol * np.minimum(np.abs(g0), np.abs(g1))
        return float(np.max(np.abs(g1 - g_low) / scale)), None

    @property
    def current_dt(self) -> float | None:
        return self._h

    def _first_step(self, t: float, y: np.ndarray) -> float:
        return min(0.05, self.dt_max)

    def _begin_step(self, t: float, y: np.ndarray) -> None:
        """Once per accepted step, before the first trial."""

    @abstractmethod
    def _attempt(self, t: float, y: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
        """One trial step of size ``h``: the new state and its local error estimate."""

    def _on_accept(self, t: float, y: np.ndarray, t_new: float, y_new: np.ndarray) -> None:
        """After a trial step from ``(t, y)`` to ``(t_new, y_new)`` (projected) was accepted."""

    def step(self, t: float, y: np.ndarray, t_stop: float) -> tuple[float, np.ndarray]:
        self._begin_step(t, y)
        if self._h is None:
            self._h = self._first_step(t, y)
        # the gaps at the start, once per step (none: no hard wall, nothing to control)
        g0 = self._gaps(y) if self._gaps is not None else None
        if g0 is not None and g0.size == 0:
            g0 = None
        while True:
            h = min(self._h, self.dt_max, t_stop - t)
            last = h >= t_stop - t
            y_new, err_vec = self._attempt(t, y, h)
            err = weighted_rms_norm(y, y_new, err_vec, self.rtol, self.atol)
            closing = None
            if g0 is not None and math.isfinite(err):
                gap_err, closing = self._gap_check(g0, y_new, err_vec, h)
                err = max(err, gap_err)
            turn = self.model.largest_turn(y, y_new)
            accepted = err <= 1.0 and math.isfinite(err)
            proposal = self.controller.propose(h, err, accepted)
            self._rejected_for = "error"
            if closing is not None:  # the step would close a gap: approach the contact
                accepted = False
                proposal = min(proposal, closing)
                self._rejected_for = "gap"
            if accepted and turn > MAX_TURN_PER_STEP:  # resolve the motion, not only the error
                accepted = False
                proposal = min(proposal, 0.7 * h * MAX_TURN_PER_STEP / turn)
                self._rejected_for = "turn"
            if accepted:
                self.stats.steps += 1
                if self.turn_ahead and turn > 0.0:
                    proposal = min(proposal, TURN_AHEAD_SAFETY * h * MAX_TURN_PER_STEP / turn)
                if not last or proposal < self._h:
                    self._h = min(max(proposal, self.dt_min), self.dt_max)
                t_new, y_new = (t_stop if last else t + h), self.model.project(y_new)
                self._on_accept(t, y, t_new, y_new)
                return t_new, y_new
            self.stats.nrejected += 1
            if h <= self.dt_min * (1 + 1e-12):
                raise self._failure(t, err)
            self._h = max(proposal, self.dt_min)

    def _failure(self, t: float, err: float) -> StepFailure:
        """What stopped the step at ``dt_min`` (``StepFailure``: what happened, no advice)."""
        what = {
            "gap": "every step, down to the smallest, closes a gap to the wall",
            "turn": "every step, down to the smallest, turns a bead too far",
            "error": f"the error estimate {err:.3g} stays above tolerance",
        }[self._rejected_for]
        return StepFailure(
            f"{self.name} could not make a step at t = {t:.6g}: {what} "
            f"(smallest step dt_min = {self.dt_min:g})",
            method=self.name,
            reason=self._rejected_for,
            t=t,
            dt_min=self.dt_min,
        )


REGISTRY: dict[str, type[Integrator]] = {}


def register(cls: type[Integrator]) -> type[Integrator]:
    """Class decorator: add an integrator to the registry under ``cls.name``."""
    REGISTRY[cls.name] = cls
    return cls


def get_integrator(name: str) -> type[Integrator]:
    """The integrator class registered as ``name``; ``ValueError`` lists the valid names."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise ValueError(
            f"method must be one of {sorted(REGISTRY)} or 'auto', got {name!r}"
        ) from None


def make_integrator(name: str, model: OdeSystem, **kwargs) -> Integrator:
    return get_integrator(name)(model, **kwargs)

"""Rosenbrock-W methods on the elastic Jacobian: ROS34PW2 (order 3, embedded 2).

A Rosenbrock method solves one linear system per stage with the same matrix
``I - h gamma W``; a *W*-method keeps its order for any ``W``, so ``W`` may be the
elastic part of the Jacobian alone (``K = dT_el / d(rotation)`` seen through the
balance, as in ``seulex``), evaluated once per step. The fiber's banded balance
matrix is factorised once per step and every stage costs one right-hand side and
one banded back-substitution (``model.rosenbrock_stages``), where an extrapolation
step of order 3 assembles and factorises six.

ROS34PW2: Rang & Angermann, BIT 45, 761 (2005): four stages, order 3 as a W-method,
embedded order 2, L-stable and stiffly accurate. The coefficients are given in the
standard form (alpha, Gamma, b, b_hat) and used in the transformed form of Hairer
& Wanner, Solving ODEs II, IV.7 (7.25), which needs no products with ``W``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np

from fibersim.integrators.base import (
    MAX_TURN_PER_STEP,
    TURN_AHEAD_SAFETY,
    AdaptiveIntegrator,
    Batch,
    CompiledRosenbrockSystem,
    RosenbrockSystem,
    register,
)


@dataclass(frozen=True)
class RosenbrockTableau:
    """A Rosenbrock(-W) method in the transformed form: the arrays the stage loop takes."""

    gamma: float
    stage_a: np.ndarray  # (s, s) alpha Gamma^-1, strictly lower
    stage_c: np.ndarray  # (s, s) diag(1/gamma) - Gamma^-1, strictly lower
    weights: np.ndarray  # (s,) b Gamma^-1
    error_weights: np.ndarray  # (s,) (b - b_hat) Gamma^-1

    @classmethod
    def from_standard(
        cls, alpha: np.ndarray, gamma_matrix: np.ndarray, b: np.ndarray, b_hat: np.ndarray
    ) -> RosenbrockTableau:
        """Transform ``(alpha, Gamma, b, b_hat)`` (Hairer & Wanner IV.7 (7.4))."""
        gamma = float(gamma_matrix[0, 0])
        if not np.allclose(np.diag(gamma_matrix), gamma):
            raise ValueError("the transformed form needs equal diagonal entries of Gamma")
        inv = np.linalg.inv(gamma_matrix)
        stage_c = np.tril(np.diag(np.full(len(b), 1.0 / gamma)) - inv, -1)
        return cls(
            gamma=gamma,
            stage_a=np.ascontiguousarray(alpha @ inv),
            stage_c=np.ascontiguousarray(stage_c),
            weights=np.ascontiguousarray(b @ inv),
            error_weights=np.ascontiguousarray((b - b_hat) @ inv),
        )


_GAMMA = 4.3586652150845900e-01
ROS34PW2 = RosenbrockTableau.from_standard(
    alpha=np.array(
        [
            [0.0, 0.0, 0.0, 0.0],
            [8.7173304301691801e-01, 0.0, 0.0, 0.0],
            [8.4457060015369423e-01, -1.1299064236484185e-01, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
        ]
    ),
    gamma_matrix=np.array(
        [
            [_GAMMA, 0.0, 0.0, 0.0],
            [-8.7173304301691801e-01, _GAMMA, 0.0, 0.0],
            [-9.0338057013044082e-01, 5.4180672388095326e-02, _GAMMA, 0.0],
            [2.4212380706095346e-01, -1.2232505839045147e00, 5.4526025533510214e-01, _GAMMA],
        ]
    ),
    b=np.array([2.4212380706095346e-01, -1.2232505839045147e00, 1.5452602553351020e00, _GAMMA]),
    b_hat=np.array([3.7810903145819369e-01, -9.6042292212423178e-02, 0.5, 2.1793326075422950e-01]),
)


class RosenbrockW(AdaptiveIntegrator):
    """Adaptive Rosenbrock-W method with dense output; subclasses give ``tableau``, ``order``.

    Dense output is the cubic Hermite interpolant of the step's end states and rates
    (third order, as the method), so saved frames do not shorten steps. The rate at the
    end of an accepted step is the next step's first stage.
    """

    implicit = True
    dense_output = True
    turn_ahead = True
    controller_name = "PredictiveController"
    requires = RosenbrockSystem
    tableau: RosenbrockTableau

    use_compiled_step = True
    """Run the whole step compiled where the system offers it (``CompiledRosenbrockSystem``;
    the same loop as ``AdaptiveIntegrator.step``, tested to take the same steps)."""

    model: RosenbrockSystem  # checked at construction (``requires``)

    def __init__(self, model: RosenbrockSystem, **kwargs) -> None:
        super().__init__(model, **kwargs)
        self._compiled = isinstance(model, CompiledRosenbrockSystem) and model.compiled_rosenbrock
        self._stiffness: np.ndarray | None = None
        self._rate: np.ndarray | None = None  # f at the start of the next step
        self._trial: tuple[np.ndarray, np.ndarray] | None = None  # (f(y), f(y_new))
        # the last accepted step (t, y, f(y), t_new, y_new, f(y_new)): dense output
        self._last: tuple[float, np.ndarray, np.ndarray, float, np.ndarray, np.ndarray] | None = (
            None
        )

    def reset(self) -> None:
        self._rate = None
        self._last = None

    def _continues(self, t: float, y: np.ndarray) -> bool:
        """Whether ``(t, y)`` is where the last accepted step ended (the very array it
        returned: a state changed in place needs ``reset()``), so that its end rate is
        this step's first stage."""
        last = self._last
        return last is not None and last[3] == t and last[4] is y

    def _stages(
        self, y: np.ndarray, stiffness: np.ndarray, h: float, rate0: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        tab = self.tableau
        y_new, err, nfev, f0, f1 = self.model.rosenbrock_stages(
            y,
            stiffness,
            h,
            tab.gamma,
            tab.stage_a,
            tab.stage_c,
            tab.weights,
            tab.error_weights,
            rate0,
        )
        self.stats.nfev += nfev
        self.stats.nlu += 1
        self._trial = (f0, f1)
        return y_new, err

    def fixed_step(self, t: float, y: np.ndarray, h: float) -> np.ndarray:
        self.stats.njev += 1
        return self.model.project(self._stages(y, self.model.elastic_stiffness(y), h)[0])

    def _begin_step(self, t: float, y: np.ndarray) -> None:
        # one elastic Jacobian per step, kept for every trial (a W-method needs no more)
        self._stiffness = self.model.elastic_stiffness(y)
        self.stats.njev += 1
        if not self._continues(t, y):
            self._rate = None  # the state was changed from outside

    def _attempt(self, t: float, y: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
        assert self._stiffness is not None  # _begin_step runs before every step's trials
        result = self._stages(y, self._stiffness, h, self._rate)
        assert self._trial is not None  # set by _stages
        self._rate = self._trial[0]  # a retry after a rejection starts from the same rate
        return result

    def _on_accept(self, t: float, y: np.ndarray, t_new: float, y_new: np.ndarray) -> None:
        assert self._trial is not None  # an accepted step had a trial
        f0, f1 = self._trial
        self._last = (t, y, f0, t_new, y_new, f1)
        self._rate = f1  # f is unchanged by the projection (it normalises quaternions)

    def step(self, t: float, y: np.ndarray, t_stop: float) -> tuple[float, np.ndarray]:
        if not (self._compiled and self.use_compiled_step):
            return super().step(t, y, t_stop)
        if self._h is None:
            self._h = self._first_step(t, y)
        rate = self._rate if self._continues(t, y) else None
        compiled = cast(CompiledRosenbrockSystem, self.model)  # self._compiled: it is one
        ctrl = self.controller
        control = self._control()
        (
            status,
            t_new,
            y_new,
            self._h,
            f0,
            f1,
            trials,
            nfev,
            err,
            ctrl.h_accepted,
            ctrl.err_accepted,
        ) = compiled.rosenbrock_step(y, t, t_stop, self._h, self.tableau, rate, control)
        stats = self.stats
        stats.njev += 1
        stats.nfev += nfev
        stats.nlu += trials
        if status != 0:
            stats.nrejected += trials
            self._rejected_for = "turn" if status == 2 else "error"
            raise self._failure(t, err)
        stats.steps += 1
        stats.nrejected += trials - 1
        self._last = (t, y, f0, t_new, y_new, f1)
        self._rate = f1
        return t_new, y_new

    def _control(self) -> tuple:
        """The step control the compiled loops take (``CompiledRosenbrockSystem``)."""
        ctrl = self.controller
        return (
            self.rtol,
            self.atol,
            self.dt_min,
            self.dt_max,
            MAX_TURN_PER_STEP,
            TURN_AHEAD_SAFETY,
            *ctrl.settings(),
            ctrl.h_accepted,
            ctrl.err_accepted,
        )

    @property
    def can_advance(self) -> bool:
        """Whether ``advance`` runs here: the compiled step applies to the system."""
        return self._compiled and self.use_compiled_step

    def advance(
        self,
        t: float,
        y: np.ndarray,
        t_stop: float,
        frames: tuple[float, float, float],
        max_steps: int,
    ) -> Batch:
        """Up to ``max_steps`` accepted steps towards ``t_stop`` in one compiled call, the
        frames due at ``frames = (next_save, save_every, done)`` interpolated (the
        integrator contract, ``fibersim.integrators.base``). The counters, the controller
        and the dense output end as after the same steps one by one."""
        if self._h is None:
            self._h = self._first_step(t, y)
        rate = self._rate if self._continues(t, y) else None
        compiled = cast(CompiledRosenbrockSystem, self.model)
        ctrl = self.controller
        control = self._control()
        (
            status,
            steps,
            t0,
            y0,
            f0,
            t_new,
            y_new,
            f1,
            self._h,
            ctrl.h_accepted,
            ctrl.err_accepted,
            trials,
            nfev,
            err,
            step_t,
            step_height,
            step_p,
            frame_t,
            frame_y,
            frame_step,
            next_save,
        ) = compiled.rosenbrock_advance(
            y, t, t_stop, self._h, self.tableau, rate, control, max_steps, frames
        )
        stats = self.stats
        failed = status != 0
        frame_step = frame_step + stats.steps  # counted like stats.steps after each step
        stats.steps += steps
        stats.njev += steps + failed
        stats.nfev += nfev
        stats.nlu += trials
        stats.nrejected += trials - steps
        if steps:
            self._last = (t0, y0, f0, t_new, y_new, f1)
            self._rate = f1
        failure = None
        if failed:
            self._rejected_for = "turn" if status == 2 else "error"
            failure = self._failure(t_new, err)
        return Batch(
            t_new,
            y_new,
            step_t,
            step_height,
            step_p,
            frame_t,
            frame_y,
            frame_step,
            next_save,
            failure,
        )

    def interpolate(self, t: float) -> np.ndarray:
        """Cubic Hermite interpolant of the last accepted step at ``t`` (projected)."""
        if self._last is None:
            raise ValueError("interpolate needs an accepted step")
        t0, y0, f0, t1, y1, f1 = self._last
        # a frame time a rounding below the step's start (the runner's relative 1e-12) is
        # the start: the tolerance is relative to the times, not to the step
        tol = 1e-9 * max(abs(t0), abs(t1), 1.0)
        if not t0 - tol <= t <= t1 + tol:
            raise ValueError(f"t = {t!r} is outside the last step [{t0!r}, {t1!r}]")
        h = t1 - t0
        s = min(max((t - t0) / h, 0.0), 1.0)
        u2 = (1 - s) * (1 - s)  # not ** 2: C's pow may differ from the product by an ulp
        h00 = (1 + 2 * s) * u2
        h10 = s * u2
        h01 = s * s * (3 - 2 * s)
        h11 = s * s * (s - 1)
        return self.model.project(h00 * y0 + h01 * y1 + h * (h10 * f0 + h11 * f1))


@register
class Ros34pw2(RosenbrockW):
    name = "ros34pw2"
    order = 3
    tableau = ROS34PW2
    description = "Rosenbrock-W ROS34PW2 (order 3, embedded 2), adaptive, stiff"

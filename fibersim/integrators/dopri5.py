"""Dormand-Prince 5(4): explicit, adaptive, with a PI step-size controller.

Error-controlled, so it never runs unstable for long: where stiffness limits the
step it shrinks the step and pays in evaluations (that cost is what the
work-precision chart shows).
"""

from __future__ import annotations

import math

import numpy as np

from .base import MAX_TURN_PER_STEP, Integrator, StepFailure, error_norm_and_turn, register
from .controller import PIController

_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_A = [
    [],
    [1 / 5],
    [3 / 40, 9 / 40],
    [44 / 45, -56 / 15, 32 / 9],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
    [35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
]
_A_MATRIX = np.zeros((7, 7))
for _i, _row in enumerate(_A):
    _A_MATRIX[_i, :len(_row)] = _row
_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0.0])
_B_LOW = np.array([5179 / 57600, 0.0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100,
                   1 / 40])
_E = _B - _B_LOW


@register
class DormandPrince(Integrator):
    """Adaptive explicit Runge-Kutta 5(4) (FSAL), error per unit step below ``rtol``/``atol``."""

    name = "dopri5"
    order = 5
    adaptive = True
    description = "Dormand-Prince 5(4), adaptive explicit"

    def __init__(self, model, **kwargs) -> None:
        super().__init__(model, **kwargs)
        self.controller = PIController(order=5)
        self._k_first: np.ndarray | None = None
        self._h = self.dt

    def reset(self) -> None:
        self._k_first = None

    @property
    def current_dt(self) -> float | None:
        return self._h

    def _initial_step(self, t: float, y: np.ndarray, f0: np.ndarray) -> float:
        scale = self.atol + self.rtol * np.abs(y)
        d0 = np.sqrt(np.mean((y / scale) ** 2))
        d1 = np.sqrt(np.mean((f0 / scale) ** 2))
        h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
        return min(max(h0, self.dt_min), self.dt_max)

    def _stages(self, t: float, y: np.ndarray, h: float, k_first: np.ndarray) -> np.ndarray:
        """The seven stage derivatives (7, n); stage 7 is at the 5th-order solution."""
        ks = np.empty((7, y.size))
        ks[0] = k_first
        for i in range(1, 7):
            ks[i] = self.f(t + _C[i] * h, y + h * (_A_MATRIX[i, :i] @ ks[:i]))
        return ks

    def fixed_step(self, t: float, y: np.ndarray, h: float) -> np.ndarray:
        ks = self._stages(t, y, h, self.f(t, y))
        return self.model.project(y + h * (_B @ ks))

    def step(self, t: float, y: np.ndarray, t_stop: float) -> tuple[float, np.ndarray]:
        if self._k_first is None:
            self._k_first = self.f(t, y)
        if self._h is None:
            self._h = self._initial_step(t, y, self._k_first)
        while True:
            h = min(self._h, self.dt_max, t_stop - t)
            last = h >= t_stop - t
            ks = self._stages(t, y, h, self._k_first)
            y_new = y + h * (_B @ ks)
            err_vec = h * (_E @ ks)
            err, turn = error_norm_and_turn(err_vec, y, y_new, self.rtol, self.atol)
            accepted = err <= 1.0 and math.isfinite(err)
            proposal = self.controller.propose(h, err, accepted)
            if accepted:
                if turn > MAX_TURN_PER_STEP:  # resolve the motion, not only the error
                    accepted = False
                    proposal = min(proposal, 0.7 * h * MAX_TURN_PER_STEP / turn)
            if accepted:
                self.stats.steps += 1
                if not last or proposal < self._h:
                    self._h = min(max(proposal, self.dt_min), self.dt_max)
                y_proj = self.model.project(y_new)
                # the projection changes y slightly; the FSAL stage stays a valid derivative
                self._k_first = ks[6]
                return (t_stop if last else t + h), y_proj
            self.stats.nrejected += 1
            if h <= self.dt_min * (1 + 1e-12):
                raise StepFailure(
                    f"dopri5 could not make a step at t = {t:.6g}: the error estimate "
                    f"{err:.3g} stays above tolerance at the smallest step dt_min = "
                    f"{self.dt_min:g}; loosen rtol/atol or use a stiff method")
            self._h = max(proposal, self.dt_min)

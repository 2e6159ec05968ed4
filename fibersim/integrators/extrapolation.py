"""Linearly implicit Euler with Richardson extrapolation (fixed-order SEULEX).

The stiff part of the fiber is its elasticity: explicit steps must stay below
``~ 2 / (k_b * mobility)``. Each substep here takes the elastic torque at the
*end* of the substep, linearised, ``T_el + dt K w`` with ``K = dT_el/d(rotation)``
(block tridiagonal, from ``model.elastic_stiffness``), and solves the balance
with it: one banded ``O(N)`` system per substep (``model.implicit_euler``). That
is a linearly implicit Euler step with the elastic Jacobian, L-stable for the
elastic modes whatever the step. ``K`` is evaluated once per step and kept for
every substep (a W-method: an approximate Jacobian costs accuracy only through
the error estimate, never stability of the extrapolated result in practice).

Extrapolation: the step ``h`` is covered with ``n_j = 1, 2, ..., order``
substeps; Aitken-Neville on the results raises the order to ``order`` and the
difference of the last two columns is the error estimate for the PI controller.
"""

from __future__ import annotations

import math

import numpy as np

from .base import MAX_TURN_PER_STEP, Integrator, StepFailure, error_norm_and_turn, register
from .controller import PIController


class LinearlyImplicitExtrapolation(Integrator):
    """Adaptive linearly implicit Euler extrapolation of fixed order (2 or 3)."""

    adaptive = True
    implicit = True
    order = 2

    def __init__(self, model, **kwargs) -> None:
        for attr in ("elastic_stiffness", "extrapolation_step"):
            if not hasattr(model, attr):
                raise ValueError(f"method {self.name!r} needs a model with {attr}()")
        super().__init__(model, **kwargs)
        self.controller = PIController(order=self.order, max_factor=4.0)
        self._h = self.dt

    @property
    def current_dt(self) -> float | None:
        return self._h

    def _tableau(self, y: np.ndarray, stiffness: np.ndarray, h: float
                 ) -> tuple[np.ndarray, np.ndarray]:
        """Extrapolated state and error estimate for one step ``h`` (compiled)."""
        solves = self.order * (self.order + 1) // 2
        self.stats.nfev += solves
        self.stats.nlu += solves
        return self.model.extrapolation_step(y, stiffness, h, self.order)

    def fixed_step(self, t: float, y: np.ndarray, h: float) -> np.ndarray:
        self.stats.njev += 1
        return self.model.project(self._tableau(y, self.model.elastic_stiffness(y), h)[0])

    def step(self, t: float, y: np.ndarray, t_stop: float) -> tuple[float, np.ndarray]:
        stiffness = self.model.elastic_stiffness(y)
        self.stats.njev += 1
        if self._h is None:
            self._h = min(0.05, self.dt_max)
        while True:
            h = min(self._h, self.dt_max, t_stop - t)
            last = h >= t_stop - t
            y_new, err_vec = self._tableau(y, stiffness, h)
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
                return (t_stop if last else t + h), self.model.project(y_new)
            self.stats.nrejected += 1
            if h <= self.dt_min * (1 + 1e-12):
                raise StepFailure(
                    f"{self.name} could not make a step at t = {t:.6g}: error estimate "
                    f"{err:.3g} above tolerance at the smallest step dt_min = {self.dt_min:g}")
            self._h = max(proposal, self.dt_min)


@register
class LinearlyImplicitEuler2(LinearlyImplicitExtrapolation):
    name = "seulex2"
    order = 2
    description = "linearly implicit Euler + 1 extrapolation (order 2), adaptive, stiff"


@register
class LinearlyImplicitEuler3(LinearlyImplicitExtrapolation):
    name = "seulex3"
    order = 3
    description = "linearly implicit Euler + 2 extrapolations (order 3), adaptive, stiff"

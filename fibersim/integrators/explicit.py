"""Fixed-step explicit methods: the paper's Euler and classic RK4."""

from __future__ import annotations

import numpy as np

from fibersim.integrators.base import FixedStepIntegrator, register


@register
class ExplicitEuler(FixedStepIntegrator):
    """Forward Euler with a fixed step: the paper's method, kept as the baseline."""

    name = "euler"
    order = 1
    stability_bound = 2.0
    description = "explicit Euler, fixed step (the paper's method)"

    def increment(self, t: float, y: np.ndarray, h: float) -> np.ndarray:
        return h * self.f(t, y)


@register
class RK4(FixedStepIntegrator):
    """Classic fourth-order Runge-Kutta with a fixed step."""

    name = "rk4"
    order = 4
    stability_bound = 2.785
    description = "classic Runge-Kutta 4, fixed step"

    def increment(self, t: float, y: np.ndarray, h: float) -> np.ndarray:
        k1 = self.f(t, y)
        k2 = self.f(t + 0.5 * h, y + 0.5 * h * k1)
        k3 = self.f(t + 0.5 * h, y + 0.5 * h * k2)
        k4 = self.f(t + h, y + h * k3)
        return (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

"""The automatic method choice (`method="auto"`): the cheapest stable integrator by a cost model."""

from __future__ import annotations

import math
from dataclasses import dataclass

from fibersim.model.fiber import FiberModel
from fibersim.simulate.config import RunConfig

# Cost model of the automatic choice, calibrated by `fibersim bench` on the standard fiber
# (docs/INTEGRATORS.md): seulex3's accepted step is about SEULEX3_STEP_SCALE * rtol^0.4,
# dopri5's is capped by stability at DOPRI5_STABILITY / |lambda_max| (lambda_max ~ 3.9 k_b),
# and one seulex3 step costs SEULEX3_STEP_COST dopri5 steps.
SEULEX3_STEP_SCALE = 6.0


DOPRI5_STABILITY = 3.0


SEULEX3_STEP_COST = 2.5


@dataclass(frozen=True)
class MethodChoice:
    """The integrator ``method="auto"`` picked, and why."""

    method: str
    dt: float | None
    reason: str


def choose_method(config: RunConfig, model: FiberModel | None = None) -> MethodChoice:
    """The cheapest stable integrator for this fiber at the requested tolerance.

    Both candidates are error-controlled, so either is stable; the choice is by
    cost. dopri5 (explicit) wins only when its stability-limited step
    ``3 / |lambda_max|`` (spectrum estimated at the initial state, ~40 right-hand
    sides) is long enough to beat seulex3's accuracy-limited step at ``rtol``;
    that happens for soft fibers at tight tolerances. Explicit fixed-step
    methods are never chosen: they are cheapest only at loose accuracy and fail
    outright past their stability limit.
    """
    from fibersim.integrators.stability import dominant_eigenvalue

    model = FiberModel(config.model) if model is None else model
    rho = abs(dominant_eigenvalue(model, config.initial_state()))
    h_dopri = DOPRI5_STABILITY / rho if rho > 0 else math.inf
    h_seulex = SEULEX3_STEP_SCALE * config.rtol ** 0.4
    if h_dopri * SEULEX3_STEP_COST > h_seulex:
        return MethodChoice("dopri5", config.dt,
                            f"auto: dopri5 (soft fiber: its stability-limited step {h_dopri:.3g} "
                            f"is cheaper than seulex3's expected step {h_seulex:.3g} at rtol "
                            f"{config.rtol:g}, which costs {SEULEX3_STEP_COST}x more)")
    return MethodChoice("seulex3", config.dt,
                        f"auto: seulex3 (stiff: |lambda_max| = {rho:.3g} limits explicit steps "
                        f"to {h_dopri:.3g}; seulex3 expects {h_seulex:.3g} at rtol "
                        f"{config.rtol:g})")


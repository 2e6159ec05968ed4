"""The fiber's adaptive Rosenbrock-W step as one compiled loop (private).

``AdaptiveIntegrator.step`` (fibersim/integrators/base.py) in Python costs ~40 us per
trial on top of ~55 us of compiled work at N = 15 (benchmarks/profile_step.py): the calls
into the kernels, the error norm, the turn limit, the controller, the projection. This is
the same loop for the Rosenbrock-W method on a fiber without a hard wall, in numba: the
integrator (``fibersim.integrators.rosenbrock``) passes its tableau and every control
constant, the norm and the step factor are the shared ``fibersim.numerics`` functions,
and a test runs both loops side by side and demands the same steps.
"""

from __future__ import annotations

import math

from numba import njit

from fibersim.model._kernels import largest_turn, normalized_state
from fibersim.model._stiff import elastic_stiffness, rosenbrock_stages
from fibersim.numerics import predictive_factor, weighted_rms_norm

STEP_ACCEPTED, STEP_FAILED_ERROR, STEP_FAILED_TURN = 0, 1, 2
"""Status codes of ``rosenbrock_step``."""


@njit(cache=True)
def rosenbrock_step(
    y,
    t,
    t_stop,
    h,
    k,
    gamma,
    stage_a,
    stage_c,
    weights,
    error_weights,
    rate0,
    rtol,
    atol,
    dt_min,
    dt_max,
    max_turn,
    turn_ahead_safety,
    order,
    safety,
    min_factor,
    max_factor,
    h_accepted,
    err_accepted,
    interacting,
):
    """One accepted step from ``(t, y)`` towards ``t_stop``, trials repeated as needed.

    Returns ``(status, t_new, y_new, h_next, f0, f1, trials, nfev, err, h_accepted,
    err_accepted)``: ``status`` is ``STEP_ACCEPTED`` or, when a trial at ``dt_min`` is
    still rejected, the reason (``y_new`` is then ``y``); ``f0``/``f1`` are the rates at
    both ends (dense output); ``trials`` counts every attempt, the accepted one included.
    ``interacting``: the RPY mobility's stages (``_stiff.rosenbrock_stages``).
    """
    stiffness = elastic_stiffness(y, k)
    trials = 0
    nfev = 0
    rate = rate0
    while True:
        step = min(h, dt_max, t_stop - t)
        last = step >= t_stop - t
        y_new, err_vec, n, f0, f1 = rosenbrock_stages(
            y,
            k,
            stiffness,
            step,
            gamma,
            stage_a,
            stage_c,
            weights,
            error_weights,
            rate,
            interacting,
        )
        trials += 1
        nfev += n
        rate = f0  # a retry starts from the same rate
        err = weighted_rms_norm(y, y_new, err_vec, rtol, atol)
        turn = largest_turn(y, y_new)
        accepted = err <= 1.0 and math.isfinite(err)
        factor, h_accepted, err_accepted = predictive_factor(
            step, err, accepted, order, safety, min_factor, max_factor, h_accepted, err_accepted
        )
        proposal = step * factor
        reason = STEP_FAILED_ERROR
        if accepted and turn > max_turn:  # resolve the motion, not only the error
            accepted = False
            proposal = min(proposal, 0.7 * step * max_turn / turn)
            reason = STEP_FAILED_TURN
        if accepted:
            if turn > 0.0:
                proposal = min(proposal, turn_ahead_safety * step * max_turn / turn)
            if not last or proposal < h:
                h = min(max(proposal, dt_min), dt_max)
            t_new = t_stop if last else t + step
            return (
                STEP_ACCEPTED,
                t_new,
                normalized_state(y_new),
                h,
                f0,
                f1,
                trials,
                nfev,
                err,
                h_accepted,
                err_accepted,
            )
        if step <= dt_min * (1 + 1e-12):
            return (reason, t, y.copy(), h, f0, f1, trials, nfev, err, h_accepted, err_accepted)
        h = max(proposal, dt_min)


__all__ = ["rosenbrock_step", "STEP_ACCEPTED", "STEP_FAILED_ERROR", "STEP_FAILED_TURN"]

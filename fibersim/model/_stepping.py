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

import numpy as np
from numba import njit

from fibersim.model._kernels import end_to_end, largest_turn, normalized_state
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


@njit(cache=True)
def hermite_frame(t, t0, y0, f0, t1, y1, f1):
    """The cubic Hermite interpolant of a step at ``t``, projected: the arithmetic of
    ``RosenbrockW.interpolate`` element by element (the same numbers)."""
    h = t1 - t0
    s = min(max((t - t0) / h, 0.0), 1.0)
    u2 = (1 - s) * (1 - s)  # as RosenbrockW.interpolate (not ** 2: pow's rounding)
    h00 = (1 + 2 * s) * u2
    h10 = s * u2
    h01 = s * s * (3 - 2 * s)
    h11 = s * s * (s - 1)
    out = np.empty(y0.shape[0])
    for m in range(y0.shape[0]):
        out[m] = h00 * y0[m] + h01 * y1[m] + h * (h10 * f0[m] + h11 * f1[m])
    return normalized_state(out)


@njit(cache=True)
def rosenbrock_advance(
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
    max_steps,
    next_save,
    save_every,
    done,
):
    r"""Up to ``max_steps`` accepted ``rosenbrock_step``\ s from ``(t, y)`` towards ``t_stop``,
    with the frames they pass interpolated (dense output), in one call.

    The run loop's per-step work in Python (the call into compiled code, the frames) is the
    larger part of a small fiber's step; batching it leaves the same steps and the same
    numbers. Frames are due at ``next_save``, ``next_save + save_every``, ... below
    ``done`` and below each step's end by a relative 1e-12, exactly as ``run`` saves them.

    Returns ``(status, steps, t0, y0, f0, t, y, f1, h, h_accepted, err_accepted, trials,
    nfev, err, step_t, step_height, step_p, frame_t, frame_y, frame_step, next_save)``:
    ``status`` that of the last ``rosenbrock_step`` (non-zero: it failed, the state is
    the last accepted one); ``(t0, y0, f0)`` the start of the last accepted step (dense
    output); per accepted step its end time, the centre's height ``y[1]`` and the
    end-to-end unit vector; the frames with their times and the count of accepted steps
    of this call when each was saved.
    """
    size = y.shape[0]
    n, ball, socket = k.n_beads, k.ball_arm, k.socket_arm
    step_t = np.empty(max_steps)
    step_height = np.empty(max_steps)
    step_p = np.empty((max_steps, 3))
    frame_t = np.empty(max_steps + 4)
    frame_y = np.empty((max_steps + 4, size))
    frame_step = np.empty(max_steps + 4, dtype=np.int64)
    frames = 0
    trials = 0
    nfev = 0
    err = 0.0
    status = STEP_ACCEPTED
    steps = 0
    rate = rate0
    t0, y0, f0 = t, y, rate0
    f1 = rate0
    while steps < max_steps and t < t_stop:
        result = rosenbrock_step(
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
            rate,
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
        )
        status, t_new, y_new, h, g0, g1, n_trials, n_fev, err, h_accepted, err_accepted = result
        trials += n_trials
        nfev += n_fev
        if status != STEP_ACCEPTED:
            break
        t0, y0, f0 = t, y, g0
        t, y, f1 = t_new, y_new, g1
        rate = g1
        step_t[steps] = t
        step_height[steps] = y[1]
        p = end_to_end(y, n, ball, socket)
        step_p[steps, 0], step_p[steps, 1], step_p[steps, 2] = p[0], p[1], p[2]
        steps += 1
        while next_save < t * (1 - 1e-12) and next_save < done:
            if frames == frame_t.shape[0]:  # a step longer than several frame intervals
                frame_t = np.concatenate((frame_t, np.empty(frames)))
                frame_y = np.concatenate((frame_y, np.empty((frames, size))))
                frame_step = np.concatenate((frame_step, np.empty(frames, dtype=np.int64)))
            frame_t[frames] = next_save
            frame_y[frames] = hermite_frame(next_save, t0, y0, f0, t, y, f1)
            frame_step[frames] = steps
            frames += 1
            next_save += save_every
    return (
        status,
        steps,
        t0,
        y0,
        f0,
        t,
        y,
        f1,
        h,
        h_accepted,
        err_accepted,
        trials,
        nfev,
        err,
        step_t[:steps],
        step_height[:steps],
        step_p[:steps],
        frame_t[:frames].copy(),
        frame_y[:frames].copy(),  # not views of the larger buffer: a run keeps every frame
        frame_step[:frames].copy(),
        next_save,
    )


__all__ = [
    "rosenbrock_step",
    "rosenbrock_advance",
    "hermite_frame",
    "STEP_ACCEPTED",
    "STEP_FAILED_ERROR",
    "STEP_FAILED_TURN",
]

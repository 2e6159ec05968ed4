"""`run()`: one fiber from its configuration to a `SimulationResult`.

Data flows one way: ``RunConfig`` (frozen, validated) -> initial state -> integrator
steps (``Stepper``) -> observers (frames, orbit crossings) -> ``SimulationResult``.
A run that goes unstable stops with status ``"unstable"`` and a message that says
what to change; frames saved before it stay valid, nothing non-finite is kept.
"""

from __future__ import annotations

import sys
import time as _time
from typing import Any

import numpy as np

from fibersim.integrators import StepFailure
from fibersim.integrators.stability import stable_step_estimate
from fibersim.model import initial
from fibersim.model.fiber import FiberModel
from fibersim.model.geometry import bead_positions, body_axes, joint_gaps
from fibersim.science.orbits import summarize_orbit
from fibersim.simulate.choice import choose_method
from fibersim.simulate.config import RunConfig
from fibersim.simulate.result import SimulationResult
from fibersim.simulate.stepper import Stepper, UnstableError


def run(config: RunConfig, progress: bool = False, model: FiberModel | None = None
        ) -> SimulationResult:
    """Integrate one fiber and return its frames and observables.

    Never raises for an unstable run: the result carries ``status="unstable"``
    (or ``"failed"`` when an adaptive step could not be made, ``"interrupted"``
    on Ctrl-C) and the frames completed before it.
    """
    model = FiberModel(config.model) if model is None else model
    if config.method == "auto":
        choice = choose_method(config, model)
        method, dt, reason = choice.method, choice.dt, choice.reason
    else:
        method, dt, reason = config.method, config.dt, f"chosen by the user: {config.method}"
    fib, flow = config.model.fiber, config.model.flow
    t_end = config.duration()
    save_every = config.save_every
    if save_every is None:
        save_every = (config.rigid_period_time() / 100.0
                      if flow.kind in ("shear", "parabolic") else t_end / 200.0)
    stepper = Stepper(model, method, config.initial_state(), dt=dt, rtol=config.rtol,
                      atol=config.atol)
    integ = stepper.integrator
    frames_t, frames_y, frames_step = [], [], []
    status, message = "ok", ""
    start = _time.perf_counter()

    def save(t: float | None = None) -> None:
        """Save the current state, or the interpolated one at ``t`` (dense output)."""
        y = stepper.y.copy() if t is None else integ.interpolate(t)  # first: all or nothing
        frames_t.append(stepper.t if t is None else t)
        frames_y.append(y)
        frames_step.append(stepper.stats.steps)

    save()
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=t_end, unit="t", file=sys.stderr, leave=False,
                   bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} [{elapsed}<{remaining}]")
    fixed = not integ.adaptive
    dense = integ.dense_output  # frames interpolated: saving never shortens a step
    save_stride = max(1, round(save_every / dt)) if fixed else 0
    next_save = save_every
    done = t_end * (1 - 1e-12)
    try:
        if fixed and config.check_stability and integ.stability_bound is not None:
            limit = stable_step_estimate(model, stepper.y, integ.stability_bound)
            if dt > limit:
                raise UnstableError(
                    f"{method} with dt = {dt:g} is beyond its linear stability limit "
                    f"dt ~ {limit:.3g} for this fiber (k_b = {fib.uniform_bending_stiffness:g}); "
                    f"use dt <= {0.8 * limit:.2g} or an adaptive/stiff method (method auto)")
        while stepper.t < done:
            t_before = stepper.t
            stepper.step(t_end if fixed or dense else min(next_save, t_end))
            if bar is not None:
                bar.update(stepper.t - t_before)
            if fixed:
                if stepper.stats.steps % save_stride == 0 or stepper.t >= done:
                    save()
            elif dense:
                while next_save < stepper.t * (1 - 1e-12) and next_save < done:
                    save(next_save)
                    next_save += save_every
                if stepper.t >= done:
                    save()
            elif stepper.t >= next_save * (1 - 1e-12) or stepper.t >= done:
                save()
                next_save += save_every
    except UnstableError as exc:
        status, message = "unstable", str(exc)
    except StepFailure as exc:
        status, message = "failed", str(exc)
    except KeyboardInterrupt:
        status, message = "interrupted", f"interrupted at t = {stepper.t:.6g}"
    finally:
        if bar is not None:
            bar.close()
    stepper.observer.flush()
    wall = _time.perf_counter() - start
    positions, quats, directors, gap = frame_arrays(model, frames_y)
    orbit = summarize_orbit(stepper.observer.crossings,
                            initial.rigid_equivalent_aspect_ratio(fib))
    return SimulationResult(
        config=config, method=method, times=np.array(frames_t), positions=positions,
        quaternions=quats, directors=directors, steps=np.array(frames_step), orbit=orbit,
        counters=stepper.stats.as_dict(), wall_time=wall, status=status, message=message,
        time_end=stepper.t, strain_end=stepper.strain, max_joint_gap=gap,
        dt_last=stepper.integrator.current_dt, method_reason=reason)


def frame_arrays(model: FiberModel, ys: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                       float]:
    """Saved states (T, 3 + 4N) -> bead positions (T, N, 3), unit quaternions (T, N, 4),
    rod directions (T, N, 3) and the largest joint gap (0 for exact joints): the arrays of
    a ``SimulationResult`` (``run`` and the app's exporter). All frames at once: the same
    arithmetic as ``model.configuration`` frame by frame."""
    fib = model.params.fiber
    ys = np.asarray(ys, dtype=float).reshape(-1, model.size)
    q = ys[:, 3:].reshape(len(ys), model.n_beads, 4)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    e, _ = body_axes(q)
    positions = bead_positions(ys[:, :3], e, fib.ball_arm, fib.socket_arm)
    gaps = joint_gaps(positions, e, fib.ball_arm, fib.socket_arm)
    return positions, q, e, float(np.max(gaps, initial=0.0))

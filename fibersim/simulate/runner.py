"""`run()`: one fiber from its configuration to a `SimulationResult`.

Data flows one way: ``RunConfig`` (frozen, validated) -> initial state -> integrator
steps (``Stepper``) -> observers (frames, orbit crossings) -> ``SimulationResult``.
A run that goes unstable stops with status ``"unstable"`` and a message that says
what to change; frames saved before it stay valid, nothing non-finite is kept. A run whose
step size collapses (below ``STALL_DT``, and more than ``MAX_STEPS`` steps to go at its
recent pace) stops with status ``"failed"`` and a message starting ``stalled:``; a run that
would save more than ``MAX_BEAD_FRAMES`` is refused before it starts. SIGINT and SIGTERM
stop it between two steps with status ``"interrupted"`` and the frames so far
(``fibersim.simulate.signals``).
"""

from __future__ import annotations

import sys
import time as _time
from typing import Any

import numpy as np

from fibersim.integrators import OdeSystem, StepFailure
from fibersim.integrators.base import Batch
from fibersim.integrators.stability import stable_step_estimate
from fibersim.model import initial
from fibersim.model.fiber import FiberModel
from fibersim.model.geometry import bead_positions, body_axes, joint_gaps
from fibersim.science.orbits import summarize_orbit
from fibersim.simulate.choice import choose_method
from fibersim.simulate.config import RunConfig
from fibersim.simulate.result import SimulationResult
from fibersim.simulate.signals import Interrupted, catch_signals, signal_name
from fibersim.simulate.stepper import Stepper, UnstableError

MAX_BEAD_FRAMES = 5_000_000
"""Most saved frames times beads a run may hold (about 1 GB at the end of the run, when the
frames become positions, quaternions and directions: ~25 doubles per bead and frame)."""

MAX_STEPS = 100_000_000
"""With a collapsed step (``STALL_DT``), a run whose recent pace would need more steps than
this to reach its end has stalled (e.g. a rest shape the joints cannot reach): at ~10 us per
step that is hours, so it stops with status ``"failed"`` and a ``stalled: ...`` message
instead of seeming to hang."""

STALL_DT = 1e-6
"""Mean step (inverse shear rates) below which an adaptive step has collapsed: the fastest
elastic relaxation of the stiffest accepted fiber (k_b* = 1e12) takes ros34pw2 steps of
~1e-3; a run held at its step limit far above this (dopri5 on a stiff fiber) is slow, not
stalled, and goes on."""

STALL_WINDOW = 2000
"""Steps between two checks of the pace (and the first check's step count)."""

BATCH_BEAD_STEPS = 4000
"""Bead-steps of one compiled batch of steps (``Stepper.advance``): a few ms at any N, so a
signal and the progress bar are seen between batches as between steps."""


class StalledError(UnstableError):
    """The step size collapsed: at its recent pace the run would not end in ``MAX_STEPS``."""


def expected_frames(t_end: float, save_every: float, dt: float | None, fixed: bool) -> int:
    """Frames a run of ``t_end`` saves every ``save_every`` (a fixed step ``dt`` saves at most
    once a step), the first and last included."""
    every = max(save_every, dt) if fixed and dt else save_every
    return int(min(t_end / every, 1e18)) + 2


def check_frame_budget(n_frames: int, beads: int, save_every: float, t_end: float) -> None:
    """``ValueError`` (naming ``save_every`` and the value that works) when ``n_frames``
    frames of ``beads`` beads exceed ``MAX_BEAD_FRAMES``."""
    if n_frames * beads <= MAX_BEAD_FRAMES:
        return
    least = t_end / max(MAX_BEAD_FRAMES // beads - 2, 1)
    raise ValueError(
        f"save_every = {save_every:.3g} over a run of t = {t_end:.6g} would save {n_frames:.3g} "
        f"frames of {beads} beads, more than the limit of {MAX_BEAD_FRAMES:.0e} frames x beads "
        f"(about 1 GB); give save_every >= {least:.3g} (--save-every) or a shorter run"
    )


def run(
    config: RunConfig, progress: bool = False, model: FiberModel | None = None
) -> SimulationResult:
    """Integrate one fiber and return its frames and observables.

    Never raises for an unstable run: the result carries ``status="unstable"``
    (or ``"failed"`` when an adaptive step could not be made or the step size collapsed,
    ``"interrupted"`` on SIGINT or SIGTERM) and the frames completed before it. Raises
    ``ValueError`` before any step when the frames would not fit (``MAX_BEAD_FRAMES``).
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
        save_every = (
            config.rigid_period_time() / 100.0
            if flow.kind in ("shear", "parabolic")
            else t_end / 200.0
        )
    assert config.atol is not None  # RunConfig.__post_init__ fills it (rtol / 100)
    stepper = Stepper(
        model, method, config.initial_state(), dt=dt, rtol=config.rtol, atol=config.atol
    )
    integ = stepper.integrator
    fixed = not integ.adaptive
    # before the first frame: a save_every far below the run's length would fill the memory
    check_frame_budget(expected_frames(t_end, save_every, dt, fixed), fib.beads, save_every, t_end)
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

        bar = tqdm(
            total=t_end,
            unit="t",
            file=sys.stderr,
            leave=False,
            bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} [{elapsed}<{remaining}]",
        )
    dense = integ.dense_output  # frames interpolated: saving never shortens a step
    save_stride = max(1, round(save_every / dt)) if fixed and dt is not None else 0
    next_save = save_every
    done = t_end * (1 - 1e-12)
    pace_t, pace_steps = stepper.t, stepper.stats.steps
    with catch_signals() as flag:
        stepper.interrupt = flag  # raised between steps, never inside a compiled step
        try:
            if (
                fixed
                and dt is not None
                and config.check_stability
                and integ.stability_bound is not None
            ):
                limit = stable_step_estimate(model, stepper.y, integ.stability_bound)
                if dt > limit:
                    raise UnstableError(
                        f"{method} with dt = {dt:g} is beyond its linear stability limit "
                        f"dt ~ {limit:.3g} for this fiber "
                        f"(k_b = {fib.uniform_bending_stiffness:g}); "
                        f"use dt <= {0.8 * limit:.2g} or an adaptive/stiff method (method auto)"
                    )

            def take(batch: Batch) -> None:
                """The frames of a batch of steps (``Stepper.advance``), in order."""
                nonlocal next_save
                frames_t.extend(batch.frame_t.tolist())
                frames_y.extend(batch.frame_y)
                frames_step.extend(batch.frame_step.tolist())
                next_save = batch.next_save

            batched = dense and stepper.can_advance
            max_steps = max(8, BATCH_BEAD_STEPS // fib.beads)
            while stepper.t < done:
                t_before = stepper.t
                if batched:  # the frames come with the batch (take)
                    stepper.advance(t_end, (next_save, save_every, done), max_steps, take)
                    if stepper.t >= done:
                        save()
                else:
                    stepper.step(t_end if fixed or dense else min(next_save, t_end))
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
                if bar is not None:
                    bar.update(stepper.t - t_before)
                if not fixed and stepper.stats.steps - pace_steps >= STALL_WINDOW:
                    _check_pace(stepper, pace_t, pace_steps, t_end)
                    pace_t, pace_steps = stepper.t, stepper.stats.steps
        except StalledError as exc:
            status, message = "failed", str(exc)  # the statuses stay those of docs/CLI.md
        except UnstableError as exc:
            status, message = "unstable", str(exc)
        except StepFailure as exc:
            status, message = "failed", str(exc)
        except KeyboardInterrupt as exc:  # Interrupted (a caught signal), or a raw Ctrl-C
            name = signal_name(exc.signum) if isinstance(exc, Interrupted) else "SIGINT"
            status, message = "interrupted", f"interrupted ({name}) at t = {stepper.t:.6g}"
        finally:
            stepper.interrupt = None
            if bar is not None:
                bar.close()
    stepper.observer.flush()
    wall = _time.perf_counter() - start
    positions, quats, directors, gap = frame_arrays(model, frames_y)
    orbit = summarize_orbit(stepper.observer.crossings, initial.rigid_equivalent_aspect_ratio(fib))
    return SimulationResult(
        config=config,
        method=method,
        times=np.array(frames_t),
        positions=positions,
        quaternions=quats,
        directors=directors,
        steps=np.array(frames_step),
        orbit=orbit,
        counters=stepper.stats.as_dict(),
        wall_time=wall,
        status=status,
        message=message,
        time_end=stepper.t,
        strain_end=stepper.strain,
        max_joint_gap=gap,
        dt_last=stepper.integrator.current_dt,
        method_reason=reason,
    )


def _check_pace(stepper: Stepper, t0: float, steps0: int, t_end: float) -> None:
    """``StalledError`` when the mean step since ``(t0, steps0)`` is below ``STALL_DT`` and
    that pace would need more than ``MAX_STEPS`` steps to reach ``t_end``."""
    steps = stepper.stats.steps - steps0
    advanced = stepper.t - t0
    remaining = t_end - stepper.t
    mean_dt = advanced / steps
    if mean_dt >= STALL_DT or (advanced > 0 and remaining / advanced * steps <= MAX_STEPS):
        return
    integ = stepper.integrator
    stiff = (
        "; or use the stiff method ros34pw2 (--method ros34pw2)"
        if integ.requires is OdeSystem
        else ""
    )
    raise StalledError(
        f"stalled: {integ.name} at t = {stepper.t:.6g}: the step size collapsed to "
        f"{mean_dt:.2g} (the last {steps} steps advanced t by {advanced:.2g}); at this pace "
        f"the run needs more than {MAX_STEPS:.0e} steps to reach t = {t_end:.6g}. The fiber "
        "is stuck in a shape its forces cannot resolve (a large intrinsic curvature or bend "
        "closing the chain on itself, or an extreme stiffness): reduce "
        f"--intrinsic-curvature / --init-bend or --bending-stiffness, or loosen rtol{stiff}"
    )


def frame_arrays(model: FiberModel, ys: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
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

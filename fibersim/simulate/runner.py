"""Running a simulation: configuration, the time loop, guards and the result.

Data flows one way: ``RunConfig`` (frozen, validated) -> initial state ->
integrator steps -> observers (frames, orbit crossings) -> ``SimulationResult``.

Guards: after every step the state must be finite, no bead may turn by more than
``MAX_ROTATION_PER_STEP`` radians in one step (an explicit method past its
stability limit does that long before NaN), and no bead may enter the wall.
A failed guard stops the run with status ``"unstable"`` and a message that says
what to change; frames saved before it stay valid, nothing non-finite is kept.
"""

from __future__ import annotations

import math
import sys
import time as _time
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from fibersim.integrators import SimulationError, StepFailure, get_integrator, make_integrator
from fibersim.integrators.base import largest_turn
from fibersim.integrators.stability import stable_step_estimate
from fibersim.model import flows, initial
from fibersim.model.fiber import FiberModel
from fibersim.model.geometry import joint_gaps
from fibersim.params import C0_MAPPINGS, ModelParams, _finite
from fibersim.science.orbits import OrbitObserver, OrbitSummary, summarize_orbit

MAX_ROTATION_PER_STEP = 0.25
"""Radians a bead may turn in one step before the run counts as unstable."""

INITIAL_KINDS = ("orbit", "angles", "arc")


class UnstableError(SimulationError):
    """The integration went unstable (blow-up, non-finite state, wall penetration)."""


@dataclass(frozen=True)
class RunConfig:
    """One simulation run.

    Parameters
    ----------
    model : ModelParams
    initial : {"orbit", "angles", "arc"}
        ``orbit``: straight (or, with ``init_bend``/``init_twist``, an arc) starting in
        the XZ plane on orbit ``orbit_constant``; ``angles``: straight along
        ``(theta0, phi0)``; ``arc``: a uniform arc along X bent in the XY plane.
    orbit_constant : float
        Initial orbit constant ``C0`` in [0, inf].
    c0_mapping : {"equivalent", "nominal"}
        Aspect ratio used to turn ``C0`` into the starting angle.
    theta0, phi0 : float
        Initial angles (radians) for ``initial="angles"``.
    init_bend, init_twist : float
        Bend and twist per joint (radians) of the initial arc.
    wall_distance : float or None
        Initial centre-of-mass distance from the wall; None: half the fiber
        length with a wall, else the height where the local shear rate is 1.
    periods, time : float or None
        Duration in rigid Jeffery periods of this fiber (at the local shear rate)
        or in time units; exactly one.
    method : str
        Integrator name or ``"auto"``.
    dt, rtol, atol : step (fixed-step methods; first trial for adaptive) and tolerances.
    save_every : float or None
        Time between saved frames (None: 1/100 of a rigid period).
    check_stability : bool
        Refuse a fixed explicit step beyond the linear stability estimate at start.
    """

    model: ModelParams = field(default_factory=ModelParams)
    initial: str = "orbit"
    orbit_constant: float = math.inf
    c0_mapping: str = "equivalent"
    theta0: float = 0.5 * math.pi
    phi0: float = 0.5 * math.pi
    init_bend: float = 0.0
    init_twist: float = 0.0
    wall_distance: float | None = None
    periods: float | None = None
    time: float | None = None
    method: str = "auto"
    dt: float | None = None
    rtol: float = 1e-6
    atol: float = 1e-8
    save_every: float | None = None
    check_stability: bool = True

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if self.initial not in INITIAL_KINDS:
            raise ValueError(f"initial must be one of {INITIAL_KINDS}, got {self.initial!r}")
        set_(self, "orbit_constant", _finite("orbit_constant", self.orbit_constant, 0.0,
                                             None, allow_inf=True))
        if self.c0_mapping not in C0_MAPPINGS:
            raise ValueError(f"c0_mapping must be one of {C0_MAPPINGS}, got {self.c0_mapping!r}")
        set_(self, "theta0", _finite("theta0", self.theta0, 0.0, math.pi))
        set_(self, "phi0", _finite("phi0", self.phi0, -2 * math.pi, 2 * math.pi))
        set_(self, "init_bend", _finite("init_bend", self.init_bend, 0.0, 3.14))
        set_(self, "init_twist", _finite("init_twist", self.init_twist, -3.14, 3.14))
        if (self.periods is None) == (self.time is None):
            raise ValueError("give exactly one of periods and time")
        if self.periods is not None:
            set_(self, "periods", _finite("periods", self.periods, 0.0, 1e6, lo_open=True))
            if self.model.flow.kind == "none":
                raise ValueError("periods needs a flow (flow 'none' has no Jeffery period); "
                                 "give time instead")
        if self.time is not None:
            set_(self, "time", _finite("time", self.time, 0.0, 1e9, lo_open=True))
        if self.method != "auto":
            get_integrator(self.method)
        if self.dt is not None:
            set_(self, "dt", _finite("dt", self.dt, 0.0, 1e3, lo_open=True))
        elif self.method != "auto" and not get_integrator(self.method).adaptive:
            raise ValueError(f"dt is required for the fixed-step method {self.method!r} "
                             "(a number in (0, 1000])")
        set_(self, "rtol", _finite("rtol", self.rtol, 0.0, 0.1, lo_open=True))
        set_(self, "atol", _finite("atol", self.atol, 0.0, 0.1, lo_open=True))
        if self.save_every is not None:
            set_(self, "save_every", _finite("save_every", self.save_every, 0.0, 1e9,
                                             lo_open=True))
        fib, flow, wall = self.model.fiber, self.model.flow, self.model.wall
        if wall.enabled and flow.channel_height <= fib.length:
            raise ValueError(f"channel_height must exceed the fiber length a_r = "
                             f"{fib.length:g} when a wall is modelled (no room for the fiber), "
                             f"got {flow.channel_height:g}")
        if self.wall_distance is not None:
            set_(self, "wall_distance", _finite("wall_distance", self.wall_distance, 0.0,
                                                flow.channel_height, lo_open=True))
        if wall.enabled:
            clearance = FiberModel(self.model).wall_clearance(self.initial_state())
            if clearance <= 0:
                raise ValueError(
                    f"wall_distance {self.start_height() + 0.5 * flow.channel_height:g} puts "
                    f"the fiber inside the wall (lowest bead surface {clearance:.3g} from it); "
                    f"it must be large enough that every bead clears the wall")

    # Derived ------------------------------------------------------------------
    def start_height(self) -> float:
        """Initial ``y`` of the centre of mass."""
        flow = self.model.flow
        if self.wall_distance is not None:
            return -0.5 * flow.channel_height + self.wall_distance
        if self.model.wall.enabled:
            return -0.5 * flow.channel_height + 0.5 * self.model.fiber.length
        return flows.unit_rate_height(flow)

    def initial_state(self) -> np.ndarray:
        fib = self.model.fiber
        r_cm = (0.0, self.start_height(), 0.0)
        if self.initial == "angles":
            direction = initial.direction_from_angles(self.theta0, self.phi0)
        elif self.initial == "arc":
            direction = np.array([1.0, 0.0, 0.0])
        else:
            theta = initial.start_angle_for_orbit(fib, self.orbit_constant, self.c0_mapping)
            direction = initial.direction_from_angles(theta, 0.5 * math.pi)
        if self.init_bend or self.init_twist or self.initial == "arc":
            return initial.arc(fib, self.init_bend, self.init_twist, direction=direction,
                               r_cm=r_cm)
        return initial.straight(fib, direction, r_cm)

    def rigid_period_time(self) -> float:
        """One rigid Jeffery period of this fiber in time units at the start height."""
        rate = abs(float(flows.local_shear_rate(self.model.flow, self.start_height())))
        if rate == 0:
            raise ValueError("the local shear rate at the start height is zero; give time "
                             "instead of periods or move the fiber (wall_distance)")
        return initial.rigid_period(self.model.fiber) / rate

    def duration(self) -> float:
        return self.time if self.time is not None else self.periods * self.rigid_period_time()

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["model"] = self.model.to_dict()
        return d


@dataclass
class SimulationResult:
    """Frames, orbit observables, counters and status of one run."""

    config: RunConfig
    method: str
    times: np.ndarray
    positions: np.ndarray
    quaternions: np.ndarray
    directors: np.ndarray
    steps: np.ndarray
    orbit: OrbitSummary
    counters: dict[str, int]
    wall_time: float
    status: str = "ok"
    message: str = ""
    time_end: float = 0.0
    strain_end: float = 0.0
    max_joint_gap: float = 0.0
    dt_last: float | None = None
    method_reason: str = ""
    _motion: dict[str, Any] | None = field(default=None, repr=False, compare=False)

    def raise_for_status(self) -> SimulationResult:
        if self.status != "ok":
            raise SimulationError(self.message)
        return self

    def summary(self) -> dict[str, Any]:
        """The ``--json`` object (keys are a public interface: docs/CLI.md)."""
        fib = self.config.model.fiber
        orbit = self.orbit

        def finite_or_none(x: float) -> float | None:
            return float(x) if math.isfinite(x) else None

        return {
            "status": self.status,
            "message": self.message,
            "method": self.method,
            "method_reason": self.method_reason,
            "beads": fib.beads,
            "aspect_ratio": fib.aspect_ratio,
            "equivalent_aspect_ratio_rigid": initial.rigid_equivalent_aspect_ratio(fib),
            "rigid_period": initial.rigid_period(fib),
            "periods": [float(p) for p in orbit.periods],
            "period_mean": finite_or_none(orbit.period_mean),
            "equivalent_aspect_ratio": finite_or_none(orbit.equivalent_aspect_ratio),
            "crossing_times": [float(t) for t in orbit.crossing_times],
            "rock_angles_deg": [float(np.degrees(a)) for a in orbit.rock_angles],
            "apparent_orbit_constants": [finite_or_none(c) for c in
                                         orbit.apparent_orbit_constants],
            "time_end": self.time_end,
            "strain_end": self.strain_end,
            "frames": int(self.times.size),
            "steps": self.counters["steps"],
            "rhs_evaluations": self.counters["nfev"],
            "jacobian_evaluations": self.counters["njev"],
            "rejected_steps": self.counters["nrejected"],
            "wall_time_s": self.wall_time,
            "max_joint_gap": self.max_joint_gap,
            "dt_last": self.dt_last,
            **self._motion_summary(),
        }

    def _motion_summary(self) -> dict[str, Any]:
        """Issue 6's keys: drift of the orbit and the class of the last period (computed once)."""
        if self._motion is not None:
            return self._motion
        from fibersim.science.classify import classify_run, drift_of_run

        drift = drift_of_run(self)
        try:
            label = classify_run(self).label
        except ValueError:  # too few frames in the last period to classify
            label = None
        self._motion = {"drift": drift.direction,
                        "drift_rate_deg_per_period": float(drift.rate_deg_per_period),
                        "classification": label}
        return self._motion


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


class Stepper:
    """One fiber advanced step by step, with the guards and the orbit observer.

    This is the single time-stepping core: ``run`` drives it to an end time and
    records frames; the web app drives it against a wall-clock budget. The model
    and integrator can be swapped between steps (``replace_model``) for live
    parameter changes that keep the state (stiffness, flow).

    Parameters
    ----------
    model : FiberModel
    method : str
        Integrator name.
    y0 : array
        Initial state.
    dt, rtol, atol : integrator settings (``dt``: fixed step or first trial step).
    dt_max : float
        Largest step of an adaptive method (kept across ``replace_model``).
    """

    def __init__(self, model: FiberModel, method: str, y0: np.ndarray, dt: float | None = None,
                 rtol: float = 1e-5, atol: float = 1e-7, dt_max: float = math.inf) -> None:
        self.method = method
        self.dt, self.rtol, self.atol, self.dt_max = dt, rtol, atol, dt_max
        self.y = np.array(y0, dtype=float)
        self.t = 0.0
        self.strain = 0.0
        self._install(model)
        self.observer = OrbitObserver()
        self.observer.update(self.t, self.strain, model.end_to_end(self.y))

    def _install(self, model: FiberModel) -> None:
        self.model = model
        # With wall hydrodynamics the lubrication functions diverge at contact, so a bead
        # surface may never reach the wall; with repulsion alone the wall is soft and only a
        # bead centre crossing it (clearance below -a) is a failure.
        self._wall_floor = 0.0 if model.params.wall.hydrodynamics_on else -0.5
        self.integrator = make_integrator(self.method, model, dt=self.dt, rtol=self.rtol,
                                          atol=self.atol, dt_max=self.dt_max)

    def replace_model(self, model: FiberModel, method: str | None = None,
                      dt: float | None = None) -> None:
        """Continue from the current state with new model parameters (same bead count)."""
        if model.n_beads != self.model.n_beads:
            raise ValueError("replace_model keeps the state: the bead count cannot change")
        old = self.integrator.stats
        if method is not None:
            self.method = method
        if dt is not None:
            self.dt = dt
        self._install(model)
        self.integrator.stats = old  # the counters run on across the change

    @property
    def stats(self):
        return self.integrator.stats

    def _rate(self, y: np.ndarray) -> float:
        return flows.local_shear_rate(self.model.params.flow, float(y[1]))

    def step(self, t_stop: float) -> None:
        """Take one accepted, guarded step towards ``t_stop`` (> ``t``).

        Raises ``UnstableError`` (blow-up, non-finite state, wall penetration) or
        ``StepFailure``; the state is left at the last good step.
        """
        integ, model = self.integrator, self.model
        t_new, y_new = integ.step(self.t, self.y, t_stop)
        if not integ.adaptive:
            # adaptive methods already reject non-finite trials and turns above
            # MAX_TURN_PER_STEP (AdaptiveIntegrator.step); fixed steps have no such check
            turn = largest_turn(self.y, y_new)  # inf when any quaternion is non-finite
            if not (math.isfinite(turn) and math.isfinite(float(y_new[:3].sum()))):
                raise UnstableError(_unstable_message(
                    self.method, self.t, integ.current_dt,
                    "the state became non-finite (NaN/inf)"))
            if turn > MAX_ROTATION_PER_STEP:
                raise UnstableError(_unstable_message(
                    self.method, self.t, integ.current_dt,
                    f"a bead turned {turn:.2f} rad in one step (blow-up)"))
        if model.params.wall.enabled and model.wall_clearance(y_new) <= self._wall_floor:
            raise UnstableError(_unstable_message(self.method, self.t, integ.current_dt,
                                                  "a bead entered the wall"))
        self.strain += 0.5 * (self._rate(self.y) + self._rate(y_new)) * (t_new - self.t)
        self.t, self.y = t_new, y_new
        self.observer.update(self.t, self.strain, model.end_to_end(y_new))

    def advance_to(self, t_target: float, max_wall: float | None = None) -> bool:
        """Step until ``t_target`` (or until ``max_wall`` seconds pass); True if reached."""
        deadline = None if max_wall is None else _time.perf_counter() + max_wall
        while self.t < t_target * (1 - 1e-12):
            self.step(t_target)
            if deadline is not None and _time.perf_counter() > deadline:
                return self.t >= t_target * (1 - 1e-12)
        return True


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
        save_every = (config.rigid_period_time() / 100.0 if flow.kind != "none"
                      else t_end / 200.0)
    stepper = Stepper(model, method, config.initial_state(), dt=dt, rtol=config.rtol,
                      atol=config.atol)
    integ = stepper.integrator
    frames_t, frames_y, frames_step = [], [], []
    status, message = "ok", ""
    start = _time.perf_counter()

    def save() -> None:
        frames_t.append(stepper.t)
        frames_y.append(stepper.y.copy())
        frames_step.append(stepper.stats.steps)

    save()
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=t_end, unit="t", file=sys.stderr, leave=False,
                   bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} [{elapsed}<{remaining}]")
    fixed = not integ.adaptive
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
            stepper.step(t_end if fixed else min(next_save, t_end))
            if bar is not None:
                bar.update(stepper.t - t_before)
            if fixed:
                if stepper.stats.steps % save_stride == 0 or stepper.t >= done:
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
    a ``SimulationResult`` (``run`` and the app's exporter)."""
    fib = model.params.fiber
    confs = [model.configuration(y) for y in np.asarray(ys, dtype=float)]
    gap = max((float(np.max(joint_gaps(c.positions, c.axes, fib.ball_arm, fib.socket_arm),
                            initial=0.0)) for c in confs), default=0.0)
    return (np.array([c.positions for c in confs]), np.array([c.quaternions for c in confs]),
            np.array([c.axes for c in confs]), gap)


def _unstable_message(method: str, t: float, dt: float | None, what: str) -> str:
    step = f" with dt = {dt:.3g}" if dt else ""
    advice = (f"reduce dt (try {0.25 * dt:.2g}) or use an adaptive or stiff method "
              "(method auto)" if dt else "tighten rtol or use a stiff method")
    return f"unstable: {method}{step} at t = {t:.6g}: {what}; {advice}"


__all__ = ["RunConfig", "SimulationResult", "Stepper", "UnstableError", "run", "choose_method",
           "frame_arrays"]

"""A run's configuration: the model, the initial state, the duration and the integrator settings."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from fibersim.integrators import get_integrator
from fibersim.model import flows, initial
from fibersim.model.elastoviscous import bending_stiffness_for
from fibersim.model.fiber import FiberModel
from fibersim.parameters import ATOL_PER_RTOL, BY_NAME, INITIAL_KINDS
from fibersim.parameters import default as _default
from fibersim.params import (
    C0_MAPPINGS,
    ModelParams,
    _declared,
    _finite,
    model_params_from_flat,
    split_flat,
)

__all__ = ["INITIAL_KINDS", "RunConfig", "run_config_from_flat"]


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
        Duration in rigid Jeffery periods of this fiber (at the local shear rate; shear and
        parabolic flow only) or in time units; exactly one.
    method : str
        Integrator name or ``"auto"``.
    dt, rtol, atol : step (fixed-step methods; first trial for adaptive) and tolerances;
        ``atol`` None (the default) is ``rtol / 100`` (``ATOL_PER_RTOL``), as on the command
        line and in sweeps. Defaults (``fibersim.parameters.TABLE``): ``rtol = DEFAULT_RTOL``
        (1e-4, the measured ``standard`` accuracy; ``ACCURACY_PRESETS["orbit"]`` for orbit
        constants and drift directions, docs/INTEGRATORS.md "Default tolerance").
    save_every : float or None
        Time between saved frames (None: 1/100 of a rigid period).
    check_stability : bool
        Refuse a fixed explicit step beyond the linear stability estimate at start.
    elastoviscous_number : float or None
        ``mu_bar`` (``fibersim.model.elastoviscous``): when given, the fiber's bending
        stiffness is replaced by the ``k_b*`` that has it in this flow (uniform over the
        joints; the twist follows ``twist_ratio`` unless ``twisting_stiffness`` is set).
        None (the default): the fiber's own ``k_b*``.
    """

    # the defaults are declared once, in fibersim.parameters.TABLE
    model: ModelParams = field(default_factory=ModelParams)
    initial: str = _default("initial")
    orbit_constant: float = _default("orbit_constant")
    c0_mapping: str = _default("c0_mapping")
    theta0: float = _default("theta0")
    phi0: float = _default("phi0")
    init_bend: float = _default("init_bend")
    init_twist: float = _default("init_twist")
    wall_distance: float | None = _default("wall_distance")
    periods: float | None = _default("periods")
    time: float | None = _default("time")
    method: str = _default("method")
    dt: float | None = _default("dt")
    rtol: float = _default("rtol")
    atol: float | None = _default("atol")  # None: rtol * ATOL_PER_RTOL
    save_every: float | None = _default("save_every")
    check_stability: bool = _default("check_stability")
    elastoviscous_number: float | None = _default("elastoviscous_number")

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if self.elastoviscous_number is not None:
            mu_bar = _declared("elastoviscous_number", self.elastoviscous_number)
            kb = bending_stiffness_for(mu_bar, self.model.fiber, self.model.flow)
            hi = BY_NAME["bending_stiffness"].high
            if hi is not None and kb > hi:
                raise ValueError(
                    f"elastoviscous_number {mu_bar:g} needs k_b* = {kb:.4g}, above the "
                    f"largest bending stiffness {hi:g}; give mu_bar >= "
                    f"{mu_bar * kb / hi:.3g}"
                )
            fiber = replace(self.model.fiber, bending_stiffness=kb)
            set_(self, "elastoviscous_number", mu_bar)
            set_(self, "model", replace(self.model, fiber=fiber))
        if self.initial not in INITIAL_KINDS:
            raise ValueError(f"initial must be one of {INITIAL_KINDS}, got {self.initial!r}")
        set_(self, "orbit_constant", _declared("orbit_constant", self.orbit_constant))
        if self.c0_mapping not in C0_MAPPINGS:
            raise ValueError(f"c0_mapping must be one of {C0_MAPPINGS}, got {self.c0_mapping!r}")
        set_(self, "theta0", _declared("theta0", self.theta0))
        set_(self, "phi0", _declared("phi0", self.phi0))
        set_(self, "init_bend", _declared("init_bend", self.init_bend))
        set_(self, "init_twist", _declared("init_twist", self.init_twist))
        if (self.periods is None) == (self.time is None):
            raise ValueError("give exactly one of periods and time")
        if self.periods is not None:
            set_(self, "periods", _declared("periods", self.periods))
            if self.model.flow.kind == "none":
                raise ValueError(
                    "periods needs a flow (flow 'none' has no Jeffery period); give time instead"
                )
            if self.model.flow.linear:
                raise ValueError(
                    f"periods is for shear and parabolic flow (rigid Jeffery "
                    f"periods of simple shear); flow {self.model.flow.kind!r} "
                    f"needs time instead (in 1/rate: strain)"
                )
        if self.time is not None:
            set_(self, "time", _declared("time", self.time))
        if self.method != "auto":
            get_integrator(self.method)
        if self.dt is not None:
            set_(self, "dt", _declared("dt", self.dt))
        elif self.method != "auto" and not get_integrator(self.method).adaptive:
            raise ValueError(
                f"dt is required for the fixed-step method {self.method!r} (a number in (0, 1000])"
            )
        set_(self, "rtol", _declared("rtol", self.rtol))
        if self.atol is None:
            set_(self, "atol", self.rtol * ATOL_PER_RTOL)
        set_(self, "atol", _declared("atol", self.atol))
        if self.save_every is not None:
            set_(self, "save_every", _declared("save_every", self.save_every))
        fib, flow, wall = self.model.fiber, self.model.flow, self.model.wall
        if wall.enabled and flow.channel_height <= fib.length:
            raise ValueError(
                f"channel_height must exceed the fiber length a_r = "
                f"{fib.length:g} when a wall is modelled (no room for the fiber), "
                f"got {flow.channel_height:g}"
            )
        if self.wall_distance is not None:
            set_(
                self,
                "wall_distance",
                _finite(
                    "wall_distance", self.wall_distance, 0.0, flow.channel_height, lo_open=True
                ),
            )
        if wall.enabled:
            clearance = FiberModel(self.model).wall_clearance(self.initial_state())
            if clearance <= 0:
                raise ValueError(
                    f"wall_distance {self.start_height() + 0.5 * flow.channel_height:g} puts "
                    f"the fiber inside the wall (lowest bead surface {clearance:.3g} from it); "
                    f"it must be large enough that every bead clears the wall"
                )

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
            return initial.arc(fib, self.init_bend, self.init_twist, direction=direction, r_cm=r_cm)
        return initial.straight(fib, direction, r_cm)

    def rigid_period_time(self) -> float:
        """One rigid Jeffery period of this fiber in time units at the start height."""
        rate = abs(float(flows.local_shear_rate(self.model.flow, self.start_height())))
        if rate == 0:
            raise ValueError(
                "the local shear rate at the start height is zero; give time "
                "instead of periods or move the fiber (wall_distance)"
            )
        return initial.rigid_period(self.model.fiber) / rate

    def duration(self) -> float:
        if self.time is not None:
            return self.time
        assert self.periods is not None  # __post_init__: exactly one of periods and time
        return self.periods * self.rigid_period_time()

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["model"] = self.model.to_dict()
        return d


def run_config_from_flat(values: Mapping[str, Any]) -> RunConfig:
    """The one mapper from flat parameter names to a ``RunConfig`` (command line, sweeps).

    Parameters
    ----------
    values : mapping
        Canonical flat names (``fibersim.params.PARAMETERS``, no aliases) to values in
        model units (radians). The model's names go through
        ``fibersim.params.model_params_from_flat`` (missing ones take their declared
        default; ``channel_height`` missing or None: 25, 50 with the wall); the ``run``
        names become ``RunConfig`` fields (missing: their default; ``atol`` None:
        ``rtol / 100``). Exactly one of ``periods`` and ``time`` must be given.

    Returns
    -------
    RunConfig
        Validated (``ValueError`` naming the parameter and its valid range otherwise).
    """
    if values.get("elastoviscous_number") is not None:
        if values.get("bending_stiffness") is not None:
            raise ValueError(
                "elastoviscous_number and bending_stiffness both set the bending stiffness "
                "(mu_bar = 8 pi eta gammadot L^4/(B c), B = k_b* l); give one of them"
            )
        values = {k: v for k, v in values.items() if k != "bending_stiffness"}
    run_kw = split_flat(values)["run"]
    model = model_params_from_flat({k: v for k, v in values.items() if BY_NAME[k].section != "run"})
    return RunConfig(model=model, **run_kw)

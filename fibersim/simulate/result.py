"""What one run returns: frames, orbit observables, counters, status (the `--json` summary)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fibersim.integrators import SimulationError
from fibersim.model import initial
from fibersim.model.elastoviscous import elastoviscous_number, slenderness
from fibersim.science.bend import largest_even_bend
from fibersim.science.orbits import OrbitSummary
from fibersim.simulate.config import RunConfig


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

        # a still fluid turns nothing: every crossing sits at strain 0, so a "period" would be
        # 0 and an orbit constant meaningless; the crossings themselves are still reported
        still = self.config.model.flow.kind == "none"
        return {
            "status": self.status,
            "message": self.message,
            "method": self.method,
            "method_reason": self.method_reason,
            "beads": fib.beads,
            "hydrodynamics": self.config.model.hydrodynamics,
            "aspect_ratio": fib.aspect_ratio,
            "bending_stiffness": fib.uniform_bending_stiffness,
            # the field's number beside k_b* (fibersim.model.elastoviscous: B = k_b* l,
            # L = N l, eps = d/L); None in a still fluid
            "mu_bar": elastoviscous_number(fib, self.config.model.flow),
            "mu_bar_eps": slenderness(fib),
            "max_even_bend_deg": float(np.degrees(largest_even_bend(self.directors))),
            "flow": self.config.model.flow.kind,
            "velocity_gradient": (
                self.config.model.flow.gradient.tolist() if self.config.model.flow.linear else None
            ),
            "equivalent_aspect_ratio_rigid": initial.rigid_equivalent_aspect_ratio(fib),
            "rigid_period": initial.rigid_period(fib),
            "periods": [] if still else [float(p) for p in orbit.periods],
            "period_mean": None if still else finite_or_none(orbit.period_mean),
            "equivalent_aspect_ratio": (
                None if still else finite_or_none(orbit.equivalent_aspect_ratio)
            ),
            "crossing_times": [float(t) for t in orbit.crossing_times],
            "rock_angles_deg": [float(np.degrees(a)) for a in orbit.rock_angles],
            "apparent_orbit_constants": []
            if still
            else [finite_or_none(c) for c in orbit.apparent_orbit_constants],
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
        """The motion keys: drift of the orbit, the class of the last period by the window
        classifier, and the app's per-period classes (computed once).

        ``period_classes`` are the classes of the completed periods by the rule the app
        shows (``fibersim.science.periods``: measures a person can check on screen; periods
        bounded by flips), ``headline_class`` the class that holds over the last three of
        them ("changing" when they differ, None before three). In a still fluid
        (``flow="none"``) there is no orbit: ``drift`` and its rate are None,
        ``classification`` is ``NO_FLOW`` ("no flow: no period, drift or class") and there
        are no periods.
        """
        if self._motion is not None:
            return self._motion
        from fibersim.science.classify import NO_FLOW, NO_ROTATION, classify_run
        from fibersim.science.drift import drift_of_run
        from fibersim.science.periods import headline, periods_of_trajectory

        if self.config.model.flow.kind == "none":
            self._motion = {
                "drift": None,
                "drift_rate_deg_per_period": None,
                "classification": NO_FLOW,
                "period_classes": [],
                "headline_class": None,
            }
            return self._motion
        tracker = periods_of_trajectory(self.times, self.positions)
        period_classes = tracker.labels()
        drift = drift_of_run(self)
        label: str | None
        if self.config.model.flow.linear and len(self.orbit.crossing_times) < 3:
            label = NO_ROTATION  # no turn to classify (extension aligns or buckles the fiber)
        else:
            try:
                label = classify_run(self).label
            except ValueError:  # too few frames in the last period to classify
                label = None
        self._motion = {
            "drift": drift.direction,
            "drift_rate_deg_per_period": float(drift.rate_deg_per_period),
            "classification": label,
            "period_classes": period_classes,
            "headline_class": headline(period_classes),
        }
        return self._motion

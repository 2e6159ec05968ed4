"""Observables: end-to-end vector, angles, XZ-plane crossings, rock angles, periods.

The orbit is read from the end-to-end unit vector ``p = (r_N - r_1)/|r_N - r_1|``:
``theta`` is its angle from Z, ``phi`` the angle between Y and its XY projection.
``p`` crosses the XZ plane (``p_y = 0``) twice per period; at each crossing the
rock angle ``lambda_xz`` is the angle between ``p`` and Z, and a full period is
the time between crossings ``k`` and ``k + 2``. Periods are measured in strain
(``integral of the local shear rate at the centre of mass over time``), which is
time in simple shear and Chwang's local-rate scaling in parabolic flow.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from fibersim.model import jeffery


def end_to_end(positions: np.ndarray) -> np.ndarray:
    """End-to-end unit vector(s) from bead positions (..., N, 3)."""
    d = positions[..., -1, :] - positions[..., 0, :]
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def angles(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``theta`` (from Z) and ``phi`` (from Y towards X) of unit vectors, radians."""
    p = np.asarray(p, float)
    theta = np.arccos(np.clip(p[..., 2], -1.0, 1.0))
    phi = np.arctan2(p[..., 0], p[..., 1])
    return theta, phi


def rock_angle(p: np.ndarray) -> np.ndarray:
    """Angle between the (sign-free) axis ``p`` and Z, radians in [0, pi/2]."""
    p = np.asarray(p, float)
    return np.arctan2(np.hypot(p[..., 0], p[..., 1]), np.abs(p[..., 2]))


def _inverse_interpolate(xs: np.ndarray, ys: np.ndarray) -> float:
    """Value of ``y`` where ``x = 0``, by Lagrange interpolation of ``y(x)`` (x monotone)."""
    total = 0.0
    for i in range(len(xs)):
        li = 1.0
        for j in range(len(xs)):
            if j != i:
                li *= (0.0 - xs[j]) / (xs[i] - xs[j])
        total += li * ys[i]
    return float(total)


@dataclass
class Crossing:
    """One crossing of the XZ plane by the end-to-end vector."""

    time: float
    strain: float
    rock_angle: float  # radians


@dataclass
class OrbitObserver:
    """Online detector of XZ-plane crossings, fed every accepted step.

    A crossing between samples ``k`` and ``k+1`` is located by cubic inverse
    interpolation through samples ``k-1 .. k+2`` (so it is reported one sample
    late), accurate well beyond the step size.
    """

    crossings: list[Crossing] = field(default_factory=list)
    _hist: list[tuple[float, float, float, float]] = field(default_factory=list)
    _pending: bool = False

    def update(self, t: float, strain: float, p: np.ndarray | Sequence[float]) -> None:
        """Record one accepted step: time, strain and the end-to-end unit vector ``p``."""
        px, py, pz = float(p[0]), float(p[1]), float(p[2])
        self._hist.append((py, t, strain, math.atan2(math.hypot(px, py), abs(pz))))
        if len(self._hist) > 4:
            self._hist.pop(0)
        h = self._hist
        if self._pending and len(h) >= 3:
            self._emit(h[-3:] if len(h) == 3 else h[-4:])
            self._pending = False
        if len(h) >= 2 and self._sign_change(h[-2][0], h[-1][0]):
            self._pending = True

    def update_many(self, ts: np.ndarray, strains: np.ndarray, ps: np.ndarray) -> None:
        """``update`` for each of several accepted steps (times, strains, (m, 3) end-to-end
        unit vectors)."""
        for t, strain, p in zip(ts.tolist(), strains.tolist(), ps.tolist(), strict=True):
            self.update(t, strain, p)

    @staticmethod
    def _sign_change(a: float, b: float) -> bool:
        return (a < 0.0 <= b) or (a > 0.0 >= b and not (a == 0.0))

    def _emit(self, pts) -> None:
        xs = np.array([p[0] for p in pts])
        if np.all(np.diff(xs) > 0) or np.all(np.diff(xs) < 0):
            vals = [_inverse_interpolate(xs, np.array([p[k] for p in pts])) for k in (1, 2, 3)]
        else:  # not monotone over the stencil: fall back to the bracketing pair
            a, b = pts[-3], pts[-2]
            w = a[0] / (a[0] - b[0])
            vals = [a[k] + w * (b[k] - a[k]) for k in (1, 2, 3)]
        self.crossings.append(Crossing(*vals))

    def flush(self) -> None:
        """Report a crossing detected at the very last sample (end of a run)."""
        if self._pending and len(self._hist) >= 2:
            a, b = self._hist[-2], self._hist[-1]
            w = a[0] / (a[0] - b[0])
            self.crossings.append(Crossing(*(a[k] + w * (b[k] - a[k]) for k in (1, 2, 3))))
            self._pending = False


def periods_from_crossings(strains: np.ndarray) -> np.ndarray:
    """Full periods: strain between crossings ``k`` and ``k + 2``."""
    s = np.asarray(strains, float)
    return s[2:] - s[:-2] if s.size >= 3 else np.zeros(0)


def apparent_orbit_constants(rock_angles: np.ndarray, equivalent_aspect_ratio: float) -> np.ndarray:
    """``C`` from ``tan lambda_xz = C a_re`` for each crossing (inf at 90 degrees)."""
    lam = np.asarray(rock_angles, float)
    with np.errstate(divide="ignore"):
        c = np.tan(lam) / equivalent_aspect_ratio
    c[np.abs(lam - 0.5 * math.pi) < 1e-9] = math.inf
    return c


@dataclass(frozen=True)
class OrbitSummary:
    """What one run's crossings say about its orbit."""

    crossing_times: np.ndarray
    crossing_strains: np.ndarray
    rock_angles: np.ndarray  # radians
    periods: np.ndarray  # strain units
    period_mean: float
    equivalent_aspect_ratio: float
    apparent_orbit_constants: np.ndarray


def summarize_orbit(
    crossings: list[Crossing], reference_aspect_ratio: float, skip_periods: int = 0
) -> OrbitSummary:
    """Periods, rock angles and apparent orbit constants from a run's crossings.

    ``period_mean`` averages the full periods after the first ``skip_periods``;
    ``apparent_orbit_constants`` use ``reference_aspect_ratio`` (the rigid
    equivalent aspect ratio of the fiber, as in the paper).
    """
    times = np.array([c.time for c in crossings])
    strains = np.array([c.strain for c in crossings])
    lam = np.array([c.rock_angle for c in crossings])
    periods = periods_from_crossings(strains)
    use = periods[skip_periods:] if periods.size > skip_periods else periods
    mean = float(np.mean(use)) if use.size else float("nan")
    return OrbitSummary(
        times,
        strains,
        lam,
        periods,
        mean,
        jeffery.aspect_ratio_from_period(mean),
        apparent_orbit_constants(lam, reference_aspect_ratio),
    )


def fmt_orbit(c: float) -> str:
    """An orbit constant for a label, table or title: ``inf`` or the shortest float form."""
    return "inf" if math.isinf(c) else f"{c:g}"


def last_period_bounds(crossing_times) -> tuple[float, float] | None:
    """Times of the crossings that bound the last full period (crossings ``-3`` and
    ``-1``), or None with fewer than three crossings."""
    if len(crossing_times) < 3:
        return None
    return float(crossing_times[-3]), float(crossing_times[-1])

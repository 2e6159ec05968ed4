"""What the eye sees, period by period: flips, visible measures, one class per period.

A **flip** is the half turn of the end-to-end vector ``p = r_N - r_1`` between two
crossings of the XZ plane (``p_y = 0``: the fiber lies along the flow, between flips); a
**period** is two flips (crossing ``k`` to ``k + 2``). Each completed period gets a class
from four measures a person can check on screen (docs/CLASSIFY.md, "What the eye sees"):

- ``largest_bend_deg``: the largest joint bend of the period [deg];
- ``ends_turned_deg``: how far the ends turn, the largest angle between an end bond and the
  middle bond [deg];
- ``one_sided``: 0..1, how much the bend turns one way, ``|sum_j k_j| / sum_j |k_j|`` of the
  joints' turning vectors at the strongly bent frames (1: a single bend, a U or a C; 0: an
  S, whose two halves turn opposite ways and cancel);
- ``loop``: 0..1, the share of the bend (deviation of the beads from the chord) out of the
  plane the fiber turns in (0: a flat S; an S-loop curls out of it);

plus the largest tilt of ``p`` from the vorticity axis Z (a fiber that never tilts past
``SPIN_TILT_DEG`` spins about Z on its orbit: Group 2). The headline is the class that holds
over the last ``RECENT_PERIODS`` periods, else ``CHANGING``; nothing before the first full
period. Everything is read from bead positions, so the app (``PeriodTracker`` fed live) and
a stored trajectory (``periods_of_trajectory``) give the same periods and classes.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fibersim.science.classify import window_features

# --- the cuts (each placed from the motion; docs/CLASSIFY.md states why) ---------------------
RIGID_BEND_DEG = 2.0
"""A period whose largest joint bend stays below this is rigid rotation [deg] (the classifier's
2 degrees per joint, ``classify.BENT_JOINT_ANGLE``: 26 degrees over the chain as an arc)."""
SPIN_TILT_DEG = 60.0
"""A bent fiber whose end-to-end vector never tilts further than this from Z spins about the
vorticity axis on its orbit (Group 2) [deg] (``classify.GROUP3_TILT``)."""
END_TURN_DEG = 90.0
"""The ends hook over when an end bond turns past perpendicular to the middle bond [deg]:
below, the fiber flexes like a leaf spring (3A); above, it is a U or an S."""
ONE_SIDED = 0.4
"""A bend is one-sided (U, C) above this ``one_sided`` and two-sided (S) below. Measured
(docs/CLASSIFY.md): straight-started fibers, whose shape stays nearly point-symmetric (an S),
give at most 0.25 in any period; curved fibers at least 0.58. 0.4 is the middle of the gap."""
LOOP = 0.28
"""An S curls into a loop (3C2) when this share of its bend leaves the plane it turns in.
Measured (docs/CLASSIFY.md): S-turns in the shear plane give at most 0.21 in any period, the
steady S-loop (k_b* = 50, C0 = 0.5) at least 0.35 over 15 periods; 0.28 is the middle."""
STRONG_FRACTION = 0.5
"""The frames whose largest bend is at least this fraction of the period's peak are the
strongly bent ones over which ``one_sided`` is averaged."""
AZIMUTH_MIN_TILT_DEG = 1.0
"""Frames whose end-to-end vector is within this of Z have no azimuth to follow (a fiber
spinning about Z: its XY projection is round-off) and do not count towards a flip [deg]."""
RECENT_PERIODS = 3
"""The headline class is the one of all of the last this many completed periods."""
STRIP_SNAPSHOTS = 14
"""Snapshots per projection in the strip of the last half period (the paper's Figs. 13-17
show 12-16)."""
CHANGING = "changing"
"""The headline when the recent periods do not share one class."""
SPINNING = "spinning, no flips"
"""What the period count says for a fiber that never flips (spinning about Z, C0 = 0)."""

CUTS = {
    "largest_bend_deg": RIGID_BEND_DEG,
    "max_tilt_deg": SPIN_TILT_DEG,
    "ends_turned_deg": END_TURN_DEG,
    "one_sided": ONE_SIDED,
    "loop": LOOP,
}
"""Each measure's cut, for margins (``margins``)."""


@dataclass(frozen=True)
class PeriodClass:
    """One completed period: its time span, its measures and its class.

    Attributes
    ----------
    index : int
        1 for the first completed period.
    t_start, t_end : float
        The crossings that bound it [time units].
    label : str
        ``"rigid"``, ``"2"``, ``"3A"``, ``"3B"``, ``"3C1"`` or ``"3C2"``.
    measures : dict
        ``largest_bend_deg``, ``ends_turned_deg``, ``one_sided``, ``loop``, ``max_tilt_deg``.
    """

    index: int
    t_start: float
    t_end: float
    label: str
    measures: dict[str, float] = field(default_factory=dict)


def one_sidedness(positions: np.ndarray) -> float:
    """``one_sided`` of a window (T, N, 3): coherence of the bend over its strong frames.

    Per frame, the turning vectors ``k_j`` (angle of joint j along ``b_j x b_{j+1}``) give
    ``|sum_j k_j| / sum_j |k_j|``; the result is its mean over the frames bent past
    ``STRONG_FRACTION`` of the window's peak, weighted by ``sum_j |k_j|^2``. 0 without a bend.
    """
    bonds = np.diff(positions, axis=1)
    bonds = bonds / np.linalg.norm(bonds, axis=-1, keepdims=True)
    cross = np.cross(bonds[:, :-1], bonds[:, 1:])
    sin_t = np.linalg.norm(cross, axis=-1)
    angle = np.arctan2(sin_t, np.einsum("tjk,tjk->tj", bonds[:, :-1], bonds[:, 1:]))
    kvec = cross * (angle / np.maximum(sin_t, 1e-300))[..., None]
    peak_per_frame = angle.max(axis=1)
    peak = float(peak_per_frame.max()) if peak_per_frame.size else 0.0
    if peak <= 0.0:
        return 0.0
    strong = peak_per_frame >= STRONG_FRACTION * peak
    coherence = np.linalg.norm(kvec.sum(axis=1), axis=-1) / np.maximum(angle.sum(axis=1), 1e-300)
    w = (angle**2).sum(axis=1)[strong]
    return float((coherence[strong] * w).sum() / w.sum()) if w.sum() > 0 else 0.0


def period_measures(positions: Any) -> dict[str, float]:
    """The measures of one period's frames (T, N, 3) (see the module docstring)."""
    pos = np.asarray(positions, dtype=float)
    f = window_features(pos)
    return {
        "largest_bend_deg": float(f["max_bend_deg"]),
        "ends_turned_deg": float(f["max_end_turn_deg"]),
        "one_sided": one_sidedness(pos),
        "loop": float(f["bend_vertical_fraction"]),
        "max_tilt_deg": float(f["max_tilt_deg"]),
    }


def decide(m: dict[str, float]) -> str:
    """The class of a period from its measures (docs/CLASSIFY.md, in this order)."""
    if m["largest_bend_deg"] < RIGID_BEND_DEG:
        return "rigid"
    if m["max_tilt_deg"] < SPIN_TILT_DEG:
        return "2"
    if m["ends_turned_deg"] < END_TURN_DEG:
        return "3A"
    if m["one_sided"] >= ONE_SIDED:
        return "3B"
    return "3C2" if m["loop"] >= LOOP else "3C1"


def deciding_cuts(label: str) -> tuple[str, ...]:
    """The measures whose cuts decide ``label`` (those a margin is measured from)."""
    chain = {
        "rigid": ("largest_bend_deg",),
        "2": ("largest_bend_deg", "max_tilt_deg"),
        "3A": ("largest_bend_deg", "max_tilt_deg", "ends_turned_deg"),
        "3B": ("largest_bend_deg", "max_tilt_deg", "ends_turned_deg", "one_sided"),
        "3C1": ("largest_bend_deg", "max_tilt_deg", "ends_turned_deg", "one_sided", "loop"),
        "3C2": ("largest_bend_deg", "max_tilt_deg", "ends_turned_deg", "one_sided", "loop"),
    }
    return chain[label]


def margins(m: dict[str, float], label: str) -> dict[str, float]:
    """Distance of each deciding measure from its cut (the units of the measure), >= 0 when
    the measure is on ``label``'s side."""
    out = {}
    for name in deciding_cuts(label):
        cut = CUTS[name]
        # which side the label needs: below the cut for these, above for the others
        below = (
            (name == "largest_bend_deg" and label == "rigid")
            or (name == "max_tilt_deg" and label == "2")
            or (name == "ends_turned_deg" and label == "3A")
            or (name == "one_sided" and label in ("3C1", "3C2"))
            or (name == "loop" and label == "3C1")
        )
        out[name] = (cut - m[name]) if below else (m[name] - cut)
    return out


def describe_measures(m: dict[str, float]) -> str:
    """The measures in words: ``"largest joint bend 48 deg, ends turned 152 deg, bend
    two-sided: S (0.00), loop 0.01"``."""
    sided = "one-sided: U" if m["one_sided"] >= ONE_SIDED else "two-sided: S"
    return (
        f"largest joint bend {m['largest_bend_deg']:.0f} deg, ends turned "
        f"{m['ends_turned_deg']:.0f} deg, bend {sided} ({m['one_sided']:.2f}), "
        f"out of plane {m['loop']:.2f}, tilt from Z up to {m['max_tilt_deg']:.0f} deg"
    )


def headline(labels: list[str], recent: int = RECENT_PERIODS) -> str | None:
    """The class that holds over the last ``recent`` periods; ``CHANGING`` when they differ;
    None before ``recent`` periods are complete."""
    if len(labels) < recent:
        return None
    last = labels[-recent:]
    return last[0] if all(x == last[0] for x in last) else CHANGING


class PeriodTracker:
    """Flips, periods and their classes from frames pushed one at a time (bounded memory).

    Parameters
    ----------
    max_frames : int
        Frames kept of the period in progress (its flips need them all); a fiber that never
        flips keeps only the newest ``max_frames``.
    kept_periods : int
        Completed periods remembered.
    """

    def __init__(self, max_frames: int = 4000, kept_periods: int = 200) -> None:
        for name, value, low in (("max_frames", max_frames, 4), ("kept_periods", kept_periods, 1)):
            if not isinstance(value, int) or isinstance(value, bool) or value < low:
                raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
        self.max_frames = max_frames
        self.kept_periods = kept_periods
        self.reset()

    def reset(self) -> None:
        """Forget every frame, flip and period (a new fiber)."""
        self.periods: deque[PeriodClass] = deque(maxlen=self.kept_periods)
        self.crossing_times: list[float] = []
        """The counted XZ crossings: the last three only (a period needs three)."""
        self.crossings = 0
        self.frames_seen = 0
        self.first_time: float | None = None
        self.last_time: float | None = None
        self.last_half: tuple[np.ndarray, np.ndarray] | None = None
        """(times, positions) of the last completed half period (a flip)."""
        self._frames: deque[tuple[float, np.ndarray]] = deque(maxlen=self.max_frames)
        self._psi: float | None = None  # unwrapped azimuth of p in XY [rad]
        self._psi_at_crossing: float | None = None
        self._psi_start: float | None = None
        self._prev_py: float | None = None
        self._prev_t: float | None = None

    @property
    def completed(self) -> int:
        """Periods completed: one per two flips after the first crossing."""
        return max(self.crossings - 1, 0) // 2

    def push(self, time: float, positions: Any) -> PeriodClass | None:
        """Add one frame (N, 3); return the period it completes, if any."""
        pos = np.asarray(positions, dtype=float)
        if self._frames and pos.shape != self._frames[-1][1].shape:
            self.reset()  # the bead count changed: another fiber
        self.frames_seen += 1
        if self.first_time is None:
            self.first_time = float(time)
        self.last_time = float(time)
        self._frames.append((float(time), pos))
        p = pos[-1] - pos[0]
        norm = float(np.linalg.norm(p))
        if norm == 0.0:
            return None
        tilt = math.degrees(math.atan2(math.hypot(p[0], p[1]), abs(p[2])))
        if tilt < AZIMUTH_MIN_TILT_DEG:
            return None  # along Z: no azimuth, nothing turns in XY
        psi = math.atan2(p[1], p[0])
        if self._psi is None:
            self._psi = self._psi_start = psi
        else:
            self._psi += (psi - self._psi + math.pi) % (2 * math.pi) - math.pi
        py = float(p[1])
        done = None
        if self._prev_py is not None and (self._prev_py < 0.0) != (py < 0.0):
            # a sign change of p_y counts as a crossing only after a quarter turn since the
            # last one (or the start): jitter about the XZ plane is not a flip
            ref = self._psi_at_crossing if self._psi_at_crossing is not None else self._psi_start
            assert ref is not None
            if abs(self._psi - ref) >= 0.5 * math.pi:
                t_prev = self._prev_t if self._prev_t is not None else time
                # linear interpolation of the crossing time between the two frames
                frac = self._prev_py / (self._prev_py - py) if self._prev_py != py else 1.0
                done = self._crossing(t_prev + frac * (time - t_prev))
        self._prev_py, self._prev_t = py, float(time)
        return done

    def _crossing(self, t_cross: float) -> PeriodClass | None:
        self.crossings += 1
        self._psi_at_crossing = self._psi
        self.crossing_times = (self.crossing_times + [t_cross])[-3:]
        if len(self.crossing_times) >= 2:
            t0 = self.crossing_times[-2]
            half = [(t, x) for t, x in self._frames if t0 <= t <= t_cross]
            if len(half) >= 2:
                self.last_half = (np.array([t for t, _ in half]), np.stack([x for _, x in half]))
        if self.crossings < 3 or (self.crossings - 1) % 2:
            return None
        t_start = self.crossing_times[0]
        frames = [x for t, x in self._frames if t_start <= t <= t_cross]
        while self._frames and self._frames[0][0] < self.crossing_times[-1]:
            self._frames.popleft()  # the next period starts at this crossing
        if len(frames) < 4:
            return None
        m = period_measures(np.stack(frames))
        rec = PeriodClass(self.completed, t_start, t_cross, decide(m), m)
        self.periods.append(rec)
        return rec

    def labels(self) -> list[str]:
        return [p.label for p in self.periods]

    def headline(self) -> str | None:
        return headline(self.labels())

    def spinning(self, watched: float) -> bool:
        """No flip at all over ``watched`` time units of frames (a fiber spinning about Z)."""
        if self.crossings or self.first_time is None or self.last_time is None:
            return False
        return self.last_time - self.first_time >= watched


def periods_of_trajectory(times: Any, positions: Any) -> PeriodTracker:
    """Feed a stored trajectory (times (T,), positions (T, N, 3)) through a ``PeriodTracker``."""
    t = np.asarray(times, dtype=float)
    pos = np.asarray(positions, dtype=float)
    if pos.ndim != 3 or pos.shape[0] != t.shape[0]:
        raise ValueError(f"positions must be (T, N, 3) with T = {t.shape[0]}, got {pos.shape}")
    tracker = PeriodTracker(max_frames=max(4000, len(t)))
    for k in range(len(t)):
        tracker.push(float(t[k]), pos[k])
    return tracker


def strip_frames(half: tuple[np.ndarray, np.ndarray], count: int = STRIP_SNAPSHOTS) -> np.ndarray:
    """``count`` evenly spaced frames (count, N, 3) of a half period (times, positions)."""
    _, pos = half
    idx = np.linspace(0, len(pos) - 1, min(count, len(pos))).round().astype(int)
    return np.asarray(pos)[idx]

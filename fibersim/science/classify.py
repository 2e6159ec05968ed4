"""Automatic classifier of configurational dynamics (the drift rule: ``science.drift``).

Everything is computed from bead positions alone, so the same code runs on a
``SimulationResult``, an H5MD trajectory or the app's live window.

Classes (Arlov, Forgacs & Mason, as Skjetne, Ross & Klingenberg 1997 use them,
docs/CLASSIFY.md): ``"rigid"`` (no significant bending), ``"1"`` flexible spin, ``"2"``
flexible spin-rotation, ``"3A"`` springy rotation, ``"3B"`` U-turn (snake turn),
``"3C1"`` pure S-turn, ``"3C2"`` S-loop turn; ``None`` when no rule is clearly
satisfied. The features, rules and thresholds are documented in docs/CLASSIFY.md.
All quantities are dimensionless (lengths in bead radii, angles in radians unless
a name says ``_deg``).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fibersim.science.drift import (  # noqa: F401  (the drift rule's names before 0.3)
    DRIFT_EXTREME_DEG,
    DRIFT_SIGMAS,
    DRIFT_THRESHOLD_DEG,
    Drift,
    drift,
    drift_of_run,
)
from fibersim.science.orbits import last_period_bounds

LABELS = ("rigid", "1", "2", "3A", "3B", "3C1", "3C2")
CLASS_NAMES = {
    "rigid": "rigid rotation",
    "1": "flexible spin",
    "2": "flexible spin-rotation",
    "3A": "springy rotation",
    "3B": "U-turn (snake turn)",
    "3C1": "pure S-turn",
    "3C2": "S-loop turn",
}
"""Each label's name in the paper (Arlov, Forgacs & Mason's classes, Sec. III C 3)."""


NO_ROTATION = "no-rotation"
"""The class of a run in a linear flow (extension, ...) whose fiber never completes a turn
(fewer than three XZ crossings): the classes above describe turns in shear, so none applies."""


NO_FLOW = "no-flow"
"""The class of a run in a still fluid (``flow="none"``): nothing turns the fiber, so it has
no period, no drift and no class of motion (its relaxation is not one of the turns above)."""

NO_FLOW_NOTE = "no flow: no period, drift or class"
"""What a still-fluid run's summary says instead of a period, a drift and a class."""


def describe(label: str | None) -> str:
    """A label for people: ``"3A (springy rotation)"``, ``"undecided"`` for None."""
    if label is None:
        return "undecided"
    if label == NO_ROTATION:
        return "no rotation (the flow does not turn the fiber end over end)"
    if label == NO_FLOW:
        return NO_FLOW_NOTE
    return f"{label} ({CLASS_NAMES[label]})" if label in CLASS_NAMES else str(label)


# --- thresholds (justified in docs/CLASSIFY.md) -------------------------------------------
#: a frame is "bent" when its largest joint turning angle exceeds this [rad] (2 degrees)
BENT_JOINT_ANGLE = math.radians(2.0)
#: a window is "rigid" when no frame is bent; the margin scale for confidence [rad]
RIGID_MARGIN = math.radians(1.0)
#: symmetric (arc) dominance: fraction of the curvature energy in the even part
SYMMETRIC_DOMINANT = 0.65
#: antisymmetric (S) dominance: fraction of the curvature energy in the odd part
ANTISYMMETRIC_DOMINANT = 0.65
#: a bend is out of the orbit plane when this fraction (rms) of its deviation from the chord
#: lies along e_v = p x (Z x p) (Z itself for a fiber in the XY plane)
OUT_OF_PLANE_Z = 0.35
#: an odd (S) bend is a pure S-turn when the end bonds turn past this from the middle bond
#: (the ends hook back over the fiber); a shallower odd bend is a leaf-spring flex (3A) [rad].
#: Calibrated on the paper's own labels of its own (identical, inversion-symmetric) model:
#: "a gradual transition from [3C1] to [3A] as k_b* increases from about 50 to 70" puts the
#: boundary at k_b* ~ 60, where this model's C = inf end turn is 141 deg (154 at 50, 130 at
#: 70; docs/CLASSIFY.md). The first, purely geometric choice (90 deg, end bond perpendicular
#: to the middle) put the transition near k_b* = 100, outside the paper's range.
S_END_TURN = math.radians(140.0)
#: Group 3 is "nominally aligned with X at the XZ crossing": largest tilt from Z above this
GROUP3_TILT = math.radians(60.0)
#: Group 1 keeps the end-to-end vector within this tilt of Z
GROUP1_TILT = math.radians(15.0)
#: the bend "persists" (Groups 1/2) when at least this fraction of frames keeps a quarter of
#: the window's peak bend
PERSISTENT_FRACTION = 0.8
#: travelling bend: the curvature centroid sweeps at least this fraction of the chain ...
TRAVEL_SPAN = 0.45
#: ... monotonically (|correlation with time| of the centroid within one bent episode)
TRAVEL_MONOTONE = 0.8
#: single travelling bend (U-turn of a curved fiber): the frames of a flip whose largest bend
#: is at least this fraction of the window's peak ("strong" frames) ...
BEND_STRONG = 0.5
#: ... form a bend that is single when its curvature vectors add up coherently,
#: ``|sum_j k_j| / sum_j |k_j|`` (1: one bend, 0: an odd S whose lobes cancel) ...
SINGLE_BEND_COHERENCE = 0.7
#: ... and travels when the centroid of its dominant lobe sweeps this fraction of the chain
#: monotonically (``TRAVEL_MONOTONE``) within one flip; a bow that keeps its ends stays put
BEND_TRAVEL_SPAN = 0.2

# --- confidence: the margin past each threshold in units of these scales ----------------------
#: the bend past ``BENT_JOINT_ANGLE``: ``RIGID_MARGIN``; the tilt past ``GROUP3_TILT`` [rad]
TILT_SCALE = math.radians(10.0)
#: the tilt past ``GROUP1_TILT`` [rad]
GROUP1_TILT_SCALE = math.radians(5.0)
#: fractions of frames (``PERSISTENT_FRACTION``) and correlations (``TRAVEL_MONOTONE``)
FRACTION_SCALE = 0.1
#: parity (``SYMMETRIC_DOMINANT``, ``ANTISYMMETRIC_DOMINANT``), out-of-plane
#: (``OUT_OF_PLANE_Z``) and single-bend (``SINGLE_BEND_COHERENCE``) fractions
PARITY_SCALE = 0.15
#: the whole-chain centroid's sweep past ``TRAVEL_SPAN``
TRAVEL_SCALE = 0.2
#: the dominant lobe's sweep past ``BEND_TRAVEL_SPAN``
BEND_TRAVEL_SCALE = 0.1
#: the end turn past ``S_END_TURN`` [rad]
END_TURN_SCALE = math.radians(20.0)


@dataclass
class Classification:
    """One call of the classifier.

    Attributes
    ----------
    label : str or None
        One of ``LABELS`` or None when undecided.
    confidence : float
        0..1, from the margin of the deciding features to their thresholds
        (0.5 = on a threshold, 1 = at least one margin scale beyond every one).
    features : dict
        The measured numbers behind the call (JSON-safe floats, bools and str).
    """

    label: str | None
    confidence: float
    features: dict[str, Any] = field(default_factory=dict)


def _validate_positions(positions: Any) -> np.ndarray:
    pos = np.asarray(positions, dtype=float)
    if pos.ndim == 2:
        pos = pos[None]
    if pos.ndim != 3 or pos.shape[2] != 3 or pos.shape[1] < 3 or pos.shape[0] < 1:
        raise ValueError(
            f"positions must have shape (T, N, 3) with T >= 1 and N >= 3, got {pos.shape}"
        )
    if not np.all(np.isfinite(pos)):
        raise ValueError("positions must be finite (got NaN or inf)")
    return pos


def curvature_profiles(positions: np.ndarray) -> np.ndarray:
    """Signed turning angle at every interior bead, per frame.

    Parameters
    ----------
    positions : (T, N, 3) array
        Bead centres.

    Returns
    -------
    (T, N-2) array [rad]
        Angle between consecutive bonds at beads 2..N-1, signed by the normal of the
        frame's best-fit plane (smallest principal axis of the centred positions), so
        an arc has one sign and an S changes sign. The overall sign per frame is
        arbitrary (the normal's orientation), which does not matter for the even/odd
        decomposition.
    """
    pos = _validate_positions(positions)
    bonds = np.diff(pos, axis=1)
    bonds /= np.linalg.norm(bonds, axis=-1, keepdims=True)
    centred = pos - pos.mean(axis=1, keepdims=True)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    normal = vt[:, 2, :]  # (T, 3)
    cross = np.cross(bonds[:, :-1], bonds[:, 1:])
    sin_signed = np.einsum("tjk,tk->tj", cross, normal)
    cos = np.einsum("tjk,tjk->tj", bonds[:, :-1], bonds[:, 1:])
    unsigned = np.arctan2(np.linalg.norm(cross, axis=-1), cos)
    # sign from the plane normal; the magnitude is the full 3D turning angle
    return np.where(sin_signed < 0.0, -unsigned, unsigned)


def xy_curvature_profiles(positions: np.ndarray) -> np.ndarray:
    """Signed turning angle at every interior bead of the chain seen along Z [rad], (T, N-2).

    Bonds are projected onto the XY plane; the sign is that of the Z component of
    ``b_j x b_{j+1}``. A bond seen end-on contributes an angle near 0.
    """
    pos = _validate_positions(positions)
    b = np.diff(pos, axis=1)[..., :2]
    cross_z = b[:, :-1, 0] * b[:, 1:, 1] - b[:, :-1, 1] * b[:, 1:, 0]
    dot = (b[:, :-1] * b[:, 1:]).sum(axis=-1)
    return np.arctan2(cross_z, dot)


def _even_fraction(kappa: np.ndarray) -> float:
    """Fraction of sum(kappa^2) in the part even about the middle of the chain."""
    sym = 0.5 * (kappa + kappa[:, ::-1])
    anti = 0.5 * (kappa - kappa[:, ::-1])
    e_sym, e_anti = float((sym**2).sum()), float((anti**2).sum())
    return e_sym / (e_sym + e_anti) if e_sym + e_anti > 0 else 0.5


def _bent_episodes(bent: np.ndarray) -> list[tuple[int, int]]:
    """Contiguous runs [start, stop) of bent frames."""
    episodes = []
    start = None
    for k, b in enumerate(bent):
        if b and start is None:
            start = k
        elif not b and start is not None:
            episodes.append((start, k))
            start = None
    if start is not None:
        episodes.append((start, len(bent)))
    return episodes


def _travel(centroid: np.ndarray, bent: np.ndarray) -> tuple[float, float]:
    """Largest monotone sweep of the curvature centroid within one bent episode.

    Returns (span, correlation): the signed sweep (last - first fitted value, as a
    fraction of the chain) and the episode's |correlation| with frame index, for the
    episode with the largest |span| among those at least monotone enough.
    """
    best_span, best_corr = 0.0, 0.0
    for start, stop in _bent_episodes(bent):
        if stop - start < 4:
            continue
        s = centroid[start:stop]
        k = np.arange(stop - start, dtype=float)
        if np.ptp(s) == 0.0:
            continue
        corr = float(abs(np.corrcoef(k, s)[0, 1]))
        slope = np.polyfit(k, s, 1)[0]
        span = float(slope * (k[-1] - k[0]))
        if corr >= TRAVEL_MONOTONE and abs(span) > abs(best_span):
            best_span, best_corr = span, corr
        elif best_corr < TRAVEL_MONOTONE and corr > best_corr:
            best_corr = corr
    return best_span, best_corr


def _single_bend_travel(pos: np.ndarray, max_bend: np.ndarray) -> tuple[float, float, float]:
    """Coherence and travel of the dominant bend within the flips of a window.

    Per frame, the curvature vectors ``k_j`` (turning angle along the binormal
    ``b_j x b_{j+1}``, 3-D, no plane needed) give the coherence
    ``|sum_j k_j| / sum_j |k_j|`` and the dominant direction ``d = sum_j k_j``; the bend's
    position is the centroid (0..1 along the chain) of ``max(k_j . d, 0)^2``. Over each
    episode of strong frames (largest bend >= ``BEND_STRONG`` of the window's peak, and
    bent), the fitted sweep of that position and its abs. correlation with frame order;
    the coherence is the episode's mean weighted by ``sum |k_j|^2``. Returns the episode
    with the largest monotone sweep among the coherent ones (else the most coherent).
    """
    bonds = np.diff(pos, axis=1)
    bonds /= np.linalg.norm(bonds, axis=-1, keepdims=True)
    cross = np.cross(bonds[:, :-1], bonds[:, 1:])
    sin_t = np.linalg.norm(cross, axis=-1)
    cos_t = np.einsum("tjk,tjk->tj", bonds[:, :-1], bonds[:, 1:])
    angle = np.arctan2(sin_t, cos_t)
    kvec = cross * (angle / np.maximum(sin_t, 1e-300))[..., None]
    total = kvec.sum(axis=1)
    total_len = np.linalg.norm(total, axis=-1)
    coherence = total_len / np.maximum(angle.sum(axis=1), 1e-300)
    d = total / np.maximum(total_len, 1e-300)[:, None]
    lobe = np.maximum(np.einsum("tjk,tk->tj", kvec, d), 0.0) ** 2
    s = np.linspace(0.0, 1.0, kvec.shape[1])
    lobe_sum = lobe.sum(axis=1)
    where = (lobe * s).sum(axis=1) / np.maximum(lobe_sum, 1e-300)
    energy = (angle**2).sum(axis=1)
    peak = max_bend.max() if max_bend.size else 0.0
    strong = (max_bend > BENT_JOINT_ANGLE) & (max_bend >= BEND_STRONG * peak)
    best = (0.0, 0.0, 0.0)  # coherence, span, correlation
    best_key = (-1, 0.0)
    for start, stop in _bent_episodes(strong):
        if stop - start < 4:
            continue
        w = energy[start:stop]
        coh = float((coherence[start:stop] * w).sum() / w.sum()) if w.sum() > 0 else 0.0
        x = where[start:stop]
        k = np.arange(stop - start, dtype=float)
        if np.ptp(x) > 0.0:
            corr = float(abs(np.corrcoef(k, x)[0, 1]))
            span = float(np.polyfit(k, x, 1)[0] * (k[-1] - k[0]))
        else:
            corr, span = 0.0, 0.0
        good = coh >= SINGLE_BEND_COHERENCE and corr >= TRAVEL_MONOTONE
        key = (1, abs(span)) if good else (0, coh)
        if key > best_key:
            best_key, best = key, (coh, span, corr)
    return best


def window_features(positions: Any) -> dict[str, Any]:
    """The measured numbers the rules use (see docs/CLASSIFY.md for each one)."""
    pos = _validate_positions(positions)
    n_frames, n_beads, _ = pos.shape
    kappa = curvature_profiles(pos)  # (T, N-2)
    abs_k = np.abs(kappa)
    max_bend = abs_k.max(axis=1)  # per frame
    bent = max_bend > BENT_JOINT_ANGLE
    # the bend persists when it stays at a quarter of its window peak or more (flexible spin:
    # the arc's curvature varies as it spins but never vanishes)
    persistent = max_bend >= 0.25 * max_bend.max() if max_bend.max() > 0 else bent

    bond_len = np.linalg.norm(np.diff(pos, axis=1), axis=-1).sum(axis=1)
    chord = pos[:, -1] - pos[:, 0]
    chord_len = np.linalg.norm(chord, axis=-1)
    shortening = 1.0 - chord_len / bond_len

    # even (arc, U, leaf spring) and odd (S) parts about the middle of the chain, weighted
    # over the bent frames by curvature energy: as seen along Z ("an S seen along Z", the
    # Group 3 definitions) and for the 3D profile signed in the best-fit plane
    weight_frames = bent if bent.any() else np.ones(n_frames, bool)
    kappa_xy = xy_curvature_profiles(pos)
    sym_fraction = _even_fraction(kappa_xy[weight_frames])
    sym_fraction_3d = _even_fraction(kappa[weight_frames])

    # where along the chain the bend sits: curvature-energy centroid in [0, 1]
    s = np.linspace(0.0, 1.0, n_beads - 2)
    k2 = kappa**2
    k2_sum = k2.sum(axis=1)
    centroid = np.where(k2_sum > 0, (k2 * s).sum(axis=1) / np.where(k2_sum > 0, k2_sum, 1), 0.5)
    argmax = abs_k.argmax(axis=1) / max(n_beads - 3, 1)
    travel_span, travel_corr = _travel(centroid, bent)
    # the same on the first half of the chain only (0 = end, 1 = middle): a run started
    # straight through the centre of a point-symmetric flow keeps the inversion symmetry
    # r_i -> -r_(N+1-i), so |curvature| stays even and the whole-chain centroid sits at 0.5;
    # a bend travelling from an end shows up here (reported, not used by the rules yet)
    n_half = (n_beads - 2) // 2
    if n_half >= 2:
        k2h = k2[:, :n_half]
        sh = np.linspace(0.0, 1.0, n_half)
        k2h_sum = k2h.sum(axis=1)
        centroid_half = np.where(
            k2h_sum > 0, (k2h * sh).sum(axis=1) / np.where(k2h_sum > 0, k2h_sum, 1), 0.5
        )
        half_span, half_corr = _travel(centroid_half, bent)
    else:
        half_span, half_corr = 0.0, 0.0

    bend_coherence, bend_span, bend_corr = _single_bend_travel(pos, max_bend)

    # how far the ends turn away from the middle: angle between the middle bond and each
    # end bond (an S whose ends hook past perpendicular vs a shallow leaf-spring flex)
    bonds = np.diff(pos, axis=1)
    bonds /= np.linalg.norm(bonds, axis=-1, keepdims=True)
    mid = bonds[:, (n_beads - 1) // 2]
    if (n_beads - 1) % 2 == 0:  # even number of bonds: average the two middle ones
        mid = mid + bonds[:, (n_beads - 1) // 2 - 1]
        mid /= np.linalg.norm(mid, axis=-1, keepdims=True)
    turn_first = np.arccos(np.clip(np.einsum("tk,tk->t", bonds[:, 0], mid), -1, 1))
    turn_last = np.arccos(np.clip(np.einsum("tk,tk->t", bonds[:, -1], mid), -1, 1))
    end_turn = np.maximum(turn_first, turn_last)

    # out-of-XY-plane part of the bend: deviation of the beads from the chord
    frac = np.linspace(0.0, 1.0, n_beads)[None, :, None]
    deviation = pos - (pos[:, :1] + frac * chord[:, None, :])
    dev_bent = deviation[weight_frames]
    rms_all = math.sqrt(float((dev_bent**2).sum()))
    bend_z_fraction = (
        math.sqrt(float((dev_bent[..., 2] ** 2).sum())) / rms_all if rms_all > 0 else 0.0
    )
    # the same, but measured against the fiber's own orbit: split the deviation into the
    # horizontal direction normal to the chord (e_h = Z x p, in the XY plane) and the
    # "vertical" one e_v = p x e_h, so that a fiber tilted out of XY that bends in its
    # horizontal direction is not counted as a loop
    p_dir = chord / chord_len[:, None]
    e_h = np.cross(np.array([0.0, 0.0, 1.0]), p_dir)
    e_h_norm = np.linalg.norm(e_h, axis=-1, keepdims=True)
    # a chord along Z has no horizontal direction: fall back to X
    e_h = np.where(e_h_norm > 1e-9, e_h / np.maximum(e_h_norm, 1e-300), [1.0, 0.0, 0.0])
    e_v = np.cross(p_dir, e_h)
    dev_v = np.einsum("tnk,tk->tn", deviation, e_v)[weight_frames]
    bend_vertical_fraction = math.sqrt(float((dev_v**2).sum())) / rms_all if rms_all > 0 else 0.0
    # flatness: smallest / middle principal extent of the bent frames' shapes
    centred = pos - pos.mean(axis=1, keepdims=True)
    _, sv, vt = np.linalg.svd(centred, full_matrices=False)
    flatness = float(np.median((sv[:, 2] / np.maximum(sv[:, 1], 1e-300))[weight_frames]))
    normal_z = float(np.median(np.abs(vt[:, 2, 2])[weight_frames]))

    # orbit: tilt of the end-to-end vector from Z (sign-free), its XY projection's angle
    p = p_dir
    tilt = np.arctan2(np.hypot(p[:, 0], p[:, 1]), np.abs(p[:, 2]))
    phi_xy = np.unwrap(2.0 * np.arctan2(p[:, 0], p[:, 1])) / 2.0  # axis, sign-free
    # rock angle at the frame closest to the XZ plane (|p_y| smallest)
    crossing_frame = int(np.argmin(np.abs(p[:, 1])))

    return {
        "frames": int(n_frames),
        "beads": int(n_beads),
        "max_bend_deg": float(np.degrees(max_bend.max())),
        "mean_max_bend_deg": float(np.degrees(max_bend.mean())),
        "bent_fraction": float(bent.mean()),
        "max_shortening": float(shortening.max()),
        "mean_shortening": float(shortening.mean()),
        "symmetric_fraction": float(sym_fraction),
        "antisymmetric_fraction": float(1.0 - sym_fraction),
        "symmetric_fraction_3d": float(sym_fraction_3d),
        "travel_span": float(travel_span),
        "travel_monotone": float(travel_corr),
        "half_travel_span": float(half_span),
        "half_travel_monotone": float(half_corr),
        "single_bend_coherence": float(bend_coherence),
        "bend_travel_span": float(bend_span),
        "bend_travel_monotone": float(bend_corr),
        "centroid_range": float(np.ptp(centroid[bent])) if bent.any() else 0.0,
        "argmax_range": float(np.ptp(argmax[bent])) if bent.any() else 0.0,
        "max_end_turn_deg": float(np.degrees(end_turn.max())),
        "bend_z_fraction": float(bend_z_fraction),
        "bend_vertical_fraction": float(bend_vertical_fraction),
        "persistent_fraction": float(persistent.mean()),
        "flatness": flatness,
        "plane_normal_z": normal_z,
        "max_tilt_deg": float(np.degrees(tilt.max())),
        "mean_tilt_deg": float(np.degrees(tilt.mean())),
        "rock_angle_at_xz_deg": float(np.degrees(tilt[crossing_frame])),
        "xy_rotation_deg": float(np.degrees(np.ptp(phi_xy))),
    }


def _margin(value: float, threshold: float, scale: float, above: bool) -> float:
    """Distance past a threshold in units of ``scale``, clipped to [0, 1]."""
    d = (value - threshold) if above else (threshold - value)
    return float(min(max(d / scale, 0.0), 1.0))


def _decide(f: dict[str, Any]) -> tuple[str | None, float, str]:
    """Apply the rules (docs/CLASSIFY.md) in order; return label, confidence, reason."""
    max_bend = math.radians(f["max_bend_deg"])
    if max_bend <= BENT_JOINT_ANGLE:
        m = _margin(max_bend, BENT_JOINT_ANGLE, RIGID_MARGIN, above=False)
        return "rigid", 0.5 + 0.5 * m, "no frame bends more than the rigid threshold"
    m_bent = _margin(max_bend, BENT_JOINT_ANGLE, RIGID_MARGIN, above=True)
    tilt = math.radians(f["max_tilt_deg"])
    if tilt < GROUP3_TILT:
        # nominally along the vorticity axis: the spin groups need a persistent bend
        m_tilt = _margin(tilt, GROUP3_TILT, TILT_SCALE, above=False)
        if f["persistent_fraction"] < PERSISTENT_FRACTION:
            return None, 0.0, "near Z but the bend does not persist"
        m_pers = _margin(f["persistent_fraction"], PERSISTENT_FRACTION, FRACTION_SCALE, above=True)
        if tilt < GROUP1_TILT:
            m1 = _margin(tilt, GROUP1_TILT, GROUP1_TILT_SCALE, above=False)
            return "1", 0.5 + 0.5 * min(m_bent, m_tilt, m_pers, m1), "spins near Z"
        m2 = _margin(tilt, GROUP1_TILT, GROUP1_TILT_SCALE, above=True)
        return "2", 0.5 + 0.5 * min(m_bent, m_tilt, m_pers, m2), "spins on an orbit about Z"
    m_tilt = _margin(tilt, GROUP3_TILT, TILT_SCALE, above=True)
    base = min(m_bent, m_tilt)
    if abs(f["travel_span"]) >= TRAVEL_SPAN and f["travel_monotone"] >= TRAVEL_MONOTONE:
        m = min(
            _margin(abs(f["travel_span"]), TRAVEL_SPAN, TRAVEL_SCALE, above=True),
            _margin(f["travel_monotone"], TRAVEL_MONOTONE, FRACTION_SCALE, above=True),
        )
        return "3B", 0.5 + 0.5 * min(base, m), "the bend travels along the chain"
    if (
        f["single_bend_coherence"] >= SINGLE_BEND_COHERENCE
        and abs(f["bend_travel_span"]) >= BEND_TRAVEL_SPAN
        and f["bend_travel_monotone"] >= TRAVEL_MONOTONE
    ):
        m = min(
            _margin(f["single_bend_coherence"], SINGLE_BEND_COHERENCE, PARITY_SCALE, above=True),
            _margin(abs(f["bend_travel_span"]), BEND_TRAVEL_SPAN, BEND_TRAVEL_SCALE, above=True),
            _margin(f["bend_travel_monotone"], TRAVEL_MONOTONE, FRACTION_SCALE, above=True),
        )
        return "3B", 0.5 + 0.5 * min(base, m), "a single bend travels along the chain in a flip"
    zf = f["bend_vertical_fraction"]
    if f["symmetric_fraction"] >= SYMMETRIC_DOMINANT:
        m_sym = _margin(f["symmetric_fraction"], SYMMETRIC_DOMINANT, PARITY_SCALE, above=True)
        if zf < OUT_OF_PLANE_Z:
            m_z = _margin(zf, OUT_OF_PLANE_Z, PARITY_SCALE, above=False)
            return "3A", 0.5 + 0.5 * min(base, m_sym, m_z), "symmetric bend in the XY plane"
        return None, 0.0, "symmetric bend out of the XY plane: no class fits"
    if f["antisymmetric_fraction"] >= ANTISYMMETRIC_DOMINANT:
        m_anti = _margin(
            f["antisymmetric_fraction"], ANTISYMMETRIC_DOMINANT, PARITY_SCALE, above=True
        )
        if zf < OUT_OF_PLANE_Z:
            m_z = _margin(zf, OUT_OF_PLANE_Z, PARITY_SCALE, above=False)
            end_turn = math.radians(f["max_end_turn_deg"])
            m_end = _margin(end_turn, S_END_TURN, END_TURN_SCALE, above=end_turn >= S_END_TURN)
            if end_turn >= S_END_TURN:
                return "3C1", 0.5 + 0.5 * min(base, m_anti, m_z, m_end), "S in the XY plane"
            # odd but shallow: in a fore-aft symmetric flow and start (C0 = inf) the shape
            # keeps the chain's 180-degree symmetry, so a leaf-spring flex is odd too
            return (
                "3A",
                0.5 + 0.5 * min(base, m_anti, m_z, m_end),
                "shallow odd flex in the XY plane (ends do not hook over)",
            )
        m_z = _margin(zf, OUT_OF_PLANE_Z, PARITY_SCALE, above=True)
        end_turn = math.radians(f["max_end_turn_deg"])
        if end_turn < S_END_TURN:
            return None, 0.0, "shallow odd bend out of the orbit plane: no class fits"
        m_end = _margin(end_turn, S_END_TURN, END_TURN_SCALE, above=True)
        return "3C2", 0.5 + 0.5 * min(base, m_anti, m_z, m_end), "S with an out-of-plane loop"
    return None, 0.0, "neither the even nor the odd part of the bend dominates"


def classify_window(positions: Any, times: Any = None) -> Classification:
    """Classify the configurational dynamics over one window of frames.

    Parameters
    ----------
    positions : (T, N, 3) array
        Bead centres over the window (a half period or more is needed for the orbit
        and travelling-bend features to mean anything; one period is the default of
        ``classify_run``).
    times : (T,) array, optional
        Frame times; only checked and reported (the rules use frame order).

    Returns
    -------
    Classification
    """
    pos = _validate_positions(positions)
    features = window_features(pos)
    if times is not None:
        t = np.asarray(times, dtype=float)
        if t.shape != (pos.shape[0],):
            raise ValueError(f"times must have shape ({pos.shape[0]},), got {t.shape}")
        features["window_time"] = float(t[-1] - t[0])
    label, confidence, reason = _decide(features)
    features["reason"] = reason
    return Classification(label=label, confidence=float(confidence), features=features)


def last_period_window(
    times: np.ndarray, crossing_times: np.ndarray | None, period_time: float | None
) -> slice:
    """Frames of the last period: between the last crossing and the one two before it,
    else the last ``period_time``, else everything."""
    times = np.asarray(times, dtype=float)
    bounds = None if crossing_times is None else last_period_bounds(crossing_times)
    if bounds is not None:
        t0, t1 = bounds
        idx = np.nonzero((times >= t0) & (times <= t1))[0]
        if idx.size >= 4:
            return slice(int(idx[0]), int(idx[-1]) + 1)
    if period_time is not None:
        if not (period_time > 0 and math.isfinite(period_time)):
            raise ValueError(f"period must be a positive finite number, got {period_time}")
        idx = np.nonzero(times >= times[-1] - period_time)[0]
        return slice(int(idx[0]), len(times))
    return slice(0, len(times))


def classify_run(
    result_or_positions: Any, times: Any = None, period: float | None = None
) -> Classification:
    """Classify the last period of a trajectory.

    Parameters
    ----------
    result_or_positions : SimulationResult or (T, N, 3) array
        A ``fibersim.simulate.run`` result (its positions, times and XZ crossings are
        used), or bead positions.
    times : (T,) array, optional
        Frame times (required with a positions array unless the whole array is the
        window).
    period : float, optional
        Window length in time units; overrides the measured crossings.
    """
    crossing_times = None
    if hasattr(result_or_positions, "positions"):
        res = result_or_positions
        pos = np.asarray(res.positions, dtype=float)
        times = np.asarray(res.times, dtype=float) if times is None else times
        if period is None:
            crossing_times = np.asarray(res.orbit.crossing_times, dtype=float)
    else:
        pos = _validate_positions(result_or_positions)
    if times is None:
        if period is not None:
            raise ValueError("times are required to cut a period out of the positions")
        return classify_window(pos)
    t = np.asarray(times, dtype=float)
    if t.shape != (pos.shape[0],):
        raise ValueError(f"times must have shape ({pos.shape[0]},), got {t.shape}")
    window = last_period_window(t, crossing_times, period)
    out = classify_window(pos[window], t[window])
    out.features["window_start"] = float(t[window][0])
    out.features["window_end"] = float(t[window][-1])
    return out


class OnlineClassifier:
    """Sliding-window classifier for the app's live label (bounded memory).

    Parameters
    ----------
    window_frames : int
        Frames kept (>= 4); choose about one period of frames.
    every : int
        Re-classify every ``every`` pushes once the window is full (>= 1).
    """

    def __init__(self, window_frames: int, every: int = 1) -> None:
        if not isinstance(window_frames, int) or window_frames < 4:
            raise ValueError(f"window_frames must be an integer >= 4, got {window_frames!r}")
        if not isinstance(every, int) or every < 1:
            raise ValueError(f"every must be an integer >= 1, got {every!r}")
        self.window_frames = window_frames
        self.every = every
        self._frames: deque[np.ndarray] = deque(maxlen=window_frames)
        self._pushed = 0
        self.last: Classification | None = None

    def push(self, positions_frame: Any) -> Classification | None:
        """Add one (N, 3) frame; return a new classification when one is due, else None."""
        frame = np.array(positions_frame, dtype=float)
        if frame.ndim != 2 or frame.shape[1] != 3:
            raise ValueError(f"positions_frame must have shape (N, 3), got {frame.shape}")
        if self._frames and frame.shape != self._frames[0].shape:
            self.reset()  # bead count changed (live parameter change): start over
        self._frames.append(frame)
        self._pushed += 1
        if len(self._frames) < self.window_frames or self._pushed % self.every:
            return None
        self.last = classify_window(np.stack(self._frames))
        return self.last

    def reset(self) -> None:
        """Forget the window."""
        self._frames.clear()
        self._pushed = 0
        self.last = None

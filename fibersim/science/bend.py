"""Per-bead bend angles and the bend colour map shared by the app and the exports.

Pure numpy, no viewer: the app (app/panels.py re-exports these names) and
``fibersim export --format gltf`` colour beads with the same function.
"""

from __future__ import annotations

import numpy as np

from fibersim.model.elastic import bend_angles

BEND_FULL_SCALE = 0.35
"""Per-bead bend angle (radians, ~20 degrees) drawn in full red; straight is blue."""
STRAIGHT_RGB = np.array([40, 110, 230], dtype=float)
BENT_RGB = np.array([230, 50, 40], dtype=float)


def bead_bend(axes: np.ndarray) -> np.ndarray:
    """Bend angle per bead (radians, (N,)) from the bead axes ``axes`` (N, 3).

    The bend of joint j is the angle between the axes of beads j and j+1. A bead gets
    the mean of its two adjacent joints; an end bead gets its only joint (one bead: 0).
    """
    axes = np.asarray(axes, float)
    per_bead = np.zeros(axes.shape[0])
    if axes.shape[0] < 2:
        return per_bead
    joints = bend_angles(axes)[0]
    per_bead[:-1] += joints
    per_bead[1:] += joints
    per_bead[1:-1] *= 0.5
    return per_bead


def even_bend(axes: np.ndarray) -> np.ndarray:
    """The even (C) part of the joints' bend, per joint [rad], of one or more frames.

    Each joint's bend vector is ``theta_j n_j`` (``n_j`` the unit axis of
    ``e_j x e_{j+1}``, world frame); the chain's 180-degree symmetry about its centre maps
    joint ``j`` to ``N-2-j``, so ``(theta_j n_j + theta_{N-2-j} n_{N-2-j}) / 2`` is the
    part that breaks it: a C (the bow of a buckled or curved fiber), while the S of a
    straight fiber's flip cancels (``fibersim.studies.modes`` splits deformations the same
    way).

    Parameters
    ----------
    axes : (..., N, 3) array
        Bead axes (unit), one frame or a series.

    Returns
    -------
    (..., N-1) array
        The magnitude of the even part per joint (empty for one bead).
    """
    e = np.asarray(axes, float)
    if e.shape[-2] < 2:
        return np.zeros((*e.shape[:-2], 0))
    cross = np.cross(e[..., :-1, :], e[..., 1:, :])
    sin_t = np.linalg.norm(cross, axis=-1)
    theta = np.arctan2(sin_t, np.einsum("...i,...i->...", e[..., :-1, :], e[..., 1:, :]))
    scale = np.divide(theta, sin_t, out=np.zeros_like(theta), where=sin_t > 1e-300)
    v = cross * scale[..., None]
    return np.linalg.norm(0.5 * (v + v[..., ::-1, :]), axis=-1)


def largest_even_bend(directors: np.ndarray) -> float:
    """The largest ``even_bend`` of any joint in any frame of ``directors`` (T, N, 3) [rad]
    (0 for one bead or no frame)."""
    b = even_bend(directors)
    return float(b.max()) if b.size else 0.0


def bend_colors(bead_bend: np.ndarray) -> np.ndarray:
    """RGB (N, 3) uint8: blue for a straight bead, red at ``BEND_FULL_SCALE`` and beyond."""
    s = np.clip(np.asarray(bead_bend, float) / BEND_FULL_SCALE, 0.0, 1.0)[:, None]
    return np.round((1.0 - s) * STRAIGHT_RGB + s * BENT_RGB).astype(np.uint8)


__all__ = [
    "BENT_RGB",
    "BEND_FULL_SCALE",
    "STRAIGHT_RGB",
    "bead_bend",
    "bend_colors",
    "even_bend",
    "largest_even_bend",
]

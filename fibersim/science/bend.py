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
    """The C bend of one or more frames: the magnitude of the mean bend vector of the
    middle third of the joints [rad per joint].

    Each joint's bend vector is ``theta_j n_j`` (``n_j`` the unit axis of
    ``e_j x e_{j+1}``, world frame). The chain's 180-degree symmetry about its centre maps
    joint ``j`` to ``N-2-j``; over a window symmetric about the centre the odd part (an S,
    the flex of a straight fiber's flip) cancels in the mean and the even part (a C: the
    bow of a buckled or curved fiber) stays; a planar arc of ``beta`` per joint gives
    ``beta``. The middle third (joints within ``N/6`` of the centre, at least one) is where
    the first buckling mode of a free fiber bends most (its curvature vanishes at the
    ends); a mean, not the largest joint, so that a stiff fiber's joint-to-joint
    integration noise averages out.

    Parameters
    ----------
    axes : (..., N, 3) array
        Bead axes (unit), one frame or a series.

    Returns
    -------
    (...) array
        0 for one bead.
    """
    e = np.asarray(axes, float)
    n = e.shape[-2]
    if n < 2:
        return np.zeros(e.shape[:-2])
    offset = np.abs(np.arange(n - 1) - 0.5 * (n - 2))
    middle = offset <= max(n / 6.0, offset.min())
    e0, e1 = e[..., :-1, :][..., middle, :], e[..., 1:, :][..., middle, :]
    cross = np.cross(e0, e1)
    sin_t = np.linalg.norm(cross, axis=-1)
    theta = np.arctan2(sin_t, np.einsum("...i,...i->...", e0, e1))
    scale = np.divide(theta, sin_t, out=np.zeros_like(theta), where=sin_t > 1e-300)
    return np.linalg.norm((cross * scale[..., None]).mean(axis=-2), axis=-1)


def largest_even_bend(directors: np.ndarray) -> float:
    """The largest ``even_bend`` over the frames of ``directors`` (T, N, 3) [rad per joint]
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

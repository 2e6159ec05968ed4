"""The lower wall at ``y = -H/2``: resistance functions and the shifted repulsion.

Resistance functions multiply the free-space bead resistances (translation
``3``, rotation ``1``) component-wise: parallel (x, z) and normal (y) to the wall.
Near fields: Goldman, Cox & Brenner (1967); far fields: method of reflections.
The crossovers are where near and far field meet (docs/MODEL.md, reconstructed).
Argument ``gap`` is ``eps = (h - a)/a`` with ``h`` the centre-to-wall distance.
"""

from __future__ import annotations

import numpy as np

from fibersim.params import BEAD_RADIUS

CROSSOVER_T_PAR = 0.034382
CROSSOVER_T_PERP = 0.941374
CROSSOVER_R_PAR = 0.122728


def _s(eps: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + eps)


def f_t_par(eps: np.ndarray) -> np.ndarray:
    """Translation parallel to the wall."""
    eps = np.asarray(eps, dtype=float)
    s = _s(eps)
    far = 1.0 / (1 - 9 / 16 * s + 1 / 8 * s**3 - 45 / 256 * s**4 - 1 / 16 * s**5)
    near = -(8 / 15) * np.log(np.maximum(eps, 1e-300)) + 0.9588
    return np.where(eps < CROSSOVER_T_PAR, near, far)


def f_t_perp(eps: np.ndarray) -> np.ndarray:
    """Translation normal to the wall."""
    eps = np.asarray(eps, dtype=float)
    s = _s(eps)
    far = 1.0 / (1 - 9 / 8 * s + 1 / 2 * s**3)
    e = np.maximum(eps, 1e-300)
    near = 1.0 / e - 0.2 * np.log(e) + 0.971264
    return np.where(eps < CROSSOVER_T_PERP, near, far)


def f_r_par(eps: np.ndarray) -> np.ndarray:
    """Rotation about an axis parallel to the wall."""
    eps = np.asarray(eps, dtype=float)
    s = _s(eps)
    far = 1.0 + 5 / 16 * s**3
    near = -0.4 * np.log(np.maximum(eps, 1e-300)) + 0.3817
    return np.where(eps < CROSSOVER_R_PAR, near, far)


def f_r_perp(eps: np.ndarray) -> np.ndarray:
    """Rotation about the wall normal (first reflection, reconstructed)."""
    s = _s(np.asarray(eps, dtype=float))
    return 1.0 + 1 / 8 * s**3


def wall_gap(y: np.ndarray, channel_height: float) -> np.ndarray:
    """``eps = (h - a)/a`` for bead centres at heights ``y``."""
    h = y + 0.5 * channel_height
    return (h - BEAD_RADIUS) / BEAD_RADIUS


def resistance_factors(y: np.ndarray, channel_height: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-bead diagonal factors (n, 3) for translation and rotation resistance."""
    eps = wall_gap(y, channel_height)
    t_par, t_perp = f_t_par(eps), f_t_perp(eps)
    r_par, r_perp = f_r_par(eps), f_r_perp(eps)
    return (np.stack([t_par, t_perp, t_par], axis=-1),
            np.stack([r_par, r_perp, r_par], axis=-1))


def repulsion(y: np.ndarray, channel_height: float, strength: float, shift: float) -> np.ndarray:
    """Wall repulsion (n, 3): ``F0 exp(-10 (h - a - shift))`` along +Y (paper Eq. 20)."""
    h = y + 0.5 * channel_height
    out = np.zeros((y.shape[0], 3))
    out[:, 1] = strength * np.exp(-10.0 * (h - BEAD_RADIUS - shift))
    return out

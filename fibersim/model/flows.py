"""Ambient flows: velocity, half-vorticity and local shear rate at bead centres.

Shear and parabolic flow: along X, gradient along Y, vorticity along Z; the lower plate
sits at ``y = -H/2``. The linear flows (``params.LINEAR_FLOWS``): ``U = shear_rate G . r``
about the origin, ``Omega = curl(U)/2`` (docs/MODEL.md, "Flows").
"""

from __future__ import annotations

import numpy as np

from fibersim.params import FlowParams


def velocity(flow: FlowParams, positions: np.ndarray) -> np.ndarray:
    """Fluid velocity ``U`` (n, 3) at points ``positions`` (n, 3)."""
    out = np.zeros_like(positions)
    y = positions[:, 1]
    h = flow.channel_height
    if flow.kind == "shear":
        out[:, 0] = flow.shear_rate * (y + 0.5 * h)
    elif flow.kind == "parabolic":
        out[:, 0] = flow.shear_rate * h * (0.25 - (y / h) ** 2)
    elif flow.linear:
        out = positions @ flow.gradient.T
    return out


def local_shear_rate(flow: FlowParams, y: np.ndarray | float) -> np.ndarray | float:
    """``dU_x/dy`` at height ``y``: ``shear_rate`` in simple shear, ``-2y/H`` in parabolic;
    the rate scale ``shear_rate`` of a linear flow (so strain is ``shear_rate * t``).

    A plain float in gives a plain float out (the per-step strain update calls this).
    """
    if isinstance(y, float):
        if flow.kind == "parabolic":
            return -2.0 * flow.shear_rate * y / flow.channel_height
        return flow.shear_rate if flow.kind == "shear" or flow.linear else 0.0
    if flow.kind == "shear" or flow.linear:
        return flow.shear_rate + 0.0 * np.asarray(y)
    if flow.kind == "parabolic":
        return -2.0 * flow.shear_rate * np.asarray(y) / flow.channel_height
    return 0.0 * np.asarray(y)


def vorticity_vector(gradient: np.ndarray) -> np.ndarray:
    """``curl(U)`` of ``U = G . r``: ``(G32 - G23, G13 - G31, G21 - G12)`` (3,)."""
    g = np.asarray(gradient, dtype=float)
    return np.array([g[2, 1] - g[1, 2], g[0, 2] - g[2, 0], g[1, 0] - g[0, 1]])


def angular_velocity(flow: FlowParams, positions: np.ndarray) -> np.ndarray:
    """Fluid angular velocity ``Omega = curl(U)/2`` (n, 3): ``(0, 0, -dU_x/dy / 2)`` in shear
    and parabolic flow, uniform half the vorticity of ``G`` in a linear flow."""
    out = np.zeros_like(positions)
    if flow.linear:
        out[:] = 0.5 * vorticity_vector(flow.gradient)
    elif flow.kind != "none":
        out[:, 2] = -0.5 * local_shear_rate(flow, positions[:, 1])
    return out


def unit_rate_height(flow: FlowParams) -> float:
    """The height where the local shear rate equals ``shear_rate``: ``-H/2`` for parabolic."""
    return -0.5 * flow.channel_height if flow.kind == "parabolic" else 0.0

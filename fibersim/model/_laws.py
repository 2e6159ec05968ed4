"""The pointwise laws of the fiber, compiled (numba): the one implementation.

Everything per bead that enters the force and torque balance, for both mobilities
(free-draining ``_kernels`` and RPY ``_rpy``): the state's quaternions, body axes and bead
positions, the elastic torques (bending about the rest direction of an intrinsic
curvature, both twist definitions), the bead-bead repulsion ``F0 exp(-10 (r - 1)) / r``,
the wall's repulsion, asperity contact and resistance functions (constants in
``walls``), the ambient flows, and the state advance of a substep. The numpy
implementation under ``tests/oracle/`` is an independent test oracle
(``tests/test_parity.py`` compares the two over every switch of ``params``).

Private to ``fibersim.model``; the names have no underscore because the three compiled
modules share them. Every kernel takes the model's constants as one ``KernelParams`` named
tuple ``k`` (built by ``FiberModel``; numba compiles named tuples like plain ones).
Compiled once per machine (``cache=True``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from fibersim.model.walls import (
    CONTACT_STRENGTH,
    CROSSOVER_R_PAR,
    CROSSOVER_T_PAR,
    CROSSOVER_T_PERP,
    GAP_FLOOR,
)

FLOW_CODES = {
    "shear": 0,
    "parabolic": 1,
    "none": 2,
    "planar-extension": 3,
    "uniaxial-extension": 3,
    "linear": 3,
}
"""Code 3: a linear flow ``U = G . r`` with ``G = KernelParams.velocity_gradient``."""

TWIST_CODES = {"projection": 0, "swing-twist": 1}


class KernelParams(NamedTuple):
    """The constants of one fiber model, as the compiled kernels take them."""

    n_beads: int
    ball_arm: float
    socket_arm: float
    bending_stiffness: np.ndarray  # (N - 1,) per joint
    twisting_stiffness: np.ndarray  # (N - 1,)
    bend_eq: np.ndarray  # (N - 1,) rest bend angle [rad]
    twist_eq: np.ndarray  # (N - 1,) rest twist angle [rad]
    twist_code: int  # TWIST_CODES
    curved: bool  # any intrinsic curvature (else the rest direction is e_j itself)
    curvature_cos: np.ndarray  # (N - 1,) cos(beta_j) of the intrinsic curvature
    curvature_sin: np.ndarray  # (N - 1,) sin(beta_j)
    azimuth_cos: np.ndarray  # (N - 1,) cos(alpha_j) of the curvature azimuth
    azimuth_sin: np.ndarray  # (N - 1,) sin(alpha_j)
    repulsion_strength: float
    min_separation: int  # smallest index distance of a repelling pair (1 or 2)
    use_pairs: bool
    wall_repulsion: bool
    wall_hydrodynamics: bool
    channel_height: float
    wall_shift: float
    flow_code: int  # FLOW_CODES
    shear_rate: float
    wall_contact: bool  # asperity contact below the roughness (a wall with delta_r > 0)
    wall_roughness: float  # delta_r: lubrication cut-off and asperity contact (walls.py)
    velocity_gradient: np.ndarray  # (3, 3) shear_rate * G of a linear flow (code 3), else 0


PAIR_CUTOFF_DISTANCE = 4.0
"""Bead-bead repulsion is dropped beyond this centre distance (surface gap 3, force below
F0 * 1e-13); the numpy model uses the same. Numba freezes module globals when compiling."""


@njit(cache=True)
def normalized_quats(y, n):
    q = np.empty((n, 4))
    for i in range(n):
        s = 0.0
        for k in range(4):
            s += y[3 + 4 * i + k] ** 2
        s = 1.0 / math.sqrt(s)
        for k in range(4):
            q[i, k] = y[3 + 4 * i + k] * s
    return q


@njit(cache=True)
def axes(q):
    n = q.shape[0]
    e = np.empty((n, 3))
    u = np.empty((n, 3))
    for i in range(n):
        w, x, y, z = q[i, 0], q[i, 1], q[i, 2], q[i, 3]
        e[i, 0] = 1 - 2 * (y * y + z * z)
        e[i, 1] = 2 * (x * y + w * z)
        e[i, 2] = 2 * (x * z - w * y)
        u[i, 0] = 2 * (x * y - w * z)
        u[i, 1] = 1 - 2 * (x * x + z * z)
        u[i, 2] = 2 * (y * z + w * x)
    return e, u


@njit(cache=True)
def positions(y, e, ball, socket):
    n = e.shape[0]
    pos = np.zeros((n, 3))
    for i in range(1, n):
        for k in range(3):
            pos[i, k] = pos[i - 1, k] + ball * e[i - 1, k] + socket * e[i, k]
    for k in range(3):
        m = 0.0
        for i in range(n):
            m += pos[i, k]
        m /= n
        for i in range(n):
            pos[i, k] += y[k] - m
    return pos


@njit(cache=True)
def wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def rest_directions(e, u, k):
    """Rest direction of bead ``j+1``'s rod per joint: ``cos(beta) e_j + sin(beta) w_j`` with
    ``w_j = cos(alpha) u_j + sin(alpha) e_j x u_j`` (elastic.py); row ``N-1`` is unused."""
    n = e.shape[0]
    rest = e.copy()
    for j in range(n - 1):
        ca, sa = k.azimuth_cos[j], k.azimuth_sin[j]
        cb, sb = k.curvature_cos[j], k.curvature_sin[j]
        a0, a1, a2 = e[j, 0], e[j, 1], e[j, 2]
        v0 = a1 * u[j, 2] - a2 * u[j, 1]
        v1 = a2 * u[j, 0] - a0 * u[j, 2]
        v2 = a0 * u[j, 1] - a1 * u[j, 0]
        rest[j, 0] = cb * a0 + sb * (ca * u[j, 0] + sa * v0)
        rest[j, 1] = cb * a1 + sb * (ca * u[j, 1] + sa * v1)
        rest[j, 2] = cb * a2 + sb * (ca * u[j, 2] + sa * v2)
    return rest


@njit(cache=True)
def model_torques(q, e, u, k):
    """Elastic torque per bead for the model's constants, curved or straight."""
    rest = rest_directions(e, u, k) if k.curved else e
    return joint_torques(
        q,
        e,
        u,
        rest,
        k.bending_stiffness,
        k.twisting_stiffness,
        k.bend_eq,
        k.twist_eq,
        k.twist_code,
    )


@njit(cache=True)
def joint_torques(q, e, u, rest, kb, kt, beq, teq, twist_code):
    """Bending about ``rest[j] x e[j+1]`` (``rest[j]`` carried by bead ``j``) and twist."""
    n = e.shape[0]
    torque = np.zeros((n, 3))
    for j in range(n - 1):
        a0, a1, a2 = e[j, 0], e[j, 1], e[j, 2]
        b0, b1, b2 = e[j + 1, 0], e[j + 1, 1], e[j + 1, 2]
        r0, r1, r2 = rest[j, 0], rest[j, 1], rest[j, 2]
        c0 = r1 * b2 - r2 * b1
        c1 = r2 * b0 - r0 * b2
        c2 = r0 * b1 - r1 * b0
        s = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
        cth = r0 * b0 + r1 * b1 + r2 * b2
        th = math.atan2(s, cth)
        if s > 1e-12:
            ratio = (th - beq[j]) / s
        elif beq[j] == 0.0:
            ratio = 1.0
        else:
            ratio = 0.0
        t0 = -kb[j] * ratio * c0
        t1 = -kb[j] * ratio * c1
        t2 = -kb[j] * ratio * c2
        if kt[j] != 0.0:
            if twist_code == 0:
                da = u[j, 0] * a0 + u[j, 1] * a1 + u[j, 2] * a2
                db = u[j + 1, 0] * a0 + u[j + 1, 1] * a1 + u[j + 1, 2] * a2
                ua0, ua1, ua2 = u[j, 0] - da * a0, u[j, 1] - da * a1, u[j, 2] - da * a2
                ub0 = u[j + 1, 0] - db * a0
                ub1 = u[j + 1, 1] - db * a1
                ub2 = u[j + 1, 2] - db * a2
                x0 = ua1 * ub2 - ua2 * ub1
                x1 = ua2 * ub0 - ua0 * ub2
                x2 = ua0 * ub1 - ua1 * ub0
                phi = math.atan2(x0 * a0 + x1 * a1 + x2 * a2, ua0 * ub0 + ua1 * ub1 + ua2 * ub2)
                m = -kt[j] * wrap(phi - teq[j])
                t0 += m * a0
                t1 += m * a1
                t2 += m * a2
            else:
                # relative quaternion conj(q_j) * q_{j+1}
                pw, px, py, pz = q[j, 0], -q[j, 1], -q[j, 2], -q[j, 3]
                qw, qx, qy, qz = q[j + 1, 0], q[j + 1, 1], q[j + 1, 2], q[j + 1, 3]
                rw = pw * qw - px * qx - py * qy - pz * qz
                rx = pw * qx + px * qw + py * qz - pz * qy
                ry = pw * qy - px * qz + py * qw + pz * qx
                rz = pw * qz + px * qy - py * qx + pz * qw
                phi = wrap(2.0 * math.atan2(rx, rw))
                den = max(rw * rw + rx * rx, 1e-300)
                g0, g1, g2 = 1.0, (rw * rz + rx * ry) / den, (rx * rz - rw * ry) / den
                # world = R_j g, with R_j's columns the body axes e_j, u_j, e_j x u_j
                v0 = e[j, 1] * u[j, 2] - e[j, 2] * u[j, 1]
                v1 = e[j, 2] * u[j, 0] - e[j, 0] * u[j, 2]
                v2 = e[j, 0] * u[j, 1] - e[j, 1] * u[j, 0]
                m = -kt[j] * wrap(phi - teq[j])
                t0 += m * (e[j, 0] * g0 + u[j, 0] * g1 + v0 * g2)
                t1 += m * (e[j, 1] * g0 + u[j, 1] * g1 + v1 * g2)
                t2 += m * (e[j, 2] * g0 + u[j, 2] * g1 + v2 * g2)
        torque[j + 1, 0] += t0
        torque[j + 1, 1] += t1
        torque[j + 1, 2] += t2
        torque[j, 0] -= t0
        torque[j, 1] -= t1
        torque[j, 2] -= t2
    return torque


@njit(cache=True)
def pair_forces(pos, f0, min_sep, force):
    """Bead-bead repulsion by sort and sweep along the widest axis (``O(N log N)``)."""
    n = pos.shape[0]
    axis = 0
    best = -1.0
    for k in range(3):
        lo, hi = pos[0, k], pos[0, k]
        for i in range(n):
            lo = min(lo, pos[i, k])
            hi = max(hi, pos[i, k])
        if hi - lo > best:
            best = hi - lo
            axis = k
    order = np.argsort(pos[:, axis])
    cut2 = PAIR_CUTOFF_DISTANCE * PAIR_CUTOFF_DISTANCE
    for a in range(n):
        i = order[a]
        for bidx in range(a + 1, n):
            j = order[bidx]
            if pos[j, axis] - pos[i, axis] > PAIR_CUTOFF_DISTANCE:
                break
            if abs(i - j) < min_sep:
                continue
            d0 = pos[i, 0] - pos[j, 0]
            d1 = pos[i, 1] - pos[j, 1]
            d2 = pos[i, 2] - pos[j, 2]
            r2 = d0 * d0 + d1 * d1 + d2 * d2
            if r2 < cut2:
                r = math.sqrt(r2)
                f = f0 * math.exp(-10.0 * (r - 1.0)) / r
                force[i, 0] += f * d0
                force[i, 1] += f * d1
                force[i, 2] += f * d2
                force[j, 0] -= f * d0
                force[j, 1] -= f * d1
                force[j, 2] -= f * d2


@njit(cache=True)
def wall_factors(eps):
    s = 1.0 / (1.0 + eps)
    le = math.log(max(eps, 1e-300))
    if eps < CROSSOVER_T_PAR:
        t_par = -(8.0 / 15.0) * le + 0.9588
    else:
        t_par = 1.0 / (1 - 9 / 16 * s + 1 / 8 * s**3 - 45 / 256 * s**4 - 1 / 16 * s**5)
    if eps < CROSSOVER_T_PERP:
        t_perp = 1.0 / max(eps, 1e-300) - 0.2 * le + 0.971264
    else:
        t_perp = 1.0 / (1 - 9 / 8 * s + 1 / 2 * s**3)
    if eps < CROSSOVER_R_PAR:
        r_par = -0.4 * le + 0.3817
    else:
        r_par = 1.0 + 5 / 16 * s**3
    r_perp = 1.0 + 1 / 8 * s**3
    return t_par, t_perp, r_par, r_perp


@njit(cache=True)
def bead_flow(pos, i, code, rate, height, g, flow_v, flow_w):
    """Ambient velocity and angular velocity ``Omega = curl(U)/2`` at bead ``i``, written
    into row ``i`` of ``flow_v`` and ``flow_w`` (left as they are for code 2, no flow).

    Code 0: shear ``U_x = rate (y + H/2)`` (lower plate at ``y = -H/2``); 1: parabolic
    ``U_x = rate H (1/4 - (y/H)^2)``; 3: linear ``U = G . r`` with ``G = g`` (the
    velocity gradient, ``shear_rate`` included), ``Omega`` half its vorticity
    (``FLOW_CODES``; docs/MODEL.md, "Flows").
    """
    if code == 0:
        flow_v[i, 0] = rate * (pos[i, 1] + 0.5 * height)
        flow_w[i, 2] = -0.5 * rate
    elif code == 1:
        flow_v[i, 0] = rate * height * (0.25 - (pos[i, 1] / height) ** 2)
        flow_w[i, 2] = rate * pos[i, 1] / height
    elif code == 3:
        for c in range(3):
            flow_v[i, c] = g[c, 0] * pos[i, 0] + g[c, 1] * pos[i, 1] + g[c, 2] * pos[i, 2]
        flow_w[i, 0] = 0.5 * (g[2, 1] - g[1, 2])
        flow_w[i, 1] = 0.5 * (g[0, 2] - g[2, 0])
        flow_w[i, 2] = 0.5 * (g[1, 0] - g[0, 1])


@njit(cache=True)
def flow_field(pos, code, rate, height, g):
    """``bead_flow`` at every point of ``pos`` (n, 3): velocity and angular velocity (n, 3)."""
    n = pos.shape[0]
    flow_v = np.zeros((n, 3))
    flow_w = np.zeros((n, 3))
    for i in range(n):
        bead_flow(pos, i, code, rate, height, g, flow_v, flow_w)
    return flow_v, flow_w


@njit(cache=True)
def bead_terms(y, k):
    """Everything per bead that enters the balance: geometry, free velocities, mobilities."""
    n, ball, socket = k.n_beads, k.ball_arm, k.socket_arm
    f0, height, shift, rate = k.repulsion_strength, k.channel_height, k.wall_shift, k.shear_rate
    flow_code = k.flow_code
    q = normalized_quats(y, n)
    e, u = axes(q)
    pos = positions(y, e, ball, socket)
    torque = model_torques(q, e, u, k)
    force = np.zeros((n, 3))
    if k.use_pairs:
        pair_forces(pos, f0, k.min_separation, force)
    mob_t = np.full((n, 3), 1.0 / 3.0)
    mob_r = np.ones((n, 3))
    flow_v = np.zeros((n, 3))
    flow_w = np.zeros((n, 3))
    g = k.velocity_gradient
    for i in range(n):
        h = pos[i, 1] + 0.5 * height
        if k.wall_repulsion:
            force[i, 1] += f0 * math.exp(-10.0 * (h - 0.5 - shift))
        rough = k.wall_roughness
        if k.wall_contact and h - 0.5 < rough:
            force[i, 1] += CONTACT_STRENGTH * (rough / max(h - 0.5, GAP_FLOOR * rough) - 1.0)
        if k.wall_hydrodynamics:
            tpar, tperp, rpar, rperp = wall_factors(max(h - 0.5, rough) / 0.5)
            mob_t[i, 0] = 1.0 / (3.0 * tpar)
            mob_t[i, 1] = 1.0 / (3.0 * tperp)
            mob_t[i, 2] = 1.0 / (3.0 * tpar)
            mob_r[i, 0] = 1.0 / rpar
            mob_r[i, 1] = 1.0 / rperp
            mob_r[i, 2] = 1.0 / rpar
        bead_flow(pos, i, flow_code, rate, height, g, flow_v, flow_w)
    free_v = flow_v + mob_t * force
    free_w = flow_w + mob_r * torque
    return q, e, pos, free_v, free_w, mob_t, mob_r


@njit(cache=True)
def quat_rate(q, w):
    """``(1/2) (0, w) * q`` per bead, flattened."""
    n = q.shape[0]
    out = np.empty(4 * n)
    for i in range(n):
        qw, qx, qy, qz = q[i, 0], q[i, 1], q[i, 2], q[i, 3]
        wx, wy, wz = w[i, 0], w[i, 1], w[i, 2]
        out[4 * i] = 0.5 * (-wx * qx - wy * qy - wz * qz)
        out[4 * i + 1] = 0.5 * (wx * qw + wy * qz - wz * qy)
        out[4 * i + 2] = 0.5 * (-wx * qz + wy * qw + wz * qx)
        out[4 * i + 3] = 0.5 * (wx * qy - wy * qx + wz * qw)
    return out


@njit(cache=True)
def rotation_increments(q, r):
    """Rotation vector ``2 vec(dq conj(q))`` (N, 3) of each bead's quaternion increment in
    the state increment ``r`` (the inverse of ``quat_rate`` for unit quaternions)."""
    n = q.shape[0]
    rot = np.empty((n, 3))
    for i in range(n):
        qw, qx, qy, qz = q[i, 0], q[i, 1], q[i, 2], q[i, 3]
        dw, dx, dy, dz = r[3 + 4 * i], r[4 + 4 * i], r[5 + 4 * i], r[6 + 4 * i]
        rot[i, 0] = 2.0 * (qw * dx - dw * qx - (dy * qz - dz * qy))
        rot[i, 1] = 2.0 * (qw * dy - dw * qy - (dz * qx - dx * qz))
        rot[i, 2] = 2.0 * (qw * dz - dw * qz - (dx * qy - dy * qx))
    return rot


@njit(cache=True)
def rotate_quat(q, rv):
    """``exp(rv / 2) * q``: rotate a quaternion by the world-frame rotation vector ``rv``."""
    ang = math.sqrt(rv[0] ** 2 + rv[1] ** 2 + rv[2] ** 2)
    if ang < 1e-300:
        return q.copy()
    s = math.sin(0.5 * ang) / ang
    pw = math.cos(0.5 * ang)
    px, py, pz = rv[0] * s, rv[1] * s, rv[2] * s
    qw, qx, qy, qz = q[0], q[1], q[2], q[3]
    return np.array(
        [
            pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
        ]
    )


@njit(cache=True)
def advance(cur, q, vcm, w, dt):
    """Move the centre by ``dt V_cm`` and turn each bead by ``dt w`` (exact exponential)."""
    n = q.shape[0]
    nxt = np.empty_like(cur)
    for c in range(3):
        nxt[c] = cur[c] + dt * vcm[c]
    for i in range(n):
        qn = rotate_quat(q[i], dt * w[i])
        for c in range(4):
            nxt[3 + 4 * i + c] = qn[c]
    return nxt

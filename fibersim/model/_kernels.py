"""Compiled (numba) kernels of the right-hand side and of the stiff step.

Same equations as the pure-numpy modules (``geometry``, ``elastic``, ``walls``,
``flows``, ``mobility``), written as loops over beads so that one evaluation is
``O(N)`` without numpy's per-call overhead; tests compare the two paths to
round-off. Compiled once per machine (``cache=True``).

Every kernel takes the model's constants as one ``KernelParams`` named tuple ``k``
(built by ``FiberModel``; numba compiles named tuples like plain ones).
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

FLOW_CODES = {"shear": 0, "parabolic": 1, "none": 2, "planar-extension": 3,
              "uniaxial-extension": 3, "linear": 3}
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
def _normalized_quats(y, n):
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
def _axes(q):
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
def _positions(y, e, ball, socket):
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
def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def _rest_directions(e, u, k):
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
def _model_torques(q, e, u, k):
    """Elastic torque per bead for the model's constants, curved or straight."""
    rest = _rest_directions(e, u, k) if k.curved else e
    return _joint_torques(q, e, u, rest, k.bending_stiffness, k.twisting_stiffness, k.bend_eq,
                          k.twist_eq, k.twist_code)


@njit(cache=True)
def _joint_torques(q, e, u, rest, kb, kt, beq, teq, twist_code):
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
                m = -kt[j] * _wrap(phi - teq[j])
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
                phi = _wrap(2.0 * math.atan2(rx, rw))
                den = max(rw * rw + rx * rx, 1e-300)
                g0, g1, g2 = 1.0, (rw * rz + rx * ry) / den, (rx * rz - rw * ry) / den
                # world = R_j g, with R_j's columns the body axes e_j, u_j, e_j x u_j
                v0 = e[j, 1] * u[j, 2] - e[j, 2] * u[j, 1]
                v1 = e[j, 2] * u[j, 0] - e[j, 0] * u[j, 2]
                v2 = e[j, 0] * u[j, 1] - e[j, 1] * u[j, 0]
                m = -kt[j] * _wrap(phi - teq[j])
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
def _pair_forces(pos, f0, min_sep, force):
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
def _wall_factors(eps):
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
def _bead_terms(y, k):
    """Everything per bead that enters the balance: geometry, free velocities, mobilities."""
    n, ball, socket = k.n_beads, k.ball_arm, k.socket_arm
    f0, height, shift, rate = k.repulsion_strength, k.channel_height, k.wall_shift, k.shear_rate
    flow_code = k.flow_code
    q = _normalized_quats(y, n)
    e, u = _axes(q)
    pos = _positions(y, e, ball, socket)
    torque = _model_torques(q, e, u, k)
    force = np.zeros((n, 3))
    if k.use_pairs:
        _pair_forces(pos, f0, k.min_separation, force)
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
            tpar, tperp, rpar, rperp = _wall_factors(max(h - 0.5, rough) / 0.5)
            mob_t[i, 0] = 1.0 / (3.0 * tpar)
            mob_t[i, 1] = 1.0 / (3.0 * tperp)
            mob_t[i, 2] = 1.0 / (3.0 * tpar)
            mob_r[i, 0] = 1.0 / rpar
            mob_r[i, 1] = 1.0 / rperp
            mob_r[i, 2] = 1.0 / rpar
        if flow_code == 0:
            flow_v[i, 0] = rate * h
            flow_w[i, 2] = -0.5 * rate
        elif flow_code == 1:
            flow_v[i, 0] = rate * height * (0.25 - (pos[i, 1] / height) ** 2)
            flow_w[i, 2] = rate * pos[i, 1] / height
        elif flow_code == 3:
            for c in range(3):
                flow_v[i, c] = g[c, 0] * pos[i, 0] + g[c, 1] * pos[i, 1] + g[c, 2] * pos[i, 2]
            flow_w[i, 0] = 0.5 * (g[2, 1] - g[1, 2])
            flow_w[i, 1] = 0.5 * (g[0, 2] - g[2, 0])
            flow_w[i, 2] = 0.5 * (g[1, 0] - g[0, 1])
    free_v = flow_v + mob_t * force
    free_w = flow_w + mob_r * torque
    return q, e, pos, free_v, free_w, mob_t, mob_r


@njit(cache=True)
def _inv3_into(m, out):
    """``out = inverse(m)`` (3x3, by cofactors; ``out`` must not be ``m``)."""
    a, b, c = m[0, 0], m[0, 1], m[0, 2]
    d, e, f = m[1, 0], m[1, 1], m[1, 2]
    g, h, i = m[2, 0], m[2, 1], m[2, 2]
    co0 = e * i - f * h
    co1 = f * g - d * i
    co2 = d * h - e * g
    det = a * co0 + b * co1 + c * co2
    out[0, 0] = co0 / det
    out[0, 1] = (c * h - b * i) / det
    out[0, 2] = (b * f - c * e) / det
    out[1, 0] = co1 / det
    out[1, 1] = (a * i - c * g) / det
    out[1, 2] = (c * d - a * f) / det
    out[2, 0] = co2 / det
    out[2, 1] = (b * g - a * h) / det
    out[2, 2] = (a * e - b * d) / det
    return out


@njit(cache=True)
def _fill_erot(e, m, scale, out):
    """``out += scale * [e]_x diag(m) [e]_x^T`` (3x3), without temporaries."""
    ex = ((0.0, -e[2], e[1]), (e[2], 0.0, -e[0]), (-e[1], e[0], 0.0))
    for i in range(3):
        for j in range(3):
            out[i, j] += scale * (ex[i][0] * m[0] * ex[j][0] + ex[i][1] * m[1] * ex[j][1]
                                  + ex[i][2] * m[2] * ex[j][2])


@njit(cache=True)
def _matvec(m, v, out, sign):
    for i in range(3):
        out[i] += sign * (m[i, 0] * v[0] + m[i, 1] * v[1] + m[i, 2] * v[2])


@njit(cache=True)
def solve_velocities(e, free_v, free_w, mob_t, mob_r, ball, socket):
    """Bead velocities and angular velocities: block Thomas on ``A X = -G u_free``.

    ``A`` is symmetric positive definite block tridiagonal (3x3 blocks); the
    forward sweep keeps each pivot block's inverse.
    """
    n = e.shape[0]
    m = n - 1
    v = free_v.copy()
    w = free_w.copy()
    if m == 0:
        return v, w
    rhs = np.empty((m, 3))
    for j in range(m):
        ea, eb, wa, wb = e[j], e[j + 1], free_w[j], free_w[j + 1]
        rhs[j, 0] = -(free_v[j + 1, 0] - free_v[j, 0] + ball * (ea[1] * wa[2] - ea[2] * wa[1])
                      + socket * (eb[1] * wb[2] - eb[2] * wb[1]))
        rhs[j, 1] = -(free_v[j + 1, 1] - free_v[j, 1] + ball * (ea[2] * wa[0] - ea[0] * wa[2])
                      + socket * (eb[2] * wb[0] - eb[0] * wb[2]))
        rhs[j, 2] = -(free_v[j + 1, 2] - free_v[j, 2] + ball * (ea[0] * wa[1] - ea[1] * wa[0])
                      + socket * (eb[0] * wb[1] - eb[1] * wb[0]))
    dinv = np.empty((m, 3, 3))
    upper = np.zeros((max(m - 1, 1), 3, 3))
    for j in range(m - 1):
        for c in range(3):
            upper[j, c, c] = -mob_t[j + 1, c]
        _fill_erot(e[j + 1], mob_r[j + 1], ball * socket, upper[j])
    d = np.empty((3, 3))
    lt = np.empty((3, 3))
    for j in range(m):
        d[:, :] = 0.0
        for c in range(3):
            d[c, c] = mob_t[j + 1, c] + mob_t[j, c]
        _fill_erot(e[j], mob_r[j], ball * ball, d)
        _fill_erot(e[j + 1], mob_r[j + 1], socket * socket, d)
        if j > 0:
            # L = U_{j-1}^T D'^{-1}_{j-1};  D_j -= L U_{j-1};  rhs_j -= L rhs_{j-1}
            u_prev, di = upper[j - 1], dinv[j - 1]
            for r in range(3):
                for c in range(3):
                    lt[r, c] = u_prev[0, r] * di[0, c] + u_prev[1, r] * di[1, c] \
                        + u_prev[2, r] * di[2, c]
            for r in range(3):
                for c in range(3):
                    d[r, c] -= lt[r, 0] * u_prev[0, c] + lt[r, 1] * u_prev[1, c] \
                        + lt[r, 2] * u_prev[2, c]
            _matvec(lt, rhs[j - 1], rhs[j], -1.0)
        _inv3_into(d, dinv[j])
    x = np.zeros((m, 3))
    _matvec(dinv[m - 1], rhs[m - 1], x[m - 1], 1.0)
    tmp = np.empty(3)
    for j in range(m - 2, -1, -1):
        tmp[:] = rhs[j]
        _matvec(upper[j], x[j + 1], tmp, -1.0)
        _matvec(dinv[j], tmp, x[j], 1.0)
    for j in range(m):
        xj, ea, eb = x[j], e[j], e[j + 1]
        for c in range(3):
            v[j + 1, c] += mob_t[j + 1, c] * xj[c]
            v[j, c] -= mob_t[j, c] * xj[c]
        w[j, 0] -= mob_r[j, 0] * ball * (ea[1] * xj[2] - ea[2] * xj[1])
        w[j, 1] -= mob_r[j, 1] * ball * (ea[2] * xj[0] - ea[0] * xj[2])
        w[j, 2] -= mob_r[j, 2] * ball * (ea[0] * xj[1] - ea[1] * xj[0])
        w[j + 1, 0] -= mob_r[j + 1, 0] * socket * (eb[1] * xj[2] - eb[2] * xj[1])
        w[j + 1, 1] -= mob_r[j + 1, 1] * socket * (eb[2] * xj[0] - eb[0] * xj[2])
        w[j + 1, 2] -= mob_r[j + 1, 2] * socket * (eb[0] * xj[1] - eb[1] * xj[0])
    return v, w


@njit(cache=True)
def _quat_rate(q, w):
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
def rhs(y, k):
    """``dy/dt``: centre-of-mass velocity and quaternion rates."""
    q, e, pos, free_v, free_w, mob_t, mob_r = _bead_terms(y, k)
    return _rates(y, k, q, e, free_v, free_w, mob_t, mob_r)


@njit(cache=True)
def _rates(y, k, q, e, free_v, free_w, mob_t, mob_r):
    """``dy/dt`` from the bead terms of ``y`` (the Rosenbrock stages reuse them)."""
    v, w = solve_velocities(e, free_v, free_w, mob_t, mob_r, k.ball_arm, k.socket_arm)
    out = np.empty(y.shape[0])
    for c in range(3):
        s = 0.0
        for i in range(v.shape[0]):
            s += v[i, c]
        out[c] = s / v.shape[0]
    out[3:] = _quat_rate(q, w)
    return out


@njit(cache=True)
def end_to_end(y, n, ball, socket):
    """End-to-end unit vector straight from the state (no position rebuild)."""
    q = _normalized_quats(y, n)
    e, _ = _axes(q)
    d = np.zeros(3)
    for i in range(n - 1):
        for c in range(3):
            d[c] += ball * e[i, c] + socket * e[i + 1, c]
    return d / math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)


@njit(cache=True)
def bead_heights(y, n, ball, socket):
    """Bead-centre ``y`` of every bead of a state (the adaptive step's gap control)."""
    e, _ = _axes(_normalized_quats(y, n))
    return _positions(y, e, ball, socket)[:, 1].copy()


@njit(cache=True)
def lowest_bead_height(y, n, ball, socket):
    """Smallest bead-centre ``y`` of a state (the wall guard, once per step)."""
    e, _ = _axes(_normalized_quats(y, n))
    pos = _positions(y, e, ball, socket)
    low = pos[0, 1]
    for i in range(1, n):
        low = min(low, pos[i, 1])
    return low


# --- the stiff step ------------------------------------------------------------------


@njit(cache=True)
def _rotate_quat(q, rv):
    """``exp(rv / 2) * q``: rotate a quaternion by the world-frame rotation vector ``rv``."""
    ang = math.sqrt(rv[0] ** 2 + rv[1] ** 2 + rv[2] ** 2)
    if ang < 1e-300:
        return q.copy()
    s = math.sin(0.5 * ang) / ang
    pw = math.cos(0.5 * ang)
    px, py, pz = rv[0] * s, rv[1] * s, rv[2] * s
    qw, qx, qy, qz = q[0], q[1], q[2], q[3]
    return np.array([pw * qw - px * qx - py * qy - pz * qz,
                     pw * qx + px * qw + py * qz - pz * qy,
                     pw * qy - px * qz + py * qw + pz * qx,
                     pw * qz + px * qy - py * qx + pz * qw])


@njit(cache=True)
def elastic_stiffness(y, k, delta=1e-7):
    """``K[i, j] = d T_i / d alpha_j`` (3x3 blocks, ``|i - j| <= 1``) by forward differences.

    ``alpha_j`` is a small world-frame rotation of bead ``j``. Beads three apart
    never share a joint, so one perturbation moves every third bead: 9 perturbed
    torque evaluations plus the unperturbed one, ``O(N)``. The matrix only enters
    the linearly implicit step (a W-method), so the ~1e-7 relative error of a
    forward difference costs nothing in accuracy. Returns ``(N, 3, 3, 3)``: block
    ``K[i, i + d - 1]`` stored at ``[i, d]``.
    """
    n = k.n_beads
    q0 = _normalized_quats(y, n)
    e0, u0 = _axes(q0)
    t0 = _model_torques(q0, e0, u0, k)
    out = np.zeros((n, 3, 3, 3))
    qp = q0.copy()
    rv = np.zeros(3)
    for colour in range(3):
        for ax in range(3):
            rv[:] = 0.0
            rv[ax] = delta
            for j in range(colour, n, 3):
                qp[j] = _rotate_quat(q0[j], rv)
            e, u = _axes(qp)
            t = _model_torques(qp, e, u, k)
            for j in range(colour, n, 3):
                for i in range(max(j - 1, 0), min(j + 2, n)):
                    d = j - i + 1
                    for c in range(3):
                        out[i, d, c, ax] = (t[i, c] - t0[i, c]) / delta
                qp[j] = q0[j]
    return out


@njit(cache=True)
def _band_lu_factor(a, kl, ku):
    """LU-factorise a banded matrix without pivoting, in place; ``a[i, j - i + kl]``.

    The multipliers are kept where the eliminated entries were (``_band_lu_apply``).
    Safe here: the unknowns are ordered (w_k, X_k) bead by bead, so every pivot
    block is a positive definite Schur complement (docs/INTEGRATORS.md).
    """
    n = a.shape[0]
    for p in range(n):
        piv = a[p, kl]
        for i in range(p + 1, min(p + kl + 1, n)):
            f = a[i, p - i + kl] / piv
            a[i, p - i + kl] = f
            if f != 0.0:
                for j in range(p + 1, min(p + ku + 1, n)):
                    a[i, j - i + kl] -= f * a[p, j - p + kl]


@njit(cache=True)
def _band_lu_apply(a, b, kl, ku):
    """Solve with a factor of ``_band_lu_factor``, in place on ``b``."""
    n = b.shape[0]
    for p in range(n):
        for i in range(p + 1, min(p + kl + 1, n)):
            f = a[i, p - i + kl]
            if f != 0.0:
                b[i] -= f * b[p]
    for p in range(n - 1, -1, -1):
        s = b[p]
        for j in range(p + 1, min(p + ku + 1, n)):
            s -= a[p, j - p + kl] * b[j]
        b[p] = s / a[p, kl]
    return b


BALANCE_BANDWIDTH = 8
"""Half bandwidth of the (w_k, X_k) balance matrix (``_balance_matrix``)."""


@njit(cache=True)
def _balance_matrix(e, mob_t, mob_r, stiffness, h, ball, socket):
    """The banded matrix of the balance in ``(w_k, X_k)`` with the elastic torque taken
    after a rotation ``h w`` (``implicit_velocities``): LAPACK-like ``a[i, j - i + kl]``."""
    n = e.shape[0]
    size = 6 * n - 3
    kl = BALANCE_BANDWIDTH
    a = np.zeros((size, 2 * kl + 1))
    ex = np.zeros((n, 3, 3))
    for i in range(n):
        ex[i, 0, 1] = -e[i, 2]
        ex[i, 0, 2] = e[i, 1]
        ex[i, 1, 0] = e[i, 2]
        ex[i, 1, 2] = -e[i, 0]
        ex[i, 2, 0] = -e[i, 1]
        ex[i, 2, 1] = e[i, 0]
    for i in range(n):
        iw, ix = 6 * i, 6 * i + 3
        # rotation of bead i: Zr w - h K w + b [e] X_i + c [e] X_{i-1} = Zr free_w
        for c in range(3):
            a[iw + c, kl] = 1.0 / mob_r[i, c]
        if h != 0.0:
            for d in range(3):
                jb = i + d - 1
                if jb < 0 or jb >= n:
                    continue
                for r in range(3):
                    for c in range(3):
                        a[iw + r, 6 * jb + c - (iw + r) + kl] -= h * stiffness[i, d, r, c]
        for r in range(3):
            for c in range(3):
                if i < n - 1:
                    a[iw + r, ix + c - (iw + r) + kl] += ball * ex[i, r, c]
                if i > 0:
                    a[iw + r, 6 * (i - 1) + 3 + c - (iw + r) + kl] += socket * ex[i, r, c]
        if i < n - 1:
            # joint i with v eliminated:
            # (Mt_{i+1} + Mt_i) X_i - Mt_{i+1} X_{i+1} - Mt_i X_{i-1}
            #     + b [e_i] w_i + c [e_{i+1}] w_{i+1} = free_v_i - free_v_{i+1}
            for r in range(3):
                row = ix + r
                a[row, kl] = mob_t[i + 1, r] + mob_t[i, r]
                if i < n - 2:
                    a[row, 6 * (i + 1) + 3 + r - row + kl] = -mob_t[i + 1, r]
                if i > 0:
                    a[row, 6 * (i - 1) + 3 + r - row + kl] = -mob_t[i, r]
                for c in range(3):
                    a[row, iw + c - row + kl] += ball * ex[i, r, c]
                    a[row, 6 * (i + 1) + c - row + kl] += socket * ex[i + 1, r, c]
    return a


@njit(cache=True)
def _velocities_from_solution(sol, free_v, mob_t):
    """Bead angular velocities (N, 3) and the centre-of-mass velocity (3,) from the
    solution ``(w_k, X_k)`` of the banded balance."""
    n = free_v.shape[0]
    w = np.empty((n, 3))
    vcm = np.zeros(3)
    for i in range(n):
        for c in range(3):
            w[i, c] = sol[6 * i + c]
            vi = free_v[i, c]
            if i < n - 1:
                vi -= mob_t[i, c] * sol[6 * i + 3 + c]
            if i > 0:
                vi += mob_t[i, c] * sol[6 * (i - 1) + 3 + c]
            vcm[c] += vi
    return w, vcm / n


@njit(cache=True)
def implicit_velocities(y, k, stiffness, h):
    """Velocities from the balance with the elastic torque taken at the end of a step.

    Solves ``Zr (Omega - w) + T_el + h K w + T_c = 0`` (the elastic torque
    linearised after a rotation ``h w``) together with the translational balance
    and the joints. The bead velocities are eliminated first,
    ``v_k = U_k + M_t,k (F_k + X_{k-1} - X_k)``, which leaves one banded system in
    ``(w_k, X_k)`` per bead, bandwidth 8, ``O(N)``. ``h = 0`` gives ``velocities``.
    """
    q, e, pos, free_v, free_w, mob_t, mob_r = _bead_terms(y, k)
    n = e.shape[0]
    a = _balance_matrix(e, mob_t, mob_r, stiffness, h, k.ball_arm, k.socket_arm)
    b = np.zeros(6 * n - 3)
    for i in range(n):
        for c in range(3):
            b[6 * i + c] = (1.0 / mob_r[i, c]) * free_w[i, c]
        if i < n - 1:
            for r in range(3):
                b[6 * i + 3 + r] = free_v[i, r] - free_v[i + 1, r]
    _band_lu_factor(a, BALANCE_BANDWIDTH, BALANCE_BANDWIDTH)
    sol = _band_lu_apply(a, b, BALANCE_BANDWIDTH, BALANCE_BANDWIDTH)
    w, vcm = _velocities_from_solution(sol, free_v, mob_t)
    return vcm, w, q


@njit(cache=True)
def implicit_euler_substeps(y, k, stiffness, h, substeps):
    """``substeps`` linearly implicit Euler steps of size ``h / substeps``.

    Each substep solves ``implicit_velocities`` at the current state, moves the
    centre of mass by ``dt V_cm`` and turns each bead by the rotation vector
    ``dt w`` (exact quaternion exponential, so quaternions stay unit).
    """
    dt = h / substeps
    cur = y.copy()
    for _ in range(substeps):
        vcm, w, q = implicit_velocities(cur, k, stiffness, dt)
        cur = _advance(cur, q, vcm, w, dt)
    return cur


@njit(cache=True)
def _advance(cur, q, vcm, w, dt):
    """Move the centre by ``dt V_cm`` and turn each bead by ``dt w`` (exact exponential)."""
    n = q.shape[0]
    nxt = np.empty_like(cur)
    for c in range(3):
        nxt[c] = cur[c] + dt * vcm[c]
    for i in range(n):
        qn = _rotate_quat(q[i], dt * w[i])
        for c in range(4):
            nxt[3 + 4 * i + c] = qn[c]
    return nxt


@njit(cache=True)
def implicit_euler_column(y, k, stiffness, h, order):
    """Rows ``j = 0 .. order-1``: ``implicit_euler_substeps`` with ``j + 1`` substeps."""
    out = np.empty((order, y.shape[0]))
    for j in range(order):
        out[j] = implicit_euler_substeps(y, k, stiffness, h, j + 1)
    return out


@njit(cache=True)
def largest_turn(y0, y1):
    """Largest rotation angle of any bead from state ``y0`` to ``y1`` [rad].

    A non-finite ``y1`` gives an infinite turn.
    """
    n = (y0.shape[0] - 3) // 4
    turn = 0.0
    for b in range(n):
        d = 0.0
        s0 = 0.0
        s1 = 0.0
        for c in range(4):
            a0 = y0[3 + 4 * b + c]
            a1 = y1[3 + 4 * b + c]
            d += a0 * a1
            s0 += a0 * a0
            s1 += a1 * a1
        cosine = abs(d) / math.sqrt(s0 * s1)
        if not cosine == cosine:  # NaN state
            return math.inf
        angle = 2.0 * math.acos(min(1.0, cosine))
        if angle > turn:
            turn = angle
    return turn


# --- the Rosenbrock-W step ------------------------------------------------------------


@njit(cache=True)
def _w_solve(lu, q, mob_t, stiffness, gh, r):
    """``x`` with ``(I - gh W) x = r`` for the elastic W-matrix ``W = P A K R``.

    ``R`` turns a quaternion increment into the bead's rotation vector, ``K`` is the
    elastic stiffness, ``A`` the balance's map from torques to velocities (through the
    factorised banded matrix ``lu`` of ``_balance_matrix`` at step ``gh``) and ``P``
    turns angular velocities back into quaternion rates. With ``z = R x`` and
    ``u = gh A K z``: ``u = A (gh K (R r) + gh K u)``, one banded solve with the free
    torque ``gh K R r``, then ``x = r + (V_cm(u), P u)``.
    """
    n = q.shape[0]
    rot = np.empty((n, 3))
    for i in range(n):
        qw, qx, qy, qz = q[i, 0], q[i, 1], q[i, 2], q[i, 3]
        dw, dx, dy, dz = r[3 + 4 * i], r[4 + 4 * i], r[5 + 4 * i], r[6 + 4 * i]
        # 2 vec(dq * conj(q))
        rot[i, 0] = 2.0 * (qw * dx - dw * qx - (dy * qz - dz * qy))
        rot[i, 1] = 2.0 * (qw * dy - dw * qy - (dz * qx - dx * qz))
        rot[i, 2] = 2.0 * (qw * dz - dw * qz - (dx * qy - dy * qx))
    b = np.zeros(6 * n - 3)
    for i in range(n):
        for d in range(3):
            j = i + d - 1
            if j < 0 or j >= n:
                continue
            for row in range(3):
                b[6 * i + row] += gh * (stiffness[i, d, row, 0] * rot[j, 0]
                                        + stiffness[i, d, row, 1] * rot[j, 1]
                                        + stiffness[i, d, row, 2] * rot[j, 2])
    _band_lu_apply(lu, b, BALANCE_BANDWIDTH, BALANCE_BANDWIDTH)
    u, vcm = _velocities_from_solution(b, np.zeros((n, 3)), mob_t)
    x = r.copy()
    for c in range(3):
        x[c] += vcm[c]
    x[3:] += _quat_rate(q, u)
    return x


@njit(cache=True)
def rosenbrock_stages(y, k, stiffness, h, gamma, stage_a, stage_c, weights, error_weights,
                      rate0):
    """One Rosenbrock-W step in the transformed form (Hairer & Wanner IV.7, (7.25)).

    ``(I / (h gamma) - W) U_i = f(y + sum_j stage_a[i, j] U_j) + sum_j stage_c[i, j] U_j / h``
    with the elastic W-matrix at ``y`` (``_w_solve``), factorised once for every stage.
    ``rate0`` is ``f(y)`` when known (the last step's end rate), else an empty array.
    Returns the new state ``y + sum weights_i U_i``, the error estimate
    ``sum error_weights_i U_i``, the number of right-hand sides evaluated, ``f(y)`` and
    ``f`` at the new state (for dense output and the next step's first stage).
    """
    q, e, pos, free_v, free_w, mob_t, mob_r = _bead_terms(y, k)
    gh = gamma * h
    lu = _balance_matrix(e, mob_t, mob_r, stiffness, gh, k.ball_arm, k.socket_arm)
    _band_lu_factor(lu, BALANCE_BANDWIDTH, BALANCE_BANDWIDTH)
    stages = weights.shape[0]
    size = y.shape[0]
    u = np.zeros((stages, size))
    nfev = 0
    if rate0.shape[0] == size:
        f0 = rate0.copy()
    else:
        f0 = _rates(y, k, q, e, free_v, free_w, mob_t, mob_r)
        nfev += 1
    for i in range(stages):
        if i == 0:
            f = f0.copy()
        else:
            yi = y.copy()
            for j in range(i):
                if stage_a[i, j] != 0.0:
                    for m in range(size):
                        yi[m] += stage_a[i, j] * u[j, m]
            f = rhs(yi, k)
            nfev += 1
        for j in range(i):
            if stage_c[i, j] != 0.0:
                for m in range(size):
                    f[m] += stage_c[i, j] / h * u[j, m]
        for m in range(size):
            f[m] *= gh
        u[i] = _w_solve(lu, q, mob_t, stiffness, gh, f)
    y_new = y.copy()
    err = np.zeros(size)
    for i in range(stages):
        for m in range(size):
            y_new[m] += weights[i] * u[i, m]
            err[m] += error_weights[i] * u[i, m]
    # the error estimate filtered through the step's matrix, (I - h gamma W)^-1 err: equal
    # for the slow components, damped for the stiff elastic ones, whose raw estimate does
    # not shrink with the step (Shampine; Hairer & Wanner IV.8)
    err = _w_solve(lu, q, mob_t, stiffness, gh, err)
    f1 = rhs(y_new, k)
    return y_new, err, nfev + 1, f0, f1


@njit(cache=True)
def normalized_state(y):
    """``y`` with every quaternion divided by its norm (``FiberModel.project``: the same
    arithmetic as numpy's ``q / norm(q)``, compiled because it runs once per step)."""
    out = y.copy()
    n = (y.shape[0] - 3) // 4
    for i in range(n):
        s = 0.0
        for c in range(4):
            s += y[3 + 4 * i + c] * y[3 + 4 * i + c]
        s = math.sqrt(s)
        for c in range(4):
            out[3 + 4 * i + c] = y[3 + 4 * i + c] / s
    return out

"""Compiled (numba) stiff step of the free-draining fiber: linearly implicit substeps and
the Rosenbrock-W stages.

The elastic torque is linearised with its stiffness ``K`` (``elastic_stiffness``, analytic,
block tridiagonal); the balance with ``h K`` is one banded system in the
unknowns ``(w_k, X_k)``, bandwidth 8, factorised without pivoting (docs/INTEGRATORS.md).
The per-bead terms are the shared laws of ``_laws``, the explicit rates ``_kernels``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from fibersim.model._kernels import rates, rhs
from fibersim.model._laws import (
    advance,
    axes,
    bead_terms,
    model_torques,
    normalized_quats,
    quat_rate,
    rest_directions,
    rotate_quat,
    rotation_increments,
    wrap,
)
from fibersim.model._rpy import dense_w_factor, dense_w_solve
from fibersim.model._rpy import rhs as interacting_rhs


@njit(cache=True)
def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(cache=True)
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True)
def _qmul(p, q):
    """Quaternion product ``p * q`` of (w, x, y, z) tuples."""
    return (
        p[0] * q[0] - p[1] * q[1] - p[2] * q[2] - p[3] * q[3],
        p[0] * q[1] + p[1] * q[0] + p[2] * q[3] - p[3] * q[2],
        p[0] * q[2] - p[1] * q[3] + p[2] * q[0] + p[3] * q[1],
        p[0] * q[3] + p[1] * q[2] - p[2] * q[1] + p[3] * q[0],
    )


@njit(cache=True)
def _bend_ratio_slope(s, cth, th, beq):
    """``ratio'(theta) / sin(theta)`` of the bending law's ``ratio = (theta - beq) / sin``.

    The torque is ``-k_b ratio (r x b)`` with ``|r x b| = s = sin(theta)``; for a straight
    rest shape the slope tends to 1/3 (``theta / sin(theta) = 1 + theta^2/6 + ...``), where
    the closed form cancels, so the series is used below 1e-3 rad (error ~theta^4)."""
    if s <= 1e-12:
        return 1.0 / 3.0 if beq == 0.0 else 0.0  # as the torque's own ratio there
    if beq == 0.0 and th < 1e-3:
        return 1.0 / 3.0 + 2.0 * th * th / 15.0
    return (s - (th - beq) * cth) / (s * s * s)


@njit(cache=True)
def elastic_stiffness(y, k):
    """``K[i, j] = d T_i / d alpha_j`` (3x3 blocks, ``|i - j| <= 1``), analytic.

    ``alpha_j`` is a small world-frame rotation of bead ``j``: every vector carried by the
    bead turns by ``alpha x v`` and its quaternion by ``(1/2) (0, alpha) q``. Joint ``j``'s
    torque (``_laws.joint_torques``: bending about the rest direction, which bead ``j``
    carries, and either twist) acts as ``+t`` on bead ``j + 1`` and ``-t`` on bead ``j``, and
    depends on beads ``j`` and ``j + 1`` only, so each joint gives four blocks. The chain
    rule is written out per law (derivation in docs/INTEGRATORS.md, "The elastic
    Jacobian"); ``finite_difference_stiffness`` is the check (tests/test_mobility.py, to
    1e-7). ``O(N)``, one pass over the joints. Returns ``(N, 3, 3, 3)``: block
    ``K[i, i + d - 1]`` stored at ``[i, d]``. Where the twist angle wraps at +-pi the torque
    jumps and this is the one-sided slope (a difference quotient would straddle the jump).
    """
    n = k.n_beads
    q = normalized_quats(y, n)
    e, u = axes(q)
    rest = rest_directions(e, u, k) if k.curved else e
    out = np.zeros((n, 3, 3, 3))
    zero = (0.0, 0.0, 0.0)
    for j in range(n - 1):
        kb, kt, beq, teq = (
            k.bending_stiffness[j],
            k.twisting_stiffness[j],
            k.bend_eq[j],
            k.twist_eq[j],
        )
        ej = (e[j, 0], e[j, 1], e[j, 2])
        uj = (u[j, 0], u[j, 1], u[j, 2])
        ek = (e[j + 1, 0], e[j + 1, 1], e[j + 1, 2])
        uk = (u[j + 1, 0], u[j + 1, 1], u[j + 1, 2])
        r = (rest[j, 0], rest[j, 1], rest[j, 2])
        # bending: t = -kb ratio c, c = r x b (b = e_{j+1}), theta = atan2(|c|, r.b)
        c = _cross(r, ek)
        s = math.sqrt(_dot(c, c))
        cth = _dot(r, ek)
        th = math.atan2(s, cth)
        if s > 1e-12:
            ratio = (th - beq) / s
        elif beq == 0.0:
            ratio = 1.0
        else:
            ratio = 0.0
        slope = _bend_ratio_slope(s, cth, th, beq)
        norm2 = s * s + cth * cth
        # projection twist: phi = angle from u_j to u_{j+1}, both projected normal to e_j
        da = _dot(uj, ej)
        db = _dot(uk, ej)
        ua = (uj[0] - da * ej[0], uj[1] - da * ej[1], uj[2] - da * ej[2])
        ub = (uk[0] - db * ej[0], uk[1] - db * ej[1], uk[2] - db * ej[2])
        xab = _cross(ua, ub)
        ty, tx = _dot(xab, ej), _dot(ua, ub)
        # swing-twist: relative quaternion conj(q_j) q_{j+1}
        pj = (q[j, 0], -q[j, 1], -q[j, 2], -q[j, 3])
        qk = (q[j + 1, 0], q[j + 1, 1], q[j + 1, 2], q[j + 1, 3])
        rel = _qmul(pj, qk)
        rw, rx, ry, rz = rel
        den = max(rw * rw + rx * rx, 1e-300)
        g1, g2 = (rw * rz + rx * ry) / den, (rx * rz - rw * ry) / den
        vj = _cross(ej, uj)
        world = (
            ej[0] + uj[0] * g1 + vj[0] * g2,
            ej[1] + uj[1] * g1 + vj[1] * g2,
            ej[2] + uj[2] * g1 + vj[2] * g2,
        )
        if k.twist_code == 0:
            m = -kt * wrap(math.atan2(ty, tx) - teq)
        else:
            m = -kt * wrap(2.0 * math.atan2(rx, rw) - teq)
        for side in range(2):  # 0: bead j turns, 1: bead j + 1 turns
            col = j + side
            for ax in range(3):
                al = (1.0 if ax == 0 else 0.0, 1.0 if ax == 1 else 0.0, 1.0 if ax == 2 else 0.0)
                if side == 0:
                    d_ej, d_uj, d_r = _cross(al, ej), _cross(al, uj), _cross(al, r)
                    d_ek, d_uk = zero, zero
                else:
                    d_ej, d_uj, d_r = zero, zero, zero
                    d_ek, d_uk = _cross(al, ek), _cross(al, uk)
                # bending
                d_c = _cross(d_r, ek)
                d_c2 = _cross(r, d_ek)
                d_c = (d_c[0] + d_c2[0], d_c[1] + d_c2[1], d_c[2] + d_c2[2])
                d_cth = _dot(d_r, ek) + _dot(r, d_ek)
                d_ratio = slope * (cth * _dot(c, d_c) - s * s * d_cth) / norm2
                dt0 = -kb * (d_ratio * c[0] + ratio * d_c[0])
                dt1 = -kb * (d_ratio * c[1] + ratio * d_c[1])
                dt2 = -kb * (d_ratio * c[2] + ratio * d_c[2])
                if kt != 0.0 and k.twist_code == 0:
                    d_da = _dot(d_uj, ej) + _dot(uj, d_ej)
                    d_db = _dot(d_uk, ej) + _dot(uk, d_ej)
                    d_ua = (
                        d_uj[0] - d_da * ej[0] - da * d_ej[0],
                        d_uj[1] - d_da * ej[1] - da * d_ej[1],
                        d_uj[2] - d_da * ej[2] - da * d_ej[2],
                    )
                    d_ub = (
                        d_uk[0] - d_db * ej[0] - db * d_ej[0],
                        d_uk[1] - d_db * ej[1] - db * d_ej[1],
                        d_uk[2] - d_db * ej[2] - db * d_ej[2],
                    )
                    x1, x2 = _cross(d_ua, ub), _cross(ua, d_ub)
                    d_x = (x1[0] + x2[0], x1[1] + x2[1], x1[2] + x2[2])
                    d_ty = _dot(d_x, ej) + _dot(xab, d_ej)
                    d_tx = _dot(d_ua, ub) + _dot(ua, d_ub)
                    d_m = -kt * (tx * d_ty - ty * d_tx) / (tx * tx + ty * ty)
                    dt0 += d_m * ej[0] + m * d_ej[0]
                    dt1 += d_m * ej[1] + m * d_ej[1]
                    dt2 += d_m * ej[2] + m * d_ej[2]
                elif kt != 0.0:
                    # d rel = -+ (1/2) conj(q_j) (0, alpha) q_{j+1}
                    half = -0.5 if side == 0 else 0.5
                    d_rel = _qmul(pj, _qmul((0.0, al[0], al[1], al[2]), qk))
                    d_rw, d_rx = half * d_rel[0], half * d_rel[1]
                    d_ry, d_rz = half * d_rel[2], half * d_rel[3]
                    d_m = -kt * 2.0 * (rw * d_rx - rx * d_rw) / den
                    d_den = 2.0 * (rw * d_rw + rx * d_rx) if den > 1e-300 else 0.0
                    d_g1 = (d_rw * rz + rw * d_rz + d_rx * ry + rx * d_ry - g1 * d_den) / den
                    d_g2 = (d_rx * rz + rx * d_rz - d_rw * ry - rw * d_ry - g2 * d_den) / den
                    d_vj = _cross(al, vj) if side == 0 else zero
                    for cc in range(3):
                        d_world = (
                            d_ej[cc] + d_uj[cc] * g1 + d_vj[cc] * g2 + uj[cc] * d_g1 + vj[cc] * d_g2
                        )
                        dtc = d_m * world[cc] + m * d_world
                        if cc == 0:
                            dt0 += dtc
                        elif cc == 1:
                            dt1 += dtc
                        else:
                            dt2 += dtc
                # +t on bead j + 1, -t on bead j; block [i, col - i + 1]
                out[j + 1, col - j, 0, ax] += dt0
                out[j + 1, col - j, 1, ax] += dt1
                out[j + 1, col - j, 2, ax] += dt2
                out[j, col - j + 1, 0, ax] -= dt0
                out[j, col - j + 1, 1, ax] -= dt1
                out[j, col - j + 1, 2, ax] -= dt2
    return out


@njit(cache=True)
def finite_difference_stiffness(y, k, delta=1e-7):
    """``elastic_stiffness`` by forward differences: the reference it is checked against
    (tests/test_mobility.py) and the stiff step's Jacobian before 0.4 (benchmarks/profile_step.py).

    ``alpha_j`` is a small world-frame rotation of bead ``j``. Beads three apart
    never share a joint, so one perturbation moves every third bead: 9 perturbed
    torque evaluations plus the unperturbed one, ``O(N)``. The matrix only enters
    the linearly implicit step (a W-method), so the ~1e-7 relative error of a
    forward difference costs nothing in accuracy; it costs 10 torque evaluations.
    Returns ``(N, 3, 3, 3)`` as ``elastic_stiffness``.
    """
    n = k.n_beads
    q0 = normalized_quats(y, n)
    e0, u0 = axes(q0)
    t0 = model_torques(q0, e0, u0, k)
    out = np.zeros((n, 3, 3, 3))
    qp = q0.copy()
    rv = np.zeros(3)
    for colour in range(3):
        for ax in range(3):
            rv[:] = 0.0
            rv[ax] = delta
            for j in range(colour, n, 3):
                qp[j] = rotate_quat(q0[j], rv)
            e, u = axes(qp)
            t = model_torques(qp, e, u, k)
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
    q, e, pos, free_v, free_w, mob_t, mob_r = bead_terms(y, k)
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
        cur = advance(cur, q, vcm, w, dt)
    return cur


@njit(cache=True)
def implicit_euler_column(y, k, stiffness, h, order):
    """Rows ``j = 0 .. order-1``: ``implicit_euler_substeps`` with ``j + 1`` substeps."""
    out = np.empty((order, y.shape[0]))
    for j in range(order):
        out[j] = implicit_euler_substeps(y, k, stiffness, h, j + 1)
    return out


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
    rot = rotation_increments(q, r)
    b = np.zeros(6 * n - 3)
    for i in range(n):
        for d in range(3):
            j = i + d - 1
            if j < 0 or j >= n:
                continue
            for row in range(3):
                b[6 * i + row] += gh * (
                    stiffness[i, d, row, 0] * rot[j, 0]
                    + stiffness[i, d, row, 1] * rot[j, 1]
                    + stiffness[i, d, row, 2] * rot[j, 2]
                )
    _band_lu_apply(lu, b, BALANCE_BANDWIDTH, BALANCE_BANDWIDTH)
    u, vcm = _velocities_from_solution(b, np.zeros((n, 3)), mob_t)
    x = r.copy()
    for c in range(3):
        x[c] += vcm[c]
    x[3:] += quat_rate(q, u)
    return x


@njit(cache=True)
def _stage_solve(interacting, lu, q, mob_t, stiffness, dense, velocity_response, kd, gh, r):
    """``(I - gh W) x = r`` with the factor of either mobility (``rosenbrock_stages``)."""
    if interacting:
        return dense_w_solve(dense, q, velocity_response, kd, gh, r)
    return _w_solve(lu, q, mob_t, stiffness, gh, r)


@njit(cache=True)
def rosenbrock_stages(
    y, k, stiffness, h, gamma, stage_a, stage_c, weights, error_weights, rate0, interacting
):
    """One Rosenbrock-W step in the transformed form (Hairer & Wanner IV.7, (7.25)).

    ``(I / (h gamma) - W) U_i = f(y + sum_j stage_a[i, j] U_j) + sum_j stage_c[i, j] U_j / h``
    with the elastic W-matrix at ``y``, factorised once for every stage: free-draining, the
    banded balance (``_w_solve``); ``interacting`` (RPY), the dense ``3N`` system of
    ``_rpy.dense_w_factor``. ``rate0`` is ``f(y)`` when known (the last step's end rate),
    else an empty array. Returns the new state ``y + sum weights_i U_i``, the error estimate
    ``sum error_weights_i U_i``, the number of right-hand sides evaluated, ``f(y)`` and
    ``f`` at the new state (for dense output and the next step's first stage).
    """
    gh = gamma * h
    size = y.shape[0]
    known = rate0.shape[0] == size
    nfev = 0
    if interacting:
        q, dense, velocity_response, kd = dense_w_factor(y, k, stiffness, gh)
        lu = np.zeros((1, 1))
        mob_t = np.zeros((1, 3))
        f0 = rate0.copy() if known else interacting_rhs(y, k)
    else:
        q, e, pos, free_v, free_w, mob_t, mob_r = bead_terms(y, k)
        lu = _balance_matrix(e, mob_t, mob_r, stiffness, gh, k.ball_arm, k.socket_arm)
        _band_lu_factor(lu, BALANCE_BANDWIDTH, BALANCE_BANDWIDTH)
        dense = np.zeros((1, 1))
        velocity_response = np.zeros((3, 1))
        kd = np.zeros((1, 1))
        f0 = rate0.copy() if known else rates(y, k, q, e, free_v, free_w, mob_t, mob_r)
    if not known:
        nfev += 1
    stages = weights.shape[0]
    u = np.zeros((stages, size))
    for i in range(stages):
        if i == 0:
            f = f0.copy()
        else:
            yi = y.copy()
            for j in range(i):
                if stage_a[i, j] != 0.0:
                    for m in range(size):
                        yi[m] += stage_a[i, j] * u[j, m]
            f = interacting_rhs(yi, k) if interacting else rhs(yi, k)
            nfev += 1
        for j in range(i):
            if stage_c[i, j] != 0.0:
                for m in range(size):
                    f[m] += stage_c[i, j] / h * u[j, m]
        for m in range(size):
            f[m] *= gh
        u[i] = _stage_solve(
            interacting, lu, q, mob_t, stiffness, dense, velocity_response, kd, gh, f
        )
    y_new = y.copy()
    err = np.zeros(size)
    for i in range(stages):
        for m in range(size):
            y_new[m] += weights[i] * u[i, m]
            err[m] += error_weights[i] * u[i, m]
    # the error estimate filtered through the step's matrix, (I - h gamma W)^-1 err: equal
    # for the slow components, damped for the stiff elastic ones, whose raw estimate does
    # not shrink with the step (Shampine; Hairer & Wanner IV.8)
    err = _stage_solve(interacting, lu, q, mob_t, stiffness, dense, velocity_response, kd, gh, err)
    f1 = interacting_rhs(y_new, k) if interacting else rhs(y_new, k)
    return y_new, err, nfev + 1, f0, f1

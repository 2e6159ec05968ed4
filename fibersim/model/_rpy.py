"""Compiled (numba) right-hand side and stiff substep with the RPY mobility.

Same equations as the numpy oracle ``tests/oracle/rpy.py`` (``fibersim.model.rpy`` keeps the
tensor in numpy for the rigid chain):
the dense grand mobility ``M`` (6N, 6N; ``(v_1..v_N, w_1..w_N)``), the joint forces from
``(G M G^T) X = -G u0`` with ``u0 = (U, Omega) + M (F, T)``. The per-bead terms (flow,
elastic torques, repulsion, the free-draining self part of ``u0``) come from
``_laws.bead_terms``, so every flow the free-draining kernels know works here too.
Imported only by ``fibersim.model`` (private, like ``_kernels``).

The stiff substep (``implicit_velocities``) takes the elastic torque at the end of the
substep, ``T_el + h K w``. With ``P = M G^T``, ``A = G P`` and ``Y = A^-1 P_r^T`` (``_r``:
the rotation rows) the joint forces are eliminated,
``X = X_0 - h Y K w``, which leaves one dense system in the angular velocities,
``(I - h C K) w = w_0`` with the constrained rotational mobility ``C = M_rr - P_r Y``
(3N, 3N), ``w_0`` the explicit angular velocities. Then
``v = u0_v + P_v X + h M_vr K w``. Costs ``O(N^3)``: two dense LU solves per substep.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from fibersim.model._laws import (
    advance,
    axes,
    bead_terms,
    model_torques,
    normalized_quats,
    pair_forces,
    quat_rate,
    rotation_increments,
)


@njit(cache=True)
def grand_mobility(pos):
    """Dense RPY grand mobility (6N, 6N) of beads at ``pos`` (see ``rpy.pair_blocks``)."""
    n = pos.shape[0]
    m = np.zeros((6 * n, 6 * n))
    off = 3 * n
    for i in range(3 * n):
        m[i, i] = 1.0 / 3.0
        m[off + i, off + i] = 1.0
    for i in range(n):
        for j in range(i + 1, n):
            r0 = pos[i, 0] - pos[j, 0]
            r1 = pos[i, 1] - pos[j, 1]
            r2 = pos[i, 2] - pos[j, 2]
            s = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
            e = (r0 / s, r1 / s, r2 / s)
            if s >= 1.0:  # 2a
                ct_i = (1.0 + 1.0 / (6.0 * s * s)) / (8.0 * s)  # 2a^2/3 = 1/6
                ct_e = (1.0 - 0.5 / (s * s)) / (8.0 * s)  # 2a^2 = 1/2
                cx = 1.0 / (8.0 * s * s)
                cr_i = -1.0 / (16.0 * s * s * s)
                cr_e = 3.0 / (16.0 * s * s * s)
            else:  # overlap, a = 1/2: 6 pi eta a = 3, 16 pi eta a^2 = 4, 8 pi eta a^3 = 1
                ct_i = (1.0 - 9.0 * s / 16.0) / 3.0
                ct_e = (3.0 * s / 16.0) / 3.0
                cx = (1.0 - 0.75 * s) * (2.0 * s) / 4.0
                cr_i = 1.0 - 27.0 * s / 16.0 + 5.0 * s * s * s / 8.0
                cr_e = 9.0 * s / 16.0 - 3.0 * s * s * s / 8.0
            ti, tj, ri, rj = 3 * i, 3 * j, off + 3 * i, off + 3 * j
            for a in range(3):
                for b in range(3):
                    ee = e[a] * e[b]
                    tt = ct_e * ee
                    rr = cr_e * ee
                    if a == b:
                        tt += ct_i
                        rr += cr_i
                    m[ti + a, tj + b] = tt
                    m[tj + a, ti + b] = tt
                    m[ri + a, rj + b] = rr
                    m[rj + a, ri + b] = rr
            # rt(i, j) = tr(i, j) = -cx [e]  (F x e), e = (r_i - r_j)/s; (j, i) has -e
            x01, x02, x12 = cx * e[2], -cx * e[1], cx * e[0]
            # -cx [e] = [[0, cx e2, -cx e1], [-cx e2, 0, cx e0], [cx e1, -cx e0, 0]]
            for base_r, base_c, sign in (
                (ri, tj, 1.0),
                (ti, rj, 1.0),
                (rj, ti, -1.0),
                (tj, ri, -1.0),
            ):
                m[base_r + 0, base_c + 1] = sign * x01
                m[base_r + 0, base_c + 2] = sign * x02
                m[base_r + 1, base_c + 0] = -sign * x01
                m[base_r + 1, base_c + 2] = sign * x12
                m[base_r + 2, base_c + 0] = -sign * x02
                m[base_r + 2, base_c + 1] = -sign * x12
    return m


@njit(cache=True)
def _constraint_products(mob, e, ball, socket):
    """``P = M G^T`` (6N, 3(N-1)) and ``A = G P`` (3(N-1), 3(N-1)) with the sparse ``G``."""
    n = e.shape[0]
    nm = 3 * (n - 1)
    size = 6 * n
    off = 3 * n
    p = np.zeros((size, nm))
    # column block j of G^T: +I on v_{j+1}, -I on v_j, (b [e_j])^T = -b [e_j] on w_j,
    # -c [e_{j+1}] on w_{j+1}; column col of -[e] is row col of [e] (antisymmetric)
    for j in range(n - 1):
        for col in range(3):
            c = 3 * j + col
            ea, eb = e[j], e[j + 1]
            # row col of [e] (= column col of -[e])
            if col == 0:
                ga = (0.0, -ea[2], ea[1])
                gb = (0.0, -eb[2], eb[1])
            elif col == 1:
                ga = (ea[2], 0.0, -ea[0])
                gb = (eb[2], 0.0, -eb[0])
            else:
                ga = (-ea[1], ea[0], 0.0)
                gb = (-eb[1], eb[0], 0.0)
            vi, vj = 3 * (j + 1) + col, 3 * j + col
            wa, wb = off + 3 * j, off + 3 * (j + 1)
            # M is symmetric: read its rows (contiguous) instead of its columns; at N = 200
            # (M of 1200 x 1200, 11.5 MB) the column walk missed the cache on every entry
            for r in range(size):
                p[r, c] = (
                    mob[vi, r]
                    - mob[vj, r]
                    + ball * (mob[wa, r] * ga[0] + mob[wa + 1, r] * ga[1] + mob[wa + 2, r] * ga[2])
                    + socket
                    * (mob[wb, r] * gb[0] + mob[wb + 1, r] * gb[1] + mob[wb + 2, r] * gb[2])
                )
    a = np.empty((nm, nm))
    _apply_g(p, e, ball, socket, a)
    return p, a


@njit(cache=True)
def _apply_g(u, e, ball, socket, out):
    """``out = G u`` for a (6N, k) array ``u`` (row block ``j`` of the joint constraint)."""
    n = e.shape[0]
    off = 3 * n
    k = u.shape[1]
    for j in range(n - 1):
        ea, eb = e[j], e[j + 1]
        wa, wb = off + 3 * j, off + 3 * (j + 1)
        for c in range(k):
            for r in range(3):
                if r == 0:
                    ca = ea[1] * u[wa + 2, c] - ea[2] * u[wa + 1, c]
                    cb = eb[1] * u[wb + 2, c] - eb[2] * u[wb + 1, c]
                elif r == 1:
                    ca = ea[2] * u[wa, c] - ea[0] * u[wa + 2, c]
                    cb = eb[2] * u[wb, c] - eb[0] * u[wb + 2, c]
                else:
                    ca = ea[0] * u[wa + 1, c] - ea[1] * u[wa, c]
                    cb = eb[0] * u[wb + 1, c] - eb[1] * u[wb, c]
                out[3 * j + r, c] = (
                    u[3 * (j + 1) + r, c] - u[3 * j + r, c] + ball * ca + socket * cb
                )


@njit(cache=True)
def _terms(y, k):
    """Rod directions, quaternions, the dense mobility and ``u0 = (U, Omega) + M (F, T)``."""
    q, e, pos, free_v, free_w, mob_t, mob_r = bead_terms(y, k)
    n = e.shape[0]
    _, u = axes(q)
    torque = model_torques(q, e, u, k)
    force = np.zeros((n, 3))
    if k.use_pairs:
        pair_forces(pos, k.repulsion_strength, k.min_separation, force)
    mob = grand_mobility(pos)
    off = 3 * n
    f = np.empty(6 * n)
    u0 = np.empty(6 * n)
    for i in range(n):
        for c in range(3):
            f[3 * i + c] = force[i, c]
            f[off + 3 * i + c] = torque[i, c]
            u0[3 * i + c] = free_v[i, c]  # U + F/3: the self part is already in
            u0[off + 3 * i + c] = free_w[i, c]
    # add the pair part of M f: all of it less the self part (1/3 and 1), already in
    mf = mob @ f
    for r in range(3 * n):
        u0[r] += mf[r] - f[r] / 3.0
        u0[off + r] += mf[off + r] - f[off + r]
    return q, e, mob, u0


@njit(cache=True)
def velocities(y, k):
    """Bead velocities (N, 3), angular velocities (N, 3) and quaternions of a state."""
    q, e, mob, u0 = _terms(y, k)
    n = e.shape[0]
    u = u0.copy()
    if n > 1:
        p, a = _constraint_products(mob, e, k.ball_arm, k.socket_arm)
        rhs = np.empty((3 * (n - 1), 1))
        _apply_g(u0.reshape(-1, 1), e, k.ball_arm, k.socket_arm, rhs)
        x = np.linalg.solve(a, -rhs[:, 0])
        u += p @ x
    return u[: 3 * n].reshape(n, 3).copy(), u[3 * n :].reshape(n, 3).copy(), q


@njit(cache=True)
def rhs(y, k):
    """``dy/dt`` with hydrodynamic interactions: centre-of-mass velocity, quaternion rates."""
    v, w, q = velocities(y, k)
    n = v.shape[0]
    out = np.empty(y.shape[0])
    for c in range(3):
        s = 0.0
        for i in range(n):
            s += v[i, c]
        out[c] = s / n
    out[3:] = quat_rate(q, w)
    return out


@njit(cache=True)
def _configuration_terms(y, k):
    """Everything of a substep that depends on the state only (not on the step size).

    Returns the quaternions, ``u0``, ``P = M G^T``, the explicit joint forces ``x0``,
    ``Y = A^-1 P_r^T``, the explicit angular velocities ``w0`` (3N,) and the constrained
    rotational mobility ``C = M_rr - P_r Y`` (3N, 3N), and ``M`` itself.
    """
    q, e, mob, u0 = _terms(y, k)
    n = e.shape[0]
    off = 3 * n
    nr = 3 * n
    nm = 3 * (n - 1)
    if n == 1:
        empty = np.zeros((6, 0))
        return q, u0, empty, np.zeros(0), np.zeros((0, 3)), u0[3:].copy(), np.eye(3), mob
    ball, socket = k.ball_arm, k.socket_arm
    p, a = _constraint_products(mob, e, ball, socket)
    g0 = np.empty((nm, 1))
    _apply_g(u0.reshape(-1, 1), e, ball, socket, g0)
    # one LU of A for the explicit joint forces and for Y = A^-1 P_r^T
    rhs_cols = np.empty((nm, nr + 1))
    for r in range(nm):
        rhs_cols[r, 0] = -g0[r, 0]
        for c in range(nr):
            rhs_cols[r, c + 1] = p[off + c, r]
    sol = np.linalg.solve(a, rhs_cols)
    x0 = sol[:, 0].copy()
    yy = sol[:, 1:].copy()
    pr = np.ascontiguousarray(p[off:, :])
    w0 = u0[off:] + pr @ x0
    cmat = mob[off:, off:] - pr @ yy
    return q, u0, p, x0, yy, w0, cmat, mob


@njit(cache=True)
def _velocity_response(p, yy, mob):
    """``d V_cm / dT`` (3, 3N): the mean over beads of ``M_vr - P_v Y`` (``torque_response``'s
    first rows), averaged before the product so that it costs ``O(N^2)``."""
    nr = mob.shape[0] // 2
    n = nr // 3
    nm = yy.shape[0]
    pbar = np.zeros((3, nm))
    out = np.zeros((3, nr))
    for i in range(n):
        for c in range(3):
            r = 3 * i + c
            for jx in range(nm):
                pbar[c, jx] += p[r, jx] / n
            for col in range(nr):
                out[c, col] += mob[r, nr + col] / n
    if nm > 0:
        out -= pbar @ yy
    return out


@njit(cache=True)
def torque_response(y, k):
    """``d(V_cm, w)/dT`` (3 + 3N, 3N): the constrained response of the centre-of-mass
    velocity and the angular velocities to bead torques (the Rosenbrock W-matrix's balance
    part). ``w`` rows: ``C = M_rr - P_r Y``; ``V_cm``: the mean of ``M_vr - P_v Y``."""
    q, u0, p, x0, yy, w0, cmat, mob = _configuration_terms(y, k)
    nr = w0.shape[0]
    out = np.zeros((3 + nr, nr))
    out[3:, :] = cmat
    out[:3, :] = _velocity_response(p, yy, mob)
    return out


@njit(cache=True)
def dense_w_factor(y, k, stiffness, gh):
    """The factor of ``I - gh W`` for the RPY mobility, reduced to the rotations.

    With ``z = R x`` (``R``: quaternion increment to rotation vector) and ``R P = I``
    (``P``: angular velocity to quaternion rate, unit quaternions), ``(I - gh W) x = r``
    becomes ``(I - gh C K) z = R r`` in the 3N rotations, ``C`` the constrained rotational
    mobility and ``K`` the elastic stiffness, instead of the (3 + 4N) square system of
    ``w_matrix``. Returns the quaternions, ``(I - gh C K)^-1`` (LAPACK, once per step; each
    stage is then a product), ``d V_cm / dT`` (3, 3N) and ``K`` dense (``dense_w_solve``).
    """
    q, u0, p, x0, yy, w0, cmat, mob = _configuration_terms(y, k)
    nr = w0.shape[0]
    kd = _dense_stiffness(stiffness)
    b = -gh * (cmat @ kd)
    for r in range(nr):
        b[r, r] += 1.0
    return q, np.ascontiguousarray(np.linalg.inv(b)), _velocity_response(p, yy, mob), kd


@njit(cache=True)
def dense_w_solve(inverse, q, velocity_response, kd, gh, r):
    """``x`` with ``(I - gh W) x = r`` from ``dense_w_factor``: ``z = (I - gh C K)^-1 R r``,
    then ``x = r + (gh dV_cm/dT K z, P (z - R r))`` (``gh C K z = z - R r``)."""
    n = q.shape[0]
    z0 = rotation_increments(q, r).reshape(3 * n)
    z = inverse @ z0
    vcm = gh * (velocity_response @ (kd @ z))
    x = r.copy()
    for c in range(3):
        x[c] += vcm[c]
    x[3:] += quat_rate(q, (z - z0).reshape(n, 3))
    return x


@njit(cache=True)
def w_matrix(y, k, stiffness):
    """The Rosenbrock W-matrix ``dy/dt ~ W dy`` (size, size) with the RPY balance: the
    quaternion increment to a rotation vector, the elastic stiffness, ``torque_response``
    and the angular velocity to the quaternion rate (as ``FiberModel.w_matrix``)."""
    n = k.n_beads
    size = 3 + 4 * n
    q = normalized_quats(y, n)
    response = torque_response(y, k)
    rotated = _dense_stiffness(stiffness) @ _to_rotation(q)  # (3N, 4N)
    out = np.zeros((size, size))
    head = response[:3] @ rotated
    out[:3, 3:] = head
    wpart = np.ascontiguousarray(response[3:]) @ rotated  # (3N, 4N)
    for i in range(n):
        qw, qx, qy, qz = q[i, 0], q[i, 1], q[i, 2], q[i, 3]
        for c in range(4 * n):
            w0, w1, w2 = wpart[3 * i, c], wpart[3 * i + 1, c], wpart[3 * i + 2, c]
            # (1/2) (0, w) q = (1/2) (-w.qv, qw w + w x qv)
            out[3 + 4 * i, 3 + c] = -0.5 * (w0 * qx + w1 * qy + w2 * qz)
            out[4 + 4 * i, 3 + c] = 0.5 * (qw * w0 + w1 * qz - w2 * qy)
            out[5 + 4 * i, 3 + c] = 0.5 * (qw * w1 + w2 * qx - w0 * qz)
            out[6 + 4 * i, 3 + c] = 0.5 * (qw * w2 + w0 * qy - w1 * qx)
    return out


@njit(cache=True)
def _to_rotation(q):
    """(3N, 4N): rotation vector ``2 vec(dq conj(q))`` per quaternion increment."""
    n = q.shape[0]
    out = np.zeros((3 * n, 4 * n))
    for i in range(n):
        qw, qx, qy, qz = q[i, 0], q[i, 1], q[i, 2], q[i, 3]
        r, c = 3 * i, 4 * i
        out[r, c], out[r + 1, c], out[r + 2, c] = -2.0 * qx, -2.0 * qy, -2.0 * qz
        # 2 (qw I + [qv]_x)
        out[r, c + 1], out[r, c + 2], out[r, c + 3] = 2.0 * qw, -2.0 * qz, 2.0 * qy
        out[r + 1, c + 1], out[r + 1, c + 2], out[r + 1, c + 3] = 2.0 * qz, 2.0 * qw, -2.0 * qx
        out[r + 2, c + 1], out[r + 2, c + 2], out[r + 2, c + 3] = -2.0 * qy, 2.0 * qx, 2.0 * qw
    return out


@njit(cache=True)
def _dense_stiffness(stiffness):
    """The block-tridiagonal stiffness (N, 3, 3, 3) as a dense (3N, 3N) matrix."""
    n = stiffness.shape[0]
    kd = np.zeros((3 * n, 3 * n))
    for i in range(n):
        for d in range(3):
            jb = i + d - 1
            if jb < 0 or jb >= n:
                continue
            for r in range(3):
                for c in range(3):
                    kd[3 * i + r, 3 * jb + c] = stiffness[i, d, r, c]
    return kd


@njit(cache=True)
def _substep_velocities(terms, kd, h):
    """``V_cm`` (3,) and ``w`` (N, 3) of one substep ``h`` from ``_configuration_terms``."""
    q, u0, p, x0, yy, w0, cmat, mob = terms
    nr = w0.shape[0]
    n = nr // 3
    off = nr
    nm = x0.shape[0]
    if h == 0.0:
        wv = w0.copy()
        x = x0.copy()
        kw = np.zeros(nr)
    else:
        bmat = -h * (cmat @ kd)  # B = I - h C K
        for r in range(nr):
            bmat[r, r] += 1.0
        wv = np.linalg.solve(bmat, w0)
        kw = kd @ wv
        x = x0 - h * (yy @ kw) if nm > 0 else x0.copy()
    # v = u0_v + P_v X + h M_vr K w; only the mean is needed
    vcm = np.zeros(3)
    hkw = h * kw
    for i in range(n):
        for c in range(3):
            r = 3 * i + c
            s = u0[r]
            for jx in range(nm):
                s += p[r, jx] * x[jx]
            for cc in range(nr):
                s += mob[r, off + cc] * hkw[cc]
            vcm[c] += s
    return vcm / n, wv.reshape(n, 3).copy()


@njit(cache=True)
def implicit_velocities(y, k, stiffness, h):
    """``V_cm`` (3,), ``w`` (N, 3) and quaternions with the elastic torque at the step's end.

    ``stiffness`` is ``_stiff.elastic_stiffness`` (N, 3, 3, 3), block ``[i, d]`` the
    derivative of bead ``i``'s torque by bead ``i + d - 1``'s rotation. ``h = 0`` gives
    ``velocities``.
    """
    terms = _configuration_terms(y, k)
    vcm, w = _substep_velocities(terms, _dense_stiffness(stiffness), h)
    return vcm, w, terms[0]


@njit(cache=True)
def implicit_euler_substeps(y, k, stiffness, h, substeps):
    """``substeps`` linearly implicit Euler steps of size ``h / substeps`` (as ``_stiff``)."""
    dt = h / substeps
    kd = _dense_stiffness(stiffness)
    cur = y.copy()
    for _ in range(substeps):
        terms = _configuration_terms(cur, k)
        vcm, w = _substep_velocities(terms, kd, dt)
        cur = advance(cur, terms[0], vcm, w, dt)
    return cur


@njit(cache=True)
def implicit_euler_column(y, k, stiffness, h, order):
    """Rows ``j = 0 .. order-1``: ``implicit_euler_substeps`` with ``j + 1`` substeps.

    The first substep of every row starts from ``y``: its state-dependent terms (the dense
    mobility and the constrained rotational mobility) are computed once for all rows.
    """
    out = np.empty((order, y.shape[0]))
    kd = _dense_stiffness(stiffness)
    first = _configuration_terms(y, k)
    for j in range(order):
        dt = h / (j + 1)
        vcm, w = _substep_velocities(first, kd, dt)
        cur = advance(y, first[0], vcm, w, dt)
        for _ in range(j):
            terms = _configuration_terms(cur, k)
            vcm, w = _substep_velocities(terms, kd, dt)
            cur = advance(cur, terms[0], vcm, w, dt)
        out[j] = cur
    return out


__all__ = [
    "grand_mobility",
    "velocities",
    "rhs",
    "implicit_velocities",
    "implicit_euler_column",
    "torque_response",
    "dense_w_factor",
    "dense_w_solve",
    "w_matrix",
]

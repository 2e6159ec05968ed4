"""The O(N) constraint solve against an independent dense solve, and force balance
(the compiled right-hand side against the oracle over every switch: test_parity.py)."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import model_params, random_state
from oracle import OracleModel
from oracle.mobility import dense_generalised_solve

from fibersim.model import _stiff
from fibersim.model.fiber import FiberModel


def _terms(params, y):
    """The balance's terms from the numpy oracle (independent of the compiled model)."""
    return OracleModel(params).terms(y)


@pytest.mark.parametrize("beads", [2, 3, 15, 60])
@pytest.mark.parametrize("wall", [False, True])
def test_banded_solve_matches_dense_generalised_solve(beads, wall, rng):
    params = model_params(beads=beads, kb=50.0, flow="parabolic", wall=wall, height=200.0)
    model = FiberModel(params)
    y = random_state(params.fiber, rng, r_cm=(0.0, -100.0 + 0.6 * beads + 2, 0.0))
    conf, res_t, res_r, flow_v, flow_w, force, torque = _terms(params, y)
    v_cm, w, v = model.velocities(y)
    v_cm_ref, w_ref = dense_generalised_solve(
        conf.axes, flow_v, flow_w, force, torque, res_t, res_r, model.ball_arm, model.socket_arm
    )
    scale = np.abs(w_ref).max() + 1.0
    assert np.abs(w - w_ref).max() < 1e-11 * scale
    assert np.abs(v_cm - v_cm_ref).max() < 1e-11 * scale


def test_net_force_and_torque_vanish(rng):
    """Inertialess: hydrodynamic + interparticle forces and torques sum to zero."""
    params = model_params(beads=20, kb=100.0, flow="shear", wall=True, height=60.0)
    model = FiberModel(params)
    y = random_state(params.fiber, rng, spread=0.6, r_cm=(0.0, -30 + 14.0, 0.0))
    conf, res_t, res_r, flow_v, flow_w, force, torque = _terms(params, y)
    _, w, v = model.velocities(y)
    f_h = res_t * (flow_v - v)
    t_h = res_r * (flow_w - w)
    total_force = (f_h + force).sum(axis=0)
    r = conf.positions - conf.r_cm
    total_torque = (np.cross(r, f_h + force) + t_h + torque).sum(axis=0)
    scale = np.abs(f_h).max() + np.abs(torque).max()
    assert np.abs(total_force).max() < 1e-12 * scale
    assert np.abs(total_torque).max() < 1e-11 * scale
    # the elastic torques are internal: they sum to zero on their own
    assert np.abs(torque.sum(axis=0)).max() < 1e-12 * np.abs(torque).max()


def test_joints_hold_under_the_solved_velocities(rng):
    """The solved bead velocities satisfy every joint's velocity constraint."""
    params = model_params(beads=12, kb=30.0)
    model = FiberModel(params)
    y = random_state(params.fiber, rng)
    conf = model.configuration(y)
    _, w, v = model.velocities(y)
    e, b, c = conf.axes, model.ball_arm, model.socket_arm
    mismatch = v[1:] - v[:-1] + b * np.cross(e[:-1], w[:-1]) + c * np.cross(e[1:], w[1:])
    assert np.abs(mismatch).max() < 1e-12 * (np.abs(v).max() + np.abs(w).max())


def test_implicit_velocities_reduce_to_explicit_at_zero_step(rng):
    params = model_params(beads=10, kb=500.0, flow="shear", wall=True, height=40.0)
    model = FiberModel(params)
    y = random_state(params.fiber, rng, r_cm=(0.0, -20 + 8.0, 0.0))
    v_cm, w = model.implicit_velocities(y, model.elastic_stiffness(y), 0.0)
    v_ref, w_ref, _ = model.velocities(y)
    assert np.abs(w - w_ref).max() < 1e-11 * np.abs(w_ref).max()
    assert np.abs(v_cm - v_ref).max() < 1e-11 * (np.abs(v_ref).max() + 1)


def _rotate_quaternion(q: np.ndarray, rv: np.ndarray) -> np.ndarray:
    """``exp(rv / 2) * q`` in numpy: ``q`` turned by the world-frame rotation vector ``rv``."""
    ang = np.linalg.norm(rv)
    p = np.concatenate([[np.cos(0.5 * ang)], rv * (np.sin(0.5 * ang) / ang)])
    pw, pv = p[0], p[1:]
    qw, qv = q[0], q[1:]
    return np.concatenate([[pw * qw - pv @ qv], pw * qv + qw * pv + np.cross(pv, qv)])


def _central_difference_stiffness(model, y, delta=1e-5):
    """``dT_i/d alpha_j`` column by column by central differences of the numpy oracle's
    torques (independent of the compiled laws; no colouring; truncation error ~delta^2 ~
    1e-10 relative, round-off ~1e-11)."""
    n = model.params.fiber.beads
    oracle = OracleModel(model.params)
    out = np.zeros((n, 3, 3, 3))
    for j in range(n):
        for ax in range(3):
            cols = []
            for sign in (1, -1):
                rv = np.zeros(3)
                rv[ax] = sign * delta
                yq = y.copy()
                q = yq[3 + 4 * j : 7 + 4 * j]
                yq[3 + 4 * j : 7 + 4 * j] = _rotate_quaternion(q / np.linalg.norm(q), rv)
                cols.append(oracle.elastic_torques(oracle.configuration(yq)))
            dcol = (cols[0] - cols[1]) / (2 * delta)
            for i in range(n):
                d = j - i + 1
                if 0 <= d <= 2:
                    out[i, d, :, ax] = dcol[i]
                else:  # beads more than one apart share no joint
                    assert np.abs(dcol[i]).max() == 0.0
    return out


@pytest.mark.parametrize("twist", ["projection", "swing-twist"])
@pytest.mark.parametrize(
    "shape",
    [
        {"spread": 0.4},
        {"spread": 0.0},  # straight: the bending law's theta -> 0 limit
        {"spread": 1e-4},  # nearly straight: the series branch of the bending slope
        {"spread": 0.4, "intrinsic_curvature": 0.3, "curvature_azimuth": 0.7},
        {"spread": 0.4, "bend_eq": 0.2, "twist_eq": 0.1},
        {"spread": 0.4, "intrinsic_curvature": 0.3, "bend_eq": 0.2, "twist_eq": -0.1},
    ],
    ids=["bent", "straight", "nearly-straight", "curved", "rest-angles", "curved-rest"],
)
def test_analytic_elastic_stiffness_matches_finite_differences(twist, shape, rng):
    """The analytic Jacobian (bending, both twists, intrinsic curvature, rest angles) equals
    central differences of the full torques to 1e-7 of its largest entry (the differences
    themselves are good to ~1e-10), and the colour-trick forward differences it replaced
    to their own ~1e-7 * (stiffness / delta) error."""
    shape = dict(shape)
    spread = shape.pop("spread")
    params = model_params(beads=7, kb=40.0, twist_definition=twist, **shape)
    model = FiberModel(params)
    y = random_state(params.fiber, rng, spread=spread)
    analytic = model.elastic_stiffness(y)
    reference = _central_difference_stiffness(model, y)
    scale = np.abs(reference).max()
    assert scale > 1.0  # k_b* = 40: a real stiffness, not an empty matrix
    assert np.abs(analytic - reference).max() < 1e-7 * scale
    forward = _stiff.finite_difference_stiffness(np.ascontiguousarray(y), model._kargs)
    assert np.abs(forward - reference).max() < 1e-4 * scale

"""Jeffery's analytic results against independent numerical evaluations."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from fibersim.model import jeffery


@pytest.mark.parametrize("r", [1.5, 4.0, 12.7, 30.0])
def test_period_inverse(r):
    assert math.isclose(jeffery.aspect_ratio_from_period(jeffery.period(r)), r, rel_tol=1e-12)
    assert math.isnan(jeffery.aspect_ratio_from_period(3.0))


@pytest.mark.parametrize("r,c", [(3.0, 0.1), (12.7, 0.5), (12.7, 2.0), (20.0, 0.05)])
def test_spin_count_against_quadrature(r, c):
    period = jeffery.period(r)

    def cos_theta(t):
        phi = jeffery.phi_of_time(t, r)
        return math.cos(float(jeffery.theta_of_phi(phi, r, c)))

    spins = quad(cos_theta, 0, period, limit=400)[0] / 2 / (2 * math.pi)
    assert math.isclose(jeffery.spin_count(r, c), spins, rel_tol=1e-8)


def test_orbit_is_invariant_along_the_motion():
    """``C`` computed from any point of a Jeffery orbit is the orbit's constant."""
    r, c = 8.0, 0.7
    t = np.linspace(0, jeffery.period(r), 50)
    p = jeffery.orientation(t, r, c)
    theta = np.arccos(p[:, 2])
    phi = np.arctan2(p[:, 0], p[:, 1])
    cs = [jeffery.orbit_constant(a, b, r) for a, b in zip(theta, phi)]
    assert np.allclose(cs, c, rtol=1e-10)


def test_phi_is_continuous_and_advances_one_turn_per_period():
    r = 5.0
    t = np.linspace(0, jeffery.period(r), 2001)
    phi = jeffery.phi_of_time(t, r)
    assert np.all(np.diff(phi) > 0)
    assert math.isclose(phi[-1] - phi[0], 2 * math.pi, rel_tol=1e-12)


def test_rock_angles():
    assert math.isclose(math.tan(jeffery.rock_angle_xz(10.0, 0.3)), 3.0, rel_tol=1e-12)
    assert math.isclose(math.tan(jeffery.rock_angle_yz(0.3)), 0.3, rel_tol=1e-12)
    assert jeffery.rock_angle_xz(10.0, math.inf) == math.pi / 2


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf")])
def test_bad_aspect_ratio(bad):
    with pytest.raises(ValueError, match="aspect_ratio"):
        jeffery.period(bad)

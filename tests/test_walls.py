"""Wall resistance functions and the shifted wall repulsion."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import model_params

from fibersim.model import walls
from fibersim.simulate import RunConfig, run

FUNCTIONS = [(walls.f_t_par, walls.CROSSOVER_T_PAR), (walls.f_t_perp, walls.CROSSOVER_T_PERP),
             (walls.f_r_par, walls.CROSSOVER_R_PAR)]


@pytest.mark.parametrize("func,crossover", FUNCTIONS)
def test_continuous_at_crossover(func, crossover):
    below, above = func(crossover * (1 - 1e-9)), func(crossover * (1 + 1e-9))
    # the tabulated crossovers have 6 digits: the jump is below 1e-4 relative
    assert abs(below - above) < 1e-4 * above


@pytest.mark.parametrize("func", [walls.f_t_par, walls.f_t_perp, walls.f_r_par, walls.f_r_perp])
def test_far_field_limit_is_free_space(func):
    assert abs(func(1e6) - 1.0) < 1e-5
    values = func(np.logspace(-3, 3, 200))
    assert np.all(values > 1.0 - 1e-12)


@pytest.mark.parametrize("func", [walls.f_t_par, walls.f_t_perp, walls.f_r_par])
def test_diverges_at_contact(func):
    assert func(1e-8) > func(1e-4) > func(1e-2) > 1.0


def test_normal_resistance_dominates_parallel_near_wall():
    eps = np.array([0.01, 0.1, 0.5])
    assert np.all(walls.f_t_perp(eps) > walls.f_t_par(eps))


def test_shift_lengthens_range():
    y = np.array([-10.0 + 0.5 + 0.3])  # 0.3 above the wall of H = 20
    plain = walls.repulsion(y, 20.0, 1.0, 0.0)[0, 1]
    shifted = walls.repulsion(y, 20.0, 1.0, 0.05)[0, 1]
    assert math.isclose(plain, math.exp(-3.0), rel_tol=1e-12)
    assert math.isclose(shifted / plain, math.exp(0.5), rel_tol=1e-12)


def _lift(shift: float, hydro: bool) -> float:
    params = model_params(beads=6, kb=500.0, flow="none", wall=True, hydro=hydro, shift=shift,
                          height=20.0)
    cfg = RunConfig(model=params, wall_distance=0.8, time=2.0, method="seulex3", rtol=1e-6)
    result = run(cfg)
    assert result.status == "ok", result.message
    return float(result.positions[-1, :, 1].mean() - result.positions[0, :, 1].mean())


def test_fiber_near_wall_is_pushed_away_and_shift_pushes_further():
    lift_plain = _lift(0.0, hydro=False)
    lift_shift = _lift(0.2, hydro=False)
    assert lift_plain > 0.01
    assert lift_shift > lift_plain
    # wall hydrodynamics resist the normal motion: less lift in the same time
    assert 0 < _lift(0.0, hydro=True) < lift_plain

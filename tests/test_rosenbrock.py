"""The Rosenbrock-W method ros34pw2: its tableau, the W-method property the fiber relies on,
compiled against numpy, the stiff period at large steps and the dense output."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import model_params, smooth_case

from fibersim.integrators import make_integrator
from fibersim.integrators.rosenbrock import ROS34PW2, RosenbrockTableau
from fibersim.model import initial
from fibersim.model.fiber import FiberModel
from fibersim.simulate import RunConfig, run


def _standard_amplification(z: complex, embedded: bool = False) -> complex:
    """``R(z)`` of ROS34PW2 on ``y' = lambda y`` from its *published* standard form
    ``(1 - gamma z) k_i = z (1 + sum a_ij k_j) + z sum g_ij k_j`` (h = 1, y0 = 1)."""
    gamma = 4.3586652150845900e-01
    alpha = np.array(
        [
            [0, 0, 0, 0],
            [8.7173304301691801e-01, 0, 0, 0],
            [8.4457060015369423e-01, -1.1299064236484185e-01, 0, 0],
            [0, 0, 1, 0],
        ]
    )
    g = np.array(
        [
            [0, 0, 0, 0],
            [-8.7173304301691801e-01, 0, 0, 0],
            [-9.0338057013044082e-01, 5.4180672388095326e-02, 0, 0],
            [2.4212380706095346e-01, -1.2232505839045147, 5.4526025533510214e-01, 0],
        ]
    )
    b = (
        np.array([3.7810903145819369e-01, -9.6042292212423178e-02, 0.5, 2.1793326075422950e-01])
        if embedded
        else np.array([2.4212380706095346e-01, -1.2232505839045147, 1.5452602553351020, gamma])
    )
    k = np.zeros(4, dtype=complex)
    for i in range(4):
        k[i] = (z * (1 + alpha[i, :i] @ k[:i]) + z * (g[i, :i] @ k[:i])) / (1 - gamma * z)
    return 1 + b @ k


def _transformed_amplification(tab: RosenbrockTableau, z: complex) -> tuple[complex, complex]:
    """``R(z)`` and the error amplification of the transformed arrays the code uses."""
    u = np.zeros(len(tab.weights), dtype=complex)
    for i in range(len(u)):
        rhs = z * (1 + tab.stage_a[i, :i] @ u[:i]) + tab.stage_c[i, :i] @ u[:i]
        u[i] = rhs / (1 / tab.gamma - z)
    return 1 + tab.weights @ u, tab.error_weights @ u


@pytest.mark.parametrize("z", [-0.3, 0.2 + 0.5j, -4.0, -50.0 + 3j])
def test_transformed_tableau_is_the_published_method(z):
    r, err = _transformed_amplification(ROS34PW2, z)
    assert r == pytest.approx(_standard_amplification(z), rel=1e-12, abs=1e-14)
    assert err == pytest.approx(
        _standard_amplification(z) - _standard_amplification(z, True), rel=1e-10, abs=1e-13
    )


def test_order_and_l_stability_on_the_linear_test_equation():
    # R(z) - e^z = O(z^4) (order 3), the embedded method's O(z^3) (order 2)
    small = np.array([1e-2, 5e-3])
    for embedded, order in ((False, 3), (True, 2)):
        defects = [abs(_standard_amplification(z, embedded) - np.exp(z)) for z in small]
        slope = math.log(defects[0] / defects[1]) / math.log(small[0] / small[1])
        assert slope == pytest.approx(order + 1, abs=0.1)
    # L-stable: |R| <= 1 on the imaginary axis and R(z) -> 0 for z -> -inf
    assert max(abs(_standard_amplification(1j * y)) for y in np.logspace(-2, 4, 60)) <= 1 + 1e-12
    assert abs(_standard_amplification(-1e8)) < 1e-6


def _fixed_steps(model, y0, steps, stiffness_scale):
    tab, y, h = ROS34PW2, y0.copy(), 1.0 / steps
    for _ in range(steps):
        stiff = stiffness_scale * model.elastic_stiffness(y)
        y = model.project(
            model.rosenbrock_stages(
                y, stiff, h, tab.gamma, tab.stage_a, tab.stage_c, tab.weights, tab.error_weights
            )[0]
        )
    return y


def test_w_method_keeps_its_order_with_a_wrong_jacobian():
    """The fiber's W-matrix is only the elastic part of the Jacobian; a W-method keeps its
    order 3 for any W, so halving the elastic stiffness in W must not change the slope."""
    model, y0 = smooth_case()
    reference = _fixed_steps(model, y0, 2048, 1.0)
    for scale in (1.0, 0.5):
        steps = [16, 32, 64]
        errors = [np.abs(_fixed_steps(model, y0, n, scale) - reference).max() for n in steps]
        slope = -np.polyfit(np.log(steps), np.log(errors), 1)[0]
        assert 2.7 < slope < 3.4, (scale, errors, slope)


def test_stiff_fiber_keeps_its_period_at_large_steps():
    """k_b* = 2500: steps hundreds of times Euler's stability limit, period within 1e-4."""
    from fibersim.integrators.stability import stable_step_estimate

    params = model_params(beads=15, kb=2500.0)
    y0 = initial.straight_on_orbit(params.fiber, math.inf)
    euler_limit = stable_step_estimate(FiberModel(params), y0, 2.0)
    result = run(RunConfig(model=params, periods=2.2, method="ros34pw2", rtol=3e-4, atol=3e-6))
    assert result.status == "ok"
    mean_step = result.time_end / result.counters["steps"]
    assert mean_step > 300 * euler_limit, (mean_step, euler_limit)
    rigid = 2 * math.pi * (lambda r: r + 1 / r)(initial.rigid_equivalent_aspect_ratio(params.fiber))
    assert abs(result.orbit.periods[1:].mean() - rigid) / rigid < 1e-4


@pytest.mark.slow
def test_dense_output_frames_are_on_time_and_accurate():
    """Frames are interpolated (the steps are not cut at them) yet match a tight run."""
    params = model_params(beads=15, kb=30.0)
    cfg = dict(model=params, orbit_constant=0.5, time=30.0)
    loose = run(RunConfig(method="ros34pw2", rtol=1e-6, atol=1e-8, save_every=0.25, **cfg))
    sparse = run(RunConfig(method="ros34pw2", rtol=1e-6, atol=1e-8, save_every=10.0, **cfg))
    tight = run(RunConfig(method="seulex3", rtol=1e-10, atol=1e-12, save_every=0.25, **cfg))
    assert np.allclose(loose.times, np.arange(121) * 0.25, rtol=0, atol=1e-12)
    assert np.array_equal(loose.times, tight.times)
    # 121 frames or 4: the same steps, the frames did not shorten any
    assert loose.counters == sparse.counters
    assert np.array_equal(loose.positions[-1], sparse.positions[-1])
    # interpolated frames as accurate as the steps (rtol 1e-6 over 30 time units)
    assert np.abs(loose.directors - tight.directors).max() < 1e-4
    assert np.abs(loose.positions - tight.positions).max() < 1e-3


def test_interpolation_reproduces_the_step_ends():
    model, y0 = smooth_case()
    integ = make_integrator("ros34pw2", model, rtol=1e-6, atol=1e-8)
    t1, y1 = integ.step(0.0, y0, 1.0)
    assert np.allclose(integ.interpolate(0.0), model.project(y0), atol=1e-15)
    assert np.allclose(integ.interpolate(t1), y1, atol=1e-15)
    with pytest.raises(ValueError, match="outside the last step"):
        integ.interpolate(2.0 * t1 + 1.0)


@pytest.mark.parametrize("hydrodynamics", ["free-draining", "rpy"])
def test_compiled_step_loop_takes_the_python_loops_steps(hydrodynamics):
    """The compiled adaptive step (trials, norm, turn limit, controller in numba) against
    ``AdaptiveIntegrator.step`` in Python: the same step sizes, states and counters, for
    both mobilities (the RPY stages run in the same compiled loop)."""
    from dataclasses import replace

    params = replace(model_params(beads=12, kb=300.0), hydrodynamics=hydrodynamics)
    model = FiberModel(params)
    y0 = initial.arc(params.fiber, 0.2, 0.05, direction=(0.7, 0.7, 0.1))
    assert model.compiled_rosenbrock
    runs = []
    for compiled in (True, False):
        integ = make_integrator("ros34pw2", model, rtol=1e-5, atol=1e-7)
        integ.use_compiled_step = compiled
        t, y, times, states = 0.0, y0, [], []
        while t < 15.0:
            t, y = integ.step(t, y, 15.0)
            times.append(t)
            states.append(y)
        runs.append((times, np.array(states), integ.stats.as_dict()))
    (t_c, y_c, s_c), (t_p, y_p, s_p) = runs
    assert len(t_c) > 50 and s_c["nrejected"] > 0  # the case exercises rejections too
    assert t_c == t_p
    assert s_c == s_p
    assert np.allclose(y_c, y_p, rtol=0, atol=1e-13)


def test_a_hard_wall_keeps_the_python_loop_with_its_gap_control():
    """Near a hard wall (rough, the default, or lubricated) the step must control the gaps
    (``GapSystem``), which only the Python loop does; a soft smooth wall has no gaps."""
    from fibersim.params import ModelParams, WallParams

    fiber = model_params(beads=9, kb=300.0).fiber
    for wall, compiled in (
        (WallParams(enabled=True), False),
        (WallParams(enabled=True, hydrodynamics=True), False),
        (WallParams(enabled=True, roughness=0.0, hydrodynamics=False), True),
        (WallParams(enabled=False), True),
    ):
        model = FiberModel(ModelParams(fiber=fiber, wall=wall))
        assert model.compiled_rosenbrock is compiled, wall
        assert (model.wall_gaps(initial.straight_on_orbit(fiber, 1.0)).size == 0) is compiled


def test_interpolation_takes_a_frame_time_a_rounding_before_the_step():
    """Late in a long run a frame time can sit a relative 1e-12 before the step's start
    (the runner's tolerance); with a short step that is far outside [0, 1] in units of the
    step, yet it is the start, not an error."""
    model, y0 = smooth_case()
    integ = make_integrator("ros34pw2", model, rtol=1e-6, atol=1e-8)
    t0 = 1000.0
    t1, _ = integ.step(t0, y0, t0 + 1e-4)
    y_early = integ.interpolate(t0 * (1 - 1e-12))
    assert np.allclose(y_early, model.project(y0), atol=1e-15)
    with pytest.raises(ValueError, match="outside the last step"):
        integ.interpolate(t0 - 1.0)


def _run_both(cfg, monkeypatch):
    """``run(cfg)`` with the batched compiled steps and with one step per call."""
    from fibersim.integrators.rosenbrock import RosenbrockW

    batched = run(cfg)
    with monkeypatch.context() as m:
        m.setattr(RosenbrockW, "can_advance", property(lambda self: False))
        single = run(cfg)
    return batched, single


@pytest.mark.parametrize(
    "kb, c0, hydrodynamics, flow, save_every",
    [
        (2500.0, math.inf, "free-draining", "shear", None),  # frames more often than steps
        (20.0, 0.5, "free-draining", "parabolic", None),  # the strain from the local rate
        (50.0, 0.1, "rpy", "shear", None),
        (2500.0, math.inf, "free-draining", "shear", 7.3),  # several steps per frame
    ],
)
def test_batched_steps_give_the_one_by_one_run_exactly(
    kb, c0, hydrodynamics, flow, save_every, monkeypatch
):
    """``Stepper.advance`` (many compiled steps and their frames per call) against one step
    and one interpolation per call: the same frames, step counts, crossings and counters,
    bit for bit (the batch is a speed-up, not a different method)."""
    from dataclasses import replace

    from fibersim.params import FlowParams

    params = replace(
        model_params(beads=12, kb=kb), hydrodynamics=hydrodynamics, flow=FlowParams(kind=flow)
    )
    cfg = RunConfig(model=params, orbit_constant=c0, periods=2.5, save_every=save_every)
    batched, single = _run_both(cfg, monkeypatch)
    assert batched.status == single.status == "ok"
    assert batched.counters == single.counters and batched.counters["steps"] > 100
    for name in ("times", "positions", "quaternions", "steps"):
        assert np.array_equal(getattr(batched, name), getattr(single, name)), name
    assert len(batched.orbit.periods) >= 2
    assert np.array_equal(batched.orbit.periods, single.orbit.periods)
    assert batched.strain_end == single.strain_end


def test_a_batch_that_fails_keeps_its_frames_and_says_why(monkeypatch):
    """A step that fails inside a batch (here at the first flip: every trial down to a coarse
    dt_min turns a bead beyond a small turn limit) ends the run as ``failed`` with the frames
    of the steps before it, as one step per call does, and the same message."""
    import fibersim.integrators.rosenbrock as ros
    import fibersim.simulate.stepper as stepper_module

    cfg = RunConfig(model=model_params(beads=12, kb=2500.0), orbit_constant=math.inf, periods=1)
    ok = run(cfg)

    def coarse(*args, **kwargs):  # no step below 0.005: the flip turns a bead too far
        return make_integrator(*args, dt_min=0.005, **kwargs)

    monkeypatch.setattr(ros, "MAX_TURN_PER_STEP", 0.002)
    monkeypatch.setattr(stepper_module, "make_integrator", coarse)
    batched, single = _run_both(cfg, monkeypatch)
    assert batched.status == single.status == "failed", (batched.message, ok.status)
    assert batched.message == single.message and "turn" in batched.message
    assert 1 < len(batched.times) == len(single.times) < len(ok.times)
    assert np.array_equal(batched.positions, single.positions)

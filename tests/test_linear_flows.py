"""General linear flows ``U = shear_rate G . r``: planar and uniaxial extension, ``linear``.

Checks against what is known independently of the model:

* a stiff chain aligns with the stretching axis at Jeffery's rate, with the Jeffery
  parameter of the chain's closed-form equivalent aspect ratio,
  ``lambda = (r^2 - 1)/(r^2 + 1)``, ``r^2 = 1 + l^2 (N^2 - 1)/2``
  (``initial.rigid_equivalent_aspect_ratio``): for the rigid free-draining chain the
  torque balance gives ``p_dot = W p + lambda (E p - (p.E p) p)`` exactly in *any* linear
  flow (docs/MODEL.md, "Flows"), so the only error is the chain's flexibility
  (O(rate/k_b*)) and the integrator's tolerance;
* in a pure rotation the whole fiber, bent or not, turns rigidly at half the vorticity;
* simple shear given as a gradient reproduces ``--flow shear``, with the centre of mass
  offset by the ``gammadot H/2`` that the shear's reference point (the wall) adds;
* compiled and numpy right-hand sides agree to round-off; bad input names the parameter.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fibersim.cli.main import main
from fibersim.model import initial
from fibersim.model.flows import angular_velocity, velocity, vorticity_vector
from fibersim.params import FiberParams, FlowParams, ModelParams, WallParams
from fibersim.science.orbits import end_to_end
from fibersim.simulate import RunConfig, run

TIGHT = {"rtol": 1e-9, "atol": 1e-11}


def _run(
    fiber: FiberParams,
    flow: FlowParams,
    direction=None,
    time: float = 3.0,
    save_every: float = 0.1,
    **kw,
):
    theta, phi = direction if direction is not None else (0.5 * math.pi, 0.5 * math.pi)
    cfg = RunConfig(
        model=ModelParams(fiber=fiber, flow=flow),
        initial="angles",
        theta0=theta,
        phi0=phi,
        time=time,
        save_every=save_every,
        **{**TIGHT, **kw},
    )
    res = run(cfg)
    assert res.status == "ok", res.message
    return res


def _jeffery_lambda(fiber: FiberParams) -> float:
    r = initial.rigid_equivalent_aspect_ratio(fiber)
    return (r * r - 1.0) / (r * r + 1.0)


def _angle_from_x(p: np.ndarray) -> np.ndarray:
    return np.arctan2(np.hypot(p[:, 1], p[:, 2]), p[:, 0])


# --- parameters ----------------------------------------------------------------------------


def test_extension_kinds_fill_their_gradient_and_the_rate_scales_it():
    planar = FlowParams(kind="planar-extension", shear_rate=2.0)
    assert np.array_equal(planar.velocity_gradient, np.diag([1.0, -1.0, 0.0]))
    assert np.array_equal(planar.gradient, np.diag([2.0, -2.0, 0.0]))
    uni = FlowParams(kind="uniaxial-extension")
    assert np.array_equal(uni.gradient, np.diag([1.0, -0.5, -0.5]))
    assert not planar.velocity_gradient.flags.writeable
    # row-major: G12 = dU_x/dy, so the flat 9 numbers of simple shear give U = (y, 0, 0)
    shear = FlowParams(kind="linear", velocity_gradient=[0, 1, 0, 0, 0, 0, 0, 0, 0])
    pts = np.array([[0.3, 2.0, -1.0]])
    assert np.allclose(velocity(shear, pts), [[2.0, 0.0, 0.0]])
    assert np.allclose(angular_velocity(shear, pts), [[0.0, 0.0, -0.5]])  # as --flow shear
    assert np.allclose(angular_velocity(FlowParams(), pts), [[0.0, 0.0, -0.5]])
    # a round trip through to_dict (H5MD, sweeps) gives the same flow
    for flow in (planar, uni, shear, FlowParams()):
        back = FlowParams(**flow.to_dict())
        assert back.kind == flow.kind and np.array_equal(back.gradient, flow.gradient)
    assert FlowParams().to_dict()["velocity_gradient"] is None


@pytest.mark.parametrize(
    "kw, words",
    [
        ({"kind": "linear"}, ["linear", "velocity_gradient", "9 numbers"]),
        (
            {"kind": "linear", "velocity_gradient": [1, 0, 0, 0, 1, 0, 0, 0, 0.5]},
            ["velocity_gradient", "traceless", "trace 2.5", "[1.0, 0.0, 0.0, 0.0, 1.0"],
        ),
        ({"kind": "linear", "velocity_gradient": [1, 2, 3]}, ["velocity_gradient", "shape (3,)"]),
        (
            {"kind": "linear", "velocity_gradient": [[0, 1], [0, 0]]},
            ["velocity_gradient", "shape (2, 2)"],
        ),
        (
            {"kind": "linear", "velocity_gradient": [0, math.nan, 0, 0, 0, 0, 0, 0, 0]},
            ["velocity_gradient", "finite"],
        ),
        (
            {"kind": "shear", "velocity_gradient": np.zeros((3, 3))},
            ["velocity_gradient", "only for flow 'linear'", "'shear'"],
        ),
        (
            {"kind": "planar-extension", "velocity_gradient": np.diag([1.0, 0.0, -1.0])},
            ["velocity_gradient", "fixed by flow 'planar-extension'"],
        ),
        ({"kind": "stretch"}, ["flow must be one of", "planar-extension", "linear"]),
    ],
)
def test_bad_gradients_name_the_parameter(kw, words):
    with pytest.raises(ValueError) as err:
        FlowParams(**kw)
    for w in words:
        assert w in str(err.value), str(err.value)


def test_wall_and_periods_are_refused_with_a_linear_flow():
    with pytest.raises(ValueError, match="wall must be off with flow 'planar-extension'"):
        ModelParams(
            flow=FlowParams(kind="planar-extension", channel_height=50.0),
            wall=WallParams(enabled=True),
        )
    with pytest.raises(ValueError, match="periods is for shear and parabolic"):
        RunConfig(model=ModelParams(flow=FlowParams(kind="uniaxial-extension")), periods=1.0)


def test_cli_bad_gradients_exit_2(capsys):
    base = ["simulate", "--beads", "3", "--time", "0.1"]
    cases = [
        (["--flow", "linear"], "needs a velocity_gradient"),
        (["--flow", "linear", "--velocity-gradient", "1,0,0,0,0,0,0,0,0"], "trace 1"),
        (["--flow", "linear", "--velocity-gradient", "0,1,0"], "needs 9 comma-separated"),
        (["--flow", "linear", "--velocity-gradient", "0,1,0,0,x,0,0,0,0"], "not a number"),
        (["--flow", "shear", "--velocity-gradient", "0,1,0,0,0,0,0,0,0"], "only for flow 'linear'"),
        (["--flow", "planar-extension", "--wall"], "wall must be off"),
    ]
    for extra, words in cases:
        try:
            code = main(base + extra)
        except SystemExit as exc:  # argparse's own errors (the option's type) exit 2 too
            code = exc.code
        assert code == 2, extra
        assert words in capsys.readouterr().err, extra
    assert main(["simulate", "--flow", "planar-extension"]) == 2  # default duration: periods
    assert "give --time" in capsys.readouterr().err


def test_cli_extension_summary_has_no_period_and_says_no_rotation(capsys):
    code = main(
        [
            "simulate",
            "--flow",
            "planar-extension",
            "--beads",
            "5",
            "--time",
            "2",
            "--initial",
            "angles",
            "--theta0",
            "90",
            "--phi0",
            "30",
            "--json",
        ]
    )
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    assert data["status"] == "ok"
    assert data["periods"] == [] and data["period_mean"] is None
    assert data["equivalent_aspect_ratio"] is None
    assert data["classification"] == "no-rotation" and data["drift"] == "none"
    assert data["flow"] == "planar-extension"
    assert data["velocity_gradient"] == [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 0.0]]


# --- known solutions ----------------------------------------------------------------------


def test_stiff_rod_aligns_with_the_stretching_axis_at_jefferys_rate_planar():
    """Planar extension, rod in the XY plane: ``tan phi = tan phi0 exp(-2 lambda rate t)``
    (phi from X). ``k_b* = 1e4``, N = 5 (lambda = 0.8963): the measured rate is Jeffery's to
    1e-6 relative (flexibility error ~ rate/k_b*), so 1e-4 can only fail on a wrong factor."""
    fib = FiberParams(beads=5, bending_stiffness=1e4)
    rate = 1.5
    res = _run(
        fib,
        FlowParams(kind="planar-extension", shear_rate=rate),
        direction=(0.5 * math.pi, math.radians(20.0)),
        time=2.0,
    )
    phi = _angle_from_x(end_to_end(res.positions))
    lam = _jeffery_lambda(fib)
    expected = np.arctan(math.tan(phi[0]) * np.exp(-2.0 * lam * rate * res.times))
    assert phi[-1] < math.radians(5.0)  # it did align
    assert np.max(np.abs(phi - expected)) < 1e-4
    fitted = -np.polyfit(res.times, np.log(np.tan(phi)), 1)[0] / (2.0 * rate)
    assert fitted == pytest.approx(lam, rel=1e-4)
    assert res.strain_end == pytest.approx(rate * res.time_end)


def test_stiff_rod_aligns_in_uniaxial_extension_and_rests_across_it():
    """Uniaxial extension: in any plane through X, ``tan phi = tan phi0 exp(-3/2 lambda t)``;
    a rod normal to X lies in the isotropic compressional plane, where ``E p = -p/2`` and
    Jeffery's rate vanishes: it does not turn (to round-off; it is an unstable rest)."""
    fib = FiberParams(beads=5, bending_stiffness=1e4)
    flow = FlowParams(kind="uniaxial-extension")
    res = _run(fib, flow, direction=(math.radians(50.0), math.radians(30.0)), time=3.0)
    p = end_to_end(res.positions)
    phi = _angle_from_x(p)
    expected = np.arctan(math.tan(phi[0]) * np.exp(-1.5 * _jeffery_lambda(fib) * res.times))
    assert np.max(np.abs(phi - expected)) < 1e-4
    azimuth = np.arctan2(p[:, 2], p[:, 1])  # the plane through X stays the same
    assert np.ptp(azimuth) < 1e-9
    across = _run(fib, flow, direction=(math.radians(40.0), 0.0), time=3.0)
    q = end_to_end(across.positions)
    assert np.max(np.abs(q - q[0])) < 1e-9


def test_stiff_rod_follows_jeffery_in_a_general_linear_flow():
    """A traceless G with strain and vorticity along all axes: the chain's axis against
    Jeffery's equation integrated by scipy (an independent integrator)."""
    g = np.array([[0.2, 0.9, -0.3], [-0.4, -0.5, 0.6], [0.5, 0.1, 0.3]])
    fib = FiberParams(beads=5, bending_stiffness=1e4)
    res = _run(
        fib,
        FlowParams(kind="linear", velocity_gradient=g),
        direction=(math.radians(60.0), math.radians(40.0)),
        time=3.0,
    )
    p = end_to_end(res.positions)
    lam, e, w = _jeffery_lambda(fib), 0.5 * (g + g.T), 0.5 * (g - g.T)

    def jeffery(_t, v):
        return w @ v + lam * (e @ v - (v @ e @ v) * v)

    ref = solve_ivp(
        jeffery, (0.0, res.times[-1]), p[0], t_eval=res.times, rtol=1e-11, atol=1e-12
    ).y.T
    assert np.max(np.abs(p - ref)) < 1e-4
    assert np.max(np.abs(p - p[0])) > 0.3  # it moved


def test_pure_rotation_turns_a_bent_fiber_rigidly_at_half_the_vorticity():
    """G antisymmetric: the fluid rotates rigidly at ``omega = curl(U)/2``. Without a wall
    the free-draining model is frame-indifferent, so a bent, twisted flexible fiber does in
    the rotating fluid exactly what it does in a quiescent one (here: it relaxes towards
    straight), turned by ``R(t) = exp(t [omega]_x)`` about the origin: ``x(t) = R(t) x_0(t)``."""
    omega = np.array([0.3, -0.5, 0.8])  # angular velocity of the fluid
    g = np.array(
        [[0.0, -omega[2], omega[1]], [omega[2], 0.0, -omega[0]], [-omega[1], omega[0], 0.0]]
    )
    assert np.allclose(0.5 * vorticity_vector(g), omega)
    fib = FiberParams(beads=8, bending_stiffness=10.0)
    kw = {
        "initial": "arc",
        "init_bend": 0.2,
        "init_twist": 0.1,
        "time": 4.0,
        "save_every": 0.5,
        **TIGHT,
    }
    turning = run(
        RunConfig(
            model=ModelParams(fiber=fib, flow=FlowParams(kind="linear", velocity_gradient=g)), **kw
        )
    )
    still = run(RunConfig(model=ModelParams(fiber=fib, flow=FlowParams(kind="none")), **kw))
    assert turning.status == still.status == "ok"
    angle = float(np.linalg.norm(omega))
    k = np.cross(np.eye(3), omega / angle)  # [axis]_x
    for t, x, x0 in zip(turning.times, turning.positions, still.positions, strict=True):
        rot = np.eye(3) + math.sin(angle * t) * k + (1 - math.cos(angle * t)) * k @ k
        assert np.max(np.abs(x - x0 @ rot.T)) < 1e-6
    assert np.max(np.abs(turning.positions[-1] - still.positions[-1])) > 1.0  # it turned
    assert np.max(np.abs(still.positions[-1] - still.positions[0])) > 0.05  # it relaxed


@pytest.mark.slow
def test_simple_shear_as_a_gradient_reproduces_flow_shear():
    """``linear`` with G12 = 1 against ``--flow shear`` (U = y + H/2): same rotation, same
    periods and rock angles, same bending, and the centre of mass offset by ``H/2 t``
    along X (the shear's reference point is the wall, the linear flows' the origin)."""
    fib = FiberParams(beads=10, bending_stiffness=50.0)
    kw = {
        "initial": "orbit",
        "orbit_constant": 0.8,
        "time": 120.0,
        "save_every": 0.5,
        "rtol": 1e-8,
        "atol": 1e-10,
    }
    shear = run(RunConfig(model=ModelParams(fiber=fib, flow=FlowParams()), **kw))
    flow = FlowParams(kind="linear", velocity_gradient=[0, 1, 0, 0, 0, 0, 0, 0, 0])
    lin = run(RunConfig(model=ModelParams(fiber=fib, flow=flow), **kw))
    assert shear.status == lin.status == "ok"
    assert shear.orbit.periods.size >= 2
    # measured: periods 5e-13 apart, rods 1e-9, positions 1e-10 (the adaptive steps differ
    # by a few of 7000: the two right-hand sides agree to round-off, not bitwise)
    assert np.allclose(lin.orbit.periods, shear.orbit.periods, rtol=1e-10, atol=0.0)
    assert np.allclose(lin.orbit.rock_angles, shear.orbit.rock_angles, rtol=0.0, atol=1e-8)
    assert np.allclose(lin.directors, shear.directors, rtol=0.0, atol=1e-7)
    offset = np.zeros_like(lin.positions)
    offset[:, :, 0] = 0.5 * flow.channel_height * lin.times[:, None]
    assert np.allclose(lin.positions + offset, shear.positions, rtol=0.0, atol=1e-7)
    assert lin.summary()["classification"] == shear.summary()["classification"]


# --- buckling along the compressional axis -----------------------------------------------


@pytest.mark.slow
def test_buckling_threshold_linear_continuum_and_nonlinear_agree():
    """A straight N = 15 fiber along Y in planar extension: the C mode's linear growth rate
    changes sign at k_b*/rate = 1764.2; the continuum rod (Euler-type balance, independent
    code) gives 1770.8 (0.4%: the chain's discreteness, ~1/N^2, 1.3% at N = 8); the
    nonlinear model grows 3% below and decays 3% above, at the linear rate (to 1.4e-5
    measured, where the rate is +-0.12)."""
    from fibersim.studies import buckling as bk

    fib = FiberParams(beads=15)
    crit = bk.critical_stiffness_linear(fib, rel=1e-5)
    assert crit == pytest.approx(1764.2, rel=1e-3)
    assert bk.critical_stiffness_continuum(fib) == pytest.approx(crit, rel=1e-2)
    for factor, sign in ((0.97, 1.0), (1.03, -1.0)):
        f = bk._with_stiffness(fib, factor * crit)
        lin, num = bk.growth_rate_linear(f), bk.growth_rate_numerical(f)
        assert sign * lin > 0.05 and sign * num > 0.05
        assert num == pytest.approx(lin, abs=2e-4)


@pytest.mark.slow
def test_uniaxial_compression_buckles_at_a_lower_stiffness():
    """Uniaxial extension squeezes the axis at half the rate: the threshold drops to 1096
    (continuum 1104, 0.7%), and stays above half the planar one (the transverse stretching
    is the same)."""
    from fibersim.studies import buckling as bk

    fib = FiberParams(beads=15)
    crit = bk.critical_stiffness_linear(fib, "uniaxial-extension", rel=1e-4)
    assert bk.critical_stiffness_continuum(fib, "uniaxial-extension") == pytest.approx(
        crit, rel=1e-2
    )
    assert 0.5 * 1764.2 < crit < 0.7 * 1764.2
    with pytest.raises(ValueError, match="planar-extension"):
        bk.critical_stiffness_linear(fib, "parabolic")  # shear: frozen (test_buckling_onset)


@pytest.mark.slow
def test_modes_cli_finds_the_buckling_threshold(tmp_path, capsys):
    out = tmp_path / "b"
    assert (
        main(
            [
                "modes",
                "--flow",
                "planar-extension",
                "--beads",
                "8",
                "--quick",
                "--bending-stiffness",
                "50",
                "400",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "critical k_b*/rate: linear (Jacobian) 141.3" in text
    rows = (out / "buckling.csv").read_text().splitlines()
    assert rows[0] == "beads,flow,bending_stiffness,growth_rate_linear,growth_rate_numerical"
    grows, decays = (r.split(",") for r in rows[1:])
    assert float(grows[3]) > 0 > float(decays[3]) and float(grows[4]) > 0 > float(decays[4])
    assert (out / "buckling.png").stat().st_size > 1000
    # the thresholds table: the same critical value as the printed line, in its row
    table = (out / "buckling.md").read_text()
    assert "| planar | 8 | 141.3" in table and "| continuum rod |" in table

"""Every accepted value finishes or is refused up front (issue 28, items 10 and 11): the ranges
where the physics stops, the frame budget, stalled runs, options that would be ignored, degree
options in degrees, and the small commands' bad arguments."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from fibersim.cli.main import main
from fibersim.model import jeffery
from fibersim.params import FiberParams, ModelParams
from fibersim.simulate import RunConfig, run, runner


def _fails(capsys, argv: list[str]) -> str:
    """Run the command line; it must exit 2 without a traceback. Returns stderr."""
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err
    return err


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (
            ["--initial", "arc", "--orbit-constant", "1"],
            "--orbit-constant only acts with --initial orbit (--initial arc)",
        ),
        (
            ["--initial", "angles", "--c0-mapping", "nominal"],
            "--c0-mapping only acts with --initial orbit (--initial angles)",
        ),
        (["--theta0", "30"], "--theta0 only acts with --initial angles (--initial orbit)"),
        (["--theta0", "30", "--phi0", "10"], "--theta0, --phi0 only act with --initial angles"),
        (
            ["--wall-shift", "0.1", "--wall-roughness", "0.1", "--no-wall-hydrodynamics"],
            "--wall-hydrodynamics, --wall-shift, --wall-roughness only act with --wall (not given)",
        ),
        (
            ["--method", "rk4", "--dt", "0.0001", "--rtol", "1e-3"],
            "--rtol only acts with an adaptive method; --method rk4",
        ),
        (
            ["--method", "euler", "--dt", "0.0001", "--rtol", "1e-3", "--atol", "1e-5"],
            "--rtol, --atol only act with an adaptive method",
        ),
        (["--out", ""], "--out needs a file name"),
    ],
)
def test_options_that_would_be_ignored_are_refused(capsys, argv, words):
    err = _fails(capsys, ["simulate", "--periods", "0.01", *argv])
    assert words in err


def test_the_same_options_where_they_act_run(capsys, tmp_path):
    for argv in (
        ["--initial", "angles", "--theta0", "30", "--phi0", "10"],
        ["--orbit-constant", "1", "--c0-mapping", "nominal"],
        ["--wall", "--wall-shift", "0.1", "--wall-roughness", "0.1"],
        ["--method", "dopri5", "--rtol", "1e-4"],
    ):
        assert main(["simulate", "--periods", "0.002", "--json", *argv]) == 0, argv
        assert json.loads(capsys.readouterr().out)["status"] == "ok"


def test_options_not_given_take_the_tables_defaults():
    from fibersim.cli.main import build_parser
    from fibersim.cli.simulate import NOT_GIVEN, _run_config
    from fibersim.parameters import BY_NAME

    config = _run_config(build_parser().parse_args(["simulate"]))
    assert NOT_GIVEN
    for name in NOT_GIVEN:
        section = BY_NAME[name].section
        holder = {"run": config, "wall": config.model.wall, "fiber": config.model.fiber}[section]
        # per-joint fields (bending_stiffness) hold one value per joint
        value = np.asarray(getattr(holder, BY_NAME[name].field))
        assert np.all(value == BY_NAME[name].default), name


def test_degree_options_are_reported_in_degrees(capsys):
    err = _fails(capsys, ["simulate", "--initial", "angles", "--theta0", "400"])
    assert "theta0 must be in [0, 180] degrees, got 400" in err
    assert "3.14" not in err and "6.98" not in err
    err = _fails(capsys, ["simulate", "--init-bend", "-5"])
    assert "init_bend must be in [0, 179.909] degrees, got -5" in err


def test_physical_limits_of_stiffness_and_curvature(capsys):
    err = _fails(capsys, ["simulate", "--bending-stiffness", "1e100"])
    assert "bending_stiffness must be <= 1e+12" in err and "1e+100" in err
    err = _fails(capsys, ["simulate", "--intrinsic-curvature", "90"])
    assert "intrinsic_curvature must be in [-85, 85] degrees, got 90" in err
    with pytest.raises(ValueError, match="intrinsic_curvature"):
        FiberParams(intrinsic_curvature=0.5 * math.pi)
    # the limits themselves are accepted and run (the stiffest one with the stiff solver)
    for fiber in (
        FiberParams(bending_stiffness=1e12),
        FiberParams(intrinsic_curvature=math.radians(85)),
    ):
        result = run(RunConfig(model=ModelParams(fiber=fiber), time=0.05))
        assert result.status == "ok", result.message


def test_too_many_frames_are_refused_before_the_run(capsys):
    # the budget first (without it, the command below fills the memory instead of refusing)
    assert runner.expected_frames(1.0, 1e-6, None, fixed=False) * 15 > runner.MAX_BEAD_FRAMES
    err = _fails(capsys, ["simulate", "--save-every", "1e-6"])
    assert "save_every = 1e-06" in err and "more than the limit of 5e+06 frames x beads" in err
    least = float(err.split("save_every >= ")[1].split()[0])
    t_end = 2 * 80.53420215974711  # two rigid periods of the standard fiber
    frames = runner.expected_frames(t_end, least * 1.001, None, fixed=False)
    runner.check_frame_budget(frames, 15, least * 1.001, t_end)  # the advice is enough
    assert frames * 15 <= runner.MAX_BEAD_FRAMES < (t_end / 1e-6) * 15


def test_a_collapsed_step_stops_the_run_with_a_message(monkeypatch):
    """The stall rule (a mean step below STALL_DT and more than MAX_STEPS to go), made to
    trigger on an ordinary run by raising STALL_DT and lowering MAX_STEPS."""
    monkeypatch.setattr(runner, "STALL_DT", 1e9)
    monkeypatch.setattr(runner, "MAX_STEPS", 10)
    monkeypatch.setattr(runner, "STALL_WINDOW", 5)
    result = run(
        RunConfig(
            model=ModelParams(fiber=FiberParams(bending_stiffness=20.0)),
            method="dopri5",
            periods=1.0,
        )
    )
    assert result.status == "failed"
    assert result.message.startswith("stalled: dopri5 at t = ")
    assert "the step size collapsed" in result.message and "ros34pw2" in result.message
    assert 0 < result.time_end < result.config.duration()
    assert len(result.times) >= 1 and np.all(np.isfinite(result.positions))


def test_modes_refuses_bad_arguments_before_making_its_folder(capsys, tmp_path):
    out = tmp_path / "modes"
    err = _fails(capsys, ["modes", "--beads", "2", "--quick", "--out", str(out)])
    assert "beads must be at least 3" in err and "numpy" not in err and "dimension" not in err
    assert not out.exists()
    for argv in (
        ["--bending-stiffness", "-1"],
        ["--beads", "5000"],
        ["--epsilon", "0"],
        ["--orbit-constant", "-1"],
    ):
        _fails(capsys, ["modes", *argv, "--out", str(out)])
        assert not out.exists(), argv


def test_bench_replot_needs_tables(capsys, tmp_path):
    err = _fails(capsys, ["bench", "--replot", "--out", str(tmp_path / "missing")])
    assert "no such folder to replot" in err
    err = _fails(capsys, ["bench", "--replot", "--out", str(tmp_path)])
    assert "work_precision.csv" in err
    assert not (tmp_path / "missing").exists()


def test_jeffery_spin_count_for_a_huge_orbit_constant(capsys):
    # a sphere (r = 1) spins once per period about its axis whatever C: n = 1/C exactly
    # (K(0) = pi/2), and n*C is continuous where C^2 overflows (~1e154)
    assert main(["jeffery", "--aspect-ratio", "1", "--orbit-constant", "1e200", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert None not in out.values()
    assert out["spin_count"] == pytest.approx(1e-200, rel=1e-12)
    below, above = jeffery.spin_count(10.0, 1e150), jeffery.spin_count(10.0, 1e160)
    assert below * 1e150 == pytest.approx(above * 1e160, rel=1e-12)

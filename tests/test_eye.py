"""What the eye sees (issue 22): flips and periods, per-period classes from visible measures,
the headline rule, the app's class view and the snapshot strip, and every example and
exercise case holding its class over 15 periods with the app's own integrator."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_classify import BOND, N, planar_chain, rot_z

from app.exercise import watch
from app.presets import (
    EXAMPLE_CLASSES,
    EXERCISE_POOL,
    PRESETS,
    SPRINGY_PRESET,
    AppSettings,
    watched_cases,
)
from app.readouts import readout_rows
from app.sim import Simulation
from fibersim.science import periods as P
from fibersim.science.classify import window_features
from fibersim.studies.strip import draw_strip


def turning(shape_of_phase, half_turns: float, frames_per_half: int = 60, jitter: float = 0.0):
    """(times, positions) of a shape turning clockwise in XY (as in shear) by ``half_turns``
    half turns from along X; ``shape_of_phase(u)`` with u in [0, 1) within each half turn.
    ``jitter`` [rad] adds a fast back-and-forth wobble of the angle (round-off-like dithering
    about the XZ plane at every crossing)."""
    n = int(half_turns * frames_per_half) + 1
    t = np.arange(n, dtype=float)
    angle = -math.pi * t / frames_per_half + jitter * np.sin(2.7 * t)
    pos = np.array(
        [shape_of_phase((k / frames_per_half) % 1.0) @ rot_z(angle[k]).T for k in range(n)]
    )
    return t, pos


S_TURN = math.radians(40.0) * np.sin(2 * math.pi * np.linspace(0, 1, N - 2))  # ends hook over
U_TURN = np.r_[np.full(6, math.radians(28.0)), np.zeros(N - 8)]  # one bend, to one side


def bent(turns):
    """A shape straight at the crossings, bent as ``turns`` mid-flip."""
    return lambda u: planar_chain(turns * math.sin(math.pi * u))


# --- flips and periods ---------------------------------------------------------------------
def test_flips_are_counted_once_per_half_turn_despite_dithering_about_the_plane():
    # 7.5 half turns from along X (a crossing at the start, which is not counted: no flip has
    # been seen): crossings at half turns 1..7, with a wobble that recrosses p_y = 0 at each
    t, pos = turning(bent(np.zeros(N - 2)), 7.5, jitter=0.05)
    py = pos[:, -1, 1] - pos[:, 0, 1]
    raw = int(np.sum(np.diff(np.sign(py)) != 0))
    assert raw > 7  # the wobble does recross the plane (the test can fail)
    tracker = P.periods_of_trajectory(t, pos)
    assert tracker.crossings == 7
    assert tracker.completed == 3  # (7 - 1) // 2: a period is two flips after the first
    bounds = [(p.t_start, p.t_end) for p in tracker.periods]
    for k, (a, b) in enumerate(bounds):  # crossings at 60, 120, ...: periods 60-180, ...
        assert a == pytest.approx(60.0 * (1 + 2 * k), abs=1.0)
        assert b == pytest.approx(60.0 * (3 + 2 * k), abs=1.0)


def test_a_fiber_spinning_about_z_never_flips():
    rng = np.random.default_rng(1)
    along_z = np.stack([np.zeros(N), np.zeros(N), BOND * (np.arange(N) - 7.0)], axis=1)
    t = np.arange(400.0)
    pos = np.array([along_z + 1e-9 * rng.standard_normal((N, 3)) for _ in t])
    tracker = P.periods_of_trajectory(t, pos)
    assert tracker.crossings == 0 and tracker.completed == 0 and not tracker.periods
    assert tracker.spinning(watched=300.0) and not tracker.spinning(watched=500.0)


def test_the_tracker_keeps_bounded_memory_over_many_periods():
    t, pos = turning(bent(S_TURN), 40.5, frames_per_half=50)  # 20 periods
    tracker = P.PeriodTracker(max_frames=150, kept_periods=5)
    for k in range(len(t)):
        tracker.push(t[k], pos[k])
        assert len(tracker._frames) <= 150 and len(tracker.crossing_times) <= 3
    assert tracker.completed == 19 and len(tracker.periods) == 5  # the last 5 only
    assert [p.index for p in tracker.periods] == [15, 16, 17, 18, 19]
    tracker.push(t[-1] + 1.0, pos[-1][:10])  # another bead count: another fiber
    assert tracker.completed == 0 and not tracker.periods and tracker.frames_seen == 1
    with pytest.raises(ValueError, match="max_frames must be an integer >= 4"):
        P.PeriodTracker(max_frames=2)


def test_nothing_before_the_first_full_period_and_the_headline_rule():
    assert P.headline([]) is None and P.headline(["3B", "3B"]) is None
    assert P.headline(["3C2", "3B", "3B", "3B"]) == "3B"
    assert P.headline(["3B", "3B", "3C2"]) == P.CHANGING
    t, pos = turning(bent(S_TURN), 2.9)  # two crossings: no period yet
    tracker = P.periods_of_trajectory(t, pos)
    assert tracker.crossings == 2 and tracker.completed == 0 and tracker.headline() is None
    assert tracker.last_half is not None  # but a half period for the strip


# --- classes from the measures ---------------------------------------------------------------
@pytest.mark.parametrize(
    ("turns", "label"),
    [
        (np.zeros(N - 2), "rigid"),
        (S_TURN, "3C1"),
        (0.2 * S_TURN, "3A"),  # the same S, shallow: the ends do not hook over
        (U_TURN, "3B"),
    ],
)
def test_each_class_from_its_measures(turns, label):
    t, pos = turning(bent(turns), 5.5)
    tracker = P.periods_of_trajectory(t, pos)
    assert tracker.labels() == [label, label]
    m = tracker.periods[-1].measures
    # the measures are what they say, computed here independently of the module
    peak = np.max(np.abs(turns))
    assert m["largest_bend_deg"] == pytest.approx(math.degrees(peak), abs=0.01)
    if label == "3B":
        assert m["one_sided"] > 0.99  # every joint turns the same way
    if label in ("3C1", "3A"):
        assert m["one_sided"] < 0.01  # an odd S: the halves cancel
    assert m["loop"] < 1e-9  # flat


def test_an_s_that_leaves_its_plane_is_an_s_loop():
    # point-symmetric like every straight-started run: the two lobes of the S lift out of
    # the plane to opposite sides (an even lift would be one bend, a U, out of the plane)
    def s_loop(u):
        pos = bent(S_TURN)(u)
        pos[:, 2] += 4.0 * math.sin(math.pi * u) * np.sin(2 * np.pi * np.linspace(0, 1, N))
        return pos

    t, pos = turning(s_loop, 5.5)
    tracker = P.periods_of_trajectory(t, pos)
    assert tracker.labels() == ["3C2", "3C2"]
    assert tracker.periods[-1].measures["loop"] > P.LOOP


def test_ends_turned_is_the_end_bond_against_the_middle_bond():
    # an S whose end bonds are known: the heading of bond j is the sum of the first j turns
    pos = planar_chain(S_TURN)
    heading = np.concatenate([[0.0], np.cumsum(S_TURN)])
    expected = math.degrees(max(abs(heading[0] - heading[7]), abs(heading[-1] - heading[7])))
    assert window_features(pos[None])["max_end_turn_deg"] == pytest.approx(expected, abs=1e-9)
    words = P.describe_measures(P.period_measures(np.stack([pos, pos])))
    assert f"ends turned {expected:.0f} deg" in words and "two-sided: S" in words


# --- the app -----------------------------------------------------------------------------
def test_the_app_counts_periods_from_flips_and_claims_nothing_before_the_first():
    sim = Simulation(AppSettings(bending_stiffness=2500.0, orbit_constant=math.inf))
    T = sim.rigid_period
    assert sim.advance_time(1.2 * T)  # crossings at T/2 and T: no full period yet
    assert sim.class_label().startswith("watching the first full turn")
    assert sim.eye.completed == 0 and sim.readouts().periods_completed == 0
    assert sim.class_code is None
    # the old crossing observer counts the start and has a "period" of T already; the
    # readout says none, as the count beside it does
    assert not math.isnan(sim.readouts().last_period)
    rows = dict(readout_rows(sim, 1.0))
    assert rows["periods completed"] == "0"
    assert rows["last period (strain)"].startswith("none yet")
    assert sim.advance_time(0.45 * T)  # the third crossing at 3T/2
    sim.class_label()
    assert sim.eye.completed == 1 and sim.eye.row_text() == "rigid"
    rows = dict(readout_rows(sim, 1.0))
    assert rows["periods completed"] == "1"
    assert float(rows["last period (strain)"]) == pytest.approx(T, rel=0.02)
    first = sim.eye.tracker.periods[0]
    # the rigid fiber's period is Jeffery's: crossings at T/2 and 3T/2 (to a frame)
    assert first.t_start == pytest.approx(0.5 * T, abs=0.02 * T)
    assert first.t_end == pytest.approx(1.5 * T, abs=0.02 * T)
    assert sim.advance_time(2.0 * T)
    assert sim.class_label().startswith("rigid rotation (rigid)")
    assert sim.class_code == "rigid" and sim.eye.row_text() == "rigid rigid rigid"
    assert "largest joint bend 0 deg" in sim.eye.measures_text()


def test_the_app_says_spinning_for_a_fiber_on_the_vorticity_axis():
    sim = Simulation(AppSettings(bending_stiffness=20.0, orbit_constant=0.0))
    assert sim.advance_time(1.5 * sim.rigid_period)
    sim.class_label()
    assert sim.eye.periods_text() == "0 (spinning, no flips)"
    # the step observer counts round-off "crossings" here (how many depends on the steps:
    # 5 with the analytic elastic Jacobian, more with the differenced one); the class view
    # none
    assert sim.crossing_count > 0 and sim.eye.tracker.crossings == 0


@pytest.mark.slow  # matplotlib's first import and a drawing: ~4 s here
def test_the_strip_is_drawn_once_per_period_with_the_shared_drawing(monkeypatch):
    import fibersim.studies.strip as strip_module

    # the app draws with StripFigure.draw, the drawing draw_strip (the CLI's) is made of
    calls = []
    real = strip_module.StripFigure.draw
    monkeypatch.setattr(
        strip_module.StripFigure,
        "draw",
        lambda self, frames, title="": calls.append(frames.shape) or real(self, frames, title),
    )
    sim = Simulation(PRESETS[SPRINGY_PRESET])
    assert sim.eye.strip("x") is None  # before a half period
    assert sim.advance_time(1.1 * sim.rigid_period)
    sim.class_label()
    strip = sim.eye.strip("springy")
    assert strip is not None and strip.png.startswith(b"\x89PNG") and "base64," in strip.html
    assert sim.eye.strip("springy") is strip and len(calls) == 1  # cached
    assert calls[0] == (P.STRIP_SNAPSHOTS, 15, 3)

    def advance_until(done):
        while not done():
            assert sim.advance_time(0.05 * sim.rigid_period)
            sim.class_label()

    advance_until(lambda: sim.eye.completed == 1)  # a period completed: redrawn
    first = sim.eye.strip("springy")
    assert first is not strip
    flips = sim.eye.tracker.crossings
    advance_until(lambda: sim.eye.tracker.crossings == flips + 1)  # one flip, no period
    assert sim.eye.completed == 1 and sim.eye.strip("springy") is first
    advance_until(lambda: sim.eye.completed == 2)
    assert sim.eye.strip("springy") is not first and len(calls) == 3


def test_plot_strip_cli_writes_the_strip_of_a_trajectory(tmp_path):
    from fibersim.cli.main import main
    from fibersim.io.h5md import read_trajectory

    h5, png = tmp_path / "run.h5", tmp_path / "strip.png"
    args = ["simulate", "--bending-stiffness", "2500", "--orbit-constant", "1"]
    assert main([*args, "--periods", "1.7", "--out", str(h5)]) == 0
    assert main(["plot", str(h5), "--strip", "--out", str(png)]) == 0
    assert png.read_bytes().startswith(b"\x89PNG")
    traj = read_trajectory(h5)
    tracker = P.periods_of_trajectory(traj["position"]["time"], traj["position"]["value"])
    assert tracker.labels() == ["rigid"]
    # refused: a file name that is not PNG, and a run without a completed period
    assert main(["plot", str(h5), "--strip", "--out", str(tmp_path / "s.jpg")]) == 2
    short = tmp_path / "short.h5"
    assert main([*args, "--periods", "0.8", "--out", str(short)]) == 0
    assert main(["plot", str(short), "--strip", "--out", str(png)]) == 2


def test_draw_strip_refuses_frames_of_the_wrong_shape():
    with pytest.raises(ValueError, match="frames must have shape"):
        draw_strip(np.zeros((4, 15)))


# --- every example and exercise case, 15 periods ---------------------------------------------
def test_every_shear_example_and_exercise_case_has_a_stated_class():
    shear = [n for n, s in PRESETS.items() if not s.extension]
    assert sorted(shear) == sorted(EXAMPLE_CLASSES)
    assert all(c.warmup_periods == 0 for c in EXERCISE_POOL)  # the class holds from the start


@pytest.mark.slow
@pytest.mark.parametrize(("name", "settings", "code"), watched_cases(), ids=lambda x: str(x)[:40])
def test_every_example_and_exercise_case_holds_its_class_over_15_periods(name, settings, code):
    sim = watch(settings, 17.0)
    periods = list(sim.eye.tracker.periods)
    assert len(periods) >= 15, (name, len(periods))
    for p in periods[1:15]:  # every period after the first
        assert p.label == code, (name, p.index, p.measures)
        worst = P.margins(p.measures, code)
        # with margin from every cut that decides it (docs/APP.md lists the measured ones)
        assert all(v > 0 for v in worst.values()), (name, p.index, worst)
    assert sim.class_code == code  # the headline the student reads
    if name == SPRINGY_PRESET:  # far below the S-turn cut: the ends never hook over
        ends = max(p.measures["ends_turned_deg"] for p in periods[1:15])
        assert ends < P.END_TURN_DEG - 40.0


@pytest.mark.parametrize(
    ("kb", "expected"),
    [(2500.0, "rigid"), (130.0, "3A"), (20.0, "3C1")],
    ids=["stiff", "springy-example", "s-turn-example"],
)
def test_simulate_json_gives_the_apps_per_period_classes(kb, expected, capsys):
    """``simulate --json`` carries the app's per-period rule: every completed period of the
    examples' settings (C0 = inf) has the example's class (the app's 15-period test checks
    the same cases with the app's own integrator), and the headline is that class."""
    import json

    from fibersim.cli.main import main

    code = main(
        ["simulate", "--bending-stiffness", str(kb), "--orbit-constant", "inf"]
        + ["--periods", "4.5", "--json"]
    )
    data = json.loads(capsys.readouterr().out)
    assert code == 0
    assert len(data["period_classes"]) >= 3  # 4.5 rigid periods: at least three complete
    assert set(data["period_classes"]) == {expected}
    assert data["headline_class"] == expected


def test_simulate_json_in_a_still_fluid_has_no_periods(capsys):
    import json

    from fibersim.cli.main import main

    code = main(["simulate", "--flow", "none", "--time", "2", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["period_classes"] == [] and data["headline_class"] is None

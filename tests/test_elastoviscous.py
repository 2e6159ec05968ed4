"""The elasto-viscous number in and out (issue 24, item 1), the C bend of the summary, and
the Southwell check of the buckling onset in shear (item 3)."""

from __future__ import annotations

import json
import math

import h5py
import numpy as np
import pytest

from fibersim.cli.main import main
from fibersim.model import elastoviscous as ev
from fibersim.params import FiberParams, FlowParams, ModelParams
from fibersim.science.bend import even_bend
from fibersim.simulate.config import RunConfig, run_config_from_flat


def _json(capsys, argv):
    code = main(argv)
    captured = capsys.readouterr()
    return code, (json.loads(captured.out) if code == 0 else captured.err)


def test_mu_bar_of_the_standard_fiber_by_hand():
    """``mu_bar = 8 pi eta gammadot L^4/(B c)`` with ``eta = 1/pi``, ``B = k_b* l``,
    ``L = N l``, ``c = -ln(eps^2 e)``, ``eps = d/L``: written out for N = 15, l = 1.2."""
    fib = FiberParams(beads=15, bending_stiffness=2500.0)
    length, c = 18.0, -math.log(math.e / 18.0**2)
    expected = 8.0 * length**4 / (2500.0 * 1.2 * c)
    assert ev.elastoviscous_number(fib) == pytest.approx(expected, rel=1e-14)
    assert expected == pytest.approx(58.555, abs=1e-3)  # docs/MODEL.md
    assert ev.slenderness(fib) == pytest.approx(1.0 / 18.0)
    # proportional to the rate, inverse to k_b*; None without a flow
    assert ev.elastoviscous_number(fib, 3.0) == pytest.approx(3.0 * expected)
    assert ev.elastoviscous_number(fib, bending_stiffness=5000.0) == pytest.approx(expected / 2)
    assert ev.elastoviscous_number(fib, FlowParams(kind="none")) is None
    # the inverse
    kb = ev.bending_stiffness_for(123.4, fib, FlowParams(kind="shear", shear_rate=2.0))
    assert ev.elastoviscous_number(fib, 2.0, bending_stiffness=kb) == pytest.approx(123.4)
    # the radius convention of docs/MODEL.md: c_a = c + 2 ln 2
    c_a = ev.slenderness_log(0.5 / 18.0)
    assert c_a == pytest.approx(c + 2.0 * math.log(2.0), rel=1e-14)


@pytest.mark.parametrize("bad", [0.0, -1.0, math.inf, math.nan])
def test_mu_bar_refuses_bad_values(bad):
    fib = FiberParams()
    with pytest.raises(ValueError, match="elastoviscous_number"):
        ev.bending_stiffness_for(bad, fib)
    with pytest.raises(ValueError, match="eps"):
        ev.slenderness_log(abs(bad) + 1.0 if math.isfinite(bad) else bad)


def test_run_config_sets_k_b_from_mu_bar_and_refuses_both():
    flat = {"elastoviscous_number": 100.0, "beads": 20, "periods": 1.0}
    cfg = run_config_from_flat(flat)
    fib = cfg.model.fiber
    assert ev.elastoviscous_number(fib, cfg.model.flow) == pytest.approx(100.0, rel=1e-12)
    assert cfg.elastoviscous_number == 100.0
    # rebuilding from the config's own fields gives the same stiffness (idempotent)
    again = RunConfig(model=cfg.model, periods=1.0, elastoviscous_number=100.0)
    assert again.model.fiber.uniform_bending_stiffness == fib.uniform_bending_stiffness
    with pytest.raises(ValueError, match="elastoviscous_number and bending_stiffness"):
        run_config_from_flat({**flat, "bending_stiffness": 50.0})
    with pytest.raises(ValueError, match="still fluid"):
        RunConfig(
            model=ModelParams(flow=FlowParams(kind="none")), time=1.0, elastoviscous_number=5.0
        )


def test_simulate_json_and_h5md_give_mu_bar_beside_k_b(capsys, tmp_path):
    out = tmp_path / "run.h5"
    code, data = _json(
        capsys,
        [
            "simulate",
            "--beads",
            "8",
            "--elastoviscous-number",
            "40",
            "--periods",
            "0.05",
            "--json",
            "--out",
            str(out),
        ],
    )
    assert code == 0, data
    fib = FiberParams(beads=8)
    assert data["mu_bar"] == pytest.approx(40.0, rel=1e-12)
    assert data["mu_bar_eps"] == pytest.approx(1.0 / (8 * 1.2))
    assert data["bending_stiffness"] == pytest.approx(ev.bending_stiffness_for(40.0, fib))
    with h5py.File(out) as f:
        attrs = f["parameters"].attrs
        assert float(attrs["mu_bar"]) == pytest.approx(40.0, rel=1e-12)
        assert float(attrs["mu_bar_eps"]) == pytest.approx(data["mu_bar_eps"])
        assert float(attrs["model.fiber.bending_stiffness"][0]) == pytest.approx(
            data["bending_stiffness"]
        )
        assert float(attrs["elastoviscous_number"]) == 40.0
    # given k_b*, the summary's mu_bar is the formula's
    code, data = _json(
        capsys,
        ["simulate", "--beads", "8", "--bending-stiffness", "300", "--periods", "0.05", "--json"],
    )
    assert data["mu_bar"] == pytest.approx(ev.elastoviscous_number(fib, 1.0, 300.0))


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (
            ["--elastoviscous-number", "50", "--bending-stiffness", "20"],
            "--elastoviscous-number and --bending-stiffness both set the bending stiffness",
        ),
        (["--elastoviscous-number", "-3"], "elastoviscous_number must be in (0, 1e+09]"),
        (["--elastoviscous-number", "1e-9"], "above the largest bending stiffness"),
    ],
)
def test_simulate_refuses_bad_elastoviscous_numbers(capsys, argv, words):
    code, err = _json(capsys, ["simulate", *argv, "--periods", "0.05", "--json"])
    assert code == 2
    assert words in err and "Traceback" not in err


def _arc_axes(n: int, beta: np.ndarray) -> np.ndarray:
    """Bead axes of a planar chain turning by ``beta[j]`` at joint j (about Z)."""
    angles = np.concatenate([[0.0], np.cumsum(beta)])
    return np.stack([np.cos(angles), np.sin(angles), np.zeros(n)], axis=1)


def test_even_bend_keeps_the_c_and_cancels_the_s():
    n = 15
    beta = np.full(n - 1, 0.01)
    assert even_bend(_arc_axes(n, beta)) == pytest.approx(0.01, rel=1e-12)
    s_shape = np.linspace(-1.0, 1.0, n - 1) * 0.02  # odd: beta_j = -beta_{N-2-j}
    assert even_bend(_arc_axes(n, s_shape)) == pytest.approx(0.0, abs=1e-15)
    # a C on top of an S: the S drops out; rotating the whole chain changes nothing
    both = _arc_axes(n, beta + s_shape)
    rot = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    assert even_bend(both) == pytest.approx(0.01, rel=1e-9)
    assert even_bend(both @ rot.T) == pytest.approx(even_bend(both), rel=1e-12)
    # the middle third: a bend at the ends only is not the first buckling mode's
    ends = np.zeros(n - 1)
    ends[[0, -1]] = 0.05
    assert even_bend(_arc_axes(n, ends)) == 0.0
    assert even_bend(_arc_axes(2, np.array([0.03]))) == pytest.approx(0.03)


@pytest.mark.slow
def test_southwell_plot_of_an_imperfect_fiber_finds_the_onset(capsys):
    """A fiber curved by 0.05 degrees per joint in the shear plane (C = inf), one flip from
    alignment: its C bow grows by a factor ``A`` that rises as k_b* falls towards the onset.
    Southwell: ``1/A`` is linear in ``1/k_b*`` (``A = 1/(1 - k_c/k_b*)`` for a column under
    a steady load), and its zero lies within 20 % of the frozen criterion's onset, 882.1
    (measured 815, -7.6 %: the fiber spends a finite time in compression, so its bow lags)."""
    from fibersim.studies.buckling import onset

    crit = onset(FiberParams(beads=15), "shear").critical_bending_stiffness
    stiffnesses = (1100.0, 1600.0, 3000.0, 20000.0)
    amplification = []
    for kb in stiffnesses:
        code, data = _json(
            capsys,
            [
                "simulate",
                "--bending-stiffness",
                str(kb),
                "--intrinsic-curvature",
                "0.05",
                "--periods",
                "0.6",
                "--save-every",
                "0.1",
                # a 0.05-degree bow is below the default's error (rtol 1e-4 reads A = 2.8 at
                # k_b* = 20000): the orbit preset (rtol 1e-6) resolves it
                "--accuracy",
                "orbit",
                "--json",
            ],
        )
        assert code == 0 and data["status"] == "ok"
        amplification.append(data["max_even_bend_deg"] / 0.05)
    a = np.array(amplification)
    assert np.all(np.diff(a) < 0) and a[-1] == pytest.approx(1.0, abs=0.1)
    x, y = 1.0 / np.array(stiffnesses), 1.0 / a
    slope, intercept = np.polyfit(x, y, 1)
    # linear to 1 % (a steady load would make it exact; the lag bends it slightly)
    assert abs(np.corrcoef(x, y)[0, 1]) > 0.99
    assert intercept == pytest.approx(1.0, abs=0.1)  # A -> 1 for a rigid fiber
    southwell = -slope / intercept  # 1/A = 0 at 1/k_b* = -intercept/slope
    assert southwell == pytest.approx(crit, rel=0.2)


def test_app_readout_shows_mu_bar_beside_k_b():
    """One readout row, ``mu_bar (eps = d/L)``, right after k_b*: the formula of the
    standard fiber at the app's rate (1 in shear), 146 387 / k_b*."""
    from app.presets import PRESETS
    from app.readouts import readout_rows
    from app.sim import Simulation

    sim = Simulation(next(iter(PRESETS.values())))
    rows = readout_rows(sim, 1.0)
    names = [k for k, _ in rows]
    i = names.index("mu_bar (eps = d/L)")
    assert names[i - 1] == "k_b*, k_t*/k_b*"
    s = sim.settings
    fib = FiberParams(beads=s.beads)
    expected = ev.elastoviscous_number(
        fib, s.model_params().flow.shear_rate, bending_stiffness=s.bending_stiffness
    )
    assert rows[i][1] == f"{expected:.4g} (B = k_b* l, L = N l)"

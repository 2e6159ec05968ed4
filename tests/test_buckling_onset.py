"""The buckling onset of `fibersim modes` in every flow, both mobilities (issue 24, item 3):
the numbers the issue measured with independent scripts, and the continuum rod's."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fibersim.cli.main import main
from fibersim.model import elastoviscous as ev
from fibersim.params import FiberParams
from fibersim.studies import buckling as bk
from fibersim.studies import continuum


def _modes_json(capsys, argv):
    code = main(["modes", *argv, "--json"])
    assert code == 0
    return json.loads(capsys.readouterr().out)


def test_shear_onset_is_half_the_planar_one_and_the_issue_s_number(capsys):
    """Frozen on the compressional axis, shear is planar extension at rate 1/2 plus a
    rotation that turns every shape rigidly: the critical k_b* is exactly half (issue 24:
    882.1 for N = 15, free-draining)."""
    data = _modes_json(capsys, ["--flow", "shear", "--beads", "15", "--onset-only"])
    (entry,) = data["beads"]
    assert data["flow"] == "shear" and data["hydrodynamics"] == "free-draining"
    kb = entry["critical_bending_stiffness"]
    assert kb == pytest.approx(882.1, rel=1e-3)
    planar = bk.critical_stiffness_linear(FiberParams(beads=15), "planar-extension")
    assert kb == pytest.approx(planar / 2.0, rel=1e-5)
    fib = FiberParams(beads=15)
    assert entry["mu_bar"] == pytest.approx(ev.elastoviscous_number(fib, 1.0, kb), rel=1e-12)
    assert entry["mu_bar_eps"] == pytest.approx(1.0 / 18.0)
    # against the isotropic rod frozen at 45 degrees (247.01), 0.4 % at N = 15
    assert entry["critical_drag_number"] == pytest.approx(
        continuum.flow_threshold("shear", "isotropic"), rel=5e-3
    )
    assert data["files"] == {}


def test_the_affine_jacobian_is_the_direct_one():
    """The onset is bisected on ``J0 + k_b* J1`` from two Jacobians: at 0.99 and 1.01 times
    it the directly computed Jacobian's growth rate has the two signs."""
    fib = FiberParams(beads=10)
    crit = bk.critical_stiffness_linear(fib, "shear")
    base, slope = bk.affine_jacobian(fib, "shear")
    direct = bk.even_shape_jacobian(bk._with_stiffness(fib, 777.0), "shear")
    assert np.max(np.abs(base + 777.0 * slope - direct)) < 1e-7 * np.max(np.abs(direct))
    assert bk.growth_rate_linear(bk._with_stiffness(fib, 0.99 * crit), "shear") > 0
    assert bk.growth_rate_linear(bk._with_stiffness(fib, 1.01 * crit), "shear") < 0


@pytest.mark.slow
def test_planar_onset_converges_to_the_continuum_rod(capsys):
    """``fibersim modes --flow planar-extension --beads 15 30 60 --json``: ``3 N^4 l^2 /
    k_b*_c`` = 124.0, 123.6, 123.5 (issue 24) within 1 %, and the converged chain (N = 60)
    within 0.5 % of the isotropic rod's 123.50 (the error falls as N^-2)."""
    data = _modes_json(
        capsys, ["--flow", "planar-extension", "--beads", "15", "30", "60", "--onset-only"]
    )
    got = {e["beads"]: e for e in data["beads"]}
    for n, issue in ((15, 124.0), (30, 123.6), (60, 123.5)):
        kb = got[n]["critical_bending_stiffness"]
        assert 3.0 * n**4 * 1.2**2 / kb == pytest.approx(issue, rel=1e-2)
        assert got[n]["critical_drag_number"] == pytest.approx(3.0 * n**4 * 1.44 / kb)
    rod = continuum.flow_threshold("planar-extension", "isotropic")
    assert rod == pytest.approx(123.50, abs=0.005)
    assert got[60]["critical_drag_number"] == pytest.approx(rod, rel=5e-3)
    errors = [got[n]["critical_drag_number"] / rod - 1.0 for n in (15, 30, 60)]
    order = np.polyfit(np.log([15, 30, 60]), np.log(errors), 1)[0]
    assert order == pytest.approx(-2.0, abs=0.1)


@pytest.mark.slow
def test_rpy_onsets_in_planar_extension_and_shear(capsys):
    """With ``--hydrodynamics rpy``: planar extension ``mu_bar`` = 141.4 (issue 24, ``eps =
    d/L``), shear k_b* = 517.6, again half the planar one; the Keller-Rubinow rod at the
    same ``eps`` is the continuum reference (11 % below at N = 15, docs/VALIDATION.md)."""
    shear = _modes_json(
        capsys, ["--flow", "shear", "--beads", "15", "--hydrodynamics", "rpy", "--onset-only"]
    )["beads"][0]
    assert shear["critical_bending_stiffness"] == pytest.approx(517.6, rel=1e-3)
    assert shear["continuum_model"] == "nonlocal"
    planar = _modes_json(
        capsys,
        ["--flow", "planar-extension", "--beads", "15", "--hydrodynamics", "rpy", "--onset-only"],
    )["beads"][0]
    assert planar["mu_bar"] == pytest.approx(141.4, rel=1e-3)
    assert shear["critical_bending_stiffness"] == pytest.approx(
        planar["critical_bending_stiffness"] / 2.0, rel=1e-5
    )
    rod_mu = continuum.flow_threshold("planar-extension", "nonlocal", eps=1.0 / 18.0)
    assert planar["continuum_bending_stiffness"] == pytest.approx(
        ev.bending_stiffness_for(rod_mu, FiberParams(beads=15))
    )
    assert 0.05 < planar["mu_bar"] / rod_mu - 1.0 < 0.15


@pytest.mark.slow
def test_flip_amplification_from_the_start_of_compression():
    """Below the onset (882.1) a C bend grows during the compression of a flip; from it up,
    it decays all the way (amplification exactly 1): measured 2.18 at k_b* = 600."""
    soft = bk.flip_amplification(FiberParams(beads=15, bending_stiffness=600.0), samples=40)
    stiff = bk.flip_amplification(FiberParams(beads=15, bending_stiffness=1000.0), samples=40)
    assert soft.amplification == pytest.approx(2.18, rel=0.05)
    assert stiff.amplification == 1.0
    # from the alignment the bend first decays: the growth from the start is far below 1
    assert soft.growth.min() < 1e-3


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--onset-only", "--bending-stiffness", "100"], "--onset-only makes none"),
        (["--onset-only", "--quick"], "--onset-only makes none"),
    ],
)
def test_modes_refuses_runs_with_onset_only(capsys, tmp_path, argv, words):
    out = tmp_path / "never"
    assert main(["modes", *argv, "--out", str(out)]) == 2
    assert words in capsys.readouterr().err
    assert not out.exists()


def test_modes_refuses_an_unknown_mobility(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["modes", "--hydrodynamics", "stokesian", "--onset-only"])
    assert exc.value.code == 2
    assert "free-draining" in capsys.readouterr().err


@pytest.mark.slow
def test_a_short_rpy_chain_has_no_keller_rubinow_rod():
    """N = 8 (eps = d/L = 0.104) is too thick for slender-body theory: the onset is still
    given, its continuum reference is None (null in --json), not an error."""
    o = bk.onset(FiberParams(beads=8), "shear", "rpy")
    assert o.continuum_model == "nonlocal" and o.continuum_bending_stiffness is None
    assert o.critical_bending_stiffness > 0 and "undefined" in o.text()

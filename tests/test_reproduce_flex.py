"""Reduced, asserting versions of ``fibersim reproduce`` fig10-12, table2, table3, figs13-17.

The full runs (20 periods, strain 1000, every cell) belong to ``fibersim reproduce``; their
numbers are in docs/VALIDATION.md. Here every command runs on its quick grid (a few cells,
4-6 periods) into one shared folder, so runs shared between commands are computed once.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

from fibersim.cli.main import main
from fibersim.studies.reproduce import flexible as rf
from fibersim.studies.reproduce import paper_data
from fibersim.studies.reproduce.reading import DEFAULT_READING, Reading


@pytest.fixture(scope="module")
def out_dir(tmp_path_factory):
    return str(tmp_path_factory.mktemp("flex"))


def test_agreement_counts_legible_and_text_cells():
    cells = [
        {"agrees": True, "paper_source": "text"},
        {"agrees": False, "paper_source": "text"},
        {"agrees": True, "paper_source": "scan"},
        {"agrees": None, "paper_source": "x"},
    ]
    assert rf.agreement(cells) == {
        "matching": 2,
        "compared": 3,
        "matching_text": 1,
        "compared_text": 2,
        "cells": 4,
    }


def test_paper_tables_follow_the_papers_prose():
    # Sec. III C 1: k_b* <= 50, simple shear: C0 <= 0.06 smaller, C0 >= 0.1 larger; parabolic:
    # C0 <= 0.1 smaller, C0 >= 0.2 larger; C0 = inf never drifts
    t2 = paper_data.PAPER_TABLE2
    assert len(t2) == 7 * 6 * 2
    assert t2["shear", 0.1, 30.0] == ("larger", "text")
    assert t2["parabolic", 0.1, 30.0] == ("smaller", "text")
    assert t2["shear", 0.06, 10.0] == ("smaller", "text")
    # legible scan fragments at k_b* = 70, 100; the C0 = 0.2 row's are not
    assert t2["shear", 0.5, 70.0] == ("none", "scan")
    assert t2["shear", 0.2, 70.0] == (None, "illegible")
    assert sum(v[0] is not None for v in t2.values()) == 66
    assert all(
        t2[f, math.inf, kb][0] == "none"
        for f in paper_data.FLOWS
        for kb in paper_data.TABLE2_STIFFNESSES
    )
    # Sec. III C 3: C0 = inf is 3C1 for flexible, 3A for stiffer fibers (Figs. 13, 14)
    t3 = paper_data.PAPER_TABLE3
    assert t3[math.inf, 20.0][0] == {"3C1"} and t3[math.inf, 70.0][0] == {"3A"}
    assert t3[0.5, 10.0][0] == {"3C2"} and t3[0.5, 50.0][0] == {"3B"}


def test_period_labels_are_the_last_completed_periods_of_the_per_period_rule():
    # a straight rod turning clockwise in XY, 100 frames per half turn, 9.5 half turns from
    # along X: crossings at half turns 1..9 (the start is none), so (9 - 1) // 2 = 4 periods
    t = np.arange(951.0)
    angle = -math.pi * t / 100.0
    rod = np.stack([np.arange(15.0) - 7.0, np.zeros(15), np.zeros(15)], axis=1)
    frames = np.einsum("tij,nj->tni", _rot_z(angle), rod)
    assert rf.period_labels(t, frames, last=5) == ["rigid"] * 4
    assert rf.period_labels(t, frames, last=2) == ["rigid"] * 2


def _rot_z(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    out = np.zeros((a.size, 3, 3))
    out[:, 0, 0], out[:, 0, 1], out[:, 1, 0], out[:, 1, 1], out[:, 2, 2] = c, -s, s, c, 1.0
    return out


@pytest.mark.slow
def test_table2_quick_matches_the_papers_statements(out_dir):
    numbers = rf.table2(out_dir, quick=True)
    counts = numbers["agreement"]
    by = {(c["orbit_constant"], c["bending_stiffness"]): c for c in numbers["cells"]}
    # the cells the paper's text states at k_b* = 30: C0 = inf none, 0.5 larger, 0.05
    # smaller agree; C0 = 0.1 is the documented disagreement (docs/VALIDATION.md,
    # "Disagreements" 1): the paper's fiber drifts to larger C, ours to smaller C
    for c0, drift in ((math.inf, "none"), (0.5, "larger"), (0.05, "smaller")):
        assert by[c0, 30.0]["drift"] == drift and by[c0, 30.0]["agrees"], by[c0, 30.0]
    assert by[0.1, 30.0]["paper"] == "larger" and by[0.1, 30.0]["paper_source"] == "text"
    assert by[0.1, 30.0]["drift"] == "smaller" and by[0.1, 30.0]["agrees"] is False
    # the scan's C0 = 0.1, k_b* = 70 cell reads "smaller"; ours has not drifted in 6 periods
    assert by[0.1, 70.0]["paper"] == "smaller" and by[0.1, 70.0]["drift"] == "none"
    assert counts["compared_text"] == 4 and counts["matching_text"] == 3, numbers["cells"]
    assert (counts["matching"], counts["compared"], counts["cells"]) == (5, 7, 8)
    # drift rates fall with stiffness (paper: "the drift rate increases with decreasing k_b*")
    assert abs(by[0.5, 30.0]["rate_deg_per_period"]) > abs(by[0.5, 70.0]["rate_deg_per_period"])
    for ext in ("md", "csv", "png"):
        assert os.path.getsize(os.path.join(out_dir, f"table2.{ext}")) > 100
    md = open(os.path.join(out_dir, "table2.md")).read()
    assert f"Agreement: {counts['matching']} / {counts['compared']}" in md


@pytest.mark.slow
def test_rerun_resumes_and_recomputes_nothing(out_dir):
    rf.table2(out_dir, quick=True)  # after the test above: every run is stored
    spec = rf.table2_spec(quick=True)
    stats = json.load(open(os.path.join(out_dir, "runs", spec["folder"], "sweep.json")))["last"]
    assert stats["ran"] == 0 and stats["skipped"] == stats["total"] == 8


@pytest.mark.slow
def test_table3_quick_classes(out_dir):
    numbers = rf.table3(out_dir, quick=True)
    by = {c["bending_stiffness"]: c for c in numbers["cells"] if c["orbit_constant"] == math.inf}
    by_orbit = {(c["orbit_constant"], c["bending_stiffness"]): c for c in numbers["cells"]}
    # C0 = inf: k_b* = 20 pure S-turn (Fig. 14), k_b* = 200 rigid-like (text; table: 3A)
    assert by[20.0]["last_class"] == "3C1", by[20.0]
    assert by[200.0]["last_class"] == "rigid", by[200.0]
    assert len(by[20.0]["late_labels"]) >= 2
    # documented disagreements (docs/VALIDATION.md): at C0 = 0.5 the k_b* = 20 fiber drifts
    # into the XY plane and S-turns there (paper: S-loops, 3C2), and the straight k_b* = 50
    # fiber makes no U-turn (paper: 3B, Fig. 16)
    cell = by_orbit[0.5, 20.0]
    assert cell["paper"] == ["3C2"] and cell["headline_class"] == "3C1"
    assert by_orbit[0.5, 50.0]["paper"] == ["3B"]
    assert "3B" not in by_orbit[0.5, 50.0]["late_labels"]  # an S-loop (3C2) here
    assert numbers["agreement"] == {"matching": 3, "compared": 5, "cells": 6}
    # without the cells read leniently ((inf, 50), (inf, 200) here)
    assert numbers["agreement_independent"] == {"matching": 1, "compared": 3}
    assert "Independent of calibration: 1 / 3" in open(os.path.join(out_dir, "table3.md")).read()


@pytest.mark.slow
def test_figs13_17_quick_draws_the_parabolic_s_turn(out_dir):
    numbers = rf.figs13_17(out_dir, quick=True)
    # the quick grid holds only Fig. 14's case (parabolic, C0 = 0.5, k_b* = 20): pure S-turn
    assert numbers["fig14"]["paper"] == "3C1"
    assert numbers["fig14"]["ours"] == "3C1", numbers["fig14"]
    assert numbers["fig14"]["ends_turned_deg"] > 140.0
    assert os.path.getsize(os.path.join(out_dir, "fig14.png")) > 1000
    assert os.path.getsize(os.path.join(out_dir, "classes.png")) > 1000  # rigid and 3C1 here


@pytest.mark.slow
def test_fig10_quick_drifts_to_the_xy_plane_and_to_z(out_dir):
    numbers = rf.fig10(out_dir, quick=True)
    # paper Fig. 10: C0 = 0.2 (k_b* = 30) towards the XY plane, C0 = 0.05 (20) towards Z
    large, small = numbers["C0=0.2,kb=30"], numbers["C0=0.05,kb=20"]
    assert large["drift"] == "larger" and small["drift"] == "smaller"
    assert large["rock_angle_last_deg"] > large["rock_angle_first_deg"] + 1.0
    assert small["rock_angle_last_deg"] < small["rock_angle_first_deg"] - 1.0
    rows = open(os.path.join(out_dir, "fig10.csv")).read().splitlines()[1:]
    norms = [math.dist((0, 0, 0), tuple(map(float, r.split(",")[3:6]))) for r in rows[:50]]
    assert max(abs(n - 1.0) for n in norms) < 1e-9  # unit end-to-end vectors


@pytest.mark.slow
def test_fig11_fig12_quick_periods_fall_below_rigid(out_dir):
    f11 = rf.fig11(out_dir, quick=True)
    # the stiff reference does not drift (paper: < 0.28 deg in 10 periods at k_b* = 2500)
    assert f11["shear C0=0.1"][2500.0]["drift"] == "none"
    f12 = rf.fig12(out_dir, quick=True)
    late, rigid = f12["inf_late_periods"]["shear"], f12["rigid_period"]
    # k_b* = 2500 follows the closed-form rigid period (3e-6 already at rtol 1e-5,
    # docs/VALIDATION.md; these runs use 1e-6)
    assert late[2500.0] == pytest.approx(rigid, rel=1e-4)
    # paper Fig. 12: at C = inf flexible fibers rotate faster than rigid ones (bent in XY)
    assert late[30.0] < 0.97 * rigid


@pytest.mark.slow
def test_cli_names_and_quick_run(out_dir, capsys):
    assert main(["reproduce", "fig99", "--out", out_dir]) == 2
    err = capsys.readouterr().err
    assert "table2" in err and "figs13-17" in err and "sensitivity" in err
    assert main(["reproduce", "table3", "--quick", "--out", out_dir]) == 0
    assert "wrote table3" in capsys.readouterr().err


@pytest.mark.slow
def test_sensitivity_quick_compares_readings(out_dir):
    readings = (DEFAULT_READING, Reading(c0_mapping="equivalent"))
    results = rf.sensitivity(out_dir, quick=True, readings=readings)
    assert set(results) == {"default", "equivalent"}
    # the default reading's Table II count is the one table2 reports for the same runs
    assert results["default"]["table2"] == rf.table2(out_dir, quick=True)["agreement"]
    # the mapping only moves finite-C0 start angles: both readings agree with the paper's
    # text cells of the quick grid but the documented C0 = 0.1 one (3 of 4)
    for r in results.values():
        assert (r["table2"]["matching_text"], r["table2"]["compared_text"]) == (3, 4)
    md = open(os.path.join(out_dir, "sensitivity.md")).read()
    assert "| default |" in md and "| equivalent |" in md


@pytest.mark.slow
def test_cli_reading_options(out_dir, capsys):
    # the equivalent reading's quick Table II (its runs are shared with the sensitivity test)
    assert (
        main(["reproduce", "table2", "--quick", "--c0-mapping", "equivalent", "--out", out_dir])
        == 0
    )
    assert "reading: equivalent" in open(os.path.join(out_dir, "table2.md")).read()
    capsys.readouterr()
    assert main(["reproduce", "fig4", "--rtol", "1e-5", "--out", out_dir]) == 2
    assert "fig4 takes no reading options" in capsys.readouterr().err
    assert main(["reproduce", "table2", "--rtol", "5", "--out", out_dir]) == 2
    assert "rtol must be in" in capsys.readouterr().err

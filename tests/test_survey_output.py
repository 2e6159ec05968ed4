"""The classifier survey's written output (``python -m fibersim.studies.survey --out``)."""

from __future__ import annotations

import csv
import math

import pytest

from fibersim.studies import survey


def _row(c0, kb, label, confidence, drift, rate):
    return {
        "C0": c0,
        "k_b": kb,
        "status": "ok",
        "method": "ros34pw2",
        "wall_time_s": 0.5,
        "label": label,
        "confidence": confidence,
        "drift": drift,
        "drift_rate_deg_per_period": rate,
    }


ROWS = [
    _row(math.inf, 10.0, "3C1", 1.0, "none", -0.004),
    _row(math.inf, 20.0, "3A", 0.7412, "none", 0.001),
    _row(0.1, 10.0, None, 0.0, "smaller", -2.514),
    _row(0.1, 20.0, "rigid", 0.99, "larger", 0.061),
]


def test_the_markdown_holds_the_class_table_and_the_drift_of_each_orbit_constant():
    text = survey.survey_markdown(ROWS, 10.0)
    assert "| C0 \\ k_b* | 10 | 20 |" in text
    # confidence shown only below 1, and never for an undecided run (None: 0 by definition)
    assert "| inf | 3C1 | 3A (0.74) |" in text
    assert "| 0.1 | None | rigid (0.99) |" in text
    assert "- C0 = inf: none for k_b* 10, 20 (-0.00, +0.00)" in text
    assert "- C0 = 0.1: larger for k_b* 20 (+0.06); smaller for k_b* 10 (-2.51)" in text
    assert "rtol 1e-4, atol 1e-8" in text and "method auto (ros34pw2)" in text
    assert "Wall time of the runs: 2.0 s." in text
    assert "- largest symmetric_fraction: none" in text  # the rows hold no features


def test_the_markdown_states_the_largest_of_the_features_the_docs_bound():
    rows = [
        {**r, "symmetric_fraction": 0.001 * i, "half_travel_span": 0.0} for i, r in enumerate(ROWS)
    ]
    text = survey.survey_markdown(rows, 10.0)
    assert "- largest symmetric_fraction: 0.003" in text
    assert "- largest half_travel_span: 0.000" in text


def test_write_survey_writes_both_files(tmp_path):
    survey.write_survey(ROWS, 10.0, str(tmp_path))
    assert (tmp_path / "survey.md").read_text() == survey.survey_markdown(ROWS, 10.0)
    rows = list(csv.DictReader((tmp_path / "survey.csv").open()))
    assert [r["label"] for r in rows] == ["3C1", "3A", "", "rigid"]
    assert float(rows[2]["drift_rate_deg_per_period"]) == -2.514


def test_bad_periods_name_the_parameter(capsys):
    with pytest.raises(SystemExit) as exc:
        survey.main(["1"])
    assert exc.value.code == 2
    assert "periods must be in [3, 1000], got 1" in capsys.readouterr().err

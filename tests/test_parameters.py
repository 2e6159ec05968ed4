"""The parameter table (``fibersim.parameters.TABLE``) is the one declaration: the command
line, ``RunConfig``, the sweeps, the app and docs/CLI.md all agree with it.

The defaults are read from the parsers, the dataclasses, the sweep module and
``AppSettings`` themselves (not from the table), so a default written by hand anywhere
makes a test fail.
"""

from __future__ import annotations

import math
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest

from fibersim.parameters import (
    ACCURACY_PRESETS,
    BY_NAME,
    DEFAULT_ACCURACY,
    MARK_BEGIN,
    MARK_END,
    TABLE,
    markdown_table,
)
from fibersim.params import FiberParams, FlowParams, ModelParams, WallParams
from fibersim.simulate import RunConfig
from fibersim.simulate.config import run_config_from_flat

ROOT = Path(__file__).resolve().parents[1]

APP_OWN_STARTS = {"orbit_constant": 1.0, "wall_distance": 9.0, "wall_shift": 0.05}
"""The app's start case differs from the run defaults on purpose: the rigid Jeffery orbit at
C0 = 1 (not inf) and, when the wall is switched on, the paper's third wall treatment
(delta_shift = 0.05) with the fiber 9 diameters from it. Every other setting must agree."""


def _same(a, b) -> bool:
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple, np.ndarray)) or isinstance(b, (list, tuple, np.ndarray)):
        x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        if x.ndim == 0 or y.ndim == 0:  # a scalar against a per-joint array
            x, y = np.broadcast_arrays(x, y)
        return np.array_equal(x, y)
    return a == b or (
        isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b)
    )


def _cli_config(argv: list[str]) -> RunConfig:
    from fibersim.cli.main import build_parser
    from fibersim.cli.simulate import _run_config

    return _run_config(build_parser().parse_args(["simulate", *argv]))


# --- one default everywhere -----------------------------------------------------------------


def test_command_line_and_runconfig_agree_on_every_default():
    """``fibersim simulate`` with no option is ``RunConfig(periods=2)``: the measured standard
    tolerance (``ACCURACY_PRESETS``), atol = rtol / 100."""
    cli, api = _cli_config([]).to_dict(), RunConfig(periods=2.0).to_dict()
    assert _same(cli, api), {k: (cli[k], api[k]) for k in cli if not _same(cli[k], api[k])}
    assert api["rtol"] == ACCURACY_PRESETS[DEFAULT_ACCURACY] == ACCURACY_PRESETS["standard"]
    assert api["atol"] == pytest.approx(api["rtol"] / 100, rel=1e-15)


def test_app_display_runs_the_one_default_tolerance():
    """The app's display integrates at ``RunConfig``'s default ``rtol`` and ``atol``."""
    from app.presets import AppSettings
    from app.sim import display_method

    method, rtol, atol = display_method(AppSettings())
    api = RunConfig(periods=2.0)
    assert (rtol, atol) == (api.rtol, api.atol)


def test_accuracy_presets_set_the_tolerance_on_the_command_line():
    """``--accuracy NAME`` is the preset's rtol (atol = rtol / 100); with ``--rtol`` or a
    fixed-step method it is refused with the options named."""
    for name, rtol in ACCURACY_PRESETS.items():
        cfg = _cli_config(["--accuracy", name])
        assert cfg.rtol == rtol and cfg.atol == pytest.approx(rtol / 100, rel=1e-15)
    assert ACCURACY_PRESETS["orbit"] < ACCURACY_PRESETS["standard"]
    with pytest.raises(ValueError, match="--rtol or --accuracy"):
        _cli_config(["--accuracy", "orbit", "--rtol", "1e-6"])
    with pytest.raises(ValueError, match="--accuracy only acts with an adaptive method"):
        _cli_config(["--accuracy", "orbit", "--method", "euler", "--dt", "1e-3"])


def test_command_line_and_runconfig_agree_on_atol_when_rtol_is_given():
    cli = _cli_config(["--rtol", "1e-8"])
    assert cli.atol == RunConfig(periods=2.0, rtol=1e-8).atol == pytest.approx(1e-10)


def test_sweep_and_runconfig_agree_on_every_default():
    from fibersim.studies import sweep

    swept = sweep.build_config({**sweep.SWEEP_DEFAULTS, "periods": 2.0}).to_dict()
    api = RunConfig(periods=2.0).to_dict()
    assert _same(swept, api), {k: (swept[k], api[k]) for k in api if not _same(swept[k], api[k])}


def test_model_dataclasses_take_the_command_lines_defaults():
    model = _cli_config([]).model
    assert _same(
        model.to_dict(),
        ModelParams(fiber=FiberParams(), flow=FlowParams(), wall=WallParams()).to_dict(),
    )


def test_app_and_runconfig_agree_on_every_default_but_its_declared_start_case():
    from app.presets import CONTROLS, AppSettings

    app = AppSettings()
    defaults = RunConfig(periods=2.0)
    differing = {}
    for setting, p in CONTROLS.items():
        value = getattr(app, setting)
        if p.degrees:
            value = math.radians(value)
        section = {
            "fiber": defaults.model.fiber,
            "flow": defaults.model.flow,
            "wall": defaults.model.wall,
            "model": defaults.model,
            "run": defaults,
        }[p.section]
        expected = getattr(section, p.field)
        if not _same(value, expected):
            differing[setting] = value
    assert differing == APP_OWN_STARTS


def test_app_settings_fields_are_the_tables_controls():
    from app.presets import CONTROLS, LIVE_FIELDS, RESTART_FIELDS, AppSettings

    assert {f.name for f in fields(AppSettings)} == set(CONTROLS) | {"speed"}
    assert sorted(LIVE_FIELDS + RESTART_FIELDS) == sorted(CONTROLS)
    for f in fields(AppSettings):
        if f.name in CONTROLS:
            assert f.type == CONTROLS[f.name].type.__name__, f.name


def test_app_beads_have_one_range():
    """The slider's 2..60 is what ``AppSettings`` accepts (it took 200 before)."""
    from app.presets import GUI_RANGES, AppSettings

    assert GUI_RANGES["beads"] == (2, 60)
    assert AppSettings(beads=60).beads == 60
    with pytest.raises(ValueError, match=r"beads \(N\) must be between 2 and 60"):
        AppSettings(beads=61)


def test_curvature_slider_of_the_studies_is_the_tables():
    from app.presets import CONTROLS
    from fibersim.studies.cases import CURVATURE_SLIDER_DEG

    c = CONTROLS["curvature"].app
    assert (c.low, c.high, c.step) == CURVATURE_SLIDER_DEG


# --- ranges: the table's are the ones the dataclasses enforce -------------------------------


def _config(name: str, value):
    values = {name: value}
    if name not in ("periods", "time"):
        values["periods"] = 1.0
    if name == "velocity_gradient":
        values.update(flow="linear", periods=None, time=1.0)
        value = [value, 0, 0, 0, -value, 0, 0, 0, 0]
        values[name] = value
    return run_config_from_flat(values)


RANGED = [
    p
    for p in TABLE
    if p.type is float
    and (p.low is not None or p.high is not None)
    and p.name not in ("wall_distance",)
]  # wall_distance: (0, H], H per run


@pytest.mark.parametrize("p", RANGED, ids=lambda p: p.name)
def test_the_declared_range_is_the_enforced_one(p):
    """At a closed end the value is taken; just beyond either end it is refused, and the
    message names the parameter."""
    for end, inward, is_open in ((p.low, math.inf, p.low_open), (p.high, -math.inf, p.high_open)):
        if end is None:
            continue
        beyond = np.nextafter(end, -inward) if end != 0 else -1e-12
        if end == 0 and inward < 0:
            beyond = 1e-12
        with pytest.raises(ValueError, match=p.name):
            _config(p.name, float(beyond))
        if is_open:
            with pytest.raises(ValueError, match=p.name):
                _config(p.name, float(end))
        else:
            _config(p.name, float(end))


def test_unknown_flat_name_is_refused_with_the_valid_ones():
    with pytest.raises(ValueError, match=r"unknown parameter 'bead'.*beads"):
        run_config_from_flat({"bead": 3, "periods": 1.0})


def test_flat_mapper_builds_what_the_dataclasses_build():
    """Independent construction of the same run: fields by hand against names by the table."""
    cfg = run_config_from_flat(
        {
            "beads": 7,
            "kappa1": 0.2,
            "bending_stiffness": 30.0,
            "wall": True,
            "wall_shift": 0.05,
            "orbit_constant": 0.5,
            "time": 3.0,
            "intrinsic_curvature": 0.01,
            "rtol": 1e-4,
        }
    )
    fiber = FiberParams(beads=7, kappa1=0.2, bending_stiffness=30.0, intrinsic_curvature=0.01)
    by_hand = RunConfig(
        model=ModelParams(
            fiber=fiber,
            flow=FlowParams(channel_height=50.0),
            wall=WallParams(enabled=True, shift=0.05),
        ),
        orbit_constant=0.5,
        time=3.0,
        rtol=1e-4,
        atol=1e-4 * 1e-2,
    )
    assert _same(cfg.to_dict(), by_hand.to_dict())


# --- the command line and the docs ------------------------------------------------------------


def test_method_choices_are_the_registry_and_auto(capsys):
    from fibersim.cli.main import main
    from fibersim.integrators import REGISTRY

    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    listed = text.split("--method M ")[-1].split(" (auto)")[0].split("), ")[-1]
    assert listed.split(", ") == ["auto", *REGISTRY]


def test_every_command_line_parameter_is_an_option_with_the_tables_default():
    from fibersim.cli.main import build_parser
    from fibersim.cli.simulate import NOT_GIVEN

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices["simulate"]
    options = {a.option_strings[0]: a for a in sub._actions if a.option_strings}
    for p in TABLE:
        if not p.cli or p.name in ("kappa1", "kappa2"):
            continue
        assert p.flag in options, p.flag
        action = options[p.flag]
        if p.name in NOT_GIVEN:  # None on the command line: "not given" (then the default)
            assert action.default is None, p.name
        elif p.name != "periods":
            expected = math.degrees(p.default) if p.degrees and p.default is not None else p.default
            assert action.default == expected, p.name
    assert options["--kappa"].default == (BY_NAME["kappa1"].default, BY_NAME["kappa2"].default)


def test_docs_parameter_block_is_the_generated_one():
    from fibersim.cli.options import METHOD_CHOICES

    text = (ROOT / "docs" / "CLI.md").read_text()
    block = text[text.index(MARK_BEGIN) + len(MARK_BEGIN) : text.index(MARK_END)]
    assert block == "\n" + markdown_table(METHOD_CHOICES), (
        "docs/CLI.md's parameter block is stale: regenerate it from "
        "fibersim.parameters.markdown_table (see this test)"
    )


# --- the app's widgets are the table's --------------------------------------------------------


def test_every_app_control_is_a_widget_with_the_tables_label_range_and_start(tmp_path):
    import viser

    from app.controls import LABELS
    from app.presets import CONTROLS, AppSettings
    from app.server import FiberApp

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    app = FiberApp(server, AppSettings(), export_dir=tmp_path / "exports")
    try:
        controls = app.controls
        inputs = controls.inputs()
        for setting, p in CONTROLS.items():
            c = p.app
            handle = getattr(controls, c.handle)
            assert handle in inputs, setting  # disabled in a read-only view
            assert handle.label == c.label == LABELS[c.handle]
            assert handle.hint == c.hint
            if c.widget == "slider":
                assert (handle.min, handle.max, handle.step) == (c.low, c.high, c.step)
                shown = round(getattr(AppSettings(), setting), c.digits or 12)
                assert handle.value == pytest.approx(shown)
            if c.widget == "log-slider":
                assert (10**handle.min, 10**handle.max) == pytest.approx((c.low, c.high))
            if c.widget == "dropdown":
                assert tuple(handle.options) == tuple(label for label, _ in c.choices)
            if c.handle2:
                assert getattr(controls, c.handle2).label == c.label2
    finally:
        app.stop()
        server.stop()

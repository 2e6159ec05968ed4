"""Parameter sweeps: a spec file -> one run per grid point -> one table (docs/SWEEPS.md).

A spec (TOML, or YAML when pyyaml is installed) names fixed parameters, axes to
vary and the duration; ``expand`` turns it into the Cartesian product of the axes,
one run dict per grid point, each identified by a stable hash of its parameters
(``run_id``). ``run_sweep`` executes the runs that are not finished yet on local
processes or on a Dask cluster and assembles the table.

Durability: the client (this process) writes one small JSON file per finished run
to ``DIR/runs/<run_id>.json`` (temporary name, then ``os.replace``), plus the H5MD
trajectory to ``DIR/trajectories/<run_id>.h5`` when asked. The workers only compute
and return their record, so Dask workers need no shared file system, and an
interrupted or killed sweep loses only the runs in flight; rerunning the same spec
skips every run whose file exists. The table (``DIR/results.parquet``, or
``results.csv`` without pyarrow) is rebuilt from the per-run files at the end.

Parameter names are those of ``RunConfig``, ``FiberParams``, ``FlowParams`` and
``WallParams``; the flow kind, the wall switch and the wall's fields take the
command line's names (``flow``, ``wall``, ``wall_hydrodynamics``, ``wall_shift``,
``wall_roughness``).
Angles (``theta0``, ``phi0``, ``init_bend``, ``init_twist``) are radians, as in
``RunConfig``.
"""

from __future__ import annotations

import csv
import difflib
import hashlib
import itertools
import json
import math
import multiprocessing
import os
import signal
import socket
import sys
import tempfile
import time
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from fibersim._version import __version__
from fibersim.io import atomic
from fibersim.io.jsonsafe import from_json_safe, to_json_safe
from fibersim.io.outpath import OutputWriteError, describe_os_error
from fibersim.params import BOOL_PARAMETERS, INT_PARAMETERS, PARAMETERS, STR_PARAMETERS
from fibersim.science.classify import DRIFT_THRESHOLD_DEG, drift

# --------------------------------------------------------------------------------------------
# Parameter names
# --------------------------------------------------------------------------------------------

ALIASES: dict[str, str] = {"kind": "flow", "enabled": "wall", "hydrodynamics": "wall_hydrodynamics",
                           "shift": "wall_shift", "roughness": "wall_roughness"}
for _name, (_section, _field) in PARAMETERS.items():
    ALIASES[f"{_section}.{_field}"] = _name

INTEGRATOR_KEYS = frozenset({"method", "dt", "rtol", "atol", "save_every", "check_stability"})

SWEEP_DEFAULTS: dict[str, Any] = {"method": "auto", "rtol": 1e-5}
"""Defaults a sweep applies on top of ``RunConfig``'s (the command line's): ``atol``
defaults to ``rtol / 100`` when not given."""

RECORD_MODES = ("summary", "trajectory")
SPEC_KEYS = frozenset({"name", "description", "record", "periods", "time", "fixed", "axes",
                       "integrator", "drift_threshold_deg"})
RANGE_KEYS = frozenset({"start", "stop", "num", "log"})

# The table's ``drift`` is the run's own (fibersim.science.classify.drift, docs/CLASSIFY.md);
# a spec's ``drift_threshold_deg`` other than DRIFT_THRESHOLD_DEG re-decides it from the
# stored rock angles with that threshold (time axis: crossing k at k/2 periods).

FINISHED_STATUSES = frozenset({"ok", "unstable", "failed", "invalid"})
"""Statuses whose per-run file counts as finished: a rerun skips them. ``error``
(an unexpected exception or a lost worker) is retried; ``interrupted`` is never stored."""

SCHEMA_VERSION = 1


def canonical_name(name: str) -> str:
    """The canonical parameter name for ``name`` (or an alias); ValueError if unknown."""
    if name in PARAMETERS:
        return name
    if name in ALIASES:
        return ALIASES[name]
    close = difflib.get_close_matches(name, list(PARAMETERS) + list(ALIASES), n=3)
    hint = f" (did you mean {', '.join(close)}?)" if close else ""
    raise ValueError(f"unknown parameter {name!r}{hint}; valid parameters: "
                     f"{', '.join(PARAMETERS)}")


def _normalize_number(value: Any) -> Any:
    if isinstance(value, bool):
        return value  # left for RunConfig to reject with its own message
    if isinstance(value, (int, float, np.integer, np.floating)):
        return float(value)
    if isinstance(value, str):
        try:
            return float(value)  # "inf" (YAML and JSON have no inf literal of TOML's kind)
        except ValueError:
            return value
    if isinstance(value, (list, tuple)):
        return [_normalize_number(v) for v in value]
    return value


def normalize_value(name: str, value: Any) -> Any:
    """One parameter value in its canonical JSON-able form (so equal values hash equally).

    Numbers become floats (``10`` and ``10.0`` are the same run), ``beads`` an int,
    ``"inf"`` the float infinity. Values of the wrong type are left as they are:
    ``RunConfig`` rejects them when the run starts, and that run is recorded as
    ``invalid`` without stopping the others.
    """
    if name in INT_PARAMETERS:
        if isinstance(value, float) and value.is_integer():
            return int(value)
        return value
    if name in BOOL_PARAMETERS or name in STR_PARAMETERS:
        return value
    return _normalize_number(value)


# --------------------------------------------------------------------------------------------
# Spec: load, validate, expand
# --------------------------------------------------------------------------------------------

def load_spec(path: str | os.PathLike) -> Spec:
    """Read and validate a sweep spec (``.toml``; ``.yaml``/``.yml`` with pyyaml).

    Returns
    -------
    dict
        The validated spec (see ``validate_spec``), with ``source`` set to the path.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"spec file {str(path)!r} does not exist")
    suffix = path.suffix.lower()
    if suffix == ".toml":
        import tomllib

        try:
            raw = tomllib.loads(path.read_text())
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"spec {str(path)!r} is not valid TOML: {exc}") from None
    elif suffix in (".yaml", ".yml"):
        try:
            import yaml
        except ImportError:
            raise ValueError("YAML specs need pyyaml (pip install pyyaml); "
                             "or write the spec in TOML") from None
        try:
            raw = yaml.safe_load(path.read_text())
        except yaml.YAMLError as exc:
            raise ValueError(f"spec {str(path)!r} is not valid YAML: {exc}") from None
    else:
        raise ValueError(f"spec must be a .toml (or .yaml/.yml) file, got {str(path)!r}")
    spec = validate_spec(raw)
    spec["source"] = str(path)
    if not spec["name"]:
        spec["name"] = path.stem
    return spec


def _axis_values(name: str, axis: Any) -> list[Any]:
    """An axis as a list: a list as given, or a range table ``{start, stop, num, log}``."""
    if isinstance(axis, dict):
        unknown = set(axis) - RANGE_KEYS
        if unknown or not {"start", "stop", "num"} <= set(axis):
            raise ValueError(f"axis {name!r}: a range needs start, stop and num (and optionally "
                             f"log = true), got keys {sorted(axis)}")
        num = axis["num"]
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise ValueError(f"axis {name!r}: num must be an integer >= 1, got {num!r}")
        try:
            start, stop = float(axis["start"]), float(axis["stop"])
        except (TypeError, ValueError):
            raise ValueError(f"axis {name!r}: start and stop must be numbers") from None
        if not (math.isfinite(start) and math.isfinite(stop)):
            raise ValueError(f"axis {name!r}: start and stop must be finite")
        log = axis.get("log", False)
        if not isinstance(log, bool):
            raise ValueError(f"axis {name!r}: log must be true or false, got {log!r}")
        if log:
            if start <= 0 or stop <= 0:
                raise ValueError(f"axis {name!r}: a log range needs start > 0 and stop > 0")
            values = np.geomspace(start, stop, num)
        else:
            values = np.linspace(start, stop, num)
        if name in INT_PARAMETERS:
            return sorted({int(round(v)) for v in values})
        return [float(v) for v in values]
    if isinstance(axis, (list, tuple)):
        if not axis:
            raise ValueError(f"axis {name!r} is empty; give at least one value")
        return list(axis)
    raise ValueError(f"axis {name!r} must be a list of values or a range table "
                     f"{{start, stop, num, log}}, got {axis!r}")


class Spec(dict):
    """A validated spec (what ``validate_spec`` returns; a plain dict otherwise)."""


def validate_spec(raw: Any) -> Spec:
    """Check a spec's structure and names, and return it normalized.

    Spec-level mistakes (unknown keys or parameter names, an empty axis, no
    duration) raise ``ValueError``: they concern every run. Bad parameter *values*
    do not: each run validates its own, and a bad one is recorded as ``invalid``.

    Returns
    -------
    dict
        ``{"name", "description", "record", "fixed", "axes", "drift_threshold_deg"}``
        with canonical parameter names; ``fixed`` includes the duration and the
        integrator settings, ``axes`` maps names to value lists (spec order).
    """
    if not isinstance(raw, dict):
        raise ValueError("a spec must be a table of keys (name, record, periods or time, "
                         "[fixed], [integrator], [axes])")
    unknown = set(raw) - SPEC_KEYS
    if unknown:
        raise ValueError(f"unknown spec key(s) {sorted(unknown)}; valid keys: "
                         f"{sorted(SPEC_KEYS)}")
    record = raw.get("record", "summary")
    if record not in RECORD_MODES:
        raise ValueError(f"record must be one of {RECORD_MODES}, got {record!r}")
    threshold = raw.get("drift_threshold_deg", DRIFT_THRESHOLD_DEG)
    if (isinstance(threshold, bool) or not isinstance(threshold, (int, float))
            or not math.isfinite(threshold) or threshold < 0):
        raise ValueError(f"drift_threshold_deg must be a number in [0, inf), got {threshold!r}")

    fixed: dict[str, Any] = {}

    def put(key: str, value: Any, where: str) -> None:
        name = canonical_name(key)
        if name in fixed:
            raise ValueError(f"parameter {name!r} is given twice ({where})")
        fixed[name] = normalize_value(name, value)

    for section in ("fixed", "integrator", "axes"):
        if section in raw and not isinstance(raw[section], dict):
            raise ValueError(f"[{section}] must be a table of parameter = value")
    for key in ("periods", "time"):
        if key in raw:
            put(key, raw[key], "top level")
    for key, value in raw.get("integrator", {}).items():
        if canonical_name(key) not in INTEGRATOR_KEYS:
            raise ValueError(f"[integrator] takes {sorted(INTEGRATOR_KEYS)}, got {key!r}; "
                             "put model parameters in [fixed]")
        put(key, value, "[integrator]")
    for key, value in raw.get("fixed", {}).items():
        put(key, value, "[fixed]")
    axes: dict[str, list[Any]] = {}
    for key, axis in raw.get("axes", {}).items():
        name = canonical_name(key)
        if name in fixed or name in axes:
            raise ValueError(f"parameter {name!r} is both fixed and an axis (or given twice)")
        axes[name] = [normalize_value(name, v) for v in _axis_values(name, axis)]
    has = set(fixed) | set(axes)
    if not ({"periods", "time"} & has):
        raise ValueError("the spec needs a duration: periods (rigid Jeffery periods) or time")
    if {"periods", "time"} <= has:
        raise ValueError("give exactly one of periods and time (as a fixed value or an axis)")
    name = raw.get("name", "")
    if not isinstance(name, str):
        raise ValueError(f"name must be a string, got {name!r}")
    return Spec(name=name, description=str(raw.get("description", "")), record=record,
                fixed=fixed, axes=axes, drift_threshold_deg=float(threshold))


def _as_spec(spec: dict[str, Any] | str | os.PathLike) -> Spec:
    if isinstance(spec, (str, os.PathLike)):
        return load_spec(spec)
    if isinstance(spec, Spec):
        return spec
    return validate_spec(spec)


def _canonical_json(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True)


def run_id(params: dict[str, Any]) -> str:
    """Stable identifier of a run: a hash of its (canonical) parameters.

    The hash covers the parameters only, not the fibersim version or what is
    recorded: rerunning the same grid after an upgrade reuses the finished runs
    (delete ``DIR/runs`` to recompute), and each record states its version.
    """
    canonical = {canonical_name(k): normalize_value(canonical_name(k), v)
                 for k, v in params.items()}
    payload = _canonical_json({"schema": SCHEMA_VERSION, "params": canonical})
    return hashlib.sha256(payload.encode()).hexdigest()[:16]


def expand(spec: dict[str, Any] | str | os.PathLike) -> list[dict[str, Any]]:
    """The runs of a spec: the Cartesian product of its axes, in spec order.

    The first axis varies slowest. Grid points that give identical parameters
    (for example a repeated value) are one run.

    Returns
    -------
    list of dict
        ``{"run_id": str, "index": int, "params": dict}`` per run; ``params``
        holds the sweep defaults, the fixed parameters and this point's axis values.
    """
    spec = _as_spec(spec)
    names = list(spec["axes"])
    grids = [spec["axes"][n] for n in names]
    runs: list[dict[str, Any]] = []
    seen: set[str] = set()
    for point in itertools.product(*grids):
        params = dict(SWEEP_DEFAULTS)
        params.update(spec["fixed"])
        params.update(zip(names, point))
        rid = run_id(params)
        if rid in seen:
            continue
        seen.add(rid)
        runs.append({"run_id": rid, "index": len(runs), "params": params})
    return runs


# --------------------------------------------------------------------------------------------
# One run (executed on a worker)
# --------------------------------------------------------------------------------------------

def build_config(params: dict[str, Any]):
    """The ``RunConfig`` of one run's parameters (ValueError for bad values).

    Without ``channel_height``, a wall run gets H = 50 and an unbounded one H = 25
    (the paper's and the command line's defaults); ``atol`` defaults to ``rtol/100``.
    """
    from fibersim.params import (
        FiberParams,
        FlowParams,
        ModelParams,
        WallParams,
        default_channel_height,
    )
    from fibersim.simulate import RunConfig

    parts: dict[str, dict[str, Any]] = {"fiber": {}, "flow": {}, "wall": {}, "model": {},
                                        "run": {}}
    for name, value in params.items():
        section, field = PARAMETERS[canonical_name(name)]
        parts[section][field] = value
    if "channel_height" not in parts["flow"]:
        parts["flow"]["channel_height"] = default_channel_height(bool(parts["wall"].get("enabled")))
    run_kw = parts["run"]
    if "atol" not in run_kw and isinstance(run_kw.get("rtol"), float):
        run_kw["atol"] = run_kw["rtol"] * 1e-2
    model = ModelParams(fiber=FiberParams(**parts["fiber"]), flow=FlowParams(**parts["flow"]),
                        wall=WallParams(**parts["wall"]), **parts["model"])
    return RunConfig(model=model, **run_kw)


def resolved_parameters(config) -> dict[str, Any]:
    """Every parameter of a ``RunConfig`` under its canonical name (table columns).

    Per-joint arrays that are uniform become one number, others a JSON list.
    """
    d = config.to_dict()
    sections = {"fiber": d["model"]["fiber"], "flow": d["model"]["flow"],
                "wall": d["model"]["wall"], "model": d["model"], "run": d}
    out: dict[str, Any] = {}
    for name, (section, field) in PARAMETERS.items():
        value = sections[section][field]
        if name == "velocity_gradient" and value is not None:
            value = json.dumps(value)  # a 3x3 gradient, never collapsed like per-joint values
        elif isinstance(value, list):
            value = value[0] if value and all(v == value[0] for v in value) else json.dumps(value)
        out[name] = value
    return out


def execute_run(run: dict[str, Any], record: str = "summary") -> dict[str, Any]:
    """Run one grid point and return its record (never raises for a bad run).

    Executed on the worker (a local process or a Dask worker); it writes no file.
    With ``record="trajectory"`` the H5MD file's bytes travel back in the record
    (key ``trajectory_bytes``) and the client stores them.

    Returns
    -------
    dict
        ``run_id``, ``index``, ``params``, ``status`` ("ok", "unstable", "failed",
        "interrupted", "invalid" for a bad parameter, "error" for anything
        unexpected), ``message``, ``wall_time_s``, ``cpu_time_s``, ``resolved`` parameters,
        ``summary`` (``SimulationResult.summary()``), ``host``, ``pid``.
    """
    from fibersim.simulate import run as simulate_run

    rec: dict[str, Any] = {"run_id": run["run_id"], "index": run["index"],
                           "params": run["params"], "fibersim_version": __version__,
                           "host": socket.gethostname(), "pid": os.getpid(),
                           "status": "error", "message": "", "wall_time_s": 0.0,
                           "resolved": None, "summary": None}
    start = time.perf_counter()
    cpu_start = time.process_time()  # CPU seconds: the run's cost however loaded the host is
    try:
        config = build_config(from_json_safe(run["params"]))
        rec["resolved"] = to_json_safe(resolved_parameters(config), nonfinite="string")
        result = simulate_run(config)
    except ValueError as exc:  # a bad parameter value (or a duration that cannot be set)
        rec.update(status="invalid", message=str(exc),
                   wall_time_s=time.perf_counter() - start)
        return rec
    except Exception as exc:  # noqa: BLE001 - recorded, the sweep goes on
        rec.update(status="error", message=f"{type(exc).__name__}: {exc}",
                   wall_time_s=time.perf_counter() - start)
        return rec
    rec.update(status=result.status, message=result.message, wall_time_s=result.wall_time,
               cpu_time_s=time.process_time() - cpu_start,
               summary=to_json_safe(result.summary(), nonfinite="string"))
    if record == "trajectory" and result.status != "interrupted":
        from fibersim.io.h5md import write_trajectory

        fd, tmp = tempfile.mkstemp(prefix="fibersim-", suffix=".h5")
        os.close(fd)
        try:
            write_trajectory(tmp, result, extra={"run_id": run["run_id"]})
            rec["trajectory_bytes"] = Path(tmp).read_bytes()
        finally:
            os.remove(tmp)
    return rec


# --------------------------------------------------------------------------------------------
# Storage and the table
# --------------------------------------------------------------------------------------------

def _write_json_atomic(path: Path, obj: Any) -> None:
    atomic.write_bytes(path, (json.dumps(obj, indent=1, sort_keys=True) + "\n").encode())


def store_record(out_dir: Path, rec: dict[str, Any]) -> None:
    """Persist one finished run: trajectory first, then its JSON (the 'finished' mark)."""
    rec = dict(rec)
    data = rec.pop("trajectory_bytes", None)
    if data is not None:
        rel = f"trajectories/{rec['run_id']}.h5"
        atomic.write_bytes(out_dir / rel, data)
        rec["trajectory"] = rel
    rec["finished_at"] = time.time()
    _write_json_atomic(out_dir / "runs" / f"{rec['run_id']}.json", rec)


def load_record(out_dir: Path, rid: str) -> dict[str, Any] | None:
    """A run's stored record, or None if it has none (or an unreadable one)."""
    path = out_dir / "runs" / f"{rid}.json"
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None


def is_finished(out_dir: Path, rec: dict[str, Any] | None, record: str,
                retry_failed: bool = False) -> bool:
    """Whether a stored record lets a rerun skip its run."""
    if rec is None or rec.get("status") not in FINISHED_STATUSES:
        return False
    if retry_failed and rec["status"] != "ok":
        return False
    if record == "trajectory" and rec["status"] != "invalid":
        return bool(rec.get("trajectory")) and (out_dir / rec["trajectory"]).is_file()
    return True


def _finite(x: Any) -> float | None:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def table_row(run: dict[str, Any], rec: dict[str, Any] | None,
              threshold_deg: float = DRIFT_THRESHOLD_DEG) -> dict[str, Any]:
    """One table row: every parameter, the summary observables, status and timing."""
    row: dict[str, Any] = {"run_id": run["run_id"], "index": run["index"]}
    params = {name: None for name in PARAMETERS}
    params.update(from_json_safe(run["params"]))
    if rec is not None and rec.get("resolved"):
        params.update(from_json_safe(rec["resolved"]))
    for name, value in params.items():
        row[name] = json.dumps(value) if isinstance(value, list) else value
    if rec is None:
        row.update(status="pending", message="not run yet (or interrupted)")
        return row
    row.update(status=rec["status"], message=rec["message"], wall_time_s=rec["wall_time_s"],
               cpu_time_s=rec.get("cpu_time_s"))
    s = from_json_safe(rec.get("summary") or {})
    lam = [float(v) for v in s.get("rock_angles_deg", [])]
    cs = [(math.inf if v is None else float(v)) for v in s.get("apparent_orbit_constants", [])]
    periods = [float(v) for v in s.get("periods", [])]
    row.update(
        integrator=s.get("method"),
        integrator_reason=s.get("method_reason"),
        n_crossings=len(lam),
        n_periods=len(periods),
        period_mean=_finite(s.get("period_mean")),
        period_last=periods[-1] if periods else None,
        equivalent_aspect_ratio=_finite(s.get("equivalent_aspect_ratio")),
        equivalent_aspect_ratio_rigid=_finite(s.get("equivalent_aspect_ratio_rigid")),
        rigid_period=_finite(s.get("rigid_period")),
        rock_angle_first_deg=lam[0] if lam else None,
        rock_angle_last_deg=lam[-1] if lam else None,
        orbit_constant_first=cs[0] if cs else None,
        orbit_constant_last=cs[-1] if cs else None,
    )
    direction, rate = s.get("drift"), _finite(s.get("drift_rate_deg_per_period"))
    if rec["status"] != "ok":  # a run cut short claims no drift
        direction, rate = None, None
    elif threshold_deg != DRIFT_THRESHOLD_DEG and lam:
        redecided = drift(np.radians(lam), threshold_deg_per_period=threshold_deg)
        direction, rate = redecided.direction, _finite(redecided.rate_deg_per_period)
    row.update(drift=direction, drift_rate_deg_per_period=rate,
               classification=s.get("classification"))
    row.update(
        time_end=_finite(s.get("time_end")),
        strain_end=_finite(s.get("strain_end")),
        steps=s.get("steps"),
        rhs_evaluations=s.get("rhs_evaluations"),
        rejected_steps=s.get("rejected_steps"),
        max_joint_gap=_finite(s.get("max_joint_gap")),
        rock_angles_deg=json.dumps(lam),
        orbit_periods=json.dumps(periods),
        trajectory=rec.get("trajectory"),
        host=rec.get("host"),
        pid=rec.get("pid"),
        finished_at=rec.get("finished_at"),
        fibersim_version=rec.get("fibersim_version"),
    )
    return row


def _harmonize(rows: list[dict[str, Any]]) -> tuple[list[str], list[dict[str, Any]]]:
    """Same columns in every row; a column mixing text and numbers becomes text."""
    columns: list[str] = []
    for row in rows:
        for key in row:
            if key not in columns:
                columns.append(key)
    out = [{c: row.get(c) for c in columns} for row in rows]
    for c in columns:
        kinds = {type(r[c]) for r in out if r[c] is not None}
        if str in kinds and len(kinds) > 1:
            for r in out:
                if r[c] is not None and not isinstance(r[c], str):
                    r[c] = json.dumps(r[c])
        elif bool in kinds and len(kinds) > 1:
            for r in out:
                if isinstance(r[c], bool):
                    r[c] = float(r[c])
        elif int in kinds and float in kinds:
            for r in out:
                if isinstance(r[c], int):
                    r[c] = float(r[c])
    return columns, out


def parquet_available() -> bool:
    """Whether pandas and pyarrow are importable (the ``fibersim[dask]`` extra)."""
    import importlib.util

    return all(importlib.util.find_spec(m) is not None for m in ("pandas", "pyarrow"))


def write_table(rows: list[dict[str, Any]], out_dir: Path, table_format: str = "auto") -> Path:
    """Write the table atomically: ``results.parquet`` (pyarrow) or ``results.csv``."""
    if table_format not in ("auto", "parquet", "csv"):
        raise ValueError(f"table_format must be auto, parquet or csv, got {table_format!r}")
    if table_format == "auto":
        table_format = "parquet" if parquet_available() else "csv"
    columns, rows = _harmonize(rows)
    path = out_dir / f"results.{table_format}"
    if table_format == "parquet" and not parquet_available():
        raise ValueError('a Parquet table needs pandas and pyarrow '
                         '(pip install "fibersim[dask]"); use table_format csv')
    with atomic.atomic_path(path) as tmp:
        if table_format == "parquet":
            import pandas as pd

            pd.DataFrame(rows, columns=columns).to_parquet(tmp, index=False)
        else:
            with open(tmp, "w", newline="") as f:
                writer = csv.DictWriter(f, fieldnames=columns)
                writer.writeheader()
                for row in rows:
                    writer.writerow({k: ("" if v is None else v) for k, v in row.items()})
    return path


def assemble_table(spec: dict[str, Any] | str | os.PathLike, out_dir: str | os.PathLike,
                   table_format: str = "auto") -> Path:
    """Rebuild the table of ``spec``'s runs from the per-run files in ``out_dir``.

    Runs without a file appear with status ``pending``.
    """
    spec = _as_spec(spec)
    out_dir = Path(out_dir)
    rows = [table_row(r, load_record(out_dir, r["run_id"]), spec["drift_threshold_deg"])
            for r in expand(spec)]
    return write_table(rows, out_dir, table_format)


# --------------------------------------------------------------------------------------------
# Backends
# --------------------------------------------------------------------------------------------

def _lost(run: dict[str, Any], exc: BaseException) -> dict[str, Any]:
    """Record of a run whose worker failed outside ``execute_run`` (killed, lost)."""
    return {"run_id": run["run_id"], "index": run["index"], "params": run["params"],
            "fibersim_version": __version__, "host": None, "pid": None, "status": "error",
            "message": f"worker lost: {type(exc).__name__}: {exc}", "wall_time_s": 0.0,
            "resolved": None, "summary": None}


def _iter_local(pending: list[dict[str, Any]], record: str, workers: int
                ) -> Iterator[dict[str, Any]]:
    if workers == 1:  # in this process: no start-up cost, the serial reference
        for run in pending:
            yield execute_run(run, record)
        return
    from concurrent.futures import ProcessPoolExecutor, as_completed

    # spawn, not fork: no inherited locks or numba/threading state; workers import fibersim
    # afresh and load the compiled kernels from numba's on-disk cache
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        futures = {pool.submit(execute_run, run, record): run for run in pending}
        try:
            for fut in as_completed(futures):
                exc = fut.exception()
                yield _lost(futures[fut], exc) if exc is not None else fut.result()
        except BaseException:
            # stopped (SIGTERM, Ctrl-C, a failed write): do not wait for the running runs,
            # they are not stored and a rerun does them again
            for fut in futures:
                fut.cancel()
            for proc in list((getattr(pool, "_processes", None) or {}).values()):
                proc.terminate()
            raise
        finally:
            for fut in futures:
                fut.cancel()


def _iter_dask(pending: list[dict[str, Any]], record: str, scheduler: str | None,
               workers: int | None) -> Iterator[dict[str, Any]]:
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise ValueError('the dask backend needs the optional extra: '
                         'pip install "fibersim[dask]"') from None
    import logging

    cluster = None
    if scheduler is None:
        # one single-threaded worker process per core: a run is serial (numba kernels), and
        # processes keep runs apart exactly as on a cluster of machines
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                               processes=True, dashboard_address=None,
                               silence_logs=logging.ERROR)
        client = Client(cluster)
    else:
        try:
            client = Client(scheduler, timeout=30)
        except OSError as exc:
            raise ValueError(f"scheduler {scheduler!r} cannot be reached: {exc}") from None
    try:
        futures = {client.submit(execute_run, run, record, pure=False,
                                 key=f"fibersim-{record}-{run['run_id']}"): run
                   for run in pending}
        for fut in as_completed(futures):
            try:
                yield fut.result()
            except Exception as exc:  # noqa: BLE001 - a lost worker: retried on rerun
                yield _lost(futures[fut], exc)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


class _Progress:
    """tqdm bar on stderr: completed / failed / remaining and time left."""

    def __init__(self, total: int, done: int, enabled: bool) -> None:
        from tqdm import tqdm

        self.ok = self.failed = 0
        self.total, self.done = total, done
        self.bar = tqdm(total=total, initial=done, unit="run", file=sys.stderr,
                        disable=not enabled, dynamic_ncols=True,
                        bar_format="{l_bar}{bar}| {n}/{total} [{elapsed}<{remaining}] "
                                   "{postfix}")
        self._postfix()

    def _postfix(self) -> None:
        remaining = self.total - self.done
        self.bar.set_postfix_str(f"ok {self.ok}, failed {self.failed}, remaining {remaining}",
                                 refresh=False)

    def update(self, status: str) -> None:
        self.done += 1
        if status == "ok":
            self.ok += 1
        else:
            self.failed += 1
        self._postfix()
        self.bar.update(1)

    def close(self) -> None:
        self.bar.close()


def run_sweep(spec: dict[str, Any] | str | os.PathLike, out_dir: str | os.PathLike,
              backend: str = "local", scheduler: str | None = None, workers: int | None = None,
              progress: bool = False, retry_failed: bool = False, table_format: str = "auto"
              ) -> Path:
    """Execute the unfinished runs of a spec and write the table.

    Parameters
    ----------
    spec : path or dict
        A spec file or a spec dict (``load_spec``/``validate_spec``).
    out_dir : path
        Sweep folder: ``runs/``, ``trajectories/``, ``sweep.json`` and the table.
    backend : {"local", "dask"}
        Local processes (``concurrent.futures``, spawn), or Dask distributed.
    scheduler : str or None
        Dask scheduler address (``tcp://host:port``); None with ``backend="dask"``
        starts a ``LocalCluster``.
    workers : int or None
        Local processes or LocalCluster workers (None: all cores). 1 runs the
        local backend in this process, one run after another.
    progress : bool
        Progress bar on stderr.
    retry_failed : bool
        Rerun stored runs that did not finish ok (unstable, failed, invalid).
    table_format : {"auto", "parquet", "csv"}
        ``auto``: Parquet when pandas and pyarrow are installed, else CSV.

    Returns
    -------
    Path
        The table. ``DIR/sweep.json`` records this invocation's counts (total,
        skipped, ran, ok, failed, interrupted) and timing.

    KeyboardInterrupt (Ctrl-C, or SIGTERM, which is turned into one while the sweep runs
    in the main thread) is re-raised after the finished runs are stored and the table (with
    the unfinished runs as ``pending``) is written: rerunning resumes where it stopped. A
    store that fails (disk full, read-only folder) stops the sweep with ``SweepWriteError``;
    every write is atomic, so no partial file is left, and the runs stored before stay.
    """
    spec = _as_spec(spec)
    if backend not in ("local", "dask"):
        raise ValueError(f"backend must be 'local' or 'dask', got {backend!r}")
    if scheduler is not None and backend != "dask":
        raise ValueError("scheduler needs backend='dask'")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    if table_format not in ("auto", "parquet", "csv"):
        raise ValueError(f"table_format must be auto, parquet or csv, got {table_format!r}")
    out_dir = Path(out_dir)
    (out_dir / "runs").mkdir(parents=True, exist_ok=True)
    # temporary files are the writes a kill cut short (one sweep per folder at a time)
    for folder in ("runs", "trajectories"):
        for stale in (out_dir / folder).glob(".tmp-*"):
            stale.unlink(missing_ok=True)
    runs = expand(spec)
    record = spec["record"]
    pending = [r for r in runs if not is_finished(out_dir, load_record(out_dir, r["run_id"]),
                                                  record, retry_failed)]
    stats: dict[str, Any] = {"total": len(runs), "skipped": len(runs) - len(pending), "ran": 0,
                             "ok": 0, "failed": 0, "lost": 0, "interrupted": 0,
                             "backend": backend, "scheduler": scheduler, "workers": workers,
                             "started_at": time.time(), "fibersim_version": __version__}
    n_workers = workers or os.cpu_count() or 1
    bar = _Progress(len(runs), stats["skipped"], progress)
    start = time.perf_counter()
    interrupted = False
    write_failure: tuple[str, OSError] | None = None
    previous_term = _terminate_as_interrupt()
    try:
        if not pending:
            results: Iterable[dict[str, Any]] = ()
        elif backend == "local":
            results = _iter_local(pending, record, min(n_workers, len(pending)))
        else:
            results = _iter_dask(pending, record, scheduler, workers)
        for rec in results:
            if rec["status"] == "interrupted":  # Ctrl-C/SIGTERM reached the run: stop here
                stats["interrupted"] += 1
                interrupted = True
                break
            try:
                store_record(out_dir, rec)
            except OSError as exc:
                write_failure = (rec["run_id"], exc)
                break
            stats["ran"] += 1
            stats["lost" if rec["status"] == "error" else
                  "ok" if rec["status"] == "ok" else "failed"] += 1
            bar.update(rec["status"])
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if previous_term is not None:
            signal.signal(signal.SIGTERM, previous_term)
        bar.close()
        stats["wall_time_s"] = time.perf_counter() - start
        stats["interrupted_by_user"] = interrupted
        try:
            table = assemble_table(spec, out_dir, table_format)
            stats["table"] = table.name
            _write_json_atomic(out_dir / "sweep.json",
                               {"spec": to_json_safe(spec, nonfinite="string"), "last": stats})
        except OSError as exc:
            if write_failure is None:
                write_failure = ("the table", exc)
    if write_failure is not None:
        what, exc = write_failure
        kept = sum(1 for p in (out_dir / "runs").glob("*.json") if not p.name.startswith("."))
        raise SweepWriteError(
            f"could not store {'run ' + what if what != 'the table' else what} in {out_dir}: "
            f"{describe_os_error(exc)}; the sweep stopped, no partial file was left, and the "
            f"{kept} finished runs stay in {out_dir / 'runs'}; free space (or make the folder "
            "writable) and rerun the same command to resume") from exc
    if interrupted:
        raise KeyboardInterrupt
    return table


class SweepWriteError(OutputWriteError):
    """A sweep stopped because a run (or the table) could not be stored."""

    def __init__(self, message: str) -> None:
        super().__init__(message, None)


def _terminate_as_interrupt():
    """While a sweep runs in the main thread, SIGTERM stops it like Ctrl-C (the finished
    runs are stored, the table is written, a rerun resumes). Returns the previous handler
    (None when not in the main thread, where handlers cannot be set)."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None

    def on_term(signum, frame):
        raise KeyboardInterrupt

    return signal.signal(signal.SIGTERM, on_term)


# --------------------------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------------------------

__all__ = ["PARAMETERS", "Spec", "assemble_table", "build_config", "execute_run", "expand",
           "load_spec", "run_id", "run_sweep", "table_row", "validate_spec"]

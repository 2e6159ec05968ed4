"""Trajectories in HDF5, H5MD 1.1 layout, written atomically.

Layout (a public interface, docs/H5MD.md)::

    /h5md                      attrs: version = [1, 1]
    /h5md/author               attrs: name
    /h5md/creator              attrs: name = "fibersim", version
    /particles/fiber/box       attrs: dimension = 3, boundary = ["none", "none", "none"]
    /particles/fiber/position/{step, time, value}      value (T, N, 3)
    /particles/fiber/director/{step, time, value}      value (T, N, 3): body axis e
    /particles/fiber/orientation/{step, time, value}   value (T, N, 4): (w, x, y, z)
    /observables/end_to_end/{step, time, value}        value (T, 3)
    /observables/elastic_energy/{step, time, value}    value (T,)
    /parameters                attrs: every input parameter (JSON-encoded ``config``,
                               plus flat scalar attributes), mu_bar, mu_bar_eps, status,
                               message
    /parameters/summary        attrs: the run's ``--json`` summary (JSON-encoded)

The file is written to a temporary name in the same folder and renamed into place
(``os.replace`` is atomic), so a reader never sees a half-written file and an
interrupted run leaves either the previous file or none.
"""

from __future__ import annotations

import io
import json
import os
from typing import TYPE_CHECKING, Any

import numpy as np

from fibersim._version import __version__
from fibersim.io.atomic import write_bytes

if TYPE_CHECKING:  # h5py is imported where a file is opened: it costs the app's start
    import h5py

H5MD_VERSION = (1, 1)


def _time_series(
    group: h5py.Group, name: str, steps: np.ndarray, times: np.ndarray, values: np.ndarray
) -> None:
    g = group.create_group(name)
    g.create_dataset("step", data=np.asarray(steps, dtype=np.int64))
    g.create_dataset("time", data=np.asarray(times, dtype=float))
    g.create_dataset(
        "value",
        data=np.asarray(values, dtype=float),
        compression="gzip",
        compression_opts=4,
        shuffle=True,
    )


def _flatten(prefix: str, obj: Any, out: dict[str, Any]) -> None:
    if isinstance(obj, dict):
        for k, v in obj.items():
            _flatten(f"{prefix}.{k}" if prefix else k, v, out)
    elif obj is None:
        out[prefix] = "none"
    elif isinstance(obj, (list, tuple)):
        arr = np.asarray(obj)
        out[prefix] = arr if arr.dtype.kind in "fiub" else json.dumps(obj)
    else:
        out[prefix] = obj


def write_atomic(path: str | os.PathLike, writer) -> None:
    """Call ``writer(h5py.File)`` on a file built in memory, then write it to ``path``
    atomically (``fibersim.io.atomic.write_bytes``).

    HDF5 never touches the disk: a disk that fills during the write fails in plain
    Python I/O (an ``OSError`` the caller rescues, no partial file), never inside the
    HDF5 library, whose half-closed objects crashed the interpreter at exit (exit 139
    after "Can't decrement id ref count"). The file is built whole in memory; a
    trajectory's arrays are already there, so this at most doubles them for a moment.
    """
    import h5py

    buf = io.BytesIO()
    with h5py.File(buf, "w") as f:
        writer(f)
    write_bytes(path, buf.getbuffer())


def write_trajectory(path: str | os.PathLike, result, extra: dict[str, Any] | None = None) -> None:
    """Write a ``SimulationResult`` to ``path`` in the H5MD layout, atomically."""
    from fibersim.model.fiber import FiberModel
    from fibersim.science.orbits import end_to_end

    config_dict = result.config.to_dict()
    summary = result.summary()
    model = FiberModel(result.config.model)
    energy = np.array(
        [model.energy(np.concatenate([np.zeros(3), q.reshape(-1)])) for q in result.quaternions]
    )

    def writer(f: h5py.File) -> None:
        h5 = f.create_group("h5md")
        h5.attrs["version"] = np.array(H5MD_VERSION, dtype=np.int32)
        h5.create_group("author").attrs["name"] = os.environ.get("USER", "fibersim user")
        creator = h5.create_group("creator")
        creator.attrs["name"] = "fibersim"
        creator.attrs["version"] = __version__
        fiber = f.create_group("particles/fiber")
        box = fiber.create_group("box")
        box.attrs["dimension"] = np.int32(3)
        box.attrs["boundary"] = np.array([b"none"] * 3)
        steps, times = result.steps, result.times
        _time_series(fiber, "position", steps, times, result.positions)
        _time_series(fiber, "director", steps, times, result.directors)
        _time_series(fiber, "orientation", steps, times, result.quaternions)
        obs = f.create_group("observables")
        _time_series(obs, "end_to_end", steps, times, end_to_end(result.positions))
        _time_series(obs, "elastic_energy", steps, times, energy)
        params = f.create_group("parameters")
        params.attrs["config"] = json.dumps(config_dict, default=float)
        flat: dict[str, Any] = {}
        _flatten("", config_dict, flat)
        for key, value in flat.items():
            params.attrs[key] = value
        # the field's number beside k_b* (model.fiber.bending_stiffness): B = k_b* l,
        # L = N l, eps = d/L (fibersim.model.elastoviscous); absent in a still fluid
        if summary.get("mu_bar") is not None:
            params.attrs["mu_bar"] = float(summary["mu_bar"])
            params.attrs["mu_bar_eps"] = float(summary["mu_bar_eps"])
        params.attrs["status"] = result.status
        params.attrs["message"] = result.message
        params.create_group("summary").attrs["json"] = json.dumps(summary, default=float)
        for key, value in (extra or {}).items():
            params.attrs[key] = value

    write_atomic(path, writer)


class TrajectoryReadError(ValueError):
    """A trajectory file that is missing, not HDF5, not in the layout, or damaged (the
    message names the file, the dataset and what is wrong; the command line exits 2)."""


def open_h5(path: str | os.PathLike) -> h5py.File:
    """``path`` opened read-only, or ``TrajectoryReadError`` saying why not."""
    import h5py

    shown = os.fspath(path)
    if not os.path.isfile(shown):
        raise TrajectoryReadError(f"trajectory {shown!r} does not exist")
    try:
        return h5py.File(shown, "r")
    except OSError as exc:
        raise TrajectoryReadError(
            f"could not read {shown!r}: not an HDF5 file, or damaged ({_h5_reason(exc)})"
        ) from None


def _h5_reason(exc: BaseException) -> str:
    """HDF5's message, first line only (its error stack runs to dozens of lines)."""
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def read_dataset(
    f: h5py.File,
    name: str,
    ndim: int | tuple[int, ...] | None = None,
    last: int | None = None,
    length: int | None = None,
) -> np.ndarray:
    """The dataset ``name`` of ``f`` as an array, checked, or ``TrajectoryReadError``.

    Parameters
    ----------
    f : h5py.File
    name : str
        Path inside the file, e.g. ``particles/fiber/position/value``.
    ndim : int or tuple of int, optional
        The allowed numbers of dimensions.
    last : int, optional
        The required size of the last axis (3 for positions, 4 for quaternions).
    length : int, optional
        The required size of the first axis (the number of frames T).
    """
    import h5py

    where = f"{f.filename!r}: /{name}"
    obj = f.get(name)
    if obj is None:
        raise TrajectoryReadError(f"{where} is missing")
    if not isinstance(obj, h5py.Dataset):
        raise TrajectoryReadError(f"{where} is a {type(obj).__name__.lower()}, not a dataset")
    shape = obj.shape
    allowed = (ndim,) if isinstance(ndim, int) else ndim
    if allowed is not None and (shape is None or len(shape) not in allowed):
        raise TrajectoryReadError(
            f"{where} has shape {shape}, expected {' or '.join(map(str, allowed))} dimensions"
        )
    if last is not None and len(shape) and shape[-1] != last:
        raise TrajectoryReadError(
            f"{where} has shape {shape}, expected {last} values per bead on the last axis"
        )
    if length is not None and len(shape) and shape[0] != length:
        raise TrajectoryReadError(
            f"{where} has {shape[0]} entries, expected {length} (one "
            "per frame of the value dataset)"
        )
    try:
        data = obj[()]
    except (OSError, RuntimeError, ValueError, KeyError) as exc:  # a damaged chunk or header
        raise TrajectoryReadError(
            f"could not read {where}: the data is damaged ({_h5_reason(exc)})"
        ) from None
    if np.asarray(data).dtype.kind not in "fiub":
        raise TrajectoryReadError(
            f"{where} holds {np.asarray(data).dtype} values, expected numbers"
        )
    return np.asarray(data)


def read_series(f: h5py.File, group: str, last: int) -> dict[str, np.ndarray]:
    """An H5MD time series ``group`` with ``step`` (T,), ``time`` (T,) and ``value``
    (T, N, ``last``), checked; ``step``/``time`` may be H5MD's fixed interval (a scalar,
    attribute ``offset``)."""
    value = read_dataset(f, f"{group}/value", ndim=3, last=last)
    n_frames = value.shape[0]
    out = {"value": value.astype(float)}
    for key, dtype in (("step", np.int64), ("time", float)):
        axis = read_dataset(f, f"{group}/{key}", ndim=(0, 1))
        if axis.ndim == 0:  # H5MD fixed interval: value * k + offset
            offset = f[f"{group}/{key}"].attrs.get("offset", 0)
            axis = offset + axis * np.arange(n_frames)
        elif axis.shape[0] != n_frames:
            raise TrajectoryReadError(
                f"{f.filename!r}: /{group}/{key} has {axis.shape[0]} "
                f"entries, expected {n_frames} (one per frame of "
                "value)"
            )
        out[key] = np.asarray(axis, dtype=dtype)
    return out


def _attr(f: h5py.File, group: str, name: str) -> Any:
    obj = f.get(group)
    if obj is None or name not in obj.attrs:
        raise TrajectoryReadError(
            f"{f.filename!r}: /{group} has no attribute {name!r} (not a fibersim trajectory)"
        )
    try:
        return obj.attrs[name]
    except (OSError, RuntimeError) as exc:
        raise TrajectoryReadError(
            f"could not read {f.filename!r}: /{group} attribute "
            f"{name!r} is damaged ({_h5_reason(exc)})"
        ) from None


def _json_attr(f: h5py.File, group: str, name: str) -> Any:
    try:
        return json.loads(_attr(f, group, name))
    except (TypeError, ValueError):
        raise TrajectoryReadError(
            f"{f.filename!r}: /{group} attribute {name!r} is not valid JSON"
        ) from None


def read_trajectory(path: str | os.PathLike) -> dict[str, Any]:
    """Read back what ``write_trajectory`` wrote (plain h5py, no fibersim classes).

    Raises ``TrajectoryReadError`` (a ``ValueError``) naming the dataset and what is
    wrong for a file that is missing, not HDF5, not in the layout or damaged.
    """
    with open_h5(path) as f:
        out: dict[str, Any] = {
            name: read_series(f, f"particles/fiber/{name}", last)
            for name, last in (("position", 3), ("director", 3), ("orientation", 4))
        }
        out["config"] = _json_attr(f, "parameters", "config")
        out["summary"] = _json_attr(f, "parameters/summary", "json")
        out["status"] = str(_attr(f, "parameters", "status"))
        try:
            out["h5md_version"] = tuple(int(v) for v in _attr(f, "h5md", "version"))
        except (TypeError, ValueError):
            raise TrajectoryReadError(
                f"{f.filename!r}: /h5md attribute 'version' is not a list of integers"
            ) from None
    return out

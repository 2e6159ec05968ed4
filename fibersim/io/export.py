"""Export an H5MD trajectory to plain XYZ or CSV (docs/SWEEPS.md, "Opening trajectories").

Reads the file with plain h5py against the H5MD 1.1 layout, not with fibersim's
reader, so it works for any H5MD file with a ``/particles/<group>/position``
time series (``step``/``time`` stored per frame or as a fixed interval).

- XYZ: the extended XYZ dialect (one block per frame: the bead count, a comment
  line ``Properties=species:S:1:pos:R:3 Time=... Step=... pbc="F F F"``, then
  ``element x y z`` per bead). Plain XYZ readers take the comment line as a title.
- CSV: one row per bead and frame, columns ``frame, step, time, bead, x, y, z``
  plus ``ex, ey, ez`` (rod direction) and ``qw, qx, qy, qz`` (orientation) when
  the file has them.

Numbers are written with 17 significant digits, enough to round-trip every
double exactly. Output files are written to a temporary name and renamed.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from fibersim.io.atomic import atomic_path

FORMATS = ("xyz", "csv")


def _series_axis(group, name: str, n_frames: int, dtype) -> np.ndarray:
    """``step`` or ``time`` of an H5MD time series: per-frame dataset or fixed interval."""
    ds = group[name]
    if ds.shape == ():  # H5MD fixed interval: value * k + offset
        offset = ds.attrs.get("offset", 0)
        return (offset + ds[()] * np.arange(n_frames)).astype(dtype)
    return np.asarray(ds[()], dtype=dtype)


def read_h5md_frames(path: str | os.PathLike, group: str | None = None) -> dict[str, Any]:
    """Frames of one particle group of an H5MD file, read with plain h5py.

    Parameters
    ----------
    path : path of the .h5 file.
    group : name under ``/particles`` (None: the first, ``fiber`` for fibersim files).

    Returns
    -------
    dict
        ``group``, ``step`` (T,), ``time`` (T,), ``position`` (T, N, 3) and, when
        present, ``director`` (T, N, 3) and ``orientation`` (T, N, 4).
    """
    import h5py

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"trajectory {str(path)!r} does not exist")
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise ValueError(f"{str(path)!r} is not an HDF5 file: {exc}") from None
    with f:
        if "h5md" not in f or "particles" not in f or not len(f["particles"]):
            raise ValueError(f"{str(path)!r} is not an H5MD trajectory "
                             "(no /h5md or /particles group)")
        names = list(f["particles"])
        name = group if group is not None else names[0]
        if name not in f["particles"]:
            raise ValueError(f"particle group {name!r} not in {str(path)!r}; it has {names}")
        particles = f["particles"][name]
        if "position" not in particles:
            raise ValueError(f"/particles/{name} has no position time series")
        out: dict[str, Any] = {"group": name}
        for key in ("position", "director", "orientation"):
            if key in particles:
                out[key] = np.asarray(particles[key]["value"][()], dtype=float)
        n_frames = out["position"].shape[0]
        pos = particles["position"]
        out["step"] = _series_axis(pos, "step", n_frames, np.int64)
        out["time"] = _series_axis(pos, "time", n_frames, float)
    return out


def _fmt(x: float) -> str:
    return f"{x:.17g}"


def _write_text_atomic(path: Path, write) -> None:
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
        write(f)


def _frames(n: int, every: int) -> range:
    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        raise ValueError(f"every must be an integer >= 1, got {every!r}")
    return range(0, n, every)


def to_xyz(path: str | os.PathLike, out: str | os.PathLike, every: int = 1,
           element: str = "C", group: str | None = None) -> Path:
    """Write the bead centres of every ``every``-th frame as extended XYZ.

    ``element`` is the species written for each bead (``C`` by default, because
    some readers insist on a chemical symbol); positions are in bead diameters.
    """
    if not element or any(c.isspace() for c in element):
        raise ValueError(f"element must be a non-empty word without spaces, got {element!r}")
    data = read_h5md_frames(path, group)
    pos, times, steps = data["position"], data["time"], data["step"]
    out = Path(out)

    def write(f) -> None:
        n = pos.shape[1]
        for k in _frames(pos.shape[0], every):
            f.write(f"{n}\n")
            f.write(f'Properties=species:S:1:pos:R:3 Time={_fmt(times[k])} Step={steps[k]} '
                    f'pbc="F F F" frame={k}\n')
            for x, y, z in pos[k]:
                f.write(f"{element} {_fmt(x)} {_fmt(y)} {_fmt(z)}\n")

    _write_text_atomic(out, write)
    return out


def to_csv(path: str | os.PathLike, out: str | os.PathLike, every: int = 1,
           group: str | None = None) -> Path:
    """Write one row per bead and frame (every ``every``-th frame) as CSV."""
    data = read_h5md_frames(path, group)
    pos = data["position"]
    extra = [(key, cols) for key, cols in (("director", ("ex", "ey", "ez")),
                                           ("orientation", ("qw", "qx", "qy", "qz")))
             if key in data]
    header = ["frame", "step", "time", "bead", "x", "y", "z"]
    for _, cols in extra:
        header += list(cols)
    out = Path(out)

    def write(f) -> None:
        f.write(",".join(header) + "\n")
        for k in _frames(pos.shape[0], every):
            head = f"{k},{data['step'][k]},{_fmt(data['time'][k])}"
            for b in range(pos.shape[1]):
                values = [pos[k, b]] + [data[key][k, b] for key, _ in extra]
                nums = ",".join(_fmt(v) for arr in values for v in arr)
                f.write(f"{head},{b},{nums}\n")

    _write_text_atomic(out, write)
    return out


def export(path: str | os.PathLike, out: str | os.PathLike, fmt: str, every: int = 1,
           element: str = "C", group: str | None = None) -> Path:
    """Export ``path`` to ``out`` in ``fmt`` ("xyz" or "csv")."""
    if fmt not in FORMATS:
        raise ValueError(f"format must be one of {FORMATS}, got {fmt!r}")
    if fmt == "xyz":
        return to_xyz(path, out, every=every, element=element, group=group)
    return to_csv(path, out, every=every, group=group)

__all__ = ["FORMATS", "export", "read_h5md_frames", "to_csv", "to_xyz"]

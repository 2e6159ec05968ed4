"""Atomic trajectory writes: an interrupted write leaves nothing half-written."""

from __future__ import annotations

import math

import h5py
import pytest

from fibersim import FiberParams, ModelParams, RunConfig, read_trajectory, run
from fibersim.io.h5md import write_atomic, write_trajectory


def _small_result():
    cfg = RunConfig(model=ModelParams(fiber=FiberParams(beads=5, bending_stiffness=100)),
                    orbit_constant=math.inf, periods=0.2)
    return run(cfg)


def test_roundtrip(tmp_path):
    res = _small_result()
    path = tmp_path / "a.h5"
    write_trajectory(path, res)
    back = read_trajectory(path)
    assert back["position"]["value"].shape == res.positions.shape
    assert back["summary"]["status"] == "ok"
    assert back["config"]["model"]["fiber"]["beads"] == 5
    assert back["h5md_version"] == (1, 1)


def test_failed_write_keeps_the_old_file_and_leaves_no_temp(tmp_path):
    path = tmp_path / "b.h5"
    write_trajectory(path, _small_result())
    before = path.read_bytes()

    def broken(f: h5py.File) -> None:
        f.create_dataset("partial", data=[1, 2, 3])
        raise KeyboardInterrupt  # as if the user pressed Ctrl-C mid-write

    with pytest.raises(KeyboardInterrupt):
        write_atomic(path, broken)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["b.h5"]

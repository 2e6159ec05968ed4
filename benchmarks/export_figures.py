"""Pictures made from exported files (docs/CLI.md, "fibersim export"; issue 25).

    PYTHONPATH=. .venv/bin/python benchmarks/export_figures.py [--out docs/figures]

Runs the command line as a user would: a slightly curved fiber U-turning in shear
(``fibersim simulate --bending-stiffness 50 --intrinsic-curvature 0.5 --periods 1``), then
``fibersim export --format gltf --frame K --tube`` and ``--format vtk`` of that run, ``K``
the frame of the largest bend. The pictures are drawn from the exported files alone:

* ``export_gltf.png``: the ``.glb`` loaded with ``trimesh.load`` and its triangles drawn
  with matplotlib (``Poly3DCollection``, each face in the mean of its vertices' colours,
  the colours the file carries: blue straight, red bent), as Blender shows the same file
  with the vertex-colour attribute;
* ``export_vtk.png``: the ``.vtp`` of the same frame read with ``xml.etree`` (points,
  ``radius`` and ``bending_angle`` point data, the backbone polyline), beads drawn as discs
  of their radius coloured by ``bending_angle``, as ParaView's Glyph filter shows them.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def fibersim(*args: str) -> None:
    """``python -m fibersim ARGS`` of this checkout (exit status checked)."""
    subprocess.run(
        [sys.executable, "-m", "fibersim", *args],
        check=True,
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )


def largest_bend_frame(h5: Path) -> int:
    """The frame whose largest joint bend is largest (read from the H5MD directors)."""
    import h5py

    with h5py.File(h5) as f:
        e = f["particles/fiber/director/value"][:]
    cos = np.clip(np.einsum("tji,tji->tj", e[:, :-1], e[:, 1:]), -1.0, 1.0)
    return int(np.argmax(np.arccos(cos).max(axis=1)))


def draw_gltf(glb: Path, png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import trimesh
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    from fibersim.io.atomic import save_figure

    mesh = trimesh.load(glb, force="mesh")
    tri = mesh.vertices[mesh.faces]
    colours = mesh.visual.vertex_colors[mesh.faces][:, :, :3].mean(axis=1) / 255.0
    # light from the viewer's side: darken faces turned away (flat shading)
    normals = mesh.face_normals
    shade = 0.55 + 0.45 * np.clip(normals @ np.array([0.3, 0.4, 0.85]), 0.0, 1.0)
    fig = plt.figure(figsize=(7.5, 4.2))
    ax = fig.add_subplot(projection="3d")
    ax.add_collection3d(
        Poly3DCollection(tri, facecolors=colours * shade[:, None], edgecolor="none")
    )
    lo, hi = mesh.bounds
    centre, half = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo))
    for axis, c in zip("xyz", centre, strict=True):
        getattr(ax, f"set_{axis}lim")(c - half, c + half)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=90, azim=-90)  # looking down Z onto the shear plane XY
    ax.set_xlabel("x (flow)")
    ax.set_ylabel("y (gradient)")
    ax.set_zticks([])
    ax.set_title(
        f"{glb.name} loaded with trimesh: {len(mesh.faces)} triangles, "
        f"{len(mesh.vertices)} vertices",
        fontsize=9,
    )
    fig.tight_layout()
    save_figure(fig, png)


def draw_vtk(vtp: Path, png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    from fibersim.io.atomic import save_figure

    piece = ET.parse(vtp).getroot().find("PolyData/Piece")
    if piece is None:
        raise ValueError(f"{vtp}: no PolyData piece")

    def array(section: str, name: str) -> np.ndarray:
        for da in piece.findall(f"{section}/DataArray"):
            if da.get("Name") == name:
                return np.array((da.text or "").split(), dtype=float)
        raise KeyError(f"{vtp}: no DataArray {name!r} in {section}")

    pts = array("Points", "Points").reshape(-1, 3)
    radius = array("PointData", "radius")
    bend = array("PointData", "bending_angle")
    line = pts[array("Lines", "connectivity").astype(int)]  # the backbone, in its order
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    ax.plot(line[:, 0], line[:, 1], "-", color="0.3", lw=1.0, zorder=3, label="backbone (polyline)")
    discs = PatchCollection(
        [Circle((x, y), r) for (x, y, _), r in zip(pts, radius, strict=True)],
        cmap="coolwarm",
        zorder=2,
    )
    discs.set_array(bend)
    discs.set_clim(0.0, float(np.degrees(0.35)))  # the app's full scale, 0.35 rad
    ax.add_collection(discs)
    fig.colorbar(discs, ax=ax, label="bending_angle (deg)")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x (flow)")
    ax.set_ylabel("y (gradient)")
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(f"{vtp.name} read back: beads as discs of their radius", fontsize=9)
    fig.tight_layout()
    save_figure(fig, png)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "figures"), help="folder of the PNGs")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "uturn.h5"
        fibersim(
            "simulate",
            "--bending-stiffness",
            "50",
            "--intrinsic-curvature",
            "0.5",
            "--periods",
            "1",
            "--out",
            str(run),
        )
        k = largest_bend_frame(run)
        glb = Path(tmp) / "uturn.glb"
        fibersim(
            "export", str(run), "--format", "gltf", "--frame", str(k), "--tube", "--out", str(glb)
        )
        vtk = Path(tmp) / "uturn_vtk"
        fibersim("export", str(run), "--format", "vtk", "--out", str(vtk))
        draw_gltf(glb, out / "export_gltf.png")
        draw_vtk(vtk / f"frame_{k:04d}.vtp", out / "export_vtk.png")
    print(f"frame {k}: wrote {out / 'export_gltf.png'} and {out / 'export_vtk.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

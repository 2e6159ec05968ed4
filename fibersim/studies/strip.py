"""The paper's snapshot strip: YZ, XZ and XY projections of a half period, time to the right.

Skjetne, Ross & Klingenberg classified by eye from such strips (their Figs. 13-17). One
drawing function, ``draw_strip``, serves the app's live strip (``app.classview``), ``fibersim
plot RUN.h5 --strip`` and ``fibersim reproduce figs13-17``. It builds a matplotlib
``Figure`` without pyplot (no global state), so the app may draw from its own thread.
Lengths are in bead radii; every snapshot is centred on its own centre of mass.
"""

from __future__ import annotations

import io
from typing import Any

import numpy as np

PROJECTIONS = (((1, 2), "YZ"), ((0, 2), "XZ"), ((0, 1), "XY"))
"""(axes, name) of the three rows, in the paper's order."""


def snapshot_row(ax: Any, frames: np.ndarray, dims: tuple[int, int], label: str) -> None:
    """Draw frames (k, N, 3) projected on ``dims`` side by side, time increasing to the right.

    Every row of a figure uses the same scale (the chain's length along its bonds), so the
    projections line up frame by frame, as in the paper's figures. Bead 1 is red, so a
    reader can follow the ends.
    """
    length = float(np.max(np.linalg.norm(np.diff(frames, axis=1), axis=2).sum(1)))
    span = 1.08 * length
    for k, f in enumerate(frames):
        centre = f.mean(axis=0)
        x = f[:, dims[0]] - centre[dims[0]] + k * span
        y = f[:, dims[1]] - centre[dims[1]]
        ax.plot(x, y, "-", color="0.6", lw=0.8)
        ax.scatter(x, y, s=7, color="#08519c", zorder=3)
        ax.scatter(x[:1], y[:1], s=10, color="#d7301f", zorder=4)
    ax.set_xlim(-0.55 * span, (len(frames) - 0.45) * span)
    ax.set_ylim(-0.55 * length, 0.55 * length)
    ax.set_aspect("equal")
    ax.set_ylabel(label, rotation=0, labelpad=14)
    ax.set_xticks([])
    ax.set_yticks([])


def draw_strip(frames: Any, title: str = "", width: float = 12.0) -> Any:
    """The strip of ``frames`` (k, N, 3): one row per projection (YZ, XZ, XY).

    Parameters
    ----------
    frames : (k, N, 3) array
        Bead centres of the snapshots, oldest first (k >= 1, N >= 2).
    title : str
        Figure title (the case and the class, for example).
    width : float
        Figure width [inches]; the height follows (three rows).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    pos = np.asarray(frames, dtype=float)
    if pos.ndim != 3 or pos.shape[0] < 1 or pos.shape[1] < 2 or pos.shape[2] != 3:
        raise ValueError(f"frames must have shape (k, N, 3) with k >= 1, N >= 2, got {pos.shape}")
    fig = Figure(figsize=(width, 0.325 * width))
    axes = fig.subplots(3, 1)
    for ax, (dims, name) in zip(axes, PROJECTIONS):
        snapshot_row(ax, pos, dims, name)
    if title:  # one or two lines (a newline between the case and the measures)
        fig.suptitle(title, fontsize=9)
        fig.tight_layout(rect=(0.0, 0.0, 1.0, 0.86 if "\n" in title else 0.93))
    else:
        fig.tight_layout()
    return fig


def strip_png(frames: Any, title: str = "", dpi: int = 100, width: float = 12.0) -> bytes:
    """``draw_strip`` as PNG bytes."""
    fig = draw_strip(frames, title, width)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()

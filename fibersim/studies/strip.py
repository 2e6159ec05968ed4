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


def _row(frames: np.ndarray, dims: tuple[int, int]) -> tuple[np.ndarray, np.ndarray, float, float]:
    """One row's drawing data: the chains (all snapshots, NaN rows between them), bead 1 of
    each, the spacing of the snapshots and the chain length [bead radii].

    Every snapshot is centred on its centre of mass and shifted right by its index times
    ``1.08`` chain lengths (the length along the bonds, the same in every row, so the
    projections line up frame by frame as in the paper's figures).
    """
    length = float(np.max(np.linalg.norm(np.diff(frames, axis=1), axis=2).sum(1)))
    span = 1.08 * length
    centred = frames[:, :, list(dims)] - frames[:, :, list(dims)].mean(axis=1, keepdims=True)
    centred[:, :, 0] += span * np.arange(len(frames))[:, None]
    gap = np.full((len(frames), 1, 2), np.nan)
    chain = np.concatenate([centred, gap], axis=1).reshape(-1, 2)
    return chain, centred[:, 0], span, length


def _style_row(ax: Any, label: str) -> tuple[Any, Any, Any]:
    """The three artists of a row (the chains, their beads, bead 1 in red) and its labels:
    three per row, not three per snapshot (~5x faster to draw, and redrawable)."""
    chain = ax.plot([], [], "-", color="0.6", lw=0.8)[0]
    beads = ax.plot([], [], "o", ms=2.6, color="#08519c", zorder=3)[0]
    first = ax.plot([], [], "o", ms=3.2, color="#d7301f", zorder=4)[0]
    ax.set_aspect("equal")
    ax.set_ylabel(label, rotation=0, labelpad=14)
    ax.set_xticks([])
    ax.set_yticks([])
    return chain, beads, first


def _fill_row(ax: Any, artists: tuple[Any, Any, Any], frames: np.ndarray, dims) -> None:
    chain, first_beads, span, length = _row(frames, dims)
    artists[0].set_data(chain[:, 0], chain[:, 1])
    artists[1].set_data(chain[:, 0], chain[:, 1])
    artists[2].set_data(first_beads[:, 0], first_beads[:, 1])
    ax.set_xlim(-0.55 * span, (len(frames) - 0.45) * span)
    ax.set_ylim(-0.55 * length, 0.55 * length)


def snapshot_row(ax: Any, frames: np.ndarray, dims: tuple[int, int], label: str) -> None:
    """Draw frames (k, N, 3) projected on ``dims`` side by side, time increasing to the right,
    into ``ax`` (bead 1 red, so a reader can follow the ends)."""
    _fill_row(ax, _style_row(ax, label), np.asarray(frames, dtype=float), dims)


def _check_frames(frames: Any) -> np.ndarray:
    pos = np.asarray(frames, dtype=float)
    if pos.ndim != 3 or pos.shape[0] < 1 or pos.shape[1] < 2 or pos.shape[2] != 3:
        raise ValueError(f"frames must have shape (k, N, 3) with k >= 1, N >= 2, got {pos.shape}")
    return pos


class StripFigure:
    """A strip figure (YZ, XZ, XY rows) that is redrawn with new frames in place.

    The app keeps one per session and redraws it once per period: no new artists, so no
    garbage (a new matplotlib Figure is a web of reference cycles that only the cyclic
    collector frees, late). Built without pyplot (no global state): any thread may draw.

    Parameters
    ----------
    width : float
        Figure width [inches]; the height follows (three rows).
    """

    def __init__(self, width: float = 12.0) -> None:
        from matplotlib.figure import Figure

        self.figure = Figure(figsize=(width, 0.325 * width))
        self._axes = self.figure.subplots(3, 1)
        self._rows = [_style_row(ax, name) for ax, (_, name) in zip(self._axes, PROJECTIONS)]
        self._title = self.figure.suptitle("", fontsize=9)

    def draw(self, frames: Any, title: str = "") -> Any:
        """Show ``frames`` (k, N, 3, oldest first) under ``title`` (one line, or two with a
        newline between the case and the measures); returns the ``Figure``."""
        pos = _check_frames(frames)
        for ax, artists, (dims, _) in zip(self._axes, self._rows, PROJECTIONS):
            _fill_row(ax, artists, pos, dims)
        self._title.set_text(title)
        top = 1.0 if not title else 0.86 if "\n" in title else 0.93
        self.figure.tight_layout(rect=(0.0, 0.0, 1.0, top))
        return self.figure

    def png(self, dpi: int = 100) -> bytes:
        """The figure as drawn, as PNG bytes."""
        buf = io.BytesIO()
        self.figure.savefig(buf, format="png", dpi=dpi)
        return buf.getvalue()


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
    _check_frames(frames)
    return StripFigure(width).draw(frames, title)


def strip_png(frames: Any, title: str = "", dpi: int = 100, width: float = 12.0) -> bytes:
    """``draw_strip`` as PNG bytes."""
    strip = StripFigure(width)
    strip.draw(frames, title)
    return strip.png(dpi)

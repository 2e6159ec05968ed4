"""Drawing helpers without viser: bead colours, inline-SVG panels and readout HTML.

The projection panels are inline SVG (cheap on both sides, no plotting library
in the browser, fixed axes so motion reads correctly). Every function is pure:
numbers in, strings or arrays out, so the tests check them directly.
"""

from __future__ import annotations

import html
import math
from pathlib import Path

import numpy as np

# the colour map lives below the CLI so that `fibersim export --format gltf` shares it
from fibersim.science.bend import bend_colors as bend_colors

STATIC_DIR = Path(__file__).resolve().parent.parent / "static"
PROJECTIONS = (
    ("XY", 0, 1, "flow X", "gradient Y"),
    ("XZ", 0, 2, "flow X", "vorticity Z"),
    ("YZ", 1, 2, "gradient Y", "vorticity Z"),
)


def _hex(rgb: np.ndarray) -> str:
    return "#{:02x}{:02x}{:02x}".format(*(int(c) for c in rgb))


def projection_svg(
    positions: np.ndarray, colors: np.ndarray, half_width: float, size: int = 110
) -> str:
    """Three inline SVG panels (XY, XZ, YZ) of bead centres relative to the centre of mass.

    Parameters
    ----------
    positions : (N, 3) bead centres, any origin (the mean is subtracted).
    colors : (N, 3) uint8 bead colours.
    half_width : float
        Fixed half range of both axes (bead diameters), so panels do not rescale.
    size : int
        Pixel size of each square panel.
    """
    rel = np.asarray(positions, float) - np.mean(positions, axis=0)
    scale = 0.5 * size / half_width
    radius = max(1.5, 0.5 * scale)
    fills = [_hex(c) for c in colors]  # once for the three panels
    panels = []
    for name, i, j, xlabel, ylabel in PROJECTIONS:
        u = 0.5 * size + scale * rel[:, i]
        v = 0.5 * size - scale * rel[:, j]  # SVG y grows downwards
        line = " ".join(f"{a:.1f},{b:.1f}" for a, b in zip(u, v))
        dots = "".join(
            f'<circle cx="{a:.1f}" cy="{b:.1f}" r="{radius:.1f}" fill="{c}"/>'
            for a, b, c in zip(u, v, fills)
        )
        panels.append(
            f'<svg class="proj" data-plane="{name}" width="{size}" height="{size}" '
            f'viewBox="0 0 {size} {size}" style="background:#f7f7f7;border:1px solid #ccc">'
            f'<line x1="0" y1="{size / 2}" x2="{size}" y2="{size / 2}" stroke="#ddd"/>'
            f'<line x1="{size / 2}" y1="0" x2="{size / 2}" y2="{size}" stroke="#ddd"/>'
            f'<polyline points="{line}" fill="none" stroke="#555" stroke-width="1"/>{dots}'
            f'<text x="3" y="11" font-size="10" fill="#333">{name}</text>'
            f'<text x="{size - 3}" y="{size - 3}" font-size="8" fill="#777" '
            f'text-anchor="end">{xlabel}</text>'
            f'<text x="3" y="{size - 3}" font-size="8" fill="#777">{ylabel} ^</text></svg>'
        )
    return '<div style="display:flex;gap:4px;justify-content:center">' + "".join(panels) + "</div>"


def scatter_svg(
    x: np.ndarray,
    y: np.ndarray,
    x_label: str,
    y_label: str,
    y_range: tuple[float, float] | None = None,
    width: int = 300,
    height: int = 130,
    title: str = "",
    x_range: tuple[float, float] | None = None,
) -> str:
    """A small scatter plot with axes (live Figs. 11-12 of the paper)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    left, bottom, top, right = 34, 18, 14, 8
    x_lo, x_hi = x_range or (0.0, max(1.0, float(x.max()) if x.size else 1.0))
    if y_range is None:
        if y.size:
            lo, hi = float(y.min()), float(y.max())
            pad = max(0.05 * (hi - lo), 0.02 * max(abs(hi), 1.0))
            y_range = (lo - pad, hi + pad)
        else:
            y_range = (0.0, 1.0)
    y_lo, y_hi = y_range
    pw, ph = width - left - right, height - top - bottom

    def px(a: np.ndarray) -> np.ndarray:
        return left + pw * (a - x_lo) / (x_hi - x_lo)

    def py(b: np.ndarray) -> np.ndarray:
        return top + ph * (1.0 - (b - y_lo) / (y_hi - y_lo))

    dots = "".join(
        f'<circle cx="{a:.1f}" cy="{b:.1f}" r="2.2" fill="#c33"/>' for a, b in zip(px(x), py(y))
    )

    def fmt(v: float) -> str:
        return f"{v:.3g}"

    return (
        f'<svg class="scatter" width="{width}" height="{height}" '
        f'style="background:#fff;border:1px solid #ccc">'
        f'<text x="{left}" y="10" font-size="10" fill="#333">{title}</text>'
        f'<rect x="{left}" y="{top}" width="{pw}" height="{ph}" fill="none" stroke="#999"/>'
        f'<text x="{left - 3}" y="{top + 8}" font-size="8" text-anchor="end">{fmt(y_hi)}</text>'
        f'<text x="{left - 3}" y="{top + ph}" font-size="8" text-anchor="end">{fmt(y_lo)}</text>'
        f'<text x="{left}" y="{height - 5}" font-size="8">{fmt(x_lo)}</text>'
        f'<text x="{left + pw}" y="{height - 5}" font-size="8" text-anchor="end">'
        f"{fmt(x_hi)}</text>"
        f'<text x="{left + pw / 2}" y="{height - 5}" font-size="9" text-anchor="middle">'
        f"{x_label}</text>"
        f'<text x="9" y="{top + ph / 2}" font-size="9" text-anchor="middle" '
        f'transform="rotate(-90 9 {top + ph / 2})">{y_label}</text>{dots}</svg>'
    )


def fmt_number(x: float, digits: int = 4) -> str:
    """A readout number: ``-`` for NaN, ``inf`` for infinity."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    if math.isinf(x):
        return "inf"
    return f"{x:.{digits}g}"


def readout_html(
    rows: list[tuple[str, str]], flag: str | None, error: str | None, notice: str
) -> str:
    """The readout table with the can't-keep-up flag and any error (styles: static/app.css)."""
    body = "".join(
        f"<tr><td class='key'>{k}</td><td><b>{_escape(v)}</b></td></tr>" for k, v in rows
    )
    parts = []
    if error:
        parts.append(f"<div class='fs-error sim-error'>paused: {_escape(error)}</div>")
    if flag:
        parts.append(f"<div class='fs-flag keepup-flag'>{_escape(flag)}</div>")
    parts.append(f"<table class='fs-readout'>{body}</table>")
    refused = " fs-refused" if notice.startswith("not applied") else ""
    title = html.escape(notice, quote=True)
    parts.append(f'<div class="fs-notice{refused}" title="{title}">{_escape(notice)}</div>')
    return "".join(parts)


def stylesheet_html() -> str:
    """``<style>`` element with static/app.css."""
    return "<style>" + (STATIC_DIR / "app.css").read_text(encoding="utf-8") + "</style>"


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def help_markdown() -> str:
    """The student help text (static/help.md)."""
    return (STATIC_DIR / "help.md").read_text(encoding="utf-8")

"""The writers' tools of ``fibersim reproduce``: the output folder, tables and charts.

Every output is written atomically (``fibersim.io.atomic``): a table of rounded numbers
(``write_rounded_csv``), a GitHub Markdown table (``markdown_table``), a chart through
matplotlib's Agg backend (``pyplot``, saved by ``fibersim.io.atomic.save_figure`` at
``FIGURE_DPI``).
"""

from __future__ import annotations

import math
import os
from typing import Any

from fibersim.io.atomic import save_figure, write_csv
from fibersim.io.outpath import check_output_dir

FIGURE_DPI = 90
"""Resolution of the reproduction charts [dots per inch]."""


def write_rounded_csv(path: str, header: list[str], rows: list[list[Any]]) -> None:
    """Atomically write a CSV table of ``header`` and ``rows`` (lists), floats with 10
    significant digits (``fibersim.io.atomic.write_csv``)."""
    write_csv(
        path,
        [
            dict(
                zip(header, (f"{v:.10g}" if isinstance(v, float) else v for v in row), strict=True)
            )
            for row in rows
        ],
        header,
    )


def pyplot():
    """matplotlib's pyplot on the Agg backend (no display needed), imported on first use."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def check_out_dir(out_dir: str) -> str:
    """Create the output folder; ValueError naming ``out`` for a bad path or a file."""
    if not isinstance(out_dir, str) or not out_dir:
        raise ValueError(f"out must be a directory path, got {out_dir!r}")
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        raise ValueError(f"out must be a directory, but {out_dir!r} is a file")
    check_output_dir(out_dir, "out")
    os.makedirs(out_dir, exist_ok=True)
    return out_dir


def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    """A GitHub markdown table (ends with a newline)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def number(x: float, fmt: str) -> str:
    """A number for a table; "-" for a missing (NaN) one, never the text 'nan'."""
    return "-" if isinstance(x, float) and math.isnan(x) else format(x, fmt)


def tolerance(x: float) -> str:
    """A tolerance as the docs write it: ``1e-4``, ``5e-4`` (not 0.0001, 1e-04)."""
    mant, _, exp = f"{x:e}".partition("e")
    return f"{float(mant):g}e{int(exp)}"


def degrees(x: float | None, fmt: str = ".2f") -> str:
    """An angle for a table or title; "-" when there is none (never "nan")."""
    return "-" if x is None else format(x, fmt)


def save_chart(fig, path: str) -> None:
    """Lay out ``fig`` tightly and save it atomically to ``path`` at ``FIGURE_DPI``."""
    fig.tight_layout()
    save_figure(fig, path, dpi=FIGURE_DPI)


def label_axes(ax, xlabel: str, ylabel: str, title: str, legend_size: int = 8) -> None:
    """Axis labels, title and legend of a one-panel chart."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=legend_size)

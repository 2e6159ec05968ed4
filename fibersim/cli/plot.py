"""`fibersim plot TABLE --out DIR`: charts from a sweep table (docs/SWEEPS.md)."""

from __future__ import annotations

import argparse

from fibersim.studies.plot import plot_table


def cmd_plot(args: argparse.Namespace) -> int:
    for path in plot_table(args.table, args.out, args.column, args.x, args.y, args.facet):
        print(path)
    return 0


def add_parser(subparsers) -> None:
    """Register ``fibersim plot TABLE --out DIR``."""
    p = subparsers.add_parser("plot", help="charts from a sweep table",
                              description="Draw coloured grids (like the paper's Table II) "
                                          "and rock-angle traces from a sweep table.")
    p.add_argument("table", help="results.parquet or results.csv of a sweep")
    p.add_argument("--out", required=True, help="folder for the PNG files")
    p.add_argument("--column", action="append", default=None,
                   help="summary column to grid (repeatable; default: drift, rates, period)")
    p.add_argument("--x", default=None, help="parameter across (bending_stiffness)")
    p.add_argument("--y", default=None, help="parameter down (orbit_constant)")
    p.add_argument("--facet", default=None, help="one panel per value (flow)")
    p.set_defaults(func=cmd_plot)

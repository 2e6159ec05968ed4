"""Docs that stay true: the numbers docs/*.md quote from an output are written by this tool.

A doc marks what it quotes, and ``fill`` rewrites the marked text from the committed output
(``docs/reproduce/*``), so a quote cannot drift from its output:

``<!-- generated: SOURCE#PART begin -->`` ... ``<!-- generated: SOURCE#PART end -->``
    a block copied from the Markdown output ``SOURCE`` (a path relative to docs/):
    ``#tableN`` its N-th table (1-based), ``#section:HEADING`` the lines under that heading
    (up to the next heading), ``#line:KEY`` the one line holding KEY.
``<!-- value: SOURCE :: ROW :: COL [:: K] -->TEXT<!-- /value -->``
    one number. In a Markdown table (``SOURCE@N``: only its N-th table) ROW is the first
    cell and COL the header of the cell; elsewhere ROW is a text the one line holding it
    contains and COL counts the numbers after it (1 = the first). In a CSV file ROW is
    ``name=value & ...`` (the one row with those values; also in a Markdown table, whose
    first column does not name a row alone) and COL a column. K picks the K-th
    number of the cell (default 1). The number is written in the shape TEXT has (its
    decimals or significant digits, an explicit ``+``, the exponent's form), so a doc
    rounds an output to fewer digits by writing fewer digits once. (``::``, not ``|``: a pipe
    would split a Markdown table's cell even inside a comment.)
``<!-- value: code:MODULE.NAME [:: deg] [:: K] -->TEXT<!-- /value -->``
    a constant of the code (``code:fibersim.integrators.base.MAX_TURN_PER_STEP``): the
    attribute's value, in degrees with ``deg`` (the code keeps angles in radians), the K-th
    item of a sequence with ``K`` (a dict's item of key ``K``). A doc that names a threshold
    or a default marks it so, and changes when the code does.

Usage (``make reproduce-docs`` runs ``reproduce``, ``make check-docs`` runs ``check`` and
``stale``; ``tests/test_docs_numbers.py`` runs ``check``'s comparison and the ledger's)::

    python -m tools.docgen reproduce [--only NAME ...] [--cheap]
                        # rerun outputs (OUTPUTS: each with its command), copy them into
                        # docs/reproduce/, then fill
    python -m tools.docgen fill         # rewrite every marked passage of docs/*.md
    python -m tools.docgen check        # exit 1 listing each passage that differs
    python -m tools.docgen stale [--keep DIR] [--only NAME ...]
                        # rerun the cheap outputs into a temporary folder, exit 1 when a
                        # committed one differs beyond its rounding (wall times excluded)
    python -m tools.docgen ledger [--write]
                        # the hand-typed numbers left (docs/hand-typed-numbers.txt)

The tool is developer tooling over this repository's docs, not part of the product: it lives
outside the ``fibersim`` layers (docs/ARCHITECTURE.md, "Docs tooling") and only runs the
product's public commands.
"""

from __future__ import annotations

import argparse
import csv
import importlib
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
LEDGER = DOCS / "hand-typed-numbers.txt"

# A marker quoted in backticks (`<!-- value: ... -->`) documents the syntax and is left alone.
BLOCK = re.compile(
    r"(?<!`)(<!-- generated: (?P<name>\S+) begin -->\n)(?P<body>.*?)"
    r"(<!-- generated: (?P=name) end -->)",
    re.S,
)
VALUE = re.compile(r"(?<!`)(<!-- value: (?P<spec>[^>]*?) -->)(?P<text>.*?)(<!-- /value -->)")
TOKEN = re.compile(r"(?<![\w.])[-+\u2212]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?(?![\w])")
SHAPE = re.compile(
    r"(?P<sign>[-+]?)(?P<int>\d*)(?:\.(?P<frac>\d*))?(?:[eE](?P<esign>[-+]?)(?P<exp>\d+))?"
)
DECIMAL = re.compile(r"(?<![\w.])[-+]?(?:\d+\.\d+|\d+(?:\.\d+)?[eE][-+]?\d+)(?![\w.])")
"""A number with a decimal point or an exponent."""
INTEGER = re.compile(r"(?<![\w.\-/:#])(?<!\d,)\d{3,}(?![\w.\-/:]|,\d)")
"""An integer of three or more digits standing alone (not part of a date, a path, a version or
an address): a measured threshold such as ``k_b* = 815``, a step count, a size."""
HAND_TYPED = re.compile(f"{DECIMAL.pattern}|{INTEGER.pattern}")
"""What the ledger counts: decimals, and integers of three or more digits (shorter ones are
bead counts, items and cores far more often than measurements)."""


class DocError(ValueError):
    """A marker names an output, a part or a cell that is not there (or not one)."""


# Sources ------------------------------------------------------------------------------
@dataclass(frozen=True)
class Table:
    """A Markdown table of an output: its header cells and rows of cells (stripped)."""

    header: list[str]
    rows: list[list[str]]
    lines: list[str]


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def tables(text: str) -> list[Table]:
    """Every Markdown table of ``text``, in order."""
    out, block = [], []
    for line in [*text.splitlines(), ""]:
        if line.startswith("|"):
            block.append(line)
            continue
        if len(block) >= 2:
            rows = [_cells(x) for x in block[2:]]
            out.append(Table(_cells(block[0]), rows, block))
        block = []
    return out


def _plain(cell: str) -> str:
    return cell.replace("**", "").replace("`", "").strip()


def read_source(source: str, docs: Path) -> str:
    path = docs / source
    if not path.is_file():
        raise DocError(f"{source}: no such output under {docs} (make reproduce-docs writes it)")
    return path.read_text()


def block_text(name: str, docs: Path) -> str:
    """The text a ``generated: name`` block holds (ends with a newline)."""
    source, _, part = name.partition("#")
    text = read_source(source, docs)
    lines = text.splitlines()
    if not part:
        body = lines[1:] if lines and lines[0].startswith("#") else lines
    elif m := re.fullmatch(r"table(\d+)", part):
        found = tables(text)
        n = int(m.group(1))
        if not 1 <= n <= len(found):
            raise DocError(f"{name}: {source} has {len(found)} tables, not a table {n}")
        body = found[n - 1].lines
    elif part.startswith("section:"):
        heading = part[len("section:") :].replace("_", " ")
        starts = [i for i, x in enumerate(lines) if re.fullmatch(r"#+ " + re.escape(heading), x)]
        if len(starts) != 1:
            raise DocError(f"{name}: {source} has {len(starts)} headings {heading!r}, not one")
        end = next(
            (j for j in range(starts[0] + 1, len(lines)) if lines[j].startswith("#")), len(lines)
        )
        body = lines[starts[0] + 1 : end]
    elif part.startswith("line:"):
        key = part[len("line:") :].replace("_", " ")
        body = [_one_line(lines, key, name)]
    else:
        raise DocError(f"{name}: unknown part {part!r} (tableN, section:HEADING, line:KEY)")
    while body and not body[0].strip():
        body = body[1:]
    while body and not body[-1].strip():
        body = body[:-1]
    return "\n".join(body) + "\n"


def _one_line(lines: list[str], key: str, what: str) -> str:
    hits = [x for x in lines if key in x]
    if len(hits) != 1:
        raise DocError(f"{what}: {len(hits)} lines hold {key!r}, not one")
    return hits[0]


def _numbers(text: str) -> list[str]:
    return [t.replace("\u2212", "-") for t in TOKEN.findall(text)]


def code_token(spec: str) -> str:
    """The number a ``value: code:MODULE.NAME [:: deg] [:: K]`` marker names."""
    parts = [p.strip() for p in spec.split("::")]
    path = parts[0][len("code:") :]
    names = path.split(".")
    obj: object = None
    for cut in range(len(names) - 1, 0, -1):
        try:
            obj = importlib.import_module(".".join(names[:cut]))
        except ImportError:
            continue
        for attr in names[cut:]:
            if not hasattr(obj, attr):
                raise DocError(f"value {spec!r}: {'.'.join(names[:cut])} has no {attr!r}")
            obj = getattr(obj, attr)
        break
    else:
        raise DocError(f"value {spec!r}: no module in {path!r}")
    for opt in parts[1:]:
        if opt == "deg":
            obj = math.degrees(obj)
        elif opt.isdigit() and not isinstance(obj, dict):
            obj = obj[int(opt) - 1]  # type: ignore[index]
        elif isinstance(obj, dict) and opt in obj:
            obj = obj[opt]
        else:
            raise DocError(f"value {spec!r}: unknown option {opt!r} (deg, an item number or a key)")
    if isinstance(obj, bool) or not isinstance(obj, (int, float)):
        raise DocError(f"value {spec!r}: {path} is {obj!r}, not a number")
    return repr(float(obj)) if isinstance(obj, float) else str(obj)


def cell_token(spec: str, docs: Path) -> str:
    """The number (as the output writes it) a ``value:`` marker names."""
    if spec.startswith("code:"):
        return code_token(spec)
    parts = [p.strip() for p in spec.split("::")]
    if len(parts) not in (3, 4):
        raise DocError(f"value {spec!r}: want 'SOURCE :: ROW :: COL [:: K]'")
    source, row, col = parts[:3]
    k = int(parts[3]) if len(parts) == 4 else 1
    source, _, only = source.partition("@")
    text = read_source(source, docs)
    if source.endswith(".csv"):
        want = _row_filter(row) or {}
        hits = [
            r
            for r in csv.DictReader(text.splitlines())
            if all(r.get(a) == b for a, b in want.items())
        ]
        if len(hits) != 1:
            raise DocError(f"value {spec!r}: {len(hits)} rows of {source} match, not one")
        if col not in hits[0]:
            raise DocError(f"value {spec!r}: {source} has no column {col!r}")
        cell = hits[0][col]
    else:
        found = tables(text)
        if only:
            found = [found[int(only) - 1]]
        cells = []
        for t in found:
            heads = [_plain(h) for h in t.header]
            by = _row_filter(row, heads)
            for r in t.rows:
                named = dict(zip(heads, map(_plain, r), strict=False))
                hit = _plain(r[0]) == row if by is None else by.items() <= named.items()
                if hit and col in heads:
                    cells.append(r[heads.index(col)])
        if len(cells) > 1:
            raise DocError(f"value {spec!r}: {len(cells)} cells of {source} match, not one")
        if cells:
            cell = cells[0]
        else:  # a line of prose or a bullet: the numbers after ROW
            line = _one_line(text.splitlines(), row, f"value {spec!r}")
            cell = line[line.index(row) + len(row) :]
            if not col.isdigit():
                raise DocError(f"value {spec!r}: no table cell ({row!r}, {col!r}) in {source}")
            k = int(col)
    tokens = _numbers(cell)
    if not 1 <= k <= len(tokens):
        raise DocError(f"value {spec!r}: the cell {cell!r} holds {len(tokens)} numbers, not {k}")
    return tokens[k - 1]


def _row_filter(row: str, heads: list[str] | None = None) -> dict[str, str] | None:
    """``"N=15 & kappas=(0.1, 0.1)"`` -> {"N": "15", "kappas": "(0.1, 0.1)"}: a row named by
    the values of some of its columns. With ``heads`` (a Markdown table's), None unless every
    name is one of them (then ROW is the first cell, which may hold "=" itself)."""
    pairs = [x.split("=", 1) for x in row.split("&")]
    if heads is not None and not all(len(x) == 2 and x[0].strip() in heads for x in pairs):
        return None
    if any(len(x) != 2 for x in pairs):
        raise DocError(f"row {row!r}: want 'column=value & ...'")
    return {a.strip(): b.strip() for a, b in pairs}


def render(shape: str, token: str) -> str:
    """``token`` (a number as an output writes it) in the shape of ``shape`` (as a doc does).

    Decimals (``0.7109``), significant digits with an exponent (``4.6e-5``: two, the
    exponent without leading zeros as written), an explicit ``+``. A token already in that
    shape is kept as written (``-0.00`` stays).
    """
    old, new = SHAPE.fullmatch(shape.replace("\u2212", "-")), SHAPE.fullmatch(token)
    if old is None or new is None or not (old["int"] or old["frac"]):
        raise DocError(f"cannot write {token!r} in the shape of {shape!r}")
    value = float(token)
    if old["exp"] is not None:
        digits = (old["int"] + (old["frac"] or "")).lstrip("0") or "0"
        text = f"{value:.{max(len(digits) - 1, 0)}e}"
        mant, _, exp = text.partition("e")
        esign, edigits = ("-" if exp.startswith("-") else "+"), exp.lstrip("+-")
        width = len(old["exp"]) if old["exp"].startswith("0") else 1
        edigits = edigits.lstrip("0").rjust(width, "0")
        esign = esign if esign == "-" or old["esign"] == "+" else ""
        out = f"{mant}{'e' if 'e' in shape else 'E'}{esign}{edigits}"
    elif old["frac"] is not None:
        out = f"{value:.{len(old['frac'])}f}"
    else:
        out = str(round(value)) if math.isfinite(value) else token
    if old["sign"] == "+" and not out.startswith("-"):
        out = "+" + out
    if old["sign"] == "" and out.startswith("+"):
        out = out[1:]
    return out


def fill_text(text: str, docs: Path = DOCS) -> str:
    """``text`` with every marked block and value rewritten from the outputs under ``docs``."""

    def block(m: re.Match[str]) -> str:
        return m.group(1) + block_text(m["name"], docs) + m.group(4)

    def value(m: re.Match[str]) -> str:
        return m.group(1) + render(m["text"], cell_token(m["spec"], docs)) + m.group(4)

    return VALUE.sub(value, BLOCK.sub(block, text))


def passages(text: str) -> Iterator[tuple[str, str]]:
    """(marker, text) of every generated block and value of ``text``."""
    for m in BLOCK.finditer(text):
        yield f"generated: {m['name']}", m["body"]
    for m in VALUE.finditer(text):
        yield f"value: {m['spec']}", m["text"]


def differences(doc: Path, docs: Path = DOCS) -> list[str]:
    """The marked passages of ``doc`` that differ from their regeneration (empty: in place)."""
    text = doc.read_text()
    try:
        filled = fill_text(text, docs)
    except DocError as exc:
        return [f"{doc.name}: {exc}"]
    if filled == text:
        return []
    ours, theirs = list(passages(text)), list(passages(filled))
    return [
        f"{doc.name}: {marker}: written {old.strip()!r}, regenerated {new.strip()!r}"
        for (marker, old), (_, new) in zip(ours, theirs, strict=True)
        if old != new
    ]


def doc_files(docs: Path = DOCS) -> list[Path]:
    return sorted(docs.glob("*.md"))


# Hand-typed numbers ------------------------------------------------------------------
CODE_SPAN = re.compile(r"(`+)(?!`).*?(?<!`)\1(?!`)")
"""An inline code span: a command, a flag's value, a name of the code (its numbers are inputs)."""


OWN_BLOCK = re.compile(
    r"<!-- (?P<tag>[\w-]+): begin \(generated by [^)]*\) -->.*?<!-- (?P=tag): end -->", re.S
)
"""A block the code writes itself and a test compares (``<!-- parameters: begin (generated by
fibersim.parameters.markdown_table) -->`` ... ``<!-- parameters: end -->`` in docs/CLI.md):
generated, so not hand-typed."""


def prose_lines(text: str) -> Iterator[tuple[str, str]]:
    """(section heading, line) of each line of ``text`` outside the marked passages, fenced
    and indented code blocks and inline code spans: the text a reader takes as the doc's
    own claims. Numbers in code are a command's inputs, checked by running or parsing the
    command (``tests/test_docs_numbers.py``), not quotes of its outputs."""
    bare = VALUE.sub(r"\1\4", BLOCK.sub(r"\1\4", OWN_BLOCK.sub("", text)))
    bare = re.sub(r"<!--.*?-->", "", bare, flags=re.S)
    heading, fenced, indented, blank = "(top)", False, False, True
    for line in bare.splitlines():
        if line.lstrip().startswith("```"):
            fenced = not fenced
            continue
        indented = line.startswith("    ") and (indented or blank)
        blank = not line.strip()
        if fenced or indented:
            continue
        if line.startswith("#"):
            heading = line.lstrip("#").strip()
            continue
        yield heading, CODE_SPAN.sub("", line)


def hand_typed(text: str) -> list[tuple[str, str]]:
    """(section heading, number) of each hand-typed number (``HAND_TYPED``) of the prose
    (``prose_lines``)."""
    return [(h, n) for h, line in prose_lines(text) for n in HAND_TYPED.findall(line)]


def ledger_text(docs: Path = DOCS) -> str:
    """The ledger: every hand-typed number of docs/*.md by doc and section."""
    lines = [
        "# Hand-typed numbers of docs/*.md (decimals, integers of 3+ digits) in the prose:",
        "# outside the generated passages and the code (commands and their inputs), by section.",
        "# Written by `python -m tools.docgen ledger --write` after rerunning the command the",
        "# section names for a number you changed; tests/test_docs_numbers.py compares it.",
    ]
    for doc in doc_files(docs):
        found = hand_typed(doc.read_text())
        if not found:
            continue
        lines.append(f"\n[{doc.name}] {len(found)}")
        by: dict[str, list[str]] = {}
        for heading, n in found:
            by.setdefault(heading, []).append(n)
        lines += [f"{h}: {' '.join(ns)}" for h, ns in by.items()]
    return "\n".join(lines) + "\n"


# Stale outputs -----------------------------------------------------------------------
@dataclass(frozen=True)
class Output:
    """Committed outputs the docs quote, and the one command that writes them.

    ``command`` runs from the repository root with ``{out}`` (its folder) and ``{py}`` (this
    Python); ``files`` maps each file it writes to its committed path under docs/.
    ``cheap``: rerun by ``stale`` (``make check-docs``, a few minutes in all), with
    ``stale_args`` appended (fewer repeats of a timing: wall times are not compared); every
    output is rerun by ``reproduce`` (``make reproduce-docs``).
    """

    name: str
    command: str
    files: dict[str, str]
    cheap: bool = False
    stale_args: str = ""


def _reproduce(name: str, args: str, results: tuple[str, ...], suffix: str, cheap: bool) -> Output:
    """``fibersim reproduce ARGS``: RESULT.md/.csv committed as RESULT{suffix}.md/.csv."""
    files = {f"{r}.{ext}": f"reproduce/{r}{suffix}.{ext}" for r in results for ext in ("md", "csv")}
    return Output(name, f"{{py}} -m fibersim reproduce {args} --out {{out}}", files, cheap)


PAPER_RESULTS = (
    *("fig4", "fig5", "fig6", "table1", "fig7", "fig8", "fig9", "fig10", "fig11", "fig12"),
    *("table2", "table3", "figs13-17"),
)
PAPER_CHARTS = ("fig4", "fig5", "fig6", "table1", "fig7", "fig8", "fig9")
FLEX_CHARTS = (
    *("fig10", "fig11", "fig12", "table2", "table3", "classes"),
    *("fig13", "fig14", "fig15", "fig16", "fig17"),
)
OUTPUTS: tuple[Output, ...] = (
    Output(
        "paper",
        "{py} -m fibersim reproduce all --out {out}",
        {
            **{f"{r}.{e}": f"reproduce/{r}.{e}" for r in PAPER_RESULTS for e in ("md", "csv")},
            "timings.md": "reproduce/timings.md",
            # the charts the docs show, beside the numbers they are drawn from
            **{f"{r}.png": f"figures/{r}.png" for r in PAPER_CHARTS},
            **{f"{r}.png": f"figures/flex/{r}.png" for r in FLEX_CHARTS},
        },
    ),
    _reproduce(
        "table2-equivalent", "table2 --c0-mapping equivalent", ("table2",), "-equivalent", False
    ),
    _reproduce(
        "table2-curvature-0.02",
        "table2 --intrinsic-curvature 0.02",
        ("table2",),
        "-curvature-0.02",
        False,
    ),
    Output(
        "rigid-rpy",
        "{py} -m fibersim reproduce fig4 fig5 --hydrodynamics rpy --out {out}",
        {f"{r}-rpy.{e}": f"reproduce/{r}-rpy.{e}" for r in ("fig4", "fig5") for e in ("md", "csv")},
    ),
    _reproduce("sensitivity", "sensitivity", ("sensitivity",), "", False),  # ~40 min
    _reproduce("table2-rpy", "table2 --hydrodynamics rpy", ("table2",), "-rpy", False),
    _reproduce("table3-rpy", "table3 --hydrodynamics rpy", ("table3",), "-rpy", False),
    _reproduce("table2-quick", "table2 --quick", ("table2",), "-quick", True),
    _reproduce(
        "table2-quick-rpy", "table2 --quick --hydrodynamics rpy", ("table2",), "-quick-rpy", True
    ),
    Output(
        "survey",
        "{py} -m fibersim.studies.survey 10 --out {out}",
        {"survey.md": "reproduce/survey.md", "survey.csv": "reproduce/survey.csv"},
        cheap=True,
    ),
    Output(
        "rpy-cost",
        "{py} benchmarks/rpy_cost.py --out {out}",
        {"rpy-cost.md": "reproduce/rpy-cost.md"},
        cheap=True,
        stale_args=" --repeats 1",
    ),
    Output(
        "bench",  # wall times choose the cheapest runs of its tables: not rerun by `stale`
        "{py} -m fibersim bench --out {out}",
        {
            f"{name}": f"figures/{name}"
            for name in (
                "summary.md",
                "work_precision.csv",
                "stability.csv",
                "scaling.csv",
                "targets.csv",
                "work_precision.png",
                "stability.png",
                "scaling.png",
            )
        },
    ),
    Output(
        "app-bench",  # timings only (nothing a rerun must reproduce): not rerun by `stale`
        "{py} benchmarks/app_bench.py --out {out}",  # with one headless Chromium (~3 min)
        {"app-bench.md": "reproduce/app-bench.md"},
    ),
    Output(
        "buckling",
        "{py} -m fibersim modes --flow planar-extension --beads 8 15 30 --out {out}/planar && "
        "{py} -m fibersim modes --flow uniaxial-extension --beads 15 --out {out}/uniaxial",
        {
            "planar/buckling.md": "reproduce/buckling-planar.md",
            "uniaxial/buckling.md": "reproduce/buckling-uniaxial.md",
            "planar/buckling.csv": "figures/buckling.csv",
            "planar/buckling.png": "figures/buckling.png",
        },
        cheap=True,
    ),
    Output(
        "near-wall-grid",
        "{py} benchmarks/near_wall_grid.py --out {out}",
        {"near-wall-grid.md": "reproduce/near-wall-grid.md"},
        cheap=True,
    ),
    Output(
        "curvature-map",
        "{py} benchmarks/curvature_map.py --orbits inf --stiffnesses 20 50 100 200 --periods 5 "
        "--jobs 2 --out {out}",
        {"curvature_map.md": "reproduce/curvature-map.md"},
        cheap=True,
    ),
    Output(
        "curvature-map-table3-orbits",
        "{py} benchmarks/curvature_map.py --orbits 0.1 0.2 0.5 --stiffnesses 20 50 100 200 "
        "--periods 5 --jobs 2 --out {out}",
        {
            "curvature_map.md": "reproduce/curvature-map-table3-orbits.md",
            "curvature_map.csv": "figures/flex/curvature_map_table3_orbits.csv",
        },
    ),
    Output(
        "curvature-map-table3-orbits-azimuth90",
        "{py} benchmarks/curvature_map.py --orbits 0.1 0.2 0.5 --stiffnesses 20 50 100 200 "
        "--periods 5 --jobs 2 --azimuths 90 --out {out}",
        {
            "curvature_map.md": "reproduce/curvature-map-table3-orbits-azimuth90.md",
            "curvature_map.csv": "figures/flex/curvature_map_table3_orbits_azimuth90.csv",
        },
    ),
    Output(
        "continuum-limit",
        "{py} benchmarks/continuum_limit.py --chart {out}/continuum_limit.png "
        "--markdown {out}/continuum_limit.md",
        {
            "continuum_limit.md": "reproduce/continuum_limit.md",
            "continuum_limit.png": "figures/continuum_limit.png",
        },
        cheap=True,
    ),
    Output(
        "curvature-map-inf-mu-bar",
        "{py} benchmarks/curvature_map.py --orbits inf --azimuths 0 --stiffnesses 10 20 50 70 "
        "100 200 300 500 --periods 5 --jobs 2 --out {out}",
        {"curvature_map.csv": "figures/flex/curvature_map_inf.csv"},
    ),
    Output(
        "continuum-class-map",
        "{py} benchmarks/continuum_limit.py --class-map --markdown {out}/continuum_class_map.md",
        {"continuum_class_map.md": "reproduce/continuum_class_map.md"},
        cheap=True,
    ),
    Output(
        "accuracy-claims",
        "{py} benchmarks/accuracy_claims.py --out {out}",
        {"accuracy-claims.md": "reproduce/accuracy-claims.md"},
        cheap=True,
    ),
    # docs/VALIDATION.md
    Output(
        "linear-flow-checks",  # ~1 min of CPU (2 min on the shared machine)
        "{py} benchmarks/linear_flow_checks.py --out {out}",
        {"linear-flow-checks.md": "reproduce/linear-flow-checks.md"},
        cheap=True,
    ),
    Output(
        "rpy-drift",  # ~2.5 min
        "{py} benchmarks/rpy_drift.py --out {out}",
        {"rpy-drift.md": "reproduce/rpy-drift.md"},
        cheap=True,
    ),
    Output(
        "continuum-shear-onset",  # ~35 s of CPU
        "{py} benchmarks/continuum_limit.py --shear-onset "
        "--markdown {out}/continuum_shear_onset.md",
        {"continuum_shear_onset.md": "reproduce/continuum_shear_onset.md"},
        cheap=True,
    ),
    # docs/INTEGRATORS.md
    Output(
        "tolerance-study",  # ~7 min of CPU (2 workers): not rerun by `stale`
        "{py} benchmarks/tolerance_study.py --out {out}",
        {"tolerance-study.md": "reproduce/tolerance-study.md"},
    ),
    Output(
        "profile-step",  # timings only (nothing a rerun must reproduce): not rerun by `stale`
        "{py} benchmarks/profile_step.py --out {out}",
        {"profile-step.md": "reproduce/profile-step.md"},
    ),
    Output(
        "method-costs",  # CPU times choose its verdicts (~4 min): not rerun by `stale`
        "{py} benchmarks/method_costs.py --calibration --out {out}",
        {"method-costs.md": "reproduce/method-costs.md"},
    ),
    Output(
        "rpy-cost-scaling",  # timings only: not rerun by `stale`
        "{py} benchmarks/rpy_cost.py --scaling --out {out}",
        {"rpy-cost-scaling.md": "reproduce/rpy-cost-scaling.md"},
    ),
    Output(
        "targets",  # issue 26's speed targets, CPU times only (minutes): not rerun by `stale`
        "{py} benchmarks/targets.py --out {out}",
        {"targets.md": "reproduce/targets.md"},
    ),
    # docs/APP.md (timings, not rerun by `stale`, except where said)
    Output(
        "app-visitors",
        "{py} benchmarks/app_bench.py --visitors 1,5,10,30 --scheduler --out {out}",
        {"app-visitors.md": "reproduce/app-visitors.md"},
    ),
    *(
        Output(
            f"app-visitors-budget-{budget}",
            f"{{py}} benchmarks/app_bench.py --visitors 30 --frame-budget {budget} --out {{out}}",
            {"app-visitors.md": f"reproduce/app-visitors-budget-{budget}.md"},
        )
        for budget in (900, 720)
    ),
    Output(
        "app-startup",  # --cold empties this checkout's numba cache first
        "{py} benchmarks/app_startup.py --cold --out {out}",
        {"app-startup.md": "reproduce/app-startup.md"},
    ),
    Output(
        "app-startup-browser",
        "{py} benchmarks/app_startup.py --browser --repeats 5 --out {out}",
        {"app-startup-browser.md": "reproduce/app-startup-browser.md"},
    ),
    Output(
        "app-dense-output",  # CPU times (~4 min): not rerun by `stale`
        "{py} benchmarks/app_dense_output.py --periods 1 --out {out}",
        {"app-dense-output.md": "reproduce/app-dense-output.md"},
    ),
    Output(
        "eye-periods",  # deterministic: the classes and margins of the examples, seconds
        "{py} benchmarks/eye_periods.py --out {out}/eye --markdown {out}/eye-periods.md",
        {"eye-periods.md": "reproduce/eye-periods.md"},
        cheap=True,
    ),
    # docs/VALIDATION.md (flexible fibers)
    Output(
        "flex-checks-euler",  # about a minute, longer under load
        "{py} benchmarks/flex_checks.py euler --out {out}",
        {"flex_checks_euler.md": "reproduce/flex_checks_euler.md"},
        cheap=True,
    ),
    Output(
        "flex-checks-wall",
        "{py} benchmarks/flex_checks.py wall --out {out}",
        {"flex_checks_wall.md": "reproduce/flex_checks_wall.md"},
        cheap=True,
    ),
    Output(
        "flex-checks-symmetry",  # 2-6 minutes
        "{py} benchmarks/flex_checks.py symmetry --out {out}",
        {"flex_checks_symmetry.md": "reproduce/flex_checks_symmetry.md"},
        cheap=True,
    ),
    Output(
        "modes",  # 10-40 minutes
        "{py} -m fibersim modes --out {out}",
        {"modes.csv": "reproduce/modes.csv"},
    ),
    Output(
        "modes-orbit",
        "{py} -m fibersim modes --orbit-constant 0.5 --bending-stiffness 20 50 100 --out {out}",
        {"modes.csv": "reproduce/modes-orbit.csv"},
    ),
    Output(
        "modes-lengths",
        "{py} -m fibersim modes --beads 10 20 --bending-stiffness 20 50 100 --out {out}",
        {"modes.csv": "reproduce/modes-lengths.csv"},
    ),
)
"""Every output under docs/reproduce/ (and ``fibersim bench``'s under docs/figures/) and its
command: the one list ``make reproduce-docs``
(all of them) and ``make check-docs`` (the cheap ones) read."""

WALL_TIME = re.compile(r"wall|time \(s\)|\bs per\b|per period \(s\)|load average|^s$", re.I)
"""Headers of table columns holding wall times (not compared: they measure the machine)."""


SIGNED_ZERO = re.compile(r"(?<![\d.])[+-](?=0(?:\.0+)?(?![\d.]))")
"""The sign of a number rounded to zero (``-0.00``, ``+0.00``): round-off's, not a result's."""


def _unsigned_zeros(text: str) -> str:
    return SIGNED_ZERO.sub("", text)


def compare_outputs(committed: str, fresh: str) -> list[str]:
    """The differences of two versions of an output, beyond their rounding, wall times excluded.

    Tables are compared cell by cell (columns whose header names a wall time skipped), the
    other lines number by number (a line naming a wall time skipped); every number must be
    written the same (both are rounded by the same writer, so any change of a rounded digit
    is a change of the result), except the sign of a number rounded to zero. Text that is
    not a number must match too.
    """
    committed, fresh = _unsigned_zeros(committed), _unsigned_zeros(fresh)
    out = []
    a_lines, b_lines = committed.splitlines(), fresh.splitlines()
    a_tab, b_tab = tables(committed), tables(fresh)
    if len(a_tab) != len(b_tab):
        return [f"{len(a_tab)} tables committed, {len(b_tab)} regenerated"]
    for t, (ta, tb) in enumerate(zip(a_tab, b_tab, strict=True), 1):
        if ta.header != tb.header or len(ta.rows) != len(tb.rows):
            out.append(f"table {t}: header or row count differs")
            continue
        skip = {i for i, h in enumerate(ta.header) if WALL_TIME.search(h)}
        for ra, rb in zip(ta.rows, tb.rows, strict=True):
            for i, (ca, cb) in enumerate(zip(ra, rb, strict=True)):
                if i not in skip and ca != cb:
                    out.append(
                        f"table {t}, row {ra[0]!r}, column {ta.header[i]!r}: {ca!r} -> {cb!r}"
                    )
    prose_a = [x for x in a_lines if not x.startswith("|")]
    prose_b = [x for x in b_lines if not x.startswith("|")]
    if len(prose_a) != len(prose_b):
        return [*out, f"{len(prose_a)} lines of text committed, {len(prose_b)} regenerated"]
    for la, lb in zip(prose_a, prose_b, strict=True):
        if la != lb and not WALL_TIME.search(la):
            out.append(f"{la!r} -> {lb!r}")
    return out


CSV_RTOL = 1e-6
"""Relative tolerance of a CSV number (written with 10 significant digits, which round-off in
the last steps of a run may change; a result that moved shows in the Markdown's rounding)."""


def compare_csv(committed: str, fresh: str) -> list[str]:
    """Row-by-row differences of two CSV outputs beyond ``CSV_RTOL`` (wall-time columns
    skipped; text cells compared as written)."""
    ra, rb = list(csv.DictReader(committed.splitlines())), list(csv.DictReader(fresh.splitlines()))
    if len(ra) != len(rb):
        return [f"{len(ra)} rows committed, {len(rb)} regenerated"]
    out = []
    for i, (a, b) in enumerate(zip(ra, rb, strict=True)):
        for k in a:
            x, y = a.get(k) or "", b.get(k) or ""
            if WALL_TIME.search(k) or x == y:
                continue
            try:
                fx, fy = float(x), float(y)
            except ValueError:
                out.append(f"row {i + 1}, column {k!r}: {x!r} -> {y!r}")
                continue
            if not math.isclose(fx, fy, rel_tol=CSV_RTOL, abs_tol=CSV_RTOL * 1e-3):
                out.append(f"row {i + 1}, column {k!r}: {x!r} -> {y!r}")
    return out


def compare_file(committed: Path, fresh: Path) -> list[str]:
    """``compare_csv`` or ``compare_outputs`` of two files, each difference named by the file."""
    if not committed.is_file():
        return [f"{committed.name}: not committed"]
    if not fresh.is_file():
        return [f"{committed.name}: not written by the command"]
    if committed.suffix not in (".md", ".csv"):
        return []  # a chart: copied by `reproduce`, not compared
    a, b = committed.read_text(), fresh.read_text()
    found = compare_csv(a, b) if committed.suffix == ".csv" else compare_outputs(a, b)
    return [f"{committed.name}: {p}" for p in found]


def _shown(o: Output) -> str:
    """``o``'s command as a person would type it."""
    return o.command.format(py="python", out="DIR")


def run_output(o: Output, out: Path, extra: str = "") -> tuple[int, str, float]:
    """Run ``o``'s command into ``out`` (created); (exit code, stderr tail, seconds)."""
    out.mkdir(parents=True, exist_ok=True)
    cmd = o.command.format(py=sys.executable, out=out) + extra
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    start = time.perf_counter()
    proc = subprocess.run(cmd, shell=True, cwd=ROOT, env=env, capture_output=True, text=True)
    return proc.returncode, proc.stderr[-2000:], time.perf_counter() - start


def stale(names: list[str] | None = None, keep: str | None = None) -> int:
    """Rerun the cheap outputs into a temporary folder; 1 when a committed one is stale."""
    failures = 0
    chosen = [o for o in OUTPUTS if o.cheap and (not names or o.name in names)]
    base = Path(keep) if keep else Path(tempfile.mkdtemp(prefix="check-docs-"))
    try:
        for o in chosen:
            code, err, took = run_output(o, base / o.name, o.stale_args)
            if code != 0:
                print(f"FAIL {o.name}: exited {code} after {took:.1f} s\n{err}")
                failures += 1
                continue
            problems = [
                p
                for made, committed in o.files.items()
                for p in compare_file(DOCS / committed, base / o.name / made)
            ]
            print(
                f"{'FAIL' if problems else 'ok'} {o.name} ({took:.1f} s): {_shown(o)}{o.stale_args}"
            )
            for p in problems:
                print(f"    {p}")
            failures += bool(problems)
    finally:
        if not keep:
            shutil.rmtree(base, ignore_errors=True)
    if failures:
        print(
            f"{failures} committed output(s) differ from what today's code writes: run "
            "`make reproduce-docs` (or `python -m tools.docgen reproduce --only NAME`) and commit"
        )
    return 1 if failures else 0


def reproduce(names: list[str] | None, out_root: str, cheap_only: bool = False) -> int:
    """Rerun outputs (fresh folders under ``out_root``), copy them into docs/reproduce/, fill."""
    chosen = [o for o in OUTPUTS if (not names or o.name in names) and (o.cheap or not cheap_only)]
    for o in chosen:
        out = Path(out_root) / o.name
        shutil.rmtree(out, ignore_errors=True)  # no stored runs of older code are reused
        print(f"{o.name}: {_shown(o)}", flush=True)
        code, err, took = run_output(o, out)
        if code != 0:
            print(f"FAIL {o.name}: exited {code} after {took:.1f} s\n{err}")
            return 1
        for made, committed in o.files.items():
            shutil.copyfile(out / made, DOCS / committed)
        print(f"  {took:.1f} s, copied {', '.join(o.files.values())}", flush=True)
    return fill_docs()


def fill_docs(docs: Path = DOCS) -> int:
    """Rewrite every marked passage of docs/*.md; 1 (naming it) when a marker has no source."""
    for doc in doc_files(docs):
        text = doc.read_text()
        try:
            filled = fill_text(text, docs)
        except DocError as exc:
            print(f"{doc.name}: {exc}")
            return 1
        if filled != text:
            doc.write_text(filled)
            print(f"filled {doc.relative_to(ROOT) if doc.is_relative_to(ROOT) else doc}")
    return 0


# CLI ----------------------------------------------------------------------------------
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m tools.docgen", description=__doc__.splitlines()[0]
    )
    sub = parser.add_subparsers(dest="verb", required=True)
    names = [o.name for o in OUTPUTS]
    sub.add_parser("fill", help="rewrite every marked passage of docs/*.md from its output")
    sub.add_parser("check", help="exit 1 when a marked passage differs from its output")
    p = sub.add_parser("stale", help="rerun the cheap outputs; exit 1 when one is stale")
    p.add_argument("--keep", help="write the reruns here and keep them")
    p.add_argument("--only", nargs="+", choices=[o.name for o in OUTPUTS if o.cheap])
    p = sub.add_parser("reproduce", help="rerun outputs into docs/reproduce/, then fill")
    p.add_argument("--only", nargs="+", choices=names)
    p.add_argument("--cheap", action="store_true", help="only the outputs `stale` reruns")
    p.add_argument("--out", default="out/docs", help="work folder (default out/docs)")
    p = sub.add_parser("ledger", help="print (or --write) the hand-typed numbers left")
    p.add_argument("--write", action="store_true")
    args = parser.parse_args(argv)
    if args.verb == "fill":
        return fill_docs()
    if args.verb == "check":
        problems = [p for doc in doc_files() for p in differences(doc)]
        print("\n".join(problems) or "every marked passage is in place")
        return 1 if problems else 0
    if args.verb == "stale":
        return stale(args.only, args.keep)
    if args.verb == "reproduce":
        return reproduce(args.only, args.out, args.cheap)
    text = ledger_text()
    if args.write:
        LEDGER.write_text(text)
        print(f"wrote {LEDGER.relative_to(ROOT)}")
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The one registry of reproductions, the command's options, and ``all``.

``REGISTRY`` maps each name of ``fibersim reproduce NAME`` to its ``Reproduction`` spec
(compute, writer, quick and full settings, the reading options it takes), in the paper's
order; the sensitivity study comes last and is not part of ``all``. Everything the command
needs to know about a result is read from its spec: the valid names, which results take
``--hydrodynamics`` or the reading options, what ``all`` runs.
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import asdict
from typing import Any

from fibersim.io.atomic import write_text
from fibersim.studies.reproduce import flexible, rigid, wall
from fibersim.studies.reproduce.base import Reproduction, Session
from fibersim.studies.reproduce.reading import DEFAULT_READING, READING_OPTIONS, Reading

REGISTRY: dict[str, Reproduction] = {
    spec.name: spec for spec in (*rigid.SPECS, *wall.SPECS, *flexible.SPECS)
}
"""Every reproduction by name, in the paper's order (then the sensitivity study)."""
NAMES = tuple(REGISTRY)
"""The names ``fibersim reproduce`` takes (besides ``all``)."""
PAPER_NAMES = tuple(name for name, spec in REGISTRY.items() if spec.paper)
"""The paper's results: what ``all`` runs."""

_ALL_OPTIONS = frozenset(READING_OPTIONS)


READING_RTOL_RANGE = (1e-12, 1e-2)
"""The ``--rtol`` a reading of ``fibersim reproduce`` accepts (its message says it again)."""


def _names_taking(option: str | None = None) -> list[str]:
    """Sorted names that take ``option`` (None: every reading option)."""
    return sorted(
        n
        for n, s in REGISTRY.items()
        if (s.reading_options == _ALL_OPTIONS if option is None else option in s.reading_options)
    )


def reading_from_args(name: str, args: argparse.Namespace) -> Reading:
    """The ``Reading`` the command line asks for (ValueError for a misplaced or bad option).

    A result takes the options of its spec's ``reading_options``; ``all`` takes every one
    (they apply to its flexible results) but ``--hydrodynamics``.
    """
    given = {k: getattr(args, k) for k in READING_OPTIONS if getattr(args, k, None) is not None}
    takes = _ALL_OPTIONS if name == "all" else REGISTRY[name].reading_options
    if given.get("hydrodynamics", "free-draining") != "free-draining" and (
        name not in _names_taking("hydrodynamics")
    ):
        raise ValueError(
            f"{name} takes no --hydrodynamics {given['hydrodynamics']} (only the "
            "period scan and the flexible results run with bead interactions; "
            "the wall results refuse them): name the results that take it: "
            f"{', '.join(_names_taking('hydrodynamics'))}"
        )
    if not set(given) <= takes:
        options = ", ".join("--" + k.replace("_", "-") for k in given)
        raise ValueError(
            f"{name} takes no reading options (got {options}); they apply to "
            f"the flexible results ({', '.join(_names_taking())}) and all"
        )
    lo, hi = READING_RTOL_RANGE
    if "rtol" in given and not (lo <= given["rtol"] <= hi):
        raise ValueError(f"rtol must be in [1e-12, 1e-2], got {given['rtol']!r}")
    return Reading(**{**asdict(DEFAULT_READING), **given})


def reproduce_all(
    out_dir: str,
    quick: bool = False,
    reading: Reading = DEFAULT_READING,
    session: Session | None = None,
) -> dict[str, Any]:
    """Every paper result in order; returns {name: numbers} plus ``wall_times_s``.

    ``reading`` applies to the flexible results (docs/VALIDATION.md, "Sensitivity"); one
    ``session`` (a fresh one if None) is shared by all of them.
    """
    session = Session() if session is None else session
    results, walls = {}, {}
    for name in PAPER_NAMES:
        spec = REGISTRY[name]
        start = time.perf_counter()
        own = reading if spec.reading_options == _ALL_OPTIONS else DEFAULT_READING
        results[name] = spec.run(out_dir, quick, own, session)
        walls[name] = time.perf_counter() - start
    results["wall_times_s"] = walls
    lines = ["# Reproduction wall times (s)\n"] + [f"- {k}: {v:.1f}" for k, v in walls.items()]
    lines.append(f"- total: {sum(walls.values()):.1f}")
    write_text(os.path.join(out_dir, "timings.md"), "\n".join(lines) + "\n")
    return results

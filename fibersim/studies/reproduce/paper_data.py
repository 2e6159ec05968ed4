"""The paper's data: its grids and its results as read from the scan (Skjetne, Ross &
Klingenberg 1997).

Nothing here runs or writes anything. The rigid and wall grids of Secs. III A-B, the
flexible grids of Sec. III C, and Tables II and III as read from the damaged scan, each
cell with the source of its reading (the paper's prose, the table's scan, or illegible;
docs/VALIDATION.md, "Flexible fibers"). Dimensionless; periods in strain units.
"""

from __future__ import annotations

import math
from typing import Any

# ---------------------------------------------------------------------------------------
# Secs. III A-B: rigid fibers and the wall
# ---------------------------------------------------------------------------------------
KAPPA_PAIRS = ((0.1, 0.1), (0.1, 0.0))
"""``(kappa1, kappa2)`` of Figs. 4-5 (squares and circles of the paper)."""

FIG4_ORBITS = (0.05, 0.1, 0.2, 0.5, 2.0, 189.0)
"""The paper's orbit constants for the period scan (Sec. III A)."""

TABLE1_ORBITS = (math.inf, 2.0, 0.5, 0.1, 0.05)
FIG6_ORBITS = (0.05, 0.1, 0.5)
WALL_FIBER: dict[str, Any] = {"beads": 15, "kappa1": 0.0, "kappa2": 0.1}
"""Fig. 7 fiber (paper: N = 15, kappa1 = 0, kappa2 = 0.1); used for Figs. 8-9 as well."""
FIG8_ORBITS = (0.05, 0.1, 0.5, math.inf)
FIG8_CASES = (("shear", 30.0), ("shear", 2500.0), ("parabolic", 2500.0))

# ---------------------------------------------------------------------------------------
# Sec. III C: flexible fibers, the grids and Tables II-III as read from the scan
# ---------------------------------------------------------------------------------------
STANDARD_FIBER: dict[str, Any] = {
    "beads": 15,
    "kappa1": 0.1,
    "kappa2": 0.1,
    "twist_ratio": 2.0 / 3.0,
    "repulsion_strength": 1.0,
    "channel_height": 25.0,
    "initial": "orbit",
}
"""Fixed parameters of every flexible run (sweep parameter names)."""

TABLE2_ORBITS = (math.inf, 0.5, 0.2, 0.1, 0.06, 0.05, 0.01)
TABLE2_STIFFNESSES = (10.0, 20.0, 30.0, 50.0, 70.0, 100.0)
TABLE2_PERIODS = 20.0
TABLE3_ORBITS = (0.1, 0.2, 0.5, math.inf)
TABLE3_STIFFNESSES = (10.0, 20.0, 30.0, 50.0, 70.0, 100.0, 200.0)
TABLE3_STRAIN = 1000.0
FLOWS = ("shear", "parabolic")

UP, DOWN, FLAT = "larger", "smaller", "none"
PAPER_DRIFT_MATCHES = {UP: {"larger"}, DOWN: {"smaller"}, FLAT: {"none", "intermediate"}}
"""The paper's three Table II symbols and the ``drift`` values each one covers: its
cross means "settled in an intermediate orbit, or no drift occurred (C = inf)"."""


def _paper_table2() -> dict[tuple[str, float, float], tuple[str | None, str]]:
    """(flow, C0, k_b) -> (paper symbol or None if illegible, source of the reading).

    ``text``: stated in the paper's prose (Sec. III C 1), which the scan keeps intact.
    ``scan``: only the table cell, read from a damaged scan (docs/VALIDATION.md).
    """
    cells: dict[tuple[str, float, float], tuple[str | None, str]] = {}
    for flow in FLOWS:
        for c0 in TABLE2_ORBITS:
            for kb in TABLE2_STIFFNESSES:
                if c0 == math.inf:  # every C0 = inf cell reads x(x)
                    cells[flow, c0, kb] = (FLAT, "scan" if kb > 50 else "text")
                elif kb <= 50:
                    # "For k_b <= 50 in simple shear ... for C0 <= 0.06 smaller, for C0 >= 0.1
                    # larger"; parabolic: "C0 <= 0.1 smaller, C0 >= 0.2 larger"
                    split = 0.1 if flow == "shear" else 0.2
                    cells[flow, c0, kb] = (UP if c0 >= split else DOWN, "text")
                else:
                    cells[flow, c0, kb] = (None, "illegible")
    # the legible k_b = 70, 100 cells of the scan: "xX(1)" and "1" (C0 = 0.5), "LX)" and
    # "T" (0.1). C0 = 0.2's lone "m" is left out: elsewhere "m" is the parenthesised
    # (parabolic) up-arrow, so the simple-shear symbol is lost. The small-C0 rows keep only
    # down-arrow fragments.
    legible = {
        ("shear", 0.5, 70.0): FLAT,
        ("parabolic", 0.5, 70.0): DOWN,
        ("shear", 0.5, 100.0): DOWN,
        ("shear", 0.1, 70.0): DOWN,
        ("parabolic", 0.1, 70.0): FLAT,
        ("shear", 0.1, 100.0): UP,
    }
    for key, symbol in legible.items():
        cells[key] = (symbol, "scan")
    return cells


def _paper_table3() -> dict[tuple[float, float], tuple[frozenset[str] | None, str]]:
    """(C0, k_b) -> (classes the paper gives, source); None: the paper lists no class.

    From the prose and figure captions (Sec. III C 3), with the table's cells where the
    scan is legible: C0 = inf is 3C1 up to k_b = 50 ("a gradual transition from the
    latter [3C1] to the former [3A] as k_b increases from about 50 to 70"; 50 accepts
    both) and 3A for 70-200; orbits drifting to larger C are 3C2 for k_b = 10, 20, 30
    ("Very flexible fibers ... S-loop turns", Fig. 15: k_b = 10, C0 = 0.5), 3B near 50
    (Fig. 16: k_b = 50, C0 = 0.5; the table's 3B row also lists 30 under C0 = 0.1), and
    Group 2 for k_b = 70 settling at intermediate orbits (the table's "2: 70, 70",
    placed under C0 = 0.2 and 0.5).
    """
    cells: dict[tuple[float, float], tuple[frozenset[str] | None, str]] = {}
    for kb in TABLE3_STIFFNESSES:
        inf_class = {"3C1"} if kb < 50 else {"3C1", "3A"} if kb == 50 else {"3A"}
        cells[math.inf, kb] = (frozenset(inf_class), "text")
        for c0 in (0.1, 0.2, 0.5):
            if kb <= 30:
                classes, source = {"3C2"}, "text"
            elif kb == 50:
                classes, source = {"3B"}, "text"
            elif kb == 70 and c0 in (0.2, 0.5):
                classes, source = {"2"}, "scan"
            else:
                classes, source = None, "not classified"
            cells[c0, kb] = (frozenset(classes) if classes else None, source)
    cells[0.1, 30.0] = (frozenset({"3B", "3C2"}), "scan")
    # the table's 3A row runs "70 - 200", the text: "Stiffer fibers (k_b* = 200) rotate like
    # rigid rods when C0 = inf": both readings are accepted
    cells[math.inf, 200.0] = (frozenset({"3A", "rigid"}), "text")
    return cells


PAPER_TABLE2 = _paper_table2()
PAPER_TABLE3 = _paper_table3()

CALIBRATION_CELLS: dict[tuple[float, float], str] = {
    (math.inf, 50.0): "reading of the paper's 50-to-70 transition: the cell accepts 3A or 3C1",
    (math.inf, 200.0): "reading chosen to accept 3A or rigid (table vs text)",
}
"""Table III cells a lenient reading of the paper was chosen for: counted apart, so that the
independent agreement is visible. No cut of the per-period classes
(``fibersim.science.periods``, docs/CLASSIFY.md) was placed on a paper's cell: the cuts
come from the motion (the gaps between the measured classes of the app's examples)."""

EXAMPLES = (
    # (figure, paper's class, flow, C0, k_b)
    ("fig13", "3A", "shear", math.inf, 70.0),
    ("fig14", "3C1", "parabolic", 0.5, 20.0),
    ("fig15", "3C2", "shear", 0.5, 10.0),
    ("fig16", "3B", "shear", 0.5, 50.0),
    ("fig17", "2", "shear", 0.5, 70.0),
)
"""The paper's five snapshot figures. Fig. 14 is "depicted for parabolic shear flow
(C0 = 0.5)"; Fig. 17's C0 is not in the scan: 0.5, where Table II's k_b = 70 fiber
settles at an intermediate orbit (the Group 2 case of the text)."""
FIG10_CASES = ((0.2, 30.0), (0.05, 20.0))
FIG11_CASES = {"shear": (0.1, 0.05), "parabolic": (0.2, 0.05)}
"""Fig. 11 (and 12) panels: the upper and lower C0 of each flow, as in the paper."""

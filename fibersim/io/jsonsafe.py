"""One JSON encoding of summaries and records: non-finite floats become ``null``.

``to_json_safe`` is used for every ``--json`` output and every stored sweep record;
``from_json_safe`` reads a stored record back (``null`` in a float field is ``nan``,
``"inf"`` is infinity).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

NONFINITE = ("null", "string")


def to_json_safe(obj: Any, nonfinite: str = "null") -> Any:
    """``obj`` with numpy scalars and arrays made plain and non-finite floats replaced.

    Parameters
    ----------
    obj : Any
        Nested dicts, lists, tuples, arrays and scalars.
    nonfinite : {"null", "string"}
        ``"null"`` (the ``--json`` outputs: ``inf`` and ``nan`` become ``null``) or
        ``"string"`` (stored sweep records: ``"inf"``, ``"-inf"``, ``"nan"``, which
        ``from_json_safe`` turns back into floats).
    """
    if nonfinite not in NONFINITE:
        raise ValueError(f"nonfinite must be one of {NONFINITE}, got {nonfinite!r}")
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        if math.isfinite(x):
            return x
        return None if nonfinite == "null" else repr(x)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, dict):
        return {k: to_json_safe(v, nonfinite) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [to_json_safe(v, nonfinite) for v in obj]
    return obj


def from_json_safe(obj: Any) -> Any:
    """Undo ``to_json_safe(..., nonfinite="string")``: "inf", "-inf", "nan" become floats."""
    if obj in ("inf", "-inf", "nan"):
        return float(obj)
    if isinstance(obj, dict):
        return {k: from_json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [from_json_safe(v) for v in obj]
    return obj

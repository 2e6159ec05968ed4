"""Compiled loops of the integrators: every trial step needs them, numpy's per-call overhead
would cost more than the arithmetic (a state has 3 + 4N numbers)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def aitken_neville(first_column):
    """Extrapolate first-order results with ``1, 2, ..., k`` equal substeps to order ``k``.

    ``first_column[j]`` is the state after ``j + 1`` substeps covering the same step.
    Returns the extrapolated state and the error estimate (difference of the last two
    columns of the table).
    """
    order, m = first_column.shape
    prev = np.empty((order, m))
    cur = np.empty((order, m))
    for j in range(order):
        nj = j + 1
        cur[0] = first_column[j]
        for col in range(1, j + 1):
            ratio = nj / (nj - col)
            cur[col] = cur[col - 1] + (cur[col - 1] - prev[col - 1]) / (ratio - 1.0)
        for col in range(j + 1):
            prev[col] = cur[col]
    best = cur[order - 1].copy()
    return best, cur[order - 1] - cur[order - 2]

"""Compiled error norm of the adaptive step (every trial step needs it: no numpy overhead)."""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def weighted_rms_norm(y0, y1, err, rtol, atol):
    """Hairer's weighted RMS norm of ``err``, scale ``atol + rtol max(|y0|, |y1|)``."""
    m = y0.shape[0]
    total = 0.0
    for i in range(m):
        scale = atol + rtol * max(abs(y0[i]), abs(y1[i]))
        total += (err[i] / scale) ** 2
    return math.sqrt(total / m)

r"""Exact-model segment certificate of the applied input (design: docs/design/mpc.md)."""

from __future__ import annotations

import math

import numba

__all__ = ["segment_certified"]


@numba.njit(cache=True)
def segment_certified(p0, p1, grid, r1, e_max, K):
    """Segment certificate (module docstring): K samples q_k of [p0, p1], witness distances
    d_k = min over grid rows and r1 of |r - q_k|; True iff d_k <= e_max and
    (d_k + d_{k+1} + l)/2 <= e_max for all k, l the sample spacing."""
    dx = p1[0] - p0[0]
    dy = p1[1] - p0[1]
    ell = math.hypot(dx, dy) / (K - 1)
    d_prev = 0.0
    for k in range(K):
        t = k / (K - 1)
        qx = p0[0] + t * dx
        qy = p0[1] + t * dy
        best = (r1[0] - qx) ** 2 + (r1[1] - qy) ** 2
        for g in range(grid.shape[0]):
            d2 = (grid[g, 0] - qx) ** 2 + (grid[g, 1] - qy) ** 2
            if d2 < best:
                best = d2
        d = math.sqrt(best)
        # written as "not <=" so that a NaN anywhere fails the certificate
        if not d <= e_max:
            return False
        if k > 0 and not 0.5 * (d_prev + d + ell) <= e_max:
            return False
        d_prev = d
    return True

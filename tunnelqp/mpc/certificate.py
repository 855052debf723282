r"""Exact-model certificate of the input the MPC applies (pure functions).

The input :math:`u_0` moves the position along the segment :math:`[p, p_1]`,
:math:`p_1 = h(f(x, u_0))` (the explicit Euler step is a straight line).  The segment is sampled
at :math:`K` equally spaced points :math:`q_k` (spacing :math:`\ell`); for each, the witness
distance :math:`d_k = \min_{s\in S}\|\hat r(s) - q_k\|` over a grid :math:`S\subset[0,s_{max}]`
(plus the solution's :math:`s_1`).  Every grid value is itself a witness, so no grid-gap term
is needed; a point at distance :math:`t` from :math:`q_k` is within :math:`d_k + t` of
:math:`q_k`'s witness and within :math:`d_{k+1} + \ell - t` of :math:`q_{k+1}`'s, hence within
:math:`(d_k + d_{k+1} + \ell)/2` of one of them.  So the segment lies in the tunnel
:math:`\{q : \min_s\|\hat r(s) - q\| \le e_{max}\}` when

.. math::

    d_k \le e_{max}\quad\text{and}\quad \tfrac12(d_k + d_{k+1} + \ell) \le e_{max}
    \quad\text{for all } k,

and the new state satisfies the state bounds (to :data:`FEAS_TOL`).  The tunnel lies in the
free space (the workspace and path stages guarantee it), so the step is collision-free.
"""

from __future__ import annotations

import math

import numpy as np

from tunnelqp.compilecache import kernel

__all__ = ["FEAS_TOL", "certify_step", "segment_certified"]

#: Tolerance of the state bounds in the certificate (and of the MPC's state check).
FEAS_TOL = 1e-7


def certify_step(p: np.ndarray, x1: np.ndarray, p1: np.ndarray, r1: np.ndarray,
                 grid: np.ndarray, e_max: float, K: int, bidx: np.ndarray, xlo: np.ndarray,
                 xhi: np.ndarray) -> bool:
    """Certificate of one step from position ``p`` to the state ``x1`` (position ``p1``).

    Parameters
    ----------
    p, p1 : ndarray, shape (2,)
        Positions before and after the step.
    x1 : ndarray, shape (nx,)
        State after the step (exact model).
    r1 : ndarray, shape (2,)
        :math:`\\hat r(s_1)`, an extra witness.
    grid : ndarray, shape (n, 2)
        :math:`\\hat r` on the witness grid.
    e_max : float
        Tunnel radius.
    K : int
        Samples of the segment (>= 2).
    bidx, xlo, xhi : ndarray
        Indices and bounds of the bounded state components.
    """
    if bidx.size:
        xb = x1[bidx]
        if np.any(xb < xlo - FEAS_TOL) or np.any(xb > xhi + FEAS_TOL):
            return False
    return bool(segment_certified(p, p1, grid, r1, e_max, K))


@kernel
def segment_certified(p0, p1, grid, r1, e_max, K):
    """True iff the segment [p0, p1] is certified inside the tunnel (see the module).

    K samples q_k of [p0, p1]; witness distances d_k = min over the rows of ``grid`` and
    ``r1`` of |r - q_k|; certified iff d_k <= e_max and (d_k + d_{k+1} + l)/2 <= e_max for
    all k, l the sample spacing.  Any NaN fails.

    >>> import numpy as np
    >>> grid = np.array([[0.0, 0.0], [0.1, 0.0], [0.2, 0.0]])
    >>> segment_certified(np.zeros(2), np.array([0.1, 0.0]), grid, grid[1], 0.05, 9)
    True
    >>> segment_certified(np.zeros(2), np.array([0.1, 0.3]), grid, grid[1], 0.05, 9)
    False
    """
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

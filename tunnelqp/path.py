"""Receding-horizon reference path: integration of the guiding field, buffering, polynomial fit.

(Contract stub: ``PathPolynomial`` and ``reference_path`` are implemented in this module.)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["ReferencePath"]


@dataclass(frozen=True, eq=False)
class ReferencePath:
    r"""A reference path r(s), s in [0, N], with its polynomial approximation.

    Attributes
    ----------
    samples : ndarray, shape (m, 2)
        Integrated path points; the path is the polyline through them (padded with rg).
    s : ndarray, shape (m,)
        Path coordinate of each sample, increasing, ``s[0] == 0``, ``s[-1] == N``.
    poly : PathPolynomial
        :math:`\hat r(s)` with :math:`\hat r(0) = r_0` exactly.
    epsilon : float
        Guaranteed upper bound of :math:`\max_{s\in[0,N]} \|\hat r(s) - r(s)\|`.
    rho : float
        Clearance of the path from the obstacles.
    e_max : float
        Tunnel radius ``rho - epsilon``.
    N : float
        Horizon of the path coordinate.
    status : str
        ``"complete"``, ``"converged"`` (reached rg, padded), ``"truncated"`` (budget or
        step-size floor; padded with the last point).
    reused : bool
        True when the previous path was buffered (shifted and extended).
    timings : dict of str to float
        Wall time in seconds per phase (``integrate``, ``fit``, ...).
    """

    samples: np.ndarray
    s: np.ndarray
    poly: Any
    epsilon: float
    rho: float
    e_max: float
    N: float
    status: str = "complete"
    reused: bool = False
    degree: int = 10
    timings: dict[str, float] = field(default_factory=dict)

"""Tunnel-following MPC by real-time iteration (contract stub; implemented in this module)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["MPCSolution"]


@dataclass(frozen=True, eq=False)
class MPCSolution:
    """Result of one MPC step.

    Attributes
    ----------
    u : ndarray, shape (nu,)
        Input to apply now; always certified on the exact model.
    ds : ndarray, shape (N,)
        Path-coordinate increments of the solution (zeros for the fallback).
    u_seq : ndarray, shape (N, nu)
        Whole predicted input sequence.
    x_pred : ndarray, shape (N + 1, nx)
        Predicted states (rolled out on the exact model from the current state).
    s_pred : ndarray, shape (N + 1,)
        Predicted path coordinates, ``s_pred[0] == 0``.
    e_pred : ndarray, shape (N + 1, 2)
        Predicted tracking errors r̂(s_i) - h(x_i).
    cost : float
        Objective value of the returned sequence (nan for the fallback).
    status : str
        ``"optimal"``, ``"inaccurate"``, ``"fallback"``.
    certified : bool
        True: the first input keeps the travelled segment inside the tunnel (or is a
        stand-still input).  Always True for a returned solution.
    fallback_reason : str or None
        Why the fallback was used (``"solver_failed"``, ``"budget"``, ``"certificate"``, ...).
    iterations : int
        Number of SQP (real-time) iterations done.
    solve_time : float
        Wall time in seconds.
    """

    u: np.ndarray
    ds: np.ndarray
    u_seq: np.ndarray
    x_pred: np.ndarray
    s_pred: np.ndarray
    e_pred: np.ndarray
    cost: float
    status: str
    certified: bool
    fallback_reason: str | None
    iterations: int
    solve_time: float

    @property
    def found(self) -> bool:
        """True when the solver's solution (not the fallback) is applied."""
        return self.fallback_reason is None

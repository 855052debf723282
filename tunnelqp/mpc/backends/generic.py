"""Any qpsolvers backend by name, and a user callable (dense data, one-shot per QP)."""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any

import numpy as np

from tunnelqp.mpc.backends.base import QPSolution, QPStatus
from tunnelqp.mpc.qp import QP, QPStructure

__all__ = ["CallableBackend", "QPCallable", "QpsolversBackend"]

#: ``solver(P, q, A, l, u) -> w or None`` (dense arrays; P full symmetric).
QPCallable = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray], Any]


class QpsolversBackend:
    r"""``qpsolvers.solve_problem`` with the named solver, one problem per QP.

    The two-sided rows :math:`l \le A w \le u` beyond the box become
    :math:`G w \le h` (finite sides only); the box is passed as ``lb``/``ub``.
    """

    def __init__(self, name: str) -> None:
        self.name = name.removeprefix("qpsolvers:")
        self._st: QPStructure | None = None

    def setup(self, structure: QPStructure) -> None:
        self._st = structure

    def reset(self) -> None:
        """Nothing persists between solves."""

    @property
    def persistent(self) -> bool:
        return False

    def solve(self, qp: QP, time_left: float | None = None) -> QPSolution:
        import qpsolvers

        nw = qp.structure.nw
        rows = qp.A[nw:]
        lr, ur = qp.l[nw:], qp.u[nw:]
        up = np.isfinite(ur)
        dn = np.isfinite(lr)
        Gm = np.vstack([rows[up], -rows[dn]])
        hv = np.concatenate([ur[up], -lr[dn]])
        Pm = qp.P.copy()
        if self.name not in qpsolvers.dense_solvers:  # sparse-only backends want CSC matrices
            import scipy.sparse as sp

            Pm, Gm = sp.csc_matrix(Pm), sp.csc_matrix(Gm)
        prob = qpsolvers.Problem(Pm, qp.q.copy(), Gm, hv, lb=qp.structure.w_lo,
                                 ub=qp.structure.w_hi)
        limits = ({"time_limit": max(time_left, 1e-6)}
                  if time_left is not None and self.name == "clarabel" else {})
        with warnings.catch_warnings():  # the status is checked here; no user-facing noise
            warnings.simplefilter("ignore", UserWarning)
            sol = qpsolvers.solve_problem(prob, solver=self.name, verbose=False, **limits)
        if not sol.found or sol.x is None or not np.all(np.isfinite(sol.x)):
            return QPSolution.failed(f"{self.name}: no solution found")
        return QPSolution(np.asarray(sol.x, dtype=float), QPStatus.OPTIMAL)


class CallableBackend:
    """A user function ``solver(P, q, A, l, u) -> w | None`` on copies of the dense data."""

    def __init__(self, fn: QPCallable) -> None:
        self.fn = fn
        self.name = getattr(fn, "__name__", "callable")

    def setup(self, structure: QPStructure) -> None:
        """Nothing to prepare."""

    def reset(self) -> None:
        """Nothing persists between solves."""

    @property
    def persistent(self) -> bool:
        return False

    def solve(self, qp: QP, time_left: float | None = None) -> QPSolution:
        w = self.fn(qp.P.copy(), qp.q.copy(), qp.A.copy(), qp.l.copy(), qp.u.copy())
        if w is None:
            return QPSolution.failed(f"{self.name} returned None")
        w = np.asarray(w, dtype=float).reshape(-1)
        if w.shape != (qp.structure.nw,) or not np.all(np.isfinite(w)):
            return QPSolution.failed(f"{self.name} returned a wrong-shaped or non-finite w")
        return QPSolution(w, QPStatus.OPTIMAL)

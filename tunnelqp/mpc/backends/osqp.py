"""OSQP with a persistent workspace on a fixed sparsity pattern.

The dependency structure of the condensed QP (stage k depends on stages j <= k) is stored in
full, so the pattern never changes; each step only the numbers are gathered by precomputed
indices and passed to ``update(Px=, q=, Ax=, l=, u=)`` (warm start, no polishing).  ADMM is
slow on this ill-conditioned QP (see docs/design/mpc.md), so DAQP is the default; an
iteration-limit exit gets a second chance with Clarabel.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tunnelqp.mpc.backends.base import QPSolution, QPStatus
from tunnelqp.mpc.backends.generic import QpsolversBackend
from tunnelqp.mpc.qp import QP, QPStructure

__all__ = ["OSQP_DEFAULTS", "OsqpBackend"]

#: Settings of the persistent workspace (no polishing, warm start, moderate accuracy).
OSQP_DEFAULTS: dict[str, Any] = {"verbose": False, "polishing": False, "warm_starting": True,
                                 "eps_abs": 1e-5, "eps_rel": 1e-5, "max_iter": 4000,
                                 "check_termination": 5}


class OsqpBackend:
    """Persistent ``osqp.OSQP`` workspace, set up on the all-ones pattern."""

    name = "osqp"

    def __init__(self, settings: dict[str, Any] | None = None, time_limit: float = 0.02) -> None:
        self.settings = {**OSQP_DEFAULTS, **(settings or {})}
        self.time_limit = float(time_limit)
        self._solver: Any = None
        self._st: QPStructure | None = None
        self._second = QpsolversBackend("clarabel")
        self._last_bounds: tuple[np.ndarray, np.ndarray] | None = None

    def setup(self, structure: QPStructure, bounds: tuple[np.ndarray, np.ndarray] | None = None
              ) -> None:
        """Set up the workspace; ``bounds`` (l, u): row bounds to start from (default: box)."""
        import osqp
        import scipy.sparse as sp

        st = structure
        self._st = st
        P_mask = np.triu(np.ones((st.nw, st.nw), dtype=bool))
        self._P_idx = np.flatnonzero(P_mask.T.ravel())
        self._A_idx = np.flatnonzero(st.A_mask.T.ravel())
        if bounds is None:
            l = np.full(st.m, -np.inf)
            u = np.full(st.m, np.inf)
            l[:st.nw], u[:st.nw] = st.w_lo, st.w_hi
        else:
            l, u = bounds[0].copy(), bounds[1].copy()
        solver = osqp.OSQP()
        solver.setup(sp.csc_matrix(P_mask.astype(float)), np.zeros(st.nw),
                     sp.csc_matrix(st.A_mask.astype(float)), l, u, **self.settings,
                     time_limit=self.time_limit)
        self._solver = solver
        self._second.setup(st)

    def reset(self) -> None:
        # a fresh workspace: zero warm start is not enough, OSQP's adapted rho would
        # otherwise make a rerun differ from the first run
        # (set up from the last QP's bounds, as a rerun from here would see them)
        if self._st is not None:
            self.setup(self._st, self._last_bounds)

    @property
    def persistent(self) -> bool:
        return self._solver is not None

    def solve(self, qp: QP, time_left: float) -> QPSolution:
        import osqp

        if self._solver is None:
            self.setup(qp.structure)
        Px = qp.P.T.ravel()[self._P_idx]
        Ax = qp.A.T.ravel()[self._A_idx]
        solver = self._solver
        self._last_bounds = (qp.l, qp.u)
        solver.update(Px=Px, q=qp.q, Ax=Ax, l=qp.l, u=qp.u)
        solver.update_settings(time_limit=max(time_left, 1e-6))
        res = solver.solve(raise_error=False)
        st = res.info.status_val
        if st == osqp.SolverStatus.OSQP_SOLVED:
            return QPSolution(np.array(res.x), QPStatus.OPTIMAL)
        if st == osqp.SolverStatus.OSQP_SOLVED_INACCURATE:
            return QPSolution(np.array(res.x), QPStatus.INACCURATE)
        if st == osqp.SolverStatus.OSQP_TIME_LIMIT_REACHED:
            return QPSolution.failed("osqp time limit", QPStatus.BUDGET)
        if st == osqp.SolverStatus.OSQP_MAX_ITER_REACHED:
            # ADMM stalls on rare, badly conditioned instances: second chance with the
            # interior-point Clarabel on the same QP
            return self._second.solve(qp, time_left)
        return QPSolution.failed(f"osqp status {res.info.status}")

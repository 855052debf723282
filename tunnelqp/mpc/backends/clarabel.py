r"""The exact second-order-cone tunnel with a persistent Clarabel solver.

Instead of the inscribed polygon, :math:`\|e_k\| \le e_{max}` is kept as the cone
:math:`(e_{max},\ \bar e_k + G_k(w-\bar w)) \in \mathcal K_{SOC}` (3-dimensional, one per
stage).  Rows of :math:`Aw + \sigma = b`, :math:`\sigma \in \mathcal K`: the nonnegative cone
holds the finite input/increment bounds :math:`\pm w \le \pm w_{hi/lo}`, the row
:math:`\sum_i \Delta s_i \le s_{max}` and the finite state bounds :math:`\pm D_k w \le \dots`;
then the N cones.  The sparsity pattern is the dependency structure stored in full, so it never
changes; each step only the numbers are gathered (fancy indexing into precomputed CSC
orderings) and passed to ``DefaultSolver.update(P=, q=, A=, b=)`` (presolve and zero-dropping
off, so in-place updates are allowed).  Clarabel does not warm start.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tunnelqp.mpc.backends.base import QPSolution, QPStatus
from tunnelqp.mpc.qp import QP, QPStructure

__all__ = ["ClarabelSocpBackend"]


class ClarabelSocpBackend:
    """Persistent ``clarabel.DefaultSolver`` on the fixed conic structure."""

    name = "clarabel-socp"

    def __init__(self) -> None:
        self._solver: Any = None
        self._settings: Any = None

    def setup(self, structure: QPStructure) -> None:
        st = structure
        N, nw, nb = st.N, st.nw, st.nb
        hi_box = np.flatnonzero(np.isfinite(st.w_hi))
        lo_box = np.flatnonzero(np.isfinite(st.w_lo))
        xhi_t, xlo_t = np.tile(st.xhi, N), np.tile(st.xlo, N)
        fu = np.flatnonzero(np.isfinite(xhi_t))
        fl = np.flatnonzero(np.isfinite(xlo_t))
        n_nonneg = hi_box.size + lo_box.size + 1 + fu.size + fl.size
        m = n_nonneg + 3 * N
        dep = st.dependency  # (N, nw)
        dep_u = dep.copy()
        dep_u[:, st.ds_cols] = False
        dep_state = np.repeat(dep_u, nb, axis=0)  # (N nb, nw)
        mask = np.zeros((m, nw), dtype=bool)
        A0 = np.zeros((m, nw))
        r = 0
        mask[r + np.arange(hi_box.size), hi_box] = True
        A0[r + np.arange(hi_box.size), hi_box] = 1.0
        r += hi_box.size
        mask[r + np.arange(lo_box.size), lo_box] = True
        A0[r + np.arange(lo_box.size), lo_box] = -1.0
        r += lo_box.size
        self._row_s = r
        mask[r, st.ds_cols] = True
        A0[r, st.ds_cols] = 1.0
        r += 1
        self._rows_xhi = r + np.arange(fu.size)
        mask[self._rows_xhi] = dep_state[fu]
        r += fu.size
        self._rows_xlo = r + np.arange(fl.size)
        mask[self._rows_xlo] = dep_state[fl]
        r += fl.size
        cone0 = n_nonneg + 3 * np.arange(N)
        self._rows_emax = cone0
        self._rows_e = (cone0[:, None] + np.array([1, 2])[None, :]).ravel()  # (2N,)
        mask[self._rows_e] = np.repeat(dep, 2, axis=0)
        self._fu, self._fl = fu, fl
        self._xhi, self._xlo = xhi_t[fu], xlo_t[fl]
        # CSC orderings (column-major) of the fixed patterns, as flat row-major indices
        cols, rows = np.nonzero(mask.T)
        self._A_take = rows * nw + cols
        self._A_indices = rows.astype(np.int64)
        self._A_indptr = np.concatenate([[0], np.cumsum(mask.sum(axis=0))]).astype(np.int64)
        pcols, prows = np.nonzero(np.triu(np.ones((nw, nw), dtype=bool)).T)
        self._P_take = prows * nw + pcols
        self._P_indices = prows.astype(np.int64)
        self._P_indptr = np.concatenate([[0], np.arange(1, nw + 1).cumsum()]).astype(np.int64)
        self._A = A0
        self._b = np.zeros(m)
        self._b[:hi_box.size] = st.w_hi[hi_box]
        self._b[hi_box.size:hi_box.size + lo_box.size] = -st.w_lo[lo_box]
        self._m, self._n_nonneg, self._N, self._nw = m, n_nonneg, N, nw

    def reset(self) -> None:
        self._solver = None  # Clarabel does not warm start; rebuilt for a clean rerun

    @property
    def persistent(self) -> bool:
        return self._solver is not None

    def solve(self, qp: QP, time_left: float) -> QPSolution:
        import clarabel

        nw = self._nw
        wflat = qp.wbar
        A, b = self._A, self._b
        if qp.structure.nb:
            Dm = qp.Dst.reshape(-1, nw)
            off = (Dm @ wflat - qp.Xb.ravel())
            A[self._rows_xhi] = Dm[self._fu]
            A[self._rows_xlo] = -Dm[self._fl]
            b[self._rows_xhi] = self._xhi + off[self._fu]
            b[self._rows_xlo] = -(self._xlo + off[self._fl])
        G2 = qp.G.reshape(-1, nw)
        A[self._rows_e] = -G2
        b[self._row_s] = qp.s_max
        b[self._rows_emax] = qp.e_max
        b[self._rows_e] = qp.ebar.ravel() - G2 @ wflat
        Ax = A.ravel()[self._A_take]
        Px = qp.P.ravel()[self._P_take]
        settings = self._settings
        solver = self._solver
        if solver is None or settings is None:
            import scipy.sparse as sp

            settings = clarabel.DefaultSettings()
            settings.verbose = False
            # in-place data updates need the problem exactly as given (no presolve, no dropped
            # structural zeros)
            settings.presolve_enable = False
            settings.input_sparse_dropzeros = False
            settings.time_limit = max(time_left, 1e-6)
            Pm = sp.csc_matrix((Px, self._P_indices, self._P_indptr), shape=(nw, nw))
            Am = sp.csc_matrix((Ax, self._A_indices, self._A_indptr), shape=(self._m, nw))
            cones = [clarabel.NonnegativeConeT(self._n_nonneg)] + [
                clarabel.SecondOrderConeT(3)] * self._N
            solver = clarabel.DefaultSolver(Pm, qp.q, Am, b, cones, settings)
            if solver.is_data_update_allowed():
                self._solver, self._settings = solver, settings
        else:
            settings.time_limit = max(time_left, 1e-6)
            solver.update(P=Px, q=qp.q, A=Ax, b=b, settings=settings)
        sol = solver.solve()
        st = sol.status
        if st == clarabel.SolverStatus.Solved:
            status = QPStatus.OPTIMAL
        elif st == clarabel.SolverStatus.AlmostSolved:
            status = QPStatus.INACCURATE
        elif st == clarabel.SolverStatus.MaxTime:
            return QPSolution.failed("clarabel time limit", QPStatus.BUDGET)
        else:
            return QPSolution.failed(f"clarabel status {st}")
        x = np.asarray(sol.x, dtype=float)
        if not np.all(np.isfinite(x)):
            return QPSolution.failed("clarabel returned a non-finite solution")
        return QPSolution(x, status)

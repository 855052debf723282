r"""Tunnel-following MPC by real-time iteration: one convex QP per step, certified first input.

Problem (paper eq. (10), DESIGN 7).  Extended state :math:`z_i = (x_i, s_i)`, input
:math:`\mu_i = (u_i, \Delta s_i)`, :math:`s_0 = 0`, horizon :math:`N`:

.. math::

    \min_{\mu}\; -c_s s_N + c_e\|e_N\|^2 + \sum_{i=0}^{N-1}\Delta u_i^T R\,\Delta u_i
    \quad\text{s.t.}\quad x_{i+1} = f(x_i, u_i),\ s_{i+1} = s_i + \Delta s_i,\
    u_i \in [u_{min}, u_{max}],\ \Delta s_i\in[0,1],\ s_i\in[0, s_{max}],\
    x_{min}\le x_i\le x_{max},\ \|e_i\|\le e_{max}\ (i=1..N),

with :math:`e_i = \hat r(s_i) - h(x_i)` and :math:`\Delta u_i = u_i - u_{i-1}`, :math:`u_{-1}` the
last applied input.

Real-time iteration.  The guess :math:`\bar w` is the previous solution shifted by one step
(last input repeated, :math:`s` shifted by :math:`\Delta s_0`), *rolled out on the exact model*
from the current state, so :math:`\bar x_0 = x` and :math:`\bar x_{i+1} = f(\bar x_i, \bar u_i)`.
Dynamics and path are linearised around it: :math:`\delta x_{i} = \sum_{j<i} S_{ij}\,\delta u_j`
with :math:`S_{i,i-1} = B_{i-1}`, :math:`S_{ij} = A_{i-1}S_{i-1,j}`, and
:math:`e_i \approx \bar e_i + \hat r'(\bar s_i)\,\delta s_i - H\delta x_i
=: \bar e_i + G_i\,\delta w`.
The terminal cost uses the Gauss-Newton Hessian :math:`2c_e G_N^T G_N`.  When the shifted guess
is not feasible for the (linearised = exact at :math:`\bar w`) tunnel constraints, the trivial
guess (stand still, :math:`\Delta s = 0`) is used; it is feasible whenever
:math:`\|\hat r(0) - p\| \le e_{max}\cos(\pi/M)`, so the QP is never infeasible there.
More SQP iterations follow while ``max_iterations`` and the time ``budget`` allow; the best
(exactly feasible, lowest exact objective) certified iterate is returned.

Tunnel.  ``"polygon"``: the disc is replaced by its inscribed regular M-gon,
:math:`n_j^T e_i \le e_{max}\cos(\pi/M)` (conservative; a QP).  ``"socp"``: the exact cone
:math:`(e_{max}, e_i)\in\mathcal{K}_{SOC}` solved by Clarabel's native API.

Formulation: **condensed**.  The states are eliminated, so the QP has only
:math:`N(n_u + 1)` variables (15 for the unicycle with N = 5), a dense upper-triangular
:math:`P` and a block-lower-triangular tunnel block; the assembly is a handful of tiny matmuls.
The sparse alternative (states as variables, equality rows) has NOT been measured yet (open
item): the choice rests on the smaller KKT system, not on a benchmark.
The persistent OSQP workspace keeps a fixed sparsity
pattern (dense blocks are stored as full patterns, explicit zeros included) and only its
numbers are updated each step (``update(Px=, q=, Ax=, l=, u=)``, warm start, no polishing).

Safety certificate (exact model).  The input returned, :math:`u_0`, moves the position along
the segment :math:`[p, p_1]`, :math:`p_1 = h(f(x, u_0))` (explicit Euler).  The segment is
sampled at K equally spaced points :math:`q_k` (spacing :math:`\ell`); for each the distance
:math:`d_k = \min_{s\in S}\|\hat r(s) - q_k\|` over a grid :math:`S \subset [0, s_{max}]`
(plus the solution's :math:`s_1`) is computed.  Every grid value is itself a witness, so no
grid-gap term is needed; for the gaps between samples, a point at distance :math:`t` from
:math:`q_k` is within :math:`d_k + t` of :math:`q_k`'s witness and within
:math:`d_{k+1} + \ell - t` of :math:`q_{k+1}`'s, hence within :math:`(d_k + d_{k+1} + \ell)/2`
of one of them.  The segment is certified when :math:`d_k \le e_{max}` and
:math:`(d_k + d_{k+1} + \ell)/2 \le e_{max}` for all k, and :math:`f(x,u_0)` satisfies the state
bounds (to 1e-7).  Otherwise, or when the solver fails, raises or runs out of time, the
fallback :meth:`Robot.stop_and_turn` is applied: it keeps the position exactly, so
:math:`p_1 = p \in \mathcal{F}` and safety holds by induction.  When the solution's first
input leaves the robot standing, the stop-and-turn input (equally safe) is applied instead,
because the Gauss-Newton model at :math:`v = 0` cannot see the effect of turning.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from tunnelqp.errors import InvalidParameterError, InvalidRobotError

__all__ = ["MPCSolution", "TunnelMPC"]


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


#: A test/extension hook: ``solver(P, q, A, l, u) -> w or None`` (dense arrays; P full symmetric).
QPCallable = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray], Any]

_FEAS_TOL = 1e-7
#: Blend factors tried for the shifted guess before the trivial one.
_GUESS_BLEND = (1.0, 0.7, 0.4, 0.15)
#: OSQP settings of the persistent workspace (no polishing, warm start, moderate accuracy).
_OSQP_DEFAULTS: dict[str, Any] = {"verbose": False, "polishing": False, "warm_starting": True,
                                  "eps_abs": 1e-5, "eps_rel": 1e-5, "max_iter": 4000,
                                  "check_termination": 5}


class _Failure(Exception):
    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


class TunnelMPC:
    r"""Tunnel-following MPC solved by real-time iteration (see the module docstring).

    Parameters
    ----------
    robot : tunnelqp.robots.Robot
    N : int
        Horizon (steps).
    dt : float
        Sampling time [s].
    cs, ce : float
        Weights of the progress :math:`-c_s s_N` and terminal error :math:`c_e\|e_N\|^2`.
    R : sequence of float
        Diagonal of the input-rate weight, one entry per robot input.
    tunnel : {"polygon", "socp"}
        Convexification of :math:`\|e\| \le e_{max}`.
    facets : int
        M, the number of facets of the inscribed polygon (``"polygon"`` only).
    solver : str or callable
        ``"osqp"``: persistent OSQP workspace (default, fastest).  Any other name (optionally
        prefixed ``"qpsolvers:"``, e.g. ``"qpsolvers:osqp"``, ``"clarabel"``) goes through
        ``qpsolvers.solve_problem``.  A callable ``solver(P, q, A, l, u) -> w | None`` (dense
        data for ``min ½wᵀPw + qᵀw, l ≤ Aw ≤ u``) is used as is (tests inject failures this
        way).  ``tunnel="socp"`` always uses Clarabel's native API.
    max_iterations : int
        Upper bound on SQP iterations per step (1 = pure RTI).
    budget : float
        Wall-time budget per ``solve`` [s].
    certificate_points : int
        K, the number of samples of the travelled segment in the certificate.
    s_grid_density : int
        Grid points per unit of s for the certificate's witness search.
    prox : float
        Weight of the proximal term :math:`\tfrac{\lambda}{2}\|w-\bar w\|^2` added to each QP
        (Levenberg-Marquardt); it vanishes at an SQP fixed point, so iterating still converges
        to a KKT point of the nonlinear problem.
    osqp_settings : dict, optional
        Overrides of the persistent OSQP workspace settings.
    """

    def __init__(self, robot: Any, *, N: int = 5, dt: float = 0.2, cs: float = 500.0,
                 ce: float = 100.0, R: Any = (250.0, 2.5), tunnel: str = "polygon",
                 facets: int = 16, solver: str | QPCallable = "osqp", max_iterations: int = 1,
                 budget: float = 0.02, certificate_points: int = 17,
                 s_grid_density: int = 20, prox: float = 1.0,
                 osqp_settings: dict[str, Any] | None = None) -> None:
        for attr in ("nx", "nu", "f", "jacobians", "u_min", "u_max", "x_min", "x_max",
                     "standstill", "stop_and_turn", "check_state"):
            if not hasattr(robot, attr):
                raise InvalidRobotError(f"TunnelMPC: robot {robot!r} has no attribute {attr!r}")

        def bad(name: str, value: Any, why: str) -> InvalidParameterError:
            return InvalidParameterError(f"TunnelMPC parameter {name}={value!r}: {why}")

        for name, v in (("N", N), ("facets", facets), ("max_iterations", max_iterations),
                        ("certificate_points", certificate_points),
                        ("s_grid_density", s_grid_density)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise bad(name, v, "must be an integer >= 1")
        if facets < 3:
            raise bad("facets", facets, "must be >= 3")
        if certificate_points < 2:
            raise bad("certificate_points", certificate_points, "must be >= 2")
        for name, v, strict in (("dt", dt, True), ("budget", budget, True), ("cs", cs, False),
                                ("ce", ce, False), ("prox", prox, False)):
            if not isinstance(v, (int, float, np.floating)) or not math.isfinite(v) or (
                v <= 0 if strict else v < 0
            ):
                raise bad(name, v, "must be a finite number " + ("> 0" if strict else ">= 0"))
        Rv = np.atleast_1d(np.asarray(R, dtype=float))
        if Rv.shape != (robot.nu,) or not np.all(np.isfinite(Rv)) or np.any(Rv < 0):
            raise bad("R", R, f"must be {robot.nu} finite numbers >= 0 (one per input)")
        if tunnel not in ("polygon", "socp"):
            raise bad("tunnel", tunnel, "must be 'polygon' or 'socp'")
        if not callable(solver):
            if not isinstance(solver, str):
                raise bad("solver", solver, "must be a solver name or a callable")
            if solver != "osqp":
                import qpsolvers

                name = solver.removeprefix("qpsolvers:")
                if name not in qpsolvers.available_solvers:
                    raise bad("solver", solver, "not an installed qpsolvers backend "
                              f"(available: {', '.join(qpsolvers.available_solvers)})")

        self.robot = robot
        self.N = int(N)
        self.dt = float(dt)
        self.cs = float(cs)
        self.ce = float(ce)
        self.R = Rv
        self.tunnel = tunnel
        self.facets = int(facets)
        self.solver = solver
        self.max_iterations = int(max_iterations)
        self.budget = float(budget)
        self.certificate_points = int(certificate_points)
        self.s_grid_density = int(s_grid_density)
        self.prox = float(prox)
        self._osqp_settings = {**_OSQP_DEFAULTS, **(osqp_settings or {})}
        self._setup_structure()
        self._osqp = None
        self._guess: np.ndarray | None = None
        if self.solver == "osqp" and self.tunnel == "polygon":
            self._setup_osqp()

    # ------------------------------------------------------------------ structure
    def _setup_structure(self) -> None:
        N, nu = self.N, self.robot.nu
        W = nu + 1
        nw = N * W
        self._W, self._nw = W, nw
        self._u_cols = (np.arange(N)[:, None] * W + np.arange(nu)[None, :]).ravel()
        self._ds_cols = np.arange(N) * W + nu
        M = self.facets
        ang = 2.0 * np.pi * np.arange(M) / M
        self._normals = np.column_stack([np.cos(ang), np.sin(ang)])
        self._cfac = math.cos(math.pi / M) if self.tunnel == "polygon" else 1.0
        x_min = np.asarray(self.robot.x_min, dtype=float)
        x_max = np.asarray(self.robot.x_max, dtype=float)
        self._bidx = np.flatnonzero(np.isfinite(x_min) | np.isfinite(x_max))
        self._xlo, self._xhi = x_min[self._bidx], x_max[self._bidx]
        nb = self._bidx.size
        self._nb = nb
        # constant bounds of w
        self._w_lo = np.tile(np.append(np.asarray(self.robot.u_min, float), 0.0), N)
        self._w_hi = np.tile(np.append(np.asarray(self.robot.u_max, float), 1.0), N)
        # stage k (x_{k+1}) depends on stages j <= k
        self._low = np.tril(np.ones((N, N), dtype=bool))
        stage_of_col = np.repeat(np.arange(N), W)
        dep = self._low[:, stage_of_col]  # (N, nw)
        # difference operator: du = D w - d0
        D = np.zeros((N * nu, nw))
        for i in range(N):
            D[i * nu:(i + 1) * nu, self._u_cols[i * nu:(i + 1) * nu]] = np.eye(nu)
            if i > 0:
                D[i * nu:(i + 1) * nu, self._u_cols[(i - 1) * nu:i * nu]] = -np.eye(nu)
        Rbar = np.tile(self.R, N)
        self._P_R = 2.0 * D.T @ (Rbar[:, None] * D)
        self._prox_I = self.prox * np.eye(nw)
        self._Q_prev = -2.0 * (D.T * Rbar)[:, :nu]  # q_R = Q_prev @ u_prev
        self._q_s = np.zeros(nw)
        self._q_s[self._ds_cols] = -self.cs
        # OSQP rows: [box nw] [s_N 1] [tunnel N*M] [state N*nb]
        m = nw + 1 + N * M + N * nb
        self._m = m
        mask = np.zeros((m, nw), dtype=bool)
        mask[np.arange(nw), np.arange(nw)] = True
        mask[nw, self._ds_cols] = True
        r0 = nw + 1
        mask[r0:r0 + N * M] = np.repeat(dep, M, axis=0)
        r1 = r0 + N * M
        if nb:
            mask[r1:] = np.repeat(dep, nb, axis=0)
        self._A_mask = mask
        self._A_idx = np.flatnonzero(mask.T.ravel())
        self._A_dense = np.zeros((m, nw))
        self._A_dense[np.arange(nw), np.arange(nw)] = 1.0
        self._A_dense[nw, self._ds_cols] = 1.0
        self._rows_tun = slice(r0, r1)
        self._rows_state = slice(r1, m)
        self._P_mask = np.triu(np.ones((nw, nw), dtype=bool))
        self._P_idx = np.flatnonzero(self._P_mask.T.ravel())
        self._l = np.full(m, -np.inf)
        self._u = np.full(m, np.inf)
        self._l[:nw], self._u[:nw] = self._w_lo, self._w_hi
        self._l[nw] = -np.inf
        self._l[self._rows_tun] = -np.inf

    def _setup_osqp(self) -> None:
        """Create the persistent OSQP workspace on the fixed sparsity pattern (all-ones data)."""
        import osqp
        import scipy.sparse as sp

        solver = osqp.OSQP()
        Ppat = sp.csc_matrix(self._P_mask.astype(float))
        Apat = sp.csc_matrix(self._A_mask.astype(float))
        solver.setup(Ppat, np.zeros(self._nw), Apat, self._l.copy(), self._u.copy(),
                     **self._osqp_settings,
                     time_limit=self.budget)
        self._osqp = solver

    def reset(self) -> None:
        """Forget the previous solution (the next guess is the trivial one) and warm starts."""
        self._guess = None
        if self._osqp is not None:
            self._osqp.warm_start(x=np.zeros(self._nw), y=np.zeros(self._m))

    # ------------------------------------------------------------------ helpers
    def _rollout(self, x: np.ndarray, w: np.ndarray, s_max: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Clip w to its bounds (and s to s_max) and roll out the exact model.

        Returns (w_clipped (N, W), X (N+1, nx), s (N+1,)).
        """
        robot, N, nu = self.robot, self.N, self.robot.nu
        w = np.minimum(np.maximum(w.reshape(N, self._W), self._w_lo.reshape(N, -1)),
                       self._w_hi.reshape(N, -1))
        s = np.zeros(N + 1)
        np.minimum(np.cumsum(w[:, nu]), s_max, out=s[1:])
        w[:, nu] = np.diff(s)
        X = np.empty((N + 1, robot.nx))
        X[0] = x
        for i in range(N):
            X[i + 1] = robot.f(X[i], w[i, :nu], self.dt)
        return w, X, s

    def _exact_cost(self, w: np.ndarray, X: np.ndarray, s: np.ndarray, u_prev: np.ndarray,
                    path: Any) -> float:
        nu = self.robot.nu
        du = np.diff(np.vstack([u_prev, w[:, :nu]]), axis=0)
        eN = np.asarray(path(s[-1]), dtype=float) - X[-1, :2]
        return float(-self.cs * s[-1] + self.ce * (eN @ eN) + np.sum(du * du * self.R))

    def _violation(self, X: np.ndarray, E: np.ndarray, e_max: float) -> float:
        """Largest violation of the (convexified) tunnel and the state bounds, stages 1..N."""
        if self.tunnel == "polygon":
            v = float(np.max(E[1:] @ self._normals.T)) - self._cfac * e_max
        else:
            v = float(np.max(np.hypot(E[1:, 0], E[1:, 1]))) - e_max
        if self._nb:
            xb = X[1:, self._bidx]
            v = max(v, float(np.max(self._xlo - xb)), float(np.max(xb - self._xhi)))
        return v

    def _certify(self, p: np.ndarray, x1: np.ndarray, s1: float, grid: np.ndarray,
                 path: Any, e_max: float) -> bool:
        """Exact-model certificate of the segment [p, h(x1)] (module docstring)."""
        if self._nb:
            xb = x1[self._bidx]
            if np.any(xb < self._xlo - _FEAS_TOL) or np.any(xb > self._xhi + _FEAS_TOL):
                return False
        p1 = x1[:2]
        K = self.certificate_points
        t = np.linspace(0.0, 1.0, K)[:, None]
        q = p + t * (p1 - p)
        wit = np.vstack([grid, np.asarray(path(s1), dtype=float)[None, :]])
        d = np.sqrt(np.min(np.sum((q[:, None, :] - wit[None, :, :]) ** 2, axis=2), axis=1))
        ell = float(np.hypot(*(p1 - p))) / (K - 1)
        return bool(np.all(d <= e_max) and np.all(0.5 * (d[:-1] + d[1:] + ell) <= e_max))

    # ------------------------------------------------------------------ QP
    def _build(self, x: np.ndarray, wbar: np.ndarray, Xbar: np.ndarray, sbar: np.ndarray,
               u_prev: np.ndarray, path: Any, e_max: float
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Linearise around (wbar, Xbar, sbar); returns G (N,2,nw), ebar (N,2), P, q, Dst."""
        robot, N, nu, nx, nw = self.robot, self.N, self.robot.nu, self.robot.nx, self._nw
        Sx = np.zeros((N, nx, N * nu))
        for k in range(N):
            A, B = robot.jacobians(Xbar[k], wbar[k, :nu], self.dt)
            if k > 0:
                np.matmul(A, Sx[k - 1], out=Sx[k])
            Sx[k][:, k * nu:(k + 1) * nu] = B
        s1 = sbar[1:]
        rbar = np.asarray(path(s1), dtype=float)
        T = np.asarray(path.derivative(s1), dtype=float)
        ebar = rbar - Xbar[1:, :2]
        G = np.zeros((N, 2, nw))
        G[:, :, self._u_cols] = -Sx[:, :2, :]
        G[:, :, self._ds_cols] = T[:, :, None] * self._low[:, None, :]
        wflat = wbar.ravel()
        GN = G[-1]
        # proximal (Levenberg-Marquardt) term (prox/2)|w - wbar|^2: same fixed points as plain SQP,
        # but a strongly convex QP (ADMM converges fast) and damped RTI steps
        P = self._P_R + (2.0 * self.ce) * (GN.T @ GN) + self._prox_I
        q = (self._q_s + self._Q_prev @ u_prev
             + (2.0 * self.ce) * (GN.T @ (ebar[-1] - GN @ wflat)) - self.prox * wflat)
        Dst = None
        if self._nb:
            Dst = np.zeros((N, self._nb, nw))
            Dst[:, :, self._u_cols] = Sx[:, self._bidx, :]
        return G, ebar, P, q, Dst

    def _qp_rows(self, G: np.ndarray, ebar: np.ndarray, Dst: np.ndarray | None,
                 Xbar: np.ndarray, wflat: np.ndarray, e_max: float, s_max: float) -> None:
        """Fill self._A_dense, self._l, self._u (polygon tunnel)."""
        N, M, nb = self.N, self.facets, self._nb
        Atun = np.matmul(self._normals[None], G)  # (N, M, nw)
        self._A_dense[self._rows_tun] = Atun.reshape(N * M, -1)
        self._u[self._rows_tun] = (self._cfac * e_max - ebar @ self._normals.T
                                   + Atun @ wflat).ravel()
        self._u[self._nw] = s_max
        if nb:
            self._A_dense[self._rows_state] = Dst.reshape(N * nb, -1)
            off = (Dst @ wflat) - Xbar[1:, self._bidx]
            self._l[self._rows_state] = (self._xlo + off).ravel()
            self._u[self._rows_state] = (self._xhi + off).ravel()

    def _solve_osqp(self, P: np.ndarray, q: np.ndarray, time_left: float) -> tuple[np.ndarray,
                                                                                    str]:
        import osqp

        Px = P.T.ravel()[self._P_idx]
        Ax = self._A_dense.T.ravel()[self._A_idx]
        solver = self._osqp
        solver.update(Px=Px, q=q, Ax=Ax, l=self._l, u=self._u)
        solver.update_settings(time_limit=max(time_left, 1e-6))
        res = solver.solve(raise_error=False)
        st = res.info.status_val
        if st == osqp.SolverStatus.OSQP_SOLVED:
            return np.array(res.x), "optimal"
        if st == osqp.SolverStatus.OSQP_SOLVED_INACCURATE:
            return np.array(res.x), "inaccurate"
        if st == osqp.SolverStatus.OSQP_TIME_LIMIT_REACHED:
            raise _Failure("budget")
        if st == osqp.SolverStatus.OSQP_MAX_ITER_REACHED:
            # ADMM stalls on rare, badly conditioned instances: second chance with the
            # interior-point Clarabel (via qpsolvers) on the same QP
            return self._solve_generic(P, q, backend="clarabel")
        raise _Failure("solver_failed")

    def _solve_generic(self, P: np.ndarray, q: np.ndarray, backend: str | None = None
                       ) -> tuple[np.ndarray, str]:
        A, lo, hi = self._A_dense, self._l, self._u
        nw = self._nw
        if backend is None and callable(self.solver):
            w = self.solver(P, q, A.copy(), lo.copy(), hi.copy())
            if w is None:
                raise _Failure("solver_failed")
            w = np.asarray(w, dtype=float).reshape(-1)
            if w.shape != (nw,) or not np.all(np.isfinite(w)):
                raise _Failure("solver_failed")
            return w, "optimal"
        import qpsolvers

        rows = A[nw:]
        lr, ur = lo[nw:], hi[nw:]
        up = np.isfinite(ur)
        dn = np.isfinite(lr)
        Gm = np.vstack([rows[up], -rows[dn]])
        hv = np.concatenate([ur[up], -lr[dn]])
        import scipy.sparse as sp

        prob = qpsolvers.Problem(sp.csc_matrix(P), q, sp.csc_matrix(Gm), hv, lb=self._w_lo,
                                 ub=self._w_hi)
        name = backend or self.solver.removeprefix("qpsolvers:")
        sol = qpsolvers.solve_problem(prob, solver=name, verbose=False)
        if not sol.found or sol.x is None or not np.all(np.isfinite(sol.x)):
            raise _Failure("solver_failed")
        return np.asarray(sol.x, dtype=float), "optimal"

    def _solve_socp(self, P: np.ndarray, q: np.ndarray, G: np.ndarray, ebar: np.ndarray,
                    Dst: np.ndarray | None, Xbar: np.ndarray, wflat: np.ndarray, e_max: float,
                    s_max: float, time_left: float) -> tuple[np.ndarray, str]:
        import clarabel
        import scipy.sparse as sp

        N, nw, nb = self.N, self._nw, self._nb
        I = np.eye(nw)
        blocks = [I, -I, np.zeros((1, nw))]
        blocks[2][0, self._ds_cols] = 1.0
        b = [self._w_hi, -self._w_lo, [s_max]]
        if nb:
            Dm = Dst.reshape(N * nb, nw)
            off = (Dst @ wflat - Xbar[1:, self._bidx]).ravel()
            lo = np.tile(self._xlo, N) + off
            hi = np.tile(self._xhi, N) + off
            fu, fl = np.isfinite(hi), np.isfinite(lo)
            blocks += [Dm[fu], -Dm[fl]]
            b += [hi[fu], -lo[fl]]
        n_nonneg = sum(blk.shape[0] for blk in blocks)
        for k in range(N):
            blk = np.zeros((3, nw))
            blk[1:] = -G[k]
            blocks.append(blk)
            b.append(np.concatenate([[e_max], ebar[k] - G[k] @ wflat]))
        Am = sp.csc_matrix(np.vstack(blocks))
        bv = np.concatenate([np.asarray(v, dtype=float).ravel() for v in b])
        cones = [clarabel.NonnegativeConeT(n_nonneg)] + [clarabel.SecondOrderConeT(3)] * N
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.time_limit = max(time_left, 1e-6)
        Pm = sp.csc_matrix(np.triu(P))
        sol = clarabel.DefaultSolver(Pm, q, Am, bv, cones, settings).solve()
        st = sol.status
        if st == clarabel.SolverStatus.Solved:
            status = "optimal"
        elif st == clarabel.SolverStatus.AlmostSolved:
            status = "inaccurate"
        elif st == clarabel.SolverStatus.MaxTime:
            raise _Failure("budget")
        else:
            raise _Failure("solver_failed")
        x = np.asarray(sol.x, dtype=float)
        if not np.all(np.isfinite(x)):
            raise _Failure("solver_failed")
        return x, status

    # ------------------------------------------------------------------ public
    def _validate(self, x: Any, u_prev: Any, path: Any, e_max: Any, s_max: Any
                  ) -> tuple[np.ndarray, np.ndarray, float, float]:
        robot = self.robot
        x = robot.check_state(x)
        if self._nb:
            xb = x[self._bidx]
            if np.any(xb < self._xlo - _FEAS_TOL) or np.any(xb > self._xhi + _FEAS_TOL):
                raise InvalidRobotError(
                    f"TunnelMPC: state {x} violates the robot's state bounds "
                    f"[{robot.x_min}, {robot.x_max}]"
                )
        if u_prev is None:
            u_prev = robot.standstill(x)
        else:
            u_prev = robot.check_input(u_prev)
        if not (callable(path) and hasattr(path, "derivative")):
            raise InvalidParameterError("TunnelMPC: path must be callable and have .derivative")
        try:
            e = float(e_max)
        except (TypeError, ValueError):
            raise InvalidParameterError(f"TunnelMPC: e_max={e_max!r} is not a number") from None
        if not math.isfinite(e) or e <= 0:
            raise InvalidParameterError(f"TunnelMPC: e_max={e_max!r} must be finite and > 0")
        if s_max is None:
            s_max = getattr(path, "N", self.N)
        try:
            sm = float(s_max)
        except (TypeError, ValueError):
            raise InvalidParameterError(f"TunnelMPC: s_max={s_max!r} is not a number") from None
        if not math.isfinite(sm) or sm <= 0:
            raise InvalidParameterError(f"TunnelMPC: s_max={s_max!r} must be finite and > 0")
        return x, u_prev, e, sm

    def _fallback(self, x: np.ndarray, path: Any, s_max: float, reason: str, iterations: int,
                  t0: float) -> MPCSolution:
        robot, N = self.robot, self.N
        u = self._turn_input(x, path, s_max)
        u_seq = np.tile(u, (N, 1))
        X = np.empty((N + 1, robot.nx))
        X[0] = x
        for i in range(N):  # keep turning in place over the horizon (position fixed)
            u_seq[i] = robot.stop_and_turn(X[i], self._direction(X[i], path, s_max), self.dt)
            X[i + 1] = robot.f(X[i], u_seq[i], self.dt)
        r0 = np.asarray(path(0.0), dtype=float)
        self._guess = None
        return MPCSolution(u=u, ds=np.zeros(N), u_seq=u_seq, x_pred=X, s_pred=np.zeros(N + 1),
                           e_pred=np.tile(r0, (N + 1, 1)) - X[:, :2], cost=float("nan"),
                           status="fallback", certified=True, fallback_reason=reason,
                           iterations=iterations, solve_time=time.perf_counter() - t0)

    def _direction(self, x: np.ndarray, path: Any, s_max: float) -> np.ndarray:
        """Direction of the path ahead: towards r̂(min(1, s_max)), else along r̂'(0)."""
        p = x[:2]
        d = np.asarray(path(min(1.0, s_max)), dtype=float) - p
        if float(np.hypot(d[0], d[1])) > 1e-3:
            return d
        d = np.asarray(path.derivative(0.0), dtype=float)
        if float(np.hypot(d[0], d[1])) > 1e-9:
            return d
        return np.zeros(2)

    def _turn_input(self, x: np.ndarray, path: Any, s_max: float) -> np.ndarray:
        return np.asarray(self.robot.stop_and_turn(x, self._direction(x, path, s_max), self.dt),
                          dtype=float)

    def _initial_guess(self, x: np.ndarray, path: Any, e_max: float, s_max: float
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        N, nu = self.N, self.robot.nu
        trivial = np.zeros((N, self._W))
        trivial[:, :nu] = self.robot.standstill(x)
        if self._guess is not None:
            g = self._guess
            shifted = np.vstack([g[1:], g[-1:]])
            # blend towards the trivial guess until the exact rollout is feasible; a guess that
            # moves keeps the effect of every input visible to the linearisation
            for alpha in _GUESS_BLEND:
                w, X, s = self._rollout(x, trivial + alpha * (shifted - trivial), s_max)
                E = np.asarray(path(s), dtype=float) - X[:, :2]
                if self._violation(X, E, e_max) <= 0.0:
                    return w, X, s
        return self._rollout(x, trivial, s_max)

    def solve(self, x: Any, u_prev: Any, path: Any, e_max: float, *,
              s_max: float | None = None) -> MPCSolution:
        r"""One MPC step: real-time iteration(s) and the exact-model certificate.

        Parameters
        ----------
        x : array_like, shape (nx,)
            Current robot state.
        u_prev : array_like, shape (nu,) or None
            Last applied input :math:`u_{-1}` (None: the stand-still input).
        path : PathPolynomial-like
            :math:`\hat r`, with vectorised ``path(s)`` and ``path.derivative(s)``.
        e_max : float
            Tunnel radius, > 0.
        s_max : float, optional
            Upper bound of the path coordinate (default ``path.N``, else ``N``).

        Returns
        -------
        MPCSolution
            ``u`` is always certified; ``fallback_reason`` says when the fallback was used.
        """
        t0 = time.perf_counter()
        x, u_prev, e_max, s_max = self._validate(x, u_prev, path, e_max, s_max)
        robot, nu = self.robot, self.robot.nu
        p = x[:2]
        r0 = np.asarray(path(0.0), dtype=float)
        if float(np.hypot(*(r0 - p))) > self._cfac * e_max:
            return self._fallback(x, path, s_max, "infeasible_start", 0, t0)
        n_grid = max(2, math.ceil(s_max * self.s_grid_density) + 1)
        grid = np.asarray(path(np.linspace(0.0, s_max, n_grid)), dtype=float)

        wbar, Xbar, sbar = self._initial_guess(x, path, e_max, s_max)
        best = None  # (key, w, X, s, status, iteration)
        reason = None
        it = 0
        iter_time = 0.0
        while it < self.max_iterations:
            t_it = time.perf_counter()
            elapsed = t_it - t0
            if it > 0 and elapsed + iter_time > self.budget:
                break
            it += 1
            G, ebar, P, q, Dst = self._build(x, wbar, Xbar, sbar, u_prev, path, e_max)
            wflat = wbar.ravel()
            try:
                left = self.budget - (time.perf_counter() - t0)
                if left <= 0:
                    raise _Failure("budget")
                if self.tunnel == "socp":
                    w, status = self._solve_socp(P, q, G, ebar, Dst, Xbar, wflat, e_max, s_max,
                                                 left)
                else:
                    self._qp_rows(G, ebar, Dst, Xbar, wflat, e_max, s_max)
                    if self.solver == "osqp":
                        w, status = self._solve_osqp(P, q, left)
                    else:
                        w, status = self._solve_generic(P, q)
                if time.perf_counter() - t0 > self.budget:
                    raise _Failure("budget")
            except _Failure as fail:
                reason = fail.reason
                break
            except Exception:  # a solver raising must not crash the robot
                reason = "solver_exception"
                break
            w, X, s = self._rollout(x, w, s_max)
            E = np.asarray(path(s), dtype=float) - X[:, :2]
            cost = self._exact_cost(w, X, s, u_prev, path)
            viol = self._violation(X, E, e_max)
            ok = self._certify(p, X[1], s[1], grid, path, e_max)
            step = float(np.max(np.abs(w - wbar)))
            if ok:
                key = (max(viol, 1e-6), cost)
                if best is None or key < best[0]:
                    best = (key, w, X, s, E, cost, status)
            elif reason is None:
                reason = "certificate"
            iter_time = time.perf_counter() - t_it
            wbar, Xbar, sbar = w, X, s
            if step < 1e-9:
                break
        if best is None:
            return self._fallback(x, path, s_max, reason or "certificate", it, t0)
        _, w, X, s, E, cost, status = best
        self._guess = w.copy()
        u_seq = w[:, :nu].copy()
        if float(np.hypot(*(X[1, :2] - p))) <= 1e-4 * self.robot.dp_max(self.dt):
            # standing still: turning towards the path is equally safe and not visible to the
            # Gauss-Newton model at v = 0
            ut = self._turn_input(x, path, s_max)
            x1 = robot.f(x, ut, self.dt)
            if np.array_equal(x1[:2], p) and self._certify(p, x1, s[1], grid, path, e_max):
                u_seq[0] = ut
                w[0, :nu] = ut
                w, X, s = self._rollout(x, w, s_max)
                E = np.asarray(path(s), dtype=float) - X[:, :2]
                cost = self._exact_cost(w, X, s, u_prev, path)
                self._guess = w.copy()
        return MPCSolution(u=u_seq[0].copy(), ds=w[:, nu].copy(), u_seq=u_seq, x_pred=X,
                           s_pred=s, e_pred=E, cost=cost, status=status, certified=True,
                           fallback_reason=None, iterations=it,
                           solve_time=time.perf_counter() - t0)

    # ------------------------------------------------------------------ reference
    def reference_solution(self, x: Any, u_prev: Any, path: Any, e_max: float, *,
                           s_max: float | None = None, w0: Any = None, maxiter: int = 500
                           ) -> tuple[np.ndarray, float, bool]:
        r"""Solve the same nonlinear program to convergence with scipy SLSQP (a reference).

        Uses the exact dynamics, the exact path and the same tunnel set (polygon or disc).

        Returns
        -------
        (w, cost, success) : ndarray (N, nu + 1), float, bool
            ``success`` is SLSQP's flag *and* the result being feasible to 1e-6.
        """
        from scipy.optimize import minimize

        x, u_prev, e_max, s_max = self._validate(x, u_prev, path, e_max, s_max)
        N, nu, W = self.N, self.robot.nu, self._W
        if w0 is None:
            w0 = np.zeros((N, W))
            w0[:, :nu] = self.robot.standstill(x)
        w0 = np.asarray(w0, dtype=float).ravel()

        def roll(wf: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            wr = wf.reshape(N, W)
            s = np.concatenate([[0.0], np.cumsum(wr[:, nu])])
            X = np.empty((N + 1, self.robot.nx))
            X[0] = x
            for i in range(N):
                X[i + 1] = self.robot.f(X[i], wr[i, :nu], self.dt)
            return wr, X, s

        def obj(wf: np.ndarray) -> float:
            wr, X, s = roll(wf)
            return self._exact_cost(wr, X, s, u_prev, path)

        def cons(wf: np.ndarray) -> np.ndarray:
            _, X, s = roll(wf)
            E = np.asarray(path(np.clip(s[1:], 0, s_max)), dtype=float) - X[1:, :2]
            if self.tunnel == "polygon":
                c = (self._cfac * e_max - E @ self._normals.T).ravel()
            else:
                c = e_max**2 - np.sum(E * E, axis=1)
            parts = [c, [s_max - s[-1]]]
            if self._nb:
                xb = X[1:, self._bidx]
                parts += [(xb - self._xlo).ravel(), (self._xhi - xb).ravel()]
            return np.concatenate([np.asarray(v, dtype=float).ravel() for v in parts])

        bounds = list(zip(self._w_lo, self._w_hi, strict=True))
        res = minimize(obj, w0, method="SLSQP", bounds=bounds,
                       constraints=[{"type": "ineq", "fun": cons}],
                       options={"maxiter": maxiter, "ftol": 1e-12})
        wr = np.clip(res.x, self._w_lo, self._w_hi)
        feas = bool(np.min(cons(wr)) >= -1e-6)
        # status 8 ("positive directional derivative in line search") is SLSQP stalling at
        # machine precision at the optimum; accept it when the point is feasible
        return wr.reshape(N, W), float(obj(wr)), bool(res.status in (0, 8)) and feas

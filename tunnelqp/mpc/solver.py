r"""TunnelMPC: the tunnel-following MPC solved by real-time iteration, one QP per step.

The problem (paper eq. (10)): extended state :math:`z_i = (x_i, s_i)`, input
:math:`\mu_i = (u_i, \Delta s_i)`, :math:`s_0 = 0`, horizon :math:`N`,

.. math::

    \min_{\mu}\; -c_s s_N + c_e\|e_N\|^2 + \sum_{i=0}^{N-1}\Delta u_i^T R\,\Delta u_i
    \quad\text{s.t.}\quad x_{i+1} = f(x_i, u_i),\ s_{i+1} = s_i + \Delta s_i,\
    u_i \in [u_{min}, u_{max}],\ \Delta s_i\in[0,1],\ s_i\in[0, s_{max}],\
    x_{min}\le x_i\le x_{max},\ \|e_i\|\le e_{max}\ (i=1..N),

with :math:`e_i = \hat r(s_i) - H x_i` and :math:`\Delta u_i = u_i - u_{i-1}`.

Each step (:meth:`TunnelMPC.solve`): the previous solution shifted by one stage and rolled
out on the exact model from the current state is the guess; :func:`tunnelqp.mpc.qp.build_qp`
linearises around it into a condensed QP; the backend (:mod:`tunnelqp.mpc.backends`) solves
it; the first input is certified on the exact model (:mod:`tunnelqp.mpc.certificate`).  A
failed or uncertified QP around an infeasible guess is retried once around a feasible one;
what still fails gives the certified fallback (a creep along the tunnel, turn in place or
stand still), with a :class:`FallbackReason`.  The design and its measured decisions:
``docs/design/mpc.md``.

About 810 lines, one job: the real-time iteration, its guesses, the certificate and the
fallback share the horizon arrays, the witness grid and the budget clock of one solve.
"""

from __future__ import annotations

import enum
import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from tunnelqp.clock import now as clock_now
from tunnelqp.compilecache import kernel
from tunnelqp.errors import InvalidParameterError, InvalidRobotError
from tunnelqp.mpc.backends import Backend, QPCallable, QPStatus, make_backend
from tunnelqp.mpc.certificate import FEAS_TOL, certify_step
from tunnelqp.mpc.creep import creep_input
from tunnelqp.mpc.qp import QP, QPBuffers, build_qp, qp_structure
from tunnelqp.params import check_parameter
from tunnelqp.validation import check_point

__all__ = ["FallbackReason", "MPCSolution", "MPCStatus", "TunnelMPC"]


class MPCStatus(enum.StrEnum):
    """Status of an :class:`MPCSolution` (values are the strings used before: ``"optimal"``)."""

    OPTIMAL = "optimal"
    INACCURATE = "inaccurate"
    FALLBACK = "fallback"


class FallbackReason(enum.StrEnum):
    """Why the certified fallback input was applied."""

    #: :math:`\|\hat r(0) - p\| > e_{max}`: even standing still leaves the tunnel.
    INFEASIBLE_START = "infeasible_start"
    #: The QP backend found no solution (infeasible, iteration limit without rescue, ...).
    SOLVER_FAILED = "solver_failed"
    #: The backend (or its output) raised an exception.
    SOLVER_EXCEPTION = "solver_exception"
    #: The time budget ran out before a certified solution.
    BUDGET = "budget"
    #: Solutions were found but none passed the exact-model certificate.
    CERTIFICATE = "certificate"

    @property
    def description(self) -> str:
        """One line saying what happened."""
        return _REASON_TEXT[self]


_REASON_TEXT = {
    FallbackReason.INFEASIBLE_START: "the path start is farther than e_max from the robot",
    FallbackReason.SOLVER_FAILED: "the QP backend found no solution",
    FallbackReason.SOLVER_EXCEPTION: "the QP backend raised an exception",
    FallbackReason.BUDGET: "the time budget ran out",
    FallbackReason.CERTIFICATE: "no solution passed the exact-model certificate",
}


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
    status : MPCStatus
        ``"optimal"``, ``"inaccurate"``, ``"fallback"`` (a ``str`` enum).
    certified : bool
        True: the first input keeps the travelled segment inside the tunnel (or is a
        stand-still input).  Always True for a returned solution.
    fallback_reason : FallbackReason or None
        Why the fallback was used (a ``str`` enum: ``"solver_failed"``, ``"budget"``, ...).
    iterations : int
        Number of SQP (real-time) iterations done.
    solve_time : float
        Wall time in seconds.
    detail : str
        More about the fallback (the backend's own status, an exception's message).
    """

    u: np.ndarray
    ds: np.ndarray
    u_seq: np.ndarray
    x_pred: np.ndarray
    s_pred: np.ndarray
    e_pred: np.ndarray
    cost: float
    status: MPCStatus
    certified: bool
    fallback_reason: FallbackReason | None
    iterations: int
    solve_time: float
    detail: str = ""

    def __repr__(self) -> str:
        why = ("" if self.fallback_reason is None
               else f", fallback_reason={str(self.fallback_reason)!r}")
        return (f"MPCSolution(status={str(self.status)!r}{why}, certified={self.certified}, "
                f"u={np.round(self.u, 4).tolist()}, cost={self.cost:.4g}, "
                f"iterations={self.iterations}, solve_time_ms={1e3 * self.solve_time:.3f})")

    @property
    def found(self) -> bool:
        """True when the solver's solution (not the fallback) is applied."""
        return self.fallback_reason is None

    @property
    def reason(self) -> str:
        """Readable fallback reason (empty when the solution is applied)."""
        if self.fallback_reason is None:
            return ""
        text = FallbackReason(self.fallback_reason).description
        return f"{text} ({self.detail})" if self.detail else text


#: Backend outcomes -> the MPC's status (solved) or fallback reason (failed).
_SOLVED = {QPStatus.OPTIMAL: MPCStatus.OPTIMAL, QPStatus.INACCURATE: MPCStatus.INACCURATE}
_FAILED = {QPStatus.FAILED: FallbackReason.SOLVER_FAILED, QPStatus.BUDGET: FallbackReason.BUDGET}

#: Blend factors tried for the shifted guess before the trivial one.
GUESS_BLEND = (1.0, 0.7, 0.4, 0.15)


# ---------------------------------------------------------------------- numba kernels
@kernel
def _evaluate(U, s, X, E, Ec, u_prev, R, csw, cw, normals, c_tun, disc, bidx, xlo, xhi):
    """Exact objective and largest constraint violation (stages 1..N) of a rolled-out sequence.

    cost = sum_i (cw_i |Ec_i|^2 - csw_i s_i) + sum_i (u_i - u_{i-1})' R (u_i - u_{i-1}),
    i = 1..N (the paper: csw = (0, .., 0, cs), cw = (0, .., 0, ce), Ec = E, the errors from the
    path; with a target Ec_i = target - p_i);
    violation = max over i >= 1 of (max_j n_j' E_i - c_tun  or  |E_i| - c_tun when ``disc``)
    and of the state-bound violations.
    """
    N, nu = U.shape
    cost = 0.0
    for i in range(1, N + 1):
        cost += cw[i - 1] * (Ec[i, 0] * Ec[i, 0] + Ec[i, 1] * Ec[i, 1]) - csw[i - 1] * s[i]
    for i in range(N):
        for c in range(nu):
            d = U[i, c] - (u_prev[c] if i == 0 else U[i - 1, c])
            cost += R[c] * d * d
    viol = -np.inf
    for i in range(1, N + 1):
        if disc:
            v = math.hypot(E[i, 0], E[i, 1]) - c_tun
            if v > viol:
                viol = v
        else:
            for j in range(normals.shape[0]):
                v = normals[j, 0] * E[i, 0] + normals[j, 1] * E[i, 1] - c_tun
                if v > viol:
                    viol = v
        for b in range(bidx.size):
            xv = X[i, bidx[b]]
            if xlo[b] - xv > viol:
                viol = xlo[b] - xv
            if xv - xhi[b] > viol:
                viol = xv - xhi[b]
    return cost, viol


class _Failure(Exception):
    def __init__(self, reason: FallbackReason, detail: str = "") -> None:
        super().__init__(reason)
        self.reason = reason
        self.detail = detail


#: One trajectory of the horizon: (w (N, nu + 1), X (N + 1, nx), s (N + 1,)).
Trajectory = tuple[np.ndarray, np.ndarray, np.ndarray]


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
    cs_stage : float
        Progress weight of the intermediate stages: the progress term is
        :math:`-c_s s_N - \tfrac{c_{s,stage}}{N}\sum_{i=1}^{N} s_i` (0: the paper's).  With
        :math:`c_s s_N` alone, once :math:`s_N` reaches its bound (the end of the path) or the
        robot is at its speed limit, *when* the reference advances costs nothing, so a plan
        that stands now and moves from the next step on is as good as moving now, and the
        real-time iteration keeps choosing it (procrastination).  The stage sum rewards early
        progress; it is linear in the increments
        (:math:`\sum_i s_i = \sum_j (N - j)\,\Delta s_j`), so the QP keeps its size.
    tunnel : {"polygon", "socp"}
        Convexification of :math:`\|e\| \le e_{max}`.
    facets : int
        M, the number of facets of the inscribed polygon (``"polygon"`` only).
    solver : str or callable
        ``"daqp"``: persistent DAQP dual active-set workspace (default, fastest, exact).
        ``"osqp"``: persistent OSQP workspace.  Any other name (optionally
        prefixed ``"qpsolvers:"``, e.g. ``"qpsolvers:osqp"``, ``"clarabel"``) goes through
        ``qpsolvers.solve_problem``.  A callable ``solver(P, q, A, l, u) -> w | None`` (dense
        data for ``min ½wᵀPw + qᵀw, l ≤ Aw ≤ u``) is used as is (tests inject failures this
        way).  ``tunnel="socp"`` always uses Clarabel's native API.
    max_iterations : int
        Upper bound on SQP iterations per step (1 = pure RTI).
    cold_iterations : int
        Upper bound on SQP iterations at a *cold* step, one without a previous solution (the
        first step, after :meth:`reset` or a fallback), when larger than ``max_iterations``:
        the usual initialisation of real-time iteration.  From the stand-still guess one QP
        starts about one step late (linearised at :math:`v = 0`), and the closed loop keeps
        that lag: on ``static_goal`` the one-iteration run arrived 0.4 s late (J_d +11 %);
        with cold iterations it matches the converged run.  Default 10: iterated SQP needs a
        median of 9 (3 were not enough from some starts).  The budget still applies.
    budget : float
        Wall-time budget per ``solve`` [s].
    certificate_points : int
        K, the number of samples of the travelled segment in the certificate.
    s_grid_density : int
        Grid points per unit of s for the certificate's witness search.
    prox : float
        Weight of the proximal term :math:`\tfrac{\lambda}{2}\|w-\bar w\|^2` added to each QP
        (Levenberg-Marquardt); it vanishes at an SQP fixed point, so iterating still converges
        to a KKT point of the nonlinear problem.  Smaller is faster to converge; it keeps the
        QP strictly convex (the dual active-set solver needs that).
    osqp_settings : dict, optional
        Overrides of the persistent OSQP workspace settings.
    daqp_settings : dict, optional
        Overrides of the DAQP workspace settings (e.g. ``{"iter_limit": 1000}``).
    creep : bool
        A fallback for want of a certified QP solution (not of time) moves the robot along
        the tunnel by a certified short step when one exists (:mod:`tunnelqp.mpc.creep`;
        ControllerParams ``escape``); False keeps the stand-still / turn-in-place fallback.
    """

    def __init__(self, robot: Any, *, N: int = 5, dt: float = 0.2, cs: float = 500.0,
                 ce: float = 100.0, R: Any = (250.0, 2.5), cs_stage: float = 0.0,
                 tunnel: str = "polygon",
                 facets: int = 16, solver: str | QPCallable = "daqp", max_iterations: int = 1,
                 cold_iterations: int = 10, budget: float = 0.02, certificate_points: int = 17,
                 s_grid_density: int = 20, prox: float = 0.1,
                 osqp_settings: dict[str, Any] | None = None,
                 daqp_settings: dict[str, Any] | None = None, creep: bool = True) -> None:
        for attr in ("nx", "nu", "f", "jacobians", "u_min", "u_max", "x_min", "x_max",
                     "standstill", "stop_and_turn", "check_state"):
            if not hasattr(robot, attr):
                raise InvalidRobotError(f"TunnelMPC: robot {robot!r} has no attribute {attr!r}")
        owner = "TunnelMPC parameter"
        for name, v in (("N", N), ("dt", dt), ("cs", cs), ("ce", ce), ("cs_stage", cs_stage),
                        ("tunnel", tunnel),
                        ("facets", facets), ("solver", solver),
                        ("max_iterations", max_iterations), ("cold_iterations", cold_iterations),
                        ("certificate_points", certificate_points),
                        ("s_grid_density", s_grid_density), ("prox", prox),
                        ("osqp_settings", osqp_settings), ("daqp_settings", daqp_settings)):
            check_parameter(name, v, owner)
        check_parameter("budget", budget, owner, spec_name="mpc_budget")
        self.creep = bool(check_parameter("creep", creep, owner, spec_name="escape"))
        Rv = np.atleast_1d(np.asarray(check_parameter("R", R, owner), dtype=float))
        if Rv.shape != (robot.nu,):
            raise InvalidParameterError(f"{owner} R={R!r}: must be {robot.nu} finite numbers "
                                        ">= 0 (one per input)")
        self.robot = robot
        self.N = int(N)
        self.dt = float(dt)
        self.cs = float(cs)
        self.ce = float(ce)
        self.cs_stage = float(cs_stage)
        # error weights of the stages 1..N and their target, set per solve (the paper's
        # terminal cost ce |e_N|^2 from the path by default)
        self._cw = np.zeros(self.N)
        self._cw[-1] = self.ce
        self._stage_weight: Any = None  # the stage weight in _cw[:-1] (None: not set yet)
        self._target: np.ndarray | None = None
        self.R = Rv
        self.tunnel = tunnel
        self.facets = int(facets)
        self.solver = solver
        self.max_iterations = int(max_iterations)
        self.cold_iterations = int(cold_iterations)
        self.budget = float(budget)
        self.certificate_points = int(certificate_points)
        self.s_grid_density = int(s_grid_density)
        self.prox = float(prox)
        self._dp_max = float(robot.dp_max(self.dt)) if hasattr(robot, "dp_max") else 0.0
        #: The fixed part of the condensed QP (:class:`tunnelqp.mpc.qp.QPStructure`).
        self.structure = qp_structure(robot, N=self.N, R=Rv, cs=self.cs, ce=self.ce,
                                      prox=self.prox, facets=self.facets, tunnel=tunnel,
                                      cs_stage=self.cs_stage)
        st = self.structure
        self._pos = st.pos_sel
        self._W = st.W
        self._w_lo2 = st.w_lo.reshape(N, st.W)
        self._w_hi2 = st.w_hi.reshape(N, st.W)
        self._normals = st.polygon_normals()
        self._buffers = QPBuffers(st)
        # vectorised horizon methods of tunnelqp.robots.Robot; plain loops for duck-typed robots
        self._roll = getattr(robot, "rollout", None) or self._roll_loop
        self._jac = getattr(robot, "stage_jacobians", None) or self._jac_loop
        #: The QP backend (:mod:`tunnelqp.mpc.backends`); owns its persistent workspace.
        self.backend: Backend = make_backend(solver, tunnel, budget=self.budget,
                                             osqp_settings=osqp_settings,
                                             daqp_settings=daqp_settings)
        self.backend.setup(st)
        self._guess: np.ndarray | None = None
        self._s_grid: tuple[float, np.ndarray] = (-1.0, np.zeros(0))  # certificate's s grid

    def reset(self) -> None:
        """Forget the previous solution (the next guess is the trivial one) and warm starts."""
        self._guess = None
        self.backend.reset()

    # ------------------------------------------------------------------ state
    @property
    def guess(self) -> np.ndarray | None:
        """The previous solution ``w`` (N, nu + 1) that the next step shifts (None: cold)."""
        return self._guess

    @guess.setter
    def guess(self, w: Any) -> None:
        self._guess = None if w is None else np.array(w, dtype=float).reshape(self.N, self._W)

    @property
    def normals(self) -> np.ndarray:
        """Facet normals (M, 2) of the tunnel polygon as last oriented (:meth:`orient`)."""
        return self._normals

    # ------------------------------------------------------------------ helpers
    def rollout(self, x: np.ndarray, w: np.ndarray, s_max: float) -> Trajectory:
        """Clip ``w`` to its bounds (and s to ``s_max``) and roll out the exact model.

        Returns ``(w_clipped (N, nu + 1), X (N + 1, nx), s (N + 1,))``.
        """
        nu = self.robot.nu
        w = np.minimum(np.maximum(w.reshape(self._w_lo2.shape), self._w_lo2), self._w_hi2)
        # s_k = min(sum_{j<k} ds_j, s_max) and ds_k = s_{k+1} - s_k on Python floats: the
        # additions of np.cumsum (sequential) and the same comparisons and subtractions
        acc, sk = 0.0, [0.0]
        for d in w[:, nu].tolist():
            acc += d
            sk.append(acc if acc <= s_max or acc != acc else s_max)
        w[:, nu] = [b - a for a, b in itertools.pairwise(sk)]
        return w, self._roll(x, w[:, :nu], self.dt), np.array(sk)

    def _roll_loop(self, x: np.ndarray, U: np.ndarray, dt: float) -> np.ndarray:
        X = np.empty((U.shape[0] + 1, self.robot.nx))
        X[0] = x
        for k in range(U.shape[0]):
            X[k + 1] = self.robot.f(X[k], U[k], dt)
        return X

    def _jac_loop(self, X: np.ndarray, U: np.ndarray, dt: float
                  ) -> tuple[np.ndarray, np.ndarray]:
        n, nx, nu = U.shape[0], self.robot.nx, self.robot.nu
        A, B = np.empty((n, nx, nx)), np.empty((n, nx, nu))
        for k in range(n):
            A[k], B[k] = self.robot.jacobians(X[k], U[k], self.dt)
        return A, B

    def _evaluate(self, w: np.ndarray, X: np.ndarray, s: np.ndarray, E: np.ndarray,
                  u_prev: np.ndarray, e_max: float) -> tuple[float, float]:
        """(exact objective, largest violation of the convexified tunnel and state bounds)."""
        st = self.structure
        Ec = E if self._target is None else self._target - X[:, self._pos]
        cost, viol = _evaluate(w[:, :self.robot.nu], s, X, E, Ec, u_prev, self.R, st.csw,
                               self._cw, self._normals, st.cfac * e_max, self.tunnel == "socp",
                               st.bidx, st.xlo, st.xhi)
        return float(cost), float(viol)

    def _exact_cost(self, w: np.ndarray, X: np.ndarray, s: np.ndarray, u_prev: np.ndarray,
                    path: Any) -> float:
        E = np.asarray(path(s), dtype=float) - X[:, self._pos]
        return self._evaluate(w, X, s, E, u_prev, 1.0)[0]

    def _certify(self, p: np.ndarray, x1: np.ndarray, s1: float, grid: np.ndarray,
                 path: Any, e_max: float) -> bool:
        st = self.structure
        return certify_step(p, x1, x1[self._pos], np.asarray(path(s1), dtype=float), grid,
                            e_max, self.certificate_points, st.bidx, st.xlo, st.xhi)

    # ------------------------------------------------------------------ QP
    def build_qp(self, wbar: np.ndarray, Xbar: np.ndarray, sbar: np.ndarray,
                 u_prev: np.ndarray, path: Any, e_max: float, s_max: float, *,
                 buffers: QPBuffers | None = None) -> QP:
        """The condensed QP linearised around the trajectory ``(wbar, Xbar, sbar)``.

        The Jacobians come from the robot, :math:`\\hat r` and :math:`\\hat r'` at
        ``sbar[1:]`` from ``path``, the polygon from the last :meth:`orient`; see
        :func:`tunnelqp.mpc.qp.build_qp`.  Without ``buffers`` the QP owns fresh arrays.
        """
        A, B = self._jac(Xbar, wbar[:, :self.robot.nu], self.dt)
        s1 = sbar[1:]
        return build_qp(self.structure, A=A, B=B, r=np.asarray(path(s1), dtype=float),
                        T=np.asarray(path.derivative(s1), dtype=float), Xbar=Xbar, wbar=wbar,
                        u_prev=u_prev, normals=self._normals, e_max=e_max, s_max=s_max,
                        buffers=buffers, cw=self._cw, target=self._target)

    # ------------------------------------------------------------------ public
    def _validate(self, x: Any, u_prev: Any, path: Any, e_max: Any, s_max: Any
                  ) -> tuple[np.ndarray, np.ndarray, float, float]:
        robot = self.robot
        x = robot.check_state(x)
        if self.structure.nb:
            xb = x[self.structure.bidx]
            st = self.structure
            if np.any(xb < st.xlo - FEAS_TOL) or np.any(xb > st.xhi + FEAS_TOL):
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

    def _fallback(self, x: np.ndarray, path: Any, s_max: float, reason: FallbackReason,
                  iterations: int, t0: float, detail: str = "", *, grid: Any = None,
                  e_max: float = 0.0) -> MPCSolution:
        robot, N, pos = self.robot, self.N, self._pos
        u = self._turn_input(x, path, s_max)
        u_seq = np.tile(u, (N, 1))
        X = np.empty((N + 1, robot.nx))
        X[0] = x
        for i in range(N):  # keep turning in place over the horizon (position fixed)
            u_seq[i] = robot.stop_and_turn(X[i], self._direction(X[i], path, s_max), self.dt)
            X[i + 1] = robot.f(X[i], u_seq[i], self.dt)
        r0 = np.asarray(path(0.0), dtype=float)
        self._guess = None
        uc = None  # a short certified step along the path (not when the time is spent)
        if self.creep and grid is not None and reason != FallbackReason.BUDGET:
            uc = creep_input(robot, x, self.dt, grid, e_max,
                             lambda x1: self._certify(x[pos], x1, 0.0, grid, path, e_max))
        if uc is not None:
            u, u_seq[0], u_seq[1:] = uc, uc, robot.standstill(x)
            detail = f"{detail}; creep along the tunnel" if detail else "creep along the tunnel"
            for i in range(N):
                X[i + 1] = robot.f(X[i], u_seq[i], self.dt)
        # certified: the creep (the MPC certificate), or an input keeping the position
        certified = uc is not None or bool(np.array_equal(X[1, pos], x[pos]))
        if not certified:
            u = np.asarray(robot.standstill(x), dtype=float)
            u_seq[:] = u
            X[1:] = x
            certified = bool(np.array_equal(robot.f(x, u, self.dt)[pos], x[pos]))
        return MPCSolution(u=u, ds=np.zeros(N), u_seq=u_seq, x_pred=X, s_pred=np.zeros(N + 1),
                           e_pred=np.tile(r0, (N + 1, 1)) - X[:, pos], cost=float("nan"),
                           status=MPCStatus.FALLBACK, certified=certified,
                           fallback_reason=reason, iterations=iterations,
                           solve_time=clock_now() - t0, detail=detail)

    def _direction(self, x: np.ndarray, path: Any, s_max: float) -> np.ndarray:
        """Direction of the path ahead: towards r̂(min(1, s_max)), else along r̂'(0)."""
        p = x[self._pos]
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

    def orient(self, d: np.ndarray) -> None:
        r"""Turn the tunnel polygon so that a vertex points along ``d`` (= r̂(0) - p).

        Vertices at angles :math:`\phi + 2\pi j/M`, :math:`\phi = \operatorname{atan2}(d)`,
        facet normals half a facet further; ``d = 0`` gives the default orientation (normals at
        :math:`2\pi j/M`), so the polygon depends on this step alone, not on earlier ones.
        Then the trivial solution (stand still) is feasible whenever
        :math:`\|\hat r(0) - p\| \le e_{max}`.
        """
        if self.tunnel != "polygon":
            return
        phi = 0.0
        if d[0] != 0.0 or d[1] != 0.0:
            phi = math.atan2(d[1], d[0]) + math.pi / self.facets
        ang = self.structure.facet_angles + phi
        self._normals = np.column_stack([np.cos(ang), np.sin(ang)])

    def initial_guess(self, x: np.ndarray, path: Any, e_max: float, s_max: float
                      ) -> tuple[Trajectory, Trajectory | None]:
        """Guess of the real-time iteration and, when that may fail, a safe second one.

        Returns ``(guess, safe)``.  ``guess`` is the shifted previous solution rolled out from
        ``x`` (the trivial guess when there is none).  When it violates the tunnel or state
        bounds exactly, the QP linearised around it may be infeasible, so ``safe`` is the first
        exactly feasible blend ``trivial + alpha (shifted - trivial)``, alpha in
        ``GUESS_BLEND``, else the trivial guess (feasible by the start check, so its QP is
        feasible).  The shifted guess is still solved first: a slightly infeasible guess
        (e.g. after the path was re-planned) linearises far better than a blend that has
        slowed down; ``safe`` is solved only when that QP fails or its input is not certified.
        The polygon is the one of the last :meth:`orient`.
        """
        N, nu, pos = self.N, self.robot.nu, self._pos
        trivial = np.zeros((N, self._W))
        trivial[:, :nu] = self.robot.standstill(x)
        if self._guess is None:
            return self.rollout(x, trivial, s_max), None
        g = self._guess
        shifted = np.vstack([g[1:], g[-1:]])
        zero = np.zeros(nu)
        first = None
        for alpha in GUESS_BLEND:
            w, X, s = self.rollout(x, trivial + alpha * (shifted - trivial), s_max)
            E = np.asarray(path(s), dtype=float) - X[:, pos]
            feasible = self._evaluate(w, X, s, E, zero, e_max)[1] <= 0.0
            if first is None:
                first = (w, X, s)
                if feasible:
                    return first, None
            elif feasible:
                return first, (w, X, s)
        return first, self.rollout(x, trivial, s_max)

    def solve(self, x: Any, u_prev: Any, path: Any, e_max: float, *,
              s_max: float | None = None, stage_weight: float = 0.0,
              target: Any = None) -> MPCSolution:
        r"""One MPC step: real-time iteration(s) and the exact-model certificate.

        ``stage_weight`` :math:`c_a` adds :math:`c_a\sum_{i=1}^{N-1}\|e_i\|^2` to the
        terminal cost :math:`c_e\|e_N\|^2` for this step (Gauss-Newton, like the terminal
        term).  The controller sets it when the path ends at the goal inside the horizon:
        without it the cheapest plan (by the input-rate cost) passes through the goal at
        speed, stops up to :math:`e_{max}` beyond it and returns.  ``target`` (a point)
        measures these error costs from it instead of :math:`\hat r(s_i)` (not the tunnel
        constraints): the controller passes the goal itself, which differs from the path's
        end :math:`r^g` when the goal lies closer than :math:`\rho` to an obstacle; the
        tunnel still bounds every predicted position, so the robot reaches the goal when it
        lies in the tunnel and otherwise stops at the tunnel's edge nearest it (where the
        smaller clearance of the next steps moves :math:`r^g` closer).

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
        stage_weight : float
            Error weight of the stages 1..N-1 for this step (>= 0; 0: the paper's cost).
        target : array_like, shape (2,), optional
            Point the error costs are measured from (None: the path).

        Returns
        -------
        MPCSolution
            ``u`` is always certified; ``fallback_reason`` says when the fallback was used.

        Examples
        --------
        A unicycle at the origin following the straight line along x:

        >>> import numpy as np
        >>> from tunnelqp.mpc import TunnelMPC
        >>> from tunnelqp.path import PathPolynomial
        >>> from tunnelqp.robots import Unicycle
        >>> robot = Unicycle(radius=0.25)
        >>> s = np.linspace(0.0, 5.0, 11)
        >>> line = PathPolynomial.fit(s, np.column_stack([0.1 * s, 0 * s]), 3, [0.0, 0.0], N=5)
        >>> mpc = TunnelMPC(robot, N=5, dt=0.2)
        >>> sol = mpc.solve(np.zeros(3), None, line, e_max=0.2)
        >>> sol.status, sol.found, sol.certified
        (<MPCStatus.OPTIMAL: 'optimal'>, True, True)
        >>> bool(sol.u[0] > 0)  # drives forward along the path
        True
        """
        t0 = clock_now()
        x, u_prev, e_max, s_max = self._validate(x, u_prev, path, e_max, s_max)
        if not (type(stage_weight) is float and stage_weight == self._stage_weight):
            self._cw[:-1] = check_parameter("stage_weight", stage_weight, "TunnelMPC.solve",
                                            spec_name="arrival_weight")
            self._stage_weight = stage_weight  # a float checked once per value
        self._target = None if target is None else check_point(target, "TunnelMPC.solve target",
                                                               InvalidParameterError)
        robot, nu = self.robot, self.robot.nu
        pos = self._pos
        p = x[pos]
        r0 = np.asarray(path(0.0), dtype=float)
        if math.hypot(r0[0] - p[0], r0[1] - p[1]) > e_max:
            return self._fallback(x, path, s_max, FallbackReason.INFEASIBLE_START, 0, t0)
        self.orient(r0 - p)
        if self._s_grid[0] != s_max:
            n_grid = max(2, math.ceil(s_max * self.s_grid_density) + 1)
            self._s_grid = (s_max, np.linspace(0.0, s_max, n_grid))
        grid = np.asarray(path(self._s_grid[1]), dtype=float)

        (wbar, Xbar, sbar), safe = self.initial_guess(x, path, e_max, s_max)
        best = None  # (key, w, X, s, E, cost, status)
        reason: FallbackReason | None = None
        detail = ""
        it = 0
        limit = self.max_iterations
        if self._guess is None:
            limit = max(limit, self.cold_iterations)
        iter_time = 0.0
        while it < limit:
            t_it = clock_now()
            elapsed = t_it - t0
            if it > 0 and elapsed + iter_time > self.budget:
                break
            it += 1
            try:
                qp = self.build_qp(wbar, Xbar, sbar, u_prev, path, e_max, s_max,
                                   buffers=self._buffers)
                left = self.budget - (clock_now() - t0)
                if left <= 0:
                    raise _Failure(FallbackReason.BUDGET)
                res = self.backend.solve(qp, left)
                status = _SOLVED.get(res.status)
                if status is None:
                    raise _Failure(_FAILED[res.status], res.reason)
                w = np.asarray(res.w, dtype=float)
                if w.size != wbar.size or not np.all(np.isfinite(w)):
                    raise _Failure(FallbackReason.SOLVER_FAILED, "wrong-shaped solution")
                # a QP that finished is used even if it ended past the budget: the budget
                # bounds further iterations, and discarding a finished solution saves nothing
                w, X, s = self.rollout(x, w, s_max)
                # the certified step is the exact model's f, not the vectorised rollout
                x1 = robot.f(x, w[0, :nu], self.dt)
                X[1] = x1
                E = np.asarray(path(s), dtype=float) - X[:, pos]
                cost, viol = self._evaluate(w, X, s, E, u_prev, e_max)
                ok = self._certify(p, x1, s[1], grid, path, e_max)
            except _Failure as fail:
                # the first failure is the one reported (a later SQP iterate linearised
                # around an uncertified one may well be infeasible)
                if reason is None:
                    reason, detail = fail.reason, fail.detail
                if safe is None or fail.reason == FallbackReason.BUDGET:
                    break
                ok = False
            except Exception as err:  # a solver (or its output) must not crash the robot
                if reason is None:
                    reason = FallbackReason.SOLVER_EXCEPTION
                    detail = f"{type(err).__name__}: {err}"
                if safe is None:
                    break
                ok = False
            if not ok and safe is not None and best is None:
                # the QP around the infeasible shifted guess failed or gave an uncertified
                # input: one more QP around the feasible (blended or trivial) guess
                (wbar, Xbar, sbar), safe = safe, None
                limit += 1
                reason, detail = None, ""
                continue
            safe = None
            step = float(np.max(np.abs(w - wbar)))
            if ok:
                key = (max(viol, 1e-6), cost)
                if best is None or key < best[0]:
                    best = (key, w, X, s, E, cost, status)
            elif reason is None:
                reason = FallbackReason.CERTIFICATE
            iter_time = clock_now() - t_it
            wbar, Xbar, sbar = w, X, s
            if step < 1e-9:
                break
        if best is None:
            return self._fallback(x, path, s_max, reason or FallbackReason.CERTIFICATE, it, t0,
                                  detail, grid=grid, e_max=e_max)
        _, w, X, s, E, cost, status = best
        self._guess = w
        u_seq = w[:, :nu].copy()
        if math.hypot(X[1, pos][0] - p[0], X[1, pos][1] - p[1]) <= 1e-4 * self._dp_max:
            # standing still: turning towards the path is equally safe and not visible to the
            # Gauss-Newton model at v = 0
            ut = self._turn_input(x, path, s_max)
            x1 = robot.f(x, ut, self.dt)
            if np.array_equal(x1[pos], p) and self._certify(p, x1, s[1], grid, path, e_max):
                u_seq[0] = ut
                w[0, :nu] = ut
                w, X, s = self.rollout(x, w, s_max)
                X[1] = x1
                E = np.asarray(path(s), dtype=float) - X[:, pos]
                cost = self._evaluate(w, X, s, E, u_prev, e_max)[0]
                self._guess = w
        return MPCSolution(u=u_seq[0].copy(), ds=w[:, nu].copy(), u_seq=u_seq, x_pred=X,
                           s_pred=s, e_pred=E, cost=cost, status=status, certified=True,
                           fallback_reason=None, iterations=it,
                           solve_time=clock_now() - t0)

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
        self.orient(np.asarray(path(0.0), dtype=float) - x[self._pos])  # the polygon solve() uses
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
            E = np.asarray(path(np.clip(s[1:], 0, s_max)), dtype=float) - X[1:, self._pos]
            if self.tunnel == "polygon":
                c = (self.structure.cfac * e_max - E @ self._normals.T).ravel()
            else:
                c = e_max**2 - np.sum(E * E, axis=1)
            parts = [c, [s_max - s[-1]]]
            if self.structure.nb:
                xb = X[1:, self.structure.bidx]
                parts += [(xb - self.structure.xlo).ravel(), (self.structure.xhi - xb).ravel()]
            return np.concatenate([np.asarray(v, dtype=float).ravel() for v in parts])

        bounds = list(zip(self.structure.w_lo, self.structure.w_hi, strict=True))
        res = minimize(obj, w0, method="SLSQP", bounds=bounds,
                       constraints=[{"type": "ineq", "fun": cons}],
                       options={"maxiter": maxiter, "ftol": 1e-12})
        if res.status == 4:
            # "inequality constraints incompatible": SLSQP's linearisation fails at some
            # degenerate points (several polygon facets active at once); restart once from
            # a point moved slightly towards the middle of the input box
            st = self.structure
            mid = 0.5 * (np.maximum(st.w_lo, -1e3) + np.minimum(st.w_hi, 1e3))
            res = minimize(obj, w0 + 1e-3 * (mid - w0), method="SLSQP", bounds=bounds,
                           constraints=[{"type": "ineq", "fun": cons}],
                           options={"maxiter": maxiter, "ftol": 1e-12})
        wr = np.clip(res.x, self.structure.w_lo, self.structure.w_hi)
        feas = bool(np.min(cons(wr)) >= -1e-6)
        # status 8 ("positive directional derivative in line search") is SLSQP stalling at
        # machine precision at the optimum; accept it when the point is feasible
        return wr.reshape(N, W), float(obj(wr)), bool(res.status in (0, 8)) and feas

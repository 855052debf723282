r"""MPC with explicit obstacle constraints, as its users write it: CasADi + IPOPT.

The baseline the paper argues against (its section I): the obstacles enter the optimisation
problem as non-convex constraints, the problem is solved by a general NLP solver each step.

Problem (multiple shooting, horizon :math:`N`, the robot's own discrete model :math:`f` of
:mod:`tunnelqp.robots` written in CasADi symbols)

.. math::

    \min_{x_{0..N},\,u_{0..N-1}}\ & \sum_{k=1}^{N} q\,\|p_k - p^g\|^2
        + q_N\,\|p_N - p^g\|^2 + \sum_{k=0}^{N-1} \Delta u_k^T R\, \Delta u_k \\
    \text{s.t.}\ & x_0 = x, \quad x_{k+1} = f(x_k, u_k), \quad
        u_{min} \le u_k \le u_{max}, \quad x_{min} \le x_{k} \le x_{max}\ (k \ge 1), \\
    & \|p_k - c_j\|^2 \ge \bar r_j^2, \quad k = 1..N,\ j = 1..M,

with :math:`p_k = H x_k`, :math:`\Delta u_0 = u_0 - u_{prev}` (the input applied last),
:math:`\Delta u_k = u_k - u_{k-1}`.

Obstacles.  Each polygon passed to :meth:`ExplicitMPC.step` (already dilated by the robot
radius, at its current pose: a moving obstacle is held at its present pose over the whole
horizon, the usual choice when only poses are measured) is covered by discs
:math:`B(c_j, r_j)` with an over-approximation of at most ``excess`` (:func:`disc_cover`).
The constraint radius is :math:`\bar r_j = \sqrt{r_j^2 + (\ell/2)^2}`,
:math:`\ell` the longest step the input box allows: two constraint-satisfying
positions at most :math:`\ell` apart are joined by a segment that does not enter
:math:`B(c_j, r_j)`, so the straight step the robot travels (the Euler model moves along a
segment) stays out of the obstacle too, not just its end points.  Only discs that the
horizon can reach (within :math:`N \ell` of the robot) become constraints; unused constraint
slots hold a dummy disc of radius 0 far away, so one compiled solver serves all steps with up
to the same number of discs (slots grow in blocks of 16).

Solver.  IPOPT through ``casadi.nlpsol`` (exact Hessian, MUMPS): ``print_level 0``,
``max_iter`` 100, ``tol`` 1e-6, ``acceptable_tol`` 1e-4 (after 5 acceptable iterations),
no time limit.  Warm start: the previous solution shifted by one step (states and inputs,
last input repeated; the first state replaced by the measured one); the first step starts
from standing still.  When IPOPT does not report success (``Solve_Succeeded`` or
``Solved_To_Acceptable_Level``), the first input of the warm start is applied if the segment
it moves along is clear of the polygons, else the stand-still input; ``status`` says which.

Defaults (tuned on the paper's ``static`` and ``corridor`` scenes, see
docs/design/baselines.md): :math:`N = 20` (4 s at dt = 0.2, 6 m at 1.5 m/s),
:math:`q = 1`, :math:`q_N = 10`, :math:`R = 0.1\,I`, ``excess`` = 0.1 m.

CasADi is an optional dependency: ``pip install tunnelqp[baselines]``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np
import shapely

from tunnelqp.baselines.discs import DiscCoverCache
from tunnelqp.errors import InvalidParameterError, InvalidRobotError, TunnelQPError
from tunnelqp.geometry import as_point

__all__ = ["ExplicitMPC", "ExplicitMPCInfo", "ExplicitMPCStatus"]

#: IPOPT return statuses accepted as a solution.
_SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
#: Constraint slots are allocated in blocks of this many discs (one compiled solver per size).
_SLOT_BLOCK = 16
#: Distance [m] of the dummy discs that fill unused constraint slots.
_FAR = 1.0e3


class ExplicitMPCStatus(StrEnum):
    """What :meth:`ExplicitMPC.step` applied."""

    OK = "ok"  #: IPOPT's first input
    WARM_START = "warm_start"  #: IPOPT failed; the warm start's first input (its segment is clear)
    STANDSTILL = "standstill"  #: IPOPT failed and the warm start's step is not clear


@dataclass(frozen=True, eq=False)
class ExplicitMPCInfo:
    """One :meth:`ExplicitMPC.step`.

    Attributes
    ----------
    t : float
    u : ndarray, shape (nu,)
        Applied input.
    status : ExplicitMPCStatus
    reason : str
        Why a fallback was taken (IPOPT's return status), else "".
    solver_status : str
        IPOPT's return status.
    iterations : int
        IPOPT iterations.
    cost : float
        Objective value of the returned iterate.
    n_discs : int
        Obstacle discs used as constraints (within reach of the horizon).
    x_pred : ndarray, shape (N + 1, nx)
        Predicted states of the returned iterate.
    statuses : dict of str to str
    timings : dict of str to float
        Seconds: ``cover`` (disc covering), ``solve`` (IPOPT), ``total``.
    """

    t: float
    u: np.ndarray
    status: ExplicitMPCStatus
    reason: str
    solver_status: str
    iterations: int
    cost: float
    n_discs: int
    x_pred: np.ndarray
    statuses: dict[str, str] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)


def _casadi() -> Any:
    try:
        import casadi
    except ImportError:  # pragma: no cover - depends on the installation
        raise TunnelQPError(
            "the explicit-mpc baseline needs CasADi: pip install 'tunnelqp[baselines]'"
        ) from None
    return casadi


def _model(ca: Any, robot: Any, x: Any, u: Any, dt: float) -> Any:
    """The robot's explicit-Euler step :math:`f(x, u)` (tunnelqp.robots) in CasADi symbols."""
    model = robot.model
    if model == "unicycle":
        return ca.vertcat(x[0] + dt * u[0] * ca.cos(x[2]), x[1] + dt * u[0] * ca.sin(x[2]),
                          x[2] + dt * u[1])
    if model == "omnidirectional":
        return x + dt * u
    if model == "bicycle":
        return ca.vertcat(x[0] + dt * u[0] * ca.cos(x[2]), x[1] + dt * u[0] * ca.sin(x[2]),
                          x[2] + dt * u[0] * ca.tan(x[3]) / robot.wheelbase, x[3] + dt * u[1])
    raise InvalidRobotError(
        f"controller 'explicit-mpc' has no CasADi model of the {model!r} robot "
        f"({type(robot).__name__}); known: unicycle, omnidirectional, bicycle")


def _longest_step(robot: Any, dt: float) -> float:
    """Longest displacement in one period: ``dt`` times the largest speed the input box allows
    (``sqrt(2) vmax`` diagonally for the omnidirectional box, ``max |v|`` for wheeled robots)."""
    lim = np.maximum(np.abs(robot.u_min), np.abs(robot.u_max))
    speed = float(np.hypot(lim[0], lim[1])) if robot.model == "omnidirectional" else float(lim[0])
    return dt * speed


class ExplicitMPC:
    r"""Explicit-obstacle MPC (module docstring: problem, obstacles, solver, defaults).

    Parameters
    ----------
    robot : tunnelqp.robots.Robot
        Unicycle, omnidirectional or bicycle; its input and state bounds are the MPC's.
    dt : float
        Sampling time [s].
    N : int
        Horizon (steps).
    q, q_terminal : float
        Weights of the squared goal distance per stage and at the end.
    R : sequence of float, optional
        Diagonal of the input-rate weight; default 0.1 per input.
    excess : float
        Over-approximation bound of the disc covering [m].
    max_iter : int
        IPOPT iteration limit.
    """

    def __init__(self, robot: Any, *, dt: float = 0.2, N: int = 20, q: float = 1.0,
                 q_terminal: float = 10.0, R: Any = None, excess: float = 0.1,
                 max_iter: int = 100) -> None:
        self._ca = _casadi()
        self.robot = robot
        _model(self._ca, robot, self._ca.SX.sym("x", robot.nx), self._ca.SX.sym("u", robot.nu),
               1.0)  # fail early on an unknown model
        for name, v in (("dt", dt), ("q", q), ("q_terminal", q_terminal), ("excess", excess)):
            if not (isinstance(v, (int, float, np.floating)) and math.isfinite(v) and v >= 0):
                raise InvalidParameterError(f"explicit-mpc parameter {name}={v!r}: must be a "
                                            "finite number >= 0")
        if dt <= 0 or excess <= 0:
            raise InvalidParameterError("explicit-mpc parameters dt and excess must be > 0")
        if isinstance(N, bool) or not isinstance(N, (int, np.integer)) or N < 1:
            raise InvalidParameterError(f"explicit-mpc parameter N={N!r}: must be an integer >= 1")
        if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) \
                or max_iter < 1:
            raise InvalidParameterError(
                f"explicit-mpc parameter max_iter={max_iter!r}: must be an integer >= 1")
        Rd = np.full(robot.nu, 0.1) if R is None else np.asarray(R, dtype=float).reshape(-1)
        if Rd.shape != (robot.nu,) or not np.all(np.isfinite(Rd)) or np.any(Rd < 0):
            raise InvalidParameterError(
                f"explicit-mpc parameter R={R!r}: needs {robot.nu} finite entries >= 0")
        self.dt, self.N, self.q, self.q_terminal = float(dt), int(N), float(q), float(q_terminal)
        self.R = Rd
        self.excess = float(excess)
        self.max_iter = int(max_iter)
        self.step_length = _longest_step(robot, self.dt)
        self._cover = DiscCoverCache(self.excess)
        self._solvers: dict[int, Any] = {}
        nx = robot.nx
        self._lbw = np.r_[np.tile(-np.inf, nx), np.tile(robot.x_min, self.N),
                          np.tile(robot.u_min, self.N)]
        self._ubw = np.r_[np.tile(np.inf, nx), np.tile(robot.x_max, self.N),
                          np.tile(robot.u_max, self.N)]
        self._nxw = nx * (self.N + 1)
        self.reset()

    # ------------------------------------------------------------------ solver
    def _solver(self, slots: int) -> Any:
        """The compiled NLP for ``slots`` disc constraints per stage (built once per size)."""
        if slots in self._solvers:
            return self._solvers[slots]
        ca, robot, N = self._ca, self.robot, self.N
        nx, nu = robot.nx, robot.nu
        X = ca.SX.sym("X", nx, N + 1)
        U = ca.SX.sym("U", nu, N)
        P = ca.SX.sym("P", nx + 2 + nu + 3 * slots)
        x0, goal = P[:nx], P[nx:nx + 2]
        u_prev = P[nx + 2:nx + 2 + nu]
        discs = ca.reshape(P[nx + 2 + nu:], 3, slots)
        Rm = ca.diag(ca.DM(self.R))
        cost = 0
        g = [X[:, 0] - x0]
        for k in range(N):
            g.append(X[:, k + 1] - _model(ca, robot, X[:, k], U[:, k], self.dt))
            du = U[:, k] - (u_prev if k == 0 else U[:, k - 1])
            cost += ca.mtimes([du.T, Rm, du])
            e = X[:2, k + 1] - goal
            cost += self.q * ca.dot(e, e)
        eN = X[:2, N] - goal
        cost += self.q_terminal * ca.dot(eN, eN)
        for k in range(1, N + 1):
            d = ca.repmat(X[:2, k], 1, slots) - discs[:2, :]
            g.append((ca.sum1(d * d) - discs[2, :] ** 2).T)
        nlp = {"x": ca.vertcat(ca.vec(X), ca.vec(U)), "p": P, "f": cost, "g": ca.vertcat(*g)}
        opts = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
                "ipopt.max_iter": self.max_iter, "ipopt.tol": 1e-6,
                "ipopt.acceptable_tol": 1e-4, "ipopt.acceptable_iter": 5}
        solver = ca.nlpsol("explicit_mpc", "ipopt", nlp, opts)
        n_eq = nx * (N + 1)
        bounds = (np.r_[np.zeros(n_eq), np.zeros(N * slots)],
                  np.r_[np.zeros(n_eq), np.full(N * slots, np.inf)])
        self._solvers[slots] = (solver, bounds)
        return self._solvers[slots]

    def reset(self) -> None:
        """Forget the warm start and the last input."""
        self._w = None
        self._u_prev = np.zeros(self.robot.nu)

    # ------------------------------------------------------------------ obstacles
    def discs(self, obstacles: Any, p: np.ndarray) -> np.ndarray:
        r"""Constraint discs ``(m, 3)`` = (cx, cy, :math:`\bar r`) within reach of the horizon."""
        rows = []
        for g in obstacles:
            for part in shapely.get_parts(np.asarray([g], dtype=object)):
                if part.is_empty:
                    continue
                c = self._cover(part)
                if len(c):
                    rows.append(np.c_[c.centres, c.radii])
        if not rows:
            return np.empty((0, 3))
        d = np.vstack(rows)
        rbar = np.sqrt(d[:, 2] ** 2 + (0.5 * self.step_length) ** 2)
        reach = self.N * self.step_length
        near = np.hypot(d[:, 0] - p[0], d[:, 1] - p[1]) - rbar <= reach
        return np.c_[d[near, :2], rbar[near]]

    # ------------------------------------------------------------------ step
    def step(self, x: Any, obstacles: Any, goal: Any, t: float = 0.0
             ) -> tuple[np.ndarray, ExplicitMPCInfo]:
        """Solve the NLP at state ``x`` among ``obstacles`` (shapely polygons, dilated)."""
        tic = time.perf_counter()
        robot, N = self.robot, self.N
        nx, nu = robot.nx, robot.nu
        x = robot.check_state(x)
        goal = as_point(goal, "goal", InvalidParameterError)
        p = robot.h(x)
        timings: dict[str, float] = {}

        t0 = time.perf_counter()
        discs = self.discs(obstacles, p)
        timings["cover"] = time.perf_counter() - t0
        m = len(discs)
        slots = _SLOT_BLOCK * max(1, math.ceil(m / _SLOT_BLOCK))
        pad = np.tile([p[0] + _FAR, p[1], 0.0], (slots - m, 1))
        params = np.r_[x, goal, self._u_prev, np.vstack([discs, pad]).T.ravel(order="F")]

        # warm start: the previous solution shifted by one step
        if self._w is None:
            w0 = np.r_[np.tile(x, N + 1), np.zeros(nu * N)]
        else:
            Xp = self._w[:self._nxw].reshape(N + 1, nx)
            Up = self._w[self._nxw:].reshape(N, nu)
            Xs = np.vstack([Xp[1:], Xp[-1:]])
            Xs[0] = x
            Us = np.vstack([Up[1:], Up[-1:]])
            w0 = np.r_[Xs.ravel(), Us.ravel()]
        w0 = np.clip(w0, self._lbw, self._ubw)
        w0[:nx] = x

        t0 = time.perf_counter()
        solver, (lbg, ubg) = self._solver(slots)
        sol = solver(x0=w0, p=params, lbx=self._lbw, ubx=self._ubw, lbg=lbg, ubg=ubg)
        stats = solver.stats()
        timings["solve"] = time.perf_counter() - t0
        solver_status = str(stats.get("return_status", "unknown"))
        w = np.asarray(sol["x"], dtype=float).ravel()
        reason = ""
        if solver_status in _SUCCESS and np.all(np.isfinite(w)):
            status = ExplicitMPCStatus.OK
            u = w[self._nxw:self._nxw + nu]
            self._w = w
        else:
            reason = f"IPOPT: {solver_status}"
            u_ws = w0[self._nxw:self._nxw + nu]
            if self._w is not None and self._segment_clear(x, u_ws, obstacles):
                status, u = ExplicitMPCStatus.WARM_START, u_ws
                self._w = w0
            else:
                status, u = ExplicitMPCStatus.STANDSTILL, robot.standstill(x)
                self._w = None
        u = np.minimum(np.maximum(np.asarray(u, dtype=float), robot.u_min), robot.u_max)
        self._u_prev = u
        timings["total"] = time.perf_counter() - tic
        info = ExplicitMPCInfo(
            t=float(t), u=u, status=status, reason=reason, solver_status=solver_status,
            iterations=int(stats.get("iter_count", -1)), cost=float(sol["f"]), n_discs=m,
            x_pred=w[:self._nxw].reshape(N + 1, nx),
            statuses={"ipopt": solver_status, "explicit-mpc": str(status)}, timings=timings,
        )
        return u, info

    def _segment_clear(self, x: np.ndarray, u: np.ndarray, obstacles: Any) -> bool:
        """Whether the straight step from ``x`` under ``u`` stays clear of the polygons."""
        robot = self.robot
        u = np.minimum(np.maximum(u, robot.u_min), robot.u_max)
        p0, p1 = robot.h(x), robot.h(robot.f(x, u, self.dt))
        seg = shapely.LineString([p0, p1]) if np.any(p0 != p1) else shapely.Point(p0)
        polys = np.asarray(list(obstacles), dtype=object)
        return not (polys.size and bool(np.any(shapely.intersects(polys, seg))))

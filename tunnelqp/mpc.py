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
The terminal cost uses the Gauss-Newton Hessian :math:`2c_e G_N^T G_N`.  The QP is solved
around the shifted guess even when that violates the (linearised = exact at :math:`\bar w`)
tunnel constraints (typically by a few mm after the path was re-planned); only when that QP
fails or its first input is not certified is one more QP solved around a *safe* guess: the
first exactly feasible blend towards the trivial guess (stand still, :math:`\Delta s = 0`),
else the trivial guess itself, which is feasible whenever
:math:`\|\hat r(0) - p\| \le e_{max}` (the polygon is oriented for it, see Tunnel), so that QP
is never infeasible there.
(Before, the safe guess was used directly; its linearisation has slowed down and, at
:math:`v = 0`, cannot see turning, and the one-iteration objective at such steps was 40-80 %
worse than the converged one.  Measured on the ``static`` scene at the same states: per-step
gap of one iteration vs converged then mean 0.06 %, max 3.3 % (the cold first step), was mean
3.8 %, max 82 %.)
More SQP iterations follow while ``max_iterations`` and the time ``budget`` allow (at a cold
step, ``cold_iterations``); the best (exactly feasible, lowest exact objective) certified
iterate is returned.  With ``prox`` = 0.1 (was 1.0) iterated SQP converges in a median of 9
iterations instead of 21 and one iteration is closer to the converged solution: on ``static``
at the same states the per-step objective gap is mean 0.03 %, max 2.5 %; over the six paper
scenes from 24 starts the closed-loop J_d of one iteration is +1.4 % (mean), +0.7 % (median)
from the converged run's (was +2.4 % / +1.3 % with prox 1.0), and +0.2 % / +0.15 % with
``cold_iterations`` = 10 (was 3); scripts/bench_mpc.py.

Tunnel.  ``"polygon"``: the disc is replaced by its inscribed regular M-gon,
:math:`n_j^T e_i \le e_{max}\cos(\pi/M)` (conservative; a QP), turned each step so that one
vertex points along :math:`\hat r(0) - p`, the tracking error of the trivial solution: then
the trivial solution is feasible whenever :math:`\|\hat r(0) - p\| \le e_{max}`, the paper's
condition, instead of :math:`\le e_{max}\cos(\pi/M)` for a fixed polygon (which left a band
where the start was declared infeasible although the paper's argument holds).
``"socp"``: the exact cone
:math:`(e_{max}, e_i)\in\mathcal{K}_{SOC}` solved by Clarabel's native API.  Its solver is
persistent too: the conic rows have a fixed pattern (dependency structure stored in full,
presolve and zero-dropping off) and each step only the numbers are gathered by precomputed
fancy indices and passed to ``DefaultSolver.update(P=, q=, A=, b=)``; equilibration is that
of the first QP (the persistent and a freshly built solver agree to solver tolerance, test).
Whole step, unicycle, N = 5, interleaved A/B on the shared machine: 0.38-0.39 ms median /
0.61-0.68 ms p99, was 0.69-0.73 / 0.98-1.03 ms when a solver (and scipy.sparse matrices)
were built every step; the rest is Clarabel's ~9 interior-point iterations (no warm start).

Formulation: **condensed**, chosen by measurement.  The states are eliminated, so the QP has
only :math:`N(n_u + 1)` variables (15 for the unicycle with N = 5), a dense :math:`P` and a
block-lower-triangular tunnel block.  One numba kernel (``_condense``) builds the state
sensitivities :math:`S`, :math:`G`, :math:`P`, :math:`q` and all constraint rows into
preallocated buffers (no allocation, no scipy.sparse per step).  ``scripts/bench_mpc.py``
(formulation section) solves the condensed and the sparse form (states as variables,
equality rows; 30 variables) of the same 300 closed-loop linearisations; the solutions agree
to 2e-13, and the solver times (shared 2-core machine, noisy) were: DAQP condensed 0.032 ms
median / 0.076 ms p99, DAQP sparse 0.042 / 0.11 ms, OSQP sparse 0.33 / 3.6 ms, OSQP
condensed 0.63 / 2.4 ms.  Sparse helps OSQP (better conditioned), but the condensed form
with the dense active-set solver is fastest by an order of magnitude.

Backend: **DAQP** (dual active-set, ``daqp.Model`` kept across steps and updated in place)
by default, a design change from OSQP (DESIGN 7), by measurement.  The condensed QP is
ill-conditioned for ADMM (cs = 500, R = diag(250, 2.5)): OSQP needed a median of 170 and a
p99 of 520 iterations (0.9 ms / 2.6 ms per QP at eps 1e-5; 0.45 / 1.4 ms at eps 1e-4 with
10x larger constraint violations; diagonal variable scaling and rho tuning did not fix the
tail), while DAQP solves the same QPs exactly (objective within 1e-10 of Clarabel at tight
tolerances) in about 10 active-set iterations, 0.017 ms median / 0.04 ms p99.  Whole
``solve`` step on the unicycle, N = 5 (bench_mpc, 300 closed-loop steps, noisy): DAQP 0.2-0.33
ms median / 0.4-0.55 ms p99, OSQP persistent 0.8-1.2 ms / 1.2-2.3 ms (before this rewrite:
1.6-2.1 ms / 5-13 ms).  OSQP stays available (``solver="osqp"``): its persistent workspace
keeps a fixed sparsity pattern (dense blocks stored as full patterns) and only its numbers are
updated (``update(Px=, q=, Ax=, l=, u=)``, warm start, no polishing).  Both stall-prone
exits (OSQP max_iter, DAQP iteration limit or cycling) get a second chance with Clarabel.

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
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numba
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
#: DAQP settings of the persistent workspace (iteration cap; the default tolerances are tight).
_DAQP_DEFAULTS: dict[str, Any] = {"iter_limit": 1000}
#: DAQP's infinity: bounds beyond it are ignored.
_DAQP_INF = 1e30
#: OSQP settings of the persistent workspace (no polishing, warm start, moderate accuracy).
_OSQP_DEFAULTS: dict[str, Any] = {"verbose": False, "polishing": False, "warm_starting": True,
                                  "eps_abs": 1e-5, "eps_rel": 1e-5, "max_iter": 4000,
                                  "check_termination": 5}



# ---------------------------------------------------------------------- numba kernels
@numba.njit(cache=True)
def _condense(A, B, T, ebar, wbar, u_prev, P_R, Q_prev, q_s, prox, cw, tgt, etgt, ucols,
              dscols, normals, c_tun, bidx, xlo, xhi, Xb, Sx, G, Dst, P, q, Arows, lrows,
              urows):
    """Condensed QP data around the guess (module docstring), written into the given buffers.

    A (N, nx, nx), B (N, nx, nu): stage Jacobians; T (N, 2) = r'(s_i), ebar (N, 2) = e_i at the
    guess (i = 1..N); Xb (N, nb) bounded states at the guess.  Outputs: Sx (N, nx, N nu) state
    sensitivities, G (N, 2, nw), Dst (N, nb, nw), P (nw, nw) full symmetric, q (nw,), the
    tunnel and state rows Arows (N M + N nb, nw) with their bounds lrows, urows.
    """
    N, nx, nu = B.shape[0], B.shape[1], B.shape[2]
    nw = wbar.size
    M = normals.shape[0]
    nb = bidx.size
    nun = N * nu
    # state sensitivities: S_k = dX_{k+1}/dU, S_k = A_k S_{k-1} + [0 .. B_k .. 0]
    Sx[:] = 0.0
    for k in range(N):
        if k > 0:
            for i in range(nx):
                for c in range(k * nu):
                    acc = 0.0
                    for m in range(nx):
                        acc += A[k, i, m] * Sx[k - 1, m, c]
                    Sx[k, i, c] = acc
        for i in range(nx):
            for c in range(nu):
                Sx[k, i, k * nu + c] = B[k, i, c]
    # e_{k+1} ~ ebar_k + G_k (w - wbar): G_k = [-H S_k | r'(s_{k+1}) on ds_j, j <= k]
    G[:] = 0.0
    for k in range(N):
        for r in range(2):
            for c in range(nun):
                G[k, r, ucols[c]] = -Sx[k, r, c]
            for j in range(k + 1):
                G[k, r, dscols[j]] = T[k, r]
    # cost: P = P_R + 2 sum_k cw_k G_k' G_k + prox I,
    #       q = q_s + Q_prev u_prev + 2 sum_k cw_k G_k'(e_k - G_k wbar)   (cw_N = ce)
    for a in range(nw):
        for b in range(nw):
            P[a, b] = P_R[a, b]
        P[a, a] += prox
        acc = q_s[a] - prox * wbar[a]
        for c in range(u_prev.size):
            acc += Q_prev[a, c] * u_prev[c]
        q[a] = acc
    # with a target (tgt), the cost error of stage k is etgt_k - H dx_k: the G rows without
    # their path-coordinate columns
    Gc = np.empty((2, nw))
    for k in range(N):
        ck = cw[k]
        if ck == 0.0:
            continue
        for r in range(2):
            for c in range(nw):
                Gc[r, c] = G[k, r, c]
            if tgt:
                for j in range(N):
                    Gc[r, dscols[j]] = 0.0
        r0 = etgt[k, 0] if tgt else ebar[k, 0]
        r1 = etgt[k, 1] if tgt else ebar[k, 1]
        for c in range(nw):
            r0 -= Gc[0, c] * wbar[c]
            r1 -= Gc[1, c] * wbar[c]
        for a in range(nw):
            ga0 = Gc[0, a]
            ga1 = Gc[1, a]
            if ga0 == 0.0 and ga1 == 0.0:
                continue
            for b in range(nw):
                P[a, b] += 2.0 * ck * (ga0 * Gc[0, b] + ga1 * Gc[1, b])
            q[a] += 2.0 * ck * (ga0 * r0 + ga1 * r1)
    # tunnel rows n_j' (ebar_k + G_k (w - wbar)) <= c_tun
    for k in range(N):
        for j in range(M):
            row = k * M + j
            n0 = normals[j, 0]
            n1 = normals[j, 1]
            aw = 0.0
            for c in range(nw):
                v = n0 * G[k, 0, c] + n1 * G[k, 1, c]
                Arows[row, c] = v
                aw += v * wbar[c]
            lrows[row] = -np.inf
            urows[row] = c_tun - n0 * ebar[k, 0] - n1 * ebar[k, 1] + aw
    # bounded states: xlo <= Xb_k + Dst_k (w - wbar) <= xhi
    Dst[:] = 0.0
    for k in range(N):
        for b in range(nb):
            row = N * M + k * nb + b
            aw = 0.0
            for c in range(nun):
                v = Sx[k, bidx[b], c]
                Dst[k, b, ucols[c]] = v
                aw += v * wbar[ucols[c]]
            for c in range(nw):
                Arows[row, c] = Dst[k, b, c]
            off = aw - Xb[k, b]
            lrows[row] = xlo[b] + off
            urows[row] = xhi[b] + off


@numba.njit(cache=True)
def _evaluate(U, s, X, E, Ec, u_prev, R, csw, cw, normals, c_tun, disc, bidx, xlo, xhi):
    """Exact objective and largest constraint violation (stages 1..N) of a rolled-out sequence.

    cost = -sum_i csw_i s_i + sum_i cw_i |Ec_i|^2 + sum_i (u_i - u_{i-1})' R (u_i - u_{i-1})
    (i = 1..N; the paper: csw = (0, .., 0, cs), cw = (0, .., 0, ce), Ec = E);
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


@numba.njit(cache=True)
def _segment_certified(p0, p1, grid, r1, e_max, K):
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
    cs_stage : float
        Progress weight of the intermediate stages: the objective's progress term is
        :math:`-c_s s_N - \tfrac{c_{s,stage}}{N}\sum_{i=1}^{N} s_i` (0: the paper's).  With
        :math:`c_s s_N` alone, once :math:`s_N` reaches its bound (the end of the path) or the
        robot is at its speed limit, *when* the reference advances costs nothing, so a plan
        that stands now and moves from the next step on is as good as moving now, and the
        real-time iteration keeps choosing it (procrastination).  The stage sum rewards
        early progress; it is linear in the increments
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
    """

    def __init__(self, robot: Any, *, N: int = 5, dt: float = 0.2, cs: float = 500.0,
                 ce: float = 100.0, R: Any = (250.0, 2.5), cs_stage: float = 0.0,
                 tunnel: str = "polygon",
                 facets: int = 16, solver: str | QPCallable = "daqp", max_iterations: int = 1,
                 cold_iterations: int = 10, budget: float = 0.02, certificate_points: int = 17,
                 s_grid_density: int = 20, prox: float = 0.1,
                 osqp_settings: dict[str, Any] | None = None,
                 daqp_settings: dict[str, Any] | None = None) -> None:
        for attr in ("nx", "nu", "f", "jacobians", "u_min", "u_max", "x_min", "x_max",
                     "standstill", "stop_and_turn", "check_state"):
            if not hasattr(robot, attr):
                raise InvalidRobotError(f"TunnelMPC: robot {robot!r} has no attribute {attr!r}")

        def bad(name: str, value: Any, why: str) -> InvalidParameterError:
            return InvalidParameterError(f"TunnelMPC parameter {name}={value!r}: {why}")

        for name, v in (("N", N), ("facets", facets), ("max_iterations", max_iterations),
                        ("cold_iterations", cold_iterations),
                        ("certificate_points", certificate_points),
                        ("s_grid_density", s_grid_density)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise bad(name, v, "must be an integer >= 1")
        if facets < 3:
            raise bad("facets", facets, "must be >= 3")
        if certificate_points < 2:
            raise bad("certificate_points", certificate_points, "must be >= 2")
        for name, v, strict in (("dt", dt, True), ("budget", budget, True), ("cs", cs, False),
                                ("ce", ce, False), ("prox", prox, False),
                                ("cs_stage", cs_stage, False)):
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
            if solver == "daqp":
                try:
                    import daqp  # noqa: F401
                except ImportError:
                    raise bad("solver", solver, "the 'daqp' package is not installed "
                              "(pip install daqp), or choose solver='osqp'") from None
            elif solver != "osqp":
                import qpsolvers

                name = solver.removeprefix("qpsolvers:")
                if name not in qpsolvers.available_solvers:
                    raise bad("solver", solver, "not an installed qpsolvers backend "
                              f"(available: {', '.join(qpsolvers.available_solvers)})")

        self.robot = robot
        self.N = int(N)
        self.dt = float(dt)
        self.cs = float(cs)
        self.cs_stage = float(cs_stage)
        self.ce = float(ce)
        # error weights of stages 1..N: the paper's terminal cost ce |e_N|^2 (see solve's
        # ``stage_weight`` for the others)
        self._cw = np.zeros(self.N)
        self._cw[-1] = self.ce
        self._target: np.ndarray | None = None  # solve's target (None: the path)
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
        self._osqp_settings = {**_OSQP_DEFAULTS, **(osqp_settings or {})}
        self._daqp_settings = {**_DAQP_DEFAULTS, **(daqp_settings or {})}
        self._dp_max = float(robot.dp_max(self.dt)) if hasattr(robot, "dp_max") else 0.0
        self._setup_structure()
        # vectorised horizon methods of tunnelqp.robots.Robot; plain loops for duck-typed robots
        self._roll = getattr(robot, "rollout", None) or self._roll_loop
        self._jac = getattr(robot, "stage_jacobians", None) or self._jac_loop
        self._osqp = None
        self._daqp = None
        self._clarabel = None  # persistent Clarabel solver of the "socp" tunnel
        self._clarabel_settings = None
        self._guess: np.ndarray | None = None
        self._s_grid: tuple[float, np.ndarray] = (-1.0, np.zeros(0))  # certificate's s grid
        if self.solver == "osqp" and self.tunnel == "polygon":
            self._setup_osqp()
        if self.tunnel == "socp":
            self._setup_socp()

    # ------------------------------------------------------------------ structure
    def _setup_structure(self) -> None:
        N, nu = self.N, self.robot.nu
        W = nu + 1
        nw = N * W
        self._W, self._nw = W, nw
        self._u_cols = (np.arange(N)[:, None] * W + np.arange(nu)[None, :]).ravel()
        self._ds_cols = np.arange(N) * W + nu
        M = self.facets
        self._facet_angles = 2.0 * np.pi * np.arange(M) / M
        self._normals = np.column_stack([np.cos(self._facet_angles), np.sin(self._facet_angles)])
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
        self._Q_prev = -2.0 * (D.T * Rbar)[:, :nu]  # q_R = Q_prev @ u_prev
        self._q_s = np.zeros(nw)
        # progress weights of s_1..s_N (the paper: cs on s_N only); s_i = sum_{j<i} ds_j, so
        # ds_j carries the weights of all stages after it
        self._csw = np.full(N, self.cs_stage / N)
        self._csw[-1] += self.cs
        self._q_s[self._ds_cols] = -np.cumsum(self._csw[::-1])[::-1]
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
        # work buffers of the condensing kernel (no allocation per step)
        nx = self.robot.nx
        self._A_rows = self._A_dense[nw + 1:]  # view: tunnel and state rows
        self._P = np.zeros((nw, nw))
        self._q = np.zeros(nw)
        self._Sx = np.zeros((N, nx, N * nu))
        self._G = np.zeros((N, 2, nw))
        self._Dst = np.zeros((N, nb, nw))
        self._ebar = np.zeros((N, 2))
        self._bu = np.zeros(m)
        self._bl = np.zeros(m)
        self._w_lo2 = self._w_lo.reshape(N, W)
        self._w_hi2 = self._w_hi.reshape(N, W)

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
            # a fresh workspace: zero warm start is not enough, OSQP's adapted rho would
            # otherwise make a rerun differ from the first run
            self._setup_osqp()
        self._daqp = None  # a fresh workspace: cold active set
        self._clarabel = None  # Clarabel does not warm start; rebuilt for a clean rerun

    # ------------------------------------------------------------------ helpers
    def _rollout(self, x: np.ndarray, w: np.ndarray, s_max: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Clip w to its bounds (and s to s_max) and roll out the exact model.

        Returns (w_clipped (N, W), X (N+1, nx), s (N+1,)).
        """
        nu = self.robot.nu
        w = np.minimum(np.maximum(w.reshape(self._w_lo2.shape), self._w_lo2), self._w_hi2)
        s = np.zeros(self.N + 1)
        np.minimum(np.cumsum(w[:, nu]), s_max, out=s[1:])
        np.subtract(s[1:], s[:-1], out=w[:, nu])
        return w, self._roll(x, w[:, :nu], self.dt), s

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
        Ec = E if self._target is None else self._target - X[:, :2]
        cost, viol = _evaluate(w[:, :self.robot.nu], s, X, E, Ec, u_prev, self.R, self._csw,
                               self._cw,
                               self._normals, self._cfac * e_max, self.tunnel == "socp",
                               self._bidx, self._xlo, self._xhi)
        return float(cost), float(viol)

    def _exact_cost(self, w: np.ndarray, X: np.ndarray, s: np.ndarray, u_prev: np.ndarray,
                    path: Any) -> float:
        E = np.asarray(path(s), dtype=float) - X[:, :2]
        return self._evaluate(w, X, s, E, u_prev, 1.0)[0]

    def _certify(self, p: np.ndarray, x1: np.ndarray, s1: float, grid: np.ndarray,
                 path: Any, e_max: float) -> bool:
        """Exact-model certificate of the segment [p, h(x1)] (module docstring)."""
        if self._nb:
            xb = x1[self._bidx]
            if np.any(xb < self._xlo - _FEAS_TOL) or np.any(xb > self._xhi + _FEAS_TOL):
                return False
        r1 = np.asarray(path(s1), dtype=float)
        return bool(_segment_certified(p, x1[:2], grid, r1, e_max, self.certificate_points))

    # ------------------------------------------------------------------ QP
    def _build(self, x: np.ndarray, wbar: np.ndarray, Xbar: np.ndarray, sbar: np.ndarray,
               u_prev: np.ndarray, path: Any, e_max: float, s_max: float) -> None:
        """Linearise around (wbar, Xbar, sbar) and fill the QP buffers.

        Writes ``self._P``, ``self._q`` (cost), ``self._G``, ``self._ebar``, ``self._Dst``
        (linearised tunnel errors and bounded states) and the rows of ``self._A_dense`` with
        their bounds ``self._l``, ``self._u`` (polygon tunnel).
        """
        nu, nw = self.robot.nu, self._nw
        U = wbar[:, :nu]
        A, B = self._jac(Xbar, U, self.dt)
        s1 = sbar[1:]
        ebar = self._ebar
        np.subtract(np.asarray(path(s1), dtype=float), Xbar[1:, :2], out=ebar)
        T = np.asarray(path.derivative(s1), dtype=float)
        Xb = np.ascontiguousarray(Xbar[1:, self._bidx])
        # proximal (Levenberg-Marquardt) term (prox/2)|w - wbar|^2: same fixed points as plain SQP,
        # but a strongly convex QP (positive definite for the dual active-set solver) and damped
        # RTI steps
        tgt = self._target is not None
        etgt = (self._target - Xbar[1:, :2]) if tgt else ebar
        _condense(A, B, T, ebar, wbar.ravel(), u_prev, self._P_R, self._Q_prev, self._q_s,
                  self.prox, self._cw, tgt, np.ascontiguousarray(etgt), self._u_cols,
                  self._ds_cols, self._normals,
                  self._cfac * e_max, self._bidx, self._xlo, self._xhi, Xb, self._Sx, self._G,
                  self._Dst, self._P, self._q, self._A_rows, self._l[nw + 1:],
                  self._u[nw + 1:])
        self._u[nw] = s_max

    def _solve_daqp(self, time_left: float) -> tuple[np.ndarray, str]:
        nw = self._nw
        np.clip(self._u, -_DAQP_INF, _DAQP_INF, out=self._bu)
        np.clip(self._l, -_DAQP_INF, _DAQP_INF, out=self._bl)
        model = self._daqp
        if model is None:
            import daqp

            model = daqp.Model()
            model.setup(self._P, self._q, self._A_dense[nw:], self._bu, self._bl,
                        np.zeros(self._m, dtype=np.int32))
            model.settings = dict(self._daqp_settings)
            self._daqp = model
        else:
            model.update(H=self._P, f=self._q, A=self._A_dense[nw:], bupper=self._bu,
                         blower=self._bl)
        x, _fval, flag, _info = model.solve()
        if flag == 1:
            x = np.array(x, dtype=float)
            if np.all(np.isfinite(x)):
                return x, "optimal"
        if flag in (-1, -3, -5):  # infeasible / unbounded / non-convex: no second chance
            raise _Failure("solver_failed")
        # iteration limit, cycling, ...: second chance with interior-point Clarabel
        return self._solve_generic(backend="clarabel", time_left=time_left)

    def _solve_osqp(self, time_left: float) -> tuple[np.ndarray, str]:
        import osqp

        if self._osqp is None:
            self._setup_osqp()
        Px = self._P.T.ravel()[self._P_idx]
        Ax = self._A_dense.T.ravel()[self._A_idx]
        solver = self._osqp
        solver.update(Px=Px, q=self._q, Ax=Ax, l=self._l, u=self._u)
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
            return self._solve_generic(backend="clarabel", time_left=time_left)
        raise _Failure("solver_failed")

    def _solve_generic(self, backend: str | None = None,
                       time_left: float | None = None) -> tuple[np.ndarray, str]:
        P, q = self._P, self._q
        A, lo, hi = self._A_dense, self._l, self._u
        nw = self._nw
        if backend is None and callable(self.solver):
            w = self.solver(P.copy(), q.copy(), A.copy(), lo.copy(), hi.copy())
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
        name = backend or self.solver.removeprefix("qpsolvers:")
        Pm = P.copy()
        if name not in qpsolvers.dense_solvers:  # sparse-only backends want CSC matrices
            import scipy.sparse as sp

            Pm, Gm = sp.csc_matrix(Pm), sp.csc_matrix(Gm)
        prob = qpsolvers.Problem(Pm, q.copy(), Gm, hv, lb=self._w_lo, ub=self._w_hi)
        limits = ({"time_limit": max(time_left, 1e-6)}
                  if time_left is not None and name == "clarabel" else {})
        with warnings.catch_warnings():  # the status is checked here; no user-facing noise
            warnings.simplefilter("ignore", UserWarning)
            sol = qpsolvers.solve_problem(prob, solver=name, verbose=False, **limits)
        if not sol.found or sol.x is None or not np.all(np.isfinite(sol.x)):
            raise _Failure("solver_failed")
        return np.asarray(sol.x, dtype=float), "optimal"

    def _setup_socp(self) -> None:
        r"""Fixed conic structure of the ``"socp"`` tunnel (built once, see ``_solve_socp``).

        Rows of :math:`Aw + \sigma = b`, :math:`\sigma \in \mathcal{K}`: the nonnegative
        cone holds the finite input/increment bounds :math:`\pm w \le \pm w_{hi/lo}`, the
        row :math:`\sum_i \Delta s_i \le s_{max}` and the finite state bounds
        :math:`\pm D_k w \le \dots`; then one 3-dimensional second-order cone per stage,
        :math:`(e_{max},\ \bar e_k - G_k(w-\bar w)) \in \mathcal{K}_{SOC}`.  The sparsity
        pattern is the dependency structure (stage k depends on stages j <= k) stored in full,
        so it never changes; each step only the numbers are gathered (numpy fancy indexing
        into precomputed CSC orderings) and passed to the persistent solver.
        """
        N, nw, nb = self.N, self._nw, self._nb
        hi_box = np.flatnonzero(np.isfinite(self._w_hi))
        lo_box = np.flatnonzero(np.isfinite(self._w_lo))
        xhi_t, xlo_t = np.tile(self._xhi, N), np.tile(self._xlo, N)
        fu = np.flatnonzero(np.isfinite(xhi_t))
        fl = np.flatnonzero(np.isfinite(xlo_t))
        n_nonneg = hi_box.size + lo_box.size + 1 + fu.size + fl.size
        m = n_nonneg + 3 * N
        stage_of_col = np.repeat(np.arange(N), self._W)
        dep = self._low[:, stage_of_col]  # (N, nw)
        dep_u = dep.copy()
        dep_u[:, self._ds_cols] = False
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
        self._soc_row_s = r
        mask[r, self._ds_cols] = True
        A0[r, self._ds_cols] = 1.0
        r += 1
        self._soc_rows_xhi = r + np.arange(fu.size)
        mask[self._soc_rows_xhi] = dep_state[fu]
        r += fu.size
        self._soc_rows_xlo = r + np.arange(fl.size)
        mask[self._soc_rows_xlo] = dep_state[fl]
        r += fl.size
        cone0 = n_nonneg + 3 * np.arange(N)
        self._soc_rows_emax = cone0
        self._soc_rows_e = (cone0[:, None] + np.array([1, 2])[None, :]).ravel()  # (2N,)
        mask[self._soc_rows_e] = np.repeat(dep, 2, axis=0)
        self._soc_fu, self._soc_fl = fu, fl
        self._soc_xhi, self._soc_xlo = xhi_t[fu], xlo_t[fl]
        # CSC orderings (column-major) of the fixed patterns, as flat row-major indices
        cols, rows = np.nonzero(mask.T)
        self._soc_A_take = rows * nw + cols
        self._soc_A_indices = rows.astype(np.int64)
        self._soc_A_indptr = np.concatenate([[0], np.cumsum(mask.sum(axis=0))]).astype(np.int64)
        pcols, prows = np.nonzero(np.triu(np.ones((nw, nw), dtype=bool)).T)
        self._soc_P_take = prows * nw + pcols
        self._soc_P_indices = prows.astype(np.int64)
        self._soc_P_indptr = np.concatenate([[0], np.arange(1, nw + 1).cumsum()]).astype(np.int64)
        self._soc_A = A0
        self._soc_b = np.zeros(m)
        self._soc_b[:hi_box.size] = self._w_hi[hi_box]
        self._soc_b[hi_box.size:hi_box.size + lo_box.size] = -self._w_lo[lo_box]
        self._soc_m, self._soc_n_nonneg = m, n_nonneg

    def _solve_socp(self, Xbar: np.ndarray, wflat: np.ndarray, e_max: float, s_max: float,
                    time_left: float) -> tuple[np.ndarray, str]:
        """Exact-cone QP with a persistent Clarabel solver (fixed pattern, in-place updates)."""
        import clarabel

        nw = self._nw
        G, Dst, A, b = self._G, self._Dst, self._soc_A, self._soc_b
        if self._nb:
            Dm = Dst.reshape(-1, nw)
            off = (Dm @ wflat - Xbar[1:, self._bidx].ravel())
            A[self._soc_rows_xhi] = Dm[self._soc_fu]
            A[self._soc_rows_xlo] = -Dm[self._soc_fl]
            b[self._soc_rows_xhi] = self._soc_xhi + off[self._soc_fu]
            b[self._soc_rows_xlo] = -(self._soc_xlo + off[self._soc_fl])
        G2 = G.reshape(-1, nw)
        A[self._soc_rows_e] = -G2
        b[self._soc_row_s] = s_max
        b[self._soc_rows_emax] = e_max
        b[self._soc_rows_e] = self._ebar.ravel() - G2 @ wflat
        Ax = A.ravel()[self._soc_A_take]
        Px = self._P.ravel()[self._soc_P_take]
        settings = self._clarabel_settings
        solver = self._clarabel
        if solver is None or settings is None:
            import scipy.sparse as sp

            settings = clarabel.DefaultSettings()
            settings.verbose = False
            # in-place data updates need the problem exactly as given (no presolve, no dropped
            # structural zeros)
            settings.presolve_enable = False
            settings.input_sparse_dropzeros = False
            settings.time_limit = max(time_left, 1e-6)
            Pm = sp.csc_matrix((Px, self._soc_P_indices, self._soc_P_indptr), shape=(nw, nw))
            Am = sp.csc_matrix((Ax, self._soc_A_indices, self._soc_A_indptr),
                               shape=(self._soc_m, nw))
            cones = [clarabel.NonnegativeConeT(self._soc_n_nonneg)] + [
                clarabel.SecondOrderConeT(3)] * self.N
            solver = clarabel.DefaultSolver(Pm, self._q, Am, b, cones, settings)
            if solver.is_data_update_allowed():
                self._clarabel, self._clarabel_settings = solver, settings
        else:
            settings.time_limit = max(time_left, 1e-6)
            solver.update(P=Px, q=self._q, A=Ax, b=b, settings=settings)
        sol = solver.solve()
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
        # certificate of the fallback: the applied input keeps the position exactly (so the
        # robot stays where it is, collision-free by induction); else the plain stand-still
        certified = bool(np.array_equal(X[1, :2], x[:2]))
        if not certified:
            u = np.asarray(robot.standstill(x), dtype=float)
            u_seq[:] = u
            X[1:] = x
            certified = bool(np.array_equal(robot.f(x, u, self.dt)[:2], x[:2]))
        return MPCSolution(u=u, ds=np.zeros(N), u_seq=u_seq, x_pred=X, s_pred=np.zeros(N + 1),
                           e_pred=np.tile(r0, (N + 1, 1)) - X[:, :2], cost=float("nan"),
                           status="fallback", certified=certified, fallback_reason=reason,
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

    def _orient(self, d: np.ndarray) -> None:
        r"""Turn the tunnel polygon so that a vertex points along ``d`` (= r̂(0) - p).

        Vertices at angles :math:`\phi + 2\pi j/M`, :math:`\phi = \operatorname{atan2}(d)`,
        facet normals half a facet further; ``d = 0`` gives the default orientation (normals at
        :math:`2\pi j/M`), so the polygon depends on this step alone, not on earlier ones.
        """
        if self.tunnel != "polygon":
            return
        phi = 0.0
        if d[0] != 0.0 or d[1] != 0.0:
            phi = math.atan2(d[1], d[0]) + math.pi / self.facets
        ang = self._facet_angles + phi
        self._normals = np.column_stack([np.cos(ang), np.sin(ang)])

    def _initial_guess(self, x: np.ndarray, path: Any, e_max: float, s_max: float
                       ) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray],
                                  tuple[np.ndarray, np.ndarray, np.ndarray] | None]:
        """Guess of the real-time iteration and, when that may fail, a safe second one.

        Returns ``(guess, safe)``.  ``guess`` is the shifted previous solution rolled out from
        ``x`` (the trivial guess when there is none).  When it violates the tunnel or state
        bounds exactly, the QP linearised around it may be infeasible, so ``safe`` is the first
        exactly feasible blend ``trivial + alpha (shifted - trivial)``, alpha in
        ``_GUESS_BLEND``, else the trivial guess (feasible by the start check, so its QP is
        feasible).  The shifted guess is still solved first: a slightly infeasible guess
        (e.g. after the path was re-planned) linearises far better than a blend that has
        slowed down; ``safe`` is solved only when that QP fails or its input is not certified.
        """
        N, nu = self.N, self.robot.nu
        trivial = np.zeros((N, self._W))
        trivial[:, :nu] = self.robot.standstill(x)
        if self._guess is None:
            return self._rollout(x, trivial, s_max), None
        g = self._guess
        shifted = np.vstack([g[1:], g[-1:]])
        zero = np.zeros(nu)
        first = None
        for alpha in _GUESS_BLEND:
            w, X, s = self._rollout(x, trivial + alpha * (shifted - trivial), s_max)
            E = np.asarray(path(s), dtype=float) - X[:, :2]
            feasible = self._evaluate(w, X, s, E, zero, e_max)[1] <= 0.0
            if first is None:
                first = (w, X, s)
                if feasible:
                    return first, None
            elif feasible:
                return first, (w, X, s)
        return first, self._rollout(x, trivial, s_max)

    def _qp(self, Xbar: np.ndarray, wbar: np.ndarray, e_max: float, s_max: float,
            time_left: float) -> tuple[np.ndarray, str]:
        """Solve the QP in the buffers with the configured backend."""
        if self.tunnel == "socp":
            return self._solve_socp(Xbar, wbar.ravel(), e_max, s_max, time_left)
        if self.solver == "daqp":
            return self._solve_daqp(time_left)
        if self.solver == "osqp":
            return self._solve_osqp(time_left)
        return self._solve_generic()

    def solve(self, x: Any, u_prev: Any, path: Any, e_max: float, *,
              s_max: float | None = None, stage_weight: float = 0.0,
              target: Any = None) -> MPCSolution:
        r"""One MPC step: real-time iteration(s) and the exact-model certificate.

        ``stage_weight`` :math:`c_a` adds :math:`c_a\sum_{i=1}^{N-1}\|e_i\|^2` to the
        terminal cost :math:`c_e\|e_N\|^2` for this step (Gauss-Newton, like the terminal
        term).  The controller sets it when the path ends at the goal inside the horizon:
        then :math:`\hat r(s_i) = p_g` for the late stages, and without it the cheapest plan
        (by the input-rate cost) passes through the goal at speed, stops up to
        :math:`e_{max}` beyond it and returns.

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
        self._cw[:-1] = stage_weight
        self._target = None if target is None else np.asarray(target, dtype=float).reshape(2)
        robot, nu = self.robot, self.robot.nu
        p = x[:2]
        r0 = np.asarray(path(0.0), dtype=float)
        if math.hypot(r0[0] - p[0], r0[1] - p[1]) > e_max:
            return self._fallback(x, path, s_max, "infeasible_start", 0, t0)
        self._orient(r0 - p)
        if self._s_grid[0] != s_max:
            n_grid = max(2, math.ceil(s_max * self.s_grid_density) + 1)
            self._s_grid = (s_max, np.linspace(0.0, s_max, n_grid))
        grid = np.asarray(path(self._s_grid[1]), dtype=float)

        (wbar, Xbar, sbar), safe = self._initial_guess(x, path, e_max, s_max)
        best = None  # (key, w, X, s, E, cost, status)
        reason = None
        it = 0
        limit = self.max_iterations
        if self._guess is None:
            limit = max(limit, self.cold_iterations)
        iter_time = 0.0
        while it < limit:
            t_it = time.perf_counter()
            elapsed = t_it - t0
            if it > 0 and elapsed + iter_time > self.budget:
                break
            it += 1
            try:
                self._build(x, wbar, Xbar, sbar, u_prev, path, e_max, s_max)
                left = self.budget - (time.perf_counter() - t0)
                if left <= 0:
                    raise _Failure("budget")
                w, status = self._qp(Xbar, wbar, e_max, s_max, left)
                w = np.asarray(w, dtype=float)
                if w.size != wbar.size or not np.all(np.isfinite(w)):
                    raise _Failure("solver_failed")
                # a QP that finished is used even if it ended past the budget: the budget
                # bounds further iterations, and discarding a finished solution saves nothing
                w, X, s = self._rollout(x, w, s_max)
                # the certified step is the exact model's f, not the vectorised rollout
                x1 = robot.f(x, w[0, :nu], self.dt)
                X[1] = x1
                E = np.asarray(path(s), dtype=float) - X[:, :2]
                cost, viol = self._evaluate(w, X, s, E, u_prev, e_max)
                ok = self._certify(p, x1, s[1], grid, path, e_max)
            except _Failure as fail:
                # the first failure is the one reported (a later SQP iterate linearised
                # around an uncertified one may well be infeasible)
                reason = reason or fail.reason
                if safe is None or fail.reason == "budget":
                    break
                ok = False
            except Exception:  # a solver (or its output) must not crash the robot
                reason = reason or "solver_exception"
                if safe is None:
                    break
                ok = False
            if not ok and safe is not None and best is None:
                # the QP around the infeasible shifted guess failed or gave an uncertified
                # input: one more QP around the feasible (blended or trivial) guess
                (wbar, Xbar, sbar), safe = safe, None
                limit += 1
                reason = None
                continue
            safe = None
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
        self._guess = w
        u_seq = w[:, :nu].copy()
        if math.hypot(X[1, 0] - p[0], X[1, 1] - p[1]) <= 1e-4 * self._dp_max:
            # standing still: turning towards the path is equally safe and not visible to the
            # Gauss-Newton model at v = 0
            ut = self._turn_input(x, path, s_max)
            x1 = robot.f(x, ut, self.dt)
            if np.array_equal(x1[:2], p) and self._certify(p, x1, s[1], grid, path, e_max):
                u_seq[0] = ut
                w[0, :nu] = ut
                w, X, s = self._rollout(x, w, s_max)
                X[1] = x1
                E = np.asarray(path(s), dtype=float) - X[:, :2]
                cost = self._evaluate(w, X, s, E, u_prev, e_max)[0]
                self._guess = w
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
        self._orient(np.asarray(path(0.0), dtype=float) - x[:2])  # the polygon solve() uses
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
        if res.status == 4:
            # "inequality constraints incompatible": SLSQP's linearisation fails at some
            # degenerate points (several polygon facets active at once); restart once from
            # a point moved slightly towards the middle of the input box
            mid = 0.5 * (np.maximum(self._w_lo, -1e3) + np.minimum(self._w_hi, 1e3))
            res = minimize(obj, w0 + 1e-3 * (mid - w0), method="SLSQP", bounds=bounds,
                           constraints=[{"type": "ineq", "fun": cons}],
                           options={"maxiter": maxiter, "ftol": 1e-12})
        wr = np.clip(res.x, self._w_lo, self._w_hi)
        feas = bool(np.min(cons(wr)) >= -1e-6)
        # status 8 ("positive directional derivative in line search") is SLSQP stalling at
        # machine precision at the optimum; accept it when the point is feasible
        return wr.reshape(N, W), float(obj(wr)), bool(res.status in (0, 8)) and feas

from __future__ import annotations

import math

import numpy as np
import pytest

from tunnelqp.errors import InvalidParameterError, InvalidRobotError
from tunnelqp.mpc import TunnelMPC
from tunnelqp.path import PathPolynomial
from tunnelqp.robots import Bicycle, Omnidirectional, Robot, Unicycle

DT = 0.2
N = 5
ROBOTS = [Unicycle(0.25), Omnidirectional(0.2), Bicycle(0.3)]
IDS = ["unicycle", "omni", "bicycle"]
S_FIT = np.linspace(0.0, N, 51)


def fit(points: np.ndarray, r0: np.ndarray) -> PathPolynomial:
    return PathPolynomial.fit(S_FIT, points, 10, r0, N=N)


def random_path(rng: np.random.Generator, r0: np.ndarray, dp: float) -> PathPolynomial:
    """A smooth random curve from r0 with speed <= dp per unit s (random heading and bending)."""
    heading = rng.uniform(-np.pi, np.pi)
    curv = rng.uniform(-0.6, 0.6)
    speed = dp * rng.uniform(0.2, 1.0)
    ang = heading + curv * S_FIT
    steps = speed * np.column_stack([np.cos(ang), np.sin(ang)]) * (S_FIT[1] - S_FIT[0])
    pts = r0 + np.vstack([[0.0, 0.0], np.cumsum(steps[:-1], axis=0)])
    return fit(pts, r0)


def random_state(robot: Robot, rng: np.random.Generator, p: np.ndarray) -> np.ndarray:
    x = robot.initial_state(p, rng.uniform(-np.pi, np.pi))
    if isinstance(robot, Bicycle):
        x[3] = rng.uniform(-robot.max_steering, robot.max_steering)
    return x


def segment_in_tunnel(path: PathPolynomial, p: np.ndarray, p1: np.ndarray, e_max: float,
                      s_max: float = N) -> bool:
    """Independent dense check: every point of [p, p1] is within e_max of some r(s)."""
    q = p + np.linspace(0, 1, 101)[:, None] * (p1 - p)
    r = path(np.linspace(0.0, s_max, 2001))
    d = np.sqrt(np.min(np.sum((q[:, None] - r[None]) ** 2, axis=2), axis=1))
    return bool(np.all(d <= e_max + 1e-9))


def check_returned(robot: Robot, x: np.ndarray, sol, path, e_max: float,
                   what: str = "") -> None:
    """The returned input's guarantee; ``what`` (the seed and trial) goes into every message."""
    assert sol.certified, what
    u = sol.u
    assert np.all(u >= robot.u_min - 1e-9) and np.all(u <= robot.u_max + 1e-9), (what, u)
    x1 = robot.f(x, u, DT)
    assert robot.state_in_bounds(x1, tol=1e-6), (what, x1)
    p, p1 = x[:2], x1[:2]
    if sol.fallback_reason is not None and np.array_equal(p1, p):
        pass  # stand still (and turn)
    else:
        # the MPC's input, or the fallback's creep along the tunnel (tunnelqp.mpc.creep),
        # which is never run when the budget is spent or the tunnel does not contain p
        assert sol.fallback_reason not in ("budget", "infeasible_start"), what
        assert segment_in_tunnel(path, p, p1, e_max), what
    assert sol.x_pred.shape == (N + 1, robot.nx) and sol.s_pred[0] == 0.0, what
    assert np.all(np.diff(sol.s_pred) >= -1e-12) and sol.s_pred[-1] <= N + 1e-9, what


@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
def test_trivial_solution_feasible_and_qp_never_infeasible(robot: Robot) -> None:
    rng = np.random.default_rng(10)
    mpc = TunnelMPC(robot, N=N, dt=DT, budget=1.0)
    for k in range(80):
        p = rng.uniform(-3, 3, 2)
        e_max = rng.uniform(0.05, 0.5)
        off = rng.normal(size=2)
        # the paper's condition |r0 - p| <= e_max, up to the boundary (the polygon is turned
        # so that a vertex points at r0 - p)
        scale = (1 - 1e-12) if k % 4 == 0 else rng.uniform(0, 1)
        r0 = p + off / np.linalg.norm(off) * e_max * scale
        path = random_path(rng, r0, robot.dp_max(DT))
        x = random_state(robot, rng, p)
        mpc.reset()
        mpc.orient(np.asarray(path(0.0)) - p)
        (w, X, s), safe = mpc.initial_guess(x, path, e_max, float(N))
        # no previous solution: the trivial guess is the only one
        assert safe is None, f"seed=10 k={k}"
        # the trivial guess: stand still, ds = 0, and it satisfies every QP row
        assert np.all(w[:, -1] == 0.0), f"seed=10 k={k}"
        np.testing.assert_array_equal(X, np.tile(x, (N + 1, 1)), err_msg=f"seed=10 k={k}")
        qp = mpc.build_qp(w, X, s, robot.standstill(x), path, e_max, float(N))
        assert qp.residual(w) <= 1e-9, f"seed=10 k={k}"
        sol = mpc.solve(x, None, path, e_max)
        assert sol.fallback_reason not in ("infeasible_start", "solver_failed"), f"seed=10 k={k}"
        check_returned(robot, x, sol, path, e_max, f"seed=10 k={k}")


@pytest.mark.slow
@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
@pytest.mark.parametrize("solver", ["daqp", "osqp"])
def test_random_cases_first_input_certified(robot: Robot, solver: str) -> None:
    """Seeded random states, paths, e_max and previous inputs; also warm-started sequences."""
    rng = np.random.default_rng(20)
    mpc = TunnelMPC(robot, N=N, dt=DT, budget=1.0, solver=solver)
    found = 0
    n = 350
    for k in range(n):
        p = rng.uniform(-3, 3, 2)
        e_max = rng.uniform(0.03, 0.5)
        r0 = p + rng.normal(size=2) * e_max * rng.uniform(0, 0.7)  # sometimes infeasible start
        path = random_path(rng, r0, robot.dp_max(DT))
        x = random_state(robot, rng, p)
        u_prev = rng.uniform(robot.u_min, robot.u_max) if k % 2 else None
        if k % 3:
            mpc.reset()
        sol = mpc.solve(x, u_prev, path, e_max)
        check_returned(robot, x, sol, path, e_max, f"seed=20 k={k}")
        if np.linalg.norm(r0 - p) > e_max:
            assert sol.fallback_reason == "infeasible_start", f"seed=20 k={k}"
        found += sol.found
    assert found > 0.5 * n  # the MPC is useful, not always the fallback


@pytest.mark.slow
@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
@pytest.mark.parametrize("mode", ["raise", "none", "nan", "garbage", "budget", "maxiter",
                                  "daqp_iter"])
def test_forced_failures_give_certified_fallback(robot: Robot, mode: str) -> None:
    rng = np.random.default_rng(30)

    def raising(*args):
        raise RuntimeError("injected")

    def garbage(P, q, A, l, u):
        return rng.uniform(-10, 10, q.size)  # a "solution" that ignores the constraints

    kwargs = {"raise": {"solver": raising}, "none": {"solver": lambda *a: None},
              "nan": {"solver": lambda P, q, A, l, u: np.full(q.size, np.nan)},
              "garbage": {"solver": garbage}, "budget": {"budget": 1e-7},
              "maxiter": {"solver": "osqp",
                          "osqp_settings": {"max_iter": 1, "check_termination": 1}},
              "daqp_iter": {"daqp_settings": {"iter_limit": 1}}}[mode]
    # a generous budget except where the budget is the failure under test: the first call
    # in a process loads the numba kernels, which must not turn into a "budget" fallback
    mpc = TunnelMPC(robot, N=N, dt=DT, **({"budget": 1.0} | kwargs))
    for trial in range(60):
        p = rng.uniform(-3, 3, 2)
        e_max = rng.uniform(0.05, 0.4)
        path = random_path(rng, p + rng.normal(size=2) * 0.2 * e_max, robot.dp_max(DT))
        x = random_state(robot, rng, p)
        sol = mpc.solve(x, None, path, e_max)
        check_returned(robot, x, sol, path, e_max, f"seed=30 trial={trial}")
        if mode in ("raise", "none", "nan", "budget"):
            assert not sol.found and sol.certified, f"seed=30 trial={trial}"
            expected = {"raise": "solver_exception", "none": "solver_failed",
                        "nan": "solver_failed", "budget": "budget"}[mode]
            assert sol.fallback_reason in (expected, "infeasible_start"), f"seed=30 trial={trial}"


@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
def test_horizon_methods_match_f_and_jacobians(robot: Robot) -> None:
    """The MPC's vectorised rollout / stage Jacobians are f and jacobians, bit for bit."""
    rng = np.random.default_rng(50)
    for trial in range(200):
        x = random_state(robot, rng, rng.uniform(-3, 3, 2))
        U = rng.uniform(robot.u_min, robot.u_max, (N, robot.nu))
        X = robot.rollout(x, U, DT)
        assert X.shape == (N + 1, robot.nx), f"seed=50 trial={trial}"
        np.testing.assert_array_equal(X, Robot.rollout(robot, x, U, DT),
                                      err_msg=f"seed=50 trial={trial}")
        A, B = robot.stage_jacobians(X, U, DT)
        A0, B0 = Robot.stage_jacobians(robot, X, U, DT)
        np.testing.assert_array_equal(A, A0, err_msg=f"seed=50 trial={trial}")
        np.testing.assert_array_equal(B, B0, err_msg=f"seed=50 trial={trial}")


def test_condensed_qp_matches_finite_differences() -> None:
    """The condensed QP's tunnel rows are n_j' times the exact error Jacobian (FD check)."""
    rng = np.random.default_rng(60)
    for robot in ROBOTS:
        mpc = TunnelMPC(robot, N=N, dt=DT)
        for trial in range(5):
            p = rng.uniform(-2, 2, 2)
            path = random_path(rng, p, robot.dp_max(DT))
            x = random_state(robot, rng, p)
            wbar = np.column_stack([rng.uniform(robot.u_min, robot.u_max, (N, robot.nu)),
                                    rng.uniform(0.05, 0.3, N)])
            w, X, s = mpc.rollout(x, wbar, float(N))
            qp = mpc.build_qp(w, X, s, robot.standstill(x), path, 0.3, float(N))

            def err(wf: np.ndarray, mpc=mpc, x=x, path=path) -> np.ndarray:
                _, Xf, sf = mpc.rollout(x, wf.reshape(N, -1).copy(), float(N))
                return (path(sf[1:]) - Xf[1:, :2]).ravel()

            h = 1e-6
            J = np.column_stack([(err(w.ravel() + h * e) - err(w.ravel() - h * e)) / (2 * h)
                                 for e in np.eye(w.size)])
            np.testing.assert_allclose(qp.G.reshape(2 * N, -1), J, atol=1e-6,
                                       err_msg=f"seed=60 trial={trial}")
            rows = qp.A[qp.structure.rows_tunnel]
            np.testing.assert_allclose(rows, np.einsum("mj,kjc->kmc", qp.normals,
                                                       J.reshape(N, 2, -1)).reshape(
                                                           N * mpc.facets, -1), atol=1e-6,
                                       err_msg=f"seed=60 trial={trial}")


@pytest.mark.parametrize("solver", ["daqp", "osqp"])
def test_reset_makes_solves_repeatable(solver: str) -> None:
    """After reset() a closed-loop sequence of solves repeats exactly (no stale solver state)."""
    robot = ROBOTS[0]
    mpc = TunnelMPC(robot, N=N, dt=DT, budget=1.0, solver=solver)

    def run() -> np.ndarray:
        x = robot.initial_state([0.0, 0.0], 0.3)
        u, out = None, []
        for _ in range(25):
            path = anchored_line(x[:2], np.array([1.0, 0.5]), robot.dp_max(DT))
            sol = mpc.solve(x, u, path, 0.2)
            u = sol.u
            x = robot.f(x, u, DT)
            out.append(u)
        return np.array(out)

    first = run()
    mpc.reset()
    np.testing.assert_array_equal(run(), first)


def anchored_line(p: np.ndarray, direction: np.ndarray, dp: float) -> PathPolynomial:
    """Straight path through the origin along `direction`, starting at the projection of p,
    blended so that r(0) = p exactly."""
    d = direction / np.linalg.norm(direction)
    s0 = float(p @ d)
    pts = (s0 + dp * S_FIT)[:, None] * d + (p - s0 * d) * np.exp(-2 * S_FIT)[:, None]
    return fit(pts, p)


@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
def test_straight_path_ahead_accelerates_to_vmax(robot: Robot) -> None:
    mpc = TunnelMPC(robot, N=N, dt=DT, budget=1.0)
    x = robot.initial_state([0.0, 0.0], 0.0)
    u = None
    for _ in range(20):
        path = anchored_line(x[:2], np.array([1.0, 0.0]), robot.dp_max(DT))
        sol = mpc.solve(x, u, path, 0.2)
        check_returned(robot, x, sol, path, 0.2)
        u = sol.u
        x = robot.f(x, u, DT)
    assert sol.found
    vmax = robot.u_max[0]
    assert u[0] == pytest.approx(vmax, abs=1e-2)
    assert abs(x[1]) < 0.05


@pytest.mark.parametrize("robot", [ROBOTS[0], ROBOTS[2]], ids=["unicycle", "bicycle"])
def test_path_behind_turns_and_stays_in_tunnel(robot: Robot) -> None:
    mpc = TunnelMPC(robot, N=N, dt=DT, budget=1.0)
    x = robot.initial_state([0.0, 0.0], 0.0)  # facing +x, path goes to -x
    e_max = 0.2
    u = None
    for _ in range(40):
        path = anchored_line(x[:2], np.array([-1.0, 0.0]), robot.dp_max(DT))
        sol = mpc.solve(x, u, path, e_max)
        check_returned(robot, x, sol, path, e_max)
        u = sol.u
        x = robot.f(x, u, DT)
        assert abs(x[1]) <= e_max + 1e-9  # never drives off the tunnel around the line
    if isinstance(robot, Unicycle):
        assert math.cos(x[2]) < -0.9  # turned around
        assert x[0] < -1.0  # and drives along the path


@pytest.mark.parametrize("robot", ROBOTS[:2], ids=IDS[:2])
def test_converges_to_goal_at_path_end(robot: Robot) -> None:
    goal = np.array([2.0, 1.0])
    mpc = TunnelMPC(robot, N=N, dt=DT, budget=1.0)
    x = robot.initial_state([0.0, 0.0], math.atan2(1.0, 2.0))
    u = None
    dp = robot.dp_max(DT)
    for _ in range(80):
        p = x[:2]
        d = goal - p
        L = float(np.linalg.norm(d))
        # path towards the goal, then resting there (smooth saturation keeps the fit accurate)
        t = np.minimum(1.0, dp * S_FIT / max(L, 1e-12))
        pts = p + (3 * t**2 - 2 * t**3)[:, None] * d if L > 1e-9 else np.tile(p, (S_FIT.size, 1))
        path = fit(pts, p)
        sol = mpc.solve(x, u, path, 0.2)
        check_returned(robot, x, sol, path, 0.2)
        u = sol.u
        x = robot.f(x, u, DT)
    assert np.linalg.norm(x[:2] - goal) < 0.05


@pytest.mark.slow
@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
@pytest.mark.parametrize("tunnel", ["polygon", "socp"])
def test_iterated_rti_matches_nlp_reference(robot: Robot, tunnel: str) -> None:
    rng = np.random.default_rng(40)
    mpc = TunnelMPC(robot, N=N, dt=DT, tunnel=tunnel, max_iterations=300, budget=10.0)
    checked = 0
    for trial in range(3):
        p = rng.uniform(-2, 2, 2)
        e_max = rng.uniform(0.1, 0.4)
        path = random_path(rng, p, robot.dp_max(DT))
        d0 = path(1.0) - p
        x = robot.initial_state(p, math.atan2(d0[1], d0[0]) + rng.uniform(-0.5, 0.5))
        mpc.reset()
        sol = mpc.solve(x, None, path, e_max)
        assert sol.found, f"seed=40 trial={trial}"
        w_rti = np.column_stack([sol.u_seq, sol.ds])
        _w1, c1, ok1 = mpc.reference_solution(x, None, path, e_max)
        _w2, c2, ok2 = mpc.reference_solution(x, None, path, e_max, w0=w_rti)
        refs = [c for c, ok in ((c1, ok1), (c2, ok2)) if ok]
        assert refs, "reference NLP failed"
        ref = min(refs)
        assert sol.cost <= ref + 1e-3 * abs(ref), f"seed=40 trial={trial}"
        checked += 1
    assert checked == 3


def test_bad_input() -> None:
    robot = Unicycle(0.25)
    path = anchored_line(np.zeros(2), np.array([1.0, 0.0]), 0.3)
    mpc = TunnelMPC(robot)
    with pytest.raises(InvalidRobotError, match="state must have shape"):
        mpc.solve(np.zeros(2), None, path, 0.2)
    with pytest.raises(InvalidRobotError, match="not finite"):
        mpc.solve(np.array([0.0, np.nan, 0.0]), None, path, 0.2)
    with pytest.raises(InvalidRobotError, match="input must have shape"):
        mpc.solve(np.zeros(3), np.zeros(3), path, 0.2)
    for e in (0.0, -1.0, float("inf"), "x"):
        with pytest.raises(InvalidParameterError, match="e_max"):
            mpc.solve(np.zeros(3), None, path, e)
    with pytest.raises(InvalidParameterError, match="path"):
        mpc.solve(np.zeros(3), None, object(), 0.2)
    with pytest.raises(InvalidRobotError, match="state bounds"):
        TunnelMPC(Bicycle(0.3)).solve(np.array([0, 0, 0, 1.0]), None, path, 0.2)
    for kw, match in [({"N": 0}, "N"), ({"facets": 2}, "facets"), ({"dt": -1.0}, "dt"),
                      ({"R": (1.0,)}, "R"), ({"tunnel": "cone"}, "tunnel"),
                      ({"solver": "nosuchsolver"}, "solver"), ({"budget": 0.0}, "budget")]:
        with pytest.raises(InvalidParameterError, match=match):
            TunnelMPC(robot, **kw)


def test_certificate_rejects_nan() -> None:
    """A NaN anywhere (end point, path grid) fails the segment certificate."""
    from tunnelqp.mpc.certificate import segment_certified

    grid = np.array([[0.0, 0.0], [0.1, 0.0], [0.2, 0.0]])
    p0, p1, r1 = np.zeros(2), np.array([0.1, 0.0]), np.array([0.1, 0.0])
    assert segment_certified(p0, p1, grid, r1, 0.2, 9)
    assert not segment_certified(p0, np.array([np.nan, 0.0]), grid, r1, 0.2, 9)
    bad_grid = np.full_like(grid, np.nan)
    assert not segment_certified(p0, p1, bad_grid, np.full(2, np.nan), 0.2, 9)


@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
def test_persistent_socp_solver_matches_fresh_solver(robot: Robot) -> None:
    """The persistent Clarabel solver (fixed pattern, in-place updates) gives the same QP
    solutions as a solver built from scratch for the same data, along a closed loop whose
    linearisations (and state-bound rows of the bicycle) change every step."""
    rng = np.random.default_rng(7)
    persistent = TunnelMPC(robot, N=N, dt=DT, tunnel="socp", budget=1.0)
    fresh = TunnelMPC(robot, N=N, dt=DT, tunnel="socp", budget=1.0)
    x = random_state(robot, rng, np.zeros(2))
    u = None
    used = 0
    for k in range(25):
        if k % 5 == 0:
            path = random_path(rng, x[:2], robot.dp_max(DT))
        else:
            path = fit(path(S_FIT) + (x[:2] - path(0.0)), x[:2])  # re-anchor at p
        fresh.guess = persistent.guess
        fresh.backend.reset()  # built from scratch for this step's data
        a = persistent.solve(x, u, path, 0.25)
        b = fresh.solve(x, u, path, 0.25)
        assert a.fallback_reason == b.fallback_reason, f"seed=7 k={k}"
        np.testing.assert_allclose(a.u_seq, b.u_seq, atol=2e-3, err_msg=f"seed=7 k={k}")
        np.testing.assert_allclose(a.ds, b.ds, atol=2e-3, err_msg=f"seed=7 k={k}")
        check_returned(robot, x, a, path, 0.25, f"seed=7 k={k}")
        used += persistent.backend.persistent and a.found
        u = a.u
        x = robot.f(x, u, DT)
    assert used >= 15  # the persistent solver was really exercised


@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
def test_infeasible_shifted_guess_has_feasible_safe_guess(robot: Robot) -> None:
    """When the shifted previous solution leaves the tunnel (here: the path is replaced by a
    shifted one, as after re-planning), the QP is first solved around it, and the safe guess
    for the second QP satisfies every QP row; a failure of the first QP (injected) costs one
    more QP, not the fallback."""
    rng = np.random.default_rng(11)
    calls = []

    def flaky(P, q, A, lo, hi):  # fails on the first QP of each solve, else exact (DAQP)
        import daqp

        calls.append(1)
        if len(calls) % 2 == 1:
            return None
        xs, _f, flag, _i = daqp.solve(P, q, A, np.minimum(hi, 1e30), np.maximum(lo, -1e30),
                                      np.zeros(hi.size, dtype=np.int32))
        return np.array(xs) if flag == 1 else None

    mpc = TunnelMPC(robot, N=N, dt=DT, budget=1.0)
    both = TunnelMPC(robot, N=N, dt=DT, budget=1.0, solver=flaky)
    n_infeasible = 0
    for trial in range(40):
        p = rng.uniform(-3, 3, 2)
        e_max = rng.uniform(0.15, 0.4)
        path = random_path(rng, p, robot.dp_max(DT))
        d0 = path(1.0) - p
        x = robot.initial_state(p, math.atan2(d0[1], d0[0]))
        mpc.reset()
        sol = mpc.solve(x, None, path, e_max)
        x = robot.f(x, sol.u, DT)
        # a re-planned path: anchored at the new position, laterally offset further along
        shift = rng.uniform(0.5, 1.0) * e_max * np.array([-d0[1], d0[0]]) / np.hypot(*d0)
        pts = path(S_FIT) + (x[:2] - path(0.0)) + np.minimum(S_FIT, 1.0)[:, None] * shift
        new = fit(pts, x[:2])
        _guess, safe = mpc.initial_guess(x, new, e_max, float(N))
        if safe is None:
            continue
        n_infeasible += 1
        ws, Xs, ss = safe
        qp = mpc.build_qp(ws, Xs, ss, sol.u, new, e_max, float(N))
        assert qp.residual(ws) <= 1e-9, f"seed=11 trial={trial}"
        both.guess = mpc.guess
        calls.clear()
        sol2 = both.solve(x, sol.u, new, e_max)
        assert len(calls) == 2 and sol2.found and sol2.iterations == 2, f"seed=11 trial={trial}"
        check_returned(robot, x, sol2, new, e_max, f"seed=11 trial={trial}")
        check_returned(robot, x, mpc.solve(x, sol.u, new, e_max), new, e_max,
                       f"seed=11 trial={trial}")
    assert n_infeasible >= 10


@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
def test_cold_steps_iterate_and_warm_steps_do_not(robot: Robot) -> None:
    """Without a previous solution up to cold_iterations SQP iterations run (a lower objective
    than one QP); with one, a single real-time iteration."""
    rng = np.random.default_rng(50)
    one = TunnelMPC(robot, N=N, dt=DT, budget=1.0, cold_iterations=1)
    cold = TunnelMPC(robot, N=N, dt=DT, budget=1.0, cold_iterations=10)
    better = worse = 0
    for trial in range(30):
        p = rng.uniform(-2, 2, 2)
        e_max = rng.uniform(0.15, 0.4)
        path = random_path(rng, p, robot.dp_max(DT))
        x = random_state(robot, rng, p)
        one.reset()
        cold.reset()
        a = one.solve(x, None, path, e_max)
        b = cold.solve(x, None, path, e_max)
        check_returned(robot, x, b, path, e_max, f"seed=50 trial={trial}")
        assert a.iterations == 1 and 1 <= b.iterations <= 10, f"seed=50 trial={trial}"
        moves = min(np.hypot(*(a.x_pred[1, :2] - p)), np.hypot(*(b.x_pred[1, :2] - p))) > 0
        if a.found and b.found and moves:  # (standing still, both turn in place instead)
            # (the best iterate is chosen by convexified-tunnel violation first, then cost, so
            # an iterate that is certified but slightly outside the polygon can lose)
            better += b.cost < a.cost - 1e-6 * abs(a.cost)
            worse += b.cost > a.cost + 1e-6 * abs(a.cost)
        # the next step is warm: one iteration
        x1 = robot.f(x, b.u, DT)
        c = cold.solve(x1, b.u, path, e_max) if b.found else None
        if c is not None and c.fallback_reason is None:
            # one RTI (+ one around the safe guess if it failed)
            assert c.iterations <= 2, f"seed=50 trial={trial}"
    assert better >= 5  # iterating the cold step matters
    if not isinstance(robot, Bicycle):
        assert worse <= 1
    # (on the bicycle the full-step SQP is not monotone from the stand-still guess: about as
    # many cold steps end on a costlier certified iterate as on a cheaper one)


@pytest.mark.parametrize("robot", ROBOTS, ids=IDS)
def test_backends_agree_on_built_qps(robot: Robot) -> None:
    """The same QP values (built by build_qp around closed-loop guesses) solved by every
    backend through the one interface: all find a feasible solution, and the optimal
    objectives agree (DAQP exact, OSQP / Clarabel to their tolerances)."""
    from tunnelqp.mpc import QPStatus, build_qp
    from tunnelqp.mpc.backends import DaqpBackend, OsqpBackend, QpsolversBackend

    rng = np.random.default_rng(11)
    mpc = TunnelMPC(robot, N=N, dt=DT, budget=1.0)
    st = mpc.structure
    backends = [DaqpBackend(), OsqpBackend(time_limit=1.0), QpsolversBackend("clarabel")]
    for b in backends:
        b.setup(st)
    x = random_state(robot, rng, np.zeros(2))
    path = random_path(rng, x[:2], robot.dp_max(DT))
    u = None
    for _ in range(6):
        mpc.orient(np.asarray(path(0.0)) - x[:2])
        (w, X, s), _safe = mpc.initial_guess(x, path, 0.25, float(N))
        A, B = robot.stage_jacobians(X, w[:, :robot.nu], DT)
        qp = build_qp(st, A=A, B=B, r=path(s[1:]), T=path.derivative(s[1:]), Xbar=X, wbar=w,
                      u_prev=robot.standstill(x) if u is None else u, normals=mpc.normals,
                      e_max=0.25, s_max=float(N))
        assert qp.P.shape == (st.nw, st.nw) and qp.A.shape == (st.m, st.nw)
        np.testing.assert_allclose(qp.P, qp.P.T)
        sols = [b.solve(qp, 1.0) for b in backends]
        assert all(sol.found for sol in sols), [(sol.status, sol.reason) for sol in sols]
        assert sols[0].status == QPStatus.OPTIMAL
        objs = [qp.objective(sol.w) for sol in sols]
        scale = 1.0 + abs(objs[0])
        for sol, obj in zip(sols, objs, strict=True):
            assert qp.residual(sol.w) <= 1e-4
            assert abs(obj - objs[0]) <= 1e-3 * scale
        step = mpc.solve(x, u, path, 0.25)
        u = step.u
        x = robot.f(x, u, DT)
        mpc.guess = None  # the next initial guess is the trivial one again (cold)


def test_fallback_reason_is_structured() -> None:
    """A failing backend gives the fallback with an enum reason, its text and the detail."""
    from tunnelqp.mpc import FallbackReason, MPCStatus

    robot = ROBOTS[0]
    rng = np.random.default_rng(3)
    x = random_state(robot, rng, np.zeros(2))
    path = random_path(rng, x[:2], robot.dp_max(DT))

    def none_solver(P, q, A, l, u):
        return None

    def raising_solver(P, q, A, l, u):
        raise ArithmeticError("boom")

    sol = TunnelMPC(robot, N=N, dt=DT, solver=none_solver).solve(x, None, path, 0.25)
    assert sol.status is MPCStatus.FALLBACK and sol.status == "fallback"
    assert sol.fallback_reason is FallbackReason.SOLVER_FAILED
    assert sol.fallback_reason == "solver_failed" and "returned None" in sol.detail
    assert sol.reason.startswith(FallbackReason.SOLVER_FAILED.description)
    sol = TunnelMPC(robot, N=N, dt=DT, solver=raising_solver).solve(x, None, path, 0.25)
    assert sol.fallback_reason is FallbackReason.SOLVER_EXCEPTION
    assert sol.detail.startswith("ArithmeticError: boom")  # (and "; creep ..." when it moves)
    check_returned(robot, x, sol, path, 0.25)

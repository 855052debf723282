"""Guarantee: the MPC's certified first input keeps the travelled motion inside the tunnel.

``TunnelMPC.solve`` returns an input ``u`` that is certified on the exact model: the position
moves (explicit Euler, so along a straight line) from ``p`` to ``p1`` during one period, and
every point of that motion lies within ``e_max`` of the path ``r([0, s_max])``; a fallback
keeps the position exactly.  These tests attack that claim through the public entry point:

* the QP solver is an *adversary* (the public ``solver=`` callable hook) that returns any
  input sequence hypothesis draws, so the certificate, not the optimiser, decides what is
  returned;
* the paths are the tests' own duck-typed polylines with hairpins and sharp turns (a segment
  between two in-tunnel points can cross the outside), and fitted polynomials;
* the certificate's own resolution is made adversarial: 2-17 samples of the segment, witness
  grids of 1-20 points per unit of s.

Reference (shares no code with the implementation): the motion is integrated by the test's
own Euler formula per robot model, sampled at 4001 points, and its distance to the path is the
exact point-to-polyline distance (``conftest.point_segment_distance``) for polylines, or the
distance to 10001 samples of the polynomial evaluated by ``numpy.polynomial.chebyshev`` from its
coefficients (an upper bound of the true distance, so a pass is never a false pass).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import point_segment_distance
from hypothesis import example, given, settings
from hypothesis import strategies as st
from numpy.polynomial import chebyshev as C

from tunnelqp.mpc import TunnelMPC
from tunnelqp.path import PathPolynomial
from tunnelqp.robots import Bicycle, Omnidirectional, Unicycle

DT = 0.2
VMAX = 1.5
DP = VMAX * DT  # largest step of every robot here


class Polyline:
    """A duck-typed path r(s): the polyline through ``pts`` at path coordinates ``s``."""

    def __init__(self, s: np.ndarray, pts: np.ndarray) -> None:
        self.s = np.asarray(s, dtype=float)
        self.pts = np.asarray(pts, dtype=float)
        self.N = float(self.s[-1])

    def __call__(self, s):
        q = np.asarray(s, dtype=float)
        return np.stack([np.interp(q, self.s, self.pts[:, 0]),
                         np.interp(q, self.s, self.pts[:, 1])], axis=-1)

    def derivative(self, s):
        q = np.asarray(s, dtype=float)
        j = np.clip(np.searchsorted(self.s, q, side="right") - 1, 0, self.s.size - 2)
        d = (self.pts[j + 1] - self.pts[j]) / (self.s[j + 1] - self.s[j])[..., None]
        return d

    def distance(self, q: np.ndarray, s_max: float) -> np.ndarray:
        """Exact distance of the points q (m, 2) to r([0, s_max])."""
        keep = self.s < s_max
        pts = np.vstack([self.pts[keep], self(s_max)])
        if len(pts) == 1:
            return np.hypot(q[:, 0] - pts[0, 0], q[:, 1] - pts[0, 1])
        return point_segment_distance(q, pts[:-1], pts[1:]).min(axis=1)


def hairpin(r0, phi: float, leg: float, gap: float, turn_points: int) -> Polyline:
    """Out along ``phi`` for ``leg``, a sharp U-turn of width ``gap`` (``turn_points`` points
    on a half circle), and back: points on the two legs are ``gap`` apart."""
    d = np.array([math.cos(phi), math.sin(phi)])
    n = np.array([-d[1], d[0]])
    r0 = np.asarray(r0, dtype=float)
    a = np.linspace(-0.5 * math.pi, 0.5 * math.pi, turn_points)
    centre = r0 + leg * d + 0.5 * gap * n
    turn = centre + 0.5 * gap * (np.sin(a)[:, None] * d - np.cos(a)[:, None] * n)
    pts = np.vstack([r0, turn, r0 + gap * n, r0 + gap * n - leg * d])
    seg = np.hypot(*np.diff(pts, axis=0).T)
    keep = np.r_[True, seg > 1e-12]
    pts = pts[keep]
    s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(pts, axis=0).T))] / DP
    return Polyline(s, pts)


def make_robot(kind: str):
    if kind == "unicycle":
        return Unicycle(0.2, v=(0.0, VMAX))
    if kind == "omni":
        return Omnidirectional(0.2, vmax=VMAX)
    return Bicycle(0.2, wheelbase=0.5, v=(0.0, VMAX), max_steering=0.6)


def euler_positions(kind: str, robot, x: np.ndarray, u: np.ndarray, n: int = 4001):
    """The tests' own integration of one period of the exact (Euler) model: positions at
    ``n`` instants of [0, dt] and the state at dt."""
    if kind == "omni":
        vel = np.array([u[0], u[1]])
        x1 = x + DT * vel
    else:
        vel = u[0] * np.array([math.cos(x[2]), math.sin(x[2])])
        x1 = x.copy()
        x1[:2] = x[:2] + DT * vel
        if kind == "unicycle":
            x1[2] = x[2] + DT * u[1]
        else:
            x1[2] = x[2] + DT * u[0] * math.tan(x[3]) / robot.wheelbase
            x1[3] = x[3] + DT * u[1]
    tau = np.linspace(0.0, DT, n)
    return x[:2] + tau[:, None] * vel, x1


def adversary(U: np.ndarray, ds: np.ndarray):
    """A 'QP solver' that returns the given input sequence whatever the QP says."""
    w = np.column_stack([U, ds]).ravel()

    def solve(P, q, A, lo, hi):
        return w.copy()

    return solve


def check_solution(kind, robot, mpc, x, sol, path_distance, e_max, s_max, what, n=4001):
    """The guarantee, checked independently of the implementation (motion at n instants)."""
    assert sol.certified, what
    u = np.asarray(sol.u, dtype=float)
    assert np.all(u >= robot.u_min - 1e-12) and np.all(u <= robot.u_max + 1e-12), (what, u)
    pos, x1 = euler_positions(kind, robot, x, u, n)
    if kind == "bicycle":
        assert abs(x1[3]) <= robot.max_steering + 1e-7, (what, x1)
    if not sol.found and np.array_equal(pos[-1], x[:2]):
        return  # the fallback keeps the position exactly
    # the MPC's input, or the fallback's creep along the tunnel (tunnelqp.mpc.creep): never
    # when the tunnel does not contain p or the time is spent, and inside the tunnel
    assert sol.fallback_reason not in ("infeasible_start", "budget"), (what, pos[-1], x[:2])
    d = path_distance(pos, s_max)
    worst = int(np.argmax(d))
    assert d[worst] <= e_max + 1e-10, (
        f"{what}: certified input {u} leaves the tunnel by {d[worst] - e_max:.3g} m at "
        f"tau={worst / (len(d) - 1):.4f} of the period ({sol.fallback_reason=})")


robots = st.sampled_from(["unicycle", "omni", "bicycle"])


@settings(max_examples=150)
@given(kind=robots, K=st.sampled_from([2, 3, 4, 17]), density=st.sampled_from([1, 2, 5, 20]),
       e_max=st.floats(0.03, 0.12), gap_factor=st.floats(0.8, 1.6),
       phi=st.floats(-math.pi, math.pi), leg=st.floats(0.05, 0.6),
       turn_points=st.integers(2, 9), off_r=st.floats(0.0, 1.0),
       off_a=st.floats(-math.pi, math.pi), head=st.floats(-0.6, 0.6),
       v=st.floats(0.0, 1.0), omega=st.floats(-1.0, 1.0), delta=st.floats(-0.6, 0.6),
       ds=st.lists(st.floats(0.0, 1.0), min_size=5, max_size=5),
       s_frac=st.sampled_from([1.0, 1.0, 0.6, 0.3]))
# crossings of a hairpin whose ends (and, for K = 3, middle sample) are within e_max of a leg
# while the points between the samples are up to 0.025 m (0.015 m) outside the tunnel
@example(kind="omni", K=2, density=20, e_max=0.1, gap_factor=1.25, phi=0.0, leg=0.5,
         turn_points=5, off_r=0.5, off_a=-math.pi / 2, head=0.0, v=0.7, omega=0.0,
         delta=0.0, ds=[0.5] * 5, s_frac=1.0)
@example(kind="unicycle", K=3, density=20, e_max=0.05, gap_factor=1.3, phi=1.0, leg=0.4,
         turn_points=3, off_r=0.8, off_a=1.0 - math.pi / 2, head=0.0, v=0.16 / 0.3, omega=0.0,
         delta=0.0, ds=[1.0] * 5, s_frac=1.0)
# a bicycle driving along the leg (in the tunnel) while steering beyond its range
@example(kind="bicycle", K=17, density=20, e_max=0.1, gap_factor=1.6, phi=0.5, leg=0.5,
         turn_points=5, off_r=0.0, off_a=0.0, head=-math.pi / 2, v=0.3, omega=1.0, delta=0.55,
         ds=[0.2] * 5, s_frac=1.0)
# the tunnel is r([0, s_max]) only: the far leg (s > s_max) is no witness
@example(kind="omni", K=17, density=20, e_max=0.1, gap_factor=0.9, phi=0.0, leg=0.5,
         turn_points=9, off_r=0.0, off_a=0.0, head=0.0, v=0.18 / 0.3, omega=0.0, delta=0.0,
         ds=[0.2] * 5, s_frac=0.6)
def test_certified_motion_stays_in_hairpin_tunnel(kind, K, density, e_max, gap_factor, phi, leg,
                                                  turn_points, off_r, off_a, head, v, omega,
                                                  delta, ds, s_frac):
    """Certified => the whole travelled motion is within e_max of a hairpin path, for any
    input the (adversarial) solver proposes, however sparse the certificate's grids."""
    robot = make_robot(kind)
    gap = gap_factor * 2.0 * e_max
    r0 = np.array([1.0, -2.0])
    path = hairpin(r0, phi, leg, gap, turn_points)
    n = np.array([-math.sin(phi), math.cos(phi)])
    p = r0 + off_r * e_max * np.array([math.cos(off_a), math.sin(off_a)])
    theta = math.atan2(n[1], n[0]) + head  # heading across the gap, towards the other leg
    x = robot.initial_state(p, theta)
    if kind == "bicycle":
        x[3] = delta
    if kind == "omni":
        U0 = v * VMAX * np.array([math.cos(theta), math.sin(theta)])
    else:
        U0 = np.array([v * VMAX, omega * (robot.u_max[1] if kind == "unicycle" else 1.0)])
    U = np.clip(np.tile(U0, (5, 1)), robot.u_min, robot.u_max)
    mpc = TunnelMPC(robot, N=5, dt=DT, solver=adversary(U, np.asarray(ds)),
                    certificate_points=K, s_grid_density=density, budget=10.0)
    s_max = s_frac * path.N
    sol = mpc.solve(x, None, path, e_max, s_max=s_max)
    check_solution(kind, robot, mpc, x, sol, path.distance, e_max, s_max,
                   f"{kind} K={K} density={density} e_max={e_max} gap={gap} s_max={s_max}")


def chebyshev_distance(poly: PathPolynomial, n: int = 10001):
    """Distance to r̂([0, s_max]) by 10001 samples of the polynomial evaluated by numpy from its
    Chebyshev coefficients (``poly.coef`` in x = 2 s / N - 1)."""
    def dist(q: np.ndarray, s_max: float) -> np.ndarray:
        x = 2.0 * np.linspace(0.0, s_max, n) / poly.N - 1.0
        r = np.column_stack([C.chebval(x, poly.coef[:, 0]), C.chebval(x, poly.coef[:, 1])])
        out = np.full(len(q), np.inf)
        for i in range(0, len(q), 500):
            qq = q[i:i + 500]
            d2 = (qq[:, None, 0] - r[None, :, 0]) ** 2 + (qq[:, None, 1] - r[None, :, 1]) ** 2
            out[i:i + 500] = np.sqrt(d2.min(axis=1))
        return out

    return dist


@settings(max_examples=60)
@given(kind=robots, K=st.sampled_from([2, 3, 17]), density=st.sampled_from([1, 3, 20]),
       e_max=st.floats(0.02, 0.15), seed=st.integers(0, 2**32 - 1),
       turn=st.floats(0.0, 2.5), v=st.floats(0.0, 1.0), omega=st.floats(-1.0, 1.0),
       head=st.floats(-math.pi, math.pi), ds=st.lists(st.floats(0.0, 1.0), min_size=5,
                                                       max_size=5))
@pytest.mark.slow
def test_certified_motion_stays_in_polynomial_tunnel(kind, K, density, e_max, seed, turn, v,
                                                     omega, head, ds):
    """The same on fitted polynomial paths with a sharp turn (a kinked polyline fitted by
    ``PathPolynomial.fit``), robots heading anywhere."""
    rng = np.random.default_rng(seed)
    robot = make_robot(kind)
    r0 = rng.uniform(-3, 3, 2)
    phi = rng.uniform(-math.pi, math.pi)
    s = np.linspace(0.0, 5.0, 51)
    ang = phi + turn * (s > rng.uniform(0.3, 2.0))
    steps = DP * rng.uniform(0.2, 1.0) * np.column_stack([np.cos(ang), np.sin(ang)]) * 0.1
    pts = r0 + np.vstack([[0.0, 0.0], np.cumsum(steps[:-1], axis=0)])
    poly = PathPolynomial.fit(s, pts, 10, r0, N=5.0)
    p = r0 + rng.uniform(-1, 1, 2) * e_max / math.sqrt(2)
    x = robot.initial_state(p, head)
    if kind == "bicycle":
        x[3] = rng.uniform(-0.6, 0.6)
    if kind == "omni":
        U0 = v * VMAX * np.array([math.cos(head), math.sin(head)])
    else:
        U0 = np.array([v * VMAX, omega])
    U = np.clip(np.tile(U0, (5, 1)), robot.u_min, robot.u_max)
    mpc = TunnelMPC(robot, N=5, dt=DT, solver=adversary(U, np.asarray(ds)),
                    certificate_points=K, s_grid_density=density, budget=10.0)
    sol = mpc.solve(x, None, poly, e_max)
    # the samples of the reference are at most h/2 * max|r̂'| from any r̂(s): a tolerance for
    # the reference's own discretisation (it over-estimates the distance)
    tol = 0.5 * (5.0 / 10000) * 2 * DP
    check_solution(kind, robot, mpc, x, sol, chebyshev_distance(poly), e_max + tol, poly.N,
                   f"{kind} K={K} density={density} e_max={e_max} seed={seed}", n=801)


@settings(max_examples=40)
@given(kind=robots, e_max=st.floats(0.02, 0.1), seed=st.integers(0, 2**32 - 1))
def test_solver_solutions_are_certified_on_hairpins(kind, e_max, seed):
    """With the real solver (DAQP) on hairpins narrower than the tunnel's diameter: whatever the
    optimiser finds, the applied input satisfies the guarantee."""
    rng = np.random.default_rng(seed)
    robot = make_robot(kind)
    r0 = rng.uniform(-3, 3, 2)
    phi = rng.uniform(-math.pi, math.pi)
    path = hairpin(r0, phi, rng.uniform(0.05, 0.4), rng.uniform(1.6, 3.0) * e_max,
                   int(rng.integers(2, 8)))
    p = r0 + rng.uniform(-1, 1, 2) * e_max / math.sqrt(2)
    x = robot.initial_state(p, phi + rng.uniform(-2, 2))
    mpc = TunnelMPC(robot, N=5, dt=DT, certificate_points=int(rng.choice([2, 3, 17])),
                    s_grid_density=int(rng.choice([1, 5, 20])), budget=10.0)
    sol = mpc.solve(x, None, path, e_max)
    check_solution(kind, robot, mpc, x, sol, path.distance, e_max, path.N,
                   f"{kind} seed={seed}")


class CreepingUnicycle(Unicycle):
    """A faulty robot model whose 'stop and turn' input creeps forward (v > 0)."""

    def stop_and_turn(self, x, direction, dt):
        return np.array([0.3, 0.5])


@pytest.mark.parametrize("why", ["infeasible_start", "solver_failed"])
def test_fallback_stands_still_when_the_turn_input_would_move(why):
    """The fallback's own certificate: when the robot's stop-and-turn input would move the
    position, the plain stand-still input is applied instead (position kept exactly).  With
    the creep (default) a moving fallback must be in the tunnel (check_solution)."""
    robot = CreepingUnicycle(0.2)
    r0 = np.array([0.0, 0.0])
    path = hairpin(r0, 0.3, 0.5, 0.3, 4)
    p = r0 + (np.array([0.2, 0.0]) if why == "infeasible_start" else np.array([0.01, 0.0]))
    x = robot.initial_state(p, 1.0)
    for creep in (False, True):
        mpc = TunnelMPC(robot, N=5, dt=DT, solver=lambda *a: None, budget=10.0, creep=creep)
        sol = mpc.solve(x, None, path, 0.1)
        assert not sol.found and sol.fallback_reason == why, sol.fallback_reason
        check_solution("unicycle", robot, mpc, x, sol, path.distance, 0.1, path.N, why)
        if not creep:
            np.testing.assert_array_equal(sol.u, robot.standstill(x))


@settings(max_examples=1000)
@given(seed=st.integers(0, 2**32 - 1), K=st.integers(2, 20), n=st.integers(1, 12),
       e_max=st.floats(0.01, 0.5), spread=st.floats(0.0, 1.0), length=st.floats(0.0, 1.0))
def test_segment_certificate_against_its_witnesses(seed, K, n, e_max, spread, length):
    """``segment_certified`` directly, on 1000 random segments and sparse random witness sets:
    certified => every point of the segment (4001 samples) is within e_max of a witness
    (exact: the witnesses are a finite set)."""
    from tunnelqp.mpc.certificate import segment_certified

    rng = np.random.default_rng(seed)
    p0 = rng.uniform(-1, 1, 2)
    p1 = p0 + length * rng.normal(size=2)
    grid = p0 + 0.5 * (p1 - p0) + spread * rng.normal(size=(n, 2))
    r1 = p1 + spread * rng.normal(size=2) * 0.3
    if not segment_certified(p0, p1, grid, r1, e_max, K):
        return
    q = p0 + np.linspace(0.0, 1.0, 4001)[:, None] * (p1 - p0)
    w = np.vstack([grid, r1])
    d = np.sqrt(np.min((q[:, None, 0] - w[None, :, 0]) ** 2 + (q[:, None, 1] - w[None, :, 1]) ** 2,
                       axis=1))
    assert d.max() <= e_max * (1 + 1e-12), f"seed={seed}: {d.max() - e_max:.3g} m outside"

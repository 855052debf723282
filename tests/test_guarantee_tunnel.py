"""Guarantee, end to end: the tunnel the controller hands to the MPC lies in free space.

For random worlds of circles and (concave) polygons, static or translating, the full
``TunnelController.step`` runs for several steps, and at each step:

1. every point within ``e_max`` of r̂ (r̂ on 1001 points of ``[0, poly.N]``, 24 directions at
   the full radius and random interior points) lies outside every *raw* obstacle buffered by
   the robot radius: exact distances for circles (``|q - c| >= R + a``), shapely distances to
   the raw polygons (``>= a``);
2. the tunnel lies within rho of the clear path: :math:`\\|\\hat r(s) - r(s)\\| + e_{max} \\le
   \\rho` on the dense grid (r by ``numpy.interp`` of the path samples), and the polyline r
   keeps clearance rho from the raw obstacles buffered by the robot radius;
3. the applied motion (the tests' own Euler step) stays clear of the raw obstacles.

The raw shapes, their motion and the controller's (dilated) input polygons are built here
(circumscribed regular polygons for circles, shapely buffers by ``a / cos(pi / (4 q))`` for
polygons), not by tunnelqp.  Steps end when a moving obstacle would come within 5 cm of the
robot (the paper's Assumption 2 no longer holds).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
import shapely.affinity
from conftest import radial_polygon, seeded
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.polynomial import chebyshev as C

from tunnelqp.controller import ControllerParams, TunnelController
from tunnelqp.robots import Omnidirectional, Unicycle

A = 0.2
DT = 0.2
Q = 8  # quad segments of the tests' polygon buffers


class World:
    """Raw circles and polygons translating at constant velocity."""

    def __init__(self, seed: int, n: int, moving: bool) -> None:
        rng = seeded(seed)
        self.rng = rng
        self.circles = []  # (centre, radius, velocity)
        self.polys = []  # (polygon at t = 0, velocity)
        for _ in range(n):
            c = rng.uniform(0.5, 7.5, 2)
            v = rng.normal(0.0, 0.25, 2) if moving else np.zeros(2)
            if rng.random() < 0.5:
                self.circles.append((c, float(rng.uniform(0.2, 0.9)), v))
            else:
                g = radial_polygon(rng, int(rng.integers(4, 10)), 0.3, 1.2, centre=c)
                if g.is_valid:
                    self.polys.append((g, v))

    def raw(self, t: float):
        return ([(c + v * t, R) for c, R, v in self.circles],
                [shapely.affinity.translate(g, *(v * t)) for g, v in self.polys])

    def controller_input(self, t: float) -> list[shapely.Polygon]:
        """Polygons containing each raw obstacle dilated by the robot radius A."""
        circles, polys = self.raw(t)
        n = 32
        ang = 2 * math.pi * np.arange(n) / n
        out = [shapely.Polygon(c + (R + A) / math.cos(math.pi / n)
                               * np.column_stack([np.cos(ang), np.sin(ang)]))
               for c, R in circles]
        out += [shapely.buffer(g, A / math.cos(math.pi / (4 * Q)), quad_segs=Q) for g in polys]
        return out

    def clearance(self, pts: np.ndarray, t: float) -> np.ndarray:
        """Exact clearance of the points (m, 2) from the raw obstacles buffered by A."""
        circles, polys = self.raw(t)
        d = np.full(len(pts), np.inf)
        for c, R in circles:
            d = np.minimum(d, np.hypot(pts[:, 0] - c[0], pts[:, 1] - c[1]) - R - A)
        if polys:
            P = shapely.points(pts)
            for g in polys:
                inside = shapely.contains(g, P)
                dd = shapely.distance(g, P) - A
                d = np.minimum(d, np.where(inside, -np.inf, dd))
        return d

    def line_clearance(self, pts: np.ndarray, t: float) -> float:
        """Clearance of the polyline through pts from the raw obstacles buffered by A."""
        circles, polys = self.raw(t)
        line = (shapely.LineString(pts) if np.any(pts != pts[0]) else shapely.Point(pts[0]))
        d = math.inf
        for c, R in circles:
            d = min(d, float(shapely.distance(line, shapely.Point(c))) - R - A)
        for g in polys:
            d = min(d, -math.inf if shapely.intersects(g, line)
                    else float(shapely.distance(g, line)) - A)
        return d


def euler(kind: str, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    if kind == "omni":
        return x + DT * u
    return np.array([x[0] + DT * u[0] * math.cos(x[2]), x[1] + DT * u[0] * math.sin(x[2]),
                     x[2] + DT * u[1]])


def check_step(world: World, info, x: np.ndarray, x1: np.ndarray, t: float, what: str) -> None:
    # 3. the applied motion
    seg = x[:2] + np.linspace(0.0, 1.0, 201)[:, None] * (x1[:2] - x[:2])
    cl = world.clearance(seg, t)
    assert cl.min() >= -1e-9, f"{what}: the applied motion collides ({cl.min():.3g} m)"
    if info.mpc is None or not math.isfinite(info.e_max):
        return
    path, e_max, rho = info.path, info.e_max, info.rho
    poly = path.poly
    s = np.linspace(0.0, poly.N, 1001)
    xx = 2.0 * s / poly.N - 1.0
    rh = np.column_stack([C.chebval(xx, poly.coef[:, 0]), C.chebval(xx, poly.coef[:, 1])])
    # 2. tunnel within rho of the clear path
    r = np.column_stack([np.interp(s, path.s, path.samples[:, 0]),
                         np.interp(s, path.s, path.samples[:, 1])])
    dev = np.hypot(*(rh - r).T)
    worst = int(np.argmax(dev))
    assert dev[worst] + e_max <= rho + 1e-9, (
        f"{what}: |r̂ - r| = {dev[worst]:.4g} at s={s[worst]:.4g} plus e_max={e_max:.4g} "
        f"exceeds rho={rho:.4g} (epsilon={path.epsilon:.4g})")
    keep = path.s <= poly.N
    pl = np.vstack([path.samples[keep], path(poly.N)])
    lc = world.line_clearance(pl, t)
    assert lc >= rho - 1e-9, f"{what}: path r only {lc:.4g} from an obstacle (rho={rho})"
    # 1. tunnel points outside the raw obstacles
    ang = 2 * math.pi * np.arange(24) / 24
    rim = (rh[:, None, :] + e_max * np.stack([np.cos(ang), np.sin(ang)], axis=1)[None]
           ).reshape(-1, 2)
    rng = np.random.default_rng(len(rim))
    rr = e_max * np.sqrt(rng.random(len(rh)))
    th = rng.uniform(0, 2 * math.pi, len(rh))
    inner = rh + np.column_stack([rr * np.cos(th), rr * np.sin(th)])
    cl = world.clearance(np.vstack([rim, inner, rh]), t)
    assert cl.min() >= -1e-9, f"{what}: a tunnel point is {-cl.min():.3g} m inside an obstacle"


@pytest.mark.slow
# a moving obstacle may pass over the goal: the controller warns, the tunnel must stay free
@pytest.mark.filterwarnings("ignore::tunnelqp.errors.GoalUnreachableWarning")
@settings(max_examples=14)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 9), moving=st.booleans(),
       kind=st.sampled_from(["unicycle", "omni"]), f=st.sampled_from([0.9, 1.0]))
def test_tunnel_is_free_along_closed_loop_steps(seed, n, moving, kind, f):
    world = World(seed, n, moving)
    rng = world.rng
    p = goal = None
    for _ in range(500):
        q = rng.uniform(-0.5, 8.5, 2)
        if world.clearance(q[None], 0.0)[0] > 0.4:
            if p is None:
                p = q
            elif np.hypot(*(q - p)) > 2.0:
                goal = q
                break
    if goal is None:
        return
    robot = Unicycle(A) if kind == "unicycle" else Omnidirectional(A)
    # generous budgets (their sum must stay below dt): correctness, not speed
    params = ControllerParams(dt=DT, p0_fraction=f, workspace_budget=0.09, path_budget=0.04,
                              mpc_budget=0.06, plan_budget=0.005)
    ctrl = TunnelController(robot, params=params)
    x = robot.initial_state(p, math.atan2(*(goal - p)[::-1]))
    for k in range(6):
        t = k * DT
        u, info = ctrl.step(x, world.controller_input(t), goal, t)
        x1 = euler(kind, x, np.asarray(u))
        check_step(world, info, x, x1, t, f"{rng} n={n} moving={moving} {kind} f={f} step={k}")
        x = x1
        if world.clearance(x[None, :2], t + DT)[0] < 0.05:  # Assumption 2 would not hold
            break

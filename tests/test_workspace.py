"""Tests of the workspace modification (tunnelqp.workspace, Algorithm 1 of the paper)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from test_starworld import (
    CORRIDOR_GOAL,
    CORRIDOR_STATES,
    assert_valid_world,
    circle,
    corridor_obstacles,
    random_scene,
    static_obstacles,
)

from tunnelqp.errors import InvalidObstacleError, InvalidParameterError, RobotInCollisionError
from tunnelqp.field import pack_world
from tunnelqp.geometry.buffer import conservative_buffer
from tunnelqp.world.workspace import P0_FRACTION, SLIVER_FRACTION, modify_workspace, thin_at

BUDGET = 1.0  # generous: these tests are about correctness, not about the 20 ms default


def check_references(w, obstacles, p, goal, p0_fraction=P0_FRACTION):
    """r0 in P0 = B(p, f rho) ∩ F^rho with margin, rg in F^rho, rho-dilation stored."""
    D = conservative_buffer(np.array(obstacles, dtype=object), w.rho, method="auto")
    hulled = [len(k) == 3 for k in w.dilated_keys] if w.dilated_keys else [False] * len(D)
    for o, a, b, h in zip(obstacles, D, w.dilated, hulled, strict=True):
        # exact, or (budget) the conservative dilation of the convex hull: it contains
        # O + B(0, rho) (here: its fine inscribed buffer), not necessarily D's arc vertices
        assert (shapely.covers(b, shapely.buffer(o, w.rho, quad_segs=64)) if h
                else a.equals_exact(b, 1e-12))
    assert not any(hulled) or ("dilated by their convex hulls" in w.reason and w.over_budget)
    D = np.array([b if h else a for a, b, h in zip(D, w.dilated, hulled, strict=True)],
                 dtype=object)
    assert np.linalg.norm(w.r0 - np.asarray(p)) <= p0_fraction * w.rho + 1e-12
    assert shapely.distance(D, shapely.Point(w.r0)).min() > 0
    assert shapely.distance(D, shapely.Point(w.rg)).min() > 0
    if not w.goal_projected and not w.waypoint:  # a fallback world's rg may be a waypoint
        assert np.array_equal(w.rg, np.asarray(goal, dtype=float))
    for k in ("rho", "starify", "convexify", "total"):
        assert w.timings[k] >= 0.0
    assert_valid_world(w, D)


def test_static_scene():
    obs = static_obstacles()
    w = modify_workspace(obs, (0.0, -2.0), (2.0, 2.0), budget=BUDGET)
    assert w.status == "complete" and w.rho == 0.3
    assert np.array_equal(w.r0, [0.0, -2.0]) and not w.goal_projected
    assert [o.members for o in w.obstacles] == [(0, 1, 2, 3, 4)]
    assert not w.obstacles[0].convexified
    check_references(w, obs, (0.0, -2.0), (2.0, 2.0))


def test_static_goal_in_obstacle_is_projected_and_convexified():
    obs = static_obstacles([circle((2.0, 4.9), 0.2)])
    w = modify_workspace(obs, (0.0, -2.0), (2.0, 5.0), budget=BUDGET)
    assert w.goal_projected and not np.array_equal(w.rg, [2.0, 5.0])
    # rg is the nearest free point: no free point closer to the goal than rg (up to margin)
    U = shapely.union_all(w.dilated)
    assert shapely.distance(U.boundary, shapely.Point(2.0, 5.0)) >= \
        np.linalg.norm(w.rg - [2.0, 5.0]) - 1e-3
    check_references(w, obs, (0.0, -2.0), (2.0, 5.0))


@pytest.mark.parametrize(("t", "p"), CORRIDOR_STATES)
def test_corridor_scene(t, p):
    obs = corridor_obstacles(t)
    w = modify_workspace(obs, p, CORRIDOR_GOAL, t, budget=BUDGET)
    assert w.status == "complete"
    check_references(w, obs, p, CORRIDOR_GOAL)
    if 1.0 < t < 5.5:  # the circle is in the lower corridor: it merges with both walls
        assert any(set(o.members) >= {0, 1, 3} for o in w.obstacles)


@pytest.mark.parametrize("f", [0.5, P0_FRACTION])
def test_rho_is_reduced_near_an_obstacle(f):
    obs = [circle((0.0, 0.0), 1.0)]
    x_out = obs[0].bounds[2]  # the circumscribing polygon's rightmost point (a vertex, y = 0)
    for gap in (0.2, 0.1, 0.05, 0.02):
        p = (x_out + gap, 0.0)
        assert shapely.distance(obs[0], shapely.Point(p)) == pytest.approx(gap, abs=1e-9)
        w = modify_workspace(obs, p, (5.0, 5.0), budget=BUDGET, p0_fraction=f)
        # P0 needs dist(p, O) > (1 - f) rho
        assert w.rho <= 0.3 and w.rho < gap / (1.0 - f) + 1e-12
        check_references(w, obs, p, (5.0, 5.0), p0_fraction=f)
        # the rho loop stops at the first admissible value: rho / gamma was not admissible
        assert w.rho == 0.3 or (1.0 - f) * (2 * w.rho) >= gap - 0.01


def test_p0_fraction_has_one_default():
    import inspect

    from tunnelqp.params import ControllerParams

    default = inspect.signature(modify_workspace).parameters["p0_fraction"].default
    assert default == P0_FRACTION == ControllerParams().p0_fraction


def _slot(width: float, length: float = 3.0) -> list:
    """Two 0.6 m thick blocks along x with a free slot of ``width`` between them at y = 0."""
    h = 0.5 * width
    return [shapely.box(-0.5 * length, h, 0.5 * length, h + 0.6),
            shapely.box(-0.5 * length, -h - 0.6, 0.5 * length, -h)]


@pytest.mark.parametrize("channel", [0.01, 0.03, 0.06, 0.1])
def test_a_slot_barely_open_at_rho_is_passed_over(channel):
    """A slot 2 * 0.15 + channel wide: closed in F^0.3, a free channel of width ``channel`` in
    F^0.15 (Algorithm 1's clearance).  A channel narrower than 2 kappa rho (7.5 cm) is a sliver
    and the next clearance, 0.075, is taken (its channel is channel + 0.15 wide); a wider one
    keeps 0.15; sliver_fraction=0 is Algorithm 1."""
    obs = _slot(0.3 + channel)
    p, goal = (0.0, 0.0), (6.0, 0.0)
    paper = modify_workspace(obs, p, goal, budget=BUDGET, sliver_fraction=0.0)
    assert paper.rho == pytest.approx(0.15)
    D = np.array(paper.dilated, dtype=object)
    assert thin_at(D, paper.r0, paper.rho) == (channel < 2 * SLIVER_FRACTION * 0.15)
    w = modify_workspace(obs, p, goal, budget=BUDGET)
    assert w.rho == pytest.approx(0.075 if channel < 2 * SLIVER_FRACTION * 0.15 else 0.15)
    assert not thin_at(np.array(w.dilated, dtype=object), w.r0, w.rho)
    check_references(w, obs, p, goal)


def test_no_sliver_beside_one_obstacle_or_in_a_corner():
    """Beside a single wall, and in a right-angled concave corner, F^rho is wide at r0 however
    close the robot is: the sliver rule never lowers rho there."""
    wall = shapely.box(-3.0, -1.0, 3.0, 0.0)
    corner = [wall, shapely.box(-1.0, 0.0, 0.0, 3.0)]
    for obs, p in (([wall], (0.5, 0.31)), ([wall], (0.5, 0.05)), (corner, (0.31, 0.31)),
                   (corner, (0.05, 0.05))):
        ref = modify_workspace(obs, p, (2.5, 2.5), budget=BUDGET, sliver_fraction=0.0)
        D = conservative_buffer(np.array(obs, dtype=object), ref.rho, method="auto")
        assert not thin_at(D, ref.r0, ref.rho)
        w = modify_workspace(obs, p, (2.5, 2.5), budget=BUDGET)
        assert w.rho == ref.rho and np.array_equal(w.r0, ref.r0)
    for rho in (0.3, 0.15, 0.075):  # on the boundary of F^rho (+ 1 mm)
        for obs, q in (([wall], (0.5, rho + 1e-3)), (corner, (rho + 1e-3, rho + 1e-3))):
            D = conservative_buffer(np.array(obs, dtype=object), rho, method="auto")
            assert not thin_at(D, np.array(q), rho)


def test_sliver_fraction_has_one_default():
    import inspect

    from tunnelqp.params import ControllerParams

    default = inspect.signature(modify_workspace).parameters["sliver_fraction"].default
    assert default == SLIVER_FRACTION == ControllerParams().sliver_fraction


def test_r0_differs_from_p_when_p_is_not_in_free_space():
    obs = [circle((0.0, 0.0), 1.0)]
    p = (1.2, 0.0)  # 0.2 from the obstacle, < rho = 0.3: r0 moves away, within rho/2
    w = modify_workspace(obs, p, (5.0, 5.0), budget=BUDGET)
    assert w.rho == 0.3 and w.r0[0] > 1.2
    check_references(w, obs, p, (5.0, 5.0))


def test_robot_in_collision_raises_with_distance():
    obs = [circle((0.0, 0.0), 1.0)]
    with pytest.raises(RobotInCollisionError) as exc:
        modify_workspace(obs, (0.5, 0.0), (5.0, 5.0))
    assert exc.value.distance == 0.0 and "inside obstacle 0" in str(exc.value)
    with pytest.raises(RobotInCollisionError) as exc:
        modify_workspace(obs, (obs[0].bounds[2] + 0.002, 0.0), (5.0, 5.0),
                         p0_fraction=0.5)  # < (1 - f) rho_min
    assert 0.0 < exc.value.distance < 0.01 and "m from the nearest obstacle" in str(exc.value)


def test_tiny_budget_gives_valid_fallback():
    obs = static_obstacles()
    w = modify_workspace(obs, (0.0, -2.0), (2.0, 2.0), budget=1e-7)
    assert w.status == "fallback" and "budget" in w.reason and not w.disjoint
    check_references(w, obs, (0.0, -2.0), (2.0, 2.0))


def test_reuse_of_previous_world():
    obs = static_obstacles()
    w1 = modify_workspace(obs, (0.0, -2.0), (2.0, 2.0), budget=BUDGET)
    p2 = (0.05, -1.95)
    w2 = modify_workspace(obs, p2, (2.0, 2.0), previous=w1, budget=BUDGET)
    assert w2.status == "reused" and w2.obstacles is w1.obstacles
    assert np.array_equal(w2.r0, p2)
    check_references(w2, obs, p2, (2.0, 2.0))
    # an obstacle moved out of the previous star obstacle: no reuse
    moved = [*obs[:4], shapely.affinity.translate(obs[4], 1.0, 0.0)]
    w3 = modify_workspace(moved, p2, (2.0, 2.0), previous=w1, budget=BUDGET)
    assert w3.status == "complete"
    check_references(w3, moved, p2, (2.0, 2.0))


def test_no_obstacles_and_duck_typed_obstacles():
    w = modify_workspace([], (0.0, 0.0), (1.0, 1.0))
    assert w.status == "complete" and w.obstacles == () and w.rho == 0.3

    class Moving:
        def at(self, t):
            return circle((t, 0.0), 0.5)

    w = modify_workspace([Moving()], (3.0, 3.0), (-3.0, -3.0), t=1.0, budget=BUDGET)
    assert w.obstacles[0].polygon.contains(shapely.Point(1.0, 0.0))
    assert not w.obstacles[0].polygon.contains(shapely.Point(0.0, 0.0)) or \
        w.obstacles[0].polygon.area > circle((0, 0), 0.8).area


def test_bad_input():
    obs = static_obstacles()
    with pytest.raises(InvalidParameterError, match="gamma"):
        modify_workspace(obs, (0, -2), (2, 2), gamma=1.5)
    with pytest.raises(InvalidParameterError, match="rho0"):
        modify_workspace(obs, (0, -2), (2, 2), rho0=-1.0)
    with pytest.raises(InvalidParameterError, match="p0_fraction"):
        modify_workspace(obs, (0, -2), (2, 2), p0_fraction=0.0)
    for bad in (-0.1, 1.5, "0.2"):
        with pytest.raises(InvalidParameterError, match="sliver_fraction"):
            modify_workspace(obs, (0, -2), (2, 2), sliver_fraction=bad)
    with pytest.raises(InvalidParameterError, match="goal"):
        modify_workspace(obs, (0, -2), (np.nan, 2))
    with pytest.raises(InvalidObstacleError, match=r"obstacles\[1\]"):
        modify_workspace([obs[0], "wall"], (0, -2), (2, 2))
    with pytest.raises(InvalidObstacleError, match="non-finite"):
        modify_workspace([shapely.Polygon([(0, 0), (1, 0), (np.inf, 1)])], (0, -2), (2, 2))


def test_inputs_not_mutated_and_deterministic():
    obs, p, goal = random_scene(7, n=12)
    wkb = [g.wkb for g in obs]
    w1 = modify_workspace(obs, p, goal, rng=np.random.default_rng(1), budget=BUDGET)
    w2 = modify_workspace(obs, p, goal, rng=np.random.default_rng(1), budget=BUDGET)
    assert [g.wkb for g in obs] == wkb
    assert w1.status == w2.status and len(w1.obstacles) == len(w2.obstacles)
    for a, b in zip(w1.obstacles, w2.obstacles, strict=True):
        assert a.polygon.equals_exact(b.polygon, 0.0) and np.array_equal(a.xr, b.xr)


@pytest.mark.parametrize("seed", range(1000, 1150))
def test_random_scenes(seed):
    obs, p, goal = random_scene(seed, size=10.0 if seed % 3 else 6.0)  # denser every third
    try:
        w = modify_workspace(obs, p, goal, budget=BUDGET)
    except RobotInCollisionError:
        d = shapely.distance(shapely.union_all(obs), shapely.Point(p))
        assert d < 0.3 / 64 * 1.01 + 1e-9
        return
    check_references(w, obs, p, goal)
    assert math.isfinite(w.rho) and 0.3 / 64 <= w.rho <= 0.3


def test_unchanged_clusters_are_reused_from_the_previous_step():
    obs = static_obstacles([circle((8.0, 8.0), 0.6)])  # the U cluster and a far circle
    p, goal = (0.0, -2.0), (2.0, 2.0)
    w1 = modify_workspace(obs, p, goal, budget=BUDGET)
    assert w1.status == "complete" and len(w1.obstacles) == 2
    moved = [*obs[:5], shapely.affinity.translate(obs[5], 0.5, 0.0)]  # only the circle moves
    w2 = modify_workspace(moved, p, goal, previous=w1, budget=BUDGET)
    assert w2.status == "complete"
    check_references(w2, moved, p, goal)
    by_members = {o.members: o for o in w1.obstacles}
    u1, u2 = by_members[(0, 1, 2, 3, 4)], w2.obstacles[0]
    assert u2.members == (0, 1, 2, 3, 4)
    assert u2.polygon is u1.polygon and np.array_equal(u2.xr, u1.xr)  # from the cache
    assert w2.obstacles[1].polygon.contains(shapely.Point(8.5, 8.0))
    # unchanged inputs keep their dilation object; the moved one is buffered afresh
    assert all(a is b for a, b in zip(w1.dilated[:5], w2.dilated[:5], strict=True))
    assert w2.dilated[5] is not w1.dilated[5]


def test_cached_cluster_is_rejected_when_rg_falls_inside_it():
    obs = static_obstacles()
    p = (0.0, -2.0)
    w1 = modify_workspace(obs, p, (6.0, 6.0), budget=BUDGET)
    old = w1.obstacles[0]
    assert old.polygon.contains(shapely.Point(2.0, 2.0))  # the U's pocket is inside it
    w2 = modify_workspace(obs, p, (2.0, 2.0), previous=w1, budget=BUDGET)
    assert w2.status == "complete" and w2.obstacles[0].polygon is not old.polygon
    assert not w2.obstacles[0].polygon.contains(shapely.Point(2.0, 2.0))
    check_references(w2, obs, p, (2.0, 2.0))


@pytest.mark.parametrize("seed", range(40))
def test_chained_steps_with_moving_obstacles_stay_valid(seed):
    """A closed-loop-like sequence: obstacles drift, the robot moves, each step gets the last
    world as ``previous`` (dilation and cluster caches, reuse); every world must be valid and
    the fallback of a tiny budget must not poison the next step."""
    rng = np.random.default_rng(seed)
    obs, p, goal = random_scene(2000 + seed)
    vel = rng.uniform(-0.15, 0.15, (len(obs), 2)) * (rng.uniform(size=len(obs)) < 0.4)[:, None]
    prev = None
    for k in range(6):
        cur = [shapely.affinity.translate(o, *(k * v)) for o, v in zip(obs, vel, strict=True)]
        q = np.asarray(p) + 0.05 * k * (np.asarray(goal) - p) / (1e-9 + np.linalg.norm(goal - p))
        if shapely.distance(shapely.union_all(cur), shapely.Point(q)) < 0.05:
            break
        budget = 1e-7 if k == 2 else BUDGET
        try:
            w = modify_workspace(cur, q, goal, previous=prev, budget=budget)
        except RobotInCollisionError:
            break
        if k == 2:
            assert w.status in ("fallback", "reused")
        check_references(w, cur, q, goal)
        prev = w


def test_goal_inside_a_multipolygon_part_is_projected():
    """A MultiPolygon obstacle with the goal inside one part: rg is projected out of it (the
    escape radius is measured to the parts' boundaries, not to a missing exterior ring)."""
    two = conservative_buffer(shapely.MultiPolygon([shapely.box(4, 0, 5, 1),
                                                    shapely.box(6, 0, 7, 1)]), 0.25)
    w = modify_workspace([two], (2.0, 0.5), (4.5, 0.5), budget=BUDGET)
    assert w.goal_projected and w.status == "complete"
    assert not shapely.intersects(w.dilated[0], shapely.Point(w.rg))
    assert float(shapely.distance(w.dilated[0], shapely.Point(w.rg))) < 0.01
    assert_valid_world(w)


@pytest.mark.parametrize("seed", range(60))
def test_every_star_world_packs_for_the_field(seed):
    """Whatever modify_workspace returns (complete, reused, fallback; sparse and dense random
    scenes) the guiding field accepts: pack_world raises on any obstacle that is not strictly
    starshaped w.r.t. its xr by the one shared predicate."""
    obs, p, goal = random_scene(5000 + seed, n=int(3 + seed % 20), size=6.0 + seed % 7)
    prev = None
    for budget in (BUDGET, 1e-7, BUDGET):
        try:
            w = modify_workspace(obs, p, goal, budget=budget, previous=prev)
        except RobotInCollisionError:
            return
        pw = pack_world(w)
        assert pw.n == len(w.obstacles)
        for k in range(pw.n):  # each ring's vertex angles increase by one turn
            a = pw.ang[pw.off[k]:pw.off[k + 1]]
            assert np.all(np.diff(a) > 0) and abs(a[-1] - a[0] - 2 * np.pi) < 1e-9
        prev = w
        p = p + 0.02


def test_reuse_index_follows_the_obstacles():
    """The reuse index (prepared polygons, STRtree) is built once per obstacles tuple and
    rebuilt, not reused stale, for a world replaced with other obstacles."""
    from dataclasses import replace

    obs = static_obstacles()
    p, goal = (0.0, -2.0), (2.0, 2.0)
    w1 = modify_workspace(obs, p, goal, budget=BUDGET)
    _, tree, _ = w1.polygon_index()
    assert w1.polygon_index()[1] is tree  # cached
    w2 = modify_workspace(obs, (0.01, -2.0), goal, previous=w1, budget=BUDGET)
    assert w2.status == "reused" and w2.polygon_index()[1] is tree
    far = replace(w1, obstacles=(replace(w1.obstacles[0], polygon=circle((20.0, 20.0), 1.0),
                                         xr=np.array([20.0, 20.0])),),
                  dilated=(), dilated_keys=())  # nothing known covered: containment is tested
    polys_f, tree_f, xr_f = far.polygon_index()
    assert tree_f is not tree and polys_f[0].equals(far.obstacles[0].polygon)
    assert shapely.get_coordinates(xr_f).tolist() == [[20.0, 20.0]]
    # the far world contains none of the obstacles: it must not be reused
    w3 = modify_workspace(obs, p, goal, previous=far, budget=BUDGET)
    assert w3.status == "complete"
    assert_valid_world(w3)


@pytest.mark.parametrize("seed", range(6))
def test_convex_minkowski_dilation_is_conservative(seed):
    """conservative_buffer(method="auto") on convex inputs (hulls of random points, circle and
    ellipse polygons, in both orientations) contains the exact sum A + B(0, r): every point
    v + r u (v a vertex, u a unit vector) and the 64-segment inscribed buffer; it stays within
    R = r / cos(3 pi / 32) of A; non-convex inputs get exactly the GEOS buffer."""
    from tunnelqp.geometry.buffer import outer_radius_factor

    rng = np.random.default_rng(seed)
    geoms = []
    for _ in range(12):
        c = rng.uniform(-5, 5, 2)
        kind = int(rng.integers(3))
        if kind == 0:
            g = shapely.MultiPoint(c + rng.normal(size=(int(rng.integers(3, 30)), 2))).convex_hull
        elif kind == 1:
            g = shapely.Point(c).buffer(rng.uniform(0.05, 2.0), quad_segs=int(rng.integers(1, 9)))
        else:
            g = shapely.affinity.rotate(shapely.affinity.scale(
                shapely.Point(c).buffer(1.0), rng.uniform(0.1, 2), rng.uniform(0.1, 2)),
                rng.uniform(0, 180))
        if rng.random() < 0.5:
            g = shapely.Polygon(g.exterior.coords[::-1])
        geoms.append(g)
    concave = shapely.Polygon([(0, 0), (3, 0), (1.5, 0.4), (3, 3), (0, 3)])
    geoms.append(concave)
    arr = np.array(geoms, dtype=object)
    r = float(rng.uniform(0.01, 1.0))
    out = conservative_buffer(arr, r, method="auto")
    assert shapely.is_valid(out).all()
    assert out[-1].equals_exact(conservative_buffer(concave, r), 0.0)
    u = np.stack([np.cos(np.linspace(0, 2 * np.pi, 721)), np.sin(np.linspace(0, 2 * np.pi, 721))],
                 axis=1)
    R = r * outer_radius_factor()
    for g, d in zip(geoms, out, strict=True):
        V = shapely.get_coordinates(g)
        P = (V[:, None, :] + r * u[None, :, :]).reshape(-1, 2)
        assert shapely.contains_xy(d, P[:, 0], P[:, 1]).all() or \
            shapely.covers(d, shapely.points(P)).all()
        assert shapely.difference(shapely.buffer(g, r, quad_segs=64), d).area <= 1e-12 * d.area
        assert shapely.distance(g, shapely.points(shapely.get_coordinates(d))).max() <= R * (
            1 + 1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_round_nonconvex_dilation_is_conservative(seed):
    """conservative_buffer(method="auto") on non-convex polygons that are already round (random
    U, L and star shapes buffered with round joins) uses mitred joins: it contains the exact
    sum A + B(0, r) (the 64-segment inscribed buffer) and no vertex lies beyond
    R = r / cos(3 pi / 32), with fewer vertices than the round buffer."""
    from tunnelqp.geometry.buffer import outer_radius_factor

    rng = np.random.default_rng(seed)
    geoms = []
    for _ in range(8):
        w, h, t = rng.uniform(0.8, 2.0), rng.uniform(0.8, 2.0), rng.uniform(0.15, 0.35)
        U = shapely.Polygon([(0, 0), (w, 0), (w, h), (w - t, h), (w - t, t), (t, t), (t, h),
                             (0, h)])
        U = shapely.affinity.rotate(U, rng.uniform(0, 360), origin=(0, 0))
        geoms.append(conservative_buffer(U, float(rng.uniform(0.05, 0.3))))
    arr = np.array(geoms, dtype=object)
    r = float(rng.uniform(0.05, 0.6))
    out = conservative_buffer(arr, r, method="auto")
    R = r * outer_radius_factor()
    assert shapely.is_valid(out).all()
    for g, d in zip(geoms, out, strict=True):
        assert shapely.difference(shapely.buffer(g, r, quad_segs=64), d).area <= 1e-12 * d.area
        assert shapely.distance(g, shapely.points(shapely.get_coordinates(d))).max() <= R * (
            1 + 1e-9)
    assert shapely.get_num_coordinates(out).sum() < shapely.get_num_coordinates(
        conservative_buffer(arr, r)).sum()


def test_caller_owned_cache_gives_the_worlds_of_previous_only():
    """A WorldCache passed as cache= holds what previous= carries: step by step the worlds are
    the same (same obstacles, reference points, statuses) with and without it, and the cache's
    dilations are the last step's."""
    from tunnelqp.world import WorldCache

    base = static_obstacles()
    cache = WorldCache()
    prev_a = prev_b = None
    for k in range(6):
        moved = [shapely.affinity.translate(g, 0.03 * k, 0.0) if i == 0 else g
                 for i, g in enumerate(base)]
        p, goal = (0.0, -2.0 + 0.05 * k), (2.0, 2.0)
        a = modify_workspace(moved, p, goal, budget=1.0, previous=prev_a)
        b = modify_workspace(moved, p, goal, budget=1.0, previous=prev_b, cache=cache)
        assert a.status == b.status and a.rho == b.rho
        assert len(a.obstacles) == len(b.obstacles)
        for oa, ob in zip(a.obstacles, b.obstacles, strict=True):
            assert oa.members == ob.members and np.array_equal(oa.xr, ob.xr)
            assert oa.polygon.equals_exact(ob.polygon, 0.0)
        # this call's dilations (every rho tried) and none of an earlier input
        assert set(b.dilated_keys) <= set(cache.dilation)
        assert {k[0] for k in cache.dilation} == {k[0] for k in b.dilated_keys}
        prev_a, prev_b = a, b
    stale = dict(cache.cluster)
    w = modify_workspace(base, (0.0, -2.0), (2.0, 2.0), budget=1.0, previous=None, cache=cache)
    # previous=None starts afresh: the cache now holds this world's entries only
    assert {k[0] for k in cache.dilation} == {k[0] for k in w.dilated_keys}
    assert cache.cluster is w.cluster_cache
    assert stale and w.status == "complete"


def test_identity_keys_reused_for_the_same_objects_only():
    """A step whose static obstacles are the same objects and whose moving one is new takes
    the static ones' keys from the last call and computes the new one's: the keys equal a
    fresh computation (so no entry can stand for a different geometry)."""
    from tunnelqp.world import WorldCache
    from tunnelqp.world.workspace import _geometry_keys

    base = static_obstacles()
    cache = WorldCache()
    w = None
    for k in range(4):
        moved = [shapely.affinity.translate(g, 0.03 * k, 0.0) if i == 0 else g
                 for i, g in enumerate(base)]
        w = modify_workspace(moved, (0.0, -2.0 + 0.01 * k), (2.0, 2.0), budget=1.0,
                             cache=cache, previous=w)
        geoms, keys = cache.keys
        assert all(a is b for a, b in zip(geoms, moved, strict=True))
        assert keys == _geometry_keys(np.array(moved, dtype=object))


def test_geometry_keys_of_one_item_equal_those_of_a_batch():
    """The one-geometry path (a moving obstacle among known ones) gives the key the batch
    gives, for every kind of input; equal keys only for equal geometries."""
    from tunnelqp.world.workspace import _geometry_keys

    ring = shapely.box(0, 0, 3, 3).difference(shapely.box(1, 1, 2, 2))
    geoms = np.array([shapely.box(0, 0, 1, 1), ring,
                      shapely.MultiPolygon([shapely.box(5, 5, 6, 6), shapely.box(7, 7, 8, 8)]),
                      shapely.Polygon([(0, 0, 1), (1, 0, 1), (1, 1, 1)]),
                      shapely.Point(3, 3).buffer(1.0), shapely.box(0, 0, 1, 1).reverse()],
                     dtype=object)
    batch = _geometry_keys(geoms)
    assert [_geometry_keys(geoms[i:i + 1])[0] for i in range(len(geoms))] == batch
    assert len(set(batch)) == len(batch)
    assert _geometry_keys(np.array([shapely.box(0, 0, 1, 1)], dtype=object))[0] == batch[0]


def test_old_module_names_still_export_their_public_names():
    import tunnelqp.centre
    import tunnelqp.geometry
    import tunnelqp.starworld
    import tunnelqp.workspace

    for mod in (tunnelqp.starworld, tunnelqp.centre, tunnelqp.workspace, tunnelqp.geometry):
        for name in mod.__all__:
            assert getattr(mod, name) is not None, (mod.__name__, name)
    assert tunnelqp.starworld.StarWorld is tunnelqp.world.StarWorld
    assert tunnelqp.workspace.modify_workspace is modify_workspace


# ---------------------------------------------------------------------------------------------
# incremental updates and the anytime workspace stage
# ---------------------------------------------------------------------------------------------


def _few_moving(seed: int, n: int = 45, movers: int = 3):
    """A sparse scene of n obstacles (many static) of which ``movers`` drift."""
    rng = np.random.default_rng(seed)
    obs, p, goal = random_scene(5000 + seed, n=n, size=30.0)
    vel = np.zeros((n, 2))
    vel[rng.choice(n, movers, replace=False)] = rng.uniform(-0.2, 0.2, (movers, 2))
    return obs, p, goal, vel


@pytest.mark.parametrize("seed", range(4))
def test_incremental_updates_are_valid_and_reuse_the_static_clusters(seed):
    """Steps with a few moving obstacles among many static ones, with the caller's cache:
    each incremental world has every property a from-scratch build of the same step has
    (disjoint, strictly starshaped, contains the obstacles, r0/rg outside), and clusters of
    static obstacles keep their star obstacles (the same polygon objects) step after step."""
    from tunnelqp.world import WorldCache
    obs, p, goal, vel = _few_moving(seed)
    moving = {int(i) for i in np.flatnonzero(np.abs(vel).sum(axis=1))}
    cache, prev = WorldCache(), None
    kept = total = 0
    for k in range(5):
        cur = [shapely.affinity.translate(o, *(k * v)) for o, v in zip(obs, vel, strict=True)]
        if shapely.distance(shapely.union_all(cur), shapely.Point(p)) < 0.4:
            break
        w = modify_workspace(cur, p, goal, previous=prev, cache=cache, budget=BUDGET)
        scratch = modify_workspace(cur, p, goal, budget=BUDGET)
        assert w.status != "fallback" and scratch.status == "complete", (w.reason,
                                                                         scratch.reason)
        check_references(w, cur, p, goal)
        check_references(scratch, cur, p, goal)
        assert w.rho == scratch.rho
        if prev is not None and w.status == "complete":
            before = {o.members: o.polygon for o in prev.obstacles}
            for o in w.obstacles:
                if not moving & set(o.members) and o.members in before:
                    total += 1
                    kept += o.polygon is before[o.members] or o.polygon.equals(
                        before[o.members])
        prev = w
    assert total == 0 or kept >= 0.8 * total, (kept, total)


def test_fallback_out_of_time_is_reported_and_its_pieces_are_cached():
    """A budget too small for anything: the world is a fallback with ``over_budget``, safe
    (contains the obstacles, r0/rg free, at most the convex hulls of some obstacles blocked);
    the next step with the same obstacles takes every piece from the cache (same polygon
    objects) and still reports the overrun."""
    from tunnelqp.world import WorldCache
    obs, p, goal = random_scene(77, n=30, size=20.0)
    cache = WorldCache()
    w0 = modify_workspace(obs, p, goal, budget=1e-7, cache=cache)
    check_references(w0, obs, p, goal)
    # past the deadline a first chunk of 16 obstacles is dilated exactly (and cached), the
    # others by their hulls; the next call dilates the rest exactly
    w1 = modify_workspace(obs, p, goal, previous=w0, budget=1e-7, cache=cache)
    assert all(len(k) == 2 for k in w1.dilated_keys)
    assert w1.status == "fallback" and w1.over_budget and "budget" in w1.reason
    check_references(w1, obs, p, goal)
    # with time for it (no deadline), the fallback decomposes; its pieces are cached
    from tunnelqp.world import fallback_star_world
    full = fallback_star_world(w1.dilated, w1.r0, w1.rg, keys=w1.dilated_keys,
                               pieces=cache.pieces, reason="no deadline")
    assert not full.over_budget
    assert_valid_world(full, w1.dilated)
    assert all(k in cache.pieces for k in w1.dilated_keys)
    w3 = modify_workspace(obs, p + 0.001, goal, previous=w1, budget=1e-7, cache=cache)
    assert w3.status == "fallback" and w3.over_budget
    check_references(w3, obs, p + 0.001, goal)
    same = {id(o.polygon) for o in full.obstacles}
    assert all(id(o.polygon) in same for o in w3.obstacles)


def test_world_within_budget_is_not_over_budget():
    obs, p, goal = random_scene(5, n=6)
    w = modify_workspace(obs, p, goal, budget=BUDGET)
    assert w.status == "complete" and not w.over_budget
    w2 = modify_workspace(obs, p + 0.001, goal, previous=w, budget=BUDGET)
    assert w2.status == "reused" and not w2.over_budget


@pytest.mark.parametrize("family", ["crowd", "rooms", "dynamic"])
def test_connectivity_with_carried_unions_equals_the_full_union(family):
    """``separated_cached`` carried from step to step (the moving obstacles united with the cached
    union of the unchanged ones, the segment and free-ray shortcuts, the cached faces) gives
    the answer of the union of all obstacles at every step of seeded moving scenes, for fixed
    free point pairs; and the carried union is used."""
    from tunnelqp.geometry.buffer import conservative_buffer
    from tunnelqp.scenes import random_scene
    from tunnelqp.world.route import separated_cached

    rng = np.random.default_rng(5)
    carried = 0
    for seed in range(3):
        sc = random_scene(family, "unicycle", seed)
        first = np.array([o.dilate(sc.robot.radius).at(0.0) for o in sc.obstacles],
                         dtype=object)
        box = shapely.bounds(first)
        lo, hi = box[:, :2].min(axis=0), box[:, 2:].max(axis=0)
        pairs = [rng.uniform(lo, hi, size=(2, 2)) for _ in range(6)]
        # and a point of every bounded face at t = 0 (with a random one): a pair that needs
        # the union (a point in the unbounded face decides by a free ray alone)
        U0 = shapely.union_all(conservative_buffer(first, 0.3, method="auto"))
        pairs += [np.array([shapely.get_coordinates(shapely.point_on_surface(
            shapely.Polygon(r)))[0], rng.uniform(lo, hi)])
            for part in shapely.get_parts(U0) for r in part.interiors]
        caches = [{} for _ in pairs]
        for t in np.arange(0.0, 6.0, 0.4):
            base = np.array([o.dilate(sc.robot.radius).at(t) for o in sc.obstacles],
                            dtype=object)
            dil = conservative_buffer(base, 0.3, method="auto")
            keys = tuple((shapely.to_wkb(g), 0.3) for g in base)
            U = shapely.union_all(dil)
            faces = [shapely.Polygon(r) for part in shapely.get_parts(U)
                     for r in part.interiors]
            for k, (a, b) in enumerate(pairs):
                if shapely.contains_xy(U, *a) or shapely.contains_xy(U, *b):
                    continue
                ref = any(shapely.contains_xy(h, *a) != shapely.contains_xy(h, *b)
                          for h in faces)
                new: dict = {}
                assert separated_cached(dil, a, b, keys, caches[k], new) == ref, (seed, t, a, b)
                carried += sum(1 for key, v in new.items() if key[0] == "union"
                               and len(key) > 1 and key in caches[k] and v is not None)
                caches[k] = new
    if family != "crowd":  # (every pedestrian of a crowd moves: nothing to carry)
        assert carried > 0


def test_unbounded_face_only_for_points_outside_every_hole():
    """A free point that ``unbounded_face`` places in the unbounded face lies in no bounded
    face (hole) of the union; most free points of the seeded scenes are decided so."""
    from tunnelqp.geometry.buffer import conservative_buffer
    from tunnelqp.scenes import random_scene
    from tunnelqp.world.route import unbounded_face

    rng = np.random.default_rng(11)
    decided = free = 0
    for family in ("rooms", "dynamic", "clutter"):
        for seed in range(3):
            sc = random_scene(family, "unicycle", seed)
            base = np.array([o.dilate(sc.robot.radius).at(0.0) for o in sc.obstacles],
                            dtype=object)
            dil = conservative_buffer(base, 0.3, method="auto")
            U = shapely.union_all(dil)
            holes = [shapely.Polygon(r) for part in shapely.get_parts(U) for r in part.interiors]
            box = shapely.bounds(dil)
            lo, hi = box[:, :2].min(axis=0) - 1.0, box[:, 2:].max(axis=0) + 1.0
            for q in rng.uniform(lo, hi, size=(60, 2)):
                if shapely.intersects(U, shapely.Point(q)):
                    continue
                free += 1
                if unbounded_face(dil, q):
                    decided += 1
                    assert not any(shapely.contains_xy(h, *q) for h in holes), (family, seed, q)
    assert decided > 0.5 * free


def _snapshot(sc, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A scene's obstacles at ``t`` dilated by the robot radius, and the corners (lo, hi) of
    their common bounding box (where test points are drawn)."""
    base = np.array([o.dilate(sc.robot.radius).at(t) for o in sc.obstacles], dtype=object)
    box = shapely.bounds(base)
    return base, box[:, :2].min(axis=0), box[:, 2:].max(axis=0)


@pytest.mark.parametrize("family", ["narrow", "dynamic"])
def test_sliver_test_with_carried_covers_equals_the_formula(family):
    """``thin_at`` with the covers carried from step to step (keyed on the near obstacles'
    dilation keys) and its witness points gives the answer of the plain formula (the union of
    the near obstacles buffered by kappa rho covers GEOS's ball) at every step of seeded moving
    scenes, for points all over the scene (inside obstacles too, so both answers occur); and
    carried covers are used."""
    from tunnelqp.geometry.buffer import DEFAULT_QUAD_SEGS
    from tunnelqp.scenes import random_scene as family_scene

    rng = np.random.default_rng(7)
    answers = {True: 0, False: 0}
    carried = 0
    for seed in range(1):
        sc = family_scene(family, "unicycle", seed)
        old: dict = {}
        for t in np.arange(0.0, 4.0, 0.8):
            base, lo, hi = _snapshot(sc, t)
            new: dict = {}
            for rho in (0.3, 0.075):
                dil = conservative_buffer(base, rho, method="auto")
                keys = tuple((shapely.to_wkb(g), rho) for g in base)
                for q in rng.uniform(lo, hi, size=(25, 2)):
                    d = shapely.distance(dil, shapely.Point(q))
                    near = dil[d < (1.0 + SLIVER_FRACTION) * rho]
                    ref = (d.min() < SLIVER_FRACTION * rho and bool(shapely.covers(
                        shapely.union_all(shapely.buffer(near, SLIVER_FRACTION * rho,
                                                         quad_segs=2)),
                        shapely.buffer(shapely.Point(q), rho, quad_segs=DEFAULT_QUAD_SEGS))))
                    had = set(new)
                    got = thin_at(dil, q, rho, keys=keys, old=old, new=new)
                    assert got == ref == thin_at(dil, q, rho), (seed, t, rho, q)
                    answers[ref] += 1
                    carried += sum(1 for k in set(new) - had if k in old)
            old = new
    assert answers[True] > 0 and answers[False] > 0 and carried > 0


@pytest.mark.parametrize("scene", ["rooms", "clutter", "random100"])
def test_connectivity_carried_along_moving_points_equals_the_full_union(scene):
    """``separated_cached`` for points that move among static obstacles (a robot's r0 walking, and
    sliding along boundaries at the margin, as a projected r0 does; the goal reference fixed
    or jumping), with the last call's certificate carried (components that did not separate
    the last points, joined to the new ones by a free segment or ``joined_near``; for
    components of more than ``LOCAL_UNION`` members) gives the answer of the union of all
    obstacles at every step; in the 100-obstacle scene the carry and the local test are
    used."""
    from tunnelqp.benchmark import random_static_scene
    from tunnelqp.geometry.buffer import conservative_buffer
    from tunnelqp.robots import Unicycle
    from tunnelqp.scenes import random_scene
    from tunnelqp.world import route
    from tunnelqp.world.route import separated_cached

    rng = np.random.default_rng(7)
    if scene == "random100":
        obstacles, _, _ = random_static_scene(100, np.random.default_rng(0))
        radius, seeds = Unicycle(0.25).radius, [None]
    else:
        radius, seeds = 0.25, range(3)
    calls = {"carried": 0, "joined_near": 0, "apart": 0, "joined": 0}

    joined = route.joined_near

    def counted(*a):  # the connectivity test's own call, counted
        calls["joined_near"] += 1
        return joined(*a)

    route.joined_near = counted
    try:
        for seed in seeds:
            if seed is not None:
                obstacles = random_scene(scene, "unicycle", seed).obstacles
            base = np.array([o.dilate(radius).at(0.0) for o in obstacles], dtype=object)
            dil = conservative_buffer(base, 0.3, method="auto")
            keys = tuple((shapely.to_wkb(g), 0.3) for g in base)
            U = shapely.union_all(dil)
            faces = [shapely.Polygon(r) for part in shapely.get_parts(U) for r in part.interiors]
            shell = shapely.boundary(shapely.buffer(U, 1e-4, quad_segs=8))
            box = shapely.bounds(dil)
            lo, hi = box[:, :2].min(axis=0), box[:, 2:].max(axis=0)

            def free(q, U=U, shell=shell):
                if shapely.contains_xy(U, *q) or shapely.distance(U, shapely.Point(q)) < 5e-5:
                    q = np.asarray(shapely.shortest_line(shell, shapely.Point(q)).coords[0])
                return q if not shapely.intersects_xy(U, *q) else None

            for _walk in range(3):
                a = b = None
                while a is None:
                    a = free(rng.uniform(lo, hi))
                while b is None:
                    b = free(rng.uniform(lo, hi))
                old: dict = {}
                for _ in range(40):
                    step = rng.uniform(0.05, 0.3) * np.array([np.cos(th := rng.uniform(
                        0, 2 * np.pi)), np.sin(th)])
                    q = free(a + step)
                    a = q if q is not None else a
                    if rng.uniform() < 0.1:
                        q = free(rng.uniform(lo, hi))
                        b = q if q is not None else b
                    ref = any(shapely.contains_xy(h, *a) != shapely.contains_xy(h, *b)
                              for h in faces)
                    new: dict = {}
                    calls["carried"] += int(any(k[0] == "last" for k in old))
                    calls["apart" if ref else "joined"] += 1
                    assert separated_cached(dil, a, b, keys, old, new) == ref, (seed, a, b)
                    old = new
    finally:
        route.joined_near = joined
    assert calls["apart"] > 0 and calls["joined"] > 0
    if scene == "random100":  # components of more than LOCAL_UNION members: carried
        assert calls["carried"] > 0 and calls["joined_near"] > 0


def test_connectivity_with_pedestrians_on_cached_walls_equals_the_full_union():
    """``separated_cached`` along rooms episodes' times, several clearances per step as the
    clearance search descends: the walls' union is kept across steps by their keys at each
    clearance, and a moving obstacle that leans on the walls is decided without the union
    with them (the walls' own faces, then Janiszewski with the moved polygons: ``route.
    moved_apart``), and no free rays are cast from a point in a cached face of some of them —
    both answers met that way, every answer the union of all obstacles'."""
    from tunnelqp.geometry.buffer import conservative_buffer
    from tunnelqp.scenes import random_scene
    from tunnelqp.world import route
    from tunnelqp.world.route import separated, separated_cached

    rng = np.random.default_rng(3)
    decided = {True: 0, False: 0, None: 0}
    original = route.moved_apart

    def counted(*a):
        got = original(*a)
        decided[got] += 1
        return got

    enclosed = route._enclosed
    skipped = {"rays": 0}

    def counted_enclosed(*a):
        got = enclosed(*a)
        skipped["rays"] += int(got)
        return got

    route.moved_apart = counted
    route._enclosed = counted_enclosed
    answers = {True: 0, False: 0}
    try:
        for seed in (12, 28, 29):
            sc = random_scene("rooms", "unicycle", seed)
            old: dict = {}
            for t in np.arange(0.0, 12.0, 0.4):
                base, lo, hi = _snapshot(sc, t)
                new: dict = {}
                for rho in (0.3, 0.15, 0.075):
                    dil = conservative_buffer(base, rho, method="auto")
                    keys = tuple((shapely.to_wkb(g), rho) for g in base)
                    pts = []
                    while len(pts) < 2:
                        q = rng.uniform(lo, hi)
                        if not shapely.intersects(dil, shapely.Point(q)).any():
                            pts.append(q)
                    ref = separated(dil, *pts)
                    assert separated_cached(dil, *pts, keys, old, new) == ref, (seed, t, rho)
                    answers[ref] += 1
                old = new
    finally:
        route.moved_apart = original
        route._enclosed = enclosed
    assert answers[True] > 0 and answers[False] > 0
    assert decided[True] > 0 and decided[False] > 0
    assert skipped["rays"] > 0  # points in a cached face: no free rays cast


def test_moved_polygons_in_a_bounded_face_are_decided_in_that_face():
    """``route.moved_apart`` where Janiszewski's rule cannot decide (moved polygons that meet
    each other, or one that meets the walls in two pieces) and ``r0`` lies in a bounded face
    of the walls' union: ``face_split`` decides inside that face (its hole minus the islands
    and the moved polygons).  Every answer equals that of the union of all obstacles
    (``separated``); both answers occur, and only points in the unbounded face are left to
    the union."""
    from tunnelqp.geometry.buffer import conservative_buffer
    from tunnelqp.scenes import random_scene
    from tunnelqp.world.route import face_holes, face_split, moved_apart, separated

    rng = np.random.default_rng(5)
    counts = {True: 0, False: 0, None: 0, "in a hole": 0}
    for seed in (12, 28):
        base, lo, hi = _snapshot(random_scene("rooms", "unicycle", seed), 0.0)
        walls = conservative_buffer(base, 0.15, method="auto")
        union = shapely.union_all(walls)
        holes = face_holes(union)
        edge = shapely.get_coordinates(shapely.segmentize(shapely.boundary(union), 0.2))
        for _ in range(120):
            # a chain of 1-6 touching circles about a point near the walls
            c = edge[rng.integers(len(edge))] + rng.normal(0.0, 0.3, 2)
            k = int(rng.integers(1, 7))
            r = rng.uniform(0.2, 0.8)
            step = rng.normal(0.0, 1.0, 2)
            step *= 1.5 * r / np.hypot(*step)
            moved = np.array([shapely.Point(c + q * step).buffer(r, 8) for q in range(k)],
                             dtype=object)
            everything = np.array([*walls, *moved], dtype=object)
            # points near the chain (so that it may split their face) and anywhere
            pts = []
            while len(pts) < 2:
                q = c + rng.normal(0.0, 1.5, 2) if rng.uniform() < 0.7 else rng.uniform(lo, hi)
                if not shapely.intersects(everything, shapely.Point(q)).any():
                    pts.append(q)
            ref = separated(everything, *pts)
            if separated(walls, *pts):
                continue  # the walls alone decide (moved_apart's first answer)
            got = face_split(*pts, moved, union, holes)
            assert got is None or got == ref, (seed, pts)
            assert moved_apart(everything, *pts, moved, union, ("union", seed), {},
                               {("faces", seed): holes}) in (None, ref)
            counts[got] += 1
            counts["in a hole"] += int(shapely.contains_xy(holes, *pts[0]).any())
    assert counts[True] > 5 and counts[False] > 5
    assert counts[True] + counts[False] == counts["in a hole"]

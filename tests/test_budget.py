"""The workspace stage's budget shares (issue 14): a budget that is hit degrades to a certified
world and a safe input, and says so; where it is not hit nothing changes."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
import shapely.affinity
from test_starworld import assert_valid_world

from tunnelqp.benchmark import random_static_scene
from tunnelqp.controller import TunnelController
from tunnelqp.robots import Omnidirectional
from tunnelqp.scenarios import Scenario
from tunnelqp.simulation import simulate
from tunnelqp.world import WorldCache, fallback_star_world, modify_workspace
from tunnelqp.world.fallback import EXACT_QUOTA
from tunnelqp.world.route import VISIBILITY_TOLERANCE, ShrunkObstacles, route_waypoint

RADIUS = 0.25


def _dense_scene(n: int = 100, seed: int = 0):
    obstacles, start, goal = random_static_scene(n, np.random.default_rng(seed))
    dilated = [o.dilate(RADIUS).at(0.0) for o in obstacles]
    return obstacles, dilated, start, goal


def _fine(polys, rho):
    """O + B(0, rho) from inside (GEOS's inscribed arcs): every dilation must cover it."""
    return shapely.buffer(np.asarray(polys, dtype=object), rho, quad_segs=64)


def test_spent_budget_gives_a_certified_world_and_says_why():
    """100 obstacles with a budget that runs out at once: every stage takes its cheap
    certified branch (hull dilations away from robot and goal, no connectivity search, the
    fallback's hulls where a concave obstacle is left); the world still contains every
    rho-dilated obstacle, r0 and rg are free, and the reason names each degradation."""
    _, dil, start, _ = _dense_scene()
    # a goal among the obstacles: the ones near it keep their exact dilations
    rng = np.random.default_rng(1)
    q = rng.uniform(2.0, 14.0, (500, 2))
    _, d = shapely.STRtree(dil).query_nearest(shapely.points(q), return_distance=True,
                                              all_matches=False)
    goal = q[np.flatnonzero((0.35 < d) & (d < 0.5))[0]]
    w = modify_workspace(dil, start, goal, budget=1e-9, cache=WorldCache())
    assert w.status == "fallback" and w.over_budget
    for what in ("exceeded before cluster-and-starify", "dilated by their convex hulls",
                 "connectivity of r0 and rg not tested"):
        assert what in w.reason, w.reason
    hulled = np.array([len(k) == 3 for k in w.dilated_keys])
    assert 0 < hulled.sum() < len(dil)
    # the dilations contain O + B(0, rho); the hull-dilated ones keep away from robot and goal
    assert shapely.covers(np.asarray(w.dilated, dtype=object), _fine(dil, w.rho)).all()
    near = np.minimum(shapely.distance(np.asarray(w.dilated, dtype=object)[hulled],
                                       shapely.Point(start)),
                      shapely.distance(np.asarray(w.dilated, dtype=object)[hulled],
                                       shapely.Point(goal)))
    assert (near > w.rho).all()
    assert_valid_world(w)  # covers these dilations, F* = F^rho up to hulls, pieces starshaped


def test_budget_not_hit_changes_nothing():
    """With a budget that never runs out, the world is the exact one (no hull anywhere), and
    a step after a spent budget rebuilds it exactly (no hull dilation is cached or reused)."""
    _, dil, start, goal = _dense_scene(40, seed=3)
    cache = WorldCache()
    spent = modify_workspace(dil, start, goal, budget=1e-9, cache=cache)
    assert any(len(k) == 3 for k in spent.dilated_keys)
    again = modify_workspace(dil, start, goal, budget=10.0, previous=spent, cache=cache)
    fresh = modify_workspace(dil, start, goal, budget=10.0, cache=WorldCache())
    for w in (again, fresh):
        assert not w.over_budget and all(len(k) == 2 for k in w.dilated_keys)
        assert "budget" not in w.reason
    assert all(a.equals_exact(b, 0.0) for a, b in zip(again.dilated, fresh.dilated,
                                                      strict=True))
    assert again.status == fresh.status
    assert np.array_equal(again.r0, fresh.r0) and np.array_equal(again.rg, fresh.rg)


def test_fallback_past_its_deadline_hulls_all_but_a_quota_and_the_parts_around_r0_or_rg():
    """Past the deadline the first EXACT_QUOTA uncached concave obstacles get their exact
    pieces (cached), the others their hulls (not cached), except a U around r0 (its hull would
    swallow r0); the next call over budget continues with the next ones, so the exact world is
    reached after a few steps."""
    u = shapely.Polygon([(0, 0), (3, 0), (3, 3), (2, 3), (2, 1), (1, 1), (1, 3), (0, 3)])
    far = [shapely.affinity.translate(u, 8.0 + 4.0 * k, 0.0) for k in range(4)]
    r0, rg = np.array([1.5, 2.0]), np.array([5.5, 6.0])
    polys, keys = [*far, u], ["f0", "f1", "f2", "f3", "u"]
    pieces: dict = {}
    w = fallback_star_world(polys, r0, rg, keys=keys, pieces=pieces, deadline=0.0,
                            reason="no star world")
    assert EXACT_QUOTA == 2
    assert w.over_budget and "2 obstacle(s) replaced by their convex hulls" in w.reason
    assert sorted(pieces) == ["f0", "f1", "u"]  # the quota and the U; hulls are not cached
    for k in (2, 3):
        assert any(o.polygon.equals(shapely.convex_hull(far[k])) for o in w.obstacles)
    assert not shapely.intersects(w.polygons, shapely.Point(r0)).any()
    assert_valid_world(w, polys)
    again = fallback_star_world(polys, r0, rg, keys=keys, pieces=pieces, deadline=0.0,
                                reason="no star world")
    assert not again.over_budget and sorted(pieces) == sorted(keys)
    assert_valid_world(again, polys)


def test_shrunk_obstacles_answer_as_the_full_set():
    """The on-demand visibility polygons give every segment the answer of the full array of
    shrunk polygons, and carry their buffers over by key."""
    _, dil, start, goal = _dense_scene(50, seed=5)
    arr = np.asarray(dil, dtype=object)
    full = shapely.buffer(arr, -VISIBILITY_TOLERANCE * 0.3, quad_segs=2, join_style="mitre")
    keys = [f"k{i}" for i in range(len(arr))]
    lazy = ShrunkObstacles(arr, 0.3, keys, {})
    rng = np.random.default_rng(0)
    lo, hi = shapely.total_bounds(arr)[:2] - 1, shapely.total_bounds(arr)[2:] + 1
    for _ in range(200):
        a, b = rng.uniform(lo, hi), rng.uniform(lo, hi)
        seg = shapely.linestrings(np.stack([a, b]))
        assert lazy.misses(seg) == (not shapely.intersects(full, seg).any())
    assert 0 < len(lazy.made) <= len(arr)
    again = ShrunkObstacles(arr, 0.3, keys, lazy.made)
    assert again.done.sum() == len(lazy.made)
    assert all(g.equals_exact(full[i], 0.0) for i, g in enumerate(again.all()))
    # nothing to reuse and no search: no polygon is built at all
    idle = ShrunkObstacles(arr, 0.3)
    assert route_waypoint(arr, start, goal, 0.3, None, search=False, seen=idle) == (None, None)
    assert not idle.done.any()


def test_shrunk_obstacles_carry_every_clearance_of_the_current_obstacles_by_obstacle():
    """The memo of the visibility polygons is by obstacle: a call at another clearance keeps
    the last one's polygons of the current obstacles (and adds its own), a call after an
    obstacle changed drops that obstacle's entries at every clearance and reuses the others',
    and the caller's memo is left as it was."""
    _, dil, _, _ = _dense_scene(50, seed=5)
    arr = np.asarray(dil, dtype=object)
    names = [f"o{i}" for i in range(len(arr))]
    first = ShrunkObstacles(arr, 0.3, [(o, 0.3) for o in names], {})
    first.all()
    memo = first.made
    second = ShrunkObstacles(arr, 0.15, [(o, 0.15) for o in names], memo)
    assert not second.done.any()  # another clearance: other polygons
    second.all()
    assert all(len(memo[o]) == 1 for o in names)  # the caller's memo as it was
    assert set(second.made) == set(names) and all(len(second.made[o]) == 2 for o in names)
    moved = ["new", *names[1:]]
    third = ShrunkObstacles(arr, 0.3, [(o, 0.3) for o in moved], second.made)
    assert not third.done[0] and third.done[1:].all()
    assert set(third.made) == set(names[1:])
    assert all(third.polys[i] is first.polys[i] for i in range(1, len(arr)))


def test_route_offsets_are_the_direct_buffers_and_carry_over():
    """The route search's offset polygons (simplified, then mitre-buffered, per polygon its own
    tolerance and growth) are those of the direct vectorised call; the next call takes a
    polygon from the last call's entries only when its key, slot, tolerance and growth are
    the same, and carries only the entries of its own polygons."""
    _, dil, _, _ = _dense_scene(50, seed=5)
    arr = np.asarray(dil, dtype=object)
    keys = [f"k{i}" for i in range(len(arr))]
    rng = np.random.default_rng(1)
    t = rng.uniform(0.005, 0.03, len(arr))
    grow = t + rng.uniform(0.0, 0.15, len(arr))

    def direct(tt, gg):
        return shapely.buffer(shapely.simplify(arr, tt), gg, quad_segs=1, join_style="mitre")

    first = ShrunkObstacles(arr, 0.3, keys, {}, {})
    o1 = first.offsets(t, grow, 0.5)
    assert all(g.equals_exact(d, 0.0) for g, d in zip(o1, direct(t, grow), strict=True))
    assert len(first.offset_made) == len(arr)
    t2 = t.copy()
    t2[0] *= 0.5  # the robot came closer to obstacle 0: its tolerance changed
    keys2 = ["new", *keys[1:]]  # and obstacle 0 moved (a new key) in the call after
    second = ShrunkObstacles(arr, 0.3, keys, {}, first.offset_made)
    o2 = second.offsets(t2, grow, 0.5)
    assert all(o2[i] is o1[i] for i in range(1, len(arr))) and o2[0] is not o1[0]
    assert all(g.equals_exact(d, 0.0) for g, d in zip(o2, direct(t2, grow), strict=True))
    assert all(g is not h for g, h in zip(second.offsets(t2, grow, 0.1), o2, strict=True))
    third = ShrunkObstacles(arr, 0.3, keys2, {}, second.offset_made)
    assert set(third.offset_made) == set(keys[1:])  # (by obstacle: a string key is its own)
    o3 = third.offsets(t2, grow, 0.5)
    assert o3[0] is not o2[0] and all(o3[i] is o2[i] for i in range(1, len(arr)))


def test_controller_over_its_workspace_budget_stays_safe_and_reports_it():
    """A closed loop among 100 real obstacles whose workspace budget is always spent: every
    step reports the degraded world (status, over_budget, reason) and the stage overrun, and
    the robot never touches an obstacle."""
    obstacles, _, start, goal = _dense_scene()
    robot = Omnidirectional(RADIUS)
    sc = Scenario(name="dense", description="100 random obstacles", obstacles=tuple(obstacles),
                  robot=robot, x0=np.asarray(start, dtype=float), goal=np.asarray(goal),
                  dt=0.1, duration=1.0, bounds=np.array([[-2.0, -2.0], [20.0, 20.0]]))
    params = sc.controller_params().replace(workspace_budget=1e-6)
    with pytest.warns(RuntimeWarning, match="workspace stage"):
        ctrl = TunnelController(robot, params)
    res = simulate(sc, ctrl, keep_infos=True)
    assert not res.collisions and res.min_clearance > 0
    assert res.over_budget == len(res.inputs) > 0
    assert res.over_budget_by_stage()["workspace"] == len(res.inputs)
    for info in res.step_infos:
        assert "workspace" in info.over_budget
        assert info.world.over_budget and info.stages["workspace"].status == "fallback"
        assert "budget" in info.stages["workspace"].reason
    moved = np.hypot(*(res.states[-1][:2] - res.states[0][:2]))
    assert moved > 0.1  # a safe input that still drives, not only the stand-still


def test_bisection_kernel_gives_the_points_of_shapely_bisection():
    """The waypoint bisection in one kernel (``route.bisect_seen``, certain answers on the
    shrunk polygons' coordinates, shapely for the steps it cannot decide) ends at the very
    interval of the bisection with shapely's ``intersects`` at every step, for random legs
    among the shrunk polygons of a dense scene; most steps are decided in the kernel."""
    from tunnelqp.geometry.certain import loop_boxes
    from tunnelqp.world.route import WAYPOINT_BISECTIONS, bisect_seen

    _, dil, _, _ = _dense_scene(50, seed=5)
    arr = np.asarray(dil, dtype=object)
    shrunk = shapely.buffer(arr, -VISIBILITY_TOLERANCE * 0.3, quad_segs=2, join_style="mitre")
    xy = shapely.get_coordinates(shrunk)
    ends, boxes = loop_boxes(xy)
    rng = np.random.default_rng(2)
    lo_b, hi_b = shapely.total_bounds(arr)[:2], shapely.total_bounds(arr)[2:]

    def visible(p, q):
        return not shapely.intersects(shrunk, shapely.linestrings(np.stack([p, q]))).any()

    certain = 0
    for _ in range(150):
        r0, a = rng.uniform(lo_b, hi_b, (2, 2))
        b = a + rng.normal(0.0, 2.0, 2)
        lo, hi = 0.0, 1.0
        for _ in range(WAYPOINT_BISECTIONS):
            mid = 0.5 * (lo + hi)
            if visible(r0, a + mid * (b - a)):
                lo = mid
            else:
                hi = mid
        klo, khi, left = 0.0, 1.0, WAYPOINT_BISECTIONS
        while left:
            klo, khi, done = bisect_seen(xy, ends, boxes, *r0, *a, *b, klo, khi, left)
            certain += done
            left -= done
            if left:
                mid = 0.5 * (klo + khi)
                if visible(r0, a + mid * (b - a)):
                    klo = mid
                else:
                    khi = mid
                left -= 1
        assert (klo, khi) == (lo, hi)
        assert np.array_equal(a + klo * (b - a), a + lo * (b - a))
    assert certain > 0.8 * 150 * WAYPOINT_BISECTIONS


def test_route_search_with_carried_offsets_and_unions_is_the_fresh_search():
    """The route search of consecutive steps, its offset polygons and their connectivity data
    carried from step to step (``ShrunkObstacles`` ``offsets`` / ``offset_unions``, as the
    workspace carries them), finds the waypoint and route of a search from scratch: rooms
    episodes' obstacles at successive times (walls static, pedestrians moving), free r0 and
    rg drawn near the walls."""
    from tunnelqp.geometry.buffer import conservative_buffer
    from tunnelqp.scenes import random_scene

    rng = np.random.default_rng(4)
    searched = 0
    for seed in (12, 28):
        sc = random_scene("rooms", "unicycle", seed)
        memo: dict = {}
        offsets: dict = {}
        unions: dict = {}
        rg = None
        for t in np.arange(0.0, 6.0, 0.5):
            base = np.array([o.dilate(sc.robot.radius).at(t) for o in sc.obstacles],
                            dtype=object)
            rho = 0.3
            dil = conservative_buffer(base, rho, method="auto")
            keys = tuple((shapely.to_wkb(g), rho) for g in base)
            box = shapely.bounds(dil)
            lo, hi = box[:, :2].min(axis=0), box[:, 2:].max(axis=0)
            pts = []
            while len(pts) < (2 if rg is None else 1):
                q = rng.uniform(lo, hi)
                if not shapely.intersects(dil, shapely.Point(q)).any():
                    pts.append(q)
            r0 = pts[0]
            rg = pts[1] if rg is None else rg
            carried = ShrunkObstacles(dil, rho, keys, memo, offsets, unions)
            got = route_waypoint(dil, r0, rg, rho, seen=carried)
            ref = route_waypoint(dil, r0, rg, rho)
            for g, r in zip(got, ref, strict=True):
                assert (g is None and r is None) or np.array_equal(g, r), (seed, t)
            memo, offsets = carried.made, carried.offset_made
            if carried.unions_made:
                unions = carried.unions_made
                searched += 1
    assert searched > 3

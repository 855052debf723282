"""Tests of the star-worlds algorithms (tunnelqp.starworld).

The scene builders and :func:`assert_valid_world` are shared with ``test_workspace.py``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from conftest import circle, ellipse, random_obstacle, sample_in_polygon

from tunnelqp.errors import InvalidObstacleError, InvalidParameterError
from tunnelqp.geometry.buffer import conservative_buffer
from tunnelqp.world.cluster import cluster_and_starify
from tunnelqp.world.fallback import convex_decomposition, fallback_star_world
from tunnelqp.world.oracle import admissible_kernel
from tunnelqp.world.starhull import (
    is_strictly_starshaped,
    kernel_triangle,
    polygon_kernel,
    star_hull,
)
from tunnelqp.world.types import StarWorld

ROBOT_RADIUS = 0.25


# ---------------------------------------------------------------------------------------------
# scene builders (DESIGN section 11) and random scenes
# ---------------------------------------------------------------------------------------------


def static_obstacles(extra=()) -> list[shapely.Polygon]:
    """The `static` scene (Fig. 3), dilated by the robot radius."""
    body = [
        shapely.Polygon([(0, 0), (1, 0), (1, 3), (0, 3)]),
        shapely.Polygon([(1, 0), (3, 0), (3, 1), (1, 1)]),
        shapely.Polygon([(3, 0), (4, 0), (4, 3), (3, 3)]),
        shapely.Point(-0.5, 3.7).buffer(1.0 / math.cos(math.pi / 32), quad_segs=8),
        ellipse((4, -1), (0.5, 1.5)),
        *extra,
    ]
    return list(conservative_buffer(np.array(body, dtype=object), ROBOT_RADIUS))


def corridor_obstacles(t: float) -> list[shapely.Polygon]:
    """The `corridor` scene (Fig. 4-5) at time t, dilated by the robot radius."""
    walls = [
        shapely.Polygon([(2, 5), (8, 5), (8, 6), (2, 6)]),
        shapely.Polygon([(2, 2), (8, 2), (8, 3), (2, 3)]),
        shapely.Polygon([(2, 8), (8, 8), (8, 9), (2, 9)]),
    ]
    x = -2.0 + 12.0 * min(t, 6.5) / 6.5
    return [*conservative_buffer(np.array(walls, dtype=object), ROBOT_RADIUS),
            circle((x, 4.0), 1.1 + ROBOT_RADIUS)]


#: (time, robot position) samples of the corridor run (paper: enter, blocked, leave)
CORRIDOR_STATES = [(0.0, (9.0, 4.0)), (2.2, (6.5, 4.0)), (4.2, (8.6, 6.5)), (6.0, (5.0, 7.0))]
CORRIDOR_GOAL = (0.5, 5.5)


def random_scene(seed: int, n: int | None = None, size: float = 10.0):
    """Obstacles (dilated by the robot radius), a free robot position and a goal."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 12)) if n is None else n
    scale = size / 10.0
    body = [shapely.affinity.scale(random_obstacle(rng), scale, scale, origin=(0, 0))
            for _ in range(n)]
    obs = list(conservative_buffer(np.array(body, dtype=object), ROBOT_RADIUS))
    U = shapely.union_all(obs)
    for _ in range(1000):
        p = rng.uniform(-1, size + 1, 2)
        if shapely.distance(U, shapely.Point(p)) > 0.35:
            break
    goal = rng.uniform(-1, size + 1, 2)  # may lie inside an obstacle: rg is projected
    return obs, p, goal


# ---------------------------------------------------------------------------------------------
# the validity checker
# ---------------------------------------------------------------------------------------------


def visible_from(polygon: shapely.Polygon, xr) -> bool:
    """Independent check: xr interior and every boundary vertex visible from xr inside."""
    x = shapely.Point(xr)
    if not polygon.contains(x):
        return False
    v = shapely.get_coordinates(polygon.exterior)[:-1]
    segs = shapely.linestrings(np.stack([np.broadcast_to(xr, v.shape), v], axis=1))
    shapely.prepare(polygon)
    return bool(shapely.covers(polygon, segs).all())


def assert_valid_world(w: StarWorld, dilated=None) -> None:
    """Every property DESIGN 4 and issue 3 require of a star world."""
    dilated = list(w.dilated if dilated is None else dilated)
    assert w.status in ("complete", "reused", "fallback"), w.status
    polys = w.polygons
    for o in w.obstacles:
        assert isinstance(o.polygon, shapely.Polygon) and o.polygon.is_valid
        assert len(o.polygon.interiors) == 0
        assert is_strictly_starshaped(o.polygon, o.xr), (w.status, o.members)
        assert visible_from(o.polygon, o.xr), o.members
        assert o.xr.shape == (2,)
    pts = shapely.points([w.r0, w.rg])
    if len(polys):
        assert not shapely.intersects(polys[:, None], pts[None, :]).any(), "r0/rg inside"
    if w.status != "fallback":
        assert w.disjoint
        pairs = shapely.STRtree(polys).query(polys, predicate="intersects")
        assert (pairs[0] == pairs[1]).all(), "star obstacles intersect"
        if len(polys):
            seg = shapely.LineString([w.r0, w.rg]) if np.any(w.r0 != w.rg) else pts[0]
            d = shapely.distance(seg, shapely.points(w.reference_points))
            assert (d > 1e-9).all(), "reference point on l(r0, rg)"
    if dilated:
        U = shapely.union_all(polys) if len(polys) else shapely.Polygon()
        for D in dilated:
            assert shapely.difference(D, U).area <= 1e-9 * max(D.area, 1.0), "obstacle uncovered"
    if w.status == "fallback":
        # F* = F^rho: nothing beyond the dilated obstacles is blocked; a fallback out of time
        # (over_budget, said in the reason) may block the convex hulls of some of them
        U = shapely.union_all(polys)
        hulls = "convex hulls" in w.reason
        assert w.over_budget or not hulls
        D = np.array(dilated, dtype=object)
        Ud = shapely.union_all(np.concatenate([D, shapely.convex_hull(D)]) if hulls else D)
        assert shapely.difference(U, Ud).area <= 1e-9 * max(Ud.area, 1.0)
        assert w.reason


# ---------------------------------------------------------------------------------------------
# star hull, kernels, admissible kernel
# ---------------------------------------------------------------------------------------------


def brute_star_hull(P: shapely.Polygon, K: np.ndarray) -> shapely.Geometry:
    """Union of conv(K + e) over *all* edges, and P itself (no shortcut)."""
    v = shapely.get_coordinates(P.exterior)
    pts = [np.vstack([K, v[i], v[i + 1]]) for i in range(len(v) - 1)]
    return shapely.union_all([P, *shapely.convex_hull(shapely.multipoints(pts))])


@pytest.mark.parametrize("seed", range(40))
def test_star_hull_is_exact_and_starshaped(seed):
    rng = np.random.default_rng(seed)
    P = random_obstacle(rng)
    c = np.asarray(P.centroid.coords[0]) + rng.normal(0, 1.0, 2)
    K = kernel_triangle(c, 0.3, 0.3)
    S = star_hull(P, K)
    assert S.is_valid and shapely.difference(P, S).area <= 1e-12 * P.area
    B = brute_star_hull(P, K)
    assert abs(S.area - B.area) <= 1e-9 * B.area
    assert shapely.symmetric_difference(S, B).area <= 1e-9 * B.area
    for k in K:  # starshaped w.r.t. every kernel point
        assert visible_from(S, k + 1e-9 * (c - k))
    assert is_strictly_starshaped(S, c)
    # smallest: every vertex of S is a vertex of P, of K, or on a segment [k, vertex of P]
    # -> S is contained in the union of conv(K + {a}) over P's vertices and edges (== B)
    # and contains conv(K + {a}) for points a of P: its vertices and 30 sampled inside
    a = np.vstack([shapely.get_coordinates(P.exterior), sample_in_polygon(rng, P, 30)])
    hulls = shapely.convex_hull(shapely.multipoints([np.vstack([K, q]) for q in a]))
    assert shapely.covers(S.buffer(1e-9), hulls).all(), f"seed={seed}"


@pytest.mark.parametrize("seed", range(40))
def test_cluster_star_union_is_exact(seed):
    """The cluster path (edge runs grouped into one hull each, radial envelope about xr) gives
    the same set as the brute-force union over every edge, buffered (rounded, many-edge)
    concave polygons included."""
    from tunnelqp.geometry.ringops import convex_flags
    from tunnelqp.geometry.rings import ring_arrays
    from tunnelqp.world.envelope import star_union

    rng = np.random.default_rng(1000 + seed)
    P = shapely.orient_polygons(shapely.buffer(random_obstacle(rng), rng.uniform(0.05, 0.5),
                                               quad_segs=4))
    c = np.asarray(P.centroid.coords[0]) + rng.normal(0, 0.5, 2)
    if seed % 2:  # near the boundary, where the kernel can sit in the cap of a convex run
        v = shapely.get_coordinates(P.exterior)[:-1]
        q = v[rng.integers(len(v))]
        c = q + rng.uniform(0.02, 0.1) * (np.asarray(P.centroid.coords[0]) - q)
    K = kernel_triangle(c, 0.05, 0.3)
    polys = np.array([P], dtype=object)
    xy, off = ring_arrays(polys)
    S = star_union(polys, xy, off, convex_flags(xy, off, 1e-12), K, c)
    assert S is not None and is_strictly_starshaped(S, c)
    B = brute_star_hull(P, K)
    assert shapely.symmetric_difference(S, B).area <= 1e-9 * B.area


def test_star_hull_convex_is_convex_hull():
    P = circle((0, 0), 1.0)
    K = kernel_triangle((2.0, 0.0), 0.2, 0.3)
    S = star_hull(P, K)
    H = shapely.convex_hull(shapely.MultiPoint(np.vstack([shapely.get_coordinates(P), K])))
    assert shapely.symmetric_difference(S, H).area <= 1e-12
    # kernel inside a convex polygon: nothing changes
    assert abs(star_hull(P, kernel_triangle((0, 0), 0.2, 0.3)).area - P.area) < 1e-12


def test_polygon_kernel_matches_visibility():
    rng = np.random.default_rng(3)
    U = shapely.Polygon([(0, 0), (3, 0), (3, 3), (2, 3), (2, 1), (1, 1), (1, 3), (0, 3)])
    assert polygon_kernel(U).is_empty  # a U has no kernel
    L = shapely.Polygon([(0, 0), (3, 0), (3, 1), (1, 1), (1, 3), (0, 3)])
    k = polygon_kernel(L)
    assert abs(k.area - 1.0) < 1e-12  # the unit corner square
    for q in rng.uniform(0, 3, (200, 2)):
        if not L.contains(shapely.Point(q)):
            continue
        if k.buffer(-1e-6).contains(shapely.Point(q)):
            assert visible_from(L, q)
        elif not k.buffer(1e-6).contains(shapely.Point(q)):
            assert not visible_from(L, q)


@pytest.mark.parametrize("seed", range(10))
def test_admissible_kernel_excludes_exactly(seed):
    """k in AK  <=>  x not in SH_{k}(O), on random obstacles and points."""
    rng = np.random.default_rng(100 + seed)
    obs = [random_obstacle(rng, 3, 7) for _ in range(2)]
    U = shapely.union_all(obs)
    X = []
    while len(X) < 2:
        q = rng.uniform(0, 10, 2)
        if shapely.distance(U, shapely.Point(q)) > 0.1:
            X.append(q)
    AK = admissible_kernel(obs, X, (-20, -20, 30, 30))
    ks = rng.uniform(-2, 12, (150, 2))
    bd = shapely.boundary(AK)
    for k in ks:
        pk = shapely.Point(k)
        if shapely.distance(bd, pk) < 1e-3:
            continue
        excluded = all(not star_hull(o, k[None]).intersects(shapely.Point(x))
                       for o in obs for x in X)
        assert AK.contains(pk) == excluded


def test_admissible_kernel_empty_when_enclosed():
    ring = shapely.Point(0, 0).buffer(2.0).difference(shapely.Point(0, 0).buffer(1.0))
    C = shapely.Polygon(ring.exterior)  # filled: x inside -> nothing admissible
    assert admissible_kernel([C], [(0.0, 0.0)], (-10, -10, 10, 10)).is_empty
    # a C shape almost closed around x: still a thin admissible region
    cshape = ring.difference(shapely.box(0.5, -0.05, 3, 0.05))
    ak = admissible_kernel([cshape], [(0.0, 0.0)], (-10, -10, 10, 10))
    assert ak.area > 0


@pytest.mark.parametrize("seed", range(10))
def test_convex_decomposition(seed):
    rng = np.random.default_rng(seed)
    P = random_obstacle(rng)
    if seed % 2:
        P = P.difference(P.centroid.buffer(0.05))  # with a hole (when inside)
    pieces = convex_decomposition(P)
    assert pieces
    for q in pieces:
        assert q.is_valid and abs(q.convex_hull.area - q.area) <= 1e-9 * q.area
    assert abs(sum(q.area for q in pieces) - P.area) <= 1e-9 * P.area
    assert shapely.symmetric_difference(shapely.union_all(pieces), P).area <= 1e-9 * P.area
    tris = shapely.get_parts(shapely.constrained_delaunay_triangles(P))
    assert len(pieces) <= len(tris)


# ---------------------------------------------------------------------------------------------
# cluster and starify
# ---------------------------------------------------------------------------------------------


def dilate(obs, rho=0.3):
    return list(conservative_buffer(np.array(obs, dtype=object), rho))


def test_static_merges_all_five_into_one_cluster():
    D = dilate(static_obstacles())
    w = cluster_and_starify(D, (0.0, -2.0), (2.0, 2.0), budget=1.0)
    assert w.status == "complete"
    assert [o.members for o in w.obstacles] == [(0, 1, 2, 3, 4)]
    assert not w.obstacles[0].convexified  # goal inside the U: the hull would contain rg
    assert_valid_world(w, D)


def test_static_goal_outside_is_convexified():
    D = dilate(static_obstacles())
    w = cluster_and_starify(D, (0.0, -2.0), (2.0, 5.0), budget=1.0)
    assert w.status == "complete" and len(w.obstacles) == 1
    o = w.obstacles[0]
    assert o.convexified
    assert abs(o.polygon.convex_hull.area - o.polygon.area) <= 1e-9 * o.polygon.area
    assert_valid_world(w, D)
    w2 = cluster_and_starify(D, (0.0, -2.0), (2.0, 5.0), make_convex=False, budget=1.0)
    assert not w2.obstacles[0].convexified and w2.obstacles[0].polygon.area < o.polygon.area


@pytest.mark.parametrize("extra", [(2.7, 4.6, 0.1), (3.3, 4.4, 0.1)])
def test_static_outside_obstacle_blocks_convexification(extra):
    D = dilate(static_obstacles([circle(extra[:2], extra[2])]))
    w = cluster_and_starify(D, (0.0, -2.0), (2.0, 5.0), budget=1.0)
    assert w.status == "complete"
    assert [o.members for o in w.obstacles] == [(0, 1, 2, 3, 4), (5,)]
    big = w.obstacles[0]
    assert not big.convexified
    assert big.polygon.convex_hull.intersects(D[5])  # the reason
    assert_valid_world(w, D)


def test_exclusion_point_inside_is_rejected():
    with pytest.raises(InvalidParameterError, match="inside"):
        cluster_and_starify([circle((0, 0), 1)], (0.0, 0.0), (5.0, 5.0), budget=1.0)


def test_bad_polygons_are_rejected():
    bow = shapely.Polygon([(0, 0), (1, 1), (1, 0), (0, 1)])
    with pytest.raises(InvalidObstacleError, match="valid"):
        cluster_and_starify([bow], (5, 5), (6, 6), budget=1.0)
    with pytest.raises(InvalidObstacleError, match="Polygon"):
        cluster_and_starify([shapely.Point(0, 0)], (5, 5), (6, 6), budget=1.0)
    with pytest.raises(InvalidObstacleError, match="empty"):
        cluster_and_starify([shapely.Polygon()], (5, 5), (6, 6), budget=1.0)



def test_enclosed_goal_gives_fallback_with_reason():
    ring = circle((0, 0), 3.0).difference(circle((0, 0), 1.0))
    w = cluster_and_starify([ring], (6.0, 0.0), (0.0, 0.0), budget=1.0)
    assert w.status == "fallback" and "cluster [0]" in w.reason
    assert_valid_world(w, [ring])
    assert len(w.obstacles) > 1  # the annulus was cut into convex pieces


def test_tiny_budget_gives_valid_fallback():
    D = dilate(static_obstacles())
    w = cluster_and_starify(D, (0.0, -2.0), (2.0, 2.0), budget=1e-9)
    assert w.status == "fallback" and "budget" in w.reason and not w.disjoint
    assert_valid_world(w, D)


def test_fallback_keeps_starshaped_and_cuts_the_rest():
    U = shapely.Polygon([(0, 0), (3, 0), (3, 3), (2, 3), (2, 1), (1, 1), (1, 3), (0, 3)])
    L = shapely.affinity.translate(shapely.Polygon([(0, 0), (3, 0), (3, 1), (1, 1), (1, 3),
                                                    (0, 3)]), 5, 0)
    w = fallback_star_world([U, L], (-2, -2), (10, 10), reason="test")
    kept = [o for o in w.obstacles if o.members == (1,)]
    assert len(kept) == 1 and kept[0].polygon.equals(L)
    assert polygon_kernel(L).contains(shapely.Point(kept[0].xr))
    assert len([o for o in w.obstacles if o.members == (0,)]) >= 2
    assert_valid_world(w, [U, L])


def test_inputs_not_mutated_and_deterministic():
    D = dilate(static_obstacles())
    wkb = [g.wkb for g in D]
    w1 = cluster_and_starify(D, (0.0, -2.0), (2.0, 2.0), rng=np.random.default_rng(5), budget=1.0)
    w2 = cluster_and_starify(D, (0.0, -2.0), (2.0, 2.0), rng=np.random.default_rng(5), budget=1.0)
    assert [g.wkb for g in D] == wkb
    assert all(a.polygon.equals_exact(b.polygon, 0) and np.array_equal(a.xr, b.xr)
               for a, b in zip(w1.obstacles, w2.obstacles, strict=True))


def test_previous_reference_point_is_kept():
    D = dilate(static_obstacles())
    w1 = cluster_and_starify(D, (0.0, -2.0), (2.0, 2.0), budget=1.0)
    moved = [shapely.affinity.translate(g, 0.02, 0.0) for g in D]
    w2 = cluster_and_starify(moved, (0.0, -2.0), (2.0, 2.0), previous=w1, budget=1.0)
    assert np.array_equal(w2.obstacles[0].xr, w1.obstacles[0].xr)
    assert_valid_world(w2, moved)


def test_no_obstacles():
    w = cluster_and_starify([], (0, 0), (1, 1), budget=1.0)
    assert w.status == "complete" and w.obstacles == ()


@pytest.mark.parametrize("seed", range(150))
def test_random_scenes(seed):
    obs, p, goal = random_scene(seed)
    D = dilate(obs)
    U = shapely.union_all(D)
    if shapely.distance(U, shapely.Point(p)) < 1e-3:
        pytest.skip("robot sample too close")
    if shapely.distance(U, shapely.Point(goal)) < 1e-3:
        goal = p + np.array([0.0, 0.0])  # goal used only as exclusion point here
    w = cluster_and_starify(D, p, goal, budget=1.0)
    assert_valid_world(w, D)
    if w.status == "complete":
        members = sorted(m for o in w.obstacles for m in o.members)
        assert members == list(range(len(D)))


# ---------------------------------------------------------------------------------------------
# side rule for the reference point (our addition to the paper, see _preferred_side)
# ---------------------------------------------------------------------------------------------


def _rigid(rng: np.random.Generator):
    """A random rotation + translation (as a function on geometries and one on points)."""
    th, t = rng.uniform(0, 2 * np.pi), rng.uniform(-5, 5, 2)
    c, s = math.cos(th), math.sin(th)
    Rm = np.array([[c, -s], [s, c]])
    geo = lambda g: shapely.transform(g, lambda xy: xy @ Rm.T + t)  # noqa: E731
    pt = lambda x: np.asarray(x, dtype=float) @ Rm.T + t  # noqa: E731
    return geo, pt


def _xr_side(w: StarWorld, r0, rg) -> int:
    """+1 / -1: the single star obstacle's x_r is left / right of the directed l(r0, rg)."""
    (o,) = w.obstacles
    d, v = np.subtract(rg, r0), o.xr - np.asarray(r0, float)
    return int(np.sign(d[0] * v[1] - d[1] * v[0]))


def offset_wall(top: float, bottom: float = -1.5) -> shapely.Polygon:
    """A wall across the segment (0, 0)-(10, 0): a fat block around y in [bottom, 0.5] and a
    thin stem up to ``top``; the fat part (largest inscribed circle) is below the line."""
    return shapely.union(shapely.box(4.0, bottom, 6.0, 0.5), shapely.box(4.9, 0.0, 5.1, top))


def test_side_detours_of_a_rectangle():
    from tunnelqp.world.side import side_detours

    xy = np.array([[4.0, -1.0], [6.0, -1.0], [6.0, 5.0], [4.0, 5.0], [4.0, -1.0]])
    meets, left, right = side_detours(xy, np.zeros(2), np.array([10.0, 0.0]))
    assert meets
    assert left == pytest.approx(2 * math.hypot(4.0, 5.0) + 2.0)  # taut string over the top
    assert right == pytest.approx(2 * math.hypot(4.0, 1.0) + 2.0)
    far = side_detours(xy, np.array([0.0, 6.0]), np.array([10.0, 6.0]))
    assert not far[0]
    inside = side_detours(xy, np.array([5.0, 0.0]), np.array([10.0, 0.0]))  # r0 in the hull
    assert inside[0] and inside[2] < inside[1]


@pytest.mark.parametrize("seed", range(12))
def test_reference_point_on_the_long_side(seed):
    """The field goes around on the side opposite x_r: x_r must sit on the long detour's side,
    even though the largest inscribed circle of the wall is on the short side."""
    rng = np.random.default_rng(seed)
    geo, pt = _rigid(rng)
    flip = seed % 2 == 1  # mirror: the long side is below
    wall = offset_wall(top=6.0)
    if flip:
        wall = shapely.transform(wall, lambda xy: xy * [1.0, -1.0])
    r0, rg = pt([0.0, 0.0]), pt([10.0, 0.0])
    w = cluster_and_starify([geo(wall)], r0, rg, budget=1.0)
    assert w.status == "complete"
    assert _xr_side(w, r0, rg) == (-1 if flip else 1)
    assert_valid_world(w, [geo(wall)])


def test_reference_point_side_in_a_merged_cluster():
    """Two overlapping members (the corridor's situation): same rule on the cluster's hull."""
    low = shapely.box(3.0, -2.0, 7.0, 0.6)  # fat, mostly below the line
    stem = shapely.box(4.8, 0.4, 5.2, 7.0)  # thin, long detour above
    w = cluster_and_starify([low, stem], (0.0, 0.0), (10.0, 0.0), budget=1.0)
    assert [o.members for o in w.obstacles] == [(0, 1)]
    assert _xr_side(w, (0.0, 0.0), (10.0, 0.0)) == 1


def test_side_hysteresis():
    """Nearly equal detours keep the previous side; a clearly shorter one overrides it."""
    from tunnelqp.world.side import SIDE_HYSTERESIS, side_detours

    r0, rg = (0.0, 0.0), (10.0, 0.0)
    first = cluster_and_starify([offset_wall(top=1.0, bottom=-6.0)], r0, rg, budget=1.0)
    assert _xr_side(first, r0, rg) == -1  # long side below
    near = offset_wall(top=2.3, bottom=-2.0)  # above slightly longer: x_r above on its own
    xy = shapely.get_coordinates(near.exterior)
    _, up, down = side_detours(xy, np.array(r0), np.array(rg))
    assert down < up < down / (1 - SIDE_HYSTERESIS)
    assert _xr_side(cluster_and_starify([near], r0, rg, budget=1.0), r0, rg) == 1
    kept = cluster_and_starify([near], r0, rg, previous=first, budget=1.0)
    assert _xr_side(kept, r0, rg) == -1
    assert_valid_world(kept, [near])
    clear = offset_wall(top=6.0, bottom=-2.0)
    over = cluster_and_starify([clear], r0, rg, previous=first, budget=1.0)
    assert _xr_side(over, r0, rg) == 1


def test_side_is_stable_along_a_sweep():
    """The stem shrinks step by step; x_r changes side once, only past the margin."""
    from tunnelqp.world.side import SIDE_HYSTERESIS, side_detours

    r0, rg = np.zeros(2), np.array([10.0, 0.0])
    prev, sides = None, []
    tops = np.linspace(7.0, 0.8, 25)
    for top in tops:
        wall = offset_wall(top=float(top), bottom=-3.0)
        prev = cluster_and_starify([wall], r0, rg, previous=prev, budget=1.0)
        assert_valid_world(prev, [wall])
        sides.append(_xr_side(prev, r0, rg))
    flips = np.flatnonzero(np.diff(sides))
    assert sides[0] == 1 and sides[-1] == -1 and len(flips) == 1
    k = flips[0] + 1
    xy = shapely.get_coordinates(offset_wall(top=float(tops[k]), bottom=-3.0).exterior)
    _, up, down = side_detours(xy, r0, rg)
    assert up < (1 - SIDE_HYSTERESIS) * down


@pytest.mark.parametrize("seed", range(20))
def test_cluster_with_a_common_kernel_is_its_own_union(seed):
    """Overlapping parts that share a kernel point with room for the triangle, away from
    l(r0, rg): SH_K of the union is the union itself (K inside every part's kernel), so the
    star obstacle is exactly the union, strictly starshaped w.r.t. an xr inside every part."""
    rng = np.random.default_rng(seed)
    c = rng.uniform(3, 7, 2)
    parts = [circle(c + rng.uniform(-0.4, 0.4, 2), rng.uniform(0.8, 1.2)) for _ in range(3)]
    r0, rg = np.array([0.0, -1.0]), np.array([10.0, -1.0])  # far below the parts
    w = cluster_and_starify(parts, r0, rg, make_convex=False, budget=1.0)
    assert w.status == "complete" and len(w.obstacles) == 1
    o = w.obstacles[0]
    U = shapely.union_all(parts)
    assert abs(o.polygon.area - U.area) <= 1e-9 * U.area
    assert shapely.difference(U, o.polygon).area <= 1e-9 * U.area
    assert all(P.contains(shapely.Point(o.xr)) for P in parts)
    assert is_strictly_starshaped(o.polygon, o.xr) and visible_from(o.polygon, o.xr)


def test_reference_point_on_the_segment_is_reported():
    from tunnelqp.world.cluster import on_segment_reason
    from tunnelqp.world.types import StarObstacle

    sq = shapely.box(1.0, -0.5, 2.0, 0.5)
    r0, rg = np.array([0.0, 0.0]), np.array([3.0, 0.0])
    on = StarObstacle(sq, np.array([1.5, 0.0]), (0,))
    off = StarObstacle(sq, np.array([1.5, 0.3]), (0,))
    assert on_segment_reason((off,), r0, rg) == ""
    assert "obstacle(s) [1] on l(r0, rg)" in on_segment_reason((off, on), r0, rg)
    assert on_segment_reason((), r0, rg) == ""


def _random_convex(rng: np.random.Generator, c, r_lo=0.5, r_hi=2.0, n_max=40) -> shapely.Polygon:
    """Convex hull of random points in an annulus about c (contains c when r_lo > 0)."""
    n = int(rng.integers(3, n_max))
    t = rng.uniform(0, 2 * np.pi, n)
    t[:3] = [0.0, 2.1, 4.2]  # c stays interior
    r = rng.uniform(r_lo, r_hi, n)
    return shapely.convex_hull(shapely.multipoints(np.column_stack(
        [c[0] + r * np.cos(t), c[1] + r * np.sin(t)])))


def _random_star(rng: np.random.Generator, c, n_max=40) -> shapely.Polygon:
    """Polygon strictly starshaped w.r.t. c: sorted angles, random radii (often non-convex)."""
    n = int(rng.integers(3, n_max))
    t = np.sort(rng.uniform(0, 2 * np.pi, n))
    t = (t - t[0]) * (0.95 * 2 * np.pi / max(t[-1] - t[0], 1e-9)) if n > 3 else t
    t = np.unique(np.concatenate([t, [0.0, 2.1, 4.2]]))  # steps < pi
    r = rng.uniform(0.3, 2.0, len(t))
    return shapely.Polygon(np.column_stack([c[0] + r * np.cos(t), c[1] + r * np.sin(t)]))


def _flat(polys):
    xy = [shapely.get_coordinates(shapely.orient_polygons(p).exterior) for p in polys]
    off = np.zeros(len(xy) + 1, dtype=np.int64)
    np.cumsum([len(a) for a in xy], out=off[1:])
    return np.ascontiguousarray(np.concatenate(xy)), off


@pytest.mark.parametrize("seed", range(40))
def test_convex_clip_and_centre_match_shapely(seed):
    """The common-kernel shortcut's numba geometry against GEOS: the intersection of convex
    polygons, its centroid, and the boundary distance of interior points (min over edge
    lines), on seeded random convex polygons (some with an empty intersection)."""
    from tunnelqp.geometry.clip import convex_clip, convex_depth
    from tunnelqp.world.centre import kernel_centre

    rng = np.random.default_rng(seed)
    spread = 0.8 if seed % 2 else 2.0  # odd seeds: nearly always a common part
    polys = [_random_convex(rng, rng.uniform(-spread, spread, 2))
             for _ in range(rng.integers(1, 5))]
    kxy, koff = _flat(polys)
    V = convex_clip(kxy, koff)
    ref = shapely.intersection_all(polys)
    if len(V) < 3:
        assert ref.area <= 1e-12
        return
    got = shapely.Polygon(V)
    assert abs(got.area - ref.area) <= 1e-9 * max(ref.area, 1.0)
    assert shapely.symmetric_difference(got, ref).area <= 1e-9 * max(ref.area, 1.0)
    c = shapely.centroid(ref)
    for p in rng.uniform(-2.5, 2.5, (30, 2)):
        d = convex_depth(V, p[0], p[1])
        if ref.contains(shapely.Point(p)):
            assert d > 0 and abs(d - ref.exterior.distance(shapely.Point(p))) <= 1e-9
        else:
            assert d <= 1e-12
    d_full = rng.uniform(0.05, 0.6)
    prev = shapely.Point(rng.uniform(-1, 1, 2))
    code, x, y = kernel_centre(kxy, koff, prev.x, prev.y, True, d_full)
    d0 = ref.exterior.distance(prev) if ref.contains(prev) else -1
    dc = ref.exterior.distance(c) if ref.contains(c) else -1
    if d0 >= d_full + 1e-9:
        assert code == 1 and (x, y) == (prev.x, prev.y)
    elif d0 < d_full - 1e-9 and dc >= 0.25 * d_full + 1e-9:
        assert code == 2 and abs(x - c.x) + abs(y - c.y) <= 1e-9
    elif d0 < d_full - 1e-9 and dc < 0.25 * d_full - 1e-9:
        assert code == 0


@pytest.mark.parametrize("seed", range(40))
def test_union_of_starshaped_parts_is_their_radial_envelope(seed):
    """Parts all strictly starshaped w.r.t. xr (convex and not): the radial envelope equals
    GEOS union_all, is strictly starshaped w.r.t. xr and CCW; a point inside is reported
    (code 3); a part not starshaped w.r.t. xr gives code 0 (GEOS fallback)."""
    from tunnelqp.world.envelope import parts_star_union

    rng = np.random.default_rng(seed)
    c = rng.uniform(-1, 1, 2)
    polys = [(_random_star if rng.random() < 0.6 else _random_convex)(rng, c)
             for _ in range(rng.integers(2, 6))]
    xy, off = _flat(polys)
    parts = np.arange(len(polys), dtype=np.int64)
    far = np.array([[c[0] + 50.0, c[1]], [c[0], c[1] - 50.0]])
    code, ring = parts_star_union(xy, off, parts, c[0], c[1], far)
    assert code == 1
    got = shapely.Polygon(ring)
    U = shapely.union_all(polys)
    assert got.is_valid and got.exterior.is_ccw
    assert shapely.symmetric_difference(got, U).area <= 1e-9 * U.area
    assert is_strictly_starshaped(got, c)
    near = np.array([[c[0] + 0.1, c[1]], [c[0] + 50.0, c[1]]])  # inside every part
    assert parts_star_union(xy, off, parts, c[0], c[1], near)[0] == 3
    # a point outside one part (beyond its largest radius) is not a centre of that part
    q = c + 2.5
    assert parts_star_union(xy, off, parts, q[0], q[1], far)[0] == 0


def _slotted_disc(rng: np.random.Generator) -> shapely.Polygon:
    """A disc with a thin slot cut from one side almost through to the other: the slot's tip
    lies inside the cap of the opposite convex arc (its chord region is not in the polygon)."""
    D = shapely.Point(0, 0).buffer(2.0, quad_segs=16)
    w = rng.uniform(0.05, 0.2)
    slot = shapely.box(-2.5, -w, rng.uniform(1.2, 1.8), w)
    P = shapely.difference(D, slot)
    P = shapely.affinity.rotate(P, rng.uniform(0, 360), origin=(0, 0))
    return shapely.orient_polygons(shapely.Polygon(P.exterior))


@pytest.mark.parametrize("seed", range(30))
def test_run_pieces_cover_the_star_hull_exactly(seed):
    """Hull pieces of a non-convex ring (edges grouped into runs: by the kernel-visibility
    rule or as a convex arc whose cap lies in the polygon) are convex, contain conv(K), and
    their union is the brute-force star hull; on a slotted disc the cap test must refuse
    the arcs whose cap the slot enters (else the union would grow into the slot)."""
    from tunnelqp.world.starhull import cap_inside, cap_run_end, star_hull_rings

    rng = np.random.default_rng(2000 + seed)
    P = (_slotted_disc(rng) if seed % 2 else shapely.orient_polygons(
        shapely.buffer(random_obstacle(rng), rng.uniform(0.05, 0.5), quad_segs=4)))
    v = shapely.get_coordinates(P.exterior)
    c = np.asarray(P.centroid.coords[0]) + rng.normal(0, 1.0, 2)
    K = kernel_triangle(c, 0.05, 0.3)
    rx, ro = star_hull_rings(v, np.array([0, len(v)], dtype=np.int64), np.array([False]),
                              np.ascontiguousarray(K), True)
    pieces = shapely.from_ragged_array(shapely.GeometryType.POLYGON, rx,
                                       (ro, np.arange(len(ro), dtype=np.int64)))
    T = shapely.Polygon(K)
    assert all(shapely.covers(pc.buffer(1e-9), T) for pc in pieces)
    assert np.all(np.abs(shapely.area(shapely.convex_hull(pieces)) - shapely.area(pieces))
                  <= 1e-9 * shapely.area(pieces))
    B = brute_star_hull(P, K)
    U = shapely.union_all(pieces)
    assert shapely.symmetric_difference(U, B).area <= 1e-9 * B.area
    # the cap test is sound (an accepted arc's hull lies in P), and on a slotted disc it
    # refuses some arc (the caps that the slot enters)
    m = len(v) - 1
    refused = 0
    PB = P.buffer(1e-9)
    for t in range(m):
        e = cap_run_end(v, 0, m, 0, t)
        if e - t < 2:
            continue
        cap = shapely.Polygon(v[[(t + q) % m for q in range(e - t + 1)]])
        if cap_inside(v, 0, m, 0, t, e):
            assert PB.covers(cap)
        else:
            refused += not PB.covers(cap)
    assert refused > 0 or not seed % 2


@pytest.mark.parametrize("seed", range(40))
def test_hull_of_convex_polygon_and_points_matches_sorting_hull(seed):
    """conv(V + K) for a convex CCW polygon V and three points (inside, outside, on a line
    through an edge) without sorting: the same closed ring as the monotone chain (same
    start, same vertices) on seeded random inputs, segments (L = 2) included."""
    from tunnelqp.geometry.hull import hull_into
    from tunnelqp.world.starhull import hull_convex_plus

    rng = np.random.default_rng(3000 + seed)
    if seed % 5 == 0:
        V = rng.uniform(-1, 1, (2, 2))
    else:
        V = shapely.get_coordinates(
            shapely.orient_polygons(_random_convex(rng, np.zeros(2))).exterior)[:-1]
    K = rng.uniform(-3, 3, (3, 2)) * rng.uniform(0.1, 1.0)
    if seed % 3 == 0:  # a point on the line through an edge, beyond it
        K[0] = V[0] + 2.0 * (V[1] - V[0])
    n = len(V) + len(K)
    out = np.empty((2 * n + 2, 2))
    A, B = np.empty((n, 2)), np.empty((n, 2))
    w = hull_convex_plus(np.ascontiguousarray(V), K, out, 0, A, B)
    ref = np.empty((2 * n + 2, 2))
    k = hull_into(np.vstack([V, K]), ref, 0)
    if seed % 5 == 0:  # a segment has no area: refused, the caller sorts
        assert w == -1
        return
    assert w == k and np.array_equal(out[:w], ref[:k])


@pytest.mark.parametrize("seed", range(20))
def test_angle_extents_match_the_atan2_walk(seed):
    """Pseudo-angle walk = the unwrapped atan2 walk (extent and winding), including rings that
    wind around the point."""
    from tunnelqp.geometry.ringops import angle_extents
    rng = np.random.default_rng(seed)
    for trial in range(20):
        n = int(rng.integers(3, 40))
        ang = np.sort(rng.uniform(0, 2 * np.pi, n))
        r = rng.uniform(0.3, 2.0, n)
        c = rng.uniform(-3, 3, 2)
        ring = np.column_stack([c[0] + r * np.cos(ang), c[1] + r * np.sin(ang)])
        ring = np.vstack([ring, ring[:1]])
        p = rng.uniform(-5, 5, 2)
        got = angle_extents(ring, np.array([0, len(ring)], dtype=np.int64), *p)[0]
        t = np.unwrap(np.arctan2(ring[:, 1] - p[1], ring[:, 0] - p[0]))
        np.testing.assert_allclose(got, [t.min(), t.max()], atol=1e-12,
                                   err_msg=f"seed={seed} trial={trial}")


@pytest.mark.parametrize("seed", range(10))
def test_rings_near_segment_matches_shapely(seed):
    """The common-kernel shortcut's strip test = shapely distance(ring, segment) <= w."""
    from tunnelqp.geometry.ringops import rings_near_segment
    from tunnelqp.geometry.rings import ring_arrays
    rng = np.random.default_rng(seed)
    polys = np.array([shapely.Point(rng.uniform(0, 10, 2)).buffer(rng.uniform(0.2, 1.5), 4)
                      for _ in range(40)], dtype=object)
    xy, off = ring_arrays(shapely.orient_polygons(polys))
    a, b = rng.uniform(0, 10, 2), rng.uniform(0, 10, 2)
    w = float(rng.uniform(0.01, 0.5))
    got = rings_near_segment(xy, off, a[0], a[1], b[0], b[1], w)
    d = shapely.distance(shapely.get_exterior_ring(polys), shapely.linestrings([a, b]))
    clear = np.abs(d - w) > 1e-9
    np.testing.assert_array_equal(got[clear], (d <= w)[clear])


@pytest.mark.parametrize("seed", range(10))
def test_rings_intersect_matches_shapely(seed):
    """The clustering test = shapely intersects on random (often non-convex, touching or nested)
    polygon pairs: never misses an intersection, and agrees whenever the boundaries are not
    within 1e-9 of each other."""
    from tunnelqp.geometry.ringops import rings_intersect
    from tunnelqp.geometry.rings import ring_arrays
    rng = np.random.default_rng(seed)
    polys = []
    for _ in range(30):
        n = int(rng.integers(3, 25))
        ang = np.sort(rng.uniform(0, 2 * np.pi, n))
        r = rng.uniform(0.2, 1.5, n)
        c = rng.uniform(0, 6, 2)
        polys.append(shapely.Polygon(np.column_stack([c[0] + r * np.cos(ang),
                                                      c[1] + r * np.sin(ang)])))
    polys.append(shapely.box(0, 0, 1, 1))
    polys.append(shapely.box(1, 0, 2, 1))  # touches the previous one along an edge
    polys.append(shapely.box(0.2, 0.2, 0.4, 0.4))  # inside the first box
    P = shapely.orient_polygons(np.array(polys, dtype=object))
    xy, off = ring_arrays(P)
    a, b = np.triu_indices(len(P), 1)
    got = rings_intersect(xy, off, a.astype(np.int64), b.astype(np.int64))
    want = shapely.intersects(P[a], P[b])
    assert not (want & ~got).any()
    far = shapely.distance(shapely.get_exterior_ring(P[a]), shapely.get_exterior_ring(P[b])) > 1e-9
    np.testing.assert_array_equal(got[far], want[far])
    n = len(P)
    pair = {(int(i), int(j)): bool(g) for i, j, g in zip(a, b, got, strict=True)}
    assert pair[(n - 3, n - 2)] and pair[(n - 3, n - 1)] and not pair[(n - 2, n - 1)]


# ---------------------------------------------------------------------------------------------
# disjoint convex obstacles: their own star obstacles
# ---------------------------------------------------------------------------------------------


def disjoint_convex_scene(seed: int, n: int = 25):
    """n pairwise disjoint convex polygons (random hulls, boxes and ellipses) in a 12 m square
    and r0, rg on opposite sides, so that l(r0, rg) crosses several of them."""
    rng = np.random.default_rng(seed)
    polys: list[shapely.Polygon] = []
    while len(polys) < n:
        c = rng.uniform(0, 12, 2)
        k = int(rng.integers(3))
        if k == 0:
            P = shapely.convex_hull(shapely.MultiPoint(c + rng.uniform(-0.8, 0.8, (7, 2))))
        elif k == 1:
            w, h = rng.uniform(0.2, 2.5, 2)
            P = shapely.affinity.rotate(shapely.box(-w / 2, -h / 2, w / 2, h / 2),
                                        rng.uniform(0, 180), origin=(0, 0))
            P = shapely.affinity.translate(P, *c)
        else:
            P = ellipse(c, rng.uniform(0.15, 1.0, 2), rng.uniform(0, np.pi))
        if P.area > 1e-3 and not any(P.distance(Q) < 0.05 for Q in polys):
            polys.append(P)
    U = shapely.union_all(polys)
    while True:
        r0 = np.array([rng.uniform(-1.0, 0.0), rng.uniform(0, 12)])
        rg = np.array([rng.uniform(12.0, 13.0), rng.uniform(0, 12)])
        if U.distance(shapely.Point(r0)) > 0.1 and U.distance(shapely.Point(rg)) > 0.1:
            return polys, r0, rg


@pytest.mark.parametrize("seed", range(12))
def test_disjoint_convex_obstacles_are_their_own_star_obstacles(seed):
    """The convex shortcut: every obstacle of a scene of disjoint convex polygons is its own
    star obstacle (no star hull grows it), also those l(r0, rg) crosses; and the world has all
    four properties (disjoint, strictly starshaped w.r.t. x_r, contains the obstacles, r0/rg
    outside), checked by shapely in assert_valid_world."""
    polys, r0, rg = disjoint_convex_scene(seed)
    w = cluster_and_starify(polys, r0, rg, budget=10.0)
    assert w.status == "complete", w.reason
    assert_valid_world(w, polys)
    assert len(w.obstacles) == len(polys)
    seg = shapely.LineString([r0, rg])
    crossed = 0
    for o in w.obstacles:
        (i,) = o.members
        assert o.polygon.equals(polys[i]), i  # not grown
        if polys[i].intersects(seg):
            crossed += 1
            # the side rule's half-plane: x_r off the strip about the line
            assert seg.distance(shapely.Point(o.xr)) >= 0.1 * 0.3 - 1e-9
    assert crossed > 0 or seed > 3  # the scenes are built so that the segment crosses some


def _world_bits(w):
    return (str(w.status), w.reason, w.rho, w.r0.tobytes(), w.rg.tobytes(),
            [(shapely.to_wkb(o.polygon), np.asarray(o.xr).tobytes(), o.members, o.convexified)
             for o in w.obstacles])


@pytest.mark.parametrize("seed", range(6))
def test_cold_world_of_disjoint_convex_scenes_does_not_depend_on_the_entry(seed):
    """The cold star world of a disjoint convex scene is the same, bit for bit, whichever way
    its obstacles enter: ``modify_workspace`` on the raw polygons (validated by the exact
    certificate, the dilations' rings read without type tests, box candidates by the sweep
    kernel) or on ``check_obstacles``' array (GEOS's checks, ``validated=True``), and
    ``cluster_and_starify`` on the world's dilated obstacles as a list (validated there)."""
    from tunnelqp.validation import check_obstacles
    from tunnelqp.world import WorldCache, modify_workspace

    polys, p, goal = disjoint_convex_scene(seed, n=8 + 3 * seed)
    obs = list(conservative_buffer(np.array(polys, dtype=object), 0.25))
    kw = dict(rho0=0.2, gamma=0.5, budget=10.0)
    w = modify_workspace(obs, p, goal, cache=WorldCache(), **kw)
    w2 = modify_workspace(check_obstacles(obs), p, goal, cache=WorldCache(), validated=True, **kw)
    assert w.status == "complete" and _world_bits(w) == _world_bits(w2)
    w3 = cluster_and_starify(list(w.dilated), w.r0, w.rg, budget=10.0, rho=w.rho)
    assert _world_bits(w3) == _world_bits(w)


def test_convex_shortcut_keeps_a_previous_centre_that_still_fits():
    """With the previous world, a crossed convex obstacle keeps its reference point when it
    still has room on the preferred side (the world does not jump)."""
    polys, r0, rg = disjoint_convex_scene(3)
    w = cluster_and_starify(polys, r0, rg, budget=10.0)
    w2 = cluster_and_starify(polys, r0 + 0.01, rg, budget=10.0, previous=w)
    assert_valid_world(w2, polys)
    for a, b in zip(w.obstacles, w2.obstacles, strict=True):
        assert a.members == b.members
        np.testing.assert_array_equal(a.xr, b.xr)


def test_ring_subset_equals_the_concatenated_rings():
    from tunnelqp.geometry.rings import ring_arrays, ring_subset
    rng = np.random.default_rng(3)
    polys = np.array([random_obstacle(rng) for _ in range(12)], dtype=object)
    xy, off = ring_arrays(polys)
    for idx in ([4], [0, 3, 11], [7, 2, 5, 1]):
        sub, soff = ring_subset(xy, off, idx)
        want = np.concatenate([xy[off[i]:off[i + 1]] for i in idx])
        np.testing.assert_array_equal(sub, want)
        np.testing.assert_array_equal(np.diff(soff), [off[i + 1] - off[i] for i in idx])


def _convexify_reference(polys, pts):
    """Algorithm 1, lines 9-11, one polygon at a time: hull k replaces polygon k when it is
    larger, contains neither point and meets no other polygon as updated so far."""
    cur = list(polys)
    flags = [False] * len(cur)
    for k in range(len(cur)):
        H = shapely.convex_hull(cur[k])
        if shapely.area(H) <= shapely.area(cur[k]) * (1 + 1e-12):
            continue
        if shapely.intersects(H, pts).any():
            continue
        if any(shapely.intersects(H, cur[j]) for j in range(len(cur)) if j != k):
            continue
        cur[k], flags[k] = H, True
    return cur, flags


def _gap_ring(c, r_in, r_out, gap, n=64):
    """An annulus about ``c`` with a gap of half-angle ``gap`` about the +x direction."""
    t = np.linspace(gap, 2 * np.pi - gap, n)
    outer = np.column_stack([np.cos(t), np.sin(t)]) * r_out
    inner = np.column_stack([np.cos(t[::-1]), np.sin(t[::-1])]) * r_in
    return shapely.Polygon(np.concatenate([outer, inner]) + np.asarray(c))


def test_convexify_is_the_one_at_a_time_rule():
    """The vectorised convexification (all hull tests in a few shapely calls) takes the hulls
    that the sequential rule takes, and the world stays disjoint."""
    from tunnelqp.world.cluster import _convexify
    taken = 0
    # random scenes of disjoint concave polygons: the reference's result, and disjoint
    rng = np.random.default_rng(5)
    for _ in range(40):
        polys = []
        while len(polys) < 8:
            c = rng.uniform(0, 8, 2)
            g = (_gap_ring(c, rng.uniform(0.3, 0.8), 1.0, rng.uniform(0.1, 1.0))
                 if rng.uniform() < 0.5 else random_obstacle(rng, 0.0, 8.0))
            g = shapely.orient_polygons(g)
            if g.is_valid and not any(shapely.intersects(g, q) for q in polys):
                polys.append(g)
        pts = shapely.points(rng.uniform(-1, 9, (2, 2)))
        if any(shapely.intersects(q, pts).any() for q in polys):
            continue
        want, want_flags = _convexify_reference(polys, pts)
        got, flags = _convexify(polys, pts)
        assert flags == want_flags
        taken += sum(flags)
        # the same polygons; a hull from the project's kernel, the reference's from GEOS
        assert all(a is b if not f else
                   shapely.area(shapely.symmetric_difference(a, b)) <= 1e-12 * shapely.area(b)
                   for a, b, f in zip(got, want, flags, strict=True))
        arr = np.array(got, dtype=object)
        i, j = shapely.STRtree(arr).query(arr, predicate="intersects")
        assert not (i != j).any()
    assert taken > 40  # the rule was exercised

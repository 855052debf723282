"""The scalar predicates of tunnelqp.geometry.predicates against shapely on exact inputs.

Small integer coordinates make every float determinant exact, so the plain-float predicates
(orient, segments_cross / segments_touch, on_ring, inside_ring) must agree with shapely's
exact answers, touching and collinear cases included.
"""

from __future__ import annotations

import numpy as np
import shapely
import shapely.affinity

from tunnelqp.compilecache import kernel
from tunnelqp.geometry.predicates import (
    certain_orientation,
    cyclic,
    inside_ring,
    on_ring,
    orient,
    segment_segment_d2,
    segments_cross,
    segments_touch,
    turn_sign,
)


def _random_segments(rng, n, lo=-3, hi=4):
    return rng.integers(lo, hi, size=(n, 8)).astype(float)


def test_orient_is_the_exact_determinant_and_agrees_with_turn_sign():
    rng = np.random.default_rng(1)
    for ax, ay, bx, by, cx, cy, *_ in _random_segments(rng, 400):
        exact = int(bx - ax) * int(cy - ay) - int(by - ay) * int(cx - ax)
        assert orient(ax, ay, bx, by, cx, cy) == exact
        s = turn_sign(ax, ay, bx, by, cx, cy)
        if exact:
            assert s == (1 if exact > 0 else -1)  # a nonzero exact determinant is certain
        else:
            assert s in (0, -1)  # collinear: -1 when certain, else too close to call


def test_segments_touch_and_cross_agree_with_shapely():
    rng = np.random.default_rng(2)
    n_touch = n_cross = n_collinear_touch = 0
    for ax, ay, bx, by, cx, cy, dx, dy in _random_segments(rng, 3000):
        ab = shapely.LineString([(ax, ay), (bx, by)])
        cd = shapely.LineString([(cx, cy), (dx, dy)])
        if ab.length == 0 or cd.length == 0:
            continue
        touch = bool(segments_touch(ax, ay, bx, by, cx, cy, dx, dy))
        assert touch == ab.intersects(cd), (ax, ay, bx, by, cx, cy, dx, dy)
        cross = bool(segments_cross(ax, ay, bx, by, cx, cy, dx, dy))
        inter = ab.intersection(cd)
        # a proper crossing: one point, interior to both segments
        proper = (inter.geom_type == "Point" and not ab.boundary.intersects(inter)
                  and not cd.boundary.intersects(inter))
        assert cross == proper, (ax, ay, bx, by, cx, cy, dx, dy)
        assert (segment_segment_d2(ax, ay, bx, by, cx, cy, dx, dy) == 0.0) == touch
        n_touch += touch
        n_cross += cross
        n_collinear_touch += touch and inter.geom_type == "LineString"
    assert n_cross > 100 and n_touch > n_cross and n_collinear_touch > 5


def test_on_ring_and_inside_ring_agree_with_shapely():
    ring = np.array([[0, 0], [4, 0], [4, 3], [2, 1], [0, 3], [0, 0]], dtype=float)  # concave
    poly = shapely.Polygon(ring)
    n_on = 0
    for x in np.arange(-1.0, 5.5, 0.5):
        for y in np.arange(-1.0, 4.5, 0.5):
            on = bool(on_ring(x, y, ring, 0, ring.shape[0]))
            assert on == poly.boundary.intersects(shapely.Point(x, y)), (x, y)
            if not on:
                assert bool(inside_ring(x, y, ring, 0, ring.shape[0])) == poly.contains(
                    shapely.Point(x, y)), (x, y)
            n_on += on
    assert n_on > 10


def test_certainly_convex_only_for_convex_simple_rings():
    """certainly_convex never certifies a ring that is not a convex simple polygon (checked by
    shapely: valid and equal to its hull in area), and certifies the strictly convex rings of
    convex hulls of random points and of the workspace's Minkowski-sum dilations."""
    from tunnelqp.geometry.buffer import conservative_buffer
    from tunnelqp.geometry.ringops import certainly_convex
    from tunnelqp.geometry.rings import ring_arrays

    rng = np.random.default_rng(3)
    polys = []
    for _ in range(300):
        k = int(rng.integers(3, 12))
        pts = rng.normal(size=(k, 2)) * rng.uniform(0.1, 10.0)
        hull = shapely.convex_hull(shapely.multipoints(pts))
        if isinstance(hull, shapely.Polygon):
            polys += [hull, hull.reverse()]
        polys.append(shapely.Polygon(pts))  # random rings: often self-intersecting or concave
        angles = np.sort(rng.uniform(0, 2 * np.pi, k))
        radii = rng.uniform(0.2, 1.0, k)  # star-shaped, usually concave
        polys.append(shapely.Polygon(np.c_[radii * np.cos(angles), radii * np.sin(angles)]))
    star = np.arange(5) * 4 * np.pi / 5  # a pentagram: every turn left, winding twice
    polys.append(shapely.Polygon(np.c_[np.cos(star), np.sin(star)]))
    polys.append(shapely.Polygon([(0, 0), (1, 0), (2, 0), (2, 1), (0, 1)]))  # collinear vertex
    polys.append(shapely.Polygon([(0, 0), (1, 0), (1, 0), (1, 1), (0, 1)]))  # repeated vertex
    dilated = conservative_buffer(np.array([shapely.box(0, 0, 2, 1), shapely.Point(3, 3).buffer(
        0.5)], dtype=object), 0.3, method="auto")
    polys += list(dilated)
    arr = np.array(polys, dtype=object)
    flags = certainly_convex(*ring_arrays(arr))
    for g, ok in zip(arr, flags, strict=True):
        if ok:
            assert g.is_valid and abs(g.convex_hull.area - g.area) <= 1e-9 * g.convex_hull.area
    assert flags[:2].all() and flags[-2:].all()  # a hull, its reverse; the dilations
    assert not flags[-5:-2].any()  # pentagram, collinear vertex, repeated vertex
    assert flags.sum() >= 500 and not flags.all()


def _certain_test_polygons(rng):
    """Rings of every kind: random (often self-intersecting), star-shaped, on an integer grid
    (exact collinearity, touching and repeated vertices), circles, holes, multipolygons, a
    pentagram, a self-touching ring, tiny, huge and shifted coordinates."""
    polys = []
    for _ in range(200):
        k = int(rng.integers(3, 12))
        polys.append(shapely.Polygon(rng.normal(size=(k, 2)) * rng.uniform(0.1, 10.0)))
        polys.append(shapely.Polygon(rng.integers(0, 4, size=(k, 2)).astype(float)))
        angles = np.sort(rng.uniform(0, 2 * np.pi, k))
        radii = rng.uniform(0.2, 1.0, k)
        star = np.c_[radii * np.cos(angles), radii * np.sin(angles)]
        polys += [shapely.Polygon(star), shapely.Polygon(star * 1e-120),
                  shapely.Polygon(star + 1e7), shapely.Polygon(star[::-1])]
    star = np.arange(5) * 4 * np.pi / 5
    polys += [
        shapely.Polygon(np.c_[np.cos(star), np.sin(star)]),  # winds twice
        shapely.Polygon([(0, 0), (2, 0), (2, 2), (1, 0.0), (0, 2)]),  # touches itself
        shapely.Polygon([(0, 0), (1, 0), (1, 0), (1, 1), (0, 1)]),  # repeated vertex
        shapely.Polygon([(0, 0), (2, 0), (1, 0), (1, 1)]),  # folds back on an edge
        shapely.box(0, 0, 3, 3).difference(shapely.box(1, 1, 2, 2)),  # a hole
        shapely.MultiPolygon([shapely.box(0, 0, 1, 1), shapely.box(2, 0, 3, 1)]),
        shapely.Polygon(), shapely.box(0, 0, 1, 1), shapely.Point(0, 0).buffer(1.0),
    ]
    return polys


def test_certainly_valid_polygons_only_for_valid_polygons():
    """certainly_valid_polygons never says True for a geometry that check_obstacles rejects
    (shapely: not valid, empty, zero area), alone or in a list, and says True for the usual
    obstacles (boxes, circles, star-shaped rings, their dilations, every built-in scenario's
    obstacles at t = 0)."""
    from tunnelqp.geometry.buffer import conservative_buffer
    from tunnelqp.geometry.certain import certainly_valid_polygons
    from tunnelqp.scenarios import list_scenarios, load_scenario

    rng = np.random.default_rng(11)
    polys = _certain_test_polygons(rng)
    good = []
    for g in polys:
        ok = certainly_valid_polygons(np.array([g], dtype=object))
        if ok:
            assert g.is_valid and not g.is_empty and g.area > 0, g.wkt
            good.append(g)
    assert len(good) >= 600 and len(good) < len(polys)  # every valid star-shaped ring
    assert certainly_valid_polygons(np.array(good[:50], dtype=object))
    assert not certainly_valid_polygons(np.array([*good[:5], polys[-9]], dtype=object))
    scene = [o.dilate(0.25).at(0.0) for name, _ in list_scenarios()
             for o in load_scenario(name).obstacles]
    assert certainly_valid_polygons(np.array(scene, dtype=object))
    assert certainly_valid_polygons(conservative_buffer(np.array(good[:20], dtype=object), 0.3,
                                                        method="auto"))


def test_check_obstacles_with_the_certificate_is_check_obstacles():
    """check_obstacles with certify=certainly_valid_polygons (the workspace's cold call)
    accepts and rejects exactly what check_obstacles does, with the same message: the exact
    certificate (its convex rings without the edge sweep) only skips GEOS's checks.  Convex
    rings near degeneracy included: slivers, almost collinear vertices, huge offsets."""
    from tunnelqp.errors import InvalidObstacleError
    from tunnelqp.geometry.certain import certainly_valid_polygons
    from tunnelqp.validation import check_obstacles

    rng = np.random.default_rng(17)
    polys = _certain_test_polygons(rng)
    for _k in range(60):
        pts = rng.normal(size=(int(rng.integers(3, 10)), 2)) * 10.0 ** rng.uniform(-6, 3)
        hull = shapely.convex_hull(shapely.multipoints(pts + 10.0 ** rng.uniform(0, 9)))
        polys += [hull, shapely.affinity.scale(hull, 1.0, 10.0 ** -rng.uniform(6, 15))]
    polys += [shapely.Polygon([(0, 0), (1, 0), (1, 1e-9), (0, 1e-12)]),
              shapely.Polygon([(0, 0), (1, 0), (2, 1e-15), (2, 1), (0, 1)]),
              shapely.Polygon([(1e7, 0), (1e7 + 1, 0), (1e7 + 1, 1e-10)])]

    def outcome(g, **kw):
        try:
            return check_obstacles([g], **kw)[0] is g
        except InvalidObstacleError as exc:
            return str(exc)

    certified = 0
    for g in polys:
        assert outcome(g) == outcome(g, certify=certainly_valid_polygons), g.wkt
        certified += bool(certainly_valid_polygons(np.array([g], dtype=object)))
    assert certified >= 700


def test_ring_box_pairs_are_the_strtree_candidates():
    """ring_box_pairs gives the pairs i < j of an STRtree query of the polygons against
    themselves (closed envelopes: boxes touching at an edge or a corner meet, equal boxes
    meet; an empty ring meets nothing), on random polygons, boxes on an integer grid and
    repeated boxes."""
    from tunnelqp.geometry.ringops import ring_box_pairs
    from tunnelqp.geometry.rings import ring_arrays

    rng = np.random.default_rng(5)
    for trial in range(20):
        polys = []
        for _ in range(int(rng.integers(1, 40))):
            if rng.random() < 0.5:
                x, y = rng.integers(0, 6, 2)
                w, h = rng.integers(1, 3, 2)
                polys.append(shapely.box(x, y, x + w, y + h))
            else:
                c = rng.uniform(0, 6, 2)
                polys.append(shapely.convex_hull(shapely.multipoints(
                    c + rng.normal(size=(6, 2)) * rng.uniform(0.05, 1.5))))
        polys = [g for g in polys if isinstance(g, shapely.Polygon)]
        polys += [*polys[:2], shapely.Polygon()]  # repeated geometries, an empty one
        arr = np.array(polys, dtype=object)
        a, b = ring_box_pairs(*ring_arrays(arr))
        qa, qb = shapely.STRtree(arr).query(arr)
        want = {(int(i), int(j)) for i, j in zip(qa, qb, strict=True) if i < j}
        got = list(zip(a.tolist(), b.tolist(), strict=True))
        assert all(i < j for i, j in got)
        assert len(got) == len(set(got)) and set(got) == want, trial


def test_polyline_clear_is_shapely_intersects():
    """polyline_clear equals ``not any(shapely.intersects(polygons, line))`` on random and
    degenerate polylines (integer grid: touching vertices and edges, collinear overlaps, a
    single point, a path inside a polygon or a hole), and its certain kernel is never wrong:
    every True of polyline_misses is a disjoint pair for shapely; it decides most clear paths."""
    from tunnelqp.geometry.certain import polyline_clear, polyline_misses

    rng = np.random.default_rng(12)
    polys = [g for g in _certain_test_polygons(rng) if g.is_valid and not g.is_empty]
    certain = clear = 0
    for trial in range(3000):
        k = int(rng.integers(1, 4))
        group = np.array([polys[i] for i in rng.integers(0, len(polys), k)], dtype=object)
        m = int(rng.integers(1, 8))
        if trial % 3 == 0:
            pts = rng.integers(-1, 5, size=(m, 2)).astype(float)
        else:
            pts = rng.normal(size=(m, 2)) * 3.0 + rng.normal(size=2) * 5.0
        line = shapely.linestrings(pts) if np.any(pts != pts[0]) else shapely.points(pts[0])
        expected = not bool(shapely.intersects(group, line).any())
        assert polyline_clear(group, pts) == expected, (trial, pts.tolist())
        if polyline_misses(shapely.get_coordinates(group), pts):
            assert expected, (trial, pts.tolist(), [g.wkt for g in group])
            certain += 1
        clear += expected
    # the kernel is a shortcut, so what it must do is never be wrong (above); that it is worth
    # calling: it decides 60 % of this mix's clear cases (1,496 of 2,506), the rest go to shapely
    assert clear > 500 and certain >= 0.5 * clear


def test_polyline_verdict_is_never_wrong_when_certain():
    """polyline_verdict (the one three-way kernel of the misses test and the waypoint
    bisection) on random segments and polylines among random, grid, star-shaped, holed and
    multi-part polygons: 0 only where shapely finds them disjoint, 1 only where it finds them
    intersecting; without ``hits`` it never says 1 and says 0 exactly where it does with them
    (polyline_misses_loops is that 0); it decides most of either kind."""
    from tunnelqp.geometry.certain import loop_boxes, polyline_misses_loops, polyline_verdict

    rng = np.random.default_rng(14)
    polys = [g for g in _certain_test_polygons(rng) if g.is_valid and not g.is_empty]
    said = {0: 0, 1: 0, -1: 0}
    met = 0  # segments that meet a polygon (shapely)
    for trial in range(3000):
        group = np.array([polys[i] for i in rng.integers(0, len(polys), int(rng.integers(1, 4)))],
                         dtype=object)
        m = 2 if trial % 2 else int(rng.integers(2, 6))
        pts = (rng.integers(-1, 5, size=(m, 2)).astype(float) if trial % 3 == 0
               else rng.normal(size=(m, 2)) * 3.0 + rng.normal(size=2) * 2.0)
        if np.all(pts == pts[0]):
            continue
        xy = shapely.get_coordinates(group)
        ends, boxes = loop_boxes(xy)
        v = polyline_verdict(xy, ends, boxes, pts, True)
        meets = bool(shapely.intersects(group, shapely.linestrings(pts)).any())
        if v == 0:
            assert not meets, (trial, pts.tolist(), [g.wkt for g in group])
        elif v == 1:
            assert meets, (trial, pts.tolist(), [g.wkt for g in group])
        said[v] += 1
        met += meets
        w = polyline_verdict(xy, ends, boxes, pts, False)
        assert w == (0 if v == 0 else -1)
        assert polyline_misses_loops(xy, ends, boxes, pts) == (v == 0)
    # worth calling: on this mix it certifies 57 % of the clear polylines (1,364 of 2,393)
    # and 60 % of those that meet a polygon (356 of 590: the others lie inside one, or
    # touch)
    clear = sum(said.values()) - met
    assert met > 300 and said[0] >= 0.5 * clear and said[1] >= 0.5 * met


def test_polyline_checker_is_polyline_clear():
    """PolylineChecker (loop boxes kept for repeated polygons) answers as polyline_clear, for
    the same polygons again (as a tuple or a new list), new ones and a changed order."""
    from tunnelqp.geometry.certain import PolylineChecker, polyline_clear

    rng = np.random.default_rng(13)
    polys = [g for g in _certain_test_polygons(rng) if g.is_valid and not g.is_empty]
    check = PolylineChecker()
    group = tuple(polys[i] for i in rng.integers(0, len(polys), 3))
    for trial in range(600):
        if trial % 20 == 0:  # a new tuple now and then, repeated in between
            group = tuple(polys[i] for i in rng.integers(0, len(polys), int(rng.integers(1, 6))))
        m = int(rng.integers(1, 8))
        pts = (rng.integers(-1, 5, size=(m, 2)).astype(float) if trial % 3 == 0
               else rng.normal(size=(m, 2)) * 3.0 + rng.normal(size=2) * 5.0)
        arr = np.array(group, dtype=object)
        expected = polyline_clear(arr, pts)
        assert check(group, pts) == expected, (trial, pts.tolist())
        assert check(list(group), pts) == expected
        assert check(group[::-1], pts) == expected
    assert check((), np.zeros((2, 2)))


def _dense_scene(rng, n):
    """n intersecting circles, ellipses and rotated L shapes at one per 9 m^2 (the workspace
    benchmark's random scenes), with a start and goal outside them."""
    from tunnelqp.geometry.buffer import conservative_buffer

    size = 3.0 * np.sqrt(n)
    body = []
    for _ in range(n):
        c = rng.uniform(0, size, 2)
        k = rng.integers(3)
        if k == 0:
            body.append(shapely.Point(c).buffer(rng.uniform(0.2, 1.0)))
        elif k == 1:
            g = shapely.affinity.scale(shapely.Point(0, 0).buffer(1.0), *rng.uniform(0.2, 1.2, 2))
            body.append(shapely.affinity.translate(
                shapely.affinity.rotate(g, rng.uniform(0, 180), origin=(0, 0)), *c))
        else:
            w, h, th = rng.uniform(0.8, 2.0), rng.uniform(0.8, 2.0), rng.uniform(0.15, 0.35)
            g = shapely.Polygon([(0, 0), (w, 0), (w, h), (w - th, h), (w - th, th), (th, th),
                                 (th, h), (0, h)])
            body.append(shapely.affinity.translate(
                shapely.affinity.rotate(g, rng.uniform(0, 360), origin=(0, 0)), *c))
    obs = list(conservative_buffer(np.array(body, dtype=object), 0.25))
    union = shapely.union_all(obs)
    free = [p for p in rng.uniform(-1, size + 1, (200, 2))
            if shapely.distance(union, shapely.Point(p)) > 0.4]
    return obs, free[0], free[1]


def test_rings_meet_is_shapely_intersects():
    """rings_meet's certain answers are shapely's ``intersects`` and polygons_intersect is
    shapely's answer for every pair, on real inputs: the rho-dilated obstacles of dense random
    scenes and their star worlds' polygons against each other's convex hulls (the
    connectivity graph's and the convexification's pairs), and on valid polygons of the
    integer grid (shared edges and vertices, containment without contact).  It decides every
    real pair but a few."""
    from tunnelqp.geometry.certain import polygons_intersect, rings_meet
    from tunnelqp.geometry.ringops import ring_box_pairs
    from tunnelqp.geometry.rings import ring_arrays
    from tunnelqp.world import WorldCache, modify_workspace

    rng = np.random.default_rng(21)
    sets = []
    for n in (15, 40, 80, 80):
        obs, p, goal = _dense_scene(rng, n)
        w = modify_workspace(obs, p, goal, budget=10.0, cache=WorldCache())
        sets.append((np.array(w.dilated, dtype=object), 0))
        stars = w.polygons
        sets.append((np.concatenate([stars, shapely.convex_hull(stars)]), len(stars)))
    grid = [g for g in _certain_test_polygons(rng)[:400:4]
            if g.is_valid and not g.is_empty and shapely.get_num_interior_rings(g) == 0
            and isinstance(g, shapely.Polygon) and abs(g.bounds[0]) < 100]
    grid += [shapely.box(0, 0, 4, 4), shapely.box(1, 1, 2, 2), shapely.box(4, 0, 5, 1),
             shapely.box(5, 1, 6, 2), shapely.box(1, 1, 3, 3)]
    sets.append((np.array(grid, dtype=object), None))
    decided = total = 0
    for arr, real in sets:  # real: the offset of the hulls (0: none), None: the grid
        arr = shapely.orient_polygons(arr)
        rings = ring_arrays(arr)
        a, b = ring_box_pairs(*rings)
        want = shapely.intersects(arr[a], arr[b])
        v = rings_meet(*rings, *rings, a, b)
        assert ((v == 1) <= want).all() and ((v == 0) <= ~want).all()
        assert (polygons_intersect(arr, arr, rings, rings, a, b) == want).all()
        if real is not None:  # not a star against its own hull (they share vertices)
            own = b - a == real
            decided += int((v[~own] >= 0).sum())
            total += int((~own).sum())
    assert total > 300 and decided >= 0.98 * total
    # containment without contact, and a pair that only touches at a corner
    box = np.array([shapely.box(0, 0, 4, 4), shapely.box(1, 1, 2, 2), shapely.box(4, 4, 5, 5)],
                   dtype=object)
    rings = ring_arrays(box)
    i, j = np.array([0, 1, 0]), np.array([1, 0, 2])
    assert rings_meet(*rings, *rings, i, j).tolist() == [1, 1, -1]
    assert polygons_intersect(box, box, rings, rings, i, j).tolist() == [True, True, True]


def test_point_distances_are_geos():
    """point_distances is ``shapely.distance`` bit for bit on real inputs: the obstacles of
    dense random scenes, from random points, their vertices, points on their edges (on the
    boundary: distance 0) and points inside."""
    from tunnelqp.geometry.nearest import point_distances
    from tunnelqp.geometry.rings import ring_arrays

    rng = np.random.default_rng(22)
    for n in (10, 40):
        arr = np.array(_dense_scene(rng, n)[0], dtype=object)
        xy, off = ring_arrays(arr)
        lo, hi = xy.min(axis=0) - 1.0, xy.max(axis=0) + 1.0
        edge = 0.5 * (xy[:-1] + xy[1:])
        pts = np.concatenate([rng.uniform(lo, hi, (60, 2)), xy[rng.integers(len(xy), size=20)],
                              edge[rng.integers(len(edge), size=20)],
                              shapely.get_coordinates(shapely.point_on_surface(arr[:10]))])
        for q in pts:
            d = point_distances(arr, xy, off, q)
            assert d.tobytes() == shapely.distance(arr, shapely.points(q)).tobytes()


@kernel
def _cyclic_table(lo, hi, n):
    """cyclic(i, n) for i in [lo, hi), compiled (an internal kernel is called from kernels)."""
    out = np.empty(hi - lo, dtype=np.int64)
    for i in range(lo, hi):
        out[i - lo] = cyclic(i, n)
    return out


def test_cyclic_is_the_python_modulo():
    """cyclic(i, n) is Python's ``i % n`` for every n in 1..9 and i far outside the range
    where it avoids the division (-n <= i < 2n) too."""
    for n in range(1, 10):
        assert _cyclic_table(-4 * n, 5 * n, n).tolist() == [i % n for i in range(-4 * n, 5 * n)]


@kernel
def _orientations(pts):
    """certain_orientation of each row (ax, ay, bx, by, px, py), compiled."""
    out = np.empty(len(pts), dtype=np.int64)
    for i in range(len(pts)):
        ax, ay, bx, by, px, py = pts[i, 0], pts[i, 1], pts[i, 2], pts[i, 3], pts[i, 4], pts[i, 5]
        out[i] = certain_orientation(ax, ay, bx, by, px, py)
    return out


def test_certain_orientation_separates_right_from_collinear():
    """On small integer inputs a nonzero exact determinant is always called, with its sign
    (1 left, -1 right); a zero one is 0 (collinear) or 2 (too close to call), never a side.
    On near-collinear float triples the answer is the exact rational determinant's sign or 2."""
    from fractions import Fraction

    rng = np.random.default_rng(7)
    pts = rng.integers(-3, 4, size=(600, 6)).astype(float)
    exact = ((pts[:, 2] - pts[:, 0]) * (pts[:, 5] - pts[:, 1])
             - (pts[:, 3] - pts[:, 1]) * (pts[:, 4] - pts[:, 0]))
    got = _orientations(pts)
    side = exact != 0
    assert (got[side] == np.sign(exact[side])).all()
    assert np.isin(got[~side], (0, 2)).all()
    assert {-1, 1} <= set(got[side].tolist()) and 0 in got[~side]  # every answer occurs
    near = np.array([[0.0, 0.0, 1.0, 1.0, 0.5 + k * 2.0**-53, 0.5] for k in range(-4, 5)])
    got = _orientations(near)
    for row, o in zip(near, got, strict=True):
        ax, ay, bx, by, px, py = (Fraction(v) for v in row)
        d = (bx - ax) * (py - ay) - (by - ay) * (px - ax)
        assert o == 2 or o == (d > 0) - (d < 0), (row, o)

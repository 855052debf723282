"""Every defensive branch of the star-world construction, exercised on purpose.

The star union of a cluster is computed as the radial envelope of its hull pieces about the
reference point x_r; the result is accepted only if it passes the radial check, else the
polygon of the ring is tried, else GEOS ``union_all`` of the pieces followed by the strict
star-shapedness check; a star hull that meets r0 or rg makes the whole world fall back.  On
ordinary scenes none of these branches runs (0 of 1153 calls in the suite of issue 17), so
they are driven here with inputs that need them:

* degenerate kernels (collinear, coincident or 1e-13-wide triangles, x_r on the polygon's
  boundary) into the star union: the envelope fails the radial check, the GEOS fallback runs;
  the result must be None or a polygon starshaped w.r.t. x_r (interior point, every ray meets
  the boundary in one connected piece) by the shapely ray check (``conftest.ray_starshaped``),
  covering the input polygon and inside its star hull;
* a cluster whose kernel triangle is (deliberately, by substituting ``kernel_triangle``) so
  large that its star hull contains r0: the world must fall back, with r0 and rg free.

The star union's pieces are public names of ``tunnelqp.world.envelope``; the one private
function needed (the cluster starification, whose ``kernel_triangle`` is substituted) is looked
up by name in whichever tunnelqp module defines it (``conftest.library_function``).
"""

from __future__ import annotations

import sys

import numpy as np
import pytest
import shapely
from conftest import library_function, radial_polygon, radial_polygon_xy, ray_starshaped

from tunnelqp.geometry.rings import ring_arrays
from tunnelqp.starworld import cluster_and_starify
from tunnelqp.world.envelope import star_union, star_union_ring
from tunnelqp.world.starhull import kernel_triangle


def starify_module():
    """The module whose ``kernel_triangle`` the cluster starification calls (wherever the
    restructuring puts it)."""
    return sys.modules[library_function("_starify_cluster").__module__]


U_SHAPE = shapely.Polygon([(0, 0), (4, 0), (4, 3), (3, 3), (3, 1), (1, 1), (1, 3), (0, 3)])


def degenerate_cases():
    """(polygon, K, xr, label) whose star-union envelope fails the radial check."""
    rng = np.random.default_rng(0)
    cases = []
    for it in range(400):
        P = shapely.orient_polygons(U_SHAPE if it % 2 else
                                    radial_polygon(rng, int(rng.integers(4, 12)), 0.3, 2.0))
        if not P.is_valid:
            continue
        c = np.array(P.representative_point().coords[0])
        kind = it % 4
        if kind == 0:  # collinear kernel "triangle", x_r at one of its points
            d = rng.normal(size=2)
            d /= np.linalg.norm(d)
            K = c + np.outer([-1, 0, 1], d) * rng.uniform(1e-9, 0.2)
            xr = K[int(rng.integers(3))]
        elif kind == 1:  # two coincident vertices, x_r at them
            K = c + rng.normal(size=(3, 2)) * 0.1
            K[1] = K[0]
            xr = K[0]
        elif kind == 2:  # a triangle 1e-13 wide
            K = c + rng.normal(size=(3, 2)) * 1e-13
            xr = c
        else:  # x_r (a vertex of K) on the polygon's boundary
            b = np.array(P.exterior.interpolate(rng.uniform(0, P.exterior.length)).coords[0])
            K = b + rng.normal(size=(3, 2)) * 0.05
            K[0] = b
            xr = b
        cases.append((P, K, xr, f"case {it} kind {kind}"))
    return cases


CASES = degenerate_cases()


def test_degenerate_kernels_reach_every_fallback_branch_and_stay_valid():
    reached = {"envelope_rejected": 0, "geos_star": 0, "none": 0}
    for P, K, xr, label in CASES:
        polys = np.array([P], dtype=object)
        xy, off = ring_arrays(polys)
        conv = np.array([False])
        K = np.ascontiguousarray(K, dtype=float)
        ok, _ = star_union_ring(xy, off, conv, K, float(xr[0]), float(xr[1]))
        if ok:
            continue
        reached["envelope_rejected"] += 1
        S = star_union(polys, xy, off, conv, K, np.asarray(xr, dtype=float))
        if S is None:
            reached["none"] += 1
            continue
        reached["geos_star"] += 1
        # strict up to edges collinear with xr in floating point: with such kernels the
        # library's angular predicate accepts them (docs/design/testing.md, findings)
        bad = ray_starshaped(S, xr, radial_edges=True)
        assert not bad, f"{label}: star union not starshaped w.r.t. xr: {bad}"
        left = shapely.difference(P, S).area
        assert left <= 1e-9 * P.area, f"{label}: star union misses {left:.3g} of the polygon"
        # and it is no larger than the star hull SH_K(P) = union of conv(K + e), e the edges
        v = shapely.get_coordinates(P.exterior)
        hulls = shapely.convex_hull(shapely.multipoints(
            [np.vstack([K, v[i], v[i + 1]]) for i in range(len(v) - 1)]))
        extra = shapely.difference(S, shapely.union_all(hulls)).area
        assert extra <= 1e-9 * S.area, f"{label}: star union exceeds the star hull by {extra}"
    # the branches this test exists for did run
    assert reached["envelope_rejected"] >= 50, reached
    assert reached["geos_star"] >= 10 and reached["none"] >= 10, reached


def test_star_hull_containing_r0_makes_the_world_fall_back(monkeypatch):
    """Substitute a kernel triangle 40 times too large (its star hull reaches r0): the check
    "star hull contains r0 or rg" must reject it; the fallback world keeps r0 and rg free."""
    module = starify_module()
    original = module.kernel_triangle

    def huge_triangle(centre, distance, epsilon):
        K = original(centre, distance, epsilon)
        c = np.asarray(centre, dtype=float)
        return c + 40.0 * (K - c)

    r0, rg = np.array([2.0, 2.0]), np.array([2.0, 5.0])  # r0 inside the U's slot, rg above
    honest = cluster_and_starify([U_SHAPE], r0, rg, epsilon=0.3, budget=5.0)
    assert honest.status == "complete", honest.reason
    monkeypatch.setattr(module, "kernel_triangle", huge_triangle)
    w = cluster_and_starify([U_SHAPE], r0, rg, epsilon=0.3, budget=5.0)
    polys = w.polygons
    assert len(polys)
    pts = shapely.points([r0, rg])
    assert not shapely.intersects(polys[:, None], pts[None, :]).any(), (w.status, w.reason)
    assert w.status == "fallback" and "r0 or rg" in w.reason, (w.status, w.reason)
    for o in w.obstacles:
        assert not ray_starshaped(o.polygon, o.xr), o.members
    # F* = F: the fallback blocks nothing beyond the input
    assert shapely.difference(shapely.union_all(polys), U_SHAPE).area <= 1e-9


@pytest.mark.parametrize("side", [0, 1])
def test_huge_kernel_with_goal_inside_falls_back(monkeypatch, side):
    """The same with rg (not r0) swallowed by the oversized star hull."""
    module = starify_module()
    original = module.kernel_triangle
    monkeypatch.setattr(module, "kernel_triangle", lambda c, d, e: np.asarray(c, dtype=float)
                        + 40.0 * (original(c, d, e) - np.asarray(c, dtype=float)))
    r0, rg = (np.array([2.0, 5.0]), np.array([2.0, 2.0])) if side == 0 else (
        np.array([-1.0, 1.5]), np.array([2.0, 2.0]))
    w = cluster_and_starify([U_SHAPE], r0, rg, epsilon=0.3, budget=5.0)
    pts = shapely.points([r0, rg])
    assert not shapely.intersects(w.polygons[:, None], pts[None, :]).any(), w.reason
    assert w.status == "fallback", w.reason


@pytest.mark.parametrize("kind", ["repeated_vertex", "collinear_vertex", "antenna"])
def test_degenerate_rings_give_a_valid_star_union(kind):
    """Rings with a repeated vertex, an extra vertex in the middle of an edge, or a zero-width
    antenna (out and back along one line; an invalid polygon) into the star union with an
    ordinary kernel triangle: the result is starshaped w.r.t. x_r and covers the input."""
    rng = np.random.default_rng({"repeated_vertex": 1, "collinear_vertex": 2, "antenna": 3}[kind])
    for trial in range(60):
        v = radial_polygon_xy(rng, int(rng.integers(4, 10)), 0.3, 2.0)
        if not shapely.Polygon(v).is_valid:
            continue
        j = int(rng.integers(len(v)))
        if kind == "repeated_vertex":
            v = np.insert(v, j, v[j], axis=0)
        elif kind == "collinear_vertex":
            v = np.insert(v, j + 1, 0.5 * (v[j] + v[(j + 1) % len(v)]), axis=0)
        else:
            v = np.insert(v, j + 1, [1.5 * v[j], v[j]], axis=0)
        P = shapely.orient_polygons(shapely.Polygon(v))
        polys = np.array([P], dtype=object)
        xy, off = ring_arrays(polys)
        xr = rng.normal(size=2) * 0.1
        K = kernel_triangle(xr, 0.2, 0.2)
        S = star_union(polys, xy, off, np.array([False]), K, xr)
        what = f"seed={kind} trial={trial}"
        assert S is not None, what
        bad = ray_starshaped(S, xr, radial_edges=True)
        assert not bad, f"{what}: {bad}"
        body = shapely.make_valid(P)
        assert shapely.difference(body, S).area <= 1e-9 * max(body.area, 1e-9), what

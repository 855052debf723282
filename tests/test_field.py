"""Tests of tunnelqp.field: packing, Gamma, the guiding field (numba vs numpy), segment tests."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from conftest import ray_starshaped

from tunnelqp.errors import InvalidObstacleError, InvalidParameterError
from tunnelqp.field import (
    WorldPacker,
    distance_gamma,
    field,
    field_reference,
    pack_world,
    polyline_clear_kernel,
    segments_clear,
)
from tunnelqp.testing import random_star_world
from tunnelqp.world.types import StarObstacle, StarWorld


def _boundary_samples(world, rng, per_obstacle=20):
    """Points on edge interiors with the edge's outward normal and owning obstacle."""
    pts, normals = [], []
    for ob in world.obstacles:
        ring = shapely.get_coordinates(shapely.orient_polygons(ob.polygon).exterior)
        j = rng.integers(0, len(ring) - 1, per_obstacle)
        t = rng.uniform(0.05, 0.95, per_obstacle)
        a, b = ring[j], ring[j + 1]
        e = b - a
        pts.append(a + t[:, None] * e)
        normals.append(np.c_[e[:, 1], -e[:, 0]] / np.linalg.norm(e, axis=1)[:, None])
    return np.vstack(pts), np.vstack(normals)


@pytest.mark.parametrize("seed", range(25))
def test_numba_matches_numpy_reference(seed):
    rng = np.random.default_rng(seed)
    w = random_star_world(rng, int(rng.integers(1, 15)))
    pw = pack_world(w)
    pts = rng.uniform(-1, 11, (800, 2))
    bpts, _ = _boundary_samples(w, rng, 5)
    pts = np.vstack([pts, bpts, w.reference_points, w.rg[None]])
    crep = float(rng.choice([0.5, 1.0, 1.5]))
    react = float(rng.choice([0.5, 1.0, 2.0]))
    for normalised in (True, False):
        a = field(pw, pts, w.rg, crep=crep, reactivity=react, normalised=normalised)
        b = field_reference(w, pts, w.rg, crep=crep, reactivity=react, normalised=normalised)
        assert a.shape == (len(pts), 2)
        assert np.all(np.isfinite(a))
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)


def test_no_obstacles_points_straight_at_goal():
    rng = np.random.default_rng(1)
    w = StarWorld(obstacles=(), rho=0.3, r0=np.zeros(2), rg=np.array([3.0, -2.0]))
    pts = rng.normal(size=(500, 2)) * 5
    d = w.rg - pts
    np.testing.assert_allclose(field(w, pts, w.rg), d / np.linalg.norm(d, axis=1)[:, None],
                               atol=1e-14)
    np.testing.assert_allclose(field(w, pts, w.rg, normalised=False), d, atol=1e-12)
    assert np.array_equal(field(w, w.rg, w.rg), np.zeros((1, 2)))


@pytest.mark.parametrize("seed", range(6))
def test_far_away_the_field_tends_to_the_attractor(seed):
    rng = np.random.default_rng(50 + seed)
    w = random_star_world(rng, 5)
    far = rng.normal(size=(100, 2))
    far = 1e5 * far / np.linalg.norm(far, axis=1)[:, None]
    goal = far[0] + 1.0
    d = goal - far[1:]
    np.testing.assert_allclose(field(w, far[1:], goal), d / np.linalg.norm(d, axis=1)[:, None],
                               atol=1e-3)


def test_on_boundary_the_field_is_tangent_or_outward_over_many_worlds():
    # crep = 1: on a boundary lambda_r = 0 where the obstacle is ahead (n.f_a < 0), so the
    # field is tangent there, and it never points inwards anywhere on a boundary.
    worst = 0.0
    n_tangent = 0
    for seed in range(200):
        rng = np.random.default_rng(1000 + seed)
        w = random_star_world(rng, int(rng.integers(1, 10)))
        pts, nrm = _boundary_samples(w, rng, 10)
        goal = w.rg
        f = field(w, pts, goal)
        fa = goal - pts
        ahead = np.einsum("ij,ij->i", nrm, fa) < 0
        nf = np.einsum("ij,ij->i", nrm, f)
        assert np.all(nf >= -1e-9), seed
        assert np.all(np.abs(nf[ahead]) <= 1e-9), seed
        np.testing.assert_allclose(np.linalg.norm(f, axis=1), 1.0, atol=1e-12)
        worst = min(worst, float(nf.min()))
        n_tangent += int(ahead.sum())
    assert n_tangent > 1000


def test_near_a_boundary_the_field_does_not_point_into_the_obstacle():
    for seed in range(200):
        rng = np.random.default_rng(5000 + seed)
        w = random_star_world(rng, int(rng.integers(1, 10)))
        pts, nrm = _boundary_samples(w, rng, 10)
        owner = np.repeat(np.arange(len(w.obstacles)), 10)
        xr = w.reference_points[owner]
        delta = 10.0 ** rng.uniform(-12, -9, len(pts))
        near = xr + (1.0 + delta)[:, None] * (pts - xr)
        f = field(w, near, w.rg)
        assert np.all(np.einsum("ij,ij->i", nrm, f) >= -1e-6), seed


def test_singular_points_have_defined_values():
    rng = np.random.default_rng(3)
    w = random_star_world(rng, 6)
    xr = w.reference_points
    # at a reference point: f_a
    d = w.rg - xr
    np.testing.assert_allclose(field(w, xr, w.rg), d / np.linalg.norm(d, axis=1)[:, None])
    # strictly inside: the outward ray direction (unit), also when not normalised
    inside = xr + 0.3 * (np.array([o.polygon.exterior.coords[0] for o in w.obstacles]) - xr)
    mu = (inside - xr) / np.linalg.norm(inside - xr, axis=1)[:, None]
    np.testing.assert_allclose(field(w, inside, w.rg), mu, atol=1e-12)
    np.testing.assert_allclose(field(w, inside, w.rg, normalised=False), mu, atol=1e-12)
    # at the goal: zero
    assert np.array_equal(field(w, w.rg, w.rg), np.zeros((1, 2)))


@pytest.mark.parametrize("seed", range(20))
def test_gamma_classifies_inside_outside_and_boundary(seed):
    rng = np.random.default_rng(200 + seed)
    w = random_star_world(rng, 10)
    pts = rng.uniform(0, 10, (3000, 2))
    G = distance_gamma(w, pts)
    assert G.shape == (3000, len(w.obstacles))
    inside = shapely.contains_xy(shapely.union_all(w.polygons), pts[:, 0], pts[:, 1])
    np.testing.assert_array_equal(G.min(axis=1) < 1.0, inside)
    bpts, _ = _boundary_samples(w, rng, 10)
    np.testing.assert_allclose(distance_gamma(w, bpts).min(axis=1), 1.0, atol=1e-12)
    # Gamma grows like the squared radial scale
    xr = w.reference_points[0]
    q = xr + 3.0 * (bpts[:10] - xr)
    np.testing.assert_allclose(distance_gamma(w, q)[:, 0], 9.0, rtol=1e-9)


@pytest.mark.parametrize("seed", range(30))
def test_segments_clear_agrees_with_shapely(seed):
    rng = np.random.default_rng(300 + seed)
    w = random_star_world(rng, int(rng.integers(1, 20)))
    a = rng.uniform(0, 10, (400, 2))
    b = a + rng.normal(scale=rng.choice([0.1, 1.0, 4.0]), size=(400, 2))
    # include segments ending exactly on a boundary: they touch, so they are not clear
    bpts, _ = _boundary_samples(w, rng, 2)
    a = np.vstack([a, bpts + 1.0])
    b = np.vstack([b, bpts])
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    expected = ~shapely.intersects(lines, shapely.union_all(w.polygons))
    expected[-len(bpts):] = False
    np.testing.assert_array_equal(segments_clear(w, a, b), expected)


@pytest.mark.parametrize("seed", range(30))
def test_polyline_clear_is_all_of_segments_clear(seed):
    """The path buffering's polyline test (end-point Gamma carried to the next segment,
    stopping at the first hit) answers ``all(segments_clear)`` of the polyline's segments:
    random walks of short and long steps (clear and blocked ones, both met), walks through
    boundary points (touching: blocked) and a walk of repeated vertices."""
    rng = np.random.default_rng(900 + seed)
    w = random_star_world(rng, int(rng.integers(1, 20)))
    pw = pack_world(w)
    bpts, _ = _boundary_samples(w, rng, 2)
    seen = set()
    for q in range(60):
        n = int(rng.integers(2, 80))
        P = np.cumsum(rng.normal(scale=rng.choice([0.005, 0.05, 0.5]), size=(n, 2)), axis=0)
        P += rng.uniform(0, 10, 2)
        if q % 10 == 0:  # a vertex on an obstacle's boundary
            P[n // 2] = bpts[q % len(bpts)]
        if q % 10 == 1:
            P = np.repeat(P, 2, axis=0)  # zero-length segments
        P = np.ascontiguousarray(P)
        expected = bool(np.all(segments_clear(w, P[:-1], P[1:])))
        got = polyline_clear_kernel(P, pw.vx, pw.vy, pw.ang, pw.off, pw.xr, pw.rad, 1e-12)
        assert got == expected
        seen.add(expected)
    assert seen == {True, False}


def test_world_packer_packs_a_new_obstacle_tuple_only():
    """WorldPacker gives pack_world's arrays; a world reused with its predecessor's tuple of
    star obstacles (dataclasses.replace) gets the same PackedWorld, a new tuple a new one."""
    import dataclasses

    rng = np.random.default_rng(3)
    pack = WorldPacker()
    w = random_star_world(rng, 6)
    pw = pack(w)
    ref = pack_world(w)
    assert all(np.array_equal(getattr(pw, k), getattr(ref, k))
               for k in ("vx", "vy", "ang", "off", "xr", "rad"))
    assert pack(dataclasses.replace(w, rho=0.1, r0=w.r0 + 0.01)) is pw
    w2 = dataclasses.replace(w, obstacles=tuple(w.obstacles[:3]))
    assert pack(w2) is not pw and pack(w2).n == 3
    assert pack(list(w.obstacles)).n == 6  # a plain sequence: packed every call


def test_pack_world_orders_vertices_and_rejects_non_starshaped():
    # clockwise input is accepted and packed counter-clockwise with increasing angles
    sq = shapely.Polygon([(0, 0), (0, 1), (1, 1), (1, 0)])
    w = StarWorld(obstacles=(StarObstacle(sq, np.array([0.5, 0.5]), (0,)),), rho=0.3,
                  r0=np.array([-1.0, 0]), rg=np.array([2.0, 0]))
    pw = pack_world(w)
    assert pw.n == 1 and pw.off.tolist() == [0, 5]
    assert np.all(np.diff(pw.ang) > 0) and np.isclose(pw.ang[-1] - pw.ang[0], 2 * np.pi)
    # reference point outside the polygon
    bad = StarWorld(obstacles=(StarObstacle(sq, np.array([2.0, 0.5]), (0,)),), rho=0.3,
                    r0=np.zeros(2), rg=np.ones(2))
    with pytest.raises(InvalidObstacleError, match="starshaped"):
        pack_world(bad)
    # a U shape is not starshaped w.r.t. a point in its bottom bar's left corner region
    u = shapely.Polygon([(0, 0), (3, 0), (3, 3), (2, 3), (2, 1), (1, 1), (1, 3), (0, 3)])
    with pytest.raises(InvalidObstacleError, match="obstacle 0"):
        pack_world([StarObstacle(u, np.array([0.5, 2.5]), (0,))])
    # reference point on the boundary: not strictly starshaped
    with pytest.raises(InvalidObstacleError):
        pack_world([StarObstacle(sq, np.array([0.0, 0.5]), (0,))])


def test_bad_arguments_raise_clear_errors():
    w = random_star_world(np.random.default_rng(0), 3)
    with pytest.raises(InvalidParameterError, match="points"):
        field(w, np.zeros((3, 3)), w.rg)
    with pytest.raises(InvalidParameterError, match="finite"):
        field(w, [[np.nan, 0.0]], w.rg)
    with pytest.raises(InvalidParameterError, match="reactivity"):
        field(w, [[0.0, 0.0]], w.rg, reactivity=0.0)
    with pytest.raises(InvalidParameterError, match="crep"):
        field(w, [[0.0, 0.0]], w.rg, crep=-1.0)


def test_packing_and_starworld_share_one_strict_predicate():
    """pack_world and starworld.is_strictly_starshaped agree, including the borderline cases
    that used to differ: a reference point on an edge (an angular step of exactly pi), a
    repeated vertex (a zero step) and either orientation of the ring."""
    from tunnelqp.world.starhull import is_strictly_starshaped

    tri = shapely.Polygon([(-1.0, 0.0), (1.0, 0.0), (0.0, 1.0)])
    cases = [
        (tri, (0.0, 0.0)),  # on the edge: step of exactly pi seen from xr
        (tri, (0.0, 0.1)),
        (tri, (0.0, 1e-12)),
        (shapely.Polygon([(0, 0), (1, 0), (1, 0), (1, 1), (0, 1)]), (0.5, 0.5)),
        (shapely.Polygon([(0, 0), (0, 1), (1, 1), (1, 0)]), (0.5, 0.5)),  # clockwise
        (shapely.Polygon([(0, 0), (3, 0), (3, 3), (2, 3), (2, 1), (1, 1), (1, 3), (0, 3)]),
         (1.5, 0.5)),
        (shapely.Polygon([(0, 0), (3, 0), (3, 3), (2, 3), (2, 1), (1, 1), (1, 3), (0, 3)]),
         (0.5, 2.5)),
    ]
    rng = np.random.default_rng(7)
    for _ in range(200):  # random star-ish rings about random points, some not starshaped
        n = int(rng.integers(3, 12))
        th = np.sort(rng.uniform(0, 2 * np.pi, n))
        r = rng.uniform(0.2, 1.0, n)
        P = shapely.Polygon(np.c_[r * np.cos(th), r * np.sin(th)])
        if P.is_valid and P.area > 0:
            cases.append((P, tuple(rng.uniform(-0.3, 0.3, 2))))
    n_ok = 0
    for P, xr in cases:
        star = is_strictly_starshaped(P, xr)
        try:
            pack_world([StarObstacle(P, np.array(xr, dtype=float), (0,))])
            packed = True
        except InvalidObstacleError:
            packed = False
        assert star == packed, (P.wkt, xr)
        # independently of the shared predicate: shapely rays from xr (conftest)
        indep = ray_starshaped(P, xr)
        assert not (star and indep), f"claimed strictly starshaped, rays say {indep}: {P.wkt}"
        v = shapely.get_coordinates(P.exterior)[:-1]
        if len(np.unique(v, axis=0)) == len(v):  # (a repeated vertex is rejected on purpose)
            assert star == (indep == ""), (P.wkt, xr, indep)
        n_ok += star
    assert not is_strictly_starshaped(tri, (0.0, 0.0))
    assert 10 < n_ok < len(cases) - 10  # both outcomes are exercised


def test_tunnelqp_field_is_the_module_and_calls_the_function():
    import sys

    import tunnelqp

    w = random_star_world(np.random.default_rng(1), 3)
    pts = np.array([[0.5, 0.5], [9.5, 9.5]])
    assert tunnelqp.field is sys.modules["tunnelqp.field"]
    assert tunnelqp.field.pack_world is pack_world
    assert np.array_equal(tunnelqp.field(w, pts, w.rg), field(w, pts, w.rg))

"""Guarantee: the workspace modification returns a valid star world.

For random scenes (circles, ellipses, U/L shapes and random radial polygons that intersect and
cluster), ``modify_workspace`` must return obstacles that are

* strictly starshaped w.r.t. their reference point ``xr``, checked by shapely rays alone
  (``conftest.ray_starshaped``: every ray from ``xr`` meets the boundary exactly once; the
  library's predicate ``radial_ring_ok`` is not used);
* pairwise disjoint (shapely ``intersects``), unless the status is ``"fallback"``;
* covering the input obstacles dilated by rho (the tests' own shapely buffers, inscribed in
  the exact Minkowski sum, so they are a lower bound of what must be covered);
* free at ``r0`` and ``rg``, which keep clearance rho from the input obstacles (shapely
  distances to the raw input polygons).
"""

from __future__ import annotations

import numpy as np
import shapely
import shapely.affinity
from conftest import random_obstacle, ray_starshaped, seeded
from hypothesis import given, settings
from hypothesis import strategies as st

from tunnelqp.starworld import cluster_and_starify
from tunnelqp.workspace import modify_workspace

BUDGET = 5.0  # correctness, not speed: no budget fallback on a loaded machine


def random_scene(seed: int, n: int, size: float = 8.0):
    rng = seeded(seed)
    obs = [shapely.affinity.scale(random_obstacle(rng), size / 10, size / 10, origin=(0, 0))
           for _ in range(n)]
    U = shapely.union_all(obs)
    p = goal = None
    for _ in range(2000):
        q = rng.uniform(-1.0, size + 1.0, 2)
        if shapely.distance(U, shapely.Point(q)) > 0.35:
            if p is None:
                p = q
            elif np.hypot(*(q - p)) > 1.0:
                goal = q
                break
    assume_found = p is not None and goal is not None
    return obs, p, goal, assume_found


def check_star_world(w, raw, what: str, covering_rho: float | None) -> None:
    polys = w.polygons
    for o in w.obstacles:
        bad = ray_starshaped(o.polygon, o.xr)
        assert not bad, f"{what}: obstacle {o.members} ({w.status}) not strictly starshaped: {bad}"
    pts = shapely.points([w.r0, w.rg])
    if len(polys):
        hit = shapely.intersects(polys[:, None], pts[None, :])
        assert not hit.any(), f"{what}: r0/rg inside a star obstacle ({w.status}): {hit}"
    if w.status != "fallback" and len(polys) > 1:
        inter = shapely.intersects(polys[:, None], polys[None, :])
        np.fill_diagonal(inter, False)
        assert not inter.any(), f"{what}: star obstacles {np.argwhere(inter).tolist()} intersect"
    if covering_rho is not None and raw:
        U = shapely.union_all(polys) if len(polys) else shapely.Polygon()
        for i, P in enumerate(raw):
            D = shapely.buffer(P, covering_rho, quad_segs=16) if covering_rho > 0 else P
            left = shapely.difference(D, U).area
            assert left <= 1e-9 * max(D.area, 1.0), (
                f"{what}: obstacle {i} dilated by {covering_rho} not covered ({left:.3g} m^2)")
        for name, q in (("r0", w.r0), ("rg", w.rg)):
            if name == "rg" and w.goal_projected:
                continue
            d = float(shapely.distance(shapely.union_all(raw), shapely.Point(q)))
            assert d >= covering_rho - 1e-9, f"{what}: {name} only {d} from an obstacle"


@settings(max_examples=40)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 12), make_convex=st.booleans())
def test_modified_workspace_is_a_valid_star_world(seed, n, make_convex):
    raw, p, goal, ok = random_scene(seed, n)
    if not ok:
        return
    w = modify_workspace(raw, p, goal, budget=BUDGET, make_convex=make_convex)
    check_star_world(w, raw, f"seed={seed} n={n}", w.rho)


@settings(max_examples=40)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 10), eps=st.floats(0.05, 0.6))
def test_cluster_and_starify_is_a_valid_star_world(seed, n, eps):
    """Directly on intersecting, concave polygons (no dilation): exclusion points free."""
    raw, p, goal, ok = random_scene(seed, n, size=6.0)
    if not ok:
        return
    w = cluster_and_starify(raw, p, goal, epsilon=eps, budget=BUDGET)
    check_star_world(w, raw, f"seed={seed} n={n} eps={eps}", 0.0)


def test_moving_world_stays_valid_step_after_step(rng):
    """A scene whose obstacles translate and rotate, starified step after step with reuse
    (``previous``): every step's world is valid."""
    raw, p, goal, ok = random_scene(7, 8)
    assert ok
    vel = rng.normal(0.0, 0.3, (len(raw), 2))
    spin = rng.normal(0.0, 10.0, len(raw))
    w = None
    for k in range(25):
        t = 0.2 * k
        obs = [shapely.affinity.rotate(shapely.affinity.translate(P, *(v * t)), s * t)
               for P, v, s in zip(raw, vel, spin, strict=True)]
        if shapely.distance(shapely.union_all(obs), shapely.Point(p)) < 0.2:
            break
        w = modify_workspace(obs, p, goal, t, budget=BUDGET, previous=w)
        check_star_world(w, obs, f"{rng} t={t}", w.rho)
    assert k > 5, rng


def test_ray_check_rejects_what_it_must():
    """The reference itself: a C shape (empty kernel), points outside the kernel, on the
    boundary, on the kernel's boundary (a ray along an edge) are rejected; a convex polygon
    from any interior point, an L and a notched square from inside their kernels accepted."""
    c = shapely.Polygon([(0, 0), (3, 0), (3, 1), (1, 1), (1, 2), (3, 2), (3, 3), (0, 3)])
    for q in ((0.5, 1.5), (0.5, 0.5), (2.5, 0.5)):
        assert ray_starshaped(c, q) != "", q
    sq = shapely.box(0, 0, 1, 1)
    assert ray_starshaped(sq, (0.3, 0.6)) == ""
    assert ray_starshaped(sq, (0.0, 0.5)) != ""  # on the boundary
    ell = shapely.Polygon([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    assert ray_starshaped(ell, (0.5, 0.5)) == ""
    assert ray_starshaped(ell, (1.5, 0.5)) != ""
    # on the kernel's boundary: the ray along the edge (1, 1)-(2, 1) meets it in a segment
    assert ray_starshaped(ell, (0.5, 1.0)) != ""
    spike = shapely.Polygon([(0, 0), (2, 0), (2, 2), (1.01, 2), (1, 0.2), (0.99, 2), (0, 2)])
    assert ray_starshaped(spike, (1.0, 0.1)) == ""
    assert ray_starshaped(spike, (1.5, 1.0)) != ""

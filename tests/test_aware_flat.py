"""The velocity-aware step's flat poses (tunnelqp.sweepflat) give GEOS's own outputs: the
polygons of ``Obstacle.at``, ``shapely.centroid``'s centroids and ``shapely.shortest_line``'s
nearest points, bit for bit, on real moving obstacles of every motion model; and the
planning sets and velocity tracks built from them are those built without them
(docs/design/aware_step.md, twelfth session)."""

from __future__ import annotations

import numpy as np
import shapely

from tunnelqp.geometry.nearest import ring_centroids, ring_nearest
from tunnelqp.scenes import random_scene
from tunnelqp.simulation import ClockedObstacle
from tunnelqp.sweep import approaching_sweeps, swept_obstacles
from tunnelqp.sweepflat import pose_centroids, pose_nearest, poses_flat
from tunnelqp.velocity import VelocityEstimator

#: Motion kinds the scenes below must cover (every model of tunnelqp.motion and crowd).
_KINDS = {"static", "velocity", "interval", "waypoints", "sinusoidal", "social_force"}


def _scenes():
    """Dilated obstacles of real scenes: dynamic (every motion model, rotating ones too) and
    crowd (straight, sinusoidal and social-force walkers), each on a lagging clock."""
    for family, knobs in (("dynamic", {}), ("crowd", {}),
                          ("crowd", {"pedestrians": ["social_force"]})):
        for seed in range(12):
            obs = [o.dilate(0.25) for o in random_scene(family, "unicycle", seed,
                                                        **knobs).obstacles]
            yield obs, [ClockedObstacle(o, -0.3 * (j % 3)) for j, o in enumerate(obs)]


def _wkb(gs):
    return [None if g is None else shapely.to_wkb(g) for g in gs]


def test_flat_poses_and_their_measures_are_geos_bit_for_bit():
    """poses_flat's polygons are each obstacle's ``at(t)`` and its flat rings their
    coordinates; pose_centroids is ``shapely.centroid`` and pose_nearest the first point of
    ``shapely.shortest_line`` for every pose (translated, rotated, static and plain ones),
    from robot positions outside, inside and on the obstacles."""
    rng = np.random.default_rng(3)
    kinds: set[str] = set()
    flat_rows = every = 0
    for obs, clocked in _scenes():
        kinds |= {o.motion.kind for o in obs}
        plain = shapely.box(-1.0, -1.0, -0.5, -0.4)
        for t, extra in ((0.0, []), (0.7, [plain]), (3.35, []), (5.2, []), (9.1, [plain])):
            items = [*clocked, *extra]
            poses, flat, _ = poses_flat(items, t)
            want = [c.at(t) for c in clocked] + extra
            every += flat is not None and len(flat.rows) == len(poses)  # (the kernels' case)
            assert _wkb(poses) == _wkb(want)
            if flat is not None:
                flat_rows += len(flat.rows)
                for i, j in enumerate(flat.rows.tolist()):
                    ring = flat.xy[flat.offsets[i]:flat.offsets[i + 1]]
                    assert np.array_equal(ring, shapely.get_coordinates(poses[j]))
            arr = np.asarray(poses, dtype=object)
            cents = shapely.get_coordinates(shapely.centroid(arr))
            got = pose_centroids(poses, flat)
            assert (got is None) == (flat is None or len(flat.rows) < len(poses))
            assert got is None or np.array_equal(got, cents)
            pts = [rng.normal(size=2) * 4, shapely.get_coordinates(poses[0])[0],
                   cents[len(poses) // 2]]
            for p in pts:
                which = list(range(len(poses)))
                got = pose_nearest(arr, which, flat, p, len(poses))
                line = shapely.shortest_line(arr, shapely.Point(p[0], p[1]))
                assert np.array_equal(got, shapely.get_coordinates(line)[0::2])
    assert _KINDS <= kinds
    assert flat_rows > 1000
    assert every >= 20


def test_ring_kernels_equal_geos_on_random_polygons():
    """ring_centroids and ring_nearest on random discs, hulls, star polygons and boxes of
    both orientations: where they decide, the bits of ``shapely.centroid`` and of
    ``shapely.distance`` / ``shapely.shortest_line``; they decide every ring here but the
    points within rounding of an edge."""
    rng = np.random.default_rng(1)
    for trial in range(1200):
        c = rng.normal(size=2) * 10
        kind = trial % 4
        if kind == 0:
            g = shapely.Point(c).buffer(rng.uniform(0.05, 3), quad_segs=int(rng.integers(2, 32)))
        elif kind == 1:
            g = shapely.convex_hull(shapely.multipoints(rng.normal(size=(12, 2))
                                                        * rng.uniform(0.1, 3) + c))
        elif kind == 2:
            a = np.sort(rng.uniform(0, 2 * np.pi, 10))
            r = rng.uniform(0.3, 2, 10)
            g = shapely.Polygon(np.column_stack([r * np.cos(a), r * np.sin(a)]) + c)
        else:
            g = shapely.box(*(c - rng.uniform(0.1, 2, 2)), *(c + rng.uniform(0.1, 2, 2)))
            g = g.reverse() if trial % 8 == 3 else g
        if not g.is_valid or g.geom_type != "Polygon":
            continue
        xy = shapely.get_coordinates(g)
        off = np.array([0, len(xy)], dtype=np.int64)
        cc, ok = ring_centroids(xy, off)
        assert ok[0]
        assert np.array_equal(cc[0], shapely.get_coordinates(shapely.centroid(g))[0])
        for p in np.vstack([rng.normal(size=(6, 2)) * 3 + c, xy[:2], 0.5 * (xy[:2] + xy[1:3])]):
            d, q, ok = ring_nearest(xy, off, float(p[0]), float(p[1]))
            pt = shapely.Point(p)
            if not ok[0]:
                assert shapely.distance(g.boundary, pt) < 1e-12
                continue
            assert d[0] == shapely.distance(g, pt)
            assert np.array_equal(q[0], shapely.get_coordinates(shapely.shortest_line(g, pt))[0])
    # fewer than three distinct vertices, or a ring of zero area: left to GEOS
    z = np.zeros((4, 2))
    assert not ring_centroids(z, np.array([0, 4], dtype=np.int64))[1][0]
    assert not ring_nearest(z[:3], np.array([0, 3], dtype=np.int64), 1.0, 1.0)[2][0]


def test_ring_nearest_takes_repeated_vertices_as_geos_does():
    """A valid ring may repeat a vertex, also its first: the zero-length segment's projection
    factor is GEOS's NaN (the nearer end), not a division by zero."""
    for xy in ([[0, 0], [0, 0], [1, 0], [1, 1], [0, 1], [0, 0]],
               [[0, 0], [1, 0], [1, 0], [1, 1], [0, 1], [0, 0]]):
        ring = np.array(xy, dtype=float)
        poly = shapely.Polygon(ring)
        for p in [(-1.0, -1.0), (0.5, -1.0), (2.0, -0.5), (1.5, 0.0), (0.3, 0.4)]:
            d, q, ok = ring_nearest(ring, np.array([0, len(ring)]), *p)
            assert ok[0]
            assert d[0] == shapely.distance(poly, shapely.Point(p))
            line = shapely.shortest_line(poly, shapely.Point(p))
            assert np.array_equal(q[0], shapely.get_coordinates(line)[0])


def test_planning_sets_and_tracks_from_flat_poses_are_the_geos_ones():
    """approaching_sweeps with the flat rings gives the planning sets it gives without
    them (every set's WKB), and the velocity tracks fed pose_centroids are those that take
    the centroids from GEOS, on the same real scenes over several steps."""
    rng = np.random.default_rng(5)
    compared = 0
    for _, clocked in _scenes():
        a, b = VelocityEstimator(), VelocityEstimator()
        for k in range(4):
            t = 0.2 * k
            poses, flat, _ = poses_flat(clocked, t)
            poses = np.asarray(poses, dtype=object)
            ea = a.update(t, list(poses), None, pose_centroids(poses, flat))
            eb = b.update(t, list(poses))
            assert ea.ids == eb.ids
            assert np.array_equal(ea.velocities, eb.velocities)
            assert np.array_equal(ea.centroids, eb.centroids)
            full = np.empty(len(poses), dtype=object)
            full[:] = swept_obstacles(clocked, t, 0.2, 1e9, poses)
            p = rng.normal(size=2) * 3
            got = approaching_sweeps(clocked, full, poses, p, t, 0.2, ea, flat)
            want = approaching_sweeps(clocked, full, poses, p, t, 0.2, eb)
            assert _wkb(got) == _wkb(want)
            compared += len(got)
    assert compared > 1000


def test_bodies_with_a_hole_are_posed_as_transform_poses_them():
    """A translated body whose polygon has a hole (a duck-typed body: the library's own fill
    their holes) is posed on a copy of its polygon, as ``Obstacle.at`` poses it, and no flat
    rings are kept (the kernels take one ring per polygon)."""
    from tunnelqp.motion import ConstantVelocity
    from tunnelqp.obstacles import Circle

    class Ring(Circle):
        def body(self):
            if self._body is None:
                disc = self._body_polygon()
                self._body = shapely.Polygon(disc.exterior, [disc.buffer(-0.3).exterior])
            return self._body

    obs = [Ring((0.0, 0.0), 1.0, ConstantVelocity(v=(0.3, -0.2))),
           Circle((3.0, 1.0), 0.5, ConstantVelocity(v=(-0.1, 0.4)))]
    assert len(obs[0].body().interiors) == 1
    for t in (0.5, 2.25):
        poses, flat, _ = poses_flat([ClockedObstacle(o, 0.0) for o in obs], t)
        assert flat is None
        assert _wkb(poses) == _wkb([o.at(t) for o in obs])
        assert len(poses[0].interiors) == 1


def test_sinusoidal_paths_with_kept_sample_times_are_the_linspace_ones():
    """Sinusoidal.path with its sample times kept per interval (motion._sample_times) gives
    the points of ``np.linspace``'s times, to the bit and the sign of zero, whether the
    interval was seen before or not (intervals ending at 0.0 and -0.0 included)."""
    import math

    from tunnelqp.motion import Sinusoidal

    rng = np.random.default_rng(11)
    for _ in range(400):
        mo = Sinusoidal(amplitude=tuple(rng.normal(size=2)), period=float(rng.uniform(1, 14)))
        t0 = float(rng.choice([0.0, -0.0, rng.uniform(-10.0, 60.0)]))
        step = float(rng.choice([0.05, 0.2, 3.0]))
        t1 = -0.0 if (t0 <= 0.0 and rng.random() < 0.3) else t0 + step
        acc = float(np.hypot(*mo.amplitude)) * 2.0 * math.pi / mo.period
        span = max(t1 - t0, 0.0)
        m = max(1, math.ceil(span * math.sqrt(acc / 8e-3))) if acc > 0 else 1
        w = 2.0 * math.pi / mo.period
        want = np.asarray(mo.amplitude) * np.array(
            [math.sin(w * s) / w for s in np.linspace(t0, t1, m + 1).tolist()])[:, None]
        for _ in range(2):  # (the second call reads the kept times)
            got, err = mo.path(t0, t1)
            assert np.array_equal(got, want)
            assert np.array_equal(np.signbit(got), np.signbit(want))
            h = span / m
            assert err == acc * h * h / 8.0

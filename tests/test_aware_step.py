"""The velocity-aware step's shortcuts build the same sets as the constructions they replace
(docs/design/aware_step.md): the batched straight movers, the hull kernel of the planning
sets, the Sinusoidal path, the velocity matching's diagonal and its tracks as rows, the
batched phases and the contact shortcut of the escape phases."""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
import pytest
import shapely

from tunnelqp.geometry.cover import ring_unions
from tunnelqp.geometry.hull import ahead_hulls
from tunnelqp.motion import ConstantVelocity, Sinusoidal
from tunnelqp.obstacles import Circle
from tunnelqp.scenes import random_scene
from tunnelqp.simulation import ClockedObstacle
from tunnelqp.sweep import (
    approaching_sweeps,
    escape_phases,
    poses_many,
    sweep_phases,
    swept_obstacles,
    swept_pieces_many,
    within_reach,
)
from tunnelqp.velocity import VelocityEstimator


@dataclasses.dataclass(frozen=True)
class _ModelPath(ConstantVelocity):
    """The same motion without ``linear_velocity``: the sweep takes its path and pose from
    the model, one obstacle at a time (the construction the array path replaces)."""

    @property
    def linear_velocity(self) -> None:
        return None


def _as_model_path(o):
    """``o`` with its straight motion as a model path (the same body and cover)."""
    if isinstance(o.motion, ConstantVelocity) and not o.motion.rotation_rate:
        twin = copy.copy(o)
        twin._motion = _ModelPath(v=o.motion.v)
        return twin
    return o


def _coords(g):
    return shapely.get_coordinates(g)


@pytest.mark.parametrize("family", ["crowd", "dynamic"])
def test_straight_movers_in_one_array_operation_are_their_models_own(family):
    """Obstacles on d(t) = v t get poses and sweep pieces from array operations: the same
    floats as the model's own path and pose (the same obstacles with the model path)."""
    straight = 0
    for seed in range(4):
        obs = [o.dilate(0.25) for o in random_scene(family, "unicycle", seed).obstacles]
        ref = [_as_model_path(o) for o in obs]
        straight += sum(a is not b for a, b in zip(obs, ref, strict=True))
        for t in (0.0, 1.3, 7.9):
            got = swept_pieces_many([(o, t, t + 0.2) for o in obs])
            want = swept_pieces_many([(o, t, t + 0.2) for o in ref])
            for a, b in zip(got, want, strict=True):
                assert (a is None) == (b is None)
                if a is not None:
                    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
            clocked = [ClockedObstacle(o, -0.4 * (j % 3)) for j, o in enumerate(obs)]
            clocked_ref = [ClockedObstacle(o, -0.4 * (j % 3)) for j, o in enumerate(ref)]
            for a, b in zip(poses_many(clocked, t), poses_many(clocked_ref, t), strict=True):
                assert np.array_equal(_coords(a), _coords(b))
    assert straight >= 3


def _geos_ahead(body, w):
    hull = shapely.convex_hull(body)
    pts = np.vstack([_coords(hull), _coords(hull) + w])
    return shapely.convex_hull(shapely.multipoints(pts))


def test_hull_kernel_gives_geos_hulls_or_leaves_the_ring_to_geos():
    """geometry.hull.ahead_hulls: for convex rings, hull(H u (H + w)) with GEOS's vertices in
    GEOS's order (clockwise from the lowest vertex), or ``ok`` False (a turn too close to
    call: GEOS decides); non-convex rings flagged as such.  Discs, boxes moving along an
    axis (collinear edges), random hulls and non-convex polygons."""
    rng = np.random.default_rng(7)
    decided = total = 0
    for trial in range(600):
        c = rng.normal(size=2) * 10
        kind = trial % 4
        if kind == 0:
            g = shapely.Point(c).buffer(rng.uniform(0.1, 1.0), quad_segs=16)
        elif kind == 1:
            g = shapely.box(c[0], c[1], c[0] + rng.uniform(0.1, 2), c[1] + rng.uniform(0.1, 2))
        elif kind == 2:
            g = shapely.convex_hull(shapely.multipoints(c + rng.normal(size=(8, 2))))
        else:
            g = shapely.Polygon(c + rng.normal(size=(7, 2))).buffer(0)
            if g.geom_type != "Polygon":
                continue
        w = rng.normal(size=2) * 0.1 if trial % 3 else np.array([rng.normal() * 0.1, 0.0])
        xy = _coords(g.exterior)
        convex, ok, rings, off = ahead_hulls(xy, np.array([0, len(xy)]), np.array([g.area]),
                                             w[None, :], np.array([True]), 1e-6)
        total += 1
        if not ok[0]:
            continue
        decided += 1
        is_convex = shapely.area(shapely.convex_hull(g)) <= (1 + 1e-6) * g.area
        assert bool(convex[0]) == is_convex
        if is_convex:
            assert np.array_equal(rings[off[0]:off[1]], _coords(_geos_ahead(g, w)))
    assert decided > 0.8 * total


def test_planning_and_reach_sets_on_a_crowd_match_the_geos_construction():
    """approaching_sweeps on a crowd's real sweeps: every planning set that is not the whole
    sweep is the pose (standing) or GEOS's hull of the pose and the pose moved by v dt."""
    sc = random_scene("crowd", "unicycle", 2)
    obs = [ClockedObstacle(o.dilate(0.25), 0.0) for o in sc.obstacles]
    checked = 0
    for t in (0.0, 2.0, 4.0):
        poses = np.empty(len(obs), dtype=object)
        poses[:] = poses_many(obs, t)
        full = np.empty(len(obs), dtype=object)
        full[:] = swept_obstacles(obs, t, sc.dt, 1e9, poses)
        p = np.asarray(sc.x0[:2], dtype=float)
        plan = approaching_sweeps(obs, full, poses, p, t, sc.dt)
        for j, o in enumerate(obs):
            if plan[j] is full[j] or plan[j] is poses[j]:
                continue
            v = o.obstacle.velocity(t)
            assert np.array_equal(_coords(plan[j]), _coords(_geos_ahead(poses[j], v * sc.dt)))
            checked += 1
        near = within_reach(full, poses, p, 0.5)
        assert all(n is f or n is q for n, f, q in zip(near, full, poses, strict=True))
    assert checked > 10


def test_sinusoidal_path_is_its_displacements():
    rng = np.random.default_rng(3)
    for _ in range(200):
        m = Sinusoidal(amplitude=tuple(rng.normal(size=2)), period=float(rng.uniform(1, 20)))
        t0 = float(rng.uniform(0, 100))
        t1 = t0 + float(rng.uniform(0, 0.5))
        pts, _ = m.path(t0, t1)
        times = np.linspace(t0, t1, len(pts))
        assert np.array_equal(pts, np.array([m.displacement(s) for s in times]))


def _greedy(prev, cents, gate):
    """Nearest-centroid matching, pairs in increasing distance (velocity.py's rule)."""
    d = np.hypot(*(cents[:, None, :] - prev[None, :, :]).transpose(2, 0, 1))
    out = [None] * len(cents)
    used = set()
    for flat in np.argsort(d, axis=None, kind="stable").tolist():
        a, b = divmod(flat, len(prev))
        if d[a, b] > gate:
            break
        if out[a] is None and b not in used:
            out[a] = b
            used.add(b)
    return out


def test_velocity_matching_keeps_the_greedy_result():
    """The matching's shortcut (every obstacle nearest its own previous place) gives the ids
    of the greedy matching, on crowds moving a little or much between calls."""
    rng = np.random.default_rng(5)
    for _ in range(300):
        n = int(rng.integers(1, 25))
        c0 = rng.uniform(0, 5, size=(n, 2))
        c1 = c0 + rng.normal(scale=float(rng.choice([0.01, 0.1, 0.6])), size=(n, 2))
        polys = [shapely.Point(c).buffer(0.1) for c in c0]
        moved = [shapely.Point(c).buffer(0.1) for c in c1]
        est = VelocityEstimator(gate_speed=2.0)
        first = est.update(0.0, polys)
        second = est.update(0.5, moved)
        cents0 = shapely.get_coordinates(shapely.centroid(np.array(polys, dtype=object)))
        cents1 = shapely.get_coordinates(shapely.centroid(np.array(moved, dtype=object)))
        want = _greedy(cents0, cents1, 2.0 * 0.5)
        for i, b in enumerate(want):
            if b is not None:
                assert second.ids[i] == first.ids[b]
                assert second.known[i]
            else:
                assert second.ids[i] not in first.ids


def test_a_robot_deep_in_an_obstacle_gets_no_escape_phases():
    """escape_phases with the poses: a robot inside an obstacle's pose gets None at once,
    which is what the splits give (every first phase contains the pose); outside it, the
    same split as without the poses.  (No speed bound: the box stands.)"""
    disc = ClockedObstacle(Circle((0.0, 0.0), 0.5, ConstantVelocity(v=(1.0, 0.0))), 0.0)
    box = shapely.box(3.0, 3.0, 4.0, 4.0)
    obs = [disc, box]
    for p in (np.array([0.1, 0.0]), np.array([-0.45, 0.1]), np.array([0.62, 0.0])):
        poses = poses_many(obs, 0.0)
        swept = np.empty(2, dtype=object)
        swept[:] = swept_obstacles(obs, 0.0, 0.2, math.inf, poses)
        fast = escape_phases(obs, swept, p, 0.3, 0.0, 0.2, math.inf, poses)
        slow = escape_phases(obs, swept, p, 0.3, 0.0, 0.2, math.inf)
        assert (fast is None) == (slow is None)
        if slow is not None:
            assert all(np.array_equal(_coords(a), _coords(b)) for x, y in zip(fast, slow,
                       strict=True) for a, b in zip(x, y, strict=True))
        assert (fast is None) == bool(shapely.contains_xy(poses[0], *p))


@pytest.mark.parametrize("family", ["crowd", "dynamic"])
def test_phases_of_a_batch_are_each_interval_alone(family):
    """All phases of a split in one batch (the data of the body sequence tiled over the
    intervals) are the sets of each sub-interval built alone."""
    for seed in range(3):
        sc = random_scene(family, "unicycle", seed)
        bodies = [o.dilate(sc.robot.radius) for o in sc.obstacles]
        raw = [ClockedObstacle(b, 0.0) for b in bodies]
        for t in (0.0, 1.4, 7.0):
            for n in (1, 4, 8):
                h = 0.2 / n
                for i, ph in enumerate(sweep_phases(raw, t, 0.2, 1e9, n)):
                    t0, t1 = t + i * h, t + (i + 1) * h
                    alone = swept_pieces_many([(b, t0, t1) for b in bodies])
                    for o, a, pieces in zip(raw, ph, alone, strict=True):
                        b = o.at(t0) if pieces is None else ring_unions([pieces])[0]
                        assert shapely.to_wkb(a) == shapely.to_wkb(b)


def test_velocity_tracks_do_not_depend_on_the_order_of_the_ids():
    """The same obstacles under user ids, in the same order every call (one array update) or
    shuffled (looked up by id), get the same estimates per id."""
    rng = np.random.default_rng(5)
    c = rng.uniform(-5, 5, (12, 2))
    v = rng.uniform(-1, 1, (12, 2))
    ids = [f"p{i}" for i in range(12)]
    same, shuffled = VelocityEstimator(), VelocityEstimator()
    for k in range(8):
        t = 0.2 * k
        polys = [shapely.Point(*q).buffer(0.3, 8) for q in c + v * t]
        a = same.update(t, polys, ids)
        perm = rng.permutation(12)
        b = shuffled.update(t, [polys[i] for i in perm], [ids[i] for i in perm])
        row = {key: i for i, key in enumerate(b.ids)}
        back = [row[key] for key in a.ids]
        assert np.array_equal(a.velocities, b.velocities[back])
        assert np.array_equal(a.known, b.known[back])
        assert bool(a.known.all()) == (k > 0)
    np.testing.assert_allclose(a.velocities, v, atol=1e-9)


@pytest.mark.parametrize("robot_name", ["unicycle", "omnidirectional"])
def test_phase_guard_certifies_what_the_eager_phases_certify_and_builds_them_lazily(robot_name):
    """sweep.PhaseGuard on a real crowd: for every candidate input of a robot placed beside
    an obstacle (a sweep within reach), its decision is the eager one (the phases built at
    once, ``certified_in_phases``); the phases are built only when the whole period does not
    certify; and every input it certifies keeps the robot's position outside every
    obstacle (dilated by the robot radius) at 21 instants of the period (the sampled
    continuous-time guarantee, on the true poses)."""
    from tunnelqp.escape import candidate_inputs, certified_in_phases
    from tunnelqp.sweep import PhaseGuard, in_reach

    sc = random_scene("crowd", robot_name, 2)
    robot, dt, a = sc.robot, sc.dt, sc.robot.radius
    obs = [ClockedObstacle(o.dilate(a), 0.0) for o in sc.obstacles]
    lazy = certified = decided = 0
    samples = np.linspace(0.0, 1.0, 21)
    for t in (0.0, 2.0):
        poses = np.empty(len(obs), dtype=object)
        poses[:] = poses_many(obs, t)
        full = np.empty(len(obs), dtype=object)
        full[:] = swept_obstacles(obs, t, dt, 1e9, poses)
        during = [np.asarray(poses_many(obs, t + s * dt), dtype=object) for s in samples]
        for j in range(0, len(obs), 4):  # beside obstacle j, 5 cm off its sweep
            c = np.asarray(poses[j].centroid.coords[0])
            far = c + np.array([3.0, 0.0])
            q = np.asarray(shapely.shortest_line(full[j], shapely.Point(far)).coords[0])
            pos = q + 0.05 * (far - q) / np.hypot(*(far - q))
            if np.any(shapely.intersects_xy(full, *pos)):
                continue
            x = np.array(sc.x0, dtype=float)
            x[:2] = pos
            reach = robot.reach(x, dt)
            near = in_reach(full, pos, reach)
            swept = within_reach(full, poses, pos, reach, near)
            args = (obs, swept, pos, reach, t, dt, 1e9, poses, near)
            eager = escape_phases(*args)
            for u in candidate_inputs(robot, x, pos - c, dt):
                guard = PhaseGuard(*args)
                got = guard.certifies(robot, x, u, dt)
                assert got == certified_in_phases(robot, x, u, dt, eager)
                decided += 1
                lazy += not guard.built
                if guard.built:  # (built only when the whole period did not certify)
                    assert not certified_in_phases(robot, x, u, dt, [swept])
                if got:
                    certified += 1
                    p1 = robot.h(robot.f(x, u, dt))
                    for s, at in zip(samples, during, strict=True):
                        assert not np.any(shapely.intersects_xy(at, *(pos + s * (p1 - pos))))
    assert decided > 40 and certified > 10 and lazy > decided // 4



def test_unions_fill_holes_and_keep_a_union_without_one():
    """geometry.cover.ring_unions: a group's union without holes is the union itself, one
    with a hole (a frame of four bars around a gap) its exterior ring's polygon, and pieces
    that only touch their convex hull: coordinate for coordinate what
    ``Polygon(union.exterior)`` (the construction the shortcut replaces) gives, and every
    piece inside the result."""
    def box(x0, y0, x1, y1):
        return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]], dtype=float)

    groups = [[box(0, 0, 2, 1), box(1, 0, 3, 2)],  # an L: no hole
              [box(0, 0, 4, 1), box(3, 0, 4, 4), box(0, 3, 4, 4), box(0, 0, 1, 4)],  # a frame
              [box(0, 0, 1, 1), box(1, 1, 2, 2)],  # touching at a corner: their hull
              [box(5, 5, 6, 6)]]
    out = ring_unions(groups)
    for pieces, got in zip(groups, out, strict=True):
        polys = shapely.polygons(pieces)
        u = shapely.union_all(polys)
        if not isinstance(u, shapely.Polygon):
            u = shapely.convex_hull(u)
        assert shapely.to_wkb(got) == shapely.to_wkb(shapely.Polygon(u.exterior))
        assert shapely.get_num_interior_rings(got) == 0
        assert all(shapely.covers(got, q) for q in polys)
    assert shapely.area(out[1]) == 16.0 and shapely.area(out[2]) == 3.0

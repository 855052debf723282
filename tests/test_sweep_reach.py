"""Only the sweeps within the robot's reach (``sweep.within_reach``, ``Robot.reach``): on a
real social-force crowd, every input of the period that misses the reduced sets misses the
full sweeps and every pedestrian at every instant of the period."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import shapely

from tunnelqp.crowd import Crowd
from tunnelqp.robots import Bicycle, Omnidirectional, Unicycle
from tunnelqp.scenes import random_scene
from tunnelqp.simulation import ClockedObstacle
from tunnelqp.sweep import (
    REACH_MARGIN,
    approaching_sweeps,
    escape_phases,
    in_reach,
    poses_many,
    swept_obstacles,
    within_reach,
)


def _inputs(robot, n: int = 5) -> np.ndarray:
    """A grid over the input box (corners included)."""
    axes = [np.linspace(lo, hi, n) for lo, hi in zip(robot.u_min, robot.u_max, strict=True)]
    return np.array(np.meshgrid(*axes, indexing="ij")).reshape(robot.nu, -1).T


@pytest.mark.parametrize("robot", [Bicycle(0.25), Unicycle(0.25), Omnidirectional(0.25)],
                         ids=lambda r: r.model)
def test_reach_bounds_every_input_and_is_attained(robot):
    """Robot.reach is the largest displacement of the period over the input box: no input
    (random interior ones, the grid) moves farther, and some corner moves exactly that far."""
    rng = np.random.default_rng(3)
    dt = 0.2
    for _ in range(20):
        x = robot.initial_state(rng.uniform(-3, 3, 2), float(rng.uniform(-np.pi, np.pi)))
        if isinstance(robot, Bicycle):
            x[3] = rng.uniform(-0.5, 0.5)  # a steering angle
        r = robot.reach(x, dt)
        us = np.vstack([_inputs(robot), rng.uniform(robot.u_min, robot.u_max,
                                                    (50, robot.nu))])
        moves = np.array([np.hypot(*(robot.h(robot.f(x, u, dt)) - robot.h(x))) for u in us])
        assert moves.max() <= r + 1e-12
        assert moves.max() == pytest.approx(r, abs=1e-12)  # the grid holds the corners
        assert r > 0


def _crowd_state(seed: int, periods: int = 12):
    """A social-force crowd scene advanced ``periods`` steps with the robot standing at its
    start: (scenario, crowd, dilated obstacles on the controller's clock, t)."""
    sc = random_scene("crowd", "bicycle", seed, pedestrians="social_force")
    crowd = Crowd.from_obstacles(sc.obstacles)
    p0 = np.asarray(sc.robot.h(sc.x0), dtype=float)
    for _ in range(periods):
        crowd.advance(sc.dt, lambda s: p0, np.zeros(2), sc.robot.radius)
    return sc, crowd, crowd.t


def _sweeps(sc, t: float):
    """The scene's obstacles dilated by the robot radius on the controller's clock, their
    poses at ``t`` and their sweeps over the period (no speed bound below 1e9)."""
    obs = [ClockedObstacle(o.dilate(sc.robot.radius), 0.0) for o in sc.obstacles]
    poses = np.empty(len(obs), dtype=object)
    poses[:] = poses_many(obs, t)
    swept = np.empty(len(obs), dtype=object)
    swept[:] = swept_obstacles(obs, t, sc.dt, 1e9, poses)
    return obs, poses, swept


def test_an_input_that_misses_the_sweeps_within_reach_misses_every_pedestrian():
    """sweep.within_reach on a real social-force crowd (10-40 walkers, their sweeps the
    ball of their speed cap): a sweep is replaced by the pose exactly when it is farther than
    the robot's reach; every grid input whose segment misses the reduced sets misses every
    full sweep; and with the crowd advanced along that very segment (the walkers react to
    it), the robot disc misses every walker at every instant of the period."""
    replaced = kept = certified = checked = 0
    for seed in (2, 5):
        sc, crowd, t = _crowd_state(seed)
        robot, dt, a = sc.robot, sc.dt, sc.robot.radius
        obs, poses, swept = _sweeps(sc, t)
        rng = np.random.default_rng(seed)
        lo, hi = sc.bounds
        positions = []
        while len(positions) < 12:  # robot positions free of every pose, some near walkers
            p = rng.uniform(lo, hi)
            d = shapely.distance(poses, shapely.Point(p))
            if d.min() > 0.02 and d.min() < 0.8:
                positions.append(p)
        for p in positions:
            x = robot.initial_state(p, float(rng.uniform(-np.pi, np.pi)))
            reach = robot.reach(x, dt)
            red = within_reach(swept, poses, p, reach)
            far = shapely.distance(swept, shapely.Point(p)) > reach + REACH_MARGIN
            for j in range(len(obs)):
                assert red[j] is (poses[j] if far[j] else swept[j])
            replaced += int(far.sum())
            kept += int((~far).sum())
            for u in _inputs(robot):
                p1 = robot.h(robot.f(x, u, dt))
                seg = shapely.LineString([p, p1]) if np.any(p1 != p) else shapely.Point(p)
                if float(shapely.distance(red, seg).min()) <= 0.0:
                    continue
                certified += 1
                assert float(shapely.distance(swept, seg).min()) > 0.0
                if certified % 9:
                    continue
                # the true period: the crowd (a copy, links kept) reacts to this segment
                sim_obs, sim = copy.deepcopy((sc.obstacles, crowd))
                vel = (p1 - p) / dt
                sim.advance(dt, lambda s, p=p, vel=vel: p + s * vel, vel, a)
                for s in np.linspace(0.0, dt, 41):
                    q = shapely.Point(p + s * vel)
                    for o in sim_obs:
                        if not o.is_static:
                            assert shapely.distance(o.at(t + s), q) > a
                checked += 1
    assert replaced > 0 and kept > 0 and certified > 50 and checked > 5


def test_one_reach_rule_for_the_kept_sweeps_and_the_split_ones():
    """sweep.in_reach (the one owner of "within reach": not farther than the reach plus
    REACH_MARGIN) on a real social-force crowd: within_reach and escape_phases measure with
    it when not given its mask, and give the same sets with the mask measured once (as the
    controller does); the sweeps escape_phases splits are exactly those within_reach keeps
    (elsewhere every phase is the period's set)."""
    sc, _, t = _crowd_state(5)
    robot, dt = sc.robot, sc.dt
    obs, poses, swept = _sweeps(sc, t)
    rng = np.random.default_rng(8)
    split = 0
    for _ in range(60):
        p = rng.uniform(*sc.bounds)
        if shapely.distance(poses, shapely.Point(p)).min() < 0.05:
            continue
        reach = robot.reach(robot.initial_state(p, 0.0), dt)
        near = in_reach(swept, p, reach)
        assert np.array_equal(near, shapely.distance(swept, shapely.Point(p))
                              <= reach + REACH_MARGIN)
        red = within_reach(swept, poses, p, reach, near)
        assert all(r is s for r, s in zip(red, within_reach(swept, poses, p, reach),
                                          strict=True))
        phases = escape_phases(obs, red, p, reach, t, dt, 1e9, poses, near)
        again = escape_phases(obs, red, p, reach, t, dt, 1e9, poses)
        assert (phases is None) == (again is None)
        if phases is None:
            continue
        assert len(phases) == len(again)
        for ph, ag in zip(phases, again, strict=True):
            assert all(g.equals_exact(h, 0.0) for g, h in zip(ph, ag, strict=True))
            assert all(ph[j] is red[j] for j in np.flatnonzero(~near))
        split += int(near.sum())
    assert split > 0


def test_a_straight_movers_point_velocity_is_the_general_formula():
    """Obstacle.point_velocity of a body on a straight motion without rotation (its
    velocity without the pose when both components are non-zero) is, to the bit, the
    general formula v + w (q - c)^perp with w = 0, also with zero and negative zero
    components (approaching_sweeps takes every mover's point velocity from it)."""
    from tunnelqp.obstacles import Circle, ConstantVelocity

    rng = np.random.default_rng(9)
    for v in ((1.0, -0.5), (0.0, 0.7), (-0.0, -0.3), (0.4, 0.0), (0.0, 0.0), (-0.0, 0.5)):
        o = Circle((0.5, -0.2), 0.3, ConstantVelocity(v=v))
        for _ in range(20):
            q, t = rng.normal(size=2) * 2.0, float(rng.uniform(0.0, 5.0))
            c, _ = o.pose(t)
            r = q - c
            general = o.velocity(t) + o.angular_rate(t) * np.array([-r[1], r[0]])
            got = o.point_velocity(q, t)
            assert np.array_equal(got, general)
            assert np.array_equal(np.signbit(got), np.signbit(general))


def test_approaching_sweeps_keeps_the_sweeps_of_obstacles_coming_at_the_robot():
    """sweep.approaching_sweeps (the aware controller's planning world): of the sweeps within
    reach, those of obstacles whose nearest point moves towards the robot stay whole, the
    others (receding, passing) become their poses swept along their velocity (inside the
    sweep, no closer to the robot than a receding obstacle's pose), a standing one its pose;
    a plain polygon without a velocity estimate keeps its sweep, with one it is judged like
    a model."""
    from tunnelqp.obstacles import Circle, ConstantVelocity
    from tunnelqp.velocity import VelocityEstimator

    p = np.zeros(2)
    t, dt, a = 1.0, 0.2, 0.25
    def at_t(c, v):  # the start that puts the disc at c at time t
        return (c[0] - v[0] * t, c[1] - v[1] * t)

    discs = [Circle(at_t((0.9, 0.0), (-1.0, 0.0)), 0.3, ConstantVelocity(v=(-1.0, 0.0)),
                    name="coming"),
             Circle(at_t((-0.9, 0.0), (-1.0, 0.0)), 0.3, ConstantVelocity(v=(-1.0, 0.0)),
                    name="leaving"),
             Circle(at_t((0.0, 0.9), (1.0, 0.0)), 0.3, ConstantVelocity(v=(1.0, 0.0)),
                    name="passing"),
             Circle((0.0, -0.9), 0.3, name="standing")]
    obs = [ClockedObstacle(o.dilate(a), 0.0) for o in discs]
    poses = np.empty(len(obs), dtype=object)
    poses[:] = poses_many(obs, t)
    swept = np.empty(len(obs), dtype=object)
    swept[:] = swept_obstacles(obs, t, dt, 1e9, poses)
    red = within_reach(swept, poses, p, 0.5)
    assert all(red[j] is swept[j] for j in range(3)) and red[3] is poses[3]
    plan = approaching_sweeps(obs, red, poses, p, t, dt)
    pt = shapely.Point(p)
    assert plan[0] is swept[0] and plan[3] is poses[3]
    for j in (1, 2):  # leaving, passing: the pose swept along its velocity, inside the sweep
        assert plan[j] is not swept[j] and plan[j].contains(poses[j])
        assert shapely.buffer(swept[j], 1e-9).contains(plan[j])
        assert plan[j].contains(obs[j].at(t + dt).buffer(-1e-9))
    # walking away: no closer to the robot than its pose; passing: not closer than its sweep
    assert plan[1].distance(pt) == pytest.approx(poses[1].distance(pt), abs=1e-9)
    assert plan[2].distance(pt) >= swept[2].distance(pt) - 1e-9
    # plain polygons: the sweep is kept until the estimate knows the velocity
    est = VelocityEstimator()
    polys = [poses[0], poses[1]]
    first = est.update(t, polys)
    balls = np.empty(2, dtype=object)
    balls[:] = swept_obstacles(polys, t, dt, 1.0)
    kept = approaching_sweeps(polys, balls, np.asarray(polys, dtype=object), p, t, dt, first)
    assert kept[0] is balls[0] and kept[1] is balls[1]
    second = est.update(t + dt, [o.at(t + dt) for o in obs[:2]])
    moved = np.empty(2, dtype=object)
    moved[:] = [o.at(t + dt) for o in obs[:2]]
    balls[:] = swept_obstacles(list(moved), t + dt, dt, 1.0)
    judged = approaching_sweeps(list(moved), balls, moved, p, t + dt, dt, second)
    assert judged[0] is balls[0] and judged[1] is not balls[1]
    assert judged[1].distance(pt) == pytest.approx(moved[1].distance(pt), abs=1e-9)


def test_aware_car_crosses_a_social_force_crowd():
    """Regression (tests/scenes/liveness/bicycle_social_crowd.yaml = crowd/bicycle/5 with
    social-force walkers, holds off, v_obs_max = 1e9; docs/design/continuous_time.md section
    6).  With every walker's speed-cap ball in its world the car crept and spent the run in
    multi-point turns (timeout at 40 s, frozen clock); with only the sweeps within reach,
    planned around only when the walker comes at it and the input certified against the
    period's phases, it arrives, with no collision and no contact of its fault."""
    from pathlib import Path

    import tunnelqp
    from tunnelqp.contacts import ContactClass
    from tunnelqp.simulation import simulate

    sc = tunnelqp.load_scenario(Path(__file__).parent / "scenes" / "liveness"
                                / "bicycle_social_crowd.yaml")
    assert sc.holds is False and sc.controller_params().v_obs_max == 1e9
    ctrl = tunnelqp.TunnelController(sc.robot,
                                     sc.controller_params().replace(budget_clock="frozen"))
    res = simulate(sc, ctrl, goal_tol=0.05, record_obstacles=True)
    assert res.reached, (res.status, res.positions[-1])
    assert not res.collisions and not res.recheck()
    assert not res.contacts_of(ContactClass.ROBOT_FAULT)


@pytest.mark.parametrize("family", ["crowd", "dynamic"])
def test_in_reach_measures_only_what_its_envelope_cannot_decide(family):
    """sweep.in_reach skips GEOS's distance of a set whose envelope lies beyond the reach
    (fourteenth session, docs/design/aware_step.md): on real crowd and dynamic sweeps, at
    robot positions inside sets, on their vertices, just inside and just beyond the reach
    plus REACH_MARGIN of a set (by 1e-12 m, far below the envelope's slack) and at random,
    the mask is GEOS's rule ``not d > reach + REACH_MARGIN`` element for element, an empty
    set (distance not a number) counts as in reach, and a list gives what the array gives."""
    sc = random_scene(family, "unicycle", 4)
    _, _, swept = _sweeps(sc, 2.0)
    sets = np.concatenate([swept, [shapely.Polygon()]])
    rng = np.random.default_rng(14)
    verts = shapely.get_coordinates(swept)
    probes = [rng.uniform(*sc.bounds) for _ in range(40)]
    probes += [verts[i] for i in rng.integers(0, len(verts), 20)]
    probes += [np.asarray(shapely.get_coordinates(shapely.point_on_surface(g))[0])
               for g in swept[:10]]
    checked = 0
    for p in probes:
        d = shapely.distance(sets, shapely.Point(p))
        j = int(np.argmin(d[:-1]))
        reaches = [0.05, 0.4, 2.0]
        if d[j] > REACH_MARGIN:  # the nearest set just within and just beyond the reach
            reaches += [d[j] - REACH_MARGIN + 1e-12, d[j] - REACH_MARGIN - 1e-12]
        for reach in reaches:
            want = ~(d > reach + REACH_MARGIN)
            got = in_reach(sets, p, reach)
            assert np.array_equal(got, want) and got[-1]
            assert np.array_equal(in_reach(list(sets), p, reach), want)
            checked += 1
    assert checked > 200 and np.any(in_reach(swept, probes[-1], 0.05))

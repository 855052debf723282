"""Continuous time: contacts between samples (checked against closed forms on circles), holds
on/off, motion-model velocities and swept sets, velocity estimation, velocity-aware clearance."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import shapely

from tunnelqp.contacts import RESOLUTION, ContactClass
from tunnelqp.obstacles import (
    Circle,
    ConstantVelocity,
    Ellipse,
    Interval,
    Polygon,
    Sinusoidal,
    Static,
    Waypoints,
)
from tunnelqp.robots import Omnidirectional
from tunnelqp.scenarios import Scenario, scenario_from_dict
from tunnelqp.simulation import Result, simulate


def scene(obstacles, x0=(0.0, 0.0), goal=(30.0, 0.0), dt=0.2, duration=4.0, radius=0.25,
          holds=True) -> Scenario:
    return Scenario(name="ct", description="", obstacles=tuple(obstacles),
                    robot=Omnidirectional(radius), x0=np.asarray(x0, float),
                    goal=np.asarray(goal, float), dt=dt, duration=duration,
                    bounds=np.array([[-10, -10], [40, 10]]), holds=holds)


class Constant:
    """Applies one input for ever (ignores obstacles)."""

    def __init__(self, u) -> None:
        self.u = np.asarray(u, float)

    def reset(self) -> None:
        pass

    def step(self, x, obstacles, goal, t):
        return self.u.copy(), {"status": "ok"}


def analytic(p0, vr, c0, vo, R, T):
    """Closed form for a point moving at vr and a disc (radius R) at vo: the closest approach
    over [0, T] and the interval of time with distance < R (or None)."""
    r0 = np.asarray(p0, float) - np.asarray(c0, float)
    w = np.asarray(vr, float) - np.asarray(vo, float)
    ww = float(w @ w)
    s_star = 0.0 if ww == 0 else min(max(-float(r0 @ w) / ww, 0.0), T)
    d_min = float(np.hypot(*(r0 + w * s_star)))
    # |r0 + w s|^2 = R^2
    b, cc = float(r0 @ w), float(r0 @ r0) - R * R
    disc = b * b - ww * cc
    if ww == 0 or disc <= 0:
        return d_min, None
    s1, s2 = (-b - math.sqrt(disc)) / ww, (-b + math.sqrt(disc)) / ww
    if s2 < 0 or s1 > T:
        return d_min, None
    return d_min, (max(s1, 0.0), min(s2, T))


# ---------------------------------------------------------------------------------------
# 1. continuous-time contacts against the closed form
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("case", range(12))
def test_contacts_match_closed_form_on_circles(case):
    rng = np.random.default_rng(100 + case)
    a, T = 0.25, 3.0
    c0 = np.zeros(2)
    while np.hypot(*c0) <= 1.5:  # a start clear of the obstacle
        R = float(rng.uniform(0.1, 0.5))
        vr = np.array([rng.uniform(0.3, 1.4), rng.uniform(-0.5, 0.5)])
        # aim the obstacle at a point of the robot's line, miss distance around R + a
        s_hit = rng.uniform(0.6, 2.4)
        vo = rng.uniform(-1.2, 1.2, 2)
        miss = rng.uniform(-2.5, 2.5) * (R + a)
        normal = np.array([-vr[1], vr[0]]) / np.hypot(*vr)
        c0 = vr * s_hit + miss * normal - vo * s_hit
    sc = scene([Circle(c0, R, ConstantVelocity(v=vo), name="c")], duration=T, radius=a,
               holds=False)
    res = simulate(sc, Constant(vr), goal_tol=1e-3)
    d_min, interval = analytic((0, 0), vr, c0, vo, R + a, T)
    depth = R + a - d_min
    if depth > RESOLUTION:  # a real contact: found, with its depth and onset time
        assert len(res.contacts) == 1, (depth, res.contacts)
        ct = res.contacts[0]
        assert ct.obstacle == "c"
        assert depth - RESOLUTION / 2 - 1e-9 <= ct.depth <= depth + 1e-9
        L = np.hypot(*vr) + np.hypot(*vo)
        assert interval[0] - 1e-9 <= ct.time <= interval[0] + 0.02 / L + 1e-9
        assert ct.end <= interval[1] + 1e-9
        # classification from the closed form at onset
        rel = c0 + vo * interval[0] - vr * interval[0]
        n = rel / np.hypot(*rel)
        a_r, a_o = float(vr @ n), -float(vo @ n)
        expect = (ContactClass.ROBOT_FAULT if a_r > 0 and a_r > a_o
                  else ContactClass.OBSTACLE_FAULT)
        assert ct.cls is expect
        assert ct.robot_approach == pytest.approx(a_r, abs=0.05)
    elif depth < -1e-6:  # clear: nothing reported
        assert res.contacts == ()


def test_contact_only_between_samples_is_found():
    """A fast disc crosses the robot's line between two samples: the sampled check sees
    nothing, the continuous one finds the contact (obstacle's fault: it hits the robot's side)."""
    a, R = 0.25, 0.1
    # robot at 1 m/s along x; disc at 10 m/s along -y crossing x = 0.5 at t = 0.5 (mid-period)
    sc = scene([Circle((0.5, 5.0), R, ConstantVelocity(v=(0.0, -10.0)), name="dart")],
               duration=1.0, radius=a, holds=False)
    res = simulate(sc, Constant((1.0, 0.0)), goal_tol=1e-3)
    assert res.collisions == ()  # every sample is free
    assert len(res.contacts) == 1
    ct = res.contacts[0]
    assert 0.4 < ct.time < 0.5 < ct.end < 0.6
    assert ct.depth == pytest.approx(R + a, abs=RESOLUTION)
    assert ct.cls is ContactClass.OBSTACLE_FAULT


def test_robot_driving_into_static_wall_is_robot_fault():
    sc = scene([Polygon([(1.0, -1), (2, -1), (2, 1), (1.0, 1)], name="wall")], duration=1.0)
    res = simulate(sc, Constant((1.5, 0.0)), goal_tol=1e-3)
    assert res.contacts and res.contacts[0].cls is ContactClass.ROBOT_FAULT
    assert res.contacts[0].time == pytest.approx(0.75 / 1.5, abs=0.02)
    assert res.collisions  # the sampled check sees it too


# ---------------------------------------------------------------------------------------
# holds on / off, YAML and JSON round trip
# ---------------------------------------------------------------------------------------
def test_holds_off_runs_standing_robot_over_holds_on_does_not():
    chaser = Circle((3.0, 0.0), 0.3, ConstantVelocity(v=(-1.0, 0.0)), name="chaser")
    on = simulate(scene([chaser], duration=4.0), Constant((0.0, 0.0)))
    off = simulate(scene([chaser], duration=4.0, holds=False), Constant((0.0, 0.0)))
    assert on.holds_enforced and not off.holds_enforced
    assert on.holds > 0 and on.collisions == () and on.contacts == ()
    assert off.holds == 0 and off.collisions
    assert off.contacts and all(c.cls is ContactClass.OBSTACLE_FAULT for c in off.contacts)
    # the scenario's key is the default, the argument overrides it
    assert not simulate(scene([chaser], duration=1.0, holds=False),
                        Constant((0.0, 0.0))).holds_enforced
    assert simulate(scene([chaser], duration=1.0, holds=False), Constant((0.0, 0.0)),
                    holds=True).holds_enforced


def test_holds_key_round_trips_in_yaml_and_result_json(tmp_path):
    sc = scene([Circle((3.0, 0.0), 0.3, ConstantVelocity(v=(-1.0, 0.0)), name="c")],
               holds=False, duration=3.0)
    d = sc.to_dict()
    assert d["holds"] is False
    back = scenario_from_dict(d)
    assert back.holds is False
    assert "holds" not in scene([]).to_dict()  # default files unchanged
    with pytest.raises(Exception, match="holds"):
        scenario_from_dict({**d, "holds": "no"})
    res = simulate(back, Constant((0.0, 0.0)))
    assert res.contacts
    res.to_json(tmp_path / "r.json")
    again = Result.from_json(tmp_path / "r.json")
    assert again.contacts == res.contacts and again.holds_enforced is False


# ---------------------------------------------------------------------------------------
# 2. velocities of motion models
# ---------------------------------------------------------------------------------------
MOTIONS = [
    Static(rotation_rate=0.4),
    ConstantVelocity(v=(0.3, -0.2), rotation_rate=0.5),
    Interval(points=((1.0, (1.0, 1.0)), (2.0, (3.0, 1.0)), (2.5, (3.0, 0.0)))),
    Waypoints(points=((1.0, 0.0), (1.0, 0.0), (2.0, 2.0)), speed=0.7),
    Sinusoidal(amplitude=(0.5, 0.2), period=3.0, rotation_rate=-1.0),
]


@pytest.mark.parametrize("motion", MOTIONS, ids=lambda m: type(m).__name__)
def test_motion_velocity_matches_finite_differences(motion):
    ob = Polygon([(0, 0), (1, 0), (1, 1), (0.5, 0.3), (0, 1)], motion, name="p")
    m = ob.motion
    h = 1e-6
    for t in np.linspace(0.05, 4.95, 60):
        fd = (m.displacement(t + h) - m.displacement(t - h)) / (2 * h)
        kink = np.hypot(*(fd - m.velocity(t))) > 1e-5
        if kink:  # within h of a knot: the right derivative
            fd = (m.displacement(t + 2 * h) - m.displacement(t + h)) / h
        np.testing.assert_allclose(m.velocity(t), fd, atol=1e-5)
        assert np.hypot(*m.velocity(t)) <= m.max_speed(t - 0.1, t + 0.1) + 1e-12
        rate = (m.rotation(t + h) - m.rotation(t - h)) / (2 * h)
        assert m.angular_rate(t) == pytest.approx(rate, abs=1e-6)
        # a material point's velocity: finite differences of the moved body
        q = ob.at(t).exterior.coords[2]
        q_next = np.asarray(ob.at(t + h).exterior.coords[2])
        np.testing.assert_allclose(ob.point_velocity(q, t), (q_next - q) / h, atol=1e-4)


# ---------------------------------------------------------------------------------------
# 3. swept sets contain every pose over the period
# ---------------------------------------------------------------------------------------
SHAPES = [
    lambda m: Circle((0.0, 0.0), 0.4, m, name="c"),
    lambda m: Ellipse((0.0, 0.0), (0.6, 0.2), 0.3, m, name="e"),
    lambda m: Polygon([(0, 0), (2, 0), (2, 2), (1.6, 2), (1.6, 0.4), (0.4, 0.4), (0.4, 2),
                       (0, 2)], m, name="U"),
]


@pytest.mark.parametrize("motion", MOTIONS, ids=lambda m: type(m).__name__)
@pytest.mark.parametrize("shape", range(len(SHAPES)))
def test_swept_contains_every_pose(motion, shape):
    ob = SHAPES[shape](motion)
    for t0 in (0.0, 0.9, 1.9, 2.4):
        t1 = t0 + 0.4
        S = shapely.buffer(ob.swept(t0, t1), 1e-9)
        assert isinstance(ob.swept(t0, t1), shapely.Polygon)
        for s in np.linspace(t0, t1, 101):
            assert S.contains(ob.at(s)), (t0, s)
        # not a gross over-approximation: within the ball bound of the first pose
        V = ob.max_point_speed(t0, t1) * (t1 - t0)
        ball = shapely.buffer(ob.at(t0), V + 0.01)
        assert shapely.area(shapely.difference(ob.swept(t0, t1), ball)) < 0.02 * ball.area


def _regular(n, r, c=(0.0, 0.0), phase=0.0):
    a = phase + np.arange(n) * 2 * np.pi / n
    xy = np.column_stack([c[0] + r * np.cos(a), c[1] + r * np.sin(a)])
    return np.vstack([xy, xy[:1]])


def test_thinned_convex_rings_contain_theirs_within_the_tolerance():
    """geometry.hull.outer_simplify_rings (how the pieces of a sweep, Obstacle.cover, lose
    vertices): each result is a valid convex polygon that contains its ring (every pose the
    ring stood for stays covered) and whose vertices are all within the tolerance of it
    (Hausdorff), never with more vertices; a dilated pedestrian's 64-gon loses about half."""
    from tunnelqp.geometry.cover import convex_hull_ring
    from tunnelqp.geometry.hull import outer_simplify_rings

    rng = np.random.default_rng(11)
    rings = [_regular(n, r, rng.uniform(-5, 5, 2), rng.uniform(0, 1))
             for n in (5, 8, 16, 33, 64, 128) for r in (0.05, 0.55, 2.0)]
    rings += [convex_hull_ring(rng.normal(size=(m, 2)) * rng.uniform(0.1, 3, 2))
              for m in (6, 20, 200) for _ in range(4)]
    disc = _regular(64, 0.55)[:-1]
    rings += [convex_hull_ring(np.vstack([disc, disc + np.array([0.3, 0.1])])),  # a capsule
              convex_hull_ring(np.array([[0, 0], [4, 0], [4, 1e-3], [2, 2e-3], [0, 1e-3]]))]
    xy = np.vstack(rings)
    off = np.cumsum([0] + [len(r) for r in rings]).astype(np.int64)
    for tol in (0.001, 0.005, 0.02):
        S, so = outer_simplify_rings(xy, off, tol)
        assert len(so) == len(off)
        for i, ring in enumerate(rings):
            A, B = shapely.Polygon(ring), shapely.Polygon(S[so[i]:so[i + 1]])
            assert B.is_valid and B.area >= (1 - 1e-12) * B.convex_hull.area
            assert B.buffer(1e-9).contains(A), (tol, i)
            far = shapely.distance(shapely.points(S[so[i]:so[i + 1]]), A).max()
            assert far <= tol * (1 + 1e-9), (tol, i, far)
            assert so[i + 1] - so[i] <= len(ring)
    S, so = outer_simplify_rings(_regular(64, 0.55), np.array([0, 65]), 0.005)
    assert so[1] <= 40


@pytest.mark.parametrize("shape", range(len(SHAPES)))
def test_sweep_cover_is_the_exact_cover_thinned(shape):
    """The pieces sweeps are built from (Obstacle.cover) contain geometry.convex_cover's
    exact pieces and lie within sweep.COVER_TOLERANCE of them; a sweep of a moving body
    then contains every pose (test above) with fewer vertices than the exact pieces give."""
    from tunnelqp.geometry.cover import convex_cover
    from tunnelqp.sweep import COVER_TOLERANCE

    ob = SHAPES[shape](ConstantVelocity(v=(0.8, -0.3))).dilate(0.25)
    exact = convex_cover(ob.body())
    assert len(ob.cover) == len(exact)
    for a, b in zip(exact, ob.cover, strict=True):
        A, B = shapely.Polygon(a), shapely.Polygon(b)
        assert B.buffer(1e-9).contains(A)
        assert shapely.distance(shapely.points(b), A).max() <= COVER_TOLERANCE * (1 + 1e-9)
    assert sum(len(b) for b in ob.cover) < sum(len(a) for a in exact)
    S = ob.swept(1.0, 1.2)
    for s in np.linspace(1.0, 1.2, 41):
        assert shapely.buffer(S, 1e-9).contains(ob.at(s))


# ---------------------------------------------------------------------------------------
# velocity estimation from polygons
# ---------------------------------------------------------------------------------------
def test_velocity_estimates_on_known_motions():
    from tunnelqp.velocity import VelocityEstimator

    obs = [Circle((0.0, 0.0), 0.3, ConstantVelocity(v=(0.8, -0.3)), name="a"),
           Polygon([(3, 3), (4, 3), (4, 4)], ConstantVelocity(v=(-0.5, 0.2)), name="b"),
           Circle((-3.0, 1.0), 0.4, Sinusoidal(amplitude=(0.6, 0.0), period=4.0), name="s")]
    dt = 0.2
    by_id, by_match = VelocityEstimator(smoothing=0.5), VelocityEstimator(smoothing=0.5)
    rng = np.random.default_rng(3)
    for k in range(40):
        t = k * dt
        polys = [o.at(t) for o in obs]
        est = by_id.update(t, polys, ids=["a", "b", "s"])
        order = rng.permutation(3)  # matching must not rely on the order
        est_m = by_match.update(t, [polys[i] for i in order])
        if k == 0:
            assert not est.known.any() and np.all(est.velocities == 0)
            continue
        assert est.known.all()
        # constant velocity: exact from the second sighting on
        np.testing.assert_allclose(est.velocities[0], (0.8, -0.3), atol=1e-9)
        np.testing.assert_allclose(est.velocities[1], (-0.5, 0.2), atol=1e-9)
        inv = np.argsort(order)
        np.testing.assert_allclose(est_m.velocities[inv], est.velocities, atol=1e-9)
        assert len(set(est_m.ids)) == 3
        if k > 10:  # sinusoid: lag error within A * (2 pi / T) * dt / alpha
            true = obs[2].velocity(t)
            assert np.hypot(*(est.velocities[2] - true)) <= 0.6 * 2 * np.pi / 4.0 * dt / 0.5
    by_id.reset()
    assert not by_id.update(10.0, [obs[0].at(10.0)], ids=["a"]).known.any()


# ---------------------------------------------------------------------------------------
# social force crowd
# ---------------------------------------------------------------------------------------
def test_social_force_crowd_walks_reacts_and_respects_its_speed_cap():
    from tunnelqp.crowd import Crowd, SocialForce, social_force_pedestrians
    from tunnelqp.obstacles import obstacle_from_dict

    peds = social_force_pedestrians([(0.0, 0.0), (6.0, 0.1)], [(6.0, 0.0), (0.0, 0.0)],
                                    speeds=(1.2, 1.0))
    wall = Polygon([(-1, 1.5), (7, 1.5), (7, 2), (-1, 2)], name="wall")
    crowd = Crowd(peds, [wall])
    still = np.array([3.0, -5.0])
    for _ in range(15):
        crowd.advance(0.2, lambda s: still, np.zeros(2))
    # they walked towards their goals, did not walk through each other, kept the cap
    assert peds[0].at(3.0).centroid.x > 2.0 and peds[1].at(3.0).centroid.x < 4.0
    ts = np.linspace(0, 3.0, 301)
    gap = [np.hypot(*(crowd.position(0, s) - crowd.position(1, s))) for s in ts]
    assert min(gap) > 0.3
    for i, o in enumerate(peds):
        step = [np.hypot(*(crowd.position(i, b) - crowd.position(i, a)))
                for a, b in itertools.pairwise(ts)]
        assert max(step) <= o.motion.max_speed(0, 3) * 0.01 + 1e-12
        assert all(shapely.distance(wall.at(0), o.at(s)) > 0 for s in ts)
        # the swept set of the past contains the poses; the unknown future is a ball
        S = shapely.buffer(o.swept(1.0, 1.4), 1e-9)
        assert all(S.contains(o.at(s)) for s in np.linspace(1.0, 1.4, 41))
        fut = o.swept(3.0, 3.2)
        assert fut.area >= shapely.buffer(o.at(3.0), o.motion.max_speed(3, 3.2) * 0.2).area * 0.99
    # a pedestrian facing a standing robot on its way steps aside
    solo = social_force_pedestrians([(0.0, 0.0)], [(6.0, 0.0)], speeds=1.2)
    c2 = Crowd(solo)
    robot_at = np.array([3.0, 0.3])  # off the line (no symmetric deadlock)
    for _ in range(25):
        c2.advance(0.2, lambda s: robot_at, np.zeros(2), 0.25)
    dmin = min(np.hypot(*(c2.position(0, s) - robot_at)) for s in np.linspace(0, 5, 501))
    assert dmin > 0.5 + 0.1
    assert c2.position(0, 5.0)[0] > 3.5  # and walked on past it
    # YAML form round trips
    d = peds[0].to_dict()
    assert d["motion"] == {"social_force": {"goal": [6.0, 0.0], "speed": 1.2}}
    assert isinstance(obstacle_from_dict(d).motion, SocialForce)
    with pytest.raises(Exception, match="social_force"):
        obstacle_from_dict({"circle": {"center": [0, 0], "radius": 0.2},
                            "motion": {"social_force": {"speed": 1.0}}})


def test_social_crowd_scenario_needs_holds_off():
    from tunnelqp.errors import InvalidScenarioError
    from tunnelqp.scenarios import load_scenario

    sc = load_scenario("social_crowd")
    assert sc.holds is False
    with pytest.raises(InvalidScenarioError, match="holds"):
        simulate(sc, Constant((0.0, 0.0)), holds=True, duration=0.4)
    res = simulate(sc, Constant((0.0, 0.0)), duration=2.0)
    assert res.clocks[-1, -1] == pytest.approx(2.0)


# ---------------------------------------------------------------------------------------
# velocity-aware clearance in closed loop
# ---------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def controllers():
    import tunnelqp

    robot = Omnidirectional(0.25)
    # generous budgets: no budget fallback under load, so the runs are deterministic
    base = tunnelqp.ControllerParams(R=(250.0, 250.0), workspace_budget=0.1, path_budget=0.05,
                                     mpc_budget=0.04, plan_budget=0.005)
    return robot, {"off": tunnelqp.TunnelController(robot, base),
                   "on": tunnelqp.TunnelController(robot, base.replace(v_obs_max=math.inf))}


@pytest.mark.parametrize("T", [1.9, 2.0])
def test_obstacle_crossing_mid_period_contact_off_none_on(controllers, T, fake_clock):
    """A 3 m/s disc crosses the robot's path x = 2.5 at t = T: the controller that sees only
    its poses drives into its sweep between samples; the velocity-aware one waits for it."""
    robot, ctrl = controllers
    dart = Circle((2.5, 3.0 * T), 0.1, ConstantVelocity(v=(0.0, -3.0)), name="dart")
    sc = Scenario(name="cross", description="", obstacles=(dart,), robot=robot,
                  x0=np.zeros(2), goal=np.array([6.0, 0.0]), dt=0.2, duration=8.0,
                  bounds=np.array([[-1, -3], [7, 3]]), holds=False)
    off = simulate(sc, ctrl["off"])
    on = simulate(sc, ctrl["on"], keep_infos=True)
    assert off.contacts, "the velocity-unaware controller should be hit"
    assert on.reached and on.contacts == () and on.collisions == ()
    # what the velocity-aware controller certified: the travelled segment misses the sweep;
    # a step that started inside the sweep and escaped: for some split of the period
    # (sweep.ESCAPE_PHASES), each sub-segment misses the sweep of its sub-interval
    from tunnelqp.sweep import ESCAPE_PHASES

    d = dart.dilate(robot.radius)

    def misses(t, h, a, b):
        seg = shapely.LineString([a, b]) if np.any(a != b) else shapely.Point(a)
        return not d.swept(t, t + h).intersects(seg)

    for k in range(len(on.inputs)):
        t = on.times[k]
        p0, p1 = on.positions[k], on.positions[k + 1]
        if str(on.step_infos[k].stages.get("sweep", "")).startswith("escape"):
            assert any(all(misses(t + i * sc.dt / n, sc.dt / n, p0 + i / n * (p1 - p0),
                               p0 + (i + 1) / n * (p1 - p0)) for i in range(n))
                       for n in ESCAPE_PHASES), k
        else:
            assert misses(t, sc.dt, p0, p1), k
    assert on.step_infos[5].velocities is not None
    # holds on: today's run, Assumption 2 keeps the dart off the robot
    held = simulate(sc, ctrl["off"], holds=True)
    assert held.holds_enforced and held.collisions == ()


def test_v_obs_max_parameter_rules():
    import tunnelqp
    from tunnelqp.errors import InvalidParameterError

    assert tunnelqp.ControllerParams().v_obs_max is None
    assert tunnelqp.ControllerParams(v_obs_max=1).v_obs_max == 1.0
    assert tunnelqp.ControllerParams(v_obs_max=math.inf).v_obs_max == math.inf
    for bad in (-0.1, math.nan, "fast", True):
        with pytest.raises(InvalidParameterError, match="v_obs_max"):
            tunnelqp.ControllerParams(v_obs_max=bad)


def test_swept_obstacles_polygons_and_ball():
    from tunnelqp.sweep import swept_obstacles

    box = shapely.box(0, 0, 1, 1)
    moving = Circle((3.0, 0.0), 0.3, ConstantVelocity(v=(1.0, 0.0)), name="m")
    out = swept_obstacles([box, moving], 0.0, 0.2, 0.5)
    # polygon: the ball of 0.5 * 0.2 m; a disc moving 0.2 m: its own capsule (tighter)
    assert out[0].contains(shapely.buffer(box, 0.0999))
    assert not out[0].contains(shapely.buffer(box, 0.2))
    assert all(out[1].buffer(1e-9).contains(moving.at(s)) for s in np.linspace(0, 0.2, 21))
    # no bound: polygons as given
    assert swept_obstacles([box], 0.0, 0.2, math.inf)[0].equals(box)
    # a tighter bound than the model (v = 0.1 < 1): the ball wins
    slow = swept_obstacles([moving], 0.0, 0.2, 0.1)[0]
    assert slow.area < out[1].area


def test_robot_inside_a_sweep_degrades_to_the_poses_not_a_deadlock(controllers, fake_clock):
    """With holds on, a held obstacle waits beside the robot; its sweep (as if it moved)
    covers the robot. The velocity-aware controller then uses the poses at t (the paper's
    guarantee) instead of standing still for ever."""
    robot, ctrl = controllers
    # a disc that will be held right in front of the robot's straight path
    ob = Circle((3.0, 3.0), 0.4, ConstantVelocity(v=(0.0, -1.0)), name="crosser")
    sc = Scenario(name="held", description="", obstacles=(ob,), robot=robot, x0=np.zeros(2),
                  goal=np.array([6.0, 0.0]), dt=0.2, duration=12.0,
                  bounds=np.array([[-1, -3], [7, 3]]))
    import tunnelqp

    # with escapes (the default) the robot backs off the crosser's sweep before it is held
    res = simulate(sc, ctrl["on"], holds=True, keep_infos=True)
    assert res.reached and res.collisions == ()
    assert any(str(i.stages["sweep"].status) == "escape" for i in res.step_infos
               if "sweep" in i.stages)
    # without: the held obstacle waits beside the robot, whose steps use the poses at t.
    # (Whether it then arrives is not the sweep's doing: beside the held disc the clearance
    # falls to a few cm, where the MPC's certificate may fail and, escapes off, the robot
    # stands for good as it would beside a static obstacle; this scene does so or not by
    # millimetres of the sweeps' construction.)
    no_esc = tunnelqp.TunnelController(robot, ctrl["on"].params.replace(escape=False))
    res = simulate(sc, no_esc, holds=True, keep_infos=True)
    assert res.collisions == () and res.holds > 0
    notes = [i.stages["sweep"] for i in res.step_infos if "sweep" in i.stages]
    assert notes and all(str(n.status) == "fallback" for n in notes)
    # those steps moved the robot (certified against the poses at t), not a stand-still
    moved = [k for k, i in enumerate(res.step_infos) if "sweep" in i.stages
             and np.any(res.positions[k + 1] != res.positions[k])]
    assert moved


@pytest.mark.parametrize("kind", ["u", "l", "star", "convex", "circle"])
def test_convex_cover_covers_with_few_convex_pieces(kind):
    """The pieces of geometry.convex_cover are convex, cover the (dilated) polygon, stay
    within it up to the merge tolerance, and are few (one per convex lobe, not per edge)."""
    from tunnelqp.geometry.cover import convex_cover
    from tunnelqp.scenes.shapes import random_shape

    rng = np.random.default_rng(7)
    for _ in range(5):
        poly = random_shape(rng, (kind,), np.zeros(2), 0.5, None, "x").dilate(0.25).at(0.0)
        pieces = [shapely.Polygon(p) for p in convex_cover(poly)]
        union = shapely.union_all(pieces)
        assert all(p.area >= (1 - 1e-9) * shapely.convex_hull(p).area for p in pieces)
        assert shapely.area(shapely.difference(poly, union)) < 1e-9 * poly.area
        assert shapely.area(shapely.difference(union, poly)) < 1e-5 * poly.area
        n_reflex = {"u": 2, "l": 1, "star": 8, "convex": 0, "circle": 0}[kind]
        assert len(pieces) <= 2 * n_reflex + 1


# the walker crosses the goal (the robot's start): the controller says so, as it should
@pytest.mark.filterwarnings("ignore::tunnelqp.errors.GoalUnreachableWarning")
def test_robot_inside_a_sweep_escapes_in_continuous_time(controllers, fake_clock):
    """Holds off, a disc walks at 0.6 m/s straight through the robot standing at its goal.
    The velocity-unaware controller is run over (the obstacle's fault); the velocity-aware
    one, once inside the disc's sweep, moves away by escapes certified against the sweeps of
    sub-intervals of the period (tunnelqp.escape with tunnelqp.sweep.sweep_phases): no
    contact in continuous time, and it comes back to its goal."""
    import tunnelqp

    robot, ctrl = controllers
    walker = Circle((3.0, 0.05), 0.4, ConstantVelocity(v=(-0.6, 0.0)), name="walker")
    sc = Scenario(name="walk", description="", obstacles=(walker,), robot=robot,
                  x0=np.zeros(2), goal=np.zeros(2), dt=0.2, duration=14.0,
                  bounds=np.array([[-8, -3], [4, 3]]), holds=False)
    off = simulate(sc, ctrl["off"], settle=14.0)
    assert off.contacts_of(ContactClass.OBSTACLE_FAULT)
    on = simulate(sc, ctrl["on"], settle=14.0, keep_infos=True)
    assert on.contacts == () and on.collisions == ()
    esc = [k for k, i in enumerate(on.step_infos) if str(i.stages.get("sweep", "")) .startswith(
        "escape")]
    assert esc and all(np.any(on.positions[k + 1] != on.positions[k]) for k in esc)
    assert np.hypot(*on.positions[-1]) < 0.1  # back at the goal after the walker passed
    # escape off: the same controller falls back to the poses at t and is run over
    no_esc = tunnelqp.TunnelController(robot, ctrl["on"].params.replace(escape=False))
    assert simulate(sc, no_esc, settle=14.0).contacts


def test_campaign_episode_gives_the_aware_controller_the_motion_models(fake_clock):
    """Regression (crowd/unicycle/0, holds off, v_obs_max = 1e9: a campaign episode that had a
    robot-fault contact).  The campaign times the controller through a wrapper, which hid
    ``accepts_motion``: the controller got plain polygons, whose sweeps under a 1e9 m/s bound
    cover everything, so every step fell back to the poses at t (the velocity-unaware
    controller, which under budget overruns drove into crossers).  Through the campaign's
    runner, the sweeps must come from the motion models: most steps use them, and no contact
    is the robot's fault."""
    from tunnelqp.campaign.episodes import EpisodeSpec, simulate_episode

    spec = EpisodeSpec(seed=0, family="crowd", robot="unicycle",
                       overrides=(("holds", False), ("v_obs_max", 1e9)))
    _sc, result, row = simulate_episode(spec)
    assert result is not None and row.robot_fault_contacts == 0
    fell_back = sum(1 for i in result.infos
                    if i["stages"].get("sweep", {}).get("status") == "fallback")
    # with the motion hidden every one of the steps fell back (63 of 63)
    assert fell_back < 0.5 * len(result.infos)
    assert not result.contacts_of(ContactClass.ROBOT_FAULT)


def test_a_step_inside_a_sweep_moves_only_when_certified_in_continuous_time(fake_clock):
    """Regression (crowd/unicycle/8, 30 kinematic crossers, holds off, aware).  Inside a
    crosser's sweep with no certified escape, a step falls back to the poses at t; the input
    found there used to be applied as is, and the robot drove into a crosser during that
    period (a contact beginning while it moved, at t = 2.19 s).  Now such an input is applied
    only when its sub-segments miss the period's phases, else the robot stands: with (A1')
    (true motion models) every contact begins in a period in which the robot stands, so none
    is the robot's fault."""
    from tunnelqp.controller import TunnelController
    from tunnelqp.scenes import random_scene

    sc = random_scene("crowd", "unicycle", 8).with_overrides(holds=False, v_obs_max=1e9)
    r = simulate(sc, TunnelController(sc.robot, sc.controller_params()))
    P = r.positions
    for c in r.contacts:
        k = min(int(c.time / sc.dt + 1e-9), len(P) - 2)
        assert np.array_equal(P[k + 1], P[k]), f"contact at t={c.time} began while moving"
    assert r.contacts and not r.contacts_of(ContactClass.ROBOT_FAULT)
    guarded = [i for i in r.infos if "not certified in continuous time" in
               i["stages"].get("sweep", {}).get("reason", "")]
    assert guarded and all(i["status"] == "fallback" for i in guarded)
    assert r.reached


def test_phase_distances_sign_matches_the_full_distance_matrix():
    """escape.phase_distances measures only the sets a sub-segment can reach; its sign (the
    certificate) must be the full obstacle-by-segment matrix's, on a crowd's real phases."""
    from tunnelqp.escape import phase_distances
    from tunnelqp.scenes import random_scene
    from tunnelqp.simulation import ClockedObstacle
    from tunnelqp.sweep import sweep_phases

    sc = random_scene("crowd", "unicycle", 3)
    obs = [ClockedObstacle(o.dilate(0.25), 0.0) for o in sc.obstacles]
    rng = np.random.default_rng(0)
    checked = positive = 0
    for n in (1, 4, 16):
        phases = sweep_phases(obs, 1.0, 0.2, 1e9, n)
        for _ in range(20):
            p = rng.uniform(-6, 6, 2)
            P1 = p + rng.uniform(-0.6, 0.6, (12, 2))
            got = phase_distances(p, P1, phases)
            full = np.full(len(P1), np.inf)
            for i, ph in enumerate(phases):
                a, b = p + (i / n) * (P1 - p), p + ((i + 1) / n) * (P1 - p)
                segs = shapely.linestrings(np.stack([a, b], axis=1))
                full = np.minimum(full, shapely.distance(ph[:, None], segs[None, :]).min(0))
            assert np.array_equal(got > 0, full > 0)
            assert np.all(got[full > 0] <= full[full > 0] + 1e-12)
            checked += len(P1)
            positive += int(np.sum(full > 0))
    assert 0 < positive < checked  # both outcomes occur


@pytest.mark.parametrize("family", ["dynamic", "crowd"])
def test_swept_pieces_of_many_at_once_are_each_ones_own(family):
    """sweep.swept_pieces_many (one kernel for every obstacle) gives each obstacle the
    rings it gets alone, on scenes with rotating, non-convex (several pieces), waypoint,
    sinusoidal and static obstacles, at decision times with and without motion."""
    from tunnelqp.scenes import random_scene
    from tunnelqp.sweep import swept_pieces_many

    for seed in range(4):
        obs = [o.dilate(0.25) for o in random_scene(family, "unicycle", seed).obstacles]
        for t0 in (0.0, 1.3, 7.9):
            many = swept_pieces_many([(o, t0, t0 + 0.2) for o in obs])
            for o, got in zip(obs, many, strict=True):
                alone = o.swept_pieces(t0, t0 + 0.2)
                assert (got is None) == (alone is None) == o.is_static
                if got is not None:
                    assert len(got) == len(alone) == len(o.cover)
                    assert all(np.array_equal(a, b) for a, b in zip(got, alone, strict=True))


def test_poses_of_many_at_once_are_each_ones_own():
    """sweep.poses_many (the translated bodies moved in one shapely call) gives every
    obstacle the polygon its own at(t) gives, on the simulator's clocked view with clock
    offsets, rotating and static obstacles included; plain polygons pass through."""
    from tunnelqp.scenes import random_scene
    from tunnelqp.simulation import ClockedObstacle
    from tunnelqp.sweep import poses_many

    for family in ("dynamic", "crowd"):
        for seed in range(3):
            obs = [o.dilate(0.25) for o in random_scene(family, "unicycle", seed).obstacles]
            items = [ClockedObstacle(o, -0.4 * (j % 3)) for j, o in enumerate(obs)]
            plain = shapely.box(0, 0, 1, 1)
            for t in (0.0, 2.2, 9.6):
                got = poses_many([*items, plain], t)
                assert got[-1] is plain
                for o, g in zip(items, got, strict=False):
                    want = o.at(t)
                    assert np.array_equal(shapely.get_coordinates(g),
                                          shapely.get_coordinates(want))



def _record_legs(ctrl):
    """Wrap ``ctrl.step`` to record, per step, the turn's leg (gear, travelled) before and
    after the step and the step's stages; returns the list it fills."""
    legs = []
    step = ctrl.step

    def recording(x, obstacles, goal, t):
        before = (ctrl.turn.gear, ctrl.turn.travelled)
        u, info = step(x, obstacles, goal, t)
        legs.append((before, (ctrl.turn.gear, ctrl.turn.travelled), info.stages))
        return u, info

    ctrl.step = recording
    return legs

def test_a_car_turn_counts_the_input_applied_not_the_one_it_proposed(fake_clock):
    """A car turns on the spot across a slot (tests/scenes/liveness/bicycle_slot_across, the
    multi-point turn) while a disc walks across the slot's mouth into it (holds off, aware).
    Inside the disc's sweep the turn's input, found against the poses at t, fails the
    continuous-time check and the car stands instead; the turn's leg must then stay where it
    was (it used to count the refused move, ending its legs early).  On every step of a leg
    the leg's distance grows by exactly the distance the car moved.  (Since the aware
    controller plans around the sweeps of obstacles coming at the robot, the turn plans
    around this walker's and no move of it is refused here: the leg accounting is what
    remains asserted; a refused move, where one occurs, must leave the leg as it was.)"""
    import dataclasses
    from pathlib import Path

    import tunnelqp
    from tunnelqp.escape import EscapeKind

    sc = tunnelqp.load_scenario(Path(__file__).parent / "scenes" / "liveness"
                                / "bicycle_slot_across.yaml")
    walker = Circle((0.6, 2.8), 0.25, ConstantVelocity(v=(-0.3, -0.4)), name="walker")
    sc = dataclasses.replace(sc, obstacles=(*sc.obstacles, walker), holds=False,
                             duration=8.0)
    ctrl = tunnelqp.TunnelController(sc.robot, sc.controller_params().replace(v_obs_max=1e9))
    legs = _record_legs(ctrl)
    res = simulate(sc, ctrl)
    P = res.positions
    turn = [k for k, (_, _, st) in enumerate(legs)
            if "escape" in st and st["escape"].status is EscapeKind.MULTIPOINT_TURN]
    refused = [k for k in turn if "not certified in continuous time" in
               str(legs[k][2].get("sweep", ""))]
    assert len(turn) >= 10  # the turn runs (15 steps since its legs face the way, 1 m/s)
    for k in refused:  # the car stood: the leg is where it was
        assert np.array_equal(P[k + 1], P[k])
        assert legs[k][1] == legs[k][0], (k, legs[k])
    for k in turn:  # a leg's distance is the distance driven in it
        (g0, d0), (g1, d1), _ = legs[k]
        if g0 is not None and g1 == g0:
            assert d1 == pytest.approx(d0 + float(np.hypot(*(P[k + 1] - P[k]))), abs=1e-12)
    assert not res.contacts_of(ContactClass.ROBOT_FAULT)


def test_a_refused_turn_move_keeps_the_leg(fake_clock):
    """The car of the previous test turns across its slot; a disc rests outside the slot's
    mouth and darts across the car's way during one period (Interval: at rest at the step's
    time, 15 m/s from mid-period on).  Planned on the disc at rest (its velocity at t is 0),
    the turn proposes its forward move (in this still world a step of its searched plan,
    tunnelqp.manoeuvre); the sweep of the period holds the dart, the move's late
    sub-segments meet its phases, and the continuous-time guard refuses it (an escape or the
    stand-still in its place): the car's position does not change and the leg (gear,
    distance) stays where it was.  (The leg's own counting of applied moves is guarded by the
    test before, whose world moves.  The dart is aimed at the car's pose and time of that
    forward move, 4.0 s: if the turn's pace changes, re-aim it; the test asserts a refusal,
    so it cannot pass without one.)"""
    import dataclasses
    from pathlib import Path

    import tunnelqp
    from tunnelqp.escape import EscapeKind

    sc = tunnelqp.load_scenario(Path(__file__).parent / "scenes" / "liveness"
                                / "bicycle_slot_across.yaml")
    outside, across, beyond = (0.349, 1.859), (-0.854, 0.905), (-2.057, -0.049)
    dart = Circle(outside, 0.15, Interval(points=((4.05, outside), (4.15, across),
                                                  (4.25, beyond))), name="dart")
    sc = dataclasses.replace(sc, obstacles=(*sc.obstacles, dart), holds=False, duration=5.0)
    ctrl = tunnelqp.TunnelController(sc.robot, sc.controller_params().replace(v_obs_max=1e9))
    legs = _record_legs(ctrl)
    res = simulate(sc, ctrl)
    P = res.positions
    # a turn step whose proposal moved and failed the phases ("meets a sweep": a standing
    # input is always certified), replaced by what the guard certified
    refused = [k for k, (_, _, st) in enumerate(legs)
               if "escape" in st and st["escape"].status is EscapeKind.MULTIPOINT_TURN
               and any(m in str(st.get("sweep", "")) for m in (
                   "the planned input meets a sweep", "not certified in continuous time"))]
    assert refused, "no turn move was refused: re-aim the dart"
    for k in refused:
        assert np.array_equal(P[k + 1], P[k])  # the car stood (its wheels may turn)
        assert legs[k][0][0] is not None and legs[k][1] == legs[k][0], (k, legs[k])
    assert not res.contacts_of(ContactClass.ROBOT_FAULT)


def test_escape_phases_are_the_period_split_the_coarsest_that_frees_the_robot():
    """sweep.escape_phases (its first phase reused from the test that chose the split) gives
    the sets sweep_phases builds for that split, on a crowd's real sweeps, for robots inside
    some sweep; the first phase misses the robot."""
    from tunnelqp.scenes import random_scene
    from tunnelqp.simulation import ClockedObstacle
    from tunnelqp.sweep import ESCAPE_PHASES, escape_phases, sweep_phases, swept_obstacles

    sc = random_scene("crowd", "unicycle", 3)
    obs = [ClockedObstacle(o.dilate(0.25), 0.0) for o in sc.obstacles]
    t, dt = 1.0, 0.2
    swept = np.empty(len(obs), dtype=object)
    swept[:] = swept_obstacles(obs, t, dt, 1e9)
    found = 0
    for j in range(0, len(obs), 3):  # a robot just inside obstacle j's sweep, outside its pose
        c = np.asarray(shapely.get_coordinates(swept[j]))
        pose = obs[j].at(t)
        for p in c[::7]:
            p = p + 1e-3 * (shapely.centroid(swept[j]).coords[0] - p)
            if pose.distance(shapely.Point(p)) < 0.02:
                continue
            phases = escape_phases(obs, swept, p, 0.4, t, dt, 1e9)
            if phases is None:
                continue
            n = len(phases)
            assert n in ESCAPE_PHASES and float(shapely.distance(
                phases[0], shapely.Point(p)).min()) > 0
            near = shapely.distance(swept, shapely.Point(p)) <= 0.4
            ref = sweep_phases(obs, t, dt, 1e9, n, swept, near)
            assert all(shapely.equals_exact(a, b, 0.0).all() for a, b in zip(phases, ref,
                                                                              strict=True))
            found += 1
    assert found > 3

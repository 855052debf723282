"""Baseline controllers, the disc covering, and the per-episode metrics (hand-computed bounds)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

import tunnelqp
from tunnelqp.baselines import CONTROLLERS, PAPER_CHANGES, make_controller
from tunnelqp.baselines.discs import DiscCoverCache, disc_cover
from tunnelqp.baselines.metrics import episode_metrics, shortest_path_length
from tunnelqp.baselines.planner import PlannerController, PlannerStatus, lookahead_point
from tunnelqp.errors import InvalidParameterError, InvalidRobotError
from tunnelqp.geometry import outer_radius_factor
from tunnelqp.scenarios import scenario_from_dict


def _scene(robot: dict, obstacles: list, start, goal, duration=20.0, name="t") -> tunnelqp.Scenario:
    return scenario_from_dict({"name": name, "dt": 0.2, "duration": duration, "goal": list(goal),
                               "robot": {**robot, "state": list(start)},
                               "obstacles": obstacles})


UNICYCLE = {"model": "unicycle", "radius": 0.25}
OMNI = {"model": "omnidirectional", "radius": 0.25, "vmax": 1.0}
BICYCLE = {"model": "bicycle", "radius": 0.25}
# a corridor 1.5 m wide between two walls, entered from the left, goal beyond it
CORRIDOR = [{"polygon": [[1, 1], [5, 1], [5, 3], [1, 3]], "name": "upper"},
            {"polygon": [[1, -3], [5, -3], [5, -1], [1, -1]], "name": "lower"},
            {"polygon": [[3, 3], [3.5, 3], [3.5, 5], [3, 5]], "name": "fin"}]


def _check_run(sc, res):
    """Reached, no collision (simulator), every applied input within the robot's box."""
    assert res.reached, (res.status, res.positions[-1])
    assert not res.collisions
    assert res.clipped == 0
    u = np.asarray(res.inputs)
    assert np.all(u >= sc.robot.u_min - 1e-12) and np.all(u <= sc.robot.u_max + 1e-12)


# ------------------------------------------------------------------------------------------
# registry
# ------------------------------------------------------------------------------------------


def test_registry_names_and_paper_variant():
    assert set(CONTROLLERS) == {"tunnel", "tunnel-paper", "ds", "planner", "explicit-mpc"}
    sc = tunnelqp.load_scenario("static")
    ours = make_controller("tunnel", sc)
    paper = make_controller("tunnel-paper", sc)
    assert ours.params.p0_fraction == sc.controller_params().p0_fraction < 1.0
    assert paper.params.p0_fraction == PAPER_CHANGES["p0_fraction"] == 1.0
    # everything else unchanged
    assert paper.params.replace(p0_fraction=ours.params.p0_fraction) == ours.params


def test_ds_rejects_wheeled_robots_by_name():
    sc = tunnelqp.load_scenario("static")  # unicycle
    with pytest.raises(InvalidRobotError, match=r"'ds'.*unicycle"):
        make_controller("ds", sc)
    bike = _scene(BICYCLE, [], (0, 0), (1, 0))
    with pytest.raises(InvalidRobotError, match="bicycle"):
        CONTROLLERS["ds"](bike.robot, bike.controller_params(), bike)
    with pytest.raises(InvalidParameterError, match="unknown controller 'nope'"):
        make_controller("nope", sc)


def test_ds_reaches_on_the_omni_scene():
    sc = tunnelqp.load_scenario("omni_static")
    res = tunnelqp.simulate(sc, make_controller("ds", sc))
    _check_run(sc, res)


# ------------------------------------------------------------------------------------------
# planner
# ------------------------------------------------------------------------------------------


def test_lookahead_point_on_a_polyline():
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]])
    np.testing.assert_allclose(lookahead_point(path, path[0], 0.5), [0.5, 0.0])
    # beyond the corner: |(1, y)| = 1.25 -> y = 0.75
    np.testing.assert_allclose(lookahead_point(path, path[0], 1.25), [1.0, 0.75])
    np.testing.assert_allclose(lookahead_point(path, path[0], 10.0), [1.0, 2.0])


@pytest.mark.parametrize("name", ["static", "corridor"])
def test_planner_solves_the_paper_scenes(name):
    sc = tunnelqp.load_scenario(name)
    res = tunnelqp.simulate(sc, make_controller("planner", sc), keep_infos=True)
    _check_run(sc, res)
    assert all(info.timings["total"] > 0 for info in res.step_infos)


@pytest.mark.parametrize("robot", [UNICYCLE, OMNI, BICYCLE], ids=["unicycle", "omni", "bicycle"])
def test_planner_drives_each_robot_through_a_corridor(robot):
    sc = _scene(robot, CORRIDOR, (-1.0, 0.3), (7.0, -0.2), duration=25.0)
    res = tunnelqp.simulate(sc, make_controller("planner", sc), keep_infos=True)
    _check_run(sc, res)
    # it tracked a path, it did not wander: at most 1.3x the shortest path (and at least the
    # shortest path less the goal tolerance, as any collision-free run among static obstacles)
    m = episode_metrics(res, sc)
    assert m.path_length >= m.shortest_path - res.goal_tol
    assert m.path_ratio < 1.3


def test_planner_stands_still_without_a_path():
    robot = tunnelqp.Unicycle(0.25)
    ring = shapely.Point(5, 0).buffer(2.0).difference(shapely.Point(5, 0).buffer(1.5))
    ctrl = PlannerController(robot)
    x = robot.initial_state((0.0, 0.0), 0.0)
    u, info = ctrl.step(x, [ring], (5.0, 0.0), 0.0)
    assert info.status is PlannerStatus.NO_PATH and "no collision-free path" in info.reason
    np.testing.assert_array_equal(u, 0.0)
    assert math.isinf(info.path_length) and "total" in info.timings


def test_planner_monitor_stops_before_a_wall():
    """Heading straight at a wall 0.1 m ahead with the path behind: the segment is checked."""
    robot = tunnelqp.Unicycle(0.25)
    wall = shapely.box(0.1, -1, 0.5, 1)
    ctrl = PlannerController(robot)
    x = np.array([0.0, 0.0, 0.0])
    u, _ = ctrl.step(x, [wall], (-3.0, 0.0), 0.0)
    p1 = robot.f(x, u, 0.2)[:2]
    assert not shapely.LineString([x[:2], p1]).intersects(wall) or np.allclose(p1, x[:2])


# ------------------------------------------------------------------------------------------
# explicit MPC
# ------------------------------------------------------------------------------------------


def test_disc_cover_covers_with_bounded_excess():
    excess = 0.1
    shapes = [shapely.box(0, 0, 3, 1).buffer(0.25),  # a dilated wall
              shapely.Polygon([(0, 0), (2, 0), (2, 0.6), (0.6, 0.6), (0.6, 2), (0, 2)]),  # L
              shapely.Point(1, 1).buffer(1.0, quad_segs=16)]
    for P in shapes:
        c = disc_cover(P, excess)
        discs = [shapely.Point(x).buffer(r, quad_segs=64) for x, r in zip(c.centres, c.radii,
                                                                           strict=True)]
        union = shapely.union_all(discs)
        # covering (up to the 64-gon chords of the discs drawn here) and excess <= delta
        assert union.buffer(1e-3 * max(c.radii)).contains(P)
        assert all(P.buffer(excess + 1e-9, quad_segs=64).contains(d) for d in discs)
    # a disc-shaped obstacle is one disc
    assert len(disc_cover(shapes[2], excess)) == 1
    with pytest.raises(InvalidParameterError, match="excess"):
        disc_cover(shapes[0], 0.0)


@pytest.mark.parametrize("seed", range(4))
def test_disc_cover_of_random_star_shaped_polygons(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(5, 12))
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    rad = rng.uniform(0.3, 1.5, n)
    P = shapely.Polygon(np.c_[rad * np.cos(ang), rad * np.sin(ang)] + rng.uniform(-5, 5, 2))
    assert P.is_valid
    excess = float(rng.uniform(0.05, 0.2))
    c = disc_cover(P, excess)
    discs = shapely.union_all([shapely.Point(x).buffer(r, quad_segs=64)
                               for x, r in zip(c.centres, c.radii, strict=True)])
    assert discs.buffer(1e-3 * max(c.radii)).contains(P)
    assert P.buffer(excess + 1e-9, quad_segs=64).contains(discs)
    assert np.all(shapely.contains_xy(P.buffer(1e-9), c.centres[:, 0], c.centres[:, 1]))


def test_disc_cover_cache_reuses_translated_shapes():
    cache = DiscCoverCache(0.1)
    P = shapely.box(0, 0, 2, 1)
    a = cache(P)
    b = cache(shapely.affinity.translate(P, 3.0, -1.0))
    assert len(cache) == 1  # one shape, two poses
    np.testing.assert_allclose(b.centres, a.centres + np.array([3.0, -1.0]), atol=1e-9)
    np.testing.assert_allclose(b.radii, a.radii)


ONE_OBSTACLE = [{"circle": {"center": [2.0, 0.1], "radius": 0.6}, "name": "disc"}]


def test_explicit_mpc_passes_one_obstacle():
    pytest.importorskip("casadi")
    sc = _scene(UNICYCLE, ONE_OBSTACLE, (0.0, 0.0), (4.0, 0.0), duration=8.0)
    ctrl = make_controller("explicit-mpc", sc)
    res = tunnelqp.simulate(sc, ctrl, keep_infos=True)
    _check_run(sc, res)
    assert all(str(info.status) == "ok" for info in res.step_infos[:5])
    assert res.step_infos[0].n_discs == 1


def test_explicit_mpc_omni_and_bicycle_models_step_within_limits():
    pytest.importorskip("casadi")
    from tunnelqp.baselines.explicit_mpc import ExplicitMPC

    obst = [shapely.Point(2.0, 0.1).buffer(0.85)]
    for robot in (tunnelqp.Omnidirectional(0.25), tunnelqp.Bicycle(0.25)):
        ctrl = ExplicitMPC(robot, N=10)
        x = robot.initial_state((0.0, 0.0), 0.0)
        for k in range(3):
            u, info = ctrl.step(x, obst, (4.0, 0.0), 0.2 * k)
            assert str(info.status) == "ok", info.reason
            assert np.all(u >= robot.u_min) and np.all(u <= robot.u_max)
            assert robot.state_in_bounds(info.x_pred[1])
            x = robot.f(x, u, 0.2)
        assert x[0] > 0.1  # it moves towards the goal


def test_explicit_mpc_failure_stands_still_and_says_so():
    pytest.importorskip("casadi")
    from tunnelqp.baselines.explicit_mpc import ExplicitMPC, ExplicitMPCStatus

    robot = tunnelqp.Unicycle(0.25)
    ctrl = ExplicitMPC(robot, max_iter=1)
    x = robot.initial_state((0.0, 0.0), 0.0)
    u, info = ctrl.step(x, [shapely.Point(2.0, 0.0).buffer(0.85)], (4.0, 0.0), 0.0)
    assert info.status is ExplicitMPCStatus.STANDSTILL
    assert "Maximum_Iterations_Exceeded" in info.reason
    np.testing.assert_array_equal(u, 0.0)


def test_explicit_mpc_rejects_bad_parameters():
    pytest.importorskip("casadi")
    from tunnelqp.baselines.explicit_mpc import ExplicitMPC

    with pytest.raises(InvalidParameterError, match="N=0"):
        ExplicitMPC(tunnelqp.Unicycle(0.25), N=0)
    with pytest.raises(InvalidParameterError, match="R="):
        ExplicitMPC(tunnelqp.Unicycle(0.25), R=[1.0])


# ------------------------------------------------------------------------------------------
# metrics: the shortest-path lower bound against hand-computed cases
# ------------------------------------------------------------------------------------------


def _around_disc(D: float, R: float) -> float:
    """Shortest path between two points at distance D on opposite sides of a disc of radius R:
    two tangents and the arc between the tangent points."""
    return 2.0 * math.sqrt(D * D - R * R) + R * (math.pi - 2.0 * math.acos(R / D))


def _around_square(a: float) -> float:
    """(-3, 0) -> (3, 0) around the square [-1, 1]^2 dilated by a disc of radius a: tangent to
    the arc about the corner (-1, 1), the arc, the top edge at y = 1 + a, and symmetric."""
    d = math.hypot(2.0, 1.0)
    tangent = math.sqrt(d * d - a * a)
    turn = math.atan2(1.0, 2.0) + math.asin(a / d)
    return 2.0 * tangent + 2.0 * a * turn + 2.0


def test_shortest_path_length_hand_computed():
    # no obstacle: the straight line
    sc = _scene(UNICYCLE, [], (0.0, 0.0), (3.0, 4.0))
    assert shortest_path_length(sc) == pytest.approx(5.0)
    # a disc of radius 1 between start and goal: dilated by 0.25 to the circumscribed
    # 64-gon of radius 1.25, so exact(1.25) <= L <= exact(1.25 / cos(pi/64))
    sc = _scene(UNICYCLE, [{"circle": {"center": [0, 0], "radius": 1.0}}], (-3, 0), (3, 0))
    L = shortest_path_length(sc)
    assert _around_disc(3.0, 1.25) - 1e-9 <= L <= _around_disc(3.0, 1.25 / math.cos(math.pi / 64))
    assert L == pytest.approx(_around_disc(3.0, 1.25), rel=2e-3)
    # the square [-1, 1]^2: its conservative dilation contains the exact sum and has every
    # vertex within a / cos(3 pi / 32) of the square
    sq = [{"polygon": [[-1, -1], [1, -1], [1, 1], [-1, 1]]}]
    sc = _scene(UNICYCLE, sq, (-3, 0), (3, 0))
    L = shortest_path_length(sc)
    assert _around_square(0.25) - 1e-9 <= L <= _around_square(0.25 * outer_radius_factor())
    assert _around_square(0.0) == pytest.approx(2 * math.sqrt(5) + 2)
    # a goal walled in: no path
    ring = [{"polygon": [[4, -2], [8, -2], [8, 2], [4, 2]]}]
    sc_in = scenario_from_dict({"name": "walled", "goal": [6.0, 0.0],
                                "robot": {**UNICYCLE, "state": [0.0, 0.0]}, "obstacles": ring})
    assert math.isinf(shortest_path_length(sc_in))


def test_episode_metrics_of_a_real_run():
    sc = _scene(OMNI, [{"polygon": [[-1, -1], [1, -1], [1, 1], [-1, 1]]}], (-3, 0), (3, 0))
    res = tunnelqp.simulate(sc, make_controller("planner", sc))
    m = episode_metrics(res, sc)
    assert m.reached and m.collisions == 0 and m.steps == len(res.infos)
    pos = res.positions
    assert m.path_length == pytest.approx(float(np.sum(np.linalg.norm(np.diff(pos, axis=0),
                                                                      axis=1))))
    assert m.shortest_path == pytest.approx(shortest_path_length(sc))
    # the lower bound holds (up to the goal tolerance), and the planner stays close to it
    assert m.path_length >= m.shortest_path - res.goal_tol
    assert m.path_ratio < 1.2
    assert m.min_clearance == res.min_clearance > 0
    du = np.diff(res.inputs, axis=0)
    assert m.smoothness == pytest.approx(float(np.sum(du * du)))
    assert 0 < m.step_median <= m.step_p99 <= m.step_max
    assert m.time_to_goal == res.time_to_goal
    # not reached: no ratio
    short = tunnelqp.simulate(sc, make_controller("planner", sc), duration=1.0)
    assert math.isnan(episode_metrics(short, sc, shortest=m.shortest_path).path_ratio)

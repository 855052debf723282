"""Simulator: independent collision check (poses and travelled segments), Assumption 2,
clipping, goal detection, JSON round trip and WKT re-check, with hand-written controllers."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from tunnelqp.errors import InvalidParameterError, InvalidScenarioError, RobotInCollisionError
from tunnelqp.obstacles import Circle, ConstantVelocity, Ellipse, Interval, Polygon, Sinusoidal
from tunnelqp.robots import Omnidirectional, Unicycle
from tunnelqp.scenarios import Scenario, load_scenario
from tunnelqp.simulation import Result, simulate


def make_scenario(obstacles, robot=None, x0=(0.0, 0.0, 0.0), goal=(10.0, 0.0), dt=0.2,
                  duration=10.0, name="test") -> Scenario:
    robot = robot or Unicycle(0.25)
    return Scenario(name=name, description="", obstacles=tuple(obstacles), robot=robot,
                    x0=np.asarray(x0, dtype=float), goal=np.asarray(goal, dtype=float), dt=dt,
                    duration=duration, bounds=np.array([[-10, -10], [20, 10]]))


class GoStraight:
    """Unicycle: turn towards the goal, then drive at full speed (ignores obstacles)."""

    def __init__(self, v: float = 1.5, status: str = "ok") -> None:
        self.v = v
        self.status = status
        self.resets = 0
        self.seen: list = []

    def reset(self) -> None:
        self.resets += 1

    def step(self, x, obstacles, goal, t):
        self.seen.append(obstacles)
        d = goal - x[:2]
        err = (math.atan2(d[1], d[0]) - x[2] + math.pi) % (2 * math.pi) - math.pi
        v = min(self.v, np.linalg.norm(d) / 0.2) if abs(err) < 0.05 else 0.0
        return np.array([v, err / 0.2]), {"status": self.status,
                                          "timings": {"total": 0.001 * (1 + t)}}


class Still:
    def reset(self) -> None:
        pass

    def step(self, x, obstacles, goal, t):
        return np.zeros(2), None


class RandomWalk:
    """Random admissible-ish inputs from a seeded generator (some outside the bounds)."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def reset(self) -> None:
        pass

    def step(self, x, obstacles, goal, t):
        return np.array([self.rng.uniform(-0.5, 2.0), self.rng.uniform(-2.0, 2.0)]), {}


def test_driving_into_a_wall_is_reported():
    wall = Polygon([[4, -2], [5, -2], [5, 2], [4, 2]], name="wall")
    scn = make_scenario([wall])
    res = simulate(scn, GoStraight(), record_obstacles=True)
    assert res.collisions, "driving through a wall must be reported"
    first = res.collisions[0]
    assert first["obstacle"] == "wall" and first["depth"] > 0
    # first contact: the robot disc reaches x = 4 - 0.25 during that step
    k = round(first["time"] / scn.dt)
    assert res.states[k, 0] < 3.75 + 1e-9 <= res.states[k + 1, 0] + 1e-9
    assert res.min_clearance < 0
    assert res.min_clearance == pytest.approx(-max(c["depth"] for c in res.collisions))
    # the deepest point: robot centre inside the 1 m wall -> depth 0.25 + 0.5
    assert max(c["depth"] for c in res.collisions) == pytest.approx(0.75, abs=0.02)
    # the recorded run re-checks to the same collisions (conservative polygons: a superset)
    rechecked = res.recheck()
    keys = {(round(c["time"], 6), c["kind"]) for c in res.collisions}
    assert keys <= {(round(c["time"], 6), c["kind"]) for c in rechecked}


def test_segment_check_catches_a_wall_jumped_in_one_step():
    # a thin wall between two consecutive positions 1.5 m apart (v = 7.5 m/s for one step)
    wall = Polygon([[2.0, -3], [2.05, -3], [2.05, 3], [2.0, 3]], name="thin")
    robot = Unicycle(0.25, v=(0.0, 7.5))
    scn = make_scenario([wall], robot=robot, x0=(1.0, 0.0, 0.0), goal=(2.5, 0.0),
                        duration=0.2)
    res = simulate(scn, GoStraight(v=7.5))
    for p in res.positions:  # both end points are collision-free
        assert wall.distance(p) > robot.radius
    assert [c["kind"] for c in res.collisions] == ["segment"]
    assert res.reached


def test_exact_clearance_of_true_shapes():
    # the controller sees circumscribed/buffered polygons; the check uses true geometry
    circ = Circle((0.0, 2.0), 1.0, name="c")
    ell = Ellipse((3.0, 0.0), (0.5, 1.5), 0.0, name="e")
    scn = make_scenario([circ, ell], x0=(0.0, 0.0, 0.0), goal=(0.0, -5.0), duration=0.4)
    res = simulate(scn, Still())
    np.testing.assert_allclose(res.clearances, min(1.0, 2.5) - 0.25, atol=1e-12)
    assert res.min_clearance == pytest.approx(0.75, abs=1e-12)
    assert not res.collisions


def test_controller_gets_dilated_current_obstacles():
    c = Circle((5, 3), 1.0, motion=ConstantVelocity((0, -1)), name="c")
    ctrl = GoStraight()
    simulate(make_scenario([c], goal=(-5, 0)), ctrl, duration=1.0)
    for k, polys in enumerate(ctrl.seen):
        assert len(polys) == 1 and isinstance(polys[0], shapely.Polygon)
        true_dilated = shapely.Point(5, 3 - k * 0.2).buffer(1.25 - 1e-9, quad_segs=64)
        assert polys[0].covers(true_dilated)
        assert polys[0].area < true_dilated.area * 1.02
    assert ctrl.resets == 1


def test_assumption_2_obstacle_holds_in_front_of_robot():
    scn = load_scenario("corridor")
    res = simulate(scn, Still(), duration=12.0, record_obstacles=True)
    assert not res.collisions and res.min_clearance >= 0
    j = res.obstacle_names.index("blocker")
    assert res.holds > 0
    # the blocker's clock stops while the walls' clocks advance with time
    assert res.clocks[-1, j] < res.times[-1] - 1.0
    for i in range(len(res.obstacle_names)):
        if i != j:
            np.testing.assert_allclose(res.clocks[:, i], res.times)
    # it stopped just short of the robot: touching distance below one step of travel
    blocker = scn.obstacles[j]
    gap = blocker.distance(res.positions[-1], res.clocks[-1, j]) - scn.robot.radius
    assert 0 <= gap < 12 / 6.5 * scn.dt
    assert res.recheck() == []


@pytest.mark.parametrize("seed", range(6))
def test_assumption_2_holds_under_random_motion(seed):
    """p_{k+1} free w.r.t. the obstacles of period k implies free w.r.t. those of k+1."""
    rng = np.random.default_rng(seed)
    obstacles = []
    for i in range(5):
        c = rng.uniform(-4, 4, 2)
        motion = [ConstantVelocity(tuple(rng.normal(size=2))),
                  Sinusoidal(tuple(rng.normal(size=2) * 2), float(rng.uniform(2, 6))),
                  Interval([(float(rng.uniform(1, 5)), tuple(rng.uniform(-4, 4, 2)))])][i % 3]
        obstacles.append(Circle(c, float(rng.uniform(0.3, 1.0)), motion, name=f"c{i}")
                         if i % 2 else
                         Ellipse(c, rng.uniform(0.3, 1.0, 2), float(rng.uniform(0, 3)),
                                 motion, name=f"e{i}"))
    start = np.array([0.0, 0.0, 0.0])
    while any(o.distance(start[:2]) < 0.6 for o in obstacles):
        start[:2] = rng.uniform(-6, 6, 2)
    scn = make_scenario(obstacles, x0=start, goal=(50, 50), duration=8.0)
    res = simulate(scn, RandomWalk(rng))
    steps = np.diff(res.clocks, axis=0)
    assert np.all((np.abs(steps) < 1e-12) | (np.abs(steps - scn.dt) < 1e-12))
    seg_times = {(c["time"], c["obstacle"]) for c in res.collisions if c["kind"] == "segment"}
    for c in res.collisions:
        if c["kind"] == "pose":
            # an obstacle never moves into the robot: a pose collision needs the robot to
            # have driven into that obstacle during the same step
            assert (round(c["time"] - scn.dt, 9), c["obstacle"]) in {
                (round(t, 9), n) for t, n in seg_times}
    assert res.holds > 0  # the random walk does provoke holds
    assert res.clipped > 0
    assert np.all(res.inputs >= scn.robot.u_min) and np.all(res.inputs <= scn.robot.u_max)


def test_free_obstacles_move_at_their_stated_speed():
    c = Circle((0, 5), 0.5, motion=ConstantVelocity((1.0, 0)), name="far")
    res = simulate(make_scenario([c], goal=(0, -5)), Still(), duration=3.0,
                   record_obstacles=True)
    np.testing.assert_allclose(res.clocks[:, 0], res.times)
    last = shapely.from_wkt(res.obstacles_wkt[-1][0])
    np.testing.assert_allclose(last.centroid.coords[0], (3.0, 5.0), atol=1e-9)


def test_goal_reached_time_and_status():
    scn = make_scenario([], goal=(3.0, 0.0))
    res = simulate(scn, GoStraight())
    assert res.status == "reached" and res.reached
    assert res.time_to_goal == pytest.approx(2.0)  # 1.5 m/s, 3 m
    assert np.linalg.norm(res.positions[-1] - scn.goal) < 0.05
    assert res.min_clearance == math.inf and res.clearances.size == len(res.inputs)
    at_goal = make_scenario([], x0=(3.0, 0.0, 0.0), goal=(3.0, 0.01))
    r0 = simulate(at_goal, GoStraight())
    assert r0.reached and r0.time_to_goal == 0.0 and len(r0.inputs) == 0


def test_timeout_fallbacks_and_timing_summary():
    scn = make_scenario([], goal=(100.0, 0.0), duration=2.0)
    res = simulate(scn, GoStraight(status="fallback"))
    assert res.status == "timeout" and not res.reached and res.time_to_goal is None
    assert len(res.inputs) == 10 and res.times[-1] == pytest.approx(2.0)
    assert res.fallbacks == 10
    summ = res.timing_summary()["total"]
    totals = 0.001 * (1 + np.arange(10) * 0.2)
    assert summ["median"] == pytest.approx(np.median(totals))
    assert summ["p99"] == pytest.approx(np.percentile(totals, 99))
    assert summ["max"] == pytest.approx(totals.max()) and summ["n"] == 10
    assert simulate(scn, Still()).fallbacks == 0  # infos without a status do not count


def test_controller_reporting_collision_aborts():
    class Raises(Still):
        def step(self, x, obstacles, goal, t):
            if t > 0.3:
                raise RobotInCollisionError("robot inside obstacle", 0.0)
            return np.zeros(2), None

    res = simulate(make_scenario([]), Raises())
    assert res.status == "aborted" and "inside obstacle" in res.message
    assert len(res.inputs) == 2

    class Nan(Still):
        def step(self, x, obstacles, goal, t):
            return np.array([np.nan, 0.0]), None

    res = simulate(make_scenario([]), Nan())
    assert res.status == "aborted" and "invalid input" in res.message


def test_json_round_trip_and_recheck(tmp_path):
    scn = load_scenario("crowd")
    res = simulate(scn, GoStraight(), duration=6.0, record_obstacles=True, keep_infos=True)
    assert res.step_infos is not None and len(res.step_infos) == len(res.inputs)
    path = tmp_path / "r.json"
    res.to_json(path)
    back = Result.from_json(path)
    for name in ("times", "states", "inputs", "clearances", "clocks", "goal"):
        np.testing.assert_array_equal(getattr(back, name), getattr(res, name))
    assert back.collisions == res.collisions and back.infos == res.infos
    assert back.obstacles_wkt == res.obstacles_wkt and back.step_infos is None
    assert back.min_clearance == res.min_clearance and back.status == res.status
    # the independent re-check from the file agrees (it is conservative: a superset)
    exact = {(round(c["time"], 6), c["obstacle"], c["kind"]) for c in res.collisions}
    again = {(round(c["time"], 6), c["obstacle"], c["kind"]) for c in back.recheck()}
    assert exact <= again
    # and the depths agree to within the polygonisation error of the circles
    for c in back.recheck():
        key = (round(c["time"], 6), c["obstacle"], c["kind"])
        if key in exact:
            ref = next(x for x in res.collisions
                       if (round(x["time"], 6), x["obstacle"], x["kind"]) == key)
            assert c["depth"] == pytest.approx(ref["depth"], abs=2e-3)
    empty = simulate(make_scenario([], goal=(1, 0)), GoStraight())
    empty.to_json(tmp_path / "e.json")
    assert Result.from_json(tmp_path / "e.json").min_clearance == math.inf
    with pytest.raises(ValueError, match="record_obstacles"):
        empty.recheck()


def test_other_robot_model_and_bad_arguments():
    robot = Omnidirectional(0.25, vmax=1.0)

    class Omni(Still):
        def step(self, x, obstacles, goal, t):
            return np.array([5.0, 0.0]), {"status": "ok"}  # clipped to vmax

    scn = make_scenario([], robot=robot, x0=(0.0, 0.0), goal=(2.0, 0.0))
    res = simulate(scn, Omni())
    assert res.reached and res.time_to_goal == pytest.approx(2.0) and res.clipped == 10
    with pytest.raises(ValueError, match="duration"):
        simulate(scn, Omni(), duration=-1)
    with pytest.raises(ValueError, match="goal_tol"):
        simulate(scn, Omni(), goal_tol=0)
    with pytest.raises(InvalidParameterError, match="step"):
        simulate(scn, object())


def test_progress_bar_runs(capsys):
    res = simulate(make_scenario([], goal=(1.0, 0.0)), GoStraight(), progress=True)
    assert res.reached


def test_robot_starting_in_collision_is_an_invalid_scenario():
    sc = make_scenario([Circle((0.5, 0.0), 0.5, name="blocker")])
    with pytest.raises(InvalidScenarioError, match="starts in collision with obstacle 'blocker'"):
        simulate(sc, Still())

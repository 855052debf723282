"""The car's certified manoeuvre search (tunnelqp.manoeuvre, mechanism 40)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import shapely

import tunnelqp
from tunnelqp.clock import budget_clock
from tunnelqp.escape import EscapeKind
from tunnelqp.manoeuvre import PLAN_ALONG, PLAN_ON_PATH, ManoeuvrePlan, plan_manoeuvre
from tunnelqp.robots import Bicycle
from tunnelqp.simulation import simulate
from tunnelqp.turn import ALIGNED, TURN_SPEED

DT = 0.2
KEEP = 0.03
SCENES = Path(__file__).parent / "scenes" / "liveness"


@pytest.fixture(autouse=True)
def _frozen():
    """The search reads the budget clock between chunks: frozen, only its node cap ends it
    (the outcome does not depend on the machine's load)."""
    with budget_clock("frozen"):
        yield


def _car() -> Bicycle:
    return Bicycle(radius=0.25, wheelbase=0.5, v=(-0.5, 1.5), steering_rate=(-1.0, 1.0),
                   max_steering=0.6)


def _corridor(width: float) -> np.ndarray:
    """A straight corridor along x, ``width`` of free space (the walls already dilated)."""
    return np.array([shapely.box(-6.0, width / 2, 6.0, 3.0),
                     shapely.box(-6.0, -3.0, 6.0, -width / 2)], dtype=object)


def _pocket() -> np.ndarray:
    """A dead-end slot 0.3 m wide and 0.8 m deep, open towards -x, its end wall at x = 0.2:
    a car in it facing the end must back out to face a point behind it."""
    return np.array([shapely.box(-0.8, 0.15, 0.2, 1.5), shapely.box(-0.8, -1.5, 0.2, -0.15),
                     shapely.box(0.2, -1.5, 1.0, 1.5)], dtype=object)


def _line(a: tuple[float, float], b: tuple[float, float]) -> np.ndarray:
    """A straight reference path from ``a`` to ``b``, samples 0.3 m apart."""
    n = max(2, int(np.hypot(b[0] - a[0], b[1] - a[1]) / 0.3) + 1)
    return np.linspace(a, b, n)


def _check_plan(robot: Bicycle, plan: ManoeuvrePlan, polys: np.ndarray, path: np.ndarray
                ) -> None:
    """Every primitive certified (GEOS, directly: the segment misses every obstacle and
    ends at least min(KEEP, clearance) from them), the model and its bounds respected, and
    the last state in the hand-back set of the straight ``path``: within ``PLAN_ON_PATH``
    of it, facing its way (within ALIGNED), the wheel within ALIGNED of centre."""
    lock = robot.max_steering
    for k, u in enumerate(plan.inputs):
        x, x1 = plan.states[k], plan.states[k + 1]
        assert np.array_equal(robot.f(x, u, DT), x1)
        assert abs(u[0]) <= TURN_SPEED + 1e-12
        assert -1.0 - 1e-12 <= u[1] <= 1.0 + 1e-12
        assert abs(x1[3]) <= lock + 1e-12
        p, p1 = x[:2], x1[:2]
        c = float(shapely.distance(polys, shapely.Point(p)).min())
        if np.any(p1 != p):
            seg = shapely.LineString([p, p1])
            assert not np.any(shapely.intersects(polys, seg))
            assert float(shapely.distance(polys, shapely.Point(p1)).min()) >= min(KEEP, c)
    end = plan.states[-1]
    way = path[-1] - path[0]
    e = math.remainder(math.atan2(way[1], way[0]) - end[2], 2 * math.pi)
    assert abs(e) < ALIGNED
    assert float(shapely.distance(shapely.LineString(path), shapely.Point(end[:2]))) \
        <= PLAN_ON_PATH + 1e-9
    assert PLAN_ALONG > 0.0
    assert abs(end[3]) <= ALIGNED
    assert float(shapely.distance(polys, shapely.Point(end[:2])).min()) >= KEEP


@pytest.mark.parametrize("width", [0.9, 1.2])
def test_a_u_turn_in_a_corridor_narrower_than_the_turning_circle(width):
    """The way behind a car in a corridor narrower than 2R (R = 0.73 m): a plan of several
    legs in both gears, certified primitive by primitive, ending facing the way."""
    robot, polys = _car(), _corridor(width)
    path = _line((0.0, 0.0), (-3.0, 0.0))
    plan = plan_manoeuvre(robot, np.zeros(4), DT, polys, path, KEEP, KEEP, TURN_SPEED,
                          ALIGNED)
    assert plan is not None
    _check_plan(robot, plan, polys, path)
    gears = np.sign(plan.inputs[:, 0])
    assert (gears < 0).any() and (gears > 0).any()  # a multi-point turn, not one arc


def test_a_car_in_a_dead_end_slot_backs_out_and_faces_behind():
    """Nose into a 30 cm slot (7.5 cm each side of the car's point), the way behind: the
    plan reverses out before it turns; certified and ends facing the way."""
    robot, polys = _car(), _pocket()
    path = _line((-0.1, 0.0), (-3.0, 0.0))
    x = np.array([-0.1, 0.0, 0.0, 0.0])
    plan = plan_manoeuvre(robot, x, DT, polys, path, KEEP, KEEP, TURN_SPEED, ALIGNED)
    assert plan is not None
    _check_plan(robot, plan, polys, path)
    assert plan.inputs[np.nonzero(plan.inputs[:, 0])[0][0], 0] < 0.0  # it backs out first


def test_the_search_is_deterministic():
    robot, polys = _car(), _corridor(1.0)
    path = _line((0.0, 0.0), (-3.0, 0.0))
    a = plan_manoeuvre(robot, np.zeros(4), DT, polys, path, KEEP, KEEP, TURN_SPEED, ALIGNED)
    b = plan_manoeuvre(robot, np.zeros(4), DT, polys, path, KEEP, KEEP, TURN_SPEED, ALIGNED)
    assert a is not None and b is not None
    assert np.array_equal(a.inputs, b.inputs) and np.array_equal(a.states, b.states)


def test_no_plan_when_boxed_in_and_within_the_node_cap():
    """Walls 5 cm ahead of and behind a car across a corridor: no certified plan (None, so
    the turn's legs run), and a cap of a few nodes ends the search with None too."""
    robot = _car()
    box = np.array([shapely.box(0.05, -3, 3, 3), shapely.box(-3, -3, -0.05, 3)], dtype=object)
    assert plan_manoeuvre(robot, np.zeros(4), DT, box, _line((0.0, 0.0), (0.0, 2.0)), KEEP,
                          KEEP, TURN_SPEED, ALIGNED) is None
    assert plan_manoeuvre(robot, np.zeros(4), DT, _corridor(0.9), _line((0, 0), (-3, 0)),
                          KEEP, KEEP, TURN_SPEED, ALIGNED, nodes=5) is None


def test_execution_certifies_each_input_again():
    """A plan's next input is refused where the car is not where the plan expects it, and
    where an obstacle appeared on its next segment (the caller replans)."""
    robot, polys = _car(), _corridor(1.0)
    path = _line((0.0, 0.0), (-3.0, 0.0))
    plan = plan_manoeuvre(robot, np.zeros(4), DT, polys, path, KEEP, KEEP, TURN_SPEED,
                          ALIGNED)
    assert plan is not None
    x = np.zeros(4)
    assert plan.next_input(robot, x + np.array([0.01, 0, 0, 0]), DT, polys, KEEP) is None
    k = int(np.nonzero(plan.inputs[:, 0])[0][0])  # the first move
    for _ in range(k):
        u = plan.next_input(robot, x, DT, polys, KEEP)
        assert u is not None
        x = robot.f(x, u, DT)
    p1 = plan.states[k + 1][:2]
    block = np.append(polys, shapely.Point(p1).buffer(0.02))
    assert plan.next_input(robot, x, DT, block, KEEP) is None
    assert plan.next_input(robot, x, DT, polys, KEEP) is not None


def test_a_planned_turn_reaches_where_the_legs_retraced_each_other():
    """bicycle_planned_turn (clutter/bicycle/1382, a c6000 miss): on f1aff56 the turn's legs
    took 101 of 175 steps and the car timed out 1.8 m from the goal; the searched manoeuvre
    turns it in three plans and it arrives (17.8 s), without collision (simulator and
    re-check), every applied moving turn step certified (segment clear of the obstacles, end
    at least min(keep, clearance) from them)."""
    sc = tunnelqp.load_scenario(SCENES / "bicycle_planned_turn.yaml")
    ctrl = tunnelqp.TunnelController(sc.robot, sc.controller_params().replace(
        budget_clock="frozen"))
    res = simulate(sc, ctrl, keep_infos=True, record_obstacles=True)
    assert res.reached, (res.status, res.positions[-1])
    assert not res.collisions and not res.recheck()
    p = sc.controller_params()
    keep = (1.0 - p.p0_fraction) * p.rho0
    polys = np.array([o.at(0.0).buffer(sc.robot.radius) for o in sc.obstacles], dtype=object)
    turned = 0
    for k, info in enumerate(res.step_infos):
        if "escape" in info.stages and info.stages["escape"].status is EscapeKind.MULTIPOINT_TURN:
            a, b = res.positions[k], res.positions[k + 1]
            if np.any(a != b):
                turned += 1
                d0 = float(shapely.distance(polys, shapely.Point(a)).min())
                d1 = float(shapely.distance(polys, shapely.Point(b)).min())
                assert d1 >= min(keep, d0) - 1e-6
                assert not np.any(shapely.intersects(polys, shapely.LineString([a, b])))
    assert turned > 0


def test_the_search_stops_at_its_budget_on_a_running_clock():
    """``budget`` (the controller's ``plan_budget``) bounds the search on a running budget
    clock: a U-turn that needs more than one chunk of expansions is given up (None: the
    turn's legs run) with a budget of a nanosecond, and found with a generous one; the frozen
    clock never stops it."""
    robot, polys = _car(), _corridor(0.9)
    path = _line((0.0, 0.0), (-3.0, 0.0))
    args = (robot, np.zeros(4), DT, polys, path, KEEP, KEEP, TURN_SPEED, ALIGNED)
    with budget_clock("cpu"):
        assert plan_manoeuvre(*args, budget=1e-9) is None
        assert plan_manoeuvre(*args, budget=10.0) is not None
    assert plan_manoeuvre(*args, budget=1e-9) is not None  # frozen (the fixture)


def test_the_plan_budget_is_a_controller_parameter_within_dt():
    """``plan_budget`` reaches the car's turn; with the stages' budgets it must stay below dt
    (the planned turn searches on top of the stages), and it must be positive."""
    from tunnelqp.errors import InvalidParameterError
    from tunnelqp.params import parse_overrides

    params = tunnelqp.ControllerParams().replace(**parse_overrides(["plan_budget=0.01"]))
    assert params.plan_budget == 0.01
    ctrl = tunnelqp.TunnelController(_car(), params)
    assert ctrl.turn.plan_budget == 0.01
    with pytest.raises(InvalidParameterError, match=r"planned turn add up to 0\.205"):
        tunnelqp.ControllerParams(plan_budget=0.16)
    for bad in (0.0, -0.01):
        with pytest.raises(InvalidParameterError, match="plan_budget"):
            tunnelqp.ControllerParams(plan_budget=bad)

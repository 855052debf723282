"""Tests of the pure DS baseline (tunnelqp.baselines.ds) in closed loop."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import shapely

from tunnelqp.baselines import DSController
from tunnelqp.baselines.ds import DSStatus
from tunnelqp.controller import ControllerParams, StageStatus, StepStatus
from tunnelqp.errors import InvalidRobotError
from tunnelqp.robots import Omnidirectional, Unicycle
from tunnelqp.scenarios import load_scenario
from tunnelqp.simulation import simulate


def _check_steps_outside_star_world(result, dt):
    n_checked = 0
    for x, info in zip(result.states, result.step_infos, strict=False):
        if info is None or info.world is None or info.status != "ok":
            continue
        p = np.asarray(x, dtype=float)[:2]
        seg = shapely.LineString([p, p + dt * info.u])
        if info.world.obstacles:
            assert not shapely.intersects(shapely.union_all(info.world.polygons), seg)
        n_checked += 1
    return n_checked


def test_ds_reaches_the_goal_inside_the_u_without_collision():
    sc = load_scenario("omni_static")
    ctrl = DSController(sc.robot, ControllerParams(dt=sc.dt))
    res = simulate(sc, ctrl, keep_infos=True)
    assert res.reached and not res.collisions
    assert res.min_clearance > 0
    assert _check_steps_outside_star_world(res, sc.dt) > 20
    speeds = np.linalg.norm(np.asarray(res.inputs), axis=1)
    assert np.all(speeds <= sc.robot.vmax * (1 + 1e-12))


def test_ds_in_the_dynamic_corridor_never_collides():
    sc = load_scenario("corridor")
    robot = Omnidirectional(radius=sc.robot.radius, vmax=1.5)
    sc = dataclasses.replace(sc, robot=robot, x0=np.asarray(sc.x0, dtype=float)[:2].copy())
    ctrl = DSController(robot, ControllerParams(dt=sc.dt))
    res = simulate(sc, ctrl, keep_infos=True)
    assert not res.collisions
    assert res.reached
    assert _check_steps_outside_star_world(res, sc.dt) > 10


def test_ds_stands_still_at_the_goal_and_resets():
    robot = Omnidirectional(radius=0.2, vmax=1.0)
    box = shapely.box(2.0, -1.0, 3.0, 1.0)
    ctrl = DSController(robot)
    u, info = ctrl.step(np.array([0.0, 0.0]), [box], np.array([0.0, 0.0]))
    assert info.status is StepStatus.FALLBACK and info.fallback
    assert info.stages["ds"].status is DSStatus.AT_GOAL and np.array_equal(u, np.zeros(2))
    assert not info.stages["ds"].degraded and info.statuses["ds"] == "at_goal"
    u, info = ctrl.step(np.array([0.0, 0.0]), [box], np.array([5.0, 0.0]))
    assert info.status is StepStatus.OK and np.linalg.norm(u) == pytest.approx(1.0)
    assert info.stages["ds"].status is DSStatus.OK
    assert info.stages["workspace"].status == info.world.status
    assert {"workspace", "field", "total"} <= set(info.timings)
    ctrl.reset()


def test_ds_rejects_non_omnidirectional_robots():
    with pytest.raises(InvalidRobotError, match="omnidirectional"):
        DSController(Unicycle(radius=0.2))


def test_old_module_path_still_imports():
    """tunnelqp.dscontroller (the former home) and the package root give the same classes."""
    import tunnelqp
    from tunnelqp.baselines import DSStepInfo
    from tunnelqp.dscontroller import DSController as OldDS
    from tunnelqp.dscontroller import DSStepInfo as OldInfo

    assert OldDS is DSController is tunnelqp.DSController and OldInfo is DSStepInfo


def test_ds_structured_statuses_for_a_robot_in_collision_and_a_blocked_step():
    """Standing still inside an obstacle, and with no clear step: fallback with stage reasons."""
    robot = Omnidirectional(radius=0.2, vmax=1.0)
    ctrl = DSController(robot)
    u, info = ctrl.step(np.array([0.0, 0.0]), [shapely.box(-1.0, -1.0, 1.0, 1.0)],
                        np.array([5.0, 0.0]))
    assert np.array_equal(u, np.zeros(2)) and info.status is StepStatus.FALLBACK
    ws = info.stages["workspace"]
    assert isinstance(ws, StageStatus) and ws.status == "robot_in_collision" and ws.degraded
    assert ws.reason and info.statuses["workspace"] == str(ws)
    # a fast robot (a 4 m step) with no halvings allowed cannot step past the box: blocked
    # (the frozen budget clock: a loaded machine must not turn the complete world into a
    # budget fallback, which is not what this asserts)
    fast = Omnidirectional(radius=0.2, vmax=20.0)
    frozen = ControllerParams(budget_clock="frozen")
    u, info = DSController(fast, frozen, max_halvings=0).step(
        np.array([0.0, 0.0]), [shapely.box(1.0, -0.5, 1.5, 0.5)], np.array([5.0, 0.0]))
    assert info.status is StepStatus.FALLBACK and np.array_equal(u, np.zeros(2))
    ds = info.stages["ds"]
    assert ds.status is DSStatus.FALLBACK and ds.degraded and "0 halvings" in ds.reason
    assert info.stages["workspace"].status == "complete" and not info.stages["workspace"].degraded

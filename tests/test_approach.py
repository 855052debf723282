"""The approach rule (tunnelqp.world.approach, docs/design/liveness.md mechanism 34): a
clearance that is small only near the passage that closes at the larger ones."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
import shapely

import tunnelqp
from tunnelqp.errors import GoalUnreachableWarning, InvalidParameterError
from tunnelqp.simulation import simulate
from tunnelqp.world import WorldCache, modify_workspace
from tunnelqp.world.route import separated

SCENES = Path(__file__).parent / "scenes" / "liveness"
RHO0 = 0.3


def _building() -> np.ndarray:
    """Two rooms of 5 x 6 m (already dilated by the robot radius), joined by a door in the
    wall x = 5 whose free width, 0.2 m, is closed in F^rho at rho0 = 0.3 and rho0 / 2 and
    open at rho0 / 4."""
    box = shapely.box
    return np.array([
        box(-0.5, -3.5, 10.5, -3.0), box(-0.5, 3.0, 10.5, 3.5),   # bottom, top
        box(-0.5, -3.5, 0.0, 3.5), box(10.0, -3.5, 10.5, 3.5),    # left, right
        box(4.9, -3.5, 5.1, -0.1), box(4.9, 0.1, 5.1, 3.5),       # the wall and its door
    ], dtype=object)


def _certified(world, dilated_at) -> None:
    """The world's star obstacles contain the rho-dilated obstacles, r0 and rg are free and
    joined in F^rho (Algorithm 1 would stop at this rho for them)."""
    star = shapely.union_all(np.array([s.polygon for s in world.obstacles], dtype=object))
    for g in world.dilated:
        assert shapely.difference(g, star).area < 1e-9
    for q in (world.r0, world.rg):
        assert not shapely.intersects(star, shapely.Point(q))
        assert float(shapely.distance(np.asarray(world.dilated, dtype=object),
                                      shapely.Point(q)).min()) > 0.0
    assert not separated(np.asarray(world.dilated, dtype=object), world.r0, world.rg)
    assert dilated_at(world.rho)


def test_far_from_the_door_the_clearance_stays_rho0_and_is_certified() -> None:
    obs = _building()
    goal = np.array([8.0, 0.5])

    def kw(reach):
        return dict(rho0=RHO0, budget=1.0, approach_reach=reach)

    # Algorithm 1 (the rule off): the door closes F^rho0, so rho is quartered in the whole room
    old = modify_workspace(obs, [1.5, -1.0], goal, **kw(None))
    assert old.rho == pytest.approx(RHO0 / 4)
    assert "approach" not in old.reason

    cache = WorldCache()
    new = modify_workspace(obs, [1.5, -1.0], goal, cache=cache, **kw(1.0))
    assert new.rho == RHO0 and new.waypoint and "approach" in new.reason
    w = cache.approach.goals[RHO0]  # the approach goal: on the robot's side of the door ...
    assert w[0] < 4.9 and np.hypot(*(w - np.array([4.9, 0.0]))) < 1.0  # ... at its mouth
    assert new.rg[0] < 4.9  # the world's goal (the fallback's route waypoint to w) too
    _certified(new, lambda rho: rho == RHO0)

    # at the mouth (within D of both approach goals) Algorithm 1's clearance and the goal
    near = modify_workspace(obs, [4.3, 0.0], goal, previous=new, cache=cache, **kw(1.0))
    assert near.rho == pytest.approx(RHO0 / 4) and "approach" not in near.reason
    # ... and back off a little: the approach goal was reached, it is not planned to again
    back = modify_workspace(obs, [3.0, 0.0], goal, previous=near, cache=cache, **kw(1.0))
    assert back.rho == pytest.approx(RHO0 / 4) and "approach" not in back.reason

    # beyond the door the goal is joined at rho0: no rule
    past = modify_workspace(obs, [6.0, 0.0], goal, previous=back, cache=cache, **kw(1.0))
    assert past.rho == RHO0 and "approach" not in past.reason


def test_one_halving_keeps_algorithm_1() -> None:
    """A door closed at rho0 only (free width 0.4 m): Algorithm 1's rho0 / 2 leaves a tunnel
    every robot drives in; the rule does not apply (DEPTH)."""
    obs = _building()
    obs[4], obs[5] = shapely.box(4.9, -3.5, 5.1, -0.2), shapely.box(4.9, 0.2, 5.1, 3.5)
    w = modify_workspace(obs, [1.5, -1.0], [8.0, 0.5], rho0=RHO0, budget=1.0,
                         approach_reach=1.0)
    assert w.rho == pytest.approx(RHO0 / 2) and "approach" not in w.reason


def test_the_rule_does_not_apply_where_algorithm_1_keeps_rho0() -> None:
    obs = _building()
    a = modify_workspace(obs, [1.5, -1.0], [3.0, 1.0], rho0=RHO0, budget=1.0)
    b = modify_workspace(obs, [1.5, -1.0], [3.0, 1.0], rho0=RHO0, budget=1.0,
                         approach_reach=1.0)
    assert a.rho == b.rho == RHO0 and "approach" not in b.reason
    assert np.array_equal(a.rg, b.rg) and a.waypoint == b.waypoint


@pytest.mark.parametrize("bad", [-1.0, float("inf"), "1"])
def test_bad_reach_raises(bad) -> None:
    with pytest.raises(InvalidParameterError):
        modify_workspace(_building(), [1.5, -1.0], [8.0, 0.5], approach_reach=bad)


def _run(name: str, **overrides):
    sc = tunnelqp.load_scenario(SCENES / f"{name}.yaml")
    ctrl = tunnelqp.TunnelController(sc.robot, sc.controller_params().replace(
        budget_clock="frozen", **overrides))
    with warnings.catch_warnings():  # a moving obstacle over the goal at the start
        warnings.simplefilter("ignore", GoalUnreachableWarning)
        res = simulate(sc, ctrl, goal_tol=0.05, record_obstacles=True, keep_infos=True)
    assert not res.collisions, res.collisions
    assert not res.recheck()
    return res


def test_car_through_rooms_keeps_rho0_until_the_doorway() -> None:
    """rooms/bicycle/603: Algorithm 1 kept rho0/8 for the doorway at every step and the car
    timed out before it; with the rule it reaches, most of the way at rho0."""
    res = _run("bicycle_rooms_approach")
    assert res.reached, (res.status, res.positions[-1])
    rhos = np.array([i.rho for i in res.step_infos])
    assert np.mean(rhos == RHO0) > 0.4
    off = _run("bicycle_rooms_approach", approach_reach=None)
    assert not off.reached

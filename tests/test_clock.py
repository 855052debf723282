"""The budget clock (tunnelqp.clock): which time the stage budgets read."""

from __future__ import annotations

import time

import numpy as np
import pytest

from tunnelqp import ControllerParams, TunnelController
from tunnelqp.clock import CLOCKS, budget_clock, now
from tunnelqp.errors import (
    BudgetWarning,
    GoalUnreachableWarning,
    InvalidParameterError,
    TunnelQPError,
)
from tunnelqp.params import parse_overrides
from tunnelqp.scenarios import load_scenario
from tunnelqp.simulation import simulate

#: budgets no stage can meet on any machine: with the wall or CPU clock every step overruns
TINY = {"workspace_budget": 1e-7, "path_budget": 1e-7, "mpc_budget": 1e-7}


def test_cpu_clock_does_not_count_waiting():
    with budget_clock("cpu"):
        c0, w0 = now(), time.perf_counter()
        time.sleep(0.05)
        cpu, wall = now() - c0, time.perf_counter() - w0
    assert wall >= 0.05 and cpu < 0.02


def test_frozen_clock_never_advances_and_blocks_nest():
    with budget_clock("frozen"):
        assert now() == now() == 0.0
        with budget_clock("wall"):
            a = now()
            time.sleep(0.001)
            assert now() > a
        assert now() == 0.0
    a = now()
    time.sleep(0.001)
    assert now() > a  # the wall clock again after the block


def test_unknown_clock_is_rejected_naming_it():
    with pytest.raises(InvalidParameterError, match="budget_clock='sundial'"):
        with budget_clock("sundial"):
            pass
    with pytest.raises(TunnelQPError, match="budget_clock"):
        ControllerParams(budget_clock="sundial")
    assert set(CLOCKS) == {"wall", "cpu", "frozen"}


def test_budget_clock_reaches_yaml_and_set(tmp_path):
    assert parse_overrides(["budget_clock=cpu"]) == {"budget_clock": "cpu"}
    sc = load_scenario("static")
    f = tmp_path / "s.yaml"
    sc.with_overrides(budget_clock="cpu").to_yaml(f)
    assert "budget_clock: cpu" in f.read_text()
    assert load_scenario(f).controller_params().budget_clock == "cpu"
    f.write_text(f.read_text().replace("budget_clock: cpu", "budget_clock: sundial"))
    with pytest.raises(TunnelQPError, match="budget_clock"):
        load_scenario(f).controller_params()


def _run(params, duration=2.0):
    sc = load_scenario("static")
    res = simulate(sc, TunnelController(sc.robot, sc.controller_params().replace(**params)),
                   duration=duration, keep_infos=True)
    return res, sum(bool(i.over_budget) for i in res.step_infos)


def test_a_frozen_clock_turns_impossible_budgets_into_complete_stages():
    # the same budgets overrun at every step under the wall clock (the warm-up says so) ...
    with pytest.warns(BudgetWarning):
        res, over = _run(TINY)
    assert over == len(res.step_infos)
    # ... and never under the frozen one, which gives the trajectory of budgets that always
    # suffice, as a repeatable run
    frozen, over = _run({**TINY, "budget_clock": "frozen"})
    assert over == 0 and not frozen.collisions
    again, _ = _run({"budget_clock": "frozen"})
    np.testing.assert_array_equal(np.asarray(frozen.states), np.asarray(again.states))


def test_a_controllers_clock_is_its_own_and_restored_after_the_step():
    sc = load_scenario("static")
    ctrl = TunnelController(sc.robot, sc.controller_params().replace(budget_clock="frozen"))
    obstacles = [o.dilate(sc.robot.radius).at(0.0) for o in sc.obstacles]
    _, info = ctrl.step(sc.x0, obstacles, sc.goal, 0.0)
    assert info.timings["total"] == 0.0  # measured by the frozen clock
    a = now()
    time.sleep(0.001)
    assert now() > a  # the process's clock outside the step is the wall clock again


@pytest.mark.parametrize("clock", ["wall", "frozen"])
def test_a_warning_points_at_the_callers_line_under_either_clock(clock):
    sc = load_scenario("static")
    ctrl = TunnelController(sc.robot, sc.controller_params().replace(budget_clock=clock))
    obstacles = [o.dilate(sc.robot.radius).at(0.0) for o in sc.obstacles]
    inside = np.array(obstacles[0].representative_point().coords[0])
    with pytest.warns(GoalUnreachableWarning) as record:
        ctrl.step(sc.x0, obstacles, inside, 0.0)
    assert record[0].filename == __file__

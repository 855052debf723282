"""Closed loop: TunnelController in the simulator on the paper's scenes and every built-in."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

from tunnelqp.controller import ControllerParams, GoalStatus, TunnelController
from tunnelqp.errors import InvalidParameterError, InvalidRobotError
from tunnelqp.scenarios import list_scenarios, load_scenario
from tunnelqp.simulation import Result, simulate

#: Stage budgets for the closed-loop tests: the measured steps take 1-5 ms, so the default budgets
#: (20/5/20 ms) hold with a wide margin, but a CI machine under load must not turn a budget
#: overrun (a correct, certified degradation) into a different trajectory and a flaky test.
#: the budget clock that never advances (tunnelqp.clock): a loaded test machine turns no step
#: into a budget fallback, which is a different decision from what these tests are about
GENEROUS = {"budget_clock": "frozen"}


def run(name: str, **kw):
    sc = load_scenario(name)
    ctrl = TunnelController(sc.robot, sc.controller_params().replace(**GENEROUS))
    return sc, simulate(sc, ctrl, **kw)


def test_defaults_are_table_1():
    p = ControllerParams()
    assert (p.rho0, p.gamma, p.N, p.cs, p.ce, p.R) == (0.3, 0.5, 5, 500.0, 100.0, (250.0, 2.5))
    assert p.dt == 0.2 and p.degree == 10


@pytest.mark.parametrize(
    "change",
    [{"gamma": 1.0}, {"rho0": -0.1}, {"N": 0}, {"tunnel": "circle"}, {"mpc_budget": 0.5},
     {"R": (1.0, float("nan"))}, {"facets": 2}],
)
def test_bad_parameters_are_named(change):
    key = next(iter(change))
    with pytest.raises(InvalidParameterError, match=key):
        ControllerParams().replace(**change)


def test_unknown_parameter_is_named():
    with pytest.raises(InvalidParameterError, match="bogus"):
        ControllerParams().replace(bogus=1)


def test_bad_state_and_goal():
    sc = load_scenario("corridor")
    ctrl = TunnelController(sc.robot, sc.controller_params())
    with pytest.raises(InvalidRobotError, match="shape"):
        ctrl.step(np.zeros(2), [], sc.goal, 0.0)
    with pytest.raises(InvalidParameterError, match="goal"):
        ctrl.step(sc.x0, [], [np.nan, 0.0], 0.0)


def test_r_length_must_match_robot_inputs():
    sc = load_scenario("corridor")
    with pytest.raises(InvalidParameterError, match="R"):
        TunnelController(sc.robot, ControllerParams(R=(1.0, 2.0, 3.0)))


@pytest.mark.slow
def test_corridor_reproduces_the_paper(tmp_path):
    _, res = run("corridor", record_obstacles=True)
    assert not res.collisions, res.collisions
    assert res.reached and res.time_to_goal <= 12.5, res.time_to_goal
    t = np.asarray(res.times)
    xy = np.asarray(res.states)[:, :2]
    u = np.asarray(res.inputs)
    # first it enters the lower corridor (between the walls at y in [2, 3] and [5, 6])
    lower = (xy[:, 0] < 7.9) & (xy[:, 1] > 3.0) & (xy[:, 1] < 5.0)
    assert lower[t[: len(xy)] < 3.0].any(), "robot never entered the lower corridor"
    # it stops (turns in place) while the circle blocks the corridor
    v = u[:, 0]
    early = (t[: len(v)] > 1.0) & (t[: len(v)] < 5.0)
    assert v[early].min() < 0.1
    # then it goes through the upper corridor (between y = 6 and y = 8)
    upper = (xy[:, 0] > 2.5) & (xy[:, 0] < 7.5) & (xy[:, 1] > 6.0) & (xy[:, 1] < 8.0)
    assert upper.any(), "robot never used the upper corridor"
    assert res.min_clearance > 0
    # the JSON result reloads and re-checks without tunnelqp's scenario objects
    path = tmp_path / "corridor.json"
    res.to_json(path)
    again = Result.from_json(path)
    assert again.reached and len(again.states) == len(res.states)
    assert again.recheck() == []


@pytest.mark.slow
def test_static_reaches_goal_inside_the_u():
    _, res = run("static")
    assert not res.collisions
    assert res.reached
    p = np.asarray(res.states)[-1, :2]
    assert 1.0 < p[0] < 3.0 and 1.0 < p[1] < 3.0  # inside the U


OTHERS = [n for n, _ in list_scenarios() if n not in ("corridor", "static")]


@pytest.mark.slow
@pytest.mark.parametrize("name", OTHERS)
def test_every_builtin_scenario(name):
    sc, res = run(name)
    assert not res.collisions, res.collisions
    assert res.reached, f"{name}: not reached within {sc.duration} s"
    for info in res.infos:
        assert set(info["timings"]) >= {"workspace", "path", "mpc", "total"}


def test_reset_makes_runs_repeatable():
    # generous stage budgets: a budget overrun on a loaded machine is (correctly) a
    # different decision, which is not what this test is about
    sc = load_scenario("static")
    ctrl = TunnelController(sc.robot, sc.controller_params().replace(**GENEROUS))
    a = simulate(sc, ctrl, duration=3.0)
    ctrl.reset()
    b = simulate(sc, ctrl, duration=3.0)
    np.testing.assert_allclose(np.asarray(a.states), np.asarray(b.states), atol=1e-9)


def _corridor_controller():
    sc = load_scenario("corridor")
    ctrl = TunnelController(sc.robot, sc.controller_params())
    obstacles = [o.dilate(sc.robot.radius).at(0.0) for o in sc.obstacles]
    return sc, ctrl, obstacles


def test_a_failing_stage_degrades_to_stand_still(monkeypatch):
    import tunnelqp.controller as controller_module

    sc, ctrl, obstacles = _corridor_controller()

    def broken(*args, **kwargs):
        raise ZeroDivisionError("injected")

    monkeypatch.setattr(controller_module, "reference_path", broken)
    from tunnelqp.errors import StageFailureWarning

    with pytest.warns(StageFailureWarning, match="path stage failed"):
        u, info = ctrl.step(sc.x0, obstacles, sc.goal, 0.0)
    np.testing.assert_array_equal(sc.robot.f(sc.x0, u, sc.dt)[:2], sc.x0[:2])
    assert info.status == "fallback" and "ZeroDivisionError" in info.statuses["path"]
    assert info.stages["path"].status == "error" and info.stages["path"].degraded
    assert "ZeroDivisionError: injected" in info.stages["path"].reason
    assert info.world is not None and info.mpc is None


def test_path_through_a_dilated_obstacle_is_caught(monkeypatch):
    """If the star world ever failed to cover an obstacle, the independent check stops."""
    import tunnelqp.controller as controller_module

    sc, ctrl, obstacles = _corridor_controller()
    real = controller_module.modify_workspace

    def forgetful(*args, **kwargs):  # a (hypothetically) broken workspace stage
        import dataclasses

        return dataclasses.replace(real(*args, **kwargs), obstacles=())

    monkeypatch.setattr(controller_module, "modify_workspace", forgetful)
    # robot right in front of the middle wall, goal behind it
    x = sc.robot.initial_state((9.0, 5.5), np.pi)
    u, info = ctrl.step(x, obstacles, (0.5, 5.5), 0.0)
    assert info.status == "fallback" and "dilated obstacle" in info.statuses["path"]
    assert info.stages["path"].status == "fallback" and info.stages["path"].degraded
    np.testing.assert_array_equal(sc.robot.f(x, u, sc.dt)[:2], x[:2])


def test_multipolygon_obstacles_are_handled():
    import shapely

    sc, ctrl, _ = _corridor_controller()
    two = shapely.MultiPolygon([shapely.box(4, 0, 5, 1), shapely.box(6, 0, 7, 1)])
    x = sc.robot.initial_state((2.0, 0.5), 0.0)
    for goal in [(9.0, 0.5), (4.5, 0.5)]:  # goal free, goal inside one part
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            u, info = ctrl.step(x, [two], goal, 0.0)
        inside = goal == (4.5, 0.5)
        assert (info.goal_status is GoalStatus.INSIDE_OBSTACLE) == inside
        assert len(caught) == inside and (not inside or "inside obstacles[0]" in
                                          str(caught[0].message))
        p1 = sc.robot.f(x, u, sc.dt)[:2]
        if info.status == "ok":
            assert not shapely.intersects(shapely.LineString([x[:2], p1]), two)
        else:
            np.testing.assert_array_equal(p1, x[:2])
        ctrl.reset()


def test_reset_restores_a_callers_generator():
    sc = load_scenario("crowd")
    rng = np.random.default_rng(7)
    ctrl = TunnelController(sc.robot, sc.controller_params().replace(**GENEROUS), rng=rng)
    a = simulate(sc, ctrl, duration=2.0)
    ctrl.reset()
    b = simulate(sc, ctrl, duration=2.0)
    np.testing.assert_array_equal(np.asarray(a.states), np.asarray(b.states))


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "x0"),
    [
        # starts (moved by < 10 cm from the scene's) where the robot used to stop for good:
        # corner cuts beside the U shrank rho to rho_min, or left r0 out of the tunnel
        ("static_rho", [3.08701448, -0.38682929, 1.75941553]),
        ("static_rho", [3.04, -0.41, 1.9]),
        ("corridor", [9.03768935, 3.97778428, 2.82095906]),
    ],
)
def test_perturbed_starts_reach_the_goal_with_a_feasible_start_every_step(name, x0):
    sc = dataclasses.replace(load_scenario(name), x0=np.array(x0))
    prm = sc.controller_params().replace(**GENEROUS)
    res = simulate(sc, TunnelController(sc.robot, prm), keep_infos=True)
    assert not res.collisions
    assert res.reached, f"{name} from {x0}: {res.status}"
    for info, x in zip(res.step_infos, res.states, strict=False):
        # the tunnel radius is capped at p0_fraction * rho and holds the trivial solution
        assert info.mpc is not None and info.mpc.fallback_reason != "infeasible_start"
        assert np.hypot(*(info.r0 - x[:2])) <= prm.p0_fraction * info.rho * (1 + 1e-9)
        assert info.path.e_max >= np.hypot(*(info.r0 - x[:2])) - 1e-12


def test_every_parameter_reaches_its_stage():
    """Each ControllerParams field with a stage keyword is passed to that stage: the MPC gets
    its settings, and a changed value arrives (here the certificate and proximal weight)."""
    from tunnelqp.params import SPECS

    p = ControllerParams(certificate_points=9, s_grid_density=7, prox=0.3, path_ds=0.2)
    mpc_kw = p.stage_kwargs("mpc")
    assert mpc_kw["certificate_points"] == 9 and mpc_kw["prox"] == 0.3
    assert p.stage_kwargs("path")["ds"] == 0.2
    staged = {name for name, spec in SPECS.items() if spec.stages}
    assert staged == set(ControllerParams.field_names())  # no field without a stage
    sc = load_scenario("static")
    ctrl = TunnelController(sc.robot, p, warmup=False)
    assert (ctrl.mpc.certificate_points, ctrl.mpc.s_grid_density, ctrl.mpc.prox) == (9, 7, 0.3)
    # the scenario's controller block and --set reach the same fields
    from tunnelqp.cli import parse_overrides

    over = parse_overrides(["prox=0.2", "certificate_points=5", "daqp_settings={iter_limit: 50}"])
    q = sc.with_overrides(**over).controller_params()
    assert (q.prox, q.certificate_points, q.daqp_settings) == (0.2, 5, {"iter_limit": 50})
    ctrl = TunnelController(sc.robot, q, warmup=False)
    assert ctrl.mpc.backend.settings["iter_limit"] == 50


@pytest.mark.parametrize("change", [{"certificate_points": 1}, {"prox": -1.0},
                                    {"path_ds": 1.5}, {"osqp_settings": 3},
                                    {"buffer_angle": 0.0}])
def test_new_parameters_are_validated(change):
    key = next(iter(change))
    with pytest.raises(InvalidParameterError, match=key):
        ControllerParams().replace(**change)

"""The input contract (issue 14): bad input raises a TunnelQPError subclass naming the item.

Every case asserts the error type and that the message names the offending item; the CLI cases
assert one line on stderr, exit status 2 and no traceback.
"""

from __future__ import annotations

import dataclasses
import io
import math
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np
import pytest
import shapely

from tunnelqp.cli import COMMANDS, main, parse_overrides, register_command
from tunnelqp.compilecache import CompileNotice
from tunnelqp.errors import (
    InvalidObstacleError,
    InvalidParameterError,
    InvalidRobotError,
    InvalidScenarioError,
    InvalidTimeError,
    TunnelQPError,
)
from tunnelqp.obstacles import Circle
from tunnelqp.obstacles import Polygon as PolygonObstacle
from tunnelqp.robots import Bicycle, Omnidirectional, Unicycle
from tunnelqp.scenarios import Scenario, load_scenario
from tunnelqp.simulation import simulate
from tunnelqp.validation import ObstacleChecker, check_obstacles, check_point, check_time
from tunnelqp.yamlio import load_yaml

REPO = Path(__file__).resolve().parents[1]

SQUARE = shapely.box(1.0, -0.5, 2.0, 0.5)
OK3 = [shapely.box(5.0, 5.0, 6.0, 6.0), shapely.box(-6.0, 5.0, -5.0, 6.0),
       shapely.box(5.0, -6.0, 6.0, -5.0)]
BOWTIE = shapely.Polygon([(0, 0), (1, 1), (1, 0), (0, 1)])
with np.errstate(invalid="ignore"):
    NAN_POLY = shapely.Polygon([(0, 0), (1, 0), (float("nan"), 1)])
FLAT = shapely.Polygon([(0, 0), (1, 0), (2, 0)])

#: (fourth item of the obstacle list, words the message must contain)
BAD_ITEMS = [
    (shapely.LineString([(0, 0), (1, 1)]), "LineString"),
    (BOWTIE, "not a valid polygon"),
    (NAN_POLY, "non-finite"),
    (None, "None"),
    (shapely.Polygon(), "empty"),
    (FLAT, "valid"),
    ("square", "str"),
]


# --------------------------------------------------------------------------- validation module
@pytest.mark.parametrize("item, words", BAD_ITEMS)
def test_check_obstacles_names_the_bad_item(item, words):
    with pytest.raises(InvalidObstacleError) as exc:
        check_obstacles([*OK3, item])
    assert "obstacles[3]" in str(exc.value) and words in str(exc.value)


@pytest.mark.parametrize("container, words", [
    (SQUARE, "single Polygon"), (None, "None"), ("box", "str"), ({"a": SQUARE}, "dict")])
def test_check_obstacles_rejects_a_non_list(container, words):
    with pytest.raises(InvalidObstacleError) as exc:
        check_obstacles(container)
    assert str(exc.value).startswith("obstacles") and words in str(exc.value)


def test_check_obstacles_evaluates_models_and_accepts_multipolygons():
    moving = Circle((0.0, 0.0), 0.5, motion={"velocity": [1.0, 0.0]})
    multi = shapely.MultiPolygon([shapely.box(0, 0, 1, 1), shapely.box(2, 0, 3, 1)])
    out = check_obstacles([SQUARE, moving, multi], t=2.0)
    assert out.dtype == object and len(out) == 3
    assert out[1].centroid.distance(shapely.Point(2.0, 0.0)) < 1e-9
    assert len(check_obstacles([])) == 0 and len(check_obstacles(())) == 0


def test_obstacle_checker_validates_each_new_object():
    check = ObstacleChecker()
    geoms = [*OK3, SQUARE]
    assert len(check(geoms)) == 4
    assert len(check(geoms)) == 4  # the same (immutable) objects: already validated
    with pytest.raises(InvalidObstacleError, match=r"obstacles\[2\] is not a valid polygon"):
        check([*OK3[:2], BOWTIE, SQUARE])
    with pytest.raises(InvalidObstacleError, match=r"obstacles\[1\] is None"):
        check([SQUARE, None])


def test_obstacle_checker_repeat_of_the_same_items():
    """A list repeating the previous call's geometries returns them without a check (a new
    array each call, the caller's to change); a changed item or an at(t) obstacle is
    checked again."""
    check = ObstacleChecker()
    geoms = [*OK3, SQUARE]
    first = check(geoms)
    again = check(tuple(geoms))
    assert again is not first and all(a is b for a, b in zip(again, geoms, strict=True))
    again[0] = None
    assert check(geoms)[0] is OK3[0]
    with pytest.raises(InvalidObstacleError, match=r"obstacles\[3\] is not a valid polygon"):
        check([*OK3, BOWTIE])
    moving = [*OK3, Circle((9.0, 9.0), 0.5, motion={"velocity": [1.0, 0.0]})]
    assert check(moving, 0.0)[3] is not check(moving, 1.0)[3]
    assert check(moving, 1.0)[3].centroid.x == pytest.approx(10.0)


@pytest.mark.parametrize("item, words", BAD_ITEMS)
def test_obstacle_checker_names_a_bad_new_item_among_known_ones(item, words):
    """Only the new objects are checked (types included), and the message names the bad
    one by its index in the whole list."""
    check = ObstacleChecker()
    check([*OK3, SQUARE])
    with pytest.raises(InvalidObstacleError) as exc:
        check([OK3[0], SQUARE, OK3[1], item, shapely.box(8.0, 8.0, 9.0, 9.0)])
    assert "obstacles[3]" in str(exc.value) and words in str(exc.value)
    new = [shapely.box(8.0, 8.0, 9.0, 9.0), shapely.Point(3, 3).buffer(0.5)]
    assert len(check([*OK3, *new])) == 5  # new well-formed objects pass


def test_check_obstacles_skips_only_the_geometries_that_last_passed(monkeypatch):
    """A list of the very geometries that last passed (e.g. the controller's own check, read
    again by its car searches) is not checked again; a list with any other item is, in full,
    and its bad items are still named."""
    check = ObstacleChecker()
    geoms = [*OK3, SQUARE]
    arr = check(geoms)
    again = check_obstacles(arr)
    assert again is not arr and all(a is b for a, b in zip(again, geoms, strict=True))
    with monkeypatch.context() as m:  # no validity check runs on them
        m.setattr(shapely, "is_valid", lambda *a, **k: pytest.fail("checked again"))
        assert len(check_obstacles(arr[::-1])) == 4 and len(check_obstacles(geoms[:2])) == 2
    for item, words in BAD_ITEMS:
        with pytest.raises(InvalidObstacleError) as exc:
            check_obstacles([*OK3, item])
        assert "obstacles[3]" in str(exc.value) and words in str(exc.value)
        with pytest.raises(InvalidObstacleError) as exc:
            check_obstacles([*arr[:3], item, SQUARE])
        assert "obstacles[3]" in str(exc.value) and words in str(exc.value)
    assert len(check_obstacles(geoms)) == 4  # passed in full again
    copy = [shapely.box(5.0, 5.0, 6.0, 6.0)]  # an equal but other object: checked
    with monkeypatch.context() as m:
        m.setattr(shapely, "is_valid", lambda *a, **k: pytest.fail("checked"))
        with pytest.raises(pytest.fail.Exception):
            check_obstacles(copy)


@pytest.mark.parametrize("value, words", [
    ((np.nan, 0.0), "goal"), ((1.0, 2.0, 3.0), "shape (3,)"), ("ab", "goal"), (None, "goal")])
def test_check_point(value, words):
    with pytest.raises(InvalidParameterError) as exc:
        check_point(value, "goal")
    assert "goal" in str(exc.value) and words in str(exc.value)
    p = check_point([1, 2], "goal")
    assert p.tolist() == [1.0, 2.0]


def test_check_time():
    assert check_time(0.4, previous=0.2) == 0.4 and check_time(0.2, previous=0.2) == 0.2
    for bad, words in ((float("nan"), "finite"), ("0", "number"), (True, "number")):
        with pytest.raises(InvalidTimeError, match=words):
            check_time(bad)
    with pytest.raises(InvalidTimeError, match=r"t=0.1 is earlier than .* t=0.2"):
        check_time(0.1, previous=0.2)


# --------------------------------------------------------------------------- robots
@pytest.mark.parametrize("make, name", [
    (lambda: Unicycle(0.3, v=(0, 0)), "v="),
    (lambda: Unicycle(0.3, v=(-1.0, 0.0)), "v="),
    (lambda: Unicycle(0.3, omega=(0, 0)), "omega="),
    (lambda: Unicycle(0.3, v=(1.0, -1.0)), "v="),
    (lambda: Bicycle(0.3, v=(0.0, 0.0)), "v="),
    (lambda: Bicycle(0.3, steering_rate=(0.0, 0.0)), "steering_rate="),
    (lambda: Omnidirectional(0.3, vmax=0.0), "vmax="),
])
def test_robot_that_cannot_move_is_rejected(make, name):
    with pytest.raises(InvalidRobotError) as exc:
        make()
    assert name in str(exc.value)


def test_robot_state_errors_name_the_state():
    r = Unicycle(0.3)
    with pytest.raises(InvalidRobotError, match=r"unicycle robot: state must have shape \(3,\)"):
        r.check_state([0.0, 0.0])
    with pytest.raises(InvalidRobotError, match=r"state .* not finite .*theta"):
        r.check_state([0.0, 0.0, np.nan])


# --------------------------------------------------------------------------- YAML
def test_duplicate_keys_are_errors_naming_key_and_file(tmp_path):
    f = tmp_path / "dup.yaml"
    f.write_text("goal: [1, 1]\nrobot: {model: omni, radius: 0.2, state: [0, 0]}\n"
                 "controller:\n  cs: 100\n  ce: 5\n  cs: 200\n")
    with pytest.raises(InvalidScenarioError) as exc:
        load_scenario(f)
    msg = str(exc.value)
    assert str(f) in msg and "duplicate key 'cs'" in msg and "line 6" in msg
    with pytest.raises(InvalidScenarioError, match="duplicate key 'a'"):
        load_yaml("a: 1\na: 2\n", "x")
    # a merge key may be overridden explicitly: not a duplicate
    assert load_yaml("b: &b {x: 1, y: 2}\nc: {<<: *b, x: 3}\n", "x")["c"] == {"x": 3, "y": 2}


@pytest.mark.parametrize("text, value", [
    ("1e3", 1000.0), ("1E-3", 1e-3), (".5", 0.5), ("-.5", -0.5), ("+2.5e+2", 250.0),
    ("1.0e3", 1000.0), ("3", 3), ("0.25", 0.25), (".inf", math.inf), ("1e3x", "1e3x")])
def test_yaml_12_numbers(text, value):
    got = load_yaml(f"v: {text}\n", "x")["v"]
    assert got == value and type(got) is type(value)


def test_set_accepts_exponent_numbers():
    assert parse_overrides(["cs=1e3", "ce=1E-3", "R=[2.5e2, .5]"]) == {
        "cs": 1000.0, "ce": 1e-3, "R": (250.0, 0.5)}
    sc = load_scenario("static").with_overrides(cs=1e3)
    assert sc.controller_params().cs == 1000.0


def test_scenario_file_numbers_with_exponents(tmp_path):
    f = tmp_path / "e.yaml"
    f.write_text("goal: [1e0, 1]\nrobot: {model: omni, radius: 2e-1, state: [0, 0]}\n"
                 "controller: {cs: 1e3, rho0: .3}\n")
    sc = load_scenario(f)
    assert sc.controller["cs"] == 1000.0 and sc.robot.radius == 0.2


def test_wrong_length_r_names_key_and_file(tmp_path):
    f = tmp_path / "r.yaml"
    f.write_text("goal: [1, 1]\nrobot: {model: unicycle, radius: 0.2, state: [0, 0]}\n"
                 "controller: {R: [1, 2, 3]}\n")
    with pytest.raises(InvalidScenarioError) as exc:
        load_scenario(f)
    assert str(f) in str(exc.value) and "controller.R" in str(exc.value)
    with pytest.raises(InvalidScenarioError, match=r"controller\.R.* 1 entries"):
        load_scenario("static").with_overrides(R=(1.0,))


# --------------------------------------------------------------------------- scenarios, simulate
def test_builtin_names_win_over_paths(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "static").mkdir()
    (tmp_path / "corridor").write_text("not: a scenario\n")
    assert load_scenario("static").name == "static"
    assert load_scenario("corridor").name == "corridor"
    assert load_scenario("builtin:corridor").name == "corridor"
    with pytest.raises(InvalidScenarioError, match="unknown built-in scenario 'nosuch'"):
        load_scenario("builtin:nosuch")
    with pytest.raises(InvalidScenarioError, match="is a directory"):
        load_scenario("./static")
    with pytest.raises(InvalidScenarioError, match="corridor"):
        load_scenario("./corridor")


def test_scenario_rejects_bad_goal_and_state():
    sc = load_scenario("static")
    with pytest.raises(InvalidScenarioError, match="goal"):
        dataclasses.replace(sc, goal=(np.nan, 0.0))
    with pytest.raises(InvalidScenarioError, match="goal"):
        dataclasses.replace(sc, goal=(1.0, 2.0, 3.0))
    with pytest.raises(InvalidScenarioError, match=r"robot\.state"):
        dataclasses.replace(sc, x0=(0.0, 0.0))
    with pytest.raises(InvalidScenarioError, match=r"robot\.state"):
        dataclasses.replace(sc, x0=(0.0, np.inf, 0.0))
    with pytest.raises(InvalidScenarioError, match=r"obstacles\[0\]"):
        dataclasses.replace(sc, obstacles=(SQUARE,))


class Still:
    """Stands still; declares the period it plans with."""

    def __init__(self, dt: float) -> None:
        self.dt = dt

    def reset(self) -> None:
        pass

    def step(self, x, obstacles, goal, t):
        return np.zeros(2), {"status": "ok"}


def test_simulate_rejects_a_controller_with_another_dt():
    sc = load_scenario("static")
    with pytest.raises(InvalidParameterError) as exc:
        simulate(sc, Still(dt=0.1))
    assert "dt=0.1" in str(exc.value) and "dt=0.2" in str(exc.value)
    res = simulate(sc, Still(dt=0.2), duration=0.4)
    assert res.status == "timeout" and res.message == ""


def test_timeout_says_when_the_goal_is_inside_an_obstacle(tmp_path, capsys):
    robot = Unicycle(0.25)
    wall = PolygonObstacle([(2, -1), (3, -1), (3, 1), (2, 1)], name="wall")
    sc = Scenario("blocked", "", (wall,), robot, np.array([0.0, 0.0, 0.0]),
                  np.array([2.5, 0.0]), dt=0.2, duration=0.6)
    res = simulate(sc, Still(dt=0.2))
    assert not res.reached and "goal lies inside obstacle 'wall'" in res.message


# --------------------------------------------------------------------------- CLI
def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    assert err.startswith("tunnelqp: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    return err


@pytest.mark.parametrize("argv, words", [
    (["bench", "--scenarios", "nosuch"], "unknown scenario 'nosuch'"),
    (["bench", "--steps", "0"], "--steps"),
    (["run", "static", "--set", "nosuch=1"], "nosuch"),
    (["run", "builtin:nosuch"], "nosuch"),
    (["run", "static", "--bogus"], "--bogus"),
    (["fly"], "fly"),
])
def test_cli_errors_are_one_line_exit_2(argv, words, capsys):
    assert main(argv) == 2
    assert words in _one_error_line(capsys)


def test_cli_refuses_unwritable_outputs_before_running(tmp_path, capsys):
    existing = tmp_path / "existing"
    existing.write_text("")
    assert main(["run", "static", "--out", str(existing)]) == 2
    assert "--out" in _one_error_line(capsys)
    assert main(["run", "static", "--json", str(tmp_path / "no" / "dir" / "r.json")]) == 2
    assert "--json" in _one_error_line(capsys)
    assert main(["run", "static", "--json", str(tmp_path)]) == 2
    assert "is a directory" in _one_error_line(capsys)


def test_cli_bad_yaml_is_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("goal: [1, 1\n")
    assert main(["run", str(bad)]) == 2
    assert "invalid YAML (line 2)" in _one_error_line(capsys)
    dup = tmp_path / "dup.yaml"
    dup.write_text("goal: [1, 1]\ngoal: [2, 2]\n")
    assert main(["run", str(dup)]) == 2
    assert "duplicate key 'goal'" in _one_error_line(capsys)


def test_cli_summary_says_why_not_reached(tmp_path, capsys):
    f = tmp_path / "blocked.yaml"
    f.write_text("goal: [2.5, 0]\nrobot: {model: unicycle, radius: 0.25, state: [0, 0]}\n"
                 "obstacles:\n  - polygon: [[2, -1], [3, -1], [3, 1], [2, 1]]\n"
                 "    name: wall\n")
    assert main(["run", str(f), "--quiet", "--duration", "0.6"]) == 0
    out, err = capsys.readouterr()
    head = out.splitlines()[0]
    assert "did not reach" in head and "inside obstacle 'wall'" in head
    # the controller's warning, as one line
    assert err.count("\n") == 1 and err.startswith("tunnelqp: warning: the goal (2.5, 0)")


def test_register_command_in_one_line(capsys):
    register_command("contract-echo", "print the word", lambda a: print(a.word) or 0,
                     setup=lambda p: p.add_argument("word"))
    try:
        assert main(["contract-echo", "hello"]) == 0
        assert capsys.readouterr().out == "hello\n"
        with pytest.raises(ValueError, match="already registered"):
            register_command("contract-echo", "again", lambda a: 0)
    finally:
        COMMANDS.pop("contract-echo")


def _run(cmd: str) -> subprocess.CompletedProcess:
    env = {"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"}
    return subprocess.run(["sh", "-c", cmd], capture_output=True, text=True, env=env,
                          timeout=600, check=False)


def test_python_m_version_and_broken_pipe():
    py = sys.executable
    r = _run(f"{py} -m tunnelqp --version")
    assert r.returncode == 0 and r.stdout.startswith("tunnelqp ") and not r.stderr
    r = _run(f"{py} -m tunnelqp scenarios | head -1")
    assert r.returncode == 0 and len(r.stdout.splitlines()) == 1
    assert "Traceback" not in r.stderr and "BrokenPipe" not in r.stderr, r.stderr
    r = _run(f"{py} -m tunnelqp bench --scenarios nosuch")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "nosuch" in r.stderr


# --------------------------------------------------------------------------- first use
def test_compile_notice_fires_once_for_its_package_only():
    out = io.StringIO()
    note = CompileNotice(package=__name__, stream=out)
    from numba.core import event

    event.register("numba:compile", note)
    try:
        @numba.njit
        def twice(x):
            return 2 * x

        assert twice(2) == 4 and twice(2.5) == 5.0  # two compilations, one line
        assert out.getvalue().count("\n") == 1 and "compiling the numba kernels" in out.getvalue()
        other = CompileNotice(package="not_this_package", stream=io.StringIO())
        event.register("numba:compile", other)
        try:
            assert twice(np.int8(3)) == 6
        finally:
            event.unregister("numba:compile", other)
        assert not other.fired
    finally:
        event.unregister("numba:compile", note)


def test_every_contract_error_is_a_tunnelqp_error():
    for cls in (InvalidObstacleError, InvalidParameterError, InvalidRobotError,
                InvalidScenarioError, InvalidTimeError):
        assert issubclass(cls, TunnelQPError) and issubclass(cls, ValueError)


# --------------------------------------------------------------------------- controllers' step()
def _ds():
    from tunnelqp.dscontroller import DSController

    robot = Omnidirectional(0.2)
    return DSController(robot), np.array([0.0, 0.0]), np.array([4.0, 0.3])


def _tunnel():
    from tunnelqp.controller import TunnelController

    robot = Unicycle(0.25)
    return TunnelController(robot), robot.initial_state((0.0, 0.0), 0.0), np.array([4.0, 0.3])


CONTROLLERS = {"ds": _ds, "tunnel": _tunnel}


@pytest.fixture(params=sorted(CONTROLLERS))
def controller(request):
    return CONTROLLERS[request.param]()


@pytest.mark.parametrize("item, words", BAD_ITEMS)
def test_step_rejects_a_bad_obstacle(controller, item, words):
    ctrl, x, goal = controller
    with pytest.raises(InvalidObstacleError) as exc:
        ctrl.step(x, [*OK3, item], goal, 0.0)
    assert "obstacles[3]" in str(exc.value) and words in str(exc.value)


@pytest.mark.parametrize("obstacles, words", [(SQUARE, "single Polygon"), (None, "None")])
def test_step_rejects_a_non_list(controller, obstacles, words):
    ctrl, x, goal = controller
    with pytest.raises(InvalidObstacleError) as exc:
        ctrl.step(x, obstacles, goal, 0.0)
    assert str(exc.value).startswith("obstacles") and words in str(exc.value)


@pytest.mark.parametrize("goal", [(np.nan, 0.0), (1.0, 2.0, 3.0), (1.0,), "up"])
def test_step_rejects_a_bad_goal(controller, goal):
    ctrl, x, _ = controller
    with pytest.raises(InvalidParameterError, match="goal"):
        ctrl.step(x, [SQUARE], goal, 0.0)


def test_step_rejects_a_bad_state(controller):
    ctrl, x, goal = controller
    with pytest.raises(InvalidRobotError, match=r"state must have shape"):
        ctrl.step(np.r_[x, 0.0, 0.0], [SQUARE], goal, 0.0)
    bad = x.copy()
    bad[1] = np.nan
    with pytest.raises(InvalidRobotError, match=r"state .* not finite"):
        ctrl.step(bad, [SQUARE], goal, 0.0)


def test_step_rejects_time_going_backwards(controller):
    ctrl, x, goal = controller
    ctrl.step(x, [SQUARE], goal, 0.4)
    ctrl.step(x, [SQUARE], goal, 0.4)  # the same instant again is allowed
    with pytest.raises(InvalidTimeError, match=r"t=0.2 is earlier"):
        ctrl.step(x, [SQUARE], goal, 0.2)
    ctrl.reset()
    ctrl.step(x, [SQUARE], goal, 0.2)
    with pytest.raises(InvalidTimeError, match="finite"):
        ctrl.step(x, [SQUARE], goal, float("nan"))


class SlowEveryOther(Still):
    """Reports its MPC stage over budget at every other step."""

    def step(self, x, obstacles, goal, t):
        k = round(t / self.dt)
        return np.zeros(2), {"status": "ok", "over_budget": ("mpc",) if k % 2 else ()}


def test_result_counts_overruns(tmp_path, capsys):
    sc = load_scenario("static")
    res = simulate(sc, SlowEveryOther(dt=0.2), duration=2.0)
    assert res.over_budget == 5 and res.over_budget_by_stage() == {"mpc": 5}
    res.to_json(tmp_path / "r.json")
    back = type(res).from_json(tmp_path / "r.json")
    assert back.over_budget == 5 and back.over_budget_by_stage() == {"mpc": 5}
    assert "over_budget=5" in repr(res) and len(repr(res)) < 300


def test_step_info_keeps_a_read_only_copy_and_a_short_repr():
    ctrl, x, goal = _tunnel()
    u, info = ctrl.step(x, [SQUARE], goal, 0.0)
    assert not info.u.flags.writeable and info.u is not u
    kept = info.u.copy()
    u[:] = 99.0  # the caller edits the returned array in place
    np.testing.assert_array_equal(info.u, kept)
    with pytest.raises(ValueError):
        info.u[0] = 1.0
    text = repr(info)
    assert len(text) < 400 and "status=" in text and "timings_ms=" in text
    for part in (info.path, info.path.poly, info.world, info.mpc):
        assert len(repr(part)) < 300, repr(part)


def test_goal_inside_an_obstacle_is_reported_and_warned_once():
    from tunnelqp.controller import GoalStatus

    ctrl, x, _ = _tunnel()
    wall = shapely.box(2.0, -1.0, 3.0, 1.0)
    with pytest.warns(RuntimeWarning, match=r"goal \(2.5, 0\) lies inside obstacles\[0\]"):
        u, info = ctrl.step(x, [wall], (2.5, 0.0), 0.0)
    assert info.goal_status is GoalStatus.INSIDE_OBSTACLE and "inside_obstacle" in repr(info)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the same goal again: no second warning
        x = ctrl.robot.f(x, u, 0.2)
        _, info = ctrl.step(x, [wall], (2.5, 0.0), 0.2)
    assert info.goal_status is GoalStatus.INSIDE_OBSTACLE
    _, info = ctrl.step(x, [wall], (4.0, 0.0), 0.4)
    assert info.goal_status is GoalStatus.FREE


def test_parameters_that_cannot_meet_the_budget_are_warned_about():
    from tunnelqp.controller import ControllerParams, TunnelController

    with pytest.warns(RuntimeWarning, match=r"mpc stage took [0-9.]+ ms .* mpc_budget=1e-06 ms"):
        TunnelController(Unicycle(0.25), ControllerParams(mpc_budget=1e-9))


def test_overruns_are_reported_per_stage():
    from tunnelqp.controller import TunnelController

    sc = load_scenario("static")
    params = sc.controller_params().replace(path_budget=1e-9)
    with pytest.warns(RuntimeWarning, match="path stage"):
        ctrl = TunnelController(sc.robot, params)
    obstacles = [o.dilate(sc.robot.radius).at(0.0) for o in sc.obstacles]
    _, info = ctrl.step(sc.x0, obstacles, sc.goal, 0.0)
    assert "path" in info.over_budget and "over_budget=" in repr(info)
    res = simulate(sc, ctrl, duration=0.6)
    assert res.over_budget == len(res.inputs) == 3
    assert res.over_budget_by_stage()["path"] == 3


def test_unknown_solver_names_key_and_file(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text("goal: [1, 1]\nrobot: {model: omni, radius: 0.2, state: [0, 0]}\n"
                 "controller: {solver: nosuch}\n")
    with pytest.raises(InvalidScenarioError) as exc:
        load_scenario(f)
    msg = str(exc.value)
    assert str(f) in msg and "solver='nosuch'" in msg and "not an installed" in msg
    with pytest.raises(InvalidScenarioError, match="solver='nosuch'"):
        load_scenario("static").with_overrides(solver="nosuch")
    assert load_scenario("static").with_overrides(solver="osqp").controller["solver"] == "osqp"

"""Scenario files: the built-ins are what DESIGN 11 says, round trip, strict parsing."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import shapely
import yaml

from tunnelqp.controller import ControllerParams
from tunnelqp.errors import InvalidScenarioError
from tunnelqp.obstacles import Circle, Ellipse, Polygon
from tunnelqp.robots import Bicycle, Omnidirectional, Unicycle
from tunnelqp.scenarios import (
    Scenario,
    builtin_scenario_names,
    list_scenarios,
    load_scenario,
    scenario_from_dict,
)

BUILTINS = builtin_scenario_names()
STATIC_RECTS = [[(0, 0), (1, 0), (1, 3), (0, 3)], [(1, 0), (3, 0), (3, 1), (1, 1)],
                [(3, 0), (4, 0), (4, 3), (3, 3)]]
RHO0 = ControllerParams().rho0


def cluster(scn: Scenario, names, extra: float) -> shapely.Geometry:
    return shapely.union_all([o.dilate(extra).at(0) for o in scn.obstacles if o.name in names])


def test_builtins_present_and_described():
    required = {"corridor", "static", "static_rho", "static_hull", "static_external",
                "static_goal", "crowd", "narrow_gap"}
    assert required <= set(BUILTINS)
    listed = list_scenarios()
    assert [n for n, _ in listed] == BUILTINS
    for name, desc in listed:
        assert desc and "\n" not in desc, name


@pytest.mark.parametrize("name", BUILTINS)
def test_builtin_is_valid_start_and_goal_free(name):
    s = load_scenario(name)
    assert s.name == name
    assert s.robot.radius == 0.25
    p = s.robot.h(s.x0)
    for o in s.obstacles:
        assert o.distance(p, 0.0) > s.robot.radius, (name, o.name)
        assert o.distance(s.goal, 0.0) > s.robot.radius, (name, o.name)
    lo, hi = s.bounds
    assert np.all(lo <= p) and np.all(p <= hi) and np.all(lo <= s.goal) and np.all(s.goal <= hi)
    params = s.controller_params()
    assert params.dt == s.dt
    assert len(params.R) == s.robot.nu


def test_corridor_is_the_papers():
    s = load_scenario("corridor")
    walls = [o for o in s.obstacles if isinstance(o, Polygon)]
    expected = [[(2, 5), (8, 5), (8, 6), (2, 6)], [(2, 2), (8, 2), (8, 3), (2, 3)],
                [(2, 8), (8, 8), (8, 9), (2, 9)]]
    assert len(walls) == 3
    for w, e in zip(walls, expected, strict=True):
        assert shapely.equals(w.at(0), shapely.Polygon(e))
        assert w.is_static
    (circle,) = [o for o in s.obstacles if isinstance(o, Circle)]
    assert circle.radius == 1.1
    np.testing.assert_allclose(circle.pose(0)[0], (-2, 4))
    np.testing.assert_allclose(circle.pose(3.25)[0], (4, 4))
    np.testing.assert_allclose(circle.pose(6.5)[0], (10, 4))
    np.testing.assert_allclose(circle.pose(30)[0], (10, 4))
    assert isinstance(s.robot, Unicycle)
    np.testing.assert_allclose(s.goal, (0.5, 5.5))
    np.testing.assert_allclose(s.x0, (9, 4, math.atan2(1.5, -8.5)))
    assert s.dt == 0.2


def test_static_is_the_papers_and_one_cluster():
    s = load_scenario("static")
    polys = [o for o in s.obstacles if isinstance(o, Polygon)]
    assert [shapely.equals(p.at(0), shapely.Polygon(e))
            for p, e in zip(polys, STATIC_RECTS, strict=True)] == [True] * 3
    (c,) = [o for o in s.obstacles if isinstance(o, Circle)]
    (e,) = [o for o in s.obstacles if isinstance(o, Ellipse)]
    assert c.radius == 1 and tuple(c.center) == (-0.5, 3.7)
    assert tuple(e.axes) == (0.5, 1.5) and tuple(e.center) == (4, -1) and e.angle == 0
    np.testing.assert_allclose(s.robot.h(s.x0), (0, -2))
    np.testing.assert_allclose(s.goal, (2, 2))
    # all five overlap already undilated: one cluster
    merged = shapely.union_all([o.at(0) for o in s.obstacles])
    assert merged.geom_type == "Polygon"


def test_static_variants_show_the_four_cases():
    a = 0.25
    names = {"u_left", "u_bottom", "u_right", "circle", "ellipse"}
    # (a) the robot is closer than rho0 to the dilated obstacles: P0 is a partial ball
    s = load_scenario("static_rho")
    p = s.robot.h(s.x0)
    dil = shapely.union_all([o.dilate(a).at(0) for o in s.obstacles])
    d = dil.distance(shapely.Point(p))
    assert 0 < d < RHO0
    ball = shapely.Point(p).buffer(RHO0, quad_segs=32)
    P0 = ball.difference(dil.buffer(RHO0, quad_segs=32))
    assert 0 < P0.area < ball.area
    # (b) start and goal outside the convex hull of the rho-dilated cluster
    s = load_scenario("static_hull")
    hull = cluster(s, names, a + RHO0).convex_hull
    assert not hull.contains(shapely.Point(s.goal))
    assert not hull.contains(shapely.Point(s.robot.h(s.x0)))
    # (c) an obstacle outside the cluster that the cluster's hull would meet
    s = load_scenario("static_external")
    cl = cluster(s, names, a + RHO0)
    (ext,) = [o for o in s.obstacles if o.name not in names]
    ext_d = ext.dilate(a + RHO0).at(0)
    assert not cl.intersects(ext_d)
    assert cl.convex_hull.intersects(ext_d)
    assert not cl.convex_hull.contains(shapely.Point(s.goal))
    # (d) goal inside the hull but free: the hull cannot be used, the cluster is adjusted
    s = load_scenario("static_goal")
    cl = cluster(s, names, a + RHO0)
    assert cl.convex_hull.contains(shapely.Point(s.goal))
    assert not cl.contains(shapely.Point(s.goal))


def test_narrow_gap_forces_small_rho_but_is_passable():
    s = load_scenario("narrow_gap")
    a = s.robot.radius
    p = s.robot.h(s.x0)
    d = min(o.distance(p) for o in s.obstacles) - a  # clearance of the robot disc
    assert 0 < d < RHO0 / 2  # P0 empty for rho0 and for gamma * rho0
    # the two blocks dilated by the robot radius still leave a gap
    assert s.obstacles[0].dilate(a).at(0).distance(s.obstacles[1].dilate(a).at(0)) > 0


def test_crowd_has_moving_circles():
    s = load_scenario("crowd")
    assert 8 <= len(s.obstacles) <= 12
    assert all(isinstance(o, Circle) and not o.is_static for o in s.obstacles)
    # they actually cross the straight start-goal line within the run
    line = shapely.LineString([s.robot.h(s.x0), s.goal])
    crossing = sum(any(o.at(t).intersects(line) for t in np.arange(0, s.duration, 1.0))
                   for o in s.obstacles)
    assert crossing >= 5


def test_other_robot_models():
    assert isinstance(load_scenario("omni_static").robot, Omnidirectional)
    b = load_scenario("bicycle_slalom")
    assert isinstance(b.robot, Bicycle) and b.x0.shape == (4,)


@pytest.mark.parametrize("name", BUILTINS)
def test_yaml_round_trip(name, tmp_path):
    s = load_scenario(name)
    path = tmp_path / f"{name}.yaml"
    s.to_yaml(path)
    back = load_scenario(path)
    assert back.to_dict() == s.to_dict()
    np.testing.assert_array_equal(back.x0, s.x0)
    for o, b in zip(s.obstacles, back.obstacles, strict=True):
        assert o == b
        assert shapely.equals_exact(o.at(2.7), b.at(2.7), tolerance=0)
    assert back.source == str(path)


def test_heading_defaults_to_goal_direction_and_full_state_kept():
    d = {"goal": [3, 4], "robot": {"model": "unicycle", "radius": 0.2, "state": [0, 0]}}
    s = scenario_from_dict(d)
    assert s.x0[2] == pytest.approx(math.atan2(4, 3))
    d["robot"]["state"] = [0, 0, 1.0]
    assert scenario_from_dict(d).x0[2] == 1.0
    d["robot"]["state"] = [1, 2, 3, 4]
    with pytest.raises(InvalidScenarioError, match=r"robot.state"):
        scenario_from_dict(d)


def test_controller_overrides():
    s = load_scenario("static").with_overrides(N=8, R=(100, 1), duration=5.0)
    p = s.controller_params()
    assert p.N == 8 and p.R == (100.0, 1.0) and s.duration == 5.0
    with pytest.raises(InvalidScenarioError, match="unknown parameter"):
        s.with_overrides(horizon=3)
    with pytest.raises(InvalidScenarioError, match="gamma"):
        s.with_overrides(gamma=2.0)


BASE = """
name: t
goal: [1, 1]
robot: {model: unicycle, radius: 0.25, state: [0, 0]}
obstacles:
  - circle: {center: [5, 5], radius: 1}
"""


@pytest.mark.parametrize(
    "patch, match",
    [
        ({"speed": 3}, "key 'speed': unknown key"),
        ({"dt": "fast"}, "key 'dt'"),
        ({"dt": -0.1}, "key 'dt'"),
        ({"duration": True}, "key 'duration'"),
        ({"goal": [1, 2, 3]}, "key 'goal'"),
        ({"goal": "home"}, "key 'goal'"),
        ({"bounds": [[0, 0], [-1, 5]]}, "key 'bounds'"),
        ({"controller": {"horizon": 5}}, "key 'controller.horizon'"),
        ({"controller": {"dt": 0.1}}, "key 'controller.dt'"),
        ({"controller": {"gamma": 5}}, "key 'controller'.*gamma"),
        ({"controller": {"R": "big"}}, "key 'controller'.*R"),
        ({"robot": {"model": "tank", "radius": 1, "state": [0, 0]}}, "key 'robot'.*tank"),
        ({"robot": {"model": "unicycle", "radius": 1, "state": [0, 0], "wings": 2}},
         "key 'robot'.*wings"),
        ({"robot": {"model": "unicycle", "radius": 1}}, "key 'robot.state'"),
        ({"robot": {"model": "unicycle", "radius": 1, "state": [0, "x"]}}, "key 'robot.state'"),
        ({"obstacles": [{"circle": {"center": [5, 5], "radius": -1}}]},
         r"key 'obstacles\[0\]'.*circle#0.*radius"),
        ({"obstacles": [{"polygon": [[0, 0], [1, 1]], "name": "w"}]},
         r"key 'obstacles\[0\]'.*w.*3"),
        ({"obstacles": [{"circle": {"center": [5, 5], "radius": 1}, "motion": {"warp": 1}}]},
         r"obstacles\[0\].*unknown motion"),
        ({"obstacles": {"circle": 1}}, "key 'obstacles'"),
        ({"obstacles": [{"circle": {"center": [5, 5], "radius": 1}, "name": "a"},
                        {"circle": {"center": [8, 5], "radius": 1}, "name": "a"}]}, "unique"),
    ],
)
def test_strict_parsing_names_key_and_file(patch, match, tmp_path):
    d = yaml.safe_load(BASE)
    d.update(patch)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(d))
    with pytest.raises(InvalidScenarioError, match=match) as exc:
        load_scenario(path)
    assert str(path) in str(exc.value)


def test_missing_and_unknown_and_malformed(tmp_path):
    with pytest.raises(InvalidScenarioError, match="not found"):
        load_scenario(tmp_path / "nope.yaml")
    with pytest.raises(InvalidScenarioError, match=r"unknown scenario 'nope'.*corridor"):
        load_scenario("nope")
    bad = tmp_path / "broken.yaml"
    bad.write_text("goal: [1, 2\nrobot: {")
    with pytest.raises(InvalidScenarioError, match=r"broken.yaml: invalid YAML"):
        load_scenario(bad)
    lst = tmp_path / "list.yaml"
    lst.write_text("- 1\n- 2\n")
    with pytest.raises(InvalidScenarioError, match="mapping"):
        load_scenario(lst)
    with pytest.raises(InvalidScenarioError, match=r"goal.*required"):
        scenario_from_dict({"robot": {"model": "unicycle", "radius": 1, "state": [0, 0]}})


def test_default_bounds_contain_everything():
    s = scenario_from_dict(yaml.safe_load(BASE))
    lo, hi = s.bounds
    assert np.all(lo <= [0, 0]) and np.all(hi >= [6, 6])
    assert s.source is None and s.name == "t"


def test_written_file_is_readable_yaml(tmp_path):
    s = load_scenario("corridor")
    text = s.to_yaml(tmp_path / "c.yaml")
    assert Path(tmp_path / "c.yaml").read_text() == text
    assert yaml.safe_load(text)["obstacles"][3]["motion"] == {"interval": [[6.5, [10, 4]]]}

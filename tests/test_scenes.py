"""Scene families (tunnelqp.scenes) and the visibility-graph shortest path / reachability."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from tunnelqp import InvalidParameterError
from tunnelqp.scenes import shortest_path


# ----------------------------------------------------------------------------------------
# shortest_path: cases computable by hand
# ----------------------------------------------------------------------------------------
def test_no_obstacle_is_the_straight_line():
    p = shortest_path([], (0.0, 0.0), (3.0, 4.0))
    assert p.reachable and p.length == pytest.approx(5.0)
    np.testing.assert_allclose(p.waypoints, [[0, 0], [3, 4]])


def test_square_between_start_and_goal():
    # start (-3, 0), goal (3, 0), square [-1, 1]^2: over two corners, 2 sqrt(5) + 2
    p = shortest_path([shapely.box(-1, -1, 1, 1)], (-3, 0), (3, 0))
    assert p.reachable
    assert p.length == pytest.approx(2 * math.sqrt(5) + 2, rel=1e-12)
    assert len(p.waypoints) == 4
    assert abs(p.waypoints[1, 1]) == pytest.approx(1.0)


def test_square_beside_the_line_does_not_bend_it():
    # a square touching the straight line from below: the path may graze its top edge
    p = shortest_path([shapely.box(-1, -2, 1, 0)], (-3, 0), (3, 0))
    assert p.length == pytest.approx(6.0)


def test_enclosed_goal_is_unreachable():
    ring = shapely.box(-3, -3, 3, 3).difference(shapely.box(-2, -2, 2, 2))
    p = shortest_path([ring], (0, 0), (5, 5))
    assert not p.reachable and p.length == math.inf and p.waypoints.shape == (0, 2)
    # start and goal in the same pocket: reachable, straight
    q = shortest_path([ring], (-1, -1), (1, 1))
    assert q.reachable and q.length == pytest.approx(math.sqrt(8))


def test_goal_inside_an_obstacle_is_unreachable():
    assert not shortest_path([shapely.box(-1, -1, 1, 1)], (5, 5), (0, 0)).reachable


def test_overlapping_and_touching_polygons_are_unioned():
    # two squares sharing an edge form a 4 x 2 wall; a third overlaps the second
    polys = [shapely.box(-2, -1, 0, 1), shapely.box(0, -1, 2, 1), shapely.box(1, -1.5, 2, 0)]
    p = shortest_path(polys, (0, -4), (0, 4))
    # around the wall's left end: (0,-4) -> (-2,-1) -> (-2,1) -> (0,4)
    assert p.length == pytest.approx(2 * math.sqrt(13) + 2)
    # two squares touching at one corner: free space is closed, so the zero-width pinch is
    # passable (the path touches both boundaries at the corner), as documented
    pinch = [shapely.box(-2, -2, 0, 0), shapely.box(0, 0, 2, 2)]
    q = shortest_path(pinch, (1, -1), (-1, 1))
    assert q.reachable and q.length == pytest.approx(math.sqrt(8))


def test_bounds_confine_the_path():
    sq = [shapely.box(-1, -1, 1, 1)]
    assert not shortest_path(sq, (-3, 0), (3, 0), bounds=[[-4, -1], [4, 1]]).reachable
    p = shortest_path(sq, (-3, 0), (3, 0), bounds=[[-4, -1], [4, 1.5]])
    assert p.length == pytest.approx(2 * math.sqrt(5) + 2)
    assert not shortest_path(sq, (-3, 0), (9, 0), bounds=[[-4, -2], [4, 2]]).reachable


def test_nonconvex_u_shape_and_hole_path_stays_free():
    # start inside a U opening upwards, goal below it: the path climbs out over a tip
    u = shapely.Polygon([(-2, -2), (2, -2), (2, 2), (1, 2), (1, -1), (-1, -1), (-1, 2),
                         (-2, 2)])
    p = shortest_path([u], (0, 0), (0, -4))
    assert p.reachable
    line = shapely.LineString(p.waypoints)
    assert not line.crosses(u) and not line.within(u)
    assert shapely.intersection(line, u).length == pytest.approx(
        shapely.intersection(line, u.boundary).length, abs=1e-9)
    # hand value: (0,0) -> (1,2) -> (2,2) -> (2,-2) -> (0,-4), over the tip and down the arm
    expected = math.hypot(1, 2) + 1 + 4 + math.hypot(2, 2)
    assert p.length == pytest.approx(expected)


def test_bad_input_names_the_item():
    with pytest.raises(InvalidParameterError, match=r"obstacles\[0\]"):
        shortest_path(["square"], (0, 0), (1, 1))
    bowtie = shapely.Polygon([(0, 0), (1, 1), (1, 0), (0, 1)])
    with pytest.raises(InvalidParameterError, match="not a valid polygon"):
        shortest_path([bowtie], (3, 3), (4, 4))
    with pytest.raises(InvalidParameterError, match="start"):
        shortest_path([], (0, math.nan), (1, 1))
    with pytest.raises(InvalidParameterError, match="bounds"):
        shortest_path([], (0, 0), (1, 1), bounds=[[1, 1], [0, 0]])


# ----------------------------------------------------------------------------------------
# Scenario.meta (the one field tunnelqp.scenes adds to the scenario format)
# ----------------------------------------------------------------------------------------
def test_scenario_meta_round_trips_and_is_read_only(tmp_path):
    import dataclasses
    import pickle

    import tunnelqp
    from tunnelqp import InvalidScenarioError

    sc = tunnelqp.load_scenario("corridor")
    assert sc.meta == {} and "meta" not in sc.to_dict()  # built-in files unchanged
    meta = {"family": "clutter", "seed": np.int64(3), "knobs": {"n": 4, "r": [1.0, 2.5]},
            "reachable": np.bool_(True), "shortest_path_length": None}
    sc2 = dataclasses.replace(sc, meta=meta)
    assert sc2.meta["knobs"]["r"] == (1.0, 2.5) and type(sc2.meta["seed"]) is int
    path = tmp_path / "s.yaml"
    sc2.to_yaml(path)
    back = tunnelqp.load_scenario(path)
    assert back.meta == sc2.meta and isinstance(back.meta["knobs"]["r"][0], float)
    assert pickle.loads(pickle.dumps(sc2)).meta == sc2.meta
    with pytest.raises(TypeError, match="read-only"):
        sc2.meta["seed"] = 4
    with pytest.raises(TypeError, match="read-only"):
        sc2.meta["knobs"]["n"] = 5
    with pytest.raises(InvalidScenarioError, match=r"meta\.a"):
        dataclasses.replace(sc, meta={"a": object()})
    bad = tmp_path / "bad.yaml"
    bad.write_text(sc.to_yaml() + "meta: [1, 2]\n")
    with pytest.raises(InvalidScenarioError, match="'meta': must be a mapping"):
        tunnelqp.load_scenario(bad)

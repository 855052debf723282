"""Scene families (tunnelqp.scenes) and the visibility-graph shortest path / reachability."""

from __future__ import annotations

import dataclasses
import hashlib
import math
import pickle

import numpy as np
import pytest
import shapely
import yaml
from scipy import ndimage

import tunnelqp
from tunnelqp import InvalidParameterError, InvalidScenarioError
from tunnelqp.scenes import (
    FAMILIES,
    FAMILY_KNOBS,
    ROBOTS,
    PathStatus,
    random_scene,
    scenario_reachability,
    shortest_path,
)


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
    assert p.status is PathStatus.NO_PATH
    # start and goal in the same pocket: reachable, straight
    q = shortest_path([ring], (-1, -1), (1, 1))
    assert q.reachable and q.length == pytest.approx(math.sqrt(8))


def test_goal_inside_an_obstacle_is_unreachable():
    p = shortest_path([shapely.box(-1, -1, 1, 1)], (5, 5), (0, 0))
    assert not p.reachable and p.status is PathStatus.GOAL_BLOCKED
    assert shortest_path([shapely.box(-1, -1, 1, 1)], (0, 0), (5, 5)).status \
        is PathStatus.START_BLOCKED
    assert shortest_path([], (0, 0), (5, 5)).status is PathStatus.FOUND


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
    out = shortest_path(sq, (-3, 0), (9, 0), bounds=[[-4, -2], [4, 2]])
    assert not out.reachable and out.status is PathStatus.GOAL_BLOCKED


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


@pytest.mark.parametrize("seed", range(40))
def test_dijkstra_kernel_is_networkx_step_for_step(seed):
    """The visibility graph's Dijkstra kernel returns networkx's path, ties included: random
    graphs with integer weights (many equal-length paths, resolved by heap order) and with
    float weights, edges given in a random order, unreachable targets among them."""
    import networkx as nx

    from tunnelqp.geometry.visibility import dijkstra_path

    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 40))
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n) if rng.random() < 0.15]
    rng.shuffle(pairs)
    ends = np.array(pairs, dtype=np.int64).reshape(-1, 2)
    w = (rng.integers(1, 4, len(ends)).astype(float) if seed % 2 else rng.random(len(ends)))
    src, dst = 0, n - 1
    length, nodes = dijkstra_path(n, ends, w, src, dst)
    graph = nx.Graph()
    graph.add_weighted_edges_from(zip(ends[:, 0].tolist(), ends[:, 1].tolist(), w.tolist(),
                                      strict=True))
    try:
        ref_len, ref_nodes = nx.single_source_dijkstra(graph, src, dst)
    except (nx.NetworkXNoPath, nx.NodeNotFound):
        assert length == math.inf and len(nodes) == 0
        return
    assert length == ref_len and nodes.tolist() == ref_nodes


@pytest.mark.parametrize("family", ["rooms", "crowd", "clutter", "narrow"])
def test_candidate_kernel_gives_the_geos_answers_and_the_same_paths(family, monkeypatch):
    """The visibility graph's candidate kernel answers as GEOS's prepared ``intersects``
    against the shrunk union wherever it answers, decides nearly all bitangent candidates,
    and also the adversarial segments (between the shrunk union's own vertices, on its
    edges, random chords); the shortest paths equal those of the GEOS-only test."""
    from tunnelqp.geometry import visibility as vis
    from tunnelqp.geometry.certain import loop_boxes

    rng = np.random.default_rng(7)
    decided = total = 0
    for seed in range(3):
        sc = random_scene(family, ROBOTS[seed % 3], 100 + seed)
        polys = [shapely.buffer(o.at(0.0), sc.robot.radius) for o in sc.obstacles]
        union = shapely.union_all(polys)
        parts = [q for q in shapely.get_parts(union) if isinstance(q, shapely.Polygon)]
        verts, prev, nxt = vis._rings(parts)
        start, goal = np.asarray(sc.x0[:2], float), np.asarray(sc.goal, float)
        box = shapely.bounds(union)
        core = shapely.buffer(union, -vis.SHRINK * max(box[2] - box[0], box[3] - box[1], 1.0),
                              join_style="mitre")
        cxy = shapely.get_coordinates(core)
        xy = np.vstack([verts, start, goal, cxy[rng.choice(len(cxy), 60)],
                        rng.uniform(box[:2], box[2:], (60, 2))])
        ends = vis._bitangent_pairs(xy, np.vstack([prev, xy[len(verts):]]),
                                    np.vstack([nxt, xy[len(verts):]]), len(verts),
                                    vis._TANGENT_RTOL)
        k = len(verts) + 2
        graph = np.all(ends < k, axis=1)  # the candidates of shortest_path's own graph
        extra = rng.integers(k, len(xy), (400, 2))  # chords among core vertices and points
        along = np.column_stack([np.arange(k, k + 60), np.arange(k + 1, k + 61) % len(xy)])
        ends = np.vstack([ends, extra[extra[:, 0] != extra[:, 1]], along])
        graph = np.concatenate([graph, np.zeros(len(ends) - len(graph), bool)])
        loops, boxes = loop_boxes(cxy)
        verdict = vis.candidate_verdicts(xy, ends, cxy, loops, boxes)
        shapely.prepare(core)
        ref = shapely.intersects(core, shapely.linestrings(
            np.stack([xy[ends[:, 0]], xy[ends[:, 1]]], axis=1)))
        sure = verdict >= 0
        assert np.array_equal(verdict[sure] == 1, ref[sure])
        assert set(np.unique(ref[sure])) == {False, True}
        decided += int(sure[graph].sum())
        total += int(graph.sum())
        fast = shortest_path(polys, start, goal)
        with monkeypatch.context() as m:
            m.setattr(vis, "candidate_verdicts",
                      lambda xy, ends, *a: np.full(len(ends), -1, dtype=np.int8))
            slow = shortest_path(polys, start, goal)
        assert fast.length == slow.length and np.array_equal(fast.waypoints, slow.waypoints)
    assert decided >= 0.95 * total


def test_end_snapshot_starts_where_the_robot_can_be():
    # an obstacle that comes to rest on the start: the robot has left by then, so the end-time
    # path starts on the t = 0 path, 0.1 m clear of it; one that comes to rest on the goal
    # makes the scene unreachable
    base = {"robot": {"model": "unicycle", "radius": 0.25, "state": [0, 0]}, "goal": [8, 0],
            "duration": 30, "obstacles": [{"polygon": [[3, -3], [4, -3], [4, 3], [3, 3]]}]}
    to_start = {"circle": {"center": [2, 3], "radius": 0.5},
                "motion": {"interval": [[10, [0, 0]]]}}
    sc = tunnelqp.scenarios.scenario_from_dict({**base, "obstacles": [
        *base["obstacles"], to_start]})
    r = scenario_reachability(sc)
    assert r.reachable and r.start_path.length > 10  # around the wall's dilated end
    assert np.hypot(*r.end_start) > 0.75 + 0.1 - 0.03
    assert r.end_path.reachable and r.end_path.status is PathStatus.FOUND
    to_goal = {"circle": {"center": [8, 3], "radius": 0.5},
               "motion": {"interval": [[10, [8, 0]]]}}
    sc2 = tunnelqp.scenarios.scenario_from_dict({**base, "obstacles": [
        *base["obstacles"], to_goal]})
    r2 = scenario_reachability(sc2)
    assert not r2.reachable and r2.start_path.reachable
    assert r2.end_path.status is PathStatus.GOAL_BLOCKED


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


# ----------------------------------------------------------------------------------------
# scene families
# ----------------------------------------------------------------------------------------
SEEDS_PER_FAMILY = 20


def _scenes(family):
    """SEEDS_PER_FAMILY scenes of ``family``, robots cycling with the seed (cached)."""
    if family not in _CACHE:
        _CACHE[family] = [random_scene(family, ROBOTS[s % 3], s)
                          for s in range(SEEDS_PER_FAMILY)]
    return _CACHE[family]


_CACHE: dict = {}


def _free_distance(sc, p, t):
    dil = [o.dilate(sc.robot.radius).at(t) for o in sc.obstacles]
    return min((shapely.distance(g, shapely.Point(p)) for g in dil), default=math.inf)


@pytest.mark.parametrize("family", FAMILIES)
def test_family_properties_over_seeds(family):
    knobs = FAMILY_KNOBS[family]
    margin = knobs["margin"].default
    for sc in _scenes(family):
        m = sc.meta
        assert m["family"] == family and m["robot"] == sc.robot.model
        assert m["generator"] == "tunnelqp.scenes" and m["obstacles"] == len(sc.obstacles)
        assert set(m["knobs"]) == set(knobs)
        assert sc.dt == 0.2 and sc.name == f"{family}-{m['robot']}-{m['seed']}"
        assert sc.robot.radius == 0.25
        # obstacles valid, with positive area, at the start and at the end
        for o in sc.obstacles:
            for t in (0.0, sc.duration):
                g = o.at(t)
                assert g.is_valid and g.area > 1e-3, (sc.name, o.name)
        names = [o.name for o in sc.obstacles]
        assert len(set(names)) == len(names)
        # start and goal: apart and free (dilated obstacles kept beyond the margin)
        start, goal = sc.x0[:2], sc.goal
        assert np.hypot(*(goal - start)) >= 5.0
        assert _free_distance(sc, start, 0.0) > margin
        assert _free_distance(sc, goal, 0.0) > margin
        for t in np.linspace(0.0, 1.0, 6):
            assert _free_distance(sc, start, t) > margin, (sc.name, t)
        # duration generous for the shortest path at the typical speed
        L = m["shortest_path_length"]
        if m["reachable"]:
            assert L >= np.hypot(*(goal - start)) - 1e-6  # meta rounds to 1e-6
            assert sc.duration >= 15.0 + L / 0.4 - 1e-6
        assert sc.robot.model in ROBOTS
    # most scenes of the default knobs are reachable, so liveness is measurable
    assert sum(sc.meta["reachable"] for sc in _scenes(family)) >= 0.8 * SEEDS_PER_FAMILY


def test_family_specific_content():
    n_static = [sum(o.is_static for o in sc.obstacles) for sc in _scenes("clutter")]
    assert 3 <= min(n_static) <= 6 and 16 <= max(n_static) <= 20
    kinds = {type(o).__name__ for sc in _scenes("clutter") for o in sc.obstacles}
    assert kinds == {"Circle", "Ellipse", "Polygon"}
    nonconvex = [o for sc in _scenes("clutter") for o in sc.obstacles
                 if o.kind == "polygon" and o.body().convex_hull.area > 1.05 * o.body().area]
    assert len(nonconvex) > 20  # U, L and stars
    # dynamic: every motion model and rotation, 1-6 moving, speeds up to ~1 m/s
    moving = [o for sc in _scenes("dynamic") for o in sc.obstacles if not o.is_static]
    kinds = {type(o.motion).__name__ for o in moving}
    assert kinds == {"ConstantVelocity", "Waypoints", "Interval", "Sinusoidal"}
    assert any(o.motion.rotation_rate != 0 for o in moving)
    per_scene = [sum(not o.is_static for o in sc.obstacles) for sc in _scenes("dynamic")]
    assert min(per_scene) >= 1 and max(per_scene) <= 6
    for o in moving:
        ts = np.linspace(0.0, 20.0, 201)
        pos = np.array([o.pose(t)[0] for t in ts])
        speed = np.hypot(*np.diff(pos, axis=0).T) / np.diff(ts)
        assert speed.max() <= 1.0 + 1e-2, o
    # crowd: 10-40 moving circles whose paths cross the start-goal line
    for sc in _scenes("crowd"):
        assert 10 <= len(sc.obstacles) <= 40
        assert all(o.kind == "circle" and not o.is_static for o in sc.obstacles)
        seg = shapely.LineString([sc.x0[:2], sc.goal])
        crossing = 0
        for o in sc.obstacles:
            track = shapely.LineString([o.pose(t)[0] for t in np.linspace(0, 60, 121)])
            crossing += track.intersects(seg)
        assert crossing >= 0.9 * len(sc.obstacles)
    # narrow: the start lies inside a slot of 1.2-3 robot diameters, headings of any direction
    rel = []
    for sc in _scenes("narrow"):
        obs = {o.name: o for o in sc.obstacles}
        left, right = obs["slot_left"].body(), obs["slot_right"].body()
        p = shapely.Point(sc.x0[:2])
        width = shapely.distance(left, right)
        assert 1.2 * 0.5 - 1e-2 <= width <= 3.0 * 0.5 + 1e-2
        assert shapely.distance(p, left) + shapely.distance(p, right) == pytest.approx(
            width, abs=2e-3)
        assert 0.6 - 1e-2 <= sc.meta["narrowest_gap"] <= width + 2e-3  # 1 mm rounding
        d = sc.goal - sc.x0[:2]
        if sc.robot.model != "omnidirectional":
            rel.append(math.remainder(sc.x0[2] - math.atan2(d[1], d[0]), 2 * math.pi))
    assert max(np.abs(rel)) > 2.0
    # rooms: walls with doorways, some moving obstacles inside
    assert any(not o.is_static for sc in _scenes("rooms") for o in sc.obstacles)
    for sc in _scenes("rooms"):
        assert sum(o.name.startswith("wall") for o in sc.obstacles) >= 6
        assert 0.6 - 1e-2 <= sc.meta["narrowest_gap"] <= 1.5 + 1e-9


def test_same_seed_same_scene_different_seeds_differ_robot_pairs_layout():
    for family in FAMILIES:
        a = random_scene(family, "unicycle", 7)
        b = random_scene(family, "unicycle", 7)
        assert a.to_dict() == b.to_dict()
        c = random_scene(family, "unicycle", 8)
        assert c.to_dict()["obstacles"] != a.to_dict()["obstacles"]
        d = random_scene(family, "bicycle", 7)
        assert d.to_dict()["obstacles"] == a.to_dict()["obstacles"]
        np.testing.assert_array_equal(d.goal, a.goal)
        np.testing.assert_array_equal(d.x0[:3], a.x0)
    # the knobs change the scene and are recorded
    e = random_scene("clutter", "unicycle", 7, n_obstacles=5)
    assert len(e.obstacles) == 5 and e.meta["knobs"]["n_obstacles"] == (5, 5)


def test_every_family_and_robot_round_trips_and_simulates(tmp_path):
    for family in FAMILIES:
        for robot in ROBOTS:
            sc = random_scene(family, robot, 11)
            path = tmp_path / f"{sc.name}.yaml"
            sc.to_yaml(path)
            back = tunnelqp.load_scenario(path)
            assert back.to_dict() == sc.to_dict()
            assert back.meta == sc.meta
            # the reloaded scene rebuilt from its meta is the same scene
            again = random_scene(back.meta["family"], back.meta["robot"], back.meta["seed"],
                                 **back.meta["knobs"])
            assert again.to_dict() == sc.to_dict()
            ctrl = tunnelqp.TunnelController(back.robot, back.controller_params())
            res = tunnelqp.simulate(back, ctrl, duration=0.6)
            assert len(res.states) >= 2 and not res.collisions, (sc.name, res.status)


def test_bad_family_robot_knob_and_seed():
    with pytest.raises(InvalidParameterError, match=r"'forest'.*clutter, dynamic, crowd"):
        random_scene("forest", "unicycle", 0)
    with pytest.raises(InvalidParameterError, match=r"'tank'.*unicycle, omnidirectional"):
        random_scene("clutter", "tank", 0)
    with pytest.raises(InvalidParameterError,
                       match=r"unknown knob.*'n_moving'.*valid: n_obstacles"):
        random_scene("clutter", "unicycle", 0, n_moving=3)
    with pytest.raises(InvalidParameterError, match=r"knob 'n_obstacles'.*0 <= lo <= hi <= 500"):
        random_scene("clutter", "unicycle", 0, n_obstacles=(5, 2))
    with pytest.raises(InvalidParameterError, match=r"knob 'distance'"):
        random_scene("crowd", "unicycle", 0, distance=(3.0, 4.0))  # closer than 5 m
    with pytest.raises(InvalidParameterError, match=r"unknown name.*'teleport'.*valid: velocity"):
        random_scene("dynamic", "unicycle", 0, motions=["velocity", "teleport"])
    with pytest.raises(InvalidParameterError, match=r"knob 'margin'"):
        random_scene("narrow", "unicycle", 0, margin="wide")
    for seed in (-1, 1.5, True, "3"):
        with pytest.raises(InvalidParameterError, match="seed"):
            random_scene("clutter", "unicycle", seed)


# ----------------------------------------------------------------------------------------
# reachability flag against an independent grid search
# ----------------------------------------------------------------------------------------
def _grid_step(margin):
    """Grid step h [m] with margin > h (1/sqrt(2) + 1/2): start and goal (kept > margin from the
    dilated obstacles) then join their nearest node in the pessimistic grid."""
    return 0.05 if margin >= 0.1 else 0.02


def _grid_reachable(polys, start, goal, grow, h):
    """BFS (scipy.ndimage.label, 4-connectivity) over grid nodes outside ``polys`` buffered by
    ``grow`` (negative: eroded).  The grid covers the obstacles' bounding box plus 1 m, so
    its outer ring is free and the answer is the plane's.  Each polygon is rasterised only
    in its own bounding window (shapely.intersects_xy at the nodes: closed sets)."""
    polys = [shapely.buffer(p, grow, join_style="mitre") if grow else p for p in polys]
    polys = [p for p in polys if not p.is_empty]
    shapely.prepare(polys)
    pts = np.array([start, goal])
    boxes = shapely.bounds(np.array(polys, dtype=object)) if polys else np.empty((0, 4))
    lo = np.minimum(pts.min(axis=0), boxes[:, :2].min(axis=0) if polys else np.inf) - 1.0
    hi = np.maximum(pts.max(axis=0), boxes[:, 2:].max(axis=0) if polys else -np.inf) + 1.0
    nx_, ny_ = (np.ceil((hi - lo) / h).astype(int) + 1)
    occ = np.zeros((nx_, ny_), dtype=bool)
    for p, b in zip(polys, boxes, strict=True):
        i0, j0 = np.floor((b[:2] - lo) / h).astype(int)
        i1, j1 = np.ceil((b[2:] - lo) / h).astype(int) + 1
        X, Y = np.meshgrid(lo[0] + h * np.arange(i0, i1), lo[1] + h * np.arange(j0, j1),
                           indexing="ij")
        occ[i0:i1, j0:j1] |= shapely.intersects_xy(p, X, Y)
    labels, _ = ndimage.label(~occ)
    si, sj = np.rint((np.asarray(start) - lo) / h).astype(int)
    gi, gj = np.rint((np.asarray(goal) - lo) / h).astype(int)
    return bool(labels[si, sj] != 0 and labels[si, sj] == labels[gi, gj])


def _grid_verdict(sc):
    """True / False when the grid answer is robust, None when it is within a grid step.

    * pessimistic grid: obstacles grown by h/2. A free node is > h/2 from the obstacles, so
      the segments between 4-neighbours are free: reachable there => truly reachable (the
      start is >= 0.03 m > h/sqrt(2) from the obstacles, so it joins its nearest node);
    * optimistic grid: obstacles eroded by h/sqrt(2). A true path crosses a chain of grid
      cells whose nodes are within h/sqrt(2) of it: truly reachable => reachable there.
    Both, at t = 0 and at the end time (the definition of the flag), the latter from
    ``Reachability.end_start`` (the start, or the point of the t = 0 path that replaces it when
    it is covered then; >= 0.1 m from the obstacles): only that point is taken from the code
    under test, the connectivity is the grid's own."""
    out = []
    h = _grid_step(sc.meta["knobs"]["margin"])
    moving = any(not o.is_static for o in sc.obstacles)
    end_start = scenario_reachability(sc).end_start if moving else None
    for t in ((0.0, sc.duration) if moving else (0.0,)):
        polys = [o.dilate(sc.robot.radius).at(t) for o in sc.obstacles]
        start = sc.x0[:2] if t == 0.0 else end_start
        pess = _grid_reachable(polys, start, sc.goal, h / 2, h)
        opt = _grid_reachable(polys, start, sc.goal, -h / math.sqrt(2), h)
        assert opt or not pess
        out.append(True if pess else (False if not opt else None))
    if False in out:
        return False
    return None if None in out else True


def test_reachability_flag_agrees_with_an_independent_grid_search():
    sample = [sc for family in FAMILIES for sc in _scenes(family)[:8]]
    # dense clutter: about a third of these goals are walled in
    sample += [random_scene("clutter", "unicycle", s, n_obstacles=(30, 40), size=(0.8, 1.5),
                            spread=2.0, distance=(5.0, 6.0)) for s in range(12)]
    verdicts = {True: 0, False: 0, None: 0}
    for sc in sample:
        v = _grid_verdict(sc)
        verdicts[v] += 1
        if v is not None:  # skipped when the answer is within one grid step (borderline)
            assert sc.meta["reachable"] is v, sc.name
    assert verdicts[True] >= 25 and verdicts[False] >= 3, verdicts
    assert verdicts[None] <= 0.2 * len(sample), verdicts


@pytest.mark.parametrize(("family", "knobs"), [
    ("clutter", {"n_obstacles": 0}),
    ("dynamic", {"motions": "interval", "p_rotate": 1.0, "n_moving": 6}),
    ("crowd", {"min_speed": 2.0, "max_speed": 0.5, "radius": 1.0}),
    ("narrow", {"gap": 1.05, "margin": 0.3, "n_walls": (3, 3)}),
    ("rooms", {"rows": 1, "cols": 2, "room_size": 3.5, "margin": 0.5}),
    ("rooms", {"distance": 100.0}),  # farther than the building: opposite corners
    ("clutter", {"shapes": ["u", "star"], "n_obstacles": 40, "spread": 0.5}),
])
def test_extreme_knobs_still_give_free_apart_starts(family, knobs):
    margin = knobs.get("margin", FAMILY_KNOBS[family]["margin"].default)
    for seed in range(3):
        sc = random_scene(family, "unicycle", seed, **knobs)
        assert np.hypot(*(sc.goal - sc.x0[:2])) >= 5.0
        assert _free_distance(sc, sc.x0[:2], 0.0) > margin
        assert _free_distance(sc, sc.goal, 0.0) > margin
        assert isinstance(sc.meta["reachable"], bool)


#: The seed -> scene mapping is a contract (scenes are named by their seed in campaign
#: outputs): seed 0 of every family, without meta.  A deliberate change of a generator must
#: update these digests and say so; an accidental one (a reordered draw) fails here.
GOLDEN = {"clutter": "1e5a65e1e70cfd82", "dynamic": "6783ce78f4e037c0",
          "crowd": "21fb001820fc7fa7", "narrow": "c6918eabfab71f93",
          "rooms": "90720fa6a1c0e751"}


@pytest.mark.parametrize("family", FAMILIES)
def test_seed_to_scene_mapping_is_stable(family):
    d = random_scene(family, "unicycle", 0).to_dict()
    d.pop("meta")
    digest = hashlib.sha256(yaml.safe_dump(d, sort_keys=True).encode()).hexdigest()[:16]
    assert digest == GOLDEN[family]


def test_scene_paths_are_free_and_end_where_they_should():
    for family in FAMILIES:
        for sc in _scenes(family)[:4]:
            r = scenario_reachability(sc)
            assert r.reachable is sc.meta["reachable"]
            for t, path, start in ((0.0, r.start_path, sc.x0[:2]),
                                   (sc.duration, r.end_path, r.end_start)):
                if not path.reachable:
                    continue
                np.testing.assert_array_equal(path.waypoints[0], start)
                np.testing.assert_array_equal(path.waypoints[-1], sc.goal)
                seg = np.diff(path.waypoints, axis=0)
                assert path.length == pytest.approx(np.hypot(*seg.T).sum())
                assert path.length >= np.hypot(*(sc.goal - start)) - 1e-9
                union = shapely.union_all([o.dilate(sc.robot.radius).at(t)
                                           for o in sc.obstacles])
                # the polyline may touch the dilated obstacles but not enter them
                line = shapely.LineString(path.waypoints)
                assert not line.intersects(shapely.buffer(union, -1e-6)), (sc.name, t)


def test_every_knob_is_documented():
    from pathlib import Path

    import tunnelqp.scenes.families as families

    doc = (Path(__file__).resolve().parents[1] / "docs" / "design" / "scenes.md").read_text()
    for family, knobs in FAMILY_KNOBS.items():
        assert f"**{family}**" in doc and f"``{family}``" in families.__doc__
        for name, knob in knobs.items():
            assert f"`{name}`" in doc, (family, name)
            assert knob.doc, (family, name)
            if name not in ("margin", "heading_noise", "speed", "slack"):
                assert f"``{name}``" in families.__doc__, (family, name)


@pytest.mark.parametrize("robot", ["omnidirectional", "unicycle"])
def test_social_force_crowd_runs_closed_loop_without_contact(robot, fake_clock):
    """The crowd family with social-force walkers (pedestrians=social_force): seeded and
    reproducible, holds off, every walker reacting to the robot; the velocity-aware
    controller reaches the goal with no collision at the samples and no contact in
    continuous time (either class)."""
    from tunnelqp.crowd import SocialForce

    knobs = {"pedestrians": "social_force", "n_obstacles": (16, 16)}
    sc = random_scene("crowd", robot, 1, **knobs)
    assert sc.to_dict() == random_scene("crowd", robot, 1, **knobs).to_dict()
    assert sc.holds is False and list(sc.meta["knobs"]["pedestrians"]) == ["social_force"]
    assert all(isinstance(o.motion, SocialForce) for o in sc.obstacles)
    assert "holds: false" in sc.to_yaml() and "social_force" in sc.to_yaml()
    sc = sc.with_overrides(v_obs_max=math.inf)
    res = tunnelqp.simulate(sc, tunnelqp.TunnelController(sc.robot, sc.controller_params()))
    assert res.reached and res.collisions == () and res.contacts == ()
    # the walkers moved (they are not standing obstacles)
    assert np.any(res.clocks[-1] > 0)
    # the default crowd keeps its kinematic crossers and its holds
    default = random_scene("crowd", robot, 1)
    assert default.holds and not any(isinstance(o.motion, SocialForce)
                                     for o in default.obstacles)

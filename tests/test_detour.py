"""The detour rule (tunnelqp.world.detour): a smaller clearance when the way round is much longer.

The regression scenes tests/scenes/liveness/detour_gap_*.yaml have a wall with a gap that is
closed in F^rho at rho0 and at rho0/2 and open at rho0/4: Algorithm 1 keeps rho0 (the robot is
in the open), so every star world goes round the 10 m wall.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import shapely

import tunnelqp
from tunnelqp.errors import InvalidParameterError
from tunnelqp.geometry.visibility import shortest_path
from tunnelqp.simulation import simulate
from tunnelqp.world import WorldCache, modify_workspace
from tunnelqp.world.detour import (
    CAR_FLOOR,
    FLOOR,
    HYSTERESIS,
    MAX_VERTICES,
    STRIDE,
    DetourSurvey,
    floor_clearance,
    floor_fraction,
    may_open,
    route_length,
)

SCENES = Path(__file__).parent / "scenes" / "liveness"
GAP = (3.5, 0.0)  # the gap's centre


def _polys(sc) -> np.ndarray:
    return np.array([o.dilate(sc.robot.radius).at(0.0) for o in sc.obstacles], dtype=object)


def _run(sc, ratio):
    params = sc.controller_params().replace(budget_clock="frozen", detour_ratio=ratio)
    res = simulate(sc, tunnelqp.TunnelController(sc.robot, params), goal_tol=0.05,
                   record_obstacles=True, keep_infos=True)
    assert not res.collisions, res.collisions
    assert not res.recheck()
    return res


def _length(res) -> float:
    return float(np.hypot(*np.diff(res.positions, axis=0).T).sum())


@pytest.mark.parametrize(("name", "rho_gap"), [("detour_gap_omni", 0.075),
                                              ("detour_gap_unicycle", 0.075),
                                              ("bicycle_detour_gap", 0.15)])
def test_the_robot_takes_the_gap_instead_of_going_round_the_wall(name: str,
                                                                 rho_gap: float) -> None:
    """Through the gap (a path within 1.25 times the bound through it, sooner than the way
    round) at the clearance that opens it, rho0 again after it.  The car's gap (1.0 m, 0.5 m
    after the dilation) opens at its floor rho0/2, and it drives through it only because it
    lines up with it first (tunnelqp.world.lineup; frozen clock 8.2 m in 11.0 s against 20 m
    and 14.0 s round the wall)."""
    sc = tunnelqp.load_scenario(SCENES / f"{name}.yaml")
    bound = shortest_path(list(_polys(sc)), sc.x0[:2], sc.goal).length
    assert bound == pytest.approx(7.0, abs=0.1)  # through the gap
    paper = _run(sc, None)  # Algorithm 1's clearance: round the wall
    assert paper.reached and _length(paper) > 2.0 * bound
    assert {i.rho for i in paper.step_infos} == {0.3}
    new = _run(sc, 1.2)
    assert new.reached and _length(new) < 1.25 * bound
    assert new.time_to_goal < 0.85 * paper.time_to_goal
    # the gap is passed at the clearance that opens it, then rho0 comes back
    at_gap = [i.rho for i, q in zip(new.step_infos, new.positions, strict=False)
              if abs(q[0] - GAP[0]) < 0.3]
    assert at_gap and max(at_gap) == pytest.approx(rho_gap)
    assert new.step_infos[-1].rho == pytest.approx(0.3)


def test_the_world_at_the_lowered_clearance_leaves_the_gap_open() -> None:
    """Both worlds are certified (every star obstacle contains its rho-dilated obstacles, r0
    and rg free); at rho0 one star obstacle covers the gap, at the lowered clearance none."""
    sc = tunnelqp.load_scenario(SCENES / "detour_gap_omni.yaml")
    polys = _polys(sc)
    p, goal = sc.x0[:2], sc.goal
    gap = shapely.Point(GAP)
    for ratio, rho, covered in ((None, 0.3, True), (1.2, 0.075, False)):
        cache = WorldCache()
        w = modify_workspace(polys, p, goal, budget=1.0, cache=cache, detour_ratio=ratio)
        assert w.rho == pytest.approx(rho) and w.status == "complete"
        stars = np.array([o.polygon for o in w.obstacles], dtype=object)
        assert bool(shapely.intersects(stars, gap).any()) is covered
        assert shapely.union_all(stars).covers(shapely.union_all(np.array(w.dilated)))
        assert not shapely.intersects_xy(stars, *w.r0).any()
        assert not shapely.intersects_xy(stars, *w.rg).any()
        assert (cache.detour is None) is (ratio is None)
    # the survey: the route at rho0 (round the wall) against the smallest clearance's
    lengths = cache.detour.lengths
    assert min(lengths[0.3], lengths[0.15]) > 1.8 * lengths[0.075]  # closed at 0.3 and 0.15


def test_route_length_is_the_visibility_graph_length_and_free_segments_are_direct() -> None:
    wall = shapely.box(-0.5, -2.0, 0.5, 2.0)
    polys = np.array([wall], dtype=object)
    a, b = np.array([-2.0, 0.0]), np.array([2.0, 0.0])
    exact = 2.0 * np.hypot(1.5, 2.0) + 1.0  # over the top corners
    assert route_length(polys, a, b, 0.3) == pytest.approx(exact, rel=0.02)
    assert route_length(polys, a, b, 0.3) >= exact - 1e-9  # on supersets: never shorter
    assert route_length(polys, a, np.array([-1.0, 3.0]), 0.3) == pytest.approx(np.hypot(1, 3))


def test_route_length_is_on_the_route_searchs_supersets_and_reuses_their_memo() -> None:
    """route_length among a rooms scene's obstacles (walls static, pedestrians moving) at
    successive times and clearances: the length among the route search's coarse supersets
    at offset 0 (each obstacle simplified by t and mitre-dilated by t, t = min(0.1 rho,
    d / 4)), the same with the offset memo carried from call to call (as the workspace's
    survey carries ``cache.offsets``), and the walls' supersets then come from the memo."""
    from tunnelqp.geometry.buffer import conservative_buffer
    from tunnelqp.scenes import random_scene
    from tunnelqp.world.route import ShrunkObstacles

    sc = random_scene("rooms", "unicycle", 12)
    r0, rg = sc.x0[:2], sc.goal
    offsets: dict = {}
    reused = 0
    for t in (0.0, 0.5, 1.0):
        base = np.array([o.dilate(sc.robot.radius).at(t) for o in sc.obstacles], dtype=object)
        for rho in (0.3, 0.15):
            dil = conservative_buffer(base, rho, method="auto")
            near = np.minimum(shapely.distance(dil, shapely.Point(r0)),
                              shapely.distance(dil, shapely.Point(rg)))
            tt = np.minimum(0.1 * rho, 0.25 * near)
            coarse = shapely.buffer(shapely.simplify(dil, tt), tt, quad_segs=1,
                                    join_style="mitre")
            expected = shortest_path(list(coarse), r0, rg).length
            assert route_length(dil, r0, rg, rho) == expected
            keys = tuple((shapely.to_wkb(g), rho) for g in base)
            carried = ShrunkObstacles(dil, rho, keys, offsets=offsets)
            before = [carried.offset_made.get(k[0], {}).get((k, 0.0)) for k in keys]
            assert route_length(dil, r0, rg, rho, carried) == expected
            reused += sum(b is not None and carried.offset_made[k[0]][(k, 0.0)] is b
                          for k, b in zip(keys, before, strict=True))
            offsets = carried.offset_made
    static = sum(o.is_static for o in sc.obstacles)
    assert static and reused == 4 * static  # the walls, at the two later times and clearances


def test_a_survey_runs_only_where_a_smaller_clearance_opens_a_passage_at_bounded_cost(
) -> None:
    """may_open: two walls 0.4 m apart (closed at rho = 0.3, open at the floor 0.075) admit a
    survey, 1 m apart (open at both) and 0.1 m apart (closed at both) do not, nor do more than
    MAX_VERTICES vertices (a visibility graph of 100 random obstacles took up to 300 ms,
    uninterruptible).  A declined survey is decided, with no cap."""
    def walls(gap: float) -> np.ndarray:
        return np.array([shapely.box(-3.0, 0.0, -gap / 2, 0.3),
                         shapely.box(gap / 2, 0.0, 3.0, 0.3)], dtype=object)

    assert may_open(walls(0.4), 0.3, 0.075)
    assert not may_open(walls(1.0), 0.3, 0.075)
    assert not may_open(walls(0.1), 0.3, 0.075)
    many = np.array([*walls(0.4), *shapely.buffer(
        shapely.points(np.column_stack([np.arange(70.0), np.full(70, 5.0)])), 0.2,
        quad_segs=8)], dtype=object)
    assert shapely.get_num_coordinates(many).sum() > MAX_VERTICES
    assert not may_open(many, 0.3, 0.075)
    s = DetourSurvey(np.zeros(2), np.ones(2), cap=0.15)
    s.decline(0.3)
    assert s.done and s.cap is None and s.base == 0.3


def test_survey_order_decision_and_hysteresis() -> None:
    """Lengths are asked for in the order rho, floor, gamma rho, ...; the decision is the
    largest ladder value within ratio of the floor's route; above the clearance in force the
    stricter 1 + h (ratio - 1) applies."""
    rho0, gamma = 0.3, 0.5
    floor = floor_clearance(rho0, gamma, rho0 / 64)
    assert floor == 0.3 / 4 == FLOOR * rho0
    s = DetourSurvey(np.zeros(2), np.ones(2))
    assert s.next_level(rho0, floor, gamma, 1.2, direct=5.0) == rho0
    _measure(s, rho0, 10.0)  # > 1.2 * direct: the floor is needed
    assert s.next_level(rho0, floor, gamma, 1.2, direct=5.0) == floor
    _measure(s, floor, 5.0)
    assert s.next_level(rho0, floor, gamma, 1.2, direct=5.0) == 0.15
    _measure(s, 0.15, 5.9)  # within 1.2 * 5
    assert s.next_level(rho0, floor, gamma, 1.2, direct=5.0) is None
    assert s.done and s.cap == 0.15 and s.base == rho0
    # a new survey with 0.15 in force: rho0 at 1.15 times the floor's route is not enough
    # (the stricter factor 1 + 0.5 * 0.2 = 1.1), 0.15 is kept
    n = s.renewed(np.ones(2), np.ones(2))
    assert n.cap == 0.15 and not n.done and not n.lengths
    for level, length in ((rho0, 5.75), (floor, 5.0), (0.15, 5.0)):
        _measure(n, level, length)
    assert n.next_level(rho0, floor, gamma, 1.2, direct=4.0) is None and n.cap == 0.15
    assert HYSTERESIS == 0.5
    # a short route at the current clearance decides without the floor: it becomes the cap
    m = DetourSurvey(np.zeros(2), np.ones(2))
    _measure(m, 0.15, 4.1)
    assert m.next_level(0.15, floor, gamma, 1.2, direct=4.0) is None and m.cap == 0.15
    # and the survey is stale when the clearance rises above it, or the robot moved
    assert m.stale(np.zeros(2), np.ones(2), rho0, rho=0.3)
    assert not m.stale(np.zeros(2), np.ones(2), rho0, rho=0.15)
    assert m.stale(np.array([STRIDE * rho0 + 0.01, 0.0]), np.ones(2), rho0, rho=0.15)
    # at the floor (or below) nothing is compared: no decision, the cap in force stays
    k = m.renewed(np.zeros(2), np.ones(2))
    assert k.next_level(floor, floor, gamma, 1.2, direct=4.0) is None
    assert not k.done and k.cap == 0.15


def test_a_survey_measures_a_clearance_once_and_files_it_under_that_clearance() -> None:
    """A ladder value whose world the sliver rule takes at a smaller clearance: its route
    length is the one at that clearance, filed under it; a ladder value with the same world
    is not measured again, and the decision reads its length through the level."""
    rho0, gamma = 0.3, 0.5
    floor = floor_clearance(rho0, gamma, rho0 / 64)
    s = DetourSurvey(np.zeros(2), np.ones(2))
    _measure(s, rho0, 10.0)
    _measure(s, floor, 5.0)
    assert s.next_level(rho0, floor, gamma, 1.1, direct=5.0) == 0.15
    assert s.measured(0.15, floor)  # 0.15 passed over for the floor: known, not measured
    assert s.lengths == {rho0: 10.0, floor: 5.0} and s.length(0.15) == 5.0
    assert s.next_level(rho0, floor, gamma, 1.1, direct=5.0) is None
    assert s.done and s.cap == 0.15  # the ladder value, whose world is the floor's


def _measure(survey: DetourSurvey, level: float, length: float) -> None:
    """A route length measured for ``level`` at that clearance (no sliver)."""
    assert not survey.measured(level, level)
    survey.lengths[level] = length


def test_bad_ratio_and_floor_are_rejected() -> None:
    box = np.array([shapely.box(1.0, -1.0, 2.0, 1.0)], dtype=object)
    for bad in (1.0, 0.5, float("inf"), "1.2"):
        with pytest.raises(InvalidParameterError, match="detour_ratio"):
            modify_workspace(box, np.zeros(2), np.array([3.0, 0.0]), detour_ratio=bad)
    with pytest.raises(InvalidParameterError, match="detour_ratio"):
        tunnelqp.ControllerParams(detour_ratio=1.0)
    assert tunnelqp.ControllerParams(detour_ratio=None).detour_ratio is None
    for bad in (0.0, -0.1, 1.5, float("nan"), "0.5"):
        with pytest.raises(InvalidParameterError, match="detour_floor"):
            modify_workspace(box, np.zeros(2), np.array([3.0, 0.0]), detour_ratio=1.2,
                             detour_floor=bad)
        with pytest.raises(InvalidParameterError, match="detour_floor"):
            tunnelqp.ControllerParams(detour_floor=bad)
    assert tunnelqp.ControllerParams(detour_floor=1.0).detour_floor == 1.0


def test_the_controller_applies_the_rule_by_default_with_the_floor_by_robot() -> None:
    """Default parameters: a unicycle's first step before the wall is at the lowered clearance
    rho0/4, where this gap opens; a car's floor is rho0/2 (it does not turn in place), where the
    gap is still closed, so it keeps Algorithm 1's clearance; ``detour_floor`` overrides it."""
    sc = tunnelqp.load_scenario(SCENES / "detour_gap_unicycle.yaml")
    obstacles = list(_polys(sc))
    car = tunnelqp.Bicycle(radius=0.25)
    for robot, floor, rho in ((sc.robot, None, 0.075), (car, None, 0.3), (car, 0.25, 0.075)):
        params = tunnelqp.ControllerParams(budget_clock="frozen", detour_floor=floor)
        assert params.detour_ratio == pytest.approx(1.2)
        ctrl = tunnelqp.TunnelController(robot, params)
        _, info = ctrl.step(robot.initial_state([0.0, -0.2], 0.0), obstacles, sc.goal, t=0.0)
        assert info.rho == pytest.approx(rho)
    assert floor_fraction(True) == FLOOR and floor_fraction(False) == CAR_FLOOR
    assert floor_clearance(0.3, 0.5, 0.0, CAR_FLOOR) == pytest.approx(0.15)


def test_the_rule_is_switched_off_from_the_command_line_syntax() -> None:
    """``--set detour_ratio=null`` gives None (Algorithm 1's clearance); an empty value is
    still an error."""
    from tunnelqp.errors import InvalidScenarioError
    from tunnelqp.params import parse_overrides

    assert parse_overrides(["detour_ratio=null"]) == {"detour_ratio": None}
    params = tunnelqp.ControllerParams().replace(**parse_overrides(["detour_ratio=null"]))
    assert params.detour_ratio is None
    with pytest.raises(InvalidScenarioError, match="missing value"):
        parse_overrides(["detour_ratio="])

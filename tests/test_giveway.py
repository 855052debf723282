"""The give-way of a standing car in a mover's lane (tunnelqp.giveway; liveness.md 47)."""

from __future__ import annotations

import numpy as np
import shapely

import tunnelqp
from tunnelqp.escape import EscapeReason, step_certified
from tunnelqp.giveway import GIVE_MARGIN, GIVE_TIME, GiveWay, in_lanes, lane_radii

DT = 0.2


def _car() -> tunnelqp.Robot:
    return tunnelqp.Bicycle(radius=0.25, wheelbase=0.5, v=(-0.5, 1.5))


def _walker(c: tuple[float, float], r: float = 0.5) -> shapely.Polygon:
    return shapely.Point(c).buffer(r, 64)


def test_lane_covers_the_point_a_mover_reaches_within_the_horizon():
    c = np.array([[-1.0, 0.0]])
    r = np.array([0.5])
    v = np.array([[1.0, 0.0]])
    assert in_lanes(np.array([0.0, 0.0]), c, v, r)[0] > 0.0  # coming at it
    assert in_lanes(np.array([0.0, 0.0]), c, -v, r)[0] == 0.0  # walking away
    assert in_lanes(np.array([0.0, 0.0]), c, np.zeros((1, 2)), r)[0] == 0.0  # standing
    far = 0.5 + 1.0 * GIVE_TIME + 0.1  # beyond the horizon's reach
    assert in_lanes(np.array([-1.0 + far, 0.0]), c, v, r)[0] == 0.0
    side = 0.5 + GIVE_MARGIN + 0.01  # beside the lane
    assert in_lanes(np.array([0.0, side]), c, v, r)[0] == 0.0
    assert in_lanes(np.array([0.0, side - 0.02]), c, v, r)[0] > 0.0


def test_lane_radii_give_the_depths_of_the_exact_radii():
    """The bounded radii (GEOS's minimum bounding radius only where a lane may hold a query
    point) give every query point the depths of the exact radii, bit for bit: walkers
    (64-gons), boxes, triangles and a two-part obstacle, moving and standing, at random
    points, points in and at the edge of the lanes and at the centroids; both kinds of
    radius occur."""
    rng = np.random.default_rng(14)
    both = [0, 0]
    for _ in range(200):
        n = int(rng.integers(1, 25))
        polys = []
        for _ in range(n):
            c = rng.uniform(-4.0, 4.0, 2)
            kind = rng.integers(4)
            if kind == 0:
                polys.append(_walker(tuple(c), float(rng.uniform(0.1, 0.6))))
            elif kind == 1:
                polys.append(shapely.box(*(c - rng.uniform(0.05, 1.0, 2)),
                                         *(c + rng.uniform(0.05, 1.0, 2))))
            elif kind == 2:
                polys.append(shapely.Polygon(c + rng.uniform(-1.0, 1.0, (3, 2))))
            else:
                polys.append(shapely.MultiPolygon([shapely.box(*c, *(c + 0.3)),
                                                   shapely.box(*(c + 0.6), *(c + 1.0))]))
        polys = np.array(polys, dtype=object)
        polys = polys[shapely.is_valid(polys) & (shapely.area(polys) > 0)]
        c = shapely.get_coordinates(shapely.centroid(polys))
        v = rng.uniform(-1.5, 1.5, (len(polys), 2)) * (rng.random((len(polys), 1)) < 0.7)
        exact = shapely.minimum_bounding_radius(polys) * np.any(v != 0.0, axis=1)
        pts = [rng.uniform(-5.0, 5.0, 2) for _ in range(3)]
        if len(polys):
            j = int(rng.integers(len(polys)))
            vh = v[j] / max(float(np.hypot(*v[j])), 1e-300)
            edge = c[j] + (exact[j] + GIVE_MARGIN) * np.array([-vh[1], vh[0]])
            pts += [c[j], edge, c[j] + exact[j] * vh]
        radii = lane_radii(polys, c, v, tuple(pts))
        moved = np.any(v != 0.0, axis=1)
        assert np.all(radii[moved] >= exact[moved]) and np.all(radii[~moved] == 0.0)
        for q in pts:
            assert np.array_equal(in_lanes(q, c, v, radii), in_lanes(q, c, v, exact))
        both[0] += int(np.sum(moved & (radii == exact)))
        both[1] += int(np.sum(moved & (radii != exact)))
    assert both[0] > 100 and both[1] > 100


def _run(give: GiveWay, robot, x, walkers, u) -> list[np.ndarray | None]:
    """Feed ``give`` one step per pose of ``walkers`` (lists of polygons)."""
    out = []
    for k, polys in enumerate(walkers):
        out.append(give.step(robot, x, k * DT, DT, polys, u, 0.2))
    return out


def test_a_standing_car_leaves_the_lane_of_a_crossing_walker_certified():
    # the car at the origin facing +x; a walker 1.2 m below it walks up (+y) at 1 m/s
    robot, give = _car(), GiveWay()
    x = np.array([0.0, 0.0, 0.0, 0.0])
    stand = np.zeros(2)
    walkers = [[_walker((0.1, -1.6 + 0.2 * k), 0.45)] for k in range(3)]
    got = _run(give, robot, x, walkers, stand)
    assert got[0] is None  # no velocity yet (one sighting)
    ug = got[-1]
    assert ug is not None and ug[0] != 0.0 and ug[1] == 0.0
    assert step_certified(robot, x, ug, DT, walkers[-1], 0.2)
    # it drives away from the walker's centre line: the walker is at x = 0.1, so reverse
    assert ug[0] < 0.0


def test_no_give_way_in_a_static_world_or_while_the_car_moves():
    robot = _car()
    x = np.array([0.0, 0.0, 0.0, 0.0])
    static = [[_walker((1.0, 0.0))]] * 4
    assert _run(GiveWay(), robot, x, static, np.zeros(2)) == [None] * 4
    # the chosen input moves the car: it does not stand in the lane
    crossing = [[_walker((0.1, -1.6 + 0.2 * k), 0.45)] for k in range(3)]
    assert _run(GiveWay(), robot, x, crossing, np.array([0.5, 0.0])) == [None] * 3


def test_no_give_way_for_a_robot_that_turns_in_place():
    robot = tunnelqp.Unicycle(radius=0.25)
    x = np.array([0.0, 0.0, 0.0])
    crossing = [[_walker((0.1, -1.6 + 0.2 * k), 0.45)] for k in range(3)]
    assert _run(GiveWay(), robot, x, crossing, np.zeros(2)) == [None] * 3


def test_regression_car_gives_way_to_the_walker_its_turn_holds():
    """Regression (tests/scenes/liveness/bicycle_crowd_give_way.yaml = campaign episode
    crowd/bicycle/3053, frozen clock; liveness.md 47).  On main the car's multi-point turn
    stands 6.4 m from the goal to swap its wheel (8.0-9.6 s) in the lane of walker 16, which
    the simulator then holds (Assumption 2); three more join by 12 s and the car stands boxed
    in until the time-out at 40 s.  With the give-way it backs out of the walker's lane while
    the wheel swaps (from 9.0 s), the walker passes, and the car arrives: no collision, no
    contact of its fault (the simulator's check and the independent re-check)."""
    from pathlib import Path

    from tunnelqp.contacts import ContactClass
    from tunnelqp.simulation import simulate

    sc = tunnelqp.load_scenario(Path(__file__).parent / "scenes" / "liveness"
                                / "bicycle_crowd_give_way.yaml")
    ctrl = tunnelqp.TunnelController(sc.robot,
                                     sc.controller_params().replace(budget_clock="frozen"))
    res = simulate(sc, ctrl, goal_tol=0.05, record_obstacles=True, keep_infos=True)
    assert res.reached, (res.status, res.positions[-1])
    assert not res.collisions and not res.recheck()
    assert not res.contacts_of(ContactClass.ROBOT_FAULT)
    gave = [k for k, i in enumerate(res.step_infos)
            if "escape" in i.stages and i.stages["escape"].reason == EscapeReason.GIVE_WAY]
    assert gave
    # it acts before the box of main closes (12 s), and the car moves on
    assert res.step_infos[gave[0]].t < 12.0

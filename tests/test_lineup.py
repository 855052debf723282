"""The line-up rule (tunnelqp.world.lineup): a car meets the gap the detour rule opened on the
gap's axis.

``bicycle_slot_uturn`` (narrow/bicycle/1701): a wall across the way with a 0.8 m gap (0.3 m
after the robot-radius dilation), closed in F^rho at rho0 = 0.3 and open at the car's detour
floor rho0/2.  Without the floor the car goes round the 8 m wall piece (23.8 m, frozen clock);
with the floor and without the line-up it met the wall beside the gap heading along it and
timed out (docs/design/world.md §9, thirteenth session); with both it drives through the gap.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import shapely

import tunnelqp
from tunnelqp.simulation import simulate
from tunnelqp.world import WorldCache, modify_workspace
from tunnelqp.world.detour import CAR_FLOOR
from tunnelqp.world.lineup import LINE_UP, REACH, gaps_on_route
from tunnelqp.world.route import separated

SCENES = Path(__file__).parent / "scenes" / "liveness"


def _scene():
    sc = tunnelqp.load_scenario(SCENES / "bicycle_slot_uturn.yaml")
    polys = np.array([o.dilate(sc.robot.radius).at(0.0) for o in sc.obstacles], dtype=object)
    return sc, polys


def _gap(polys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The gap between wall0_0 and wall0_1 (the scene's last two obstacles): the centre of
    the shortest segment between them and the unit normal of that segment towards the goal."""
    a, b = np.asarray(shapely.shortest_line(polys[2], polys[3]).coords)
    n = np.array([-(b - a)[1], (b - a)[0]]) / np.hypot(*(b - a))
    return 0.5 * (a + b), n if n[0] > 0 else -n


def test_the_gap_on_a_route_and_its_axis() -> None:
    """A route through the gap finds it: centre on the segment between the two wall pieces,
    axis across the wall, oriented along the route; a route from inside a slot whose two
    blocks close at rho_c does not count the slot; a passed gap is skipped."""
    _, polys = _scene()
    c, n = _gap(polys)
    closed = np.array([p.buffer(0.3) for p in polys], dtype=object)
    opened = np.array([p.buffer(0.15) for p in polys], dtype=object)
    route = np.array([c - 2.0 * n, c, c + 2.0 * n])
    (centre, axis), = gaps_on_route(route, closed, opened, [])
    assert np.hypot(*(centre - c)) < 0.02
    assert float(np.dot(axis, n)) == pytest.approx(1.0, abs=1e-3)
    (_, back), = gaps_on_route(route[::-1], closed, opened, [])
    assert float(np.dot(back, n)) == pytest.approx(-1.0, abs=1e-3)
    assert gaps_on_route(route, closed, opened, [c]) == []
    # from the slot's axis (between slot_left and slot_right) out into the open
    mid = 0.5 * (np.asarray(polys[0].centroid.coords[0]) + np.asarray(polys[1].centroid.coords[0]))
    assert shapely.contains(closed[0], shapely.Point(mid)) and shapely.contains(
        closed[1], shapely.Point(mid))
    assert gaps_on_route(np.array([mid, mid + np.array([0.0, 1.5])]), closed, opened, []) == []


def test_the_line_up_goal_is_certified_and_on_the_axis() -> None:
    """Before the gap, the car's world (detour floor rho0/2 with the line-up) plans to a point
    on the gap's axis LINE_UP[0] before it, at the clearance the detour rule opened the gap
    at: free in F^rho and joined to r0 in it (Algorithm 1 stops at that rho for the pair), the
    world a waypoint world; without the line-up the same world plans to the goal itself."""
    sc, polys = _scene()
    c, n = _gap(polys)
    p = np.array([2.5, 1.0])
    kw = {"budget": 1.0, "detour_ratio": 1.2, "detour_floor": CAR_FLOOR,
          "approach_reach": 1.0}
    w = modify_workspace(polys, p, sc.goal, cache=WorldCache(), detour_lineup=True, **kw)
    assert w.rho == pytest.approx(0.15) and w.waypoint
    assert np.hypot(*(w.rg - (c - LINE_UP[0] * n))) < 0.05
    dil = np.array(w.dilated, dtype=object)
    assert not shapely.intersects(dil, shapely.Point(w.rg)).any()
    assert not separated(dil, w.r0, w.rg)
    plain = modify_workspace(polys, p, sc.goal, cache=WorldCache(), detour_lineup=False, **kw)
    assert plain.rho == pytest.approx(0.15) and not plain.waypoint
    assert np.hypot(*(plain.rg - sc.goal)) < 1e-9


def test_the_car_drives_through_the_gap_it_lined_up_with() -> None:
    """bicycle_slot_uturn, the controller's defaults (frozen clock): reached through the gap
    (never beyond the far end of the upper wall piece, y < 4; 14.3 m) where the way round
    took 23.8 m, no collision, no contact in the re-check, and the car passed the line-up
    point."""
    sc, polys = _scene()
    c, n = _gap(polys)
    ctrl = tunnelqp.TunnelController(sc.robot,
                                     sc.controller_params().replace(budget_clock="frozen"))
    res = simulate(sc, ctrl, goal_tol=0.05, record_obstacles=True)
    assert res.reached and not res.collisions and not res.recheck()
    pos = np.asarray(res.positions)
    assert pos[:, 1].max() < 4.0
    assert float(np.hypot(*np.diff(pos, axis=0).T).sum()) < 16.0
    assert min(np.hypot(*(pos - (c - d * n)).T).min() for d in LINE_UP) < REACH + 0.1

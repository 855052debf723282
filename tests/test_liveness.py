"""Liveness: regression scenes of the mechanisms that froze the robot where a way exists.

Each scene in tests/scenes/liveness/ failed before the liveness remedies (the robot stood for
the rest of the run, or passed the goal and came back); see docs/design/liveness.md.  Every
run is also checked for collisions by the simulator and by the independent re-check.
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import shapely

import tunnelqp
from tunnelqp.arrival import ARRIVAL_TURN, CarArrival, arrival_speed, goal_arc
from tunnelqp.campaign.episodes import fallback_reason
from tunnelqp.controller import StepStatus
from tunnelqp.escape import (
    LOCK_TOL,
    EscapeKind,
    EscapeReason,
    approach_step,
    back_step,
    capture_step,
    escape_input,
    pursue_step,
    realign_input,
    step_certified,
    turn_step,
)
from tunnelqp.path import integrate_path
from tunnelqp.simulation import simulate
from tunnelqp.stall import StallCause, StallMonitor, StepKind
from tunnelqp.turn import (
    SLOT_KEEP,
    TURN_LEG,
    TURN_LEG_MAX,
    TURN_SPEED,
    TURN_SPEED_FORWARD,
    MultipointTurn,
    arc_curvature,
)
from tunnelqp.world import modify_workspace
from tunnelqp.world.route import (
    STUB_FRACTION,
    VISIBILITY_TOLERANCE,
    ShrunkObstacles,
    route_waypoint,
    separated,
)
from tunnelqp.world.workspace import GOAL_REACH, P0_FRACTION, thin_at

SCENES = Path(__file__).parent / "scenes" / "liveness"
#: the budget clock that never advances (tunnelqp.clock): a loaded test machine turns no step
#: into a budget fallback, so a scene's outcome is the remedies', not the machine's
BUDGETS = {"budget_clock": "frozen"}
GOAL_TOL = 0.05


def _run(name: str, settle: float = 0.0, keep_infos: bool = False, **overrides):
    sc = tunnelqp.load_scenario(SCENES / f"{name}.yaml")
    ctrl = tunnelqp.TunnelController(sc.robot, sc.controller_params().replace(**BUDGETS,
                                                                               **overrides))
    res = simulate(sc, ctrl, goal_tol=GOAL_TOL, record_obstacles=True, settle=settle,
                   keep_infos=keep_infos)
    assert not res.collisions, res.collisions
    assert not res.recheck()
    return res


def _reached_by(name: str, reason: EscapeReason, **overrides) -> tunnelqp.Robot:
    """Run scene ``name``: it reaches its goal with at least one escape step for ``reason``;
    the scene's robot (for tests of the rule on the turn itself)."""
    res = _run(name, keep_infos=True, **overrides)
    assert res.reached, (res.status, res.positions[-1])
    assert reason in [i.stages["escape"].reason for i in res.step_infos if "escape" in i.stages]
    return tunnelqp.load_scenario(SCENES / f"{name}.yaml").robot


@pytest.mark.parametrize("name", ["edge_omni", "edge_unicycle", "below_rho_min",
                                  "bicycle_cold_start", "door_narrow", "corner_trap",
                                  "goal_beside_obstacle", "bicycle_slot_turn",
                                  "bicycle_clutter_turn", "bicycle_slot_uturn", "hairpin_pocket",
                                  "hairpin_u_turn", "small_tunnel_creep", "goal_in_gap",
                                  "turn_livelock", "slot_sliver_omni",
                                  "slot_sliver_unicycle", "bicycle_goal_capture",
                                  "bicycle_wheel_at_lock"])
def test_regression_scene_reached(name: str) -> None:
    res = _run(name)
    assert res.reached, (name, res.status, res.positions[-1])


def test_doorway_narrower_than_two_rho_lowers_the_clearance() -> None:
    """At rho0 the doorway is closed in F^rho (r0 inside the room, rg outside): the clearance
    is halved until they are connected, and the robot passes at that clearance."""
    sc = tunnelqp.load_scenario(SCENES / "door_narrow.yaml")
    polys = np.array([o.dilate(sc.robot.radius).at(0.0) for o in sc.obstacles], dtype=object)
    w = modify_workspace(polys, sc.x0[:2], sc.goal, budget=1.0)
    # the doorway is 0.65 - 2 * 0.25 = 0.15 m wide after the robot-radius dilation: closed at
    # 2 rho >= 0.15 (the dilation is conservative), open at the next halving, 0.3 / 8
    assert w.rho == pytest.approx(0.3 / 8)
    assert not separated(np.array(w.dilated, dtype=object), w.r0, w.rg)
    up = np.array([o.buffer(2 * w.rho) for o in polys], dtype=object)
    assert separated(up, w.r0, w.rg)
    res = _run("door_narrow", keep_infos=True)
    assert res.reached
    assert min(i.rho for i in res.step_infos) < 0.15


def test_goal_in_a_gap_lowers_the_clearance_until_the_tunnel_reaches_it() -> None:
    """A goal between a wall and a circle closer than 2 rho0 (goal_in_gap): at rho0 r^g is
    projected out of the gap, farther than the tunnel about it reaches; the clearance is
    halved until the goal is within GOAL_REACH f rho of r^g.  A goal in the open, or one that
    no admissible clearance frees, keeps rho0."""
    sc = tunnelqp.load_scenario(SCENES / "goal_in_gap.yaml")
    polys = np.array([o.dilate(sc.robot.radius).at(0.0) for o in sc.obstacles], dtype=object)
    w = modify_workspace(polys, sc.x0[:2], sc.goal, budget=1.0)
    assert w.rho < 0.3
    assert np.hypot(*(w.rg - sc.goal)) <= GOAL_REACH * P0_FRACTION * w.rho
    up = modify_workspace(polys, sc.x0[:2], sc.goal, rho0=2 * w.rho, rho_min=2 * w.rho,
                          budget=1.0)  # the next larger clearance only: out of reach there
    assert np.hypot(*(up.rg - sc.goal)) > GOAL_REACH * P0_FRACTION * up.rho
    assert modify_workspace(polys, sc.x0[:2], [6.0, 2.0], budget=1.0).rho == 0.3
    wall = polys[0]  # a goal 1 mm from the wall: no clearance >= rho_min frees it
    near = np.array([4.0, wall.bounds[3] + 1e-3])
    assert modify_workspace(polys, sc.x0[:2], near, budget=1.0).rho == 0.3
    res = _run("goal_in_gap", keep_infos=True)
    assert res.reached
    assert not any("escape" in i.stages for i in res.step_infos)


def test_route_waypoint_in_a_fallback_world() -> None:
    """Walls joined into one closed building: no disjoint star world; the fallback world's
    goal is a waypoint of F^rho seen from r0, towards the doorway, not the goal behind the
    wall, and the controller does not apply its arrival cost there."""
    sc = tunnelqp.load_scenario(SCENES / "corner_trap.yaml")
    polys = np.array([o.dilate(sc.robot.radius).at(0.0) for o in sc.obstacles], dtype=object)
    w = modify_workspace(polys, sc.x0[:2], sc.goal, budget=1.0)
    assert w.status == "fallback" and w.waypoint
    dil = np.array(w.dilated, dtype=object)
    seg = shapely.LineString([w.r0, w.rg])
    # seen from r0: the segment enters O^rho by less than the tolerance left to the field
    core = shapely.buffer(dil, -VISIBILITY_TOLERANCE * w.rho, join_style="mitre")
    assert not shapely.intersects(core, seg).any()
    assert float(shapely.distance(dil, shapely.Point(w.rg)).min()) > 0.0
    assert w.rg[1] > sc.x0[1] + 0.5  # up, towards the doorway at the top of the middle wall
    assert shapely.intersects(dil, shapely.LineString([w.r0, sc.goal])).any()  # goal hidden


def test_kept_route_is_searched_again_when_its_next_corner_is_hidden() -> None:
    """A route kept from an earlier r0 rounds a door jamb's end on its offset; a robot that
    cut the corner (r0 on the jamb's rounded end in F^rho, below it) sees the route's next
    corner no more.  Reused, the route's visible stub is a waypoint a few cm from r0 (the
    field's path ends at the robot: a hold); with a search allowed the route is searched
    again and its waypoint lies along the jamb's boundary, a tenth of a metre and more ahead.
    Without a search (a budget fallback) the reuse stays what it was, and so it does when most
    of the first leg is still seen (STUB_FRACTION)."""
    rho = 0.075
    jamb = shapely.box(-0.05, 0.0, 0.05, 3.0)  # its end at y = 0
    dil = np.array([jamb.buffer(0.25 + rho)], dtype=object)
    rg = np.array([-1.0, 1.5])  # behind the jamb
    _, route = route_waypoint(dil, np.array([1.2, -0.6]), rg, rho)
    a = np.radians(-60.0)
    r0 = np.array([0.05, 0.0]) + (0.25 + rho + 1e-4) * np.array([np.cos(a), np.sin(a)])
    seen = ShrunkObstacles(dil, rho)
    assert not seen.misses(shapely.LineString([r0, route[1]]))  # the next corner is hidden
    stub, _ = route_waypoint(dil, r0, rg, rho, route, search=False)
    assert np.hypot(*(stub - r0)) < 0.05
    wp, fresh = route_waypoint(dil, r0, rg, rho, route)
    assert np.hypot(*(wp - r0)) > 0.2
    assert seen.misses(shapely.LineString([r0, wp]))
    assert np.array_equal(fresh[0], r0) and np.array_equal(fresh[-1], rg)
    # a first leg hidden only near its corner (a small obstacle beside its end) is no stub:
    # the kept route stays, as without a search
    far = np.array([1.0, -0.7])
    corner = route[1]
    block = shapely.Point(far + 0.9 * (corner - far)).buffer(0.05)
    dil2 = np.array([dil[0], block], dtype=object)
    kept, again = route_waypoint(dil2, far, rg, rho, route)
    assert STUB_FRACTION * np.hypot(*(corner - far)) < np.hypot(*(kept - far)) \
        < np.hypot(*(corner - far))
    assert np.array_equal(again[1], corner)
    assert np.array_equal(kept, route_waypoint(dil2, far, rg, rho, route, search=False)[0])


def test_car_through_a_doorway_it_enters_at_an_angle() -> None:
    """bicycle_door_jamb (rooms/bicycle/209): the car cuts the jamb and used to stand in the
    doorway behind a waypoint at the robot; with the route searched again it reaches the goal."""
    res = _run("bicycle_door_jamb", keep_infos=True)
    assert res.reached, (res.status, res.positions[-1])
    assert any(i.world.waypoint for i in res.step_infos)


def test_car_turns_through_doorways_at_pace() -> None:
    """bicycle_room_turns (rooms/bicycle/5354, mechanism 25): a car that turns at the start
    and at doorways.  With legs of 0.5 m at 0.5 m/s, each started in the way's gear whatever
    the wheel, and swaps towards gears blocked at their lock, it timed out (30 s) 0.61 m from
    the goal, 68 of its 93 turn steps standing; now its legs face the way where the room
    allows it, forward ones at 1 m/s, and it arrives (29.0 s on this code)."""
    res = _run("bicycle_room_turns", keep_infos=True)
    assert res.reached, (res.status, res.positions[-1])
    kinds = [str(i.stages["escape"].status) for i in res.step_infos if "escape" in i.stages]
    assert kinds.count("multipoint_turn") > 0


def test_a_car_that_stood_on_certificate_fallbacks_drives_on_until_the_mpc_certifies() -> None:
    """bicycle_certificate_stand (rooms/bicycle/179 from t = 9 s of a CPU-clock run): past a
    doorway, 0.35 m from the jamb and within 0.3 rad of its way, the MPC's first input failed
    its certificate at every step; the stand-still fallback left the state as it was, no escape
    gained clearance and no turn threshold was met, so the car stood until the timeout (267
    certificate fallbacks in 300 steps).  Now a car that got less than ``TURN_STOOD`` over the
    turn window on certificate fallbacks drives on along its path (a drive-out's pursuit,
    certified on the exact model) until the MPC's input is certified again, and it arrives
    (47.2 s on this code).  On the turn itself: an aligned car that stood, in the open, gets a
    forward step only when the MPC failed, and the exit ends at the first certified MPC input.
    The approach rule (mechanism 34) is off here: with it the car keeps a larger clearance
    before the doorway and arrives without standing on certificate fallbacks (37.2 s against
    47.2 s), so the scene no
    longer exercises this remedy."""
    robot = _reached_by("bicycle_certificate_stand", EscapeReason.UNCERTIFIED,
                        approach_reach=None)
    x = np.array([0.0, 0.0, 0.0, 0.0])

    def poly(s: float) -> np.ndarray:
        return np.array([1.5, 0.0]) * min(s, 3.0) / 3.0

    poly.N = 3.0
    path = SimpleNamespace(poly=poly)
    for failed in (False, True):
        turn = MultipointTurn()
        u = turn.step(robot, 0.2, x, 0.0, [], 0.03, path, 1.5, None, False, lambda s: None,
                      displacement=lambda s: 0.0, failed=failed)
        assert (u is not None) == failed
    assert turn.kind == EscapeKind.DRIVE_OUT and turn.reason == EscapeReason.UNCERTIFIED
    assert u[0] > 0.0 and robot.state_in_bounds(robot.f(x, u, 0.2))
    x1 = robot.f(x, u, 0.2)
    assert turn.step(robot, 0.2, x1, 0.2, [], 0.03, path, 1.5, None, False, lambda s: None,
                     displacement=lambda s: 0.0, failed=True) is not None
    assert turn.step(robot, 0.2, x1, 0.4, [], 0.03, path, 1.5, None, False, lambda s: None,
                     displacement=lambda s: 0.0, failed=False) is None
    assert not turn.active


def test_a_door_waypoint_inside_the_turning_circle_starts_the_turn() -> None:
    """bicycle_door_inside_turn (rooms/bicycle/74, the rooms doorway mechanism): at its
    doorways the route's waypoint lay 0.2-0.6 m ahead inside the car's turning circle and slid
    along the jamb as the car moved; the MPC drove at the lock after it and crept, and the run
    timed out 1.9 m from the goal.  Now a near waypoint inside the turning circle starts the
    turn at once and the car arrives (23.6 s on this code).  The rule on the turn itself: a
    car that neither creeps nor lacks progress turns for a waypoint 0.42 m away inside its
    turning circle, not for the same point as the goal's way, nor for one outside the circle."""
    robot = _reached_by("bicycle_door_inside_turn", EscapeReason.INSIDE_TURN)
    x = np.array([0.0, 0.0, 0.0, 0.0])
    kmax = robot.max_curvature
    assert arc_curvature(0.0, np.array([0.3, -0.3])) > kmax  # 1/0.3 against 1/0.73
    assert arc_curvature(0.0, np.array([1.0, -0.1])) < kmax
    assert arc_curvature(0.5, np.array([np.cos(0.5), np.sin(0.5)])) == pytest.approx(0.0)

    def straight(end):
        def poly(s: float) -> np.ndarray:
            return np.asarray(end, dtype=float) * min(s, 3.0) / 3.0

        poly.N = 3.0
        return SimpleNamespace(poly=poly), float(np.hypot(*end))

    for end, waypoint, starts in (([0.3, -0.3], True, True), ([0.3, -0.3], False, False),
                                  ([1.0, -0.1], True, False)):
        path, length = straight(end)
        turn = MultipointTurn()
        u = turn.step(robot, 0.2, x, 0.0, [], 0.03, path, length, None, False,
                      lambda s: None, waypoint=waypoint)
        assert (u is not None) == starts, (end, waypoint)
        if starts:
            assert turn.reason == EscapeReason.INSIDE_TURN
            assert robot.state_in_bounds(robot.f(x, u, 0.2))


def test_hairpin_is_cut_and_the_robot_leaves_the_pocket() -> None:
    """The field path into a notch and back (hairpin_pocket) is cut by a clear chord; with
    the paper's field path the robot stands in the notch, with the cut it reaches the goal."""
    res = _run("hairpin_pocket", keep_infos=True)
    assert res.reached
    assert any(i.path.hairpins for i in res.step_infos if i.path is not None)
    stuck = _run("hairpin_pocket", cut_hairpins=False)
    assert not stuck.reached
    assert np.hypot(*(stuck.positions[-1] - stuck.positions[-26])) < 0.01  # stood for 5 s


def _segment_in_tunnel(poly, p: np.ndarray, p1: np.ndarray, e_max: float) -> bool:
    """Dense check, independent of the certificate: every point of [p, p1] within e_max of
    the path polynomial."""
    q = p + np.linspace(0.0, 1.0, 101)[:, None] * (p1 - p)
    r = poly(np.linspace(0.0, poly.N, 4001))
    d = np.sqrt(np.min(np.sum((q[:, None] - r[None]) ** 2, axis=2), axis=1))
    return bool(np.all(d <= e_max + 1e-9))


def test_small_tunnel_creep_moves_where_no_qp_step_is_certified() -> None:
    """In a 2.3 cm tunnel every QP step fails the certificate: the fallback creeps along the
    tunnel by certified steps (the segment in the tunnel, checked again here) instead of
    standing; without it (escape=False) the robot never moves."""
    res = _run("small_tunnel_creep", keep_infos=True)
    assert res.reached
    creeps = [k for k, i in enumerate(res.step_infos)
              if i.mpc is not None and "creep" in i.mpc.detail]
    assert creeps
    for k in creeps:
        i = res.step_infos[k]
        assert _segment_in_tunnel(i.path.poly, res.positions[k], res.positions[k + 1], i.e_max)
    stuck = _run("small_tunnel_creep", escape=False)
    assert not stuck.reached and np.allclose(stuck.positions, stuck.positions[0])


@pytest.mark.parametrize("name", ["slot_sliver_omni", "slot_sliver_unicycle"])
def test_slot_sliver_is_passed_over_for_a_wider_channel(name: str) -> None:
    """At the start in the slot, Algorithm 1's clearance (0.15) leaves a free channel of F^rho
    under 2.5 mm wide: the field crosses it, and one chunk of the path integration (64
    attempts: a deterministic amount of work) advances a few centimetres at most.  The sliver
    rule takes 0.075 (a 15 cm channel), where the same chunk reaches s = N; the closed loop
    then reaches the goal (test_regression_scene_reached)."""
    sc = tunnelqp.load_scenario(SCENES / f"{name}.yaml")
    polys = np.array([o.dilate(sc.robot.radius).at(0.0) for o in sc.obstacles], dtype=object)
    p = sc.x0[:2]
    dp_max = sc.robot.dp_max(sc.dt)
    got = {}
    for kappa in (0.0, None):
        kw = {} if kappa is None else {"sliver_fraction": kappa}
        w = modify_workspace(polys, p, sc.goal, budget=1.0, **kw)
        dil = np.array(w.dilated, dtype=object)
        near = np.sort(shapely.distance(dil, shapely.Point(w.r0)))[:2]
        _, pts, status = integrate_path(w, w.r0, w.rg, dp_max=dp_max, N=5, budget=1e-9)
        got[kappa] = (w.rho, thin_at(dil, w.r0, w.rho), near.sum(),
                      float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()), status)
    rho, thin, channel, length, status = got[0.0]
    assert rho == pytest.approx(0.15) and thin and channel < 2.5e-3
    assert status == "truncated" and length < 0.1
    rho, thin, channel, length, status = got[None]
    assert rho == pytest.approx(0.075) and not thin and channel > 0.15
    assert status == "complete" and length == pytest.approx(5 * dp_max)


def test_bicycle_goal_beside_is_approached_and_kept() -> None:
    """A car at rest beside its goal (inside its turning circle) turns to it on the spot
    (multi-point turn), arrives and stays (the stay asserts it does not pass the goal once
    there; the manoeuvre itself goes back and forth beside it)."""
    res = _run("bicycle_goal_beside", settle=3.0)
    assert res.reached
    k = round(res.time_to_goal / res.dt)
    assert np.all(np.linalg.norm(res.positions[k:] - res.goal, axis=1) <= GOAL_TOL)
    turned = [i for i in res.infos
              if i["statuses"].get("escape", "").split(":")[0] == EscapeKind.MULTIPOINT_TURN]
    assert turned  # the manoeuvre, not luck, brought it there


def test_no_turn_leg_past_a_goal_on_the_cars_line() -> None:
    """A car 6 cm from its goal, 0.8 rad off its heading but 4.3 cm from its heading line
    (bicycle_goal_on_line): the multi-point turn's first leg (>= TURN_LEG_MIN) drove it past
    the goal and it came back only after 13.6 s; with the arrival radius as the turn's reach
    no turn runs and the MPC creeps to the goal.  The rule itself: a turn that would start
    (creeping, facing away) does not within reach, and does beyond it."""
    sc = tunnelqp.load_scenario(SCENES / "bicycle_goal_on_line.yaml")
    robot, x, goal = sc.robot, sc.x0, sc.goal
    on, off = MultipointTurn(), MultipointTurn()
    # a goal approach (the path ends at the goal: the way is the goal itself), the MPC
    # creeping, no progress; no obstacles
    args = (robot, 0.2, x, 0.0, [], 0.03, None, 0.06, goal, True, lambda s: 0.0)
    assert off.step(*args) is not None  # the turn starts without the rule
    assert on.step(*args, goal_radius=0.05) is None and not on.active
    assert MultipointTurn().step(*args, goal_radius=0.04) is not None  # 4.3 cm: beyond 4 cm
    res = _run("bicycle_goal_on_line", keep_infos=True)
    assert res.reached and res.time_to_goal <= 1.0, (res.status, res.positions[-1])
    assert not any("escape" in i.stages for i in res.step_infos)


def test_bicycle_arrival_overshoot_and_stay() -> None:
    """A car driving 4 m to a goal beside its heading stops at it: the overshoot along the
    approach is at most the goal tolerance, and once arrived it stays within the arrival
    margin with no manoeuvre.  Before the arrival hysteresis it drifted 1 mm past goal_radius
    after arriving, started a multi-point turn there and reversed 0.17 m off the goal."""
    res = _run("bicycle_arrival", settle=3.0)
    assert res.reached
    P, k = res.positions, round(res.time_to_goal / res.dt)
    approach = (res.goal - P[0]) / np.linalg.norm(res.goal - P[0])
    assert float(np.max((P - res.goal) @ approach)) <= GOAL_TOL
    mon = StallMonitor(res.dt)  # the controller's radius and margin
    assert np.all(np.linalg.norm(P[k:] - res.goal, axis=1)
                  <= mon.goal_radius + mon.arrival_margin)
    held = f"{EscapeKind.HELD}: {EscapeReason.ARRIVED}"  # it stands: no manoeuvre
    assert all(i["statuses"].get("escape", held) == held for i in res.infos[k:])


def test_bicycle_turns_across_a_slot_barely_wider_than_itself() -> None:
    """A car standing across a slot 22 cm from either wall (after the radius dilation) turns
    100 degrees to leave it.  The turn keeps (1 - f) rho0 from the walls, not rho (0.15 here),
    which left legs of 2.5 cm and the car in the slot for the whole run.  Every substitute step
    says why in the campaign's fallback reasons (none "unspecified")."""
    res = _run("bicycle_slot_across", keep_infos=True)
    assert res.reached, (res.status, res.positions[-1])
    fallbacks = [i for i in res.step_infos if i.fallback]
    reasons = {fallback_reason(i.statuses) for i in fallbacks}
    assert "unspecified" not in reasons, reasons
    assert "escape: multipoint_turn (mpc creeping, facing away)" in reasons, reasons
    turn = [i for i in fallbacks if "escape" in i.stages
            and i.stages["escape"].status is EscapeKind.MULTIPOINT_TURN]
    assert turn and all(i.stages["escape"].reason in (EscapeReason.CREEPING,
                                                      EscapeReason.NO_PROGRESS) for i in turn)
    # the legs use the slot: some drive steps are longer than the 2.5 cm creep of before
    steps = np.linalg.norm(np.diff(res.positions, axis=0), axis=1)
    k = [round(i.t / res.dt) for i in turn]
    assert float(np.max(steps[k])) > 0.05


def test_fallback_reason_names_the_stage_that_made_the_substitute() -> None:
    """A campaign row counts fallback steps by the stage that replaced the MPC's input: a
    failed stage first, then the controller's escape (with why), a fallback world last."""
    cluster = "fallback: no admissible kernel for cluster [3, 4]"
    turn = f"{EscapeKind.MULTIPOINT_TURN}: {EscapeReason.CREEPING}"
    assert fallback_reason({"workspace": cluster, "path": "complete (buffered)",
                            "mpc": "optimal", "escape": turn}) == \
        "escape: multipoint_turn (mpc creeping, facing away)"
    assert fallback_reason({"workspace": "complete", "path": "complete",
                            "mpc": "fallback: certificate",
                            "escape": f"moved: {EscapeReason.MPC_FALLBACK}"}) == \
        "mpc: fallback (certificate)"
    assert fallback_reason({"workspace": "robot_in_collision: 0.002 m from obstacles[1]",
                            "escape": f"moved: {EscapeReason.LAST_RESORT}"}) == \
        "workspace: robot_in_collision"
    assert fallback_reason({"workspace": cluster, "path": "fallback: path meets a "
                            "rho-dilated obstacle"}) == \
        "path: fallback (path meets a rho-dilated obstacle)"
    assert fallback_reason({"workspace": "fallback: budget", "mpc": "optimal"}) == \
        "workspace: fallback (budget)"
    assert fallback_reason({"workspace": "complete", "mpc": "optimal"}) == "unspecified"


def test_arrival_stops_at_the_goal_and_stays() -> None:
    res = _run("arrival_unicycle", settle=3.0)
    assert res.reached
    k = round(res.time_to_goal / res.dt)
    d = np.linalg.norm(res.positions - res.goal, axis=1)
    # never beyond the goal along the approach by more than the tolerance, and it stays
    approach = res.goal - res.positions[0]
    approach /= np.linalg.norm(approach)
    assert float(np.max((res.positions - res.goal) @ approach)) <= GOAL_TOL
    assert np.all(d[k:] <= GOAL_TOL), d[k:]


def test_arrival_beside_a_star_obstacle_takes_the_goal_chord() -> None:
    """Beside a large star obstacle the field path passes the goal 0.3 m beside it and turns
    back to it, longer than the horizon, so no arrival cost applied: the unicycle followed it
    at 1.2 m/s past the goal and drove 0.07 m away from it again before it returned (0.18 m
    beyond it along the approach; 17.4 s).  With the goal chord (clear, shorter than the
    horizon) the path ends at the goal and the robot arrives without driving away from it.
    The detour rule is off: with it the robot takes a shorter way (a gap closed at rho0) on
    which the path does not pass the goal (12.2 s with or without the chord)."""
    res = _run("arrival_goal_chord", settle=3.0, detour_ratio=None)
    assert res.reached
    d = np.linalg.norm(res.positions - res.goal, axis=1)
    d = d[int(np.flatnonzero(d <= 0.5)[0]):]
    assert float(np.max(d - np.minimum.accumulate(d))) <= GOAL_TOL  # no pass-and-return
    off = _run("arrival_goal_chord", goal_chord=False, detour_ratio=None)  # the paper's path
    assert res.time_to_goal < off.time_to_goal


def test_stall_reported_when_the_escape_is_off() -> None:
    """Without the escape the tunnel-edge deadlock stays, and StepInfo says so."""
    sc = tunnelqp.load_scenario(SCENES / "edge_omni.yaml")
    ctrl = tunnelqp.TunnelController(sc.robot, sc.controller_params().replace(
        **BUDGETS, escape=False))
    res = simulate(sc, ctrl, duration=6.0, keep_infos=True)
    assert not res.reached
    assert np.allclose(res.positions, res.positions[0])
    last = res.step_infos[-1]
    assert last.stalled and last.stall is StallCause.FALLBACK
    assert res.infos[-1]["stalled"] and res.infos[-1]["stall"] == "fallback"
    assert not res.step_infos[0].stalled  # a window of 5 s must pass first


def test_stall_monitor_hold_and_causes() -> None:
    mon = StallMonitor(dt=0.2, window=1.0, distance=0.1)
    p = np.zeros(2)
    causes = [mon.update(p, 3.0, 1.5, StepKind.MPC) for _ in range(6)]
    assert causes[:5] == [None] * 5 and causes[5] is StallCause.STANDSTILL_OPTIMAL
    mon.reset()
    # a blocked way (short path: an obstacle in the way) is a hold, not a stall
    assert all(mon.update(p, 3.0, 0.01, StepKind.MPC) is None for _ in range(10))
    mon.reset()
    assert [mon.update(p, 3.0, 1.5, StepKind.TOO_CLOSE) for _ in range(6)][-1] \
        is StallCause.TOO_CLOSE
    mon.reset()
    out = [mon.update(p + np.array([0.004 * k, 0.0]), 3.0, 1.5, StepKind.MPC) for k in range(6)]
    assert out[-1] is StallCause.CREEPING
    mon.reset()
    assert [mon.update(p, 0.01, 1.5, StepKind.MPC) for _ in range(6)][-1] is None  # at goal


def test_goal_progress_is_measured_on_the_goal_distance() -> None:
    """goal_progress is how much closer the goal came over the window, whatever the reference
    path's length (capped by the horizon, constant while the robot drives on: read as the
    progress it made a moving car "stuck" and started multi-point turns far from the goal)."""
    mon = StallMonitor(dt=0.2, window=5.0)
    p = np.zeros(2)
    for k in range(16):  # 3 s driving towards the goal at 0.5 m/s, a horizon-capped path
        mon.update(np.array([0.1 * k, 0.0]), 10.0 - 0.1 * k, 1.5, StepKind.MPC)
    assert mon.goal_progress(3.0) == pytest.approx(1.5)
    assert mon.goal_progress(1.0) == pytest.approx(0.5)
    assert mon.path_progress(3.0) == 0.0  # the path length, which the turn's trigger reads
    mon.reset()
    for k in range(16):  # standing while the path shrinks (the field ends at the robot)
        mon.update(p, 10.0, 1.5 - 0.09 * k, StepKind.MPC)
    assert mon.goal_progress(3.0) == 0.0
    assert mon.path_progress(3.0) == pytest.approx(1.35)
    assert StallMonitor(dt=0.2).goal_progress(3.0) is None  # the window is not full


def _segment_clear(obstacles, p, p1) -> bool:
    seg = shapely.LineString([p, p1])
    return float(shapely.distance(np.asarray(obstacles, dtype=object), seg).min()) > 0.0


@pytest.mark.parametrize("robot", [tunnelqp.Omnidirectional(0.25), tunnelqp.Unicycle(0.25),
                                   tunnelqp.Bicycle(0.25, v=(-0.5, 1.5))])
def test_escape_input_is_certified_and_gains_clearance(robot) -> None:
    circle = tunnelqp.Circle((0.0, 0.0), 1.0).dilate(robot.radius).at(0.0)
    obstacles = [circle]
    x = robot.initial_state((1.253, 0.0), heading=np.pi / 2)
    pp = shapely.Point(x[:2])
    d0 = float(circle.distance(pp))
    for _ in range(4):  # a robot with a heading may first turn in place
        u = escape_input(robot, x, 0.2, np.array(obstacles, dtype=object))
        assert u is not None
        assert np.all(u >= robot.u_min) and np.all(u <= robot.u_max)
        x1 = robot.f(x, u, 0.2)
        assert robot.state_in_bounds(x1)
        if np.any(x1[:2] != x[:2]):
            assert _segment_clear(obstacles, x[:2], x1[:2])
            assert float(circle.distance(shapely.Point(x1[:2]))) > d0
            return
        x = x1
    pytest.fail("no escape move within four steps")


def test_realign_input_turns_a_car_towards_the_way() -> None:
    robot = tunnelqp.Bicycle(0.25)  # no reverse
    x = robot.initial_state((0.0, 0.0), heading=np.pi / 2)
    wall = shapely.box(-3.0, 1.5, 3.0, 2.0)
    err0 = np.pi / 2
    moves = 0
    for _ in range(6):
        u = realign_input(robot, x, 0.2, np.array([wall], dtype=object), np.array([1.0, 0.0]),
                          min_clearance=0.05)
        if u is None:  # aligned as far as the lookahead shows
            break
        x1 = robot.f(x, u, 0.2)
        moves += bool(np.any(x1[:2] != x[:2]))
        assert robot.state_in_bounds(x1)
        if np.any(x1[:2] != x[:2]):
            assert _segment_clear([wall], x[:2], x1[:2])
            assert float(wall.distance(shapely.Point(x1[:2]))) >= 0.05
        x = x1
    assert moves > 0
    assert abs(float(x[2])) < err0 - 0.1  # turned towards +x


@pytest.mark.parametrize("family", ["rooms", "crowd", "narrow"])
def test_escape_clearance_tests_give_the_full_distance_matrix_answers(family) -> None:
    """The escapes' clearance tests (escape._beyond: GEOS distances only for the pairs whose
    boxes come near) answer as the minimum of the full distance matrix: random segments and
    points among a scene's dilated obstacles, bounds equal to measured distances (the ties),
    zero, and an empty geometry; and escape._min_distance is that minimum itself."""
    from tunnelqp import escape
    from tunnelqp.scenes import random_scene

    sc = random_scene(family, "bicycle", 5)
    obst = np.array([o.dilate(sc.robot.radius).at(0.0) for o in sc.obstacles], dtype=object)
    rng = np.random.default_rng(1)
    box = shapely.bounds(shapely.union_all(obst))
    a = rng.uniform(box[:2], box[2:], (300, 2))
    b = a + rng.normal(0.0, 0.3, (300, 2))
    geoms = np.concatenate([shapely.linestrings(np.stack([a, b], axis=1)), shapely.points(b),
                            [shapely.MultiPoint()]])
    full = shapely.distance(obst[:, None], geoms[None, :]).min(axis=0)
    finite = full[np.isfinite(full)]
    decided = set()
    for bound in (0.0, 0.05, 0.3, *rng.choice(finite, 5)):
        for strict in (True, False):
            got = escape._beyond(obst, geoms, float(bound), strict)
            want = (full > bound) if strict else (full >= bound)
            assert np.array_equal(got, want)
            decided |= set(got.tolist())
    assert decided == {False, True}
    # the minima of the matrix (escape_input's end clearances, phase_distances), bit for bit
    for g in (geoms[:300], geoms[300:600]):
        assert np.array_equal(escape._min_distance(obst, g),
                              shapely.distance(obst[:, None], g[None, :]).min(axis=0))


def test_route_is_reused_from_the_corner_being_rounded() -> None:
    """The route of one step serves the next from the new r0 (no visibility graph), also when
    there is no time for one (``search=False``); without a route there is then no waypoint."""
    sc = tunnelqp.load_scenario(SCENES / "corner_trap.yaml")
    polys = np.array([o.dilate(sc.robot.radius).at(0.0) for o in sc.obstacles], dtype=object)
    w = modify_workspace(polys, sc.x0[:2], sc.goal, budget=1.0)
    dil = np.array(w.dilated, dtype=object)
    rg = w.rg if not w.waypoint else sc.goal
    wp, route = route_waypoint(dil, w.r0, rg, w.rho)
    assert wp is not None and route is not None and np.array_equal(route[-1], rg)
    assert route_waypoint(dil, w.r0, rg, w.rho, None, search=False) == (None, None)
    r1 = w.r0 + 0.5 * (wp - w.r0)  # the robot moved half way to the waypoint
    wp1, route1 = route_waypoint(dil, r1, rg, w.rho, route, search=False)
    assert wp1 is not None and np.array_equal(route1[0], r1)
    assert np.array_equal(route1[1:], route[1:])  # the same corners, from the new r0
    core = shapely.buffer(dil, -VISIBILITY_TOLERANCE * w.rho, join_style="mitre")
    assert not shapely.intersects(core, shapely.LineString([r1, wp1])).any()


def test_turn_step_is_certified_and_turns_a_car_in_a_corridor() -> None:
    """Repeated turn steps (alternating gears as the controller does when a leg is blocked)
    turn a car standing across a 1.4 m corridor by 90 degrees; each moving step keeps the
    state bounds, a segment clear of the walls and the clearance asked for."""
    robot = tunnelqp.Bicycle(0.25, v=(-0.5, 1.5))
    walls = np.array([shapely.box(-5.0, 0.7, 5.0, 1.2), shapely.box(-5.0, -1.2, 5.0, -0.7)],
                     dtype=object)
    x = robot.initial_state((0.0, 0.0), heading=np.pi / 2)
    way = np.array([1.0, 0.0])
    gear, idle, travelled = 1, 0, 0.0
    for _ in range(300):
        if abs(float(x[2])) < 0.2:
            break
        u = turn_step(robot, x, 0.2, walls, way, gear, min_clearance=0.05, speed=0.5)
        if u is None or travelled >= 0.3:
            gear, travelled, idle = -gear, 0.0, idle + (u is None)
            assert idle < 4, "both gears blocked"
            continue
        x1 = robot.f(x, u, 0.2)
        assert robot.state_in_bounds(x1)
        assert np.all(u >= robot.u_min) and np.all(u <= robot.u_max)
        if np.any(x1[:2] != x[:2]):
            idle = 0
            travelled += float(np.hypot(*(x1[:2] - x[:2])))
            assert _segment_clear(walls, x[:2], x1[:2])
            assert float(shapely.distance(walls, shapely.Point(x1[:2])).min()) >= 0.05
        x = x1
    assert abs(float(x[2])) < 0.2, x


@pytest.mark.parametrize("family", ["rooms", "clutter", "narrow"])
def test_connectivity_from_enclosing_components_equals_the_full_union(family: str) -> None:
    """``separated`` forms the union of the components that can enclose either point only
    (Janiszewski); the answer must equal the one of the union of all obstacles, at every rho
    the workspace tries, for free point pairs of seeded scenes (rooms: many pairs split)."""
    from tunnelqp.scenes import random_scene

    rng = np.random.default_rng(7)
    split = 0
    for seed in range(4):
        sc = random_scene(family, "unicycle", seed)
        base = [o.dilate(sc.robot.radius).at(0.0) for o in sc.obstacles]
        for rho in (0.3, 0.15, 0.075):
            dil = np.array([shapely.buffer(g, rho) for g in base], dtype=object)
            U = shapely.union_all(dil)
            box = shapely.bounds(dil)
            lo, hi = box[:, :2].min(axis=0) - 1, box[:, 2:].max(axis=0) + 1
            pts = rng.uniform(lo, hi, size=(60, 2))
            pts = pts[~shapely.contains_xy(U, pts[:, 0], pts[:, 1])]
            faces = [shapely.Polygon(r) for part in shapely.get_parts(U) for r in part.interiors]
            for a, b in zip(pts[::2], pts[1::2], strict=False):
                ref = any(shapely.contains_xy(h, *a) != shapely.contains_xy(h, *b) for h in faces)
                assert separated(dil, a, b) == ref, (family, seed, rho, a, b)
                split += ref
    if family == "rooms":
        assert split > 0  # the scenes exercise the separated case, not only the joined one


def _faces_reference(dil: np.ndarray, a: np.ndarray, b: np.ndarray, faces: list) -> bool:
    return any(shapely.contains_xy(h, *a) != shapely.contains_xy(h, *b) for h in faces)


def test_connectivity_tree_of_convex_obstacles_needs_no_union() -> None:
    """A component of hole-free convex polygons whose intersection graph is a tree encloses
    nothing (Janiszewski), so ``Enclosures`` drops it; ``separated`` must still equal the
    answer of the union of all obstacles, on every family's seeded scenes at several times
    (moving circles bridging walls, rooms whose walls close cycles), dilated as the
    workspace dilates, and on ``corridor`` along its run; and the shortcut must be used."""
    from tunnelqp.geometry.buffer import conservative_buffer
    from tunnelqp.scenes import FAMILIES, random_scene
    from tunnelqp.world.route import Enclosures

    rng = np.random.default_rng(11)
    scenes = [(random_scene(f, "unicycle", seed), (0.0, 3.0, 6.0))
              for f in FAMILIES for seed in range(3)]
    scenes.append((tunnelqp.load_scenario("corridor"), tuple(np.arange(0.0, 7.0, 0.5))))
    trees = split = 0
    for sc, times in scenes:
        for t in times:
            base = np.array([o.dilate(sc.robot.radius).at(t) for o in sc.obstacles],
                            dtype=object)
            for rho in (0.3, 0.15):
                dil = conservative_buffer(base, rho, method="auto")
                enc = Enclosures.of(dil)
                size = np.bincount(enc.comp, minlength=len(enc.closed))
                trees += int(np.sum((size >= 2) & ~enc.closed))
                U = shapely.union_all(dil)
                faces = [shapely.Polygon(r) for part in shapely.get_parts(U)
                         for r in part.interiors]
                box = shapely.bounds(dil)
                lo, hi = box[:, :2].min(axis=0) - 1, box[:, 2:].max(axis=0) + 1
                pts = rng.uniform(lo, hi, size=(40, 2))
                pts = pts[~shapely.contains_xy(U, pts[:, 0], pts[:, 1])]
                for a, b in zip(pts[::2], pts[1::2], strict=False):
                    ref = _faces_reference(dil, a, b, faces)
                    assert separated(dil, a, b) == ref, (sc.name, t, rho, a, b)
                    split += ref
    assert trees > 0 and split > 0  # both the shortcut and the separated case are exercised


def test_turn_step_uses_the_room_left_at_the_end_of_a_leg() -> None:
    """A car 7.5 cm from a wall ahead, wheel at the lock: no drive keeps its whole 3-step
    lookahead 3 cm clear of the wall, but the slowest drive's first step does.  turn_step
    applies that step (the leg uses the room instead of ending early); it is certified."""
    robot = tunnelqp.Bicycle(0.25, v=(-0.5, 1.5))
    wall = np.array([shapely.box(0.075, -1.0, 1.0, 1.0)], dtype=object)
    x = np.array([0.0, 0.0, 0.0, robot.max_steering])
    way = np.array([0.0, 1.0])  # turn counter-clockwise: forward at the +lock
    keep = 0.03
    u = turn_step(robot, x, 0.2, wall, way, gear=1, min_clearance=keep, speed=0.5)
    assert u is not None and u[0] > 0.0
    x1 = robot.f(x, u, 0.2)
    assert robot.state_in_bounds(x1)
    assert _segment_clear(wall, x[:2], x1[:2])
    assert float(shapely.distance(wall, shapely.Point(x1[:2])).min()) >= keep
    # the whole lookahead of that drive would not have kept the clearance
    x3 = robot.f(robot.f(x1, np.array([u[0], 0.0]), 0.2), np.array([u[0], 0.0]), 0.2)
    assert float(shapely.distance(wall, shapely.Point(x3[:2])).min()) < keep


def test_turn_step_does_not_swap_the_steering_for_a_blocked_gear() -> None:
    """A car 2 cm from a wall ahead, its wheel at the reverse gear's lock: the forward gear's
    drive at its own lock is blocked (the first step runs along the heading whatever the
    steering), so turn_step returns None at once instead of a 1.2 s standing swap to that
    lock; the reverse gear, at its lock, drives away from the wall, certified."""
    robot = tunnelqp.Bicycle(0.25, v=(-0.5, 1.5))
    wall = np.array([shapely.box(0.02, -1.0, 1.0, 1.0)], dtype=object)
    x = np.array([0.0, 0.0, 0.0, -robot.max_steering])  # reverse lock of a ccw turn
    way = np.array([0.0, 1.0])
    assert turn_step(robot, x, 0.2, wall, way, gear=1, min_clearance=0.03, speed=1.0) is None
    # without the wall the forward gear swaps standing (v = 0, the steering towards +lock)
    u = turn_step(robot, x, 0.2, wall[:0], way, gear=1, min_clearance=0.03, speed=1.0)
    assert u is not None and u[0] == 0.0 and u[1] > 0.0
    ur = turn_step(robot, x, 0.2, wall, way, gear=-1, min_clearance=0.03, speed=0.5)
    assert ur is not None and ur[0] < 0.0
    x1 = robot.f(x, ur, 0.2)
    assert robot.state_in_bounds(x1) and _segment_clear(wall, x[:2], x1[:2])


def test_turn_legs_are_as_long_as_their_rotation_and_start_in_the_wheels_gear() -> None:
    """Away from a goal approach a leg is R |e| long (between TURN_LEG and TURN_LEG_MAX) and
    forward legs run at TURN_SPEED_FORWARD; a turn starts in the gear whose lock the wheel
    is at, not the way's gear.  A car in the open, the way 1.9 rad to its left (behind its
    lateral line: the way's gear is reverse), its wheel at the forward gear's lock: the turn
    drives forward at once, faster than TURN_SPEED, for a first leg of TURN_LEG_MAX (R |e| =
    1.39 m), where legs of TURN_LEG swapped the steering after 0.5 m."""
    robot = tunnelqp.Bicycle(0.25, v=(-0.5, 1.5))
    x = np.array([0.0, 0.0, 0.0, robot.max_steering])
    way = 50.0 * np.array([np.cos(1.9), np.sin(1.9)])  # far: the chord keeps its direction

    def poly(s: float) -> np.ndarray:
        return way

    poly.N = 3.0
    path = SimpleNamespace(poly=poly)
    turn = MultipointTurn()
    first, legs = None, []
    for k in range(60):
        t = 0.2 * k
        u = turn.step(robot, 0.2, x, t, [], 0.03, path, 2.0, None, True, lambda s: 0.0)
        if u is None:
            break
        first = u if first is None else first
        gear = turn.gear
        turn.applied(robot, 0.2, x, t, u)
        x1 = robot.f(x, u, 0.2)
        if gear == 1 and not legs:
            legs.append(0.0)
        if legs and len(legs) == 1:
            legs[0] += float(np.hypot(*(x1[:2] - x[:2])))
        if turn.gear != gear and legs:
            legs.append(None)  # the first leg ended
        x = x1
    assert first is not None and first[0] > TURN_SPEED  # forward at once: no swap
    assert len(legs) == 2  # the first leg ended with a gear change
    assert TURN_LEG_MAX <= legs[0] < TURN_LEG_MAX + TURN_SPEED_FORWARD * 0.2 + 1e-9


def test_displacement_is_the_farthest_excursion_over_the_window() -> None:
    """StallMonitor.displacement(s): the largest distance from the position s seconds ago
    over the steps since (a car that went 3 cm forward and back has 0.03, not 0); None
    until the window is recorded."""
    m = StallMonitor(0.2, window=5.0)
    for k in range(20):  # a 1 cm excursion early on, then standing at the origin
        assert (m.displacement(3.0) is None) == (k < 16)
        m.update(np.array([0.01 if k in (1, 2) else 0.0, 0.0]), 5.0, 1.0, StepKind.MPC)
    assert m.displacement(3.0) == 0.0  # the last 16 steps (3 s) stood
    for y in (0.01, 0.02, 0.03, 0.0):  # 3 cm forward and back
        m.update(np.array([0.0, y]), 5.0, 1.0, StepKind.MPC)
    assert m.displacement(3.0) == pytest.approx(0.03)
    assert m.displacement(0.2) == pytest.approx(0.03)  # the last two steps: 0.03 -> 0


def test_arrival_has_hysteresis() -> None:
    """Arrived within goal_radius, still arrived up to goal_radius + arrival_margin, not beyond
    it, nor after the goal moved by more than the margin."""
    mon = StallMonitor(dt=0.2, goal_radius=0.05, arrival_margin=0.05)
    g = np.zeros(2)
    assert not mon.arrived(g, 0.07)  # approaching: not yet
    assert mon.arrived(g, 0.04)
    assert mon.arrived(g, 0.07) and mon.arrived(g, 0.1)  # drifted, within the margin
    assert not mon.arrived(g, 0.11)  # displaced beyond it
    assert not mon.arrived(g, 0.07)  # and it has to come within goal_radius again
    assert mon.arrived(g, 0.03)
    assert mon.arrived(np.array([0.04, 0.0]), 0.07)  # the goal moved less than the margin
    assert not mon.arrived(np.array([0.2, 0.0]), 0.07)  # a new goal
    mon.reset()
    assert not mon.arrived(g, 0.07)


def test_arrived_car_displaced_within_the_margin_stays() -> None:
    """A car that arrived is displaced 7-9 cm to the side of its goal (past goal_radius, within
    the arrival margin), facing away from it: the controller keeps it arrived (the MPC's own
    input, no multi-point turn driving it off; before the hysteresis every such step started
    one).  Within goal_radius it holds still.  Displaced by 0.3 m it has not arrived and the
    turn runs again."""
    robot = tunnelqp.Bicycle(0.25, v=(-0.5, 1.5))
    ctrl = tunnelqp.TunnelController(robot, tunnelqp.ControllerParams().replace(**BUDGETS),
                                     warmup=False)
    goal, obstacles = np.zeros(2), [shapely.box(2.0, -1.0, 3.0, 1.0)]
    defaults = StallMonitor(0.2)  # the controller's monitor has the default radius and margin
    margin = defaults.goal_radius + defaults.arrival_margin
    steps = []
    for k, pos in enumerate([(0.02, 0.0), (0.0, 0.07), (0.0, 0.09), (-0.01, 0.07), (0.0, 0.3)]):
        x = robot.initial_state(pos, heading=0.0)
        u, info = ctrl.step(x, obstacles, goal, t=0.2 * k)
        steps.append((x, u, info))
    x, u, info = steps[0]  # within goal_radius: held still, certified where it stands
    assert info.stages["escape"].status is EscapeKind.HELD, info.statuses
    assert info.stages["escape"].reason is EscapeReason.ARRIVED
    assert np.array_equal(u, robot.standstill(x)) and info.status is StepStatus.OK
    for x, u, info in steps[1:4]:
        assert float(np.hypot(*x[:2])) <= margin
        assert "escape" not in info.stages, info.statuses
        # the MPC's own input: at most a creep towards the goal
        assert float(np.hypot(*(robot.h(robot.f(x, u, 0.2)) - x[:2]))) < 0.02
    x, u, info = steps[4]
    assert float(np.hypot(*x[:2])) > margin
    assert info.stages["escape"].status is EscapeKind.MULTIPOINT_TURN


def test_arrived_car_holds_still_within_the_goal_tolerance() -> None:
    """narrow/bicycle/19 (bicycle_arrival_stay): the car enters the goal tolerance at 4-5 cm
    with 0.18 m/s left; the MPC carried it on to 5.3 cm and back (not staying within 5 cm).
    Arrived at the path's end it holds still: reached, and within 5 cm for the 3 s after."""
    res = _run("bicycle_arrival_stay", settle=3.0)
    assert res.reached, (res.status, res.positions[-1])
    k = round(res.time_to_goal / res.dt)
    assert len(res.positions) - k >= 15  # the settle ran
    assert np.all(np.linalg.norm(res.positions[k:] - res.goal, axis=1) <= GOAL_TOL)
    assert np.ptp(res.positions[k:], axis=0).max() == 0.0  # held still, not drifting back
    held = f"{EscapeKind.HELD}: {EscapeReason.ARRIVED}"
    assert all(i["statuses"]["escape"] == held for i in res.infos[k:])


def test_capture_step_lands_a_car_on_its_goal_and_is_certified() -> None:
    """One straight step (forward or reverse) onto a goal 3 cm beside the heading line ends
    within the capture radius; a goal 6 cm beside it, beyond the speed bounds, or behind a
    wall on the segment gives None."""
    robot = tunnelqp.Bicycle(0.25, v=(-0.5, 1.5))
    x = np.array([0.0, 0.0, 0.3, 0.6])
    c, s = np.cos(0.3), np.sin(0.3)
    none = np.empty(0, dtype=object)
    for along in (0.2, -0.08):
        goal = np.array([along * c - 0.03 * s, along * s + 0.03 * c])
        u = capture_step(robot, x, 0.2, none, goal, 0.04)
        assert u is not None and np.sign(u[0]) == np.sign(along) and u[1] == 0.0
        x1 = robot.f(x, u, 0.2)
        assert robot.state_in_bounds(x1)
        assert np.hypot(*(x1[:2] - goal)) < 0.04
    beside = np.array([0.2 * c - 0.06 * s, 0.2 * s + 0.06 * c])
    assert capture_step(robot, x, 0.2, none, beside, 0.04) is None
    assert capture_step(robot, x, 0.2, none, np.array([0.4 * c, 0.4 * s]), 0.04) is None  # 2 m/s
    wall = np.array([shapely.box(0.1, -1.0, 0.12, 1.0)], dtype=object)
    assert capture_step(robot, x, 0.2, wall, np.array([0.2 * c, 0.2 * s]), 0.04) is None


def test_step_certified_asks_the_segment_the_end_and_the_bounds() -> None:
    """The substitute step's certificate: a step whose segment jumps a thin wall (both ends
    outside it) fails, as does one ending nearer than the clearance asked or leaving the
    steering bounds; a stand-still next to the wall passes, a clear step passes."""
    robot = tunnelqp.Bicycle(0.25, v=(-0.5, 1.5))
    x = np.array([0.0, 0.0, 0.0, 0.0])
    wall = np.array([shapely.box(0.1, -1.0, 0.11, 1.0)], dtype=object)
    fast = np.array([1.0, 0.0])  # 0.2 m in a step: from x = 0 over the wall to x = 0.2
    assert robot.h(robot.f(x, fast, 0.2))[0] > 0.11
    assert not step_certified(robot, x, fast, 0.2, wall, 0.0)
    slow = np.array([0.25, 0.0])  # ends at x = 0.05, 5 cm before the wall
    assert step_certified(robot, x, slow, 0.2, wall, 0.04)
    assert not step_certified(robot, x, slow, 0.2, wall, 0.06)
    lock = float(robot.max_steering)
    at_lock = np.array([0.0, 0.0, 0.0, lock])
    assert not step_certified(robot, at_lock, np.array([0.0, float(robot.u_max[1])]), 0.2,
                              wall, 0.0)
    assert step_certified(robot, at_lock, np.array([0.0, float(robot.u_min[1])]), 0.2,
                          wall, 1.0)  # standing: the position is kept exactly
    assert step_certified(robot, x, np.array([-0.5, 0.0]), 0.2, wall, 0.1)


def _overshoot(P: np.ndarray, goal: np.ndarray) -> float:
    """Pass and return: the largest rise of the distance to the goal above its least value
    so far, from the first position within 0.5 m of the goal (scripts/bench_liveness.py)."""
    d = np.linalg.norm(P - goal, axis=1)
    d = d[int(np.flatnonzero(d <= 0.5)[0]):]
    return float(np.max(d - np.minimum.accumulate(d)))


def test_bicycle_arrival_on_the_goal_arc() -> None:
    """clutter/bicycle/6 (bicycle_arrival_arc): the field path passes the goal, so the MPC
    (no arrival cost: the path does not end at the goal) brought the car into its last metre
    at 1.3 m/s and left it 0.28 m beside the goal, inside its turning circle; a multi-point
    turn drove it 0.45 m off and back (overshoot 0.446 m, arrival at 26.0 s).  Within 1.5 m
    the goal lay on a clear arc tangent to the car's heading: the car drives that arc,
    slowing as sqrt(2 a d), lands on the goal with no pass and return, and stays."""
    res = _run("bicycle_arrival_arc", settle=3.0)
    # before the pass and return 26.0 s; the arc 21.8 s, 25.2 s since the swap drives its
    # second half (mechanism 37: its first turn drives while the wheel reaches the lock, and
    # the turns that follow differ; the arc's arrival below is unchanged), 29.4 s since the
    # turns before the arc are searched plans (mechanism 40); the overshoot below is what
    # tells the pass and return
    assert res.reached and res.time_to_goal < 30.0, (res.status, res.time_to_goal)
    assert _overshoot(res.positions, res.goal) <= GOAL_TOL
    k = round(res.time_to_goal / res.dt)
    assert np.all(np.linalg.norm(res.positions[k:] - res.goal, axis=1) <= GOAL_TOL)
    kinds = [i["statuses"].get("escape", "").split(":")[0] for i in res.infos[:k]]
    assert EscapeKind.ARRIVAL in kinds  # the arc, not luck, brought it there
    assert EscapeKind.MULTIPOINT_TURN not in kinds[-10:]  # no turn in its last 2 s


def test_goal_arc_is_the_circle_tangent_to_the_heading_through_the_goal() -> None:
    """The arc's points lie on the circle of curvature 2b/(a^2 + b^2) tangent to the heading,
    equally spaced from the car to the goal; forward for a goal ahead, in reverse behind."""
    robot = tunnelqp.Bicycle(0.25, v=(-0.5, 1.5))
    x = np.array([1.0, -2.0, 0.4, 0.0])
    c, s = np.cos(0.4), np.sin(0.4)
    for a, b in ((1.0, 0.3), (-0.5, 0.2), (0.3, -0.5), (1.2, 0.0)):
        goal = x[:2] + a * np.array([c, s]) + b * np.array([-s, c])
        kappa, P = goal_arc(robot, x, goal)
        assert kappa == pytest.approx(2.0 * b / (a * a + b * b))
        assert np.allclose(P[0], x[:2]) and np.allclose(P[-1], goal)
        steps = np.linalg.norm(np.diff(P, axis=0), axis=1)
        assert np.allclose(steps, steps[0], rtol=1e-6)
        assert np.sign((P[1] - P[0]) @ np.array([c, s])) == np.sign(a)  # gear of the arc
        if kappa != 0.0:  # on the circle: centre 1/kappa to the left of the heading
            centre = x[:2] + np.array([-s, c]) / kappa
            assert np.allclose(np.linalg.norm(P - centre, axis=1), 1.0 / abs(kappa))
    assert goal_arc(tunnelqp.Omnidirectional(0.25), np.zeros(2), np.ones(2)) is None


def test_car_arrival_drives_the_clear_arc_slowing_and_lands_on_the_goal() -> None:
    """A car 1.2 m from its goal, 0.3 m to the side of its heading (on an arc within the
    steering lock) drives that arc with every step certified, no faster than
    sqrt(2 a d) nor than ARRIVAL_TURN of the arc's heading a step, and lands within the goal radius
    on a last step no faster than the arrival speed.  A wall across the arc, a goal beyond
    the range, a goal inside the turning circle, or a robot that turns in place: None."""
    robot = tunnelqp.Bicycle(0.25, v=(-0.5, 1.5))
    goal = np.array([1.2, 0.3])
    x = np.array([0.0, 0.0, 0.0, 0.0])
    none = np.empty(0, dtype=object)
    arrival, speeds = CarArrival(), []
    for _ in range(40):
        d = float(np.hypot(*(x[:2] - goal)))
        u = arrival.step(robot, 0.2, x, 0.0, none, 0.03, goal, 0.05)
        assert u is not None
        assert abs(u[0]) <= arrival_speed(d) + 1e-12
        assert abs(u[0]) * 0.2 * abs(goal_arc(robot, x, goal)[0]) <= ARRIVAL_TURN + 1e-9
        x1 = robot.f(x, u, 0.2)
        assert robot.state_in_bounds(x1)
        x, speeds = x1, [*speeds, u[0]]
        if np.hypot(*(x[:2] - goal)) < 0.05:
            break
    assert np.hypot(*(x[:2] - goal)) < 0.05
    assert max(speeds) > 1.0 and speeds[-1] <= arrival_speed(0.2)  # slowed down to land
    start = np.zeros(4)
    wall = np.array([shapely.box(0.5, -1.0, 0.55, 1.0)], dtype=object)
    assert CarArrival().step(robot, 0.2, start, 0.0, wall, 0.03, goal, 0.05) is None
    assert CarArrival().step(robot, 0.2, start, 0.0, none, 0.03, np.array([1.6, 0.0]),
                             0.05) is None  # beyond ARRIVAL_RANGE
    assert CarArrival().step(robot, 0.2, start, 0.0, none, 0.03, np.array([0.1, 0.3]),
                             0.05) is None  # inside the turning circle: the turn's
    uni = tunnelqp.Unicycle(0.25)
    assert CarArrival().step(uni, 0.2, np.zeros(3), 0.0, none, 0.03, goal, 0.05) is None
    # the capture is bounded by the speed too: 0.2 m straight ahead is 1 m/s
    ahead = np.array([0.2, 0.0])
    assert capture_step(robot, start, 0.2, none, ahead, 0.04) is not None
    assert capture_step(robot, start, 0.2, none, ahead, 0.04, speed=0.5) is None


def test_approach_step_backs_off_from_a_goal_inside_the_turning_circle_then_arcs_in() -> None:
    """A car with its goal 0.1 m to its left (inside the turning circle, radius 0.73 m)
    backs off straight until the arc through the goal is within the steering lock, then
    follows that arc and lands on the goal (capture); every step is within the state bounds.
    A wall behind it blocks the back-off; a goal far to the side is left to the legs."""
    robot = tunnelqp.Bicycle(0.25, v=(-0.5, 1.5))
    goal = np.array([0.0, 0.1])
    x = np.array([0.0, 0.0, 0.0, 0.0])
    none = np.empty(0, dtype=object)
    arc, gears, reached = False, [], False
    for _ in range(60):
        u = capture_step(robot, x, 0.2, none, goal, 0.04)
        if u is None:
            step = approach_step(robot, x, 0.2, none, goal, 0.03, 0.5, arc, 0.5)
            assert step is not None
            u, arc = step
        x = robot.f(x, u, 0.2)
        assert robot.state_in_bounds(x)
        if u[0] != 0.0:
            gears.append(int(np.sign(u[0])))
        if np.hypot(*(x[:2] - goal)) < 0.05:
            reached = True
            break
    assert reached
    assert gears[0] == -1 and gears[-1] == 1  # backed off, then forward onto the goal
    # blocked: a wall right behind the car stops the back-off
    wall = np.array([shapely.box(-0.06, -1.0, -0.05, 1.0)], dtype=object)
    assert approach_step(robot, np.zeros(4), 0.2, wall, goal, 0.03, 0.5, False, 0.5) is None
    # a goal 0.45 m to the side needs a back-off of ~0.9 m: not this manoeuvre (the legs')
    far = np.array([0.0, 0.45])
    assert approach_step(robot, np.zeros(4), 0.2, none, far, 0.03, 0.5, False, 0.5) is None


_SLOT_CAR = tunnelqp.Bicycle(0.25, v=(-0.5, 1.5))
#: a slot's walls 6 cm from its axis (already dilated)
_SLOT_WALLS = np.array([shapely.box(-3.0, 0.06, 3.0, 0.5), shapely.box(-3.0, -0.5, 3.0, -0.06)],
                       dtype=object)


def _drive_along_slot(step, x: np.ndarray, sign: float) -> np.ndarray:
    """15 steps of ``step(robot, x, dt, walls, point, min_clearance, speed)`` towards the axis
    point 0.3 m ahead (``sign`` +1) or behind (-1): each moves in that gear, stays within the
    state bounds, its segment misses the walls and ends at least the clearance asked for from
    them.  Returns the last state."""
    for _ in range(15):
        u = step(_SLOT_CAR, x, 0.2, _SLOT_WALLS, np.array([x[0] + sign * 0.3, 0.0]), 0.01, 0.5)
        assert u is not None and sign * u[0] >= 0.0
        x1 = _SLOT_CAR.f(x, u, 0.2)
        assert _SLOT_CAR.state_in_bounds(x1)
        seg = shapely.LineString([x[:2], x1[:2]])
        assert all(shapely.distance(w, seg) > 0.0 for w in _SLOT_WALLS)
        assert min(shapely.distance(w, shapely.Point(x1[:2])) for w in _SLOT_WALLS) >= 0.01
        x = x1
    return x


def test_back_step_reverses_along_a_slot_and_is_certified() -> None:
    """A car 0.1 rad off the axis of a slot (walls 6 cm from it, already dilated) backs along
    it towards the path point 0.3 m behind: every step is within the state bounds, its segment
    misses the walls and ends at least the clearance asked for from them, and the car
    straightens.  None when the point is ahead, for a car without reverse, or with a wall
    right behind."""
    robot, walls = _SLOT_CAR, _SLOT_WALLS
    x = _drive_along_slot(back_step, np.array([0.5, 0.0, 0.1, 0.0]), -1.0)
    assert x[0] < 0.0 and abs(x[1]) < 0.06 and abs(x[2]) < 0.1
    start = np.array([0.0, 0.0, 0.0, 0.0])
    assert back_step(robot, start, 0.2, walls, np.array([0.3, 0.0]), 0.01, 0.5) is None
    assert back_step(tunnelqp.Bicycle(0.25), start, 0.2, walls, np.array([-0.3, 0.0]), 0.01,
                     0.5) is None
    behind = np.array([shapely.box(-0.03, -0.05, -0.02, 0.05)], dtype=object)
    assert back_step(robot, start, 0.2, behind, np.array([-0.3, 0.0]), 0.01, 0.5) is None


def test_bicycle_backs_out_of_a_slot_with_its_rear_to_the_way() -> None:
    """bicycle_back_out (mechanism 22): a car in a slot 12 cm wider than itself, its rear to
    the way out.  The multi-point turn turned it towards the way inside the slot, a few cm a
    leg, and it never left (on d09ef8b it ends at the slot's middle); now it backs out along
    the way (most of the 1.6 m to the slot's end in reverse) and turns outside."""
    res = _run("bicycle_back_out", keep_infos=True)
    assert res.reached, (res.status, res.positions[-1])
    out = int(np.argmax(res.positions[:, 0] < -1.2))  # past the slot's end (x = -1.2)
    assert 0 < out and res.times[out] < 10.0
    assert any("escape" in i.stages and i.stages["escape"].status is EscapeKind.BACK_OUT
               for i in res.step_infos[:out])
    moved = np.linalg.norm(np.diff(res.positions[:out + 1], axis=0), axis=1)
    reverse = np.array([float(i.u[0]) < 0.0 for i in res.step_infos[:out]])
    assert float(moved[reverse].sum()) > 1.4



def test_pursue_step_drives_forward_along_a_slot_and_is_certified() -> None:
    """The forward case of the slot exit's drive (mechanism 24): a car 0.15 rad off the axis
    of a slot (walls 6 cm from it, already dilated) drives along it towards the path point
    0.3 m ahead: every step is within the state bounds, moves forward, its segment misses the
    walls and ends at least the clearance asked for from them, and the car straightens.
    None when the point is behind, or with a wall right ahead; the reverse case is
    ``back_step``'s."""
    robot, walls = _SLOT_CAR, _SLOT_WALLS
    x = _drive_along_slot(lambda *a: pursue_step(*a, 1), np.array([-0.5, 0.0, 0.15, 0.0]), 1.0)
    assert x[0] > 0.0 and abs(x[1]) < 0.06 and abs(x[2]) < 0.1
    start = np.array([0.0, 0.0, 0.0, 0.0])
    assert pursue_step(robot, start, 0.2, walls, np.array([-0.3, 0.0]), 0.01, 0.5, 1) is None
    ahead = np.array([shapely.box(0.02, -0.05, 0.03, 0.05)], dtype=object)
    assert pursue_step(robot, start, 0.2, ahead, np.array([0.3, 0.0]), 0.01, 0.5, 1) is None


def test_bicycle_drives_out_of_a_slot_facing_the_way() -> None:
    """bicycle_drive_out (mechanism 24): a car in a slot 13 cm wider than itself, 0.19 rad off
    its axis, facing the way out.  The MPC drove it into the wall at the lock and crept, the
    multi-point turn faced it to the chord and handed back, for good (on 02f8805 it ends in
    the slot's middle after 30 s); now it drives out along the path (most of the way to the
    slot's end forward, in a drive-out) and turns outside."""
    res = _run("bicycle_drive_out", keep_infos=True)
    assert res.reached, (res.status, res.positions[-1])
    out = int(np.argmax(res.positions[:, 0] < -1.2))  # past the slot's end (x = -1.2)
    assert 0 < out and res.times[out] < 15.0
    exits = [i for i in res.step_infos[:out]
             if "escape" in i.stages and i.stages["escape"].status is EscapeKind.DRIVE_OUT]
    assert exits
    moved = np.linalg.norm(np.diff(res.positions[:out + 1], axis=0), axis=1)
    drive = np.array([float(i.u[0]) > 0.0 and "escape" in i.stages
                      and i.stages["escape"].status is EscapeKind.DRIVE_OUT
                      for i in res.step_infos[:out]])
    assert float(moved[drive].sum()) > 1.0


def test_car_in_a_sliver_of_a_slot_takes_the_wider_channel() -> None:
    """bicycle_slot_sliver (narrow/bicycle/638, mechanism 31): a car in the middle of a slot
    0.303 m from both (dilated) walls.  At Algorithm 1's rho = 0.3 the free channel is 6 mm
    wide and the field path stops after a centimetre, so no turn or slot exit starts (the path
    is shorter than ``SHORT_PATH``) and the MPC stands "optimal": with the sliver rule off, as
    it was for cars, the car stays where it is.  With it the clearance is 0.15 from the first
    step, the path is open, and the car drives out and reaches the goal."""
    res = _run("bicycle_slot_sliver", keep_infos=True)
    assert res.reached, (res.status, res.positions[-1])
    first = res.step_infos[0]
    assert first.rho == pytest.approx(0.15)
    assert float(np.linalg.norm(np.diff(first.path.samples, axis=0), axis=1).sum()) > 1.0
    stuck = _run("bicycle_slot_sliver", sliver_fraction=0.0)
    assert not stuck.reached
    assert float(np.linalg.norm(stuck.positions - stuck.positions[0], axis=1).max()) < 0.1


def test_back_out_legs_aim_where_its_reversing_goes() -> None:
    """bicycle_back_out_aim (narrow/bicycle/566, mechanism 31): a car nose-in in a slot, its
    rear to the way out, backs out.  Its legs aimed the rear at the chord 3 m along while the
    reversing pursued the path point 1 m along; the two undid each other a step each (forward
    at the lock, back at the same lock) and the car left the slot after 29 s (timeout).  Aimed
    at the same point, the back-out is over within 10 s and the car arrives."""
    res = _run("bicycle_back_out_aim", keep_infos=True)
    assert res.reached, (res.status, res.positions[-1])
    back = [i.t for i in res.step_infos
            if "escape" in i.stages and i.stages["escape"].status is EscapeKind.BACK_OUT]
    assert back and max(back) < 10.0


@pytest.mark.filterwarnings("ignore::tunnelqp.errors.GoalUnreachableWarning")
def test_aware_car_among_walkers_turns_only_when_it_stands() -> None:
    """bicycle_crowd_at_speed (crowd/bicycle/1 with social-force walkers, aware, no holds;
    docs/design/liveness.md, mechanism 32): the turn's "no progress"
    reads the path length, which among walkers changes with them while the car drives, so a
    car at speed started a multi-point turn at every swing of the chord and arrived after the
    scene's 28 s (31.6 s, frozen clock); a car that drove a leg's length over the window is
    not stuck there, and it arrives in time (23.8 s), with no collision and no contact of its
    fault (a walker crossing the goal makes the controller warn that it is covered).
    The rule on the turn itself: no progress and 1.0 rad off the way, a car that drove 1 m
    over the window starts no turn among moving obstacles, and does in a static world or
    when it got less than ``TURN_LEG``."""
    from tunnelqp.contacts import ContactClass

    res = _run("bicycle_crowd_at_speed")
    assert res.reached, (res.status, res.positions[-1])
    assert not res.contacts_of(ContactClass.ROBOT_FAULT)
    robot = tunnelqp.load_scenario(SCENES / "bicycle_crowd_at_speed.yaml").robot
    x = np.array([0.0, 0.0, 0.0, 0.0])
    end = 2.0 * np.array([np.cos(1.0), np.sin(1.0)])

    def poly(s: float) -> np.ndarray:
        return end * min(s, 3.0) / 3.0

    poly.N = 3.0
    path = SimpleNamespace(poly=poly)
    for moving, got, starts in ((True, 1.0, False), (False, 1.0, True),
                                (True, 0.5 * TURN_LEG, True)):
        turn = MultipointTurn()
        u = turn.step(robot, 0.2, x, 0.0, [], 0.03, path, 2.0, None, False, lambda s: 0.0,
                      0.05, lambda s, got=got: got, moving=moving)
        assert (u is not None) == starts, (moving, got)
        if starts:
            assert turn.reason == EscapeReason.NO_PROGRESS
            assert robot.state_in_bounds(robot.f(x, u, 0.2))


def test_a_realignment_undone_by_the_mpc_starts_a_turn() -> None:
    """bicycle_realign_cycle (clutter/bicycle/613 from t = 3.2 s of a CPU-clock run, mechanism
    33): 0.1-0.3 rad off its way with the wheel at +0.5 rad, the realignment reversed the car
    10 cm and the MPC drove it 10 cm forward with the wheel on the same side, each undoing the
    other, one realignment run every 0.6 s: on dcab9b6 the car is 0.17 m from its start after
    the scene's 12 s (the cycle ran until 11.6 s).  Now three runs of realignment within the
    turn window start a turn towards the path ``TURN_NEAR`` along (here a drive-out down the
    slot), and the car is more than 1 m on by the end, no collision.  The rule on the turn
    itself: a realigned car 0.3 rad off its near way starts no turn after two runs, and does
    after the third.  The approach rule (mechanism 34) is off here: with it the car plans at
    rho0 to the slot's mouth instead of at rho0/8 (4.9 m on in the 12 s, no cycle), so the
    scene no longer exercises this remedy."""
    res = _run("bicycle_realign_cycle", keep_infos=True, approach_reach=None)
    reasons = [i.stages["escape"].reason for i in res.step_infos if "escape" in i.stages]
    assert EscapeReason.CYCLE in reasons
    assert float(np.hypot(*(res.positions[-1] - res.positions[0]))) > 1.0
    robot = tunnelqp.load_scenario(SCENES / "bicycle_realign_cycle.yaml").robot
    x = np.array([0.0, 0.0, 0.3, 0.0])

    def poly(s: float) -> np.ndarray:
        return np.array([1.5, 0.0]) * min(s, 3.0) / 3.0

    poly.N = 3.0
    path = SimpleNamespace(poly=poly)
    turn = MultipointTurn()
    for k, t in enumerate((0.0, 0.8, 1.6)):
        turn.realigned(t, 0.2)
        u = turn.step(robot, 0.2, x, t + 0.2, [], 0.03, path, 1.5, None, False, lambda s: None,
                      displacement=lambda s: 0.0)
        assert (u is not None) == (k == 2)
    assert turn.reason == EscapeReason.CYCLE


def test_a_slot_exit_uses_the_slot_width_for_its_legs() -> None:
    """bicycle_slot_keep (narrow/bicycle/713, mechanism 36): a car across a slot 12 cm wider
    than itself after the dilation, 1.8 rad off its axis, 3.7 cm from either wall.  The
    drive-out's legs kept (1 - f) rho0 = 3 cm from the walls: one step of 5 cm a leg and a
    1.2 s steering swap after each (on 3f12d04 the car left the slot after 30 s and timed out
    2.5 m from the goal).  Legs that may end ``SLOT_KEEP`` from the walls are twice as long and
    the car arrives; every drive-out step still ends at least min(``SLOT_KEEP``, its
    clearance) from the obstacles (and its segment misses them, checked by ``_run``)."""
    res = _run("bicycle_slot_keep", keep_infos=True)
    assert res.reached, (res.status, res.positions[-1])
    sc = tunnelqp.load_scenario(SCENES / "bicycle_slot_keep.yaml")
    polys = np.array([o.at(0.0).buffer(sc.robot.radius) for o in sc.obstacles], dtype=object)
    legs = []
    for k, info in enumerate(res.step_infos):
        if "escape" in info.stages and info.stages["escape"].status is EscapeKind.DRIVE_OUT:
            d0, d1 = (float(shapely.distance(polys, shapely.Point(p)).min())
                      for p in res.positions[k:k + 2])
            assert d1 >= min(SLOT_KEEP, d0) - 1e-9
            legs.append(float(np.hypot(*(res.positions[k + 1] - res.positions[k]))))
    assert max(legs) > 0.05


def test_bicycle_turn_step_swaps_the_steering_while_driving() -> None:
    """A forward leg after a reverse leg (the wheel at the opposite lock), in the open: the
    swap's first half (the wheel on the old side) stands, its second half (the wheel past
    centre, on the new lock's side) drives in the new gear, turning the heading the leg's way
    (mechanism 37: the old code stood the whole lock-to-lock swap).  Every moving step keeps
    the state bounds, a segment clear of the wall and the clearance asked for."""
    robot = tunnelqp.Bicycle(0.25, v=(-0.5, 1.5))
    wall = np.array([shapely.box(-3.0, 1.0, 3.0, 1.5)], dtype=object)
    lock = float(robot.max_steering)
    x = robot.initial_state((0.0, 0.0), heading=0.0)
    x[3] = -lock  # a reverse leg turning counter-clockwise ended at -lock
    way = np.array([-1.0, 0.2])  # behind the car, to the left: sigma = +1, forward at +lock
    dt = 0.1
    stood = driven = 0
    for _ in range(40):
        u = turn_step(robot, x, dt, wall, way, 1, min_clearance=0.03, speed=0.5, sense=1,
                      drive_swap=True)
        assert u is not None
        x1 = robot.f(x, u, dt)
        assert robot.state_in_bounds(x1)
        assert np.all(u >= robot.u_min) and np.all(u <= robot.u_max)
        if float(u[0]) == 0.0:
            assert float(x[3]) < 0.0, "stood with the wheel already on the new side"
            stood += 1
        else:
            assert float(u[0]) > 0.0 and float(x1[2]) >= float(x[2])  # the leg's way
            if abs(lock - float(x[3])) > LOCK_TOL:
                driven += 1  # a drive of the swap's second half
            assert _segment_clear(wall, x[:2], x1[:2])
            assert float(shapely.distance(wall, shapely.Point(x1[:2])).min()) >= 0.03
        x = x1
        if abs(lock - float(x[3])) <= LOCK_TOL and driven:
            break
    assert driven >= 3 and stood <= 7, (driven, stood)

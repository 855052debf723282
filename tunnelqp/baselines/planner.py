r"""The classic planner + tracker stack: a global shortest path replanned every step, tracked
by regulated pure pursuit.

Planner.  Every step, the shortest path from the robot position :math:`p` to the goal among the
obstacles (already dilated by the robot radius) inflated by a safety margin :math:`m`
(:func:`tunnelqp.scenes.reachability.shortest_path`, the visibility graph).  The margin keeps
the path off the obstacles' boundaries, which the tracker would otherwise graze when it cuts a
corner: :math:`m` = ``margin`` = 0.15 m (the inflation uses the project's conservative mitre /
round offset, :func:`tunnelqp.geometry.conservative_buffer`).  When the robot or the goal is
closer than :math:`m` to an obstacle (the inflated set contains it), it is first joined by a
straight leg to its nearest point on the inflated set's boundary (the leg may not enter a
dilated obstacle): the robot returns to the margin instead of creeping closer to the obstacle
at every replan.  When that gives no path, the margin for this step is halved until both ends
are outside the inflated set (after 4 halvings, 0); if no path exists even then, the robot
stands still (status ``no_path``).

Tracker (Macenski et al., "Regulated pure pursuit for robot path tracking", Autonomous Robots
2023, with its published default gains):

* lookahead distance :math:`L = \mathrm{clip}(t_L\,|v_{prev}|, L_{min}, L_{max})`,
  :math:`t_L` = 1.5 s, :math:`L_{min}` = 0.3 m, :math:`L_{max}` = 0.9 m; the carrot is the
  first point of the path at distance :math:`L` from :math:`p` (the goal when the path is
  shorter);
* curvature :math:`\kappa = 2\,y_c / L_c^2` (:math:`y_c` the carrot's lateral offset in the
  robot frame, :math:`L_c` its distance);
* speed :math:`v = v_{max}` regulated down by curvature (:math:`v \leftarrow v\,r/r_{min}` when
  the turning radius :math:`r = 1/|\kappa|` is below :math:`r_{min}` = 0.9 m), by proximity to
  obstacles (:math:`v \leftarrow v\,d/m` when the clearance :math:`d` of :math:`p` to the
  dilated obstacles is below the planning margin :math:`m`: the robot is closer than the plan
  meant it to be; Macenski et al. scale by a costmap distance instead, and a fixed distance
  larger than :math:`m` would slow the robot all along a shortest path, which hugs the
  inflated obstacles), never below :math:`v_{reg}` = 0.25 m/s by these two, and on approach
  (:math:`v \le v_{max}\,\|p - p^g\| / 0.6` m, and at most the speed that lands on the goal
  in one step);
* unicycle: rotate in place towards the carrot when it is more than 45° off the heading
  (:math:`\omega` at most :math:`\mathrm{wrap}(\alpha)/\Delta t`), else
  :math:`\omega = v\kappa`, with :math:`v` reduced so that :math:`|\omega|` stays within its
  bound (the curvature is kept);
* bicycle: the steering angle of pure pursuit for the rear-axle model,
  :math:`\delta^\star = \arctan(L_{wb}\,\kappa)` clipped to :math:`\pm\delta_{max}`, reached as
  fast as the steering-rate bounds allow; no turning in place, so a carrot behind the robot
  gives full steering at :math:`v_{reg}`;
* omnidirectional: straight velocity towards the point at arc length :math:`v\,\Delta t` along
  the path (no heading to turn).

Collision monitor (as in deployed stacks): the straight segment the robot will travel during
the period is checked against the dilated obstacles; while it enters one (touching is
allowed), the speed is halved
(up to 6 times), then the robot stops; a wheeled robot then turns towards the first vertex of
the path (the first leg of a shortest path is clear), so that it is not stopped for good
facing a corner the carrot lies behind.  The
monitor is the stack's only safety layer; replanning, margin and regulation do the rest.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np
import shapely

from tunnelqp.errors import InvalidParameterError, InvalidRobotError
from tunnelqp.geometry import as_point, conservative_buffer
from tunnelqp.scenes.reachability import shortest_path

__all__ = ["PlannerController", "PlannerInfo", "PlannerStatus", "lookahead_point"]

#: Halvings of the margin tried when the robot or the goal lies inside the inflated obstacles.
_MARGIN_HALVINGS = 4
#: Speed halvings the collision monitor tries before stopping.
_MONITOR_HALVINGS = 6


class PlannerStatus(StrEnum):
    """What :meth:`PlannerController.step` did."""

    OK = "ok"  #: tracking the path
    AT_GOAL = "at_goal"  #: within ``goal_tol`` of the goal: standing still
    SLOWED = "slowed"  #: the collision monitor reduced the speed
    STOPPED = "stopped"  #: the collision monitor stopped the robot
    NO_PATH = "no_path"  #: no collision-free path to the goal: standing still


@dataclass(frozen=True, eq=False)
class PlannerInfo:
    """One :meth:`PlannerController.step`.

    Attributes
    ----------
    t : float
    u : ndarray, shape (nu,)
        Applied input.
    status : PlannerStatus
    reason : str
        Why the robot is not simply tracking (no path, monitor), else "".
    path : ndarray, shape (k, 2)
        The planned path (robot position to goal), ``(0, 2)`` when none.
    path_length : float
        Its length (inf when none).
    margin : float
        The inflation margin used at this step.
    carrot : ndarray, shape (2,)
        The lookahead point tracked (NaN when none).
    statuses : dict of str to str
    timings : dict of str to float
        Seconds: ``plan``, ``track``, ``total``.
    """

    t: float
    u: np.ndarray
    status: PlannerStatus
    reason: str
    path: np.ndarray
    path_length: float
    margin: float
    carrot: np.ndarray
    statuses: dict[str, str] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def lookahead_point(path: np.ndarray, p: np.ndarray, distance: float) -> np.ndarray:
    """The first point of the polyline ``path`` at Euclidean ``distance`` from ``p``.

    Walks the segments in order and returns the first crossing of the circle
    :math:`\\|q - p\\| = L` from inside to outside; the last vertex when the whole path stays
    within ``distance`` of ``p``.
    """
    path = np.asarray(path, dtype=float)
    for a, b in itertools.pairwise(path):
        d = b - a
        if np.hypot(*(b - p)) < distance:
            continue
        # |a + s d - p| = L, largest root in [0, 1]
        f = a - p
        A = float(d @ d)
        if A == 0.0:
            continue
        B = 2.0 * float(f @ d)
        C = float(f @ f) - distance * distance
        disc = max(B * B - 4.0 * A * C, 0.0)
        s = (-B + math.sqrt(disc)) / (2.0 * A)
        return a + min(max(s, 0.0), 1.0) * d
    return path[-1].copy()


def _crosses_interior(polys: np.ndarray, geom: Any) -> np.ndarray:
    """Per polygon, whether ``geom`` meets its interior (touching the boundary is allowed,
    as in the simulator's clearance >= 0)."""
    return shapely.intersects(polys, geom) & ~shapely.touches(polys, geom)


def _point_at_arc_length(path: np.ndarray, s: float) -> np.ndarray:
    """The point at arc length ``s`` along the polyline (its end beyond its length)."""
    for a, b in itertools.pairwise(path):
        seg = float(np.hypot(*(b - a)))
        if s <= seg and seg > 0:
            return a + (s / seg) * (b - a)
        s -= seg
    return path[-1].copy()


class PlannerController:
    r"""Shortest path + regulated pure pursuit (module docstring: every rule and constant).

    Parameters
    ----------
    robot : tunnelqp.robots.Robot
        Unicycle, omnidirectional or bicycle; its bounds are the tracker's limits.
    dt : float
        Sampling time [s].
    margin : float
        Safety margin [m] by which the (robot-radius dilated) obstacles are inflated for planning.
    goal_tol : float
        Distance to the goal at which the robot stands still.
    bounds : array_like, shape (2, 2), optional
        Confine the planned paths to this box (default: the plane, as the simulator).
    """

    lookahead_time = 1.5
    lookahead_min = 0.3
    lookahead_max = 0.9
    min_turning_radius = 0.9
    regulated_min_speed = 0.25
    approach_distance = 0.6
    rotate_angle = math.pi / 4

    def __init__(self, robot: Any, *, dt: float = 0.2, margin: float = 0.15,
                 goal_tol: float = 0.02, bounds: Any = None) -> None:
        if robot.model not in ("unicycle", "omnidirectional", "bicycle"):
            raise InvalidRobotError(
                f"controller 'planner' has no tracker for the {robot.model!r} robot "
                f"({type(robot).__name__}); known: unicycle, omnidirectional, bicycle")
        for name, v in (("dt", dt), ("goal_tol", goal_tol), ("margin", margin)):
            if not (isinstance(v, (int, float, np.floating)) and math.isfinite(v) and v >= 0):
                raise InvalidParameterError(
                    f"planner parameter {name}={v!r}: must be a finite number >= 0")
        if dt <= 0 or goal_tol <= 0:
            raise InvalidParameterError("planner parameters dt and goal_tol must be > 0")
        self.robot = robot
        self.dt = float(dt)
        self.margin = float(margin)
        self.goal_tol = float(goal_tol)
        self.bounds = None if bounds is None else np.asarray(bounds, dtype=float)
        self.v_max = float(robot.vmax if robot.model == "omnidirectional" else robot.u_max[0])
        self.reset()

    def reset(self) -> None:
        """Forget the last speed (the lookahead distance starts at its minimum)."""
        self._v_prev = 0.0

    # ------------------------------------------------------------------ planning
    def plan(self, obstacles: Any, p: np.ndarray, goal: np.ndarray
             ) -> tuple[np.ndarray, float, float]:
        """Shortest path among the inflated obstacles: (waypoints, length, margin used)."""
        polys = np.asarray([g for g in obstacles if not g.is_empty], dtype=object)
        if polys.size and self.margin > 0:
            led = self._plan_led_out(polys, p, goal)
            if led is not None:
                return led
        m = self.margin
        inflated = list(polys)
        while polys.size and m > 0:
            inflated = list(conservative_buffer(polys, m, method="auto"))
            # the offset may reach beyond m at vertices: test the points, not a distance
            if not np.any(shapely.intersects(shapely.union_all(inflated),
                                             shapely.points([p, goal]))):
                break
            m = 0.5 * m if m > self.margin / 2 ** _MARGIN_HALVINGS else 0.0
            inflated = list(polys)
        sp = shortest_path(inflated, p, goal, bounds=self.bounds)
        return sp.waypoints, float(sp.length), m

    def _plan_led_out(self, polys: np.ndarray, p: np.ndarray, goal: np.ndarray
                      ) -> tuple[np.ndarray, float, float] | None:
        """The path with the full margin; an end inside the inflated set is joined to its
        nearest point on the set's boundary by a straight leg that must not enter a dilated
        obstacle.  None when that does not give a path (the caller shrinks the margin)."""
        inflated = list(conservative_buffer(polys, self.margin, method="auto"))
        union = shapely.union_all(inflated)
        boundary = union.boundary
        ends = []
        for q in (p, goal):
            if union.intersects(shapely.Point(q)):
                out = np.asarray(shapely.get_coordinates(
                    shapely.shortest_line(boundary, shapely.Point(q)))[0])
                leg = shapely.LineString([q, out]) if np.any(out != q) else shapely.Point(q)
                if shapely.contains_xy(union, *out) or np.any(_crosses_interior(polys, leg)):
                    return None
                ends.append(out)
            else:
                ends.append(q)
        sp = shortest_path(inflated, ends[0], ends[1], bounds=self.bounds)
        if not sp.reachable:
            return None
        wp = np.vstack([p, sp.waypoints, goal])
        keep = np.r_[True, np.any(np.diff(wp, axis=0) != 0, axis=1)]
        wp = wp[keep]
        return wp, float(np.sum(np.hypot(*np.diff(wp, axis=0).T))), self.margin

    # ------------------------------------------------------------------ step
    def step(self, x: Any, obstacles: Any, goal: Any, t: float = 0.0
             ) -> tuple[np.ndarray, PlannerInfo]:
        """Plan and track one step at state ``x`` among ``obstacles`` (shapely, dilated)."""
        tic = time.perf_counter()
        robot = self.robot
        x = robot.check_state(x)
        goal = as_point(goal, "goal", InvalidParameterError)
        p = robot.h(x)
        obstacles = [g for g in obstacles if not g.is_empty]
        timings: dict[str, float] = {}
        nan2 = np.full(2, np.nan)

        if float(np.hypot(*(goal - p))) <= self.goal_tol:
            return self._finish(x, robot.standstill(x), PlannerStatus.AT_GOAL, "", np.empty((0, 2)),
                                0.0, self.margin, nan2, t, tic, timings)
        t0 = time.perf_counter()
        path, length, margin = self.plan(obstacles, p, goal)
        timings["plan"] = time.perf_counter() - t0
        if not math.isfinite(length):
            return self._finish(x, robot.standstill(x), PlannerStatus.NO_PATH,
                                "no collision-free path to the goal", path, length, margin,
                                nan2, t, tic, timings)

        t0 = time.perf_counter()
        polys = np.asarray(obstacles, dtype=object)
        clearance = (float(shapely.distance(shapely.union_all(polys), shapely.Point(p)))
                     if polys.size else math.inf)
        dist_goal = float(np.hypot(*(goal - p)))
        u, carrot = self._track(x, p, path, clearance, dist_goal)
        u, status, reason = self._monitor(x, u, path, polys)
        timings["track"] = time.perf_counter() - t0
        return self._finish(x, u, status, reason, path, length, margin, carrot, t, tic, timings)

    def _finish(self, x, u, status, reason, path, length, margin, carrot, t, tic, timings
                ) -> tuple[np.ndarray, PlannerInfo]:
        robot = self.robot
        u = np.minimum(np.maximum(np.asarray(u, dtype=float), robot.u_min), robot.u_max)
        self._v_prev = float(np.hypot(u[0], u[1])) if robot.model == "omnidirectional" \
            else float(u[0])
        timings["total"] = time.perf_counter() - tic
        info = PlannerInfo(t=float(t), u=u, status=status, reason=reason,
                           path=np.asarray(path, dtype=float).reshape(-1, 2),
                           path_length=float(length), margin=float(margin),
                           carrot=np.asarray(carrot, dtype=float),
                           statuses={"planner": str(status)}, timings=timings)
        return u, info

    # ------------------------------------------------------------------ tracking
    def _speed(self, kappa: float, clearance: float, dist_goal: float) -> float:
        """Regulated speed: curvature, proximity, approach (module docstring)."""
        v = self.v_max
        if kappa != 0.0 and 1.0 / abs(kappa) < self.min_turning_radius:
            v *= (1.0 / abs(kappa)) / self.min_turning_radius
        if clearance < self.margin:
            v *= clearance / self.margin
        v = max(v, min(self.regulated_min_speed, self.v_max))
        v = min(v, self.v_max * dist_goal / self.approach_distance, dist_goal / self.dt)
        return v

    def _lookahead(self) -> float:
        return min(max(self.lookahead_time * abs(self._v_prev), self.lookahead_min),
                   self.lookahead_max)

    def _track(self, x: np.ndarray, p: np.ndarray, path: np.ndarray, clearance: float,
               dist_goal: float) -> tuple[np.ndarray, np.ndarray]:
        robot = self.robot
        if robot.model == "omnidirectional":
            v = self._speed(0.0, clearance, dist_goal)
            target = _point_at_arc_length(path, v * self.dt)
            return (target - p) / self.dt, target
        carrot = lookahead_point(path, p, self._lookahead())
        theta = float(x[2])
        rel = carrot - p
        Lc = float(np.hypot(*rel))
        if Lc == 0.0:
            return robot.standstill(x), carrot
        y_c = -math.sin(theta) * rel[0] + math.cos(theta) * rel[1]
        alpha = _wrap(math.atan2(rel[1], rel[0]) - theta)
        kappa = 2.0 * y_c / (Lc * Lc)
        v = self._speed(kappa, clearance, dist_goal)
        if robot.model == "unicycle":
            w_lo, w_hi = robot.omega
            if abs(alpha) > self.rotate_angle:
                w = min(max(alpha / self.dt, w_lo), w_hi)
                return np.array([0.0, w]), carrot
            w = v * kappa
            if w > w_hi or w < w_lo:
                lim = w_hi if w > 0 else w_lo
                v = lim / kappa
                w = lim
            return np.array([v, w]), carrot
        # bicycle: pure-pursuit steering angle, reached within the rate bounds
        if abs(alpha) > math.pi / 2:  # carrot behind: full steering, slowly
            kappa = math.copysign(1e3, alpha)
            v = min(v, self.regulated_min_speed)
        delta_star = math.atan(robot.wheelbase * kappa)
        delta_star = min(max(delta_star, -robot.max_steering), robot.max_steering)
        lo = max(robot.steering_rate[0], (-robot.max_steering - x[3]) / self.dt)
        hi = min(robot.steering_rate[1], (robot.max_steering - x[3]) / self.dt)
        rate = min(max((delta_star - x[3]) / self.dt, lo), hi) if lo <= hi else 0.0
        return np.array([v, rate]), carrot

    def _monitor(self, x: np.ndarray, u: np.ndarray, path: np.ndarray, polys: np.ndarray
                 ) -> tuple[np.ndarray, PlannerStatus, str]:
        """Halve the speed while the period's segment meets an obstacle; then stop."""
        robot = self.robot
        if not polys.size:
            return u, PlannerStatus.OK, ""
        p0 = robot.h(x)
        u = np.minimum(np.maximum(u, robot.u_min), robot.u_max)

        def clear(uu: np.ndarray) -> bool:
            p1 = robot.h(robot.f(x, uu, self.dt))
            if np.all(p1 == p0):
                return True
            return not bool(np.any(_crosses_interior(polys, shapely.LineString([p0, p1]))))

        if clear(u):
            return u, PlannerStatus.OK, ""
        for k in range(1, _MONITOR_HALVINGS + 1):
            uu = u.copy()
            if robot.model == "omnidirectional":
                uu *= 0.5 ** k
            else:
                uu[0] *= 0.5 ** k
            if clear(uu):
                return uu, PlannerStatus.SLOWED, f"collision monitor: speed halved {k} time(s)"
        # stop; a wheeled robot turns towards the path's first vertex, which it sees along a
        # clear segment (the first leg of a shortest path), so the next step can move again
        if robot.model == "omnidirectional" or path.shape[0] < 2:
            stop = robot.standstill(x)
        else:
            stop = robot.stop_and_turn(x, path[1] - p0, self.dt)
        return stop, PlannerStatus.STOPPED, "collision monitor: segment meets an obstacle"

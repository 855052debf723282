r"""Scene reachability, over the visibility-graph shortest paths among polygons.

The shortest collision-free path among the robot-radius-dilated polygons, its construction
and pruning: :mod:`tunnelqp.geometry.visibility` (:func:`shortest_path`, which this module
re-exports).

Reachability of a scene (:func:`scenario_reachability`)
-------------------------------------------------------
A scene is *reachable* when a path from start to goal exists in the robot-radius-dilated
snapshot of the obstacles at :math:`t = 0` **and** in the snapshot at the scene's end time
``scenario.duration``.  At the end time the robot has left its start, so when a moving
obstacle then covers the start, the end-time path starts instead at the first point of the
:math:`t = 0` shortest path that lies at least :data:`END_START_CLEARANCE` outside the
end-time obstacles (``Reachability.end_start``).  This is a necessary-condition style check
for moving obstacles, not a proof that a feasible trajectory exists (a gap may close while
the robot travels; a goal covered at the end time may have been reachable before): it tells
unreachable static layouts (a goal walled in, a door narrower than the robot) and a goal
closed in by the obstacles' final positions apart from the rest, so that liveness (reaching)
is measured only where it is possible.  The
dilation is :meth:`tunnelqp.Obstacle.dilate` (conservative: it contains the exact Minkowski
sum), so a reachable verdict never relies on squeezing through a gap narrower than the robot.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import shapely

from tunnelqp.geometry.visibility import PathStatus, ShortestPath, shortest_path

if TYPE_CHECKING:
    from tunnelqp.obstacles import Obstacle
    from tunnelqp.scenarios import Scenario

__all__ = ["END_START_CLEARANCE", "PathStatus", "Reachability", "ShortestPath", "dilated_snapshot",
           "scenario_reachability", "shortest_path"]

#: Clearance [m] of the point that replaces a start covered at the end time (module docstring).
END_START_CLEARANCE = 0.1
#: Step [m] at which the t = 0 path is searched for that point.
_END_START_STEP = 0.02


@dataclass(frozen=True, eq=False)
class Reachability:
    """Result of :func:`scenario_reachability`.

    Attributes
    ----------
    reachable : bool
        A path exists in both snapshots (at ``t = 0`` and at the end time).
    shortest_path_length : float
        Length of the shortest path in the ``t = 0`` snapshot (``inf`` when none): a lower
        bound on the length any collision-free trajectory travels when the obstacles are static.
    start_path, end_path : ShortestPath
        The paths in the two snapshots.
    times : tuple of float
        The two snapshot times ``(0, duration)``.
    end_start : ndarray, shape (2,)
        Where the end-time path starts: the start, or the replacement point when a moving
        obstacle covers the start at the end time.
    """

    reachable: bool
    shortest_path_length: float
    start_path: ShortestPath
    end_path: ShortestPath
    times: tuple[float, float]
    end_start: np.ndarray


def dilated_snapshot(obstacles: Sequence[Obstacle], radius: float,
                     t: float) -> list[shapely.Polygon]:
    """The obstacles at time ``t`` dilated (conservatively) by ``radius``.

    ``[o.dilate(radius).at(t) for o in obstacles]``: each polygon contains the exact Minkowski
    sum of the obstacle with the closed disc of radius ``radius``.
    """
    return [o.dilate(radius).at(t) for o in obstacles]


def scenario_reachability(scenario: Scenario, *, bounds: Any = None,
                          start_path: ShortestPath | None = None) -> Reachability:
    """Whether the scenario's goal is reachable (module docstring: the definition).

    Parameters
    ----------
    scenario : Scenario
    bounds : array_like, shape (2, 2), optional
        Confine the paths to this box (default: the plane, as the simulator does).
    start_path : ShortestPath, optional
        The shortest path of this scenario's ``t = 0`` snapshot with the same ``bounds``,
        when the caller has computed it already (it is not recomputed).
    """
    r = scenario.robot.radius
    start, goal = scenario.x0[:2], scenario.goal
    t_end = float(scenario.duration)
    moving = any(not o.is_static for o in scenario.obstacles)
    dilated = [o.dilate(r) for o in scenario.obstacles] if moving or start_path is None else []
    p0 = start_path if start_path is not None else shortest_path(
        [d.at(0.0) for d in dilated], start, goal, bounds=bounds)
    end_start = np.array(start, dtype=float)
    if moving:
        polys = [d.at(t_end) for d in dilated]
        p1 = shortest_path(polys, start, goal, bounds=bounds)
        if p1.status is PathStatus.START_BLOCKED and p0.reachable:
            point = _first_clear_point(p0.waypoints, polys, END_START_CLEARANCE)
            if point is not None:
                end_start = point
                p1 = shortest_path(polys, point, goal, bounds=bounds)
    else:
        p1 = p0
    end_start.setflags(write=False)
    return Reachability(reachable=bool(p0.reachable and p1.reachable),
                        shortest_path_length=p0.length, start_path=p0, end_path=p1,
                        times=(0.0, t_end), end_start=end_start)


def _first_clear_point(waypoints: np.ndarray, polys: Sequence[shapely.Polygon],
                       clearance: float) -> np.ndarray | None:
    """First point of the polyline (sampled every ``_END_START_STEP``) at a distance of at
    least ``clearance`` from every polygon; None if there is none."""
    seg = np.diff(waypoints, axis=0)
    lengths = np.hypot(seg[:, 0], seg[:, 1])
    arclen = np.concatenate([[0.0], np.cumsum(lengths)])
    s = np.arange(0.0, arclen[-1] + _END_START_STEP, _END_START_STEP).clip(max=arclen[-1])
    pts = np.column_stack([np.interp(s, arclen, waypoints[:, 0]),
                           np.interp(s, arclen, waypoints[:, 1])])
    union = shapely.union_all(polys)
    ok = shapely.distance(union, shapely.points(pts)) >= clearance
    return pts[int(np.argmax(ok))].copy() if np.any(ok) else None



r"""Per-episode metrics of a closed-loop run, the same for every controller.

From a :class:`tunnelqp.simulate` result and its scenario:

* ``path_length`` :math:`\sum_k \|p_{k+1} - p_k\|` of the travelled positions;
* ``shortest_path`` the length of the shortest collision-free path from the start to the goal
  among the obstacles at :math:`t = 0`, dilated by the robot radius
  (:func:`tunnelqp.scenes.reachability.shortest_path` on the visibility graph of
  :func:`~tunnelqp.scenes.reachability.dilated_snapshot`).  The dilation is conservative (it
  contains the exact Minkowski sum), so this length is *at least* the exact shortest path of
  the disc robot; for static obstacles it is a lower bound of any collision-free trajectory up
  to that conservativeness (vertices up to 1.1 % of the radius beyond it), for moving obstacles
  only a reference;
* ``path_ratio`` = ``path_length / shortest_path`` for a run that reached the goal (NaN
  otherwise, or when the shortest path is 0 or does not exist).  A run ends within
  ``goal_tol`` of the goal, so among static obstacles ``path_length >= shortest_path -
  goal_tol``: the ratio can fall below 1 by at most ``goal_tol / shortest_path``;
* ``min_clearance`` the simulator's smallest robot-to-obstacle clearance (negative: collision);
* ``smoothness`` :math:`\sum_k \|u_{k+1} - u_k\|^2` of the applied inputs (in their units);
* ``step_median`` / ``step_p99`` / ``step_max`` of the controller's ``timings["total"]`` [s].
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from tunnelqp.scenes.reachability import dilated_snapshot, shortest_path

__all__ = ["EpisodeMetrics", "episode_metrics", "shortest_path_length"]


@dataclass(frozen=True)
class EpisodeMetrics:
    """Metrics of one run (module docstring: definitions).

    Attributes
    ----------
    scenario : str
    reached : bool
    time_to_goal : float
        [s]; NaN when not reached.
    collisions : int
        Collision events the simulator reported.
    fallbacks : int
        Steps whose controller status was not ``"ok"``.
    path_length, shortest_path, path_ratio : float
    min_clearance : float
    smoothness : float
    step_median, step_p99, step_max : float
        [s]; NaN when the controller reported no ``total`` timing.
    steps : int
    """

    scenario: str
    reached: bool
    time_to_goal: float
    collisions: int
    fallbacks: int
    path_length: float
    shortest_path: float
    path_ratio: float
    min_clearance: float
    smoothness: float
    step_median: float
    step_p99: float
    step_max: float
    steps: int

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (JSON-ready once non-finite numbers are handled by the writer)."""
        return asdict(self)


def shortest_path_length(scenario: Any, t: float = 0.0) -> float:
    """Length of the shortest collision-free path from the start to the goal at time ``t``.

    The obstacles are taken at ``t`` and dilated by the robot radius (as the simulator passes
    them to the controllers); ``inf`` when the goal cannot be reached in that snapshot.
    """
    polys = dilated_snapshot(scenario.obstacles, scenario.robot.radius, t)
    start = np.asarray(scenario.x0, dtype=float)[:2]
    return float(shortest_path(polys, start, scenario.goal).length)


def episode_metrics(result: Any, scenario: Any, *, shortest: float | None = None
                    ) -> EpisodeMetrics:
    """The :class:`EpisodeMetrics` of ``result`` (a :class:`tunnelqp.Result`) on ``scenario``.

    Parameters
    ----------
    result : tunnelqp.Result
    scenario : tunnelqp.Scenario
        The scenario that was simulated (obstacles, robot radius, start, goal).
    shortest : float, optional
        The shortest-path length if already known (several controllers on one scene);
        computed by :func:`shortest_path_length` otherwise.
    """
    pos = np.asarray(result.positions, dtype=float)
    length = float(np.sum(np.hypot(*np.diff(pos, axis=0).T))) if len(pos) > 1 else 0.0
    sp = shortest_path_length(scenario) if shortest is None else float(shortest)
    ratio = length / sp if result.reached and math.isfinite(sp) and sp > 0 else math.nan
    u = np.asarray(result.inputs, dtype=float)
    smooth = float(np.sum(np.diff(u, axis=0) ** 2)) if len(u) > 1 else 0.0
    totals = np.array([info["timings"]["total"] for info in result.infos
                       if "total" in info.get("timings", {})], dtype=float)
    if totals.size:
        med, p99, mx = (float(np.median(totals)), float(np.percentile(totals, 99)),
                        float(totals.max()))
    else:
        med = p99 = mx = math.nan
    ttg = result.time_to_goal
    return EpisodeMetrics(
        scenario=str(result.scenario), reached=bool(result.reached),
        time_to_goal=math.nan if ttg is None else float(ttg),
        collisions=len(result.collisions), fallbacks=int(result.fallbacks),
        path_length=length, shortest_path=sp, path_ratio=ratio,
        min_clearance=float(result.min_clearance), smoothness=smooth,
        step_median=med, step_p99=p99, step_max=mx, steps=len(result.infos),
    )

r"""Velocity-aware clearance: each obstacle replaced by a set containing all its poses until the
next decision.

For the period :math:`[t, t + \Delta t]` an obstacle item becomes :math:`S \supset
\bigcup_{s\in[t,t+\Delta t]} O(s)`:

* an object with ``swept(t0, t1)`` (a :class:`~tunnelqp.obstacles.Obstacle` with a motion
  model, or the simulator's :class:`~tunnelqp.simulation.ClockedObstacle`): its own sweep
  (``Obstacle.swept``: translation along the motion's path, rotation and path error as a
  conservative dilation);
* a plain polygon (or an object with only ``at(t)``): :math:`O(t) \oplus \bar B(0,
  v_{max}\Delta t)` (``geometry.conservative_buffer``), valid when no point of the obstacle
  is faster than :math:`v_{max}` = ``v_obs_max``;
* both known (an object and a finite bound below the model's own speed bound
  ``max_point_speed``): the one of smaller area ("whichever is tighter"; both contain the
  sweep when the obstacle respects its bound and its model).  When the bound is not below the
  model's, the model's sweep is kept (it lies within the model's own speed ball).

``v_obs_max = inf`` claims no bound: objects use their own sweep, plain polygons are taken as
standing still over the period (the paper's Assumption 1 for them).

Theorem implemented (continuous-time safety; docs/design/continuous_time.md).  Let
:math:`\mathcal S_k` be the sets above for the obstacles dilated by the robot radius, at
:math:`t_k`.  Assume (A1') every obstacle's true motion over :math:`[t_k, t_{k+1}]` lies in its
:math:`\mathcal S_k` (its model is true, or its speed is at most ``v_obs_max``) and (A2') the
obstacles do not move so as to catch the robot standing: :math:`p_{k+1} \notin \mathcal S_k
\Rightarrow p_{k+1} \notin \mathcal S_{k+1}`.  If :math:`p_0 \notin \mathcal S_0`, the robot
disc is disjoint from every obstacle at every instant :math:`t \ge 0`.  Proof: the controller
treats :math:`\mathcal S_k` as the obstacles; its certified input moves the robot along the
segment :math:`[p_k, p_{k+1}]`, which lies in the tunnel and so outside every
:math:`\mathcal S_k` (MPC certificate; the stand-still fallback keeps :math:`p_k`).  For
:math:`s\in[t_k,t_{k+1}]`, :math:`p(s)` is on that segment and :math:`O(s)\oplus\bar B(0,a)
\subset\mathcal S_k`, hence :math:`p(s)` is free; (A2') gives the premise at :math:`k+1`.

When (A2') fails (:math:`p_k \in \mathcal S_k`: nothing is certifiable in continuous time and
standing still is no safer) :class:`~tunnelqp.controller.TunnelController` uses the poses at
:math:`t_k` for that step, i.e. the paper's guarantee under Assumptions 1-2.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import shapely

from tunnelqp.geometry import conservative_buffer

__all__ = ["swept_obstacles"]


def swept_obstacles(obstacles: Sequence[Any], t: float, dt: float,
                    v_obs_max: float) -> list[shapely.Geometry]:
    """Sets containing each obstacle's poses over ``[t, t + dt]`` (module docstring).

    Parameters
    ----------
    obstacles : sequence
        Shapely polygons at time ``t`` or objects with ``at(t)`` (and optionally
        ``swept(t0, t1)``), already dilated by the robot radius.
    t, dt : float
        Decision time and sampling period [s].
    v_obs_max : float
        Speed bound of every obstacle point [m/s], ``>= 0``; ``inf`` for none.
    """
    r = float(v_obs_max) * float(dt)
    out: list[shapely.Geometry] = []
    for o in obstacles:
        if isinstance(o, shapely.Geometry):
            out.append(conservative_buffer(o, r) if 0 < r < math.inf else o)
            continue
        own = o.swept(t, t + dt) if hasattr(o, "swept") else None
        if own is None:
            g = o.at(t)
            out.append(conservative_buffer(g, r) if 0 < r < math.inf else g)
            continue
        speed = o.max_point_speed(t, t + dt) if hasattr(o, "max_point_speed") else math.inf
        if r < math.inf and float(v_obs_max) < speed:  # the ball may be the tighter one
            ball = conservative_buffer(o.at(t), r) if r > 0 else o.at(t)
            if shapely.area(ball) < shapely.area(own):
                own = ball
        out.append(own)
    return out

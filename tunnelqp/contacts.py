r"""Contacts in continuous time: the robot disc against obstacles that move between samples.

Over one sampling period :math:`s \in [0, \Delta t]` after :math:`t_k` the robot is at
:math:`p(s) = h(f(x_k, u_k, s))` - for the explicit-Euler models of :mod:`tunnelqp.robots` the
segment :math:`[p_k, p_{k+1}]` run at the constant velocity :math:`v_r = (p_{k+1}-p_k)/\Delta t`
- and obstacle :math:`j` is at its pose at clock :math:`\tau_j(s) = \tau_j + \kappa_j s`
(:math:`\kappa_j = 1` when it moves, 0 while the simulator holds it).  The clearance

.. math:: c_j(s) = \mathrm{sd}_j(p(s), \tau_j(s)) - a

(``Obstacle.distance``: exact signed distance to the true shape, minus the robot radius) is
Lipschitz in :math:`s` with constant :math:`L_j = \|v_r\| + \kappa_j V_j`, :math:`V_j` an upper
bound of the speed of every point of the obstacle over the period
(``Obstacle.max_point_speed``): the distance from a point to a set changes at most as fast as
the point and the set move apart.

Search.  :math:`c_j` is evaluated on a grid of the period and an interval
:math:`[s_i, s_{i+1}]` of length :math:`h` is bisected while its lower bound
:math:`(c_i + c_{i+1} - L_j h)/2` (the meeting point of the two Lipschitz cones) is below
``-COLLISION_TOL`` and :math:`L_j h >` ``RESOLUTION``.  So

* every reported contact is real: :math:`c_j < -` ``COLLISION_TOL`` at the reported instant, on
  the exact shapes;
* once a contact is found the search continues for the deepest point (intervals whose lower
  bound is below the smallest value found minus ``RESOLUTION``/2), so the reported depth is
  within ``RESOLUTION``/2 below the true largest depth of the period;
* no contact deeper than ``COLLISION_TOL + RESOLUTION / 2`` is missed: when no grid value is
  negative, every final interval has lower bound :math:`\ge -` ``COLLISION_TOL`` or
  :math:`L_j h \le` ``RESOLUTION``, whence :math:`c_j \ge -` ``COLLISION_TOL`` :math:`-`
  ``RESOLUTION``/2 on it.

An obstacle whose sampled segment clearance at :math:`\tau_j` exceeds :math:`\kappa_j V_j
\Delta t` (what it can move in the period) is skipped: it cannot touch the robot.

Classification (at the first instant of contact :math:`s^*`, :math:`q` the point of the
obstacle nearest to :math:`p(s^*)`, :math:`n` the unit vector from :math:`p` towards the
obstacle): the robot's approach speed :math:`a_r = v_r\cdot n` and the obstacle's
:math:`a_o = -v_o(q)\cdot n`, :math:`v_o(q)` the velocity of the obstacle's material point at
:math:`q` (``Obstacle.point_velocity``, times :math:`\kappa_j`).  ``ROBOT_FAULT`` when
:math:`a_r > 0` and :math:`a_r > a_o` (the robot drove into a static, slower or receding
obstacle), else ``OBSTACLE_FAULT`` (the obstacle ran into a robot that was standing,
escaping or slower).
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely

__all__ = ["COLLISION_TOL", "RESOLUTION", "Contact", "ContactClass", "ContactTracker"]

#: A clearance below ``-COLLISION_TOL`` [m] is a contact or collision (absorbs rounding of an
#: exact touch); the owner of the rule, also used by the sampled check of the simulator.
COLLISION_TOL = 1e-9
#: Bisection stops when the relative travel over an interval is below this [m]: contacts
#: deeper than COLLISION_TOL + RESOLUTION / 2 are never missed.
RESOLUTION = 1e-5
#: Initial grid: relative travel per interval [m] before bisection.
COARSE_STEP = 0.02


class ContactClass(enum.Enum):
    """Who caused a continuous-time contact (module docstring)."""

    ROBOT_FAULT = "robot_fault"
    OBSTACLE_FAULT = "obstacle_fault"


@dataclass(frozen=True)
class Contact:
    """One continuous-time contact: an interval of time with clearance below -COLLISION_TOL.

    Attributes
    ----------
    time : float
        First instant found in contact [s].
    end : float
        Last instant found in contact [s].
    obstacle : str
    index : int
        Obstacle index in the scenario.
    depth : float
        Largest penetration found (robot disc into the true obstacle) [m].
    cls : ContactClass
    robot_approach, obstacle_approach : float
        :math:`a_r` and :math:`a_o` at onset [m/s] (module docstring).
    """

    time: float
    end: float
    obstacle: str
    index: int
    depth: float
    cls: ContactClass
    robot_approach: float
    obstacle_approach: float

    def to_dict(self) -> dict[str, Any]:
        return {"time": self.time, "end": self.end, "obstacle": self.obstacle,
                "index": self.index, "depth": self.depth, "class": self.cls.value,
                "robot_approach": self.robot_approach,
                "obstacle_approach": self.obstacle_approach}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Contact:
        return cls(time=float(d["time"]), end=float(d["end"]), obstacle=str(d["obstacle"]),
                   index=int(d["index"]), depth=float(d["depth"]),
                   cls=ContactClass(d["class"]), robot_approach=float(d["robot_approach"]),
                   obstacle_approach=float(d["obstacle_approach"]))


def _nearest_normal(obstacle: Any, p: np.ndarray, tau: float) -> tuple[np.ndarray, np.ndarray]:
    """Nearest obstacle point q to p and the unit vector n from p towards the obstacle."""
    if getattr(obstacle, "kind", "") == "circle":
        c, _ = obstacle.pose(tau)
        d = c - p
        L = math.hypot(*d)
        n = d / L if L > 0 else np.array([1.0, 0.0])
        return c - n * obstacle.radius, n
    poly = obstacle.at(tau)
    pt = shapely.Point(p)
    q = np.asarray(shapely.shortest_line(poly.exterior, pt).coords[0])
    d = q - p
    L = math.hypot(*d)
    if L == 0:
        c, _ = obstacle.pose(tau)
        d = c - p
        L = math.hypot(*d) or 1.0
        return q, d / L
    inside = bool(shapely.contains_xy(poly, p[0], p[1]))
    return q, (-d / L if inside else d / L)


class ContactTracker:
    """Finds and merges continuous-time contacts period by period (module docstring).

    Parameters
    ----------
    obstacles : sequence of Obstacle
        The true (undilated) obstacles.
    radius : float
        Robot radius ``a``.
    """

    def __init__(self, obstacles: Sequence[Any], radius: float) -> None:
        self.obstacles = tuple(obstacles)
        self.radius = float(radius)
        self.contacts: list[Contact] = []
        self._open: dict[int, dict[str, Any]] = {}

    def _close(self, j: int) -> None:
        ev = self._open.pop(j, None)
        if ev is not None:
            self.contacts.append(Contact(**ev))

    def period(self, t: float, dt: float, position: Callable[[float], np.ndarray],
               v_robot: np.ndarray, tau: np.ndarray, rate: np.ndarray,
               segment_clearance: np.ndarray) -> float:
        """Check the period ``[t, t + dt]``; returns the smallest clearance found.

        Parameters
        ----------
        t, dt : float
        position : callable
            ``s -> p(s)`` for ``s in [0, dt]``.
        v_robot : ndarray, shape (2,)
            Robot velocity over the period (the constant :math:`v_r`).
        tau, rate : ndarray, shape (n,)
            Obstacle clocks at ``t`` and their rates :math:`\\kappa_j`.
        segment_clearance : ndarray, shape (n,)
            Sampled clearance of the travelled segment against the poses at ``tau``.
        """
        a = self.radius
        vr = float(np.hypot(*v_robot))
        best = math.inf
        for j, o in enumerate(self.obstacles):
            V = float(rate[j]) * o.max_point_speed(tau[j], tau[j] + rate[j] * dt)
            if segment_clearance[j] - V * dt > COLLISION_TOL and j not in self._open:
                best = min(best, float(segment_clearance[j] - V * dt))
                continue
            L = vr + V

            def c(s: float, j: int = j, o: Any = o) -> float:
                return o.distance(position(s), tau[j] + rate[j] * s) - a

            n0 = max(2, math.ceil(L * dt / COARSE_STEP)) if L > 0 else 2
            nodes = {float(s): c(float(s)) for s in np.linspace(0.0, dt, n0 + 1)}
            stack = [(float(s0), float(s1)) for s0, s1 in
                     zip(np.linspace(0.0, dt, n0 + 1)[:-1], np.linspace(0.0, dt, n0 + 1)[1:],
                         strict=True)]
            low = min(nodes.values())
            while stack:
                s0, s1 = stack.pop()
                h = s1 - s0
                lb = 0.5 * (nodes[s0] + nodes[s1] - L * h)
                # free so far: look for a contact; in contact: for the deepest point
                threshold = -COLLISION_TOL if low >= -COLLISION_TOL else low - 0.5 * RESOLUTION
                if lb >= threshold or L * h <= RESOLUTION:
                    continue
                sm = 0.5 * (s0 + s1)
                nodes[sm] = c(sm)
                low = min(low, nodes[sm])
                stack += [(s0, sm), (sm, s1)]
            ss = sorted(nodes)
            vals = np.array([nodes[s] for s in ss])
            best = min(best, float(vals.min()))
            prev_free: float | None = None
            for s, v in zip(ss, vals, strict=True):
                if v >= -COLLISION_TOL:
                    if j in self._open:
                        self._close(j)
                    prev_free = s
                    continue
                if j in self._open:
                    ev = self._open[j]
                    ev["end"] = t + s
                    ev["depth"] = max(ev["depth"], float(-v))
                    continue
                s_on = prev_free if prev_free is not None else s
                tau_on = tau[j] + rate[j] * s_on
                p_on = position(s_on)
                q, n = _nearest_normal(o, p_on, tau_on)
                a_r = float(v_robot @ n)
                a_o = -float(rate[j] * (o.point_velocity(q, tau_on) @ n))
                cls = (ContactClass.ROBOT_FAULT if a_r > 1e-9 and a_r > a_o
                       else ContactClass.OBSTACLE_FAULT)
                self._open[j] = {"time": t + s, "end": t + s, "obstacle": o.name, "index": j,
                                 "depth": float(-v), "cls": cls, "robot_approach": a_r,
                                 "obstacle_approach": a_o}
        return best

    def finish(self) -> tuple[Contact, ...]:
        """Close the open contacts; all contacts in time order."""
        for j in list(self._open):
            self._close(j)
        return tuple(sorted(self.contacts, key=lambda c: (c.time, c.index)))

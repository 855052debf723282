r"""A standing car gives way to a mover whose lane covers it (liveness.md, mechanism 47).

A mover that reaches the robot is held by the paper's Assumption 2 (the simulator keeps it
still while its next pose would touch :math:`p`): a car that stands in the lane of a walker
keeps that walker for as long as it stands, and more walkers join until no certified input
or plan is left (liveness.md §43: 54 of 70 `crowd` car misses).  So the car does not stand
in a lane a mover is about to sweep over it: it drives out of the lane, certified.

*Lanes.*  The obstacles reach the controller as polygons (dilated by the robot radius), in
the simulator's order; between two calls :math:`\Delta t` apart with the same count, the
centroid finite difference :math:`w_j = (c_j(t) - c_j(t - \Delta t))/\Delta t` is obstacle
:math:`j`'s velocity (no model: :mod:`tunnelqp.velocity` does the same with matching).  An
obstacle that has moved (:math:`\|w_j\| >` ``GIVE_VMIN``) keeps its last moving velocity
:math:`v_j` while it stands (a held walker keeps the lane it walked).  With :math:`R_j` the
radius of the smallest circle round its polygon, :math:`\hat v_j = v_j/\|v_j\|`, :math:`n_j
\perp \hat v_j` and :math:`r = p - c_j`, the car at :math:`p` is *in the lane* of :math:`j`
when

.. math:: |r\cdot n_j| < R_j + m, \qquad -R_j < r\cdot\hat v_j \le R_j + \|v_j\|\,T,

:math:`m` = ``GIVE_MARGIN``, :math:`T` = ``GIVE_TIME``: the mover's disc, continued along its
velocity, reaches :math:`p` within :math:`T` (or is there already, held).

*Rule.*  When the input chosen at this step (the MPC's, an escape's or a turn step's; not an
arrival's or the hold at the goal: ``allowed``) moves the car less than ``GIVE_STAND`` and
the car is in some mover's lane, the car drives along its heading for up to ``GIVE_STEPS``
steps, the wheel steered as the replaced input steers it (a turn's steering swap goes on),
in the gear whose point :math:`p \pm` ``GIVE_LOOK`` :math:`\hat h` lies in fewer lanes than
:math:`p` (ties: the fewer lanes, then the smaller summed depth :math:`R_j + m - |r\cdot
n_j|`, then away from the movers' centroids along :math:`\hat h`); when neither gear frees a
lane it does nothing (standing is then no worse).  Each step is the first speed of
``GIVE_SPEEDS`` that passes :func:`tunnelqp.escape.step_certified` with the end at least
min(``keep``, clearance) from this step's obstacles (none passes: it stops); it stops when
the car is out of every lane.  A running multi-point turn is not reset: it counts what was
applied (:meth:`tunnelqp.turn.MultipointTurn.applied`).  No certificate changes: every such
input passes the turn step's own test against the obstacles of its own step.  A static
world has no mover, so nothing changes there, nor for robots that turn in place.  The
controller calls it in the unaware mode only (``v_obs_max`` unset): the aware mode plans
around the sweeps of movers coming at the car, and the give-way undid its liveness fix
there (liveness.md 32, 47).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import shapely

from tunnelqp.escape import clearance, step_certified
from tunnelqp.world import obstacle_polygons

__all__ = ["GIVE_LOOK", "GIVE_MARGIN", "GIVE_SPEEDS", "GIVE_STAND", "GIVE_STEPS", "GIVE_TIME",
           "GIVE_VMIN", "GiveWay", "in_lanes", "lane_radii"]

#: Centroid speed [m/s] above which an obstacle counts as moving.
GIVE_VMIN = 0.05
#: Lateral margin [m] of a lane beyond the mover's circumradius.
GIVE_MARGIN = 0.05
#: Horizon [s]: a mover whose disc reaches the car within it is about to be held.
GIVE_TIME = 1.0
#: A chosen input that moves the car less than this [m] leaves it standing.
GIVE_STAND = 0.01
#: Steps of one give-way at most.
GIVE_STEPS = 8
#: Look-ahead [m] along the heading at which the two gears' lanes are compared.
GIVE_LOOK = 0.6
#: Speeds [m/s] tried, fastest first.
GIVE_SPEEDS = (0.5, 0.25, 0.1)


def in_lanes(q: np.ndarray, centroids: np.ndarray, velocities: np.ndarray,
             radii: np.ndarray) -> np.ndarray:
    """Depth :math:`R_j + m - |r\\cdot n_j|` of the point ``q`` in each mover's lane (module
    docstring), 0 where ``q`` is outside it or the obstacle has no velocity."""
    speed = np.hypot(velocities[:, 0], velocities[:, 1])
    ok = speed > 0.0
    vh = np.zeros_like(velocities)
    vh[ok] = velocities[ok] / speed[ok, None]
    r = q[None, :] - centroids
    along = r[:, 0] * vh[:, 0] + r[:, 1] * vh[:, 1]
    lat = np.abs(r[:, 0] * vh[:, 1] - r[:, 1] * vh[:, 0])
    depth = radii + GIVE_MARGIN - lat
    inside = ok & (depth > 0.0) & (along > -radii) & (along <= radii + speed * GIVE_TIME)
    return np.where(inside, depth, 0.0)


def lane_radii(polys: np.ndarray, centroids: np.ndarray, velocities: np.ndarray,
               points: tuple[np.ndarray, ...]) -> np.ndarray:
    r"""The radii :math:`R_j` that :func:`in_lanes` needs at ``points``: GEOS's minimum
    bounding radius of each mover (a nonzero row of ``velocities``) whose lane may hold one
    of the points, an upper bound of it for the others, 0 for the obstacles that have not
    moved (no lane).

    The bound is :math:`\bar R_j = (1 + 10^{-9})\max_v \lVert v - c_j\rVert` over the
    vertices :math:`v` (the disc about the centroid through the farthest vertex holds the
    polygon, so the smallest one is no larger; the factor covers the rounding of both radii,
    ~1e-16 of them).  Every test of :func:`in_lanes` is monotone in :math:`R_j`, also in
    floats (sums and compares), so a point outside the lane of :math:`\bar R_j` is outside
    that of :math:`R_j`: each point's depths are those of the exact radii.  GEOS's minimum
    bounding circle costs ~30 us a 64-gon, ~0.6 ms for the walkers of a ``crowd`` scene at
    every standing step; the bound decides most of them with one coordinate read."""
    radii = np.zeros(len(polys))
    moved = np.flatnonzero(np.any(velocities != 0.0, axis=1))
    if len(moved) == 0:
        return radii
    xy, where = shapely.get_coordinates(polys[moved], return_index=True)
    d = xy - centroids[moved][where]
    far = np.zeros(len(moved))
    np.maximum.at(far, where, np.hypot(d[:, 0], d[:, 1]))
    radii[moved] = far * (1.0 + 1e-9)
    near = np.zeros(len(polys), dtype=bool)
    for q in points:
        near |= in_lanes(q, centroids, velocities, radii) > 0.0
    exact = np.flatnonzero(near)
    if len(exact):
        radii[exact] = shapely.minimum_bounding_radius(polys[exact])
    return radii


class GiveWay:
    """The give-way of a standing car in a mover's lane (module docstring); one per run."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Forget the obstacles seen and any give-way running."""
        self._c: np.ndarray | None = None
        self._v = np.zeros((0, 2))
        self._t = -math.inf
        self._gear = 0
        self._left = 0

    def _observe(self, t: float, dt: float, polys: np.ndarray) -> np.ndarray:
        """Update the velocities from the centroids of ``polys``; returns the centroids."""
        c = shapely.get_coordinates(shapely.centroid(polys)) if len(polys) else np.zeros((0, 2))
        if self._c is not None and len(self._c) == len(c) and math.isclose(self._t + dt, t):
            w = (c - self._c) / dt
            moving = np.hypot(w[:, 0], w[:, 1]) > GIVE_VMIN
            self._v[moving] = w[moving]
        else:
            self._v = np.zeros((len(c), 2))
        self._c, self._t = c, t
        return c

    def step(self, robot: Any, x: np.ndarray, t: float, dt: float, obstacles: Any,
             u: np.ndarray, keep: float, allowed: bool = True) -> np.ndarray | None:
        """A certified give-way input replacing ``u``, or None (module docstring)."""
        polys = np.asarray(obstacle_polygons(obstacles, t), dtype=object)
        c = self._observe(t, dt, polys)
        if (not allowed or robot.turns_in_place or robot.heading(x) is None
                or not np.any(self._v)):
            self._left = 0
            return None
        pos = np.asarray(robot.h(x), dtype=float)
        if self._left == 0 and float(np.hypot(*(robot.h(robot.f(x, u, dt)) - pos))) >= GIVE_STAND:
            return None  # the car moves: it is not standing in a lane (tested first: cheap)
        th = float(robot.heading(x))
        h = np.array([math.cos(th), math.sin(th)])
        radii = lane_radii(polys, c, self._v, (pos, pos + GIVE_LOOK * h, pos - GIVE_LOOK * h))
        depth = in_lanes(pos, c, self._v, radii)
        if not np.any(depth > 0.0):
            self._left = 0
            return None
        if self._left == 0:
            self._gear = self._choose(pos, h, c, radii, depth, float(robot.u_min[0]) < 0.0)
            if self._gear == 0:
                return None  # neither gear leaves a lane: standing is no worse
            self._left = GIVE_STEPS
        c0 = min(keep, clearance(polys, pos))
        for v in GIVE_SPEEDS:
            ug = np.array(u, dtype=float)  # (the wheel as the replaced input steers it)
            ug[0] = self._gear * v
            if step_certified(robot, x, ug, dt, polys, c0):
                self._left -= 1
                return ug
        self._left = 0
        return None

    def _choose(self, pos: np.ndarray, h: np.ndarray, c: np.ndarray, radii: np.ndarray,
                depth: np.ndarray, reverse: bool) -> int:
        """The gear (+1 forward, -1 reverse) whose look-ahead point lies in fewer lanes
        than ``pos`` does and fewer than the other gear's; 0 when neither frees a lane."""
        best: tuple[float, float, float] | None = None
        gear = 0
        now = float(np.count_nonzero(depth > 0.0))
        threat = depth > 0.0
        side = float(np.sum((c[threat] - pos) @ h))  # where the movers lie along the heading
        for g in ((1, -1) if reverse else (1,)):
            d = in_lanes(pos + g * GIVE_LOOK * h, c, self._v, radii)
            key = (float(np.count_nonzero(d > 0.0)), float(d.sum()), g * side)
            if key[0] < now and (best is None or key < best):
                best, gear = key, g
        return gear

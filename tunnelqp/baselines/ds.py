r"""Pure dynamical-system (DS) baseline for the omnidirectional robot.

The controller the paper starts from (section II-B): after the workspace modification, the
robot velocity is the normalised guiding field itself,

.. math:: u = v_{max}\,\bar\eta(p, r_g, \mathcal O^\star),

shortened (halved) until the segment travelled in one period, :math:`[p, p + \Delta t\,u]`,
stays outside every star obstacle.  Since :math:`\mathcal F^\star \subset \mathcal F^\rho
\subset \mathcal F`, every step is collision-free by construction.  When the robot is closer
than :math:`\rho` to an obstacle (inside the star world), it first moves straight towards the
initial reference :math:`r_0` along a segment checked against the obstacles themselves.
Near :math:`r_g` the step is shortened to land on it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely

from tunnelqp.errors import InvalidParameterError, InvalidRobotError, RobotInCollisionError
from tunnelqp.field import distance_gamma, pack_world, segments_clear
from tunnelqp.field import field as guiding_field
from tunnelqp.params import ControllerParams

__all__ = ["DSController", "DSStepInfo"]


@dataclass(frozen=True, eq=False)
class DSStepInfo:
    """What one :class:`DSController` step did.

    Attributes
    ----------
    t : float
    u : ndarray, shape (2,)
        Applied velocity.
    status : str
        ``"ok"`` (moving along the field), ``"to_r0"`` (moving back into the star world's free
        space), ``"at_goal"``, ``"blocked"`` (no clear step found: standing still) or
        ``"in_collision"`` (workspace modification reported the robot too close: standing
        still).
    rho : float
    r0, rg : ndarray, shape (2,)
    world : StarWorld or None
    shortened : int
        How many times the step was halved to keep the segment clear.
    statuses : dict of str to str
    timings : dict of str to float
        Seconds per stage (``workspace``, ``field``, ``total``).
    """

    t: float
    u: np.ndarray
    status: str
    rho: float
    r0: np.ndarray
    rg: np.ndarray
    world: Any
    shortened: int = 0
    statuses: dict[str, str] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)


class DSController:
    """Guiding-field velocity controller for :class:`~tunnelqp.robots.Omnidirectional`.

    Parameters
    ----------
    robot : Omnidirectional
        ``u = (vx, vy)``, ``f(x, u) = x + dt u``, speed ``vmax``.
    params : ControllerParams, optional
        Uses ``rho0, gamma, rho_min, epsilon, make_convex, dt, crep, reactivity,
        workspace_budget``.
    goal_tol : float
        Distance to ``rg`` at which the robot stops.
    max_halvings : int
        Step halvings tried before standing still.
    """

    def __init__(self, robot: Any, params: ControllerParams | None = None, *,
                 goal_tol: float = 1e-6, max_halvings: int = 30) -> None:
        if getattr(robot, "model", None) != "omnidirectional":
            raise InvalidRobotError(
                f"DSController needs an omnidirectional robot, got {type(robot).__name__}"
            )
        if params is None:
            params = ControllerParams()
        if not isinstance(params, ControllerParams):
            raise InvalidParameterError("params must be a ControllerParams")
        if not goal_tol > 0 or int(max_halvings) < 0:
            raise InvalidParameterError("goal_tol must be > 0 and max_halvings >= 0")
        self.robot = robot
        self.params = params
        self.goal_tol = float(goal_tol)
        self.max_halvings = int(max_halvings)
        self.reset()

    def reset(self) -> None:
        """Forget the previous star world and reseed the workspace jitter generator."""
        self._world = None
        self._rng = np.random.default_rng(0)

    def step(self, x: Any, obstacles: Any, goal: Any, t: float = 0.0
             ) -> tuple[np.ndarray, DSStepInfo]:
        """Velocity for state ``x`` (position) among ``obstacles`` (dilated by the radius)."""
        from tunnelqp.workspace import modify_workspace, obstacle_polygons

        tic = time.perf_counter()
        robot, prm = self.robot, self.params
        x = np.asarray(x, dtype=float)
        if x.shape != (robot.nx,) or not np.all(np.isfinite(x)):
            raise InvalidRobotError(f"state x must be a finite (px, py), got {x.tolist()!r}")
        goal = np.asarray(goal, dtype=float)
        if goal.shape != (2,) or not np.all(np.isfinite(goal)):
            raise InvalidParameterError(f"goal must be a finite (x, y) pair, got {goal.tolist()!r}")
        p = robot.h(x)
        dt = prm.dt
        timings: dict[str, float] = {}
        zero = np.zeros(2)

        t0 = time.perf_counter()
        try:
            world = modify_workspace(
                obstacles, p, goal, t, rho0=prm.rho0, gamma=prm.gamma, rho_min=prm.rho_min,
                epsilon=prm.epsilon, make_convex=prm.make_convex, budget=prm.workspace_budget,
                previous=self._world, rng=self._rng,
            )
        except RobotInCollisionError as err:
            timings["workspace"] = time.perf_counter() - t0
            timings["total"] = time.perf_counter() - tic
            return zero, DSStepInfo(float(t), zero, "in_collision", float("nan"), p, goal, None,
                                    statuses={"workspace": str(err)}, timings=timings)
        timings["workspace"] = time.perf_counter() - t0
        self._world = world

        t0 = time.perf_counter()
        pw = pack_world(world)
        rg = np.asarray(world.rg, dtype=float)
        vstep = robot.vmax * dt
        status = "ok"
        halvings = 0
        to_goal = rg - p
        dist_goal = float(np.hypot(*to_goal))
        inside = pw.n > 0 and float(distance_gamma(pw, p).min()) <= 1.0
        u = zero
        if dist_goal <= self.goal_tol:
            status = "at_goal"
        elif inside:
            # closer than rho to an obstacle: head for r0 on a segment clear of the obstacles
            status = "to_r0"
            d = np.asarray(world.r0, dtype=float) - p
            length = float(np.hypot(*d))
            if length > 0:
                step = d * min(1.0, vstep / length)
                occupied = shapely.union_all(obstacle_polygons(obstacles, t))
                shapely.prepare(occupied)

                def free(seg: np.ndarray) -> bool:
                    return not occupied.intersects(shapely.LineString([p, p + seg]))

                ok = free(step)
                while not ok and halvings < self.max_halvings:
                    step = 0.5 * step
                    halvings += 1
                    ok = free(step)
                if ok:
                    u = step / dt
                else:
                    status = "blocked"
        else:
            if dist_goal <= vstep:
                step = to_goal
            else:
                step = vstep * guiding_field(pw, p, rg, crep=prm.crep,
                                             reactivity=prm.reactivity)[0]
            clear = bool(segments_clear(pw, p, p + step)[0])
            while not clear and halvings < self.max_halvings:
                step = 0.5 * step
                halvings += 1
                clear = bool(segments_clear(pw, p, p + step)[0])
            if clear:
                u = step / dt
            else:
                status = "blocked"
        u = np.clip(u, robot.u_min, robot.u_max)  # no-op for unit field * vmax (disc in box)
        timings["field"] = time.perf_counter() - t0
        timings["total"] = time.perf_counter() - tic
        info = DSStepInfo(
            t=float(t), u=u, status=status, rho=float(world.rho), r0=world.r0, rg=rg,
            world=world, shortened=halvings,
            statuses={"workspace": world.status, "ds": status}, timings=timings,
        )
        return u, info

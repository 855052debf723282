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

import enum
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely

from tunnelqp.clock import clocked
from tunnelqp.clock import now as clock_now
from tunnelqp.errors import InvalidParameterError, InvalidRobotError, RobotInCollisionError
from tunnelqp.field import distance_gamma, pack_world, segments_clear
from tunnelqp.field import field as guiding_field
from tunnelqp.params import ControllerParams
from tunnelqp.stepinfo import StageStatus, StepStatus
from tunnelqp.validation import ObstacleChecker, check_point, check_time

__all__ = ["DSController", "DSStatus", "DSStepInfo"]


class DSStatus(enum.StrEnum):
    """What the DS stage of one step did (``DSStepInfo.stages["ds"].status``)."""

    OK = "ok"  #: moving along the guiding field
    TO_R0 = "to_r0"  #: closer than rho to an obstacle: moving back towards r0
    AT_GOAL = "at_goal"  #: within ``goal_tol`` of r_g: standing still
    FALLBACK = "fallback"  #: no clear step after the halvings: standing still


@dataclass(frozen=True, eq=False)
class DSStepInfo:
    """What one :class:`DSController` step did.

    Attributes
    ----------
    t : float
    u : ndarray, shape (2,)
        Applied velocity (a read-only copy of the returned array).
    status : StepStatus
        ``"ok"`` when the applied input is the guiding-field step, ``"fallback"`` otherwise
        (moving back towards r0, standing at the goal, no clear step, robot in collision); the
        detail is in ``stages``.
    rho : float
    r0, rg : ndarray, shape (2,)
    world : StarWorld or None
    shortened : int
        How many times the step was halved to keep the segment clear.
    statuses : dict of str to str
        Stage statuses as text: ``str`` of ``stages``.
    timings : dict of str to float
        Seconds per stage (``workspace``, ``field``, ``total``).
    stages : dict of str to StageStatus
        The structured stage statuses, as in :class:`~tunnelqp.stepinfo.StepInfo`:
        ``workspace`` (the star world's status and reason, or ``robot_in_collision``) and
        ``ds`` (a :class:`DSStatus` and its reason).
    """

    t: float
    u: np.ndarray
    status: StepStatus
    rho: float
    r0: np.ndarray
    rg: np.ndarray
    world: Any
    shortened: int = 0
    statuses: dict[str, str] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    stages: dict[str, StageStatus] = field(default_factory=dict)

    @property
    def fallback(self) -> bool:
        """True when the applied input is not the guiding-field step."""
        return self.status != StepStatus.OK

    def __repr__(self) -> str:
        ms = {k: round(1e3 * v, 3) for k, v in self.timings.items()}
        return (f"DSStepInfo(t={self.t:g}, status={self.status!r}, rho={self.rho:.4g}, "
                f"u={np.round(self.u, 4).tolist()}, shortened={self.shortened}, "
                f"statuses={self.statuses}, timings_ms={ms})")


def _frozen(a: np.ndarray) -> np.ndarray:
    """A read-only copy: the info keeps what was applied even if the caller edits ``u``."""
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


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
        self._t_prev: float | None = None
        self._check_obstacles = ObstacleChecker()
        self._rng = np.random.default_rng(0)

    @clocked
    def step(self, x: Any, obstacles: Any, goal: Any, t: float = 0.0
             ) -> tuple[np.ndarray, DSStepInfo]:
        """Velocity for state ``x`` (position) among ``obstacles`` (dilated by the radius).

        Raises
        ------
        InvalidRobotError, InvalidParameterError, InvalidObstacleError, InvalidTimeError
            A malformed state, goal or obstacle list (naming the item), or ``t`` earlier than
            the previous step's without :meth:`reset`.
        """
        from tunnelqp.world.workspace import modify_workspace, obstacle_polygons

        tic = clock_now()
        robot, prm = self.robot, self.params
        x = robot.check_state(x)
        goal = check_point(goal, "goal", InvalidParameterError)
        t = check_time(t, self._t_prev)
        obstacles = self._check_obstacles(obstacles, t)
        self._t_prev = t
        p = robot.h(x)
        dt = prm.dt
        timings: dict[str, float] = {}
        zero = np.zeros(2)

        t0 = clock_now()
        try:
            world = modify_workspace(
                obstacles, p, goal, t, rho0=prm.rho0, gamma=prm.gamma, rho_min=prm.rho_min,
                epsilon=prm.epsilon, make_convex=prm.make_convex, budget=prm.workspace_budget,
                previous=self._world, rng=self._rng, validated=True,
            )
        except RobotInCollisionError as err:
            timings["workspace"] = clock_now() - t0
            timings["total"] = clock_now() - tic
            stages = {"workspace": StageStatus("robot_in_collision", str(err))}
            return zero, DSStepInfo(float(t), _frozen(zero), StepStatus.FALLBACK, float("nan"), p,
                                    goal, None, statuses={k: str(v) for k, v in stages.items()},
                                    timings=timings, stages=stages)
        timings["workspace"] = clock_now() - t0
        self._world = world

        t0 = clock_now()
        pw = pack_world(world)
        rg = np.asarray(world.rg, dtype=float)
        vstep = robot.vmax * dt
        status = DSStatus.OK
        halvings = 0
        to_goal = rg - p
        dist_goal = float(np.hypot(*to_goal))
        inside = pw.n > 0 and float(distance_gamma(pw, p).min()) <= 1.0
        u = zero
        if dist_goal <= self.goal_tol:
            status = DSStatus.AT_GOAL
        elif inside:
            # closer than rho to an obstacle: head for r0 on a segment clear of the obstacles
            status = DSStatus.TO_R0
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
                    status = DSStatus.FALLBACK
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
                status = DSStatus.FALLBACK
        u = np.clip(u, robot.u_min, robot.u_max)  # no-op for unit field * vmax (disc in box)
        timings["field"] = clock_now() - t0
        timings["total"] = clock_now() - tic
        reason = (f"no clear step after {self.max_halvings} halvings"
                  if status is DSStatus.FALLBACK else "")
        stages = {"workspace": StageStatus(world.status, world.reason or ""),
                  "ds": StageStatus(status, reason)}
        info = DSStepInfo(
            t=float(t), u=_frozen(u),
            status=StepStatus.OK if status is DSStatus.OK else StepStatus.FALLBACK,
            rho=float(world.rho), r0=world.r0, rg=rg, world=world, shortened=halvings,
            statuses={k: str(v) for k, v in stages.items()}, timings=timings, stages=stages,
        )
        return u, info

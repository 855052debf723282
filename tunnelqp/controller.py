"""TunnelController: workspace modification -> reference path -> tunnel MPC, per step.

:class:`TunnelController` runs the paper's pipeline once per sampling instant and returns the
input with a :class:`StepInfo`; its parameters are :class:`tunnelqp.params.ControllerParams`
(re-exported here).
"""

from __future__ import annotations

import copy
import math
import time
import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np
import shapely

from tunnelqp.arrival import ARRIVAL, HELD, CarArrival
from tunnelqp.clock import clocked
from tunnelqp.clock import now as clock_now
from tunnelqp.errors import (
    BudgetWarning,
    GoalUnreachableWarning,
    InvalidParameterError,
    RobotInCollisionError,
    StageFailureWarning,
    caller_stacklevel,
)
from tunnelqp.escape import (
    EscapeKind,
    EscapeReason,
    clearance,
    escape_input,
    realign_input,
)
from tunnelqp.field import WorldPacker
from tunnelqp.geometry.certain import PolylineChecker, certainly_valid_polygons
from tunnelqp.giveway import GiveWay
from tunnelqp.manoeuvre import warm_up as manoeuvre_warm_up
from tunnelqp.mpc import TunnelMPC
from tunnelqp.params import ControllerParams
from tunnelqp.path import reference_path, tunnel_radius
from tunnelqp.stall import StallMonitor, StepKind
from tunnelqp.stepinfo import GoalStatus, StageStatus, StepInfo, StepStatus
from tunnelqp.sweep import (
    PhaseGuard,
    approaching_sweeps,
    in_reach,
    swept_obstacles,
    within_reach,
)
from tunnelqp.sweepflat import pose_centroids, poses_flat
from tunnelqp.turn import ALIGNED, SHORT_PATH, MultipointTurn
from tunnelqp.validation import ObstacleChecker, check_point, check_time
from tunnelqp.velocity import VelocityEstimator
from tunnelqp.world import WorldCache, modify_workspace, obstacle_polygons
from tunnelqp.world.detour import floor_fraction

__all__ = ["ControllerParams", "GoalStatus", "StageStatus", "StepInfo", "StepStatus",
           "TunnelController"]


#: Why a velocity-aware step stands: its input, planned on the poses at t (the paper's
#: guarantee), is not certified in continuous time against the sweeps within the robot's
#: reach, nor is an escape; a robot that stands cannot drive into an obstacle
#: (tunnelqp.contacts: every contact it has is the obstacle's fault).
_NOT_CERTIFIED = ("the input from the poses at t is not certified in continuous time (a sweep "
                  "within reach), nor an escape: standing")
#: A step shorter than this fraction of dp_max counts as standing (the realign, the hairpin cut).
_CREEP = 0.05


class TunnelController:
    r"""The paper's motion control scheme, one call per sampling instant.

    Each :meth:`step` runs the three stages of the paper's Fig. 1 and returns the input to apply:

    1. workspace modification (Algorithm 1): clearance :math:`\rho`, references
       :math:`r^0, r^g` and a disjoint star world :math:`\mathcal{O}^\star \subset` the
       complement of :math:`\mathcal{F}^\rho` (:func:`tunnelqp.workspace.modify_workspace`);
    2. the receding-horizon reference path :math:`r(s), s \in [0, N]`, integrated along the
       normalised guiding field and fitted by a polynomial :math:`\hat r` with a guaranteed
       error bound :math:`\epsilon` (:func:`tunnelqp.path.reference_path`);
    3. the tunnel-following MPC solved by real-time iteration
       (:class:`tunnelqp.mpc.TunnelMPC`), whose first input is certified on the exact model,
       with the tunnel radius :math:`e_{max} = \min(\rho - \epsilon, f\rho)`,
       :math:`f` = ``p0_fraction``.

    **Design change: the tunnel radius is capped at** :math:`f\rho` (the paper:
    :math:`\rho - \epsilon`).  With :math:`\mathcal P^0 = B(p, f\rho)\cap\mathcal F^\rho`
    (our P0 change, :func:`~tunnelqp.workspace.modify_workspace`) the clearance :math:`\rho` is
    kept only while the robot stays about :math:`(1-f)\rho` from the obstacles; a tunnel of
    radius :math:`\approx\rho` let the MPC cut a corner to within :math:`\epsilon` of an
    obstacle, which divided :math:`\rho` by 16 at the next step, and repeated corner cuts drove
    :math:`\rho` below ``rho_min`` with the robot stuck beside the obstacle (measured: the
    ``static_rho`` scene with starts moved by up to 10 cm).  With the cap a corner cut costs
    at most one halving of :math:`\rho`, and the trivial solution stays feasible:
    :math:`\|r^0 - p\| \le f\rho` = the tunnel radius (the tunnel polygon is turned towards
    :math:`r^0 - p`, :class:`~tunnelqp.mpc.TunnelMPC`).

    Warm starts carried between steps: the previous star world (reuse, kernel continuity),
    the previous path (reference buffering) and the previous MPC solution (shifted guess,
    solver warm start).  Every stage has a time budget; their sum is below ``dt``.

    Parameters
    ----------
    robot : tunnelqp.robots.Robot
        The robot model (its radius is *not* applied here: obstacles passed to :meth:`step`
        are already dilated by it, as the simulator does).
    params : ControllerParams, optional
        Tuning; defaults are the paper's Table I.
    rng : numpy.random.Generator, optional
        Source of any randomness in the star-world construction (seeded default).  Its state
        is recorded at construction and restored by :meth:`reset`, so runs repeat exactly.
    warmup : bool
        Run three steps on a small synthetic scene at construction, so that loading the
        numba kernels (from the on-disk cache, or compiling them once per machine) and the
        solver set-up do not eat the stage budgets of the first real step.  The warm-up's
        warm starts are then discarded.
    """

    def __init__(
        self,
        robot: Any,
        params: ControllerParams | None = None,
        *,
        rng: np.random.Generator | None = None,
        warmup: bool = True,
    ) -> None:
        self.robot = robot
        self.params = params if params is not None else ControllerParams()
        p = self.params
        if len(p.R) != robot.nu:
            raise InvalidParameterError(
                f"controller parameter R has {len(p.R)} entries but the robot "
                f"{type(robot).__name__} has {robot.nu} inputs"
            )
        self._kwargs: dict[str, tuple[ControllerParams, dict[str, Any]]] = {}
        self._rng = rng if rng is not None else np.random.default_rng(0)
        self._rng_state = copy.deepcopy(self._rng.bit_generator.state)
        self._stall = StallMonitor(p.dt)
        self.mpc = TunnelMPC(robot, **p.stage_kwargs("mpc"))
        self._velocities = VelocityEstimator()
        self._estimate = None
        self.reset()
        if warmup:
            self._warmup()
            self.reset()

    @property
    def turn(self) -> MultipointTurn:
        """The car's multi-point turn (:class:`tunnelqp.turn.MultipointTurn`; state kept
        between steps), for monitoring: ``active``, ``reason``, ``gear``, ``travelled``."""
        return self._turn

    @property
    def accepts_motion(self) -> bool:
        """True when velocity-aware (``v_obs_max`` set): the simulator then passes obstacles
        with their motion (``at``, ``swept``) instead of polygons."""
        return self.params.v_obs_max is not None

    def _warmup(self) -> None:
        """A few closed-loop steps beside a unit square with the robot's own model.

        Several steps, so that the code paths of a running controller (star-world reuse,
        path buffering, shifted MPC guess) are compiled too, not only those of a first step.
        """
        x = self.robot.initial_state(np.array([0.0, 0.0]), 0.0)
        square = shapely.box(1.0, -0.5, 2.0, 0.5)
        goal = np.array([3.0, 0.2])
        measured = []
        for k in range(4):
            c0, w0 = time.thread_time(), time.perf_counter()
            u, info = self.step(x, [square], goal, k * self.params.dt)
            cpu, wall = time.thread_time() - c0, time.perf_counter() - w0
            measured.append((info, min(1.0, cpu / wall) if wall > 0 else 1.0))
            x = self.robot.f(x, u, self.params.dt)
        manoeuvre_warm_up(self.robot, self.params.dt)  # (a car's planned turn: its search)
        self._warn_if_over_budget(measured[2:])

    def _warn_if_over_budget(self, measured: list[tuple[StepInfo, float]]) -> None:
        """Warn when a stage's cost exceeded 1.5 times its budget at every measured step.

        ``measured`` holds warm-up steps (after the first two: compilation or cache loading,
        solver set-up) with the step's CPU / wall time ratio.  The cost of a stage is its wall
        time times that ratio: on a machine shared with other processes the wall time is
        inflated by waiting for a core, which says nothing about the parameters.  The warm-up
        scene (one square) is the cheapest there is, so parameters over budget there (a long
        horizon, a high path degree) cannot meet it in any real scene: every step would be
        reported over budget and degrade.
        """
        p = self.params
        budgets = {"workspace": p.workspace_budget, "path": p.path_budget, "mpc": p.mpc_budget}
        for stage, budget in budgets.items():
            costs = [info.timings[stage] * ratio for info, ratio in measured
                     if stage in info.timings]
            if len(costs) < len(measured) or not costs:
                continue
            best = min(costs)
            if best > 1.5 * budget:
                warnings.warn(
                    f"tunnelqp: the {stage} stage took {1e3 * best:.1f} ms of CPU in the "
                    f"warm-up (best of {len(costs)} steps on a one-obstacle scene) against its "
                    f"{stage}_budget={1e3 * budget:g} ms (N={p.N}, degree={p.degree}, "
                    f"max_iterations={p.max_iterations}): expect it over budget at every step",
                    BudgetWarning, stacklevel=caller_stacklevel())

    def reset(self) -> None:
        """Forget all warm starts (previous star world, path, MPC solution, last input)."""
        self._world = None
        self._world_cache = WorldCache()
        self._path = None
        self._u_prev = None
        self._t_prev: float | None = None
        self._check_obstacles = ObstacleChecker(certify=certainly_valid_polygons)
        self._path_clear, self._pack = PolylineChecker(), WorldPacker()
        self._goal_warned: tuple[float, float] | None = None
        self._turn, self._arrival = MultipointTurn(self.params.plan_budget), CarArrival()
        self._give = GiveWay()  # a standing car out of a mover's lane (liveness.md 47)
        self._stall.reset()
        self._rng.bit_generator.state = copy.deepcopy(self._rng_state)
        self._velocities.reset()
        self.mpc.reset()

    @clocked
    def step(self, x, obstacles, goal, t: float = 0.0) -> tuple[np.ndarray, StepInfo]:
        """Compute the input for state ``x`` among ``obstacles`` towards ``goal`` at time ``t``.

        Parameters
        ----------
        x : array_like, shape (robot.nx,)
            Current robot state.
        obstacles : sequence or mapping of shapely.Polygon or tunnelqp.obstacles.Obstacle
            Obstacles at time ``t``, already dilated by the robot radius (objects with
            ``at(t)`` are evaluated at ``t``).  A mapping ``{id: obstacle}`` names them for
            the velocity estimates (else they are matched by nearest centroid).  With
            ``v_obs_max`` set each is replaced by a set containing its poses until ``t + dt``
            (:func:`tunnelqp.sweep.swept_obstacles`: the continuous-time guarantee).
        goal : array_like, shape (2,)
            Goal position :math:`p^g`.
        t : float
            Current time (used for obstacles with motion models, and recorded).

        Returns
        -------
        u : ndarray, shape (robot.nu,)
            The input to apply; always certified safe (see :class:`tunnelqp.mpc.MPCSolution`).
        info : StepInfo
            What every stage computed, with statuses and wall times.

        Raises
        ------
        InvalidRobotError, InvalidParameterError, InvalidObstacleError, InvalidTimeError
            Malformed state, goal or obstacles (the message names the item, e.g.
            ``obstacles[3]``), or ``t`` earlier than the previous step's without
            :meth:`reset`.  These are never turned into a fallback; run-time failures of a
            stage are (a certified stand-still input, reported in ``stages``).

        Examples
        --------
        A unicycle beside a square obstacle, one step towards a goal behind it:

        >>> import numpy as np, shapely
        >>> from tunnelqp import TunnelController, Unicycle
        >>> robot = Unicycle(radius=0.25)
        >>> ctrl = TunnelController(robot)  # warm-up: the first real step meets its budget
        >>> x = robot.initial_state([0.0, 0.0], 0.0)
        >>> u, info = ctrl.step(x, [shapely.box(1.0, -0.5, 2.0, 0.5)], [3.0, 0.2], t=0.0)
        >>> info.status, str(info.stages["mpc"])
        (<StepStatus.OK: 'ok'>, 'optimal')
        >>> u.shape
        (2,)
        """
        tic = clock_now()
        robot, p = self.robot, self.params
        # the input contract, outside the stages' safety net below: malformed input raises
        x = robot.check_state(x)
        goal = check_point(goal, "goal", InvalidParameterError)
        t = check_time(t, self._t_prev)
        ids = None
        if isinstance(obstacles, Mapping):  # {id: obstacle}: ids for the velocity estimate
            ids, obstacles = list(obstacles.keys()), list(obstacles.values())
        raw = obstacles
        flat = tb = None  # (the translated bodies' poses as flat rings, the items' classes:
        # tunnelqp.sweepflat)
        if p.v_obs_max is not None and isinstance(raw, (list, tuple)):
            # the poses at t of obstacles with motion models, in one batch
            obstacles, flat, tb = poses_flat(raw, t)
        obstacles = self._check_obstacles(obstacles, t)
        self._t_prev = t
        pos = robot.h(x)
        timings: dict[str, float] = {}
        world = path = None
        self._estimate = None
        attempts = [obstacles]
        notes: dict[str, StageStatus] = {}
        guard: PhaseGuard | None = None  # what the input must miss (a sweep within reach)
        if p.v_obs_max is not None:
            # velocity-aware (tunnelqp.sweep): each obstacle's set until t + dt, valid by
            # construction (convex sums, unions and buffers of the validated poses)
            t0 = clock_now()
            self._estimate = self._velocities.update(t, list(obstacles), ids,
                                                     pose_centroids(obstacles, flat))
            full = np.empty(len(obstacles), dtype=object)
            full[:] = swept_obstacles(raw, t, p.dt, p.v_obs_max, obstacles, tb)
            if not p.escape:  # the sweeps are the world; the poses the second attempt
                attempts.insert(0, full)
            else:
                # escapes on: plan around whole sweeps of obstacles coming at the robot, the
                # others' poses swept along their velocity; certify the input against the
                # phases of the sweeps within reach; inside a sweep escape first
                plan = approaching_sweeps(raw, full, obstacles, pos, t, p.dt, self._estimate,
                                          flat, tb)
                if any(s is not o for s, o in zip(plan, obstacles, strict=True)):
                    attempts.insert(0, plan)
                reach = robot.reach(x, p.dt)  # (once: the reach test and the phases)
                near = in_reach(full, pos, reach)  # (measured once: the sets and the phases)
                swept = within_reach(full, obstacles, pos, reach, near)
                if any(s is not o for s, o in zip(swept, obstacles, strict=True)):
                    guard = PhaseGuard(raw, swept, pos, reach, t, p.dt, p.v_obs_max,
                                       obstacles, near)
            timings["sweep"] = clock_now() - t0
        stage = "workspace"
        # the detour rule's floor by the robot unless given: a car's turns need the wider
        # tunnel (world.md 9); the sliver rule for every robot (liveness.md 17, 29)
        floor = (floor_fraction(robot.turns_in_place) if p.detour_floor is None
                 else p.detour_floor)
        t0 = clock_now()
        try:
            for attempt, obs in enumerate(attempts):
                try:
                    # a second attempt gets what is left of the stage budget
                    budget = (max(p.workspace_budget - (clock_now() - t0), 1e-3)
                              if attempt else p.workspace_budget)
                    world = modify_workspace(
                        obs, pos, goal, t, rho0=p.rho0, gamma=p.gamma, rho_min=p.rho_min,
                        epsilon=p.epsilon, make_convex=p.make_convex,
                        p0_fraction=p.p0_fraction, sliver_fraction=p.sliver_fraction,
                        detour_ratio=p.detour_ratio, detour_floor=floor,
                        detour_lineup=not robot.turns_in_place,
                        approach_reach=p.approach_reach,
                        budget=budget, previous=self._world, rng=self._rng,
                        cache=self._world_cache, validated=True)
                    break
                except RobotInCollisionError as err:
                    if attempt + 1 < len(attempts):
                        # inside a sweep of the world (A2' fails): a phase-certified escape
                        # (escapes on), else the poses at t (off: the paper's guarantee)
                        ue = (escape_input(robot, x, p.dt, guard.phases, cap=p.rho0)
                              if guard is not None and guard.phases is not None else None)
                        if ue is not None:
                            timings["workspace"] = clock_now() - t0
                            self._world = self._path = None
                            return self._halt(x, t, pos, goal, tic, timings, {"sweep": StageStatus(
                                "escape", f"robot inside an obstacle's sweep: {err}")}, escape=ue)
                        notes["sweep"] = StageStatus(
                            "fallback", f"robot inside an obstacle's sweep, poses at t used: {err}")
                        self._world = None
                        continue
                    # Already closer to an obstacle than any admissible clearance: nothing is
                    # certifiable except not moving, which cannot make it worse.
                    timings["workspace"] = clock_now() - t0
                    return self._halt(x, t, pos, goal, tic, timings,
                                      {**notes, "workspace": StageStatus("robot_in_collision",
                                                                         str(err))},
                                      obstacles=obstacles, guard=guard)
            timings["workspace"] = clock_now() - t0

            stage, t0 = "path", clock_now()
            kwargs = self._stage_kwargs("path")
            dp_max = robot.dp_max(p.dt)
            if kwargs.get("cut_hairpins", False) and (not robot.turns_in_place
                                                      or not self._standing(x, pos, dp_max)):
                # a hairpin is cut only for a robot that stands (its last input keeps it in
                # place): the tunnel of a path that turns back lets the MPC keep it standing
                # (docs/design/liveness.md, mechanism 10); a moving robot keeps the field path.
                # A car keeps it too: with the turn's trigger on the path length (mechanism
                # 14) a cut beside the goal drives it off again (bicycle_goal_beside)
                kwargs = {**kwargs, "cut_hairpins": False}
            if not robot.turns_in_place:  # a car keeps the field path: the goal chord may
                kwargs = {**kwargs, "goal_chord": False}  # need a tighter turn (mechanism 23)
            path = reference_path(  # the world packed once while it is reused
                self._pack(world), world.r0, world.rg, rho=world.rho, dp_max=dp_max,
                previous=self._path, p=pos,
                e_min=min(float(np.hypot(*(world.r0 - pos))), world.rho), **kwargs)
            clear = self._path_clear(world.dilated, path.samples)
            timings["path"] = clock_now() - t0
            if not clear:
                # independent check of the workspace stage's promise (the star world contains
                # the rho-dilated obstacles, so a path outside it keeps clearance rho)
                self._world = self._path = None
                return self._halt(x, t, pos, goal, tic, timings,
                                  {"workspace": _world_status(world),
                                   "path": StageStatus("fallback",
                                                       "path meets a rho-dilated obstacle")},
                                  world=world, path=path)

            stage, t0 = "mpc", clock_now()
            e_max = tunnel_radius(path.rho, path.epsilon, p.p0_fraction)
            # arrival: the path ends at the goal reference r^g inside the horizon; the error
            # costs then pull towards the goal itself (= r^g unless the goal was projected)
            # (not at a route waypoint: tunnelqp.world.route)
            arrive = p.arrival_weight > 0 and path.status == "converged" and float(
                np.hypot(*(path.samples[-1] - world.rg))) < 1e-3 and not world.waypoint
            sol = self.mpc.solve(x, self._u_prev, path.poly, e_max,
                                 stage_weight=p.arrival_weight if arrive else 0.0,
                                 target=goal if arrive else None)
            timings["mpc"] = clock_now() - t0
        except Exception as err:  # a run-time failure of a stage: degrade, do not crash
            timings[stage] = clock_now() - t0
            warnings.warn(f"tunnelqp: {stage} stage failed at t={t}: {type(err).__name__}: "
                          f"{err}; applying the stand-still input", StageFailureWarning,
                          stacklevel=caller_stacklevel())
            self._world = self._path = None
            self.mpc.reset()
            return self._halt(x, t, pos, goal, tic, timings,
                              {stage: StageStatus("error", f"{type(err).__name__}: {err}")},
                              world=world, path=path)

        u = np.array(sol.u, dtype=float)
        status = StepStatus.OK if sol.found else StepStatus.FALLBACK
        goal_status = self._goal_status(world, obstacles, goal)
        stages = {
            **notes,
            "workspace": _world_status(world),
            "path": StageStatus(path.status, note="buffered" if path.reused else ""),
            "mpc": (StageStatus(sol.status) if sol.found
                    else StageStatus(sol.status, str(sol.fallback_reason))),
        }
        length = _length(path.samples)
        d_goal = float(np.hypot(*(goal - pos)))
        free = False  # an input the give-way may replace (not an arrival's, not the hold)
        if self._stall.arrived(goal, d_goal):
            # arrived, not stalled: no escape or turn moves it until displaced (hysteresis);
            self._turn.reset()  # within goal_radius of the path's end it stands (certified;
            self._arrival.reset()  # the guard below applies), not drifting on the MPC's input
            if not world.waypoint and d_goal <= self._stall.goal_radius:
                u, stages["escape"] = robot.standstill(x), StageStatus(*HELD)
        elif p.escape and (ua := self._arrival.step(robot, p.dt, x, t, obs, (
                1.0 - p.p0_fraction) * p.rho0, goal, self._stall.goal_radius)) is not None:
            self._turn.reset()  # a car on a clear arc to its goal, slowing (tunnelqp.arrival)
            u, status, stages["escape"] = ua, StepStatus.FALLBACK, StageStatus(*ARRIVAL)
        elif p.escape:
            free = True
            # against the world's obstacles (velocity-aware: the sweeps, safe in continuous time)
            ue, how = self._unstick(x, pos, t, u, obs, world, path, sol.found, length,
                                    goal if arrive else None, dp_max)
            if ue is not None:
                u, status, stages["escape"] = ue, StepStatus.FALLBACK, how
        # the give-way (unaware: the aware mode plans around the sweeps of movers coming at
        # the car; measured only unaware, and it undid mechanism 32's fix there)
        if p.escape and not robot.turns_in_place and p.v_obs_max is None:
            ug = self._give.step(robot, x, t, p.dt, obs, u, (1.0 - p.p0_fraction) * p.rho0,
                                 allowed=free)
            if ug is not None:  # (a running turn counts it: MultipointTurn.applied)
                u, status = ug, StepStatus.FALLBACK
                stages["escape"] = StageStatus(EscapeKind.MOVED, EscapeReason.GIVE_WAY)
        ok = guard is None or guard.certifies(robot, x, u, p.dt)
        if guard is not None and (guard.inside or not ok):
            ue = (escape_input(robot, x, p.dt, guard.phases, cap=p.rho0)
                  if guard.phases is not None else None)
            if ue is not None or not ok:
                u = np.asarray(robot.standstill(x) if ue is None else ue, dtype=float)
                status, stages["sweep"] = StepStatus.FALLBACK, (
                    StageStatus("fallback", _NOT_CERTIFIED) if ue is None else StageStatus(
                        "escape", "robot inside an obstacle's sweep" if guard.inside
                        else "the planned input meets a sweep"))
        # a running car turn counts what is applied, not what it proposed (the guard above)
        self._turn.applied(robot, p.dt, x, t, u)
        self._world, self._path, self._u_prev = world, path, u
        cause = self._stall.update(pos, d_goal, length,
                                   StepKind.MPC if status == StepStatus.OK
                                   else StepKind.FALLBACK)
        timings["total"] = clock_now() - tic
        info = StepInfo(
            t=float(t),
            u=u,
            rho=float(world.rho),
            r0=world.r0,
            rg=world.rg,
            world=world,
            path=path,
            mpc=sol,
            status=status,
            statuses={k: str(v) for k, v in stages.items()},
            timings=timings,
            e_max=float(e_max),
            stages=stages,
            goal_status=goal_status,
            over_budget=self._over_budget(timings),
            stalled=cause is not None,
            stall=cause,
            velocities=self._estimate,
        )
        return u, info

    def _standing(self, x: np.ndarray, pos: np.ndarray, dp_max: float) -> bool:
        """True when the last applied input, applied again at ``x`` (position ``pos``), moves
        the robot less than ``_CREEP`` of a full step ``dp_max`` (no input yet: standing)."""
        if self._u_prev is None:
            return True
        return self._step_length(x, pos, self._u_prev) < _CREEP * dp_max

    def _step_length(self, x: np.ndarray, pos: np.ndarray, u: np.ndarray) -> float:
        r"""How far the input ``u`` moves the robot in one period from ``x`` (position
        ``pos``): :math:`\|h(f(x, u)) - h(x)\|` on the exact model."""
        robot = self.robot
        return float(np.hypot(*(robot.h(robot.f(x, u, self.params.dt)) - pos)))

    def _stage_kwargs(self, stage: str) -> dict[str, Any]:
        """``self.params.stage_kwargs(stage)``, built once per parameter object (frozen)."""
        p = self.params
        cached = self._kwargs.get(stage)
        if cached is None or cached[0] is not p:
            cached = self._kwargs[stage] = (p, p.stage_kwargs(stage))
        return cached[1]

    def _over_budget(self, timings: dict[str, float]) -> tuple[str, ...]:
        """The stages whose measured wall time exceeded their budget."""
        p = self.params
        budgets = (("workspace", p.workspace_budget), ("path", p.path_budget),
                   ("mpc", p.mpc_budget))
        return tuple(s for s, b in budgets if timings.get(s, 0.0) > b)

    def _goal_status(self, world: Any, obstacles: np.ndarray, goal: np.ndarray) -> GoalStatus:
        """Free, near or inside an obstacle; warns once per goal when it is inside one."""
        if not getattr(world, "goal_projected", False):
            return GoalStatus.FREE
        hit = np.flatnonzero(shapely.intersects_xy(obstacles, goal[0], goal[1])) \
            if len(obstacles) else np.zeros(0, dtype=int)
        if len(hit) == 0:
            return GoalStatus.NEAR_OBSTACLE
        key = (float(goal[0]), float(goal[1]))
        if self._goal_warned != key:
            self._goal_warned = key
            warnings.warn(
                f"tunnelqp: the goal ({key[0]:.6g}, {key[1]:.6g}) lies inside obstacles"
                f"[{int(hit[0])}] (dilated by the robot radius): it cannot be reached; the "
                "controller steers to the nearest free point", GoalUnreachableWarning,
                stacklevel=caller_stacklevel())
        return GoalStatus.INSIDE_OBSTACLE

    def _unstick(self, x: np.ndarray, pos: np.ndarray, t: float, u: np.ndarray,
                 obstacles: Any, world: Any, path: Any, found: bool, length: float,
                 goal: np.ndarray | None, dp_max: float
                 ) -> tuple[np.ndarray | None, StageStatus | None]:
        """A certified replacement for an input ``u`` that leaves the robot standing (called
        only while the robot has not arrived, :meth:`tunnelqp.stall.StallMonitor.arrived`).

        0. A car (no turn in place) facing away from the way (more than ``TURN_ENTER``) that
           the MPC keeps creeping or that came no closer to the goal over the last
           ``TURN_WINDOW`` (both: more than ``TURN_ENTER_CREEPING``): the multi-point turn
           (:class:`tunnelqp.turn.MultipointTurn`), kept until it faces the way (``goal``
           given: the path ends at it, the way is the goal).
        1. Standing closer than rho to an obstacle (``r0 != p``), or on a fallback: the escape
           to more clearance (:func:`tunnelqp.escape.escape_input`, towards ``r0``).
        2. A robot with a heading that cannot turn in place (a car), which the MPC keeps
           (nearly) standing, facing away from the way (more than ``ALIGNED``), with the way
           open (a path longer than ``SHORT_PATH``) and the goal farther than rho0: the realignment
           towards the path (:func:`tunnelqp.escape.realign_input`; forward/reverse arcs), kept
           only when it moves the robot (the turn counts its runs: ``MultipointTurn.realigned``).

        ``pos`` is the position of ``x``, ``length`` the arc length of ``path.samples``,
        ``dp_max`` the robot's full step.  Returns ``(input, status)``, the
        status an :class:`~tunnelqp.escape.EscapeKind` with an
        :class:`~tunnelqp.escape.EscapeReason` (why the MPC's input was replaced), or
        ``(None, None)``.
        """
        robot, p = self.robot, self.params
        step = self._step_length(x, pos, u)
        # a turn step keeps (1 - f) rho0, where the workspace still admits rho0
        # (P0 = B(p, f rho0) meets F^rho0), not rho: a slot a few cm wider than 2 rho
        # left the turn legs of ~2 cm and a steering swap between each
        ut = self._turn.step(robot, p.dt, x, t, obstacles, (1.0 - p.p0_fraction) * p.rho0,
                             path, length, goal, found and step < _CREEP * dp_max,
                             self._stall.path_progress, self._stall.goal_radius,
                             self._stall.displacement, moving=p.v_obs_max is not None,
                             back_keep=(1.0 - p.p0_fraction) * world.rho, waypoint=world.waypoint,
                             failed=not found)
        if ut is not None:
            return ut, StageStatus(self._turn.kind, str(self._turn.reason))
        if step == 0.0 and (not found or np.any(world.r0 != pos)):
            ue = self._escape_input(x, t, obstacles, world.r0 - pos)
            if ue is None:
                return None, None
            moves = bool(np.any(robot.h(robot.f(x, ue, p.dt)) != pos))
            if not moves and found and _turns(robot, x, u, p.dt):
                # the MPC turns in place itself (towards its path): an escape that would
                # only turn too (towards r0 - p, no move gains clearance) is not applied;
                # undoing the MPC's turn each step was a livelock (mechanism 15)
                return None, None
            kind = EscapeKind.MOVED if moves else EscapeKind.TURNED
            return ue, StageStatus(kind, EscapeReason.WITHIN_RHO if found
                                   else EscapeReason.MPC_FALLBACK)
        if (not found or step >= _CREEP * dp_max or robot.heading(x) is None
                or float(np.hypot(*(world.rg - pos))) <= p.rho0
                or length <= SHORT_PATH):
            return None, None
        ahead = np.asarray(path.poly(min(1.0, path.poly.N)), dtype=float) - pos
        err = math.atan2(ahead[1], ahead[0]) - float(robot.heading(x))
        if abs(math.remainder(err, 2.0 * math.pi)) < ALIGNED:
            return None, None  # facing the way already: nothing to realign
        if robot.heading(robot.f(x, robot.stop_and_turn(x, ahead, p.dt), p.dt)) \
                != robot.heading(x):
            return None, None  # turns in place (the MPC's own stand-still rule does that)
        polys = obstacle_polygons(obstacles, t)
        ur = realign_input(robot, x, p.dt, polys, ahead, min(world.rho, clearance(polys, pos)))
        if ur is None or not np.any(robot.h(robot.f(x, ur, p.dt)) != pos):
            return None, None
        self._turn.realigned(t, p.dt)
        return ur, StageStatus(EscapeKind.REALIGNED, EscapeReason.CREEPING)

    def _escape_input(self, x: np.ndarray, t: float, obstacles: Any,
                      direction: np.ndarray | None) -> np.ndarray | None:
        """A certified input to more clearance (:func:`tunnelqp.escape.escape_input`)."""
        if direction is not None and not np.any(direction != 0):
            direction = None
        return escape_input(self.robot, x, self.params.dt, obstacle_polygons(obstacles, t),
                            direction, cap=self.params.rho0)

    def _halt(self, x: np.ndarray, t: float, pos: np.ndarray, goal: np.ndarray, tic: float,
              timings: dict[str, float], stages: dict[str, StageStatus], *, world: Any = None,
              path: Any = None, obstacles: Any = None, escape: np.ndarray | None = None,
              guard: PhaseGuard | None = None) -> tuple[np.ndarray, StepInfo]:
        """The certified last resort: an escape to more clearance when ``obstacles`` are given
        and one is certified (:func:`tunnelqp.escape.escape_input`), or the certified
        ``escape`` input already found, else the stand-still input (the position does not
        change).  ``guard``: a sweep is within the robot's reach (velocity-aware, the world
        built on the poses at t), an escape found against them is kept only when certified
        in continuous time (:meth:`tunnelqp.sweep.PhaseGuard.certifies`)."""
        u = np.asarray(self.robot.standstill(x), dtype=float)
        if escape is not None or (obstacles is not None and self.params.escape):
            ue = escape if escape is not None else self._escape_input(x, t, obstacles, None)
            if ue is not None and guard is not None \
                    and not guard.certifies(self.robot, x, ue, self.params.dt):
                ue, stages = None, {**stages, "sweep": StageStatus("fallback", _NOT_CERTIFIED)}
            if ue is not None:
                moved = np.any(self.robot.h(self.robot.f(x, ue, self.params.dt)) != pos)
                u = ue
                stages = {**stages, "escape": StageStatus(
                    EscapeKind.MOVED if moved else EscapeKind.TURNED, EscapeReason.LAST_RESORT)}
        self._u_prev = u
        kind = (StepKind.TOO_CLOSE if str(stages.get("workspace", StageStatus("")).status)
                == "robot_in_collision" else StepKind.FALLBACK)
        # no path: the way counts as open, the stage that failed is the cause
        cause = self._stall.update(pos, float(np.hypot(*(goal - pos))),
                                   _length(path.samples) if path is not None else math.inf,
                                   kind)
        timings["total"] = clock_now() - tic
        info = StepInfo(
            t=float(t), u=u, rho=float(world.rho) if world is not None else float("nan"),
            r0=world.r0 if world is not None else pos, rg=world.rg if world is not None else goal,
            world=world, path=path, mpc=None, status=StepStatus.FALLBACK,
            statuses={k: str(v) for k, v in stages.items()}, timings=timings, stages=stages,
            over_budget=self._over_budget(timings),
            stalled=cause is not None, stall=cause,
            velocities=self._estimate,
        )
        return u, info


def _world_status(world: Any) -> StageStatus:
    return StageStatus(world.status, world.reason or "")


def _turns(robot: Any, x: np.ndarray, u: np.ndarray, dt: float) -> bool:
    """True when ``u`` changes the heading of a robot that has one (a turn, maybe in place)."""
    h = robot.heading(x)
    return h is not None and robot.heading(robot.f(x, u, dt)) != h


def _length(samples: np.ndarray) -> float:
    """Arc length of the polyline through ``samples``."""
    s = np.asarray(samples, dtype=float)
    d = s[1:] - s[:-1]  # = np.diff, without its dispatch
    return float(np.hypot(d[:, 0], d[:, 1]).sum())

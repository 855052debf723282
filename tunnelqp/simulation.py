r"""Closed-loop simulation with an independent collision check, and its JSON result.

One step :math:`k` (time :math:`t_k = k\,\Delta t`):

1. Every obstacle :math:`j` is at its pose at its *local clock* :math:`\tau_j` (initially 0).
   The controller receives ``[O_j.dilate(a).at(tau_j)]``: the obstacles dilated (conservatively)
   by the robot radius :math:`a` - the sets :math:`\mathcal O_k` of the paper.
2. The input is clipped to the robot's box and the robot moves by its discrete model
   :math:`x_{k+1} = f(x_k, u_k, \Delta t)`, i.e. along the straight segment
   :math:`[p_k, p_{k+1}]`.
3. Collision check, independent of the controller, against the *true* undilated shapes
   (exact circle/ellipse/polygon signed distances, not the polygons the controller sees):
   the clearance of the segment :math:`\min_{\lambda} \mathrm{sd}_j(p_k + \lambda(p_{k+1}-p_k))
   - a` against the poses at :math:`\tau_j` (Assumption 1: poses are constant over a period) and
   the clearance of :math:`p_{k+1}` against the poses after the clock update below.  A negative
   clearance is a collision; its depth is minus the clearance.
4. Assumption 2 (obstacles do not move into the robot): :math:`\tau_j \leftarrow \tau_j +
   \Delta t` unless the dilated obstacle at :math:`\tau_j + \Delta t` would contain (or touch)
   :math:`p_{k+1}`, in which case it holds still for this step.  With ``holds=False`` every
   clock advances (:math:`\tau_j = t_k`): obstacles follow their true motion and may run into
   the robot.
5. Continuous time (:mod:`tunnelqp.contacts`): the robot along :math:`h(f(x_k, u_k, s))`,
   :math:`s\in[0,\Delta t]`, against each obstacle at its true pose at every instant (its clock
   running from :math:`\tau_j` at rate 1, or 0 while held); the contacts (intervals of
   penetration of the robot disc) go to ``Result.contacts``, each classified as the robot's
   or the obstacle's fault.  ``Result.collisions`` stays the sampled check of step 3.

A controller with a true ``accepts_motion`` attribute (a velocity-aware
:class:`~tunnelqp.controller.TunnelController`) receives the dilated obstacles as objects with
``at(t)`` and ``swept(t0, t1)`` (on its own clock ``t``; the obstacle's clock offset applied)
instead of polygons, so that it can bound what they sweep until the next decision.

The run stops when :math:`\|p - p_g\| < ` ``goal_tol`` (or ``settle`` seconds later, to see
whether the robot stays) or at the duration.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from tunnelqp.contacts import COLLISION_TOL, Contact, ContactClass, ContactTracker
from tunnelqp.crowd import Crowd
from tunnelqp.errors import InvalidParameterError, InvalidScenarioError, RobotInCollisionError
from tunnelqp.obstacles import Polygon
from tunnelqp.scenarios import Scenario
from tunnelqp.yamlio import plain_data

__all__ = ["COLLISION_TOL", "HOLD_MARGIN", "ClockedObstacle", "Result", "plain_data", "simulate"]

#: An obstacle holds (Assumption 2) when its next dilated pose comes closer than this to p.
HOLD_MARGIN = 1e-6
#: Significant digits (decimals) of the recorded obstacle WKT.
WKT_PRECISION = 10


def _get(obj: Any, name: str, default: Any = None) -> Any:
    if isinstance(obj, Mapping):
        return obj.get(name, default)
    return getattr(obj, name, default)


def _float_or_none(v: Any) -> float | None:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def _enum_value(v: Any) -> str | None:
    if v is None:
        return None
    return str(getattr(v, "value", v))


def summarise_info(info: Any, t: float) -> dict[str, Any]:
    """Plain-dict summary of a controller's per-step info (any object or mapping).

    Keys: ``t``, ``status``, ``rho``, ``statuses``, ``stages`` (per stage: ``status``,
    ``reason``, ``degraded``), ``timings``, ``reason``, ``s_N``, ``e_max``, ``epsilon``,
    ``certified``, ``world_status``, ``over_budget`` (names of the stages over their time
    budget), ``goal_status``, ``stalled``, ``stall``; missing attributes give None / empty
    (``stalled``: False).
    """
    mpc = _get(info, "mpc")
    path = _get(info, "path")
    world = _get(info, "world")
    s_pred = _get(mpc, "s_pred")
    s_N = _get(info, "s_N")
    if s_N is None and s_pred is not None and np.size(s_pred):
        s_N = np.asarray(s_pred, dtype=float).ravel()[-1]
    reason = _get(info, "reason") or _get(info, "fallback_reason") or ""
    statuses = _get(info, "statuses") or {}
    stages = _get(info, "stages") or {}
    timings = _get(info, "timings") or {}
    status = _get(info, "status")
    certified = _get(mpc, "certified")
    return {
        "t": float(t),
        "status": None if status is None else str(status),
        "rho": _float_or_none(_get(info, "rho")),
        "statuses": {str(k): str(v) for k, v in dict(statuses).items()},
        "stages": {str(k): {"status": str(_get(v, "status")),
                            "reason": str(_get(v, "reason") or ""),
                            "degraded": bool(_get(v, "degraded"))}
                   for k, v in dict(stages).items()},
        "timings": {str(k): float(v) for k, v in dict(timings).items()
                    if _float_or_none(v) is not None},
        "reason": str(reason),
        "s_N": _float_or_none(s_N),
        # the tunnel radius the MPC used (the controller's capped one), else the path's
        "e_max": _float_or_none(_get(info, "e_max")) or _float_or_none(_get(path, "e_max")),
        "epsilon": _float_or_none(_get(path, "epsilon")),
        "certified": None if certified is None else bool(certified),
        "world_status": None if _get(world, "status") is None else str(_get(world, "status")),
        "over_budget": [str(s) for s in (_get(info, "over_budget") or ())],
        "goal_status": _enum_value(_get(info, "goal_status")),
        "stalled": bool(_get(info, "stalled") or False),
        "stall": None if _get(info, "stall") is None else str(_get(info, "stall")),
    }


def _polygon_segment_clearances(polys: Sequence[shapely.Polygon], a: np.ndarray, b: np.ndarray,
                                radius: float) -> np.ndarray:
    """Signed segment-to-polygon distance minus ``radius``, for shapely polygons (WKT re-check)."""
    out = np.empty(len(polys))
    for j, g in enumerate(polys):
        out[j] = Polygon(g).segment_distance(a, b) - radius
    return out


@dataclass(frozen=True, eq=False)
class Result:
    """Outcome of :func:`simulate`.

    Attributes
    ----------
    scenario : str
        Scenario name.
    status : str
        ``"reached"`` (goal within ``goal_tol``), ``"timeout"`` (duration elapsed) or
        ``"aborted"`` (the controller reported the robot in collision, or returned a
        non-finite input; see ``message``).
    message : str
        Why the run was aborted; for a timeout, why the goal was unreachable (it lies inside
        an obstacle dilated by the robot radius at the end of the run); else empty.
    dt, radius, goal_tol : float
    goal : ndarray, shape (2,)
    times : ndarray, shape (K + 1,)
    states : ndarray, shape (K + 1, nx)
    inputs : ndarray, shape (K, nu)
        Inputs actually applied (after clipping).
    clearances : ndarray, shape (K,)
        Per step, the smallest clearance (robot disc to undilated obstacle) of the travelled
        segment and of the new pose; ``inf`` without obstacles.
    clocks : ndarray, shape (K + 1, n_obstacles)
        Obstacle local clocks tau_j at each state (Assumption 2 holds make them lag ``times``).
    obstacle_names : tuple of str
    infos : tuple of dict
        Per-step summaries (see ``summarise_info``).
    reached : bool
    time_to_goal : float or None
    min_clearance : float
        Smallest clearance over the run (including the initial state).
    collisions : tuple of dict
        ``{"time", "obstacle", "index", "depth", "kind"}`` with kind ``"segment"`` (while
        moving during [time, time + dt]), ``"pose"`` (at ``time``, after the obstacles moved)
        or ``"initial"``.
    fallbacks : int
        Number of steps whose info status is not ``"ok"``.
    clipped : int
        Number of steps whose input had to be clipped to the robot's bounds.
    over_budget : int
        Number of steps with at least one stage over its time budget (the infos'
        ``over_budget``; per stage: :meth:`over_budget_by_stage`).
    holds : int
        Number of (step, obstacle) pairs held still by Assumption 2.
    wall_time : float
        Wall-clock duration of the run [s].
    obstacles_wkt : tuple of tuple of str, or None
        Per state (K + 1 entries), the undilated obstacle polygons (circumscribed for circles
        and ellipses) as WKT, when recorded.
    step_infos : tuple or None
        The controller's full info objects (``keep_infos=True``; not serialised).
    contacts : tuple of Contact
        Continuous-time contacts (:mod:`tunnelqp.contacts`), in time order.
    holds_enforced : bool
        Whether Assumption-2 holds were applied (``simulate(holds=...)``).
    position_selector : ndarray, shape (2, nx), or None
        The robot's ``H`` (``h(x) = Hx``), for :attr:`positions` (not serialised).
    """

    scenario: str
    status: str
    message: str
    dt: float
    radius: float
    goal_tol: float
    goal: np.ndarray
    times: np.ndarray
    states: np.ndarray
    inputs: np.ndarray
    clearances: np.ndarray
    clocks: np.ndarray
    obstacle_names: tuple[str, ...]
    infos: tuple[dict[str, Any], ...]
    reached: bool
    time_to_goal: float | None
    min_clearance: float
    collisions: tuple[dict[str, Any], ...]
    fallbacks: int
    clipped: int = 0
    over_budget: int = 0
    holds: int = 0
    wall_time: float = 0.0
    obstacles_wkt: tuple[tuple[str, ...], ...] | None = None
    step_infos: tuple[Any, ...] | None = field(default=None, repr=False)
    contacts: tuple[Contact, ...] = ()
    holds_enforced: bool = True
    position_selector: np.ndarray | None = field(default=None, repr=False)

    def __repr__(self) -> str:
        ttg = "None" if self.time_to_goal is None else f"{self.time_to_goal:.2f}"
        return (f"Result(scenario={self.scenario!r}, status={self.status!r}, "
                f"steps={len(self.inputs)}, reached={self.reached}, time_to_goal={ttg}, "
                f"collisions={len(self.collisions)}, fallbacks={self.fallbacks}, "
                f"over_budget={self.over_budget}, "
                f"min_clearance={self.min_clearance:.4g}"
                + (f", message={self.message!r}" if self.message else "") + ")")

    def over_budget_by_stage(self) -> dict[str, int]:
        """Per stage, the number of steps in which it overran its time budget."""
        out: dict[str, int] = {}
        for info in self.infos:
            for stage in info.get("over_budget") or ():
                out[stage] = out.get(stage, 0) + 1
        return out

    @property
    def collided(self) -> bool:
        return bool(self.collisions)

    def contacts_of(self, cls: ContactClass) -> tuple[Contact, ...]:
        """The continuous-time contacts of one class."""
        return tuple(c for c in self.contacts if c.cls is cls)

    def contact_counts(self) -> dict[str, int]:
        """Continuous-time contacts per class, ``{ContactClass.value: count}`` (every class,
        zeros included)."""
        return {cls.value: len(self.contacts_of(cls)) for cls in ContactClass}

    @property
    def positions(self) -> np.ndarray:
        """Robot positions :math:`h(x_k) = H x_k`, shape (K + 1, 2).

        ``H`` is the robot's position selector (``position_selector``, kept by
        :func:`simulate`; a result read from JSON takes the position as the first two states).
        """
        if self.position_selector is None:
            return self.states[:, :2]
        return self.states[:, np.argmax(self.position_selector, axis=1)]

    # --- timings -----------------------------------------------------------------------
    def timing_summary(self) -> dict[str, dict[str, float]]:
        """Per stage (keys of the infos' ``timings``): median, p99, max [s] and count n."""
        stages: dict[str, list[float]] = {}
        for info in self.infos:
            for k, v in info.get("timings", {}).items():
                stages.setdefault(k, []).append(float(v))
        out = {}
        for k, vals in stages.items():
            arr = np.asarray(vals)
            out[k] = {"median": float(np.median(arr)), "p99": float(np.percentile(arr, 99)),
                      "max": float(arr.max()), "n": len(arr)}
        return out

    # --- independent re-check -----------------------------------------------------------
    def recheck(self) -> list[dict[str, Any]]:
        """Re-check the recorded run from its WKT obstacles and states alone.

        Uses the same rules as the simulator (segment ``k -> k+1`` against the polygons of
        state ``k``, position ``k+1`` against those of state ``k+1``) but with the recorded
        polygons, which *contain* the true shapes: it is conservative and may report contacts
        within the polygonisation error (about 0.1 % of a circle's radius) that the exact check
        did not.

        Raises
        ------
        ValueError
            When the result has no recorded obstacles (``record_obstacles=False``).
        """
        if self.obstacles_wkt is None:
            raise ValueError("result has no recorded obstacles; simulate(record_obstacles=True)")
        polys = [list(shapely.from_wkt(list(w))) if len(w) else [] for w in self.obstacles_wkt]
        pos = self.positions
        names = self.obstacle_names
        found: list[dict[str, Any]] = []

        def add(cl: np.ndarray, t: float, kind: str) -> None:
            for j in np.flatnonzero(cl < -COLLISION_TOL):
                found.append({"time": float(t), "obstacle": names[j], "index": int(j),
                              "depth": float(-cl[j]), "kind": kind})

        if polys and polys[0]:
            add(np.array([Polygon(g).distance(pos[0]) for g in polys[0]]) - self.radius,
                self.times[0], "initial")
        for k in range(len(pos) - 1):
            if not polys[k]:
                continue
            add(_polygon_segment_clearances(polys[k], pos[k], pos[k + 1], self.radius),
                self.times[k], "segment")
            add(np.array([Polygon(g).distance(pos[k + 1]) for g in polys[k + 1]])
                - self.radius, self.times[k + 1], "pose")
        return found

    # --- JSON ---------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (``inf``/``nan`` become null; obstacle WKT deduplicated)."""
        d: dict[str, Any] = {
            "format": "tunnelqp.Result/1",
            "scenario": self.scenario, "status": self.status, "message": self.message,
            "dt": self.dt, "radius": self.radius, "goal_tol": self.goal_tol,
            "goal": self.goal, "times": self.times, "states": self.states,
            "inputs": self.inputs, "nu": self.inputs.shape[1],
            "clearances": self.clearances, "clocks": self.clocks,
            "obstacle_names": list(self.obstacle_names), "infos": list(self.infos),
            "reached": self.reached, "time_to_goal": self.time_to_goal,
            "min_clearance": self.min_clearance, "collisions": list(self.collisions),
            "fallbacks": self.fallbacks, "clipped": self.clipped, "holds": self.holds,
            "over_budget": self.over_budget,
            "wall_time": self.wall_time,
            "contacts": [c.to_dict() for c in self.contacts],
            "contact_counts": self.contact_counts(),
            "holds_enforced": self.holds_enforced,
        }
        if self.obstacles_wkt is not None:
            table: dict[str, int] = {}
            index = [[table.setdefault(w, len(table)) for w in step]
                     for step in self.obstacles_wkt]
            d["wkt_table"] = list(table)
            d["obstacles_wkt"] = index
        return plain_data(d)

    def to_json(self, path: str | Path) -> None:
        """Write :meth:`to_dict` as JSON to ``path``."""
        Path(path).write_text(json.dumps(self.to_dict(), allow_nan=False))

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Result:
        """Inverse of :meth:`to_dict`."""
        if d.get("format") != "tunnelqp.Result/1":
            raise ValueError(f"not a tunnelqp result (format {d.get('format')!r})")

        def arr(key: str) -> np.ndarray:
            return np.array([np.nan if v is None else v for v in d[key]], dtype=float)

        states = np.asarray(d["states"], dtype=float)
        n_obs = len(d["obstacle_names"])
        clearances = arr("clearances")
        clearances[np.isnan(clearances)] = np.inf  # null = no obstacle
        wkt = None
        if "obstacles_wkt" in d:
            table = d["wkt_table"]
            wkt = tuple(tuple(table[i] for i in step) for step in d["obstacles_wkt"])
        mc = d["min_clearance"]
        return cls(
            scenario=d["scenario"], status=d["status"], message=d["message"],
            dt=float(d["dt"]), radius=float(d["radius"]), goal_tol=float(d["goal_tol"]),
            goal=np.asarray(d["goal"], dtype=float), times=arr("times"), states=states,
            inputs=np.asarray(d["inputs"], dtype=float).reshape(len(d["inputs"]), int(d["nu"])),
            clearances=clearances,
            clocks=np.asarray(d["clocks"], dtype=float).reshape(len(states), n_obs),
            obstacle_names=tuple(d["obstacle_names"]), infos=tuple(d["infos"]),
            reached=bool(d["reached"]), time_to_goal=d["time_to_goal"],
            min_clearance=math.inf if mc is None else float(mc),
            collisions=tuple(d["collisions"]), fallbacks=int(d["fallbacks"]),
            clipped=int(d["clipped"]), holds=int(d["holds"]), wall_time=float(d["wall_time"]),
            over_budget=int(d.get("over_budget", 0)),
            obstacles_wkt=wkt,
            contacts=tuple(Contact.from_dict(c) for c in d.get("contacts", ())),
            holds_enforced=bool(d.get("holds_enforced", True)),
        )

    @classmethod
    def from_json(cls, path: str | Path) -> Result:
        """Read a result written by :meth:`to_json`."""
        return cls.from_dict(json.loads(Path(path).read_text()))


def _goal_blocked_message(obstacles: Sequence[Any], tau: np.ndarray, goal: np.ndarray,
                          radius: float) -> str:
    """Why a run could not reach: the goal closer than the robot radius to an obstacle."""
    blocked = [o.name for j, o in enumerate(obstacles) if o.distance(goal, tau[j]) < radius]
    if not blocked:
        return ""
    return (f"the goal lies inside obstacle {', '.join(map(repr, blocked))} (dilated by the "
            f"robot radius {radius:g} m): unreachable")


def _check_controller_dt(controller: Any, scenario: Scenario) -> None:
    """The controller must plan with the period the simulator applies its inputs for."""
    params = getattr(controller, "params", None)
    dt = getattr(params, "dt", getattr(controller, "dt", None))
    if dt is None:
        return  # a controller without a declared period (a plain callable object)
    if not math.isclose(float(dt), float(scenario.dt), rel_tol=1e-9, abs_tol=0.0):
        raise InvalidParameterError(
            f"controller dt={float(dt)!r} s differs from scenario {scenario.name!r} "
            f"dt={float(scenario.dt)!r} s: build the controller with "
            "scenario.controller_params() (or change the scenario's dt)")


class ClockedObstacle:
    """A dilated obstacle seen on the controller's clock: ``at(t)`` is the pose at the
    obstacle's own clock ``t + offset`` (Assumption-2 holds make clocks lag).

    ``swept(t0, t1)`` assumes the obstacle moves during ``[t0, t1]``; a hold keeps it at its
    pose at ``t0``, which the sweep contains, so the sweep stays conservative.
    """

    def __init__(self, obstacle: Any, offset: float) -> None:
        self.obstacle = obstacle
        self.offset = float(offset)
        self.name = obstacle.name

    def at(self, t: float) -> shapely.Polygon:
        return self.obstacle.at(t + self.offset)

    def swept(self, t0: float, t1: float) -> shapely.Polygon:
        return self.obstacle.swept(t0 + self.offset, t1 + self.offset)

    def swept_pieces(self, t0: float, t1: float) -> list[np.ndarray] | None:
        return self.obstacle.swept_pieces(t0 + self.offset, t1 + self.offset)

    def timebase(self) -> tuple[Any, float]:
        """``(obstacle, clock offset)`` (``Obstacle.timebase``: sweeps of many at once)."""
        return self.obstacle, self.offset

    def max_point_speed(self, t0: float, t1: float) -> float:
        return self.obstacle.max_point_speed(t0 + self.offset, t1 + self.offset)


def simulate(scenario: Scenario, controller: Any, *, duration: float | None = None,
             goal_tol: float = 0.05, record_obstacles: bool = False, keep_infos: bool = False,
             progress: bool = False, settle: float = 0.0, holds: bool | None = None
             ) -> Result:
    """Run ``controller`` in closed loop on ``scenario`` (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
    controller : object
        Anything with ``reset()`` and ``step(x, obstacles, goal, t) -> (u, info)``, where
        ``obstacles`` is a list of shapely Polygons (obstacles at their current pose, dilated
        by the robot radius).
    duration : float, optional
        Time limit [s]; the scenario's by default.
    goal_tol : float
        The goal is reached when ``||p - p_g|| < goal_tol``.
    record_obstacles : bool
        Record the undilated obstacle polygons of every state as WKT (``Result.recheck``).
    keep_infos : bool
        Keep the controller's full info objects in ``Result.step_infos``.
    progress : bool
        Show a tqdm progress bar.
    settle : float
        Keep running (with the same collision checks) this long [s] after the goal is first
        reached, so that the recorded states show whether the robot stops at the goal and
        stays (``time_to_goal`` is still the first arrival; the duration still bounds the run).
    holds : bool, optional
        Enforce Assumption 2 by holding obstacles about to reach the robot (the paper's
        setting; step 4 of the module docstring); ``False`` moves them along their true
        motion.  Default: the scenario's ``holds`` (True unless its YAML says ``holds: false``).

    Returns
    -------
    Result
    """
    if not isinstance(scenario, Scenario):
        raise InvalidScenarioError(
            f"scenario must be a tunnelqp Scenario, got {type(scenario).__name__}")
    if not callable(getattr(controller, "step", None)):
        raise InvalidParameterError(
            f"controller must have a step(x, obstacles, goal, t) method, got "
            f"{type(controller).__name__}")
    T = scenario.duration if duration is None else duration
    if isinstance(T, bool) or not isinstance(T, (int, float)) or not math.isfinite(T) or T <= 0:
        raise InvalidParameterError(f"duration must be a finite number > 0, got {duration!r}")
    T = float(T)
    if not (isinstance(goal_tol, (int, float)) and math.isfinite(goal_tol) and goal_tol > 0):
        raise InvalidParameterError(f"goal_tol must be a finite number > 0, got {goal_tol!r}")
    _check_controller_dt(controller, scenario)
    if not (isinstance(settle, (int, float)) and math.isfinite(settle) and settle >= 0):
        raise InvalidParameterError(f"settle must be a finite number >= 0, got {settle!r}")
    n_settle = math.ceil(settle / float(scenario.dt) - 1e-9)

    robot = scenario.robot
    a = float(robot.radius)
    dt = float(scenario.dt)
    goal = np.array(scenario.goal, dtype=float)
    obs = scenario.obstacles
    n = len(obs)
    names = tuple(o.name for o in obs)
    dil = [o.dilate(a) for o in obs]
    moving = np.array([not o.is_static for o in obs], dtype=bool)
    K = math.ceil(T / dt - 1e-9)
    enforce = scenario.holds if holds is None else bool(holds)
    feed_motion = bool(getattr(controller, "accepts_motion", False))
    tracker = ContactTracker(obs, a)
    crowd = Crowd.from_obstacles(obs)
    if crowd is not None and enforce:
        raise InvalidScenarioError(
            f"scenario {scenario.name!r}: social-force pedestrians react to the robot and cannot "
            "be held (Assumption 2); simulate with holds=False (YAML 'holds: false')")

    tau = np.zeros(n)
    x = robot.check_state(scenario.x0).copy()
    times = [0.0]
    states = [x.copy()]
    inputs: list[np.ndarray] = []
    clearances: list[float] = []
    clocks = [tau.copy()]
    infos: list[dict[str, Any]] = []
    step_infos: list[Any] = []
    collisions: list[dict[str, Any]] = []
    wkt: list[tuple[str, ...]] = []
    clipped = holds = 0
    status, message = "timeout", ""

    def record_wkt() -> None:
        if record_obstacles:
            geoms = np.array([o.at(tau[j]) for j, o in enumerate(obs)], dtype=object)
            wkt.append(tuple(shapely.to_wkt(geoms, rounding_precision=WKT_PRECISION))
                       if n else ())

    def check(cl: np.ndarray, t: float, kind: str) -> None:
        for j in np.flatnonzero(cl < -COLLISION_TOL):
            collisions.append({"time": float(t), "obstacle": names[j], "index": int(j),
                               "depth": float(-cl[j]), "kind": kind})

    p = robot.h(x)
    cl0 = np.array([o.distance(p, 0.0) for o in obs]) - a
    if n and float(cl0.min()) < -COLLISION_TOL:
        j = int(np.argmin(cl0))
        raise InvalidScenarioError(
            f"scenario {scenario.name!r}: the robot starts in collision with obstacle "
            f"{names[j]!r} (penetration {-float(cl0[j]):.4g} m at {p.tolist()})"
        )
    min_clear = float(cl0.min()) if n else math.inf
    record_wkt()
    reached = bool(np.linalg.norm(p - goal) < goal_tol)
    time_to_goal = 0.0 if reached else None
    if reached:
        status = "reached"
    stop_at = n_settle if reached else None  # step index at which the run ends

    if hasattr(controller, "reset"):
        controller.reset()

    bar = None
    if progress and not reached:
        from tqdm import tqdm

        bar = tqdm(total=K, desc=scenario.name, unit="step", leave=False)
    t0 = time.perf_counter()
    t = 0.0
    try:
        for k in range(K):
            if stop_at is not None and k >= stop_at:
                break
            t = round(k * dt, 12)
            if feed_motion:
                polys = [ClockedObstacle(d, tau[j] - t) for j, d in enumerate(dil)]
            else:
                polys = [d.at(tau[j]) for j, d in enumerate(dil)]
            try:
                u, info = controller.step(x.copy(), polys, goal.copy(), t)
            except RobotInCollisionError as exc:
                status, message = "aborted", f"controller: {exc}"
                break
            infos.append(summarise_info(info, t))
            if keep_infos:
                step_infos.append(info)
            u = np.asarray(u, dtype=float).reshape(-1)
            if u.shape != (robot.nu,) or not np.all(np.isfinite(u)):
                infos.pop()
                if keep_infos:
                    step_infos.pop()
                status = "aborted"
                message = f"controller returned an invalid input {u!r} at t={t:.3f}"
                break
            uc = np.minimum(np.maximum(u, robot.u_min), robot.u_max)
            if np.any(uc != u):
                clipped += 1
            x_new = robot.f(x, uc, dt)
            p0, p1 = robot.h(x), robot.h(x_new)

            # segment against the poses of this period (Assumption 1)
            seg = np.array([o.segment_distance(p0, p1, tau[j]) for j, o in enumerate(obs)]) - a
            check(seg, t, "segment")

            tau_k = tau.copy()
            xk = x.copy()

            def position(s: float, xk: np.ndarray = xk, uc: np.ndarray = uc) -> np.ndarray:
                return robot.h(robot.f(xk, uc, s)) if s > 0 else robot.h(xk)

            if crowd is not None:  # the pedestrians move with the robot over the period
                crowd.advance(dt, position, (p1 - p0) / dt, a)
            # Assumption 2: a moving obstacle holds if its next pose would reach the robot
            if not enforce:
                tau += dt
            elif moving.any():
                idx = np.flatnonzero(moving)
                nxt = np.array([dil[j].at(tau[j] + dt) for j in idx], dtype=object)
                reach = shapely.distance(nxt, shapely.Point(p1)) <= HOLD_MARGIN
                holds += int(reach.sum())
                tau[idx[~reach]] += dt
            if enforce:
                tau[~moving] += dt  # a static obstacle cannot move into the robot

            pose = np.array([o.distance(p1, tau[j]) for j, o in enumerate(obs)]) - a
            check(pose, t + dt, "pose")
            step_min = float(min(seg.min(), pose.min())) if n else math.inf
            if n:
                tracker.period(t, dt, position, (p1 - p0) / dt, tau_k, (tau - tau_k) / dt, seg)
            clearances.append(step_min)
            min_clear = min(min_clear, step_min)

            x = x_new
            inputs.append(uc)
            states.append(x.copy())
            times.append(round((k + 1) * dt, 12))
            clocks.append(tau.copy())
            record_wkt()
            if bar is not None:
                bar.update(1)
            if not reached and np.linalg.norm(p1 - goal) < goal_tol:
                reached, time_to_goal, status = True, times[-1], "reached"
                stop_at = k + 1 + n_settle
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t0
    if status == "timeout":
        message = _goal_blocked_message(obs, tau, goal, a) or message

    return Result(
        scenario=scenario.name, status=status, message=message, dt=dt, radius=a,
        goal_tol=float(goal_tol), goal=goal, times=np.asarray(times),
        states=np.asarray(states), inputs=np.asarray(inputs).reshape(len(inputs), robot.nu),
        clearances=np.asarray(clearances), clocks=np.asarray(clocks).reshape(len(states), n),
        obstacle_names=names, infos=tuple(infos), reached=reached, time_to_goal=time_to_goal,
        min_clearance=min_clear, collisions=tuple(collisions),
        fallbacks=sum(1 for i in infos if i["status"] is not None and i["status"] != "ok"),
        clipped=clipped, holds=holds, wall_time=wall,
        over_budget=sum(1 for i in infos if i["over_budget"]),
        obstacles_wkt=tuple(wkt) if record_obstacles else None,
        step_infos=tuple(step_infos) if keep_infos else None,
        contacts=tracker.finish(), holds_enforced=enforce,
        position_selector=(np.asarray(robot.H, dtype=float) if getattr(robot, "H", None)
                           is not None else None),
    )

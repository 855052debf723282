r"""One episode of a campaign: what to run (:class:`EpisodeSpec`, :class:`ControllerSpec`),
running it (:func:`run_episode`) and its outcome as one flat row (:class:`EpisodeRow`).

An episode is a scenario plus a controller, simulated by :func:`tunnelqp.simulate` with its
independent collision check.  The scenario comes either from a scene family
(``tunnelqp.scenes.random_scene(family, robot, seed)``) or from a scenario (file or built-in)
whose start is perturbed with a seeded generator: position offsets and heading offset drawn
uniformly from :math:`[-\delta, \delta]` (metres / radians), redrawn (up to
``PERTURB_TRIES`` times) while the perturbed start is inside a robot-radius-dilated obstacle.

Everything that decides the outcome is in the two specs, so the same spec gives the same row
on any worker (up to the wall-clock timings, and up to stage budget overruns, which degrade a
step by design when a machine is overloaded; they show in ``fallbacks``).

An exception inside an episode (scene generation, controller construction, a controller's
``step``) is caught and becomes a row with status ``exception`` and the error text: one bad
episode never stops a campaign.
"""

from __future__ import annotations

import dataclasses
import enum
import importlib
import math
import re
import time
import traceback
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from tunnelqp.contacts import ContactClass
from tunnelqp.errors import GoalUnreachableWarning, TunnelQPError
from tunnelqp.scenarios import Scenario, scenario_from_dict
from tunnelqp.simulation import plain_data

__all__ = [
    "STAGES",
    "CampaignError",
    "ControllerSpec",
    "EpisodeRow",
    "EpisodeSpec",
    "EpisodeStatus",
    "build_scenario",
    "controller_names",
    "make_controller",
    "resolve_controller",
    "run_episode",
    "simulate_episode",
]

#: Speed [m/s] below which the robot counts as standing still (stall time).
STALL_SPEED = 0.01
#: Draws of a perturbed start before falling back to the unperturbed one.
PERTURB_TRIES = 50
#: Stages whose step times every row reports (missing ones are NaN), in this order.  ``step``
#: is the wall time of the controller's ``step`` call measured around it by the episode
#: runner (the same way for every controller); the others are the controller's own timings.
STAGES = ("step", "workspace", "path", "mpc", "total")
#: Goal tolerance [m] of every episode (the simulator's default).
GOAL_TOL = 0.05


class CampaignError(TunnelQPError, ValueError):
    """Bad campaign input (unknown family, robot or controller, bad counts, scheduler, --out)."""


class EpisodeStatus(enum.StrEnum):
    """Outcome of an episode; ``collision`` wins over ``reached`` (a collision is a failure)."""

    REACHED = "reached"
    TIMEOUT = "timeout"
    COLLISION = "collision"
    EXCEPTION = "exception"


# ----------------------------------------------------------------------------------------
# specs
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class EpisodeSpec:
    """What scenario one episode runs.

    Attributes
    ----------
    seed : int
        Scene seed (family episodes) or perturbation seed (scene episodes).
    family, robot : str
        Scene family and robot model (family episodes).
    scene : str
        Label of the scenario (scene episodes; a built-in name or a file's stem).
    scenario : dict or None
        The scenario's plain-data form (``Scenario.to_dict``) for scene episodes, so that a
        remote worker needs no file.
    perturb : float
        Bound of the start perturbation [m, rad] (scene episodes; 0 = none).
    overrides : tuple of (str, value)
        ``--set`` overrides: controller parameters, ``dt``, ``duration``.
    knobs : tuple of (str, value)
        ``--knob`` values of the scene family (family episodes;
        :data:`tunnelqp.scenes.FAMILY_KNOBS`), passed to ``random_scene``.
    """

    seed: int
    family: str = ""
    robot: str = ""
    scene: str = ""
    scenario: Mapping[str, Any] | None = None
    perturb: float = 0.0
    overrides: tuple[tuple[str, Any], ...] = ()
    knobs: tuple[tuple[str, Any], ...] = ()

    @property
    def is_scene(self) -> bool:
        return self.scenario is not None

    @property
    def key(self) -> str:
        """Unique name of the episode in a campaign (``family/robot/seed``, ``scene:NAME/seed``)."""
        if self.is_scene:
            return f"scene:{self.scene}/{self.seed}"
        return f"{self.family}/{self.robot}/{self.seed}"

    @classmethod
    def from_scenario(cls, scenario: Scenario, label: str, seed: int = 0, perturb: float = 0.0,
                      overrides: Mapping[str, Any] | None = None) -> EpisodeSpec:
        """A scene episode of ``scenario`` (stored as plain data)."""
        return cls(seed=int(seed), family=label, robot=scenario.robot.model, scene=label,
                   scenario=scenario.to_dict(), perturb=float(perturb),
                   overrides=tuple(sorted((overrides or {}).items())))


@dataclass(frozen=True)
class ControllerSpec:
    """Which controller an episode runs: a registry name (see :func:`resolve_controller`)
    and parameter overrides applied on top of the scenario's controller parameters."""

    name: str = "tunnel"
    overrides: tuple[tuple[str, Any], ...] = ()

    @classmethod
    def of(cls, name: str = "tunnel", overrides: Mapping[str, Any] | None = None
           ) -> ControllerSpec:
        return cls(name=name, overrides=tuple(sorted((overrides or {}).items())))


# ----------------------------------------------------------------------------------------
# controller registry
# ----------------------------------------------------------------------------------------
def _tunnel_factory(robot: Any, params: Any, scenario: Scenario) -> Any:
    from tunnelqp.controller import TunnelController

    return TunnelController(robot, params)


def _registry() -> dict[str, Callable[..., Any]]:
    reg: dict[str, Callable[..., Any]] = {"tunnel": _tunnel_factory}
    try:
        baselines = importlib.import_module("tunnelqp.baselines")
    except ImportError:
        return reg
    for name, factory in dict(getattr(baselines, "CONTROLLERS", {}) or {}).items():
        reg.setdefault(str(name), factory)
    return reg


def controller_names() -> list[str]:
    """Names the registry knows (``tunnel`` and ``tunnelqp.baselines.CONTROLLERS``)."""
    return sorted(_registry())


def resolve_controller(name: str) -> Callable[..., Any]:
    """Factory ``factory(robot, params, scenario) -> controller`` for a controller name.

    ``name`` is a registry name (``tunnel``; any key of ``tunnelqp.baselines.CONTROLLERS``)
    or ``package.module:Factory`` (a user's factory with the same signature).

    Raises
    ------
    CampaignError
        Unknown name (the message lists the known ones), or a ``module:attr`` that cannot be
        imported or is not callable.
    """
    reg = _registry()
    if name in reg:
        return reg[name]
    if ":" in name:
        mod_name, _, attr = name.partition(":")
        try:
            mod = importlib.import_module(mod_name)
        except ImportError as exc:
            raise CampaignError(f"controller {name!r}: cannot import {mod_name!r}: {exc}") \
                from None
        factory = getattr(mod, attr, None)
        if not callable(factory):
            raise CampaignError(f"controller {name!r}: {mod_name} has no callable {attr!r}")
        return factory
    raise CampaignError(f"unknown controller {name!r}; known: {', '.join(sorted(reg))} "
                        "(or package.module:Factory)")


def make_controller(spec: ControllerSpec, scenario: Scenario) -> Any:
    """Build the controller of ``spec`` for ``scenario`` (its params with the spec's overrides)."""
    factory = resolve_controller(spec.name)
    sc = scenario.with_overrides(**dict(spec.overrides)) if spec.overrides else scenario
    return factory(sc.robot, sc.controller_params(), sc)


# ----------------------------------------------------------------------------------------
# scenarios
# ----------------------------------------------------------------------------------------
def _perturbed(scenario: Scenario, delta: float, seed: int) -> Scenario:
    rng = np.random.default_rng(seed)
    robot, x0 = scenario.robot, np.array(scenario.x0, dtype=float)
    heading = [i for i, n in enumerate(robot.state_names) if n == "theta"]
    a = float(robot.radius)
    for _ in range(PERTURB_TRIES):
        x = x0.copy()
        x[:2] += rng.uniform(-delta, delta, 2)
        for i in heading:
            x[i] += rng.uniform(-delta, delta)
        p = robot.h(x)
        if all(o.distance(p, 0.0) - a > 0.0 for o in scenario.obstacles):
            return dataclasses.replace(scenario, x0=x)
    return scenario


def build_scenario(spec: EpisodeSpec) -> Scenario:
    """The scenario of an episode, overrides applied (may raise: run_episode catches)."""
    if spec.is_scene:
        sc = scenario_from_dict(dict(spec.scenario or {}), source=None)
        if spec.perturb > 0:
            sc = _perturbed(sc, spec.perturb, spec.seed)
    else:
        from tunnelqp.scenes import random_scene

        sc = random_scene(spec.family, spec.robot, spec.seed, **dict(spec.knobs))
    if spec.overrides:
        sc = sc.with_overrides(**dict(spec.overrides))
    return sc


def scene_meta(scenario: Scenario) -> dict[str, Any]:
    """``scenario.meta`` (set by the scene families) or an empty dict."""
    meta = getattr(scenario, "meta", None)
    return dict(meta) if isinstance(meta, Mapping) else {}


def reachability(scenario: Scenario, *, use_meta: bool = True
                 ) -> tuple[bool | None, float | None]:
    """``(reachable, shortest path length)`` of a scenario: from its metadata (scene
    families; ``use_meta``), else computed by
    ``tunnelqp.scenes.reachability.scenario_reachability`` (hand-made files, perturbed
    starts); ``(None, None)`` when neither is available."""
    meta = scene_meta(scenario)
    if use_meta and meta.get("reachable") is not None:
        spl = meta.get("shortest_path_length")
        return bool(meta["reachable"]), _finite_or_none(spl)
    try:
        from tunnelqp.scenes.reachability import scenario_reachability
    except ImportError:
        return None, None
    r = scenario_reachability(scenario)
    return bool(r.reachable), _finite_or_none(r.shortest_path_length)


def _finite_or_none(v: Any) -> float | None:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


# ----------------------------------------------------------------------------------------
# the row
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class EpisodeRow:
    """Outcome of one episode; one line of ``episodes.jsonl``.

    Attributes
    ----------
    key : str
        Episode key (:attr:`EpisodeSpec.key`).
    seed : int
    family, robot, scene : str
        ``scene`` is empty for family episodes; ``family`` is the scene label otherwise.
    controller : str
    status : EpisodeStatus
    reached : bool
        Goal within ``GOAL_TOL`` before the duration, without collision.
    time_to_goal : float or None
        [s], when reached.
    duration : float
        Simulated time limit [s].
    steps : int
        Control steps simulated.
    collisions : int
        Collision events found by the simulator's independent check.
    max_depth : float
        Deepest penetration [m] (0 without collision).
    min_clearance : float or None
        Smallest robot-disc-to-obstacle distance [m] over the run (None: no obstacles).
    fallbacks : int
        Steps whose applied input was a certified substitute (not the MPC's).
    fallbacks_by_reason : dict of str to int
        Those steps by ``"stage: reason"``.
    over_budget : int
        Steps on which some stage overran its time budget (each degraded to its certified
        anytime result and said so in ``StepInfo.over_budget``).
    stall_time : float
        Time [s] standing still (speed below ``STALL_SPEED``) away from the goal.
    path_length : float
        Travelled distance [m].
    smoothness : float
        :math:`\\sum_k \\|u_{k+1} - u_k\\|^2` over the applied inputs.
    step_time : dict of str to dict
        Per stage (``STAGES`` and any other the controller reports): ``median``, ``p99``,
        ``max`` wall time per step [s].
    reachable : bool or None
        The scene's reachability flag (None: unknown, e.g. a hand-made file).
    shortest_path_length : float or None
        [m], from the scene's metadata.
    wall_time : float
        Wall time [s] of the whole episode (scene generation included).
    cpu_time : float
        CPU time [s] of the process during the episode (load-independent cost: on a busy
        machine the wall time also counts waiting for a core).
    error : str
        Exception text (status ``exception``) or the simulator's abort message.
    robot_fault_contacts, obstacle_fault_contacts : int
        Continuous-time contacts (``Result.contacts``, :mod:`tunnelqp.contacts`) the robot
        caused (it drove into a static, slower or receding obstacle) and that an obstacle
        caused (it ran into a robot standing, escaping or slower).
    robot_fault_depth : float
        Deepest robot-fault contact [m] (0 without).
    goal_blocked : int
        Steps whose goal lay inside an obstacle dilated by the robot radius (a moving
        obstacle passing over it; ``StepInfo.goal_status`` ``inside_obstacle``).  A campaign
        counts them here instead of letting every episode print the controller's
        :class:`~tunnelqp.errors.GoalUnreachableWarning`.
    """

    key: str
    seed: int
    family: str
    robot: str
    scene: str
    controller: str
    status: EpisodeStatus
    reached: bool
    time_to_goal: float | None
    duration: float
    steps: int
    collisions: int
    max_depth: float
    min_clearance: float | None
    fallbacks: int
    fallbacks_by_reason: dict[str, int] = field(default_factory=dict)
    over_budget: int = 0
    stall_time: float = 0.0
    path_length: float = 0.0
    smoothness: float = 0.0
    step_time: dict[str, dict[str, float]] = field(default_factory=dict)
    reachable: bool | None = None
    shortest_path_length: float | None = None
    wall_time: float = 0.0
    cpu_time: float = 0.0
    error: str = ""
    robot_fault_contacts: int = 0
    obstacle_fault_contacts: int = 0
    robot_fault_depth: float = 0.0
    goal_blocked: int = 0

    @property
    def failed(self) -> bool:
        """A failure worth a replayable file: collision, exception, or a timeout with a goal
        that is reachable (or not known to be unreachable)."""
        if self.status in (EpisodeStatus.COLLISION, EpisodeStatus.EXCEPTION):
            return True
        return self.status is EpisodeStatus.TIMEOUT and self.reachable is not False

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (status as its value; non-finite floats as None)."""
        d = asdict(self)
        d["status"] = self.status.value
        return plain_data(d)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> EpisodeRow:
        """Inverse of :meth:`to_dict` (unknown keys ignored)."""
        names = cls.__dataclass_fields__
        kw = {k: v for k, v in d.items() if k in names}
        kw["status"] = EpisodeStatus(kw["status"])
        return cls(**kw)

    def comparable(self) -> dict[str, Any]:
        """The row without the wall-clock fields (what must repeat across workers; the count
        of budget overruns depends on the machine's load)."""
        d = self.to_dict()
        for k in ("step_time", "wall_time", "cpu_time", "over_budget"):
            d.pop(k)
        return d



_NUMBER = re.compile(r"[-+]?\d+(\.\d*)?(e[-+]?\d+)?")


def fallback_reason(statuses: Mapping[str, str]) -> str:
    """``"stage: status (reason)"`` of a fallback step from its stage statuses: the stage that
    made the applied input a substitute (numbers removed, so that equal causes count together).

    In order: a stage that failed (``error``, ``robot_in_collision``, a ``fallback`` of the
    path or the MPC, the ``sweep`` escape), else the controller's ``escape`` entry (an escape,
    realignment or multi-point turn that replaced the MPC's own input, with its
    :class:`~tunnelqp.escape.EscapeReason`), else the first degraded stage (a fallback star
    world), else ``"unspecified"``.
    """
    parsed = []
    for stage, text in statuses.items():
        text = str(text)
        word = text.split(":")[0].split(" ")[0]
        rest = text.split(":", 1)[1].strip() if ":" in text else ""
        parsed.append((str(stage), word, rest))
    for stage, word, rest in parsed:
        if (word in ("error", "robot_in_collision") or (word == "fallback" and stage in
                                                         ("path", "mpc"))
                or (stage == "sweep" and word == "escape")):
            return _reason_text(stage, word, rest)
    for stage, word, rest in parsed:
        if stage == "escape":
            return _reason_text(stage, word, rest)
    for stage, word, rest in parsed:
        if word == "fallback":
            return _reason_text(stage, word, rest)
    return "unspecified"


def _reason_text(stage: str, word: str, rest: str) -> str:
    if word == "error":  # "error: TypeName: message" -> the type
        rest = rest.split(":")[0]
    elif word == "robot_in_collision":
        rest = ""
    rest = re.split(r"[\[({]", rest)[0]  # drop lists of indices, coordinates
    rest = _NUMBER.sub("#", rest)[:60].strip()
    return f"{stage}: {word}" + (f" ({rest})" if rest else "")


def _step_time(infos: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, float]]:
    stages: dict[str, list[float]] = {}
    for info in infos:
        for k, v in (info.get("timings") or {}).items():
            stages.setdefault(str(k), []).append(float(v))
    out = {}
    for k in [*STAGES, *sorted(set(stages) - set(STAGES))]:
        vals = stages.get(k)
        if vals:
            arr = np.asarray(vals)
            out[k] = {"median": float(np.median(arr)), "p99": float(np.percentile(arr, 99)),
                      "max": float(arr.max())}
    return out


def row_from_result(spec: EpisodeSpec, controller: str, scenario: Scenario, result: Any,
                    wall_time: float) -> EpisodeRow:
    """The :class:`EpisodeRow` of a finished simulation."""
    meta = scene_meta(scenario)
    pos = np.asarray(result.positions, dtype=float)
    seg = np.linalg.norm(np.diff(pos, axis=0), axis=1) if len(pos) > 1 else np.zeros(0)
    dt = float(result.dt)
    # every recorded step ends before the goal is reached, so standing still there is a stall
    stall = float(np.count_nonzero(seg < STALL_SPEED * dt) * dt)
    u = np.asarray(result.inputs, dtype=float)
    smooth = float(np.sum(np.diff(u, axis=0) ** 2)) if len(u) > 1 else 0.0
    reasons: dict[str, int] = {}
    for info in result.infos:
        if info.get("status") not in (None, "ok"):
            r = fallback_reason(info.get("statuses") or {})
            reasons[r] = reasons.get(r, 0) + 1
    collisions = len(result.collisions)
    if collisions:
        status = EpisodeStatus.COLLISION
    elif result.status == "aborted":
        status = EpisodeStatus.EXCEPTION
    elif result.reached:
        status = EpisodeStatus.REACHED
    else:
        status = EpisodeStatus.TIMEOUT
    reachable, spl = reachability(scenario, use_meta=not (spec.is_scene and spec.perturb > 0))
    robot_fault = result.contacts_of(ContactClass.ROBOT_FAULT)
    obstacle_fault = result.contacts_of(ContactClass.OBSTACLE_FAULT)
    return EpisodeRow(
        key=spec.key, seed=spec.seed, family=spec.family or str(meta.get("family", "")),
        robot=spec.robot or scenario.robot.model, scene=spec.scene, controller=controller,
        status=status, reached=bool(result.reached) and not collisions,
        time_to_goal=None if result.time_to_goal is None or collisions
        else float(result.time_to_goal),
        duration=float(scenario.duration), steps=len(result.inputs), collisions=collisions,
        max_depth=max((float(c["depth"]) for c in result.collisions), default=0.0),
        min_clearance=float(result.min_clearance) if math.isfinite(result.min_clearance)
        else None,
        fallbacks=int(result.fallbacks), fallbacks_by_reason=reasons,
        over_budget=int(result.over_budget), stall_time=stall,
        path_length=float(seg.sum()), smoothness=smooth, step_time=_step_time(result.infos),
        reachable=reachable, shortest_path_length=spl,
        wall_time=float(wall_time), error=str(result.message or ""),
        robot_fault_contacts=len(robot_fault), obstacle_fault_contacts=len(obstacle_fault),
        robot_fault_depth=max((float(c.depth) for c in robot_fault), default=0.0),
        goal_blocked=sum(i.get("goal_status") == "inside_obstacle" for i in result.infos),
    )


def _exception_row(spec: EpisodeSpec, controller: str, scenario: Scenario | None,
                   exc: BaseException, wall_time: float) -> EpisodeRow:
    meta = scene_meta(scenario) if scenario is not None else {}
    frame = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
    where = f" (at {frame.filename.rsplit('/', 1)[-1]}:{frame.lineno})" if frame else ""
    msg = (str(exc).splitlines() or [""])[0]
    return EpisodeRow(
        key=spec.key, seed=spec.seed, family=spec.family, robot=spec.robot, scene=spec.scene,
        controller=controller, status=EpisodeStatus.EXCEPTION, reached=False,
        time_to_goal=None,
        duration=float(scenario.duration) if scenario is not None else float("nan"),
        steps=0, collisions=0, max_depth=0.0, min_clearance=None, fallbacks=0,
        reachable=None if meta.get("reachable") is None else bool(meta["reachable"]),
        shortest_path_length=meta.get("shortest_path_length"), wall_time=wall_time,
        error=f"{type(exc).__name__}: {msg}{where}")


class _Timed:
    """A controller whose ``step`` calls are timed from outside (wall clock).

    It passes on what the simulator asks of the controller: ``accepts_motion`` (a
    velocity-aware controller gets the obstacles with their motion models, from which it
    builds their sweeps; hidden, it would get plain polygons and, with a large ``v_obs_max``,
    sweeps that cover everything, i.e. the poses at t on every step).
    """

    def __init__(self, controller: Any) -> None:
        self.controller = controller
        self.times: list[float] = []

    @property
    def accepts_motion(self) -> bool:
        return bool(getattr(self.controller, "accepts_motion", False))

    def reset(self) -> None:
        self.times.clear()
        if hasattr(self.controller, "reset"):
            self.controller.reset()

    def step(self, x: Any, obstacles: Any, goal: Any, t: float) -> Any:
        tic = time.perf_counter()
        out = self.controller.step(x, obstacles, goal, t)
        self.times.append(time.perf_counter() - tic)
        return out


def simulate_episode(spec: EpisodeSpec, controller: ControllerSpec | None = None, *,
                     record_obstacles: bool = False
                     ) -> tuple[Scenario | None, Any, EpisodeRow]:
    """Run one episode; returns ``(scenario, result, row)``.

    ``scenario`` is None when building it failed, ``result`` is None when the episode raised;
    the row always exists (status ``exception`` then).
    """
    from tunnelqp.simulation import simulate

    ctrl = controller or ControllerSpec()
    tic, cpu = time.perf_counter(), time.process_time()
    scenario = None
    try:
        scenario = build_scenario(spec)
        if ctrl.overrides:  # the controller's overrides may set dt / duration too
            scenario = scenario.with_overrides(**dict(ctrl.overrides))
        timed = _Timed(make_controller(ControllerSpec(ctrl.name), scenario))
        with warnings.catch_warnings():  # counted in the row's goal_blocked instead
            warnings.simplefilter("ignore", GoalUnreachableWarning)
            result = simulate(scenario, timed, goal_tol=GOAL_TOL,
                              record_obstacles=record_obstacles)
    except Exception as exc:  # an episode's failure is a row, not a crashed campaign
        row = _exception_row(spec, ctrl.name, scenario, exc, time.perf_counter() - tic)
        return scenario, None, dataclasses.replace(row, cpu_time=time.process_time() - cpu)
    row = row_from_result(spec, ctrl.name, scenario, result, time.perf_counter() - tic)
    if timed.times:
        t = np.asarray(timed.times)
        step = {"median": float(np.median(t)), "p99": float(np.percentile(t, 99)),
                "max": float(t.max())}
        row = dataclasses.replace(row, step_time={"step": step, **row.step_time})
    return scenario, result, dataclasses.replace(row, cpu_time=time.process_time() - cpu)


def run_episode(spec: EpisodeSpec, controller: ControllerSpec | None = None) -> EpisodeRow:
    """Run one episode and return its row (never raises for a failing episode)."""
    return simulate_episode(spec, controller)[2]

"""Scenario files (YAML) and the built-in scenarios.

A scenario is a robot, a goal and a set of (possibly moving) obstacles, plus the sampling time,
the simulated duration, plotting bounds and controller parameter overrides.  File format
(DESIGN section 10; every key except ``robot`` and ``goal`` optional)::

    name: corridor
    description: one line
    dt: 0.2
    duration: 30
    goal: [0.5, 5.5]
    robot: {model: unicycle, radius: 0.25, state: [9.0, 4.0], v: [0.0, 1.5]}
    bounds: [[0, 2], [10, 9]]
    controller: {rho0: 0.3, N: 5}
    obstacles:
      - polygon: [[2, 5], [8, 5], [8, 6], [2, 6]]
      - circle: {center: [-2, 4], radius: 1.1}
        motion: {interval: [[6.5, [10, 4]]]}
    meta: {family: clutter, seed: 3}     # free-form plain data (see Scenario.meta)

``robot.state`` is either a position ``[x, y]`` (the heading then points at the goal) or a full
state of the robot model.  Parsing is strict: unknown keys and wrong types raise
:class:`~tunnelqp.errors.InvalidScenarioError` naming the key and the file.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import shapely
import yaml

import tunnelqp.crowd  # noqa: F401  (registers the social_force motion)
from tunnelqp.errors import (
    InvalidObstacleError,
    InvalidParameterError,
    InvalidRobotError,
    InvalidScenarioError,
)
from tunnelqp.obstacles import Obstacle, obstacle_from_dict
from tunnelqp.params import ControllerParams
from tunnelqp.robots import Robot, make_robot
from tunnelqp.validation import check_point
from tunnelqp.yamlio import load_yaml, plain_data

__all__ = ["Scenario", "builtin_scenario_names", "list_scenarios", "load_scenario",
           "scenario_from_dict"]

_TOP_KEYS = ("name", "description", "dt", "duration", "goal", "robot", "bounds", "controller",
             "obstacles", "meta", "holds")
#: Top-level scenario keys that ``Scenario.with_overrides`` accepts besides controller params.
SCENARIO_OVERRIDES = ("dt", "duration", "holds")


class FrozenMeta(dict):
    """A read-only ``dict`` (picklable, unlike ``MappingProxyType``) for ``Scenario.meta``."""

    __slots__ = ()

    def _readonly(self, *args: Any, **kwargs: Any) -> None:
        raise TypeError("Scenario.meta is read-only; build a new Scenario with "
                        "dataclasses.replace(scenario, meta={...})")

    __setitem__ = __delitem__ = _readonly  # type: ignore[assignment]
    clear = pop = popitem = setdefault = update = __ior__ = _readonly  # type: ignore[assignment]

    def __reduce__(self) -> tuple[Any, ...]:
        return (FrozenMeta, (dict(self),))


def _freeze_meta(value: Any, key: str, where: str) -> Any:
    """Validate plain data (str keys; None, bool, int, float, str, lists, mappings) and freeze
    it: mappings become :class:`FrozenMeta`, lists tuples."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    if isinstance(value, (list, tuple)):
        return tuple(_freeze_meta(v, f"{key}[{i}]", where) for i, v in enumerate(value))
    if isinstance(value, Mapping):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise _err(where, key, f"keys must be strings, got {k!r}")
            out[k] = _freeze_meta(v, f"{key}.{k}", where)
        return FrozenMeta(out)
    raise _err(where, key, f"must be plain data (null, bool, number, string, list, mapping), "
                           f"got {type(value).__name__}")


def _thaw_meta(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {k: _thaw_meta(v) for k, v in value.items()}
    if isinstance(value, tuple):
        return [_thaw_meta(v) for v in value]
    return value


@dataclass(frozen=True, eq=False)
class Scenario:
    """A robot, a goal and obstacles; what ``simulate`` runs.

    Attributes
    ----------
    name, description : str
    obstacles : tuple of Obstacle
        Undilated obstacles (the simulator dilates them by ``robot.radius``).
    robot : Robot
    x0 : ndarray, shape (robot.nx,)
        Initial state.
    goal : ndarray, shape (2,)
        Goal position p_g.
    dt, duration : float
        Sampling time and simulated time limit [s].
    bounds : ndarray, shape (2, 2)
        ``[[xmin, ymin], [xmax, ymax]]`` plotting limits.
    controller : dict
        Overrides of :class:`~tunnelqp.controller.ControllerParams` fields (``dt`` excluded).
    source : str or None
        File the scenario was read from.
    meta : Mapping
        Free-form plain data about the scenario (e.g. the generator, seed and knobs of a random
        scene, see :mod:`tunnelqp.scenes`), read-only; written under ``meta:`` in YAML when
        not empty.  Nested mappings are read-only too and lists become tuples.
    holds : bool
        Whether the simulator enforces Assumption 2 by holding an obstacle about to reach the
        robot (``True``, the paper's setting) or moves every obstacle along its true motion
        (``False``; YAML top-level ``holds: false``).  See :func:`tunnelqp.simulation.simulate`.
    """

    name: str
    description: str
    obstacles: tuple[Obstacle, ...]
    robot: Robot
    x0: np.ndarray
    goal: np.ndarray
    dt: float = 0.2
    duration: float = 30.0
    bounds: np.ndarray = field(default_factory=lambda: np.array([[-5.0, -5.0], [5.0, 5.0]]))
    controller: dict[str, Any] = field(default_factory=dict)
    source: str | None = None
    meta: Mapping[str, Any] = field(default_factory=FrozenMeta)
    holds: bool = True

    def __post_init__(self) -> None:
        where = f"scenario file {self.source}" if self.source else f"scenario {self.name!r}"
        if not isinstance(self.robot, Robot):
            raise _err(where, "robot", f"must be a tunnelqp Robot, got {type(self.robot).__name__}")
        _check_controller(self.controller, where, self.robot)
        if not isinstance(self.meta, Mapping):
            raise _err(where, "meta", f"must be a mapping, got {type(self.meta).__name__}")
        object.__setattr__(self, "meta", _freeze_meta(self.meta, "meta", where))
        if not isinstance(self.holds, (bool, np.bool_)):
            raise _err(where, "holds", f"must be true or false, got {self.holds!r}")
        object.__setattr__(self, "holds", bool(self.holds))
        for name in ("dt", "duration"):
            object.__setattr__(self, name, _positive_number(getattr(self, name), name, where))
        try:
            x0 = self.robot.check_state(self.x0)
        except InvalidRobotError as exc:
            raise _err(where, "robot.state", str(exc)) from None
        goal = check_point(self.goal, f"{where}: key 'goal'", InvalidScenarioError)
        bounds = np.array(self.bounds, dtype=float)
        if bounds.shape != (2, 2) or not np.isfinite(bounds).all():
            raise _err(where, "bounds", f"must be finite [[xmin, ymin], [xmax, ymax]], "
                                        f"got {self.bounds!r}")
        for name, arr in (("x0", x0), ("goal", goal), ("bounds", bounds)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        for i, o in enumerate(self.obstacles):
            if not isinstance(o, Obstacle):
                raise _err(where, f"obstacles[{i}]", f"must be a tunnelqp Obstacle (Circle, "
                           f"Ellipse, Polygon), got {type(o).__name__}")
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        object.__setattr__(self, "controller", dict(self.controller))

    @property
    def n_steps(self) -> int:
        """Number of control steps in ``duration``."""
        return math.ceil(self.duration / self.dt - 1e-9)

    def controller_params(self) -> ControllerParams:
        """``ControllerParams`` with this scenario's overrides and its sampling time ``dt``."""
        return ControllerParams(**{**self.controller, "dt": self.dt})

    def with_overrides(self, **overrides: Any) -> Scenario:
        """A copy with controller parameters (or ``dt``, ``duration``, ``holds``) changed.

        Raises
        ------
        InvalidScenarioError
            Unknown key or a bad value.
        """
        where = f"scenario file {self.source}" if self.source else f"scenario {self.name!r}"
        known = set(ControllerParams.field_names()) | set(SCENARIO_OVERRIDES)
        unknown = sorted(set(overrides) - known)
        if unknown:
            raise InvalidScenarioError(
                f"unknown parameter(s) {unknown}; known: "
                f"{', '.join(sorted(known))}")
        top = {k: overrides.pop(k) for k in SCENARIO_OVERRIDES if k in overrides}
        for k, v in top.items():
            if k == "holds":
                if not isinstance(v, (bool, np.bool_)):
                    raise _err(where, "holds", f"must be true or false, got {v!r}")
                continue
            top[k] = _positive_number(v, k, where)
        return dataclasses.replace(self, controller={**self.controller, **overrides}, **top)

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form (the YAML file's content); ``scenario_from_dict`` inverts it."""
        robot = dict(self.robot.to_dict())
        robot["state"] = plain_data(self.x0, for_yaml=True)
        out = {
            "name": self.name,
            "description": self.description,
            "dt": plain_data(self.dt, for_yaml=True),
            "duration": plain_data(self.duration, for_yaml=True),
            "goal": plain_data(self.goal, for_yaml=True),
            "robot": plain_data(robot, for_yaml=True),
            "bounds": plain_data(self.bounds, for_yaml=True),
            "controller": plain_data(self.controller, for_yaml=True),
            "obstacles": [plain_data(o.to_dict(), for_yaml=True) for o in self.obstacles],
            **({"meta": _thaw_meta(self.meta)} if self.meta else {}),
        }
        if not self.holds:
            out["holds"] = False
        return out

    def to_yaml(self, path: str | Path | None = None) -> str:
        """Write the scenario as YAML (to ``path`` when given); returns the text."""
        text = yaml.safe_dump(self.to_dict(), sort_keys=False, default_flow_style=None,
                              width=4096)
        if path is not None:
            Path(path).write_text(text)
        return text


# ----------------------------------------------------------------------------------------
# parsing
# ----------------------------------------------------------------------------------------
def _err(where: str, key: str, msg: str) -> InvalidScenarioError:
    return InvalidScenarioError(f"{where}: key '{key}': {msg}")


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _positive_number(v: Any, key: str, where: str) -> float:
    if not _is_number(v) or not math.isfinite(v) or v <= 0:
        raise _err(where, key, f"must be a finite number > 0, got {v!r}")
    return float(v)


def _vector(v: Any, key: str, where: str, n: int | None = 2) -> np.ndarray:
    if not isinstance(v, (list, tuple)) or not all(_is_number(c) for c in v) \
            or (n is not None and len(v) != n):
        what = f"a list of {n} numbers" if n else "a list of numbers"
        raise _err(where, key, f"must be {what}, got {v!r}")
    arr = np.asarray(v, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise _err(where, key, f"must be finite, got {v!r}")
    return arr


def _check_controller(ctrl: Any, where: str, robot: Robot | None = None) -> None:
    if not isinstance(ctrl, Mapping):
        raise _err(where, "controller", f"must be a mapping, got {ctrl!r}")
    if "dt" in ctrl:
        raise _err(where, "controller.dt", "set the sampling time with the top-level 'dt'")
    unknown = sorted(set(ctrl) - set(ControllerParams.field_names()))
    if unknown:
        raise _err(where, f"controller.{unknown[0]}",
                   f"unknown controller parameter; known: "
                   f"{', '.join(n for n in ControllerParams.field_names() if n != 'dt')}")
    try:
        ControllerParams(**ctrl)
    except InvalidParameterError as exc:
        raise InvalidScenarioError(f"{where}: key 'controller': {exc}") from None
    except (TypeError, ValueError) as exc:  # e.g. R given as a string
        bad = {k: v for k, v in ctrl.items() if isinstance(v, str) and k not in
               ("tunnel", "solver")}
        raise InvalidScenarioError(
            f"{where}: key 'controller': wrong value type"
            + (f" for {sorted(bad)} (numbers expected)" if bad else f" ({exc})")) from None
    if robot is not None and "R" in ctrl:
        R = ctrl["R"]
        n = len(R) if isinstance(R, (list, tuple)) else 1
        if n != robot.nu:
            raise _err(where, "controller.R",
                       f"has {n} entries but the {robot.model} robot has {robot.nu} inputs "
                       f"({', '.join(robot.input_names)}), got {R!r}")


def _default_bounds(obstacles: tuple[Obstacle, ...], pts: list[np.ndarray]) -> np.ndarray:
    geoms = [o.at(0.0) for o in obstacles]
    xy = np.vstack(pts)
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    if geoms:
        b = shapely.bounds(np.array(geoms, dtype=object))
        lo = np.minimum(lo, b[:, :2].min(axis=0))
        hi = np.maximum(hi, b[:, 2:].max(axis=0))
    return np.array([lo - 1.0, hi + 1.0])


def scenario_from_dict(d: Any, source: str | None = None) -> Scenario:
    """Build and validate a :class:`Scenario` from its dictionary (parsed YAML) form."""
    where = f"scenario file {source}" if source else "scenario"
    if not isinstance(d, Mapping):
        raise InvalidScenarioError(f"{where}: must be a mapping of keys, got {type(d).__name__}")
    unknown = sorted(set(d) - set(_TOP_KEYS))
    if unknown:
        raise _err(where, unknown[0], f"unknown key; known: {', '.join(_TOP_KEYS)}")
    for key in ("robot", "goal"):
        if key not in d:
            raise _err(where, key, "is required")
    name = d.get("name", Path(source).stem if source else "scenario")
    if not isinstance(name, str) or not name:
        raise _err(where, "name", f"must be a non-empty string, got {name!r}")
    desc = d.get("description", "")
    if not isinstance(desc, str):
        raise _err(where, "description", f"must be a string, got {desc!r}")
    dt = _positive_number(d.get("dt", 0.2), "dt", where)
    duration = _positive_number(d.get("duration", 30.0), "duration", where)
    holds = d.get("holds", True)
    if not isinstance(holds, bool):
        raise _err(where, "holds", f"must be true or false, got {holds!r}")
    goal = _vector(d["goal"], "goal", where)

    # robot
    rd = d["robot"]
    if not isinstance(rd, Mapping):
        raise _err(where, "robot", f"must be a mapping, got {rd!r}")
    if "model" not in rd:
        raise _err(where, "robot.model", "is required (unicycle, omnidirectional, bicycle)")
    if "state" not in rd:
        raise _err(where, "robot.state", "is required ([x, y] or a full state)")
    params = {k: v for k, v in rd.items() if k not in ("model", "state")}
    try:
        robot = make_robot(rd["model"], **params)
    except InvalidRobotError as exc:
        raise InvalidScenarioError(f"{where}: key 'robot': {exc}") from None
    except TypeError as exc:
        raise InvalidScenarioError(f"{where}: key 'robot': {exc}") from None
    state = _vector(rd["state"], "robot.state", where, n=None)
    try:
        if len(state) == robot.nx:
            x0 = robot.check_state(state)
        elif len(state) == 2:
            delta = goal - state
            heading = math.atan2(delta[1], delta[0]) if np.any(delta != 0) else 0.0
            x0 = robot.initial_state(state, heading)
        else:
            raise _err(where, "robot.state",
                       f"must be a position [x, y] or a full {robot.model} state "
                       f"({', '.join(robot.state_names)}), got {len(state)} numbers")
    except InvalidRobotError as exc:
        raise InvalidScenarioError(f"{where}: key 'robot.state': {exc}") from None

    # obstacles
    od = d.get("obstacles", [])
    if od is None:
        od = []
    if not isinstance(od, list):
        raise _err(where, "obstacles", f"must be a list, got {type(od).__name__}")
    obstacles = []
    for i, item in enumerate(od):
        default = None
        if isinstance(item, Mapping):
            kind = next((k for k in ("circle", "ellipse", "polygon") if k in item), "obstacle")
            default = f"{kind}#{i}"
        try:
            obstacles.append(obstacle_from_dict(item, default_name=default))
        except InvalidObstacleError as exc:
            raise InvalidScenarioError(f"{where}: key 'obstacles[{i}]': {exc}") from None
    names = [o.name for o in obstacles]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise _err(where, "obstacles", f"obstacle names must be unique, repeated: {dup}")
    obstacles = tuple(obstacles)

    # bounds
    if "bounds" in d:
        b = d["bounds"]
        if not isinstance(b, (list, tuple)) or len(b) != 2:
            raise _err(where, "bounds", f"must be [[xmin, ymin], [xmax, ymax]], got {b!r}")
        bounds = np.array([_vector(b[0], "bounds[0]", where), _vector(b[1], "bounds[1]", where)])
        if np.any(bounds[1] <= bounds[0]):
            raise _err(where, "bounds", f"max must exceed min, got {b!r}")
    else:
        bounds = _default_bounds(obstacles, [robot.h(x0), goal])

    ctrl = d.get("controller", {})
    if ctrl is None:
        ctrl = {}
    _check_controller(ctrl, where, robot)
    ctrl = {k: (tuple(v) if isinstance(v, list) else v) for k, v in ctrl.items()}
    meta = d.get("meta", {})
    if meta is None:
        meta = {}
    if not isinstance(meta, Mapping):
        raise _err(where, "meta", f"must be a mapping, got {type(meta).__name__}")
    return Scenario(name=name, description=desc, obstacles=obstacles, robot=robot, x0=x0,
                    goal=goal, dt=dt, duration=duration, bounds=bounds, controller=ctrl,
                    source=source, meta=_freeze_meta(meta, "meta", where), holds=holds)


# ----------------------------------------------------------------------------------------
# files and built-ins
# ----------------------------------------------------------------------------------------
def _builtin_dir():
    return resources.files("tunnelqp").joinpath("scenarios")


def builtin_scenario_names() -> list[str]:
    """Names of the built-in scenarios (files ``tunnelqp/scenarios/*.yaml``)."""
    return sorted(p.name[:-5] for p in _builtin_dir().iterdir() if p.name.endswith(".yaml"))


def _read_yaml(text: str, where: str) -> Any:
    return load_yaml(text, f"scenario file {where}")


#: Prefix that forces a built-in scenario: ``builtin:corridor``.
BUILTIN_PREFIX = "builtin:"


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a built-in scenario by name, or a scenario YAML file by path.

    A plain built-in name (``corridor``) always means the built-in, even when a file or a
    directory of that name exists in the working directory (give ``./corridor`` for the file);
    ``builtin:NAME`` forces the built-in.  Anything else is a path.

    Raises
    ------
    InvalidScenarioError
        Unknown name, missing or unreadable file, or malformed content.
    """
    names = builtin_scenario_names()
    s = str(name_or_path)
    forced = s.startswith(BUILTIN_PREFIX)
    if forced or (isinstance(name_or_path, str) and s in names):
        name = s[len(BUILTIN_PREFIX):] if forced else s
        if name not in names:
            raise InvalidScenarioError(
                f"unknown built-in scenario {name!r}; built-ins: {', '.join(names)}")
        res = _builtin_dir().joinpath(f"{name}.yaml")
        label = str(res)
        return scenario_from_dict(_read_yaml(res.read_text(), label), source=label)
    path = Path(s)
    if path.suffix.lower() in (".yaml", ".yml") or path.exists() or "/" in s:
        if path.is_dir():
            raise InvalidScenarioError(f"scenario file {s} is a directory")
        if not path.is_file():
            raise InvalidScenarioError(f"scenario file {s} not found")
        try:
            text = path.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise InvalidScenarioError(f"scenario file {s}: cannot read: {exc}") from None
        return scenario_from_dict(_read_yaml(text, s), source=s)
    raise InvalidScenarioError(
        f"unknown scenario {s!r}; built-ins: {', '.join(names)} (or give a .yaml path)")


def list_scenarios() -> list[tuple[str, str]]:
    """``(name, one-line description)`` of every built-in scenario, sorted by name."""
    out = []
    for name in builtin_scenario_names():
        d = _read_yaml(_builtin_dir().joinpath(f"{name}.yaml").read_text(), name)
        desc = d.get("description", "") if isinstance(d, Mapping) else ""
        out.append((name, str(desc).strip().splitlines()[0] if desc else ""))
    return out

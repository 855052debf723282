r"""Seeded random scene families: ``random_scene(family, robot, seed, **knobs) -> Scenario``.

Seed to scene
-------------
``random_scene`` draws everything from one ``numpy.random.default_rng(seed)`` (PCG64), in a
fixed order per family, and rounds every generated coordinate to 1 mm, so a (family, seed,
knobs) triple gives the same scene on any machine with the same numpy major version (numpy
keeps ``Generator`` streams stable across platforms; it does not promise them across major
versions).  The *robot does not enter the draws*: the same seed gives the same layout, start,
goal and initial heading for the unicycle, the omnidirectional and the bicycle robot, so
robots are compared on paired scenes.

Common rules (all families)
---------------------------
* Robots: the built-in scenes' models and limits (:data:`ROBOT_SPECS`), radius
  :data:`ROBOT_RADIUS` = 0.25 m; the omnidirectional robot also takes the built-in scene's
  controller override ``R = (10, 10)``.
* Start and goal are at least 5 m apart (every family's distance knob is >= 5 m) and free: the
  obstacles dilated by the robot radius (``Obstacle.dilate(r).at(t)``) keep a distance larger than
  the knob ``margin`` from them at ``t = 0``; moving obstacles also keep it from the start for
  the first :data:`START_CLEAR_TIME` s, and obstacles that come to rest (waypoints, interval)
  keep it from the goal at rest.  An obstacle that violates this is redrawn (up to
  :data:`MAX_TRIES` times, then left out).
* ``dt = 0.2``; ``duration = 5 * ceil((slack + L / speed) / 5)`` seconds, with ``L`` the
  shortest-path length in the dilated ``t = 0`` snapshot (1.5 times the straight distance
  when there is none) and the knobs ``speed`` (a typical average speed, default 0.4 m/s: well
  below the 1-1.5 m/s limits because the robot slows near obstacles) and ``slack`` (default
  15 s: turning on the spot, waiting for moving obstacles).
* ``scenario.meta``: ``generator``, ``family``, ``robot``, ``seed``, ``knobs`` (all of them,
  resolved), ``reachable`` and ``shortest_path_length`` (None when unreachable) from
  :func:`~tunnelqp.scenes.reachability.scenario_reachability` (snapshots at ``t = 0`` and at
  ``duration``), ``obstacles`` (their number) and, in ``narrow`` and ``rooms``,
  ``narrowest_gap`` (the narrowest slot, gap or doorway [m]).

Families
--------
Distributions are uniform: :math:`U[a, b]` for numbers, :math:`U\{a..b\}` for integers, and a
range knob ``(lo, hi)`` is drawn as :math:`U[lo, hi]` (a single number fixes it).  "The line"
is the segment from start to goal; "the band" is the rectangle of points at most ``spread``
from the line (extended 0.5 m past both ends).  Start: :math:`U[-1, 1]^2`; goal direction
:math:`U[0, 2\pi)` and distance ``distance`` (+2 mm against rounding); initial heading: the
direction to the goal plus :math:`U[-h, h]`, ``h = heading_noise``.  Shapes: see
:mod:`tunnelqp.scenes.shapes`.

``clutter``
    ``n_obstacles`` static obstacles, kind uniform over ``shapes`` (circles, ellipses, convex
    polygons, U, L, stars), size ``size``, centre uniform in the band.  They may intersect.
``dynamic``
    As clutter (``n_obstacles`` static), plus ``n_moving`` moving obstacles, kind uniform over
    ``shapes``, size ``moving_size``, with a motion model uniform over ``motions``, speeds
    :math:`U[0.2, v_{max}]` (``max_speed``), and with probability ``p_rotate`` a rotation rate
    :math:`\pm U[0.1, \omega_{max}]` (``max_rotation``) on top of the motion:

    - ``velocity``: crosses the line at :math:`U[0.15, 0.85]` of it at time :math:`U[1, 10]` s,
      direction the line's normal (either side) turned by :math:`U[-\pi/4, \pi/4]`;
    - ``waypoints``: starts in the band, visits :math:`U\{1..3\}` points of the band, then rests;
    - ``interval``: starts in the band, reaches :math:`U\{2..3\}` points of the band at times
      set by speeds :math:`U[0.2, v_{max}]` (at least 0.5 s per leg), then rests;
    - ``sinusoidal``: oscillates across the line (direction the normal turned by
      :math:`U[-\pi/6, \pi/6]`, peak speed :math:`U[0.2, v_{max}]`, period :math:`U[4, 12]` s),
      centred within its stroke of the line.
``crowd``
    ``n_obstacles`` moving circles of radius ``radius`` crossing the line at :math:`U[0.1, 0.9]`
    of it, direction the normal (either side) turned by :math:`U[-\pi/6, \pi/6]`, speed
    :math:`U[v_{min}, v_{max}]` (``min_speed``, ``max_speed``); with probability
    ``p_sinusoidal`` an oscillation across the line (period :math:`U[6, 14]` s), otherwise
    constant velocity crossing at time :math:`U[0, T]`, :math:`T` = ``crossing_window``.
    With ``pedestrians`` = ``social_force`` (names, drawn uniformly per circle; default
    ``crossing``, the above) a circle is instead a social-force walker
    (:mod:`tunnelqp.crowd`) at desired speed :math:`U[v_{min}, v_{max}]`, walking to and fro
    between :math:`q \mp h e` (:math:`q` its crossing point, :math:`e` its direction,
    :math:`h \sim U[1.5, 4]` m), reacting to the other walkers and to the robot; such a
    scene has ``holds = False`` (pedestrians cannot be held).
``narrow``
    The robot starts inside a slot: two 0.6 m thick blocks of length ``slot_length`` along an
    axis of any direction :math:`U[0, 2\pi)`, ``gap`` robot diameters apart (widened to
    :math:`2 (r + margin) + 1` cm if that is more, so the start keeps its margin); start on the slot
    axis at :math:`U[-1/4, 1/4]` of its length from its centre, heading any
    (``heading_noise = pi``).  Between slot and goal, ``n_walls`` walls (0.3 m thick, length
    ``wall_length``, centred :math:`U[-1, 1]` m off the line) across the line, each with
    :math:`U\{1..2\}` gaps of ``gap`` robot diameters: the first centred within 1.5 m of the
    line, the second anywhere along the wall (0.5 m from its ends and from the first gap).
``rooms``
    A ``rows`` x ``cols`` grid of rooms of sides ``room_size`` (per row and column), closed by
    0.2 m walls.  A random spanning tree of the room adjacency gets doorways (``door`` robot
    diameters wide, uniform along the wall), every other inner wall one with probability
    ``p_extra_door``.  Start and goal in two different rooms, uniform in their interiors,
    at least ``distance`` apart (after 300 draws: opposite corners of the building, never
    closer than 5 m); ``n_inside`` obstacles per room (size ``inside_size``), each
    moving with probability ``p_moving`` (sinusoidal or waypoints inside the room, speed
    :math:`U[0.2, v_{max}]`, rotating with probability ``p_rotate``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely

from tunnelqp.crowd import SocialForce
from tunnelqp.errors import InvalidParameterError
from tunnelqp.obstacles import (
    Circle,
    ConstantVelocity,
    Interval,
    Motion,
    Obstacle,
    Sinusoidal,
    Waypoints,
)
from tunnelqp.robots import make_robot
from tunnelqp.scenarios import Scenario
from tunnelqp.scenes.knobs import Knob, KnobKind, resolve_knobs
from tunnelqp.scenes.reachability import dilated_snapshot, scenario_reachability, shortest_path
from tunnelqp.scenes.shapes import SHAPES, random_shape, rectangle
from tunnelqp.scenes.shapes import rounded as _r

__all__ = ["FAMILIES", "FAMILY_KNOBS", "MOTIONS", "PEDESTRIANS", "ROBOTS", "ROBOT_RADIUS",
           "ROBOT_SPECS", "random_scene"]

#: Robot radius of every generated scene [m] (the built-in scenes' value).
ROBOT_RADIUS = 0.25
#: Robot models and limits (from the built-in scenes ``corridor``, ``omni_static`` and
#: ``bicycle_slalom``) and their controller overrides.
ROBOT_SPECS: dict[str, tuple[dict[str, Any], dict[str, Any]]] = {
    "unicycle": ({"model": "unicycle", "radius": ROBOT_RADIUS, "v": (0.0, 1.5),
                  "omega": (-1.5, 1.5)}, {}),
    "omnidirectional": ({"model": "omnidirectional", "radius": ROBOT_RADIUS, "vmax": 1.0},
                        {"R": (10.0, 10.0)}),
    "bicycle": ({"model": "bicycle", "radius": ROBOT_RADIUS, "wheelbase": 0.5,
                 "v": (-0.5, 1.5), "steering_rate": (-1.0, 1.0), "max_steering": 0.6}, {}),
}
ROBOTS = ("unicycle", "omnidirectional", "bicycle")
#: Motion models the ``dynamic`` family draws from.
MOTIONS = ("velocity", "waypoints", "interval", "sinusoidal")
#: Pedestrian models of the ``crowd`` family: kinematic crossers or social-force walkers.
PEDESTRIANS = ("crossing", "social_force")
#: Moving obstacles keep clear of the start during the first this many seconds.
START_CLEAR_TIME = 1.0
#: Draws of one obstacle (or of start/goal) before it is left out (or a fallback is used).
MAX_TRIES = 30
_REST_TIME = 1.0e4  # "at rest": after every waypoint/interval motion has ended
_MIN_SPEED = 0.2

_SHAPE_NAMES = tuple(SHAPES)
_D = 2.0 * ROBOT_RADIUS


def _common(margin: float = 0.1, heading_noise: float = math.pi / 4) -> dict[str, Knob]:
    return {
        "margin": Knob(margin, KnobKind.FLOAT, 0.0, 5.0,
                       "clearance of start and goal from the dilated obstacles [m]"),
        "heading_noise": Knob(heading_noise, KnobKind.FLOAT, 0.0, math.pi,
                              "initial heading: direction to the goal + U[-h, h] [rad]"),
        "speed": Knob(0.4, KnobKind.FLOAT, 0.05, 5.0,
                      "typical average speed for the duration [m/s]"),
        "slack": Knob(15.0, KnobKind.FLOAT, 0.0, 3600.0, "extra duration [s]"),
    }


_SHAPES_KNOB = Knob(_SHAPE_NAMES, KnobKind.NAMES, choices=_SHAPE_NAMES,
                    doc="obstacle kinds, drawn uniformly")
_CLUTTER = {
    "n_obstacles": Knob((3, 20), KnobKind.INT_RANGE, 0, 500, "static obstacles"),
    "size": Knob((0.3, 1.2), KnobKind.FLOAT_RANGE, 0.05, 10.0,
                 "characteristic obstacle radius [m]"),
    "distance": Knob((6.0, 12.0), KnobKind.FLOAT_RANGE, 5.0, 200.0,
                     "start-goal distance [m]"),
    "spread": Knob(2.5, KnobKind.FLOAT, 0.0, 100.0,
                   "half-width of the band of obstacle centres around the line [m]"),
    "shapes": _SHAPES_KNOB,
}

#: Knobs of every family (name -> :class:`~tunnelqp.scenes.knobs.Knob`), defaults included.
FAMILY_KNOBS: dict[str, dict[str, Knob]] = {
    "clutter": {**_CLUTTER, **_common()},
    "dynamic": {
        **_CLUTTER,
        "n_obstacles": Knob((2, 12), KnobKind.INT_RANGE, 0, 500, "static obstacles"),
        "n_moving": Knob((1, 6), KnobKind.INT_RANGE, 0, 200, "moving obstacles"),
        "moving_size": Knob((0.25, 0.7), KnobKind.FLOAT_RANGE, 0.05, 10.0,
                            "characteristic radius of the moving obstacles [m]"),
        "motions": Knob(MOTIONS, KnobKind.NAMES, choices=MOTIONS,
                        doc="motion models of the moving obstacles, drawn uniformly"),
        "max_speed": Knob(1.0, KnobKind.FLOAT, _MIN_SPEED, 10.0,
                          "top speed of the moving obstacles [m/s]"),
        "p_rotate": Knob(0.3, KnobKind.FLOAT, 0.0, 1.0,
                         "probability that a moving obstacle also rotates"),
        "max_rotation": Knob(0.5, KnobKind.FLOAT, 0.1, 5.0, "top rotation rate [rad/s]"),
        **_common(),
    },
    "crowd": {
        "n_obstacles": Knob((10, 40), KnobKind.INT_RANGE, 0, 500, "moving circles"),
        "radius": Knob((0.2, 0.5), KnobKind.FLOAT_RANGE, 0.05, 5.0, "circle radius [m]"),
        "distance": Knob((8.0, 14.0), KnobKind.FLOAT_RANGE, 5.0, 200.0,
                         "start-goal distance [m]"),
        "min_speed": Knob(0.2, KnobKind.FLOAT, 0.01, 10.0, "slowest circle [m/s]"),
        "max_speed": Knob(1.0, KnobKind.FLOAT, 0.01, 10.0, "fastest circle [m/s]"),
        "p_sinusoidal": Knob(0.25, KnobKind.FLOAT, 0.0, 1.0,
                             "probability that a circle oscillates across the line"),
        "crossing_window": Knob(20.0, KnobKind.FLOAT, 0.0, 600.0,
                                "constant-velocity circles cross the line at U[0, T] [s]"),
        "pedestrians": Knob(("crossing",), KnobKind.NAMES, choices=PEDESTRIANS,
                            doc="circle models, drawn uniformly: 'crossing' (kinematic, "
                                "ignoring the robot) or 'social_force' (reacting to each "
                                "other and the robot; the scene then has no holds)"),
        **_common(),
    },
    "narrow": {
        "gap": Knob((1.2, 3.0), KnobKind.FLOAT_RANGE, 1.05, 20.0,
                    "width of slots and gaps [robot diameters]"),
        "slot_length": Knob((1.5, 3.0), KnobKind.FLOAT_RANGE, 0.5, 20.0,
                            "length of the start slot [m]"),
        "n_walls": Knob((1, 3), KnobKind.INT_RANGE, 0, 10, "walls with gaps across the line"),
        "wall_length": Knob((8.0, 14.0), KnobKind.FLOAT_RANGE, 1.0, 100.0,
                            "length of a wall [m]"),
        "distance": Knob((7.0, 12.0), KnobKind.FLOAT_RANGE, 5.0, 200.0,
                         "start-goal distance [m]"),
        **_common(margin=0.03, heading_noise=math.pi),
    },
    "rooms": {
        "rows": Knob((1, 2), KnobKind.INT_RANGE, 1, 8, "rows of rooms"),
        "cols": Knob((2, 3), KnobKind.INT_RANGE, 2, 8, "columns of rooms"),
        "room_size": Knob((4.0, 6.0), KnobKind.FLOAT_RANGE, 3.5, 50.0,
                          "side of a room (per row and column) [m]"),
        "door": Knob((1.2, 3.0), KnobKind.FLOAT_RANGE, 1.05, 20.0,
                     "doorway width [robot diameters]"),
        "p_extra_door": Knob(0.3, KnobKind.FLOAT, 0.0, 1.0,
                             "probability of a doorway in a wall off the spanning tree"),
        "distance": Knob(5.0, KnobKind.FLOAT, 5.0, 200.0, "least start-goal distance [m]"),
        "n_inside": Knob((0, 3), KnobKind.INT_RANGE, 0, 50, "obstacles per room"),
        "inside_size": Knob((0.3, 0.7), KnobKind.FLOAT_RANGE, 0.05, 5.0,
                            "characteristic radius of the obstacles in rooms [m]"),
        "shapes": _SHAPES_KNOB,
        "p_moving": Knob(0.3, KnobKind.FLOAT, 0.0, 1.0,
                         "probability that an obstacle in a room moves"),
        "max_speed": Knob(0.6, KnobKind.FLOAT, _MIN_SPEED, 10.0,
                          "top speed of the moving obstacles [m/s]"),
        "p_rotate": Knob(0.3, KnobKind.FLOAT, 0.0, 1.0,
                         "probability that a moving obstacle also rotates"),
        **_common(heading_noise=math.pi),
    },
}
FAMILIES = tuple(FAMILY_KNOBS)

_WALL = 0.3        # narrow: wall thickness [m]
_BLOCK = 0.6       # narrow: slot block thickness [m]
_ROOM_WALL = 0.2   # rooms: wall thickness [m]


# ----------------------------------------------------------------------------------------
# small helpers
# ----------------------------------------------------------------------------------------
def _unit(angle: float) -> np.ndarray:
    return np.array([math.cos(angle), math.sin(angle)])


def _turn(v: np.ndarray, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def _uniform(rng: np.random.Generator, pair: tuple[float, float]) -> float:
    return float(rng.uniform(pair[0], pair[1]))


def _integer(rng: np.random.Generator, pair: tuple[int, int]) -> int:
    return int(rng.integers(pair[0], pair[1] + 1))


@dataclass(frozen=True)
class _Line:
    """The start-goal line: ``at(a, b) = start + a u + b n`` (u along, n normal)."""

    start: np.ndarray
    goal: np.ndarray

    @property
    def length(self) -> float:
        return float(np.hypot(*(self.goal - self.start)))

    @property
    def u(self) -> np.ndarray:
        return (self.goal - self.start) / self.length

    @property
    def n(self) -> np.ndarray:
        return np.array([-self.u[1], self.u[0]])

    def at(self, a: float, b: float = 0.0) -> np.ndarray:
        return self.start + a * self.u + b * self.n

    def in_band(self, rng: np.random.Generator, spread: float) -> np.ndarray:
        return self.at(rng.uniform(-0.5, self.length + 0.5), rng.uniform(-spread, spread))


class _Clearance:
    """Whether an obstacle keeps start and goal free (the rule in the module docstring)."""

    def __init__(self, start: np.ndarray, goal: np.ndarray, margin: float) -> None:
        self.start = shapely.Point(start)
        self.goal = shapely.Point(goal)
        self.margin = margin

    def ok(self, ob: Obstacle) -> bool:
        dil = ob.dilate(ROBOT_RADIUS)
        t_start = (0.0,) if ob.is_static else tuple(
            np.linspace(0.0, START_CLEAR_TIME, round(START_CLEAR_TIME / 0.2) + 1))
        t_goal = (0.0, _REST_TIME) if isinstance(ob.motion, (Waypoints, Interval)) else (0.0,)
        return (all(shapely.distance(dil.at(t), self.start) > self.margin for t in t_start)
                and all(shapely.distance(dil.at(t), self.goal) > self.margin for t in t_goal))


@dataclass
class _Layout:
    start: np.ndarray
    goal: np.ndarray
    heading: float
    obstacles: list[Obstacle]
    bounds: np.ndarray
    summary: str
    extra: dict[str, Any] = field(default_factory=dict)
    holds: bool = True


def _endpoints(rng: np.random.Generator, distance: tuple[float, float]) -> _Line:
    start = _r(rng.uniform(-1.0, 1.0, 2))
    direction = _unit(rng.uniform(0.0, 2.0 * math.pi))
    goal = _r(start + (_uniform(rng, distance) + 0.002) * direction)
    return _Line(start, goal)


def _heading(rng: np.random.Generator, start: np.ndarray, goal: np.ndarray,
             noise: float) -> float:
    d = goal - start
    return _r(math.remainder(math.atan2(d[1], d[0]) + rng.uniform(-noise, noise), 2 * math.pi))


def _place(clear: _Clearance, draw: Callable[[], Obstacle]) -> Obstacle | None:
    for _ in range(MAX_TRIES):
        ob = draw()
        if clear.ok(ob):
            return ob
    return None


def _bounds(obstacles: list[Obstacle], points: list[np.ndarray], pad: float) -> np.ndarray:
    xy = np.vstack(points)
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    if obstacles:
        b = shapely.bounds(np.array([o.at(0.0) for o in obstacles], dtype=object))
        lo = np.minimum(lo, b[:, :2].min(axis=0))
        hi = np.maximum(hi, b[:, 2:].max(axis=0))
    return _r(np.array([lo - pad, hi + pad]))


def _static_clutter(rng: np.random.Generator, k: Mapping[str, Any], line: _Line,
                    clear: _Clearance) -> list[Obstacle]:
    out = []
    for i in range(_integer(rng, k["n_obstacles"])):
        ob = _place(clear, lambda i=i: random_shape(
            rng, k["shapes"], line.in_band(rng, k["spread"]), _uniform(rng, k["size"]), None,
            f"static{i}"))
        if ob is not None:
            out.append(ob)
    return out


def _rotation(rng: np.random.Generator, p: float, top: float) -> float:
    if rng.random() >= p:
        return 0.0
    return _r(rng.choice([-1.0, 1.0]) * rng.uniform(0.1, top))


def _line_motion(rng: np.random.Generator, kind: str, k: Mapping[str, Any], line: _Line,
                 w: float) -> tuple[np.ndarray, Motion]:
    """Initial centre and motion of a moving ``dynamic`` obstacle (module docstring)."""
    d, vmax, spread = line.length, k["max_speed"], k["spread"]
    if kind == "velocity":
        q = line.at(rng.uniform(0.15 * d, 0.85 * d))
        side = rng.choice([-1.0, 1.0])
        v = rng.uniform(_MIN_SPEED, vmax) * _turn(side * line.n, rng.uniform(-np.pi / 4,
                                                                             np.pi / 4))
        tc = rng.uniform(1.0, 10.0)
        return _r(q - v * tc), ConstantVelocity(v=tuple(_r(v)), rotation_rate=w)
    if kind == "waypoints":
        c0 = line.in_band(rng, spread)
        pts = [tuple(_r(line.in_band(rng, spread))) for _ in range(int(rng.integers(1, 4)))]
        return _r(c0), Waypoints(points=tuple(pts), speed=_r(rng.uniform(_MIN_SPEED, vmax)),
                                 rotation_rate=w)
    if kind == "interval":
        c0 = _r(line.in_band(rng, spread))
        prev, t, knots = c0, 0.0, []
        for _ in range(int(rng.integers(2, 4))):
            q = _r(line.in_band(rng, spread))
            t = _r(t + max(float(np.hypot(*(q - prev))) / rng.uniform(_MIN_SPEED, vmax), 0.5))
            knots.append((t, tuple(q)))
            prev = q
        return c0, Interval(points=tuple(knots), rotation_rate=w)
    # sinusoidal
    q = line.at(rng.uniform(0.15 * d, 0.85 * d))
    direction = _turn(line.n, rng.uniform(-np.pi / 6, np.pi / 6))
    speed = rng.uniform(_MIN_SPEED, vmax)
    period = rng.uniform(4.0, 12.0)
    stroke = speed * period / (2.0 * math.pi)
    c0 = q + direction * stroke * rng.uniform(-1.0, 1.0)
    return _r(c0), Sinusoidal(amplitude=tuple(_r(speed * direction)), period=_r(period),
                              rotation_rate=w)


# ----------------------------------------------------------------------------------------
# families
# ----------------------------------------------------------------------------------------
def _clutter(rng: np.random.Generator, k: Mapping[str, Any]) -> _Layout:
    line = _endpoints(rng, k["distance"])
    heading = _heading(rng, line.start, line.goal, k["heading_noise"])
    clear = _Clearance(line.start, line.goal, k["margin"])
    obs = _static_clutter(rng, k, line, clear)
    return _Layout(line.start, line.goal, heading, obs,
                   _bounds(obs, [line.start, line.goal], 1.0),
                   f"{len(obs)} static obstacles, start-goal {line.length:.1f} m")


def _dynamic(rng: np.random.Generator, k: Mapping[str, Any]) -> _Layout:
    lay = _clutter(rng, k)
    line = _Line(lay.start, lay.goal)
    clear = _Clearance(line.start, line.goal, k["margin"])
    moving: list[Obstacle] = []
    used = []
    for i in range(_integer(rng, k["n_moving"])):
        def draw(i: int = i) -> Obstacle:
            kind = k["motions"][int(rng.integers(len(k["motions"])))]
            w = _rotation(rng, k["p_rotate"], k["max_rotation"])
            c0, motion = _line_motion(rng, kind, k, line, w)
            return random_shape(rng, k["shapes"], c0, _uniform(rng, k["moving_size"]),
                                motion, f"moving{i}")
        ob = _place(clear, draw)
        if ob is not None:
            moving.append(ob)
            used.append(ob.motion.kind + ("+rotation" if ob.motion.rotation_rate else ""))
    obs = lay.obstacles + moving
    return _Layout(lay.start, lay.goal, lay.heading, obs,
                   _bounds(lay.obstacles, [lay.start, lay.goal], 2.0),
                   f"{len(lay.obstacles)} static and {len(moving)} moving obstacles "
                   f"({', '.join(used) or 'none'}), start-goal {line.length:.1f} m")


def _crowd(rng: np.random.Generator, k: Mapping[str, Any]) -> _Layout:
    line = _endpoints(rng, k["distance"])
    heading = _heading(rng, line.start, line.goal, k["heading_noise"])
    clear = _Clearance(line.start, line.goal, k["margin"])
    d = line.length
    lo_v, hi_v = sorted((k["min_speed"], k["max_speed"]))

    models = k["pedestrians"]

    def draw(i: int) -> Obstacle:
        # one model: no draw (the default 'crossing' crowd keeps its seed -> scene mapping)
        model = models[0] if len(models) == 1 else models[int(rng.integers(len(models)))]
        radius = _uniform(rng, k["radius"])
        q = line.at(rng.uniform(0.1 * d, 0.9 * d))
        direction = _turn(rng.choice([-1.0, 1.0]) * line.n, rng.uniform(-np.pi / 6, np.pi / 6))
        speed = rng.uniform(lo_v, hi_v)
        motion: Motion
        if model == "social_force":  # a pendulum walker across the line, desired speed
            half = rng.uniform(1.5, 4.0)
            return Circle(_r(q - half * direction), _r(radius),
                          SocialForce(goal=tuple(_r(q + half * direction)), speed=_r(speed)),
                          f"person{i}")
        if rng.random() < k["p_sinusoidal"]:
            period = rng.uniform(6.0, 14.0)
            stroke = speed * period / (2.0 * math.pi)
            c0 = q + direction * stroke * rng.uniform(-1.0, 1.0)
            motion = Sinusoidal(amplitude=tuple(_r(speed * direction)), period=_r(period))
        else:
            c0 = q - speed * direction * rng.uniform(0.0, k["crossing_window"])
            motion = ConstantVelocity(v=tuple(_r(speed * direction)))
        return Circle(_r(c0), _r(radius), motion, f"person{i}")

    obs = [ob for i in range(_integer(rng, k["n_obstacles"]))
           if (ob := _place(clear, lambda i=i: draw(i))) is not None]
    band = float(np.max(k["radius"])) + 4.0
    social = sum(isinstance(o.motion, SocialForce) for o in obs)
    return _Layout(line.start, line.goal, heading, obs,
                   _bounds([], [line.start, line.goal], band),
                   f"{len(obs)} moving circles crossing a {d:.1f} m line"
                   + (f" ({social} social-force walkers)" if social else ""),
                   holds=not social)


def _narrow(rng: np.random.Generator, k: Mapping[str, Any]) -> _Layout:
    start = _r(rng.uniform(-1.0, 1.0, 2))
    axis = _unit(rng.uniform(0.0, 2.0 * math.pi))
    across = np.array([-axis[1], axis[0]])
    # the slot is widened when needed so that the start keeps its margin (+1 cm for rounding)
    width = max(_D * _uniform(rng, k["gap"]), 2.0 * (ROBOT_RADIUS + k["margin"]) + 0.01)
    length = _uniform(rng, k["slot_length"])
    centre = start - axis * length * rng.uniform(-0.25, 0.25)
    off = 0.5 * (width + _BLOCK)
    blocks = [rectangle(centre + s * off * across - 0.5 * length * axis,
                        centre + s * off * across + 0.5 * length * axis, _BLOCK, name)
              for s, name in ((1.0, "slot_left"), (-1.0, "slot_right"))]
    # the goal: any direction that leaves it clear of the slot (fallback: along the axis)
    goal = None
    dilated = [b.dilate(ROBOT_RADIUS).at(0.0) for b in blocks]
    for _ in range(MAX_TRIES):
        g = _r(start + (_uniform(rng, k["distance"]) + 0.002)
               * _unit(rng.uniform(0.0, 2.0 * math.pi)))
        if all(shapely.distance(b, shapely.Point(g)) > k["margin"] for b in dilated):
            goal = g
            break
    if goal is None:
        goal = _r(start + (k["distance"][1] + length) * axis)
    line = _Line(start, goal)
    heading = _heading(rng, start, goal, k["heading_noise"])
    clear = _Clearance(start, goal, k["margin"])
    a_min = 0.75 * length + 0.5 * width + _BLOCK + 0.6
    a_max = line.length - 1.0
    walls: list[Obstacle] = []
    gaps = [width]
    placed: list[float] = []
    for wi in range(_integer(rng, k["n_walls"])):
        a = rng.uniform(a_min, a_max) if a_max > a_min else None
        if a is None or any(abs(a - p) < 1.0 for p in placed):
            continue
        placed.append(a)
        wall_len = _uniform(rng, k["wall_length"])
        b0 = rng.uniform(-1.0, 1.0)
        lo, hi = b0 - 0.5 * wall_len, b0 + 0.5 * wall_len
        holes = []
        for h in range(int(rng.integers(1, 3))):
            wg = _D * _uniform(rng, k["gap"])
            c_lo, c_hi = lo + 0.5 + 0.5 * wg, hi - 0.5 - 0.5 * wg
            if h == 0:  # the first gap near the line, so that it is the way through
                c_lo, c_hi = max(c_lo, -1.5), min(c_hi, 1.5)
            if c_hi <= c_lo:
                continue
            c = rng.uniform(c_lo, c_hi)
            if all(abs(c - hc) > 0.5 * (wg + hw) + 0.5 for hc, hw in holes):
                holes.append((c, wg))
        edges = [lo]
        for c, wg in sorted(holes):
            edges += [c - 0.5 * wg, c + 0.5 * wg]
            gaps.append(wg)
        edges.append(hi)
        for j in range(0, len(edges), 2):
            piece = rectangle(line.at(a, edges[j]), line.at(a, edges[j + 1]), _WALL,
                              f"wall{wi}_{j // 2}")
            if clear.ok(piece):
                walls.append(piece)
    obs = blocks + walls
    return _Layout(start, goal, heading, obs, _bounds(obs, [start, goal], 1.0),
                   f"start in a {width:.2f} m slot, {len(placed)} walls, gaps "
                   f"{min(gaps):.2f}-{max(gaps):.2f} m", {"narrowest_gap": _r(min(gaps))})


def _rooms(rng: np.random.Generator, k: Mapping[str, Any]) -> _Layout:
    rows, cols = _integer(rng, k["rows"]), _integer(rng, k["cols"])
    xs = np.concatenate([[0.0], np.cumsum(_r(rng.uniform(*k["room_size"], cols)))])
    ys = np.concatenate([[0.0], np.cumsum(_r(rng.uniform(*k["room_size"], rows)))])
    t = _ROOM_WALL
    # doors: a random spanning tree of the room grid (Kruskal on shuffled walls) plus extras
    units = [("v", i, j) for i in range(rows) for j in range(1, cols)] + \
            [("h", i, j) for i in range(1, rows) for j in range(cols)]
    parent = list(range(rows * cols))

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    doors: dict[tuple[str, int], list[tuple[float, float]]] = {}
    order = rng.permutation(len(units))
    tree = set()
    for idx in order:
        kind, i, j = units[idx]
        a, b = (i * cols + j - 1, i * cols + j) if kind == "v" else ((i - 1) * cols + j,
                                                                     i * cols + j)
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[ra] = rb
            tree.add(int(idx))
    widths = []
    for idx, (kind, i, j) in enumerate(units):
        if idx not in tree and rng.random() >= k["p_extra_door"]:
            continue
        lo, hi = (ys[i], ys[i + 1]) if kind == "v" else (xs[j], xs[j + 1])
        wd = min(_D * _uniform(rng, k["door"]), hi - lo - 2.0 * (t + 0.2))
        c = rng.uniform(lo + 0.5 * t + 0.2 + 0.5 * wd, hi - 0.5 * t - 0.2 - 0.5 * wd)
        key = (kind, j if kind == "v" else i)
        doors.setdefault(key, []).append((c - 0.5 * wd, c + 0.5 * wd))
        widths.append(wd)
    walls: list[Obstacle] = []
    lines = [("v", j) for j in range(cols + 1)] + [("h", i) for i in range(rows + 1)]
    for kind, m in lines:
        lo, hi = ((ys[0], ys[-1]) if kind == "v" else (xs[0], xs[-1]))
        edges = [lo - 0.5 * t]
        for a, b in sorted(doors.get((kind, m), [])):
            edges += [a, b]
        edges.append(hi + 0.5 * t)
        for q in range(0, len(edges), 2):
            a, b = edges[q], edges[q + 1]
            if b - a < 1e-3:
                continue
            p, r = ((np.array([xs[m], a]), np.array([xs[m], b])) if kind == "v"
                    else (np.array([a, ys[m]]), np.array([b, ys[m]])))
            walls.append(rectangle(p, r, t, f"wall_{kind}{m}_{q // 2}"))
    # start and goal in two different rooms
    inset = 0.5 * t + ROBOT_RADIUS + k["margin"] + 0.05

    def room_point(room: int) -> np.ndarray:
        i, j = divmod(room, cols)
        return _r(np.array([rng.uniform(xs[j] + inset, xs[j + 1] - inset),
                            rng.uniform(ys[i] + inset, ys[i + 1] - inset)]))

    n_rooms = rows * cols
    pair = None
    for _ in range(10 * MAX_TRIES):
        ra = int(rng.integers(n_rooms))
        rb = (ra + 1 + int(rng.integers(n_rooms - 1))) % n_rooms
        s, g = room_point(ra), room_point(rb)
        if np.hypot(*(g - s)) >= k["distance"]:
            pair = (s, g)
            break
    if pair is None:  # opposite corners of the building: at least the knob bounds' distance
        pair = (_r(np.array([xs[0] + inset, ys[0] + inset])),
                _r(np.array([xs[-1] - inset, ys[-1] - inset])))
    start, goal = pair
    heading = _heading(rng, start, goal, k["heading_noise"])
    clear = _Clearance(start, goal, k["margin"])
    inside: list[Obstacle] = []
    for room in range(n_rooms):
        i, j = divmod(room, cols)
        half = 0.5 * min(xs[j + 1] - xs[j], ys[i + 1] - ys[i])
        for q in range(_integer(rng, k["n_inside"])):
            def draw(i: int = i, j: int = j, q: int = q, room: int = room,
                     half: float = half) -> Obstacle:
                size = _uniform(rng, k["inside_size"])
                pad = 0.5 * t + size + 0.3
                c = np.array([rng.uniform(xs[j] + pad, xs[j + 1] - pad),
                              rng.uniform(ys[i] + pad, ys[i + 1] - pad)])
                motion = None
                if rng.random() < k["p_moving"]:
                    w = _rotation(rng, k["p_rotate"], 0.5)
                    speed = rng.uniform(_MIN_SPEED, k["max_speed"])
                    if rng.random() < 0.5:
                        direction = _unit(rng.uniform(0.0, 2.0 * math.pi))
                        stroke_max = max(half - size - 0.3, 0.1)
                        period = min(rng.uniform(4.0, 10.0), 2.0 * math.pi * stroke_max / speed)
                        motion = Sinusoidal(amplitude=tuple(_r(speed * direction)),
                                            period=_r(period), rotation_rate=w)
                    else:
                        pts = tuple(tuple(_r([rng.uniform(xs[j] + pad, xs[j + 1] - pad),
                                              rng.uniform(ys[i] + pad, ys[i + 1] - pad)]))
                                    for _ in range(int(rng.integers(1, 4))))
                        motion = Waypoints(points=pts, speed=_r(speed), rotation_rate=w)
                return random_shape(rng, k["shapes"], _r(c), size, motion,
                                    f"room{room}_{q}")
            ob = _place(clear, draw)
            if ob is not None:
                inside.append(ob)
    obs = walls + inside
    n_moving = sum(not o.is_static for o in inside)
    return _Layout(start, goal, heading, obs,
                   _r(np.array([[xs[0] - 1.0, ys[0] - 1.0], [xs[-1] + 1.0, ys[-1] + 1.0]])),
                   f"{rows}x{cols} rooms, {len(widths)} doorways, {len(inside)} obstacles "
                   f"inside ({n_moving} moving)",
                   {"narrowest_gap": _r(min(widths)) if widths else None})


_GENERATORS: dict[str, Callable[[np.random.Generator, Mapping[str, Any]], _Layout]] = {
    "clutter": _clutter,
    "dynamic": _dynamic,
    "crowd": _crowd,
    "narrow": _narrow,
    "rooms": _rooms,
}


# ----------------------------------------------------------------------------------------
# public entry point
# ----------------------------------------------------------------------------------------
def random_scene(family: str, robot: str, seed: int, **knobs: Any) -> Scenario:
    """A random scene of ``family`` for ``robot``, drawn from ``default_rng(seed)``.

    Parameters
    ----------
    family : str
        One of :data:`FAMILIES` (``clutter``, ``dynamic``, ``crowd``, ``narrow``, ``rooms``).
    robot : str
        One of :data:`ROBOTS` (``unicycle``, ``omnidirectional``, ``bicycle``).
    seed : int
        Non-negative integer; the same (family, seed, knobs) gives the same scene (module
        docstring), for every robot.
    **knobs
        The family's knobs (:data:`FAMILY_KNOBS`; their defaults and distributions are in
        the module docstring and docs/design/scenes.md).  A range knob takes ``(lo, hi)`` or
        one number.

    Returns
    -------
    Scenario
        An ordinary scenario (``to_yaml``, ``simulate``, ``tunnelqp run`` work on it) whose
        ``meta`` records family, robot, seed, knobs, ``reachable`` and
        ``shortest_path_length``.

    Raises
    ------
    InvalidParameterError
        Unknown family, robot or knob (the message lists the valid ones), a bad knob value
        or a bad seed.
    """
    if family not in _GENERATORS:
        raise InvalidParameterError(
            f"unknown scene family {family!r}; valid: {', '.join(FAMILIES)}")
    if robot not in ROBOT_SPECS:
        raise InvalidParameterError(f"unknown robot {robot!r}; valid: {', '.join(ROBOTS)}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InvalidParameterError(f"seed must be a non-negative integer, got {seed!r}")
    k = resolve_knobs(family, FAMILY_KNOBS[family], knobs)
    rng = np.random.default_rng(int(seed))
    lay = _GENERATORS[family](rng, k)
    spec, ctrl = ROBOT_SPECS[robot]
    rob = make_robot(**spec)
    x0 = rob.initial_state(lay.start, lay.heading)
    straight = float(np.hypot(*(lay.goal - lay.start)))
    first = shortest_path(dilated_snapshot(lay.obstacles, rob.radius, 0.0), lay.start,
                          lay.goal)
    length = first.length if first.reachable else 1.5 * straight
    duration = 5.0 * math.ceil((k["slack"] + length / k["speed"]) / 5.0)
    scenario = Scenario(
        name=f"{family}-{robot}-{int(seed)}",
        description=f"random {family} scene (seed {int(seed)}): {lay.summary}",
        obstacles=tuple(lay.obstacles), robot=rob, x0=x0, goal=lay.goal, dt=0.2,
        duration=duration, bounds=lay.bounds, controller=dict(ctrl), holds=lay.holds)
    reach = scenario_reachability(scenario, start_path=first)
    meta = {
        "generator": "tunnelqp.scenes",
        "family": family,
        "robot": robot,
        "seed": int(seed),
        "knobs": {name: list(v) if isinstance(v, tuple) else v for name, v in k.items()},
        "reachable": reach.reachable,
        "shortest_path_length": (round(reach.shortest_path_length, 6)
                                 if reach.start_path.reachable else None),
        "obstacles": len(lay.obstacles),
        **lay.extra,
    }
    return Scenario(name=scenario.name, description=scenario.description,
                    obstacles=scenario.obstacles, robot=rob, x0=x0, goal=lay.goal, dt=0.2,
                    duration=duration, bounds=lay.bounds, controller=dict(ctrl), meta=meta,
                    holds=lay.holds)

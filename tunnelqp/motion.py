r"""Motion models of obstacles: rigid motions as pure functions of time, and their velocities.

A motion model maps time to a rigid motion of an obstacle's body,
:math:`x \mapsto c + d(t) + R(\theta(t))(x - c)` about the body's reference point ``c``
(:mod:`tunnelqp.obstacles`), with ``d(t) = displacement(t)`` and ``theta(t) = rotation(t)``.
Models are frozen dataclasses with no integration state; each also knows its velocity, its
largest speed over an interval and the polyline of its path (continuous-time safety,
:mod:`tunnelqp.sweep`).  ``motion_from_dict`` reads the YAML ``motion:`` entry; other modules add
motion types with ``register_motion`` (:mod:`tunnelqp.crowd`).

The small validators here (``as_vec2``, ``as_scalar``) are shared with :mod:`tunnelqp.obstacles`.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tunnelqp.errors import InvalidObstacleError
from tunnelqp.validation import check_point

__all__ = [
    "ConstantVelocity",
    "Interval",
    "Motion",
    "Sinusoidal",
    "Static",
    "Waypoints",
    "as_scalar",
    "as_vec2",
    "motion_from_dict",
    "plain_number",
    "register_motion",
    "rotation_matrix",
]

# ----------------------------------------------------------------------------------------
# small validation helpers
# ----------------------------------------------------------------------------------------
def as_vec2(value: Any, what: str, owner: str) -> np.ndarray:
    arr = check_point(value, f"{owner}: {what}", InvalidObstacleError)
    arr.setflags(write=False)
    return arr


def as_scalar(value: Any, what: str, owner: str, *, positive: bool = False,
            nonnegative: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InvalidObstacleError(f"{owner}: {what} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise InvalidObstacleError(f"{owner}: {what} must be finite, got {value!r}")
    if positive and v <= 0:
        raise InvalidObstacleError(f"{owner}: {what} must be > 0, got {value!r}")
    if nonnegative and v < 0:
        raise InvalidObstacleError(f"{owner}: {what} must be >= 0, got {value!r}")
    return v


def rotation_matrix(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def plain_number(x: float) -> float | int:
    """Plain Python number for YAML/JSON output (ints stay ints when exact)."""
    x = float(x)
    return int(x) if x.is_integer() and abs(x) < 2**53 else x


# ----------------------------------------------------------------------------------------
# motion models
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Motion:
    r"""Base class of motion models: a rigid motion as a pure function of time.

    Attributes
    ----------
    rotation_rate : float
        Constant angular velocity [rad/s] about the obstacle's reference point:
        :math:`\theta(t) = \omega t`.
    """

    rotation_rate: float = field(default=0.0, kw_only=True)

    kind = "static"

    def __post_init__(self) -> None:
        object.__setattr__(self, "rotation_rate",
                           as_scalar(self.rotation_rate, "rotation_rate", type(self).__name__))

    def displacement(self, t: float) -> np.ndarray:
        """Translation ``d(t)`` of the reference point relative to its position at ``t = 0``."""
        raise NotImplementedError

    def rotation(self, t: float) -> float:
        r"""Rotation angle :math:`\theta(t) = \omega t` [rad] of the body about its reference."""
        return self.rotation_rate * float(t)

    def velocity(self, t: float) -> np.ndarray:
        r"""Velocity :math:`\dot d(t)` of the reference point [m/s] (right derivative at kinks)."""
        raise NotImplementedError

    def angular_rate(self, t: float) -> float:
        r"""Angular velocity :math:`\dot\theta(t) = \omega` [rad/s]."""
        return self.rotation_rate

    def max_speed(self, t0: float, t1: float) -> float:
        r"""An upper bound of :math:`\|\dot d(s)\|` over :math:`s \in [t_0, t_1]` [m/s]."""
        raise NotImplementedError

    def path(self, t0: float, t1: float) -> tuple[np.ndarray, float]:
        r"""Polyline through displacements :math:`d(s), s \in [t_0, t_1]`, and its error bound.

        Returns ``(points, err)``: the points :math:`d(s_0 = t_0), \dots, d(s_m = t_1)` at
        increasing times, such that every :math:`d(s)` lies within ``err`` of the polyline
        (``err = 0`` for piecewise-linear motions, whose polyline *is* the path).
        """
        return np.array([self.displacement(t0), self.displacement(t1)]), 0.0

    def bind(self, origin: np.ndarray) -> Motion:
        """The model for an obstacle whose reference point is ``origin`` at ``t = 0``.

        Only models given in absolute positions (:class:`Interval`, :class:`Waypoints`) use it.
        """
        return self

    @property
    def is_static(self) -> bool:
        return False

    @property
    def linear_velocity(self) -> np.ndarray | None:
        r"""``v`` when the motion is exactly :math:`d(t) = v\,t` (``displacement(t)`` computes
        ``v * t``, ``path`` is the base class's) and the body does not rotate, else None:
        :mod:`tunnelqp.sweep` then moves many such bodies with one array operation, the
        same arithmetic."""
        return None

    def _base_dict(self) -> dict[str, Any]:
        return {"rotation_rate": plain_number(self.rotation_rate)} if self.rotation_rate else {}

    def to_dict(self) -> dict[str, Any]:
        raise NotImplementedError


@dataclass(frozen=True)
class Static(Motion):
    """No translation (the body may still rotate with ``rotation_rate``)."""

    kind = "static"

    def displacement(self, t: float) -> np.ndarray:
        return np.zeros(2)

    def velocity(self, t: float) -> np.ndarray:
        return np.zeros(2)

    def max_speed(self, t0: float, t1: float) -> float:
        return 0.0

    @property
    def is_static(self) -> bool:
        return self.rotation_rate == 0.0

    def to_dict(self) -> dict[str, Any]:
        return self._base_dict()


@dataclass(frozen=True)
class ConstantVelocity(Motion):
    r"""Constant velocity ``v``: :math:`d(t) = v\,t`."""

    v: tuple[float, float] = (0.0, 0.0)

    kind = "velocity"

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "v", tuple(as_vec2(self.v, "velocity", "ConstantVelocity")))

    def displacement(self, t: float) -> np.ndarray:
        return np.asarray(self.v) * float(t)

    def velocity(self, t: float) -> np.ndarray:
        return np.asarray(self.v, dtype=float)

    @property
    def linear_velocity(self) -> np.ndarray | None:
        return np.asarray(self.v) if self.rotation_rate == 0.0 else None

    def max_speed(self, t0: float, t1: float) -> float:
        return float(np.hypot(*self.v))

    def to_dict(self) -> dict[str, Any]:
        return {"velocity": [plain_number(c) for c in self.v], **self._base_dict()}


@dataclass(frozen=True)
class Interval(Motion):
    r"""Piecewise-linear motion through positions reached at absolute times.

    ``points = [(t_1, q_1), ..., (t_m, q_m)]`` with :math:`0 \le t_1 < \dots < t_m`.  The
    reference point starts at its own initial position :math:`q_0` (``start``) at
    :math:`t_0 = 0`, moves linearly from :math:`q_{i-1}` to :math:`q_i` over
    :math:`[t_{i-1}, t_i]` and rests at :math:`q_m` after :math:`t_m`; it rests at
    :math:`q_0` for :math:`t < 0`.  If :math:`t_1 = 0` the obstacle is at :math:`q_1` from
    ``t = 0`` on.  ``start`` is filled in by the obstacle that owns the model.
    """

    points: tuple[tuple[float, tuple[float, float]], ...] = ()
    start: tuple[float, float] | None = None

    kind = "interval"

    def __post_init__(self) -> None:
        super().__post_init__()
        pts = []
        for i, item in enumerate(self.points):
            try:
                ti, qi = item
            except (TypeError, ValueError):
                raise InvalidObstacleError(
                    f"Interval: point {i} must be (t, (x, y)), got {item!r}") from None
            ti = as_scalar(ti, f"time of point {i}", "Interval", nonnegative=True)
            pts.append((ti, tuple(float(c) for c in as_vec2(qi, f"position of point {i}",
                                                          "Interval"))))
        if not pts:
            raise InvalidObstacleError("Interval: needs at least one (t, (x, y)) point")
        times = [p[0] for p in pts]
        if any(b <= a for a, b in itertools.pairwise(times)):
            raise InvalidObstacleError(f"Interval: times must be strictly increasing, got {times}")
        object.__setattr__(self, "points", tuple(pts))
        if self.start is not None:
            object.__setattr__(self, "start", tuple(float(c) for c in
                                                    as_vec2(self.start, "start", "Interval")))

    def bind(self, origin: np.ndarray) -> Interval:
        return Interval(points=self.points, start=tuple(float(c) for c in origin),
                        rotation_rate=self.rotation_rate)

    def _knots(self) -> tuple[np.ndarray, np.ndarray]:
        start = (0.0, 0.0) if self.start is None else self.start
        ts = [p[0] for p in self.points]
        qs = [p[1] for p in self.points]
        if ts[0] > 0:
            ts = [0.0, *ts]
            qs = [start, *qs]
        return np.asarray(ts), np.asarray(qs)

    def position(self, t: float) -> np.ndarray:
        """Absolute position of the reference point at time ``t``."""
        ts, qs = self._knots()
        t = float(t)
        if t < 0:
            return np.asarray(self.start if self.start is not None else (0.0, 0.0), dtype=float)
        return np.array([np.interp(t, ts, qs[:, 0]), np.interp(t, ts, qs[:, 1])])

    def displacement(self, t: float) -> np.ndarray:
        start = np.asarray(self.start if self.start is not None else (0.0, 0.0), dtype=float)
        return self.position(t) - start

    def _slopes(self) -> tuple[np.ndarray, np.ndarray]:
        ts, qs = self._knots()
        if len(ts) < 2:
            return ts, np.zeros((0, 2))
        return ts, np.diff(qs, axis=0) / np.diff(ts)[:, None]

    def velocity(self, t: float) -> np.ndarray:
        ts, slopes = self._slopes()
        t = float(t)
        i = int(np.searchsorted(ts, t, side="right")) - 1
        if t < 0 or i < 0 or i >= len(slopes):
            return np.zeros(2)
        return slopes[i].copy()

    def max_speed(self, t0: float, t1: float) -> float:
        ts, slopes = self._slopes()
        if not len(slopes):
            return 0.0
        live = (ts[1:] > float(t0)) & (ts[:-1] < float(t1))
        return float(np.hypot(slopes[live, 0], slopes[live, 1]).max()) if live.any() else 0.0

    def path(self, t0: float, t1: float) -> tuple[np.ndarray, float]:
        ts, _ = self._knots()
        inner = ts[(ts > float(t0)) & (ts < float(t1))]
        times = [float(t0), *inner.tolist(), float(t1)]
        return np.array([self.displacement(s) for s in times]), 0.0

    def to_dict(self) -> dict[str, Any]:
        return {"interval": [[plain_number(t), [plain_number(c) for c in q]]
                             for t, q in self.points],
                **self._base_dict()}


@dataclass(frozen=True)
class Waypoints(Motion):
    """Constant-speed motion along a polyline of absolute waypoints, then rest.

    The reference point starts at its own initial position (``start``) at ``t = 0`` and visits
    ``points`` in order at constant ``speed``; it rests at the last point afterwards (and at
    ``start`` for ``t < 0``).
    """

    points: tuple[tuple[float, float], ...] = ()
    speed: float = 1.0
    start: tuple[float, float] | None = None

    kind = "waypoints"

    def __post_init__(self) -> None:
        super().__post_init__()
        try:
            pts = np.asarray(self.points, dtype=float)
        except (TypeError, ValueError):
            raise InvalidObstacleError(
                f"Waypoints: points must be a list of (x, y), got {self.points!r}") from None
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 1:
            raise InvalidObstacleError(
                f"Waypoints: points must be a non-empty list of (x, y), got {self.points!r}")
        if not np.all(np.isfinite(pts)):
            raise InvalidObstacleError("Waypoints: points must be finite")
        object.__setattr__(self, "points", tuple(tuple(float(c) for c in p) for p in pts))
        object.__setattr__(self, "speed", as_scalar(self.speed, "speed", "Waypoints",
                                                  positive=True))
        if self.start is not None:
            object.__setattr__(self, "start", tuple(float(c) for c in
                                                    as_vec2(self.start, "start", "Waypoints")))

    def bind(self, origin: np.ndarray) -> Waypoints:
        return Waypoints(points=self.points, speed=self.speed,
                         start=tuple(float(c) for c in origin), rotation_rate=self.rotation_rate)

    def displacement(self, t: float) -> np.ndarray:
        poly, arclen = self._arclen()
        s = min(max(float(t), 0.0) * self.speed, arclen[-1])
        pos = np.array([np.interp(s, arclen, poly[:, 0]), np.interp(s, arclen, poly[:, 1])])
        return pos - poly[0]

    def _arclen(self) -> tuple[np.ndarray, np.ndarray]:
        """The polyline (start first) and its cumulative arc lengths (computed once)."""
        cached = self.__dict__.get("_polyline")
        if cached is None:
            start = np.asarray(self.start if self.start is not None else (0.0, 0.0),
                               dtype=float)
            poly = np.vstack([start, np.asarray(self.points)])
            arclen = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(poly, axis=0),
                                                                     axis=1))])
            cached = (poly, arclen)
            object.__setattr__(self, "_polyline", cached)
        return cached

    def velocity(self, t: float) -> np.ndarray:
        poly, arclen = self._arclen()
        s = float(t) * self.speed
        if float(t) < 0 or s >= arclen[-1]:
            return np.zeros(2)
        i = int(np.searchsorted(arclen, s, side="right")) - 1
        while arclen[i + 1] == arclen[i]:  # zero-length leg (repeated waypoint)
            i += 1
        d = poly[i + 1] - poly[i]
        return d / np.hypot(*d) * self.speed

    def max_speed(self, t0: float, t1: float) -> float:
        _, arclen = self._arclen()
        t_end = arclen[-1] / self.speed
        return self.speed if float(t1) > 0 and float(t0) < t_end else 0.0

    def path(self, t0: float, t1: float) -> tuple[np.ndarray, float]:
        _, arclen = self._arclen()
        knots = arclen / self.speed
        inner = knots[(knots > float(t0)) & (knots < float(t1))]
        times = [float(t0), *inner.tolist(), float(t1)]
        return np.array([self.displacement(s) for s in times]), 0.0

    def to_dict(self) -> dict[str, Any]:
        return {"waypoints": {"points": [[plain_number(c) for c in p] for p in self.points],
                              "speed": plain_number(self.speed)}, **self._base_dict()}


@dataclass(frozen=True)
class Sinusoidal(Motion):
    r"""Oscillation with velocity :math:`v_k(t) = A_k \cos(2\pi t / T)` per axis ``k``.

    Displacement :math:`d_k(t) = A_k \frac{T}{2\pi} \sin(2\pi t / T)` (zero at ``t = 0``).
    """

    amplitude: tuple[float, float] = (0.0, 0.0)
    period: float = 1.0

    kind = "sinusoidal"

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "amplitude",
                           tuple(as_vec2(self.amplitude, "amplitude", "Sinusoidal")))
        object.__setattr__(self, "period", as_scalar(self.period, "period", "Sinusoidal",
                                                   positive=True))

    def displacement(self, t: float) -> np.ndarray:
        w = 2.0 * math.pi / self.period
        return np.asarray(self.amplitude) * (math.sin(w * float(t)) / w)

    def velocity(self, t: float) -> np.ndarray:
        w = 2.0 * math.pi / self.period
        return np.asarray(self.amplitude, dtype=float) * math.cos(w * float(t))

    def max_speed(self, t0: float, t1: float) -> float:
        return float(np.hypot(*self.amplitude))

    def path(self, t0: float, t1: float, tol: float = 1e-3) -> tuple[np.ndarray, float]:
        r"""Chords of the curve; a chord of duration :math:`h` deviates from the curve by at most
        :math:`\|\ddot d\|_\infty h^2/8`, :math:`\|\ddot d\| \le \|A\|\,2\pi/T`."""
        acc = float(np.hypot(*self.amplitude)) * 2.0 * math.pi / self.period
        span = max(float(t1) - float(t0), 0.0)
        m = max(1, math.ceil(span * math.sqrt(acc / (8.0 * tol)))) if acc > 0 else 1
        times = _sample_times(float(t0), float(t1), m + 1,
                              math.copysign(1.0, t0), math.copysign(1.0, t1))
        h = span / m
        w = 2.0 * math.pi / self.period  # displacement(s) at every time s, row by row
        f = np.array([math.sin(w * s) / w for s in times])
        return np.asarray(self.amplitude) * f[:, None], acc * h * h / 8.0

    def to_dict(self) -> dict[str, Any]:
        return {"sinusoidal": {"amplitude": [plain_number(c) for c in self.amplitude],
                               "period": plain_number(self.period)}, **self._base_dict()}


@functools.lru_cache(maxsize=64)
def _sample_times(t0: float, t1: float, num: int, s0: float, s1: float) -> tuple[float, ...]:
    """``np.linspace(t0, t1, num)`` as floats (its own result), kept for recent intervals:
    the curved movers of a step share the interval of its sweep (or of a phase), and
    ``linspace`` costs most of :meth:`Sinusoidal.path` (about 11 of 18 us).  ``s0``, ``s1``:
    the signs of ``t0``, ``t1`` (equal keys for 0.0 and -0.0 otherwise; an end ``-0.0`` is
    kept as it is)."""
    return tuple(np.linspace(t0, t1, num).tolist())


_MOTION_KEYS = ("velocity", "interval", "waypoints", "sinusoidal")
#: Motion types defined in other modules (``register_motion``): key -> factory(spec, w, owner).
_MOTION_FACTORIES: dict[str, Callable[[Any, float, str], Motion]] = {}


def register_motion(key: str, factory: Callable[[Any, float, str], Motion]) -> None:
    """Make ``motion: {key: spec}`` readable: ``factory(spec, rotation_rate, owner)``.

    Used by :mod:`tunnelqp.crowd` (``social_force``), which builds on this module.
    """
    _MOTION_FACTORIES[key] = factory


def motion_from_dict(d: Mapping[str, Any] | None, owner: str = "obstacle") -> Motion:
    """Motion model from its dictionary form (the YAML ``motion:`` entry).

    Accepted forms: ``{}`` or ``None`` (static), ``{velocity: [vx, vy]}``,
    ``{interval: [[t, [x, y]], ...]}``, ``{waypoints: {points: [[x, y], ...], speed: s}}``,
    ``{sinusoidal: {amplitude: [ax, ay], period: T}}``; each optionally with
    ``rotation_rate: w`` [rad/s].
    """
    if d is None:
        return Static()
    if not isinstance(d, Mapping):
        raise InvalidObstacleError(f"{owner}: motion must be a mapping, got {d!r}")
    keys = (*_MOTION_KEYS, *_MOTION_FACTORIES)
    unknown = set(d) - {*keys, "rotation_rate", "static"}
    if unknown:
        raise InvalidObstacleError(
            f"{owner}: unknown motion type/key {sorted(unknown)}; "
            f"known: {', '.join((*keys, 'static', 'rotation_rate'))}")
    kinds = [k for k in keys if k in d]
    if len(kinds) > 1:
        raise InvalidObstacleError(f"{owner}: motion has several types {kinds}; give one")
    w = as_scalar(d.get("rotation_rate", 0.0), "rotation_rate", owner)
    try:
        if not kinds:
            return Static(rotation_rate=w)
        kind = kinds[0]
        spec = d[kind]
        if kind in _MOTION_FACTORIES:
            return _MOTION_FACTORIES[kind](spec, w, owner)
        if kind == "velocity":
            return ConstantVelocity(v=spec, rotation_rate=w)
        if kind == "interval":
            if not isinstance(spec, Sequence) or isinstance(spec, str):
                raise InvalidObstacleError(f"interval must be a list of [t, [x, y]], got {spec!r}")
            return Interval(points=tuple(tuple(p) if isinstance(p, Sequence) else p
                                         for p in spec), rotation_rate=w)
        if kind == "waypoints":
            if not isinstance(spec, Mapping) or set(spec) - {"points", "speed"} \
                    or "points" not in spec:
                raise InvalidObstacleError(
                    f"waypoints must be {{points: [...], speed: s}}, got {spec!r}")
            return Waypoints(points=spec["points"], speed=spec.get("speed", 1.0), rotation_rate=w)
        if not isinstance(spec, Mapping) or set(spec) - {"amplitude", "period"} \
                or not {"amplitude", "period"} <= set(spec):
            raise InvalidObstacleError(
                f"sinusoidal must be {{amplitude: [ax, ay], period: T}}, got {spec!r}")
        return Sinusoidal(amplitude=spec["amplitude"], period=spec["period"], rotation_rate=w)
    except InvalidObstacleError as exc:
        msg = str(exc)
        raise InvalidObstacleError(msg if msg.startswith(owner) else f"{owner}: {msg}") from None


# ----------------------------------------------------------------------------------------

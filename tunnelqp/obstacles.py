r"""Obstacles (circles, ellipses, polygons), their motion models and conservative dilation.

Geometry model
--------------
Every obstacle has a *body*: its shape at time ``t = 0`` in world coordinates, and a body
reference point ``reference`` (circle/ellipse: the centre; polygon: the area centroid unless
given).  A motion model maps time to a rigid motion of the body,

.. math::  O(t) = \{\, c + d(t) + R(\theta(t))\,(x - c) : x \in O(0) \,\},

with ``c = reference``, ``d(t) = motion.displacement(t)`` and ``theta(t) = motion.rotation(t)``
(rotation about the obstacle's own reference point).  Motion models are frozen dataclasses and
pure functions of time: there is no integration state.

``at(t)`` returns a shapely Polygon that *contains* the true shape (circles and ellipses are
replaced by circumscribed polygons), so anything that avoids ``at(t)`` avoids the obstacle.
``dilate(r)`` returns a new obstacle whose ``at(t)`` contains the exact Minkowski sum
:math:`O(t) \oplus \bar B(0, r)`.  ``distance(p, t)`` is the *signed* distance from a point to
the true (undilated, non-polygonised) shape: positive outside, ``-dist(p, boundary)`` inside.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np
import shapely

from tunnelqp.errors import InvalidObstacleError, InvalidParameterError
from tunnelqp.geometry import conservative_buffer
from tunnelqp.geometry.hull import hull_into
from tunnelqp.validation import check_point

__all__ = [
    "Circle",
    "ConstantVelocity",
    "Ellipse",
    "Interval",
    "Motion",
    "Obstacle",
    "Polygon",
    "Sinusoidal",
    "Static",
    "Waypoints",
    "motion_from_dict",
    "obstacle_from_dict",
    "register_motion",
]

#: Vertices of the circumscribed polygon used for circles and ellipses.
DEFAULT_RESOLUTION = 64
#: Unit regular octagon (vertex radius 1; the disc of radius cos(pi/8) is inside it).
_OCTAGON = np.column_stack([np.cos(np.arange(8) * np.pi / 4), np.sin(np.arange(8) * np.pi / 4)])


# ----------------------------------------------------------------------------------------
# small validation helpers
# ----------------------------------------------------------------------------------------
def _vec2(value: Any, what: str, owner: str) -> np.ndarray:
    arr = check_point(value, f"{owner}: {what}", InvalidObstacleError)
    arr.setflags(write=False)
    return arr


def _scalar(value: Any, what: str, owner: str, *, positive: bool = False,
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


def _rot(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def _num(x: float) -> float | int:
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
                           _scalar(self.rotation_rate, "rotation_rate", type(self).__name__))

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

    def _base_dict(self) -> dict[str, Any]:
        return {"rotation_rate": _num(self.rotation_rate)} if self.rotation_rate else {}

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
        object.__setattr__(self, "v", tuple(_vec2(self.v, "velocity", "ConstantVelocity")))

    def displacement(self, t: float) -> np.ndarray:
        return np.asarray(self.v) * float(t)

    def velocity(self, t: float) -> np.ndarray:
        return np.asarray(self.v, dtype=float)

    def max_speed(self, t0: float, t1: float) -> float:
        return float(np.hypot(*self.v))

    def to_dict(self) -> dict[str, Any]:
        return {"velocity": [_num(c) for c in self.v], **self._base_dict()}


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
            ti = _scalar(ti, f"time of point {i}", "Interval", nonnegative=True)
            pts.append((ti, tuple(float(c) for c in _vec2(qi, f"position of point {i}",
                                                          "Interval"))))
        if not pts:
            raise InvalidObstacleError("Interval: needs at least one (t, (x, y)) point")
        times = [p[0] for p in pts]
        if any(b <= a for a, b in itertools.pairwise(times)):
            raise InvalidObstacleError(f"Interval: times must be strictly increasing, got {times}")
        object.__setattr__(self, "points", tuple(pts))
        if self.start is not None:
            object.__setattr__(self, "start", tuple(float(c) for c in
                                                    _vec2(self.start, "start", "Interval")))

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
        return {"interval": [[_num(t), [_num(c) for c in q]] for t, q in self.points],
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
        object.__setattr__(self, "speed", _scalar(self.speed, "speed", "Waypoints",
                                                  positive=True))
        if self.start is not None:
            object.__setattr__(self, "start", tuple(float(c) for c in
                                                    _vec2(self.start, "start", "Waypoints")))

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
        return {"waypoints": {"points": [[_num(c) for c in p] for p in self.points],
                              "speed": _num(self.speed)}, **self._base_dict()}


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
                           tuple(_vec2(self.amplitude, "amplitude", "Sinusoidal")))
        object.__setattr__(self, "period", _scalar(self.period, "period", "Sinusoidal",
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
        times = np.linspace(float(t0), float(t1), m + 1)
        h = span / m
        return np.array([self.displacement(s) for s in times]), acc * h * h / 8.0

    def to_dict(self) -> dict[str, Any]:
        return {"sinusoidal": {"amplitude": [_num(c) for c in self.amplitude],
                               "period": _num(self.period)}, **self._base_dict()}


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
    w = _scalar(d.get("rotation_rate", 0.0), "rotation_rate", owner)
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
# exact distance kernels (numba)
# ----------------------------------------------------------------------------------------
#: Below this fraction of its semi-axis a coordinate is taken as 0 by the ellipse kernel (the
#: distance is 1-Lipschitz: the error is at most that coordinate, <= 1e-14 of the axis).
_AXIS_SNAP = 1e-14


@numba.njit(cache=True)
def _ellipse_sd_kernel(y0: float, y1: float, e0: float, e1: float) -> float:
    r"""Signed distance from (y0, y1), in the ellipse frame, to x^2/e0^2 + y^2/e1^2 = 1.

    Eberly's robust bisection on the Lagrange parameter, first quadrant by symmetry, with
    :math:`e_0 \ge e_1`.  The closest boundary point is :math:`x_0 = r_0 y_0/(s + r_0)`,
    :math:`x_1 = y_1/(s + 1)`, :math:`r_0 = (e_0/e_1)^2`, where :math:`s > -1` is the root of

    .. math:: G(s) = \Big(\frac{r_0 z_0}{s + r_0}\Big)^2 + \Big(\frac{z_1}{s+1}\Big)^2 - 1,
              \qquad z_i = y_i / e_i .

    We bisect on :math:`\sigma = s + 1 \in [z_1, \max(1, \lVert(r_0 z_0, z_1)\rVert)]`
    instead of :math:`s`: for a point inside a flat ellipse near its major axis the root is
    :math:`\sigma \approx y_1/x_1 \to 0`, and :math:`s + 1` formed from :math:`s \approx -1`
    loses every digit (a depth error of the order of the semi-axes, or a division by zero);
    :math:`\sigma` keeps full relative precision.  :math:`s + r_0 = \sigma + (r_0 - 1)` with
    :math:`r_0 - 1 = (e_0 - e_1)(e_0 + e_1)/e_1^2` formed without cancellation.
    A coordinate below ``_AXIS_SNAP`` of its axis is taken as 0 (the axis branches).
    """
    y0 = abs(y0)
    y1 = abs(y1)
    if e0 < e1:
        e0, e1 = e1, e0
        y0, y1 = y1, y0
    inside = (y0 / e0) ** 2 + (y1 / e1) ** 2 < 1.0
    if y0 <= _AXIS_SNAP * e0:
        y0 = 0.0
    if y1 <= _AXIS_SNAP * e1:
        y1 = 0.0
    if y1 > 0.0:
        if y0 > 0.0:
            z0 = y0 / e0
            z1 = y1 / e1
            g = z0 * z0 + z1 * z1 - 1.0
            if g == 0.0:
                return 0.0
            r0 = (e0 / e1) ** 2
            r0m1 = (e0 - e1) * (e0 + e1) / (e1 * e1)
            n0 = r0 * z0
            lo = z1
            hi = 1.0 if g < 0.0 else math.sqrt(n0 * n0 + z1 * z1)
            sig = lo
            for _ in range(2200):
                sig = 0.5 * (lo + hi)
                if sig == lo or sig == hi:
                    break
                ratio0 = n0 / (sig + r0m1)
                ratio1 = z1 / sig
                gg = ratio0 * ratio0 + ratio1 * ratio1 - 1.0
                if gg > 0.0:
                    lo = sig
                elif gg < 0.0:
                    hi = sig
                else:
                    break
            x0 = r0 * y0 / (sig + r0m1)
            x1 = y1 / sig
            d = math.sqrt((x0 - y0) ** 2 + (x1 - y1) ** 2)
        else:
            d = abs(y1 - e1)
    else:
        numer0 = e0 * y0
        denom0 = (e0 - e1) * (e0 + e1)
        if numer0 < denom0:
            xde0 = numer0 / denom0
            x0 = e0 * xde0
            x1 = e1 * math.sqrt(max(1.0 - xde0 * xde0, 0.0))
            d = math.sqrt((x0 - y0) ** 2 + x1 * x1)
        else:
            d = abs(y0 - e0)
    return -d if inside else d


@numba.njit(cache=True)
def _ellipse_sd_points(pts: np.ndarray, cx: float, cy: float, e0: float, e1: float,
                       theta: float) -> np.ndarray:
    """Signed distances of world points (n, 2) to the ellipse centred at (cx, cy), angle theta."""
    c = math.cos(theta)
    s = math.sin(theta)
    out = np.empty(pts.shape[0])
    for i in range(pts.shape[0]):
        dx = pts[i, 0] - cx
        dy = pts[i, 1] - cy
        out[i] = _ellipse_sd_kernel(c * dx + s * dy, -s * dx + c * dy, e0, e1)
    return out


@numba.njit(cache=True)
def _ellipse_sd_segment(ax: float, ay: float, bx: float, by: float, cx: float, cy: float,
                        e0: float, e1: float, theta: float) -> float:
    """min over the segment [a, b] of the ellipse's signed distance (convex: golden section)."""
    c = math.cos(theta)
    s = math.sin(theta)
    pax = c * (ax - cx) + s * (ay - cy)
    pay = -s * (ax - cx) + c * (ay - cy)
    pbx = c * (bx - cx) + s * (by - cy)
    pby = -s * (bx - cx) + c * (by - cy)
    lo = 0.0
    hi = 1.0
    ratio = 0.6180339887498949
    x1 = hi - ratio * (hi - lo)
    x2 = lo + ratio * (hi - lo)
    f1 = _ellipse_sd_kernel(pax + x1 * (pbx - pax), pay + x1 * (pby - pay), e0, e1)
    f2 = _ellipse_sd_kernel(pax + x2 * (pbx - pax), pay + x2 * (pby - pay), e0, e1)
    for _ in range(80):
        if f1 < f2:
            hi = x2
            x2 = x1
            f2 = f1
            x1 = hi - ratio * (hi - lo)
            f1 = _ellipse_sd_kernel(pax + x1 * (pbx - pax), pay + x1 * (pby - pay), e0, e1)
        else:
            lo = x1
            x1 = x2
            f1 = f2
            x2 = lo + ratio * (hi - lo)
            f2 = _ellipse_sd_kernel(pax + x2 * (pbx - pax), pay + x2 * (pby - pay), e0, e1)
    best = min(f1, f2)
    best = min(best, _ellipse_sd_kernel(pax, pay, e0, e1))
    best = min(best, _ellipse_sd_kernel(pbx, pby, e0, e1))
    return best


def _segment_point_distance(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    ab = b - a
    L2 = float(ab @ ab)
    lam = 0.0 if L2 == 0.0 else min(max(float((c - a) @ ab) / L2, 0.0), 1.0)
    return float(np.hypot(*(a + lam * ab - c)))


# ----------------------------------------------------------------------------------------
# obstacles
# ----------------------------------------------------------------------------------------
class Obstacle:
    """Base class: a rigid body shape moved by a :class:`Motion` model.

    Subclasses define ``_body_polygon()`` (a polygon containing the body at ``t = 0``), the
    exact signed distance in the body frame, ``dilate`` and ``to_dict``.
    """

    kind = "obstacle"

    def __init__(self, reference: np.ndarray, motion: Motion | Mapping | None,
                 name: str | None) -> None:
        if name is not None and not isinstance(name, str):
            raise InvalidObstacleError(f"{self.kind}: name must be a string, got {name!r}")
        self._name = name if name is not None else self.kind
        if motion is None:
            motion = Static()
        elif isinstance(motion, Mapping):
            motion = motion_from_dict(motion, owner=self._name)
        elif not isinstance(motion, Motion):
            raise InvalidObstacleError(
                f"{self._name}: unknown motion type {type(motion).__name__}; use Static, "
                "ConstantVelocity, Interval, Waypoints or Sinusoidal")
        self._reference = np.array(reference, dtype=float)
        self._reference.setflags(write=False)
        self._motion = motion.bind(self._reference)
        self._body: shapely.Polygon | None = None
        self._body_radius: float | None = None
        self._convex: bool | None = None

    # --- identity ----------------------------------------------------------------------
    @property
    def name(self) -> str:
        return self._name

    @property
    def motion(self) -> Motion:
        return self._motion

    @property
    def reference(self) -> np.ndarray:
        """Body reference point at ``t = 0`` (rotation centre, tracked by the motion)."""
        return self._reference

    @property
    def is_static(self) -> bool:
        return self._motion.is_static

    def with_name(self, name: str) -> Obstacle:
        """A copy with another name."""
        d = self.to_dict()
        d["name"] = name
        return obstacle_from_dict(d)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.to_dict()!r})"

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and self.to_dict() == other.to_dict()

    __hash__ = None  # type: ignore[assignment]

    # --- pose --------------------------------------------------------------------------
    def pose(self, t: float) -> tuple[np.ndarray, float]:
        """Reference point position and rotation angle at time ``t``."""
        return self._reference + self._motion.displacement(t), self._motion.rotation(t)

    def _to_body(self, p: np.ndarray, t: float) -> np.ndarray:
        """World point(s) at time ``t`` -> body coordinates (the body's frame at ``t = 0``)."""
        c, theta = self.pose(t)
        return (np.asarray(p, dtype=float) - c) @ _rot(theta) + self._reference

    def body(self) -> shapely.Polygon:
        """Polygon (containing the body) at ``t = 0``."""
        if self._body is None:
            self._body = self._body_polygon()
            shapely.prepare(self._body)
        return self._body

    def at(self, t: float) -> shapely.Polygon:
        """Polygon containing the obstacle at time ``t``."""
        c, theta = self.pose(t)
        body = self.body()
        if theta == 0.0 and np.all(c == self._reference):
            return body
        R = _rot(theta)
        ref = self._reference

        def move(xy: np.ndarray) -> np.ndarray:
            return (xy - ref) @ R.T + c

        return shapely.transform(body, move)

    # --- velocity and swept sets --------------------------------------------------------
    def velocity(self, t: float) -> np.ndarray:
        """Velocity of the reference point at time ``t`` [m/s] (the motion model's)."""
        return self._motion.velocity(t)

    def angular_rate(self, t: float) -> float:
        """Angular velocity of the body at time ``t`` [rad/s]."""
        return self._motion.angular_rate(t)

    def point_velocity(self, q: Any, t: float) -> np.ndarray:
        r"""Velocity of the body point at world position ``q`` at time ``t``:
        :math:`\dot d + \omega \times (q - c(t))`."""
        c, _ = self.pose(t)
        r = np.asarray(q, dtype=float) - c
        w = self._motion.angular_rate(t)
        return self._motion.velocity(t) + w * np.array([-r[1], r[0]])

    @property
    def body_radius(self) -> float:
        """Largest distance from the reference point to a point of ``body()`` [m]."""
        if self._body_radius is None:
            xy = np.asarray(self.body().exterior.coords)
            self._body_radius = float(np.hypot(*(xy - self._reference).T).max())
        return self._body_radius

    def max_point_speed(self, t0: float, t1: float) -> float:
        r"""Upper bound of the speed of any body point over :math:`[t_0, t_1]`:
        :math:`\max\|\dot d\| + |\omega|\,R_{body}`."""
        return (self._motion.max_speed(t0, t1)
                + abs(self._motion.rotation_rate) * self.body_radius)

    def swept(self, t0: float, t1: float) -> shapely.Polygon:
        r"""A polygon containing :math:`\bigcup_{s\in[t_0,t_1]} O(s)` (the obstacle's sweep).

        With :math:`\theta_0 = \theta(t_0)` and :math:`D = \{d(s) - d(t_0)\}`, each body point
        :math:`x(s) = c(s) + R(\theta(s))(x_0 - c)` is within
        :math:`|\theta(s) - \theta_0|\,\|x_0 - c\| \le |\omega|(t_1 - t_0) R_{body}` of
        :math:`c(s) + R(\theta_0)(x_0 - c) \in O'(t_0) + D`, where :math:`O'(t_0)` = ``at(t0)``.
        ``motion.path`` gives a polyline within ``err`` of :math:`D`, so

        .. math:: \bigcup_s O(s) \subset (\text{at}(t_0) \oplus P) \oplus
                  \bar B(0, |\omega|(t_1-t_0)R_{body} + err),

        with :math:`P` the polyline.  :math:`A \oplus P` is contained, for a convex
        ``at(t0)``, in the convex hull of its translates to the polyline's points (exact for
        one piece); otherwise it is the union of those translates and the parallelograms
        swept by each edge along each piece (exact).  The last dilation is, for convex
        shapes, the sum with the octagon of vertex radius :math:`m/\cos(\pi/8)` (it contains
        :math:`\bar B(0, m)`; sum of convex sets = hull of the vertex sums), otherwise
        ``geometry.conservative_buffer`` (contains the exact sum).
        """
        t0, t1 = float(t0), float(t1)
        base = self.at(t0)
        if t1 <= t0 or self.is_static:
            return base
        pts, err = self._motion.path(t0, t1)
        q = pts - pts[0]
        xy = np.asarray(base.exterior.coords)[:-1]
        if self._convex is None:  # rigid motions keep convexity: decide once
            body = self.body()
            self._convex = bool(body.area >= (1.0 - 1e-9) * shapely.convex_hull(body).area)
        margin = abs(self._motion.rotation_rate) * (t1 - t0) * self.body_radius + err
        moved = bool(np.any(np.abs(q) > 0))
        if self._convex and (moved or margin > 0):
            # the hull of the translates (contains the union over a bend too); the margin as
            # the octagon circumscribing B(0, margin): a convex sum, one hull, no buffer
            if margin > 0:
                q = (q[:, None, :] + margin / math.cos(math.pi / 8) * _OCTAGON[None, :, :]) \
                    .reshape(-1, 2)
            pts = np.ascontiguousarray((xy[None, :, :] + q[:, None, :]).reshape(-1, 2))
            ring = np.empty((len(pts) + 1, 2))
            return shapely.Polygon(ring[:hull_into(pts, ring, 0)])
        if not moved:
            out = base
        else:
            parts = [shapely.transform(base, lambda c, s=s: c + s) for s in q]
            nxt = np.roll(xy, -1, axis=0)
            for i in range(len(q) - 1):
                a, b = q[i], q[i + 1]
                if np.all(a == b):
                    continue
                quads = np.stack([xy + a, nxt + a, nxt + b, xy + b, xy + a], axis=1)
                parts.extend(shapely.polygons(quads))
            out = shapely.union_all(shapely.make_valid(np.asarray(parts, dtype=object)))
        if margin > 0:
            out = conservative_buffer(out, margin)
        if not isinstance(out, shapely.Polygon):  # a union that touches itself: its hull is safe
            out = shapely.convex_hull(out)
        return shapely.Polygon(out.exterior)

    # --- distances ---------------------------------------------------------------------
    def distance(self, point: Any, t: float = 0.0) -> float:
        """Signed distance from ``point`` to the true obstacle at time ``t``.

        Positive outside (Euclidean distance to the set), ``-dist(point, boundary)`` inside,
        0 on the boundary.  Exact for circles and polygons, ~1e-9 for ellipses.
        """
        p = check_point(point, f"{self.name}: point", InvalidParameterError)
        return self._body_sd(self._to_body(p, t))

    def segment_distance(self, a: Any, b: Any, t: float = 0.0) -> float:
        """Minimum over the segment ``[a, b]`` of the signed distance at time ``t``.

        Exact for circles and ellipses (the signed distance of a convex set is convex along a
        line) and for polygons the segment does not meet; for a segment crossing a polygon
        the (negative) depth is the minimum over 65 points on the segment inside it.
        """
        a = np.asarray(a, dtype=float)
        b = np.asarray(b, dtype=float)
        return self._body_segment_sd(self._to_body(a, t), self._to_body(b, t))

    # --- to implement ------------------------------------------------------------------
    def _body_polygon(self) -> shapely.Polygon:
        raise NotImplementedError

    def _body_sd(self, q: np.ndarray) -> float:
        raise NotImplementedError

    def _body_segment_sd(self, a: np.ndarray, b: np.ndarray) -> float:
        raise NotImplementedError

    def dilate(self, r: float) -> Obstacle:
        raise NotImplementedError

    def to_dict(self) -> dict[str, Any]:
        raise NotImplementedError

    def _dict_tail(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        m = self._motion.to_dict()
        if m:
            out["motion"] = m
        out["name"] = self._name
        return out


def _check_resolution(resolution: Any, owner: str) -> int:
    if isinstance(resolution, bool) or not isinstance(resolution, (int, np.integer)) \
            or resolution < 8:
        raise InvalidObstacleError(f"{owner}: resolution must be an integer >= 8, "
                                   f"got {resolution!r}")
    return int(resolution)


def _circumscribed_unit(n: int) -> np.ndarray:
    """Vertices of the regular n-gon circumscribing the unit circle (edges tangent to it)."""
    ang = 2.0 * np.pi * np.arange(n) / n
    return np.column_stack([np.cos(ang), np.sin(ang)]) / math.cos(math.pi / n)


class Circle(Obstacle):
    r"""Disc :math:`\{x : \|x - c\| \le R\}`.

    ``at(t)`` is the circumscribed regular ``resolution``-gon (vertex radius
    :math:`R / \cos(\pi/n)`), which contains the disc.
    """

    kind = "circle"

    def __init__(self, center: Any, radius: float, motion: Motion | Mapping | None = None,
                 name: str | None = None, *, resolution: int = DEFAULT_RESOLUTION) -> None:
        owner = name if isinstance(name, str) else "circle"
        self._center = _vec2(center, "center", owner)
        self._radius = _scalar(radius, "radius", owner, positive=True)
        self._resolution = _check_resolution(resolution, owner)
        super().__init__(self._center, motion, name)

    @property
    def center(self) -> np.ndarray:
        return self._center

    @property
    def radius(self) -> float:
        return self._radius

    def _body_polygon(self) -> shapely.Polygon:
        return shapely.Polygon(self._center + self._radius
                               * _circumscribed_unit(self._resolution))

    def _body_sd(self, q: np.ndarray) -> float:
        return float(np.hypot(*(q - self._center))) - self._radius

    def _body_segment_sd(self, a: np.ndarray, b: np.ndarray) -> float:
        return _segment_point_distance(a, b, self._center) - self._radius

    def dilate(self, r: float) -> Circle:
        """Circle of radius ``R + r``: exactly the Minkowski sum with the closed disc B[0, r]."""
        r = _scalar(r, "dilation radius", self.name, nonnegative=True)
        return Circle(self._center, self._radius + r, self._motion, self._name,
                      resolution=self._resolution)

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"circle": {"center": [_num(c) for c in self._center],
                                        "radius": _num(self._radius)}}
        if self._resolution != DEFAULT_RESOLUTION:
            d["circle"]["resolution"] = self._resolution
        d.update(self._dict_tail())
        return d


class Ellipse(Obstacle):
    r"""Ellipse with semi-axes ``axes = (a, b)`` rotated by ``angle`` [rad] about ``center``.

    :math:`\{c + R(\phi)(a u, b v) : u^2 + v^2 \le 1\}`.  ``at(t)`` is the affine image of the
    circumscribed regular ``resolution``-gon of the unit circle; affine maps preserve
    containment, so it contains the ellipse.
    """

    kind = "ellipse"

    def __init__(self, center: Any, axes: Any, angle: float = 0.0,
                 motion: Motion | Mapping | None = None, name: str | None = None, *,
                 resolution: int = DEFAULT_RESOLUTION) -> None:
        owner = name if isinstance(name, str) else "ellipse"
        self._center = _vec2(center, "center", owner)
        self._axes = _vec2(axes, "axes", owner)
        if np.any(self._axes <= 0):
            raise InvalidObstacleError(f"{owner}: axes must be > 0, got {axes!r}")
        self._angle = _scalar(angle, "angle", owner)
        self._resolution = _check_resolution(resolution, owner)
        super().__init__(self._center, motion, name)

    @property
    def center(self) -> np.ndarray:
        return self._center

    @property
    def axes(self) -> np.ndarray:
        return self._axes

    @property
    def angle(self) -> float:
        return self._angle

    def _body_polygon(self) -> shapely.Polygon:
        unit = _circumscribed_unit(self._resolution) * self._axes
        return shapely.Polygon(unit @ _rot(self._angle).T + self._center)

    def _body_sd(self, q: np.ndarray) -> float:
        return float(_ellipse_sd_points(q.reshape(1, 2), self._center[0], self._center[1],
                                        self._axes[0], self._axes[1], self._angle)[0])

    def _body_segment_sd(self, a: np.ndarray, b: np.ndarray) -> float:
        return float(_ellipse_sd_segment(a[0], a[1], b[0], b[1], self._center[0],
                                         self._center[1], self._axes[0], self._axes[1],
                                         self._angle))

    def signed_distances(self, points: Any, t: float = 0.0) -> np.ndarray:
        """Vectorised :meth:`distance` for an (n, 2) array of points."""
        q = self._to_body(np.asarray(points, dtype=float).reshape(-1, 2), t)
        return _ellipse_sd_points(np.ascontiguousarray(q), self._center[0], self._center[1],
                                  self._axes[0], self._axes[1], self._angle)

    def dilate(self, r: float) -> Polygon:
        """Polygon obstacle: conservative buffer (by r) of the circumscribed polygon.

        The offset curve of an ellipse is not an ellipse; enlarging the semi-axes by ``r``
        under-pads eccentric ellipses, so we buffer the (containing) polygon instead.
        """
        r = _scalar(r, "dilation radius", self.name, nonnegative=True)
        poly = conservative_buffer(self.body(), r) if r > 0 else self.body()
        return Polygon(poly, self._motion, self._name, reference=self._reference)

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"ellipse": {"center": [_num(c) for c in self._center],
                                         "axes": [_num(c) for c in self._axes],
                                         "angle": _num(self._angle)}}
        if self._resolution != DEFAULT_RESOLUTION:
            d["ellipse"]["resolution"] = self._resolution
        d.update(self._dict_tail())
        return d


class Polygon(Obstacle):
    """Simple polygon (convex or not, no holes) from vertices or a shapely Polygon.

    Vertices are world coordinates at ``t = 0``; they are stored counter-clockwise without the
    closing vertex.  ``reference`` (rotation centre, tracked by the motion) defaults to the
    area centroid.
    """

    kind = "polygon"

    def __init__(self, vertices: Any, motion: Motion | Mapping | None = None,
                 name: str | None = None, *, reference: Any = None) -> None:
        owner = name if isinstance(name, str) else "polygon"
        poly = self._validate(vertices, owner)
        self._poly = poly
        self._vertices = np.asarray(poly.exterior.coords)[:-1].copy()
        self._vertices.setflags(write=False)
        ref = (np.array(poly.centroid.coords[0]) if reference is None
               else _vec2(reference, "reference", owner))
        super().__init__(ref, motion, name)

    @staticmethod
    def _validate(vertices: Any, owner: str) -> shapely.Polygon:
        if isinstance(vertices, shapely.geometry.base.BaseGeometry):
            if not isinstance(vertices, shapely.Polygon):
                raise InvalidObstacleError(
                    f"{owner}: expected a shapely Polygon, got a {vertices.geom_type}")
            if len(vertices.interiors):
                raise InvalidObstacleError(f"{owner}: polygons with holes are not supported")
            xy = np.asarray(vertices.exterior.coords)[:-1, :2]
        else:
            try:
                xy = np.asarray(vertices, dtype=float)
            except (TypeError, ValueError):
                raise InvalidObstacleError(
                    f"{owner}: vertices must be a list of (x, y) pairs") from None
            if xy.ndim != 2 or xy.shape[1] != 2:
                raise InvalidObstacleError(
                    f"{owner}: vertices must be a list of (x, y) pairs, got shape {xy.shape}")
        if not np.all(np.isfinite(xy)):
            raise InvalidObstacleError(f"{owner}: vertices must be finite")
        if len(xy) and np.all(xy[0] == xy[-1]) and len(xy) > 1:
            xy = xy[:-1]  # explicitly closed ring
        keep = np.any(xy != np.roll(xy, 1, axis=0), axis=1) if len(xy) > 1 else np.ones(len(xy),
                                                                                      bool)
        xy = xy[keep]
        if len(xy) < 3:
            raise InvalidObstacleError(
                f"{owner}: a polygon needs at least 3 distinct vertices, got {len(xy)}")
        poly = shapely.Polygon(xy)
        scale = max(float(np.ptp(xy, axis=0).max()), 1.0)
        if not shapely.is_valid(poly):
            if shapely.make_valid(poly).area <= 1e-12 * scale**2:
                raise InvalidObstacleError(f"{owner}: polygon has zero area")
            reason = shapely.is_valid_reason(poly)
            raise InvalidObstacleError(
                f"{owner}: polygon is not simple (self-intersecting): {reason}")
        if poly.area <= 1e-12 * scale**2:
            raise InvalidObstacleError(f"{owner}: polygon has zero area")
        return shapely.geometry.polygon.orient(poly, 1.0)

    @property
    def vertices(self) -> np.ndarray:
        """(n, 2) counter-clockwise vertices at ``t = 0``."""
        return self._vertices

    def _body_polygon(self) -> shapely.Polygon:
        return self._poly

    def _body_sd(self, q: np.ndarray) -> float:
        pt = shapely.Point(q)
        body = self.body()
        if shapely.contains_xy(body, q[0], q[1]):
            return -float(shapely.distance(body.exterior, pt))
        return float(shapely.distance(body, pt))

    def _body_segment_sd(self, a: np.ndarray, b: np.ndarray) -> float:
        body = self.body()
        if np.all(a == b):
            return self._body_sd(a)
        seg = shapely.LineString([a, b])
        d = float(shapely.distance(body, seg))
        if d > 0:
            return d
        lam = np.linspace(0.0, 1.0, 65)[:, None]
        pts = a + lam * (b - a)
        inside = shapely.contains_xy(body, pts[:, 0], pts[:, 1])
        if not np.any(inside):
            return 0.0
        depth = shapely.distance(body.exterior, shapely.points(pts[inside]))
        return -float(np.max(depth))

    def dilate(self, r: float) -> Polygon:
        """Polygon containing the exact Minkowski sum (``geometry.conservative_buffer``)."""
        r = _scalar(r, "dilation radius", self.name, nonnegative=True)
        if r == 0:
            return self
        return Polygon(conservative_buffer(self._poly, r), self._motion, self._name,
                       reference=self._reference)

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"polygon": [[_num(c) for c in v] for v in self._vertices]}
        centroid = np.array(self._poly.centroid.coords[0])
        if not np.allclose(centroid, self._reference, rtol=0, atol=1e-12):
            d["reference"] = [_num(c) for c in self._reference]
        d.update(self._dict_tail())
        return d


# ----------------------------------------------------------------------------------------
# dictionary form
# ----------------------------------------------------------------------------------------
def obstacle_from_dict(d: Mapping[str, Any], default_name: str | None = None) -> Obstacle:
    """Obstacle from its dictionary (YAML) form; inverse of ``Obstacle.to_dict``.

    ``{circle: {center, radius}}``, ``{ellipse: {center, axes, angle}}`` or
    ``{polygon: [[x, y], ...]}``, each with optional ``motion`` (see :func:`motion_from_dict`),
    ``name`` and, for polygons, ``reference``.
    """
    if not isinstance(d, Mapping):
        raise InvalidObstacleError(f"obstacle must be a mapping, got {d!r}")
    kinds = [k for k in ("circle", "ellipse", "polygon") if k in d]
    owner = d.get("name") if isinstance(d.get("name"), str) else (default_name or "obstacle")
    if len(kinds) != 1:
        raise InvalidObstacleError(
            f"{owner}: give exactly one of circle, ellipse, polygon (got keys {sorted(d)})")
    kind = kinds[0]
    allowed = {kind, "motion", "name"} | ({"reference"} if kind == "polygon" else set())
    unknown = set(d) - allowed
    if unknown:
        raise InvalidObstacleError(f"{owner}: unknown key(s) {sorted(unknown)} in {kind} "
                                   f"obstacle; allowed: {', '.join(sorted(allowed))}")
    name = d.get("name", default_name)
    motion = motion_from_dict(d.get("motion"), owner=owner)
    spec = d[kind]
    if kind == "polygon":
        return Polygon(spec, motion, name, reference=d.get("reference"))
    if not isinstance(spec, Mapping):
        raise InvalidObstacleError(f"{owner}: {kind} must be a mapping, got {spec!r}")
    keys = {"circle": ({"center", "radius"}, {"resolution"}),
            "ellipse": ({"center", "axes"}, {"angle", "resolution"})}[kind]
    missing = keys[0] - set(spec)
    extra = set(spec) - keys[0] - keys[1]
    if missing or extra:
        raise InvalidObstacleError(
            f"{owner}: {kind} " + (f"is missing {sorted(missing)}" if missing else "")
            + ("; " if missing and extra else "")
            + (f"has unknown key(s) {sorted(extra)}" if extra else ""))
    res = spec.get("resolution", DEFAULT_RESOLUTION)
    if kind == "circle":
        return Circle(spec["center"], spec["radius"], motion, name, resolution=res)
    return Ellipse(spec["center"], spec["axes"], spec.get("angle", 0.0), motion, name,
                   resolution=res)



r"""Obstacles (circles, ellipses, polygons) and their conservative dilation; motion models in
:mod:`tunnelqp.motion` (re-exported here).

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

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import shapely

from tunnelqp.compilecache import kernel
from tunnelqp.errors import InvalidObstacleError, InvalidParameterError
from tunnelqp.geometry import conservative_buffer
from tunnelqp.geometry.cover import convex_cover, ring_unions
from tunnelqp.geometry.hull import outer_simplify_rings
from tunnelqp.geometry.rings import ring_offsets
from tunnelqp.motion import (
    ConstantVelocity,
    Interval,
    Motion,
    Sinusoidal,
    Static,
    Waypoints,
    as_scalar,
    as_vec2,
    motion_from_dict,
    plain_number,
    register_motion,
    rotation_matrix,
)
from tunnelqp.sweep import COVER_TOLERANCE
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


# exact distance kernels (numba)
# ----------------------------------------------------------------------------------------
#: Below this fraction of its semi-axis a coordinate is taken as 0 by the ellipse kernel (the
#: distance is 1-Lipschitz: the error is at most that coordinate, <= 1e-14 of the axis).
_AXIS_SNAP = 1e-14


@kernel(internal=True)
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


@kernel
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


@kernel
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
        self._cover: list[np.ndarray] | None = None
        self._cover_stack = np.zeros((0, 2))  # the cover's rings stacked, for the kernels
        #: ``Motion.linear_velocity`` when both its components are non-zero, else None
        #: (:meth:`point_velocity`'s shortcut; the motion is fixed, so found once)
        lin = self._motion.linear_velocity
        self._straight = lin if lin is not None and lin[0] != 0.0 and lin[1] != 0.0 else None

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
        return (np.asarray(p, dtype=float) - c) @ rotation_matrix(theta) + self._reference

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
        R = rotation_matrix(theta)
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
        :math:`\dot d + \omega \times (q - c(t))`.  Without rotation and with both
        components of :math:`\dot d` non-zero that sum is exactly :math:`\dot d`, with no
        pose; for a straight motion it is then ``Motion.linear_velocity``, with neither
        velocity nor rate evaluated (the one owner of that shortcut, which
        :func:`tunnelqp.sweep.approaching_sweeps` relies on; a zero component could become
        -0 in the sum, which then decides)."""
        if self._straight is not None:  # (the linear velocity, found once: __init__)
            return self._straight + 0.0
        v = self._motion.velocity(t)
        w = self._motion.angular_rate(t)
        if w == 0.0 and v[0] != 0.0 and v[1] != 0.0:
            return v + 0.0  # the sum below: v plus zeros (no pose needed), as a new array
        c, _ = self.pose(t)
        r = np.asarray(q, dtype=float) - c
        return v + w * np.array([-r[1], r[0]])

    @staticmethod
    def point_velocities(bodies: Sequence[Any], q: np.ndarray, t: Sequence[float]
                         ) -> np.ndarray:
        """:meth:`point_velocity` of many ``(bodies[i], q[i], t[i])`` at once, shape
        ``(k, 2)``: the rows of bodies on the straight shortcut (an :class:`Obstacle` whose
        ``point_velocity`` is this class's, with both components of its linear velocity
        non-zero) are its ``v + 0.0`` in one array sum (elementwise, the same floats), the
        others each body's own ``point_velocity`` (any object that has one)."""
        out = np.empty((len(bodies), 2))
        own = Obstacle.point_velocity
        fast, lin = [], []
        for i, b in enumerate(bodies):
            if getattr(type(b), "point_velocity", None) is own and b._straight is not None:
                fast.append(i)
                lin.append(b._straight)
            else:
                out[i] = b.point_velocity(q[i], t[i])
        if fast:
            out[fast] = np.array(lin, dtype=float) + 0.0
        return out

    @property
    def body_radius(self) -> float:
        """Largest distance from the reference point to a point of ``body()`` [m]."""
        if self._body_radius is None:
            xy = np.asarray(self.body().exterior.coords)
            self._body_radius = float(np.hypot(*(xy - self._reference).T).max())
        return self._body_radius

    @property
    def cover(self) -> list[np.ndarray]:
        """Convex pieces covering ``body()``, for its sweeps: ``geometry.convex_cover``'s
        pieces with their vertices thinned outwards (``geometry.hull.outer_simplify_rings``:
        each a superset of its piece within ``sweep.COVER_TOLERANCE``, so a disc's 64-gon
        becomes about a 32-gon).  Computed once: rigid motions keep them a cover of the body
        at every pose."""
        if self._cover is None:
            exact = convex_cover(self.body())
            off = ring_offsets([len(r) for r in exact])
            xy, off = outer_simplify_rings(np.ascontiguousarray(np.vstack(exact)), off,
                                           COVER_TOLERANCE)
            self._cover = [xy[off[i]:off[i + 1]] for i in range(len(exact))]
            self._cover_stack = np.ascontiguousarray(xy)
        return self._cover

    def placed_cover(self, t: float) -> list[np.ndarray]:
        """The rings of :attr:`cover` at the pose of time ``t``."""
        c, theta = self.pose(t)
        R = rotation_matrix(theta)
        return [(ring - self._reference) @ R.T + c for ring in self.cover]

    @property
    def cover_stack(self) -> np.ndarray:
        """The rings of :attr:`cover`, stacked (one array for batch kernels)."""
        return self._cover_stack if self._cover is not None else np.vstack(self.cover)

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

        with :math:`P` the polyline.  The body at :math:`t_0` is covered by a few convex
        pieces :math:`C_i` (:attr:`cover`: ``geometry.convex_cover`` of ``body()``, each
        piece thinned outwards to fewer vertices within ``sweep.COVER_TOLERANCE``; computed
        once: rigid motions keep it a cover), and
        :math:`C_i \oplus P \oplus \bar B(0, m) \subset C_i \oplus K`,
        :math:`K = \mathrm{hull}(P) \oplus D_m`, :math:`D_m` the regular 16-gon of vertex
        radius :math:`m/\cos(\pi/16)` (it contains :math:`\bar B(0, m)`); the sum of two
        convex polygons is ``geometry.hull.convex_sum`` (exact for one straight piece
        without margin, up to the thinning).  The sweep is the union of the
        :math:`C_i \oplus K` (one polygon
        for a convex body), holes filled.
        """
        pieces = self.swept_pieces(t0, t1)
        return self.at(t0) if pieces is None else ring_unions([pieces])[0]

    def swept_pieces(self, t0: float, t1: float) -> list[np.ndarray] | None:
        """The convex pieces :math:`C_i \\oplus K` of :meth:`swept` as closed CCW rings (their
        union, holes filled, is the sweep; ``geometry.ring_unions`` builds many at once), or
        None when the sweep is ``at(t0)`` (no motion over the interval).  Many obstacles at
        once: :func:`tunnelqp.sweep.swept_pieces_many`."""
        from tunnelqp.sweep import swept_pieces_many

        return swept_pieces_many([(self, t0, t1)])[0]

    def timebase(self) -> tuple[Obstacle, float]:
        """``(obstacle, offset)``: this obstacle, whose pose at ``t`` is its own (the
        simulator's clocked view returns its obstacle and clock offset), so that
        :mod:`tunnelqp.sweep` can take many at once."""
        return self, 0.0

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
        self._center = as_vec2(center, "center", owner)
        self._radius = as_scalar(radius, "radius", owner, positive=True)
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
        r = as_scalar(r, "dilation radius", self.name, nonnegative=True)
        return Circle(self._center, self._radius + r, self._motion, self._name,
                      resolution=self._resolution)

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"circle": {"center": [plain_number(c) for c in self._center],
                                        "radius": plain_number(self._radius)}}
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
        self._center = as_vec2(center, "center", owner)
        self._axes = as_vec2(axes, "axes", owner)
        if np.any(self._axes <= 0):
            raise InvalidObstacleError(f"{owner}: axes must be > 0, got {axes!r}")
        self._angle = as_scalar(angle, "angle", owner)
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
        return shapely.Polygon(unit @ rotation_matrix(self._angle).T + self._center)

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
        r = as_scalar(r, "dilation radius", self.name, nonnegative=True)
        poly = conservative_buffer(self.body(), r) if r > 0 else self.body()
        return Polygon(poly, self._motion, self._name, reference=self._reference)

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"ellipse": {"center": [plain_number(c) for c in self._center],
                                         "axes": [plain_number(c) for c in self._axes],
                                         "angle": plain_number(self._angle)}}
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
               else as_vec2(reference, "reference", owner))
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
        r = as_scalar(r, "dilation radius", self.name, nonnegative=True)
        if r == 0:
            return self
        return Polygon(conservative_buffer(self._poly, r), self._motion, self._name,
                       reference=self._reference)

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"polygon": [[plain_number(c) for c in v] for v in self._vertices]}
        centroid = np.array(self._poly.centroid.coords[0])
        if not np.allclose(centroid, self._reference, rtol=0, atol=1e-12):
            d["reference"] = [plain_number(c) for c in self._reference]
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



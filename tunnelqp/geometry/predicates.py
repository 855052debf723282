r"""Scalar geometric predicates shared by every ring kernel (numba, one copy each).

* :func:`pseudo_angle`: the diamond angle, a strictly increasing function of
  :math:`\operatorname{atan2}(d_y, d_x)` on :math:`(-\pi, \pi]` with values in :math:`(-2, 2]`,
  for ordering and unwrapping without a transcendental call;
* :func:`turn_sign`: the orientation of a triple with Shewchuk's static error bound: +1 left,
  -1 right or exactly collinear (both certain), 0 when too close to call;
  :func:`certain_orientation` separates right from collinear (two such tests);
  :func:`orient`: the plain float determinant, for the tests below whose rounding is fixed;
* :func:`segments_cross` (proper crossing), :func:`segments_touch` (closed segments share a
  point), :func:`on_segment`; :func:`strict_side`, :func:`segments_verdict` (certainly
  disjoint, certainly crossing, or not certain) and :func:`segments_apart`, the certain
  answers of :mod:`tunnelqp.geometry.certain`;
* :func:`inside_ring` (crossing-number test), :func:`on_ring` (exactly on an edge),
  :func:`point_segment_d2`, :func:`segment_segment_d2` (0 when the segments cross),
  :func:`point_segment_distance` (GEOS's point-segment formula) and :func:`segment_distances`
  over many points, :func:`ray_hit`, :func:`same_point`;
* :func:`radial_ring_ok`: the one strict-starshapedness predicate, shared by the star world
  (acceptance of a star obstacle) and the guiding field (validity of its angular search).
"""

from __future__ import annotations

import math

import numpy as np

from tunnelqp.compilecache import kernel


@kernel
def point_segment_d2(px, py, ax, ay, bx, by):
    """Squared distance from (px, py) to the segment [a, b]."""
    dx = bx - ax
    dy = by - ay
    ex = px - ax
    ey = py - ay
    len2 = dx * dx + dy * dy
    t = 0.0 if len2 == 0.0 else min(max((ex * dx + ey * dy) / len2, 0.0), 1.0)
    fx = ex - t * dx
    fy = ey - t * dy
    return fx * fx + fy * fy


#: :math:`2\pi`, for angle arithmetic in every kernel.
TWO_PI = 2.0 * math.pi


#: Relative error bound of the float orientation determinant (Shewchuk's ccwerrboundA).
_CCW_ERRBOUND = (3.0 + 16.0 * 2.0**-53) * 2.0**-53


@kernel
def turn_sign(ax, ay, bx, by, cx, cy):
    """Turn a -> b -> c decided for certain: +1 left, -1 right or exactly collinear, 0 too
    close to call.

    Certain when the float determinant exceeds its error bound (Shewchuk), or when both of its
    products have an exactly zero factor (a difference of equal floats: the exact determinant
    is 0, e.g. points on an axis-parallel line)."""
    ux = bx - ax
    vy = cy - ay
    uy = by - ay
    vx = cx - ax
    dl = ux * vy
    dr = uy * vx
    det = dl - dr
    if abs(det) > _CCW_ERRBOUND * (abs(dl) + abs(dr)):
        return 1 if det > 0.0 else -1
    if (ux == 0.0 or vy == 0.0) and (uy == 0.0 or vx == 0.0):
        return -1
    return 0


@kernel(internal=True)
def certain_orientation(ax, ay, bx, by, px, py):
    """Exact orientation of p relative to a -> b: 1 left, -1 right, 0 collinear, 2 too close
    to call (the certified sign both ways: ``turn_sign`` says -1 for right or collinear)."""
    s1 = turn_sign(ax, ay, bx, by, px, py)
    if s1 == 1:
        return 1
    if s1 == 0:
        return 2
    s2 = turn_sign(bx, by, ax, ay, px, py)
    if s2 == 1:
        return -1
    if s2 == 0:
        return 2
    return 0


@kernel(internal=True, inline="always")
def cyclic(i, n):
    r"""``i % n`` (Python's, in [0, n)) for ``n > 0``: a ring's cyclic vertex index, without an
    integer division (tens of cycles, in the kernels' innermost loops) when
    :math:`-n \le i < 2n`, as for every neighbour of a vertex."""
    if i >= n:
        return i - n if i < 2 * n else i % n
    if i < 0:
        return i + n if i >= -n else i % n
    return i


@kernel(internal=True)
def ray_hit(cx, cy, ux, uy, ax, ay, bx, by):
    """Point where the ray ``c + t u`` meets the line through ``a`` and ``b`` (t >= 0 assumed)."""
    ex = bx - ax
    ey = by - ay
    den = ux * ey - uy * ex
    if den == 0.0:  # ray along the segment: its far end
        if (ax - cx) * ux + (ay - cy) * uy > (bx - cx) * ux + (by - cy) * uy:
            return ax, ay
        return bx, by
    t = ((ax - cx) * ey - (ay - cy) * ex) / den
    return cx + t * ux, cy + t * uy


@kernel(internal=True)
def pseudo_angle(dx, dy):
    r"""A strictly increasing function of ``atan2(dy, dx)`` on :math:`(-\pi, \pi]`, with
    values in (-2, 2] (the diamond angle: no transcendental call); for ordering only."""
    s = abs(dx) + abs(dy)
    if s == 0.0:
        return 0.0
    q = dx / s
    return 1.0 - q if dy >= 0.0 else q - 1.0


@kernel(internal=True)
def same_point(ax, ay, bx, by):
    """Points equal up to a relative 1e-12 (the envelope's duplicate-vertex test)."""
    return abs(bx - ax) + abs(by - ay) <= 1e-12 * (1.0 + abs(bx) + abs(by))


@kernel
def orient(ax, ay, bx, by, cx, cy):
    """The plain float orientation determinant (b - a) x (c - a): > 0 left turn, < 0 right.

    For the robust decision use :func:`turn_sign`; this one is for tests whose float rounding
    is part of their contract (segment crossing, on-segment, the ring scans)."""
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@kernel
def on_segment(ax, ay, bx, by, cx, cy):
    """True when c lies in the bounding box of [a, b] (on the segment when collinear)."""
    return min(ax, bx) <= cx <= max(ax, bx) and min(ay, by) <= cy <= max(ay, by)


@kernel
def segments_cross(ax, ay, bx, by, cx, cy, dx, dy):
    """True when the segments [a, b] and [c, d] cross properly (each strictly separates the
    other's end points, by :func:`orient`)."""
    o1 = orient(ax, ay, bx, by, cx, cy)
    o2 = orient(ax, ay, bx, by, dx, dy)
    o3 = orient(cx, cy, dx, dy, ax, ay)
    o4 = orient(cx, cy, dx, dy, bx, by)
    return ((o1 > 0.0 and o2 < 0.0) or (o1 < 0.0 and o2 > 0.0)) and (
        (o3 > 0.0 and o4 < 0.0) or (o3 < 0.0 and o4 > 0.0))


@kernel
def segments_touch(ax, ay, bx, by, cx, cy, dx, dy):
    """True when the closed segments [a, b] and [c, d] share a point (a proper crossing, or an
    end point exactly collinear with and within the other segment)."""
    if segments_cross(ax, ay, bx, by, cx, cy, dx, dy):
        return True
    if orient(ax, ay, bx, by, cx, cy) == 0.0 and on_segment(ax, ay, bx, by, cx, cy):
        return True
    if orient(ax, ay, bx, by, dx, dy) == 0.0 and on_segment(ax, ay, bx, by, dx, dy):
        return True
    if orient(cx, cy, dx, dy, ax, ay) == 0.0 and on_segment(cx, cy, dx, dy, ax, ay):
        return True
    return orient(cx, cy, dx, dy, bx, by) == 0.0 and on_segment(cx, cy, dx, dy, bx, by)


@kernel
def segment_segment_d2(ax, ay, bx, by, cx, cy, dx, dy):
    """Squared distance between the segments [a, b] and [c, d] (0 when they cross)."""
    if segments_cross(ax, ay, bx, by, cx, cy, dx, dy):
        return 0.0
    return min(point_segment_d2(ax, ay, cx, cy, dx, dy), point_segment_d2(bx, by, cx, cy, dx, dy),
               point_segment_d2(cx, cy, ax, ay, bx, by), point_segment_d2(dx, dy, ax, ay, bx, by))


@kernel
def inside_ring(x, y, xy, s, e):
    """Crossing-number test of (x, y) against the closed ring ``xy[s:e]``."""
    inside = False
    for q in range(s, e - 1):
        ay = xy[q, 1]
        by = xy[q + 1, 1]
        if (ay > y) != (by > y):
            ax = xy[q, 0]
            if x < ax + (y - ay) * (xy[q + 1, 0] - ax) / (by - ay):
                inside = not inside
    return inside


@kernel
def on_ring(x, y, xy, s, e):
    """True when (x, y) lies exactly on an edge of the closed ring ``xy[s:e]``
    (:func:`orient` = 0 and within the edge's bounding box)."""
    for q in range(s, e - 1):
        ax = xy[q, 0]
        ay = xy[q, 1]
        bx = xy[q + 1, 0]
        by = xy[q + 1, 1]
        if orient(ax, ay, bx, by, x, y) == 0.0 and on_segment(ax, ay, bx, by, x, y):
            return True
    return False


@kernel(internal=True)
def point_distance(ax, ay, bx, by):
    """GEOS's ``Coordinate::distance``: the root of the sum of squares (not ``hypot``, whose
    last bit can differ)."""
    dx = ax - bx
    dy = ay - by
    return math.sqrt(dx * dx + dy * dy)


@kernel
def point_segment_distance(px, py, ax, ay, bx, by):
    r"""GEOS's distance from p to the segment [a, b] (``Distance::pointToSegment``), its float
    expressions: with :math:`r = (p - a)\cdot(b - a) / \|b - a\|^2`, the distance to
    :math:`a` for :math:`r \le 0` (or :math:`a = b`), to :math:`b` for :math:`r \ge 1`, else
    :math:`|s|\,\|b - a\|`, :math:`s = ((a_y - p_y)(b_x - a_x) - (a_x - p_x)(b_y - a_y)) /
    \|b - a\|^2`."""
    if ax == bx and ay == by:
        return point_distance(px, py, ax, ay)
    dx = bx - ax
    dy = by - ay
    len2 = dx * dx + dy * dy
    r = ((px - ax) * dx + (py - ay) * dy) / len2
    if r <= 0.0:
        return point_distance(px, py, ax, ay)
    if r >= 1.0:
        return point_distance(px, py, bx, by)
    sv = ((ay - py) * dx - (ax - px) * dy) / len2
    return abs(sv) * math.sqrt(len2)


@kernel
def segment_distances(P, ax, ay, bx, by):
    """Distances of the points ``P`` (n, 2) to the segment [a, b] by GEOS's point-to-segment
    formula (:func:`point_segment_distance`), without building geometries."""
    n = P.shape[0]
    out = np.empty(n)
    for i in range(n):
        out[i] = point_segment_distance(P[i, 0], P[i, 1], ax, ay, bx, by)
    return out


#: Tolerance on the total turn of a radial-graph ring about its reference point (one turn).
TURN_TOL = 1e-9


@kernel
def radial_ring_ok(coords, s, m, step, cx, cy, atol):
    r"""The one strict-starshapedness predicate (shared by the star world and the field).

    The ring's ``m`` distinct vertices are ``coords[s + (q * step) % m]``, q = 0..m-1 (``step``
    = +1 or -1 chooses the counter-clockwise traversal).  Seen from :math:`x_r = (c_x, c_y)`,
    every angular step to the next vertex (cyclically), taken in :math:`[0, 2\pi)`, must lie in
    ``(atol, pi)`` (strictly below :math:`\pi`) and the steps must sum to one full turn within
    :data:`TURN_TOL`, and no vertex may coincide with :math:`x_r`.  Then every ray from
    :math:`x_r` crosses the boundary exactly once and :math:`x_r` is interior: the polygon is
    strictly starshaped w.r.t. :math:`x_r`, and the field's angular binary search is valid.
    """
    if m < 3:
        return False
    x0 = coords[s, 0]
    y0 = coords[s, 1]
    if x0 == cx and y0 == cy:
        return False
    prev = math.atan2(y0 - cy, x0 - cx)
    total = 0.0
    for q in range(1, m + 1):
        i = s + cyclic(q * step, m)
        x = coords[i, 0]
        y = coords[i, 1]
        if x == cx and y == cy:
            return False
        th = math.atan2(y - cy, x - cx)
        dth = th - prev  # in [-2 pi, 2 pi]: (th - prev) % TWO_PI without fmod, the same float
        if dth < 0.0:
            dth += TWO_PI
        elif dth >= TWO_PI:
            dth -= TWO_PI
        if not (dth > atol and dth < math.pi):
            return False
        total += dth
        prev = th
    return abs(total - TWO_PI) <= TURN_TOL


@kernel(internal=True)
def strict_side(ax, ay, bx, by, cx, cy):
    """+1 when c lies certainly left of the line a -> b, -1 certainly right, 0 otherwise (on
    the line, or too close to call): the float determinant beyond its error bound, as in
    :func:`turn_sign`."""
    dl = (bx - ax) * (cy - ay)
    dr = (by - ay) * (cx - ax)
    det = dl - dr
    if abs(det) > _CCW_ERRBOUND * (abs(dl) + abs(dr)):
        return 1 if det > 0.0 else -1
    return 0


@kernel(internal=True)
def segments_verdict(ax, ay, bx, by, cx, cy, dx, dy):
    """Whether the closed segments [a, b] and [c, d] meet: 0 certainly not (their bounding
    boxes are disjoint, or one segment's end points lie certainly on the same side of the
    other's line, :func:`strict_side`), 1 certainly (they cross at a point inside both: the
    four orientations certain and each segment's ends on opposite sides of the other's
    line), -1 not certain (they touch, or it is too close to call).  A degenerate segment
    (a point) is allowed.  Each orientation is computed once for both answers."""
    if (max(ax, bx) < min(cx, dx) or max(cx, dx) < min(ax, bx) or max(ay, by) < min(cy, dy)
            or max(cy, dy) < min(ay, by)):
        return 0
    s1 = strict_side(ax, ay, bx, by, cx, cy)
    s2 = strict_side(ax, ay, bx, by, dx, dy)
    if s1 != 0 and s1 == s2:
        return 0
    s3 = strict_side(cx, cy, dx, dy, ax, ay)
    s4 = strict_side(cx, cy, dx, dy, bx, by)
    if s3 != 0 and s3 == s4:
        return 0
    return 1 if s1 * s2 < 0 and s3 * s4 < 0 else -1


@kernel(internal=True)
def segments_apart(ax, ay, bx, by, cx, cy, dx, dy):
    """True when the closed segments [a, b] and [c, d] certainly share no point
    (:func:`segments_verdict` 0).  False: they meet, or it is too close to call."""
    return segments_verdict(ax, ay, bx, by, cx, cy, dx, dy) == 0

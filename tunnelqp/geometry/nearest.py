r"""GEOS's distance and nearest point from a point to polygons, and their centroids, from flat
rings (numba).

For a polygon without holes bounded by the closed ring :math:`R` and a point :math:`p`,
GEOS (``DistanceOp``) reports distance 0 and nearest point :math:`p` itself when :math:`p`
is not in the polygon's exterior (inside or on the boundary: the crossing-number test with
the exact orientation), else the minimum over the ring's segments :math:`[a, b]` of the
point-segment distance

.. math::
    r = \frac{(p - a)\cdot(b - a)}{\|b - a\|^2},\quad
    d = \begin{cases} \|p - a\| & r \le 0 \\ \|p - b\| & r \ge 1 \\
    |s|\,\|b - a\|,\ s = \frac{(a_y - p_y)(b_x - a_x) - (a_x - p_x)(b_y - a_y)}{\|b - a\|^2}
    & \text{else} \end{cases}

(the first segment attaining it), with the nearest point that segment's closest point
(:math:`a + r (b - a)` for :math:`0 < r < 1`, else the nearer end, :math:`b` on a tie).
:func:`ring_nearest` evaluates exactly these float expressions
(``predicates.point_segment_distance``), so its distances and points
are GEOS's bit for bit; a crossing test whose orientation is too close to call for the
certified sign (``predicates.turn_sign``), or a ring of fewer than three distinct vertices,
leaves the ring to GEOS (``ok = False``).

Centroid (GEOS's ``algorithm::Centroid`` of a polygon without holes): with :math:`b` the
ring's first vertex and :math:`\sigma = +1` for a clockwise ring, :math:`-1` for a
counter-clockwise one, every edge :math:`[a_i, a_{i+1}]` adds the triangle
:math:`(b, a_i, a_{i+1})`,

.. math::
    A_2 = (a_{i,x} - b_x)(a_{i+1,y} - b_y) - (a_{i+1,x} - b_x)(a_{i,y} - b_y),\quad
    G \mathrel{+}= (\sigma A_2)(b + a_i + a_{i+1}),\quad S \mathrel{+}= \sigma A_2,

in this order, and the centroid is :math:`(G / 3) / S`.  :func:`ring_centroids` evaluates
exactly these float expressions, so its centroids are ``shapely.centroid``'s bit for bit.
GEOS takes :math:`\sigma` from the ring's exact orientation; the kernel from the sign of its
shoelace sum where that exceeds the sum's rounding bound (the sign of the true area, which is
the orientation of a simple ring); a ring too flat to call, or of area sum zero (GEOS then
takes the boundary's centroid), is left to GEOS (``ok = False``).

Used where the aware step measured each pose against the robot's position and took its
centroid by a GEOS call per polygon array (:mod:`tunnelqp.sweepflat`), and for the
workspace's distances of the obstacles from the robot (:func:`point_distances`).
"""
from __future__ import annotations

import math

import numpy as np
import shapely

from tunnelqp.compilecache import kernel
from tunnelqp.geometry.predicates import (
    certain_orientation,
    point_distance,
    point_segment_distance,
)


@kernel(internal=True)
def _locate(xy, s, e, px, py):
    """1 when p is inside or on the closed ring ``xy[s:e]``, 0 outside, -1 not certain."""
    crossings = 0
    for i in range(s + 1, e):
        x1, y1 = xy[i, 0], xy[i, 1]
        x2, y2 = xy[i - 1, 0], xy[i - 1, 1]
        if x1 < px and x2 < px:
            continue
        if px == x2 and py == y2:
            return 1
        if y1 == py and y2 == py:
            if min(x1, x2) <= px <= max(x1, x2):
                return 1
            continue
        if (y1 > py and y2 <= py) or (y2 > py and y1 <= py):
            o = certain_orientation(x1, y1, x2, y2, px, py)
            if o == 2:
                return -1
            if o == 0:
                return 1
            if y2 < y1:
                o = -o
            if o == 1:
                crossings += 1
    return crossings % 2


@kernel
def ring_nearest(xy, offsets, px, py):
    """Per closed ring ``xy[offsets[i]:offsets[i + 1]]`` (a polygon without holes): GEOS's
    distance from (px, py) to the polygon and its nearest point on it (module docstring).
    Returns ``(d, q, ok)``; where ``ok[i]`` is False the ring is left to GEOS."""
    n = offsets.shape[0] - 1
    d = np.empty(n)
    q = np.empty((n, 2))
    ok = np.ones(n, dtype=np.bool_)
    for i in range(n):
        s, e = offsets[i], offsets[i + 1]
        loc = _locate(xy, s, e, px, py) if e - s >= 4 else -1
        if loc < 0:
            ok[i] = False
            continue
        if loc == 1:
            d[i] = 0.0
            q[i, 0] = px
            q[i, 1] = py
            continue
        best = math.inf
        qx = qy = math.nan
        for k in range(s, e - 1):
            ax, ay, bx, by = xy[k, 0], xy[k, 1], xy[k + 1, 0], xy[k + 1, 1]
            dist = point_segment_distance(px, py, ax, ay, bx, by)
            if dist < best:
                best = dist
                # LineSegment::closestPoint
                if px == ax and py == ay:
                    f = 0.0
                elif px == bx and py == by:
                    f = 1.0
                else:
                    ddx, ddy = bx - ax, by - ay
                    len2 = ddx * ddx + ddy * ddy  # (a repeated vertex: GEOS's NaN factor)
                    f = ((px - ax) * ddx + (py - ay) * ddy) / len2 if len2 > 0.0 else math.nan
                if f > 0.0 and f < 1.0:
                    qx = ax + f * (bx - ax)
                    qy = ay + f * (by - ay)
                elif point_distance(ax, ay, px, py) < point_distance(bx, by, px, py):
                    qx, qy = ax, ay
                else:
                    qx, qy = bx, by
            if best <= 0.0:
                break
        d[i] = best
        q[i, 0] = qx
        q[i, 1] = qy
    return d, q, ok


@kernel
def ring_centroids(xy, offsets):
    """Per closed ring ``xy[offsets[i]:offsets[i + 1]]`` (a simple polygon without holes):
    GEOS's centroid of the polygon (module docstring).  Returns ``(c, ok)``; where ``ok[i]``
    is False the ring is left to GEOS."""
    n = offsets.shape[0] - 1
    c = np.empty((n, 2))
    ok = np.ones(n, dtype=np.bool_)
    eps = 2.0**-53
    for i in range(n):
        s, e = offsets[i], offsets[i + 1]
        if e - s < 4:
            ok[i] = False
            continue
        bx, by = xy[s, 0], xy[s, 1]
        # the orientation: the sign of the shoelace sum about b, where certain
        a = 0.0
        mag = 0.0
        for k in range(s + 1, e - 1):
            p = (xy[k, 0] - bx) * (xy[k + 1, 1] - by)
            q = (xy[k + 1, 0] - bx) * (xy[k, 1] - by)
            a += p - q
            mag += abs(p) + abs(q)
        if not abs(a) > 4.0 * (e - s + 4) * eps * mag:
            ok[i] = False
            continue
        sign = -1.0 if a > 0.0 else 1.0  # (counter-clockwise: the negative sign)
        gx = 0.0
        gy = 0.0
        s2 = 0.0
        for k in range(s, e - 1):
            p2x, p2y = xy[k, 0], xy[k, 1]
            p3x, p3y = xy[k + 1, 0], xy[k + 1, 1]
            tx = bx + p2x + p3x
            ty = by + p2y + p3y
            a2 = (p2x - bx) * (p3y - by) - (p3x - bx) * (p2y - by)
            gx += sign * a2 * tx
            gy += sign * a2 * ty
            s2 += sign * a2
        if not abs(s2) > 0.0:
            ok[i] = False
            continue
        c[i, 0] = gx / 3.0 / s2
        c[i, 1] = gy / 3.0 / s2
    return c, ok


def point_distances(geoms: np.ndarray, xy: np.ndarray, offsets: np.ndarray,
                    p: np.ndarray) -> np.ndarray:
    """``shapely.distance(geoms, shapely.points(p))`` for Polygons without holes whose
    exterior rings are the flat layout ``(xy, offsets)``: :func:`ring_nearest`'s distances
    (GEOS's bit for bit), GEOS for the rings it leaves.

    Parameters
    ----------
    geoms : numpy.ndarray of shapely.Polygon
        The polygons; ring ``i`` bounds ``geoms[i]``.
    xy, offsets : numpy.ndarray
        Their exterior rings (:mod:`tunnelqp.geometry.rings`).
    p : numpy.ndarray, shape (2,)
        The point.

    Returns
    -------
    numpy.ndarray
        The distances, one per polygon.
    """
    d, _, ok = ring_nearest(xy, offsets, float(p[0]), float(p[1]))
    if not ok.all():
        d[~ok] = shapely.distance(geoms[~ok], shapely.points(p))
    return d

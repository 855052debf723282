r"""Certain answers on flat coordinates for two checks a controller step repeats: are the new
obstacles valid polygons, and does the reference path miss (or meet) the dilated obstacles.

shapely (GEOS) answers both exactly, at the price of a few vectorised calls and of building
its topology structures per call.  Here one numba pass over the coordinates of
``shapely.get_coordinates`` answers **certainly or not at all**: every sign it uses is certain
(an orientation determinant beyond Shewchuk's static error bound,
:func:`~tunnelqp.geometry.predicates.strict_side`, or an exact float comparison), and a sign
too close to call gives "not certain", upon which the caller asks shapely.  The result is
therefore always the one shapely gives; only its cost changes.

The coordinates of a geometry are its rings one after the other, each closed (its last
vertex repeats its first).  Both kernels read them as *loops*: a loop starts at a vertex and
ends at the next vertex equal to it.  A ring is one loop, or several when it passes through
its own first vertex again (then it is not simple).

* :func:`certainly_simple`: every geometry is one loop (a hole-free Polygon, one ring) with
  coordinates 0 or of magnitude in [1e-100, 1e100] (no underflow or overflow in the products
  below), pairwise distinct consecutive vertices, a certain turn at every vertex, no two
  non-adjacent edges that can meet (:func:`~tunnelqp.geometry.predicates.segments_apart`, a
  sweep over the edges by their least x; not needed for a ring whose certain turns all have
  one sign and whose edge directions turn once round: a convex polygon) and a certainly
  non-zero area.  Such a ring is a
  simple closed curve, so its polygon is valid in the OGC sense (GEOS ``is_valid``) and has
  positive area.  Area: GEOS (since 3.7, ``algorithm::Area::ofRingSigned``) sums the terms
  :math:`t_k = (x_k - x_0)(y_{k-1} - y_{k+1})`; its float sum cannot be 0, whatever the
  order of summation, when the float sum :math:`S` here has
  :math:`|S| > 2 (m + 4) u \sum_k |t_k|` (:math:`u = 2^{-53}`, :math:`m` vertices: each term
  has relative error below :math:`3u`, a sum of :math:`m` terms adds at most :math:`m u` of
  their absolute sum, so both sums lie within half that bound of the exact one).  With an
  older GEOS the certificate is not used.
* :func:`polyline_misses`: no path segment can meet an edge of any loop, and the path's first
  point is certainly outside every loop (crossing parity, each crossing's side certain).  The
  polyline then meets no boundary and lies outside every polygon: a point outside each loop
  of a ring is outside the ring (crossing numbers add up), and outside every exterior ring
  it is outside every polygon (holes and parts of multipolygons are loops too).
  :func:`polyline_verdict` is the one kernel of this test, three-way: it also answers
  "certainly meets" when a path segment crosses an edge at a point inside both (four
  certain orientations), which a bisection along a leg needs
  (:func:`tunnelqp.world.route.bisect_seen`).
* :func:`rings_meet`: whether two hole-free polygons intersect, three-way, for pairs of
  rings of two flat layouts (:mod:`tunnelqp.geometry.rings`).  1: an edge of one crosses an
  edge of the other at a point inside both (:func:`segments_verdict`), or a vertex of one
  lies certainly inside the other (:func:`ray_parity`).  0: every pair of edges is
  certainly apart and a vertex of each is certainly outside the other: the boundaries do
  not meet, so each boundary lies wholly outside the other polygon, and so does each
  polygon.  Otherwise -1.  For valid polygons GEOS's ``intersects`` is the exact answer (its
  orientation tests are exact), which is what a certain answer is;
  :func:`polygons_intersect` asks shapely for the rest.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import shapely

from tunnelqp.compilecache import kernel
from tunnelqp.geometry.predicates import segments_apart, segments_verdict, strict_side
from tunnelqp.geometry.rings import chunk_boxes
from tunnelqp.validation import same_items

__all__ = ["PolylineChecker", "certainly_simple", "certainly_valid_polygons", "loop_boxes",
           "polygons_intersect", "polyline_clear", "polyline_misses", "polyline_misses_loops",
           "polyline_verdict", "ray_parity", "rings_meet"]

#: Unit roundoff of float64.
_U = 2.0**-53
#: Coordinates are used only when 0 or of a magnitude in [1 / _SCALE, _SCALE]: every product
#: of two coordinate differences is then a normal float (no underflow, no overflow), which the
#: error bounds assume.
_SCALE = 1e100
#: A GEOS older than 3.7 may compute areas by another formula than the one bounded here.
_OLD_GEOS = shapely.geos_version < (3, 7, 0)


@kernel(internal=True)
def ray_parity(xy, s, e, x, y):
    """Whether the point ``(x, y)`` is inside the closed loop ``xy[s:e]`` (its last vertex
    repeats the first) by the parity of the loop's edges that cross the ray from it towards
    +x, each crossing decided by the exact sign of :func:`strict_side`: 1 inside, 0 outside,
    -1 not certain (the point too close to a crossing edge's line to call)."""
    inside = False
    for q in range(s, e - 1):
        ay = xy[q, 1]
        by = xy[q + 1, 1]
        if (ay > y) != (by > y):
            side = strict_side(xy[q, 0], ay, xy[q + 1, 0], by, x, y)
            if side == 0:
                return -1
            if (side > 0) == (by > ay):  # the edge crosses the ray right of the point
                inside = not inside
    return 1 if inside else 0


@kernel(internal=True)
def _in_range(xy, s, e):
    """Every coordinate of ``xy[s:e]`` finite and 0 or of a magnitude in [1e-100, 1e100]."""
    for k in range(s, e):
        for c in range(2):
            v = abs(xy[k, c])
            if not (v == 0.0 or (v >= 1.0 / _SCALE and v <= _SCALE)):
                return False
    return True


@kernel(internal=True)
def _loop_end(xy, s, e):
    """Index of the vertex that closes the loop starting at ``s`` (the next vertex equal to
    ``xy[s]``) within ``xy[s:e]``, or -1."""
    for k in range(s + 1, e):
        if xy[k, 0] == xy[s, 0] and xy[k, 1] == xy[s, 1]:
            return k
    return -1


@kernel(internal=True)
def _ring_simple(xy, s, e):
    """``xy[s:e]`` one closed loop that certainly bounds a valid polygon of positive area.

    A loop whose turns are all certain and of one sign and whose edge directions pass once
    from the lower to the upper half-plane (exact float comparisons) turns once round
    monotonically: a convex polygon, simple without the edge sweep (as
    :func:`~tunnelqp.geometry.ringops.certainly_convex`)."""
    m = e - 1 - s  # edges = distinct vertices
    if m < 3 or _loop_end(xy, s, e) != e - 1 or not _in_range(xy, s, e):
        return False
    x0 = xy[s, 0]
    area = 0.0
    terms = 0.0
    first = 0  # the sign of the first turn; 2 once a turn has the other sign
    wraps = 0  # passes of the edge direction from the lower to the upper half-plane
    for k in range(m):
        a = s + k
        b = a + 1
        c = s + (k + 2) % m  # the vertex after b (b = s + m is the first vertex again)
        side = strict_side(xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1], xy[c, 0], xy[c, 1])
        if (xy[a, 0] == xy[b, 0] and xy[a, 1] == xy[b, 1]) or side == 0:
            return False  # a repeated vertex, or a turn too close to call
        if first == 0:
            first = side
        elif side != first:
            first = 2
        d1x = xy[b, 0] - xy[a, 0]
        d1y = xy[b, 1] - xy[a, 1]
        d2x = xy[c, 0] - xy[b, 0]
        d2y = xy[c, 1] - xy[b, 1]
        if (d2y > 0.0 or (d2y == 0.0 and d2x > 0.0)) and not (
                d1y > 0.0 or (d1y == 0.0 and d1x > 0.0)):
            wraps += 1
        t = (xy[b, 0] - x0) * (xy[a, 1] - xy[c, 1])
        area += t
        terms += abs(t)
    if not abs(area) > 2.0 * (m + 4) * _U * terms:
        return False
    if first != 2 and wraps == 1:
        return True  # convex
    lo = np.empty(m)
    hi = np.empty(m)
    for k in range(m):
        lo[k] = min(xy[s + k, 0], xy[s + k + 1, 0])
        hi[k] = max(xy[s + k, 0], xy[s + k + 1, 0])
    order = np.argsort(lo)
    for p in range(m):
        k = order[p]
        for q in range(p + 1, m):
            j = order[q]
            if lo[j] > hi[k]:
                break  # this edge and every later one lie right of edge k
            d = abs(j - k)
            if d == 1 or d == m - 1:
                continue  # adjacent: they share a vertex, where the turn is certain
            a = s + k
            c = s + j
            if not segments_apart(xy[a, 0], xy[a, 1], xy[a + 1, 0], xy[a + 1, 1],
                                  xy[c, 0], xy[c, 1], xy[c + 1, 0], xy[c + 1, 1]):
                return False
    return True


@kernel
def certainly_simple(xy, where, n):
    """True when each of the ``n`` geometries, whose coordinates are the rows of ``xy`` with
    ``where == i`` (``shapely.get_coordinates(geoms, return_index=True)``), is one ring that
    certainly bounds a valid polygon of positive area (module docstring); False: not certain
    for at least one."""
    s = 0
    for i in range(n):
        e = s
        while e < where.shape[0] and where[e] == i:
            e += 1
        if not _ring_simple(xy, s, e):
            return False
        s = e
    return s == where.shape[0]


@kernel
def loop_boxes(xy):
    """The loops of the coordinates ``xy`` (module docstring) and their bounding boxes.

    Returns ``(ends, boxes)``: loop ``i`` is ``xy[ends[i - 1]:ends[i]]`` (``ends[-1] = 0``),
    ``boxes[i] = (x0, x1, y0, y1)``; ``ends`` is empty with ``boxes`` of one row when a
    coordinate is out of range or a loop is open (nothing is certain then).
    """
    nv = xy.shape[0]
    ends = np.empty(nv, dtype=np.int64)
    boxes = np.empty((nv, 4))
    if not _in_range(xy, 0, nv):
        return ends[:0], boxes[:1]
    k = 0
    s = 0
    while s < nv:
        e = _loop_end(xy, s, nv) + 1
        if e == 0:
            return ends[:0], boxes[:1]  # an open ring
        ends[k] = e
        boxes[k, 0] = xy[s:e, 0].min()
        boxes[k, 1] = xy[s:e, 0].max()
        boxes[k, 2] = xy[s:e, 1].min()
        boxes[k, 3] = xy[s:e, 1].max()
        k += 1
        s = e
    return ends[:k], boxes[:k]


@kernel
def polyline_verdict(xy, ends, boxes, P, hits):
    """Whether the polyline through the points ``P`` (m, 2) meets a polygon whose rings are
    the loops ``ends``, ``boxes`` (:func:`loop_boxes`) of the coordinates ``xy``: 0 certainly
    not, 1 certainly, -1 not certain.  Certain answers are GEOS's ``intersects``.

    0: every edge of a loop whose box meets the polyline's is certainly apart from each of
    its segments (:func:`~tunnelqp.geometry.predicates.segments_apart`) and ``P[0]`` is
    certainly outside each such loop (:func:`ray_parity`): the polyline meets no boundary
    and lies outside every polygon (module docstring).  1 (only when ``hits``; else the
    first edge not certainly apart gives -1 at once): a segment crosses an edge at a point
    inside both, its four orientations certain
    (:func:`~tunnelqp.geometry.predicates.segments_verdict`).  Coordinates of ``P`` out of the
    error bounds' range (:func:`_in_range`) and loops that :func:`loop_boxes` could not form
    are never certain."""
    m = P.shape[0]
    if m == 0 or not _in_range(P, 0, m) or boxes.shape[0] != ends.shape[0]:
        return -1
    px0 = P[:, 0].min()
    px1 = P[:, 0].max()
    py0 = P[:, 1].min()
    py1 = P[:, 1].max()
    unsure = False
    s = 0
    for i in range(ends.shape[0]):
        e = ends[i]
        rx0 = boxes[i, 0]
        rx1 = boxes[i, 1]
        ry0 = boxes[i, 2]
        ry1 = boxes[i, 3]
        if not (px1 < rx0 or rx1 < px0 or py1 < ry0 or ry1 < py0):  # else apart: boxes apart
            touched = False
            for j in range(max(m - 1, 1)):
                ax = P[j, 0]
                ay = P[j, 1]
                bx = P[min(j + 1, m - 1), 0]
                by = P[min(j + 1, m - 1), 1]
                if (max(ax, bx) < rx0 or rx1 < min(ax, bx) or max(ay, by) < ry0
                        or ry1 < min(ay, by)):
                    continue
                for q in range(s, e - 1):
                    cx = xy[q, 0]
                    cy = xy[q, 1]
                    dx = xy[q + 1, 0]
                    dy = xy[q + 1, 1]
                    v = segments_verdict(ax, ay, bx, by, cx, cy, dx, dy)
                    if v == 0:
                        continue
                    if not hits:
                        return -1
                    if v == 1:
                        return 1
                    touched = True
            # no edge meets the polyline: it lies wholly inside or wholly outside the loop;
            # inside (in the polygon, or in one of its holes) or too close to an edge's line
            # to tell is not certain
            if touched or ray_parity(xy, s, e, P[0, 0], P[0, 1]) != 0:
                if not hits:
                    return -1
                unsure = True
        s = e
    return -1 if unsure else 0


@kernel
def polyline_misses_loops(xy, ends, boxes, P):
    """:func:`polyline_misses` on the loops of :func:`loop_boxes` (``ends``, ``boxes``):
    :func:`polyline_verdict` certainly 0."""
    return polyline_verdict(xy, ends, boxes, P, False) == 0


@kernel
def polyline_misses(xy, P):
    """True when the polyline through the points ``P`` (m, 2) certainly meets none of the
    polygons whose rings are the coordinates ``xy`` (module docstring); False: not certain."""
    ends, boxes = loop_boxes(xy)
    return polyline_misses_loops(xy, ends, boxes, P)


#: Edges per chunk of :func:`rings_meet` (each chunk has a bounding box; only chunk pairs
#: whose boxes meet are compared edge by edge).
_CHUNK = 8


@kernel(internal=True)
def _chunk_boxes(xy, offsets):
    """Per ring of a flat layout: whether its coordinates are usable here (one closed loop of
    at least 3 edges, :func:`_in_range`), and the boxes ``(x0, y0, x1, y1)`` of its chunks of
    :data:`_CHUNK` edges (:func:`~tunnelqp.geometry.rings.chunk_boxes`) and of the ring."""
    n = offsets.shape[0] - 1
    coff, cb = chunk_boxes(xy, offsets, _CHUNK)
    ok = np.zeros(n, dtype=np.bool_)
    rb = np.empty((n, 4))
    for i in range(n):
        s = offsets[i]
        e = offsets[i + 1]
        ok[i] = e - s >= 4 and _loop_end(xy, s, e) == e - 1 and _in_range(xy, s, e)
        rb[i, 0] = math.inf
        rb[i, 1] = math.inf
        rb[i, 2] = -math.inf
        rb[i, 3] = -math.inf
        for k in range(coff[i], coff[i + 1]):
            rb[i, 0] = min(rb[i, 0], cb[k, 0])
            rb[i, 1] = min(rb[i, 1], cb[k, 1])
            rb[i, 2] = max(rb[i, 2], cb[k, 2])
            rb[i, 3] = max(rb[i, 3], cb[k, 3])
    return ok, coff, cb, rb


@kernel(internal=True)
def _boxes_apart(a, i, b, j):
    """Whether the closed boxes ``a[i]`` and ``b[j]`` (x0, y0, x1, y1) share no point."""
    return a[i, 2] < b[j, 0] or b[j, 2] < a[i, 0] or a[i, 3] < b[j, 1] or b[j, 3] < a[i, 1]


@kernel
def rings_meet(xa, oa, xb, ob, A, B):
    """For each pair ``k``: whether the hole-free polygon bounded by ring ``A[k]`` of the
    flat layout ``(xa, oa)`` intersects the one bounded by ring ``B[k]`` of ``(xb, ob)`` (as
    GEOS's ``intersects``: touching counts): 1 certainly, 0 certainly not, -1 not certain
    (module docstring).  The layouts may be the same arrays.  Edges are compared only where
    the boxes of their chunks of :data:`_CHUNK` meet; a pair of rings whose boxes are apart
    is 0 at once."""
    oka, ca, cba, rba = _chunk_boxes(xa, oa)
    okb, cb_, cbb, rbb = _chunk_boxes(xb, ob)
    out = np.empty(A.shape[0], dtype=np.int8)
    for k in range(A.shape[0]):
        i = A[k]
        j = B[k]
        if not (oka[i] and okb[j]):
            out[k] = -1
            continue
        if _boxes_apart(rba, i, rbb, j):
            out[k] = 0
            continue
        crossed = False
        touched = False
        for ci in range(ca[i], ca[i + 1]):
            if _boxes_apart(cba, ci, rbb, j):
                continue
            p0 = oa[i] + (ci - ca[i]) * _CHUNK
            p1 = min(p0 + _CHUNK, oa[i + 1] - 1)
            for cj in range(cb_[j], cb_[j + 1]):
                if _boxes_apart(cba, ci, cbb, cj):
                    continue
                r0 = ob[j] + (cj - cb_[j]) * _CHUNK
                r1 = min(r0 + _CHUNK, ob[j + 1] - 1)
                for p in range(p0, p1):
                    for r in range(r0, r1):
                        v = segments_verdict(xa[p, 0], xa[p, 1], xa[p + 1, 0], xa[p + 1, 1],
                                             xb[r, 0], xb[r, 1], xb[r + 1, 0], xb[r + 1, 1])
                        if v == 1:
                            crossed = True
                            break
                        if v == -1:
                            touched = True
                    if crossed:
                        break
                if crossed:
                    break
            if crossed:
                break
        if crossed:
            out[k] = 1
            continue
        # a vertex of each against the other ring: inside (or, when the boundaries may
        # touch, on its boundary) means they intersect
        pa = ray_parity(xb, ob[j], ob[j + 1], xa[oa[i], 0], xa[oa[i], 1])
        pb = ray_parity(xa, oa[i], oa[i + 1], xb[ob[j], 0], xb[ob[j], 1])
        if pa == 1 or pb == 1:
            out[k] = 1
        elif not touched and pa == 0 and pb == 0:
            out[k] = 0
        else:
            out[k] = -1
    return out


def polygons_intersect(ga: np.ndarray, gb: np.ndarray, rings_a: tuple, rings_b: tuple,
                       A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``shapely.intersects(ga[A], gb[B])`` for hole-free Polygons ``ga``, ``gb`` (object
    arrays) whose exterior rings are the flat layouts ``rings_a``, ``rings_b``
    (:func:`tunnelqp.geometry.rings.ring_arrays`; the same tuple twice for pairs of one
    set): :func:`rings_meet` where it is certain, shapely for the pairs it leaves.

    Parameters
    ----------
    ga, gb : numpy.ndarray of shapely.Polygon
        The polygons; ring ``i`` of ``rings_a`` bounds ``ga[i]`` (likewise for ``gb``).
    rings_a, rings_b : tuple of (numpy.ndarray, numpy.ndarray)
        ``(xy, offsets)`` of their exterior rings.
    A, B : numpy.ndarray of int
        The pairs ``(A[k], B[k])`` to test.

    Returns
    -------
    numpy.ndarray of bool
        Whether ``ga[A[k]]`` intersects ``gb[B[k]]``, exactly as shapely answers.
    """
    A = np.ascontiguousarray(A, dtype=np.int64)
    B = np.ascontiguousarray(B, dtype=np.int64)
    if len(A) == 0:
        return np.zeros(0, dtype=bool)
    v = rings_meet(rings_a[0], rings_a[1], rings_b[0], rings_b[1], A, B)
    out = v == 1
    unsure = np.flatnonzero(v < 0)
    if len(unsure):
        out[unsure] = shapely.intersects(ga[A[unsure]], gb[B[unsure]])
    return out


def certainly_valid_polygons(geoms: np.ndarray) -> bool:
    """True when every item of the object array ``geoms`` is certainly a valid hole-free
    Polygon of positive area with finite coordinates (:func:`certainly_simple`); False: not
    decided here (a MultiPolygon, holes, a sign too close to call, or not valid at all).

    The ``certify`` of :class:`tunnelqp.validation.ObstacleChecker` in the controller: True
    implies that every check of :func:`tunnelqp.validation.check_obstacles` passes.
    """
    if _OLD_GEOS or any(t != 3 for t in shapely.get_type_id(geoms).tolist()):
        return False
    xy, where = shapely.get_coordinates(geoms, return_index=True)
    return bool(certainly_simple(xy, where, len(geoms)))


def polyline_clear(polygons: np.ndarray, points: np.ndarray) -> bool:
    """True when the polyline through ``points`` (m, 2) meets none of the ``polygons`` (an
    object array): exactly ``not any(shapely.intersects(polygons, line))``, by
    :func:`polyline_misses` when that is certain, else by shapely."""
    if not len(polygons):
        return True
    pts = np.ascontiguousarray(points, dtype=np.float64)
    if polyline_misses(shapely.get_coordinates(polygons), pts):
        return True
    return _intersects_none(polygons, pts)


def _intersects_none(polygons: np.ndarray, pts: np.ndarray) -> bool:
    geom = shapely.linestrings(pts) if np.any(pts != pts[0]) else shapely.points(pts[0])
    return not bool(np.any(shapely.intersects(polygons, geom)))


class PolylineChecker:
    """:func:`polyline_clear` against polygons that repeat from call to call.

    A controller checks each step's path against the star world's dilated obstacles, which
    are the same geometries while the obstacles and rho stay (the world's dilation cache).
    The object array, the coordinates and the loops' boxes (:func:`loop_boxes`) of the last
    polygons are kept, with references to them, so that the same objects in the same order
    (shapely geometries are immutable) stand for the same coordinates; a call then tests only
    the loops whose box meets the path's.  Same answers as :func:`polyline_clear`.
    """

    def __init__(self) -> None:
        self._key: tuple[Any, ...] = ()
        self._arr = self._xy = self._boxes = np.zeros(0)
        self._ends = np.zeros(0, dtype=np.int64)

    def __call__(self, polygons: Sequence[Any], points: np.ndarray) -> bool:
        """``polyline_clear(np.asarray(polygons, dtype=object), points)``."""
        if not len(polygons):
            return True
        key = self._key
        if not same_items(polygons, key):
            arr = np.empty(len(polygons), dtype=object)
            arr[:] = polygons
            xy = shapely.get_coordinates(arr)
            self._ends, self._boxes = loop_boxes(xy)
            self._key, self._arr, self._xy = tuple(polygons), arr, xy
        pts = np.ascontiguousarray(points, dtype=np.float64)
        if polyline_misses_loops(self._xy, self._ends, self._boxes, pts):
            return True
        return _intersects_none(self._arr, pts)

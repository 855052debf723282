r"""The fan-polygon admissible kernel (an exact reference, used by tests and plotting).

For an exclusion point :math:`x` and an obstacle :math:`O`, :math:`x\in SH_{\{k\}}(O)` iff
:math:`k` lies in the reflected shadow cone :math:`\{x + t(x - o) : o\in O, t\ge 0\}`.  The
admissible kernel is the box minus the union of these cones over obstacles and exclusion
points, built here as polygons (fans over the angular gaps between merged cones,
:func:`gap_rings`).  cluster-and-starify does not build it: it searches the same set through
clearance functions (:mod:`tunnelqp.world.centre`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely

from tunnelqp.compilecache import kernel
from tunnelqp.errors import InvalidParameterError
from tunnelqp.geometry.predicates import TWO_PI
from tunnelqp.geometry.ringops import angle_extents, cone_intervals, fan_radii
from tunnelqp.geometry.rings import filled_ccw, ring_arrays
from tunnelqp.validation import check_polygons


@kernel(internal=True)
def _fan_into(px, py, a, span, R, hp, out, w):
    """Closed ring of the fan {x + t u(theta): theta in [a, a + span], 0 <= t <= R} (9 arc
    points) written into ``out[w:]``, clipped to the half-plane ``n . (p - q) >= 0`` given as
    ``hp = (qx, qy, nx, ny)`` when ``n != 0`` (Sutherland-Hodgman; exact for a convex fan,
    span <= pi).  Returns the new write position (unchanged when the clipped fan is empty)."""
    ring = np.empty((11, 2))
    ring[0, 0] = px
    ring[0, 1] = py
    for j in range(9):
        th = a + span * j / 8.0
        ring[j + 1, 0] = px + R * math.cos(th)
        ring[j + 1, 1] = py + R * math.sin(th)
    ring[10, 0] = px
    ring[10, 1] = py
    if hp[2] == 0.0 and hp[3] == 0.0:
        for j in range(11):
            out[w + j, 0] = ring[j, 0]
            out[w + j, 1] = ring[j, 1]
        return w + 11
    k = 0
    w0 = w
    for j in range(10):
        sx = hp[2] * (ring[j, 0] - hp[0]) + hp[3] * (ring[j, 1] - hp[1])
        sy = hp[2] * (ring[j + 1, 0] - hp[0]) + hp[3] * (ring[j + 1, 1] - hp[1])
        if sx >= 0.0:
            out[w, 0] = ring[j, 0]
            out[w, 1] = ring[j, 1]
            w += 1
            k += 1
        if (sx >= 0.0) != (sy >= 0.0):
            tt = sx / (sx - sy)
            out[w, 0] = ring[j, 0] + tt * (ring[j + 1, 0] - ring[j, 0])
            out[w, 1] = ring[j, 1] + tt * (ring[j + 1, 1] - ring[j, 1])
            w += 1
            k += 1
    if k < 3:
        return w0
    out[w, 0] = out[w0, 0]
    out[w, 1] = out[w0, 1]
    return w + 1


@kernel
def gap_rings(lo, hi, px, py, rbase, hp):
    r"""Admissible directions about one apex ``x = (px, py)`` as fans (closed rings).

    Obstacle ``i`` seen from ``x`` spans the angles ``[lo_i, hi_i]``; its reflected shadow cone
    spans ``[lo_i + pi, hi_i + pi]``.  The cones are united as intervals on the circle and the
    *gaps* between them are returned as fans of radius >= ``rbase`` (9 arc points, radius
    enlarged by ``1/cos(span/16)`` so the chords stay beyond ``rbase``): their union is the set
    of admissible kernel points within ``rbase`` of ``x``.  With a half-plane
    ``hp = (qx, qy, nx, ny)`` (``n != 0``) not containing ``x``, the gaps are split at the
    directions orthogonal to ``n`` (so every sub-fan is convex), sub-fans pointing away from
    the half-plane are dropped and the others clipped to it: the fans' union intersected with
    the half-plane.  ``status``: 1 fans returned, 0 the cones cover every direction (no
    admissible kernel) or nothing is left, 2 no cone (every direction free).
    """
    n = lo.shape[0]
    empty = np.empty((0, 2))
    eoff = np.zeros(1, dtype=np.int64)
    if n == 0:
        return 2, empty, eoff
    ok, ms, me, first, k = cone_intervals(lo, hi)
    if not ok:
        return 0, empty, eoff
    m = k - first
    clip = not (hp[2] == 0.0 and hp[3] == 0.0)
    phi = math.atan2(hp[3], hp[2]) - 0.5 * math.pi if clip else 0.0
    out = np.empty((3 * 21 * m, 2))
    off = np.zeros(3 * m + 1, dtype=np.int64)
    w = 0
    r = 0
    for q in range(first, k):
        a = me[q]
        b = ms[q + 1] if q + 1 < k else ms[first] + TWO_PI
        if b - a <= 1e-12:
            continue
        u = a
        while u < b:
            v = b
            if clip:
                s = phi + math.pi * (math.floor((u - phi) / math.pi) + 1.0)
                if s <= u + 1e-12:  # u on a split direction (rounding): the next one
                    s += math.pi
                if s < b:
                    v = s
                mid = 0.5 * (u + v)
                if hp[2] * math.cos(mid) + hp[3] * math.sin(mid) <= 0.0:
                    u = v
                    continue
            span = v - u
            if span > 1e-12:
                w1 = _fan_into(px, py, u, span, rbase / math.cos(span / 16.0), hp, out, w)
                if w1 > w:
                    w = w1
                    r += 1
                    off[r] = w
            u = v
    if r == 0:
        return 0, empty, eoff
    return 1, out[:w], off[:r + 1]


def _box_polygon(box) -> shapely.Polygon:
    if isinstance(box, shapely.Geometry):
        return box
    b = np.asarray(box, dtype=float).reshape(-1)
    if b.shape != (4,) or not np.isfinite(b).all() or b[2] <= b[0] or b[3] <= b[1]:
        raise InvalidParameterError(f"box must be (xmin, ymin, xmax, ymax), got {box!r}")
    return shapely.box(*b)


def _kernel_from_extents(ext: Sequence[np.ndarray], X: np.ndarray, box: shapely.Polygon,
                         clip: bool = True, half_plane: np.ndarray | None = None,
                         radii: tuple[np.ndarray, list[float]] | None = None):
    """Admissible kernel: the intersection over the exclusion points of their gap fans
    (:func:`gap_rings`), clipped to ``box`` when ``clip`` (else it reaches a little beyond
    it).  One overlay for two exclusion points instead of one difference per point.
    ``half_plane = (qx, qy, nx, ny)`` (not containing the first exclusion point) restricts the
    result to ``n . (p - q) >= 0``, cut from the first point's fans without an overlay.
    ``radii``: :func:`fan_radii` of ``box`` and ``X``, when the caller has it already."""
    b, rbases = fan_radii(box, X) if radii is None else radii
    hp = np.zeros(4) if half_plane is None else np.asarray(half_plane, dtype=float)
    AK = None
    for e, x, rbase in zip(ext, X, rbases, strict=True):
        status, rxy, roff = gap_rings(np.ascontiguousarray(e[:, 0]),
                                       np.ascontiguousarray(e[:, 1]), float(x[0]), float(x[1]),
                                       rbase, hp)
        if status == 0:
            return shapely.Polygon()
        if status == 2:
            continue
        hp = np.zeros(4)  # applied once
        fans = shapely.from_ragged_array(shapely.GeometryType.POLYGON, rxy,
                                         (roff, np.arange(len(roff), dtype=np.int64)))
        G = fans[0] if len(fans) == 1 else shapely.multipolygons(fans)
        AK = G if AK is None else shapely.intersection(AK, G)
    if AK is None:
        AK = box
    if hp[2] != 0.0 or hp[3] != 0.0:  # no fans to cut it from
        q, nrm = hp[:2], hp[2:]
        t = np.array([-nrm[1], nrm[0]])
        R = 4.0 * float(np.hypot(b[2] - b[0], b[3] - b[1]) + np.abs(q).max())
        AK = shapely.intersection(AK, shapely.Polygon(
            [q - R * t, q + R * t, q + R * t + R * nrm, q - R * t + R * nrm]))
    if clip:
        AK = shapely.intersection(AK, box)
    if shapely.get_type_id(AK) == 7:  # fans touching along rays: keep the polygonal part
        parts = shapely.get_parts(AK)
        parts = parts[np.isin(shapely.get_type_id(parts), (3, 6))]
        AK = shapely.union_all(parts) if len(parts) else shapely.Polygon()
    return AK


def admissible_kernel(polygons, exclusion_points, box) -> shapely.Geometry:
    r"""Admissible kernel of a set of obstacles with respect to exclusion points.

    For an exclusion point :math:`x` and an obstacle :math:`O`, :math:`x \in SH_{\{k\}}(O)` iff
    :math:`k` lies in the reflected shadow cone :math:`\{x + t(x-o) : o\in O, t\ge0\}`.  The
    admissible kernel is the box minus the union of these cones over all obstacles and all
    exclusion points; a kernel triangle inside it keeps every exclusion point out of the star
    hull (:math:`SH_K = \bigcup_{k\in\mathrm{conv}K} SH_{\{k\}}`).  An obstacle that winds
    around an exclusion point (encloses it) leaves no admissible kernel.

    Parameters
    ----------
    polygons : sequence of shapely.Polygon
        Obstacles (holes are ignored: they are filled by any star hull anyway).
    exclusion_points : array_like, shape (m, 2)
        Points to keep outside the star hull (r0 and rg).
    box : (xmin, ymin, xmax, ymax) or shapely.Polygon
        Region the kernel is clipped to.

    Returns
    -------
    shapely geometry
        Polygon, MultiPolygon or an empty geometry.
    """
    B = _box_polygon(box)
    arr = check_polygons(polygons)
    X = np.asarray(exclusion_points, dtype=float).reshape(-1, 2)
    if len(arr) == 0 or len(X) == 0:
        return B
    polys = filled_ccw(shapely.get_parts(arr))
    xy, off = ring_arrays(polys)
    ext = [angle_extents(xy, off, float(x[0]), float(x[1])) for x in X]
    return _kernel_from_extents(ext, X, B)

r"""Scans over a flat ring array (:mod:`tunnelqp.geometry.rings`): angular extents seen from a
point, convexity flags (with a tolerance, or certain), proximity of rings to a segment,
pairwise ring intersection, the connected components of an intersection graph (labels, and a
per-component summary).

A ring ``i`` is ``xy[offsets[i]:offsets[i + 1]]`` (closed: last vertex == first).
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from tunnelqp.compilecache import kernel
from tunnelqp.geometry.predicates import (
    TWO_PI,
    cyclic,
    inside_ring,
    orient,
    point_segment_d2,
    pseudo_angle,
    segment_segment_d2,
    turn_sign,
)
from tunnelqp.geometry.rings import chunk_boxes


@kernel
def angle_extents(xy, offsets, px, py):
    """Unwrapped angular extent ``[lo, hi]`` of each closed ring seen from ``(px, py)``.

    Ring ``i`` is ``xy[offsets[i]:offsets[i + 1]]`` (closed: last vertex == first).  The angle
    is unwrapped along the ring, starting from the first vertex's ``atan2``, so
    ``hi - lo >= 2*pi`` when the ring winds around the point.  The walk uses pseudo-angles
    (:func:`pseudo_angle`; an edge seen from outside subtends less than pi, i.e. less than 2
    pseudo units, so the wraps are the same) and only the extreme vertices get an ``atan2``,
    corrected by the whole turns the walk made.
    """
    n = offsets.shape[0] - 1
    out = np.empty((n, 2))
    for i in range(n):
        s = offsets[i]
        e = offsets[i + 1]
        prev = pseudo_angle(xy[s, 0] - px, xy[s, 1] - py)
        acc = 0.0
        lo = 0.0
        hi = 0.0
        jlo = s
        jhi = s
        for j in range(s + 1, e):
            a = pseudo_angle(xy[j, 0] - px, xy[j, 1] - py)
            d = a - prev
            if d > 2.0:
                d -= 4.0
            elif d <= -2.0:
                d += 4.0
            acc += d
            if acc < lo:
                lo = acc
                jlo = j
            if acc > hi:
                hi = acc
                jhi = j
            prev = a
        t0 = math.atan2(xy[s, 1] - py, xy[s, 0] - px)
        for k in range(2):
            j = jlo if k == 0 else jhi
            D = lo if k == 0 else hi
            delta = math.atan2(xy[j, 1] - py, xy[j, 0] - px) - t0
            # the true turn is delta plus whole turns; the walk's pseudo turn D (in quarter
            # turns) is within 0.06 of a quarter turn of it
            delta += TWO_PI * round((0.5 * math.pi * D - delta) / TWO_PI)
            out[i, k] = t0 + delta
    return out


@kernel
def convex_flags(xy, offsets, rtol):
    """True for each closed ring whose turns all have the same sign (up to ``rtol``)."""
    n = offsets.shape[0] - 1
    out = np.empty(n, dtype=np.bool_)
    for i in range(n):
        s = offsets[i]
        m = offsets[i + 1] - 1 - s  # number of distinct vertices
        pos = False
        neg = False
        for j in range(m):
            a = s + j
            b = s + cyclic(j + 1, m)
            c = s + cyclic(j + 2, m)
            e1x = xy[b, 0] - xy[a, 0]
            e1y = xy[b, 1] - xy[a, 1]
            e2x = xy[c, 0] - xy[b, 0]
            e2y = xy[c, 1] - xy[b, 1]
            cr = e1x * e2y - e1y * e2x
            # |cr| > rtol |e1| |e2|, squared (no square roots)
            if cr * cr > rtol * rtol * (e1x * e1x + e1y * e1y) * (e2x * e2x + e2y * e2y):
                if cr > 0.0:
                    pos = True
                else:
                    neg = True
        out[i] = not (pos and neg)
    return out


@kernel
def certainly_convex(xy, offsets):
    """True for each closed ring that certainly bounds a convex polygon, exactly for its float
    coordinates: in one of its two orientations every turn is a certain left turn
    (:func:`~tunnelqp.geometry.predicates.turn_sign`), and its edge directions turn once round
    (one pass from the lower to the upper half-plane, decided exactly: the sign of a float
    difference is exact).  Such a ring is simple (a locally convex closed polygon with turning
    number 1 is convex), so its polygon is valid with positive area.  A turn too close to call,
    a collinear or repeated vertex, or a ring winding twice gives False: a conservative answer,
    unlike :func:`convex_flags`' tolerance."""
    n = offsets.shape[0] - 1
    out = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        s = offsets[i]
        m = offsets[i + 1] - 1 - s  # number of distinct vertices
        if m < 3:
            continue
        for sense in (1, -1):
            ok = True
            wraps = 0
            for j in range(m):
                a = s + j
                b = s + cyclic(j + 1, m)
                c = s + cyclic(j + 2, m)
                if sense == 1:
                    t = turn_sign(xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1], xy[c, 0], xy[c, 1])
                else:
                    t = turn_sign(xy[c, 0], xy[c, 1], xy[b, 0], xy[b, 1], xy[a, 0], xy[a, 1])
                if t != 1:
                    ok = False
                    break
                d1x = xy[b, 0] - xy[a, 0]
                d1y = xy[b, 1] - xy[a, 1]
                d2x = xy[c, 0] - xy[b, 0]
                d2y = xy[c, 1] - xy[b, 1]
                up1 = d1y > 0.0 or (d1y == 0.0 and d1x > 0.0)
                up2 = d2y > 0.0 or (d2y == 0.0 and d2x > 0.0)
                if up2 and not up1:  # (as many as from the upper to the lower one)
                    wraps += 1
            if ok and wraps == 1:
                out[i] = True
                break
    return out


@kernel
def rings_near_segment(xy, offsets, ax, ay, bx, by, w):
    """True for each closed ring that comes within ``w`` of the segment [a, b] (its polygon
    meets the strip of half-width ``w`` about the segment, since a and b lie outside every
    polygon): bounding-box test, then per edge an intersection test and the four end-point
    distances."""
    n = offsets.shape[0] - 1
    out = np.zeros(n, dtype=np.bool_)
    w2 = w * w
    sx0 = min(ax, bx) - w
    sx1 = max(ax, bx) + w
    sy0 = min(ay, by) - w
    sy1 = max(ay, by) + w
    dx = bx - ax
    dy = by - ay
    for i in range(n):
        s = offsets[i]
        e = offsets[i + 1]
        if (xy[s:e, 0].max() < sx0 or xy[s:e, 0].min() > sx1 or xy[s:e, 1].max() < sy0
                or xy[s:e, 1].min() > sy1):
            continue
        for q in range(s, e - 1):
            px = xy[q, 0]
            py = xy[q, 1]
            qx = xy[q + 1, 0]
            qy = xy[q + 1, 1]
            # proper or touching crossing of [p, q] and [a, b]
            d1 = orient(ax, ay, bx, by, px, py)
            d2 = orient(ax, ay, bx, by, qx, qy)
            d3 = orient(px, py, qx, qy, ax, ay)
            d4 = orient(px, py, qx, qy, bx, by)
            if (dx != 0.0 or dy != 0.0) and ((d1 <= 0.0 <= d2) or (d2 <= 0.0 <= d1)) and (
                    (d3 <= 0.0 <= d4) or (d4 <= 0.0 <= d3)):
                out[i] = True
                break
            if (point_segment_d2(px, py, ax, ay, bx, by) <= w2
                    or point_segment_d2(ax, ay, px, py, qx, qy) <= w2
                    or point_segment_d2(bx, by, px, py, qx, qy) <= w2):
                out[i] = True
                break
    return out


@kernel
def ring_box_pairs(xy, offsets):
    """The pairs ``(a[k], b[k])``, ``a[k] < b[k]``, of closed rings whose bounding boxes meet
    (closed boxes: the candidates of an STRtree query of the polygons against themselves,
    whose envelopes are these boxes), by a sweep over the rings in the order of their least
    x.  Rings without vertices meet nothing."""
    n = offsets.shape[0] - 1
    bb = np.empty((n, 4))  # xmin, ymin, xmax, ymax; an empty ring's box is empty
    for i in range(n):
        ring = xy[offsets[i]:offsets[i + 1]]
        if ring.shape[0] == 0:
            bb[i] = (math.inf, math.inf, -math.inf, -math.inf)
        else:
            bb[i] = (ring[:, 0].min(), ring[:, 1].min(), ring[:, 0].max(), ring[:, 1].max())
    order = np.argsort(bb[:, 0])
    a = np.empty(4 * n + 4, dtype=np.int64)
    b = np.empty(4 * n + 4, dtype=np.int64)
    k = 0
    for p in range(n):
        i = order[p]
        for q in range(p + 1, n):
            j = order[q]
            if bb[j, 0] > bb[i, 2]:
                break  # this ring and every later one lie right of ring i
            if bb[j, 1] <= bb[i, 3] and bb[i, 1] <= bb[j, 3]:
                if k == a.shape[0]:
                    a = np.concatenate((a, np.empty(k, dtype=np.int64)))
                    b = np.concatenate((b, np.empty(k, dtype=np.int64)))
                a[k] = min(i, j)
                b[k] = max(i, j)
                k += 1
    return a[:k], b[:k]


@kernel
def rings_intersect(xy, offsets, A, B):
    r"""For each pair ``(A[k], B[k])`` of closed rings bounding polygons without holes: whether
    the polygons intersect (as shapely's ``intersects``: touching counts), conservatively.

    Boundaries within :math:`10^{-12}` of the scale of each other count as meeting; otherwise
    one polygon contains the other iff it contains one of its vertices.  Edges are taken in
    chunks of 8 with bounding boxes, and only the chunk pairs whose boxes come that close are
    compared edge by edge.  A pair reported True that GEOS would call disjoint is at most that
    close: it only merges two clusters that did not need it."""
    CH = 8
    coff, cb = chunk_boxes(xy, offsets, CH)
    scale = 0.0
    for c in range(cb.shape[0]):
        scale = max(scale, abs(cb[c, 0]), abs(cb[c, 1]), abs(cb[c, 2]), abs(cb[c, 3]))
    tol = 1e-12 * (1.0 + scale)
    tol2 = tol * tol
    gap = 2.0 * tol
    out = np.zeros(A.shape[0], dtype=np.bool_)
    for k in range(A.shape[0]):
        i = A[k]
        j = B[k]
        hit = False
        for ci in range(coff[i + 1] - coff[i]):
            bi = coff[i] + ci
            for cj in range(coff[j + 1] - coff[j]):
                bj = coff[j] + cj
                if (cb[bi, 0] > cb[bj, 2] + tol or cb[bj, 0] > cb[bi, 2] + tol
                        or cb[bi, 1] > cb[bj, 3] + tol or cb[bj, 1] > cb[bi, 3] + tol):
                    continue
                p0 = offsets[i] + ci * CH
                p1 = min(p0 + CH, offsets[i + 1] - 1)
                r0 = offsets[j] + cj * CH
                r1 = min(r0 + CH, offsets[j + 1] - 1)
                for p in range(p0, p1):
                    # edges whose boxes lie more than 2 tol apart are farther than tol apart,
                    # and so are their computed distances (rounding ~1e-16 of the scale)
                    ex0 = min(xy[p, 0], xy[p + 1, 0]) - gap
                    ex1 = max(xy[p, 0], xy[p + 1, 0]) + gap
                    ey0 = min(xy[p, 1], xy[p + 1, 1]) - gap
                    ey1 = max(xy[p, 1], xy[p + 1, 1]) + gap
                    for r in range(r0, r1):
                        if (max(xy[r, 0], xy[r + 1, 0]) < ex0 or min(xy[r, 0], xy[r + 1, 0]) > ex1
                                or max(xy[r, 1], xy[r + 1, 1]) < ey0
                                or min(xy[r, 1], xy[r + 1, 1]) > ey1):
                            continue
                        if segment_segment_d2(xy[p, 0], xy[p, 1], xy[p + 1, 0], xy[p + 1, 1],
                                              xy[r, 0], xy[r, 1], xy[r + 1, 0],
                                              xy[r + 1, 1]) <= tol2:
                            hit = True
                            break
                    if hit:
                        break
                if hit:
                    break
            if hit:
                break
        if not hit:
            si = offsets[i]
            sj = offsets[j]
            hit = (inside_ring(xy[si, 0], xy[si, 1], xy, sj, offsets[j + 1])
                   or inside_ring(xy[sj, 0], xy[sj, 1], xy, si, offsets[i + 1]))
        out[k] = hit
    return out


def fan_radii(box: shapely.Polygon, X: np.ndarray) -> tuple[np.ndarray, list[float]]:
    """The box's bounds and, per exclusion point, the fans' base radius (1.05 x the distance
    to the farthest box corner)."""
    b = np.asarray(box.bounds)
    x0, y0, x1, y1 = b.tolist()
    return b, [1.05 * max(math.hypot(cx - px, cy - py)
                          for cx, cy in ((x0, y0), (x1, y0), (x1, y1), (x0, y1)))
               for px, py in X.tolist()]


@kernel
def scene_kernels(xy, offsets, r0x, r0y, rgx, rgy):
    """Per-scene arrays in one call: convexity flags of the rings (:func:`convex_flags`,
    rtol 1e-12), their angular extents seen from r0 and from rg (:func:`angle_extents`,
    shape (2, n, 2)) and the bounds (xmin, ymin, xmax, ymax) of all vertices."""
    n = offsets.shape[0] - 1
    ext = np.empty((2, n, 2))
    e0 = angle_extents(xy, offsets, r0x, r0y)
    e1 = angle_extents(xy, offsets, rgx, rgy)
    for i in range(n):  # (a loop: no slice-assignment machinery to compile)
        ext[0, i, 0] = e0[i, 0]
        ext[0, i, 1] = e0[i, 1]
        ext[1, i, 0] = e1[i, 0]
        ext[1, i, 1] = e1[i, 1]
    bnd = np.empty(4)
    bnd[0] = xy[:, 0].min()
    bnd[1] = xy[:, 1].min()
    bnd[2] = xy[:, 0].max()
    bnd[3] = xy[:, 1].max()
    return convex_flags(xy, offsets, 1e-12), ext, bnd


@kernel
def component_labels(n, a, b):
    """Union-find with path halving: label (smallest member) of each node's component."""
    parent = np.arange(n)
    for k in range(a.shape[0]):
        x = a[k]
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        y = b[k]
        while parent[y] != y:
            parent[y] = parent[parent[y]]
            y = parent[y]
        if x < y:
            parent[y] = x
        elif y < x:
            parent[x] = y
    for i in range(n):
        x = i
        while parent[x] != x:
            x = parent[x]
        parent[i] = x
    return parent


@kernel
def component_summary(n, a, b, box, holes):
    """The components of the graph on ``n`` nodes with edges ``a[k] - b[k]`` (each once):
    each node's component (numbered 0, 1, ... in the order of their smallest members, as
    ``np.unique`` of :func:`component_labels`), and per component the bounding box of its
    members' boxes ``box`` (n, 4: xmin, ymin, xmax, ymax), its number of members and of edges,
    and whether a member has ``holes``."""
    parent = component_labels(n, a, b)
    ids = np.full(n, -1, dtype=np.int64)
    comp = np.empty(n, dtype=np.int64)
    m = 0
    for i in range(n):
        r = parent[i]
        if ids[r] < 0:
            ids[r] = m
            m += 1
        comp[i] = ids[r]
    lo = np.full((m, 2), np.inf)
    hi = np.full((m, 2), -np.inf)
    size = np.zeros(m, dtype=np.int64)
    edges = np.zeros(m, dtype=np.int64)
    has_holes = np.zeros(m, dtype=np.bool_)
    for i in range(n):
        c = comp[i]
        lo[c, 0] = min(lo[c, 0], box[i, 0])
        lo[c, 1] = min(lo[c, 1], box[i, 1])
        hi[c, 0] = max(hi[c, 0], box[i, 2])
        hi[c, 1] = max(hi[c, 1], box[i, 3])
        size[c] += 1
        has_holes[c] |= holes[i]
    for k in range(a.shape[0]):
        edges[comp[a[k]]] += 1
    return comp, lo, hi, size, edges, has_holes


@kernel(internal=True)
def cone_intervals(lo, hi):
    """Reflected shadow cones ``[lo_i + pi, hi_i + pi]`` (unwrapped angles of members seen
    from one point; ``n >= 1``) united as intervals on the circle: ``(ok, ms, me, first, k)``,
    the intervals ``[ms[q], me[q]]`` for ``first <= q < k``, sorted, disjoint, the last one
    possibly reaching past ``ms[first] + 2 pi`` (wrapped).  ``ok`` is False when one cone or
    their union covers every direction (no admissible direction)."""
    n = lo.shape[0]
    st = np.empty(n)
    ms = np.empty(n)
    me = np.empty(n)
    for i in range(n):
        if hi[i] - lo[i] >= TWO_PI - 1e-9:
            return False, ms, me, 0, 0
        st[i] = (lo[i] + math.pi) % TWO_PI
    order = np.argsort(st)
    k = 0
    for q in range(n):
        i = order[q]
        a = st[i]
        b = a + (hi[i] - lo[i])
        if k > 0 and a <= me[k - 1]:
            if b > me[k - 1]:
                me[k - 1] = b
        else:
            ms[k] = a
            me[k] = b
            k += 1
    first = 0
    while k - first > 1 and me[k - 1] >= ms[first] + TWO_PI:
        me[k - 1] = max(me[k - 1], me[first] + TWO_PI)
        first += 1
    for q in range(first, k):
        if me[q] - ms[q] >= TWO_PI - 1e-9:
            return False, ms, me, first, k
    return True, ms, me, first, k

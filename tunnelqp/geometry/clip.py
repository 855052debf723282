r"""Half-plane clipping over flat vertex arrays: the kernel of a ring, the intersection of
convex polygons.

All three are Sutherland-Hodgman clips built on :func:`clip_halfplane`: the kernel of a simple
polygon is the intersection of the left half-planes of its (CCW) edges (:func:`ring_kernel`),
the common kernel of several parts is the intersection of their convex kernels
(:func:`convex_clip`), and :func:`convex_depth` is the signed distance into a convex polygon
(the minimum over its edges of the distance to the edge's line).
"""

from __future__ import annotations

import math

import numpy as np

from tunnelqp.compilecache import kernel
from tunnelqp.geometry.predicates import cyclic


@kernel
def clip_halfplane(src, n, dst, qx, qy, nx, ny):
    """Sutherland-Hodgman: the open vertex list ``src[:n]`` clipped to the half-plane
    ``n . (p - q) >= 0``, written to ``dst`` (at least ``2 n`` rows); returns its length.
    Exact for a convex input; for a non-convex one the result may have zero-width bridges along
    the line, but its shoelace area is the exact clipped area."""
    m = 0
    for k in range(n):
        ax = src[k, 0]
        ay = src[k, 1]
        bx = src[cyclic(k + 1, n), 0]
        by = src[cyclic(k + 1, n), 1]
        sa = nx * (ax - qx) + ny * (ay - qy)
        sb = nx * (bx - qx) + ny * (by - qy)
        if sa >= 0.0:
            dst[m, 0] = ax
            dst[m, 1] = ay
            m += 1
        if (sa >= 0.0) != (sb >= 0.0):
            t = sa / (sa - sb)
            dst[m, 0] = ax + t * (bx - ax)
            dst[m, 1] = ay + t * (by - ay)
            m += 1
    return m


@kernel
def ring_kernel(xy):
    """Kernel of a simple polygon given by its closed CCW ring: intersection of the left
    half-planes of its edges (Sutherland-Hodgman clipping of the bounding box).

    Returns the kernel's vertices (k, 2), k == 0 when the kernel is empty.
    """
    m = xy.shape[0] - 1
    xmin = xy[:, 0].min()
    xmax = xy[:, 0].max()
    ymin = xy[:, 1].min()
    ymax = xy[:, 1].max()
    cap = 4 + 2 * m
    cur = np.empty((cap, 2))
    nxt = np.empty((cap, 2))
    cur[0, 0] = xmin
    cur[0, 1] = ymin
    cur[1, 0] = xmax
    cur[1, 1] = ymin
    cur[2, 0] = xmax
    cur[2, 1] = ymax
    cur[3, 0] = xmin
    cur[3, 1] = ymax
    k = 4
    for j in range(m):
        ax = xy[j, 0]
        ay = xy[j, 1]
        dx = xy[j + 1, 0] - ax
        dy = xy[j + 1, 1] - ay
        if dx == 0.0 and dy == 0.0:
            continue
        k = clip_halfplane(cur, k, nxt, ax, ay, -dy, dx)  # left of the edge
        for q in range(k):
            cur[q, 0] = nxt[q, 0]
            cur[q, 1] = nxt[q, 1]
        if k < 3:
            return np.empty((0, 2))
    return cur[:k].copy()


@kernel
def convex_clip(kxy, koff):
    r"""Intersection of convex CCW polygons (flat vertices ``kxy``, polygon ``i`` is
    ``kxy[koff[i]:koff[i + 1]]``, open or closed): the polygon with the fewest vertices
    clipped by the left half-plane of every edge of the others (Sutherland-Hodgman), so the
    clipped polygon stays small.  Zero-length edges are skipped, and so is every edge whose
    half-plane holds the four corners of the clipped polygon's bounding box (the clip would
    return it unchanged).  Polygons whose bounding boxes have no common point give the empty
    set at once.

    Returns the intersection's vertices (k, 2), CCW and open; k < 3 when it is empty.
    """
    n = koff.shape[0] - 1
    lo_x = -math.inf
    lo_y = -math.inf
    hi_x = math.inf
    hi_y = math.inf
    for i in range(n):
        bx0 = math.inf
        by0 = math.inf
        bx1 = -math.inf
        by1 = -math.inf
        for q in range(koff[i], koff[i + 1]):
            bx0 = min(bx0, kxy[q, 0])
            by0 = min(by0, kxy[q, 1])
            bx1 = max(bx1, kxy[q, 0])
            by1 = max(by1, kxy[q, 1])
        lo_x = max(lo_x, bx0)
        lo_y = max(lo_y, by0)
        hi_x = min(hi_x, bx1)
        hi_y = min(hi_y, by1)
    if lo_x > hi_x or lo_y > hi_y:
        return np.empty((0, 2))
    tot = koff[n] - koff[0]
    cap = 2 * tot + 8
    cur = np.empty((cap, 2))
    nxt = np.empty((cap, 2))
    i0 = 0
    for i in range(1, n):
        if koff[i + 1] - koff[i] < koff[i0 + 1] - koff[i0]:
            i0 = i
    k = koff[i0 + 1] - koff[i0]
    bx0 = math.inf
    by0 = math.inf
    bx1 = -math.inf
    by1 = -math.inf
    for q in range(k):
        cur[q, 0] = kxy[koff[i0] + q, 0]
        cur[q, 1] = kxy[koff[i0] + q, 1]
        bx0 = min(bx0, cur[q, 0])
        by0 = min(by0, cur[q, 1])
        bx1 = max(bx1, cur[q, 0])
        by1 = max(by1, cur[q, 1])
    for i in range(n):
        if i == i0:
            continue
        s = koff[i]
        m = koff[i + 1] - s
        for j in range(m):
            ax = kxy[s + j, 0]
            ay = kxy[s + j, 1]
            jn = s + cyclic(j + 1, m)
            dx = kxy[jn, 0] - ax
            dy = kxy[jn, 1] - ay
            if dx == 0.0 and dy == 0.0:
                continue
            if (dx * (by0 - ay) - dy * (bx0 - ax) >= 0.0
                    and dx * (by0 - ay) - dy * (bx1 - ax) >= 0.0
                    and dx * (by1 - ay) - dy * (bx0 - ax) >= 0.0
                    and dx * (by1 - ay) - dy * (bx1 - ax) >= 0.0):
                continue  # the whole box, hence every vertex, is in the half-plane
            if 2 * k + 2 > cap:  # a clip at most doubles the vertices
                cap = 2 * k + 2
                grown = np.empty((cap, 2))
                for q in range(k):  # (a loop: no slice-assignment machinery to compile)
                    grown[q, 0] = cur[q, 0]
                    grown[q, 1] = cur[q, 1]
                cur = grown
                nxt = np.empty((cap, 2))
            k = clip_halfplane(cur, k, nxt, ax, ay, -dy, dx)  # left of the edge
            cur, nxt = nxt, cur
            if k < 3:
                return np.empty((0, 2))
            bx0 = math.inf
            by0 = math.inf
            bx1 = -math.inf
            by1 = -math.inf
            for q in range(k):
                bx0 = min(bx0, cur[q, 0])
                by0 = min(by0, cur[q, 1])
                bx1 = max(bx1, cur[q, 0])
                by1 = max(by1, cur[q, 1])
    return cur[:k].copy()


@kernel
def convex_depth(V, px, py):
    r"""Signed distance of ``p`` to the boundary of the convex CCW polygon ``V`` (open):
    :math:`\min_e` of the signed distance to the edge lines, positive inside.  For an
    interior point it is the distance to the boundary (the disc of that radius lies in every
    edge's half-plane); <= 0 when ``p`` is not interior."""
    k = V.shape[0]
    best = math.inf
    for q in range(k):
        ax = V[q, 0]
        ay = V[q, 1]
        dx = V[cyclic(q + 1, k), 0] - ax
        dy = V[cyclic(q + 1, k), 1] - ay
        ln = math.hypot(dx, dy)
        if ln == 0.0:
            continue
        d = (dx * (py - ay) - dy * (px - ax)) / ln
        if d < best:
            best = d
    return best

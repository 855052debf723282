r"""Kernel-centre search of cluster-and-starify: clearance functions and branch and bound.

(About 850 lines, one job: the clearance terms, the branch and bound and the selection rule
share one set of flat tables; split, each part would need the others' internals.)

A cluster's kernel triangle must lie in its admissible kernel :math:`AK` (then no exclusion
point :math:`x\in\{r^0, r^g\}` lies in :math:`SH_K`), preferably inside a member, off a strip
around the segment :math:`l(r^0, r^g)` and on a preferred side of it.  Each selection set is an
intersection of simple regions :math:`R_j`, and its *clearance*

.. math::  F(k) = \min_j f_j(k)

is built from 1-Lipschitz functions :math:`f_j` that equal the distance from :math:`k` to the
complement of :math:`R_j` wherever :math:`k\in R_j` (and are :math:`\le 0` elsewhere), so that
the open disc :math:`B(k, F(k))` lies in the set whenever :math:`F(k) > 0`:

* admissible kernel: :math:`\min_c \operatorname{sd}(k, W_c)`, the signed distance (negative
  inside) to each of the reflected shadow cones (wedges with apex :math:`x` and angles
  :math:`[\theta^-_i + \pi, \theta^+_i + \pi]` for a member spanning
  :math:`[\theta^-_i, \theta^+_i]` seen from :math:`x`, merged into disjoint angular intervals
  per apex), and the signed distance into the search box;
* half-plane :math:`n\cdot(k - q) \ge 0` (unit :math:`n`): :math:`n\cdot(k - q)`;
* strip of half-width :math:`w` about the segment :math:`[a, b]`:
  :math:`\operatorname{dist}(k, [a, b]) - w`;
* convex polygon (the kernel of a single non-convex member): the minimum over its edges of the
  signed distance to the edge's line;
* members: :math:`\max_i \operatorname{sd}_i(k)`, the signed distance into member :math:`i`
  (positive inside), i.e. the clearance of the pieces :math:`R\cap O_i` searched together.

Since :math:`F` is 1-Lipschitz, a square cell with centre :math:`c` and half-side :math:`h` has
:math:`\max_{\text{cell}} F \le F(c) + \sqrt2 h`.  :func:`max_clearance` finds the point of
largest clearance (the centre of the largest inscribed disc, which GEOS's
``maximum_inscribed_circle`` finds for one polygon; here for the whole set, without building
it) by breadth-first branch and bound to a given precision, and :func:`nearest_with_room` the
point nearest a given one among those with clearance at least :math:`d`.  All of it is numba
over flat arrays: no polygon overlay is built.

An evaluation returns an upper bound of :math:`F` that is exact whenever it exceeds
``max(need, 0)`` for the caller's threshold ``need`` (cheap terms first; the member term only
for members whose bounding box holds the point, with the edge loop cut short once below the
threshold): exactly what the pruning needs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from tunnelqp.compilecache import kernel
from tunnelqp.geometry.clip import clip_halfplane, convex_clip, convex_depth
from tunnelqp.geometry.predicates import TWO_PI, cyclic, point_segment_d2
from tunnelqp.geometry.ringops import cone_intervals
from tunnelqp.world.starhull import full_room

__all__ = ["HALF_PLANE", "KERNEL", "MEMBERS", "MIN_ROOM_FRACTION", "STRIP", "STRIP_FRACTION",
           "ClearanceData", "kernel_centre", "select_centre"]

#: Terms of a selection set (bit mask); the admissible kernel and the box are always in.
HALF_PLANE = 1
STRIP = 2
KERNEL = 4
MEMBERS = 8

_SQRT2 = math.sqrt(2.0)
#: Half-width of the strip about l(r0, rg) kept free of reference points, as a fraction of the
#: kernel-triangle side epsilon.
STRIP_FRACTION = 0.1
#: A centre is accepted when its clearance is at least this fraction of :func:`full_room`
#: (room for a quarter of the full triangle).
MIN_ROOM_FRACTION = 0.25
#: Cells kept per level of a branch and bound at most (the most promising ones).
MAX_CELLS = 2048
#: Sine of the largest angle by which a cone is widened for the exclusion margin.
MAX_WIDENING_SIN = math.sin(math.radians(10.0))
#: Edges per chunk of a member ring (bounding boxes for the distance and crossing tests).
CHUNK = 8


# ---------------------------------------------------------------------------------------------
# numba kernels
# ---------------------------------------------------------------------------------------------


@kernel(internal=True)
def _merged_cones(lo, hi, px, py, out, w, gout, gw, margin):
    """Reflected shadow cones of members spanning ``[lo_i, hi_i]`` (unwrapped angles) seen from
    ``(px, py)``, united as intervals on the circle and written as rows
    ``(px, py, uax, uay, ubx, uby, big, margin)`` into ``out[w:]`` (``u_a``, ``u_b``: unit
    vectors of the interval's first and last direction counter-clockwise; ``big`` = 1 when it
    spans more than pi); the gaps between them (the admissible directions) as rows
    ``(px, py, uax, uay, ubx, uby, umx, umy, big)`` into ``gout[gw:]`` (``u_m``: the middle
    direction).  Returns both write positions, ``(-1, gw)`` when the cones cover every
    direction."""
    n = lo.shape[0]
    if n == 0:
        return w, gw
    ok, ms, me, first, k = cone_intervals(lo, hi)
    if not ok:
        return -1, gw
    for q in range(first, k):
        a = ms[q]
        b = me[q]
        out[w, 0] = px
        out[w, 1] = py
        out[w, 2] = math.cos(a)
        out[w, 3] = math.sin(a)
        out[w, 4] = math.cos(b)
        out[w, 5] = math.sin(b)
        out[w, 6] = 1.0 if b - a > math.pi else 0.0
        out[w, 7] = margin
        w += 1
        c = ms[q + 1] if q + 1 < k else ms[first] + TWO_PI  # the gap after this cone
        if c - b > 1e-12:
            gout[gw, 0] = px
            gout[gw, 1] = py
            gout[gw, 2] = math.cos(b)
            gout[gw, 3] = math.sin(b)
            gout[gw, 4] = math.cos(c)
            gout[gw, 5] = math.sin(c)
            gout[gw, 6] = math.cos(0.5 * (b + c))
            gout[gw, 7] = math.sin(0.5 * (b + c))
            gout[gw, 8] = 1.0 if c - b > math.pi else 0.0
            gw += 1
    return w, gw


@kernel(internal=True)
def _ring_distance(x, y, mxy, q0, q1):
    """Distance from (x, y) to the closed ring ``mxy[q0:q1]``."""
    return math.sqrt(_chunk_d2_range(x, y, mxy, q0, q1 - 1))


@kernel(internal=True)
def _chunk_d2_range(x, y, mxy, q0, qend):
    """Squared distance from (x, y) to the edges ``[mxy[q], mxy[q + 1]]``, q0 <= q < qend."""
    d2 = math.inf
    for q in range(q0, qend):
        d2 = min(d2, point_segment_d2(x, y, mxy[q, 0], mxy[q, 1], mxy[q + 1, 0], mxy[q + 1, 1]))
    return d2


@kernel
def _cone_table(ext, X, mxy, moff, margin):
    r"""Merged reflected shadow cones of a cluster seen from each exclusion point ``X[j]``
    (``ext[j]``: the members' unwrapped angular extents seen from it), those of the last point
    (the goal reference :math:`r^g`) widened so that every point within :math:`m` of it is
    excluded too: for the points :math:`x'` of
    :math:`B(x, m)` and :math:`o` of a member at distance :math:`\ge D` from :math:`x`, the
    directions :math:`x' - o` lie within :math:`\arcsin(m/D)` of directions :math:`x - o`, so
    the cone of :math:`x'` lies in the cone of :math:`x` widened by that angle and dilated by
    :math:`m` (the clearance subtracts :math:`m`).  :math:`m` = min(``margin``,
    :data:`MAX_WIDENING_SIN` times the distance from the point to the nearest member), so no
    cone widens by more than :math:`\arcsin` of that; ``margin`` = 0: the exact cones.
    Returns ``(ok, cones, gaps, goff)`` (rows as in :func:`_merged_cones`; the gaps of point
    ``j`` are rows ``goff[j]:goff[j + 1]``); ``ok`` is False when the cones of one point cover
    every direction (empty admissible kernel)."""
    p = ext.shape[0]
    n = ext.shape[1]
    out = np.empty((p * n, 8))
    gout = np.empty((p * n, 9))
    goff = np.zeros(p + 1, dtype=np.int64)
    w = 0
    gw = 0
    lo = np.empty(n)
    hi = np.empty(n)
    D = np.empty(n)
    for j in range(p):
        m = 0.0
        if margin > 0.0 and j == p - 1:
            dmin = math.inf
            for i in range(n):
                D[i] = _ring_distance(X[j, 0], X[j, 1], mxy, moff[i], moff[i + 1])
                dmin = min(dmin, D[i])
            m = min(margin, MAX_WIDENING_SIN * dmin)
        for i in range(n):
            a = math.asin(min(1.0, m / D[i])) if m > 0.0 else 0.0
            lo[i] = ext[j, i, 0] - a
            hi[i] = ext[j, i, 1] + a
        w, gw = _merged_cones(lo, hi, X[j, 0], X[j, 1], out, w, gout, gw, m)
        if w < 0:
            return False, out[:0], gout[:0], goff
        goff[j + 1] = gw
    return True, out[:w], gout[:gw], goff


@kernel(internal=True)
def _ray_dist(vx, vy, ux, uy):
    """Distance from the point ``v`` (relative to the apex) to the ray along the unit ``u``."""
    if vx * ux + vy * uy <= 0.0:
        return math.hypot(vx, vy)
    return abs(ux * vy - uy * vx)


@kernel(internal=True)
def _chunk_d2(x, y, mxy, q0, qend, d2):
    """min(d2, squared distance from (x, y) to the edges q0 .. q0 + CHUNK - 1 (< qend))."""
    return min(d2, _chunk_d2_range(x, y, mxy, q0, min(q0 + CHUNK, qend)))


@kernel
def _eval(x, y, mask, cones, box, hp, seg, kern, mxy, moff, mbb, coff, cbb, need):
    """Clearance :math:`F(x, y)` of the selection set ``mask`` (module docstring): an upper
    bound, exact when it exceeds ``max(need, 0)``."""
    v = min(x - box[0], box[2] - x, y - box[1], box[3] - y)
    if v <= need:
        return v
    if mask & HALF_PLANE:
        v = min(v, hp[2] * (x - hp[0]) + hp[3] * (y - hp[1]))
        if v <= need:
            return v
    if mask & STRIP:
        v = min(v, math.sqrt(point_segment_d2(x, y, seg[0], seg[1], seg[2], seg[3])) - seg[4])
        if v <= need:
            return v
    if mask & KERNEL:
        for e in range(kern.shape[0]):
            v = min(v, kern[e, 2] * (x - kern[e, 0]) + kern[e, 3] * (y - kern[e, 1]))
        if v <= need:
            return v
    for c in range(cones.shape[0]):
        vx = x - cones[c, 0]
        vy = y - cones[c, 1]
        c1 = cones[c, 2] * vy - cones[c, 3] * vx  # cross(u_a, v)
        c2 = vx * cones[c, 5] - vy * cones[c, 4]  # cross(v, u_b)
        if cones[c, 6] == 0.0:
            inside = c1 >= 0.0 and c2 >= 0.0
        else:
            inside = not (c1 < 0.0 and c2 < 0.0)
        # signed distance to the wedge (negative inside: deep inside a cone the bound prunes);
        # the nearest boundary point lies on one of its two rays, inside or out
        d = min(_ray_dist(vx, vy, cones[c, 2], cones[c, 3]),
                _ray_dist(vx, vy, cones[c, 4], cones[c, 5]))
        v = min(v, (-d if inside else d) - cones[c, 7])
        if v <= need:
            return v
    if mask & MEMBERS:
        thr = max(need, 0.0)
        m = -math.inf
        for i in range(moff.shape[0] - 1):
            if x < mbb[i, 0] or x > mbb[i, 2] or y < mbb[i, 1] or y > mbb[i, 3]:
                bx = max(mbb[i, 0] - x, 0.0, x - mbb[i, 2])
                by = max(mbb[i, 1] - y, 0.0, y - mbb[i, 3])
                m = max(m, -math.hypot(bx, by))
                continue
            lim = max(thr, m)
            lim2 = lim * lim
            # first the chunk whose box is nearest: a small d2 early prunes most other chunks
            c0 = coff[i]
            g0 = math.inf
            for ch in range(coff[i], coff[i + 1]):
                gx = max(cbb[ch, 0] - x, 0.0, x - cbb[ch, 2])
                gy = max(cbb[ch, 1] - y, 0.0, y - cbb[ch, 3])
                if gx * gx + gy * gy < g0:
                    g0 = gx * gx + gy * gy
                    c0 = ch
            d2 = _chunk_d2(x, y, mxy, moff[i] + (c0 - coff[i]) * CHUNK, moff[i + 1] - 1, math.inf)
            inside = False
            cut = d2 <= lim2
            if not cut:
                for ch in range(coff[i], coff[i + 1]):
                    # skip a chunk's distances when its box is farther than the nearest edge so
                    # far, and its crossings when it does not span the ordinate y
                    gx = max(cbb[ch, 0] - x, 0.0, x - cbb[ch, 2])
                    gy = max(cbb[ch, 1] - y, 0.0, y - cbb[ch, 3])
                    far = ch == c0 or gx * gx + gy * gy >= d2
                    if far and gy > 0.0:
                        continue
                    q0 = moff[i] + (ch - coff[i]) * CHUNK
                    q1 = min(q0 + CHUNK, moff[i + 1] - 1)
                    for q in range(q0, q1):
                        ax = mxy[q, 0]
                        ay = mxy[q, 1]
                        bx = mxy[q + 1, 0]
                        by = mxy[q + 1, 1]
                        if (ay > y) != (by > y):
                            if x < ax + (y - ay) * (bx - ax) / (by - ay):
                                inside = not inside
                    if not far:
                        d2 = _chunk_d2(x, y, mxy, q0, moff[i + 1] - 1, d2)
                    if d2 <= lim2:  # this member's signed distance is <= lim either way
                        cut = True
                        break
            if cut:
                m = max(m, lim)
            else:
                d = math.sqrt(d2)
                m = max(m, d if inside else -d)
        v = min(v, m)
    return v


@kernel(internal=True)
def _split_cells(cx, cy, keep, h):
    """Centres of the four children, of half-side ``h``, of each kept cell."""
    k = keep.shape[0]
    nx = np.empty(4 * k)
    ny = np.empty(4 * k)
    for q in range(k):
        i = keep[q]
        for c in range(4):
            nx[4 * q + c] = cx[i] + (h if c & 1 else -h)
            ny[4 * q + c] = cy[i] + (h if c & 2 else -h)
    return nx, ny


@kernel
def _max_clearance(x0, y0, x1, y1, prec, mask, cones, box, hp, seg, kern, mxy, moff, mbb, coff,
                   cbb, x_init, y_init):
    """Point of largest clearance in the square over ``[x0, x1] x [y0, y1]``, within ``prec``
    of the optimum: ``(found, x, y, F)``; ``found`` False when no point has ``F > 0``."""
    h = 0.5 * max(x1 - x0, y1 - y0, 1e-12)
    cx = np.array([0.5 * (x0 + x1)])
    cy = np.array([0.5 * (y0 + y1)])
    best = 0.0
    bx = math.nan
    by = math.nan
    found = False
    if x_init == x_init:  # a first guess (e.g. the best member centroid) for earlier pruning
        v = _eval(x_init, y_init, mask, cones, box, hp, seg, kern, mxy, moff, mbb, coff, cbb, 0.0)
        if v > 0.0:
            best = v
            bx = x_init
            by = y_init
            found = True
    hmin = 1e-9 * (1.0 + abs(x0) + abs(y0) + abs(x1) + abs(y1))
    while cx.shape[0] > 0:
        n = cx.shape[0]
        val = np.empty(n)
        for i in range(n):
            need = min(best, best + prec - _SQRT2 * h)
            v = _eval(cx[i], cy[i], mask, cones, box, hp, seg, kern, mxy, moff, mbb, coff, cbb,
                      need)
            val[i] = v
            if v > best:
                best = v
                bx = cx[i]
                by = cy[i]
                found = True
        if h <= hmin:
            break
        keep = np.flatnonzero(val + _SQRT2 * h > best + prec)
        if keep.shape[0] == 0:
            break
        if keep.shape[0] > MAX_CELLS:
            keep = keep[np.argsort(-val[keep])[:MAX_CELLS]]
        h *= 0.5
        cx, cy = _split_cells(cx, cy, keep, h)
    return found, bx, by, best


@kernel
def _nearest_with_room(px, py, dmin, x0, y0, x1, y1, tol, mask, cones, box, hp, seg, kern, mxy,
                       moff, mbb, coff, cbb):
    """Point nearest ``(px, py)`` (within ``tol``) among the cell centres of the square over
    ``[x0, x1] x [y0, y1]`` with clearance ``>= dmin > 0``: ``(found, x, y, F)``."""
    h = 0.5 * max(x1 - x0, y1 - y0, 1e-12)
    cx = np.array([0.5 * (x0 + x1)])
    cy = np.array([0.5 * (y0 + y1)])
    best_d = math.inf
    bx = math.nan
    by = math.nan
    bf = 0.0
    found = False
    while cx.shape[0] > 0:
        n = cx.shape[0]
        lb = np.full(n, math.inf)
        for i in range(n):
            gx = max(abs(cx[i] - px) - h, 0.0)
            gy = max(abs(cy[i] - py) - h, 0.0)
            low = math.hypot(gx, gy)
            if low >= best_d:
                continue
            need = dmin - _SQRT2 * h
            v = _eval(cx[i], cy[i], mask, cones, box, hp, seg, kern, mxy, moff, mbb, coff, cbb,
                      need)
            if v <= need:
                continue
            if v >= dmin:
                d = math.hypot(cx[i] - px, cy[i] - py)
                if d < best_d:
                    best_d = d
                    bx = cx[i]
                    by = cy[i]
                    bf = v
                    found = True
            lb[i] = low
        if h <= 0.5 * tol:
            break
        keep = np.flatnonzero(lb < best_d)
        if keep.shape[0] == 0:
            break
        if keep.shape[0] > MAX_CELLS:
            keep = keep[np.argsort(lb[keep])[:MAX_CELLS]]
        h *= 0.5
        cx, cy = _split_cells(cx, cy, keep, h)
    return found, bx, by, bf


@kernel
def _centroid_clearances(cen, mask, cones, box, hp, seg, kern, mxy, moff, mbb, coff, cbb):
    """Clearance of each member's centroid ``cen[i]`` (``-inf`` when it is not strictly inside
    its own member)."""
    m = moff.shape[0] - 1
    val = np.full(m, -math.inf)
    one = np.empty(2, dtype=np.int64)
    onec = np.empty(2, dtype=np.int64)
    for i in range(m):
        one[0] = moff[i]
        one[1] = moff[i + 1]
        onec[0] = coff[i]
        onec[1] = coff[i + 1]
        own = _eval(cen[i, 0], cen[i, 1], MEMBERS, cones[:0], box, hp, seg, kern, mxy, one,
                    mbb[i:i + 1], onec, cbb, 0.0)
        if own > 0.0:
            val[i] = _eval(cen[i, 0], cen[i, 1], mask, cones, box, hp, seg, kern, mxy, moff, mbb,
                           coff, cbb, 0.0)
    return val


@kernel
def _area(P, n):
    a2 = 0.0
    for k in range(n):
        a2 += P[k, 0] * P[cyclic(k + 1, n), 1] - P[cyclic(k + 1, n), 0] * P[k, 1]
    return 0.5 * a2


@kernel(internal=True)
def _half_wedges(gaps, g0, g1, out):
    """The gaps ``g0:g1`` as convex wedges (a gap spanning more than pi is split at its middle
    direction) into rows ``(px, py, uax, uay, ubx, uby)`` of ``out``; returns their number."""
    k = 0
    for g in range(g0, g1):
        out[k, 0] = gaps[g, 0]
        out[k, 1] = gaps[g, 1]
        out[k, 2] = gaps[g, 2]
        out[k, 3] = gaps[g, 3]
        if gaps[g, 8] == 0.0:
            out[k, 4] = gaps[g, 4]
            out[k, 5] = gaps[g, 5]
            k += 1
            continue
        out[k, 4] = gaps[g, 6]
        out[k, 5] = gaps[g, 7]
        k += 1
        out[k, 0] = gaps[g, 0]
        out[k, 1] = gaps[g, 1]
        out[k, 2] = gaps[g, 6]
        out[k, 3] = gaps[g, 7]
        out[k, 4] = gaps[g, 4]
        out[k, 5] = gaps[g, 5]
        k += 1
    return k


@kernel(internal=True)
def _clip_wedge(src, n, dst, wd):
    """``src[:n]`` clipped to the convex wedge ``wd = (px, py, uax, uay, ubx, uby)`` (left of
    ``u_a``, right of ``u_b``) into ``dst``, through ``src``'s storage as scratch."""
    tmp = np.empty((2 * n + 4, 2))
    m = clip_halfplane(src, n, tmp, wd[0], wd[1], -wd[3], wd[2])
    if m < 3:
        return 0
    return clip_halfplane(tmp, m, dst, wd[0], wd[1], wd[5], -wd[4])


@kernel
def piece_areas(mxy, moff, hp, use_hp, gaps, goff):
    r"""Area of each member's piece :math:`O_i\cap H\cap AK` (the strip ignored), exactly:
    per exclusion point the admissible directions are disjoint gap wedges, so :math:`AK` is the
    disjoint union of the intersections of one (convex half of a) gap of :math:`r^0` with one
    of :math:`r^g`, and each term is a polygon clipped by four half-planes."""
    m = moff.shape[0] - 1
    out = np.zeros(m)
    W0 = np.empty((2 * (goff[1] - goff[0]) + 1, 6))
    na0 = _half_wedges(gaps, goff[0], goff[1], W0)
    two = goff.shape[0] > 2
    W1 = np.empty((2 * (goff[2] - goff[1]) + 1 if two else 1, 6))
    na1 = _half_wedges(gaps, goff[1], goff[2], W1) if two else 0
    for i in range(m):
        n = moff[i + 1] - moff[i] - 1
        cap = 4 * n + 32
        P = np.empty((n, 2))
        for k in range(n):
            P[k, 0] = mxy[moff[i] + k, 0]
            P[k, 1] = mxy[moff[i] + k, 1]
        A = np.empty((cap, 2))
        if use_hp:
            na = clip_halfplane(P, n, A, hp[0], hp[1], hp[2], hp[3])
        else:
            for k in range(n):  # (a loop: no slice-assignment machinery to compile)
                A[k, 0] = P[k, 0]
                A[k, 1] = P[k, 1]
            na = n
        if na < 3:
            continue
        B = np.empty((cap, 2))
        C = np.empty((cap, 2))
        tot = 0.0
        for a in range(na0):
            nb = _clip_wedge(A, na, B, W0[a])
            if nb < 3:
                continue
            if not two:
                tot += _area(B, nb)
                continue
            for b in range(na1):
                nc = _clip_wedge(B, nb, C, W1[b])
                if nc >= 3:
                    tot += _area(C, nc)
        out[i] = tot
    return out


@kernel
def _tables(mxy, moff, kv):
    """Members' bounds (m, 4), their chunks of :data:`CHUNK` edges (offsets per member and
    bounds), their area centroids (m, 2), and the edges ``(ax, ay, nx, ny)`` (inward unit
    normals) of the convex CCW polygon ``kv`` (open vertex list; empty: none)."""
    m = moff.shape[0] - 1
    mbb = np.empty((m, 4))
    coff = np.zeros(m + 1, dtype=np.int64)
    for i in range(m):
        ne = moff[i + 1] - moff[i] - 1
        coff[i + 1] = coff[i] + (ne + CHUNK - 1) // CHUNK
    cbb = np.empty((coff[m], 4))
    cen = np.empty((m, 2))
    for i in range(m):
        a2 = 0.0
        sx = 0.0
        sy = 0.0
        ox = mxy[moff[i], 0]
        oy = mxy[moff[i], 1]
        for q in range(moff[i], moff[i + 1] - 1):
            ax = mxy[q, 0] - ox
            ay = mxy[q, 1] - oy
            bx = mxy[q + 1, 0] - ox
            by = mxy[q + 1, 1] - oy
            cr = ax * by - bx * ay
            a2 += cr
            sx += (ax + bx) * cr
            sy += (ay + by) * cr
        cen[i, 0] = ox + sx / (3.0 * a2) if a2 > 0.0 else ox
        cen[i, 1] = oy + sy / (3.0 * a2) if a2 > 0.0 else oy
        mbb[i, 0] = math.inf
        mbb[i, 1] = math.inf
        mbb[i, 2] = -math.inf
        mbb[i, 3] = -math.inf
        for ch in range(coff[i], coff[i + 1]):
            q0 = moff[i] + (ch - coff[i]) * CHUNK
            q1 = min(q0 + CHUNK, moff[i + 1] - 1)
            x0 = math.inf
            y0 = math.inf
            x1 = -math.inf
            y1 = -math.inf
            for q in range(q0, q1 + 1):  # the chunk's edges' end points
                x0 = min(x0, mxy[q, 0])
                y0 = min(y0, mxy[q, 1])
                x1 = max(x1, mxy[q, 0])
                y1 = max(y1, mxy[q, 1])
            cbb[ch, 0] = x0
            cbb[ch, 1] = y0
            cbb[ch, 2] = x1
            cbb[ch, 3] = y1
            mbb[i, 0] = min(mbb[i, 0], x0)
            mbb[i, 1] = min(mbb[i, 1], y0)
            mbb[i, 2] = max(mbb[i, 2], x1)
            mbb[i, 3] = max(mbb[i, 3], y1)
    nk = kv.shape[0]
    kern = np.empty((nk if nk >= 3 else 0, 4))
    w = 0
    if nk >= 3:
        for e in range(nk):
            ax = kv[e, 0]
            ay = kv[e, 1]
            dx = kv[cyclic(e + 1, nk), 0] - ax
            dy = kv[cyclic(e + 1, nk), 1] - ay
            ln = math.hypot(dx, dy)
            if ln > 0.0:
                kern[w, 0] = ax
                kern[w, 1] = ay
                kern[w, 2] = -dy / ln
                kern[w, 3] = dx / ln
                w += 1
    return mbb, coff, cbb, kern[:w], cen


@kernel
def kernel_centre(kxy, koff, px, py, has_prev, d_full):
    r"""Centre in the common kernel :math:`\bigcap_i \ker O_i` (the convex polygons of
    :func:`convex_clip`) by the rules of :func:`_common_kernel_star`.

    Returns (code, x, y): code 1 = the previous centre ``p`` (``has_prev``), at distance
    >= ``d_full`` from the common kernel's boundary; 2 = the common kernel's area centroid, at
    distance >= ``d_full / 4``; 0 = neither (or the common kernel is empty).
    """
    V = convex_clip(kxy, koff)
    k = V.shape[0]
    if k < 3:
        return 0, 0.0, 0.0
    if has_prev and convex_depth(V, px, py) >= d_full:
        return 1, px, py
    # area centroid (shoelace about the first vertex)
    x0 = V[0, 0]
    y0 = V[0, 1]
    a2 = 0.0
    sx = 0.0
    sy = 0.0
    for q in range(1, k - 1):
        ux = V[q, 0] - x0
        uy = V[q, 1] - y0
        vx = V[q + 1, 0] - x0
        vy = V[q + 1, 1] - y0
        c = ux * vy - uy * vx
        a2 += c
        sx += c * (ux + vx)
        sy += c * (uy + vy)
    if not a2 > 0.0:
        return 0, 0.0, 0.0
    cx = x0 + sx / (3.0 * a2)
    cy = y0 + sy / (3.0 * a2)
    d = convex_depth(V, cx, cy)
    if d > 0.0 and d >= MIN_ROOM_FRACTION * d_full:
        return 2, cx, cy
    return 0, 0.0, 0.0


# ---------------------------------------------------------------------------------------------
# Python side
# ---------------------------------------------------------------------------------------------

_NO_KERNEL = np.zeros((0, 2))


@dataclass(frozen=True, eq=False)
class ClearanceData:
    """The regions of one cluster's selection sets as flat arrays (see the module docstring).

    Attributes
    ----------
    cones : ndarray (c, 8)
        Merged reflected shadow cones (apex, first and last unit direction, span > pi flag,
        margin subtracted from the distance).
    box : ndarray (4,)
        Search box (xmin, ymin, xmax, ymax).
    half_plane : ndarray (4,)
        ``(qx, qy, nx, ny)``: the preferred side ``n . (k - q) >= 0`` (zeros: none).
    seg : ndarray (5,)
        Strip ``(ax, ay, bx, by, w)``: points within ``w`` of the segment [a, b] are excluded.
    kern : ndarray (e, 4)
        Edges ``(ax, ay, nx, ny)`` of a convex polygon (inward unit normals); may be empty.
    mxy, moff, mbb, coff, cbb : ndarray
        Members' closed CCW rings (flat, with offsets), their bounds (m, 4), and their chunks
        of edges (offsets per member, bounds).
    cen : ndarray (m, 2)
        Members' area centroids.
    gaps, goff : ndarray
        Admissible directions per exclusion point (rows ``goff[j]:goff[j + 1]``), as wedges
        ``(px, py, u_start, u_end, u_mid, big)``.
    """

    cones: np.ndarray
    box: np.ndarray
    half_plane: np.ndarray
    seg: np.ndarray
    kern: np.ndarray
    mxy: np.ndarray
    moff: np.ndarray
    mbb: np.ndarray
    coff: np.ndarray
    cbb: np.ndarray
    cen: np.ndarray
    gaps: np.ndarray
    goff: np.ndarray

    @staticmethod
    def build(ext: np.ndarray, X: np.ndarray, box: np.ndarray, half_plane: np.ndarray | None,
              seg: np.ndarray, kernel_vertices: np.ndarray | None, mxy: np.ndarray,
              moff: np.ndarray, margin: float = 0.0) -> ClearanceData | None:
        """From the members' angular extents ``ext`` (p, n, 2) seen from the exclusion points
        ``X`` (p, 2) (float64, C-contiguous); None when the admissible kernel is empty (the
        cones of one point cover every direction).  ``box`` (4,), ``half_plane`` (4,) or None,
        ``seg`` (5,) as the attributes; ``kernel_vertices``: CCW vertices of a convex polygon,
        or None; ``mxy``/``moff``: the members' closed CCW rings (float64 / int64);
        ``margin``: keep the discs of that radius about the exclusion points out of the star
        hull too (see :func:`_cone_table`)."""
        ok, cones, gaps, goff = _cone_table(ext, X, mxy, moff, float(margin))
        if not ok:
            return None
        mbb, coff, cbb, kern, cen = _tables(mxy, moff, _NO_KERNEL if kernel_vertices is None
                                            else kernel_vertices)
        return ClearanceData(cones, box, _NO_HALF_PLANE if half_plane is None else half_plane,
                             seg, kern, mxy, moff, mbb, coff, cbb, cen, gaps, goff)

    def _args(self):
        return (self.cones, self.box, self.half_plane, self.seg, self.kern, self.mxy, self.moff,
                self.mbb, self.coff, self.cbb)

    def _domain(self, mask: int) -> tuple[float, float, float, float]:
        if mask & KERNEL and len(self.kern):
            k = self.kern
            return (float(k[:, 0].min()), float(k[:, 1].min()), float(k[:, 0].max()),
                    float(k[:, 1].max()))
        if mask & MEMBERS:
            b = self.mbb
            return (float(b[:, 0].min()), float(b[:, 1].min()), float(b[:, 2].max()),
                    float(b[:, 3].max()))
        b = self.box
        return float(b[0]), float(b[1]), float(b[2]), float(b[3])

    def value(self, point, mask: int) -> float:
        """Clearance of ``point`` in the selection set ``mask`` (exact when positive)."""
        return float(_eval(float(point[0]), float(point[1]), mask, *self._args(), 0.0))

    def max_clearance(self, mask: int, prec: float, guess=None, member: int | None = None
                      ) -> tuple[np.ndarray, float] | None:
        """Point of largest clearance (within ``prec``) and its clearance; None when no point
        was found with clearance > 0, which (the search prunes at ``prec``) happens when the
        set has no point of clearance above ``prec``.  ``guess``: a point tried first (prunes
        earlier); ``member``: with :data:`MEMBERS`, search the piece inside that member
        only."""
        gx, gy = (math.nan, math.nan) if guess is None else (float(guess[0]), float(guess[1]))
        args = self._args()
        dom = self._domain(mask)
        if member is not None and mask & MEMBERS:
            i = int(member)
            moff = np.array([self.moff[i], self.moff[i + 1]], dtype=np.int64)
            coff = np.array([self.coff[i], self.coff[i + 1]], dtype=np.int64)
            args = (*args[:6], moff, self.mbb[i:i + 1], coff, self.cbb)
            if not (mask & KERNEL and len(self.kern)):
                b = self.mbb[i]
                dom = (float(b[0]), float(b[1]), float(b[2]), float(b[3]))
        found, x, y, f = _max_clearance(*dom, float(prec), mask, *args, gx, gy)
        return (np.array([x, y]), float(f)) if found else None

    def piece_maxima(self, mask: int, prec: float, fine: float, dmin: float, k: int = 1
                     ) -> list[tuple[np.ndarray, float]]:
        """:meth:`max_clearance` in the ``k`` largest nonempty member pieces: members by
        decreasing piece area (:func:`piece_areas`; the strip is ignored), those whose piece
        has an interior point; each search refined to precision ``fine`` when its clearance is
        below ``dmin`` or nothing was found at precision ``prec``."""
        areas = piece_areas(self.mxy, self.moff, self.half_plane, bool(mask & HALF_PLANE),
                             self.gaps, self.goff)
        out = []
        for i in np.argsort(-areas, kind="stable").tolist():
            if areas[i] <= 0.0 or len(out) >= k:
                break
            got = self.max_clearance(mask, prec, self.cen[i], member=i)
            if got is None or got[1] < dmin:
                got = self.max_clearance(mask, fine, self.cen[i] if got is None else got[0],
                                         member=i) or got
            if got is not None:
                out.append(got)
        return out

    def nearest_with_room(self, point, mask: int, dmin: float, tol: float
                          ) -> tuple[np.ndarray, float] | None:
        """Point (within ``tol``) nearest ``point`` whose clearance is at least ``dmin``."""
        found, x, y, f = _nearest_with_room(float(point[0]), float(point[1]), float(dmin),
                                            *self._domain(mask), float(tol), mask, *self._args())
        return (np.array([x, y]), float(f)) if found else None

    def best_centroid(self, mask: int) -> tuple[np.ndarray, float] | None:
        """The member centroid (strictly inside its member) of largest clearance."""
        val = _centroid_clearances(self.cen, mask, *self._args())
        if len(val) == 0:
            return None
        k = int(np.argmax(val))
        return (self.cen[k].copy(), float(val[k])) if val[k] > 0 else None


_NO_HALF_PLANE = np.zeros(4)


def selection_sets(side: int, has_kernel: bool) -> list[tuple[int, bool]]:
    """Selection sets in order of preference, as (term mask, avoids the strip): on the
    preferred side (when ``side != 0``) inside the single member's kernel, inside the members,
    anywhere; then on either side minus the strip the same three; then without the strip,
    inside the members and anywhere."""
    out: list[tuple[int, bool]] = []
    if side != 0:
        if has_kernel:
            out.append((HALF_PLANE | KERNEL, True))
        out += [(HALF_PLANE | MEMBERS, True), (HALF_PLANE, True)]
    if has_kernel:
        out.append((KERNEL | STRIP, True))
    out += [(MEMBERS | STRIP, True), (STRIP, True), (MEMBERS, False), (0, False)]
    return out


def select_centre(data: ClearanceData, *, side: int, has_kernel: bool, prev_xr, epsilon: float,
                  member_shortcut: bool, on_segment: Callable[[np.ndarray, float], bool],
                  jitter: Callable[[], float],
                  rank: Callable[[list], int] | None = None) -> tuple[np.ndarray, float] | None:
    r"""Kernel-triangle centre and its clearance :math:`d` (the triangle fits in
    :math:`B(x_r, d)`), or None when no selection set has an interior point.

    ``d_full`` :math:`=\varepsilon/(0.9\sqrt3)` is the clearance the full triangle of side
    :math:`\varepsilon` needs.  With ``member_shortcut`` (no previous centre, no side rule, not
    a single non-convex member) a member centroid with room for the full triangle is taken
    first.  Then, per selection set in the order of :func:`selection_sets`: the previous centre
    when it has room for the full triangle; else the point nearest it with that room; else the
    point of largest clearance (precision ``d_full/2``, refined to ``0.02 epsilon`` when
    below ``d_full``), accepted when it has room for a quarter of the triangle (a centre on
    the segment, possible only in the sets that do not avoid the strip, is moved by
    ``jitter()`` by half its clearance).  Otherwise the best point seen, if any.
    """
    d_full = full_room(epsilon)
    tol = 0.02 * epsilon
    if member_shortcut:
        got = data.best_centroid(MEMBERS | STRIP)
        if got is not None and got[1] >= d_full:
            return got
    best: tuple[np.ndarray, float] | None = None
    prev = None if prev_xr is None else np.asarray(prev_xr, dtype=float)
    for mask, stripped in selection_sets(side, has_kernel):
        dprev = -1.0
        if prev is not None:
            fp = data.value(prev, mask)
            if fp >= d_full:
                return prev.copy(), fp
            if fp > 0:
                dprev = fp
            near = data.nearest_with_room(prev, mask, d_full, tol)
            if near is not None:
                return near
        if mask & MEMBERS:  # in the largest piece, as GEOS's inscribed circle of it did
            cands = data.piece_maxima(mask, 0.5 * d_full, tol, d_full,
                                      2 if rank is not None and prev is None else 1)
            got = cands[0] if cands else None
            good = [cd for cd in cands if cd[1] >= MIN_ROOM_FRACTION * d_full]
            if len(good) > 1:
                got = good[rank(good)]
        else:
            got = data.max_clearance(mask, 0.5 * d_full)
            if got is None or got[1] < d_full:
                got = data.max_clearance(mask, tol, None if got is None else got[0]) or got
        if got is None:
            continue
        c, d = got
        if not stripped and on_segment(c, d):
            ang = jitter()
            c = c + 0.5 * d * np.array([math.cos(ang), math.sin(ang)])
            d = 0.5 * d
        if dprev >= 0.5 * d and dprev > 0:
            return prev.copy(), dprev
        if d >= MIN_ROOM_FRACTION * d_full:
            return c, d
        if d > 0 and (best is None or d > best[1]):
            best = (c, d)
    return best

r"""Radial envelope: the union of sets starshaped about a common point, as one radial graph.

Seen from a common kernel point :math:`c`, each star hull is a radial graph
:math:`\theta\mapsto r_i(\theta)`; their union is the graph of :math:`\max_i r_i`
(:func:`radial_envelope`, merging the rings by pseudo-angle).  :func:`star_union` builds the
star obstacle of a cluster whose members share a kernel this way, without a polygon overlay;
:func:`parts_star_union` does it for the parts' common kernel point and checks the result
with :func:`tunnelqp.geometry.predicates.radial_ring_ok`.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from tunnelqp.compilecache import kernel
from tunnelqp.geometry.predicates import (
    cyclic,
    inside_ring,
    on_ring,
    pseudo_angle,
    radial_ring_ok,
    ray_hit,
    same_point,
)
from tunnelqp.world.starhull import (
    hull_pieces,
    is_strictly_starshaped,
    largest_polygon,
    star_hull_rings,
)


@kernel(internal=True)
def _append_vertex(out, tout, w, w0, x, y, th):
    """Write the vertex (x, y) at pseudo-angle ``th`` at ``out[w]`` unless it equals the last
    one written since ``w0``; returns the new fill."""
    if w > w0 and same_point(out[w - 1, 0], out[w - 1, 1], x, y):
        return w
    out[w, 0] = x
    out[w, 1] = y
    tout[w] = th
    return w + 1


@kernel(internal=True)
def _merge_radial(A, tA, B, tB, cx, cy, out, tout, w):
    r"""Upper envelope about ``c`` of two closed radial polygons (vertices sorted by angle
    ``tA``/``tB``, given as :func:`pseudo_angle` values, not closed): the boundary of
    :math:`A\cup B`, written into ``out[w:]`` with angles ``tout[w:]``; returns the new write
    position.

    At each breakpoint (a vertex of either polygon) the farther of the two is kept; a vertex of
    the nearer one is dropped (it lies inside); when the farther one changes between two
    breakpoints, the crossing of the two current edges is inserted.  Exact for polygons.
    """
    na = A.shape[0]
    nb = B.shape[0]
    i = 0
    j = 0
    w0 = w
    prev_s = 0
    first_s = 0
    ia_prev = na - 1
    ib_prev = nb - 1
    started = False
    for _ in range(na + nb + 1):
        if i < na and (j >= nb or tA[i] <= tB[j]):
            th = tA[i]
            fromA = True
        elif j < nb:
            th = tB[j]
            fromA = False
        else:  # wrap-around interval: compare at the first breakpoint again
            th = 1e300
            fromA = True
        if th < 1e300:
            if fromA:  # ray direction: towards the breakpoint vertex (unnormalised)
                ux = A[i, 0] - cx
                uy = A[i, 1] - cy
            else:
                ux = B[j, 0] - cx
                uy = B[j, 1] - cy
            if fromA:
                pax = A[i, 0]
                pay = A[i, 1]
                jm = cyclic(j - 1, nb)
                jj = cyclic(j, nb)
                pbx, pby = ray_hit(cx, cy, ux, uy, B[jm, 0], B[jm, 1], B[jj, 0], B[jj, 1])
            else:
                pbx = B[j, 0]
                pby = B[j, 1]
                im = cyclic(i - 1, na)
                ii = cyclic(i, na)
                pax, pay = ray_hit(cx, cy, ux, uy, A[im, 0], A[im, 1], A[ii, 0], A[ii, 1])
            # radii compared squared: ra - rb > 1e-12 (ra + rb) iff
            # ra^2 - rb^2 > 1e-12 (ra + rb)^2 = 1e-12 (ra^2 + rb^2 + 2 sqrt(ra^2 rb^2))
            ra2 = (pax - cx) * (pax - cx) + (pay - cy) * (pay - cy)
            rb2 = (pbx - cx) * (pbx - cx) + (pby - cy) * (pby - cy)
            # (beyond 2.5e-12 (ra^2 + rb^2), above that tolerance with its rounding, the sign
            # is the same without the square root)
            d2 = ra2 - rb2
            far = 2.5e-12 * (ra2 + rb2)
            if d2 > far:
                s = 1
            elif -d2 > far:
                s = -1
            else:
                tol = 1e-12 * (ra2 + rb2 + 2.0 * math.sqrt(ra2 * rb2))
                s = 1 if ra2 - rb2 > tol else (-1 if rb2 - ra2 > tol else 0)
        else:
            s = first_s
        if started and prev_s * s < 0:
            # the farther polygon changes inside the interval: add the edges' crossing
            ia1 = cyclic(ia_prev + 1, na)
            ib1 = cyclic(ib_prev + 1, nb)
            a0x = A[ia_prev, 0]
            a0y = A[ia_prev, 1]
            a1x = A[ia1, 0]
            a1y = A[ia1, 1]
            b0x = B[ib_prev, 0]
            b0y = B[ib_prev, 1]
            b1x = B[ib1, 0]
            b1y = B[ib1, 1]
            dax = a1x - a0x
            day = a1y - a0y
            dbx = b1x - b0x
            dby = b1y - b0y
            den = dax * dby - day * dbx
            if den != 0.0:
                tt = ((b0x - a0x) * dby - (b0y - a0y) * dbx) / den
                out[w, 0] = a0x + tt * dax
                out[w, 1] = a0y + tt * day
                tout[w] = pseudo_angle(out[w, 0] - cx, out[w, 1] - cy)
                w += 1
        if th >= 1e300:
            break
        if not started:
            first_s = s
            started = True
        # a vertex equal to the last one written (both polygons' copy of a shared vertex,
        # e.g. a kernel point) is written once
        if fromA:
            if s >= 0:
                w = _append_vertex(out, tout, w, w0, A[i, 0], A[i, 1], th)
            ia_prev = i
            i += 1
        else:
            if s <= 0:
                w = _append_vertex(out, tout, w, w0, B[j, 0], B[j, 1], th)
            ib_prev = j
            j += 1
        if s != 0:
            prev_s = s
    # the wrap-around crossing may have an angle below the first one: keep the run sorted
    if w - w0 > 1 and tout[w - 1] < tout[w - 2]:
        x = out[w - 1, 0]
        y = out[w - 1, 1]
        t = tout[w - 1]
        k = w - 1
        while k > w0 and tout[k - 1] > t:
            out[k, 0] = out[k - 1, 0]
            out[k, 1] = out[k - 1, 1]
            tout[k] = tout[k - 1]
            k -= 1
        out[k, 0] = x
        out[k, 1] = y
        tout[k] = t
    return w


@kernel
def radial_envelope(xy, offsets, cx, cy):
    r"""Boundary of the union of closed CCW convex rings that all contain ``c`` in their
    interior, as one radial polygon about ``c`` (vertices (n, 2) by increasing angle, open).

    Each ring is rotated to start at its smallest angle; the rings are then merged pairwise
    (:func:`_merge_radial`) in a balanced tree: :math:`O(V\log n)` for V vertices, n rings.
    """
    n = offsets.shape[0] - 1
    m_tot = 0
    for r in range(n):
        m_tot += offsets[r + 1] - offsets[r] - 1
    cur = np.empty((m_tot, 2))
    tcur = np.empty(m_tot)
    coff = np.zeros(n + 1, dtype=np.int64)
    w = 0
    tring = np.empty(m_tot)
    for r in range(n):
        s = offsets[r]
        m = offsets[r + 1] - s - 1
        k0 = 0
        tmin = 1e300
        for q in range(m):  # one pseudo-angle per vertex
            t = pseudo_angle(xy[s + q, 0] - cx, xy[s + q, 1] - cy)
            tring[q] = t
            if t < tmin:
                tmin = t
                k0 = q
        for q in range(m):
            qq = cyclic(k0 + q, m)
            cur[w, 0] = xy[s + qq, 0]
            cur[w, 1] = xy[s + qq, 1]
            tcur[w] = tring[qq]
            w += 1
        coff[r + 1] = w
    cnt = n
    while cnt > 1:
        tot = coff[cnt]
        nxt = np.empty((2 * tot + 2 * cnt, 2))
        tnxt = np.empty(2 * tot + 2 * cnt)
        noff = np.zeros((cnt + 1) // 2 + 1, dtype=np.int64)
        w = 0
        k = 0
        for r in range(0, cnt - 1, 2):
            a0 = coff[r]
            a1 = coff[r + 1]
            b1 = coff[r + 2]
            w = _merge_radial(cur[a0:a1], tcur[a0:a1], cur[a1:b1], tcur[a1:b1], cx, cy,
                              nxt, tnxt, w)
            k += 1
            noff[k] = w
        if cnt % 2 == 1:
            a0 = coff[cnt - 1]
            a1 = coff[cnt]
            for q in range(a0, a1):
                nxt[w, 0] = cur[q, 0]
                nxt[w, 1] = cur[q, 1]
                tnxt[w] = tcur[q]
                w += 1
            k += 1
            noff[k] = w
        cur = nxt
        tcur = tnxt
        coff = noff
        cnt = k
    # drop near-duplicate consecutive vertices (crossings at breakpoints)
    m = coff[1]
    res = np.empty((m, 2))
    k = 0
    for q in range(m):
        if k > 0 and abs(cur[q, 0] - res[k - 1, 0]) + abs(cur[q, 1] - res[k - 1, 1]) <= 1e-12 * (
                1.0 + abs(cur[q, 0]) + abs(cur[q, 1])):
            continue
        res[k, 0] = cur[q, 0]
        res[k, 1] = cur[q, 1]
        k += 1
    if k > 1 and abs(res[0, 0] - res[k - 1, 0]) + abs(res[0, 1] - res[k - 1, 1]) <= 1e-12 * (
            1.0 + abs(res[0, 0]) + abs(res[0, 1])):
        k -= 1
    return res[:k].copy()


def star_union(polys: np.ndarray, xy: np.ndarray, offsets: np.ndarray, convex: np.ndarray,
                K: np.ndarray, xr: np.ndarray) -> shapely.Polygon | None:
    r""":math:`SH_K(\bigcup_i P_i)` as a polygon strictly starshaped w.r.t. ``xr`` (None if
    numerically degenerate).

    Every piece :math:`\mathrm{conv}(K\cup e)` (all edges of non-convex members) or
    :math:`\mathrm{conv}(K\cup P_i)` (convex members) contains :math:`\mathrm{conv}(K)\ni x_r`,
    so their union is the upper envelope of their radial functions about :math:`x_r`, computed
    exactly in :func:`radial_envelope` (no polygon overlay).  If the result fails the
    radial-graph check, GEOS ``union_all`` of the pieces is used instead.
    """
    ok, ring = star_union_ring(xy, offsets, convex, np.ascontiguousarray(K, dtype=float),
                                float(xr[0]), float(xr[1]))
    if ok:  # = shapely.Polygon(ring), built the cheapest way
        return shapely.from_ragged_array(shapely.GeometryType.POLYGON, ring,
                                         (np.array([0, len(ring)]), np.array([0, 1])))[0]
    if len(ring) >= 4:
        star = shapely.Polygon(ring)
        if is_strictly_starshaped(star, xr):
            return star
    pieces = hull_pieces(polys, xy, offsets, convex, K)
    g = pieces[0] if len(pieces) == 1 else shapely.union_all(pieces)
    return clean_star(g, xr)


@kernel(internal=True)
def _closed(env):
    """The ring ``env`` (k, 2) closed: a (k + 1, 2) copy whose last row repeats the first
    (written by loops: no slice-assignment machinery to compile)."""
    k = env.shape[0]
    ring = np.empty((k + 1, 2))
    for q in range(k + 1):
        ring[q, 0] = env[q % k, 0]
        ring[q, 1] = env[q % k, 1]
    return ring


@kernel
def star_union_ring(xy, offsets, convex, K, cx, cy):
    r"""The radial envelope about :math:`c = x_r` of the hull pieces of
    :math:`SH_K(\bigcup_i P_i)` (:func:`star_hull_rings` with all edges, then
    :func:`radial_envelope`) as a closed ring, and whether it passes the radial check
    :func:`tunnelqp.field.radial_ring_ok` (then it is counter-clockwise and strictly
    starshaped w.r.t. c).  One call for the whole cluster."""
    ring_xy, roff = star_hull_rings(xy, offsets, convex, K, True)
    env = radial_envelope(ring_xy, roff, cx, cy)
    k = env.shape[0]
    if k < 3:
        return False, np.empty((0, 2))
    ring = _closed(env)
    return radial_ring_ok(ring, 0, k, 1, cx, cy, 0.0), ring


def clean_star(g, xr: np.ndarray) -> shapely.Polygon | None:
    """Largest part, holes filled, repeated vertices removed, CCW; None unless strictly
    starshaped w.r.t. ``xr`` (radial-graph check of :func:`is_strictly_starshaped`)."""
    p = largest_polygon(g)
    if p.is_empty:
        return None
    p = shapely.remove_repeated_points(p, 0.0)
    return p if is_strictly_starshaped(p, xr) else None


@kernel
def parts_star_union(xy, offsets, parts, cx, cy, pts):
    r"""Union of the closed CCW rings ``parts`` of (``xy``, ``offsets``) when every one is
    strictly starshaped w.r.t. :math:`c = x_r` (:func:`tunnelqp.field.radial_ring_ok`).

    A union of sets starshaped w.r.t. c is starshaped w.r.t. c with the pointwise largest
    radial function, so its boundary is the radial envelope (:func:`radial_envelope`, which
    merges radial polygons by :func:`_merge_radial`).  Returns (code, closed ring): code 1 =
    the envelope, strictly starshaped w.r.t. c and containing no point of ``pts``; 0 = some
    part is not strictly starshaped w.r.t. c; 2 = the envelope fails the radial check; 3 = it
    meets a point of ``pts``.  One part: code 1 (or 0) with an empty ring (the part itself).
    """
    n = parts.shape[0]
    tot = 0
    for i in range(n):
        s = offsets[parts[i]]
        m = offsets[parts[i] + 1] - s - 1
        if not radial_ring_ok(xy, s, m, 1, cx, cy, 0.0):
            return 0, np.empty((0, 2))
        tot += m + 1
    if n == 1:
        return 1, np.empty((0, 2))
    sub = np.empty((tot, 2))
    soff = np.zeros(n + 1, dtype=np.int64)
    w = 0
    for i in range(n):
        s = offsets[parts[i]]
        e = offsets[parts[i] + 1]
        for q in range(s, e):  # (a loop: no slice-assignment machinery to compile)
            sub[w, 0] = xy[q, 0]
            sub[w, 1] = xy[q, 1]
            w += 1
        soff[i + 1] = w
    env = radial_envelope(sub, soff, cx, cy)
    k = env.shape[0]
    if k < 3:
        return 2, np.empty((0, 2))
    ring = _closed(env)
    if not radial_ring_ok(ring, 0, k, 1, cx, cy, 0.0):
        return 2, ring
    for q in range(pts.shape[0]):
        # inside or exactly on the ring
        n_ring = ring.shape[0]
        if (on_ring(pts[q, 0], pts[q, 1], ring, 0, n_ring)
                or inside_ring(pts[q, 0], pts[q, 1], ring, 0, n_ring)):
            return 3, ring
    return 1, ring

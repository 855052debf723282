r"""Convex hulls of point sets by Andrew's monotone chains (numba, flat arrays).

The chains use the certified turn sign :func:`tunnelqp.geometry.predicates.turn_sign`, so a
hull never keeps a reflex vertex because of rounding; :func:`hull_rings` hulls each ring of a
flat ring array, :func:`hull_perimeter` is the perimeter of a hull.
"""

from __future__ import annotations

import math

import numpy as np

from tunnelqp.compilecache import kernel
from tunnelqp.geometry.predicates import cyclic, orient, point_segment_d2, turn_sign


@kernel(internal=True)
def _lex_before(P, a, b):
    """True when point ``a`` of ``P`` comes before point ``b`` in (x, y) order."""
    return P[a, 0] < P[b, 0] or (P[a, 0] == P[b, 0] and P[a, 1] < P[b, 1])


@kernel(internal=True)
def _cyclic_order(P, s, e, order, w):
    """When the points ``P[s:e]`` rise strictly in (x, y) order from their least one, cyclically,
    to a greatest and then fall strictly back (the vertices of a strictly convex ring in
    either orientation, from any start), their indices in (x, y) order, ties by index,
    written into ``order[w:w + e - s]``, and True; else False (nothing decided).

    The rising run read forwards and the falling run read backwards are each strictly
    increasing, so merging them (the smaller index first on equal keys) is the sorted order
    by (x, y, index): the order of every stable sort by (x, y).  Linear, no allocation."""
    m = e - s
    if m < 1:
        return True
    i0 = s
    for i in range(s + 1, e):
        if _lex_before(P, i, i0):
            i0 = i
    j = i0
    rise = 1
    while rise < m:
        nx = j + 1 if j + 1 < e else s
        if not _lex_before(P, j, nx):
            break
        j = nx
        rise += 1
    prev = j
    q = j + 1 if j + 1 < e else s
    for _ in range(m - rise):
        if not _lex_before(P, q, prev):
            return False
        prev = q
        q = q + 1 if q + 1 < e else s
    a = i0
    na = rise
    b = i0 - 1 if i0 > s else e - 1
    nb = m - rise
    for k in range(w, w + m):
        if nb == 0 or (na > 0 and (_lex_before(P, a, b) or (not _lex_before(P, b, a)
                                                              and a < b))):
            order[k] = a
            a = a + 1 if a + 1 < e else s
            na -= 1
        else:
            order[k] = b
            b = b - 1 if b > s else e - 1
            nb -= 1
    return True


@kernel(internal=True)
def _two_cyclic_order(P, h, order, tmp):
    """:func:`_lex_order` of ``P`` (into ``order``) whose first ``h`` and last ``len(P) - h``
    points are each in cyclic order (:func:`_cyclic_order`; scratch ``tmp`` >= ``len(P)``):
    the two sorted halves merged, the first half's point first on equal keys (its indices
    are the smaller), the same order; otherwise the general sort."""
    m = P.shape[0]
    if not (_cyclic_order(P, 0, h, tmp, 0) and _cyclic_order(P, h, m, tmp, h)):
        _lex_order(P, order)
        return
    _merge(P, tmp, order, 0, h, m)


@kernel(internal=True)
def _merge(P, src, dst, lo, mid, hi):
    """The runs ``src[lo:mid]`` and ``src[mid:hi]`` (point indices, each in (x, y, index)
    order) merged into ``dst[lo:hi]``, the left run's point first on equal keys."""
    i = lo
    j = mid
    for k in range(lo, hi):
        if j >= hi or (i < mid and not _lex_before(P, src[j], src[i])):
            dst[k] = src[i]
            i += 1
        else:
            dst[k] = src[j]
            j += 1


@kernel(internal=True)
def _lex_order(P, order):
    """Indices of the points ``P`` sorted by x, then y, ties by index (the order of a stable
    sort by y followed by a stable sort by x), written into ``order[:len(P)]``.

    Insertion sort for short inputs (no allocation); otherwise a linear merge when the points
    are in cyclic (x, y) order (:func:`_cyclic_order`: the vertices of a convex ring), else
    a bottom-up stable merge sort (a stable sort by the key (x, y) orders equal keys by
    index: the order is unique, whatever the method)."""
    m = P.shape[0]
    if m > 24:
        if _cyclic_order(P, 0, m, order, 0):
            return
        for i in range(m):
            order[i] = i
        src = order
        dst = np.empty(m, dtype=np.int64)
        in_order = True  # src is ``order``
        width = 1
        while width < m:
            lo = 0
            while lo < m:
                hi = min(lo + 2 * width, m)
                _merge(P, src, dst, lo, min(lo + width, m), hi)
                lo = hi
            src, dst = dst, src
            in_order = not in_order
            width *= 2
        if not in_order:
            for i in range(m):
                order[i] = src[i]
        return
    for i in range(m):
        j = i
        while j > 0 and _lex_before(P, i, order[j - 1]):
            order[j] = order[j - 1]
            j -= 1
        order[j] = i


@kernel(internal=True)
def _chain(P, H, order, certified):
    """Andrew's monotone chain over the points ``P`` into the scratch ``H`` (>= 2 m + 1 rows):
    the closed counter-clockwise hull ring ``H[:k]`` (``H[k - 1] == H[0]``, collinear points
    dropped), starting at the lexicographically smallest point; returns ``k``.

    ``certified``: each turn by :func:`turn_sign`; a turn too close to call returns -1.
    Otherwise the plain float determinant (``<= 0`` pops)."""
    _lex_order(P, order)
    return _chain_ordered(P, H, order, certified)


@kernel(internal=True)
def _chain_ordered(P, H, order, certified):
    """:func:`_chain` with the points' (x, y) order ``order`` (:func:`_lex_order`) given."""
    m = P.shape[0]
    k = 0
    for half in range(2):
        t = 2 if half == 0 else k + 1
        for q in range(m) if half == 0 else range(m - 2, -1, -1):
            px = P[order[q], 0]
            py = P[order[q], 1]
            while k >= t:
                if certified:
                    sg = turn_sign(H[k - 2, 0], H[k - 2, 1], H[k - 1, 0], H[k - 1, 1], px, py)
                    if sg == 0:
                        return -1
                    if sg > 0:
                        break
                elif orient(H[k - 2, 0], H[k - 2, 1], H[k - 1, 0], H[k - 1, 1], px, py) > 0.0:
                    break
                k -= 1
            H[k, 0] = px
            H[k, 1] = py
            k += 1
    return k


@kernel(internal=True)
def hull_buf(P, out, w, H, order):
    """:func:`hull_into` with caller-provided scratch arrays ``H`` (>= 2 m + 1 rows) and
    ``order`` (>= m entries), so that many small hulls allocate nothing."""
    k = _chain(P, H, order, False)
    for i in range(k):
        out[w + i, 0] = H[i, 0]
        out[w + i, 1] = H[i, 1]
    return w + k


@kernel
def hull_into(P, out, w):
    """Monotone-chain convex hull of the points ``P`` written as a closed CCW ring into
    ``out[w:]``; returns the new write position.  Collinear points are dropped."""
    m = P.shape[0]
    return hull_buf(P, out, w, np.empty((2 * m + 1, 2)), np.empty(m, dtype=np.int64))


@kernel
def hull_rings(xy, offsets):
    r"""Convex hull of each closed ring ``xy[offsets[i]:offsets[i + 1]]`` as a closed CCW ring,
    written the way GEOS's ``convex_hull`` + ``orient_polygons`` writes it: strictly convex
    vertices only, starting at the lowest vertex (lowest y, then lowest x).

    Monotone chain with a certified orientation test (:func:`_chain`): every turn it decides
    is the exact one, so it keeps the same vertices as GEOS's exact predicate.  A ring with a
    turn too close to call (collinear or nearly so) is done again with the plain float test,
    whose hull may differ from the exact one by vertices within rounding (1e-15 of the scale)
    of its edges; a ring with fewer than three hull vertices is flagged ``ok[i] = False``
    (left to GEOS).  Returns ``(rings, offsets, ok)``.
    """
    n = offsets.shape[0] - 1
    out = np.empty((xy.shape[0] + 3 * n, 2))
    roff = np.zeros(n + 1, dtype=np.int64)
    ok = np.ones(n, dtype=np.bool_)
    w = 0
    for i in range(n):
        s = offsets[i]
        m = offsets[i + 1] - s - 1
        H = np.empty((2 * m + 1, 2))
        order = np.empty(m, dtype=np.int64)
        k = _chain(xy[s:s + m], H, order, True) if m >= 3 else -1
        if k == -1 and m >= 3:  # a turn too close to call: the plain float test decides
            k = _chain(xy[s:s + m], H, order, False)
        if k < 4:
            ok[i] = False
            roff[i + 1] = w
            continue
        # H[:k] is closed (H[k - 1] == H[0]); start at the lowest (y, then x) vertex
        j0 = 0
        for q in range(1, k - 1):
            if H[q, 1] < H[j0, 1] or (H[q, 1] == H[j0, 1] and H[q, 0] < H[j0, 0]):
                j0 = q
        for q in range(k - 1):
            out[w + q, 0] = H[cyclic(j0 + q, k - 1), 0]
            out[w + q, 1] = H[cyclic(j0 + q, k - 1), 1]
        out[w + k - 1, 0] = H[j0, 0]
        out[w + k - 1, 1] = H[j0, 1]
        w += k
        roff[i + 1] = w
    return out[:w], roff, ok


@kernel(internal=True)
def hull_perimeter(P):
    """Perimeter of the convex hull of the points ``P`` (m, 2)."""
    out = np.empty((2 * P.shape[0] + 2, 2))
    k = hull_into(P, out, 0)
    per = 0.0
    for i in range(k - 1):
        per += math.hypot(out[i + 1, 0] - out[i, 0], out[i + 1, 1] - out[i, 1])
    return per


@kernel(internal=True)
def _lowest(P, n):
    """Index of the lowest (then leftmost) of the first ``n`` points of ``P``."""
    i0 = 0
    for i in range(1, n):
        if P[i, 1] < P[i0, 1] or (P[i, 1] == P[i0, 1] and P[i, 0] < P[i0, 0]):
            i0 = i
    return i0


@kernel
def convex_sum(A, B):
    r"""Minkowski sum :math:`A \oplus B` of two convex polygons given as closed CCW rings
    (as :func:`hull_into` writes them; a ring of one or two distinct points is a point or a
    segment), as a closed CCW ring.

    The edge sequences are merged by angle from the lowest vertices (:math:`O(n + m)`
    vertex sums instead of all :math:`n m`), then hulled once more by :func:`hull_into`, so
    that an edge pair misordered by rounding cannot leave a reflex vertex: the result is the
    hull of vertex sums of :math:`A` and :math:`B`, i.e. the sum.
    """
    n, m = A.shape[0] - 1, B.shape[0] - 1
    if n < 1:
        n = 1
    if m < 1:
        m = 1
    ia, ib = _lowest(A, n), _lowest(B, m)
    P = np.empty((n + m + 1, 2))
    i = j = k = 0
    while i < n or j < m:
        a0, a1 = (ia + i) % n, (ia + i + 1) % n
        b0, b1 = (ib + j) % m, (ib + j + 1) % m
        P[k, 0] = A[a0, 0] + B[b0, 0]
        P[k, 1] = A[a0, 1] + B[b0, 1]
        k += 1
        if i == n:
            j += 1
            continue
        if j == m:
            i += 1
            continue
        cr = ((A[a1, 0] - A[a0, 0]) * (B[b1, 1] - B[b0, 1])
              - (A[a1, 1] - A[a0, 1]) * (B[b1, 0] - B[b0, 0]))
        if cr > 0.0:
            i += 1
        elif cr < 0.0:
            j += 1
        else:
            i += 1
            j += 1
    out = np.empty((2 * k + 1, 2))
    w = hull_into(P[:k], out, 0)
    return out[:w]


@kernel
def convex_sums(V, voff, vgroup, shift, P, poff, scales, disc):
    r"""Many sums :math:`C_r \oplus K_g` at once (the pieces of many obstacles' sweeps).

    Group :math:`g` (points ``P[poff[g]:poff[g + 1]]``, :math:`Q_g = P_g - P_{g,0}`) has
    :math:`K_g = \mathrm{hull}(Q_g)`, and, when ``scales[g] > 0``, :math:`K_g \oplus
    \mathrm{hull}(\lambda_g D)` with ``disc`` :math:`D` the unit regular :math:`s`-gon and
    :math:`\lambda_g` = ``scales[g]`` (:math:`m / \cos(\pi/s)` contains the disc of radius
    :math:`m`).  Ring :math:`r` (``V[voff[r]:voff[r + 1]]``, a closed CCW convex ring) of
    group :math:`g` = ``vgroup[r]`` is first moved to :math:`(v - a_g) + b_g`, ``shift[g] =
    (a_x, a_y, b_x, b_y)``.  A group with :math:`Q_g = 0` and no margin is no sweep:
    ``moving[g] = False`` and its rings are not summed.  The arithmetic of
    :func:`convex_sum` of the hulls, ring by ring, in one call.  Returns ``(rings, offsets,
    moving)``: the closed CCW sum rings, flat (an empty range for a ring of a group that
    does not move).
    """
    ng = poff.shape[0] - 1
    side = disc.shape[0]
    kbuf = np.empty((4 * P.shape[0] + ng * (4 * side + 6) + 1, 2))
    koff = np.zeros(ng + 1, dtype=np.int64)
    moving = np.zeros(ng, dtype=np.bool_)
    w = 0
    for g in range(ng):
        s0, m = poff[g], poff[g + 1] - poff[g]
        pts = np.empty((m, 2))
        for i in range(m):
            pts[i, 0] = P[s0 + i, 0] - P[s0, 0]
            pts[i, 1] = P[s0 + i, 1] - P[s0, 1]
            if pts[i, 0] != 0.0 or pts[i, 1] != 0.0:
                moving[g] = True
        if scales[g] > 0.0:
            moving[g] = True
        if not moving[g]:
            koff[g + 1] = w
            continue
        ring = np.empty((2 * m + 1, 2))
        K = ring[:hull_into(pts, ring, 0)]
        if scales[g] > 0.0:
            D = np.empty((side, 2))
            for i in range(side):
                D[i, 0] = scales[g] * disc[i, 0]
                D[i, 1] = scales[g] * disc[i, 1]
            dring = np.empty((2 * side + 1, 2))
            K = convex_sum(K, dring[:hull_into(D, dring, 0)])
        for i in range(K.shape[0]):
            kbuf[w + i, 0] = K[i, 0]
            kbuf[w + i, 1] = K[i, 1]
        w += K.shape[0]
        koff[g + 1] = w
    nr = voff.shape[0] - 1
    total = 0
    for r in range(nr):
        g = vgroup[r]
        total += 2 * (voff[r + 1] - voff[r] + koff[g + 1] - koff[g]) + 1
    out = np.empty((total, 2))
    ooff = np.zeros(nr + 1, dtype=np.int64)
    w = 0
    for r in range(nr):
        g = vgroup[r]
        if moving[g]:
            n = voff[r + 1] - voff[r]
            A = np.empty((n, 2))
            for i in range(n):
                A[i, 0] = (V[voff[r] + i, 0] - shift[g, 0]) + shift[g, 2]
                A[i, 1] = (V[voff[r] + i, 1] - shift[g, 1]) + shift[g, 3]
            S = convex_sum(A, kbuf[koff[g]:koff[g + 1]])
            for i in range(S.shape[0]):
                out[w + i, 0] = S[i, 0]
                out[w + i, 1] = S[i, 1]
            w += S.shape[0]
        ooff[r + 1] = w
    return out[:w], ooff, moving


@kernel(internal=True)
def _merge_candidate(X, prv, nxt, b, q):
    """Height above edge ``b`` (:math:`[v_b, v_c]`) of the meeting point :math:`q` of its
    neighbours' lines (written into ``q``), or inf when they do not meet beyond it."""
    a, c = prv[b], nxt[b]
    d = nxt[c]
    d1x, d1y = X[b, 0] - X[a, 0], X[b, 1] - X[a, 1]
    d2x, d2y = X[d, 0] - X[c, 0], X[d, 1] - X[c, 1]
    ex, ey = X[c, 0] - X[b, 0], X[c, 1] - X[b, 1]
    den = d1x * d2y - d1y * d2x
    el = math.hypot(ex, ey)
    if not (den > 0.0 and el > 0.0):
        return math.inf
    s = ((X[c, 0] - X[a, 0]) * d2y - (X[c, 1] - X[a, 1]) * d2x) / den
    u = ((X[c, 0] - X[a, 0]) * d1y - (X[c, 1] - X[a, 1]) * d1x) / den
    if s < 1.0 or u > 0.0:  # q must lie beyond v_b on the first line, before v_c on the last
        return math.inf
    q[0] = X[a, 0] + s * d1x
    q[1] = X[a, 1] + s * d1y
    return -(ex * (q[1] - X[b, 1]) - ey * (q[0] - X[b, 0])) / el


@kernel(internal=True)
def _outer_simplify(R, tol, out, w):
    r"""Fewer vertices for the closed CCW convex ring ``R``, keeping it a superset within
    ``tol`` of it: while some edge can go, the edge :math:`[v_b, v_c]` whose removal adds
    least is removed by extending its neighbours :math:`[v_a, v_b]` and :math:`[v_c, v_d]`
    to their intersection :math:`q`.  The triangle :math:`v_b q v_c` lies beyond the edge's
    line, so the new polygon is the old one plus that triangle: convex, and containing it.
    A removal is kept only when :math:`q` is within ``tol`` of the original boundary from
    :math:`v_a` to :math:`v_d` (an upper bound of its distance to the original ring): the
    result's vertices are the original ones and such points, so by convexity of the
    distance the whole result lies within ``tol`` of the original (Hausdorff).  Candidates
    are ranked by the height of :math:`q` above the edge's line (kept per edge, the four
    edges a removal changes recomputed); an edge whose neighbours turn by :math:`\pi` or
    more together (their lines do not meet beyond it) is kept, and so is one whose
    :math:`q` failed the test, until a neighbour's removal changes it.  The result is hulled
    again (:func:`hull_into`), so a vertex made reflex by rounding is dropped (moving the
    boundary by rounding only).  Written closed at ``out[w:]``; returns the new position.
    """
    n = R.shape[0] - 1
    X = np.empty((n, 2))
    for i in range(n):
        X[i, 0] = R[i, 0]
        X[i, 1] = R[i, 1]
    nxt = np.empty(n, dtype=np.int64)
    prv = np.empty(n, dtype=np.int64)
    for i in range(n):
        nxt[i] = (i + 1) % n
        prv[i] = (i - 1) % n
    H = np.full(n, math.inf)  # candidate height per alive edge (inf: none)
    Q = np.empty((n, 2))
    if tol > 0.0 and n > 4:
        for b in range(n):
            H[b] = _merge_candidate(X, prv, nxt, b, Q[b])
    alive = n
    head = 0
    while alive > 4:
        best = -1
        besth = tol
        for b in range(n):
            if H[b] <= besth:
                best, besth = b, H[b]
        if best < 0:
            break
        bx, by = Q[best, 0], Q[best, 1]
        a = prv[best]
        c = nxt[best]
        d = nxt[c]
        d2 = math.inf
        i = a
        while i != d:  # the original edges from v_a to v_d
            j = (i + 1) % n
            d2 = min(d2, point_segment_d2(bx, by, R[i, 0], R[i, 1], R[j, 0], R[j, 1]))
            i = j
        if d2 > tol * tol:
            H[best] = math.inf
            continue
        X[best, 0] = bx
        X[best, 1] = by
        nxt[best] = d
        prv[d] = best
        H[c] = math.inf
        if head == c:
            head = best
        alive -= 1
        if alive > 4:
            for b in (prv[a], a, best, d):
                H[b] = _merge_candidate(X, prv, nxt, b, Q[b])
    P = np.empty((alive, 2))
    b = head
    for i in range(alive):
        P[i, 0] = X[b, 0]
        P[i, 1] = X[b, 1]
        b = nxt[b]
    return hull_into(P, out, w)


@kernel
def outer_simplify_rings(xy, offsets, tol):
    r""":func:`_outer_simplify` of every closed CCW convex ring ``xy[offsets[i]:offsets[i +
    1]]``: each result contains its ring and lies within ``tol`` of it (Hausdorff), with
    fewer vertices where edges turn little (a circle's many short edges).  Returns
    ``(rings, offsets)``."""
    nr = offsets.shape[0] - 1
    out = np.empty((xy.shape[0] + nr, 2))
    roff = np.zeros(nr + 1, dtype=np.int64)
    w = 0
    for r in range(nr):
        if offsets[r + 1] - offsets[r] >= 4:
            w = _outer_simplify(xy[offsets[r]:offsets[r + 1]], tol, out, w)
        else:  # fewer than three vertices: nothing to thin, kept as it is
            for i in range(offsets[r], offsets[r + 1]):
                out[w, 0] = xy[i, 0]
                out[w, 1] = xy[i, 1]
                w += 1
        roff[r + 1] = w
    return out[:w], roff


@kernel(internal=True)
def _ring_area2(H, k):
    """Twice the area of the closed CCW ring ``H[:k]`` (shoelace about its first vertex)."""
    a = 0.0
    for i in range(1, k - 2):
        a += ((H[i, 0] - H[0, 0]) * (H[i + 1, 1] - H[0, 1])
              - (H[i, 1] - H[0, 1]) * (H[i + 1, 0] - H[0, 0]))
    return a


@kernel
def ahead_hulls(xy, offsets, area, shift, moving, tol):
    r"""Per closed ring :math:`R_i` = ``xy[offsets[i]:offsets[i + 1]]`` (of area ``area[i]``):
    whether it is convex, :math:`|\mathrm{hull}(R_i)| \le (1 + tol)\,|R_i|`, and, for a
    convex ring with ``moving[i]``, the ring of :math:`\mathrm{hull}(H_i \cup (H_i + w_i))`,
    :math:`H_i = \mathrm{hull}(R_i)`, :math:`w_i` = ``shift[i]`` (``x + w`` per vertex),
    written the way GEOS's ``convex_hull`` writes it: strictly convex vertices, clockwise
    from the lowest (lowest y, then lowest x) vertex, closed.

    Both hulls are monotone chains with the certified turn sign (:func:`_chain`): every turn
    decided is the exact one, as GEOS's robust predicate decides it, so the vertices are
    GEOS's.  A ring is left to GEOS (``ok[i] = False``) when a turn is too close to call, a
    hull has fewer than three vertices, or the convexity test is within ``1e-9`` of its
    threshold (the two area computations differ by rounding, far below that).  Returns
    ``(convex, ok, rings, roffsets)``: ``rings[roffsets[i]:roffsets[i + 1]]`` the hull of
    ring ``i`` (empty when not convex, not moving or not ok).
    """
    n = offsets.shape[0] - 1
    convex = np.zeros(n, dtype=np.bool_)
    ok = np.ones(n, dtype=np.bool_)
    out = np.empty((2 * xy.shape[0] + n, 2))
    roff = np.zeros(n + 1, dtype=np.int64)
    w = 0
    for i in range(n):
        roff[i + 1] = w
        s = offsets[i]
        m = offsets[i + 1] - s - 1
        if m < 3:
            ok[i] = False
            continue
        H = np.empty((2 * m + 1, 2))
        order = np.empty(2 * m, dtype=np.int64)
        k = _chain(xy[s:s + m], H, order, True)
        if k < 4:
            ok[i] = False
            continue
        limit = (1.0 + tol) * area[i]
        ha = 0.5 * _ring_area2(H, k)
        if abs(ha - limit) <= 1e-9 * area[i]:
            ok[i] = False
            continue
        convex[i] = ha <= limit
        if not (convex[i] and moving[i]):
            continue
        P = np.empty((2 * (k - 1), 2))
        for q in range(k - 1):
            P[q, 0] = H[q, 0]
            P[q, 1] = H[q, 1]
            P[k - 1 + q, 0] = H[q, 0] + shift[i, 0]
            P[k - 1 + q, 1] = H[q, 1] + shift[i, 1]
        G = np.empty((4 * (k - 1) + 1, 2))
        # (both vertex sets are convex rings: their orders merged, the same as the sort's)
        _two_cyclic_order(P, k - 1, order, np.empty(2 * (k - 1), dtype=np.int64))
        k2 = _chain_ordered(P, G, order, True)
        if k2 < 4:
            ok[i] = False
            continue
        j0 = _lowest(G, k2 - 1)
        for q in range(k2):  # clockwise: the CCW ring backwards from j0, closed at j0
            r = (j0 - q) % (k2 - 1)
            out[w + q, 0] = G[r, 0]
            out[w + q, 1] = G[r, 1]
        w += k2
        roff[i + 1] = w
    return convex, ok, out[:w], roff

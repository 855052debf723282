r"""Star hulls, polygon kernels, strict starshapedness, kernel triangles.

The star hull of a set :math:`A` with respect to a kernel set :math:`K` is
:math:`SH_K(A) = \bigcup_{a\in A}\mathrm{conv}(K\cup\{a\})` (Dahlin & Karayiannidis,
arXiv:2205.09336).  For a polygon :math:`P` it is computed exactly as
:math:`P\cup\bigcup_e\mathrm{conv}(K\cup e)` over the edges :math:`e` that some kernel point sees
from outside (:func:`star_hull`, numba kernels :func:`star_hull_rings`,
:func:`hull_convex_plus`); it is strictly starshaped with respect to every point of
:math:`\mathrm{int\,conv}K`.  The kernel triangle :func:`kernel_triangle` is equilateral with
side :math:`\min(\varepsilon_K, 0.9\sqrt3\,d)`, so it lies in the disc of radius :math:`d`
about its centre.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from tunnelqp.compilecache import kernel
from tunnelqp.errors import InvalidParameterError
from tunnelqp.geometry.clip import ring_kernel
from tunnelqp.geometry.hull import hull_buf
from tunnelqp.geometry.predicates import cyclic, orient, radial_ring_ok
from tunnelqp.geometry.ringops import convex_flags
from tunnelqp.geometry.rings import filled_ccw, ring_arrays
from tunnelqp.validation import check_point, check_polygons


@kernel(internal=True)
def _k_left_of(K, ax, ay, bx, by, strict):
    """True when every point of ``K`` lies left of the directed line a -> b (strictly, by a
    relative margin, when ``strict``; else on or left up to the margin)."""
    dx = bx - ax
    dy = by - ay
    ln = math.hypot(dx, dy)
    if ln == 0.0:
        return False
    tol = 1e-12 * ln * (1.0 + ln)
    for q in range(K.shape[0]):
        v = orient(ax, ay, bx, by, K[q, 0], K[q, 1])
        if strict:
            if v <= tol:
                return False
        elif v < -tol:
            return False
    return True


@kernel(internal=True)
def _sees_edge(A, i, n, kx, ky):
    """True when ``k`` lies strictly right of edge i -> i + 1 of the cyclic polygon A[:n]."""
    j = i + 1 if i + 1 < n else 0
    return orient(A[i, 0], A[i, 1], A[j, 0], A[j, 1], kx, ky) < 0.0


@kernel
def hull_convex_plus(V, K, out, w, A, B):
    r""":math:`\mathrm{conv}(V\cup K)` for the vertices ``V`` (L, 2) of a convex polygon in CCW
    order (open; L >= 2) and a few points ``K``, in O(L |K|) without sorting: each point of K
    outside the current polygon replaces the chain of edges it sees (a single chain, as the
    polygon is convex), then one stack pass from the lexicographically smallest vertex drops
    every vertex without a strict left turn.  Written as :func:`hull_buf` writes it: the
    closed CCW ring starting at the lexicographically smallest point, into ``out[w:]``;
    returns the new write position, or -1 (nothing written) when V has no positive area (a
    point outside it might then see no edge strictly) or a point sees no single chain (a
    numerically degenerate input): the caller sorts instead.  ``A``, ``B``: scratch of
    >= L + |K| rows."""
    n = V.shape[0]
    a2 = 0.0
    for q in range(n):
        A[q, 0] = V[q, 0]
        A[q, 1] = V[q, 1]
        j = q + 1 if q + 1 < n else 0
        a2 += orient(V[0, 0], V[0, 1], V[q, 0], V[q, 1], V[j, 0], V[j, 1])
    if not a2 > 0.0:
        return -1
    for kk in range(K.shape[0]):
        kx = K[kk, 0]
        ky = K[kk, 1]
        prev = _sees_edge(A, n - 1, n, kx, ky)
        first = -1
        runs = 0
        for i in range(n):
            v = _sees_edge(A, i, n, kx, ky)
            if v and not prev:
                runs += 1
                first = i
            prev = v
        if runs == 0:
            if prev:  # every edge seen: degenerate
                return -1
            continue  # k inside or on the polygon
        if runs > 1:
            return -1
        j = first
        while _sees_edge(A, cyclic(j + 1, n), n, kx, ky):
            j = cyclic(j + 1, n)
        c = 0
        q = cyclic(j + 1, n)
        while True:  # keep vertices j + 1 .. first, then k
            B[c, 0] = A[q, 0]
            B[c, 1] = A[q, 1]
            c += 1
            if q == first:
                break
            q = cyclic(q + 1, n)
        B[c, 0] = kx
        B[c, 1] = ky
        n = c + 1
        A, B = B, A
    i0 = 0
    for q in range(1, n):
        if A[q, 0] < A[i0, 0] or (A[q, 0] == A[i0, 0] and A[q, 1] < A[i0, 1]):
            i0 = q
    k = w
    for q in range(n + 1):
        i = cyclic(i0 + q, n)
        px = A[i, 0]
        py = A[i, 1]
        while k >= w + 2 and orient(out[k - 2, 0], out[k - 2, 1], out[k - 1, 0], out[k - 1, 1],
                                    px, py) <= 0.0:
            k -= 1
        out[k, 0] = px
        out[k, 1] = py
        k += 1
    return k


@kernel(internal=True)
def _run_hull(buf, nk, L, out, w, H, order):
    """Hull of ``buf[:nk + L]`` = K followed by the L vertices of a convex run (a convex CCW
    polygon once closed by its chord) by :func:`hull_convex_plus`, sorted if degenerate."""
    if L < 3:  # one edge: 2 + |K| points, sorted
        return hull_buf(buf[:nk + L], out, w, H, order)
    half = H.shape[0] // 2
    w2 = hull_convex_plus(buf[nk:nk + L], buf[:nk], out, w, H[:half], H[half:2 * half])
    if w2 < 0:
        w2 = hull_buf(buf[:nk + L], out, w, H, order)
    return w2


@kernel(internal=True)
def _push_run(xy, s, m, start, t, L, buf, nk, out, w, H, order):
    """Copy the L ring vertices ``start + t ...`` (cyclic in ``xy[s:s + m]``) after K in ``buf``
    and write the hull of K and the run by :func:`_run_hull`; returns the new fill ``w``."""
    v = (start + t) % m  # then (start + t + q) % m, stepped
    for q in range(L):
        buf[nk + q, 0] = xy[s + v, 0]
        buf[nk + q, 1] = xy[s + v, 1]
        v = cyclic(v + 1, m)
    return _run_hull(buf, nk, L, out, w, H, order)


@kernel
def cap_run_end(xy, s, m, start, t):
    """End vertex ``e`` of the longest chain of edges t .. e - 1 of the ring (vertex q is
    ``xy[s + (start + q) % m]``) that turns left at every inner vertex with total turn below
    pi (the direction of every edge stays strictly left of edge t's): a convex arc, whose
    hull is the polygon of its vertices."""
    a = s + (start + t) % m
    b = s + (start + t + 1) % m
    ex = xy[b, 0] - xy[a, 0]
    ey = xy[b, 1] - xy[a, 1]
    e = t + 1
    u1 = (start + e) % m  # (start + e) % m, stepped with e
    u0 = cyclic(u1 - 1, m)
    while e < m:
        u2 = cyclic(u1 + 1, m)
        v0 = s + u0
        v1 = s + u1
        v2 = s + u2
        u0 = u1
        u1 = u2
        dx = xy[v2, 0] - xy[v1, 0]
        dy = xy[v2, 1] - xy[v1, 1]
        cr = (xy[v1, 0] - xy[v0, 0]) * dy - (xy[v1, 1] - xy[v0, 1]) * dx
        if cr <= 0.0 or ex * dy - ey * dx <= 0.0:
            break
        e += 1
    return e


@kernel
def cap_inside(xy, s, m, start, t, e):
    """True when every other vertex of the ring lies strictly left of the chord from vertex
    t to vertex e (by a relative margin): the arc t .. e (right of its chord) and the chord
    bound a convex cap that no other edge enters, so the cap lies in the CCW polygon."""
    a = s + (start + t) % m
    b = s + (start + e) % m
    ax = xy[a, 0]
    ay = xy[a, 1]
    dx = xy[b, 0] - ax
    dy = xy[b, 1] - ay
    ln = math.hypot(dx, dy)
    if ln == 0.0:
        return False
    tol = 1e-9 * ln * (1.0 + ln + abs(ax) + abs(ay))
    u = (start + e + 1) % m  # (start + q) % m, stepped with q
    for _q in range(e + 1, t + m):
        v = s + u
        u = cyclic(u + 1, m)
        if dx * (xy[v, 1] - ay) - dy * (xy[v, 0] - ax) <= tol:
            return False
    return True


@kernel(internal=True)
def _run_pieces_into(xy, s, m, K, out, roff, w, r, H, order):
    r"""Pieces covering :math:`\bigcup_e \mathrm{conv}(K\cup e)` over all edges of the closed
    CCW ring ``xy[s:s + m + 1]`` (non-convex), written into ``out``/``roff``.

    Consecutive edges are grouped into a run A..B when the run turns left at every inner
    vertex (total turn below pi/2), every kernel point is strictly left of every edge of the
    run, and strictly left of the chord A -> B.  Then for every k in conv(K) the run is a convex
    chain seen from inside whose fan of triangles (k, e) tiles conv({k} u run), so
    :math:`\bigcup_{e\in run}\mathrm{conv}(K\cup e) = \mathrm{conv}(K\cup run)`
    (using :math:`\mathrm{conv}(K\cup X) = \bigcup_{k\in\mathrm{conv}K}\mathrm{conv}(\{k\}\cup X)`):
    one hull per run instead of one per edge, the same union.

    First a run is tried as a convex arc (:func:`cap_run_end`: left turns, total turn below
    pi) whose cap, the hull of the arc, lies in the polygon (:func:`cap_inside`).  Then
    :math:`\mathrm{conv}(K\cup run)` is one piece: it contains every
    :math:`\mathrm{conv}(K\cup e)` of the run, and it lies in :math:`SH_K(P)`, which is
    starshaped w.r.t. every point of conv(K) and contains the cap, so the union is unchanged.
    Such arcs need no condition on K: the arcs that face K, one piece per edge before.
    """
    nk = K.shape[0]
    # start at a reflex vertex so that no run wraps around the ring's first vertex
    start = 0
    for j in range(m):
        p = s + cyclic(j - 1, m)
        c = s + j
        nx = s + cyclic(j + 1, m)
        cr = ((xy[c, 0] - xy[p, 0]) * (xy[nx, 1] - xy[c, 1])
              - (xy[c, 1] - xy[p, 1]) * (xy[nx, 0] - xy[c, 0]))
        if cr < 0.0:
            start = j
            break
    buf = np.empty((nk + m + 1, 2))
    for q in range(nk):  # (loops: no slice-assignment machinery to compile)
        buf[q, 0] = K[q, 0]
        buf[q, 1] = K[q, 1]
    t = 0
    no_cap = 0  # a cap run failed up to this edge: no new attempt before it
    while t < m:
        a = s + (start + t) % m
        b = s + (start + t + 1) % m
        if xy[a, 0] == xy[b, 0] and xy[a, 1] == xy[b, 1]:
            t += 1
            continue
        e = t + 1  # the run covers edges t .. e - 1, vertices t .. e
        if t >= no_cap:
            e = cap_run_end(xy, s, m, start, t)
            if e - t < 2:
                e = t + 1
            elif not cap_inside(xy, s, m, start, t, e):
                no_cap = e
                e = t + 1
            else:  # one piece for the run: its hull lies in the polygon
                w = _push_run(xy, s, m, start, t, e - t + 1, buf, nk, out, w, H, order)
                r += 1
                roff[r] = w
                t = e
                continue
        turn = 0.0
        if _k_left_of(K, xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1], True):
            while e < m:
                v0 = s + cyclic(start + e - 1, m)
                v1 = s + cyclic(start + e, m)
                v2 = s + cyclic(start + e + 1, m)
                cr = ((xy[v1, 0] - xy[v0, 0]) * (xy[v2, 1] - xy[v1, 1])
                      - (xy[v1, 1] - xy[v0, 1]) * (xy[v2, 0] - xy[v1, 0]))
                if cr <= 0.0:
                    break
                turn += math.atan2(cr, (xy[v1, 0] - xy[v0, 0]) * (xy[v2, 0] - xy[v1, 0])
                                   + (xy[v1, 1] - xy[v0, 1]) * (xy[v2, 1] - xy[v1, 1]))
                if turn >= 0.5 * math.pi:  # conservative: short chains only
                    break
                if not _k_left_of(K, xy[v1, 0], xy[v1, 1], xy[v2, 0], xy[v2, 1], True):
                    break
                if not _k_left_of(K, xy[a, 0], xy[a, 1], xy[v2, 0], xy[v2, 1], True):
                    break
                e += 1
        w = _push_run(xy, s, m, start, t, e - t + 1, buf, nk, out, w, H, order)
        r += 1
        roff[r] = w
        t = e
    return w, r


@kernel
def star_hull_rings(xy, offsets, convex, K, all_edges):
    r"""Convex pieces of :math:`SH_K(\bigcup_i P_i)` as closed CCW rings (flat + offsets).

    Convex ring: :math:`\mathrm{conv}(K\cup P_i)`.  Non-convex ring: :math:`\mathrm{conv}(K\cup e)`
    for every edge :math:`e` that some kernel point sees from outside or on its supporting line
    (the polygon itself is added by the caller), or for every edge when ``all_edges``, with
    consecutive edges grouped by :func:`_run_pieces_into` (then the pieces alone cover
    :math:`SH_K(P_i)`, each piece is convex and contains ``conv(K)``).
    """
    n = offsets.shape[0] - 1
    nk = K.shape[0]
    cap = 0
    for i in range(n):
        m = offsets[i + 1] - offsets[i] - 1
        cap += (m + nk + 2) if convex[i] else m * (nk + 3)
    out = np.empty((cap, 2))
    roff = np.zeros(cap + 1, dtype=np.int64)
    w = 0
    r = 0
    buf = np.empty((nk + 2, 2))
    m_max = 0
    for i in range(n):
        m_max = max(m_max, offsets[i + 1] - offsets[i] - 1)
    H = np.empty((2 * (m_max + nk + 1) + 1, 2))  # hull scratch shared by every piece
    order = np.empty(m_max + nk + 1, dtype=np.int64)
    for i in range(n):
        s = offsets[i]
        m = offsets[i + 1] - s - 1
        if convex[i]:
            half = H.shape[0] // 2
            w2 = hull_convex_plus(xy[s:s + m], K, out, w, H[:half], H[half:2 * half])
            if w2 < 0:  # numerically degenerate: sort
                P = np.empty((m + nk, 2))
                for q in range(m):  # (loops: no slice-assignment machinery to compile)
                    P[q, 0] = xy[s + q, 0]
                    P[q, 1] = xy[s + q, 1]
                for q in range(nk):
                    P[m + q, 0] = K[q, 0]
                    P[m + q, 1] = K[q, 1]
                w2 = hull_buf(P, out, w, H, order)
            w = w2
            r += 1
            roff[r] = w
            continue
        if all_edges:
            w, r = _run_pieces_into(xy, s, m, K, out, roff, w, r, H, order)
            continue
        for q in range(nk):
            buf[q, 0] = K[q, 0]
            buf[q, 1] = K[q, 1]
        for j in range(m):
            ax = xy[s + j, 0]
            ay = xy[s + j, 1]
            dx = xy[s + j + 1, 0] - ax
            dy = xy[s + j + 1, 1] - ay
            ln = math.hypot(dx, dy)
            if ln == 0.0:
                continue
            best = -1e300
            for q in range(nk):
                v = (K[q, 0] - ax) * dy - (K[q, 1] - ay) * dx
                if v > best:
                    best = v
            if all_edges or best > -1e-12 * ln * (1.0 + ln):
                buf[nk, 0] = ax
                buf[nk, 1] = ay
                buf[nk + 1, 0] = ax + dx
                buf[nk + 1, 1] = ay + dy
                w = hull_buf(buf, out, w, H, order)
                r += 1
                roff[r] = w
    return out[:w], roff[:r + 1]


@kernel
def star_flags(xy, offsets, xr, atol):
    """True for each closed counter-clockwise ring that is a radial graph about ``xr[i]``.

    The field's own predicate :func:`tunnelqp.field.radial_ring_ok` (every angular step in
    ``(atol, pi)``, one full turn): what is accepted here is exactly what
    :func:`tunnelqp.field.pack_world` accepts, i.e. the polygon is strictly starshaped w.r.t.
    ``xr[i]`` (which is interior) in the sense the field's binary search needs.
    """
    n = offsets.shape[0] - 1
    out = np.empty(n, dtype=np.bool_)
    for i in range(n):
        s = offsets[i]
        out[i] = radial_ring_ok(xy, s, offsets[i + 1] - s - 1, 1, xr[i, 0], xr[i, 1], atol)
    return out


SQRT3 = math.sqrt(3.0)


#: Fraction of the inscribed radius used by the kernel triangle's circumradius.
TRIANGLE_FILL = 0.9


def full_room(epsilon: float) -> float:
    r"""Clearance :math:`d = \varepsilon / (0.9\sqrt3)` at which :func:`kernel_triangle` has its
    full side :math:`\varepsilon` (the triangle's circumradius side/√3 is then :math:`0.9d`)."""
    return epsilon / (TRIANGLE_FILL * SQRT3)


#: Unit vectors from the kernel triangle's centre to its vertices (first one upwards).
_TRIANGLE_DIRS = np.column_stack([np.cos(math.pi / 2 + 2.0 * math.pi * np.arange(3) / 3.0),
                                  np.sin(math.pi / 2 + 2.0 * math.pi * np.arange(3) / 3.0)])


_TRIANGLE_DIRS.setflags(write=False)


def hull_pieces(polys: np.ndarray, xy: np.ndarray, offsets: np.ndarray, convex: np.ndarray,
                 K: np.ndarray) -> np.ndarray:
    r"""Convex pieces whose union is :math:`SH_K(\bigcup_i P_i)` for CCW filled polygons ``polys``.

    Convex :math:`P`: :math:`\mathrm{conv}(K\cup P)`.  Otherwise :math:`P` and
    :math:`\mathrm{conv}(K\cup e)` for each edge :math:`e` with some kernel point on or outside
    its supporting line: an edge seen from inside by every kernel point adds nothing that the
    other edges' hulls and :math:`P` do not already cover.
    """
    if len(polys) == 0:
        return np.empty(0, dtype=object)
    ring_xy, roff = star_hull_rings(xy, offsets, convex, np.ascontiguousarray(K, dtype=float),
                                    False)
    hulls = shapely.from_ragged_array(shapely.GeometryType.POLYGON, ring_xy,
                                      (roff, np.arange(len(roff), dtype=np.int64)))
    if convex.all():
        return hulls
    return np.concatenate([polys[~convex], hulls])


def largest_polygon(g) -> shapely.Polygon:
    """The largest-area polygon part of a geometry, holes filled and oriented CCW."""
    parts = shapely.get_parts(g)
    parts = parts[shapely.get_type_id(parts) == 3]
    if len(parts) == 0:
        return shapely.Polygon()
    p = parts[int(np.argmax(shapely.area(parts)))]
    return shapely.orient_polygons(shapely.Polygon(p.exterior))


def star_hull(polygon, kernel_points) -> shapely.Polygon:
    r"""Exact star hull :math:`SH_K(P)` of a polygon with respect to a finite point set ``K``.

    :math:`SH_K(A) = \bigcup_{a\in A}\mathrm{conv}(K\cup\{a\})` is the smallest superset of
    :math:`A` that is starshaped w.r.t. every point of :math:`K` (indeed w.r.t. every point of
    :math:`\mathrm{conv}(K)`).  For a polygon, every :math:`a\in P` lies on a segment from a
    point of :math:`\mathrm{conv}(K)` to a boundary point of :math:`P`, hence
    :math:`SH_K(P) = P\cup\bigcup_{e}\mathrm{conv}(K\cup e)` over the edges :math:`e` of
    :math:`P`; only edges with a kernel point on or outside their supporting line contribute.
    A convex polygon gives :math:`\mathrm{conv}(K\cup P)`.  Holes are filled (a starshaped set
    has none).  Two vectorised shapely calls: ``convex_hull`` over a MultiPoint array and
    ``union_all``.

    Parameters
    ----------
    polygon : shapely.Polygon or shapely.MultiPolygon
        The set :math:`A` (a MultiPolygon gives the union of its parts' star hulls).
    kernel_points : array_like, shape (k, 2)
        The finite set :math:`K`.

    Returns
    -------
    shapely.Polygon
        :math:`SH_K(A)`, exterior oriented counter-clockwise.
    """
    K = np.asarray(kernel_points, dtype=float).reshape(-1, 2)
    if len(K) == 0 or not np.isfinite(K).all():
        raise InvalidParameterError("kernel_points must be a non-empty finite (k, 2) array")
    parts = check_polygons(shapely.get_parts(check_polygons([polygon], "polygon")), "polygon")
    polys = filled_ccw(parts)
    xy, off = ring_arrays(polys)
    convex = convex_flags(xy, off, 1e-12)
    pieces = hull_pieces(polys, xy, off, convex, K)
    g = pieces[0] if len(pieces) == 1 else shapely.union_all(pieces)
    return largest_polygon(g)


def polygon_kernel(polygon) -> shapely.Polygon:
    """Kernel of a polygon: the points w.r.t. which it is starshaped.

    For a simple polygon the kernel is the intersection of the inner half-planes of its edges
    (a convex polygon, possibly empty); computed by half-plane clipping in a numba kernel.
    A polygon with holes is not starshaped: its kernel is empty.
    """
    p = check_polygons([polygon], "polygon")[0]
    if p.geom_type != "Polygon" or len(p.interiors) > 0:
        return shapely.Polygon()
    p = shapely.orient_polygons(p)
    return kernel_of_ring(np.ascontiguousarray(shapely.get_coordinates(p.exterior),
                                                dtype=np.float64))


def kernel_of_ring(ring: np.ndarray) -> shapely.Geometry:
    """Kernel polygon of the simple polygon bounded by the closed CCW ``ring`` (empty polygon
    when the kernel is empty); the tail of :func:`polygon_kernel`."""
    kv = ring_kernel(ring)
    if len(kv) < 3:
        return shapely.Polygon()
    k = shapely.Polygon(kv)
    return k if k.is_valid and k.area > 0 else shapely.make_valid(k)


def is_strictly_starshaped(polygon, xr, *, atol: float = 0.0) -> bool:
    """True when ``polygon`` is strictly starshaped w.r.t. ``xr``.

    Checked as a radial graph: seen from ``xr`` the exterior vertices' angles increase strictly
    (counter-clockwise) and sum to one full turn, so every ray from ``xr`` crosses the boundary
    exactly once and ``xr`` is interior; a polygon with holes never qualifies.  This is exactly
    the property the guiding field's angular binary search relies on: the check is the
    field's own predicate :func:`tunnelqp.field.radial_ring_ok` (steps strictly in
    ``(atol, pi)``, one turn within :data:`tunnelqp.field.TURN_TOL`), so every polygon accepted
    here is accepted by :func:`tunnelqp.field.pack_world`.
    """
    p = polygon
    if not isinstance(p, shapely.Polygon) or p.is_empty or len(p.interiors) > 0:
        return False
    x = check_point(xr, "xr")
    p = shapely.orient_polygons(p)
    ring = np.ascontiguousarray(shapely.get_coordinates(p.exterior), dtype=np.float64)
    return bool(star_flags(ring, np.array([0, len(ring)], dtype=np.int64), x[None, :], atol)[0])


def kernel_triangle(centre, distance: float, epsilon: float) -> np.ndarray:
    r"""Equilateral kernel triangle centred at ``centre`` (vertices (3, 2)).

    Side :math:`\min(\varepsilon_K,\ 0.9\sqrt3\,d)`: its circumradius side/√3 is at most
    :math:`0.9d`, so the whole triangle lies in the open disc of radius ``distance`` about the
    centre (the selection set's inscribed circle).
    """
    c = check_point(centre, "centre")
    side = min(float(epsilon), TRIANGLE_FILL * SQRT3 * float(distance))
    return c + (side / SQRT3) * _TRIANGLE_DIRS


def ring_star_ok(ring: np.ndarray, xr: np.ndarray) -> bool:
    """:func:`is_strictly_starshaped` for a closed ring already known to bound a polygon
    without holes (no shapely round trip); a clockwise ring is reported False."""
    return bool(star_flags(ring, np.array([0, len(ring)], dtype=np.int64),
                            np.ascontiguousarray(xr, dtype=np.float64).reshape(1, 2), 0.0)[0])

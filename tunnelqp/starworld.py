r"""Star worlds: star hulls, admissible kernels, kernel points, cluster-and-starify.

Result types :class:`StarObstacle` and :class:`StarWorld` are defined here and consumed by
``field``, ``path``, ``controller`` and ``plotting``.

The algorithms follow the star-worlds construction of Dahlin & Karayiannidis (arXiv:2205.09336,
Algorithm 2) as specified in DESIGN.md section 4:

* star hull :math:`SH_K(A) = \bigcup_{a\in A} \mathrm{conv}(K\cup\{a\})`, computed exactly for
  polygons as :math:`P \cup \bigcup_e \mathrm{conv}(K\cup e)` over the edges that some
  kernel point sees from outside (:func:`star_hull`);
* admissible kernel: the kernel points :math:`k` with :math:`x\notin SH_{\{k\}}(O)` form the
  plane minus the reflected shadow cone :math:`\{x + t(x-o) : o\in O, t\ge 0\}`
  (:func:`admissible_kernel`);
* cluster-and-starify with kernel triangles, merging with an STRtree and union-find until the
  star obstacles are disjoint, and the convexification of Algorithm 1 (lines 9-11) of the tunnel
  MPC paper (:func:`cluster_and_starify`);
* the fallback star world :math:`\mathcal F^\star = \mathcal F^\rho` with convex decomposition
  of non-starshaped obstacles (:func:`fallback_star_world`, :func:`convex_decomposition`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numba
import numpy as np
import shapely

from tunnelqp.centre import ClearanceData, cone_intervals, select_centre
from tunnelqp.errors import InvalidObstacleError, InvalidParameterError
from tunnelqp.field import radial_ring_ok
from tunnelqp.geometry import clip_halfplane, point_segment_d2

__all__ = [
    "StarObstacle",
    "StarWorld",
    "admissible_kernel",
    "cluster_and_starify",
    "convex_decomposition",
    "fallback_star_world",
    "is_strictly_starshaped",
    "kernel_triangle",
    "polygon_kernel",
    "star_hull",
]
@dataclass(frozen=True, eq=False)
class StarObstacle:
    """One obstacle of a star world.

    Attributes
    ----------
    polygon : shapely.Polygon
        The obstacle region, strictly starshaped with respect to ``xr``.
    xr : ndarray, shape (2,)
        Reference point (kernel centre), in the interior of the polygon's kernel.
    members : tuple of int
        Indices of the input obstacles merged into this one.
    convexified : bool
        True when the polygon was replaced by its convex hull (Algorithm 1, lines 9-11).
    """

    polygon: shapely.Polygon
    xr: np.ndarray
    members: tuple[int, ...]
    convexified: bool = False


@dataclass(frozen=True, eq=False)
class StarWorld:
    """Output of the workspace modification (Algorithm 1 of the paper).

    Attributes
    ----------
    obstacles : tuple of StarObstacle
        The star obstacles O*; pairwise disjoint unless ``status == "fallback"``.
    rho : float
        Clearance rho actually used.
    r0, rg : ndarray, shape (2,)
        Initial and goal reference positions, both outside every star obstacle.
    status : str
        ``"complete"`` (disjoint star world built), ``"reused"`` (previous one still valid) or
        ``"fallback"`` (F* = F^rho, star pieces that may intersect; see ``reason``).
    reason : str
        Human-readable explanation of the status ("" when complete).
    dilated : tuple of shapely.Polygon
        The rho-dilated input obstacles O^rho (for plotting and checks).
    timings : dict of str to float
        Wall time in seconds per phase.
    goal_projected : bool
        True when the goal lies in (or within the margin of) a rho-dilated obstacle, so that
        ``rg`` is its projection onto F^rho rather than the goal itself.
    dilated_keys : tuple
        One hashable key per entry of ``dilated`` identifying the input obstacle and rho it was
        built from (exact identity key of the input polygon: its coordinate bytes, or its WKB
        for polygons with holes and multipolygons; rho); empty for hand-built worlds.  Reuse tests
        compare keys instead of geometries.
    dilation_cache : dict
        ``key -> rho-dilated polygon`` for this step's inputs: the next step buffers only the
        obstacles whose geometry (or rho) changed.
    cluster_cache : dict
        ``cluster key -> (star polygon, xr)`` for every cluster star obstacle computed (or
        reused) in this step, the key being the sorted keys of the member parts.  The next step
        reuses an unchanged cluster's star obstacle when r0 and rg are still outside it, its
        reference point is off the strip around l(r0, rg) and on the side the side rule wants.
    index_cache : dict
        Filled by :meth:`polygon_index` (prepared polygons, their STRtree, the reference points
        as shapely points), so that a world tested for reuse step after step builds them once.
    """

    obstacles: tuple[StarObstacle, ...]
    rho: float
    r0: np.ndarray
    rg: np.ndarray
    status: str = "complete"
    reason: str = ""
    dilated: tuple[shapely.Polygon, ...] = ()
    timings: dict[str, float] = field(default_factory=dict)
    goal_projected: bool = False
    dilated_keys: tuple = ()
    dilation_cache: dict = field(default_factory=dict, repr=False)
    cluster_cache: dict = field(default_factory=dict, repr=False)
    index_cache: dict = field(default_factory=dict, repr=False)

    def polygon_index(self) -> tuple[np.ndarray, shapely.STRtree, np.ndarray]:
        """The star obstacles' polygons (prepared), an STRtree over them and the reference
        points as shapely points; built on first use and kept in ``index_cache``.

        ``dataclasses.replace`` carries the cache over; it is rebuilt when the obstacles tuple
        is not the one it was built for."""
        c = self.index_cache
        if c.get("obstacles") is not self.obstacles:
            polys = self.polygons
            shapely.prepare(polys)
            c.clear()
            c.update(obstacles=self.obstacles, polys=polys, tree=shapely.STRtree(polys),
                     xr=shapely.points(self.reference_points))
        return c["polys"], c["tree"], c["xr"]

    @property
    def disjoint(self) -> bool:
        """True when the obstacles form a *disjoint* star world (convergence guarantee)."""
        return self.status in ("complete", "reused")

    @property
    def polygons(self) -> np.ndarray:
        """The star obstacles' polygons as a shapely geometry array."""
        return np.array([o.polygon for o in self.obstacles], dtype=object)

    @property
    def reference_points(self) -> np.ndarray:
        """Reference points as an (n, 2) array."""
        if not self.obstacles:
            return np.zeros((0, 2))
        return np.array([o.xr for o in self.obstacles], dtype=float)


# ---------------------------------------------------------------------------------------------
# numba kernels over flat float64 arrays
# ---------------------------------------------------------------------------------------------

_TWO_PI = 2.0 * math.pi


@numba.njit(cache=True)
def _pseudo_angle(dx, dy):
    """Diamond angle of (dx, dy) in [0, 4): increasing with the polar angle in [0, 2 pi), and
    p(theta + pi) = p(theta) + 2."""
    p = dy / (abs(dx) + abs(dy))
    if dx < 0.0:
        return 2.0 - p
    if dy < 0.0:
        return 4.0 + p
    return p


@numba.njit(cache=True)
def _angle_extents(xy, offsets, px, py):
    """Unwrapped angular extent ``[lo, hi]`` of each closed ring seen from ``(px, py)``.

    Ring ``i`` is ``xy[offsets[i]:offsets[i + 1]]`` (closed: last vertex == first).  The angle
    is unwrapped along the ring, starting from the first vertex's ``atan2``, so
    ``hi - lo >= 2*pi`` when the ring winds around the point.  The walk uses pseudo-angles
    (:func:`_pseudo_angle`; an edge seen from outside subtends less than pi, i.e. less than 2
    pseudo units, so the wraps are the same) and only the extreme vertices get an ``atan2``,
    corrected by the whole turns the walk made.
    """
    n = offsets.shape[0] - 1
    out = np.empty((n, 2))
    for i in range(n):
        s = offsets[i]
        e = offsets[i + 1]
        prev = _pseudo_angle(xy[s, 0] - px, xy[s, 1] - py)
        acc = 0.0
        lo = 0.0
        hi = 0.0
        jlo = s
        jhi = s
        for j in range(s + 1, e):
            a = _pseudo_angle(xy[j, 0] - px, xy[j, 1] - py)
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
            delta += _TWO_PI * round((0.5 * math.pi * D - delta) / _TWO_PI)
            out[i, k] = t0 + delta
    return out


@numba.njit(cache=True)
def _scene_kernels(xy, offsets, r0x, r0y, rgx, rgy):
    """Per-scene arrays in one call: convexity flags of the rings (:func:`_convex_flags`,
    rtol 1e-12), their angular extents seen from r0 and from rg (:func:`_angle_extents`,
    shape (2, n, 2)) and the bounds (xmin, ymin, xmax, ymax) of all vertices."""
    n = offsets.shape[0] - 1
    ext = np.empty((2, n, 2))
    ext[0] = _angle_extents(xy, offsets, r0x, r0y)
    ext[1] = _angle_extents(xy, offsets, rgx, rgy)
    bnd = np.empty(4)
    bnd[0] = xy[:, 0].min()
    bnd[1] = xy[:, 1].min()
    bnd[2] = xy[:, 0].max()
    bnd[3] = xy[:, 1].max()
    return _convex_flags(xy, offsets, 1e-12), ext, bnd


@numba.njit(cache=True)
def _convex_flags(xy, offsets, rtol):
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
            b = s + (j + 1) % m
            c = s + (j + 2) % m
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


@numba.njit(cache=True)
def _ring_kernel(xy):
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


@numba.njit(cache=True)
def _lex_order(P, order):
    """Indices of the points ``P`` sorted by x, then y, ties by index (the order of a stable
    sort by y followed by a stable sort by x), written into ``order[:len(P)]``.

    Insertion sort for short inputs (no allocation), two stable merge sorts otherwise."""
    m = P.shape[0]
    if m > 24:  # one stable sort by x, then each run of equal x stably by y
        o = np.argsort(P[:, 0], kind="mergesort")
        i = 0
        while i < m:
            j = i + 1
            x = P[o[i], 0]
            while j < m and P[o[j], 0] == x:
                j += 1
            if j - i > 32:
                run = o[i:j].copy()
                o[i:j] = run[np.argsort(P[run, 1], kind="mergesort")]
            else:
                for q in range(i + 1, j):
                    v = o[q]
                    y = P[v, 1]
                    r = q
                    while r > i and P[o[r - 1], 1] > y:
                        o[r] = o[r - 1]
                        r -= 1
                    o[r] = v
            i = j
        order[:m] = o
        return
    for i in range(m):
        x = P[i, 0]
        y = P[i, 1]
        j = i
        while j > 0 and (P[order[j - 1], 0] > x
                         or (P[order[j - 1], 0] == x and P[order[j - 1], 1] > y)):
            order[j] = order[j - 1]
            j -= 1
        order[j] = i


#: Relative error bound of the float orientation determinant (Shewchuk's ccwerrboundA).
_CCW_ERRBOUND = (3.0 + 16.0 * 2.0**-53) * 2.0**-53


@numba.njit(cache=True)
def _turn_sign(ax, ay, bx, by, cx, cy):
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


@numba.njit(cache=True)
def _chain(P, H, order, certified):
    """Andrew's monotone chain over the points ``P`` into the scratch ``H`` (>= 2 m + 1 rows):
    the closed counter-clockwise hull ring ``H[:k]`` (``H[k - 1] == H[0]``, collinear points
    dropped), starting at the lexicographically smallest point; returns ``k``.

    ``certified``: each turn by :func:`_turn_sign`; a turn too close to call returns -1.
    Otherwise the plain float determinant (``<= 0`` pops)."""
    m = P.shape[0]
    _lex_order(P, order)
    k = 0
    for half in range(2):
        t = 2 if half == 0 else k + 1
        for q in range(m) if half == 0 else range(m - 2, -1, -1):
            px = P[order[q], 0]
            py = P[order[q], 1]
            while k >= t:
                if certified:
                    sg = _turn_sign(H[k - 2, 0], H[k - 2, 1], H[k - 1, 0], H[k - 1, 1], px, py)
                    if sg == 0:
                        return -1
                    if sg > 0:
                        break
                elif ((H[k - 1, 0] - H[k - 2, 0]) * (py - H[k - 2, 1])
                      - (H[k - 1, 1] - H[k - 2, 1]) * (px - H[k - 2, 0])) > 0.0:
                    break
                k -= 1
            H[k, 0] = px
            H[k, 1] = py
            k += 1
    return k


@numba.njit(cache=True)
def _hull_buf(P, out, w, H, order):
    """:func:`_hull_into` with caller-provided scratch arrays ``H`` (>= 2 m + 1 rows) and
    ``order`` (>= m entries), so that many small hulls allocate nothing."""
    k = _chain(P, H, order, False)
    for i in range(k):
        out[w + i, 0] = H[i, 0]
        out[w + i, 1] = H[i, 1]
    return w + k


@numba.njit(cache=True)
def _hull_into(P, out, w):
    """Monotone-chain convex hull of the points ``P`` written as a closed CCW ring into
    ``out[w:]``; returns the new write position.  Collinear points are dropped."""
    m = P.shape[0]
    return _hull_buf(P, out, w, np.empty((2 * m + 1, 2)), np.empty(m, dtype=np.int64))


@numba.njit(cache=True)
def _hull_rings(xy, offsets):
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
            out[w + q, 0] = H[(j0 + q) % (k - 1), 0]
            out[w + q, 1] = H[(j0 + q) % (k - 1), 1]
        out[w + k - 1, 0] = H[j0, 0]
        out[w + k - 1, 1] = H[j0, 1]
        w += k
        roff[i + 1] = w
    return out[:w], roff, ok


@numba.njit(cache=True)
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
        v = dx * (K[q, 1] - ay) - dy * (K[q, 0] - ax)
        if strict:
            if v <= tol:
                return False
        elif v < -tol:
            return False
    return True


@numba.njit(cache=True)
def _sees_edge(A, i, n, kx, ky):
    """True when ``k`` lies strictly right of edge i -> i + 1 of the cyclic polygon A[:n]."""
    j = i + 1 if i + 1 < n else 0
    return ((A[j, 0] - A[i, 0]) * (ky - A[i, 1]) - (A[j, 1] - A[i, 1]) * (kx - A[i, 0])) < 0.0


@numba.njit(cache=True)
def _hull_convex_plus(V, K, out, w, A, B):
    r""":math:`\mathrm{conv}(V\cup K)` for the vertices ``V`` (L, 2) of a convex polygon in CCW
    order (open; L >= 2) and a few points ``K``, in O(L |K|) without sorting: each point of K
    outside the current polygon replaces the chain of edges it sees (a single chain, as the
    polygon is convex), then one stack pass from the lexicographically smallest vertex drops
    every vertex without a strict left turn.  Written as :func:`_hull_buf` writes it: the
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
        a2 += (V[q, 0] - V[0, 0]) * (V[j, 1] - V[0, 1]) - (V[q, 1] - V[0, 1]) * (V[j, 0] - V[0, 0])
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
        while _sees_edge(A, (j + 1) % n, n, kx, ky):
            j = (j + 1) % n
        c = 0
        q = (j + 1) % n
        while True:  # keep vertices j + 1 .. first, then k
            B[c, 0] = A[q, 0]
            B[c, 1] = A[q, 1]
            c += 1
            if q == first:
                break
            q = (q + 1) % n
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
        i = (i0 + q) % n
        px = A[i, 0]
        py = A[i, 1]
        while k >= w + 2 and ((out[k - 1, 0] - out[k - 2, 0]) * (py - out[k - 2, 1])
                              - (out[k - 1, 1] - out[k - 2, 1]) * (px - out[k - 2, 0])) <= 0.0:
            k -= 1
        out[k, 0] = px
        out[k, 1] = py
        k += 1
    return k


@numba.njit(cache=True)
def _run_hull(buf, nk, L, out, w, H, order):
    """Hull of ``buf[:nk + L]`` = K followed by the L vertices of a convex run (a convex CCW
    polygon once closed by its chord) by :func:`_hull_convex_plus`, sorted if degenerate."""
    if L < 3:  # one edge: 2 + |K| points, sorted
        return _hull_buf(buf[:nk + L], out, w, H, order)
    half = H.shape[0] // 2
    w2 = _hull_convex_plus(buf[nk:nk + L], buf[:nk], out, w, H[:half], H[half:2 * half])
    if w2 < 0:
        w2 = _hull_buf(buf[:nk + L], out, w, H, order)
    return w2


@numba.njit(cache=True)
def _cap_run_end(xy, s, m, start, t):
    """End vertex ``e`` of the longest chain of edges t .. e - 1 of the ring (vertex q is
    ``xy[s + (start + q) % m]``) that turns left at every inner vertex with total turn below
    pi (the direction of every edge stays strictly left of edge t's): a convex arc, whose
    hull is the polygon of its vertices."""
    a = s + (start + t) % m
    b = s + (start + t + 1) % m
    ex = xy[b, 0] - xy[a, 0]
    ey = xy[b, 1] - xy[a, 1]
    e = t + 1
    while e < m:
        v0 = s + (start + e - 1) % m
        v1 = s + (start + e) % m
        v2 = s + (start + e + 1) % m
        dx = xy[v2, 0] - xy[v1, 0]
        dy = xy[v2, 1] - xy[v1, 1]
        cr = (xy[v1, 0] - xy[v0, 0]) * dy - (xy[v1, 1] - xy[v0, 1]) * dx
        if cr <= 0.0 or ex * dy - ey * dx <= 0.0:
            break
        e += 1
    return e


@numba.njit(cache=True)
def _cap_inside(xy, s, m, start, t, e):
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
    for q in range(e + 1, t + m):
        v = s + (start + q) % m
        if dx * (xy[v, 1] - ay) - dy * (xy[v, 0] - ax) <= tol:
            return False
    return True


@numba.njit(cache=True)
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

    First a run is tried as a convex arc (:func:`_cap_run_end`: left turns, total turn below
    pi) whose cap, the hull of the arc, lies in the polygon (:func:`_cap_inside`).  Then
    :math:`\mathrm{conv}(K\cup run)` is one piece: it contains every
    :math:`\mathrm{conv}(K\cup e)` of the run, and it lies in :math:`SH_K(P)`, which is
    starshaped w.r.t. every point of conv(K) and contains the cap, so the union is unchanged.
    Such arcs need no condition on K: the arcs that face K, one piece per edge before.
    """
    nk = K.shape[0]
    # start at a reflex vertex so that no run wraps around the ring's first vertex
    start = 0
    for j in range(m):
        p = s + (j - 1) % m
        c = s + j
        nx = s + (j + 1) % m
        cr = ((xy[c, 0] - xy[p, 0]) * (xy[nx, 1] - xy[c, 1])
              - (xy[c, 1] - xy[p, 1]) * (xy[nx, 0] - xy[c, 0]))
        if cr < 0.0:
            start = j
            break
    buf = np.empty((nk + m + 1, 2))
    buf[:nk] = K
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
            e = _cap_run_end(xy, s, m, start, t)
            if e - t < 2:
                e = t + 1
            elif not _cap_inside(xy, s, m, start, t, e):
                no_cap = e
                e = t + 1
            else:  # one piece for the run: its hull lies in the polygon
                L = e - t + 1
                for q in range(L):
                    v = s + (start + t + q) % m
                    buf[nk + q, 0] = xy[v, 0]
                    buf[nk + q, 1] = xy[v, 1]
                w = _run_hull(buf, nk, L, out, w, H, order)
                r += 1
                roff[r] = w
                t = e
                continue
        turn = 0.0
        if _k_left_of(K, xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1], True):
            while e < m:
                v0 = s + (start + e - 1) % m
                v1 = s + (start + e) % m
                v2 = s + (start + e + 1) % m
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
        L = e - t + 1
        for q in range(L):
            v = s + (start + t + q) % m
            buf[nk + q, 0] = xy[v, 0]
            buf[nk + q, 1] = xy[v, 1]
        w = _run_hull(buf, nk, L, out, w, H, order)
        r += 1
        roff[r] = w
        t = e
    return w, r


@numba.njit(cache=True)
def _star_hull_rings(xy, offsets, convex, K, all_edges=False):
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
            w2 = _hull_convex_plus(xy[s:s + m], K, out, w, H[:half], H[half:2 * half])
            if w2 < 0:  # numerically degenerate: sort
                P = np.empty((m + nk, 2))
                P[:m] = xy[s:s + m]
                P[m:] = K
                w2 = _hull_buf(P, out, w, H, order)
            w = w2
            r += 1
            roff[r] = w
            continue
        if all_edges:
            w, r = _run_pieces_into(xy, s, m, K, out, roff, w, r, H, order)
            continue
        buf[:nk] = K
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
                w = _hull_buf(buf, out, w, H, order)
                r += 1
                roff[r] = w
    return out[:w], roff[:r + 1]


@numba.njit(cache=True)
def _ray_hit(cx, cy, ux, uy, ax, ay, bx, by):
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


@numba.njit(cache=True)
def _pseudo_angle(dx, dy):
    r"""A strictly increasing function of ``atan2(dy, dx)`` on :math:`(-\pi, \pi]`, with
    values in (-2, 2] (the diamond angle: no transcendental call); for ordering only."""
    s = abs(dx) + abs(dy)
    if s == 0.0:
        return 0.0
    q = dx / s
    return 1.0 - q if dy >= 0.0 else q - 1.0


@numba.njit(cache=True)
def _same_point(ax, ay, bx, by):
    """Points equal up to a relative 1e-12 (the envelope's duplicate-vertex test)."""
    return abs(bx - ax) + abs(by - ay) <= 1e-12 * (1.0 + abs(bx) + abs(by))


@numba.njit(cache=True)
def _merge_radial(A, tA, B, tB, cx, cy, out, tout, w):
    r"""Upper envelope about ``c`` of two closed radial polygons (vertices sorted by angle
    ``tA``/``tB``, given as :func:`_pseudo_angle` values, not closed): the boundary of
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
                pbx, pby = _ray_hit(cx, cy, ux, uy, B[(j - 1) % nb, 0], B[(j - 1) % nb, 1],
                                    B[j % nb, 0], B[j % nb, 1])
            else:
                pbx = B[j, 0]
                pby = B[j, 1]
                pax, pay = _ray_hit(cx, cy, ux, uy, A[(i - 1) % na, 0], A[(i - 1) % na, 1],
                                    A[i % na, 0], A[i % na, 1])
            # radii compared squared: ra - rb > 1e-12 (ra + rb) iff
            # ra^2 - rb^2 > 1e-12 (ra + rb)^2 = 1e-12 (ra^2 + rb^2 + 2 sqrt(ra^2 rb^2))
            ra2 = (pax - cx) * (pax - cx) + (pay - cy) * (pay - cy)
            rb2 = (pbx - cx) * (pbx - cx) + (pby - cy) * (pby - cy)
            tol = 1e-12 * (ra2 + rb2 + 2.0 * math.sqrt(ra2 * rb2))
            s = 1 if ra2 - rb2 > tol else (-1 if rb2 - ra2 > tol else 0)
        else:
            s = first_s
        if started and prev_s * s < 0:
            # the farther polygon changes inside the interval: add the edges' crossing
            a0x = A[ia_prev % na, 0]
            a0y = A[ia_prev % na, 1]
            a1x = A[(ia_prev + 1) % na, 0]
            a1y = A[(ia_prev + 1) % na, 1]
            b0x = B[ib_prev % nb, 0]
            b0y = B[ib_prev % nb, 1]
            b1x = B[(ib_prev + 1) % nb, 0]
            b1y = B[(ib_prev + 1) % nb, 1]
            dax = a1x - a0x
            day = a1y - a0y
            dbx = b1x - b0x
            dby = b1y - b0y
            den = dax * dby - day * dbx
            if den != 0.0:
                tt = ((b0x - a0x) * dby - (b0y - a0y) * dbx) / den
                out[w, 0] = a0x + tt * dax
                out[w, 1] = a0y + tt * day
                tout[w] = _pseudo_angle(out[w, 0] - cx, out[w, 1] - cy)
                w += 1
        if th >= 1e300:
            break
        if not started:
            first_s = s
            started = True
        # a vertex equal to the last one written (both polygons' copy of a shared vertex,
        # e.g. a kernel point) is written once
        if fromA:
            if s >= 0 and not (w > w0 and _same_point(out[w - 1, 0], out[w - 1, 1],
                                                      A[i, 0], A[i, 1])):
                out[w, 0] = A[i, 0]
                out[w, 1] = A[i, 1]
                tout[w] = th
                w += 1
            ia_prev = i
            i += 1
        else:
            if s <= 0 and not (w > w0 and _same_point(out[w - 1, 0], out[w - 1, 1],
                                                      B[j, 0], B[j, 1])):
                out[w, 0] = B[j, 0]
                out[w, 1] = B[j, 1]
                tout[w] = th
                w += 1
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


@numba.njit(cache=True)
def _radial_envelope(xy, offsets, cx, cy):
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
            t = _pseudo_angle(xy[s + q, 0] - cx, xy[s + q, 1] - cy)
            tring[q] = t
            if t < tmin:
                tmin = t
                k0 = q
        for q in range(m):
            qq = (k0 + q) % m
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


@numba.njit(cache=True)
def _star_flags(xy, offsets, xr, atol):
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


@numba.njit(cache=True)
def _perimeter_of_hull(P):
    """Perimeter of the convex hull of the points ``P`` (m, 2)."""
    out = np.empty((2 * P.shape[0] + 2, 2))
    k = _hull_into(P, out, 0)
    per = 0.0
    for i in range(k - 1):
        per += math.hypot(out[i + 1, 0] - out[i, 0], out[i + 1, 1] - out[i, 1])
    return per


@numba.njit(cache=True)
def _side_detours(xy, r0, rg):
    r"""Detour lengths around the convex hull :math:`H` of the points ``xy`` on each side of the
    directed line :math:`l(r^0, r^g)`.

    Returns ``(meets, d_left, d_right)``: ``meets`` is True when :math:`H` meets the segment
    :math:`[r^0, r^g]` (in particular when it contains :math:`r^0`); the detour on side
    :math:`s` is :math:`\mathrm{per}(\mathrm{conv}(\{r^0, r^g\}\cup(H\cap\Pi_s)))-\lVert r^g-r^0
    \rVert`, the length of the taut string from :math:`r^0` to :math:`r^g` around :math:`H` in
    the half-plane :math:`\Pi_s` (left: :math:`(r^g-r^0)\times(x-r^0) > 0`).  Both are 0 when
    ``meets`` is False.
    """
    # bounding boxes disjoint: H cannot meet the segment (nor contain r0); no hull needed
    if (xy[:, 0].max() < min(r0[0], rg[0]) or xy[:, 0].min() > max(r0[0], rg[0])
            or xy[:, 1].max() < min(r0[1], rg[1]) or xy[:, 1].min() > max(r0[1], rg[1])):
        return False, 0.0, 0.0
    dx = rg[0] - r0[0]
    dy = rg[1] - r0[1]
    L = math.hypot(dx, dy)
    if L > 0.0:
        # every point clearly on one side of the line through r0 and rg: H is too, so it
        # cannot meet the segment (margin 1e-9 of the scale, far above rounding); no hull
        lo = math.inf
        hi = -math.inf
        scale = 0.0
        for i in range(xy.shape[0]):
            ex = xy[i, 0] - r0[0]
            ey = xy[i, 1] - r0[1]
            c = dx * ey - dy * ex
            lo = min(lo, c)
            hi = max(hi, c)
            scale = max(scale, abs(ex) + abs(ey))
        tol = 1e-9 * L * (scale + L)
        if lo > tol or hi < -tol:
            return False, 0.0, 0.0
    hull = np.empty((2 * xy.shape[0] + 2, 2))
    k = _hull_into(xy, hull, 0)  # closed CCW ring, k - 1 distinct vertices
    # Cyrus-Beck: clip the segment r0 + t (rg - r0), t in [0, 1], against H's inner half-planes
    t_lo = 0.0
    t_hi = 1.0
    meets = k >= 4
    for i in range(k - 1):
        ex = hull[i + 1, 0] - hull[i, 0]
        ey = hull[i + 1, 1] - hull[i, 1]
        # inside: ex * (y - ay) - ey * (x - ax) >= 0, linear in t: a + b t >= 0
        a = ex * (r0[1] - hull[i, 1]) - ey * (r0[0] - hull[i, 0])
        b = ex * dy - ey * dx
        if b == 0.0:
            if a < 0.0:
                meets = False
                break
        elif b > 0.0:
            t_lo = max(t_lo, -a / b)
        else:
            t_hi = min(t_hi, -a / b)
        if t_lo > t_hi:
            meets = False
            break
    if not meets or L == 0.0:
        return meets, 0.0, 0.0
    res = np.zeros(2)
    pts = np.empty((2 * k + 2, 2))
    for side in range(2):
        sg = 1.0 if side == 0 else -1.0
        m = 0
        pts[m, 0] = r0[0]
        pts[m, 1] = r0[1]
        pts[m + 1, 0] = rg[0]
        pts[m + 1, 1] = rg[1]
        m = 2
        for i in range(k - 1):
            sa = sg * (dx * (hull[i, 1] - r0[1]) - dy * (hull[i, 0] - r0[0]))
            sb = sg * (dx * (hull[i + 1, 1] - r0[1]) - dy * (hull[i + 1, 0] - r0[0]))
            if sa > 0.0:
                pts[m, 0] = hull[i, 0]
                pts[m, 1] = hull[i, 1]
                m += 1
            if (sa > 0.0) != (sb > 0.0) and sa != sb:
                tt = sa / (sa - sb)
                pts[m, 0] = hull[i, 0] + tt * (hull[i + 1, 0] - hull[i, 0])
                pts[m, 1] = hull[i, 1] + tt * (hull[i + 1, 1] - hull[i, 1])
                m += 1
        res[side] = max(L, _perimeter_of_hull(pts[:m]) - L)
    return True, res[0], res[1]


@numba.njit(cache=True)
def _rings_near_segment(xy, offsets, ax, ay, bx, by, w):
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
            d1 = dx * (py - ay) - dy * (px - ax)
            d2 = dx * (qy - ay) - dy * (qx - ax)
            ex = qx - px
            ey = qy - py
            d3 = ex * (ay - py) - ey * (ax - px)
            d4 = ex * (by - py) - ey * (bx - px)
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


@numba.njit(cache=True)
def _seg_d2(ax, ay, bx, by, cx, cy, dx, dy):
    """Squared distance between the segments [a, b] and [c, d] (0 when they cross)."""
    o1 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    o2 = (bx - ax) * (dy - ay) - (by - ay) * (dx - ax)
    o3 = (dx - cx) * (ay - cy) - (dy - cy) * (ax - cx)
    o4 = (dx - cx) * (by - cy) - (dy - cy) * (bx - cx)
    if ((o1 > 0.0 and o2 < 0.0) or (o1 < 0.0 and o2 > 0.0)) and (
            (o3 > 0.0 and o4 < 0.0) or (o3 < 0.0 and o4 > 0.0)):
        return 0.0
    return min(point_segment_d2(ax, ay, cx, cy, dx, dy), point_segment_d2(bx, by, cx, cy, dx, dy),
               point_segment_d2(cx, cy, ax, ay, bx, by), point_segment_d2(dx, dy, ax, ay, bx, by))


@numba.njit(cache=True)
def _inside_ring(x, y, xy, s, e):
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


@numba.njit(cache=True)
def _rings_intersect(xy, offsets, A, B):
    r"""For each pair ``(A[k], B[k])`` of closed rings bounding polygons without holes: whether
    the polygons intersect (as shapely's ``intersects``: touching counts), conservatively.

    Boundaries within :math:`10^{-12}` of the scale of each other count as meeting; otherwise
    one polygon contains the other iff it contains one of its vertices.  Edges are taken in
    chunks of 8 with bounding boxes, and only the chunk pairs whose boxes come that close are
    compared edge by edge.  A pair reported True that GEOS would call disjoint is at most that
    close: it only merges two clusters that did not need it."""
    n = offsets.shape[0] - 1
    CH = 8
    nch = np.empty(n, dtype=np.int64)
    coff = np.zeros(n + 1, dtype=np.int64)
    for i in range(n):
        nch[i] = (offsets[i + 1] - offsets[i] - 1 + CH - 1) // CH
        coff[i + 1] = coff[i] + nch[i]
    cb = np.empty((coff[n], 4))
    scale = 0.0
    for i in range(n):
        for c in range(nch[i]):
            q0 = offsets[i] + c * CH
            q1 = min(q0 + CH, offsets[i + 1] - 1)
            x0 = math.inf
            y0 = math.inf
            x1 = -math.inf
            y1 = -math.inf
            for q in range(q0, q1 + 1):
                x0 = min(x0, xy[q, 0])
                y0 = min(y0, xy[q, 1])
                x1 = max(x1, xy[q, 0])
                y1 = max(y1, xy[q, 1])
            cb[coff[i] + c, 0] = x0
            cb[coff[i] + c, 1] = y0
            cb[coff[i] + c, 2] = x1
            cb[coff[i] + c, 3] = y1
            scale = max(scale, abs(x0), abs(y0), abs(x1), abs(y1))
    tol = 1e-12 * (1.0 + scale)
    tol2 = tol * tol
    out = np.zeros(A.shape[0], dtype=np.bool_)
    for k in range(A.shape[0]):
        i = A[k]
        j = B[k]
        hit = False
        for ci in range(nch[i]):
            bi = coff[i] + ci
            for cj in range(nch[j]):
                bj = coff[j] + cj
                if (cb[bi, 0] > cb[bj, 2] + tol or cb[bj, 0] > cb[bi, 2] + tol
                        or cb[bi, 1] > cb[bj, 3] + tol or cb[bj, 1] > cb[bi, 3] + tol):
                    continue
                p0 = offsets[i] + ci * CH
                p1 = min(p0 + CH, offsets[i + 1] - 1)
                r0 = offsets[j] + cj * CH
                r1 = min(r0 + CH, offsets[j + 1] - 1)
                for p in range(p0, p1):
                    for r in range(r0, r1):
                        if _seg_d2(xy[p, 0], xy[p, 1], xy[p + 1, 0], xy[p + 1, 1], xy[r, 0],
                                   xy[r, 1], xy[r + 1, 0], xy[r + 1, 1]) <= tol2:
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
            hit = (_inside_ring(xy[si, 0], xy[si, 1], xy, sj, offsets[j + 1])
                   or _inside_ring(xy[sj, 0], xy[sj, 1], xy, si, offsets[i + 1]))
        out[k] = hit
    return out


@numba.njit(cache=True)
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


@numba.njit(cache=True)
def _gap_rings(lo, hi, px, py, rbase, hp):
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
        b = ms[q + 1] if q + 1 < k else ms[first] + _TWO_PI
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


# ---------------------------------------------------------------------------------------------
# small vectorised helpers
# ---------------------------------------------------------------------------------------------

_SQRT3 = math.sqrt(3.0)
#: Fraction of the inscribed radius used by the kernel triangle's circumradius.
_TRIANGLE_FILL = 0.9
#: Unit vectors from the kernel triangle's centre to its vertices (first one upwards).
_TRIANGLE_DIRS = np.column_stack([np.cos(math.pi / 2 + 2.0 * math.pi * np.arange(3) / 3.0),
                                  np.sin(math.pi / 2 + 2.0 * math.pi * np.arange(3) / 3.0)])
_TRIANGLE_DIRS.setflags(write=False)


def _filled(geoms: np.ndarray) -> np.ndarray:
    """Polygons bounded by the exterior rings of ``geoms`` (holes filled), oriented CCW."""
    return shapely.orient_polygons(shapely.polygons(shapely.get_exterior_ring(geoms)))


def _parts(arr: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``shapely.get_parts(arr, return_index=True)``, without the call when every item is a
    Polygon already (the common case)."""
    if (shapely.get_type_id(arr) == 3).all():
        return arr, np.arange(len(arr))
    return shapely.get_parts(arr, return_index=True)


def _ring_arrays(polys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Flat exterior-ring coordinates (closed rings) and per-ring offsets."""
    rings = shapely.get_exterior_ring(polys)
    xy, idx = shapely.get_coordinates(rings, return_index=True)
    counts = np.bincount(idx, minlength=len(polys))
    offsets = np.zeros(len(polys) + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    return np.ascontiguousarray(xy, dtype=np.float64), offsets


def _as_polygon_array(polygons, what: str = "polygons", known=None,
                      types_checked: bool = False) -> np.ndarray:
    """Validate a sequence of shapely polygonal geometries and return an object array.

    ``known`` (boolean mask, optional) marks items already validated in an earlier call (same
    geometry): only their type is checked again, not validity, finiteness and area.
    ``types_checked``: ``polygons`` is the object array an earlier call returned (types
    checked there), so only the validity checks run.
    """
    if types_checked:
        arr = polygons
    else:
        arr = np.empty(len(polygons), dtype=object)
        for i, g in enumerate(polygons):
            arr[i] = g
    if len(arr) == 0:
        return arr
    if not types_checked:
        ok = shapely.is_geometry(arr)
        if not ok.all():
            i = int(np.flatnonzero(~ok)[0])
            raise InvalidObstacleError(f"{what}[{i}] is not a shapely geometry: {arr[i]!r}")
        tid = shapely.get_type_id(arr)
        bad = (tid != 3) & (tid != 6)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise InvalidObstacleError(
                f"{what}[{i}] must be a Polygon or MultiPolygon, got {arr[i].geom_type}")
    idx = np.arange(len(arr)) if known is None else np.flatnonzero(~np.asarray(known, bool))
    if len(idx) == 0:
        return arr
    sub = arr[idx]
    xy = shapely.get_coordinates(sub)
    if not np.isfinite(xy).all():
        raise InvalidObstacleError(f"{what} contain non-finite coordinates")
    valid = shapely.is_valid(sub)
    if not valid.all():
        i = int(idx[np.flatnonzero(~valid)[0]])
        raise InvalidObstacleError(
            f"{what}[{i}] is not a valid polygon ({shapely.is_valid_reason(arr[i])})")
    area = shapely.area(sub)
    if (area <= 0).any():
        i = int(idx[np.flatnonzero(area <= 0)[0]])
        raise InvalidObstacleError(f"{what}[{i}] has zero area (empty or degenerate)")
    return arr


def _point(x, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float).reshape(-1)
    if a.shape != (2,) or not np.isfinite(a).all():
        raise InvalidParameterError(f"{name} must be a finite 2-vector, got {x!r}")
    return a


# ---------------------------------------------------------------------------------------------
# star hull, kernels, admissible kernel
# ---------------------------------------------------------------------------------------------


def _hull_pieces(polys: np.ndarray, xy: np.ndarray, offsets: np.ndarray, convex: np.ndarray,
                 K: np.ndarray) -> np.ndarray:
    r"""Convex pieces whose union is :math:`SH_K(\bigcup_i P_i)` for CCW filled polygons ``polys``.

    Convex :math:`P`: :math:`\mathrm{conv}(K\cup P)`.  Otherwise :math:`P` and
    :math:`\mathrm{conv}(K\cup e)` for each edge :math:`e` with some kernel point on or outside
    its supporting line: an edge seen from inside by every kernel point adds nothing that the
    other edges' hulls and :math:`P` do not already cover.
    """
    if len(polys) == 0:
        return np.empty(0, dtype=object)
    ring_xy, roff = _star_hull_rings(xy, offsets, convex, np.ascontiguousarray(K, dtype=float))
    hulls = shapely.from_ragged_array(shapely.GeometryType.POLYGON, ring_xy,
                                      (roff, np.arange(len(roff), dtype=np.int64)))
    if convex.all():
        return hulls
    return np.concatenate([polys[~convex], hulls])


def _largest_polygon(g) -> shapely.Polygon:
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
    parts = _as_polygon_array(shapely.get_parts(_as_polygon_array([polygon], "polygon")), "polygon")
    polys = _filled(parts)
    xy, off = _ring_arrays(polys)
    convex = _convex_flags(xy, off, 1e-12)
    pieces = _hull_pieces(polys, xy, off, convex, K)
    g = pieces[0] if len(pieces) == 1 else shapely.union_all(pieces)
    return _largest_polygon(g)


def polygon_kernel(polygon) -> shapely.Polygon:
    """Kernel of a polygon: the points w.r.t. which it is starshaped.

    For a simple polygon the kernel is the intersection of the inner half-planes of its edges
    (a convex polygon, possibly empty); computed by half-plane clipping in a numba kernel.
    A polygon with holes is not starshaped: its kernel is empty.
    """
    p = _as_polygon_array([polygon], "polygon")[0]
    if p.geom_type != "Polygon" or len(p.interiors) > 0:
        return shapely.Polygon()
    p = shapely.orient_polygons(p)
    return _kernel_of_ring(np.ascontiguousarray(shapely.get_coordinates(p.exterior),
                                                dtype=np.float64))


def _kernel_of_ring(ring: np.ndarray) -> shapely.Geometry:
    """Kernel polygon of the simple polygon bounded by the closed CCW ``ring`` (empty polygon
    when the kernel is empty); the tail of :func:`polygon_kernel`."""
    kv = _ring_kernel(ring)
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
    x = _point(xr, "xr")
    p = shapely.orient_polygons(p)
    ring = np.ascontiguousarray(shapely.get_coordinates(p.exterior), dtype=np.float64)
    return bool(_star_flags(ring, np.array([0, len(ring)], dtype=np.int64), x[None, :], atol)[0])


def _box_polygon(box) -> shapely.Polygon:
    if isinstance(box, shapely.Geometry):
        return box
    b = np.asarray(box, dtype=float).reshape(-1)
    if b.shape != (4,) or not np.isfinite(b).all() or b[2] <= b[0] or b[3] <= b[1]:
        raise InvalidParameterError(f"box must be (xmin, ymin, xmax, ymax), got {box!r}")
    return shapely.box(*b)


def _fan_radii(box: shapely.Polygon, X: np.ndarray) -> tuple[np.ndarray, list[float]]:
    """The box's bounds and, per exclusion point, the fans' base radius (1.05 x the distance
    to the farthest box corner)."""
    b = np.asarray(box.bounds)
    x0, y0, x1, y1 = b.tolist()
    return b, [1.05 * max(math.hypot(cx - px, cy - py)
                          for cx, cy in ((x0, y0), (x1, y0), (x1, y1), (x0, y1)))
               for px, py in X.tolist()]


def _kernel_from_extents(ext: Sequence[np.ndarray], X: np.ndarray, box: shapely.Polygon,
                         clip: bool = True, half_plane: np.ndarray | None = None,
                         radii: tuple[np.ndarray, list[float]] | None = None):
    """Admissible kernel: the intersection over the exclusion points of their gap fans
    (:func:`_gap_rings`), clipped to ``box`` when ``clip`` (else it reaches a little beyond
    it).  One overlay for two exclusion points instead of one difference per point.
    ``half_plane = (qx, qy, nx, ny)`` (not containing the first exclusion point) restricts the
    result to ``n . (p - q) >= 0``, cut from the first point's fans without an overlay.
    ``radii``: :func:`_fan_radii` of ``box`` and ``X``, when the caller has it already."""
    b, rbases = _fan_radii(box, X) if radii is None else radii
    hp = np.zeros(4) if half_plane is None else np.asarray(half_plane, dtype=float)
    AK = None
    for e, x, rbase in zip(ext, X, rbases, strict=True):
        status, rxy, roff = _gap_rings(np.ascontiguousarray(e[:, 0]),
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
    arr = _as_polygon_array(polygons)
    X = np.asarray(exclusion_points, dtype=float).reshape(-1, 2)
    if len(arr) == 0 or len(X) == 0:
        return B
    polys = _filled(shapely.get_parts(arr))
    xy, off = _ring_arrays(polys)
    ext = [_angle_extents(xy, off, float(x[0]), float(x[1])) for x in X]
    return _kernel_from_extents(ext, X, B)


def kernel_triangle(centre, distance: float, epsilon: float) -> np.ndarray:
    r"""Equilateral kernel triangle centred at ``centre`` (vertices (3, 2)).

    Side :math:`\min(\varepsilon_K,\ 0.9\sqrt3\,d)`: its circumradius side/√3 is at most
    :math:`0.9d`, so the whole triangle lies in the open disc of radius ``distance`` about the
    centre (the selection set's inscribed circle).
    """
    c = _point(centre, "centre")
    side = min(float(epsilon), _TRIANGLE_FILL * _SQRT3 * float(distance))
    return c + (side / _SQRT3) * _TRIANGLE_DIRS


# ---------------------------------------------------------------------------------------------
# convex decomposition and the fallback star world
# ---------------------------------------------------------------------------------------------


@numba.njit(cache=True)
def _turn_ok(V, p, q, r, tol):
    """True when p -> q -> r does not turn right (up to the relative tolerance ``tol``)."""
    e1x = V[q, 0] - V[p, 0]
    e1y = V[q, 1] - V[p, 1]
    e2x = V[r, 0] - V[q, 0]
    e2y = V[r, 1] - V[q, 1]
    cr = e1x * e2y - e1y * e2x
    return cr >= -tol * math.hypot(e1x, e1y) * math.hypot(e2x, e2y)


@numba.njit(cache=True)
def _hertel_mehlhorn(V, tri, twin, tol):
    """Hertel-Mehlhorn merge of a triangulation into convex pieces.

    ``V`` (nv, 2) vertices, ``tri`` (nt, 3) CCW triangles (vertex ids), ``twin`` (3 nt,) the
    opposite half-edge of half-edge ``3 t + j`` (edge ``tri[t, j] -> tri[t, (j + 1) % 3]``) or
    -1 on the boundary.  A diagonal is removed when the merged face stays convex at both of its
    ends (turn >= -tol, relative).  Returns the pieces as closed rings (flat (m, 2) + offsets).
    """
    nh = twin.shape[0]
    nxt = np.empty(nh, dtype=np.int64)
    prv = np.empty(nh, dtype=np.int64)
    org = np.empty(nh, dtype=np.int64)
    alive = np.ones(nh, dtype=np.bool_)
    for t in range(nh // 3):
        for j in range(3):
            h = 3 * t + j
            nxt[h] = 3 * t + (j + 1) % 3
            prv[h] = 3 * t + (j + 2) % 3
            org[h] = tri[t, j]
    for h in range(nh):
        g = twin[h]
        if g < h or not alive[h]:
            continue
        # h: u -> v, g: v -> u; merged boundary ... prv[h] -> nxt[g] ... prv[g] -> nxt[h] ...
        u = org[h]
        v = org[g]
        a = org[prv[h]]
        b = org[nxt[nxt[g]]]  # destination of nxt[g]
        c = org[prv[g]]
        d = org[nxt[nxt[h]]]  # destination of nxt[h]
        if not (_turn_ok(V, a, u, b, tol) and _turn_ok(V, c, v, d, tol)):
            continue
        ph = prv[h]
        nh_ = nxt[h]
        pg = prv[g]
        ng = nxt[g]
        nxt[ph] = ng
        prv[ng] = ph
        nxt[pg] = nh_
        prv[nh_] = pg
        alive[h] = False
        alive[g] = False
    seen = np.zeros(nh, dtype=np.bool_)
    out = np.empty((2 * nh, 2))
    off = np.zeros(nh + 1, dtype=np.int64)
    w = 0
    r = 0
    for h in range(nh):
        if not alive[h] or seen[h]:
            continue
        s = w
        e = h
        while not seen[e]:
            seen[e] = True
            out[w, 0] = V[org[e], 0]
            out[w, 1] = V[org[e], 1]
            w += 1
            e = nxt[e]
        out[w, 0] = out[s, 0]
        out[w, 1] = out[s, 1]
        w += 1
        r += 1
        off[r] = w
    return out[:w], off[:r + 1]


def convex_decomposition(polygon) -> list[shapely.Polygon]:
    """Cut a polygon (holes allowed) into convex pieces.

    Constrained Delaunay triangulation (``shapely.constrained_delaunay_triangles``) followed by
    Hertel-Mehlhorn merging: a diagonal shared by two pieces is removed whenever the merged piece
    stays convex at both ends of the diagonal.  At most four times the optimal number of pieces.
    The triangles' half-edges are paired with one sort (numpy) and merged in one numba kernel
    (:func:`_hertel_mehlhorn`) over a half-edge structure: linear in the number of vertices.
    """
    p = _as_polygon_array([polygon], "polygon")[0]
    return list(_convex_pieces(p))


def _convex_pieces(p) -> np.ndarray:
    """Convex pieces of a valid polygon as a shapely array (see :func:`convex_decomposition`)."""
    tris = shapely.get_parts(shapely.constrained_delaunay_triangles(p))
    tris = tris[shapely.area(tris) > 0]
    if len(tris) == 0:
        return np.empty(0, dtype=object)
    tris = shapely.orient_polygons(tris)
    txy = shapely.get_coordinates(shapely.get_exterior_ring(tris)).reshape(len(tris), 4, 2)[:, :3]
    uniq, inv = np.unique(txy.reshape(-1, 2), axis=0, return_inverse=True)
    tri = np.ascontiguousarray(inv.reshape(-1, 3), dtype=np.int64)
    nv = np.int64(len(uniq))
    a = tri.reshape(-1)
    b = np.roll(tri, -1, axis=1).reshape(-1)
    key = a * nv + b
    order = np.argsort(key)
    sk = key[order]
    rev = b * nv + a
    pos = np.minimum(np.searchsorted(sk, rev), len(sk) - 1)
    twin = np.where(sk[pos] == rev, order[pos], -1).astype(np.int64)
    ring_xy, off = _hertel_mehlhorn(np.ascontiguousarray(uniq, dtype=np.float64), tri, twin,
                                    1e-12)
    return shapely.from_ragged_array(shapely.GeometryType.POLYGON, ring_xy,
                                     (off, np.arange(len(off), dtype=np.int64)))


def _interior_point_off_segment(poly, seg, w: float, tol: float) -> np.ndarray:
    """A point well inside ``poly`` (convex or a kernel), off the strip of half-width w
    around ``seg`` when possible: the centroid, else the inscribed-circle centre."""
    c = np.asarray(poly.centroid.coords[0])
    if seg is None or shapely.distance(seg, shapely.Point(c)) > w:
        return c
    S = poly.difference(shapely.buffer(seg, w, quad_segs=2))
    if S.is_empty:
        S = poly
    return np.asarray(shapely.maximum_inscribed_circle(S, tol).coords[0])


def fallback_star_world(polygons, r0, rg, *, rho: float = 0.0, reason: str = "",
                        owners: Sequence[int] | None = None) -> StarWorld:
    r"""Star world with :math:`\mathcal F^\star = \mathcal F^\rho` (paper, section V).

    Every obstacle that is starshaped (no holes, kernel with interior) is kept, with its
    reference point inside its kernel; every other one is cut into convex pieces
    (:func:`convex_decomposition`), each with its centroid as reference point.  The obstacles
    may intersect: status ``"fallback"``; the free space is exactly the input one.
    """
    arr = _as_polygon_array(polygons)
    r0 = _point(r0, "r0")
    rg = _point(rg, "rg")
    parts, pidx = _parts(arr)
    own = np.asarray(owners, dtype=int)[pidx] if owners is not None else pidx
    seg = shapely.linestrings(np.stack([r0, rg])) if np.any(r0 != rg) else None
    holes = shapely.get_num_interior_rings(parts)
    cxy, coff = _ring_arrays(parts)
    convex = _convex_flags(cxy, coff, 1e-12) & (holes == 0)
    res: list[list[StarObstacle] | None] = [None] * len(parts)
    # convex parts (most): strictly starshaped w.r.t. any interior point, no kernel needed;
    # centroids and the radial-graph check for all of them at once
    ci = np.flatnonzero(convex)
    if len(ci):
        Pc = shapely.orient_polygons(parts[ci])
        cen = shapely.get_coordinates(shapely.centroid(Pc))
        wc = 1e-3 * np.sqrt(shapely.area(Pc))
        if seg is not None:
            for k in np.flatnonzero(shapely.distance(seg, shapely.points(cen)) <= wc):
                cen[k] = _interior_point_off_segment(Pc[k], seg, wc[k], wc[k])
        rxy, roff = _ring_arrays(Pc)
        ok = _star_flags(rxy, roff, np.ascontiguousarray(cen), 0.0)
        for k in np.flatnonzero(ok):
            res[ci[k]] = [StarObstacle(Pc[k], cen[k].copy(), (int(own[ci[k]]),), False)]
    # the others: hole-free ones oriented and their rings taken in one call each
    rest = [i for i in range(len(parts)) if res[i] is None]
    hf = [i for i in rest if holes[i] == 0]
    oriented, rings = {}, {}
    if hf:
        Pfs = shapely.orient_polygons(parts[hf])
        fxy, foff = _ring_arrays(Pfs)
        for k, i in enumerate(hf):
            oriented[i] = Pfs[k]
            rings[i] = fxy[foff[k]:foff[k + 1]]
    areas = shapely.area(parts)
    for i in rest:
        P = parts[i]
        scale = math.sqrt(float(areas[i]))
        tol = 1e-3 * scale
        members = (int(own[i]),)
        if holes[i] == 0:
            Pf = oriented[i]
            # polygon_kernel(Pf) without re-validating a validated, oriented, hole-free part
            kern = _kernel_of_ring(rings[i])
            if not kern.is_empty and kern.area > 1e-10 * float(areas[i]):
                xr = _interior_point_off_segment(kern, seg, 1e-3 * scale, tol)
                if _ring_star_ok(rings[i], xr):  # = is_strictly_starshaped(Pf, xr)
                    res[i] = [StarObstacle(Pf, xr, members, False)]
                    continue
        pieces = shapely.orient_polygons(_convex_pieces(P))
        cen = shapely.get_coordinates(shapely.centroid(pieces))
        w = 1e-3 * np.sqrt(shapely.area(pieces))
        near = (shapely.distance(seg, shapely.points(cen)) <= w if seg is not None
                else np.zeros(len(pieces), bool))
        res[i] = [StarObstacle(piece, _interior_point_off_segment(piece, seg, wi, wi) if nr
                               else c, members, False)
                  for piece, c, wi, nr in zip(pieces, cen, w, near, strict=True)]
    out = [o for r in res for o in r]
    return StarWorld(tuple(out), float(rho), r0, rg, "fallback", reason, tuple(arr), {})


# ---------------------------------------------------------------------------------------------
# cluster and starify
# ---------------------------------------------------------------------------------------------


@numba.njit(cache=True)
def _component_labels(n, a, b):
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


def _intersecting_pairs(geoms: np.ndarray, fresh: np.ndarray | None = None,
                        rings: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Pairs (2, m) of distinct indices ``i < j`` whose polygons (no holes) intersect; with
    ``fresh`` (boolean mask) only the pairs with at least one fresh member.

    Bounding-box candidates from an STRtree, then :func:`_rings_intersect` over the candidate
    pairs (the pairs of ``tree.query(geoms, predicate="intersects")``, plus pairs whose
    boundaries come within 1e-12 of the scale).  ``rings``: the polygons' exterior rings
    (:func:`_ring_arrays`) when the caller has them."""
    a, b = shapely.STRtree(geoms).query(geoms)
    keep = a < b
    if fresh is not None:
        keep &= fresh[a] | fresh[b]
    a, b = a[keep], b[keep]
    if len(a) == 0:
        return np.stack([a, b])
    if rings is None:
        rings = _ring_arrays(geoms)
    hit = _rings_intersect(rings[0], rings[1], a, b)
    return np.stack([a[hit], b[hit]])


def _groups(n: int, pairs: np.ndarray) -> list[list[int]]:
    """Connected components (sorted lists, ordered by smallest index) of an edge list (2, m)."""
    labels = _component_labels(n, np.ascontiguousarray(pairs[0], dtype=np.int64),
                               np.ascontiguousarray(pairs[1], dtype=np.int64))
    comps: dict[int, list[int]] = {}  # label = smallest member: insertion order is sorted
    for i, lab in enumerate(labels.tolist()):
        comps.setdefault(lab, []).append(i)
    return list(comps.values())


class _Failure(Exception):
    """Internal: the star world cannot be completed; carries the fallback reason."""


@dataclass
class _Scene:
    polys: np.ndarray  # filled CCW polygons, one per part
    owner: np.ndarray  # input index of each part
    xy: np.ndarray
    offsets: np.ndarray
    convex: np.ndarray
    ext: np.ndarray  # (2, n, 2): angular extents of each part seen from r0 and from rg
    box: shapely.Polygon
    r0: np.ndarray
    rg: np.ndarray
    pts: np.ndarray  # shapely points r0, rg
    seg: shapely.Geometry
    epsilon: float
    rng: np.random.Generator | None  # jitter source; None: default_rng(0), made on first use
    prev_obs: list[tuple[set[int], np.ndarray]]  # previous world's (members, xr)
    in_strip: np.ndarray | None = None  # per part: meets the strip (computed once, on demand)
    bounds: np.ndarray | None = None  # per part: (xmin, ymin, xmax, ymax), on demand
    kernels: dict = field(default_factory=dict)  # part -> kernel vertices (_ring_kernel)
    X: np.ndarray = field(default_factory=lambda: np.zeros((2, 2)))  # rows r0, rg
    distinct: bool = True  # r0 != rg
    radii: tuple | None = None  # _fan_radii(box, X)
    seg5: np.ndarray = field(default_factory=lambda: np.zeros(5))  # r0, rg, strip half-width


def _part_ring(scene: _Scene, i: int) -> np.ndarray:
    """Closed CCW exterior ring of part ``i`` (a view into the scene's flat coordinates)."""
    return scene.xy[scene.offsets[i]:scene.offsets[i + 1]]


def _part_kernel(scene: _Scene, i: int) -> np.ndarray:
    """Kernel vertices of part ``i`` (:func:`_ring_kernel` of its ring), computed once."""
    kv = scene.kernels.get(i)
    if kv is None:
        kv = scene.kernels[i] = _ring_kernel(_part_ring(scene, i))
    return kv


def _ring_star_ok(ring: np.ndarray, xr: np.ndarray) -> bool:
    """:func:`is_strictly_starshaped` for a closed ring already known to bound a polygon
    without holes (no shapely round trip); a clockwise ring is reported False."""
    return bool(_star_flags(ring, np.array([0, len(ring)], dtype=np.int64),
                            np.ascontiguousarray(xr, dtype=np.float64).reshape(1, 2), 0.0)[0])


def _members(scene: _Scene, C: list[int]) -> tuple[int, ...]:
    return tuple(sorted({int(o) for o in scene.owner[C]}))


#: Radius, as a fraction of the kernel-triangle side epsilon, of the disc about rg that the
#: kernel search keeps out of the star hull as well (our addition; the exact admissible kernel
#: only keeps the point out, which can leave rg a centimetre from the hull and the robot
#: stalled beside its goal); dropped for a cluster that has no centre otherwise.
EXCLUSION_MARGIN = 1.0 / 3.0

#: Hysteresis of the side rule: the previous side is kept unless the other detour is shorter
#: by more than this fraction.
SIDE_HYSTERESIS = 0.15


def _line_side(r0: np.ndarray, rg: np.ndarray, x: np.ndarray) -> int:
    """+1 / -1 when ``x`` lies left / right of the directed line l(r0, rg), 0 on it."""
    c = (rg[0] - r0[0]) * (x[1] - r0[1]) - (rg[1] - r0[1]) * (x[0] - r0[0])
    return int(np.sign(c))


def _previous_side(scene: _Scene, C: list[int]) -> int:
    """Side of l(r0, rg) of the previous reference point of the same cluster: the previous star
    obstacle sharing the most members with ``C`` (ties: the smallest symmetric difference)."""
    if not scene.prev_obs:
        return 0
    mem = set(_members(scene, C))
    best, key = None, (0, 0)
    for m, xr in scene.prev_obs:
        k = (len(mem & m), -len(mem ^ m))
        if k[0] > 0 and (best is None or k > key):
            best, key = xr, k
    return 0 if best is None else _line_side(scene.r0, scene.rg, best)


def _preferred_side(scene: _Scene, C: list[int], sub_xy: np.ndarray) -> int:
    r"""Side of l(r0, rg) on which the cluster's reference point should lie (0: no preference).

    The guiding field leads a path from :math:`r^0` around a star obstacle on the side of
    :math:`l(r^0, r^g)` *opposite* to :math:`x_r`.  When the convex hull of the cluster meets
    the segment :math:`[r^0, r^g]`, the detour on each side is estimated by
    :func:`_side_detours` and :math:`x_r` is put on the side opposite to the shorter one.
    Hysteresis: the side of the previous step's reference point of the same cluster is kept
    unless the other detour is shorter by more than :data:`SIDE_HYSTERESIS`.
    """
    if not scene.distinct:
        return 0
    meets, d_left, d_right = _side_detours(sub_xy, scene.r0, scene.rg)
    if not meets:
        return 0
    want = -1 if d_left <= d_right else 1  # xr opposite to the shorter detour
    prev = _previous_side(scene, C)
    if prev != 0 and prev != want:
        d_kept = d_right if prev > 0 else d_left  # path around the side opposite prev
        d_other = d_left if prev > 0 else d_right
        if d_other >= (1.0 - SIDE_HYSTERESIS) * d_kept:
            want = prev
    return want


def _half_plane(scene: _Scene, side: int) -> np.ndarray:
    """The half-plane on ``side`` of l(r0, rg) minus the strip of half-width 0.1 epsilon around
    the line, as ``(qx, qy, nx, ny)``: the points p with ``n . (p - q) >= 0``."""
    d = scene.rg - scene.r0
    d = d / np.hypot(*d)
    n = side * np.array([-d[1], d[0]])
    q = scene.r0 + 0.1 * scene.epsilon * n
    return np.array([q[0], q[1], n[0], n[1]])


def _inherited_centre(scene: _Scene, C: list[int], side: int) -> np.ndarray | None:
    """For a cluster without a previous centre of its own (a merge of previous clusters): the
    previous reference point of the largest previous cluster contained in it (most members,
    ties: the largest total area of the members), on the side the side rule asks for; None if
    there is none.  Searching near it keeps the world continuous when clusters merge."""
    if not scene.prev_obs:
        return None
    mem = set(_members(scene, C))
    best, key = None, None
    for m, xr in scene.prev_obs:
        if not m or not m <= mem:
            continue
        if side != 0 and _line_side(scene.r0, scene.rg, xr) != side:
            continue
        if key is None or len(m) >= key[0]:
            area = float(shapely.area(scene.polys[[i for i in C if scene.owner[i] in m]]).sum())
            k = (len(m), area)
            if key is None or k > key:
                best, key = xr, k
    return best


def _jitter_angle(scene: _Scene) -> float:
    """A uniform angle for moving a reference point off l(r0, rg) (rare; the generator is made
    on first use, ~20 us)."""
    if scene.rng is None:
        scene.rng = np.random.default_rng(0)
    return float(scene.rng.uniform(0, 2 * math.pi))


def _star_union(polys: np.ndarray, xy: np.ndarray, offsets: np.ndarray, convex: np.ndarray,
                K: np.ndarray, xr: np.ndarray) -> shapely.Polygon | None:
    r""":math:`SH_K(\bigcup_i P_i)` as a polygon strictly starshaped w.r.t. ``xr`` (None if
    numerically degenerate).

    Every piece :math:`\mathrm{conv}(K\cup e)` (all edges of non-convex members) or
    :math:`\mathrm{conv}(K\cup P_i)` (convex members) contains :math:`\mathrm{conv}(K)\ni x_r`,
    so their union is the upper envelope of their radial functions about :math:`x_r`, computed
    exactly in :func:`_radial_envelope` (no polygon overlay).  If the result fails the
    radial-graph check, GEOS ``union_all`` of the pieces is used instead.
    """
    ok, ring = _star_union_ring(xy, offsets, convex, np.ascontiguousarray(K, dtype=float),
                                float(xr[0]), float(xr[1]))
    if ok:  # = shapely.Polygon(ring), built the cheapest way
        return shapely.from_ragged_array(shapely.GeometryType.POLYGON, ring,
                                         (np.array([0, len(ring)]), np.array([0, 1])))[0]
    if len(ring) >= 4:
        star = shapely.Polygon(ring)
        if is_strictly_starshaped(star, xr):
            return star
    pieces = _hull_pieces(polys, xy, offsets, convex, K)
    g = pieces[0] if len(pieces) == 1 else shapely.union_all(pieces)
    return _clean_star(g, xr)


@numba.njit(cache=True)
def _star_union_ring(xy, offsets, convex, K, cx, cy):
    r"""The radial envelope about :math:`c = x_r` of the hull pieces of
    :math:`SH_K(\bigcup_i P_i)` (:func:`_star_hull_rings` with all edges, then
    :func:`_radial_envelope`) as a closed ring, and whether it passes the radial check
    :func:`tunnelqp.field.radial_ring_ok` (then it is counter-clockwise and strictly
    starshaped w.r.t. c).  One call for the whole cluster."""
    ring_xy, roff = _star_hull_rings(xy, offsets, convex, K, True)
    env = _radial_envelope(ring_xy, roff, cx, cy)
    k = env.shape[0]
    if k < 3:
        return False, np.empty((0, 2))
    ring = np.empty((k + 1, 2))
    ring[:k] = env
    ring[k] = env[0]
    return radial_ring_ok(ring, 0, k, 1, cx, cy, 0.0), ring


def _clean_star(g, xr: np.ndarray) -> shapely.Polygon | None:
    """Largest part, holes filled, repeated vertices removed, CCW; None unless strictly
    starshaped w.r.t. ``xr`` (radial-graph check of :func:`is_strictly_starshaped`)."""
    p = _largest_polygon(g)
    if p.is_empty:
        return None
    p = shapely.remove_repeated_points(p, 0.0)
    return p if is_strictly_starshaped(p, xr) else None


@numba.njit(cache=True)
def _convex_clip(kxy, koff):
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
            jn = s + (j + 1) % m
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
                grown[:k] = cur[:k]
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


@numba.njit(cache=True)
def _convex_depth(V, px, py):
    r"""Signed distance of ``p`` to the boundary of the convex CCW polygon ``V`` (open):
    :math:`\min_e` of the signed distance to the edge lines, positive inside.  For an
    interior point it is the distance to the boundary (the disc of that radius lies in every
    edge's half-plane); <= 0 when ``p`` is not interior."""
    k = V.shape[0]
    best = math.inf
    for q in range(k):
        ax = V[q, 0]
        ay = V[q, 1]
        dx = V[(q + 1) % k, 0] - ax
        dy = V[(q + 1) % k, 1] - ay
        ln = math.hypot(dx, dy)
        if ln == 0.0:
            continue
        d = (dx * (py - ay) - dy * (px - ax)) / ln
        if d < best:
            best = d
    return best


@numba.njit(cache=True)
def _kernel_centre(kxy, koff, px, py, has_prev, d_full):
    r"""Centre in the common kernel :math:`\bigcap_i \ker O_i` (the convex polygons of
    :func:`_convex_clip`) by the rules of :func:`_common_kernel_star`.

    Returns (code, x, y): code 1 = the previous centre ``p`` (``has_prev``), at distance
    >= ``d_full`` from the common kernel's boundary; 2 = the common kernel's area centroid, at
    distance >= ``d_full / 4``; 0 = neither (or the common kernel is empty).
    """
    V = _convex_clip(kxy, koff)
    k = V.shape[0]
    if k < 3:
        return 0, 0.0, 0.0
    if has_prev and _convex_depth(V, px, py) >= d_full:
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
    d = _convex_depth(V, cx, cy)
    if d > 0.0 and d >= 0.25 * d_full:
        return 2, cx, cy
    return 0, 0.0, 0.0


@numba.njit(cache=True)
def _meets_ring(ring, px, py):
    """True when the point ``p`` lies inside or on the closed ring (even-odd crossings plus an
    exact on-segment test)."""
    inside = False
    for q in range(ring.shape[0] - 1):
        ax = ring[q, 0]
        ay = ring[q, 1]
        bx = ring[q + 1, 0]
        by = ring[q + 1, 1]
        cr = (bx - ax) * (py - ay) - (by - ay) * (px - ax)
        if (cr == 0.0 and min(ax, bx) <= px <= max(ax, bx)
                and min(ay, by) <= py <= max(ay, by)):
            return True
        if (ay > py) != (by > py):
            xc = ax + (py - ay) * (bx - ax) / (by - ay)
            if px < xc:
                inside = not inside
    return inside


@numba.njit(cache=True)
def _parts_star_union(xy, offsets, parts, cx, cy, pts):
    r"""Union of the closed CCW rings ``parts`` of (``xy``, ``offsets``) when every one is
    strictly starshaped w.r.t. :math:`c = x_r` (:func:`tunnelqp.field.radial_ring_ok`).

    A union of sets starshaped w.r.t. c is starshaped w.r.t. c with the pointwise largest
    radial function, so its boundary is the radial envelope (:func:`_radial_envelope`, which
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
        sub[w:w + e - s] = xy[s:e]
        w += e - s
        soff[i + 1] = w
    env = _radial_envelope(sub, soff, cx, cy)
    k = env.shape[0]
    if k < 3:
        return 2, np.empty((0, 2))
    ring = np.empty((k + 1, 2))
    ring[:k] = env
    ring[k] = env[0]
    if not radial_ring_ok(ring, 0, k, 1, cx, cy, 0.0):
        return 2, ring
    for q in range(pts.shape[0]):
        if _meets_ring(ring, pts[q, 0], pts[q, 1]):
            return 3, ring
    return 1, ring


def _common_kernel_star(scene: _Scene, C: list[int], side: int, prev_xr
                        ) -> tuple[shapely.Polygon, np.ndarray] | None:
    r"""Shortcut: the cluster's union itself, with :math:`x_r` in the common kernel of its
    parts; None when it does not apply (then the general path runs).

    If the kernel triangle :math:`K` lies in :math:`\bigcap_{i\in C}\ker O_i` then
    :math:`SH_K(\bigcup_C O_i) = \bigcup_C SH_K(O_i) = \bigcup_C O_i`, which contains neither
    :math:`r^0` nor :math:`r^g`: every such point is admissible, no admissible kernel or star
    hull is computed, and the star obstacle is the smallest possible.  Applies when no part
    meets the strip around :math:`l(r^0, r^g)` and the centre lies on the side the side rule
    asks for.  Centre: the previous one when it still has room for the full triangle, else the
    common kernel's centroid, which must leave room for a quarter of it (as
    :func:`_select_centre` accepts).  Convex parts are their own kernels; others by
    :func:`_ring_kernel`.

    No polygon overlay on the usual path: the common kernel is an intersection of convex
    polygons (:func:`_convex_clip`), its centroid and boundary distance are computed in
    :func:`_kernel_centre`, and the union of parts that are all strictly starshaped w.r.t.
    :math:`x_r` is their radial envelope (:func:`_parts_star_union`).  GEOS ``union_all`` is
    used only when that check fails.
    """
    if scene.in_strip is None:  # one test for all parts, reused by every cluster
        scene.in_strip = _rings_near_segment(scene.xy, scene.offsets, *scene.seg5.tolist())
    if scene.in_strip[C].any():
        return None
    kvs = []
    for i in C:
        if scene.convex[i]:
            kvs.append(_part_ring(scene, i))
        else:
            kv = _part_kernel(scene, i)
            if len(kv) < 3:
                return None
            kvs.append(kv)
    if len(kvs) == 1:
        kxy = kvs[0]
        koff = np.array([0, len(kxy)], dtype=np.int64)
    else:
        kxy = np.concatenate(kvs)
        koff = np.zeros(len(kvs) + 1, dtype=np.int64)
        np.cumsum([len(kv) for kv in kvs], out=koff[1:])
    d_full = scene.epsilon / (_TRIANGLE_FILL * _SQRT3)
    has_prev = prev_xr is not None
    px, py = (float(prev_xr[0]), float(prev_xr[1])) if has_prev else (0.0, 0.0)
    code, cx, cy = _kernel_centre(kxy, koff, px, py, has_prev, d_full)
    if code == 0:
        return None
    xr = np.asarray(prev_xr, dtype=float) if code == 1 else np.array([cx, cy])
    if side != 0 and _line_side(scene.r0, scene.rg, xr) != side:
        return None
    code, ring = _parts_star_union(scene.xy, scene.offsets, np.asarray(C, dtype=np.int64),
                                   float(xr[0]), float(xr[1]), scene.X)
    if len(C) == 1:  # the part is a filled CCW polygon, strictly starshaped w.r.t. xr
        return (scene.polys[C[0]], xr) if code == 1 else None
    if code == 1:  # = the union, built the cheapest way (CCW, closed, no holes)
        return shapely.from_ragged_array(shapely.GeometryType.POLYGON, ring,
                                         (np.array([0, len(ring)]), np.array([0, 1])))[0], xr
    if code == 3:  # the union meets r0 or rg
        return None
    star = _clean_star(shapely.union_all(scene.polys[C]), xr)
    # starshaped w.r.t. xr, so without holes; r0/rg tested anyway (holes are filled above)
    if star is None or shapely.intersects(star, scene.pts).any():
        return None
    return star, xr


def _starify_cluster(scene: _Scene, C: list[int], prev_xr) -> tuple[shapely.Polygon, np.ndarray]:
    """Admissible kernel, kernel triangle and star hull of one cluster (parts ``C``)."""
    Cs = np.asarray(C)
    sub_off = np.zeros(len(Cs) + 1, dtype=np.int64)
    np.cumsum(scene.offsets[Cs + 1] - scene.offsets[Cs], out=sub_off[1:])
    sub_xy = (_part_ring(scene, C[0]) if len(C) == 1 else
              np.concatenate([scene.xy[scene.offsets[i]:scene.offsets[i + 1]] for i in C]))
    side = _preferred_side(scene, C, sub_xy)
    quick = _common_kernel_star(scene, C, side, prev_xr)
    if quick is not None:
        return quick
    kv = None
    single_nonconvex = len(C) == 1 and not scene.convex[C[0]]
    if single_nonconvex:
        kv = _part_kernel(scene, C[0])  # = polygon_kernel(scene.polys[C[0]]) (filled, CCW)
        if len(kv) < 3:
            kv = None
    ext = np.ascontiguousarray(scene.ext[:, Cs])
    hp = _half_plane(scene, side) if side != 0 else None
    if prev_xr is None and len(C) > 1:
        prev_xr = _inherited_centre(scene, C, side)
    got = None
    # first with the exclusion margin, then (when that leaves no centre with room for a
    # quarter of the kernel triangle) with the exact admissible kernel
    for margin in (EXCLUSION_MARGIN * scene.epsilon, 0.0):
        data = ClearanceData.build(ext, scene.X, scene.radii[0], hp, scene.seg5, kv, sub_xy,
                                   sub_off, margin)
        if data is None:
            continue
        res = select_centre(
            data, side=side, has_kernel=kv is not None, prev_xr=prev_xr, epsilon=scene.epsilon,
            # the centroid shortcut only for clusters off the way from r0 to rg: where the side
            # rule applies, the centre decides which way the path goes round and the search
            # places it better (with the shortcut the corridor robot arrived 1 s later)
            member_shortcut=prev_xr is None and side == 0 and not single_nonconvex,
            on_segment=lambda c, d: _segment_distances_nb(
                c.reshape(1, 2), *scene.seg5[:4].tolist())[0] <= 1e-9 * (1.0 + d),
            jitter=lambda: _jitter_angle(scene))
        if res is not None and (got is None or res[1] > got[1]):
            got = res
        if got is not None and got[1] >= 0.25 * scene.epsilon / (_TRIANGLE_FILL * _SQRT3):
            break
    if got is None:
        raise _Failure(f"no admissible kernel for cluster {list(_members(scene, C))}")
    xr, d = got
    K = kernel_triangle(xr, d, scene.epsilon)
    star = _star_union(scene.polys[Cs], sub_xy, sub_off, scene.convex[Cs], K, xr)
    if star is None:
        raise _Failure(f"star hull of cluster {list(_members(scene, C))} is numerically degenerate")
    if shapely.intersects(star, scene.pts).any():
        raise _Failure(f"star hull of cluster {list(_members(scene, C))} contains r0 or rg")
    return star, xr


def _cached_star(scene: _Scene, C: list[int], entry) -> tuple[shapely.Polygon, np.ndarray] | None:
    """The previous step's star obstacle ``entry = (polygon, xr)`` of the same cluster (same
    member geometries) if it is still valid for the current r0, rg, else None.

    Valid: r0 and rg outside the polygon (the polygon is :math:`SH_K` of the members, so this is
    the kernel triangle still lying in the admissible kernel), ``xr`` outside the strip around
    l(r0, rg), and ``xr`` on the side of l(r0, rg) that :func:`_preferred_side` asks for.
    """
    star, xr = entry
    if shapely.intersects(star, scene.pts).any():
        return None
    if shapely.distance(scene.seg, shapely.Point(xr)) <= 0.1 * scene.epsilon:
        return None
    if scene.distinct:
        sub_xy = np.concatenate([scene.xy[scene.offsets[i]:scene.offsets[i + 1]] for i in C])
        side = _preferred_side(scene, C, sub_xy)
        if side != 0 and _line_side(scene.r0, scene.rg, xr) != side:
            return None
    return star, xr


def _convexify(polys_out: list, pts: np.ndarray, convex: Sequence[bool] | None = None
               ) -> tuple[list, list[bool]]:
    """Convexification (Algorithm 1, lines 9-11) of disjoint star polygons ``polys_out``
    against the current (updated) polygons and the points ``pts`` (r0, rg); ``convex`` marks
    polygons known to be convex already (their hull is not computed)."""
    polys_out = list(polys_out)
    convexified = [False] * len(polys_out)
    sp = np.array(polys_out, dtype=object)
    # bounding boxes are invariant under convexification; one star obstacle meets no other
    tree = shapely.STRtree(sp) if len(sp) > 1 else None
    todo = np.flatnonzero(~np.asarray(convex, dtype=bool)) if convex is not None else \
        np.arange(len(sp))
    if len(todo) == 0:
        return polys_out, convexified
    # all hulls in one kernel (GEOS's vertices and start); GEOS only for degenerate rings
    hxy, hoff, hok = _hull_rings(*_ring_arrays(sp[todo]))
    hulls = np.empty(len(sp), dtype=object)
    hulls[todo] = shapely.from_ragged_array(shapely.GeometryType.POLYGON, hxy,
                                            (hoff, np.arange(len(hoff), dtype=np.int64)))
    if not hok.all():
        bad = todo[~hok]
        hulls[bad] = shapely.orient_polygons(shapely.convex_hull(sp[bad]))
    h_area = np.zeros(len(sp))
    h_area[todo] = shapely.area(hulls[todo])
    p_area = shapely.area(sp)
    for k in todo.tolist():
        H = hulls[k]
        if h_area[k] <= p_area[k] * (1 + 1e-12):
            continue
        if shapely.intersects(H, pts).any():
            continue
        if tree is not None:
            cand = tree.query(H)
            cand = cand[cand != k]
            if len(cand):
                shapely.prepare(H)  # worth it only for polygon tests
                if shapely.intersects(H, sp[cand]).any():
                    continue
        polys_out[k] = H
        sp[k] = H
        convexified[k] = True
    return polys_out, convexified


def cluster_and_starify(polygons, r0, rg, *, epsilon: float = 0.3, make_convex: bool = True,
                        previous: StarWorld | None = None, budget: float = 0.02,
                        rng: np.random.Generator | None = None, rho: float = 0.0,
                        owners: Sequence[int] | None = None, _validated: bool = False,
                        _keys: Sequence | None = None) -> StarWorld:
    r"""Disjoint star world containing ``polygons`` with ``r0`` and ``rg`` free (star-worlds
    algorithm, Dahlin & Karayiannidis 2022, Algorithm 2; convexification of Algorithm 1).

    1. Clusters start as the connected components of the intersection graph (STRtree).
    2. For every changed cluster :math:`C`: admissible kernel
       :math:`AK_C = \mathrm{box}\setminus\bigcup_{i\in C,\,x\in\{r^0,r^g\}} C_x(O_i)`
       (empty: failure); kernel centre (:func:`tunnelqp.centre.select_centre`: clearance
       functions and branch and bound in numba, no overlay) of largest clearance in, in order
       of preference, :math:`AK_C\cap\ker O_i` (single non-convex obstacle), the largest piece
       :math:`AK_C\cap O_i`, :math:`AK_C`, each minus a strip around :math:`l(r^0,r^g)`; the
       previous centre of the same cluster (same members) is kept when it still fits, else
       the admissible point nearest it with room for the full triangle; a cluster that merges
       previous clusters starts from the centre of the largest of them on the preferred side
       (our addition: the world stays continuous when clusters merge); the disc of radius
       :data:`EXCLUSION_MARGIN` :math:`\varepsilon` about :math:`r^g` is kept out of the hull
       when possible (our addition); kernel triangle :math:`K` with side
       :math:`\min(\varepsilon, 0.9\sqrt3 d)`; star obstacle :math:`SH_K(\bigcup_C O_i)` with
       reference point :math:`x_r` = the triangle's centre (interior of the kernel: strictly
       starshaped).
       **Side rule (our addition to the paper's algorithm).**  The guiding field leads a path
       from :math:`r^0` around a star obstacle on the side of :math:`l(r^0, r^g)` opposite to
       :math:`x_r`, so the side of :math:`x_r` decides the route.  When the convex hull
       :math:`H` of a cluster meets the segment :math:`[r^0, r^g]` (or contains :math:`r^0`),
       the detour on each side :math:`s` is estimated as
       :math:`\mathrm{per}(\mathrm{conv}(\{r^0,r^g\}\cup(H\cap\Pi_s)))-\lVert r^g-r^0\rVert`
       and the centre is first searched in the above sets intersected with the half-plane
       *opposite* to the shorter detour (minus the strip); only if that is empty, on either side.
       Hysteresis: the side of the previous step's :math:`x_r` of the same cluster (most shared
       members) is kept unless the other detour is shorter by more than
       :data:`SIDE_HYSTERESIS` (15 %); and when the previous centre (same members) no longer
       fits, the admissible point nearest to it with room for the full triangle is taken, so the
       world does not jump.
    3. Clusters whose star obstacles intersect are merged (STRtree + union-find); repeat until
       none intersect (at most n - 1 merges).
    4. Convexification: each star obstacle is replaced by its convex hull when the hull contains
       neither :math:`r^0` nor :math:`r^g` and meets no other (current, updated) star obstacle.

    On failure (no admissible kernel, degenerate hull) or when ``budget`` seconds are exceeded
    the result is :func:`fallback_star_world` with ``status == "fallback"`` and the reason.

    Reuse across steps: every cluster star obstacle computed here is stored in
    ``cluster_cache`` under the sorted keys of its member parts (WKB of the input polygon, or
    the key ``modify_workspace`` passes, and the part number).  With ``previous``, a cluster
    whose key is in ``previous.cluster_cache`` (same members, same member geometries, hence same
    rho) keeps that star obstacle without computing its admissible kernel or star hull when it
    is still valid: :math:`r^0, r^g\notin SH_K` (equivalently, :math:`K` is still inside the
    admissible kernel, since :math:`x\in SH_K(O)` iff some :math:`k\in\mathrm{conv}K` has
    :math:`x\in SH_{\{k\}}(O)`), :math:`x_r` is off the strip around :math:`l(r^0, r^g)`,
    and :math:`x_r` is on the side the side rule asks for.  Clusters computed before a budget
    overrun are cached as well, so a fallback step still makes progress for the next one.

    Parameters
    ----------
    polygons : sequence of shapely.Polygon or MultiPolygon
        The (rho-dilated) obstacles :math:`O^\rho`; not modified.
    r0, rg : array_like, shape (2,)
        Exclusion points, outside every polygon.
    epsilon : float
        Kernel-triangle side :math:`\varepsilon_K`.
    make_convex : bool
        Apply the convexification step.
    previous : StarWorld, optional
        Previous star world; its reference points are reused for clusters with the same members.
    budget : float
        Time budget in seconds.
    rng : numpy.random.Generator, optional
        Source of the (rare) jitter; default ``default_rng(0)``: deterministic.
    rho : float
        Recorded in the result.
    owners : sequence of int, optional
        Input index of each polygon, for ``members`` (default: its position).

    Returns
    -------
    StarWorld
        ``status`` ``"complete"`` or ``"fallback"``; ``timings`` has ``starify`` and ``convexify``.
    """
    t0 = time.perf_counter()
    if not (math.isfinite(epsilon) and epsilon > 0):
        raise InvalidParameterError(f"epsilon must be finite and > 0, got {epsilon!r}")
    if not (budget > 0):
        raise InvalidParameterError(f"budget must be > 0 seconds, got {budget!r}")
    if _validated:
        arr = np.asarray(polygons, dtype=object)
    else:
        arr = _as_polygon_array(polygons)
    r0 = _point(r0, "r0")
    rg = _point(rg, "rg")
    own_in = np.arange(len(arr)) if owners is None else np.asarray(owners, dtype=int)
    if len(arr) == 0:
        return StarWorld((), float(rho), r0, rg, "complete", "", (),
                         {"starify": time.perf_counter() - t0, "convexify": 0.0})
    parts, pidx = _parts(arr)
    no_holes = not shapely.get_num_interior_rings(parts).any()
    polys = shapely.orient_polygons(parts) if no_holes else _filled(parts)
    pts = shapely.points([r0, rg])
    # the filled parts contain the parts: test those first, the parts only when one is hit
    enclosed = shapely.intersects(polys[:, None], pts[None, :]).any(axis=1)
    hit = (enclosed if no_holes or not enclosed.any()
           else shapely.intersects(parts[:, None], pts[None, :]).any(axis=1))
    if hit.any():
        i = int(own_in[pidx[np.flatnonzero(hit)[0]]])
        raise InvalidParameterError(f"r0 or rg lies inside obstacle {i}")
    xy, off = _ring_arrays(polys)
    r0x, r0y, rgx, rgy = float(r0[0]), float(r0[1]), float(rg[0]), float(rg[1])
    convex, ext_r, bnd = _scene_kernels(xy, off, r0x, r0y, rgx, rgy)
    lo_x, lo_y = min(bnd[0], r0x, rgx), min(bnd[1], r0y, rgy)
    hi_x, hi_y = max(bnd[2], r0x, rgx), max(bnd[3], r0y, rgy)
    ext = max(hi_x - lo_x, hi_y - lo_y) + 1.0
    box = shapely.box(lo_x - 2 * ext, lo_y - 2 * ext, hi_x + 2 * ext, hi_y + 2 * ext)
    distinct = r0x != rgx or r0y != rgy
    X = np.stack([r0, rg])
    seg = shapely.linestrings(X) if distinct else shapely.Point(r0)
    scene = _Scene(polys, own_in[pidx], xy, off, convex, ext_r, box, r0, rg,
                   pts, seg, float(epsilon), rng, [], X=X, distinct=distinct)
    scene.radii = _fan_radii(box, scene.X)
    scene.seg5 = np.array([r0x, r0y, rgx, rgy, 0.1 * epsilon])
    prev_xr: dict[tuple[int, ...], np.ndarray] = {}
    if previous is not None:
        for o in previous.obstacles:
            prev_xr.setdefault(tuple(o.members), np.asarray(o.xr, dtype=float))
            scene.prev_obs.append((set(o.members), np.asarray(o.xr, dtype=float)))

    keys = list(shapely.to_wkb(arr)) if _keys is None else list(_keys)
    if len(keys) != len(arr):
        raise InvalidParameterError(f"{len(keys)} keys for {len(arr)} polygons")
    part_no = np.arange(len(pidx)) - np.searchsorted(pidx, pidx)
    pkeys = [(keys[i], int(j)) for i, j in zip(pidx.tolist(), part_no.tolist(), strict=True)]
    cache_in = previous.cluster_cache if previous is not None else {}
    cache_out: dict = {}

    def fallback(reason: str) -> StarWorld:
        fb = fallback_star_world(arr, r0, rg, rho=rho, reason=reason, owners=own_in)
        return replace(fb, timings={"starify": time.perf_counter() - t0, "convexify": 0.0},
                       cluster_cache=cache_out)

    if enclosed.any():
        i = int(own_in[pidx[np.flatnonzero(enclosed)[0]]])
        return fallback(f"no admissible kernel for cluster [{i}]: it encloses r0 or rg")
    clusters = _groups(len(polys), _intersecting_pairs(polys, rings=(xy, off)))
    stars: list[tuple[shapely.Polygon, np.ndarray] | None] = [None] * len(clusters)
    try:
        while True:
            # star obstacles computed in this round; the others were kept unchanged from the
            # previous round, where every pair of them was tested (disjoint)
            fresh = np.array([st is None for st in stars], dtype=bool)
            for k, C in enumerate(clusters):
                if stars[k] is None:
                    ck = tuple(sorted(pkeys[i] for i in C))
                    hit = cache_in.get(ck)
                    st = None if hit is None else _cached_star(scene, C, hit)
                    if st is None:
                        st = _starify_cluster(scene, C, prev_xr.get(_members(scene, C)))
                    stars[k] = st
                    cache_out[ck] = st
                    if time.perf_counter() - t0 > budget:
                        return fallback(f"budget ({budget * 1e3:.3g} ms) exceeded in "
                                        "cluster-and-starify")
            if len(stars) == 1:  # one star obstacle: nothing to merge
                break
            sp = np.array([s[0] for s in stars], dtype=object)
            pairs = _intersecting_pairs(sp, fresh)
            if pairs.shape[1] == 0:
                break
            groups = _groups(len(clusters), pairs)
            new_clusters, new_stars = [], []
            for g in groups:
                new_clusters.append(sorted(i for k in g for i in clusters[k]))
                new_stars.append(stars[g[0]] if len(g) == 1 else None)
            clusters, stars = new_clusters, new_stars
    except _Failure as exc:
        return fallback(str(exc))
    t1 = time.perf_counter()
    polys_out = [s[0] for s in stars]
    convexified = [False] * len(polys_out)
    if make_convex:
        # a one-part convex cluster kept as its own star obstacle is convex already
        known = [len(C) == 1 and bool(scene.convex[C[0]]) and P is scene.polys[C[0]]
                 for P, C in zip(polys_out, clusters, strict=True)]
        polys_out, convexified = _convexify(polys_out, pts, known)
    obstacles = tuple(
        StarObstacle(P, s[1], _members(scene, C), cv)
        for P, s, C, cv in zip(polys_out, stars, clusters, convexified, strict=True))
    t2 = time.perf_counter()
    reason = _on_segment_reason(obstacles, r0, rg)
    return StarWorld(obstacles, float(rho), r0, rg, "complete", reason, tuple(arr),
                     {"starify": t1 - t0, "convexify": t2 - t1}, cluster_cache=cache_out)


@numba.njit(cache=True)
def _segment_distances_nb(P, ax, ay, bx, by):
    """Distances of the points ``P`` (n, 2) to the segment [a, b] by GEOS's point-to-segment
    formula (projection parameter r clamped to the end points, else the cross product over
    the length), without building geometries."""
    n = P.shape[0]
    out = np.empty(n)
    dx = bx - ax
    dy = by - ay
    len2 = dx * dx + dy * dy
    for i in range(n):
        ex = P[i, 0] - ax
        ey = P[i, 1] - ay
        if len2 == 0.0:
            out[i] = math.hypot(ex, ey)
            continue
        r = (ex * dx + ey * dy) / len2
        if r <= 0.0:
            out[i] = math.hypot(ex, ey)
        elif r >= 1.0:
            out[i] = math.hypot(P[i, 0] - bx, P[i, 1] - by)
        else:
            sv = ((ay - P[i, 1]) * dx - (ax - P[i, 0]) * dy) / len2
            out[i] = abs(sv) * math.sqrt(len2)
    return out


def _on_segment_reason(obstacles: tuple[StarObstacle, ...], r0: np.ndarray, rg: np.ndarray) -> str:
    """Say so when a reference point lies on the segment l(r0, rg) (the centre search's last
    resort allows it): the star world is still valid and disjoint, but the field's convergence
    condition (no x_r on l(r0, rg)) does not hold."""
    if not obstacles:
        return ""
    d = _segment_distances_nb(np.array([o.xr for o in obstacles], dtype=float),
                              float(r0[0]), float(r0[1]), float(rg[0]), float(rg[1]))
    on = np.flatnonzero(d <= 1e-9 * max(1.0, abs(float(r0[0])), abs(float(r0[1]))))
    if on.size == 0:
        return ""
    return (f"reference point of obstacle(s) {on.tolist()} on l(r0, rg): convergence to rg "
            f"is not guaranteed")


def _warmup() -> None:
    """Load (or compile once, then cache) the numba kernels at import, not inside a budget."""
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]])
    off = np.array([0, 5], dtype=np.int64)
    _angle_extents(sq, off, 2.0, 2.0)
    _convex_flags(sq, off, 1e-12)
    _scene_kernels(sq, off, 2.0, 2.0, 3.0, 3.0)
    _ring_kernel(sq)
    _star_flags(sq, off, np.array([[0.5, 0.5]]), 0.0)
    _star_hull_rings(sq, off, np.array([True]), sq[:3] * 0.1 + 0.4)
    _star_hull_rings(sq, off, np.array([False]), sq[:3] * 0.1 + 0.4)
    rx, ro = _star_hull_rings(sq, off, np.array([False]), sq[:3] * 0.1 + 0.4, True)
    _radial_envelope(rx, ro, 0.5, 0.5)
    _star_union_ring(sq, off, np.array([False]), sq[:3] * 0.1 + 0.4, 0.45, 0.45)
    _kernel_centre(np.concatenate([sq, sq + 0.5]), np.array([0, 5, 10], dtype=np.int64),
                   0.7, 0.7, True, 0.01)
    _parts_star_union(np.concatenate([sq, sq + 0.5]), np.array([0, 5, 10], dtype=np.int64),
                      np.array([0, 1], dtype=np.int64), 0.75, 0.75, np.array([[3.0, 3.0]]))
    _side_detours(sq, np.array([-1.0, 0.5]), np.array([2.0, 0.5]))
    _component_labels(3, np.array([0, 1], dtype=np.int64), np.array([1, 2], dtype=np.int64))
    _hull_rings(sq, off)
    _segment_distances_nb(sq, 0.0, 0.0, 1.0, 1.0)
    _rings_near_segment(sq, off, -1.0, 0.5, 2.0, 0.5, 0.03)
    two = np.array([0, 5, 10], dtype=np.int64)
    _rings_intersect(np.concatenate([sq, sq + 0.5]), two, np.array([0], dtype=np.int64),
                     np.array([1], dtype=np.int64))
    _gap_rings(np.array([0.1, 1.0]), np.array([0.5, 2.0]), 0.0, 0.0, 10.0, np.zeros(4))
    _gap_rings(np.array([0.1, 1.0]), np.array([0.5, 2.0]), 0.0, 0.0, 10.0,
               np.array([0.0, 0.1, 0.0, 1.0]))
    _hertel_mehlhorn(sq[:4], np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int64),
                     np.array([-1, -1, 3, 2, -1, -1], dtype=np.int64), 1e-12)


_warmup()

r"""The fallback star world and the convex decomposition it needs.

When no disjoint star world is found (no admissible kernel, degenerate hull, budget), the
controller still needs a certified safe world: :math:`\mathcal F^\star = \mathcal F^\rho`,
made of star pieces that may intersect.  A starshaped part keeps a kernel point as reference;
a non-starshaped part is split into convex pieces (constrained Delaunay triangles merged
by Hertel-Mehlhorn, :func:`convex_decomposition`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely

from tunnelqp.clock import now as clock_now
from tunnelqp.compilecache import kernel
from tunnelqp.errors import InvalidParameterError
from tunnelqp.geometry.ringops import convex_flags
from tunnelqp.geometry.rings import polygon_parts, ring_arrays
from tunnelqp.validation import check_point, check_polygons
from tunnelqp.world.starhull import kernel_of_ring, ring_star_ok, star_flags
from tunnelqp.world.types import StarObstacle, StarWorld, WorldStatus

#: Non-convex parts without cached pieces that a fallback treats exactly (kernel or convex
#: decomposition, then cached) even past its deadline, before the others get their hulls: a
#: scene whose every step is over budget still reaches its exact fallback world after a few
#: steps instead of keeping hulls (not cached) for ever.
EXACT_QUOTA = 2


@kernel(internal=True)
def _turn_ok(V, p, q, r, tol):
    """True when p -> q -> r does not turn right (up to the relative tolerance ``tol``)."""
    e1x = V[q, 0] - V[p, 0]
    e1y = V[q, 1] - V[p, 1]
    e2x = V[r, 0] - V[q, 0]
    e2y = V[r, 1] - V[q, 1]
    cr = e1x * e2y - e1y * e2x
    return cr >= -tol * math.hypot(e1x, e1y) * math.hypot(e2x, e2y)


@kernel
def hertel_mehlhorn(V, tri, twin, tol):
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
    (:func:`hertel_mehlhorn`) over a half-edge structure: linear in the number of vertices.
    """
    p = check_polygons([polygon], "polygon")[0]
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
    ring_xy, off = hertel_mehlhorn(np.ascontiguousarray(uniq, dtype=np.float64), tri, twin,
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


def _convex_star_points(P: np.ndarray, seg) -> tuple[np.ndarray, np.ndarray]:
    r"""Reference points of the oriented convex polygons ``P`` (their centroids, moved off the
    strip of half-width :math:`10^{-3}\sqrt{\mathrm{area}}` about ``seg`` when on it) and
    whether each polygon is strictly starshaped about its point (the field's predicate)."""
    cen = shapely.get_coordinates(shapely.centroid(P))
    wc = 1e-3 * np.sqrt(shapely.area(P))
    if seg is not None:
        for k in np.flatnonzero(shapely.distance(seg, shapely.points(cen)) <= wc):
            cen[k] = _interior_point_off_segment(P[k], seg, wc[k], wc[k])
    rxy, roff = ring_arrays(P)
    return cen, star_flags(rxy, roff, np.ascontiguousarray(cen), 0.0)


def _hull_pieces(parts: np.ndarray, idx: list[int], seg, pts: np.ndarray, res: list) -> None:
    r"""``res[i] = [(hull, xr)]`` for the parts ``idx`` whose convex hull is a polygon that
    contains neither point of ``pts`` (r0, rg) and is starshaped about its point; the others
    are left ``None``.  The hull contains the part, so :math:`\mathcal F^\star` only shrinks."""
    if not idx:
        return
    H = shapely.convex_hull(parts[idx])
    good = shapely.get_type_id(H) == 3
    good[good] = ~shapely.intersects(H[good][:, None], pts[None, :]).any(axis=1)
    sel = np.flatnonzero(good)
    if not len(sel):
        return
    Hs = shapely.orient_polygons(H[sel])
    cen, ok = _convex_star_points(Hs, seg)
    for k, h, c, g in zip(sel.tolist(), Hs.tolist(), cen, ok.tolist(), strict=True):
        if g:
            res[idx[k]] = [(h, c)]


def _fallback_pieces(arr: np.ndarray, seg, pts: np.ndarray, deadline: float | None
                     ) -> tuple[list[list[tuple[shapely.Polygon, np.ndarray]]], set[int]]:
    """Per input polygon of ``arr`` (validated): its star pieces ``(polygon, xr)`` (see
    :func:`fallback_star_world`), and the input indices that got their convex hull instead
    of their convex decomposition because ``deadline`` (a ``tunnelqp.clock.now()`` value) had
    passed (only hulls that contain neither of the points ``pts``, r0 and rg)."""
    parts, pidx = polygon_parts(arr)
    holes = shapely.get_num_interior_rings(parts)
    cxy, coff = ring_arrays(parts)
    convex = convex_flags(cxy, coff, 1e-12) & (holes == 0)
    res: list[list | None] = [None] * len(parts)
    # convex parts (most): strictly starshaped w.r.t. any interior point, no kernel needed;
    # centroids and the radial-graph check for all of them at once
    ci = np.flatnonzero(convex)
    if len(ci):
        Pc = shapely.orient_polygons(parts[ci])
        cen, ok = _convex_star_points(Pc, seg)
        for i, P, c, good in zip(ci.tolist(), Pc.tolist(), cen, ok.tolist(), strict=True):
            if good:
                res[i] = [(P, c)]
    # the others: hole-free ones oriented and their rings taken in one call each
    rest = [i for i in range(len(parts)) if res[i] is None]
    hf = [i for i in rest if holes[i] == 0]
    oriented, rings = {}, {}
    if hf:
        Pfs = shapely.orient_polygons(parts[hf])
        fxy, foff = ring_arrays(Pfs)
        for k, i in enumerate(hf):
            oriented[i] = Pfs[k]
            rings[i] = fxy[foff[k]:foff[k + 1]]
    areas = shapely.area(parts)
    hulled: set[int] = set()
    late = False  # the deadline has passed: the parts left got their hulls where allowed
    k = 0
    while k < len(rest):
        if (not late and k >= EXACT_QUOTA and deadline is not None
                and clock_now() > deadline):
            # out of time: every part left gets its convex hull at once (vectorised, as the
            # convex parts; no kernel), unless the hull contains r0 or rg; only those are
            # decomposed
            late, left = True, rest[k:]
            _hull_pieces(parts, left, seg, pts, res)
            hulled.update(int(pidx[j]) for j in left if res[j] is not None)
            rest = rest[:k] + [j for j in left if res[j] is None]
            continue
        i = rest[k]
        k += 1
        P = parts[i]
        scale = math.sqrt(float(areas[i]))
        tol = 1e-3 * scale
        if holes[i] == 0:
            Pf = oriented[i]
            # polygon_kernel(Pf) without re-validating a validated, oriented, hole-free part
            kern = kernel_of_ring(rings[i])
            if not kern.is_empty and kern.area > 1e-10 * float(areas[i]):
                xr = _interior_point_off_segment(kern, seg, 1e-3 * scale, tol)
                if ring_star_ok(rings[i], xr):  # = is_strictly_starshaped(Pf, xr)
                    res[i] = [(Pf, xr)]
                    continue
        if (not late and k > EXACT_QUOTA and deadline is not None
                and clock_now() > deadline):
            # out of time: the convex hull contains the part, so F* shrinks (still safe),
            # and is one convex piece; not when it would swallow r0 or rg
            H = shapely.orient_polygons(shapely.convex_hull(P))
            if isinstance(H, shapely.Polygon) and not shapely.intersects(H, pts).any():
                wi = 1e-3 * math.sqrt(H.area)
                xr = _interior_point_off_segment(H, seg, wi, wi)
                if ring_star_ok(np.asarray(H.exterior.coords), xr):  # the field's predicate
                    res[i] = [(H, xr)]
                    hulled.add(int(pidx[i]))
                    continue
        pieces = shapely.orient_polygons(_convex_pieces(P))
        cen = shapely.get_coordinates(shapely.centroid(pieces))
        w = 1e-3 * np.sqrt(shapely.area(pieces))
        near = (shapely.distance(seg, shapely.points(cen)) <= w if seg is not None
                else np.zeros(len(pieces), bool))
        res[i] = [(piece, _interior_point_off_segment(piece, seg, wi, wi) if nr else c)
                  for piece, c, wi, nr in zip(pieces, cen, w, near, strict=True)]
    out: list[list] = [[] for _ in range(len(arr))]
    for i, r in zip(pidx.tolist(), res, strict=True):
        out[i].extend(r)
    return out, hulled


def fallback_star_world(polygons, r0, rg, *, rho: float = 0.0, reason: str = "",
                        owners: Sequence[int] | None = None, validated: bool = False,
                        keys: Sequence | None = None, pieces: dict | None = None,
                        over_budget: bool = False, deadline: float | None = None
                        ) -> StarWorld:
    r"""Star world with :math:`\mathcal F^\star = \mathcal F^\rho` (paper, section V).

    Every obstacle that is starshaped (no holes, kernel with interior) is kept, with its
    reference point inside its kernel; every other one is cut into convex pieces
    (:func:`convex_decomposition`), each with its centroid as reference point.  The obstacles
    may intersect: status ``"fallback"``; the free space is exactly the input one.

    The pieces depend only on the polygon (the reference point is moved off the strip about
    :math:`l(r^0, r^g)` when possible), so with ``keys`` (one exact identity key per polygon)
    and ``pieces`` (a dict ``key -> [(polygon, xr), ...]``, the caller's cache, updated in
    place) a polygon seen before costs a dictionary look-up: a step that falls back again
    pays only for the obstacles that moved.  A cached reference point that lies within
    :math:`10^{-3}\sqrt{\mathrm{area}}` of the current segment is moved off it again.
    ``validated``: ``polygons`` is an array :func:`tunnelqp.validation.check_polygons` returned.
    ``over_budget`` is recorded in the result (a fallback because the budget ran out).

    Anytime: once ``deadline`` (a ``tunnelqp.clock.now()`` value) has passed, a non-starshaped
    polygon not in ``pieces`` gets its convex hull as one piece instead of its decomposition
    when the hull contains neither r0 nor rg (:math:`\mathcal F^\star\subset\mathcal
    F^\rho`: safe, smaller free space; ``over_budget``, the reason says how many); hulls are
    not cached, so a later step decomposes the polygon when it has the time.
    """
    arr = np.asarray(polygons, dtype=object) if validated else check_polygons(polygons)
    r0 = check_point(r0, "r0")
    rg = check_point(rg, "rg")
    own = np.arange(len(arr)) if owners is None else np.asarray(owners, dtype=int)
    seg = shapely.linestrings(np.stack([r0, rg])) if np.any(r0 != rg) else None
    if keys is not None and len(keys) != len(arr):
        raise InvalidParameterError(f"{len(keys)} keys for {len(arr)} polygons")
    entries: list = [None] * len(arr)
    if keys is not None and pieces is not None:
        entries = [pieces.get(k) for k in keys]
    miss = [i for i, e in enumerate(entries) if e is None]
    cached = len(miss) < len(arr)
    if miss:
        fresh, hulled = _fallback_pieces(arr[miss] if cached else arr, seg,
                                         shapely.points([r0, rg]), deadline)
        for j, (i, e) in enumerate(zip(miss, fresh, strict=True)):
            entries[i] = e
            if keys is not None and pieces is not None and j not in hulled:
                pieces[keys[i]] = e
        if hulled:
            over_budget = True
            reason = "; ".join(r for r in (reason, f"{len(hulled)} obstacle(s) replaced by "
                                           "their convex hulls (budget)") if r)
    flat = [(i, P, xr) for i, e in enumerate(entries) for P, xr in e]
    if cached and seg is not None and flat:
        polys = np.array([f[1] for f in flat], dtype=object)
        xrs = np.array([f[2] for f in flat], dtype=float)
        w = 1e-3 * np.sqrt(shapely.area(polys))
        for k in np.flatnonzero(shapely.distance(seg, shapely.points(xrs)) <= w).tolist():
            i, P, xr = flat[k]
            flat[k] = (i, P, _star_point_off_segment(P, seg, float(w[k]), xr))
    own_l = own.tolist()
    out = tuple(StarObstacle(P, xr, (own_l[i],), False) for i, P, xr in flat)
    return StarWorld(out, float(rho), r0, rg, WorldStatus.FALLBACK, reason, tuple(arr), {},
                     over_budget=over_budget)


def _star_point_off_segment(P: shapely.Polygon, seg, w: float, xr: np.ndarray) -> np.ndarray:
    """A reference point of the star piece ``P`` (CCW, no holes) inside its kernel and off the
    strip of half-width ``w`` about ``seg`` when possible; else ``xr`` (its valid one)."""
    rxy, _ = ring_arrays(np.array([P], dtype=object))
    kern = kernel_of_ring(rxy)
    if kern.is_empty:
        return xr
    new = _interior_point_off_segment(kern, seg, w, w)
    return new if ring_star_ok(rxy, new) else xr

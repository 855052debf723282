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

import numba
import numpy as np
import shapely

from tunnelqp.geometry.points import finite_point
from tunnelqp.geometry.ringops import convex_flags
from tunnelqp.geometry.rings import as_polygon_array, polygon_parts, ring_arrays
from tunnelqp.world.starhull import kernel_of_ring, ring_star_ok, star_flags
from tunnelqp.world.types import StarObstacle, StarWorld, WorldStatus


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
    p = as_polygon_array([polygon], "polygon")[0]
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


def fallback_star_world(polygons, r0, rg, *, rho: float = 0.0, reason: str = "",
                        owners: Sequence[int] | None = None) -> StarWorld:
    r"""Star world with :math:`\mathcal F^\star = \mathcal F^\rho` (paper, section V).

    Every obstacle that is starshaped (no holes, kernel with interior) is kept, with its
    reference point inside its kernel; every other one is cut into convex pieces
    (:func:`convex_decomposition`), each with its centroid as reference point.  The obstacles
    may intersect: status ``"fallback"``; the free space is exactly the input one.
    """
    arr = as_polygon_array(polygons)
    r0 = finite_point(r0, "r0")
    rg = finite_point(rg, "rg")
    parts, pidx = polygon_parts(arr)
    own = np.asarray(owners, dtype=int)[pidx] if owners is not None else pidx
    seg = shapely.linestrings(np.stack([r0, rg])) if np.any(r0 != rg) else None
    holes = shapely.get_num_interior_rings(parts)
    cxy, coff = ring_arrays(parts)
    convex = convex_flags(cxy, coff, 1e-12) & (holes == 0)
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
        rxy, roff = ring_arrays(Pc)
        ok = star_flags(rxy, roff, np.ascontiguousarray(cen), 0.0)
        for k in np.flatnonzero(ok):
            res[ci[k]] = [StarObstacle(Pc[k], cen[k].copy(), (int(own[ci[k]]),), False)]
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
    for i in rest:
        P = parts[i]
        scale = math.sqrt(float(areas[i]))
        tol = 1e-3 * scale
        members = (int(own[i]),)
        if holes[i] == 0:
            Pf = oriented[i]
            # polygon_kernel(Pf) without re-validating a validated, oriented, hole-free part
            kern = kernel_of_ring(rings[i])
            if not kern.is_empty and kern.area > 1e-10 * float(areas[i]):
                xr = _interior_point_off_segment(kern, seg, 1e-3 * scale, tol)
                if ring_star_ok(rings[i], xr):  # = is_strictly_starshaped(Pf, xr)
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
    return StarWorld(tuple(out), float(rho), r0, rg, WorldStatus.FALLBACK, reason, tuple(arr), {})

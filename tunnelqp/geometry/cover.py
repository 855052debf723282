r"""A few convex pieces covering a polygon (for sums with convex sets: sweeps, dilations).

:func:`convex_cover` triangulates the polygon (GEOS constrained Delaunay: the triangles' vertices
are the polygon's own, and their union is the polygon) and merges adjacent pieces greedily,
longest shared edge first, while the convex hull of the two is (up to a relative area
``tol``) their union (Hertel & Mehlhorn's merge): at most four times the fewest convex
pieces, in practice one per convex lobe (a U: 3, an L: 2, a star with k spikes: about k + 1).
A merged piece *is* the hull, so every piece is convex and the pieces cover the polygon
(they may overlap it by the ``tol`` slack, never miss a point of it).

Why: for convex :math:`C_i` with :math:`\bigcup_i C_i \supset A`,
:math:`A \oplus B \subset \bigcup_i (C_i \oplus B)`, and :math:`C_i \oplus B` for a convex
(or polyline-hulled) :math:`B` is one convex hull of vertex sums (numba), so the sum of a
non-convex polygon costs a union of a few convex polygons instead of one per edge.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from tunnelqp.geometry.hull import hull_into
from tunnelqp.geometry.rings import ring_offsets

__all__ = ["convex_cover", "convex_hull_ring", "ring_unions", "ring_unions_flat"]


def convex_hull_ring(points: np.ndarray) -> np.ndarray:
    """Closed CCW ring of the convex hull of ``points`` (shape (m, 2)), collinear points
    dropped (:func:`tunnelqp.geometry.hull.hull_into`)."""
    pts = np.ascontiguousarray(points, dtype=float).reshape(-1, 2)
    ring = np.empty((2 * len(pts) + 1, 2))
    return ring[:hull_into(pts, ring, 0)]


def _area(ring: np.ndarray) -> float:
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * abs(float(np.dot(x[:-1], y[1:]) - np.dot(x[1:], y[:-1])))


def convex_cover(polygon: shapely.Polygon, tol: float = 1e-6) -> list[np.ndarray]:
    """Convex pieces covering ``polygon`` (module docstring), each as a closed CCW ring
    (k + 1, 2) as :func:`convex_hull_ring` writes it.

    A convex polygon (hull area within ``tol`` of its own) is one piece: its hull.  When the
    triangulation does not account for the polygon's area (a degenerate input), the single
    piece is the polygon's convex hull (conservative).
    """
    hull = convex_hull_ring(np.asarray(polygon.exterior.coords))
    area = float(polygon.area)
    if _area(hull) <= (1.0 + tol) * area:
        return [hull]
    tris = shapely.get_parts(shapely.constrained_delaunay_triangles(polygon))
    xy = shapely.get_coordinates(tris).reshape(len(tris), 4, 2)[:, :3]
    areas = [_area(np.vstack([t, t[:1]])) for t in xy]
    if not tris.size or abs(sum(areas) - area) > 1e-9 * max(area, 1.0):
        return [hull]
    parent = list(range(len(xy)))
    pieces = {i: xy[i] for i in range(len(xy))}
    piece_area = dict(enumerate(areas))

    def find(a: int) -> int:
        while parent[a] != a:
            a = parent[a]
        return a

    edges: dict[tuple, list[int]] = {}
    for i, t in enumerate(xy):
        for k in range(3):
            a, b = tuple(t[k]), tuple(t[(k + 1) % 3])
            edges.setdefault((a, b) if a <= b else (b, a), []).append(i)
    shared = sorted(((math.dist(*e), v[0], v[1]) for e, v in edges.items() if len(v) == 2),
                    reverse=True)
    for _, i, j in shared:
        a, b = find(i), find(j)
        if a == b:
            continue
        h = convex_hull_ring(np.vstack([pieces[a], pieces[b]]))
        ha = _area(h)
        if ha <= (1.0 + tol) * (piece_area[a] + piece_area[b]):
            parent[b] = a
            pieces[a], piece_area[a] = h[:-1], ha
            del pieces[b], piece_area[b]
    return [convex_hull_ring(v) for v in pieces.values()]


def ring_unions(groups: list[list[np.ndarray]]) -> list[shapely.Polygon]:
    """Per group of closed rings, the polygon of their union with holes filled
    (:func:`ring_unions_flat` of the rings stacked)."""
    rings = [r for g in groups for r in g]
    if not rings:
        return []
    return ring_unions_flat(np.vstack(rings), ring_offsets([len(r) for r in rings]),
                            [len(g) for g in groups])


def ring_unions_flat(xy: np.ndarray, offsets: np.ndarray, counts: list[int]
                     ) -> list[shapely.Polygon]:
    """Per group of ``counts[g]`` consecutive closed rings ``xy[offsets[r]:offsets[r +
    1]]``, the polygon of their union with holes filled (one vectorised construction for all
    rings; a union that is not one polygon, pieces that only touch, becomes its convex hull,
    which contains it)."""
    n = len(offsets) - 1
    if n == 0:
        return []
    # (closed rings: built as they are, one ring per polygon)
    polys = shapely.from_ragged_array(shapely.GeometryType.POLYGON, xy[:offsets[-1]], (
        np.asarray(offsets, dtype=np.int64), np.arange(n + 1, dtype=np.int64)))
    if all(c == 1 for c in counts):
        return polys.tolist()
    out: list[shapely.Polygon] = []
    k = 0
    for c in counts:
        part = polys[k:k + c]
        k += c
        if c == 1:
            out.append(part[0])
            continue
        u = shapely.union_all(part)
        if not isinstance(u, shapely.Polygon):
            u = shapely.convex_hull(u)
        # holes filled: the exterior ring's polygon (without holes: the union's own)
        out.append(u if shapely.get_num_interior_rings(u) == 0 else shapely.Polygon(u.exterior))
    return out

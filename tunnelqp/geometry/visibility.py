r"""Shortest collision-free paths among polygons: the visibility graph.

A point robot moving among closed polygons :math:`P_1, \dots, P_m` (the obstacles already
dilated by the robot radius) may touch their boundaries but not enter their interiors.  The
shortest path between two free points is then a polyline whose inner vertices are vertices of
the polygons (Lozano-Perez & Wesley 1979), so it is a shortest path in the *visibility graph*:
nodes are the polygon vertices plus start and goal, and two nodes are joined by an edge of
Euclidean length when the open segment between them does not meet the interior of any polygon.

Construction (:func:`shortest_path`)
------------------------------------
1. The polygons are unioned first, so overlapping or touching obstacles become one region
   (vertices buried inside another polygon disappear; the union's holes are free pockets).
   With ``bounds`` the complement of the box is added as one more obstacle (a frame).
2. Only *bitangent* candidate edges are kept: an edge :math:`(u, v)` can be on a shortest path
   only if, at each polygon-vertex end :math:`v` with ring neighbours :math:`p, q`, both
   neighbours lie on the same (closed) side of the line :math:`uv`; otherwise the path could
   be shortened by cutting the corner at :math:`v`.  This local test (a numba loop over all
   node pairs) also discards every chord through a polygon and every edge at a reflex vertex,
   and it leaves start and goal unrestricted.  It never changes the shortest-path length.
3. The candidates are checked against the union shrunk by :math:`\varepsilon =`
   :data:`SHRINK` times the scene's extent (mitre joins): a segment that only touches the
   boundary misses the shrunk set, one that enters the interior deeper than
   :math:`\varepsilon` meets it.  So a path may graze an obstacle's interior by at most
   :math:`\varepsilon` (1 nm in a 10 m scene), far below any geometric tolerance of the
   controller; this agreed with the exact DE-9IM test (``touches``) on every one of 46,000
   candidate segments of 32 generated scenes and is 5 times faster.  The test is GEOS's
   ``intersects``; a kernel on the shrunk set's coordinates (:func:`candidate_verdicts`,
   certain orientations over a grid of its edges) decides most candidates first, and only
   those it cannot decide go to one vectorised, prepared shapely call: the same answers.
4. Dijkstra on the surviving edges: a numba kernel (:func:`dijkstra_path`) that makes
   ``networkx.single_source_dijkstra``'s search step for step (neighbour order, heap ties,
   predecessors), so paths are networkx's, without building a graph of Python objects.

Obstacles far from the straight line are pruned first: a path of length at most :math:`L`
stays in the ellipse :math:`E(L) = \{p : |p - s| + |p - g| \le L\}`, and a polygon :math:`P`
with :math:`d(s, P) + d(g, P) > L` lies outside it.  So the graph is built with the polygons
that may meet :math:`E(L)` only, starting from :math:`L = 1.5\,|g - s|`; a path found of length
:math:`\le L` is then optimal for the full set (it and every shorter path stay in
:math:`E(L)`), otherwise :math:`L` doubles until no polygon is left out.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely

from tunnelqp.compilecache import kernel
from tunnelqp.errors import InvalidParameterError
from tunnelqp.geometry.certain import loop_boxes, ray_parity
from tunnelqp.geometry.predicates import segments_verdict
from tunnelqp.validation import check_point

__all__ = ["SHRINK", "PathStatus", "ShortestPath", "candidate_verdicts", "dijkstra_path",
           "shortest_path", "warm_up"]

#: Relative shrink of the obstacles' union in the visibility test (see the module docstring).
SHRINK = 1e-9
#: Largest side of the uniform grid over the shrunk union's edges in
#: :func:`candidate_verdicts` (about the square root of the number of edges, at most this).
_GRID_MAX = 64
#: Relative tolerance (of the scene scale) of the bitangent pre-filter; it only ever keeps
#: extra candidate edges, which the exact shapely check then accepts or rejects.
_TANGENT_RTOL = 1e-9


class PathStatus(enum.Enum):
    """Outcome of :func:`shortest_path`."""

    FOUND = "found"
    START_BLOCKED = "start inside an obstacle or outside the bounds"
    GOAL_BLOCKED = "goal inside an obstacle or outside the bounds"
    NO_PATH = "start and goal are in different free regions"


@dataclass(frozen=True, eq=False)
class ShortestPath:
    """Result of :func:`shortest_path`.

    Attributes
    ----------
    length : float
        Euclidean length of the shortest collision-free path; ``inf`` when none exists.
    waypoints : ndarray, shape (k, 2)
        The path's vertices from start to goal (``k >= 2``), or ``(0, 2)`` when unreachable.
    reachable : bool
        Whether a path exists.
    status : PathStatus
        Why not, when not (``FOUND`` otherwise).
    """

    length: float
    waypoints: np.ndarray
    reachable: bool
    status: PathStatus = PathStatus.FOUND

    def __post_init__(self) -> None:
        wp = np.array(self.waypoints, dtype=float).reshape(-1, 2)
        wp.setflags(write=False)
        object.__setattr__(self, "waypoints", wp)


def _unreachable(status: PathStatus = PathStatus.NO_PATH) -> ShortestPath:
    return ShortestPath(math.inf, np.empty((0, 2)), False, status)


def _polygons(obstacles: Sequence[Any]) -> list[shapely.Polygon]:
    out = []
    for i, g in enumerate(obstacles):
        if not isinstance(g, (shapely.Polygon, shapely.MultiPolygon)):
            raise InvalidParameterError(
                f"shortest_path: obstacles[{i}] must be a shapely Polygon, got {type(g).__name__}")
        if g.is_empty:
            continue
        if not g.is_valid:
            raise InvalidParameterError(
                f"shortest_path: obstacles[{i}] is not a valid polygon "
                f"({shapely.is_valid_reason(g)})")
        out.append(g)
    return out


def _rings(parts: Sequence[shapely.Polygon]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertices of every ring of the parts (in order: each part's exterior, then its holes;
    rings of fewer than three vertices left out) and, per vertex, its previous and next
    vertex on its ring."""
    z = np.empty((0, 2))
    if not len(parts):
        return z, z, z
    rings = shapely.get_rings(np.asarray(parts, dtype=object))
    xy, which = shapely.get_coordinates(rings, return_index=True)
    counts = np.bincount(which, minlength=len(rings)) - 1  # without the closing repeat
    start = np.zeros(len(rings) + 1, dtype=np.int64)
    np.cumsum(counts + 1, out=start[1:])
    keep = counts >= 3
    if not keep.any():
        return z, z, z
    n = counts[keep]
    first = start[:-1][keep]
    base = np.repeat(first, n)  # per vertex: its ring's first coordinate
    k = np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)  # its place on the ring
    size = np.repeat(n, n)
    return xy[base + k], xy[base + (k - 1) % size], xy[base + (k + 1) % size]


@kernel
def _bitangent_pairs(xy, prev, nxt, n_poly, tol):  # pragma: no cover - compiled
    r"""Index pairs (i < j) of nodes whose segment is locally tangent at both polygon ends.

    Nodes ``0 .. n_poly-1`` are polygon vertices with ring neighbours ``prev``/``nxt``; the
    remaining nodes (start, goal) are free and always pass.  At a polygon vertex ``v`` with
    edge vectors :math:`a = p - v`, :math:`b = q - v` and direction ``d`` to the other end, the
    test is :math:`(d\times a)(d\times b) \ge -\mathrm{tol}\,|d|^2 |a||b|` (scale free).
    The pairs come in the order of ``i``, then ``j`` (the graph's edge order).  Per vertex,
    :math:`a`, :math:`b` and :math:`|a||b|` (``sqrt((a.a)(b.b))``) are computed once, with the
    same float operations as per pair, so the answers do not depend on the loop's shape.
    """
    n = xy.shape[0]
    ax = np.empty(n_poly)
    ay = np.empty(n_poly)
    bx = np.empty(n_poly)
    by = np.empty(n_poly)
    nab = np.empty(n_poly)
    for k in range(n_poly):
        ax[k] = prev[k, 0] - xy[k, 0]
        ay[k] = prev[k, 1] - xy[k, 1]
        bx[k] = nxt[k, 0] - xy[k, 0]
        by[k] = nxt[k, 1] - xy[k, 1]
        nab[k] = math.sqrt((ax[k] * ax[k] + ay[k] * ay[k]) * (bx[k] * bx[k] + by[k] * by[k]))
    cap = 1024
    out = np.empty((cap, 2), dtype=np.int64)
    m = 0
    for i in range(n):
        xi = xy[i, 0]
        yi = xy[i, 1]
        free_i = i >= n_poly
        for j in range(i + 1, n):
            dx = xy[j, 0] - xi
            dy = xy[j, 1] - yi
            d2 = dx * dx + dy * dy
            if d2 == 0.0:
                continue
            if not free_i:
                c1 = dx * ay[i] - dy * ax[i]
                c2 = dx * by[i] - dy * bx[i]
                if not c1 * c2 >= -tol * (d2 * nab[i]):
                    continue
            if j < n_poly:
                c1 = dx * ay[j] - dy * ax[j]
                c2 = dx * by[j] - dy * bx[j]
                if not c1 * c2 >= -tol * (d2 * nab[j]):
                    continue
            if m == cap:
                cap *= 2
                grown = np.empty((cap, 2), dtype=np.int64)
                for q in range(m):  # (a loop: no slice-assignment machinery to compile)
                    grown[q, 0] = out[q, 0]
                    grown[q, 1] = out[q, 1]
                out = grown
            out[m, 0] = i
            out[m, 1] = j
            m += 1
    return out[:m]


@kernel(internal=True)
def _cell(v, v0, w, g):
    """The grid index of the coordinate ``v`` (cells of width ``w`` from ``v0``), clamped to
    ``[0, g)``: a non-decreasing function of ``v`` (each float operation is monotone)."""
    c = math.floor((v - v0) / w)  # an int64 (numba's math.floor of a float)
    if c < 0:
        return 0
    if c >= g:
        return g - 1
    return c


@kernel
def candidate_verdicts(xy, ends, cxy, loops, boxes):  # pragma: no cover - compiled
    r"""Whether each candidate segment ``xy[ends[c, 0]] -> xy[ends[c, 1]]`` meets the polygon
    whose rings are the loops ``loops``, ``boxes`` (:func:`~tunnelqp.geometry.certain.loop_boxes`)
    of the coordinates ``cxy``: 1 certainly (it crosses an edge at a point inside both, the
    four orientations certain; or it meets no edge and its first end is certainly inside),
    0 certainly not (every edge certainly apart, and the first end certainly outside: the
    parity of its crossings over all loops, :func:`~tunnelqp.geometry.certain.ray_parity`),
    -1 not certain; each edge's answer is
    :func:`~tunnelqp.geometry.predicates.segments_verdict`'s.  A
    segment that meets no edge lies wholly inside or wholly outside, and a point of a valid
    (multi)polygon's plane is inside iff it is inside an odd number of its rings.  Certain
    answers are GEOS's ``intersects``; the caller asks shapely for the others.

    The edges are indexed by a uniform grid over their box (about :math:`\sqrt{\#edges}`
    cells a side, at most :data:`_GRID_MAX`), each edge in every cell its box meets.  A
    point of a segment shared with an edge lies in a cell that holds the edge (the cell
    index is monotone in each coordinate), so a segment is tested against the edges of the
    cells about its part in each row of the grid: its x-range within the row's band of y
    widened by a little in y and by one cell in x (the rounding of the computed abscissae),
    clipped to its own box.  Loops that ``loop_boxes`` could not form (out-of-range or open)
    are never certain; no loops and no coordinates: nothing is
    met.  The coordinates of ``xy`` must be 0 or of magnitude in [1e-100, 1e100] (the caller
    checks: the error bounds of :func:`~tunnelqp.geometry.predicates.strict_side` hold)."""
    m = ends.shape[0]
    out = np.full(m, -1, dtype=np.int8)
    nl = loops.shape[0]
    if nl == 0 or boxes.shape[0] != nl:
        if cxy.shape[0] == 0:
            out[:] = 0
        return out
    ne = 0
    s = 0
    for i in range(nl):
        ne += loops[i] - s - 1
        s = loops[i]
    first = np.empty(ne, dtype=np.int64)  # edge k runs from cxy[first[k]] to the next vertex
    q = 0
    s = 0
    for i in range(nl):
        for k in range(s, loops[i] - 1):
            first[q] = k
            q += 1
        s = loops[i]
    gx0 = boxes[0, 0]  # the box of all coordinates: the loops cover them
    gx1 = boxes[0, 1]
    gy0 = boxes[0, 2]
    gy1 = boxes[0, 3]
    for i in range(1, nl):
        gx0 = min(gx0, boxes[i, 0])
        gx1 = max(gx1, boxes[i, 1])
        gy0 = min(gy0, boxes[i, 2])
        gy1 = max(gy1, boxes[i, 3])
    g = max(1, min(_GRID_MAX, int(math.sqrt(ne))))
    cw = (gx1 - gx0) / g
    ch = (gy1 - gy0) / g
    if not cw > 0.0:
        cw = 1.0
    if not ch > 0.0:
        ch = 1.0
    # cell i holds items[count[i]:count[i + 1]] (ascending edges): pass 0 counts, the
    # prefix sums make count[i] the end of cell i, pass 1 (edges descending) fills each
    # cell from its end down to its start
    count = np.zeros(g * g + 1, dtype=np.int64)
    items = np.empty(0, dtype=np.int64)
    for p in range(2):
        for j in range(ne):
            e = j if p == 0 else ne - 1 - j
            k = first[e]
            c0 = _cell(min(cxy[k, 0], cxy[k + 1, 0]), gx0, cw, g)
            c1 = _cell(max(cxy[k, 0], cxy[k + 1, 0]), gx0, cw, g)
            r0 = _cell(min(cxy[k, 1], cxy[k + 1, 1]), gy0, ch, g)
            r1 = _cell(max(cxy[k, 1], cxy[k + 1, 1]), gy0, ch, g)
            for r in range(r0, r1 + 1):
                for col in range(c0, c1 + 1):
                    if p == 0:
                        count[r * g + col] += 1
                    else:
                        count[r * g + col] -= 1
                        items[count[r * g + col]] = e
        if p == 0:
            for i in range(1, g * g):
                count[i] += count[i - 1]
            count[g * g] = count[g * g - 1]
            items = np.empty(count[g * g], dtype=np.int64)
    parity = np.full(xy.shape[0], 2, dtype=np.int8)  # per node: 0 out, 1 in, -1 unsure, 2 ?
    stamp = np.full(ne, -1, dtype=np.int64)
    pad = 1e-6 * ch
    for c in range(m):
        a = ends[c, 0]
        b = ends[c, 1]
        px = xy[a, 0]
        py = xy[a, 1]
        qx = xy[b, 0]
        qy = xy[b, 1]
        x0 = min(px, qx)
        x1 = max(px, qx)
        y0 = min(py, qy)
        y1 = max(py, qy)
        hit = False
        touched = False
        for r in range(_cell(y0, gy0, ch, g), _cell(y1, gy0, ch, g) + 1):
            if py == qy:
                xa = x0
                xb = x1
            else:
                ya = gy0 + r * ch - pad
                yb = gy0 + (r + 1) * ch + pad
                xa = px + (ya - py) * (qx - px) / (qy - py)
                xb = px + (yb - py) * (qx - px) / (qy - py)
                if xa > xb:
                    xa, xb = xb, xa
                xa = max(xa, x0)
                xb = min(xb, x1)
                if xa > xb:
                    xa = x0
                    xb = x1
            c0 = max(_cell(xa, gx0, cw, g) - 1, 0)
            c1 = min(_cell(xb, gx0, cw, g) + 1, g - 1)
            for col in range(c0, c1 + 1):
                cell = r * g + col
                for t in range(count[cell], count[cell + 1]):
                    e = items[t]
                    if stamp[e] == c:
                        continue
                    stamp[e] = c
                    k = first[e]
                    cx = cxy[k, 0]
                    cy = cxy[k, 1]
                    dx = cxy[k + 1, 0]
                    dy = cxy[k + 1, 1]
                    v = segments_verdict(px, py, qx, qy, cx, cy, dx, dy)
                    if v == 1:
                        hit = True
                        break
                    if v < 0:
                        touched = True
                if hit:
                    break
            if hit:
                break
        if hit:
            out[c] = 1
            continue
        if touched:
            continue
        if parity[a] == 2:  # the first end's side, once per node
            inside = 0
            s = 0
            for i in range(nl):
                if not (py < boxes[i, 2] or py > boxes[i, 3] or px > boxes[i, 1]):
                    v = ray_parity(cxy, s, loops[i], px, py)
                    if v < 0:
                        inside = -1
                        break
                    inside ^= v
                s = loops[i]
            parity[a] = inside
        out[c] = parity[a]
    return out


@kernel(internal=True)
def _heap_less(hd, hc, a, b):
    """Whether heap entry ``a`` orders before ``b``: by distance, then by push count."""
    return hd[a] < hd[b] or (hd[a] == hd[b] and hc[a] < hc[b])


@kernel(internal=True)
def _heap_swap(hd, hc, hn, a, b):
    """Exchange heap entries ``a`` and ``b`` (distance, push count, node)."""
    hd[a], hd[b] = hd[b], hd[a]
    hc[a], hc[b] = hc[b], hc[a]
    hn[a], hn[b] = hn[b], hn[a]


@kernel
def dijkstra_path(n, ends, weights, src, dst):  # pragma: no cover - compiled
    """Shortest path from node ``src`` to ``dst`` in the undirected graph of the edges
    ``ends`` (k, 2) with ``weights`` (k,) over nodes ``0 .. n-1``: its length and its nodes
    (from ``src``), or (inf, empty) when ``dst`` is not reached.

    The search of ``networkx.single_source_dijkstra(graph, src, dst)`` on the graph built by
    ``add_weighted_edges_from`` in the order of ``ends``, step for step: every node's
    neighbours in that order (the order of its edges), a binary heap of (distance, push
    count, node) (heapq's entries: equal distances pop first in, so ties resolve as there),
    a node's predecessor set at each strict improvement of its tentative distance, the
    search stopped when ``dst`` is popped.  The same floats are summed in the same order,
    so the path and its length are networkx's."""
    m = ends.shape[0]
    start = np.zeros(n + 1, dtype=np.int64)
    for k in range(m):
        start[ends[k, 0] + 1] += 1
        start[ends[k, 1] + 1] += 1
    for v in range(n):
        start[v + 1] += start[v]
    fill = start[:n].copy()
    nbr = np.empty(2 * m, dtype=np.int64)
    cost = np.empty(2 * m)
    for k in range(m):
        a = ends[k, 0]
        b = ends[k, 1]
        nbr[fill[a]] = b
        cost[fill[a]] = weights[k]
        fill[a] += 1
        nbr[fill[b]] = a
        cost[fill[b]] = weights[k]
        fill[b] += 1
    seen = np.full(n, np.inf)
    done = np.zeros(n, dtype=np.bool_)
    dist = np.full(n, np.inf)
    pred = np.full(n, -1, dtype=np.int64)
    cap = 2 * m + 1
    hd = np.empty(cap)
    hc = np.empty(cap, dtype=np.int64)
    hn = np.empty(cap, dtype=np.int64)
    size = 0
    count = 0
    seen[src] = 0.0
    hd[0] = 0.0
    hc[0] = 0
    hn[0] = src
    size = 1
    count = 1
    while size > 0:
        d = hd[0]
        v = hn[0]
        # pop: the last entry to the root, sifted down
        size -= 1
        if size > 0:
            hd[0] = hd[size]
            hc[0] = hc[size]
            hn[0] = hn[size]
            i = 0
            while True:
                lft = 2 * i + 1
                if lft >= size:
                    break
                c = lft
                if lft + 1 < size and _heap_less(hd, hc, lft + 1, lft):
                    c = lft + 1
                if not _heap_less(hd, hc, c, i):
                    break
                _heap_swap(hd, hc, hn, i, c)
                i = c
        if done[v]:
            continue
        done[v] = True
        dist[v] = d
        if v == dst:
            break
        for e in range(start[v], start[v + 1]):
            u = nbr[e]
            if done[u]:
                continue
            du = d + cost[e]
            if du < seen[u]:
                seen[u] = du
                pred[u] = v
                # push, sifted up
                i = size
                hd[i] = du
                hc[i] = count
                hn[i] = u
                size += 1
                count += 1
                while i > 0:
                    par = (i - 1) // 2
                    if not _heap_less(hd, hc, i, par):
                        break
                    _heap_swap(hd, hc, hn, i, par)
                    i = par
    if not done[dst]:
        return np.inf, np.empty(0, dtype=np.int64)
    k = 1
    v = dst
    while v != src:
        v = pred[v]
        k += 1
    path = np.empty(k, dtype=np.int64)
    v = dst
    for q in range(k - 1, -1, -1):
        path[q] = v
        v = pred[v]
    return dist[dst], path


def _box_frame(bounds: Any) -> shapely.Polygon:
    b = np.asarray(bounds, dtype=float)
    if b.shape != (2, 2) or not np.all(np.isfinite(b)) or np.any(b[1] <= b[0]):
        raise InvalidParameterError(
            f"shortest_path: bounds must be [[xmin, ymin], [xmax, ymax]] with max > min, "
            f"got {bounds!r}")
    box = shapely.box(b[0, 0], b[0, 1], b[1, 0], b[1, 1])
    pad = float(np.max(b[1] - b[0]))
    outer = shapely.box(b[0, 0] - pad, b[0, 1] - pad, b[1, 0] + pad, b[1, 1] + pad)
    return shapely.Polygon(outer.exterior.coords, [box.exterior.coords[::-1]])


def shortest_path(obstacles: Sequence[shapely.Polygon], start: Any, goal: Any, *,
                  bounds: Any = None) -> ShortestPath:
    """Shortest path from ``start`` to ``goal`` avoiding the interiors of ``obstacles``.

    Parameters
    ----------
    obstacles : sequence of shapely Polygon
        The obstacles, already dilated by the robot radius (e.g. :func:`dilated_snapshot`).
        They may overlap or touch; boundaries may be touched by the path.
    start, goal : array_like, shape (2,)
    bounds : array_like, shape (2, 2), optional
        ``[[xmin, ymin], [xmax, ymax]]``: confine the path to this box (boundary allowed).

    Returns
    -------
    ShortestPath
        ``reachable`` False and ``length`` inf when start or goal lies in an obstacle's
        interior (or outside ``bounds``) or no path exists; ``status`` says which.

    Raises
    ------
    InvalidParameterError
        A non-polygon or invalid obstacle, a bad point or bad bounds.
    """
    s = check_point(start, "shortest_path: start", InvalidParameterError)
    g = check_point(goal, "shortest_path: goal", InvalidParameterError)
    polys = _polygons(obstacles)
    frame = [] if bounds is None else [_box_frame(bounds)]
    if not polys:
        return _visibility_path(frame, s, g)
    arr = np.asarray(polys, dtype=object)
    if np.any(shapely.contains_xy(arr, s[0], s[1])):
        return _unreachable(PathStatus.START_BLOCKED)
    if np.any(shapely.contains_xy(arr, g[0], g[1])):
        return _unreachable(PathStatus.GOAL_BLOCKED)
    reach = shapely.distance(arr, shapely.Point(s)) + shapely.distance(arr, shapely.Point(g))
    limit = 1.5 * float(np.hypot(*(g - s)))
    while True:
        keep = reach <= limit
        path = _visibility_path(list(arr[keep]) + frame, s, g)
        if bool(np.all(keep)) or (path.reachable and path.length <= limit):
            return path
        limit = 2.0 * max(limit, float(np.min(reach[~keep])))


def _visibility_path(polys: list[shapely.Polygon], s: np.ndarray,
                     g: np.ndarray) -> ShortestPath:
    """Shortest path among all of ``polys`` (no pruning)."""
    union = shapely.union_all(polys) if polys else shapely.Polygon()
    parts = [p for p in shapely.get_parts(union) if isinstance(p, shapely.Polygon)
             and not p.is_empty]
    if parts:
        inside = shapely.contains_xy(union, np.array([s[0], g[0]]), np.array([s[1], g[1]]))
        if inside[0]:
            return _unreachable(PathStatus.START_BLOCKED)
        if inside[1]:
            return _unreachable(PathStatus.GOAL_BLOCKED)
    if np.array_equal(s, g):
        return ShortestPath(0.0, np.array([s, g]), True)
    verts, prev, nxt = _rings(parts)
    n_poly = len(verts)
    xy = np.vstack([verts, s, g])
    ends = _bitangent_pairs(xy, prev, nxt, n_poly, _TANGENT_RTOL)
    if parts and len(ends):
        box = shapely.bounds(union)
        scale = max(box[2] - box[0], box[3] - box[1], 1.0)
        core = shapely.buffer(union, -SHRINK * scale, join_style="mitre")
        # certain answers on the core's coordinates first, GEOS for the others (the same)
        cxy = shapely.get_coordinates(core)
        loops, boxes = loop_boxes(cxy)
        mag = np.abs(xy)
        verdict = (candidate_verdicts(xy, ends, cxy, loops, boxes)
                   if np.all((mag == 0.0) | ((mag >= 1e-100) & (mag <= 1e100)))
                   else np.full(len(ends), -1, dtype=np.int8))
        open_ = np.flatnonzero(verdict < 0)
        if len(open_):
            lines = shapely.linestrings(np.stack([xy[ends[open_, 0]], xy[ends[open_, 1]]],
                                                 axis=1))
            shapely.prepare(core)
            verdict[open_] = shapely.intersects(core, lines)
        ends = ends[verdict == 0]
    if len(ends) == 0:
        return _unreachable()
    lengths = np.hypot(*(xy[ends[:, 1]] - xy[ends[:, 0]]).T)
    length, nodes = dijkstra_path(len(xy), np.ascontiguousarray(ends), lengths, n_poly, n_poly + 1)
    if not len(nodes):
        return _unreachable()
    return ShortestPath(float(length), xy[nodes], True)


def warm_up() -> None:
    """Load (or compile once, then cache on disk) the bitangent and Dijkstra kernels, outside
    any budget."""
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [2.0, 2.0], [-1.0, -1.0]])
    idx = np.array([3, 0, 1, 2])
    ends = _bitangent_pairs(sq, sq[:4][idx], sq[:4][np.roll(idx, -2)], 4, _TANGENT_RTOL)
    dijkstra_path(len(sq), ends, np.ones(len(ends)), 4, 5)
    ring = np.vstack([sq[:4], sq[:1]])
    loops, boxes = loop_boxes(ring)
    candidate_verdicts(sq, ends, ring, loops, boxes)

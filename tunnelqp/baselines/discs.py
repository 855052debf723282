r"""Covering a polygon by discs with a bounded over-approximation (for explicit obstacle MPC).

An MPC with explicit obstacle constraints needs each obstacle as smooth inequalities; the
usual choice is a union of discs :math:`\bigcup_j B(c_j, r_j) \supseteq P`, giving the
constraints :math:`\|p - c_j\|^2 \ge r_j^2`.  :func:`disc_cover` builds such a covering with
two guarantees, for a tolerance :math:`\delta > 0`:

* **covering**: every point of :math:`P` lies in some disc;
* **bounded excess**: every disc lies within :math:`\delta` of :math:`P` (each centre is a point
  of :math:`P` and :math:`r_j = d(c_j, \partial P) + \delta`), so the union is contained in
  :math:`P \oplus B(0, \delta)`.

Construction.  A grid of square cells of side :math:`g = \delta/2` is laid over the bounding box;
the cells that may meet :math:`P` (centre within :math:`g/\sqrt2` of :math:`P`) must be covered.
The candidate centres are the cell centres inside :math:`P` and, for the others, their nearest
points on :math:`P`.  A candidate *covers* a cell when the cell's centre :math:`s` satisfies
:math:`\|s - c\| \le r - g/\sqrt2`; then the whole cell (within :math:`g/\sqrt2` of :math:`s`)
lies in the disc.  Each cell can be covered by the candidate at its own nearest point of
:math:`P` (radius :math:`\ge\delta`, distance :math:`\le g/\sqrt2`, and
:math:`\delta - g/\sqrt2 \ge g/\sqrt2` as :math:`g \le \delta/\sqrt2`), and the centre of the
largest inscribed circle is a candidate too.  The greedy set cover (take the
candidate covering the most uncovered cells, repeat) therefore terminates.  The large discs it
picks first sit on the medial axis of :math:`P`: a circle is covered by one disc of radius
:math:`R + \delta`, a :math:`w \times l` rectangle by a row of discs of radius about
:math:`w/2 + \delta`.
"""

from __future__ import annotations

import math
from collections import OrderedDict

import numpy as np
import shapely

from tunnelqp.compilecache import kernel
from tunnelqp.errors import InvalidParameterError

__all__ = ["DiscCover", "disc_cover"]


class DiscCover:
    """Centres ``(m, 2)`` and radii ``(m,)`` of the discs covering one polygon (read-only)."""

    __slots__ = ("centres", "radii")

    def __init__(self, centres: np.ndarray, radii: np.ndarray) -> None:
        self.centres = np.asarray(centres, dtype=float).reshape(-1, 2)
        self.radii = np.asarray(radii, dtype=float).reshape(-1)
        self.centres.setflags(write=False)
        self.radii.setflags(write=False)

    def __len__(self) -> int:
        return len(self.radii)

    def shifted(self, offset: np.ndarray) -> DiscCover:
        return DiscCover(self.centres + offset, self.radii)


def disc_cover(polygon: shapely.Polygon, excess: float) -> DiscCover:
    r"""Discs covering ``polygon``, each within ``excess`` of it (module docstring).

    Parameters
    ----------
    polygon : shapely Polygon or MultiPolygon
    excess : float
        :math:`\delta > 0`: the union of the discs lies in ``polygon`` dilated by ``excess``.

    Raises
    ------
    InvalidParameterError
        Not a valid (Multi)Polygon, or ``excess`` not a finite number > 0.
    """
    if not (isinstance(excess, (int, float, np.floating)) and math.isfinite(excess)
            and excess > 0):
        raise InvalidParameterError(f"disc_cover: excess={excess!r} must be a finite number > 0")
    if not isinstance(polygon, (shapely.Polygon, shapely.MultiPolygon)) or not polygon.is_valid:
        raise InvalidParameterError(
            f"disc_cover: expected a valid shapely Polygon, got {type(polygon).__name__}")
    if polygon.is_empty:
        return DiscCover(np.empty((0, 2)), np.empty(0))
    g = 0.5 * float(excess)
    half_diag = g / math.sqrt(2.0)
    x0, y0, x1, y1 = polygon.bounds
    xs = np.arange(x0 + 0.5 * g, x1 + g, g)
    ys = np.arange(y0 + 0.5 * g, y1 + g, g)
    X, Y = np.meshgrid(xs, ys)
    cells = np.c_[X.ravel(), Y.ravel()]
    pts = shapely.points(cells)
    shapely.prepare(polygon)
    dist = shapely.distance(polygon, pts)
    keep = dist <= half_diag
    cells, pts, dist = cells[keep], pts[keep], dist[keep]
    inside = dist == 0.0
    # candidate centres: the cells inside P, the nearest points of P for the others, and the
    # centre of the largest inscribed circle (one disc for a round obstacle)
    outside_idx = np.flatnonzero(~inside)
    cand = cells.copy()
    if outside_idx.size:
        lines = shapely.shortest_line(polygon, pts[outside_idx])
        cand[outside_idx] = shapely.get_coordinates(shapely.get_point(lines, 0))
    parts = shapely.get_parts(polygon)
    mic = shapely.maximum_inscribed_circle(parts, tolerance=0.1 * g)
    cand = np.vstack([cand, shapely.get_coordinates(shapely.get_point(mic, 0))])
    inner = np.r_[inside, np.ones(len(parts), dtype=bool)]
    radius = shapely.distance(polygon.boundary, shapely.points(cand)) * inner + excess
    reach = np.maximum(radius - half_diag, 0.0)
    chosen = _greedy_cover(cand, reach * reach, cells)
    if chosen[-1] < 0:  # cannot happen (see the module docstring)
        raise AssertionError("disc_cover: a cell no candidate covers")
    return DiscCover(cand[chosen], radius[chosen])


@kernel
def _greedy_cover(cand, reach2, cells):  # pragma: no cover - compiled
    """Greedy set cover: indices of the chosen candidates (a final -1 if some cell is left).

    Candidate ``i`` covers cell ``j`` when ``|cells[j] - cand[i]|^2 <= reach2[i]``.  The gains
    are kept up to date by decrementing, per newly covered cell, every candidate covering it,
    so the whole cover costs O(candidates x cells).
    """
    nc, ns = cand.shape[0], cells.shape[0]
    cov = np.zeros((nc, ns), dtype=np.bool_)
    gain = np.zeros(nc, dtype=np.int64)
    for i in range(nc):
        for j in range(ns):
            dx = cells[j, 0] - cand[i, 0]
            dy = cells[j, 1] - cand[i, 1]
            if dx * dx + dy * dy <= reach2[i]:
                cov[i, j] = True
                gain[i] += 1
    uncovered = np.ones(ns, dtype=np.bool_)
    left = ns
    out = []
    while left > 0:
        i = int(np.argmax(gain))
        if gain[i] == 0:
            out.append(-1)
            break
        out.append(i)
        for j in range(ns):
            if cov[i, j] and uncovered[j]:
                uncovered[j] = False
                left -= 1
                for k in range(nc):
                    if cov[k, j]:
                        gain[k] -= 1
    return np.array(out, dtype=np.int64)


class DiscCoverCache:
    """:func:`disc_cover` memoised per polygon *shape*: a translated copy of a polygon seen
    before (a moving obstacle's next pose) reuses its discs, shifted.  The key is the ring's
    coordinates relative to its first vertex, rounded to 1e-9 m; least recently used entries
    beyond ``size`` are dropped."""

    def __init__(self, excess: float, size: int = 256) -> None:
        self.excess = float(excess)
        self.size = int(size)
        self._store: OrderedDict[bytes, DiscCover] = OrderedDict()

    def __len__(self) -> int:
        """Number of shapes stored."""
        return len(self._store)

    def __call__(self, polygon: shapely.Polygon) -> DiscCover:
        if isinstance(polygon, shapely.Polygon) and not polygon.interiors and not polygon.is_empty:
            xy = shapely.get_coordinates(polygon.exterior)
            origin = xy[0].copy()
            key = np.round((xy - origin) * 1e9).astype(np.int64).tobytes()
        else:
            origin = np.zeros(2)
            key = shapely.to_wkb(polygon)
        hit = self._store.get(key)
        if hit is None:
            cover = disc_cover(polygon, self.excess)
            hit = cover.shifted(-origin)
            self._store[key] = hit
            if len(self._store) > self.size:
                self._store.popitem(last=False)
        else:
            self._store.move_to_end(key)
        return hit.shifted(origin)

r"""Routes in :math:`\mathcal F^\rho`: is the goal reachable at this clearance, and which way.

Two questions the paper's Algorithm 1 does not ask, both about the free set
:math:`\mathcal F^\rho` (the plane minus the :math:`\rho`-dilated obstacles):

1. **Connectivity** (:func:`separated`).  The clearance :math:`\rho` is reduced only while the
   initial reference set is empty, i.e. only near the robot.  A doorway or gap narrower than
   :math:`2\rho` (after the robot-radius dilation) is closed in :math:`\mathcal F^\rho`, so
   :math:`r^0` and :math:`r^g` can lie in different components: no path in any
   :math:`\mathcal F^\star \subset \mathcal F^\rho` joins them, and the guiding field leads the
   robot to the point nearest the goal in its own component, where it stands for good.  The
   free components are the faces of the union :math:`U` of the dilated obstacles: the
   unbounded one and one per hole of a part of :math:`U` (a hole may contain further parts
   with holes).  Two free points lie in the same face iff every hole contains both or
   neither, so the test is one union and two point-in-polygon tests per hole.
2. **Waypoint** (:func:`route_waypoint`).  When no disjoint star world exists (a building's
   walls join into one cluster around the robot: no admissible kernel), the fallback world's
   pieces intersect and the field can converge to a point other than :math:`r^g` (a concave
   corner between two walls, the goal behind it).  The shortest path from :math:`r^0` to
   :math:`r^g` in :math:`\mathcal F^\rho` (:func:`tunnelqp.geometry.visibility.shortest_path`
   among the obstacles dilated by a further fraction of :math:`\rho`, :data:`ROUTE_OFFSETS`,
   so that its corners keep clearance from :math:`\mathcal O^\rho`) gives a waypoint: the
   farthest point of that route seen from :math:`r^0` along a straight segment in
   :math:`\mathcal F^\rho`.
   With the waypoint as the field's goal the straight attractor :math:`f_a` never points
   into a wall; the robot sees the next stretch of the route as it rounds each corner.

Neither changes the safety argument: the waypoint is a point of :math:`\mathcal F^\rho` and the
world is the same :math:`\mathcal F^\star = \mathcal F^\rho` fallback, only its goal differs.
"""

from __future__ import annotations

import numpy as np
import shapely

from tunnelqp.geometry.visibility import shortest_path

__all__ = ["ROUTE_OFFSETS", "SIMPLIFY_FRACTION", "VISIBILITY_TOLERANCE", "WAYPOINT_BISECTIONS",
           "route_waypoint", "separated"]

#: Extra dilations of the obstacles for the route, as fractions of rho (at most half their
#: distance from r0 and rg, so neither is covered), tried in turn until a route exists: the
#: route's corners then keep clearance from O^rho and the segment to the waypoint bends round
#: the corner; a gap that the offset closes is routed with a smaller one.
ROUTE_OFFSETS = (0.5, 0.1, 0.0)
#: Simplification tolerance of the route's obstacles, as a fraction of rho (they are then
#: dilated by it again, so they still contain the rho-dilated obstacles).
SIMPLIFY_FRACTION = 0.1
#: A segment "sees" a point when it misses the rho-dilated obstacles shrunk by this fraction
#: of rho: grazing a corner by less is left to the field (it bends the path round it).
VISIBILITY_TOLERANCE = 0.25
#: Bisection steps for the farthest visible point on the first hidden leg of the route.
WAYPOINT_BISECTIONS = 12


def separated(dilated: np.ndarray, a: np.ndarray, b: np.ndarray,
              union: shapely.Geometry | None = None) -> bool:
    """True when the free points ``a`` and ``b`` lie in different components of the
    complement of the union of ``dilated`` (module docstring, 1).  ``union``: that union, when
    the caller has it."""
    if len(dilated) == 0:
        return False
    U = shapely.union_all(dilated) if union is None else union
    holes = [shapely.Polygon(ring) for part in shapely.get_parts(U)
             if isinstance(part, shapely.Polygon) for ring in part.interiors]
    if not holes:
        return False
    H = np.array(holes, dtype=object)
    ina = shapely.contains_xy(H, a[0], a[1])
    inb = shapely.contains_xy(H, b[0], b[1])
    return bool(np.any(ina != inb))


def _visible(polys: np.ndarray, a: np.ndarray, b: np.ndarray) -> bool:
    return not bool(np.any(shapely.intersects(polys, shapely.linestrings(np.stack([a, b])))))


def route_waypoint(dilated: np.ndarray, r0: np.ndarray, rg: np.ndarray, rho: float,
                   previous: np.ndarray | None = None, search: bool = True
                   ) -> tuple[np.ndarray | None, np.ndarray | None]:
    r"""The farthest point of the shortest route from ``r0`` to ``rg`` in :math:`\mathcal F^\rho`
    that ``r0`` sees (module docstring, 2), and the route to keep for the next call; the
    point is None when ``r0`` sees ``rg`` (or no route exists): then ``rg`` itself is the goal.

    The route is searched among ``dilated`` (the :math:`\rho`-dilated obstacles) each dilated
    by a fraction of :math:`\rho` (:data:`ROUTE_OFFSETS`, the first that leaves them joined,
    :func:`separated`), simplified first (:data:`SIMPLIFY_FRACTION`) and dilated again, all
    at most half their distance from ``r0`` and ``rg``; the last try is ``dilated`` itself.  "Sees":
    the segment misses ``dilated`` shrunk by :data:`VISIBILITY_TOLERANCE` :math:`\rho`; on
    the first hidden leg the farthest visible point is bisected.  The point may lie on or in
    an obstacle of ``dilated`` by up to that tolerance: the caller projects it onto
    :math:`\mathcal F^\rho`.

    ``previous`` (the route this function returned at the last step) is reused, from the new
    ``r0``, while it ends at the same ``rg``, its legs after the first still miss the shrunk
    obstacles and ``r0`` sees part of it: no visibility graph at every step.  The route
    returned starts at ``r0`` and continues at the last vertex before the first one hidden
    from ``r0``.  ``search=False`` (no time left for a visibility graph): only that reuse; the
    point is None and ``previous`` is returned when it does not apply.
    """
    if len(dilated) == 0:
        return None, None
    seen = shapely.buffer(dilated, -VISIBILITY_TOLERANCE * rho, quad_segs=2, join_style="mitre")
    if _visible(seen, r0, rg):
        return None, None
    if previous is not None and len(previous) >= 3 and np.array_equal(previous[-1], rg):
        rest = previous[1:]
        legs = shapely.linestrings(rest)
        if not np.any(shapely.intersects(seen, legs)):
            wp, route = _farthest_seen(seen, np.vstack([r0, rest]))
            if wp is not None:
                return wp, route
    if not search:
        return None, previous
    near = np.minimum(shapely.distance(dilated, shapely.Point(r0)),
                      shapely.distance(dilated, shapely.Point(rg)))
    for fraction in ROUTE_OFFSETS:  # a narrow gap may close at the larger offsets
        if fraction > 0:
            # coarse supersets: simplified by t (the boundary moves by at most t), then
            # dilated by t plus the offset, so the visibility graph has few vertices
            t = np.minimum(SIMPLIFY_FRACTION * rho, 0.25 * near)
            polys = shapely.buffer(shapely.simplify(dilated, t), t + np.minimum(
                fraction * rho, 0.25 * near), quad_segs=1, join_style="mitre")
            if separated(polys, r0, rg):
                continue  # closed at this offset: no visibility graph for a NO_PATH
        else:
            polys = dilated
        sp = shortest_path(list(polys), r0, rg)
        if sp.reachable and len(sp.waypoints) >= 2:
            return _farthest_seen(seen, sp.waypoints)
    return None, None


def _farthest_seen(seen: np.ndarray, route: np.ndarray
                   ) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The farthest point of the polyline ``route`` (from r0 = ``route[0]``) that r0 sees, and
    the route from r0 on from the last vertex before the first hidden one (the corner r0 is
    rounding); (None, None) when r0 sees none of it."""
    r0 = route[0]
    for k in range(1, len(route)):
        if _visible(seen, r0, route[k]):
            continue
        lo, hi = 0.0, 1.0  # along route[k-1] -> route[k]; route[k-1] is visible (or r0)
        a, b = route[k - 1], route[k]
        for _ in range(WAYPOINT_BISECTIONS):
            mid = 0.5 * (lo + hi)
            if _visible(seen, r0, a + mid * (b - a)):
                lo = mid
            else:
                hi = mid
        best = a + lo * (b - a)
        if not np.any(best != r0):
            return None, None
        return np.asarray(best, dtype=float), np.vstack([r0, route[max(k - 1, 1):]])
    return None, None  # all of it seen: rg itself (the caller tested it first)

r"""The line-up rule: a car meets the gap the detour rule opened on the gap's axis.

The detour rule (:mod:`tunnelqp.world.detour`) lowers a car's clearance from Algorithm 1's
:math:`\rho_c` to :math:`\rho' < \rho_c` when a gap closed in :math:`\mathcal F^{\rho_c}` opens
in :math:`\mathcal F^{\rho'}` and the way through it is much shorter.  The star world's path
then runs to the wall beside the gap and along its face into the gap (the field slides along
an obstacle it meets), so the car arrives beside the gap heading along the wall, where the
way through it heads across: in a tunnel of :math:`e_{max} < \rho'` it cannot turn into it
and it alternated turn legs with MPC steps at the wall for good (``bicycle_slot_uturn`` with
the car floor :math:`\bar\rho/2`, docs/design/world.md §9).

The rule plans such a step to intermediate goals on the gap's axis.  With :math:`R` the
shortest route from :math:`r^0(\rho')` to :math:`r^g(\rho')` in :math:`\mathcal F^{\rho'}`
(:func:`tunnelqp.world.approach.route_polyline`), the *gap* is the first stretch of :math:`R`
(sampled every :data:`SAMPLE_STEP`) inside the :math:`\rho_c`-dilations of two obstacles
:math:`O_i, O_j` (there the two close the way at :math:`\rho_c`).  With :math:`n_i, n_j` the
nearest points of their :math:`\rho'`-dilations, the gap's centre is
:math:`c = (n_i + n_j)/2` and its axis :math:`a \perp n_j - n_i` (oriented along :math:`R`).
The car plans first to the *line-up point* :math:`w_{in} = c - d\,a` (the first of
:data:`LINE_UP` that is free and joined to :math:`r^0`, planned only while the car is at
least :math:`d +` :data:`REACH` before the gap along the axis), then to the *exit*
:math:`w_{out} = c + d'\,a` (:data:`EXIT`): from :math:`w_{in}` the gap lies straight ahead,
and the path from there runs through it instead of along the wall.  A point is passed when
:math:`r^0` came within :data:`REACH` of it or beyond the line through it across the axis
(the exit: :data:`THROUGH` beyond :math:`c`); a gap passed is not lined up for again (for
this goal), so the car does not switch back at the gap's mouth.

**The certificate is the detour rule's.**  :math:`\rho'` and its state are the detour rule's
(a clearance Algorithm 1 may return); :math:`w` is a point of :math:`\mathcal F^{\rho'}` (a
margin inside) joined to :math:`r^0(\rho')` in it (:func:`~tunnelqp.world.route.
separated_cached`, exact, tested again at every step it is used), so Algorithm 1 stops at
:math:`\rho'` for the pair :math:`(r^0, w)`, and the star world is built for
:math:`(\rho', r^0, w)` by the same code with the world's ``waypoint`` flag (the path ends
at :math:`w`, the robot does not), as the approach rule's (:mod:`tunnelqp.world.approach`):
only which admissible goal the step plans to changes.

**Cost.**  One route (a visibility graph, a few ms) per gap, before the detour rule's share
of the budget; else one cached connectivity test per step.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import shapely

from tunnelqp.clock import now as clock_now
from tunnelqp.world.approach import SAMPLE_STEP, route_polyline
from tunnelqp.world.route import ShrunkObstacles, separated_cached

__all__ = ["EXIT", "LINE_UP", "REACH", "RESEARCH", "THROUGH", "LineUp", "gaps_on_route",
           "plan_lineup"]

#: Distances [m] before the gap's centre tried for the line-up point, the first free one
#: taken: about 1.6 times the car's turning radius (0.73 m), so that a car arriving there
#: from the side has room to turn onto the axis.
LINE_UP = (1.2, 0.9, 0.6)
#: Distances [m] beyond the gap's centre tried for the exit point.
EXIT = (0.6, 0.4)
#: A point is passed when :math:`r^0` is within this distance [m] of it.
REACH = 0.35
#: A route that gave no line-up is searched again when :math:`r^0` moved this far [m].
RESEARCH = 0.9
#: The gap is passed when :math:`r^0` is this far [m] beyond its centre along the axis.
THROUGH = 0.35


@dataclass
class LineUp:
    """The rule's state carried between calls (:attr:`tunnelqp.world.cache.WorldCache.lineup`):
    the goal and detour clearance it is for, the points still to pass as ``(w, origin,
    offset, centre)`` (passed when :math:`r^0` is within :data:`REACH` of ``w`` or
    :math:`(r^0 - \\mathit{origin})\\cdot a \\ge \\mathit{offset}`; ``centre`` the gap's), the
    gap's axis, where the route was last searched (``at``), and the centres of the gaps
    passed.  ``points`` None: a route is to be searched."""

    goal: np.ndarray
    rho: float
    points: list | None = None
    axis: np.ndarray | None = None
    at: np.ndarray | None = None
    passed: list = field(default_factory=list)

    def advance(self, r0: np.ndarray) -> None:
        """Drop the points :math:`r^0` has passed; when the last goes, the gap is passed."""
        while self.points:
            w, origin, offset, centre = self.points[0]
            if (float(np.hypot(*(r0 - w))) >= REACH
                    and float(np.dot(r0 - origin, self.axis)) < offset):
                return
            self.points.pop(0)
            if not self.points:
                self.passed.append(centre)
                self.points = None


def gaps_on_route(route: np.ndarray, closed: np.ndarray, opened: np.ndarray,
                  passed: list) -> list[tuple[np.ndarray, np.ndarray]]:
    r"""The gaps ``route`` passes (module docstring) in its order: ``(c, a)``, centre and
    unit axis.  A gap is a pair of obstacles whose :math:`\rho_c`-dilations (``closed``)
    meet and whose :math:`\rho'`-dilations (``opened``, the same order) do not, the route
    crossing the shortest segment :math:`[n_i, n_j]` between the latter.  A gap within
    :data:`REACH` of a centre in ``passed`` or of the route's start is skipped, and so is one
    whose two :math:`\rho_c`-dilations both hold the start (the car is in that passage
    already: a slot it leaves)."""
    out: list[tuple[float, np.ndarray, np.ndarray]] = []
    if len(closed) < 2 or len(route) < 2:
        return []
    line = shapely.LineString(route)
    i, j = shapely.STRtree(closed).query(closed, predicate="intersects")
    start = shapely.Point(route[0])
    for a, b in zip(i.tolist(), j.tolist(), strict=True):
        if a >= b or (shapely.contains(closed[a], start) and shapely.contains(closed[b], start)):
            continue
        seg = shapely.shortest_line(opened[a], opened[b])
        if seg is None or seg.is_empty or not seg.intersects(line):
            continue
        ni, nj = np.asarray(seg.coords, dtype=float)
        width = float(np.hypot(*(nj - ni)))
        centre = 0.5 * (ni + nj)
        if width < 1e-6 or float(np.hypot(*(centre - route[0]))) < REACH or any(
                float(np.hypot(*(centre - c))) < REACH for c in passed):
            continue
        s = float(line.project(shapely.Point(centre)))
        ahead = np.asarray(line.interpolate(s + SAMPLE_STEP).coords[0]) - np.asarray(
            line.interpolate(max(s - SAMPLE_STEP, 0.0)).coords[0])
        axis = np.array([-(nj - ni)[1], (nj - ni)[0]]) / width
        out.append((s, centre, axis if float(np.dot(axis, ahead)) >= 0.0 else -axis))
    return [(c, a) for _, c, a in sorted(out, key=lambda g: g[0])]


def plan_lineup(cache, closed: tuple, state: tuple, goal: np.ndarray,
                keys_of: Callable[[float, np.ndarray | None], tuple], unions: dict,
                deadline: float, margin: float, kept: np.ndarray | None = None
                ) -> tuple | None:
    r"""The line-up rule in :func:`~tunnelqp.world.workspace.modify_workspace` after the
    detour rule: the state ``(rho, r0, dilated, w, projected, hulled)`` planning to the next
    point of the gap's line-up, or None (the detour rule's state stands).

    ``closed``: the state before the detour rule (:math:`\rho_c`); ``state``: the detour
    rule's (:math:`\rho'`); ``keys_of(rho, hulled)``: the dilation keys of a state;
    ``unions``: this call's connectivity data; the route is searched only before
    ``deadline`` and among the obstacles ``kept`` (a mask; None: all)."""
    rho, r0, dilated = state[0], state[1], state[2]
    st = cache.lineup
    if st is None or np.any(st.goal != goal):
        st = cache.lineup = LineUp(goal.copy(), rho)
    if rho >= closed[0] * (1.0 - 1e-12):
        st.points = None  # no gap opened: nothing to line up for
        return None
    if st.rho != rho:
        st.rho, st.points = rho, None
    if st.points:
        st.advance(r0)

    all_keys = keys_of(rho, state[5])  # the dilation keys of every obstacle at rho

    def joined(w: np.ndarray) -> bool:
        if len(dilated) and float(shapely.distance(dilated, shapely.Point(w)).min()) <= \
                0.5 * margin:
            return False
        return not separated_cached(dilated, r0, w, all_keys, cache.unions, unions)

    if st.points is not None and not st.points and float(np.hypot(*(r0 - st.at))) > RESEARCH:
        st.points = None  # nothing to line up for where the route was searched: again
    if st.points is None:
        if clock_now() > deadline:
            return None
        st.points, st.at = [], r0.copy()
        mask = slice(None) if kept is None else kept
        keys = all_keys if kept is None else tuple(
            k for k, s in zip(all_keys, kept.tolist(), strict=True) if s)
        seen = ShrunkObstacles(dilated[mask], rho, keys, offsets=cache.offsets)
        route = route_polyline(dilated[mask], r0, state[3], seen)
        cache.offsets = seen.offset_made
        gaps = [] if route is None else gaps_on_route(route, closed[2][mask], dilated[mask],
                                                      st.passed)
        for c, a in gaps[:1]:  # the next gap only: its line-up is planned from here
            before = float(np.dot(c - r0, a))
            points = [(w, w, 0.0, c) for d in LINE_UP if before >= d + REACH
                      and joined(w := c - d * a)][:1]
            exit_ = [(w, c, THROUGH, c) for d in EXIT if joined(w := c + d * a)][:1]
            if exit_:
                st.axis, st.points = a, points + exit_
    if not st.points:
        return None
    w = st.points[0][0]
    if not joined(w):  # cut off: searched again when the car has moved on
        st.points, st.at = [], r0.copy()
        return None
    return (rho, r0, dilated, np.asarray(w, dtype=float), state[4], state[5])

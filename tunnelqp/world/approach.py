r"""The approach rule: a clearance that is small only at the passage (issue 12).

Algorithm 1 lowers the clearance :math:`\rho` (:math:`\bar\rho\gamma^k`) until :math:`r^0`
and :math:`r^g` lie in one component of :math:`\mathcal F^\rho`.  One doorway narrower than
:math:`2\bar\rho` (after the robot-radius dilation) then makes :math:`\rho` small for the whole
way to it: in ``rooms`` a car drove through open rooms in a tunnel 1-3 cm wide
(:math:`e_{max} = \min(\rho - \varepsilon, f\rho)`), crept, stood to turn and timed out.

The rule plans such a step to an intermediate goal instead.  Let :math:`\rho_c < \rho_1` be
Algorithm 1's clearance and the first clearance of the ladder it tried (the one with a
nonempty :math:`\mathcal P^0` and no sliver at the robot), :math:`\rho_c <` :data:`DEPTH`
:math:`\rho_1` (else the rule does not apply), and :math:`R` the shortest route
from :math:`r^0(\rho_c)` to :math:`r^g(\rho_c)` in :math:`\mathcal F^{\rho_c}` (the detour
rule's coarse supersets, :func:`tunnelqp.world.detour.route_search`).  For a ladder value
:math:`\rho' \in (\rho_c, \rho_1]` that Algorithm 1 tried (its :math:`r^0(\rho')`, dilated
obstacles), the *approach goal* :math:`w(\rho')` is the farthest point of :math:`R` (sampled
every :data:`SAMPLE_STEP`) that lies in :math:`\mathcal F^{\rho'}` in the
component of :math:`r^0(\rho')`: where the route enters the passage that closes at
:math:`\rho'`.  The step uses the largest such :math:`\rho'` whose :math:`w` is at least
:math:`D` (``approach_reach``) from :math:`r^0(\rho')`, with :math:`r^g = w` (the world's
``waypoint`` flag: the path ends there, the robot does not); when none is, Algorithm 1's
clearance and goal.  So the clearance drops (in the ladder's steps) only within about
:math:`D` of the passage, and rises again beyond it.

**The certificate is Algorithm 1's.**  :math:`\rho'` is a clearance Algorithm 1 itself took
from :math:`\bar\rho` down (nonempty :math:`\mathcal P^0`, the sliver rule), :math:`w` is a
point of :math:`\mathcal F^{\rho'}` (a margin inside) joined to :math:`r^0(\rho')` in it
(:func:`~tunnelqp.world.route.separated_cached`, exact), i.e. Algorithm 1 stops at
:math:`\rho'` for the pair :math:`(r^0, w)`.  The star world is then built for
:math:`(\rho', r^0, w)` by the same code, so :math:`\mathcal F^\star \subset \mathcal
F^{\rho'}` and the tunnel lies in :math:`\mathcal F^{\rho'}`: only which admissible goal the
step plans to changes, never the no-collision argument.

**Hysteresis and cost.**  :math:`w(\rho')` is kept (:class:`Approach`, in
:attr:`tunnelqp.world.cache.WorldCache.approach`) while the goal and :math:`\rho_c` are the
same and it stays free and joined to :math:`r^0(\rho')` (one cached connectivity test per
step); the route is searched again (a visibility graph, a few ms) only when one of these
fails, and only before :data:`SHARE` of the budget.  An approach goal that :math:`r^0` came
within :math:`D` of is reached for good (for this goal): no approach goal within :math:`D` of
it is planned to again, so a car turning at the passage's mouth does not switch between the
two goals (measured: rooms/bicycle/600 alternated and timed out).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import shapely

from tunnelqp.clock import now as clock_now
from tunnelqp.world.detour import route_search
from tunnelqp.world.route import ShrunkObstacles, face_holes, separated_cached

__all__ = ["APPROACH_REACH", "DEPTH", "SAMPLE_STEP", "SHARE", "Approach",
           "approach_goal", "farthest_joined", "plan_approach", "route_polyline"]

#: Default :math:`D` [m]: an approach goal nearer than this to :math:`r^0` is not planned to
#: (the robot is at the passage: Algorithm 1's clearance and goal).
APPROACH_REACH = 1.0
#: The rule applies only when Algorithm 1's clearance :math:`\rho_c` is below ``DEPTH`` times
#: the first clearance it tried (two halvings or more): one halving leaves a tunnel of
#: :math:`0.45\bar\rho` (13.5 cm at :math:`\bar\rho` = 0.3), in which every robot drives,
#: and planning to the passage's mouth there cost more at each switch than it saved
#: (``rooms``, 150 frozen-clock episodes: the car 43 against 44 reached, the omnidirectional
#: robot 9 against 4 episodes slower; docs/design/liveness.md, mechanism 34).
DEPTH = 0.5
#: Route sampling step [m] of the search for :math:`w`.
SAMPLE_STEP = 0.05
#: The route is searched only before this share of the workspace budget.
SHARE = 0.25


@dataclass
class Approach:
    """The approach rule's state carried between calls: the goal it is for, the route
    clearance and route, per ladder level its approach goal, and the approach goals the
    robot came within :math:`D` of (``reached``: never planned to again for this goal, nor
    any point within :math:`D` of them)."""

    goal: np.ndarray
    rho_c: float
    route: np.ndarray | None = None
    goals: dict = field(default_factory=dict)
    reached: list = field(default_factory=list)

    def renewed(self, goal: np.ndarray, rho_c: float) -> Approach:
        """The state for ``goal`` and ``rho_c``: this one, a new route and goals for another
        route clearance (the reached points kept), a new one for another goal."""
        if np.any(self.goal != goal):
            return Approach(goal.copy(), rho_c)
        if self.rho_c != rho_c:
            return Approach(self.goal, rho_c, reached=self.reached)
        return self

    def was_reached(self, w: np.ndarray, reach: float) -> bool:
        return any(float(np.hypot(*(w - v))) < reach for v in self.reached)


def route_polyline(dilated: np.ndarray, r0: np.ndarray, rg: np.ndarray,
                   seen: ShrunkObstacles) -> np.ndarray | None:
    r"""The shortest route from ``r0`` to ``rg`` among the detour rule's coarse supersets of
    the :math:`\rho`-dilated obstacles ``dilated`` (``seen``'s supersets at offset 0; they
    contain ``dilated``, so the route lies in :math:`\mathcal F^\rho`), as a polyline; None
    when none exists."""
    sp = route_search(dilated, r0, rg, seen)
    if sp is None:
        return np.stack([r0, rg])  # the segment is free
    if not sp.reachable or len(sp.waypoints) < 2:
        return None
    return np.asarray(sp.waypoints, dtype=float)


def _samples(route: np.ndarray, step: float) -> np.ndarray:
    """Points along the polyline ``route`` at most ``step`` apart (its vertices included)."""
    out = [route[:1]]
    for a, b in itertools.pairwise(route):
        n = max(1, math.ceil(float(np.hypot(*(b - a))) / step))
        s = np.arange(1, n + 1)[:, None] / n
        out.append(a + s * (b - a))
    return np.vstack(out)


def farthest_joined(route: np.ndarray, dilated: np.ndarray, r0: np.ndarray, step: float,
                    margin: float) -> np.ndarray | None:
    r"""The farthest sample of ``route`` (every ``step``) that lies ``margin`` outside every
    polygon of ``dilated`` and in the face of ``r0`` of their union's complement (the same
    containment in every hole of the union, :func:`~tunnelqp.world.route.separated`); None
    when there is none beyond ``r0``."""
    pts = _samples(route, step)[1:]
    if len(pts) == 0:
        return None
    if len(dilated) == 0:
        return pts[-1]
    ok = np.ones(len(pts), dtype=bool)
    hit = shapely.STRtree(dilated).query(shapely.points(pts), predicate="dwithin",
                                         distance=margin)[0]
    ok[hit] = False
    if not ok.any():
        return None
    holes = face_holes(shapely.union_all(dilated))
    if len(holes):
        here = shapely.contains_xy(holes, float(r0[0]), float(r0[1]))
        cand = np.flatnonzero(ok)
        inside = shapely.contains_xy(holes[:, None], pts[cand, 0][None, :],
                                     pts[cand, 1][None, :])
        ok[cand] = np.all(inside == here[:, None], axis=0)
    idx = np.flatnonzero(ok)
    return pts[idx[-1]] if len(idx) else None


def approach_goal(state: Approach, ladder: list[tuple], reach: float,
                  route: Callable[[], np.ndarray | None],
                  joined: Callable[[tuple, np.ndarray], bool], step: float, margin: float,
                  kept: np.ndarray | None = None) -> tuple[tuple, np.ndarray] | None:
    r"""The approach rule (module docstring): the state of the largest ladder level and its
    approach goal :math:`w` with :math:`\lVert w - r^0\rVert \ge D` (``reach``) and not
    within :math:`D` of an approach goal reached before (``state.reached``, where such a
    :math:`w` is put), or None (Algorithm 1's).

    ``ladder``: the states ``(rho, r0, dilated, rg, projected, hulled)`` Algorithm 1 tried
    above :math:`\rho_c`, largest first.  ``route()``: the route at :math:`\rho_c`
    (:func:`route_polyline`; None when no time is left or none exists), asked for only when
    a level's kept goal no longer applies.  ``joined(level_state, w)``: whether ``w`` is
    free and joined to the level's :math:`r^0` among all obstacles (cached connectivity).
    ``step``: the sampling step; ``margin``: kept outside the obstacles; ``kept``: the
    obstacles :math:`w` is searched among (a mask, the unchanged ones; None: all): a passage
    closed only by moving obstacles (walkers) gives no :math:`w` joined among all of them."""
    for s in ladder:
        q, q0, qd = s[0], s[1], s[2]
        w = state.goals.get(q)
        if w is None or not joined(s, w):
            if state.route is None:
                state.route = route()
                if state.route is None:
                    return None
            w = farthest_joined(state.route, qd if kept is None else qd[kept], q0, step,
                                margin)
            if w is None or not joined(s, w):
                state.goals.pop(q, None)
                continue
            state.goals[q] = w
        if state.was_reached(w, reach):
            continue
        if float(np.hypot(*(w - q0))) < reach:
            state.reached.append(w)
            continue
        return s, w
    return None


def plan_approach(cache, ladder: list[tuple], current: tuple, goal: np.ndarray, reach: float,
                  keys_of: Callable[[float, np.ndarray | None], tuple], unions: dict,
                  deadline: float, margin: float, kept: np.ndarray | None = None
                  ) -> tuple | None:
    r"""The approach rule in :func:`~tunnelqp.world.workspace.modify_workspace`: the state
    ``(rho, r0, dilated, w, projected, hulled)`` of the level it takes, or None (Algorithm
    1's clearance and goal; ``cache.approach`` then keeps what it learnt).

    ``ladder``: the states Algorithm 1 tried, the first (largest) first; ``current``: the
    state it chose (:math:`\rho_c`); ``keys_of(rho, hulled)``: the dilation keys of a state;
    ``unions``: this call's connectivity data (``cache.unions`` the last call's); the route
    is searched only before ``deadline`` and among the obstacles ``kept`` (a mask, those
    unchanged since the last call; None: all)."""
    rho_c = current[0]
    levels = [s for s in ladder if s[0] > rho_c * (1.0 + 1e-12)]
    if not levels or rho_c >= DEPTH * ladder[0][0] * (1.0 - 1e-9):
        cache.approach = None
        return None
    state = cache.approach
    state = cache.approach = (Approach(goal.copy(), rho_c) if state is None
                              else state.renewed(goal, rho_c))

    def route() -> np.ndarray | None:
        if clock_now() > deadline:
            return None
        _, r0, dilated, rg, _, hulled = current
        keys = keys_of(rho_c, hulled)
        if kept is not None:
            dilated = dilated[kept]
            keys = tuple(k for k, s in zip(keys, kept.tolist(), strict=True) if s)
        seen = ShrunkObstacles(dilated, rho_c, keys, offsets=cache.offsets)
        out = route_polyline(dilated, r0, rg, seen)
        cache.offsets = seen.offset_made
        return out

    def joined(s: tuple, w: np.ndarray) -> bool:
        qd = s[2]
        if len(qd) and float(shapely.distance(qd, shapely.Point(w)).min()) <= 0.5 * margin:
            return False
        return not separated_cached(qd, s[1], w, keys_of(s[0], s[5]), cache.unions, unions)

    got = approach_goal(state, levels, reach, route, joined, SAMPLE_STEP, margin, kept)
    if got is None:
        return None
    s, w = got
    return (s[0], s[1], s[2], np.asarray(w, dtype=float), s[4], s[5])

r"""The detour rule: a smaller clearance when the way round at this one is much longer.

Algorithm 1 chooses the clearance :math:`\rho` from the situation at the robot only (a
nonempty initial reference set; our sliver and connectivity rules).  A gap of width :math:`w`
in a wall (after the robot-radius dilation) is closed in :math:`\mathcal F^\rho` when
:math:`w < 2\rho`: the two wall pieces' :math:`\rho`-dilations intersect, they form one
cluster, and every :math:`\mathcal F^\star\subset\mathcal F^\rho` goes round the whole wall,
however much shorter the way through the gap is at a smaller clearance.  The rule compares
route lengths: with :math:`L(\rho)` the length of the shortest path from :math:`r^0(\rho)` to
:math:`r^g(\rho)` in :math:`\mathcal F^\rho` (the visibility graph,
:func:`tunnelqp.geometry.visibility.shortest_path`) and :math:`\rho_\downarrow` the smallest
clearance of the ladder :math:`\bar\rho\gamma^k` the rule may choose
(:func:`floor_clearance`), the clearance is the largest
ladder value :math:`\rho' \le \rho` with

.. math:: L(\rho') \le \lambda\, L(\rho_\downarrow),

:math:`\lambda` = ``detour_ratio``.  Every ladder value is one Algorithm 1 may return (its
world is certified the same way: :math:`\mathcal F^\star \subset \mathcal F^{\rho'}`, the
initial reference set of :math:`\rho'` nonempty), so the no-collision argument is untouched;
only liveness and the path length change.

Cost and hysteresis.  A route length is a visibility graph (milliseconds), so the lengths are
a *survey* (:class:`DetourSurvey`) that is carried from call to call: a new survey starts when
the robot has moved :data:`STRIDE` :math:`\bar\rho` from where the last one started (or the
goal moved as much); each call computes route lengths only before :data:`SHARE` of its budget,
so one survey may take a few calls, and the decision of the last survey stays in force until
the new one is complete.  A clearance above the one in force must satisfy the stricter
:math:`L \le (1 + h(\lambda - 1))\,L(\rho_\downarrow)`, :math:`h` = :data:`HYSTERESIS`, so
that the clearance does not chatter where the two routes are about as long.

A route length cannot be interrupted, and the visibility graph's cost grows quickly with the
obstacles' vertices: in the families' scenes (at most ~1,470 vertices, ~730 after the
coarsening) one took at most 12 ms of CPU, among 50 and 100 random obstacles (3,500 and 7,600
vertices) 30-300 ms, which made steps of 190 ms.  A new survey runs only when
:func:`may_open`: at most :data:`MAX_VERTICES` vertices, and a passage that a smaller
clearance opens; otherwise it decides at once to keep Algorithm 1's clearance (the paper's).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely

from tunnelqp.clock import now as clock_now
from tunnelqp.errors import RobotInCollisionError
from tunnelqp.geometry.visibility import shortest_path
from tunnelqp.world.cache import WorldCache
from tunnelqp.world.route import ShrunkObstacles, end_distances

__all__ = [
    "CAR_FLOOR",
    "DETOUR_RATIO",
    "FLOOR",
    "HYSTERESIS",
    "MAX_VERTICES",
    "SHARE",
    "STRIDE",
    "DetourSurvey",
    "detour_state",
    "floor_clearance",
    "floor_fraction",
    "may_open",
    "route_length",
    "route_search",
]

#: Default :math:`\lambda` of :class:`~tunnelqp.params.ControllerParams` (``detour_ratio``);
#: :func:`~tunnelqp.world.modify_workspace` itself defaults to None (Algorithm 1's clearance).
DETOUR_RATIO = 1.2
#: A new survey starts when the robot (or the goal) has moved this many :math:`\bar\rho` from
#: where the last one started.
STRIDE = 3.0
#: Route lengths are computed only before this share of the workspace budget (from the call's
#: start): the rest is cluster-and-starify's and the fallback's.
SHARE = 0.25
#: Fraction of :math:`\lambda - 1` a clearance above the one in force may exceed the lowest
#: clearance's route length by.
HYSTERESIS = 0.5
#: The rule's smallest clearance :math:`\rho_\downarrow` is the smallest ladder value at least
#: ``FLOOR`` :math:`\bar\rho` (and :math:`\rho_{min}`) for a robot that turns in place: a gap
#: that opens only below it is left to the way round.  Smaller clearances cost more time than
#: the shorter way saves: at :math:`\bar\rho/32` (a gap barely wider than the robot) a clutter
#: episode stood for good on certificate fallbacks in a 6 mm tunnel, and at :math:`\bar\rho/8`
#: a unicycle stands to turn in place between moves of a few centimetres (narrow/unicycle/24
#: timed out, /1034 took 16 s longer); with :math:`\bar\rho/4` both reach sooner than without
#: the rule.
FLOOR = 0.25
#: ``FLOOR`` of a robot that cannot turn in place (a car): its turns need the wider tunnel.  At
#: :math:`\bar\rho/4` the car drove to gaps it could not enter aligned and stood at the wall
#: beside them (42 of 60 `narrow` cars reached against 56 without the rule); at
#: :math:`\bar\rho/2`, with the line-up rule (:mod:`tunnelqp.world.lineup`) that makes it meet
#: the gap on its axis, it takes the shorter ways (docs/design/world.md §9).
CAR_FLOOR = 0.5
#: Most vertices of the obstacles a survey runs among (:func:`may_open`); beyond, the survey
#: keeps Algorithm 1's clearance (the module docstring's cost)
MAX_VERTICES = 2000


def floor_fraction(turns_in_place: bool) -> float:
    """The default floor fraction of the rule for a robot: :data:`FLOOR` when it turns in
    place, :data:`CAR_FLOOR` when it cannot (the controller's ``detour_floor=None``)."""
    return FLOOR if turns_in_place else CAR_FLOOR


def floor_clearance(rho0: float, gamma: float, rho_min: float,
                    fraction: float = FLOOR) -> float:
    r""":math:`\rho_\downarrow`: the smallest ladder value :math:`\bar\rho\gamma^k` that is
    at least ``fraction`` :math:`\bar\rho` (default :data:`FLOOR`) and ``rho_min`` (the
    ladder's own floats, as Algorithm 1 forms them by repeated multiplication)."""
    low = max(fraction * rho0, rho_min)
    floor = rho0
    while floor * gamma >= low * (1.0 - 1e-12):
        floor *= gamma
    return floor


def route_length(dilated: np.ndarray, r0: np.ndarray, rg: np.ndarray, rho: float,
                 seen: ShrunkObstacles | None = None) -> float:
    r"""Length of the shortest path from ``r0`` to ``rg`` among the :math:`\rho`-dilated
    obstacles ``dilated`` (``inf`` when none exists), computed on the route search's coarse
    supersets at offset 0 (:meth:`~tunnelqp.world.route.ShrunkObstacles.supersets`: each
    obstacle simplified by :math:`t` and dilated by :math:`t` again, mitre joins, :math:`t =
    \min(` :data:`~tunnelqp.world.route.SIMPLIFY_FRACTION` :math:`\rho`, a quarter of its
    distance from ``r0`` and ``rg``)), so that the visibility graph has few vertices and
    neither point is covered.  A superset: the length is at least the exact one, at most
    that of a path kept :math:`2t` further away.  ``seen``: a
    :class:`~tunnelqp.world.route.ShrunkObstacles` of ``dilated`` whose offset memo (with
    keys) gives the supersets of unchanged obstacles without GEOS calls; default a fresh
    one."""
    sp = route_search(dilated, r0, rg, seen, rho)
    return float(np.hypot(*(rg - r0))) if sp is None else sp.length


def route_search(dilated: np.ndarray, r0: np.ndarray, rg: np.ndarray,
                 seen: ShrunkObstacles | None, rho: float = 0.0) -> Any:
    """The shortest path from ``r0`` to ``rg`` among ``seen``'s coarse supersets (offset 0)
    of the dilated obstacles ``dilated`` (a
    :func:`~tunnelqp.geometry.visibility.shortest_path` result with ``length``,
    ``reachable`` and ``waypoints``), or None when the segment
    ``[r0, rg]`` is free: the one route search of :func:`route_length` and
    :func:`tunnelqp.world.approach.route_polyline` (``seen`` None: a fresh one for ``rho``)."""
    if len(dilated) == 0 or not shapely.intersects(
            dilated, shapely.linestrings(np.stack([r0, rg]))).any():
        return None
    if seen is None:
        seen = ShrunkObstacles(dilated, rho)
    polys = seen.supersets(end_distances(dilated, r0, rg), 0.0)
    return shortest_path(list(polys), r0, rg)


def may_open(base: np.ndarray, rho: float, floor: float) -> bool:
    r"""Whether a survey among the polygons ``base`` (the obstacles) can lower ``rho`` at a
    bounded cost: they have at most :data:`MAX_VERTICES` vertices, and some two of them are
    more than :math:`2\rho_\downarrow` (``floor``) and at most :math:`2\rho` apart, i.e. a
    passage between them is closed in :math:`\mathcal F^\rho` and open in
    :math:`\mathcal F^{\rho_\downarrow}`.  Without such a pair no way opens between the two
    clearances (but for a pocket closed by three or more obstacles pairwise closer than
    :math:`2\rho_\downarrow`, or the mouth of one non-convex obstacle that closes at
    :math:`\rho`: not seen, the rule then keeps Algorithm 1's clearance), so the survey would
    keep :math:`\rho` after its visibility graphs (:meth:`DetourSurvey.decline` decides so
    at once)."""
    if len(base) < 2 or int(shapely.get_num_coordinates(base).sum()) > MAX_VERTICES:
        return False
    i, j = shapely.STRtree(base).query(base, predicate="dwithin", distance=2.0 * rho)
    pair = i < j
    return bool(pair.any() and np.any(
        shapely.distance(base[i[pair]], base[j[pair]]) > 2.0 * floor))


@dataclass(eq=False)
class DetourSurvey:
    r"""Route lengths by clearance from one position, and the decision they give.

    Attributes
    ----------
    at, goal : ndarray, shape (2,)
        Robot position and goal where the survey started.
    lengths : dict
        ``clearance -> route length`` (:func:`route_length` from that clearance's
        :math:`r^0` to its :math:`r^g`), by the clearance the route was measured at.
    levels : dict
        ``ladder clearance -> clearance``: the clearance of the world the rule gives for a
        ladder value it asked for (the workspace's step 1 from that value down: the sliver
        rule may pass it over for a smaller one), so that two ladder values with one world
        share one route length.
    cap : float or None
        The clearance in force: the ladder value the rule lowers a larger :math:`\rho` to
        (None: no lowering); until this survey is complete, the previous survey's.  A survey
        that finds the route at this call's clearance short enough keeps that clearance as
        the cap (a robot whose clearance Algorithm 1 lowered near a wall keeps the way it
        was led, rather than returning to a clearance at which the gap closes).
    done : bool
        Whether the survey has decided (``cap`` is then its own).
    base : float
        The clearance Algorithm 1 chose at the call that decided.
    """

    at: np.ndarray
    goal: np.ndarray
    lengths: dict = field(default_factory=dict)
    levels: dict = field(default_factory=dict)
    cap: float | None = None
    done: bool = False
    base: float = math.inf

    def stale(self, p: np.ndarray, goal: np.ndarray, rho0: float, rho: float) -> bool:
        """Whether the robot or the goal moved :data:`STRIDE` ``rho0`` since the start, or
        the clearance chosen at this call, ``rho``, exceeds the one the survey decided at
        (:attr:`base`: the route at a larger clearance was not surveyed)."""
        reach = STRIDE * rho0
        return (float(np.hypot(*(p - self.at))) > reach
                or float(np.hypot(*(goal - self.goal))) > reach
                or (self.done and rho > self.base * (1.0 + 1e-12)))

    def renewed(self, p: np.ndarray, goal: np.ndarray) -> DetourSurvey:
        """A new survey from ``p`` with this one's decision in force (none when this one
        never decided: a cap it inherited from an older survey, far behind, is dropped)."""
        return DetourSurvey(p.copy(), goal.copy(), cap=self.cap if self.done else None)

    def decline(self, rho: float) -> None:
        """Decide not to lower the clearance ``rho`` chosen at this call (no gap to open,
        :func:`may_open`), without a route length."""
        self._decide(None, rho)

    def measured(self, level: float, clearance: float) -> bool:
        """Record that the ladder value ``level`` gives the world at ``clearance``; whether
        the route length at that clearance is known (another ladder value gave it)."""
        self.levels[level] = clearance
        return clearance in self.lengths

    def length(self, level: float) -> float | None:
        """The route length of the world of the ladder value ``level``; None: not measured."""
        q = self.levels.get(level)
        return None if q is None else self.lengths.get(q)

    def next_level(self, rho: float, floor: float, gamma: float, ratio: float,
                   direct: float) -> float | None:
        r"""The ladder clearance whose route length is needed next, or None when the lengths
        so far decide; then :attr:`cap` and :attr:`done` are set (the module docstring's rule
        with its hysteresis).  ``rho`` is the clearance Algorithm 1 chose at this call,
        ``direct`` :math:`\lVert r^g - r^0\rVert` at it: a route at most :math:`\lambda`
        times as long (a lower bound of every route's length, up to the references' moves
        between clearances) decides without :math:`L(\rho_\downarrow)`.  Order: :math:`\rho`,
        :math:`\rho_\downarrow` = ``floor``, :math:`\gamma\rho`, ..."""
        if rho <= floor * (1.0 + 1e-12):
            return None  # nothing below this clearance to compare with: the cap stays
        top = self.length(rho)
        if top is None:
            return rho
        if top <= self._factor(rho, ratio) * direct:
            self._decide(rho, rho)
            return None
        lo = self.length(floor)
        if lo is None:
            return floor
        if not math.isfinite(lo):
            self._decide(None, rho)  # no route even at the smallest clearance: nothing to gain
            return None
        q = rho
        while q > floor * (1.0 + 1e-12):
            length = self.length(q)
            if length is None:
                return q
            if length <= self._factor(q, ratio) * lo:
                self._decide(q, rho)
                return None
            q *= gamma
        self._decide(floor, rho)
        return None

    def _factor(self, q: float, ratio: float) -> float:
        r""":math:`\lambda`, or the stricter :math:`1 + h(\lambda - 1)` above the clearance
        in force."""
        strict = self.cap is not None and q > self.cap * (1.0 + 1e-12)
        return 1.0 + (HYSTERESIS if strict else 1.0) * (ratio - 1.0)

    def _decide(self, cap: float | None, base: float) -> None:
        self.cap = cap
        self.base = base
        self.done = True


def detour_state(cache: WorldCache, current: tuple, at: Callable[[float], tuple],
                 p: np.ndarray, goal: np.ndarray, rho0: float, gamma: float, rho_min: float,
                 ratio: float, deadline: float, base: np.ndarray,
                 keys_of: Callable[[float, np.ndarray | None], tuple],
                 kept: np.ndarray | None = None, fraction: float = FLOOR) -> tuple:
    r"""The detour rule in :func:`~tunnelqp.world.workspace.modify_workspace`: the state
    ``(rho, r0, dilated, rg, projected, hulled)`` at the clearance in force, ``current`` (the
    clearance chosen so far) when it is not lower.  ``at(level)``: the state from a ladder
    clearance down (the workspace's clearance search and goal reference).  The survey in
    ``cache.detour`` is continued (or renewed when stale) while the clock is before
    ``deadline``; a new survey that cannot pay among the ``base`` polygons (the obstacles:
    too many vertices, or no pair that a clearance below ``rho`` separates,
    :func:`~tunnelqp.world.detour.may_open`) decides at once to keep it.  ``kept``: the
    obstacles the routes are among (a mask; None: all); ``keys_of(rho, hulled)``: the
    dilation keys of a state (their route supersets carried in ``cache.offsets``, as the
    route search's); ``fraction``: the floor fraction (:func:`floor_clearance`)."""
    rho = current[0]
    floor = floor_clearance(rho0, gamma, rho_min, fraction)
    survey = cache.detour
    if survey is None or survey.stale(p, goal, rho0, rho):
        survey = (DetourSurvey(p.copy(), goal.copy()) if survey is None
                  else survey.renewed(p, goal))
        if not may_open(base if kept is None else base[kept], rho, floor):
            survey.decline(rho)  # no passage opens below rho (or too many vertices)
    cache.detour = survey
    states = {rho: current}
    try:
        while not survey.done and clock_now() <= deadline:
            level = survey.next_level(rho, floor, gamma, ratio,
                                      float(np.hypot(*(current[3] - current[1]))))
            if level is None:
                break
            if level not in states:
                states[level] = at(level)
            q, q0, qd, qg, _, qh = states[level]
            if survey.measured(level, q):
                continue  # (the sliver rule gave a clearance already measured)
            keys = keys_of(q, qh)
            if kept is not None:
                qd, keys = qd[kept], tuple(k for k, s in zip(keys, kept.tolist(), strict=True)
                                           if s)
            # the coarse supersets of unchanged obstacles from the route search's memo
            seen = ShrunkObstacles(qd, q, keys, offsets=cache.offsets)
            survey.lengths[q] = route_length(qd, q0, qg, q, seen)
            cache.offsets = seen.offset_made
        cap = survey.cap
        if cap is None or cap >= rho * (1.0 - 1e-12):
            return current
        return states[cap] if cap in states else at(cap)
    except RobotInCollisionError:  # no initial reference at a smaller clearance: this
        survey.decline(rho)  # survey keeps rho (not renewed, and so retried, every call)
        return current

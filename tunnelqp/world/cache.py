r"""Cross-step state of the workspace modification, owned by the caller.

A controller calls :func:`tunnelqp.world.modify_workspace` once per step with obstacles that
mostly did not change.  Three things carry over from one step to the next:

* ``dilation``: ``(obstacle key, rho) -> rho-dilated polygon`` for the last step's inputs, so
  only obstacles whose geometry (or rho) changed are buffered again;
* ``cluster``: ``cluster key -> (star polygon, xr)`` for every cluster star obstacle of the
  last step (the key being the sorted keys of the member parts), so an unchanged cluster keeps
  its star obstacle when it is still valid (r0, rg outside, xr off the strip and on the side
  the side rule wants);
* ``pieces``: ``(obstacle key, rho) -> [(polygon, xr), ...]``, the fallback world's star
  pieces of each obstacle (:func:`tunnelqp.world.fallback_star_world`), so a step that falls
  back again only decomposes the obstacles that changed;
* ``index``: the prepared star polygons, their STRtree and reference points of the last world,
  used by the whole-world reuse test (rebuilt when the world's obstacles change);
* ``keys``: the last call's input geometries and their identity keys, so a step handed the
  very same (immutable) geometry objects, as static obstacles are, does not compute them again;
* ``unions``, ``covers``, ``route``, ``shrunk``, ``offsets``: the connectivity test's unions,
  the sliver rule's covers and the fallback world's route with its visibility polygons and
  its search's offset polygons.

The cache belongs to one sequence of calls (one robot): the caller creates it, passes it with
``previous=`` and resets it with :meth:`WorldCache.clear` (a call with ``previous=None``
clears it too, so a fresh start never sees stale entries).  The keys are exact identity keys of
the inputs, so an entry never stands for a different geometry.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["WorldCache"]


#: A route world back within this many seconds [s] of a star world that replaced it is a quick
#: return; ``ALTERNATIONS`` quick returns in a row mark the two worlds as alternating, and the
#: route is then kept over star worlds while it applies (a single return is a robot passing
#: the edge of a cluster: the star world is kept then, its way was not worse).
ALTERNATION_SECONDS = 1.0
ALTERNATIONS = 3


@dataclass(eq=False)
class WorldCache:
    """Mutable caches carried from one :func:`~tunnelqp.world.modify_workspace` call to the next.

    Attributes
    ----------
    dilation : dict
        ``(key, rho) -> rho-dilated polygon`` of the last call's inputs.
    cluster : dict
        ``cluster key -> (star polygon, xr)`` of the last call's clusters.
    pieces : dict
        ``(key, rho) -> [(polygon, xr), ...]``: fallback pieces of the last calls' inputs.
    index : dict
        Memo of :meth:`tunnelqp.world.StarWorld.polygon_index` for the last world.
    keys : tuple
        ``(geometries, keys)`` of the last call (empty before the first).
    unions : dict
        The last calls' connectivity data (:func:`tunnelqp.world.route.separated`), by the
        keys of the rho-dilated polygons: ``("enclosures", *keys)`` -> their
        :class:`~tunnelqp.world.route.Enclosures`, ``("members", *keys)`` -> the free faces of
        the union of those members, ``("union", *keys)`` -> the union of the members that
        were unchanged since the call before, ``("keys",)`` -> the set of the call's keys,
        ``("open", *keys)`` -> True (a small component's free rays decided once),
        ``("last", rho)`` -> ``(r0, rg, components)``: the last points found joined at that
        clearance and the large components (frozensets of their members' keys) that did
        not separate them (:func:`tunnelqp.world.route.separated_cached`).
    covers : dict
        The last call's covers of the sliver rule (:func:`tunnelqp.world.workspace.thin_at`):
        ``(kappa * rho, *keys) -> prepared union`` of the near rho-dilated obstacles (by
        their dilation keys, in order) each buffered by ``kappa * rho``.
    route : ndarray or None
        The last fallback world's route to its goal reference
        (:func:`tunnelqp.world.route.route_waypoint`), reused while valid.
    shrunk : dict
        ``key -> {(key, rho) -> shrunk polygon}``: the visibility polygons of the last fallback
        world's route (:class:`tunnelqp.world.route.ShrunkObstacles`), by obstacle, so a step
        that falls back again buffers only the obstacles that changed.
    offsets : dict
        ``key -> {((key, rho), slot) -> (t, grow, polygon)}``: the route search's and the
        detour survey's offset polygons of the current obstacles, by obstacle
        (:meth:`tunnelqp.world.route.ShrunkObstacles.offsets`).
    offset_unions : dict
        The last route search's connectivity data of those offset polygons (as ``unions``,
        by the offset polygons' keys).
    detour : DetourSurvey or None
        The detour rule's survey of route lengths by clearance
        (:class:`tunnelqp.world.detour.DetourSurvey`), continued or renewed at each call.
    approach : Approach or None
        The approach rule's route and approach goals (:class:`tunnelqp.world.approach.Approach`).
    lineup : LineUp or None
        The line-up rule's gap points (:class:`tunnelqp.world.lineup.LineUp`).
    route_dropped : float or None
        The time of the last call that dropped ``route`` for a star world.
    route_returns : int
        How many times in a row a route world came back within
        :data:`ALTERNATION_SECONDS` of ``route_dropped``; from
        :data:`ALTERNATIONS` on, the worlds alternate and ``route`` is
        kept over star worlds while it applies.
    """

    dilation: dict = field(default_factory=dict)
    cluster: dict = field(default_factory=dict)
    index: dict = field(default_factory=dict)
    pieces: dict = field(default_factory=dict)
    keys: tuple = ()
    unions: dict = field(default_factory=dict)
    covers: dict = field(default_factory=dict)
    route: Any = None
    shrunk: dict = field(default_factory=dict)
    offsets: dict = field(default_factory=dict)
    offset_unions: dict = field(default_factory=dict)
    detour: Any = None
    approach: Any = None
    lineup: Any = None
    route_dropped: float | None = None
    route_returns: int = 0

    def clear(self) -> None:
        """Forget everything (a new sequence of calls starts)."""
        self.dilation = {}
        self.cluster = {}
        self.index = {}
        self.pieces = {}
        self.keys = ()
        self.unions = {}
        self.covers = {}
        self.route = None
        self.shrunk = {}
        self.offsets = {}
        self.offset_unions = {}
        self.detour = None
        self.approach = None
        self.lineup = None
        self.route_dropped = None
        self.route_returns = 0

    def keeps_route(self, star: bool, t: float) -> bool:
        """Whether the call at time ``t``, which found a star world (``star``) or not, keeps
        ``route`` over it (docs/design/liveness.md, mechanism 30), and the bookkeeping of it:
        a star world that does not keep the route drops it (noting when); a world without a
        star world back within :data:`ALTERNATION_SECONDS` of that drop counts a quick
        return (a later one starts the count again)."""
        keep = star and self.route_returns >= ALTERNATIONS and self.route is not None
        if star and not keep:
            if self.route is not None:
                self.route_dropped = t
            self.route = None
        elif not star and self.route is None and self.route_dropped is not None:
            quick = t - self.route_dropped <= ALTERNATION_SECONDS
            self.route_returns = self.route_returns + 1 if quick else 0
        return keep

    def drop_route(self) -> None:
        """The kept route no longer applies: forget it and the count of returns."""
        self.route, self.route_returns = None, 0

    @classmethod
    def from_world(cls, world: Any) -> WorldCache:
        """The caches a :class:`~tunnelqp.world.StarWorld` carries (for callers that pass only
        ``previous=``); empty for ``None`` or a hand-built world."""
        if world is None:
            return cls()
        return cls(dict(getattr(world, "dilation_cache", {})),
                   dict(getattr(world, "cluster_cache", {})),
                   getattr(world, "index_cache", {}))

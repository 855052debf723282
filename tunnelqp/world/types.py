r"""Results of the workspace modification: :class:`StarObstacle` and :class:`StarWorld`.

Consumed by ``field``, ``path``, ``controller`` and ``plotting``; built by
:mod:`tunnelqp.world.cluster`, :mod:`tunnelqp.world.fallback` and
:mod:`tunnelqp.world.workspace`.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np
import shapely


class WorldStatus(enum.StrEnum):
    """How a :class:`StarWorld` was obtained (values are the historical strings, so
    ``world.status == "complete"`` still holds)."""

    #: A disjoint star world was built this step.
    COMPLETE = "complete"
    #: The previous step's star world is still valid and was kept (with the new r0, rg).
    REUSED = "reused"
    #: :math:`\mathcal F^\star = \mathcal F^\rho`: star pieces that may intersect (see
    #: ``reason``).
    FALLBACK = "fallback"


@dataclass(frozen=True, eq=False)
class StarObstacle:
    """One obstacle of a star world.

    Attributes
    ----------
    polygon : shapely.Polygon
        The obstacle region, strictly starshaped with respect to ``xr``.
    xr : ndarray, shape (2,)
        Reference point (kernel centre), in the interior of the polygon's kernel.
    members : tuple of int
        Indices of the input obstacles merged into this one.
    convexified : bool
        True when the polygon was replaced by its convex hull (Algorithm 1, lines 9-11).
    """

    polygon: shapely.Polygon
    xr: np.ndarray
    members: tuple[int, ...]
    convexified: bool = False


@dataclass(frozen=True, eq=False)
class StarWorld:
    """Output of the workspace modification (Algorithm 1 of the paper).

    Attributes
    ----------
    obstacles : tuple of StarObstacle
        The star obstacles O*; pairwise disjoint unless ``status == "fallback"``.
    rho : float
        Clearance rho actually used.
    r0, rg : ndarray, shape (2,)
        Initial and goal reference positions, both outside every star obstacle.
    status : WorldStatus
        ``"complete"`` (disjoint star world built), ``"reused"`` (previous one still valid) or
        ``"fallback"`` (F* = F^rho, star pieces that may intersect; see ``reason``).
    reason : str
        Human-readable explanation of the status ("" when complete).
    dilated : tuple of shapely.Polygon
        The rho-dilated input obstacles O^rho (for plotting and checks).
    timings : dict of str to float
        Wall time in seconds per phase.
    goal_projected : bool
        True when the goal lies in (or within the margin of) a rho-dilated obstacle, so that
        ``rg`` is its projection onto F^rho rather than the goal itself.
    waypoint : bool
        True when ``rg`` is not the goal reference but a waypoint on the shortest route to it
        in F^rho (a fallback world whose field could stall before the goal reference;
        :func:`tunnelqp.world.route.route_waypoint`): the path ends there, the robot does not.
    dilated_keys : tuple
        One hashable key per entry of ``dilated`` identifying the input obstacle and rho it was
        built from (exact identity key of the input polygon: its coordinate bytes, or its WKB
        for polygons with holes and multipolygons; rho); empty for hand-built worlds.  Reuse tests
        compare keys instead of geometries.
    dilation_cache : dict
        ``key -> rho-dilated polygon`` for this step's inputs: the next step buffers only the
        obstacles whose geometry (or rho) changed.  This and ``cluster_cache`` are a copy of
        what a :class:`~tunnelqp.world.WorldCache` holds, for callers that pass only
        ``previous=``; a caller owning a cache passes ``cache=`` instead.
    cluster_cache : dict
        ``cluster key -> (star polygon, xr)`` for every cluster star obstacle computed (or
        reused) in this step, the key being the sorted keys of the member parts.  The next step
        reuses an unchanged cluster's star obstacle when r0 and rg are still outside it, its
        reference point is off the strip around l(r0, rg) and on the side the side rule wants.
    over_budget : bool
        True when the workspace stage ran over its budget: the star world was cut short (a
        fallback, or a complete world without the optional convexification; ``reason`` says
        which), or the whole call took longer than the budget.
    index_cache : dict
        Filled by :meth:`polygon_index` (prepared polygons, their STRtree, the reference points
        as shapely points), so that a world tested for reuse step after step builds them once.
    """

    obstacles: tuple[StarObstacle, ...]
    rho: float
    r0: np.ndarray
    rg: np.ndarray
    status: WorldStatus = WorldStatus.COMPLETE
    reason: str = ""
    dilated: tuple[shapely.Polygon, ...] = ()
    timings: dict[str, float] = field(default_factory=dict)
    goal_projected: bool = False
    waypoint: bool = False
    dilated_keys: tuple = ()
    over_budget: bool = False
    dilation_cache: dict = field(default_factory=dict, repr=False)
    cluster_cache: dict = field(default_factory=dict, repr=False)
    index_cache: dict = field(default_factory=dict, repr=False)

    def __repr__(self) -> str:
        ms = {k: round(1e3 * v, 3) for k, v in self.timings.items()}
        reason = f", reason={self.reason!r}" if self.reason else ""
        return (f"StarWorld(status={str(self.status)!r}{reason}, rho={self.rho:.4g}, "
                f"obstacles={len(self.obstacles)}, dilated={len(self.dilated)}, "
                f"r0={np.round(self.r0, 4).tolist()}, rg={np.round(self.rg, 4).tolist()}, "
                f"goal_projected={self.goal_projected}, timings_ms={ms})")

    def polygon_index(self, memo: dict | None = None
                      ) -> tuple[np.ndarray, shapely.STRtree, np.ndarray]:
        """The star obstacles' polygons (prepared), an STRtree over them and the reference
        points as shapely points; built on first use and kept in ``memo`` (default
        ``index_cache``; :attr:`tunnelqp.world.WorldCache.index` when the caller owns a cache).

        ``dataclasses.replace`` carries ``index_cache`` over; the memo is rebuilt when the
        obstacles tuple is not the one it was built for."""
        c = self.index_cache if memo is None else memo
        if c.get("obstacles") is not self.obstacles:
            polys = self.polygons
            shapely.prepare(polys)
            c.clear()
            c.update(obstacles=self.obstacles, polys=polys, tree=shapely.STRtree(polys),
                     xr=shapely.points(self.reference_points))
        return c["polys"], c["tree"], c["xr"]

    @property
    def disjoint(self) -> bool:
        """True when the obstacles form a *disjoint* star world (convergence guarantee)."""
        return self.status in (WorldStatus.COMPLETE, WorldStatus.REUSED)

    @property
    def polygons(self) -> np.ndarray:
        """The star obstacles' polygons as a shapely geometry array."""
        return np.array([o.polygon for o in self.obstacles], dtype=object)

    @property
    def reference_points(self) -> np.ndarray:
        """Reference points as an (n, 2) array."""
        if not self.obstacles:
            return np.zeros((0, 2))
        return np.array([o.xr for o in self.obstacles], dtype=float)

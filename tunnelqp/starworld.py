"""Star worlds: star hulls, admissible kernels, kernel points, cluster-and-starify.

Result types :class:`StarObstacle` and :class:`StarWorld` are defined here and consumed by
``field``, ``path``, ``controller`` and ``plotting``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely

__all__ = ["StarObstacle", "StarWorld"]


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
    status : str
        ``"complete"`` (disjoint star world built), ``"reused"`` (previous one still valid) or
        ``"fallback"`` (F* = F^rho, star pieces that may intersect; see ``reason``).
    reason : str
        Human-readable explanation of the status ("" when complete).
    dilated : tuple of shapely.Polygon
        The rho-dilated input obstacles O^rho (for plotting and checks).
    timings : dict of str to float
        Wall time in seconds per phase.
    """

    obstacles: tuple[StarObstacle, ...]
    rho: float
    r0: np.ndarray
    rg: np.ndarray
    status: str = "complete"
    reason: str = ""
    dilated: tuple[shapely.Polygon, ...] = ()
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def disjoint(self) -> bool:
        """True when the obstacles form a *disjoint* star world (convergence guarantee)."""
        return self.status in ("complete", "reused")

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

"""Public testing helpers: seeded random worlds for tests, benchmarks and notebooks."""

from __future__ import annotations

import math

import numpy as np
import shapely

from tunnelqp.geometry.predicates import TWO_PI
from tunnelqp.world.types import StarObstacle, StarWorld

__all__ = ["random_star_world"]



def random_star_world(
    rng: np.random.Generator,
    n_obstacles: int,
    *,
    size: float = 10.0,
    rmin: float = 0.3,
    rmax: float = 1.2,
    gap: float = 0.1,
    rho: float = 0.3,
    max_vertices: int = 24,
):
    r"""A random *disjoint* star world in ``[0, size]^2`` (tests and benchmarks).

    Each obstacle is, at random, a convex polygon (hull of points on a circle), a star polygon
    (radius :math:`r(\theta) \in [0.35 R, R]` at sorted random angles about its centre) or a
    circle (regular polygon).  Bounding circles are disjoint by at least ``gap``; ``r0`` and
    ``rg`` are random points at least ``gap`` outside every bounding circle.  All randomness
    comes from ``rng``.  Fewer obstacles than asked are returned when the box is full.
    """
    centres: list[np.ndarray] = []
    radii: list[float] = []
    obstacles = []
    tries = 0
    while len(obstacles) < n_obstacles and tries < 200 * max(n_obstacles, 1):
        tries += 1
        R = float(rng.uniform(rmin, rmax))
        c = rng.uniform(R, size - R, 2)
        if any(np.hypot(*(c - c2)) < R + R2 + gap for c2, R2 in zip(centres, radii, strict=True)):
            continue
        kind = int(rng.integers(3))
        nv = int(rng.integers(5, max_vertices + 1))
        if kind == 0:  # convex polygon, reference point anywhere well inside
            th = np.sort(rng.uniform(0.0, TWO_PI, nv))
            poly = shapely.convex_hull(shapely.multipoints(c + R * np.c_[np.cos(th), np.sin(th)]))
            if not isinstance(poly, shapely.Polygon) or poly.area < 0.2 * R * R:
                continue
            cen = np.array(poly.centroid.coords[0])
            v = shapely.get_coordinates(poly.exterior)[:-1]
            xr = cen + 0.5 * rng.uniform() * (v[rng.integers(len(v))] - cen)
        elif kind == 1:  # star polygon about its centre
            th = np.sort(rng.uniform(0.0, TWO_PI, nv))
            if np.max(np.diff(np.r_[th, th[0] + TWO_PI])) >= 0.9 * math.pi:
                continue
            r = R * rng.uniform(0.35, 1.0, nv)
            poly = shapely.Polygon(c + r[:, None] * np.c_[np.cos(th), np.sin(th)])
            if not poly.is_valid:
                continue
            xr = c.copy()
        else:  # circle
            th = np.linspace(0.0, TWO_PI, 33)[:-1]
            poly = shapely.Polygon(c + R * np.c_[np.cos(th), np.sin(th)])
            xr = c + 0.3 * R * rng.uniform(-1, 1, 2)
        centres.append(c)
        radii.append(R)
        obstacles.append(StarObstacle(poly, xr, members=(len(obstacles),)))

    def free_point() -> np.ndarray:
        for _ in range(10000):
            q = rng.uniform(0.0, size, 2)
            if all(np.hypot(*(q - c2)) > R2 + gap for c2, R2 in zip(centres, radii, strict=True)):
                return q
        raise RuntimeError("random_star_world: no free point found")

    r0 = free_point()
    rg = free_point()
    return StarWorld(obstacles=tuple(obstacles), rho=rho, r0=r0, rg=rg)

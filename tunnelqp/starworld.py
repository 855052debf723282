"""Backward-compatible home of the star-world names (moved to :mod:`tunnelqp.world`).

Every public name this module had is re-exported from where it now lives.
"""

from __future__ import annotations

from tunnelqp.world.cluster import EXCLUSION_MARGIN, cluster_and_starify
from tunnelqp.world.fallback import convex_decomposition, fallback_star_world
from tunnelqp.world.oracle import admissible_kernel
from tunnelqp.world.side import SIDE_HYSTERESIS
from tunnelqp.world.starhull import (
    is_strictly_starshaped,
    kernel_triangle,
    polygon_kernel,
    star_hull,
)
from tunnelqp.world.types import StarObstacle, StarWorld, WorldStatus

__all__ = [
    "EXCLUSION_MARGIN",
    "SIDE_HYSTERESIS",
    "StarObstacle",
    "StarWorld",
    "WorldStatus",
    "admissible_kernel",
    "cluster_and_starify",
    "convex_decomposition",
    "fallback_star_world",
    "is_strictly_starshaped",
    "kernel_triangle",
    "polygon_kernel",
    "star_hull",
]

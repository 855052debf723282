"""The star world: workspace modification into a disjoint star world (Algorithm 1).

Submodules: :mod:`~tunnelqp.world.types` (results), :mod:`~.starhull` (star hulls, kernels,
starshapedness), :mod:`~.envelope` (radial envelope / star union), :mod:`~.side` (the side
rule's detour estimate), :mod:`~.centre` (kernel-centre selection), :mod:`~.cluster`
(cluster-and-starify), :mod:`~.fallback` (convex decomposition, fallback world),
:mod:`~.oracle` (the fan-polygon admissible kernel), :mod:`~.route` (connectivity, routes),
:mod:`~.detour` (the detour rule's clearance choice), :mod:`~.workspace` (Algorithm 1).

:func:`warm_up` loads (or compiles once) every numba kernel of the pipeline;
:func:`modify_workspace` calls it once per process before its first budgeted step.
"""

from __future__ import annotations

from tunnelqp.world.cache import WorldCache
from tunnelqp.world.cluster import cluster_and_starify
from tunnelqp.world.fallback import convex_decomposition, fallback_star_world
from tunnelqp.world.oracle import admissible_kernel
from tunnelqp.world.starhull import (
    is_strictly_starshaped,
    kernel_triangle,
    polygon_kernel,
    star_hull,
)
from tunnelqp.world.types import StarObstacle, StarWorld, WorldStatus
from tunnelqp.world.warmup import warm_up
from tunnelqp.world.workspace import initial_reference, modify_workspace, obstacle_polygons

__all__ = [
    "StarObstacle",
    "StarWorld",
    "WorldCache",
    "WorldStatus",
    "admissible_kernel",
    "cluster_and_starify",
    "convex_decomposition",
    "fallback_star_world",
    "initial_reference",
    "is_strictly_starshaped",
    "kernel_triangle",
    "modify_workspace",
    "obstacle_polygons",
    "polygon_kernel",
    "star_hull",
    "warm_up",
]

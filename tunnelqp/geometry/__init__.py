"""Generic ring geometry over flat arrays (numba) and shapely 2.

Submodules: :mod:`~tunnelqp.geometry.rings` (the flat ring layout), :mod:`~.predicates`
(pseudo-angle, robust turn sign, point-in-ring, segment tests, distances, the radial-graph
predicate), :mod:`~.ringops` (per-ring scans: angular extents, convexity, proximity and
intersection tests), :mod:`~.hull` (monotone chains), :mod:`~.clip` (half-plane clipping,
polygon kernels), :mod:`~.buffer` (the conservative dilation), :mod:`~.points` (point
validation).
"""

from __future__ import annotations

from tunnelqp.geometry.buffer import DEFAULT_QUAD_SEGS, conservative_buffer, outer_radius_factor
from tunnelqp.geometry.clip import clip_halfplane
from tunnelqp.geometry.points import as_point
from tunnelqp.geometry.predicates import point_segment_d2
from tunnelqp.geometry.warmup import warm_up

__all__ = ["DEFAULT_QUAD_SEGS", "as_point", "clip_halfplane", "conservative_buffer",
           "outer_radius_factor", "point_segment_d2", "warm_up"]

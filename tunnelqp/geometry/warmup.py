"""Load (or compile once, then cache on disk) the geometry package's numba kernels.

numba compiles a kernel at its first call; a first call inside a time budget would spend the
budget on compilation.  :func:`warm_up` calls every kernel once on a unit square, so that a
caller can pay that cost before any budgeted work (:func:`tunnelqp.world.modify_workspace`
does, once per process).  A kernel that steps call only from other kernels
(:func:`~tunnelqp.geometry.predicates.point_segment_d2`,
:func:`~tunnelqp.geometry.certain.polyline_verdict`) is not called here: it is linked into
its callers and warm with them (see :mod:`tunnelqp.world.warmup`).
"""

from __future__ import annotations

import numpy as np

from tunnelqp.geometry.buffer import convex_minkowski_rings, max_convex_turns
from tunnelqp.geometry.certain import (
    certainly_simple,
    loop_boxes,
    polyline_misses,
    polyline_misses_loops,
    rings_meet,
)
from tunnelqp.geometry.clip import clip_halfplane
from tunnelqp.geometry.rings import gather_rings
from tunnelqp.geometry.visibility import warm_up as _visibility_warm_up

__all__ = ["warm_up"]


def warm_up() -> None:
    """Call every kernel of :mod:`tunnelqp.geometry.buffer` and
    :mod:`tunnelqp.geometry.certain` that Python code calls, and the shared clip and ring
    kernels, once (each signature the package uses)."""
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]])
    off = np.array([0, 5], dtype=np.int64)
    convex_minkowski_rings(sq, off, 0.1, 32, 0.1, 0.3)
    max_convex_turns(sq, off)
    clip_halfplane(sq[:4], 4, np.empty((8, 2)), 0.5, 0.5, 1.0, 0.0)
    certainly_simple(sq, np.zeros(5, dtype=np.int64), 1)
    gather_rings(sq, off, np.zeros(2, dtype=np.int64))
    line = np.array([[2.0, 2.0], [3.0, 2.0]])
    polyline_misses(sq, line)
    polyline_misses_loops(sq, *loop_boxes(sq), line)
    pair = np.zeros(1, dtype=np.int64)
    rings_meet(sq, off, sq, off, pair, pair)
    _visibility_warm_up()

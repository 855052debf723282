"""Load (or compile once, then cache on disk) every numba kernel the star-world pipeline uses.

numba compiles a kernel at its first call; a first call inside the workspace budget would
spend the budget on compilation and turn the step into a fallback.  :func:`warm_up` calls
each kernel once with every signature the pipeline uses (a unit square seen from two points);
:func:`tunnelqp.world.modify_workspace` calls it once per process before its first budgeted
step.  Kernels outside the budgeted pipeline are not warmed: the fan-polygon admissible
kernel of :mod:`tunnelqp.world.oracle` (a reference for tests and plots) compiles at its
first call.  Nor is a kernel that a step calls only from other kernels (such as
:func:`~tunnelqp.world.envelope.radial_envelope`): a caller's compiled code contains its
callees' (numba links them in), so the caller's warm-up compiles or loads them, and a call
from Python would only load a second copy with a Python entry point (1-4 ms each of a warm
first use, docs/design/contract.md).
"""

from __future__ import annotations

import numpy as np

from tunnelqp.geometry.clip import ring_kernel
from tunnelqp.geometry.hull import ahead_hulls, hull_rings
from tunnelqp.geometry.nearest import ring_centroids, ring_nearest
from tunnelqp.geometry.predicates import segment_distances
from tunnelqp.geometry.ringops import (
    angle_extents,
    certainly_convex,
    component_labels,
    component_summary,
    convex_flags,
    ring_box_pairs,
    rings_intersect,
    rings_near_segment,
    scene_kernels,
)
from tunnelqp.geometry.warmup import warm_up as geometry_warm_up
from tunnelqp.world.centre import (
    HALF_PLANE,
    KERNEL,
    MEMBERS,
    STRIP,
    ClearanceData,
    kernel_centre,
    select_centre,
)
from tunnelqp.world.envelope import parts_star_union, star_union_ring
from tunnelqp.world.fallback import hertel_mehlhorn
from tunnelqp.world.route import bisect_seen
from tunnelqp.world.shortcut import lone_convex_stars
from tunnelqp.world.side import side_detours
from tunnelqp.world.starhull import star_flags, star_hull_rings

__all__ = ["warm_up"]

_WARM = False


def _centre_warm_up() -> None:
    """Load (or compile once, then cache) every kernel signature at import, not inside a
    budget: a unit square seen from two points, every selection set, with and without a
    previous centre and the exclusion margin."""
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]])
    X = np.array([[3.0, 0.5], [-2.0, 0.5]])
    ext = np.empty((2, 1, 2))
    for j in range(2):
        t = np.unwrap(np.arctan2(sq[:, 1] - X[j, 1], sq[:, 0] - X[j, 0]))
        ext[j, 0] = t.min(), t.max()
    seg = np.array([3.0, 0.5, -2.0, 0.5, 0.03])
    box = np.array([-10.0, -10.0, 10.0, 10.0])
    for margin in (0.1, 0.0):
        for hp, side in ((None, 0), (np.array([0.0, 0.6, 0.0, 1.0]), 1)):
            for kv in (None, sq[:4].copy()):
                data = ClearanceData.build(ext, X, box, hp, seg, kv, sq,
                                           np.array([0, 5], dtype=np.int64), margin)
                if data is None:
                    continue
                for prev in (None, (0.5, 0.2)):
                    select_centre(data, side=side, has_kernel=kv is not None, prev_xr=prev,
                                  epsilon=0.3, member_shortcut=prev is None,
                                  on_segment=lambda c, d: False, jitter=lambda: 0.0)
                data.max_clearance(MEMBERS | STRIP | KERNEL | HALF_PLANE, 0.1)
                data.max_clearance(0, 0.1)
                data.nearest_with_room((0.5, 0.5), MEMBERS, 0.1, 0.01)
                data.best_centroid(MEMBERS)


def warm_up() -> None:
    """Call every kernel of :mod:`tunnelqp.geometry` and :mod:`tunnelqp.world` once (every
    signature the pipeline uses), so that no budgeted step pays for compilation."""
    global _WARM
    geometry_warm_up()
    _centre_warm_up()
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]])
    off = np.array([0, 5], dtype=np.int64)
    angle_extents(sq, off, 2.0, 2.0)
    convex_flags(sq, off, 1e-12)
    certainly_convex(sq, off)
    scene_kernels(sq, off, 2.0, 2.0, 3.0, 3.0)
    ring_kernel(sq)
    star_flags(sq, off, np.array([[0.5, 0.5]]), 0.0)
    star_hull_rings(sq, off, np.array([True]), sq[:3] * 0.1 + 0.4, False)
    star_hull_rings(sq, off, np.array([False]), sq[:3] * 0.1 + 0.4, False)
    star_hull_rings(sq, off, np.array([False]), sq[:3] * 0.1 + 0.4, True)
    star_union_ring(sq, off, np.array([False]), sq[:3] * 0.1 + 0.4, 0.45, 0.45)
    kernel_centre(np.concatenate([sq, sq + 0.5]), np.array([0, 5, 10], dtype=np.int64),
                   0.7, 0.7, True, 0.01)
    parts_star_union(np.concatenate([sq, sq + 0.5]), np.array([0, 5, 10], dtype=np.int64),
                      np.array([0, 1], dtype=np.int64), 0.75, 0.75, np.array([[3.0, 3.0]]))
    side_detours(sq, np.array([-1.0, 0.5]), np.array([2.0, 0.5]))
    X2 = np.array([[-1.0, 0.5], [2.0, 0.5]])
    lone_convex_stars(sq, off, np.array([0], dtype=np.int64), X2[0], X2[1], True,
                      np.zeros(1, dtype=np.bool_), np.zeros((1, 2)), np.zeros(1, dtype=np.bool_),
                      0.01, X2)
    component_labels(3, np.array([0, 1], dtype=np.int64), np.array([1, 2], dtype=np.int64))
    component_summary(3, np.array([0], dtype=np.int64), np.array([1], dtype=np.int64),
                      np.zeros((3, 4)), np.zeros(3, dtype=np.bool_))
    hull_rings(sq, off)
    ahead_hulls(sq, off, np.ones(1), np.full((1, 2), 0.5), np.ones(1, dtype=np.bool_), 1e-6)
    ring_centroids(sq, off)
    ring_nearest(sq, off, 2.0, 0.5)
    segment_distances(sq, 0.0, 0.0, 1.0, 1.0)
    rings_near_segment(sq, off, -1.0, 0.5, 2.0, 0.5, 0.03)
    two = np.array([0, 5, 10], dtype=np.int64)
    rings_intersect(np.concatenate([sq, sq + 0.5]), two, np.array([0], dtype=np.int64),
                     np.array([1], dtype=np.int64))
    ring_box_pairs(np.concatenate([sq, sq + 0.5]), two)
    hertel_mehlhorn(sq[:4], np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int64),
                     np.array([-1, -1, 3, 2, -1, -1], dtype=np.int64), 1e-12)
    bisect_seen(sq, np.array([5], dtype=np.int64), np.array([[0.0, 1.0, 0.0, 1.0]]), 2.0, 2.0,
                -1.0, 0.5, 3.0, 0.5, 0.0, 1.0, 12)
    _WARM = True


def ensure_warm() -> None:
    """:func:`warm_up` once per process (cheap after the first call)."""
    if not _WARM:
        warm_up()

r"""The disjoint-convex shortcut: every lone convex part off the way in one kernel call.

A cluster that is one convex part :math:`O` which does not meet the segment
:math:`[r^0, r^g]` (the side rule does not apply) nor the strip around :math:`l(r^0, r^g)` is
its own star obstacle: :math:`SH_K(O) = O` for every kernel triangle :math:`K \subset O`, and
:math:`O` contains neither :math:`r^0` nor :math:`r^g`.  Its reference point is the previous
one when it still has room for the full triangle, else the area centroid when that has room
for a quarter of it (:func:`tunnelqp.world.centre.kernel_centre`), provided :math:`O` is
strictly starshaped with respect to it in the field's radial sense
(:func:`tunnelqp.world.envelope.parts_star_union`).  These are exactly the tests of the
per-cluster path in :mod:`tunnelqp.world.cluster` (the side rule's
:func:`~tunnelqp.world.side.side_detours`, then ``_common_kernel_star``), run over all such
parts in one loop instead of a dozen Python-level calls per part: in scenes of disjoint
convex obstacles (walls, discs, boxes) most clusters are of this kind.  A part for which a
test fails gets code 0 and goes through the per-cluster path as before, so the star world is
the same either way.
"""

from __future__ import annotations

import numpy as np

from tunnelqp.compilecache import kernel
from tunnelqp.world.centre import kernel_centre
from tunnelqp.world.envelope import parts_star_union
from tunnelqp.world.side import side_detours

__all__ = ["lone_convex_stars"]


@kernel
def lone_convex_stars(xy, offsets, parts, r0, rg, distinct, in_strip, prev, has_prev, d_full,
                      pts):
    """Reference points of lone convex parts that are their own star obstacles.

    Parameters
    ----------
    xy, offsets : flat closed CCW rings of the scene's parts
    parts : int64 array (m,)
        Candidate parts (each a cluster of its own, convex).
    r0, rg : float arrays (2,)
    distinct : bool
        ``r0 != rg`` (else the side rule never applies).
    in_strip : bool array (n_parts,)
        Parts meeting the strip around l(r0, rg).
    prev, has_prev : float array (m, 2), bool array (m,)
        The previous step's reference point of the same cluster, if any.
    d_full : float
        Clearance for the full kernel triangle.
    pts : float array (k, 2)
        The exclusion points (r0, rg).

    Returns
    -------
    code : int64 array (m,)
        1: the previous reference point is kept; 2: the centroid; 0: not this shortcut.
    xr : float array (m, 2)
        The reference point (where code > 0).
    """
    m = parts.shape[0]
    code = np.zeros(m, dtype=np.int64)
    xr = np.zeros((m, 2))
    koff = np.zeros(2, dtype=np.int64)
    for q in range(m):
        i = parts[q]
        if in_strip[i]:
            continue
        s = offsets[i]
        e = offsets[i + 1]
        ring = xy[s:e]
        if distinct:
            meets, _dl, _dr = side_detours(ring, r0, rg)
            if meets:
                continue
        koff[1] = e - s
        c, cx, cy = kernel_centre(ring, koff, prev[q, 0], prev[q, 1], has_prev[q], d_full)
        if c == 0:
            continue
        sc, _ring = parts_star_union(xy, offsets, parts[q:q + 1], cx, cy, pts)
        if sc != 1:
            continue
        code[q] = c
        xr[q, 0] = cx
        xr[q, 1] = cy
    return code, xr

r"""The side rule: on which side of :math:`l(r^0, r^g)` a cluster's reference point goes.

The guiding field leads a path around a star obstacle on the side of :math:`l(r^0, r^g)`
opposite to :math:`x_r`.  For a cluster with convex hull :math:`H` meeting the segment, the
detour on side :math:`s` is estimated as
:math:`\mathrm{per}(\mathrm{conv}(\{r^0, r^g\}\cup(H\cap\Pi_s))) - \lVert r^g - r^0\rVert`
(:func:`side_detours`); :data:`SIDE_HYSTERESIS` keeps the previous side unless the other
detour is shorter by more than that fraction.
"""

from __future__ import annotations

import math

import numpy as np

from tunnelqp.compilecache import kernel
from tunnelqp.geometry.hull import hull_into, hull_perimeter


@kernel
def side_detours(xy, r0, rg):
    r"""Detour lengths around the convex hull :math:`H` of the points ``xy`` on each side of the
    directed line :math:`l(r^0, r^g)`.

    Returns ``(meets, d_left, d_right)``: ``meets`` is True when :math:`H` meets the segment
    :math:`[r^0, r^g]` (in particular when it contains :math:`r^0`); the detour on side
    :math:`s` is :math:`\mathrm{per}(\mathrm{conv}(\{r^0, r^g\}\cup(H\cap\Pi_s)))-\lVert r^g-r^0
    \rVert`, the length of the taut string from :math:`r^0` to :math:`r^g` around :math:`H` in
    the half-plane :math:`\Pi_s` (left: :math:`(r^g-r^0)\times(x-r^0) > 0`).  Both are 0 when
    ``meets`` is False.
    """
    # bounding boxes disjoint: H cannot meet the segment (nor contain r0); no hull needed
    if (xy[:, 0].max() < min(r0[0], rg[0]) or xy[:, 0].min() > max(r0[0], rg[0])
            or xy[:, 1].max() < min(r0[1], rg[1]) or xy[:, 1].min() > max(r0[1], rg[1])):
        return False, 0.0, 0.0
    dx = rg[0] - r0[0]
    dy = rg[1] - r0[1]
    L = math.hypot(dx, dy)
    if L > 0.0:
        # every point clearly on one side of the line through r0 and rg: H is too, so it
        # cannot meet the segment (margin 1e-9 of the scale, far above rounding); no hull
        lo = math.inf
        hi = -math.inf
        scale = 0.0
        for i in range(xy.shape[0]):
            ex = xy[i, 0] - r0[0]
            ey = xy[i, 1] - r0[1]
            c = dx * ey - dy * ex
            lo = min(lo, c)
            hi = max(hi, c)
            scale = max(scale, abs(ex) + abs(ey))
        tol = 1e-9 * L * (scale + L)
        if lo > tol or hi < -tol:
            return False, 0.0, 0.0
    hull = np.empty((2 * xy.shape[0] + 2, 2))
    k = hull_into(xy, hull, 0)  # closed CCW ring, k - 1 distinct vertices
    # Cyrus-Beck: clip the segment r0 + t (rg - r0), t in [0, 1], against H's inner half-planes
    t_lo = 0.0
    t_hi = 1.0
    meets = k >= 4
    for i in range(k - 1):
        ex = hull[i + 1, 0] - hull[i, 0]
        ey = hull[i + 1, 1] - hull[i, 1]
        # inside: ex * (y - ay) - ey * (x - ax) >= 0, linear in t: a + b t >= 0
        a = ex * (r0[1] - hull[i, 1]) - ey * (r0[0] - hull[i, 0])
        b = ex * dy - ey * dx
        if b == 0.0:
            if a < 0.0:
                meets = False
                break
        elif b > 0.0:
            t_lo = max(t_lo, -a / b)
        else:
            t_hi = min(t_hi, -a / b)
        if t_lo > t_hi:
            meets = False
            break
    if not meets or L == 0.0:
        return meets, 0.0, 0.0
    res = np.zeros(2)
    pts = np.empty((2 * k + 2, 2))
    for side in range(2):
        sg = 1.0 if side == 0 else -1.0
        m = 0
        pts[m, 0] = r0[0]
        pts[m, 1] = r0[1]
        pts[m + 1, 0] = rg[0]
        pts[m + 1, 1] = rg[1]
        m = 2
        for i in range(k - 1):
            sa = sg * (dx * (hull[i, 1] - r0[1]) - dy * (hull[i, 0] - r0[0]))
            sb = sg * (dx * (hull[i + 1, 1] - r0[1]) - dy * (hull[i + 1, 0] - r0[0]))
            if sa > 0.0:
                pts[m, 0] = hull[i, 0]
                pts[m, 1] = hull[i, 1]
                m += 1
            if (sa > 0.0) != (sb > 0.0) and sa != sb:
                tt = sa / (sa - sb)
                pts[m, 0] = hull[i, 0] + tt * (hull[i + 1, 0] - hull[i, 0])
                pts[m, 1] = hull[i, 1] + tt * (hull[i + 1, 1] - hull[i, 1])
                m += 1
        res[side] = max(L, hull_perimeter(pts[:m]) - L)
    return True, res[0], res[1]


#: Hysteresis of the side rule: the previous side is kept unless the other detour is shorter
#: by more than this fraction.
SIDE_HYSTERESIS = 0.15


def line_side(r0: np.ndarray, rg: np.ndarray, x: np.ndarray) -> int:
    """+1 / -1 when ``x`` lies left / right of the directed line l(r0, rg), 0 on it."""
    c = (rg[0] - r0[0]) * (x[1] - r0[1]) - (rg[1] - r0[1]) * (x[0] - r0[0])
    return int(np.sign(c))

r"""Guiding vector field of a star world (modulation, paper eq. (1); Huber, Billard & Slotine 2019).

For strictly starshaped obstacles :math:`i` with reference points :math:`x_{r,i}`, let
:math:`f_a = (r_g - r)/\|r_g - r\|`.  With the boundary mapping :math:`b_i(r)` (where the ray from
:math:`x_{r,i}` through :math:`r` leaves obstacle :math:`i`), the distance function
:math:`\Gamma_i = (\|r - x_{r,i}\| / \|b_i(r) - x_{r,i}\|)^2`, the outward edge normal
:math:`n_i` at :math:`b_i`, :math:`\mu_i = (r - x_{r,i})/\|\cdot\|` and :math:`t_i \perp n_i`,

.. math::

    f_i = E_i D_i E_i^{-1} f_a,\quad E_i = [\mu_i\; t_i],\quad
    D_i = \mathrm{diag}(\lambda_r, \lambda_t),\quad
    \lambda_r = 1 - c_{rep}/\Gamma_i^{1/\varrho} \text{ if } n_i^T f_a < 0 \text{ else } 1,\quad
    \lambda_t = 1 + 1/\Gamma_i^{1/\varrho}.

The obstacle fields are combined in direction space: with weights
:math:`w_i \propto 1/(\Gamma_i - 1)` (normalised; a point on a boundary gives that obstacle all
the weight) and :math:`\kappa_i` the signed angle from :math:`f_a` to :math:`f_i`, the field
direction is :math:`f_a` rotated by :math:`\sum_i w_i \kappa_i` and its magnitude
:math:`\|r_g - r\| \sum_i w_i \|f_i\|` (so that :math:`\eta = M(r)(r_g - r)` far from obstacles).

Conventions at singular points: at the goal the field is zero; strictly inside obstacle
:math:`i` (:math:`\Gamma_i < 1`) it is the unit outward ray direction :math:`\mu_i`; at a
reference point itself it is :math:`f_a`; on a boundary where :math:`f_i = 0` (the goal straight
behind the reference point) it is the unit tangent :math:`t_i`.

All hot loops are numba kernels (:func:`tunnelqp.compilecache.kernel`) over a
:class:`PackedWorld`; a pure numpy implementation (:func:`field_reference`) is kept for
cross-checking.
"""

from __future__ import annotations

import inspect
import math
import sys
import types
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely

from tunnelqp.compilecache import kernel
from tunnelqp.errors import InvalidObstacleError, InvalidParameterError
from tunnelqp.geometry.predicates import TURN_TOL as TURN_TOL  # re-exported (public before)
from tunnelqp.geometry.predicates import TWO_PI, radial_ring_ok, segments_touch
from tunnelqp.geometry.rings import ring_arrays

__all__ = [
    "PackedWorld",
    "WorldPacker",
    "distance_gamma",
    "field",
    "field_reference",
    "pack_world",
    "radial_ring_ok",
    "segments_clear",
]

#: |Gamma - 1| below this counts as "on the boundary".
BOUNDARY_TOL = 1e-12


@dataclass(frozen=True, eq=False)
class PackedWorld:
    """Flat, numba-friendly arrays describing a star world.

    Obstacle ``k`` owns vertices ``off[k] .. off[k+1]-1`` of ``vx, vy``; they are in
    counter-clockwise order, sorted by their (unwrapped, strictly increasing) angle ``ang``
    about ``xr[k]``, and the last one repeats the first with angle ``ang[off[k]] + 2 pi``.

    Attributes
    ----------
    vx, vy, ang : ndarray of float64
    off : ndarray of int64, shape (n + 1,)
    xr : ndarray of float64, shape (n, 2)
    rad : ndarray of float64, shape (n,)
        Largest vertex distance from ``xr`` (bounding circle for quick rejection).
    """

    vx: np.ndarray
    vy: np.ndarray
    ang: np.ndarray
    off: np.ndarray
    xr: np.ndarray
    rad: np.ndarray

    @property
    def n(self) -> int:
        """Number of obstacles."""
        return int(self.xr.shape[0])

    def __repr__(self) -> str:
        return f"PackedWorld(n={self.n}, vertices={len(self.vx)})"


@kernel
def _pack_kernel(coords, counts, xr):
    """Orient CCW, rotate to the smallest angle, unwrap, close; check strict starshapedness.

    ``coords`` holds the closed exterior rings back to back (``counts`` points each).  Returns
    (vx, vy, ang, off, rad, bad) with ``bad`` the first obstacle that is not strictly starshaped
    w.r.t. its reference point (-1 when all are).
    """
    n = counts.shape[0]
    off = np.zeros(n + 1, dtype=np.int64)
    for k in range(n):
        off[k + 1] = off[k] + counts[k]  # (counts - 1) distinct vertices + 1 closing vertex
    tot = off[n]
    vx = np.empty(tot)
    vy = np.empty(tot)
    ang = np.empty(tot)
    rad = np.zeros(n)
    src = 0
    for k in range(n):
        m = counts[k] - 1
        cx = xr[k, 0]
        cy = xr[k, 1]
        area = 0.0
        for i in range(m):
            area += coords[src + i, 0] * coords[src + i + 1, 1]
            area -= coords[src + i + 1, 0] * coords[src + i, 1]
        step = 1 if area > 0.0 else -1
        if not radial_ring_ok(coords, src, m, step, cx, cy, 0.0):
            return vx, vy, ang, off, rad, k
        # start at the vertex of smallest angle
        best = 0
        bth = math.inf
        for i in range(m):
            th = math.atan2(coords[src + i, 1] - cy, coords[src + i, 0] - cx)
            if th < bth:
                bth = th
                best = i
        o = off[k]
        prev = 0.0
        for q in range(m):
            i = (best + step * q) % m
            x = coords[src + i, 0]
            y = coords[src + i, 1]
            vx[o + q] = x
            vy[o + q] = y
            th = math.atan2(y - cy, x - cx)
            if q == 0:
                ang[o] = th
            else:
                ang[o + q] = ang[o + q - 1] + (th - prev) % TWO_PI
            prev = th
            r = math.hypot(x - cx, y - cy)
            if r > rad[k]:
                rad[k] = r
        vx[o + m] = vx[o]
        vy[o + m] = vy[o]
        ang[o + m] = ang[o + m - 1] + (ang[o] - prev) % TWO_PI
        src += counts[k]
    return vx, vy, ang, off, rad, -1


def pack_world(world: Any) -> PackedWorld:
    """Pack a :class:`~tunnelqp.world.StarWorld` (or a sequence of StarObstacle) once per step.

    One shapely call extracts every exterior ring; a numba kernel orients, sorts and checks them.

    Raises
    ------
    InvalidObstacleError
        A polygon is not strictly starshaped with respect to its reference point.
    """
    if isinstance(world, PackedWorld):
        return world
    obstacles = tuple(getattr(world, "obstacles", world))
    n = len(obstacles)
    if n == 0:
        z = np.zeros(0)
        return PackedWorld(z, z.copy(), z.copy(), np.zeros(1, np.int64), np.zeros((0, 2)), z.copy())
    polys = np.array([ob.polygon for ob in obstacles], dtype=object)
    ok = shapely.get_type_id(polys) == 3  # Polygon
    if not np.all(ok):
        k = int(np.argmin(ok))
        raise InvalidObstacleError(f"star obstacle {k}: polygon must be a shapely Polygon")
    coords, offsets = ring_arrays(polys)
    counts = np.diff(offsets)
    if np.any(counts < 4):
        k = int(np.argmax(counts < 4))
        raise InvalidObstacleError(f"star obstacle {k}: needs >= 3 vertices")
    try:
        xr = np.array([ob.xr for ob in obstacles], dtype=float).reshape(n, 2)
    except ValueError as err:
        raise InvalidObstacleError(
            f"star obstacles: reference points must be 2-vectors ({err})"
        ) from err
    if not (np.all(np.isfinite(coords)) and np.all(np.isfinite(xr))):
        raise InvalidObstacleError("star obstacles: vertices and reference points must be finite")
    vx, vy, ang, off, rad, bad = _pack_kernel(coords, counts, xr)
    if bad >= 0:
        raise InvalidObstacleError(
            f"star obstacle {bad}: polygon is not strictly starshaped w.r.t. its reference point "
            f"{xr[bad].tolist()}"
        )
    return PackedWorld(vx, vy, ang, off, xr, rad)


class WorldPacker:
    """:func:`pack_world` with the last result kept, for a caller that packs every step.

    A star world reused from the previous step keeps that world's tuple of star obstacles
    (``dataclasses.replace``), and ``StarWorld.polygon_index`` already lets the tuple's
    identity stand for its immutable obstacles; a world with the same tuple as the last call
    gets the same :class:`PackedWorld` (held with a reference to the tuple).
    """

    def __init__(self) -> None:
        self._last: tuple[Any, PackedWorld] | None = None

    def __call__(self, world: Any) -> PackedWorld:
        obstacles = getattr(world, "obstacles", None)
        if not isinstance(obstacles, tuple):
            return pack_world(world)
        last = self._last
        if last is None or last[0] is not obstacles:
            last = self._last = (obstacles, pack_world(world))
        return last[1]


# ------------------------------------------------------------------------------ numba kernels
@kernel(inline="always")
def _edge_index(k, phi, ang, off):
    """Edge j (vertices j, j+1) of obstacle k whose angular range contains angle phi."""
    lo = off[k]
    hi = off[k + 1] - 1  # index of the closing vertex
    th0 = ang[lo]
    phi = th0 + (phi - th0) % TWO_PI
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ang[mid] <= phi:
            lo = mid
        else:
            hi = mid
    return lo


@kernel(internal=True)
def _ray_hit(k, px, py, vx, vy, ang, off, xr):
    """Where the ray from xr[k] through (px, py) leaves obstacle k: (gamma, j, ux, uy, d) with
    ``j`` the edge it crosses (:func:`_edge_index`), ``(ux, uy)`` the unit ray direction and
    ``d = |r - xr|``; at the reference point gamma = 0 and u = (0, 0).  The one computation of
    Gamma that :func:`_boundary` and the segment test share."""
    dx = px - xr[k, 0]
    dy = py - xr[k, 1]
    d = math.hypot(dx, dy)
    j = _edge_index(k, math.atan2(dy, dx), ang, off)
    if d == 0.0:
        return 0.0, j, 0.0, 0.0, 0.0
    ax = vx[j] - xr[k, 0]
    ay = vy[j] - xr[k, 1]
    ex = vx[j + 1] - vx[j]
    ey = vy[j + 1] - vy[j]
    ux = dx / d
    uy = dy / d
    # ray xr + t u meets the edge line at t = cross(a, e) / cross(u, e)
    t = (ax * ey - ay * ex) / (ux * ey - uy * ex)
    g = d / t
    return g * g, j, ux, uy, d


@kernel(internal=True)
def _boundary(k, px, py, vx, vy, ang, off, xr):
    """Gamma, outward normal, unit ray direction and |r - xr| for obstacle k at point (px, py).

    Returns (gamma, nx, ny, mux, muy, d); at the reference point gamma = 0 and mu = (0, 0).
    """
    g, j, ux, uy, d = _ray_hit(k, px, py, vx, vy, ang, off, xr)
    ex = vx[j + 1] - vx[j]
    ey = vy[j + 1] - vy[j]
    le = math.hypot(ex, ey)
    return g, ey / le, -ex / le, ux, uy, d


@kernel(internal=True)
def field_point(px, py, gx, gy, vx, vy, ang, off, xr, crep, inv_react, normalised):
    """Guiding field at one point (see module docstring for the formulas and conventions)."""
    n_obs = xr.shape[0]
    fx = gx - px
    fy = gy - py
    nf = math.hypot(fx, fy)
    sum_w = 0.0
    sum_wk = 0.0
    sum_wm = 0.0
    best = -1
    best_gap = math.inf
    bm = 0.0
    if nf == 0.0:
        fax = 0.0
        fay = 0.0
    else:
        fax = fx / nf
        fay = fy / nf
    ox = 0.0
    oy = 0.0
    for k in range(n_obs):
        g, nx, ny, mux, muy, d = _boundary(k, px, py, vx, vy, ang, off, xr)
        if g < 1.0 - BOUNDARY_TOL:  # inside (obstacles are disjoint: at most one)
            if d == 0.0:
                if nf == 0.0:
                    return 1.0, 0.0
                return fax, fay
            return mux, muy
        if nf == 0.0:
            continue
        gp = g if inv_react == 1.0 else g**inv_react
        lt = 1.0 + 1.0 / gp
        lr = 1.0
        if nx * fax + ny * fay < 0.0:
            lr = 1.0 - crep / gp
        tx = -ny
        ty = nx
        # f_a = a mu + b t (Cramer's rule on E = [mu t])
        det = mux * ty - muy * tx
        a = (fax * ty - fay * tx) / det
        b = (mux * fay - muy * fax) / det
        fix = lr * a * mux + lt * b * tx
        fiy = lr * a * muy + lt * b * ty
        mag = math.hypot(fix, fiy)
        gap = g - 1.0
        if gap <= BOUNDARY_TOL:
            if gap < best_gap:
                best_gap = gap
                best = k
                bm = mag
                if mag <= 1e-12:
                    ox = tx
                    oy = ty
                else:
                    ox = fix / mag
                    oy = fiy / mag
            continue
        if best >= 0:
            continue
        kappa = math.atan2(fax * fiy - fay * fix, fax * fix + fay * fiy)
        w = 1.0 / gap
        sum_w += w
        sum_wk += w * kappa
        sum_wm += w * mag
    if nf == 0.0:
        return 0.0, 0.0
    if best >= 0:
        if normalised:
            return ox, oy
        return ox * bm * nf, oy * bm * nf
    if sum_w == 0.0:
        kap = 0.0
        m = 1.0
    else:
        kap = sum_wk / sum_w
        m = sum_wm / sum_w
    c = math.cos(kap)
    s = math.sin(kap)
    ex = c * fax - s * fay
    ey = s * fax + c * fay
    if normalised:
        return ex, ey
    return ex * m * nf, ey * m * nf


@kernel
def field_batch(pts, gx, gy, vx, vy, ang, off, xr, crep, inv_react, normalised):
    n = pts.shape[0]
    out = np.empty((n, 2))
    for i in range(n):
        out[i, 0], out[i, 1] = field_point(
            pts[i, 0], pts[i, 1], gx, gy, vx, vy, ang, off, xr, crep, inv_react, normalised
        )
    return out


@kernel
def _gamma_batch(pts, vx, vy, ang, off, xr):
    n = pts.shape[0]
    m = xr.shape[0]
    out = np.empty((n, m))
    for i in range(n):
        for k in range(m):
            out[i, k] = _boundary(k, pts[i, 0], pts[i, 1], vx, vy, ang, off, xr)[0]
    return out


@kernel(internal=True)
def _near_circle(k, ax, ay, bx, by, xr, rad):
    """False when the segment [a, b] certainly misses obstacle k: its distance from xr[k]
    exceeds the bounding radius ``rad[k]`` (padded by 1e-9)."""
    cx = xr[k, 0]
    cy = xr[k, 1]
    sx = bx - ax
    sy = by - ay
    ll = sx * sx + sy * sy
    tt = 0.0
    if ll > 0.0:
        tt = ((cx - ax) * sx + (cy - ay) * sy) / ll
        tt = min(1.0, max(0.0, tt))
    qx = ax + tt * sx - cx
    qy = ay + tt * sy - cy
    return not qx * qx + qy * qy > (rad[k] * (1.0 + 1e-9)) ** 2


@kernel(internal=True)
def _sweep_hits(k, ja, jb, ax, ay, bx, by, vx, vy, off, xr):
    """The last test of :func:`_segment_hits`, both ends outside obstacle k: whether the
    segment passes through xr[k] or touches an edge of its angular sweep from edge ``ja``
    (of a) to edge ``jb`` (of b)."""
    cx = xr[k, 0]
    cy = xr[k, 1]
    pax = ax - cx
    pay = ay - cy
    pbx = bx - cx
    pby = by - cy
    cr = pax * pby - pay * pbx
    dt = pax * pbx + pay * pby
    if cr == 0.0 and dt <= 0.0:
        return True  # the segment passes through the reference point
    if cr < 0.0:
        ja, jb = jb, ja
    lo = off[k]
    nedge = off[k + 1] - 1 - lo
    j = ja
    for _ in range(nedge):
        if segments_touch(ax, ay, bx, by, vx[j], vy[j], vx[j + 1], vy[j + 1]):
            return True
        if j == jb:
            break
        j += 1
        if j == lo + nedge:
            j = lo
    return False


@kernel(internal=True)
def _segment_hits(k, ax, ay, bx, by, vx, vy, ang, off, xr, rad, margin):
    """True when the closed segment [a, b] meets the closed obstacle k (Gamma <= 1 + margin).

    Only the edges in the angular sweep of the segment about xr can meet it (the obstacle is
    starshaped w.r.t. xr), so the test costs O(log n + edges swept).  Quick rejection by the
    bounding circle (:func:`_near_circle`); the sweep starts and ends at the edges of the end
    points' Gamma (the same atan2 and search).
    """
    if not _near_circle(k, ax, ay, bx, by, xr, rad):
        return False
    ga, ja, _, _, _ = _ray_hit(k, ax, ay, vx, vy, ang, off, xr)
    if ga <= 1.0 + margin:
        return True
    gb, jb, _, _, _ = _ray_hit(k, bx, by, vx, vy, ang, off, xr)
    if gb <= 1.0 + margin:
        return True
    return _sweep_hits(k, ja, jb, ax, ay, bx, by, vx, vy, off, xr)


@kernel(internal=True)
def segment_clear(ax, ay, bx, by, vx, vy, ang, off, xr, rad, margin):
    for k in range(xr.shape[0]):
        if _segment_hits(k, ax, ay, bx, by, vx, vy, ang, off, xr, rad, margin):
            return False
    return True


@kernel
def _segments_clear_batch(a, b, vx, vy, ang, off, xr, rad, margin):
    n = a.shape[0]
    out = np.empty(n, dtype=np.bool_)
    for i in range(n):
        out[i] = segment_clear(a[i, 0], a[i, 1], b[i, 0], b[i, 1], vx, vy, ang, off, xr, rad,
                                margin)
    return out


@kernel(internal=True)
def carry_buffers(m):
    """The two triples (Gamma, edge, known) of :func:`segment_clear_carry` for ``m``
    obstacles, nothing known."""
    return (np.empty(m), np.empty(m, dtype=np.int64), np.zeros(m, dtype=np.bool_),
            np.empty(m), np.empty(m, dtype=np.int64), np.zeros(m, dtype=np.bool_))


@kernel(internal=True)
def segment_clear_carry(ax, ay, bx, by, ga, ea, ha, gb, eb, hb, vx, vy, ang, off, xr, rad,
                        margin):
    """:func:`segment_clear` (the same tests in the same order, the same answer) for a caller
    that tests several segments from one point or along a polyline: ``ga[k], ea[k]`` hold the
    start point's Gamma and edge of obstacle k where ``ha[k]`` (computed and set here where
    missing), and the end point's are written to ``gb, eb, hb`` (``hb`` cleared first; every
    obstacle that the bounding circles do not rule out has them when the segment is clear).
    After a clear segment, its end is the next start: swap the two triples."""
    m = xr.shape[0]
    for k in range(m):
        hb[k] = False
    for k in range(m):
        if not _near_circle(k, ax, ay, bx, by, xr, rad):
            continue
        if not ha[k]:
            ga[k], ea[k], _, _, _ = _ray_hit(k, ax, ay, vx, vy, ang, off, xr)
            ha[k] = True
        if ga[k] <= 1.0 + margin:
            return False
        gb[k], eb[k], _, _, _ = _ray_hit(k, bx, by, vx, vy, ang, off, xr)
        hb[k] = True
        if gb[k] <= 1.0 + margin:
            return False
        if _sweep_hits(k, ea[k], eb[k], ax, ay, bx, by, vx, vy, off, xr):
            return False
    return True


@kernel
def polyline_clear_kernel(P, vx, vy, ang, off, xr, rad, margin):
    """True when every segment [P[i], P[i + 1]] is clear (``all`` of
    :func:`_segments_clear_batch` over them: the same tests, the same answer), stopping at
    the first blocked one; a vertex's Gamma per obstacle is computed once
    (:func:`segment_clear_carry`)."""
    ga, ea, ha, gb, eb, hb = carry_buffers(xr.shape[0])
    for i in range(P.shape[0] - 1):
        if not segment_clear_carry(P[i, 0], P[i, 1], P[i + 1, 0], P[i + 1, 1], ga, ea, ha,
                                   gb, eb, hb, vx, vy, ang, off, xr, rad, margin):
            return False
        ga, gb = gb, ga
        ea, eb = eb, ea
        ha, hb = hb, ha
    return True


# ------------------------------------------------------------------------------ Python API
def _points(points: Any, name: str = "points") -> np.ndarray:
    pts = np.asarray(points, dtype=float)
    if pts.ndim == 1 and pts.shape == (2,):
        pts = pts[None, :]
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InvalidParameterError(f"{name} must have shape (n, 2), got {np.shape(points)}")
    if not np.all(np.isfinite(pts)):
        raise InvalidParameterError(f"{name} must be finite")
    return np.ascontiguousarray(pts)


def _check_params(crep: float, reactivity: float) -> None:
    if not np.isfinite(crep) or crep < 0:
        raise InvalidParameterError(f"crep={crep!r} must be finite and >= 0")
    if not np.isfinite(reactivity) or reactivity <= 0:
        raise InvalidParameterError(f"reactivity={reactivity!r} must be finite and > 0")


def field(
    world: Any,
    points: Any,
    goal: Any,
    *,
    crep: float = 1.0,
    reactivity: float = 1.0,
    normalised: bool = True,
) -> np.ndarray:
    r"""Guiding field :math:`\bar\eta(r)` (or :math:`\eta(r)`) at many points (numba kernel).

    Parameters
    ----------
    world : StarWorld or PackedWorld
    points : array_like, shape (n, 2) or (2,)
    goal : array_like, shape (2,)
        :math:`r_g`.
    crep, reactivity : float
        :math:`c_{rep} \ge 0` and :math:`\varrho > 0`.
    normalised : bool
        Unit vectors (the path's :math:`\bar\eta`) or :math:`\eta = M(r)(r_g - r)`.

    Returns
    -------
    ndarray, shape (n, 2)
    """
    pw = pack_world(world)
    pts = _points(points)
    g = _points(goal, "goal")[0]
    _check_params(crep, reactivity)
    return field_batch(pts, g[0], g[1], pw.vx, pw.vy, pw.ang, pw.off, pw.xr, float(crep),
                        1.0 / float(reactivity), bool(normalised))


def distance_gamma(world: Any, points: Any) -> np.ndarray:
    r"""Distance functions :math:`\Gamma_i(r)` of every obstacle, shape ``(n_points, n_obstacles)``.

    :math:`\Gamma_i < 1` inside obstacle i, 1 on its boundary, > 1 outside.
    """
    pw = pack_world(world)
    return _gamma_batch(_points(points), pw.vx, pw.vy, pw.ang, pw.off, pw.xr)


def segments_clear(world: Any, a: Any, b: Any, *, margin: float = 1e-12) -> np.ndarray:
    r"""For each segment :math:`[a_i, b_i]`: True when it stays strictly outside every obstacle.

    A segment counts as blocked when it meets the closed obstacle or one of its end points has
    :math:`\Gamma \le 1 + \text{margin}`.  Exact orientation predicates on the edges swept by the
    segment about each reference point (numba).
    """
    pw = pack_world(world)
    A = _points(a, "a")
    B = _points(b, "b")
    if A.shape != B.shape:
        raise InvalidParameterError(f"a and b must have the same shape, got {A.shape}, {B.shape}")
    return _segments_clear_batch(A, B, pw.vx, pw.vy, pw.ang, pw.off, pw.xr, pw.rad, float(margin))


# ------------------------------------------------------------------------- numpy reference
def field_reference(
    world: Any,
    points: Any,
    goal: Any,
    *,
    crep: float = 1.0,
    reactivity: float = 1.0,
    normalised: bool = True,
) -> np.ndarray:
    """Pure-numpy implementation of :func:`field` (vectorised over points), for cross-checks.

    Independent code path: the boundary point is found with :func:`numpy.searchsorted` on the
    packed angles and the modulation is applied as explicit 2x2 matrices.
    """
    pw = pack_world(world)
    P = _points(points)
    g = _points(goal, "goal")[0]
    _check_params(crep, reactivity)
    n, m = P.shape[0], pw.n
    fa_raw = g - P
    dist_goal = np.linalg.norm(fa_raw, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        fa = fa_raw / dist_goal[:, None]
    G = np.empty((n, m))
    F = np.empty((n, m, 2))
    T = np.empty((n, m, 2))
    MU = np.empty((n, m, 2))
    D = np.empty((n, m))
    for k in range(m):
        lo, hi = pw.off[k], pw.off[k + 1]
        ang = pw.ang[lo:hi]
        V = np.c_[pw.vx[lo:hi], pw.vy[lo:hi]]
        rel = P - pw.xr[k]
        d = np.linalg.norm(rel, axis=1)
        phi = np.arctan2(rel[:, 1], rel[:, 0])
        phi = ang[0] + np.mod(phi - ang[0], TWO_PI)
        j = np.clip(np.searchsorted(ang, phi, side="right") - 1, 0, len(ang) - 2)
        A0, A1 = V[j], V[j + 1]
        e = A1 - A0
        nrm = np.c_[e[:, 1], -e[:, 0]] / np.linalg.norm(e, axis=1)[:, None]
        with np.errstate(invalid="ignore", divide="ignore"):
            mu = rel / d[:, None]
            # boundary point: xr + t mu with n . (xr + t mu - A0) = 0
            t = np.einsum("ij,ij->i", nrm, A0 - pw.xr[k]) / np.einsum("ij,ij->i", nrm, mu)
            gam = (d / t) ** 2
        gam[d == 0] = 0.0
        gp = gam ** (1.0 / reactivity)
        with np.errstate(invalid="ignore", divide="ignore"):
            lam_t = 1.0 + 1.0 / gp
            lam_r = np.where(np.einsum("ij,ij->i", nrm, fa) < 0, 1.0 - crep / gp, 1.0)
        tan = np.c_[-nrm[:, 1], nrm[:, 0]]
        E = np.stack([mu, tan], axis=2)  # columns mu, t
        Dm = np.zeros((n, 2, 2))
        Dm[:, 0, 0] = lam_r
        Dm[:, 1, 1] = lam_t
        with np.errstate(invalid="ignore", divide="ignore"):
            Einv = np.linalg.inv(np.where(d[:, None, None] > 0, E, np.eye(2)))
        Mmat = E @ Dm @ Einv
        F[:, k] = np.einsum("nij,nj->ni", Mmat, np.nan_to_num(fa))
        G[:, k] = gam
        T[:, k] = tan
        MU[:, k] = mu
        D[:, k] = d
    out = np.zeros((n, 2))
    done = np.zeros(n, dtype=bool)
    # inside an obstacle: outward ray direction (f_a at the reference point)
    for k in range(m):
        ins = ~done & (G[:, k] < 1.0 - BOUNDARY_TOL)
        at_xr = ins & (D[:, k] == 0)
        out[ins] = MU[ins, k]
        out[at_xr] = np.where(dist_goal[at_xr, None] > 0, np.nan_to_num(fa[at_xr]), [1.0, 0.0])
        done |= ins
    at_goal = ~done & (dist_goal == 0)
    done |= at_goal
    mag_f = np.linalg.norm(F, axis=2)
    if m:
        gap = G - 1.0
        onb = gap <= BOUNDARY_TOL
        has_b = ~done & onb.any(axis=1)
        kb = np.argmin(np.where(onb, gap, np.inf), axis=1)
        idx = np.nonzero(has_b)[0]
        fb = F[idx, kb[idx]]
        mb = mag_f[idx, kb[idx]]
        tiny = mb <= 1e-12
        fb[tiny] = T[idx[tiny], kb[idx[tiny]]]
        dirb = fb / np.linalg.norm(fb, axis=1)[:, None]
        out[idx] = dirb if normalised else dirb * (mb * dist_goal[idx])[:, None]
        done |= has_b
    rest = np.nonzero(~done)[0]
    if rest.size:
        far = fa[rest]
        if m:
            Fr = F[rest]
            kappa = np.arctan2(far[:, None, 0] * Fr[..., 1] - far[:, None, 1] * Fr[..., 0],
                               np.einsum("nj,nkj->nk", far, Fr))
            w = 1.0 / (G[rest] - 1.0)
            w = w / w.sum(axis=1, keepdims=True)
            kap = np.sum(w * kappa, axis=1)
            mag = np.sum(w * mag_f[rest], axis=1)
        else:
            kap = np.zeros(rest.size)
            mag = np.ones(rest.size)
        c, s = np.cos(kap), np.sin(kap)
        dirr = np.c_[c * far[:, 0] - s * far[:, 1], s * far[:, 0] + c * far[:, 1]]
        out[rest] = dirr if normalised else dirr * (mag * dist_goal[rest])[:, None]
    return out


def __getattr__(name: str) -> Any:
    # backward compatibility: random_star_world moved to tunnelqp.testing (imported lazily so
    # that field does not depend on the world package)
    if name == "random_star_world":
        from tunnelqp.testing import random_star_world

        return random_star_world
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class _CallableModule(types.ModuleType):
    """``tunnelqp.field`` is this module, and calling it calls :func:`field`.

    ``tunnelqp.field(world, points)`` was the function (the package re-exported it under the
    module's name); the module type's ``__call__`` keeps that working while
    ``tunnelqp.field.pack_world`` and the other names of the module stay reachable."""

    def __call__(self, *args: Any, **kwargs: Any) -> np.ndarray:
        return field(*args, **kwargs)


__signature__ = inspect.signature(field)
sys.modules[__name__].__class__ = _CallableModule

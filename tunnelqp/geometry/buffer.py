r"""Conservative dilation: buffers that contain the exact Minkowski sum.

Every module that dilates an obstacle (the obstacle models' robot-radius buffer, the workspace's
:math:`\rho`-dilation) goes through :func:`conservative_buffer`, so the conservativeness
argument lives in one place: shapely's arcs are inscribed polylines, so the radius is enlarged
by :func:`outer_radius_factor` and the result contains :math:`A\oplus B(0, r)`.  Convex rings
take a numba fast path (:func:`convex_minkowski_rings`) that builds the same outer polygon
directly.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from tunnelqp.compilecache import kernel
from tunnelqp.geometry.predicates import cyclic
from tunnelqp.geometry.rings import plain_rings, ring_subset

#: Segments per quarter circle used for every conservative buffer.
DEFAULT_QUAD_SEGS = 8


def outer_radius_factor(quad_segs: int = DEFAULT_QUAD_SEGS) -> float:
    r"""Factor by which to enlarge a buffer radius so shapely's arcs circumscribe the true arc.

    shapely (GEOS) approximates a circular arc of radius :math:`r` by a polyline whose vertices
    lie *on* the arc (an inscribed polygon), nominally :math:`q` segments per quarter circle,
    i.e. a central angle :math:`\pi/(2q)` per chord.  GEOS rounds the number of chords of each
    round join, so a single chord can span up to 1.5 nominal steps, a central angle of
    :math:`3\pi/(4q)` (measured; see ``tests/test_obstacles.py``).  Such a chord lies at distance
    :math:`r\cos(3\pi/(8q))` from the centre, so buffering by :math:`r/\cos(3\pi/(8q))` puts
    every chord at distance at least :math:`r`: the result contains the exact Minkowski sum
    :math:`A \oplus B(0, r)`.
    """
    if quad_segs < 1:
        raise ValueError(f"quad_segs must be >= 1, got {quad_segs}")
    return 1.0 / math.cos(3.0 * math.pi / (8.0 * quad_segs))


@kernel
def convex_minkowski_rings(xy, offsets, R, m, r_mitre, max_turn):
    r"""Rings of :math:`P_j \oplus Q` for the rings :math:`P_j` (closed, rows
    ``offsets[j]:offsets[j+1]`` of ``xy``) that are strictly convex simple polygons, :math:`Q`
    the regular ``m``-gon with vertices :math:`R(\cos 2\pi k/m, \sin 2\pi k/m)`; with
    ``r_mitre > 0``, a ring whose turns are all at most ``max_turn`` gets the mitre offset at
    ``r_mitre`` instead (see :func:`conservative_buffer`).

    The boundary of the sum of two convex polygons is their edges merged by outward normal
    angle: at vertex :math:`v_i` of :math:`P` (counter-clockwise) with normal angles
    :math:`\varphi_{in}\le\varphi_{out}` of its two edges the sum has the vertices
    :math:`v_i+q_k` for the :math:`Q` vertices whose normal cones
    :math:`[2\pi k/m-\pi/m, 2\pi k/m+\pi/m]` meet :math:`[\varphi_{in},\varphi_{out}]`, in order.
    Returns ``(out, out_off, ok)``: closed counter-clockwise output rings, their offsets, and
    per ring whether it was handled (``False``: a reflex or degenerate ring, for GEOS).
    """
    n = len(offsets) - 1
    ok = np.zeros(n, dtype=np.bool_)
    cap = 0
    for j in range(n):
        cap += 2 * (offsets[j + 1] - offsets[j]) + m + 2
    out = np.empty((cap, 2), dtype=np.float64)
    out_off = np.zeros(n + 1, dtype=np.int64)
    step = 2.0 * np.pi / m
    qx = np.empty(m)
    qy = np.empty(m)
    for k in range(m):
        qx[k] = R * np.cos(k * step)
        qy[k] = R * np.sin(k * step)
    w = 0
    for j in range(n):
        s = offsets[j]
        e = offsets[j + 1] - 1  # closed ring: last row repeats the first
        out_off[j] = w
        # distinct vertices (consecutive duplicates dropped)
        cnt = 0
        V = np.empty((e - s, 2))
        for i in range(s, e):
            if cnt == 0 or xy[i, 0] != V[cnt - 1, 0] or xy[i, 1] != V[cnt - 1, 1]:
                V[cnt, 0] = xy[i, 0]
                V[cnt, 1] = xy[i, 1]
                cnt += 1
        while cnt > 1 and V[cnt - 1, 0] == V[0, 0] and V[cnt - 1, 1] == V[0, 1]:
            cnt -= 1
        if cnt < 3:
            out_off[j + 1] = w
            continue
        area = 0.0
        for i in range(cnt):
            a = V[i]
            b = V[cyclic(i + 1, cnt)]
            area += a[0] * b[1] - a[1] * b[0]
        if not area > 0.0:  # clockwise: reverse in place
            if area == 0.0:
                out_off[j + 1] = w
                continue
            for i in range(cnt // 2):
                tx = V[i, 0]
                ty = V[i, 1]
                V[i, 0] = V[cnt - 1 - i, 0]
                V[i, 1] = V[cnt - 1 - i, 1]
                V[cnt - 1 - i, 0] = tx
                V[cnt - 1 - i, 1] = ty
        # outward normal angle of edge i (from V[i] to V[i+1]) and convexity / simplicity
        phi = np.empty(cnt)
        good = True
        turn = 0.0
        for i in range(cnt):
            dx = V[cyclic(i + 1, cnt), 0] - V[i, 0]
            dy = V[cyclic(i + 1, cnt), 1] - V[i, 1]
            phi[i] = math.atan2(-dx, dy)
        for i in range(cnt):
            ax = V[i, 0] - V[i - 1, 0]
            ay = V[i, 1] - V[i - 1, 1]
            bx = V[cyclic(i + 1, cnt), 0] - V[i, 0]
            by = V[cyclic(i + 1, cnt), 1] - V[i, 1]
            if ax * by - ay * bx <= 0.0:  # reflex or collinear: leave it to GEOS
                good = False
                break
            d = phi[i] - phi[i - 1]
            while d < 0.0:
                d += 2.0 * np.pi
            turn += d
        if not good or abs(turn - 2.0 * np.pi) > 1e-6:  # not convex, or winds more than once
            out_off[j + 1] = w
            continue
        w0 = w
        if r_mitre > 0.0:
            # every turn at most max_turn: the mitre offset (offset lines at r_mitre, met at
            # each vertex) contains P + B(0, r_mitre) and no point beyond r_mitre/cos(turn/2)
            small = True
            for i in range(cnt):
                d = phi[i] - phi[i - 1]
                while d < 0.0:
                    d += 2.0 * np.pi
                if d > max_turn:
                    small = False
                    break
            if small:
                for i in range(cnt):
                    n1x = math.cos(phi[i - 1])
                    n1y = math.sin(phi[i - 1])
                    n2x = math.cos(phi[i])
                    n2y = math.sin(phi[i])
                    f = r_mitre / (1.0 + n1x * n2x + n1y * n2y)
                    out[w, 0] = V[i, 0] + f * (n1x + n2x)
                    out[w, 1] = V[i, 1] + f * (n1y + n2y)
                    w += 1
                out[w, 0] = out[w0, 0]
                out[w, 1] = out[w0, 1]
                w += 1
                ok[j] = True
                out_off[j + 1] = w
                continue
        for i in range(cnt):
            a_in = phi[i - 1]
            a_out = phi[i]
            while a_out < a_in:
                a_out += 2.0 * np.pi
            c0 = np.int64(np.floor((a_in + 0.5 * step) / step))
            c1 = np.int64(np.floor((a_out + 0.5 * step) / step))
            for c in range(c0, c1 + 1):
                k = c % m
                x = V[i, 0] + qx[k]
                y = V[i, 1] + qy[k]
                if w > w0 and x == out[w - 1, 0] and y == out[w - 1, 1]:
                    continue
                out[w, 0] = x
                out[w, 1] = y
                w += 1
        while w - w0 > 1 and out[w - 1, 0] == out[w0, 0] and out[w - 1, 1] == out[w0, 1]:
            w -= 1
        out[w, 0] = out[w0, 0]
        out[w, 1] = out[w0, 1]
        w += 1
        ok[j] = True
        out_off[j + 1] = w
    return out[:w], out_off, ok


@kernel
def max_convex_turns(xy, offsets):
    """Largest turn angle at a convex vertex of each closed ring (either orientation; reflex
    vertices ignored): rings that are already round have small ones."""
    n = offsets.shape[0] - 1
    out = np.zeros(n)
    for j in range(n):
        s = offsets[j]
        m = offsets[j + 1] - s - 1
        area = 0.0
        for i in range(m):
            area += xy[s + i, 0] * xy[s + i + 1, 1] - xy[s + i + 1, 0] * xy[s + i, 1]
        sg = 1.0 if area >= 0.0 else -1.0
        best = 0.0
        for i in range(m):
            a = s + cyclic(i - 1, m)
            b = s + i
            c = s + cyclic(i + 1, m)
            ux = xy[b, 0] - xy[a, 0]
            uy = xy[b, 1] - xy[a, 1]
            vx = xy[c, 0] - xy[b, 0]
            vy = xy[c, 1] - xy[b, 1]
            cr = sg * (ux * vy - uy * vx)
            if cr > 0.0:
                best = max(best, math.atan2(cr, ux * vx + uy * vy))
        out[j] = best
    return out


def conservative_buffer(geoms, r: float, quad_segs: int = DEFAULT_QUAD_SEGS,
                        method: str = "geos", rings: tuple | None = None):
    r"""Polygon(s) containing the exact Minkowski sum :math:`A \oplus \bar B(0, r)`.

    ``method="geos"``: shapely's round buffer by :math:`r/\cos(3\pi/(8q))`
    (:func:`outer_radius_factor`).  ``method="auto"``: the same for every geometry except
    strictly convex simple polygons without holes (one numba pass, no GEOS):

    * when every turn of the ring is at most :math:`3\pi/(4q)` (a ring that is already round,
      e.g. a buffered shape, an ellipse), the mitre offset at :math:`r`: the edges' lines
      moved out by :math:`r` and met at each vertex.  It is the intersection of the moved
      half-planes, so it contains :math:`A\oplus\bar B(0,r)`, and a vertex with turn
      :math:`\theta` moves by :math:`r/\cos(\theta/2)\le R = r/\cos(3\pi/(8q))`.  No vertex
      is added (the Minkowski sum below adds up to :math:`4q`): every later stage is cheaper.
    * otherwise, the exact Minkowski sum :math:`A\oplus Q` with the regular :math:`4q`-gon
      :math:`Q` whose vertices lie at radius :math:`R`; :math:`Q` contains the disc of radius
      :math:`R\cos(\pi/(4q)) > r`, so the sum contains :math:`A\oplus\bar B(0,r)`.

    Other simple polygons without holes whose convex turns are all at most :math:`3\pi/(4q)`
    get GEOS's mitre buffer at :math:`r` (mitred joins circumscribe the arcs; no arc vertices).
    In every case, as with GEOS, every vertex of the result is within :math:`R` of :math:`A`.

    Parameters
    ----------
    geoms : shapely geometry or array_like of geometries
        Input geometries (vectorised over arrays).
    r : float
        Dilation radius, ``r >= 0``.  ``r == 0`` returns the input unchanged.
    quad_segs : int
        Segments per quarter circle.
    method : {"geos", "auto"}
        See above.
    rings : tuple, optional
        With ``method="auto"`` and a 1-D array: :func:`~tunnelqp.geometry.rings.plain_rings`
        of ``geoms``, when the caller has read it (not read again here).

    Returns
    -------
    shapely geometry or ndarray of geometries
        Same shape as the input.
    """
    if not math.isfinite(r) or r < 0:
        raise ValueError(f"dilation radius must be finite and >= 0, got {r!r}")
    if method not in ("geos", "auto"):
        raise ValueError(f"method must be 'geos' or 'auto', got {method!r}")
    if r == 0:
        return geoms
    R = r * outer_radius_factor(quad_segs)
    if method == "geos" or isinstance(geoms, shapely.Geometry):
        if method == "auto":
            return conservative_buffer(np.array([geoms], dtype=object), r, quad_segs,
                                       "auto")[0]
        return shapely.buffer(geoms, R, quad_segs=quad_segs, join_style="round")
    arr = np.asarray(geoms, dtype=object)
    flat = arr.reshape(-1)
    out = np.empty(len(flat), dtype=object)
    simple, xy, off = plain_rings(flat) if rings is None else rings
    done = np.zeros(len(flat), dtype=bool)
    if simple.any():
        idx = np.flatnonzero(simple)
        sums, roff, ok = convex_minkowski_rings(xy, off, R, 4 * quad_segs, r * (1.0 + 1e-9),
                                                 3.0 * math.pi / (4.0 * quad_segs))
        if ok.any():
            if not ok.all():  # a ring not handled has no rows: its end offset repeats
                idx, roff = idx[ok], np.concatenate((roff[:1], roff[1:][ok]))
            out[idx] = shapely.from_ragged_array(
                shapely.GeometryType.POLYGON, sums, (roff, np.arange(len(roff), dtype=np.int64)))
            done[idx] = True
    rest = ~done
    if rest.any() and simple[rest].any():
        # round simple polygons (every convex turn at most 3 pi / (4q), e.g. a buffered U):
        # GEOS's mitre buffer at r contains A + B(0, r) (mitred convex joins circumscribe the
        # arcs; reflex joins are the offset lines' meeting points, as for round joins), moves no
        # vertex farther than r / cos(3 pi / (8q)) = R, and has no arc vertices
        idx = np.flatnonzero(rest & simple)
        xy, off = ring_subset(xy, off, (np.cumsum(simple) - 1)[idx])  # the rings read above
        round_ = max_convex_turns(xy, off) <= (
            3.0 * math.pi / (4.0 * quad_segs) * (1.0 + 1e-9))
        if round_.any():
            sel = idx[round_]
            out[sel] = shapely.buffer(flat[sel], r * (1.0 + 1e-9), join_style="mitre",
                                      mitre_limit=5.0)
            rest[sel] = False
    if rest.any():
        out[rest] = shapely.buffer(flat[rest], R, quad_segs=quad_segs, join_style="round")
    return out.reshape(arr.shape)

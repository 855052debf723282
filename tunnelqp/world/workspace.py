r"""Workspace modification: Algorithm 1 of the tunnel-following MPC paper.

Given the obstacles :math:`\mathcal O` (already dilated by the robot radius), the robot position
:math:`p` and the goal :math:`p^g`, compute the clearance :math:`\rho`, the initial and goal
reference positions :math:`r^0, r^g` and a disjoint star world :math:`\mathcal O^\star` with
:math:`\mathcal F^\star\subset\mathcal F^\rho` (:func:`modify_workspace`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from itertools import pairwise

import numpy as np
import shapely

from tunnelqp.clock import now as clock_now
from tunnelqp.errors import InvalidParameterError, RobotInCollisionError
from tunnelqp.geometry.buffer import DEFAULT_QUAD_SEGS, conservative_buffer, outer_radius_factor
from tunnelqp.geometry.certain import certainly_valid_polygons
from tunnelqp.geometry.nearest import point_distances
from tunnelqp.geometry.rings import plain_rings, ring_subset
from tunnelqp.validation import check_obstacles, check_point, check_polygons, same_items
from tunnelqp.world.approach import SHARE as APPROACH_SHARE
from tunnelqp.world.approach import plan_approach
from tunnelqp.world.cache import WorldCache
from tunnelqp.world.cluster import cluster_and_starify
from tunnelqp.world.detour import FLOOR as DETOUR_FLOOR
from tunnelqp.world.detour import SHARE as DETOUR_SHARE
from tunnelqp.world.detour import detour_state
from tunnelqp.world.fallback import fallback_star_world
from tunnelqp.world.lineup import plan_lineup
from tunnelqp.world.route import ShrunkObstacles, route_waypoint, separated_cached
from tunnelqp.world.types import StarWorld, WorldStatus
from tunnelqp.world.warmup import ensure_warm

__all__ = ["DILATION_SHARE", "FALLBACK_SHARE", "FINISH_SHARE", "GOAL_REACH", "P0_FRACTION",
           "SLIVER_FRACTION", "initial_reference", "modify_workspace", "obstacle_polygons",
           "thin_at"]

#: The reason of a route world kept over a star world (the two alternated).
ALTERNATING = "kept the route: the star world and the route's world alternated"

#: Share of the workspace budget kept for the fallback star world: cluster-and-starify stops
#: at ``(1 - FALLBACK_SHARE) * budget`` (after the clearance stage), so that a fallback built
#: then (from the cached pieces of the obstacles that did not change, the others decomposed)
#: still ends within the budget.  The clearance stage's connectivity search (smaller rho while
#: r0 and rg are separated) stops there too.
FALLBACK_SHARE = 0.25
#: Share of the budget kept for what follows the fallback's pieces (the route waypoint's reuse
#: test, the waypoint's projection, the result): the fallback decomposes obstacles until
#: ``(1 - FINISH_SHARE) * budget``, then gives the rest their convex hulls, and the route is
#: searched only before that point.
FINISH_SHARE = 0.1
#: The exact dilations end at ``DILATION_SHARE * budget``: an obstacle not dilated by then gets
#: its convex hull dilated instead (one fast Minkowski sum; a superset, so still safe), unless
#: the hull comes near the robot or the goal.  Such dilations are neither cached nor reused.
DILATION_SHARE = 0.5

#: Default :math:`f`: the initial reference set is :math:`B(p, f\rho)\cap\mathcal F^\rho` and the
#: tunnel radius is at most :math:`f\rho` (:func:`tunnelqp.path.tunnel_radius`).  The default of
#: both :func:`modify_workspace` and :class:`~tunnelqp.params.ControllerParams`.
P0_FRACTION = 0.9

#: The goal counts as within reach of a clearance :math:`\rho` when :math:`\lVert p^g -
#: r^g\rVert \le` ``GOAL_REACH`` :math:`f\rho`: the tunnel about :math:`r^g` (radius at most
#: :math:`f\rho`) can contain it.  Beyond that no predicted position comes nearer than the
#: difference, and the clearance is lowered (:func:`modify_workspace`, step 1).  A goal that
#: the tunnel can contain keeps the clearance (the paper's ``corridor`` goal, 0.15 m from
#: :math:`r^g` at :math:`\rho_0`).
GOAL_REACH = 1.0

#: Default :math:`\kappa` of the sliver rule (:func:`thin_at`): a clearance :math:`\rho` is kept
#: only when :math:`\mathcal F^\rho` is at least :math:`2\kappa\rho` wide near :math:`r^0`.
SLIVER_FRACTION = 0.25

#: Points of :math:`B(0, 1)`'s inscribed polygon (GEOS's ball of :data:`DEFAULT_QUAD_SEGS`
#: segments per quarter, :math:`4q` sides) in eight directions, at 0.99 of its inradius
#: :math:`\cos(\pi/4q)`: scaled by :math:`\rho` about :math:`r^0`, points of the ball that
#: :func:`thin_at` tests against the cover first.
_WITNESS = (0.99 * math.cos(math.pi / (4 * DEFAULT_QUAD_SEGS))
            * np.column_stack([np.cos(np.arange(8) * math.pi / 4),
                               np.sin(np.arange(8) * math.pi / 4)]))


def obstacle_polygons(obstacles: Sequence, t: float = 0.0) -> np.ndarray:
    """Obstacles at time ``t`` as a validated shapely geometry array (inputs are not modified).

    Items are shapely Polygons/MultiPolygons, or objects whose ``at(t)`` returns one
    (:class:`tunnelqp.obstacles.Obstacle`).
    """
    return check_obstacles(obstacles, t)


def _geometry_keys(geoms: np.ndarray, rings: tuple | None = None) -> list[bytes]:
    """One exact identity key per geometry: for a 2-D Polygon without holes the bytes of its
    exterior coordinates (tagged ``b"P"``), else its WKB (tagged ``b"W"``).  Two geometries
    get the same key iff they have the same type, rings and coordinates, as with WKB, but
    the common case costs one ``get_coordinates`` call instead of a WKB writer.  ``rings``:
    :func:`plain_rings` of ``geoms`` (read here when not given)."""
    n = len(geoms)
    if n == 0:
        return []
    if n == 1 and rings is None:  # one geometry (a moving obstacle among known ones)
        g = geoms[0]
        if type(g) is shapely.Polygon and not g.has_z and shapely.get_num_interior_rings(g) == 0:
            return [b"P" + shapely.get_coordinates(g).tobytes()]
        return [b"W" + shapely.to_wkb(g)]
    simple, xy, off = plain_rings(geoms) if rings is None else rings
    buf = xy.tobytes()
    bounds = (16 * off).tolist()
    if len(bounds) == n + 1:  # every geometry plain
        return [b"P" + buf[a:b] for a, b in pairwise(bounds)]
    keys: list[bytes] = []
    j = 0
    for i, ok in enumerate(simple.tolist()):
        if ok:
            keys.append(b"P" + buf[bounds[j]:bounds[j + 1]])
            j += 1
        else:
            keys.append(b"W" + shapely.to_wkb(geoms[i]))
    return keys


def _keys_reusing(geoms: np.ndarray, last: tuple) -> tuple[list[bytes], tuple | None]:
    """:func:`_geometry_keys` of ``geoms``, taking the key of every geometry that is the very
    object of the last call (``last = (geometries, keys)``, :attr:`WorldCache.keys`) from it:
    a scene whose static obstacles are the same objects and whose moving ones are new computes
    only the new ones' keys.  The last call's geometries are referenced by ``last``, so an
    ``id`` found there is that object.  Also :func:`plain_rings` of ``geoms`` when every key
    was computed here (None otherwise), for their dilation."""
    if not last:
        rings = plain_rings(geoms)
        return _geometry_keys(geoms, rings), rings
    memo = {id(g): k for g, k in zip(last[0], last[1], strict=True)}
    keys = [memo.get(id(g)) for g in geoms]
    miss = [i for i, k in enumerate(keys) if k is None]
    if miss:
        for i, k in zip(miss, _geometry_keys(geoms[miss]), strict=True):
            keys[i] = k
    return keys, None


#: Obstacles buffered per call while a dilation deadline is watched (the first chunk is
#: buffered exactly even past it); later chunks are larger when the time per obstacle of the
#: chunks so far says that more fit before the deadline (:data:`_DILATION_FILL` of the time
#: left), since each call has a fixed cost of several shapely calls.
_DILATION_CHUNK = 16
#: Fraction of the time left before the dilation deadline that a later chunk may be
#: expected to take (at the measured time per obstacle).
_DILATION_FILL = 0.5
#: Tag of the identity key of an obstacle whose convex hull was dilated (budget).
_HULL = "hull"


def _dilation_keys(wkbs: Sequence[bytes], rho: float, hulled: np.ndarray | None) -> tuple:
    """Identity keys of the rho-dilated obstacles: ``(key, rho)``, and ``(key, rho, "hull")``
    for those dilated by their convex hull (:func:`_dilate`), so that no cache mixes the two."""
    if hulled is None:
        return tuple((w, rho) for w in wkbs)
    return tuple((w, rho, _HULL) if h else (w, rho)
                 for w, h in zip(wkbs, hulled.tolist(), strict=True))


def _rings_of(rings: tuple | None, sel: list[int], n: int) -> tuple | None:
    """:func:`plain_rings` of ``base[sel]`` from ``rings``, that of all ``n`` of ``base``
    (None when not given, or when ``base`` has other geometries: read again then)."""
    if rings is None or len(sel) == n:
        return rings
    if not rings[0].all():
        return None
    return np.ones(len(sel), dtype=bool), *ring_subset(rings[1], rings[2], sel)


def _dilate(base: np.ndarray, wkbs: Sequence[bytes], rho: float, cache: dict,
            store: dict | None = None, deadline: float | None = None,
            keep_off: tuple = (), rings: tuple | None = None
            ) -> tuple[np.ndarray, np.ndarray | None]:
    """``conservative_buffer(base, rho, method="auto")`` (exact sums with a regular 32-gon for
    convex inputs, GEOS buffers otherwise), taking the polygons whose (key, rho) is in ``cache``
    from it (the previous step's dilations) and buffering only the others.
    ``store`` (optional) receives ``(key, rho) -> polygon`` for every exact polygon returned.

    ``deadline`` (a ``tunnelqp.clock.now()`` value): the others are buffered in chunks, the first
    one whatever the time; once it has passed, an obstacle left whose convex hull lies farther
    than ``2 R + margin`` from each point of ``keep_off = (points, margin)`` (the robot and the
    goal, arrays; :math:`R` the outer dilation radius) gets ``conservative_buffer(hull)``, a
    superset of its dilation, so the initial and goal references are those of the exact
    dilations.  ``rings``: :func:`plain_rings` of ``base``, when the caller has it (for a
    call that buffers every obstacle at once).  Returns the polygons and
    the mask of the hull-dilated ones (None when there are none)."""
    out = np.empty(len(base), dtype=object)
    miss = []
    for i, w in enumerate(wkbs):
        g = cache.get((w, rho))
        if g is None:
            miss.append(i)
        else:
            out[i] = g
    hulled = None
    if miss and deadline is not None:
        k = 0
        size = _DILATION_CHUNK
        t_begin = now = clock_now()
        while k < len(miss) and (k == 0 or now <= deadline):
            # the first chunk even past the deadline: exact dilations are cached, so a scene
            # whose every step is over budget still has all of them after a few steps
            sel = miss[k:k + size]
            out[sel] = conservative_buffer(base[sel], rho, method="auto",
                                           rings=_rings_of(rings, sel, len(base)))
            k += len(sel)
            now = clock_now()
            per = (now - t_begin) / k  # seconds per obstacle so far
            # (a clock that did not advance, e.g. the frozen budget clock: all the others)
            size = (max(_DILATION_CHUNK, int(_DILATION_FILL * (deadline - now) / per))
                    if per > 0.0 else len(miss))
        miss, left = miss[:k], miss[k:]
        if left:
            pts, margin = keep_off
            hull = shapely.convex_hull(base[left])
            reach = 2.0 * rho * outer_radius_factor(DEFAULT_QUAD_SEGS) + margin
            far = np.ones(len(left), dtype=bool)
            for q in pts:
                far &= shapely.distance(hull, shapely.Point(q)) > reach
            far &= shapely.get_type_id(hull) == 3
            lh = np.asarray(left)
            if far.any():
                out[lh[far]] = conservative_buffer(hull[far], rho, method="auto")
                hulled = np.zeros(len(base), dtype=bool)
                hulled[lh[far]] = True
            if not far.all():
                out[lh[~far]] = conservative_buffer(base[lh[~far]], rho, method="auto")
    elif miss:
        out[miss] = conservative_buffer(base[miss], rho, method="auto",
                                        rings=rings if len(miss) == len(base) else None)
    if store is not None:
        if hulled is None:
            store.update(zip(((w, rho) for w in wkbs), out, strict=True))
        else:
            store.update(((w, rho), g) for w, g, h in zip(wkbs, out, hulled.tolist(),
                                                          strict=True) if not h)
    return out, hulled


def _margin(geoms: np.ndarray, p: np.ndarray, goal: np.ndarray) -> float:
    """Safety margin kept inside the sets: 1e-4 m, or 1e-6 of the scene size if larger."""
    size = max(abs(float(p[0]) - float(goal[0])), abs(float(p[1]) - float(goal[1])))
    if len(geoms):
        b = shapely.bounds(geoms)  # (total_bounds adds an errstate context: slower)
        lo, hi = b[:, :2].min(axis=0).tolist(), b[:, 2:].max(axis=0).tolist()
        size = max(hi[0] - lo[0], hi[1] - lo[1], size)
    return max(1e-4, 1e-6 * size)


def initial_reference(dilated: np.ndarray, p: np.ndarray, radius: float,
                      margin: float) -> np.ndarray | None:
    r"""Point of :math:`\mathcal P^0 = B(p, \mathrm{radius}) \cap \mathcal F^\rho` nearest ``p``,
    kept ``margin`` inside; ``None`` when that set (shrunk by the margin) is empty.

    The ball is shapely's inscribed polygon (a subset of the disc); the set is shrunk by
    ``margin`` and its nearest point to ``p`` taken.
    """
    ball = shapely.buffer(shapely.Point(p), radius, quad_segs=DEFAULT_QUAD_SEGS)
    near = dilated[shapely.intersects(dilated, ball)] if len(dilated) else dilated
    if len(near) == 0:
        return p.copy()
    P0 = shapely.difference(ball, shapely.union_all(near))
    if P0.is_empty:
        return None
    P0 = shapely.buffer(P0, -margin, quad_segs=2)
    if P0.is_empty:
        return None
    r0 = np.asarray(shapely.shortest_line(P0, shapely.Point(p)).coords[0], dtype=float)
    if shapely.distance(dilated, shapely.Point(r0)).min() < 0.5 * margin:
        return None
    return r0


def thin_at(dilated: np.ndarray, r0: np.ndarray, rho: float,
            fraction: float = SLIVER_FRACTION, *, keys: Sequence | None = None,
            old: dict | None = None, new: dict | None = None) -> bool:
    r"""True when :math:`\mathcal F^\rho` is a sliver at ``r0``: no point within :math:`\rho` of
    :math:`r^0` lies ``fraction`` :math:`\cdot\rho` away from every :math:`\rho`-dilated obstacle
    (``dilated``), i.e. the free set there is narrower than :math:`2\kappa\rho`,
    :math:`\kappa` = ``fraction``.

    Why it matters: between two obstacles both :math:`\Gamma_i - 1` are small, their weights
    in the field are comparable and the field crosses the channel (it runs along a wall only
    in a boundary layer as thin as the channel), so the path's clear Euler steps are about as
    long as the channel is wide; in a channel a few millimetres wide the path stops after
    0.01-0.3 m and the robot creeps (docs/design/liveness.md, mechanism 17).  Beside one
    obstacle the test is false: :math:`r^0` moved :math:`\kappa\rho < \rho` along the outward
    normal is such a point (for a concave corner :math:`\kappa\rho/\sin(\alpha/2)`, still
    below :math:`\rho` for corners of 29 degrees and more).

    The test: the disc :math:`B(r^0, \rho)` is covered by the dilated obstacles within
    :math:`(1 + \kappa)\rho` of :math:`r^0`, each buffered by :math:`\kappa\rho` (GEOS, 2
    segments per quarter circle: an inner approximation, so a sliver may be reported a little
    wide, never a wide set thin).  Liveness only: the clearance it chooses is one of
    :math:`\bar\rho\gamma^k` as before.

    The ball is GEOS's inscribed polygon; a point of it outside the cover answers False
    without forming it (:data:`_WITNESS`: points at :math:`0.99\cos(\pi/4q)\,\rho` from
    :math:`r^0`, inside the polygon of :math:`4q` sides whatever its rotation; GEOS's exact
    point-in-polygon test), else ``covers`` decides, as without the points.  ``keys`` (the
    dilation keys of ``dilated``) with ``old`` / ``new``: the cover of the same near obstacles
    (the same keys, in order) is taken from ``old`` (the last call's, e.g. the walls beside a
    moving obstacle), and every cover used is put in ``new``: the same geometry as formed
    here, so the same answer.
    """
    if fraction <= 0.0 or len(dilated) == 0:
        return False
    pt = shapely.Point(r0)
    d = shapely.distance(dilated, pt)
    if float(d.min()) >= fraction * rho:
        return False  # r0 itself is that far from every obstacle
    sel = d < (1.0 + fraction) * rho
    width = fraction * rho
    if keys is None:
        cover = None
        ck = None
    else:
        ck = (width, *(k for k, s in zip(keys, sel.tolist(), strict=True) if s))
        cover = new.get(ck) if ck in new else old.get(ck)
    if cover is None:
        cover = shapely.union_all(shapely.buffer(dilated[sel], width, quad_segs=2))
        shapely.prepare(cover)
    if ck is not None:
        new[ck] = cover
    x, y = float(r0[0]), float(r0[1])
    if rho > 1e-9 * (abs(x) + abs(y)):  # the points' rounding far below the polygon's margin
        wx = x + rho * _WITNESS[:, 0]
        wy = y + rho * _WITNESS[:, 1]
        if not shapely.intersects_xy(cover, wx, wy).all():
            return False  # a point of the ball outside the cover
    ball = shapely.buffer(pt, rho, quad_segs=DEFAULT_QUAD_SEGS)
    return bool(shapely.covers(cover, ball))


def _goal_reference(dilated: np.ndarray, goal: np.ndarray, margin: float
                    ) -> tuple[np.ndarray, bool]:
    r"""Point of :math:`\mathcal F^\rho` nearest the goal, ``margin`` inside; and whether the
    goal had to be projected."""
    if len(dilated) == 0:
        return goal.copy(), False
    g = shapely.points(goal)
    d_all = shapely.distance(dilated, g)
    if d_all.min() > margin:
        return goal.copy(), False
    # Only the obstacles within radius R of the goal are united: if the nearest free point of
    # their union lies within R and is free of all obstacles, it is the nearest point of F^rho
    # (the others do not meet B(goal, R)); otherwise R grows.
    inside = dilated[d_all <= margin]
    R = float(shapely.distance(shapely.boundary(inside), g).max()) + 4.0 * margin
    for k in range(6):
        m = margin * 2.0**k
        while True:
            near = d_all <= R
            U = shapely.union_all(dilated[near])
            Ub = shapely.buffer(U, m, quad_segs=DEFAULT_QUAD_SEGS)
            rg = np.asarray(shapely.shortest_line(shapely.boundary(Ub), g).coords[0], dtype=float)
            reach = float(np.hypot(*(rg - goal))) + m
            if reach <= R or near.all():
                break
            R = max(1.5 * R, 1.01 * reach)
        if shapely.distance(dilated, shapely.Point(rg)).min() >= 0.5 * margin:
            return rg, True
    raise InvalidParameterError(
        f"could not place the goal reference near goal ({goal[0]:.6g}, {goal[1]:.6g}) outside "
        "the rho-dilated obstacles")


def _goal_beyond_reach(goal: np.ndarray, rg: np.ndarray, projected: bool, rho: float,
                       p0_fraction: float, d_goal: float, floor: float) -> bool:
    r"""True when the goal lies farther than ``GOAL_REACH`` :math:`f\rho` from
    :math:`\mathcal F^\rho` (its nearest point :math:`r^g`) while a smaller admissible
    clearance frees it (its distance ``d_goal`` from the obstacles exceeds ``floor``)."""
    return (projected and d_goal > floor
            and float(np.hypot(*(rg - goal))) > GOAL_REACH * p0_fraction * rho)


def _reuse(previous: StarWorld | None, dilated: np.ndarray, rho: float, r0: np.ndarray,
           rg: np.ndarray, keys: Sequence | None = None, index: dict | None = None) -> bool:
    """True when ``previous`` is a disjoint star world with the same rho that still contains
    every rho-dilated obstacle, has r0 and rg free, and no reference point on l(r0, rg).

    ``keys`` (one per dilated obstacle, as :attr:`StarWorld.dilated_keys`) identify obstacles
    unchanged since ``previous`` was built: only the others are tested for containment."""
    if previous is None or not previous.disjoint or previous.rho != rho:
        return False
    if any(type(k) is tuple and len(k) == 3 and k[2] == _HULL for k in previous.dilated_keys):
        return False  # built on hull dilations (budget): rebuilt on the exact ones
    if len(previous.obstacles) == 0:
        return len(dilated) == 0
    _polys, tree, xr_pts = previous.polygon_index(index)
    if len(tree.query(shapely.points([r0, rg]), predicate="intersects")[0]):
        return False
    seg = shapely.linestrings(np.stack([r0, rg])) if np.any(r0 != rg) else shapely.Point(r0)
    if (shapely.distance(seg, xr_pts) <= 1e-9).any():
        return False
    if len(dilated) == 0:
        return True
    # unchanged obstacles were covered when the previous world was built (exactly, up to the
    # last bit of the overlay: a boundary-sharing `within` test would reject them)
    if keys is not None and len(previous.dilated_keys) == len(previous.dilated):
        if tuple(keys) == previous.dilated_keys:
            return True  # the very obstacles of the previous world (static ones)
        old = set(previous.dilated_keys)
        todo = np.array([k not in old for k in keys], dtype=bool)
    else:
        old = {g.wkb for g in previous.dilated}
        todo = np.array([g.wkb not in old for g in dilated], dtype=bool)
    if not todo.any():
        return True
    pairs = tree.query(dilated[todo], predicate="within")
    return bool(np.isin(np.arange(int(todo.sum())), pairs[0]).all())


def _clearance(base: np.ndarray, wkbs: Sequence[bytes], dcache: dict, store: dict,
               p: np.ndarray, d_p: float, rho: float, gamma: float, rho_min: float,
               p0_fraction: float, margin: float, deadline: float | None = None,
               goal: np.ndarray | None = None, sliver: float = SLIVER_FRACTION,
               covers: tuple[dict, dict] | None = None, rings: tuple | None = None
               ) -> tuple[float, np.ndarray, np.ndarray, np.ndarray | None]:
    """Step 1 of :func:`modify_workspace` from ``rho`` down: the first clearance (times
    ``gamma``) with a nonempty initial reference set at which F^rho is no sliver at r0
    (:func:`thin_at` with ``sliver``; when every one down to ``rho_min`` is, the first with an
    initial reference set), r0, the dilated obstacles (the dilations from ``dcache``, every
    exact one made recorded in ``store``; after ``deadline``, hull dilations away from ``p``
    and ``goal``, :func:`_dilate`) and the mask of the hull-dilated ones (None: none).
    ``covers``: the last call's and this call's sliver covers (:func:`thin_at`'s ``old``,
    ``new``); ``rings``: :func:`plain_rings` of ``base`` or None (:func:`_dilate`)."""
    f_out = outer_radius_factor(DEFAULT_QUAD_SEGS)
    r0 = None
    dilated = np.empty(0, dtype=object)
    hulled = None
    keep_off = ((p,) if goal is None else (p, goal), margin)
    old_covers, new_covers = ({}, {}) if covers is None else covers
    first = None  # the first clearance with an initial reference, when it is a sliver
    while rho >= rho_min * (1.0 - 1e-12):
        if d_p <= (1.0 - p0_fraction) * rho:
            rho *= gamma  # every point of B(p, f rho) is closer than rho to an obstacle
            continue
        dilated, hulled = _dilate(base, wkbs, rho, dcache, store, deadline, keep_off, rings)
        if d_p > rho * f_out * (1.0 + 1e-9) + margin:
            r0 = p.copy()  # p is outside every (conservatively) dilated obstacle
        else:
            r0 = initial_reference(dilated, p, p0_fraction * rho, margin)
        if r0 is not None:
            # p itself (1 + sliver) rho from every obstacle: no sliver (|p - r0| < rho)
            if d_p >= (1.0 + sliver) * rho * f_out or not thin_at(
                    dilated, r0, rho, sliver, keys=_dilation_keys(wkbs, rho, hulled),
                    old=old_covers, new=new_covers):
                first = None
                break
            if first is None:
                first = (rho, r0, dilated, hulled)
            r0 = None
        rho *= gamma
    if first is not None:
        return first
    if r0 is None:
        raise RobotInCollisionError(
            f"robot position ({p[0]:.6g}, {p[1]:.6g}) is {d_p:.4g} m from the nearest obstacle: "
            f"no clearance rho >= rho_min = {rho_min:.4g} leaves a nonempty initial reference "
            "set", d_p)
    return rho, r0, dilated, hulled


def modify_workspace(obstacles: Sequence, p, goal, t: float = 0.0, *, rho0: float = 0.3,
                     gamma: float = 0.5, rho_min: float | None = None, epsilon: float = 0.3,
                     make_convex: bool = True, p0_fraction: float = P0_FRACTION,
                     budget: float = 0.02, previous: StarWorld | None = None,
                     rng: np.random.Generator | None = None,
                     cache: WorldCache | None = None, validated: bool = False,
                     sliver_fraction: float = SLIVER_FRACTION,
                     detour_ratio: float | None = None,
                     approach_reach: float | None = None,
                     detour_floor: float = DETOUR_FLOOR, detour_lineup: bool = False
                     ) -> StarWorld:
    r"""Workspace modification (Algorithm 1 of the paper) with our P0 design change.

    1. Clearance: :math:`\rho = \bar\rho` (``rho0``); while the initial reference set
       :math:`\mathcal P^0 = B(p, f\rho)\cap\mathcal F^\rho` is empty, :math:`\rho\gets\gamma\rho`.
       **Design change**: :math:`f` = ``p0_fraction`` (default :data:`P0_FRACTION`), where
       the paper uses the full ball
       (:math:`f = 1`).  The MPC's tunnel radius is at most :math:`\rho-\varepsilon<\rho`, so
       the trivial-solution argument :math:`\lVert r^0-p\rVert\le e_{max}` fails when
       :math:`r^0` is almost :math:`\rho` away; the controller pairs :math:`\lVert r^0-p\rVert
       \le f\rho` with the tunnel radius :math:`\min(\rho-\varepsilon, f\rho)` and a path
       refit until :math:`e_{max}\ge\lVert r^0-p\rVert` (see its docstring).  Below
       ``rho_min`` (default ``rho0/64``) the robot is too close to an obstacle:
       :class:`~tunnelqp.errors.RobotInCollisionError`.
       **Sliver rule** (beyond the paper): a clearance at which :math:`\mathcal F^\rho` is
       narrower than :math:`2\kappa\rho` at :math:`r^0` (:func:`thin_at`, :math:`\kappa` =
       ``sliver_fraction``) is passed over for the next one, :math:`\gamma\rho`; the first
       one is kept when every clearance down to ``rho_min`` is a sliver.  Algorithm 1 takes
       the largest :math:`\rho` with a nonempty :math:`\mathcal P^0`, which in a slot (a
       gap, a doorway) of width :math:`w` leaves a free channel :math:`w - 2(a + \rho)` that
       can be a millimetre wide; the guiding field's path in it advances by steps about as
       long as the channel is wide (docs/design/liveness.md, mechanism 17).
       **Detour rule** (beyond the paper, ``detour_ratio``; :mod:`tunnelqp.world.detour`):
       last, a smaller ladder clearance when the route to :math:`r^g` in
       :math:`\mathcal F^\rho` is more than :math:`\lambda` times the route at the rule's
       smallest clearance (a gap closed at :math:`\rho`, which every star world would go
       round).
    2. :math:`r^0` = point of :math:`\mathcal P^0` nearest :math:`p` (:math:`= p` when
       :math:`p\in\mathcal F^\rho`); :math:`r^g` = point of :math:`\mathcal F^\rho` nearest the goal
       (a goal inside an obstacle is projected, ``goal_projected``); both kept a small margin
       (1e-4 m or 1e-6 of the scene) inside their sets.
    3. Reuse: if ``previous`` (same :math:`\rho`, disjoint) still contains every
       :math:`\rho`-dilated obstacle, with :math:`r^0, r^g` free and no reference point on
       :math:`l(r^0, r^g)`, it is returned with status ``"reused"`` (and the new r0, rg).
    4. Otherwise :func:`~tunnelqp.starworld.cluster_and_starify` on
       :math:`\mathcal O^\rho = \{O\oplus B(0,\rho)\}` (conservative buffers) with exclusion
       points :math:`r^0, r^g`, then convexification; on failure or budget overrun the
       :math:`\mathcal F^\star=\mathcal F^\rho` fallback (status ``"fallback"``, reason).

    Parameters
    ----------
    obstacles : sequence
        Shapely Polygons (already dilated by the robot radius) or objects with ``at(t)``.
        Never mutated.
    p, goal : array_like, shape (2,)
        Robot position and goal.
    t : float
        Time at which obstacles with ``at(t)`` are evaluated.
    rho0, gamma, rho_min : float
        Base clearance :math:`\bar\rho`, reduction factor :math:`\gamma\in(0,1)`, minimum rho.
    epsilon : float
        Kernel-triangle side :math:`\varepsilon_K`.
    make_convex : bool
        Apply the convexification (Algorithm 1, lines 9-11).
    p0_fraction : float
        Radius of the initial reference set as a fraction of rho, in (0, 1].
    budget : float
        Time budget in seconds for the whole call.
    previous : StarWorld, optional
        Previous step's result (reuse; continuity of reference points).
    rng : numpy.random.Generator, optional
        Jitter source (deterministic default).
    cache : WorldCache, optional
        The caller's cross-step cache (dilations, cluster star obstacles, reuse index),
        updated in place; default: the caches ``previous`` carries.  Cleared when
        ``previous`` is None.
    sliver_fraction : float
        :math:`\kappa` of the sliver rule (step 1), >= 0; 0 gives Algorithm 1's clearance.
    detour_ratio : float or None
        :math:`\lambda > 1` of the detour rule (step 1, :mod:`tunnelqp.world.detour`): the
        clearance is lowered along the ladder while the route to :math:`r^g` in
        :math:`\mathcal F^\rho` is longer than :math:`\lambda` times the route at the
        smallest clearance.  None (default): Algorithm 1's clearance.  Its survey is carried
        in ``cache``.
    detour_floor, detour_lineup : float, bool
        The rule's floor fraction in (0, 1] (:func:`~tunnelqp.world.detour.floor_clearance`;
        default :data:`~tunnelqp.world.detour.FLOOR`, a car's ``CAR_FLOOR``); whether a gap
        it opened is met on its axis (:mod:`tunnelqp.world.lineup`; a car).
    validated : bool
        ``obstacles`` is the geometry array a :func:`tunnelqp.validation.check_obstacles`
        (or :class:`~tunnelqp.validation.ObstacleChecker`) call returned for time ``t``: it
        is not validated again (the controllers validate before their stages).

    Returns
    -------
    StarWorld
        With ``rho``, ``r0``, ``rg``, ``dilated``, ``status`` (``complete``/``reused``/
        ``fallback``), ``reason``, ``goal_projected`` and ``timings`` (``rho``, ``starify``,
        ``convexify``, ``total``, seconds).
    """
    ensure_warm()  # compile/load the kernels once per process, outside every budget
    t_start = clock_now()
    for name, v in (("rho0", rho0), ("epsilon", epsilon), ("budget", budget)):
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise InvalidParameterError(f"{name} must be a finite number > 0, got {v!r}")
    if not (0.0 < gamma < 1.0):
        raise InvalidParameterError(f"gamma must be in (0, 1), got {gamma!r}")
    if not (0.0 < p0_fraction <= 1.0):
        raise InvalidParameterError(f"p0_fraction must be in (0, 1], got {p0_fraction!r}")
    if not (isinstance(sliver_fraction, int | float) and 0.0 <= sliver_fraction <= 1.0):
        raise InvalidParameterError(
            f"sliver_fraction must be a number in [0, 1], got {sliver_fraction!r}")
    if detour_ratio is not None and not (isinstance(detour_ratio, int | float)
                                         and 1.0 < detour_ratio < math.inf):
        raise InvalidParameterError(
            f"detour_ratio must be None or a finite number > 1, got {detour_ratio!r}")
    if not (isinstance(detour_floor, int | float) and 0.0 < detour_floor <= 1.0):
        raise InvalidParameterError(
            f"detour_floor must be a number in (0, 1], got {detour_floor!r}")
    if approach_reach is not None and not (isinstance(approach_reach, int | float)
                                           and 0.0 <= approach_reach < math.inf):
        raise InvalidParameterError(
            f"approach_reach must be None or a finite number >= 0, got {approach_reach!r}")
    rho_min = rho0 / 64.0 if rho_min is None else float(rho_min)
    if not (0.0 < rho_min <= rho0):
        raise InvalidParameterError(f"rho_min must be in (0, rho0={rho0}], got {rho_min!r}")
    p = check_point(p, "p")
    goal = check_point(goal, "goal")
    if cache is None:
        cache = WorldCache.from_world(previous)
    elif previous is None:
        cache.clear()
    dcache = cache.dilation
    checked = validated or not dcache  # fully validated here (or by the caller)
    if validated:
        raw = obstacles
    elif checked:  # nothing seen before: every check in one pass (none where certified exactly)
        raw = check_obstacles(obstacles, t, certify=certainly_valid_polygons)
    else:  # types here; validity below, only for geometries not seen at the previous step
        raw = check_obstacles(obstacles, t, known=np.ones(len(obstacles), bool))
    last = cache.keys
    rings = None  # plain_rings(raw), when read for the keys
    if last and same_items(last[0], raw):
        wkbs = last[1]  # the same immutable geometries as at the last call: the same keys
    else:
        wkbs, rings = _keys_reusing(raw, last)
        cache.keys = (tuple(raw), wkbs)
    if checked:
        base = raw
    else:
        seen = {k[0] for k in dcache}
        base = check_polygons(raw, "obstacles", known=[w in seen for w in wkbs],
                              types_checked=True)
    margin = _margin(base, p, goal)
    if rings is not None and base is raw and rings[0].all():  # (GEOS's distances, the rings)
        d_base = point_distances(base, rings[1], rings[2], p)
    else:
        d_base = shapely.distance(base, shapely.points(p)) if len(base) else np.zeros(0)
    d_p = float(d_base.min()) if len(base) else math.inf
    if d_p <= 0.0:
        i = int(np.argmin(d_base))
        raise RobotInCollisionError(
            f"robot position ({p[0]:.6g}, {p[1]:.6g}) is inside obstacle {i}", 0.0)

    # 1. clearance rho and r0; then smaller while r0 and rg are in different components of
    #    F^rho (a doorway narrower than 2 rho: tunnelqp.world.route), keeping the largest rho
    #    when no clearance down to rho_min joins them (the goal is walled in), and while the
    #    goal lies beyond the reach of a tunnel about r^g (a goal in a gap narrower than
    #    2 rho: r^g is projected out of the gap; GOAL_REACH) and a smaller clearance frees it.
    #    Budget shares: exact dilations until DILATION_SHARE, the connectivity search until
    #    cluster-and-starify's end, (1 - FALLBACK_SHARE); the fallback's pieces until
    #    (1 - FINISH_SHARE) of the budget
    t_dilate = t_start + DILATION_SHARE * budget
    t_cut = t_start + (1.0 - FALLBACK_SHARE) * budget
    t_finish = t_start + (1.0 - FINISH_SHARE) * budget
    made: dict = {}  # every dilation of this call (all the rho tried): the next call's cache
    covers = (cache.covers, {})  # the sliver rule's covers: the last call's, this call's
    rho, r0, dilated, hulled = _clearance(base, wkbs, dcache, made, p, d_p, float(rho0), gamma,
                                          rho_min, p0_fraction, margin, t_dilate, goal,
                                          float(sliver_fraction), covers, rings)
    rg, projected = _goal_reference(dilated, goal, margin)
    first = (rho, r0, dilated, rg, projected, hulled)
    ladder = [first]  # the states tried (the approach rule's levels)
    unions: dict = {}
    d_goal = (float(shapely.distance(base, shapely.Point(goal)).min())
              if projected and len(base) else math.inf)
    floor = rho_min * outer_radius_factor(DEFAULT_QUAD_SEGS) + margin
    cut = False  # the connectivity search was stopped by the budget
    while rho * gamma >= rho_min * (1.0 - 1e-12):
        if clock_now() > t_cut:
            cut = True  # out of time: this clearance (valid; r0 and rg may be apart)
            break
        if not (_goal_beyond_reach(goal, rg, projected, rho, p0_fraction, d_goal, floor)
                or separated_cached(dilated, r0, rg, _dilation_keys(wkbs, rho, hulled),
                              cache.unions, unions)):
            break
        try:
            rho, r0, dilated, hulled = _clearance(base, wkbs, dcache, made, p, d_p,
                                                  rho * gamma, gamma, rho_min, p0_fraction,
                                                  margin, t_dilate, goal, float(sliver_fraction),
                                                  covers, rings)
        except RobotInCollisionError:  # no smaller clearance has an initial reference
            rho, r0, dilated, rg, projected, hulled = first
            break
        rg, projected = _goal_reference(dilated, goal, margin)
        ladder.append((rho, r0, dilated, rg, projected, hulled))
        if rho * gamma < rho_min * (1.0 - 1e-12) and separated_cached(
                dilated, r0, rg, _dilation_keys(wkbs, rho, hulled), cache.unions, unions):
            rho, r0, dilated, rg, projected, hulled = first
            break
    # the approach rule: a passage closed at the clearances above rho is approached at the
    # largest of them, to the last point of the route before it (tunnelqp.world.approach)
    seen = set(last[1]) if last and last[1] is not wkbs else None
    kept = None if seen is None else np.array([w in seen for w in wkbs], dtype=bool)
    approach, planned = None, "approach: goal ({:.4g}, {:.4g}) before a passage closed at rho"
    if approach_reach is None:
        cache.approach = None
    elif not cut and rho < first[0]:
        approach = plan_approach(cache, ladder, (rho, r0, dilated, rg, projected, hulled),
                                 goal, float(approach_reach),
                                 lambda q, h: _dilation_keys(wkbs, q, h), unions, t_start
                                 + APPROACH_SHARE * budget, margin, kept)
        if approach is not None:
            rho, r0, dilated, rg, projected, hulled = approach
    if detour_ratio is None:
        cache.detour = None
    elif approach is None:
        # the detour rule: a smaller ladder clearance when the route at this one is much
        # longer (a gap closed at rho); the lengths only before DETOUR_SHARE of the budget
        def at(level: float) -> tuple:
            q, q0, qd, qh = _clearance(base, wkbs, dcache, made, p, d_p, level, gamma, rho_min,
                                       p0_fraction, margin, t_dilate, goal,
                                       float(sliver_fraction), covers, rings)
            return (q, q0, qd, *_goal_reference(qd, goal, margin), qh)

        # routes among the obstacles that did not move since the last call (kept): a gap
        # between moving obstacles (pedestrians) is no way to plan for
        current = (rho, r0, dilated, rg, projected, hulled)
        rho, r0, dilated, rg, projected, hulled = detour_state(
            cache, current, at, p, goal, float(rho0), gamma, rho_min, float(detour_ratio),
            t_start + DETOUR_SHARE * budget, np.asarray(base, dtype=object),
            lambda q, h: _dilation_keys(wkbs, q, h), kept, float(detour_floor))
        if detour_lineup:  # the car lines up with the gap the rule opened (world/lineup.py)
            approach = plan_lineup(cache, current, (rho, r0, dilated, rg, projected, hulled),
                                   goal, lambda q, h: _dilation_keys(wkbs, q, h), unions,
                                   t_start + DETOUR_SHARE * budget, margin, kept)
            if approach is not None:
                rg, planned = approach[3], "line-up: goal ({:.4g}, {:.4g}) on a gap's axis"
    cache.unions = unions
    cache.covers = covers[1]
    keys = _dilation_keys(wkbs, rho, hulled)
    notes = []  # budget degradations of the clearance stage, for the reason
    if hulled is not None:
        notes.append(f"{int(hulled.sum())} obstacle(s) dilated by their convex hulls (budget)")
    if cut:
        notes.append("connectivity of r0 and rg not tested further (budget)")
    caches = {"dilated_keys": keys, "dilation_cache": made}
    cache.dilation = caches["dilation_cache"]
    t_rho = clock_now()
    timings = {"rho": t_rho - t_start}

    # 3. reuse
    if (previous is None or previous.waypoint == (approach is not None)) and _reuse(
            previous, dilated, rho, r0, rg, keys, cache.index):
        t_end = clock_now()
        timings.update(starify=0.0, convexify=0.0, total=t_end - t_start)
        return replace(previous, rho=rho, r0=r0, rg=rg, status=WorldStatus.REUSED,
                       reason="; ".join(["previous star world still contains the obstacles",
                                         *notes]),
                       dilated=tuple(dilated), timings=timings, goal_projected=projected,
                       over_budget=bool(notes) or timings["total"] > budget, **caches)

    # 4. star world, within (1 - FALLBACK_SHARE) of the budget; the rest is the fallback's
    remaining = (1.0 - FALLBACK_SHARE) * budget - (t_rho - t_start)
    if remaining <= 0:
        world = fallback_star_world(dilated, r0, rg, rho=rho, validated=True, keys=keys,
                                    pieces=cache.pieces, over_budget=True,
                                    deadline=t_finish,
                                    reason=f"budget ({budget * 1e3:.3g} ms) exceeded before "
                                    "cluster-and-starify")
    else:
        world = cluster_and_starify(dilated, r0, rg, epsilon=epsilon, make_convex=make_convex,
                                    previous=previous, budget=remaining, rng=rng, rho=rho,
                                    validated=True, keys=keys, cache=cache,
                                    deadline=t_finish)
    # a route world back soon after a star world, again and again: the two alternate (the
    # star world's hull closed the route's way) and the robot dithered (liveness.md, 30)
    keep = cache.keeps_route(world.status is not WorldStatus.FALLBACK, t)
    if world.status is WorldStatus.FALLBACK or keep:
        # no disjoint star world: its field may stall before rg (a corner between walls);
        # steer to the farthest point of the route to rg in F^rho that r0 sees.  A new
        # route only when the world is a fallback for want of a star world (not of time)
        # and time is left; else only the cached one (its reuse is a few segment tests).
        # The visibility polygons of unchanged obstacles come from the last call
        seen = ShrunkObstacles(dilated, rho, keys, cache.shrunk, cache.offsets,
                               cache.offset_unions)
        wp, cache.route = route_waypoint(
            dilated, r0, rg, rho, cache.route,
            search=not keep and not world.over_budget and clock_now() < t_finish, seen=seen,
            deadline=t_finish)
        if keep and wp is None:  # the route no longer applies: the star world stands
            cache.drop_route()
        cache.shrunk, cache.offsets = seen.made, seen.offset_made
        if seen.unions_made:  # the offsets' connectivity data of this step's route search
            cache.offset_unions = seen.unions_made
        if wp is not None:
            wp, _ = _goal_reference(dilated, wp, margin)  # onto F^rho, the margin inside
            world = replace(
                fallback_star_world(dilated, r0, wp, rho=rho, validated=True, keys=keys,
                                    pieces=cache.pieces, over_budget=world.over_budget,
                                    deadline=t_finish,
                                    reason=f"{ALTERNATING if keep else world.reason}; goal: "
                                    f"the route's waypoint ({wp[0]:.4g}, {wp[1]:.4g})"),
                cluster_cache=world.cluster_cache, waypoint=True)
    if approach is not None:  # the path ends at the planned goal, the robot does not
        world = replace(world, waypoint=True, reason=f"{world.reason}; {planned.format(*rg)}")
    if notes:
        world = replace(world, over_budget=True,
                        reason="; ".join(r for r in (world.reason, *notes) if r))
    cache.cluster = world.cluster_cache
    if len(cache.pieces) > 2 * len(keys):  # keep the fallback pieces of recent inputs only
        cur = set(keys)
        cache.pieces = {k: v for k, v in cache.pieces.items() if k in cur}
    timings.update(starify=world.timings.get("starify", 0.0),
                   convexify=world.timings.get("convexify", 0.0))
    timings["total"] = clock_now() - t_start
    return replace(world, timings=timings, goal_projected=projected,
                   over_budget=world.over_budget or timings["total"] > budget, **caches)

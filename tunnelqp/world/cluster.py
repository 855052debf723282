r"""Cluster-and-starify (Dahlin & Karayiannidis 2022, Algorithm 2; convexification of the tunnel
MPC paper's Algorithm 1, lines 9-11).

Clusters start as the connected components of the obstacles' intersection graph; each
cluster gets a kernel triangle inside its admissible kernel (centre by
:mod:`tunnelqp.world.centre`, side by :mod:`tunnelqp.world.side`) and becomes the star hull
of its members; intersecting star obstacles are merged and starified again until the world is
disjoint.  The per-call state lives in :class:`_Scene`; see :func:`cluster_and_starify`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import shapely

from tunnelqp.clock import now as clock_now
from tunnelqp.errors import InvalidParameterError
from tunnelqp.geometry.certain import polygons_intersect
from tunnelqp.geometry.clip import clip_halfplane, ring_kernel
from tunnelqp.geometry.hull import hull_rings
from tunnelqp.geometry.predicates import segment_distances
from tunnelqp.geometry.ringops import (
    component_labels,
    fan_radii,
    ring_box_pairs,
    rings_intersect,
    rings_near_segment,
    scene_kernels,
)
from tunnelqp.geometry.rings import (
    filled_ccw,
    polygon_parts,
    ring_arrays,
    ring_offsets,
    ring_subset,
)
from tunnelqp.validation import check_point, check_polygons
from tunnelqp.world.cache import WorldCache
from tunnelqp.world.centre import (
    MIN_ROOM_FRACTION,
    STRIP_FRACTION,
    ClearanceData,
    kernel_centre,
    select_centre,
)
from tunnelqp.world.envelope import clean_star, parts_star_union, star_union
from tunnelqp.world.fallback import fallback_star_world
from tunnelqp.world.shortcut import lone_convex_stars
from tunnelqp.world.side import SIDE_HYSTERESIS, line_side, side_detours
from tunnelqp.world.starhull import full_room, kernel_triangle, ring_star_ok
from tunnelqp.world.types import StarObstacle, StarWorld, WorldStatus
from tunnelqp.world.warmup import ensure_warm


def _intersecting_pairs(geoms: np.ndarray, fresh: np.ndarray | None = None,
                        rings: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Pairs (2, m) of distinct indices ``i < j`` whose polygons (no holes) intersect; with
    ``fresh`` (boolean mask) only the pairs with at least one fresh member.

    Bounding-box candidates (:func:`ring_box_pairs`, an STRtree's candidates), then
    :func:`rings_intersect` over the candidate pairs (the pairs of
    ``tree.query(geoms, predicate="intersects")``, plus pairs whose boundaries come within
    1e-12 of the scale).  ``rings``: the polygons' exterior rings (:func:`ring_arrays`) when
    the caller has them."""
    if rings is None:
        rings = ring_arrays(geoms)
    a, b = ring_box_pairs(rings[0], rings[1])
    if fresh is not None:
        keep = fresh[a] | fresh[b]
        a, b = a[keep], b[keep]
    if len(a) == 0:
        return np.array([a, b])
    hit = rings_intersect(rings[0], rings[1], a, b)
    return np.array([a[hit], b[hit]])


def _groups(n: int, pairs: np.ndarray) -> list[list[int]]:
    """Connected components (sorted lists, ordered by smallest index) of an edge list (2, m)."""
    if pairs.shape[1] == 0:  # disjoint: every index its own component
        return [[i] for i in range(n)]
    labels = component_labels(n, np.ascontiguousarray(pairs[0], dtype=np.int64),
                               np.ascontiguousarray(pairs[1], dtype=np.int64))
    comps: dict[int, list[int]] = {}  # label = smallest member: insertion order is sorted
    for i, lab in enumerate(labels.tolist()):
        comps.setdefault(lab, []).append(i)
    return list(comps.values())


class _Failure(Exception):
    """Internal: the star world cannot be completed; carries the fallback reason."""


@dataclass
class _Scene:
    polys: np.ndarray  # filled CCW polygons, one per part
    owner: np.ndarray  # input index of each part
    xy: np.ndarray
    offsets: np.ndarray
    convex: np.ndarray
    ext: np.ndarray  # (2, n, 2): angular extents of each part seen from r0 and from rg
    r0: np.ndarray
    rg: np.ndarray
    pts: np.ndarray  # shapely points r0, rg
    epsilon: float
    rng: np.random.Generator | None  # jitter source; None: default_rng(0), made on first use
    prev_obs: list[tuple[set[int], np.ndarray]]  # previous world's (members, xr)
    in_strip: np.ndarray | None = None  # per part: meets the strip (computed once, on demand)
    bounds: np.ndarray | None = None  # per part: (xmin, ymin, xmax, ymax), on demand
    kernels: dict = field(default_factory=dict)  # part -> kernel vertices (ring_kernel)
    X: np.ndarray = field(default_factory=lambda: np.zeros((2, 2)))  # rows r0, rg
    distinct: bool = True  # r0 != rg
    radii: tuple | None = None  # fan_radii(box, X), on demand
    seg5: np.ndarray = field(default_factory=lambda: np.zeros(5))  # r0, rg, strip half-width
    box_xy: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # box corners, CCW
    seg: shapely.Geometry | None = None  # l(r0, rg) (a point when r0 == rg), on demand
    own_parts: bool = False  # owner[i] == i for every part
    areas: np.ndarray | None = None  # per part: its area, on demand (_inherited_centre)


def _part_ring(scene: _Scene, i: int) -> np.ndarray:
    """Closed CCW exterior ring of part ``i`` (a view into the scene's flat coordinates)."""
    return scene.xy[scene.offsets[i]:scene.offsets[i + 1]]


def _part_kernel(scene: _Scene, i: int) -> np.ndarray:
    """Kernel vertices of part ``i`` (:func:`ring_kernel` of its ring), computed once."""
    kv = scene.kernels.get(i)
    if kv is None:
        kv = scene.kernels[i] = ring_kernel(_part_ring(scene, i))
    return kv


def _members(scene: _Scene, C: list[int]) -> tuple[int, ...]:
    """Sorted input indices of the parts ``C`` (the parts themselves when every input is
    one part with its own index)."""
    if scene.own_parts:
        return tuple(sorted(map(int, C)))
    return tuple(sorted({int(o) for o in scene.owner[C]}))


#: Radius, as a fraction of the kernel-triangle side epsilon, of the disc about rg that the
#: kernel search keeps out of the star hull as well (our addition; the exact admissible kernel
#: only keeps the point out, which can leave rg a centimetre from the hull and the robot
#: stalled beside its goal); dropped for a cluster that has no centre otherwise.
EXCLUSION_MARGIN = 1.0 / 3.0


def _previous_side(scene: _Scene, C: list[int]) -> int:
    """Side of l(r0, rg) of the previous reference point of the same cluster: the previous star
    obstacle sharing the most members with ``C`` (ties: the smallest symmetric difference)."""
    if not scene.prev_obs:
        return 0
    mem = set(_members(scene, C))
    best, key = None, (0, 0)
    for m, xr in scene.prev_obs:
        k = (len(mem & m), -len(mem ^ m))
        if k[0] > 0 and (best is None or k > key):
            best, key = xr, k
    return 0 if best is None else line_side(scene.r0, scene.rg, best)


def _preferred_side(scene: _Scene, C: list[int], sub_xy: np.ndarray) -> int:
    r"""Side of l(r0, rg) on which the cluster's reference point should lie (0: no preference).

    The guiding field leads a path from :math:`r^0` around a star obstacle on the side of
    :math:`l(r^0, r^g)` *opposite* to :math:`x_r`.  When the convex hull of the cluster meets
    the segment :math:`[r^0, r^g]`, the detour on each side is estimated by
    :func:`side_detours` and :math:`x_r` is put on the side opposite to the shorter one.
    Hysteresis: the side of the previous step's reference point of the same cluster is kept
    unless the other detour is shorter by more than :data:`SIDE_HYSTERESIS`.
    """
    if not scene.distinct:
        return 0
    meets, d_left, d_right = side_detours(sub_xy, scene.r0, scene.rg)
    if not meets:
        return 0
    want = -1 if d_left <= d_right else 1  # xr opposite to the shorter detour
    prev = _previous_side(scene, C)
    if prev != 0 and prev != want:
        d_kept = d_right if prev > 0 else d_left  # path around the side opposite prev
        d_other = d_left if prev > 0 else d_right
        if d_other >= (1.0 - SIDE_HYSTERESIS) * d_kept:
            want = prev
    return want


def _half_plane(scene: _Scene, side: int) -> np.ndarray:
    """The half-plane on ``side`` of l(r0, rg) minus the strip of half-width 0.1 epsilon around
    the line, as ``(qx, qy, nx, ny)``: the points p with ``n . (p - q) >= 0``."""
    r0x, r0y, rgx, rgy = scene.seg5[:4].tolist()
    dx, dy = rgx - r0x, rgy - r0y
    h = np.hypot(dx, dy)
    nx, ny = side * (-(dy / h)), side * (dx / h)
    w = STRIP_FRACTION * scene.epsilon
    return np.array([r0x + w * nx, r0y + w * ny, nx, ny])


def _inherited_centre(scene: _Scene, C: list[int], side: int) -> np.ndarray | None:
    """For a cluster without a previous centre of its own (a merge of previous clusters): the
    previous reference point of the largest previous cluster contained in it (most members,
    ties: the largest total area of the members), on the side the side rule asks for; None if
    there is none.  Searching near it keeps the world continuous when clusters merge."""
    if not scene.prev_obs:
        return None
    mem = set(_members(scene, C))
    best, key = None, None
    for m, xr in scene.prev_obs:
        if not m or not m <= mem:
            continue
        if side != 0 and line_side(scene.r0, scene.rg, xr) != side:
            continue
        if key is None or len(m) >= key[0]:
            if scene.areas is None:  # every part's area, once per call
                scene.areas = shapely.area(scene.polys)
            area = float(scene.areas[[i for i in C if scene.owner[i] in m]].sum())
            k = (len(m), area)
            if key is None or k > key:
                best, key = xr, k
    return best


def _jitter_angle(scene: _Scene) -> float:
    """A uniform angle for moving a reference point off l(r0, rg) (rare; the generator is made
    on first use, ~20 us)."""
    if scene.rng is None:
        scene.rng = np.random.default_rng(0)
    return float(scene.rng.uniform(0, 2 * math.pi))


def _common_kernel_star(scene: _Scene, C: list[int], side: int, prev_xr
                        ) -> tuple[shapely.Polygon, np.ndarray] | None:
    r"""Shortcut: the cluster's union itself, with :math:`x_r` in the common kernel of its
    parts; None when it does not apply (then the general path runs).

    If the kernel triangle :math:`K` lies in :math:`\bigcap_{i\in C}\ker O_i` then
    :math:`SH_K(\bigcup_C O_i) = \bigcup_C SH_K(O_i) = \bigcup_C O_i`, which contains neither
    :math:`r^0` nor :math:`r^g`: every such point is admissible, no admissible kernel or star
    hull is computed, and the star obstacle is the smallest possible.  Applies when no part
    meets the strip around :math:`l(r^0, r^g)` and the centre lies on the side the side rule
    asks for.  Centre: the previous one when it still has room for the full triangle, else the
    common kernel's centroid, which must leave room for a quarter of it (as
    :func:`_select_centre` accepts).  Convex parts are their own kernels; others by
    :func:`ring_kernel`.

    No polygon overlay on the usual path: the common kernel is an intersection of convex
    polygons (:func:`convex_clip`), its centroid and boundary distance are computed in
    :func:`kernel_centre`, and the union of parts that are all strictly starshaped w.r.t.
    :math:`x_r` is their radial envelope (:func:`parts_star_union`).  GEOS ``union_all`` is
    used only when that check fails.
    """
    if scene.in_strip is None:  # one test for all parts, reused by every cluster
        scene.in_strip = rings_near_segment(scene.xy, scene.offsets, *scene.seg5.tolist())
    if scene.in_strip[C].any():
        return None
    kvs = []
    for i in C:
        if scene.convex[i]:
            kvs.append(_part_ring(scene, i))
        else:
            kv = _part_kernel(scene, i)
            if len(kv) < 3:
                return None
            kvs.append(kv)
    if len(kvs) == 1:
        kxy = kvs[0]
        koff = np.array([0, len(kxy)], dtype=np.int64)
    else:
        kxy = np.concatenate(kvs)
        koff = ring_offsets([len(kv) for kv in kvs])
    d_full = full_room(scene.epsilon)
    has_prev = prev_xr is not None
    px, py = (float(prev_xr[0]), float(prev_xr[1])) if has_prev else (0.0, 0.0)
    code, cx, cy = kernel_centre(kxy, koff, px, py, has_prev, d_full)
    if code == 0:
        return None
    xr = np.asarray(prev_xr, dtype=float) if code == 1 else np.array([cx, cy])
    if side != 0 and line_side(scene.r0, scene.rg, xr) != side:
        return None
    code, ring = parts_star_union(scene.xy, scene.offsets, np.asarray(C, dtype=np.int64),
                                   float(xr[0]), float(xr[1]), scene.X)
    if len(C) == 1:  # the part is a filled CCW polygon, strictly starshaped w.r.t. xr
        return (scene.polys[C[0]], xr) if code == 1 else None
    if code == 1:  # = the union, built the cheapest way (CCW, closed, no holes)
        return shapely.from_ragged_array(shapely.GeometryType.POLYGON, ring,
                                         (np.array([0, len(ring)]), np.array([0, 1])))[0], xr
    if code == 3:  # the union meets r0 or rg
        return None
    star = clean_star(shapely.union_all(scene.polys[C]), xr)
    # starshaped w.r.t. xr, so without holes; r0/rg tested anyway (holes are filled above)
    if star is None or shapely.intersects(star, scene.pts).any():
        return None
    return star, xr


def _convex_star(scene: _Scene, i: int, side: int, prev_xr
                 ) -> tuple[shapely.Polygon, np.ndarray] | None:
    r"""Shortcut for a cluster of one convex part :math:`O` on the way from :math:`r^0` to
    :math:`r^g` (the side rule applies): :math:`O` is its own star obstacle; None when the
    shortcut does not apply (then the general path runs).

    For a kernel triangle :math:`K\subset O`, :math:`SH_K(O) = O` (every
    :math:`\mathrm{conv}(K\cup\{a\})` with :math:`a\in O` lies in the convex :math:`O`), and
    :math:`O` is strictly starshaped with respect to every interior point; :math:`O` contains
    neither :math:`r^0` nor :math:`r^g`, so every interior point of :math:`O` is admissible and
    no admissible kernel, clearance search or star hull is needed.  The reference point must
    lie on the side ``side`` of :math:`l(r^0, r^g)` off the strip, i.e. in
    :math:`O\cap H` with :math:`H` the shifted half-plane of :func:`_half_plane` (clipped to
    the scene box to make it a convex polygon): the previous centre when it has room for the
    full triangle there, else (only without a previous centre, so that a centre that no longer
    fits moves to the nearest point with room, by the general path) the area centroid of
    :math:`O\cap H` when it has room for a quarter of it (:func:`kernel_centre`).  Clusters off
    the way (``side == 0``) take :func:`_common_kernel_star`, which treats a convex part the
    same way without the half-plane.
    """
    if side == 0:
        return None
    ring = _part_ring(scene, i)
    q = _half_plane(scene, side)
    bxy = scene.box_xy
    quad = np.empty((2 * len(bxy), 2))
    m = clip_halfplane(bxy, len(bxy), quad, q[0], q[1], q[2], q[3])
    if m < 3:
        return None
    kxy = np.concatenate([ring, quad[:m]])
    koff = np.array([0, len(ring), len(ring) + m], dtype=np.int64)
    has_prev = prev_xr is not None
    px, py = (float(prev_xr[0]), float(prev_xr[1])) if has_prev else (0.0, 0.0)
    code, cx, cy = kernel_centre(kxy, koff, px, py, has_prev, full_room(scene.epsilon))
    if code == 0 or (has_prev and code != 1):
        return None
    xr = np.asarray(prev_xr, dtype=float) if code == 1 else np.array([cx, cy])
    if not ring_star_ok(ring, xr):  # the field's radial-graph predicate, as for every star
        return None
    return scene.polys[i], xr


def _starify_cluster(scene: _Scene, C: list[int], prev_xr) -> tuple[shapely.Polygon, np.ndarray]:
    """Admissible kernel, kernel triangle and star hull of one cluster (parts ``C``)."""
    Cs = np.asarray(C)
    sub_xy, sub_off = ring_subset(scene.xy, scene.offsets, Cs)
    side = _preferred_side(scene, C, sub_xy)
    quick = (_convex_star(scene, C[0], side, prev_xr) if len(C) == 1 and scene.convex[C[0]]
             else None)
    if quick is None:
        quick = _common_kernel_star(scene, C, side, prev_xr)
    if quick is not None:
        return quick
    kv = None
    single_nonconvex = len(C) == 1 and not scene.convex[C[0]]
    if single_nonconvex:
        kv = _part_kernel(scene, C[0])  # = polygon_kernel(scene.polys[C[0]]) (filled, CCW)
        if len(kv) < 3:
            kv = None
    ext = np.ascontiguousarray(scene.ext[:, Cs])
    hp = _half_plane(scene, side) if side != 0 else None
    inherit = prev_xr is None and len(C) > 1  # looked up once the admissible kernel is nonempty
    got = None
    # first with the exclusion margin, then (when that leaves no centre with room for a
    # quarter of the kernel triangle) with the exact admissible kernel
    for margin in (EXCLUSION_MARGIN * scene.epsilon, 0.0):
        if scene.radii is None:  # only the clearance search needs it (made on first use)
            (bx0, by0), (bx1, by1) = scene.box_xy[0], scene.box_xy[2]
            scene.radii = fan_radii(shapely.box(bx0, by0, bx1, by1), scene.X)
        data = ClearanceData.build(ext, scene.X, scene.radii[0], hp, scene.seg5, kv, sub_xy,
                                   sub_off, margin)
        if data is None:
            continue
        if inherit:
            prev_xr, inherit = _inherited_centre(scene, C, side), False
        res = select_centre(
            data, side=side, has_kernel=kv is not None, prev_xr=prev_xr, epsilon=scene.epsilon,
            # the centroid shortcut only for clusters off the way from r0 to rg: where the side
            # rule applies, the centre decides which way the path goes round and the search
            # places it better (with the shortcut the corridor robot arrived 1 s later)
            member_shortcut=prev_xr is None and side == 0 and not single_nonconvex,
            on_segment=lambda c, d: segment_distances(
                c.reshape(1, 2), *scene.seg5[:4].tolist())[0] <= 1e-9 * (1.0 + d),
            jitter=lambda: _jitter_angle(scene))
        if res is not None and (got is None or res[1] > got[1]):
            got = res
        if got is not None and got[1] >= MIN_ROOM_FRACTION * full_room(scene.epsilon):
            break
    if got is None:
        raise _Failure(f"no admissible kernel for cluster {list(_members(scene, C))}")
    xr, d = got
    K = kernel_triangle(xr, d, scene.epsilon)
    star = star_union(scene.polys[Cs], sub_xy, sub_off, scene.convex[Cs], K, xr)
    if star is None:
        raise _Failure(f"star hull of cluster {list(_members(scene, C))} is numerically degenerate")
    if shapely.intersects(star, scene.pts).any():
        raise _Failure(f"star hull of cluster {list(_members(scene, C))} contains r0 or rg")
    return star, xr


def _lone_convex(scene: _Scene, clusters: list[list[int]], pkeys: list, cache_in: dict,
                 prev_xr: dict) -> dict[int, tuple[shapely.Polygon, np.ndarray]]:
    """Star obstacles of the one-part convex clusters off the way (not cached), by the
    disjoint-convex shortcut (:func:`tunnelqp.world.shortcut.lone_convex_stars`): part ->
    (the part, x_r).  The same result as :func:`_starify_cluster` for those parts (the same
    kernels on the same input); the others are left to it."""
    cand = [C[0] for C in clusters if len(C) == 1 and scene.convex[C[0]]
            and (pkeys[C[0]],) not in cache_in]
    if not cand:
        return {}
    if scene.in_strip is None:
        scene.in_strip = rings_near_segment(scene.xy, scene.offsets, *scene.seg5.tolist())
    prevs = [prev_xr.get(_members(scene, [i])) for i in cand] if prev_xr else [None] * len(cand)
    has_prev = np.array([q is not None for q in prevs], dtype=bool)
    prev = np.zeros((len(cand), 2))
    for q, x in enumerate(prevs):
        if x is not None:
            prev[q] = x
    code, xr = lone_convex_stars(scene.xy, scene.offsets, np.asarray(cand, dtype=np.int64),
                                 scene.r0, scene.rg, scene.distinct, scene.in_strip, prev,
                                 has_prev, full_room(scene.epsilon), scene.X)
    out = {}
    for q, (i, c) in enumerate(zip(cand, code.tolist(), strict=True)):
        if c == 1:
            out[i] = (scene.polys[i], np.asarray(prevs[q], dtype=float))
        elif c == 2:
            out[i] = (scene.polys[i], xr[q].copy())
    return out


def _cached_star(scene: _Scene, C: list[int], entry) -> tuple[shapely.Polygon, np.ndarray] | None:
    """The previous step's star obstacle ``entry = (polygon, xr)`` of the same cluster (same
    member geometries) if it is still valid for the current r0, rg, else None.

    Valid: r0 and rg outside the polygon (the polygon is :math:`SH_K` of the members, so this is
    the kernel triangle still lying in the admissible kernel), ``xr`` outside the strip around
    l(r0, rg), and ``xr`` on the side of l(r0, rg) that :func:`_preferred_side` asks for.
    """
    star, xr = entry
    if shapely.intersects(star, scene.pts).any():
        return None
    if scene.seg is None:
        scene.seg = (shapely.linestrings(scene.X) if scene.distinct
                     else shapely.points(scene.r0))
    if shapely.distance(scene.seg, shapely.points(xr)) <= STRIP_FRACTION * scene.epsilon:
        return None
    if scene.distinct:
        sub_xy = ring_subset(scene.xy, scene.offsets, C)[0]
        side = _preferred_side(scene, C, sub_xy)
        if side != 0 and line_side(scene.r0, scene.rg, xr) != side:
            return None
    return star, xr


def _convexify(polys_out: list, pts: np.ndarray, convex: Sequence[bool] | None = None
               ) -> tuple[list, list[bool]]:
    """Convexification (Algorithm 1, lines 9-11) of disjoint star polygons ``polys_out``
    against the current (updated) polygons and the points ``pts`` (r0, rg); ``convex`` marks
    polygons known to be convex already (their hull is not computed)."""
    polys_out = list(polys_out)
    convexified = [False] * len(polys_out)
    todo = np.flatnonzero(~np.asarray(convex, dtype=bool)) if convex is not None else \
        np.arange(len(polys_out))
    if len(todo) == 0:
        return polys_out, convexified
    sp = np.array(polys_out, dtype=object)
    # bounding boxes are invariant under convexification; one star obstacle meets no other
    tree = shapely.STRtree(sp) if len(sp) > 1 else None
    # all hulls in one kernel (GEOS's vertices and start); GEOS only for degenerate rings
    plain = (shapely.get_type_id(sp) == 3).all() and not shapely.get_num_interior_rings(sp).any()
    rings = ring_arrays(sp, plain=True) if plain else None
    hxy, hoff, hok = hull_rings(*(ring_arrays(sp[todo]) if rings is None
                                  else ring_subset(*rings, todo)))
    hulls = np.empty(len(sp), dtype=object)
    hulls[todo] = shapely.from_ragged_array(shapely.GeometryType.POLYGON, hxy,
                                            (hoff, np.arange(len(hoff), dtype=np.int64)))
    if not hok.all():
        bad = todo[~hok]
        hulls[bad] = shapely.orient_polygons(shapely.convex_hull(sp[bad]))
        rings = None  # (GEOS's hulls: the pairs by GEOS too)
    pos = np.zeros(len(sp), dtype=np.int64)
    pos[todo] = np.arange(len(todo))
    ht = hulls[todo]  # hull pos[k] of the layout (hxy, hoff) bounds hulls[k]

    def meets(A, B, hull_b):
        """``shapely.intersects(hulls[A], (hulls if hull_b else sp)[B])``."""
        if rings is None:
            return shapely.intersects(hulls[A], (hulls if hull_b else sp)[B])
        if hull_b:
            return polygons_intersect(ht, ht, (hxy, hoff), (hxy, hoff), pos[A], pos[B])
        return polygons_intersect(ht, sp, (hxy, hoff), rings, pos[A], B)

    grow = todo[shapely.area(ht) > shapely.area(sp[todo]) * (1 + 1e-12)]
    if len(grow):
        grow = grow[~shapely.intersects(hulls[grow][:, None], pts[None, :]).any(axis=1)]
    if not len(grow):
        return polys_out, convexified
    # Hull k is taken (in increasing k) when it meets no other current polygon: the star
    # obstacle j, or hull j when j < k was taken.  Every test at once: hull k against star j
    # for the box candidates j, and against hull j for the candidates j < k that may grow
    # (a hull meeting star j meets hull j, which contains it).
    if tree is not None:
        a, b = tree.query(hulls[grow])
        a = grow[a]
        other = b != a
        a, b = a[other], b[other]
    else:
        a = b = np.zeros(0, dtype=np.int64)
    blocked = np.zeros(len(sp), dtype=bool)
    if len(a):
        meet = meets(a, b, False)
        blocked[a[meet]] = True
        may = np.zeros(len(sp), dtype=bool)
        may[grow] = True
        later = ~meet & may[b] & (b < a) & ~blocked[a]
        ha, hb = a[later], b[later]
        hull_meet = meets(ha, hb, True) if len(ha) else np.zeros(0, dtype=bool)
        pending: dict[int, list[int]] = {}
        for i, j in zip(ha[hull_meet].tolist(), hb[hull_meet].tolist(), strict=True):
            pending.setdefault(i, []).append(j)
    else:
        pending = {}
    for k in grow.tolist():
        if blocked[k] or any(convexified[j] for j in pending.get(k, ())):
            continue
        polys_out[k] = hulls[k]
        convexified[k] = True
    return polys_out, convexified


def cluster_and_starify(polygons, r0, rg, *, epsilon: float = 0.3, make_convex: bool = True,
                        previous: StarWorld | None = None, budget: float = 0.02,
                        rng: np.random.Generator | None = None, rho: float = 0.0,
                        owners: Sequence[int] | None = None, validated: bool = False,
                        keys: Sequence | None = None,
                        cache: WorldCache | None = None,
                        deadline: float | None = None) -> StarWorld:
    r"""Disjoint star world containing ``polygons`` with ``r0`` and ``rg`` free (star-worlds
    algorithm, Dahlin & Karayiannidis 2022, Algorithm 2; convexification of Algorithm 1).

    1. Clusters start as the connected components of the intersection graph (STRtree).
    2. For every changed cluster :math:`C`: admissible kernel
       :math:`AK_C = \mathrm{box}\setminus\bigcup_{i\in C,\,x\in\{r^0,r^g\}} C_x(O_i)`
       (empty: failure); kernel centre (:func:`tunnelqp.centre.select_centre`: clearance
       functions and branch and bound in numba, no overlay) of largest clearance in, in order
       of preference, :math:`AK_C\cap\ker O_i` (single non-convex obstacle), the largest piece
       :math:`AK_C\cap O_i`, :math:`AK_C`, each minus a strip around :math:`l(r^0,r^g)`; the
       previous centre of the same cluster (same members) is kept when it still fits, else
       the admissible point nearest it with room for the full triangle; a cluster that merges
       previous clusters starts from the centre of the largest of them on the preferred side
       (our addition: the world stays continuous when clusters merge); the disc of radius
       :data:`EXCLUSION_MARGIN` :math:`\varepsilon` about :math:`r^g` is kept out of the hull
       when possible (our addition); kernel triangle :math:`K` with side
       :math:`\min(\varepsilon, 0.9\sqrt3 d)`; star obstacle :math:`SH_K(\bigcup_C O_i)` with
       reference point :math:`x_r` = the triangle's centre (interior of the kernel: strictly
       starshaped).
       **Side rule (our addition to the paper's algorithm).**  The guiding field leads a path
       from :math:`r^0` around a star obstacle on the side of :math:`l(r^0, r^g)` opposite to
       :math:`x_r`, so the side of :math:`x_r` decides the route.  When the convex hull
       :math:`H` of a cluster meets the segment :math:`[r^0, r^g]` (or contains :math:`r^0`),
       the detour on each side :math:`s` is estimated as
       :math:`\mathrm{per}(\mathrm{conv}(\{r^0,r^g\}\cup(H\cap\Pi_s)))-\lVert r^g-r^0\rVert`
       and the centre is first searched in the above sets intersected with the half-plane
       *opposite* to the shorter detour (minus the strip); only if that is empty, on either side.
       Hysteresis: the side of the previous step's :math:`x_r` of the same cluster (most shared
       members) is kept unless the other detour is shorter by more than
       :data:`SIDE_HYSTERESIS` (15 %); and when the previous centre (same members) no longer
       fits, the admissible point nearest to it with room for the full triangle is taken, so the
       world does not jump.
    3. Clusters whose star obstacles intersect are merged (STRtree + union-find); repeat until
       none intersect (at most n - 1 merges).
    4. Convexification: each star obstacle is replaced by its convex hull when the hull contains
       neither :math:`r^0` nor :math:`r^g` and meets no other (current, updated) star obstacle.

    On failure (no admissible kernel, degenerate hull) or when ``budget`` seconds are exceeded
    the result is :func:`fallback_star_world` with ``status == "fallback"`` and the reason.
    Anytime: the budget is checked after every cluster and every merge round (a fallback with
    ``over_budget``); a world complete after the budget skips the convexification, which only
    enlarges a valid world (``over_budget``, the reason says so).

    Reuse across steps: every cluster star obstacle computed here is stored in
    ``cluster_cache`` under the sorted keys of its member parts (WKB of the input polygon, or
    the key ``modify_workspace`` passes, and the part number).  With ``previous``, a cluster
    whose key is in ``previous.cluster_cache`` (same members, same member geometries, hence same
    rho) keeps that star obstacle without computing its admissible kernel or star hull when it
    is still valid: :math:`r^0, r^g\notin SH_K` (equivalently, :math:`K` is still inside the
    admissible kernel, since :math:`x\in SH_K(O)` iff some :math:`k\in\mathrm{conv}K` has
    :math:`x\in SH_{\{k\}}(O)`), :math:`x_r` is off the strip around :math:`l(r^0, r^g)`,
    and :math:`x_r` is on the side the side rule asks for.  Clusters computed before a budget
    overrun are cached as well, so a fallback step still makes progress for the next one.

    Parameters
    ----------
    polygons : sequence of shapely.Polygon or MultiPolygon
        The (rho-dilated) obstacles :math:`O^\rho`; not modified.
    r0, rg : array_like, shape (2,)
        Exclusion points, outside every polygon.
    epsilon : float
        Kernel-triangle side :math:`\varepsilon_K`.
    make_convex : bool
        Apply the convexification step.
    previous : StarWorld, optional
        Previous star world; its reference points are reused for clusters with the same members.
    budget : float
        Time budget in seconds.
    rng : numpy.random.Generator, optional
        Source of the (rare) jitter; default ``default_rng(0)``: deterministic.
    rho : float
        Recorded in the result.
    owners : sequence of int, optional
        Input index of each polygon, for ``members`` (default: its position).
    validated : bool
        ``polygons`` is an object array that :func:`tunnelqp.validation.check_polygons`
        returned (the caller validated it): skip the validation.
    keys : sequence, optional
        One exact identity key per polygon (default: its WKB), the basis of the cluster keys.
    cache : WorldCache, optional
        The caller's cross-step cache: its ``cluster`` entries stand for ``previous``'s
        (default: ``previous.cluster_cache``); the result's ``cluster_cache`` is their new
        content.  A fallback takes and adds its pieces from ``cache.pieces``.
    deadline : float, optional
        ``tunnelqp.clock.now()`` value by which a fallback must be built (its ``deadline``);
        default: the start of this call plus ``budget``.

    Returns
    -------
    StarWorld
        ``status`` ``"complete"`` or ``"fallback"``; ``timings`` has ``starify`` and ``convexify``.
    """
    ensure_warm()  # compile/load the kernels once per process, outside the budget
    t0 = clock_now()
    if not (math.isfinite(epsilon) and epsilon > 0):
        raise InvalidParameterError(f"epsilon must be finite and > 0, got {epsilon!r}")
    if not (budget > 0):
        raise InvalidParameterError(f"budget must be > 0 seconds, got {budget!r}")
    if validated:
        arr = np.asarray(polygons, dtype=object)
    else:
        arr = check_polygons(polygons)
    r0 = check_point(r0, "r0")
    rg = check_point(rg, "rg")
    own_in = np.arange(len(arr)) if owners is None else np.asarray(owners, dtype=int)
    if len(arr) == 0:
        return StarWorld((), float(rho), r0, rg, WorldStatus.COMPLETE, "", (),
                         {"starify": clock_now() - t0, "convexify": 0.0})
    parts, pidx = polygon_parts(arr)
    no_holes = not shapely.get_num_interior_rings(parts).any()
    polys = shapely.orient_polygons(parts) if no_holes else filled_ccw(parts)
    pts = shapely.points([r0, rg])
    # the filled parts contain the parts: test those first, the parts only when one is hit
    enclosed = shapely.intersects(polys[:, None], pts[None, :]).any(axis=1)
    hit = (enclosed if no_holes or not enclosed.any()
           else shapely.intersects(parts[:, None], pts[None, :]).any(axis=1))
    if hit.any():
        i = int(own_in[pidx[np.flatnonzero(hit)[0]]])
        raise InvalidParameterError(f"r0 or rg lies inside obstacle {i}")
    xy, off = ring_arrays(polys, plain=True)  # every part a Polygon, its holes filled
    r0x, r0y, rgx, rgy = float(r0[0]), float(r0[1]), float(rg[0]), float(rg[1])
    convex, ext_r, bnd = scene_kernels(xy, off, r0x, r0y, rgx, rgy)
    lo_x, lo_y = min(bnd[0], r0x, rgx), min(bnd[1], r0y, rgy)
    hi_x, hi_y = max(bnd[2], r0x, rgx), max(bnd[3], r0y, rgy)
    ext = max(hi_x - lo_x, hi_y - lo_y) + 1.0
    bx0, by0, bx1, by1 = lo_x - 2 * ext, lo_y - 2 * ext, hi_x + 2 * ext, hi_y + 2 * ext
    distinct = r0x != rgx or r0y != rgy
    scene = _Scene(polys, own_in[pidx], xy, off, convex, ext_r, r0, rg, pts, float(epsilon),
                   rng, [], X=np.array([r0, rg]), distinct=distinct,
                   seg5=np.array([r0x, r0y, rgx, rgy, STRIP_FRACTION * epsilon]),
                   box_xy=np.array([[bx0, by0], [bx1, by0], [bx1, by1], [bx0, by1]]),
                   own_parts=owners is None and len(parts) == len(arr))
    prev_xr: dict[tuple[int, ...], np.ndarray] = {}
    if previous is not None:
        for o in previous.obstacles:
            prev_xr.setdefault(tuple(o.members), np.asarray(o.xr, dtype=float))
            scene.prev_obs.append((set(o.members), np.asarray(o.xr, dtype=float)))

    keys = list(shapely.to_wkb(arr)) if keys is None else list(keys)
    if len(keys) != len(arr):
        raise InvalidParameterError(f"{len(keys)} keys for {len(arr)} polygons")
    if len(pidx) == len(arr):  # every polygon one part: part 0 of its own
        pkeys = [(k, 0) for k in keys]
    else:
        part_no = np.arange(len(pidx)) - np.searchsorted(pidx, pidx)
        pkeys = [(keys[i], int(j)) for i, j in zip(pidx.tolist(), part_no.tolist(),
                                                    strict=True)]
    cache_in = ({} if previous is None
                else previous.cluster_cache if cache is None else cache.cluster)
    cache_out: dict = {}

    def fallback(reason: str, over_budget: bool = False) -> StarWorld:
        fb = fallback_star_world(arr, r0, rg, rho=rho, reason=reason, owners=own_in,
                                 validated=True, keys=keys,
                                 pieces=None if cache is None else cache.pieces,
                                 over_budget=over_budget,
                                 deadline=t0 + budget if deadline is None else deadline)
        return replace(fb, timings={"starify": clock_now() - t0, "convexify": 0.0},
                       cluster_cache=cache_out)

    if enclosed.any():
        i = int(own_in[pidx[np.flatnonzero(enclosed)[0]]])
        return fallback(f"no admissible kernel for cluster [{i}]: it encloses r0 or rg")
    clusters = _groups(len(polys), _intersecting_pairs(polys, rings=(xy, off)))
    stars: list[tuple[shapely.Polygon, np.ndarray] | None] = [None] * len(clusters)
    lone = _lone_convex(scene, clusters, pkeys, cache_in, prev_xr)
    try:
        while True:
            # star obstacles computed in this round; the others were kept unchanged from the
            # previous round, where every pair of them was tested (disjoint)
            fresh = [st is None for st in stars]
            for k, C in enumerate(clusters):
                if stars[k] is None:
                    ck = tuple(sorted(pkeys[i] for i in C))
                    hit = cache_in.get(ck)
                    st = None if hit is None else _cached_star(scene, C, hit)
                    if st is None and len(C) == 1:
                        st = lone.get(C[0])
                    if st is None:
                        st = _starify_cluster(scene, C, prev_xr.get(_members(scene, C)))
                    stars[k] = st
                    cache_out[ck] = st
                    if clock_now() - t0 > budget:
                        return fallback(f"budget ({budget * 1e3:.3g} ms) exceeded in "
                                        "cluster-and-starify", True)
            if len(stars) == 1:  # one star obstacle: nothing to merge
                break
            # a fresh star obstacle that is its cluster's single part itself (a convex part or
            # a starshaped one) did not grow: it meets no other part (clusters are connected
            # components), so only pairs with a grown one need a test
            grown = np.array([f and (len(C) > 1 or st[0] is not scene.polys[C[0]])
                              for f, C, st in zip(fresh, clusters, stars, strict=True)],
                             dtype=bool)
            if not grown.any():
                break
            sp = np.array([s[0] for s in stars], dtype=object)
            pairs = _intersecting_pairs(sp, grown)
            if clock_now() - t0 > budget:
                return fallback(f"budget ({budget * 1e3:.3g} ms) exceeded in "
                                "cluster-and-starify (merging)", True)
            if pairs.shape[1] == 0:
                break
            groups = _groups(len(clusters), pairs)
            new_clusters, new_stars = [], []
            for g in groups:
                new_clusters.append(sorted(i for k in g for i in clusters[k]))
                new_stars.append(stars[g[0]] if len(g) == 1 else None)
            clusters, stars = new_clusters, new_stars
    except _Failure as exc:
        return fallback(str(exc))
    t1 = clock_now()
    polys_out = [s[0] for s in stars]
    convexified = [False] * len(polys_out)
    # the convexification only enlarges a valid disjoint star world: skipped when over budget
    skip_convex = make_convex and t1 - t0 > budget
    if make_convex and not skip_convex:
        # a one-part convex cluster kept as its own star obstacle is convex already
        known = [len(C) == 1 and bool(scene.convex[C[0]]) and P is scene.polys[C[0]]
                 for P, C in zip(polys_out, clusters, strict=True)]
        if not all(known):
            polys_out, convexified = _convexify(polys_out, pts, known)
    obstacles = tuple(
        StarObstacle(P, s[1], _members(scene, C), cv)
        for P, s, C, cv in zip(polys_out, stars, clusters, convexified, strict=True))
    t2 = clock_now()
    reason = on_segment_reason(obstacles, r0, rg)
    if skip_convex:
        reason = "; ".join(r for r in (reason, f"budget ({budget * 1e3:.3g} ms) exceeded: "
                                       "convexification skipped") if r)
    return StarWorld(obstacles, float(rho), r0, rg, WorldStatus.COMPLETE, reason, tuple(arr),
                     {"starify": t1 - t0, "convexify": t2 - t1}, cluster_cache=cache_out,
                     over_budget=skip_convex)


def on_segment_reason(obstacles: tuple[StarObstacle, ...], r0: np.ndarray, rg: np.ndarray) -> str:
    """Say so when a reference point lies on the segment l(r0, rg) (the centre search's last
    resort allows it): the star world is still valid and disjoint, but the field's convergence
    condition (no x_r on l(r0, rg)) does not hold."""
    if not obstacles:
        return ""
    d = segment_distances(np.array([o.xr for o in obstacles], dtype=float),
                              float(r0[0]), float(r0[1]), float(rg[0]), float(rg[1]))
    near = d <= 1e-9 * max(1.0, abs(float(r0[0])), abs(float(r0[1])))
    if not near.any():
        return ""
    on = np.flatnonzero(near)
    return (f"reference point of obstacle(s) {on.tolist()} on l(r0, rg): convergence to rg "
            f"is not guaranteed")

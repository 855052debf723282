r"""Routes in :math:`\mathcal F^\rho`: is the goal reachable at this clearance, and which way.

Two questions the paper's Algorithm 1 does not ask, both about the free set
:math:`\mathcal F^\rho` (the plane minus the :math:`\rho`-dilated obstacles):

1. **Connectivity** (:func:`separated`).  The clearance :math:`\rho` is reduced only while the
   initial reference set is empty, i.e. only near the robot.  A doorway or gap narrower than
   :math:`2\rho` (after the robot-radius dilation) is closed in :math:`\mathcal F^\rho`, so
   :math:`r^0` and :math:`r^g` can lie in different components: no path in any
   :math:`\mathcal F^\star \subset \mathcal F^\rho` joins them, and the guiding field leads the
   robot to the point nearest the goal in its own component, where it stands for good.  The
   free components are the faces of the union :math:`U` of the dilated obstacles: the
   unbounded one and one per hole of a part of :math:`U` (a hole may contain further parts
   with holes).  Two free points lie in the same face iff every hole contains both or
   neither, so the test is one union and two point-in-polygon tests per hole.  Only the
   union of the obstacles that can enclose either point is formed
   (:func:`enclosing_members`): by Janiszewski's theorem, if neither of two compact sets
   with a connected (e.g. empty) intersection separates two points, their union does not; the
   components of the intersection graph are pairwise disjoint, so the union separates
   :math:`r^0` from :math:`r^g` iff the union of the components that do separate them does,
   and a component can only do so when its bounding box contains one of the points (its
   holes lie inside it).  In a dense scene that is a few of the obstacles, not all of them.
   Nor can a component of hole-free convex polygons whose intersection graph is a tree (a
   moving circle bridging two walls): a leaf :math:`X` meets the union :math:`U'` of the
   others only in :math:`X\cap Y` for its one neighbour :math:`Y`, which is convex, hence
   connected; neither :math:`X` (compact, convex) nor, by induction, :math:`U'` separates
   two points, so by Janiszewski's theorem :math:`X\cup U'` does not either.  Convexity is
   decided exactly on the float coordinates
   (:func:`tunnelqp.geometry.ringops.certainly_convex`); a polygon it cannot certify counts
   as concave.  Such components need no union.
2. **Waypoint** (:func:`route_waypoint`).  When no disjoint star world exists (a building's
   walls join into one cluster around the robot: no admissible kernel), the fallback world's
   pieces intersect and the field can converge to a point other than :math:`r^g` (a concave
   corner between two walls, the goal behind it).  The shortest path from :math:`r^0` to
   :math:`r^g` in :math:`\mathcal F^\rho` (:func:`tunnelqp.geometry.visibility.shortest_path`
   among the obstacles dilated by a further fraction of :math:`\rho`, :data:`ROUTE_OFFSETS`,
   so that its corners keep clearance from :math:`\mathcal O^\rho`) gives a waypoint: the
   farthest point of that route seen from :math:`r^0` along a straight segment in
   :math:`\mathcal F^\rho`.
   With the waypoint as the field's goal the straight attractor :math:`f_a` never points
   into a wall; the robot sees the next stretch of the route as it rounds each corner.

Neither changes the safety argument: the waypoint is a point of :math:`\mathcal F^\rho` and the
world is the same :math:`\mathcal F^\star = \mathcal F^\rho` fallback, only its goal differs.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely

from tunnelqp.clock import now as clock_now
from tunnelqp.compilecache import kernel
from tunnelqp.geometry.certain import loop_boxes, polygons_intersect, polyline_verdict
from tunnelqp.geometry.ringops import certainly_convex, component_summary, ring_box_pairs
from tunnelqp.geometry.rings import ring_arrays
from tunnelqp.geometry.visibility import shortest_path

__all__ = ["LOCAL_UNION", "ROUTE_OFFSETS", "SIMPLIFY_FRACTION", "STUB_FRACTION",
           "VISIBILITY_TOLERANCE", "WAYPOINT_BISECTIONS", "Enclosures", "ShrunkObstacles",
           "bisect_seen", "enclosing_members", "end_distances", "face_holes", "face_split",
           "joined_near", "moved_apart", "route_waypoint", "separated", "separated_cached",
           "unbounded_face"]

#: Extra dilations of the obstacles for the route, as fractions of rho (at most half their
#: distance from r0 and rg, so neither is covered), tried in turn until a route exists: the
#: route's corners then keep clearance from O^rho and the segment to the waypoint bends round
#: the corner; a gap that the offset closes is routed with a smaller one.
ROUTE_OFFSETS = (0.5, 0.1, 0.0)
#: Simplification tolerance of the route's obstacles, as a fraction of rho (they are then
#: dilated by it again, so they still contain the rho-dilated obstacles).
SIMPLIFY_FRACTION = 0.1
#: A segment "sees" a point when it misses the rho-dilated obstacles shrunk by this fraction
#: of rho: grazing a corner by less is left to the field (it bends the path round it).
VISIBILITY_TOLERANCE = 0.25
#: Bisection steps for the farthest visible point on the first hidden leg of the route.
WAYPOINT_BISECTIONS = 12
#: A kept route whose waypoint lies on its first leg short of this fraction of the way to the
#: leg's (hidden) corner is searched again (:func:`route_waypoint`, the stub rule).
STUB_FRACTION = 0.5
#: Members of a component of the connectivity test (:func:`separated_cached`) up to which it is
#: united once its free rays have decided at one call (its faces are then cached, two
#: point-in-hole tests per step); a larger component is decided by rays, carried answers and
#: local tests while they can, since its union costs milliseconds (about 10 ms for the ~90
#: members of a dense 100-obstacle scene).
LOCAL_UNION = 24


@dataclass(frozen=True)
class Enclosures:
    """The components of the intersection graph of a set of obstacles that can enclose a free
    region, with their bounding boxes: what :func:`enclosing_members` needs of the obstacles,
    independent of the two points (so a caller keeps it while the obstacles are unchanged).

    A component can enclose a region (``closed``) when a member has holes, or when it has two
    or more members and is not a tree of convex polygons (a cycle in its graph or a concave
    member; module docstring, 1)."""

    comp: np.ndarray    # (n,) component of each obstacle
    lo: np.ndarray      # (m, 2) lower corner of each component's bounding box
    hi: np.ndarray      # (m, 2) upper corner
    closed: np.ndarray  # (m,) whether the component can enclose anything
    box: np.ndarray     # (n, 4) bounding box of each obstacle (shapely.bounds)
    polys: np.ndarray   # the obstacles, in their order

    @cached_property
    def tree(self) -> shapely.STRtree:
        """STRtree of the obstacles (made on first use: the cold call's test needs none)."""
        return shapely.STRtree(self.polys)

    def meets(self, dilated: np.ndarray, geom: shapely.Geometry, members: np.ndarray) -> bool:
        """Whether ``geom`` meets one of ``dilated[members]`` (``members`` a boolean mask over
        ``dilated``, the obstacles these enclosures are of): GEOS's exact ``intersects`` with
        the members whose bounding box meets ``geom``'s (the tree's candidates); a polygon
        whose box misses it cannot meet it, so the answer is that of
        ``shapely.intersects(dilated[members], geom).any()``."""
        cand = self.tree.query(geom)
        cand = cand[members[cand]]
        return bool(len(cand)) and bool(shapely.intersects(dilated[cand], geom).any())

    @classmethod
    def of(cls, dilated: np.ndarray) -> Enclosures:
        n = len(dilated)
        box = shapely.bounds(dilated).reshape(n, 4)
        holes = shapely.get_num_interior_rings(dilated) > 0
        # the pairs i < j of ``STRtree.query(dilated, predicate="intersects")`` in any order
        # (hole-free: a sweep's box pairs, certain answers before GEOS's, the same booleans)
        if not holes.any() and (shapely.get_type_id(dilated) == 3).all():
            rings = ring_arrays(dilated, plain=True)
            i, j = ring_box_pairs(*rings)
            meet = polygons_intersect(dilated, dilated, rings, rings, i, j)
        else:
            i, j = shapely.STRtree(dilated).query(dilated)
            i, j = i[i < j], j[i < j]
            meet = shapely.intersects(dilated[i], dilated[j])
        i, j = i[meet], j[meet]
        if not len(i):  # every obstacle alone: only one with holes encloses anything
            return cls(np.arange(n), box[:, :2], box[:, 2:], holes, box, dilated)
        comp, lo, hi, size, edges, has_holes = component_summary(
            n, np.ascontiguousarray(i, dtype=np.int64), np.ascontiguousarray(j, dtype=np.int64),
            box, holes)
        m = len(size)
        tree = (size >= 2) & ~has_holes & (edges == size - 1)
        closed = (size >= 2) | has_holes
        if tree.any():  # a tree of convex polygons encloses nothing
            idx = np.flatnonzero(tree[comp])
            convex = shapely.get_type_id(dilated[idx]) == 3
            if convex.any():
                convex[convex] = certainly_convex(*ring_arrays(dilated[idx[convex]]))
            concave = np.zeros(m, dtype=bool)
            np.logical_or.at(concave, comp[idx], ~convex)
            closed &= ~(tree & ~concave)
        return cls(comp, lo, hi, closed, box, dilated)


def enclosing_members(dilated: np.ndarray, a: np.ndarray, b: np.ndarray,
                      enclosures: Enclosures | None = None) -> np.ndarray:
    """Indices of the obstacles of ``dilated`` whose union separates the free points ``a`` and
    ``b`` iff all of them do (module docstring, 1): the members of every component that can
    enclose a region (:class:`Enclosures`) and whose bounding box contains ``a`` or ``b``.
    ``enclosures``: :meth:`Enclosures.of` of ``dilated``, when the caller has it."""
    e = Enclosures.of(dilated) if enclosures is None else enclosures
    if not e.closed.any():
        return np.zeros(0, dtype=np.int64)
    inside = np.zeros(len(e.closed), dtype=bool)
    for q in (np.asarray(a, dtype=float), np.asarray(b, dtype=float)):
        inside |= np.all((e.lo <= q) & (q <= e.hi), axis=1)
    return np.flatnonzero((e.closed & inside)[e.comp])


def unbounded_face(polys: np.ndarray, q: np.ndarray, enclosures: Enclosures | None = None,
                   members: np.ndarray | None = None) -> bool:
    """True when the free point ``q`` certainly lies in the unbounded face of the complement
    of the union of ``polys``: an axis-parallel ray from ``q`` misses every polygon (GEOS's
    exact ``intersects``; the rays towards the nearest sides of their bounding box first, and
    a point outside that box needs no test).  False: not decided (a union must tell).
    ``enclosures`` (:meth:`Enclosures.of` ``polys``) and ``members`` (a boolean mask): the
    same question about ``polys[members]`` only, their boxes and the tree's candidates taken
    from ``enclosures`` (:meth:`Enclosures.meets`), so that a ray is tested against the few
    members near it.

    The ray joins ``q`` to the outside of the box without meeting the union, and the
    complement of the box lies in the unbounded face."""
    if enclosures is None:
        box = shapely.bounds(polys)

        def meets(ray):
            return shapely.intersects(polys, ray).any()
    else:
        box = enclosures.box[members]

        def meets(ray):
            return enclosures.meets(polys, ray, members)
    lo, hi = box[:, :2].min(axis=0), box[:, 2:].max(axis=0)
    x, y = float(q[0]), float(q[1])
    reach = [(x - lo[0], -1.0, 0.0), (hi[0] - x, 1.0, 0.0), (y - lo[1], 0.0, -1.0),
             (hi[1] - y, 0.0, 1.0)]
    reach.sort()
    if reach[0][0] < 0.0:  # outside the box
        return True
    for d, dx, dy in reach:
        ln = d + 1.0 + abs(d)
        ray = shapely.linestrings([(x, y), (x + dx * ln, y + dy * ln)])
        if not meets(ray):
            return True
    return False


def joined_near(dilated: np.ndarray, a: np.ndarray, b: np.ndarray, enclosures: Enclosures,
                members: np.ndarray) -> bool:
    """True when the free points ``a`` and ``b`` certainly lie in the same face of the
    complement of the union of ``dilated[members]`` (a boolean mask; ``enclosures`` of
    ``dilated``): both lie in one part of the box about them (padded by half their distance)
    minus the members that meet it.  A path in that part avoids every member (those that
    miss the box too), so they are joined; False: not decided.  The union is of the few
    members near the two points: a local test where the segment between them grazes an
    obstacle (a robot's :math:`r^0` sliding along a boundary)."""
    d = float(np.hypot(*(b - a)))
    if d == 0.0:
        return False
    lo, hi = np.minimum(a, b) - 0.5 * d, np.maximum(a, b) + 0.5 * d
    box = shapely.box(lo[0], lo[1], hi[0], hi[1])
    cand = enclosures.tree.query(box)
    cand = cand[members[cand]]
    free = shapely.difference(box, shapely.union_all(dilated[cand])) if len(cand) else box
    for part in shapely.get_parts(free):
        if (shapely.intersects_xy(part, float(a[0]), float(a[1]))
                and shapely.intersects_xy(part, float(b[0]), float(b[1]))):
            return True
    return False


def face_holes(union: shapely.Geometry) -> np.ndarray:
    """The holes of every part of ``union`` as prepared polygons: the bounded free faces."""
    holes = np.array([shapely.Polygon(ring) for part in shapely.get_parts(union)
                      if isinstance(part, shapely.Polygon) for ring in part.interiors],
                     dtype=object)
    shapely.prepare(holes)
    return holes


def separated(dilated: np.ndarray, a: np.ndarray, b: np.ndarray,
              holes: np.ndarray | None = None) -> bool:
    """True when the free points ``a`` and ``b`` lie in different components of the
    complement of the union of ``dilated`` (module docstring, 1).  ``holes``:
    :func:`face_holes` of the union of ``dilated[enclosing_members(dilated, a, b)]`` (or of
    more of them), when the caller has it."""
    if len(dilated) == 0:
        return False
    if holes is None:
        idx = enclosing_members(dilated, a, b)
        if len(idx) == 0:
            return False
        holes = face_holes(shapely.union_all(dilated[idx]))
    if not len(holes):
        return False
    ina = shapely.contains_xy(holes, a[0], a[1])
    inb = shapely.contains_xy(holes, b[0], b[1])
    return bool(np.any(ina != inb))


def separated_cached(dilated: np.ndarray, r0: np.ndarray, rg: np.ndarray, keys: tuple,
               old: dict, new: dict) -> bool:
    """:func:`separated` with what depends only on the obstacles taken
    from ``old`` (the previous call's, by the keys of the obstacles) when they are unchanged:
    their :class:`Enclosures`, and the free faces of the union of the
    ones that can enclose ``r0`` or ``rg``; ``new`` collects this call's.

    When an obstacle is new since the last call (its graph not cached): no graph when both
    points lie in the unbounded face of all of them (as below; the graph is built at the next
    call with the same obstacles, so that a static scene pays for the rays once).
    When the faces of those members are not cached (new members: a pedestrian among walls, or
    a robot whose r0 entered the box of another component): no union when the segment
    :math:`[r^0, r^g]` misses them all (a path in the complement: the same face; exact) or
    when both points lie in the unbounded face (:func:`unbounded_face`:
    a ray from each misses them all; exact), both tested against the members near the
    segment or ray only (the graph's tree, :meth:`Enclosures.meets`);
    else the union of the members that are unchanged since the last step (their keys met at
    any of its calls: the clearance search descends through several clearances per step;
    cached) is united with the new ones only, and its faces are cached; before that, the new
    ones are tested against the cached union's own faces (:func:`moved_apart`: a pedestrian
    leaning on a building's walls is decided without the union with them).  (A union of the
    ~90 members of a dense scene costs ~10 ms; forming it only when the rays cannot decide
    removes it from the steps where the robot's r0 enters another component's box.)"""
    if not len(dilated):
        return False
    graph = ("enclosures", *keys)
    enc = new.get(graph, old.get(graph))
    seen = old.get(("keys",), ())
    new[("keys",)] = set(keys)
    # every key of the last step's calls (their clearances): the members whose union with
    # the same keys may be cached, whatever clearance the previous call was at
    recent = old.get(("step keys",), frozenset())
    new.setdefault(("step keys",), set()).update(keys)
    if enc is None:
        if (graph not in new and not all(k in seen for k in keys)
                and not _enclosed((r0, rg), keys, old)
                and unbounded_face(dilated, r0) and unbounded_face(dilated, rg)):
            return False  # an obstacle new since the last call, and both points outside
        enc = Enclosures.of(dilated)
    new[graph] = enc
    touch = enclosing_members(dilated, r0, rg, enc).tolist()
    members: dict[int, list[int]] = {}  # the touched components
    for i, c in zip(touch, enc.comp[touch].tolist(), strict=True):
        members.setdefault(c, []).append(i)
    slot = ("last", keys[0][1])  # the last points joined at this clearance
    last = new.get(slot, old.get(slot))
    done = last[2] if last is not None else frozenset()
    todo: list[list[int]] = []
    known: list[list[int]] = []
    large = []  # the large components, each as the keys of its members (the same keys: the
    # same polygons, whatever the graph of the other obstacles)
    for m in members.values():
        sub = ("members", *(keys[i] for i in m))
        holes = new.get(sub, old.get(sub))
        if len(m) > LOCAL_UNION:
            ks = frozenset(sub[1:])
            large.append(ks)
        if holes is not None:  # the component's faces are cached: point-in-hole tests
            new[sub] = holes
            if separated(dilated, r0, rg, holes=holes):
                return True
        elif len(m) > LOCAL_UNION and ks in done:
            known.append(m)
        else:
            todo.append(m)
    if known:
        # the large components that did not separate the last points (at this clearance)
        # do not separate these when each point is joined to its predecessor in their
        # complement (a segment that misses them, else a path near both points,
        # joined_near); else they are tested as the others
        a, b, _done = last
        mask = np.zeros(len(dilated), dtype=bool)
        mask[[i for m in known for i in m]] = True
        if not all(not enc.meets(dilated, _segment(q0, q), mask)
                   or joined_near(dilated, q0, q, enc, mask) for q0, q in ((a, r0), (b, rg))):
            todo.extend(known)
    # a union separates two points iff one of its (disjoint) components does (Janiszewski)
    apart = any(_members_apart(dilated, r0, rg, keys, m, enc, recent, old, new) for m in todo)
    if not apart and large:
        new[slot] = (r0, rg, frozenset(large))
    return apart


def _enclosed(points: tuple, keys, old: dict) -> bool:
    """Whether one of ``points`` lies in a face cached in ``old`` (a hole of the union of
    members, ``("members", ...)`` or ``("faces", ...)``) whose members are all among the
    obstacles ``keys``: then it is not in the unbounded face of their union, and the free
    rays of :func:`unbounded_face` would fail (the union of more obstacles encloses it too),
    so they are not cast.  The points are tested first, the members only for a face that
    holds one."""
    current = None
    for k, holes in old.items():
        if k[0] not in ("members", "faces") or not len(holes):
            continue
        if not any(shapely.contains_xy(holes, float(q[0]), float(q[1])).any() for q in points):
            continue
        if current is None:
            current = set(keys)
        if all(m in current for m in k[1:]):
            return True
    return False


def _segment(a: np.ndarray, b: np.ndarray) -> shapely.Geometry:
    """The segment from ``a`` to ``b`` (the point when they are equal)."""
    return shapely.linestrings(np.stack([a, b])) if np.any(a != b) else shapely.Point(a)


def _members_apart(dilated: np.ndarray, r0: np.ndarray, rg: np.ndarray, keys: tuple,
                   touch: list[int], enc: Enclosures, seen: set, old: dict, new: dict) -> bool:
    """Whether the union of ``dilated[touch]`` (one component of ``enc``) separates ``r0``
    and ``rg`` (:func:`separated_cached`; the faces of those members cached in ``new``).
    ``seen``: the keys of the last step's calls; the members among them are kept, their
    union cached by their keys (:func:`moved_apart` for the others)."""
    sub = ("members", *(keys[i] for i in touch))
    holes = new.get(sub, old.get(sub))
    if holes is None:
        # the segment and the rays against a small component's members directly, against a
        # large one's near the segment or ray only (the graph's tree)
        small = len(touch) <= LOCAL_UNION
        if small:
            members = dilated[touch]
            meets = shapely.intersects(members, _segment(r0, rg)).any()
        else:
            mask = np.zeros(len(dilated), dtype=bool)
            mask[touch] = True
            meets = enc.meets(dilated, _segment(r0, rg), mask)
        if not meets:
            return False
        # both in the unbounded face: no union.  A small component is united at the next
        # call with the same members, so that a static one gets cached faces; a large one
        # only when the rays cannot decide (its union takes milliseconds)
        opened = ("open", *sub[1:])
        if small:
            if (opened not in old and not _enclosed((r0, rg), sub[1:], old)
                    and unbounded_face(members, r0) and unbounded_face(members, rg)):
                new[opened] = True
                return False
        elif (not _enclosed((r0, rg), sub[1:], old)
              and unbounded_face(dilated, r0, enc, mask)
              and unbounded_face(dilated, rg, enc, mask)):
            return False
        kept = [i for i in touch if keys[i] in seen]
        moved = [i for i in touch if keys[i] not in seen]
        base = ("union", *(keys[i] for i in kept))
        union = new.get(base, old.get(base))
        if union is None and kept:
            union = shapely.union_all(dilated[kept])
        new[base] = union
        if moved:
            if union is not None:
                apart = moved_apart(dilated, r0, rg, dilated[moved], union, base, old, new)
                if apart is not None:
                    return apart
            union = shapely.union_all(dilated[moved] if union is None else np.array(
                [*dilated[moved], union], dtype=object))
        holes = face_holes(union)
    new[sub] = holes
    return separated(dilated, r0, rg, holes=holes)


def moved_apart(dilated: np.ndarray, r0: np.ndarray, rg: np.ndarray, moved: np.ndarray,
                 union: shapely.Geometry, base: tuple, old: dict, new: dict) -> bool | None:
    r"""Whether ``union`` (of a component's members unchanged since the last call, cached
    under ``base`` with its faces) together with the ``moved`` polygons separates ``r0`` and
    ``rg``, when that follows without their union; None: not decided (the caller unites).

    True when ``union`` alone separates them (more obstacles only split faces).  Else
    False when the moved polygons are hole-free polygons, pairwise disjoint, each meeting
    ``union`` in a connected set (empty, or one polygon, GEOS ``intersection``): by
    Janiszewski's theorem (compact :math:`A, B` with a connected :math:`A\cap B`, neither
    separating two points, do not separate them together), applied to ``union`` and one moved
    polygon after the other (a hole-free polygon does not separate the plane; the moved ones
    being disjoint, each meets the growing union only in its intersection with ``union``).  A
    pedestrian leaning on the walls of a building meets them in one piece: the walls' cached
    faces and one small overlay per pedestrian replace the union with the walls (about a
    millisecond for a building's walls, several times per step along the clearance search).

    Otherwise (pedestrians that touch each other, one that meets two walls), when ``r0`` lies
    in a bounded face of ``union`` (:func:`face_split`): whether the moved polygons split
    that face between ``r0`` and ``rg``, an overlay of the face's hole with the few polygons
    in it instead of the union with all the walls."""
    hk = ("faces", *base[1:])
    holes = new.get(hk, old.get(hk))
    if holes is None:
        holes = face_holes(union)
    new[hk] = holes
    if separated(dilated, r0, rg, holes=holes):
        return True
    if (np.any(shapely.get_type_id(moved) != 3)
            or shapely.get_num_interior_rings(moved).any()):
        return face_split(r0, rg, moved, union, holes)
    if len(moved) > 1:
        i, j = np.triu_indices(len(moved), 1)
        if shapely.intersects(moved[i], moved[j]).any():
            return face_split(r0, rg, moved, union, holes)
    cut = shapely.intersection(moved, union)
    if bool(np.all(shapely.is_empty(cut) | (shapely.get_type_id(cut) == 3))):
        return False
    return face_split(r0, rg, moved, union, holes)


def face_split(r0: np.ndarray, rg: np.ndarray, moved: np.ndarray, union: shapely.Geometry,
               holes: np.ndarray) -> bool | None:
    r"""Whether ``union`` together with the ``moved`` polygons separates ``r0`` and ``rg``,
    which ``union`` alone does not separate (they lie in one face :math:`F` of its
    complement; ``holes``: :func:`face_holes` of ``union``), decided inside that face when it
    is bounded; None when :math:`F` is the unbounded face (the caller unites).

    Every face of the complement of ``union`` but the unbounded one is the interior of a hole
    :math:`H` minus the parts of ``union`` inside it (islands); the innermost hole that
    contains ``r0`` (least area; ``r0`` lies in no island's hole, which would be inside it)
    is the one of :math:`F`.  The component of the complement of ``union`` and the moved
    polygons that contains ``r0`` lies in :math:`F`, so ``r0`` and ``rg`` are separated iff
    they lie in different parts of :math:`H` minus the islands and the moved polygons that
    meet :math:`H`: one small overlay (a room and the pedestrians in it) instead of the union
    of every wall with them."""
    if not len(holes):
        return None
    inside = np.flatnonzero(shapely.contains_xy(holes, float(r0[0]), float(r0[1])))
    if not len(inside):
        return None
    face = holes[inside[np.argmin(shapely.area(holes[inside]))]]
    parts = shapely.get_parts(union)
    cut = [*parts[shapely.within(parts, face)], *moved[shapely.intersects(face, moved)]]
    if not cut:
        return False
    free = shapely.get_parts(shapely.difference(face, shapely.union_all(cut)))
    ha = shapely.intersects_xy(free, float(r0[0]), float(r0[1]))
    hb = shapely.intersects_xy(free, float(rg[0]), float(rg[1]))
    return not bool(np.any(ha & hb))


class ShrunkObstacles:
    r"""The :math:`\rho`-dilated obstacles shrunk by :data:`VISIBILITY_TOLERANCE` :math:`\rho`
    (GEOS mitre buffers), built only where a visibility test needs them.

    A shrunk polygon lies inside its dilated polygon, hence inside that polygon's bounding
    box: a segment can meet only the shrunk polygons whose box (padded by :math:`10^{-9}` of
    the scene) meets the segment's box, and only those are buffered.  Each polygon is buffered
    alone, as in one vectorised call, so every test answers as against all of them.  ``keys``
    (one exact identity key per polygon, :attr:`StarWorld.dilated_keys`) with ``memo`` (a dict
    ``obstacle -> {key -> shrunk polygon}``, the caller's; the obstacle of a key
    ``(obstacle, rho[, "hull"])`` is its first item) carry the buffers over to the next call:
    unchanged obstacles are not buffered again.  :attr:`made` holds this call's entries and
    those of the memo's for the current obstacles at other clearances (by obstacle, so that
    carrying them is one look-up per current obstacle, however many clearances the memo
    holds); ``offsets`` (the caller's dict of the last call's :attr:`offset_made`, ``obstacle
    -> {(key, slot) -> (t, grow, polygon)}``) does the same for
    the route search's offset polygons (:meth:`offsets`), and ``offset_unions`` (the last
    call's :attr:`unions_made`) for their connectivity test (:func:`separated_cached` on the
    offset polygons' keys)."""

    def __init__(self, dilated: np.ndarray, rho: float, keys=None, memo: dict | None = None,
                 offsets: dict | None = None, offset_unions: dict | None = None) -> None:
        self.dilated = dilated
        self.rho = float(rho)
        n = len(dilated)
        self.polys = np.empty(n, dtype=object)
        self.done = np.zeros(n, dtype=bool)
        self.keys = keys
        self.made: dict = {}
        # the route's offset polygons (:meth:`offsets`) of the current polygons, by obstacle,
        # then (key, slot)
        self.offset_made: dict = {}
        self.unions_old = offset_unions if offset_unions is not None else {}
        self.unions_made: dict = {}
        self.offset_keys: tuple | None = None  # the last offsets' identity keys
        # the entries of the current obstacles at every clearance are carried (a search at
        # another rho between two at this one keeps this one's polygons): one look-up per
        # current obstacle, whatever the number of clearances in the memos
        if keys is not None and (offsets or memo):
            current = [_obstacle_of(k) for k in keys]
            if offsets:
                self.offset_made = {o: offsets[o] for o in current if o in offsets}
            if memo:
                self.made = {o: memo[o] for o in current if o in memo}
                for i, (o, k) in enumerate(zip(current, keys, strict=True)):
                    g = self.made[o].get(k) if o in self.made else None
                    if g is not None:
                        self.polys[i] = g
                        self.done[i] = True
        box = shapely.bounds(dilated) if n else np.zeros((0, 4))
        pad = 1e-9 * max(1.0, float(np.abs(box).max())) if n else 0.0
        self.lo = box[:, :2] - pad
        self.hi = box[:, 2:] + pad

    def candidates(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Indices of the polygons whose padded box meets the box [lo, hi], shrunk ones built."""
        idx = np.flatnonzero(np.all((self.lo <= hi) & (lo <= self.hi), axis=1))
        todo = idx[~self.done[idx]]
        if len(todo):
            self.polys[todo] = shapely.buffer(self.dilated[todo], -VISIBILITY_TOLERANCE * self.rho,
                                              quad_segs=2, join_style="mitre")
            self.done[todo] = True
            if self.keys is not None:
                for i in todo.tolist():
                    _put(self.made, self.keys[i], self.keys[i], self.polys[i])
        return idx

    def misses(self, geom) -> bool:
        """True when ``geom`` (a segment or polyline) meets no shrunk polygon."""
        b = shapely.bounds(geom)
        idx = self.candidates(b[:2], b[2:])
        return not (len(idx) and bool(np.any(shapely.intersects(self.polys[idx], geom))))

    def all(self) -> np.ndarray:
        """Every shrunk polygon."""
        self.candidates(np.full(2, -np.inf), np.full(2, np.inf))
        return self.polys

    def supersets(self, near: np.ndarray, fraction: float) -> np.ndarray:
        r"""The route's coarse supersets of the polygons at the offset ``fraction`` of
        :math:`\rho` (:func:`route_waypoint`; :func:`tunnelqp.world.detour.route_length` at
        0): each simplified by :math:`t = \min(` :data:`SIMPLIFY_FRACTION` :math:`\rho,
        d/4)` (its boundary moves by at most :math:`t`), then mitre-dilated by :math:`t +
        \min(f\rho, d/4)`, :math:`d` its distance from the route's ends (``near``,
        :func:`end_distances`): supersets of the polygons whose visibility graph has few
        vertices and that cover neither end.  Memoised by :meth:`offsets` (slot
        ``fraction``)."""
        t = np.minimum(SIMPLIFY_FRACTION * self.rho, 0.25 * near)
        return self.offsets(t, t + np.minimum(fraction * self.rho, 0.25 * near), fraction)

    def offsets(self, t: np.ndarray, grow: np.ndarray, slot: float) -> np.ndarray:
        """``shapely.buffer(shapely.simplify(dilated, t), grow, quad_segs=1,
        join_style="mitre")`` (per polygon its own ``t`` and ``grow``): the route's coarse
        supersets at one offset (``slot``, :data:`ROUTE_OFFSETS`; :func:`route_waypoint`).

        With ``keys``, a polygon whose entry for this slot in the caller's memo has the same
        ``t`` and ``grow`` is taken from it (the same GEOS calls on the same geometry give the
        same polygon), so a static wall is simplified and buffered once, not at every step
        that searches a route.  One entry per polygon and slot, the last one made; the
        entries of the current polygons are carried in :attr:`offset_made` to the next
        call."""
        if self.keys is None:
            self.offset_keys = None
            return shapely.buffer(shapely.simplify(self.dilated, t), grow, quad_segs=1,
                                  join_style="mitre")
        out = np.empty(len(self.dilated), dtype=object)
        tags = [(k, slot) for k in self.keys]
        ts, gs = t.tolist(), grow.tolist()
        self.offset_keys = tuple((k, slot, a, b) for k, a, b in zip(self.keys, ts, gs,
                                                                     strict=True))
        todo = []
        for i, tag in enumerate(tags):
            hit = self.offset_made.get(_obstacle_of(tag[0]), _NONE).get(tag)
            if hit is not None and hit[0] == ts[i] and hit[1] == gs[i]:
                out[i] = hit[2]
            else:
                todo.append(i)
        if todo:
            out[todo] = shapely.buffer(shapely.simplify(self.dilated[todo], t[todo]),
                                       grow[todo], quad_segs=1, join_style="mitre")
            for i in todo:
                _put(self.offset_made, self.keys[i], tags[i], (ts[i], gs[i], out[i]))
        return out


def end_distances(dilated: np.ndarray, r0: np.ndarray, rg: np.ndarray) -> np.ndarray:
    """Per polygon of ``dilated`` its distance from the nearer of ``r0`` and ``rg`` (the
    ``near`` of :meth:`ShrunkObstacles.supersets`)."""
    return np.minimum(shapely.distance(dilated, shapely.Point(r0)),
                      shapely.distance(dilated, shapely.Point(rg)))


#: The entries of an obstacle without any (read only).
_NONE: dict = {}


def _put(memo: dict, key, tag, value) -> None:
    """``memo[obstacle][tag] = value`` for the obstacle of the dilation key ``key``
    (:func:`_obstacle_of`), in a new inner dict: the inner dicts of a memo carried from the
    caller's are shared with it, and stay as they were."""
    o = _obstacle_of(key)
    memo[o] = {**memo.get(o, _NONE), tag: value}


def _obstacle_of(key):
    """The obstacle of a dilation key ``(obstacle key, rho[, "hull"])``
    (:attr:`StarWorld.dilated_keys`); any other key stands for itself."""
    return key[0] if isinstance(key, tuple) else key


def _visible(seen: ShrunkObstacles, a: np.ndarray, b: np.ndarray) -> bool:
    return seen.misses(shapely.linestrings(np.stack([a, b])))


def route_waypoint(dilated: np.ndarray, r0: np.ndarray, rg: np.ndarray, rho: float,
                   previous: np.ndarray | None = None, search: bool = True,
                   seen: ShrunkObstacles | None = None, deadline: float | None = None
                   ) -> tuple[np.ndarray | None, np.ndarray | None]:
    r"""The farthest point of the shortest route from ``r0`` to ``rg`` in :math:`\mathcal F^\rho`
    that ``r0`` sees (module docstring, 2), and the route to keep for the next call; the
    point is None when ``r0`` sees ``rg`` (or no route exists): then ``rg`` itself is the goal.

    The route is searched among ``dilated`` (the :math:`\rho`-dilated obstacles) each dilated
    by a fraction of :math:`\rho` (:data:`ROUTE_OFFSETS`, the first that leaves them joined,
    :func:`separated`), simplified first (:data:`SIMPLIFY_FRACTION`) and dilated again, all
    at most half their distance from ``r0`` and ``rg``; the last try is ``dilated`` itself.  "Sees":
    the segment misses ``dilated`` shrunk by :data:`VISIBILITY_TOLERANCE` :math:`\rho`; on
    the first hidden leg the farthest visible point is bisected.  The point may lie on or in
    an obstacle of ``dilated`` by up to that tolerance: the caller projects it onto
    :math:`\mathcal F^\rho`.

    ``previous`` (the route this function returned at the last step) is reused, from the new
    ``r0``, while it ends at the same ``rg``, its legs after the first still miss the shrunk
    obstacles and ``r0`` sees part of it: no visibility graph at every step.  With a search
    allowed, not when all ``r0`` sees of it is a stub of its first leg (less than
    :data:`STUB_FRACTION` of the way to the leg's corner, which is hidden): a robot that came
    closer than :math:`\rho` to the obstacle of that corner (a car cutting a door jamb) has its
    :math:`r^0` on the jamb's boundary, inside the route's offset, and a stub of a few
    centimetres as the field's goal held it for good; the route is searched again from there
    (docs/design/liveness.md, mechanism 20).  The route
    returned starts at ``r0`` and continues at the last vertex before the first one hidden
    from ``r0``.  ``search=False`` (no time left for a visibility graph): only that reuse; the
    point is None and ``previous`` is returned when it does not apply.  ``deadline`` (a
    ``tunnelqp.clock.now()`` value): the search tries no further offset after it (the point is
    then None).  ``seen``: the caller's :class:`ShrunkObstacles` of ``dilated`` (its buffers
    carried over from the last call); default a fresh one.
    """
    if len(dilated) == 0:
        return None, None
    reuse = previous is not None and len(previous) >= 3 and np.array_equal(previous[-1], rg)
    if not search and previous is None:
        return None, None  # nothing to reuse, no search: rg itself either way
    if seen is None:
        seen = ShrunkObstacles(dilated, rho)
    if _visible(seen, r0, rg):
        return None, None
    if reuse:
        rest = previous[1:]
        legs = shapely.linestrings(rest)
        if seen.misses(legs):
            wp, route = _farthest_seen(seen, np.vstack([r0, rest]))
            if wp is not None and not (search and _stub(seen, wp, r0, rest[0])):
                return wp, route
    if not search:
        return None, previous
    near = end_distances(dilated, r0, rg)
    for fraction in ROUTE_OFFSETS:  # a narrow gap may close at the larger offsets
        if deadline is not None and clock_now() > deadline:
            return None, None  # out of time: rg itself (the next step searches again)
        if fraction > 0:
            polys = seen.supersets(near, fraction)
            if (separated(polys, r0, rg) if seen.offset_keys is None else separated_cached(
                    polys, r0, rg, seen.offset_keys, seen.unions_old, seen.unions_made)):
                continue  # closed at this offset: no visibility graph for a NO_PATH
        else:
            polys = dilated
        sp = shortest_path(list(polys), r0, rg)
        if sp.reachable and len(sp.waypoints) >= 2:
            return _farthest_seen(seen, sp.waypoints)
    return None, None


def _stub(seen: ShrunkObstacles, wp: np.ndarray, r0: np.ndarray, corner: np.ndarray) -> bool:
    r"""True when the waypoint ``wp`` of a kept route lies on its first leg, short of
    :data:`STUB_FRACTION` of the way from ``r0`` to the leg's ``corner`` (the corner hidden from
    ``r0``): a robot that came closer than :math:`\rho` to the corner's obstacle, its
    :math:`r^0` on that obstacle's boundary inside the route's offset, sees only a stub of the
    old leg; the route is searched again from there."""
    leg = float(np.hypot(*(corner - r0)))
    return (float(np.hypot(*(wp - r0))) < STUB_FRACTION * leg
            and not _visible(seen, r0, corner))


@kernel
def bisect_seen(xy, ends, boxes, r0x, r0y, ax, ay, bx, by, lo, hi, steps):
    """Up to ``steps`` steps of the bisection of :func:`_farthest_seen` on the leg
    ``a -> b``: at ``mid = (lo + hi) / 2`` the point ``a + mid (b - a)`` (the float
    operations of numpy's expression), ``lo = mid`` when the segment from ``r0`` to it
    certainly misses the polygons of the loops, ``hi = mid`` when it certainly meets one
    (:func:`~tunnelqp.geometry.certain.polyline_verdict`).  Returns ``(lo, hi, done)``:
    after ``done < steps`` steps the next point's answer is not certain here (the caller
    asks shapely).  The point ``r0`` itself is never certain."""
    seg = np.empty((2, 2))
    seg[0, 0] = r0x
    seg[0, 1] = r0y
    for it in range(steps):
        mid = 0.5 * (lo + hi)
        px = ax + mid * (bx - ax)
        py = ay + mid * (by - ay)
        if px == r0x and py == r0y:
            return lo, hi, it
        seg[1, 0] = px
        seg[1, 1] = py
        v = polyline_verdict(xy, ends, boxes, seg, True)
        if v < 0:
            return lo, hi, it
        if v == 0:
            lo = mid
        else:
            hi = mid
    return lo, hi, steps


def _farthest_seen(seen: ShrunkObstacles, route: np.ndarray
                   ) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The farthest point of the polyline ``route`` (from r0 = ``route[0]``) that r0 sees, and
    the route from r0 on from the last vertex before the first hidden one (the corner r0 is
    rounding); (None, None) when r0 sees none of it.

    The bisection's segments all lie in the box of r0 and the leg: its shrunk polygons are
    built at once and the steps whose answer is certain on their coordinates run in one
    kernel (:func:`bisect_seen`); a step it cannot decide is shapely's, as every step was
    (the same answers, hence the same point)."""
    r0 = route[0]
    for k in range(1, len(route)):
        if _visible(seen, r0, route[k]):
            continue
        lo, hi = 0.0, 1.0  # along route[k-1] -> route[k]; route[k-1] is visible (or r0)
        a, b = route[k - 1], route[k]
        tri = np.stack([r0, a, b])
        idx = seen.candidates(tri.min(axis=0), tri.max(axis=0))
        xy = shapely.get_coordinates(seen.polys[idx])
        ends, boxes = loop_boxes(xy)
        left = WAYPOINT_BISECTIONS
        while left:
            lo, hi, done = bisect_seen(xy, ends, boxes, float(r0[0]), float(r0[1]),
                                       float(a[0]), float(a[1]), float(b[0]), float(b[1]),
                                       lo, hi, left)
            left -= done
            if left:
                mid = 0.5 * (lo + hi)
                if _visible(seen, r0, a + mid * (b - a)):
                    lo = mid
                else:
                    hi = mid
                left -= 1
        best = a + lo * (b - a)
        if not np.any(best != r0):
            return None, None
        return np.asarray(best, dtype=float), np.vstack([r0, route[max(k - 1, 1):]])
    return None, None  # all of it seen: rg itself (the caller tested it first)

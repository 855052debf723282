r"""The velocity-aware step's poses as flat arrays, and what is measured on them.

The obstacles' polygons at :math:`t` (:func:`poses_flat`, :func:`poses_many`) come with the
coordinates of every translated body (a body on a ``timebase`` without rotation, moved:
each vertex :math:`x` to :math:`(x - c_0) + c(t)`), kept flat (:class:`FlatPoses`), so
that what the step measures on the poses needs no second read of them from GEOS and no GEOS
call per polygon array: their centroids for the velocity tracks (:func:`pose_centroids`)
and their nearest points to the robot for the planning sets (:func:`pose_nearest`), by the
kernels of :mod:`tunnelqp.geometry.nearest`, which evaluate GEOS's own float expressions
(the same bits as ``shapely.centroid`` and ``shapely.shortest_line``); what those kernels
cannot decide for certain goes to GEOS.  The moved coordinates are those ``shapely.transform``
gave (the same expression on the bodies' coordinates, read once per set of moved bodies and
kept); the polygons are built from them in one ``shapely.from_ragged_array`` call (2.4x
faster than ``transform``'s coordinates set one by one on copies: 47 vs 114 us for 30
discs), or, for a body with a hole, on copies as ``transform`` does.

The time-independent data of a recurring sequence of bodies (:class:`Bodies`: covers
stacked, the straight movers' velocities and references, the posed bodies' polygons and
coordinates) is kept here for :mod:`tunnelqp.sweep`'s batches and for the poses, and so is
the one classification of a step's items (:func:`classify`: which are on a timebase, their
bases and clock offsets, which have a model sweep), made by :func:`poses_flat` and handed to
the sweeps, their balls and the planning sets.
docs/design/aware_step.md (twelfth and thirteenth sessions): the measurements.
"""

from __future__ import annotations

import contextlib
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely

from tunnelqp.geometry.nearest import ring_centroids, ring_nearest
from tunnelqp.geometry.rings import ring_offsets

__all__ = ["BODIES_KEPT", "Bodies", "FlatPoses", "Timebases", "body_data", "classify",
           "pose_centroids", "pose_nearest", "poses_flat", "poses_many"]

_POLYGON = 3  # shapely.GeometryType.POLYGON


class Bodies:
    """What :mod:`tunnelqp.sweep`'s batches and :func:`poses_flat` need of a sequence of
    bodies that does not depend on time (their covers stacked, the straight movers'
    velocities and references), kept for the sequence while it recurs (the same obstacles
    every step)."""

    __slots__ = ("bodies", "fixed", "groups", "groups_at", "lin", "lin_ref", "lin_v",
                 "npieces", "npieces_at", "other", "posed", "rows", "stack", "tiles", "vgroup",
                 "voff")

    def __init__(self, bodies: tuple[Any, ...]) -> None:
        self.bodies = bodies  # (kept alive: their ids are the key)
        self.groups = [j for j, o in enumerate(bodies) if not o.is_static]
        self.fixed = [j for j, o in enumerate(bodies) if o.is_static]
        covers = [bodies[j].cover for j in self.groups]
        self.npieces = [len(c) for c in covers]
        stacks = [bodies[j].cover_stack for j in self.groups]
        self.rows = ring_offsets([len(c) for c in stacks])  # each group's rows in ``stack``
        self.stack = np.vstack(stacks) if stacks else np.zeros((0, 2))
        self.voff = ring_offsets([len(r) for c in covers for r in c])
        vel = [bodies[j].motion.linear_velocity for j in self.groups]
        self.lin = np.array([g for g, v in enumerate(vel) if v is not None], dtype=np.int64)
        self.lin_v = np.array([v for v in vel if v is not None], dtype=float).reshape(-1, 2)
        self.lin_ref = np.array([bodies[self.groups[g]].reference for g in self.lin.tolist()],
                                dtype=float).reshape(-1, 2)
        self.other = [g for g, v in enumerate(vel) if v is None]
        self._derived()

    def _derived(self) -> None:
        """The arrays that follow from the lists above."""
        self.groups_at = np.asarray(self.groups, dtype=np.int64)
        self.npieces_at = np.asarray(self.npieces, dtype=np.int64)
        self.vgroup = np.repeat(np.arange(len(self.groups)), self.npieces)
        self.tiles: dict[int, Bodies] = {}
        #: per set of translated bodies (:func:`poses_flat`, by their indices) their body
        #: polygons, vertex counts, coordinates and ring offsets (None unless every one is a
        #: polygon without holes: one ring each)
        self.posed: dict[tuple[int, ...], tuple[np.ndarray, np.ndarray, np.ndarray,
                                                np.ndarray | None]] = {}

    def tiled(self, m: int) -> Bodies:
        """The data of the sequence repeated ``m`` times (``bodies * m``: the items of ``m``
        intervals), the same arrays as built from that sequence, from this one's."""
        if m == 1:
            return self
        got = self.tiles.get(m)
        if got is None:
            n, ng = len(self.bodies), len(self.groups)
            got = Bodies.__new__(Bodies)
            got.bodies = self.bodies * m
            got.groups = [j + k * n for k in range(m) for j in self.groups]
            got.fixed = [j + k * n for k in range(m) for j in self.fixed]
            got.npieces = self.npieces * m
            got.rows = ring_offsets(np.tile(np.diff(self.rows), m))
            got.stack = np.tile(self.stack, (m, 1))
            got.voff = ring_offsets(np.tile(np.diff(self.voff), m))
            got.lin = np.concatenate([self.lin + k * ng for k in range(m)]) if m else self.lin
            got.lin_v = np.tile(self.lin_v, (m, 1))
            got.lin_ref = np.tile(self.lin_ref, (m, 1))
            got.other = [g + k * ng for k in range(m) for g in self.other]
            got._derived()
            self.tiles[m] = got
        return got


#: Time-independent data of recent body sequences (:class:`Bodies`), by their ids, the
#: most recently used last.
_TABLE: OrderedDict[tuple[int, ...], Bodies] = OrderedDict()
BODIES_KEPT = 32


def body_data(bodies: tuple[Any, ...]) -> Bodies:
    """The :class:`Bodies` of ``bodies``, kept for the most recent sequences (each operation
    on the table is one atomic call: threads stepping controllers at once at worst build an
    entry twice)."""
    key = tuple(map(id, bodies))
    got = _TABLE.get(key)
    if got is None:
        got = _TABLE[key] = Bodies(bodies)
        while len(_TABLE) > BODIES_KEPT:
            with contextlib.suppress(KeyError):
                _TABLE.popitem(last=False)
    else:
        with contextlib.suppress(KeyError):
            _TABLE.move_to_end(key)
    return got


@dataclass(frozen=True, eq=False)
class FlatPoses:
    """The translated bodies' poses of a :func:`poses_flat` call as flat rings.

    Attributes
    ----------
    rows : ndarray of int, shape (k,)
        Their indices in the obstacle list.
    xy : ndarray, shape (m, 2)
        Their closed exterior rings (polygons without holes), ``xy[offsets[i]:offsets[i +
        1]]`` the ring of obstacle ``rows[i]``: the very coordinates of its polygon.
    offsets : ndarray of int, shape (k + 1,)
    """

    rows: np.ndarray
    xy: np.ndarray
    offsets: np.ndarray

    def holds_all(self, n: int) -> bool:
        """Whether these are the rings of all ``n`` poses (every obstacle a translated body:
        a crowd); else the measures go to GEOS, whose one call for all costs less than a
        kernel call for a few and GEOS for the others."""
        return len(self.rows) == n

    def ring_of(self, n: int) -> np.ndarray | None:
        """Per pose of the ``n`` poses its ring's index here when :meth:`holds_all`, else
        None."""
        if not self.holds_all(n):
            return None
        at = np.empty(n, dtype=np.int64)
        at[self.rows] = np.arange(n)
        return at


@dataclass(frozen=True, eq=False)
class Timebases:
    """One classification of a step's obstacle items (:func:`classify`), made once by
    :func:`poses_flat` and handed to the sweeps, their balls and the planning sets of
    :mod:`tunnelqp.sweep`, which took it item by item each.

    Attributes
    ----------
    items : list of int
        The indices of the items on a ``timebase`` (``Obstacle.timebase``), in order.
    bases : tuple
        Their bases (the obstacle whose pose at ``t + offset`` is the item's at ``t``).
    clock : list of float
        Their clock offsets.
    rest : list of int
        The indices of the other items, in order.
    swept : list of int
        The indices of the items with a model sweep (``swept``) that are not shapely
        geometries, in order: where a speed ball may be the tighter set.
    at : list of int
        Per item its position in ``items``, -1 for the others.
    info : Bodies or None
        The kept time-independent data of the bases (:func:`body_data`), None without any.
    """

    items: list[int]
    bases: tuple[Any, ...]
    clock: list[float]
    rest: list[int]
    swept: list[int]
    at: list[int]
    info: Bodies | None


def classify(obstacles: Sequence[Any]) -> Timebases:
    """The :class:`Timebases` of ``obstacles``: one pass over the items (the one owner of
    the rule which items are on a timebase and which have a model sweep)."""
    items: list[int] = []
    bases: list[Any] = []
    clock: list[float] = []
    rest: list[int] = []
    swept: list[int] = []
    at: list[int] = []
    for j, o in enumerate(obstacles):
        if hasattr(o, "timebase"):
            base, off = o.timebase()
            at.append(len(items))
            items.append(j)
            bases.append(base)
            clock.append(off)
        else:
            at.append(-1)
            rest.append(j)
        if not isinstance(o, shapely.Geometry) and hasattr(o, "swept"):
            swept.append(j)
    key = tuple(bases)
    return Timebases(items, key, clock, rest, swept, at, body_data(key) if items else None)


def poses_flat(obstacles: Sequence[Any], t: float
               ) -> tuple[list[Any], FlatPoses | None, Timebases]:
    """``obstacles`` with each item on a ``timebase`` (``Obstacle.timebase``) replaced by its
    polygon at ``t``, the flat rings of the translated ones (None when there are none
    or one has holes) and the items' classification (:func:`classify`, for the sweeps and
    planning sets of the step).

    The translated bodies are moved in one shapely call: a vertex :math:`x` of a body
    without rotation goes to :math:`(x - c_0) + c(t)`, exactly what ``Obstacle.at``
    computes (:math:`(x - c_0) R(0)^T + c`, by ``shapely.transform``: the same coordinates
    set on copies of the body polygons); a rotated one is its own ``at(t)``, a static one
    its body; other items are left as they are (for the caller's validation).  The poses
    :math:`c(t) = c_0 + v t` of bodies on a straight motion (``Motion.linear_velocity``)
    come from one array operation (the sum and product ``pose`` computes)."""
    out: list[Any] = [None] * len(obstacles)
    tb = classify(obstacles)
    idx, bases = tb.items, tb.bases
    times = [t + off for off in tb.clock]
    for j in tb.rest:
        out[j] = obstacles[j]
    if not idx:
        return out, None, tb
    info = tb.info
    assert info is not None  # (there are items)
    moved: list[int] = []  # (into bases)
    shift: list[tuple[float, float, float, float]] = []
    for k in info.fixed:  # no motion: the body itself (Obstacle.at at the reference pose)
        out[idx[k]] = bases[k].body()
    for g in info.other:
        k = info.groups[g]
        base = bases[k]
        c, theta = base.pose(times[k])
        ref = base.reference
        if theta != 0.0 or (c[0] == ref[0] and c[1] == ref[1]):
            out[idx[k]] = base.at(times[k])  # rotated, or at its reference pose (the body)
            continue
        moved.append(k)
        shift.append((ref[0], ref[1], c[0], c[1]))
    if len(info.lin):
        ks = [info.groups[g] for g in info.lin.tolist()]
        ref = info.lin_ref
        C = ref + info.lin_v * np.asarray([times[k] for k in ks], dtype=float)[:, None]
        home = (C[:, 0] == ref[:, 0]) & (C[:, 1] == ref[:, 1])
        for i, k in enumerate(ks):
            if home[i]:
                out[idx[k]] = bases[k].body()
            else:
                moved.append(k)
                shift.append((ref[i, 0], ref[i, 1], C[i, 0], C[i, 1]))
    if not moved:
        return out, None, tb
    key = tuple(moved)
    kept = info.posed.get(key)
    if kept is None:  # (the same set of bodies moves in most steps of a recurring scene)
        geoms = np.array([bases[k].body() for k in moved], dtype=object)
        if len(info.posed) >= BODIES_KEPT:
            info.posed.clear()
        counts = shapely.get_num_coordinates(geoms)
        single = bool(np.all(shapely.get_type_id(geoms) == _POLYGON)
                      and not np.any(shapely.get_num_interior_rings(geoms)))
        kept = info.posed[key] = (geoms, counts, shapely.get_coordinates(geoms),
                                  ring_offsets(counts) if single else None)
    geoms, counts, xy, offsets = kept
    per = np.repeat(np.asarray(shift, dtype=float), counts, 0)
    moved_xy = (xy - per[:, :2]) + per[:, 2:]  # (the expression of shapely.transform's call)
    if offsets is None:  # (a hole: the bodies' structure copied, the coordinates set)
        polys = shapely.set_coordinates(geoms.copy(), moved_xy)
    else:  # one ring each: the polygons built from the coordinates as they are
        polys = shapely.from_ragged_array(shapely.GeometryType.POLYGON, moved_xy, (
            offsets, np.arange(len(offsets), dtype=np.int64)))
    rows = [idx[k] for k in moved]
    for j, g in zip(rows, polys.tolist(), strict=True):
        out[j] = g
    if offsets is None:
        return out, None, tb
    return out, FlatPoses(np.asarray(rows, dtype=np.int64), moved_xy, offsets), tb


def poses_many(obstacles: Sequence[Any], t: float) -> list[Any]:
    """The polygons at ``t`` of :func:`poses_flat` (without the flat rings)."""
    return poses_flat(obstacles, t)[0]


def pose_centroids(poses: Sequence[shapely.Geometry], flat: FlatPoses | None
                   ) -> np.ndarray | None:
    """``shapely.centroid``'s coordinates of every polygon of ``poses`` (``(n, 2)``) when
    ``flat`` holds them all (:meth:`FlatPoses.holds_all`), by
    ``geometry.nearest.ring_centroids`` (the same bits) and what the kernel leaves by GEOS;
    else None (the caller's one GEOS call)."""
    n = len(poses)
    if flat is None or not flat.holds_all(n):
        return None
    out = np.empty((n, 2))
    c, ok = ring_centroids(flat.xy, flat.offsets)
    out[flat.rows] = c
    if not np.all(ok):
        left = flat.rows[~ok]
        arr = np.empty(len(left), dtype=object)
        arr[:] = [poses[j] for j in left.tolist()]
        out[left] = shapely.get_coordinates(shapely.centroid(arr)).reshape(-1, 2)
    return out


def pose_nearest(body: np.ndarray, which: Sequence[int], flat: FlatPoses | None,
                 p: np.ndarray, n: int) -> np.ndarray:
    """The nearest point to ``p`` of each polygon ``body[k]`` (the pose ``which[k]`` of
    ``n``; ``(k, 2)``): the first point of ``shapely.shortest_line(body[k], p)``; when
    ``flat`` holds every pose, by ``geometry.nearest.ring_nearest`` (the same bits) and what
    the kernel leaves by GEOS, else all by GEOS (as :func:`pose_centroids`)."""
    px, py = float(p[0]), float(p[1])
    at = None if flat is None else flat.ring_of(n)
    if at is None:
        return shapely.get_coordinates(shapely.shortest_line(body, shapely.Point(px, py)))[0::2]
    _, q, ok = ring_nearest(flat.xy, flat.offsets, px, py)
    r = at[np.asarray(which, dtype=np.int64)]
    out = q[r]
    left = np.flatnonzero(~ok[r])
    if len(left):
        line = shapely.shortest_line(body[left], shapely.Point(px, py))
        out[left] = shapely.get_coordinates(line)[0::2]
    return out

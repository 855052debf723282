r"""Velocity-aware clearance: each obstacle replaced by a set containing all its poses until the
next decision.

For the period :math:`[t, t + \Delta t]` an obstacle item becomes :math:`S \supset
\bigcup_{s\in[t,t+\Delta t]} O(s)`:

* an object with ``swept(t0, t1)`` (a :class:`~tunnelqp.obstacles.Obstacle` with a motion
  model, or the simulator's :class:`~tunnelqp.simulation.ClockedObstacle`): its own sweep
  (``Obstacle.swept``: translation along the motion's path, rotation and path error as a
  conservative dilation);
* a plain polygon (or an object with only ``at(t)``): :math:`O(t) \oplus \bar B(0,
  v_{max}\Delta t)` (``geometry.conservative_buffer``), valid when no point of the obstacle
  is faster than :math:`v_{max}` = ``v_obs_max``;
* both known (an object and a finite bound below the model's own speed bound
  ``max_point_speed``): the one of smaller area ("whichever is tighter"; both contain the
  sweep when the obstacle respects its bound and its model).  When the bound is not below the
  model's, the model's sweep is kept (it lies within the model's own speed ball).

``v_obs_max = inf`` claims no bound: objects use their own sweep, plain polygons are taken as
standing still over the period (the paper's Assumption 1 for them).

Theorem implemented (continuous-time safety; docs/design/continuous_time.md). Let
:math:`\mathcal S_k` be the sets above for the obstacles dilated by the robot radius, at
:math:`t_k`. Assume (A1') every obstacle's true motion over :math:`[t_k, t_{k+1}]` lies in its
:math:`\mathcal S_k` (its model is true, or its speed is at most ``v_obs_max``) and (A2') the
obstacles do not move so as to catch the robot standing: :math:`p_{k+1} \notin \mathcal S_k
\Rightarrow p_{k+1} \notin \mathcal S_{k+1}`. If :math:`p_0 \notin \mathcal S_0`, the robot
disc is disjoint from every obstacle at every instant :math:`t \ge 0`. Proof (escapes off, the
world built on the sweeps): the controller treats :math:`\mathcal S_k` as the obstacles; its
certified input moves the robot along the segment :math:`[p_k, p_{k+1}]`, which lies in the
tunnel and so outside every :math:`\mathcal S_k` (MPC certificate; the stand-still fallback
keeps :math:`p_k`). For :math:`s\in[t_k,t_{k+1}]`, :math:`p(s)` is on that segment and
:math:`O(s)\oplus\bar B(0,a) \subset\mathcal S_k`, hence :math:`p(s)` is free; (A2') gives the
premise at :math:`k+1`.

When (A2') fails (:math:`p_k \in \mathcal S_k`) with escapes off, the step uses the poses at
:math:`t_k` (the paper's guarantee only). With escapes on (the default),
:class:`~tunnelqp.controller.TunnelController` plans around the whole sweeps of obstacles
coming at it only (below): it certifies the input it applies against the sweeps of
sub-intervals of the period (:func:`escape_phases`: the period split into sub-intervals,
:data:`ESCAPE_PHASES`, the robot's sub-segment of each missing that sub-interval's sweep) or
moves by a certified escape (:func:`tunnelqp.escape.escape_input` against the phases), else it
stands (:class:`PhaseGuard`: the whole period is tried first, the phases are built only when
its segment meets a sweep). Hence, under (A1') alone, every period in which the robot moves
is free of contact, every contact begins while it stands and none is its fault
(``tunnelqp.contacts``; Theorem 2 of docs/design/continuous_time.md).

**Plan on where obstacles head, certify the period within reach** (sixth session,
docs/design/continuous_time.md section 6).  With escapes on (the default) the controller
builds its world from :func:`approaching_sweeps` (the whole sweep of an obstacle coming at
the robot, else its pose swept along its present velocity) and applies the input it finds
(MPC, escape, realignment, car turn) only when its sub-segments miss the period's phases
(:func:`escape_phases`) of every sweep within the robot's reach (:func:`within_reach`; the
reach :math:`\rho_r = \max_{u\in U}\|h(f(x, u)) - h(x)\|`,
:meth:`tunnelqp.robots.Robot.reach`); else a phase-certified escape, else it stands.  What
stays guaranteed, under (A1') alone: every period in which the robot moves is free of
contact at every instant (no sweep within reach: the robot stays in :math:`\bar B(p_k,
\rho_r)`, which misses every sweep; else the phase certificate), so every contact begins
while the robot stands and none is its fault (Theorem 2).  If moreover :math:`p_k \notin
\mathcal S_k` at every sample (the form of (A2') this needs), the robot is free at every
instant.  With escapes off the sweeps are the world (the theorem above).

The convex pieces a body's sweeps are summed from (``Obstacle.cover``) are its exact convex
cover thinned outwards (:data:`COVER_TOLERANCE`): supersets, so every sweep still contains
every pose, with about half the vertices of a disc's 64-gon, which the workspace, path and
escape stages then handle at lower cost.

Many obstacles' sweeps are built at once: :func:`swept_pieces_many` (every hull, move and
convex sum in one kernel, ``geometry.hull.convex_sums``; all phases of a split in one call)
and ``sweepflat.poses_flat`` (the poses at :math:`t` in one shapely call, their flat rings
kept for the centroids and nearest points), the same vertices as the
one-by-one construction; bodies on a straight motion (``Motion.linear_velocity``) are posed
and pathed by array operations with the same products and sums, and the time-independent
data of a recurring sequence of bodies is kept.  The planning hulls come from one certified
kernel (``geometry.hull.ahead_hulls``, GEOS's vertices and order; what it cannot decide goes
to GEOS).  docs/design/aware_step.md: why each shortcut gives the same sets.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import shapely

from tunnelqp.escape import certified_in_phases
from tunnelqp.geometry import conservative_buffer
from tunnelqp.geometry.cover import ring_unions, ring_unions_flat
from tunnelqp.geometry.hull import ahead_hulls, convex_sums
from tunnelqp.geometry.rings import gather_rings, ring_offsets
from tunnelqp.sweepflat import (
    Bodies,
    FlatPoses,
    Timebases,
    body_data,
    classify,
    pose_nearest,
    poses_many,
)

__all__ = ["COVER_TOLERANCE", "DISC_SIDES", "ESCAPE_PHASES", "REACH_MARGIN", "PhaseGuard",
           "approaching_sweeps",
           "escape_phases", "in_reach", "poses_many", "sweep_phases", "swept_obstacles",
           "swept_pieces_many", "within_reach"]

#: Vertices of the regular polygon that stands for a disc in swept sets.
DISC_SIDES = 16
#: Largest distance [m] by which the convex pieces a sweep is built from
#: (``Obstacle.cover``) may exceed the body's exact pieces when their vertices are thinned
#: (``geometry.hull.outer_simplify_rings``: supersets within this, Hausdorff), so that a
#: sweep (a sum with each piece) lies within it of the exact sum and has fewer vertices.
COVER_TOLERANCE = 0.005
#: Unit regular 16-gon (vertex radius 1; the disc of radius cos(pi/16) is inside it).
_DISC_POLYGON = np.column_stack([np.cos(np.arange(DISC_SIDES) * 2 * np.pi / DISC_SIDES),
                                 np.sin(np.arange(DISC_SIDES) * 2 * np.pi / DISC_SIDES)])

#: Splits of the period tried in the continuous-time escape, coarsest first (the robot's
#: sub-segment of each sub-interval must miss that sub-interval's sweep: finer splits admit
#: escapes closer to an obstacle).
ESCAPE_PHASES = (4, 8, 16, 32, 64)
#: Slack [m] on the robot's reach (:func:`in_reach`): a sweep counts as out of reach only
#: when it is farther than the reach plus this (rounding of the distances and of the
#: robot model's displacement).
REACH_MARGIN = 1e-6
#: Relative area excess of its hull below which a body counts as convex in
#: :func:`approaching_sweeps` (else its hull could close a pocket the robot is in).
_CONVEX_TOL = 1e-6
_POLYGON = 3  # shapely.GeometryType.POLYGON
#: Relative bound (8 units of rounding) within which a two-term dot product's sign is
#: decided by ``numpy``'s dot product, as the one-by-one test did (:func:`approaching_sweeps`).
_DOT_SLACK = 8.0 * 2.0**-53
#: Relative slack by which a set's envelope must lie beyond the reach for :func:`in_reach`
#: to skip its distance (far above the rounding of a coordinate difference and of GEOS's
#: point-segment distance, about 1e-15 relative).
_GAP_SLACK = 1e-9
#: Depth [m] inside an obstacle's pose beyond which no split of the period frees the robot
#: (:func:`escape_phases`).
_DEEP = 1e-9


def _sweeps(obstacles: Sequence[Any], intervals: Sequence[tuple[float, float]],
            t_seen: float, v_obs_max: float, keep: Sequence[Any] | None = None,
            poses: Sequence[shapely.Geometry] | None = None,
            tb: Timebases | None = None) -> list[list[shapely.Geometry]]:
    """Per interval ``[t0, t1]`` of ``intervals``, every obstacle's set over it (plain
    polygons were seen at ``t_seen <= t0``); where ``keep[j]`` is not None it is taken as
    is; ``poses`` are the polygons at ``t0`` when known (one interval); ``tb`` the items'
    classification (``sweepflat.classify``) when known.  The pieces of all model sweeps of
    all intervals are built in one kernel call (:func:`_pieces_flat`) and one vectorised
    construction (``geometry.cover.ring_unions_flat``)."""
    v = float(v_obs_max)
    if tb is None:
        tb = classify(obstacles)
    outs: list[list[Any]] = [[None] * len(obstacles) for _ in intervals]
    groups: list[tuple[int, int, list[np.ndarray]]] = []  # (interval, obstacle, pieces)
    for j in tb.rest:
        o = obstacles[j]
        if keep is not None and keep[j] is not None:
            for out in outs:
                out[j] = keep[j]
        elif isinstance(o, shapely.Geometry):
            for out, (_, t1) in zip(outs, intervals, strict=True):
                r_seen = v * (t1 - t_seen)
                out[j] = conservative_buffer(o, r_seen) if 0 < r_seen < math.inf else o
        else:
            for i, (t0, t1) in enumerate(intervals):
                at = poses[j] if poses is not None else None
                if hasattr(o, "swept_pieces"):
                    pieces = o.swept_pieces(t0, t1)
                    if pieces is None:
                        outs[i][j] = at if at is not None else o.at(t0)
                    else:
                        groups.append((i, j, pieces))
                elif hasattr(o, "swept"):
                    outs[i][j] = o.swept(t0, t1)
                else:
                    g = at if at is not None else o.at(t0)
                    r = v * (t1 - t0)
                    outs[i][j] = conservative_buffer(g, r) if 0 < r < math.inf else g
    polys = ring_unions([pc for _, _, pc in groups]) if groups else []
    for (i, j, _), poly in zip(groups, polys, strict=True):
        outs[i][j] = poly
    # obstacles on a timebase: their pieces in one batch
    if keep is None:
        batch, bases, offs = tb.items, tb.bases, tb.clock
    else:
        sel = [i for i, j in enumerate(tb.items) if keep[j] is None]
        for j in tb.items:
            if keep[j] is not None:
                for out in outs:
                    out[j] = keep[j]
        batch = [tb.items[i] for i in sel]
        bases = tuple(tb.bases[i] for i in sel)
        offs = [tb.clock[i] for i in sel]
    if batch:
        nb = len(batch)
        # item (i, j): base j over interval i, on its clock (t0 + off, t1 + off)
        T = (np.asarray(intervals, dtype=float)[:, None, :]
             + np.asarray(offs, dtype=float)[None, :, None]).reshape(-1, 2)
        xy, off, moving, npieces = _pieces_arrays(bases, T, len(intervals),
                                                  tb.info if keep is None else None)
        go = np.flatnonzero(moving).tolist()
        for k, g in zip(go, ring_unions_flat(xy, off, [npieces[k] for k in go]), strict=True):
            outs[k // nb][batch[k % nb]] = g
        for k in np.flatnonzero(~moving).tolist():
            i, jj = k // nb, batch[k % nb]
            outs[i][jj] = poses[jj] if poses is not None else obstacles[jj].at(intervals[i][0])
    cand = tb.swept if keep is None else [j for j in tb.swept if keep[j] is None]
    for out, (t0, t1) in zip(outs, intervals, strict=True):
        _balls(obstacles, out, t0, t1, v, cand, poses)
    return outs


def _balls(obstacles: Sequence[Any], out: list[Any], t0: float, t1: float, v: float,
           cand: list[int], poses: Sequence[shapely.Geometry] | None) -> None:
    r"""Where the ball :math:`O(t_0) \oplus \bar B(0, v (t_1 - t_0))` is the tighter set
    (module docstring), it replaces the model's sweep in ``out``; ``cand``: the obstacles
    with a model sweep that is not kept (``Timebases.swept``)."""
    r = v * (t1 - t0)
    if not r < math.inf:
        return

    def at(j: int) -> shapely.Geometry:
        return poses[j] if poses is not None else obstacles[j].at(t0)

    # The ball may be the tighter one: only when the bound is below the model's own, and it
    # is built only when it can be: its area is at most |O| + perimeter r + pi r^2 (Steiner;
    # the buffer's polygonisation adds a little), i.e. no duplicate dilation.  With the poses
    # known, the areas of all candidates first, in one call (a large bound rules every one
    # out); else the speeds first (no pose to compute for a model faster than the bound).
    # The bound is at least pi r^2 (a float sum of non-negative terms, that one last), so
    # once pi r^2 covers every sweep's area no ball is tighter (no speed, pose or perimeter).
    if not cand:
        return
    sw = np.empty(len(cand), dtype=object)
    sw[:] = [out[j] for j in cand]
    area = shapely.area(sw)
    if math.pi * r * r >= float(area.max()):
        return
    if poses is None:
        fast = [i for i, j in enumerate(cand) if v < _speed(obstacles[j], t0, t1)]
        cand, sw, area = [cand[i] for i in fast], sw[fast], area[fast]
    if not cand:
        return
    g = np.empty(len(cand), dtype=object)
    g[:] = [at(j) for j in cand]
    steiner = shapely.area(g) + shapely.length(g) * r + math.pi * r * r
    for i in np.flatnonzero(steiner < area).tolist():
        if poses is not None and not v < _speed(obstacles[cand[i]], t0, t1):
            continue
        ball = conservative_buffer(g[i], r) if r > 0 else g[i]
        if shapely.area(ball) < area[i]:
            out[cand[i]] = ball


def _speed(o: Any, t0: float, t1: float) -> float:
    """The model's bound of the speed of every point of ``o`` over ``[t0, t1]``."""
    return o.max_point_speed(t0, t1) if hasattr(o, "max_point_speed") else math.inf


def swept_pieces_many(items: Sequence[tuple[Any, float, float]]
                      ) -> list[list[np.ndarray] | None]:
    """``Obstacle.swept_pieces`` of many ``(obstacle, t0, t1)`` at once (:func:`_pieces_flat`:
    every hull, move and convex sum in one kernel, the arithmetic of the one-by-one
    construction): per item its closed CCW pieces, None when it does not move."""
    xy, off, moving, npieces = _pieces_flat(items)
    out: list[list[np.ndarray] | None] = [None] * len(items)
    offl = off.tolist()
    r = 0
    for j in np.flatnonzero(moving).tolist():
        out[j] = [xy[offl[r + i]:offl[r + i + 1]] for i in range(npieces[j])]
        r += npieces[j]
    return out




def _pieces_flat(items: Sequence[tuple[Any, float, float]]
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[int]]:
    """The pieces of the sweeps of many ``(obstacle, t0, t1)``, flat: ``(xy, offsets,
    moving, npieces)``, the closed CCW rings ``xy[offsets[r]:offsets[r + 1]]`` of the items
    with ``moving[j]``, in item order, ``npieces[j]`` each (:func:`_pieces_arrays`)."""
    T = np.array([(t0, t1) for _, t0, t1 in items], dtype=float).reshape(-1, 2)
    return _pieces_arrays(tuple(o for o, _, _ in items), T)


def _pieces_arrays(bodies: tuple[Any, ...], T: np.ndarray, m: int = 1,
                   info: Bodies | None = None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[int]]:
    """:func:`_pieces_flat` of the items ``(B[j], T[j, 0], T[j, 1])``, ``B = bodies * m``
    (the items of ``m`` intervals: the data of ``bodies``, kept, repeated; ``info`` its
    ``sweepflat.body_data`` when known).

    Per item its path and pose (``motion.path``, ``pose``; rotated: its placed cover), then
    every hull, move and convex sum in one kernel (``geometry.hull.convex_sums``).  Items
    whose motion is :math:`d(t) = v t` without rotation (``Motion.linear_velocity``) get
    their path :math:`(v t_0, v t_1)` and pose :math:`c_0 + v t_0` from one array
    operation each (the products and sums ``displacement`` and ``pose`` compute)."""
    info = (body_data(bodies) if info is None else info).tiled(m)
    bodies = info.bodies
    n = len(bodies)
    groups = info.groups
    moving = np.zeros(n, dtype=bool)
    if not groups:
        return np.zeros((0, 2)), np.zeros(1, dtype=np.int64), moving, [0] * n
    Tg = T[groups]
    if not np.all(Tg[:, 1] > Tg[:, 0]):  # (an empty interval: no sweep) not on the fast path
        npieces = [0] * n
        empty = set(np.asarray(groups)[Tg[:, 1] <= Tg[:, 0]].tolist())
        keep = [j for j in range(n) if j not in empty]
        xy, off, mv, npc = _pieces_arrays(tuple(bodies[j] for j in keep), T[keep])
        for k, j in enumerate(keep):
            moving[j], npieces[j] = mv[k], npc[k]
        return xy, off, moving, npieces
    ng = len(groups)
    shift = np.zeros((ng, 4))
    scales = np.zeros(ng)
    plen = np.full(ng, 2, dtype=np.int64)
    paths: dict[int, np.ndarray] = {}
    V = info.stack
    for g in info.other:
        o = bodies[groups[g]]
        t0, t1 = T[groups[g]].tolist()
        motion = o.motion
        pts, err = motion.path(t0, t1)
        margin = abs(motion.rotation_rate) * (t1 - t0) * o.body_radius + err
        c, theta = o.pose(t0)
        ref = o.reference
        if theta == 0.0:  # (ring - ref) @ I + c = (ring - ref) + c, exactly: in the kernel
            shift[g] = (ref[0], ref[1], c[0], c[1])
        else:
            if V is info.stack:
                V = V.copy()
            V[info.rows[g]:info.rows[g + 1]] = np.vstack(o.placed_cover(t0))
        paths[g] = pts
        plen[g] = len(pts)
        scales[g] = margin / math.cos(math.pi / DISC_SIDES) if margin > 0 else 0.0
    poff = ring_offsets(plen.tolist())
    P = np.empty((int(poff[-1]), 2))
    for g, pts in paths.items():
        P[poff[g]:poff[g + 1]] = pts
    if len(info.lin):
        lt = Tg[info.lin]
        D0 = info.lin_v * lt[:, :1]  # displacement(t) = v * t
        at = poff[info.lin]
        P[at], P[at + 1] = D0, info.lin_v * lt[:, 1:]
        shift[info.lin, :2], shift[info.lin, 2:] = info.lin_ref, info.lin_ref + D0
    S, off, mv = convex_sums(V, info.voff, info.vgroup, shift, P, poff, scales, _DISC_POLYGON)
    sizes = np.diff(off)
    mv = np.asarray(mv, dtype=bool)
    at = info.groups_at[mv]
    moving[at] = True
    npieces = np.zeros(n, dtype=np.int64)
    npieces[at] = info.npieces_at[mv]
    return S, ring_offsets(sizes[sizes > 0]), moving, npieces.tolist()



def swept_obstacles(obstacles: Sequence[Any], t: float, dt: float, v_obs_max: float,
                    poses: Sequence[shapely.Geometry] | None = None,
                    tb: Timebases | None = None) -> list[shapely.Geometry]:
    """Sets containing each obstacle's poses over ``[t, t + dt]`` (module docstring).

    Parameters
    ----------
    obstacles : sequence
        Shapely polygons at time ``t`` or objects with ``at(t)`` (and optionally
        ``swept(t0, t1)``, ``swept_pieces(t0, t1)``), already dilated by the robot radius.
    t, dt : float
        Decision time and sampling period [s].
    v_obs_max : float
        Speed bound of every obstacle point [m/s], ``>= 0``; ``inf`` for none.
    poses : sequence of shapely geometries, optional
        The obstacles' polygons at ``t`` when already computed (not computed again).
    tb : Timebases, optional
        The items' classification (``sweepflat.classify``, made by ``poses_flat``) when
        already made.
    """
    t, dt = float(t), float(dt)
    return _sweeps(obstacles, [(t, t + dt)], t, v_obs_max, poses=poses, tb=tb)[0]


def within_reach(swept: Sequence[shapely.Geometry], poses: Sequence[shapely.Geometry],
                 p: np.ndarray, reach: float, near: np.ndarray | None = None) -> np.ndarray:
    r"""The sweeps that the robot can meet in the period; the others replaced by the poses.

    A robot at :math:`p` whose displacement over the period is at most ``reach``
    (:math:`\rho_r`) stays in the disc :math:`\bar B(p, \rho_r)` throughout it (explicit
    Euler: it runs the segment :math:`[p_k, p_{k+1}]` with :math:`\|p_{k+1} - p\| \le
    \rho_r`).  A sweep :math:`\mathcal S_j` farther than :math:`\rho_r` (plus
    :data:`REACH_MARGIN`) from :math:`p` is therefore missed by every input of the period,
    whatever the controller certifies against it, and in its place the obstacle's pose at
    :math:`t`, :math:`O_j(t) \subset \mathcal S_j`, is enough: the set handed to the
    workspace is

    .. math::
        \mathcal S'_j = \begin{cases} \mathcal S_j & d(p, \mathcal S_j) \le \rho_r \\
        O_j(t) & \text{else,} \end{cases}

    and a segment from :math:`p` that misses every :math:`\mathcal S'_j` misses every
    :math:`\mathcal S_j` (those farther than :math:`\rho_r` cannot be reached): the sets
    the controller certifies its input against (docs/design/continuous_time.md, section 6).

    Parameters
    ----------
    swept, poses : sequences of shapely geometries
        Each obstacle's period set and its pose at ``t`` (``poses[j]`` inside
        ``swept[j]``).
    p : ndarray, shape (2,)
        The robot's position.
    reach : float
        Upper bound [m] of the robot's displacement over the period (every admissible input).
    near : ndarray of bool, optional
        :func:`in_reach` of ``swept``, when the caller has it (the distances are measured
        once for this and :func:`escape_phases`).

    Returns
    -------
    ndarray of object
        ``swept[j]`` where within reach, else ``poses[j]``.
    """
    out = _objects(swept, fresh=True)
    if len(out):
        if near is None:
            near = in_reach(out, p, reach)
        for j in np.flatnonzero(~near).tolist():
            out[j] = poses[j]
    return out


def in_reach(swept: Sequence[shapely.Geometry], p: np.ndarray, reach: float) -> np.ndarray:
    r"""Which of the sets ``swept`` a robot at ``p`` can meet in the period: those within
    ``reach`` (:math:`\rho_r`) plus :data:`REACH_MARGIN` of ``p`` (boolean mask), the one
    owner of that rule (:func:`within_reach` keeps these sweeps, :func:`escape_phases`
    splits them).  GEOS measures only the sets whose envelope comes within that distance
    of ``p`` (the others are farther: the mask is GEOS's distance rule for every set;
    docs/design/aware_step.md, fourteenth session)."""
    if not len(swept):
        return np.zeros(0, dtype=bool)
    arr = _objects(swept)
    r = float(reach) + REACH_MARGIN
    px, py = float(p[0]), float(p[1])
    # Only the sets whose envelope comes within r of p are measured: every point of a set
    # lies at least its envelope's gap from p along x or y, so a gap beyond r (by
    # _GAP_SLACK, far above the rounding of the gap and of GEOS's distance) means a
    # distance GEOS finds beyond r too (an empty set's gap is not a number: measured)
    b = shapely.bounds(arr)
    gap = np.maximum(np.maximum(b[:, 0] - px, px - b[:, 2]), np.maximum(b[:, 1] - py, py - b[:, 3]))
    near = ~(gap > r + _GAP_SLACK * (1.0 + abs(px) + abs(py) + r))
    at = np.flatnonzero(near)
    if len(at):
        d = shapely.distance(arr[at], shapely.Point(px, py))
        near[at] = ~(d > r)  # (a distance that is not a number: in reach)
    return near


def _objects(items: Sequence[Any], fresh: bool = False) -> np.ndarray:
    """``items`` as a one-dimensional object array: itself when it is one (a copy when
    ``fresh``: the caller writes into it)."""
    if isinstance(items, np.ndarray) and items.dtype == object and items.ndim == 1:
        return items.copy() if fresh else items
    arr = np.empty(len(items), dtype=object)
    arr[:] = list(items)
    return arr


def approaching_sweeps(obstacles: Sequence[Any], swept: Sequence[shapely.Geometry],
                       poses: Sequence[shapely.Geometry], p: np.ndarray, t: float, dt: float,
                       estimate: Any = None, flat: FlatPoses | None = None,
                       tb: Timebases | None = None) -> np.ndarray:
    r"""The planning sets of the sweeps (of :func:`within_reach`): whole for obstacles coming
    at the robot, else the pose swept along its present velocity.

    A planning choice, not a certificate (the controller certifies its input against every
    sweep within reach).  With :math:`v_j` the velocity at :math:`t` of obstacle :math:`j`'s
    point :math:`q` nearest to :math:`p` (its motion model's ``point_velocity``; for a plain
    polygon the velocity estimate ``estimate``, a :class:`tunnelqp.velocity.VelocityEstimate`):
    the obstacle is *coming* when :math:`v_j \cdot (p - q) > 0`, and its whole sweep stays;
    else the set is :math:`\operatorname{hull}(O_j(t) \cup (O_j(t) + v_j \Delta t))`, where it
    is heading if it keeps its velocity (for a straight motion the exact sweep up to the
    hull), which drops the part of a speed-cap ball (a social-force walker's unknown future)
    that lies behind or beside a walker that walks away or passes.  No velocity known, or a
    non-convex body (its hull could close a pocket the robot is in): the whole sweep.
    ``flat``: the poses' flat rings (``sweepflat.poses_flat``), when known (the nearest
    points and the hulls' rings read from them, the same floats); ``tb``: the items'
    classification (``sweepflat.classify``), when known.
    """
    sw = swept.tolist() if isinstance(swept, np.ndarray) else list(swept)
    out = _objects(swept, fresh=True)
    cand = [j for j, (s, o) in enumerate(zip(sw, poses, strict=True)) if s is not o]
    if not cand:
        return out
    p = np.asarray(p, dtype=float)
    body = np.empty(len(cand), dtype=object)
    body[:] = [poses[j] for j in cand]
    near = pose_nearest(body, cand, flat, p, len(poses))  # q_j (shortest_line's, on O_j)
    # the velocities: of a model at its point q_j (on its clock), else the estimate's
    if tb is None:
        tb = classify(obstacles)
    known: list[int] = []  # (indices into cand of the obstacles with a velocity)
    model: list[int] = []  # (their rows of a model's velocity, its base and time)
    bases: list[Any] = []
    times: list[float] = []
    for k, j in enumerate(cand):
        i = tb.at[j]
        if i >= 0:
            model.append(len(known))
            bases.append(tb.bases[i])
            times.append(t + tb.clock[i])
        elif estimate is None or not bool(estimate.known[j]):
            continue
        known.append(k)
    if not known:
        return out
    if len(model) == len(known):
        V = _point_velocities(bases, near[known], times)
    else:
        V = np.asarray(estimate.velocities, dtype=float)[[cand[k] for k in known]]
        if model:
            V[model] = _point_velocities(bases, near[[known[r] for r in model]], times)
    D = p - near[known]
    # v . (p - q) <= 0: not coming.  Elementwise, and where the sum is within rounding of
    # zero (the dot product may round otherwise) the dot product itself decides
    a, c = V[:, 0] * D[:, 0], V[:, 1] * D[:, 1]
    dot = a + c
    for i in np.flatnonzero(np.abs(dot) <= _DOT_SLACK * (np.abs(a) + np.abs(c))).tolist():
        dot[i] = float(V[i] @ D[i])
    away = dot <= 0.0
    if not np.any(away):
        return out
    rows = [known[i] for i in np.flatnonzero(away).tolist()]
    b = body[rows]
    V = V[away]
    moves = np.any(V != 0.0, axis=1)
    # the hulls in one kernel (GEOS's vertices and order, certified turns); what it
    # cannot decide for certain (or a body that is not one polygon) goes to GEOS
    ok = np.zeros(len(b), dtype=bool)
    rings = _rings([cand[k] for k in rows], b, flat, len(poses))
    if rings is not None:
        convex, ok, xy, off = ahead_hulls(*rings, shapely.area(b), V * dt, moves, _CONVEX_TOL)
        for k in np.flatnonzero(ok & convex & ~moves).tolist():
            out[cand[rows[k]]] = poses[cand[rows[k]]]
        built = np.flatnonzero(ok & convex & moves)
        if len(built):  # (the kernel's closed rings are those of ``built``, in order)
            ahead = shapely.from_ragged_array(shapely.GeometryType.POLYGON, xy, (
                ring_offsets(off[built + 1] - off[built]),
                np.arange(len(built) + 1, dtype=np.int64)))
            for k, g in zip(built.tolist(), ahead.tolist(), strict=True):
                out[cand[rows[k]]] = g
    left = np.flatnonzero(~ok)
    if len(left):
        for k, g in zip(left.tolist(), _ahead_geos(b[left], V[left], dt), strict=True):
            if g is not None:
                out[cand[rows[k]]] = g
    return out


def _point_velocities(bases: list[Any], q: np.ndarray, t: list[float]) -> np.ndarray:
    """The models' ``point_velocity`` of ``(bases[i], q[i], t[i])`` (``(k, 2)``): by their
    batched form (``Obstacle.point_velocities``, reached through the first base: this
    module sits below the obstacles) when the first has one, else one by one."""
    batched = getattr(bases[0], "point_velocities", None)
    if batched is not None:
        return batched(bases, q, t)
    return np.array([b.point_velocity(q[i], t[i]) for i, b in enumerate(bases)],
                    dtype=float).reshape(-1, 2)


def _rings(which: list[int], b: np.ndarray, flat: FlatPoses | None, n: int
           ) -> tuple[np.ndarray, np.ndarray] | None:
    """The exterior rings (flat: coordinates, offsets) of the polygons ``b`` (the poses
    ``which``), from ``flat`` when it holds every pose (``n`` of them), else read from GEOS
    (without holes the polygons' own coordinates, no ring copies); None when one is not a
    polygon."""
    at = None if flat is None else flat.ring_of(n)
    if at is not None:
        return gather_rings(flat.xy, flat.offsets, at[which])
    if not np.all(shapely.get_type_id(b) == _POLYGON):
        return None
    ring = shapely.get_exterior_ring(b) if np.any(shapely.get_num_interior_rings(b)) else b
    return shapely.get_coordinates(ring), ring_offsets(shapely.get_num_coordinates(ring))


def _ahead_geos(body: np.ndarray, V: np.ndarray, dt: float) -> list[Any]:
    r""":func:`approaching_sweeps`' sets of the ``body`` polygons moving at ``V`` by GEOS:
    per body None (not convex: the whole sweep stays), the body (convex, not moving) or
    :math:`\operatorname{hull}(H \cup (H + v \Delta t))`, :math:`H` its hull."""
    res: list[Any] = [None] * len(body)
    hull = shapely.convex_hull(body)
    convex = shapely.area(hull) <= (1.0 + _CONVEX_TOL) * shapely.area(body)  # else a pocket
    moves = convex & np.any(V != 0.0, axis=1)
    for k in np.flatnonzero(convex & ~moves).tolist():
        res[k] = body[k]
    if np.any(moves):
        # hull(H u (H + v dt)) of a convex H: the hull of both vertex sets, all at once
        h = hull[moves]
        xy = shapely.get_coordinates(h)
        n = shapely.get_num_coordinates(h)
        idx = np.repeat(np.arange(len(h)), n)
        shift = np.repeat(V[moves] * dt, n, axis=0)
        both = np.concatenate([idx, idx])
        order = np.argsort(both, kind="stable")
        pts = np.concatenate([xy, xy + shift])[order]
        # (a line string through the points: its hull is theirs, and its indexed
        # construction is vectorised)
        ahead = shapely.convex_hull(shapely.linestrings(pts, indices=both[order]))
        for k, g in zip(np.flatnonzero(moves).tolist(), ahead, strict=True):
            res[k] = g
    return res


def sweep_phases(obstacles: Sequence[Any], t: float, dt: float, v_obs_max: float, n: int,
                 swept: Sequence[shapely.Geometry] | None = None,
                 near: np.ndarray | None = None,
                 first: np.ndarray | None = None) -> list[np.ndarray]:
    r"""The sets of :func:`swept_obstacles` over each of ``n`` equal sub-intervals
    :math:`[t + i h, t + (i + 1) h]`, :math:`h = \Delta t / n` (a plain polygon, seen at
    ``t``, dilated by :math:`v_{max}(i + 1) h`): one object array per phase, for
    :func:`tunnelqp.escape.escape_input`.  Under (A1') the obstacle is inside phase
    :math:`i`'s set throughout its sub-interval.  Obstacles not ``near`` keep their whole
    period's set ``swept`` in every phase (it contains each phase's).  ``first``: phase 0
    when already built (the same sets)."""
    t, h = float(t), float(dt) / n
    keep = None if near is None else [None if near[j] else swept[j]
                                      for j in range(len(obstacles))]
    out = [] if first is None else [first]
    for sets in _sweeps(obstacles, [(t + i * h, t + (i + 1) * h) for i in range(len(out), n)],
                        t, v_obs_max, keep):
        ph = np.empty(len(obstacles), dtype=object)
        ph[:] = sets
        out.append(ph)
    return out


def escape_phases(obstacles: Sequence[Any], swept: Sequence[shapely.Geometry],
                  p: np.ndarray, reach: float, t: float, dt: float,
                  v_obs_max: float, poses: Sequence[shapely.Geometry] | None = None,
                  near: np.ndarray | None = None) -> list[np.ndarray] | None:
    """Phases for a continuous-time escape of a robot at ``p`` inside a sweep, else None.

    Only obstacles whose period set ``swept`` is within ``reach`` (the robot's largest
    displacement in the period) of ``p`` are split (the others cannot be met): ``near``,
    :func:`in_reach` of ``swept`` (given by a caller that has it, as
    :func:`within_reach`'s).  The split is
    the coarsest of :data:`ESCAPE_PHASES` whose first phase misses ``p`` (an escape starts
    from ``p``; the first phase tends to the poses at ``t`` as it shortens); None when even
    the finest does not (the robot touches an obstacle now).  ``swept`` may hold the poses of
    obstacles out of reach in place of their sweeps (:func:`within_reach`): no sub-segment
    can meet those, so their phases need not contain them.

    With the ``poses`` at ``t`` given, a robot more than :data:`_DEEP` inside the pose of an
    obstacle within reach gets None at once: every split's first phase contains that pose
    (a sweep contains the pose at its interval's start; the polygons differ from the sets
    by rounding far below it), so none misses ``p``.
    """
    pt = shapely.Point(p)
    if near is None:
        near = in_reach(swept, p, reach)
    if poses is not None and np.any(near):
        body = np.asarray(poses, dtype=object)[near]
        inside = body[shapely.contains_xy(body, float(p[0]), float(p[1]))]
        if len(inside) and float(shapely.distance(shapely.boundary(inside), pt).max()) > _DEEP:
            return None
    for n in ESCAPE_PHASES:
        if n == ESCAPE_PHASES[0]:  # (the split that nearly always serves: built in one batch)
            phases = sweep_phases(obstacles, t, dt, v_obs_max, n, swept, near)
            first = phases[0]  # (the same sets as phase 0 alone: the same interval)
        else:
            first = sweep_phases(obstacles, t, dt / n, v_obs_max, 1, swept, near)[0]
        if not np.any(near) or float(shapely.distance(first[near], pt).min()) > 0.0:
            if n == ESCAPE_PHASES[0]:
                return phases
            return sweep_phases(obstacles, t, dt, v_obs_max, n, swept, near, first)
    return None


class PhaseGuard:
    r"""What a velocity-aware step's applied input must miss when a sweep is within the
    robot's reach: the sets :math:`\mathcal S'_j` of :func:`within_reach` (``swept``) and,
    built only when asked for, their phases (:func:`escape_phases`).

    :meth:`certifies` tries the whole period first: a segment :math:`[p_k, p_{k+1}]` that
    misses every :math:`\mathcal S'_j` is free at every instant of the period (the robot is
    on it throughout, every obstacle within reach inside :math:`\mathcal S_j =
    \mathcal S'_j` throughout, the others out of reach; :func:`within_reach`), which is the
    one-phase case of the phase certificate (``escape.certified_in_phases`` with the single
    phase ``swept``).  Only when that fails are the phases built and the sub-segments tested
    against them (a finer split admits moves closer to an obstacle).  Both certificates are
    valid, so accepting either keeps Theorem 2.  A phase set is the sweep over a
    sub-interval, inside the period's set up to the rounding of the sub-interval's ends
    and, on a curved path, its chords' own margins: only there could the period certify an
    input the phases refuse (safely), and the recorded decisions are the eager ones
    (docs/design/aware_step.md), without the phases in most guarded steps.
    """

    __slots__ = ("_args", "_built", "_phases", "inside", "swept")

    def __init__(self, obstacles: Sequence[Any], swept: np.ndarray, p: np.ndarray,
                 reach: float, t: float, dt: float, v_obs_max: float,
                 poses: Sequence[shapely.Geometry], near: np.ndarray) -> None:
        self.swept = swept
        #: whether the robot is inside one of the sets (A2' fails: it escapes first)
        self.inside = bool(np.any(shapely.intersects_xy(swept, float(p[0]), float(p[1]))))
        self._args = (obstacles, swept, p, reach, t, dt, v_obs_max, poses, near)
        self._built = False
        self._phases: list[np.ndarray] | None = None

    @property
    def built(self) -> bool:
        """Whether the phases have been built (:attr:`phases` asked for)."""
        return self._built

    @property
    def phases(self) -> list[np.ndarray] | None:
        """:func:`escape_phases` of the step (built on first use), None when no split frees
        the robot."""
        if not self._built:
            self._phases = escape_phases(*self._args)
            self._built = True
        return self._phases

    def certifies(self, robot: Any, x: np.ndarray, u: np.ndarray, dt: float) -> bool:
        """Whether ``u`` is certified in continuous time: it stands, or its segment misses
        the whole period's sets, or its sub-segments miss the phases (class docstring)."""
        return (certified_in_phases(robot, x, u, dt, [self.swept])
                or certified_in_phases(robot, x, u, dt, self.phases))

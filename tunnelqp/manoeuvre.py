r"""A car's certified manoeuvre search: the turn planned as one sequence of inputs.

A multi-point turn of local rules (:class:`tunnelqp.turn.MultipointTurn`: each leg's gear,
sense and length chosen at its start from the chord to a path point) wastes its legs where
that chord swings with the car (legs that retrace each other), where the room leaves legs of
one step, or where the legs meet a doorway from the side (docs/design/liveness.md,
mechanism 40).  In a world that stands still the turn can instead be *searched*: a small
hybrid A* over the car's own model from its state to a hand-back state.

*Model and primitives.*  The kinematic bicycle :math:`x = (p_x, p_y, \theta, \delta)`,
:math:`u = (v, \dot\delta)`, explicit Euler over one control period :math:`\Delta t`
(:meth:`tunnelqp.robots.Bicycle.f`, bit for bit):

.. math::

    x^+ = x + \Delta t\,[v\cos\theta,\ v\sin\theta,\ v\tan\delta/L,\ \dot\delta].

A primitive is one period with :math:`v \in \{+v_f, -v_r, 0\}` and :math:`\dot\delta \in
\{-\dot\delta_{max}, 0, +\dot\delta_{max}\}`, the rate clipped so that :math:`|\delta^+| \le
\delta_{max}` (standing still with the wheel still is left out): 8 children a node.

*Search.*  Weighted A* (weight ``PLAN_WEIGHT``) on the time (one per period): a node is
closed per cell of a lattice on :math:`(p_x, p_y, \theta, \delta)` (``PLAN_CELL``,
``PLAN_HEADING_CELLS``, ``PLAN_STEER_CELL``; the first arrival in a cell wins, as hybrid A*),
nodes farther than ``PLAN_REACH`` from the start or deeper than ``PLAN_DEPTH`` are not
expanded, and at most ``PLAN_NODES`` nodes are, in chunks between which the budget clock
(:func:`tunnelqp.clock.now`) is read against the search's budget (the controller's
``plan_budget``, :class:`~tunnelqp.params.ControllerParams`; the frozen clock never stops it:
deterministic).  The hand-back set, on the reference path :math:`r_0 \dots r_m` of the step
the search starts at (a fixed polyline: the chord of each step, which swings with the car
where the path bends just ahead, is what the legs of local rules chased), is

.. math::

    d(p, [r_j, r_{j+1}]) \le d_{on},\qquad e_n < a,\qquad |\delta| \le a,\qquad
    d(p, O) \ge k_h:

the car faces the way (:func:`tunnelqp.facing.faces_way`: within :math:`d_{on}` =
``PLAN_ON_PATH`` of the path's nearest segment :math:`[r_j, r_{j+1}]`, its heading within
:math:`a` = ``ALIGNED`` of the path's own way ``PLAN_ALONG`` along), wheel centred, and
:math:`k_h` the clearance the MPC needs: a state from which plain path following takes over
(a hand-back facing a path point 1.5 m away handed back where the path left sideways, and
the turn restarted at once; docs/design/liveness.md §40, §46).
The heuristic, in periods, is the largest of the rotation, the distance to the
path and the steering still missing, each at its full rate:
:math:`\max\big((|e| - a)/(v\kappa_{max}\Delta t),\ (d - d_{on})/(v\Delta t),\
(|\delta| - a)/(\dot\delta_{max}\Delta t)\big)`.

*Certificate.*  A primitive from :math:`x` (position :math:`p`, clearance :math:`c`) is kept
only when its segment :math:`[p, p^+]` misses every obstacle edge and :math:`p^+` lies at
least :math:`\min(k, c)` from them (:math:`k` the turn's ``keep``), the test of
:func:`tunnelqp.escape.turn_step`.  In the search that is measured on the boundary edges of
the obstacles near the start (numba, a margin of ``PLAN_PAD`` beyond the bounds; the start is
outside every obstacle and no segment meets an edge, so every position stays outside); the
plan found is then certified primitive by primitive with :func:`tunnelqp.escape.moves_clear`
(GEOS, the turn's own test) and the state bounds, and thrown away when one fails; and each
input is certified again, by the same test on the obstacles of its own step, before it is
applied (:class:`ManoeuvrePlan`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import shapely

from tunnelqp import clock
from tunnelqp.compilecache import kernel
from tunnelqp.escape import clearance, step_certified
from tunnelqp.facing import ALIGNED, PLAN_ALONG, PLAN_ON_PATH, faces_way, near_error
from tunnelqp.geometry.predicates import point_segment_d2, segment_segment_d2

__all__ = [
    "PLAN_ALONG",
    "PLAN_BUDGET",
    "PLAN_DEPTH",
    "PLAN_NODES",
    "PLAN_ON_PATH",
    "PLAN_REACH",
    "ManoeuvrePlan",
    "certified",
    "edge_d2",
    "plan_manoeuvre",
    "search_chunk",
    "warm_up",
]

#: Nodes a search expands at most, and expansions between two reads of the budget clock.
PLAN_NODES = 12000
_CHUNK = 500
#: Default budget-clock seconds a search may take (``ControllerParams.plan_budget``; read
#: between chunks, never under ``frozen``).
PLAN_BUDGET = 0.02
#: Periods a plan lasts at most.
PLAN_DEPTH = 100
#: Distance [m] from the start beyond which no node is expanded.
PLAN_REACH = 1.2
#: Lattice of the closed set: position cell [m], heading cells per turn, steering cell [rad].
PLAN_CELL = 0.05
PLAN_HEADING_CELLS = 72
PLAN_STEER_CELL = 0.1
#: Weight of the heuristic (weighted A*: a plan within this factor of the shortest).
PLAN_WEIGHT = 2.5
#: Margin [m] of the search's own clearance tests beyond the certificate's bounds (GEOS and
#: the kernel round differently; the plan is certified by GEOS afterwards).
PLAN_PAD = 1e-7
_HASH_EMPTY = -1


@kernel
def edge_d2(px, py, edges):
    """Squared distance from (px, py) to the nearest edge of ``edges`` (n, 4)."""
    best = math.inf
    for j in range(edges.shape[0]):
        d2 = point_segment_d2(px, py, edges[j, 0], edges[j, 1], edges[j, 2], edges[j, 3])
        if d2 < best:
            best = d2
    return best


@kernel(internal=True)
def _misses_edges(ax, ay, bx, by, edges):
    """Whether the segment [a, b] keeps more than ``PLAN_PAD`` from every edge."""
    pad2 = PLAN_PAD * PLAN_PAD
    for j in range(edges.shape[0]):
        if segment_segment_d2(ax, ay, bx, by, edges[j, 0], edges[j, 1], edges[j, 2],
                              edges[j, 3]) <= pad2:
            return False
    return True


@kernel(internal=True)
def _cell_key(x, x0, cell, n_heading, steer_cell):
    """The lattice cell of state ``x`` (relative to the start ``x0``) as one int64."""
    ix = math.floor((x[0] - x0[0]) / cell) + 1024
    iy = math.floor((x[1] - x0[1]) / cell) + 1024
    th = x[2] % (2.0 * math.pi)
    it = math.floor(th / (2.0 * math.pi) * n_heading) % n_heading
    idl = math.floor(x[3] / steer_cell + 0.5) + 64
    return ((ix * 2048 + iy) * 1024 + it) * 128 + idl


@kernel(internal=True)
def _closed_insert(table, key):
    """Insert ``key`` into the open-addressing set ``table``; False when it was there."""
    mask = table.shape[0] - 1
    h = (key * 0x9E3779B1) & mask
    while table[h] != _HASH_EMPTY:
        if table[h] == key:
            return False
        h = (h + 1) & mask
    table[h] = key
    return True


@kernel(internal=True)
def _heap_push(hf, hi, n, f, i):
    """Push (f, i) on the binary min-heap ``hf``/``hi`` of size ``n`` (ties: smaller i)."""
    k = n
    hf[k] = f
    hi[k] = i
    while k > 0:
        p = (k - 1) // 2
        if hf[p] < hf[k] or (hf[p] == hf[k] and hi[p] < hi[k]):
            break
        hf[p], hf[k] = hf[k], hf[p]
        hi[p], hi[k] = hi[k], hi[p]
        k = p
    return n + 1


@kernel(internal=True)
def _heap_pop(hf, hi, n):
    """Pop the least entry of the heap of size ``n``: (its node, the new size)."""
    top = hi[0]
    n -= 1
    hf[0] = hf[n]
    hi[0] = hi[n]
    k = 0
    while True:
        a = 2 * k + 1
        b = a + 1
        m = k
        if a < n and (hf[a] < hf[m] or (hf[a] == hf[m] and hi[a] < hi[m])):
            m = a
        if b < n and (hf[b] < hf[m] or (hf[b] == hf[m] and hi[b] < hi[m])):
            m = b
        if m == k:
            break
        hf[m], hf[k] = hf[k], hf[m]
        hi[m], hi[k] = hi[k], hi[m]
        k = m
    return top, n


@kernel
def search_chunk(S, parent, U, depth, clear, hf, hi, table, count, edges, model,
                 path, goal, limits, chunk):
    """Expand at most ``chunk`` nodes of the search (module docstring); resumable.

    ``S`` (cap, 4) states, ``parent``, ``U`` (cap, 2) the input that made each, ``depth``,
    ``clear`` per node; ``hf``/``hi`` the open heap; ``table`` the closed cells;
    ``count`` = (nodes, heap size, expanded, result node or -1).  ``model`` = (L,
    delta_max, rate_max, v_forward, v_reverse, dt, x_lo_0, x_hi_0, x_lo_1, x_hi_1),
    ``goal`` = (near chord ``PLAN_ALONG``, ``PLAN_ON_PATH``, aligned (the wheel's bound
    and the heuristic's), hand-back clearance, floor k; the heading test is
    :func:`tunnelqp.facing.faces_way`), ``limits`` = (reach,
    max depth, weight, max nodes, cell, heading cells, steering cell).  Returns 1 found
    (``count[3]`` the node), 0 still searching, -1 exhausted or at the node cap."""
    wb, lock, rate, vf, vr, dt = model[0], model[1], model[2], model[3], model[4], model[5]
    along, d_on, aligned, hand, floor = goal[0], goal[1], goal[2], goal[3], goal[4]
    reach, max_depth, weight = limits[0], int(limits[1]), limits[2]
    max_nodes, cell, n_head, steer_cell = int(limits[3]), limits[4], int(limits[5]), limits[6]
    turn_step = vf * math.tan(lock) / wb * dt
    steer_step = rate * dt
    cap = S.shape[0]
    x0 = S[0]
    for _ in range(chunk):
        if count[1] == 0 or count[2] >= max_nodes:
            return -1
        i, count[1] = _heap_pop(hf, hi, count[1])
        if not _closed_insert(table, _cell_key(S[i], x0, cell, n_head, steer_cell)):
            continue
        xi = S[i]
        if abs(xi[3]) <= aligned and clear[i] >= hand and faces_way(xi, path):
            count[3] = i
            return 1
        count[2] += 1
        if depth[i] >= max_depth or math.hypot(xi[0] - x0[0], xi[1] - x0[1]) > reach:
            continue
        bound = min(floor, clear[i]) + PLAN_PAD
        for a in range(8):
            gv = a // 3  # 0 forward, 1 reverse, 2 standing
            v = vf if gv == 0 else (-vr if gv == 1 else 0.0)
            ra = (a % 3 - 1) * rate if gv < 2 else (rate if a == 6 else -rate)
            r = min(max(ra, (-lock - xi[3]) / dt), (lock - xi[3]) / dt)
            if v == 0.0 and r == 0.0:
                continue
            if a % 3 != 1 and gv < 2 and r == 0.0:
                continue  # clipped to the wheel held: the same child as a % 3 == 1
            if gv == 1 and vr <= 0.0:
                continue
            px = xi[0] + dt * v * math.cos(xi[2])
            py = xi[1] + dt * v * math.sin(xi[2])
            th = xi[2] + dt * v * math.tan(xi[3]) / wb
            de = xi[3] + dt * r
            if (px < model[6] or px > model[7] or py < model[8] or py > model[9]
                    or abs(de) > lock):
                continue
            c = clear[i]
            if v != 0.0:
                c = math.sqrt(edge_d2(px, py, edges))
                if c < bound or not _misses_edges(xi[0], xi[1], px, py, edges):
                    continue
            n = count[0]
            if n >= cap or count[1] >= hf.shape[0]:
                return -1
            S[n, 0] = px
            S[n, 1] = py
            S[n, 2] = th
            S[n, 3] = de
            parent[n] = i
            U[n, 0] = v
            U[n, 1] = r
            depth[n] = depth[i] + 1
            clear[n] = c
            count[0] = n + 1
            e, off = near_error(S[n], path, along, d_on)
            h = max(max(0.0, e - aligned) / turn_step, off / (vf * dt),
                    max(0.0, abs(de) - aligned) / steer_step)
            f = depth[n] + weight * h
            count[1] = _heap_push(hf, hi, count[1], f, n)
    return 0


def _edges(polys: np.ndarray, pos: np.ndarray, reach: float) -> np.ndarray:
    """The boundary edges (n, 4: ax, ay, bx, by) of every ring of the polygons within
    ``reach`` of ``pos`` (exterior and holes, parts of multipolygons)."""
    if len(polys) == 0:
        return np.zeros((0, 4))
    near = polys[shapely.dwithin(polys, shapely.Point(pos), reach)]
    if len(near) == 0:
        return np.zeros((0, 4))
    xy, idx = shapely.get_coordinates(shapely.get_rings(shapely.get_parts(near)),
                                      return_index=True)
    same = idx[:-1] == idx[1:]
    return np.ascontiguousarray(np.hstack([xy[:-1][same], xy[1:][same]]), dtype=np.float64)


class ManoeuvrePlan:
    """A certified plan (inputs and the states they lead to) and where its execution is.

    Attributes
    ----------
    inputs : ndarray (n, 2)
        The inputs, one per period.
    states : ndarray (n + 1, 4)
        ``states[0]`` the start, ``states[k + 1] = f(states[k], inputs[k])``.
    """

    def __init__(self, inputs: np.ndarray, states: np.ndarray) -> None:
        self.inputs, self.states = inputs, states
        self.k = 0

    @property
    def done(self) -> bool:
        """Whether every input of the plan has been proposed."""
        return self.k >= len(self.inputs)

    def on_plan(self, x: np.ndarray, tol: float = 1e-9) -> bool:
        """Whether ``x`` is the state the plan expects now (to ``tol``)."""
        return bool(np.all(np.abs(np.asarray(x, dtype=float) - self.states[self.k]) <= tol))

    def next_input(self, robot: Any, x: np.ndarray, dt: float, polys: np.ndarray,
                   floor: float) -> np.ndarray | None:
        """The plan's next input, certified again at the state ``x`` against ``polys`` (the
        obstacles of this step): state bounds, and for a move the segment misses them and
        ends at least min(``floor``, clearance of ``x``) from them
        (:func:`tunnelqp.escape.moves_clear`).  None when the plan is done, ``x`` is not
        where the plan expects the car, or the input fails (the caller replans)."""
        if self.done or not self.on_plan(x):
            return None
        u = self.inputs[self.k]
        if not certified(robot, x, u, dt, polys, floor):
            return None
        self.k += 1
        return u.copy()


def certified(robot: Any, x: np.ndarray, u: np.ndarray, dt: float, polys: np.ndarray,
              floor: float) -> bool:
    """The turn step's certificate of the input ``u`` at ``x``
    (:func:`tunnelqp.escape.step_certified`) with the end at least :math:`\\min(k, c)` from
    ``polys`` (``floor`` k, c the clearance of p)."""
    return step_certified(robot, x, u, dt, polys, min(floor, clearance(polys, robot.h(x))))


def plan_manoeuvre(robot: Any, x: np.ndarray, dt: float, polys: np.ndarray,
                   path: np.ndarray, floor: float, hand: float, speed: float,
                   aligned: float, nodes: int = PLAN_NODES,
                   budget: float = PLAN_BUDGET) -> ManoeuvrePlan | None:
    """Search a certified plan from ``x`` to the hand-back set on the reference polyline
    ``path`` (module docstring) with primitives at ``speed`` [m/s]; every primitive certified by
    :func:`certified` (``floor`` k), the hand-back clearance ``hand``, heading and steering
    within ``aligned``.  None when no plan was found within ``nodes`` expansions and
    ``budget`` seconds of the budget clock (read between chunks of expansions), or the plan
    failed its certification."""
    lock = getattr(robot, "max_steering", None)
    if lock is None:
        return None
    x = np.asarray(x, dtype=float)
    pos = robot.h(x)
    polys = np.asarray(polys, dtype=object)
    edges = _edges(polys, pos, PLAN_REACH + 2.0 * speed * dt + floor + hand)
    vf = min(speed, float(robot.u_max[0]))
    vr = min(speed, -float(robot.u_min[0])) if float(robot.u_min[0]) < 0.0 else 0.0
    rate = min(-float(robot.u_min[1]), float(robot.u_max[1]))
    if vf <= 0.0 or rate <= 0.0:
        return None
    cap = nodes * 8 + 1
    S = np.empty((cap, 4))
    S[0] = x
    parent = np.full(cap, -1, dtype=np.int64)
    U = np.zeros((cap, 2))
    depth = np.zeros(cap, dtype=np.int64)
    clear = np.empty(cap)
    clear[0] = math.sqrt(edge_d2(float(pos[0]), float(pos[1]), edges))
    hf = np.empty(cap)
    hi = np.empty(cap, dtype=np.int64)
    hf[0], hi[0] = 0.0, 0
    table = np.full(1 << (4 * nodes + 4).bit_length(), _HASH_EMPTY, dtype=np.int64)
    count = np.array([1, 1, 0, -1], dtype=np.int64)
    model = np.array([float(robot.wheelbase), float(lock), rate, vf, vr, dt,
                      float(robot.x_min[0]), float(robot.x_max[0]),
                      float(robot.x_min[1]), float(robot.x_max[1])])
    path = np.ascontiguousarray(path, dtype=np.float64).reshape(-1, 2)
    if len(path) < 2:
        return None
    goal = np.array([PLAN_ALONG, PLAN_ON_PATH, aligned, hand, floor])
    limits = np.array([PLAN_REACH, PLAN_DEPTH, PLAN_WEIGHT, nodes, PLAN_CELL,
                       PLAN_HEADING_CELLS, PLAN_STEER_CELL])
    start = clock.now()
    while True:
        res = search_chunk(S, parent, U, depth, clear, hf, hi, table, count, edges, model,
                           path, goal, limits, _CHUNK)
        if res < 0 or (res == 0 and clock.now() - start > budget):
            return None
        if res == 1:
            break
    chain = []
    i = int(count[3])
    while i > 0:
        chain.append(i)
        i = int(parent[i])
    inputs = U[np.array(chain[::-1], dtype=np.int64)] if chain else np.zeros((0, 2))
    states = [x]
    for u in inputs:
        if not certified(robot, states[-1], u, dt, polys, floor):
            return None
        states.append(robot.f(states[-1], u, dt))
    return ManoeuvrePlan(inputs, np.array(states))


def warm_up(robot: Any, dt: float) -> None:
    """Load (or compile) the search's kernels for a car (a robot with ``max_steering``): one
    small search beside a box, as the controller's warm-up steps do for the stages, so that a
    car's first planned turn does not load them inside a step (a load takes milliseconds, a
    compilation seconds)."""
    if getattr(robot, "max_steering", None) is None:
        return
    polys = np.array([shapely.box(1.0, 1.0, 2.0, 2.0)], dtype=object)
    path = np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]])
    plan_manoeuvre(robot, robot.initial_state(np.zeros(2), 0.0), dt, polys, path, 0.03, 0.03,
                   0.5, ALIGNED, nodes=8)

r"""Certified escape inputs: move away from an obstacle instead of standing at it.

When the robot is so close to an obstacle that the MPC cannot certify a move (the tunnel edge:
:math:`\|r^0 - p\| \approx e_{max}`, where the segment certificate's sampling term leaves no
room) or no clearance :math:`\rho \ge \rho_{min}` exists at all, the stand-still input is safe
but keeps the robot there for good when nothing changes.  :func:`escape_input` instead picks,
from a small set of admissible inputs of the robot's own model, the one whose exact one-step
motion increases the clearance most, and certifies it the way the simulator checks a step:

.. math::

    p_1 = h(f(x, u)),\qquad [p, p_1] \cap \bigcup_j O_j = \emptyset,\qquad
    x_{min} \le f(x, u) \le x_{max},

with :math:`O_j` the obstacles the controller was given (already dilated by the robot
radius).  Explicit Euler moves the position along the straight segment :math:`[p, p_1]`, so
the segment test (GEOS, exact on the polygons) is the whole collision condition of the step
(Assumptions 1-2 of the paper), as the MPC's tunnel certificate is a sufficient condition for
it.  A candidate is kept only when the clearance of :math:`p_1` exceeds that of :math:`p`; when
none is, a robot with a heading turns in place towards the escape direction (position kept
exactly, so trivially certified), which makes the next step's escape possible; else
``None`` (the caller stands still).

Obstacles that move during the period (continuous time, :mod:`tunnelqp.sweep`) are given as
*phases*: sets :math:`S^i \supset \bigcup_{s \in [i h, (i+1) h]} O(s)` for the ``n`` equal
sub-intervals of the period (:func:`tunnelqp.sweep.sweep_phases`).  The robot runs the
segment at constant velocity (explicit Euler), so it is on the sub-segment
:math:`[p + \tfrac{i}{n}(p_1 - p), p + \tfrac{i+1}{n}(p_1 - p)]` during sub-interval
:math:`i`, and a candidate is certified in continuous time when every sub-segment misses its
phase's sets.  Clearance gains are measured against the last phase (where the obstacles are
at the end of the period), from the robot standing there; standing (and turning in place) is
kept only when :math:`p` misses every phase.  One phase is the static case above.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable
from typing import Any

import numpy as np
import shapely

__all__ = ["LOCK_TOL", "EscapeKind", "EscapeReason", "approach_step", "back_step",
           "candidate_inputs", "capture_step", "car_frame", "certified_in_phases", "clearance",
           "escape_input", "moves_clear", "phase_distances", "point_distances", "pursue_step",
           "realign_input", "step_certified", "tangent_arc_curvature", "turn_step"]


class EscapeKind(enum.StrEnum):
    """Which certified substitute the controller applied (``StepInfo.stages["escape"].status``)."""

    #: :func:`escape_input` moved the robot to more clearance.
    MOVED = "moved"
    #: :func:`escape_input` turned it in place towards the escape direction.
    TURNED = "turned"
    #: :func:`realign_input` turned a car towards the way.
    REALIGNED = "realigned"
    #: a step of a car's multi-point turn (:class:`tunnelqp.turn.MultipointTurn`).
    MULTIPOINT_TURN = "multipoint_turn"
    #: a step of a car's turn that backs out of a slot along the way behind it
    #: (:attr:`tunnelqp.turn.MultipointTurn.kind`).
    BACK_OUT = "back_out"
    #: a step of a car's turn that drives out of a slot forward along the way ahead of it
    #: (:attr:`tunnelqp.turn.MultipointTurn.kind`).
    DRIVE_OUT = "drive_out"
    #: a step of a car's arrival on the arc through its goal (:mod:`tunnelqp.arrival`).
    ARRIVAL = "arrival"
    #: the robot holds still at its goal (:meth:`tunnelqp.stall.StallMonitor.arrived`).
    HELD = "held"


class EscapeReason(enum.StrEnum):
    """Why the controller replaced the MPC's input (``StepInfo.stages["escape"].reason``)."""

    #: the MPC gave its certified fallback (a stand-still).
    MPC_FALLBACK = "mpc fallback"
    #: the MPC keeps the robot standing closer than rho to an obstacle (r0 != p).
    WITHIN_RHO = "standing within rho"
    #: the MPC creeps (a step below 5 % of dp_max) while the robot faces away from the way.
    CREEPING = "mpc creeping, facing away"
    #: the goal came no closer over the turn window while the robot faces away from the way.
    NO_PROGRESS = "no goal progress, facing away"
    #: a car in a slot got (nearly) nowhere over the turn window, whatever its heading.
    STOOD = "stood in a slot"
    #: a car got (nearly) nowhere over the turn window on the MPC's certificate fallbacks.
    UNCERTIFIED = "stood on certificate fallbacks"
    #: a car's near route waypoint lies inside its turning circle (no forward arc reaches it).
    INSIDE_TURN = "waypoint inside the turning circle"
    #: a car's realignment and the MPC's next steps undid each other over the turn window.
    CYCLE = "realigned back and forth"
    #: no stage gave a usable input (the stage statuses of the step say which failed).
    LAST_RESORT = "last resort"
    #: the goal is near, on a clear arc the car can follow: it drives that arc, slowing.
    GOAL_ARC = "goal on a clear arc"
    #: the robot has arrived at the goal at the path's end: it stands until displaced.
    ARRIVED = "arrived at the goal"
    #: a standing car drives out of a mover's lane (:class:`tunnelqp.giveway.GiveWay`).
    GIVE_WAY = "give way to a mover's lane"

#: Fractions of the input bounds tried per input (and 0).
_LEVELS = (1.0, 0.5, 0.25, 0.1)
#: Least clearance gain [m] for an escape move to count.
_MIN_GAIN = 1e-6


def candidate_inputs(robot: Any, x: np.ndarray, direction: np.ndarray, dt: float) -> np.ndarray:
    r"""Admissible inputs tried for an escape, shape (n, nu).

    The grid of each input at ``_LEVELS`` of its bounds (and 0), plus, for a robot whose
    inputs are a velocity (no heading), the velocity along ``direction`` at the same levels of
    its largest speed, and the robot's turn-in-place input towards ``direction``.
    """
    lo, hi = np.asarray(robot.u_min, float), np.asarray(robot.u_max, float)
    axes = [sorted({0.0, *(f * lo[i] for f in _LEVELS), *(f * hi[i] for f in _LEVELS)})
            for i in range(robot.nu)]
    grid = np.array(np.meshgrid(*axes, indexing="ij")).reshape(robot.nu, -1).T
    extra = [np.asarray(robot.stop_and_turn(x, direction, dt), float)]
    d = np.asarray(direction, float)
    nd = float(np.hypot(d[0], d[1]))
    if robot.heading(x) is None and nd > 0:
        vmax = float(robot.dp_max(dt)) / dt
        extra += [np.clip(f * vmax * d / nd, lo, hi) for f in _LEVELS]
    return np.vstack([grid, np.array(extra)])


def escape_input(robot: Any, x: np.ndarray, dt: float, obstacles: Any,
                 direction: np.ndarray | None = None, cap: float = np.inf) -> np.ndarray | None:
    r"""The certified input that increases the clearance most (module docstring), else None.

    Parameters
    ----------
    robot : tunnelqp.robots.Robot
    x : ndarray, shape (nx,)
        Current state.
    dt : float
    obstacles : array of shapely geometries, or list of such arrays
        The obstacles of this step, dilated by the robot radius; or the phases of obstacles
        moving during the period (module docstring; :func:`tunnelqp.sweep.sweep_phases`).
    direction : ndarray, shape (2,), optional
        Escape direction for the turn-in-place input (default: away from the nearest
        obstacle point at the end of the period).
    cap : float
        Clearance beyond which more is not better [m]: among candidates reaching it, the one
        moving least is kept (an escape, not a detour); a robot already this clear gets
        None (a fallback far from obstacles, e.g. a budget overrun, keeps its stand-still).

    Returns
    -------
    ndarray, shape (nu,) or None
        A certified input that moves the robot to a larger clearance, or turns it in place
        towards ``direction``; None when neither exists.
    """
    phases = _phases(obstacles)
    p = np.asarray(x[:2], dtype=float)
    pp = shapely.Point(p)
    if len(phases[-1]) == 0:
        return None
    stay = point_distances(phases, pp)
    d0 = float(stay[-1].min())  # the clearance of standing still, at the end of the period
    if min(float(d.min()) for d in stay) >= cap:
        return None  # clear enough already: nothing to escape from
    if direction is None:
        j = int(np.argmin(stay[-1]))
        q = np.asarray(shapely.shortest_line(phases[-1][j], pp).coords[0], dtype=float)
        direction = p - q
    U = candidate_inputs(robot, x, direction, dt)
    X1 = _first_steps(robot, x, U, dt)
    P1 = X1[:, :2]
    ok = robot.states_in_bounds(X1)
    moved = np.hypot(*(P1 - p).T) > 0
    best = None
    if np.any(ok & moved):
        idx = np.flatnonzero(ok & moved)
        seg_d = phase_distances(p, P1[idx], phases, stay)
        end_d = _min_distance(phases[-1], shapely.points(P1[idx]))
        good = (seg_d > 0.0) & (end_d > d0 + _MIN_GAIN)
        if np.any(good):
            gi = idx[good]
            gain = np.minimum(end_d[good], cap)
            length = np.hypot(*(P1[gi] - p).T)
            order = np.lexsort((length, -gain))  # most clearance (capped), then shortest move
            best = U[gi[order[0]]]
    if best is not None:
        return np.asarray(best, dtype=float)
    if len(phases) > 1 and min(float(d.min()) for d in stay) <= 0.0:
        return None  # a moving obstacle reaches p within the period: standing is not safe
    turn = np.asarray(robot.stop_and_turn(x, direction, dt), dtype=float)
    x1 = robot.f(x, turn, dt)
    if np.any(turn != 0) and np.array_equal(x1[:2], p) and robot.state_in_bounds(x1):
        return turn
    return None


def point_distances(phases: list[np.ndarray], pp: shapely.Point) -> list[np.ndarray]:
    """``[shapely.distance(ph, pp) for ph in phases]``, each geometry measured once: a set
    that is the same object in several phases (an obstacle out of reach keeps its period's
    set in every phase, :func:`tunnelqp.sweep.sweep_phases`) is not measured again."""
    if len(phases) == 1:
        return [shapely.distance(phases[0], pp)]
    index: dict[int, int] = {}
    unique: list[Any] = []
    where = []
    for ph in phases:
        rows = []
        for g in ph.tolist():
            k = index.get(id(g))
            if k is None:
                k = index[id(g)] = len(unique)
                unique.append(g)
            rows.append(k)
        where.append(rows)
    geoms = np.empty(len(unique), dtype=object)
    geoms[:] = unique
    d = shapely.distance(geoms, pp)
    return [d[rows] if rows else np.zeros(0) for rows in where]


def phase_distances(p: np.ndarray, P1: np.ndarray, phases: Any,
                    d_p: list[np.ndarray] | None = None) -> np.ndarray:
    r"""Per end point :math:`p_1` of ``P1`` (shape (m, 2)): a lower bound of the distance
    between sub-segment :math:`i` of :math:`[p, p_1]` (the robot during sub-interval
    :math:`i`, module docstring) and phase :math:`i`'s sets, positive exactly when the motion
    is certified in continuous time.  ``phases`` as for :func:`escape_input` (one phase: the
    segment against the obstacles).  Shape (m,); ``inf`` without obstacles.

    Sub-segment :math:`i` lies within :math:`\ell_i = \tfrac{i+1}{n}\max\|p_1 - p\|` of
    :math:`p`, so a set :math:`S` with :math:`d(p, S) > \ell_i` is missed by it, by at least
    :math:`d(p, S) - \ell_i > 0`; only the sets within :math:`\ell_i` are measured exactly
    (GEOS), which keeps the sign and costs a fraction of the full matrix in a crowd.
    ``d_p``: the phases' distances to :math:`p` when already measured
    (:func:`point_distances`).
    """
    phases = _phases(phases)
    p = np.asarray(p, dtype=float)
    P1 = np.asarray(P1, dtype=float).reshape(-1, 2)
    n = len(phases)
    seg_d = np.full(len(P1), np.inf)
    if len(P1) == 0:
        return seg_d
    reach = float(np.hypot(*(P1 - p).T).max())
    pp = shapely.Point(p)
    if d_p is None:
        d_p = point_distances(phases, pp)
    for i, ph in enumerate(phases):  # sub-segment i against phase i
        if len(ph) == 0:
            continue
        ell = (i + 1) / n * reach * (1.0 + 1e-9) + 1e-12  # (rounding of the sub-segments)
        near = d_p[i] <= ell
        if not np.all(near):
            seg_d = np.minimum(seg_d, float(d_p[i][~near].min()) - ell)
        if not np.any(near):
            continue
        a = np.broadcast_to(p, P1.shape) if i == 0 else p + (i / n) * (P1 - p)
        b = P1 if i == n - 1 else p + ((i + 1) / n) * (P1 - p)
        segs = shapely.linestrings(np.stack([a, b], axis=1))
        seg_d = np.minimum(seg_d, _min_distance(ph[near], segs))
    return seg_d


def _first_steps(robot: Any, x: np.ndarray, U: np.ndarray, dt: float) -> np.ndarray:
    """``np.array([robot.f(x, u, dt) for u in U])``: each input's one step by
    :meth:`~tunnelqp.robots.Robot.rollout` (the operations of ``f`` bit for bit, without its
    per-call validation: the candidates of :func:`candidate_inputs` are finite inputs of the
    right shape, and it has checked ``dt``)."""
    x = robot.check_state(x)
    return np.array([robot.rollout(x, u[None, :], dt)[1] for u in np.asarray(U, float)])


def _min_distance(obstacles: np.ndarray, geoms: np.ndarray) -> np.ndarray:
    """``shapely.distance(obstacles[:, None], geoms[None, :]).min(axis=0)``, bit for bit,
    with GEOS measuring for each geometry the obstacle nearest by bounding box and then only
    the obstacles whose boxes' gap (a lower bound of the distance) is at most that distance
    plus :data:`_BOX_PAD` of the scene: any other pair's GEOS distance exceeds the one
    measured, so the minimum is the same float.  A small matrix (at most
    :data:`_FULL_MATRIX` pairs) or a NaN box (an empty geometry): the full matrix."""
    if len(obstacles) * len(geoms) <= _FULL_MATRIX:
        return shapely.distance(obstacles[:, None], geoms[None, :]).min(axis=0)
    gap, scale = _box_gaps(obstacles, geoms)
    if np.isnan(gap).any():
        return shapely.distance(obstacles[:, None], geoms[None, :]).min(axis=0)
    lower = np.maximum(gap, 0.0)
    cols = np.arange(len(geoms))
    first = np.argmin(lower, axis=0)
    out = shapely.distance(obstacles[first], geoms)
    need = lower <= out[None, :] + _BOX_PAD * scale
    need[first, cols] = False
    i, j = np.nonzero(need)
    if len(i):
        np.minimum.at(out, j, shapely.distance(obstacles[i], geoms[j]))
    return out


def clearance(polys: Any, pos: np.ndarray) -> float:
    """Distance [m] from ``pos`` to the nearest of the polygons ``polys`` (inf for none)."""
    return float(shapely.distance(polys, shapely.Point(pos)).min()) if len(polys) else math.inf


def certified_in_phases(robot: Any, x: np.ndarray, u: np.ndarray, dt: float,
                        phases: list[np.ndarray] | None) -> bool:
    """True when ``u`` keeps the robot standing, or its segment misses the ``phases``
    (sub-segment by sub-interval, :func:`phase_distances`): safe in continuous time whatever
    the input was planned against (None: no phases, only standing is certified)."""
    pos = robot.h(x)
    p1 = robot.h(robot.f(x, u, dt))
    if not np.any(p1 != pos):
        return True
    return phases is not None and float(phase_distances(pos, p1[None, :], phases)[0]) > 0.0


def _phases(obstacles: Any) -> list[np.ndarray]:
    """``obstacles`` as a list of object arrays (one per phase; one for static obstacles)."""
    if isinstance(obstacles, list) and obstacles and isinstance(obstacles[0], np.ndarray):
        return [np.asarray(ph, dtype=object) for ph in obstacles]
    return [np.asarray(obstacles, dtype=object)]


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def realign_input(robot: Any, x: np.ndarray, dt: float, obstacles: np.ndarray,
                  direction: np.ndarray, min_clearance: float, lookahead: int = 3
                  ) -> np.ndarray | None:
    r"""A certified input that turns a standing robot with a heading towards ``direction``.

    For a robot that cannot turn in place (a car: the heading changes only while it moves,
    at most :math:`v\tan\delta_{max}/L`), the MPC's horizon and tunnel may show no gain in
    any motion, so it stands for good, facing away from the way.  Each candidate of
    :func:`candidate_inputs` is held for ``lookahead`` steps on the exact model and scored by
    the heading error :math:`|\mathrm{wrap}(\angle d - \theta)|` at their end; the candidate
    with the smallest error, if smaller than now, is returned (ties: the shorter first move),
    provided its *first* step, the one applied, is certified: within the state bounds, the
    segment :math:`[p, p_1]` disjoint from the obstacles and :math:`p_1` at least
    ``min_clearance`` from them.  Forward and (when the speed bounds allow it) reverse arcs
    both qualify, so repeated calls make multi-point turns.
    """
    theta = robot.heading(x)
    d = np.asarray(direction, dtype=float)
    if theta is None or float(np.hypot(d[0], d[1])) == 0.0:
        return None
    obstacles = np.asarray(obstacles, dtype=object)
    p = np.asarray(x[:2], dtype=float)
    target = float(np.arctan2(d[1], d[0]))
    U = candidate_inputs(robot, x, d, dt)
    # each candidate held for lookahead steps (Robot.rollout: the operations of f), its end
    # the last state before the first one out of bounds after the first step
    x = robot.check_state(x)
    X = np.array([robot.rollout(x, np.tile(u, (lookahead, 1)), dt) for u in U])
    inside = robot.states_in_bounds(X)
    inside[:, 1] = True  # the first step is the candidate itself (its bounds tested below)
    last = np.argmin(np.concatenate([inside, np.zeros((len(U), 1), bool)], axis=1)[:, 1:],
                     axis=1)  # steps 1.. while inside
    X1, XE = X[:, 1], X[np.arange(len(U)), last]
    err = np.abs(_wrap(target - XE[:, 2]))
    now = abs(float(_wrap(np.array(target - theta))))
    ok = robot.states_in_bounds(X1) & (err < now - 1e-3)
    if not np.any(ok):
        return None
    idx = np.flatnonzero(ok)
    P1 = X1[idx, :2]
    length = np.hypot(*(P1 - p).T)
    if len(obstacles):
        moving = length > 0
        safe = np.ones(idx.size, dtype=bool)
        if np.any(moving):
            segs = shapely.linestrings(np.stack([np.broadcast_to(p, P1[moving].shape),
                                                 P1[moving]], axis=1))
            safe[moving] = (_beyond(obstacles, segs, 0.0, strict=True)
                            & _beyond(obstacles, shapely.points(P1[moving]), min_clearance,
                                      strict=False))
        idx, length = idx[safe], length[safe]
    if idx.size == 0:
        return None
    order = np.lexsort((length, np.round(err[idx], 6)))
    return np.asarray(U[idx[order[0]]], dtype=float)


#: Steering error [rad] that a multi-point turn removes standing (v = 0) before it drives.
LOCK_TOL = 0.1
#: Relative pad (of the scene's coordinates) of the bounding-box prefilter of
#: :func:`moves_clear`: far above GEOS's rounding of a distance, far below any clearance.
_BOX_PAD = 1e-9
#: Pairs up to which :func:`_min_distance` measures the whole matrix (its boxes cost more).
_FULL_MATRIX = 64
#: Speed fractions of a multi-point turn's drive candidates.
_TURN_SPEEDS = (1.0, 0.5, 0.25)


def turn_step(robot: Any, x: np.ndarray, dt: float, obstacles: np.ndarray,
              direction: np.ndarray, gear: int, min_clearance: float, speed: float,
              lookahead: int = 3, sense: int | None = None, drive_swap: bool = False
              ) -> np.ndarray | None:
    r"""One certified step of a car's multi-point turn towards ``direction`` in ``gear``.

    A car (state :math:`(p, \theta, \delta)`, :math:`\dot\theta = v\tan\delta/L`) turns its
    heading by :math:`\sigma = \mathrm{sign}(\mathrm{wrap}(\angle d - \theta))` both driving
    forward at the lock :math:`\delta = \sigma\delta_{max}` and reversing at
    :math:`\delta = -\sigma\delta_{max}`; alternating the two (``gear`` = +1, -1) turns it on
    the spot of a few decimetres where the tunnel (radius below the turning radius
    :math:`L/\tan\delta_{max}`) leaves no forward path.  The step is:

    * the steering not yet at the gear's lock :math:`\delta^* = g\sigma\delta_{max}` (by more
      than ``LOCK_TOL``): stand and steer towards it (:math:`v = 0`, the position is kept
      exactly, so the step is trivially collision-free), provided the gear has a drive at
      its lock (this test at :math:`\delta = \delta^*`: explicit Euler moves the first step
      along the heading whatever the steering, so a gear blocked at its lock is blocked
      now, and None makes the caller switch gear before a swap of up to
      :math:`2\delta_{max}/\dot\delta_{max}` = 1.2 s that leads nowhere); once the wheel is
      on the lock's side (:math:`\delta\,\delta^* \ge 0`, the swap's second half) and
      ``drive_swap``, the car
      drives in the gear while it steers on, when such a drive passes the tests below
      (:math:`\dot\theta = v\tan\delta/L` then turns the heading the way :math:`\sigma`
      already), and stands only when none does;
    * else the drive in the gear (speeds ``_TURN_SPEEDS`` of ``speed``, steering towards
      :math:`\delta^*`, :math:`\delta^*/2`, and straight when the gear moves towards
      ``direction``) whose heading error after ``lookahead`` steps (the input held, then the
      steering held) is smallest and not larger than now, among those whose steps all keep
      the state bounds, have segments :math:`[p_k, p_{k+1}]` disjoint from the obstacles and
      end points at least ``min_clearance`` from them (when none does, among those whose
      first step does: the room left at the end of a leg).  Only the first step is applied;
      its certificate is the segment test of :func:`escape_input`.

    ``sense`` (+1 counter-clockwise, -1 clockwise) fixes :math:`\sigma` (a leg keeps the
    sense it started with); the heading error is then measured the way it turns.
    ``drive_swap`` lets the swap's second half drive (the caller's rule: where a leg has
    room, since a drive short of the lock turns less per metre of it).

    Returns None when the robot has no steering state (``max_steering``) or no drive in this
    gear qualifies (the caller switches gear).
    """
    lock = getattr(robot, "max_steering", None)
    theta = robot.heading(x)
    d = np.asarray(direction, dtype=float)
    if lock is None or theta is None or float(np.hypot(d[0], d[1])) == 0.0:
        return None
    target = float(np.arctan2(d[1], d[0]))
    err = float(_wrap(np.array(target - theta)))
    sigma = float(np.sign(sense)) if sense else (1.0 if err >= 0.0 else -1.0)

    def remaining(th: float) -> float:
        """Rotation left in the sense sigma, in (-pi/2, 3pi/2] (an overshoot is negative)."""
        r = (sigma * (target - th) + 0.5 * math.pi) % (2.0 * math.pi) - 0.5 * math.pi
        return abs(r)

    want = gear * sigma * float(lock)
    delta = float(x[3])
    lo_r = max(float(robot.u_min[1]), (-lock - delta) / dt)
    hi_r = min(float(robot.u_max[1]), (lock - delta) / dt)

    def steer(goal: float) -> float:
        return min(max((goal - delta) / dt, lo_r), hi_r) if lo_r <= hi_r else 0.0

    if abs(want - delta) > LOCK_TOL:
        # a swap only for a gear that can drive at its lock: explicit Euler moves the first
        # step along the heading whatever the steering, so a gear blocked there is blocked
        # after the swap too (the caller switches gear now instead of after a wasted swap)
        at_lock = np.array(x, dtype=float)
        at_lock[3] = want
        if turn_step(robot, at_lock, dt, obstacles, direction, gear, min_clearance, speed,
                     lookahead, int(sigma)) is None:
            return None
        if drive_swap and delta * want >= 0.0:
            # the wheel already on the new lock's side (the second half of a swap): driving
            # in the gear while it steers on turns the heading the leg's way, so the swap
            # drives where a candidate passes the same tests (liveness.md, mechanism 37)
            u = _turn_drive(robot, x, dt, obstacles, gear, [want], steer, remaining,
                            speed, lookahead, min_clearance)
            if u is not None:
                return u
        u = np.array([0.0, steer(want)])
        return u if u[1] != 0.0 and robot.state_in_bounds(robot.f(x, u, dt)) else None
    locks = [want, want / 2.0] + ([0.0] if gear * math.cos(err) > 0.0 else [])
    return _turn_drive(robot, x, dt, obstacles, gear, locks, steer, remaining, speed,
                       lookahead, min_clearance)


def _turn_drive(robot: Any, x: np.ndarray, dt: float, obstacles: np.ndarray, gear: int,
                locks: list[float], steer: Callable[[float], float],
                remaining: Callable[[float], float], speed: float, lookahead: int,
                min_clearance: float) -> np.ndarray | None:
    """:func:`turn_step`'s drive: of the inputs (speeds ``_TURN_SPEEDS`` of ``speed`` in
    ``gear``, rates ``steer(goal)`` towards each of ``locks``) whose ``lookahead`` steps keep
    the state bounds and do not raise ``remaining`` rotation, the one that leaves least whose
    segments miss the obstacles and whose end points keep ``min_clearance`` (else whose first
    step does); None when none does or the gear does not exist."""
    theta = robot.heading(x)
    v_lim = float(robot.u_max[0]) if gear > 0 else float(robot.u_min[0])
    if gear * v_lim <= 0.0:
        return None  # this gear does not exist (a car that cannot reverse)
    obstacles = np.asarray(obstacles, dtype=object)
    now = remaining(float(theta)) + 1e-9
    cands, errs, paths = [], [], []
    x = robot.check_state(x)
    for f in _TURN_SPEEDS:
        v = gear * min(speed, abs(v_lim)) * f
        for goal in locks:
            u = np.array([v, steer(goal)])
            # the input, then the steering held: the car's rollout is its f bit for bit
            # (Bicycle.rollout), without f's validation per step (x checked above)
            xs = robot.rollout(x, np.array([u] + [[v, 0.0]] * (lookahead - 1)), dt)
            if not robot.states_in_bounds(xs[1:]).all():
                continue
            e_end = remaining(float(xs[-1, 2]))
            if e_end <= now:
                cands.append(u)
                errs.append(e_end)
                paths.append(xs[:, :2])
    if not cands:
        return None
    # smallest remaining rotation; ties: the faster drive (tried first) stays
    rank = np.lexsort((np.arange(len(cands)), np.round(errs, 9)))
    clear = moves_clear(obstacles, paths, min_clearance)
    order = [i for i in rank if clear[i]]
    if not order:
        # near the end of a leg no drive keeps the whole lookahead clear; the applied first
        # step alone still is (the car can stop at any step: v is an input), and the leg
        # uses the room left instead of ending a few cm early
        first = moves_clear(obstacles, [P[:2] for P in paths], min_clearance)
        order = [i for i in rank if first[i]]
    return cands[order[0]] if order else None


def step_certified(robot: Any, x: np.ndarray, u: np.ndarray, dt: float, obstacles: Any,
                   min_clearance: float) -> bool:
    r"""The certificate of one substitute input ``u`` at ``x``: the next state
    :math:`x^+ = f(x, u)` within the state bounds and, unless :math:`p^+ = p` exactly (a
    stand-still keeps the position), the segment :math:`[p, p^+]` disjoint from ``obstacles``
    with :math:`p^+` at least ``min_clearance`` from them (:func:`moves_clear`).  Explicit
    Euler moves :math:`p` along that segment within the period, so a robot outside every
    obstacle at :math:`p` stays outside over the whole step."""
    x1 = robot.f(x, u, dt)
    if not robot.state_in_bounds(x1):
        return False
    p, p1 = robot.h(x), robot.h(x1)
    if not np.any(p1 != p):
        return True
    return bool(moves_clear(np.asarray(obstacles, dtype=object), [np.array([p, p1])],
                            min_clearance)[0])


def moves_clear(obstacles: np.ndarray, paths: list[np.ndarray],
                 min_clearance: float) -> np.ndarray:
    """Per polyline of ``paths``: True when it meets no obstacle (GEOS distance > 0) and its
    vertices after the first keep ``min_clearance`` from them (:func:`_beyond`)."""
    if len(obstacles) == 0:
        return np.ones(len(paths), dtype=bool)
    lines = shapely.linestrings(paths)
    ends = np.array([shapely.multipoints(P[1:]) for P in paths], dtype=object)
    return (_beyond(obstacles, lines, 0.0, strict=True)
            & _beyond(obstacles, ends, min_clearance, strict=False))


def _beyond(obstacles: np.ndarray, geoms: np.ndarray, bound: float, strict: bool
            ) -> np.ndarray:
    """Per geometry of ``geoms``: whether its GEOS distance from every obstacle is more than
    ``bound`` (``strict``) or at least ``bound``: the minimum of the full distance matrix
    compared with ``bound``, with GEOS measuring only the (obstacle, geometry) pairs whose
    bounding boxes come within ``bound`` plus :data:`_BOX_PAD` of the scene.  The distance of
    any other pair is at least its boxes' gap along an axis, beyond ``bound`` by far more than
    GEOS's rounding, so it passes whatever GEOS would compute (an empty geometry's NaN box
    is measured: its NaN distance fails, as in the matrix)."""
    gap, scale = _box_gaps(obstacles, geoms)
    i, j = np.nonzero(~(gap > bound + _BOX_PAD * scale))  # the pairs GEOS must measure
    ok = np.ones(len(geoms), dtype=bool)
    if len(i):
        d = shapely.distance(obstacles[i], geoms[j])
        ok[j[~((d > bound) if strict else (d >= bound))]] = False
    return ok


def _box_gaps(obstacles: np.ndarray, geoms: np.ndarray) -> tuple[np.ndarray, float]:
    """The gap of each (obstacle, geometry) pair's bounding boxes, the larger of the two axes'
    (a lower bound of their distance where positive; NaN where a box is, for an empty
    geometry), shape (len(obstacles), len(geoms)), and the scene's coordinate scale (at
    least 1) that :data:`_BOX_PAD` is relative to."""
    ob = shapely.bounds(obstacles)[:, None, :]
    gb = shapely.bounds(geoms)[None, :, :]
    gap = np.maximum(np.maximum(ob[..., 0] - gb[..., 2], gb[..., 0] - ob[..., 2]),
                     np.maximum(ob[..., 1] - gb[..., 3], gb[..., 1] - ob[..., 3]))
    scale = max(1.0, float(np.nanmax(np.abs(ob), initial=0.0)),
                float(np.nanmax(np.abs(gb), initial=0.0)))
    return gap, scale


def tangent_arc_curvature(a: float, b: float) -> float:
    r"""Signed curvature :math:`\kappa = 2b/(a^2 + b^2)` [1/m] of the arc tangent to a car's
    heading from its position through the point :math:`(a, b)` of its frame (:func:`car_frame`:
    ``a`` along the heading, ``b`` to its left; positive turns left); inf at the car itself."""
    d2 = a * a + b * b
    return math.inf if d2 == 0.0 else 2.0 * b / d2


def car_frame(robot: Any, x: np.ndarray, goal: np.ndarray
               ) -> tuple[np.ndarray, float, float] | None:
    """The position ``p`` and the goal's offset in the car's frame, ``(p, a, b)``: ``a`` along
    the heading, ``b`` to its left; None for a robot without a heading."""
    theta = robot.heading(x)
    if theta is None:
        return None
    p = np.asarray(robot.h(x), dtype=float)
    c, s = math.cos(float(theta)), math.sin(float(theta))
    dx, dy = float(goal[0]) - float(p[0]), float(goal[1]) - float(p[1])
    return p, dx * c + dy * s, -dx * s + dy * c


def capture_step(robot: Any, x: np.ndarray, dt: float, obstacles: np.ndarray,
                 goal: np.ndarray, radius: float, speed: float = math.inf,
                 short: bool = False) -> np.ndarray | None:
    r"""A certified step of a car onto its goal, when one step straight along its heading
    ends within ``radius`` of it; else None.

    Explicit Euler moves the position along the heading :math:`\theta` of the step's start,
    :math:`p_1 = p + \Delta t\, v\,(\cos\theta, \sin\theta)`, whatever the steering.  With the
    goal offset :math:`g - p = a\,(\cos\theta, \sin\theta) + b\,(-\sin\theta, \cos\theta)`,
    the speed :math:`v = a/\Delta t` ends the step at the foot of the perpendicular, :math:`|b|`
    from the goal; it qualifies when :math:`|b| <` ``radius``, :math:`v` is within the speed
    bounds (forward or reverse), the steering is held (:math:`\dot\delta = 0`), the next state
    is within the state bounds and the segment :math:`[p, p_1]` misses the obstacles (the
    certificate of :func:`escape_input`), and :math:`|v| \le` ``speed`` (with ``short``,
    a step of :math:`\pm` ``speed`` towards the foot when it is farther: a straight step
    onto a goal on the heading line that ends short of it).  A multi-point turn
    near the goal otherwise drives its legs of ``TURN_SPEED`` :math:`\Delta t` (10 cm) past
    it: the states of a leg that passes 2 cm beside the goal are 5-10 cm from it.  The speed
    bound keeps the arrival slow: the MPC that takes over at the goal starts from this input
    (:math:`u_{-1}`), and its input-rate cost carried a car that arrived at 1 m/s off again.
    """
    frame = car_frame(robot, x, goal)
    if frame is None:
        return None
    _, along, beside = frame
    v = along / dt
    if short:
        v = min(max(v, -speed), speed)
    if abs(beside) >= radius or not float(robot.u_min[0]) <= v <= float(robot.u_max[0]) \
            or v == 0.0 or abs(v) > speed:
        return None
    u = np.array([v, 0.0])
    return u if step_certified(robot, x, u, dt, obstacles, 0.0) else None


def approach_step(robot: Any, x: np.ndarray, dt: float, obstacles: np.ndarray,
                  goal: np.ndarray, min_clearance: float, speed: float, arc: bool,
                  max_backoff: float, enter: float = 0.7, max_turn: float = math.inf,
                  chords: bool = False, tolerance: float = LOCK_TOL
                  ) -> tuple[np.ndarray, bool] | None:
    r"""One certified step of a car's approach to a goal point near it, and whether it is on
    the arc (the caller passes that back as ``arc``); None when the step is not certified.

    With the goal at :math:`(a, b)` in the car's frame (:math:`a` along the heading), the arc
    tangent to the heading through the goal has the curvature :math:`\kappa = 2b/(a^2 + b^2)`
    (the same circle forward for :math:`a > 0` and in reverse for :math:`a < 0`).  A car
    follows it when :math:`|\kappa| \le \kappa_{max} = \tan\delta_{max}/L`, with the steering
    :math:`\delta = \arctan(\kappa L)` (re-aimed every step); a goal inside both turning
    circles (:math:`|\kappa| > \kappa_{max}`: beside the car, closer than the turning radius)
    it cannot reach so: the car backs off straight, away from the goal along its heading,
    which lowers :math:`|\kappa|` (:math:`|a|` grows), until
    :math:`|a| \ge \sqrt{2|b|/(c\,\kappa_{max}) - b^2}` with :math:`c` = ``enter``, where the
    arc starts (it is kept up to :math:`\kappa_{max}`: hysteresis).  None when that back-off
    is longer than ``max_backoff`` (a goal far to the side: turning towards it is shorter).
    The steering is first set standing when it is more than ``tolerance`` off (as in
    :func:`turn_step`; only when the drive after it is certified: explicit Euler moves the
    position along the heading whatever the steering); a drive step runs at ``speed``, on the
    arc at most the goal distance per step and at most :math:`\psi` = ``max_turn`` of heading
    a step, :math:`|v| \le \psi/(|\kappa|\Delta t)` (a step moves the position along the
    heading of its start, off the circle by :math:`\approx \ell^2\kappa/2` for a step
    :math:`\ell`: at 0.26 m on a circle of 0.8 m radius that pushed the goal inside the
    turning circle within two steps).  With ``chords`` the steering aims at the circle that
    the steps themselves follow: steps of length :math:`\ell` along the heading of their
    start, turned by :math:`\psi = \ell\kappa'` between them, are chords of a circle of
    curvature :math:`\kappa'` whose tangent at :math:`p` lies :math:`\psi/2` behind the
    heading, so :math:`\kappa' = 2(b\cos\tfrac\psi2 + a\sin\tfrac\psi2)/(a^2 + b^2)`
    (three fixed-point iterations, while at least two steps are left: the steering set now
    turns the heading from the next step on); aimed at :math:`\kappa` itself a car at 1.3 m/s lagged
    outside the circle until the goal was inside its turning circle.  Certified like
    :func:`turn_step`'s applied step: state bounds, segment :math:`[p, p_1]` disjoint from
    the obstacles, :math:`p_1` at least ``min_clearance`` from them.
    """
    lock = getattr(robot, "max_steering", None)
    frame = car_frame(robot, x, goal)
    if lock is None or frame is None:
        return None
    wheelbase = float(robot.wheelbase)
    _, a, b = frame
    d2 = a * a + b * b
    if d2 == 0.0:
        return None
    kappa, kmax = tangent_arc_curvature(a, b), robot.max_curvature
    arc = abs(kappa) <= (kmax if arc else enter * kmax)
    if not arc and math.sqrt(max(0.0, 2.0 * abs(b) / (enter * kmax) - b * b)) - abs(a) \
            > max_backoff:
        return None
    if arc:
        gear, want = (1.0 if a >= 0.0 else -1.0), math.atan(kappa * wheelbase)
    else:
        gear, want = (-1.0 if a >= 0.0 else 1.0), 0.0
    v_lim = float(robot.u_max[0]) if gear > 0 else float(robot.u_min[0])
    v = gear * min(speed, abs(v_lim), math.sqrt(d2) / dt if arc else math.inf,
                   max_turn / (abs(kappa) * dt) if arc and kappa != 0.0 else math.inf)
    if arc and chords and v != 0.0 and 2.0 * abs(v) * dt <= math.sqrt(d2):
        # steps of length l along the heading of their start with the heading turned by
        # psi = l kappa' between them are the chords of a circle whose tangent at p lies
        # psi/2 behind the heading: the curvature through the goal of that circle
        ell, k1 = abs(v) * dt, kappa
        for _ in range(3):
            half = 0.5 * ell * k1 * gear
            k1 = 2.0 * (b * math.cos(half) + a * math.sin(half)) / d2
        want = math.atan(min(max(k1, -kmax), kmax) * wheelbase)
    u = _steer_and_drive(robot, x, dt, np.asarray(obstacles, dtype=object), want, v,
                         min_clearance, tolerance)
    return None if u is None else (u, arc)


def pursue_step(robot: Any, x: np.ndarray, dt: float, obstacles: np.ndarray,
                point: np.ndarray, min_clearance: float, speed: float, gear: int
                ) -> np.ndarray | None:
    r"""One certified step of a car in ``gear`` (+1 forward, -1 reverse) along the arc
    tangent to its heading through ``point`` on that side of it (driving out of a slot along
    its way); None when ``point`` is not on the gear's side of the car, the gear does not
    exist, or no step is certified.

    With ``point`` at :math:`(a, b)` in the car's frame, :math:`g\,a > 0`, the arc has the
    curvature :math:`\kappa = 2b/(a^2 + b^2)` (as in :func:`approach_step`; the same circle
    ahead of the car and behind it), clipped to :math:`\pm\kappa_{max} =
    \pm\tan\delta_{max}/L`: the steering :math:`\delta = \arctan(\kappa L)` re-aimed every
    step turns the car's front (forward) or rear (reverse) onto the way (pure pursuit; the
    kinematic bicycle's rear axle follows arcs of curvature :math:`\tan\delta/L` in either
    gear).  The first of the speeds ``_TURN_SPEEDS`` of ``speed`` in the gear whose step is
    certified is taken, steering on the way, or first standing when the steering is farther
    off than one step's rate reaches (the pursuit's steering moves a little every step;
    standing for each change halved the speed); certified as :func:`approach_step`'s step
    (state bounds, segment :math:`[p, p_1]` disjoint from the obstacles, :math:`p_1` at least
    ``min_clearance`` from them).  Explicit Euler moves the position along the heading of the
    step's start whatever the steering, so the steering decides only where later steps go:
    the point should be near (the caller's path point one step along), or the arc cuts the
    corner where the way leaves a slot round the end of its wall.
    """
    lock = getattr(robot, "max_steering", None)
    frame = car_frame(robot, x, point)
    v_lim = float(robot.u_max[0]) if gear > 0 else float(robot.u_min[0])
    if lock is None or frame is None or gear * v_lim <= 0.0:
        return None
    _, a, b = frame
    if gear * a <= 0.0:
        return None
    wheelbase = float(robot.wheelbase)
    kmax = robot.max_curvature
    kappa = min(max(tangent_arc_curvature(a, b), -kmax), kmax)
    want = math.atan(kappa * wheelbase)
    reach = dt * max(-float(robot.u_min[1]), float(robot.u_max[1]))
    obstacles = np.asarray(obstacles, dtype=object)
    for f in _TURN_SPEEDS:
        u = _steer_and_drive(robot, x, dt, obstacles, want,
                             gear * min(speed, gear * v_lim) * f, min_clearance, reach)
        if u is not None:
            return u
    return None


def back_step(robot: Any, x: np.ndarray, dt: float, obstacles: np.ndarray,
              point: np.ndarray, min_clearance: float, speed: float) -> np.ndarray | None:
    r"""One certified reverse step of a car along the arc tangent to its heading through
    ``point`` behind it (backing out along its way): :func:`pursue_step` in reverse; None
    when ``point`` is not behind the car, the car cannot reverse, or no step is certified."""
    return pursue_step(robot, x, dt, obstacles, point, min_clearance, speed, -1)


def _steer_and_drive(robot: Any, x: np.ndarray, dt: float, obstacles: np.ndarray,
                     want: float, v: float, min_clearance: float,
                     tolerance: float) -> np.ndarray | None:
    """The drive at speed ``v`` steering towards ``want`` (rate-limited), or the stand-still
    that steers first when the wheel is more than ``tolerance`` off (only when that drive is
    certified, :func:`step_certified` with ``min_clearance``); None when the drive is not
    certified or ``v`` is 0."""
    delta = float(x[3])
    rate = min(max((want - delta) / dt, float(robot.u_min[1])), float(robot.u_max[1]))
    if v == 0.0:
        return None
    u = np.array([v, rate])
    if not step_certified(robot, x, u, dt, obstacles, min_clearance):
        return None
    if abs(want - delta) > tolerance:  # steer standing first (the drive above is certified)
        u = np.array([0.0, rate])
        return u if rate != 0.0 and robot.state_in_bounds(robot.f(x, u, dt)) else None
    return u

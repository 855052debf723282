r"""Stall monitor: is the robot standing while a way is open?

Over a sliding window of ``window`` seconds the monitor keeps, per step, the robot position,
the distance to the goal, the length of the reference path (how far the way ahead is open)
and what kind of input was applied.  The robot is **stalled** when, over the whole window,

- it stayed within ``distance`` of where the window began,
- it has not arrived (:meth:`StallMonitor.arrived`), and
- the way was open: the reference path was longer than ``distance`` in most steps of the
  window.  A short path means the guiding field ends at the robot (an obstacle in the way,
  e.g. a moving one that the robot waits for): that is a *hold*, not a stall.

The cause (:class:`StallCause`) is what the window's steps applied, by majority: no admissible
clearance (``too_close``), a certified substitute input (``fallback``), or the MPC's own
optimal input, which either kept the robot still (``standstill_optimal``) or moved it by less
than ``distance`` in the window (``creeping``).

**Arrival** (:meth:`StallMonitor.arrived`, the controller's rule too: no escape and no
multi-point turn once arrived) has hysteresis: the robot arrives when it comes within
``goal_radius`` of the goal and stays arrived until it is farther than ``goal_radius +
arrival_margin`` (displaced) or the goal moves by more than the margin from where it was
reached.  Without the margin an arrived car that the MPC let drift a few millimetres past
``goal_radius`` faced its goal at a random angle (the direction to a point 5 cm away),
counted as creeping and started a multi-point turn that drove it off again.
"""

from __future__ import annotations

import enum
import math
from collections import deque

import numpy as np

__all__ = ["StallCause", "StallMonitor", "StepKind"]


class StepKind(enum.Enum):
    """What a controller step applied (the monitor's input)."""

    MPC = "mpc"
    FALLBACK = "fallback"
    TOO_CLOSE = "too_close"


class StallCause(enum.StrEnum):
    """Why the robot is stalled (see the module docstring)."""

    TOO_CLOSE = "too_close"
    FALLBACK = "fallback"
    STANDSTILL_OPTIMAL = "standstill_optimal"
    CREEPING = "creeping"


class StallMonitor:
    """Sliding-window stall detection (module docstring).

    Parameters
    ----------
    dt : float
        Sampling time [s].
    window : float
        Window length [s].
    distance : float
        Displacement [m] below which the robot counts as standing over the window; also the
        path length below which the way counts as blocked.
    goal_radius : float
        Distance [m] to the goal within which the robot arrives.
    arrival_margin : float
        An arrived robot stays arrived until it is farther than ``goal_radius +
        arrival_margin`` [m] from the goal (:meth:`arrived`).
    """

    def __init__(self, dt: float, window: float = 5.0, distance: float = 0.1,
                 goal_radius: float = 0.05, arrival_margin: float = 0.05) -> None:
        self.dt = float(dt)
        self.arrival_margin = float(arrival_margin)
        self.n = max(2, math.ceil(window / dt - 1e-9) + 1)
        self.distance = float(distance)
        self.goal_radius = float(goal_radius)
        # per step (goal distance, path length, kind); the positions in a ring of n rows
        self._buf: deque[tuple[float, float, StepKind]] = deque(maxlen=self.n)
        self._pos = np.empty((self.n, 2))
        self._count = 0  # steps recorded since the reset (row count % n is the next one)
        #: the goal the robot arrived at (None: not arrived)
        self._arrived_at: tuple[float, float] | None = None

    def reset(self) -> None:
        """Forget the window and the arrival."""
        self._buf.clear()
        self._count = 0
        self._arrived_at = None

    def arrived(self, goal: np.ndarray, goal_distance: float) -> bool:
        r"""Whether the robot has arrived at ``goal``, with hysteresis (module docstring).

        With :math:`d` the goal distance, :math:`r` ``goal_radius`` and :math:`m`
        ``arrival_margin``: arrived becomes True when :math:`d \le r` and False when
        :math:`d > r + m` or the goal is more than :math:`m` from the one the robot arrived
        at (a new goal); in between it keeps its value.  Call once per step, before
        :meth:`update` (which counts an arrived robot as not stalled).
        """
        g = (float(goal[0]), float(goal[1]))
        a = self._arrived_at
        if a is not None and math.hypot(g[0] - a[0], g[1] - a[1]) > self.arrival_margin:
            self._arrived_at = None  # a new goal (one that moved less keeps the arrival)
        if goal_distance <= self.goal_radius:
            if self._arrived_at is None:
                self._arrived_at = g
        elif goal_distance > self.goal_radius + self.arrival_margin:
            self._arrived_at = None
        return self._arrived_at is not None

    def goal_progress(self, seconds: float) -> float | None:
        r"""How much closer to the goal the robot came over the last ``seconds`` [m].

        :math:`d_{k-n} - \min_{k-n \le j \le k} d_j` over the last :math:`n` recorded steps
        (:math:`n` = ``seconds / dt``, at most the window); None while fewer are recorded.
        """
        return self._progress(seconds, 0)

    def path_progress(self, seconds: float) -> float | None:
        r"""How much the reference path shortened over the last ``seconds`` [m]: as
        :meth:`goal_progress` on the recorded path lengths :math:`L_j`.  Far from the goal the
        path is as long as the horizon lets it be, so this stays near 0 while the robot drives
        (the multi-point turn's trigger, :mod:`tunnelqp.turn`, relies on that)."""
        return self._progress(seconds, 1)

    def displacement(self, seconds: float) -> float | None:
        r"""How far [m] the robot got from where it was ``seconds`` ago, at most, over the
        last :math:`n` recorded steps (:math:`\max_j \|p_j - p_{k-n}\|`, :math:`n` as in
        :meth:`goal_progress`); None while fewer are recorded."""
        n = self._steps(seconds)
        if min(self._count, self.n) < n:
            return None
        rows = [(self._count - n + k) % self.n for k in range(n)]
        P = self._pos[rows]
        return float(np.max(np.hypot(*(P - P[0]).T)))

    def _steps(self, seconds: float) -> int:
        """The recorded steps that span ``seconds`` (at least 2, at most the window)."""
        return min(self.n, max(2, math.ceil(seconds / self.dt - 1e-9) + 1))

    def _progress(self, seconds: float, i: int) -> float | None:
        n = self._steps(seconds)
        if len(self._buf) < n:
            return None
        d = [b[i] for b in list(self._buf)[-n:]]
        return d[0] - min(d)

    def update(self, pos: np.ndarray, goal_distance: float, path_length: float,
               kind: StepKind) -> StallCause | None:
        """Record one step; return the stall cause, or None when the robot is not stalled."""
        newest = self._count % self.n
        self._pos[newest] = pos[:2]
        self._count += 1
        self._buf.append((float(goal_distance), float(path_length), kind))
        if len(self._buf) < self.n or goal_distance <= self.goal_radius \
                or self._arrived_at is not None:
            return None
        P = self._pos  # the window, full: the oldest row is the one written next
        first = P[self._count % self.n]
        moved = float(np.hypot(*(P[newest] - first)))
        if moved >= self.distance:
            return None  # the spread below is at least this (the common case: driving)
        spread = float(np.max(np.hypot(*(P - first).T)))
        if spread >= self.distance:
            return None
        open_way = sum(b[1] > self.distance for b in self._buf)
        if 2 * open_way <= len(self._buf):
            return None  # a hold: the way ahead is blocked
        kinds = [b[2] for b in self._buf]
        half = len(kinds) / 2
        if kinds.count(StepKind.TOO_CLOSE) > half:
            return StallCause.TOO_CLOSE
        if kinds.count(StepKind.TOO_CLOSE) + kinds.count(StepKind.FALLBACK) > half:
            return StallCause.FALLBACK
        return StallCause.CREEPING if moved > 0.1 * self.distance else \
            StallCause.STANDSTILL_OPTIMAL

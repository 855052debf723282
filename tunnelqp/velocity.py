r"""Velocities of obstacles seen only as polygons at successive calls (no motion model).

Matching.  Obstacle :math:`i` at the call at time :math:`t_k` is matched with one of the
previous call by its user-given id (the keys of a mapping passed to
:meth:`TunnelController.step <tunnelqp.controller.TunnelController.step>`), else by nearest
centroid: pairs (previous, current) are taken in increasing centroid distance, each obstacle
at most once, while the distance is at most ``gate_speed`` :math:`\cdot (t_k - t_{k-1})`.
Unmatched obstacles are new (fresh ids, velocity unknown).

Filter.  With centroids :math:`c_k` (the polygon's area centroid), the finite difference
:math:`w_k = (c_k - c_{k-1})/(t_k - t_{k-1})` is smoothed exponentially,

.. math:: \hat v_k = \alpha\,w_k + (1 - \alpha)\,\hat v_{k-1}, \qquad \hat v = w
          \text{ at the first difference},

:math:`\alpha` = ``smoothing`` (1 = no smoothing).  A rigid translation at constant velocity
is estimated exactly from the second sighting on; for a velocity changing at rate
:math:`\|\dot v\| \le A` the lag error tends to at most :math:`A\,\Delta t / \alpha`.  The
estimate carries no bound, so the velocity-aware clearance does not rely on it (it uses
motion models or a speed bound, :mod:`tunnelqp.sweep`); it is reported for monitoring and
for users' own logic.  :meth:`VelocityEstimator.reset` forgets everything.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from dataclasses import dataclass

import numpy as np
import shapely

from tunnelqp.errors import InvalidParameterError

__all__ = ["VelocityEstimate", "VelocityEstimator"]


@dataclass(frozen=True, eq=False)
class VelocityEstimate:
    """Estimated velocities at one call.

    Attributes
    ----------
    t : float
    ids : tuple
        Obstacle ids (user-given, or ``"auto#k"`` from matching), in input order.
    centroids, velocities : ndarray, shape (n, 2)
    known : ndarray of bool, shape (n,)
        False for obstacles seen for the first time (velocity 0, unknown).
    """

    t: float
    ids: tuple
    centroids: np.ndarray
    velocities: np.ndarray
    known: np.ndarray


class VelocityEstimator:
    """Finite difference + exponential smoothing of obstacle centroids (module docstring).

    Parameters
    ----------
    smoothing : float
        :math:`\\alpha \\in (0, 1]`.
    gate_speed : float
        Largest centroid speed [m/s] accepted by nearest-centroid matching.
    """

    def __init__(self, smoothing: float = 0.5, gate_speed: float = 5.0) -> None:
        if not (isinstance(smoothing, (int, float)) and 0 < smoothing <= 1):
            raise InvalidParameterError(f"smoothing={smoothing!r} must lie in (0, 1]")
        if not (isinstance(gate_speed, (int, float)) and gate_speed > 0):
            raise InvalidParameterError(f"gate_speed={gate_speed!r} must be > 0")
        self.smoothing = float(smoothing)
        self.gate_speed = float(gate_speed)
        self.reset()

    def reset(self) -> None:
        """Forget all tracks."""
        self._t: float | None = None
        # the tracks of the last call, as rows: ids (in that call's order), their row, the
        # centroids, the velocities and whether a velocity is known
        self._ids: list[Hashable] = []
        self._row: dict[Hashable, int] = {}
        self._cents = np.zeros((0, 2))
        self._vels = np.zeros((0, 2))
        self._known = np.zeros(0, dtype=bool)
        self._next = 0

    def _match(self, cents: np.ndarray, dt: float) -> list[Hashable]:
        prev_ids = self._ids
        ids: list[Hashable | None] = [None] * len(cents)
        if prev_ids and len(cents):
            prev = self._cents
            d = np.hypot(*(cents[:, None, :] - prev[None, :, :]).transpose(2, 0, 1))
            if _kept_order(d, self.gate_speed * dt):
                return list(prev_ids)  # what the greedy matching below gives then
            order = np.argsort(d, axis=None)
            used_new: set[int] = set()
            used_old: set[int] = set()
            pairs = min(len(cents), len(prev_ids))  # no more matches once either side is used up
            gate = self.gate_speed * dt
            for flat in order.tolist():
                a, b = divmod(flat, len(prev_ids))
                if d[a, b] > gate:
                    break
                if a in used_new or b in used_old:
                    continue
                ids[a] = prev_ids[b]
                used_new.add(a)
                used_old.add(b)
                if len(used_new) == pairs:
                    break
        for i in range(len(ids)):
            if ids[i] is None:
                ids[i] = f"auto#{self._next}"
                self._next += 1
        return ids  # type: ignore[return-value]

    def update(self, t: float, polygons: Sequence[shapely.Geometry],
               ids: Sequence[Hashable] | None = None,
               centroids: np.ndarray | None = None) -> VelocityEstimate:
        """Record the polygons seen at time ``t`` and return their velocity estimates;
        ``centroids``: their centroids (``shapely.centroid``'s coordinates, ``(n, 2)``) when
        the caller has them (``tunnelqp.sweepflat.pose_centroids``)."""
        t = float(t)
        n = len(polygons)
        if centroids is not None:
            cents = np.asarray(centroids, dtype=float).reshape(n, 2)
        else:
            cents = (np.asarray(shapely.get_coordinates(shapely.centroid(
                np.asarray(polygons, dtype=object)))).reshape(n, 2) if n else np.zeros((0, 2)))
        dt = None if self._t is None else t - self._t
        if dt is not None and dt <= 0:  # same instant again, or time went back: restart
            self.reset()
            dt = None
        if ids is None:
            ids = self._match(cents, dt) if dt is not None else [
                f"auto#{self._next + i}" for i in range(n)]
            if dt is None:
                self._next += n
        else:
            ids = list(ids)
            if len(set(ids)) != n:
                raise InvalidParameterError("obstacle ids must be unique")
        vel = np.zeros((n, 2))
        known = np.zeros(n, dtype=bool)
        a = self.smoothing
        same = ids == self._ids  # (the same obstacles in the same order: every row a hit)
        if dt is not None:  # the tracks seen before, all at once
            hit: slice | np.ndarray
            rows: slice | np.ndarray
            if same:
                hit = rows = slice(0, n)  # (as the index 0..n-1, without a gather)
            else:
                got = [self._row.get(key) for key in ids]
                hit = np.array([i for i, r in enumerate(got) if r is not None], dtype=np.int64)
                rows = np.array([got[i] for i in hit.tolist()], dtype=np.int64)
            if n if isinstance(hit, slice) else len(hit):
                w = (cents[hit] - self._cents[rows]) / dt
                smooth = self._known[rows]
                prev = np.where(smooth[:, None], self._vels[rows], 0.0)
                vel[hit] = np.where(smooth[:, None], a * w + (1 - a) * prev, w)
                known[hit] = True
        # the tracks keep their own copies (the estimate's arrays go to the caller)
        if not same:  # (else the rows of the ids are those of the last call)
            self._ids = list(ids)
            self._row = {key: i for i, key in enumerate(self._ids)}
        self._cents, self._vels, self._known = cents.copy(), vel.copy(), known.copy()
        self._t = t
        return VelocityEstimate(t=t, ids=tuple(ids), centroids=cents, velocities=vel,
                                known=known)


def _kept_order(d: np.ndarray, gate: float) -> bool:
    r"""True when the greedy matching of :meth:`VelocityEstimator._match` on the distances
    ``d`` (current x previous, square) pairs every obstacle with the one in its own place:
    every :math:`d_{ii} \le` ``gate`` and every :math:`d_{ab} > \max(d_{aa}, d_{bb})`,
    :math:`a \ne b`.  Then, pairs being taken in increasing distance, :math:`(a, a)` comes
    before every other pair of :math:`a` and finds both ends free (no pair off the diagonal
    can be taken before its ends' own pairs), so the greedy result is the diagonal (the
    check is one array expression instead of the sort and the loop)."""
    n = d.shape[0]
    if d.shape[1] != n:
        return False
    diag = np.diagonal(d)
    if not np.all(diag <= gate):
        return False
    off = d > np.maximum(diag[:, None], diag[None, :])
    np.fill_diagonal(off, True)
    return bool(np.all(off))

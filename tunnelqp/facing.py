r"""Whether a car faces the way: the definition and constants the turn's trigger, the
planned turn's hand-back and the controller's realignment share.

A car's multi-point turn (:class:`tunnelqp.turn.MultipointTurn`) starts when the car faces
away from its way and gets nowhere: beyond ``TURN_ENTER`` off the chord to the path point
``TURN_AHEAD`` along; a running turn's legs, and the controller's realignment, end within
``ALIGNED`` of their way.  The planned turn (:mod:`tunnelqp.manoeuvre`) hands back to the MPC
in a state that faces the way of the path it was searched on, :func:`faces_way`: for a car
state :math:`x = (p, \theta, \delta)` and a path polyline :math:`r_0 \dots r_m` with
:math:`[r_j, r_{j+1}]` the segment nearest :math:`p`,

.. math::

    d(p, [r_j, r_{j+1}]) \le d_{on},\qquad e_n < a,

with the *near error* :math:`e_n = |\mathrm{wrap}(\angle(r_k - r_j) - \theta)|`, :math:`r_k`
the first vertex ``PLAN_ALONG`` beyond :math:`r_j` (near the path's end, the chord from
:math:`p` to :math:`r_m`): the path's own way where the car is; :math:`d_{on}` =
``PLAN_ON_PATH``, :math:`a` = ``ALIGNED``.

The near way and the trigger's far chord can disagree where the path bends just ahead: a
hand-back facing the near way can be more than ``TURN_ENTER`` off the chord ``TURN_AHEAD``
along (docs/design/liveness.md §44 class C; the variants that make them agree, and why none
is used, §46).
"""

from __future__ import annotations

import math

from tunnelqp.compilecache import kernel
from tunnelqp.geometry.predicates import point_segment_d2

__all__ = [
    "ALIGNED",
    "PLAN_ALONG",
    "PLAN_ON_PATH",
    "TURN_AHEAD",
    "TURN_ENTER",
    "faces_way",
    "near_error",
]

#: Heading error [rad] below which a robot faces the way (also the controller's realignment
#: rule and a turn's end), and above which (``TURN_ENTER``) a car that stalls turns.
ALIGNED = 0.2
TURN_ENTER = 0.6
#: Arc length [m] of the chord a turn reads its way from (steadier than the next step's
#: reference, which swings with the field near obstacles).
TURN_AHEAD = 3.0
#: The near way: within ``PLAN_ON_PATH`` [m] of the path, the heading measured against the
#: chord from the nearest segment's start to the vertex ``PLAN_ALONG`` [m] further.
PLAN_ON_PATH = 0.1
PLAN_ALONG = 0.6


@kernel(internal=True)
def _nearest_segment(x, path):
    """(index j, squared distance) of the segment [r_j, r_j+1] of ``path`` nearest ``x``."""
    m = path.shape[0]
    j = 0
    best = math.inf
    for q in range(max(m - 1, 1)):
        b = min(q + 1, m - 1)
        d2 = point_segment_d2(x[0], x[1], path[q, 0], path[q, 1], path[b, 0], path[b, 1])
        if d2 < best:
            best = d2
            j = q
    return j, best


@kernel(internal=True)
def _wrap_abs(a):
    """|a| wrapped to [0, pi]."""
    return abs((a + math.pi) % (2.0 * math.pi) - math.pi)


@kernel
def near_error(x, path, along, d_on):
    """(near error e_n [rad], distance beyond ``d_on`` [m]) of state ``x`` to the polyline
    ``path`` (m, 2) (module docstring; ``along`` the chord's length)."""
    m = path.shape[0]
    j, best = _nearest_segment(x, path)
    k = j
    run = 0.0
    while k + 1 < m and run < along:
        run += math.hypot(path[k + 1, 0] - path[k, 0], path[k + 1, 1] - path[k, 1])
        k += 1
    if run < along:  # near the path's end: the chord from the car to its last vertex
        dx = path[m - 1, 0] - x[0]
        dy = path[m - 1, 1] - x[1]
    else:
        dx = path[k, 0] - path[j, 0]
        dy = path[k, 1] - path[j, 1]
    return _wrap_abs(math.atan2(dy, dx) - x[2]), max(0.0, math.sqrt(best) - d_on)


@kernel
def faces_way(x, path):
    """Whether the car at state ``x`` faces the way of the path polyline ``path`` (m, 2):
    within ``PLAN_ON_PATH`` of it and the near error below ``ALIGNED`` (module docstring)."""
    if path.shape[0] < 2:
        return False
    e, off = near_error(x, path, PLAN_ALONG, PLAN_ON_PATH)
    return off == 0.0 and e < ALIGNED

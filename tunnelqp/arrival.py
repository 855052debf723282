r"""A car's arrival at its goal: certified steps on the arc through the goal, slowing down.

The MPC brings a car into its last metre at up to full speed (1.5 m/s, 0.3 m a step), along
a field path that may bend there or pass the goal (the path of a car is never the goal
chord, liveness.md mechanism 23, so no arrival cost applies before it ends at the goal); the
steering, rate-limited to 1 rad/s, moves 0.2 rad a step, and the car's turning radius is
:math:`R = L/\tan\delta_{max}` = 0.73 m.  Such an approach cannot be followed onto a point:
the car ends 0.1-0.3 m beside the goal, inside its turning circle, where no arc reaches it,
and a multi-point turn drives it 0.3-0.45 m off and back (liveness.md, mechanism 27).

Within ``ARRIVAL_RANGE`` of the goal, when the goal lies on an arc tangent to the car's
heading that the car can drive (curvature :math:`|\kappa| = 2|b|/(a^2 + b^2) \le`
``ARRIVAL_ENTER`` :math:`\kappa_{max}`, kept up to :math:`\kappa_{max}`, the goal at
:math:`(a, b)` in the car's frame; :func:`goal_arc`) and that arc keeps min(``keep``,
clearance) from the obstacles, the car drives it instead of the MPC's plan
(:func:`tunnelqp.escape.approach_step` with no back-off, its steering corrected for the
chords of the explicit Euler steps), at the arrival speed

.. math:: v_{arr}(d) = \sqrt{2\,a_{arr}\,d}, \qquad a_{arr} = \text{ARRIVAL\_DECEL},

the speed from which a constant deceleration :math:`a_{arr}` stops it in the distance
:math:`d` left to the goal, at most :math:`d/\Delta t` and at most ``ARRIVAL_TURN`` of the
arc's heading a step.  The last step is the capture (:func:`tunnelqp.escape.capture_step`:
one straight step that ends within ``CAPTURE`` x goal radius of the goal), at most
:math:`v_{arr}(d)` too: the MPC that takes over at the goal starts from that input
(:math:`u_{-1}`), and its input-rate cost carried a car that arrived at 1 m/s off again.
Nothing changes when the goal is not on such an arc (beside the car: the MPC and the
multi-point turn as before), nor for robots that turn in place.

Every step is certified like a turn step: state bounds, the segment :math:`[p, p_1]` of the
exact model disjoint from the obstacles, :math:`p_1` at least min(``keep``, clearance) from
them (the controller's continuous-time guard applies after, as to every input).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import shapely

from tunnelqp.escape import (
    EscapeKind,
    EscapeReason,
    approach_step,
    capture_step,
    car_frame,
    clearance,
    tangent_arc_curvature,
)
from tunnelqp.turn import CAPTURE
from tunnelqp.world import obstacle_polygons

__all__ = ["ARRIVAL", "ARRIVAL_DECEL", "ARRIVAL_ENTER", "ARRIVAL_RANGE", "ARRIVAL_TURN",
           "HELD", "CarArrival", "arrival_speed", "goal_arc"]

#: The escape stage's status and reason of an arrival step (``StepInfo.stages["escape"]``).
ARRIVAL = (EscapeKind.ARRIVAL, EscapeReason.GOAL_ARC)
#: The escape stage's status and reason of a step that holds a robot (any model) still at
#: its goal once arrived (:meth:`tunnelqp.stall.StallMonitor.arrived`; liveness.md, "Car
#: arrival: stop at the goal"): the stand-still, certified wherever the robot stands.
HELD = (EscapeKind.HELD, EscapeReason.ARRIVED)
#: Deceleration [m/s^2] of the arrival speed profile :func:`arrival_speed`.
ARRIVAL_DECEL = 1.0
#: Distance [m] to the goal within which the arrival runs (the horizon's reach at full
#: speed, N dp_max with the paper's N = 5, dt = 0.2 s, 1.5 m/s).
ARRIVAL_RANGE = 1.5
#: Entry curvature of the arc as a fraction of the car's largest, kept up to the largest
#: (hysteresis: the steering's lag moves the re-aimed curvature a little every step).
ARRIVAL_ENTER = 0.9
#: Largest heading change [rad] of one step on the arc (:func:`tunnelqp.escape.approach_step`).
ARRIVAL_TURN = 0.1


def arrival_speed(distance: float) -> float:
    r"""The arrival speed :math:`\sqrt{2\,a_{arr}\,d}` [m/s] at the distance ``distance`` [m]
    from the goal (``ARRIVAL_DECEL`` :math:`a_{arr}`): 1.41 m/s at 1 m, 0.32 m/s at 5 cm.

    >>> round(arrival_speed(0.5), 3)
    1.0
    """
    return math.sqrt(2.0 * ARRIVAL_DECEL * max(float(distance), 0.0))


def goal_arc(robot: Any, x: np.ndarray, goal: np.ndarray, samples: int = 9
             ) -> tuple[float, np.ndarray] | None:
    r"""The arc tangent to the car's heading from its position to ``goal``: its curvature
    :math:`\kappa = 2b/(a^2 + b^2)` and ``samples`` points along it (shape (samples, 2)),
    with the goal at :math:`(a, b)` in the car's frame; None for a robot without a heading or
    a goal at the car.  The arc turns the heading by :math:`\varphi = 2\,\mathrm{sgn}(a)
    \operatorname{atan2}(b, |a|)` over the arc length :math:`\varphi/\kappa` (forward for
    :math:`a > 0`, in reverse behind the car); its points at the arc lengths :math:`s` are
    :math:`(\sin\kappa s, 1 - \cos\kappa s)/\kappa` in the car's frame.
    """
    frame = car_frame(robot, x, goal)
    if frame is None:
        return None
    p, a, b = frame
    theta = float(robot.heading(x))
    c, s_ = math.cos(theta), math.sin(theta)
    d2 = a * a + b * b
    if d2 == 0.0:
        return None
    kappa = tangent_arc_curvature(a, b)
    phi = (2.0 if a >= 0.0 else -2.0) * math.atan2(b, abs(a))
    s = np.linspace(0.0, 1.0, samples) * (phi / kappa if kappa != 0.0 else a)
    if kappa != 0.0:
        fa, fb = np.sin(kappa * s) / kappa, (1.0 - np.cos(kappa * s)) / kappa
    else:
        fa, fb = s, np.zeros_like(s)
    pts = np.column_stack([p[0] + fa * c - fb * s_, p[1] + fa * s_ + fb * c])
    pts[-1] = goal
    return kappa, pts


class CarArrival:
    """The arrival of a car (no turn in place) within ``ARRIVAL_RANGE`` of its goal (module
    docstring); keeps whether the car is on the arc (hysteresis of the arc's curvature)."""

    def __init__(self) -> None:
        self._arc = False

    def reset(self) -> None:
        """Forget the arc (a new goal approach starts at the entry curvature)."""
        self._arc = False

    def step(self, robot: Any, dt: float, x: np.ndarray, t: float, obstacles: Any,
             keep: float, goal: np.ndarray, goal_radius: float) -> np.ndarray | None:
        r"""The certified arrival step at state ``x`` and time ``t``, or None (the MPC's
        input stands).

        Parameters
        ----------
        robot, dt, x, t
            The robot model, sampling time, state and time of this step.
        obstacles
            What the step's world was built from (their polygons at ``t`` certify the step).
        keep
            The clearance a step keeps where the robot has it (min(keep, clearance)); the
            controller passes :math:`(1 - f)\rho_0`, as to the multi-point turn.
        goal
            The goal (the step runs within ``ARRIVAL_RANGE`` of it).
        goal_radius
            The arrival radius [m] (:class:`tunnelqp.stall.StallMonitor`).
        """
        if robot.turns_in_place or robot.heading(x) is None:
            self._arc = False
            return None
        pos = np.asarray(robot.h(x), dtype=float)
        d = math.hypot(float(goal[0]) - float(pos[0]), float(goal[1]) - float(pos[1]))
        if d > ARRIVAL_RANGE:
            self._arc = False
            return None
        polys = obstacle_polygons(obstacles, t)
        speed = arrival_speed(d)
        uc = capture_step(robot, x, dt, polys, goal, CAPTURE * goal_radius, speed, short=True)
        if uc is not None:
            return uc
        arc = goal_arc(robot, x, goal)
        keep = min(keep, clearance(polys, pos))
        if arc is None or (len(polys) and float(shapely.distance(
                polys, shapely.linestrings(arc[1])).min()) < keep):
            self._arc = False  # the arc to the goal meets an obstacle: the MPC's way
            return None
        ua = approach_step(robot, x, dt, polys, goal, keep, speed, self._arc, 0.0,
                           ARRIVAL_ENTER, ARRIVAL_TURN, chords=True,
                           tolerance=dt * max(-float(robot.u_min[1]), float(robot.u_max[1])))
        if ua is None or not ua[1]:  # (no back-off: a goal beside the car is the turn's)
            self._arc = False
            return None
        self._arc = True
        return ua[0]

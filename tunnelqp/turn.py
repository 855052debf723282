r"""A car's multi-point turn: the manoeuvre over :func:`tunnelqp.escape.turn_step`.

A car (the heading changes only while it moves, turning radius :math:`R = L/\tan\delta_{max}`)
that stands at an angle :math:`\alpha` to its way moves sideways by :math:`R(1-\cos\alpha)`
while it turns forward onto it.  Inside a tunnel of radius :math:`e_{max} \le f\rho` narrower
than that, no input keeps the tunnel and turns: the MPC creeps back and forth, or circles a
goal inside the turning circle.  :class:`MultipointTurn` then turns the car on the spot:
forward at full lock and reverse at the opposite lock turn the heading the same way, so
alternating legs of at most ``TURN_LEG`` turn it within about a leg of where it stands.  Every
step is :func:`tunnelqp.escape.turn_step`'s: rolled on the exact model and kept only when each
segment misses the obstacles and ends at least min(keep, current clearance) from them, so the
manoeuvre is as safe as any other certified substitute input (it may leave the tunnel, never
the free space).

Constants (owned here, but ``ALIGNED``, ``TURN_ENTER`` and ``TURN_AHEAD``, which
:mod:`tunnelqp.facing` owns for the planned turn's hand-back too): ``ALIGNED`` the heading
error [rad] below which a robot faces the way (also the controller's realignment rule); a
turn starts beyond ``TURN_ENTER`` [rad] when
the MPC creeps or the goal came less than ``TURN_PROGRESS`` [m] closer over the last
``TURN_WINDOW`` [s], and beyond ``TURN_ENTER_CREEPING`` when both hold (a car that creeps less
than 0.6 rad off the way in a slot drove into the wall and back for good with the
realignment's single steps; the lower threshold alone also fired at a cold start, where the
MPC's first steps are short); a leg is ``TURN_LEG`` [m] (a goal
approach: at most twice the goal distance, at least ``TURN_LEG_MIN``) at ``TURN_SPEED``
[m/s]; a turn lasts at most
``TURN_MAX_STEPS`` steps, and after one that found both gears blocked no new one starts for
``TURN_COOLDOWN`` steps; the way to face is the chord to the path point ``TURN_AHEAD`` steps
along (steadier than the next step's reference, which swings with the field near obstacles),
or the path point ``TURN_NEAR`` along for a car that got less than ``TURN_STOOD`` over
``TURN_WINDOW`` facing more than ``TURN_ENTER`` away from it.  In a goal approach
(``CAPTURE``, ``MISS``, ``APPROACH``, fractions of the goal radius and a distance) the turn
steps onto the goal when one straight step ends near it, drives the arc through it when the
goal is near, and faces it only when its heading line passes close to it (:meth:`step`).
Nearer the goal than ``TURN_LEG_MIN`` no turn runs while the goal lies within the arrival
radius of the car's heading line: a straight creep reaches it, and a leg would drive past it.

A turn also starts, creeping or not, when the path ends at a near route waypoint (shorter
than ``TURN_LEG_MAX``) inside the car's turning circle (:func:`arc_curvature` above
:math:`\kappa_{max}`): at a doorway that waypoint slides along the jamb as the car moves, and
the MPC drove at the lock after it until it crept (docs/design/liveness.md, the rooms
doorway mechanism).

The pace (docs/design/liveness.md, mechanism 25): where the way runs on beyond a leg, a leg
lasts the rotation it has left, :math:`R|e|` between ``TURN_LEG`` and ``TURN_LEG_MAX`` (beyond
``TURN_LEG`` only with ``TURN_ROOM`` of clearance), forward legs run at
``TURN_SPEED_FORWARD`` while the lookahead of ``TURN_LOOKAHEAD`` steps at the lock does not
turn past the way, and a turn starts in the gear whose lock the wheel is nearer (a whole step
of swap saved); :func:`tunnelqp.escape.turn_step` refuses a gear blocked at its lock before the
swap to it.  A lock-to-lock swap takes 1.2 s, its half past centre driving where a drive
is certified (mechanism 37), so fewer and longer legs are the time.

A car that can reverse and starts a turn with its way behind it (its rear within
``BACK_AIM`` of the way) closer than ``BACK_ENTER`` to an obstacle (a slot) *backs out* instead
(:attr:`MultipointTurn.kind` ``BACK_OUT``): the legs aim its rear at the way (the path point
``TURN_NEAR`` along, the point its reversing pursues: legs aimed at the chord and a reversing
aimed at that point undid each other a step each), which needs
:math:`\pi - |e|` of rotation instead of :math:`|e|`, and once the rear faces the way (within
``ALIGNED``; kept up to ``TURN_ENTER``) it reverses along the path
(:func:`tunnelqp.escape.back_step`) until its clearance reaches ``BACK_ROOM``, where the
MPC, or a turn with room for its legs, takes over; the legs re-aim the rear only inside the
slot (clearance below ``BACK_ENTER``): a back-out whose rear loses the way outside it ends.  The
legs of a slot exit keep ``SLOT_KEEP`` from the obstacles instead of ``keep``: in a slot a
few cm wider than the car, (1 - f) rho0 left one step a leg and a steering swap after each
(docs/design/liveness.md, mechanism 36).

Any other turn that starts in a *slot* (walls within ``BACK_ENTER`` on both sides of the way,
at the car and ``SLOT_PROBE`` behind it: a channel, not a doorway's jamb) *drives out*
(``DRIVE_OUT``): the legs face the path point ``TURN_NEAR`` along (the slot's axis; the chord
``TURN_AHEAD`` along cuts across the wall at the slot's mouth), and once it faces it the car
drives forward along the path (:func:`tunnelqp.escape.pursue_step`) instead of handing back
to an MPC whose tunnel, narrower than the turning circle's offset, drove it into the wall at
the lock; it ends as a back-out does.  A car in a slot that got less than ``TURN_STOOD`` over
``TURN_WINDOW`` with an open path (the MPC standing "optimal", or creeping back and forth at
a wall, below every turn threshold) starts the exit too, in the gear that faces the path
point ``TURN_NEAR`` along (reason ``STOOD``).

A car that got less than ``TURN_STOOD`` over ``TURN_WINDOW`` while the MPC's input is its
certificate fallback starts that exit anywhere, slot or not (reason ``UNCERTIFIED``): the
stand-still fallback keeps the state, so the same uncertified solve repeated for good
(docs/design/liveness.md, mechanism 29).  Outside a slot the exit runs only while the MPC keeps
failing and hands back at its first certified input, whatever the clearance.

The controller's realignment (one arc towards the way, chosen alone each step) is half of a
multi-point turn; where the MPC's next steps drive on with the wheel on the same side, each
undoes the other below every heading threshold.  The controller reports each realignment
(:meth:`MultipointTurn.realigned`); ``REALIGN_RUNS`` runs of them within ``TURN_WINDOW``, the
car less than ``TURN_LEG`` on, start a turn towards the path ``TURN_NEAR`` along when it is more
than ``ALIGNED`` off (reason ``CYCLE``, docs/design/liveness.md mechanism 33).

In a world unmoved since the turn's last step (:meth:`MultipointTurn._still`), an ordinary
turn (no slot exit, no goal approach) drives a searched manoeuvre instead of its legs
(:func:`tunnelqp.manoeuvre.plan_manoeuvre`, mechanism 40): one plan to a state on the step's
path facing its way (:func:`tunnelqp.facing.faces_way`, mechanism 46), every input certified
by the legs' own test when planned and again when applied; a failed input or a car off the
plan replans (at most ``TURN_PLANS`` searches a turn), no plan leaves the legs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely

from tunnelqp.escape import (
    LOCK_TOL,
    EscapeKind,
    EscapeReason,
    approach_step,
    capture_step,
    clearance,
    pursue_step,
    tangent_arc_curvature,
    turn_step,
)
from tunnelqp.facing import ALIGNED, TURN_AHEAD, TURN_ENTER
from tunnelqp.manoeuvre import PLAN_BUDGET, ManoeuvrePlan, plan_manoeuvre
from tunnelqp.world import obstacle_polygons

__all__ = [
    "ALIGNED",
    "APPROACH",
    "BACK_AIM",
    "BACK_ENTER",
    "BACK_ROOM",
    "CAPTURE",
    "MISS",
    "REALIGN_RUNS",
    "SHORT_PATH",
    "SLOT_KEEP",
    "SLOT_PROBE",
    "SLOT_WIDTH",
    "TURN_AHEAD",
    "TURN_COOLDOWN",
    "TURN_ENTER",
    "TURN_ENTER_CREEPING",
    "TURN_LEG",
    "TURN_LEG_MAX",
    "TURN_LEG_MIN",
    "TURN_LOOKAHEAD",
    "TURN_MAX_STEPS",
    "TURN_NEAR",
    "TURN_PLANS",
    "TURN_PROGRESS",
    "TURN_ROOM",
    "TURN_SPEED",
    "TURN_SPEED_FORWARD",
    "TURN_STOOD",
    "TURN_WINDOW",
    "MultipointTurn",
    "arc_curvature",
]

TURN_ENTER_CREEPING = 0.3
TURN_PROGRESS = 0.1
TURN_WINDOW = 3.0
TURN_LEG = 0.5
TURN_SPEED = 0.5
TURN_MAX_STEPS = 100
TURN_COOLDOWN = 10
TURN_LEG_MIN = 0.15
#: Where the way runs on beyond a leg (no goal approach, a path of at least ``TURN_LEG_MAX``)
#: a leg is as long as the rotation it has left needs at the lock, R |e| (R the turning
#: radius), between ``TURN_LEG`` and ``TURN_LEG_MAX`` [m], and forward legs run at
#: ``TURN_SPEED_FORWARD`` [m/s] while R |e| covers the lookahead at that speed (the step's
#: speed candidates fall back to half and a quarter of it where the lookahead is not clear).
TURN_LEG_MAX = 1.0
TURN_SPEED_FORWARD = 1.0
#: Steps of :func:`tunnelqp.escape.turn_step`'s lookahead (its default).
TURN_LOOKAHEAD = 3
#: Clearance [m] of the open: a leg runs on beyond ``TURN_LEG`` only this far from every
#: obstacle (one that ran until blocked left the car 3 cm from a wall, in a thin tunnel).
TURN_ROOM = TURN_LEG
#: Fractions of the goal radius: a goal approach's turn steps onto the goal when one straight
#: step ends within ``CAPTURE`` of it, and faces it when its heading line passes within ``MISS``.
CAPTURE = 0.8
MISS = 0.5
#: A car that got less than ``TURN_STOOD`` [m] over ``TURN_WINDOW`` turns towards the path
#: point ``TURN_NEAR`` steps along when that is more than ``TURN_ENTER`` off its heading.
TURN_STOOD = 0.05
TURN_NEAR = 1.0
#: Goal distance [m] within which a goal approach's turn drives the arc through the goal
#: (:func:`tunnelqp.escape.approach_step`) instead of legs.
APPROACH = 1.0
#: A path shorter than this [m] gives no direction to turn to (nor to realign to).
SHORT_PATH = 0.1
#: A turn that starts with the way behind the car (its rear within ``BACK_AIM`` [rad] of it:
#: at least pi - 2 BACK_AIM less rotation than facing it) and less than ``BACK_ENTER`` [m] of
#: clearance (a slot: no room for legs) backs out along the way instead of turning to face
#: it, until the clearance is ``BACK_ROOM`` (the room a leg of ``TURN_LEG`` needs).
BACK_AIM = 2.0 * TURN_ENTER
BACK_ENTER = 0.2
#: Runs of realignment steps within ``TURN_WINDOW`` (each after an MPC step) that start a
#: turn whatever the heading error beyond ``ALIGNED`` (reason ``CYCLE``, mechanism 33).
REALIGN_RUNS = 3
BACK_ROOM = TURN_LEG
#: A car is in a slot when obstacles lie within ``SLOT_WIDTH`` [m] on both sides of its way,
#: at it and ``SLOT_PROBE`` [m] behind it along the way (a channel, not a wall beside it or
#: an open doorway's jamb); there a turn drives out along the way once it faces it
#: (mechanism 24).
SLOT_WIDTH = 2.0 * BACK_ROOM
SLOT_PROBE = 0.3
#: Clearance [m] that the legs of a slot exit (a back-out's or drive-out's turn legs) keep
#: from the obstacles, instead of the turn's ``keep``: a slot a few cm wider than the car
#: leaves room for legs only that close to its walls (mechanism 36).
SLOT_KEEP = 0.01
#: Searches (:func:`tunnelqp.manoeuvre.plan_manoeuvre`) one turn makes at most: the first, and
#: replans after a plan's step failed its certificate or the car left the plan (mechanism 40).
TURN_PLANS = 3


def _in_slot(polys: np.ndarray, pos: np.ndarray, way: np.ndarray) -> bool:
    """Whether ``pos`` lies in a channel along ``way`` (``SLOT_PROBE``): rays of length
    ``SLOT_WIDTH`` square to the way, to either side, meet an obstacle at ``pos`` and at
    ``SLOT_PROBE`` behind it."""
    n = float(np.hypot(way[0], way[1]))
    if n == 0.0 or len(polys) == 0:
        return False
    w = np.asarray(way, dtype=float) / n
    side = SLOT_WIDTH * np.array([-w[1], w[0]])
    starts = [np.asarray(pos, dtype=float), np.asarray(pos, dtype=float) - SLOT_PROBE * w]
    rays = shapely.linestrings([[q, q + sg * side] for q in starts for sg in (1.0, -1.0)])
    return bool(np.all(shapely.intersects(polys[:, None], rays[None, :]).any(axis=0)))


@dataclass
class _Leg:
    """State of one turn: gear +1 forward / -1 reverse, the steering sense of the current leg,
    the distance travelled in it, gear changes in a row that found the leg blocked, steps,
    why the turn started, and the last direction of the way (kept through a step whose path
    shrank to nothing)."""

    gear: int
    reason: EscapeReason = EscapeReason.CREEPING
    way: np.ndarray | None = None
    sense: int = 1
    travelled: float = 0.0
    idle_switches: int = 0
    steps: int = 0
    length: float = TURN_LEG
    proposed_at: float | None = None  # time of the step the last input was proposed for
    weight: float = 1.0  # of the proposed leg step's distance in travelled (step())
    arc: bool = False  # a goal approach follows its arc (tunnelqp.escape.approach_step)
    approach: bool = True  # False once no approach step was found: legs for the rest
    approaching: bool = False  # an approach step was applied (kept beyond APPROACH)
    near: bool = False  # the way is the path TURN_NEAR along (a car that stood, a slot exit)
    # a slot exit: -1 the way lies behind a confined car (aim the rear at it, then back out),
    # +1 ahead of it (face it, then drive out forward); 0 an ordinary turn
    out: int = 0
    driving: bool = False  # (out) the exit's end faces the way: pursuing it (pursue_step)
    # (out) a car that stood on the MPC's certificate fallbacks outside a slot: the exit runs
    # only while the MPC's input fails its certificate, wherever the clearance
    uncertified: bool = False
    plan: ManoeuvrePlan | None = None  # the searched manoeuvre being driven (mechanism 40)
    searches: int = 0  # searches made for this turn (at most TURN_PLANS)


class MultipointTurn:
    """The multi-point turn of one controller (state kept between steps; module docstring)."""

    def __init__(self, plan_budget: float = PLAN_BUDGET) -> None:
        #: Budget-clock seconds of one plan search (``ControllerParams.plan_budget``).
        self.plan_budget = float(plan_budget)
        self.reset()

    def reset(self) -> None:
        """No turn running, no cooldown."""
        self._leg: _Leg | None = None
        self._cooldown = 0
        self._runs: list[float] = []  # start times of the realignment's runs (realigned)
        self._last = -math.inf  # time of the last realignment step
        self._seen: tuple[float, np.ndarray] | None = None  # (t, obstacles) of a turn step

    def realigned(self, t: float, dt: float) -> None:
        """The controller applied a realignment (:func:`tunnelqp.escape.realign_input`) at
        time ``t``: a new run of them unless the step before was one too."""
        if t - self._last > 1.5 * dt:
            self._runs = [s for s in self._runs if t - s <= TURN_WINDOW] + [t]
        self._last = t

    def _still(self, polys: np.ndarray, t: float, dt: float) -> bool:
        """Whether the obstacles are those of the turn's step before this one (at ``t - dt``),
        unmoved (exactly equal geometries, in the same order): a world that stands still."""
        seen = self._seen
        if seen is None or not math.isclose(seen[0] + dt, t) or len(seen[1]) != len(polys):
            return False
        return bool(np.all(shapely.equals_exact(polys, seen[1], 0.0)))

    @property
    def active(self) -> bool:
        """Whether a turn is running."""
        return self._leg is not None

    @property
    def reason(self) -> EscapeReason | None:
        """Why the running turn started (``CREEPING``, ``NO_PROGRESS``, ``CYCLE``, or ``STOOD``
        for a slot exit of a car that stood), None when none runs."""
        return None if self._leg is None else self._leg.reason

    @property
    def kind(self) -> EscapeKind | None:
        """What the running turn is: ``BACK_OUT`` (the way behind a car in a slot: it aims
        its rear at the way and backs out), ``DRIVE_OUT`` (a car in a slot faces the way
        and drives out forward) or ``MULTIPOINT_TURN``; None when none runs."""
        if self._leg is None:
            return None
        if self._leg.out:
            return EscapeKind.BACK_OUT if self._leg.out < 0 else EscapeKind.DRIVE_OUT
        return EscapeKind.MULTIPOINT_TURN

    @property
    def gear(self) -> int | None:
        """Gear of the running leg (+1 forward, -1 reverse), None when no turn runs."""
        return None if self._leg is None else self._leg.gear

    @property
    def travelled(self) -> float | None:
        """Distance [m] the car has moved in the running leg (by the inputs applied, see
        :meth:`applied`), None when no turn runs."""
        return None if self._leg is None else self._leg.travelled

    def applied(self, robot: Any, dt: float, x: np.ndarray, t: float, u: np.ndarray) -> None:
        """Record the input ``u`` the controller applied at state ``x``, time ``t``, after
        :meth:`step` proposed one for that step: the turn's own, or what replaced it (the
        continuous-time guard's stand-still when the proposal's segment meets an obstacle's
        sweep).  The leg counts the distance the car actually moved in the leg's gear (the
        sign of the speed ``u[0]``) and ends, the gear switching, once that reaches the
        leg's length; a stand-still leaves it where it was.  Without a proposal for ``t``
        nothing changes."""
        leg = self._leg
        if leg is None or leg.proposed_at != t:
            return
        leg.proposed_at = None
        if leg.driving:  # backing or driving out is one drive, not a leg of a turn
            return
        moved = float(np.hypot(*(robot.h(robot.f(x, u, dt)) - robot.h(x))))
        if moved > 0.0 and float(u[0]) * leg.gear > 0.0:
            leg.travelled += moved * leg.weight
            leg.idle_switches = 0
        leg.weight = 1.0
        if leg.travelled >= leg.length:
            leg.gear, leg.travelled = -leg.gear, 0.0

    def step(self, robot: Any, dt: float, x: np.ndarray, t: float, obstacles: Any,
             keep: float, path: Any, path_length: float, goal: np.ndarray | None,
             creeping: bool,
             progress: Callable[[float], float | None],
             goal_radius: float = 0.0,
             displacement: Callable[[float], float | None] | None = None,
             back_keep: float | None = None, waypoint: bool = False,
             failed: bool = False, moving: bool = False) -> np.ndarray | None:
        r"""The next certified step of the turn, or None (no turn, or it ended).

        The controller calls it only while the robot has not arrived and resets the turn when
        it arrives (:meth:`tunnelqp.stall.StallMonitor.arrived`, with hysteresis): a turn ends
        at arrival, and none starts again unless the car is displaced beyond the margin.

        Parameters
        ----------
        robot, dt, x, t
            The robot model, sampling time, state and time of this step.
        obstacles
            What the step's world was built from (the sweeps when velocity-aware).
        keep
            The clearance a turn step keeps: each of its positions is at least
            min(keep, current clearance) from the obstacles (a slot exit's legs:
            min(``SLOT_KEEP``, current clearance)).  The controller passes
            :math:`(1 - f)\rho_0` (``p0_fraction`` f), the clearance at which the workspace
            still admits :math:`\rho_0`; the step's rho (a few cm in a narrow slot) kept the
            legs to a few cm each.
        path, path_length
            The step's reference path and its arc length [m].
        goal
            The goal when the path ends at it inside the horizon (goal approach: the way to
            face is the goal itself), else None.
        creeping
            The MPC's step is (nearly) a stand-still.
        progress
            ``progress(seconds)``: how much the way shortened over that window, None while the
            window is not full.  The controller passes the path length's
            (:meth:`tunnelqp.stall.StallMonitor.path_progress`): far from the goal it stays
            near 0, so a car facing away from its way by more than ``TURN_ENTER`` turns even
            at speed, which reaches more goals than the goal distance does
            (docs/design/liveness.md, mechanism 14).
        goal_radius
            The arrival radius [m] (:class:`tunnelqp.stall.StallMonitor`); 0 turns the goal
            approach's rules off.  In a goal approach a running turn steps onto the goal when
            one straight step at most ``TURN_SPEED`` ends within ``CAPTURE`` of it
            (:func:`tunnelqp.escape.capture_step`; faster, the MPC after arrival carried
            the car off again), and it faces the goal only when its
            heading line passes within ``MISS`` of it, :math:`d|\sin e| <` ``MISS`` (at
            :math:`d` = 0.3 m the heading error ``ALIGNED`` alone leaves a 6 cm miss, beyond
            the goal radius, and the MPC's approach beside the goal started the next turn).
        displacement
            ``displacement(seconds)``: how far the car got over that window
            (:meth:`tunnelqp.stall.StallMonitor.displacement`), None to leave the rule off.
            A car that got less than ``TURN_STOOD`` over ``TURN_WINDOW`` while the path
            ``TURN_NEAR`` along leaves at more than ``TURN_ENTER`` from its heading turns
            towards that near way (the chord ``TURN_AHEAD`` along can look aligned when the
            path first bends away: the MPC then crept for good at the tunnel's edge with
            the wheel at the lock, docs/design/liveness.md mechanism 19).  In a slot
            (module docstring) a car that got less than ``TURN_STOOD`` starts a slot exit
            whatever its heading (mechanism 24).
            Nearer the goal than ``TURN_LEG_MIN``, no turn runs while the goal lies within
            ``goal_radius`` of the car's heading line (lateral miss :math:`d\,|\sin e| <`
            ``goal_radius``): a straight creep forward or back (the MPC's arrival) reaches it
            and every leg would drive past it.
        back_keep
            The clearance a back-out's reversing keeps (min(back_keep, current clearance));
            ``keep`` when None.  The controller passes :math:`(1 - f)\rho`, the margin of
            the MPC's own tunnel (:math:`\rho - e_{max}`): the back-out follows the path as
            the MPC would, and ``keep`` (3 cm) stopped it at the mouth of a slot whose path
            runs 3.75 cm from the wall (rho = 0.0375).
        waypoint
            The path ends at a route waypoint (``StarWorld.waypoint``), not at the goal.  A
            path shorter than ``TURN_LEG_MAX`` to a waypoint whose chord (``TURN_AHEAD``
            along) needs more than the car's curvature :math:`\kappa_{max}` starts a turn at
            once (reason ``INSIDE_TURN``), creeping or not: the MPC drove at the lock after a
            point inside the turning circle that slid along the door jamb as the car moved,
            and crept there (docs/design/liveness.md, rooms doorway mechanism).
        failed
            The MPC's input at this step is its certificate fallback (the controller's
            ``not sol.found``).  A car that got less than ``TURN_STOOD`` over ``TURN_WINDOW``
            with an open path and a failed MPC starts a slot exit wherever it stands (reason
            ``UNCERTIFIED``); outside a slot that exit ends at the first step whose MPC input
            is certified (``failed`` False), not at ``BACK_ROOM`` or ``BACK_ENTER``.
        moving
            The obstacles move (the controller is velocity-aware).  The turn's "no progress"
            trigger reads the path length's progress, which among walkers changes with them
            while the car drives; there a car counts as stuck only when it also got less than
            ``TURN_LEG`` over ``TURN_WINDOW`` (``displacement``), else a car at speed started a
            multi-point turn at every swing of the chord (docs/design/liveness.md,
            mechanism 32).
        """
        if self._cooldown > 0:
            self._cooldown -= 1
        if robot.turns_in_place:  # not a car
            self._leg = None
            return None
        theta = robot.heading(x)
        pos = robot.h(x)
        d_goal = float(np.hypot(*(goal - pos))) if goal is not None else math.inf
        short = goal is None and path_length <= SHORT_PATH
        if (theta is None
                or (short and (self._leg is None or self._leg.way is None))):
            self._leg = None
            return None
        if short:
            # the path shrank to nothing for a step (a slot's end, the field's end at the
            # robot): a running turn keeps the way of its last step instead of ending (and
            # restarting a step later in the default gear, with a steering swap)
            ahead = self._leg.way
        else:
            ahead = (np.asarray(goal, dtype=float) - pos if goal is not None else
                     np.asarray(path.poly(min(TURN_AHEAD, path.poly.N)), dtype=float) - pos)
        near_way = False
        moved = None
        near = None
        if goal is None and not short and displacement is not None:
            near = np.asarray(path.poly(min(TURN_NEAR, path.poly.N)), dtype=float) - pos
            if self._leg is not None:
                near_way = self._leg.near  # a running turn keeps the way it started with
            elif self._cooldown == 0 and np.any(near != 0):
                moved = displacement(TURN_WINDOW)
                near_way = moved is not None and moved < TURN_STOOD and abs(math.remainder(
                    math.atan2(near[1], near[0]) - float(theta), 2.0 * math.pi)) > TURN_ENTER
            if near_way and np.any(near != 0):
                ahead = near
        if not np.any(ahead != 0):
            self._leg = None
            return None
        leg_length = min(TURN_LEG, max(TURN_LEG_MIN, 2.0 * d_goal))
        err = math.remainder(math.atan2(ahead[1], ahead[0]) - float(theta), 2.0 * math.pi)
        if d_goal <= TURN_LEG_MIN and d_goal * abs(math.sin(err)) < goal_radius:
            # the goal is on the car's line, nearer than a leg: the MPC creeps to it; a leg
            # started "facing away" 5 cm from it drove it off (liveness.md, mechanism 21)
            self._leg = None
            return None
        polys = clear = None
        if self._leg is None:
            if self._cooldown > 0:
                return None
            gained = progress(TURN_WINDOW)
            stuck = gained is not None and gained < TURN_PROGRESS
            if stuck and moving and displacement is not None:
                # among moving obstacles the path's length changes with them: no progress on
                # it is no stall for a car that drove a leg's length over the window
                got = displacement(TURN_WINDOW)
                stuck = got is None or got < TURN_LEG
            turn = abs(err) > TURN_ENTER_CREEPING and (
                near_way or (abs(err) > TURN_ENTER and (creeping or stuck))
                or (creeping and stuck))
            # a near route waypoint inside the turning circle: no forward arc reaches it, the
            # MPC circled it at the lock (rooms doorway mechanism)
            inside = (not turn and waypoint and goal is None and not short
                      and path_length < TURN_LEG_MAX
                      and arc_curvature(float(theta), ahead) > robot.max_curvature)
            turn = turn or inside
            # the realignment and the MPC undid each other's steps (one reversing, one driving
            # on with the wheel at the same side), the heading below the turn's thresholds:
            # a turn swaps the wheel between the legs (mechanism 33)
            # (towards the path TURN_NEAR along, near the point the realignment aims at: the
            # chord TURN_AHEAD along looked aligned in clutter/613)
            cycle = (not turn and near is not None and np.any(near != 0)
                     and abs(math.remainder(math.atan2(near[1], near[0]) - float(theta),
                                            2.0 * math.pi)) > ALIGNED
                     and sum(t - s <= TURN_WINDOW for s in self._runs) >= REALIGN_RUNS
                     and (displacement(TURN_WINDOW) or 0.0) < TURN_LEG)
            turn = turn or cycle
            if cycle:
                self._runs = []
            # a car that got nowhere over the window with its way open (mechanism 24)
            stood = (not turn and near is not None and np.any(near != 0)
                     and moved is not None and moved < TURN_STOOD)
            if not turn and not stood:
                return None
            can_reverse = float(robot.u_min[0]) < 0.0
            polys = obstacle_polygons(obstacles, t)
            clear = clearance(polys, pos)
            confined = goal is None and clear < BACK_ENTER
            slot = confined and near is not None and _in_slot(polys, pos, near)
            if stood and not slot and not failed:
                return None
            rear = math.remainder(err - math.pi, 2.0 * math.pi)
            if stood:
                # in a slot, standing: drive out along the path in the gear that faces it
                e_near = math.remainder(math.atan2(near[1], near[0]) - float(theta),
                                        2.0 * math.pi)
                out = -1 if can_reverse and math.cos(e_near) < 0.0 else 1
                ahead = near
                err = e_near
                rear = math.remainder(err - math.pi, 2.0 * math.pi)
            elif confined and can_reverse and abs(rear) < BACK_AIM:
                out = -1  # the way behind a car in a slot: aim the rear, back out (22)
            else:
                out = 1 if slot else 0  # a slot: face the way, then drive out (24)
            aim = rear if out < 0 else err
            gear = -1 if can_reverse and math.cos(aim) < 0.0 else 1
            if can_reverse and out == 0 and goal is None and path_length >= TURN_LEG_MAX:
                gear = _first_gear(robot, x, dt, err, gear)  # (mechanism 25)
            self._leg = _Leg(gear=gear,
                             # a slot exit's legs aim at the point its drive pursues (the
                             # path TURN_NEAR along): a back-out whose legs aimed the rear at
                             # the chord undid its reversing, a step each (mechanism 31)
                             near=near_way or stood or cycle or (out != 0 and near is not None),
                             out=out, uncertified=stood and not slot,
                             reason=(EscapeReason.STOOD if slot else EscapeReason.UNCERTIFIED)
                             if stood
                             else EscapeReason.INSIDE_TURN if inside
                             else EscapeReason.CYCLE if cycle
                             else EscapeReason.CREEPING if creeping
                             else EscapeReason.NO_PROGRESS)
            if self._leg.near and near is not None and np.any(near != 0):
                ahead = near
                err = math.remainder(math.atan2(ahead[1], ahead[0]) - float(theta),
                                     2.0 * math.pi)
        leg = self._leg
        leg.way = ahead
        if goal is not None:
            leg.length = leg_length
        leg.steps += 1
        if leg.steps > TURN_MAX_STEPS or (leg.out > 0 and goal is not None) or (
                leg.uncertified and not failed):
            # (an exit of a car that stood on certificate fallbacks hands back at the first
            # certified MPC input)
            self._leg = None  # (a drive-out hands a goal approach to the MPC and the turn)
            return None
        if polys is None:  # (a turn that started at this step has them)
            polys = obstacle_polygons(obstacles, t)
            clear = clearance(polys, pos)
        # the world stood still since the last step (a slot exit's legs end SLOT_KEEP from
        # the walls only then: among moving obstacles held for the car, a leg that ended 1 cm
        # from one boxed the car in)
        unmoved = self._still(polys, t, dt)
        still = bool(leg.out) and not leg.uncertified and unmoved
        self._seen = (t, polys)
        if leg.out:
            if clear >= BACK_ROOM and not leg.uncertified:  # out where a turn has room
                self._leg = None
                return None
            if leg.out < 0:
                err = math.remainder(err - math.pi, 2.0 * math.pi)  # the rear's error
            if leg.driving and abs(err) > TURN_ENTER:
                leg.driving = False  # the way bent away: turn the exit's end onto it again
            elif not leg.driving and abs(err) < ALIGNED:
                leg.driving = True
            if leg.driving:
                # pursue the path TURN_NEAR along: the chord TURN_AHEAD along cut the corner
                # where the way leaves a slot round the end of its wall
                point = pos + ahead if short else np.asarray(
                    path.poly(min(TURN_NEAR, path.poly.N)), dtype=float)
                ub = pursue_step(robot, x, dt, polys, point,
                                 min(keep if back_keep is None else back_keep, clear),
                                 TURN_SPEED, leg.out)
                if ub is not None:
                    leg.proposed_at = t
                    return ub
                leg.driving = False  # blocked: legs straighten the car first
            if clear >= BACK_ENTER and not leg.uncertified:  # out of the slot: legs have room
                self._leg = None
                return None
            if leg.out < 0:
                ahead = -ahead  # the legs aim the rear at the way
        if goal is not None and goal_radius > 0.0:
            uc = capture_step(robot, x, dt, polys, goal, CAPTURE * goal_radius, TURN_SPEED)
            if uc is not None:
                leg.proposed_at = t
                return uc
            if leg.approach and (d_goal <= APPROACH or leg.approaching):
                ua = approach_step(robot, x, dt, polys, goal, min(keep, clear), TURN_SPEED,
                                   leg.arc, TURN_LEG)
                if ua is not None:
                    leg.proposed_at, leg.arc, leg.approaching = t, ua[1], True
                    return ua[0]
                # blocked, or the goal too far to the side: legs for the rest of this turn
                leg.approach = False
        if unmoved and goal is None and not leg.out and not short:
            # a world that stands still: drive a searched, certified manoeuvre to a state on
            # this step's path heading along it instead of legs chosen by the chord of each
            # step, which swings with the car; the plan's own hand-back ends it, not that
            # chord's heading error (mechanism 40)
            up = self._planned(robot, x, dt, polys, path, keep, leg, self.plan_budget)
            if up is not None:
                return up
            if leg.plan is not None and leg.plan.done and leg.plan.on_plan(x):
                self._leg = None  # the plan's hand-back state: the MPC takes over
                return None
        aligned = not leg.out and abs(err) < ALIGNED and (
            goal is None or goal_radius <= 0.0
            or d_goal * abs(math.sin(err)) < MISS * goal_radius)
        if aligned:
            # facing the way: centre the wheel standing (the last leg may have been a reverse
            # one, whose lock turns a forward move away from the way), then hand back
            us = np.asarray(robot.stop_and_turn(x, ahead, dt), dtype=float)
            if abs(float(x[3])) > ALIGNED and np.any(us != 0):
                return us
            self._leg = None
            return None
        # long and fast legs only where the way runs on beyond a leg (not in a goal
        # approach, nor towards a path's end nearer than a leg: a goal just out of the
        # horizon, a waypoint): a leg there would drive past it
        open_way = goal is None and path_length >= TURN_LEG_MAX
        if leg.travelled >= TURN_LEG and clear < TURN_ROOM:
            # a leg runs on beyond TURN_LEG only in the open: one that ran until blocked
            # left the car 3 cm from a wall, where the MPC's tunnel is thin and it creeps
            leg.gear, leg.travelled = -leg.gear, 0.0
        while leg.idle_switches < 2:
            if leg.travelled == 0.0:  # a new leg: turn the way the path is now
                leg.sense = 1 if err >= 0.0 else -1
                if open_way:
                    leg.length = _leg_length(robot, err)
            # fast only while its lookahead at the lock (TURN_LOOKAHEAD steps) does not turn
            # past the way: else the candidates leave the lock, and each next step stood to
            # steer back to it
            fast = open_way and leg.gear > 0 and abs(err) / robot.max_curvature \
                >= TURN_LOOKAHEAD * dt * TURN_SPEED_FORWARD
            speed = TURN_SPEED_FORWARD if fast else TURN_SPEED
            # a slot exit's legs may end SLOT_KEEP from the walls: keeping (1 - f) rho0 (3 cm)
            # in a slot 12 cm wider than the car left one step of 5 cm a leg and a 1.2 s
            # steering swap after each (liveness.md, mechanism 36)
            swap = clear >= TURN_ROOM and unmoved
            u = turn_step(robot, x, dt, polys, ahead, leg.gear,
                          min(SLOT_KEEP if still else keep, clear),
                          speed, TURN_LOOKAHEAD, sense=leg.sense,
                          # the swap's half past centre drives only in the open (short of
                          # the lock a drive turns less per metre, and in clutter the room,
                          # not the time, limits a leg) of a world that stands still (among
                          # walkers the swap's standing let them pass: mechanism 37)
                          drive_swap=swap)
            if u is not None:
                # the leg's distance counts when the input is applied (applied()); a drive
                # of the swap (the wheel short of the lock) counts the part of it that turns
                # as the lock would, tan|delta| / tan(delta_max): a leg of R|e| still turns
                # |e| (counted whole, the leg ended short and took another swap)
                lock = float(robot.max_steering)
                leg.weight = 1.0 if not swap or abs(lock - abs(float(x[3]))) <= LOCK_TOL else min(
                    1.0, math.tan(abs(float(x[3]))) / math.tan(lock))
                leg.proposed_at = t
                return u
            leg.gear, leg.travelled = -leg.gear, 0.0
            leg.idle_switches += 1
        self._leg, self._cooldown = None, TURN_COOLDOWN
        return None

    @staticmethod
    def _planned(robot: Any, x: np.ndarray, dt: float, polys: np.ndarray, path: Any,
                 keep: float, leg: _Leg, budget: float) -> np.ndarray | None:
        """The next input of the turn's searched manoeuvre (:mod:`tunnelqp.manoeuvre`),
        certified again here against this step's obstacles (min(``keep``, clearance), the
        legs' own bound); a new search when none runs or the running one's input failed or
        the car is off it (at most ``TURN_PLANS`` a turn); None for none (legs then)."""
        plan = leg.plan
        if plan is not None:
            if plan.done:
                return None
            u = plan.next_input(robot, x, dt, polys, keep)
            if u is not None:
                return u
            leg.plan = None
        samples = getattr(path, "samples", None)  # (a bare polynomial has no polyline)
        if leg.searches >= TURN_PLANS or float(robot.u_min[0]) >= 0.0 or samples is None:
            return None
        leg.searches += 1
        plan = plan_manoeuvre(robot, x, dt, polys, np.asarray(samples, dtype=float), keep,
                              keep, TURN_SPEED, ALIGNED, budget=budget)
        if plan is None or plan.done:
            return None
        leg.plan = plan
        return plan.next_input(robot, x, dt, polys, keep)


def arc_curvature(theta: float, way: np.ndarray) -> float:
    r"""Curvature [1/m] of the arc tangent to the heading ``theta`` [rad] through the point
    ``way`` (relative to the car): :math:`2|b|/(a^2 + b^2)` with :math:`(a, b)` the point in
    the car's frame (as :func:`tunnelqp.escape.pursue_step`'s arc).  Above the car's
    :math:`\kappa_{max}` the point lies inside one of its turning circles, where no arc of
    one gear reaches it; inf for the car's own position."""
    c, s = math.cos(theta), math.sin(theta)
    a = c * float(way[0]) + s * float(way[1])
    b = c * float(way[1]) - s * float(way[0])
    return abs(tangent_arc_curvature(a, b))


def _leg_length(robot: Any, err: float) -> float:
    r"""Length [m] of a new leg away from a goal approach with the heading error ``err``
    [rad] left: :math:`R|e|` at the lock (:math:`R = 1/\kappa_{max} = L/\tan\delta_{max}`,
    :attr:`~tunnelqp.robots.Robot.max_curvature`), the leg that
    faces the way where the room allows it, between ``TURN_LEG`` and ``TURN_LEG_MAX``."""
    return min(TURN_LEG_MAX, max(TURN_LEG, abs(err) / robot.max_curvature))


def _first_gear(robot: Any, x: np.ndarray, dt: float, err: float, gear: int) -> int:
    r"""The first gear of a turn: the one whose lock :math:`g\sigma\delta_{max}`
    (:math:`\sigma` the sense of ``err``) the wheel reaches in fewer standing steps, when it
    saves at least one (``gear``, the way's gear, otherwise): both gears turn the heading the
    same way, and a wheel the MPC left near one lock took a whole swap to the other."""
    lock, delta = float(robot.max_steering), float(x[3])
    sigma = 1.0 if err >= 0.0 else -1.0
    rate = dt * max(-float(robot.u_min[1]), float(robot.u_max[1]))

    def swap(g: int) -> float:
        return max(0.0, abs(g * sigma * lock - delta) - LOCK_TOL)

    return -gear if swap(-gear) + rate <= swap(gear) else gear

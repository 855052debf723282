"""The values one controller step returns: :class:`StepInfo` and its statuses.

:class:`StepInfo` is what :meth:`tunnelqp.TunnelController.step` returns beside the input: a
frozen record of the clearance, the references, the star world, the reference path, the MPC
solution and the structured status of every stage (:class:`StageStatus`), with the step's
:class:`StepStatus` and the :class:`GoalStatus`.  The baselines (:mod:`tunnelqp.baselines`)
report in the same values, so one module owns their layout.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tunnelqp.stall import StallCause

__all__ = ["DEGRADED_STATUSES", "GoalStatus", "StageStatus", "StepInfo", "StepStatus"]


class GoalStatus(enum.StrEnum):
    """Where the goal lies relative to the obstacles of a step."""

    FREE = "free"
    #: closer than the clearance rho to an obstacle: r_g is the nearest point rho away
    NEAR_OBSTACLE = "near_obstacle"
    #: inside an obstacle (dilated by the robot radius): unreachable
    INSIDE_OBSTACLE = "inside_obstacle"


class StepStatus(enum.StrEnum):
    """Whether the applied input is the MPC's (``"ok"``; or a hold at the goal) or a substitute."""

    OK = "ok"
    FALLBACK = "fallback"


#: Stage statuses that are degradations (the input may still be the MPC's): a fallback star
#: world, a truncated or shortened path, an MPC fallback, a stage error, a robot in collision.
DEGRADED_STATUSES = frozenset({"fallback", "truncated", "shortened", "error",
                               "robot_in_collision"})


@dataclass(frozen=True)
class StageStatus:
    """Structured status of one stage of a step.

    Attributes
    ----------
    status : str
        The stage result's status (``StarWorld.status``, ``ReferencePath.status``,
        ``MPCSolution.status``; the str enums of those results) or ``"error"`` (the stage
        raised), ``"robot_in_collision"``, ``"fallback"``.
    reason : str
        Why (a fallback reason, an exception's type and message), empty when none.
    note : str
        A remark that is not a degradation (``"buffered"``: the previous path was reused).
    """

    status: str
    reason: str = ""
    note: str = ""

    @property
    def degraded(self) -> bool:
        """True when this stage degraded (see :data:`DEGRADED_STATUSES`)."""
        return str(self.status) in DEGRADED_STATUSES

    def __str__(self) -> str:
        text = str(self.status) + (f" ({self.note})" if self.note else "")
        return f"{text}: {self.reason}" if self.reason else text


@dataclass(frozen=True, eq=False)
class StepInfo:
    r"""Everything one controller step computed.

    Attributes
    ----------
    t : float
        Time of the step.
    u : ndarray
        Applied input.
    rho : float
        Clearance used.
    r0, rg : ndarray, shape (2,)
        Initial and goal reference positions.
    world : StarWorld
    path : ReferencePath
    mpc : MPCSolution
    status : StepStatus
        ``"ok"`` or ``"fallback"``: whether the *applied input* is the MPC's or a certified
        safe substitute (stand still / turn in place).  Degradations of a stage that still
        give a usable input (a fallback star world, a truncated path) leave it ``"ok"`` and
        show in ``stages``.
    statuses : dict of str to str
        Stage statuses as text (``workspace``, ``path``, ``mpc``): ``str`` of ``stages``.
    timings : dict of str to float
        Wall time in seconds per stage (``workspace``, ``path``, ``mpc``, ``total``).
    e_max : float
        Tunnel radius given to the MPC, :math:`\min(\rho-\epsilon, f\rho)` (NaN when the MPC
        did not run).
    stages : dict of str to StageStatus
        The structured stage statuses (status, reason, note; ``degraded``); an ``"escape"``
        entry (an :class:`~tunnelqp.escape.EscapeKind` and :class:`~tunnelqp.escape.EscapeReason`)
        when the controller replaced the MPC's input (an escape, turn, arrival or hold), a
        ``"sweep"`` entry when velocity-aware clearance had to fall back to the poses at t.
    goal_status : GoalStatus
        Whether the goal is free, within the clearance of an obstacle (the reference
        :math:`r^g` is the nearest point kept :math:`\rho` away) or inside an obstacle
        (unreachable).
    over_budget : tuple of str
        The stages whose wall time exceeded their budget at this step.
    stalled : bool
        True when the robot has stood (moved less than 0.1 m) for the last 5 s, away from the
        goal, while the reference path showed an open way (:mod:`tunnelqp.stall`); waiting
        for an obstacle in the way is not a stall.
    stall : StallCause or None
        Why it is stalled (None when it is not).
    velocities : VelocityEstimate or None
        Estimated obstacle velocities (:mod:`tunnelqp.velocity`) when velocity-aware
        (``v_obs_max`` set), else None.
    """

    t: float
    u: np.ndarray
    rho: float
    r0: np.ndarray
    rg: np.ndarray
    world: Any
    path: Any
    mpc: Any
    status: str
    statuses: dict[str, str] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    e_max: float = float("nan")
    stages: dict[str, StageStatus] = field(default_factory=dict)
    goal_status: GoalStatus = GoalStatus.FREE
    over_budget: tuple[str, ...] = ()
    stalled: bool = False
    stall: StallCause | None = None
    velocities: Any = None

    def __post_init__(self) -> None:
        u = np.array(self.u, dtype=float)  # the info keeps what was applied
        u.setflags(write=False)
        object.__setattr__(self, "u", u)

    @property
    def fallback(self) -> bool:
        return self.status != "ok"

    def __repr__(self) -> str:
        ms = {k: round(1e3 * v, 3) for k, v in self.timings.items()}
        extra = "" if self.goal_status is GoalStatus.FREE else f", goal={self.goal_status.value}"
        if self.over_budget:
            extra += f", over_budget={self.over_budget}"
        return (f"StepInfo(t={self.t:g}, status={str(self.status)!r}, rho={self.rho:.4g}, "
                f"e_max={self.e_max:.4g}, u={np.round(self.u, 4).tolist()}, "
                f"statuses={self.statuses}, timings_ms={ms}{extra})")

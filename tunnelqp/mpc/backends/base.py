"""The one interface of the QP backends: ``setup(structure)``, ``solve(qp, time_left)``.

A backend owns whatever it keeps across steps (a persistent solver workspace, warm starts)
and reports each solve as a :class:`QPSolution` value.  :func:`tunnelqp.mpc.backends.
make_backend` picks one from the ``solver`` / ``tunnel`` parameters of
:class:`~tunnelqp.mpc.TunnelMPC`.
"""

from __future__ import annotations

import enum
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from tunnelqp.mpc.qp import QP, QPStructure

__all__ = ["Backend", "QPSolution", "QPStatus"]


class QPStatus(enum.StrEnum):
    """Outcome of one QP solve."""

    #: Solved to the backend's tolerances.
    OPTIMAL = "optimal"
    #: Solved to reduced accuracy (OSQP / Clarabel "inaccurate"); the solution is still used.
    INACCURATE = "inaccurate"
    #: Infeasible, unbounded, non-convex or another failure: no usable solution.
    FAILED = "solver_failed"
    #: The backend's time limit (the remaining MPC budget) ran out.
    BUDGET = "budget"


class QPSolution(NamedTuple):
    """Result of one QP solve (an immutable named tuple: cheap to make once per iteration).

    Attributes
    ----------
    w : ndarray, shape (nw,) or None
        The solution (None unless ``status`` is OPTIMAL or INACCURATE).
    status : QPStatus
    reason : str
        What the backend said (its own status name), empty when solved.
    """

    w: np.ndarray | None
    status: QPStatus
    reason: str = ""

    @property
    def found(self) -> bool:
        """True when ``w`` is a usable solution."""
        return self.status in (QPStatus.OPTIMAL, QPStatus.INACCURATE)

    @classmethod
    def failed(cls, reason: str, status: QPStatus = QPStatus.FAILED) -> QPSolution:
        return cls(w=None, status=status, reason=reason)


@runtime_checkable
class Backend(Protocol):
    """A QP solver behind :class:`~tunnelqp.mpc.TunnelMPC`."""

    #: Name shown in diagnostics (``"daqp"``, ``"osqp"``, ``"clarabel-socp"``, ...).
    name: str

    def setup(self, structure: QPStructure) -> None:
        """Prepare for QPs of this (fixed) structure; called once before the first solve."""

    def solve(self, qp: QP, time_left: float) -> QPSolution:
        """Solve ``qp`` within ``time_left`` seconds (a limit where the backend supports one)."""

    def reset(self) -> None:
        """Forget warm starts and persistent workspaces (a rerun then repeats exactly)."""

    @property
    def persistent(self) -> bool:
        """True when a persistent workspace currently exists (it is updated in place)."""

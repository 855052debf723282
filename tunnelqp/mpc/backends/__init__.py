"""QP backends of the tunnel MPC, one module each behind one interface (:class:`Backend`).

============  ====================================================================
``daqp``      persistent dual active-set workspace (default; exact, fastest)
``osqp``      persistent OSQP workspace (ADMM) on a fixed sparsity pattern
``socp``      the exact cone tunnel, persistent Clarabel (``tunnel="socp"``)
other names   any qpsolvers backend (``"clarabel"``, ``"qpsolvers:osqp"``, ...)
callable      ``solver(P, q, A, l, u) -> w | None`` on dense copies
============  ====================================================================
"""

from __future__ import annotations

from typing import Any

from tunnelqp.errors import InvalidParameterError
from tunnelqp.mpc.backends.base import Backend, QPSolution, QPStatus
from tunnelqp.mpc.backends.clarabel import ClarabelSocpBackend
from tunnelqp.mpc.backends.daqp import DAQP_DEFAULTS, DaqpBackend
from tunnelqp.mpc.backends.generic import CallableBackend, QPCallable, QpsolversBackend
from tunnelqp.mpc.backends.osqp import OSQP_DEFAULTS, OsqpBackend

__all__ = ["DAQP_DEFAULTS", "OSQP_DEFAULTS", "Backend", "CallableBackend", "ClarabelSocpBackend",
           "DaqpBackend", "OsqpBackend", "QPCallable", "QPSolution", "QPStatus",
           "QpsolversBackend", "make_backend"]


def make_backend(solver: str | QPCallable, tunnel: str, *, budget: float,
                 osqp_settings: dict[str, Any] | None = None,
                 daqp_settings: dict[str, Any] | None = None) -> Backend:
    """The backend for the ``solver`` / ``tunnel`` parameters of :class:`~tunnelqp.mpc.TunnelMPC`.

    ``tunnel="socp"`` always uses Clarabel's native conic API (the only backend of the cone).
    """
    _check_available(solver)
    if tunnel == "socp":
        return ClarabelSocpBackend()
    if callable(solver):
        return CallableBackend(solver)
    if solver == "daqp":
        return DaqpBackend(daqp_settings)
    if solver == "osqp":
        return OsqpBackend(osqp_settings, time_limit=budget)
    return QpsolversBackend(solver)


def _check_available(solver: str | QPCallable) -> None:
    """InvalidParameterError when the named solver is not installed."""
    if callable(solver):
        return

    def bad(why: str) -> InvalidParameterError:
        return InvalidParameterError(f"TunnelMPC parameter solver={solver!r}: {why}")

    if solver == "daqp":
        try:
            import daqp  # noqa: F401
        except ImportError:
            raise bad("the 'daqp' package is not installed (pip install daqp), or choose "
                      "solver='osqp'") from None
    elif solver != "osqp":
        import qpsolvers

        if solver.removeprefix("qpsolvers:") not in qpsolvers.available_solvers:
            raise bad("not an installed qpsolvers backend "
                      f"(available: {', '.join(qpsolvers.available_solvers)})")

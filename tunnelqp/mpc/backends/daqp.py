"""DAQP, the default backend: a dual active-set solver kept across steps.

The condensed QP is small and dense (``N (nu + 1)`` variables), and DAQP solves it exactly in
about ten active-set iterations; its ``daqp.Model`` is set up once and then updated in place
(``update(H=, f=, A=, bupper=, blower=)``), so the previous active set warm-starts the next
step.  An iteration limit or cycling gets a second chance with Clarabel (interior point).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tunnelqp.mpc.backends.base import QPSolution, QPStatus
from tunnelqp.mpc.backends.generic import QpsolversBackend
from tunnelqp.mpc.qp import QP, QPStructure

__all__ = ["DAQP_DEFAULTS", "DaqpBackend"]

#: Settings of the persistent workspace (iteration cap; the default tolerances are tight).
DAQP_DEFAULTS: dict[str, Any] = {"iter_limit": 1000}
#: DAQP's infinity: bounds beyond it are ignored.
DAQP_INF = 1e30
#: Exit flags without a second chance (infeasible, unbounded, non-convex).
_HOPELESS = (-1, -3, -5)


class DaqpBackend:
    """Persistent ``daqp.Model`` (set up at the first solve, updated in place after)."""

    name = "daqp"

    def __init__(self, settings: dict[str, Any] | None = None) -> None:
        self.settings = {**DAQP_DEFAULTS, **(settings or {})}
        self._model: Any = None
        self._second = QpsolversBackend("clarabel")

    def setup(self, structure: QPStructure) -> None:
        self._bu = np.zeros(structure.m)
        self._bl = np.zeros(structure.m)
        self._second.setup(structure)

    def reset(self) -> None:
        self._model = None  # a fresh workspace: cold active set

    @property
    def persistent(self) -> bool:
        return self._model is not None

    def solve(self, qp: QP, time_left: float) -> QPSolution:
        nw = qp.structure.nw
        np.clip(qp.u, -DAQP_INF, DAQP_INF, out=self._bu)
        np.clip(qp.l, -DAQP_INF, DAQP_INF, out=self._bl)
        model = self._model
        if model is None:
            import daqp

            model = daqp.Model()
            model.setup(qp.P, qp.q, qp.A[nw:], self._bu, self._bl,
                        np.zeros(qp.structure.m, dtype=np.int32))
            model.settings = dict(self.settings)
            self._model = model
        else:
            model.update(H=qp.P, f=qp.q, A=qp.A[nw:], bupper=self._bu, blower=self._bl)
        x, _fval, flag, _info = model.solve()
        if flag == 1:
            x = np.array(x, dtype=float)
            if np.all(np.isfinite(x)):
                return QPSolution(x, QPStatus.OPTIMAL)
        if flag in _HOPELESS:
            return QPSolution.failed(f"daqp exit flag {flag}")
        # iteration limit, cycling, ...: second chance with interior-point Clarabel
        return self._second.solve(qp, time_left)

"""TunnelController: workspace modification -> reference path -> tunnel MPC, per step.

(Contract part: ``ControllerParams`` and ``StepInfo``; the controller itself follows.)
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tunnelqp.errors import InvalidParameterError

__all__ = ["ControllerParams", "StepInfo"]


@dataclass(frozen=True)
class ControllerParams:
    """All tuning parameters of the controller; defaults are the paper's Table I.

    Attributes
    ----------
    rho0, gamma : float
        Base clearance and its reduction factor (Algorithm 1).
    rho_min : float or None
        Smallest clearance tried; None means ``rho0 / 64``.
    epsilon : float
        Kernel triangle size for the star hulls.
    make_convex : bool
        Replace star obstacles by their convex hull when allowed.
    N : int
        MPC horizon and path horizon (in steps).
    dt : float
        Sampling time [s].
    cs, ce : float
        Weights of path progress and terminal tracking error.
    R : tuple of float
        Diagonal of the input-rate weight (one entry per robot input).
    degree : int
        Degree of the path polynomial.
    crep, reactivity : float
        Guiding-field repulsion and reactivity.
    tunnel : str
        ``"polygon"`` (QP) or ``"socp"`` (exact cone, Clarabel).
    facets : int
        Facets of the inscribed polygon of the tunnel ball.
    solver : str
        qpsolvers backend name (``"osqp"`` default).
    max_iterations : int
        Real-time iterations per step (1 = pure RTI).
    workspace_budget, path_budget, mpc_budget : float
        Per-stage time budgets [s]; their sum must stay below ``dt``.
    """

    rho0: float = 0.3
    gamma: float = 0.5
    rho_min: float | None = None
    epsilon: float = 0.3
    make_convex: bool = True
    N: int = 5
    dt: float = 0.2
    cs: float = 500.0
    ce: float = 100.0
    R: tuple[float, ...] = (250.0, 2.5)
    degree: int = 10
    crep: float = 1.0
    reactivity: float = 1.0
    tunnel: str = "polygon"
    facets: int = 16
    solver: str = "osqp"
    max_iterations: int = 1
    workspace_budget: float = 0.02
    path_budget: float = 0.005
    mpc_budget: float = 0.02

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))

    def replace(self, **changes: Any) -> ControllerParams:
        """A copy with some parameters changed (validated)."""
        unknown = set(changes) - set(self.field_names())
        if unknown:
            raise InvalidParameterError(
                f"unknown controller parameter(s) {sorted(unknown)}; "
                f"known: {', '.join(self.field_names())}"
            )
        return dataclasses.replace(self, **changes)

    def __post_init__(self) -> None:
        def bad(name: str, why: str) -> InvalidParameterError:
            value = getattr(self, name)
            return InvalidParameterError(f"controller parameter {name}={value!r}: {why}")

        for name in ("rho0", "epsilon", "dt", "cs", "workspace_budget", "path_budget",
                     "mpc_budget"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not np.isfinite(v) or v <= 0:
                raise bad(name, "must be a finite number > 0")
        for name in ("ce", "crep", "reactivity"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not np.isfinite(v) or v < 0:
                raise bad(name, "must be a finite number >= 0")
        if not 0 < self.gamma < 1:
            raise bad("gamma", "must lie in (0, 1)")
        if self.rho_min is not None and not 0 < self.rho_min <= self.rho0:
            raise bad("rho_min", "must lie in (0, rho0]")
        for name in ("N", "degree", "facets", "max_iterations"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise bad(name, "must be an integer >= 1")
        if self.facets < 3:
            raise bad("facets", "must be >= 3")
        if self.tunnel not in ("polygon", "socp"):
            raise bad("tunnel", "must be 'polygon' or 'socp'")
        R = tuple(self.R) if np.ndim(self.R) else (self.R,)
        if any((not np.isfinite(r)) or r < 0 for r in R):
            raise bad("R", "entries must be finite and >= 0")
        object.__setattr__(self, "R", tuple(float(r) for r in R))


@dataclass(frozen=True, eq=False)
class StepInfo:
    """Everything one controller step computed.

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
    status : str
        ``"ok"`` or ``"fallback"`` (a certified safe input was applied instead of the MPC's).
    statuses : dict of str to str
        Stage statuses (``workspace``, ``path``, ``mpc``).
    timings : dict of str to float
        Wall time in seconds per stage (``workspace``, ``path``, ``mpc``, ``total``).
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

    @property
    def fallback(self) -> bool:
        return self.status != "ok"

"""Controller parameters: one frozen dataclass with the paper's Table I defaults.

Kept apart from :mod:`tunnelqp.controller` so that reading a scenario file (which validates its
``controller:`` block against these fields) does not import the numba kernels and solvers.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from tunnelqp.errors import InvalidParameterError

__all__ = ["ControllerParams"]


@dataclass(frozen=True)
class ControllerParams:
    r"""All tuning parameters of the controller; defaults are the paper's Table I.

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
    p0_fraction : float
        :math:`f \in (0, 1]`: the initial reference set is :math:`B(p, f\rho)\cap\mathcal
        F^\rho` and the MPC's tunnel radius is :math:`\min(\rho - \varepsilon, f\rho)`
        (design change, see :class:`tunnelqp.controller.TunnelController`).
    N : int
        MPC horizon and path horizon (in steps).
    dt : float
        Sampling time [s].
    cs, ce : float
        Weights of path progress and terminal tracking error.
    cs_stage : float
        Progress weight of the intermediate stages, :math:`-\tfrac{c_{s,stage}}{N}\sum_i s_i`
        (liveness: postponing motion is never free; 0 is the paper's cost); see
        :class:`tunnelqp.mpc.TunnelMPC`.
    escape : bool
        Replace a stand-still by a certified move to more clearance (the robot closer than
        rho to an obstacle) or a certified turn towards the path (a robot with a heading that
        the MPC keeps standing), see :mod:`tunnelqp.escape`; False: the paper's stand-still.
    arrival_weight : float
        Error weight of the stages 1..N-1 when the reference path ends at the goal within
        the horizon (arrival: stop at the goal instead of passing it and returning; 0 is the
        paper's cost).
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
        QP backend: ``"daqp"`` (default, persistent dual active-set), ``"osqp"`` (persistent
        workspace) or any other qpsolvers backend name.
    max_iterations : int
        Real-time iterations per step (1 = pure RTI).
    cold_iterations : int
        SQP iterations allowed at a step without a previous MPC solution (first step, after a
        fallback); see :class:`tunnelqp.mpc.TunnelMPC`.
    workspace_budget, path_budget, mpc_budget : float
        Per-stage time budgets [s]; their sum must stay below ``dt``.
    """

    rho0: float = 0.3
    gamma: float = 0.5
    rho_min: float | None = None
    epsilon: float = 0.3
    make_convex: bool = True
    p0_fraction: float = 0.9
    N: int = 5
    dt: float = 0.2
    cs: float = 500.0
    ce: float = 100.0
    R: tuple[float, ...] = (250.0, 2.5)
    cs_stage: float = 1500.0
    arrival_weight: float = 1000.0
    escape: bool = True
    degree: int = 10
    crep: float = 1.0
    reactivity: float = 1.0
    tunnel: str = "polygon"
    facets: int = 16
    solver: str = "daqp"
    max_iterations: int = 1
    cold_iterations: int = 10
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

        def real(name: str, value: Any = None) -> float:
            v = getattr(self, name) if value is None else value
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise bad(name, "must be a number")
            if not np.isfinite(v):
                raise bad(name, "must be finite")
            return float(v)

        positive = ("rho0", "gamma", "epsilon", "dt", "cs", "workspace_budget", "path_budget",
                    "mpc_budget")
        for name in positive:
            v = real(name)
            if v <= 0:
                raise bad(name, "must be > 0")
            object.__setattr__(self, name, v)
        for name in ("ce", "crep", "reactivity", "cs_stage", "arrival_weight"):
            v = real(name)
            if v < 0:
                raise bad(name, "must be >= 0")
            object.__setattr__(self, name, v)
        v = real("p0_fraction")
        if not 0 < v <= 1:
            raise bad("p0_fraction", "must lie in (0, 1]")
        object.__setattr__(self, "p0_fraction", v)
        if not self.gamma < 1:
            raise bad("gamma", "must lie in (0, 1)")
        if self.rho_min is not None:
            rho_min = real("rho_min")
            if not 0 < rho_min <= self.rho0:
                raise bad("rho_min", "must lie in (0, rho0]")
            object.__setattr__(self, "rho_min", rho_min)
        for name in ("N", "degree", "facets", "max_iterations", "cold_iterations"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise bad(name, "must be an integer >= 1")
            object.__setattr__(self, name, int(v))
        if self.facets < 3:
            raise bad("facets", "must be >= 3")
        for name in ("make_convex", "escape"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise bad(name, "must be true or false")
        if self.tunnel not in ("polygon", "socp"):
            raise bad("tunnel", "must be 'polygon' or 'socp'")
        if not isinstance(self.solver, str) and not callable(self.solver):
            raise bad("solver", "must be a backend name")
        total = self.workspace_budget + self.path_budget + self.mpc_budget
        if total >= self.dt:
            raise bad(
                "mpc_budget",
                f"stage budgets add up to {total:.4g} s, which is not below dt={self.dt} s",
            )
        R = tuple(self.R) if isinstance(self.R, (list, tuple, np.ndarray)) else (self.R,)
        R = tuple(real("R", r) for r in R)
        if not R or any(r < 0 for r in R):
            raise bad("R", "entries must be >= 0 (one per robot input)")
        object.__setattr__(self, "R", R)

"""Controller parameters: one frozen dataclass, one declarative spec per parameter.

:data:`SPECS` is the single owner of every parameter's rule (type, range) and of the stage
keyword it feeds; :class:`ControllerParams` validates against it, so a scenario's
``controller:`` block, ``--set`` overrides (both go through :class:`ControllerParams`) and
:class:`tunnelqp.mpc.TunnelMPC` (via :func:`check_parameter`) apply the same rules.  Adding a
parameter = one field here + one :class:`Spec` naming its stage and keyword; the controller
passes ``ControllerParams.stage_kwargs(stage)`` to the stage.

Kept apart from :mod:`tunnelqp.controller` so that reading a scenario file (which validates its
``controller:`` block against these fields) does not import the numba kernels and solvers.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from tunnelqp.clock import CLOCKS
from tunnelqp.errors import InvalidParameterError, InvalidScenarioError
from tunnelqp.manoeuvre import PLAN_BUDGET
from tunnelqp.world.approach import APPROACH_REACH
from tunnelqp.world.detour import DETOUR_RATIO
from tunnelqp.world.workspace import P0_FRACTION, SLIVER_FRACTION
from tunnelqp.yamlio import load_yaml

__all__ = ["SPECS", "ControllerParams", "Spec", "check_parameter", "parse_overrides",
           "solver_unavailable"]


@dataclass(frozen=True)
class Spec:
    """The rule of one parameter.

    Attributes
    ----------
    kind : str
        ``"real"``, ``"int"``, ``"flag"``, ``"choice"``, ``"weights"`` (tuple of reals >= 0),
        ``"solver"`` (a backend name or a callable), ``"settings"`` (a mapping or None).
    low, high : float or None
        Range of ``"real"`` / ``"int"`` values; ``low_open`` / ``high_open``: strict bounds.
    choices : tuple of str
        Allowed values of a ``"choice"``.
    optional : bool
        None is allowed (meaning a documented default).
    infinite : bool
        ``inf`` is allowed for a ``"real"`` (meaning "no bound").
    stages : tuple of (str, str)
        ``(stage, keyword)`` pairs the value is passed to (``"mpc"``: :class:`TunnelMPC`,
        ``"path"``: :func:`~tunnelqp.path.reference_path`, ``"workspace"``:
        :func:`~tunnelqp.workspace.modify_workspace`, ``"controller"``: used by the controller
        itself).
    """

    kind: str
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] = ()
    optional: bool = False
    stages: tuple[tuple[str, str], ...] = ()
    infinite: bool = False

    def rule(self) -> str:
        """The rule in words (used in error messages)."""
        if self.kind in ("real", "int"):
            what = "a number" if self.kind == "real" else "an integer"
            parts = []
            if self.low is not None:
                parts.append(f"{'>' if self.low_open else '>='} {self.low:g}")
            if self.high is not None:
                parts.append(f"{'<' if self.high_open else '<='} {self.high:g}")
            return f"must be {what}" + (" " + " and ".join(parts) if parts else "")
        if self.kind == "choice":
            return "must be " + " or ".join(repr(c) for c in self.choices)
        return {"flag": "must be true or false",
                "weights": "entries must be finite numbers >= 0 (one per robot input)",
                "solver": "must be a backend name or a callable",
                "settings": "must be a mapping of solver settings"}[self.kind]

    def check(self, name: str, value: Any, owner: str = "controller parameter") -> Any:
        """``value`` normalised (float, int, tuple, dict), or :class:`InvalidParameterError`."""

        def bad(why: str | None = None) -> InvalidParameterError:
            return InvalidParameterError(f"{owner} {name}={value!r}: {why or self.rule()}")

        if value is None and self.optional:
            return None
        if self.kind in ("real", "int"):
            if isinstance(value, bool) or not isinstance(
                    value, (int, float, np.integer, np.floating)):
                raise bad()
            if self.kind == "int":
                if not isinstance(value, (int, np.integer)):
                    raise bad()
                v: Any = int(value)
            else:
                v = float(value)
                if not math.isfinite(v) and not (self.infinite and v == math.inf):
                    raise bad("must be finite")
            if self.low is not None and (v <= self.low if self.low_open else v < self.low):
                raise bad()
            if self.high is not None and (v >= self.high if self.high_open else v > self.high):
                raise bad()
            return v
        if self.kind == "flag":
            if not isinstance(value, (bool, np.bool_)):
                raise bad()
            return bool(value)
        if self.kind == "choice":
            if value not in self.choices:
                raise bad()
            return value
        if self.kind == "weights":
            vals = tuple(value) if isinstance(value, (list, tuple, np.ndarray)) else (value,)
            out = []
            for r in vals:
                if isinstance(r, bool) or not isinstance(
                        r, (int, float, np.integer, np.floating)) or not math.isfinite(r):
                    raise bad("must be finite numbers")
                out.append(float(r))
            if not out or any(r < 0 for r in out):
                raise bad()
            return tuple(out)
        if self.kind == "solver":
            if callable(value):
                return value
            if not isinstance(value, str):
                raise bad()
            why = solver_unavailable(value)
            if why:
                raise bad(why)
            return value
        if self.kind == "settings":
            if not isinstance(value, Mapping) or not all(isinstance(k, str) for k in value):
                raise bad()
            return dict(value)
        raise AssertionError(self.kind)  # pragma: no cover


def solver_unavailable(name: str) -> str:
    """Why the QP backend ``name`` cannot be used (empty when it can).

    ``"daqp"`` and ``"osqp"`` need their packages (looked up, not imported); any other name
    must be an installed qpsolvers backend (``"clarabel"``, ``"qpsolvers:osqp"``; imports
    qpsolvers, so only for those names).
    """
    import importlib.util

    if name in ("daqp", "osqp"):
        if importlib.util.find_spec(name) is None:
            other = "osqp" if name == "daqp" else "daqp"
            return (f"the '{name}' package is not installed (pip install {name}), or choose "
                    f"solver='{other}'")
        return ""
    import qpsolvers

    if name.removeprefix("qpsolvers:") not in qpsolvers.available_solvers:
        return ("not an installed qpsolvers backend (available: "
                f"{', '.join(qpsolvers.available_solvers)})")
    return ""


def _real(low: float | None = None, *, open_: bool = False, high: float | None = None,
          high_open: bool = False, stages: tuple[tuple[str, str], ...] = (),
          optional: bool = False) -> Spec:
    return Spec("real", low=low, low_open=open_, high=high, high_open=high_open, stages=stages,
                optional=optional)


def _int(low: int, *stages: tuple[str, str]) -> Spec:
    return Spec("int", low=low, stages=stages)


WS, PATH, MPC, CTRL = "workspace", "path", "mpc", "controller"

#: The rule and the stage keyword(s) of every :class:`ControllerParams` field.
SPECS: dict[str, Spec] = {
    "rho0": _real(0.0, open_=True, stages=((WS, "rho0"),)),
    "gamma": _real(0.0, open_=True, high=1.0, high_open=True, stages=((WS, "gamma"),)),
    "rho_min": _real(0.0, open_=True, optional=True, stages=((WS, "rho_min"),)),
    "epsilon": _real(0.0, open_=True, stages=((WS, "epsilon"),)),
    "make_convex": Spec("flag", stages=((WS, "make_convex"),)),
    "p0_fraction": _real(0.0, open_=True, high=1.0, stages=((WS, "p0_fraction"),)),
    "sliver_fraction": _real(0.0, high=1.0, stages=((WS, "sliver_fraction"),)),
    "detour_ratio": _real(1.0, open_=True, optional=True, stages=((WS, "detour_ratio"),)),
    "detour_floor": _real(0.0, open_=True, high=1.0, optional=True,
                          stages=((WS, "detour_floor"),)),
    "approach_reach": _real(0.0, optional=True, stages=((WS, "approach_reach"),)),
    "N": _int(1, (MPC, "N"), (PATH, "N")),
    "dt": _real(0.0, open_=True, stages=((MPC, "dt"),)),
    "cs": _real(0.0, open_=True, stages=((MPC, "cs"),)),
    "ce": _real(0.0, stages=((MPC, "ce"),)),
    "R": Spec("weights", stages=((MPC, "R"),)),
    "cs_stage": _real(0.0, stages=((MPC, "cs_stage"),)),
    "arrival_weight": _real(0.0, stages=((CTRL, "arrival_weight"),)),
    "escape": Spec("flag", stages=((CTRL, "escape"), (MPC, "creep"))),
    "degree": _int(1, (PATH, "degree")),
    "crep": _real(0.0, stages=((PATH, "crep"),)),
    "reactivity": _real(0.0, open_=True, stages=((PATH, "reactivity"),)),
    "tunnel": Spec("choice", choices=("polygon", "socp"), stages=((MPC, "tunnel"),)),
    "facets": _int(3, (MPC, "facets")),
    "solver": Spec("solver", stages=((MPC, "solver"),)),
    "max_iterations": _int(1, (MPC, "max_iterations")),
    "cold_iterations": _int(1, (MPC, "cold_iterations")),
    "workspace_budget": _real(0.0, open_=True, stages=((WS, "budget"),)),
    "path_budget": _real(0.0, open_=True, stages=((PATH, "budget"),)),
    "mpc_budget": _real(0.0, open_=True, stages=((MPC, "budget"),)),
    "plan_budget": _real(0.0, open_=True, stages=((CTRL, "plan_budget"),)),
    "budget_clock": Spec("choice", choices=tuple(CLOCKS), stages=((CTRL, "budget_clock"),)),
    "certificate_points": _int(2, (MPC, "certificate_points")),
    "s_grid_density": _int(1, (MPC, "s_grid_density")),
    "prox": _real(0.0, stages=((MPC, "prox"),)),
    "osqp_settings": Spec("settings", optional=True, stages=((MPC, "osqp_settings"),)),
    "daqp_settings": Spec("settings", optional=True, stages=((MPC, "daqp_settings"),)),
    "path_ds": _real(0.0, open_=True, high=1.0, stages=((PATH, "ds"),)),
    "path_ds_min": _real(0.0, open_=True, stages=((PATH, "ds_min"),)),
    "buffer_angle": _real(0.0, open_=True, high=math.pi, stages=((PATH, "buffer_angle"),)),
    "cut_hairpins": Spec("flag", stages=((PATH, "cut_hairpins"),)),
    "goal_chord": Spec("flag", stages=((PATH, "goal_chord"),)),
    "v_obs_max": Spec("real", low=0.0, optional=True, infinite=True,
                      stages=(("controller", "v_obs_max"),)),
}


def check_parameter(name: str, value: Any, owner: str = "controller parameter",
                    spec_name: str | None = None) -> Any:
    """Validate one parameter by its :data:`SPECS` rule (``spec_name``: the field whose rule
    applies when the caller names it differently, e.g. TunnelMPC's ``budget``)."""
    return SPECS[spec_name or name].check(name, value, owner)


@dataclass(frozen=True)
class ControllerParams:
    r"""All tuning parameters of the controller; defaults are the paper's Table I.

    Every field is validated by its :data:`SPECS` entry (type and range), then the rules that
    relate fields (``rho_min <= rho0``, stage budgets below ``dt``).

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
    sliver_fraction : float
        :math:`\kappa \in [0, 1]`: a clearance at which the free set
        :math:`\mathcal F^\rho` is narrower than :math:`2\kappa\rho` at :math:`r^0` (a slot
        or gap barely wider than :math:`2(a + \rho)`) is passed over for the next smaller one
        (:func:`tunnelqp.world.workspace.thin_at`); 0 gives Algorithm 1's clearance.  The
        controller applies it to every robot: a car in a slot whose channel is a sliver
        stood there for good (the field path stops after millimetres), and the car's slot
        exits (back-out, drive-out) take it out in the smaller tunnel.
    detour_ratio : float or None
        :math:`\lambda > 1` of the detour rule (:mod:`tunnelqp.world.detour`): the clearance
        is lowered to the largest value of the ladder :math:`\bar\rho\gamma^k` whose route
        to the goal is at most :math:`\lambda` times the route at the smallest clearance (a
        gap closed at :math:`\rho` opens at a smaller one); None gives Algorithm 1's
        clearance.  Default :data:`tunnelqp.world.detour.DETOUR_RATIO`.
    detour_floor : float or None
        The detour rule's floor fraction in (0, 1]: its smallest clearance is the smallest
        ladder value at least ``detour_floor`` :math:`\bar\rho`
        (:func:`tunnelqp.world.detour.floor_clearance`).  None (default): by the robot
        (:func:`tunnelqp.world.detour.floor_fraction`), :math:`\bar\rho/4` for robots that
        turn in place and :math:`\bar\rho/2` for a car, whose turns need the wider tunnel
        (a car also meets a gap the rule opened on its axis: :mod:`tunnelqp.world.lineup`).
    approach_reach : float or None
        :math:`D \ge 0` [m] of the approach rule (:mod:`tunnelqp.world.approach`): when
        Algorithm 1 lowered :math:`\rho` because a passage closed at the larger clearances
        separates :math:`r^0` from :math:`r^g`, the step plans at the largest of them to the
        last point of the route before the passage, while that point is at least :math:`D`
        away; None gives Algorithm 1's clearance and goal.  Default
        :data:`tunnelqp.world.approach.APPROACH_REACH`.
    N : int
        MPC horizon and path horizon (in steps).
    dt : float
        Sampling time [s].
    cs, ce : float
        Weights of path progress and terminal tracking error.
    R : tuple of float
        Diagonal of the input-rate weight (one entry per robot input).
    cs_stage : float
        Progress weight of the intermediate stages, :math:`-\tfrac{c_{s,stage}}{N}\sum_i s_i`
        (liveness: postponing motion is never free; 0 is the paper's cost); see
        :class:`tunnelqp.mpc.TunnelMPC`.
    arrival_weight : float
        Error weight of the stages 1..N-1, towards the goal, when the reference path ends at
        the goal reference within the horizon (arrival: stop at the goal instead of passing
        it and returning; 0 is the paper's cost); see :meth:`tunnelqp.mpc.TunnelMPC.solve`.
    escape : bool
        Replace a stand-still by a certified move to more clearance (the robot closer than
        rho to an obstacle, or no clearance left) or a certified turn towards the path (a
        robot with a heading that the MPC keeps standing), see :mod:`tunnelqp.escape`, and
        let the MPC's fallback creep along the tunnel by a certified step
        (:mod:`tunnelqp.mpc.creep`); False: the paper's stand-still.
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
        Per-stage time budgets [s]; their sum and ``plan_budget`` must stay below ``dt``.
    plan_budget : float
        Time budget [s] of a car's planned turn (:func:`tunnelqp.manoeuvre.plan_manoeuvre`) on
        a step it searches, on the budget clock (between chunks of expansions; never under
        ``frozen``); a search that runs out returns no plan and the turn drives its legs.
        Default :data:`tunnelqp.manoeuvre.PLAN_BUDGET`.
    certificate_points : int
        Samples of the travelled segment in the MPC's certificate (>= 2).
    s_grid_density : int
        Witness-grid points per unit of s in the certificate.
    prox : float
        Proximal weight :math:`\lambda` of each QP (>= 0; > 0 keeps it strictly convex).
    osqp_settings, daqp_settings : dict or None
        Overrides of the persistent OSQP / DAQP workspace settings.
    path_ds, path_ds_min : float
        Largest and smallest integration step of the reference path (in units of s).
    buffer_angle : float
        Largest turn [rad] between the buffered and a new path direction for reusing the
        previous path (reference buffering).
    cut_hairpins : bool
        Cut a place where the field path turns back into itself within 2 rho (a pocket of a
        star obstacle) by a clear chord (:func:`tunnelqp.path.reference_path`), for a robot
        that stands and turns in place (not a car); False keeps the paper's field path.
    goal_chord : bool
        When the field path does not reach the goal reference within the horizon but the
        straight chord to it is shorter than the horizon and clear, the path is the chord
        (:func:`tunnelqp.path.reference_path`), so the arrival cost applies (the field can
        carry the path past a goal in plain sight and back); False keeps the paper's path.
    v_obs_max : float or None
        Velocity-aware clearance (:mod:`tunnelqp.sweep`): ``None`` (default) is off, the
        paper's Assumptions 1-2; a speed [m/s] :math:`\ge 0` bounds every obstacle point and
        each obstacle is replaced by a set containing all its poses until the next decision
        (its motion model's sweep or the ball of ``v_obs_max * dt``, the tighter); with
        ``escape`` on, the world keeps the whole set of obstacles coming at the robot and
        the others' poses swept along their velocity, and the applied input is certified
        against the period's phases of every set within the robot's reach; ``inf`` claims
        no bound (motion models' sweeps only; plain polygons taken as still).
    budget_clock : {"wall", "cpu", "frozen"}
        The clock the stage budgets and ``StepInfo.timings`` read (:mod:`tunnelqp.clock`):
        ``"wall"`` (default; the process's clock, the wall clock unless a
        :func:`tunnelqp.clock.budget_clock` block chose another), ``"cpu"`` (the calling
        thread's CPU time: a campaign's outcome does not depend on the machine's load) or
        ``"frozen"`` (never advances: no budget runs out, every stage runs to completion).
    """

    rho0: float = 0.3
    gamma: float = 0.5
    rho_min: float | None = None
    epsilon: float = 0.3
    make_convex: bool = True
    p0_fraction: float = P0_FRACTION
    sliver_fraction: float = SLIVER_FRACTION
    detour_ratio: float | None = DETOUR_RATIO
    detour_floor: float | None = None
    approach_reach: float | None = APPROACH_REACH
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
    solver: str | Callable[..., Any] = "daqp"
    max_iterations: int = 1
    cold_iterations: int = 10
    workspace_budget: float = 0.02
    path_budget: float = 0.005
    mpc_budget: float = 0.02
    plan_budget: float = PLAN_BUDGET
    certificate_points: int = 17
    s_grid_density: int = 20
    prox: float = 0.1
    osqp_settings: dict[str, Any] | None = None
    daqp_settings: dict[str, Any] | None = None
    path_ds: float = 0.25
    path_ds_min: float = 1e-7
    buffer_angle: float = math.pi / 6
    cut_hairpins: bool = True
    goal_chord: bool = True
    v_obs_max: float | None = None
    budget_clock: str = "wall"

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

    def stage_kwargs(self, stage: str) -> dict[str, Any]:
        """The keyword arguments of ``stage`` (``"mpc"``, ``"path"``, ``"workspace"``)."""
        return {kw: getattr(self, name) for name, spec in SPECS.items()
                for st, kw in spec.stages if st == stage}

    def __post_init__(self) -> None:
        for name in self.field_names():
            object.__setattr__(self, name, SPECS[name].check(name, getattr(self, name)))
        if self.rho_min is not None and not self.rho_min <= self.rho0:
            raise InvalidParameterError(
                f"controller parameter rho_min={self.rho_min!r}: must lie in (0, rho0]")
        total = self.workspace_budget + self.path_budget + self.mpc_budget + self.plan_budget
        if total >= self.dt:
            raise InvalidParameterError(
                f"controller parameter mpc_budget={self.mpc_budget!r}: the budgets of the "
                f"stages and the planned turn add up to {total:.4g} s, which is not below "
                f"dt={self.dt} s")


def parse_overrides(items: Sequence[str], option: str = "--set") -> dict[str, Any]:
    """``["key=value", ...]`` -> dict, values parsed as YAML (``300``, ``0.5``, ``[250, 2.5]``;
    ``null`` is None, for the parameters that take it: ``detour_ratio=null``, ``rho_min=null``).

    The ``--set`` syntax of the command line (``tunnelqp run``, ``campaign``, ``sweep``), also
    used by ``--knob`` (``option`` names the option in the error messages).

    Raises
    ------
    InvalidScenarioError
        An item without ``=``, an empty key or value, or a value that is not valid YAML.
    """
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise InvalidScenarioError(f"{option} expects key=value, got {item!r}")
        if not text.strip():
            raise InvalidScenarioError(f"{option} {key}: missing value")
        try:
            value = load_yaml(text, f"{option} {key}")
        except InvalidScenarioError:
            raise InvalidScenarioError(f"{option} {key}: cannot parse value {text!r}") from None
        if isinstance(value, list):
            value = tuple(value)
        out[key] = value
    return out

r"""Controllers to compare tunnelqp with, behind the one ``step(x, obstacles, goal, t)`` interface.

:data:`CONTROLLERS` maps a name to a factory ``factory(robot, params, scenario) -> controller``;
every controller has ``reset()`` and ``step(x, obstacles, goal, t) -> (u, info)``, where
``obstacles`` are shapely polygons at time ``t`` already dilated by the robot radius (what
:func:`tunnelqp.simulate` passes), ``u`` lies within the robot's input box and ``info`` is a
frozen dataclass with at least ``t``, ``u``, ``status`` (``"ok"`` when the controller did what
it was designed to do) and ``timings["total"]`` [s].

========================  ==========================================================================
``tunnel``                :class:`~tunnelqp.TunnelController` with the given parameters.
``tunnel-paper``          the same with the paper's original choices where ours differ and a
                          parameter switches them: ``p0_fraction = 1``, i.e.
                          :math:`\mathcal P^0 = B(p,\rho)\cap\mathcal F^\rho` and
                          :math:`e_{max} = \min(\rho-\varepsilon, \rho) = \rho-\varepsilon`
                          (docs/design/baselines.md lists the differences that cannot be switched).
``ds``                    :class:`~tunnelqp.DSController` (the paper's starting point: the guiding
                          field as the velocity), omnidirectional robots only.
``planner``               :class:`~tunnelqp.baselines.planner.PlannerController`: visibility-graph
                          shortest path replanned every step, tracked by regulated pure pursuit.
``explicit-mpc``          :class:`~tunnelqp.baselines.explicit_mpc.ExplicitMPC`: CasADi + IPOPT
                          with the obstacles as disc constraints (``tunnelqp[baselines]``).
========================  ==========================================================================

Factories take the sampling time from ``params.dt`` (the scenario's, via
``Scenario.controller_params()``) and the robot limits from ``robot``: every controller sees
the same robot, limits and obstacle information.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from tunnelqp.baselines.ds import DSController, DSStepInfo
from tunnelqp.errors import InvalidParameterError, InvalidRobotError
from tunnelqp.params import ControllerParams
from tunnelqp.robots import Robot

__all__ = ["CONTROLLERS", "PAPER_CHANGES", "DSController", "DSStepInfo", "make_controller"]

#: ``ControllerParams`` changes that restore the paper's original choices (see the module
#: docstring and docs/design/baselines.md for the differences no parameter switches).
PAPER_CHANGES: dict[str, Any] = {"p0_fraction": 1.0}

Factory = Callable[[Robot, ControllerParams, Any], Any]


def _tunnel(robot: Robot, params: ControllerParams, scenario: Any) -> Any:
    from tunnelqp.controller import TunnelController

    return TunnelController(robot, params)


def _tunnel_paper(robot: Robot, params: ControllerParams, scenario: Any) -> Any:
    from tunnelqp.controller import TunnelController

    return TunnelController(robot, params.replace(**PAPER_CHANGES))


def _ds(robot: Robot, params: ControllerParams, scenario: Any) -> Any:
    if getattr(robot, "model", None) != "omnidirectional":
        raise InvalidRobotError(
            f"controller 'ds' drives only the omnidirectional robot, got the "
            f"{getattr(robot, 'model', type(robot).__name__)!s} robot "
            f"({type(robot).__name__})"
        )
    return DSController(robot, params)


def _planner(robot: Robot, params: ControllerParams, scenario: Any) -> Any:
    from tunnelqp.baselines.planner import PlannerController

    return PlannerController(robot, dt=params.dt)


def _explicit_mpc(robot: Robot, params: ControllerParams, scenario: Any) -> Any:
    from tunnelqp.baselines.explicit_mpc import ExplicitMPC

    return ExplicitMPC(robot, dt=params.dt)


#: Name -> factory ``(robot, params, scenario) -> controller``.
CONTROLLERS: dict[str, Factory] = {
    "tunnel": _tunnel,
    "tunnel-paper": _tunnel_paper,
    "ds": _ds,
    "planner": _planner,
    "explicit-mpc": _explicit_mpc,
}


def make_controller(name: str, scenario: Any, params: ControllerParams | None = None) -> Any:
    """The controller ``name`` of :data:`CONTROLLERS` for ``scenario``'s robot.

    Parameters
    ----------
    name : str
        A key of :data:`CONTROLLERS`.
    scenario : tunnelqp.Scenario
        Gives the robot and, unless ``params`` is given, ``scenario.controller_params()``.
    params : ControllerParams, optional

    Raises
    ------
    InvalidParameterError
        Unknown controller name.
    InvalidRobotError
        The controller does not drive the scenario's robot (``ds`` with a wheeled robot).
    """
    if name not in CONTROLLERS:
        raise InvalidParameterError(
            f"unknown controller {name!r}; known: {', '.join(CONTROLLERS)}")
    if params is None:
        params = scenario.controller_params()
    return CONTROLLERS[name](scenario.robot, params, scenario)

"""tunnelqp: tunnel-following MPC with adaptive guiding vector fields.

Collision-free navigation of a mobile robot among moving, intersecting, concave obstacles
(Dahlin & Karayiannidis): workspace modification into a disjoint star world, a guiding
vector field integrated into a receding-horizon reference path with a certified polynomial
fit, and a tunnel-following MPC solved by one QP per step.

Typical use::

    import tunnelqp
    sc = tunnelqp.load_scenario("corridor")
    ctrl = tunnelqp.TunnelController(sc.robot, sc.controller_params())
    result = tunnelqp.simulate(sc, ctrl)

Plotting lives in :mod:`tunnelqp.plotting` (imported on demand: it needs matplotlib).  So
do the names no closed-loop step needs: :class:`DSController` (a baseline) and the old
modules ``tunnelqp.baselines``, ``tunnelqp.starworld``, ``tunnelqp.workspace`` and
``tunnelqp.dscontroller`` as attributes are imported at their first use (module
``__getattr__``), so that ``import tunnelqp`` loads only what the controller runs.
"""

from __future__ import annotations

import importlib
from typing import Any

import tunnelqp.compilecache  # noqa: F401  (first: the one-line notice when kernels compile)
from tunnelqp import field  # the module; calling it calls field.field (backward compatible)
from tunnelqp.controller import ControllerParams, StepInfo, TunnelController
from tunnelqp.errors import (
    InvalidObstacleError,
    InvalidParameterError,
    InvalidRobotError,
    InvalidScenarioError,
    InvalidTimeError,
    RobotInCollisionError,
    StageFailureWarning,
    TunnelQPError,
)
from tunnelqp.field import pack_world
from tunnelqp.mpc import MPCSolution, TunnelMPC
from tunnelqp.obstacles import (
    Circle,
    ConstantVelocity,
    Ellipse,
    Interval,
    Obstacle,
    Polygon,
    Sinusoidal,
    Static,
    Waypoints,
)
from tunnelqp.path import PathPolynomial, ReferencePath, reference_path
from tunnelqp.robots import Bicycle, Omnidirectional, Robot, Unicycle, make_robot
from tunnelqp.scenarios import Scenario, list_scenarios, load_scenario
from tunnelqp.simulation import Result, simulate
from tunnelqp.world import (
    StarObstacle,
    StarWorld,
    admissible_kernel,
    cluster_and_starify,
    modify_workspace,
    star_hull,
)

__version__ = "0.1.0"

#: Public names imported at their first use: name -> module that defines it.
_LAZY_NAMES = {"DSController": "tunnelqp.baselines"}
#: Submodules that ``import tunnelqp`` used to import (so ``tunnelqp.X`` worked without
#: ``import tunnelqp.X``): imported at their first use as attributes.
_LAZY_MODULES = frozenset({"baselines", "dscontroller", "starworld", "workspace"})


def __getattr__(name: str) -> Any:
    """``tunnelqp.DSController`` and the old submodules, imported on first use (PEP 562)."""
    if name in _LAZY_NAMES:
        value = getattr(importlib.import_module(_LAZY_NAMES[name]), name)
    elif name in _LAZY_MODULES:
        value = importlib.import_module(f"{__name__}.{name}")
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY_NAMES) | _LAZY_MODULES)


__all__ = [
    "Bicycle",
    "Circle",
    "ConstantVelocity",
    "ControllerParams",
    "DSController",
    "Ellipse",
    "Interval",
    "InvalidObstacleError",
    "InvalidParameterError",
    "InvalidRobotError",
    "InvalidScenarioError",
    "InvalidTimeError",
    "MPCSolution",
    "Obstacle",
    "Omnidirectional",
    "PathPolynomial",
    "Polygon",
    "ReferencePath",
    "Result",
    "Robot",
    "RobotInCollisionError",
    "Scenario",
    "Sinusoidal",
    "StageFailureWarning",
    "StarObstacle",
    "StarWorld",
    "Static",
    "StepInfo",
    "TunnelController",
    "TunnelMPC",
    "TunnelQPError",
    "Unicycle",
    "Waypoints",
    "__version__",
    "admissible_kernel",
    "cluster_and_starify",
    "field",
    "list_scenarios",
    "load_scenario",
    "make_robot",
    "modify_workspace",
    "pack_world",
    "reference_path",
    "simulate",
    "star_hull",
]

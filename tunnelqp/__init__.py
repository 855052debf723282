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

Plotting lives in :mod:`tunnelqp.plotting` (imported on demand: it needs matplotlib).
"""

from __future__ import annotations

from tunnelqp import field  # the module; calling it calls field.field (backward compatible)
from tunnelqp.baselines import DSController
from tunnelqp.controller import ControllerParams, StepInfo, TunnelController
from tunnelqp.errors import (
    InvalidObstacleError,
    InvalidParameterError,
    InvalidRobotError,
    InvalidScenarioError,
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
from tunnelqp.starworld import (
    StarObstacle,
    StarWorld,
    admissible_kernel,
    cluster_and_starify,
    star_hull,
)
from tunnelqp.workspace import modify_workspace

__version__ = "0.1.0"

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

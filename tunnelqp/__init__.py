"""tunnelqp: tunnel-following MPC with adaptive guiding vector fields."""

from __future__ import annotations

from tunnelqp.errors import (
    InvalidObstacleError,
    InvalidParameterError,
    InvalidRobotError,
    InvalidScenarioError,
    RobotInCollisionError,
    TunnelQPError,
)

__version__ = "0.1.0"

__all__ = [
    "InvalidObstacleError",
    "InvalidParameterError",
    "InvalidRobotError",
    "InvalidScenarioError",
    "RobotInCollisionError",
    "TunnelQPError",
    "__version__",
]

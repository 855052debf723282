"""Exceptions raised by tunnelqp.

Bad input raises a subclass of :class:`TunnelQPError` (most also derive from
``ValueError``) whose message names the offending object and the problem.
Expected run-time degradations (solver failure, budget overrun) are *not*
exceptions: they are reported through the ``status`` fields of the result
dataclasses (``StarWorld``, ``ReferencePath``, ``MPCSolution``, ``StepInfo``).
"""

from __future__ import annotations

__all__ = [
    "BudgetWarning",
    "GoalUnreachableWarning",
    "InvalidObstacleError",
    "InvalidParameterError",
    "InvalidRobotError",
    "InvalidScenarioError",
    "InvalidTimeError",
    "RobotInCollisionError",
    "StageFailureWarning",
    "TunnelQPError",
]


class TunnelQPError(Exception):
    """Base class of every error tunnelqp raises on purpose."""


class InvalidObstacleError(TunnelQPError, ValueError):
    """An obstacle definition is malformed (too few vertices, self-intersecting, ...)."""


class InvalidScenarioError(TunnelQPError, ValueError):
    """A scenario file or dictionary is malformed; the message names the key and the file."""


class InvalidParameterError(TunnelQPError, ValueError):
    """A controller, solver or algorithm parameter is out of range or of the wrong type."""


class InvalidRobotError(TunnelQPError, ValueError):
    """A robot model definition, state or input has the wrong shape or value."""


class InvalidTimeError(TunnelQPError, ValueError):
    """A time is not finite, or went backwards between two controller steps without a reset."""


class RobotInCollisionError(TunnelQPError):
    """The robot position lies inside (or closer than the minimum clearance to) an obstacle.

    Attributes
    ----------
    distance : float
        Distance from the robot position to the nearest (dilated) obstacle; 0 when inside.
    """

    def __init__(self, message: str, distance: float) -> None:
        super().__init__(message)
        self.distance = float(distance)


class StageFailureWarning(RuntimeWarning):
    """A controller stage raised at run time; the controller applied the stand-still input.

    The step degrades instead of crashing the robot (the failure is also recorded in
    ``StepInfo.stages[stage]`` with status ``"error"``), but it is a bug or an unexpected
    input to report: run tests with this warning as an error.
    """


class BudgetWarning(RuntimeWarning):
    """Parameters whose measured stage cost exceeds the stage budget (at construction)."""


class GoalUnreachableWarning(RuntimeWarning):
    """The goal lies inside an obstacle (dilated by the robot radius): it cannot be reached."""


def caller_stacklevel() -> int:
    """The ``stacklevel`` that makes a warning issued by the calling function point at the
    first frame outside the tunnelqp package: the user's line, however many of the package's
    frames (wrappers, the warm-up) lie between (as pandas' ``find_stack_level``)."""
    import inspect
    import os

    package = os.path.dirname(os.path.abspath(__file__)) + os.sep
    frame, level = inspect.currentframe(), 0
    while frame is not None and os.path.abspath(frame.f_code.co_filename).startswith(package):
        frame, level = frame.f_back, level + 1
    return max(level, 1)

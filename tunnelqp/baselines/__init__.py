"""Baseline controllers to compare the tunnel MPC with.

:class:`DSController`: the pure dynamical-system controller the paper starts from (the robot
velocity is the normalised guiding field), for the omnidirectional robot.
"""

from tunnelqp.baselines.ds import DSController, DSStepInfo

__all__ = ["DSController", "DSStepInfo"]

"""Seeded random scene families and the reachability of a scene (``tunnelqp.scenes``).

``random_scene(family, robot, seed, **knobs)`` returns an ordinary :class:`~tunnelqp.Scenario`
(so ``to_yaml``, ``simulate``, ``tunnelqp run`` and the figures work on it) whose ``meta``
records how it was drawn and whether its goal is reachable.  Families and their knobs:
:mod:`tunnelqp.scenes.families`; shortest paths and reachability:
:mod:`tunnelqp.scenes.reachability`.
"""

from __future__ import annotations

from tunnelqp.scenes.families import (
    FAMILIES,
    FAMILY_KNOBS,
    MOTIONS,
    PEDESTRIANS,
    ROBOT_RADIUS,
    ROBOT_SPECS,
    ROBOTS,
    random_scene,
)
from tunnelqp.scenes.knobs import Knob, KnobKind
from tunnelqp.scenes.reachability import (
    PathStatus,
    Reachability,
    ShortestPath,
    dilated_snapshot,
    scenario_reachability,
    shortest_path,
)
from tunnelqp.scenes.shapes import SHAPES

__all__ = ["FAMILIES", "FAMILY_KNOBS", "MOTIONS", "PEDESTRIANS", "ROBOTS", "ROBOT_RADIUS",
           "ROBOT_SPECS", "SHAPES", "Knob", "KnobKind", "PathStatus", "Reachability",
           "ShortestPath",
           "dilated_snapshot", "random_scene", "scenario_reachability", "shortest_path"]

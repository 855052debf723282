"""Seeded random scene families and the reachability of a scene (``tunnelqp.scenes``)."""

from __future__ import annotations

from tunnelqp.scenes.reachability import (
    Reachability,
    ShortestPath,
    dilated_snapshot,
    scenario_reachability,
    shortest_path,
)

__all__ = ["Reachability", "ShortestPath", "dilated_snapshot", "scenario_reachability",
           "shortest_path"]

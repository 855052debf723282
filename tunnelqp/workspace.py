"""Backward-compatible home of the workspace modification (moved to
:mod:`tunnelqp.world.workspace`)."""

from __future__ import annotations

from tunnelqp.world.workspace import (
    P0_FRACTION,
    initial_reference,
    modify_workspace,
    obstacle_polygons,
)

__all__ = ["P0_FRACTION", "initial_reference", "modify_workspace", "obstacle_polygons"]

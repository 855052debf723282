"""Backward-compatible home of the kernel-centre selection (moved to
:mod:`tunnelqp.world.centre`)."""

from __future__ import annotations

from tunnelqp.geometry.ringops import cone_intervals
from tunnelqp.world.centre import (
    CHUNK,
    HALF_PLANE,
    KERNEL,
    MAX_CELLS,
    MAX_WIDENING_SIN,
    MEMBERS,
    MIN_ROOM_FRACTION,
    STRIP,
    STRIP_FRACTION,
    ClearanceData,
    kernel_centre,
    select_centre,
    selection_sets,
)

__all__ = ["CHUNK", "HALF_PLANE", "KERNEL", "MAX_CELLS", "MAX_WIDENING_SIN", "MEMBERS",
           "MIN_ROOM_FRACTION", "STRIP", "STRIP_FRACTION", "ClearanceData", "cone_intervals",
           "kernel_centre", "select_centre", "selection_sets"]

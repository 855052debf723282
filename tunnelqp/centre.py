"""Backward-compatible home of the kernel-centre selection (moved to
:mod:`tunnelqp.world.centre`)."""

from __future__ import annotations

from tunnelqp.world.centre import (
    CHUNK,
    HALF_PLANE,
    KERNEL,
    MAX_CELLS,
    MAX_WIDENING_SIN,
    MEMBERS,
    STRIP,
    ClearanceData,
    cone_intervals,
    select_centre,
    selection_sets,
)

__all__ = ["CHUNK", "HALF_PLANE", "KERNEL", "MAX_CELLS", "MAX_WIDENING_SIN", "MEMBERS", "STRIP",
           "ClearanceData", "cone_intervals", "select_centre", "selection_sets"]

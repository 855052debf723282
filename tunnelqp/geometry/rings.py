r"""The flat ring layout: the one owner of "coordinates + offsets".

Kernels take polygons as one float64 array ``xy`` (n_vertices, 2) of closed exterior rings
(last vertex == first) and an int64 array ``offsets`` (n_rings + 1), ring ``i`` being
``xy[offsets[i]:offsets[i + 1]]``.  :func:`ring_arrays` builds it from a shapely polygon array;
:func:`as_polygon_array` validates caller input into such an array (type, finiteness,
validity, area), :func:`filled_ccw` and :func:`polygon_parts` normalise it (holes filled, CCW,
multipolygons split).
"""

from __future__ import annotations

import numpy as np
import shapely

from tunnelqp.errors import InvalidObstacleError


def filled_ccw(geoms: np.ndarray) -> np.ndarray:
    """Polygons bounded by the exterior rings of ``geoms`` (holes filled), oriented CCW."""
    return shapely.orient_polygons(shapely.polygons(shapely.get_exterior_ring(geoms)))


def polygon_parts(arr: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``shapely.get_parts(arr, return_index=True)``, without the call when every item is a
    Polygon already (the common case)."""
    if (shapely.get_type_id(arr) == 3).all():
        return arr, np.arange(len(arr))
    return shapely.get_parts(arr, return_index=True)


def ring_arrays(polys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Flat exterior-ring coordinates (closed rings) and per-ring offsets."""
    rings = shapely.get_exterior_ring(polys)
    xy, idx = shapely.get_coordinates(rings, return_index=True)
    counts = np.bincount(idx, minlength=len(polys))
    offsets = np.zeros(len(polys) + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    return np.ascontiguousarray(xy, dtype=np.float64), offsets


def ring_subset(xy: np.ndarray, offsets: np.ndarray, idx) -> tuple[np.ndarray, np.ndarray]:
    """Rings ``idx`` of a flat layout as a flat layout of their own (coordinates, offsets), in
    the order given: one fancy index instead of one slice and copy per ring."""
    idx = np.asarray(idx, dtype=np.int64)
    starts = offsets[idx]
    lens = offsets[idx + 1] - starts
    sub_off = np.zeros(len(idx) + 1, dtype=np.int64)
    np.cumsum(lens, out=sub_off[1:])
    if len(idx) == 1:
        return xy[starts[0]:starts[0] + lens[0]], sub_off
    gather = np.arange(sub_off[-1], dtype=np.int64) + np.repeat(starts - sub_off[:-1], lens)
    return xy[gather], sub_off


def as_polygon_array(polygons, what: str = "polygons", known=None,
                      types_checked: bool = False) -> np.ndarray:
    """Validate a sequence of shapely polygonal geometries and return an object array.

    ``known`` (boolean mask, optional) marks items already validated in an earlier call (same
    geometry): only their type is checked again, not validity, finiteness and area.
    ``types_checked``: ``polygons`` is the object array an earlier call returned (types
    checked there), so only the validity checks run.
    """
    if types_checked:
        arr = polygons
    else:
        arr = np.empty(len(polygons), dtype=object)
        for i, g in enumerate(polygons):
            arr[i] = g
    if len(arr) == 0:
        return arr
    if not types_checked:
        ok = shapely.is_geometry(arr)
        if not ok.all():
            i = int(np.flatnonzero(~ok)[0])
            raise InvalidObstacleError(f"{what}[{i}] is not a shapely geometry: {arr[i]!r}")
        tid = shapely.get_type_id(arr)
        bad = (tid != 3) & (tid != 6)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise InvalidObstacleError(
                f"{what}[{i}] must be a Polygon or MultiPolygon, got {arr[i].geom_type}")
    idx = np.arange(len(arr)) if known is None else np.flatnonzero(~np.asarray(known, bool))
    if len(idx) == 0:
        return arr
    sub = arr[idx]
    xy = shapely.get_coordinates(sub)
    if not np.isfinite(xy).all():
        raise InvalidObstacleError(f"{what} contain non-finite coordinates")
    valid = shapely.is_valid(sub)
    if not valid.all():
        i = int(idx[np.flatnonzero(~valid)[0]])
        raise InvalidObstacleError(
            f"{what}[{i}] is not a valid polygon ({shapely.is_valid_reason(arr[i])})")
    area = shapely.area(sub)
    if (area <= 0).any():
        i = int(idx[np.flatnonzero(area <= 0)[0]])
        raise InvalidObstacleError(f"{what}[{i}] has zero area (empty or degenerate)")
    return arr

r"""The flat ring layout: the one owner of "coordinates + offsets".

Kernels take polygons as one float64 array ``xy`` (n_vertices, 2) of closed exterior rings
(last vertex == first) and an int64 array ``offsets`` (n_rings + 1), ring ``i`` being
``xy[offsets[i]:offsets[i + 1]]``.  :func:`ring_arrays` builds it from a shapely polygon array;
:func:`tunnelqp.validation.check_polygons` validates caller input into such an array (type,
finiteness, validity, area), :func:`filled_ccw` and :func:`polygon_parts` normalise it (holes
filled, CCW, multipolygons split).
"""

from __future__ import annotations

import numpy as np
import shapely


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
    the order given: one fancy index instead of one slice and copy per ring (one ring: a view)."""
    if len(idx) == 1:
        i = int(idx[0])
        a, b = int(offsets[i]), int(offsets[i + 1])
        return xy[a:b], np.array([0, b - a], dtype=np.int64)
    idx = np.asarray(idx, dtype=np.int64)
    starts = offsets[idx]
    lens = offsets[idx + 1] - starts
    sub_off = np.zeros(len(idx) + 1, dtype=np.int64)
    np.cumsum(lens, out=sub_off[1:])
    gather = np.arange(sub_off[-1], dtype=np.int64) + np.repeat(starts - sub_off[:-1], lens)
    return xy[gather], sub_off


r"""The flat ring layout: the one owner of "coordinates + offsets".

Kernels take polygons as one float64 array ``xy`` (n_vertices, 2) of closed exterior rings
(last vertex == first) and an int64 array ``offsets`` (n_rings + 1), ring ``i`` being
``xy[offsets[i]:offsets[i + 1]]``.  :func:`ring_offsets` makes the offsets of given ring
sizes, :func:`ring_arrays` the layout of a shapely polygon array;
:func:`tunnelqp.validation.check_polygons` validates caller input into such an array (type,
finiteness, validity, area), :func:`filled_ccw` and :func:`polygon_parts` normalise it (holes
filled, CCW, multipolygons split).
"""

from __future__ import annotations

import numpy as np
import shapely

from tunnelqp.compilecache import kernel


def filled_ccw(geoms: np.ndarray) -> np.ndarray:
    """Polygons bounded by the exterior rings of ``geoms`` (holes filled), oriented CCW."""
    return shapely.orient_polygons(shapely.polygons(shapely.get_exterior_ring(geoms)))


def polygon_parts(arr: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``shapely.get_parts(arr, return_index=True)``, without the call when every item is a
    Polygon already (the common case)."""
    if (shapely.get_type_id(arr) == 3).all():
        return arr, np.arange(len(arr))
    return shapely.get_parts(arr, return_index=True)


def ring_offsets(sizes) -> np.ndarray:
    """The offsets (int64, ``len(sizes) + 1``) of a flat layout whose rings have ``sizes``
    vertices (a sequence or array of integers): 0, then their running sums."""
    offsets = np.zeros(len(sizes) + 1, dtype=np.int64)
    offsets[1:] = np.asarray(sizes).cumsum()  # (the method: np.cumsum's out= is slower)
    return offsets


def ring_arrays(polys: np.ndarray, plain: bool | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Flat exterior-ring coordinates (closed rings) and per-ring offsets.

    Polygons without holes (the common case) are read directly: their coordinates are their
    exterior rings', so no ring geometries are made.  ``plain``: whether every item is a
    Polygon without holes, when the caller knows (default: tested here)."""
    if plain is None:
        plain = (shapely.get_type_id(polys) == 3).all() and not shapely.get_num_interior_rings(
            polys).any()
    rings = polys if plain else shapely.get_exterior_ring(polys)
    xy = shapely.get_coordinates(rings)
    return np.ascontiguousarray(xy, dtype=np.float64), ring_offsets(
        shapely.get_num_coordinates(rings))


def plain_rings(geoms: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The 2-D Polygons without holes among ``geoms`` and their rings: ``(plain, xy,
    offsets)``, ``plain`` a boolean mask and ``xy, offsets`` the flat layout of the exterior
    rings of ``geoms[plain]`` (whose coordinates are their exterior rings'), read once for
    the callers that need both (the workspace's identity keys and its dilation)."""
    if len(geoms) == 0:
        return np.zeros(0, dtype=bool), np.zeros((0, 2)), np.zeros(1, dtype=np.int64)
    plain = ((shapely.get_type_id(geoms) == 3) & (shapely.get_num_interior_rings(geoms) == 0)
             & ~shapely.has_z(geoms))
    return plain, *ring_arrays(geoms if plain.all() else geoms[plain], plain=True)


def ring_subset(xy: np.ndarray, offsets: np.ndarray, idx) -> tuple[np.ndarray, np.ndarray]:
    """Rings ``idx`` of a flat layout as a flat layout of their own (coordinates, offsets), in
    the order given: one fancy index instead of one slice and copy per ring (one ring: a view)."""
    if len(idx) == 1:
        i = int(idx[0])
        a, b = int(offsets[i]), int(offsets[i + 1])
        return xy[a:b], np.array([0, b - a], dtype=np.int64)
    return gather_rings(xy, offsets, np.asarray(idx, dtype=np.int64))


@kernel
def chunk_boxes(xy, offsets, ch):
    """Bounding boxes of the rings' edges in chunks of ``ch``: chunk ``c`` of ring ``i`` (row
    ``coff[i] + c``) holds its edges ``c ch`` to ``c ch + ch - 1`` (fewer in the last), its box
    ``(xmin, ymin, xmax, ymax)`` that of their end points; a kernel compares two rings' edges
    only where their chunks' boxes meet.  Returns ``(coff, boxes)``."""
    n = offsets.shape[0] - 1
    coff = np.zeros(n + 1, dtype=np.int64)
    for i in range(n):
        coff[i + 1] = coff[i] + max(0, (offsets[i + 1] - offsets[i] - 1 + ch - 1) // ch)
    cb = np.empty((coff[n], 4))
    for i in range(n):
        for c in range(coff[i + 1] - coff[i]):
            q0 = offsets[i] + c * ch
            q1 = min(q0 + ch, offsets[i + 1] - 1)
            x0 = np.inf
            y0 = np.inf
            x1 = -np.inf
            y1 = -np.inf
            for q in range(q0, q1 + 1):
                x0 = min(x0, xy[q, 0])
                y0 = min(y0, xy[q, 1])
                x1 = max(x1, xy[q, 0])
                y1 = max(y1, xy[q, 1])
            k = coff[i] + c
            cb[k, 0] = x0
            cb[k, 1] = y0
            cb[k, 2] = x1
            cb[k, 3] = y1
    return coff, cb


@kernel
def gather_rings(xy, offsets, idx):
    """Rings ``idx`` of a flat layout copied into a flat layout of their own (coordinates,
    offsets): :func:`ring_subset` in one pass."""
    k = idx.shape[0]
    sub_off = np.zeros(k + 1, dtype=np.int64)
    for q in range(k):
        sub_off[q + 1] = sub_off[q] + offsets[idx[q] + 1] - offsets[idx[q]]
    out = np.empty((sub_off[k], 2))
    w = 0
    for q in range(k):
        for v in range(offsets[idx[q]], offsets[idx[q] + 1]):
            out[w, 0] = xy[v, 0]
            out[w, 1] = xy[v, 1]
            w += 1
    return out, sub_off


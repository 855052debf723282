"""Small shared geometry helpers (shapely 2, vectorised).

Every module that needs a conservative Minkowski sum or a polygon array uses
these, so the conservativeness argument lives in one place.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

__all__ = ["DEFAULT_QUAD_SEGS", "as_point", "conservative_buffer", "outer_radius_factor"]

#: Segments per quarter circle used for every conservative buffer.
DEFAULT_QUAD_SEGS = 8


def outer_radius_factor(quad_segs: int = DEFAULT_QUAD_SEGS) -> float:
    r"""Factor by which to enlarge a buffer radius so shapely's arcs circumscribe the true arc.

    shapely (GEOS) approximates a circular arc of radius :math:`r` by a polyline whose vertices
    lie *on* the arc (an inscribed polygon), nominally :math:`q` segments per quarter circle,
    i.e. a central angle :math:`\pi/(2q)` per chord.  GEOS rounds the number of chords of each
    round join, so a single chord can span up to 1.5 nominal steps, a central angle of
    :math:`3\pi/(4q)` (measured; see ``tests/test_obstacles.py``).  Such a chord lies at distance
    :math:`r\cos(3\pi/(8q))` from the centre, so buffering by :math:`r/\cos(3\pi/(8q))` puts
    every chord at distance at least :math:`r`: the result contains the exact Minkowski sum
    :math:`A \oplus B(0, r)`.
    """
    if quad_segs < 1:
        raise ValueError(f"quad_segs must be >= 1, got {quad_segs}")
    return 1.0 / math.cos(3.0 * math.pi / (8.0 * quad_segs))


def conservative_buffer(geoms, r: float, quad_segs: int = DEFAULT_QUAD_SEGS):
    r"""Polygon(s) containing the exact Minkowski sum :math:`A \oplus \bar B(0, r)`.

    Parameters
    ----------
    geoms : shapely geometry or array_like of geometries
        Input geometries (vectorised over arrays).
    r : float
        Dilation radius, ``r >= 0``.  ``r == 0`` returns the input unchanged.
    quad_segs : int
        Segments per quarter circle.

    Returns
    -------
    shapely geometry or ndarray of geometries
        Same shape as the input.
    """
    if not math.isfinite(r) or r < 0:
        raise ValueError(f"dilation radius must be finite and >= 0, got {r!r}")
    if r == 0:
        return geoms
    return shapely.buffer(
        geoms, r * outer_radius_factor(quad_segs), quad_segs=quad_segs, join_style="round"
    )




def as_point(value, what: str, error: type[Exception] = ValueError) -> np.ndarray:
    """``value`` as a finite float array of shape (2,), else ``error`` naming ``what``.

    The one validator of an (x, y) input (positions, goals, centres, axes); callers pass the
    :class:`tunnelqp.TunnelQPError` subclass that fits (obstacle, robot, parameter).
    """
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise error(f"{what} must be a finite (x, y) pair, got {value!r}") from None
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise error(f"{what} must be a finite (x, y) pair, got {value!r}")
    return arr

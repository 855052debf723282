r"""Random obstacle shapes for the scene families: circles, ellipses, convex polygons, U, L, stars.

Every generator takes the ``numpy.random.Generator``, a centre :math:`c` and a characteristic
size :math:`s` (the radius of a disc the shape roughly fills) and returns an
:class:`~tunnelqp.Obstacle` (static unless a motion is given) whose reference point (the
rotation centre, which absolute motions such as waypoints move) is :math:`c`.  Coordinates are
rounded to :data:`DECIMALS` decimals (1 mm) so the YAML form is short and reloads to the same
floats.

Distributions (all uniform; :math:`\phi \sim U[0, 2\pi)` a random orientation):

=========  =====================================================================================
circle     radius :math:`s`
ellipse    semi-axes :math:`(s, s\,U[0.3, 1])`, angle :math:`U[0, \pi)`
convex     :math:`k \sim U\{3..8\}` vertices at sorted angles :math:`U[0, 2\pi)`, radii
           :math:`s\,U[0.6, 1]`; their convex hull (redrawn while its area < :math:`0.2 s^2`)
U          outer width :math:`2s`, depth :math:`2s\,U[0.8, 1.2]`, wall :math:`s\,U[0.25, 0.4]`,
           rotated by :math:`\phi`
L          arms :math:`2s\,U[0.8, 1.2]` and :math:`2s\,U[0.8, 1.2]`, wall :math:`s\,U[0.3, 0.5]`,
           rotated by :math:`\phi`
star       :math:`k \sim U\{5..8\}` spikes of radius :math:`s`,
           inner radius :math:`s\,U[0.35, 0.6]`,
           rotated by :math:`\phi`
=========  =====================================================================================
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import shapely

from tunnelqp.obstacles import Circle, Ellipse, Motion, Obstacle, Polygon

__all__ = ["DECIMALS", "SHAPES", "random_shape", "rectangle", "rounded"]

#: Decimals kept in generated coordinates (1 mm).
DECIMALS = 3


def rounded(x: Any) -> Any:
    """Generated numbers rounded to :data:`DECIMALS` decimals (a float for a scalar)."""
    out = np.round(np.asarray(x, dtype=float), DECIMALS)
    return float(out) if out.ndim == 0 else out


def _rot(phi: float) -> np.ndarray:
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s], [s, c]])


def _place(xy: np.ndarray, c: np.ndarray, phi: float) -> np.ndarray:
    """Body-frame vertices (about the origin) rotated by ``phi`` and moved to ``c``, rounded."""
    return rounded(np.asarray(xy, dtype=float) @ _rot(phi).T + c)


def _polygon(xy: np.ndarray, c: np.ndarray, motion: Motion | None, name: str) -> Polygon:
    """A polygon whose reference point (rotation centre, tracked by the motion) is ``c``."""
    return Polygon(xy, motion, name, reference=rounded(c))


def _circle(rng: np.random.Generator, c: np.ndarray, s: float, motion: Motion | None,
            name: str) -> Obstacle:
    return Circle(rounded(c), float(rounded(s)), motion, name)


def _ellipse(rng: np.random.Generator, c: np.ndarray, s: float, motion: Motion | None,
             name: str) -> Obstacle:
    b = s * rng.uniform(0.3, 1.0)
    angle = rng.uniform(0.0, math.pi)
    return Ellipse(rounded(c), rounded(np.array([s, b])), float(rounded(angle)), motion, name)


def _convex(rng: np.random.Generator, c: np.ndarray, s: float, motion: Motion | None,
            name: str) -> Obstacle:
    while True:
        k = int(rng.integers(3, 9))
        ang = np.sort(rng.uniform(0.0, 2.0 * math.pi, k))
        rad = s * rng.uniform(0.6, 1.0, k)
        xy = rounded(c + np.column_stack([rad * np.cos(ang), rad * np.sin(ang)]))
        hull = shapely.convex_hull(shapely.multipoints(xy))
        if isinstance(hull, shapely.Polygon) and hull.area >= 0.2 * s * s:
            return _polygon(np.asarray(hull.exterior.coords)[:-1], c, motion, name)


def _u_shape(rng: np.random.Generator, c: np.ndarray, s: float, motion: Motion | None,
             name: str) -> Obstacle:
    w = s
    h = s * rng.uniform(0.8, 1.2)
    t = s * rng.uniform(0.25, 0.4)
    xy = np.array([[-w, -h], [w, -h], [w, h], [w - t, h], [w - t, -h + t], [-w + t, -h + t],
                   [-w + t, h], [-w, h]])
    return _polygon(_place(xy, c, rng.uniform(0.0, 2.0 * math.pi)), c, motion, name)


def _l_shape(rng: np.random.Generator, c: np.ndarray, s: float, motion: Motion | None,
             name: str) -> Obstacle:
    a = 2.0 * s * rng.uniform(0.8, 1.2)
    b = 2.0 * s * rng.uniform(0.8, 1.2)
    t = s * rng.uniform(0.3, 0.5)
    xy = np.array([[0, 0], [a, 0], [a, t], [t, t], [t, b], [0, b]]) - np.array([a, b]) / 3.0
    return _polygon(_place(xy, c, rng.uniform(0.0, 2.0 * math.pi)), c, motion, name)


def _star(rng: np.random.Generator, c: np.ndarray, s: float, motion: Motion | None,
          name: str) -> Obstacle:
    k = int(rng.integers(5, 9))
    inner = s * rng.uniform(0.35, 0.6)
    ang = np.arange(2 * k) * math.pi / k
    rad = np.where(np.arange(2 * k) % 2 == 0, s, inner)
    xy = np.column_stack([rad * np.cos(ang), rad * np.sin(ang)])
    return _polygon(_place(xy, c, rng.uniform(0.0, 2.0 * math.pi)), c, motion, name)


_Gen = Callable[[np.random.Generator, np.ndarray, float, "Motion | None", str], Obstacle]

#: Shape kinds and their generators, in the order ``random_shape`` draws from.
SHAPES: dict[str, _Gen] = {
    "circle": _circle,
    "ellipse": _ellipse,
    "convex": _convex,
    "u": _u_shape,
    "l": _l_shape,
    "star": _star,
}


def random_shape(rng: np.random.Generator, kinds: tuple[str, ...], c: np.ndarray, s: float,
                 motion: Motion | None, name: str) -> Obstacle:
    """One obstacle of a kind drawn uniformly from ``kinds`` (names of :data:`SHAPES`)."""
    kind = kinds[int(rng.integers(len(kinds)))]
    return SHAPES[kind](rng, np.asarray(c, dtype=float), float(s), motion, name)


def rectangle(a: np.ndarray, b: np.ndarray, thickness: float, name: str,
              motion: Motion | None = None) -> Polygon:
    """A wall: the rectangle of width ``thickness`` centred on the segment ``[a, b]``."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    d = (b - a) / np.linalg.norm(b - a)
    n = np.array([-d[1], d[0]]) * (0.5 * thickness)
    return Polygon(rounded(np.array([a - n, b - n, b + n, a + n])), motion, name)

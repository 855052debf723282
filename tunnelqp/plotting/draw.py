"""Drawing primitives shared by the figures and the animation.

Regions from shapely geometries, the robot triangle, the tunnel boundary, the initial reference
set, the guiding-field quiver, and the small accessors that read positions, headings, obstacles
and step infos from a scenario and a result.  Internal to :mod:`tunnelqp.plotting`; the public
ones (``tunnel_boundary``, ``initial_reference_set``) are re-exported there.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import shapely
from matplotlib.axes import Axes
from matplotlib.patches import PathPatch
from matplotlib.patches import Polygon as PolygonPatch
from matplotlib.path import Path as MplPath

from tunnelqp.params import ControllerParams
from tunnelqp.plotting.style import COLORS


def geometry_path(geom) -> MplPath | None:
    """One compound matplotlib path (exteriors and holes) for a (Multi)Polygon.

    Rings are oriented (exteriors counter-clockwise, holes clockwise) so that matplotlib's
    nonzero fill rule leaves the holes empty.  Vectorised: all rings are extracted with
    ``shapely.get_rings`` and their coordinates in one ``get_coordinates`` call; the path
    codes are built with numpy.
    """
    if geom is None or shapely.is_empty(geom):
        return None
    parts = shapely.get_parts(np.asarray([geom], dtype=object))
    parts = parts[shapely.get_type_id(parts) == shapely.GeometryType.POLYGON]
    if parts.size == 0:
        return None
    # matplotlib fills with the nonzero winding rule: exteriors CCW, holes CW
    rings = shapely.get_rings(shapely.orient_polygons(parts, exterior_cw=False))
    coords, index = shapely.get_coordinates(rings, return_index=True)
    if coords.shape[0] == 0:
        return None
    codes = np.full(coords.shape[0], MplPath.LINETO, dtype=np.uint8)
    start = np.r_[True, index[1:] != index[:-1]]
    end = np.r_[index[1:] != index[:-1], True]
    codes[start] = MplPath.MOVETO
    codes[end] = MplPath.CLOSEPOLY
    return MplPath(coords, codes)


def add_regions(ax: Axes, geoms, gid: str, **style) -> list[PathPatch]:
    """Add one PathPatch per geometry (so patch count == number of obstacles)."""
    patches = []
    for geom in geoms:
        path = geometry_path(geom)
        if path is None:
            continue
        patch = PathPatch(path, **style)
        patch.set_gid(gid)
        # add_artist, not add_patch: the limits are set explicitly, and add_patch's per-vertex
        # data-limit update dominates the frame time of animations
        ax.add_artist(patch)
        patches.append(patch)
    return patches


def _as_polygon(obj) -> Any:
    """A shapely geometry from a geometry, WKT string, or object with a polygon view."""
    if isinstance(obj, shapely.Geometry):
        return obj
    if isinstance(obj, str):
        return shapely.from_wkt(obj)
    for name in ("polygon", "geometry", "shape"):
        view = getattr(obj, name, None)
        if callable(view):
            view = view()
        if isinstance(view, shapely.Geometry):
            return view
    raise TypeError(f"cannot draw obstacle of type {type(obj).__name__}: no shapely polygon view")


def positions(robot, states: np.ndarray) -> np.ndarray:
    """Positions p = h(x) = H x for an (n, nx) array of states (one matrix product)."""
    states = np.atleast_2d(np.asarray(states, dtype=float))
    if states.shape[0] == 0:
        return np.zeros((0, 2))
    H = getattr(robot, "H", None)
    if H is not None:
        return states @ np.asarray(H, dtype=float).T
    if robot is None or not hasattr(robot, "h"):
        return states[:, :2]
    return np.array([robot.h(x) for x in states], dtype=float).reshape(-1, 2)


def heading(robot, x: np.ndarray, fallback: float = math.pi / 2) -> float:
    """Heading angle of state x; ``fallback`` for robots without one (omnidirectional)."""
    if robot is not None and hasattr(robot, "heading"):
        th = robot.heading(x)
        return float(th) if th is not None else fallback
    return float(x[2]) if x.shape[0] > 2 else fallback


def nearest_index(times, t: float) -> int:
    times = np.asarray(times, dtype=float)
    if times.size == 0:
        raise ValueError("the result has no time steps")
    return int(np.argmin(np.abs(times - t)))


def step_infos(result) -> list:
    infos = getattr(result, "step_infos", None)
    return list(infos) if infos else []


def info_at(result, t: float):
    """The StepInfo of ``result`` nearest time ``t``."""
    infos = step_infos(result)
    if not infos:
        raise ValueError(
            "the result carries no StepInfo objects; run simulate(..., keep_infos=True)"
        )
    k = nearest_index([i.t for i in infos], t)
    return infos[k]


def obstacles_at(scenario, t: float, result=None) -> list:
    """The (undilated) obstacle geometries at time t.

    Obstacles that would overlap the robot hold still (Assumption 2), so an obstacle's pose
    follows its own clock, not the global time.  In order of preference: the polygons the
    simulator recorded (``result.obstacles_wkt``), the scenario's obstacles at their recorded
    clocks (``result.clocks``), the scenario's obstacles at ``t``.
    """
    if result is not None:
        wkt = getattr(result, "obstacles_wkt", None)
        if wkt:
            k = min(nearest_index(result.times, t), len(wkt) - 1)
            return list(shapely.from_wkt(np.asarray(wkt[k], dtype=object)))
    if scenario is None:
        return []
    clocks = getattr(result, "clocks", None) if result is not None else None
    if clocks is not None and np.shape(clocks)[-1] == len(scenario.obstacles) and len(clocks):
        tau = np.asarray(clocks, dtype=float)[min(nearest_index(result.times, t),
                                                  len(clocks) - 1)]
        return [_as_polygon(o.at(float(tj))) for o, tj in zip(scenario.obstacles, tau,
                                                               strict=True)]
    return [_as_polygon(o.at(t)) for o in scenario.obstacles]


def bounds(scenario, *extra: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    b = getattr(scenario, "bounds", None) if scenario is not None else None
    if b is not None:
        b = np.asarray(b, dtype=float)
        return b[0], b[1]
    pts = [np.atleast_2d(e) for e in extra if e is not None and np.size(e)]
    if not pts:
        return np.array([-1.0, -1.0]), np.array([1.0, 1.0])
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.1 * max(float(np.max(hi - lo)), 1.0)
    return lo - pad, hi + pad


def robot_radius(robot) -> float:
    r = getattr(robot, "radius", None)
    return float(r) if r is not None and r > 0 else 0.25


def draw_robot(ax: Axes, p: np.ndarray, theta: float, size: float, **style) -> PolygonPatch:
    """Yellow triangle with its tip along the heading; ``size`` is the robot radius."""
    c, s = math.cos(theta), math.sin(theta)
    rot = np.array([[c, -s], [s, c]])
    local = size * np.array([[1.4, 0.0], [-0.8, 0.8], [-0.8, -0.8]])
    tri = PolygonPatch(
        p + local @ rot.T,
        closed=True,
        facecolor=style.pop("facecolor", COLORS["robot"]),
        edgecolor=style.pop("edgecolor", "k"),
        lw=style.pop("lw", 1.0),
        zorder=style.pop("zorder", 6),
        **style,
    )
    tri.set_gid("robot")
    ax.add_patch(tri)
    return tri


def tunnel_boundary(poly, N: float, e_max: float, *, per_unit: int = 20) -> Any:
    r"""Boundary of the tunnel region :math:`\mathcal{P} \oplus \mathcal{E}`.

    The tunnel is the union of the balls :math:`B(\hat r(s), e_{max})`, :math:`s \in [0, N]`,
    i.e. the Minkowski sum of the curve :math:`\hat r([0, N])` with :math:`B(0, e_{max})`.
    It is computed as the shapely buffer of the polyline through :math:`\hat r` on a fine grid
    (``per_unit`` points per unit of s).

    Returns
    -------
    shapely geometry
        The boundary (LineString or MultiLineString); empty when ``e_max <= 0``.
    """
    if not np.isfinite(e_max) or e_max <= 0:
        return shapely.LineString()
    s = np.linspace(0.0, float(N), max(2, math.ceil(per_unit * N) + 1))
    pts = np.asarray(poly(s), dtype=float).reshape(-1, 2)
    line = shapely.LineString(pts) if np.ptp(pts, axis=0).max() > 1e-12 else shapely.Point(pts[0])
    return shapely.buffer(line, float(e_max), quad_segs=16).boundary


def lines_xy(geom) -> np.ndarray:
    """Coordinates of all parts of a (multi)line geometry, NaN-separated for one Line2D."""
    parts = shapely.get_parts(np.asarray([geom], dtype=object))
    if parts.size == 0:
        return np.zeros((0, 2))
    coords, index = shapely.get_coordinates(parts, return_index=True)
    if coords.shape[0] == 0:
        return np.zeros((0, 2))
    breaks = np.flatnonzero(index[1:] != index[:-1]) + 1
    return np.insert(coords, breaks, np.nan, axis=0)


#: Default radius of the initial reference set as a fraction of rho: the controller's
#: ``ControllerParams.p0_fraction`` (our design change; the paper uses the whole ball, 1).
P0_FRACTION = ControllerParams().p0_fraction


def initial_reference_set(p, rho: float, dilated, fraction: float = P0_FRACTION) -> Any:
    r"""The initial reference set :math:`\mathcal{P}^0 = B(p, f\rho) \cap \mathcal{F}^\rho`.

    :math:`\mathcal{F}^\rho` is the plane minus the rho-dilated obstacles ``dilated``
    (:math:`\mathcal{O}^\rho`, as in ``StarWorld.dilated``); :math:`f` is ``fraction``
    (``ControllerParams.p0_fraction``, 0.9 by default; 1 in the paper).
    """
    if not 0.0 < fraction <= 1.0:
        raise ValueError(f"fraction must lie in (0, 1], got {fraction!r}")
    ball = shapely.Point(np.asarray(p, dtype=float)).buffer(float(fraction * rho), quad_segs=16)
    dil = np.asarray(list(dilated), dtype=object)
    if dil.size == 0:
        return ball
    return shapely.difference(ball, shapely.union_all(dil))


def field_arrows(ax: Axes, world, lo, hi, n: int = 22, *, crep: float = 1.0,
                  reactivity: float = 1.0) -> Any:
    r"""Quiver of the normalised guiding field :math:`\bar\eta` towards ``world.rg`` on an
    n-column grid over the bounds, omitting grid points inside the star obstacles."""
    from tunnelqp.field import field  # lazy: only when asked for

    xs = np.linspace(lo[0], hi[0], n)
    ys = np.linspace(lo[1], hi[1], max(2, round(n * (hi[1] - lo[1]) / (hi[0] - lo[0]))))
    X, Y = np.meshgrid(xs, ys)
    pts = np.c_[X.ravel(), Y.ravel()]
    polys = world.polygons
    if len(polys):
        inside = shapely.contains_xy(shapely.union_all(polys), pts[:, 0], pts[:, 1])
        pts = pts[~inside]
    if pts.shape[0] == 0:
        return None
    vec = np.asarray(field(world, pts, world.rg, crep=crep, reactivity=reactivity),
                     dtype=float).reshape(-1, 2)
    norm = np.linalg.norm(vec, axis=1)
    ok = norm > 1e-12
    vec = vec[ok] / norm[ok, None]
    pts = pts[ok]
    step = min(xs[1] - xs[0], ys[1] - ys[0])
    q = ax.quiver(
        pts[:, 0], pts[:, 1], vec[:, 0], vec[:, 1], color=COLORS["field"],
        angles="xy", scale_units="xy", scale=1.0 / (0.6 * step), width=0.0025, zorder=2.5,
    )
    q.set_gid("field")
    return q


def field_params(scenario) -> dict[str, float]:
    try:
        params = scenario.controller_params()
        return {"crep": float(params.crep), "reactivity": float(params.reactivity)}
    except AttributeError:
        return {}


"""Figures and animations in the paper's visual language.

The colour code follows the captions of the paper's Fig. 3 and Fig. 4:

- obstacles O at time t: grey regions;
- rho-dilated obstacles O^rho: yellow regions;
- star world O*: red regions, reference points x_r as red dots;
- reference path P: green line;
- tunnel boundary of P (+) E, E = B(0, e_max): dashed red line;
- predicted trajectory h(x_i), i = 0..N: dotted black line;
- last reference point r̂(s_N): blue cross;
- robot: yellow triangle pointing along the heading;
- travelled path: solid black line (dashed in the Fig. 3 panels, as in the paper);
- goal p_g: black star; start: open square; a collision (simulator): red cross;
- guiding vector field: blue arrows;
- initial reference set P0 = B(p, f rho) ∩ F^rho (f = ``p0_fraction``, our design change): green.

Every artist carries a ``gid`` (``"obstacle"``, ``"dilated"``, ``"star"``, ``"reference_point"``,
``"path"``, ``"tunnel"``, ``"prediction"``, ``"last_reference"``, ``"robot"``, ``"travelled"``,
``"goal"``, ``"start"``, ``"collision"``, ``"field"``, ``"P0"``) so that figures can be
inspected programmatically, and the legends are built from them (:func:`add_legend`: one entry
per kind of artist present, in the colours above).

Type is legible at the saved resolution: tick labels :data:`FONT_SIZE` = 9 pt, axis labels and
titles 10 pt (at 80 dpi, 10 and 11 px); axes are in metres (``x [m]``, ``y [m]``).

matplotlib is imported here, but no backend is forced: notebooks keep theirs, scripts and tests
select ``Agg`` themselves.  No other tunnelqp module imports this one (except the CLI).
"""

from __future__ import annotations

import math
import shutil
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import shapely
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, PathPatch
from matplotlib.patches import Polygon as PolygonPatch
from matplotlib.path import Path as MplPath

from tunnelqp.errors import TunnelQPError
from tunnelqp.params import ControllerParams

__all__ = [
    "COLORS",
    "FONT_SIZE",
    "add_legend",
    "animate",
    "initial_reference_set",
    "plot_comparison",
    "plot_controls",
    "plot_snapshots",
    "plot_step",
    "plot_trajectory",
    "plot_workspace_cases",
    "save_figure",
    "save_run_figures",
    "tunnel_boundary",
]

#: The paper's colour code (see the module docstring).
COLORS: dict[str, Any] = {
    "obstacle": "0.45",
    "dilated": "#f2c94c",
    "star": "#e03c31",
    "path": "#1b9e3e",
    "tunnel": "#e03c31",
    "last_reference": "#1f4fd8",
    "robot": "#ffd400",
    "field": "#1f4fd8",
    "P0": "#3cb44b",
}

#: Tick-label and legend size [pt]; axis labels and titles are one point larger.
FONT_SIZE = 9

#: Legend entry per artist gid, in legend order: label and the proxy artist's style.
_LEGEND: tuple[tuple[str, str, dict[str, Any]], ...] = (
    ("obstacle", r"obstacles $\mathcal{O}$", {"patch": {"facecolor": COLORS["obstacle"],
                                                          "edgecolor": "0.25"}}),
    ("obstacle_start", r"obstacles at $t = 0$", {"patch": {"facecolor": "none",
                                                           "edgecolor": "0.45", "ls": "--"}}),
    ("dilated", r"$\rho$-dilated $\mathcal{O}^\rho$", {"patch": {"facecolor": COLORS["dilated"]}}),
    ("star", r"star world $\mathcal{O}^\star$", {"patch": {"facecolor": COLORS["star"],
                                                             "alpha": 0.55}}),
    ("reference_point", "reference points", {"line": {"marker": ".", "color": COLORS["star"],
                                                      "ls": "none", "ms": 6}}),
    ("field", "guiding field", {"line": {"marker": r"$\rightarrow$", "color": COLORS["field"],
                                         "ls": "none", "ms": 10}}),
    ("P0", r"initial reference set $\mathcal{P}^0$", {"patch": {"facecolor": COLORS["P0"],
                                                                 "edgecolor": "k"}}),
    ("path", "reference path", {"line": {"color": COLORS["path"], "lw": 1.6}}),
    ("tunnel", "tunnel boundary", {"line": {"color": COLORS["tunnel"], "ls": "--", "lw": 1.0}}),
    ("prediction", "MPC prediction", {"line": {"color": "k", "ls": ":", "lw": 1.6}}),
    ("last_reference", r"last reference $\hat r(s_N)$",
     {"line": {"marker": "x", "color": COLORS["last_reference"], "ls": "none", "ms": 8,
               "mew": 2}}),
    ("travelled", "travelled path", {"line": {"color": "k", "lw": 1.4}}),
    ("robot", "robot", {"line": {"marker": ">", "mfc": COLORS["robot"], "mec": "k",
                                 "ls": "none", "ms": 9}}),
    ("start", "start", {"line": {"marker": "s", "mfc": "none", "mec": "k", "ls": "none",
                                 "ms": 7}}),
    ("goal", "goal", {"line": {"marker": "*", "color": "k", "ls": "none", "ms": 11}}),
    ("collision", "collision", {"line": {"marker": "x", "color": "#d00000", "ls": "none",
                                         "ms": 9, "mew": 2.5}}),
)

#: Names of the paper's four static variants (Fig. 3 a-d) and their panel titles.
STATIC_CASES: tuple[tuple[str, str], ...] = (
    ("static_rho", r"(a) initial reference set $\mathcal{P}^0$"),
    ("static_hull", "(b) cluster extended by the convex hull"),
    ("static_external", "(c) hull would meet an external obstacle"),
    ("static_goal", "(d) cluster adjusted to exclude the goal"),
)


# --------------------------------------------------------------------------------------------
# small helpers
# --------------------------------------------------------------------------------------------


def _geometry_path(geom) -> MplPath | None:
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


def _add_regions(ax: Axes, geoms, gid: str, **style) -> list[PathPatch]:
    """Add one PathPatch per geometry (so patch count == number of obstacles)."""
    patches = []
    for geom in geoms:
        path = _geometry_path(geom)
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


def _positions(robot, states: np.ndarray) -> np.ndarray:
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


def _heading(robot, x: np.ndarray, fallback: float = math.pi / 2) -> float:
    """Heading angle of state x; ``fallback`` for robots without one (omnidirectional)."""
    if robot is not None and hasattr(robot, "heading"):
        th = robot.heading(x)
        return float(th) if th is not None else fallback
    return float(x[2]) if x.shape[0] > 2 else fallback


def _nearest_index(times, t: float) -> int:
    times = np.asarray(times, dtype=float)
    if times.size == 0:
        raise ValueError("the result has no time steps")
    return int(np.argmin(np.abs(times - t)))


def _step_infos(result) -> list:
    infos = getattr(result, "step_infos", None)
    return list(infos) if infos else []


def _info_at(result, t: float):
    """The StepInfo of ``result`` nearest time ``t``."""
    infos = _step_infos(result)
    if not infos:
        raise ValueError(
            "the result carries no StepInfo objects; run simulate(..., keep_infos=True)"
        )
    k = _nearest_index([i.t for i in infos], t)
    return infos[k]


def _obstacles_at(scenario, t: float, result=None) -> list:
    """The (undilated) obstacle geometries at time t.

    Obstacles that would overlap the robot hold still (Assumption 2), so an obstacle's pose
    follows its own clock, not the global time.  In order of preference: the polygons the
    simulator recorded (``result.obstacles_wkt``), the scenario's obstacles at their recorded
    clocks (``result.clocks``), the scenario's obstacles at ``t``.
    """
    if result is not None:
        wkt = getattr(result, "obstacles_wkt", None)
        if wkt:
            k = min(_nearest_index(result.times, t), len(wkt) - 1)
            return list(shapely.from_wkt(np.asarray(wkt[k], dtype=object)))
    if scenario is None:
        return []
    clocks = getattr(result, "clocks", None) if result is not None else None
    if clocks is not None and np.shape(clocks)[-1] == len(scenario.obstacles) and len(clocks):
        tau = np.asarray(clocks, dtype=float)[min(_nearest_index(result.times, t),
                                                  len(clocks) - 1)]
        return [_as_polygon(o.at(float(tj))) for o, tj in zip(scenario.obstacles, tau,
                                                               strict=True)]
    return [_as_polygon(o.at(t)) for o in scenario.obstacles]


def _bounds(scenario, *extra: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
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


def _robot_radius(robot) -> float:
    r = getattr(robot, "radius", None)
    return float(r) if r is not None and r > 0 else 0.25


def _style_axes(ax: Axes) -> None:
    """Axes in metres with legible type (module docstring)."""
    ax.set_xlabel("x [m]", fontsize=FONT_SIZE + 1)
    ax.set_ylabel("y [m]", fontsize=FONT_SIZE + 1)
    ax.tick_params(labelsize=FONT_SIZE)
    ax.title.set_fontsize(FONT_SIZE + 1)


def _legend_handles(axes: Sequence[Axes]) -> tuple[list[Any], list[str]]:
    artists: dict[str, Any] = {}
    for ax in axes:
        for a in (*ax.patches, *ax.lines, *ax.collections, *ax.artists):
            gid = a.get_gid()
            if gid is not None and gid not in artists:
                artists[gid] = a
    handles, labels = [], []
    for gid, label, style in _LEGEND:
        if gid not in artists:
            continue
        if "patch" in style:
            handles.append(Patch(**style["patch"]))
        else:
            kw = dict(style["line"])
            if gid == "travelled":  # solid, or dashed as in the Fig. 3 panels
                kw["ls"] = artists[gid].get_linestyle()
            handles.append(Line2D([], [], **kw))
        labels.append(label)
    return handles, labels


def add_legend(target: Axes | Figure, axes: Sequence[Axes] | None = None, **kw: Any) -> Any:
    """A legend of the paper's colours: one entry per kind of artist drawn in ``axes``.

    Parameters
    ----------
    target : Axes or Figure
        Where the legend goes: beside an Axes (outside its right edge), or below a Figure's
        panels (``loc="outside lower center"``; the figure needs the constrained layout).
    axes : sequence of Axes, optional
        Axes whose artists (by ``gid``) are listed; default ``target`` or all its axes.
    **kw
        Passed to ``legend``.

    Returns
    -------
    matplotlib Legend or None
        None when nothing with a known gid is drawn.
    """
    if axes is None:
        axes = target.axes if isinstance(target, Figure) else [target]
    handles, labels = _legend_handles(list(axes))
    if not handles:
        return None
    opts: dict[str, Any] = {"fontsize": FONT_SIZE, "frameon": False}
    if isinstance(target, Figure):
        opts.update(loc="outside lower center", ncol=min(len(handles), 6))
    else:
        opts.update(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    opts.update(kw)
    return target.legend(handles, labels, **opts)


def _draw_robot(ax: Axes, p: np.ndarray, theta: float, size: float, **style) -> PolygonPatch:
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


def _lines_xy(geom) -> np.ndarray:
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


def _field_arrows(ax: Axes, world, lo, hi, n: int = 22, *, crep: float = 1.0,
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


def _field_params(scenario) -> dict[str, float]:
    try:
        params = scenario.controller_params()
        return {"crep": float(params.crep), "reactivity": float(params.reactivity)}
    except AttributeError:
        return {}


# --------------------------------------------------------------------------------------------
# public figures
# --------------------------------------------------------------------------------------------


def plot_step(
    scenario,
    info,
    ax: Axes | None = None,
    *,
    result=None,
    show_field: bool = False,
    show_dilated: bool = True,
    show_title: bool = True,
    legend: bool | None = None,
) -> Axes:
    r"""Draw one controller step like the paper's Fig. 4.

    Parameters
    ----------
    scenario : tunnelqp.scenarios.Scenario
        Gives the obstacles (``obstacles[i].at(t)``), the robot (``h``, ``heading``, radius),
        the goal and the plot ``bounds``.
    info : tunnelqp.controller.StepInfo
        The step to draw: its star world (``world.obstacles``, ``world.dilated``), reference
        path (``path.samples``, ``path.poly``, ``path.e_max``, ``path.N``) and MPC solution
        (``mpc.x_pred``, ``mpc.s_pred``).  Missing parts (a collision fallback) are skipped.
    ax : matplotlib Axes, optional
        Axes to draw into (a new figure otherwise).
    result : tunnelqp.simulation.Result, optional
        Adds the travelled path up to ``info.t`` and uses the simulator's recorded obstacles.
    show_field : bool
        Also draw the guiding vector field (blue arrows) of the star world.
    show_dilated : bool
        Draw :math:`\mathcal{O}^\rho` in yellow.
    legend : bool, optional
        Add a legend beside the axes (default: only when the figure is created here).

    Returns
    -------
    Axes
    """
    if legend is None:
        legend = ax is None
    if ax is None:
        _, ax = plt.subplots(figsize=(7.5, 4.5), layout="constrained")
    robot = getattr(scenario, "robot", None)
    t = float(info.t)
    world, path, mpc = info.world, info.path, info.mpc

    if world is not None:
        _add_regions(
            ax, [o.polygon for o in world.obstacles], "star",
            facecolor=COLORS["star"], edgecolor=COLORS["star"], alpha=0.55, lw=0.8, zorder=1,
        )
        if show_dilated:
            _add_regions(
                ax, world.dilated, "dilated",
                facecolor=COLORS["dilated"], edgecolor="none", alpha=0.9, zorder=1.5,
            )
        xr = world.reference_points
        if len(xr):
            (pts,) = ax.plot(xr[:, 0], xr[:, 1], ".", color=COLORS["star"], ms=4, zorder=5)
            pts.set_gid("reference_point")
    _add_regions(
        ax, _obstacles_at(scenario, t, result), "obstacle",
        facecolor=COLORS["obstacle"], edgecolor="0.25", lw=0.6, zorder=2,
    )
    lo, hi = _bounds(scenario, path.samples if path is not None else None)
    if show_field and world is not None:
        _field_arrows(ax, world, lo, hi, **_field_params(scenario))

    if path is not None:
        (ln,) = ax.plot(path.samples[:, 0], path.samples[:, 1], "-", color=COLORS["path"],
                        lw=1.6, zorder=3)
        ln.set_gid("path")
        e_max = getattr(info, "e_max", math.nan)  # the radius the MPC used
        e_max = e_max if math.isfinite(e_max) else path.e_max
        xy = _lines_xy(tunnel_boundary(path.poly, path.poly.N, e_max))
        if xy.shape[0]:
            (tn,) = ax.plot(xy[:, 0], xy[:, 1], "--", color=COLORS["tunnel"], lw=1.0, zorder=3)
            tn.set_gid("tunnel")

    if result is not None:
        k = _nearest_index(result.times, t)
        trav = _positions(robot, np.asarray(result.states)[: k + 1])
        (tr,) = ax.plot(trav[:, 0], trav[:, 1], "-", color="k", lw=1.4, zorder=4)
        tr.set_gid("travelled")

    x_now = None
    if mpc is not None:
        xp = _positions(robot, mpc.x_pred)
        (pr,) = ax.plot(xp[:, 0], xp[:, 1], ":", color="k", lw=1.6, zorder=5)
        pr.set_gid("prediction")
        if path is not None:
            rN = np.asarray(path.poly(np.array([float(mpc.s_pred[-1])])), dtype=float).reshape(2)
            (lr,) = ax.plot([rN[0]], [rN[1]], "x", color=COLORS["last_reference"], ms=8, mew=2,
                            zorder=6)
            lr.set_gid("last_reference")
        x_now = np.asarray(mpc.x_pred[0], dtype=float)
    elif result is not None:
        x_now = np.asarray(result.states[_nearest_index(result.times, t)], dtype=float)
    if x_now is not None:
        p = _positions(robot, x_now[None, :])[0]
        u = np.asarray(info.u, dtype=float).ravel()
        # robots without a heading (omnidirectional): point along the applied velocity
        along_u = math.atan2(u[1], u[0]) if u.size >= 2 and np.hypot(u[0], u[1]) > 0 else None
        _draw_robot(ax, p, _heading(robot, x_now, along_u if along_u is not None else math.pi / 2),
                    _robot_radius(robot))
    elif info.r0 is not None:  # collision fallback without a state: mark r0
        ax.plot(*np.asarray(info.r0, dtype=float), "s", color=COLORS["robot"], mec="k")

    goal = getattr(scenario, "goal", None)
    if goal is not None:
        (g,) = ax.plot(goal[0], goal[1], "*", color="k", ms=12, zorder=6)
        g.set_gid("goal")

    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    if show_title:
        ax.set_title(f"t = {t:.1f} s")
    _style_axes(ax)
    if legend:
        add_legend(ax)
    return ax


def plot_trajectory(scenario, result, ax: Axes | None = None, *, legend: bool | None = None,
                    title: str | None = None) -> Axes:
    """Overview of a closed-loop run: obstacles at the start (outlined) and at the end (grey),
    the travelled path (solid black), the start (square), the final robot pose, the goal and
    the simulator's collisions (red crosses).

    ``legend`` (default: only when the figure is created here) adds the legend beside the
    axes; ``title`` replaces the default title (scene name and outcome).
    """
    if legend is None:
        legend = ax is None
    if ax is None:
        _, ax = plt.subplots(figsize=(7.5, 4.5), layout="constrained")
    robot = getattr(scenario, "robot", None)
    times = np.asarray(result.times, dtype=float)
    states = np.asarray(result.states, dtype=float)
    pos = _positions(robot, states)
    start = _obstacles_at(scenario, float(times[0]), result)
    end = _obstacles_at(scenario, float(times[-1]), result)
    moving = [not shapely.equals_exact(a, b, 1e-12) for a, b in zip(start, end, strict=False)]
    _add_regions(ax, [g for g, m in zip(start, moving, strict=False) if m], "obstacle_start",
                 facecolor="none", edgecolor="0.45", ls="--", lw=0.8, zorder=1)
    _add_regions(ax, end, "obstacle", facecolor=COLORS["obstacle"], edgecolor="0.25", lw=0.6,
                 zorder=2)
    (tr,) = ax.plot(pos[:, 0], pos[:, 1], "-", color="k", lw=1.5, zorder=4)
    tr.set_gid("travelled")
    (st,) = ax.plot(pos[0, 0], pos[0, 1], "s", color="k", mfc="none", ms=8, zorder=5)
    st.set_gid("start")
    _draw_robot(ax, pos[-1], _heading(robot, states[-1]), _robot_radius(robot))
    collisions = list(getattr(result, "collisions", ()) or ())
    if collisions:
        k = [min(_nearest_index(times, c["time"]), len(pos) - 1) for c in collisions]
        (cx,) = ax.plot(pos[k, 0], pos[k, 1], "x", color="#d00000", ms=9, mew=2.5, zorder=7)
        cx.set_gid("collision")
    goal = getattr(scenario, "goal", None)
    if goal is not None:
        (g,) = ax.plot(goal[0], goal[1], "*", color="k", ms=12, zorder=6)
        g.set_gid("goal")
    lo, hi = _bounds(scenario, pos)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    if title is None:
        name = getattr(scenario, "name", "") or ""
        title = f"{name} {_outcome(result)}".strip()
    ax.set_title(title)
    _style_axes(ax)
    if legend:
        add_legend(ax)
    return ax


def _outcome(result) -> str:
    """'reached at t = 9.2 s' / 'goal not reached', and the number of collisions if any."""
    reached = getattr(result, "reached", None)
    ttg = getattr(result, "time_to_goal", None)
    text = (f"reached at t = {ttg:.1f} s" if reached and ttg is not None
            else "goal not reached" if reached is not None else "")
    n = len(getattr(result, "collisions", ()) or ())
    if n:
        text += f", {n} collision{'s' if n > 1 else ''}"
    return text


def plot_comparison(scenario, results: Mapping[str, Any], *, ncols: int | None = None) -> Figure:
    """Side-by-side trajectories of the same scene, one panel per controller.

    Every panel is :func:`plot_trajectory` on the same axes limits (the scene's bounds), titled
    with the controller's name and outcome; one legend below the panels.

    Parameters
    ----------
    scenario : Scenario
    results : mapping of str to Result
        Controller name -> its run of ``scenario`` (in panel order).
    ncols : int, optional
        Panels per row (default: all in one row up to 4).
    """
    if not results:
        raise ValueError("plot_comparison needs at least one result")
    n = len(results)
    ncols = min(n, 4) if ncols is None else max(1, int(ncols))
    nrows = math.ceil(n / ncols)
    lo, hi = _bounds(scenario)
    aspect = float((hi[1] - lo[1]) / (hi[0] - lo[0]))
    width = 3.8
    fig, axes = plt.subplots(nrows, ncols, figsize=(width * ncols, width * aspect * nrows + 1.3),
                             squeeze=False, sharex=True, sharey=True, layout="constrained")
    for ax, (name, res) in zip(axes.flat, results.items(), strict=False):
        plot_trajectory(scenario, res, ax, legend=False, title=f"{name}: {_outcome(res)}")
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    add_legend(fig, [ax for ax in axes.flat if ax.get_visible()])
    return fig


def plot_snapshots(
    scenario, result, times: Sequence[float] = (0.0, 2.2, 4.2, 11.2), *, show_field: bool = False
) -> Figure:
    """The paper's Fig. 4: :func:`plot_step` at the steps nearest the given times, in a row.

    A panel whose step is not at the asked time says so in its title, e.g.
    ``t = 10.8 s (nearest step to 11.2 s)`` (a run that reached the goal before 11.2 s).
    One legend below the panels.
    """
    times = tuple(float(t) for t in times)
    if not times:
        raise ValueError("times must name at least one snapshot time")
    lo, hi = _bounds(scenario)
    aspect = float((hi[1] - lo[1]) / (hi[0] - lo[0]))
    width = 3.6
    fig, axes = plt.subplots(1, len(times), figsize=(width * len(times), width * aspect + 1.0),
                             squeeze=False, layout="constrained")
    for ax, t in zip(axes[0], times, strict=True):
        info = _info_at(result, t)
        plot_step(scenario, info, ax, result=result, show_field=show_field, legend=False)
        if abs(float(info.t) - t) > 1e-6:
            ax.set_title(f"t = {info.t:.1f} s (nearest step to {t:g} s)",
                         fontsize=FONT_SIZE + 1)
    add_legend(fig)
    return fig


def _input_bounds(robot, nu: int) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper input bounds of a robot model (NaN where unknown)."""
    lo = np.full(nu, np.nan)
    hi = np.full(nu, np.nan)
    if robot is None:
        return lo, hi
    for lo_name, hi_name in (("u_min", "u_max"), ("u_lower", "u_upper"), ("lb", "ub")):
        if hasattr(robot, lo_name) and hasattr(robot, hi_name):
            return (np.asarray(getattr(robot, lo_name), dtype=float).reshape(nu),
                    np.asarray(getattr(robot, hi_name), dtype=float).reshape(nu))
    for name in ("u_bounds", "input_bounds", "bounds"):
        b = getattr(robot, name, None)
        if callable(b):
            b = b()
        if b is not None:
            b = np.asarray(b, dtype=float)
            if b.shape == (2, nu):
                return b[0], b[1]
            if b.shape == (nu, 2):
                return b[:, 0], b[:, 1]
    return lo, hi


_INPUT_LABELS = {
    "v": "$v$ [m/s]",
    "omega": r"$\omega$ [rad/s]",
    "vx": "$v_x$ [m/s]",
    "vy": "$v_y$ [m/s]",
    "delta_dot": r"$\dot\delta$ [rad/s]",
}


def _input_labels(robot, nu: int) -> list[str]:
    names = getattr(robot, "input_names", None) if robot is not None else None
    if names is not None and len(names) == nu:
        return [_INPUT_LABELS.get(str(n), str(n)) for n in names]
    if nu == 2:
        return [_INPUT_LABELS["v"], _INPUT_LABELS["omega"]]
    return [f"$u_{i + 1}$" for i in range(nu)]


def plot_controls(result, robot=None) -> Figure:
    """The paper's Fig. 5: each applied input versus time (zero-order hold), its bounds dashed."""
    inputs = np.atleast_2d(np.asarray(result.inputs, dtype=float))
    if inputs.size == 0:
        raise ValueError("the result has no applied inputs to plot")
    n, nu = inputs.shape
    t = np.asarray(result.times, dtype=float)[:n]
    dt = float(np.median(np.diff(t))) if n > 1 else 0.2
    lo, hi = _input_bounds(robot, nu)
    labels = _input_labels(robot, nu)
    fig, axes = plt.subplots(1, nu, figsize=(4.2 * nu, 3.0), squeeze=False, layout="constrained")
    for i, ax in enumerate(axes[0]):
        (ln,) = ax.step(np.r_[t, t[-1] + dt], np.r_[inputs[:, i], inputs[-1, i]], where="post",
                        color="k", lw=1.3)
        ln.set_gid("input")
        for b in (lo[i], hi[i]):
            if np.isfinite(b):
                bl = ax.axhline(b, color="k", ls="--", lw=0.8)
                bl.set_gid("bound")
        ax.set_xlabel("t [s]", fontsize=FONT_SIZE + 1)
        ax.set_ylabel(labels[i], fontsize=FONT_SIZE + 1)
        ax.tick_params(labelsize=FONT_SIZE)
        ax.set_xlim(t[0], t[-1] + dt)
        ax.grid(alpha=0.3)
    axes[0, 0].legend([Line2D([], [], color="k", lw=1.3), Line2D([], [], color="k", ls="--",
                                                                 lw=0.8)],
                      ["applied input", "input bounds"], fontsize=FONT_SIZE, loc="best")
    return fig


def _load_case(name: str):
    from tunnelqp.scenarios import load_scenario

    return load_scenario(name)


def _run(scenario, duration: float | None = None):
    from tunnelqp.controller import TunnelController
    from tunnelqp.simulation import simulate

    ctrl = TunnelController(scenario.robot, scenario.controller_params())
    return simulate(scenario, ctrl, keep_infos=True, duration=duration)


def _dilated_obstacles(scenario, t: float) -> list:
    a = _robot_radius(getattr(scenario, "robot", None))
    return [o.dilate(a).at(t) for o in scenario.obstacles]


def plot_workspace_cases(
    cases: Sequence[Any] | None = None,
    results: Sequence[Any] | None = None,
    *,
    extra_position: Sequence[float] | None = None,
    show_field: bool = True,
    duration: float | None = None,
) -> Figure:
    r"""The paper's Fig. 3: the workspace modification on four static scenes.

    Each panel shows :math:`\mathcal{O}` (grey), :math:`\mathcal{O}^\rho` (yellow),
    :math:`\mathcal{O}^\star` (red) of the first control step, the guiding field (blue arrows),
    the reference path from :math:`r^0` (green), the closed-loop robot path (dashed black) from
    the start (square) to the goal (star).  Panel (a) also shows the initial reference set
    :math:`\mathcal{P}^0 = B(p, f\rho) \cap \mathcal{F}^\rho` (green; f = the scene's
    ``p0_fraction``, our design change) for the start position and for ``extra_position`` (default:
    a point whose P0 is of the other kind, see ``_default_extra_position``).

    Parameters
    ----------
    cases : sequence of Scenario or scenario names, optional
        Four scenes; default the built-in ``static_rho``, ``static_hull``, ``static_external``,
        ``static_goal``.
    results : sequence of Result, optional
        Closed-loop runs of the cases (with ``step_infos``); run here when omitted.
    extra_position : (x, y), optional
        Second robot position of panel (a).
    show_field : bool
        Draw the guiding field arrows.
    duration : float, optional
        Time limit of the closed-loop runs done here (default: each scenario's own).
    """
    from tunnelqp.controller import TunnelController

    if cases is None:
        cases = [name for name, _ in STATIC_CASES]
    scenarios = [_load_case(c) if isinstance(c, str) else c for c in cases]
    titles = [t for _, t in STATIC_CASES] if len(scenarios) == 4 else [
        getattr(s, "name", "") for s in scenarios]
    if results is None:
        results = [_run(s, duration) for s in scenarios]
    if len(results) != len(scenarios):
        raise ValueError(f"got {len(results)} results for {len(scenarios)} cases")
    ncol = 2 if len(scenarios) > 1 else 1
    nrow = math.ceil(len(scenarios) / ncol)
    lo, hi = _bounds(scenarios[0])
    aspect = float((hi[1] - lo[1]) / (hi[0] - lo[0]))
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.6 * ncol, 4.6 * aspect * nrow + 1.2),
                             squeeze=False, layout="constrained")
    for k, (sc, res, ax) in enumerate(zip(scenarios, results, axes.flat, strict=False)):
        info = _step_infos(res)[0]
        plot_step(sc, info, ax, show_field=show_field, show_title=False, legend=False)
        # the closed-loop path replaces the prediction of the snapshot view
        for line in list(ax.lines):
            if line.get_gid() in ("prediction", "last_reference"):
                line.remove()
        for patch in list(ax.patches):
            if patch.get_gid() == "robot":
                patch.remove()
        for coll in list(ax.lines):
            if coll.get_gid() == "tunnel":
                coll.remove()
        pos = _positions(sc.robot, np.asarray(res.states))
        (cl,) = ax.plot(pos[:, 0], pos[:, 1], "--", color="k", lw=1.3, zorder=4)
        cl.set_gid("travelled")
        (st,) = ax.plot(pos[0, 0], pos[0, 1], "s", color="k", mfc="none", ms=7, zorder=6)
        st.set_gid("start")
        if k == 0:
            p0 = [pos[0]]
            if extra_position is not None:
                p0.append(np.asarray(extra_position, dtype=float))
            else:
                p0.append(_default_extra_position(sc))
            for p in p0:
                ctrl = TunnelController(sc.robot, sc.controller_params())
                x = np.array(sc.x0, dtype=float)
                x = _state_at(sc.robot, x, p)
                _, inf = ctrl.step(x, _dilated_obstacles(sc, 0.0), sc.goal, 0.0)
                if inf.world is None:
                    continue
                P0 = initial_reference_set(p, inf.rho, inf.world.dilated,
                                           fraction=sc.controller_params().p0_fraction)
                _add_regions(ax, [P0], "P0",
                             facecolor=COLORS["P0"], edgecolor="k", lw=0.5, alpha=0.9, zorder=5)
                ax.plot(p[0], p[1], "s", color="k", mfc="none", ms=5, zorder=6)
        ax.set_title(titles[k], fontsize=FONT_SIZE + 1)
    for ax in list(axes.flat)[len(scenarios):]:
        ax.set_visible(False)
    add_legend(fig, [ax for ax in axes.flat if ax.get_visible()])
    return fig


def _state_at(robot, x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The state ``x`` moved to position ``p`` (same heading)."""
    if hasattr(robot, "initial_state"):
        return np.asarray(robot.initial_state(p, _heading(robot, x)), dtype=float)
    H = getattr(robot, "H", None)
    if H is None:  # a duck-typed robot without a selector: the position comes first
        H = np.eye(2, x.size)
    H = np.asarray(H, dtype=float)  # h(x) = Hx: move only the position components
    return x + H.T @ (np.asarray(p, dtype=float) - H @ x)


def _default_extra_position(scenario) -> np.ndarray:
    """A second robot position for Fig. 3a whose P0 is of the other kind than the start's.

    P0 = B(p, f rho) minus O^rho is the whole ball when p is at least (1 + f) rho from every
    (robot-radius dilated) obstacle.  If the start is 2.2 rho0 free, the point returned is
    squeezed (distance in (0.1, 0.6) rho0: p itself lies in O^rho, so r0 != p); otherwise it is a
    point with distance >= 2.2 rho0 (the whole ball, for any f <= 1, with a margin for the
    conservative buffer).
    Deterministic: the candidate nearest the start on a 0.1 m grid within 3 m.
    """
    dil = shapely.union_all(np.asarray(_dilated_obstacles(scenario, 0.0), dtype=object))
    rho0 = float(scenario.controller_params().rho0)
    p0 = np.asarray(scenario.robot.h(scenario.x0), dtype=float)
    g = np.arange(-3.0, 3.0 + 1e-9, 0.1)
    cand = p0 + np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    d = shapely.distance(dil, shapely.points(cand))
    inside = shapely.contains_xy(dil, cand[:, 0], cand[:, 1])
    if shapely.distance(dil, shapely.Point(p0)) >= 2.2 * rho0:
        ok = (d > 0.1 * rho0) & (d < 0.6 * rho0) & ~inside
    else:
        ok = (d >= 2.2 * rho0) & ~inside
    if not ok.any():
        return p0
    idx = np.flatnonzero(ok)
    return cand[idx[np.argmin(np.linalg.norm(cand[idx] - p0, axis=1))]]


def save_run_figures(scenario, result, out_dir) -> list[Path]:
    """Write the figures of one run into ``out_dir``: the trajectory overview, the control
    signals and, when the result has StepInfos, the snapshots (the paper's four times for
    ``corridor``, otherwise four evenly spaced times).  Returns the written paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    name = getattr(scenario, "name", None) or "run"
    written = []
    fig, ax = plt.subplots(figsize=(7.5, 4.5), layout="constrained")
    plot_trajectory(scenario, result, ax, legend=True)
    written.append(_save(fig, out / f"{name}_trajectory.png"))
    written.append(_save(plot_controls(result, getattr(scenario, "robot", None)),
                         out / f"{name}_controls.png"))
    infos = _step_infos(result)
    if infos:
        if name == "corridor":
            times = (0.0, 2.2, 4.2, 11.2)
        else:
            times = tuple(np.linspace(infos[0].t, infos[-1].t, 4))
        fig = plot_snapshots(scenario, result, times)
        written.append(_save(fig, out / f"{name}_snapshots.png"))
    return written


def save_figure(fig: Figure, path, *, dpi: int = 90, colors: int = 192) -> Path:
    """Save ``fig`` as a small PNG (palette of at most ``colors`` colours, optimised) and close it.

    Figures in this module use few flat colours, so an adaptive palette keeps them visually
    unchanged at a fraction of the size of an RGBA PNG.  Other suffixes are saved as is.
    """
    import io

    from PIL import Image

    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        if out.suffix.lower() != ".png":
            fig.savefig(out, dpi=dpi)
            return out
        buf = io.BytesIO()
        fig.savefig(buf, dpi=dpi, format="png", facecolor="white")
        buf.seek(0)
        with Image.open(buf) as im:
            rgb = im.convert("RGB")
        rgb.quantize(colors=colors, method=Image.Quantize.FASTOCTREE).save(out, optimize=True)
        return out
    finally:
        plt.close(fig)


def _save(fig: Figure, path: Path, dpi: int = 90) -> Path:
    return save_figure(fig, path, dpi=dpi)


# --------------------------------------------------------------------------------------------
# animation
# --------------------------------------------------------------------------------------------


def animate(
    result,
    path,
    *,
    scenario=None,
    fps: float | None = None,
    dpi: int = 80,
    show_field: bool = False,
) -> Path:
    """Write an animation of a closed-loop run, one frame per control step.

    Frames are drawn with :func:`plot_step` when the result carries StepInfo objects
    (``simulate(..., keep_infos=True)``) and a ``scenario`` is given; otherwise from the states
    and the recorded obstacles (``result.obstacles_wkt``, else ``scenario.obstacles``).

    Parameters
    ----------
    result : tunnelqp.simulation.Result
    path : str or Path
        ``.gif`` (matplotlib's PillowWriter) or ``.mp4`` (FFMpegWriter, needs ffmpeg).
    scenario : Scenario, optional
        Bounds, goal, robot and obstacle models.
    fps : float, optional
        Frames per second; default real time, 1 / dt.
    dpi : int
        Resolution.

    Returns
    -------
    Path
        The written file.

    Raises
    ------
    ValueError
        Unsupported file suffix or a result without steps.
    TunnelQPError
        ``.mp4`` requested but ffmpeg is not installed.
    """
    from matplotlib import animation

    out = Path(path)
    suffix = out.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"animation file must end in .gif or .mp4, got {out.name!r}")
    if suffix == ".mp4":
        if shutil.which("ffmpeg") is None or not animation.FFMpegWriter.isAvailable():
            raise TunnelQPError(
                f"cannot write {out.name}: MP4 needs ffmpeg on PATH (not found); "
                "write a .gif instead or install ffmpeg"
            )
    times = np.asarray(result.times, dtype=float)
    if times.size == 0:
        raise ValueError("the result has no time steps to animate")
    dt = float(np.median(np.diff(times))) if times.size > 1 else 0.2
    fps = float(fps) if fps is not None else 1.0 / dt
    infos = _step_infos(result) if scenario is not None else []
    n_frames = len(infos) if infos else len(np.asarray(result.states))

    robot = getattr(scenario, "robot", None)
    states = np.asarray(result.states, dtype=float)
    pos = _positions(robot, states)
    lo, hi = _bounds(scenario, pos)
    aspect = float((hi[1] - lo[1]) / (hi[0] - lo[0]))
    fig, ax = plt.subplots(figsize=(6.0, 6.0 * aspect + 0.4))
    writer = (animation.PillowWriter(fps=fps) if suffix == ".gif"
              else animation.FFMpegWriter(fps=fps))
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        with writer.saving(fig, str(out), dpi):
            for k in range(n_frames):
                # remove the previous frame's artists but keep the axes (re-creating the ticks
                # after ax.clear() costs more than drawing a frame)
                for artist in list(ax.get_children()):
                    if artist.get_gid() is not None or artist in ax.lines:
                        artist.remove()
                if infos:
                    plot_step(scenario, infos[k], ax, result=result, show_field=show_field)
                else:
                    _draw_state_frame(ax, scenario, result, k, pos, states, lo, hi)
                writer.grab_frame()
    finally:
        plt.close(fig)
    return out


def _draw_state_frame(ax, scenario, result, k, pos, states, lo, hi) -> None:
    robot = getattr(scenario, "robot", None)
    t = float(np.asarray(result.times)[min(k, len(result.times) - 1)])
    _add_regions(ax, _obstacles_at(scenario, t, result), "obstacle",
                 facecolor=COLORS["obstacle"], edgecolor="0.25", lw=0.6, zorder=2)
    (tr,) = ax.plot(pos[: k + 1, 0], pos[: k + 1, 1], "-", color="k", lw=1.4, zorder=4)
    tr.set_gid("travelled")
    _draw_robot(ax, pos[k], _heading(robot, states[k]), _robot_radius(robot))
    goal = getattr(scenario, "goal", None) if scenario is not None else getattr(result, "goal",
                                                                                None)
    if goal is not None:
        ax.plot(goal[0], goal[1], "*", color="k", ms=12, zorder=6)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_title(f"t = {t:.1f} s")
    _style_axes(ax)

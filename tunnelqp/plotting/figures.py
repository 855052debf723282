"""The figures: one step (Fig. 4), a run's trajectory, snapshots, control signals (Fig. 5), the
workspace-modification cases (Fig. 3) and side-by-side comparisons.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import shapely
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from tunnelqp.plotting.draw import (
    add_regions,
    bounds,
    draw_robot,
    field_arrows,
    field_params,
    heading,
    info_at,
    initial_reference_set,
    lines_xy,
    nearest_index,
    obstacles_at,
    positions,
    robot_radius,
    step_infos,
    tunnel_boundary,
)
from tunnelqp.plotting.style import COLORS, FONT_SIZE, add_legend, style_axes

#: Names of the paper's four static variants (Fig. 3 a-d) and their panel titles.
STATIC_CASES: tuple[tuple[str, str], ...] = (
    ("static_rho", r"(a) initial reference set $\mathcal{P}^0$"),
    ("static_hull", "(b) cluster extended by the convex hull"),
    ("static_external", "(c) hull would meet an external obstacle"),
    ("static_goal", "(d) cluster adjusted to exclude the goal"),
)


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
    info : tunnelqp.stepinfo.StepInfo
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
        add_regions(
            ax, [o.polygon for o in world.obstacles], "star",
            facecolor=COLORS["star"], edgecolor=COLORS["star"], alpha=0.55, lw=0.8, zorder=1,
        )
        if show_dilated:
            add_regions(
                ax, world.dilated, "dilated",
                facecolor=COLORS["dilated"], edgecolor="none", alpha=0.9, zorder=1.5,
            )
        xr = world.reference_points
        if len(xr):
            (pts,) = ax.plot(xr[:, 0], xr[:, 1], ".", color=COLORS["star"], ms=4, zorder=5)
            pts.set_gid("reference_point")
    add_regions(
        ax, obstacles_at(scenario, t, result), "obstacle",
        facecolor=COLORS["obstacle"], edgecolor="0.25", lw=0.6, zorder=2,
    )
    lo, hi = bounds(scenario, path.samples if path is not None else None)
    if show_field and world is not None:
        field_arrows(ax, world, lo, hi, **field_params(scenario))

    if path is not None:
        (ln,) = ax.plot(path.samples[:, 0], path.samples[:, 1], "-", color=COLORS["path"],
                        lw=1.6, zorder=3)
        ln.set_gid("path")
        e_max = getattr(info, "e_max", math.nan)  # the radius the MPC used
        e_max = e_max if math.isfinite(e_max) else path.e_max
        xy = lines_xy(tunnel_boundary(path.poly, path.poly.N, e_max))
        if xy.shape[0]:
            (tn,) = ax.plot(xy[:, 0], xy[:, 1], "--", color=COLORS["tunnel"], lw=1.0, zorder=3)
            tn.set_gid("tunnel")

    if result is not None:
        k = nearest_index(result.times, t)
        trav = positions(robot, np.asarray(result.states)[: k + 1])
        (tr,) = ax.plot(trav[:, 0], trav[:, 1], "-", color="k", lw=1.4, zorder=4)
        tr.set_gid("travelled")

    x_now = None
    if mpc is not None:
        xp = positions(robot, mpc.x_pred)
        (pr,) = ax.plot(xp[:, 0], xp[:, 1], ":", color="k", lw=1.6, zorder=5)
        pr.set_gid("prediction")
        if path is not None:
            rN = np.asarray(path.poly(np.array([float(mpc.s_pred[-1])])), dtype=float).reshape(2)
            (lr,) = ax.plot([rN[0]], [rN[1]], "x", color=COLORS["last_reference"], ms=8, mew=2,
                            zorder=6)
            lr.set_gid("last_reference")
        x_now = np.asarray(mpc.x_pred[0], dtype=float)
    elif result is not None:
        x_now = np.asarray(result.states[nearest_index(result.times, t)], dtype=float)
    if x_now is not None:
        p = positions(robot, x_now[None, :])[0]
        u = np.asarray(info.u, dtype=float).ravel()
        # robots without a heading (omnidirectional): point along the applied velocity
        along_u = math.atan2(u[1], u[0]) if u.size >= 2 and np.hypot(u[0], u[1]) > 0 else None
        draw_robot(ax, p, heading(robot, x_now, along_u if along_u is not None else math.pi / 2),
                    robot_radius(robot))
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
    style_axes(ax)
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
    pos = positions(robot, states)
    start = obstacles_at(scenario, float(times[0]), result)
    end = obstacles_at(scenario, float(times[-1]), result)
    moving = [not shapely.equals_exact(a, b, 1e-12) for a, b in zip(start, end, strict=False)]
    add_regions(ax, [g for g, m in zip(start, moving, strict=False) if m], "obstacle_start",
                 facecolor="none", edgecolor="0.45", ls="--", lw=0.8, zorder=1)
    add_regions(ax, end, "obstacle", facecolor=COLORS["obstacle"], edgecolor="0.25", lw=0.6,
                 zorder=2)
    (tr,) = ax.plot(pos[:, 0], pos[:, 1], "-", color="k", lw=1.5, zorder=4)
    tr.set_gid("travelled")
    (st,) = ax.plot(pos[0, 0], pos[0, 1], "s", color="k", mfc="none", ms=8, zorder=5)
    st.set_gid("start")
    draw_robot(ax, pos[-1], heading(robot, states[-1]), robot_radius(robot))
    collisions = list(getattr(result, "collisions", ()) or ())
    if collisions:
        k = [min(nearest_index(times, c["time"]), len(pos) - 1) for c in collisions]
        (cx,) = ax.plot(pos[k, 0], pos[k, 1], "x", color="#d00000", ms=9, mew=2.5, zorder=7)
        cx.set_gid("collision")
    goal = getattr(scenario, "goal", None)
    if goal is not None:
        (g,) = ax.plot(goal[0], goal[1], "*", color="k", ms=12, zorder=6)
        g.set_gid("goal")
    lo, hi = bounds(scenario, pos)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    if title is None:
        name = getattr(scenario, "name", "") or ""
        title = f"{name} {_outcome(result)}".strip()
    ax.set_title(title)
    style_axes(ax)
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
    lo, hi = bounds(scenario)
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
    lo, hi = bounds(scenario)
    aspect = float((hi[1] - lo[1]) / (hi[0] - lo[0]))
    width = 3.6
    fig, axes = plt.subplots(1, len(times), figsize=(width * len(times), width * aspect + 1.0),
                             squeeze=False, layout="constrained")
    for ax, t in zip(axes[0], times, strict=True):
        info = info_at(result, t)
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
    a = robot_radius(getattr(scenario, "robot", None))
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
    lo, hi = bounds(scenarios[0])
    aspect = float((hi[1] - lo[1]) / (hi[0] - lo[0]))
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.6 * ncol, 4.6 * aspect * nrow + 1.2),
                             squeeze=False, layout="constrained")
    for k, (sc, res, ax) in enumerate(zip(scenarios, results, axes.flat, strict=False)):
        info = step_infos(res)[0]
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
        pos = positions(sc.robot, np.asarray(res.states))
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
                add_regions(ax, [P0], "P0",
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
        return np.asarray(robot.initial_state(p, heading(robot, x)), dtype=float)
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


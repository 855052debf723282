"""Animations of closed-loop runs (GIF via Pillow, MP4 via ffmpeg), one frame per step."""

from __future__ import annotations

import shutil
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from tunnelqp.errors import TunnelQPError
from tunnelqp.plotting.draw import (
    add_regions,
    bounds,
    draw_robot,
    heading,
    obstacles_at,
    positions,
    robot_radius,
    step_infos,
)
from tunnelqp.plotting.figures import plot_step
from tunnelqp.plotting.style import COLORS, style_axes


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
    infos = step_infos(result) if scenario is not None else []
    n_frames = len(infos) if infos else len(np.asarray(result.states))

    robot = getattr(scenario, "robot", None)
    states = np.asarray(result.states, dtype=float)
    pos = positions(robot, states)
    lo, hi = bounds(scenario, pos)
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
    add_regions(ax, obstacles_at(scenario, t, result), "obstacle",
                 facecolor=COLORS["obstacle"], edgecolor="0.25", lw=0.6, zorder=2)
    (tr,) = ax.plot(pos[: k + 1, 0], pos[: k + 1, 1], "-", color="k", lw=1.4, zorder=4)
    tr.set_gid("travelled")
    draw_robot(ax, pos[k], heading(robot, states[k]), robot_radius(robot))
    goal = getattr(scenario, "goal", None) if scenario is not None else getattr(result, "goal",
                                                                                None)
    if goal is not None:
        ax.plot(goal[0], goal[1], "*", color="k", ms=12, zorder=6)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_title(f"t = {t:.1f} s")
    style_axes(ax)


"""The paper's visual language: colours, type sizes and the legend built from artist gids.

See :mod:`tunnelqp.plotting` for the colour code and the gids.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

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


def style_axes(ax: Axes) -> None:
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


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
select ``Agg`` themselves.  No other tunnelqp module imports this package (except the CLI and
``campaign.report``).

Modules: :mod:`~tunnelqp.plotting.style` (colours, type, legend), :mod:`~tunnelqp.plotting.draw`
(primitives), :mod:`~tunnelqp.plotting.figures` (the figures), :mod:`~tunnelqp.plotting.animation`
and :mod:`~tunnelqp.plotting.io` (saving).  Every public name is re-exported here.
"""

from tunnelqp.plotting.animation import animate
from tunnelqp.plotting.draw import P0_FRACTION, initial_reference_set, tunnel_boundary
from tunnelqp.plotting.figures import (
    STATIC_CASES,
    plot_comparison,
    plot_controls,
    plot_snapshots,
    plot_step,
    plot_trajectory,
    plot_workspace_cases,
)
from tunnelqp.plotting.io import save_figure, save_run_figures
from tunnelqp.plotting.style import COLORS, FONT_SIZE, add_legend

__all__ = [
    "COLORS",
    "FONT_SIZE",
    "P0_FRACTION",
    "STATIC_CASES",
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

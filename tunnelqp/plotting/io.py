"""Writing figures: palette-quantised PNGs and the figure set of one run."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from tunnelqp.plotting.draw import step_infos
from tunnelqp.plotting.figures import plot_controls, plot_snapshots, plot_trajectory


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
    infos = step_infos(result)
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


"""``tunnelqp report DIR``: REPORT.md and PNG plots of a campaign directory.

Plots (matplotlib ``Figure`` on the Agg canvas, written next to REPORT.md):

- ``success.png``: reached rate per family and robot over the *reachable* episodes, with
  Wilson 95 % intervals (:mod:`tunnelqp.campaign.summary`), and over all;
- ``time_to_goal.png``: time-to-goal distribution per family (reached episodes);
- ``step_times.png``: per stage, histograms of the episodes' median and maximum step times
  on a log axis;
- ``clearance.png``: histogram of the episodes' minimum clearance;
- ``gallery.png``: trajectories of the worst episodes (collisions deepest first, then
  reachable timeouts, then the smallest clearance), re-simulated from their failure files or
  their scene seeds (:func:`tunnelqp.plotting.plot_trajectory`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from tunnelqp.campaign.episodes import (
    STAGES,
    ControllerSpec,
    EpisodeRow,
    EpisodeSpec,
    EpisodeStatus,
    simulate_episode,
)
from tunnelqp.campaign.store import FAILURES, read_manifest, read_rows, safe_name
from tunnelqp.campaign.summary import by, group_stats, summary_table

__all__ = ["plot_success", "save_png", "subplots", "worst_rows", "write_report"]

FONT = 10
_RANK = {EpisodeStatus.COLLISION: 0, EpisodeStatus.TIMEOUT: 2, EpisodeStatus.EXCEPTION: 1,
         EpisodeStatus.REACHED: 3}


#: Type sizes of the report figures [pt].
RC = {"font.size": FONT, "axes.titlesize": FONT + 1, "axes.labelsize": FONT,
      "legend.fontsize": FONT - 1, "xtick.labelsize": FONT - 1, "ytick.labelsize": FONT - 1}


def subplots(nrows: int = 1, ncols: int = 1, *, figsize: tuple[float, float],
             squeeze: bool = True) -> tuple[Any, Any]:
    """A figure and axes drawn off-screen (Agg canvas, no pyplot state: safe inside a
    notebook with another backend), with the report's type sizes."""
    import matplotlib
    from matplotlib.figure import Figure

    with matplotlib.rc_context(RC):
        fig = Figure(figsize=figsize)
        axes = fig.subplots(nrows, ncols, squeeze=squeeze)
    return fig, axes


def save_png(fig: Any, path: Path) -> Path:
    """Write a report figure as PNG."""
    import matplotlib

    with matplotlib.rc_context(RC):
        fig.tight_layout()
        fig.savefig(path, dpi=110)
    return path


def plot_success(rows: Sequence[EpisodeRow], path: Path, *,
                 group: str = "robot") -> Path:
    """Bar chart: reached rate over reachable episodes per family, one bar per ``group``
    value (robot or controller), Wilson 95 % error bars; an ``all`` family at the end."""
    fams = sorted({r.family for r in rows})
    fams_all = [*fams, "all"] if len(fams) > 1 else fams
    keys = sorted({getattr(r, group) for r in rows})
    fig, ax = subplots(figsize=(max(5.0, 1.3 * len(fams_all) * max(1, len(keys)) / 2 + 2),
                                    3.8))
    width = 0.8 / max(1, len(keys))
    for j, k in enumerate(keys):
        xs, ys, lo, hi = [], [], [], []
        for i, f in enumerate(fams_all):
            g = [r for r in rows if getattr(r, group) == k and (f == "all" or r.family == f)]
            s = group_stats(f, g)
            if not g or not math.isfinite(s.rate):
                continue
            xs.append(i + (j - (len(keys) - 1) / 2) * width)
            ys.append(100 * s.rate)
            lo.append(max(0.0, 100 * (s.rate - s.ci[0])))
            hi.append(max(0.0, 100 * (s.ci[1] - s.rate)))
        ax.bar(xs, ys, width=width * 0.95, yerr=[lo, hi], capsize=3, label=k)
    ax.set_xticks(range(len(fams_all)), fams_all, rotation=20 if len(fams_all) > 4 else 0)
    ax.set_ylim(0, 105)
    ax.set_ylabel("reached [% of reachable episodes]")
    ax.set_xlabel("scene family")
    ax.set_title("Success rate with Wilson 95 % intervals")
    ax.legend(title=group, loc="lower right")
    ax.grid(axis="y", alpha=0.3)
    return save_png(fig, path)


def plot_distribution(rows: Sequence[EpisodeRow], path: Path, value: str, label: str,
                      title: str, *, group: str = "family") -> Path | None:
    """Box plots of a per-episode value (None values left out) per ``group``."""
    groups = {k: [getattr(r, value) for r in g if getattr(r, value) is not None]
              for k, g in by(rows, lambda r: str(getattr(r, group))).items()}
    groups = {k: v for k, v in groups.items() if v}
    if not groups:
        return None
    fig, ax = subplots(figsize=(max(4.5, 1.1 * len(groups) + 2), 3.6))
    ax.boxplot(list(groups.values()), tick_labels=list(groups), showmeans=True)
    ax.set_ylabel(label)
    ax.set_xlabel(group)
    ax.set_title(title)
    ax.grid(axis="y", alpha=0.3)
    return save_png(fig, path)


def plot_step_times(rows: Sequence[EpisodeRow], path: Path) -> Path | None:
    """Per stage: histograms (log time axis) of the episodes' median and max step times."""
    from matplotlib.ticker import NullFormatter

    stages = [s for s in STAGES if any(s in r.step_time for r in rows)]
    if not stages:
        return None
    fig, axes = subplots(1, len(stages), figsize=(3.2 * len(stages), 3.2), squeeze=False)
    for ax, stage in zip(axes[0], stages, strict=True):
        med = np.array([r.step_time[stage]["median"] for r in rows if stage in r.step_time])
        mx = np.array([r.step_time[stage]["max"] for r in rows if stage in r.step_time])
        ms = 1e3 * np.concatenate([med, mx])
        ms = ms[ms > 0]
        if not ms.size:
            continue
        bins = np.geomspace(ms.min(), ms.max() * 1.0001, 25) if ms.max() > ms.min() else 10
        ax.hist(1e3 * med[med > 0], bins=bins, alpha=0.7, label="median per episode")
        ax.hist(1e3 * mx[mx > 0], bins=bins, alpha=0.6, label="max per episode")
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel(f"{stage} step time [ms]")
        ax.set_ylabel("episodes")
        ax.set_title(stage)
    axes[0][0].legend(loc="upper right")
    return save_png(fig, path)


def plot_clearance(rows: Sequence[EpisodeRow], path: Path) -> Path | None:
    """Histogram of the minimum clearance per episode [m] (a dashed line at contact)."""
    c = np.array([r.min_clearance for r in rows if r.min_clearance is not None])
    if not c.size:
        return None
    fig, ax = subplots(figsize=(5, 3.4))
    ax.hist(c, bins=30, color="tab:blue", label="episodes")
    ax.axvline(0.0, color="tab:red", ls="--", label="contact")
    ax.set_xlabel("minimum clearance robot-obstacle [m]")
    ax.set_ylabel("episodes")
    ax.set_title("Minimum clearance per episode")
    ax.legend()
    return save_png(fig, path)


def worst_rows(rows: Sequence[EpisodeRow], k: int) -> list[EpisodeRow]:
    """The ``k`` worst episodes: collisions (deepest first), exceptions, timeouts with a
    reachable goal (longest stall first), then the rest by smallest clearance."""
    def score(r: EpisodeRow) -> tuple[float, ...]:
        rank = _RANK[r.status]
        if r.status is EpisodeStatus.TIMEOUT and r.reachable is False:
            rank = 3
        clear = r.min_clearance if r.min_clearance is not None else math.inf
        return (rank, -r.max_depth, -r.stall_time, clear)

    return sorted(rows, key=score)[:k]


def _replay(row: EpisodeRow, out: Path, manifest: dict[str, Any]) -> tuple[Any, Any] | None:
    """Re-simulate an episode (from its failure file, else from its scene seed)."""
    from tunnelqp.scenarios import load_scenario

    failure = out / FAILURES / f"{safe_name(row.key)}.yaml"
    ident = manifest.get("identity", {})
    if failure.exists():
        sc = load_scenario(failure)
        spec = EpisodeSpec.from_scenario(sc, row.family, row.seed)
    elif not row.scene:
        spec = EpisodeSpec(seed=row.seed, family=row.family, robot=row.robot,
                           overrides=tuple(sorted(ident.get("overrides", {}).items())))
    else:
        return None
    ctrl_over = next((dict(o) for n, o in ident.get("controllers", []) if n == row.controller),
                     {})
    scenario, result, _ = simulate_episode(spec, ControllerSpec.of(row.controller, ctrl_over))
    if result is None or scenario is None:
        return None
    return scenario, result


def plot_gallery(rows: Sequence[EpisodeRow], out: Path, manifest: dict[str, Any],
                 path: Path) -> tuple[Path | None, list[EpisodeRow]]:
    """Thumbnails of ``rows`` (re-simulated); returns the figure and the rows drawn."""
    from tunnelqp.plotting import plot_trajectory

    runs = [(r, _replay(r, out, manifest)) for r in rows]
    runs = [(r, x) for r, x in runs if x is not None]
    if not runs:
        return None, []
    cols = min(3, len(runs))
    nrows = math.ceil(len(runs) / cols)
    fig, axes = subplots(nrows, cols, figsize=(4.2 * cols, 3.8 * nrows), squeeze=False)
    for ax in axes.ravel()[len(runs):]:
        ax.set_visible(False)
    for ax, (row, (scenario, result)) in zip(axes.ravel(), runs, strict=False):
        plot_trajectory(scenario, result, ax)
        ax.set_title(f"{row.key}\n{row.status.value}, min clearance "
                     f"{row.min_clearance if row.min_clearance is not None else math.nan:.3f} m",
                     fontsize=FONT - 1)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    return save_png(fig, path), [r for r, _ in runs]


def _step_table(rows: Sequence[EpisodeRow]) -> str:
    from tunnelqp.campaign.summary import format_table

    body = []
    for stage in STAGES:
        st = [r.step_time[stage] for r in rows if stage in r.step_time]
        if st:
            body.append([stage, f"{1e3 * np.median([s['median'] for s in st]):.2f}",
                         f"{1e3 * np.median([s['p99'] for s in st]):.2f}",
                         f"{1e3 * max(s['max'] for s in st):.2f}"])
    head = ["stage", "median of medians [ms]", "median of p99 [ms]", "max [ms]"]
    return format_table(head, body) if body else "(no step times)"


def write_report(out: str | Path, *, gallery: int = 6) -> Path:
    """Write ``REPORT.md`` and its plots into the campaign directory ``out``; returns the path.

    Raises
    ------
    CampaignError
        ``out`` is not a campaign directory.
    """
    out = Path(out)
    manifest = read_manifest(out)
    rows = read_rows(out)
    ident = manifest.get("identity", {})
    lines = ["# Campaign report", "",
             f"Directory `{out}`; tunnelqp {ident.get('version', '?')}; "
             f"{len(rows)} episodes (seed {manifest.get('seed')}, requested "
             f"{manifest.get('episodes')}); controllers "
             f"{', '.join(c[0] for c in ident.get('controllers', []))}; overrides "
             f"{ident.get('overrides') or 'none'}.", ""]
    if manifest.get("command"):
        lines += [f"Command: `{manifest['command']}`", ""]
    if not rows:
        lines += ["No episodes finished yet."]
        path = out / "REPORT.md"
        path.write_text("\n".join(lines) + "\n")
        return path
    many = len({r.controller for r in rows}) > 1
    lines += ["## Summary", "",
              "Reached rate over reachable episodes (goal connected to the start in the "
              "robot-radius-dilated scene at t = 0 and at the end time), Wilson 95 % "
              "interval; times in seconds.", "", summary_table(rows), ""]
    if not many:
        lines += ["By family:", "", summary_table(rows, key=lambda r: r.family), ""]
    plots = [("success.png", plot_success(rows, out / "success.png",
                                          group="controller" if many else "robot")),
             ("time_to_goal.png", plot_distribution(rows, out / "time_to_goal.png",
                                                    "time_to_goal", "time to goal [s]",
                                                    "Time to goal (reached episodes)")),
             ("step_times.png", plot_step_times(rows, out / "step_times.png")),
             ("clearance.png", plot_clearance(rows, out / "clearance.png"))]
    lines += ["## Plots", ""]
    lines += [f"![{name}]({name})" for name, p in plots if p is not None]
    lines += ["", "## Step times", "", _step_table(rows), ""]
    reasons: dict[str, int] = {}
    for r in rows:
        for k, v in r.fallbacks_by_reason.items():
            reasons[k] = reasons.get(k, 0) + v
    if reasons:
        lines += ["## Fallback steps by reason", ""]
        lines += [f"- {k}: {v}" for k, v in sorted(reasons.items(), key=lambda kv: -kv[1])]
        lines += [""]
    failed = [r for r in rows if r.failed]
    lines += ["## Failures", ""]
    if failed:
        lines += [f"{len(failed)} failing episodes (collision, exception, or timeout with a "
                  "reachable goal); replay one with `tunnelqp run "
                  f"{out / FAILURES}/KEY.yaml`.", ""]
        for r in worst_rows(failed, 50):
            f = out / FAILURES / f"{safe_name(r.key)}.yaml"
            ref = f"[`{f.name}`]({FAILURES}/{f.name})" if f.exists() else "(no file)"
            lines.append(f"- `{r.key}` {r.status.value}: collisions {r.collisions}, depth "
                         f"{r.max_depth:.3g} m, stall {r.stall_time:.1f} s {ref}"
                         + (f" - {r.error}" if r.error else ""))
        if len(failed) > 50:
            lines.append(f"- ... and {len(failed) - 50} more in {FAILURES}/")
        lines.append("")
    else:
        lines += ["None.", ""]
    if gallery > 0:
        fig, drawn = plot_gallery(worst_rows(rows, gallery), out, manifest,
                                  out / "gallery.png")
        if fig is not None:
            lines += ["## Worst episodes", "",
                      "Re-simulated: " + ", ".join(f"`{r.key}`" for r in drawn) + ".", "",
                      "![gallery](gallery.png)", ""]
    path = out / "REPORT.md"
    path.write_text("\n".join(lines) + "\n")
    return path

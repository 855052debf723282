"""``tunnelqp compare``: the same episodes for several controllers, one table.

Every controller (a registry name or ``package.module:Factory``, see
:func:`tunnelqp.campaign.episodes.resolve_controller`) runs every episode of the plan on the
engine; rows are keyed ``CONTROLLER|episode`` in ``DIR/episodes.jsonl`` (a rerun resumes).
Per controller (medians over episodes unless said otherwise):

- reached: count and rate over reachable episodes with its Wilson 95 % interval;
- collisions: episodes with a collision found by the simulator's independent check;
- time to goal [s] (reached episodes);
- path-length ratio: travelled length / shortest collision-free path length at t = 0 (a
  lower bound; reached episodes of scenes that have one);
- minimum clearance [m]: the smallest over all episodes, and the median;
- smoothness :math:`\\sum_k\\|u_{k+1}-u_k\\|^2`;
- step time [ms] of the ``step`` call measured around it (the same clock for every
  controller): median of the episode medians, median of the episode p99s, max.

Output: ``compare.md`` and ``compare.json`` (the same numbers), ``success.png`` (by family,
one bar per controller), ``time_to_goal.png``, ``path_ratio.png`` and ``step_times.png``
(box plots per controller, the last on a log axis), and ``trajectories_KEY.png``: the same
episode side by side for every controller (:func:`tunnelqp.plotting.plot_comparison`) for
the first ``figures`` episodes, re-simulated as Dask tasks.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tunnelqp.campaign.campaign import CampaignConfig, identity, plan_episodes, run_items
from tunnelqp.campaign.engine import Engine
from tunnelqp.campaign.episodes import (
    CampaignError,
    ControllerSpec,
    EpisodeRow,
    resolve_controller,
)
from tunnelqp.campaign.store import MANIFEST, CampaignStore, read_manifest, read_rows
from tunnelqp.campaign.summary import by, format_table, group_stats

__all__ = ["CompareConfig", "CompareOutcome", "controller_metrics", "run_compare"]


@dataclass(frozen=True)
class CompareConfig:
    """Inputs of :func:`run_compare` (the episode fields as in :class:`CampaignConfig`)."""

    out: Path
    controllers: tuple[str, ...] = ("tunnel",)
    families: tuple[str, ...] = ()
    robots: tuple[str, ...] = ("all",)
    episodes: int = 50
    seed: int = 0
    scenes: tuple[str, ...] = ()
    perturb: float = 0.0
    overrides: Mapping[str, Any] = field(default_factory=dict)
    knobs: Mapping[str, Any] = field(default_factory=dict)
    workers: int | None = None
    scheduler: str | None = None
    progress: bool = True
    figures: int = 0


@dataclass(frozen=True)
class CompareOutcome:
    metrics: dict[str, dict[str, Any]]
    rows: tuple[EpisodeRow, ...]
    out: Path
    interrupted: bool = False


def _med(vals: Sequence[float]) -> float | None:
    return float(np.median(vals)) if len(vals) else None


def controller_metrics(rows: Sequence[EpisodeRow]) -> dict[str, Any]:
    """The metrics of the module docstring for one controller's rows (None when empty)."""
    g = group_stats("", rows)
    reached = [r for r in rows if r.reached]
    ratios = [r.path_length / r.shortest_path_length for r in reached
              if r.shortest_path_length and r.shortest_path_length > 0]
    clear = [r.min_clearance for r in rows if r.min_clearance is not None]
    st = [r.step_time["step"] for r in rows if "step" in r.step_time]
    return {
        "episodes": g.n, "reachable": g.reachable, "reached": g.reached,
        "rate": None if not math.isfinite(g.rate) else g.rate,
        "ci": [None if not math.isfinite(c) else c for c in g.ci],
        "collisions": g.collision, "exceptions": g.exception, "timeouts": g.timeout,
        "time_to_goal_median": _med([r.time_to_goal for r in reached
                                     if r.time_to_goal is not None]),
        "path_ratio_median": _med(ratios),
        "min_clearance": min(clear) if clear else None,
        "min_clearance_median": _med(clear),
        "smoothness_median": _med([r.smoothness for r in rows if r.steps]),
        "step_median_ms": None if not st else 1e3 * float(np.median([s["median"] for s in st])),
        "step_p99_ms": None if not st else 1e3 * float(np.median([s["p99"] for s in st])),
        "step_max_ms": None if not st else 1e3 * max(s["max"] for s in st),
    }


def compare_table(metrics: Mapping[str, Mapping[str, Any]], *, markdown: bool = True) -> str:
    """One line per controller."""
    def f(v: Any, spec: str) -> str:
        return "-" if v is None else format(v, spec)

    head = ["controller", "episodes", "reached", "rate [95% CI]", "collisions", "exceptions",
            "ttg [s]", "path / shortest", "min clearance [m]", "smoothness",
            "step median [ms]", "step p99 [ms]", "step max [ms]"]
    body = []
    for name, m in metrics.items():
        rate = m["rate"]
        body.append([
            name, str(m["episodes"]), f"{m['reached']}/{m['reachable']}",
            f"{f(None if rate is None else 100 * rate, '.1f')} % "
            f"[{f(None if m['ci'][0] is None else 100 * m['ci'][0], '.1f')}, "
            f"{f(None if m['ci'][1] is None else 100 * m['ci'][1], '.1f')}]",
            str(m["collisions"]), str(m["exceptions"]), f(m["time_to_goal_median"], ".2f"),
            f(m["path_ratio_median"], ".3f"), f(m["min_clearance"], ".3f"),
            f(m["smoothness_median"], ".3g"), f(m["step_median_ms"], ".2f"),
            f(m["step_p99_ms"], ".2f"), f(m["step_max_ms"], ".2f")])
    return format_table(head, body, markdown=markdown)


def _boxplot(groups: Mapping[str, Sequence[float]], path: Path, ylabel: str, title: str, *,
             log: bool = False) -> Path | None:
    from tunnelqp.campaign.report import save_png, subplots

    groups = {k: v for k, v in groups.items() if len(v)}
    if not groups:
        return None
    fig, ax = subplots(figsize=(max(4.5, 1.2 * len(groups) + 2), 3.6))
    ax.boxplot(list(groups.values()), tick_labels=list(groups), showmeans=True)
    if log:
        ax.set_yscale("log")
    ax.set_xlabel("controller")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(axis="y", alpha=0.3)
    return save_png(fig, path)


def run_compare(cfg: CompareConfig, *, engine: Engine | None = None) -> CompareOutcome:
    """Run every controller on the same episodes; write the table and plots into ``out``.

    Raises
    ------
    CampaignError
        An unknown controller (the message lists the known ones), a repeated one, or any
        campaign input error (nothing written).
    """
    if not cfg.controllers:
        raise CampaignError("--controllers: give at least one controller")
    dup = sorted({c for c in cfg.controllers if cfg.controllers.count(c) > 1})
    if dup:
        raise CampaignError(f"--controllers: repeated {', '.join(dup)}")
    for name in cfg.controllers:
        resolve_controller(name)
    camp = CampaignConfig(out=cfg.out, families=cfg.families, robots=cfg.robots,
                          episodes=cfg.episodes, seed=cfg.seed, scenes=cfg.scenes,
                          perturb=cfg.perturb, overrides=cfg.overrides, knobs=cfg.knobs,
                          report=False)
    specs = plan_episodes(camp)
    ctrls = [ControllerSpec.of(c) for c in cfg.controllers]
    ident = identity(specs, ctrls, camp, kind="compare")
    del ident["controllers"]  # a comparison grows by controllers (_grown)
    store = CampaignStore(cfg.out, ident, {"episodes": cfg.episodes, "seed": cfg.seed,
                                           "command": " ".join(sys.argv),
                                           "controllers": _grown(cfg.out, cfg.controllers)})
    done = store.check()
    own = engine is None
    if own:
        engine = Engine(cfg.workers, cfg.scheduler).start()
    assert engine is not None
    try:
        store.open()
        items = [(f"{c.name}|{s.key}", s, c) for c in ctrls for s in specs
                 if f"{c.name}|{s.key}" not in done]
        _, interrupted = run_items(engine, items, store, progress=cfg.progress,
                                   desc="compare")
        store.close()
        figures = [] if interrupted or cfg.figures <= 0 else \
            _trajectory_figures(engine, specs[:cfg.figures], ctrls, Path(cfg.out))
    finally:
        store.close()
        if own:
            engine.close()
    keys = {f"{c.name}|{s.key}" for c in ctrls for s in specs}
    rows = tuple(r for r in read_rows(cfg.out) if r.key in keys)
    per = by(rows, lambda r: r.controller)
    metrics = {c: controller_metrics(per.get(c, [])) for c in cfg.controllers}
    out = Path(cfg.out)
    table = compare_table(metrics)
    (out / "compare.json").write_text(json.dumps(
        {"controllers": list(cfg.controllers), "episodes": len(specs), "metrics": metrics},
        indent=1, allow_nan=False))
    plots = _plots(rows, cfg.controllers, out) + figures
    (out / "compare.md").write_text(
        "# Controller comparison\n\n"
        f"{len(specs)} episodes per controller, the same for each. Rate over reachable "
        "episodes (Wilson 95 % interval); medians over episodes; step time measured around "
        "each controller's `step` call.\n\n" + table + "\n\n"
        + "\n".join(f"![{p.name}]({p.name})" for p in plots) + "\n")
    print(compare_table(metrics, markdown=False))
    return CompareOutcome(metrics=metrics, rows=rows, out=out, interrupted=interrupted)


def _grown(out: str | Path, wanted: Sequence[str]) -> list[str]:
    """The controllers with rows in the comparison in ``out`` plus ``wanted``.

    A comparison directory can grow: rerunning with more controllers on the same episodes runs
    only the new ones (the rows of the others are kept), so a slow baseline need not be run
    again.  (A controller is its name: the comparison has no per-controller overrides, and
    ``--set`` is part of the directory's identity.)
    """
    old = list(read_manifest(out).get("controllers") or []) if (Path(out) / MANIFEST).exists() \
        else []
    return old + [c for c in wanted if c not in old]


def _trajectory_figures(engine: Engine, specs: Sequence[Any], ctrls: Sequence[ControllerSpec],
                        out: Path) -> list[Path]:
    """Side-by-side trajectories of the same episode for every controller
    (:func:`tunnelqp.plotting.plot_comparison`), the runs re-simulated as Dask tasks."""
    import matplotlib.pyplot as plt

    from tunnelqp.campaign.episodes import simulate_episode
    from tunnelqp.campaign.store import safe_name
    from tunnelqp.plotting import plot_comparison

    futures = {(s.key, c.name): engine.client.submit(simulate_episode, s, c, pure=False)
               for s in specs for c in ctrls}
    done = {k: f.result() for k, f in futures.items()}
    paths = []
    for s in specs:
        runs = {c.name: done[(s.key, c.name)] for c in ctrls}
        results = {n: r[1] for n, r in runs.items() if r[1] is not None}
        scenario = next((r[0] for r in runs.values() if r[0] is not None), None)
        if scenario is None or not results:
            continue
        fig = plot_comparison(scenario, results)
        path = out / f"trajectories_{safe_name(s.key)}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths


def _plots(rows: Sequence[EpisodeRow], controllers: Sequence[str], out: Path) -> list[Path]:
    from tunnelqp.campaign.report import plot_success

    per = by(rows, lambda r: r.controller)
    order = [c for c in controllers if c in per]
    paths = [plot_success(list(rows), out / "success.png", group="controller")]
    ttg = {c: [r.time_to_goal for r in per[c] if r.reached and r.time_to_goal is not None]
           for c in order}
    ratio = {c: [r.path_length / r.shortest_path_length for r in per[c]
                 if r.reached and r.shortest_path_length] for c in order}
    step = {c: [1e3 * r.step_time["step"]["median"] for r in per[c] if "step" in r.step_time]
            for c in order}
    for p in (_boxplot(ttg, out / "time_to_goal.png", "time to goal [s]",
                       "Time to goal (reached episodes)"),
              _boxplot(ratio, out / "path_ratio.png", "path length / shortest path [-]",
                       "Path-length ratio (reached episodes)"),
              _boxplot(step, out / "step_times.png", "median step time per episode [ms]",
                       "Controller step time", log=True)):
        if p is not None:
            paths.append(p)
    return paths

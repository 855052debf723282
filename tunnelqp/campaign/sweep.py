"""``tunnelqp sweep``: controller parameter sets evaluated on the same episodes, on Dask.

A *parameter set* is a dict of :class:`~tunnelqp.params.ControllerParams` overrides.  Every
set runs the same episodes (the campaign plan of :mod:`tunnelqp.campaign.campaign`); its
score is the pair (reached rate over reachable episodes, median time to goal of the reached
ones).  Sets are compared by Pareto dominance: maximise the rate, minimise the time.

- Grid: ``--param cs=100,300,500 --param N=5,8`` -> the Cartesian product (values parsed as
  YAML like ``--set``; ``R=[250,2.5],[100,1]`` splits at top-level commas only).
- ``--optimize --trials T``: an optuna multi-objective study (TPE, seeded by ``--seed``);
  ``--param cs=50:2000`` is a range (float, log-uniform when ``hi/lo >= 10``; integers when
  both ends are integers), ``--param N=5,8`` a categorical choice.  Trials are asked in
  rounds of one per worker; the episodes of a round's trials run as Dask tasks on the same
  cluster, then each trial is told its two objectives (a trial that reached nothing gets
  the episode duration as its time).

Rows go to ``DIR/episodes.jsonl`` (keyed ``SETID|episode``, so a rerun resumes); one line
per parameter set to ``DIR/sweep.jsonl``; the Pareto table to stdout and ``DIR/sweep.md``.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tunnelqp.campaign.campaign import CampaignConfig, identity, plan_episodes, run_items
from tunnelqp.campaign.engine import Engine, Item
from tunnelqp.campaign.episodes import CampaignError, ControllerSpec, EpisodeRow, EpisodeSpec
from tunnelqp.campaign.store import CampaignStore, read_rows
from tunnelqp.campaign.summary import format_table, group_stats, pareto_front

__all__ = ["SweepConfig", "SweepOutcome", "SweepResult", "parse_param", "run_sweep"]

#: Search space of ``--optimize`` without ``--param``.
DEFAULT_SPACE = ("cs=50:2000", "ce=1:1000", "N=3:10", "rho0=0.1:0.5")


def _split_top(text: str) -> list[str]:
    out, depth, cur = [], 0, ""
    for ch in text:
        if ch in "[(":
            depth += 1
        elif ch in "])":
            depth -= 1
        if ch == "," and depth == 0:
            out.append(cur)
            cur = ""
        else:
            cur += ch
    out.append(cur)
    return [s.strip() for s in out if s.strip()]


def _value(name: str, text: str) -> Any:
    from tunnelqp.params import parse_overrides

    return parse_overrides([f"{name}={text}"])[name]


def parse_param(item: str) -> tuple[str, list[Any] | tuple[float, float]]:
    """``"cs=100,300"`` -> ``("cs", [100, 300])``; ``"cs=50:2000"`` -> ``("cs", (50, 2000))``.

    Raises
    ------
    CampaignError
        No ``=``, an unknown parameter name, no values, or a bad range.
    """
    from tunnelqp.params import ControllerParams

    name, sep, text = item.partition("=")
    name = name.strip()
    if not sep or not name or not text.strip():
        raise CampaignError(f"--param expects NAME=V1,V2 or NAME=LO:HI, got {item!r}")
    if name not in ControllerParams.field_names() or name == "dt":
        raise CampaignError(f"--param {name}: unknown controller parameter; known: "
                            f"{', '.join(n for n in ControllerParams.field_names() if n != 'dt')}")
    if ":" in text and "[" not in text:
        lo_t, _, hi_t = text.partition(":")
        lo, hi = _value(name, lo_t), _value(name, hi_t)
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (lo, hi)) \
                or not lo < hi:
            raise CampaignError(f"--param {name}: range {text!r} needs numbers LO < HI")
        return name, (lo, hi)
    vals = [_value(name, v) for v in _split_top(text)]
    if not vals:
        raise CampaignError(f"--param {name}: no values")
    return name, vals


def set_id(params: Mapping[str, Any]) -> str:
    """Short stable id of a parameter set."""
    return hashlib.sha256(json.dumps(dict(sorted(params.items())), default=list)
                          .encode()).hexdigest()[:10]


@dataclass(frozen=True)
class SweepConfig:
    """Inputs of :func:`run_sweep` (the episode fields as in :class:`CampaignConfig`)."""

    out: Path
    families: tuple[str, ...] = ()
    robots: tuple[str, ...] = ("all",)
    episodes: int = 20
    seed: int = 0
    scenes: tuple[str, ...] = ()
    perturb: float = 0.0
    overrides: Mapping[str, Any] = field(default_factory=dict)
    knobs: Mapping[str, Any] = field(default_factory=dict)
    params: tuple[str, ...] = ()
    optimize: bool = False
    trials: int = 20
    workers: int | None = None
    scheduler: str | None = None
    progress: bool = True


@dataclass(frozen=True)
class SweepResult:
    """Score of one parameter set (rate over reachable episodes; times in seconds)."""

    params: dict[str, Any]
    id: str
    episodes: int
    reachable: int
    reached: int
    rate: float
    ci: tuple[float, float]
    ttg_median: float
    collisions: int
    exceptions: int
    fallbacks: int
    pareto: bool = False

    def to_dict(self) -> dict[str, Any]:
        d = dict(self.__dict__)
        d["ci"] = list(self.ci)
        d["params"] = {k: list(v) if isinstance(v, tuple) else v
                       for k, v in self.params.items()}
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in d.items()}


@dataclass(frozen=True)
class SweepOutcome:
    results: tuple[SweepResult, ...]
    table: str
    out: Path
    interrupted: bool = False


def _score(params: dict[str, Any], rows: Sequence[EpisodeRow]) -> SweepResult:
    g = group_stats(set_id(params), rows)
    return SweepResult(params=params, id=set_id(params), episodes=g.n, reachable=g.reachable,
                       reached=sum(r.reached for r in rows if r.reachable is not False),
                       rate=g.rate, ci=g.ci, ttg_median=g.ttg_median,
                       collisions=g.collision, exceptions=g.exception, fallbacks=g.fallbacks)


def _items(specs: Sequence[EpisodeSpec], params: dict[str, Any], done: set[str]) -> list[Item]:
    sid = set_id(params)
    ctrl = ControllerSpec.of("tunnel", params)
    return [(f"{sid}|{s.key}", s, ctrl) for s in specs if f"{sid}|{s.key}" not in done]


def _rows_by_set(out: Path) -> dict[str, list[EpisodeRow]]:
    res: dict[str, list[EpisodeRow]] = {}
    for r in read_rows(out):
        res.setdefault(r.key.split("|", 1)[0], []).append(r)
    return res


def _check_params(sets: Sequence[dict[str, Any]], overrides: Mapping[str, Any]) -> None:
    from tunnelqp.params import ControllerParams

    base = {k: v for k, v in overrides.items() if k not in ("dt", "duration")}
    for p in sets:
        try:
            ControllerParams(**{**base, **p})
        except Exception as exc:
            raise CampaignError(f"--param {p}: {(str(exc).splitlines() or [''])[0]}") \
                from None


def _optuna_space(items: Sequence[str]) -> dict[str, Any]:
    from optuna.distributions import (
        CategoricalDistribution,
        FloatDistribution,
        IntDistribution,
    )

    space: dict[str, Any] = {}
    for item in items or DEFAULT_SPACE:
        name, vals = parse_param(item)
        if isinstance(vals, tuple):
            lo, hi = vals
            if isinstance(lo, int) and isinstance(hi, int):
                space[name] = IntDistribution(lo, hi)
            else:
                space[name] = FloatDistribution(float(lo), float(hi),
                                                log=lo > 0 and hi / lo >= 10)
        else:
            space[name] = CategoricalDistribution([json.dumps(v, default=list) for v in vals])
    return space


def _trial_params(trial: Any, space: Mapping[str, Any]) -> dict[str, Any]:
    from optuna.distributions import CategoricalDistribution

    out = {}
    for name, dist in space.items():
        v = trial.params[name]
        if isinstance(dist, CategoricalDistribution):
            v = json.loads(v)
            v = tuple(v) if isinstance(v, list) else v
        out[name] = v
    return out


def run_sweep(cfg: SweepConfig, *, engine: Engine | None = None) -> SweepOutcome:
    """Evaluate the parameter sets of ``cfg`` (grid or optuna) and write the sweep files.

    Raises
    ------
    CampaignError
        Bad ``--param``, ``--trials``, or any campaign input error (nothing written).
    """
    camp = CampaignConfig(out=cfg.out, families=cfg.families, robots=cfg.robots,
                          episodes=cfg.episodes, seed=cfg.seed, scenes=cfg.scenes,
                          perturb=cfg.perturb, overrides=cfg.overrides, knobs=cfg.knobs,
                          report=False)
    specs = plan_episodes(camp)
    if cfg.optimize:
        if isinstance(cfg.trials, bool) or not isinstance(cfg.trials, int) or cfg.trials < 1:
            raise CampaignError(f"--trials must be an integer >= 1, got {cfg.trials!r}")
        space = _optuna_space(cfg.params)
        grid: list[dict[str, Any]] = []
    else:
        if not cfg.params:
            raise CampaignError("give --param NAME=V1,V2 (a grid) or --optimize")
        parsed = [parse_param(p) for p in cfg.params]
        bad = [n for n, v in parsed if isinstance(v, tuple)]
        if bad:
            raise CampaignError(f"--param {bad[0]}: a range LO:HI needs --optimize")
        names = [n for n, _ in parsed]
        grid = [dict(zip(names, combo, strict=True))
                for combo in itertools.product(*(v for _, v in parsed))]
        _check_params(grid, cfg.overrides)
    ident = identity(specs, [], camp, kind="sweep") | {
        "params": list(cfg.params), "optimize": cfg.optimize}
    store = CampaignStore(cfg.out, ident, {"episodes": cfg.episodes, "seed": cfg.seed,
                                           "trials": cfg.trials, "command": " ".join(sys.argv)})
    store.check()
    own = engine is None
    if own:
        engine = Engine(cfg.workers, cfg.scheduler).start()
    assert engine is not None
    evaluated: list[dict[str, Any]] = []
    interrupted = False
    try:
        done = store.open()
        if not cfg.optimize:
            items = [it for p in grid for it in _items(specs, p, done)]
            _, interrupted = run_items(engine, items, store, progress=cfg.progress,
                                       desc="sweep")
            evaluated = grid
        else:
            interrupted = _optimize(cfg, engine, store, specs, space, evaluated)
    finally:
        store.close()
        if own:
            engine.close()
    by_set = _rows_by_set(cfg.out)
    results = [_score(p, by_set.get(set_id(p), [])) for p in evaluated]
    front = set(pareto_front([(r.rate, r.ttg_median) for r in results]))
    results = [SweepResult(**{**r.__dict__, "pareto": i in front})
               for i, r in enumerate(results)]
    results.sort(key=lambda r: (not r.pareto, -(r.rate if math.isfinite(r.rate) else -1),
                                r.ttg_median if math.isfinite(r.ttg_median) else math.inf))
    with (Path(cfg.out) / "sweep.jsonl").open("w") as fh:
        for r in results:
            fh.write(json.dumps(r.to_dict(), allow_nan=False) + "\n")
    table = sweep_table(results)
    (Path(cfg.out) / "sweep.md").write_text(
        "# Sweep\n\nReached rate over reachable episodes (Wilson 95 % interval) and median "
        "time to goal per parameter set; * = Pareto-optimal.\n\n" + table + "\n")
    print(sweep_table(results, markdown=False))
    return SweepOutcome(results=tuple(results), table=table, out=Path(cfg.out),
                        interrupted=interrupted)


def _optimize(cfg: SweepConfig, engine: Engine, store: CampaignStore,
              specs: Sequence[EpisodeSpec], space: Mapping[str, Any],
              evaluated: list[dict[str, Any]]) -> bool:
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.TPESampler(seed=cfg.seed, n_startup_trials=min(10, cfg.trials))
    study = optuna.create_study(directions=["maximize", "minimize"], sampler=sampler)
    penalty = max((s.scenario or {}).get("duration", 30.0) if s.is_scene else 30.0
                  for s in specs)
    penalty = float(dict(cfg.overrides).get("duration", penalty))
    asked = 0
    while asked < cfg.trials:
        rnd = [study.ask(dict(space)) for _ in range(min(engine.n_workers, cfg.trials - asked))]
        asked += len(rnd)
        sets = [_trial_params(t, space) for t in rnd]
        _check_params(sets, cfg.overrides)
        items = [it for p in sets for it in _items(specs, p, store.done)]
        _, interrupted = run_items(engine, items, store, progress=cfg.progress,
                                   desc=f"trials {asked}/{cfg.trials}")
        by_set = _rows_by_set(store.out)
        for trial, p in zip(rnd, sets, strict=True):
            r = _score(p, by_set.get(set_id(p), []))
            if interrupted and r.episodes < len(specs):
                study.tell(trial, state=optuna.trial.TrialState.FAIL)
                continue
            evaluated.append(p)
            study.tell(trial, [r.rate if math.isfinite(r.rate) else 0.0,
                               r.ttg_median if math.isfinite(r.ttg_median) else penalty])
        if interrupted:
            return True
    return False


def sweep_table(results: Sequence[SweepResult], *, markdown: bool = True) -> str:
    """Table of parameter sets: Pareto mark, parameters, rate and interval, median ttg."""
    names = sorted({k for r in results for k in r.params})
    head = ["", *names, "episodes", "reached", "rate [95% CI]", "median ttg [s]",
            "collisions", "exceptions"]

    def f(v: float, spec: str) -> str:
        return format(v, spec) if math.isfinite(v) else "-"

    body = [["*" if r.pareto else "", *(str(r.params.get(n, "")) for n in names),
             str(r.episodes), f"{r.reached}/{r.reachable}",
             f"{f(100 * r.rate, '.1f')} % [{f(100 * r.ci[0], '.1f')}, "
             f"{f(100 * r.ci[1], '.1f')}]", f(r.ttg_median, ".2f"), str(r.collisions),
             str(r.exceptions)] for r in results]
    return format_table(head, body, markdown=markdown)

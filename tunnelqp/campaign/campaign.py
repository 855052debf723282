"""A campaign: plan the episodes, run them on the engine, stream them into the output directory.

Episode plan (deterministic; the keys do not depend on the episode count, so a campaign can
be extended): with families :math:`F` and robots :math:`R`, episode :math:`i` of
:math:`0..n-1` is the scene ``random_scene(f, r, seed + i)`` with :math:`(f, r)` the
:math:`(i \\bmod |F||R|)`-th pair.  Each scenario given by ``scenes`` (files, directories of
``*.yaml``, built-in names) is one episode, or ``n`` episodes with perturbation seeds
``seed .. seed + n - 1`` when ``perturb > 0``.
"""

from __future__ import annotations

import hashlib
import json
import math
import signal
import sys
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tunnelqp.campaign.engine import Engine, Item
from tunnelqp.campaign.episodes import (
    CampaignError,
    ControllerSpec,
    EpisodeRow,
    EpisodeSpec,
    EpisodeStatus,
    resolve_controller,
)
from tunnelqp.campaign.store import CampaignStore, read_rows
from tunnelqp.campaign.summary import summary_table
from tunnelqp.errors import TunnelQPError
from tunnelqp.scenarios import SCENARIO_OVERRIDES, Scenario, load_scenario

__all__ = ["DEFAULT_ROBOTS", "CampaignConfig", "CampaignOutcome", "families_and_robots",
           "load_scenes", "plan_episodes", "run_campaign", "run_items"]

DEFAULT_ROBOTS = ("unicycle", "omnidirectional", "bicycle")


def families_and_robots() -> tuple[tuple[str, ...], tuple[str, ...]]:
    """``tunnelqp.scenes.FAMILIES`` and ``ROBOTS``.

    Raises
    ------
    CampaignError
        The scene families are not available.
    """
    try:
        from tunnelqp import scenes
    except ImportError as exc:
        raise CampaignError(f"scene families are not available ({exc}); use --scenes") \
            from None
    return tuple(scenes.FAMILIES), tuple(getattr(scenes, "ROBOTS", DEFAULT_ROBOTS))


def _choose(given: Sequence[str], known: tuple[str, ...], what: str) -> tuple[str, ...]:
    out: list[str] = []
    for item in given:
        for name in str(item).split(","):
            name = name.strip()
            if name == "all":
                out.extend(known)
            elif name in known:
                out.append(name)
            else:
                raise CampaignError(f"unknown {what} {name!r}; known: {', '.join(known)}, all")
    return tuple(dict.fromkeys(out))


def load_scenes(items: Sequence[str | Path]) -> list[tuple[str, Scenario]]:
    """``(label, scenario)`` for every scenario file, directory of ``*.yaml`` or built-in name.

    Raises
    ------
    CampaignError
        A directory without scenario files, or a duplicated label.
    InvalidScenarioError
        A missing or malformed file, an unknown built-in name.
    """
    out: list[tuple[str, Scenario]] = []
    for item in items:
        path = Path(item)
        if path.is_dir():
            files = sorted([*path.glob("*.yaml"), *path.glob("*.yml")])
            if not files:
                raise CampaignError(f"--scenes {item}: no *.yaml scenario files in it")
            out += [(f.stem, load_scenario(f)) for f in files]
        else:
            sc = load_scenario(str(item))
            out.append((path.stem if path.suffix else str(item), sc))
    labels = [label for label, _ in out]
    dup = sorted({x for x in labels if labels.count(x) > 1})
    if dup:
        raise CampaignError(f"--scenes: scenario names repeat: {', '.join(dup)}")
    return out


@dataclass(frozen=True)
class CampaignConfig:
    """Everything a campaign run needs (see :func:`run_campaign`).

    ``families`` / ``robots`` accept ``"all"`` and comma lists; ``overrides`` are ``--set``
    pairs (controller parameters, ``dt``, ``duration``) applied to every scenario; ``knobs``
    are ``--knob`` values of the scene families (:data:`tunnelqp.scenes.FAMILY_KNOBS`), each
    given to every chosen family that has it.
    """

    out: Path
    families: tuple[str, ...] = ()
    robots: tuple[str, ...] = ("all",)
    episodes: int = 100
    seed: int = 0
    scenes: tuple[str, ...] = ()
    perturb: float = 0.0
    overrides: Mapping[str, Any] = field(default_factory=dict)
    knobs: Mapping[str, Any] = field(default_factory=dict)
    controller: str = "tunnel"
    workers: int | None = None
    scheduler: str | None = None
    progress: bool = True
    report: bool = True
    gallery: int = 6


def _check_numbers(cfg: CampaignConfig) -> None:
    if isinstance(cfg.episodes, bool) or not isinstance(cfg.episodes, int) or cfg.episodes <= 0:
        raise CampaignError(f"--episodes must be an integer > 0, got {cfg.episodes!r}")
    if not isinstance(cfg.seed, int) or cfg.seed < 0:
        raise CampaignError(f"--seed must be an integer >= 0, got {cfg.seed!r}")
    if not (math.isfinite(cfg.perturb) and cfg.perturb >= 0):
        raise CampaignError(f"--perturb must be a number >= 0, got {cfg.perturb!r}")
    if not cfg.families and not cfg.scenes:
        raise CampaignError("give --family (and --robot) or --scenes")


def _check_overrides(overrides: Mapping[str, Any], scenarios: Sequence[Scenario]) -> None:
    """Validate ``--set`` on the first scenario (or a default one) before any work starts."""
    from tunnelqp.params import ControllerParams

    known = set(ControllerParams.field_names()) | set(SCENARIO_OVERRIDES)
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise CampaignError(f"--set {unknown[0]}: unknown parameter; known: "
                            f"{', '.join(sorted(known))}")
    for sc in scenarios[:1]:
        sc.with_overrides(**dict(overrides)).controller_params()
    if not scenarios:
        params = {k: v for k, v in overrides.items() if k not in SCENARIO_OVERRIDES}
        try:
            ControllerParams(**params)
        except TunnelQPError as exc:
            raise CampaignError(f"--set: {exc}") from None


def plan_episodes(cfg: CampaignConfig,
                  scenes: Sequence[tuple[str, Scenario]] | None = None) -> list[EpisodeSpec]:
    """The campaign's episodes, in order (validates families, robots and counts)."""
    _check_numbers(cfg)
    ov = tuple(sorted(dict(cfg.overrides).items()))
    specs: list[EpisodeSpec] = []
    if cfg.families:
        known_f, known_r = families_and_robots()
        fams = _choose(cfg.families, known_f, "family")
        robots = _choose(cfg.robots or ("all",), known_r, "robot")
        knobs = _family_knobs(fams, cfg.knobs)
        combos = [(f, r) for f in fams for r in robots]
        for i in range(cfg.episodes):
            f, r = combos[i % len(combos)]
            specs.append(EpisodeSpec(seed=cfg.seed + i, family=f, robot=r, overrides=ov,
                                     knobs=knobs[f]))
    elif cfg.knobs:
        raise CampaignError("--knob sets a scene family's knob: give --family")
    if cfg.scenes:
        scenes = load_scenes(cfg.scenes) if scenes is None else scenes
        n = cfg.episodes if cfg.perturb > 0 else 1
        for label, sc in scenes:
            for i in range(n):
                specs.append(EpisodeSpec.from_scenario(sc, label, cfg.seed + i, cfg.perturb,
                                                       dict(cfg.overrides)))
    return specs


def _family_knobs(families: Sequence[str], knobs: Mapping[str, Any]
                  ) -> dict[str, tuple[tuple[str, Any], ...]]:
    """The ``--knob`` values each family takes (those it declares), validated.

    Raises
    ------
    CampaignError
        A knob no chosen family declares (the message lists theirs), or a bad value.
    """
    from tunnelqp.scenes import FAMILY_KNOBS
    from tunnelqp.scenes.knobs import resolve_knobs

    declared = {f: set(FAMILY_KNOBS[f]) for f in families}
    unknown = sorted(set(knobs) - set().union(*declared.values()))
    if unknown:
        valid = sorted(set().union(*declared.values()))
        raise CampaignError(f"--knob {unknown[0]}: no chosen family ({', '.join(families)}) "
                            f"has it; their knobs: {', '.join(valid)}")
    out = {}
    for f in families:
        mine = {k: v for k, v in sorted(knobs.items()) if k in declared[f]}
        try:
            resolve_knobs(f, FAMILY_KNOBS[f], mine)
        except TunnelQPError as exc:
            raise CampaignError(f"--knob: {exc}") from None
        out[f] = tuple(mine.items())
    return out


def _digest(d: Mapping[str, Any] | None) -> str:
    return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]


def identity(specs: Sequence[EpisodeSpec], controllers: Sequence[ControllerSpec],
             cfg: CampaignConfig, kind: str = "campaign") -> dict[str, Any]:
    """What decides a campaign's episodes and outcomes (the episode count excluded)."""
    import tunnelqp

    fams = sorted({s.family for s in specs if not s.is_scene})
    robots = sorted({s.robot for s in specs if not s.is_scene})
    scenes = {s.scene: _digest(s.scenario) for s in specs if s.is_scene}
    out = {"kind": kind, "version": tunnelqp.__version__, "families": fams, "robots": robots,
           "seed": cfg.seed, "scenes": dict(sorted(scenes.items())), "perturb": cfg.perturb,
           "overrides": {k: _json_value(v) for k, v in sorted(dict(cfg.overrides).items())},
           "controllers": [[c.name, dict(c.overrides)] for c in controllers]}
    if cfg.knobs:  # only when given, so that directories written before knobs still resume
        out["knobs"] = {k: list(v) if isinstance(v, tuple) else v
                        for k, v in sorted(dict(cfg.knobs).items())}
    return out


def _json_value(v: Any) -> Any:
    """An override value for the JSON manifest: a non-finite float (``--set v_obs_max=.inf``)
    as its ``repr`` (JSON has no infinity), everything else as it is."""
    if isinstance(v, float) and not math.isfinite(v):
        return repr(v)
    if isinstance(v, (list, tuple)):
        return [_json_value(x) for x in v]
    return v


class _Counter:
    """Live counts for the progress bar."""

    def __init__(self) -> None:
        self.counts = {s.value: 0 for s in EpisodeStatus}

    def add(self, row: Mapping[str, Any]) -> None:
        self.counts[row["status"]] = self.counts.get(row["status"], 0) + 1

    def postfix(self) -> dict[str, int]:
        c = self.counts
        return {"reached": c["reached"], "timeout": c["timeout"], "collision": c["collision"],
                "exception": c["exception"]}


def run_items(engine: Engine, items: Sequence[Item], store: CampaignStore, *,
              progress: bool = True, desc: str = "episodes") -> tuple[int, bool]:
    """Run ``items`` on ``engine`` into ``store`` (rows appended, failures saved) with a
    progress bar; returns ``(rows written, interrupted)``."""
    from tqdm import tqdm

    counter = _Counter()
    bar = tqdm(total=len(items), desc=desc, unit="ep", disable=not progress, file=sys.stderr,
               dynamic_ncols=True)
    written = 0
    # a Ctrl-C while a row is being stored (its JSONL line, its failure YAML) is held until
    # the row is complete, so an interrupt never leaves a half-written file or an open one
    in_row, held = [False], [False]

    def on_row(key: str, row: dict[str, Any], yaml_text: str | None) -> None:
        nonlocal written
        in_row[0] = True
        try:
            if store.append(row):
                written += 1
                if yaml_text is not None:
                    store.save_failure(key, yaml_text)
            counter.add(row)
            bar.update(1)
            bar.set_postfix(counter.postfix(), refresh=False)
        finally:
            in_row[0] = False
        if held[0]:
            raise KeyboardInterrupt

    def on_sigint(signum: int, frame: Any) -> None:
        if in_row[0]:
            held[0] = True
        else:
            raise KeyboardInterrupt

    previous = None
    if threading.current_thread() is threading.main_thread() \
            and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        previous = signal.signal(signal.SIGINT, on_sigint)
    interrupted = False
    try:
        engine.run(items, on_row)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
        bar.close()
    return written, interrupted


@dataclass(frozen=True)
class CampaignOutcome:
    """What :func:`run_campaign` did: rows (all in the directory), new ones, interruption."""

    out: Path
    rows: tuple[EpisodeRow, ...]
    new: int
    skipped: int
    interrupted: bool
    report: Path | None = None


def run_campaign(cfg: CampaignConfig, *, engine: Engine | None = None) -> CampaignOutcome:
    """Plan, validate, run and store a campaign; print the summary table.

    All input is validated before anything is written or started: families, robots,
    counts, ``--set``, the controller name, the output directory, the scheduler.  With an
    ``engine`` given (already started) it is used and left open.

    Raises
    ------
    CampaignError, InvalidScenarioError
        Bad input (nothing written).
    """
    _check_numbers(cfg)
    scenes = load_scenes(cfg.scenes) if cfg.scenes else []
    _check_overrides(cfg.overrides, [sc for _, sc in scenes])
    specs = plan_episodes(cfg, scenes)
    resolve_controller(cfg.controller)
    ctrl = ControllerSpec.of(cfg.controller)
    store = CampaignStore(cfg.out, identity(specs, [ctrl], cfg),
                          {"episodes": cfg.episodes, "seed": cfg.seed,
                           "command": " ".join(sys.argv)})
    done = store.check()
    todo: list[Item] = [(s.key, s, ctrl) for s in specs if s.key not in done]
    own = engine is None
    if own:
        engine = Engine(cfg.workers, cfg.scheduler)
        engine.start()  # may raise CampaignError (scheduler); nothing written yet
    assert engine is not None
    try:
        store.open()
        new, interrupted = run_items(engine, todo, store, progress=cfg.progress)
    finally:
        store.close()
        if own:
            engine.close()
    keys = {s.key for s in specs}
    rows = tuple(r for r in read_rows(cfg.out) if r.key in keys)
    print(summary_table(list(rows), markdown=False))
    if interrupted:
        print(f"interrupted: {len(rows)} of {len(specs)} episodes in {cfg.out} "
              "(rerun the same command to resume)", file=sys.stderr)
    report = None
    if cfg.report and not interrupted:
        from tunnelqp.campaign.report import write_report

        report = write_report(cfg.out, gallery=cfg.gallery)
        print(f"report: {report}")
    return CampaignOutcome(out=Path(cfg.out), rows=rows, new=new, skipped=len(done & keys),
                           interrupted=interrupted, report=report)

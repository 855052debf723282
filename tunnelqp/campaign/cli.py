"""The ``campaign``, ``report``, ``sweep`` and ``compare`` subcommands of ``tunnelqp``.

:func:`add_commands` adds them to the main parser's subparsers; each sets ``handler`` (called
with the parsed namespace, returns the exit status).  Dask and the plotting modules are
imported only inside the handlers, so ``tunnelqp --help`` stays fast.  Exit status: 0, 1 when
a collision was found, 2 on bad input (a one-line error from the main entry point), 130 on
Ctrl-C (what finished is kept).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

__all__ = ["add_commands"]


def _overrides(items: list[str], option: str = "--set") -> dict[str, Any]:
    from tunnelqp.params import parse_overrides

    return parse_overrides(items, option)


def _add_engine_args(p: argparse.ArgumentParser) -> None:
    g = p.add_mutually_exclusive_group()
    g.add_argument("--workers", metavar="K", type=int,
                   help="worker processes of the local Dask cluster (default: the core count)")
    g.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="run on an existing Dask scheduler instead of a local cluster")


def _add_episode_args(p: argparse.ArgumentParser, *, episodes_default: int = 100) -> None:
    p.add_argument("--family", action="append", default=[], metavar="F",
                   help="scene family (repeatable, comma list, or 'all')")
    p.add_argument("--robot", action="append", default=[], metavar="R",
                   help="robot model (repeatable, comma list, or 'all'; default all)")
    p.add_argument("--episodes", type=int, default=episodes_default, metavar="N",
                   help=f"episodes (over all families and robots; per scene with --perturb); "
                        f"default {episodes_default}")
    p.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    p.add_argument("--scenes", nargs="+", default=[], metavar="DIR_OR_FILE",
                   help="scenario files, directories of *.yaml, or built-in names")
    p.add_argument("--perturb", type=float, default=0.0, metavar="D",
                   help="perturb the start of each --scenes scenario by up to D m / rad")
    p.add_argument("--set", metavar="KEY=VALUE", action="append", default=[],
                   dest="overrides",
                   help="override a controller parameter (or dt, duration) for every "
                        "episode; YAML value; repeatable")
    p.add_argument("--knob", metavar="KEY=VALUE", action="append", default=[], dest="knobs",
                   help="a scene family knob (e.g. pedestrians=social_force, "
                        "n_obstacles=[5,10]) for every chosen family that has it; YAML value; "
                        "repeatable")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def add_commands(sub: Any) -> None:
    """Register ``campaign``, ``report``, ``sweep`` and ``compare`` on ``sub``."""
    c = sub.add_parser(
        "campaign", help="run many seeded episodes on Dask (resumable)",
        description="Run closed-loop episodes on random scenes of the scene families and/or "
                    "on scenario files, as tasks on a Dask cluster; rows stream into --out "
                    "(episodes.jsonl, episodes.parquet, failures/*.yaml, REPORT.md). "
                    "Rerunning with the same --out resumes.")
    _add_episode_args(c)
    c.add_argument("--out", type=Path, required=True, metavar="DIR", help="output directory")
    c.add_argument("--controller", default="tunnel",
                   help="controller name or package.module:Factory (default tunnel)")
    c.add_argument("--no-report", action="store_true", help="do not write REPORT.md")
    c.add_argument("--gallery", type=int, default=6, metavar="K",
                   help="trajectory thumbnails of the K worst episodes in the report")
    _add_engine_args(c)
    c.set_defaults(handler=_cmd_campaign)

    r = sub.add_parser("report", help="write REPORT.md and plots of a campaign directory",
                       description="Write REPORT.md and PNG plots for a campaign directory.")
    r.add_argument("dir", type=Path, metavar="DIR")
    r.add_argument("--gallery", type=int, default=6, metavar="K",
                   help="trajectory thumbnails of the K worst episodes (re-simulated)")
    r.set_defaults(handler=_cmd_report)

    s = sub.add_parser(
        "sweep", help="grid or optuna search over controller parameters on Dask",
        description="Evaluate controller parameter sets on the same episodes: a grid "
                    "(--param cs=100,300,500 --param N=5,8) or an optuna study (--optimize "
                    "--trials T; --param cs=50:2000 gives a range). Prints a Pareto table "
                    "(reached rate vs median time to goal) and writes sweep.jsonl.")
    _add_episode_args(s, episodes_default=20)
    s.add_argument("--param", action="append", default=[], metavar="NAME=V1,V2|LO:HI",
                   help="parameter values (grid) or range (optimize); repeatable")
    s.add_argument("--optimize", action="store_true", help="optuna study instead of a grid")
    s.add_argument("--trials", type=int, default=20, help="optuna trials (default 20)")
    s.add_argument("--out", type=Path, default=Path("sweep"), metavar="DIR",
                   help="output directory (sweep.jsonl, sweep.md); default ./sweep")
    _add_engine_args(s)
    s.set_defaults(handler=_cmd_sweep)

    m = sub.add_parser(
        "compare", help="the same episodes for several controllers",
        description="Run the same episodes for every controller on the Dask engine; write a "
                    "Markdown and JSON table of per-controller metrics and plots into --out.")
    _add_episode_args(m, episodes_default=50)
    m.add_argument("--controllers", default="tunnel", metavar="A,B,...",
                   help="comma list of controller names or package.module:Factory")
    m.add_argument("--out", type=Path, default=Path("compare"), metavar="DIR",
                   help="output directory (default ./compare)")
    m.add_argument("--figures", type=int, default=3, metavar="K",
                   help="side-by-side trajectory figures of the first K episodes (default 3)")
    _add_engine_args(m)
    m.set_defaults(handler=_cmd_compare)


def _cmd_campaign(args: argparse.Namespace) -> int:
    from tunnelqp.campaign.campaign import CampaignConfig, run_campaign

    cfg = CampaignConfig(
        out=args.out, families=tuple(args.family), robots=tuple(args.robot or ["all"]),
        episodes=args.episodes, seed=args.seed, scenes=tuple(args.scenes),
        perturb=args.perturb, overrides=_overrides(args.overrides),
        knobs=_overrides(args.knobs, "--knob"),
        controller=args.controller, workers=args.workers, scheduler=args.scheduler,
        progress=not args.quiet, report=not args.no_report, gallery=args.gallery)
    outcome = run_campaign(cfg)
    if outcome.interrupted:
        return 130
    return 1 if any(r.collisions for r in outcome.rows) else 0


def _cmd_report(args: argparse.Namespace) -> int:
    from tunnelqp.campaign.report import write_report

    print(f"report: {write_report(args.dir, gallery=args.gallery)}")
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from tunnelqp.campaign.sweep import SweepConfig, run_sweep

    cfg = SweepConfig(
        out=args.out, families=tuple(args.family), robots=tuple(args.robot or ["all"]),
        episodes=args.episodes, seed=args.seed, scenes=tuple(args.scenes),
        perturb=args.perturb, overrides=_overrides(args.overrides),
        knobs=_overrides(args.knobs, "--knob"), params=tuple(args.param),
        optimize=args.optimize, trials=args.trials, workers=args.workers,
        scheduler=args.scheduler, progress=not args.quiet)
    run_sweep(cfg)
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from tunnelqp.campaign.compare import CompareConfig, run_compare

    cfg = CompareConfig(
        out=args.out, controllers=tuple(c.strip() for c in args.controllers.split(",")
                                        if c.strip()),
        families=tuple(args.family), robots=tuple(args.robot or ["all"]),
        episodes=args.episodes, seed=args.seed, scenes=tuple(args.scenes),
        perturb=args.perturb, overrides=_overrides(args.overrides),
        knobs=_overrides(args.knobs, "--knob"), workers=args.workers,
        scheduler=args.scheduler, progress=not args.quiet, figures=args.figures)
    outcome = run_compare(cfg)
    return 130 if outcome.interrupted else 0

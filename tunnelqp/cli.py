"""The ``tunnelqp`` command.

``tunnelqp scenarios`` lists the built-in scenarios; ``tunnelqp run SCENARIO_OR_FILE`` simulates
one with the tunnel-following controller and prints a summary; ``tunnelqp bench`` times the
controller per stage (:mod:`tunnelqp.benchmark`).  Exit status: 0 when the run
is collision-free, 1 when the independent collision check found a collision, 2 on invalid
input (unknown scenario, malformed file, bad ``--set``), with a one-line error message.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from tunnelqp.errors import InvalidScenarioError, TunnelQPError

__all__ = ["main", "parse_overrides"]

PROG = "tunnelqp"


def parse_overrides(items: Sequence[str]) -> dict[str, Any]:
    """``["key=value", ...]`` -> dict, values parsed as YAML (``300``, ``0.5``, ``[250, 2.5]``).

    Raises
    ------
    InvalidScenarioError
        An item without ``=``, an empty key, or a value that is not valid YAML.
    """
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise InvalidScenarioError(f"--set expects key=value, got {item!r}")
        try:
            value = yaml.safe_load(text) if text.strip() else None
        except yaml.YAMLError:
            raise InvalidScenarioError(f"--set {key}: cannot parse value {text!r}") from None
        if value is None:
            raise InvalidScenarioError(f"--set {key}: missing value")
        if isinstance(value, list):
            value = tuple(value)
        out[key] = value
    return out


def _build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Collision-free tunnel-following MPC for mobile robots among moving, "
                    "intersecting, concave obstacles.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    sub.add_parser("scenarios", help="list the built-in scenarios",
                   description="List the built-in scenarios with a one-line description each.")

    run = sub.add_parser(
        "run", help="simulate a scenario with the tunnel controller",
        description="Simulate a built-in scenario (by name) or a scenario YAML file with the "
                    "tunnel-following controller, check every step for collisions "
                    "independently, and print a summary. Exit status 1 on collision.")
    run.add_argument("scenario", metavar="SCENARIO_OR_FILE",
                     help="built-in scenario name (see `tunnelqp scenarios`) or a .yaml path")
    run.add_argument("--out", metavar="DIR", type=Path,
                     help="write figures of the run into DIR")
    run.add_argument("--gif", action="store_true",
                     help="also write an animation SCENARIO.gif (into --out DIR, else the "
                          "current directory)")
    run.add_argument("--json", metavar="FILE", type=Path,
                     help="write the result (with the obstacle polygons per step) as JSON")
    run.add_argument("--set", metavar="KEY=VALUE", action="append", default=[],
                     dest="overrides",
                     help="override a controller parameter (or dt, duration); the value is "
                          "YAML, e.g. --set N=8 --set R=[250,2.5] --set make_convex=false; "
                          "repeatable")
    run.add_argument("--duration", metavar="T", type=float,
                     help="simulated time limit [s] (default: the scenario's)")
    run.add_argument("--quiet", action="store_true", help="no progress bar")

    sub.add_parser(
        "bench", help="time the controller per stage (median/p99/max)", add_help=False,
        description="Time the controller per stage on the built-in scenarios and on random "
                    "scenes of growing obstacle count; `tunnelqp bench --help` for options.")
    from tunnelqp.campaign.cli import add_commands  # campaign, report, sweep, compare

    add_commands(sub)
    return parser


def _cmd_scenarios() -> int:
    from tunnelqp.scenarios import list_scenarios

    items = list_scenarios()
    width = max((len(n) for n, _ in items), default=0)
    for name, desc in items:
        print(f"{name:<{width}}  {desc}")
    return 0


def _fmt_clearance(c: float) -> str:
    return "n/a (no obstacles)" if not math.isfinite(c) else f"{c:.4f} m"


def _stage_degradations(infos: Sequence[Any]) -> dict[str, int]:
    """Count steps whose stage degraded (the input may still be the MPC's), per stage and status.

    Reads the structured ``stages`` of the step summaries (``status``, ``degraded``).
    """
    out: dict[str, int] = {}
    for info in infos:
        stages = (info.get("stages") or {}) if isinstance(info, dict) else {}
        for stage, st in stages.items():
            if st.get("degraded"):
                key = f"{stage} {st.get('status')}"
                out[key] = out.get(key, 0) + 1
    return out


def _print_summary(scenario: Any, result: Any) -> None:
    steps = len(result.inputs)
    if result.reached:
        head = f"reached the goal at t = {result.time_to_goal:.2f} s"
    elif result.status == "aborted":
        head = f"aborted at t = {result.times[-1]:.2f} s: {result.message}"
    else:
        head = f"did not reach the goal within {result.times[-1]:.2f} s"
    print(f"{scenario.name}: {head} ({steps} steps, wall time {result.wall_time:.2f} s)")
    print(f"  collisions     {len(result.collisions)}")
    for c in result.collisions[:5]:
        print(f"    t = {c['time']:.2f} s  {c['obstacle']}  depth {c['depth']:.4f} m  "
              f"({c['kind']})")
    if len(result.collisions) > 5:
        print(f"    ... and {len(result.collisions) - 5} more")
    print(f"  fallbacks      {result.fallbacks} of {steps} steps")
    degraded = _stage_degradations(result.infos)
    if degraded:
        print("  degraded       " + ", ".join(f"{k} {v}" for k, v in degraded.items()))
    print(f"  min clearance  {_fmt_clearance(result.min_clearance)}")
    if result.clipped:
        print(f"  clipped inputs {result.clipped} steps")
    timing = result.timing_summary()
    if timing:
        print("  per-step wall time [ms]   median      p99      max")
        for stage, s in timing.items():
            print(f"    {stage:<20} {1e3 * s['median']:9.2f} {1e3 * s['p99']:8.2f} "
                  f"{1e3 * s['max']:8.2f}")


def _cmd_run(args: argparse.Namespace) -> int:
    from tunnelqp.controller import TunnelController
    from tunnelqp.scenarios import load_scenario
    from tunnelqp.simulation import simulate

    scenario = load_scenario(args.scenario)
    overrides = parse_overrides(args.overrides)
    if overrides:
        scenario = scenario.with_overrides(**overrides)
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise InvalidScenarioError(f"--duration must be a number > 0, got {args.duration}")
    params = scenario.controller_params()
    controller = TunnelController(scenario.robot, params)
    want_figures = bool(args.out or args.gif)
    result = simulate(scenario, controller, duration=args.duration, progress=not args.quiet,
                      keep_infos=want_figures, record_obstacles=bool(args.json))
    _print_summary(scenario, result)
    if args.json:
        result.to_json(args.json)
        print(f"  result written to {args.json}")
    if want_figures:
        from tunnelqp import plotting

        out_dir = args.out if args.out is not None else Path.cwd()
        out_dir.mkdir(parents=True, exist_ok=True)
        if args.out is not None:
            paths = plotting.save_run_figures(scenario, result, out_dir)
            for p in paths or ():
                print(f"  figure {p}")
        if args.gif:
            gif = out_dir / f"{scenario.name}.gif"
            plotting.animate(result, gif, scenario=scenario)
            print(f"  animation {gif}")
    return 1 if result.collisions else 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``tunnelqp`` console script; returns the exit status."""
    parser = _build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["bench"]:  # its own option parser (shared with scripts/bench_step.py)
        from tunnelqp.benchmark import main as bench_main

        try:
            return bench_main(argv[1:])
        except SystemExit as exc:
            return int(exc.code) if isinstance(exc.code, int) else 2
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help (0) or a usage error (2)
        return int(exc.code) if isinstance(exc.code, int) else 2
    if args.command is None:
        parser.print_help()
        return 2
    try:
        if args.command == "scenarios":
            return _cmd_scenarios()
        if hasattr(args, "handler"):  # the subcommands of tunnelqp.campaign.cli
            return args.handler(args)
        return _cmd_run(args)
    except (TunnelQPError, FileNotFoundError, IsADirectoryError, PermissionError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"{PROG}: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

"""The ``tunnelqp`` command.

``tunnelqp scenarios`` lists the built-in scenarios; ``tunnelqp run SCENARIO_OR_FILE`` simulates
one with the tunnel-following controller and prints a summary; ``tunnelqp bench`` times the
controller per stage (:mod:`tunnelqp.benchmark`).  Exit status: 0 when the run
is collision-free, 1 when the independent collision check found a collision, 2 on invalid
input (unknown scenario, malformed file, bad ``--set``, unwritable output), with a one-line
error message on stderr and never a traceback.

Subcommands live in :data:`COMMANDS`; another module adds one with a single
:func:`register_command` line (name, help, ``run(args)``, ``setup(parser)``).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tunnelqp.errors import TunnelQPError
from tunnelqp.params import parse_overrides

__all__ = ["COMMANDS", "Command", "UsageError", "main", "parse_overrides", "register_command"]

PROG = "tunnelqp"


class UsageError(Exception):
    """A command-line mistake found before any work (a bad --out path, ...): exit status 2."""


class _Parser(argparse.ArgumentParser):
    """``ArgumentParser`` whose usage errors are one line (``tunnelqp: error: ...``), exit 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{PROG}: error: {message} (see `{self.prog} --help`)\n")


@dataclass(frozen=True)
class Command:
    """A subcommand: ``setup(parser)`` adds its options, ``run(args) -> exit status``."""

    name: str
    help: str
    run: Callable[[argparse.Namespace], int]
    setup: Callable[[argparse.ArgumentParser], None] | None = None
    description: str | None = None


#: The subcommands, in ``--help`` order; :func:`register_command` adds one.
COMMANDS: dict[str, Command] = {}


def register_command(name: str, help: str, run: Callable[[argparse.Namespace], int], *,
                     setup: Callable[[argparse.ArgumentParser], None] | None = None,
                     description: str | None = None) -> None:
    """Add the subcommand ``tunnelqp NAME``, e.g.::

        register_command("campaign", "run a seeded campaign", campaign.cli_run,
                         setup=campaign.cli_setup)

    ``run`` raises a :class:`~tunnelqp.errors.TunnelQPError` (or :class:`UsageError`) for bad
    input; :func:`main` prints it as one line and exits with status 2.
    """
    if name in COMMANDS:
        raise ValueError(f"subcommand {name!r} is already registered")
    COMMANDS[name] = Command(name, help, run, setup, description)


EPILOG = ("exit status: 0 = finished without collision, 1 = the independent collision check "
          "found a collision, 2 = invalid input or usage (one-line message on stderr), "
          "130 = interrupted")


def _build_parser() -> argparse.ArgumentParser:
    from tunnelqp import __version__

    parser = _Parser(
        prog=PROG,
        description="Collision-free tunnel-following MPC for mobile robots among moving, "
                    "intersecting, concave obstacles.",
        epilog=EPILOG,
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for cmd in COMMANDS.values():
        p = sub.add_parser(cmd.name, help=cmd.help, description=cmd.description or cmd.help,
                           epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
        if cmd.setup is not None:
            cmd.setup(p)
        p.set_defaults(_run=cmd.run)
    from tunnelqp.campaign.cli import add_commands  # campaign, report, sweep, compare

    add_commands(sub)  # their parsers carry a ``handler`` instead of ``_run``
    return parser


def _setup_run(run: argparse.ArgumentParser) -> None:
    run.add_argument("scenario", metavar="SCENARIO_OR_FILE",
                     help="built-in scenario name (see `tunnelqp scenarios`; a built-in name "
                          "wins over a file or directory of that name in the working "
                          "directory: write ./NAME for the file; builtin:NAME forces the "
                          "built-in) or the path of a scenario .yaml file")
    run.add_argument("--out", metavar="DIR", type=Path,
                     help="write figures of the run into DIR (created if missing)")
    run.add_argument("--gif", action="store_true",
                     help="also write an animation SCENARIO.gif (into --out DIR, else the "
                          "current directory)")
    run.add_argument("--json", metavar="FILE", type=Path,
                     help="write the result (with the obstacle polygons per step) as JSON")
    run.add_argument("--set", metavar="KEY=VALUE", action="append", default=[],
                     dest="overrides",
                     help="override a controller parameter (or dt, duration); the value is "
                          "YAML 1.2, e.g. --set N=8 --set cs=1e3 --set R=[250,2.5] "
                          "--set make_convex=false; repeatable")
    run.add_argument("--duration", metavar="T", type=float,
                     help="simulated time limit [s] (default: the scenario's)")
    run.add_argument("--quiet", action="store_true", help="no progress bar")

def _cmd_scenarios() -> int:
    from tunnelqp.scenarios import list_scenarios

    items = list_scenarios()
    width = max((len(n) for n, _ in items), default=0)
    for name, desc in items:
        print(f"{name:<{width}}  {desc}")
    return 0


def _fmt_clearance(c: float) -> str:
    return "n/a (no obstacles)" if not math.isfinite(c) else f"{c:.4f} m"


def stage_degradations(infos: Sequence[Any]) -> dict[str, int]:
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
        if result.message:
            head += f": {result.message}"
    print(f"{scenario.name}: {head} ({steps} steps, wall time {result.wall_time:.2f} s)")
    print(f"  collisions     {len(result.collisions)}")
    for c in result.collisions[:5]:
        print(f"    t = {c['time']:.2f} s  {c['obstacle']}  depth {c['depth']:.4f} m  "
              f"({c['kind']})")
    if len(result.collisions) > 5:
        print(f"    ... and {len(result.collisions) - 5} more")
    counts = result.contact_counts()
    print(f"  contacts       {len(result.contacts)} in continuous time "
          f"(robot's fault {counts['robot_fault']}, obstacle's fault "
          f"{counts['obstacle_fault']}; holds {'on' if result.holds_enforced else 'off'})")
    for c in result.contacts[:5]:
        print(f"    t = {c.time:.2f}-{c.end:.2f} s  {c.obstacle}  depth {c.depth:.4f} m  "
              f"{c.cls.value} (approach: robot {c.robot_approach:.2f} m/s, obstacle "
              f"{c.obstacle_approach:.2f} m/s)")
    if len(result.contacts) > 5:
        print(f"    ... and {len(result.contacts) - 5} more")
    print(f"  fallbacks      {result.fallbacks} of {steps} steps")
    degraded = stage_degradations(result.infos)
    if degraded:
        print("  degraded       " + ", ".join(f"{k} {v}" for k, v in degraded.items()))
    if result.over_budget:
        per = ", ".join(f"{k} {v}" for k, v in result.over_budget_by_stage().items())
        print(f"  over budget    {result.over_budget} of {steps} steps ({per})")
    print(f"  min clearance  {_fmt_clearance(result.min_clearance)}")
    if result.clipped:
        print(f"  clipped inputs {result.clipped} steps")
    timing = result.timing_summary()
    if timing:
        print("  per-step wall time [ms]   median      p99      max")
        for stage, s in timing.items():
            print(f"    {stage:<20} {1e3 * s['median']:9.2f} {1e3 * s['p99']:8.2f} "
                  f"{1e3 * s['max']:8.2f}")


def _check_outputs(args: argparse.Namespace) -> None:
    """Refuse output paths that cannot be written, before the (long) run."""
    if args.out is not None and args.out.exists() and not args.out.is_dir():
        raise UsageError(f"--out {args.out}: exists and is not a directory")
    if args.json is not None:
        if args.json.is_dir():
            raise UsageError(f"--json {args.json}: is a directory")
        if not args.json.resolve().parent.is_dir():
            raise UsageError(f"--json {args.json}: directory {args.json.parent} does not exist")
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise UsageError(f"--duration must be a number > 0, got {args.duration}")


def _cmd_run(args: argparse.Namespace) -> int:
    from tunnelqp.controller import TunnelController
    from tunnelqp.scenarios import load_scenario
    from tunnelqp.simulation import simulate

    _check_outputs(args)
    scenario = load_scenario(args.scenario)
    overrides = parse_overrides(args.overrides)
    if overrides:
        scenario = scenario.with_overrides(**overrides)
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


def _cmd_bench(args: argparse.Namespace) -> int:
    from tunnelqp.benchmark import run

    return run(args)


def _setup_bench(parser: argparse.ArgumentParser) -> None:
    from tunnelqp.benchmark import add_arguments

    add_arguments(parser)


register_command("scenarios", "list the built-in scenarios", lambda args: _cmd_scenarios(),
                 description="List the built-in scenarios with a one-line description each.")
register_command(
    "run", "simulate a scenario with the tunnel controller", _cmd_run, setup=_setup_run,
    description="Simulate a built-in scenario (by name) or a scenario YAML file with the "
                "tunnel-following controller, check every step for collisions "
                "independently, and print a summary. Exit status 1 on collision.")
register_command(
    "bench", "time the controller per stage (median/p99/max)", _cmd_bench, setup=_setup_bench,
    description="Time the controller per stage on the built-in scenarios and on random "
                "scenes of growing obstacle count (the first run of each scenario warms the "
                "numba cache and the solver; timings are taken over a second run).")


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip()
    first = text.splitlines()[0] if text else ""
    return first or type(exc).__name__


def _show_warning(message: Warning | str, category: type[Warning], filename: str, lineno: int,
                  file: Any = None, line: str | None = None) -> None:
    """Warnings as one line each, ``tunnelqp: warning: ...`` (no source line)."""
    text = _one_line(message) if isinstance(message, BaseException) else str(message)
    text = text.removeprefix(f"{PROG}: ")
    print(f"{PROG}: warning: {text}", file=sys.stderr)


def _dispatch(argv: list[str]) -> int:
    parser = _build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help / --version (0) or a usage error (2)
        return int(exc.code) if isinstance(exc.code, int) else 2
    if args.command is None:
        parser.print_help()
        return 2
    try:
        run = getattr(args, "_run", None) or args.handler  # handler: tunnelqp.campaign.cli
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            return int(run(args))
    except (BrokenPipeError, KeyboardInterrupt):
        raise
    except (TunnelQPError, UsageError) as exc:
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except OSError as exc:  # unreadable / unwritable files
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        print(f"{PROG}: error: {where}{exc.strerror or _one_line(exc)}", file=sys.stderr)
        return 2
    except Exception as exc:
        if os.environ.get("TUNNELQP_DEBUG"):
            raise
        print(f"{PROG}: internal error: {type(exc).__name__}: {_one_line(exc)} (set "
              "TUNNELQP_DEBUG=1 for the traceback; please report it)", file=sys.stderr)
        return 2


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``tunnelqp`` console script and ``python -m tunnelqp``.

    Returns the exit status (see ``EPILOG``).  A closed pipe (``tunnelqp scenarios | head -1``)
    ends quietly with status 141 (128 + SIGPIPE, what a shell reports for a killed writer).
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        code = _dispatch(argv)
        sys.stdout.flush()
        return code
    except BrokenPipeError:
        # the reader went away: send what is still buffered to /dev/null so that the
        # interpreter's final flush does not raise again (Python docs, "Note on SIGPIPE")
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

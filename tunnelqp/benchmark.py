"""Controller step timing: per stage and in total, per scenario and versus obstacle count.

The MPC stage must stay flat as obstacles are added: it never sees them.  Used by
``tunnelqp bench`` and ``scripts/bench_step.py``::

    tunnelqp bench                       # every built-in scenario + 5..100 random obstacles
    tunnelqp bench --json out.json
    tunnelqp bench --scenarios corridor static --obstacles 5 20 50

The first run of each scenario warms the numba cache and the solver; timings are taken over the
closed-loop steps of a second run.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

STAGES = ("workspace", "path", "mpc", "total")


def _stats(values: list[float]) -> dict[str, float]:
    """Median, p99 and max of wall times given in seconds, in milliseconds."""
    a = np.asarray(values, dtype=float) * 1e3
    if a.size == 0:
        return {"median_ms": float("nan"), "p99_ms": float("nan"), "max_ms": float("nan"), "n": 0}
    return {
        "median_ms": float(np.median(a)),
        "p99_ms": float(np.percentile(a, 99)),
        "max_ms": float(a.max()),
        "n": int(a.size),
    }


def _stage_stats(infos) -> dict[str, dict[str, float]]:
    out = {}
    for stage in STAGES:
        out[stage] = _stats([i["timings"][stage] for i in infos if stage in i.get("timings", {})])
    return out


def bench_scenario(name: str, repeats: int) -> dict:
    """Closed-loop run(s) of a built-in scenario; per-stage step-time statistics in ms.

    The first run warms up (kernel loading, solver set-up) and is not timed; ``repeats`` timed
    runs follow, each with a fresh controller.
    """
    from tunnelqp.controller import TunnelController
    from tunnelqp.scenarios import load_scenario
    from tunnelqp.simulation import simulate

    sc = load_scenario(name)
    infos = []
    result = None
    for _ in range(repeats + 1):  # the first run warms up (JIT cache, solver workspace)
        ctrl = TunnelController(sc.robot, sc.controller_params())
        result = simulate(sc, ctrl)
        infos_run = list(result.infos)
        if _ > 0:
            infos.extend(infos_run)
    return {
        "scenario": name,
        "steps": len(infos),
        "reached": bool(result.reached),
        "collisions": len(result.collisions),
        "stages": _stage_stats(infos),
    }


def random_static_scene(n: int, rng: np.random.Generator):
    """n intersecting circles, ellipses and polygons in a box, robot and goal on opposite sides."""
    import shapely

    from tunnelqp.obstacles import Circle, Ellipse, Polygon

    size = 4.0 + 1.2 * np.sqrt(n)
    obstacles = []
    start, goal = np.array([-1.0, size / 2]), np.array([size + 1.0, size / 2])
    while len(obstacles) < n:
        c = rng.uniform(0.5, size - 0.5, 2)
        kind = rng.integers(3)
        if kind == 0:
            o = Circle(c, rng.uniform(0.2, 0.6))
        elif kind == 1:
            o = Ellipse(c, rng.uniform(0.2, 0.7, 2), angle=rng.uniform(0, np.pi))
        else:
            k = rng.integers(4, 8)
            ang = np.sort(rng.uniform(0, 2 * np.pi, k))
            rad = rng.uniform(0.3, 0.8, k)
            verts = c + np.c_[rad * np.cos(ang), rad * np.sin(ang)]
            if not shapely.Polygon(verts).is_valid:
                continue
            o = Polygon(verts)
        if o.at(0.0).distance(shapely.Point(start)) < 1.0:
            continue
        if o.at(0.0).distance(shapely.Point(goal)) < 1.0:
            continue
        obstacles.append(o)
    return obstacles, start, goal


def bench_obstacle_count(counts: list[int], steps: int, seed: int) -> list[dict]:
    """Per-stage step times on random static scenes of each obstacle count (unicycle).

    ``steps`` closed-loop steps per scene; the first is not timed.  The MPC stage never sees
    the obstacles, so its time must not grow with the count.
    """
    from tunnelqp.controller import TunnelController
    from tunnelqp.robots import Unicycle

    rng = np.random.default_rng(seed)
    rows = []
    for n in counts:
        obstacles, start, goal = random_static_scene(n, rng)
        robot = Unicycle(0.25)
        dilated = [o.dilate(robot.radius).at(0.0) for o in obstacles]
        ctrl = TunnelController(robot)
        x = robot.initial_state(start, float(np.arctan2(*(goal - start)[::-1])))
        infos = []
        for k in range(steps):
            u, info = ctrl.step(x, dilated, goal, k * ctrl.params.dt)
            x = robot.f(x, u, ctrl.params.dt)
            if k > 0:
                infos.append({"timings": info.timings})
        rows.append({"obstacles": n, "steps": len(infos), "stages": _stage_stats(infos)})
    return rows


def _machine() -> dict:
    import os

    return {
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
    }


def add_arguments(ap: argparse.ArgumentParser) -> None:
    """The options of ``tunnelqp bench`` (shared with ``scripts/bench_step.py``)."""
    ap.add_argument("--scenarios", nargs="*", default=None, help="scenario names (default: all)")
    ap.add_argument("--obstacles", nargs="*", type=int, default=[5, 10, 20, 50, 100])
    ap.add_argument("--steps", type=int, default=40, help="steps per obstacle-count scene")
    ap.add_argument("--repeats", type=int, default=1, help="timed runs per scenario")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", metavar="FILE", help="also write the results as JSON")


def main(argv: list[str] | None = None) -> int:
    """``scripts/bench_step.py``: print the tables, optionally write JSON."""
    ap = argparse.ArgumentParser(
        prog="bench_step.py", description=__doc__,
        formatter_class=argparse.RawTextHelpFormatter,
    )
    add_arguments(ap)
    return run(ap.parse_args(argv))


def run(args: argparse.Namespace) -> int:
    """Run the benchmark of parsed :func:`add_arguments` options (``tunnelqp bench``).

    Raises
    ------
    InvalidScenarioError
        An unknown scenario name (checked before anything runs).
    InvalidParameterError
        A count below 1, or a ``--json`` file whose directory does not exist.
    """
    from tunnelqp.errors import InvalidParameterError
    from tunnelqp.scenarios import list_scenarios, load_scenario

    for name in ("steps", "repeats"):
        if getattr(args, name) < 1:
            raise InvalidParameterError(f"--{name} must be >= 1, got {getattr(args, name)}")
    if any(n < 1 for n in args.obstacles or ()):
        raise InvalidParameterError(f"--obstacles counts must be >= 1, got {args.obstacles}")
    if args.json and not Path(args.json).resolve().parent.is_dir():
        raise InvalidParameterError(f"--json {args.json}: directory does not exist")
    for n in args.scenarios or ():
        load_scenario(n)  # fail before the first (long) run

    names = args.scenarios if args.scenarios is not None else [n for n, _ in list_scenarios()]
    t0 = time.perf_counter()
    scen = [bench_scenario(n, args.repeats) for n in names]
    growth = bench_obstacle_count(args.obstacles, args.steps, args.seed) if args.obstacles else []

    print(f"machine: {_machine()}")
    hdr = f"{'scenario':<18}{'steps':>6}{'ok':>4}" + "".join(
        f"{s + ' med/p99/max [ms]':>30}" for s in STAGES
    )
    print(hdr)
    for row in scen:
        cells = "".join(
            "{:>30}".format(
                f"{row['stages'][s]['median_ms']:.2f}/{row['stages'][s]['p99_ms']:.2f}/"
                f"{row['stages'][s]['max_ms']:.2f}"
            )
            for s in STAGES
        )
        ok = "y" if row["reached"] and not row["collisions"] else "n"
        print(f"{row['scenario']:<18}{row['steps']:>6}{ok:>4}{cells}")
    if growth:
        print("\nobstacle count (random static scenes, unicycle), median/p99 [ms]")
        print(f"{'n':>5}" + "".join(f"{s:>20}" for s in STAGES))
        for row in growth:
            cells = "".join(
                "{:>20}".format(
                    f"{row['stages'][s]['median_ms']:.2f}/{row['stages'][s]['p99_ms']:.2f}"
                )
                for s in STAGES
            )
            print(f"{row['obstacles']:>5}{cells}")
    print(f"\n(wall time {time.perf_counter() - t0:.1f} s)")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"machine": _machine(), "scenarios": scen, "growth": growth}, fh, indent=2)
    return 0

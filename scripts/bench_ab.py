#!/usr/bin/env python
"""Old / new A/B of the controller step and the cold workspace call, alternating subprocesses.

Each round runs this script once per repository (``PYTHONPATH=REPO``, the order rotated every
round) and records per step of closed-loop runs (``corridor``, ``static``, 50 and 100 random
obstacles): the thread CPU time of the whole ``TunnelController.step`` call, its wall time, the
stages' times (``info.timings``, as ``scripts/bench_step.py`` reports them), the glue (the
call's wall time minus its three stages; its CPU time minus them with ``--clock cpu``), and how
many steps overran a stage budget or got a world cut short by it; and the thread CPU and wall
time of cold ``modify_workspace`` calls (a fresh cache) with their phases, on the scenes of
``scripts/bench_workspace.py`` (``corridor`` at t = 0, 100 random obstacles).  It prints the
median of the rounds' medians, p99 and max over all samples, and the median over rounds of the
per-round ratios: on a loaded machine the ratio of runs close in time is the steadier measure.
Code before the ``world`` package (``tunnelqp.workspace``) is called through its own API.

``--clock cpu`` measures every version's budgets in thread CPU time (the worker sets
``time.perf_counter = time.thread_time`` before importing tunnelqp, which reaches code
before ``tunnelqp.clock`` as well): on a loaded machine the wall-clock budgets make worlds
fall back at different steps in different runs, so the versions do different work; with
it the stage columns are thread CPU too.  ``--clock frozen``: no budget ever runs out, so
versions whose decisions are the same do the same work step for step (the step's CPU time
is then the one measure; the stage columns read 0).  The tail table gives, per scene, the stages of
the steps at or above each version's p99 of the step's CPU time (where the tail goes).
``--episodes`` adds campaign episodes (``tunnelqp.scenes.random_scene`` + ``simulate``, the
scene's own parameters), their steps pooled under ``episodes`` and by family under
``episodes FAMILY``: the campaign's tail in the same alternation (versions before the scene
families skip it).

Usage::

    python scripts/bench_ab.py old=/path/to/old new=/path/to/new [--rounds 8] [--json F]
        [--only step|workspace] [--clock wall|cpu|frozen] [--episodes F/R/S,F/R/S,...]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
#: The wall clock, kept before ``--clock cpu`` replaces ``time.perf_counter``.
_WALL = time.perf_counter


def _frozen() -> float:
    """A clock that never advances (``--clock frozen``)."""
    return 0.0


def _step_samples(reps: int, episodes: tuple[str, ...] = ()) -> dict:
    from tunnelqp.benchmark import random_static_scene
    from tunnelqp.controller import TunnelController
    from tunnelqp.robots import Unicycle
    from tunnelqp.scenarios import load_scenario
    from tunnelqp.simulation import simulate

    out: dict = {}
    cpu_clock = time.perf_counter is time.thread_time  # --clock cpu: stages in CPU time

    def record(key, info, cpu, wall):
        d = out.setdefault(key, {k: [] for k in ("cpu", "wall", "workspace", "path", "mpc",
                                                 "glue")})
        st = [info.timings.get(s, 0.0) for s in ("workspace", "path", "mpc")]
        for k, v in zip(("cpu", "wall", "workspace", "path", "mpc", "glue"),
                        (cpu, wall, *st, (cpu if cpu_clock else wall) - sum(st)), strict=True):
            d[k].append(v * 1e3)

    for name in ("corridor", "static"):
        sc = load_scenario(name)
        for k in range(reps + 1):  # the first run warms up
            ctrl = TunnelController(sc.robot, sc.controller_params())
            step = ctrl.step

            def timed(*a, step=step, k=k, name=name):
                c, w = time.thread_time(), _WALL()
                u, info = step(*a)
                if k:
                    record(name, info, time.thread_time() - c, _WALL() - w)
                return u, info

            ctrl.step = timed
            simulate(sc, ctrl)
    robot = Unicycle(0.25)
    for n in (50, 100):
        obstacles, start, goal = random_static_scene(n, np.random.default_rng(0))
        dil = [o.dilate(robot.radius).at(0.0) for o in obstacles]
        for r in range(2):
            ctrl = TunnelController(robot)
            x = robot.initial_state(start, float(np.arctan2(*(goal - start)[::-1])))
            for k in range(40):
                c, w = time.thread_time(), _WALL()
                u, info = ctrl.step(x, dil, goal, k * ctrl.params.dt)
                if r and k:  # the closed loop after the first (cold) step
                    record(f"random{n}", info, time.thread_time() - c,
                           _WALL() - w)
                    tally = out.setdefault("over_budget", {}).setdefault(f"random{n}", {})
                    for what, hit in (("steps", True), ("stage over budget",
                                                        bool(getattr(info, "over_budget", False))),
                                      ("world over_budget",
                                       bool(getattr(info.world, "over_budget", False)))):
                        tally[what] = tally.get(what, 0) + int(hit)
                x = robot.f(x, u, ctrl.params.dt)
    try:
        from tunnelqp.scenes import random_scene
    except ImportError:  # before the scene families: no campaign episodes
        return out
    for spec in episodes:  # campaign episodes (family/robot/seed), every step pooled
        family, kind, seed = spec.split("/")
        sc = random_scene(family, kind, int(seed))
        ctrl = TunnelController(sc.robot, sc.controller_params())
        step = ctrl.step

        def timed(*a, step=step, family=family):
            c, w = time.thread_time(), _WALL()
            u, info = step(*a)
            cpu, wall = time.thread_time() - c, _WALL() - w
            record("episodes", info, cpu, wall)
            record(f"episodes {family}", info, cpu, wall)  # and pooled by family
            return u, info

        ctrl.step = timed
        simulate(sc, ctrl)
    return out


def _workspace_samples() -> dict:
    sys.path.insert(0, str(HERE))
    import bench_workspace as bw

    try:
        from tunnelqp.world import WorldCache, modify_workspace

        def cold(obs, p, g, budget):
            return modify_workspace(obs, p, g, budget=budget, cache=WorldCache())
    except ImportError:  # before the world package
        from tunnelqp.workspace import modify_workspace

        def cold(obs, p, g, budget):
            return modify_workspace(obs, p, g, budget=budget)

    suites = {"corridor0": (bw.corridor_scene()[:1], 60),
              "random100": (bw.random_scenes(100, count=5), 2)}
    obs, p, g = suites["corridor0"][0][0]
    cold(obs, p, g, 0.02)  # kernel loading
    out = {}
    for name, (scenes, rep) in suites.items():
        for budget in (0.02, 1.0):
            d = {k: [] for k in ("cpu", "wall", "rho", "starify", "rest")}
            statuses: dict = {}
            for _ in range(rep):
                for obs, p, g in scenes:
                    c, t = time.thread_time(), _WALL()
                    w = cold(obs, p, g, budget)
                    d["cpu"].append((time.thread_time() - c) * 1e3)
                    d["wall"].append((_WALL() - t) * 1e3)
                    # the call's phases (wall): clearance + references + connectivity,
                    # cluster-and-starify (or the fallback), the rest (route, result)
                    tm = w.timings
                    d["rho"].append(tm.get("rho", 0.0) * 1e3)
                    d["starify"].append(tm.get("starify", 0.0) * 1e3)
                    d["rest"].append((tm.get("total", 0.0) - tm.get("rho", 0.0)
                                      - tm.get("starify", 0.0)) * 1e3)
                    k = str(w.status).split()[0]
                    if getattr(w, "over_budget", False):
                        k += "+over_budget"
                    if d["wall"][-1] > budget * 1e3:
                        k += "+wall>budget"
                    statuses[k] = statuses.get(k, 0) + 1
            out[f"{name}@{budget:g}"] = {**d, "statuses": statuses}
    return out


def _worker(path: str, only: str, clock: str = "wall", episodes: tuple[str, ...] = ()) -> None:
    if clock == "cpu":  # before tunnelqp is imported: its clocks read time.perf_counter
        time.perf_counter = time.thread_time
    elif clock == "frozen":  # no budget runs out: every version does its complete work
        time.perf_counter = _frozen
    out = {"step": _step_samples(2, episodes) if only != "workspace" else {},
           "workspace": _workspace_samples() if only != "step" else {}}
    Path(path).write_text(json.dumps(out))


def _table(rows: dict, names: list[str], measures: list[str]) -> None:
    """rows[name][round][key][measure] -> samples; print median/p99/max and ratios."""
    first, last = names[0], names[-1]
    print(f"| key | measure | {' | '.join(names)} | {last}/{first} |")
    print("|---|---|" + "---|" * (len(names) + 1))
    keys = list(rows[last][0])
    for key in keys:
        have = [n for n in names if key in rows[n][0]]  # (old code: no campaign episodes)
        for m in measures:
            if m not in rows[last][0][key]:
                continue
            cells, per = [], {}
            for n in names:
                if n not in have:
                    cells.append("-")
                    continue
                per[n] = [float(np.median(r[key][m])) for r in rows[n]]
                allv = np.concatenate([r[key][m] for r in rows[n]])
                cells.append(f"{np.median(per[n]):.3f} / {np.percentile(allv, 99):.2f} / "
                             f"{allv.max():.2f}")
            ratios = [a / b for a, b in zip(per[last], per[have[0]], strict=True) if b]
            ratio = f"{np.median(ratios):.2f}" if ratios else "-"  # (stages 0 when frozen)
            print(f"| {key} | {m} | {' | '.join(cells)} | {ratio} ({last}/{have[0]}) |")


def _tail(rows: dict, names: list[str]) -> None:
    """Per scene and version: the steps whose CPU time is at least that version's p99 over
    all rounds, their count and the median of their stages (ms)."""
    print("\nTail: steps at or above the version's p99 of step CPU (median of their stages)\n")
    print("| key | version | p99 cpu | steps | cpu | workspace | path | mpc | glue |")
    print("|---|---|---|---|---|---|---|---|---|")
    for key in rows[names[-1]][0]:
        for n in (n for n in names if key in rows[n][0]):
            allv = {m: np.concatenate([r[key][m] for r in rows[n]])
                    for m in ("cpu", "workspace", "path", "mpc", "glue")}
            p99 = float(np.percentile(allv["cpu"], 99))
            sel = allv["cpu"] >= p99
            cells = " | ".join(f"{np.median(allv[m][sel]):.2f}"
                               for m in ("cpu", "workspace", "path", "mpc", "glue"))
            print(f"| {key} | {n} | {p99:.2f} | {int(sel.sum())} | {cells} |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("repos", nargs="*", help="NAME=PATH, oldest first (the ratio is last/first)")
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--json", default=None, help="write all samples to this file")
    ap.add_argument("--only", choices=("step", "workspace"), default=None,
                    help="run only the closed-loop steps or only the cold workspace calls")
    ap.add_argument("--clock", choices=("wall", "cpu", "frozen"), default="wall",
                    help="the budgets' clock in every version (cpu: thread CPU time; frozen: "
                    "never advances, so versions with the same decisions do the same work; "
                    "the stage columns are then 0)")
    ap.add_argument("--episodes", default="",
                    help="comma-separated campaign episodes family/robot/seed, run with the "
                    "scene's parameters, their steps pooled as 'episodes' (versions with "
                    "tunnelqp.scenes only)")
    ap.add_argument("--worker", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        _worker(args.worker, args.only, args.clock,
                tuple(e for e in args.episodes.split(",") if e))
        return 0
    repos = [r.split("=", 1) for r in args.repos]
    if len(repos) < 2 or any(len(r) != 2 for r in repos):
        ap.error("give at least two NAME=PATH repositories")
    names = [n for n, _ in repos]
    runs: dict = {n: [] for n in names}
    loads = []
    for i in range(args.rounds):
        order = repos[i % len(repos):] + repos[:i % len(repos)]
        for name, path in order:
            with tempfile.NamedTemporaryFile(suffix=".json") as f:
                env = dict(os.environ, PYTHONPATH=path)
                cmd = [sys.executable, __file__, "--worker", f.name, "--clock", args.clock,
                       "--episodes", args.episodes]
                if args.only:
                    cmd += ["--only", args.only]
                subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL,
                               cwd=tempfile.gettempdir())
                runs[name].append(json.loads(Path(f.name).read_text()))
        loads.append(os.getloadavg()[0])
    print(f"{args.rounds} rounds; load average (1 min) after each: "
          f"{', '.join(f'{x:.1f}' for x in loads)}")
    print("\nController step (ms; cpu = thread CPU of step(), others wall; median of round "
          "medians / p99 / max)\n")
    if args.only != "workspace":
        steps = {n: [{k: v for k, v in r["step"].items() if k != "over_budget"}
                     for r in runs[n]] for n in names}
        _table(steps, names, ["cpu", "wall", "workspace", "path", "mpc", "glue"])
        _tail(steps, names)
        for n in names:
            tot: dict = {}
            for r in runs[n]:
                for key, v in r["step"].get("over_budget", {}).items():
                    for what, c in v.items():
                        tot.setdefault(key, {}).setdefault(what, 0)
                        tot[key][what] += c
            print(f"over budget {n}: {tot}")
    if args.json:  # (also with --only step)
        Path(args.json).write_text(json.dumps(runs))
    if args.only == "step":
        return 0
    print("\nCold modify_workspace (ms; cpu = thread CPU, the others wall: the whole call, "
          "its clearance phase, cluster-and-starify or fallback, the rest)\n")
    _table({n: [r["workspace"] for r in runs[n]] for n in names}, names,
           ["cpu", "wall", "rho", "starify", "rest"])
    for n in names:
        tot: dict = {}
        for r in runs[n]:
            for key, v in r["workspace"].items():
                for s, c in v["statuses"].items():
                    tot.setdefault(key, {}).setdefault(s, 0)
                    tot[key][s] += c
        print(f"statuses {n}: {tot}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

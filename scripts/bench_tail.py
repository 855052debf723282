#!/usr/bin/env python
"""Where the step's tail goes: per family, the exclusive thread CPU of the stage functions in
the steps at or above each episode's percentile ``--q`` of step CPU.

Runs seeded campaign episodes (``tunnelqp.scenes.random_scene``) in this process, with
wrappers round the workspace stage's phases (the clearance search, the goal reference, the
connectivity test, the reuse test, the detour rule, cluster-and-starify and its pieces, the
fallback world, the route waypoint), ``reference_path`` (with the world's packing and the
path's clearance check), the MPC solve, the input contract, and the controller's searches
after the MPC (the escape, the realignment, the car's turn and its planned-turn search, the
car's arrival, the give-way).  Each wrapper
counts its own thread CPU minus that of the wrappers called inside it (exclusive), so the
items add up to the step; ``glue`` is the rest of the step (the controller's own work: the
input contract, the sweeps, the escapes, the reporting).  A wrapper costs a few microseconds
(two ``time.thread_time`` calls): read items below ~0.05 ms as noise.

Usage::

    python scripts/bench_tail.py --family rooms,crowd --seeds 600-605 --clock cpu
    python scripts/bench_tail.py --family all --robot unicycle --seeds 600 --q 99 --top 5
    python scripts/bench_tail.py --family all --seeds 600-601 --over 5 --by family/robot
    python scripts/bench_tail.py --family crowd --robot bicycle --clock frozen --compare OLD

``--clock cpu`` gives every budget in thread CPU time (what fires is what a loaded machine
would do at that CPU speed); ``--clock frozen`` lets every stage run to its end (the same work
in every run of the same code: compare versions with it).  The tables are printed; ``--json``
writes every step's items; ``--compare OLD`` runs the same on OLD and on this checkout, alternately,
and prints each item's median / p99 / max per version with their ratios.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import subprocess
import sys
import tempfile
import time
import warnings

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
#: The checkout whose tunnelqp is timed (``--compare`` runs this script on both versions).
REPO = os.environ.get("BENCH_TAIL_REPO", ROOT)
if REPO not in sys.path:  # run from a checkout without installing
    sys.path.insert(0, REPO)

import tunnelqp  # noqa: E402
import tunnelqp.controller as controller  # noqa: E402
import tunnelqp.turn as turn  # noqa: E402
import tunnelqp.world.cluster as cluster  # noqa: E402
import tunnelqp.world.workspace as workspace  # noqa: E402
from tunnelqp.arrival import CarArrival  # noqa: E402
from tunnelqp.field import WorldPacker  # noqa: E402
from tunnelqp.geometry.certain import PolylineChecker  # noqa: E402
from tunnelqp.giveway import GiveWay  # noqa: E402
from tunnelqp.scenes import random_scene  # noqa: E402
from tunnelqp.validation import ObstacleChecker  # noqa: E402

FAMILIES = ("clutter", "crowd", "dynamic", "narrow", "rooms")
ROBOTS = ("unicycle", "omnidirectional", "bicycle")

#: (module, function, label): the functions timed, as the module that calls them sees them.
TIMED = (
    (workspace, "_clearance", "clearance"),
    (workspace, "_goal_reference", "goal reference"),
    (workspace, "separated_cached", "connectivity"),
    (workspace, "_reuse", "reuse test"),
    (workspace, "detour_state", "detour rule"),
    (workspace, "cluster_and_starify", "cluster-and-starify (rest)"),
    (workspace, "fallback_star_world", "fallback world (waypoint)"),
    (workspace, "route_waypoint", "route waypoint"),
    (cluster, "_starify_cluster", "clusters"),
    (cluster, "_intersecting_pairs", "intersection pairs"),
    (cluster, "_convexify", "convexification"),
    (cluster, "fallback_star_world", "fallback world"),
    (controller, "modify_workspace", "workspace (rest)"),
    (controller, "reference_path", "path"),
    (WorldPacker, "__call__", "path: world packing"),
    (PolylineChecker, "__call__", "path: clearance check"),
    (ObstacleChecker, "__call__", "input contract"),
    (controller, "escape_input", "escape search"),
    (controller, "realign_input", "realignment search"),
    (turn, "plan_manoeuvre", "planned-turn search"),
    (turn.MultipointTurn, "step", "turn (rest)"),
    (CarArrival, "step", "arrival"),
    (GiveWay, "step", "give-way"),
)


class Timers:
    """Exclusive thread CPU per label for the current step."""

    def __init__(self) -> None:
        self.acc: dict[str, float] = collections.defaultdict(float)
        self._inner: list[float] = []

    def wrap(self, module, name: str, label: str) -> None:
        f = getattr(module, name)

        def timed(*args, **kwargs):
            t = time.thread_time()
            self._inner.append(0.0)
            try:
                return f(*args, **kwargs)
            finally:
                dt = time.thread_time() - t
                self.acc[label] += dt - self._inner.pop()
                if self._inner:
                    self._inner[-1] += dt

        setattr(module, name, timed)


def run_episode(key: str, clock: str, timers: Timers, duration: float | None = None
                ) -> list[dict]:
    """Every step of one episode: ``{"step": cpu, label: cpu, ..., "status": ...}`` [s]
    (``duration``: the first seconds only; default the scene's)."""
    fam, rob, seed = key.split("/")
    sc = random_scene(fam, rob, int(seed))
    ctrl = tunnelqp.TunnelController(sc.robot, sc.controller_params().replace(budget_clock=clock))
    solve, step = ctrl.mpc.solve, ctrl.step
    rows: list[dict] = []

    def timed_solve(*args, **kwargs):
        t = time.thread_time()
        try:
            return solve(*args, **kwargs)
        finally:
            timers.acc["mpc"] += time.thread_time() - t

    def timed_step(*args, **kwargs):
        timers.acc.clear()
        t = time.thread_time()
        out = step(*args, **kwargs)
        rows.append({"step": time.thread_time() - t, **timers.acc})
        return out

    ctrl.mpc.solve, ctrl.step = timed_solve, timed_step
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = tunnelqp.simulate(sc, ctrl, keep_infos=True, duration=duration)
    for row, info in zip(rows, res.step_infos, strict=False):
        world = info.world
        row["status"] = str(world.status) if world is not None else "none"
    return rows


def _seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out.extend(range(int(lo), int(hi or lo) + 1))
    return out


def tail_table(episodes: dict[str, list[dict]], q: float, by: str = "family",
               over: float | None = None) -> dict[str, dict]:
    """Per group (``by``: ``family``, ``robot`` or ``family/robot``): the tail steps (at or
    above each episode's q-th percentile of step CPU, or with ``over`` [ms] the steps above
    it), their number, the group's step count, their mean step and the mean of each item
    [ms], and the world statuses met."""
    out: dict[str, dict] = {}
    for key, rows in episodes.items():
        fam, rob, _ = key.split("/")
        group = {"family": fam, "robot": rob}.get(by, f"{fam}/{rob}")
        step = np.array([r["step"] for r in rows])
        cut = np.percentile(step, q) if over is None else 1e-3 * over
        d = out.setdefault(group, {"steps": 0, "of": 0, "step_ms": 0.0,
                                   "items": collections.Counter(),
                                   "status": collections.Counter()})
        d["of"] += len(rows)
        for r in rows:
            if r["step"] < cut if over is None else r["step"] <= cut:
                continue
            d["steps"] += 1
            d["step_ms"] += 1e3 * r["step"]
            items = {k: v for k, v in r.items() if k not in ("step", "status")}
            for k, v in items.items():
                d["items"][k] += 1e3 * v
            d["items"]["glue"] += 1e3 * (r["step"] - sum(items.values()))
            d["status"][r["status"]] += 1
    for d in out.values():
        n = max(d["steps"], 1)
        d["step_ms"] /= n
        d["items"] = {k: v / n for k, v in d["items"].most_common()}
    return dict(sorted(out.items()))


def pooled(episodes: dict[str, list[dict]], by: str = "family") -> dict[str, np.ndarray]:
    """Every step's CPU [ms] per group (``by`` as in :func:`tail_table`) and ``all``."""
    out: dict[str, list[float]] = collections.defaultdict(list)
    for key, rows in episodes.items():
        fam, rob, _ = key.split("/")
        ms = [1e3 * r["step"] for r in rows]
        out[{"family": fam, "robot": rob}.get(by, f"{fam}/{rob}")].extend(ms)
        out["all"].extend(ms)
    return {k: np.array(v) for k, v in sorted(out.items())}


def compare(old: str, argv: list[str], rounds: int) -> int:
    """Run this script on ``old`` and on this checkout alternately (``rounds`` each, the order
    swapped every round, the same episodes) and print, per item, the median / p99 / max over
    all steps of each version [ms] and new/old of each; the step's row also counts the steps
    above 5 ms.  Under ``--clock frozen`` both versions do the same work when their decisions
    are the same (the step counts are printed: they must agree)."""
    runs: dict[str, list[dict]] = {"old": [], "new": []}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(rounds):
            for name in (("old", "new") if r % 2 == 0 else ("new", "old")):
                out = os.path.join(tmp, f"{name}{r}.json")
                env = {**os.environ, "BENCH_TAIL_REPO": old if name == "old" else ROOT}
                subprocess.run([sys.executable, os.path.abspath(__file__), *argv, "--json", out],
                               env=env, check=True, stdout=subprocess.DEVNULL)
                with open(out) as fh:
                    runs[name].append(json.load(fh)["episodes"])
    steps = {name: [r for eps in rs for rows in eps.values() for r in rows]
             for name, rs in runs.items()}
    print(f"old {old}, new {ROOT}: {rounds} rounds, steps old {len(steps['old'])} new "
          f"{len(steps['new'])}; load average " + ", ".join(f"{x:.1f}" for x in os.getloadavg()))
    labels = ["step"] + [lab for *_, lab in TIMED] + ["mpc"]
    print(f"{'item [ms]':28s} {'old median / p99 / max':>24s}   {'new median / p99 / max':>24s}"
          "   new/old")
    for lab in labels:
        cols = []
        for name in ("old", "new"):
            ms = 1e3 * np.array([r.get(lab, 0.0) for r in steps[name]])
            cols.append((np.median(ms), np.percentile(ms, 99), ms.max(), ms))
        if cols[0][2] == 0.0 and cols[1][2] == 0.0:
            continue
        ratio = " / ".join(f"{b:.2f}" if a > 0 else "-" for a, b in
                           ((a, b / a if a > 0 else 0.0) for a, b in zip(cols[0][:3], cols[1][:3],
                                                                         strict=True)))
        over = (f"  >5 ms: {int(np.sum(cols[0][3] > 5))} -> {int(np.sum(cols[1][3] > 5))}"
                if lab == "step" else "")
        print(f"{lab:28s} " + "   ".join(f"{m:7.3f} / {q:7.3f} / {x:7.2f}" for m, q, x, _ in cols)
              + f"   {ratio}{over}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--family", default="rooms,crowd", help="comma-separated, or 'all'")
    ap.add_argument("--robot", default="all", help="comma-separated, or 'all'")
    ap.add_argument("--seeds", default="600-602", help="e.g. 600-605 or 600,612")
    ap.add_argument("--clock", choices=("cpu", "frozen", "wall"), default="cpu")
    ap.add_argument("--q", type=float, default=95.0, help="percentile of step CPU per episode")
    ap.add_argument("--over", type=float, default=None,
                    help="tail = the steps above this many ms (instead of --q)")
    ap.add_argument("--by", choices=("family", "robot", "family/robot"), default="family",
                    help="group the tables by")
    ap.add_argument("--compare", metavar="OLD_REPO", default=None,
                    help="time OLD_REPO's tunnelqp and this checkout's alternately (see compare)")
    ap.add_argument("--rounds", type=int, default=2, help="rounds of --compare")
    ap.add_argument("--top", type=int, default=0, help="also list each episode's N slowest steps")
    ap.add_argument("--json", default=None, help="write every step's items to this file")
    args = ap.parse_args(argv)
    if args.compare:
        raw = list(sys.argv[1:] if argv is None else argv)
        keep, skip = [], False
        for a in raw:  # this call's arguments but --compare, --rounds and --json
            if skip:
                skip = False
            elif a in ("--compare", "--rounds", "--json"):
                skip = True
            elif not a.startswith(("--compare=", "--rounds=", "--json=")):
                keep.append(a)
        return compare(args.compare, keep, args.rounds)
    fams = FAMILIES if args.family == "all" else tuple(args.family.split(","))
    robs = ROBOTS if args.robot == "all" else tuple(args.robot.split(","))
    timers = Timers()
    for module, name, label in TIMED:
        timers.wrap(module, name, label)
    episodes: dict[str, list[dict]] = {}
    for fam in fams:
        for rob in robs:
            for seed in _seeds(args.seeds):
                key = f"{fam}/{rob}/{seed}"
                rows = episodes[key] = run_episode(key, args.clock, timers)
                ms = 1e3 * np.array([r["step"] for r in rows])
                print(f"{key}: {len(ms)} steps, step CPU median {np.median(ms):.2f} / p99 "
                      f"{np.percentile(ms, 99):.2f} / max {ms.max():.2f} ms", flush=True)
                for i in np.argsort(-ms)[:args.top]:
                    items = sorted(((k, v) for k, v in rows[i].items()
                                    if k not in ("step", "status")), key=lambda kv: -kv[1])
                    print(f"    step {i}: {ms[i]:.2f} ms ({rows[i]['status']}) " + ", ".join(
                        f"{k} {1e3 * v:.2f}" for k, v in items if v >= 1e-4))
    print(f"\nstep CPU by {args.by} (clock {args.clock}) [ms]: median / p99 / max, steps "
          "above 5 ms; load average " + ", ".join(f"{x:.1f}" for x in os.getloadavg()))
    for group, ms in pooled(episodes, args.by).items():
        print(f"    {group:28s} {np.median(ms):6.2f} / {np.percentile(ms, 99):6.2f} / "
              f"{ms.max():7.2f}  {int(np.sum(ms > 5.0))} of {len(ms)}")
    tail = (f"above {args.over:g} ms" if args.over is not None
            else f"at or above each episode's p{args.q:g}")
    print(f"\nsteps {tail} of step CPU, mean per step [ms]")
    for group, d in tail_table(episodes, args.q, args.by, args.over).items():
        print(f"\n{group}: {d['steps']} of {d['of']} steps, mean {d['step_ms']:.2f} ms; worlds "
              + ", ".join(f"{k} {v}" for k, v in d["status"].items()))
        for k, v in d["items"].items():
            print(f"    {k:28s} {v:7.2f}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"clock": args.clock, "q": args.q, "episodes": episodes}, fh)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Campaign engine overhead and scaling, measured side by side in one process.

For the same episodes, in interleaved rounds (so that a machine whose load changes affects
every mode alike):

- ``serial``: a plain loop ``run_episode(spec)`` in this process (after one warm-up);
- ``engine x1``: the Dask engine with one worker process (cluster started and warmed
  before timing);
- ``engine x2``: the engine with two worker processes.

Reported: wall time per mode (median over rounds), the overhead ``engine x1 / serial - 1``
(target <= 5 %), the speed-up ``engine x1 / engine x2`` (target >= 1.7 on 2 cores), per-episode
wall and CPU times (median / p99 / max over all episodes and rounds), the engine's own share
(wall time minus the episodes' summed wall time, per worker), and how many cores the episodes
actually got (their CPU time over the wall time): on a machine shared with other busy
sessions (Linux autogroup scheduling gives each session one share) two worker processes may
get no more CPU than one, which this number shows.

    PYTHONPATH=$PWD python scripts/bench_campaign.py --family clutter --robot unicycle \\
        --episodes 8 --duration 8 --rounds 3
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from tunnelqp.campaign.campaign import CampaignConfig, plan_episodes
from tunnelqp.campaign.engine import Engine, warm_up
from tunnelqp.campaign.episodes import ControllerSpec, run_episode


def machine() -> str:
    model = ""
    try:
        with open("/proc/cpuinfo") as fh:
            model = next((ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name")),
                         "")
    except OSError:
        pass
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    return (f"{platform.node()} {platform.machine()} {model} | {os.cpu_count()} cores | "
            f"Python {platform.python_version()} | load average {load[0]:.1f} {load[1]:.1f} "
            f"{load[2]:.1f}")


def stats(vals: list[float]) -> str:
    a = np.asarray(vals)
    return (f"median {np.median(a):7.3f}  p99 {np.percentile(a, 99):7.3f}  "
            f"max {a.max():7.3f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--family", default="clutter")
    ap.add_argument("--robot", default="unicycle")
    ap.add_argument("--scenes", nargs="*", default=[], help="instead of a family")
    ap.add_argument("--episodes", type=int, default=8)
    ap.add_argument("--duration", type=float, default=8.0, help="simulated seconds")
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()

    cfg = CampaignConfig(out=".", families=() if args.scenes else (args.family,),
                         robots=(args.robot,), scenes=tuple(args.scenes),
                         perturb=0.05 if args.scenes else 0.0, episodes=args.episodes,
                         overrides={"duration": args.duration})
    specs = plan_episodes(cfg)
    items = [(s.key, s, ControllerSpec()) for s in specs]
    print(f"machine: {machine()}")
    print(f"{len(specs)} episodes ({specs[0].key} ...), duration {args.duration} s, "
          f"{args.rounds} rounds")
    print(f"warm-up in this process: {warm_up():.2f} s")
    e1, e2 = Engine(workers=1).start(), Engine(workers=2).start()
    walls: dict[str, list[float]] = {"serial": [], "engine x1": [], "engine x2": []}
    episode: dict[str, list[float]] = {k: [] for k in walls}
    cpu: dict[str, list[float]] = {k: [] for k in walls}
    busy: dict[str, list[float]] = {k: [] for k in walls}
    own: dict[str, list[float]] = {"engine x1": [], "engine x2": []}
    try:
        for rnd in range(args.rounds):
            tic = time.perf_counter()
            rows = [run_episode(s) for s in specs]
            walls["serial"].append(time.perf_counter() - tic)
            episode["serial"] += [r.wall_time for r in rows]
            cpu["serial"] += [r.cpu_time for r in rows]
            busy["serial"].append(sum(r.cpu_time for r in rows) / walls["serial"][-1])
            for name, eng, k in (("engine x1", e1, 1), ("engine x2", e2, 2)):
                got: list[dict] = []
                tic = time.perf_counter()
                eng.run(items, lambda key, row, y, got=got: got.append(row))
                wall = time.perf_counter() - tic
                walls[name].append(wall)
                ep = [d["wall_time"] for d in got]
                episode[name] += ep
                cpu[name] += [d["cpu_time"] for d in got]
                busy[name].append(sum(d["cpu_time"] for d in got) / wall)
                own[name].append(wall - sum(ep) / k)
            print(f"round {rnd + 1}: " + "  ".join(f"{k} {v[-1]:.2f} s"
                                                   for k, v in walls.items()))
    finally:
        e1.close()
        e2.close()
    med = {k: float(np.median(v)) for k, v in walls.items()}
    ratios_1 = [a / b for a, b in zip(walls["engine x1"], walls["serial"], strict=True)]
    ratios_2 = [a / b for a, b in zip(walls["engine x1"], walls["engine x2"], strict=True)]
    print("\nwall time per round [s] (median over rounds):")
    for k, v in med.items():
        print(f"  {k:<10} {v:8.2f}   per round: {stats(walls[k])}")
    print("per-episode wall time [s] (all rounds):")
    for k, v in episode.items():
        print(f"  {k:<10} {stats(v)}")
    print("per-episode CPU time [s] (all rounds):")
    for k, v in cpu.items():
        print(f"  {k:<10} {stats(v)}")
    print("cores kept busy by the episodes (episode CPU time / wall time, median of rounds): "
          + ", ".join(f"{k} {np.median(v):.2f}" for k, v in busy.items()))
    print(f"engine overhead (x1 / serial - 1): median {100 * (np.median(ratios_1) - 1):+.1f} % "
          f"(rounds: {', '.join(f'{100 * (r - 1):+.1f} %' for r in ratios_1)}; target <= 5 %)")
    print("engine's own time (wall - episodes per worker): "
          + ", ".join(f"{k} median {np.median(v):.2f} s" for k, v in own.items()))
    print(f"speed-up 2 workers vs 1: median {np.median(ratios_2):.2f}x "
          f"(rounds: {', '.join(f'{r:.2f}x' for r in ratios_2)}; target >= 1.7x on 2 cores)")


if __name__ == "__main__":
    main()

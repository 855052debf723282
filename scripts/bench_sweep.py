"""Cost of the velocity-aware clearance's sweep stage alone, on the scene families' obstacles.

For each seed of a family (unicycle scenes, obstacles dilated by the robot radius, seen as the
simulator passes them to a velocity-aware controller), ``tunnelqp.sweep.swept_obstacles`` is
timed at 40 successive decision times (``dt = 0.2``, ``v_obs_max = 1e9``: every obstacle's own
model sweep).  Prints median / p99 / max per step [ms].  To compare two versions, run this
file alternately with each version first on ``PYTHONPATH`` (same machine, same load)::

    PYTHONPATH=/path/old python scripts/bench_sweep.py --family dynamic --seeds 20
    PYTHONPATH=$PWD python scripts/bench_sweep.py --family dynamic --seeds 20
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np

from tunnelqp.scenes import random_scene
from tunnelqp.simulation import ClockedObstacle
from tunnelqp.sweep import swept_obstacles


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--family", default="dynamic")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--steps", type=int, default=40)
    args = ap.parse_args()
    per = []
    for seed in range(args.seeds):
        sc = random_scene(args.family, "unicycle", seed)
        obs = [ClockedObstacle(o.dilate(sc.robot.radius), 0.0) for o in sc.obstacles]
        swept_obstacles(obs, 0.0, sc.dt, 1e9)  # first use: covers, compilation
        for k in range(args.steps):
            tic = time.perf_counter()
            swept_obstacles(obs, k * sc.dt, sc.dt, 1e9)
            per.append(time.perf_counter() - tic)
    ms = np.asarray(per) * 1e3
    print(f"{args.family}: {len(ms)} steps, sweep [ms] median {np.median(ms):.2f} "
          f"p99 {np.percentile(ms, 99):.2f} max {ms.max():.2f} "
          f"({platform.processor() or platform.machine()}, {platform.python_version()})")


if __name__ == "__main__":
    main()

#!/usr/bin/env python
"""Cost of the input contract's obstacle check per step, next to the step it guards.

For random static scenes of n dilated obstacles (the benchmark's generator), times per call:

* ``check_obstacles`` on geometries it has not seen (a moving scene: new objects every step);
* ``ObstacleChecker`` on the same objects again (a static scene: the controller's cache);
* ``modify_workspace`` cold (no previous world) on the same list, for scale.

Median / p99 / max over ``--repeats`` calls, in microseconds, and the ratio of the check's
median to the workspace stage's median.

Usage::

    python scripts/bench_validation.py [--counts 10 100 1000] [--repeats 200]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import shapely

from tunnelqp.benchmark import random_static_scene
from tunnelqp.validation import ObstacleChecker, check_obstacles
from tunnelqp.world import modify_workspace


def _stats(ts: list[float]) -> str:
    a = np.asarray(ts) * 1e6
    return f"{np.median(a):9.1f} {np.percentile(a, 99):9.1f} {a.max():9.1f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--counts", nargs="*", type=int, default=[10, 100, 1000])
    ap.add_argument("--repeats", type=int, default=200)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    # load the kernels (numba's on-disk cache) before timing: else the first cold call,
    # ~0.5 s of loading, is the workspace stage's p99 and max
    obstacles, start, goal = random_static_scene(10, np.random.default_rng(1))
    modify_workspace([o.dilate(0.25).at(0.0) for o in obstacles], start, goal, budget=10.0)
    print(f"{'n':>5} {'what':<28} {'median':>9} {'p99':>9} {'max':>9}  [us]")
    for n in args.counts:
        obstacles, start, goal = random_static_scene(n, rng)
        geoms = [o.dilate(0.25).at(0.0) for o in obstacles]
        fresh, cached, ws = [], [], []
        checker = ObstacleChecker()
        checker(geoms)
        for _ in range(args.repeats):
            copies = list(shapely.from_wkb(shapely.to_wkb(geoms)))  # new objects
            t0 = time.perf_counter()
            check_obstacles(copies)
            fresh.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            checker(geoms)
            cached.append(time.perf_counter() - t0)
        for _ in range(max(3, args.repeats // 20)):
            t0 = time.perf_counter()
            modify_workspace(geoms, start, goal, budget=10.0)
            ws.append(time.perf_counter() - t0)
        print(f"{n:>5} {'check_obstacles (new objects)':<28} {_stats(fresh)}")
        print(f"{n:>5} {'ObstacleChecker (same objs)':<28} {_stats(cached)}")
        print(f"{n:>5} {'modify_workspace (cold)':<28} {_stats(ws)}")
        print(f"{n:>5} ratio check/workspace (medians): new {np.median(fresh) / np.median(ws):.3f}"
              f", same {np.median(cached) / np.median(ws):.4f}")


if __name__ == "__main__":
    main()

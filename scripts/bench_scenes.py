#!/usr/bin/env python
"""Time the scene generator and its reachability check: one Markdown table.

    python scripts/bench_scenes.py [--seeds 40] [--families clutter crowd ...]

Per family (default knobs, unicycle, seeds 0..N-1): the time of ``random_scene`` (layout,
placement checks and the reachability snapshots) and, separately, of one ``shortest_path`` on
the dilated t = 0 snapshot, as median / p99 / max; the number of obstacles, of polygon
vertices after dilation, and the fraction of reachable scenes.  The first scene of the run
is generated once beforehand, so numba loading is not timed.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))


def _stats(ms: list[float]) -> str:
    a = np.asarray(ms)
    return f"{np.median(a):7.1f} {np.percentile(a, 99):7.1f} {a.max():7.1f}"


def main(argv: list[str] | None = None) -> int:
    import shapely

    from tunnelqp.scenes import FAMILIES, dilated_snapshot, random_scene, shortest_path

    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--seeds", type=int, default=40)
    ap.add_argument("--families", nargs="+", default=list(FAMILIES), choices=FAMILIES)
    args = ap.parse_args(argv)

    random_scene("clutter", "unicycle", 0)  # numba kernels loaded/compiled
    print(f"machine: {platform.processor() or platform.machine()}, "
          f"python {platform.python_version()}, seeds 0..{args.seeds - 1}\n")
    print("| family | scene ms (median p99 max) | shortest_path ms (median p99 max) "
          "| obstacles | vertices | reachable |")
    print("|---|---|---|---|---|---|")
    for family in args.families:
        gen, sp, n_obs, n_vert, reach = [], [], [], [], 0
        for seed in range(args.seeds):
            t0 = time.perf_counter()
            sc = random_scene(family, "unicycle", seed)
            gen.append(1e3 * (time.perf_counter() - t0))
            polys = dilated_snapshot(sc.obstacles, sc.robot.radius, 0.0)
            t0 = time.perf_counter()
            shortest_path(polys, sc.x0[:2], sc.goal)
            sp.append(1e3 * (time.perf_counter() - t0))
            n_obs.append(len(sc.obstacles))
            n_vert.append(sum(len(shapely.get_coordinates(p)) for p in polys))
            reach += bool(sc.meta["reachable"])
        print(f"| {family} | {_stats(gen)} | {_stats(sp)} | {np.median(n_obs):.0f} "
              f"| {np.median(n_vert):.0f} | {reach}/{args.seeds} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

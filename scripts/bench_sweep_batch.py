"""The sweep pieces of many obstacles: one per obstacle (the previous code, kept here as the
reference) against ``tunnelqp.sweep.swept_pieces_many`` (one kernel for all convex sums),
side by side in one process on the scene families' obstacles, with identical rings checked.

For each seed of a family (unicycle scenes, obstacles dilated by the robot radius, seen as the
simulator passes them to a velocity-aware controller), both versions build every obstacle's
pieces at ``--steps`` successive decision times (``dt = 0.2``), alternating which goes first;
also the whole ``tunnelqp.sweep.swept_obstacles`` call (new) for scale.  Prints median / p99 /
max [ms] per decision and the ratio old / new.

Usage::

    PYTHONPATH=$PWD python scripts/bench_sweep_batch.py --family crowd --seeds 10
"""

from __future__ import annotations

import argparse
import math
import platform
import time

import numpy as np
from timing import stats  # scripts/timing.py (the script directory is on sys.path)

from tunnelqp.geometry.cover import convex_hull_ring
from tunnelqp.geometry.hull import convex_sum
from tunnelqp.motion import rotation_matrix
from tunnelqp.scenes import random_scene
from tunnelqp.simulation import ClockedObstacle
from tunnelqp.sweep import swept_obstacles, swept_pieces_many

_SIDES = 16
_DISC = np.column_stack([np.cos(np.arange(_SIDES) * 2 * np.pi / _SIDES),
                         np.sin(np.arange(_SIDES) * 2 * np.pi / _SIDES)])


def old_pieces(o, t0: float, t1: float):
    """The per-obstacle construction before the batch (Obstacle.swept_pieces at 35e5567)."""
    if t1 <= t0 or o.is_static:
        return None
    pts, err = o.motion.path(t0, t1)
    q = pts - pts[0]
    margin = abs(o.motion.rotation_rate) * (t1 - t0) * o.body_radius + err
    if not (margin > 0 or np.any(q != 0)):
        return None
    K = convex_hull_ring(q)
    if margin > 0:
        K = convex_sum(K, convex_hull_ring(margin / math.cos(math.pi / _SIDES) * _DISC))
    c, theta = o.pose(t0)
    R = rotation_matrix(theta)
    return [convex_sum(np.ascontiguousarray((ring - o.reference) @ R.T + c), K)
            for ring in o.cover]


def same(a, b) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--family", default="crowd")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--knob", action="append", default=[], help="family knob NAME=VALUE")
    args = ap.parse_args()
    knobs = dict(kv.split("=", 1) for kv in args.knob)
    t_old: list[float] = []
    t_new: list[float] = []
    t_all: list[float] = []
    n_obs = mismatches = 0
    for seed in range(args.seeds):
        sc = random_scene(args.family, "unicycle", seed, **knobs)
        obs = [o.dilate(sc.robot.radius) for o in sc.obstacles]
        clocked = [ClockedObstacle(o, 0.0) for o in obs]
        n_obs += len(obs)
        # first use of both versions (covers, kernels loaded): not timed
        swept_pieces_many([(o, 0.0, sc.dt) for o in obs])
        for o in obs:
            old_pieces(o, 0.0, sc.dt)
        for k in range(args.steps):
            t0, t1 = k * sc.dt, (k + 1) * sc.dt
            for which in ((0, 1) if k % 2 == 0 else (1, 0)):
                tic = time.perf_counter()
                if which == 0:
                    old = [old_pieces(o, t0, t1) for o in obs]
                    t_old.append(time.perf_counter() - tic)
                else:
                    new = swept_pieces_many([(o, t0, t1) for o in obs])
                    t_new.append(time.perf_counter() - tic)
            mismatches += sum(not same(a, b) for a, b in zip(old, new, strict=True))
            tic = time.perf_counter()
            swept_obstacles(clocked, t0, sc.dt, 1e9)
            t_all.append(time.perf_counter() - tic)
    so, sn, sa = stats(t_old), stats(t_new), stats(t_all)
    print(f"{args.family} {knobs or ''}: {args.seeds} seeds, {n_obs} obstacles, "
          f"{len(t_old)} decisions ({platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()}); rings differing: {mismatches}")
    print(f"  pieces, one per obstacle [ms] median {so[0]:.3f} p99 {so[1]:.3f} max {so[2]:.3f}")
    print(f"  pieces, batch            [ms] median {sn[0]:.3f} p99 {sn[1]:.3f} max {sn[2]:.3f}")
    print(f"  old / new: median x{so[0] / sn[0]:.2f} p99 x{so[1] / sn[1]:.2f} "
          f"max x{so[2] / sn[2]:.2f}")
    print(f"  whole swept_obstacles (new) [ms] median {sa[0]:.3f} p99 {sa[1]:.3f} "
          f"max {sa[2]:.3f}")


if __name__ == "__main__":
    main()

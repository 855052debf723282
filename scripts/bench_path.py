#!/usr/bin/env python
"""Benchmark of the guiding field and the reference path (integration + fit + error bound).

Reports median and p99 over many calls:

* field evaluation throughput (points per second) on random disjoint star worlds of
  5/20/50/100 obstacles;
* ``reference_path`` (path + fit, with and without buffering) on the star worlds of closed-loop
  runs of the built-in ``static`` and ``corridor`` scenarios, and on random star worlds;
* JIT start-up: a fresh process importing tunnelqp.path and computing one path, with a cold
  numba cache (new empty ``NUMBA_CACHE_DIR``) and then with that cache warm.

Usage::

    python scripts/bench_path.py                 # table
    python scripts/bench_path.py --json out.json
    python scripts/bench_path.py --quick

Timings on a shared machine are noisy; the numbers are as measured.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:  # run from a checkout without installing
    sys.path.insert(0, ROOT)


def _stats(values) -> dict[str, float]:
    a = np.asarray(values, dtype=float)
    return {"median_ms": float(np.median(a) * 1e3), "p99_ms": float(np.percentile(a, 99) * 1e3),
            "n": int(a.size)}


def bench_field(counts, n_points: int, repeats: int) -> dict:
    from tunnelqp.field import field, pack_world
    from tunnelqp.testing import random_star_world

    out = {}
    for n in counts:
        rng = np.random.default_rng(n)
        size = max(10.0, 3.0 * np.sqrt(n))
        w = random_star_world(rng, n, size=size)
        pw = pack_world(w)
        pts = rng.uniform(0, size, (n_points, 2))
        field(pw, pts[:10], w.rg)
        ts = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            field(pw, pts, w.rg)
            ts.append(time.perf_counter() - t0)
        st = _stats(ts)
        st["points_per_s_median"] = n_points / (st["median_ms"] / 1e3)
        st["obstacles"] = len(w.obstacles)
        st["points"] = n_points
        out[str(n)] = st
    return out


def _scene_worlds(name: str):
    """(world, robot position, dp_max, N, degree) of every step of a closed-loop run."""
    from tunnelqp.controller import TunnelController
    from tunnelqp.scenarios import load_scenario
    from tunnelqp.simulation import simulate

    sc = load_scenario(name)
    prm = sc.controller_params()
    res = simulate(sc, TunnelController(sc.robot, prm), keep_infos=True)
    steps = []
    for x, info in zip(res.states, res.step_infos, strict=False):
        if info is None or getattr(info, "world", None) is None:
            continue
        steps.append((info.world, sc.robot.h(np.asarray(x)), sc.robot.dp_max(prm.dt), prm.N,
                      prm.degree, prm.path_budget))
    return steps


def bench_scene(name: str, repeats: int) -> dict:
    from tunnelqp.path import reference_path

    steps = _scene_worlds(name)
    fresh, buffered, integ, fit = [], [], [], []
    reused = 0
    statuses: dict[str, int] = {}
    for _ in range(repeats):
        prev = None
        for world, p, dp, N, deg, budget in steps:
            t0 = time.perf_counter()
            rp = reference_path(world, world.r0, world.rg, dp_max=dp, N=N, degree=deg,
                                budget=budget)
            fresh.append(time.perf_counter() - t0)
            integ.append(rp.timings["integrate"])
            fit.append(rp.timings["fit"])
            statuses[rp.status] = statuses.get(rp.status, 0) + 1
            t0 = time.perf_counter()
            rb = reference_path(world, world.r0, world.rg, dp_max=dp, N=N, degree=deg,
                                budget=budget, previous=prev, p=p)
            buffered.append(time.perf_counter() - t0)
            reused += rb.reused
            prev = rb
    return {"steps": len(steps), "path_and_fit": _stats(fresh),
            "path_and_fit_buffered": _stats(buffered), "integrate": _stats(integ),
            "fit_and_bound": _stats(fit), "reuse_rate": reused / max(1, len(buffered)),
            "statuses": statuses,
            "obstacles_median": float(np.median([len(s[0].obstacles) for s in steps]))}


def bench_random_paths(counts, repeats: int) -> dict:
    from tunnelqp.field import pack_world
    from tunnelqp.path import reference_path
    from tunnelqp.testing import random_star_world

    out = {}
    for n in counts:
        ts = []
        for seed in range(repeats):
            rng = np.random.default_rng(1000 * n + seed)
            size = max(10.0, 3.0 * np.sqrt(n))
            w = random_star_world(rng, n, size=size)
            pack_world(w)
            t0 = time.perf_counter()
            reference_path(w, w.r0, w.rg, dp_max=0.3, N=5, budget=0.005)
            ts.append(time.perf_counter() - t0)
        out[str(n)] = _stats(ts)
    return out


_STARTUP = r"""
import time
t0 = time.perf_counter()
import numpy as np
from tunnelqp.testing import random_star_world
from tunnelqp.path import reference_path
t1 = time.perf_counter()
w = random_star_world(np.random.default_rng(0), 5)
rp = reference_path(w, w.r0, w.rg, dp_max=0.3, N=5)
t2 = time.perf_counter()
print(t1 - t0, t2 - t1, t2 - t0)
"""


def bench_startup() -> dict:
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("cold", "warm"):
            t0 = time.perf_counter()
            r = subprocess.run([sys.executable, "-c", _STARTUP], env=env, capture_output=True,
                               text=True, check=True, cwd=ROOT)
            wall = time.perf_counter() - t0
            imp, first, both = (float(v) for v in r.stdout.split())
            out[label] = {"import_s": imp, "first_path_s": first, "import_plus_first_s": both,
                          "process_wall_s": wall}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", metavar="FILE", help="write results as JSON")
    ap.add_argument("--quick", action="store_true", help="fewer repeats")
    ap.add_argument("--scenes", nargs="*", default=["static", "corridor"])
    args = ap.parse_args(argv)
    rep = 3 if args.quick else 10
    results = {
        "machine": {"python": platform.python_version(), "platform": platform.platform(),
                    "cpus": os.cpu_count()},
        "startup": bench_startup(),
        "field": bench_field([5, 20, 50, 100], 20_000, 10 if args.quick else 50),
        "scenes": {name: bench_scene(name, rep) for name in args.scenes},
        "random_paths": bench_random_paths([5, 20, 50, 100], 20 if args.quick else 100),
    }
    print("startup (fresh process):")
    for k, v in results["startup"].items():
        print(f"  {k:5s} import {v['import_s']:.2f} s, first path {v['first_path_s']:.2f} s, "
              f"total {v['import_plus_first_s']:.2f} s")
    print("field evaluation (20000 points per call):")
    for v in results["field"].values():
        print(f"  {v['obstacles']:4d} obstacles: median {v['median_ms']:.2f} ms, "
              f"p99 {v['p99_ms']:.2f} ms, {v['points_per_s_median'] / 1e6:.2f} M points/s")
    print("reference_path (integration + fit + error bound) per step of closed-loop runs:")
    for k, v in results["scenes"].items():
        print(f"  {k:9s} ({v['steps']} steps, {v['obstacles_median']:.0f} star obstacles): "
              f"median {v['path_and_fit']['median_ms']:.3f} ms, "
              f"p99 {v['path_and_fit']['p99_ms']:.3f} ms; buffered median "
              f"{v['path_and_fit_buffered']['median_ms']:.3f} ms (reuse {v['reuse_rate']:.0%}); "
              f"integrate {v['integrate']['median_ms']:.3f} ms, "
              f"fit {v['fit_and_bound']['median_ms']:.3f} ms; {v['statuses']}")
    print("reference_path on random star worlds (N = 5, dp_max = 0.3):")
    for k, v in results["random_paths"].items():
        print(f"  {int(k):4d} obstacles: median {v['median_ms']:.3f} ms, p99 {v['p99_ms']:.3f} ms")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())

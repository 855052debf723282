"""Benchmark the workspace modification (median and p99 wall time per call).

Scenes: ``static`` (Fig. 3), ``corridor`` (t = 0, 2.2, 4.2 cycled), and seeded random scenes of
5, 20, 50 and 100 intersecting circles, ellipses and concave polygons.  For each scene:
``modify_workspace`` from scratch (``cold``), ``modify_workspace`` with the previous result
(``warm``: reuse when valid), ``modify_workspace`` with the previous result after one obstacle
moved by a few centimetres (``step``: what a closed-loop step with a moving obstacle pays; the
dilation and cluster caches apply, whole-world reuse usually does not), and
``cluster_and_starify`` alone.  Status counts are reported
so that a fast fallback is not mistaken for a fast star world.

Usage: ``python scripts/bench_workspace.py [--repeats N] [--budget SECONDS] [--json FILE|-]``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import shapely

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tunnelqp.geometry import conservative_buffer
from tunnelqp.world import cluster_and_starify, modify_workspace

A = 0.25  # robot radius


def _ellipse(center, axes, angle=0.0, n=48):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    f = 1.0 / math.cos(math.pi / n)
    u = np.column_stack([axes[0] * f * np.cos(t), axes[1] * f * np.sin(t)])
    c, s = math.cos(angle), math.sin(angle)
    return shapely.Polygon(u @ np.array([[c, s], [-s, c]]) + np.asarray(center))


def _circle(center, r):
    return conservative_buffer(shapely.Point(center), r)


def static_scene():
    body = [shapely.Polygon([(0, 0), (1, 0), (1, 3), (0, 3)]),
            shapely.Polygon([(1, 0), (3, 0), (3, 1), (1, 1)]),
            shapely.Polygon([(3, 0), (4, 0), (4, 3), (3, 3)]),
            _circle((-0.5, 3.7), 1.0), _ellipse((4, -1), (0.5, 1.5))]
    obs = list(conservative_buffer(np.array(body, dtype=object), A))
    return [(obs, np.array([0.0, -2.0]), np.array([2.0, 2.0]))]


def corridor_scene():
    walls = [shapely.Polygon([(2, 5), (8, 5), (8, 6), (2, 6)]),
             shapely.Polygon([(2, 2), (8, 2), (8, 3), (2, 3)]),
             shapely.Polygon([(2, 8), (8, 8), (8, 9), (2, 9)])]
    W = list(conservative_buffer(np.array(walls, dtype=object), A))
    out = []
    for t, p in ((0.0, (9.0, 4.0)), (2.2, (6.5, 4.0)), (4.2, (8.6, 6.5))):
        x = -2.0 + 12.0 * t / 6.5
        out.append(([*W, _circle((x, 4.0), 1.1 + A)], np.array(p), np.array([0.5, 5.5])))
    return out


def _random_obstacle(rng, size):
    c = rng.uniform(0, size, 2)
    k = rng.integers(3)
    if k == 0:
        return _circle(c, rng.uniform(0.2, 1.0))
    if k == 1:
        return _ellipse(c, rng.uniform(0.2, 1.2, 2), rng.uniform(0, np.pi))
    w, h, th = rng.uniform(0.8, 2.0), rng.uniform(0.8, 2.0), rng.uniform(0.15, 0.35)
    g = shapely.Polygon([(0, 0), (w, 0), (w, h), (w - th, h), (w - th, th), (th, th), (th, h),
                         (0, h)])
    g = shapely.affinity.rotate(g, rng.uniform(0, 360), origin=(0, 0))
    return shapely.affinity.translate(g, *c)


def random_scenes(n, count=10, seed=0):
    """``count`` scenes of n obstacles at a density of about one per 9 m^2 (many intersect)."""
    rng = np.random.default_rng(seed + n)
    size = 3.0 * math.sqrt(n)
    out = []
    for _ in range(count):
        body = [_random_obstacle(rng, size) for _ in range(n)]
        obs = list(conservative_buffer(np.array(body, dtype=object), A))
        U = shapely.union_all(obs)
        while True:
            p = rng.uniform(-1, size + 1, 2)
            if shapely.distance(U, shapely.Point(p)) > 0.4:
                break
        out.append((obs, p, rng.uniform(0, size, 2)))
    return out


def _stats(ts):
    a = np.asarray(ts) * 1e3
    return {"median_ms": float(np.median(a)), "p99_ms": float(np.percentile(a, 99)),
            "n": len(a)}


def bench(scenes, repeats, budget=0.02):
    cold, warm, step, starify = [], [], [], []
    status = Counter()
    for _ in range(repeats):
        for obs, p, goal in scenes:
            t = time.perf_counter()
            w = modify_workspace(obs, p, goal, budget=budget)
            cold.append(time.perf_counter() - t)
            status[w.status.split()[0]] += 1
            t = time.perf_counter()
            w2 = modify_workspace(obs, p + 0.01, goal, previous=w, budget=budget)
            warm.append(time.perf_counter() - t)
            status["warm:" + w2.status] += 1
            # one obstacle moved a little (closed-loop-like step): the previous world cannot be
            # reused whole, but the dilations and the unchanged clusters' star obstacles can
            moved = [shapely.affinity.translate(obs[0], 0.02, 0.01), *obs[1:]]
            t = time.perf_counter()
            w3 = modify_workspace(moved, p + 0.01, goal, previous=w, budget=budget)
            step.append(time.perf_counter() - t)
            status["step:" + w3.status.split()[0]] += 1
            D = list(w.dilated)
            t = time.perf_counter()
            cluster_and_starify(D, w.r0, w.rg, budget=budget)
            starify.append(time.perf_counter() - t)
    verts = int(np.mean([len(shapely.get_coordinates(np.array(s[0], dtype=object)))
                         for s in scenes]))
    return {"modify_workspace_cold": _stats(cold), "modify_workspace_warm": _stats(warm),
            "modify_workspace_step": _stats(step),
            "cluster_and_starify": _stats(starify), "statuses": dict(status),
            "vertices": verts}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--budget", type=float, default=0.02,
                    help="time budget in seconds (default 0.02, the controller's; a large one "
                    "measures complete star worlds instead of fallbacks)")
    ap.add_argument("--json", default=None, help="write results as JSON to FILE ('-': stdout)")
    args = ap.parse_args(argv)
    suites = {"static": (static_scene(), args.repeats * 3),
              "corridor": (corridor_scene(), args.repeats)}
    for n in (5, 20, 50, 100):
        suites[f"random{n}"] = (random_scenes(n), max(1, args.repeats // 5))
    # warm-up (numba cache load, shapely first calls)
    modify_workspace(*static_scene()[0])
    results = {}
    for name, (scenes, rep) in suites.items():
        results[name] = bench(scenes, rep, args.budget)
    if args.json != "-":
        print(f"{'scene':10s} {'verts':>6s} | {'cold med':>9s} {'p99':>8s} | {'warm med':>9s} "
              f"{'p99':>8s} | {'step med':>9s} {'p99':>8s} | {'starify med':>11s} {'p99':>8s} "
              "| statuses")
        for name, r in results.items():
            c, w, st, s = (r["modify_workspace_cold"], r["modify_workspace_warm"],
                           r["modify_workspace_step"], r["cluster_and_starify"])
            print(f"{name:10s} {r['vertices']:6d} | {c['median_ms']:9.3f} {c['p99_ms']:8.3f} | "
                  f"{w['median_ms']:9.3f} {w['p99_ms']:8.3f} | {st['median_ms']:9.3f} "
                  f"{st['p99_ms']:8.3f} | {s['median_ms']:11.3f} {s['p99_ms']:8.3f} | "
                  f"{r['statuses']}")
        print("times in ms (wall clock; shared machine: noisy)")
    if args.json:
        txt = json.dumps(results, indent=2)
        if args.json == "-":
            print(txt)
        else:
            Path(args.json).write_text(txt)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

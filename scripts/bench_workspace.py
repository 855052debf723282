"""Benchmark the workspace modification (median and p99 wall time per call).

Scenes: ``static`` (Fig. 3), ``corridor`` (t = 0, 2.2, 4.2 cycled; ``corridor0``: t = 0 only),
and seeded random scenes of 5 to 200 intersecting circles, ellipses and concave polygons
(``small1000``: 1000 small circles).  For each scene, with one ``WorldCache`` as a controller
holds: ``modify_workspace`` from scratch (``cold``), again with the previous result (``warm``:
reuse when valid), again after one obstacle moved by a few centimetres (``step``: what a
closed-loop step with a moving obstacle pays; the dilation and cluster caches apply,
whole-world reuse usually does not), and ``cluster_and_starify`` alone.  Status counts (and
``over_budget`` counts) are reported so that a fast fallback is not mistaken for a fast star
world.  Times are wall clock and, as ``*_cpu``, the thread's CPU time (``time.thread_time``):
on a loaded shared machine the CPU time is the steadier measure of the code's own cost.

``--compare OLD_REPO`` runs this script alternately (``--rounds`` times each) in subprocesses
with ``PYTHONPATH=OLD_REPO`` and with this repository, pools the samples of each side and
prints median, p99 and max of both with the ratios old/new.  The scene makers need only
``tunnelqp.geometry.conservative_buffer`` (``scripts/bench_ab.py`` uses them for code before
the ``world`` package too).

Usage: ``python scripts/bench_workspace.py [--repeats N] [--budget SECONDS] [--suites ...]
[--json FILE|-] [--compare OLD_REPO [--rounds K]]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np
import shapely

sys.path.append(str(Path(__file__).resolve().parents[1]))  # PYTHONPATH (--compare) wins

from tunnelqp.geometry import conservative_buffer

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


def random_scenes(n, count=10, seed=0, small=False):
    """``count`` scenes of n obstacles at a density of about one per 9 m^2 (many intersect);
    ``small``: circles of radius 0.05-0.15 m at the same density (mostly disjoint)."""
    rng = np.random.default_rng(seed + n)
    size = 3.0 * math.sqrt(n)
    out = []
    for _ in range(count):
        body = ([_circle(rng.uniform(0, size, 2), rng.uniform(0.05, 0.15)) for _ in range(n)]
                if small else [_random_obstacle(rng, size) for _ in range(n)])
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
            "max_ms": float(a.max()), "n": len(a), "samples": a.tolist()}


class _Timer:
    """Wall and thread CPU time of a block, appended to two lists."""

    def __init__(self, wall: list, cpu: list):
        self.wall, self.cpu = wall, cpu

    def __enter__(self):
        self.t, self.c = time.perf_counter(), time.thread_time()

    def __exit__(self, *exc):
        self.wall.append(time.perf_counter() - self.t)
        self.cpu.append(time.thread_time() - self.c)


def bench(scenes, repeats, budget=0.02):
    from tunnelqp.world import WorldCache, cluster_and_starify, modify_workspace

    names = ("modify_workspace_cold", "modify_workspace_warm", "modify_workspace_step",
             "cluster_and_starify")
    wall = {k: [] for k in names}
    cpu = {k: [] for k in names}
    timer = {k: _Timer(wall[k], cpu[k]) for k in names}
    status = Counter()
    for _ in range(repeats):
        for obs, p, goal in scenes:
            cache = WorldCache()  # the caller's cache, as the controller holds one
            with timer[names[0]]:
                w = modify_workspace(obs, p, goal, budget=budget, cache=cache)
            status[w.status.split()[0]] += 1
            status["over_budget"] += bool(getattr(w, "over_budget", False))
            with timer[names[1]]:
                w2 = modify_workspace(obs, p + 0.01, goal, previous=w, budget=budget,
                                      cache=cache)
            status["warm:" + w2.status] += 1
            # one obstacle moved a little (closed-loop-like step): the previous world cannot be
            # reused whole, but the dilations and the unchanged clusters' star obstacles can
            moved = [shapely.affinity.translate(obs[0], 0.02, 0.01), *obs[1:]]
            with timer[names[2]]:
                w3 = modify_workspace(moved, p + 0.01, goal, previous=w2, budget=budget,
                                      cache=cache)
            status["step:" + w3.status.split()[0]] += 1
            status["step:over_budget"] += bool(getattr(w3, "over_budget", False))
            D = list(w.dilated)
            with timer[names[3]]:
                cluster_and_starify(D, w.r0, w.rg, budget=budget)
    verts = int(np.mean([len(shapely.get_coordinates(np.array(s[0], dtype=object)))
                         for s in scenes]))
    out = {k: _stats(wall[k]) for k in names}
    out.update({k + "_cpu": _stats(cpu[k]) for k in names})
    out.update(statuses=dict(status), vertices=verts)
    return out


def _compare(args, argv) -> int:
    """Alternate subprocess runs of this script with the old and this repository."""
    here = str(Path(__file__).resolve().parents[1])
    rest = [a for a in argv if a not in ("--compare", args.compare, "--rounds",
                                         str(args.rounds))]
    pooled: dict = {"old": {}, "new": {}}
    for _ in range(args.rounds):
        for side, repo in (("old", args.compare), ("new", here)):
            with tempfile.NamedTemporaryFile(suffix=".json") as f:
                env = dict(os.environ, PYTHONPATH=repo)
                subprocess.run([sys.executable, __file__, *rest, "--json", f.name], env=env,
                               check=True, stdout=subprocess.DEVNULL)
                res = json.loads(Path(f.name).read_text())
            for scene, r in res.items():
                d = pooled[side].setdefault(scene, {})
                for k, v in r.items():
                    if isinstance(v, dict) and "samples" in v:
                        d.setdefault(k, []).extend(v["samples"])
                    elif k == "statuses":
                        c = d.setdefault(k, Counter())
                        c.update(v)
    print(f"{'scene':10s} {'measure':26s} | {'old med':>8s} {'p99':>8s} {'max':>8s} | "
          f"{'new med':>8s} {'p99':>8s} {'max':>8s} | {'ratio med':>9s} {'p99':>6s} {'max':>6s}")
    for scene in pooled["new"]:
        for k in pooled["new"][scene]:
            if k == "statuses":
                continue
            o = np.asarray(pooled["old"][scene][k])
            n = np.asarray(pooled["new"][scene][k])
            so = [np.median(o), np.percentile(o, 99), o.max()]
            sn = [np.median(n), np.percentile(n, 99), n.max()]
            print(f"{scene:10s} {k:26s} | {so[0]:8.3f} {so[1]:8.3f} {so[2]:8.3f} | "
                  f"{sn[0]:8.3f} {sn[1]:8.3f} {sn[2]:8.3f} | {so[0] / sn[0]:9.2f} "
                  f"{so[1] / sn[1]:6.2f} {so[2] / sn[2]:6.2f}")
        print(f"{scene:10s} statuses old {dict(pooled['old'][scene]['statuses'])}")
        print(f"{scene:10s} statuses new {dict(pooled['new'][scene]['statuses'])}")
    print(f"times in ms over {args.rounds} alternating rounds (ratio = old / new; *_cpu = "
          "thread CPU time)")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--budget", type=float, default=0.02,
                    help="time budget in seconds (default 0.02, the controller's; a large one "
                    "measures complete star worlds instead of fallbacks)")
    ap.add_argument("--json", default=None, help="write results as JSON to FILE ('-': stdout)")
    ap.add_argument("--suites", nargs="*", default=None,
                    help="suites to run (default: static corridor random5-100); also corridor0 "
                    "(t = 0 only), random200, small1000 (1000 small circles)")
    ap.add_argument("--compare", default=None, metavar="OLD_REPO",
                    help="run old (PYTHONPATH=OLD_REPO) and new alternately, print ratios")
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args(argv)
    if args.compare:
        return _compare(args, sys.argv[1:] if argv is None else list(argv))
    makers = {"static": lambda: (static_scene(), args.repeats * 3),
              "corridor": lambda: (corridor_scene(), args.repeats),
              "corridor0": lambda: (corridor_scene()[:1], args.repeats * 3),
              "small1000": lambda: (random_scenes(1000, count=2, small=True), 1)}
    for n in (5, 20, 50, 100, 200):
        makers[f"random{n}"] = (lambda n=n: (random_scenes(n), max(1, args.repeats // 5)))
    chosen = args.suites or ["static", "corridor", "random5", "random20", "random50",
                             "random100"]
    suites = {name: makers[name]() for name in chosen}
    # warm-up (numba cache load, shapely first calls)
    from tunnelqp.world import modify_workspace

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

#!/usr/bin/env python
"""Every controller of tunnelqp.baselines once on each scene: one Markdown table.

    python scripts/bench_baselines.py [--scenes static corridor] [--controllers ...]
                                      [--json FILE] [--figures DIR]

Per run: reached, time to goal, simulator collisions, minimum clearance, path length over the
t = 0 shortest path (tunnelqp.baselines.metrics), steps whose status was not "ok", and the
step time median / p99 / max (each controller first runs two untimed steps in the process,
so that loading its kernels is not read as a step).  Controllers that do not drive the
scene's robot (``ds`` on a unicycle) are skipped with a note.  ``--figures`` writes one
side-by-side trajectory figure per scene (plotting.plot_comparison).  ``tunnelqp compare``
runs the large comparisons.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))


def main(argv: list[str] | None = None) -> int:
    from tunnelqp.baselines import CONTROLLERS, make_controller
    from tunnelqp.baselines.metrics import episode_metrics, shortest_path_length
    from tunnelqp.errors import InvalidRobotError
    from tunnelqp.scenarios import load_scenario
    from tunnelqp.simulation import simulate

    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--scenes", nargs="+", default=["static", "corridor"])
    ap.add_argument("--controllers", nargs="+", default=list(CONTROLLERS))
    ap.add_argument("--json", metavar="FILE")
    ap.add_argument("--figures", metavar="DIR")
    args = ap.parse_args(argv)

    rows, notes = [], []
    warm: set[str] = set()  # controllers whose kernels this process has loaded
    print(f"# {platform.node()} {platform.processor() or platform.machine()}, "
          f"python {platform.python_version()}", flush=True)
    for scene in args.scenes:
        sc = load_scenario(scene)
        shortest = shortest_path_length(sc)
        results = {}
        for name in args.controllers:
            try:
                ctrl = make_controller(name, sc)
            except InvalidRobotError as err:
                notes.append(f"{name} on {scene}: skipped ({err})")
                continue
            if name not in warm:  # two untimed steps: the kernels' first load is no step time
                simulate(sc, make_controller(name, sc), duration=2 * sc.dt)
                warm.add(name)
            tic = time.perf_counter()
            res = simulate(sc, ctrl)
            m = episode_metrics(res, sc, shortest=shortest)
            results[name] = res
            row = {"scene": scene, "controller": name, **m.to_dict(),
                   "wall_s": time.perf_counter() - tic}
            rows.append(row)
            print(f"{scene:<10} {name:<13} reached={m.reached} t={m.time_to_goal:.1f} "
                  f"collisions={m.collisions} median={1e3 * m.step_median:.2f} ms", flush=True)
        if args.figures and results:
            from tunnelqp import plotting

            out = Path(args.figures)
            plotting.save_figure(plotting.plot_comparison(sc, results),
                                 out / f"{scene}_comparison.png", dpi=80)

    def ms(v: float) -> str:
        return f"{1e3 * v:.3g}"

    print()
    print("| scene | controller | reached | time to goal [s] | collisions | min clearance [m] "
          "| path / shortest | not ok steps | step median / p99 / max [ms] |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        ttg = "-" if r["time_to_goal"] != r["time_to_goal"] else f"{r['time_to_goal']:.1f}"
        ratio = "-" if r["path_ratio"] != r["path_ratio"] else f"{r['path_ratio']:.2f}"
        print(f"| `{r['scene']}` | {r['controller']} | {'yes' if r['reached'] else 'no'} | "
              f"{ttg} | {r['collisions']} | {r['min_clearance']:.3f} | {ratio} | "
              f"{r['fallbacks']}/{r['steps']} | {ms(r['step_median'])} / {ms(r['step_p99'])} / "
              f"{ms(r['step_max'])} |")
    for n in notes:
        print(f"\n{n}")
    if args.json:
        Path(args.json).write_text(json.dumps({"rows": rows, "notes": notes}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())

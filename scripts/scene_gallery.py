#!/usr/bin/env python
"""A gallery of the scene families: one row per family, one panel per seed.

    python scripts/scene_gallery.py [--out docs/scene_families.png] [--seeds 1 2 3] [--dpi 70]

Each panel: the obstacles at t = 0 (grey; moving ones outlined in blue, their end-time pose
dashed), the start with its heading, the goal, and the t = 0 shortest path of the dilated
snapshot (green) from ``scenario_reachability``; the title gives seed, reachability and the
duration.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))


def main(argv: list[str] | None = None) -> int:
    import matplotlib.pyplot as plt
    import numpy as np

    from tunnelqp.scenes import FAMILIES, random_scene, scenario_reachability

    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", default=str(REPO / "docs" / "scene_families.png"))
    ap.add_argument("--seeds", nargs="+", type=int, default=[1, 2, 3])
    ap.add_argument("--robot", default="unicycle")
    ap.add_argument("--dpi", type=int, default=60)
    args = ap.parse_args(argv)

    n = len(args.seeds)
    fig, axes = plt.subplots(len(FAMILIES), n, figsize=(3.6 * n, 3.4 * len(FAMILIES)),
                             squeeze=False, dpi=args.dpi)
    for row, family in enumerate(FAMILIES):
        for col, seed in enumerate(args.seeds):
            ax = axes[row, col]
            sc = random_scene(family, args.robot, seed)
            reach = scenario_reachability(sc)
            for o in sc.obstacles:
                x, y = o.at(0.0).exterior.xy
                ax.fill(x, y, color="0.55", lw=0)
                if not o.is_static:
                    ax.plot(x, y, color="tab:blue", lw=1.0)
                    xe, ye = o.at(sc.duration).exterior.xy
                    ax.plot(xe, ye, color="tab:blue", lw=0.8, ls="--")
            if reach.start_path.reachable:
                ax.plot(*reach.start_path.waypoints.T, color="tab:green", lw=1.4)
            p, th = sc.x0[:2], (sc.x0[2] if len(sc.x0) > 2 else None)
            ax.plot(*p, "s", color="k", ms=5, mfc="w")
            if th is not None:
                ax.annotate("", xy=p + 0.8 * np.array([np.cos(th), np.sin(th)]), xytext=p,
                            arrowprops={"arrowstyle": "->", "color": "k", "lw": 1.2})
            ax.plot(*sc.goal, "*", color="k", ms=10)
            ax.set_xlim(sc.bounds[0, 0], sc.bounds[1, 0])
            ax.set_ylim(sc.bounds[0, 1], sc.bounds[1, 1])
            ax.set_aspect("equal")
            ax.tick_params(labelsize=8)
            ax.set_title(f"{family}, seed {seed}: "
                         f"{'reachable' if sc.meta['reachable'] else 'unreachable'}, "
                         f"{sc.duration:.0f} s", fontsize=9)
            if col == 0:
                ax.set_ylabel("y [m]", fontsize=9)
            if row == len(FAMILIES) - 1:
                ax.set_xlabel("x [m]", fontsize=9)
    fig.tight_layout()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    fig.canvas.draw()
    from PIL import Image  # a 64-colour palette keeps the PNG small

    img = Image.frombuffer("RGBA", fig.canvas.get_width_height(),
                           fig.canvas.buffer_rgba()).convert("RGB")
    img.quantize(colors=64).save(args.out, optimize=True)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

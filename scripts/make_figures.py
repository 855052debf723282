#!/usr/bin/env python
"""Write the README figures from real closed-loop runs.

    docs/corridor_snapshots.png   the paper's Fig. 4 (corridor at t = 0, 2.2, 4.2, 11.2 s)
    docs/corridor_controls.png    the paper's Fig. 5 (applied v and omega, bounds dashed)
    docs/static_cases.png         the paper's Fig. 3 (static_rho, static_hull, static_external,
                                  static_goal)

Usage::

    python scripts/make_figures.py [--out docs] [--dpi 80] [--gif] [--json FILE]

PNGs are palette-quantised (tunnelqp.plotting.save_figure) to stay small.  ``--json`` writes the
run summaries (reached, time to goal, collisions, file sizes) for the record.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:  # run from a checkout without `pip install -e .`
    sys.path.insert(0, str(REPO))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", default=str(REPO / "docs"))
    ap.add_argument("--dpi", type=int, default=80)
    ap.add_argument("--gif", action="store_true", help="also write corridor.gif")
    ap.add_argument("--json", metavar="FILE", help="write run summaries as JSON")
    args = ap.parse_args(argv)

    from tunnelqp import plotting
    from tunnelqp.controller import TunnelController
    from tunnelqp.scenarios import load_scenario
    from tunnelqp.simulation import simulate

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    summary: dict = {"runs": {}, "files": {}}

    def run(name: str):
        sc = load_scenario(name)
        tic = time.perf_counter()
        res = simulate(sc, TunnelController(sc.robot, sc.controller_params()), keep_infos=True)
        summary["runs"][name] = {
            "reached": bool(res.reached),
            "time_to_goal": res.time_to_goal,
            "collisions": len(res.collisions),
            "steps": len(res.infos),
            "wall_s": round(time.perf_counter() - tic, 3),
        }
        print(f"{name:<16} reached={res.reached} time_to_goal={res.time_to_goal} "
              f"collisions={len(res.collisions)}")
        return sc, res

    corridor, res = run("corridor")
    written = [
        plotting.save_figure(plotting.plot_snapshots(corridor, res), out / "corridor_snapshots.png",
                             dpi=args.dpi),
        plotting.save_figure(plotting.plot_controls(res, corridor.robot),
                             out / "corridor_controls.png", dpi=args.dpi),
    ]
    cases = [run(name) for name, _ in plotting.STATIC_CASES]
    fig = plotting.plot_workspace_cases([c for c, _ in cases], [r for _, r in cases])
    written.append(plotting.save_figure(fig, out / "static_cases.png", dpi=args.dpi))
    if args.gif:
        written.append(plotting.animate(res, out / "corridor.gif", scenario=corridor, dpi=60))
    for p in written:
        summary["files"][p.name] = p.stat().st_size
        print(f"wrote {p} ({p.stat().st_size / 1024:.0f} KB)")
    if args.json:
        Path(args.json).write_text(json.dumps(summary, indent=2))
    bad = [n for n, r in summary["runs"].items() if r["collisions"] or not r["reached"]]
    if bad:
        print(f"warning: not reached or collided: {bad}", file=sys.stderr)
    return 1 if any(r["collisions"] for r in summary["runs"].values()) else 0


if __name__ == "__main__":
    sys.exit(main())

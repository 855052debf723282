#!/usr/bin/env python
"""Liveness benchmark: seeded random closed-loop episodes of every robot model.

Each episode is ``tunnelqp.scenes.random_scene(family, robot, seed)`` (the campaign's scene
families: clutter, dynamic, crowd, narrow, rooms; the same seed gives the same layout for every
robot).  Episodes whose goal is not reachable (``scenario.meta["reachable"]``: shortest paths
in the dilated snapshots at t = 0 and at the end of the run) are skipped and counted.  Reported
by robot (and by scene family), over the reachable episodes only:

- reached %, stuck % (not reached, with a standstill of at least ``--stall`` seconds),
  longest standstill (a window in which the robot stays within 0.1 m of where it was),
- overshoot past the goal: how far the robot went away from the goal again after having been
  nearer to it, from its first position within 0.5 m of the goal on (:func:`overshoot`; a
  robot that stops at the goal has overshoot <= goal_tol), and whether it stayed within
  goal_tol for ``--settle`` s,
- time to goal, rho statistics (share of steps at rho < rho0, smallest rho), fallback reasons
  (per step), controller step time (median, p99), collisions (simulator and Result.recheck).

Usage::

    python scripts/bench_liveness.py --episodes 100 --procs 2 [--robots unicycle bicycle]
        [--set cs=300] [--paper] [--json out.json] [--list-failures]

``--paper`` also runs the built-in ``corridor`` and ``static`` scenes (time to goal).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import sys
import time
from collections import Counter
from typing import Any

import numpy as np

from tunnelqp.scenes import FAMILIES, ROBOTS, random_scene

GOAL_TOL = 0.05
STILL_RADIUS = 0.1  # a standstill: the robot stays within this distance [m]


# ---------------------------------------------------------------------- metrics
def longest_standstill(P: np.ndarray, dt: float) -> float:
    """Longest time span [s] in which the robot stays within STILL_RADIUS of its start."""
    best, n = 0, len(P)
    i = 0
    while i < n - 1:
        d = np.linalg.norm(P[i + 1:] - P[i], axis=1)
        out = np.flatnonzero(d > STILL_RADIUS)
        j = (i + 1 + out[0]) if out.size else n
        best = max(best, j - 1 - i)
        i = max(i + 1, j - 1) if j - 1 > i else i + 1
    return best * dt


def overshoot(P: np.ndarray, goal: np.ndarray,
              moved: np.ndarray | None = None) -> float | None:
    r"""How far the robot went away from the goal again after having been nearer to it
    (pass-and-return), from its first position within 0.5 m of the goal on (None if it never
    came that near).

    With :math:`d_k = \|p_k - p_g\|`, :math:`k_0` the first step with :math:`d_k \le 0.5`
    and :math:`m_k` the least distance since :math:`k_0`:

    .. math:: \max_{k \ge k_0} (d_k - m_k), \qquad
              m_{k_0} = d_{k_0}, \quad m_k = \min(m_{k-1}, d_k)

    except that :math:`m_k = d_k` after a step in ``moved`` (bool per step, True when the
    controller's escape moved the robot away from an obstacle, ``EscapeKind.MOVED``: a
    moving obstacle pushed it off, which is a displacement, not an overshoot; the measure
    restarts there).  A robot that passes through the goal and stops :math:`\delta` beyond it
    scores :math:`\delta`; one that passes beside it and turns back scores how far it drove
    away before turning.  A curved approach whose distance to the goal keeps shrinking scores
    0: a unicycle turning at its rate limit into a goal beside its heading ends a few cm beside
    it and closes in, which the distance beyond the goal along the direction of approach at
    0.5 m counted as overshoot although it never passed the goal.
    """
    d = np.linalg.norm(P - goal, axis=1)
    near = np.flatnonzero(d <= 0.5)
    if not near.size:
        return None
    k0 = int(near[0])
    m, worst = d[k0], 0.0
    for k in range(k0 + 1, len(d)):
        m = d[k] if moved is not None and k - 1 < len(moved) and moved[k - 1] else min(m, d[k])
        worst = max(worst, float(d[k] - m))
    return worst


def escape_moved(infos: Any) -> np.ndarray:
    """Per step: True when the controller's escape moved the robot away from an obstacle
    (its ``escape`` stage status starts with ``moved``)."""
    return np.array([str(i["statuses"].get("escape", "")).startswith("moved") for i in infos],
                    dtype=bool)


# ---------------------------------------------------------------------- episodes
_CTRL: dict[str, Any] = {}


def _controller(sc: Any, overrides: dict[str, Any], key: str) -> Any:
    import tunnelqp

    if key not in _CTRL:
        params = sc.controller_params().replace(**overrides)
        _CTRL[key] = tunnelqp.TunnelController(sc.robot, params)
    return _CTRL[key]


def _reason(st: dict[str, str]) -> str:
    """Short name of why a step was a fallback, from its stage statuses (with ``+escape_*``
    when the controller replaced the stand-still by an escape or realignment input)."""
    base = "mpc_standstill"
    for stage in ("mpc", "path", "workspace"):
        v = st.get(stage, "")
        if v.startswith("fallback: ") and stage != "workspace":
            base = v.removeprefix("fallback: ").split(":")[0]
            break
        if v.startswith(("robot_in_collision", "error")):
            base = v.split(":")[0]
            break
    return base + (f"+escape_{st['escape'].split(':')[0]}" if "escape" in st else "")


def run_episode(args: tuple[str, str, int, dict[str, Any], float, bool]) -> dict[str, Any]:
    family, robot, seed, overrides, settle, recheck = args
    from tunnelqp.simulation import simulate

    sc = random_scene(family, robot, seed)
    out: dict[str, Any] = {"family": family, "robot": robot, "seed": seed}
    if not sc.meta["reachable"]:
        out["reachable"] = False
        return out
    out["reachable"] = True
    ctrl = _controller(sc, overrides, f"{robot}:{json.dumps(overrides, sort_keys=True)}")
    ctrl.reset()
    res = simulate(sc, ctrl, goal_tol=GOAL_TOL, record_obstacles=recheck, settle=settle)
    P = res.positions
    reasons: Counter[str] = Counter()
    rho = []
    for info in res.infos:
        rho.append(info["rho"] if info["rho"] is not None else float("nan"))
        if info["status"] != "ok":
            reasons[_reason(info["statuses"])] += 1
    rho_a = np.asarray(rho, dtype=float)
    tot = [i["timings"].get("total") for i in res.infos if "total" in i["timings"]]
    k_arr = round(res.time_to_goal / res.dt) if res.reached else len(P) - 1
    after = np.linalg.norm(P[k_arr:] - res.goal, axis=1) if res.reached else np.zeros(0)
    out.update(
        reached=bool(res.reached), status=res.status, time_to_goal=res.time_to_goal,
        collisions=len(res.collisions),
        recheck=len(res.recheck()) if recheck else None,
        standstill=longest_standstill(P[:k_arr + 1], res.dt),
        overshoot=overshoot(P, res.goal, escape_moved(res.infos)) if res.reached else None,
        time_to_goal_s=res.time_to_goal, duration=sc.duration,
        stayed=bool(np.all(after <= GOAL_TOL)) if res.reached else None,
        steps=len(res.infos), fallback_steps=res.fallbacks, reasons=dict(reasons),
        stalled_steps=sum(bool(i.get("stalled")) for i in res.infos),
        rho_low=float(np.mean(rho_a < 0.3 - 1e-12)) if rho_a.size else 0.0,
        rho_min=float(np.nanmin(rho_a)) if np.isfinite(rho_a).any() else None,
        step_ms=[1e3 * float(np.median(tot)), 1e3 * float(np.percentile(tot, 99))] if tot
        else None,
        final_dist=float(np.linalg.norm(P[k_arr] - res.goal)),
    )
    return out


def run_paper(overrides: dict[str, Any]) -> dict[str, Any]:
    import tunnelqp
    from tunnelqp.simulation import simulate

    out = {}
    for name in ("corridor", "static"):
        sc = tunnelqp.load_scenario(name)
        ctrl = tunnelqp.TunnelController(sc.robot, sc.controller_params().replace(**overrides))
        res = simulate(sc, ctrl, record_obstacles=True, settle=2.0)
        P = res.positions
        out[name] = {"reached": res.reached, "time_to_goal": res.time_to_goal,
                     "collisions": len(res.collisions), "recheck": len(res.recheck()),
                     "overshoot": overshoot(P, res.goal, escape_moved(res.infos)),
                     "fallbacks": res.fallbacks,
                     "max_y_lower": float(P[:, 1].min()) if name == "corridor" else None}
    return out


def summarise(rows: list[dict[str, Any]], stall: float) -> dict[str, Any]:
    ok = [r for r in rows if r.get("reachable")]
    if not ok:
        return {"episodes": len(rows), "reachable": 0}
    reached = [r for r in ok if r["reached"]]
    stuck = [r for r in ok if not r["reached"] and r["standstill"] >= stall]
    ovs = np.array([r["overshoot"] for r in reached if r["overshoot"] is not None])
    ttg = np.array([r["time_to_goal"] for r in reached])
    reasons: Counter[str] = Counter()
    for r in ok:
        reasons.update(r["reasons"])
    steps = sum(r["steps"] for r in ok)
    med = np.array([r["step_ms"][0] for r in ok if r["step_ms"]])
    p99 = np.array([r["step_ms"][1] for r in ok if r["step_ms"]])
    return {
        "episodes": len(rows), "reachable": len(ok),
        "reached_pct": 100.0 * len(reached) / len(ok),
        "stuck_pct": 100.0 * len(stuck) / len(ok),
        "standstill_ge_stall_pct": 100.0 * sum(r["standstill"] >= stall for r in ok) / len(ok),
        "standstill_max_s": max(r["standstill"] for r in ok),
        "standstill_mean_s": float(np.mean([r["standstill"] for r in ok])),
        "overshoot_ok_pct": 100.0 * float(np.mean(ovs <= GOAL_TOL)) if ovs.size else None,
        "overshoot_p50": float(np.median(ovs)) if ovs.size else None,
        "overshoot_max": float(ovs.max()) if ovs.size else None,
        "stayed_pct": 100.0 * float(np.mean([r["stayed"] for r in reached])) if reached
        else None,
        "time_to_goal_median": float(np.median(ttg)) if ttg.size else None,
        "collisions": sum(r["collisions"] for r in ok),
        "recheck": sum(r["recheck"] or 0 for r in ok),
        "steps": steps,
        "fallback_step_pct": 100.0 * sum(r["fallback_steps"] for r in ok) / max(steps, 1),
        "stalled_step_pct": 100.0 * sum(r.get("stalled_steps", 0) for r in ok) / max(steps, 1),
        "rho_low_step_pct": 100.0 * float(np.mean([r["rho_low"] for r in ok])),
        "rho_min": min((r["rho_min"] for r in ok if r["rho_min"] is not None), default=None),
        "fallback_reasons": dict(reasons.most_common(8)),
        "step_ms_median": float(np.median(med)) if med.size else None,
        "step_ms_p99_median": float(np.median(p99)) if p99.size else None,
    }


def _parse_set(items: list[str]) -> dict[str, Any]:
    import yaml

    out = {}
    for it in items:
        k, _, v = it.partition("=")
        val = yaml.safe_load(v)
        out[k] = tuple(val) if isinstance(val, list) else val
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", nargs="+", default=list(ROBOTS), choices=list(ROBOTS))
    ap.add_argument("--families", nargs="+", default=list(FAMILIES), choices=list(FAMILIES))
    ap.add_argument("--episodes", type=int, default=60, help="seeds per robot and family")
    ap.add_argument("--seed0", type=int, default=0)
    ap.add_argument("--procs", type=int, default=2)
    ap.add_argument("--settle", type=float, default=3.0)
    ap.add_argument("--stall", type=float, default=5.0)
    ap.add_argument("--no-recheck", action="store_true")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--paper", action="store_true")
    ap.add_argument("--json")
    ap.add_argument("--list-failures", action="store_true")
    a = ap.parse_args(argv)
    overrides = _parse_set(a.set)
    jobs = [(f, r, s, overrides, a.settle, not a.no_recheck) for r in a.robots
            for f in a.families for s in range(a.seed0, a.seed0 + a.episodes)]
    t0 = time.perf_counter()
    procs = max(1, min(a.procs, 2))
    with mp.get_context("fork").Pool(procs, maxtasksperchild=200) as pool:
        rows = list(pool.imap_unordered(run_episode, jobs, chunksize=2))
    report: dict[str, Any] = {"overrides": {k: list(v) if isinstance(v, tuple) else v
                                            for k, v in overrides.items()},
                              "wall_s": time.perf_counter() - t0, "by_robot": {},
                              "by_family": {}}
    for r in a.robots:
        report["by_robot"][r] = summarise([x for x in rows if x["robot"] == r], a.stall)
        for f in a.families:
            report["by_family"][f"{r}/{f}"] = summarise(
                [x for x in rows if x["robot"] == r and x["family"] == f], a.stall)
    if a.paper:
        report["paper"] = run_paper(overrides)
    keys = ["reachable", "reached_pct", "stuck_pct", "standstill_ge_stall_pct",
            "overshoot_ok_pct", "overshoot_max", "stayed_pct", "time_to_goal_median",
            "collisions", "recheck", "fallback_step_pct", "rho_low_step_pct", "step_ms_median",
            "step_ms_p99_median"]
    print("robot/family".ljust(26) + " ".join(k[:12].rjust(12) for k in keys))
    for name, s in [*report["by_robot"].items(), *report["by_family"].items()]:
        cells = []
        for k in keys:
            v = s.get(k)
            cells.append(("-" if v is None else f"{v:.3g}" if isinstance(v, float) else str(v))
                         .rjust(12))
        print(name.ljust(26) + " ".join(cells))
    for name, s in report["by_robot"].items():
        print(f"{name} fallback reasons: {s.get('fallback_reasons')}")
    if a.paper:
        print("paper:", json.dumps(report["paper"]))
    if a.list_failures:
        for x in sorted(rows, key=lambda x: (x["robot"], x["family"], x["seed"])):
            if x.get("reachable") and (not x["reached"] or x["standstill"] >= a.stall
                                       or (x["overshoot"] or 0) > GOAL_TOL):
                print(f"  {x['family']:7s} {x['robot']:16s} seed {x['seed']:4d} "
                      f"reached={x['reached']} still={x['standstill']:.1f}s "
                      f"over={x['overshoot']} final={x['final_dist']:.2f} {x['reasons']}")
    print(f"wall {report['wall_s']:.0f} s")
    if a.json:
        report["rows"] = rows
        with open(a.json, "w") as fh:
            json.dump(report, fh, default=float)
    return 0


if __name__ == "__main__":
    sys.exit(main())

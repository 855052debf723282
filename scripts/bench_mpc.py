"""Benchmark of TunnelMPC: solve time per backend and suboptimality against an SLSQP reference.

Closed loop on a bending reference curve (path re-fitted from the robot position every step,
r(0) = p), per backend: median and p99 wall time of ``TunnelMPC.solve`` and the fallback count;
then, on states from that run, the relative gap between the one-iteration (RTI) objective and
the best SLSQP solution of the same nonlinear problem.  Timings are wall-clock on a shared
machine: noisy.

Usage: python scripts/bench_mpc.py [--steps 300] [--robot unicycle] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np
import qpsolvers

from tunnelqp.mpc import TunnelMPC
from tunnelqp.path import PathPolynomial
from tunnelqp.robots import make_robot

N, DT = 5, 0.2
S_FIT = np.linspace(0.0, N, 51)
SIG = np.linspace(-5, 200, 20501)


def curve(sig: np.ndarray) -> np.ndarray:
    return np.stack([sig, 0.8 * np.sin(0.4 * sig)], -1)


CC = curve(SIG)


def make_path(p: np.ndarray, dp: float) -> PathPolynomial:
    s0 = SIG[np.argmin(np.sum((CC - p) ** 2, 1))]
    pts = curve(s0 + dp * S_FIT) + (p - curve(s0)) * np.exp(-2 * S_FIT)[:, None]
    return PathPolynomial.fit(S_FIT, pts, 10, p, N=N)


def run(robot_name: str, steps: int, e_max: float, **kw) -> dict:
    robot = make_robot(robot_name, radius=0.25)
    mpc = TunnelMPC(robot, N=N, dt=DT, budget=0.05, **kw)
    x = robot.initial_state([0.0, 0.3], 0.5)
    u = None
    times, fb, samples = [], 0, []
    for k in range(steps):
        path = make_path(x[:2], robot.dp_max(DT))
        sol = mpc.solve(x, u, path, e_max)
        if k > 0:
            times.append(sol.solve_time)
        fb += not sol.found
        if k % max(1, steps // 20) == 0 and sol.found:
            samples.append((x.copy(), None if u is None else u.copy(), path, sol.cost))
        u = sol.u
        x = robot.f(x, u, DT)
    t = np.array(times) * 1e3
    gaps = []
    for xs, us, path, cost in samples:
        _w1, c1, ok1 = mpc.reference_solution(xs, us, path, e_max)
        ref = c1 if ok1 else np.inf
        if np.isfinite(ref):
            gaps.append((cost - ref) / abs(ref))
    return {"median_ms": float(np.median(t)), "p99_ms": float(np.percentile(t, 99)),
            "fallbacks": int(fb), "steps": steps,
            "rel_gap_vs_slsqp_median": float(np.median(gaps)) if gaps else None,
            "rel_gap_vs_slsqp_max": float(np.max(gaps)) if gaps else None,
            "final_x": float(x[0])}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--robot", default="unicycle")
    ap.add_argument("--e-max", type=float, default=0.2)
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    configs = {"osqp-persistent": {}, "clarabel-socp": {"tunnel": "socp"}}
    for name in qpsolvers.available_solvers:
        configs[f"qpsolvers:{name}"] = {"solver": f"qpsolvers:{name}"}
    out = {}
    for label, kw in configs.items():
        out[label] = r = run(a.robot, a.steps, a.e_max, **kw)
        print(f"{label:22s} median {r['median_ms']:.3f} ms  p99 {r['p99_ms']:.3f} ms  "
              f"fallbacks {r['fallbacks']}/{r['steps']}  gap vs SLSQP median "
              f"{r['rel_gap_vs_slsqp_median']}  max {r['rel_gap_vs_slsqp_max']}")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"robot": a.robot, "N": N, "dt": DT, "results": out}, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())

r"""Benchmark of TunnelMPC: solve time per backend, gap to an SLSQP reference, closed-loop cost.

1. Solve time.  Closed loop on a bending reference curve (path re-fitted from the robot
   position every step, r(0) = p), per backend: median and p99 wall time of
   ``TunnelMPC.solve`` (the whole step: linearisation, QP, rollout, certificate) and the
   fallback count; then, on states from that run, the relative gap between the one-iteration
   (RTI) objective and the best SLSQP solution of the same nonlinear problem.
2. Condensed vs sparse formulation (``formulation``): the linearisations of a closed-loop
   run solved in both forms by DAQP and OSQP (solver time only, solutions compared).
3. Closed loop on the paper's scenes (``static`` and its four Fig. 3 variants, ``corridor``),
   each from its own start and from ``--jitters`` starts moved by up to 10 cm / 0.2 rad
   (seeded), with the full controller (MPC backend DAQP), one real-time iteration versus
   iterated to convergence (``max_iterations=100``, ``mpc_budget=0.15``).  A single run is
   chaotic (which way round an obstacle, when to turn back), so the ensemble is compared:
   the mean and median of ``rel`` over the runs both reach.  The closed-loop performance
   measures are the time to goal T_g and the integrated distance to goal
   :math:`J_d = \sum_k \Delta t\,\|p_k - p_g\|`
   (lower is better; continuous, unlike T_g which moves in steps of dt, 1.9 % of 10.6 s),
   plus the input-rate cost :math:`\sum_k \Delta u_k^T R\,\Delta u_k` of the applied inputs.
   ``rel`` = (one iteration - converged) / converged.

Timings are wall-clock on a shared machine: noisy.

Usage: python scripts/bench_mpc.py [--steps 300] [--robot unicycle] [--json FILE]
       [--skip-closed-loop] [--jitters 3]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

import numpy as np
import qpsolvers

from tunnelqp.mpc import QP, Backend, QPSolution, QPStructure, TunnelMPC
from tunnelqp.path import PathPolynomial
from tunnelqp.robots import make_robot

N, DT = 5, 0.2
S_FIT = np.linspace(0.0, N, 51)
SIG = np.linspace(-5, 200, 20501)


def curve(sig: np.ndarray) -> np.ndarray:
    return np.stack([sig, 0.8 * np.sin(0.4 * sig)], -1)


CC = curve(SIG)


class RecordingBackend:
    """A backend that keeps a copy of every QP it is given, then solves it with ``inner``."""

    def __init__(self, inner: Backend) -> None:
        self.inner = inner
        self.name = f"recording {inner.name}"
        self.qps: list[QP] = []

    def setup(self, structure: QPStructure) -> None:
        self.inner.setup(structure)

    def reset(self) -> None:
        self.inner.reset()

    @property
    def persistent(self) -> bool:
        return self.inner.persistent

    def solve(self, qp: QP, time_left: float) -> QPSolution:
        self.qps.append(qp.copy())
        return self.inner.solve(qp, time_left)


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


def formulation(robot_name: str, steps: int, e_max: float) -> dict:
    """Condensed vs sparse QP on the linearisations of a closed-loop run (solver time only).

    Sparse form: variables z = (w, dx_1..dx_N) (states as variables, dx_k = x_k - xbar_k),
    equality rows dx_{k+1} = A_k dx_k + B_k (u_k - ubar_k), the same cost, tunnel rows and
    bounds.  Both forms go to DAQP (equalities as sense 5) and to a persistent OSQP workspace
    (full block pattern, warm start); the solutions w must agree.  Assembling the sparse form
    needs at least the same work as condensing, so solver time decides.
    """
    import daqp
    import osqp
    import scipy.sparse as sp

    robot = make_robot(robot_name, radius=0.25)
    mpc = TunnelMPC(robot, N=N, dt=DT, budget=0.05, solver="daqp")
    recorder = RecordingBackend(mpc.backend)
    mpc.backend = recorder
    x = robot.initial_state([0.0, 0.3], 0.5)
    u = None
    for _ in range(steps):
        path = make_path(x[:2], robot.dp_max(DT))
        sol = mpc.solve(x, u, path, e_max)
        u = sol.u
        x = robot.f(x, u, DT)
    records = recorder.qps
    st = mpc.structure
    nu, nx, nw, M = robot.nu, robot.nx, st.nw, st.facets
    nz = nw + N * nx

    def sparse_qp(qp: QP) -> tuple:
        wbar, Xbar, u_prev, T, ebar = qp.wbar.reshape(N, -1), qp.Xbar, qp.u_prev, qp.T, qp.ebar
        A, B = robot.stage_jacobians(Xbar, wbar[:, :nu], DT)
        zbar = np.concatenate([wbar.ravel(), np.zeros(N * nx)])
        L = np.zeros((N, 2, nz))  # e_k = ebar_k + L_k (z - zbar)
        Eq = np.zeros((N * nx, nz))
        for k in range(N):
            L[k][:, st.ds_cols[:k + 1]] = T[k][:, None]
            L[k][:, nw + k * nx:nw + k * nx + 2] -= np.eye(2)
            rows = slice(k * nx, (k + 1) * nx)
            Eq[rows, nw + k * nx:nw + (k + 1) * nx] = np.eye(nx)
            Eq[rows, st.u_cols[k * nu:(k + 1) * nu]] = -B[k]
            if k > 0:
                Eq[rows, nw + (k - 1) * nx:nw + k * nx] = -A[k]
        beq = Eq[:, :nw] @ wbar.ravel()
        LN = L[-1]
        P = 2 * mpc.ce * LN.T @ LN
        P[:nw, :nw] += st.P_R + st.prox * np.eye(nw)
        q = 2 * mpc.ce * LN.T @ (ebar[-1] - LN @ zbar)
        q[:nw] += st.q_s + st.Q_prev @ u_prev - st.prox * wbar.ravel()
        Atun = np.einsum("mj,kjc->kmc", qp.normals, L).reshape(N * M, nz)
        utun = (st.cfac * qp.e_max - ebar @ qp.normals.T).ravel() + Atun @ zbar
        srow = np.zeros((1, nz))
        srow[0, st.ds_cols] = 1.0
        Ag = np.vstack([srow, Atun, Eq])
        lo = np.concatenate([st.w_lo, np.full(N * nx, -1e30), [-1e30], np.full(N * M, -1e30),
                             beq])
        hi = np.concatenate([st.w_hi, np.full(N * nx, 1e30), [qp.u[nw]], utun, beq])
        return P, q, Ag, lo, hi

    def osqp_solver(P0: np.ndarray, Ag0: np.ndarray, n: int):
        """Persistent OSQP on the block pattern of (P0, [I; Ag0]) for the dense data arrays."""
        Pmask = np.triu(P0 != 0) | np.triu(np.ones((n, n), bool)) if n == nw else np.triu(
            np.abs(P0) + 1 > 0)
        Amask = np.vstack([np.eye(n, dtype=bool), np.ones_like(Ag0, dtype=bool)])
        Pidx, Aidx = np.flatnonzero(Pmask.T.ravel()), np.flatnonzero(Amask.T.ravel())
        solver = osqp.OSQP()
        solver.setup(sp.csc_matrix(Pmask.astype(float)), np.zeros(n),
                     sp.csc_matrix(Amask.astype(float)), -np.ones(Amask.shape[0]),
                     np.ones(Amask.shape[0]), verbose=False, polishing=False,
                     warm_starting=True, eps_abs=1e-5, eps_rel=1e-5, max_iter=4000,
                     check_termination=5)

        def solve(P, q, Ag, lo, hi):
            Afull = np.vstack([np.eye(n), Ag])
            solver.update(Px=P.T.ravel()[Pidx], q=q, Ax=Afull.T.ravel()[Aidx],
                          l=np.maximum(lo, -np.inf), u=hi)
            res = solver.solve(raise_error=False)
            return np.array(res.x)[:nw], res.info.status_val in (1, 2)

        return solve

    def daqp_solve(P, q, Ag, lo, hi, n_eq):
        sense = np.zeros(lo.size, dtype=np.int32)
        if n_eq:
            sense[-n_eq:] = 5
        xs, _f, flag, _info = daqp.solve(P, q, Ag, hi, lo, sense)
        return np.array(xs)[:nw], flag == 1

    dense_cond, dense_sparse, os_cond, os_sparse = [], [], [], []
    qp0 = sparse_qp(records[0])
    osq_c = osqp_solver(records[0].P, records[0].A[nw:], nw)
    osq_s = osqp_solver(qp0[0], qp0[2], nz)
    agree = 0.0
    fails = 0
    for rec in records:
        Pc, qc, Ac, lc, uc = rec.P, rec.q, rec.A, rec.l, rec.u
        lc = np.maximum(lc, -1e30)
        uc = np.minimum(uc, 1e30)
        Ps, qs, As, ls, us = sparse_qp(rec)
        for sink, fn, args in ((dense_cond, daqp_solve, (Pc, qc, Ac[nw:], lc, uc, 0)),
                               (dense_sparse, daqp_solve, (Ps, qs, As, ls, us, N * nx)),
                               (os_cond, osq_c, (Pc, qc, Ac[nw:], lc, uc)),
                               (os_sparse, osq_s, (Ps, qs, As, ls, us))):
            t = time.perf_counter()
            w, ok = fn(*args)
            sink.append((time.perf_counter() - t, w))
            fails += not ok
        agree = max(agree, float(np.max(np.abs(dense_sparse[-1][1] - dense_cond[-1][1]))))
    out = {"qps": len(records), "max_w_difference_daqp_sparse_vs_condensed": agree,
           "solver_failures": fails}
    for label, ts in (("daqp_condensed", dense_cond), ("daqp_sparse", dense_sparse),
                      ("osqp_condensed", os_cond), ("osqp_sparse", os_sparse)):
        t = np.array([v[0] for v in ts]) * 1e3
        out[label] = {"median_ms": float(np.median(t)), "p99_ms": float(np.percentile(t, 99))}
        print(f"formulation {label:15s} median {out[label]['median_ms']:.4f} ms  "
              f"p99 {out[label]['p99_ms']:.4f} ms")
    print(f"formulation: {len(records)} QPs, max |w_sparse - w_condensed| (DAQP) {agree:.2e}, "
          f"solver failures {fails}")
    return out


PAPER_SCENES = ("static", "static_rho", "static_hull", "static_external", "static_goal",
                "corridor")


def closed_loop_run(scene: Any, iterations: int, budget: float) -> dict:
    """One full-controller run of a scene (name or Scenario); the measures of the docstring."""
    from tunnelqp.controller import TunnelController
    from tunnelqp.scenarios import load_scenario
    from tunnelqp.simulation import simulate

    sc = load_scenario(scene) if isinstance(scene, str) else scene
    prm = sc.controller_params().replace(max_iterations=iterations, mpc_budget=budget,
                                         solver="daqp")
    res = simulate(sc, TunnelController(sc.robot, prm), keep_infos=True)
    d = np.linalg.norm(res.states[:, :2] - res.goal, axis=1)
    du = np.diff(np.vstack([np.zeros(res.inputs.shape[1]), res.inputs]), axis=0)
    its = [i.mpc.iterations for i in res.step_infos if getattr(i, "mpc", None) is not None]
    return {"status": res.status, "time_to_goal": res.time_to_goal,
            "J_d": float(np.sum(d[:-1]) * res.dt),
            "rate_cost": float(np.sum(du * du * np.asarray(prm.R))),
            "fallbacks": int(res.fallbacks), "iterations_median": float(np.median(its))}


def closed_loop(jitters: int = 3, seed: int = 0) -> dict:
    """One iteration vs converged on the paper's scenes, each from its start and from
    ``jitters`` starts moved by up to 10 cm and 0.2 rad (seeded): a single run is chaotic
    (which side of an obstacle, when to turn back), so the ensemble is what is compared."""
    import dataclasses

    from tunnelqp.scenarios import load_scenario

    rng = np.random.default_rng(seed)
    out: dict[str, Any] = {"runs": []}
    rels = []
    for scene in PAPER_SCENES:
        base = load_scenario(scene)
        for k in range(jitters + 1):
            x0 = base.x0.copy()
            if k:
                x0[:2] += rng.uniform(-0.1, 0.1, 2)
                if x0.size > 2:
                    x0[2] += rng.uniform(-0.2, 0.2)
            sc = dataclasses.replace(base, x0=x0)
            one = closed_loop_run(sc, 1, 0.02)
            conv = closed_loop_run(sc, 100, 0.15)
            both = one["status"] == conv["status"] == "reached"
            rel = (one["J_d"] - conv["J_d"]) / conv["J_d"] if both else None
            if rel is not None:
                rels.append(rel)
            out["runs"].append({"scene": scene, "start": k, "x0": x0.tolist(),
                                "one_iteration": one, "converged": conv, "rel_J_d": rel})
            print(f"{scene:16s} start {k}  1 iteration {one['status']:8s} T_g "
                  f"{one['time_to_goal']}  J_d {one['J_d']:7.3f} | converged "
                  f"{conv['status']:8s} T_g {conv['time_to_goal']}  J_d {conv['J_d']:7.3f}"
                  f" (iterations median {conv['iterations_median']}) | rel J_d "
                  f"{'-' if rel is None else f'{rel:+.4f}'}")
    r = np.asarray(rels)
    n_runs = len(out["runs"])
    out["summary"] = {"runs": n_runs, "both_reached": int(r.size),
                      "rel_J_d_mean": float(r.mean()) if r.size else None,
                      "rel_J_d_median": float(np.median(r)) if r.size else None,
                      "rel_J_d_max": float(r.max()) if r.size else None,
                      "rel_J_d_min": float(r.min()) if r.size else None}
    if r.size:
        print(f"closed loop: {r.size}/{n_runs} runs reached by both; rel J_d (1 iteration vs "
              f"converged) mean {r.mean():+.4f}, median {np.median(r):+.4f}, max "
              f"{r.max():+.4f}, min {r.min():+.4f}")
    else:
        print(f"closed loop: none of the {n_runs} runs was reached by both")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--robot", default="unicycle")
    ap.add_argument("--e-max", type=float, default=0.2)
    ap.add_argument("--json", default=None)
    ap.add_argument("--skip-closed-loop", action="store_true")
    ap.add_argument("--jitters", type=int, default=3,
                    help="perturbed starts per scene in the closed-loop comparison")
    a = ap.parse_args(argv)
    configs = {"daqp-persistent": {"solver": "daqp"}, "osqp-persistent": {"solver": "osqp"},
               "clarabel-socp": {"tunnel": "socp"}}
    for name in qpsolvers.available_solvers:
        configs[f"qpsolvers:{name}"] = {"solver": f"qpsolvers:{name}"}
    out = {}
    for label, kw in configs.items():
        out[label] = r = run(a.robot, a.steps, a.e_max, **kw)
        print(f"{label:22s} median {r['median_ms']:.3f} ms  p99 {r['p99_ms']:.3f} ms  "
              f"fallbacks {r['fallbacks']}/{r['steps']}  gap vs SLSQP median "
              f"{r['rel_gap_vs_slsqp_median']}  max {r['rel_gap_vs_slsqp_max']}")
    form = formulation(a.robot, a.steps, a.e_max)
    closed = {} if a.skip_closed_loop else closed_loop(a.jitters)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"robot": a.robot, "N": N, "dt": DT, "results": out,
                       "formulation": form, "closed_loop": closed}, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())

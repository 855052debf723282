#!/usr/bin/env python
"""Where the cold compile time of the first use goes, per numba kernel.

Runs one child process per scenario with an empty ``NUMBA_CACHE_DIR`` (a temporary directory,
so no existing cache is read or written) and records numba's ``"numba:compile"`` events
(public event API, :mod:`numba.core.event`): for each compilation of a dispatcher its
inclusive CPU time (thread time, callees compiled on the way included), its exclusive time
(its own typing, lowering and LLVM work, which includes optimising and code-generating the
callees linked into its module) and the part of that spent in LLVM's module optimisation and
code generation (:class:`numba.core.codegen.CPUCodeLibrary` methods, timed by wrapping them;
the report also gives the process's LLVM time per part: the function passes after lowering,
the module passes over each library with its callees linked in, and machine code).
Each compilation is tagged with the phase it happened in: ``import``, ``warm_up``
(:func:`tunnelqp.world.warmup.ensure_warm`; skipped with ``--no-warm-up``), ``controller``
(the controller's warm-up steps) and ``simulate`` (the scene's run, its first step
included: what the warm-up steps left to compile).

Usage::

    python scripts/profile_compile.py [--scenarios corridor omni_static bicycle_slalom]
                                      [--no-warm-up] [--tree DIR] [--json F] [--top 40]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, sys, time
from numba.core import codegen, event

PHASE = ["import"]
STACK = []          # open compilations: [name, start, child_time, llvm_time]
RECORDS = []
LLVM = [0.0]        # LLVM time not inside any compilation
LLVM_BY = {}        # LLVM time per CPUCodeLibrary method


class Rec(event.Listener):
    def on_start(self, ev):
        d = ev.data or {}
        disp = d.get("dispatcher")
        f = getattr(disp, "py_func", None)
        name = f"{getattr(f, '__module__', '?')}.{getattr(f, '__qualname__', '?')}"
        STACK.append([name, time.thread_time(), 0.0, 0.0, str(d.get("args"))])

    def on_end(self, ev):
        name, t0, child, llvm, args = STACK.pop()
        incl = time.thread_time() - t0
        RECORDS.append(dict(kernel=name, args=args, phase=PHASE[0], incl=incl,
                            excl=incl - child, llvm=llvm, depth=len(STACK)))
        if STACK:
            STACK[-1][2] += incl


event.register("numba:compile", Rec())


def _timed(cls, meth):
    orig = getattr(cls, meth)

    def wrapper(self, *a, **k):
        t0 = time.thread_time()
        try:
            return orig(self, *a, **k)
        finally:
            dt = time.thread_time() - t0
            LLVM_BY[meth] = LLVM_BY.get(meth, 0.0) + dt
            if STACK:
                STACK[-1][3] += dt
            else:
                LLVM[0] += dt
    setattr(cls, meth, wrapper)


for meth in ("_optimize_functions", "_optimize_final_module", "_finalize_final_module",
             "_get_compiled_object"):
    if hasattr(codegen.CPUCodeLibrary, meth):
        _timed(codegen.CPUCodeLibrary, meth)

cpu = {}
t = time.process_time()
import tunnelqp
from tunnelqp.world import warmup
cpu["import"] = time.process_time() - t
NAME, WARM = sys.argv[1], sys.argv[2] == "1"
PHASE[0] = "warm_up"
t = time.process_time()
if WARM:
    warmup.ensure_warm()
else:
    warmup._WARM = True  # profiling only: what the scene itself compiles
cpu["warm_up"] = time.process_time() - t
sc = tunnelqp.load_scenario(NAME)
PHASE[0] = "controller"
t = time.process_time()
ctrl = tunnelqp.TunnelController(sc.robot, sc.controller_params().replace(budget_clock="frozen"))
cpu["controller"] = time.process_time() - t
PHASE[0] = "simulate"
t = time.process_time()
tunnelqp.simulate(sc, ctrl)
cpu["simulate"] = time.process_time() - t
passes = {}
from numba.core.dispatcher import Dispatcher
for m in list(sys.modules.values()):
    if not getattr(m, "__name__", "").startswith("tunnelqp"):
        continue
    for v in vars(m).values():
        if isinstance(v, Dispatcher):
            for cres in v.overloads.values():
                pt = (cres.metadata or {}).get("pipeline_times", {}).get("nopython", {})
                for key, tm in pt.items():
                    name = key.split("_", 1)[-1]
                    passes[name] = passes.get(name, 0.0) + tm.init + tm.run + tm.finalize
print(json.dumps(dict(cpu=cpu, records=RECORDS, llvm_outside=LLVM[0], llvm_by=LLVM_BY,
                 passes=passes)))
"""


def _child(name: str, warm: bool, tree: Path) -> dict:
    with tempfile.TemporaryDirectory(prefix="tunnelqp-profile-compile-") as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache,
               "PYTHONPATH": str(tree)}
        res = subprocess.run([sys.executable, "-c", CHILD, name, "1" if warm else "0"],
                             env=env, capture_output=True, text=True, check=False)
    if res.returncode != 0:
        raise SystemExit(f"child failed for {name}:\n{res.stderr}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def _report(name: str, out: dict, top: int) -> None:
    recs = out["records"]
    per: dict[str, dict] = {}
    for r in recs:
        k = per.setdefault(r["kernel"], dict(n=0, excl=0.0, llvm=0.0, incl_top=0.0,
                                            phases=set(), sigs=set()))
        k["n"] += 1
        k["excl"] += r["excl"]
        k["llvm"] += r["llvm"]
        k["phases"].add(r["phase"])
        k["sigs"].add(r["args"])
        if r["depth"] == 0:
            k["incl_top"] += r["incl"]
    total = sum(r["excl"] for r in recs)
    llvm = sum(r["llvm"] for r in recs)
    by_phase: dict[str, float] = {}
    for r in recs:
        by_phase[r["phase"]] = by_phase.get(r["phase"], 0.0) + r["excl"]
    print(f"\n== {name}: process CPU {json.dumps({k: round(v, 2) for k, v in out['cpu'].items()})}")
    print(f"   {len(recs)} compilations of {len(per)} kernels, {total:.1f} s exclusive "
          f"({llvm:.1f} s LLVM opt+codegen); by phase "
          f"{ {k: round(v, 1) for k, v in by_phase.items()} }")
    by = out.get("llvm_by", {})
    print("   LLVM by part: " + ", ".join(
        f"{label} {by.get(meth, 0.0):.1f} s" for meth, label in (
            ("_optimize_functions", "function passes"),
            ("_optimize_final_module", "module passes (linked callees included)"),
            ("_finalize_final_module", "machine code"))))
    top_passes = sorted(out.get("passes", {}).items(), key=lambda kv: -kv[1])[:6]
    print("   numba passes (tunnelqp kernels, inclusive of nested compilations): "
          + ", ".join(f"{k} {v:.1f} s" for k, v in top_passes))
    print(f"   {'kernel':58s} {'n':>2s} {'sigs':>4s} {'excl':>6s} {'llvm':>6s} "
          f"{'top-incl':>8s}  phases")
    for kname, k in sorted(per.items(), key=lambda kv: -kv[1]["excl"])[:top]:
        print(f"   {kname[:58]:58s} {k['n']:2d} {len(k['sigs']):4d} {k['excl']:6.2f} "
              f"{k['llvm']:6.2f} {k['incl_top']:8.2f}  {','.join(sorted(k['phases']))}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", nargs="+", default=["corridor"])
    ap.add_argument("--no-warm-up", action="store_true",
                    help="skip ensure_warm: only what the scene's run compiles")
    ap.add_argument("--top", type=int, default=40)
    ap.add_argument("--tree", type=Path, default=REPO,
                    help="directory holding the tunnelqp package to profile")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    outs = {}
    for name in args.scenarios:
        outs[name] = _child(name, not args.no_warm_up, args.tree)
        _report(name, outs[name], args.top)
    if args.json:
        args.json.write_text(json.dumps(outs, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

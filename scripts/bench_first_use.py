#!/usr/bin/env python
"""First use: CPU and wall time of ``import tunnelqp`` + the first controller, cold and warm.

Each tree (a git ref of this repository, or ``.`` for the working tree) is copied into a fresh
directory (the package only, no ``__pycache__``), byte-compiled as ``pip install`` does, and
run in child processes:

- **cold**: the first process, numba's on-disk cache empty (it lives in ``__pycache__`` next
  to the sources, as after a fresh install); it compiles every kernel the first use needs;
- **warm**: the next processes, which load the kernels from that cache.

A child does ``import tunnelqp``, ``load_scenario("corridor")``, ``TunnelController(...)``
(its warm-up steps included) and, separately timed, ``simulate`` of the scene.  The CPU time
is the child's user + sys (``os.wait4``), which on a shared machine is what the work costs;
wall times are given too, with the load average.  Trees are run alternately, round by round,
so that a change of the machine's load hits both.

Usage::

    python scripts/bench_first_use.py --trees main . [--rounds 1] [--warm 3] [--parallel]
                                      [--json F]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

CHILD = """
import json, sys, time
t0 = (time.process_time(), time.perf_counter())
def lap(t):
    return [round(time.process_time() - t[0], 3), round(time.perf_counter() - t[1], 3)]
import tunnelqp
out = {"import": lap(t0)}
t1 = (time.process_time(), time.perf_counter())
sc = tunnelqp.load_scenario("corridor")
ctrl = tunnelqp.TunnelController(sc.robot, sc.controller_params())
out["first_controller"] = lap(t1)
t2 = (time.process_time(), time.perf_counter())
tunnelqp.simulate(sc, ctrl)
out["simulate"] = lap(t2)
print(json.dumps(out))
"""


def _copy_tree(ref: str, dest: Path) -> None:
    """The package of ``ref`` (``.``: the working tree) into ``dest``, byte-compiled."""
    dest.mkdir(parents=True)
    if ref == ".":
        shutil.copytree(REPO / "tunnelqp", dest / "tunnelqp",
                        ignore=shutil.ignore_patterns("__pycache__"))
    else:
        archive = subprocess.run(["git", "-C", str(REPO), "archive", ref, "tunnelqp"],
                                 capture_output=True, check=True).stdout
        subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)
    subprocess.run([sys.executable, "-m", "compileall", "-q", str(dest / "tunnelqp")],
                   check=True)


def _child(tree: Path) -> dict:
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONDONTWRITEBYTECODE", "NUMBA_CACHE_DIR")}
    env["PYTHONPATH"] = str(tree)
    load = os.getloadavg()[0]
    w0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-c", CHILD], cwd=tree, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _, status, ru = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - w0
    out, err = proc.stdout.read(), proc.stderr.read()
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"child failed in {tree}:\n{err}")
    res = json.loads(out.strip().splitlines()[-1])
    res.update(cpu=round(ru.ru_utime + ru.ru_stime, 2), wall=round(wall, 2),
               load=round(load, 2), notice=sum("compiling the numba kernels" in ln
                                              for ln in err.splitlines()))
    return res


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trees", nargs="+", default=["main", "."],
                    help="git refs of this repository, '.' for the working tree")
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--warm", type=int, default=3, help="warm runs per tree and round")
    ap.add_argument("--parallel", action="store_true",
                    help="run the trees' cold processes at the same time (and their warm ones "
                         "interleaved), so that a change of the machine's load hits all alike")
    ap.add_argument("--json", type=Path, help="write every run here")
    args = ap.parse_args(argv)
    runs: dict[str, list[dict]] = {t: [] for t in args.trees}
    with tempfile.TemporaryDirectory(prefix="tunnelqp-first-use-") as tmp:
        for r in range(args.rounds):
            order = args.trees if r % 2 == 0 else args.trees[::-1]
            trees = {ref: Path(tmp) / f"r{r}-{i}" for i, ref in enumerate(order)}
            for ref, tree in trees.items():
                _copy_tree(ref, tree)
            colds, warms = {}, {ref: [] for ref in order}
            if args.parallel:
                with ThreadPoolExecutor(len(order)) as pool:
                    colds = dict(zip(order, pool.map(_child, [trees[ref] for ref in order]),
                                     strict=True))
                for _ in range(args.warm):
                    for ref in order:
                        warms[ref].append(_child(trees[ref]))
            for ref in order:
                if not args.parallel:
                    colds[ref] = _child(trees[ref])
                    warms[ref] = [_child(trees[ref]) for _ in range(args.warm)]
                cold, warm = colds[ref], warms[ref]
                runs[ref].append({"cold": cold, "warm": warm})
                wc = statistics.median(w["cpu"] for w in warm)
                print(f"round {r} {ref:>10}: cold {cold['cpu']:6.1f} s CPU ({cold['wall']:.0f} s "
                      f"wall, load {cold['load']}, notice x{cold['notice']}; import "
                      f"{cold['import'][0]} s, first controller {cold['first_controller'][0]} s,"
                      f" simulate {cold['simulate'][0]} s) | warm median {wc:.2f} s CPU "
                      f"(import {statistics.median(w['import'][0] for w in warm):.2f}, first "
                      f"controller {statistics.median(w['first_controller'][0] for w in warm):.2f},"
                      f" simulate {statistics.median(w['simulate'][0] for w in warm):.2f};"
                      f" notice x{max(w['notice'] for w in warm)})", flush=True)
    if args.json:
        args.json.write_text(json.dumps(runs, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

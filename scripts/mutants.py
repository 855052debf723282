"""Mutation testing of the lines the no-collision argument rests on.

Each site is a code snippet that occurs exactly once in ``tunnelqp/**/*.py`` (found by text
search, so the list survives files moving), the *wrong* replacement, why the line matters, and
the tests that must catch it.  For every site the runner copies ``tunnelqp/``, ``tests/`` and
``pyproject.toml`` to one temporary directory, applies the replacement there, runs the site's
tests with ``pytest -x -q`` (``PYTHONPATH`` = the copy, its own ``NUMBA_CACHE_DIR``), restores
the file, and reports ``killed`` (the tests failed: good), ``survived`` (they passed: a missing
test), ``error`` (pytest could not run them) or ``timeout``.  One copy for all sites: the
numba kernels of the files a mutant does not touch are compiled once per run.

Usage::

    python scripts/mutants.py                 # all sites, writes docs/mutation.md
    python scripts/mutants.py --list          # the sites
    python scripts/mutants.py -k cert_gap     # sites whose name contains the text
    python scripts/mutants.py --baseline      # also run each subset unmutated (must pass)

Every surviving mutant on a safety line is a missing test: add the test, re-run.  A mutant
that cannot change behaviour (an *equivalent* mutant) is not a site: e.g. the certificate's
per-sample test ``d_k <= e_max`` is implied by the pairwise gap test
``(d_k + d_{k+1} + l)/2 <= e_max`` (a sample is also within ``d_{k+1} + l`` of the next
sample's witness), so weakening it alone changes nothing.
``tests/test_mutation_sites.py`` checks that every snippet still occurs exactly once.
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Site:
    name: str
    snippet: str
    replacement: str
    why: str
    tests: tuple[str, ...]


SITES: tuple[Site, ...] = (
    Site("cert_gap",
         "if k > 0 and not 0.5 * (d_prev + d + ell) <= e_max:",
         "if k > 0 and not 0.5 * (d_prev + d) <= e_max:",
         "MPC segment certificate without the gap term ell: points between two samples of the "
         "travelled segment may leave the tunnel",
         ("tests/test_guarantee_certificate.py",)),
    Site("cert_state_bounds",
         "        if np.any(xb < xlo - FEAS_TOL) or np.any(xb > xhi + FEAS_TOL):\n"
         "            return False",
         "        if np.any(xb < xlo - FEAS_TOL) or np.any(xb > xhi + FEAS_TOL):\n"
         "            pass",
         "certificate without the state bounds (the bicycle's steering angle may leave its "
         "range)",
         ("tests/test_guarantee_certificate.py",)),
    Site("cert_spacing",
         "ell = math.hypot(dx, dy) / (K - 1)",
         "ell = math.hypot(dx, dy) / (2 * (K - 1))",
         "certificate's gap term computed with half the sample spacing",
         ("tests/test_guarantee_certificate.py",)),
    Site("cert_grid_domain",
         "self._s_grid = (s_max, np.linspace(0.0, s_max, n_grid))",
         "self._s_grid = (s_max, np.linspace(0.0, 2.0 * s_max, n_grid))",
         "certificate witnesses taken beyond s_max, where r̂ is not the planned path (the "
         "error bound holds on [0, N] only)",
         ("tests/test_guarantee_certificate.py",)),
    Site("cert_endpoint",
         "x1 = robot.f(x, w[0, :nu], self.dt)\n                X[1] = x1",
         "x1 = robot.f(x, 0.5 * w[0, :nu], self.dt)\n                X[1] = x1",
         "the certificate checks a shorter segment than the one travelled",
         ("tests/test_guarantee_certificate.py",)),
    Site("fallback_standstill",
         "        if not certified:\n            u = np.asarray(robot.standstill(x), dtype=float)",
         "        if False:\n            u = np.asarray(robot.standstill(x), dtype=float)",
         "MPC fallback keeps a turn input that moves the position instead of standing still",
         ("tests/test_guarantee_certificate.py",)),
    Site("path_lipschitz",
         "L = min(d1, gd1 + 0.5 * h * d2) + L_path",
         "L = min(d1, gd1 + 0.5 * h * d2)",
         "path error bound without the polyline's Lipschitz term: a spike narrower than the "
         "error grid is missed, epsilon under-estimates |r̂ - r|",
         ("tests/test_guarantee_path.py",)),
    Site("path_grid_term",
         "eps = max(eps, 0.5 * (prev + cur + L * h))",
         "eps = max(eps, 0.5 * (prev + cur))",
         "path error bound = the grid maximum only (no Lipschitz margin between grid points)",
         ("tests/test_guarantee_path.py",)),
    Site("path_markov_bound",
         "d1 = scale * float(np.sum(norms * k**2))",
         "d1 = scale * float(np.sum(norms * k))",
         "Markov bound of |r̂'| too small (|T_k'| <= k^2, not k)",
         ("tests/test_guarantee_path.py",)),
    Site("tunnel_radius_epsilon",
         "return min(rho - epsilon, fraction * rho)",
         "return min(rho, fraction * rho)",
         "tunnel radius rule min(rho - eps, f rho) without the fit error: the tunnel leaves the "
         "rho-neighbourhood of the clear path r",
         ("tests/test_guarantee_tunnel.py",)),
    Site("controller_e_max",
         "e_max = tunnel_radius(path.rho, path.epsilon, p.p0_fraction)",
         "e_max = tunnel_radius(path.rho, 0.0, p.p0_fraction)",
         "the controller passes the MPC a tunnel radius that ignores the path's fit error",
         ("tests/test_guarantee_tunnel.py",)),
    Site("collision_tol",
         "COLLISION_TOL = 1e-9",
         "COLLISION_TOL = 1e-3",
         "simulator collision tolerance 1 mm: sub-millimetre penetrations go unreported",
         ("tests/test_guarantee_simulation.py",)),
    Site("dilation_factor",
         "R = r * outer_radius_factor(quad_segs)",
         "R = r",
         "conservative dilation without the circumscription factor: GEOS's round buffer is "
         "inscribed in the Minkowski sum, so the dilated obstacle misses slivers of it",
         ("tests/test_obstacles.py", "tests/test_guarantee_simulation.py")),
    Site("circle_circumscribed",
         "return np.column_stack([np.cos(ang), np.sin(ang)]) / math.cos(math.pi / n)",
         "return np.column_stack([np.cos(ang), np.sin(ang)])",
         "circle polygons inscribed instead of circumscribed: the controller sees less than "
         "the true obstacle",
         ("tests/test_obstacles.py",)),
    Site("star_union_radial_check",
         "if ok:  # = shapely.Polygon(ring), built the cheapest way",
         "if len(ring) >= 4:  # = shapely.Polygon(ring), built the cheapest way",
         "star union's radial check skipped: a radial envelope that is not strictly "
         "starshaped w.r.t. xr becomes a star obstacle",
         ("tests/test_guarantee_defensive.py",)),
    Site("star_hull_r0_rg",
         "    if shapely.intersects(star, scene.pts).any():\n"
         "        raise _Failure(f\"star hull of cluster",
         "    if False:\n"
         "        raise _Failure(f\"star hull of cluster",
         "no check that the cluster's star hull leaves r0 and rg free",
         ("tests/test_guarantee_defensive.py",)),
    Site("star_clean_check",
         "    return p if is_strictly_starshaped(p, xr) else None",
         "    return p",
         "GEOS fallback of the star union returns a union that is not strictly starshaped",
         ("tests/test_guarantee_defensive.py",)),
    Site("escape_segment_clear",
         "    return (_beyond(obstacles, lines, 0.0, strict=True)",
         "    return (_beyond(obstacles, lines, -1.0, strict=True)",
         "the substitute inputs' segment test (escapes, realignments, turn legs, planned "
         "turns) no longer asks the travelled segment to miss the obstacles: only its end",
         ("tests/test_manoeuvre.py", "tests/test_liveness.py")),
    Site("substitute_state_bounds",
         "    if not robot.state_in_bounds(x1):\n        return False",
         "    if False:\n        return False",
         "a substitute input (escape, realignment, capture, turn leg, planned turn) certified "
         "without asking its next state to keep the robot's state bounds (a car's steering "
         "past its lock)",
         ("tests/test_liveness.py::test_step_certified_asks_the_segment_the_end_and_the_bounds",
          "tests/test_manoeuvre.py")),
    Site("manoeuvre_recheck",
         "        if not certified(robot, x, u, dt, polys, floor):",
         "        if False:",
         "a planned turn's input applied without certifying it again against its own step's "
         "obstacles (the world may differ from the one planned in)",
         ("tests/test_manoeuvre.py",)),
)

def find_site(root: Path, site: Site) -> tuple[Path, int]:
    """The file holding ``site.snippet`` (exactly once in tunnelqp/**/*.py), and its count."""
    hits = []
    for f in sorted((root / "tunnelqp").rglob("*.py")):
        n = f.read_text().count(site.snippet)
        if n:
            hits.append((f, n))
    total = sum(n for _, n in hits)
    return (hits[0][0] if hits else None), total


def copy_tree(dst: Path) -> None:
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".pytest_cache")
    for d in ("tunnelqp", "tests"):
        shutil.copytree(ROOT / d, dst / d, ignore=ignore)
    shutil.copy2(ROOT / "pyproject.toml", dst / "pyproject.toml")


def run_tests(work: Path, tests: tuple[str, ...], timeout: float, env: dict) -> tuple[str, float]:
    cmd = [sys.executable, "-m", "pytest", *tests, "-x", "-q", "-p", "no:cacheprovider",
           "--no-header"]
    t0 = time.perf_counter()
    try:
        r = subprocess.run(cmd, cwd=work, env=env, capture_output=True, text=True,
                           timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout", time.perf_counter() - t0
    el = time.perf_counter() - t0
    if r.returncode == 0:
        return "survived", el
    if r.returncode == 1:
        return "killed", el
    sys.stderr.write(r.stdout[-2000:] + r.stderr[-2000:])
    return f"error (pytest exit {r.returncode})", el


def git_commit() -> str:
    try:
        c = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                           capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "tunnelqp",
                                "tests"], capture_output=True, text=True).stdout.strip()
        return c + (" + uncommitted changes" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def write_report(path: Path, rows: list[tuple[Site, str, str, float]], baseline: dict) -> None:
    now = dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    machine = (f"{platform.node()}, {platform.machine()}, {os.cpu_count()} cores, "
               f"Python {platform.python_version()}")
    killed = sum(1 for r in rows if r[2] == "killed")
    lines = [
        "# Mutation testing of the safety-critical lines",
        "",
        "Generated by `scripts/mutants.py` (do not edit by hand; re-run it after changing a "
        "guarded line or its tests).  Each site is a snippet that occurs exactly once in "
        "`tunnelqp/` (checked by `tests/test_mutation_sites.py`), a wrong replacement, and "
        "the tests that must fail on it.  A surviving mutant on a safety line is a missing "
        "test.",
        "",
        f"Last run: {now}, commit {git_commit()}, {machine}.",
        f"Result: **{killed} of {len(rows)} mutants killed**.",
        "",
        "| site | file | result | time [s] | tests | why the line matters |",
        "|---|---|---|---|---|---|",
    ]
    for site, file, res, el in rows:
        b = baseline.get(site.name)
        res_txt = res + (f" (unmutated: {b})" if b and b != "survived" else "")
        why = site.why.replace("|", "\\|")  # a bar would end the table cell
        lines.append(f"| `{site.name}` | `{file}` | {res_txt} | {el:.0f} | "
                     f"{', '.join(f'`{t}`' for t in site.tests)} | {why} |")
    lines += ["", "## Sites", ""]
    for site in SITES:
        lines += [f"### `{site.name}`", "", site.why + ".", "", "```python",
                  "# original", site.snippet, "# mutant", site.replacement, "```", ""]
    path.write_text("\n".join(lines))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-k", default="", help="only sites whose name contains this text")
    ap.add_argument("--list", action="store_true", help="list the sites and exit")
    ap.add_argument("--baseline", action="store_true",
                    help="run each site's tests unmutated first (they must pass)")
    ap.add_argument("--timeout", type=float, default=900.0, help="per mutant [s]")
    ap.add_argument("--report", default=str(ROOT / "docs" / "mutation.md"),
                    help="markdown report ('' for none; not written with -k)")
    args = ap.parse_args(argv)
    sites = [s for s in SITES if args.k in s.name]
    if args.list:
        for s in sites:
            f, n = find_site(ROOT, s)
            print(f"{s.name:26s} {n}x {f.relative_to(ROOT) if f else '-'}: {s.why}")
        return 0
    bad = [(s.name, find_site(ROOT, s)[1]) for s in sites if find_site(ROOT, s)[1] != 1]
    if bad:
        print(f"snippets not found exactly once: {bad}", file=sys.stderr)
        return 2
    rows: list[tuple[Site, str, str, float]] = []
    baseline: dict[str, str] = {}
    with tempfile.TemporaryDirectory(prefix="tunnelqp-mutants-") as tmp:
        work = Path(tmp) / "repo"
        copy_tree(work)
        env = {**os.environ, "PYTHONPATH": str(work), "NUMBA_CACHE_DIR": str(Path(tmp) / "nb"),
               "PYTHONDONTWRITEBYTECODE": "1"}
        if args.baseline:
            done: dict[tuple[str, ...], str] = {}
            for s in sites:
                if s.tests not in done:
                    done[s.tests] = run_tests(work, s.tests, args.timeout, env)[0]
                    print(f"baseline {' '.join(s.tests)}: {done[s.tests]}", flush=True)
                baseline[s.name] = done[s.tests]
        for s in sites:
            f, _ = find_site(work, s)
            original = f.read_bytes()
            st = f.stat()
            f.write_text(original.decode().replace(s.snippet, s.replacement))
            try:
                res, el = run_tests(work, s.tests, args.timeout, env)
            finally:
                f.write_bytes(original)
                os.utime(f, ns=(st.st_atime_ns, st.st_mtime_ns))
            rel = str(f.relative_to(work))
            rows.append((s, rel, res, el))
            print(f"{s.name:26s} {res:10s} {el:6.1f} s  {rel}", flush=True)
    survived = [r[0].name for r in rows if r[2] != "killed"]
    print(f"{len(rows) - len(survived)} of {len(rows)} killed" +
          (f"; not killed: {', '.join(survived)}" if survived else ""))
    if args.report and not args.k:
        write_report(Path(args.report), rows, baseline)
        print(f"wrote {args.report}")
    return 1 if survived else 0


if __name__ == "__main__":
    sys.exit(main())

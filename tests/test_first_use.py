"""First use (issue 14): what ``import tunnelqp`` loads, how kernels compile, the notice.

Not timed (speed is measured by scripts/bench_first_use.py): these tests pin the mechanisms
that keep the first use short, so that a change that brings back a cost fails here.
"""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tunnelqp.compilecache import InternalKernelDispatcher, KernelDispatcher

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "tunnelqp"

#: Modules that ``import tunnelqp`` must not import: each is only needed by a command or an
#: optional feature (plots, campaigns, baselines with IPOPT, scene generation, tuning).
NOT_AT_IMPORT = ("matplotlib", "dask", "distributed", "casadi", "optuna", "pandas", "pyarrow",
                 "networkx", "tqdm", "tunnelqp.plotting", "tunnelqp.campaign", "tunnelqp.scenes",
                 "tunnelqp.cli", "tunnelqp.baselines", "tunnelqp.starworld", "tunnelqp.workspace",
                 "tunnelqp.dscontroller")


def _run(code: str, **env: str) -> subprocess.CompletedProcess:
    full_env = {**os.environ, "PYTHONPATH": str(REPO), **env}
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=full_env, timeout=600, check=False)


def test_kernel_calls_with_constants_compile_one_specialisation():
    """A constant (``Literal[int](0)``, ``Literal[bool](True)``) passed from one kernel to
    another selects the callee's int64 / bool specialisation instead of compiling its own
    (plain numba compiles ``inner`` twice here: for ``Literal[int](0)`` while it infers the
    loop, then for ``int64``)."""

    def inner(a, k, flag):
        return 2.0 * a[k] if flag else a[k]

    inner_k = KernelDispatcher(py_func=inner, locals={}, targetoptions={"nopython": True})

    def outer(a):
        w = 0
        s = 0.0
        for _ in range(a.shape[0]):
            s += inner_k(a, w, True)
            w += 1
        return s

    outer_k = KernelDispatcher(py_func=outer, locals={}, targetoptions={"nopython": True})
    assert outer_k(np.arange(3.0)) == 6.0
    assert inner_k(np.arange(3.0), 1, False) == 1.0  # the same specialisation from Python
    assert [str(t) for t in inner_k.signatures[0]][1:] == ["int64", "bool"]
    assert len(inner_k.signatures) == 1


def test_internal_kernel_has_no_python_entry_point():
    """An internal kernel (``@kernel(internal=True)``) is compiled without the CPython and
    C-callable wrappers: other kernels call it as usual, a call from Python raises a
    ``TypeError`` naming it (its entry point has no code behind it)."""

    def leaf(a, k):
        return 3.0 * a[k]

    leaf_k = InternalKernelDispatcher(
        py_func=leaf, locals={},
        targetoptions={"nopython": True, "no_cpython_wrapper": True, "no_cfunc_wrapper": True})

    def top(a):
        s = 0.0
        for k in range(a.shape[0]):
            s += leaf_k(a, k)
        return s

    top_k = KernelDispatcher(py_func=top, locals={}, targetoptions={"nopython": True})
    assert top_k(np.arange(3.0)) == 9.0
    assert len(leaf_k.signatures) == 1  # compiled, for the caller
    with pytest.raises(TypeError, match="leaf is an internal kernel"):
        leaf_k(np.arange(3.0), 1)


def _kernels(tree: ast.Module) -> list[tuple[ast.FunctionDef, bool]]:
    """The module's kernels, each with whether it is declared ``internal=True``."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef):
            for d in node.decorator_list:
                text = ast.unparse(d)
                if text == "kernel" or text.startswith("kernel("):
                    out.append((node, "internal=True" in text))
    return out


def test_internal_kernels_are_called_only_from_kernels():
    """No Python code of the package, the tests or the scripts refers to an internal kernel
    outside a kernel body (it would raise at the call), so ``internal=True`` is only on
    kernels whose every caller is compiled."""
    internal = set()
    for f in PACKAGE.rglob("*.py"):
        internal |= {k.name for k, inner in _kernels(ast.parse(f.read_text("utf-8"))) if inner}
    assert internal  # the rule is in use
    bad = []
    files = [f for d in (PACKAGE, REPO / "tests", REPO / "scripts") for f in d.rglob("*.py")]
    for f in sorted(files):
        tree = ast.parse(f.read_text("utf-8"))
        spans = [(k.lineno, k.end_lineno) for k, _ in _kernels(tree)]
        for node in ast.walk(tree):
            name = node.id if isinstance(node, ast.Name) else (
                node.attr if isinstance(node, ast.Attribute) else None)
            if (name in internal and isinstance(node.ctx, ast.Load)
                    and not any(a <= node.lineno <= b for a, b in spans)):
                bad.append(f"{f.relative_to(REPO)}:{node.lineno}: {name}")
    assert bad == []


def _decorators(path: Path) -> list[tuple[int, str]]:
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.FunctionDef):
            out.extend((d.lineno, ast.unparse(d)) for d in node.decorator_list)
    return out


def test_every_kernel_is_declared_with_kernel():
    """One way to declare a kernel: ``@kernel`` (plain ``numba.njit`` would bring back the
    per-constant specialisations, and a kernel without ``cache=True`` compiles every run)."""
    plain = [f"{f.relative_to(REPO)}:{line}: @{text}"
             for f in sorted(PACKAGE.rglob("*.py")) if f.name != "compilecache.py"
             for line, text in _decorators(f) if "jit" in text or "numba" in text]
    assert plain == []


def test_import_loads_no_kernel_and_no_optional_module():
    """``import tunnelqp`` compiles or loads no kernel (they load at the first controller or
    star world) and imports none of the modules only commands, extras and baselines need
    (the names they define resolve at their first use)."""
    code = f"""
import json, sys
import numba
import tunnelqp
from numba.core.dispatcher import Dispatcher
loaded = sorted(f"{{m.__name__}}.{{k}}" for m in list(sys.modules.values())
                if getattr(m, "__name__", "").startswith("tunnelqp")
                for k, v in vars(m).items()
                if isinstance(v, Dispatcher) and v.signatures)
heavy = [m for m in {NOT_AT_IMPORT!r} if m in sys.modules]
ns = {{}}
exec("from tunnelqp import *", ns)  # the lazy names resolve, as attributes too
lazy = [ns["DSController"] is tunnelqp.baselines.DSController,
        tunnelqp.starworld.StarWorld is tunnelqp.StarWorld,
        tunnelqp.workspace.modify_workspace is tunnelqp.modify_workspace,
        set(tunnelqp.__all__) <= set(dir(tunnelqp))]
print(json.dumps([loaded, heavy, lazy]))
"""
    res = _run(code)
    assert res.returncode == 0, res.stderr
    loaded, heavy, lazy = json.loads(res.stdout.strip().splitlines()[-1])
    assert loaded == [] and heavy == [] and all(lazy)


def test_compile_notice_once_with_a_cold_cache_and_never_warm(tmp_path):
    """With an empty ``NUMBA_CACHE_DIR`` the first kernel compilation prints the one line
    (with the expected time) exactly once however many kernels compile; a second process
    with the now warm cache prints nothing."""
    code = """
import numpy as np
import tunnelqp
from tunnelqp.geometry.predicates import orient, point_segment_d2, segment_distances
point_segment_d2(0.5, 0.5, 0.0, 0.0, 1.0, 0.0)
orient(0.0, 0.0, 1.0, 0.0, 0.0, 1.0)
segment_distances(np.zeros((2, 2)), 0.0, 0.0, 1.0, 1.0)
"""
    cold = _run(code, NUMBA_CACHE_DIR=str(tmp_path))
    assert cold.returncode == 0, cold.stderr
    lines = [ln for ln in cold.stderr.splitlines() if "compiling the numba kernels" in ln]
    assert len(lines) == 1 and " s of CPU" in lines[0], cold.stderr
    warm = _run(code, NUMBA_CACHE_DIR=str(tmp_path))
    assert warm.returncode == 0, warm.stderr
    assert "compiling the numba kernels" not in warm.stderr, warm.stderr


#: Scenes whose controllers' steps must load no kernel: every robot model, a crowd, the
#: static scenes with and without a route search.
_LIVENESS = Path(__file__).parent / "scenes" / "liveness"
CONTRACT_SCENES = ("corridor", "bicycle_slalom", "omni_static", "social_crowd", "narrow_gap",
                   "static",
                   # a car's planned turn (its search kernels: loaded inside a step before)
                   str(_LIVENESS / "bicycle_planned_turn.yaml"),
                   # a car's give-way (mechanism 47) and its line-up at a gap (mechanism 50)
                   str(_LIVENESS / "bicycle_crowd_give_way.yaml"),
                   str(_LIVENESS / "bicycle_detour_gap.yaml"))


def test_no_step_loads_a_kernel_after_the_constructor():
    """The real-time contract of the first use: the constructor's warm-up loads (or compiles)
    every kernel a step calls from Python, so no step of a closed-loop run loads one (a load
    takes 1-12 ms, a compilation seconds, against the 20 ms budget).  The simulated world's
    own kernels (obstacle distances, the crowd's motion) run outside the steps."""
    code = f"""
import json, sys
import tunnelqp
from numba.core.dispatcher import Dispatcher

def loaded():
    return {{f"{{v.py_func.__module__}}.{{v.py_func.__qualname__}}{{s}}"
            for m in list(sys.modules.values()) if getattr(m, "__name__", "").startswith("tunnelqp")
            for v in vars(m).values() if isinstance(v, Dispatcher) for s in v.signatures}}

class Watched:
    def __init__(self, ctrl):
        self.ctrl, self.new = ctrl, set()
    def reset(self):
        self.ctrl.reset()
    def step(self, *args):
        before = loaded()
        out = self.ctrl.step(*args)
        self.new |= loaded() - before
        return out

out = {{}}
for name in {CONTRACT_SCENES!r}:
    sc = tunnelqp.load_scenario(name)
    ctrl = Watched(tunnelqp.TunnelController(sc.robot, sc.controller_params()))
    res = tunnelqp.simulate(sc, ctrl)
    out[name] = [sorted(ctrl.new), len(res.inputs)]
print(json.dumps(out))
"""
    res = _run(code, PYTHONWARNINGS="ignore")
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert all(steps > 10 for _, steps in out.values())
    assert {name: new for name, (new, _) in out.items() if new} == {}


def _warm_up_and_python_calls() -> tuple[set[str], set[str]]:
    """Names called in the package's warm-up functions, and names called from its other
    Python code (outside kernel bodies)."""
    warm, python = set(), set()
    for f in sorted(PACKAGE.rglob("*.py")):
        tree = ast.parse(f.read_text("utf-8"))
        kernel_spans = [(k.lineno, k.end_lineno) for k, _ in _kernels(tree)]
        warm_spans = [(n.lineno, n.end_lineno) for n in ast.walk(tree)
                      if isinstance(n, ast.FunctionDef) and "warm_up" in n.name]
        for node in ast.walk(tree):
            if not isinstance(node, ast.Call):
                continue
            fn = node.func
            name = fn.id if isinstance(fn, ast.Name) else (
                fn.attr if isinstance(fn, ast.Attribute) else None)
            if name is None or any(a <= node.lineno <= b for a, b in kernel_spans):
                continue
            in_warm = any(a <= node.lineno <= b for a, b in warm_spans)
            (warm if in_warm else python).add(name)
    return warm, python


def test_warm_ups_call_only_kernels_that_python_code_calls():
    """A warm-up calls a kernel from Python only if the package's other Python code does: a
    kernel called only from other kernels is linked into its callers and loaded with them,
    so a call from the warm-up would load a second copy with a Python entry point for
    nothing (``radial_envelope``, ``polyline_verdict`` and ``point_segment_d2`` were, 9 ms
    of the warm first use)."""
    kernels = set()
    for f in PACKAGE.rglob("*.py"):
        kernels |= {k.name for k, _ in _kernels(ast.parse(f.read_text("utf-8")))}
    warm, python = _warm_up_and_python_calls()
    assert warm & kernels  # the warm-ups call kernels
    assert sorted((warm & kernels) - python) == []

"""The measurement scripts' hooks into the package still exist.

``scripts/bench_tail.py`` wraps package functions by name (``TIMED``) and
``scripts/bench_aware_parts.py`` records the controller's calls by name (``_FUNCTIONS``): a
rename in the package breaks them only when they are run, long after the change.  Worse, a
call moved to another module leaves the patched name in place but uncalled, and the script
then reports that part as zero without failing; so a few steps are run with the patches in
place and every part must be seen.  The other scripts read the stages' timing keys, the
info objects' attributes and a private flag (``tunnelqp.world.warmup._WARM``) by name, with
defaults that turn a rename into silent zeros.  Scripts are not tests (speed is never
asserted); this pins only the names they rely on.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _script(name: str):
    """Import ``scripts/NAME.py`` as the scripts run: with their directory on the path."""
    spec = importlib.util.spec_from_file_location(f"_script_{name}",
                                                  ROOT / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault(spec.name, module)
    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(ROOT / "scripts"))
    return module


@pytest.mark.parametrize("entry", _script("bench_tail").TIMED,
                         ids=lambda e: f"{e[0].__name__}.{e[1]}")
def test_bench_tail_timed_functions_exist(entry):
    module, name, _label = entry
    assert callable(getattr(module, name, None)), f"{module.__name__} has no function {name}"


def test_bench_aware_parts_recorded_functions_exist():
    script = _script("bench_aware_parts")
    for name in script._FUNCTIONS:
        assert callable(getattr(script.ctl, name, None)), f"controller has no function {name}"


#: Labels of ``bench_tail.TIMED`` that every episode's steps reach (the others belong to the
#: fallback worlds and the route waypoint, which a short run of a free scene need not meet).
_TAIL_ALWAYS = ("clearance", "goal reference", "connectivity", "reuse test",
                "cluster-and-starify (rest)", "clusters", "workspace (rest)", "path", "mpc")


def test_bench_tail_wrappers_see_the_calls(monkeypatch):
    """The wrapped names are the ones the package calls: each always-reached part gets time
    in a few steps of a crowd episode (a call moved to another module would read zero)."""
    script = _script("bench_tail")
    for module, name, _label in script.TIMED:  # restored at teardown
        monkeypatch.setattr(module, name, getattr(module, name))
    timers = script.Timers()
    for module, name, label in script.TIMED:
        timers.wrap(module, name, label)
    rows = script.run_episode("crowd/unicycle/600", "frozen", timers, duration=2.0)
    assert len(rows) >= 5
    seen = {k for r in rows for k, v in r.items() if k not in ("step", "status") and v > 0}
    missing = [label for label in _TAIL_ALWAYS if label not in seen]
    assert not missing, f"bench_tail's wrappers saw no call of {missing}"
    assert all(r["status"] != "none" for r in rows)


def test_bench_aware_parts_records_every_part():
    """Every aware-only part (and the velocity tracks) is recorded in a few aware steps, and
    the controller's functions are restored afterwards."""
    script = _script("bench_aware_parts")
    before = {name: getattr(script.ctl, name) for name in script._FUNCTIONS}
    update = script.VelocityEstimator.update
    calls, steps = script.record("crowd", "unicycle", 0, 3, 1e9)
    assert steps == 3
    parts = {part for part, *_ in calls}
    missing = sorted({*script._FUNCTIONS, "velocity tracks"} - parts)
    assert not missing, f"bench_aware_parts recorded no call of {missing}"
    assert all(getattr(script.ctl, n) is f for n, f in before.items())
    assert script.VelocityEstimator.update is update


def test_timing_keys_and_info_attributes_the_scripts_read():
    """The keys and attributes read with a default (``.get(k, 0.0)``, ``getattr(o, a,
    False)``) by bench_ab, bench_step, bench_aware_step, bench_liveness, bench_path,
    bench_mpc and bench_workspace: a rename would make them report zeros."""
    from tunnelqp.controller import TunnelController
    from tunnelqp.path import reference_path
    from tunnelqp.scenarios import load_scenario
    from tunnelqp.simulation import simulate
    from tunnelqp.world import WorldCache, modify_workspace

    sc = load_scenario("corridor")
    prm = sc.controller_params()
    res = simulate(sc, TunnelController(sc.robot, prm), duration=4 * sc.dt, keep_infos=True)
    info = res.step_infos[-1]
    assert {"workspace", "path", "mpc", "total"} <= set(info.timings)  # bench_ab, bench_step
    assert isinstance(info.over_budget, tuple)  # bench_ab
    assert isinstance(info.world.over_budget, bool)  # bench_ab, bench_workspace
    assert info.mpc.iterations >= 1  # bench_mpc
    row = res.infos[-1]  # bench_liveness reads the summarised infos
    assert {"rho", "status", "statuses", "timings"} <= set(row)
    assert "total" in row["timings"]
    w = info.world
    w_cold = modify_workspace(list(w.dilated), w.r0, w.rg, budget=1.0, cache=WorldCache())
    assert {"rho", "starify", "total"} <= set(w_cold.timings)  # bench_ab's workspace phases
    rp = reference_path(w, w.r0, w.rg, dp_max=sc.robot.dp_max(prm.dt), N=prm.N,
                        degree=prm.degree, budget=prm.path_budget)
    assert {"integrate", "fit"} <= set(rp.timings)  # bench_path


def test_profile_compile_and_bench_aware_step_names():
    """profile_compile's child sets ``warmup._WARM`` (with ``--no-warm-up``) and calls
    ``warmup.ensure_warm``; bench_aware_step recognises a crowd by the motion's class name."""
    from tunnelqp.crowd import SocialForce
    from tunnelqp.motion import Motion
    from tunnelqp.world import warmup

    child = _script("profile_compile").CHILD
    assert "warmup._WARM = True" in child and "warmup.ensure_warm()" in child
    assert isinstance(warmup._WARM, bool) and callable(warmup.ensure_warm)
    assert SocialForce.__name__ == "SocialForce" and issubclass(SocialForce, Motion)

"""The measurement scripts' hooks into the package still exist.

``scripts/bench_tail.py`` wraps package functions by name (``TIMED``) and
``scripts/bench_aware_parts.py`` records the controller's calls by name (``_FUNCTIONS``): a
rename in the package breaks them only when they are run, long after the change.  Scripts are
not tests (speed is never asserted); this pins only that every name they patch is there and
callable.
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

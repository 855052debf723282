"""The mutation runner's sites still point at the guarded lines.

``scripts/mutants.py`` finds each site by its snippet, which must occur exactly once in
``tunnelqp/**/*.py``: a refactor that changes or moves a guarded line must update the list
(and re-run the runner), or this test fails.  The runner itself is a script, not a test.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("mutants", ROOT / "scripts" / "mutants.py")
mutants = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("mutants", mutants)  # dataclasses resolve annotations through it
_spec.loader.exec_module(mutants)


@pytest.mark.parametrize("site", mutants.SITES, ids=[s.name for s in mutants.SITES])
def test_site_snippet_occurs_exactly_once(site):
    path, count = mutants.find_site(ROOT, site)
    assert count == 1, f"{site.name}: snippet found {count} times in tunnelqp/ ({path})"
    assert site.replacement != site.snippet, site.name
    for t in site.tests:
        assert (ROOT / t.split("::")[0]).is_file(), f"{site.name}: no test file {t}"


def test_site_names_are_unique():
    names = [s.name for s in mutants.SITES]
    assert len(names) == len(set(names))

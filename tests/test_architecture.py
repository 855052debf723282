"""The package's shape: one-way imports between its blocks, no private names across modules,
small modules (docs/DESIGN.md, "Layout").

Read from the source with ``ast`` (function-level imports included), so the rules hold for
every import, not only the ones that run at import time.
"""

from __future__ import annotations

import ast
import re
from collections import defaultdict
from pathlib import Path

import networkx as nx
import pytest

ROOT = Path(__file__).resolve().parents[1] / "tunnelqp"

#: The blocks of docs/DESIGN.md's import graph, lowest first: a block imports only blocks
#: listed before it (``errors`` is imported by all).  ``testing`` (seeded random star worlds) sits
#: below ``field``, which re-exports its ``random_star_world`` lazily for backward compatibility.
LAYERS: tuple[str, ...] = (
    "errors", "clock", "yamlio", "validation", "compilecache", "escape", "stall", "stepinfo",
    "contacts",
    "velocity", "geometry", "facing", "sweepflat", "sweep", "world", "manoeuvre", "turn", "arrival",
    "giveway", "testing", "field", "path",
    "params", "mpc", "robots", "motion", "obstacles", "crowd", "controller", "scenarios",
    "simulation", "scenes",
    "baselines", "benchmark", "plotting", "campaign", "cli", "__main__",
)
#: Re-export shims of moved modules: only the package root may import them.
SHIMS = frozenset({"starworld", "workspace", "centre", "dscontroller"})
#: The package root ``tunnelqp`` (the public facade; ``campaign`` and ``cli`` read
#: ``__version__`` from it).  It imports neither of them, which the cycle check confirms.
FACADE = "tunnelqp"

MAX_LINES = 800
#: The stated reason of a larger module: a docstring paragraph "About N lines, one job: why."
#: (as in world/centre.py and path.py), with N within 10 % of the true count.
SIZE_REASON = re.compile(r"\(?About (\d+) lines, one job: \S")
#: Modules over the limit without a stated reason, owned by work in progress elsewhere; each
#: entry must still be over the limit (remove it once the module is split or states a reason).
PENDING_SIZE: frozenset[str] = frozenset()


def _modules() -> dict[str, Path]:
    out = {}
    for f in sorted(ROOT.rglob("*.py")):
        parts = f.relative_to(ROOT.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = f
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> list[tuple[str, list[str], int]]:
    """(imported module, imported names, line) for every import statement of a module."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.extend((a.name, [], node.lineno) for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            out.append((target, [a.name for a in node.names], node.lineno))
    return [(t, n, ln) for t, n, ln in out if t == FACADE or t.startswith(FACADE + ".")]


def _block(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else FACADE


def _block_graph() -> dict[tuple[str, str], list[str]]:
    """Edges between blocks, each with the places that make it."""
    edges: dict[tuple[str, str], list[str]] = defaultdict(list)
    for name, path in MODULES.items():
        for target, names, line in _imports(name, path):
            # ``from tunnelqp import plotting`` imports the block named, not the facade
            blocks = ({_block(f"{target}.{n}") for n in names if f"{target}.{n}" in MODULES}
                      if target == FACADE else set())
            blocks = blocks or {_block(target)}
            for b in blocks:
                if b != _block(name):
                    edges[(_block(name), b)].append(f"{path.relative_to(ROOT.parent)}:{line}")
    return edges


def test_the_walk_sees_every_block_and_function_level_imports():
    edges = _block_graph()
    blocks = {a for a, _ in edges} | {b for _, b in edges}
    assert set(LAYERS) - {"errors"} <= blocks
    # a function-level import (plotting's lazy import of the guiding field) is seen
    assert any("plotting/draw.py" in where for where in edges[("plotting", "field")])


def test_no_import_cycle_between_blocks():
    g = nx.DiGraph(list(_block_graph()))
    cycles = list(nx.simple_cycles(g))
    assert not cycles, f"import cycles between blocks: {cycles}"


def test_imports_go_one_way_as_documented():
    rank = {b: i for i, b in enumerate(LAYERS)}
    wrong = []
    for (a, b), where in sorted(_block_graph().items()):
        if a == FACADE or b == "errors":
            continue
        if b in SHIMS and a != FACADE:
            wrong.append(f"{a} imports the shim {b} ({where[0]}); import the module it re-exports")
        elif a in SHIMS:
            continue
        elif b == FACADE:
            if a not in ("campaign", "cli"):
                wrong.append(f"{a} imports the package root ({where[0]})")
        elif a not in rank or b not in rank:
            wrong.append(f"{a} -> {b}: a block missing from LAYERS (and docs/DESIGN.md)")
        elif rank[b] >= rank[a]:
            wrong.append(f"{a} imports {b}, a block above it ({where[0]})")
    assert not wrong, "\n".join(wrong)


def test_design_doc_states_the_same_order():
    text = (ROOT.parent / "docs" / "DESIGN.md").read_text(encoding="utf-8")
    line = next(ln for ln in text.split("\n\n") if ln.startswith("Imports go one way"))
    named = re.findall(r"`([a-z_.]+)`", line.split(";")[0])
    assert [b for b in named if b in LAYERS] == [b for b in LAYERS if b in named]
    assert set(LAYERS) - {"errors"} <= set(named)


def test_no_private_name_imported_across_modules():
    found = []
    for name, path in MODULES.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        aliases = {}  # local name -> tunnelqp module it is bound to
        for target, names, line in _imports(name, path):
            for n in names:
                if n.startswith("_") and not n.startswith("__") and target != name:
                    found.append(f"{path.relative_to(ROOT.parent)}:{line} imports {target}.{n}")
                if f"{target}.{n}" in MODULES:
                    aliases[n] = f"{target}.{n}"
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):  # import tunnelqp.x.y as m
                for a in node.names:
                    if a.asname and a.name in MODULES:
                        aliases[a.asname] = a.name
            elif isinstance(node, ast.ImportFrom):  # from tunnelqp.x import y as m
                for a in node.names:
                    if a.asname and a.name in aliases:
                        aliases[a.asname] = aliases[a.name]
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id in aliases and node.attr.startswith("_")
                    and not node.attr.startswith("__")):
                found.append(f"{path.relative_to(ROOT.parent)}:{node.lineno} uses "
                             f"{aliases[node.value.id]}.{node.attr}")
    assert not found, "\n".join(found)


@pytest.mark.parametrize("name", sorted(MODULES))
def test_module_size_or_a_stated_reason(name):
    path = MODULES[name]
    rel = path.relative_to(ROOT).as_posix()
    n = len(path.read_text(encoding="utf-8").splitlines())
    if rel in PENDING_SIZE:
        assert n > MAX_LINES, f"{rel} has {n} lines now: remove it from PENDING_SIZE"
        return
    if n <= MAX_LINES:
        return
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
    m = SIZE_REASON.search(doc)
    assert m, f"{rel} has {n} > {MAX_LINES} lines and its docstring states no reason"
    stated = int(m.group(1))
    assert abs(stated - n) <= 0.1 * n, f"{rel}: the docstring says about {stated} lines, it has {n}"

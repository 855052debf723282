"""The notebooks execute headless, top to bottom, on this interpreter (nbclient + ipykernel)."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat", reason="nbformat is not installed (dev extra)")
nbclient = pytest.importorskip("nbclient", reason="nbclient is not installed (dev extra)")
pytest.importorskip("ipykernel", reason="ipykernel is not installed (dev extra)")

REPO = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((REPO / "notebooks").glob("*.ipynb"))
KERNEL = "tunnelqp-test"
HEADLESS_DURATION = 3.0  # simulated seconds per closed-loop run in the notebooks


@pytest.fixture(scope="module")
def kernel_dir(tmp_path_factory, monkeypatch_module):
    """A throw-away kernelspec that launches *this* interpreter (the .venv one), found first
    on JUPYTER_PATH, so the notebooks never run in some other python on PATH."""
    root = tmp_path_factory.mktemp("jupyter")
    spec = root / "kernels" / KERNEL
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "tunnelqp test kernel",
        "language": "python",
    }))
    monkeypatch_module.setenv("JUPYTER_PATH", str(root))
    # the kernel imports tunnelqp from this checkout even when it is not pip-installed
    monkeypatch_module.setenv("PYTHONPATH", os.pathsep.join(
        [str(REPO), *filter(None, [os.environ.get("PYTHONPATH")])]))
    monkeypatch_module.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    return root


@pytest.fixture(scope="module")
def monkeypatch_module():
    mp = pytest.MonkeyPatch()
    yield mp
    mp.undo()


def test_notebooks_exist_and_have_no_outputs():
    names = {p.name for p in NOTEBOOKS}
    assert {"tuning.ipynb", "paper_figures.ipynb"} <= names
    for path in NOTEBOOKS:
        nb = nbformat.read(path, as_version=4)
        for cell in nb.cells:
            if cell.cell_type == "code":
                assert not cell.outputs and cell.execution_count is None, (
                    f"{path.name} is committed with outputs; clear them")


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_executes(path, kernel_dir):
    nb = nbformat.read(path, as_version=4)
    # first cell: prove the kernel is this interpreter
    check = nbformat.v4.new_code_cell(
        "import sys\n"
        f"assert sys.executable == {sys.executable!r}, sys.executable\n"
    )
    nb.cells.insert(0, check)
    # papermill-style: override the "parameters" cell to keep the headless run short
    k = next((i for i, c in enumerate(nb.cells) if "parameters" in c.metadata.get("tags", [])),
             None)
    assert k is not None, f"{path.name} has no cell tagged 'parameters'"
    nb.cells.insert(k + 1, nbformat.v4.new_code_cell(f"DURATION = {HEADLESS_DURATION}"))
    client = nbclient.NotebookClient(
        nb, timeout=300, kernel_name=KERNEL,
        resources={"metadata": {"path": str(path.parent)}},
    )
    client.execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs
              if o.output_type == "error"]
    assert not errors
    images = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs
              if o.output_type == "display_data" and "image/png" in o.get("data", {})]
    assert images, f"{path.name} produced no figure"

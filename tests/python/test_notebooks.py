"""The notebooks in ``examples/`` execute without error and are committed without outputs.

Each notebook runs in a fresh kernel started with this very interpreter (a kernel spec written
to a temporary folder, so nothing is registered globally and a ``python3`` kernel installed
elsewhere on the machine cannot be picked up instead), from a temporary working folder so that
nothing a notebook might write lands in the repository.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path
from typing import Any

import nbclient
import nbformat
import pytest
from jupyter_client.kernelspec import KernelSpecManager
from jupyter_client.manager import KernelManager
from nbclient.exceptions import CellExecutionError

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
NOTEBOOKS = sorted(EXAMPLES.glob("*.ipynb"))

#: The notebooks the examples must contain (a notebook deleted by mistake fails here).
EXPECTED = {
    "01_case_studies.ipynb",
    "02_custom_trajectory.ipynb",
    "03_camera_pipeline.ipynb",
    "04_sweep.ipynb",
}

#: Kernel spec name used only inside the temporary kernel folder.
KERNEL_NAME = "ttwr-test-python"

#: Terminal colour codes, which IPython puts into tracebacks.
ANSI_ESCAPE = re.compile(r"\x1b\[[0-9;]*m")

#: Seconds one cell may run: the slowest cell takes a few seconds on a 2-core machine.
CELL_TIMEOUT_S = 300


def _kernel_manager(kernels_dir: Path, ipython_dir: Path) -> KernelManager:
    """A kernel manager whose only kernel runs ``sys.executable -m ipykernel_launcher`` with an
    empty IPython profile in ``ipython_dir`` (a user's startup scripts must not run)."""
    spec_dir = kernels_dir / KERNEL_NAME
    spec_dir.mkdir(parents=True)
    spec = {
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "ttwr test kernel",
        "language": "python",
        "env": {"IPYTHONDIR": str(ipython_dir)},
    }
    (spec_dir / "kernel.json").write_text(json.dumps(spec), encoding="utf-8")
    specs = KernelSpecManager(kernel_dirs=[str(kernels_dir)], ensure_native_kernel=False)
    return KernelManager(kernel_name=KERNEL_NAME, kernel_spec_manager=specs)


def _read(path: Path) -> Any:
    """A notebook as nbformat's node tree (nbformat has no type hints)."""
    return nbformat.read(path, as_version=4)  # type: ignore[no-untyped-call]


def test_every_expected_notebook_is_there() -> None:
    """The four first-hour notebooks exist (the parametrized tests below see only what is)."""
    assert EXPECTED <= {p.name for p in NOTEBOOKS}, f"notebooks in {EXAMPLES}: {NOTEBOOKS}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_executes(path: Path, tmp_path: Path) -> None:
    """Every cell runs without raising (else the cell and its traceback are the failure), and
    the notebook's figures come out as images."""
    nb = _read(path)
    km = _kernel_manager(tmp_path / "kernels", tmp_path / "ipython")
    workdir = tmp_path / "work"
    workdir.mkdir()
    client = nbclient.NotebookClient(
        nb,
        km=km,
        timeout=CELL_TIMEOUT_S,
        resources={"metadata": {"path": str(workdir)}},
    )
    error: str | None = None
    try:
        client.execute()
    except CellExecutionError as e:
        # The message holds the failing cell's source and its traceback, coloured for a terminal.
        error = ANSI_ESCAPE.sub("", str(e))
    if error is not None:
        pytest.fail(f"{path.name}: a cell raised:\n{error}", pytrace=False)
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    # Every notebook draws figures: as images, not as the text "<Figure size ...>" that a
    # kernel without the inline backend shows instead.
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert images, f"{path.name}: executed but displayed no figure as an image"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_is_committed_without_outputs(path: Path) -> None:
    """The committed notebook is valid and has no outputs or execution counts in any cell."""
    nb = _read(path)
    nbformat.validate(nb)
    dirty = [
        i
        for i, c in enumerate(nb.cells)
        if c.cell_type == "code" and (c.outputs or c.execution_count is not None)
    ]
    assert not dirty, (
        f"{path.name}: cells {dirty} have outputs or execution counts; clear them before "
        "committing (JupyterLab: Edit > Clear Outputs of All Cells, then save)"
    )


def test_the_readme_counts_the_notebooks_there_are() -> None:
    words = {"two": 2, "three": 3, "four": 4, "five": 5, "six": 6}
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    said = re.search(r"`examples/` has (\w+) Jupyter notebooks", text)
    assert said is not None, "README no longer says how many notebooks examples/ has"
    assert words.get(said.group(1)) == len(NOTEBOOKS), (said.group(0), [p.name for p in NOTEBOOKS])

"""notebooks/explore.ipynb runs end to end (nbclient, a real kernel) in the tiny segmented project, and is kept stripped."""

from __future__ import annotations

import re

import nbformat
import pytest
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError

from tests.pipelines.conftest import PROJECT_ROOT
from tests.viewer.conftest import KERNEL_ENV

NOTEBOOK = PROJECT_ROOT / "notebooks" / "explore.ipynb"


def test_the_notebook_is_stored_without_outputs():
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    code = [c for c in notebook.cells if c.cell_type == "code"]
    assert code and all(not c.outputs and c.execution_count is None for c in code)


def test_the_explore_notebook_runs_on_a_tiny_project(in_viewer_project):
    path = in_viewer_project / "notebooks" / "explore.ipynb"
    notebook = nbformat.read(path, as_version=4)
    client = NotebookClient(notebook, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}})
    try:
        client.execute(env=KERNEL_ENV)
    except CellExecutionError as exc:  # Kedro's rich tracebacks may leave the error reply without its text
        pytest.fail(f"notebook cell failed: {exc.ename}: {exc.evalue}\n{str(exc)[-4000:]}")
    outputs = [o for c in notebook.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    text = "\n".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert re.search(r"tiny_00: [\d,]+ Gaussians, SH degree 3", text), text[-2000:]
    assert re.search(r"tiny_00__beard__tiny_01: [\d,]+ Gaussians in", text), text[-2000:]
    images = [o for o in outputs if o.output_type in ("display_data", "execute_result") and "image/png" in o.get("data", {})]
    assert len(images) == 2  # the segment sheet and the before/after sheet

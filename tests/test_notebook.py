"""The neutral-to-oversteer notebook: committed without outputs; it runs top to bottom as it is, and
again with other parameters (a user's first edit must not break it).

The notebook is executed with nbclient in a ``python3`` kernel that is this interpreter (a
kernelspec written to a temporary ``JUPYTER_PATH``, which Jupyter searches first), so it imports
the installed ``handling``, as a user's notebook does. The kernel talks over Unix sockets in a
folder of its own (IPC transport, its own runtime and IPython folders): no TCP port it could lose
to a Dask worker or another test's server starting at the same moment, and no history database
shared with another kernel.
"""

import json
import sys
import tempfile
from pathlib import Path

import ipykernel  # noqa: F401  (the kernel the notebook runs in; part of the test extra)
import nbclient
import nbformat
import pytest
from traitlets.config import Config

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOK = ROOT / "notebooks" / "neutral_to_oversteer.ipynb"

#: A cell that hangs fails after this many seconds (the notebook's speed is not a test).
CELL_TIMEOUT = 150

#: Other values for the parameter cell: another radius (not on any grid of the defaults), other
#: and coarser speed ranges and grids, fewer variants.
CHANGED = {
    "RADIUS": "70.0", "SPEEDS": "np.arange(2.0, 12.01, 0.5)", "MAP_RADII": "np.array([12.0, 30.0, 70.0, 300.0, 1500.0])",
    "MAP_SPEEDS": "np.arange(1.0, 16.01, 1.5)", "DENSE_RADII": "np.geomspace(15.0, 1000.0, 12)",
    "DENSE_SPEEDS": "np.linspace(1.0, 15.0, 10)", "CG_HEIGHTS": "np.array([0.8, 1.4])", "FRICTIONS": "np.array([0.5, 0.9])",
    "CG_SPEEDS": "np.arange(2.0, 10.01, 1.0)", "ASWV_SPEED": "9.0", "FAMILY_RADII": "[40.0]", "STATIONS": "range(3, 6)",
    "FAMILY_SPEEDS": "np.arange(1.0, 12.01, 0.5)", "OFFSETS": "np.array([-0.8, 0.0, 0.6])",
    "SHAPE_SPEEDS": "np.arange(2.0, 14.01, 1.0)", "PROBE_SPEEDS": "(2.0, 8.0)",
    "DRIVELINE_RADII": "np.geomspace(15.0, 1000.0, 8)", "GAIN_SPEEDS": "np.arange(2.0, 16.01, 1.0)",
    "STEP_SPEEDS": "np.array([4.0, 12.0])", "RAMP_TIME": "60.0",
}


def test_notebook_is_committed_without_outputs():
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    nbformat.validate(notebook)
    code = [cell for cell in notebook.cells if cell.cell_type == "code"]
    assert code, "the notebook has no code cells"
    for index, cell in enumerate(code):
        assert cell.get("outputs") == [], f"code cell {index} has outputs; strip them before committing"
        assert cell.get("execution_count") is None, f"code cell {index} has an execution count"
    assert notebook.metadata.get("kernelspec", {}).get("name") == "python3"


@pytest.fixture
def this_interpreter_kernel(tmp_path, monkeypatch):
    """A ``python3`` kernelspec for ``sys.executable``, found before any other on the machine."""
    spec = tmp_path / "jupyter" / "kernels" / "python3"
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "Python 3 (tests)", "language": "python"}))
    monkeypatch.setenv("JUPYTER_PATH", str(tmp_path / "jupyter"))
    monkeypatch.setenv("JUPYTER_RUNTIME_DIR", str(tmp_path / "runtime"))
    monkeypatch.setenv("IPYTHONDIR", str(tmp_path / "ipython"))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    return "python3"


def _parameter_cell(notebook):
    cells = [cell for cell in notebook.cells if cell.cell_type == "code" and cell.source.startswith("RADIUS = ")]
    assert len(cells) == 1, "one cell holds the notebook's parameters"
    return cells[0]


def _run(notebook, kernel):
    # a short folder for the sockets (a Unix socket's path is limited to about 100 characters)
    with tempfile.TemporaryDirectory(prefix="nb-") as sockets:
        config = Config({"KernelManager": {"transport": "ipc", "ip": str(Path(sockets) / "kernel")}})
        client = nbclient.NotebookClient(notebook, timeout=CELL_TIMEOUT, kernel_name=kernel, config=config,
                                         resources={"metadata": {"path": str(ROOT / "notebooks")}})
        client.execute()  # raises CellExecutionError (with the traceback) if any cell fails
    errors = [output for cell in notebook.cells if cell.cell_type == "code"
              for output in cell.get("outputs", []) if output.get("output_type") == "error"]
    assert not errors
    images = sum("image/png" in output.get("data", {}) for cell in notebook.cells if cell.cell_type == "code"
                 for output in cell.get("outputs", []))
    text = "".join(output.get("text", "") for cell in notebook.cells if cell.cell_type == "code"
                   for output in cell.get("outputs", []) if output.get("output_type") == "stream")
    return images, text


def test_notebook_runs_top_to_bottom(this_interpreter_kernel):
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    images, text = _run(notebook, this_interpreter_kernel)
    assert images >= 9, f"expected the notebook's figures, got {images} images"
    assert "notebook computed in" in text and "R = 100 m" in text


def test_notebook_runs_with_other_parameters(this_interpreter_kernel):
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    cell = _parameter_cell(notebook)
    lines = cell.source.splitlines()
    for name, value in CHANGED.items():
        index = next(k for k, line in enumerate(lines) if line.startswith(f"{name} = "))
        comment = lines[index].split("#", 1)[1] if "#" in lines[index] else ""
        lines[index] = f"{name} = {value}" + (f"  # {comment.strip()}" if comment else "")
    assert set(CHANGED) == {line.split(" = ")[0] for line in lines if " = " in line}, "every parameter is changed"
    cell.source = "\n".join(lines)
    images, text = _run(notebook, this_interpreter_kernel)
    assert images >= 9 and "R = 70 m" in text and "notebook computed in" in text
    assert "70 m, trims" in text and "100 m, trims" not in text  # the summary follows RADIUS

"""The neutral-to-oversteer notebook: committed without outputs; it runs top to bottom as it is, and
again with other parameters (a user's first edit must not break it).

The notebook is executed with nbclient in a ``python3`` kernel that is this interpreter (a
kernelspec written to a temporary ``JUPYTER_PATH``, which Jupyter searches first), so it imports
the installed ``handling``, as a user's notebook does. The kernel talks over Unix sockets in a
folder of its own (IPC transport, its own runtime and IPython folders): no TCP port it could lose
to a Dask worker or another test's server starting at the same moment, and no history database
shared with another kernel. The client polls the kernel's channels in slices of a second: pyzmq's
asyncio poll can miss the wake-up of a message that has arrived and find it only at its timeout
(a cell's reply: the cell's whole timeout; a CI run so waited 149.6 s, kernel and client both idle).
A run that spends more than half a minute outside executing its cells says where in a warning
(the suite's summary shows it).
"""

import json
import queue
import sys
import tempfile
import time
import warnings
from datetime import datetime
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
#: Seconds outside the cells (kernel start, the messages between cells, shutdown) beyond which a run
#: says where they went (a warning in the summary: twice a CI run lost about 150 s there, cause not found)
OUTSIDE_WARNING = 30.0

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


def test_a_sliced_poll_waits_through_empty_slices_and_gives_up_at_its_timeout():
    import asyncio

    calls = []

    async def get_msg(timeout=None):
        calls.append(timeout)
        if len(calls) < 3:
            raise queue.Empty
        return {"msg": len(calls)}

    assert asyncio.run(_sliced(get_msg)(timeout=None)) == {"msg": 3}
    assert all(timeout == POLL_SLICE for timeout in calls)

    async def never(timeout=None):
        await asyncio.sleep(timeout)
        raise queue.Empty

    start = time.monotonic()
    with pytest.raises(queue.Empty):
        asyncio.run(_sliced(never)(timeout=0.25))
    assert 0.25 <= time.monotonic() - start < 0.25 + POLL_SLICE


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


class _Phases:
    """When the kernel was ready, each cell started and finished, and the kernel was shut down
    (nbclient's hooks), to say where a slow run's time went outside its cells."""

    def __init__(self):
        self.begin, self.marks = time.monotonic(), []

    def hook(self, name):
        def mark(**details):
            self.marks.append((name, details.get("cell_index"), time.monotonic() - self.begin))
        return mark

    def outside(self):
        """(seconds outside the cells, the three largest such gaps as (seconds, after what))."""
        gaps, previous, inside = [], ("launch", None, 0.0), 0.0
        for mark in self.marks:
            span = mark[2] - previous[2]
            if mark[0] == "cell_done":
                inside += span
            else:
                gaps.append((round(span, 1), f"{previous[0]} {previous[1]} -> {mark[0]} {mark[1]}"))
            previous = mark
        return self.marks[-1][2] - inside, sorted(gaps, reverse=True)[:3]


def _executing(cell):
    """Seconds the kernel spent executing ``cell`` (its execute_input to its execute_reply, as nbclient
    records them)."""
    timing = cell.get("metadata", {}).get("execution", {})
    if "iopub.execute_input" not in timing or "shell.execute_reply" not in timing:
        return 0.0
    start, end = (datetime.fromisoformat(timing[key].replace("Z", "+00:00"))
                  for key in ("iopub.execute_input", "shell.execute_reply"))
    return (end - start).total_seconds()


#: The longest single wait on a kernel channel, s. pyzmq's asyncio poll can miss the wake-up of a
#: message that has arrived: it then finds the message only when its timeout fires, which for the
#: reply to a cell is the cell's whole timeout (a CI run waited 149.6 s so, the kernel idle and done).
#: Polled in slices, a missed wake-up costs at most one slice.
POLL_SLICE = 1.0


def _sliced(get_msg):
    """``get_msg(timeout)`` of a kernel channel, as waits of at most :data:`POLL_SLICE` each."""
    async def sliced(timeout=None):
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            left = POLL_SLICE if deadline is None else min(POLL_SLICE, max(0.0, deadline - time.monotonic()))
            try:
                return await get_msg(timeout=left)
            except queue.Empty:
                if deadline is not None and time.monotonic() >= deadline:
                    raise
    return sliced


class _SlicedPolls(nbclient.NotebookClient):
    """nbclient's client whose shell and IOPub channels are polled in slices (:data:`POLL_SLICE`)."""

    async def async_start_new_kernel_client(self):
        client = await super().async_start_new_kernel_client()
        for channel in (client.shell_channel, client.iopub_channel):
            channel.get_msg = _sliced(channel.get_msg)
        self.sliced = True
        return client


def _run(notebook, kernel):
    phases = _Phases()
    # a short folder for the sockets (a Unix socket's path is limited to about 100 characters)
    with tempfile.TemporaryDirectory(prefix="nb-") as sockets:
        config = Config({"KernelManager": {"transport": "ipc", "ip": str(Path(sockets) / "kernel")}})
        client = _SlicedPolls(notebook, timeout=CELL_TIMEOUT, kernel_name=kernel, config=config,
                              resources={"metadata": {"path": str(ROOT / "notebooks")}},
                              on_notebook_start=phases.hook("kernel_ready"),
                              on_cell_start=phases.hook("cell_start"),
                              on_cell_executed=phases.hook("cell_done"),
                              on_notebook_complete=phases.hook("shut_down"))
        client.execute()  # raises CellExecutionError (with the traceback) if any cell fails
        assert getattr(client, "sliced", False), "the kernel's channels were not polled in slices"
    outside, largest = phases.outside()
    executing = sum(_executing(cell) for cell in notebook.cells if cell.cell_type == "code")
    waiting = phases.marks[-1][2] - outside - executing  # in a cell, but not executing in the kernel
    if outside + waiting > OUTSIDE_WARNING:
        warnings.warn(f"the notebook run spent {outside:.1f} s outside its cells (the largest gaps: {largest}) and "
                      f"{waiting:.1f} s in cells without executing them (the kernel executed for {executing:.1f} s)",
                      stacklevel=2)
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

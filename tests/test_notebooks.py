"""Every notebook in notebooks/ executes top to bottom; an error in any cell fails.

Notebooks run headless with nbclient (the Jupyter project's own runner) in the project's
environment. They read ``TASROBOT_NOTEBOOK_FAST=1`` and use small settings then.
"""

import os
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted((Path(__file__).resolve().parent.parent / "notebooks").glob("*.ipynb"))
EXPECTED = {
    "01_identification.ipynb",
    "02_compensator_tuning.ipynb",
    "03_teach_and_replay.ipynb",
    "04_choosing_a_structure.ipynb",
    "05_digital_control.ipynb",
}


def test_the_notebooks_are_there():
    assert EXPECTED <= {p.name for p in NOTEBOOKS}


#: Notebook 01 takes its matplotlib backend from the environment: it runs with the
#: kernel's own default (MPLBACKEND unset) and with MPLBACKEND=Agg, as `make test` and a
#: user's shell may have it. Notebooks 02 and 03 choose the inline backend in their first
#: line (test_notebook_picks_the_inline_backend_first), so the environment's cannot reach
#: them: they run once, with the kernel's default.
RUNS = [(p.name, None) for p in NOTEBOOKS] + [("01_identification.ipynb", "Agg")]

#: The second run of notebook 01 (MPLBACKEND=Agg, the same cells again) is in ``-m slow``.
SLOW_RUNS = {("01_identification.ipynb", "Agg")}


#: Seconds a cell may take (the slowest, in the notebooks' fast mode, takes well under a
#: minute on two loaded cores).
CELL_TIMEOUT_S = 180


def _execute(path: Path, workdir: Path):
    """Run the notebook in a fresh kernel; a cell that times out is run once more.

    nbclient can miss the reply to a cell that builds ipywidgets and wait out the cell's
    whole timeout with the kernel idle (seen here on notebook 02 about once in four
    suite runs; reported upstream as jupyter/nbclient pull 311). A second fresh kernel is
    the workaround; an error in a cell is never retried.
    """
    from nbclient.exceptions import CellTimeoutError

    for attempt in (1, 2):
        nb = nbformat.read(path, as_version=4)
        client = NotebookClient(
            nb,
            timeout=CELL_TIMEOUT_S,
            kernel_name="python3",
            resources={"metadata": {"path": str(workdir)}},
        )
        try:
            client.execute()
            return nb
        except CellTimeoutError:
            if attempt == 2:
                raise
    raise AssertionError("unreachable")


def _marks(run: tuple[str, str | None]) -> list:
    """A run's marks: its own ``xdist_group`` (each run is a kernel of its own, so ``make
    test``'s two workers share the runs out), and ``slow`` for :data:`SLOW_RUNS`."""
    name, backend = run
    group = pytest.mark.xdist_group(f"notebook {name}" + (f" {backend}" if backend else ""))
    return [group, pytest.mark.slow] if run in SLOW_RUNS else [group]


@pytest.fixture(
    scope="module",
    params=[pytest.param(run, marks=_marks(run)) for run in RUNS],
    ids=[f"{n}-MPLBACKEND-{b or 'unset'}" for n, b in RUNS],
)
def executed(request, tmp_path_factory):
    """(name, backend, notebook as executed): each run of ``RUNS`` once, in fast mode."""
    name, backend = request.param
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("TASROBOT_NOTEBOOK_FAST", "1")
        if backend is None:
            mp.delenv("MPLBACKEND", raising=False)
        else:
            mp.setenv("MPLBACKEND", backend)
        nb = _execute(NOTEBOOKS[0].parent / name, tmp_path_factory.mktemp("nb"))
    return name, backend, nb


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_no_outputs_are_committed(path):
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert not cell.outputs, f"{path.name}: outputs are committed; clear them"


def _pins_inline(path: Path) -> bool:
    nb = nbformat.read(path, as_version=4)
    first = next(c for c in nb.cells if c.cell_type == "code")
    return first.source.splitlines()[0].strip() == "%matplotlib inline"


def test_every_notebook_runs_and_under_both_backends_unless_it_pins_inline():
    backends = {p.name: {b for n, b in RUNS if n == p.name} for p in NOTEBOOKS}
    for path in NOTEBOOKS:
        assert backends[path.name] == ({None} if _pins_inline(path) else {None, "Agg"}), path.name


def test_notebook_runs_top_to_bottom(executed):
    name, _, nb = executed
    errors = [
        out
        for cell in nb.cells
        if cell.cell_type == "code"
        for out in cell.get("outputs", [])
        if out.get("output_type") == "error"
    ]
    assert not errors, (name, errors)
    executed_cells = [c for c in nb.cells if c.cell_type == "code" and c.source.strip()]
    assert executed_cells and all(c.get("execution_count") for c in executed_cells), name


@pytest.mark.parametrize("name", ["02_compensator_tuning.ipynb", "03_teach_and_replay.ipynb"])
def test_notebook_picks_the_inline_backend_first(name):
    """An interactive MPLBACKEND (TkAgg with a display) made plt.show() wait for a window
    that nobody closes; the notebooks choose the inline backend before any plot."""
    nb = nbformat.read(NOTEBOOKS[0].parent / name, as_version=4)
    first = next(c for c in nb.cells if c.cell_type == "code")
    assert first.source.splitlines()[0].strip() == "%matplotlib inline"


def test_notebook_02_does_not_wait_on_an_interactive_backend(tmp_path, monkeypatch):
    """With TkAgg and a display (Xvfb), the case that hung, notebook 02 runs through."""
    import shutil
    import subprocess
    import sys

    pytest.importorskip("tkinter")
    xvfb = shutil.which("xvfb-run")
    if xvfb is None:
        pytest.skip("needs xvfb-run (apt-get install xvfb) for a display TkAgg can open")
    script = (
        "import nbformat, sys\n"
        "from nbclient import NotebookClient\n"
        "nb = nbformat.read(sys.argv[1], as_version=4)\n"
        "NotebookClient(nb, timeout=120, kernel_name='python3').execute()\n"
    )
    env = dict(os.environ, MPLBACKEND="TkAgg", TASROBOT_NOTEBOOK_FAST="1")
    notebook = str(NOTEBOOKS[0].parent / "02_compensator_tuning.ipynb")
    done = subprocess.run(
        [xvfb, "-a", sys.executable, "-c", script, notebook],
        env=env, capture_output=True, text=True, timeout=300, cwd=tmp_path,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]

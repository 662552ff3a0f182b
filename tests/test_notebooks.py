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

#: nbclient's ``widget_registry`` for the runs: no widget's front end is emulated.
NO_WIDGETS: dict = {}


def _execute(path: Path, workdir: Path):
    """Run the notebook in a fresh kernel, headless, with no widget emulated.

    nbclient stands in for the front end of one widget, ipywidgets' ``Output``
    (notebook 02's slider panel has one): it answers the widget's output with comm messages
    sent on the kernel's shell channel while it waits on that channel for the cell's
    reply, and the reply could be missed, the run then waiting out the cell's whole timeout
    with the kernel idle. Without the stand-in (:data:`NO_WIDGETS`) the widget's output
    lands in the cell's own outputs, where an error in it fails the run.
    """
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(
        nb,
        timeout=CELL_TIMEOUT_S,
        kernel_name="python3",
        resources={"metadata": {"path": str(workdir)}},
    )
    client.widget_registry = dict(NO_WIDGETS)
    client.execute()
    return nb


def _marks(run: tuple[str, str | None]) -> list:
    """A run's marks: ``slow`` for :data:`SLOW_RUNS`. The runs stay in the file's one
    ``xdist_group`` (tests/conftest.py hands it out among the first), so that ``make
    test``'s prefetch of small groups cannot put two notebook runs on one worker at the
    end."""
    return [pytest.mark.slow] if run in SLOW_RUNS else []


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


def _under_tkagg(notebook: str, tmp_path: Path):
    """Run ``notebook`` (a path) headless with MPLBACKEND=TkAgg and a display (Xvfb, the
    case that hung); skips where tkinter or xvfb-run is missing."""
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
        "client = NotebookClient(nb, timeout=120, kernel_name='python3')\n"
        "client.widget_registry = {}\n"
        "client.execute()\n"
        "nbformat.write(nb, sys.argv[1])\n"
    )
    env = dict(os.environ, MPLBACKEND="TkAgg", TASROBOT_NOTEBOOK_FAST="1")
    argv = [xvfb, "-a", sys.executable, "-c", script, notebook]
    return subprocess.run(argv, env=env, capture_output=True, text=True, timeout=300, cwd=tmp_path)


def test_the_first_line_takes_a_kernel_off_an_interactive_backend(tmp_path):
    """Under TkAgg with a display the kernel starts on TkAgg, and after the first line of
    notebooks 02 and 03 a figure's plt.show() returns on the inline backend (a kernel of
    three cells: the cheap form of the whole notebook's run below)."""
    first = nbformat.read(NOTEBOOKS[0].parent / "02_compensator_tuning.ipynb", as_version=4)
    inline = next(c for c in first.cells if c.cell_type == "code").source.splitlines()[0]
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_code_cell("import matplotlib\nprint(matplotlib.get_backend())"),
        nbformat.v4.new_code_cell(inline),
        nbformat.v4.new_code_cell(
            "import matplotlib.pyplot as plt\nplt.plot([0, 1])\nplt.show()\n"
            "print(matplotlib.get_backend())"
        ),
    ]
    path = tmp_path / "backend.ipynb"
    nbformat.write(nb, path)
    done = _under_tkagg(str(path), tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    cells = nbformat.read(path, as_version=4).cells
    printed = ["".join(o.get("text", "") for o in c.outputs).strip() for c in cells]
    assert printed[0].lower() == "tkagg" and "inline" in printed[2], printed


@pytest.mark.slow
def test_notebook_02_does_not_wait_on_an_interactive_backend(tmp_path):
    """With TkAgg and a display (Xvfb), the case that hung, notebook 02 runs through."""
    notebook = tmp_path / "02_compensator_tuning.ipynb"
    notebook.write_bytes((NOTEBOOKS[0].parent / notebook.name).read_bytes())
    done = _under_tkagg(str(notebook), tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]

"""The README's layout and rules, kept true: layers (relative imports resolved, an upward
import caught on planted examples), test files, Rerun, the layout block."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: README "Layout", bottom to top: each package's rank; packages of one rank are siblings
#: and import neither each other nor anything above them.
RANK = {
    "thesis": 0,
    "records": 1,
    "files": 1,
    "parallel": 1,
    "twin": 2,
    "lab": 3,
    "viz": 3,
    "identification": 4,
    "controllers": 5,
    "calibration": 6,
    "sweep": 6,
    "tasrobot": 7,
}
LAYERS = tuple(RANK)
#: Modules whose test file is named differently (a package has one test file; the
#: command modules are tested end to end through the CLI).
TESTED_AS = {
    "thesis/__init__.py": "test_thesis_data.py",
    "tasrobot/live_options.py": "test_cli_live.py",
}


#: Folders whose modules' test files carry the folder's name: ``test_<folder>_<module>.py``.
PACKAGE_NAMED = (
    "sweep/",
    "calibration/",
    "viz/",
    "tasrobot/bench/",
    "tasrobot/demo/",
    "tasrobot/fidelity/",
)


def _modules(*packages: str) -> list[Path]:
    return sorted(
        p
        for pkg in packages
        for p in (ROOT / pkg).rglob("*.py")
        if p.name != "__init__.py" or p.parent.name == "thesis"
    )


def imported_modules(rel: str, text: str) -> set[str]:
    """Absolute names of the modules a module imports, at any depth of it; a relative
    import (``from . import x``, ``from ..x import y``) resolved against the module's
    package, as Python resolves it.

    Parameters
    ----------
    rel : str
        The module's path from the repository root (``twin/mjcf/paths.py``).
    text : str
        Its source.

    Returns
    -------
    set of str
        Dotted module names; one that climbs above the root starts with ``"<above>"``.
    """
    parts = rel.removesuffix(".py").split("/")
    package = parts[:-1]  # a package's __init__ and its modules share one package
    out: set[str] = set()
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0:
                out.add(node.module or "")
                continue
            up = node.level - 1
            base = package[: len(package) - up] if up <= len(package) else ["<above>"]
            if node.module:
                out.add(".".join([*base, node.module]))
            else:  # ``from . import x``: x is a module of that package
                out.update(".".join([*base, a.name]) for a in node.names)
    return out


def _imported_packages(path: Path) -> set[str]:
    rel = path.relative_to(ROOT).as_posix()
    text = path.read_text(encoding="utf-8")
    return {name.split(".")[0] for name in imported_modules(rel, text)}


def upward_imports(rel: str, text: str) -> list[str]:
    """``module imports package`` for each import of module ``rel`` that is not downward:
    a package of a higher rank, a sibling of the same rank, or a climb above the root."""
    home = rel.split("/")[0]
    upward = []
    for pkg in sorted({name.split(".")[0] for name in imported_modules(rel, text)}):
        if pkg == "<above>":
            upward.append(f"{rel} imports above the root")
        elif pkg in RANK and pkg != home and RANK[pkg] >= RANK[home]:
            upward.append(f"{rel} imports {pkg}")
    return upward


def test_layers_import_downward_only() -> None:
    """Every import of a project package, at any depth of a module, goes down the layers."""
    upward = [
        line
        for path in _modules(*LAYERS)
        for line in upward_imports(
            path.relative_to(ROOT).as_posix(), path.read_text(encoding="utf-8")
        )
    ]
    assert upward == []


@pytest.mark.parametrize(
    ("rel", "text"),
    [
        ("twin/arm.py", "from identification import arx\n"),
        ("lab/steptest.py", "def f():\n    import tasrobot.cli\n"),
        ("viz/live.py", "from lab.steptest import run_step_test\n"),  # a sibling
        ("records/x.py", "from files import claim\n"),  # a sibling of rank 1
        ("lab/steptest.py", "from ..identification import arx\n"),
        ("controllers/compensation/gain.py", "from ...calibration import fit\n"),
        ("twin/mjcf/paths.py", "from .... import tasrobot\n"),
        ("thesis/__init__.py", "from .. import twin\n"),
    ],
)
def test_an_upward_import_is_found(rel: str, text: str) -> None:
    assert upward_imports(rel, text) != []


@pytest.mark.parametrize(
    ("rel", "text"),
    [
        ("identification/arx.py", "from twin.system import Twin\nimport numpy\n"),
        ("twin/mjcf/paths.py", "from .. import arm\nfrom ..modelling.joint import x\n"),
        ("tasrobot/commands/step.py", "from . import design\nfrom ..output import p\n"),
        ("controllers/trajectory/replay.py", "from ..compensation import plants\n"),
        ("tasrobot/cli.py", "from calibration import fit\nimport sweep.engine\n"),
    ],
)
def test_a_downward_import_passes(rel: str, text: str) -> None:
    assert upward_imports(rel, text) == []


def test_relative_imports_resolve_against_the_modules_package() -> None:
    text = "from . import a\nfrom .b import c\nfrom .. import d\nfrom ..e.f import g\n"
    assert imported_modules("twin/mjcf/paths.py", text) == {
        "twin.mjcf.a",
        "twin.mjcf.b",
        "twin.d",
        "twin.e.f",
    }
    assert imported_modules("twin/mjcf/__init__.py", "from . import paths\n") == {"twin.mjcf.paths"}


def test_only_viz_and_live_import_rerun() -> None:
    """Rerun logging and layout live in viz/ (recording, layout, the live stream); the one
    other user drives the viewer program itself to take the screenshots; bode.py draws a
    Bode figure."""
    users = sorted(
        str(p.relative_to(ROOT)) for p in _modules(*LAYERS) if "rerun" in _imported_packages(p)
    )
    assert users == [
        "tasrobot/screenshots.py",
        "viz/bode.py",
        "viz/layout.py",
        "viz/live.py",
        "viz/recording.py",
    ]


def test_one_test_file_per_library_module() -> None:
    missing = []
    for path in _modules(*LAYERS):
        rel = path.relative_to(ROOT).as_posix()
        if rel.startswith("tasrobot/commands/"):
            continue  # tested through the CLI (tests/test_cli*.py and the feature tests)
        if rel.startswith("controllers/trajectory/programs/"):
            expected = "test_programs.py"
        elif rel.startswith(PACKAGE_NAMED):
            expected = f"test_{path.parent.name}_{path.stem}.py"
        else:
            expected = TESTED_AS.get(rel, f"test_{path.stem}.py")
        if not (ROOT / "tests" / expected).is_file():
            missing.append(f"{rel}: tests/{expected}")
    assert missing == []


def test_readme_layout_names_every_module() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    block = readme.split("## Layout", 1)[1].split("```", 2)[1]
    unnamed = []
    for path in _modules(*(p for p in LAYERS if p != "thesis")):
        rel = path.relative_to(ROOT).as_posix()
        if rel.startswith(("tasrobot/commands/", "controllers/trajectory/programs/")):
            continue  # "one module per command in commands/", "programs/"
        if not re.search(rf"\b{re.escape(path.name)}", block):
            unnamed.append(rel)
    assert unnamed == []
    assert "thesis/" in block and "programs/" in block


def test_readme_names_the_layers_in_the_checked_order() -> None:
    """The README's "Layers import downward only" sentence is the order tested above."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    sentence = readme.split("Layers import downward only:", 1)[1].split("(and", 1)[0]
    tiers = [re.findall(r"`(\w+)`", tier) for tier in sentence.split("→")]
    ranks = sorted(set(RANK.values()), reverse=True)
    assert [sorted(t) for t in tiers] == [
        sorted(p for p, r in RANK.items() if r == rank) for rank in ranks
    ]


def skipped_project_imports(text: str) -> list[str]:
    """Modules of the project a test file hands to ``pytest.importorskip`` (a broken
    import of the project's own code must fail, not skip)."""
    found = []
    for node in ast.walk(ast.parse(text)):
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute | ast.Name)
            and getattr(node.func, "attr", getattr(node.func, "id", "")) == "importorskip"
            and node.args
            and isinstance(node.args[0], ast.Constant)
            and str(node.args[0].value).split(".")[0] in LAYERS
        ):
            found.append(node.args[0].value)
    return found


def test_no_test_skips_when_a_project_module_fails_to_import() -> None:
    found = [
        f"{path.name}: {name}"
        for path in sorted((ROOT / "tests").glob("*.py"))
        for name in skipped_project_imports(path.read_text(encoding="utf-8"))
    ]
    assert found == []


@pytest.mark.parametrize(
    ("text", "found"),
    [
        ('m = pytest.importorskip("twin.system")\n', ["twin.system"]),
        ('def test():\n    importorskip("identification.workflow")\n', ["identification.workflow"]),
        ('pytest.importorskip("tkinter")\npytest.importorskip("matplotlib")\n', []),
    ],
)
def test_an_importorskip_of_the_project_is_found(text: str, found: list[str]) -> None:
    assert skipped_project_imports(text) == found


def _make_recipe(target: str) -> list[str]:
    """The recipe lines of ``target`` in the Makefile."""
    lines = (ROOT / "Makefile").read_text(encoding="utf-8").splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"{target}:"))
    recipe = []
    for line in lines[start + 1 :]:
        if not line.startswith("\t"):
            break
        recipe.append(line.strip())
    return recipe


def test_ci_runs_the_suite_the_slow_studies_and_the_docs() -> None:
    """`.ci/run` runs `make test`, `make test-slow` and `make docs`, each through the step
    that fails on any non-zero exit (pytest's 5, no tests collected, included)."""
    script = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    calls = re.findall(r"^run_target (\S+)$", script, re.MULTILINE)
    assert calls == ["test", "test-slow", "docs"]
    assert "set -euo pipefail" in script and 'exit "$code"' in script
    assert _make_recipe("test") == [
        "PYTHONDONTWRITEBYTECODE= $(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadgroup"
    ]
    makefile = (ROOT / "Makefile").read_text(encoding="utf-8")
    assert re.search(r"^TEST_WORKERS \?= 2$", makefile, re.MULTILINE)
    assert _make_recipe("test-slow") == ["$(BIN)/python -m pytest -q -m slow"]


def test_each_group_make_test_hands_out_first_is_a_group_of_the_suite() -> None:
    """Each name in conftest's ``FIRST_GROUPS`` is a test file, a notebook run of
    test_notebooks.py or a shared fixture's group: a stale name would silently stop
    handing that group out first."""
    from conftest import FIRST_GROUPS, SHARED_FIXTURES

    notebooks = {p.name for p in (ROOT / "notebooks").glob("*.ipynb")}
    for name in FIRST_GROUPS:
        if name.startswith("notebook "):
            assert name.removeprefix("notebook ") in notebooks, name
        elif name.startswith("tests/"):
            assert (ROOT / name).is_file(), name
        else:
            assert name in SHARED_FIXTURES, name
    assert len(set(FIRST_GROUPS)) == len(FIRST_GROUPS)


def _blas_threads() -> dict[str, int]:
    """Threads of each OpenBLAS this process has loaded (numpy's and scipy's), by file."""
    import ctypes

    import scipy.linalg  # noqa: F401  (loads scipy's own OpenBLAS)

    maps = Path("/proc/self/maps").read_text(encoding="utf-8")
    found = {}
    for lib in sorted(set(re.findall(r"/\S*libscipy_openblas\S*\.so", maps))):
        handle = ctypes.CDLL(lib)
        names = ("scipy_openblas_get_num_threads64_", "scipy_openblas_get_num_threads")
        getter = next(getattr(handle, n) for n in names if hasattr(handle, n))
        found[Path(lib).name] = getter()
    return found


def test_the_suite_runs_blas_on_one_thread_a_process() -> None:
    """conftest sets the BLAS thread variables before numpy loads: each OpenBLAS of this
    process (a worker of ``make test``) runs one thread, and a process started without
    them runs more on a machine of two cores or more."""
    import os
    import subprocess
    import sys

    from conftest import BLAS_THREADS

    if not Path("/proc/self/maps").exists():
        pytest.skip("reads the loaded libraries from /proc (Linux)")
    threads = _blas_threads()
    assert threads and set(threads.values()) == {1}, threads
    assert all(os.environ[k] == v for k, v in BLAS_THREADS.items())
    if (os.cpu_count() or 1) > 1:
        env = {k: v for k, v in os.environ.items() if k not in BLAS_THREADS}
        code = "import test_layout; print(max(test_layout._blas_threads().values()))"
        argv = [sys.executable, "-c", code]
        out = subprocess.run(
            argv, env=env, cwd=Path(__file__).parent, capture_output=True, text=True
        )
        assert out.returncode == 0 and int(out.stdout) > 1, out.stderr[-2000:]


def test_make_test_keeps_the_order_of_the_groups() -> None:
    """conftest turns xdist's reorder of the groups (by their count of tests) off, so that
    ``FIRST_GROUPS`` go out first; a run without xdist gains no option."""
    from types import SimpleNamespace

    from conftest import pytest_configure

    with_xdist = SimpleNamespace(option=SimpleNamespace(loadscopereorder=True))
    pytest_configure(with_xdist)
    assert with_xdist.option.loadscopereorder is False
    without = SimpleNamespace(option=SimpleNamespace())
    pytest_configure(without)
    assert not hasattr(without.option, "loadscopereorder")


def test_the_shared_cluster_closes_when_its_group_is_done_on_the_worker(monkeypatch) -> None:
    """conftest closes the shared cluster after the last test of its group (the next test
    is of another group), not between two of its tests, nor where the tests carry no
    group (one process: the session's end closes it)."""
    from types import SimpleNamespace

    import conftest

    def item(group):
        mark = None if group is None else SimpleNamespace(args=(group,))
        return SimpleNamespace(get_closest_marker=lambda name: mark)

    closed = []
    cluster = SimpleNamespace(close=lambda: closed.append(True))
    monkeypatch.setitem(conftest._SHARED_CLUSTER, "cluster", cluster)
    conftest.pytest_runtest_teardown(item("dask_scheduler"), item("dask_scheduler"))
    conftest.pytest_runtest_teardown(item(None), item(None))
    conftest.pytest_runtest_teardown(item("tests/test_arm.py"), item("dask_scheduler"))
    assert closed == [] and conftest._SHARED_CLUSTER["cluster"] is cluster
    conftest.pytest_runtest_teardown(item("dask_scheduler"), item("tests/test_arm.py"))
    assert closed == [True] and "cluster" not in conftest._SHARED_CLUSTER

"""The house rules a test can keep: MuJoCo stays below the host door, and every library
function reads as named steps (at most 80 lines, control flow nested at most 4 deep)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Packages above ``twin/``: they reach the arm through ``twin`` (``Arm``, ``Twin``,
#: ``twin.cost``), never through ``mujoco``.
UPPER = ("lab", "viz", "identification", "controllers", "calibration", "sweep", "tasrobot")
LIBRARIES = ("records", "files", "twin") + UPPER
#: Modules of the upper layers that still reach MuJoCo directly while their geometry and
#: measurements move behind ``twin`` (each is removed from here when it no longer does).
_STILL_IMPORTING: tuple[str, ...] = ()
#: Where ``mujoco`` may be imported: the twin, the models' tooling, the tests.
MUJOCO_ALLOWED = ("twin", "models", "tests")
MAX_LINES = 80
MAX_NESTING = 4
_BLOCKS = (ast.If, ast.For, ast.AsyncFor, ast.While, ast.With, ast.AsyncWith, ast.Try, ast.Match)
_SCOPES = (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Lambda)


def _sources(*packages: str) -> list[Path]:
    return sorted(p for pkg in packages for p in (ROOT / pkg).rglob("*.py"))


def _imports_mujoco(tree: ast.AST) -> list[int]:
    lines = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import) and any(
            a.name.split(".")[0] == "mujoco" for a in node.names
        ):
            lines.append(node.lineno)
        elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "mujoco":
            lines.append(node.lineno)
    return lines


def nesting(node: ast.AST, depth: int = 0) -> int:
    """Deepest block nesting inside ``node`` (an ``elif`` is not a level of its own;
    nested functions and classes are measured on their own)."""
    deepest = depth
    for child in ast.iter_child_nodes(node):
        if isinstance(child, _SCOPES):
            continue
        level = depth
        if isinstance(child, _BLOCKS):
            elif_ = (
                isinstance(node, ast.If) and isinstance(child, ast.If) and node.orelse == [child]
            )
            level = depth if elif_ else depth + 1
        deepest = max(deepest, nesting(child, level))
    return deepest


def _functions(*packages: str):
    for path in _sources(*packages):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                yield path.relative_to(ROOT).as_posix(), node


def test_no_mujoco_import_above_twin() -> None:
    found = [
        f"{path.relative_to(ROOT)}:{line}"
        for path in _sources(*UPPER)
        if path.relative_to(ROOT).as_posix() not in _STILL_IMPORTING
        for line in _imports_mujoco(ast.parse(path.read_text(encoding="utf-8")))
    ]
    assert found == []


def test_no_mujoco_import_anywhere_else_in_the_project() -> None:
    """Every Python file of the repository outside twin/, models/ and tests/ (scripts,
    notebooks' helpers, new packages) reaches MuJoCo through the twin as well."""
    skip = {".venv", ".git", "build", "dist"}
    found = []
    for path in sorted(ROOT.rglob("*.py")):
        parts = path.relative_to(ROOT).parts
        if parts[0] in skip or parts[0] in MUJOCO_ALLOWED or parts[0].startswith("."):
            continue
        if path.relative_to(ROOT).as_posix() in _STILL_IMPORTING:
            continue
        if _imports_mujoco(ast.parse(path.read_text(encoding="utf-8"))):
            found.append(path.relative_to(ROOT).as_posix())
    assert found == []


def test_the_mujoco_check_sees_every_form_of_import() -> None:
    for text in ("import mujoco", "import mujoco.rollout as r", "from mujoco import sysid",
                 "def f():\n    import numpy, mujoco\n"):  # fmt: skip
        assert _imports_mujoco(ast.parse(text)), text
    assert _imports_mujoco(ast.parse("import mujoco_menagerie\nx = 'import mujoco'")) == []


def test_library_functions_are_at_most_80_lines() -> None:
    long = [
        f"{rel}:{fn.lineno} {fn.name} ({fn.end_lineno - fn.lineno + 1} lines)"
        for rel, fn in _functions(*LIBRARIES)
        if fn.end_lineno - fn.lineno + 1 > MAX_LINES
    ]
    assert long == []


def test_library_functions_nest_at_most_4_deep() -> None:
    deep = [
        f"{rel}:{fn.lineno} {fn.name} (depth {nesting(fn)})"
        for rel, fn in _functions(*LIBRARIES)
        if nesting(fn) > MAX_NESTING
    ]
    assert deep == []


@pytest.mark.parametrize(
    ("text", "depth"),
    [
        ("def f():\n    return 1\n", 0),
        ("def f():\n    for a in b:\n        if a:\n            pass\n", 2),
        ("def f():\n    if a:\n        pass\n    elif b:\n        pass\n    elif c:\n"
         "        pass\n", 1),
        ("def f():\n    with a:\n        while b:\n            try:\n                if c:\n"
         "                    for d in e:\n                        pass\n"
         "            except E:\n                pass\n", 5),
        ("def f():\n    if a:\n        def g():\n            if b:\n                pass\n", 1),
    ],
)  # fmt: skip
def test_nesting_is_measured_as_a_reader_sees_it(text: str, depth: int) -> None:
    assert nesting(ast.parse(text).body[0]) == depth

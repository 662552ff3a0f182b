"""The docs name only what exists: every test and every project name a page cites.

A page of ``docs/``, ``README.md`` or ``models/README.md`` that cites
``tests/test_x.py::test_name`` or a dotted project name in backticks (``twin.arm.Arm``,
``identification.refinement.refine_output_error``) goes stale silently when the code
moves; these checks make it loud.
"""

from __future__ import annotations

import ast
import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = (
    "thesis", "records", "files", "twin", "lab", "viz", "identification", "controllers",
    "calibration", "sweep", "tasrobot",
)  # fmt: skip
TEST_CITATION = re.compile(r"tests/(test_\w+\.py)(?:::(\w+))?")
DOTTED = re.compile(r"`((?:" + "|".join(PACKAGES) + r")(?:\.\w+)+)(?:\(\))?`")


def _pages() -> list[Path]:
    pages = sorted((ROOT / "docs").rglob("*.md")) + [ROOT / "README.md", ROOT / "models/README.md"]
    return [p for p in pages if "measurements" not in p.parts]


def _test_names(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef | ast.ClassDef)}


def missing_tests(text: str) -> list[str]:
    """The ``tests/...::name`` citations in ``text`` that name no file or no test."""
    out = []
    for file, name in TEST_CITATION.findall(text):
        path = ROOT / "tests" / file
        if not path.is_file():
            out.append(f"tests/{file}")
        elif name and name not in _test_names(path):
            out.append(f"tests/{file}::{name}")
    return out


def resolves(dotted: str) -> bool:
    """Whether ``dotted`` is a module, or an attribute path from the longest module."""
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for attr in parts[cut:]:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


@pytest.mark.parametrize("page", _pages(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_cited_test_exists(page: Path) -> None:
    assert missing_tests(page.read_text(encoding="utf-8")) == []


@pytest.mark.parametrize("page", _pages(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_dotted_project_name_resolves(page: Path) -> None:
    names = sorted(set(DOTTED.findall(page.read_text(encoding="utf-8"))))
    assert [n for n in names if not resolves(n)] == []


def test_the_checks_catch_stale_names() -> None:
    assert missing_tests("see `tests/test_no_such_file.py`") == ["tests/test_no_such_file.py"]
    assert missing_tests("`tests/test_layout.py::test_gone`") == ["tests/test_layout.py::test_gone"]
    assert missing_tests("`tests/test_layout.py::test_layers_import_downward_only`") == []
    assert resolves("records.Record.to_dict") and resolves("twin.cost")
    assert not resolves("twin.records") and not resolves("identification.validate.nothing")

"""The README's layout and rules, kept true: layers, test files, Rerun, the layout block."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: README "Layout", bottom to top: each package's rank; packages of one rank are siblings
#: and import neither each other nor anything above them.
RANK = {
    "thesis": 0,
    "records": 1,
    "files": 1,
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
PACKAGE_NAMED = ("sweep/", "calibration/", "viz/", "tasrobot/bench/", "tasrobot/demo/")


def _modules(*packages: str) -> list[Path]:
    return sorted(
        p
        for pkg in packages
        for p in (ROOT / pkg).rglob("*.py")
        if p.name != "__init__.py" or p.parent.name == "thesis"
    )


def _imported_packages(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.add(node.module.split(".")[0])
    return out


def test_layers_import_downward_only() -> None:
    """Every import of a project package, at any depth of a module, goes down the layers."""
    upward = []
    for path in _modules(*LAYERS):
        home = path.relative_to(ROOT).parts[0]
        for pkg in _imported_packages(path) & set(LAYERS):
            if RANK[pkg] > RANK[home] or (RANK[pkg] == RANK[home] and pkg != home):
                upward.append(f"{path.relative_to(ROOT)} imports {pkg}")
    assert upward == []


def test_only_viz_and_live_import_rerun() -> None:
    """Rerun logging and layout live in viz/ (recording, layout, the live stream); the one
    other user drives the viewer program itself to take the screenshots."""
    users = sorted(
        str(p.relative_to(ROOT)) for p in _modules(*LAYERS) if "rerun" in _imported_packages(p)
    )
    assert users == [
        "tasrobot/screenshots.py",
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

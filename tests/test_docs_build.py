"""The manual builds: ``mkdocs build --strict`` (``make docs``) and its link hook.

The build needs the ``docs`` extra (``make docs`` installs it); without MkDocs the build
test is skipped saying so; it runs in ``make test-slow``. The hook that makes the
repository's links links of the site (``docs/hooks/repo_links.py``) is tested on its own,
with or without MkDocs.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _hook():
    spec = importlib.util.spec_from_file_location("repo_links", ROOT / "docs/hooks/repo_links.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture()
def repo(tmp_path: Path) -> Path:
    """A small repository: two manual pages, a README, a models README and a test file."""
    for rel in ("docs/index.md", "docs/api/twin.md", "README.md", "models/README.md"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("# page\n", encoding="utf-8")
    (tmp_path / "tests").mkdir()
    (tmp_path / "tests/test_arm.py").write_text("", encoding="utf-8")
    return tmp_path


def test_a_link_out_of_docs_to_a_page_becomes_a_link_into_the_site(repo: Path) -> None:
    md = "see [the model](../models/README.md#joints) and [the arm's test](../tests/test_arm.py)"
    out = _hook().rewrite_links(md, "docs/index.md", repo)
    assert (
        out
        == "see [the model](repo/models/README.md#joints) and the arm's test (`tests/test_arm.py`)"
    )


def test_the_readme_links_into_docs_from_its_place_in_the_site(repo: Path) -> None:
    md = "![arm](docs/index.md) [api](docs/api/twin.md#twin.arm) [models](models/README.md)"
    out = _hook().rewrite_links(md, "README.md", repo)
    assert out == "![arm](../index.md) [api](../api/twin.md#twin.arm) [models](models/README.md)"


def test_a_link_naming_an_api_entry_goes_to_its_anchor(repo: Path) -> None:
    md = "[`twin.arm.Arm`](api/twin.md) [`lab.x`](api/twin.md) [twin](api/twin.md)"
    out = _hook().rewrite_links(md, "docs/index.md", repo)
    # only a dotted name of the page's own package names an entry
    assert out == "[`twin.arm.Arm`](api/twin.md#twin.arm.Arm) " + md.split(" ", 1)[1]


def test_a_page_in_a_subfolder_links_up(repo: Path) -> None:
    out = _hook().rewrite_links("[readme](../../README.md)", "docs/api/twin.md", repo)
    assert out == "[readme](../repo/README.md)"


@pytest.mark.parametrize(
    "md",
    [
        "[broken](../models/MISSING.md)",  # a missing file: left for MkDocs to report
        "[web](https://example.org/x.md)",
        "[here](#a-heading)",
        "```\n[in code](../models/README.md)\n```\n",
    ],
)
def test_links_it_does_not_touch(repo: Path, md: str) -> None:
    assert _hook().rewrite_links(md, "docs/index.md", repo) == md


def test_a_file_outside_the_site_is_refused_as_a_page(repo: Path) -> None:
    with pytest.raises(ValueError, match="not a page"):
        _hook().rewrite_links("", "tests/test_arm.py", repo)


@pytest.mark.parametrize(
    ("html", "expected"),
    [
        (
            "see :func:<code>identification.d2c.d2c</code>.",
            'see <autoref identifier="identification.d2c.d2c" optional>'
            "<code>identification.d2c.d2c</code></autoref>.",
        ),
        (
            ":meth:<code>~twin.arm.Arm.step()</code>",
            '<autoref identifier="twin.arm.Arm.step" optional><code>step</code></autoref>',
        ),
        ("a <code>plain</code> name and an :unknown:<code>role</code>", None),
    ],
)
def test_a_docstring_role_becomes_an_optional_cross_reference(html: str, expected) -> None:
    assert _hook().roles_to_autorefs(html) == (html if expected is None else expected)


@pytest.mark.slow
def test_the_manual_builds_strict(tmp_path: Path) -> None:
    """``mkdocs build --strict``: every link, anchor and public docstring is sound.

    The build (it renders the API reference from every docstring, the costliest test of
    the suite) is ``make docs``'s, which CI runs; ``make test`` keeps its cheap forms: the
    link and anchor checks of tests/test_docs_rules.py and tests/test_docs_references.py
    and the hook's tests above.
    """
    if importlib.util.find_spec("mkdocs") is None:
        pytest.skip("MkDocs is not installed (the docs extra: make docs installs it)")
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**os.environ, "NO_MKDOCS_2_WARNING": "1"},
    )
    warnings = [line for line in proc.stderr.splitlines() if "WARNING" in line]
    assert proc.returncode == 0, "\n".join(warnings) or proc.stderr[-2000:]
    assert (tmp_path / "index.html").is_file() and (tmp_path / "api/twin/index.html").is_file()

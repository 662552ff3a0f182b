"""The documentation's house rules, kept true: no diary words and no broken links.

The docs describe the project as it is, not the path that led here: no "this stop", "the
former", "this session", no commit id (a real commit of ``git log``, or any hex run beside
the word "commit"). Every relative link of ``docs/**/*.md``, ``README.md`` and
``models/README.md`` resolves to a file, and every ``#anchor`` to a heading's slug
(GitHub's or MkDocs's) or an explicit ``<a id="...">`` of the target. Each checker is
shown to catch a planted bad example.
"""

from __future__ import annotations

import re
import subprocess
import unicodedata
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Words that tell the story of the work instead of describing the project.
DIARY = ("this stop", "the former", "this session")
_DIARY_RE = re.compile(r"\b(" + "|".join(re.escape(w) for w in DIARY) + r")\b", re.IGNORECASE)
_HEX = r"[0-9a-fA-F]{7,40}"
_HEX_TOKEN = re.compile(rf"(?<![\w/.#-])({_HEX})(?![\w/-])")
_BESIDE_COMMIT = re.compile(
    rf"\bcommit(?:s|ted)?\W{{1,3}}({_HEX})\b|\b({_HEX})\W{{1,3}}commit", re.IGNORECASE
)
_FENCE = re.compile(r"^\s*(```|~~~)")
_INLINE_CODE = re.compile(r"`+[^`]*`+")
_LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
_REF_DEF = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s+.*)?$")
_HTML_ID = re.compile(r"<a\s[^>]*\b(?:id|name)\s*=\s*[\"']([^\"']+)[\"']", re.IGNORECASE)
_HTML_HREF = re.compile(r"<a\s[^>]*\bhref\s*=\s*[\"']([^\"']+)[\"']", re.IGNORECASE)
_HEADING = re.compile(r"^\s{0,3}(#{1,6})\s+(.*?)\s*#*\s*$")
_ATTR_ID = re.compile(r"\s*\{[^}]*#([\w-]+)[^}]*\}\s*$")


def doc_files() -> list[Path]:
    """Every Markdown file the rules cover."""
    found = sorted((ROOT / "docs").rglob("*.md"))
    return found + [p for p in (ROOT / "README.md", ROOT / "models" / "README.md") if p.is_file()]


def prose_lines(text: str) -> list[tuple[int, str]]:
    """(line number, line) of each line outside fenced code blocks."""
    out, fenced = [], False
    for number, line in enumerate(text.splitlines(), start=1):
        if _FENCE.match(line):
            fenced = not fenced
            continue
        if not fenced:
            out.append((number, line))
    return out


@cache
def _commits() -> tuple[str, ...]:
    done = subprocess.run(
        ["git", "log", "--all", "--format=%H"], cwd=ROOT, capture_output=True, text=True
    )
    return tuple(done.stdout.split()) if done.returncode == 0 else ()


#: The stamp paragraph ``make measurements`` opens each generated file with.
STAMP_RE = re.compile(r"^Measured \S+ by `make measurements` at commit [^\n]*$", re.MULTILINE)


def diary_words(text: str, commits: tuple[str, ...]) -> list[str]:
    """``line: word`` for each diary word or commit id in Markdown ``text``.

    Parameters
    ----------
    text : str
        The Markdown source (fenced code included: a commit id is a diary word there too).
    commits : tuple of str
        Full hashes of the repository's commits (``git log --all --format=%H``).

    Returns
    -------
    list of str
        One entry per finding, in line order.
    """
    found = []
    for number, line in enumerate(text.splitlines(), start=1):
        found += [f"{number}: {m.group(1)!r}" for m in _DIARY_RE.finditer(line)]
        for m in _BESIDE_COMMIT.finditer(line):
            found.append(f"{number}: commit id {m.group(1) or m.group(2)}")
        for m in _HEX_TOKEN.finditer(line):
            token = m.group(1).lower()
            if any(c.startswith(token) for c in commits):
                entry = f"{number}: commit id {m.group(1)}"
                if entry not in found:
                    found.append(entry)
    return found


def _heading_text(raw: str) -> str:
    """A heading as rendered: links by their text, code, emphasis and HTML tags removed."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", raw)
    text = re.sub(r"<[^>]+>", "", text)
    return text.replace("`", "").replace("*", "")


def github_slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def mkdocs_slug(heading: str) -> str:
    """MkDocs's (Python-Markdown ``toc``) anchor for a heading."""
    text = unicodedata.normalize("NFKD", heading).encode("ascii", "ignore").decode("ascii")
    text = re.sub(r"[^\w\s-]", "", text).strip().lower()
    return re.sub(r"[-\s]+", "-", text)


def anchors(text: str) -> set[str]:
    """Every anchor a link into Markdown ``text`` may name: both slugs of each heading
    (GitHub's repeats numbered ``-1``, ``-2``), ``{#id}`` attributes and ``<a id>``/``name``."""
    out: set[str] = set()
    seen: dict[str, int] = {}
    for _, line in prose_lines(text):
        out.update(_HTML_ID.findall(line))
        m = _HEADING.match(line)
        if not m:
            continue
        raw = m.group(2)
        attr = _ATTR_ID.search(raw)
        if attr:
            out.add(attr.group(1))
            raw = raw[: attr.start()]
        heading = _heading_text(raw)
        slug = github_slug(heading)
        count = seen.get(slug, 0)
        seen[slug] = count + 1
        out.add(slug if count == 0 else f"{slug}-{count}")
        out.add(mkdocs_slug(heading))
    return out


def link_targets(text: str) -> list[tuple[int, str]]:
    """(line, target) of each inline link, image, reference definition and ``<a href>``."""
    out = []
    for number, line in prose_lines(text):
        line = _INLINE_CODE.sub("", line)
        out += [(number, t) for t in _LINK.findall(line)]
        out += [(number, t) for t in _HTML_HREF.findall(line)]
        m = _REF_DEF.match(line)
        if m:
            out.append((number, m.group(1)))
    return out


def broken_links(path: Path, read=lambda p: p.read_text(encoding="utf-8")) -> list[str]:
    """``line: target (why)`` for each relative link of Markdown file ``path`` that does
    not resolve.

    Parameters
    ----------
    path : Path
        The Markdown file; relative targets resolve against its folder.
    read : callable, optional
        Reads a Markdown file's text (the tests pass planted files through it).

    Returns
    -------
    list of str
        One entry per broken link, in line order; external links (``scheme:``) are skipped.
    """
    broken = []
    for number, target in link_targets(read(path)):
        if re.match(r"^[a-zA-Z][a-zA-Z0-9+.-]*:", target):
            continue  # https:, mailto:, ...: not this repository's to check
        file_part, _, anchor = target.partition("#")
        dest = (path.parent / file_part).resolve() if file_part else path
        if file_part and not dest.exists():
            broken.append(f"{number}: {target} (no such file)")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(read(dest)):
            broken.append(f"{number}: {target} (no such anchor)")
    return broken


@pytest.mark.parametrize("path", doc_files(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_the_docs_carry_no_diary_words(path: Path) -> None:
    """A generated measurement's stamp names the commit it measured (that is its job);
    everything else on every page is current truth, with no commit id."""
    text = path.read_text(encoding="utf-8")
    if "measurements" in path.relative_to(ROOT).parts:
        text = STAMP_RE.sub("", text, count=1)
    assert diary_words(text, _commits()) == []


def test_only_a_measurements_stamp_may_name_its_commit() -> None:
    stamp = "Measured 2026-12-23T14:57:23+00:00 by `make measurements` at commit abc1234; x."
    assert STAMP_RE.sub("", f"# T\n\n{stamp}\n\n## S\n", count=1) == "# T\n\n\n\n## S\n"
    assert STAMP_RE.sub("", "The change at commit abc1234 moved it.\n") != ""


@pytest.mark.parametrize("path", doc_files(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_internal_link_and_anchor_resolves(path: Path) -> None:
    assert broken_links(path) == []


def test_the_docs_are_found() -> None:
    names = {p.relative_to(ROOT).as_posix() for p in doc_files()}
    assert {"README.md", "models/README.md"} <= names and any(n.startswith("docs/") for n in names)


@pytest.mark.parametrize(
    "text",
    [
        "At this stop the fit moved.",
        "The Former layout had it.",
        "Measured in this session.",
        "Fixed in commit 0123abc.",
        "See 9f3e2a1d0c commit for it.",
        "Changed by {head} last week.",
    ],
)
def test_a_diary_word_is_found(text: str) -> None:
    head = _commits()[0]
    assert diary_words(text.format(head=head[:9]), _commits()) != []


@pytest.mark.parametrize(
    "text",
    [
        "The first stop of the arm; a former plant is absent here.",
        "A 12-bit code 0x0FFF and the colour #a0b0c0d.",
        "A session of the pendant; stop this.",
        "The hex run deadbee is not a commit of this repository.",
    ],
)
def test_plain_prose_is_not_a_diary_word(text: str) -> None:
    assert diary_words(text, _commits()) == []


@pytest.mark.parametrize(
    ("heading", "anchor"),
    [
        ("## The thesis's numbers: contradictions, errata and inferences",
         "the-thesiss-numbers-contradictions-errata-and-inferences"),
        ("### `tasrobot step` — a step test", "tasrobot-step--a-step-test"),
        ("## Files, bad input and hazards", "files-bad-input-and-hazards"),
        ("## Layout {#the-layout}", "the-layout"),
        ('<a id="drive-timing"></a>', "drive-timing"),
    ],
)  # fmt: skip
def test_anchors_are_the_headings_slugs(heading: str, anchor: str) -> None:
    assert anchor in anchors(heading + "\n")


def test_a_repeated_heading_gets_a_numbered_anchor() -> None:
    found = anchors("## Notes\n\n## Notes\n```\n## Not a heading\n```\n")
    assert {"notes", "notes-1"} <= found and "not-a-heading" not in found


def _planted(files: dict[str, str]):
    texts = {(ROOT / name).resolve(): text for name, text in files.items()}

    def read(path: Path) -> str:
        return texts[path.resolve()] if path.resolve() in texts else path.read_text("utf-8")

    return read


@pytest.mark.parametrize(
    ("text", "why"),
    [
        ("See [the notes](no-such-file.md).", "no such file"),
        ("See [the notes](#no-such-heading).", "no such anchor"),
        ("See [the layout](../README.md#no-such-section).", "no such anchor"),
        ("![a view](images/no-such.png)", "no such file"),
        ('<a href="missing.md">x</a>', "no such file"),
        ("[ref]: ../models/absent.xml", "no such file"),
    ],
)
def test_a_broken_link_is_found(text: str, why: str) -> None:
    path = ROOT / "docs" / "planted.md"
    found = broken_links(path, _planted({"docs/planted.md": "# Planted\n\n" + text + "\n"}))
    assert len(found) == 1 and why in found[0], found


def test_good_links_and_links_in_code_pass() -> None:
    text = (
        "# Planted\n\n## A section\n\n[up](#a-section), [readme](../README.md), "
        "[models](../models/README.md), [web](https://example.org/x#y)\n"
        "`[code](nowhere.md)`\n```\n[fenced](nowhere.md)\n```\n"
    )
    path = ROOT / "docs" / "planted.md"
    assert broken_links(path, _planted({"docs/planted.md": text})) == []

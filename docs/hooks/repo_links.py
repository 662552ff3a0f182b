"""MkDocs hook: links written for the repository work in the built site too.

The pages are written to be read on a repository browser, where ``decisions.md`` links
``../models/README.md`` and ``README.md`` links ``docs/identification.md``. MkDocs only
knows the files under ``docs/``, so ``mkdocs build --strict`` would refuse every link
that leaves it. This hook adds the repository's other Markdown pages
(:data:`OUTSIDE_PAGES`, those that exist) to the site under ``repo/`` and rewrites each
relative link by where its target is in the repository:

* a page under ``docs/`` or one of :data:`OUTSIDE_PAGES`: a link to that page in the
  site (so MkDocs still checks the file and its anchor);
* any other file of the repository (a test, a module, an example): its path as code,
  since the site does not hold it;
* a file that does not exist: left as written, so the strict build fails on it.

A link whose text is a dotted name in code, to that name's package page of the API
reference (``[`twin.arm.Arm`](api/twin.md)``), is a link to the name's entry there
(``api/twin.md#twin.arm.Arm``): the Markdown stays a plain link to a file, and the strict
build checks that the reference documents the name.

The docstrings cross-reference in reST roles (``:func:`identification.d2c.d2c```), which
Markdown renders as the role's name beside the code. :func:`roles_to_autorefs` turns each
into a cross-reference of mkdocs-autorefs, marked optional: a name the reference
documents becomes a link to its entry, any other (a short name, a private helper) stays
code, without a warning.
"""

from __future__ import annotations

import posixpath
import re
from pathlib import Path

#: Markdown pages outside ``docs/`` that the pages link to, by repository path.
OUTSIDE_PAGES = ("README.md", "CHANGELOG.md", "models/README.md")
#: Where an outside page lands in the site.
SITE_PREFIX = "repo/"
#: An inline link or image ``[text](target)``; the target has no space or parenthesis.
_LINK = re.compile(r"(?P<bang>!?)\[(?P<text>[^\]]*)\]\((?P<target>[^)\s]+)\)")
_FENCE = re.compile(r"^(```|~~~)")
#: The API reference's pages, one per package; an entry's anchor is its dotted name.
API_PREFIX = "api/"
_API_NAME = re.compile(r"`([a-z_]\w*(?:\.\w+)*)`")
#: A reST role before the code it names, as the API pages' HTML has it.
_ROLE = re.compile(
    r":(?:py:)?(?:mod|func|class|meth|attr|data|obj|exc|const):<code>(?P<tilde>~?)(?P<name>[^<]+?)(?:\(\))?</code>"
)


def site_uri(repo_path: str) -> str | None:
    """The site's source URI of a repository Markdown page, or None if it has none.

    Parameters
    ----------
    repo_path
        The page's path in the repository, ``/``-separated (``docs/index.md``).

    Returns
    -------
    str or None
        ``index.md`` for ``docs/index.md``, ``repo/models/README.md`` for an outside
        page, None for any other file.
    """
    if repo_path.startswith("docs/"):
        return repo_path.removeprefix("docs/")
    if repo_path in OUTSIDE_PAGES:
        return SITE_PREFIX + repo_path
    return None


def rewrite_links(markdown: str, page_repo_path: str, repo_root: Path) -> str:
    """Rewrite the relative links of one page for the site (see the module docstring).

    Parameters
    ----------
    markdown
        The page's Markdown source.
    page_repo_path
        The page's path in the repository (``docs/decisions.md``, ``README.md``).
    repo_root
        The repository's root folder, to tell existing files from broken links.

    Returns
    -------
    str
        The Markdown with every link to a repository file rewritten; fenced code blocks
        are left alone.
    """
    page_uri = site_uri(page_repo_path)
    if page_uri is None:
        raise ValueError(f"{page_repo_path} is not a page of the site")
    out, fenced = [], False
    for line in markdown.splitlines(keepends=True):
        if _FENCE.match(line.lstrip()):
            fenced = not fenced
        out.append(line if fenced else _rewrite_line(line, page_repo_path, page_uri, repo_root))
    return "".join(out)


def _rewrite_line(line: str, page_repo_path: str, page_uri: str, repo_root: Path) -> str:
    def one(m: re.Match[str]) -> str:
        target = m.group("target")
        if re.match(r"^[a-z][a-z0-9+.-]*:|^[#/]", target):
            return m.group(0)  # a URL, a mail address, an anchor of this page, absolute
        path, _, anchor = target.partition("#")
        repo_target = posixpath.normpath(posixpath.join(posixpath.dirname(page_repo_path), path))
        if not (repo_root / repo_target).exists():
            return m.group(0)  # broken: MkDocs reports it
        uri = site_uri(repo_target)
        if uri is None:
            return f"{m.group('text')} (`{repo_target}`)" if m.group("text") else f"`{repo_target}`"
        rel = posixpath.relpath(uri, posixpath.dirname(page_uri) or ".")
        anchor = anchor or _api_anchor(uri, m.group("text"))
        return f"{m.group('bang')}[{m.group('text')}]({rel}{'#' + anchor if anchor else ''})"

    return _LINK.sub(one, line)


def _api_anchor(uri: str, text: str) -> str:
    """The API entry a link names: ``[`twin.arm.Arm`](api/twin.md)`` -> ``twin.arm.Arm``."""
    name = _API_NAME.fullmatch(text)
    package = posixpath.splitext(uri.removeprefix(API_PREFIX))[0]
    if not uri.startswith(API_PREFIX) or name is None or name.group(1).split(".")[0] != package:
        return ""
    return name.group(1)


def roles_to_autorefs(html: str) -> str:
    """Turn the reST roles of rendered docstrings into optional cross-references.

    Parameters
    ----------
    html
        A page's HTML as rendered from Markdown.

    Returns
    -------
    str
        The HTML with each ``:role:<code>name</code>`` replaced by an optional autoref to
        ``name`` showing ``<code>name</code>`` (the last part only for ``~name``).
    """

    def one(m: re.Match[str]) -> str:
        name = m.group("name")
        shown = name.rsplit(".", 1)[-1] if m.group("tilde") else name
        return f'<autoref identifier="{name}" optional><code>{shown}</code></autoref>'

    return _ROLE.sub(one, html)


def on_files(files, config):
    """Add the outside pages that exist to the site, under ``repo/``."""
    from mkdocs.structure.files import File

    root = Path(config["config_file_path"]).resolve().parent
    for repo_path in OUTSIDE_PAGES:
        source = root / repo_path
        if source.is_file():
            files.append(File.generated(config, SITE_PREFIX + repo_path, abs_src_path=str(source)))
    return files


def on_page_markdown(markdown, page, config, files):
    """Rewrite the page's links by where their targets are in the repository."""
    root = Path(config["config_file_path"]).resolve().parent
    uri = page.file.src_uri
    repo_path = uri.removeprefix(SITE_PREFIX) if uri.startswith(SITE_PREFIX) else "docs/" + uri
    return rewrite_links(markdown, repo_path, root)


def on_page_content(html, page, config, files):
    """Make the docstrings' reST roles cross-references (:func:`roles_to_autorefs`)."""
    return roles_to_autorefs(html)

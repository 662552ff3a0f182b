"""The house rules a test can keep: MuJoCo stays below the host door, every library
function reads as named steps (at most 60 lines not counting its docstring, control flow
nested at most 4 deep), ``# fmt: skip`` marks only literal data tables, and no docstring or
comment quotes a measured speed figure. Each checker is shown to catch a planted bad
example."""

from __future__ import annotations

import ast
import io
import re
import tokenize
from pathlib import Path

import pytest
from conftest import repository_python_files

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
#: A library function's lines from ``def`` to its end, its docstring not counted.
MAX_LINES = 60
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
    for path in repository_python_files(ROOT, skip | set(MUJOCO_ALLOWED)):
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


def length(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """Lines of ``fn`` from its ``def`` to its last line, its docstring not counted
    (decorators are not counted either; nested functions count in the outer one)."""
    lines = fn.end_lineno - fn.lineno + 1
    first = fn.body[0]
    if (
        isinstance(first, ast.Expr)
        and isinstance(first.value, ast.Constant)
        and isinstance(first.value.value, str)
    ):
        lines -= first.end_lineno - first.lineno + 1
    return lines


def _over(measure, limit: int, unit: str) -> list[str]:
    """Each library function whose ``measure`` exceeds ``limit``: path, line, name, value."""
    return [
        f"{rel}:{fn.lineno} {fn.name} ({unit} {measure(fn)})"
        for rel, fn in _functions(*LIBRARIES)
        if measure(fn) > limit
    ]


def test_library_functions_are_at_most_60_lines_without_the_docstring() -> None:
    assert _over(length, MAX_LINES, "lines") == []


def _function_text(body_lines: int, docstring_lines: int = 0) -> str:
    doc = ['    """A docstring', *["    more of it"] * max(0, docstring_lines - 2), '    """']
    body = [f"    x{i} = {i}" for i in range(body_lines - 2)] + ["    return x0"]
    return "\n".join(["def f():", *(doc if docstring_lines else []), *body]) + "\n"


@pytest.mark.parametrize(
    ("body_lines", "docstring_lines", "expected"),
    [(60, 0, 60), (61, 0, 61), (60, 30, 60), (61, 30, 61), (10, 2, 10)],
)
def test_length_counts_the_def_and_body_not_the_docstring(
    body_lines: int, docstring_lines: int, expected: int
) -> None:
    fn = ast.parse(_function_text(body_lines, docstring_lines)).body[0]
    assert length(fn) == expected
    assert (length(fn) > MAX_LINES) == (expected > MAX_LINES)


def test_a_one_line_docstring_is_not_counted() -> None:
    fn = ast.parse('def f():\n    """Doc."""\n    return 1\n').body[0]
    assert length(fn) == 2


def test_library_functions_nest_at_most_4_deep() -> None:
    assert _over(nesting, MAX_NESTING, "depth") == []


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


# -- `# fmt: skip` only on literal data tables ------------------------------------------
def _is_literal(node: ast.AST, row: bool = True) -> bool:
    """A literal of numbers/strings (a negative number too), or a tuple/list/set/dict of
    such; inside a table a row may be a call with literal arguments (``Panel("a", ...)``)."""
    if isinstance(node, ast.Constant):
        return True
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        return isinstance(node.operand, ast.Constant)
    if isinstance(node, ast.Tuple | ast.List | ast.Set):
        return all(_is_literal(e) for e in node.elts)
    if isinstance(node, ast.Dict):
        return all(k is not None and _is_literal(k) for k in node.keys) and all(
            _is_literal(v) for v in node.values
        )
    if row and isinstance(node, ast.Call) and isinstance(node.func, ast.Name | ast.Attribute):
        return all(_is_literal(a, row=False) for a in node.args) and all(
            k.arg is not None and _is_literal(k.value, row=False) for k in node.keywords
        )
    return False


def _is_table(node: ast.AST) -> bool:
    """An assignment of a literal container, or a call whose arguments are literals and
    one of them a container (a table handed to a call, e.g. a decorator's cases)."""
    if isinstance(node, ast.Assign | ast.AnnAssign):
        value = node.value
        return isinstance(value, ast.Tuple | ast.List | ast.Set | ast.Dict) and _is_literal(value)
    call = node.value if isinstance(node, ast.Expr) else node
    if not isinstance(call, ast.Call):
        return False
    args = [*call.args, *(k.value for k in call.keywords)]
    return all(_is_literal(a, row=False) for a in args) and any(
        isinstance(a, ast.Tuple | ast.List | ast.Set | ast.Dict) for a in args
    )


def _skip_lines(text: str) -> list[int]:
    tokens = tokenize.generate_tokens(io.StringIO(text).readline)
    return [
        t.start[0]
        for t in tokens
        if t.type == tokenize.COMMENT and t.string.lstrip("#").strip().startswith("fmt: skip")
    ]


def _skipped_node(tree: ast.AST, line: int) -> ast.AST | None:
    """The innermost statement (or decorator) ending on ``line``: what the comment skips."""
    ends = [
        n
        for n in ast.walk(tree)
        if isinstance(n, ast.stmt)
        and n.end_lineno == line
        or any(d.end_lineno == line for d in getattr(n, "decorator_list", ()))
    ]
    decorators = [d for n in ends for d in getattr(n, "decorator_list", ()) if d.end_lineno == line]
    if decorators:
        return decorators[0]
    return max(ends, key=lambda n: n.lineno, default=None)


def misused_fmt_skips(text: str) -> list[int]:
    """Lines of ``# fmt: skip`` comments in ``text`` that do not end a literal data table.

    Parameters
    ----------
    text : str
        A module's source.

    Returns
    -------
    list of int
        1-based line numbers, in order.
    """
    tree = ast.parse(text)
    return [ln for ln in _skip_lines(text) if not _is_table(_skipped_node(tree, ln) or tree)]


def test_fmt_skip_only_on_literal_data_tables() -> None:
    found = [
        f"{path.relative_to(ROOT).as_posix()}:{line}"
        for path in _sources(*LIBRARIES, "thesis")
        for line in misused_fmt_skips(path.read_text(encoding="utf-8"))
    ]
    assert found == []


@pytest.mark.parametrize(
    "text",
    [
        "TABLE = (\n    (1, 2.5, 'a'),\n    (-3, 4, 'b'),\n)  # fmt: skip\n",
        "NAMES: tuple[str, ...] = ('a', 'b',\n    'c')  # fmt: skip\n",
        "MAP = {'a': (1, 2), 'b': [3, -4.5]}  # fmt: skip\n",
        "PANELS = [\n    Panel('a', 'b', ('c',)),\n    Panel('d', 'e', ('f',)),\n]  # fmt: skip\n",
        "@mark.parametrize('x', [(1, 2),\n    (3, 4)])  # fmt: skip\ndef f(x):\n    pass\n",
        "class C:\n    json_omit = ('a', 'b',\n                 'c')  # fmt: skip\n",
    ],
)
def test_fmt_skip_on_a_data_table_passes(text: str) -> None:
    assert misused_fmt_skips(text) == []


@pytest.mark.parametrize(
    "text",
    [
        "def f(a, b,\n      c):  # fmt: skip\n    return a\n",
        "def f(a):\n    return g(a, 1,\n             2)  # fmt: skip\n",
        "x = g(a, b,\n      c)  # fmt: skip\n",
        "x = {'k': a.k, 'T3': a.T3,\n     'T4': a.T4}  # fmt: skip\n",
        "if (a and\n        b):  # fmt: skip\n    pass\n",
        "for i in range(3):\n    total = [i, 2 * i,\n             3]  # fmt: skip\n",
        "x = (1,  # fmt: skip\n     2)\n",
        "print(a, b,\n      file=c)  # fmt: skip\n",
    ],
)
def test_fmt_skip_on_code_is_found(text: str) -> None:
    assert misused_fmt_skips(text) != []


def test_a_fmt_skip_inside_a_string_is_not_a_comment() -> None:
    assert misused_fmt_skips("x = g('# fmt: skip')\n") == []


#: A speed or cost figure as prose quotes it: "3× faster", "~13 µs a step". Such a figure
#: is measured, moves with every change and machine, and lives in docs/measurements/.
SPEED_FIGURE = re.compile(
    r"\d+(?:\.\d+)?\s?[×x]\s(?:faster|slower|cheaper|quicker|dearer)"
    r"|~\s?\d+(?:\.\d+)?\s?(?:ns|µs|us|ms|s)\b(?:\s(?:a|per)\s(?:step|call|rollout|sample))?"
    r"|\d+(?:\.\d+)?\s?(?:ns|µs|us|ms)\s(?:a|per)\s(?:step|call|rollout)\b",
    re.IGNORECASE,
)


def speed_figures(text: str) -> list[int]:
    """Lines of ``text`` whose docstrings or comments quote a speed or cost figure."""
    tree = ast.parse(text)
    lines = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            doc = ast.get_docstring(node, clean=False)
            if doc and SPEED_FIGURE.search(doc):
                lines.append(node.body[0].lineno)
    for tok in tokenize.generate_tokens(io.StringIO(text).readline):
        if tok.type == tokenize.COMMENT and SPEED_FIGURE.search(tok.string):
            lines.append(tok.start[0])
    return sorted(lines)


def test_no_library_docstring_or_comment_quotes_a_speed_figure() -> None:
    found = [
        f"{path.relative_to(ROOT).as_posix()}:{line}"
        for path in _sources(*LIBRARIES)
        for line in speed_figures(path.read_text(encoding="utf-8"))
    ]
    assert found == [], "measured speed figures belong in docs/measurements/: " + ", ".join(found)


@pytest.mark.parametrize(
    ("text", "quotes_one"),
    [
        ('"""The information form is ~3× faster."""\n', True),
        ('def f():\n    """The model costs ~13 µs a step."""\n', True),
        ("x = 1  # 2.5 ms per rollout\n", True),
        ("class A:\n    '''Twice as cheap: 2 x cheaper than before.'''\n", True),
        ('"""A clock of 1,000..32,767 µs; the sample interval is 50 ms."""\n', False),
        ("msg = f'{ratio:.1f}× faster'  # printed, measured at run time\n", False),
        ('def f():\n    """The 10 µs timestep makes the difference O(dt)."""\n', False),
    ],
)
def test_a_speed_figure_is_found_and_a_thesis_number_or_printed_figure_is_not(
    text: str, quotes_one: bool
) -> None:
    assert (speed_figures(text) != []) is quotes_one

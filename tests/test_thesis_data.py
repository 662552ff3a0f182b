"""Tests of thesis/: the thesis's numbers written once, and the decisions that rest on them.

Each decision tested here is written in docs/thesis-errata.md or docs/decisions.md under
the anchor named in the test's docstring.
"""

from __future__ import annotations

import ast
import dataclasses
import io
import re
import subprocess
import tokenize
import tomllib
from pathlib import Path

import control
import numpy as np
import pytest

import thesis
from identification import d2c

ROOT = Path(__file__).resolve().parents[1]
LIBRARIES = ("thesis", "twin", "identification", "controllers", "tasrobot", "models")

#: Every library package: each number of thesis/ is written in thesis/ and nowhere else.
ONCE_LIBRARIES = (
    "thesis", "records", "files", "twin", "lab", "viz", "identification", "controllers",
    "calibration", "sweep", "tasrobot",
)  # fmt: skip
#: A thesis number is distinctive from this many significant digits on (12.8 is, 12.0 and
#: 16.0 are not: such round numbers are written for many reasons).
ONCE_MIN_DIGITS = 3
#: Files that may write a thesis number, and why (file, value): the reason.
ONCE_EXCLUDED = {
    ("twin/labmaster.py", 4095.0): "the top raw code of a 12-bit word (2**12 - 1), the "
    "converter's range check, not SYSID2's record length",
    ("twin/host.py", 4095.0): "the top raw code of a 12-bit word (2**12 - 1), the host "
    "routines' range check, not SYSID2's record length",
}


def _numbers(path: Path) -> dict[float, list[int]]:
    """The decimal number literals of ``path``'s code (not its strings or comments; a hex
    or binary literal is a bit pattern) and the lines they are on."""
    out: dict[float, list[int]] = {}
    for tok in tokenize.generate_tokens(io.StringIO(path.read_text(encoding="utf-8")).readline):
        text = tok.string.lower()
        if tok.type != tokenize.NUMBER or text.startswith(("0x", "0b", "0o")) or "j" in text:
            continue
        out.setdefault(float(text.replace("_", "")), []).append(tok.start[0])
    return out


def _digits(value: float) -> int:
    """Significant digits of ``value`` as Python writes it shortest (12.80 → 3)."""
    mantissa = repr(abs(value)).lower().split("e")[0].replace(".", "")
    return len(mantissa.strip("0"))


def _data_numbers(value) -> set[float]:
    """The numbers of a value read from a data file (its tables and arrays walked)."""
    if isinstance(value, dict):
        return {n for v in value.values() for n in _data_numbers(v)}
    if isinstance(value, list):
        return {n for v in value for n in _data_numbers(v)}
    if isinstance(value, int | float) and not isinstance(value, bool):
        return {float(value)}
    return set()


def _guarded() -> set[float]:
    """Every distinctive number of thesis/: its code's literals and its tables' values."""
    numbers = set(_numbers(ROOT / "thesis" / "__init__.py"))
    for path in (ROOT / "thesis").glob("*.toml"):
        numbers |= _data_numbers(tomllib.loads(path.read_text(encoding="utf-8")))
    return {v for v in numbers if _digits(v) >= ONCE_MIN_DIGITS}


def _library_files(libraries=LIBRARIES) -> list[Path]:
    return sorted(p for lib in libraries for p in (ROOT / lib).rglob("*.py"))


def _project_files() -> list[Path]:
    out = subprocess.run(
        ["git", "ls-files", "-co", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    return [ROOT / f for f in out if (ROOT / f).is_file()]


def _literal(number: str) -> re.Pattern:
    return re.compile(rf"(?<![\d.]){re.escape(number)}(?![\d])")


def test_each_thesis_number_is_written_in_thesis_only() -> None:
    """docs/decisions.md#thesis-data: every distinctive number of thesis/ is written
    there and read from there by every other library module."""
    guarded = _guarded()
    assert {0.02145, 0.05192, 12.8, 4095.0, 0.0419657} <= guarded  # the scan finds them
    assert {8.06333, 549e-6} <= guarded  # in the code as well as in the tables
    assert 12.0 not in guarded and 16.0 not in guarded
    hits = []
    for path in _library_files(ONCE_LIBRARIES):
        rel = str(path.relative_to(ROOT))
        if rel.startswith("thesis/"):
            continue
        for value, lines in _numbers(path).items():
            if value in guarded and (rel, value) not in ONCE_EXCLUDED:
                hits.append(f"{rel}:{lines[0]}: {value!r}")
    assert hits == []


def test_the_once_guard_sees_a_literal_in_code_not_in_a_string(tmp_path) -> None:
    probe = tmp_path / "probe.py"
    probe.write_text('"""12.8 V"""\nX = 12.80  # 0.02145\nY = 0x9B\n', encoding="utf-8")
    assert _numbers(probe) == {12.8: [2]}
    assert _digits(12.0) == 2 and _digits(0.0419657) == 6 and _digits(4095.0) == 4
    table = {"t": {"a": [[0.02145, True], [12]], "b": "unstable"}, "u": {"c": 1e-5}}
    assert _data_numbers(table) == {0.02145, 12.0, 1e-5}  # a bool or a string is no number


def test_no_file_cites_a_document_outside_the_repository() -> None:
    """Code, tests and docs cite the project's own docs and the thesis's sections only."""
    words = ["facts " + "item", "facts " + "digest", "house " + "plan", "the " + "digest"]
    pattern = re.compile("|".join(words) + r"|\bissues? \d+|\bissue-\d+", re.IGNORECASE)
    hits = []
    for path in _project_files():
        try:
            text = path.read_text(encoding="utf-8")
        except (UnicodeDecodeError, OSError):
            continue
        for n, line in enumerate(text.splitlines(), 1):
            if pattern.search(line):
                hits.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()[:80]}")
    assert hits == []


def test_every_cited_anchor_exists() -> None:
    """Every anchor of docs/thesis-errata.md and docs/decisions.md cited is defined there.

    A citation names its page (``thesis-errata.md#anchor`` or ``decisions.md#anchor``).
    """
    pages = {"thesis-errata": "thesis-errata.md", "decisions": "decisions.md"}
    defined = {}
    for key, name in pages.items():
        text = (ROOT / "docs" / name).read_text(encoding="utf-8")
        defined[key] = set(re.findall(r'<a id="([^"]+)"></a>', text))
        assert len(defined[key]) == len(re.findall(r'<a id="', text)), f"{name}: an id twice"
    assert not defined["thesis-errata"] & defined["decisions"], "an id on both pages"
    cited = re.compile(r"(thesis-errata|decisions)\.md#([A-Za-z0-9_-]+)")
    missing = []
    for path in _project_files():
        if path.suffix not in (".py", ".md", ".ipynb", ".xml", ".session"):
            continue
        for page, anchor in cited.findall(path.read_text(encoding="utf-8", errors="replace")):
            if anchor not in defined[page] | {"anchor"}:  # "anchor": how to cite
                missing.append(f"{path.relative_to(ROOT)}: {page}.md#{anchor}")
    assert missing == []


#: What thesis/ imports: the standard library's frozen records and its data file's reader.
THESIS_IMPORTS = ("__future__", "collections", "dataclasses", "pathlib", "tomllib", "types")


def test_thesis_imports_nothing_of_the_project() -> None:
    """thesis/ is below twin/ in the layering: it imports the standard library only."""
    for path in (ROOT / "thesis").rglob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            else:
                continue
            for name in names:
                assert name.split(".")[0] in THESIS_IMPORTS, name


def test_every_table_of_the_data_file_is_a_constant() -> None:
    """docs/decisions.md#thesis-data: each table of thesis/tables.toml is read into the
    constant of its name, key for key, in the printed order."""
    assert {"PLANTS", "TABLE_5_5_2_MARGINS", "TABLE_3_2D_II_1"} <= set(thesis._TABLES)
    for name, rows in thesis._TABLES.items():
        assert name in thesis.__all__, name
        assert list(getattr(thesis, name)) == list(rows), name
    assert thesis.TABLE_5_5_2_MARGINS["shoulder"] == thesis.Margins(None, None)  # "unstable"
    assert thesis.TABLE_5_5_2_MARGINS["body"] == thesis.Margins(19.0, 6.0)


def test_thesis_data_is_frozen() -> None:
    with pytest.raises(TypeError):
        thesis.PLANTS["body"] = thesis.Plant(1.0, 1.0, 1.0)  # type: ignore[index]
    with pytest.raises(dataclasses.FrozenInstanceError):
        thesis.PLANTS["body"].k = 1.0  # type: ignore[misc]
    assert set(thesis.PLANTS) == set(thesis.DC_JOINTS)


def _convert(joint: str, dt_s: float) -> d2c.ThesisForm:
    m = thesis.EQ_4_7_DISCRETE[joint]
    gz = control.tf(list(m.num), np.real(np.poly(m.poles)), dt_s)
    return d2c.thesis_form(d2c.appendix_c(gz, integrator=True))


def test_elbow_model_needs_0_05_s() -> None:
    """docs/thesis-errata.md#elbow-clock: eq. 4.7-3 gives 4.7-5c only with T = 0.05 s."""
    plant = thesis.PLANTS["elbow"]
    at_005 = _convert("elbow", thesis.EQ_4_7_CONVERSION_DT_S)
    assert at_005.T3 == pytest.approx(plant.t3_s, rel=2e-3)
    assert at_005.T4 == pytest.approx(plant.t4_s, rel=2e-3)
    at_002 = _convert("elbow", thesis.SECTION_4_7_SETTINGS["elbow"].clock_s)
    assert at_002.T4 == pytest.approx(plant.t4_s * 0.02 / 0.05, rel=2e-3)
    assert at_002.k / thesis.PLANTS["elbow"].k > 30  # far from the other joints' ~16


def test_printed_identified_gains_are_f1_and_5_to_10_pct_low() -> None:
    """docs/thesis-errata.md#identified-k-1-over-t: printed k ~ F1 = k T, 4.8-10.1 % below."""
    dt = thesis.EQ_4_7_CONVERSION_DT_S
    shortfall = {}
    for joint, printed in thesis.EQ_4_7_5_CONTINUOUS.items():
        form = _convert(joint, dt)
        assert form.k == pytest.approx(printed.k_zoh, rel=1e-3)
        shortfall[joint] = 100 * (1 - printed.k_printed / (form.k * dt))
    assert shortfall == pytest.approx({"body": 4.8, "shoulder": 10.1, "elbow": 7.1}, abs=0.1)


def test_identified_gains_are_about_16_times_the_step_test_k() -> None:
    """docs/thesis-errata.md#identification-gain-16: k_zoh / k = 16.0, 16.7, 15.6."""
    ratios = {
        j: _convert(j, thesis.EQ_4_7_CONVERSION_DT_S).k / thesis.PLANTS[j].k
        for j in thesis.DC_JOINTS
    }
    assert ratios == pytest.approx({"body": 16.0, "shoulder": 16.7, "elbow": 15.6}, abs=0.05)
    assert np.mean(list(ratios.values())) == pytest.approx(thesis.IDENTIFICATION_GAIN, rel=0.02)


def test_learn_uses_the_listings_roll_divisor() -> None:
    """docs/thesis-errata.md#roll-8-066: LEARN divides by 8.06333, not the text's 8.066."""
    from controllers.trajectory.programs import wrist_codes

    roll = thesis.EQ_7_2B_2_ROLL
    text = thesis.EQ_7_2B_2_ROLL_TEXT_CODES_PER_STEP
    differ = [
        pot
        for pot in range(-1856, 2048)
        if round((pot + roll.offset_codes) / roll.codes_per_step)
        != round((pot + roll.offset_codes) / text)
    ]
    assert differ, "the two divisors never give different codes"
    for pot in differ[:5]:
        expected = round((pot + roll.offset_codes) / roll.codes_per_step)
        assert wrist_codes(0, pot)[1] == expected


def test_roll_maximum_300_is_not_enforced() -> None:
    """docs/thesis-errata.md#roll-max-300: roll codes past Table 7.2a-1's 300 are accepted."""
    from twin.mjcf.code_ranges import code_ranges

    ranges = code_ranges()
    printed_max = thesis.TABLE_7_2A_1_WRIST_CODES["roll"][2]
    assert ranges.of("roll")[1] > printed_max
    assert ranges.check("roll", printed_max + 100) is None
    assert ranges.check("roll", ranges.of("roll")[1] + 1) is not None


def test_model_constants_are_read_from_the_model_not_repeated() -> None:
    """Joint ranges, pot span, the wrist step and the reference codes live in the MJCF and
    are read through ``Arm``: no library module writes them again."""
    patterns = {
        "the wrist step": re.compile(r"radians\(0\.6\)|0\.6 \* (math|np)\.pi"),
        "the reference codes": re.compile(r"= \(100, 150\)|\[100, 150\]|\b1[05]0 \* WRIST"),
        "the DC joint ranges": re.compile(r"270\.0, 90\.0, 90\.0|radians\(135|radians\(45"),
        "the pot span": re.compile(r"(?<![\w.])20(\.0)? / \(|20 / 270|20 / 90"),
    }
    hits = []
    for path in _library_files():
        if path.parts[-2] == "thesis":
            continue
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            code = line.split("#", 1)[0]
            for what, pattern in patterns.items():
                if pattern.search(code):
                    hits.append(f"{path.relative_to(ROOT)}:{n}: {what}: {line.strip()}")
    assert hits == []


def test_arm_reads_the_model_constants() -> None:
    from twin.arm import Arm
    from twin.mjcf.code_ranges import model_codes

    arm = Arm()
    ref = arm.keyframe_angles("wrist_reference")
    lo_p, _ = arm.joint_range("pitch")
    assert arm.wrist_reference_codes() == (
        round((ref[3] - lo_p) / arm.step_angle_rad),
        round((ref[4] - arm.joint_range("roll")[0]) / arm.step_angle_rad),
    )
    codes = model_codes()
    assert codes.reference_codes == arm.wrist_reference_codes()
    for i, joint in enumerate(thesis.DC_JOINTS):
        lo, hi = arm.joint_range(joint)
        span_deg = np.degrees(hi - lo)
        assert codes.codes_per_deg[i] == pytest.approx(arm.pot_span_v * 204.8 / span_deg)
        # Table 5.4-1: 20 V over the range
        assert arm.pot_span_v / span_deg == pytest.approx(
            thesis.DEAD_SPACE[joint].kb_v_per_deg, rel=1e-12
        )

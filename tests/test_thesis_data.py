"""Tests of thesis/: the thesis's numbers written once, and the decisions that rest on them.

Each decision tested here is written in docs/thesis-errata.md or docs/decisions.md under
the anchor named in the test's docstring.
"""

from __future__ import annotations

import ast
import dataclasses
import re
import subprocess
from pathlib import Path

import control
import numpy as np
import pytest

import thesis
from identification import d2c

ROOT = Path(__file__).resolve().parents[1]
LIBRARIES = ("thesis", "twin", "identification", "controllers", "tasrobot", "models")

#: The thesis's constants that must be written in exactly one library module: the plants
#: of eqs 5.2-9..11, the gains of Table 5.5-1, the saturations of Table 5.2-2, Vd of
#: Table 5.3-1, Table 5.4-1's printed Kb, the identified gains of eqs 4.7-5, LEARN's wrist
#: conversions (eqs 7.2b-1/2) and SMOOTH's limits.
ONCE = (
    "0.02145", "0.05192", "0.02893", "0.03867", "0.01038", "0.07682",
    "0.185", "0.658", "0.956", "124.0", "70.0", "54.0",
    "12.25", "12.80", "11.75", "1.73", "2.98", "2.26", "0.07274", "0.22222",
    "2.961", "10.96", "14.90", "0.141", "0.493", "0.692",
    "10.23724", "8.06333", "1242", "1856", "11015", "8497", "7596", "3133", "1426",
    "0.02507851", "0.0419657",
)  # fmt: skip


def _library_files() -> list[Path]:
    return sorted(p for lib in LIBRARIES for p in (ROOT / lib).rglob("*.py"))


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


def test_each_plant_constant_is_written_in_one_library_module() -> None:
    """docs/thesis-notes.md#thesis-data: each constant in one module, and that is thesis/."""
    texts = {p: p.read_text(encoding="utf-8") for p in _library_files()}
    for number in ONCE:
        pattern = _literal(number)
        where = [str(p.relative_to(ROOT)) for p, t in texts.items() if pattern.search(t)]
        assert where == ["thesis/__init__.py"], f"{number} is written in {where}"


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

    A citation names its page (``thesis-errata.md#anchor`` or ``decisions.md#anchor``); the
    former page's ``thesis-notes.md#anchor`` is accepted for an id on either.
    """
    pages = {"thesis-errata": "thesis-errata.md", "decisions": "decisions.md"}
    defined = {}
    for key, name in pages.items():
        text = (ROOT / "docs" / name).read_text(encoding="utf-8")
        defined[key] = set(re.findall(r'<a id="([^"]+)"></a>', text))
        assert len(defined[key]) == len(re.findall(r'<a id="', text)), f"{name}: an id twice"
    assert not defined["thesis-errata"] & defined["decisions"], "an id on both pages"
    defined["thesis-notes"] = defined["thesis-errata"] | defined["decisions"]
    cited = re.compile(r"(thesis-notes|thesis-errata|decisions)\.md#([A-Za-z0-9_-]+)")
    missing = []
    for path in _project_files():
        if path.suffix not in (".py", ".md", ".ipynb", ".xml", ".session"):
            continue
        for page, anchor in cited.findall(path.read_text(encoding="utf-8", errors="replace")):
            if anchor not in defined[page] | {"anchor"}:  # "anchor": how to cite
                missing.append(f"{path.relative_to(ROOT)}: {page}.md#{anchor}")
    assert missing == []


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
                assert name.split(".")[0] in ("__future__", "dataclasses", "types"), name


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
    """docs/thesis-notes.md#elbow-clock: eq. 4.7-3 gives 4.7-5c only with T = 0.05 s."""
    plant = thesis.PLANTS["elbow"]
    at_005 = _convert("elbow", thesis.EQ_4_7_CONVERSION_DT_S)
    assert at_005.T3 == pytest.approx(plant.t3_s, rel=2e-3)
    assert at_005.T4 == pytest.approx(plant.t4_s, rel=2e-3)
    at_002 = _convert("elbow", thesis.SECTION_4_7_SETTINGS["elbow"].clock_s)
    assert at_002.T4 == pytest.approx(plant.t4_s * 0.02 / 0.05, rel=2e-3)
    assert at_002.k / thesis.PLANTS["elbow"].k > 30  # far from the other joints' ~16


def test_printed_identified_gains_are_f1_and_5_to_10_pct_low() -> None:
    """docs/thesis-notes.md#identified-k-1-over-t: printed k ~ F1 = k T, 4.8-10.1 % below."""
    dt = thesis.EQ_4_7_CONVERSION_DT_S
    shortfall = {}
    for joint, printed in thesis.EQ_4_7_5_CONTINUOUS.items():
        form = _convert(joint, dt)
        assert form.k == pytest.approx(printed.k_zoh, rel=1e-3)
        shortfall[joint] = 100 * (1 - printed.k_printed / (form.k * dt))
    assert shortfall == pytest.approx({"body": 4.8, "shoulder": 10.1, "elbow": 7.1}, abs=0.1)


def test_identified_gains_are_about_16_times_the_step_test_k() -> None:
    """docs/thesis-notes.md#identification-gain-16: k_zoh / k = 16.0, 16.7, 15.6."""
    ratios = {
        j: _convert(j, thesis.EQ_4_7_CONVERSION_DT_S).k / thesis.PLANTS[j].k
        for j in thesis.DC_JOINTS
    }
    assert ratios == pytest.approx({"body": 16.0, "shoulder": 16.7, "elbow": 15.6}, abs=0.05)
    assert np.mean(list(ratios.values())) == pytest.approx(thesis.IDENTIFICATION_GAIN, rel=0.02)


def test_learn_uses_the_listings_roll_divisor() -> None:
    """docs/thesis-notes.md#roll-8-066: LEARN divides by 8.06333, not the text's 8.066."""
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
    """docs/thesis-notes.md#roll-max-300: roll codes past Table 7.2a-1's 300 are accepted."""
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

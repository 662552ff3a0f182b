"""The coverage topic: the study's runs read (none re-run when the file has them all),
summarised per plant and joint, and the claims over every run."""

import json

import pytest

from identification.coverage import KEYS, PLANTS, STUDY_ROTATIONS, rotations


def _run(plant, rotation, held=True, error=0.01, off=(), unwarned=()):
    keys = dict.fromkeys(KEYS)
    return {
        "plant": plant,
        "rotation": rotation,
        "joint": PLANTS[plant][1].joint,
        "blackbox_holds": {k: False for k in keys},
        "blackbox_halfwidth": {k: 0.001 for k in keys},
        "greybox_holds": {k: held if k == "T3_times_T4" else True for k in keys},
        "greybox_halfwidth": {k: 0.02 for k in keys},
        "greybox_noise_only_holds": {k: True for k in keys},
        "greybox_noise_only_halfwidth": {k: 0.01 for k in keys},
        "greybox_error": {k: error for k in keys},
        "greybox_flagged": False,
        "blackbox_off": list(off),
        "blackbox_off_unwarned": list(unwarned),
    }


def test_the_topic_summarises_a_complete_study_without_running_it(tmp_path):
    from tasrobot import measure_coverage

    runs = [_run(p, r) for p in range(len(PLANTS)) for r in rotations(STUDY_ROTATIONS)]
    runs[0] = _run(0, 1, held=False, error=-0.08, off=["k"], unwarned=["k"])
    out = tmp_path / "runs.jsonl"
    out.write_text("".join(json.dumps(r) + "\n" for r in runs))
    per_plant, total = measure_coverage.measure(out)
    assert len(out.read_text().splitlines()) == len(runs)  # nothing run, nothing added
    assert [row[:3] for row in per_plant.rows] == [
        [name, ch.joint, STUDY_ROTATIONS] for name, ch in PLANTS
    ]
    first = dict(zip(per_plant.columns, per_plant.rows[0], strict=True))
    assert first["grey-box interval holds T3·T4 (%)"] == 90.0
    assert first["grey-box interval holds k (%)"] == 100.0
    assert first["grey-box worst error k (%)"] == 8.0
    assert first["of them unwarned"] == 1
    cases = len(runs) * len(KEYS)
    assert total.rows == [
        [len(runs), pytest.approx(100 * (cases - 1) / cases, abs=0.005), 8.0, 1, 1]
    ]

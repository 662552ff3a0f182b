"""The ``structures`` measurement topic: its row read against records of a known plant."""

import numpy as np
import pytest

from tasrobot import measure_structures


def _quantised_records(rotations, n=1200):
    """SYSID1's PRBS (rotated) through the body's ZOH-sampled linear model at 10 ms, from
    rest, the output rounded to whole codes: OE(3,3,1) is the truth, the rounding the
    only noise (variance 1/12)."""
    from conftest import BODY_PARAMS

    from identification import prbs, refinement, validate, workflow

    lin = workflow.linearised_model(BODY_PARAMS)
    truth = refinement.zoh_integrator_model(lin.k, lin.T3, lin.T4, measure_structures.CLOCK_S)
    out = []
    for r in rotations:
        x = prbs.prbs_codes(0.5, 4095, r)[:n].astype(float)
        out.append((x, np.round(validate.simulate(truth, x, initial="zero"))))
    return out


def test_on_a_known_plant_the_row_counts_the_true_structure_and_no_drift():
    codes = _quantised_records((0, 2048))
    row = measure_structures.joint_row("body", codes, measure_structures.CLOCK_S, False)
    cells = dict(zip(measure_structures.COLUMNS, row, strict=True))
    assert cells["rotations"] == 2 and cells["OE(3,3,1) chosen"] == 2
    assert cells["three poles chosen"] == 2
    assert cells["least b1/σ(b1)"] > 2  # the first numerator term is significant
    assert cells["least MDL(3,3,2) − MDL(3,3,1)"] > 0
    # no load between the records: the simulation's error is the rounding's, as in the fit
    assert cells["largest simulation mean square / estimation loss"] == pytest.approx(1, abs=0.3)


def test_the_section_has_a_row_per_joint_the_shoulder_alone_with_the_offset(monkeypatch):
    seen = []

    def row(joint, codes, dt, offset):
        seen.append((joint, codes, dt, offset))
        return [joint, offset, *range(len(measure_structures.COLUMNS) - 2)]

    monkeypatch.setattr(measure_structures, "joint_row", row)
    (section,) = measure_structures.measure(records=lambda joint: [joint])
    assert [r[0] for r in section.rows] == ["body", "shoulder", "elbow"]
    assert [s[3] for s in seen] == [False, True, False]
    assert all(s[1] == [s[0]] and s[2] == measure_structures.CLOCK_S for s in seen)
    assert section.columns == measure_structures.COLUMNS

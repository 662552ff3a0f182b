"""What an identification tells its user beside the figures (thesis §4.7, §5.2)."""

from types import SimpleNamespace

import pytest

from identification import findings, workflow
from identification.uncertainty import Interval

#: The keys of the ``gain`` block of ``identify --json``, in order.
GAIN_KEYS = [
    "k_identified",
    "k_linearised",
    "identified_over_linearised",
    "prbs_drive_v",
    "prbs_saturation_v",
    "prbs_drive_clipped",
    "prbs_armature_v",
    "prbs_friction_v",
]
STEP_KEYS = [
    "step_test_k",
    "step_test_q_v",
    "gid_times_step_k",
    "identified_over_gid_step_k",
    "step_friction_v",
]


def _result(k=2.0, step_test_k=None, saturation=None, t3=0.02, t4=0.05):
    """A stand-in result with what the findings read: linear k 4, G_id 16, V1 0.5 V."""
    lin = SimpleNamespace(k=4.0, identification_gain=16.0, motor_k=0.25, T3=0.02, T4=0.04)
    params = {} if saturation is None else {"saturation_v": saturation}
    return SimpleNamespace(
        joint="body",
        linearised=lin,
        form=SimpleNamespace(k=k, T3=t3, T4=t4),
        settings=SimpleNamespace(level_v=0.5),
        record=SimpleNamespace(twin_parameters=params),
        step_test_k=step_test_k,
        thesis={"T3": 0.025, "T4": None},
    )


def test_gain_comparison_without_and_with_the_step_test():
    g = findings.gain_comparison(_result())
    assert list(g.to_dict()) == GAIN_KEYS
    assert g.prbs_drive_v == 8.0 and g.prbs_armature_v == 8.0 and not g.prbs_drive_clipped
    # half the linear gain at 8 V of drive: the friction took 4 V of it
    assert g.identified_over_linearised == 0.5 and g.prbs_friction_v == pytest.approx(4.0)
    from lab.characterise import THESIS_STEP_VOLTAGE

    g = findings.gain_comparison(_result(step_test_k=0.2))
    assert list(g.to_dict()) == GAIN_KEYS + STEP_KEYS
    q = THESIS_STEP_VOLTAGE["body"]
    assert g.step_test_q_v == q and g.gid_times_step_k == pytest.approx(3.2)
    assert g.identified_over_gid_step_k == pytest.approx(2.0 / 3.2)
    assert g.step_friction_v == pytest.approx(q * (1 - 0.2 / 0.25))
    assert "The step test drives with Q" in findings.dead_space_note(_result(step_test_k=0.2))


def test_a_saturation_below_the_drive_clips_it():
    g = findings.gain_comparison(_result(saturation=[-6.0, 4.0]))
    assert g.prbs_drive_clipped and g.prbs_armature_v == pytest.approx(5.0)
    assert g.prbs_saturation_v == [6.0, 4.0]
    assert g.prbs_friction_v == pytest.approx(5.0 - 8.0 * 0.5)


def test_time_constant_errors():
    e = findings.time_constant_errors(_result())
    assert e.T3_vs_twin == pytest.approx(0.0) and e.T4_vs_twin == pytest.approx(0.25)
    assert e.T3_vs_thesis == pytest.approx(0.02 / 0.025 - 1) and e.T4_vs_thesis is None
    assert list(e.to_dict()) == ["T3_vs_twin", "T4_vs_twin", "T3_vs_thesis", "T4_vs_thesis"]
    assert findings.time_constant_errors(_result(t3=None, t4=None)).T3_vs_twin is None


def test_warnings_name_a_stopped_record_and_a_clipped_drive():
    r = _result(saturation=[4.0, 4.0])
    r.assessment = None
    r.greybox = None
    r.fresh_validation = None
    r.record.stopped_by_limit = True
    r.record.samples, r.record.requested_samples = 300, 4095
    got = findings.warnings(r)
    assert got[0] == "the reported model has no real T3, T4: no intervals"
    assert "stopped the record at 300 of 4095 samples" in got[1]
    assert "clipped by the amplifier" in got[2] and len(got) == 3
    r.record.stopped_by_limit = False
    r.record.twin_parameters = {}
    r.fresh_validation = SimpleNamespace(fit_percent=80.0)
    r.validation = SimpleNamespace(fit_percent=90.0)
    assert findings.warnings(r)[1:] == [
        "the model fits the fresh record 80.0 % against 90.0 % on its own: it does not generalise"
    ]
    r.fresh_validation = SimpleNamespace(fit_percent=86.0)
    assert len(findings.warnings(r)) == 1


def test_a_drive_clipped_by_the_amplifier_is_reported_not_blamed_on_friction(
    linear_record, body_params
):
    """G_id·V1 = 8 V against a 4 V saturation: the armature sees half the DAC's drive, the
    identified gain halves, and the note says so instead of calling it dead-space."""
    clipped = dict(body_params, saturation_v=[4.0, 4.0])
    res = workflow.analyse_record(linear_record(4095, clipped, drive=0.5), step_test=False)
    g = res.gain_comparison()
    assert g.prbs_drive_clipped and g.prbs_armature_v == pytest.approx(4.0)
    assert g.identified_over_linearised == pytest.approx(0.5, rel=0.01)
    assert abs(g.prbs_friction_v) < 0.05
    note = res.dead_space_note()
    assert "Warning" in note and "0.25 V keeps it linear" in note
    unclipped = linear_record(4095, body_params, drive=0.5)
    unclipped = workflow.analyse_record(unclipped, step_test=False)
    assert not unclipped.gain_comparison().prbs_drive_clipped
    assert "Warning" not in unclipped.dead_space_note()


def test_a_black_box_value_outside_the_grey_box_interval_is_named_unreliable():
    """k −34 % from the grey-box's and outside its interval is warned; T3 +1 % inside a
    wide interval and T4 +1.5 % just outside a narrow one (under 2 %) are not."""

    def iv(v, half):
        return Interval(v, half / 1.96, (v * (1 - half), v * (1 + half)))

    uncertainty = SimpleNamespace(k=iv(3.0, 0.01), T3=iv(0.02, 0.05), T4=iv(0.06, 0.001))
    gb = SimpleNamespace(linear_uncertainty=uncertainty)
    form = SimpleNamespace(k=3.0 * 0.66, T3=0.02 * 1.01, T4=0.06 * 1.015)
    got = findings.blackbox_against_greybox(SimpleNamespace(greybox=gb, form=form))
    assert [n for n, _ in got] == ["k"] and got[0][1] == pytest.approx(-0.34)
    none = SimpleNamespace(greybox=None, form=form)
    assert findings.blackbox_against_greybox(none) == []

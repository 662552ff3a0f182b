"""What an identification tells its user beside the figures (thesis §4.7, §5.2)."""

from types import SimpleNamespace

import numpy as np
import pytest

from identification import findings, second_order, workflow
from identification.second_order import SecondOrder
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


def _iv(v, half):
    return Interval(v, v * half / 1.96, (v * (1 - half), v * (1 + half)))


def _form(model, k, t3, t4, half=0.01, t_half=None):
    """A real-pole second-order form with intervals of relative half-width ``half``."""
    th = half if t_half is None else t_half
    ivs = {"k": _iv(k, half), "T3_plus_T4": _iv(t3 + t4, half), "T3_times_T4": _iv(t3 * t4, half)}
    ivs.update(T3=_iv(t3, th), T4=_iv(t4, th))
    return SecondOrder(model, k, t3 + t4, t3 * t4, False, t3, t4, None, None, ivs)


def _grey(coulomb_v=0.5):
    """A stand-in grey-box: no tight spot, a Coulomb level of ``coulomb_v`` (V)."""
    iv = Interval(coulomb_v, 0.01 * coulomb_v, (0.98 * coulomb_v, 1.02 * coulomb_v))
    return SimpleNamespace(tight_spot=None, parameters={"coulomb_v": iv})


def _warn_result(white=True, saturation=None, **forms):
    r = _result(saturation=saturation)
    residuals = SimpleNamespace(autocorrelation_ok=white, cross_correlation_ok=white)
    r.assessment = SimpleNamespace(
        residuals=residuals,
        complex_better=False,
        uncertainty=SimpleNamespace(log_t_correlation=0.1),
    )
    r.second_order = {"blackbox": _form("black-box", 2.0, 0.02, 0.05), **forms}
    r.greybox = _grey() if "greybox" in forms else None
    r.fresh_validation = None
    r.model_parameters = None
    r.record.stopped_by_limit = False
    r.record.samples = r.record.requested_samples = 4095
    return r


@pytest.fixture
def grey_white(monkeypatch):
    """The grey-box's residual tests pass (they are tested on records below)."""
    monkeypatch.setattr(findings, "greybox_residuals", lambda r: True)


def _models_named(ws):
    return all(("black-box" in w) or ("grey-box" in w) for w in ws) and len(set(ws)) == len(ws)


def test_a_clean_result_gives_no_warning(grey_white):
    assert findings.warnings(_warn_result()) == []
    assert findings.warnings(_warn_result(greybox=_form("grey-box", 2.0, 0.02, 0.05))) == []


def test_a_stopped_record_and_a_clipped_drive_each_warn_once(grey_white):
    r = _warn_result(saturation=[4.0, 4.0])
    r.record.stopped_by_limit = True
    r.record.samples = 300
    got = findings.warnings(r)
    assert "stopped the record at 300 of 4095 samples" in got[0] and "black-box k" in got[0]
    assert got[1].startswith("black-box k low from the clipped PRBS drive") and len(got) == 2
    assert "grey-box" not in got[1]  # no grey-box ran: it is not mentioned
    assert _models_named(got)


def test_coloured_black_box_residuals_warn_and_point_to_a_grey_box_only_when_one_ran(grey_white):
    got = findings.warnings(_warn_result(white=False))
    assert len(got) == 1 and got[0].startswith("black-box k, T3, T4, T3+T4, T3*T4 may carry")
    assert "run --method both" in got[0] and "see the grey-box" not in got[0]
    both = findings.warnings(_warn_result(white=False, greybox=_form("grey-box", 2.0, 0.02, 0.05)))
    assert "the grey-box's intervals hold them" in both[0] and len(both) == 1


def test_a_black_box_figure_outside_the_grey_box_interval_is_named_unreliable(grey_white):
    gb = _form("grey-box", 3.0, 0.02, 0.05)
    got = findings.warnings(_warn_result(white=False, greybox=gb))
    assert len(got) == 1 and got[0].startswith("black-box k unreliable: k -33 %")
    assert "its residuals fail the whiteness and input-residual test" in got[0]
    assert findings.blackbox_against_greybox(_warn_result(greybox=gb)) == [
        ("k", pytest.approx(2.0 / 3.0 - 1))
    ]
    inside = _form("grey-box", 2.0 * 1.005, 0.02, 0.05)
    assert findings.blackbox_against_greybox(_warn_result(greybox=inside)) == []
    # the reason is the grey-box's finding: its Coulomb level against the 8 V drive
    assert (
        "(the black-box's class has no dry friction, the grey-box's Coulomb level is 0.5 V)"
        in got[0]
    )
    r = _warn_result(greybox=gb)
    r.greybox = _grey(0.01 * 8.0 * 0.9)  # below 1 % of the drive: no friction to blame
    got = findings.warnings(r)
    assert "(the black-box's class misses part of this plant)" in got[0], got


def test_an_unresolved_split_gives_the_sum_and_product_without_vouching(grey_white):
    r = _warn_result()
    r.second_order["blackbox"] = _form("black-box", 2.0, 0.03, 0.035, t_half=0.3)
    got = findings.warnings(r)
    assert len(got) == 1 and got[0].startswith("black-box T3, T4 not separately identifiable")
    assert "T3+T4 = 0.065 s [0.06435, 0.06565]" in got[0] and "trust" not in got[0]
    # when the grey-box shows the sum is off, the split warning does not repeat it
    r.second_order["greybox"] = _form("grey-box", 2.0, 0.04, 0.05)
    r.greybox = _grey()
    got = findings.warnings(r)
    assert [w.split(":")[0] for w in got] == ["black-box T3, T4, T3+T4, T3*T4 unreliable"]


def test_a_complex_grey_box_pair_is_warned_with_its_sum_and_product(grey_white):
    cov = np.diag([1e-4, 1e-8, 1e-12])
    pair = second_order.from_covariance("grey-box", 2.0, 0.072, 0.00139, [(cov, 100)])
    assert pair.complex_poles
    got = [w for w in findings.warnings(_warn_result(greybox=pair)) if w.startswith("grey-box")]
    assert len(got) == 1 and got[0].startswith("grey-box poles a complex pair: wn = 26.82")
    assert "T3+T4 = 0.072 s" in got[0] and "T3*T4 = 0.00139 s^2" in got[0]
    real = second_order.from_covariance("grey-box", 2.0, 0.072, 0.00126, [(cov, 100)])
    assert not any("complex" in w for w in findings.warnings(_warn_result(greybox=real)))


def _fits(sim, pred):
    return SimpleNamespace(simulation=sim, prediction=pred)


def test_fresh_data_warnings_fire_on_a_fall_beyond_the_margin_and_on_another_plant(grey_white):
    from identification.fresh_validation import GENERALISATION_MARGIN

    r = _warn_result()
    fresh = SimpleNamespace(
        horizon=10, same_plant=True, fresh_plant="a.xml", estimation_plant="a.xml",
        blackbox_fresh=_fits(30.0, 97.0), blackbox_own=_fits(95.0, 99.0),
        greybox_fresh=None, greybox_own=None,
    )  # fmt: skip
    r.fresh_validation = fresh
    assert findings.warnings(r) == []  # a low simulation fit alone is no verdict
    fresh.blackbox_fresh = _fits(30.0, 99.0 - GENERALISATION_MARGIN + 0.1)
    assert findings.warnings(r) == []  # inside the margin
    low = 99.0 - GENERALISATION_MARGIN - 0.1
    fresh.blackbox_fresh = _fits(30.0, low)
    got = findings.warnings(r)
    assert len(got) == 1 and got[0].startswith(f"black-box 10-step prediction fit {low:.1f} %")
    fresh.blackbox_fresh, fresh.same_plant, fresh.fresh_plant = _fits(30, 97), False, "b.xml"
    got = findings.warnings(r)
    assert len(got) == 1 and "record of another plant (b.xml)" in got[0]


def test_a_model_that_is_not_the_records_plant_is_named(grey_white, tmp_path):
    a, b = tmp_path / "a.xml", tmp_path / "b.xml"
    a.write_text("<mujoco/>")
    b.write_text("<mujoco><option/></mujoco>")
    r = _warn_result(greybox=_form("grey-box", 2.0, 0.02, 0.05))
    r.record.twin_parameters = {"model_path": str(a)}
    r.model_parameters = {"model_path": str(a)}
    assert findings.warnings(r) == []
    r.model_parameters = {"model_path": str(b)}
    got = findings.warnings(r)
    assert len(got) == 1 and got[0].startswith(f"--model {b} is not the plant the record names")
    assert "grey-box fixed R, K, N" in got[0]


def test_the_grey_box_residual_test_passes_the_plant_and_fails_a_wrong_gain(linear_record):
    rec = linear_record(1200)
    lin = workflow.linearised_model(rec.twin_parameters)
    x = rec.input_codes.astype(float)
    from identification import refinement, validate

    def with_gain(scale):
        m = refinement.zoh_integrator_model(lin.k * scale, lin.T3, lin.T4, 0.05)
        sim = validate.simulate(m, x, initial="zero")
        gb = SimpleNamespace(simulated=sim + rec.output_codes[0])
        return SimpleNamespace(greybox=gb, record=rec)

    assert findings.greybox_residuals(with_gain(1.0))
    assert not findings.greybox_residuals(with_gain(0.9))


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


# --- the warnings on real plant records: each fires where it is true, silent where not ---


@pytest.fixture(scope="module")
def body_records(tmp_path_factory):
    """Short SYSID2 records of the body (400 samples at the thesis's settings): two PRBS
    rotations on the committed MJCF and one on a copy whose gear is × 1.3."""
    from identification.experiment import run_experiment, thesis_settings
    from twin.modelling.altered import PlantChanges, write_altered_model
    from twin.system import Twin

    s = thesis_settings("body", samples=400)
    other = write_altered_model(
        PlantChanges(joint="body", gear=1.3), tmp_path_factory.mktemp("p") / "g.xml"
    )
    return {
        "own": run_experiment(Twin(), s),
        "fresh": run_experiment(Twin(), thesis_settings("body", samples=400, rotation=2049)),
        "other": run_experiment(Twin(model_path=str(other)), s),
    }


def _warned(record, **kw):
    res = workflow.analyse_record(record, step_test=False, **kw)
    return findings.warnings(res)


def test_on_real_records_another_plants_fresh_record_is_flagged_and_the_same_plants_is_not(
    body_records,
):
    """The committed body's black-box validated on its own plant's fresh record: no
    fresh-data warning; on the record of the body with another gear: flagged, naming both
    plants."""
    same = _warned(body_records["own"], validation_record=body_records["fresh"])
    assert not any("fresh" in w for w in same), same
    other = _warned(body_records["own"], validation_record=body_records["other"])
    flagged = [w for w in other if "record of another plant" in w]
    assert len(flagged) == 1 and "black-box fresh-data fits" in flagged[0], other


@pytest.mark.slow
def test_on_real_records_a_clipped_drive_warns_that_k_is_low_and_a_linear_one_does_not(
    body_records,
):
    """At 1.5 V (G_id × 1.5 V beyond the saturation) the warning names the black-box k
    low, and the identified k is indeed low against the linear model; at the thesis's
    0.5 V the drive is linear and nothing says so."""
    from identification.experiment import run_experiment, thesis_settings
    from twin.system import Twin

    record = run_experiment(Twin(), thesis_settings("body", samples=400, level_v=1.5))
    clipped = workflow.analyse_record(record, step_test=False)
    ws = findings.warnings(clipped)
    assert any(w.startswith("black-box k low from the clipped PRBS drive") for w in ws), ws
    assert clipped.form.k < 0.9 * clipped.linearised.k
    assert not any("clipped" in w for w in _warned(body_records["own"]))


@pytest.mark.slow
def test_at_the_thesiss_settings_the_committed_shoulders_warnings_are_all_true():
    """The committed MJCF's shoulder at the thesis's settings, both methods, validated on
    a fresh PRBS rotation of the same plant: the grey-box's poles real and its k, T3+T4,
    T3·T4 within 2 % of the truth at the record's pose; every black-box figure a warning
    names is more than 2 % off that truth; no "does not generalise"."""
    from identification.coverage import KEYS, named_figures, truth_of
    from identification.experiment import thesis_settings
    from twin.system import Twin

    s = thesis_settings("shoulder")
    r = workflow.identify_joint(
        Twin(), "shoulder", settings=s, step_test=False, method="both",
        validation_rotation=s.rotation + 2048,
    )  # fmt: skip
    truth = truth_of(None, "shoulder", r.record.twin_parameters["joint_angles_rad"])
    ws = findings.warnings(r)
    gb, bb = r.second_order["greybox"], r.second_order["blackbox"]
    assert not gb.complex_poles
    assert all(abs(getattr(gb, k) / truth[k] - 1) < 0.02 for k in KEYS), (gb, truth)
    named = named_figures(ws) & set(KEYS)
    assert all(abs(getattr(bb, k) / truth[k] - 1) > 0.02 for k in named), (named, bb, truth)
    assert not any("does not generalise" in w for w in ws), ws


# --- the tight-spot, complex-pair, split and model-class warnings on altered plants ---


def _plant(tmp, name, joint, samples, rotation=None, **changes):
    """A SYSID2 record of ``joint`` (thesis settings, ``samples``) on the committed MJCF or
    an altered copy, its plant's path and the truth at the record's pose."""
    from identification.coverage import truth_of
    from identification.experiment import run_experiment, thesis_settings
    from twin.modelling.altered import PlantChanges, write_altered_model
    from twin.system import Twin

    path = None
    if changes:
        path = str(write_altered_model(PlantChanges(joint=joint, **changes), tmp / name))
    s = thesis_settings(joint, samples=samples, rotation=rotation)
    rec = run_experiment(Twin(model_path=path) if path else Twin(), s)
    return rec, truth_of(path, joint, rec.twin_parameters["joint_angles_rad"])


@pytest.fixture(scope="module")
def altered(tmp_path_factory):
    """Short records (thesis settings) of three plants and their truths: the frictionless
    body (poles 3:1 apart), the frictionless shoulder (poles close) and the committed
    shoulder (dry friction), each analysed by the black-box."""
    tmp = tmp_path_factory.mktemp("altered")
    out = {
        "body_nf": _plant(tmp, "b.xml", "body", 400, friction=False),
        "shoulder_nf": _plant(tmp, "s.xml", "shoulder", 400, friction=False),
        "shoulder": _plant(tmp, "c.xml", "shoulder", 400),
    }
    return {k: (workflow.analyse_record(rec, step_test=False), t) for k, (rec, t) in out.items()}


def _holds(so, key, truth):
    lo, hi = so.interval(key).ci95
    return lo <= truth[key] <= hi


def test_on_real_records_the_split_warning_fires_where_only_the_sum_and_product_are_known(
    altered,
):
    """The frictionless shoulder's poles are close: the black-box's T3, T4 are tied and the
    split warning gives T3+T4 and T3·T4 with intervals, which hold the truth. The
    frictionless body's poles are far apart: no split warning, and T3 and T4 each have
    an interval that holds the truth, the two apart."""
    res, truth = altered["shoulder_nf"]
    split = [w for w in findings.warnings(res) if "not separately identifiable" in w]
    bb = res.second_order["blackbox"]
    assert len(split) == 1 and split[0].startswith("black-box T3, T4"), split
    assert _holds(bb, "T3_plus_T4", truth) and _holds(bb, "T3_times_T4", truth), (bb, truth)
    res, truth = altered["body_nf"]
    assert not any("separately" in w for w in findings.warnings(res))
    bb = res.second_order["blackbox"]
    assert _holds(bb, "T3", truth) and _holds(bb, "T4", truth), (bb, truth)
    assert bb.interval("T3").ci95[1] < bb.interval("T4").ci95[0]


def test_on_real_records_the_model_class_warning_fires_where_the_black_box_is_biased(altered):
    """The committed shoulder's dry friction is outside the black-box's class: its residuals
    fail, the warning says its intervals miss a bias, and the truth's k lies outside the
    black-box's interval. On the frictionless body the class is the plant: no warning, and
    every black-box interval holds the truth."""
    res, truth = altered["shoulder"]
    ws = [w for w in findings.warnings(res) if "its class misses part of the plant" in w]
    assert len(ws) == 1 and ws[0].startswith("black-box k, T3, T4, T3+T4, T3*T4 may carry")
    assert not _holds(res.second_order["blackbox"], "k", truth)
    res, truth = altered["body_nf"]
    assert findings.warnings(res) == []
    bb = res.second_order["blackbox"]
    assert all(_holds(bb, k, truth) for k in ("k", "T3", "T4", "T3_plus_T4", "T3_times_T4"))
    assert not res.assessment.complex_better  # the truth's poles are real


def test_on_a_real_record_a_complex_pair_is_warned_where_the_plants_poles_are_complex(
    tmp_path,
):
    """The frictionless shoulder with its inductance × 3 has complex poles (its truth has
    no T3, T4): the grey-box warns of a complex pair, whose T3+T4 and T3·T4 intervals hold
    the truth; the black-box's class (real poles) is said to prefer complex poles, and its
    figures the grey-box excludes are blamed on its real poles, not on a dry friction the
    plant does not have. (Silent where the poles are real: test_greybox.py's body fit.)"""
    rec, truth = _plant(tmp_path, "l.xml", "shoulder", 200, inductance=3.0, friction=False)
    assert truth["T3"] is None
    res = workflow.analyse_record(rec, step_test=False, method="both")
    ws = findings.warnings(res)
    pair = [w for w in ws if w.startswith("grey-box poles a complex pair")]
    gb = res.second_order["greybox"]
    assert len(pair) == 1 and gb.complex_poles, ws
    assert _holds(gb, "T3_plus_T4", truth) and _holds(gb, "T3_times_T4", truth), (gb, truth)
    assert res.assessment.complex_better and any("artefact of the model class" in w for w in ws)
    unreliable = [w for w in ws if "unreliable" in w]
    assert all("real poles only" in w and "dry friction" not in w for w in unreliable), ws


def _raised(levels, base, peak):
    return levels > base + 0.1 * (peak - base)


def test_on_real_records_the_tight_spot_share_is_the_twins(monkeypatch):
    """What the tight-spot warning rests on, measured on the twin: the share of a record's
    samples where the static friction is raised, from its pot codes
    (:func:`greybox.tight_spot`), against the twin's own static level along the traced
    joint angle. The committed shoulder's rotation 198 drifts into the spot at once (the
    warning's share), rotation 1 drifts away from it (no warning)."""
    from identification.experiment import run_experiment_with_motion, thesis_settings
    from identification.greybox import TIGHT_SPOT_SHARE, tight_spot
    from twin.modelling.joint_parameters import JointParameters
    from twin.system import Twin

    for rotation, enters in ((198, True), (1, False)):
        twin = Twin()
        s = thesis_settings("shoulder", samples=200, rotation=rotation)
        rec, motion = run_experiment_with_motion(twin, s, None, 1 / s.clock_s)
        p = JointParameters.from_dict(rec.twin_parameters)
        ts = tight_spot(rec, p)
        q = motion.qpos[: rec.samples, int(twin.arm.model.joint("shoulder").qposadr[0])]
        levels = np.array([twin.arm.static_friction_v(1, float(a)) for a in q])  # V
        truth = float(np.mean(_raised(levels, p.static_v, p.static_profile[3])))
        assert ts.entered is enters and (truth > TIGHT_SPOT_SHARE) is enters, (ts, truth)
        assert ts.share == pytest.approx(truth, abs=0.03)


@pytest.mark.slow
def test_on_a_real_record_the_tight_spot_warning_fires_where_the_record_enters_it():
    """The committed shoulder's rotation 198 enters the tight spot at once: with the
    grey-box fitted, the warning names the grey-box figures and the share the twin's
    trace measures (the test above). (Silent where the record stays clear:
    test_greybox.py's body fit.)"""
    from identification.experiment import thesis_settings
    from twin.system import Twin

    s = thesis_settings("shoulder", samples=200, rotation=198)
    res = workflow.identify_joint(Twin(), "shoulder", settings=s, step_test=False, method="both")
    ws = [w for w in findings.warnings(res) if "tight spot" in w]
    share = res.greybox.tight_spot.share
    assert len(ws) == 1 and ws[0].startswith("grey-box k, T3+T4, T3*T4 rest on the MJCF's")
    assert f"{100 * share:.0f} % of its samples" in ws[0] and share > 0.3

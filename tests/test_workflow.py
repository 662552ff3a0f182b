"""The §4.7 programme for one joint (thesis ch. 4): linear model, thesis reference, on-twin run.

The steps are tested in their modules' files (test_estimation, test_findings, test_result,
test_figures, test_saved, test_fresh_validation); here the entry points.

The on-twin run uses a reduced record; the full three-joint run with the thesis's settings
is :func:`tasrobot.bench.identification.identification_bench`.
"""

import json

import control
import numpy as np
import pytest

import thesis
from identification import workflow


def _independent(p):
    """Same plant built block by block with python-control (Fig. 4.1-3)."""
    n, kt = p["gear"], p["motor_constant_nm_per_a"]
    elec = control.tf([1.0], [p["inductance_h"], p["resistance_ohm"]])
    mech = control.tf([1.0], [p["inertia_kg_m2"], p["damping_nms_per_rad"]])
    speed = control.feedback(elec * n * kt * mech, n * kt)
    return p["identification_gain"] * p["pot_v_per_rad"] * speed * control.tf([1.0], [1.0, 0.0])


def test_linearised_model_matches_block_diagram(body_params):
    lin = workflow.linearised_model(body_params)
    ref = _independent(body_params)
    w = np.logspace(-1, 3, 30)
    assert np.allclose(lin.tf(1j * w), ref(1j * w), rtol=1e-9)
    # k = lim s·G(s)
    assert lin.k == pytest.approx(np.real((ref * control.tf([1.0, 0.0], [1.0]))(1e-9)), rel=1e-6)
    poles = np.sort(np.real(control.poles(ref)))[:2]
    assert sorted([lin.T3, lin.T4]) == pytest.approx(sorted(-1 / poles), rel=1e-9)
    assert lin.motor_k == pytest.approx(lin.k / 16.0)


def test_linearised_model_with_complex_poles(body_params):
    p = dict(body_params, inertia_kg_m2=0.6, damping_nms_per_rad=0.1, inductance_h=2.0)
    lin = workflow.linearised_model(p)
    assert lin.T3 is None and lin.T4 is None
    d = lin.to_dict()
    assert d["wn"] > 0 and 0 < d["zeta"] < 1


@pytest.mark.parametrize(
    "joint, t3, t4, k",
    [(j, c.t3_s, c.t4_s, c.k_zoh) for j, c in thesis.EQ_4_7_5_CONTINUOUS.items()],
)
def test_thesis_reference(joint, t3, t4, k):
    ref = workflow.thesis_reference(joint)
    assert ref["T3"] == pytest.approx(t3, rel=5e-3)
    assert ref["T4"] == pytest.approx(t4, rel=5e-3)
    assert ref["k"] == pytest.approx(k, rel=1e-3)
    assert "thesis eq. 4.7-" in ref["source"]


@pytest.fixture(scope="module")
def result():
    from identification.experiment import thesis_settings
    from twin.system import Twin

    settings = thesis_settings("body", samples=500, settle_s=1.0)
    seen = []
    res = workflow.identify_joint(
        Twin(), "body", settings=settings, progress=lambda d, n: seen.append((d, n))
    )
    res.seen = seen
    return res


def test_identify_joint_on_twin(result):
    d = result.to_dict()
    keys = ("joint", "dt", "samples", "fit_percent", "discrete", "continuous", "twin_linearised")
    for key in keys:
        assert key in d
    assert set(d["discrete"]) >= {"num", "den"}
    assert set(d["continuous"]) == {"num", "den", "k", "T3", "T4", "b1", "b2"}
    assert set(d["twin_linearised"]) >= {"k", "T3", "T4"}
    json.dumps(d)
    assert d["joint"] == "body" and d["samples"] == 500 and d["dt"] == pytest.approx(0.05)
    assert d["fit_percent"] > 70.0
    assert d["fit_percent_arx_oe"] >= d["fit_percent_rls"] - 1e-9
    assert result.form.T3 > 0 and result.form.T4 >= result.form.T3
    assert 0.3 < result.form.k / result.linearised.k < 1.2
    assert result.seen[-1] == (503, 503)
    # The continuous model, sampled again, is the discrete one with its pole next to 1
    # made exactly 1 (the integrator option of the conversion).
    from identification.d2c import snap_integrator

    back = control.sample_system(result.continuous, result.dt, "zoh")
    num, den = result.discrete.filter_coefficients()
    assert np.allclose(back.den[0][0] / back.den[0][0][0], snap_integrator(den), atol=1e-8)
    assert "dead-space" in result.dead_space_note()
    assert result.simulated_s == pytest.approx(2 * 1.0 + 500 * 0.05, abs=0.2)
    assert result.motion is None  # kept only when asked for


def test_the_arm_motion_lines_up_with_the_record_and_changes_nothing_else():
    from identification.experiment import thesis_settings
    from twin.system import Twin
    from viz.recording import Recording

    settings = thesis_settings("shoulder", samples=200, settle_s=0.5)
    kw = {"settings": settings, "step_test": False}
    plain = workflow.identify_joint(Twin(), "shoulder", **kw)
    twin = Twin()
    res = workflow.identify_joint(twin, "shoulder", motion_rate_hz=25.0, **kw)
    m, t = res.motion, res.record.times_s
    # on the record's clock, from its first sample to its last, at the asked rate
    step = np.diff(m.times_s)
    np.testing.assert_allclose(step, 1 / 25.0, atol=twin.dt)
    assert 0.0 <= m.times_s[0] < step[0] and t[-1] - step[0] < m.times_s[-1] <= t[-1]
    assert m.qpos.shape == (m.times_s.size, twin.arm.model.nq)
    assert np.ptp(m.qpos, axis=0).max() > 0.05  # the PRBS moved the shoulder
    # the result's report is the same with or without the motion
    a, b = plain.to_dict(), res.to_dict()
    for d in (a, b):
        d.pop("wall_s"), d["record"].pop("date_utc", None)
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
    # drawn only with the caller's model
    rec = Recording()
    workflow.log_to_recording(res, rec)
    assert "identification/shoulder/arm" not in rec._logged.arms
    workflow.log_to_recording(res, rec, model=twin.arm.model)
    assert "identification/shoulder/arm" in rec._logged.arms


def test_bad_joint():
    with pytest.raises(ValueError, match="joint"):
        workflow.thesis_reference("wrist")
    with pytest.raises(ValueError, match="joints"):
        workflow.identify_joints(["gripper"])


def test_an_analysis_option_the_analysis_lacks_is_refused_before_the_experiment() -> None:
    class _Untouchable:
        def __getattr__(self, name):
            raise AssertionError(f"the twin was used ({name})")

    with pytest.raises(TypeError, match="windw"):
        workflow.identify_joint(_Untouchable(), "body", windw=0.9)


def test_programme_recovers_a_friction_free_joint_within_the_issue_bounds(
    linear_record, body_params
):
    """The §4.7 analysis on a linear joint (the twin's linear model, ADC-quantised).

    The acceptance bounds: time constants within 10 % of the joint's linear model, gain within
    20 %. Without dry friction the record is met far more closely: the fast time constant
    (pole e^(−T/T3) ≈ 0.12 at T = 0.05 s) is the least identifiable under the ADC's
    ±½-code quantisation, hence its wider bound here.
    """
    lin = workflow.linearised_model(body_params)
    rec = linear_record(4095, body_params)
    res = workflow.analyse_record(rec, step_test=False)
    assert res.form.T3 == pytest.approx(lin.T3, rel=0.03)
    assert res.form.T4 == pytest.approx(lin.T4, rel=0.02)
    assert res.form.k == pytest.approx(lin.k, rel=0.001)
    assert res.validation.fit_percent > 99.0
    assert abs(res.gain_comparison().prbs_friction_v) < 0.1


def test_identify_joints_two_workers_small():
    events = []
    out = workflow.identify_joints(
        ["shoulder", "elbow"],
        overrides={"samples": 60, "settle_s": 0.2},
        results=True,
        motion_rate_hz=20.0,
        progress=lambda joint: events.append(joint),
        fraction=lambda f: events.append(f),
    )
    assert list(out) == ["shoulder", "elbow"]
    # the bar moves while the workers run: shares arrive before the first joint ends,
    # never fall, and end at the whole
    shares = [e for e in events if isinstance(e, float)]
    first_done = next(i for i, e in enumerate(events) if isinstance(e, str))
    assert any(0.0 < e < 0.5 for e in events[:first_done] if isinstance(e, float))
    assert shares == sorted(shares) and shares[-1] == pytest.approx(1.0)
    assert sorted(e for e in events if isinstance(e, str)) == ["elbow", "shoulder"]
    for joint, res in out.items():
        assert res.joint == joint and res.record.samples == 60
        # the motion crossed the process boundary, within the record's span
        assert 0.0 <= res.motion.times_s[0] and res.motion.times_s[-1] <= res.record.times_s[-1]
        assert res.form.k > 0


def _small(joint: str = "body"):
    from identification.experiment import thesis_settings

    return thesis_settings(joint, samples=300, settle_s=0.5)


def _without_clock(d: dict) -> dict:
    """A result's JSON without its wall time and run dates."""
    d = json.loads(json.dumps(d, default=str))
    d.pop("wall_s")
    for rec in (d["record"], (d.get("validation") or {}).get("record") or {}):
        rec.pop("date_utc", None)
    return d


def test_the_validation_run_goes_beside_the_analysis_and_changes_nothing(monkeypatch):
    """The second record is taken on its own thread while the first is analysed (the fit
    waits here for the validation run's first sample: run one after the other, it would
    wait in vain), and the result and the twin end as the two experiments run in turn
    and analysed after leave them."""
    import threading
    from dataclasses import replace

    from identification.experiment import run_experiment
    from twin.system import Twin

    settings = _small()
    fresh_settings = replace(settings, rotation=2048)
    twin = Twin()
    sim0 = twin.time
    first = run_experiment(twin, settings)
    second = run_experiment(twin, fresh_settings)
    reference = workflow.analyse_record(
        first, settings=settings, validation_record=second, step_test=False,
        simulated_s=twin.time - sim0,
    )  # fmt: skip

    started = threading.Event()
    waited = []
    fit_models = workflow.fit_models

    def fit_after_the_validation_started(*args, **kw):
        waited.append(started.wait(timeout=60.0))
        return fit_models(*args, **kw)

    monkeypatch.setattr(workflow, "fit_models", fit_after_the_validation_started)
    seen, stages = [], []

    def progress(done, total):
        if threading.current_thread() is not threading.main_thread():
            started.set()
        seen.append((done, total))

    other = Twin()
    res = workflow.identify_joint(
        other, "body", settings=settings, validation_rotation=2048, step_test=False,
        progress=progress, stage=stages.append,
    )  # fmt: skip
    assert waited == [True]
    assert _without_clock(res.to_dict()) == _without_clock(reference.to_dict())
    assert other.time == twin.time
    np.testing.assert_array_equal(other.arm.data.qpos, twin.arm.data.qpos)
    # one count over both records and the analysis, never going back
    total = 2 * settings.samples + 3
    assert seen[-1] == (total, total) and {n for _, n in seen} == {total}
    assert all(b[0] >= a[0] for a, b in zip(seen, seen[1:], strict=False))
    assert stages.count("validation run") == 1
    main = [s for s in stages if s != "validation run"]
    assert main[:3] == ["experiment", "estimation", "residual tests"]
    assert main[-1] == "fresh validation" and set(main) <= {*workflow.ANALYSIS_STAGES, "experiment"}
    assert not [t for t in threading.enumerate() if t.name.startswith("identify-validation")]


def test_a_failed_analysis_stops_the_validation_run_at_its_next_sample(monkeypatch):
    import threading

    from twin.system import Twin

    settings = _small()
    started = threading.Event()

    def broken_fit(*_args, **_kw):
        started.wait(timeout=60.0)
        raise RuntimeError("the fit broke")

    def progress(_done, _total):
        if threading.current_thread() is not threading.main_thread():
            started.set()

    monkeypatch.setattr(workflow, "fit_models", broken_fit)
    twin = Twin()
    with pytest.raises(RuntimeError, match="the fit broke"):
        workflow.identify_joint(
            twin, "body", settings=settings, validation_rotation=2048, progress=progress
        )
    assert started.is_set()
    # the first record and the validation run's set-up, but not its samples
    both = 2 * (2 * settings.settle_s + settings.simulated_s)
    assert twin.time < both - 0.5 * settings.simulated_s
    assert not [t for t in threading.enumerate() if t.name.startswith("identify-validation")]

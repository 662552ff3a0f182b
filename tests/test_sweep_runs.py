"""Tests of sweep.runs: each experiment's figures against the libraries run directly."""

import pytest

from sweep.runs import run_row
from sweep.spec import parse_spec


def _row(data):
    return parse_spec(data).rows()[0]


def test_a_step_row_gives_the_figures_of_the_same_step_run_directly():
    from controllers.compensation.steps_on_twin import twin_step
    from twin import Twin

    row = _row({"sweep": {"experiment": "step"}, "settings": {"joint": "elbow", "volts": 3.0}})
    res = run_row(row)
    assert res.error is None
    direct = twin_step("elbow", 3.0, duration_s=6.0, twin=Twin(seed=row.seed), trace_rate_hz=None)
    assert res.figures["overshoot_pct"] == pytest.approx(direct.characteristics.overshoot_pct)
    assert res.figures["rise_time_s"] == pytest.approx(direct.characteristics.rise_time_s)


def test_the_uncompensated_body_step_is_faster_and_overshoots_less_than_the_compensated():
    base = {"joint": "body", "shoulder_code": 1843, "elbow_code": 1843, "duration": 5.0}
    comp = run_row(_row({"sweep": {"experiment": "step"}, "settings": base}))
    wire = run_row(_row({"sweep": {"experiment": "step"}, "settings": {**base, "network": "none"}}))
    assert comp.error is None and wire.error is None
    # the lag network (T1 < T2) slows the saturated ramp's end and adds overshoot (§5.5)
    assert wire.figures["rise_time_s"] < comp.figures["rise_time_s"]
    assert wire.figures["overshoot_pct"] < comp.figures["overshoot_pct"]


def test_a_design_row_gives_the_thesis_network_margins():
    from controllers.compensation.design import design

    res = run_row(_row({"sweep": {"experiment": "design"}, "settings": {"joint": "elbow"}}))
    direct = design("elbow", run_twin=False)
    assert res.error is None
    assert res.figures["phase_margin_deg"] == pytest.approx(direct.exact.phase_margin_deg)
    assert res.figures["model_overshoot_pct"] == pytest.approx(direct.model_step.overshoot_pct)
    assert res.figures["twin_overshoot_pct"] > 0


def test_bad_combinations_are_error_rows_not_exceptions():
    row = _row({"sweep": {"experiment": "step"}, "settings": {"joint": "body", "lag_t1": 0.5}})
    res = run_row(row)
    assert res.figures == {} and "lag_t1 and lag_t2 go together" in res.error


def test_a_replay_row_measures_the_taught_job_and_more_friction_misses_the_goals(tmp_path):
    from controllers.trajectory.replay import EXAMPLE_SESSION, compile_recording, teach

    teach(EXAMPLE_SESSION, tmp_path / "PICK.DAT", overwrite=True)
    _, _, job = compile_recording(tmp_path / "PICK.DAT")
    base = {"sweep": {"experiment": "replay"}, "settings": {"job": str(job), "cycles": 1}}
    nominal = run_row(_row(base))
    rough = run_row(_row({**base, "axes": {"friction": [3.0]}}))
    assert nominal.error is None and rough.error is None
    assert nominal.figures["sim_s"] > 5 and nominal.figures["damage"] == 0.0
    # three times the dead-space (§4.1, §5.4) leaves the arm further from its goal points
    assert rough.figures["goal_error_max_deg"] > 2 * nominal.figures["goal_error_max_deg"]


def test_a_greybox_row_on_a_scaled_plant_starts_from_and_fits_the_scaled_plant():
    """A heavier rotor (armature × 2) raises the body's inertia by the rotor's own J·N²;
    the grey-box row starts from that plant's parameters and lands on it, not on the
    nominal scene's."""
    import mujoco

    from twin.mjcf.paths import scene_path

    def row(armature):
        settings = {"joint": "body", "samples": 255, "method": "greybox", "armature": armature}
        res = run_row(_row({"sweep": {"experiment": "identify"}, "settings": settings}))
        assert res.error is None
        return res.figures

    nominal, heavy = row(1.0), row(2.0)
    m = mujoco.MjModel.from_xml_path(str(scene_path()))
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "body")
    rotor = float(m.actuator_armature[body] * m.actuator_gear[body, 0] ** 2)
    j_nominal, j_heavy = nominal["model_inertia_kg_m2"], heavy["model_inertia_kg_m2"]
    # (the pose the servos leave the links at differs by a hair between the two plants)
    assert j_heavy - j_nominal == pytest.approx(rotor, rel=1e-4)
    assert heavy["greybox_inertia_kg_m2"] == pytest.approx(j_heavy, rel=0.05)
    assert abs(heavy["greybox_inertia_kg_m2"] - j_nominal) > 0.5 * rotor


def test_an_unsettled_step_stores_its_figures_as_missing_with_its_flag(monkeypatch):
    import math
    from types import SimpleNamespace

    import controllers.compensation.steps_on_twin as steps

    def fake(settled):
        ch = SimpleNamespace(
            overshoot_pct=12.0,
            rise_time_s=0.4,
            oscillation_time_s=1.0,
            steady_state_error_deg=0.3,
            final_value_v=4.9,
            settled=settled,
        )
        return lambda *a, **k: SimpleNamespace(characteristics=ch)

    import sweep.runs

    monkeypatch.setattr(sweep.runs, "_twin", lambda _row, **_k: None)  # no model to build
    row = _row({"sweep": {"experiment": "step"}, "settings": {"joint": "elbow"}})
    for settled in (False, True):
        monkeypatch.setattr(steps, "twin_step", fake(settled))
        res = run_row(row)
        assert res.error is None and res.figures["settled"] == float(settled)
        assert res.figures["final_value_v"] == 4.9
        for name in (
            "overshoot_pct",
            "rise_time_s",
            "oscillation_time_s",
            "steady_state_error_deg",
        ):
            assert math.isnan(res.figures[name]) != settled


def test_law_is_a_checked_sweep_key():
    spec = parse_spec(
        {"sweep": {"name": "x", "experiment": "control"}, "axes": {"law": ["pid", "lag"]}}
    )
    assert [r.param("law") for r in spec.rows()] == ["pid", "lag"]
    with pytest.raises(ValueError, match="law"):
        parse_spec({"sweep": {"name": "x", "experiment": "control"}, "settings": {"law": "fuzzy"}})


@pytest.mark.slow
def test_law_is_a_sweep_axis_and_each_row_reports_the_host_loop_rate():
    spec = parse_spec(
        {
            "sweep": {"name": "laws", "experiment": "control", "figures": ["loop_rate_hz"]},
            "settings": {"joint": "elbow", "volts": 2.0, "duration": 1.0},
            "axes": {"law": ["lag_host", "computed_torque"]},
        }
    )
    rows = {r.param("law"): run_row(r) for r in spec.rows()}
    assert all(r.error is None for r in rows.values())
    from controllers.digital.host_time import loop_timing
    from controllers.digital.laws import build_law

    for name, res in rows.items():
        assert res.figures["loop_rate_hz"] == pytest.approx(
            1.0 / build_law(name, ("elbow",)).period_s
        )
        assert loop_timing(build_law(name, ("elbow",))).keepable
    assert (
        rows["computed_torque"].figures["loop_rate_hz"] < rows["lag_host"].figures["loop_rate_hz"]
    )
    with pytest.raises(ValueError, match="law"):
        parse_spec({"sweep": {"name": "x", "experiment": "control"}, "settings": {"law": "fuzzy"}})


@pytest.mark.slow
def test_an_identify_row_keeps_the_clipped_drive_warning_at_2_v_and_not_at_half_a_volt():
    """examples/identified_spread.sweep.toml's 2 V level clips the body's drive and lowers
    k: the row carries that warning (and is flagged); the thesis's 0.5 V row does not."""

    def row(level):
        settings = {"joint": "body", "samples": 300, "level": level}
        res = run_row(_row({"sweep": {"experiment": "identify"}, "settings": settings}))
        assert res.error is None
        return res

    clipped, linear = row(2.0), row(0.5)
    assert clipped.flagged and any(
        w.startswith("black-box k low from the clipped") for w in clipped.warnings
    )
    assert not any("clipped" in w for w in linear.warnings)
    assert clipped.figures["k"] < 0.75 * linear.figures["k"]

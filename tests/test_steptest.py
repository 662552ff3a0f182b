"""Step tests on the twin through Twin.host (thesis §5.2, §5.3, §5.5; Tables 5.2-2, 5.5-5, 5.5-6).

Oracles: the band between the thesis's simulated (Table 5.5-5) and measured (Table 5.5-6)
compensated responses, the 1° steady-state tolerance (§5.3), and the step-test velocity
constants of Table 5.2-2 measured the thesis's way (open loop, saturated, eq. 5.2-8).
"""

import math

import numpy as np
import pytest

import thesis
from lab.steptest import run_step_test, step_metrics

# joint: (max overshoot %, rise-time band s)
REQUIREMENTS = {
    "body": (3.8, (2.0, 3.5)),
    "shoulder": (4.9, (1.0, 1.6)),
    "elbow": (10.7, (0.8, 2.4)),
}
VELOCITY_CONSTANTS = {j: p.k for j, p in thesis.PLANTS.items()}  # Table 5.2-2
#: The figures a step test reports, in its record and in ``tasrobot step --json``.
FIGURES = (
    "overshoot_pct",
    "rise_time_s",
    "steady_state_error_deg",
    "ramp_slope_v_per_s",
    "saturation_v",
)


@pytest.mark.parametrize("joint", ["body", "shoulder", "elbow"])
def test_plus_5v_step_in_normal_orientation_meets_the_thesis_band(joint):
    # 10 s: with stiction and the lag network the joints may hunt once or twice before they
    # stick for good, so "steady state" is read over the last 0.5 s of a long record
    r = run_step_test(joint=joint, volts=5.0, duration_s=10.0)
    max_os, (rise_lo, rise_hi) = REQUIREMENTS[joint]
    assert abs(r.steady_state_error_deg) <= 1.0
    assert r.overshoot_pct <= max_os
    assert r.rise_time_s is not None and rise_lo <= r.rise_time_s <= rise_hi


@pytest.mark.parametrize("joint", ["body", "shoulder", "elbow"])
def test_open_loop_saturated_ramp_gives_the_velocity_constant(joint):
    # from rest near the low end (12.5 % of the range up), as lab.characterise's step test (the
    # ramp then crosses the whole range, tight spot included)
    r = run_step_test(
        joint=joint, volts=5.0, open_loop=True, fixture=True, start_v=-7.5, rest_s=4.0
    )
    assert r.saturation_v == pytest.approx(
        {"body": 12.0, "shoulder": 12.3, "elbow": 11.75}[joint], abs=1e-9
    )
    assert r.velocity_constant == pytest.approx(VELOCITY_CONSTANTS[joint], rel=0.05)
    assert r.ramp_slope_v_per_s == pytest.approx(r.velocity_constant * r.saturation_v, rel=1e-9)


def test_result_fields_and_series():
    r = run_step_test(joint="elbow", volts=-3.0, duration_s=3.0, fixture=True)
    d = r.to_dict()
    for key in (*FIGURES, "times_s", "pot_v"):
        assert key in d
    assert len(r.times_s) == len(r.pot_v) == 600
    assert r.times_s[1] - r.times_s[0] == pytest.approx(0.005, abs=1e-12)
    assert r.reference_v == pytest.approx(round(-3.0 * 204.8) / 204.8)
    assert r.pot_v[-1] == pytest.approx(r.reference_v, abs=0.25)
    assert r.ramp_slope_v_per_s < 0
    assert "times_s" not in r.to_dict(omit=r.SERIES)


# Table 5.5-3: simulated uncompensated steps (+5 V): overshoot %, rise time s
TABLE_5_5_3 = {"body": (1.1, 2.4), "shoulder": (3.8, 0.8), "elbow": (5.8, 0.5)}


@pytest.mark.parametrize("joint", ["body", "shoulder", "elbow"])
def test_lag_option_removing_the_network_reproduces_the_uncompensated_table(joint):
    # a unity network (T1 = T2) is the board without its compensator, in the normal
    # orientation: the thesis's simulation carried the gravity disturbance Vd (its own plant
    # in controllers.compensation.loop_sim gives the shoulder 3.83 % / 0.79 s with Vd, the table's
    # 3.8 % / 0.8 s, and 5.11 % / 0.69 s without; test_the_fixture_step_is_the_plant_without_vd)
    r = run_step_test(joint=joint, volts=5.0, duration_s=4.0, lag_s=(1.0, 1.0))
    assert r.lag_s == (1.0, 1.0)
    overshoot, rise = TABLE_5_5_3[joint]
    assert r.rise_time_s == pytest.approx(rise, abs=0.15)
    if joint == "elbow":
        # §5.5: the thesis's own uncompensated elbow simulation is at the edge of stability
        # ("in constant amplitude oscillations"), so its 5.8 % is no two-sided oracle: the
        # twin's loop is as lightly damped (overshoot at least the table's, still ringing)
        assert overshoot - 1.0 <= r.overshoot_pct <= overshoot + 3.0
    else:
        assert r.overshoot_pct == pytest.approx(overshoot, abs=1.0)


def test_the_fixture_step_is_the_plant_without_vd():
    """With the fixture (no gravity) the twin's uncompensated shoulder step is the thesis's
    plant simulated without Vd (controllers.compensation.loop_sim, an independent model of the
    loop)."""
    from controllers.compensation import loop_sim, plants

    opts = loop_sim.LoopOptions(compensated=False, disturbance=False)
    ref = loop_sim.simulate_step(plants.thesis_joint("shoulder"), 5.0, duration_s=4.0, options=opts)
    r = run_step_test(joint="shoulder", volts=5.0, duration_s=4.0, fixture=True, lag_s=(1.0, 1.0))
    # 1 point: the twin's motor is its own calibrated plant with dry friction, not eq 5.2-10
    # (models/README.md, "calibration")
    assert r.overshoot_pct == pytest.approx(ref.characteristics.overshoot_pct, abs=1.0)
    assert r.rise_time_s == pytest.approx(ref.characteristics.rise_time_s, abs=0.05)


def test_gain_option():
    low = run_step_test(joint="body", volts=5.0, duration_s=4.0, fixture=True, gain=62.0)
    assert low.gain == 62.0
    # eq. 5.4-1: the error band scales with 1/A; the twin's body has little dead-space, so
    # the check is on the dynamics: a lower gain leaves the amplifier saturated for less time
    high = run_step_test(joint="body", volts=5.0, duration_s=4.0, fixture=True)
    assert low.rise_time_s > high.rise_time_s


def test_bad_arguments():
    with pytest.raises(ValueError, match="joint"):
        run_step_test(joint="wrist")
    with pytest.raises(ValueError, match="volts"):
        run_step_test(joint="body", volts=12.0)
    with pytest.raises(ValueError, match="duration_s"):
        run_step_test(joint="body", duration_s=0.1)
    assert math.isfinite(run_step_test(joint="body", volts=1.0, duration_s=0.5).overshoot_pct)


def _cli(argv):
    from tasrobot.cli import build_parser

    args = build_parser().parse_args(["step", *argv])
    return args.func(args)


def test_cli_json_and_rrd(tmp_path, capsys):
    import json

    from rerun.chunk import RrdReader

    rrd = tmp_path / "step.rrd"
    code = _cli(["--joint", "body", "--volts", "2", "--duration", "2", "--json", "--rrd", str(rrd)])
    assert code == 0
    doc = json.loads(capsys.readouterr().out)
    for key in FIGURES:
        assert key in doc
    # a 2 V step is no step the thesis tabulates: no reference, and a note says why
    assert doc["thesis"] == {} and any("no thesis figure" in n for n in doc["notes"])
    schema = str(RrdReader(str(rrd)).store().schema())
    assert "/arm/base" in schema and "body/reference_v" in schema and "register_0" in schema


def test_cli_table(capsys):
    assert _cli(["--joint", "elbow", "--volts", "3", "--open-loop", "--fixture"]) == 0
    out = capsys.readouterr().out
    k_up = thesis.TABLE_5_2_2_K["elbow"].pos  # the +ve step's k, like for like
    assert "velocity constant slope/Q" in out and str(k_up) in out and "Table 5.2-2" in out


def _result(**kw):
    from types import SimpleNamespace

    lag = thesis.LAG_NETWORKS["elbow"]
    base = dict(joint="elbow", volts=5.0, open_loop=False, fixture=False,
                gain=thesis.AMPLIFIER_GAIN["elbow"], lag_s=(lag.t1_s, lag.t2_s))  # fmt: skip
    return SimpleNamespace(**{**base, **kw})


def test_step_references_are_like_for_like_or_absent_with_a_note():
    from tasrobot.commands.step import references

    ref, notes = references(_result())  # the thesis's +5 V compensated step
    assert ref["meas_os"] == (thesis.TABLE_5_5_6["elbow"].overshoot_pct, "Table 5.5-6")
    assert ref["slope"] == (thesis.TABLE_5_3_1_SLOPES["elbow"].pos, "Table 5.3-1")
    assert "k" not in ref and any("fixture" in n for n in notes)
    ref, notes = references(_result(volts=-5.0))  # no table for −5 V
    assert "meas_os" not in ref and any("−5 V" in n for n in notes)
    assert ref["slope"] == (thesis.TABLE_5_3_1_SLOPES["elbow"].neg, "Table 5.3-1")
    ref, _ = references(_result(volts=-5.0, fixture=True))  # Table 5.2-1/5.2-2's step
    assert ref["k"] == (thesis.TABLE_5_2_2_K["elbow"].neg, "Table 5.2-2")
    assert ref["meas_os"] == (thesis.TABLE_5_2_1_OVERSHOOT_PCT["elbow"].neg, "Table 5.2-1")
    ref, notes = references(_result(gain=20.0))  # not the thesis's gain
    assert "meas_os" not in ref and any("gain and network" in n for n in notes)


def test_a_run_too_short_to_settle_is_flagged_not_reported(capsys):
    # 1 s of the body's ~3 s rise: the pot still moves 16 % of the step in the last 0.5 s
    short = run_step_test(joint="body", duration_s=1.0)
    assert not short.settled and short.final_change_pct > 10.0
    full = run_step_test(joint="body", duration_s=6.0)
    assert full.settled and full.final_change_pct <= 2.0
    assert _cli(["--joint", "body", "--duration", "1", "--json"]) == 0
    import json

    doc = json.loads(capsys.readouterr().out)
    assert doc["settled"] is False
    assert doc["overshoot_pct"] is None and doc["steady_state_error_deg"] is None
    assert _cli(["--joint", "body", "--duration", "1"]) == 0
    out = capsys.readouterr().out
    assert "not settled" in out and "-73.7" not in out and "55.3" not in out


def test_rrd_is_claimed_before_the_test_and_never_overwritten(tmp_path, capsys):
    rrd = tmp_path / "mine.rrd"
    rrd.write_bytes(b"keep")
    with pytest.raises(FileExistsError, match="--overwrite"):
        _cli(["--joint", "body", "--duration", "0.5", "--rrd", str(rrd)])
    assert rrd.read_bytes() == b"keep"
    assert _cli(["--joint", "body", "--duration", "0.5", "--rrd", str(rrd), "--overwrite"]) == 0
    assert rrd.stat().st_size > 1000


def test_log_step_test_puts_the_adc_samples_on_the_traces_time_axis(tmp_path):
    import numpy as np
    from rerun.chunk import RrdReader

    from lab.steptest import log_step_test
    from twin.system import Twin
    from viz.recording import Recording, read_back

    twin = Twin()
    r = run_step_test(twin, joint="elbow", volts=2.0, duration_s=0.5, trace_rate_hz=100.0)
    rec = Recording(app_id="tasrobot_test")
    log_step_test(rec, twin, r)
    store = RrdReader(rec.save(tmp_path / "step.rrd")).store()
    times, values = read_back(store, "/step/elbow/pot_v")
    np.testing.assert_allclose(times, np.array(r.times_s) + r.step_time_s, atol=1e-9)
    np.testing.assert_allclose([v[0] for v in values], r.pot_v, atol=1e-6)
    # the step happens inside the trace, which started before the 0.5 s rest
    assert twin.trace.times[0] < r.step_time_s < twin.trace.times[-1]
    assert "/arm/upper_arm:Transform3D" in str(store.schema())


def test_a_step_from_rest_with_the_other_joints_held_at_their_codes():
    """§5.6's body step: shoulder and elbow held at chosen codes, the body stepped from
    where it rests; the held joints' pots stay at their codes (within the servos' error)."""
    from twin.labmaster import CODES_PER_VOLT
    from twin.system import Twin

    twin = Twin()
    r = run_step_test(
        twin, joint="body", volts=2.0, duration_s=3.0, rest_s=2.0, from_rest=True,
        hold_codes={"shoulder": 600, "elbow": -900}, poll_s=0.05,
    )  # fmt: skip
    assert r.reference_v == pytest.approx(r.start_v + 2.0, abs=1.0 / CODES_PER_VOLT)
    assert math.isfinite(r.overshoot_pct) and r.rise_time_s is not None
    for j, (ch, code) in enumerate(((7, 600), (8, -900)), start=1):
        # the references stay at the held codes; the pots follow within the servo's error
        # against gravity and dead-space (the elbow's is 0.3 V here)
        assert twin.unit.interface.dac_volts[j] == pytest.approx(code / CODES_PER_VOLT, abs=0.01)
        assert abs(twin.host.adin(ch) - code) <= 0.5 * CODES_PER_VOLT
    with pytest.raises(ValueError, match="other DC joints"):
        run_step_test(joint="body", hold_codes={"body": 10})


def test_step_metrics_is_measured_from_the_start_and_mirrors_a_negative_step():
    # docs/thesis-errata.md#two-step-metrics: S = reference - start; a mirrored response from
    # another start gives the same figures, the steady-state error signed reference - final
    t = np.linspace(0.0, 6.0, 1201)
    y = 1.0 - np.exp(-2.0 * t) * (np.cos(4.0 * t) + 0.5 * np.sin(4.0 * t))
    up = step_metrics(t, 0.5 + 4.0 * y, reference_v=4.6, start_v=0.5, kb_v_per_deg=0.1)
    down = step_metrics(t, 0.5 - 4.0 * y, reference_v=-3.6, start_v=0.5, kb_v_per_deg=0.1)
    assert up.step_v == pytest.approx(4.1) and down.step_v == pytest.approx(-4.1)
    for key in ("overshoot_pct", "rise_time_s", "oscillation_time_s", "peak_velocity_deg_s"):
        assert getattr(down, key) == pytest.approx(getattr(up, key), rel=1e-9), key
    assert up.ramp_slope_v_per_s == pytest.approx(-down.ramp_slope_v_per_s, rel=1e-9)
    assert up.steady_state_error_deg == pytest.approx(-down.steady_state_error_deg, rel=1e-9)
    # the response passes 4.1 V (S) only where 4 y = 4.1: the interpolated crossing
    first = np.nonzero(4.0 * y >= 4.1)[0][0]
    assert t[first - 1] < up.rise_time_s <= t[first] and up.reached and up.settled
    with pytest.raises(ValueError, match="differ"):
        step_metrics(t, y, reference_v=0.0, kb_v_per_deg=0.1)


def test_a_step_from_a_start_point_along_the_range():
    """``start_v``: the joint rests at that reference, then steps by ``volts`` from it."""
    r = run_step_test(joint="elbow", volts=5.0, start_v=-4.5, rest_s=4.0, duration_s=6.0)
    kb = 20.0 / 90.0  # V/deg, Table 5.4-1's pot constant
    assert r.reference_v == pytest.approx(0.5, abs=0.01)  # two codes rounded
    assert r.start_v == pytest.approx(-4.5, abs=1.0 * kb)  # at rest within 1° of it
    assert abs(r.steady_state_error_deg) <= 1.0
    with pytest.raises(ValueError, match="start_v"):
        run_step_test(joint="elbow", volts=5.0, start_v=6.0)

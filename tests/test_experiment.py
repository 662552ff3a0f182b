"""SYSID2 on the twin (thesis §4.5, §4.7, App. D): timing, settings, the run, limit, restart.

On-twin runs use a few hundred samples; the full §4.7 runs are in tasrobot.bench.identification.
"""

import numpy as np
import pytest

from identification import experiment, prbs


@pytest.mark.parametrize(
    "clock_s, expected",
    [(0.05, (25000, 2)), (0.02, (20000, 1)), (0.001, (1000, 1)), (0.1, (25000, 4)),
     (0.032767, (32767, 1)), (0.04, (20000, 2))],
)  # fmt: skip
def test_clock_timing(clock_s, expected):
    clock_us, interval = experiment.clock_timing(clock_s)
    assert (clock_us, interval) == expected
    assert clock_us * interval == round(clock_s * 1e6)


@pytest.mark.parametrize("clock_s", [0.0005, 0.05000005, float("nan"), 100.0])
def test_clock_timing_rejects(clock_s):
    with pytest.raises(ValueError, match="clock_s"):
        experiment.clock_timing(clock_s)


def test_thesis_settings():
    body = experiment.thesis_settings("body")
    assert (body.level_v, body.clock_s, body.samples) == (0.5, 0.05, 4095)
    elbow = experiment.thesis_settings("elbow", samples=100)
    assert (elbow.clock_s, elbow.samples) == (0.02, 100)
    assert experiment.thesis_settings("shoulder").samples == 3133
    assert body.simulated_s == pytest.approx(204.75)


@pytest.mark.parametrize(
    "kwargs, match",
    [({"joint": "wrist"}, "joint"), ({"level_v": 0.0}, "level_v"), ({"level_v": 11}, "level_v"),
     ({"samples": 4096}, "samples"), ({"samples": 0}, "samples"), ({"rotation": 4095}, "rotation"),
     ({"output_limit_code": 2048}, "output_limit_code"), ({"dac_channel": 2}, "dac_channel"),
     ({"identification_gain": -1}, "identification_gain"),
     ({"analog_rate_hz": 5.0}, "analog_rate_hz"),
     ({"analog_rate_hz": float("nan")}, "analog_rate_hz")],
)  # fmt: skip
def test_settings_validation(kwargs, match):
    base = {"joint": "body"}
    base.update(kwargs)
    with pytest.raises(ValueError, match=match):
        experiment.ExperimentSettings(**base)


@pytest.fixture(scope="module")
def twin():
    from twin.system import Twin

    return Twin()


def test_run_on_twin(twin):
    s = experiment.thesis_settings("body", samples=160, settle_s=1.0)
    seen = []
    t0 = twin.time
    rec = experiment.run_experiment(twin, s, progress=lambda d, n: seen.append((d, n)))
    assert rec.samples == 160 and not rec.stopped_by_limit
    assert np.array_equal(rec.input_codes, prbs.prbs_codes(0.5)[:160])
    assert (rec.clock_us, rec.interval_clocks, rec.adc_channel) == (25000, 2, 6)
    assert rec.sample_interval_s == pytest.approx(0.05)
    # Simulated time: settling twice (servos to mid-range, then at rest at zero drive in
    # the identification mode) plus one sample interval per sample (plus host costs).
    assert twin.time - t0 == pytest.approx(2 * 1.0 + 160 * 0.05, abs=0.1)
    # Started at mid-range by the servo; the first 12 bits are ones, so it runs upward with
    # a one-sample delay (the A/D converts before the D/A updates on a shared clock).
    assert abs(rec.output_codes[0]) <= 3
    assert np.all(np.diff(rec.output_codes[1:13]) > 0)
    assert seen[-1] == (160, 160)
    # Lab state restored: servo mode, no fixture.
    assert not twin.analog.channel("body").identification
    assert twin.arm.fixture is None
    p = rec.twin_parameters
    assert p["fixture"] == "body" and p["gear"] > 0 and p["inertia_kg_m2"] > 0
    assert p["identification_gain"] == 16.0
    # The analog board ran at 1 kHz during the experiment and is back at 500 Hz after it.
    assert s.analog_rate_hz == 1000.0 and p["analog_rate_hz"] == pytest.approx(1000.0)
    assert twin.analog.rate_hz == pytest.approx(500.0) and twin.board_steps == 2


def test_output_limit_stops_and_reports(twin):
    s = experiment.thesis_settings("body", samples=400, output_limit_code=60, settle_s=1.0)
    rec = experiment.run_experiment(twin, s)
    assert rec.stopped_by_limit
    assert rec.samples < 400
    assert abs(rec.output_codes[-1]) > 60
    assert np.all(np.abs(rec.output_codes[:-1]) <= 60)
    assert rec.requested_samples == 400
    assert rec.output_limit_code == 60  # a limit short of the end stops acts as given


def test_a_limit_beyond_what_the_pot_reads_at_its_stops_is_brought_within_them(tmp_path):
    """§4.5: the run ends before the joint reaches its limits. The committed pots read
    ±10 V at the stops, and the default 1843 codes (9 V) are 90 % of that; a shoulder whose
    pots span 16 V reads 8 V (1638 codes) at its stops, so 1843 codes would never stop a
    run. Driven at a constant 0.5 V the run stops at 90 % of 8 V, short of the stop."""
    from twin.arm import Arm
    from twin.labmaster import CODES_PER_VOLT
    from twin.modelling.altered import PlantChanges, write_altered_model
    from twin.system import Twin

    assert experiment.end_stop_limit_code(Arm()) == experiment.DEFAULT_OUTPUT_LIMIT_CODE
    path = write_altered_model(PlantChanges(joint="shoulder", pot_span=0.8), tmp_path / "p.xml")
    twin = Twin(model_path=str(path))
    at_stop = 8.0 * CODES_PER_VOLT
    assert experiment.end_stop_limit_code(twin.arm) == int(0.9 * at_stop)
    s = experiment.thesis_settings("shoulder", samples=300, settle_s=0.5)
    rec = experiment.run_experiment(twin, s, excitation=np.full(300, 102, dtype=np.int64))
    assert s.output_limit_code == experiment.DEFAULT_OUTPUT_LIMIT_CODE
    assert rec.stopped_by_limit and rec.output_limit_code == int(0.9 * at_stop)
    assert int(0.9 * at_stop) < abs(rec.output_codes[-1]) < at_stop


def test_restart_rotates_the_sequence(twin):
    s = experiment.thesis_settings("elbow", samples=50, settle_s=1.0)
    new, rec = experiment.restart(twin, s, 100)
    assert new.rotation == 100
    assert np.array_equal(rec.input_codes, prbs.prbs_codes(0.5, rotation=100)[:50])
    assert rec.rotation == 100 and rec.adc_channel == 8
    with pytest.raises(ValueError, match="delay"):
        experiment.restart(twin, s, 0)


def test_unpowered_twin_is_refused():
    from twin.system import Twin

    off = Twin(powered=False, aligned=False)
    with pytest.raises(ValueError, match="switched off"):
        experiment.run_experiment(off, experiment.thesis_settings("body", samples=10))


def test_analog_rate_none_keeps_the_twins_rate(twin):
    import dataclasses

    s = experiment.thesis_settings("body", samples=20, settle_s=0.2)
    s = dataclasses.replace(s, analog_rate_hz=None)
    rec = experiment.run_experiment(twin, s)
    assert rec.twin_parameters["analog_rate_hz"] == pytest.approx(500.0)
    assert s.to_dict()["analog_rate_hz"] is None


def test_the_prbs_starts_with_the_joint_at_rest():
    """The fixture goes on before the servos settle: no gravity-holding current is left to
    set the shoulder moving when its drive is switched to the (zero) DAC."""
    from twin.system import Twin

    t = Twin()
    s = experiment.thesis_settings("shoulder", samples=10, settle_s=2.0)
    experiment._prepare(t, s)
    assert t.analog.channel("shoulder").identification
    assert abs(t.arm.joint_velocities()[1]) < 1e-4  # rad/s
    assert abs(t.arm.data.act[t.arm.model.actuator("shoulder").actadr[0]]) < 1e-3  # A


def test_run_experiment_with_motion_traces_the_arm_on_the_records_clock(twin):
    s = experiment.thesis_settings("body", samples=60, settle_s=0.5)
    rec, motion = experiment.run_experiment_with_motion(twin, s, None, None)
    assert motion is None and rec.samples == 60
    rec, motion = experiment.run_experiment_with_motion(twin, s, None, 20.0)
    assert rec.samples == 60
    assert 0.0 <= motion.times_s[0] < 0.05 + 1e-9
    assert rec.times_s[-1] - 0.05 - 1e-9 < motion.times_s[-1] <= rec.times_s[-1] + 1e-9
    assert motion.qpos.shape == (motion.times_s.size, twin.arm.model.nq)

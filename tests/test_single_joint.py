"""Tests of twin.modelling.single_joint: the one-joint grey-box plant against the twin's
records, with and without the tight spot."""

import numpy as np
import pytest

from identification.experiment import run_experiment, thesis_settings
from identification.record_file import CODES_PER_VOLT
from twin.mjcf.paths import scene_path
from twin.modelling.altered import PlantChanges, altered_spec
from twin.modelling.joint_parameters import JointParameters, model_joint_parameters
from twin.modelling.single_joint import ENGINES, JointPlant
from twin.system import Twin


def test_one_joint_plant_reproduces_the_twin_record_to_the_quantisation():
    """The grey-box model at the twin's own parameters: the residual is the ADC's ±½ code
    (1/√12 = 0.289 codes RMS), and the drive delay of one physics step is the best."""
    twin = Twin()
    rec = run_experiment(twin, thesis_settings("body", samples=1200))
    p = JointParameters.from_dict(rec.twin_parameters)
    y = rec.output_codes - rec.output_codes[0]
    rms = {}
    for delay in (0, 1, 2):
        plant = JointPlant(p, delay_steps=delay)
        sim = plant.simulate(
            [plant.start_values()], rec.input_codes,
            sample_interval_s=rec.sample_interval_s, codes_per_volt=CODES_PER_VOLT,
        )[0]  # fmt: skip
        rms[delay] = float(np.sqrt(np.mean((y - sim) ** 2)))
    assert rms[1] < 0.33
    assert rms[1] < rms[0] and rms[1] < rms[2]


def test_the_plant_follows_the_static_friction_profile_of_a_record_in_the_tight_spot(tmp_path):
    """The body's tight spot moved onto its start angle (whatever the calibration puts
    there): the twin's record spends most of its samples in it; the one-joint plant given
    the start angle reproduces it to the quantisation, the base-level plant does not."""
    spec = altered_spec(PlantChanges(joint="body"))
    profile = spec.numeric("static_profile_body")
    data = list(profile.data)
    data[0] = 0.0  # the centre, rad: the body's angle at the record's start
    profile.data = data
    path = tmp_path / "spot.xml"
    spec.compile()
    path.write_text(spec.to_xml())
    rec = run_experiment(Twin(model_path=path), thesis_settings("body", samples=600))
    p = JointParameters.from_dict(rec.twin_parameters)
    assert p.static_profile[3] > 1.5 * p.static_v  # the spot raises the static level
    # read at its base, not at the raised level the joint rests in
    assert p.static_v == pytest.approx(model_joint_parameters(scene_path(), "body").static_v)
    y = rec.output_codes - rec.output_codes[0]
    rms = {}
    for start in (None, p.joint_angles_rad[0]):
        plant = JointPlant(p, start_angle_rad=start)
        sim = plant.simulate(
            [plant.start_values()], rec.input_codes,
            sample_interval_s=rec.sample_interval_s, codes_per_volt=CODES_PER_VOLT,
        )[0]  # fmt: skip
        rms[start is not None] = float(np.sqrt(np.mean((y - sim) ** 2)))
    assert rms[True] < 0.33, rms
    assert rms[False] > 3 * rms[True], rms


def test_the_chunked_tight_spot_plant_is_the_stepped_one_bit_for_bit(monkeypatch):
    """A drive that takes the body through its tight spot and beyond, with a drive offset:
    the MuJoCo path that rolls out the chunks away from the spot natively gives the same
    pot codes, bit for bit, as stepping every chunk with the level updates (``_near``
    always true: the stepped reference)."""
    from dataclasses import replace

    from identification import prbs
    from twin.modelling import single_joint
    from twin.modelling.joint_parameters import joint_parameters

    p = joint_parameters(Twin(), "body")
    centre, half, flank, _ = p.static_profile
    start = centre + half + flank + 0.05  # just outside the reach, drifting into it
    p = replace(p, joint_angles_rad=(start, *p.joint_angles_rad[1:]), drive_offset_v=0.2)
    x = prbs.prbs_codes(0.5, 400) - 60
    values = [JointPlant(p).start_values()]

    def codes():
        plant = JointPlant(p, start_angle_rad=start, engine="mujoco")
        return plant.simulate(values, x, sample_interval_s=0.05, codes_per_volt=CODES_PER_VOLT)[0]

    chunked = codes()
    angles = start + chunked / (CODES_PER_VOLT * p.pot_v_per_rad)
    inside = np.abs(angles - centre) < half + flank
    assert inside.any() and not inside.all()  # enters and leaves the spot
    monkeypatch.setattr(single_joint.JointPlant, "_near", lambda self, q: np.ones_like(q, bool))
    np.testing.assert_array_equal(chunked, codes())


@pytest.mark.parametrize("engine", ENGINES)
def test_the_stepped_rollout_is_mujoco_rollout_bit_for_bit(engine):
    """Away from the tight spot each model is stepped between the drive's changes (by
    ``mj_step``, or in C); the angles at the samples are those of ``mujoco.rollout`` with
    a control per step (the drive offset's torque in ``qfrc_applied`` too), bit for bit,
    for several value sets."""
    from dataclasses import replace

    import mujoco

    from identification import prbs
    from twin.modelling.joint_parameters import joint_parameters

    p = replace(joint_parameters(Twin(), "body"), drive_offset_v=0.2)
    plant = JointPlant(p, engine=engine)
    v = plant.start_values()
    values = [
        v,
        replace(v, damping_nms_per_rad=0.7 * v.damping_nms_per_rad),
        replace(v, drive_offset_v=-0.1),  # each model its own offset torque
    ]
    x = prbs.prbs_codes(0.5, 120)
    got = plant.simulate(values, x, sample_interval_s=0.05, codes_per_volt=CODES_PER_VOLT)
    per = 50
    v_arm = np.repeat(plant.armature_voltages(x, CODES_PER_VOLT), per)
    ctrl = np.r_[np.zeros(plant.delay_steps), v_arm][: x.size * per]
    models = [plant.build(s) for s in values]
    size = mujoco.mj_stateSize(models[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    torques = plant.offset_torques_nm(values)
    assert torques[2] != torques[0]
    state = plant._states(models, np.zeros((len(models), size)), ctrl, torques)
    ref = np.zeros_like(got)
    ref[:, 1:] = state[:, per - 1 : (x.size - 1) * per : per, 1]
    np.testing.assert_array_equal(got, ref * p.pot_v_per_rad * CODES_PER_VOLT)
    assert 0 < plant.bare_cpu_per_step(2000) < 1e-3

"""Tests of twin.joint_plant: the grey-box's one-joint plant stepped in C against MuJoCo's
``mj_step`` (the reference path of twin.modelling.single_joint.JointPlant), bit for bit,
on and off the tight spot; the fall-back where ``mj_step`` would reset the simulation;
the engine's selection (the build checks: tests/test_compiled.py)."""

from dataclasses import replace

import numpy as np
import pytest

from identification import prbs
from twin import joint_plant
from twin.labmaster import CODES_PER_VOLT
from twin.mjcf.paths import scene_path
from twin.modelling.joint_parameters import model_joint_parameters
from twin.modelling.single_joint import ENGINES, JointPlant


@pytest.fixture(scope="module")
def body():
    """The committed body's parameters with a drive offset (its torque in every step)."""
    return replace(model_joint_parameters(scene_path(), "body"), drive_offset_v=0.2)


def _value_sets(p):
    """The start, and value sets off it: less damping, another drive offset, a larger
    Coulomb level with a slower current, a tiny Coulomb level (the bristle nearly free)."""
    v = JointPlant(p).start_values()
    return [
        v,
        replace(v, damping_nms_per_rad=0.7 * v.damping_nms_per_rad),
        replace(v, drive_offset_v=-0.1),
        replace(v, coulomb_v=3 * v.coulomb_v, inductance_h=2 * v.inductance_h),
        replace(v, coulomb_v=1e-3, inertia_kg_m2=0.5 * v.inertia_kg_m2),
    ]


def _both(p, x, start=None, values=None):
    """Pot codes of the value sets, stepped in C and by ``mj_step``."""
    values = values or _value_sets(p)
    out = {}
    for engine in ENGINES:
        plant = JointPlant(p, start_angle_rad=start, engine=engine)
        out[engine] = plant.simulate(
            values, x, sample_interval_s=0.05, codes_per_volt=CODES_PER_VOLT
        )
    return out["compiled"], out["mujoco"]


def _spot_start(p):
    """The body's start just outside its tight spot's reach, so a drift takes it in."""
    centre, half, flank, _ = p.static_profile
    return centre + half + flank + 0.05


def test_the_compiled_plant_is_mj_step_bit_for_bit(body):
    """A short PRBS record (10,000 steps), five value sets: the angles at every sample
    are ``mj_step``'s with ``==``; a plant without the LuGre bristle state likewise; and a
    record that drifts into the tight spot and out, the levels following the angle on
    their grid, likewise."""
    x = prbs.prbs_codes(0.5, 200)
    compiled, reference = _both(body, x)
    np.testing.assert_array_equal(compiled, reference)
    assert np.ptp(reference) > 100  # the joint moved
    for lugre in ({"lugre_stiffness": 0.0}, {"lugre_stiffness": 0.0, "lugre_damping": 0.0}):
        p = replace(body, **lugre)  # no bristle state (the micro-damping, then nothing)
        assert JointPlant(p).build(JointPlant(p).start_values()).na == 1
        compiled, reference = _both(p, x, values=[JointPlant(p).start_values()])
        np.testing.assert_array_equal(compiled, reference)
    start = _spot_start(body)
    p = replace(body, joint_angles_rad=(start, *body.joint_angles_rad[1:]))
    compiled, reference = _both(p, prbs.prbs_codes(0.5, 400) - 60, start)
    np.testing.assert_array_equal(compiled, reference)
    centre, half, flank, _ = p.static_profile
    inside = np.abs(start + reference[0] / (CODES_PER_VOLT * p.pot_v_per_rad) - centre)
    assert (inside < half + flank).any() and not (inside < half + flank).all()


@pytest.mark.slow
def test_whole_records_are_mj_step_bit_for_bit(body):
    """The thesis's 4,095 samples (204.75 s simulated) for five value sets, and a whole
    record through the tight spot."""
    compiled, reference = _both(body, prbs.prbs_codes(0.5, 4095))
    np.testing.assert_array_equal(compiled, reference)
    start = _spot_start(body)
    p = replace(body, joint_angles_rad=(start, *body.joint_angles_rad[1:]))
    compiled, reference = _both(p, prbs.prbs_codes(0.5, 4095) - 60, start)
    np.testing.assert_array_equal(compiled, reference)


def test_where_mj_step_would_reset_the_rollout_says_so_and_the_plant_steps_mujoco(
    body, monkeypatch, tmp_path
):
    """A drive offset torque far beyond the motor's: the acceleration passes MuJoCo's
    bound on the first step, the C says so (None) and the plant's answer is MuJoCo's own
    (which resets the state); at the model's own offset the C answers itself."""
    monkeypatch.chdir(tmp_path)  # MuJoCo's warning goes to MUJOCO_LOG.TXT here
    plant = JointPlant(body, engine="compiled")
    model = plant.build(plant.start_values())
    x = prbs.prbs_codes(0.5, 20)
    volts = plant.armature_voltages(x, CODES_PER_VOLT)
    consts = joint_plant.constants(model, 0.0)
    assert joint_plant.rollout(consts, volts, 50, 1) is not None
    wild = replace(plant.start_values(), drive_offset_v=1e12)
    assert joint_plant.rollout(joint_plant.constants(model, 1e12 * body.torque_per_volt),
                               volts, 50, 1) is None  # fmt: skip
    compiled, reference = _both(body, x, values=[wild])
    np.testing.assert_array_equal(compiled, reference)


def test_the_engine_is_chosen_by_keyword_or_environment(body, monkeypatch):
    monkeypatch.delenv(joint_plant.REFERENCE_ENV, raising=False)
    assert JointPlant(body).engine == "compiled"
    monkeypatch.setenv(joint_plant.REFERENCE_ENV, "mujoco")
    assert JointPlant(body).engine == "mujoco"
    assert JointPlant(body, engine="compiled").engine == "compiled"
    with pytest.raises(ValueError, match="engine 'fast'"):
        JointPlant(body, engine="fast")


def test_a_step_one_ulp_off_mj_step_is_refused_and_mj_steps_own_bits_pass(body, monkeypatch):
    """The first compiled record of a process is checked against ``mj_step`` on its first
    samples: the C's own angles pass (and are not checked again), angles one ulp off are
    one error naming the fix."""
    import mujoco

    from twin.modelling import single_joint

    x = prbs.prbs_codes(0.5, 40)
    plant = JointPlant(body, engine="compiled")
    values = [plant.start_values()]

    def simulate():
        return plant.simulate(values, x, sample_interval_s=0.05, codes_per_volt=CODES_PER_VOLT)

    monkeypatch.setattr(single_joint, "_CHECKED", set())
    simulate()
    assert single_joint._CHECKED == {mujoco.__version__}
    monkeypatch.setattr(single_joint, "_CHECKED", set())
    real = joint_plant.rollout
    monkeypatch.setattr(joint_plant, "rollout", lambda *a: np.nextafter(real(*a), np.inf))
    with pytest.raises(joint_plant.JointPlantBuildError, match="TASROBOT_GREYBOX=mujoco"):
        simulate()
    assert not single_joint._CHECKED

"""Tests of the MJCF model (models/tasrobot0.xml, models/scene.xml) with bare MuJoCo."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from scipy import signal

from twin.mjcf.paths import arm_path, scene_path

J = mujoco.mjtObj.mjOBJ_JOINT
A = mujoco.mjtObj.mjOBJ_ACTUATOR
DC = ("body", "shoulder", "elbow")


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(scene_path()))


def _jid(m, name):
    i = mujoco.mj_name2id(m, J, name)
    assert i >= 0, name
    return i


def _aid(m, name):
    i = mujoco.mj_name2id(m, A, name)
    assert i >= 0, name
    return i


def test_arm_alone_compiles_and_scene_adds_floor_light_camera():
    arm = mujoco.MjModel.from_xml_path(str(arm_path()))
    scene = mujoco.MjModel.from_xml_path(str(scene_path()))
    assert arm.njnt == scene.njnt == 8
    assert scene.nlight >= 1 and scene.ncam >= 1
    assert mujoco.mj_name2id(scene, mujoco.mjtObj.mjOBJ_GEOM, "floor") >= 0


@pytest.mark.parametrize(
    "name, range_deg",
    [("body", 270.0), ("shoulder", 90.0), ("elbow", 90.0), ("pitch", 242 * 0.6), ("roll", 270.0)],
)
def test_joint_ranges(model, name, range_deg):
    lo, hi = model.jnt_range[_jid(model, name)]
    assert math.degrees(hi - lo) == pytest.approx(range_deg, abs=1e-9)


def test_dc_joints_are_mid_range_centred(model):
    for name in DC:
        lo, hi = model.jnt_range[_jid(model, name)]
        assert lo == pytest.approx(-hi, abs=1e-12)


@pytest.mark.parametrize("name", ["body", "shoulder", "elbow", "gripper"])
def test_dc_actuators_are_native_dcmotors(model, name):
    aid = _aid(model, name)
    assert model.actuator_gaintype[aid] == mujoco.mjtGain.mjGAIN_DCMOTOR
    assert model.actuator_biastype[aid] == mujoco.mjtBias.mjBIAS_DCMOTOR


def _numeric(model: mujoco.MjModel, name: str) -> np.ndarray:
    nid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, name)
    assert nid >= 0, name
    adr, size = model.numeric_adr[nid], model.numeric_size[nid]
    return model.numeric_data[adr : adr + size]


def test_dc_joint_friction_is_native_lugre_with_a_static_profile(model):
    for name in DC:
        aid = _aid(model, name)
        # biasprm: cogging amplitude, poles, phase, Coulomb, static, Stribeck velocity
        amp, _, _, coulomb, static, stribeck = model.actuator_biasprm[aid, :6]
        assert amp == 0.0  # no cogging: a conservative torque would distort the step test
        # a geared drive's static level is 1-2 times its Coulomb level (models/README.md);
        # the MJCF holds 6 significant figures, so a ratio of 2 reads up to 2 (1 + 1e-5)
        assert 1.0 <= static / coulomb <= 2.0 * (1 + 1e-5)
        assert stribeck > 0
        centre, half, flank, peak = _numeric(model, f"static_profile_{name}")
        lo, hi = model.jnt_range[_jid(model, name)]
        # the tight spot lies inside the range, clear of the step test's start (10 %)
        assert lo + 0.1 * (hi - lo) <= centre - half - flank and centre + half + flank < 0
        assert peak > 1.5 * static


def test_electrical_time_constants_exceed_timestep(model):
    for name in DC:
        aid = _aid(model, name)
        tau_e = model.actuator_dynprm[aid, 0]  # L/R
        assert tau_e > 5 * model.opt.timestep


def test_keyframes(model):
    step = math.radians(0.6)
    home = model.key("home")
    ref = model.key("wrist_reference")
    qp, qr = model.jnt_qposadr[_jid(model, "pitch")], model.jnt_qposadr[_jid(model, "roll")]
    assert ref.qpos[qp] / step == pytest.approx(100, abs=1e-9)  # Table 7.2a-1
    assert ref.qpos[qr] / step == pytest.approx(150, abs=1e-9)
    for key in (home, ref):
        a, b = key.ctrl[_aid(model, "stepper_a")], key.ctrl[_aid(model, "stepper_b")]
        assert a == pytest.approx(key.qpos[qp] + key.qpos[qr], abs=1e-12)
        assert b == pytest.approx(key.qpos[qp] - key.qpos[qr], abs=1e-12)


def test_names_of_tendon_and_sensors(model):
    t = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, "string")
    # spool, body guide, shoulder pulley, 2 x upper arm, elbow pulley, 2 x forearm, pitch,
    # palm, jaw
    assert model.tendon_num[t] == 11
    for s in ("jaw_opening", "string_tension"):
        assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, s) >= 0


def test_string_slack_with_gripper_closed_in_every_configuration(model):
    d = mujoco.MjData(model)
    t = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, "string")
    top = model.tendon_range[t, 1]
    grid = np.radians(np.linspace(-45, 45, 5))
    for s in grid:
        for e in grid:
            for p in np.linspace(*model.jnt_range[_jid(model, "pitch")], 5):
                mujoco.mj_resetDataKeyframe(model, d, 0)
                d.qpos[model.jnt_qposadr[_jid(model, "shoulder")]] = s
                d.qpos[model.jnt_qposadr[_jid(model, "elbow")]] = e
                d.qpos[model.jnt_qposadr[_jid(model, "pitch")]] = p
                mujoco.mj_fwdPosition(model, d)
                assert d.ten_length[t] < top


def test_five_seconds_of_random_admissible_controls_raise_no_warning(model):
    rng = np.random.default_rng(7)
    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, 0)
    volt = [_aid(model, n) for n in ("body", "shoulder", "elbow", "gripper")]
    sa, sb = _aid(model, "stepper_a"), _aid(model, "stepper_b")
    p_lo, p_hi = model.jnt_range[_jid(model, "pitch")]
    r_lo, r_hi = model.jnt_range[_jid(model, "roll")]
    for _ in range(100):  # 100 x 50 ms
        for aid in volt:
            lo, hi = model.actuator_ctrlrange[aid]
            d.ctrl[aid] = rng.uniform(lo, hi)
        p, r = rng.uniform(p_lo, p_hi), rng.uniform(r_lo, r_hi)
        d.ctrl[sa], d.ctrl[sb] = p + r, p - r
        mujoco.mj_step(model, d, nstep=50)
    assert d.time == pytest.approx(5.0, abs=1e-9)
    assert [w.number for w in d.warning] == [0] * len(d.warning)
    assert np.all(np.isfinite(d.qpos))


def _linear_plant(model, name):
    """K, a, b of eq 4.2-1 from the compiled parameters and the inertia at home."""
    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, 0)
    mujoco.mj_forward(model, d)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, d, full)
    aid, jid = _aid(model, name), _jid(model, name)
    dof = model.jnt_dofadr[jid]
    r_ohm, k_t = model.actuator_gainprm[aid, :2]
    n = model.actuator_gear[aid, 0]
    ind = model.actuator_dynprm[aid, 0] * r_ohm
    inertia = full[dof, dof]  # includes the reflected rotor armature
    damping = model.actuator_damping[aid] * n**2
    lo, hi = model.jnt_range[jid]
    kp = 20.0 / (hi - lo)
    big_k = kp * n * k_t / (inertia * ind)
    a = r_ohm / ind + damping / inertia
    b = (r_ohm * damping + (n * k_t) ** 2) / (inertia * ind)
    return big_k, a, b, kp


@pytest.mark.parametrize("name", DC)
def test_dcmotor_is_the_plant_of_eq_4_2_1(name):
    """Friction off, gravity off: the pot response to a 2 V step is K/(s(s^2+as+b))."""
    spec = mujoco.MjSpec.from_file(str(scene_path()))
    for act in spec.actuators:
        if act.name in DC:
            act.biasprm[:6] = 0.0  # no cogging, no LuGre levels
            act.dynprm[5:7] = 0.0  # no LuGre bristles (stiffness 0 disables LuGre)
            act.actdim = 1  # the current only
    spec.option.gravity = [0.0, 0.0, 0.0]
    m = spec.compile()
    big_k, a, b, kp = _linear_plant(m, name)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    aid, qadr = _aid(m, name), m.jnt_qposadr[_jid(m, name)]
    d.ctrl[aid] = 2.0
    t = np.arange(1, 301) * m.opt.timestep
    y = np.empty_like(t)
    for i in range(len(t)):
        mujoco.mj_step(m, d)
        y[i] = kp * d.qpos[qadr]
    _, y_ref = signal.step(signal.lti([big_k], [1, a, b, 0]), T=t)
    assert np.max(np.abs(y - 2.0 * y_ref)) < 0.01 * np.max(np.abs(2.0 * y_ref))


@pytest.mark.parametrize("name, lo, hi", [("shoulder", 2.0, 3.0), ("elbow", 0.3, 2.0)])
def test_gravity_disturbance_voltage_at_home(model, name, lo, hi):
    """Gravity torque over the stall torque per volt, of the order of Table 5.3-1."""
    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, 0)
    mujoco.mj_forward(model, d)
    aid = _aid(model, name)
    r_ohm, k_t = model.actuator_gainprm[aid, :2]
    per_volt = model.actuator_gear[aid, 0] * k_t / r_ohm
    vd = -d.qfrc_bias[model.jnt_dofadr[_jid(model, name)]] / per_volt
    assert lo <= -vd <= hi  # gravity pulls the arm down (negative), as Table 5.3-1's signs

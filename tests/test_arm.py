"""Tests of the physical twin twin.arm.Arm (ports, differential, string, fixture, state)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from twin.arm import DC_JOINTS, JOINTS, Arm

STEP = math.radians(0.6)


@pytest.fixture
def arm() -> Arm:
    return Arm()


# -- pots ------------------------------------------------------------------------------
@pytest.mark.parametrize("i, range_deg", [(0, 270.0), (1, 90.0), (2, 90.0)])
def test_pot_scale_is_20_v_over_the_range(arm, i, range_deg):
    assert arm.pot_v_per_rad(i) == pytest.approx(20.0 / math.radians(range_deg), rel=1e-12)
    lo, hi = arm.joint_range(DC_JOINTS[i])
    for q, v in ((lo, -10.0), (0.5 * (lo + hi), 0.0), (hi, 10.0)):
        arm.set_joint_angles({DC_JOINTS[i]: q})
        assert arm.pot_voltage(i) == pytest.approx(v, abs=1e-9)


def test_pot_index_is_checked(arm):
    with pytest.raises(ValueError, match="i must be"):
        arm.pot_voltage(3)
    with pytest.raises(ValueError, match="i must be"):
        arm.pot_v_per_rad(-1)


def _acting_drive(arm: Arm) -> list[float]:
    """The DC motors' voltages the next timestep runs on (MuJoCo's delayed ``ctrl``)."""
    m, d = arm.model, arm.data
    return [float(mujoco.mj_readCtrl(m, d, i, d.time, np.zeros(1), 0)[0]) for i in range(3)]


def test_voltages_are_clipped_to_ctrlrange(arm):
    arm.set_armature_voltages(100.0, -100.0, 3.0)
    assert arm.armature_voltages() == (12.8, -12.8, 3.0)
    assert list(arm.data.ctrl[:3]) == [12.8, -12.8, 3.0]
    assert _acting_drive(arm) == [0.0, 0.0, 0.0]  # addition 4: they act a step later
    arm.step()
    assert _acting_drive(arm) == [12.8, -12.8, 3.0]
    arm.set_gripper_voltage(-50.0)
    assert arm.data.ctrl[3] == -12.0


def _wrist_run(arm: Arm, dirs) -> np.ndarray:
    arm.reset()
    q0 = arm.joint_angles()
    for _ in range(10):
        arm.step_steppers(*dirs)
        arm.step(50)  # 20 steps/s
    arm.step(300)
    return arm.joint_angles() - q0


# -- differential wrist (Table 3.2d(iii)-1) ----------------------------------------------
@pytest.mark.parametrize(
    "dirs, d_pitch, d_roll",
    [((1, 1), 1.0, 0.0), ((-1, -1), -1.0, 0.0), ((1, -1), 0.0, 1.0), ((-1, 1), 0.0, -1.0),
     ((1, 0), 0.5, 0.5), ((0, 1), 0.5, -0.5)],
)  # fmt: skip
def test_differential_wrist(arm, dirs, d_pitch, d_roll):
    dq = _wrist_run(arm, dirs)
    assert dq[3] == pytest.approx(10 * d_pitch * STEP, abs=math.radians(0.05))
    assert dq[4] == pytest.approx(10 * d_roll * STEP, abs=math.radians(0.05))
    # the wrist's steps do not move the DC joints: they do what they do at 0 V without them
    still = _wrist_run(arm, (0, 0))
    assert np.allclose(dq[:3], still[:3], atol=math.radians(0.05))


def test_step_angle_comes_from_the_model(arm):
    assert arm.step_angle_rad == pytest.approx(STEP, rel=1e-12)


def test_bad_step_direction(arm):
    with pytest.raises(ValueError, match="dir_b must be -1, 0 or \\+1"):
        arm.step_steppers(1, 2)


# -- gripper and string (§2.1c) ---------------------------------------------------------
def _open(arm: Arm, seconds: float) -> None:
    arm.set_gripper_voltage(12.0)
    arm.step(int(seconds / arm.dt))
    arm.set_gripper_voltage(0.0)
    arm.step(200)


def test_gripper_opens_and_closes_safely(arm):
    assert arm.gripper_pot_voltage() == pytest.approx(0.0, abs=1e-12)
    assert arm.jaw_opening < math.radians(0.5)
    peak = 0.0
    arm.set_gripper_voltage(12.0)
    for _ in range(150):  # 1.5 s, into the open stop
        arm.step(10)
        peak = max(peak, arm.string_tension)
    assert arm.jaw_opening > math.radians(39.0)
    arm.set_gripper_voltage(-12.0)
    for _ in range(300):
        arm.step(10)
        peak = max(peak, arm.string_tension)
    assert arm.jaw_opening < math.radians(0.5)
    assert arm.gripper_pot_voltage() == pytest.approx(0.0, abs=0.01)
    assert 10.0 < peak < arm.damage_threshold_n
    assert not arm.damaged


def test_spool_held_elbow_moved_changes_the_opening(arm):
    _open(arm, 0.75)
    o0 = arm.jaw_opening
    assert math.radians(15) < o0 < math.radians(35)
    arm.set_armature_voltages(0.0, 0.0, 12.0)  # raise the elbow, gripper motor off
    arm.step(300)
    arm.set_armature_voltages(0.0, 0.0, 0.0)
    arm.step(100)
    assert arm.joint_angles()[2] > math.radians(8)
    assert arm.jaw_opening < o0 - math.radians(5)  # this way the string slackens
    assert not arm.damaged


def test_large_move_with_gripper_open_damages_and_latches(arm):
    _open(arm, 0.75)
    arm.set_armature_voltages(0.0, 0.0, -12.0)
    arm.step(10)
    for _ in range(60):
        arm.step(10)
    assert arm.damaged
    assert arm.string_tension > arm.damage_threshold_n
    arm.set_armature_voltages(0.0, 0.0, 12.0)
    arm.step(700)  # back past where it started (the shoulder has sunk a little at 0 V)
    assert arm.string_tension < arm.damage_threshold_n
    assert arm.damaged  # latched
    arm.reset()
    assert not arm.damaged


def test_closed_gripper_survives_any_arm_move(arm):
    for v in (12.0, -12.0):
        arm.set_armature_voltages(v, v, v)
        for _ in range(100):
            arm.step(10)
            assert arm.string_tension == 0.0
    assert not arm.damaged


# -- fixture (§4.5) and gravity -----------------------------------------------------------
@pytest.mark.parametrize("joint", DC_JOINTS)
def test_fixture_removes_gravity_torque_exactly(arm, joint):
    dof = arm.model.jnt_dofadr[mujoco.mj_name2id(arm.model, mujoco.mjtObj.mjOBJ_JOINT, joint)]
    arm.set_joint_angles({"body": 0.7, "shoulder": 0.3, "elbow": -0.4})
    normal = arm.data.qfrc_bias[dof]
    arm.set_fixture(joint)
    assert arm.fixture == joint
    assert abs(arm.data.qfrc_bias[dof]) < 1e-12
    assert np.linalg.norm(arm.model.opt.gravity) == pytest.approx(9.81, rel=1e-12)
    arm.set_fixture(None)
    assert arm.data.qfrc_bias[dof] == pytest.approx(normal, abs=1e-12)
    if joint != "body":
        assert abs(normal) > 0.3  # N m: the shoulder and elbow carry the links


def test_fixture_in_constructor_and_bad_name():
    a = Arm(fixture="elbow")
    assert a.fixture == "elbow"
    with pytest.raises(ValueError, match="joint must be one of"):
        a.set_fixture("pitch")


def test_holds_at_zero_volts_where_static_friction_exceeds_gravity(arm):
    """From rest at 0 V (5 x 5 shoulder/elbow grid): a joint whose static level exceeds its
    gravity voltage by 10 % holds within 0.05°; one whose gravity exceeds its static level
    by 10 % moves (LuGre at stall: friction and gravity compared in armature volts)."""
    from lab.characterise import gravity_voltage

    grid = np.linspace(-0.78, 0.78, 5)
    held = moved = 0
    for s in grid:
        for e in grid:
            arm.reset()
            arm.set_joint_angles({"shoulder": float(s), "elbow": float(e)})
            q0 = arm.joint_angles()
            margin = {
                j: arm.static_friction_v(i) / max(abs(gravity_voltage(arm, j)), 1e-9)
                for i, j in ((1, "shoulder"), (2, "elbow"))
            }
            arm.step(500)
            dq = np.abs(arm.joint_angles() - q0)
            for i, j in ((1, "shoulder"), (2, "elbow")):
                if margin[j] > 1.1:
                    assert dq[i] < math.radians(0.05), (s, e, j)
                    held += 1
                elif margin[j] < 0.9:
                    assert dq[i] > math.radians(0.2), (s, e, j)
                    moved += 1
            assert dq[0] < math.radians(0.05)
    assert held >= 25  # every elbow pose at least


def test_shoulder_released_while_moving_down_settles_to_the_back_emf_limited_speed(arm):
    """At 0 V a moving shoulder is braked by its shorted armature (eq 4.2-1 at V = 0) and its
    Coulomb level: it creeps on at about k·(|Vg| − Vc)/Kp where gravity exceeds the Coulomb
    level, and stops where it does not; far below the 0.6 rad/s of a saturated drive."""
    from lab.characterise import gravity_voltage

    arm.set_armature_voltages(0.0, -12.0, 0.0)
    arm.step(150)
    arm.set_armature_voltages(0.0, 0.0, 0.0)
    arm.step(300)
    v = arm.joint_velocities()[1]
    excess = abs(gravity_voltage(arm, "shoulder")) - arm.coulomb_friction_v(1)
    from calibration.fit import joint_constants
    from calibration.parameters import params_of_model, recover

    j_link, kp, _ = joint_constants("shoulder")
    params = params_of_model(arm.model, "shoulder")
    # the motor's own velocity constant, V/s per V
    k = recover("shoulder", params, j_link=j_link, pot_v_per_rad=kp).k
    expected = -k * max(excess, 0.0) / kp
    assert abs(v) < 0.15
    assert v == pytest.approx(expected, abs=0.03)


def test_static_friction_profile_is_applied_by_step(arm):
    """Twin-side addition 3: the LuGre static level follows the joint angle."""
    m = arm.model
    for i, name in enumerate(DC_JOINTS):
        aid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        nid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_NUMERIC, f"static_profile_{name}")
        centre, half, flank, peak = m.numeric_data[m.numeric_adr[nid] : m.numeric_adr[nid] + 4]
        base = arm.static_friction_v(i, 0.0)
        arm.reset()
        arm.set_joint_angles({name: float(centre + 0.5 * half)})
        arm.step(1)
        assert m.actuator_biasprm[aid, 4] == pytest.approx(peak, rel=1e-12)
        assert arm.static_friction_v(i) > 1.5 * base
        # half-way down the flank: the smoothstep midpoint
        mid = (arm.static_friction_v(i, centre - half) + arm.static_friction_v(i, 0.0)) / 2
        assert arm.static_friction_v(i, centre - half - flank / 2) == pytest.approx(mid, rel=1e-9)
        arm.reset()
        arm.step(1)
        r_ohm, k_t = m.actuator_gainprm[aid, :2]
        assert m.actuator_biasprm[aid, 4] * r_ohm / k_t == pytest.approx(base, rel=1e-12)
    with pytest.raises(ValueError, match="i must be 0"):
        arm.static_friction_v(3)


def test_shoulder_breaks_away_upward_at_home_below_the_lag_networks_first_drive(arm):
    """Through the shoulder's (s+1)/(2.2s+1) a saturated drive starts at 12.3/2.2 = 5.6 V.

    Held at home against gravity, then ramped at 0.5 V/s until the shoulder has moved 0.1°
    (normal orientation): static level + gravity voltage, below that first drive.
    """
    from lab.characterise import gravity_voltage

    gravity = abs(gravity_voltage(arm, "shoulder"))
    need = arm.static_friction_v(1) + gravity
    v = gravity  # held against gravity first (the servo's drive at rest), then ramped
    arm.set_armature_voltages(0.0, v, 0.0)
    arm.step(200)
    q0 = arm.joint_angle(1)
    while abs(arm.joint_angle(1) - q0) < math.radians(0.1):
        v += 0.0005
        arm.set_armature_voltages(0.0, v, 0.0)
        arm.step(1)
    assert v == pytest.approx(need, abs=0.3)
    assert v < 12.3 / 2.2 - 0.3


# -- state ------------------------------------------------------------------------------
def _run(arm: Arm, rng: np.random.Generator, n: int) -> np.ndarray:
    rows = []
    for _ in range(n):
        arm.set_armature_voltages(*rng.uniform(-12, 12, 3))
        arm.set_gripper_voltage(float(rng.choice([-12.0, 0.0, 12.0])))
        arm.step_steppers(int(rng.integers(-1, 2)), int(rng.integers(-1, 2)))
        arm.step(20)
        rows.append(np.concatenate([arm.data.qpos, arm.data.qvel, arm.data.act]))
    return np.array(rows)


def test_snapshot_restore_is_bit_exact(arm):
    rng = np.random.default_rng(3)
    _run(arm, rng, 20)
    snap = arm.snapshot()
    first = _run(arm, np.random.default_rng(5), 30)
    arm.set_fixture("shoulder")
    arm.restore(snap)
    assert arm.fixture is None
    second = _run(arm, np.random.default_rng(5), 30)
    assert np.array_equal(first, second)


def test_reset_keyframes(arm):
    arm.reset("wrist_reference")
    q = arm.joint_angles()
    assert q[3] / STEP == pytest.approx(100, abs=1e-9)
    assert q[4] / STEP == pytest.approx(150, abs=1e-9)
    assert np.array_equal(arm.keyframe_angles("wrist_reference"), q)
    with pytest.raises(ValueError, match="keyframe must be one of"):
        arm.reset("nowhere")


def test_set_joint_angles_checks_range(arm):
    with pytest.raises(ValueError, match="shoulder angle must be in"):
        arm.set_joint_angles({"shoulder": 2.0})
    with pytest.raises(ValueError, match="joint names must be in"):
        arm.set_joint_angles({"wrist": 0.0})


def test_names_and_step_argument(arm):
    assert JOINTS == ("body", "shoulder", "elbow", "pitch", "roll")
    with pytest.raises(ValueError, match="n must be a positive"):
        arm.step(0)
    t0 = arm.time
    arm.step(7)
    assert arm.time == pytest.approx(t0 + 7 * arm.dt, abs=1e-12)


# -- twin-side addition 4: the drive timing --------------------------------------------
def test_a_zero_order_hold_drive_gives_the_exact_sampled_response(tmp_path):
    """The frictionless body, driven by a 50 ms zero-order-hold PRBS of ±8 V through
    `Arm.set_armature_voltages`, sampled every 50 ms, follows the exact ZOH sampling of
    k/(s(T3 s+1)(T4 s+1)) from its own parameters to 0.05 ADC codes RMS (0.014 measured).

    Without the one-timestep hold of twin-side addition 4 this was 0.17 codes, and a fit of
    that record gave T3 9 % short: MuJoCo's step uses the updated current for the velocity
    (mjd_transitionFD shows the voltage-to-velocity term at twice its exact value).
    """
    import re
    import shutil

    from identification.prbs import prbs_codes
    from identification.refinement import zoh_integrator_model
    from identification.validate import simulate
    from twin.mjcf.paths import scene_path

    for f in scene_path().parent.glob("*.xml"):
        shutil.copy(f, tmp_path / f.name)
    robot = tmp_path / "tasrobot0.xml"
    robot.write_text(re.sub(r'\s+lugre="[^"]*"', "", robot.read_text()))
    arm = Arm(tmp_path / "scene.xml", fixture="body")
    m, d = arm.model, arm.data
    aid, dof = m.actuator("body").id, int(m.jnt_dofadr[m.joint("body").id])
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    n, kt, r = (
        float(m.actuator_gear[aid, 0]),
        float(m.actuator_gainprm[aid, 1]),
        float(m.actuator_gainprm[aid, 0]),
    )
    ind = float(m.actuator_dynprm[aid, 0]) * r  # dynprm[0] is L/R
    j, b = full[dof, dof], float(m.dof_damping[dof] + m.actuator_damping[aid] * n * n)
    quad = np.array([ind * j, ind * b + r * j, r * b + n * n * kt * kt])
    t3, t4 = sorted(-1.0 / np.roots(quad / quad[2]).real)
    codes_per_rad = arm.pot_v_per_rad(0) * 204.8
    k = codes_per_rad * n * kt / quad[2]  # codes/s per V
    volts = 8.0 * np.sign(prbs_codes(0.5)[:400])
    q0, y = arm.joint_angle(0), []
    for v in volts:
        y.append((arm.joint_angle(0) - q0) * codes_per_rad)
        arm.set_armature_voltages(float(v), 0.0, 0.0)
        arm.step(50)
    # y_k is read before x_k is applied: the ARX(3,3,1) model's one-sample delay
    exact = simulate(zoh_integrator_model(k, t3, t4, 0.05), volts, initial="zero")
    assert np.sqrt(np.mean((np.asarray(y) - exact) ** 2)) < 0.05


def test_a_new_drive_acts_from_the_second_timestep_and_survives_snapshots(arm):
    """Twin-side addition 4: the first timestep after a change still runs on the old
    voltage; a snapshot taken in between restores the pending voltage too."""
    ref = Arm()
    ref.set_armature_voltages(5.0, 0.0, 0.0)
    ref.step(1)
    ref_q1 = ref.joint_angle(0)
    base = Arm()
    base.step(1)
    assert ref_q1 == base.joint_angle(0)  # nothing yet after one step
    ref.step(9)
    arm.set_armature_voltages(5.0, 0.0, 0.0)
    snap = arm.snapshot()
    arm.set_armature_voltages(0.0, 0.0, 0.0)
    arm.restore(snap)
    arm.step(10)
    assert arm.joint_angle(0) == ref.joint_angle(0) != base.joint_angle(0)


@pytest.mark.parametrize("joint", JOINTS)
def test_joint_inertia_is_the_inverse_dynamics_response_and_leaves_the_state(arm, joint):
    """Arm.joint_inertia (mj_fullM's diagonal) against recursive Newton-Euler: the force
    ``mj_inverse`` needs for a unit acceleration of the joint, minus the bias at rest."""
    pose = {"shoulder": 0.3, "elbow": -0.4}
    before = arm.snapshot()
    inertia = arm.joint_inertia(joint, pose)
    np.testing.assert_array_equal(arm.snapshot().state, before.state)
    m = arm.model
    d = mujoco.MjData(m)
    d.qpos[:] = arm.data.qpos
    for name, q in pose.items():
        d.qpos[arm.qpos_index(name)] = q
    dof = int(m.jnt_dofadr[m.joint(joint).id])
    forces = []
    for acc in (0.0, 1.0):
        d.qvel[:] = 0.0
        d.qacc[:] = 0.0
        d.qacc[dof] = acc
        mujoco.mj_inverse(m, d)
        forces.append(float(d.qfrc_inverse[dof]))
    assert inertia == pytest.approx(forces[1] - forces[0], rel=1e-9)
    assert inertia > 0


def test_qpos_index_and_angles_of_qpos(arm):
    assert arm.nq == arm.model.nq
    arm.set_joint_angles({"shoulder": 0.2, "pitch": arm.joint_range("pitch")[0] + 0.1})
    rows = np.vstack([arm.data.qpos, arm.data.qpos])
    angles = arm.angles_of_qpos(rows)
    assert list(angles) == list(JOINTS)
    np.testing.assert_array_equal(angles["shoulder"], [0.2, 0.2])
    for k, joint in enumerate(JOINTS):
        assert arm.qpos_index(joint) == int(arm.model.joint(joint).qposadr[0])
        assert angles[joint][0] == arm.joint_angles()[k]
    with pytest.raises(ValueError, match="joint must be one of"):
        arm.qpos_index("wrist")
    with pytest.raises(ValueError, match="joint must be one of"):
        arm.joint_inertia("spool")


def test_gripper_voltage_reads_back_the_clipped_setting(arm):
    lo, hi = arm.model.actuator("gripper").ctrlrange
    arm.set_gripper_voltage(1.5)
    assert arm.gripper_voltage == 1.5
    arm.set_gripper_voltage(1e3)
    assert arm.gripper_voltage == float(hi)


def test_step_servo_is_step_pots_and_drive_in_turn_bit_for_bit():
    """`Arm.step_servo` against `step`, `dc_pot_voltages`, `set_armature_voltages` called
    in turn, with a servo that saturates and a start at 0 and 3 steps: identical states."""

    def servo(p0, p1, p2):
        return (-40.0 * p0 + 1.0, 30.0 * p1 - 0.5, 7.0 - 90.0 * p2)

    for first, period, count in ((0, 2, 300), (3, 5, 120), (1, 1, 200)):
        a, b = Arm(), Arm()
        a.step_servo(first, period, count, servo)
        s = first
        for _ in range(count):
            if s > 0:
                b.step(s)
            b.set_armature_voltages(*servo(*b.dc_pot_voltages()))
            s = period
        assert np.array_equal(a.snapshot().state, b.snapshot().state)
        assert a.snapshot().static_steps_left == b.snapshot().static_steps_left
        assert a.armature_voltages() == b.armature_voltages()


def test_a_bound_servo_stepper_called_per_event_is_one_step_servo_call():
    """`Arm.servo_stepper` as the scheduler uses it - one board event per call, across the
    static-friction grid and with steps in between - against one `step_servo` call and
    against `step` with the servo by hand: identical states, friction grid positions and
    drives."""

    def servo(p0, p1, p2):
        return (-40.0 * p0 + 1.0, 30.0 * p1 - 0.5, 7.0 - 90.0 * p2)

    a, b, c = Arm(), Arm(), Arm()
    run = a.servo_stepper(servo)
    for _ in range(250):
        run(2, 2, 1)
    b.step_servo(2, 2, 250, servo)
    for _ in range(250):
        c.step(2)
        c.set_armature_voltages(*servo(*c.dc_pot_voltages()))
    for other in (b, c):
        assert np.array_equal(a.snapshot().state, other.snapshot().state)
        assert a.snapshot().static_steps_left == other.snapshot().static_steps_left
        assert a.armature_voltages() == other.armature_voltages()
    with pytest.raises(ValueError, match="period >= 1"):
        run(0, 0, 1)


def test_a_compiled_model_needs_the_drive_hold_and_the_bare_copy_has_none():
    from twin.arm import compile_arm_model
    from twin.mjcf.paths import scene_path

    with pytest.raises(ValueError, match="drive hold"):
        Arm(model=mujoco.MjModel.from_xml_path(str(scene_path())))
    arm = Arm(model=compile_arm_model(scene_path()))
    assert arm.model_path is None
    with pytest.raises(ValueError, match="model_path"):
        arm.bare_copy()
    arm = Arm()
    arm.set_armature_voltages(3.0, -2.0, 1.0)
    arm.step(7)
    m, d = arm.bare_copy()
    assert m.nhistory == 0 and arm.model.nhistory > 0
    assert np.array_equal(d.qpos, arm.data.qpos) and np.array_equal(d.act, arm.data.act)
    assert np.array_equal(m.actuator_biasprm, arm.model.actuator_biasprm)


def _reference_arm(monkeypatch) -> Arm:
    """An arm on the Python reference of `step` and `set_armature_voltages`."""
    from twin import servo_loop

    monkeypatch.setenv(servo_loop.REFERENCE_ENV, "python")
    arm = Arm()
    monkeypatch.delenv(servo_loop.REFERENCE_ENV)
    return arm


def _arm_bits(arm: Arm) -> tuple:
    snap = arm.snapshot()
    return (
        snap.state.tobytes(),
        arm.data.ctrl.tobytes(),
        arm.model.actuator_biasprm.tobytes(),
        snap.static_steps_left,
        arm.damaged,
    )


def test_the_compiled_step_and_drives_are_the_python_reference_bit_for_bit(monkeypatch):
    """Random drives past both rails, in calls of 1-12 steps across the static-friction
    grid (a tight spot's flank crossed), then the damage latch at a lowered threshold:
    the compiled arm's bits equal the Python reference's after every call."""
    from twin import servo_loop

    python, compiled = _reference_arm(monkeypatch), Arm()
    assert python._step == python._python_step
    assert isinstance(compiled._step.__self__, servo_loop.compiled_module().Loop)
    rng = np.random.default_rng(7)
    grid, levels, clipped = set(), set(), False
    for k in range(300):
        volts = rng.uniform(-20.0, 20.0, 3).tolist() if k % 3 else [1.0, -2, np.float64(0.5)]
        n = int(rng.integers(1, 13))
        for arm in (python, compiled):
            arm.set_armature_voltages(*volts)
            arm.step(n)
        assert _arm_bits(compiled) == _arm_bits(python), f"call {k}: {volts}, {n} steps"
        grid.add(python.snapshot().static_steps_left)
        levels.update(python.snapshot().static_levels)
        clipped |= max(abs(v) for v in volts) > python.voltage_range(0)[1]
    assert grid == set(range(5)) and len(levels) > 3 and clipped
    assert not python.damaged
    for arm in (python, compiled):
        arm.damage_threshold_n = -1.0  # a slack string's 0 N is above it
        arm.step(1)
    assert compiled.damaged and _arm_bits(compiled) == _arm_bits(python)


def test_the_compiled_step_and_drives_refuse_what_the_reference_refuses(monkeypatch):
    """Bad steps and voltages raise as the Python reference does, and a refused voltage
    writes none of the three; the arm's own loop has no servo stretch to run."""
    python, compiled = _reference_arm(monkeypatch), Arm()
    for arm in (python, compiled):
        with pytest.raises(ValueError, match="n must be a positive number of steps, got 0"):
            arm.step(0)
        with pytest.raises(TypeError):
            arm.step(2.0)
        with pytest.raises(TypeError):
            arm.set_armature_voltages(1.0, 2.0, "3")
    compiled.set_armature_voltages(1.0, 2.0, 3.0)
    with pytest.raises(TypeError):
        compiled.set_armature_voltages(-1.0, -2.0, None)
    assert compiled.armature_voltages() == (1.0, 2.0, 3.0)
    with pytest.raises(TypeError, match="no servo channels"):
        compiled._step.__self__.run(0, 2, 1)


def _placed_pair(monkeypatch, joint: str, q: float) -> tuple[Arm, Arm]:
    """The Python reference's arm and the compiled one, each in the fixture at ``q``."""
    pair = (_reference_arm(monkeypatch), Arm())
    for arm in pair:
        arm.set_joint_angles({joint: q})
        arm.set_fixture(joint)
        arm.step(37)  # off the static-friction grid's start
    return pair


@pytest.mark.parametrize("i, joint", list(enumerate(DC_JOINTS)))
def test_the_compiled_ramp_is_the_python_reference_bit_for_bit(monkeypatch, i, joint):
    """The breakaway ramp both ways from one placement: the timestep it moves at and the
    arm's bits equal the reference's; a ramp cut short of the breakaway finds none on
    both; the damage latch at a lowered threshold fires on both."""
    python, compiled = _placed_pair(monkeypatch, joint, 0.1)
    placed = (python.snapshot(), compiled.snapshot())
    found = []
    for sign in (1, -1):
        for arm, snap in zip((python, compiled), placed, strict=True):
            arm.restore(snap)
        got = [arm.ramp_until_moved(i, sign, 0.004, 5000, 1.7e-3) for arm in (python, compiled)]
        assert got[0] == got[1] and got[0] is not None
        assert _arm_bits(compiled) == _arm_bits(python)
        found.append(got[0])
    short = [arm.ramp_until_moved(i, 1, 0.004, 20, 1.7e-3) for arm in (python, compiled)]
    assert short == [None, None] and _arm_bits(compiled) == _arm_bits(python)
    for arm in (python, compiled):
        arm.damage_threshold_n = -1.0
        assert arm.ramp_until_moved(i, -1, 0.004, 3, 1.0) is None
    assert compiled.damaged and _arm_bits(compiled) == _arm_bits(python)
    assert min(found) > 20  # the short ramp stopped before the breakaway


@pytest.mark.parametrize("i, joint", list(enumerate(DC_JOINTS)))
def test_the_compiled_record_is_the_python_reference_bit_for_bit(monkeypatch, i, joint):
    """A driven joint's pot recorded until it passes a bound, then a record that fills
    its arrays: the samples, the index returned and the arm's bits equal the reference's."""
    python, compiled = _placed_pair(monkeypatch, joint, 0.02)
    records = []
    for arm in (python, compiled):
        volts = [0.0, 0.0, 0.0]
        volts[i] = 9.0
        arm.set_armature_voltages(*volts)
        t0, v0 = arm.time, arm.pot_voltage(i)
        t, y = np.zeros(400), np.zeros(400)
        passed = arm.record_pot(i, t, y, t0, v0 + 0.05)
        t2, y2 = np.zeros(30), np.zeros(30)
        full = arm.record_pot(i, t2, y2, t0, -9.5)
        records.append((passed, t.tobytes(), y.tobytes(), full, t2.tobytes(), y2.tobytes()))
    assert records[0] == records[1] and _arm_bits(compiled) == _arm_bits(python)
    assert 1 < records[0][0] < 399 and records[0][3] == 29  # one passed, one filled


def test_the_compiled_drives_refuse_what_the_reference_refuses(monkeypatch):
    """A joint that is not a DC joint, a ramp's bad sign or count and a record's unequal
    arrays raise on both; a record into arrays that are not float64 raises on the loop."""
    python, compiled = _reference_arm(monkeypatch), Arm()
    for arm in (python, compiled):
        with pytest.raises(ValueError, match="i must be 0"):
            arm.ramp_until_moved(3, 1, 0.01, 10, 0.1)
        with pytest.raises(ValueError, match="sign"):
            arm.ramp_until_moved(0, 2, 0.01, 10, 0.1)
        with pytest.raises(ValueError, match="count"):
            arm.ramp_until_moved(0, 1, 0.01, -1, 0.1)
        with pytest.raises(ValueError, match="one equal length"):
            arm.record_pot(0, np.zeros(5), np.zeros(6), 0.0, 1.0)
    with pytest.raises(ValueError, match="float64"):
        compiled.record_pot(
            0, np.zeros(5, dtype=np.float32), np.zeros(5, dtype=np.float32), 0.0, 1.0
        )

"""The twin's constant drive-side torque (twin/drive_offset.py;
docs/thesis-errata.md#drive-offset)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from conftest import offset_scene

from twin.arm import Arm
from twin.drive_offset import MAX_OFFSET_V, NUMERIC


def _run(arm: Arm, volts: tuple[float, float, float], steps: int = 400) -> np.ndarray:
    arm.set_fixture("shoulder")
    arm.set_armature_voltages(*volts)
    arm.step(steps)
    return arm.data.qpos.copy()


def test_without_the_numeric_the_twin_is_unchanged(tmp_path) -> None:
    plain = Arm(offset_scene(tmp_path, None))
    zeros = Arm(offset_scene(tmp_path, (0.0, 0.0, 0.0)))
    assert not np.any(plain.data.qfrc_applied) and not np.any(zeros.data.qfrc_applied)
    np.testing.assert_array_equal(_run(plain, (3.0, -4.0, 5.0)), _run(zeros, (3.0, -4.0, 5.0)))


def test_the_offset_is_the_armature_voltage_whose_stall_torque_it_is(tmp_path) -> None:
    """The torque applied equals the motor's torque held at the offset voltage, at stall."""
    offsets = (0.5, -0.3, 0.8)
    arm = Arm(offset_scene(tmp_path, offsets))
    ref = Arm(offset_scene(tmp_path, None))
    ref.set_fixture("shoulder")
    ref.model.dof_armature[:] += 1e6  # the joints held at stall: no back-emf, whatever friction
    ref.set_armature_voltages(*offsets)
    ref.step(300)  # 0.3 s: the currents have settled (L/R <= 16 ms)
    m = arm.model
    for k, name in enumerate(("body", "shoulder", "elbow")):
        dof = m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)]
        aid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        assert abs(ref.data.qvel[dof]) < 1e-3  # pre-sliding creep only: back-emf < 1 %
        # the dcmotor's states are (LuGre bristle, armature current): motor torque N·K·I
        current = ref.data.act[m.actuator_actadr[aid] + m.actuator_actnum[aid] - 1]
        stall = m.actuator_gear[aid, 0] * m.actuator_gainprm[aid, 1] * current
        assert arm.data.qfrc_applied[dof] == pytest.approx(stall, rel=1e-2), name
        assert np.sign(arm.data.qfrc_applied[dof]) == np.sign(offsets[k])


def test_reset_and_restore_keep_the_torques(tmp_path) -> None:
    arm = Arm(offset_scene(tmp_path, (0.2, -0.2, 0.1)))
    applied = arm.data.qfrc_applied.copy()
    snap = arm.snapshot()
    arm.data.qfrc_applied[:] = 0.0
    arm.restore(snap)
    np.testing.assert_array_equal(arm.data.qfrc_applied, applied)
    arm.data.qfrc_applied[:] = 0.0
    arm.reset("home")
    np.testing.assert_array_equal(arm.data.qfrc_applied, applied)


@pytest.mark.parametrize("values", [(0.1, 0.2), (0.0, 0.0, 2.5), (-3.0, 0.0, 0.0)])
def test_a_bad_numeric_is_refused(tmp_path, values) -> None:
    with pytest.raises(ValueError, match=NUMERIC):
        Arm(offset_scene(tmp_path, values))
    assert MAX_OFFSET_V < 2.5

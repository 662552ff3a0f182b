"""Tests of twin.modelling.variants: the sweeps' changed MJCF copies and the seeded pot noise."""

import mujoco
import numpy as np
import pytest

from twin.mjcf.paths import scene_path
from twin.modelling.altered import ALL_JOINTS, PlantChanges, altered_spec
from twin.modelling.variants import build_twin


def _all(friction=1.0, **factors) -> PlantChanges:
    """A sweep's variant: ``factors`` on every DC joint, ``friction`` the dry friction's."""
    return PlantChanges(joint=ALL_JOINTS, coulomb=friction, static=friction, **factors)


def _model(changes: PlantChanges):
    return altered_spec(changes).compile()


def _arrays(m):
    return {
        n: getattr(m, n)
        for n in dir(m)
        if not n.startswith("_") and isinstance(getattr(m, n), np.ndarray)
    }


def test_no_changes_give_the_scene_bit_for_bit():
    a = _arrays(mujoco.MjModel.from_xml_path(str(scene_path())))
    b = _arrays(_model(PlantChanges(joint=ALL_JOINTS)))
    assert a.keys() == b.keys()
    assert all(np.array_equal(a[k], b[k], equal_nan=True) for k in a)


def test_each_factor_scales_its_own_numbers_and_nothing_else():
    m0 = mujoco.MjModel.from_xml_path(str(scene_path()))
    m = _model(_all(friction=2.0, link_mass=1.5, armature=0.5, motor_constant=1.2))
    np.testing.assert_allclose(m.actuator_biasprm[:3, 3:5], 2.0 * m0.actuator_biasprm[:3, 3:5])
    np.testing.assert_allclose(m.actuator_gainprm[:3, 1], 1.2 * m0.actuator_gainprm[:3, 1])
    np.testing.assert_allclose(m.actuator_armature[:3], 0.5 * m0.actuator_armature[:3])
    moving = slice(2, m.nbody)  # world and base stay, the column and all it carries scale
    np.testing.assert_allclose(m.body_mass[moving], 1.5 * m0.body_mass[moving])
    np.testing.assert_allclose(m.body_inertia[moving], 1.5 * m0.body_inertia[moving])
    assert m.body_mass[1] == m0.body_mass[1]
    np.testing.assert_array_equal(m.actuator_gainprm[:3, 0], m0.actuator_gainprm[:3, 0])


def test_friction_scale_doubles_the_arms_dead_space_everywhere():
    nominal = build_twin(_all()).arm
    rough = build_twin(_all(friction=2.0)).arm
    for i, q in ((0, -1.29591), (0, 0.5), (1, -0.43), (2, 0.2)):  # on and off the tight spots
        assert rough.static_friction_v(i, q) == pytest.approx(2 * nominal.static_friction_v(i, q))


def test_heavier_links_raise_the_body_inertia_in_proportion():
    def body_inertia(twin):
        m, d = twin.arm.model, twin.arm.data
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)
        dof = m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "body")]
        rotor = m.actuator_armature[0] * m.actuator_gear[0, 0] ** 2
        return full[dof, dof] - rotor - m.dof_armature[dof]

    ratio = body_inertia(build_twin(_all(link_mass=2.0))) / body_inertia(build_twin())
    assert ratio == pytest.approx(2.0, rel=1e-9)


def test_pot_noise_is_seeded_and_of_the_asked_size():
    def codes(seed):
        host = build_twin(sensor_noise_v=0.05, noise_seed=seed).host
        return np.array([host.adin(7) for _ in range(400)])

    a, b, c = codes(1), codes(1), codes(2)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert np.std(a) / 204.8 == pytest.approx(0.05, rel=0.15)  # 204.8 codes per volt
    quiet = build_twin().host
    assert len({quiet.adin(7) for _ in range(50)}) == 1


@pytest.mark.parametrize(
    "bad", [{"coulomb": 0.0}, {"link_mass": -1.0}, {"armature": "x"}, {"joint": "wrist"}]
)
def test_bad_changes_are_refused(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        PlantChanges(**bad)
    with pytest.raises(ValueError, match="sensor_noise_v"):
        build_twin(sensor_noise_v=2.0)


def test_a_variants_twin_names_its_own_mjcf_and_runs_on_the_exact_scaled_model():
    """`Arm.model_path` of a scaled twin is the variant's MJCF (what identification records
    carry): it compiles to the scaled model within MuJoCo's 6 printed digits, while the
    twin runs on the exact one; nominal scales name the scene itself."""
    from twin.modelling.variants import variant_mjcf

    scales = _all(friction=2.0, armature=0.5)
    twin = build_twin(scales)
    assert twin.arm.model_path == str(variant_mjcf(scales))
    assert build_twin().arm.model_path == str(scene_path())
    exact = _model(scales)
    written = mujoco.MjModel.from_xml_path(twin.arm.model_path)
    for name in ("actuator_gainprm", "actuator_armature", "numeric_data", "body_mass"):
        np.testing.assert_allclose(getattr(written, name), getattr(exact, name), rtol=1e-5)
        np.testing.assert_array_equal(getattr(twin.arm.model, name)[:], getattr(exact, name))

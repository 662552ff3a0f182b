"""Tests of twin.geometry: geoms, body poses, the string and site paths against hand kinematics."""

import mujoco
import numpy as np
import pytest

from twin.geometry import body_names, body_poses, geom_shapes, site_positions

#: A one-hinge arm: a link 0.3 m long turning about z at 0.1 m up, a site at its tip.
_XML = """
<mujoco>
  <asset><material name="red" rgba="1 0 0 1"/></asset>
  <worldbody>
    <geom type="plane" size="1 1 .1"/>
    <body name="link" pos="0 0 .1">
      <joint name="body" axis="0 0 1"/>
      <geom type="box" size=".1 .02 .03" pos=".15 0 0" material="red"/>
      <geom type="capsule" fromto="0 0 0 .3 0 0" size=".02" rgba="0 1 0 .5"/>
      <site name="tip" pos=".3 0 0"/>
      <body name="hand" pos=".3 0 0">
        <joint name="shoulder" axis="0 1 0"/>
        <geom type="sphere" size=".01"/>
        <site name="grip" pos=".05 0 0"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_string(_XML)


def test_geoms_in_their_body_frames(model):
    shapes = geom_shapes(model)
    assert [s.kind for s in shapes] == ["plane", "box", "capsule", "sphere"]
    assert [s.body for s in shapes] == [0, 1, 1, 2]
    box, capsule = shapes[1], shapes[2]
    np.testing.assert_allclose(box.size, [0.1, 0.02, 0.03], atol=1e-12)
    np.testing.assert_allclose(box.pos, [0.15, 0.0, 0.0], atol=1e-12)
    assert box.rgba == (1.0, 0.0, 0.0, 1.0)  # the material's colour
    assert capsule.rgba == (0.0, 1.0, 0.0, 0.5)
    # the capsule from (0,0,0) to (0.3,0,0): centred at 0.15, half-length 0.15
    np.testing.assert_allclose(capsule.pos, [0.15, 0.0, 0.0], atol=1e-12)
    assert capsule.size[:2] == pytest.approx([0.02, 0.15], abs=1e-12)
    axis = capsule.rotation @ [0.0, 0.0, 1.0]  # its z along the link (either way)
    np.testing.assert_allclose(np.abs(axis), [1.0, 0.0, 0.0], atol=1e-12)
    assert box.vertices is None and box.faces is None
    assert body_names(model) == ["world", "link", "hand"]


def test_body_poses_follow_the_hinges(model):
    angles = np.array([0.0, np.pi / 2, np.pi / 6])
    q = np.column_stack([angles, np.zeros(3)])
    poses = body_poses(model, q)
    assert poses.xpos.shape == (3, 3, 3) and poses.string == []
    # the hand sits 0.3 m out along the link, which turns about z
    hand = np.column_stack([0.3 * np.cos(angles), 0.3 * np.sin(angles), np.full(3, 0.1)])
    np.testing.assert_allclose(poses.xpos[:, 2], hand, atol=1e-12)
    half = angles / 2  # a rotation about z: (cos a/2, 0, 0, sin a/2)
    quat = np.column_stack([np.cos(half), np.zeros(3), np.zeros(3), np.sin(half)])
    np.testing.assert_allclose(poses.xquat[:, 1], quat, atol=1e-12)
    with pytest.raises(ValueError, match=r"qpos must be \(T, 2\)"):
        body_poses(model, np.zeros((2, 3)))


def test_site_paths_with_offsets_on_the_joints(model):
    q = np.zeros((3, 2))
    off = np.array([[np.pi / 2, 0.0], [0.0, np.pi / 2], [np.nan, 0.0]])
    path = site_positions(model, q, "grip", off, joints=("body", "shoulder"))
    # turned a quarter about z: the grip on +y; pitched a quarter about y: 5 cm down
    np.testing.assert_allclose(path[0], [0.0, 0.35, 0.1], atol=1e-12)
    np.testing.assert_allclose(path[1], [0.3, 0.0, 0.05], atol=1e-12)
    assert np.all(np.isnan(path[2]))  # a row with no offset yet
    np.testing.assert_allclose(
        site_positions(model, q[:1], "tip", joints=("body",)), [[0.3, 0.0, 0.1]], atol=1e-12
    )
    with pytest.raises(ValueError, match="no site 'jaw'"):
        site_positions(model, q, "jaw")


def test_the_string_path_is_its_sites_without_the_pulley():
    xml = """
    <mujoco><worldbody>
      <site name="a" pos="0 0 0"/><site name="b" pos=".1 0 0"/><site name="c" pos="0 .2 0"/>
      <body name="m" pos="0 0 .5"><joint name="slide" type="slide" axis="0 0 1"/>
        <geom type="sphere" size=".01" mass="1"/><site name="d" pos="0 0 0"/></body>
    </worldbody>
    <tendon><spatial name="string">
      <site site="a"/><site site="b"/><pulley divisor="2"/><site site="c"/><site site="d"/>
    </spatial></tendon></mujoco>
    """
    model = mujoco.MjModel.from_xml_string(xml)
    q = np.array([[0.0], [0.25]])
    poses = body_poses(model, q, "string")
    assert len(poses.string) == 2
    for row, path in zip(q[:, 0], poses.string, strict=True):
        want = [[0, 0, 0], [0.1, 0, 0], [0, 0.2, 0], [0, 0, 0.5 + row]]
        np.testing.assert_allclose(path, want, atol=1e-12)
    assert body_poses(model, q, "no_such_tendon").string == []
    assert body_poses(model, q).string == []

"""Tests of twin.mjcf.numerics: the one reader of the MJCF's <custom><numeric> elements."""

import mujoco

from twin.mjcf.numerics import numeric_values
from twin.mjcf.paths import scene_path

XML = """<mujoco><custom>
  <numeric name="one" data="1.5"/>
  <numeric name="three" data="-0.25 0 2e-3"/>
</custom><worldbody/></mujoco>"""


def test_values_by_name_and_none_when_absent() -> None:
    m = mujoco.MjModel.from_xml_string(XML)
    assert numeric_values(m, "one") == [1.5]
    assert numeric_values(m, "three") == [-0.25, 0.0, 0.002]
    assert numeric_values(m, "missing") is None


def test_the_projects_scene_has_its_tight_spots() -> None:
    m = mujoco.MjModel.from_xml_path(str(scene_path()))
    for joint in ("body", "shoulder", "elbow"):
        values = numeric_values(m, f"static_profile_{joint}")
        assert values is not None and len(values) == 4, joint
        assert all(isinstance(v, float) for v in values)

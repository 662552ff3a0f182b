"""The direction figures of Tables 5.2-1, 5.2-2, 5.3-1 and 5.2-3 (calibration/directional.py;
docs/thesis-errata.md#directional-gains, #drive-offset, #table-5-3-1-elbow)."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest
from conftest import offset_scene

import thesis
from calibration import directional as dr
from controllers.compensation.loop_sim import LoopOptions, simulate_step
from controllers.compensation.plants import thesis_joint
from lab.steptest import step_metrics
from tasrobot.output import json_ready
from twin.labmaster import CODES_PER_VOLT
from twin.mjcf.paths import scene_path

#: Table 5.2-2's k pairs read as one k and a constant drive offset (V at the armature):
#: slope± = k·(±Q± + V_o) (docs/thesis-errata.md#drive-offset).
OFFSETS_V = (-0.128, -0.142, -0.257)


def test_the_step_gains_are_table_5_4_1_minimum_gains() -> None:
    """63 / 36 / 36: the dead-space minimum of eq. 5.4-1 (the body's 62 with the printed Kb;
    the shoulder's and elbow's corrected from 18, docs/thesis-errata.md#min-gain-36)."""
    assert [dr.step_gain(j) for j in thesis.DC_JOINTS] == [63.0, 36.0, 36.0]


def test_table_5_2_3_is_reproduced_within_15_percent() -> None:
    """The thesis's own simulation, through the project's loop simulation: every slope and
    overshoot within 15 % (the Table 5.5-1 gains give the body 1.4 % overshoot, 40 % off)."""
    for joint in thesis.DC_JOINTS:
        s, o = thesis.TABLE_5_2_3_SLOPES[joint], thesis.TABLE_5_2_3_OVERSHOOT_PCT[joint]
        for volts, slope_ref, os_ref in ((5.0, s.pos, o.pos), (-5.0, s.neg, o.neg)):
            step = dr._simulated_step(joint, volts)
            assert step.ramp_slope_v_per_s == pytest.approx(slope_ref, rel=0.15), (joint, volts)
            assert step.overshoot_pct == pytest.approx(os_ref, rel=0.15), (joint, volts)
    opts = LoopOptions(compensated=False, disturbance=False)
    table_gain = simulate_step(thesis_joint("body"), 5.0, duration_s=dr.DURATION_S, options=opts)
    assert table_gain.characteristics.overshoot_pct > 1.3


def test_the_twins_slope_measurement_is_exact_on_the_thesis_plant() -> None:
    """The thesis's plant sampled as the twin's host samples it (5 ms, 12-bit codes) and
    measured with the twin's smoothing gives the exact linear-portion slope to 0.5 %."""
    for joint in thesis.DC_JOINTS:
        for volts in (5.0, -5.0):
            opts = LoopOptions(compensated=False, disturbance=False)
            r = simulate_step(thesis_joint(joint), volts, duration_s=dr.DURATION_S,
                              options=opts, gain=dr.step_gain(joint))  # fmt: skip
            t, c = r.t[::5], np.round(r.c[::5] * CODES_PER_VOLT) / CODES_PER_VOLT
            got = step_metrics(
                t, c, reference_v=volts, start_v=0.0, kb_v_per_deg=0.2, smooth_s=dr.SLOPE_SMOOTH_S
            ).ramp_slope_v_per_s
            assert got == pytest.approx(r.characteristics.ramp_slope_v_per_s, rel=5e-3)


@pytest.fixture(scope="module")
def details() -> list[dr.DirectionalDetails]:
    return dr.measure_details(None)


@pytest.mark.parametrize(
    "joint",
    [
        "body",
        pytest.param(
            "shoulder",
            marks=pytest.mark.xfail(
                strict=True,
                reason="from home the shoulder's steps miss the tight spot the calibration's "
                "ramp from 10 % of the range crosses: k +5.1 % "
                "(docs/decisions.md#directional-tight-spot)",
            ),
        ),
        "elbow",
    ],
)
def test_the_twins_velocity_constants_meet_table_5_2_2(details, joint) -> None:
    """The calibration's target: the average k within 5 % of Table 5.2-2's."""
    d = next(d for d in details if d.joint == joint)
    assert d.q_pos_v == thesis.SATURATION_V[d.joint].pos
    assert d.q_neg_v == thesis.SATURATION_V[d.joint].neg
    assert d.k_avg == pytest.approx(thesis.PLANTS[d.joint].k, rel=0.05), d.joint


def test_the_details_are_json_by_name(details) -> None:
    d = json.loads(json.dumps(json_ready(details[0].to_dict())))
    assert d["fixture_up"]["ramp_slope_v_per_s"] == details[0].fixture_up.ramp_slope_v_per_s
    assert d["k_avg"] == details[0].k_avg and d["joint"] == "body"
    assert d["normal_up"] is None and d["vd_up_v"] is None


def _no_tight_spot_scene(tmp_path) -> str:
    """The project's scene with each DC joint's position-dependent static friction flat."""
    spec = mujoco.MjSpec.from_file(str(scene_path()))
    for joint in thesis.DC_JOINTS:
        num = spec.numeric(f"static_profile_{joint}")
        data = list(num.data)
        data[3] = float(spec.actuator(joint).biasprm[4])
        num.data = data
    path = tmp_path / "flat.xml"
    path.write_text(spec.to_xml())
    return str(path)


def test_without_an_offset_the_twins_asymmetry_is_its_tight_spot(tmp_path) -> None:
    """With the tight spots flat, a symmetric friction leaves k− / k+ − 1 below 1 %
    (Table 5.2-2: 2.2 / 2.3 / 4.3 %); the −5 V steps from home cross the tight spot
    (docs/decisions.md#directional-tight-spot)."""
    for d in dr.measure_details(_no_tight_spot_scene(tmp_path)):
        assert abs(d.k_asymmetry) < 0.01, d.joint


def test_figures_carry_the_tables_and_the_measurements(details) -> None:
    figs = dr.figures(details)
    by_key = {f.key: f for f in figs}
    assert len(by_key) == len(figs) == 7 * 3 + 4 * 2 + 4 * 3
    for d in details:
        j = d.joint
        t = thesis.TABLE_5_2_2_K[j]
        assert (by_key[f"step_k.{j}.up"].thesis, by_key[f"step_k.{j}.down"].thesis) == (
            t.pos,
            t.neg,
        )
        assert (
            by_key[f"step_k.{j}.up"].twin == d.k_up and by_key[f"step_k.{j}.down"].twin == d.k_down
        )
        assert by_key[f"step_overshoot.{j}.down"].thesis == thesis.TABLE_5_2_1_OVERSHOOT_PCT[j].neg
        assert by_key[f"simulated_slope.{j}.up"].thesis == thesis.TABLE_5_2_3_SLOPES[j].pos
    for j in ("shoulder", "elbow"):
        vd = thesis.DISTURBANCE_V[j]
        assert (by_key[f"vd.{j}.up"].thesis, by_key[f"vd.{j}.down"].thesis) == (vd.pos, vd.neg)
    assert "vd.body.up" not in by_key
    assert {f.weight for f in figs if f.source == "Table 5.2-3"} == {0.0}
    reweighted = dr.figures(details, dr.WEIGHTS.replace(simulated=2.0))
    assert {f.weight for f in reweighted if f.source == "Table 5.2-3"} == {2.0}
    assert [f.twin for f in reweighted] == [f.twin for f in figs]
    assert all(f.unit and f.scale > 0 for f in figs)


def test_vd_is_the_thesis_deduction_from_the_slopes(details) -> None:
    """Vd = slope / k_avg − (±Q), §5.3: on Table 5.3-1's own shoulder row that gives the
    printed −1.73 / −2.98 (its elbow row does not: docs/thesis-errata.md#table-5-3-1-elbow)."""
    k = thesis.PLANTS["shoulder"].k
    s, q = thesis.TABLE_5_3_1_SLOPES["shoulder"], thesis.SATURATION_V["shoulder"]
    assert s.pos / k - q.pos == pytest.approx(thesis.DISTURBANCE_V["shoulder"].pos, abs=0.02)
    assert s.neg / k + q.neg == pytest.approx(thesis.DISTURBANCE_V["shoulder"].neg, abs=0.02)
    e, qe = thesis.TABLE_5_3_1_SLOPES["elbow"], thesis.SATURATION_V["elbow"]
    k_e = thesis.PLANTS["elbow"].k
    assert abs(e.pos / k_e - qe.pos - thesis.DISTURBANCE_V["elbow"].pos) > 0.15
    for d in details:
        if d.normal_up is not None:
            assert d.vd_up_v == pytest.approx(d.normal_up.ramp_slope_v_per_s / d.k_avg - d.q_pos_v)
            assert d.vd_up_v < 0 and d.vd_down_v < 0  # gravity pulls the links down


def test_a_drive_offset_gives_table_5_2_2_its_direction_dependence(tmp_path, details) -> None:
    """The twin-side offset of Table 5.2-2's size adds to k− / k+ what slope± = k(±Q± + V_o)
    predicts (within 15 % of the prediction, over the tight spot's own asymmetry:
    docs/decisions.md#directional-tight-spot), and shifts both Vd of Table 5.3-1 by V_o
    (within 0.1 V)."""
    shifted = dr.measure_details(offset_scene(tmp_path, OFFSETS_V))
    for plain, d, vo in zip(details, shifted, OFFSETS_V, strict=True):
        predicted = (1.0 - vo / d.q_neg_v) / (1.0 + vo / d.q_pos_v) - 1.0
        assert d.k_asymmetry - plain.k_asymmetry == pytest.approx(predicted, rel=0.15), d.joint
        if d.normal_up is not None:
            # within 0.1 V: the Stribeck friction's level moves with the speed V_o changes
            assert d.vd_up_v - plain.vd_up_v == pytest.approx(vo, abs=0.1)
            assert d.vd_down_v - plain.vd_down_v == pytest.approx(vo, abs=0.1)
        # it barely moves the overshoots: Table 5.2-1's asymmetry is not this mechanism
        assert abs(d.fixture_up.overshoot_pct - plain.fixture_up.overshoot_pct) < 1.0


def _friction_scene(tmp_path, coulomb_scale: float, spot_deg: float | None) -> str:
    """The elbow's Coulomb level scaled, or its static tight spot moved to ``spot_deg``."""
    spec = mujoco.MjSpec.from_file(str(scene_path()))
    act = spec.actuator("elbow")
    act.biasprm[3] *= coulomb_scale
    act.biasprm[4] = max(act.biasprm[4], act.biasprm[3])
    num = spec.numeric("static_profile_elbow")
    data = list(num.data)
    if spot_deg is not None:
        data[:3] = [np.radians(spot_deg), 0.02, 0.05]
    data[3] = max(data[3], act.biasprm[4])
    num.data = data
    path = tmp_path / f"c{coulomb_scale}_{spot_deg}.xml"
    path.write_text(spec.to_xml())
    return str(path)


def test_friction_in_motion_or_at_the_target_does_not_remove_the_elbows_overshoot(
    tmp_path, details
) -> None:
    """Table 5.2-1's elbow 0 % (+5 V): a tight spot at the target (its Coulomb level raised
    with its static one) either leaves the overshoot or stops the joint short of the
    target, never near 0 %; twice the calibrated Coulomb level costs k > 8 %
    and leaves > 4 % overshoot (docs/thesis-errata.md#table-5-2-1-overshoot)."""
    plain = next(d for d in details if d.joint == "elbow").fixture_up
    spot = dr._twin_step(_friction_scene(tmp_path, 1.0, 22.5), "elbow", 5.0, True)
    assert abs(spot.overshoot_pct) > 4.0
    heavy = dr._twin_step(_friction_scene(tmp_path, 2.0, None), "elbow", 5.0, True)
    assert heavy.overshoot_pct > 4.0
    assert heavy.ramp_slope_v_per_s < 0.92 * plain.ramp_slope_v_per_s


def test_bad_joints_are_refused() -> None:
    with pytest.raises(ValueError):
        dr.measure_details(None, ("pitch",))
    with pytest.raises(ValueError):
        dr.measure_figures(None, ())

"""Tests of tasrobot.demo.compensators: the demo's design stage and where its plants come from."""

from __future__ import annotations


def test_design_joints_summary_and_recording():
    from tasrobot.demo.compensators import design_joints
    from twin import Twin

    class Rec:
        def __init__(self):
            self.paths = []

        def series(self, path, times, values, name=None):
            assert len(times) == len(values)
            self.paths.append(path)

        def log_arm(self, model, times, qpos, entity="arm"):
            assert len(times) == len(qpos)
            self.paths.append("arm")

    rec = Rec()
    summary = design_joints(Twin(), rec, duration_s=4.0, identify=False)
    assert set(summary) == {"body", "shoulder", "elbow"}
    assert summary["body"]["twin_step"]["rise_time_s"] > 0
    assert "design/elbow/twin_deg" in rec.paths and "arm" in rec.paths


def test_an_unusable_identified_model_falls_back_to_the_thesis_plant_and_says_why():
    from types import SimpleNamespace

    from controllers.compensation.plants import thesis_joint
    from tasrobot.demo.compensators import plant_for

    # a complex pair with a negative damping ratio: joint_from_identified refuses it
    form = SimpleNamespace(k=1.0, T3=None, T4=None, wn=5.0, zeta=-0.2)
    unusable = SimpleNamespace(form=form, step_test_k=2.0)
    jd, note = plant_for("body", {"body": unusable}, identify=False, samples=None)
    assert jd == thesis_joint("body")
    assert note.startswith("thesis (the identified model is unusable: wn_rad_s and zeta")
    jd, note = plant_for("body", {"elbow": unusable}, identify=False, samples=None)
    assert (jd, note) == (thesis_joint("body"), "thesis")
    usable = SimpleNamespace(form=SimpleNamespace(k=1.0, T3=0.01, T4=0.2), step_test_k=2.0)
    jd, note = plant_for("body", {"body": usable}, identify=False, samples=None)
    assert (jd.k, jd.ta_s, jd.tb_s) == (2.0, 0.01, 0.2)
    assert note == jd.source and note.startswith("identified on the twin")

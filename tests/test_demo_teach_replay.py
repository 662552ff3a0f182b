"""Tests of tasrobot.demo.teach_replay: the demo's teach-and-replay stage in a folder."""

from __future__ import annotations

import json


def test_teach_compile_replay_in_a_workdir(tmp_path) -> None:
    from tasrobot.demo.teach_replay import teach_compile_replay

    steps = []
    out = teach_compile_replay(
        workdir=tmp_path,
        cycles=3,
        rrd=tmp_path / "demo.rrd",
        progress=lambda d, t: steps.append((d, t)),
    )
    assert out["teach"]["n_taught"] == 8
    assert out["compile"]["points_per_section"] == [5, 2, 5]
    rep = out["replay"]
    assert rep["cycles"] == 3 and not rep["damage"] and rep["gripper_ok"]
    assert max(rep["goal_error_deg"]) < 1.0
    assert (tmp_path / "demo.rrd").exists() and (tmp_path / "BUFFER.JOB").exists()
    assert steps[-1] == (5.0, 5.0)
    json.dumps(out)

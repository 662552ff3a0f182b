"""The calibration's experiments as tasks (calibration/plan.py): the same figures either way."""

import pytest

from calibration import measured
from calibration import plan as plans
from parallel.cluster import start_client


def _per_joint(model_path, joints):
    """A fake per-joint source: one 'figure' per joint (its name and the model)."""
    return [f"{j}@{model_path}" for j in joints]


def test_a_plan_splits_per_joint_the_steps_per_run_and_the_arm_once():
    joints = ("body", "elbow")
    parts = plans.plan((_per_joint, measured.step_figures, measured.replay_figures), None, joints)
    assert [len(p.calls) for p in parts] == [1, 1, 6, 6, 1]
    assert parts[2].calls[0] == (measured.step_run, (None, "body", -4.5, 5.0))
    assert parts[-1].calls == ((measured.replay_figures, (None, joints)),)
    fake = plans.plan((_per_joint,), "m.xml", joints)
    assert plans.measure(fake, plans.serial_map) == _per_joint("m.xml", joints)


def test_the_dask_map_gives_the_serial_figures(dask_scheduler):
    """Two cheap sources of the committed model, here and as tasks on the shared cluster."""
    sources = (measured.gravity_figures, measured.ramp_figures)
    parts = plans.plan(sources, None, ("body", "elbow"))
    here = plans.measure(parts, plans.serial_map)
    client, _ = start_client(1, dask_scheduler)
    try:
        done = []
        there = plans.measure(parts, plans.dask_map(client, done.append))
    finally:
        client.close()
    assert there == here and len(done) == 4
    assert here == [f for s in sources for j in ("body", "elbow") for f in s(None, (j,))]


@pytest.mark.slow
def test_the_split_steps_give_step_figures(dask_scheduler):
    """The six ±5 V steps as six tasks join to `step_figures`'s figures, bit for bit."""
    client, _ = start_client(1, dask_scheduler)
    try:
        parts = plans.plan((measured.step_figures,), None, ("elbow",))
        there = plans.measure(parts, plans.dask_map(client))
    finally:
        client.close()
    assert there == measured.step_figures(None, ("elbow",))

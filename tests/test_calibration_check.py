"""The calibration's check (calibration/check.py): its plan, its count, its runner."""

import functools

import pytest

from calibration import check, measured
from calibration import plan as plans
from calibration.figure import Figure
from thesis import DC_JOINTS


def _one_figure(model_path, joints):
    """A fake source: one figure per joint, its value the joint's position in the arm."""
    return [
        Figure(f"fake.{j}", "test", j, None, "-", 1.0, float(DC_JOINTS.index(j)), 1.0)
        for j in joints
    ]


def test_the_tasks_counted_are_every_call_and_each_shared_run_once():
    """Per joint: the ramps, the dead-space and gravity calls, the identification's
    figures on the joint's record, and its steps' join on one run per step; then the
    replay once, the estimator's figures (on the same records) and the direction figures
    per joint."""
    steps = len(measured.step_grid())
    per_joint = 4 + 1 + 1 + steps  # four calls, the join; the record; the steps
    whole = 1 + 2 * len(DC_JOINTS)
    assert check.check_tasks() == len(DC_JOINTS) * per_joint + whole
    assert check.check_tasks(("elbow",)) == per_joint + 3


def test_the_check_measures_its_sources_here_and_counts_each_run(monkeypatch):
    """With fake sources (the real ones: test_cli_calibrate's slow test): the figures in
    the plan's order, a progress tick per run, the committed model's text."""
    monkeypatch.setattr(check, "FIT_SOURCES", (_one_figure,))
    monkeypatch.setattr(check, "REPORT_SOURCES", (_one_figure,))
    ticks = []
    cal = check.check(("body", "elbow"), progress=ticks.append)
    assert [f.key for f in cal.figures] == ["fake.body", "fake.elbow"] * 2
    assert cal.fits == () and len(ticks) == check.check_tasks(("body", "elbow")) == 4
    assert cal.objective == pytest.approx(4.0)  # each residual (twin - 1) / 1 is -1 or +1
    assert '<dcmotor name="elbow"' in cal.text
    with pytest.raises(ValueError, match="joint must be one of"):
        check.check(("wrist",))


def test_the_runner_is_serial_for_one_worker_and_the_given_clients_otherwise():
    with check.runner(1) as run:
        assert run is plans.serial_map
    with check.runner(1, print) as run:
        assert isinstance(run, functools.partial) and run.keywords == {"done": print}
    submitted = []

    class Client:
        def submit(self, fn, *args, pure, priority, key):
            submitted.append(args)
            raise RuntimeError("submitted")

    with check.runner(5, client=Client()) as run:  # no cluster of its own started
        with pytest.raises(RuntimeError, match="submitted"):
            run([(len, (plans.Of(len, ((),)),))])
    assert submitted == [(len, ((),))]

"""The calibration's experiments as tasks (calibration/plan.py): the same figures either way."""

import operator
import random

import pytest

from calibration import estimator_checks, measured
from calibration import plan as plans
from parallel.cluster import start_client


def _per_joint(model_path, joints):
    """A fake per-joint source: one 'figure' per joint (its name and the model)."""
    return [f"{j}@{model_path}" for j in joints]


def test_a_plan_splits_per_joint_the_steps_per_run_and_the_arm_once():
    """Per joint one call; a joint's steps one join of an Of per step of the grid."""
    joints = ("body", "elbow")
    parts = plans.plan((_per_joint, measured.step_figures, measured.replay_figures), None, joints)
    assert [len(p.calls) for p in parts] == [1, 1, 1, 1, 1]
    fn, args = parts[2].calls[0]
    runs = [plans.Of(measured.step_run, (None, "body", *step)) for step in measured.step_grid()]
    assert fn is plans.step_join and args == (None, "body", *runs)
    assert args[2] == plans.Of(measured.step_run, (None, "body", -4.5, 5.0))
    assert parts[-1].calls == ((measured.replay_figures, (None, joints)),)
    assert plans.runs_of([c for p in parts for c in p.calls]) == 5 + 2 * len(runs)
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


def _shared_calls() -> list:
    """Two calls on one random draw (equal Ofs are one: so are their results) and one on
    another."""
    draw = plans.Of(random.uniform, (0.0, 1.0))
    other = plans.Of(random.uniform, (2.0, 3.0))
    return [(operator.pos, (draw,)), (operator.add, (draw, 1.0)), (operator.pos, (other,))]


def _check_shared(results: list) -> None:
    assert 0.0 <= results[0] <= 1.0 and 2.0 <= results[2] <= 3.0
    assert results[1] == pytest.approx(results[0] + 1.0, abs=1e-12)


def test_an_of_argument_runs_once_for_every_call_taking_it(dask_scheduler):
    """Here and as a task the calls' tasks wait for (the calls' own futures count)."""
    _check_shared(plans.serial_map(_shared_calls()))
    runs = list(plans.serial_runs(_shared_calls()))
    assert [(fn, is_of) for fn, _, _, is_of in runs] == [
        (random.uniform, True),
        (operator.pos, False),
        (operator.add, False),
        (random.uniform, True),
        (operator.pos, False),
    ]
    assert runs[1][2] == runs[0][2] and runs[4][2] == runs[3][2] != runs[0][2]
    done = []
    assert plans.serial_map([(operator.neg, (2,))] * 3, done.append) == [-2] * 3 and done == [1] * 3
    done = []
    _check_shared(plans.serial_map(_shared_calls(), done.append))
    assert len(done) == 5
    client, _ = start_client(1, dask_scheduler)
    try:
        done = []
        _check_shared(plans.dask_map(client, done.append)(_shared_calls()))
    finally:
        client.close()
    assert len(done) == 5 == plans.runs_of(_shared_calls())  # the Ofs' tasks count too


def test_the_identification_and_the_estimator_share_each_joints_record():
    """One §4.7 experiment per joint feeds both sources' figures (a plan of both)."""
    joints = ("body", "elbow")
    parts = plans.plan(
        (measured.identification_figures, estimator_checks.measure_figures), None, joints
    )
    records = [args[0] for p in parts for _, args in p.calls]
    assert records[:2] == records[2:] and records[0] != records[1]
    assert records[1] == plans.Of(measured.identification_record, (None, "elbow"))
    assert [fn for p in parts for fn, _ in p.calls] == [
        measured.identification_record_figures,
    ] * 2 + [estimator_checks.record_figures] * 2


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


def test_the_longest_experiments_get_the_highest_priorities(monkeypatch):
    """`plans.priority` follows `LONGEST_FIRST` (through a wrapper's ``__wrapped__``),
    unlisted functions last; the dask map hands each call's and each Of's priority over."""
    ranks = [plans.priority(fn) for fn in plans.LONGEST_FIRST]
    assert ranks == sorted(ranks, reverse=True) and min(ranks) > 0 == plans.priority(len)
    assert plans.priority(measured.replay_figures) > plans.priority(measured.step_run)

    class Wrapped:
        def __init__(self):
            self.__wrapped__ = measured.replay_figures

    assert plans.priority(Wrapped()) == plans.priority(measured.replay_figures)
    seen = {}

    class Client:
        def submit(self, fn, *args, pure, priority, key):
            seen["of"] = priority
            return "future"

    def map_ordered(client, fn, tasks, *, done, priorities, inputs, names):
        seen["calls"], seen["inputs"], seen["names"] = list(priorities), inputs, names
        return [None] * len(tasks)

    monkeypatch.setattr("parallel.cluster.map_ordered", map_ordered)
    record = plans.Of(measured.identification_record, (None, "elbow"))
    calls = [(measured.identification_record_figures, (record,)), (measured.step_run, ())]
    plans.dask_map(Client())(calls)
    assert seen["of"] == plans.priority(measured.identification_record) == len(plans.LONGEST_FIRST)
    assert seen["calls"] == [plans.priority(fn) for fn, _ in calls]
    assert seen["inputs"] == ["future"]  # the record's task, counted as it finishes
    assert seen["names"] == [plans.JOIN, plans.RUN]  # a call on the record; one on nothing


def test_a_task_is_its_functions_name_imported_where_first_called():
    """Equal to its function and to a task of the same name, pickled as the name, its
    function imported at the first use; a name without a module is refused."""
    import pickle

    task = plans.Task("calibration.measured:step_grid")
    assert task == measured.step_grid and measured.step_grid == task
    assert task == plans.MEASURED.step_grid and hash(task) == hash(plans.MEASURED.step_grid)
    assert task != measured.step_run and task != plans.MEASURED.step_run and task != 3
    assert pickle.loads(pickle.dumps(task)) == task and b"step_grid" in pickle.dumps(task)
    assert task() == measured.step_grid() and task.function is measured.step_grid
    assert plans.priority(plans.MEASURED.step_run) == plans.priority(measured.step_run) > 0
    ((fn, _, value, _),) = plans.serial_runs([(plans.Task("operator:neg"), (2,))])
    assert fn is operator.neg and value == -2  # run here: the function itself yielded
    with pytest.raises(ValueError, match="module:function"):
        plans.Task("step_grid")


def test_planning_the_check_imports_no_experiment():
    """In a fresh process: the check's plan made and counted without python-control,
    scipy.signal, the laboratory procedures or the identification (the workers import
    them); resolving one of its tasks there imports what it runs on."""
    import subprocess
    import sys

    heavy = ("control", "scipy.signal", "lab.steptest", "identification.workflow", "pandas")
    code = (
        "import sys\n"
        "from calibration import check\n"
        "assert check.check_tasks() > 0\n"
        f"print(*[m for m in {heavy!r} if m in sys.modules])\n"
        "check.REPORT_SOURCES[1].function\n"
        f"print(*[m for m in {heavy!r} if m in sys.modules])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    planned, ran = out.stdout.splitlines()
    assert planned == "" and "scipy.signal" in ran.split()


def test_a_held_result_is_unwrapped_for_the_call_taking_it():
    held = plans._held(operator.add, (2, 3))
    assert isinstance(held, plans.Held) and held.value == 5
    assert plans._call(operator.sub, (held, 1)) == 4

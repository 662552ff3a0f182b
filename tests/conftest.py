"""Fixtures shared across the test files: a DC joint's parameters and the friction-free
§4.7 record of it, the MJCF's own forward kinematics of the gripper centre, one Dask
cluster for the whole run, the example session's 5-cycle replay (§7); and how ``make
test``'s parallel workers share out the files.

Starting a ``LocalCluster`` costs seconds of process start; the sweep tests that only
need *a* cluster to run rows on share this one (started on first use, closed at the end
of the run) through ``run_sweep(..., scheduler=...)`` / ``tasrobot sweep --scheduler``.
Tests of the embedded cluster itself (how ``sweep.engine`` starts and closes one) start
their own.

``make test`` runs the suite on two pytest-xdist workers with ``--dist loadgroup``:
:func:`pytest_collection_modifyitems` puts each test file in one ``xdist_group`` (so a
file's module fixtures, a full-twin identification or a notebook run, are built once, on
one worker) and every file that uses the shared cluster in one group (so the cluster
starts once); so do the files that share the example replay. A test's own
``xdist_group`` mark is kept. The costliest groups (``FIRST_GROUPS``) are handed out
first, in that order (:func:`pytest_configure` keeps xdist from reordering them), so that
the two workers finish together instead of one running a costly group alone at the end.
Every process of the run uses one BLAS thread (:data:`BLAS_THREADS`).

Small helpers two test files share (a blueprint's views, a scene with drive offsets, a
file its reader refuses at a line) are here too; a test file imports them with ``from
conftest import ...``.
"""

from __future__ import annotations

import os

#: One BLAS thread in every process of the run (the workers, the commands' subprocesses,
#: the notebook kernels, the cluster's workers inherit it), set before numpy loads
#: OpenBLAS: the suite already runs a process per core, and OpenBLAS's own threads on top
#: of them spin against each other (a least-squares fit's small SVDs cost many times their
#: single-thread CPU).
BLAS_THREADS = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
for _name, _value in BLAS_THREADS.items():
    os.environ.setdefault(_name, _value)

from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import NamedTuple  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

#: A body joint's parameters (SI; pot 20 V over 270°; G_id 16), as
#: :func:`identification.experiment.twin_parameters` gives them.
BODY_PARAMS = {
    "gear": 500.0,
    "motor_constant_nm_per_a": 0.0375572,
    "resistance_ohm": 20.0,
    "inductance_h": 0.303816,
    "inertia_kg_m2": 1.2,
    "damping_nms_per_rad": 1.25,
    "pot_v_per_rad": 20 / np.radians(270),
    "identification_gain": 16.0,
}


def repository_python_files(root: Path, skip: set[str]) -> list[Path]:
    """Every ``.py`` file under ``root`` but in its top-level folders named in ``skip`` or
    starting with a dot (``.venv``, ``.git``: never walked into), sorted."""
    tops = [p for p in root.iterdir() if p.name not in skip and not p.name.startswith(".")]
    paths = [p for top in tops for p in ([top] if top.is_file() else top.rglob("*.py"))]
    return sorted(p for p in paths if p.suffix == ".py")


def walk_blueprint(node):
    """Every view and container below a Rerun blueprint node (depth first)."""
    yield node
    for c in getattr(node, "contents", None) or []:
        yield from walk_blueprint(c)


def blueprint_plots(node) -> dict:
    """The time-series views below a blueprint node, by name."""
    import rerun.blueprint as rrb

    return {v.name: v for v in walk_blueprint(node) if isinstance(v, rrb.TimeSeriesView)}


def offset_scene(tmp_path: Path, values) -> str:
    """Path of a copy of the project's scene (``tmp_path/scene.xml``) with the drive offsets
    (V, one a DC joint; :mod:`twin.drive_offset`) set to ``values`` (None: unedited)."""
    import mujoco

    from twin.drive_offset import NUMERIC
    from twin.mjcf.paths import scene_path

    spec = mujoco.MjSpec.from_file(str(scene_path()))
    if values is not None:
        num = spec.add_numeric()
        num.name = NUMERIC
        num.data = list(values)
    path = tmp_path / "scene.xml"
    path.write_text(spec.to_xml())
    return str(path)


def refused_at_line(read: Callable, path: Path, text: str, error: type, problem: str, line: int):
    """Write ``text`` to ``path`` and read it with ``read``: it must raise ``error`` (whose
    ``line`` names the line) matching the regex ``problem``, with the message naming the
    file and the line (``"FILE, line N: problem"``, a job file's and a session's form)."""
    path.write_text(text)
    with pytest.raises(error, match=problem) as info:
        read(path)
    assert info.value.line == line
    assert f"{path}, line {line}: " in str(info.value)


@pytest.fixture
def body_params() -> dict:
    """A fresh copy of :data:`BODY_PARAMS`."""
    return dict(BODY_PARAMS)


@pytest.fixture(scope="session")
def linear_record() -> Callable:
    """``linear_record(n, params=BODY_PARAMS, drive=1.0)``: an ADC-quantised record of the
    joint's linear model (ZOH at T = 0.05 s) under the first ``n`` codes of the 0.5 V
    PRBS, the armature seeing ``drive`` × the DAC's code; ``params`` are its
    ``twin_parameters``."""
    from identification import prbs, refinement, validate, workflow
    from identification.record_file import ExperimentRecord

    def make(n: int, params: dict | None = None, drive: float = 1.0) -> ExperimentRecord:
        params = dict(BODY_PARAMS) if params is None else params
        lin = workflow.linearised_model(params)
        truth = refinement.zoh_integrator_model(lin.k, lin.T3, lin.T4, 0.05)
        x = prbs.prbs_codes(0.5, n)
        y = np.round(validate.simulate(truth, drive * x.astype(float), initial="zero"))
        return ExperimentRecord(
            "body", x, y.astype(int), 25000, 2, 0.5, requested_samples=n, twin_parameters=params
        )

    return make


#: Session fixtures too costly to build once per worker: every test file that asks for one
#: joins the xdist group of that fixture's name.
class GripperFk:
    """The ``grip_centre`` site of the scene at five joint angles, by MuJoCo itself (the
    reference the Cartesian jog is checked against, not the jog's own arm model)."""

    def __init__(self):
        import mujoco

        from twin.mjcf.paths import scene_path

        self._mujoco = mujoco
        self.m = mujoco.MjModel.from_xml_path(str(scene_path()))
        self.d = mujoco.MjData(self.m)
        names = ("body", "shoulder", "elbow", "pitch", "roll")
        self.adr = [self.m.joint(n).qposadr[0] for n in names]
        self.site = self.m.site("grip_centre").id

    def __call__(self, pose) -> np.ndarray:
        """x, y, z (m) of body, shoulder, elbow, pitch, roll (rad)."""
        self.d.qpos[self.adr] = pose
        self._mujoco.mj_kinematics(self.m, self.d)
        return self.d.site_xpos[self.site].copy()


@pytest.fixture(scope="session")
def gripper_fk() -> GripperFk:
    return GripperFk()


SHARED_FIXTURES = ("dask_scheduler", "example_replay")

#: The groups costliest in CPU first (down to a few seconds), sent to the workers before all
#: others, which follow in collection order: ``--dist loadgroup`` hands out groups in the
#: order of the collection (pytest_configure keeps it), each to the first worker free, so
#: the costly ones are spread over both workers early and the last handed out are small.
#: The order is the one measured with the suite's CPU per group (docs/development.md says
#: how to measure it).
FIRST_GROUPS = (
    "tests/test_notebooks.py",
    "dask_scheduler",
    "tests/test_cli_calibrate.py",
    "tests/test_assess.py",
    "tests/test_greybox.py",
    "tests/test_coverage.py",
    "tests/test_bench_identification.py",
    "tests/test_calibration_fit.py",
    "tests/test_cli_bad_input.py",
    "tests/test_demo.py",
    "tests/test_sweep_runs.py",
    "tests/test_calibration_estimator_checks.py",
    "tests/test_boundaries.py",
    "tests/test_calibration_measured.py",
    "tests/test_cli.py",
    "tests/test_workflow.py",
    "tests/test_cli_identify.py",
    "tests/test_calibration_directional.py",
    "tests/test_model_classes.py",
    "tests/test_spline.py",
    "tests/test_single_joint.py",
    "example_replay",
    "tests/test_pendant_tui.py",
    "tests/test_frequency_study.py",
    "tests/test_design.py",
    "tests/test_findings.py",
    "tests/test_steptest.py",
    "tests/test_fuzz_readers.py",
    "tests/test_layout.py",
    "tests/test_demo_teach_replay.py",
    "tests/test_thesis_data.py",
    "tests/test_viz_recording.py",
    "tests/test_programs.py",
    "tests/test_arm.py",
    "tests/test_docs_rules.py",
    "tests/test_docs_references.py",
    "tests/test_pendant.py",
    "tests/test_subspace.py",
)


def pytest_configure(config: pytest.Config) -> None:
    """Keep the collection's order of the groups for ``--dist loadgroup``.

    pytest-xdist reorders the groups by their number of tests, most first, unless told
    ``--no-loadscope-reorder``: that sends the costly groups of a few tests (the notebooks,
    a calibration check) to the end, where one runs alone while the other worker idles.

    Parameters
    ----------
    config : pytest.Config
        The run's configuration; its ``loadscopereorder`` option (xdist's) is turned off.
    """
    if hasattr(config.option, "loadscopereorder"):
        config.option.loadscopereorder = False


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Group the tests for ``--dist loadgroup``: by file, a shared fixture's users as one.

    Parameters
    ----------
    config : pytest.Config
        The run's configuration: without the xdist plugin nothing is marked.
    items : list of pytest.Item
        The collected tests; each without an ``xdist_group`` mark gets one.
    """
    if not config.pluginmanager.hasplugin("xdist"):
        return
    shared: dict = {}
    for item in items:
        used = [f for f in SHARED_FIXTURES if f in getattr(item, "fixturenames", ())]
        if used:
            shared.setdefault(item.path, used[0])
    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            group = shared.get(item.path, item.nodeid.split("::")[0])
            item.add_marker(pytest.mark.xdist_group(group))
    first = {name: rank for rank, name in enumerate(FIRST_GROUPS)}
    items.sort(key=lambda item: first.get(_group(item), len(first)))


def _group(item: pytest.Item) -> str:
    """The name of the item's ``xdist_group``."""
    return item.get_closest_marker("xdist_group").args[0]


#: Workers of the shared cluster: one per core of the two-core CI machine.
SHARED_WORKERS = 2

#: The shared cluster while it runs (closed once, by :func:`_close_shared_cluster`).
_SHARED_CLUSTER: dict = {}


@pytest.fixture(scope="session")
def dask_scheduler():
    """Address (``tcp://...``) of a ``LocalCluster`` of ``SHARED_WORKERS`` single-thread
    worker processes started the way ``sweep.engine`` starts its own (fork server), with
    the workers' statistical profiler off (the tests read no profile; it samples every
    worker thread while they idle)."""
    import dask
    from distributed import LocalCluster

    from sweep.engine import WORKER_START_METHOD

    config = {
        "distributed.worker.multiprocessing-method": WORKER_START_METHOD,
        "distributed.worker.profile.enabled": False,
    }
    with dask.config.set(config):
        cluster = LocalCluster(
            n_workers=SHARED_WORKERS,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=50,
        )
    _SHARED_CLUSTER["cluster"] = cluster
    try:
        yield cluster.scheduler_address
    finally:
        _close_shared_cluster()


def _close_shared_cluster() -> None:
    cluster = _SHARED_CLUSTER.pop("cluster", None)
    if cluster is not None:
        cluster.close()


def pytest_runtest_teardown(item: pytest.Item, nextitem: pytest.Item | None) -> None:
    """Close the shared cluster as soon as its group is done on this worker.

    Under ``make test`` the cluster's users are one ``xdist_group``, run together on one
    worker: when the next test is of another group, none of them is left, and the idle
    cluster (its processes' event loops and heartbeats) would cost CPU to the end of the
    run. Without groups (one process) it lives to the end of the session.

    Parameters
    ----------
    item, nextitem : pytest.Item
        The test just run and the one after it on this worker (None: the last).
    """
    if "cluster" not in _SHARED_CLUSTER or nextitem is None:
        return
    mark, after = item.get_closest_marker("xdist_group"), nextitem.get_closest_marker("xdist_group")
    if mark is not None and mark.args[0] == "dask_scheduler":
        if after is None or after.args[0] != "dask_scheduler":
            _close_shared_cluster()


class ExampleReplay(NamedTuple):
    """The example session taught, compiled and replayed (see :func:`example_replay`)."""

    work: Path  #: the folder of PICK.DAT and BUFFER.JOB
    learned: object  #: the teach run's result
    job: object  #: the compiled job
    report: object  #: the compiler's report
    result: object  #: the replay's result
    twin: object  #: the twin the replay ran on


@pytest.fixture(scope="session")
def example_replay(tmp_path_factory) -> ExampleReplay:
    """The example session (``EXAMPLE_SESSION``) taught into PICK.DAT, compiled and replayed
    5 cycles on the twin, once for the run (read it, don't change it)."""
    from controllers.trajectory.replay import EXAMPLE_SESSION, compile_recording, replay, teach

    work = tmp_path_factory.mktemp("replay")
    learned, _ = teach(EXAMPLE_SESSION, work / "PICK.DAT", overwrite=True)
    job, report, job_path = compile_recording(work / "PICK.DAT")
    result, twin = replay(job_path, cycles=5)
    return ExampleReplay(work, learned, job, report, result, twin)

"""Every figure of the calibration on a model as it is, without a fit (§4.7, §5.2-5.5, §8.1).

The figures the fit reads (`FIT_SOURCES`) and those reported beside them
(`REPORT_SOURCES`) are named here (`calibration.plan.Task`), not imported: the process
that runs :func:`check` plans the experiments and hands them to an embedded Dask cluster
(`parallel.cluster`), and only the workers import the twin, the laboratory procedures and
the identification that run them (docs/decisions.md#calibration-start-up). The result is
a :class:`Calibration` with no fits, as `calibration.fit.calibrate` reports one with them.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass
from functools import partial
from pathlib import Path

from calibration import WORKER_MODULES
from calibration import plan as plans
from calibration.figure import Figure, objective
from thesis import DC_JOINTS

__all__ = [
    "Calibration",
    "FIT_SOURCES",
    "REPORT_SOURCES",
    "check",
    "check_plan",
    "check_tasks",
]

_MEASURED = plans.MEASURED
#: Figure sources of the fit, each ``(model_path, joints) -> list[Figure]`` (one joint
#: at a time; `calibration.measured`). Sources of other modules join here with one line.
FIT_SOURCES: tuple[plans.Source, ...] = (
    _MEASURED.ramp_figures,
    _MEASURED.identification_figures,
    _MEASURED.deadspace_figures,
    _MEASURED.gravity_figures,
    _MEASURED.step_figures,
)
#: Sources measured once on the calibrated model (the whole arm) and reported with it.
#: The thesis's own estimator (§4.7, `calibration.estimator_checks`) and the direction
#: figures (Tables 5.2-1..3, 5.3-1, `calibration.directional`) are reported, not fitted:
#: quantisation and the PRBS set the first (docs/thesis-errata.md#rls-quantisation), the
#: drive offset the second's asymmetry.
REPORT_SOURCES: tuple[plans.Source, ...] = (
    _MEASURED.replay_figures,
    plans.Task("calibration.estimator_checks:measure_figures"),
    plans.Task("calibration.directional:measure_figures"),
)


@dataclass(frozen=True)
class Calibration:
    """The model text, each joint's fit (`calibration.fit.JointFit`; none for a check)
    and the whole-arm figures."""

    text: str
    fits: tuple
    arm_figures: tuple[Figure, ...]

    @property
    def figures(self) -> tuple[Figure, ...]:
        """Every figure of the calibration, joint by joint, then the whole arm's."""
        return tuple(f for fit in self.fits for f in fit.figures) + self.arm_figures

    @property
    def objective(self) -> float:
        """The one objective over every figure (`calibration.figure.objective`)."""
        return objective(self.figures)


def check_plan(joints: tuple[str, ...], model_path: Path | None) -> list[plans.Part]:
    """The check's parts: `FIT_SOURCES` joint by joint, then `REPORT_SOURCES` on all.

    Parameters
    ----------
    joints
        DC joints, in order.
    model_path
        MJCF scene, None for the project's.

    Returns
    -------
    list of calibration.plan.Part
        In the order of the figures.
    """
    parts = []
    for joint in joints:
        parts.extend(plans.plan(FIT_SOURCES, model_path, (joint,)))
    return parts + plans.plan(REPORT_SOURCES, model_path, joints)


def check_tasks(joints: tuple[str, ...] = DC_JOINTS) -> int:
    """The experiments :func:`check` runs on ``joints``, each shared record once (for a
    progress bar: `calibration.plan.runs_of`).

    Parameters
    ----------
    joints
        DC joints.

    Returns
    -------
    int
        The number of tasks.
    """
    return plans.runs_of([c for p in check_plan(joints, None) for c in p.calls])


@contextmanager
def runner(workers: int, done: Callable[[int], None] | None = None, client=None):
    """A map of the calibration's calls (`calibration.plan`): on ``client``'s cluster if
    given, else on an embedded one of ``workers`` processes, here for one worker.

    Parameters
    ----------
    workers
        Worker processes (1: the calls run here, one by one).
    done
        ``done(1)`` as each task finishes, or None.
    client
        A ``distributed.Client`` the caller started (and closes), or None.

    Yields
    ------
    callable
        ``run(calls) -> results``.
    """
    if client is not None:
        yield plans.dask_map(client, done)
    elif workers <= 1:
        yield plans.serial_map if done is None else partial(plans.serial_map, done=done)
    else:
        from parallel.cluster import embedded_client

        with embedded_client(workers, preload=WORKER_MODULES) as started:
            yield plans.dask_map(started, done)


def check(
    joints: tuple[str, ...] = DC_JOINTS,
    *,
    model_path: Path | None = None,
    progress: Callable[[int], None] | None = None,
    workers: int = 1,
    client=None,
) -> Calibration:
    """Every figure of `FIT_SOURCES` and `REPORT_SOURCES` on a model as it is (no fit).

    Parameters
    ----------
    joints
        DC joints.
    model_path
        MJCF scene, None for the project's.
    progress
        ``progress(1)`` as each of the :func:`check_tasks` experiments finishes, or None.
    workers
        Worker processes of an embedded cluster (one: the experiments run here).
    client
        A ``distributed.Client`` already started (``workers`` is then not read), or None.

    Returns
    -------
    Calibration
        The model's text and its figures (no fits).
    """
    for joint in joints:
        if joint not in DC_JOINTS:
            raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    parts = check_plan(joints, model_path)
    with runner(workers, progress, client) as run:
        figures = plans.measure(parts, run)
    from twin.mjcf.paths import scene_path

    scene = scene_path() if model_path is None else Path(model_path)
    return Calibration((scene.parent / "tasrobot0.xml").read_text(), (), tuple(figures))

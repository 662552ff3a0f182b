"""Fixtures shared across the test files: one Dask cluster for the whole run.

Starting a ``LocalCluster`` costs seconds of process start; the sweep tests that only
need *a* cluster to run rows on share this one (started on first use, closed at the end
of the run) through ``run_sweep(..., scheduler=...)`` / ``tasrobot sweep --scheduler``.
Tests of the embedded cluster itself (how ``sweep.engine`` starts and closes one) start
their own.
"""

from __future__ import annotations

import pytest

#: Workers of the shared cluster: one per core of the two-core CI machine.
SHARED_WORKERS = 2


@pytest.fixture(scope="session")
def dask_scheduler():
    """Address (``tcp://...``) of a ``LocalCluster`` of ``SHARED_WORKERS`` single-thread
    worker processes started the way ``sweep.engine`` starts its own (fork server)."""
    import dask
    from distributed import LocalCluster

    from sweep.engine import WORKER_START_METHOD

    with dask.config.set({"distributed.worker.multiprocessing-method": WORKER_START_METHOD}):
        cluster = LocalCluster(
            n_workers=SHARED_WORKERS,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=50,
        )
    try:
        yield cluster.scheduler_address
    finally:
        cluster.close()

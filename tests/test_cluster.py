"""The shared Dask cluster (parallel/cluster.py): tasks in order, a failure re-raised."""

import operator

import pytest

from parallel.cluster import map_ordered, start_client


def _fail(x):
    raise ArithmeticError(f"task {x} failed")


def test_tasks_come_back_in_the_order_of_their_arguments(dask_scheduler):
    client, cluster = start_client(1, dask_scheduler)
    assert cluster is None
    try:
        seen = []
        args = [(k, 10 - k) for k in range(8)]
        out = map_ordered(client, operator.sub, args, done=seen.append)
        assert out == [a - b for a, b in args] and seen == [1] * 8
        with pytest.raises(ArithmeticError, match="task 3 failed"):
            map_ordered(client, _fail, [(3,)])
    finally:
        client.close()


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="workers must be >= 1"):
        start_client(0)
    with pytest.raises(ValueError, match="cannot reach the Dask scheduler"):
        start_client(1, "tcp://127.0.0.1:9")


def test_the_fork_server_is_told_to_import_the_preloaded_modules(monkeypatch):
    """The preload joins Dask's list (``distributed`` stays first), once per module."""
    from multiprocessing import forkserver

    from parallel.cluster import _preload_fork_server

    server = forkserver._forkserver
    monkeypatch.setattr(server, "_preload_modules", list(server._preload_modules))
    _preload_fork_server(("twin.system", "json"))
    _preload_fork_server(("twin.system",))
    listed = server._preload_modules
    assert listed[0] == "distributed" and listed.count("twin.system") == 1 and "json" in listed


def test_the_embedded_clusters_workers_run_without_dasks_profiler():
    import dask

    from parallel.cluster import embedded_client

    assert dask.config.get("distributed.worker.profile.enabled") is True  # Dask's default
    with embedded_client(1) as client:
        (enabled,) = client.run(dask.config.get, "distributed.worker.profile.enabled").values()
    assert enabled is False


def test_the_fork_server_starts_at_once_with_the_modules_to_preload():
    """In a fresh process (this one's fork server may run already): started, with the
    modules on its preload list."""
    import subprocess
    import sys

    code = (
        "import multiprocessing.forkserver as f\n"
        "assert f._forkserver._forkserver_pid is None\n"
        "from parallel.cluster import start_fork_server\n"
        "start_fork_server(('json',))\n"
        "print(f._forkserver._forkserver_pid is not None, f._forkserver._preload_modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    started, modules = out.stdout.split(" ", 1)
    assert started == "True" and "'json'" in modules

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
    """The preload is ``distributed`` and the modules asked for, once each, not Dask's
    list of every optional package installed; Dask then leaves it as set."""
    from multiprocessing import forkserver

    import dask
    import distributed.utils

    from parallel.cluster import _keep_preload, _preload_fork_server

    server = forkserver._forkserver
    monkeypatch.setattr(server, "_preload_modules", list(server._preload_modules))
    monkeypatch.setattr(distributed.utils, "_forkserver_preload_set", False)
    _preload_fork_server(("twin.system", "json", "twin.system"))
    assert server._preload_modules == ["distributed", "twin.system", "json"]
    _keep_preload()
    with dask.config.set({"distributed.worker.multiprocessing-method": "forkserver"}):
        distributed.utils.get_mp_context()
        assert server._preload_modules == ["distributed", "twin.system", "json"]
        monkeypatch.setattr(distributed.utils, "_forkserver_preload_set", False)
        distributed.utils.get_mp_context()  # Dask's own list, without the flag
    assert "twin.system" not in server._preload_modules


def test_the_embedded_clusters_workers_run_without_dasks_profiler():
    import dask

    from parallel.cluster import EMBEDDED_CONFIG, embedded_client

    assert dask.config.get("distributed.worker.profile.enabled") is True  # Dask's default
    assert dask.config.get("distributed.admin.tick.interval") != "1s"
    with embedded_client(1) as client:
        (enabled,) = client.run(dask.config.get, "distributed.worker.profile.enabled").values()
        (tick,) = client.run(dask.config.get, "distributed.admin.tick.interval").values()
    assert enabled is False and tick == "1s"
    for key in EMBEDDED_CONFIG:  # each a key of Dask's own configuration, not a typo
        dask.config.get(key)


def _sigint_and_plugins(dask_worker):
    import signal

    return signal.getsignal(signal.SIGINT) == signal.SIG_IGN, sorted(dask_worker.plugins)


def test_workers_from_a_fork_server_started_otherwise_are_told_to_ignore_ctrl_c(monkeypatch):
    """Silent where not needed (a fresh process's own fork server: the next test), the
    plugin fires where it is: a fork server this module did not start ignoring Ctrl-C."""
    from parallel import cluster

    monkeypatch.setattr(cluster, "_server_ignores_ctrl_c", False)
    with cluster.embedded_client(1) as client:
        ((ignored, plugins),) = client.run(_sigint_and_plugins).values()
    assert ignored is True and "tasrobot-ignore-ctrl-c" in plugins


def test_the_fork_server_starts_at_once_with_the_modules_to_preload(tmp_path):
    """In a fresh process (this one's fork server may run already): started, with the
    modules on its preload list, ignoring Ctrl-C while it imports them (a Ctrl-C among
    its imports printed their traceback); this process still handles Ctrl-C, and has not
    imported ``distributed`` itself. A cluster's worker forked from it ignores Ctrl-C
    without being told by the plugin."""
    import os
    import signal
    import subprocess
    import sys
    import time

    seen = tmp_path / "sigint.txt"
    (tmp_path / "sigint_probe.py").write_text(
        "import pathlib, signal\n"
        f"pathlib.Path({str(seen)!r}).write_text(str(signal.getsignal(signal.SIGINT)))\n"
    )
    code = (
        "import sys, time, signal\n"
        "import multiprocessing.forkserver as f\n"
        "assert f._forkserver._forkserver_pid is None\n"
        "from parallel.cluster import start_fork_server\n"
        "start_fork_server(('sigint_probe',))\n"
        "handled = signal.getsignal(signal.SIGINT) is signal.default_int_handler\n"
        "print(f._forkserver._forkserver_pid is not None, handled, 'distributed' in sys.modules,"
        " f._forkserver._preload_modules)\n"
        "from parallel.cluster import embedded_client\n"
        "from test_cluster import _sigint_and_plugins\n"
        "if __name__ == '__main__':\n"
        "    with embedded_client(1) as client:\n"
        "        print(*client.run(_sigint_and_plugins).values())\n"
    )
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), *sys.path]))
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    )
    first, worker = out.stdout.splitlines()
    started, handled, imported, modules = first.split(" ", 3)
    assert started == "True" and handled == "True" and imported == "False"
    assert "'sigint_probe'" in modules
    assert worker.startswith("(True, ") and "tasrobot-ignore-ctrl-c" not in worker  # inherited
    deadline = time.time() + 30  # the server imports its list after the call returns
    while not seen.exists() and time.time() < deadline:
        time.sleep(0.05)
    assert seen.read_text() == str(signal.SIG_IGN)


def test_tasks_are_submitted_highest_priority_first_under_their_names(monkeypatch):
    """Dask hands out a group's first tasks as they arrive: those are the highest
    priorities; each key is its name and a unique suffix (its Dask group is the name)."""
    from distributed.utils import key_split

    from parallel.cluster import task_key

    submitted = []

    class Future:
        def __init__(self, value, key):
            self.value, self.key, self.status = value, key, "finished"

        def done(self):
            return True

        def result(self):
            return self.value

    class Client:
        def submit(self, fn, *args, pure, priority, key):
            submitted.append((args, priority, key))
            return Future(fn(*args), key or f"k{len(submitted)}")

        def cancel(self, futures):
            pass

    monkeypatch.setattr("distributed.as_completed", iter)  # every future is done
    args, ranks = [(1,), (2,), (3,)], [0, 5, 1]
    out = map_ordered(Client(), operator.neg, args, priorities=ranks, names=["a", "b", "a"])
    assert out == [-1, -2, -3]
    assert [(a, p) for a, p, _ in submitted] == [((2,), 5), ((3,), 1), ((1,), 0)]
    assert [key_split(k) for _, _, k in submitted] == ["b", "a", "a"]
    assert (
        task_key("x") != task_key("x")
        and key_split(task_key("calibration_run")) == "calibration_run"
    )


def test_the_fork_server_starts_with_one_blas_thread_and_leaves_this_process_as_it_was(
    tmp_path,
):
    """In a fresh process without the suite's BLAS setting: the fork server (and so every
    worker forked from it) imports numpy with one OpenBLAS thread, as Dask means its
    workers to run, and MuJoCo without OpenGL; the process that started it keeps its own
    environment."""
    import os
    import subprocess
    import sys
    import time

    seen = tmp_path / "blas.txt"
    (tmp_path / "blas_probe.py").write_text(
        "import os, pathlib\n"
        "import numpy as np\n"
        "np.linalg.svd(np.ones((64, 8)))\n"  # OpenBLAS is loaded and has run
        "import mujoco\n"
        f"pathlib.Path({str(seen)!r}).write_text(os.environ.get('OPENBLAS_NUM_THREADS', '')"
        " + ' ' + str(hasattr(mujoco, 'GLContext')))\n"
    )
    code = (
        "import os\n"
        "from parallel.cluster import FORK_SERVER_ENVIRON, start_fork_server\n"
        "start_fork_server(('blas_probe',))\n"
        "print([os.environ.get(k) for k in FORK_SERVER_ENVIRON])\n"
    )
    from parallel.cluster import FORK_SERVER_ENVIRON

    env = {k: v for k, v in os.environ.items() if k not in FORK_SERVER_ENVIRON}
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), *sys.path])
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    )
    assert out.stdout.strip() == str([None] * len(FORK_SERVER_ENVIRON))
    deadline = time.time() + 30
    while not (seen.exists() and seen.read_text()) and time.time() < deadline:
        time.sleep(0.05)
    assert seen.read_text() == "1 False"  # one BLAS thread; MuJoCo without OpenGL

"""An embedded Dask cluster for independent experiments, and tasks mapped onto it.

The sweeps (:mod:`sweep.engine`) and the calibration (:mod:`calibration.fit`) both run
many independent twin experiments; this module is the part they share, below both
layers: :func:`start_client` (an embedded ``LocalCluster``, one process per worker and
one thread each, since the twin's boards are Python and hold the GIL; or an existing
scheduler) and :func:`map_ordered` (tasks submitted at once, results in the order of
their arguments). The embedded cluster's workers are forked from a fork server
(:data:`WORKER_START_METHOD`, docs/decisions.md#sweep-overhead) and ignore Ctrl-C (the
process that owns the cluster handles it and closes the cluster): the fork server starts
ignoring it (:func:`start_fork_server`), which its forks inherit; only workers forked from
a fork server started otherwise are told to by a worker plugin.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager

__all__ = [
    "EMBEDDED_CONFIG",
    "FORK_SERVER_BASE",
    "FORK_SERVER_ENVIRON",
    "WORKER_START_METHOD",
    "check_scheduler_address",
    "embedded_client",
    "map_ordered",
    "start_client",
    "start_fork_server",
    "task_key",
]

#: How the embedded cluster's nannies start their worker processes: forked from a
#: fork server (one clean process, started once per process that owns a cluster, that
#: has imported ``distributed``) instead of Dask's default ``spawn``, where every worker
#: is a fresh interpreter importing ``distributed`` itself. docs/decisions.md#sweep-overhead.
WORKER_START_METHOD = "forkserver"
#: Dask settings of the embedded cluster: its start method, and no statistical profiler
#: in the workers (it samples the running task's Python stack every few milliseconds,
#: under the GIL the task needs; nobody reads its profiles here),
#: docs/decisions.md#calibration-on-dask; the event loops' tick (which times the loop
#: to warn of a blocked one) every second instead of every 20 ms, the system
#: monitor (the dashboard's CPU and memory plots; there is no dashboard) once a minute,
#: and each worker's memory (read by its nanny in the process owning the cluster, and by
#: the worker) every second instead of every 100 ms: between them they cost the process
#: owning the cluster a few per cent of a core while it only waits,
#: docs/decisions.md#calibration-start-up.
EMBEDDED_CONFIG = {
    "distributed.worker.multiprocessing-method": WORKER_START_METHOD,
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "60s",
    "distributed.worker.memory.monitor-interval": "1s",
}


def _quiet_ctrl_c_plugin():
    """A worker plugin: the embedded cluster's workers ignore Ctrl-C.

    A terminal's Ctrl-C reaches every process of the foreground group; the owning
    process handles it (keeps what finished, closes the cluster), so its worker
    processes leave it alone instead of dying with tracebacks. They stop when the
    cluster closes them.
    """
    from distributed.diagnostics.plugin import WorkerPlugin

    class IgnoreCtrlC(WorkerPlugin):
        def setup(self, worker) -> None:
            import signal
            import threading

            if threading.current_thread() is threading.main_thread():
                signal.signal(signal.SIGINT, signal.SIG_IGN)

    return IgnoreCtrlC()


def check_scheduler_address(scheduler: str) -> None:
    """A Dask scheduler's address (``tcp://HOST:PORT``, or ``HOST:PORT``), or a ValueError.

    Parameters
    ----------
    scheduler
        The address as given (``--scheduler``), checked before anything is written.
    """
    from distributed.comm.addressing import parse_address, parse_host_port

    try:
        _scheme, location = parse_address(scheduler)
        parse_host_port(location)
    except ValueError as exc:
        raise ValueError(
            f"--scheduler {scheduler!r} is not a Dask scheduler's address (tcp://HOST:PORT): {exc}"
        ) from None


#: The environment the fork server starts with: one BLAS thread. Dask sets these in a
#: worker's environment before it starts (``distributed.nanny.pre-spawn-environ``), too
#: late for a worker forked from a fork server that has already loaded numpy's OpenBLAS
#: with a thread per core: two workers then run four BLAS threads on two cores, and the
#: small least-squares of the experiments' analyses spin more than they compute.
#: docs/decisions.md#one-blas-thread-per-worker. And no OpenGL for MuJoCo: a worker renders
#: nothing, and ``import mujoco`` otherwise looks for GLFW's library (a search of the
#: system's libraries) before the fork server can fork the first worker,
#: docs/decisions.md#calibration-start-up.
FORK_SERVER_ENVIRON = {
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MUJOCO_GL": "disable",
}

#: What the fork server imports before it forks a worker, whatever else it is asked to:
#: the worker's own package. Dask's default list adds every optional package installed
#: (pandas among them), which neither the worker nor the process owning the cluster needs.
FORK_SERVER_BASE = ("distributed",)


def _preload_fork_server(modules: tuple[str, ...]) -> None:
    """Have the fork server import `FORK_SERVER_BASE` and ``modules`` before it forks a
    worker, so the workers start with them imported instead of each importing them at its
    first task. Only the process's first fork server is affected (it starts once)."""
    import multiprocessing

    listed = list(dict.fromkeys(FORK_SERVER_BASE + tuple(modules)))
    multiprocessing.get_context("forkserver").set_forkserver_preload(listed)


def _keep_preload() -> None:
    """Have Dask take the fork server's preload list as set (`_preload_fork_server`):
    its own would first import its optional packages in this process to see which exist."""
    import distributed.utils

    distributed.utils._forkserver_preload_set = True


#: Whether this process's fork server was started by :func:`start_fork_server`, with
#: Ctrl-C ignored: the workers it forks inherit that, and need no plugin to ignore it.
_server_ignores_ctrl_c = False


def start_fork_server(preload: tuple[str, ...] = ()) -> None:
    """Start the process's fork server now, importing `FORK_SERVER_BASE` and ``preload``
    in it, so that its imports run beside this process's own (``distributed`` is not
    imported here); a cluster started later forks its workers from it (the server starts
    once per process; later calls do nothing).

    Parameters
    ----------
    preload
        Modules the fork server imports before it forks a worker.
    """
    import signal
    import threading
    from multiprocessing import forkserver

    _preload_fork_server(tuple(preload))
    # started with Ctrl-C ignored, which it keeps: it protects itself from Ctrl-C only
    # after its imports, and one landing among them printed their traceback (a signal's
    # handler is set from the main thread only)
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    global _server_ignores_ctrl_c
    running = forkserver._forkserver._forkserver_pid
    try:
        with _environ(FORK_SERVER_ENVIRON):
            forkserver.ensure_running()
        if forkserver._forkserver._forkserver_pid != running:  # started (again) here
            _server_ignores_ctrl_c = main
    finally:
        if main:
            signal.signal(signal.SIGINT, previous)


@contextmanager
def _environ(values: dict[str, str]) -> Iterator[None]:
    """This process's environment with ``values`` set for the block (what a process
    started in it inherits), as it was after."""
    import os

    before = {name: os.environ.get(name) for name in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for name, value in before.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def start_client(workers: int, scheduler: str | None = None, preload: tuple[str, ...] = ()):
    """A Dask client on an embedded cluster of ``workers`` processes, or on ``scheduler``.

    Parameters
    ----------
    workers
        Worker processes of the embedded cluster (one thread each), >= 1.
    scheduler
        ``tcp://host:port`` of an existing scheduler to use instead, or None.
    preload
        Modules the embedded cluster's workers start with imported (their fork server
        imports them once), e.g. those of the tasks to come.

    Returns
    -------
    tuple
        ``(client, cluster)``; ``cluster`` is None for an existing scheduler. The caller
        closes both.
    """
    import dask
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout="10s"), None
        except (OSError, ValueError) as exc:  # unreachable, or not an address at all
            raise ValueError(
                f"cannot reach the Dask scheduler at {scheduler!r} (an address is "
                f"tcp://HOST:PORT): {exc}"
            ) from None
    if int(workers) < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    with (
        dask.config.set(EMBEDDED_CONFIG),
        warnings.catch_warnings(),
    ):
        # another cluster on the machine holds Dask's default HTTP port: the embedded one
        # takes another, which nobody reads (no dashboard), so the notice is noise
        warnings.filterwarnings("ignore", message="Port .* is already in use")
        start_fork_server(tuple(preload))
        _keep_preload()
        cluster = LocalCluster(
            n_workers=int(workers),
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=50,  # logging.CRITICAL: a failed task raises in the caller
        )
    client = Client(cluster)
    if not _server_ignores_ctrl_c:  # a round trip to every worker, when it is needed
        client.register_plugin(_quiet_ctrl_c_plugin(), name="tasrobot-ignore-ctrl-c")
    return client, cluster


def task_key(name: str) -> str:
    """A task's unique key named ``name``: Dask's group of the task is the name.

    Parameters
    ----------
    name
        The name (letters, digits, dots, underscores).

    Returns
    -------
    str
        ``name-<32 hex digits>``.
    """
    import uuid

    return f"{name}-{uuid.uuid4().hex}"


@contextmanager
def embedded_client(workers: int, preload: tuple[str, ...] = ()) -> Iterator:
    """:func:`start_client` on an embedded cluster, closed on leaving the block.

    Parameters
    ----------
    workers
        Worker processes, >= 1.
    preload
        As :func:`start_client`.

    Yields
    ------
    distributed.Client
    """
    client, cluster = start_client(workers, preload=preload)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def map_ordered(
    client,
    fn: Callable,
    args: Sequence[tuple],
    *,
    done: Callable[[int], None] | None = None,
    priorities: Sequence[int] | None = None,
    inputs: Sequence = (),
    names: Sequence[str] | None = None,
) -> list:
    """``[fn(*a) for a in args]`` with every call a task on ``client``'s cluster.

    The tasks are submitted at once (``pure=False``: each runs, none is taken from a
    cache), the highest priority first, and their results returned in the order of
    ``args``; the first task that raised re-raises here, after the rest are cancelled. A
    free worker takes the waiting task of the highest priority, the earliest submitted
    among equals (Dask hands out the first few tasks of a group as they arrive: those
    are the highest priorities).

    Parameters
    ----------
    client
        A ``distributed.Client``.
    fn
        A picklable function.
    args
        One argument tuple per call.
    done
        ``done(1)`` as each task finishes (a progress bar's update).
    priorities
        One Dask priority per call (higher runs first), or None: all equal.
    inputs
        Futures of tasks already submitted that the calls take as arguments: each
        counts for ``done`` as it finishes too (and is cancelled with the rest).
    names
        Per call, its task's name (its key's prefix, :func:`task_key`: Dask groups
        tasks by it, and queues a large group's tasks that wait for nothing on the
        scheduler, handing them out by priority as workers free up), or None: Dask's
        own (the function's name).

    Returns
    -------
    list
        The results, in the order of ``args``.
    """
    from distributed import as_completed

    ranks = [0] * len(args) if priorities is None else list(priorities)
    keys = [None] * len(args) if names is None else [task_key(n) for n in names]
    futures: list = [None] * len(args)
    for i in sorted(range(len(args)), key=lambda k: -ranks[k]):
        futures[i] = client.submit(fn, *args[i], pure=False, priority=ranks[i], key=keys[i])
    every, results = [*inputs, *futures], {f.key: None for f in futures}
    try:
        for future in as_completed(every):
            if future.key in results:
                results[future.key] = future.result()  # re-raises a task's exception
            elif future.status == "error":
                future.result()  # an input's exception (its value stays on its worker)
            if done is not None:
                done(1)
        return [results[f.key] for f in futures]
    finally:
        client.cancel([f for f in every if not f.done()])

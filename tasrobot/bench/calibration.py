"""The calibration's figures for ``tasrobot bench``: the waits of ``tasrobot calibrate``.

* ``calibrate_wall_s`` - the whole calibration of the three DC joints at the command's
  defaults (`calibration.fit.calibrate`: from the model's own numbers, three rounds at
  most, one pass) on an embedded Dask cluster of two workers. Target <= 60 s on two free
  cores.
* ``calibrate_check_wall_s`` - ``tasrobot calibrate --check``'s measurement of every
  figure on the committed model (`calibration.fit.check`) on two workers. Target <= 15 s.

Each beside the CPU seconds of this process (the experiments run on the workers).
:func:`check_timeline` runs the check's tasks with each one's worker, start, wall and CPU
seconds recorded (the profile of the check, docs/measurements/calibration_time.md).
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass

__all__ = ["Stamp", "Timed", "bench_calibration", "check_timeline", "worker_cpu_s"]


def bench_calibration(workers: int = 2) -> dict:
    """Wall time of the calibration and of its check on ``workers`` processes.

    Parameters
    ----------
    workers
        Worker processes of each run's embedded cluster, >= 1.

    Returns
    -------
    dict
        ``calibrate_check_wall_s`` and ``calibrate_wall_s`` (s), with their figures'
        counts.
    """
    from calibration import fit

    t0 = time.perf_counter()
    checked = fit.check(workers=workers)
    check_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    cal = fit.calibrate(workers=workers)
    return {
        "calibrate_check_wall_s": check_s,
        "calibrate_check_figures": len(checked.figures),
        "calibrate_wall_s": time.perf_counter() - t0,
        "calibrate_figures": len(cal.figures),
    }


@dataclass(frozen=True)
class Stamp:
    """One task as it ran: its function's name, arguments shown, the worker's process id,
    its start and end (s, epoch) and CPU seconds; ``value`` its result."""

    name: str
    shown: str
    pid: int
    start: float
    end: float
    cpu_s: float
    value: object
    inputs: tuple


class Timed:
    """``fn`` run with a `Stamp` of the run (its `Stamp` arguments unwrapped first, and
    kept as ``inputs``); ``__wrapped__`` is ``fn`` (`calibration.plan.priority` reads it)."""

    def __init__(self, fn):
        self.__wrapped__ = fn

    def __eq__(self, other) -> bool:
        return isinstance(other, Timed) and other.__wrapped__ == self.__wrapped__

    def __hash__(self) -> int:
        return hash(self.__wrapped__)

    def __call__(self, *args) -> Stamp:
        inputs = tuple(a for a in args if isinstance(a, Stamp))
        plain = tuple(a.value if isinstance(a, Stamp) else a for a in args)
        w0, c0 = time.time(), time.process_time()
        value = self.__wrapped__(*plain)
        w1, c1 = time.time(), time.process_time()
        fn = self.__wrapped__
        # the model path (first) left out; a shared record shown by its own arguments
        shown = [args[0].shown] if args and isinstance(args[0], Stamp) else []
        shown += [str(p) for p in plain[1:] if isinstance(p, str | float | tuple)]
        name = f"{fn.__module__}.{fn.__name__}"
        return Stamp(name, ", ".join(shown), os.getpid(), w0, w1, c1 - c0, value, inputs)


def worker_cpu_s(client) -> dict[str, float]:
    """CPU seconds each worker process of ``client``'s cluster has used so far.

    Parameters
    ----------
    client
        A ``distributed.Client``.

    Returns
    -------
    dict
        Worker address -> user + system CPU seconds of its process.
    """

    def own() -> float:
        import resource

        r = resource.getrusage(resource.RUSAGE_SELF)
        return r.ru_utime + r.ru_stime

    return client.run(own)


def _timed_calls(calls: list) -> list:
    from calibration import plan as plans

    def of(a):
        return plans.Of(Timed(a.fn), a.args) if isinstance(a, plans.Of) else a

    return [(Timed(fn), tuple(of(a) for a in args)) for fn, args in calls]


def check_timeline(joints: tuple[str, ...] | None = None, workers: int = 2) -> dict:
    """``tasrobot calibrate --check``'s tasks on an embedded cluster, each one stamped.

    Parameters
    ----------
    joints
        DC joints (None: all three).
    workers
        Worker processes, >= 1.

    Returns
    -------
    dict
        ``startup_s`` (the cluster's start, s), ``span_s`` (the first task's start to
        the last one's end, s), ``main_cpu_s`` (this process over the span), ``worker_cpu_s``
        (each worker process over the span) and ``stamps`` (every `Stamp`, the shared
        records once, in the order they started).
    """
    from calibration import WORKER_MODULES, fit
    from calibration import plan as plans
    from parallel.cluster import embedded_client
    from thesis import DC_JOINTS

    calls = [c for p in fit._check_plan(joints or DC_JOINTS, None) for c in p.calls]
    t0 = time.perf_counter()
    with embedded_client(workers, preload=WORKER_MODULES) as client:
        startup = time.perf_counter() - t0
        before, c0 = worker_cpu_s(client), time.process_time()
        stamps = plans.dask_map(client)(_timed_calls(calls))
        main = time.process_time() - c0
        after = worker_cpu_s(client)
    every = {(s.pid, s.start): s for st in stamps for s in (*st.inputs, st)}
    ordered = sorted(every.values(), key=lambda s: s.start)
    return {
        "startup_s": startup,
        "span_s": max(s.end for s in ordered) - ordered[0].start,
        "main_cpu_s": main,
        "worker_cpu_s": [after[w] - before[w] for w in sorted(after)],
        "stamps": ordered,
    }

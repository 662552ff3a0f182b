"""Bench figures of the interactive paths for ``tasrobot bench``: what a user waits for.

* :func:`slider_step_ms` - one 8 s closed-loop step of the elbow on the §5.4 loop model
  (:func:`controllers.compensation.loop_sim.simulate_step`, the computation behind the
  design sliders), best of ``repeats``: ``slider_step_ms``. Target <= 500 ms, so that a
  slider's move redraws at once.
* :func:`refused_connect_s` - ``tasrobot step --connect PORT`` to a port nobody listens on,
  in this process after one untimed refusal (the imports): ``live_refused_connect_s``,
  the wall time to the one-line refusal. Target <= 10 s: the refusal comes before the
  step test, not after a flush timeout.
"""

from __future__ import annotations

import contextlib
import io
import socket
import time

__all__ = ["slider_step_ms", "refused_connect_s", "bench_interactive"]


def slider_step_ms(repeats: int = 3) -> float:
    """Best wall time of one 8 s elbow step on the loop model.

    Parameters
    ----------
    repeats : int
        Timed runs (after one untimed warm-up); at least 1.

    Returns
    -------
    float
        The fastest run's wall time, ms.
    """
    from controllers.compensation.loop_sim import simulate_step
    from controllers.compensation.plants import thesis_joint

    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats}")
    joint = thesis_joint("elbow")
    simulate_step(joint, 5.0, duration_s=8.0)  # warm-up: imports and first-call caches
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        simulate_step(joint, 5.0, duration_s=8.0)
        best = min(best, time.perf_counter() - t0)
    return 1000.0 * best


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _refuse() -> float:
    """One ``tasrobot step --connect`` to a free port: its wall time, s."""
    from tasrobot.cli import main

    argv = ["step", "--joint", "body", "--duration", "0.5", "--connect", str(_free_port())]
    err = io.StringIO()
    t0 = time.perf_counter()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(argv)
    wall = time.perf_counter() - t0
    if code != 2 or "no viewer is listening" not in err.getvalue():
        raise RuntimeError(f"the refused --connect exited {code}: {err.getvalue().strip()}")
    return wall


def refused_connect_s() -> float:
    """Wall time of ``tasrobot step --connect`` to a port nobody listens on, the command's
    modules already imported (one untimed refusal first).

    Returns
    -------
    float
        Seconds from the call to its exit (code 2, "no viewer is listening"), s.
    """
    _refuse()
    return _refuse()


def bench_interactive() -> dict:
    """Both figures of this module (for ``tasrobot bench``)."""
    return {"slider_step_ms": slider_step_ms(), "live_refused_connect_s": refused_connect_s()}

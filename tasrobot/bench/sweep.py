"""The sweep engine's figures for ``tasrobot bench``: speed-up on two workers, overhead.

* ``sweep_speedup_2_workers`` - one 16-run sweep of §4.7 identifications (the body with
  the thesis's settings, 4095 samples at 50 ms, 16 PRBS rotations; a few seconds each),
  timed on an embedded cluster of one worker
  and then of two, in the same run on the same machine: wall(1) / wall(2). Target
  >= 1.7 on two free cores.
* ``sweep_overhead_pct`` - the engine's own cost in the two-worker sweep: its wall time
  beyond the runs' summed wall time per worker (starting the cluster, shipping rows and
  results, writing each row), over the latter. Target <= 5 %.
* ``sweep_cluster_close_s`` - closing the engine's embedded one-worker cluster (its
  workers forked from a fork server): the wait a sweep adds at its end. Target <= 5 s.

Both sweeps write to fresh temporary folders, so nothing is reused.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable

from sweep.engine import run_sweep
from sweep.spec import parse_spec

__all__ = ["BENCH_SPEC", "bench_sweep", "cluster_close_s"]

#: Sixteen body identifications with the thesis's settings, one per PRBS rotation.
BENCH_SPEC = {
    "sweep": {"name": "bench", "experiment": "identify", "seed": 16, "figures": ["T3_s"]},
    "settings": {"joint": "body"},
    "axes": {"rotation": [255 * k for k in range(16)]},
}


def bench_sweep(
    runs: int = 16, joint: str = "body", progress: Callable[[int, int], None] | None = None
) -> dict:
    """Time the bench sweep on one worker and on two; see the module docstring."""
    if not 2 <= runs <= 16:
        raise ValueError(f"runs must be in 2..16, got {runs}")
    data = {
        **BENCH_SPEC,
        "settings": {"joint": joint},
        "axes": {"rotation": BENCH_SPEC["axes"]["rotation"][:runs]},
    }
    spec = parse_spec(data)
    outcomes = {}
    for step, workers in enumerate((1, 2)):
        with tempfile.TemporaryDirectory(prefix="tasrobot-sweep-bench-") as out:
            outcomes[workers] = run_sweep(spec, out, workers=workers)
        if progress is not None:
            progress(step + 1, 2)
    one, two = outcomes[1], outcomes[2]
    failed = one.n_failed + two.n_failed
    if failed:
        raise RuntimeError(f"{failed} bench runs failed: {one.rows[0].error or two.rows[0].error}")
    return {
        "sweep_runs": runs,
        "sweep_wall_1_worker_s": one.wall_s,
        "sweep_wall_2_workers_s": two.wall_s,
        "sweep_speedup_2_workers": one.wall_s / two.wall_s,
        "sweep_overhead_pct": two.overhead_pct,
        "sweep_overhead_1_worker_pct": one.overhead_pct,
    }


def cluster_close_s() -> float:
    """Wall time to close the engine's embedded cluster of one worker.

    Returns
    -------
    float
        Seconds ``LocalCluster.close`` takes once the worker is up and has run a task, s.
    """
    import os

    from sweep.engine import _client

    client, cluster = _client(1, None)
    try:
        client.run(os.getpid)  # the worker is up and has answered
    finally:
        client.close()
        t0 = time.perf_counter()
        cluster.close()
    return time.perf_counter() - t0

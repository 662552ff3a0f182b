"""The calibration's figures for ``tasrobot bench``: the waits of ``tasrobot calibrate``.

* ``calibrate_wall_s`` - the whole calibration of the three DC joints at the command's
  defaults (`calibration.fit.calibrate`: three rounds, budget 8, one pass) on an
  embedded Dask cluster of two workers. Target <= 60 s on two free cores.
* ``calibrate_check_wall_s`` - ``tasrobot calibrate --check``'s measurement of every
  figure on the committed model (`calibration.fit.check`) on two workers. Target <= 15 s.

Each beside the CPU seconds of this process (the experiments run on the workers).
"""

from __future__ import annotations

import time

__all__ = ["bench_calibration"]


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

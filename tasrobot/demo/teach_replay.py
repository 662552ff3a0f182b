"""The demo's teach-and-replay stage: teach the example session, compile it, replay it (§7.2).

The example session (``examples/pick_and_place.session``) is taught with LEARN on a fresh
twin, TRIMmed and SMOOTHed into a job, and replayed with GO
(:mod:`controllers.trajectory.replay`); the replay is logged by
:func:`tasrobot.recordings.log_replay`.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["teach_compile_replay"]


def _teach_example(workdir: Path) -> tuple[Path, dict[str, Any]]:
    """Teach the example session into ``workdir/PICK.DAT``; the file and LEARN's summary."""
    from controllers.trajectory.replay import EXAMPLE_SESSION, teach

    rec_path = workdir / "PICK.DAT"
    learned, _ = teach(EXAMPLE_SESSION, rec_path, overwrite=True)
    return rec_path, {
        "session": EXAMPLE_SESSION.name,
        "status": learned.status,
        "n_taught": learned.n_taught,
        "n_records": learned.n_records,
        "end_point": learned.end_point,
    }


def teach_compile_replay(
    twin: Any = None,
    recording: str | os.PathLike | None = None,
    workdir: str | os.PathLike | None = None,
    *,
    cycles: int = 5,
    wrist_mode: str = "K",
    rrd: str | os.PathLike | None = None,
    rerun: Any = None,
    progress: Callable[[float, float], None] | None = None,
) -> dict[str, Any]:
    """The teach-and-replay stage of ``tasrobot demo``: teach, compile, replay; a summary.

    Parameters
    ----------
    twin
        The twin the replay runs on (a fresh one when ``None``; teaching always uses its
        own fresh twin so that the replay starts from the lab's rest state).
    recording
        An existing ``.DAT`` recording to compile and replay (skips teaching); ``None``
        teaches the example session.
    workdir
        The folder for the files (a temporary one when ``None``).
    cycles, wrist_mode
        GO's cycles and SMOOTH's wrist mode.
    rrd
        Write the replay to a recording of its own at this path.
    rerun
        A :class:`viz.recording.Recording` that receives the replay instead.
    progress
        ``progress(done, total)`` over the stages (teach, compile, each cycle).

    Returns
    -------
    dict
        JSON-ready: ``teach`` (when taught), ``compile`` (TRIM's report and the job),
        ``replay`` (the replay's summary) and ``rrd`` (the file written).
    """
    tmp = None
    if workdir is None:
        tmp = tempfile.TemporaryDirectory(prefix="tasrobot-teach-")
        workdir = tmp.name
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    try:
        return _run(twin, recording, workdir, cycles, wrist_mode, rrd, rerun, progress)
    finally:
        if tmp is not None:
            tmp.cleanup()


def _run(twin, recording, workdir: Path, cycles, wrist_mode, rrd, rerun, progress) -> dict:
    """Teach (unless given a recording), compile and replay in ``workdir``."""
    from controllers.trajectory.replay import compile_recording, replay
    from tasrobot.recordings import log_replay, save_replay_recording

    total = float(cycles + 2)

    def report(done: float) -> None:
        if progress is not None:
            progress(done, total)

    out: dict[str, Any] = {}
    if recording is None:
        rec_path, out["teach"] = _teach_example(workdir)
    else:
        rec_path = Path(recording)
    report(1.0)
    job, trim, _ = compile_recording(
        rec_path,
        wrist_mode=wrist_mode,
        job_path=workdir / "BUFFER.JOB",
        trimmed_path=workdir / rec_path.with_suffix(".TRM").name,
    )
    out["compile"] = {**trim.to_dict(), **job.to_dict()}
    report(2.0)
    on_cycle = None if progress is None else (lambda d, _t: report(2.0 + d))
    result, tw = replay(job, twin=twin, cycles=cycles, progress=on_cycle)
    out["replay"] = result.summary.to_dict()
    if rrd is not None:
        out["rrd"] = str(save_replay_recording(rrd, result, tw.arm.model))
    if rerun is not None:
        log_replay(rerun, result, tw.arm.model)
    return out

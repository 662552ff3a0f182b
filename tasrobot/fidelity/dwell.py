"""GO's wait at a goal point against the goal error and the cycle time (§7.2d, Fig. 7.2d-1).

The listing's GO goes straight on from a goal point; the twin's GO waits ``dwell_s``
(``controllers.trajectory.programs.go_program``). `scan` replays jobs at several dwells
and measures, per job and dwell, the largest goal error of each DC joint, the spread of
the steady cycles and the cycle time (the mean time between the starts of cycles 2..N),
so that the default dwell rests on a measurement (docs/decisions.md#go-dwell-scan).
The jobs are the example session and two of this module's own: a wide pick-and-place
with long body and shoulder moves, and a two-point job (a fifth-order section between
two goal points, §6.2, the pick-and-place "in a clear environment").
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from records import Record

__all__ = ["DWELLS_S", "JOBS", "DwellRow", "compiled_job", "dwell_section", "scan", "scan_job"]

ROOT = Path(__file__).resolve().parents[2]

#: The dwells scanned, s (0: the listing's GO).
DWELLS_S: tuple[float, ...] = (0.0, 0.5, 1.0, 2.0, 3.0, 6.0)

_WIDE = """\
units deg
answer end_point replace
answer overwrite yes
   0.0   pose   body=-40 shoulder=5  elbow=5   pitch=60 roll=90
   0.5   mem    0.3
   1.0   move   2.0 body=0 shoulder=20 elbow=-15
   3.3   mem    0.3
   3.8   move   2.0 body=60 shoulder=30 elbow=-30 pitch=66
   6.1   grip   0.45
   7.0   move   1.0 shoulder=34
   8.3   grip   0.3
   9.0   move   2.0 body=10 shoulder=10 elbow=-5 pitch=60
  11.3   mem    0.3
  11.8   move   2.0 body=-39 shoulder=5.5 elbow=5.5
  14.1   mem    0.3
  14.9   esc
"""

_TWO_POINT = """\
units deg
answer end_point append
answer overwrite yes
   0.0   pose   body=0  shoulder=0  elbow=0   pitch=60 roll=90
   0.5   mem    0.3
   1.0   move   2.0 body=45 shoulder=18 elbow=-20
   3.3   grip   0.45
   4.3   move   2.0 body=-30 shoulder=10 elbow=-10
   6.6   grip   0.3
   7.4   esc
"""

#: The scanned jobs: the example session's file, or this module's session text.
JOBS: dict[str, str | Path] = {
    "example": ROOT / "examples" / "pick_and_place.session",
    "wide": _WIDE,
    "two-point": _TWO_POINT,
}


@dataclass
class DwellRow(Record):
    """One job replayed at one dwell."""

    job: str
    dwell_s: float
    cycles: int
    goal_error_deg: list[float]
    repeatability_rms_deg: list[float]
    cycle_time_s: float
    status: str


def compiled_job(name: str, folder: Path):
    """Teach (LEARN), TRIM and SMOOTH one of `JOBS` in ``folder``.

    Parameters
    ----------
    name
        A key of `JOBS`.
    folder
        Where the recording and the job files go.

    Returns
    -------
    controllers.trajectory.jobfile.Job
        The compiled job (wrist mode K).
    """
    from controllers.trajectory.replay import compile_recording, teach

    source = JOBS[name]
    if isinstance(source, str):
        session = folder / f"{name}.session"
        session.write_text(source, encoding="utf-8")
    else:
        session = source
    recording = folder / f"{name.upper().replace('-', '')[:8]}.DAT"
    teach(session, recording)
    job, _report, _ = compile_recording(recording, wrist_mode="K")
    return job


def _cycle_time_s(result) -> float:
    starts = result.cycle_starts()
    if len(starts) < 3:
        return float(np.diff(starts).mean()) if len(starts) == 2 else float("nan")
    return float(np.diff(starts[1:]).mean())


def scan_job(
    name: str,
    job,
    dwells: Sequence[float] = DWELLS_S,
    cycles: int = 4,
    progress: Callable[[str], None] | None = None,
) -> list[DwellRow]:
    """Replay one compiled job at each dwell.

    Parameters
    ----------
    name
        The job's name (for the rows).
    job
        The compiled job.
    dwells
        The dwells, s.
    cycles
        GO's cycles per replay (>= 3: the cycle time is read from cycles 2..N).
    progress
        Called with a short label before each replay.

    Returns
    -------
    list of DwellRow
        One row per dwell: goal error (deg, per DC joint), repeatability (deg RMS),
        cycle time (s) and GO's status.
    """
    from controllers.trajectory.replay import replay

    rows = []
    for d in dwells:
        if progress is not None:
            progress(f"replay {name} dwell {d:g} s")
        result, _ = replay(job, cycles=cycles, dwell_s=float(d))
        s = result.summary
        rows.append(
            DwellRow(
                name,
                float(d),
                cycles,
                [float(x) for x in s.goal_error_deg],
                [float(x) for x in s.repeatability_rms_deg],
                _cycle_time_s(result),
                s.status,
            )
        )
    return rows


def scan(names: Sequence[str] = tuple(JOBS)) -> list[DwellRow]:
    """`scan_job` over several of `JOBS`, each at every one of `DWELLS_S`.

    Parameters
    ----------
    names
        Keys of `JOBS`.

    Returns
    -------
    list of DwellRow
        The rows of every job, job by job.
    """
    rows: list[DwellRow] = []
    with tempfile.TemporaryDirectory(prefix="tasrobot-dwell-") as tmp:
        for name in names:
            folder = Path(tmp) / name  # OPFILE's NAME.JOB and BUFFER.JOB per job
            folder.mkdir()
            job = compiled_job(name, folder)
            rows += scan_job(name, job)
    return rows


def dwell_section(rows: Sequence[DwellRow]):
    """The scan as a measurement section: per job and dwell, the goal errors, the
    repeatability and the cycle time.

    Parameters
    ----------
    rows
        `scan`'s rows.

    Returns
    -------
    tasrobot.measurements.Section
        "GO's dwell scan".
    """
    from tasrobot.measurements import Section

    table = [
        [r.job, r.dwell_s, *r.goal_error_deg, max(r.repeatability_rms_deg), r.cycle_time_s]
        for r in rows
    ]
    return Section(
        "GO's dwell scan",
        "`tasrobot replay --dwell D --cycles 4` on the example job and two of "
        "`tasrobot.fidelity.dwell`'s own (a wide pick-and-place, a two-point job): the "
        "largest goal error per DC joint, the largest repeatability (RMS spread of cycles "
        "2..4) and the cycle time (mean time between the starts of cycles 2..4); dwell 0 "
        "is the listing's GO (docs/decisions.md#go-dwell-scan).",
        [
            "job",
            "dwell (s)",
            "body goal error (deg)",
            "shoulder goal error (deg)",
            "elbow goal error (deg)",
            "repeatability, largest (deg RMS)",
            "cycle time (s)",
        ],
        table,
    )

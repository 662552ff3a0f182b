"""``tasrobot compile``: TRIM and SMOOTH a recording into a job (§7.2c, ch. 6).

    tasrobot compile FILE.DAT [--wrist K|A] [--out BUFFER.JOB] [--thesis-precision]
                     [--overwrite] [--json]

TRIM (duplicates dropped, sections of 2 or >= 5 points, the cyclic flag) writes
``FILE.TRM`` beside the recording, which is left as LEARN wrote it (a ``.TRM`` given
as the recording gets no second copy); SMOOTH plans every
section (quintic, or quartic-cubic-quartic splines with one time scale from SMOOTH's
asymmetric limits and the wrist time) and writes the job in BUFFER.JOB's layout
(``--out``, default ``BUFFER.JOB`` beside the recording). ``--wrist K`` keeps every
wrist point, ``A`` only those at the grip points. ``--thesis-precision`` writes the real
fields E12.5 as SMOOTH did (default E25.17; see :mod:`controllers.trajectory.jobfile`).

Both outputs are checked before the work: an existing ``.TRM`` or job needs
``--overwrite``, and neither may be the recording itself. The table gives each section's
largest spline overshoot per joint (how far the planned path swings past the points
between which it moves, in codes and % of that step); a planned path that leaves a
joint's range is refused (exit 2, naming the section and the joint).
"""

from __future__ import annotations

from tasrobot.commands.options import add_json, add_overwrite
from tasrobot.output import print_json

__all__ = ["HELP", "add_arguments", "run"]


#: The command's line in ``tasrobot --help``.
HELP = "TRIM and SMOOTH a recording into a job file (BUFFER.JOB)"


def add_arguments(p) -> None:
    p.add_argument("recording", help="recording written by `tasrobot teach` (XXX.DAT)")
    p.add_argument("--wrist", choices=("K", "A"), default="K", help="wrist mode (default K)")
    p.add_argument("--out", default=None, help="job file (default BUFFER.JOB beside it)")
    p.add_argument("--thesis-precision", action="store_true", help="E12.5 reals as SMOOTH")
    add_overwrite(p, "job or .TRM file")
    add_json(p)


def run(args) -> int:
    from controllers.trajectory.compiler import section_overshoots
    from controllers.trajectory.replay import compile_recording

    job, report, path = compile_recording(
        args.recording,
        wrist_mode=args.wrist,
        job_path=args.out,
        precision="thesis" if args.thesis_precision else "full",
        overwrite=args.overwrite,
    )
    out = {"job": str(path), "trim": report.to_dict(), **job.to_dict()}
    out["section_times_s"] = [float(s.times_ms.sum()) / 1000.0 for s in job.sections]
    overshoots = section_overshoots(job)
    out["overshoot"] = [o.to_dict() for o in overshoots]
    if args.json:
        print_json(out)
        return 0
    print(f"job            {path}")
    print(f"from           {job.source}  (wrist mode {job.wrist_mode}, cyclic {job.cyclic})")
    print(
        f"trim           {report.n_original} sets, {report.n_deleted} repeated dropped, "
        f"{report.n_inserted} inserted -> {report.n_sets}"
    )
    print(
        " section  points  gripper   time (s)   overshoot, codes (% of step): body/shoulder/elbow"
    )
    for k, sec in enumerate(job.sections, start=1):
        o = overshoots[k - 1]
        cells = "  ".join(
            f"{c:.1f}" + (f" ({p:.0f} %)" if p is not None and c >= 0.05 else "")
            for c, p in zip(o.overshoot_codes, o.overshoot_pct_of_step, strict=True)
        )
        print(
            f"{k:8d}{sec.n_points:8d}{sec.gripper:9d}{out['section_times_s'][k - 1]:11.3f}"
            f"   {cells}"
        )
    print(f"path time      {job.duration_s:.2f} s")
    return 0

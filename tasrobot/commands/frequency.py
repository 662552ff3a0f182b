"""``tasrobot frequency``: a joint's frequency response three ways on the twin (§4.4, §4.7).

    tasrobot frequency --joint body|shoulder|elbow [--model SCENE.xml] [--png FILE]
                       [--rrd FILE] [--overwrite] [--json]

Runs SYSID2's PRBS experiment at §4.7's settings and estimates the response from it
(Welch's H1 with coherence and the 95 % region, on the output's increments), plays one
sine per chosen line out of the same Lab Master DAC at the PRBS's level (the stepped
sines, the ground truth), fits on the PRBS record every class ``tasrobot structures``
fits (the MDL-selected ARX, ARMAX, OE, BJ, N4SID, validated on a second PRBS rotation)
and the thesis's class k/(s(T3 s+1)(T4 s+1)), each with its 95 % band, and says of each
sine whether the spectral region and the thesis class's band hold it
(:mod:`identification.frequency_study`). ``--png`` draws the Bode plot of them all,
``--rrd`` writes it as a Rerun recording (frequency on the ``log_frequency`` timeline,
milli-decades from 1 Hz; :mod:`viz.bode`).
"""

from __future__ import annotations

import contextlib

from tasrobot.commands.options import add_dc_joint, add_json, add_model, add_overwrite
from tasrobot.output import json_ready, print_json, progress_enabled
from tasrobot.progress import Progress

__all__ = ["HELP", "add_arguments", "run"]


#: The command's line in ``tasrobot --help``.
HELP = "spectral estimate, stepped sines and the model's Bode band of a DC joint"


def add_arguments(p) -> None:
    add_dc_joint(p)
    add_model(p)
    # a str, not a Path: "DIR/" keeps its separator for the write policy to refuse
    p.add_argument("--png", default=None, metavar="FILE", help="the Bode plot")
    p.add_argument("--rrd", default=None, metavar="FILE", help="the Bode plot for Rerun")
    add_overwrite(p, "--png or --rrd file")
    add_json(p)


def run(args) -> int:
    from files import claim
    from identification.frequency_study import DEFAULT_LINES, frequency_study
    from twin.system import Twin

    if args.model is not None:
        from twin.modelling.joint_parameters import check_model_file

        check_model_file(args.model)

    def twin_factory():
        return Twin(model_path=args.model) if args.model is not None else Twin()

    if args.png is not None and args.rrd is not None and args.png == args.rrd:
        raise ValueError("--png and --rrd name the same file")
    total = len(DEFAULT_LINES) + 3
    bar = Progress(total, f"frequency {args.joint}", enabled=progress_enabled(args))
    reads = [args.model] if args.model is not None else []
    with contextlib.ExitStack() as outputs:  # the files checked and locked before the runs
        for flag in ("png", "rrd"):
            if getattr(args, flag) is not None:
                outputs.enter_context(
                    claim(
                        getattr(args, flag),
                        overwrite=args.overwrite,
                        reads=reads,
                        what=f"--{flag} file",
                    )
                )
        try:
            study = frequency_study(twin_factory, args.joint, progress=bar)
        finally:
            bar.close()
        if args.png is not None:
            from tasrobot.frequency_plot import write_png

            write_png(study, args.png, overwrite=args.overwrite)
        if args.rrd is not None:
            from tasrobot.frequency_plot import write_rrd

            write_rrd(study, args.rrd, overwrite=args.overwrite)
    if args.json:
        print_json(json_ready(study.to_dict()))
        return 0
    _print(study, args.png, args.rrd)
    return 0


def _print(study, png, rrd=None) -> None:
    print(
        f"{study.joint}: thesis-class model k = {study.model_k:.5g}, "
        f"T3 = {study.model_t3_s:.4g} s, T4 = {study.model_t4_s:.4g} s "
        f"(fitted on the PRBS record, {study.spectral.segments} segments)"
    )
    print(f"  {'f (Hz)':>8} {'|G| sine':>10} {'phase':>8}  in spectral region  in model band")
    for p in study.sines:
        spectral, model = (
            "yes" if held else "NO" for held in (p.in_spectral_region, p.in_model_band)
        )
        print(
            f"  {p.frequency_hz:>8.3f} {p.magnitude:>10.4g} {p.phase_deg:>8.1f}  "
            f"{spectral:>18}  {model:>13}"
        )
    for c in study.classes:
        fit = c.validation_fit_percent
        print(f"  fitted {c.name:<7} {c.orders:<28} fit on validation {fit:.2f} %")
    n = len(study.sines)
    print(
        f"stepped sines held: {study.held_by_spectral}/{n} by the spectral estimate's 95 % "
        f"region, {study.held_by_model}/{n} by the model's 95 % band"
    )
    if png is not None:
        print(f"picture: {png}")
    if rrd is not None:
        print(f"recording: {rrd}")

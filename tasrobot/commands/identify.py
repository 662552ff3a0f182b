"""``tasrobot identify``: the §4.7 identification of one DC joint on the twin (ch. 4, App. D).

    tasrobot identify --joint body|shoulder|elbow [--level V] [--clock S] [--samples N]
                      [--window D] [--p0 P] [--rrd FILE] [--record FILE] [--overwrite]
                      [--json]

Runs SYSID2 on a fresh twin through its host (PRBS of level ``V`` volts clocked every
``S`` seconds out of Lab Master DAC 0, the pot sampled in step, stopping at the output
limit), SYSID3's recursive least squares (window factor ``D``, P0 = ``P``·I, θ0 = 0), the
output-error refinement, and the ZOH conversion (App. C case 2); prints the discrete and
continuous models, the fit, and the twin's own linearised model beside the thesis's
(labelled ``thesis``). Defaults are §4.7's settings for the joint. ``--rrd`` writes a
Rerun recording (excitation, measured and modelled outputs, equation and output errors,
parameter histories as Fig. 4.7-1, P's diagonal); ``--record`` saves the experiment record
(:mod:`identification.record`). An existing ``--record`` or ``--rrd`` file needs
``--overwrite``; both are checked (and locked against a second run) before the experiment.
"""

from __future__ import annotations

import argparse
import contextlib
from pathlib import Path

from tasrobot.live import LiveRun, add_live_arguments
from tasrobot.output import json_ready, print_json, progress_enabled
from tasrobot.progress import Progress
from thesis import DC_JOINTS

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "identify",
        help="identify a DC joint on the twin with the thesis's PRBS/RLS programme",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--joint", required=True, choices=DC_JOINTS)
    p.add_argument(
        "--level",
        type=float,
        default=None,
        metavar="V",
        help="PRBS level V1 in volts, 0 < V <= 10 (default: thesis, 0.5)",
    )
    p.add_argument(
        "--clock",
        type=float,
        default=None,
        metavar="S",
        help="PRBS clock period = sampling interval, s (default: thesis)",
    )
    p.add_argument(
        "--samples",
        type=int,
        default=None,
        metavar="N",
        help="samples, 1..4095 (default: the thesis's, §4.7)",
    )
    p.add_argument(
        "--window",
        type=float,
        default=1.0,
        metavar="D",
        help="RLS window factor, 0 < D <= 1 (default 1)",
    )
    p.add_argument(
        "--p0",
        type=float,
        default=100.0,
        metavar="P",
        help="initial P = P*I (default 100, as §4.7)",
    )
    p.add_argument(
        "--limit",
        type=int,
        default=None,
        metavar="CODE",
        help="output limit in ADC codes, 1..2047 (default 1843 = 9 V)",
    )
    p.add_argument("--rrd", type=Path, default=None, metavar="FILE", help="Rerun recording")
    add_live_arguments(p)
    p.add_argument(
        "--record",
        type=Path,
        default=None,
        metavar="FILE",
        help="save the experiment record (.npz)",
    )
    p.add_argument(
        "--overwrite", action="store_true", help="replace an existing --record or --rrd file"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)  # fmt: skip


def _fmt(v, spec: str = "{:.5g}") -> str:
    return "-" if v is None else spec.format(v)


def _print_table(d: dict) -> None:
    c, lin, th = d["continuous"], d["twin_linearised"], d["thesis"]
    stop = " (stopped by the output limit)" if d["stopped_by_limit"] else ""
    print(
        f"joint {d['joint']}: {d['samples']} of {d['requested_samples']} samples at "
        f"T = {d['dt']:g} s{stop}"
    )
    b, a = d["discrete"]["B"], d["discrete"]["A"]
    print("discrete model  G(z) = (B1 z^-1 + B2 z^-2 + B3 z^-3)/(1 - A1 z^-1 - A2 z^-2 - A3 z^-3)")
    print("  B = " + ", ".join(f"{v:.8f}" for v in b))
    print("  A = " + ", ".join(f"{v:.8f}" for v in a))
    ref = d["refinement"]
    print(
        f"  fit {_fmt(d['fit_percent'], '{:.2f}')} % (RLS before refinement "
        f"{_fmt(d['fit_percent_rls'], '{:.2f}')} %); refinement moved θ by "
        f"{_fmt(ref['norm_change_percent'], '{:.2f}')} % (norm), "
        f"{_fmt(ref['max_change_percent'], '{:.1f}')} % (largest element)"
    )  # a value that is not a number (null in --json) prints as "-"
    if d["continuous_rls_error"]:
        print(f"  RLS model not convertible: {d['continuous_rls_error']}")
    print(f"  free ARX output-error model: fit {_fmt(d['fit_percent_arx_oe'], '{:.2f}')} %")
    if d["conversion_note"]:
        print(f"  note: {d['conversion_note']}")
    print("continuous model  k (b2 s^2 + b1 s + 1) / (s (T3 s + 1)(T4 s + 1))")
    print(f"  {'':22}{'identified':>12}{'twin linear':>14}{'thesis':>12}")
    rows = (
        ("k (V/s per V)", "k"),
        ("T3 (s)", "T3"),
        ("T4 (s)", "T4"),
        ("b1 (s)", "b1"),
        ("b2 (s^2)", "b2"),
    )
    for label, key in rows:
        print(f"  {label:22}{_fmt(c.get(key)):>12}{_fmt(lin.get(key)):>14}{_fmt(th.get(key)):>12}")
    if lin.get("T3") is None and lin.get("wn") is not None:
        print(f"  twin linear poles complex: wn = {lin['wn']:.4g} rad/s, zeta = {lin['zeta']:.3f}")
    g = d["gain"]
    if "gid_times_step_k" in g:
        print(
            f"  identification gain x step-test k = {g['gid_times_step_k']:.4g} "
            f"(thesis step test k {th['step_test_k']:g}); identified/that = "
            f"{g['identified_over_gid_step_k']:.3f}"
        )
    print("  thesis column: " + th["source"])
    print("dead-space: " + d["dead_space_note"])  # fmt: skip


def run(args) -> int:
    from identification.experiment import thesis_settings
    from twin.files import claim

    overrides = {"level_v": args.level, "clock_s": args.clock, "samples": args.samples}
    if args.limit is not None:
        overrides["output_limit_code"] = args.limit
    settings = thesis_settings(args.joint, **overrides)
    with contextlib.ExitStack() as files:  # both outputs checked and locked before the run
        for flag in ("record", "rrd"):
            path = getattr(args, flag)
            if path is not None:
                files.enter_context(claim(path, overwrite=args.overwrite, what=f"--{flag} file"))
        if args.record is not None and args.rrd is not None and args.record == args.rrd:
            raise ValueError("--record and --rrd name the same file")
        return _run(args, settings)


def _run(args, settings) -> int:
    from identification.workflow import identify_joint, log_to_recording
    from twin.system import Twin
    from twin.viz import Recording

    bar = Progress(settings.samples + 3, f"identify {args.joint}", enabled=progress_enabled(args))
    twin = Twin()
    rec = Recording()
    live = LiveRun(args, rec)  # --live adds the 3D arm, streamed as the PRBS drives it
    try:
        live.attach(twin, prefix=None, trace_rate_hz=50.0)
        live.show_on(bar)
        try:
            result = identify_joint(
                twin, args.joint, settings=settings, window=args.window, p0=args.p0,
                progress=bar,
            )  # fmt: skip
        finally:
            bar.close()
        live.detach()
        if args.record is not None:
            result.record.save(args.record, overwrite=args.overwrite)
        if args.rrd is not None or live.streaming:
            log_to_recording(result, live.final())
        if args.rrd is not None:
            rec.save(args.rrd, overwrite=args.overwrite)
    finally:
        live.close(quiet=args.json)
    d = json_ready(result.to_dict())
    if args.json:
        print_json(d)
    else:
        _print_table(d)
        if args.rrd is not None:
            print(f"recording: {args.rrd}")
        if args.record is not None:
            print(f"record: {args.record}")
    return 0

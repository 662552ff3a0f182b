"""``tasrobot identify``: the §4.7 identification of one DC joint (ch. 4, App. D).

    tasrobot identify --joint body|shoulder|elbow [--model SCENE.xml] [--from FILE]
                      [--validation-record FILE] [--method thesis|greybox|both]
                      [--validation-rotation R] [--level V] [--clock S] [--samples N]
                      [--excitation prbs|multisine|chirp [--stages N] [--prbs-hold K]
                       [--band LOW HIGH]]
                      [--window D] [--p0 P] [--rrd FILE] [--record FILE]
                      [--save MODEL.json] [--mat MODEL.mat] [--overwrite] [--json]

Runs SYSID2 on a fresh twin through its host (PRBS of level ``V`` volts clocked every
``S`` seconds out of Lab Master DAC 0, the pot sampled in step, stopping at the output
limit), SYSID3's recursive least squares (window factor ``D``, P0 = ``P``·I, θ0 = 0), the
output-error refinement, and the ZOH conversion (App. C case 2); prints the discrete and
continuous models, the fit, and the twin's own linearised model beside the thesis's
(labelled ``thesis``). Defaults are §4.7's settings for the joint.

What it adds to the thesis: the 95 % intervals of k, T3, T4, T3+T4 and T3·T4 (the fit's
covariance), the residual tests of MATLAB's ``resid``, the fit on a second experiment
with another PRBS rotation (``--validation-rotation``, default the first plus 2048), and
with ``--method greybox|both`` (default ``both``) the friction-aware grey-box model of the
joint with its intervals and the k, T3+T4, T3·T4 it implies; warnings when the T3/T4 split
is not identifiable, the poles are complex, the residuals are coloured or the models
disagree.

``--excitation`` plays another signal instead of SYSID1's PRBS (a PRBS of ``--stages``
register stages with each bit held ``--prbs-hold`` samples, a Schroeder multisine or a
logarithmic chirp over ``--band``; :mod:`tasrobot.excitation_options`), at ``--level`` V,
one code per ``--clock`` s; its description and spectrum are printed (``excitation`` in
``--json``) and the validation run plays it shifted by half its length.

``--model`` identifies another plant (any MJCF scene with the arm's joints and motors,
e.g. a copy with changed motor or link parameters). ``--from FILE`` analyses a saved
record (``--record``'s ``.npz``, or a CSV ``time_s,input_code,output_code`` as a bench
logs it; :mod:`identification.record_file`) without running the twin, and prints the
plant (MJCF), pose and settings the record names. A ``.npz`` of the twin keeps its own
plant's parameters: the linear column and the dead-space line (its step test) are that
plant's; ``--model`` then gives only the grey-box's fixed parameters (R, K, N, pot gain,
board), taken at the record's pose, and a warning says when it is not the record's
plant. A CSV names no plant: ``--model`` (default the project's model) is its plant.
``--validation-record`` gives the fresh data (a warning when it names another plant).

The fresh-data figures are MATLAB ``compare``'s, on the fresh record and on the model's
own: the simulation fit with the initial state estimated, and the 10-step-ahead
prediction fit, the figure the "does not generalise" warning is taken on. Each model's
second-order form (T3+T4, T3*T4 and the poles: real T3, T4 or a complex pair's wn and
zeta) is printed with its 95 % intervals; every warning names its model and figure.

``--save`` writes the reported model to a JSON model file (transfer-function and
state-space forms, discrete and continuous, the covariance of k, ln T3, ln T4, the record's
SHA-256, the MJCF, the settings and the project version;
:mod:`identification.model_file`), ``--mat`` the same matrices as a MATLAB ``.mat``.

``--rrd`` writes a Rerun recording (excitation, measured and modelled outputs, equation
and output errors, parameter histories as Fig. 4.7-1, P's diagonal, the residual
correlations); ``--record`` saves the experiment record. An existing ``--record`` or
``--rrd`` file needs ``--overwrite``; both are checked (and locked against a second run)
before the experiment. ``--live`` streams the 3D arm to a Rerun viewer as the PRBS drives
it (``--connect URL`` for a viewer already running), ``--realtime`` holds it to wall time.
"""

from __future__ import annotations

import contextlib
import dataclasses
import sys

from tasrobot.commands.options import (
    add_joint_records,
    add_json,
    add_overwrite,
    check_validation_record,
    named_as_options,
)
from tasrobot.excitation_options import add_excitation_arguments
from tasrobot.live_options import LiveRun, add_live_arguments
from tasrobot.output import json_ready, print_json, progress_enabled
from tasrobot.progress import Progress

__all__ = ["HELP", "add_arguments", "run"]


#: The command's line in ``tasrobot --help``.
HELP = "identify a DC joint on the twin with the thesis's PRBS/RLS programme"


def add_arguments(p) -> None:
    _add_source_arguments(p)
    _add_experiment_arguments(p)
    add_excitation_arguments(p)
    _add_output_arguments(p)


def _add_source_arguments(p) -> None:
    """The joint, the plant or saved record, the method and the validation data."""
    add_joint_records(
        p,
        model_help="MJCF scene of the plant (with --from: the grey-box's model; default the "
        "record's own plant, the project's model for a CSV)",
        from_help="analyse a saved record (.npz or .csv) instead of running the twin; a .npz "
        "keeps the plant it names",
        validation_help="with --from: a second record of the same joint to validate on",
    )
    p.add_argument(
        "--method",
        choices=("thesis", "greybox", "both"),
        default="both",
        help="black-box of §4.7, friction-aware grey-box, or both (default)",
    )
    p.add_argument(
        "--validation-rotation",
        type=int,
        default=None,
        metavar="R",
        help="PRBS rotation of the fresh validation run (default: the first + 2048)",
    )
    p.add_argument(
        "--no-validation", action="store_true", help="skip the fresh validation experiment"
    )


def _add_experiment_arguments(p) -> None:
    """SYSID2's PRBS and sampling, and SYSID3's RLS settings."""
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
        help="output limit in ADC codes, 1..2047 (default 1843 = 9 V; at most 90 %% of "
        "what the pot reads at the end stops acts)",
    )


def _add_output_arguments(p) -> None:
    """Recordings, the saved record, --overwrite and --json."""
    # plain strings, not Path: a trailing separator ("new/") must reach the write policy
    p.add_argument("--rrd", default=None, metavar="FILE", help="Rerun recording")
    add_live_arguments(p)
    p.add_argument(
        "--record",
        default=None,
        metavar="FILE",
        help="save the experiment record (.npz)",
    )
    p.add_argument(
        "--save",
        default=None,
        metavar="MODEL.json",
        help="save the identified model (JSON: tf and ss forms, covariance, provenance)",
    )
    p.add_argument("--mat", default=None, metavar="MODEL.mat", help="the model as MATLAB .mat")
    add_overwrite(p, "output file")
    add_json(p)


def _fmt(v, spec: str = "{:.5g}") -> str:
    return "-" if v is None else spec.format(v)


def _print_table(d: dict) -> None:
    c, lin, th = d["continuous"], d["twin_linearised"], d["thesis"]
    stop = " (stopped by the output limit)" if d["stopped_by_limit"] else ""
    print(
        f"joint {d['joint']}: {d['samples']} of {d['requested_samples']} samples at "
        f"T = {d['dt']:g} s{stop}"
    )
    _print_provenance(d)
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
    print("dead-space: " + d["dead_space_note"])
    _print_truth(d)


def _print_provenance(d: dict) -> None:
    """The plant, pose and settings the record names."""
    rec = d["record"]
    params = rec.get("twin_parameters") or {}
    plant = params.get("model_path") or ("the project's model" if params else "not named")
    pose = params.get("joint_angles_rad")
    where = "" if not pose else " at pose " + ", ".join(f"{q:.3f}" for q in pose) + " rad"
    print(f"record: plant {plant}{where}")
    print(
        f"  PRBS level {rec['level_v']:g} V, rotation {rec['rotation']}, limit "
        f"{_fmt(rec.get('output_limit_code'), '{}')} codes, DAC {rec['dac_channel']}, "
        f"ADC {rec['adc_channel']}, G_id {_fmt(params.get('identification_gain'), '{:g}')}"
    )


def _so_part(f: dict, key: str, label: str) -> str:
    """``label = value [lo, hi]`` of one figure of a second-order form."""
    text = f"{label} = {f[key]:.4g}"
    iv = (f.get("intervals") or {}).get(key)
    if iv is not None:
        lo, hi = iv["ci95"]
        text += f" [{lo:.4g}, {hi:.4g}]"
    return text


def _print_second_order(d: dict) -> None:
    """Each model's T3+T4, T3*T4 and poles, with their 95 % intervals."""
    for f in (d.get("second_order") or {}).values():
        keys = [("T3_plus_T4", "T3+T4 (s)"), ("T3_times_T4", "T3*T4 (s^2)")]
        if f["complex_poles"]:
            keys += [("wn", "complex poles: wn (rad/s)"), ("zeta", "zeta")]
        else:
            keys += [("T3", "real poles: T3 (s)"), ("T4", "T4 (s)")]
        print(f"  {f['model']:10}" + "; ".join(_so_part(f, k, label) for k, label in keys))


def _ci(u: dict | None, key: str) -> str:
    if u is None or u.get(key) is None:
        return "-"
    lo, hi = u[key]["ci95"]
    return f"{u[key]['value']:.5g} [{lo:.5g}, {hi:.5g}]"


def _half(u: dict | None, key: str) -> str:
    """The relative half-width of an interval, ``±x.xx %``."""
    if u is None:
        return "-"
    lo, hi = u[key]["ci95"]
    return f"±{50 * (hi - lo) / abs(u[key]['value']):.2g} %"


def _print_truth(d: dict) -> None:
    """Intervals, residual tests, fresh validation, grey-box and warnings."""
    u, g = d["uncertainty"], d["greybox"]
    gu = None if g is None else g.get("uncertainty")
    if g is not None and gu is None:  # a complex pair: the second-order form's intervals
        gu = ((d.get("second_order") or {}).get("greybox") or {}).get("intervals")
    gn = None if g is None else g.get("uncertainty_noise_only")
    print("how sure (95 % intervals)")
    print(f"  {'':14}{'black-box (thesis class)':>38}{'grey-box linear':>38}{'noise only':>12}")
    rows = (("k", "k"), ("T3 (s)", "T3"), ("T4 (s)", "T4"))
    rows += (("T3+T4 (s)", "T3_plus_T4"), ("T3*T4 (s^2)", "T3_times_T4"))
    for label, key in rows:
        print(f"  {label:14}{_ci(u, key):>38}{_ci(gu, key):>38}{_half(gn, key):>12}")
    if gu is not None:
        print(f"  grey-box intervals: {g['interval_method']}; 'noise only' is the sandwich's ±")
    print("second-order form k/(s(T3*T4 s^2 + (T3+T4) s + 1)), 95 % intervals")
    _print_second_order(d)
    r = d["residuals"]
    if r is not None:
        ok = {True: "pass", False: "FAIL"}
        print(
            f"residual tests (99 %, bound {r['autocorrelation_bound']:.3g}): whiteness "
            f"{ok[r['autocorrelation_ok']]}, input-residual {ok[r['cross_correlation_ok']]}"
        )
    v = d["validation"]
    if v is not None:
        _print_fresh(v)
    if g is not None:
        print(f"grey-box (friction-aware physical model): fit {g['fit_percent']:.2f} %")
        for name, p in g["parameters"].items():
            lo, hi = p["ci95"]
            print(f"  {name:22}{p['value']:>12.5g}  [{lo:.5g}, {hi:.5g}]")
        off = g["drive_offset"]
        if "drive_offset_v" not in g["parameters"]:
            print(f"  {'drive_offset_v':22}{off['value_v']:>12.5g}  ({off['source']})")
    for w in d["warnings"]:
        print(f"warning: {w}")


def _print_fresh(v: dict) -> None:
    """MATLAB compare's fits on the fresh record and on the model's own."""
    h = v["horizon"]
    print(
        f"fresh data (rotation {v['rotation']}), MATLAB compare: simulation fit (initial "
        f"state estimated) and {h}-step prediction fit, fresh / own record"
    )
    for name, key in (("black-box", "blackbox"), ("grey-box", "greybox")):
        fresh, own = v.get(f"{key}_fresh"), v.get(f"{key}_own")
        if fresh is None:
            continue
        sim = "from rest" if key == "greybox" else "estimated start"
        print(
            f"  {name:10} simulation ({sim}) {fresh['simulation']:.2f} / "
            f"{own['simulation']:.2f} %, prediction {fresh['prediction']:.2f} / "
            f"{own['prediction']:.2f} %"
        )
    if v.get("same_plant") is False:
        print(f"  the fresh record names another plant: {v['fresh_plant']}")


def _check_estimator(args) -> None:
    """SYSID3's RLS settings refused before the experiment runs, and a fresh run's rotation."""
    from identification.prbs import PERIOD

    if not 0 < args.window <= 1:
        raise ValueError(f"--window must be in 0 < D <= 1, got {args.window:g}")
    if not args.p0 > 0:
        raise ValueError(f"--p0 must be > 0, got {args.p0:g}")
    r = args.validation_rotation
    if r is not None and not 0 <= r < PERIOD:
        raise ValueError(f"--validation-rotation must be in 0..{PERIOD - 1}, got {r}")


def _validation_rotation(args, settings) -> int | None:
    if args.no_validation:
        return None
    from identification.prbs import PERIOD

    r = args.validation_rotation
    return (settings.rotation + 2048) % PERIOD if r is None else r


def _check_model(args) -> None:
    from twin.modelling.joint_parameters import check_model_file

    if args.model is not None:
        check_model_file(args.model)


def _from_file(args, bar, loaded):
    from identification.workflow import analyse_record

    return analyse_record(
        loaded.record,
        validation_record=loaded.validation_record,
        model_parameters=loaded.model_parameters,
        step_test=True,
        **_estimation_options(args, bar),
    )


def _on_twin(args, bar, settings, rotation, live, excitation):
    from identification.workflow import identify_joint
    from twin.system import Twin

    twin = Twin(model_path=args.model) if args.model is not None else Twin()
    live.attach(twin, prefix=None, trace_rate_hz=50.0)
    live.show_on(bar)
    return identify_joint(
        twin,
        args.joint,
        settings=settings,
        validation_rotation=rotation,
        step_test=args.model is None,
        excitation=None if excitation is None else excitation.codes,
        **_estimation_options(args, bar),
    )


def _estimation_options(args, bar) -> dict:
    """SYSID3's window and P0, the method and the progress callbacks: the options the
    twin's run and a saved record's analysis take alike."""
    return {
        "window": args.window,
        "p0": args.p0,
        "method": args.method,
        "progress": bar,
        "greybox_progress": _greybox_note(bar),
        "stage": lambda name: bar.note(name, name),
    }


def _greybox_note(bar):
    """The grey-box's per-evaluation callback: each evaluation's cost and step on ``bar``."""

    def note(it) -> None:
        text = (
            f"grey-box ({it.start} start) evaluation {it.evaluation}:"
            f" cost {it.cost:.4g}, step {it.step:.3g}"
        )
        bar.note("greybox", text, **dataclasses.asdict(it))  # every field of the evaluation

    return note


def run(args) -> int:
    from files import commit_together
    from identification.experiment import thesis_settings
    from tasrobot.excitation_options import excitation_from_args
    from twin.mjcf.paths import model_files

    _check_model(args)
    check_validation_record(args)
    overrides = {"level_v": args.level, "clock_s": args.clock, "samples": args.samples}
    if args.limit is not None:
        overrides["output_limit_code"] = args.limit
    with named_as_options(args):
        settings = thesis_settings(args.joint, **overrides)
    _check_estimator(args)
    excitation = excitation_from_args(args, settings)
    if excitation is not None and args.from_file is not None:
        raise ValueError("--excitation plays a signal on the twin: it cannot go with --from")
    inputs = [f for f in (args.from_file, args.validation_record) if f is not None]
    inputs += model_files(args.model) if args.model is not None else []  # and its includes
    with contextlib.ExitStack() as files:  # both outputs checked and locked before the run
        targets = _claim_outputs(files, args, inputs)
        code = _run(args, settings, excitation)
        commit_together(targets)  # every output, or none
        return code


def _claim_outputs(stack: contextlib.ExitStack, args, inputs: list) -> list:
    """Check and lock every output file before the run (written together: all or none);
    no two may name one file. Returns the claims."""
    from files import claim

    targets, flags = [], []
    for flag in ("record", "rrd", "save", "mat"):
        path = getattr(args, flag)
        if path is None:
            continue
        target = stack.enter_context(
            claim(
                path, overwrite=args.overwrite, reads=inputs, what=f"--{flag} file", together=True
            )
        )
        clash = [f for f, t in zip(flags, targets, strict=True) if t.real == target.real]
        if clash:
            raise ValueError(f"--{clash[0]} and --{flag} name the same file")
        targets.append(target)
        flags.append(flag)
    return targets


def _run(args, settings, excitation) -> int:
    from identification.workflow import log_to_recording
    from tasrobot.layouts import new_recording

    loaded = None
    if args.from_file is not None:
        from identification.workflow import load_saved

        loaded = load_saved(
            args.from_file, args.joint, model=args.model, validation_path=args.validation_record
        )
    rotation = _validation_rotation(args, settings) if loaded is None else None
    total = settings.samples + 3
    json_lines = args.json and not sys.stderr.isatty()  # a script reads them from stderr
    bar = Progress(
        total,
        f"identify {args.joint}",
        enabled=progress_enabled(args) or json_lines,
        json_lines=json_lines,
    )
    rec = new_recording()
    live = LiveRun(args, rec)  # --live adds the 3D arm, streamed as the PRBS drives it
    try:
        try:
            if loaded is not None:
                result = _from_file(args, bar, loaded)
            else:
                result = _on_twin(args, bar, settings, rotation, live, excitation)
        finally:
            bar.close()
        live.detach()
        if args.record is not None:
            result.record.save(args.record, overwrite=args.overwrite)
        _save_model(args, result)
        if args.rrd is not None or live.streaming:
            log_to_recording(result, live.final())
        if args.rrd is not None:
            rec.save(args.rrd, overwrite=args.overwrite)
    finally:
        live.close(quiet=args.json)
    d = json_ready(result.to_dict())
    if excitation is not None:
        d["excitation"] = _excitation_json(excitation, settings.clock_s)
    if args.json:
        print_json(d)
    else:
        if excitation is not None:
            from tasrobot.excitation_options import spectrum_lines

            print("\n".join(spectrum_lines(excitation, settings.clock_s)))
        _print_table(d)
        if args.rrd is not None:
            print(f"recording: {args.rrd}")
        if args.record is not None:
            print(f"record: {args.record}")
        for flag in ("save", "mat"):
            if getattr(args, flag) is not None:
                print(f"model: {getattr(args, flag)}")
    return 0


def _excitation_json(excitation, dt: float) -> dict:
    """The excitation and its spectrum (frequencies Hz, density V²/Hz) for ``--json``."""
    from identification.input_design import spectrum_summary

    spec = spectrum_summary(excitation, dt)
    return json_ready(
        {
            **excitation.to_dict(),
            "spectrum": {
                **spec.to_dict(),
                "frequency_hz": spec.frequency_hz,
                "psd_v2_per_hz": spec.psd_v2_per_hz,
            },
        }
    )


def _save_model(args, result) -> None:
    """``--save`` and ``--mat``: the reported model in its files."""
    if args.save is None and args.mat is None:
        return
    from identification import model_file

    source = None if args.from_file is None else str(args.from_file)
    model = model_file.from_result(result, record_path=source)
    if args.save is not None:
        model_file.save(model, args.save, overwrite=args.overwrite)
    if args.mat is not None:
        model_file.save(model, args.mat, overwrite=args.overwrite)

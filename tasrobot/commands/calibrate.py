"""``tasrobot calibrate``: fit the DC joints of the MJCF to every figure the thesis measured.

    tasrobot calibrate [--joint J] [--check] [--from-scratch] [--rounds R] [--budget N]
                       [--passes P] [--workers W] [--write [--out FILE] [--overwrite]] [--json]

Runs the one calibration of `calibration.fit` (Tables 5.2-2, 5.3-1, 5.4-1, 5.5-6, eqs
4.7-5, §8.1, the replay's goal accuracy and repeatability) and prints each figure beside
the thesis's value with the twin's and the residual in units of its band, then each
joint's fitted design and MJCF numbers. The fit starts from the model's own numbers (a
calibrated model keeps them, byte for byte); ``--from-scratch`` starts it from the
thesis's plant and searches the whole bound. ``--check`` measures the figures of the
model as it is, without fitting. The MJCF is written only with ``--write`` (to
``models/tasrobot0.xml`` unless ``--out``; an existing file needs ``--overwrite``, and is
claimed before the work starts).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from tasrobot.commands.options import add_json, add_overwrite, check_range
from tasrobot.output import print_json
from thesis import DC_JOINTS

__all__ = ["HELP", "add_arguments", "run"]


#: The command's line in ``tasrobot --help``.
HELP = "fit the DC joints' motor and friction to every figure the thesis measured"


def add_arguments(p) -> None:
    p.add_argument(
        "--joint",
        choices=DC_JOINTS,
        action="append",
        help="calibrate only this joint (repeatable; default all three)",
    )
    p.add_argument(
        "--check",
        action="store_true",
        help="measure the figures of the model as it is, without fitting",
    )
    p.add_argument(
        "--from-scratch",
        action="store_true",
        help="fit from the thesis's plant and the project's starting constants, not from "
        "the model's own numbers (the whole search: minutes)",
    )
    p.add_argument(
        "--rounds",
        type=int,
        default=3,
        metavar="R",
        help="fixed-point and search rounds per joint (0..5)",
    )
    p.add_argument(
        "--budget",
        type=int,
        default=8,
        metavar="N",
        help="experiment sets per search round (1..50)",
    )
    p.add_argument(
        "--passes",
        type=int,
        default=1,
        metavar="P",
        help="passes over the joints, each with the others at the last pass's numbers (1..4)",
    )
    p.add_argument("--workers", type=int, default=2, metavar="W", help="worker processes (1..3)")
    p.add_argument("--write", action="store_true", help="write the calibrated MJCF")
    p.add_argument(
        "--out",
        default=None,
        metavar="FILE",
        help="where --write writes (default models/tasrobot0.xml)",
    )
    add_overwrite(p, "--out file")
    add_json(p)


def _check(args) -> tuple[str, ...]:
    check_range("--rounds", args.rounds, 0, 5)
    check_range("--budget", args.budget, 1, 50)
    check_range("--passes", args.passes, 1, 4)
    check_range("--workers", args.workers, 1, 3)
    if args.check and args.write:
        raise ValueError("--check measures the model as it is: it has nothing to --write")
    if args.check and args.from_scratch:
        raise ValueError("--check measures the model as it is: it fits nothing --from-scratch")
    if (args.out is not None or args.overwrite) and not args.write:
        raise ValueError("--out and --overwrite go with --write")
    joints = tuple(dict.fromkeys(args.joint or DC_JOINTS))
    return joints


def _target(args):
    from files import claim
    from twin.mjcf.paths import scene_path

    out = args.out if args.out is not None else scene_path().parent / "tasrobot0.xml"
    return claim(out, overwrite=args.overwrite, what="MJCF")


def _figure_rows(figures) -> list[str]:
    head = (
        f"{'figure':<34}{'source':<20}{'unit':<7}{'thesis':>10}{'twin':>10}"
        f"{'residual':>10}{'weight':>8}  band"
    )
    lines = [head, "-" * len(head)]
    for f in figures:
        twin = f"{f.twin:10.4g}" if f.twin == f.twin else f"{'-':>10}"
        residual = f"{f.residual:>+10.2f}" if f.residual == f.residual else f"{'-':>10}"
        bound = "<= " if f.bound_only else ""
        lines.append(
            f"{f.key:<34}{f.source[:19]:<20}{f.unit:<7}{bound + format(f.thesis, '.4g'):>10}"
            f"{twin}{residual}{f.weight:>8.1f}  {'in' if f.within_band else 'OUT'}"
        )
    return lines


def _param_rows(fits) -> list[str]:
    lines = []
    for fit in fits:
        d, q, fr = fit.design, fit.params, fit.design.friction
        lines.append(
            f"{fit.joint}: design k {d.k:.5g} V/s/V, T3 {d.t3_s:.5g} s, T4 {d.t4_s:.5g} s, "
            f"R {d.r_ohm:.4g} ohm, N {d.gear:g}, B/J {d.viscous_per_s:g}/s; static "
            f"{fr.static_v:.3g} V, static/Coulomb {fr.ratio:.3g}, Stribeck "
            f"{fr.stribeck_rad_s:.3g} rad/s, tight spot {fr.peak_v:.3g} V"
        )
        lines.append(
            f"    MJCF: K {q.k_nm_per_a:.6g} N m/A, L {q.inductance_h:.6g} H, armature "
            f"{q.armature:.6g}, damping {q.damping:.6g}, lugre "
            f"{' '.join(f'{x:.6g}' for x in q.lugre)}; objective {fit.objective:.3g} "
            f"({fit.evaluations} experiment sets, {fit.wall_s:.0f} s)"
        )
    return lines


def _document(cal, fits, wall_s: float, written) -> dict:
    from dataclasses import asdict

    return {
        "objective": cal.objective,
        "figures": [f.to_dict() for f in cal.figures],
        "joints": {
            fit.joint: {
                "design": asdict(fit.design),
                "params": fit.params._asdict(),
                "objective": fit.objective,
                "evaluations": fit.evaluations,
                "wall_s": fit.wall_s,
            }
            for fit in fits
        },
        "wall_s": wall_s,
        "written": None if written is None else str(written),
    }


def run(args) -> int:
    joints = _check(args)
    target = _target(args) if args.write else None
    try:
        return _run(args, joints, target)
    finally:
        if target is not None:
            target.release()


@contextmanager
def _cluster(workers: int) -> Iterator[Callable[[], object]]:
    """The embedded cluster, started in a thread while this process goes on to import and
    plan the calibration: yields ``take() -> client`` (it waits for the start; None for
    one worker), and closes the cluster on leaving.

    The fork server is asked for first, here, with the experiments' common modules to
    import (`calibration.WORKER_MODULES`), beside this process's import of
    ``distributed``; the workers register only once it has imported them, and this
    process's own work until its first submission runs meanwhile
    (docs/decisions.md#calibration-start-up).
    """
    if workers <= 1:
        yield lambda: None
        return
    from concurrent.futures import ThreadPoolExecutor

    from calibration import WORKER_MODULES
    from parallel.cluster import start_client, start_fork_server

    start_fork_server(WORKER_MODULES)  # on the main thread: it ignores Ctrl-C there
    pool = ThreadPoolExecutor(1, thread_name_prefix="cluster-start")
    starting = pool.submit(start_client, workers, preload=WORKER_MODULES)
    pool.shutdown(wait=False)
    try:
        yield lambda: starting.result()[0]
    finally:
        if starting.exception() is None:  # waits for a start still under way
            client, cluster = starting.result()
            client.close()
            cluster.close()


def _run(args, joints, target) -> int:
    t0 = time.perf_counter()
    with _cluster(args.workers) as take:
        cal = _measure(args, joints, take)
    written = target.write_text(cal.text) if target is not None else None
    wall = time.perf_counter() - t0
    if args.json:
        print_json(_document(cal, cal.fits, wall, written))
        return 0
    what = "measured" if args.check else "calibrated"
    print(f"Tasrobot0 twin {what} against the thesis ({', '.join(joints)}; {wall:.0f} s)")
    print("\n".join(_figure_rows(cal.figures)))
    print(f"objective (weighted sum of squared residuals): {cal.objective:.4g}")
    if not args.check:
        print("\n".join(_param_rows(cal.fits)))
    print(f"wrote {written}" if written else "MJCF not written (pass --write to write it)")
    return 0


def _measure(args, joints, take):
    """The check's figures, or the calibration, on the cluster ``take()`` gives once this
    process has imported and counted them (None: here)."""
    from tasrobot.progress import Progress

    if args.check:
        from calibration import check

        total = check.check_tasks(joints)
        client = take()
        with Progress(total, "measuring figures", enabled=not args.json) as bar:
            return check.check(joints, progress=bar.update, workers=1, client=client)
    from calibration import fit as calfit

    total = 1 + sum(
        calfit.evaluations_per_joint(
            args.rounds, args.budget, args.passes, None if args.from_scratch else j
        )
        for j in joints
    )
    client = take()
    with Progress(total, "calibrating", enabled=not args.json) as bar:
        cal = calfit.calibrate(
            joints,
            workers=1,
            rounds=args.rounds,
            budget=args.budget,
            passes=args.passes,
            progress=bar.update,
            from_scratch=args.from_scratch,
            client=client,
        )
        bar.update(total)
    return cal

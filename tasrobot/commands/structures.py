"""``tasrobot structures``: choose a model structure for a DC joint, and compare classes (§4.3).

    tasrobot structures --joint body|shoulder|elbow [--model SCENE.xml]
                        [--from FILE --validation-record FILE] [--criterion C]
                        [--grid arx|oe [--offset]] [--na LO HI] [--nb LO HI] [--nk LO HI]
                        [--clock S] [--samples N] [--json]

Fits ARX(na, nb, nk) by least squares for every point of the grid on one record and
scores each on a second by its one-step prediction loss with MDL, AIC and FPE (MATLAB's
``arxstruc``/``selstruc``; :mod:`identification.structures`); then fits ARX, ARMAX, OE,
Box–Jenkins (prediction-error method, :mod:`identification.pem`), an N4SID state-space
model (:mod:`identification.subspace`) at the selected orders, and the thesis's class
k/(s(T3 s+1)(T4 s+1)), and gives each one's fit on the second record simulated from rest
(MATLAB's ``compare``; :mod:`identification.model_classes`).

Without ``--from`` both records are SYSID2 experiments on the twin (``--model``'s
plant) at §4.7's settings for the joint, the second with the PRBS rotated by 2048.
``--from`` and ``--validation-record`` take saved records (``identify --record``'s
``.npz`` or a bench CSV), each starting at rest. ``--criterion`` is ``mdl`` (default),
``aic``, ``fpe`` or ``loss``; ``--na``/``--nb``/``--nk`` bound the grid (inclusive).
``--grid oe`` scores the output-error models OE(n, n, nk) that zero-order-hold sampling
of an ``n``-pole plant gives, ``n`` over ``--na`` and ``nk`` over ``--nk`` (``--nb`` is
``n``), instead of ARX's (docs/decisions.md#zoh-order-selection), each on the increments
of its validation error (docs/decisions.md#oe-increments); with ``--offset`` each is
fitted with a constant input offset (a load torque, e.g. gravity's on the shoulder)
that also drives its validation simulation. ``--clock`` and
``--samples`` set the twin experiments' sampling interval and length (default §4.7's).
"""

from __future__ import annotations

import dataclasses

from tasrobot.commands.options import add_joint_records, add_json, check_validation_record
from tasrobot.output import json_ready, print_json

__all__ = ["HELP", "add_arguments", "run"]

#: The command's line in ``tasrobot --help``.
HELP = "choose ARX or OE orders by MDL/AIC/FPE and compare ARX, ARMAX, OE, BJ, N4SID"


def add_arguments(p) -> None:
    add_joint_records(
        p,
        from_help="the estimation record (.npz or .csv) instead of a twin run",
        validation_help="with --from: the validation record",
    )
    p.add_argument(
        "--criterion", default="mdl", metavar="C", help="mdl, aic, fpe or loss (default mdl)"
    )
    p.add_argument(
        "--grid",
        choices=("arx", "oe"),
        default="arx",
        help="ARX orders (default) or the OE structures of a ZOH-sampled plant",
    )
    p.add_argument(
        "--offset",
        action="store_true",
        help="with --grid oe: estimate a constant input offset (a load torque) with each",
    )
    p.add_argument(
        "--clock", type=float, default=None, metavar="S", help="twin runs' sample interval, s"
    )
    p.add_argument(
        "--samples", type=int, default=None, metavar="N", help="twin runs' samples, 1..4095"
    )
    for name, hi in (("na", 5), ("nb", 5), ("nk", 3)):
        p.add_argument(
            f"--{name}",
            type=int,
            nargs=2,
            default=(1, hi),
            metavar=("LO", "HI"),
            help=f"{name}'s range, inclusive",
        )
    add_json(p)


def _grid(args) -> dict[str, range]:
    grid = {}
    for name, least in (("na", 1), ("nb", 1), ("nk", 1)):
        lo, hi = getattr(args, name)
        if not least <= lo <= hi <= 20:
            raise ValueError(f"--{name}: need {least} <= LO <= HI <= 20, got {lo} {hi}")
        grid[name] = range(lo, hi + 1)
    return grid


def _records(args):
    """The estimation and validation records: from files, or two twin experiments."""
    check_validation_record(args)
    if args.from_file is not None and (args.clock is not None or args.samples is not None):
        raise ValueError("--clock and --samples set the twin runs: not with --from")
    if args.from_file is not None:
        if args.validation_record is None:
            raise ValueError("--from needs --validation-record (the second record)")
        from identification.record_file import load_any

        return load_any(args.from_file, args.joint), load_any(args.validation_record, args.joint)
    from identification.experiment import run_experiment, thesis_settings
    from identification.model_classes import VALIDATION_ROTATION
    from twin.system import Twin

    settings = thesis_settings(args.joint, clock_s=args.clock, samples=args.samples)
    records = []
    for rotation in (0, VALIDATION_ROTATION):
        twin = Twin(model_path=args.model) if args.model is not None else Twin()
        records.append(run_experiment(twin, dataclasses.replace(settings, rotation=rotation)))
    return tuple(records)


def run(args) -> int:
    from identification.model_classes import compare_classes
    from identification.structures import CRITERIA

    if args.criterion not in CRITERIA:
        raise ValueError(f"--criterion must be one of {', '.join(CRITERIA)}")
    grid = _grid(args)
    if args.offset and args.grid != "oe":
        raise ValueError("--offset needs --grid oe")
    if args.model is not None:
        from twin.modelling.joint_parameters import check_model_file

        check_model_file(args.model)
    estimation, validation = _records(args)
    result = compare_classes(
        estimation,
        validation,
        criterion=args.criterion,
        grid=grid,
        grid_class=args.grid,
        offset=args.offset,
    )
    if args.json:
        print_json(json_ready(result.to_dict()))
        return 0
    _print(result)
    return 0


def _print(result) -> None:
    key = result.criterion
    best = sorted(result.grid, key=lambda s: getattr(s, key))[:5]
    kind = result.grid_class.upper()
    print(f"{result.joint}: {kind} structures on the validation record, best by {key}")
    print(f"  {'na':>3} {'nb':>3} {'nk':>3} {'loss':>10} {'MDL':>10} {'AIC':>10} {'FPE':>10}")
    for s in best:
        print(
            f"  {s.na:>3} {s.nb:>3} {s.nk:>3} {s.loss:>10.4g} {s.mdl:>10.1f} "
            f"{s.aic:>10.1f} {s.fpe:>10.4g}"
        )
    sel = result.selected
    print(f"selected: {kind}({sel.na},{sel.nb},{sel.nk})")
    print(f"  {'class':<7} {'fit on validation %':>20}  orders")
    for row in result.classes:
        fit = "-" if row.error else f"{row.validation_fit_percent:.3f}"
        orders = ", ".join(f"{k}={v}" for k, v in row.orders.items())
        print(f"  {row.name:<7} {fit:>20}  {orders}" + (f"  ({row.error})" if row.error else ""))

"""``tasrobot validate``: a saved model on any record (MATLAB's ``compare`` and ``resid``; §4.7).

    tasrobot validate MODEL.json --from RECORD [--json]

``MODEL.json`` is ``tasrobot identify --save``'s model file; ``RECORD`` any record of the
same joint and sample interval (``identify --record``'s ``.npz`` or a bench CSV). Prints
the model's fit on the record simulated from the record's first outputs, the whiteness
and input-correlation tests of its output error (99 % bounds), and notes when the record
is the one the model was estimated on or was measured on another plant
(:mod:`identification.model_check`).
"""

from __future__ import annotations

from pathlib import Path

from tasrobot.commands.options import add_from, add_json
from tasrobot.output import json_ready, print_json

__all__ = ["HELP", "add_arguments", "run"]


#: The command's line in ``tasrobot --help``.
HELP = "a saved model's fit and residual tests on any record"


def add_arguments(p) -> None:
    p.add_argument("model", type=Path, metavar="MODEL.json", help="identify --save's model file")
    add_from(p, "the record to validate on (.npz or .csv)", required=True)
    add_json(p)


def run(args) -> int:
    from identification import model_file
    from identification.model_check import check_model
    from identification.record_file import load_any

    model = model_file.load(args.model)
    record = load_any(args.from_file, model.joint)
    if abs(record.sample_interval_s - model.dt_s) > 1e-9 * model.dt_s:
        raise ValueError(
            f"{args.from_file}: sampled every {record.sample_interval_s:g} s, the model "
            f"{args.model}'s field 'dt_s' every {model.dt_s:g} s"
        )
    result = check_model(model, record)
    if args.json:
        print_json(json_ready(result.to_dict()))
        return 0
    r = result.residuals
    print(f"{args.model} on {args.from_file} ({result.joint}, {result.samples} samples)")
    print(f"  fit (compare): {result.fit_percent:.2f} %")
    print(f"  residual whiteness: {'pass' if r.autocorrelation_ok else 'FAIL'}")
    print(f"  residual-input correlation: {'pass' if r.cross_correlation_ok else 'FAIL'}")
    for note in result.notes:
        print(f"  note: {note}")
    return 0

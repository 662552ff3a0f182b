"""A saved model on any record (§4.7's fit on fresh data): MATLAB's ``compare`` and
``resid`` for a model file (:mod:`identification.model_file`).

:func:`check_model` simulates the model on the record's input from the record's own
first outputs (:func:`identification.validate.validate`), gives the fit ``100·(1 −
‖y − ŷ‖/‖y − ȳ‖)``, and tests the output error for whiteness and for correlation with
the input (:func:`identification.uncertainty.residual_analysis`, 99 % bounds). It also
says what the pair is: the record the model was estimated on (the same SHA-256), or a
record of another plant (the record names another MJCF than the model file does).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from identification.model_file import SavedModel, record_sha256
from identification.record_file import ExperimentRecord
from identification.uncertainty import ResidualAnalysis, residual_analysis
from identification.validate import validate
from records import Record

__all__ = ["ModelCheck", "check_model"]


@dataclass(frozen=True)
class ModelCheck(Record):
    """A model's fit and residual tests on one record, and what the pair is."""

    joint: str
    samples: int
    fit_percent: float
    residuals: ResidualAnalysis
    same_record: bool
    notes: list[str]


def _same_path(a: str | None, b: str | None) -> bool:
    if a is None or b is None:
        return True
    return Path(a).resolve() == Path(b).resolve()


def check_model(model: SavedModel, record: ExperimentRecord) -> ModelCheck:
    """``compare`` and ``resid`` of ``model`` on ``record``.

    Parameters
    ----------
    model
        A loaded model file.
    record
        Any record of the model's joint at the model's sample interval.

    Returns
    -------
    ModelCheck
        The fit (%), the residual tests and notes on the pair.
    """
    if record.joint != model.joint:
        raise ValueError(f"the model is of the {model.joint}, the record of the {record.joint}")
    if abs(record.sample_interval_s - model.dt_s) > 1e-9 * model.dt_s:
        raise ValueError(
            f"the model is sampled every {model.dt_s:g} s, the record every "
            f"{record.sample_interval_s:g} s"
        )
    x, y = record.input_codes.astype(float), record.output_codes.astype(float)
    v = validate(model.arx(), x, y)
    resid = residual_analysis(v.output_error, x)
    same = record_sha256(record) == model.record_sha256
    notes = []
    if same:
        notes.append("this is the record the model was estimated on: the fit is not a validation")
    plant = record.twin_parameters.get("model_path")
    if not _same_path(None if plant is None else str(plant), model.mjcf_path):
        notes.append(
            f"the model was identified on {model.mjcf_path}, the record measured on {plant}: "
            "another plant"
        )
    return ModelCheck(model.joint, record.samples, v.fit_percent, resid, same, notes)

"""The reported model on a second experiment: MATLAB's ``compare`` (thesis §4.7, eq. 4.7-4).

The model identified from one record is simulated on another record of the same joint
(another PRBS rotation, same settings); its fit there says whether it generalises. With
a grey-box fit (:mod:`identification.greybox`) its physical model is simulated beside it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from identification.arx import ArxModel
from identification.record_file import ExperimentRecord
from identification.validate import fit_percent, validate
from records import Record
from twin.labmaster import CODES_PER_VOLT

if TYPE_CHECKING:
    from identification.greybox import GreyboxResult

__all__ = ["FreshValidation", "fresh_validation"]


@dataclass(frozen=True)
class FreshValidation(Record):
    """MATLAB's ``compare`` on a second experiment: the reported model's fit there."""

    rotation: int | None
    fit_percent: float
    greybox_fit_percent: float | None
    record: ExperimentRecord
    simulated: np.ndarray

    json_omit = ("greybox_fit_percent", "record", "simulated")
    json_order = ("fit_percent", "rotation")


def fresh_validation(
    model: ArxModel, rec: ExperimentRecord, gb: GreyboxResult | None
) -> FreshValidation:
    """The reported (and grey-box) model simulated on a second record.

    Parameters
    ----------
    model : ArxModel
        The reported discrete model (codes in, codes out).
    rec : ExperimentRecord
        The second experiment on the same joint.
    gb : GreyboxResult or None
        The grey-box fit, simulated too when given.

    Returns
    -------
    FreshValidation
        The fits in per cent (NRMSE) and the reported model's simulated output (codes).
    """
    x = rec.input_codes.astype(float)
    y = rec.output_codes.astype(float)
    val = validate(model, x, y)
    gb_fit = None
    if gb is not None:
        from identification.greybox import grey_values
        from twin.modelling.single_joint import JointPlant

        sim = JointPlant(gb.fitted).simulate(
            [grey_values(gb.fitted)],
            rec.input_codes,
            sample_interval_s=rec.sample_interval_s,
            codes_per_volt=CODES_PER_VOLT,
        )[0]
        gb_fit = fit_percent(y, sim + y[0])
    return FreshValidation(rec.rotation, val.fit_percent, gb_fit, rec, val.simulated)

"""The reported model on a second experiment: MATLAB's ``compare`` (thesis §4.7, eq. 4.7-4).

The model identified from one record is run on another record of the joint (another
PRBS rotation, same settings) as MATLAB's ``compare`` runs it, and on its own record the
same way, so that the two figures compare like with like:

* the simulation fit (``compare(data, m)``: infinite horizon, the initial state estimated,
  :func:`identification.validate.simulate_estimated_start`). For an integrating plant it
  says little about generalisation: the record's spread ‖y − mean y‖ (the fit's
  denominator) is the random walk the PRBS happened to take, and every small error in the
  gain or an unmodelled friction integrates into a drift over the whole record;
* the ``PREDICTION_HORIZON``-step-ahead prediction fit (``compare(data, m, k)``,
  :func:`identification.validate.predict`): the model's dynamics over a horizon, restarted
  from the measured outputs; the figure the generalisation verdict is taken on
  (docs/decisions.md#identification-fresh-fit).

With a grey-box fit (:mod:`identification.greybox`) its physical model is simulated from
rest beside it (the record starts at rest, so its initial state is known), and the
linear model its parameters imply is predicted like the black-box. The records' plants
(the MJCF each names) are compared: a record of another plant is no fresh data.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from identification.arx import ArxModel
from identification.record_file import ExperimentRecord
from identification.saved import record_plant, same_model
from identification.validate import fit_percent, predict, simulate_estimated_start
from records import Record
from twin.labmaster import CODES_PER_VOLT

if TYPE_CHECKING:
    from identification.greybox import GreyboxResult

__all__ = [
    "PREDICTION_HORIZON",
    "GENERALISATION_MARGIN",
    "ModelFits",
    "FreshValidation",
    "fresh_validation",
]

#: Samples ahead of the prediction fit (docs/decisions.md#identification-fresh-fit).
PREDICTION_HORIZON = 10
#: Percentage points by which the prediction fit on fresh data may fall below the fit on
#: the model's own record before the model is said not to generalise
#: (docs/decisions.md#identification-fresh-fit).
GENERALISATION_MARGIN = 20.0


@dataclass(frozen=True)
class ModelFits(Record):
    """One model's fits (%) on one record: simulation (initial state estimated) and the
    ``horizon``-step-ahead prediction."""

    simulation: float
    prediction: float


@dataclass(frozen=True)
class FreshValidation(Record):
    """MATLAB's ``compare`` of the black-box (and grey-box) on a second experiment and on
    the model's own record, and whether the two records name the same plant."""

    rotation: int | None
    horizon: int
    blackbox_fresh: ModelFits
    blackbox_own: ModelFits
    greybox_fresh: ModelFits | None
    greybox_own: ModelFits | None
    #: The MJCF each record names (None when it names none).
    estimation_plant: str | None
    fresh_plant: str | None
    record: ExperimentRecord
    simulated: np.ndarray

    json_omit = ("record", "simulated")
    json_omit_none = ("greybox_fresh", "greybox_own")
    derived = ("fit_percent", "same_plant")
    json_order = ("rotation", "fit_percent", "horizon", "blackbox_fresh", "blackbox_own")

    @property
    def fit_percent(self) -> float:
        """The black-box's simulation fit on the fresh record (%)."""
        return self.blackbox_fresh.simulation

    @property
    def greybox_fit_percent(self) -> float | None:
        """The grey-box's simulation fit on the fresh record (%), None without one."""
        return None if self.greybox_fresh is None else self.greybox_fresh.simulation

    @property
    def same_plant(self) -> bool | None:
        """Do both records name the same MJCF (None when either names none)?"""
        return same_model(self.estimation_plant, self.fresh_plant)


def _fits(model: ArxModel, rec: ExperimentRecord, horizon: int) -> tuple[ModelFits, np.ndarray]:
    x = rec.input_codes.astype(float)
    y = rec.output_codes.astype(float)
    sim = simulate_estimated_start(model, x, y)
    pred = predict(model, x, y, horizon)
    return ModelFits(fit_percent(y, sim), fit_percent(y, pred)), sim


def _greybox_fits(
    gb: GreyboxResult, rec: ExperimentRecord, horizon: int, simulated: np.ndarray | None = None
) -> ModelFits:
    """The grey-box's physical model simulated from rest (``simulated``, codes, when the
    fit already holds that simulation), and its implied linear model predicted
    ``horizon`` steps ahead."""
    from identification.greybox import grey_values
    from identification.second_order import physical_coefficients, zoh_model
    from twin.modelling.single_joint import JointPlant

    y = rec.output_codes.astype(float)
    if simulated is None:
        sim = JointPlant(gb.fitted).simulate(
            [grey_values(gb.fitted)],
            rec.input_codes,
            sample_interval_s=rec.sample_interval_s,
            codes_per_volt=CODES_PER_VOLT,
        )[0]
        simulated = sim + y[0]
    linear = zoh_model(*physical_coefficients(gb.fitted), rec.sample_interval_s)
    pred = predict(linear, rec.input_codes.astype(float), y, horizon)
    return ModelFits(fit_percent(y, simulated), fit_percent(y, pred))


def _fit_simulation(gb: GreyboxResult, own: ExperimentRecord) -> np.ndarray | None:
    """The fit's own simulation of its record when the fit's plant is the one
    :func:`_greybox_fits` builds (the base static level: the record stayed away from the
    tight spot), the same rollout bit for bit; None when it followed the profile."""
    from identification.greybox import _start_angle
    from twin.modelling.single_joint import JointPlant

    plant = JointPlant(gb.fitted, start_angle_rad=_start_angle(own, gb.fitted))
    return None if plant.position_dependent else gb.simulated


def fresh_validation(
    model: ArxModel,
    rec: ExperimentRecord,
    gb: GreyboxResult | None,
    own: ExperimentRecord,
    *,
    horizon: int = PREDICTION_HORIZON,
) -> FreshValidation:
    """The reported (and grey-box) model on a second record and on its own, as ``compare``.

    Parameters
    ----------
    model : ArxModel
        The reported discrete model (codes in, codes out).
    rec : ExperimentRecord
        The second experiment on the same joint.
    gb : GreyboxResult or None
        The grey-box fit, run too when given.
    own : ExperimentRecord
        The record the models were identified from.
    horizon : int
        The prediction fit's horizon (samples).

    Returns
    -------
    FreshValidation
        The fits in per cent (NRMSE), the plants the records name and the black-box's
        simulated output on the fresh record (codes).
    """
    fresh, sim = _fits(model, rec, horizon)
    mine, _ = _fits(model, own, horizon)
    g_fresh = g_own = None
    if gb is not None:
        g_fresh = _greybox_fits(gb, rec, horizon)
        g_own = _greybox_fits(gb, own, horizon, _fit_simulation(gb, own))
    return FreshValidation(
        rec.rotation,
        horizon,
        fresh,
        mine,
        g_fresh,
        g_own,
        record_plant(own),
        record_plant(rec),
        rec,
        sim,
    )

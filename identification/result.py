"""The record of one joint's identification and its JSON form (thesis §4.7, eq. 5.1-1).

:class:`IdentificationResult` holds every estimate, model and comparison
:func:`identification.workflow.analyse_record` made from one record, and gives the keys
``tasrobot identify --json`` promises (``to_dict``): the reported discrete and
continuous models as :class:`DiscreteSummary` and :class:`ContinuousSummary`, the fits,
the comparisons and the warnings (:mod:`identification.findings`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import control
import numpy as np

from identification import arx, d2c, findings
from identification.assess import BlackboxAssessment
from identification.experiment import ExperimentSettings
from identification.fresh_validation import FreshValidation
from identification.record_file import ExperimentRecord
from identification.refinement import OutputErrorRefinement
from identification.second_order import SecondOrder
from identification.validate import Validation
from records import Record
from twin.trace import ArmMotion

if TYPE_CHECKING:
    # Made by the entry point (eq. 4.2-1 on the record's parameters); only named here.
    from identification.greybox import GreyboxResult
    from identification.workflow import LinearisedModel

__all__ = ["DiscreteSummary", "ContinuousSummary", "IdentificationResult"]


@dataclass(frozen=True)
class DiscreteSummary(Record):
    """A discrete model as ``identify --json`` gives it: G(z) in descending powers of z
    and the ARX parameters θ = [B, A] (eq. 4.3-8)."""

    num: list[float]
    den: list[float]
    B: list[float]
    A: list[float]


@dataclass(frozen=True)
class ContinuousSummary(Record):
    """A continuous model as ``identify --json`` gives it: G(s) in descending powers of s
    and its thesis form k(b2 s² + b1 s + 1)/(s(T3 s + 1)(T4 s + 1)) (eq. 5.1-1)."""

    num: list[float]
    den: list[float]
    k: float
    T3: float | None
    T4: float | None
    b1: float
    b2: float


@dataclass
class IdentificationResult(Record):
    """Everything one joint's identification produced (:mod:`identification.workflow`)."""

    joint: str
    settings: ExperimentSettings
    record: ExperimentRecord
    rls: arx.RlsResult
    validation_rls: Validation
    refinement: OutputErrorRefinement
    validation: Validation
    discrete: arx.ArxModel
    continuous: control.TransferFunction
    form: d2c.ThesisForm
    rls_form: d2c.ThesisForm | None
    rls_conversion_error: str | None
    arx_refinement: OutputErrorRefinement
    arx_form: d2c.ThesisForm | None
    arx_conversion_error: str | None
    position_refinement: OutputErrorRefinement
    position_form: d2c.ThesisForm | None
    linearised: LinearisedModel
    step_test_k: float | None
    thesis: dict
    conversion_note: str | None
    wall_s: float
    simulated_s: float
    window: float
    p0: float
    method: str = "thesis"
    assessment: BlackboxAssessment | None = None
    fresh_validation: FreshValidation | None = None
    greybox: GreyboxResult | None = None
    #: The second-order form of each model run (``blackbox``, ``greybox``;
    #: :mod:`identification.second_order`).
    second_order: dict[str, SecondOrder] | None = None
    #: The grey-box's model parameters when given apart from the record's (``--model``
    #: with ``--from``), else None.
    model_parameters: dict | None = None
    #: The arm's motion during the experiment (``identify_joint(motion_rate_hz=...)``),
    #: on the record's clock; not part of :meth:`to_dict`.
    motion: ArmMotion | None = None

    @property
    def dt(self) -> float:
        """The record's sample interval (s)."""
        return self.record.sample_interval_s

    def time_constant_errors(self) -> findings.TimeConstantErrors:
        """Relative errors of T3, T4 (:func:`identification.findings.time_constant_errors`)."""
        return findings.time_constant_errors(self)

    def gain_comparison(self) -> findings.GainComparison:
        """Identified k against the linear and step-test k
        (:func:`identification.findings.gain_comparison`)."""
        return findings.gain_comparison(self)

    def dead_space_note(self) -> str:
        """How far the dead-space moved the gain
        (:func:`identification.findings.dead_space_note`)."""
        return findings.dead_space_note(self)

    def warnings(self) -> list[str]:
        """Everything the user should not miss (:func:`identification.findings.warnings`)."""
        return findings.warnings(self)

    @property
    def discrete_summary(self) -> DiscreteSummary:
        """The reported discrete model: G(z) in descending powers of z, and θ."""
        gd = self.discrete.tf()
        num, den = (np.asarray(p[0][0], dtype=float).tolist() for p in (gd.num, gd.den))
        return DiscreteSummary(num, den, self.discrete.b.tolist(), self.discrete.a.tolist())

    @property
    def continuous_summary(self) -> ContinuousSummary:
        """The reported continuous model: G(s) and its thesis form (eq. 5.1-1)."""
        gc, f = self.continuous, self.form
        num, den = (np.asarray(p[0][0], dtype=float).tolist() for p in (gc.num, gc.den))
        return ContinuousSummary(num, den, f.k, f.T3, f.T4, f.b1, f.b2)

    @property
    def refinement_summary(self) -> dict:
        """The output-error refinement without its model (given as ``discrete``)."""
        return self.refinement.to_dict(omit=("model",))

    #: JSON: the keys ``tasrobot identify --json`` promises, gathered from the parts.
    json_omit = (
        "settings", "record", "rls", "validation_rls", "refinement", "validation", "discrete",
        "continuous", "form", "rls_form", "rls_conversion_error", "arx_refinement",
        "arx_form", "arx_conversion_error", "position_refinement", "position_form",
        "linearised", "step_test_k", "method", "assessment", "fresh_validation", "greybox",
        "motion", "thesis", "conversion_note", "wall_s", "simulated_s", "window", "p0",
        "second_order", "model_parameters",
    )  # fmt: skip
    json_from = {
        "dt": "dt",
        "samples": "record.samples",
        "requested_samples": "record.requested_samples",
        "stopped_by_limit": "record.stopped_by_limit",
        "fit_percent": "validation.fit_percent",
        "fit_percent_rls": "validation_rls.fit_percent",
        "discrete": "discrete_summary",
        "discrete_rls": "rls.model",
        "continuous": "continuous_summary",
        "conversion_note": "conversion_note",
        "continuous_rls": "rls_form",
        "continuous_rls_error": "rls_conversion_error",
        "discrete_arx_oe": "arx_refinement.model",
        "fit_percent_arx_oe": "arx_refinement.fit_after_percent",
        "continuous_arx_oe": "arx_form",
        "continuous_arx_oe_error": "arx_conversion_error",
        "continuous_position_oe": "position_form",
        "fit_percent_position_oe": "position_refinement.fit_after_percent",
        "refinement": "refinement_summary",
        "twin_linearised": "linearised",
        "thesis": "thesis",
        "time_constant_errors": "time_constant_errors",
        "gain": "gain_comparison",
        "dead_space_note": "dead_space_note",
        "settings": "settings",
        "window": "window",
        "p0": "p0",
        "p_diag_final": "rls.p_diag_final",
        "record": "record",
        "wall_s": "wall_s",
        "simulated_s": "simulated_s",
        "uncertainty": "assessment.uncertainty",
        "residuals": "assessment.residuals",
        "validation": "fresh_validation",
        "greybox": "greybox",
        "second_order": "second_order",
        "warnings": "warnings",
    }

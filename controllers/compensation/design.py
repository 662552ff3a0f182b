"""The ``design`` workflow: plant, gain, lag network, margins and steps of model and twin (ch. 5).

For one DC joint:

1. Plant: the thesis's (eqs 5.2-9..11 with Tables 5.2-2, 5.3-1, 5.4-1) or one identified on
   the twin (:func:`identified_joint`, through ``identification.workflow``).
2. Gain A: given, or the joint's (Table 5.5-1); the steady-state error report of
   :mod:`controllers.compensation.gain` (eqs 5.3-1, 5.4-1) beside the thesis's printed values.
3. Lag network (T1, T2): given, designed for a target phase margin
   (:func:`controllers.compensation.lag.design_lag`), or the thesis's (Table 5.5-4).
4. Margins: exact, and the thesis's asymptotic reading (:mod:`controllers.compensation.analysis`).
5. Steps: the non-linear model (:mod:`controllers.compensation.loop_sim`) and, optionally, the twin
   through ``Twin.host`` (:mod:`controllers.compensation.steps_on_twin`), beside Tables
   5.5-5 / 5.5-6.

The :class:`DesignResult` is handed up: the application logs it to Rerun and prints it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from controllers.compensation.analysis import Margins, asymptotic_margins, exact_margins, joint_loop
from controllers.compensation.gain import GainReport, gain_report
from controllers.compensation.lag import LagTimes, design_lag
from controllers.compensation.loop_sim import THESIS_SIM, StepResponse, simulate_step
from controllers.compensation.plants import (
    DC_JOINTS,
    JointData,
    joint_from_identified,
    thesis_joint,
    thesis_table_5_5_4_margins,
    thesis_table_5_5_5,
    thesis_table_5_5_6,
)
from lab.steptest import StepCharacteristics
from records import Record

__all__ = ["DesignResult", "design", "identified_joint", "joint_from_model_file"]


@dataclass(frozen=True)
class PlantSummary(Record):
    """The plant a design used (``design --json``'s ``plant``)."""

    source: str
    k: float
    ta_s: float
    tb_s: float
    wn_rad_s: float | None
    zeta: float | None

    json_none_for_nan = ("ta_s", "tb_s")


@dataclass(frozen=True)
class LagSummary(LagTimes):
    """The lag network (T1 s + 1)/(T2 s + 1) a design used, and where it came from."""

    source: str


@dataclass(frozen=True)
class MarginSummary(Record):
    """Exact margins of the compensated loop, its asymptotic ones and the uncompensated
    loop's exact ones (``design --json``'s ``margins``)."""

    gain_margin_db: float
    phase_margin_deg: float
    gain_crossover_rad_s: float
    phase_crossover_rad_s: float
    asymptotic_gain_margin_db: float
    asymptotic_phase_margin_deg: float
    uncompensated_gain_margin_db: float
    uncompensated_phase_margin_deg: float

    json_none_for_nan = True


@dataclass
class DesignResult(Record):
    """Everything the ``design`` command reports for one joint."""

    joint: JointData
    gain: float
    t1_s: float
    t2_s: float
    lag_source: str
    exact: Margins
    asymptotic: Margins
    uncompensated_exact: Margins
    gain_report: GainReport
    model_step: StepCharacteristics
    model_response: StepResponse = field(repr=False)
    twin_step: StepCharacteristics | None = None
    twin_response: Any = field(default=None, repr=False)

    def thesis(self) -> dict[str, Any]:
        """The thesis's reference values (Tables 5.5-4, 5.5-5, 5.5-6), labelled as such."""
        name = self.joint.name
        return {
            "lag": {"T1": thesis_joint(name).t1_s, "T2": thesis_joint(name).t2_s},
            "gain": thesis_joint(name).gain,
            "margins_table_5_5_4": thesis_table_5_5_4_margins()[name],
            "simulated_table_5_5_5": thesis_table_5_5_5()[name],
            "measured_table_5_5_6": thesis_table_5_5_6()[name],
        }

    @property
    def warnings(self) -> list[str]:
        """What the design's figures say is wrong: negative exact margins (an unstable
        loop, :attr:`controllers.compensation.analysis.Margins.warning`)."""
        return [w for w in (self.exact.warning,) if w]

    @property
    def plant_summary(self) -> PlantSummary:
        j = self.joint
        return PlantSummary(j.source, j.k, j.ta_s, j.tb_s, j.wn_rad_s, j.zeta)

    @property
    def lag_summary(self) -> LagSummary:
        return LagSummary(self.t1_s, self.t2_s, self.lag_source)

    @property
    def margin_summary(self) -> MarginSummary:
        e, a, u = self.exact, self.asymptotic, self.uncompensated_exact
        return MarginSummary(
            e.gain_margin_db,
            e.phase_margin_deg,
            e.gain_crossover_rad_s,
            e.phase_crossover_rad_s,
            a.gain_margin_db,
            a.phase_margin_deg,
            u.gain_margin_db,
            u.phase_margin_deg,
        )

    #: JSON: the joint by name, the plant, network and margins as blocks, the steps.
    json_omit = (
        "joint",
        "t1_s",
        "t2_s",
        "lag_source",
        "exact",
        "asymptotic",
        "uncompensated_exact",
        "model_response",
        "twin_response",
    )
    json_rename = {"gain_report": "steady_state"}
    json_from = {
        "joint": "joint.name",
        "plant": "plant_summary",
        "lag": "lag_summary",
        "margins": "margin_summary",
        "thesis": "thesis",
    }
    json_order = ("joint", "plant", "gain", "lag", "margins", "steady_state")
    derived = ("warnings",)


def identified_joint(
    joint: str,
    twin: Any = None,
    progress: Callable[[float], None] | None = None,
    *,
    samples: int | None = None,
) -> JointData:
    """Identify ``joint`` on a twin (a fresh one if None) with ``identification.workflow``.

    The identified plant's velocity constant and time constants replace the thesis's; the
    non-linear data, gain and network stay the thesis's (Tables 5.2-2..5.5-4).  See
    :func:`controllers.compensation.steps_on_twin.identify_plant`.
    """
    from controllers.compensation.steps_on_twin import identify_plant

    fields = identify_plant(joint, twin=twin, progress=progress, samples=samples)
    return joint_from_identified(joint, **fields)


def design(
    joint: str,
    *,
    plant: str = "thesis",
    gain: float | None = None,
    lag: tuple[float, float] | None = None,
    target_pm_deg: float | None = None,
    step_v: float = 5.0,
    duration_s: float = 8.0,
    run_twin: bool = True,
    twin: Any = None,
    joint_data: JointData | None = None,
    identification_samples: int | None = None,
    progress: Callable[[float], None] | None = None,
) -> DesignResult:
    """Run the design workflow for ``joint`` (see the module docstring).

    Parameters
    ----------
    joint, plant, joint_data, identification_samples
        The DC joint and its plant (:func:`_plant`).
    gain, lag, target_pm_deg
        Gain A (default Table 5.5-1's); network (T1, T2) in s or a phase margin (°) to
        design it for, exclusive (neither: Table 5.5-4's).
    step_v, duration_s, run_twin, twin
        The step (V, s), also on ``twin`` (fresh when ``None``) through ``Twin.host``.
    progress
        Called with the fraction done.

    Returns
    -------
    DesignResult
    """
    _check_arguments(joint, plant, gain, lag, target_pm_deg)

    def report(frac: float) -> None:
        if progress is not None:
            progress(frac)

    j = _plant(joint, plant, joint_data, identification_samples, progress)
    report(0.2)
    a = j.gain if gain is None else float(gain)
    t1, t2, source = _choose_lag(j, a, lag, target_pm_deg)
    loop = joint_loop(j, gain=a, lag=(t1, t2))
    resp = simulate_step(j, step_v, duration_s=duration_s, options=THESIS_SIM, gain=a, lag=(t1, t2))
    report(0.4)
    result = DesignResult(
        joint=j,
        gain=a,
        t1_s=t1,
        t2_s=t2,
        lag_source=source,
        exact=exact_margins(loop),
        asymptotic=asymptotic_margins(loop),
        uncompensated_exact=exact_margins(joint_loop(j, gain=a, compensated=False)),
        gain_report=gain_report(j, a),
        model_step=resp.characteristics,
        model_response=resp,
    )
    if run_twin:
        from controllers.compensation.steps_on_twin import twin_step

        tr = twin_step(joint, step_v, gain=a, lag=(t1, t2), duration_s=duration_s, twin=twin)
        result.twin_step = tr.characteristics
        result.twin_response = tr
    report(1.0)
    return result


def _plant(
    joint: str,
    plant: str,
    joint_data: JointData | None,
    samples: int | None,
    progress: Callable[[float], None] | None,
) -> JointData:
    """The plant: ``joint_data`` when given, else the thesis's (eqs 5.2-9..11) or, with
    ``plant="identified"``, one identified on a fresh twin (so that the twin that runs the
    step is not disturbed) with ``samples`` PRBS samples (default: the thesis's)."""
    if joint_data is not None:
        return joint_data
    if plant not in ("thesis", "identified"):
        return joint_from_model_file(joint, plant)
    if plant == "identified":
        return identified_joint(
            joint,
            progress=None if progress is None else (lambda f: progress(0.2 * f)),
            samples=samples,
        )
    return thesis_joint(joint)


def joint_from_model_file(joint: str, path) -> JointData:
    """The plant of a model file (``tasrobot identify --save``), as :func:`identified_joint`
    takes an identification: its time constants (or ωn, ζ), and its gain over the
    identification gain it was measured with (no step test goes with a file).

    Parameters
    ----------
    joint
        The joint the design is for; the file must be of it.
    path
        The model file (:mod:`identification.model_file`).

    Returns
    -------
    JointData
        The thesis's joint with the file's plant.
    """
    from identification import model_file

    model = model_file.load(path)
    if model.joint != joint:
        raise ValueError(f"{path} is a model of the {model.joint}, not the {joint}")
    k = model.k / float(model.settings["identification_gain"])
    label = f"identified, from {path} (§4.7, k / identification gain)"
    if model.T3_s is None or model.T4_s is None:
        return joint_from_identified(
            joint, k, wn_rad_s=model.wn_rad_s, zeta=model.zeta, source=label
        )
    ta, tb = sorted((model.T3_s, model.T4_s))
    return joint_from_identified(joint, k, ta, tb, source=label)


def _check_arguments(
    joint: str,
    plant: str,
    gain: float | None,
    lag: tuple[float, float] | None,
    target_pm_deg: float | None,
) -> None:
    """A ``ValueError`` naming the first argument :func:`design` cannot use."""
    if joint not in DC_JOINTS:
        raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    if plant not in ("thesis", "identified") and not str(plant).endswith(".json"):
        raise ValueError(
            f"plant must be 'thesis', 'identified' or a model file (.json), got {plant!r}"
        )
    if lag is not None and target_pm_deg is not None:
        raise ValueError("give either lag=(T1, T2) or target_pm_deg, not both")
    if gain is not None and not (gain > 0 and math.isfinite(gain)):
        raise ValueError(f"gain must be a finite number > 0, got {gain}")


def _choose_lag(
    j: JointData, gain: float, lag: tuple[float, float] | None, target_pm_deg: float | None
) -> tuple[float, float, str]:
    """The lag network: given, designed for a phase margin, or the thesis's (Table 5.5-4)."""
    if lag is not None:
        t1, t2 = float(lag[0]), float(lag[1])
        if t1 < 0 or t2 < 0:
            raise ValueError(f"lag T1, T2 must be >= 0, got {t1}, {t2}")
        return t1, t2, "given"
    if target_pm_deg is not None:
        d = design_lag(j, target_pm_deg, gain=gain)
        return d.t1_s, d.t2_s, f"designed for PM {target_pm_deg:g} deg"
    source = "thesis Table 5.5-4" if j.source == "thesis" else "thesis Table 5.5-4 network"
    return j.t1_s, j.t2_s, source

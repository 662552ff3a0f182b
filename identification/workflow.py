"""The identification programme of §4.7 for one joint, and for the three (thesis ch. 4).

This module is the entry point users call: :func:`identify_joint` (the experiment and its
analysis on a :class:`twin.Twin`), :func:`identify_joints` (the three joints, in two
worker processes by default — the machine has two cores — for the demo and the bench)
and :func:`analyse_record` (the analysis of a record, also a saved one,
:func:`load_saved`). It re-exports what a caller of those needs:
:class:`~identification.result.IdentificationResult`, :func:`load_saved`,
:func:`log_to_recording` and :func:`estimate`. The steps live in their own modules.

:func:`identify_joint` runs, on a :class:`twin.Twin`: the SYSID2 experiment
(:mod:`identification.experiment`) → SYSID3's recursive least squares from θ0 and P0 = p·I
(:mod:`identification.arx`) → the model's simulated output, errors and fit
(:mod:`identification.validate`), and the output-error refinement from the least-squares
estimate (:mod:`identification.refinement`, the thesis's steepest descent) → ZOH
conversion with the pole next to z = 1 taken as an exact integrator
(:mod:`identification.d2c`, App. C case 2, eq. 5.1-1; the fits are
:mod:`identification.estimation`) → comparison (:mod:`identification.findings`) with

* the twin's own linearised model: the joint's ``dcmotor`` read from the compiled MJCF,
  ``θ/V = N·K/(s[(L s + R)(J s + b) + N²K²])`` with gear N, motor constant K, armature
  resistance R and inductance L, joint inertia J (``mj_fullM`` at the experiment's pose,
  rotor armature included) and viscous damping b, times the pot gain and the
  identification gain. Dry friction (the LuGre dead-space) and cogging are left out: they
  are the non-linearity the thesis linearises away (§4.2);
* the thesis's result: eqs 4.7-1..3 converted here with T = 0.05 s
  (docs/thesis-errata.md#elbow-clock), with the ZOH-correct gain, labelled as the thesis's;
* the velocity constant the thesis's step test (§5.2, Table 5.2-2) measures on the twin
  (:func:`lab.characterise.step_test`), times the identification gain.

Decision (the fit step): on the twin, the ADC's ±½-code quantisation acts as white output
noise and the dry friction as an input-dependent disturbance, and equation-error least
squares is then biased: its two fast poles can land on the negative real axis, with no
real ZOH pre-image; the free ARX(3,3,1) output-error refinement fixes a linear record
but on the friction-laden twin it too can land on negative or near-cancelling poles. The
reported model is therefore the output-error fit inside the thesis's own model class,
``k/(s(T3 s+1)(T4 s+1))`` sampled by ZOH (eq. 5.2-5; §5.1 treats the zeros as parametric
errors), started from the refined ARX, from the RLS estimate and from a generic guess,
best kept; it is an ARX(3,3,1) in eq. 4.3-8's parametrisation with an exact real
pre-image. The RLS model and the free output-error ARX model are reported beside it with
their conversions (or why there is none). The thesis saw only a ~2% change from its
refinement.

Decision (which output error): the reported fit minimises the output error of the
sampled increments ``Δy − Δŷ`` (``refine_integrator_model(error="increments")``, ŷ
simulated from rest; the experiment starts at rest), not the position output error of
eq. 4.7-4. The dead-space costs the joint a little speed at every reversal; in position
those losses add up into a drift that the fit follows by bending the T3/T4 split. The
position-domain fit of the same class, started from the reported model, is printed
beside it (``continuous_position_oe`` and the note).

Decision (Coulomb nuisance term, ``coulomb=``):
:func:`identification.refinement.refine_integrator_model` can fit a Coulomb-friction
drive offset beside k, T3, T4 (``y = G(z)(x − f·s)``, s the measured direction of
motion). It is offered and off by default: on the twin's §4.7 records it moves the slow
time constants away from the linear model's. Fits whose model has no real ZOH pre-image
(a time constant driven to ~0 gives a pole at z = 0) are dropped from the starts before
the best is kept.
"""

from __future__ import annotations

import contextlib
import inspect
import multiprocessing
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import (
    FIRST_COMPLETED,
    Future,
    ProcessPoolExecutor,
    ThreadPoolExecutor,
    wait,
)
from dataclasses import dataclass, field, replace
from pathlib import Path
from queue import Empty
from typing import TYPE_CHECKING, NamedTuple

import control
import numpy as np

import thesis
from identification import d2c, dc_motor, second_order
from identification.assess import BlackboxAssessment, assess_blackbox
from identification.estimation import MIN_SAMPLES, ModelFits, estimate, fit_models
from identification.experiment import (
    DC_JOINTS,
    ExperimentSettings,
    run_experiment,
    run_experiment_with_motion,
    thesis_settings,
)
from identification.figures import log_to_recording
from identification.fresh_validation import FreshValidation, fresh_validation
from identification.record_file import ExperimentRecord
from identification.result import IdentificationResult
from identification.saved import SavedExperiment, load_saved, record_plant, record_settings
from identification.second_order import SecondOrder
from records import Record

if TYPE_CHECKING:
    from identification.greybox import GreyboxIteration, GreyboxResult
    from twin.modelling.single_joint import GreyboxValues

__all__ = [
    "THESIS_DISCRETE",
    "THESIS_DT_S",
    "MIN_SAMPLES",
    "LinearisedModel",
    "IdentificationResult",
    "linearised_model",
    "thesis_reference",
    "estimate",
    "SavedExperiment",
    "load_saved",
    "analyse_record",
    "identify_joint",
    "identify_joints",
    "log_to_recording",
]

#: Eqs 4.7-1..3: numerator (z², z, 1) and poles of G(z), the thesis's reference only.
THESIS_DISCRETE = {j: (list(m.num), list(m.poles)) for j, m in thesis.EQ_4_7_DISCRETE.items()}
#: Sampling interval with which eqs 4.7-1..3 give eqs 4.7-5a..c
#: (docs/thesis-errata.md#elbow-clock).
THESIS_DT_S = thesis.EQ_4_7_CONVERSION_DT_S

Progress = Callable[[float, float], None]
#: The analyses :func:`analyse_record` offers.
METHODS = ("thesis", "greybox", "both")
#: The stages :func:`analyse_record` reports to its ``stage`` callback, in order (the
#: step test, the grey-box and the wait for a validation run still going only when
#: they run); :func:`identify_joint` adds ``experiment`` before them and
#: ``validation run`` from the validation run's thread as it starts.
ANALYSIS_STAGES = (
    "estimation",
    "step test",
    "residual tests",
    "grey-box",
    "waiting for the validation run",
    "fresh validation",
)


@dataclass(frozen=True)
class LinearisedModel(Record):
    """The twin's joint, linearised: ``k/(s(T3 s + 1)(T4 s + 1))`` pot V per DAC V.

    With complex poles ``T3``/``T4`` are None and ``form`` holds ``wn`` and ``zeta``.
    """

    k: float
    T3: float | None
    T4: float | None
    identification_gain: float
    tf: control.TransferFunction = field(repr=False)
    form: d2c.ThesisForm | None = field(default=None, repr=False)

    @property
    def motor_k(self) -> float:
        """Velocity constant per armature volt (pot V/s per V), ``k / G_id``."""
        return self.k / self.identification_gain

    @property
    def complex_form(self) -> d2c.ThesisForm | None:
        """The thesis form when the poles are a complex pair (``T3`` None), else None."""
        return self.form if self.T3 is None else None

    #: JSON: the fields and ``motor_k``; ``wn`` and ``zeta`` only for a complex pair.
    json_omit = ("tf", "form")
    derived = ("motor_k",)
    json_from = {"wn": "complex_form.wn", "zeta": "complex_form.zeta"}
    json_omit_none = ("wn", "zeta")


def linearised_model(params: dict) -> LinearisedModel:
    """The linear model of eq. 4.2-1 (:func:`identification.dc_motor.forward`) from
    :func:`identification.experiment.twin_parameters`' dict.

    Parameters
    ----------
    params : dict
        The twin parameters (SI; ``identification_gain`` and ``pot_v_per_rad`` V/rad).

    Returns
    -------
    LinearisedModel
        ``k`` (pot V/s per DAC V), T3, T4 (s) and the transfer function.
    """
    motor = dc_motor.DCMotor(
        params["resistance_ohm"],
        params["inductance_h"],
        params["motor_constant_nm_per_a"],
        params["gear"],
        params["inertia_kg_m2"],
        params["damping_nms_per_rad"],
    )
    g_id = params["identification_gain"]
    linear = dc_motor.forward(motor, g_id * params["pot_v_per_rad"])
    quad = np.array(linear.denominator)
    g = control.tf([linear.k], np.polymul(quad / quad[2], [1.0, 0.0]))
    form = d2c.thesis_form(g)
    return LinearisedModel(
        k=linear.k, T3=form.T3, T4=form.T4, identification_gain=g_id, tf=g, form=form
    )


def thesis_reference(joint: str) -> dict:
    """The thesis's model of ``joint``: eq. 4.7-x and its conversion (T = 0.05 s)."""
    if joint not in THESIS_DISCRETE:
        raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    num, poles = THESIS_DISCRETE[joint]
    gz = control.tf(num, np.real(np.poly(poles)), THESIS_DT_S)
    form = d2c.thesis_form(d2c.appendix_c(gz, integrator=True))
    from lab.characterise import THESIS as STEP_THESIS

    return {
        "source": f"thesis eq. 4.7-{DC_JOINTS.index(joint) + 1} converted with "
        f"T = {THESIS_DT_S:g} s (App. C case 2)",
        "discrete_num": list(num),
        "discrete_poles": list(poles),
        **form.to_dict(),
        "step_test_k": STEP_THESIS[joint]["k"],
    }


def identify_joint(
    twin,
    joint: str,
    *,
    settings: ExperimentSettings | None = None,
    progress: Progress | None = None,
    validation_rotation: int | None = None,
    motion_rate_hz: float | None = None,
    excitation: np.ndarray | None = None,
    **analysis,
) -> IdentificationResult:
    """The §4.7 programme for one joint on ``twin``: SYSID2's experiment, then
    :func:`analyse_record` on its record.

    Parameters
    ----------
    twin
        A powered :class:`twin.Twin`.
    joint : str
        ``body``, ``shoulder`` or ``elbow``.
    settings : ExperimentSettings, optional
        Experiment settings; default :func:`thesis_settings` for the joint.
    progress : callable, optional
        ``progress(done, total)``; total is the sample count, plus the validation run's
        samples when there is one, plus 3 (estimation, refinement, conversion and
        comparison). It, ``greybox_progress`` and ``stage`` are called under one lock,
        from the validation run's thread too.
    validation_rotation : int, optional
        Run a second experiment with this PRBS rotation (same settings otherwise) and
        report the model's fit on it (MATLAB's ``compare``); None for none. It runs on
        a thread of its own beside the analysis of the first record (the twin's C servo
        loop steps without the GIL), on the twin as the first left it.
    motion_rate_hz : float, optional
        Also keep the arm's motion during the experiment at this rate (Hz) as the result's
        ``motion`` (it replaces any trace the twin was recording); None for none.
    excitation : numpy.ndarray, optional
        DAC codes to play instead of SYSID1's PRBS (``settings.samples`` integers,
        :mod:`identification.input_design`); the validation run plays them circularly
        shifted by half their length, as a PRBS rotation shifts the PRBS.
    **analysis
        :func:`analyse_record`'s options (``window``, ``p0``, ``step_test``, ``coulomb``,
        ``method``, ``greybox_start``, ``greybox_progress``, ``stage``), refused before the
        experiment when it has no such option; the grey-box starts from the twin's own
        model. ``stage`` also hears ``experiment`` first and ``validation run`` (from its
        thread) as the validation run starts.

    Returns
    -------
    IdentificationResult
        Everything the programme produced (times in s, gains in pot V/s per DAC V).
    """
    inspect.signature(analyse_record).bind(None, **analysis)  # a wrong name: TypeError here
    settings = _joint_settings(joint, settings)
    fresh_settings = None
    if validation_rotation is not None:
        fresh_settings = replace(settings, rotation=int(validation_rotation))
    tally = _Tally(progress, settings.samples, 0 if fresh_settings is None else settings.samples)
    for name in ("greybox_progress", "stage"):  # called from the validation run's thread too
        if analysis.get(name) is not None:
            analysis[name] = tally.serialised(analysis[name])
    stage = analysis.get("stage") or _no_stage
    t0 = time.perf_counter()
    sim0 = twin.time
    stage("experiment")
    record, motion = run_experiment_with_motion(
        twin, settings, tally.experiment, motion_rate_hz, excitation=excitation
    )
    shifted = None if excitation is None else np.roll(excitation, excitation.size // 2)
    with _validation_run(twin, fresh_settings, shifted, tally, stage) as fresh:
        result = analyse_record(
            record,
            settings=settings,
            progress=tally.analysis,
            validation_record=fresh,
            _t0=t0,
            **analysis,
        )
    result.simulated_s = twin.time - sim0  # both experiments', the second one awaited
    result.motion = motion
    return result


class _Tally:
    """:func:`identify_joint`'s progress: the experiment's samples, the validation run's
    (on its own thread) and the analysis's steps, summed into one ``progress(done,
    total)``; one lock serialises every call into the caller's callbacks."""

    def __init__(self, progress: Progress | None, samples: int, fresh_samples: int) -> None:
        self.progress = progress
        self.samples = samples
        self.total = samples + fresh_samples + 3
        self.parts = [0.0, 0.0, 0.0]  # experiment, validation run, analysis
        self.lock = threading.Lock()

    def _set(self, part: int, done: float) -> None:
        if self.progress is None:
            return
        with self.lock:
            self.parts[part] = max(self.parts[part], done)
            self.progress(sum(self.parts), self.total)

    def experiment(self, done: float, _total: float) -> None:
        """The first record's ``progress(samples done, samples)``."""
        self._set(0, done)

    def validation(self, done: float, _total: float) -> None:
        """The validation run's ``progress(samples done, samples)``."""
        self._set(1, done)

    def analysis(self, done: float, _total: float) -> None:
        """:func:`analyse_record`'s ``progress(samples + steps done, samples + 3)``."""
        self._set(2, done - self.samples)

    def serialised(self, callback: Callable) -> Callable:
        """``callback`` called under the same lock as ``progress``."""

        def call(*args) -> None:
            with self.lock:
                callback(*args)

        return call


class _Abandoned(Exception):
    """The validation run stopped because the analysis beside it failed."""


@contextlib.contextmanager
def _validation_run(
    twin,
    settings: ExperimentSettings | None,
    excitation: np.ndarray | None,
    tally: _Tally,
    stage: Callable[[str], None],
) -> Iterator[Future | None]:
    """The validation experiment on ``twin`` on a thread of its own, started at once (the
    C servo loop steps without the GIL, so it runs beside the analysis of the first
    record), as a :class:`~concurrent.futures.Future` of its record; None without one.
    Leaving the block waits for the run, and stops it at its next sample when the block
    fails."""
    if settings is None:
        yield None
        return
    failed = threading.Event()

    def progress(done: float, total: float) -> None:
        if failed.is_set():
            raise _Abandoned
        tally.validation(done, total)

    def run() -> ExperimentRecord:
        stage("validation run")
        return run_experiment(twin, settings, excitation=excitation, progress=progress)

    pool = ThreadPoolExecutor(1, thread_name_prefix="identify-validation")
    future = pool.submit(run)
    try:
        yield future
    except BaseException:
        failed.set()
        raise
    finally:
        pool.shutdown(wait=True)


def _joint_settings(joint: str, settings: ExperimentSettings | None) -> ExperimentSettings:
    """``settings`` (default the thesis's for ``joint``), refused for another joint."""
    if joint not in DC_JOINTS:
        raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    settings = settings if settings is not None else thesis_settings(joint)
    if settings.joint != joint:
        raise ValueError(f"settings are for {settings.joint!r}, not {joint!r}")
    return settings


def analyse_record(
    record: ExperimentRecord,
    *,
    settings: ExperimentSettings | None = None,
    window: float = 1.0,
    p0: float = 100.0,
    step_test: bool = True,
    progress: Progress | None = None,
    simulated_s: float | None = None,
    coulomb: bool = False,
    method: str = "thesis",
    validation_record: ExperimentRecord | Future | None = None,
    model_parameters: dict | None = None,
    greybox_start: GreyboxValues | None = None,
    greybox_progress: Callable[[GreyboxIteration], None] | None = None,
    stage: Callable[[str], None] | None = None,
    _t0: float | None = None,
) -> IdentificationResult:
    """Everything after the experiment: estimation, refinement, conversion, comparison.

    Works on a saved :class:`~identification.record_file.ExperimentRecord` as well (its
    ``twin_parameters`` give the linearised model).

    Parameters
    ----------
    record : ExperimentRecord
        The experiment, at least :data:`MIN_SAMPLES` samples.
    settings : ExperimentSettings, optional
        The settings it was taken with; default the record's own.
    window, p0 : float
        RLS window factor δ and initial P = p0·I (θ0 = 0, as §4.7).
    step_test : bool
        Also measure the step-test velocity constant on a separate arm (§5.2).
    progress : callable, optional
        ``progress(done, total)``; total is the sample count plus 3 (estimation,
        refinement, conversion and comparison).
    coulomb : bool
        Fit the reported model with the Coulomb-friction nuisance term of
        :func:`identification.refinement.refine_integrator_model` (default off: see the
        module docstring).
    simulated_s : float, optional
        Simulated time the experiment took (s); default the record's length.
    method : str
        ``"thesis"`` (the black-box of §4.7 with its uncertainty and residual tests),
        ``"greybox"`` or ``"both"`` (also the friction-aware grey-box of
        :mod:`identification.greybox`).
    validation_record : ExperimentRecord or Future, optional
        A second experiment on the same joint, on which the reported model's fit is
        measured (MATLAB's ``compare``); or the :class:`~concurrent.futures.Future` of
        one still running, awaited when the fresh validation needs it (after the
        grey-box).
    model_parameters : dict, optional
        The grey-box's model: a :meth:`twin.modelling.joint_parameters.JointParameters.to_dict`
        dict; default the record's.
    greybox_start : GreyboxValues, optional
        The grey-box's first start; default the model's own values, then (when the
        residual tests fail) the black-box model's J, b, L.
    greybox_progress : callable, optional
        Called with each evaluation of the grey-box fit
        (:class:`identification.greybox.GreyboxIteration`: start, evaluation, cost, step).
    stage : callable, optional
        ``stage(name)`` as each stage starts (:data:`ANALYSIS_STAGES`), so that a display
        moves where the count does not.

    Returns
    -------
    IdentificationResult
        Everything the analysis produced (times in s, gains in pot V/s per DAC V).
    """
    _check_inputs(record, method, validation_record)
    t0 = time.perf_counter() if _t0 is None else _t0
    settings = settings if settings is not None else record_settings(record)
    total = settings.samples + 3
    stage = stage if stage is not None else _no_stage
    stage("estimation")
    fit = fit_models(
        record,
        window=window,
        p0=p0,
        coulomb=coulomb,
        progress=progress,
        samples=settings.samples,
        total=total,
    )
    checks = _comparisons(
        record,
        fit,
        step_test,
        method,
        model_parameters,
        validation_record,
        _GreyboxRequest(greybox_start, greybox_progress),
        stage,
    )
    if progress is not None:
        progress(total, total)
    if simulated_s is None:
        simulated_s = record.samples * record.sample_interval_s
    return _result(
        record,
        settings,
        fit,
        checks,
        t0,
        window=window,
        p0=p0,
        method=method,
        simulated_s=simulated_s,
        model_parameters=model_parameters,
    )


def _result(
    record: ExperimentRecord,
    settings: ExperimentSettings,
    fit: ModelFits,
    checks: _Comparisons,
    t0: float,
    **run,
) -> IdentificationResult:
    """The result record from the fits and the comparisons (under their own names), the
    run's own figures ``run`` (``window``, ``p0``, ``method``, ``simulated_s``,
    ``model_parameters``); ``wall_s`` counted from ``t0``."""
    return IdentificationResult(
        joint=record.joint,
        settings=settings,
        record=record,
        discrete=fit.refinement.model,
        thesis=thesis_reference(record.joint),
        wall_s=time.perf_counter() - t0,
        **fit._asdict(),
        **checks._asdict(),
        **run,
    )


class _Comparisons(NamedTuple):
    """What the reported model is compared with, and the checks made on it, each under
    its field's name in :class:`IdentificationResult`."""

    linearised: LinearisedModel
    step_test_k: float | None
    assessment: BlackboxAssessment | None
    greybox: GreyboxResult | None
    fresh_validation: FreshValidation | None
    second_order: dict[str, SecondOrder]


def _comparisons(
    record: ExperimentRecord,
    fit: ModelFits,
    step_test: bool,
    method: str,
    model_parameters: dict | None,
    validation_record: ExperimentRecord | Future | None,
    greybox: _GreyboxRequest,
    stage: Callable[[str], None],
) -> _Comparisons:
    """The linear model, the step test's k, the black-box's intervals and residual tests,
    the grey-box when ``method`` asks for it and the fit on a second record when given;
    ``stage(name)`` as each starts."""
    lin = linearised_model(record.twin_parameters)
    if step_test:
        stage("step test")
    k_step = _step_test_k(record) if step_test else None
    form = fit.form
    x = record.input_codes.astype(float)
    y = record.output_codes.astype(float)
    stage("residual tests")
    assessment = assess_blackbox(x, y, record.sample_interval_s, form.k, form.T3, form.T4)
    if method != "thesis":
        stage("grey-box")
    gb = _greybox(record, method, model_parameters, greybox, form)
    fresh = None
    if isinstance(validation_record, Future):
        stage("waiting for the validation run")
        validation_record = validation_record.result()
        _check_inputs(record, method, validation_record)
    if validation_record is not None:
        stage("fresh validation")
        fresh = fresh_validation(fit.refinement.model, validation_record, gb, record)
    forms = {"blackbox": second_order.blackbox_second_order(form, assessment)}
    if gb is not None:
        forms["greybox"] = second_order.greybox_second_order(gb)
    return _Comparisons(lin, k_step, assessment, gb, fresh, forms)


def _no_stage(_name: str) -> None:
    """No display of the stages."""


class _GreyboxRequest(NamedTuple):
    """The grey-box's first start (None: the model's, then the black-box's) and its
    per-evaluation callback."""

    start: GreyboxValues | None
    progress: Callable[[GreyboxIteration], None] | None


def _greybox(
    record: ExperimentRecord,
    method: str,
    model_parameters: dict | None,
    request: _GreyboxRequest,
    form: d2c.ThesisForm,
) -> GreyboxResult | None:
    """The grey-box fit when ``method`` asks for it (from the model's values, then the
    black-box ``form``'s when the residual tests fail)."""
    if method == "thesis":
        return None
    from identification.greybox import fit_greybox_from_blackbox

    return fit_greybox_from_blackbox(
        record,
        model_parameters,
        request.start,
        k=form.k,
        t3=form.T3,
        t4=form.T4,
        on_iteration=request.progress,
    )


def _step_test_k(record: ExperimentRecord) -> float | None:
    """The velocity constant from §5.2's saturated-ramp step test, on a separate arm of the
    plant the record names (None when that MJCF is not readable here, or the record names
    none: a bench CSV)."""
    from lab.characterise import step_test
    from twin.arm import Arm

    path = record_plant(record)
    if path is None or not Path(path).is_file():
        return None
    return float(step_test(Arm(model_path=path), record.joint).k)


def _check_inputs(
    record: ExperimentRecord, method: str, validation_record: ExperimentRecord | Future | None
) -> None:
    """Refuse an unknown method, a record too short to analyse, or a second record of
    another joint (a record still being taken is checked once it is there)."""
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if record.samples < MIN_SAMPLES:
        raise ValueError(
            f"the record has {record.samples} samples; identification needs at least {MIN_SAMPLES}"
        )
    if isinstance(validation_record, ExperimentRecord) and validation_record.joint != record.joint:
        raise ValueError("the validation record is for another joint")


def _identify_in_worker(
    joint: str,
    overrides: dict,
    window: float,
    p0: float,
    results: bool,
    motion_rate_hz: float | None = None,
    share: Callable[[str, float], None] | None = None,
) -> dict | IdentificationResult:
    from twin.system import Twin

    twin = Twin()
    settings = thesis_settings(joint, **overrides)
    report = share or _PROGRESS_QUEUE.report
    res = identify_joint(
        twin,
        joint,
        settings=settings,
        window=window,
        p0=p0,
        motion_rate_hz=motion_rate_hz,
        progress=lambda done, total: report(joint, done / total),
    )
    return res if results else res.to_dict()


class _ShareQueue:
    """Each worker's share of its joint done, sent to the parent in steps of at least 1 %.

    The parent's :class:`multiprocessing.Queue` reaches a worker through the pool's
    initializer (:func:`_set_share_queue`); with none set (no caller asked), reports are
    dropped.
    """

    def __init__(self, queue=None) -> None:
        self.queue = queue
        self.sent: dict[str, float] = {}

    def report(self, joint: str, share: float) -> None:
        if self.queue is None or share < self.sent.get(joint, 0.0) + 0.01 and share < 1.0:
            return
        self.sent[joint] = share
        self.queue.put((joint, share))


_PROGRESS_QUEUE = _ShareQueue()


def _set_share_queue(queue) -> None:
    """The pool's initializer: this worker reports its shares into ``queue``."""
    global _PROGRESS_QUEUE
    _PROGRESS_QUEUE = _ShareQueue(queue)


def identify_joints(
    joints: Sequence[str] = DC_JOINTS,
    *,
    overrides: dict | None = None,
    window: float = 1.0,
    p0: float = 100.0,
    workers: int = 2,
    progress: Callable[[str], None] | None = None,
    fraction: Callable[[float], None] | None = None,
    results: bool = False,
    motion_rate_hz: float | None = None,
) -> dict:
    """Identify several joints, each on a fresh default twin.

    Parameters
    ----------
    joints : sequence of str
        Drawn from ``body``, ``shoulder``, ``elbow``.
    overrides : dict, optional
        Passed to :func:`thesis_settings` for every joint (e.g. ``{"samples": 600}``).
    window, p0 : float
        As :func:`identify_joint`.
    workers : int
        > 1 spreads the joints over that many processes (longest first).
    progress : callable, optional
        ``progress(joint)``, called as each finishes.
    fraction : callable, optional
        ``fraction(f)`` with ``f`` in 0..1: the share of the whole work done, each joint
        weighted by its simulated time, called as the experiments and analyses go on
        (at least every 1 % of a joint), so that a bar moves while the joints run.
    results : bool
        Return the results themselves (for :func:`log_to_recording`), not their JSON.
    motion_rate_hz : float, optional
        Each result also keeps the arm's motion at that rate (Hz), as :func:`identify_joint`.

    Returns
    -------
    dict
        ``{joint: result.to_dict()}``, or ``{joint: IdentificationResult}`` with
        ``results=True``, in the order of ``joints``.
    """
    joints = list(joints)
    for j in joints:
        if j not in DC_JOINTS:
            raise ValueError(f"joints must be drawn from {DC_JOINTS}, got {j!r}")
    overrides = dict(overrides or {})
    weights = {j: thesis_settings(j, **overrides).simulated_s for j in joints}
    shares = _Shares(weights, fraction)
    order = sorted(joints, key=lambda j: -weights[j])
    job = (overrides, window, p0, results, motion_rate_hz)
    if workers <= 1 or len(joints) == 1:
        out = {}
        for j in order:
            out[j] = _identify_in_worker(j, *job, share=shares.update)
            if progress is not None:
                progress(j)
    else:
        out = _identify_in_pool(order, job, min(workers, len(joints)), shares, progress)
    return {j: out[j] for j in joints}


class _Shares:
    """Each joint's share done, reported to ``fraction`` as the weighted whole."""

    def __init__(self, weights: dict[str, float], fraction) -> None:
        total = sum(weights.values())
        self.shares_of_whole = {j: w / total for j, w in weights.items()}
        self.fraction = fraction
        self.done = dict.fromkeys(weights, 0.0)

    def update(self, joint: str, share: float) -> None:
        self.done[joint] = min(1.0, max(self.done[joint], share))
        if self.fraction is not None:
            self.fraction(sum(self.shares_of_whole[j] * s for j, s in self.done.items()))


def _identify_in_pool(order: list[str], job: tuple, workers: int, shares: _Shares, progress):
    """The joints in ``workers`` processes; their shares come back on a queue, polled
    while the parent waits."""
    queue = multiprocessing.get_context().Queue()
    pool = ProcessPoolExecutor(workers, initializer=_set_share_queue, initargs=(queue,))
    with pool:
        futures = {pool.submit(_identify_in_worker, j, *job): j for j in order}
        pending = set(futures)
        while pending:
            finished, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
            _drain(queue, shares)
            for future in finished:
                shares.update(futures[future], 1.0)
                if progress is not None:
                    progress(futures[future])
        out = {futures[f]: f.result() for f in futures}
    queue.close()
    return out


def _drain(queue, shares: _Shares) -> None:
    """Every share the workers have sent so far."""
    while True:
        try:
            joint, share = queue.get_nowait()
        except Empty:
            return
        shares.update(joint, share)

"""The one calibration: each DC joint fitted to all the thesis's figures (§4.7, §5.2-5.5, §8.1).

Per joint, two kinds of parameter (`calibration.parameters`):

* **Inverted** (deterministic, a fixed-point step on the figure that measures each):
  the design k × thesis/measured k (mean of the two ramps, Table 5.2-2), each design
  time constant × thesis/identified (eqs 4.7-5, kept within `POLE_BAND` of the
  thesis's), the tight spot's static level × Table 5.4-1's D/measured D, and R × Table 5.3-1's
  gravity voltage of the +5 V step over the measured one (R scales the gravity voltage
  and nothing else: N K, J, L/R and the friction voltages do not depend on it; the
  −5 V value is reported, not inverted: the elbow's row cannot be met both ways,
  docs/decisions.md#elbow-gravity-table-5-3-1).
* **Fitted**: the elbow's base static level, the one friction parameter its figures pin
  (`FITTED`; the body's and shoulder's are held, their figures flat over half a volt
  and more), on the one objective over every figure of `FIT_SOURCES` (the weighted sum
  of squared residuals), by scipy's bounded scalar minimisation (Brent's method:
  golden sections where the parabola fails, no derivative, so the objective's small
  steps, an ADC code of an overshoot or a stick-slip event, do not mislead it). Every
  round searches the whole bound (the best level moves as the inverted parameters
  converge: the elbow's from 2.0 V to 2.5 V); the best design seen is kept. The
  static-to-Coulomb ratio, the Stribeck velocity and β are held at `START`'s values:
  the figures are nearly indifferent to them, and fitted they made the result depend
  on where the fit started (docs/decisions.md#calibration-reproducibility).
  ``mujoco.sysid`` was not used: it fits trajectories, and these figures (an
  overshoot, a breakaway voltage, a limit cycle's amplitude) are functionals of whole
  experiments.

The joints are nearly independent (each figure runs one joint, the others servoed at
home), so `calibrate` fits them side by side, every fit from `START`, each experiment a
task on an embedded Dask cluster (`calibration.plan`, `parallel.cluster`); it then
repeats the pass with the others at the numbers the first found (``passes``), towards
the joint fixed point, so the result depends little on the text it started from. The
teach-and-replay figures (`calibration.measured.replay_figures`) need the whole arm:
they are measured once on the result and reported in the same objective.
"""

from __future__ import annotations

import math
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path

from scipy.optimize import minimize_scalar

import thesis
from calibration import directional, estimator_checks, measured
from calibration import plan as plans
from calibration.figure import Figure, objective
from calibration.parameters import (
    FREE,
    FrictionDesign,
    JointDesign,
    MotorParams,
    derive,
    free_vector,
    with_free,
)
from calibration.write import candidate_scene, model_text, render
from twin.arm import DC_JOINTS, Arm

__all__ = [
    "Calibration",
    "FIT_SOURCES",
    "JointFit",
    "OBJECTIVE_ONLY",
    "POLE_BAND",
    "REPORT_SOURCES",
    "START",
    "calibrate",
    "correct",
    "fit_joint",
    "joint_constants",
    "motor_params",
    "start_design",
]

#: Figure sources of the fit, each ``(model_path, joints) -> list[Figure]`` (one joint
#: at a time). Sources of other modules join here with one line.
FIT_SOURCES: tuple[measured.Source, ...] = (
    measured.ramp_figures,
    measured.identification_figures,
    measured.deadspace_figures,
    measured.gravity_figures,
    measured.step_figures,
)
#: The sources of `FIT_SOURCES` whose figures only the objective reads (:func:`correct`
#: inverts none of them): a fixed-point step's evaluation, whose objective the fit does
#: not keep, leaves them out (docs/decisions.md#calibration-cpu).
OBJECTIVE_ONLY: tuple[measured.Source, ...] = (measured.step_figures,)
#: Sources measured once on the calibrated model (the whole arm) and reported with it.
#: The thesis's own estimator (§4.7) and the direction figures (Tables 5.2-1..3, 5.3-1)
#: are reported, not fitted: quantisation and the PRBS set the first
#: (docs/thesis-errata.md#rls-quantisation), the drive offset the second's asymmetry.
REPORT_SOURCES: tuple[measured.Source, ...] = (
    measured.replay_figures,
    estimator_checks.measure_figures,
    directional.measure_figures,
)

#: The design time constants stay within this share of the thesis's T3, T4.
POLE_BAND = 0.3
#: Held fixed, not fitted (docs/decisions.md#calibration-reproducibility): the figures
#: barely see the dry friction's shape, so a fitted ratio and Stribeck velocity wandered
#: widely between runs. Static over Coulomb level: 2, the top of
#: lubricated gear trains' 1..2 (`calibration.parameters.FREE`), the value the elbow's
#: identified T4 needs (its sliding level as low as the range allows:
#: docs/decisions.md#elbow-t4-pull). Joint-side Stribeck velocity: 0.02 rad/s, 3 % of
#: the joints' top speed, the low end of its bound (a 0.01..0.05 rad/s scan moved no
#: figure past its band).
RATIO = 2.0
STRIBECK_RAD_S = 0.02
#: Assumptions (models/README.md): gear N and viscous ratio β = B/J per joint, and the
#: fit's start (R, base static level V, static/Coulomb ratio, Stribeck velocity rad/s).
#: Every joint starts from β = 1 /s and the shared RATIO and STRIBECK_RAD_S.
START: dict[str, dict[str, float]] = {
    joint: dict(
        gear=gear,
        viscous_per_s=1.0,
        r_ohm=r_ohm,
        static_v=static_v,
        ratio=RATIO,
        stribeck_rad_s=STRIBECK_RAD_S,
    )
    for joint, gear, r_ohm, static_v in (
        ("body", 500, 20.0, 1.4),
        ("shoulder", 400, 26.0, 1.85),
        ("elbow", 300, 22.0, 1.5),
    )
}

Progress = Callable[[int], None]


@dataclass(frozen=True)
class JointFit:
    """One joint's calibration: its design, MJCF numbers, figures and cost (``wall_s``:
    the fit's wall time, s; its experiments may have run on other processes)."""

    joint: str
    design: JointDesign
    params: MotorParams
    figures: tuple[Figure, ...]
    objective: float
    evaluations: int
    wall_s: float


@dataclass(frozen=True)
class Calibration:
    """The calibrated model text, each joint's fit and the whole-arm figures."""

    text: str
    fits: tuple[JointFit, ...]
    arm_figures: tuple[Figure, ...]

    @property
    def figures(self) -> tuple[Figure, ...]:
        """Every figure of the calibration, joint by joint, then the whole arm's."""
        return tuple(f for fit in self.fits for f in fit.figures) + self.arm_figures

    @property
    def objective(self) -> float:
        """The one objective over every figure (`calibration.figure.objective`)."""
        return objective(self.figures)


def start_design(joint: str) -> JointDesign:
    """The fit's start: the thesis's plant, `START`'s constants, the tight spot at D."""
    s = START[joint]
    plant = thesis.PLANTS[joint]
    friction = FrictionDesign(
        s["static_v"], s["ratio"], s["stribeck_rad_s"], thesis.DEAD_SPACE[joint].deadspace_v
    )
    q = thesis.SATURATION_V[joint].pos
    k = plant.k * q / (q - friction.coulomb_v)  # the ramp loses the Coulomb level
    return JointDesign(
        joint, k, plant.t3_s, plant.t4_s, s["r_ohm"], s["gear"], s["viscous_per_s"], friction
    )


def joint_constants(joint: str, model_path: Path | None = None) -> tuple[float, float, float]:
    """(link inertia at the step test's pose kg m², pot gain V/rad, half range rad)."""
    arm = Arm(model_path)
    arm.model.actuator_armature[:] = 0.0
    lo, hi = arm.joint_range(joint)
    inertia = arm.joint_inertia(joint, {joint: lo + 0.1 * (hi - lo)})
    return inertia, arm.pot_v_per_rad(DC_JOINTS.index(joint)), 0.5 * (hi - lo)


def motor_params(design: JointDesign, constants: tuple[float, float, float]) -> MotorParams:
    """`calibration.parameters.derive` with the joint's constants."""
    j_link, kp, half = constants
    return derive(design, j_link=j_link, pot_v_per_rad=kp, half_range_rad=half)


#: ``run(calls) -> results``: how a calibration runs its independent experiments
#: (`calibration.plan.serial_map` here, `calibration.plan.dask_map` on the cluster).
Runner = Callable[[list], list]


def _measure(
    design: JointDesign,
    base_text: str,
    constants,
    folder: Path,
    run: Runner,
    seen=None,
    *,
    inverted_only: bool = False,
):
    """The design's figures of `FIT_SOURCES` (``inverted_only``: only of those
    :func:`correct` reads, all but `OBJECTIVE_ONLY`'s); a model text measured before
    (``seen``: (text, sources) -> figures) is not measured again (its experiments are
    deterministic: fresh twins of the same MJCF), and its whole measurement serves a
    request for the inverted figures."""
    seen = {} if seen is None else seen
    text = render(base_text, design.joint, motor_params(design, constants))
    sources = FIT_SOURCES
    if inverted_only and (text, sources) not in seen:
        sources = tuple(s for s in FIT_SOURCES if s not in OBJECTIVE_ONLY)
    if (text, sources) not in seen:
        scene = candidate_scene(text, folder)
        seen[text, sources] = plans.measure(plans.plan(sources, scene, (design.joint,)), run)
    return list(seen[text, sources])


def _value(figures: list[Figure], prefix: str) -> list[tuple[float, float]]:
    return [(f.thesis, f.twin) for f in figures if f.key.startswith(prefix)]


def _ratio(pairs: list[tuple[float, float]]) -> float:
    th = sum(t for t, _ in pairs)
    tw = sum(w for _, w in pairs)
    return th / tw if pairs and math.isfinite(tw) and tw > 0 else 1.0


def correct(design: JointDesign, figures: list[Figure]) -> JointDesign:
    """One fixed-point step of the inverted parameters (module docstring)."""
    joint, plant = design.joint, thesis.PLANTS[design.joint]
    k = design.k * _ratio(_value(figures, f"k.{joint}."))
    t3 = design.t3_s * _ratio(_value(figures, f"T3.{joint}"))
    t4 = design.t4_s * _ratio(_value(figures, f"T4.{joint}"))
    t3 = min(max(t3, plant.t3_s * (1 - POLE_BAND)), plant.t3_s * (1 + POLE_BAND))
    t4 = min(max(t4, plant.t4_s * (1 - POLE_BAND)), plant.t4_s * (1 + POLE_BAND))
    t3, t4 = min(t3, t4), max(t3, t4)  # the identification reports T3 <= T4
    peak = design.friction.peak_v * _ratio(_value(figures, f"D.{joint}"))
    peak = max(peak, design.friction.static_v)
    r = design.r_ohm
    up = [f for f in figures if f.key == f"Vd.{joint}.up" and math.isfinite(f.twin)]
    if up and up[0].twin != 0.0:
        # the +5 V step's gravity voltage onto Table 5.3-1's (R scales it and nothing else)
        r = min(max(r * up[0].thesis / up[0].twin, FREE["r_ohm"].lo), FREE["r_ohm"].hi)
    friction = replace(design.friction, peak_v=peak)
    return replace(design, k=k, t3_s=t3, t4_s=t4, r_ohm=r, friction=friction)


#: The fitted free parameter per joint (a subset of `FREE`: R is inverted; β, the ratio
#: and the Stribeck velocity are assumptions, `START`). Only the elbow's base static level
#: is pinned by its figures (the −5 V overshoot's bound below it, the identified T4 above:
#: docs/decisions.md#elbow-t4-pull); every body and shoulder figure stays in its band
#: over a wide range of it, where the objective is flat and bumpy at the scale of a
#: stick-slip event, so a search there landed apart on re-runs. Theirs are held at
#: `START`'s, the middle of those ranges (docs/decisions.md#calibration-reproducibility).
FITTED: dict[str, tuple[str, ...]] = {"body": (), "shoulder": (), "elbow": ("static_v",)}


#: The search's resolution on the base static level, V: below what any figure resolves
#: (the −5 V overshoot moves by one ADC code over a wider step of it).
XATOL = 0.02


class _Budget(Exception):
    """The fit's evaluation budget is spent."""


class _Search:
    """A bounded scalar search over the joint's `FITTED` parameter (Brent's method, scipy's
    ``minimize_scalar``)
    on the one objective; remembers the best design seen."""

    def __init__(self, design, base_text, constants, folder, budget, progress, run, seen):
        self.design, self.base_text, self.constants = design, base_text, constants
        self.folder, self.budget, self.progress, self.runner = folder, budget, progress, run
        self.seen = seen  # model text -> figures, shared by the fit's searches
        self.names = list(FREE)
        self.best: tuple[float, JointDesign, list[Figure]] | None = None
        self.evaluations = 0

    def _design(self, value: float) -> JointDesign:
        x = free_vector(self.design)
        x[self.names.index(FITTED[self.design.joint][0])] = float(value)
        return with_free(self.design, x)

    def evaluate(self, design: JointDesign, *, step: bool = False) -> list[Figure]:
        """The design's figures, kept as the best if their objective is the lowest yet;
        ``step``: only those of a fixed-point step from it (:func:`_measure`'s
        ``inverted_only``), not a candidate for the best. Either counts against the budget."""
        if self.evaluations >= self.budget:
            raise _Budget
        figures = _measure(
            design,
            self.base_text,
            self.constants,
            self.folder,
            self.runner,
            self.seen,
            inverted_only=step,
        )
        self.evaluations += 1
        if self.progress is not None:
            self.progress(1)
        value = objective(figures)
        if not step and (self.best is None or value < self.best[0]):
            self.best = (value, design, figures)
        return figures

    def cost(self, value: float) -> float:
        return objective(self.evaluate(self._design(value)))

    def run(self) -> None:
        """Search the whole bound, to `XATOL` or the budget (nothing when the joint has no
        fitted parameter)."""
        if not FITTED[self.design.joint]:
            return
        b = FREE[FITTED[self.design.joint][0]]
        try:
            minimize_scalar(
                self.cost,
                bounds=(b.lo, b.hi),
                method="bounded",
                options=dict(xatol=XATOL, maxiter=self.budget),
            )
        except _Budget:
            pass


def fit_joint(
    joint: str,
    *,
    base_text: str | None = None,
    rounds: int = 3,
    budget: int = 8,
    progress: Progress | None = None,
    run: Runner = plans.serial_map,
) -> JointFit:
    """Calibrate one joint from `START`: ``rounds`` of (fixed-point step, a search of the
    base static level with at most ``budget`` evaluations, keeping the best design it
    saw), then a last fixed-point step, kept unless it raises the objective (on the
    elbow it tipped the −5 V overshoot past its bound by one ADC code). Each evaluation's
    experiments go through ``run`` (`calibration.plan`: here, or as Dask tasks)."""
    if joint not in DC_JOINTS:
        raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    t0 = time.perf_counter()
    base_text = model_text() if base_text is None else base_text
    constants = joint_constants(joint)
    design, evaluations, seen = start_design(joint), 0, {}
    with tempfile.TemporaryDirectory(prefix=f"calibrate-{joint}-") as tmp:
        folder = Path(tmp)
        for _ in range(rounds):
            search = _Search(design, base_text, constants, folder, budget + 1, progress, run, seen)
            design = correct(design, search.evaluate(design, step=True))
            search.design = design  # the search starts from the step
            search.run()
            evaluations += search.evaluations
            design = search.best[1] if search.best else design
        last = _Search(design, base_text, constants, folder, 2, progress, run, seen)
        last.evaluate(correct(design, last.evaluate(design)))
        _, design, figures = last.best  # the step is kept unless it raises the objective
        evaluations += last.evaluations
    return JointFit(
        joint,
        design,
        motor_params(design, constants),
        tuple(figures),
        objective(figures),
        evaluations,
        time.perf_counter() - t0,
    )


def evaluations_per_joint(rounds: int = 3, budget: int = 8, passes: int = 1) -> int:
    """The largest number of experiment sets one joint's fit runs (for a progress bar)."""
    return passes * (rounds * (budget + 1) + 2)


def calibrate(
    joints: tuple[str, ...] = DC_JOINTS,
    *,
    workers: int = 2,
    rounds: int = 3,
    budget: int = 8,
    passes: int = 1,
    progress: Progress | None = None,
    report_sources: tuple[measured.Source, ...] = REPORT_SOURCES,
    base_text: str | None = None,
) -> Calibration:
    """Fit ``joints`` from `START`, ``passes`` times, each pass with the other joints at
    the numbers of the pass before (the first: at those of ``base_text``, default the
    project's MJCF); render them into the model text and measure the whole-arm figures on
    the result. With ``workers`` > 1 every experiment is a task on an embedded Dask
    cluster of that many processes (`parallel.cluster`), the joints' fits side by side:
    the same figures as on one, sooner."""
    for joint in joints:
        if joint not in DC_JOINTS:
            raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    if passes < 1:
        raise ValueError(f"passes must be at least 1, got {passes}")
    text = model_text() if base_text is None else base_text
    with _runner(workers) as run:
        for _ in range(passes):
            fits = _run_fits(joints, text, run, rounds, budget, progress)
            for fit in fits:
                text = render(text, fit.joint, fit.params)
        with tempfile.TemporaryDirectory(prefix="calibrate-arm-") as tmp:
            scene = candidate_scene(text, Path(tmp))
            arm_figures = plans.measure(plans.plan(report_sources, scene, joints), run)
    return Calibration(text, tuple(fits), tuple(arm_figures))


#: What the experiments import, imported once by the cluster's fork server rather than
#: by each worker at its first task (`parallel.cluster.start_client`).
WORKER_MODULES = (
    "calibration.measured",
    "calibration.estimator_checks",
    "calibration.directional",
    "controllers.trajectory.replay",
    "identification.workflow",
    "lab.characterise",
    "lab.steptest",
    "twin.system",
)


@contextmanager
def _runner(workers: int, done: Progress | None = None) -> Iterator[Runner]:
    """`calibration.plan.serial_map` for one worker, else a map onto an embedded cluster."""
    if workers <= 1:
        yield plans.serial_map
        return
    from parallel.cluster import embedded_client

    with embedded_client(workers, preload=WORKER_MODULES) as client:
        yield plans.dask_map(client, done)


def _run_fits(joints, base_text, run, rounds, budget, progress) -> list[JointFit]:
    """Each joint's fit; beside each other (threads handing their tasks to ``run``) unless
    ``run`` is the serial map."""
    report = progress
    if progress is not None:
        lock = threading.Lock()

        def report(n: int) -> None:
            with lock:
                progress(n)

    def one(joint: str) -> JointFit:
        return fit_joint(
            joint, base_text=base_text, rounds=rounds, budget=budget, progress=report, run=run
        )

    if run is plans.serial_map or len(joints) == 1:
        return [one(j) for j in joints]
    with ThreadPoolExecutor(max_workers=len(joints)) as pool:
        return list(pool.map(one, joints))


def check_tasks(joints: tuple[str, ...] = DC_JOINTS) -> int:
    """The number of experiments :func:`check` runs on ``joints`` (for a progress bar)."""
    return sum(len(p.calls) for p in _check_plan(joints, None))


def _check_plan(joints: tuple[str, ...], model_path: Path | None) -> list[plans.Part]:
    parts = []
    for joint in joints:
        parts.extend(plans.plan(FIT_SOURCES, model_path, (joint,)))
    return parts + plans.plan(REPORT_SOURCES, model_path, joints)


def check(
    joints: tuple[str, ...] = DC_JOINTS,
    *,
    model_path: Path | None = None,
    progress: Progress | None = None,
    workers: int = 1,
) -> Calibration:
    """Every figure of `FIT_SOURCES` and `REPORT_SOURCES` on a model as it is (no fit),
    each experiment a task on ``workers`` processes (one: here); ``progress(1)`` as each
    of the :func:`check_tasks` experiments finishes."""
    for joint in joints:
        if joint not in DC_JOINTS:
            raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    parts = _check_plan(joints, model_path)
    with _runner(workers, progress) as run:
        if run is plans.serial_map and progress is not None:
            run = partial(plans.serial_map, done=progress)
        figures = plans.measure(parts, run)
    text = (
        model_text()
        if model_path is None
        else (Path(model_path).parent / "tasrobot0.xml").read_text()
    )
    return Calibration(text, (), tuple(figures))

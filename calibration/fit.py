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
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import NamedTuple

from scipy.optimize import minimize_scalar

import thesis
from calibration import plan as plans
from calibration.check import (
    FIT_SOURCES,
    REPORT_SOURCES,
    Calibration,
    check,
    check_plan,
    check_tasks,
    runner,
)
from calibration.figure import Figure, objective
from calibration.parameters import (
    FREE,
    FrictionDesign,
    JointDesign,
    MotorParams,
    derive,
    free_vector,
    params_of_model,
    recover,
    with_free,
)
from calibration.write import candidate_scene, model_text, render
from twin.arm import DC_JOINTS, Arm

__all__ = [
    "Calibration",
    "FIT_SOURCES",
    "check",
    "check_plan",
    "check_tasks",
    "JointFit",
    "OBJECTIVE_ONLY",
    "POLE_BAND",
    "PROBE_GAIN",
    "SETTLED_SHARE",
    "REPORT_SOURCES",
    "START",
    "calibrate",
    "correct",
    "settled",
    "fit_joint",
    "joint_constants",
    "motor_params",
    "start_design",
]

#: The sources of `FIT_SOURCES` whose figures only the objective reads (:func:`correct`
#: inverts none of them): a fixed-point step's evaluation, whose objective the fit does
#: not keep, leaves them out (docs/decisions.md#calibration-cpu).
OBJECTIVE_ONLY: tuple[plans.Source, ...] = (plans.MEASURED.step_figures,)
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


#: A fixed-point step is settled when it moves every inverted parameter by less than
#: this share of the band of the figure it inverts (k 5 %, T3 and T4 10 %, D and Vd
#: 15 %): the figure moves by less than a fifth of its band, below the spread of the
#: iteration itself (docs/decisions.md#calibration-in-a-minute).
SETTLED_SHARE = 0.2
#: A walk of the fitted parameter (:func:`_probe`) takes a neighbour only when it lowers the
#: objective by more than this: a weight-1 figure crossing its whole band. Less is the
#: objective's own bumpiness, an ADC code of an overshoot or a stick-slip event, which a
#: walk would otherwise follow off a calibrated model (docs/decisions.md#calibration-in-a-minute).
PROBE_GAIN = 1.0
#: Each inverted parameter and the prefix of the figures it is inverted from.
_INVERTED = (("k", "k"), ("t3_s", "T3"), ("t4_s", "T4"), ("peak_v", "D"), ("r_ohm", "Vd"))


def _inverted_value(design: JointDesign, name: str) -> float:
    return design.friction.peak_v if name == "peak_v" else getattr(design, name)


def settled(old: JointDesign, new: JointDesign, figures: list[Figure]) -> bool:
    """Whether the fixed-point step ``old`` -> ``new`` (:func:`correct` on ``figures``)
    moves every inverted parameter by less than `SETTLED_SHARE` of its figure's band.

    Parameters
    ----------
    old, new
        The design before and after the step.
    figures
        The figures the step read (their ``scale`` over the thesis's value: the band).

    Returns
    -------
    bool
        True when the step is within the share for every parameter with figures.
    """
    for name, prefix in _INVERTED:
        bands = [
            f.scale / abs(f.thesis)
            for f in figures
            if f.key.startswith(f"{prefix}.{old.joint}") and f.thesis != 0.0
        ]
        a, b = _inverted_value(old, name), _inverted_value(new, name)
        if bands and abs(b / a - 1.0) > SETTLED_SHARE * min(bands):
            return False
    return True


class _Scored(NamedTuple):
    """An evaluated design: its objective, the design, its MJCF numbers and figures."""

    objective: float
    design: JointDesign
    params: MotorParams
    figures: list[Figure]


class _Evaluator:
    """Full evaluations (every figure of `FIT_SOURCES`) of one joint's designs, several
    at once through one map (side by side on a cluster); a design equal to the model's
    own is measured on the model's own text (`params_of_model`: byte for byte)."""

    def __init__(self, joint, base_text, constants, folder, run, progress, own):
        self.joint, self.base_text, self.constants = joint, base_text, constants
        self.folder, self.run, self.progress = folder, run, progress
        self.own = own  # (design, MotorParams) of the model as it is
        self.seen: dict[str, list[Figure]] = {}
        self.evaluations = 0

    def params(self, design: JointDesign) -> MotorParams:
        own_design, own_params = self.own
        return own_params if design == own_design else motor_params(design, self.constants)

    def __call__(self, designs: list[JointDesign]) -> list[_Scored]:
        qs = [self.params(d) for d in designs]
        texts = [render(self.base_text, self.joint, q) for q in qs]
        new = [t for t in dict.fromkeys(texts) if t not in self.seen]
        groups = [
            plans.plan(
                FIT_SOURCES,
                candidate_scene(t, self.folder / f"c{len(self.seen) + i}"),
                (self.joint,),
            )
            for i, t in enumerate(new)
        ]
        for text, figures in zip(new, plans.measure_each(groups, self.run), strict=True):
            self.seen[text] = figures
        self.evaluations += len(designs)
        if self.progress is not None:
            self.progress(len(designs))
        return [
            _Scored(objective(self.seen[t]), d, q, list(self.seen[t]))
            for d, q, t in zip(designs, qs, texts, strict=True)
        ]


def _with_fitted(design: JointDesign, value: float) -> JointDesign:
    x = free_vector(design)
    x[list(FREE).index(FITTED[design.joint][0])] = float(value)
    return with_free(design, x)


def _probe(evaluate: _Evaluator, best: _Scored, budget: int) -> _Scored:
    """The joint's `FITTED` parameter walked from ``best``: both neighbours `XATOL` away
    side by side, then onwards in the better one's direction, doubling the step, while
    the objective falls by more than `PROBE_GAIN` (at most ``budget`` evaluations); the
    best taken."""
    name = FITTED[best.design.joint][0]
    b = FREE[name]
    v = free_vector(best.design)[list(FREE).index(name)]
    values = [x for x in (v - XATOL, v + XATOL) if b.lo <= x <= b.hi]
    tried = evaluate([_with_fitted(best.design, x) for x in values])
    step, n = XATOL, len(tried)
    while tried and n < budget:
        i = min(range(len(tried)), key=lambda k: tried[k].objective)
        if not tried[i].objective < best.objective - PROBE_GAIN:
            break
        direction = math.copysign(1.0, values[i] - v)
        best, v, step = tried[i], values[i], 2.0 * step
        values = [min(max(v + direction * step, b.lo), b.hi)]
        if values[0] == v:
            break
        tried, n = evaluate([_with_fitted(best.design, values[0])]), n + 1
    return best


def _own_design(joint: str, base_text: str, constants, folder: Path):
    """The design and MJCF numbers ``base_text`` holds for ``joint`` (`recover`)."""
    from calibration.measured import compiled_model

    model = compiled_model(candidate_scene(base_text, folder / "own"))
    q = params_of_model(model, joint)
    return recover(joint, q, j_link=constants[0], pot_v_per_rad=constants[1]), q


def _warm_fit(joint, base_text, constants, folder, run, rounds, budget, progress) -> tuple:
    """The fit from the model's own numbers: its figures; then per round a fixed-point
    step unless it is `settled`, and a :func:`_probe` of the `FITTED` parameter; done at
    the first round that moves nothing. Returns the best design seen (`_Scored`) and
    the evaluations."""
    own = _own_design(joint, base_text, constants, folder)
    evaluate = _Evaluator(joint, base_text, constants, folder, run, progress, own)
    best = latest = evaluate([own[0]])[0]
    for _ in range(rounds):
        moved = False
        step = correct(latest.design, latest.figures)
        if not settled(latest.design, step, latest.figures):
            latest, moved = evaluate([step])[0], True
            best = latest if latest.objective < best.objective else best
        if FITTED[joint]:
            probed = _probe(evaluate, latest, budget)
            moved = moved or probed is not latest
            latest = probed
            best = latest if latest.objective < best.objective else best
        if not moved:
            break
    return best, evaluate.evaluations


def _cold_fit(joint, base_text, constants, folder, run, rounds, budget, progress) -> tuple:
    """The fit from `START` (:func:`fit_joint`'s ``from_scratch``); returns the design, its
    figures and the evaluations."""
    design, evaluations, seen = start_design(joint), 0, {}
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
    return design, figures, evaluations + last.evaluations


def fit_joint(
    joint: str,
    *,
    base_text: str | None = None,
    rounds: int = 3,
    budget: int = 8,
    progress: Progress | None = None,
    run: Runner = plans.serial_map,
    from_scratch: bool = False,
) -> JointFit:
    """Calibrate one joint from the numbers ``base_text`` holds for it (default): its
    figures, then up to ``rounds`` of (a fixed-point step unless `settled`, a walk of
    the `FITTED` parameter of at most ``budget`` evaluations from `XATOL` away), done
    when a round moves nothing; a model already calibrated keeps its numbers, byte for
    byte. ``from_scratch``: from `START`, ``rounds`` of (fixed-point step, a search of
    the base static level over its whole bound with at most ``budget`` evaluations,
    keeping the best design it saw), then a last fixed-point step, kept unless it raises
    the objective (on the elbow it tipped the −5 V overshoot past its bound by one ADC
    code). Each evaluation's experiments go through ``run`` (`calibration.plan`: here,
    or as Dask tasks)."""
    if joint not in DC_JOINTS:
        raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    t0 = time.perf_counter()
    base_text = model_text() if base_text is None else base_text
    constants = joint_constants(joint)
    args = (joint, base_text, constants)
    with tempfile.TemporaryDirectory(prefix=f"calibrate-{joint}-") as tmp:
        if from_scratch:
            design, figures, evaluations = _cold_fit(
                *args, Path(tmp), run, rounds, budget, progress
            )
            params = motor_params(design, constants)
        else:
            best, evaluations = _warm_fit(*args, Path(tmp), run, rounds, budget, progress)
            design, params, figures = best.design, best.params, best.figures
    return JointFit(
        joint,
        design,
        params,
        tuple(figures),
        objective(figures),
        evaluations,
        time.perf_counter() - t0,
    )


def evaluations_per_joint(
    rounds: int = 3, budget: int = 8, passes: int = 1, joint: str | None = None
) -> int:
    """Experiment sets of one joint's fit, for a progress bar: from scratch (``joint``
    None) the largest number it runs; from the model's numbers, what ``joint``'s fit of
    a calibrated model runs (its figures, and the two neighbours where it has a `FITTED`
    parameter; a fit that moves runs more).

    Parameters
    ----------
    rounds, budget, passes
        As :func:`calibrate`.
    joint
        The DC joint fitted from the model's numbers, or None: from scratch.

    Returns
    -------
    int
        The number of experiment sets.
    """
    if joint is not None:
        return passes * (1 + (2 if FITTED[joint] else 0))
    return passes * (rounds * (budget + 1) + 2)


def calibrate(
    joints: tuple[str, ...] = DC_JOINTS,
    *,
    workers: int = 2,
    rounds: int = 3,
    budget: int = 8,
    passes: int = 1,
    progress: Progress | None = None,
    report_sources: tuple[plans.Source, ...] = REPORT_SOURCES,
    base_text: str | None = None,
    from_scratch: bool = False,
    client=None,
) -> Calibration:
    """Fit ``joints`` (:func:`fit_joint`: from the model's numbers, or ``from_scratch``
    from `START`), ``passes`` times, each pass with the other joints at the numbers of
    the pass before (the first: at those of ``base_text``, default the project's MJCF);
    render them into the model text and measure the whole-arm figures on the result.
    With ``workers`` > 1 every experiment is a task on an embedded Dask cluster of that
    many processes (`parallel.cluster`), or on ``client``'s cluster when one is given, the
    joints' fits side by side: the same figures as on one, sooner."""
    for joint in joints:
        if joint not in DC_JOINTS:
            raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    if passes < 1:
        raise ValueError(f"passes must be at least 1, got {passes}")
    text = model_text() if base_text is None else base_text
    with runner(workers, client=client) as run:
        for _ in range(passes):
            fits = _run_fits(joints, text, run, rounds, budget, progress, from_scratch)
            for fit in fits:
                text = render(text, fit.joint, fit.params)
        with tempfile.TemporaryDirectory(prefix="calibrate-arm-") as tmp:
            scene = candidate_scene(text, Path(tmp))
            arm_figures = plans.measure(plans.plan(report_sources, scene, joints), run)
    return Calibration(text, tuple(fits), tuple(arm_figures))


def _run_fits(joints, base_text, run, rounds, budget, progress, from_scratch) -> list[JointFit]:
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
            joint,
            base_text=base_text,
            rounds=rounds,
            budget=budget,
            progress=report,
            run=run,
            from_scratch=from_scratch,
        )

    if run is plans.serial_map or len(joints) == 1:
        return [one(j) for j in joints]
    with ThreadPoolExecutor(max_workers=len(joints)) as pool:
        return list(pool.map(one, joints))

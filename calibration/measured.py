"""Each experiment the thesis measured, on a candidate model, as `Figure`s (§4.7, §5.2-5.5, §8.1).

Every source here has the one signature of the calibration's registry,
``source(model_path, joints) -> list[Figure]`` (``model_path``: an MJCF scene, ``None``
for the project's), and measures the twin the way the project's own tools do:

`ramp_figures`
    Table 5.2-2's k from the saturated ramps, both directions (`lab.characterise.step_test`:
    fixture on, ±Q of Table 5.2-2 from rest); band 5 %.
`identification_figures`
    Eqs 4.7-5's T3, T4 as the project's §4.7 identification measures them
    (`identification.workflow.identify_joint`, the thesis's settings); band 10 %.
`deadspace_figures`
    Table 5.4-1's D, the largest breakaway voltage over the range
    (`lab.characterise.breakaway_voltages`); band 15 %.
`gravity_figures`
    Table 5.3-1's Vd for the +5 V and −5 V steps: gravity's equivalent voltage
    (`lab.characterise.gravity_voltage`) with the joint at the step's target; band 15 %.
`step_figures`
    The compensated closed loop through the host door (`lab.steptest.run_step_test`,
    thesis gains and lag networks, normal orientation, 30 s): Table 5.5-6's overshoot,
    rise time and transient oscillation time of the +5 V step from mid-range, the −5 V
    overshoot (at most 15 %: the project's bound, §5.5 prints no −5 V figure), §8.1's
    steady state within 1°, and no limit cycle (the project's reading of §8.1's 1°): the
    last 10 s of each ±5 V step from three points along the range within ±1° of the target.
`replay_figures`
    The teach-and-replay of the example session (`controllers.trajectory.replay`), 5 cycles: the
    largest goal error (≤ 1°) and repeatability (≤ 0.2° RMS) per DC joint: the project's
    bounds (the thesis prints no replay figure; 1° is §5.3's tolerance).

The bands of the +5 V figures are those between Tables 5.5-5 and 5.5-6 (the thesis's
simulation and measurement of the same step): overshoot at most 1 percentage point above
the larger of the two, rise time from 0.8 × the smaller to 1.2 × the larger (rounded
outwards to the tables' 0.1 s). A figure's
``scale`` puts its residual ±1 on its band (`calibration.figure`).
"""

from __future__ import annotations

import copy
import functools
import math
import re
from collections.abc import Callable
from pathlib import Path

import numpy as np

import thesis
from calibration.figure import Figure
from twin.arm import DC_JOINTS, Arm, compile_arm_model
from twin.mjcf.paths import scene_path

__all__ = [
    "LIMIT_CYCLE_STARTS_V",
    "Source",
    "STEP_DURATION_S",
    "compiled_model",
    "fresh_twin",
    "deadspace_figures",
    "gravity_figures",
    "identification_figures",
    "identification_record",
    "identification_record_figures",
    "overshoot_bound_pct",
    "ramp_figures",
    "example_job",
    "replay_figures",
    "rise_band_s",
    "step_figures",
    "step_grid",
    "step_join",
    "step_run",
]

Source = Callable[[Path | None, tuple[str, ...]], list[Figure]]

#: Closed-loop step length and the tail that must stay within ±1° (the issue's 30 s / 10 s).
STEP_DURATION_S = 30.0
TAIL_S = 10.0
#: The three start references along the range (V) from which ±5 V steps are taken.
LIMIT_CYCLE_STARTS_V = (-4.5, 0.0, 4.5)
STEP_V = 5.0
NEG_OVERSHOOT_MAX_PCT = 15.0
#: The −5 V overshoot's band past its bound, pp: one ADC code on a 5 V step (0.1 pp), so
#: that the fit does not trade the bound for a time constant.
NEG_OVERSHOOT_BAND_PP = 0.1
STEADY_STATE_MAX_DEG = 1.0


def overshoot_bound_pct(joint: str) -> float:
    """The +5 V overshoot's upper bound: the larger of Tables 5.5-5 and 5.5-6, + 1 pp."""
    return (
        max(thesis.TABLE_5_5_5[joint].overshoot_pct, thesis.TABLE_5_5_6[joint].overshoot_pct) + 1.0
    )


def rise_band_s(joint: str) -> tuple[float, float]:
    """The +5 V rise time's band: 0.8 × the smaller to 1.2 × the larger of the two tables,
    rounded outwards to the tables' 0.1 s."""
    a, b = thesis.TABLE_5_5_5[joint].rise_time_s, thesis.TABLE_5_5_6[joint].rise_time_s
    return math.floor(8.0 * min(a, b) + 1e-9) / 10.0, math.ceil(12.0 * max(a, b) - 1e-9) / 10.0


#: An MJCF ``<include file="...">``: the files a scene's model is read from.
_INCLUDE = re.compile(r"""<include\s+file\s*=\s*["']([^"']+)["']""")


def _texts(path: Path) -> tuple[str, ...]:
    """The scene's text and each file it includes (as far as they exist): what its
    compiled model is made of, the key that tells one candidate written there from the
    next."""
    scene = path.read_text()
    included = (path.parent / name for name in _INCLUDE.findall(scene))
    return (scene, *(p.read_text() for p in included if p.is_file()))


@functools.lru_cache(maxsize=4)
def _compiled(path: str, texts: tuple[str, ...]):
    """The arm model compiled from ``path`` (``texts``: :func:`_texts`, the cache key)."""
    return compile_arm_model(path)


def compiled_model(model_path: Path | None):
    """A copy of the arm model of the scene ``model_path`` (`twin.arm.compile_arm_model`),
    compiled once per process and text: every experiment on a worker builds its fresh
    twins from it (an `twin.arm.Arm` edits the model it owns, so each gets its own copy).

    Parameters
    ----------
    model_path
        MJCF scene (a file of its own, or one that includes others beside it, as
        `calibration.write.candidate_scene` writes them), None for the project's.

    Returns
    -------
    mujoco.MjModel
        A model of its own, equal to a fresh compile of the scene.
    """
    path = Path(model_path) if model_path is not None else scene_path()
    return copy.copy(_compiled(str(path), _texts(path)))


def _arm(model_path: Path | None) -> Arm:
    return Arm(model_path, model=compiled_model(model_path))


def fresh_twin(model_path: Path | None, **options):
    """A fresh `twin.system.Twin` of the scene ``model_path`` on a `compiled_model` copy.

    Parameters
    ----------
    model_path
        MJCF scene, None for the project's.
    **options
        `twin.system.Twin`'s keyword options (``powered``, ``aligned``, ...).

    Returns
    -------
    twin.system.Twin
        The same twin as ``Twin(model_path, **options)``.
    """
    from twin.system import Twin

    return Twin(model_path, model=compiled_model(model_path), **options)


def ramp_figures(model_path: Path | None, joints: tuple[str, ...]) -> list[Figure]:
    """Table 5.2-2's k, each direction, from the saturated ramps."""
    from lab.characterise import step_test

    arm, out = _arm(model_path), []
    for joint in joints:
        sat, th = thesis.SATURATION_V[joint], thesis.TABLE_5_2_2_K[joint]
        for direction, q, k in (("up", sat.pos, th.pos), ("down", -sat.neg, th.neg)):
            st = step_test(arm, joint, q)
            out.append(
                Figure(
                    f"k.{joint}.{direction}",
                    "Table 5.2-2",
                    joint,
                    direction,
                    "V/s/V",
                    k,
                    st.k,
                    0.05 * k,
                )
            )
    return out


def identification_record(model_path: Path | None, joint: str):
    """§4.7's experiment (SYSID2 at the thesis's settings) on a fresh twin of ``model_path``:
    the one record of `identification_figures` and of the estimator's checks
    (`calibration.estimator_checks.record_figures`).

    Parameters
    ----------
    model_path
        The MJCF scene the twin is built from (None: the project's).
    joint
        The DC joint identified.

    Returns
    -------
    identification.record_file.ExperimentRecord
        The experiment's record.
    """
    from identification.experiment import run_experiment, thesis_settings

    return run_experiment(fresh_twin(model_path), thesis_settings(joint))


def identification_record_figures(record) -> list[Figure]:
    """Eqs 4.7-5's T3 and T4 of one joint's `identification_record`, as the project's §4.7
    identification reports them: the reported model's form
    (`identification.estimation.reported_form`, the ``form`` of
    `identification.workflow.analyse_record` at its defaults, the analysis of
    `identification.workflow.identify_joint`), without the checks reported beside it.

    Parameters
    ----------
    record
        `identification_record`'s record.

    Returns
    -------
    list of Figure
        T3 and T4 (s).
    """
    from identification.estimation import reported_form

    joint, plant = record.joint, thesis.PLANTS[record.joint]
    form = reported_form(record)
    out = []
    for name, th, tw in (("T3", plant.t3_s, form.T3), ("T4", plant.t4_s, form.T4)):
        value = math.nan if tw is None else float(tw)
        out.append(Figure(f"{name}.{joint}", "eqs 4.7-5", joint, None, "s", th, value, 0.10 * th))
    return out


def identification_figures(model_path: Path | None, joints: tuple[str, ...]) -> list[Figure]:
    """Eqs 4.7-5's T3 and T4 as the §4.7 identification measures them on the twin."""
    return [
        f
        for joint in joints
        for f in identification_record_figures(identification_record(model_path, joint))
    ]


def deadspace_figures(model_path: Path | None, joints: tuple[str, ...]) -> list[Figure]:
    """Table 5.4-1's D: the largest breakaway voltage over the range, both directions."""
    from lab.characterise import breakaway_voltages

    arm, out = _arm(model_path), []
    for joint in joints:
        _, pos, neg = breakaway_voltages(arm, joint)
        both = np.concatenate([pos, neg])
        d = float(np.nanmax(both)) if np.isfinite(both).any() else math.nan
        th = thesis.DEAD_SPACE[joint].deadspace_v
        out.append(Figure(f"D.{joint}", "Table 5.4-1", joint, None, "V", th, d, 0.15 * th))
    return out


def gravity_figures(model_path: Path | None, joints: tuple[str, ...]) -> list[Figure]:
    """Table 5.3-1's Vd of the ±5 V steps: gravity's voltage at each step's target pose."""
    from lab.characterise import gravity_voltage

    arm, out = _arm(model_path), []
    for joint in joints:
        dist = thesis.DISTURBANCE_V[joint]
        if dist.pos == 0.0 and dist.neg == 0.0:
            continue  # the body's axis is vertical: nothing to measure
        kp = arm.pot_v_per_rad(DC_JOINTS.index(joint))
        for direction, volts, th in (("up", STEP_V, dist.pos), ("down", -STEP_V, dist.neg)):
            arm.reset("home")
            arm.set_joint_angles({joint: volts / kp})
            vd = gravity_voltage(arm, joint)
            out.append(
                Figure(
                    f"Vd.{joint}.{direction}",
                    "Table 5.3-1",
                    joint,
                    direction,
                    "V",
                    th,
                    vd,
                    0.15 * abs(th),
                )
            )
    return out


#: Rest at a start point away from mid-range before its step (s): the servo's move there
#: from home (up to 4.5 V) and its settling.
START_REST_S = 8.0
#: How often the host polls the sweep of a calibration's step run (s; the directional
#: figures' steps too): the host only reads the sweep's count between its two commands,
#: so every sample is the same at any interval; the polls feed a progress bar and the
#: power stage's peak meter, neither read here (docs/decisions.md#step-run-polling).
STEP_POLL_S = 0.5


def _step(model_path: Path | None, joint: str, start_v: float, volts: float):
    from lab.steptest import run_step_test

    lag = thesis.LAG_NETWORKS[joint]
    rest = 0.5 if start_v == 0.0 else START_REST_S
    return run_step_test(
        fresh_twin(model_path),
        joint=joint,
        volts=volts,
        start_v=start_v,
        duration_s=STEP_DURATION_S,
        gain=thesis.AMPLIFIER_GAIN[joint],
        lag_s=(lag.t1_s, lag.t2_s),
        rest_s=rest,
        poll_s=STEP_POLL_S,
    )


def _tail_deviation_deg(res, kb_v_per_deg: float) -> float:
    t, pot = np.asarray(res.times_s), np.asarray(res.pot_v)
    tail = t >= t[-1] - TAIL_S
    return float(np.max(np.abs(pot[tail] - res.reference_v)) / kb_v_per_deg)


def _home_step_figures(joint: str, up, down, kb: float) -> list[Figure]:
    """Table 5.5-6's +5 V figures, the −5 V overshoot and §8.1's steady state."""
    meas = thesis.TABLE_5_5_6[joint]
    lo, hi = rise_band_s(joint)
    rise = math.nan if up.rise_time_s is None else float(up.rise_time_s)
    os_bound = overshoot_bound_pct(joint)
    figs = [
        Figure(
            f"overshoot.{joint}.up",
            "Table 5.5-6",
            joint,
            "up",
            "%",
            meas.overshoot_pct,
            up.overshoot_pct,
            os_bound - meas.overshoot_pct,
            weight=2.0,
        ),
        Figure(
            f"rise.{joint}.up",
            "Table 5.5-6",
            joint,
            "up",
            "s",
            meas.rise_time_s,
            rise,
            hi - meas.rise_time_s,
            weight=2.0,
            scale_below=meas.rise_time_s - lo,
        ),
        Figure(
            f"oscillation.{joint}.up",
            "Table 5.5-6",
            joint,
            "up",
            "s",
            meas.oscillation_time_s,
            up.oscillation_time_s,
            1.0,
            weight=0.5,
        ),
        Figure(
            f"overshoot.{joint}.down",
            "project bound (§5.5 prints no −5 V figure)",
            joint,
            "down",
            "%",
            NEG_OVERSHOOT_MAX_PCT,
            down.overshoot_pct,
            NEG_OVERSHOOT_BAND_PP,
            weight=10.0,
            bound_only=True,
        ),
    ]
    return figs + _steady_state_figures(joint, up, down)


def _steady_state_figures(joint: str, up, down) -> list[Figure]:
    """§8.1's steady-state bound after the +5 V and the −5 V step."""
    return [
        Figure(
            f"steady_state.{joint}.{direction}",
            "§8.1",
            joint,
            direction,
            "deg",
            STEADY_STATE_MAX_DEG,
            abs(res.steady_state_error_deg),
            0.25,
            weight=2.0,
            bound_only=True,
        )
        for direction, res in (("up", up), ("down", down))
    ]


def step_grid() -> tuple[tuple[float, float], ...]:
    """The ±5 V steps `step_figures` runs per joint: (start reference V, step V), in order."""
    return tuple((start, volts) for start in LIMIT_CYCLE_STARTS_V for volts in (STEP_V, -STEP_V))


def step_run(model_path: Path | None, joint: str, start_v: float, volts: float):
    """One step of `step_grid` on a fresh twin of ``model_path`` (an independent experiment).

    Parameters
    ----------
    model_path
        MJCF scene, None for the project's.
    joint
        A DC joint.
    start_v, volts
        Start reference and step (V).

    Returns
    -------
    lab.steptest.StepTestResult
        The step test's result.
    """
    return _step(model_path, joint, start_v, volts)


def step_join(model_path: Path | None, joint: str, runs: list) -> list[Figure]:
    """`step_figures` of one joint from its `step_grid` runs (in the grid's order)."""
    kb = _arm(model_path).pot_v_per_rad(DC_JOINTS.index(joint)) * math.pi / 180.0
    by_step = dict(zip(step_grid(), runs, strict=True))
    out = []
    for (start, volts), res in by_step.items():
        direction = "up" if volts > 0 else "down"
        out.append(
            Figure(
                f"limit_cycle.{joint}.{direction}.{start:+.1f}V",
                "project bound (§8.1: within one degree)",
                joint,
                direction,
                "deg",
                1.0,
                _tail_deviation_deg(res, kb),
                0.25,
                weight=3.0,
                bound_only=True,
            )
        )
    out.extend(_home_step_figures(joint, by_step[0.0, STEP_V], by_step[0.0, -STEP_V], kb))
    return out


def step_figures(model_path: Path | None, joints: tuple[str, ...]) -> list[Figure]:
    """The compensated ±5 V steps (module docstring); 6 runs of 30 s per joint."""
    out = []
    for joint in joints:
        runs = [step_run(model_path, joint, start, volts) for start, volts in step_grid()]
        out.extend(step_join(model_path, joint, runs))
    return out


@functools.lru_cache(maxsize=2)
def _example_job(texts: tuple[str, str]):
    """The example session taught on a fresh twin of the project's model and compiled
    (``texts``: that model's scene and ``tasrobot0.xml``): the same job whatever model
    replays it, so taught once per process and model text, not once per replay."""
    import tempfile

    from controllers.trajectory.replay import (
        EXAMPLE_SESSION,
        compile_recording,
        load_job,
        teach,
    )

    with tempfile.TemporaryDirectory() as work:
        teach(EXAMPLE_SESSION, Path(work) / "PICK.DAT", overwrite=True, twin=fresh_twin(None))
        _, _, job_path = compile_recording(Path(work) / "PICK.DAT")
        return load_job(job_path)


def example_job():
    """The job `replay_figures` replays: the example session taught on the project's
    model and compiled (`controllers.trajectory.replay.EXAMPLE_SESSION`), a copy of one
    teaching per process and model text (a replay may not touch the one kept).

    Returns
    -------
    controllers.trajectory.jobfile.Job
        The compiled job, as loaded from its job file.
    """
    path = scene_path()
    texts = (path.read_text(), (path.parent / "tasrobot0.xml").read_text())
    return copy.deepcopy(_example_job(texts))


def replay_figures(model_path: Path | None, joints: tuple[str, ...]) -> list[Figure]:
    """The example teach-and-replay, 5 cycles: goal error and repeatability per joint."""
    from controllers.trajectory.replay import replay

    result, _ = replay(example_job(), twin=fresh_twin(model_path), cycles=5, trace_rate_hz=50.0)
    s = result.summary
    # the project's replay bounds (§8.1 prints none): key, bound (deg), figure, band (deg)
    bounds = (
        ("goal_error", 1.0, s.goal_error_deg, 0.1),
        ("repeatability", 0.2, s.repeatability_rms_deg, 0.02),
    )
    out = []
    for joint in joints:
        i = DC_JOINTS.index(joint)
        out += [
            Figure(
                f"{key}.{joint}",
                "project bound (§8.1 prints no replay figure)",
                joint,
                None,
                "deg",
                bound,
                float(values[i]),
                band,
                weight=2.0,
                bound_only=True,
            )
            for key, bound, values, band in bounds
        ]
    return out

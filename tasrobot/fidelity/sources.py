"""The experiments the reproduction report reads, each run once per report (chs 4-7).

Every function here calls the project's own entry point (the one a command calls) and is
cached for the run, so that two chapters reading the same experiment do not run it
twice: `calibration_figures` (``tasrobot calibrate --check``: the ramps, the §4.7
identification, the breakaways, gravity, the compensated steps and the replay),
`characterised` (``tasrobot info``), `designs` (``tasrobot design``), `model_step`
(the ch. 5 loop model), `dwell_rows` (the dwell scan of `tasrobot.fidelity.dwell`).
`clear` empties the cache (a new report, or a test).
"""

from __future__ import annotations

import functools
import tempfile
from pathlib import Path

__all__ = [
    "calibration_figures",
    "characterised",
    "clear",
    "designs",
    "dwell_rows",
    "example_job",
    "fixture_step",
    "model_step",
    "rls_history",
]

ROOT = Path(__file__).resolve().parents[2]


@functools.cache
def calibration_figures() -> dict[str, dict]:
    """``calibrate --check`` on the committed MJCF: every figure by its key.

    Returns
    -------
    dict
        Figure key -> the figure's JSON form (``thesis``, ``twin``, ``source``, ...).
    """
    from calibration.fit import check

    return {f.key: f.to_dict() for f in check().figures}


@functools.cache
def characterised() -> dict[str, dict]:
    """``tasrobot info``: each DC joint characterised on a fresh arm.

    Returns
    -------
    dict
        Joint -> `lab.characterise.measure_all`'s record as JSON.
    """
    from lab.characterise import measure_all
    from twin.arm import Arm

    return {j: m.to_dict() for j, m in measure_all(Arm()).items()}


@functools.cache
def designs() -> dict[str, dict]:
    """``tasrobot design --joint J`` for the three joints (thesis plant, gain and network).

    Returns
    -------
    dict
        Joint -> `controllers.compensation.design.design`'s record as JSON.
    """
    from controllers.compensation.design import design
    from thesis import DC_JOINTS

    return {j: design(j).to_dict() for j in DC_JOINTS}


@functools.cache
def model_step(joint: str, compensated: bool = True, step_v: float = 5.0) -> dict:
    """The ch. 5 loop model's step (eqs 5.2-9..11, saturation, Vd; Table 5.5-3/5.5-5's).

    Parameters
    ----------
    joint
        A DC joint.
    compensated
        With Table 5.5-4's lag network.
    step_v
        The reference step, V.

    Returns
    -------
    dict
        The step's characteristics and its linear-region slope (``slope_v_per_s``).
    """
    from controllers.compensation.loop_sim import LoopOptions, simulate_step
    from controllers.compensation.plants import thesis_joint

    r = simulate_step(
        thesis_joint(joint), step_v=step_v, options=LoopOptions(compensated=compensated)
    )
    return r.characteristics.to_dict()


@functools.cache
def example_job():
    """The example session taught and compiled (``tasrobot teach``, ``compile --wrist K``).

    Returns
    -------
    controllers.trajectory.jobfile.Job
        The compiled job.
    """
    from tasrobot.fidelity.dwell import compiled_job

    with tempfile.TemporaryDirectory(prefix="tasrobot-fidelity-") as tmp:
        return compiled_job("example", Path(tmp))


@functools.cache
def dwell_rows() -> tuple:
    """The dwell scan (`tasrobot.fidelity.dwell.scan`) over its jobs and dwells.

    Returns
    -------
    tuple of DwellRow
        One row per job and dwell.
    """
    from tasrobot.fidelity.dwell import scan

    return tuple(scan())


@functools.cache
def rls_history(joint: str) -> dict:
    """SYSID3's recursive least squares on the twin's §4.7 record, with its history.

    Parameters
    ----------
    joint
        The DC joint whose experiment runs at §4.7's settings (cached per joint).

    Returns
    -------
    dict
        ``history`` (θ = [B1..B3, A1..A3] after each update, n × 6), ``model`` (the final
        `identification.arx.ArxModel`), ``x``, ``y`` (the record, codes) and ``dt_s``.
    """
    from identification.arx import recursive_least_squares
    from identification.experiment import run_experiment, thesis_settings
    from twin.system import Twin

    rec = run_experiment(Twin(), thesis_settings(joint))
    x = rec.input_codes.astype(float)
    y = rec.output_codes.astype(float)
    dt = rec.clock_us * rec.interval_clocks * 1e-6
    res = recursive_least_squares(x, y, dt)
    return {
        "history": res.theta_history,
        "p_diag_final": res.p_diag_final,
        "model": res.model,
        "x": x,
        "y": y,
        "dt_s": dt,
    }


@functools.cache
def fixture_step(joint: str, volts: float) -> dict:
    """Table 5.2-1's experiment on the twin: the bare closed-loop step in the §4.5 fixture at
    Table 5.4-1's minimum gain (as ``calibrate --check``'s direction figures take it), read
    two ways.

    Parameters
    ----------
    joint
        A DC joint.
    volts
        The step, V (±5).

    Returns
    -------
    dict
        ``ramp`` (the step test's ramp slope, the steepest stretch, V/s), ``line`` (a
        least-squares line through the response from 10 % to 90 % of the step, V/s) and
        ``dip`` (1 - the slowest over the fastest speed on that stretch, 0.1 s smoothing).
    """
    import numpy as np

    from calibration.directional import DURATION_S, step_gain
    from lab.steptest import run_step_test
    from twin.system import Twin

    res = run_step_test(
        Twin(),
        joint=joint,
        volts=volts,
        gain=step_gain(joint),
        lag_s=(1.0, 1.0),
        fixture=True,
        duration_s=DURATION_S,
    )
    t = np.asarray(res.times_s, dtype=float)
    c = np.asarray(res.pot_v, dtype=float) - res.start_v
    i10, i90 = int(np.argmax(c / volts >= 0.1)), int(np.argmax(c / volts >= 0.9))
    line = float(np.polyfit(t[i10 : i90 + 1], c[i10 : i90 + 1], 1)[0])
    speed = np.gradient(c, t)
    n = max(1, int(round(0.1 / float(np.median(np.diff(t))))))
    speed = np.abs(np.convolve(speed, np.ones(n) / n, mode="same"))[i10 : i90 + 1]
    return {
        "ramp": float(res.ramp_slope_v_per_s),
        "line": line,
        "dip": float(1.0 - speed.min() / speed.max()),
    }


def clear() -> None:
    """Forget every cached experiment (the next report measures afresh)."""
    for f in (
        calibration_figures,
        characterised,
        designs,
        model_step,
        example_job,
        dwell_rows,
        rls_history,
        fixture_step,
    ):
        f.cache_clear()

"""One run of a sweep: a spec row in, a result row out (pure, seeded; §4.7, §5.5, §7.2d, §8.2b).

:func:`run_row` builds a twin from the row's plant factors
(:func:`twin.modelling.variants.build_twin`, seeded with the row's seed), runs the row's
experiment through the workbench's own libraries (``identification.workflow``,
``controllers.compensation.steps_on_twin``, ``controllers.compensation.design``,
``controllers.trajectory.replay``, ``controllers.digital.compare``) and returns a
:class:`ResultRow` with the figures. It depends on
nothing but its argument, so a row gives the same figures on any worker, and it never
raises: a failing run is a row whose ``error`` says why. An identification run keeps every
warning its result gives (:func:`identification.findings.warnings`): a figure in a sweep
is read beside what the workbench said about it.
"""

from __future__ import annotations

import math
import time
import traceback
from dataclasses import dataclass, field
from typing import Any, NamedTuple

from sweep.spec import PLANT_KEYS, RunRow

__all__ = ["ResultRow", "RunOutput", "run_row", "project_version"]


@dataclass(frozen=True)
class ResultRow:
    """The outcome of one run: its row, figures (NaN when not defined) and error, if any."""

    index: int
    key: str
    seed: int
    experiment: str
    params: dict[str, Any]
    figures: dict[str, float]
    error: str | None
    wall_s: float
    version: str = field(default="")
    #: The run's warnings (an identification's), one sentence each; empty for none.
    warnings: list[str] = field(default_factory=list)

    @property
    def flagged(self) -> bool:
        """Did the run give a warning?"""
        return bool(self.warnings)


class RunOutput(NamedTuple):
    """A runner's figures and the warnings its result gave."""

    figures: dict[str, float]
    warnings: list[str]


def project_version() -> str:
    """The installed project's version (``pyproject.toml``)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("tasrobot-twin")
    except PackageNotFoundError:  # pragma: no cover - running from a bare checkout
        return "unknown"


def _num(x: Any) -> float:
    return float("nan") if x is None else float(x)


def _percent(x: float | None) -> float | None:
    """A relative error (fraction) in per cent; None stays None."""
    return None if x is None else 100.0 * x


def _twin(row: RunRow, **kwargs):
    """The row's twin: its `PLANT_KEYS` as changes to all DC joints (``friction`` scales
    the Coulomb and static levels together) and its pot noise."""
    from twin.modelling.altered import ALL_JOINTS, PlantChanges
    from twin.modelling.variants import build_twin

    value = {k: float(row.param(k, key.default)) for k, key in PLANT_KEYS.items()}
    changes = PlantChanges(
        joint=ALL_JOINTS,
        coulomb=value["friction"],
        static=value["friction"],
        link_mass=value["link_mass"],
        armature=value["armature"],
        motor_constant=value["motor_constant"],
    )
    noise = value["sensor_noise"]
    return build_twin(changes, sensor_noise_v=noise, noise_seed=row.seed, seed=row.seed, **kwargs)


def _lag(row: RunRow) -> tuple[float, float] | None:
    t1, t2 = row.param("lag_t1"), row.param("lag_t2")
    if t1 is None and t2 is None:
        return None
    if t1 is None or t2 is None:
        raise ValueError("lag_t1 and lag_t2 go together")
    return float(t1), float(t2)


def _identify(row: RunRow) -> RunOutput:
    from identification.experiment import thesis_settings
    from identification.workflow import identify_joint

    joint = row.param("joint", "body")
    settings = thesis_settings(
        joint,
        level_v=row.param("level"),
        clock_s=row.param("clock"),
        samples=row.param("samples"),
        rotation=row.param("rotation"),
    )
    method = row.param("method", "thesis")
    res = identify_joint(_twin(row), joint, settings=settings, step_test=False, method=method)
    err = res.time_constant_errors()
    gb = res.greybox
    figures = {
        "k": res.form.k,
        "T3_s": _num(res.form.T3),
        "T4_s": _num(res.form.T4),
        "T3_true_s": _num(res.linearised.T3),
        "T4_true_s": _num(res.linearised.T4),
        "T3_error_pct": _num(_percent(err.T3_vs_twin)),
        "T4_error_pct": _num(_percent(err.T4_vs_twin)),
        "fit_pct": res.validation.fit_percent,
        "simulated_s": res.simulated_s,
        # the plant the grey-box starts from: the record's parameters, read from the twin
        "model_inertia_kg_m2": res.record.twin_parameters["inertia_kg_m2"],
        "greybox_inertia_kg_m2": _num(None if gb is None else gb.fitted.inertia_kg_m2),
        "greybox_T3_s": _num(None if gb is None else gb.linear_T3),
        "greybox_T4_s": _num(None if gb is None else gb.linear_T4),
    }
    return RunOutput(figures, list(res.warnings()))


def _step(row: RunRow) -> dict[str, float]:
    from controllers.compensation.steps_on_twin import twin_body_step_at, twin_step

    joint = row.param("joint", "body")
    volts = float(row.param("volts", 5.0))
    duration = float(row.param("duration", 6.0))
    gain = row.param("gain")
    sh, el = row.param("shoulder_code"), row.param("elbow_code")
    if (sh is not None or el is not None) and joint != "body":
        raise ValueError("shoulder_code/elbow_code set the body's inertia: joint must be body")
    compensated = row.param("network", "thesis") == "thesis"
    lag = _lag(row)
    if lag is not None and not compensated:
        raise ValueError("network = 'none' takes no lag_t1/lag_t2")
    twin = _twin(row)
    if sh is not None or el is not None:
        res = twin_body_step_at(
            twin,
            int(sh or 0),
            int(el or 0),
            step_v=volts,
            lag=lag,
            gain=gain,
            duration_s=duration,
            compensated=compensated,
        )
    else:
        res = twin_step(
            joint,
            volts,
            gain=gain,
            lag=lag if compensated else (0.0, 0.0),
            duration_s=duration,
            twin=twin,
            trace_rate_hz=None,
        )
    ch = res.characteristics
    # a run too short to settle has no overshoot, rise time or error yet (as `tasrobot
    # step` says): missing (NaN) in the table, not averaged, with the flag 0
    settled = bool(ch.settled)
    figures = {
        "overshoot_pct": ch.overshoot_pct,
        "rise_time_s": ch.rise_time_s,
        "oscillation_time_s": ch.oscillation_time_s,
        "steady_state_error_deg": ch.steady_state_error_deg,
    }
    return {
        **{k: (_num(v) if settled else math.nan) for k, v in figures.items()},
        "final_value_v": ch.final_value_v,
        "settled": 1.0 if settled else 0.0,
    }


def _design(row: RunRow) -> dict[str, float]:
    from controllers.compensation.design import design

    joint = row.param("joint", "body")
    res = design(
        joint,
        gain=row.param("gain"),
        lag=_lag(row),
        step_v=float(row.param("volts", 5.0)),
        twin=_twin(row),
    )
    twin = res.twin_step
    return {
        "phase_margin_deg": res.exact.phase_margin_deg,
        "gain_margin_db": res.exact.gain_margin_db,
        "crossover_rad_s": res.exact.gain_crossover_rad_s,
        "model_overshoot_pct": res.model_step.overshoot_pct,
        "model_rise_time_s": res.model_step.rise_time_s,
        "twin_overshoot_pct": _num(None if twin is None else twin.overshoot_pct),
        "twin_rise_time_s": _num(None if twin is None else twin.rise_time_s),
    }


def _replay(row: RunRow) -> dict[str, float]:
    from controllers.trajectory.operator import LabAssistant
    from controllers.trajectory.programs import Console, align
    from controllers.trajectory.replay import replay

    twin = _twin(row)
    align(twin.host, Console(on_pause=LabAssistant(twin).on_pause))
    res, _ = replay(row.param("job"), twin=twin, cycles=int(row.param("cycles", 2)))
    s = res.summary

    def worst(values: list[float]) -> float:
        finite = [abs(v) for v in values if v is not None and math.isfinite(v)]
        return max(finite) if finite else float("nan")

    return {
        "goal_error_max_deg": worst(s.goal_error_deg),
        "repeatability_max_deg": worst(s.repeatability_rms_deg),
        "tracking_error_max_deg": worst(s.max_tracking_error_deg),
        "damage": float(s.damage),
        "sim_s": s.sim_s,
    }


def _control(row: RunRow) -> dict[str, float]:
    from controllers.digital.compare import step_run
    from controllers.digital.host_time import HOST_1987, MODERN
    from controllers.digital.laws import LawSetup

    host = MODERN if row.param("host", "1987") == "modern" else HOST_1987
    res, _ = step_run(
        row.param("law", "lag"),
        row.param("joint", "body"),
        float(row.param("start", 0.0)),
        float(row.param("volts", 5.0)),
        LawSetup(host=host),
        duration_s=float(row.param("duration", 5.0)),
        twin=_twin(row),
    )
    return {
        "overshoot_pct": res.overshoot_pct,
        "rise_time_s": res.rise_time_s,
        "settling_time_s": res.settling_time_s,
        "steady_state_error_deg": res.steady_state_error_deg,
        "drive_rms_v": res.drive_rms_v,
        "saturated_pct": res.saturated_pct,
        "loop_rate_hz": res.loop_rate_hz,
    }


_RUNNERS = {
    "identify": _identify,
    "step": _step,
    "design": _design,
    "replay": _replay,
    "control": _control,
}


def run_row(row: RunRow) -> ResultRow:
    """Run one row; a failure is a row with ``error`` set and NaN figures."""
    t0 = time.perf_counter()
    warnings: list[str] = []
    try:
        out = _RUNNERS[row.experiment](row)
        if isinstance(out, RunOutput):
            out, warnings = out.figures, list(out.warnings)
        figures = {k: float(v) for k, v in out.items()}
        error = None
    except Exception as exc:  # noqa: BLE001 - a failing run is a result, not a lost sweep
        figures = {}
        last = traceback.extract_tb(exc.__traceback__)[-1]
        error = f"{type(exc).__name__}: {exc} ({last.filename.rsplit('/', 1)[-1]}:{last.lineno})"
    return ResultRow(
        index=row.index,
        key=row.key,
        seed=row.seed,
        experiment=row.experiment,
        params=dict(row.params),
        figures=figures,
        error=error,
        wall_s=time.perf_counter() - t0,
        version=project_version(),
        warnings=warnings,
    )

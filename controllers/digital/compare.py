"""The comparison of the host laws with the lag networks, on the experiments of chs 5-7 (§8.2b).

Scenarios (each on a fresh twin, the law at the digital seat,
:func:`controllers.digital.seat.run_law`, after :data:`REST_S` at rest on the lag loops,
long enough for the lag capacitors to charge against gravity):

* ``step``: ±5 V steps from three starting points (−3, 0, +3 V) on each DC joint (§5.5);
* ``inertia``: +5 V body steps at the §5.6 extremes (the shoulder/elbow poses of least
  and most body inertia,
  :func:`controllers.compensation.steps_on_twin.body_inertia_configurations`) and with a
  payload (the elbow's links twice as heavy, :class:`twin.modelling.altered.PlantChanges`);
* ``replay``: one cycle of the example pick-and-place job's DC-joint path (ch. 6-7), the
  shoulder and elbow seated (the Lab Master's two DACs), the body on its lag loop;
* ``altered``: ±5 V shoulder steps on a plant none of the laws was tuned on
  (:data:`ALTERED`).

Metrics per run (:class:`LawRun`): the step's overshoot, rise time, transient oscillation
(settling) time and steady-state error (:func:`lab.steptest.step_metrics`, the one
definition of the workbench), tracking and goal error (replay), the drive's RMS and the
share of samples in saturation (a meter on the power stage), the loop rate the host kept,
and a run stopped at a joint's limit (SYSID2's guard) with its reason.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from controllers.digital.law import SATURATION_V
from controllers.digital.laws import LAW_NAMES, LawSetup, build_law
from controllers.digital.seat import SeatRun, run_law
from lab.steptest import step_metrics
from records import Record
from thesis import DC_JOINTS
from twin.labmaster import CODES_PER_VOLT

__all__ = [
    "ALTERED",
    "LawRun",
    "STARTS_V",
    "compare",
    "inertia_runs",
    "replay_runs",
    "step_run",
]

STARTS_V = (-3.0, 0.0, 3.0)
STEP_V = 5.0
STEP_DURATION_S = 5.0
#: Three lag pole time constants of the slowest network (Table 5.5-4's shoulder).
REST_S = 7.0


def _altered():
    from twin.modelling.altered import PlantChanges

    return PlantChanges(joint="shoulder", resistance=1.3, damping=1.5, link_mass=1.3)


#: The plant no law was tuned on: the shoulder's armature resistance ×1.3, its damping
#: ×1.5 and the links it moves ×1.3 heavier.
ALTERED = "shoulder: resistance ×1.3, damping ×1.5, link mass ×1.3"


@dataclass
class LawRun(Record):
    """One law on one run (units in the names; NaN where a figure does not apply)."""

    law: str
    scenario: str
    joint: str
    start_v: float
    step_v: float
    overshoot_pct: float
    rise_time_s: float
    settling_time_s: float
    steady_state_error_deg: float
    tracking_rms_deg: float
    goal_error_deg: float
    drive_rms_v: float
    saturated_pct: float
    loop_rate_hz: float
    sample_s: float
    host: str
    stopped: str = ""

    json_none_for_nan = True


def _twin(model_path: str | None = None):
    from twin.system import Twin

    return Twin(model_path, host_costs=None)


def _effort(run: SeatRun, indices: Sequence[int]) -> tuple[float, float]:
    a = np.asarray(run.armature_v, dtype=float)[:, list(indices)]
    q = np.array([SATURATION_V[i][0] for i in indices]) * 0.98
    return float(np.sqrt(np.mean(a**2))), float(100.0 * np.mean(np.abs(a) >= q))


def _kb_v_per_deg(setup: LawSetup, i: int) -> float:
    return float(setup.arm().pot_v_per_rad()[i]) * math.pi / 180.0


#: The response figures of a row; a row leaves NaN where its scenario measures none.
FIGURES = (
    "overshoot_pct",
    "rise_time_s",
    "settling_time_s",
    "steady_state_error_deg",
    "tracking_rms_deg",
    "goal_error_deg",
)
#: What a row copies from its :class:`controllers.digital.seat.SeatRun`.
_FROM_SEAT = ("loop_rate_hz", "sample_s", "host", "stopped")


def _row(law, run: SeatRun, scenario, joint, start_v, step_v, setup, **figures) -> LawRun:
    i = DC_JOINTS.index(joint)
    rms, sat = _effort(run, getattr(law, "indices", (i,)) if not law.writes_references else (i,))
    fields = dict.fromkeys(FIGURES, math.nan) | figures
    fields |= {name: getattr(run, name) for name in _FROM_SEAT}
    fields |= dict(law=law.name, scenario=scenario, joint=joint, start_v=start_v, step_v=step_v)
    return LawRun(drive_rms_v=rms, saturated_pct=sat, **fields)


def step_run(
    name: str,
    joint: str,
    start_v: float,
    step_v: float,
    setup: LawSetup,
    *,
    scenario: str = "step",
    model_path: str | None = None,
    hold_codes: tuple[int, int, int] | None = None,
    duration_s: float = STEP_DURATION_S,
    strict: bool = False,
    twin=None,
) -> tuple[LawRun, SeatRun]:
    """One law's step on one joint of a fresh twin.

    Parameters
    ----------
    name
        The law (:data:`controllers.digital.laws.LAW_NAMES`).
    joint
        The stepped DC joint.
    start_v, step_v
        Where the joint rests (V) and the step (V).
    setup
        Base period, host and arm model.
    scenario
        The scenario's name for the row.
    model_path
        The twin's MJCF (default the committed one).
    hold_codes
        POSITN codes of all three joints at rest (the stepped one is set from ``start_v``).
    duration_s
        Length after the step (s).
    strict
        Refuse a base period the host cannot keep (else the law's period is lengthened).
    twin
        The twin to run on (default a fresh one of ``model_path``).

    Returns
    -------
    tuple
        The :class:`LawRun` and the seat's record.
    """
    i = DC_JOINTS.index(joint)
    start = list(hold_codes or (0, 0, 0))
    start[i] = round(start_v * CODES_PER_VOLT)
    refs = np.array(start, dtype=float) / CODES_PER_VOLT
    refs[i] = start_v + step_v
    law = build_law(name, (joint,), setup, strict=strict)
    twin = twin if twin is not None else _twin(model_path)
    run = run_law(
        twin, law, tuple(refs), duration_s, host=setup.host, start_codes=tuple(start), rest_s=REST_S
    )
    t = np.asarray(run.times_s)
    y = np.asarray(run.pots_v)[:, i]
    if run.stopped or t.size < 10:
        return _row(law, run, scenario, joint, start_v, step_v, setup), run
    m = step_metrics(
        t[1:], y[1:], reference_v=refs[i], start_v=float(y[0]), kb_v_per_deg=_kb_v_per_deg(setup, i)
    )
    figures = dict(
        overshoot_pct=m.overshoot_pct,
        rise_time_s=m.rise_time_s,
        settling_time_s=m.oscillation_time_s,
        steady_state_error_deg=m.steady_state_error_deg,
    )
    return _row(law, run, scenario, joint, start_v, step_v, setup, **figures), run


def inertia_runs(setup: LawSetup, laws: Sequence[str] = LAW_NAMES) -> list[LawRun]:
    """+5 V body steps at the §5.6 extremes and with a payload, per law.

    Parameters
    ----------
    setup
        The sample period, host time model and arm model the laws are built for.
    laws
        Names of :data:`LAW_NAMES` (default: all).

    Returns
    -------
    list of LawRun
        A row per law and scenario: ``inertia-nominal``, ``inertia-min``,
        ``inertia-max``, ``inertia-payload``.
    """
    from controllers.compensation.steps_on_twin import body_inertia_configurations
    from twin.modelling.altered import PlantChanges, write_altered_model

    poses = body_inertia_configurations(_twin())
    rows = []
    with tempfile.TemporaryDirectory(prefix="tasrobot-control-") as tmp:
        payload = write_altered_model(
            PlantChanges(joint="elbow", link_mass=2.0), Path(tmp) / "payload.xml"
        )
        cases = [("inertia-nominal", None, None)]
        cases += [
            (f"inertia-{k}", None, (0, poses[k]["shoulder_code"], poses[k]["elbow_code"]))
            for k in ("min", "max")
        ]
        cases.append(("inertia-payload", str(payload), None))
        for name in laws:
            for scenario, path, hold in cases:
                row, _ = step_run(
                    name,
                    "body",
                    0.0,
                    STEP_V,
                    setup,
                    scenario=scenario,
                    model_path=path,
                    hold_codes=hold,
                )
                rows.append(row)
    return rows


def planned_path(job, dwell_s: float = 1.0) -> tuple[Callable[[float], np.ndarray], float, list]:
    """The job's DC-joint path as references over time (V), its length and its goals.

    Sections run back to back, each followed by ``dwell_s`` at its goal (GO's dwell).

    Parameters
    ----------
    job
        A compiled :class:`controllers.trajectory.jobfile.Job`.
    dwell_s
        The hold at each section's end (s).

    Returns
    -------
    tuple
        ``(reference(t) -> 3 V, duration s, [(time at the dwell's end s, goal V)]))``.
    """
    pieces, goals, t = [], [], 0.0
    for sec in job.sections:
        for coef, dur_ms in zip(sec.coef, sec.times_ms, strict=True):
            pieces.append((t, float(dur_ms) / 1000.0, np.asarray(coef, dtype=float)))
            t += float(dur_ms) / 1000.0
        end = (sec.coef[-1] * float(sec.times_ms[-1]) ** np.arange(6.0)).sum(axis=1)
        pieces.append((t, dwell_s, np.c_[end, np.zeros((3, 5))]))
        t += dwell_s
        goals.append((t, end / CODES_PER_VOLT))
    starts = np.array([p[0] for p in pieces])

    def reference(time_s: float) -> np.ndarray:
        k = max(0, min(len(pieces) - 1, int(np.searchsorted(starts, time_s, side="right")) - 1))
        t0, dur, coef = pieces[k]
        tm = min(max(time_s - t0, 0.0), dur) * 1000.0
        return (coef @ tm ** np.arange(6.0)) / CODES_PER_VOLT

    return reference, t, goals


def replay_runs(job, setup: LawSetup, laws: Sequence[str] = LAW_NAMES) -> list[LawRun]:
    """One cycle of ``job``'s DC-joint path per law (shoulder and elbow seated).

    ``resolved_rate`` is left out (a straight-line law; the job is a joint-space spline),
    and ``self_tuning`` seats the shoulder alone (one joint per regulator).

    Parameters
    ----------
    job
        The compiled job.
    setup
        Base period, host and arm model.
    laws
        The laws to run.

    Returns
    -------
    list of LawRun
        One row per law and seated joint (scenario ``replay``).
    """
    reference, duration, goals = planned_path(job)
    rows = []
    for name in laws:
        if name == "resolved_rate":
            continue
        joints = ("shoulder",) if name == "self_tuning" else ("shoulder", "elbow")
        seated = ("body", "shoulder", "elbow") if name == "lag" else joints
        extra = 0.0 if name == "lag" else setup.host.positn_s
        law = build_law(name, seated, setup, extra_s=extra)
        start = tuple(int(round(c)) for c in reference(0.0) * CODES_PER_VOLT)
        run = run_law(
            _twin(),
            law,
            reference,
            duration,
            host=setup.host,
            start_codes=start,
            positn_others=True,
        )
        t = np.asarray(run.times_s)
        y = np.asarray(run.pots_v)
        planned = np.array([reference(x) for x in t])
        for joint in joints:
            i = DC_JOINTS.index(joint)
            kb = _kb_v_per_deg(setup, i)
            err = (y[:, i] - planned[:, i]) / kb
            at = [int(min(t.size - 1, np.searchsorted(t, g[0]) - 1)) for g in goals]
            goal = max(abs(y[k, i] - g[1][i]) / kb for k, g in zip(at, goals, strict=True))
            law_for_row = law if name != "lag" else build_law("lag", (joint,), setup)
            rows.append(
                _row(
                    law_for_row,
                    run,
                    "replay",
                    joint,
                    float(planned[0, i]),
                    math.nan,
                    setup,
                    tracking_rms_deg=float(np.sqrt(np.mean(err**2))),
                    goal_error_deg=float(goal),
                )
            )
    return rows


def compare(
    setup: LawSetup | None = None,
    *,
    laws: Sequence[str] = LAW_NAMES,
    joints: Sequence[str] = DC_JOINTS,
    job=None,
    progress: Callable[[float], None] | None = None,
    on_run: Callable[[LawRun, SeatRun], None] | None = None,
) -> list[LawRun]:
    """Every law on every scenario of the module docstring.

    Parameters
    ----------
    setup
        Base period, host and arm model (default :class:`LawSetup`).
    laws, joints
        The laws and the stepped joints.
    job
        The compiled pick-and-place job, or None to leave the replay out.
    progress
        Called with the fraction done.
    on_run
        Called with each step scenario's row and its run (e.g. to log it to Rerun).

    Returns
    -------
    list of LawRun
    """
    setup = setup or LawSetup()
    for name in laws:
        if name not in LAW_NAMES:
            raise ValueError(f"law must be one of {', '.join(LAW_NAMES)}, got {name!r}")
    rows: list[LawRun] = []
    cases = [(j, s, sign * STEP_V) for j in joints for s in STARTS_V for sign in (1, -1)]
    total = len(laws) * (len(cases) + 2) + 2
    done = 0
    for name in laws:
        for joint, start, step in cases:
            row, run = step_run(name, joint, start, step, setup)
            rows.append(row)
            if on_run is not None:
                on_run(row, run)
            done += 1
            if progress is not None:
                progress(done / total)
    with tempfile.TemporaryDirectory(prefix="tasrobot-control-") as tmp:
        from twin.modelling.altered import write_altered_model

        altered = str(write_altered_model(_altered(), Path(tmp) / "altered.xml"))
        for name in laws:
            for step in (STEP_V, -STEP_V):
                rows.append(
                    step_run(
                        name, "shoulder", 0.0, step, setup, scenario="altered", model_path=altered
                    )[0]
                )
            done += 2
            if progress is not None:
                progress(done / total)
    rows += inertia_runs(setup, laws)
    if job is not None:
        rows += replay_runs(job, setup, laws)
    if progress is not None:
        progress(1.0)
    return rows

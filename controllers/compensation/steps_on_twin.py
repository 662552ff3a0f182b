"""The thesis's step tests on the twin, through ``Twin.host`` only (thesis §5.5, §5.6).

* :func:`twin_step` — a closed-loop reference step on one DC joint with given board
  components (gain A, lag (T1, T2)), run by the boards helper's
  :func:`lab.steptest.run_step_test` (host calls only: STPORT, POSITN, an A/D sweep), and
  characterised with :func:`lab.steptest.step_metrics`, the one definition the model's
  steps and the step test use, so model and twin are measured the same way.
* §5.6 on the twin — :func:`body_inertia_configurations` chooses the shoulder/elbow pot codes
  at which the body's effective inertia is smallest and largest, :func:`twin_body_step_at`
  moves the arm there with POSITN and steps the body, and :func:`twin_inertia_comparison`
  repeats this compensated and uncompensated.  The step is the one sampler,
  ``run_step_test``, with the other two joints held at their codes and the body stepped
  from where it rests.
* :func:`identify_plant` — the joint's plant k/(s(Ta s+1)(Tb s+1)) from
  ``identification.workflow`` (the identification helper's), for ``design --plant identified``.

Decisions:

* Choosing the inertia configurations is lab preparation, not host software: the
  experimenter knows the arm.  The body-axis inertia is evaluated from the twin's own MJCF
  (``Arm.joint_inertia``, on a scratch copy; the twin's state is not touched) over a grid
  of shoulder/elbow pot codes; the arm is then moved there *through the host* (POSITN).
* "Uncompensated" on the twin is the lag network replaced by a wire, fitted as T1 = T2
  (Gc = 1), because the board's setter accepts only positive time constants.
* Kb for the twin is the pot constant from the twin's compiled joint range
  (``Arm.pot_v_per_rad``), never the thesis's number.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from controllers.compensation.inertia import InertiaComparison
from lab.steptest import StepCharacteristics, StepTestResult, run_step_test, step_metrics
from records import Record
from thesis import DC_JOINTS
from twin.labmaster import CODES_PER_VOLT

__all__ = [
    "TwinStep",
    "twin_kb_v_per_deg",
    "twin_step",
    "body_inertia_configurations",
    "twin_body_step_at",
    "twin_inertia_comparison",
    "identify_plant",
]


@dataclass
class TwinStep(Record):
    """One step measured on the twin (pot volts against time from the step)."""

    joint: str
    t: np.ndarray
    c: np.ndarray
    r: np.ndarray
    characteristics: StepCharacteristics
    steptest: dict[str, Any] = field(default_factory=dict)
    qpos_times: np.ndarray | None = None
    qpos: np.ndarray | None = None
    step_time_s: float = float("nan")  # twin time of the step (from the trace), s

    json_omit = ("t", "c", "r", "qpos_times", "qpos", "step_time_s")


def _make_twin(twin: Any) -> Any:
    if twin is not None:
        return twin
    from twin import Twin

    return Twin()


def twin_kb_v_per_deg(twin: Any, joint: str) -> float:
    """The twin's pot constant for ``joint``, V/deg."""
    return float(twin.arm.pot_v_per_rad(DC_JOINTS.index(joint))) * math.pi / 180.0


def _check_joint(joint: str) -> int:
    if joint not in DC_JOINTS:
        raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    return DC_JOINTS.index(joint)


def _qpos_from_trace(
    trace: Any, nq: int, joint: str, step_v: float
) -> tuple[np.ndarray | None, np.ndarray | None, float]:
    """qpos rows and the step's twin time (first trace row with the new reference)."""
    if trace is None:
        return None, None, float("nan")
    d = trace.as_dict()
    names = [f"qpos[{i}]" for i in range(nq)]
    if not all(n in d for n in names):
        return None, None, float("nan")
    times = np.asarray(trace.times, dtype=float)
    t_step = float("nan")
    ref_col = d.get(f"{joint}/reference_v")
    if ref_col is not None and len(ref_col):
        ref_col = np.asarray(ref_col, dtype=float)
        moved = np.nonzero(np.abs(ref_col - ref_col[0]) > 0.5 * abs(step_v))[0]
        if moved.size:
            t_step = float(times[moved[0]])
    return times, np.column_stack([d[n] for n in names]), t_step


def twin_step(
    joint: str,
    step_v: float = 5.0,
    *,
    gain: float | None = None,
    lag: tuple[float, float] | None = None,
    duration_s: float = 6.0,
    twin: Any = None,
    trace_rate_hz: float | None = 50.0,
    progress: Callable[[float], None] | None = None,
) -> TwinStep:
    """A +``step_v`` reference step on ``joint`` of the twin (a fresh ``Twin()`` if None).

    ``lag`` = (T1, T2); T1 = T2 = 0 means uncompensated (fitted as a wire, T1 = T2 = 1 s).
    """

    _check_joint(joint)
    tw = _make_twin(twin)
    lag_s = None
    if lag is not None:
        t1, t2 = float(lag[0]), float(lag[1])
        lag_s = (1.0, 1.0) if (t1 == 0 and t2 == 0) else (t1, t2)
    res = run_step_test(
        tw,
        joint=joint,
        volts=step_v,
        gain=gain,
        lag_s=lag_s,
        duration_s=duration_s,
        trace_rate_hz=trace_rate_hz,
        progress=progress,
    )
    t, c, ch = _measured(res, twin_kb_v_per_deg(tw, joint))
    qt, qp, t_step = _qpos_from_trace(tw.trace if trace_rate_hz else None, tw.arm.nq, joint, step_v)
    ref = float(res.reference_v)
    return TwinStep(
        joint, t, c, np.full(t.size, ref), ch, res.to_dict(omit=res.SERIES), qt, qp, t_step
    )


def _measured(res: StepTestResult, kb_v_per_deg: float):
    """The step test's host samples from the step on, headed by the pot just before it at
    t = 0, and their characteristics (:func:`lab.steptest.step_metrics` of the samples, as
    the step test itself reads them)."""
    times = np.asarray(res.times_s, dtype=float)
    pot = np.asarray(res.pot_v, dtype=float)
    keep = times >= 0
    ch = step_metrics(
        times[keep],
        pot[keep],
        reference_v=float(res.reference_v),
        start_v=res.start_v,
        kb_v_per_deg=kb_v_per_deg,
    )
    return np.concatenate([[0.0], times[keep]]), np.concatenate([[res.start_v], pot[keep]]), ch


def body_inertia_configurations(twin: Any, n: int = 7, margin_v: float = 1.0) -> dict[str, Any]:
    """Shoulder/elbow pot codes giving the body's minimum and maximum inertia (module doc).

    Scans an ``n`` × ``n`` grid of pot voltages within ±(10 - ``margin_v``) V.
    """
    if not 2 <= n <= 41:
        raise ValueError(f"n must be in 2..41, got {n}")
    if not 0 <= margin_v < 10:
        raise ValueError(f"margin_v must be in [0, 10) V, got {margin_v}")
    vs = np.linspace(-(10 - margin_v), 10 - margin_v, n)
    arm = twin.arm
    lo = [twin.joint_ranges_rad[i][0] for i in (1, 2)]
    rad_per_v = [1.0 / arm.pot_v_per_rad(i) for i in (1, 2)]
    best: dict[str, Any] = {}
    for vsh in vs:
        for vel in vs:
            # pot: 0 V at mid-range, ±10 V at the ends
            q_s = lo[0] + (vsh + 10.0) * rad_per_v[0]
            q_e = lo[1] + (vel + 10.0) * rad_per_v[1]
            inertia = arm.joint_inertia("body", {"shoulder": q_s, "elbow": q_e})
            codes = (round(vsh * CODES_PER_VOLT), round(vel * CODES_PER_VOLT))
            if "min" not in best or inertia < best["min"][1]:
                best["min"] = (codes, inertia)
            if "max" not in best or inertia > best["max"][1]:
                best["max"] = (codes, inertia)
    return {
        k: {"shoulder_code": v[0][0], "elbow_code": v[0][1], "inertia_kg_m2": v[1]}
        for k, v in best.items()
    }


def twin_body_step_at(
    twin: Any,
    shoulder_code: int,
    elbow_code: int,
    *,
    step_v: float = 5.0,
    compensated: bool = True,
    lag: tuple[float, float] | None = None,
    gain: float | None = None,
    duration_s: float = 6.0,
    settle_s: float = 3.0,
    sample_clock_us: int = 5000,
) -> TwinStep:
    """Move shoulder/elbow to the given codes (POSITN), then step the body by ``step_v``
    from where it rests: :func:`lab.steptest.run_step_test` with the other joints held."""
    res = run_step_test(
        twin,
        joint="body",
        volts=step_v,
        gain=gain,
        lag_s=(1.0, 1.0) if not compensated else lag,
        duration_s=duration_s,
        sample_clock_us=sample_clock_us,
        hold_codes={"shoulder": int(shoulder_code), "elbow": int(elbow_code)},
        rest_s=settle_s,
        from_rest=True,
        poll_s=0.05,
    )
    t, c, chs = _measured(res, twin_kb_v_per_deg(twin, "body"))
    return TwinStep("body", t, c, np.full(t.size, float(res.reference_v)), chs)


def twin_inertia_comparison(
    twin_factory: Callable[[], Any] | None = None,
    *,
    step_v: float = 5.0,
    duration_s: float = 6.0,
    progress: Callable[[float], None] | None = None,
) -> tuple[InertiaComparison, dict[str, Any]]:
    """§5.6 on the twin: body steps at min/max inertia, compensated and uncompensated.

    Each run uses a fresh twin from ``twin_factory`` (default ``twin.Twin``) so the runs do
    not share state.  Returns the comparison and the configurations used.
    """
    if twin_factory is None:
        from twin import Twin

        twin_factory = Twin
    configs = body_inertia_configurations(twin_factory())
    comp: dict[str, StepCharacteristics] = {}
    unc: dict[str, StepCharacteristics] = {}
    runs = [(w, c) for w in ("min", "max") for c in (True, False)]
    for i, (which, compensated) in enumerate(runs):
        cfg = configs[which]
        st = twin_body_step_at(
            twin_factory(),
            cfg["shoulder_code"],
            cfg["elbow_code"],
            step_v=step_v,
            compensated=compensated,
            duration_s=duration_s,
        )
        (comp if compensated else unc)[which] = st.characteristics
        if progress is not None:
            progress((i + 1) / len(runs))
    return InertiaComparison(comp, unc), configs


def identify_plant(
    joint: str,
    twin: Any = None,
    progress: Callable[[float], None] | None = None,
    *,
    samples: int | None = None,
) -> dict[str, Any]:
    """Identify ``joint`` on the twin; returns the keyword arguments of
    :func:`controllers.compensation.plants.joint_from_identified` (k, Ta, Tb or wn, zeta, and a
    label).

    Follows the thesis's route to eqs 5.2-9..11: the time constants T3, T4 from the
    identification (``identification.workflow.identify_joint``: PRBS experiment, RLS,
    output-error refinement, ZOH conversion, §4.7), the zeros neglected (§5.1), and the
    velocity constant from the saturated-ramp step test (§5.2, Table 5.2-2), which that
    workflow measures on the twin beside the identification.  Without a step-test value the
    identified gain divided by the identification gain is used.  ``samples`` shortens the
    PRBS experiment (default: the thesis's settings).  When the two identified poles are a
    complex pair, the plant is returned in the form k/(s(s²/wn² + 2 zeta s/wn + 1)).
    Raises ``ImportError`` if the identification helper's module is absent.
    """
    _check_joint(joint)
    from identification import workflow

    tw = _make_twin(twin)
    settings = None
    if samples is not None:
        from identification.experiment import thesis_settings

        settings = thesis_settings(joint, samples=int(samples))

    def prog(done: float, total: float) -> None:
        if progress is not None and total > 0:
            progress(done / total)

    res = workflow.identify_joint(tw, joint, settings=settings, progress=prog)
    return plant_fields(res)


def plant_fields(res: Any) -> dict[str, Any]:
    """The :func:`controllers.compensation.plants.joint_from_identified` keywords of an
    identification.

    ``res`` is an ``identification.workflow.IdentificationResult``: its thesis-form time
    constants (or ωn, ζ for a complex pair), and the step test's velocity constant when
    the workflow measured one (otherwise the identified gain over the identification gain).
    """
    form = res.form
    if res.step_test_k is not None and res.step_test_k > 0:
        k = float(res.step_test_k)
        label = "identified on the twin (poles §4.7, k from the step test §5.2)"
    else:
        k = float(form.k) / float(res.linearised.identification_gain)
        label = "identified on the twin (§4.7, k / identification gain)"
    if form.T3 is None or form.T4 is None:
        return {"k": k, "wn_rad_s": float(form.wn), "zeta": float(form.zeta), "source": label}
    ta, tb = sorted((float(form.T3), float(form.T4)))
    return {"k": k, "ta_s": ta, "tb_s": tb, "source": label}

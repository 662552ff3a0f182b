"""The demo's design stage: a compensator for each DC joint and its steps (§5.5).

For each DC joint, from the plant (identified in the demo's identification stage, on a
separate twin, or the thesis's) through the thesis's network (Table 5.5-4) to its +5 V
step on the model and on the demo's twin through ``Twin.host``
(:func:`controllers.compensation.design.design`), logged by
:func:`tasrobot.recordings.log_design`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

from thesis import DC_JOINTS

__all__ = ["design_joints", "plant_for"]


def plant_for(
    name: str,
    identified: Mapping[str, Any] | None,
    identify: bool,
    samples: int | None,
) -> tuple[Any, str]:
    """The plant the demo designs ``name``'s compensator for, and where it came from.

    Parameters
    ----------
    name
        The DC joint.
    identified
        Joints mapped to ``identification.workflow.IdentificationResult`` made earlier
        (the demo's identification stage); a joint found there uses it directly.
    identify
        Otherwise, identify the joint on a separate twin (``identification.workflow``).
    samples
        PRBS samples of that identification (``None``: the thesis's experiment).

    Returns
    -------
    plant, note
        The :class:`controllers.compensation.plants.JointData` and its source: the
        identified model's, or ``thesis`` with the reason when the identification was
        unusable or failed (the demo goes on with the thesis's plant and says why).
    """
    from controllers.compensation.design import identified_joint
    from controllers.compensation.plants import joint_from_identified, thesis_joint
    from controllers.compensation.steps_on_twin import plant_fields

    if identified is not None and name in identified:
        try:
            jd = joint_from_identified(name, **plant_fields(identified[name]))
        except ValueError as exc:
            return thesis_joint(name), f"thesis (the identified model is unusable: {exc})"
        return jd, jd.source
    if identify:
        try:
            jd = identified_joint(name, samples=samples)
        except (ImportError, ValueError, RuntimeError) as exc:
            return thesis_joint(name), f"thesis (identification failed: {exc})"
        return jd, jd.source
    return thesis_joint(name), "thesis"


def design_joints(
    twin: Any,
    recording: Any = None,
    *,
    duration_s: float = 6.0,
    identify: bool = True,
    identification_samples: int | None = 600,
    identified: Mapping[str, Any] | None = None,
    progress: Callable[[float], None] | None = None,
) -> dict[str, Any]:
    """The design stage of ``tasrobot demo``: a compensator per DC joint and its steps.

    Parameters
    ----------
    twin
        The twin the +5 V steps run on (through ``Twin.host``).
    recording
        A :class:`viz.recording.Recording` receiving each joint's steps (°, s) and the
        arm's motion (:func:`tasrobot.recordings.log_design`); ``None``: none.
    duration_s
        Length of each step (s).
    identify, identification_samples, identified
        Where each plant comes from (:func:`plant_for`).
    progress
        Called with the fraction of the joints done.

    Returns
    -------
    dict
        Per joint, JSON-ready: the plant and its source, the gain, the network (s), the
        exact margins (°, dB) and the model's and the twin's step characteristics.
    """
    from controllers.compensation.design import design
    from tasrobot.recordings import log_design

    summary: dict[str, Any] = {}
    for i, name in enumerate(DC_JOINTS):
        jd, note = plant_for(name, identified, identify, identification_samples)
        res = design(name, joint_data=jd, run_twin=True, twin=twin, duration_s=duration_s)
        summary[name] = _joint_summary(jd, note, res)
        if recording is not None:
            log_design(recording, res, twin)
        if progress is not None:
            progress((i + 1) / len(DC_JOINTS))
    return summary


def _joint_summary(jd: Any, note: str, res: Any) -> dict[str, Any]:
    """One joint's line of the stage's summary (JSON-ready; an infinite time is None)."""
    return {
        "plant_source": note,
        "plant": {
            "k": jd.k,
            "ta_s": jd.ta_s if math.isfinite(jd.ta_s) else None,
            "tb_s": jd.tb_s if math.isfinite(jd.tb_s) else None,
            "wn_rad_s": jd.wn_rad_s,
            "zeta": jd.zeta,
        },
        "gain": res.gain,
        "lag": {"T1": res.t1_s, "T2": res.t2_s},
        "phase_margin_deg": res.exact.phase_margin_deg,
        "gain_margin_db": res.exact.gain_margin_db,
        "model_step": res.model_step.to_dict(),
        "twin_step": None if res.twin_step is None else res.twin_step.to_dict(),
    }

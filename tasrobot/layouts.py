"""The application's stages as it lays them out in Rerun (:class:`viz.layout.Stage`).

One stage per part of the thesis's work that the jobs record, each owning the entity paths
its library logs:

- :data:`EXERCISE` - the twin driven through ``Twin.host``: servo loops, wrist, gripper,
  latch registers (§5.5, §2.1);
- :data:`IDENTIFICATION` - per joint, the fit on top, the six RLS parameter histories and
  log10 of P's diagonal below, the residual correlations with their bounds when logged,
  and the joint's arm in the §4.5 fixture over the PRBS drive (Figs 4.7-1, 4.7-2);
- :data:`DESIGN` - each joint's +5 V step of the model and the twin (§5.5);
- :data:`REPLAY` - planned against executed motion, the wrist and gripper, the goal
  points and the gripper's paths in 3D (§7.2, Fig. 8-1);
- :data:`STEP` - the step test and the twin's trace (§5.5, Table 5.5-6);
- :data:`CONTROL` - the §8.2b laws' steps side by side, per joint: the pot and the drive
  under each law (``tasrobot control ... --rrd``; not one of the demo's tabs).

:data:`STAGES` declares them all, in the order of the demo's tabs, to every recording
the application makes (:func:`new_recording`).
"""

from __future__ import annotations

from collections.abc import Sequence

from controllers.digital.law import LAW_NAMES
from thesis import DC_JOINTS
from viz.layout import (
    JOINT_COLOURS,
    ROLE_COLOURS,
    Logged,
    Panel,
    Stage,
    arm_view,
    expand_panels,
    grid,
    joints_in,
    place_panels,
    sections_view,
    side_by_side,
    stacked,
    tabs,
    time_series_view,
)

__all__ = [
    "DESIGN",
    "EXERCISE",
    "IDENTIFICATION",
    "PARAMETERS",
    "LAW_COLOURS",
    "PARAMETER_COLOURS",
    "REPLAY",
    "STAGES",
    "STEP",
    "CONTROL",
    "new_recording",
]

#: The six RLS parameters of the §4.7 model, in the order the workflow logs them.
PARAMETERS = ("B1", "B2", "B3", "A1", "A2", "A3")
#: Colours of the six RLS parameters, the same in their histories and in P's diagonal:
#: six distinct hues of `viz.layout`'s palette (four roles', two joints').
PARAMETER_COLOURS: dict[str, tuple[int, int, int]] = dict(
    zip(
        PARAMETERS,
        [ROLE_COLOURS[r] for r in ("planned", "executed", "model", "drive")]
        + [JOINT_COLOURS["shoulder"], JOINT_COLOURS["body"]],
        strict=True,
    )
)


def _joints_stage(name: str, panels: tuple[Panel, ...], **options) -> Stage:
    """A stage of the DC joints (``{j}``) that owns the entity paths under its own name.

    Parameters
    ----------
    name
        The tab's name and the stage's one top-level entity path.
    panels
        Its plots (:class:`viz.layout.Stage`'s ``panels``).
    **options
        Any other :class:`viz.layout.Stage` field.

    Returns
    -------
    viz.layout.Stage
        The stage.
    """
    return Stage(name=name, prefixes=(name,), joints=DC_JOINTS, panels=panels, **options)


EXERCISE = _joints_stage(
    "exercise",
    (
        Panel(
            "servo loops",
            "{j}: reference and pot (V)",
            ("exercise/{j}/reference_v", "exercise/{j}/pot_v"),
        ),
        Panel("servo loops", "armature drive (V)", ("exercise/*/armature_v",), by_joint=True),
        Panel("wrist and gripper", "joint angles (°)", ("exercise/joints/*_deg",), by_joint=True),
        Panel("wrist and gripper", "wrist counters (counts)", ("exercise/wrist/*",), by_joint=True),
        Panel("wrist and gripper", "gripper pot (V)", ("exercise/gripper/pot_v",)),
        Panel("wrist and gripper", "string tension (N)", ("exercise/string_tension_n",)),
        Panel("latch registers", "latch registers (code)", ("exercise/register_*",)),
    ),
)

_IDENTIFICATION_PANELS = (
    Panel(
        "{j}",
        "{j}: pot, measured and model (V)",
        (
            "identification/{j}/measured_v",
            "identification/{j}/modelled_v",
            "identification/{j}/modelled_rls_v",
        ),
    ),
    Panel(
        "{j}",
        "{j}: output and equation errors (V)",
        ("identification/{j}/output_error_v", "identification/{j}/equation_error_v"),
    ),
    Panel(
        "{j}",
        "{j}: PRBS drive, first 10 s (V)",
        ("identification/{j}/excitation_v",),
        window_s=10.0,
    ),
    Panel("{j}", "{j}: log10 P diagonal (–)", ("identification/{j}/p_diag/*",)),
    Panel(
        "{j}",
        "{j}: resid. autocorr. (–)",
        (
            "identification/{j}/residuals/autocorrelation",
            "identification/{j}/residuals/autocorrelation_bound",
        ),
    ),
    Panel(
        "{j}",
        "{j}: input–resid. corr. (–)",
        (
            "identification/{j}/residuals/cross_correlation",
            "identification/{j}/residuals/cross_correlation_bound",
        ),
    ),
)


def _identification_tab(j: str, paths: Sequence[str], logged: Logged):
    """One joint: fit on top, the six parameter histories and log10 P below (Fig. 4.7-1);
    when the recording holds the joint's arm in the §4.5 fixture, the arm over the PRBS
    drive on the left."""
    mine = [p for p in paths if p.startswith(f"identification/{j}/")]
    theta = [f"identification/{j}/theta/{n}" for n in PARAMETERS]
    theta = [p for p in theta if p in logged.series]
    params = [
        time_series_view(f"θ {p.rsplit('/', 1)[-1]} (–)", [p], logged, settled=True) for p in theta
    ]
    panels = expand_panels(_IDENTIFICATION_PANELS, j=[j])
    sections = place_panels(panels, [p for p in mine if p not in theta], logged)
    views = [v for vs in sections.values() for v in vs]
    fit, rest = views[:2], views[2:]
    arm = f"identification/{j}/arm"
    drive = [v for v in rest if v.name.startswith(f"{j}: PRBS")]
    if arm in logged.arms:  # the arm as the PRBS drives it, over the drive (§4.5)
        rest = [v for v in rest if v not in drive]
    rows = [side_by_side(*fit)] if fit else []
    if params:
        rows.append(grid(params, name="parameters", columns=3))
    if rest:
        rows.append(side_by_side(*rest))
    if arm not in logged.arms:
        return stacked(*rows, name=j)
    view = arm_view(f"arm ({j} in the §4.5 fixture)", [arm], [], logged)
    left = stacked(view, *drive, shares=[2.0, 1.0][: 1 + len(drive)])
    return side_by_side(left, stacked(*rows), shares=[1.0, 2.0], name=j)


def _identification_layout(paths: Sequence[str], logged: Logged):
    """A sub-tab per identified joint (:func:`_identification_tab`), the rest after."""
    parts = [_identification_tab(j, paths, logged) for j in joints_in(paths, "identification/")]
    leftovers = [p for p in paths if p.count("/") < 2 or p.split("/")[1] not in JOINT_COLOURS]
    if leftovers:
        parts.append(sections_view(place_panels([], leftovers, logged)))
    if len(parts) == 1:
        return parts[0]
    return tabs(*parts)


IDENTIFICATION = Stage(
    name="identification",
    prefixes=("identification",),
    layout=_identification_layout,
    arms_in_layout=True,  # each joint's arm stands in its own sub-tab
    # RLS parameters, log10 of P's diagonal, correlations: dimensionless
    units={"/theta/": "–", "/p_diag/": "–", "/residuals/": "–"},
    colours={"/theta/": PARAMETER_COLOURS, "/p_diag/": PARAMETER_COLOURS},
    names={
        "*/modelled_v": "model",
        "*/modelled_rls_v": "model, RLS",
        "*/equation_error_v": "equation error (RLS)",
        "*/autocorrelation_bound": "bound",
        "*/cross_correlation_bound": "bound",
        "*/cross_correlation": "cross-correlation",
    },
)

DESIGN = _joints_stage(
    "design",
    (
        Panel(
            "steps",
            "{j}: +5 V step, model and twin (°)",
            ("design/{j}/reference_deg", "design/{j}/model_deg", "design/{j}/twin_deg"),
        ),
    ),
    columns=1,
)

REPLAY = Stage(
    name="replay",
    prefixes=("joints", "wrist", "gripper", "goals", "replay"),
    joints=DC_JOINTS,
    panels=(
        Panel(
            "motion",
            "{j} angle (°)",
            ("joints/{j}/planned_deg", "joints/{j}/executed_deg", "joints/{j}/goal_deg"),
        ),
        Panel("motion", "tracking error (°)", ("joints/*/tracking_error_deg",), by_joint=True),
        Panel("wrist and gripper", "wrist registers (counts)", ("wrist/*",), by_joint=True),
        Panel("wrist and gripper", "gripper pot (V)", ("gripper/pot_v",)),
        Panel("wrist and gripper", "string tension (N)", ("gripper/string_tension_n",)),
    ),
    names={"*/goal_deg": "taught goal"},
    event_titles={"goals": "goal points", "cycles": "cycles (click one to go there)"},
)


def _step_panels(paths: Sequence[str]) -> list[Panel]:
    """The stepped joint's reference, pot and drive first; the trace's other columns after."""
    panels = []
    for j in joints_in(paths, "step/") or list(DC_JOINTS):
        patterns = (f"twin/{j}/reference_v", f"twin/{j}/pot_v", f"step/{j}/pot_v")
        panels.append(Panel("step", f"{j}: reference and pot (V)", patterns))
        panels.append(Panel("step", f"{j}: armature drive (V)", (f"twin/{j}/armature_v",)))
    panels += [
        Panel("other channels", "DC joints: pot (V)", ("twin/*/pot_v",), by_joint=True),
        Panel("other channels", "references (V)", ("twin/*/reference_v",), by_joint=True),
        Panel("other channels", "armature drive (V)", ("twin/*/armature_v",), by_joint=True),
        Panel("other channels", "wrist counters (counts)", ("twin/wrist/*",), by_joint=True),
        Panel("other channels", "string tension (N)", ("twin/string_tension_n",)),
        Panel("latch registers", "latch registers (code)", ("twin/register_*",)),
    ]
    return panels


def _step_layout(paths: Sequence[str], logged: Logged):
    return sections_view(place_panels(_step_panels(paths), paths, logged))


STEP = Stage(
    name="step",
    prefixes=("step", "twin", "arm"),
    layout=_step_layout,
    names={"step/*": "pot, ADC samples"},
)

#: Each §8.2b law's colour in the control views (Okabe-Ito's palette; the lag networks,
#: the reference row, in greys).
LAW_COLOURS = dict(
    zip(
        LAW_NAMES,
        (
            (230, 230, 230),
            (150, 150, 150),
            (230, 159, 0),
            (86, 180, 233),
            (0, 158, 115),
            (240, 228, 66),
            (204, 121, 167),
        ),
        strict=True,
    )
)

CONTROL = _joints_stage(
    "control",
    (
        Panel("steps", "{j}: pot under each law (V)", ("control/{j}/*/pot_v",)),
        Panel("steps", "{j}: armature drive under each law (V)", ("control/{j}/*/armature_v",)),
    ),
    colours={f"/{law}/": {"pot_v": c, "armature_v": c} for law, c in LAW_COLOURS.items()},
    names={f"control/*/{law}/*": law for law in LAW_NAMES},
)

#: Every stage the application records, in the order of the demo's tabs.
STAGES = (EXERCISE, IDENTIFICATION, DESIGN, REPLAY, STEP)


def new_recording(
    app_id: str = "tasrobot", recording_id: str | None = None, stages: Sequence = STAGES
):
    """A :class:`viz.recording.Recording` with the application's stages declared.

    Parameters
    ----------
    app_id, recording_id
        As :class:`viz.recording.Recording`.
    stages
        The stages it lays out: the demo's `STAGES` (the default), or ``(CONTROL,)`` for
        the digital laws' runs.

    Returns
    -------
    viz.recording.Recording
    """
    from viz.recording import Recording

    return Recording(app_id=app_id, recording_id=recording_id, stages=stages)

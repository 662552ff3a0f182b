"""Layouts of the Rerun views: roles, colours, units and one blueprint per job.

:mod:`viz.recording` buffers what a job logs; this module turns the logged entity paths into
the viewer's layout, so a recording always opens on views built from what it holds:

- a **stage** per top-level prefix: ``exercise/``, ``identification/``, ``design/``, the
  replay (``joints/``, ``wrist/``, ``gripper/``, ``goals/``, ``replay/``) and the step test
  (``step/``, ``twin/``); a recording with several stages (``tasrobot demo``) opens as one
  tab per stage, a single-job recording on its stage's layout alone;
- each stage shows its own 3D arm (with the replay's goal points and gripper paths) beside
  a few plots (the identification stage one arm per joint, in its sub-tab); every plot
  has its unit in the title and its time axis on its own samples;
- one colour per **role**, the same in every view: reference (grey), planned (sky blue),
  executed / measured / twin (orange), model (green), error (red), drive (yellow);
- legends only where a plot holds more than one series, in the top-right corner of a band
  of head-room kept free of data.

The identification stage is laid out as the thesis's Figs 4.7-1 and 4.7-2 (§4.7): pot
output measured against the model's, each RLS parameter's history on its own scale, log10
of P's diagonal, and the residual correlations with their bounds when they were logged.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from fnmatch import fnmatchcase

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from rerun.encodings import TimeRange

from thesis import DC_JOINTS

__all__ = [
    "ArmExtent",
    "Logged",
    "ROLE_COLOURS",
    "SeriesSpan",
    "blueprint_for",
    "colour_for",
    "series_label",
    "stage_of",
    "unit_of",
]

#: One colour per role, the same in every view (Okabe-Ito hues, lifted for a dark
#: background so that colour-blind readers can tell them apart).
ROLE_COLOURS: dict[str, tuple[int, int, int]] = {
    "reference": (190, 190, 190),
    "planned": (86, 180, 233),
    "executed": (230, 159, 0),
    "model": (0, 200, 140),
    "model_alt": (160, 235, 205),
    "error": (235, 70, 70),
    "error_alt": (255, 175, 175),
    "drive": (240, 228, 66),
    "bound": (150, 150, 150),
}
#: Colours of views whose series all share one role and differ by joint.
JOINT_COLOURS: dict[str, tuple[int, int, int]] = {
    "body": (255, 255, 255),
    "shoulder": (204, 121, 167),
    "elbow": (170, 220, 90),
    "pitch": (150, 130, 255),
    "roll": (255, 200, 140),
    "gripper": (120, 220, 230),
}
#: Colours of the six RLS parameters, the same in their histories and in P's diagonal.
PARAMETER_COLOURS: dict[str, tuple[int, int, int]] = {
    "B1": (86, 180, 233),
    "B2": (230, 159, 0),
    "B3": (0, 200, 140),
    "A1": (240, 228, 66),
    "A2": (204, 121, 167),
    "A3": (255, 255, 255),
}
_OTHER = [(86, 180, 233), (230, 159, 0), (204, 121, 167), (0, 200, 140), (240, 228, 66)]

PARAMETERS = ("B1", "B2", "B3", "A1", "A2", "A3")

_STAGE_OF_PREFIX = {
    "exercise": "exercise",
    "identification": "identification",
    "design": "design",
    "joints": "replay",
    "wrist": "replay",
    "gripper": "replay",
    "goals": "replay",
    "replay": "replay",
    "step": "step",
    "twin": "step",
    "arm": "step",
}
#: Tab order and tab names of a recording with several stages.
STAGE_ORDER = ("exercise", "identification", "design", "replay", "step", "other")
_UNIT_RE = re.compile(r"\((°|°/s|V|s|N|counts|code|%|–|rad)\)")


# --------------------------------------------------------------------------- records
@dataclass
class SeriesSpan:
    """What the layout needs of one logged scalar series: its time and value ranges."""

    t_lo: float = math.inf
    t_hi: float = -math.inf
    v_lo: float = math.inf
    v_hi: float = -math.inf
    #: The range of the last 90 % of the samples: where a converging history settles.
    late_lo: float = math.inf
    late_hi: float = -math.inf

    def extend(self, t: np.ndarray, v: np.ndarray) -> None:
        """Widen the ranges by samples ``t`` (s) and values ``v`` (NaN ignored)."""
        if t.size:
            self.t_lo = min(self.t_lo, float(t.min()))
            self.t_hi = max(self.t_hi, float(t.max()))
        finite = v[np.isfinite(v)]
        if finite.size:
            self.v_lo = min(self.v_lo, float(finite.min()))
            self.v_hi = max(self.v_hi, float(finite.max()))
            late = finite[finite.size // 10 :]
            self.late_lo = min(self.late_lo, float(late.min()))
            self.late_hi = max(self.late_hi, float(late.max()))


@dataclass
class ArmExtent:
    """The box (m) that a logged arm's bodies swept, for a camera that frames them all."""

    lo: np.ndarray = field(default_factory=lambda: np.full(3, np.inf))
    hi: np.ndarray = field(default_factory=lambda: np.full(3, -np.inf))

    def extend(self, points: np.ndarray) -> None:
        """Widen the box by ``(..., 3)`` points."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        p = p[np.all(np.isfinite(p), axis=1)]
        if p.size:
            self.lo = np.minimum(self.lo, p.min(axis=0))
            self.hi = np.maximum(self.hi, p.max(axis=0))


@dataclass
class Logged:
    """Everything a recording logged, as the layout sees it."""

    series: dict[str, SeriesSpan] = field(default_factory=dict)
    events: list[str] = field(default_factory=list)
    documents: list[str] = field(default_factory=list)
    arms: dict[str, ArmExtent] = field(default_factory=dict)
    scenes: list[str] = field(default_factory=list)  # 3D extras (paths, goal points)
    points: set[str] = field(default_factory=set)  # series drawn as markers


# --------------------------------------------------------------------------- roles, units
def stage_of(path: str) -> str:
    """The stage a logged entity path belongs to (``exercise``, ``replay``, ...)."""
    return _STAGE_OF_PREFIX.get(path.strip("/").split("/", 1)[0], "other")


def unit_of(path: str) -> str | None:
    """The unit of the series at ``path``, from its name (``None`` when unknown)."""
    p = path.strip("/")
    leaf = p.rsplit("/", 1)[-1].lower()
    if "/theta/" in p or "/p_diag/" in p or "/residuals/" in p:
        return "–"  # RLS parameters, log10 of P's diagonal, correlations: dimensionless
    if leaf.startswith("register"):
        return "code"
    if leaf.endswith("_counter") or leaf.endswith("_register"):
        return "counts"
    for suffix, unit in (
        ("_deg_s", "°/s"),
        ("_deg", "°"),
        ("_rad", "rad"),
        ("_v", "V"),
        ("_s", "s"),
        ("_n", "N"),
        ("_pct", "%"),
    ):
        if leaf.endswith(suffix):
            return unit
    return None


def has_unit(text: str) -> bool:
    """Whether a title or series name carries a unit in parentheses."""
    return bool(_UNIT_RE.search(text))


def series_label(path: str, name: str | None) -> str:
    """The legend name of a series: the caller's name (or the leaf), with its unit."""
    if not name:
        return short_name(path)
    label = name
    unit = unit_of(path)
    if unit is not None and not has_unit(label):
        label = f"{label} ({unit})"
    return label


def role_of(path: str) -> str | None:
    """The role of a series (reference, planned, executed, model, error, drive, bound)."""
    leaf = path.strip("/").rsplit("/", 1)[-1].lower()
    if leaf.endswith("_bound"):
        return "bound"
    if "equation_error" in leaf:
        return "error_alt"
    if "error" in leaf:
        return "error"
    if "modelled_rls" in leaf:
        return "model_alt"
    for word, role in (
        ("reference", "reference"),
        ("goal", "reference"),
        ("planned", "planned"),
        ("executed", "executed"),
        ("measured", "executed"),
        ("twin", "executed"),
        ("model", "model"),
        ("excitation", "drive"),
        ("armature", "drive"),
    ):
        if word in leaf:
            return role
    if leaf == "pot_v":  # the pot is the measured output
        return "executed"
    return None


def colour_for(path: str) -> tuple[int, int, int] | None:
    """The role colour of the series at ``path`` (``None``: the view picks one)."""
    p = path.strip("/")
    if "/theta/" in p or "/p_diag/" in p:
        return PARAMETER_COLOURS.get(p.rsplit("/", 1)[-1])
    role = role_of(path)
    return ROLE_COLOURS[role] if role is not None else None


# --------------------------------------------------------------------------- views
def _joint_of(path: str) -> str | None:
    parts = path.strip("/").split("/")
    for name in JOINT_COLOURS:
        if name in parts or any(part.startswith(f"{name}_") for part in parts[-1:]):
            return name
    return None


def _time_axis(spans: Sequence[SeriesSpan], window_s: float | None = None):
    lo = min((s.t_lo for s in spans), default=math.inf)
    hi = max((s.t_hi for s in spans), default=-math.inf)
    if window_s is not None:
        hi = min(hi, lo + window_s)
    if not hi > lo:
        return None
    start = rr.TimeRangeBoundary.absolute(seconds=lo)
    end = rr.TimeRangeBoundary.absolute(seconds=hi)
    return rrb.archetypes.TimeAxis(view_range=TimeRange(start=start, end=end))


def _value_axis(spans: Sequence[SeriesSpan], legend_rows: int, settled: bool = False):
    """A y-range with a band of head-room above the data for the legend (none: auto).

    ``settled``: the range of the last 90 % of the samples, widened so that the start of a
    converging history shows how far it came (a parameter history, Fig. 4.7-1).
    """
    if settled:
        lo = min((s.late_lo for s in spans), default=math.inf)
        hi = max((s.late_hi for s in spans), default=-math.inf)
        pad = max(hi - lo, 0.02 * max(abs(lo), abs(hi), 1e-12))
        lo, hi = lo - 2.0 * pad, hi + 2.0 * pad
    else:
        lo = min((s.v_lo for s in spans), default=math.inf)
        hi = max((s.v_hi for s in spans), default=-math.inf)
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return None
    span = hi - lo if hi > lo else max(abs(hi), 1.0)
    top = hi + span * (0.06 + (0.16 * legend_rows if legend_rows else 0.0))
    return rrb.ScalarAxis(range=(lo - 0.06 * span, top), zoom_lock=False)


_SHORT = {
    "modelled": "model",
    "modelled rls": "model, RLS",
    "goal": "taught goal",
    "equation error": "equation error (RLS)",
    "autocorrelation bound": "bound",
    "cross correlation bound": "bound",
    "cross correlation": "cross-correlation",
}
_UNIT_SUFFIX = re.compile(r"_(deg_s|deg|rad|v|s|n|pct)$")


def short_name(path: str, by_joint: bool = False) -> str:
    """A series' name inside its view, where the title already says what is plotted."""
    p = path.strip("/")
    unit = unit_of(p)
    if by_joint and _joint_of(p):
        name = _joint_of(p)
    elif p.startswith("step/"):
        name = "pot, ADC samples"
    else:
        leaf = _UNIT_SUFFIX.sub("", p.rsplit("/", 1)[-1]).replace("_", " ")
        name = _SHORT.get(leaf, leaf)
    return f"{name} ({unit})" if unit else name


def _overrides(paths: Sequence[str], by_joint: bool, logged: Logged) -> dict:
    """Per-series names (and, by joint, colours) inside one view."""
    out = {}
    for i, p in enumerate(paths):
        kw: dict = {"names": [short_name(p, by_joint)]}
        if by_joint:
            joint = _joint_of(p)
            kw["colors"] = [JOINT_COLOURS[joint] if joint else _OTHER[i % len(_OTHER)]]
        if p in logged.points:
            out[f"/{p}"] = rr.SeriesPoints.from_fields(**kw)
        else:
            # where samples outnumber pixels keep each column's min and max, so a PRBS or a
            # switching drive stays a full-height band and no error peak is averaged away
            out[f"/{p}"] = rr.SeriesLines.from_fields(aggregation_policy="MinMax", **kw)
    return out


def time_series_view(
    title: str,
    paths: Sequence[str],
    logged: Logged,
    by_joint: bool = False,
    settled: bool = False,
    window_s: float | None = None,
):
    """One plot: ``paths`` under ``title`` (which names the unit), own time and value axes.

    ``window_s``: show only the first seconds of the samples (a PRBS that flips faster than
    the screen's pixels).
    """
    spans = [logged.series[p] for p in paths]
    rows = len(paths) if len(paths) > 1 else 0
    kw = {}
    y = _value_axis(spans, rows, settled)
    if y is not None:
        kw["axis_y"] = y
    x = _time_axis(spans, window_s)
    if x is not None:
        kw["axis_x"] = x
    return rrb.TimeSeriesView(
        name=title,
        origin="/",
        contents=[f"/{p}" for p in paths],
        plot_legend=rrb.PlotLegend(corner="RightTop", visible=rows > 0),
        overrides=_overrides(paths, by_joint, logged),
        **kw,
    )


@dataclass(frozen=True)
class Panel:
    """A plot in a stage's layout: a title (with its unit) and the paths it shows."""

    section: str
    title: str
    patterns: tuple[str, ...]
    by_joint: bool = False
    window_s: float | None = None


def _expand(panels: Iterable[Panel], **names: Sequence[str]) -> list[Panel]:
    """Panels whose title or patterns name ``{j}`` (joint) or ``{p}`` (parameter), one each."""
    out = []
    for panel in panels:
        key = next((k for k in names if "{" + k + "}" in panel.title), None)
        if key is None:
            out.append(panel)
            continue
        for value in names[key]:
            sub = {key: value}
            out.append(
                Panel(
                    panel.section.format(**sub),
                    panel.title.format(**sub),
                    tuple(p.format(**sub) for p in panel.patterns),
                    panel.by_joint,
                    panel.window_s,
                )
            )
    return out


def _place(panels: Sequence[Panel], paths: Sequence[str], logged: Logged) -> dict[str, list]:
    """Views per section: each path in the first panel matching it, the rest by group."""
    taken: set[str] = set()
    sections: dict[str, list] = {}
    for panel in panels:
        mine = [
            p
            for pattern in panel.patterns
            for p in paths
            if fnmatchcase(p, pattern) and p not in taken
        ]
        mine = list(dict.fromkeys(mine))
        if mine:
            taken.update(mine)
            view = time_series_view(
                panel.title, mine, logged, panel.by_joint, window_s=panel.window_s
            )
            sections.setdefault(panel.section, []).append(view)
    rest: dict[str, list[str]] = {}
    for p in paths:
        if p not in taken:
            rest.setdefault(p.rsplit("/", 1)[0] if "/" in p else p, []).append(p)
    for group, ps in rest.items():
        units = sorted({unit_of(p) or "?" for p in ps})
        title = f"{group} ({', '.join(units)})"
        sections.setdefault("more", []).append(time_series_view(title, ps, logged))
    return sections


def _grid(views: Sequence, name: str | None = None, columns: int | None = None):
    cols = columns or (1 if len(views) <= 2 else 2 if len(views) <= 6 else 3)
    return rrb.Grid(*views, grid_columns=cols, name=name)


def _right(sections: Mapping[str, list], columns: int | None = None):
    """One grid, or tabs of grids when a stage has several sections."""
    if len(sections) == 1:
        return _grid(next(iter(sections.values())), columns=columns)
    return rrb.Tabs(*[_grid(v, name=k, columns=columns) for k, v in sections.items()])


def _camera(extent: ArmExtent | None):
    """An eye that frames everything the arm swept, from the front-right and above."""
    if extent is None or not np.all(np.isfinite(extent.lo)):
        return None
    lo = np.minimum(extent.lo, [0.0, 0.0, 0.0]) - 0.08  # bodies' origins: pad for the geoms
    hi = extent.hi + 0.08
    centre = (lo + hi) / 2.0
    size = float(max(np.max(hi - lo), 0.3))
    eye = centre + size * np.array([0.7, -0.95, 0.55])
    return rrb.EyeControls3D(
        kind="Orbital", position=eye.tolist(), look_target=centre.tolist(), eye_up=[0, 0, 1]
    )


def _left(stage: str, logged: Logged):
    """The stage's 3D view (its arm, paths and goal points) over its event logs."""
    roots = [a for a in logged.arms if stage_of(a) == stage or (stage == "step" and a == "arm")]
    if stage == "identification":  # each joint's arm stands in its own sub-tab
        roots = []
    scenes = [s for s in logged.scenes if stage_of(s) == stage]
    parts: list = []
    if roots or scenes:
        parts.append(_arm_view("Tasrobot0 (3D)", roots, scenes, logged))
    docs = [d for d in logged.documents if stage_of(d) == stage]
    notes: list = [rrb.TextDocumentView(origin=f"/{d}", name=d.rsplit("/", 1)[0]) for d in docs]
    events = [e for e in logged.events if stage_of(e) == stage]
    notes += [rrb.TextLogView(origin=f"/{e}", name=_events_title(e)) for e in events]
    if len(notes) > 1:  # the logs share one corner; the 3D view keeps the space
        notes = [rrb.Tabs(*notes)]
    parts += notes
    if not parts:
        return None
    shares = [2.0 if isinstance(p, rrb.Spatial3DView) else 1.0 for p in parts]
    return rrb.Vertical(*parts, row_shares=shares) if len(parts) > 1 else parts[0]


def _arm_view(name: str, roots: Sequence[str], scenes: Sequence[str], logged: Logged):
    """A 3D view of the arms at ``roots`` and the 3D extras at ``scenes``, framed."""
    contents = [f"/{r}/**" for r in roots] + [f"/{s}/**" for s in scenes]
    kw = {}
    cam = _camera(logged.arms.get(roots[0])) if roots else None
    if cam is not None:
        kw["eye_controls"] = cam
    return rrb.Spatial3DView(name=name, origin="/", contents=contents, **kw)


def _events_title(path: str) -> str:
    group = path.strip("/").rsplit("/", 1)[0].rsplit("/", 1)[-1]
    return {"goals": "goal points", "cycles": "cycles (click one to go there)"}.get(
        group, f"{group} events"
    )


# --------------------------------------------------------------------------- stages
_EXERCISE = [
    Panel("servo loops", "{j}: reference and pot (V)", ("exercise/{j}/reference_v",
          "exercise/{j}/pot_v")),
    Panel("servo loops", "armature drive (V)", ("exercise/*/armature_v",), by_joint=True),
    Panel("wrist and gripper", "joint angles (°)", ("exercise/joints/*_deg",), by_joint=True),
    Panel("wrist and gripper", "wrist counters (counts)", ("exercise/wrist/*",), by_joint=True),
    Panel("wrist and gripper", "gripper pot (V)", ("exercise/gripper/pot_v",)),
    Panel("wrist and gripper", "string tension (N)", ("exercise/string_tension_n",)),
    Panel("latch registers", "latch registers (code)", ("exercise/register_*",)),
]  # fmt: skip
_IDENTIFICATION = [
    Panel("{j}", "{j}: pot, measured and model (V)", ("identification/{j}/measured_v",
          "identification/{j}/modelled_v", "identification/{j}/modelled_rls_v")),
    Panel("{j}", "{j}: output and equation errors (V)", ("identification/{j}/output_error_v",
          "identification/{j}/equation_error_v")),
    Panel("{j}", "{j}: PRBS drive, first 10 s (V)", ("identification/{j}/excitation_v",),
          window_s=10.0),
    Panel("{j}", "{j}: log10 P diagonal (–)", ("identification/{j}/p_diag/*",)),
    Panel("{j}", "{j}: resid. autocorr. (–)", (
          "identification/{j}/residuals/autocorrelation",
          "identification/{j}/residuals/autocorrelation_bound")),
    Panel("{j}", "{j}: input–resid. corr. (–)", (
          "identification/{j}/residuals/cross_correlation",
          "identification/{j}/residuals/cross_correlation_bound")),
]  # fmt: skip
_DESIGN = [
    Panel("steps", "{j}: +5 V step, model and twin (°)", ("design/{j}/reference_deg",
          "design/{j}/model_deg", "design/{j}/twin_deg")),
]  # fmt: skip
_REPLAY = [
    Panel("motion", "{j} angle (°)", ("joints/{j}/planned_deg",
          "joints/{j}/executed_deg", "joints/{j}/goal_deg")),
    Panel("motion", "tracking error (°)", ("joints/*/tracking_error_deg",), by_joint=True),
    Panel("wrist and gripper", "wrist registers (counts)", ("wrist/*",), by_joint=True),
    Panel("wrist and gripper", "gripper pot (V)", ("gripper/pot_v",)),
    Panel("wrist and gripper", "string tension (N)", ("gripper/string_tension_n",)),
]  # fmt: skip


def _joints_in(paths: Sequence[str], prefix: str) -> list[str]:
    found = {p.split("/")[1] for p in paths if p.startswith(prefix) and p.count("/") >= 2}
    return [j for j in (*DC_JOINTS, "pitch", "roll", "gripper") if j in found]


def _identification_layout(paths: Sequence[str], logged: Logged):
    """Per joint: fit on top, the six parameter histories and log10 P below (Fig. 4.7-1);
    when the recording holds the joint's arm in the §4.5 fixture, the arm over the PRBS
    drive on the left."""
    tabs = []
    for j in _joints_in(paths, "identification/"):
        mine = [p for p in paths if p.startswith(f"identification/{j}/")]
        theta = [f"identification/{j}/theta/{n}" for n in PARAMETERS]
        theta = [p for p in theta if p in logged.series]
        params = [
            time_series_view(f"θ {p.rsplit('/', 1)[-1]} (–)", [p], logged, settled=True)
            for p in theta
        ]
        sections = _place(_expand(_IDENTIFICATION, j=[j]), [p for p in mine if p not in theta],
                          logged)  # fmt: skip
        views = [v for vs in sections.values() for v in vs]
        fit, rest = views[:2], views[2:]
        arm = f"identification/{j}/arm"
        drive = [v for v in rest if v.name.startswith(f"{j}: PRBS")]
        if arm in logged.arms:  # the arm as the PRBS drives it, over the drive (§4.5)
            rest = [v for v in rest if v not in drive]
        rows = [rrb.Horizontal(*fit)] if fit else []
        if params:
            rows.append(_grid(params, name="parameters", columns=3))
        if rest:
            rows.append(rrb.Horizontal(*rest))
        if arm not in logged.arms:
            tabs.append(rrb.Vertical(*rows, name=j))
            continue
        view = _arm_view(f"arm ({j} in the §4.5 fixture)", [arm], [], logged)
        left = rrb.Vertical(view, *drive, row_shares=[2.0, 1.0][: 1 + len(drive)])
        tabs.append(rrb.Horizontal(left, rrb.Vertical(*rows), column_shares=[1.0, 2.0], name=j))
    leftovers = [p for p in paths if p.count("/") < 2 or p.split("/")[1] not in JOINT_COLOURS]
    if leftovers:
        tabs.append(_right(_place([], leftovers, logged)))
    if len(tabs) == 1:
        return tabs[0]
    return rrb.Tabs(*tabs)


def _stage_right(stage: str, paths: Sequence[str], logged: Logged):
    if stage == "identification":
        return _identification_layout(paths, logged)
    if stage == "exercise":
        return _right(_place(_expand(_EXERCISE, j=DC_JOINTS), paths, logged))
    if stage == "design":
        return _right(_place(_expand(_DESIGN, j=DC_JOINTS), paths, logged), columns=1)
    if stage == "replay":
        return _right(_place(_expand(_REPLAY, j=DC_JOINTS), paths, logged))
    if stage == "step":
        return _right(_place(_step_panels(paths), paths, logged))
    return _right(_place([], paths, logged))


def _step_panels(paths: Sequence[str]) -> list[Panel]:
    """The stepped joint's reference, pot and drive first; the trace's other columns after."""
    stepped = _joints_in(paths, "step/") or list(DC_JOINTS)
    panels = []
    for j in stepped:
        panels.append(
            Panel("step", f"{j}: reference and pot (V)",
                  (f"twin/{j}/reference_v", f"twin/{j}/pot_v", f"step/{j}/pot_v"))
        )  # fmt: skip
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


def stage_view(stage: str, logged: Logged, name: str | None = None):
    """The container of one stage: its 3D arm and logs on the left, its plots on the right."""
    paths = [p for p in logged.series if stage_of(p) == stage]
    left = _left(stage, logged)
    right = _stage_right(stage, paths, logged) if paths else None
    if left is not None and right is not None:
        return rrb.Horizontal(left, right, column_shares=[2.0, 3.0], name=name)
    only = left if left is not None else right
    if only is None:
        return None
    return rrb.Horizontal(only, name=name) if name else only


def blueprint_for(
    logged: Logged, active: str | None = None, play_state: str = "Following"
) -> rrb.Blueprint:
    """The default blueprint: one tab per stage (or the single stage's layout).

    ``active`` names the tab that opens first (the screenshots use it). ``play_state``
    ``"Following"`` opens the time cursor at the end of the recording, where every stage's
    arm stands at its last pose and the replay's executed path is complete.
    """
    present = {stage_of(p) for p in (*logged.series, *logged.events, *logged.arms)}
    present |= {stage_of(p) for p in (*logged.scenes, *logged.documents)}
    stages = [s for s in STAGE_ORDER if s in present]
    panels = [
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline="sim_time", play_state=play_state),
    ]
    if not stages:
        return rrb.Blueprint(rrb.Spatial3DView(origin="/"), *panels)
    if len(stages) == 1:
        root = stage_view(stages[0], logged)
    else:
        tabs = [(s, stage_view(s, logged, name=s)) for s in stages]
        tabs = [(s, t) for s, t in tabs if t is not None]
        names = [s for s, _ in tabs]
        if active is not None and active not in names:
            raise ValueError(f"no tab {active!r}; the tabs are {names}")
        index = names.index(active) if active is not None else None
        root = rrb.Tabs(*[t for _, t in tabs], active_tab=index)
    return rrb.Blueprint(root, *panels)

"""Layouts of the Rerun views: roles, colours, units and one blueprint per recording.

:mod:`viz.recording` buffers what a job logs; this module turns the logged entity paths into
the viewer's layout, so a recording always opens on views built from what it holds:

- a **stage** per part of a job, as its caller declares it (:class:`Stage`: the top-level
  path prefixes it owns, its plots as :class:`Panel`s or a layout of its own, the units,
  colours and legend names of its series); a recording with several stages opens as one
  tab per stage, in the order they were declared, a single-stage recording on its stage's
  layout alone; paths no stage owns fall into ``other``;
- each stage shows its own 3D arm beside its plots; every plot has its unit in the title
  and its time axis on its own samples;
- one colour per **role**, the same in every view: reference (grey), planned (sky blue),
  executed / measured / twin (orange), model (green), error (red), drive (yellow);
- legends only where a plot holds more than one series, in the top-right corner of a band
  of head-room kept free of data.

Nothing here names a job: the application declares its stages (``tasrobot.layouts``).
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from fnmatch import fnmatchcase
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from rerun.encodings import TimeRange

from thesis import DC_JOINTS

__all__ = [
    "ArmExtent",
    "CLASS_COLOURS",
    "JOINT_COLOURS",
    "Logged",
    "Panel",
    "ROLE_COLOURS",
    "SeriesSpan",
    "Stage",
    "arm_view",
    "blueprint_for",
    "colour_for",
    "expand_panels",
    "grid",
    "joints_in",
    "place_panels",
    "sections_view",
    "series_label",
    "short_name",
    "side_by_side",
    "stacked",
    "stage_of",
    "tabs",
    "time_series_view",
    "unit_of",
]

#: The palette, RGB by name in each of its tables (``viz/colours.toml``).
_PALETTE = tomllib.loads(Path(__file__).with_name("colours.toml").read_text(encoding="utf-8"))
#: One colour per role, the same in every view (Okabe-Ito hues, lifted for a dark
#: background so that colour-blind readers can tell them apart).
ROLE_COLOURS: dict[str, tuple[int, int, int]] = {k: tuple(v) for k, v in _PALETTE["roles"].items()}
#: Colours of views whose series all share one role and differ by joint.
JOINT_COLOURS: dict[str, tuple[int, int, int]] = {
    k: tuple(v) for k, v in _PALETTE["joints"].items()
}
_OTHER = [tuple(v) for v in _PALETTE["others"]["cycle"]]
#: Each fitted model class's colour in the Bode figure, ``(name, RGB)``, in its legend's
#: order (``tasrobot.frequency_plot``: the PNG and the Rerun view).
CLASS_COLOURS: dict[str, tuple[str, tuple[int, int, int]]] = {
    k: (v["name"], tuple(v["rgb"])) for k, v in _PALETTE["classes"].items()
}
#: The name of the stage that holds every path no declared stage owns.
OTHER = "other"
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


@dataclass(frozen=True)
class Panel:
    """A plot in a stage's layout: a title (with its unit) and the paths it shows.

    ``section`` names the sub-tab it stands in; ``patterns`` are ``fnmatch`` patterns over
    the logged paths (a path goes to the first panel that matches it); ``by_joint``
    colours and names the series by joint; ``window_s`` shows only the first seconds.
    """

    section: str
    title: str
    patterns: tuple[str, ...]
    by_joint: bool = False
    window_s: float | None = None


#: A stage's own layout of its plots: ``(paths, logged) -> container``.
StageLayout = Callable[[Sequence[str], "Logged"], Any]


@dataclass(frozen=True)
class Stage:
    """One part of a job as its caller declares it: what it logs and how its tab looks.

    Parameters
    ----------
    name
        The tab's name.
    prefixes
        The top-level entity paths the stage owns (``exercise``, ``joints`` ...).
    panels
        Its plots; a title or pattern naming ``{j}`` stands for one panel per ``joints``.
    joints
        The values of ``{j}``.
    columns
        Columns of its grids (``None``: by the number of plots).
    layout
        A layout of its own for the right-hand side instead of ``panels``.
    arms_in_layout
        Its ``layout`` draws the stage's arms itself (no stage-wide 3D view).
    units
        Path fragments whose series carry this unit (``{"/theta/": "–"}``).
    colours
        Path fragments whose series take their colour by leaf (``{"/theta/": {"B1": ...}}``).
    names
        ``fnmatch`` patterns over paths and the legend name of the series they match.
    event_titles
        The title of an event log by its group (the path's parent's last part).
    """

    name: str
    prefixes: tuple[str, ...]
    panels: tuple[Panel, ...] = ()
    joints: tuple[str, ...] = ()
    columns: int | None = None
    layout: StageLayout | None = None
    arms_in_layout: bool = False
    units: Mapping[str, str] = field(default_factory=dict)
    colours: Mapping[str, Mapping[str, tuple[int, int, int]]] = field(default_factory=dict)
    names: Mapping[str, str] = field(default_factory=dict)
    event_titles: Mapping[str, str] = field(default_factory=dict)


@dataclass
class Logged:
    """Everything a recording logged, as the layout sees it, and its declared stages."""

    series: dict[str, SeriesSpan] = field(default_factory=dict)
    events: list[str] = field(default_factory=list)
    documents: list[str] = field(default_factory=list)
    arms: dict[str, ArmExtent] = field(default_factory=dict)
    scenes: list[str] = field(default_factory=list)  # 3D extras (paths, goal points)
    points: set[str] = field(default_factory=set)  # series drawn as markers
    stages: tuple[Stage, ...] = ()


# --------------------------------------------------------------------------- roles, units
def _stage(path: str, stages: Sequence[Stage]) -> Stage | None:
    top = path.strip("/").split("/", 1)[0]
    return next((s for s in stages if top in s.prefixes), None)


def stage_of(path: str, stages: Sequence[Stage] = ()) -> str:
    """The name of the declared stage a logged entity path belongs to (else ``other``).

    Parameters
    ----------
    path
        An entity path.
    stages
        The declared stages.

    Returns
    -------
    str
        The stage's name, or ``other``.
    """
    stage = _stage(path, stages)
    return stage.name if stage is not None else OTHER


_SUFFIX_UNITS = (
    ("_deg_s", "°/s"),
    ("_deg", "°"),
    ("_rad", "rad"),
    ("_v", "V"),
    ("_s", "s"),
    ("_n", "N"),
    ("_pct", "%"),
)


def unit_of(path: str, stages: Sequence[Stage] = ()) -> str | None:
    """The unit of the series at ``path``: its stage's, else from its name's suffix.

    Parameters
    ----------
    path
        An entity path (``joints/body/executed_deg``: °).
    stages
        The declared stages (their ``units`` by path fragment come first).

    Returns
    -------
    str or None
        The unit, ``None`` when unknown.
    """
    p = path.strip("/")
    stage = _stage(p, stages)
    for fragment, unit in (stage.units if stage is not None else {}).items():
        if fragment in p:
            return unit
    leaf = p.rsplit("/", 1)[-1].lower()
    if leaf.startswith("register"):
        return "code"
    if leaf.endswith("_counter") or leaf.endswith("_register"):
        return "counts"
    for suffix, unit in _SUFFIX_UNITS:
        if leaf.endswith(suffix):
            return unit
    return None


def has_unit(text: str) -> bool:
    """Whether a title or series name carries a unit in parentheses."""
    return bool(_UNIT_RE.search(text))


def series_label(path: str, name: str | None, stages: Sequence[Stage] = ()) -> str:
    """The legend name of a series: the caller's name (or the leaf), with its unit.

    Parameters
    ----------
    path
        The series' entity path.
    name
        The caller's name (``None``: :func:`short_name`).
    stages
        The declared stages.

    Returns
    -------
    str
        The name with its unit in parentheses, once.
    """
    if not name:
        return short_name(path, stages=stages)
    label = name
    unit = unit_of(path, stages)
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


def colour_for(path: str, stages: Sequence[Stage] = ()) -> tuple[int, int, int] | None:
    """The colour of the series at ``path``: its stage's by leaf, else its role's.

    Parameters
    ----------
    path
        The series' entity path.
    stages
        The declared stages.

    Returns
    -------
    tuple of int or None
        RGB, ``None`` when the view picks one.
    """
    p = path.strip("/")
    stage = _stage(p, stages)
    for fragment, table in (stage.colours if stage is not None else {}).items():
        if fragment in p:
            return table.get(p.rsplit("/", 1)[-1])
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


_UNIT_SUFFIX = re.compile(r"_(deg_s|deg|rad|v|s|n|pct)$")


def short_name(path: str, by_joint: bool = False, stages: Sequence[Stage] = ()) -> str:
    """A series' name inside its view, where the title already says what is plotted.

    Parameters
    ----------
    path
        The series' entity path.
    by_joint
        Name it by its joint (a view of one quantity over the joints).
    stages
        The declared stages (their ``names`` by path pattern come first).

    Returns
    -------
    str
        The name with its unit.
    """
    p = path.strip("/")
    unit = unit_of(p, stages)
    stage = _stage(p, stages)
    named = (stage.names if stage is not None else {}).items()
    given = next((n for pattern, n in named if fnmatchcase(p, pattern)), None)
    if by_joint and _joint_of(p):
        name = _joint_of(p)
    elif given is not None:
        name = given
    else:
        name = _UNIT_SUFFIX.sub("", p.rsplit("/", 1)[-1]).replace("_", " ")
    return f"{name} ({unit})" if unit else name


def _overrides(paths: Sequence[str], by_joint: bool, logged: Logged) -> dict:
    """Per-series names (and, by joint, colours) inside one view."""
    out = {}
    for i, p in enumerate(paths):
        kw: dict = {"names": [short_name(p, by_joint, logged.stages)]}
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

    Parameters
    ----------
    title
        The plot's title, with its unit.
    paths
        The logged series it shows.
    logged
        What the recording logged.
    by_joint
        Name and colour the series by joint.
    settled
        Scale the values to where a converging history settles (its last 90 %).
    window_s
        Show only the first seconds of the samples (s; a PRBS that flips faster than the
        screen's pixels).

    Returns
    -------
    rerun.blueprint.TimeSeriesView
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


def expand_panels(panels: Iterable[Panel], **names: Sequence[str]) -> list[Panel]:
    """Panels whose title names ``{key}`` (``{j}``: joint), one per value of ``names[key]``.

    Parameters
    ----------
    panels
        The panels.
    **names
        The values of each placeholder.

    Returns
    -------
    list of Panel
    """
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


def place_panels(panels: Sequence[Panel], paths: Sequence[str], logged: Logged) -> dict[str, list]:
    """Views per section: each path in the first panel matching it, the rest by group.

    Parameters
    ----------
    panels
        The stage's panels (expanded).
    paths
        The stage's logged series.
    logged
        What the recording logged.

    Returns
    -------
    dict
        Section name to its views; paths no panel matched go to ``more``, one view per
        parent path.
    """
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
        units = sorted({unit_of(p, logged.stages) or "?" for p in ps})
        title = f"{group} ({', '.join(units)})"
        sections.setdefault("more", []).append(time_series_view(title, ps, logged))
    return sections


def grid(views: Sequence, name: str | None = None, columns: int | None = None):
    """A grid of ``views``.

    Parameters
    ----------
    views
        The views.
    name
        The grid's name (as a tab).
    columns
        Its columns (``None``: 1, 2 or 3 by the number of views).

    Returns
    -------
    rerun.blueprint.Grid
    """
    cols = columns or (1 if len(views) <= 2 else 2 if len(views) <= 6 else 3)
    return rrb.Grid(*views, grid_columns=cols, name=name)


def side_by_side(*parts, shares: Sequence[float] | None = None, name: str | None = None):
    """Views or containers in a row, ``shares`` of the width each (``None``: equal)."""
    return rrb.Horizontal(*parts, column_shares=shares, name=name)


def stacked(*parts, shares: Sequence[float] | None = None, name: str | None = None):
    """Views or containers in a column, ``shares`` of the height each (``None``: equal)."""
    return rrb.Vertical(*parts, row_shares=shares, name=name)


def tabs(*parts):
    """Views or containers as tabs, the first open."""
    return rrb.Tabs(*parts)


def sections_view(sections: Mapping[str, list], columns: int | None = None):
    """One grid, or tabs of grids when a stage has several sections.

    Parameters
    ----------
    sections
        Section name to its views (:func:`place_panels`).
    columns
        Columns of each grid (``None``: by the number of views).

    Returns
    -------
    rerun.blueprint.Grid or rerun.blueprint.Tabs
    """
    if len(sections) == 1:
        return grid(next(iter(sections.values())), columns=columns)
    return rrb.Tabs(*[grid(v, name=k, columns=columns) for k, v in sections.items()])


def joints_in(paths: Sequence[str], prefix: str) -> list[str]:
    """The joints that have a path ``<prefix><joint>/...``.

    Parameters
    ----------
    paths
        Logged paths.
    prefix
        The part before the joint's name (``"step/"``).

    Returns
    -------
    list of str
        The joints in the arm's order (body, shoulder, elbow, pitch, roll, gripper).
    """
    found = {p.split("/")[1] for p in paths if p.startswith(prefix) and p.count("/") >= 2}
    return [j for j in (*DC_JOINTS, "pitch", "roll", "gripper") if j in found]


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


def _left(stage: Stage | None, name: str, logged: Logged):
    """The stage's 3D view (its arm, paths and goal points) over its event logs."""
    stages = logged.stages
    roots = [a for a in logged.arms if stage_of(a, stages) == name]
    if stage is not None and stage.arms_in_layout:
        roots = []
    scenes = [s for s in logged.scenes if stage_of(s, stages) == name]
    parts: list = []
    if roots or scenes:
        parts.append(arm_view("Tasrobot0 (3D)", roots, scenes, logged))
    docs = [d for d in logged.documents if stage_of(d, stages) == name]
    notes: list = [rrb.TextDocumentView(origin=f"/{d}", name=d.rsplit("/", 1)[0]) for d in docs]
    titles = stage.event_titles if stage is not None else {}
    events = [e for e in logged.events if stage_of(e, stages) == name]
    notes += [rrb.TextLogView(origin=f"/{e}", name=_events_title(e, titles)) for e in events]
    if len(notes) > 1:  # the logs share one corner; the 3D view keeps the space
        notes = [rrb.Tabs(*notes)]
    parts += notes
    if not parts:
        return None
    shares = [2.0 if isinstance(p, rrb.Spatial3DView) else 1.0 for p in parts]
    return rrb.Vertical(*parts, row_shares=shares) if len(parts) > 1 else parts[0]


def arm_view(name: str, roots: Sequence[str], scenes: Sequence[str], logged: Logged):
    """A 3D view of the arms at ``roots`` and the 3D extras at ``scenes``, framed.

    Parameters
    ----------
    name
        The view's title.
    roots
        Entities of logged arms (the camera frames the first one's sweep).
    scenes
        Entities of 3D extras (paths, goal points).
    logged
        What the recording logged.

    Returns
    -------
    rerun.blueprint.Spatial3DView
    """
    contents = [f"/{r}/**" for r in roots] + [f"/{s}/**" for s in scenes]
    kw = {}
    cam = _camera(logged.arms.get(roots[0])) if roots else None
    if cam is not None:
        kw["eye_controls"] = cam
    return rrb.Spatial3DView(name=name, origin="/", contents=contents, **kw)


def _events_title(path: str, titles: Mapping[str, str]) -> str:
    group = path.strip("/").rsplit("/", 1)[0].rsplit("/", 1)[-1]
    return titles.get(group, f"{group} events")


# --------------------------------------------------------------------------- stages
def _stage_right(stage: Stage | None, paths: Sequence[str], logged: Logged):
    if stage is not None and stage.layout is not None:
        return stage.layout(paths, logged)
    if stage is not None and stage.panels:
        panels = expand_panels(stage.panels, j=stage.joints)
        return sections_view(place_panels(panels, paths, logged), columns=stage.columns)
    return sections_view(place_panels([], paths, logged))


def stage_view(name: str, logged: Logged, tab: str | None = None):
    """The container of one stage: its 3D arm and logs on the left, its plots on the right.

    Parameters
    ----------
    name
        The stage's name (``other``: the paths no stage owns).
    logged
        What the recording logged, with its declared stages.
    tab
        The container's name as a tab (``None``: not a tab).

    Returns
    -------
    rerun.blueprint container or None
        ``None`` when the stage logged nothing.
    """
    stage = next((s for s in logged.stages if s.name == name), None)
    paths = [p for p in logged.series if stage_of(p, logged.stages) == name]
    left = _left(stage, name, logged)
    right = _stage_right(stage, paths, logged) if paths else None
    if left is not None and right is not None:
        return rrb.Horizontal(left, right, column_shares=[2.0, 3.0], name=tab)
    only = left if left is not None else right
    if only is None:
        return None
    return rrb.Horizontal(only, name=tab) if tab else only


def blueprint_for(
    logged: Logged, active: str | None = None, play_state: str = "Following"
) -> rrb.Blueprint:
    """The default blueprint: one tab per stage (or the single stage's layout).

    Parameters
    ----------
    logged
        What the recording logged, with its declared stages (tabs in their order,
        ``other`` last).
    active
        The tab that opens first (the screenshots use it).
    play_state
        ``"Following"`` opens the time cursor at the end of the recording, where every
        stage's arm stands at its last pose and the replay's executed path is complete.

    Returns
    -------
    rerun.blueprint.Blueprint

    Raises
    ------
    ValueError
        ``active`` is not one of the tabs.
    """
    logs = (*logged.series, *logged.events, *logged.arms, *logged.scenes, *logged.documents)
    present = {stage_of(p, logged.stages) for p in logs}
    order = [*dict.fromkeys(s.name for s in logged.stages), OTHER]
    stages = [s for s in order if s in present]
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
        tabs = [(s, stage_view(s, logged, tab=s)) for s in stages]
        tabs = [(s, t) for s, t in tabs if t is not None]
        names = [s for s, _ in tabs]
        if active is not None and active not in names:
            raise ValueError(f"no tab {active!r}; the tabs are {names}")
        index = names.index(active) if active is not None else None
        root = rrb.Tabs(*[t for _, t in tabs], active_tab=index)
    return rrb.Blueprint(root, *panels)

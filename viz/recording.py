"""Rerun recordings of the twin: what a job logs, buffered, saved with its blueprint (§2.1).

Everything is buffered and sent column-wise with ``send_columns`` when the recording is
saved, so the default blueprint can be built from what was actually logged:

- ``<entity>/<body>`` (``arm`` by default) — each MuJoCo body's world pose over time, with
  its geoms (boxes, capsules, cylinders, spheres, ellipsoids, meshes) logged once as
  static children; ``<entity>/string`` the gripper string's path through the links;
- any other path (``joints/body/angle_deg``, ``boards/pitch_register`` ...) — scalar
  time series on the ``sim_time`` timeline (simulated seconds);
- ``*/events`` — text markers; documents — static Markdown notes;
- a taught path in 3D at the caller's entity: the goal points, the gripper's planned and
  executed paths (on ``sim_time`` and a ``cycle`` sequence) and the gripper's state.

Every series carries its unit in its name and a colour by its role; the layout (one
blueprint per recording, a tab per declared stage) is :mod:`viz.layout`'s.

The 3D arm is drawn from the plain records of :mod:`twin.geometry` (each geom's shape and
pose, each body's world pose for the logged generalised positions), so traces need only
carry ``qpos``.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from twin.geometry import BodyPoses, GeomShape, body_names, body_poses, geom_shapes, site_positions
from twin.trace import Trace
from viz.layout import (
    ROLE_COLOURS,
    ArmExtent,
    Logged,
    SeriesSpan,
    Stage,
    blueprint_for,
    colour_for,
    has_unit,
    series_label,
)

__all__ = [
    "CYCLE_TIMELINE",
    "GoalPoint",
    "Recording",
    "TIMELINE",
    "read_back",
    "series_names",
    "series_without_unit",
]

#: The timeline every logged sample is placed on (simulated time).
TIMELINE = "sim_time"
#: The sequence timeline of the replay's 3D paths: pick a cycle to see its path.
CYCLE_TIMELINE = "cycle"

_Op = Callable[[rr.RecordingStream], None]


def _wxyz_to_xyzw(quat: np.ndarray) -> np.ndarray:
    return np.asarray(quat)[..., [1, 2, 3, 0]]


def _rgba(shape: GeomShape) -> list[int]:
    return [int(round(255 * c)) for c in shape.rgba]


def _geom_archetype(shape: GeomShape):
    """A static Rerun archetype drawing one geom in its body's frame, or ``None``."""
    size, pos = shape.size, shape.pos
    quat = _wxyz_to_xyzw(shape.quat)
    color = [_rgba(shape)]
    if shape.kind == "box":
        return rr.Boxes3D(
            half_sizes=[size], centers=[pos], quaternions=[quat], colors=color, fill_mode="solid"
        )
    if shape.kind == "sphere":
        return rr.Ellipsoids3D(
            half_sizes=[[size[0]] * 3], centers=[pos], colors=color, fill_mode="solid"
        )
    if shape.kind == "ellipsoid":
        return rr.Ellipsoids3D(
            half_sizes=[size], centers=[pos], quaternions=[quat], colors=color, fill_mode="solid"
        )
    if shape.kind in ("cylinder", "capsule"):
        tube = {"radii": [size[0]], "quaternions": [quat], "colors": color}
        tube["lengths"] = [2 * size[1]]  # MuJoCo's size: radius, half-length
        if shape.kind == "cylinder":
            return rr.Cylinders3D(centers=[pos], fill_mode="solid", **tube)
        # Rerun's capsule runs from its origin along +z; MuJoCo's is centred on the geom.
        start = pos - shape.rotation @ np.array([0.0, 0.0, size[1]])
        return rr.Capsules3D(translations=[start], **tube)
    if shape.kind == "mesh":
        return rr.Mesh3D(
            vertex_positions=shape.vertices,
            triangle_indices=shape.faces,
            albedo_factor=color[0],
        )
    # planes (the floor) are left to the viewer's own ground grid
    return None


class GoalPoint(NamedTuple):
    """A taught goal point as the replay reached it, for the 3D view."""

    time_s: float  #: when GO left it (s, simulated)
    cycle: int  #: 0-based cycle
    section: int  #: 0-based section of the job (goal k + 1)
    offset_rad: Sequence[float]  #: taught minus executed body, shoulder, elbow angles


_OPEN_COLOUR = (240, 228, 66)
_CLOSED_COLOUR = (204, 121, 167)


def _gripper_states(times: np.ndarray, events: Sequence[tuple[float, str]]) -> np.ndarray:
    """Whether the gripper is open at ``times``, from its (time, "open"/"close") events."""
    events = sorted(events)
    is_open = np.zeros(times.size, dtype=bool)
    if events:
        is_open[:] = events[0][1] != "open"  # before the first event: the other state
    for t, what in events:
        is_open[times >= t] = what == "open"
    return is_open


@dataclass
class _ArmScene:
    """An arm to send: its bodies' names, static geoms and poses over time (m, s)."""

    entity: str
    names: list[str]  #: body names by index (0: the world)
    geoms: list[tuple[int, int, Any]]  #: (body, geom, archetype) of the drawable geoms
    poses: BodyPoses
    times: np.ndarray
    cycle: np.ndarray | None


def _geom_archetypes(shapes: Sequence[GeomShape]) -> list[tuple[int, int, Any]]:
    """(body, geom, archetype) of every geom Rerun can draw."""
    out = []
    for shape in shapes:
        arch = _geom_archetype(shape)
        if arch is not None:
            out.append((shape.body, shape.geom, arch))
    return out


def _log_arm_scene(stream: rr.RecordingStream, scene: _ArmScene, first: bool) -> None:
    """Send an arm: its frame and geoms the first time, then each body's poses and the string."""
    entity, names = scene.entity, scene.names
    if first:
        stream.log(entity, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for body, g, arch in scene.geoms:
            base = entity if body == 0 else f"{entity}/{names[body]}"
            stream.log(f"{base}/geom_{g}", arch, static=True)
    if not scene.times.size:
        return
    idx = [rr.TimeColumn(TIMELINE, duration=scene.times)]
    if scene.cycle is not None:
        idx.append(rr.TimeColumn(CYCLE_TIMELINE, sequence=scene.cycle))
    xpos, xquat = scene.poses.xpos, scene.poses.xquat
    for b in range(1, xpos.shape[1]):
        stream.send_columns(
            f"{entity}/{names[b]}",
            indexes=idx,
            columns=rr.Transform3D.columns(
                translation=xpos[:, b], quaternion=_wxyz_to_xyzw(xquat[:, b])
            ),
        )
    if scene.poses.string:
        stream.log(
            f"{entity}/string",
            rr.LineStrips3D.from_fields(colors=[[230, 230, 240]], radii=[0.0015]),
            static=True,
        )
        stream.send_columns(
            f"{entity}/string",
            indexes=idx,
            columns=rr.LineStrips3D.columns(strips=scene.poses.string),
        )


@dataclass
class _ReplayScene:
    """The replay's 3D scene, sampled for drawing (positions in m, world frame)."""

    times: np.ndarray  #: sample times (s)
    cycle: np.ndarray  #: 1-based cycle of each sample
    cycle_starts: np.ndarray  #: when each cycle began (s)
    executed: np.ndarray  #: (K, 3) jaws' centre as executed
    planned: np.ndarray  #: (K, 3) jaws' centre as planned (NaN: no plan yet)
    goals: np.ndarray  #: (G, 3) taught goal points
    goal_labels: list[str]
    is_open: np.ndarray | None = None  #: gripper open at each sample


def _replay_scene(model, times, qpos, offset_rad, cycle_starts_s, goals, site, rate_hz):
    """Sample the executed and planned paths of ``site`` and place the goal points."""
    t_all = np.asarray(times, dtype=float).ravel()
    q = np.atleast_2d(np.asarray(qpos, dtype=float))
    off = np.asarray(offset_rad, dtype=float).reshape(-1, 3)
    if not (q.shape[0] == off.shape[0] == t_all.size):
        raise ValueError(f"times, qpos and offsets differ: {t_all.size}, {q.shape}, {off.shape}")
    dt = float(np.median(np.diff(t_all))) if t_all.size > 1 else 1.0
    keep = np.arange(0, t_all.size, max(1, int(round(1.0 / (rate_hz * dt)))))
    first: dict[int, GoalPoint] = {}
    for g in goals:  # one marker per taught point, where the first visit put it
        first.setdefault(g.section, g)
    rows = [
        int(np.clip(np.searchsorted(t_all, g.time_s), 0, t_all.size - 1)) for g in first.values()
    ]
    goal_pos = site_positions(
        model, q[rows], site, np.array([g.offset_rad for g in first.values()])
    )
    starts = np.sort(np.asarray(cycle_starts_s, dtype=float))
    t_k = t_all[keep]
    return _ReplayScene(
        times=t_k,
        cycle=np.clip(np.searchsorted(starts, t_k, side="right"), 1, None),
        cycle_starts=starts,
        executed=site_positions(model, q[keep], site, np.zeros((keep.size, 3))),
        planned=site_positions(model, q[keep], site, off[keep]),
        goals=goal_pos.reshape(-1, 3),
        goal_labels=[f"goal {sec + 1}" for sec in first],
    )


def _log_replay_scene(stream: rr.RecordingStream, root: str, scene: _ReplayScene) -> None:
    """Send a replay scene: static goals and plan, the executed path and the gripper state."""
    if scene.goals.size:
        stream.log(
            f"{root}/goals",
            rr.Points3D(
                scene.goals,
                radii=0.012,
                colors=ROLE_COLOURS["reference"],
                labels=scene.goal_labels,
                show_labels=True,
            ),
            static=True,
        )
    plan = scene.planned[np.all(np.isfinite(scene.planned), axis=1)]
    if len(plan) > 1:
        stream.log(
            f"{root}/planned",
            rr.LineStrips3D([plan], radii=0.003, colors=ROLE_COLOURS["planned"]),
            static=True,
        )
    if not scene.times.size:
        return
    idx = [
        rr.TimeColumn(TIMELINE, duration=scene.times),
        rr.TimeColumn(CYCLE_TIMELINE, sequence=scene.cycle),
    ]
    stream.log(
        f"{root}/executed",
        rr.LineStrips3D.from_fields(colors=[ROLE_COLOURS["executed"]], radii=[0.004]),
        static=True,
    )
    strips = _growing_strips(scene.executed, scene.cycle)
    stream.send_columns(
        f"{root}/executed", indexes=idx, columns=rr.LineStrips3D.columns(strips=strips)
    )
    is_open = scene.is_open if scene.is_open is not None else np.zeros(scene.times.size, bool)
    colours = np.where(is_open[:, None], _OPEN_COLOUR, _CLOSED_COLOUR).astype(np.uint8)
    stream.log(f"{root}/gripper", rr.Points3D.from_fields(show_labels=True), static=True)
    stream.send_columns(
        f"{root}/gripper",
        indexes=idx,
        columns=rr.Points3D.columns(
            positions=scene.executed,
            colors=colours,
            labels=np.where(is_open, "gripper open", "gripper closed").tolist(),
            radii=np.full(scene.times.size, 0.01),
        ),
    )


class Recording:
    """A Rerun recording of a twin run, saved with a default blueprint.

    Parameters
    ----------
    app_id
        Rerun application id.
    recording_id
        Fixed id (for reproducible files); a fresh one when ``None``.
    stages
        The stages of the job, as its caller declares them (:class:`viz.layout.Stage`):
        which paths each owns, its layout, its series' units, colours and names. Declared
        before the stage logs; paths no stage owns are laid out as ``other``.
    """

    def __init__(
        self,
        app_id: str = "tasrobot",
        recording_id: str | None = None,
        stages: Sequence[Stage] = (),
    ):
        self.app_id = app_id
        self.recording_id = recording_id
        self._ops: list[_Op] = []
        self._logged = Logged(stages=tuple(stages))  # what the layout is built from
        self._arm_models: set[tuple[int, str]] = set()
        #: Seconds added to every time logged from now on, so that stages run on separate
        #: twins (each starting at t = 0) can be laid end to end on one timeline.
        self.time_offset = 0.0
        #: The latest time logged so far (s, offset included).
        self.end_time = 0.0
        self._streamed = 0  # ops already sent by stream_to
        self._streamed_layout: tuple | None = None
        #: The tab a recording with several stages opens on (``None``: the first).
        self.active_tab: str | None = None

    # ------------------------------------------------------------------ logging
    def declare(self, *stages: Stage) -> None:
        """Add stages (:class:`viz.layout.Stage`) after those given at construction.

        Parameters
        ----------
        *stages
            Stages, in the order their tabs open; each is declared before it logs.
        """
        self._logged.stages = (*self._logged.stages, *stages)

    def _times(self, times: Sequence[float]) -> np.ndarray:
        t = np.asarray(times, dtype=float).ravel() + self.time_offset
        if t.size:
            self.end_time = max(self.end_time, float(t.max()))
        return t

    def series(
        self,
        path: str,
        times: Sequence[float],
        values: Sequence[float],
        name: str | None = None,
        color: Sequence[int] | None = None,
        points: bool = False,
    ) -> None:
        """Log a scalar time series at ``path`` (``times`` in simulated seconds).

        ``points=True`` draws markers instead of a line (for goal points and samples).
        The legend name is ``name`` (or the path's leaf) with the unit the path's suffix
        gives (``_deg`` °, ``_v`` V, ...); the colour, unless given, is its role's.
        """
        path = path.strip("/")
        if not path or path.startswith("arm"):
            raise ValueError(f"series path must be non-empty and not under arm/, got {path!r}")
        t = self._times(times)
        v = np.asarray(values, dtype=float).ravel()
        if t.shape != v.shape:
            raise ValueError(f"times and values differ in length ({t.size} vs {v.size}) at {path}")
        stages = self._logged.stages
        style_kw = {"names": series_label(path, name, stages)}
        color = color if color is not None else colour_for(path, stages)
        if color is not None:
            style_kw["colors"] = [list(color)]
        if points:
            style_kw["marker_sizes"] = [4.0]
        style = rr.SeriesPoints(**style_kw) if points else rr.SeriesLines(**style_kw)

        def op(stream: rr.RecordingStream) -> None:
            stream.log(path, style, static=True)
            if t.size:
                stream.send_columns(
                    path,
                    indexes=[rr.TimeColumn(TIMELINE, duration=t)],
                    columns=rr.Scalars.columns(scalars=v),
                )

        self._ops.append(op)
        self._logged.series.setdefault(path, SeriesSpan()).extend(t, v)
        if points:
            self._logged.points.add(path)

    def trace(self, prefix: str, trace: Trace, include_qpos: bool = False) -> None:
        """Log every column of ``trace`` as a scalar series under ``prefix``."""
        for name in trace.names:
            if name.startswith("qpos[") and not include_qpos:
                continue
            safe = name.replace("[", "_").replace("]", "")
            self.series(f"{prefix.strip('/')}/{safe}", trace.times, trace.column(name), name=name)

    def events(self, path: str, times: Sequence[float], labels: Sequence[str]) -> None:
        """Log text markers (goal points, gripper events) at simulated ``times``."""
        path = path.strip("/")
        t = self._times(times)
        labels = [str(x) for x in labels]
        if t.size != len(labels):
            raise ValueError(f"{t.size} times but {len(labels)} labels at {path}")
        if not labels:
            return

        def op(stream: rr.RecordingStream) -> None:
            stream.send_columns(
                path,
                indexes=[rr.TimeColumn(TIMELINE, duration=t)],
                columns=rr.TextLog.columns(text=labels),
            )

        self._ops.append(op)
        if path not in self._logged.events:
            self._logged.events.append(path)

    def document(self, path: str, markdown: str) -> None:
        """Log a static Markdown note (a stage's summary table) at ``path``."""
        path = path.strip("/")

        def op(stream: rr.RecordingStream) -> None:
            stream.log(path, rr.TextDocument(markdown, media_type="text/markdown"), static=True)

        self._ops.append(op)
        if path not in self._logged.documents:
            self._logged.documents.append(path)

    def log_arm(
        self,
        model: Any,
        times: Sequence[float],
        qpos: np.ndarray,
        entity: str = "arm",
        string_tendon: str | None = "string",
        cycle: Sequence[int] | None = None,
    ) -> None:
        """Log the 3D arm: static geoms once per body, world poses of every body per sample.

        Parameters
        ----------
        model
            The compiled model the ``qpos`` rows belong to (``Arm.model``), read through
            :mod:`twin.geometry`.
        times
            Sample times (s).
        qpos
            ``(T, nq)`` generalised positions (rad, m).
        entity
            Root entity of the arm.
        string_tendon
            Name of a spatial tendon whose path is drawn as a line strip (``None``: none).
        cycle
            The replay cycle (1-based) of each sample: the poses are also placed on the
            ``cycle`` timeline, where the arm stands at each cycle's last pose.

        Returns
        -------
        None
        """
        q = np.atleast_2d(np.asarray(qpos, dtype=float))
        t = self._times(times)
        poses = body_poses(model, q, string_tendon)  # refuses a row of the wrong width
        if q.shape[0] != t.size:
            raise ValueError(f"qpos must be ({t.size}, nq), got {q.shape}")
        entity = entity.strip("/")
        key = (id(model), entity)
        first = key not in self._arm_models
        self._arm_models.add(key)
        self._logged.arms.setdefault(entity, ArmExtent()).extend(poses.xpos[:, 1:])
        scene = _ArmScene(
            entity=entity,
            names=body_names(model),
            geoms=_geom_archetypes(geom_shapes(model)) if first else [],
            poses=poses,
            times=t,
            cycle=None if cycle is None else np.asarray(cycle),
        )
        self._ops.append(lambda stream: _log_arm_scene(stream, scene, first))

    def log_replay_paths(
        self,
        model: Any,
        times: Sequence[float],
        qpos: np.ndarray,
        planned_offset_rad: np.ndarray,
        cycle_starts_s: Sequence[float],
        goals: Sequence[GoalPoint],
        gripper_events: Sequence[tuple[float, str]],
        *,
        entity: str,
        cycle_events: str,
        site: str = "grip_centre",
        rate_hz: float = 10.0,
    ) -> None:
        """Log the replay in 3D: goal points, the gripper's planned and executed paths.

        Parameters
        ----------
        model, times, qpos
            The arm's model and the executed motion (``(T, nq)`` rows at ``times``, s).
        planned_offset_rad
            ``(T, 3)`` planned minus executed body, shoulder, elbow angles (NaN where GO
            had no plan yet); the planned path is the executed pose with these added.
        cycle_starts_s
            When each cycle began (s): the ``cycle`` timeline's steps.
        goals
            The goal points reached (:class:`GoalPoint`); each section drawn once.
        gripper_events
            ``(time, "open" | "close")`` pairs; the gripper's marker shows its state.
        entity
            Root entity of the scene (the caller's).
        cycle_events
            Entity of the "cycle k starts" markers (the caller's).
        site, rate_hz
            The MJCF site followed, and the path's sampling rate (Hz).

        Returns
        -------
        None

        ``entity/goals`` (Points3D) and ``entity/planned`` (LineStrips3D) are static;
        ``entity/executed`` is the current cycle's path so far, on ``sim_time`` and on
        the ``cycle`` sequence (select a cycle there to see its whole path);
        ``entity/gripper`` a marker at the jaws, labelled and coloured open or closed.
        """
        scene = _replay_scene(
            model, times, qpos, planned_offset_rad, cycle_starts_s, goals, site, rate_hz
        )
        scene.is_open = _gripper_states(scene.times, gripper_events)
        scene.times = self._times(scene.times)
        root = entity.strip("/")
        self._logged.arms.setdefault(root, ArmExtent()).extend(scene.executed)
        self._ops.append(lambda stream: _log_replay_scene(stream, root, scene))
        if root not in self._logged.scenes:
            self._logged.scenes.append(root)
        self.events(
            cycle_events,
            [float(x) for x in scene.cycle_starts],
            [f"cycle {k + 1} starts" for k in range(scene.cycle_starts.size)],
        )

    # ------------------------------------------------------------------ output
    def blueprint(self, active: str | None = None) -> rrb.Blueprint:
        """The default blueprint, built from what was logged (:mod:`viz.layout`).

        A recording with several stages opens as one tab per stage (``active`` first).
        """
        return blueprint_for(self._logged, active=active)

    def stream_to(self, stream: rr.RecordingStream, *, final: bool = False) -> None:
        """Send what was logged since the last call to a live ``stream`` (a viewer over gRPC).

        Same entities as :meth:`save`. The blueprint goes out whenever the set of views
        changes, with its axes following the data while the run goes (a fixed range taken
        mid-run would hide what comes later), and once more with ``final=True``, as
        :meth:`save` writes it.
        """
        ops = self._ops[self._streamed :]
        self._streamed = len(self._ops)
        for op in ops:
            op(stream)
        logged = self._logged
        parts = (logged.series, logged.events, logged.arms, logged.scenes, logged.documents)
        layout = tuple(tuple(part) for part in parts)
        if final or layout != self._streamed_layout:
            self._streamed_layout = layout
            if final:
                blueprint = self.blueprint(self.active_tab)
            else:  # no fixed time or value range while the data grows
                growing = replace(logged, series={p: SeriesSpan() for p in logged.series})
                blueprint = blueprint_for(growing, active=self.active_tab)
            stream.send_blueprint(blueprint, make_active=True, make_default=True)

    def save(self, path: str | Path, *, overwrite: bool = False) -> Path:
        """Write the recording (with its blueprint, made active) to ``path`` and return it.

        Through :mod:`files`: an existing file needs ``overwrite``; the recording is
        made in memory, written beside it and renamed into place.
        """
        from files import claim

        stream = rr.RecordingStream(self.app_id, recording_id=self.recording_id)
        # the bytes come back here and the policy writes them: a full disk is one error
        # naming the file, not the SDK's log lines about a half-written one
        sink = stream.binary_stream()
        # active, not only default: a viewer that kept an older layout of this app
        # shows this recording's own
        stream.send_blueprint(self.blueprint(self.active_tab), make_active=True)
        for op in self._ops:
            op(stream)
        stream.flush()
        data = sink.read(flush=True) or b""
        stream.disconnect()
        with claim(path, overwrite=overwrite, what="recording") as target:
            return target.write_bytes(bytes(data))


def _growing_strips(points: np.ndarray, cycle: np.ndarray) -> list[np.ndarray]:
    """At each sample, the path of its cycle from that cycle's start up to the sample."""
    strips = []
    start = 0
    for k in range(points.shape[0]):
        if k and cycle[k] != cycle[k - 1]:
            start = k
        seg = points[start : k + 1]
        strips.append(seg[np.all(np.isfinite(seg), axis=1)])
    return strips


def series_names(store) -> dict[str, str]:
    """Every scalar series in a saved recording and the name its legend shows.

    ``store`` is ``rerun.chunk.RrdReader(path).store()``; a series logged without a name
    maps to ``""``.
    """
    schema = str(store.schema())
    paths = sorted(set(re.findall(r"(/[^\s:]+):Scalars:scalars", schema)))
    out = {}
    for path in paths:
        name = ""
        for component in ("SeriesLines:names", "SeriesPoints:names"):
            if f"{path}:{component}" in schema:
                _, values = read_back(store, path, component)
                name = next((v[0] for v in values if v), name)
        out[path] = name
    return out


def series_without_unit(store) -> list[str]:
    """The scalar series of a saved recording whose name carries no unit (should be none)."""
    return [p for p, name in series_names(store).items() if not has_unit(name)]


def read_back(store, entity: str, component: str = "Scalars:scalars"):
    """One logged column of a saved recording, in time order.

    Parameters
    ----------
    store
        ``rerun.chunk.RrdReader(path).store()`` of a recording this module wrote.
    entity
        Entity path, e.g. ``"/joints/body/executed_deg"``.
    component
        Column, e.g. ``"Scalars:scalars"``, ``"Transform3D:translation"``, ``"TextLog:text"``.

    Returns
    -------
    times, values
        Sample times (s, float array) and the logged values (a list, one per sample);
        a static value (a series' name or colour, a goal point) has the time NaN.
    """
    values: list = []
    times: list[float] = []
    for chunk in store.stream().filter(content=entity, components=[component]):
        rb = chunk.to_record_batch()
        names = rb.schema.names
        values += rb.column(names.index(component)).to_pylist()
        if TIMELINE in names:
            ns = rb.column(names.index(TIMELINE)).cast("int64").to_numpy(zero_copy_only=False)
            times += list(ns * 1e-9)
        else:  # static
            times += [math.nan] * rb.num_rows
    order = np.argsort(times, kind="stable")
    return np.asarray(times)[order], [values[i] for i in order]

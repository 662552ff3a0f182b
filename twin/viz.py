"""Rerun views of the twin: the one module that owns the entity layout and blueprints.

Everything is buffered and sent column-wise with ``send_columns`` when the recording is
saved, so the default blueprint can be built from what was actually logged:

- ``arm/<body>`` — each MuJoCo body's world pose over time, with its geoms (from the
  MJCF's own geoms: boxes, capsules, cylinders, spheres, ellipsoids, meshes) logged once
  as static children; ``arm/string`` the gripper string's path through the links.
- any other path (``joints/body/angle_deg``, ``boards/pitch_register`` ...) — scalar
  time series on the ``sim_time`` timeline (simulated seconds);
- ``*/events`` — text markers (goal points, gripper events).

The 3D arm is recomputed from logged generalised positions with ``mj_kinematics`` on a
scratch ``MjData``, so traces need only carry ``qpos``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from rerun.encodings import TimeRange

from twin.trace import Trace

__all__ = ["Recording", "TIMELINE", "read_back"]

#: The timeline every logged sample is placed on (simulated time).
TIMELINE = "sim_time"

_Op = Callable[[rr.RecordingStream], None]


def _wxyz_to_xyzw(quat: np.ndarray) -> np.ndarray:
    return np.asarray(quat)[..., [1, 2, 3, 0]]


def _rgba(model: mujoco.MjModel, geom: int) -> list[int]:
    mat = model.geom_matid[geom]
    rgba = model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[geom]
    return [int(round(255 * float(c))) for c in rgba]


def _body_name(model: mujoco.MjModel, body: int) -> str:
    name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body)
    return name or f"body_{body}"


def _geom_archetype(model: mujoco.MjModel, geom: int):
    """A static Rerun archetype drawing geom ``geom`` in its body's frame, or ``None``."""
    gtype = model.geom_type[geom]
    size = model.geom_size[geom]
    pos = model.geom_pos[geom]
    quat = _wxyz_to_xyzw(model.geom_quat[geom])
    color = [_rgba(model, geom)]
    T = mujoco.mjtGeom
    if gtype == T.mjGEOM_BOX:
        return rr.Boxes3D(
            half_sizes=[size], centers=[pos], quaternions=[quat], colors=color, fill_mode="solid"
        )
    if gtype == T.mjGEOM_SPHERE:
        return rr.Ellipsoids3D(
            half_sizes=[[size[0]] * 3], centers=[pos], colors=color, fill_mode="solid"
        )
    if gtype == T.mjGEOM_ELLIPSOID:
        return rr.Ellipsoids3D(
            half_sizes=[size], centers=[pos], quaternions=[quat], colors=color, fill_mode="solid"
        )
    if gtype == T.mjGEOM_CYLINDER:
        return rr.Cylinders3D(
            lengths=[2 * size[1]],
            radii=[size[0]],
            centers=[pos],
            quaternions=[quat],
            colors=color,
            fill_mode="solid",
        )
    if gtype == T.mjGEOM_CAPSULE:
        # Rerun's capsule runs from its origin along +z; MuJoCo's is centred on the geom.
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, model.geom_quat[geom])
        start = pos - rot.reshape(3, 3) @ np.array([0.0, 0.0, size[1]])
        return rr.Capsules3D(
            lengths=[2 * size[1]],
            radii=[size[0]],
            translations=[start],
            quaternions=[quat],
            colors=color,
        )
    if gtype == T.mjGEOM_MESH:
        mesh = model.geom_dataid[geom]
        v0, nv = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        f0, nf = model.mesh_faceadr[mesh], model.mesh_facenum[mesh]
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, model.geom_quat[geom])
        verts = model.mesh_vert[v0 : v0 + nv] @ rot.reshape(3, 3).T + pos
        return rr.Mesh3D(
            vertex_positions=verts,
            triangle_indices=model.mesh_face[f0 : f0 + nf],
            albedo_factor=color[0],
        )
    # planes (the floor) are left to the viewer's own ground grid
    return None


class Recording:
    """A Rerun recording of a twin run, saved with a default blueprint.

    Parameters
    ----------
    app_id
        Rerun application id.
    recording_id
        Fixed id (for reproducible files); a fresh one when ``None``.
    """

    def __init__(self, app_id: str = "tasrobot", recording_id: str | None = None):
        self.app_id = app_id
        self.recording_id = recording_id
        self._ops: list[_Op] = []
        self._series_paths: list[str] = []
        self._spans: dict[str, tuple[float, float]] = {}  # path -> (first, last) time, s
        self._event_paths: list[str] = []
        self._has_arm = False
        self._arm_models: set[int] = set()
        #: Seconds added to every time logged from now on, so that stages run on separate
        #: twins (each starting at t = 0) can be laid end to end on one timeline.
        self.time_offset = 0.0
        #: The latest time logged so far (s, offset included).
        self.end_time = 0.0
        self._streamed = 0  # ops already sent by stream_to
        self._streamed_layout: tuple | None = None

    # ------------------------------------------------------------------ logging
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
        """
        path = path.strip("/")
        if not path or path.startswith("arm"):
            raise ValueError(f"series path must be non-empty and not under arm/, got {path!r}")
        t = self._times(times)
        v = np.asarray(values, dtype=float).ravel()
        if t.shape != v.shape:
            raise ValueError(f"times and values differ in length ({t.size} vs {v.size}) at {path}")
        style_kw = {"names": name or path.rsplit("/", 1)[-1]}
        if color is not None:
            style_kw["colors"] = [list(color)]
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
        if path not in self._series_paths:
            self._series_paths.append(path)
        if t.size:
            lo, hi = self._spans.get(path, (math.inf, -math.inf))
            self._spans[path] = (min(lo, float(t.min())), max(hi, float(t.max())))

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
        if path not in self._event_paths:
            self._event_paths.append(path)

    def log_arm(
        self,
        model: mujoco.MjModel,
        times: Sequence[float],
        qpos: np.ndarray,
        entity: str = "arm",
        string_tendon: str | None = "string",
    ) -> None:
        """Log the 3D arm: static geoms once per body, world poses of every body per sample.

        Parameters
        ----------
        model
            The compiled model the ``qpos`` rows belong to.
        times
            Sample times (s).
        qpos
            ``(T, nq)`` generalised positions.
        entity
            Root entity of the arm.
        string_tendon
            Name of a spatial tendon whose path is drawn as a line strip (``None``: none).
        """
        q = np.atleast_2d(np.asarray(qpos, dtype=float))
        t = self._times(times)
        if q.shape != (t.size, model.nq):
            raise ValueError(f"qpos must be ({t.size}, {model.nq}), got {q.shape}")
        data = mujoco.MjData(model)
        nb = model.nbody
        xpos = np.empty((t.size, nb, 3))
        xquat = np.empty((t.size, nb, 4))
        tendon = -1
        if string_tendon is not None:
            tendon = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, string_tendon)
        strips: list[np.ndarray] = []
        for k in range(t.size):
            data.qpos[:] = q[k]
            if tendon >= 0:
                mujoco.mj_fwdPosition(model, data)
                adr, num = data.ten_wrapadr[tendon], data.ten_wrapnum[tendon]
                pts = data.wrap_xpos.reshape(-1, 3)[adr : adr + num]
                keep = data.wrap_obj.ravel()[adr : adr + num] != -2  # -2 marks a pulley
                strips.append(pts[keep].copy())
            else:
                mujoco.mj_kinematics(model, data)
            xpos[k] = data.xpos
            xquat[k] = data.xquat
        key = id(model)
        first = key not in self._arm_models
        self._arm_models.add(key)
        geoms = []
        if first:
            for g in range(model.ngeom):
                arch = _geom_archetype(model, g)
                if arch is not None:
                    geoms.append((int(model.geom_bodyid[g]), g, arch))

        def op(stream: rr.RecordingStream) -> None:
            if first:
                stream.log(entity, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
                for body, g, arch in geoms:
                    base = entity if body == 0 else f"{entity}/{_body_name(model, body)}"
                    stream.log(f"{base}/geom_{g}", arch, static=True)
            if not t.size:
                return
            idx = [rr.TimeColumn(TIMELINE, duration=t)]
            for b in range(1, nb):
                stream.send_columns(
                    f"{entity}/{_body_name(model, b)}",
                    indexes=idx,
                    columns=rr.Transform3D.columns(
                        translation=xpos[:, b], quaternion=_wxyz_to_xyzw(xquat[:, b])
                    ),
                )
            if strips:
                stream.log(
                    f"{entity}/string",
                    rr.LineStrips3D.from_fields(colors=[[230, 230, 240]], radii=[0.0015]),
                    static=True,
                )
                stream.send_columns(
                    f"{entity}/string",
                    indexes=idx,
                    columns=rr.LineStrips3D.columns(strips=strips),
                )

        self._ops.append(op)
        self._has_arm = True

    # ------------------------------------------------------------------ output
    def blueprint(self) -> rrb.Blueprint:
        """The default blueprint: the 3D arm beside one time-series view per signal group."""
        groups: dict[str, list[str]] = {}
        for path in self._series_paths:
            parts = path.split("/")
            group = "/".join(parts[:2]) if len(parts) > 2 else parts[0]
            groups.setdefault(group, []).append(path)
        # each view lists its own series, so a group's view never repeats a subgroup's, and
        # its time axis spans that group's samples (a stage logged late in a long recording
        # is on screen without scrubbing)
        plots = [
            rrb.TimeSeriesView(
                name=g,
                origin="/",
                contents=[f"/{p}" for p in paths],
                axis_x=self._time_axis(paths),
            )
            for g, paths in groups.items()
        ]
        logs = [rrb.TextLogView(origin=f"/{p}", name=p) for p in self._event_paths]
        left: list = []
        if self._has_arm:
            left.append(rrb.Spatial3DView(origin="/arm", name="Tasrobot0"))
        left.extend(logs)
        right = [rrb.Grid(*plots)] if plots else []
        if left and right:
            root = rrb.Horizontal(rrb.Vertical(*left), *right, column_shares=[2, 3])
        elif left:
            root = rrb.Vertical(*left)
        elif right:
            root = right[0]
        else:
            root = rrb.Spatial3DView(origin="/")
        return rrb.Blueprint(root, collapse_panels=True)

    def _time_axis(self, paths: list[str]):
        spans = [self._spans[p] for p in paths if p in self._spans]
        if not spans:
            return None
        lo = min(a for a, _ in spans)
        hi = max(b for _, b in spans)
        if not hi > lo:
            return None
        start = rr.TimeRangeBoundary.absolute(seconds=lo)
        end = rr.TimeRangeBoundary.absolute(seconds=hi)
        return rrb.archetypes.TimeAxis(view_range=TimeRange(start=start, end=end))

    def stream_to(self, stream: rr.RecordingStream, *, final: bool = False) -> None:
        """Send what was logged since the last call to a live ``stream`` (a viewer over gRPC).

        Same entities as :meth:`save`. The blueprint goes out whenever the set of views
        changes, with its time axes following the data while the run goes (a fixed range
        taken mid-run would hide what comes later), and once more with ``final=True``,
        as :meth:`save` would write it.
        """
        ops = self._ops[self._streamed :]
        self._streamed = len(self._ops)
        for op in ops:
            op(stream)
        layout = (tuple(self._series_paths), tuple(self._event_paths), self._has_arm)
        if final or layout != self._streamed_layout:
            self._streamed_layout = layout
            spans = self._spans
            if not final:
                self._spans = {}  # no fixed time range while the data grows
            try:
                blueprint = self.blueprint()
            finally:
                self._spans = spans
            stream.send_blueprint(blueprint, make_active=True, make_default=True)

    def save(self, path: str | Path, *, overwrite: bool = False) -> Path:
        """Write the recording (with its default blueprint) to ``path`` and return it.

        Through :mod:`twin.files`: an existing file needs ``overwrite``; the recording is
        written beside it and renamed into place.
        """
        from twin.files import claim

        def write(tmp: Path) -> None:
            stream = rr.RecordingStream(self.app_id, recording_id=self.recording_id)
            stream.save(tmp, default_blueprint=self.blueprint())
            for op in self._ops:
                op(stream)
            stream.flush()
            stream.disconnect()

        with claim(path, overwrite=overwrite, what="recording") as target:
            return target.write_with(write)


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
        Sample times (s, float array) and the logged values (a list, one per sample).
    """
    values: list = []
    times: list[float] = []
    for chunk in store.stream().filter(content=entity, components=[component]):
        rb = chunk.to_record_batch()
        names = rb.schema.names
        values += rb.column(names.index(component)).to_pylist()
        ns = rb.column(names.index(TIMELINE)).cast("int64").to_numpy(zero_copy_only=False)
        times += list(ns * 1e-9)
    order = np.argsort(times, kind="stable")
    return np.asarray(times)[order], [values[i] for i in order]

"""The arm's geometry as plain records, for drawing it (§2.1: the manipulator's links).

Read from the compiled MJCF (``models/*.xml``), so a drawing shows the model the twin
runs and nothing above ``twin/`` needs MuJoCo:

- :func:`geom_shapes` - every geom's shape, size, colour, body and pose in its body's
  frame (a mesh's vertices already placed in that frame);
- :func:`body_poses` - every body's world pose for a sequence of generalised positions,
  and the gripper string's path through the links (§2.1's string-and-pulley gripper);
- :func:`site_positions` - a site's world path, with offsets added to the DC joints
  (where a planned pose differs from the executed one).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from thesis import DC_JOINTS

__all__ = ["BodyPoses", "GeomShape", "body_names", "body_poses", "geom_shapes", "site_positions"]

#: A wrap point of this object id in ``wrap_obj`` marks a pulley, not a point of the path.
_PULLEY = -2


@dataclass(frozen=True)
class GeomShape:
    """One geom of the model, in its body's frame (lengths in m)."""

    geom: int  #: index of the geom in the model
    body: int  #: index of its body (0: the world)
    kind: str  #: ``box``, ``sphere``, ``ellipsoid``, ``cylinder``, ``capsule``, ``mesh``, ...
    size: np.ndarray  #: MuJoCo's size: half-sizes, or radius and half-length (m)
    pos: np.ndarray  #: centre in the body frame (m)
    quat: np.ndarray  #: orientation in the body frame, (w, x, y, z)
    rotation: np.ndarray  #: the same orientation as a 3x3 matrix
    rgba: tuple[float, float, float, float]  #: colour, 0..1 (the material's when it has one)
    vertices: np.ndarray | None = None  #: a mesh's vertices in the body frame (m)
    faces: np.ndarray | None = None  #: a mesh's triangles (vertex indices)


@dataclass(frozen=True)
class BodyPoses:
    """Every body's world pose at each of ``T`` generalised positions (m, unit quaternions)."""

    xpos: np.ndarray  #: ``(T, nbody, 3)`` positions (m)
    xquat: np.ndarray  #: ``(T, nbody, 4)`` orientations, (w, x, y, z)
    string: list[np.ndarray]  #: per sample, the string's path ``(n, 3)`` (m); [] if not asked


def _kind(gtype: int) -> str:
    return mujoco.mjtGeom(gtype).name.removeprefix("mjGEOM_").lower()


def _rotation(quat: np.ndarray) -> np.ndarray:
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, quat)
    return rot.reshape(3, 3)


def _mesh(model: mujoco.MjModel, geom: int, rot: np.ndarray, pos: np.ndarray):
    """A mesh geom's vertices placed in its body's frame, and its triangles."""
    mesh = model.geom_dataid[geom]
    v0, nv = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
    f0, nf = model.mesh_faceadr[mesh], model.mesh_facenum[mesh]
    return model.mesh_vert[v0 : v0 + nv] @ rot.T + pos, model.mesh_face[f0 : f0 + nf].copy()


def geom_shapes(model: mujoco.MjModel) -> list[GeomShape]:
    """Every geom of ``model``, in model order.

    Parameters
    ----------
    model
        The compiled model (``Arm.model``).

    Returns
    -------
    list of GeomShape
        Shape, size (m), pose in its body's frame (m), colour (0..1) of each geom.
    """
    shapes = []
    for g in range(model.ngeom):
        kind = _kind(int(model.geom_type[g]))
        pos = model.geom_pos[g].copy()
        quat = model.geom_quat[g].copy()
        rot = _rotation(model.geom_quat[g])
        mat = model.geom_matid[g]
        rgba = model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[g]
        verts, faces = _mesh(model, g, rot, pos) if kind == "mesh" else (None, None)
        shapes.append(
            GeomShape(
                geom=g,
                body=int(model.geom_bodyid[g]),
                kind=kind,
                size=model.geom_size[g].copy(),
                pos=pos,
                quat=quat,
                rotation=rot,
                rgba=tuple(float(c) for c in rgba),
                vertices=verts,
                faces=faces,
            )
        )
    return shapes


def body_names(model: mujoco.MjModel) -> list[str]:
    """Each body's name, by index (``body_<i>`` for an unnamed one).

    Parameters
    ----------
    model
        The compiled model.

    Returns
    -------
    list of str
        ``nbody`` names; index 0 is the world.
    """
    out = []
    for b in range(model.nbody):
        out.append(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or f"body_{b}")
    return out


def body_poses(
    model: mujoco.MjModel, qpos: np.ndarray, string_tendon: str | None = None
) -> BodyPoses:
    """Every body's world pose at each row of ``qpos``, and the string's path when named.

    Parameters
    ----------
    model
        The compiled model (a scratch ``MjData`` is used; no twin is touched).
    qpos
        ``(T, nq)`` generalised positions (rad, m).
    string_tendon
        Name of a spatial tendon whose path (pulleys left out) is returned per sample;
        ``None`` or a name the model lacks: none.

    Returns
    -------
    BodyPoses
        Positions (m) and orientations (w, x, y, z) of every body, and the string's path.

    Raises
    ------
    ValueError
        ``qpos`` is not ``(T, nq)``.
    """
    q = np.atleast_2d(np.asarray(qpos, dtype=float))
    if q.ndim != 2 or q.shape[1] != model.nq:
        raise ValueError(f"qpos must be (T, {model.nq}), got {q.shape}")
    data = mujoco.MjData(model)
    xpos = np.empty((q.shape[0], model.nbody, 3))
    xquat = np.empty((q.shape[0], model.nbody, 4))
    tendon = -1
    if string_tendon is not None:
        tendon = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, string_tendon)
    strips: list[np.ndarray] = []
    for k in range(q.shape[0]):
        data.qpos[:] = q[k]
        if tendon >= 0:
            mujoco.mj_fwdPosition(model, data)
            strips.append(_tendon_path(data, tendon))
        else:
            mujoco.mj_kinematics(model, data)
        xpos[k] = data.xpos
        xquat[k] = data.xquat
    return BodyPoses(xpos=xpos, xquat=xquat, string=strips)


def _tendon_path(data: mujoco.MjData, tendon: int) -> np.ndarray:
    """The wrap points of ``tendon`` after ``mj_fwdPosition``, pulleys left out (m)."""
    adr, num = data.ten_wrapadr[tendon], data.ten_wrapnum[tendon]
    pts = data.wrap_xpos.reshape(-1, 3)[adr : adr + num]
    keep = data.wrap_obj.ravel()[adr : adr + num] != _PULLEY
    return pts[keep].copy()


def site_positions(
    model: mujoco.MjModel,
    qpos: np.ndarray,
    site: str,
    offsets_rad: np.ndarray | None = None,
    joints: Sequence[str] = DC_JOINTS,
) -> np.ndarray:
    """World positions of ``site`` at each row of ``qpos``, with offsets on ``joints``.

    Parameters
    ----------
    model
        The compiled model.
    qpos
        ``(T, nq)`` generalised positions (rad, m).
    site
        Name of an MJCF site (e.g. the jaws' centre).
    offsets_rad
        ``(T, len(joints))`` angles (rad) added to ``joints`` before the kinematics; a row
        with a non-finite entry gives NaN. ``None``: no offsets.
    joints
        The hinge joints the offsets apply to (default the DC joints).

    Returns
    -------
    numpy.ndarray
        ``(T, 3)`` positions (m).

    Raises
    ------
    ValueError
        The model has no such site.
    """
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
    if sid < 0:
        raise ValueError(f"the model has no site {site!r}")
    q = np.atleast_2d(np.asarray(qpos, dtype=float))
    adr = np.array([model.jnt_qposadr[model.joint(j).id] for j in joints])
    off = np.zeros((q.shape[0], adr.size)) if offsets_rad is None else offsets_rad
    data = mujoco.MjData(model)
    out = np.full((q.shape[0], 3), np.nan)
    for k in range(q.shape[0]):
        if not np.all(np.isfinite(off[k])):
            continue
        data.qpos[:] = q[k]
        data.qpos[adr] += off[k]
        mujoco.mj_kinematics(model, data)
        out[k] = data.site_xpos[sid]
    return out

"""Variants of the twin for sweeps: the MJCF with physical parameters scaled (§4.1, §5.6).

A study of how identification or the compensated loop depends on the plant (more
friction, a heavier link, another motor, a noisier pot, §4.1's dead-space and §5.6's
inertia variation) needs twins whose MJCF differs from ``models/scene.xml`` by known
factors. :func:`scaled_model` edits a copy of the scene with ``mujoco.MjSpec`` and
compiles it (an unedited spec compiles bit for bit to the model ``from_xml_path`` gives,
so all-ones factors reproduce the nominal twin exactly); :func:`variant_mjcf` writes that
MJCF to a file, so a variant's twin has an MJCF of its own (`twin.arm.Arm.model_path`,
which identification records carry and the grey-box and the true linear model start
from); :func:`build_twin` makes a :class:`twin.system.Twin` on it and optionally adds
measurement noise on the arm pots.

Factors (:class:`PlantScales`), each a scale on the MJCF's own numbers:

``friction``
    The DC joints' dry friction: the ``dcmotor`` LuGre Coulomb and static levels
    (``biasprm[3:5]``) and the peak of each ``static_profile_<joint>`` numeric (the
    position-dependent tight spot of ``twin.arm``'s addition 3), so the dead-space scales.
``link_mass``
    Mass (and so, with inertia from the geoms, the inertia) of every geom of the moving
    links, the body column and everything it carries.
``armature``
    The DC motors' rotor inertia (``dcmotor armature``).
``motor_constant``
    The DC motors' torque and back-emf constant K (``gainprm[1]``).

Sensor noise (decision): ``sensor_noise_v`` is white Gaussian noise (V RMS, seeded) added
to the arm pots 6-8 at the Lab Master's multiplexer, i.e. to what the host measures; the
servo loop's own pot signal on the analog board stays clean (the pot wiper itself is
smooth, the noise of a lab set-up is picked up on the long cable to the Lab Master).
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from twin.arm import add_drive_delay
from twin.labmaster import ARM_POT_CHANNELS
from twin.mjcf.editor import DC_JOINTS, Edit, edited_spec
from twin.mjcf.paths import scene_path

__all__ = [
    "PlantScales",
    "SCALE_RANGE",
    "NOISE_RANGE_V",
    "scaled_model",
    "scaled_spec",
    "scale_edits",
    "variant_mjcf",
    "build_twin",
]

#: Allowed range of every scale factor (a tenth to ten times the MJCF's value).
SCALE_RANGE = (0.1, 10.0)
#: Allowed range of the pot noise, V RMS (the ADC's LSB is 4.9 mV).
NOISE_RANGE_V = (0.0, 1.0)


@dataclass(frozen=True)
class PlantScales:
    """Scale factors on the MJCF's physical parameters (see the module docstring)."""

    friction: float = 1.0
    link_mass: float = 1.0
    armature: float = 1.0
    motor_constant: float = 1.0

    def __post_init__(self) -> None:
        lo, hi = SCALE_RANGE
        for f in fields(self):
            value = getattr(self, f.name)
            if not (isinstance(value, int | float) and lo <= value <= hi):
                raise ValueError(f"{f.name} scale must be in {lo:g}..{hi:g}, got {value!r}")

    @property
    def nominal(self) -> bool:
        """True when every factor is 1 (the model of ``models/scene.xml``)."""
        return all(v == 1.0 for v in asdict(self).values())


#: Each factor of :class:`PlantScales` and the editor's quantity it scales on every DC joint.
_QUANTITIES = {
    "friction": ("coulomb", "static"),
    "link_mass": ("link_mass",),
    "armature": ("armature",),
    "motor_constant": ("motor_constant",),
}


def scale_edits(scales: PlantScales) -> list[Edit]:
    """The changes of ``scales`` in the editor's vocabulary (:mod:`twin.mjcf.editor`).

    Parameters
    ----------
    scales : PlantScales
        The factors.

    Returns
    -------
    list of Edit
        The factors other than 1, on every DC joint (``link_mass`` on the body joint: the
        body column and everything it carries).
    """
    out = []
    for name, quantities in _QUANTITIES.items():
        factor = getattr(scales, name)
        if factor == 1.0:
            continue
        joints = ("body",) if name == "link_mass" else DC_JOINTS
        out += [Edit(q, j, scale=factor) for j in joints for q in quantities]
    return out


def scaled_spec(scales: PlantScales | None = None, path: str | Path | None = None):
    """The scene's ``MjSpec`` with ``scales`` applied (a fresh spec on every call).

    Parameters
    ----------
    scales : PlantScales, optional
        The factors (default all 1).
    path : path, optional
        The MJCF (default ``models/scene.xml``).

    Returns
    -------
    mujoco.MjSpec
        The edited spec (not compiled).
    """
    return edited_spec(scale_edits(scales if scales is not None else PlantScales()), path)


def scaled_model(scales: PlantScales | None = None, path: str | Path | None = None):
    """The scene's ``MjModel`` with ``scales`` applied (a fresh model on every call).

    Parameters
    ----------
    scales, path
        As `scaled_spec`.

    Returns
    -------
    mujoco.MjModel
        The compiled model.
    """
    return scaled_spec(scales, path).compile()


def variant_mjcf(scales: PlantScales | None = None) -> Path:
    """An MJCF file of the scene with ``scales`` applied: ``models/scene.xml`` itself for
    nominal scales, else one self-contained file per variant in the temporary directory.

    The file is named by a hash of its text and written atomically, so the runs of a
    sweep (worker processes on one machine included) share one file per variant, and a
    file found there is that variant. MuJoCo writes numbers to 6 significant digits, so it
    compiles to :func:`scaled_model` within 1e-5 relative; the twin of :func:`build_twin`
    runs on the exact compiled spec and reports this file as its `model_path`.
    """
    scales = scales if scales is not None else PlantScales()
    return scene_path() if scales.nominal else _write_variant(scaled_spec(scales))


def _write_variant(spec) -> Path:
    spec.compile()  # to_xml writes the compiled spec
    text = spec.to_xml()
    folder = Path(tempfile.gettempdir()) / "tasrobot-variants"
    folder.mkdir(exist_ok=True)
    path = folder / f"{hashlib.sha256(text.encode()).hexdigest()[:24]}.xml"
    if not path.is_file():
        tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
        tmp.write_text(text)
        os.replace(tmp, path)
    return path


def _noisy(source, sigma_v: float, rng: np.random.Generator):
    normal = rng.standard_normal

    def read() -> float:
        return source() + sigma_v * float(normal())

    return read


def build_twin(
    scales: PlantScales | None = None,
    *,
    sensor_noise_v: float = 0.0,
    noise_seed: int = 0,
    **twin_kwargs,
):
    """A :class:`twin.system.Twin` on :func:`scaled_model` (its `model_path` the
    :func:`variant_mjcf` file), with pot noise if asked for.

    ``twin_kwargs`` go to ``Twin`` (``fixture``, ``seed``, ...). ``sensor_noise_v`` (V
    RMS, in ``NOISE_RANGE_V``) is drawn from ``numpy.random.default_rng(noise_seed)``.
    """
    from twin.system import Twin

    lo, hi = NOISE_RANGE_V
    if not lo <= float(sensor_noise_v) <= hi:
        raise ValueError(f"sensor_noise_v must be in {lo:g}..{hi:g} V, got {sensor_noise_v!r}")
    scales = scales if scales is not None else PlantScales()
    spec = scaled_spec(scales)
    path = scene_path() if scales.nominal else _write_variant(spec)
    twin = Twin(model_path=path, model=add_drive_delay(spec).compile(), **twin_kwargs)
    if sensor_noise_v > 0.0:
        rng = np.random.default_rng(noise_seed)
        lab = twin.labmaster
        for ch in ARM_POT_CHANNELS.values():
            lab.set_source(ch, _noisy(lab.source(ch), float(sensor_noise_v), rng))
    return twin

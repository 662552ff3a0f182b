"""Variants of the twin for sweeps: the MJCF with physical parameters changed (§4.1, §5.6).

A study of how identification or the compensated loop depends on the plant (more
friction, a heavier link, another motor, a noisier pot, §4.1's dead-space and §5.6's
inertia variation) needs twins whose MJCF differs from ``models/scene.xml`` by known
factors. A variant is a :class:`twin.modelling.altered.PlantChanges` (the one vocabulary
of changes, applied by the MJCF's one editor; a sweep's variants change all DC joints at
once, :data:`twin.modelling.altered.ALL_JOINTS`); an unedited spec compiles bit for bit
to the model ``from_xml_path`` gives, so nominal changes reproduce the nominal twin
exactly. :func:`variant_mjcf` writes the variant's MJCF to a file, so a variant's twin
has an MJCF of its own (`twin.arm.Arm.model_path`, which identification records carry
and the grey-box and the true linear model start from); :func:`build_twin` makes a
:class:`twin.system.Twin` on it and optionally adds measurement noise on the arm pots.

Sensor noise (decision): ``sensor_noise_v`` is white Gaussian noise (V RMS, seeded) added
to the arm pots 6-8 at the Lab Master's multiplexer, i.e. to what the host measures; the
servo loop's own pot signal on the analog board stays clean (the pot wiper itself is
smooth, the noise of a lab set-up is picked up on the long cable to the Lab Master).
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import numpy as np

from twin.arm import add_drive_delay
from twin.labmaster import ARM_POT_CHANNELS
from twin.mjcf.paths import scene_path
from twin.modelling.altered import PlantChanges, altered_spec

__all__ = ["NOISE_RANGE_V", "variant_mjcf", "build_twin"]

#: Allowed range of the pot noise, V RMS (the ADC's LSB is 4.9 mV).
NOISE_RANGE_V = (0.0, 1.0)


def variant_mjcf(changes: PlantChanges | None = None) -> Path:
    """An MJCF file of the scene with ``changes`` applied: ``models/scene.xml`` itself for
    nominal changes, else one self-contained file per variant in the temporary directory.

    The file is named by a hash of its text and written atomically, so the runs of a
    sweep (worker processes on one machine included) share one file per variant, and a
    file found there is that variant. MuJoCo writes numbers to 6 significant digits, so it
    compiles to the edited spec's model within 1e-5 relative; the twin of
    :func:`build_twin` runs on the exact compiled spec and reports this file as its
    `model_path`.

    Parameters
    ----------
    changes : PlantChanges, optional
        The variant (default: none).

    Returns
    -------
    Path
        The variant's MJCF file.
    """
    changes = changes if changes is not None else PlantChanges()
    return scene_path() if changes.nominal else _write_variant(altered_spec(changes))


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
    changes: PlantChanges | None = None,
    *,
    sensor_noise_v: float = 0.0,
    noise_seed: int = 0,
    **twin_kwargs,
):
    """A :class:`twin.system.Twin` on the scene with ``changes`` applied (its `model_path`
    the :func:`variant_mjcf` file), with pot noise if asked for.

    Parameters
    ----------
    changes : PlantChanges, optional
        The variant (default: none).
    sensor_noise_v : float
        Pot noise, V RMS (in ``NOISE_RANGE_V``), drawn from
        ``numpy.random.default_rng(noise_seed)``.
    noise_seed : int
        The noise's seed.
    **twin_kwargs
        To ``Twin`` (``fixture``, ``seed``, ...).

    Returns
    -------
    twin.system.Twin
        The twin.
    """
    from twin.system import Twin

    lo, hi = NOISE_RANGE_V
    if not lo <= float(sensor_noise_v) <= hi:
        raise ValueError(f"sensor_noise_v must be in {lo:g}..{hi:g} V, got {sensor_noise_v!r}")
    changes = changes if changes is not None else PlantChanges()
    spec = altered_spec(changes)
    path = scene_path() if changes.nominal else _write_variant(spec)
    twin = Twin(model_path=path, model=add_drive_delay(spec).compile(), **twin_kwargs)
    if sensor_noise_v > 0.0:
        rng = np.random.default_rng(noise_seed)
        lab = twin.labmaster
        for ch in ARM_POT_CHANNELS.values():
            lab.set_source(ch, _noisy(lab.source(ch), float(sensor_noise_v), rng))
    return twin

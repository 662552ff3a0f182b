"""The calibrated numbers into the MJCF text, and candidate scenes to measure (§4.1, §5.4).

`render` replaces one DC joint's ``<dcmotor>`` element and its
``<numeric name="static_profile_<joint>">`` in the text of ``models/tasrobot0.xml`` with
a `calibration.parameters.MotorParams`, to :data:`PLACES` significant figures (the rest
of the file is left byte for byte). `candidate_scene` puts a text beside a copy of the
scene in a folder, so every experiment loads a candidate the way it loads the project's
model. `write_model` writes the result through the project's one file policy
(`files.write_text`: refused without ``overwrite`` when the file exists, written
whole to a temporary and renamed into place).
"""

from __future__ import annotations

import re
from pathlib import Path

from calibration.parameters import MotorParams
from files import write_text
from twin.mjcf.paths import scene_path

__all__ = ["PLACES", "candidate_scene", "model_text", "render", "write_model"]

#: Significant figures of every calibrated number in the MJCF.
PLACES = 6


def model_text() -> str:
    """The text of the project's ``tasrobot0.xml`` (beside ``models/scene.xml``)."""
    return (scene_path().parent / "tasrobot0.xml").read_text()


def _g(x: float) -> str:
    return f"{x:.{PLACES}g}"


def _element(text: str, pattern: str, what: str) -> re.Match:
    """The one match of ``pattern`` in ``text``; ValueError naming ``what`` otherwise."""
    found = list(re.finditer(pattern, text, flags=re.S))
    if len(found) != 1:
        raise ValueError(f"the model text has no single {what}")
    return found[0]


def render(text: str, joint: str, q: MotorParams) -> str:
    """``text`` with ``joint``'s ``dcmotor`` and static profile set to ``q``.

    The element's ``ctrlrange`` (the drive's rails, a model number the calibration does
    not choose) is kept as the text has it.

    Parameters
    ----------
    text : str
        The text of ``tasrobot0.xml``.
    joint : str
        The DC joint.
    q : MotorParams
        Its new numbers (Ω, H, N·m/A, kg·m², N·m·s/rad, the LuGre constants, the profile).

    Returns
    -------
    str
        The new text, every other byte as it was.
    """
    old = _element(text, rf'<dcmotor name="{joint}" .*?/>', f"<dcmotor name='{joint}'>")
    rails = re.search(r'ctrlrange="([^"]*)"', old.group(0))
    if rails is None:
        raise ValueError(f"the model's <dcmotor name='{joint}'> has no ctrlrange")
    k = _g(q.k_nm_per_a)
    motor = (
        f'<dcmotor name="{joint}" ctrlrange="{rails.group(1)}" joint="{joint}" '
        f'gear="{q.gear:g}" resistance="{_g(q.r_ohm)}"\n             motorconst="{k} {k}" '
        f'inductance="{_g(q.inductance_h)} 0"\n'
        f'             armature="{_g(q.armature)}" damping="{_g(q.damping)}"\n'
        f'             lugre="{" ".join(_g(x) for x in q.lugre)}"/>'
    )
    text = text[: old.start()] + motor + text[old.end() :]
    what = f"<numeric name='static_profile_{joint}'>"
    old = _element(text, rf'<numeric name="static_profile_{joint}" [^>]*/>', what)
    numeric = (
        f'<numeric name="static_profile_{joint}" data="{" ".join(_g(x) for x in q.profile)}"/>'
    )
    return text[: old.start()] + numeric + text[old.end() :]


def candidate_scene(text: str, folder: Path) -> Path:
    """Write ``text`` as ``tasrobot0.xml`` beside a copy of the scene in ``folder``; the
    scene's path (what `twin.arm.Arm` and `twin.system.Twin` load)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "tasrobot0.xml").write_text(text)
    scene = folder / "scene.xml"
    scene.write_text(scene_path().read_text())
    return scene


def write_model(path: Path, text: str, *, overwrite: bool) -> Path:
    """Write ``text`` to ``path`` under the project's file policy (`files`)."""
    return write_text(path, text, overwrite=overwrite, what="MJCF")

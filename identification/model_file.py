"""An identified model that outlives the run: a JSON file and a MATLAB ``.mat`` (§4.7,
eq. 5.1-1).

``tasrobot identify --save MODEL.json --mat MODEL.mat`` writes the reported black-box
model of one joint (the thesis's class ``k/(s(T3 s+1)(T4 s+1))``, fitted as
:mod:`identification.workflow` does) in transfer-function and state-space form, discrete
and continuous, with the covariance of ``(k, ln T3, ln T4)`` where the fit gave one, the
record it came from (its SHA-256 over the codes and conditions), the MJCF it was measured
on, the settings and the project's version. :func:`save` writes it (JSON, or a ``.mat``
by the name); :func:`load` reads the JSON back as a :class:`SavedModel` whose
:meth:`SavedModel.transfer_function` and :meth:`SavedModel.state_space` are ``control``
objects; ``scipy.io.loadmat`` reads the
``.mat`` into the same matrices.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import control
import numpy as np
import scipy.io

from identification.arx import ArxModel
from records import Record

if TYPE_CHECKING:
    from identification.record_file import ExperimentRecord
    from identification.result import IdentificationResult

__all__ = [
    "FORMAT",
    "ModelForm",
    "SavedModel",
    "from_result",
    "load",
    "record_sha256",
    "save",
]

#: The ``format`` key of a model file; a file without it is not one.
FORMAT = "tasrobot-model/1"
#: The model class the file holds (eq. 5.1-1 without the numerator's zeros).
MODEL_CLASS = "k/(s(T3 s+1)(T4 s+1))"


@dataclass(frozen=True)
class ModelForm(Record):
    """One model in transfer-function (descending powers) and state-space form."""

    num: list[float]
    den: list[float]
    A: list[list[float]]
    B: list[list[float]]
    C: list[list[float]]
    D: list[list[float]]


@dataclass(frozen=True)
class SavedModel(Record):
    """A model file's content (:data:`FORMAT`)."""

    format: str
    joint: str
    model_class: str
    dt_s: float
    k: float
    T3_s: float | None
    T4_s: float | None
    wn_rad_s: float | None
    zeta: float | None
    continuous: ModelForm
    discrete: ModelForm
    covariance_k_lnT3_lnT4: list[list[float]] | None
    record_sha256: str
    record_path: str | None
    mjcf_path: str | None
    settings: dict
    project_version: str

    def transfer_function(self, *, discrete: bool = False) -> control.TransferFunction:
        """G(s), or G(z) with ``discrete=True`` (``dt = dt_s``)."""
        form = self.discrete if discrete else self.continuous
        return control.tf(form.num, form.den, self.dt_s if discrete else 0)

    def arx(self) -> ArxModel:
        """G(z) as an :class:`identification.arx.ArxModel` (eq. 4.3-8's parametrisation)."""
        num = np.trim_zeros(np.asarray(self.discrete.num, dtype=float), "f")
        den = np.asarray(self.discrete.den, dtype=float)
        num, den = num / den[0], den / den[0]
        nk = den.size - num.size
        if nk < 1 or num.size == 0:
            raise ValueError("the discrete model must be strictly proper to simulate on a record")
        return ArxModel(b=num, a=-den[1:], dt=self.dt_s, nk=nk)

    def state_space(self, *, discrete: bool = False) -> control.StateSpace:
        """The state-space form of :meth:`transfer_function`."""
        form = self.discrete if discrete else self.continuous
        arrays = (np.asarray(m, dtype=float) for m in (form.A, form.B, form.C, form.D))
        return control.ss(*arrays, self.dt_s if discrete else 0)


def _form(g: control.TransferFunction) -> ModelForm:
    """``g`` as a :class:`ModelForm` (its state-space form by python-control's tf2ss)."""
    num, den = (np.asarray(p[0][0], dtype=float).tolist() for p in (g.num, g.den))
    ss = control.ss(g)
    a, b, c, d = (np.asarray(m, dtype=float).tolist() for m in (ss.A, ss.B, ss.C, ss.D))
    return ModelForm(num, den, a, b, c, d)


def record_sha256(record: ExperimentRecord) -> str:
    """SHA-256 of a record's codes and conditions (the same record, the same hash).

    Parameters
    ----------
    record
        The experiment record.

    Returns
    -------
    str
        Hex digest over the input and output codes (int32, little-endian) and the
        conditions' JSON with sorted keys.
    """
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(record.input_codes, dtype="<i4").tobytes())
    h.update(np.ascontiguousarray(record.output_codes, dtype="<i4").tobytes())
    h.update(json.dumps(record.meta(), sort_keys=True).encode())
    return h.hexdigest()


def _project_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("tasrobot-twin")
    except PackageNotFoundError:
        return "unknown"


def from_result(result: IdentificationResult, *, record_path: str | None = None) -> SavedModel:
    """The reported black-box model of ``result`` as a :class:`SavedModel`.

    Parameters
    ----------
    result
        One joint's identification (:func:`identification.workflow.analyse_record`).
    record_path
        The file the record was read from, if any.

    Returns
    -------
    SavedModel
        G(s) as reported (``result.continuous``), G(z) (``result.discrete``), k, T3, T4
        (s; None for a complex pair, then ωn (rad/s) and ζ), the covariance where the fit
        gave one.
    """
    gd = result.discrete.tf()
    cov = None
    if result.assessment is not None and result.assessment.uncertainty.covariance is not None:
        cov = np.asarray(result.assessment.uncertainty.covariance, dtype=float).tolist()
    model_path = result.record.twin_parameters.get("model_path")
    return SavedModel(
        format=FORMAT,
        joint=result.joint,
        model_class=MODEL_CLASS,
        dt_s=float(gd.dt),
        k=float(result.form.k),
        T3_s=result.form.T3,
        T4_s=result.form.T4,
        wn_rad_s=result.form.wn,
        zeta=result.form.zeta,
        continuous=_form(result.continuous),
        discrete=_form(gd),
        covariance_k_lnT3_lnT4=cov,
        record_sha256=record_sha256(result.record),
        record_path=record_path,
        mjcf_path=None if model_path is None else str(model_path),
        settings=result.settings.to_dict(),
        project_version=_project_version(),
    )


def save(model: SavedModel, path: str | Path, *, overwrite: bool = False) -> Path:
    """Write ``model`` to ``path`` (the file policy of :mod:`files`): a ``.mat`` as MATLAB
    v5 (:func:`_mat_content`'s matrices), any other name as the JSON that :func:`load`
    reads.

    Parameters
    ----------
    model
        The model to save.
    path
        Target file.
    overwrite
        Replace an existing file.

    Returns
    -------
    Path
        The file written.
    """
    from files import write_bytes, write_text

    if Path(path).suffix.lower() != ".mat":
        text = json.dumps(model.to_dict(), indent=2) + "\n"
        return write_text(path, text, overwrite=overwrite, what="model file")
    buf = io.BytesIO()
    scipy.io.savemat(buf, _mat_content(model))
    return write_bytes(path, buf.getvalue(), overwrite=overwrite, what="MATLAB model file")


def _mat_content(model: SavedModel) -> dict:
    """The ``.mat``'s variables: ``num``/``den``/``A``..``D`` of G(s), ``numd``/``dend``/
    ``Ad``..``Dd`` of G(z), ``Ts``, ``k``, ``T3``, ``T4`` (NaN for a complex pair),
    ``covariance`` (empty without one), ``joint`` and ``record_sha256``."""
    c, d = model.continuous, model.discrete
    cov = model.covariance_k_lnT3_lnT4
    content = {name: np.asarray(getattr(c, name)) for name in ("num", "den", "A", "B", "C", "D")}
    for name in ("num", "den", "A", "B", "C", "D"):
        content[name + "d"] = np.asarray(getattr(d, name))
    content.update(
        Ts=model.dt_s,
        k=model.k,
        T3=np.nan if model.T3_s is None else model.T3_s,
        T4=np.nan if model.T4_s is None else model.T4_s,
        covariance=np.zeros((0, 0)) if cov is None else np.asarray(cov),
        joint=model.joint,
        record_sha256=model.record_sha256,
    )
    return content


def _form_from(d, path, name: str) -> ModelForm:
    """One model form (``continuous`` or ``discrete``): six numeric arrays, all finite."""
    if not isinstance(d, dict):
        raise ValueError(f"{path}: field '{name}' must be an object of num, den, A, B, C and D")
    for key in ("num", "den", "A", "B", "C", "D"):
        if key not in d:
            raise ValueError(f"{path}: field '{name}.{key}' is missing")
        try:
            values = np.asarray(d[key], dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{path}: field '{name}.{key}' is not a numeric array") from None
        if not np.all(np.isfinite(values)):
            raise ValueError(f"{path}: field '{name}.{key}' has a non-finite value")
    extra = sorted(set(d) - {"num", "den", "A", "B", "C", "D"})
    if extra:
        raise ValueError(f"{path}: unknown field '{name}.{extra[0]}'")
    return ModelForm(*(d[k] for k in ("num", "den", "A", "B", "C", "D")))


def _number(value, *, optional: bool = False) -> bool:
    """Whether ``value`` is a finite JSON number (or null, if ``optional``)."""
    if value is None:
        return optional
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


#: Each scalar field of a model file: what it must be, and the test.
_FIELD_CHECKS = {
    "model_class": (f"{MODEL_CLASS!r}", lambda v: v == MODEL_CLASS),
    "dt_s": ("a sampling interval > 0 s", lambda v: _number(v) and v > 0),
    "k": ("a finite number", _number),
    "T3_s": ("a time constant in s or null", lambda v: _number(v, optional=True)),
    "T4_s": ("a time constant in s or null", lambda v: _number(v, optional=True)),
    "wn_rad_s": ("a finite number or null", lambda v: _number(v, optional=True)),
    "zeta": ("a finite number or null", lambda v: _number(v, optional=True)),
    "record_sha256": ("a text", lambda v: isinstance(v, str)),
    "record_path": ("a text or null", lambda v: v is None or isinstance(v, str)),
    "mjcf_path": ("a text or null", lambda v: v is None or isinstance(v, str)),
    "settings": ("an object", lambda v: isinstance(v, dict)),
    "project_version": ("a text", lambda v: isinstance(v, str)),
}


def _check_fields(d: dict, path) -> None:
    """Every field of :class:`SavedModel` present, none unknown, each of its kind."""
    from thesis import DC_JOINTS

    names = list(SavedModel.__dataclass_fields__)
    for name in names:
        if name not in d:
            raise ValueError(f"{path}: field '{name}' is missing")
    extra = sorted(set(d) - set(names))
    if extra:
        raise ValueError(f"{path}: unknown field '{extra[0]}'")
    if d["joint"] not in DC_JOINTS:
        raise ValueError(
            f"{path}: field 'joint' must be one of {', '.join(DC_JOINTS)}, got {d['joint']!r}"
        )
    for name, (kind, ok) in _FIELD_CHECKS.items():
        if not ok(d[name]):
            raise ValueError(f"{path}: field '{name}' must be {kind}, got {d[name]!r}")
    cov = d["covariance_k_lnT3_lnT4"]
    if cov is not None:
        try:
            ok = np.asarray(cov, dtype=float).shape == (3, 3) and np.all(np.isfinite(cov))
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ValueError(
                f"{path}: field 'covariance_k_lnT3_lnT4' must be a 3 x 3 array of finite "
                "numbers or null"
            )


def load(path: str | Path) -> SavedModel:
    """Read a JSON model file written by :func:`save`.

    Parameters
    ----------
    path
        A ``.json`` model file.

    Returns
    -------
    SavedModel
        Its content; ValueError naming the file and the field when it is not one.
    """
    from files import read_text

    text = read_text(path, what="model file")
    try:
        d = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(
            f"{path}, line {exc.lineno}: not a model file: not JSON at column {exc.colno} "
            f"({exc.msg.lower()})"
        ) from None
    if not isinstance(d, dict):
        raise ValueError(f"{path}: not a model file (a JSON {type(d).__name__}, not an object)")
    if d.get("format") != FORMAT:
        raise ValueError(f"{path}: not a model file (its field 'format' is not {FORMAT!r})")
    _check_fields(d, path)
    fields = dict(d)
    for name in ("continuous", "discrete"):
        fields[name] = _form_from(d[name], path, name)
    return SavedModel(**fields)

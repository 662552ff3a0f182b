"""The identification experiment record (thesis §4.5; SYSID2's SYSIO.DAT and SYSID.DAT).

SYSID2 kept the input/output code pairs in ``SYSIO.DAT`` and the conditions (level V1,
clock, sampling interval, date and time) in ``SYSID.DAT``. :class:`ExperimentRecord` holds
both plus what the twin adds (joint, channels, rotation, output limit, whether the limit
stopped the run, and the twin's parameters) and saves to one file.

File format (``.npz``, numpy's zip of arrays, read with ``numpy.load(allow_pickle=False)``):

``format``
    0-d string array, ``"tasrobot-identification-record/1"``.
``input_codes``, ``output_codes``
    ``int32`` arrays of equal length: the Lab Master DAC codes sent (PRBS) and the ADC
    codes sampled from the joint pot, pair ``k`` as SYSID2's ``X(k), Y(k)`` (the sample
    ``y_k`` is converted before ``x_k`` is output at the same clock).
``meta``
    0-d string array holding a JSON object with every other field of
    :class:`ExperimentRecord` (``joint``, ``clock_us``, ``interval_clocks``, ``level_v``,
    ``rotation``, ``requested_samples``, ``output_limit_code``, ``stopped_by_limit``,
    ``dac_channel``, ``adc_channel``, ``date_utc`` (ISO 8601), ``twin_parameters``).

CSV (what a real bench logs; :func:`load_csv`, read only): a header line
``time_s,input_code,output_code`` then one row per sample — the clock instant (s, uniform
to the microsecond), the DAC code sent at it and the ADC code converted just before it
(SYSID2's ``X(k), Y(k)``); lines starting with ``#`` are comments. The joint is given by
the caller, the level is taken from the largest input code.

An existing file is never overwritten unless ``overwrite=True`` (SYSID2 opened its files
``STATUS='NEW'``, which fails if they exist): :class:`FileExistsError` otherwise.
"""

from __future__ import annotations

import io
import json
import math
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from records import Record
from thesis import SYSID_MAX_SAMPLES
from twin.labmaster import CODES_PER_VOLT

__all__ = [
    "ExperimentRecord",
    "FORMAT",
    "CODES_PER_VOLT",
    "CODE_LOW",
    "CODE_HIGH",
    "MAX_RECORD_BYTES",
    "MAX_CSV_BYTES",
    "CSV_HEADER",
    "check_codes",
    "check_twin_parameters",
    "load_csv",
    "load_any",
]

CSV_HEADER = "time_s,input_code,output_code"

FORMAT = "tasrobot-identification-record/1"

#: The Lab Master's 12-bit codes (DAC sent, ADC sampled), -10..+10 V.
CODE_LOW, CODE_HIGH = -2048, 2047

#: The largest record file: two int32 arrays of SYSID2's most samples, the twin's
#: parameters and the zip's own headers fit well within it (bytes).
MAX_RECORD_BYTES = 8 * SYSID_MAX_SAMPLES * 4 + 1024 * 1024

#: The largest CSV record: a header, comments and SYSID2's most rows (bytes).
MAX_CSV_BYTES = 256 * (SYSID_MAX_SAMPLES + 64)

_META_FIELDS = (
    "joint",
    "clock_us",
    "interval_clocks",
    "level_v",
    "rotation",
    "requested_samples",
    "output_limit_code",
    "stopped_by_limit",
    "dac_channel",
    "adc_channel",
    "date_utc",
    "twin_parameters",
)


@dataclass
class ExperimentRecord(Record):
    """One PRBS experiment on one joint (SYSID2's data and conditions).

    Attributes
    ----------
    joint
        ``body``, ``shoulder`` or ``elbow``.
    input_codes, output_codes
        DAC codes sent and ADC codes sampled, equal length.
    clock_us
        Lab Master interrupt clock period (µs, SYSID2's CLOCK).
    interval_clocks
        Clocks between samples (SYSID2's INTVAL).
    level_v
        PRBS level V1 (V).
    rotation
        Delay of the PRBS start (SYSID2's NSTART; 0 = as generated).
    requested_samples
        Samples asked for.
    output_limit_code
        Safety limit on |output code|, or None.
    stopped_by_limit
        True if the limit ended the run early.
    dac_channel, adc_channel
        Lab Master channels used.
    date_utc
        ISO 8601 date and time of the run.
    twin_parameters
        JSON-ready dict of the twin's set-up and model parameters.
    """

    joint: str
    input_codes: np.ndarray
    output_codes: np.ndarray
    clock_us: int
    interval_clocks: int
    level_v: float
    rotation: int = 0
    requested_samples: int = 0
    output_limit_code: int | None = None
    stopped_by_limit: bool = False
    dac_channel: int = 0
    adc_channel: int = 6
    date_utc: str = ""
    twin_parameters: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.input_codes = np.asarray(self.input_codes, dtype=np.int32)
        self.output_codes = np.asarray(self.output_codes, dtype=np.int32)
        if self.input_codes.ndim != 1 or self.input_codes.shape != self.output_codes.shape:
            raise ValueError(
                "input_codes and output_codes must be 1-D arrays of equal length, got "
                f"{self.input_codes.shape} and {self.output_codes.shape}"
            )
        if int(self.clock_us) <= 0 or int(self.interval_clocks) <= 0:
            raise ValueError("clock_us and interval_clocks must be positive integers")
        # the conditions as the JSON and the saved file give them (numpy values come in)
        for name in ("clock_us", "interval_clocks", "rotation", "requested_samples"):
            setattr(self, name, int(getattr(self, name)))
        self.level_v = float(self.level_v)
        self.stopped_by_limit = bool(self.stopped_by_limit)
        if self.output_limit_code is not None:
            self.output_limit_code = int(self.output_limit_code)

    @property
    def samples(self) -> int:
        """Number of input/output pairs kept."""
        return int(self.input_codes.size)

    @property
    def sample_interval_s(self) -> float:
        """Sampling interval T = clock × interval (s)."""
        return int(self.clock_us) * int(self.interval_clocks) / 1e6

    @property
    def input_v(self) -> np.ndarray:
        """DAC output voltages (V)."""
        return self.input_codes / CODES_PER_VOLT

    @property
    def output_v(self) -> np.ndarray:
        """Pot voltages as sampled (V)."""
        return self.output_codes / CODES_PER_VOLT

    @property
    def times_s(self) -> np.ndarray:
        """Sample times from the first sample (s)."""
        return np.arange(self.samples) * self.sample_interval_s

    #: JSON: the metadata, sample count and interval; no arrays.
    json_omit = ("input_codes", "output_codes")
    derived = ("samples", "sample_interval_s")

    def meta(self) -> dict:
        """Every field but the code arrays, JSON-ready (what :meth:`save` stores)."""
        return self.to_dict(omit=self.derived)

    def save(self, path: str | Path, *, overwrite: bool = False) -> Path:
        """Write the record to ``path`` (``.npz``); refuses to replace a file unless asked."""
        path = Path(path)
        buf = io.BytesIO()
        np.savez(
            buf,
            format=np.array(FORMAT),
            input_codes=self.input_codes,
            output_codes=self.output_codes,
            meta=np.array(json.dumps(self.meta(), sort_keys=True)),
        )
        from files import write_bytes

        return write_bytes(path, buf.getvalue(), overwrite=overwrite, what="record")

    @classmethod
    def load(cls, path: str | Path) -> ExperimentRecord:
        """Read a record written by :meth:`save`, checked as the CSV reader checks a CSV.

        Every problem is a ``ValueError`` naming the file and the field: not a regular
        file or larger than a record can be, not a readable ``.npz``, a field missing or
        of the wrong shape, ``meta`` not JSON or a meta field missing, mistyped or out
        of range, a code outside the Lab Master's 12 bits (:func:`check_codes`).
        """
        from files import check_input

        path = check_input(path, "record", MAX_RECORD_BYTES)
        try:
            data = np.load(path, allow_pickle=False)
        except (OSError, ValueError, EOFError, zipfile.BadZipFile):
            raise ValueError(
                f"{path}: not a {FORMAT} file (not an .npz archive, or one cut short)"
            ) from None
        try:
            with data:
                arrays = _npz_fields(path, data)
        except (OSError, EOFError, zipfile.BadZipFile, KeyError):
            raise ValueError(f"{path}: the .npz archive is cut short or damaged") from None
        meta = _meta_of(path, arrays["meta"])
        check_codes(path, arrays["input_codes"], arrays["output_codes"])
        return cls(
            input_codes=arrays["input_codes"],
            output_codes=arrays["output_codes"],
            **{k: meta[k] for k in _META_FIELDS},
        )


#: What an array of each numpy kind holds, in the messages.
_KINDS = {
    "f": "decimal numbers",
    "U": "texts",
    "S": "bytes",
    "b": "true/false values",
    "c": "complex numbers",
}


def _npz_fields(path: Path, data) -> dict[str, np.ndarray]:
    """The three arrays of a record file (its format checked), each of the right shape."""
    names = set(data.files)
    if "format" not in names or str(data["format"]) != FORMAT:
        raise ValueError(f"{path}: not a {FORMAT} file (field 'format')")
    for name in ("input_codes", "output_codes", "meta"):
        if name not in names:
            raise ValueError(f"{path}: field {name!r} is missing")
    out = {}
    for name in ("input_codes", "output_codes", "meta"):
        try:
            out[name] = data[name]
        except ValueError:  # an object array: numpy would have to unpickle it
            raise ValueError(
                f"{path}: field {name!r} holds Python objects, not "
                + ("integer codes" if name != "meta" else "one JSON string")
            ) from None
    for name in ("input_codes", "output_codes"):
        a = out[name]
        if a.ndim != 1 or a.dtype.kind not in "iu":
            kind = _KINDS.get(a.dtype.kind, "values that are not codes")
            shape = " x ".join(str(n) for n in a.shape) or "one value"
            raise ValueError(
                f"{path}: field {name!r} must be one column of integer codes, got {kind} ({shape})"
            )
        if a.size > SYSID_MAX_SAMPLES:
            raise ValueError(
                f"{path}: field {name!r} holds {a.size} samples; a record holds at most "
                f"{SYSID_MAX_SAMPLES} (SYSID2's arrays)"
            )
    if out["input_codes"].shape != out["output_codes"].shape:
        raise ValueError(
            f"{path}: fields 'input_codes' and 'output_codes' differ in length "
            f"({out['input_codes'].size} and {out['output_codes'].size})"
        )
    if out["meta"].ndim != 0 or out["meta"].dtype.kind != "U":
        raise ValueError(f"{path}: field 'meta' must be one JSON string")
    return out


#: Each meta field's types and range (low, high; None: no range).
_META_CHECKS: dict[str, tuple[tuple[type, ...], float | None, float | None]] = {
    "clock_us": ((int,), 1, 10**7),
    "interval_clocks": ((int,), 1, 10**7),
    "level_v": ((int, float), 0.0, 10.0),
    "rotation": ((int,), 0, SYSID_MAX_SAMPLES),
    "requested_samples": ((int,), 0, SYSID_MAX_SAMPLES),
    "output_limit_code": ((int, type(None)), 0, CODE_HIGH + 1),
    "stopped_by_limit": ((bool,), None, None),
    "dac_channel": ((int,), 0, 15),
    "adc_channel": ((int,), 0, 15),
    "date_utc": ((str,), None, None),
    "twin_parameters": ((dict,), None, None),
}


def _meta_problem(value, types, low, high) -> bool:
    """Whether a meta value is of none of ``types`` or a number outside ``low..high``."""
    if isinstance(value, bool) and bool not in types:
        return True
    if not isinstance(value, types):
        return True
    if isinstance(value, bool) or not isinstance(value, int | float) or low is None:
        return False
    return not (math.isfinite(value) and low <= value <= high)


def _meta_of(path: Path, raw: np.ndarray) -> dict:
    """The meta field's JSON object, every field present, typed and in range."""
    from identification.experiment import DC_JOINTS

    try:
        meta = json.loads(str(raw))
    except json.JSONDecodeError as exc:
        raise ValueError(
            f"{path}: field 'meta' is not JSON (line {exc.lineno}, column {exc.colno})"
        ) from None
    if not isinstance(meta, dict):
        raise ValueError(f"{path}: field 'meta' must be a JSON object")
    for key in _META_FIELDS:
        if key not in meta:
            raise ValueError(f"{path}: meta field {key!r} is missing")
    if meta["joint"] not in DC_JOINTS:
        raise ValueError(
            f"{path}: meta field 'joint' must be one of {', '.join(DC_JOINTS)}, "
            f"got {meta['joint']!r}"
        )
    for key, (types, low, high) in _META_CHECKS.items():
        if _meta_problem(meta[key], types, low, high):
            kinds = " or ".join("null" if t is type(None) else t.__name__ for t in types)
            span = f" in {low:g}..{high:g}" if low is not None else ""
            raise ValueError(f"{path}: meta field {key!r} must be {kinds}{span}, got {meta[key]!r}")
    check_twin_parameters(path, meta["twin_parameters"], meta["joint"])
    return meta


#: The twin parameters the record's linear model is made of (and the joint's), each a
#: number > 0 but the damping (>= 0): a record that keeps any keeps all of them.
_LINEAR_PARAMETERS = (
    "resistance_ohm",
    "inductance_h",
    "motor_constant_nm_per_a",
    "gear",
    "inertia_kg_m2",
    "pot_v_per_rad",
    "identification_gain",
)


def _finite_number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def check_twin_parameters(path, params: dict, joint: str, *, complete: bool = False) -> None:
    """A record's ``twin_parameters``, each value of its kind, or a ``ValueError``.

    Parameters
    ----------
    path : str or Path
        The record's file, for the message.
    params : dict
        The parameters: every value a finite number, a text, null or a list of finite
        numbers; ``joint``, where given, the record's.
    joint : str
        The record's joint.
    complete : bool
        Also require the linear model's parameters (what an analysis of the record
        reads), each > 0 (the damping >= 0). An empty dict (a bench record) always passes.
    """
    if not params:
        return
    where = f"{path}: meta field 'twin_parameters"
    for key, value in params.items():
        listed = isinstance(value, list) and all(_finite_number(v) for v in value)
        if not (value is None or isinstance(value, str) or _finite_number(value) or listed):
            raise ValueError(
                f"{where}.{key}' must be a finite number, a text or a list of numbers, "
                f"got {value!r}"
            )
    if params.get("joint", joint) != joint:
        raise ValueError(f"{where}.joint' is {params['joint']!r}, the record's joint {joint!r}")
    if not complete:
        return
    for key in (*_LINEAR_PARAMETERS, "damping_nms_per_rad"):
        if key not in params:
            raise ValueError(f"{where}.{key}' is missing")
    for key in _LINEAR_PARAMETERS:
        if not (_finite_number(params[key]) and params[key] > 0):
            raise ValueError(f"{where}.{key}' must be a number > 0, got {params[key]!r}")
    if not (_finite_number(params["damping_nms_per_rad"]) and params["damping_nms_per_rad"] >= 0):
        raise ValueError(f"{where}.damping_nms_per_rad' must be a number >= 0")


def check_codes(path, input_codes: np.ndarray, output_codes: np.ndarray) -> None:
    """Both code columns inside the Lab Master's 12-bit range, or a ``ValueError``.

    Parameters
    ----------
    path : str or Path
        The file, for the message.
    input_codes, output_codes : ndarray
        The DAC codes sent and the ADC codes sampled.
    """
    for name, codes in (("input_code", input_codes), ("output_code", output_codes)):
        codes = np.asarray(codes)
        bad = np.nonzero((codes < CODE_LOW) | (codes > CODE_HIGH))[0]
        if bad.size:
            raise ValueError(
                f"{path}: {name} {int(codes[bad[0]])} at sample {int(bad[0]) + 1} is outside "
                f"the Lab Master's codes {CODE_LOW}..{CODE_HIGH}"
            )


def load_csv(path: str | Path, joint: str) -> ExperimentRecord:
    """A record from a CSV of clock, input and output codes (module docstring).

    Parameters
    ----------
    path : str or Path
        The CSV file (a regular file of at most :data:`MAX_CSV_BYTES`).
    joint : str
        ``body``, ``shoulder`` or ``elbow``.

    Returns
    -------
    ExperimentRecord
        The record (level from the largest input code, clock from the time column).
    """
    from files import read_text
    from identification.experiment import DC_JOINTS

    if joint not in DC_JOINTS:
        raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    path = Path(path)
    text = read_text(path, "record", MAX_CSV_BYTES)
    numbered = [(i, ln.strip()) for i, ln in enumerate(text.splitlines(), start=1)]
    lines = [(i, ln) for i, ln in numbered if ln and not ln.startswith("#")]
    if not lines or lines[0][1].replace(" ", "") != CSV_HEADER:
        got = f", got {lines[0][1][:40]!r}" if lines else " (the file has no lines)"
        where = f"{path}, line {lines[0][0]}" if lines else str(path)
        raise ValueError(f"{where}: the header must be {CSV_HEADER!r}{got}")
    rows = _csv_rows(path, lines[1:])
    clock_us, interval = _csv_clock(path, rows[:, 0], [line for line, _ in lines[1:]])
    codes = rows[:, 1:]
    x = codes[:, 0].astype(np.int32)
    return ExperimentRecord(
        joint=joint,
        input_codes=x,
        output_codes=codes[:, 1].astype(np.int32),
        clock_us=clock_us,
        interval_clocks=interval,
        level_v=float(np.max(np.abs(x))) / CODES_PER_VOLT,
        requested_samples=int(x.size),
        date_utc="",
    )


def _csv_clock(path: Path, times: np.ndarray, lines: list[int]) -> tuple[int, int]:
    """SYSID2's clock of a CSV's time column, uniform to 1 µs; a break named by its line."""
    from identification.experiment import clock_timing

    steps = np.diff(times)
    dt = float(np.median(steps))
    if dt <= 0:
        raise ValueError(f"{path}: the clock column time_s must increase, row by row")
    bad = np.nonzero(np.abs(steps - dt) > 1e-6)[0]
    if bad.size:
        k = int(bad[0]) + 1
        raise ValueError(
            f"{path}, line {lines[k]}: time_s {times[k]:.8g} s breaks the uniform clock "
            f"(step {steps[k - 1]:.6g} s, the record's {dt:.6g} s, to 1 µs)"
        )
    try:
        return clock_timing(round(dt * 1e6) / 1e6)
    except ValueError as exc:
        text = str(exc).replace("clock_s", "its step", 1)
        raise ValueError(f"{path}: time_s column: {text}") from None


def _csv_rows(path: Path, lines: list[tuple[int, str]]) -> np.ndarray:
    """The data rows as an (n, 3) float array; a bad field named by its line and column
    (a code not a whole number or outside the Lab Master's 12 bits among them)."""
    if len(lines) > SYSID_MAX_SAMPLES:
        raise ValueError(
            f"{path}: {len(lines)} rows; a record holds at most {SYSID_MAX_SAMPLES} samples"
        )
    names = CSV_HEADER.split(",")
    rows = np.empty((len(lines), 3))
    for k, (line, text) in enumerate(lines):
        fields = text.split(",")
        if len(fields) != 3:
            raise ValueError(f"{path}, line {line}: every row must be three numbers")
        for j, (name, field_text) in enumerate(zip(names, fields, strict=True)):
            try:
                value = float(field_text)
            except ValueError:
                raise ValueError(
                    f"{path}, line {line}: {name} is not a number: {field_text.strip()!r}"
                ) from None
            if not math.isfinite(value):
                raise ValueError(
                    f"{path}, line {line}: {name} is not finite: {field_text.strip()!r}"
                )
            if j and value != round(value):
                raise ValueError(
                    f"{path}, line {line}: {name} is not a whole code: {field_text.strip()!r}"
                )
            if j and not CODE_LOW <= value <= CODE_HIGH:
                raise ValueError(
                    f"{path}, line {line}: {name} {value:.8g} at sample {k + 1} is outside the "
                    f"Lab Master's codes {CODE_LOW}..{CODE_HIGH}"
                )
            rows[k, j] = value
    if rows.shape[0] < 2:
        raise ValueError(f"{path}: need at least two rows of three columns")
    return rows


def load_any(path: str | Path, joint: str | None = None) -> ExperimentRecord:
    """A record from the project's ``.npz`` or, for a ``.csv`` name, :func:`load_csv`."""
    path = Path(path)
    if path.suffix.lower() == ".csv":
        if joint is None:
            raise ValueError("a CSV record needs --joint")
        return load_csv(path, joint)
    rec = ExperimentRecord.load(path)
    if joint is not None and rec.joint != joint:
        raise ValueError(f"{path} is a record of the {rec.joint}, not the {joint}")
    return rec

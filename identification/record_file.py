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
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from records import Record
from twin.labmaster import CODES_PER_VOLT

__all__ = ["ExperimentRecord", "FORMAT", "CODES_PER_VOLT", "CSV_HEADER", "load_csv", "load_any"]

CSV_HEADER = "time_s,input_code,output_code"

FORMAT = "tasrobot-identification-record/1"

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
        """Read a record written by :meth:`save`."""
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"record {path} does not exist")
        try:
            data = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as exc:
            raise ValueError(f"{path} is not a {FORMAT} file ({exc.__class__.__name__})") from None
        with data:
            names = set(data.files)
            if "format" not in names or str(data["format"]) != FORMAT:
                raise ValueError(f"{path} is not a {FORMAT} file")
            meta = json.loads(str(data["meta"]))
            return cls(
                input_codes=data["input_codes"],
                output_codes=data["output_codes"],
                **{k: meta[k] for k in _META_FIELDS},
            )


def load_csv(path: str | Path, joint: str) -> ExperimentRecord:
    """A record from a CSV of clock, input and output codes (module docstring)."""
    from identification.experiment import DC_JOINTS, clock_timing

    if joint not in DC_JOINTS:
        raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"record {path} does not exist")
    lines = [ln.strip() for ln in path.read_text(errors="replace").splitlines()]
    lines = [ln for ln in lines if ln and not ln.startswith("#")]
    if not lines or lines[0].replace(" ", "") != CSV_HEADER:
        raise ValueError(f"{path}: the first line must be {CSV_HEADER!r}")
    try:
        rows = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]], dtype=float)
    except ValueError:
        raise ValueError(f"{path}: every row must be three numbers") from None
    if rows.ndim != 2 or rows.shape[0] < 2 or rows.shape[1] != 3:
        raise ValueError(f"{path}: need at least two rows of three columns")
    steps = np.diff(rows[:, 0])
    dt = float(np.median(steps))
    if dt <= 0 or np.max(np.abs(steps - dt)) > 1e-6:
        raise ValueError(f"{path}: the clock column must be uniform (to 1 µs)")
    clock_us, interval = clock_timing(round(dt * 1e6) / 1e6)
    codes = rows[:, 1:]
    if np.any(codes != np.round(codes)) or np.any(np.abs(codes) > 2048):
        raise ValueError(f"{path}: codes must be integers in -2048..2047")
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

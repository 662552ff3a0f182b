"""A sweep's spec: the experiment, its axes and its figures, read from TOML and checked.

A spec names one experiment of the workbench (``identify``: §4.7's identification;
``step``: the §5.5 compensated step on the twin; ``design``: ch. 5's margins and model
step beside the twin's; ``replay``: GO on a taught job, §7.2d; ``control``: one §8.2b
law's step at the digital seat, ``law`` an axis like any other), fixed settings, the axes
to vary and the figures to collect::

    [sweep]
    name = "t3t4-level-friction"
    experiment = "identify"
    seed = 1                      # seeds the random draws and every run
    repeats = 1                   # runs per grid point (each with its own seed)
    figures = ["T3_s", "T4_s", "k"]

    [settings]                    # the same for every run
    joint = "body"
    samples = 511

    [axes]
    level = [0.25, 0.5, 1.0]                      # grid values
    friction = [0.5, 1.0, 2.0]
    rotation = { random = "integers", low = 0, high = 4094, n = 3 }   # seeded draws

The runs are the product of the axes (each random axis contributes its ``n`` draws,
drawn once from the spec's seed), times ``repeats``. Every key is checked against the
experiment's table of keys (type and range) before any run starts; a bad key is one
``SpecError`` naming it.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import thesis
from controllers.digital.law import LAW_NAMES
from identification.estimation import MIN_SAMPLES

__all__ = [
    "DEFAULT_MAX_RUNS",
    "MAX_RUNS_CAP",
    "MAX_DRAWS",
    "MAX_SPEC_BYTES",
    "EXPERIMENTS",
    "SpecError",
    "Key",
    "RunRow",
    "SweepSpec",
    "load_spec",
    "parse_spec",
]


class SpecError(ValueError):
    """A spec that cannot be run; the message names the offending key."""


#: The most runs a sweep may have unless ``--max-runs`` allows more: about a working day
#: of the slowest experiment (an identification, some tens of CPU-seconds) on two cores.
DEFAULT_MAX_RUNS = 1000

#: The most ``--max-runs`` may allow: a row file each, and a table that fits in memory.
MAX_RUNS_CAP = 100_000

#: The most draws one random axis may ask for.
MAX_DRAWS = 10_000

#: The largest spec file read (bytes).
MAX_SPEC_BYTES = 1024 * 1024

#: A sweep's name: it names the default output folder ``sweep-NAME``, so one plain name.
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,99}$")

#: The keys of a random axis.
_RANDOM_KEYS = {"random", "low", "high", "n"}


@dataclass(frozen=True)
class Key:
    """One setting an axis may vary: its type, range and default."""

    kind: type
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] = ()
    default: Any = None

    def check(self, name: str, value: Any) -> Any:
        """``value`` converted to the key's type, or a :class:`SpecError` naming ``name``."""
        if self.kind is str:
            if value not in self.choices:
                raise SpecError(f"{name} must be one of {list(self.choices)}, got {value!r}")
            return value
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise SpecError(f"{name} must be a number, got {value!r}")
        if self.kind is int and value != int(value):
            raise SpecError(f"{name} must be an integer, got {value!r}")
        value = self.kind(value)
        if not self.low <= value <= self.high:
            raise SpecError(f"{name} must be in {self.low:g}..{self.high:g}, got {value!r}")
        return value


_CODE = Key(int, -2047, 2047)
#: The lag network on the board: the thesis's (or lag_t1/lag_t2 when given) or none (a wire).
_NETWORK = Key(str, choices=("thesis", "none"), default="thesis")
_JOINT = Key(str, choices=("body", "shoulder", "elbow"), default="body")
#: Twin parameters every experiment accepts (scale factors on the MJCF, pot noise in V).
PLANT_KEYS: dict[str, Key] = {
    "friction": Key(float, 0.1, 10.0, default=1.0),
    "link_mass": Key(float, 0.1, 10.0, default=1.0),
    "armature": Key(float, 0.1, 10.0, default=1.0),
    "motor_constant": Key(float, 0.1, 10.0, default=1.0),
    "sensor_noise": Key(float, 0.0, 1.0, default=0.0),
}
_SERVO_KEYS: dict[str, Key] = {
    "joint": _JOINT,
    "volts": Key(float, -9.99, 9.99, default=5.0),
    "gain": Key(float, 1.0, 1000.0),
    "lag_t1": Key(float, 0.0, 20.0),
    "lag_t2": Key(float, 0.0, 20.0),
    "duration": Key(float, 0.5, 30.0, default=6.0),
}
#: Per experiment: its settings (besides PLANT_KEYS) and the figures it measures.
EXPERIMENTS: dict[str, tuple[dict[str, Key], tuple[str, ...]]] = {
    "identify": (
        {
            "joint": _JOINT,
            "level": Key(float, 0.01, 10.0),
            "clock": Key(float, 0.001, 1.0),
            "rotation": Key(int, 0, 4094, default=0),
            # fewer samples than the estimator needs would fail every run
            "samples": Key(int, MIN_SAMPLES, thesis.SYSID_MAX_SAMPLES),
            "method": Key(str, choices=("thesis", "greybox", "both"), default="thesis"),
        },
        (
            "k",
            "T3_s",
            "T4_s",
            "T3_true_s",
            "T4_true_s",
            "T3_error_pct",
            "T4_error_pct",
            "fit_pct",
            "simulated_s",
            "model_inertia_kg_m2",
            "greybox_inertia_kg_m2",
            "greybox_T3_s",
            "greybox_T4_s",
        ),
    ),
    "step": (
        {**_SERVO_KEYS, "shoulder_code": _CODE, "elbow_code": _CODE, "network": _NETWORK},
        (
            "overshoot_pct",
            "rise_time_s",
            "oscillation_time_s",
            "steady_state_error_deg",
            "final_value_v",
            "settled",
        ),
    ),
    "design": (
        {k: v for k, v in _SERVO_KEYS.items() if k != "duration"},
        (
            "phase_margin_deg",
            "gain_margin_db",
            "crossover_rad_s",
            "model_overshoot_pct",
            "model_rise_time_s",
            "twin_overshoot_pct",
            "twin_rise_time_s",
        ),
    ),
    "control": (
        {
            "joint": _JOINT,
            "law": Key(str, choices=LAW_NAMES, default="lag"),
            "host": Key(str, choices=("1987", "modern"), default="1987"),
            "volts": Key(float, -9.99, 9.99, default=5.0),
            "start": Key(float, -9.0, 9.0, default=0.0),
            "duration": Key(float, 0.5, 30.0, default=5.0),
        },
        (
            "overshoot_pct",
            "rise_time_s",
            "settling_time_s",
            "steady_state_error_deg",
            "drive_rms_v",
            "saturated_pct",
            "loop_rate_hz",
        ),
    ),
    "replay": (
        {"job": Key(str, choices=()), "cycles": Key(int, 1, 50, default=2)},
        (
            "goal_error_max_deg",
            "repeatability_max_deg",
            "tracking_error_max_deg",
            "damage",
            "sim_s",
        ),
    ),
}


@dataclass(frozen=True)
class RunRow:
    """One run of a sweep: its index, parameters, seed and the key that names it."""

    index: int
    experiment: str
    params: tuple[tuple[str, Any], ...]
    seed: int
    key: str

    def param(self, name: str, default: Any = None) -> Any:
        return dict(self.params).get(name, default)


@dataclass(frozen=True)
class SweepSpec:
    """A checked spec (see the module docstring)."""

    name: str
    experiment: str
    seed: int
    repeats: int
    figures: tuple[str, ...]
    settings: dict[str, Any]
    axes: dict[str, list[Any]]
    source: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def n_runs(self) -> int:
        return self.repeats * math.prod(len(v) for v in self.axes.values())

    def rows(self) -> list[RunRow]:
        """Every run, in a fixed order (the product of the axes, then the repeats)."""
        names = list(self.axes)
        out = []
        combos = itertools.product(*(self.axes[n] for n in names), range(self.repeats))
        for index, combo in enumerate(combos):
            params = {**self.settings, **dict(zip(names, combo[:-1], strict=True))}
            items = tuple(sorted(params.items()))
            text = json.dumps([self.experiment, index, items, combo[-1], self.seed], default=str)
            digest = hashlib.sha256(text.encode()).hexdigest()
            seed = int(digest[:8], 16)
            out.append(RunRow(index, self.experiment, items, seed, digest[:16]))
        return out


def _keys_of(experiment: str) -> dict[str, Key]:
    return {**EXPERIMENTS[experiment][0], **PLANT_KEYS}


def _check_value(
    experiment: str, name: str, value: Any, base: Path | None, table: str = "settings"
) -> Any:
    keys = _keys_of(experiment)
    if name not in keys:
        raise SpecError(
            f"unknown key {table}.{name} for experiment {experiment!r}; "
            f"known: {', '.join(sorted(keys))}"
        )
    if experiment == "replay" and name == "job":
        path = Path(str(value))
        path = path if path.is_absolute() or base is None else base / path
        if not path.is_file():
            raise SpecError(f"{table}.job must be an existing job file, got {str(value)!r}")
        return str(path.resolve())
    return keys[name].check(f"{table}.{name}", value)


def _axis_values(
    experiment: str, name: str, raw: Any, rng: np.random.Generator, base: Path | None
) -> list[Any]:
    if isinstance(raw, list):
        if not raw:
            raise SpecError(f"axes.{name} must list at least one value")
        values = [_check_value(experiment, name, v, base, "axes") for v in raw]
        if len(set(map(str, values))) != len(values):
            raise SpecError(f"axes.{name} lists a value twice (use sweep.repeats for repeats)")
        return values
    if isinstance(raw, dict) and "random" in raw:
        kind, low, high, n = _random_axis(experiment, name, raw)
        if kind == "uniform":
            draws = [float(x) for x in rng.uniform(low, high, n)]
        else:
            draws = [int(x) for x in rng.integers(int(low), int(high), n, endpoint=True)]
        return [_check_value(experiment, name, v, base, "axes") for v in draws]
    if isinstance(raw, dict):
        raise SpecError(
            f"axes.{name} is a table without random = 'uniform' or 'integers' (a random axis "
            f"has random, low, high, n), got keys {', '.join(sorted(raw)) or 'none'}"
        )
    raise SpecError(f"axes.{name} must be a list of values or a table with random = ...")


def _random_axis(experiment: str, name: str, raw: dict):
    """A random axis's kind, bounds and count, each checked (no draw made yet)."""
    extra = set(raw) - _RANDOM_KEYS
    if extra:
        raise SpecError(
            f"unknown key axes.{name}.{sorted(extra)[0]}; a random axis has random, low, high, n"
        )
    missing = [k for k in ("low", "high", "n") if k not in raw]
    if missing:
        raise SpecError(f"axes.{name} random draws need low, high and n (missing {missing[0]})")
    kind, low, high, n = raw["random"], raw["low"], raw["high"], raw["n"]
    if kind not in ("uniform", "integers"):
        raise SpecError(f"axes.{name}.random must be 'uniform' or 'integers', got {kind!r}")
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_DRAWS:
        raise SpecError(f"axes.{name}.n must be an integer in 1..{MAX_DRAWS}, got {n!r}")
    keys = _keys_of(experiment)
    if name not in keys:
        raise SpecError(
            f"unknown key axes.{name} for experiment {experiment!r}; "
            f"known: {', '.join(sorted(keys))}"
        )
    if keys[name].kind is str:
        raise SpecError(f"axes.{name} takes names, not numbers: list its values instead")
    low = keys[name].check(f"axes.{name}.low", low)
    high = keys[name].check(f"axes.{name}.high", high)
    if low > high:
        raise SpecError(f"axes.{name}: low = {low!r} is above high = {high!r}")
    return kind, low, high, n


def _axis_size(name: str, raw: Any) -> int:
    """How many values an axis contributes, known before any draw (0 if malformed)."""
    if isinstance(raw, list):
        return len(raw)
    if isinstance(raw, dict) and isinstance(raw.get("n"), int) and not isinstance(raw["n"], bool):
        return max(0, min(raw["n"], MAX_DRAWS))
    return 0


def _check_figures(experiment: str, figures: Any) -> tuple[str, ...]:
    known = EXPERIMENTS[experiment][1]
    if figures is None:
        return known
    if not isinstance(figures, list) or not figures:
        raise SpecError("sweep.figures must be a non-empty list of figure names")
    for f in figures:
        if f not in known:
            raise SpecError(f"unknown figure {f!r} for {experiment!r}; known: {', '.join(known)}")
    return tuple(figures)


def _int_field(table: dict, name: str, default: int, low: int, high: int) -> int:
    value = table.get(name, default)
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise SpecError(f"sweep.{name} must be an integer in {low}..{high}, got {value!r}")
    return value


def _check_size(axes_raw: dict, repeats: int, max_runs: int) -> None:
    """Refuse a sweep of more than ``max_runs`` runs, counted before anything is drawn."""
    sizes = [_axis_size(k, v) for k, v in axes_raw.items()]
    n = repeats * math.prod(sizes)  # Python integers: no overflow however many axes
    if n > max_runs:
        raise SpecError(
            f"the sweep has {n} runs (axes {' x '.join(map(str, sizes)) or 'none'}, "
            f"repeats {repeats}); --max-runs allows {max_runs}"
        )


def parse_spec(
    data: dict[str, Any], base: Path | None = None, max_runs: int = DEFAULT_MAX_RUNS
) -> SweepSpec:
    """Check a spec's tables (as ``tomllib`` reads them); relative paths are from ``base``.

    Parameters
    ----------
    data : dict
        The spec's tables.
    base : Path, optional
        The folder relative paths (a replay's job) are taken from.
    max_runs : int
        The most runs the sweep may have (``--max-runs``).

    Returns
    -------
    SweepSpec
        The checked spec.
    """
    unknown = set(data) - {"sweep", "settings", "axes"}
    if unknown:
        raise SpecError(f"unknown table {sorted(unknown)[0]!r}; a spec has sweep, settings, axes")
    head = data.get("sweep")
    if not isinstance(head, dict):
        raise SpecError("the spec needs a [sweep] table with experiment = ...")
    extra = set(head) - {"name", "experiment", "seed", "repeats", "figures"}
    if extra:
        raise SpecError(f"unknown key sweep.{sorted(extra)[0]}")
    experiment = head.get("experiment")
    if experiment not in EXPERIMENTS:
        raise SpecError(
            f"sweep.experiment must be one of {', '.join(EXPERIMENTS)}, got {experiment!r}"
        )
    seed = _int_field(head, "seed", 0, 0, 2**31 - 1)
    repeats = _int_field(head, "repeats", 1, 1, 1000)
    figures = _check_figures(experiment, head.get("figures"))
    raw_settings = data.get("settings", {})
    if not isinstance(raw_settings, dict):
        raise SpecError(f"[settings] must be a table of key = value, got {raw_settings!r}")
    settings = {k: _check_value(experiment, k, v, base) for k, v in raw_settings.items()}
    rng = np.random.default_rng(seed)
    axes_raw = data.get("axes", {})
    if not isinstance(axes_raw, dict):
        raise SpecError(f"[axes] must be a table of axis = values, got {axes_raw!r}")
    _check_size(axes_raw, repeats, max_runs)  # before any draw is made
    axes = {}
    for name in axes_raw:
        if name in settings:
            raise SpecError(f"{name} is both a setting and an axis")
        axes[name] = _axis_values(experiment, name, axes_raw[name], rng, base)
    if experiment == "replay" and "job" not in settings and "job" not in axes:
        raise SpecError("experiment 'replay' needs settings.job (a compiled job file)")
    name = head.get("name", "sweep")
    if not isinstance(name, str) or not _NAME_RE.match(name) or ".." in name:
        raise SpecError(
            f"sweep.name must be a plain name (letters, digits, '.', '_', '-'; at most 100; "
            f"it names the folder sweep-NAME), got {name!r}"
        )
    return SweepSpec(name, experiment, seed, repeats, figures, settings, axes, source=data)


def load_spec(path: str | Path, max_runs: int = DEFAULT_MAX_RUNS) -> SweepSpec:
    """Read and check a TOML spec file (a regular file of at most :data:`MAX_SPEC_BYTES`).

    Parameters
    ----------
    path : str or Path
        The spec file.
    max_runs : int
        The most runs the sweep may have (``--max-runs``).

    Returns
    -------
    SweepSpec
        The checked spec; every problem is a :class:`SpecError` naming the file.
    """
    from files import read_text

    path = Path(path)
    text = read_text(path, "sweep spec", MAX_SPEC_BYTES)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        where = re.search(r"\(at line (\d+), column (\d+)\)", str(exc))
        line = f", line {where.group(1)}" if where else ""
        what = re.sub(r"\s*\(at line \d+, column \d+\)", "", str(exc))
        raise SpecError(f"{path}{line}: not a TOML file: {what}") from None
    try:
        return parse_spec(data, base=path.parent, max_runs=max_runs)
    except SpecError as exc:
        raise SpecError(f"{path}: {exc}") from None

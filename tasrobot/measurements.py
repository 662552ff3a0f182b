"""``make measurements``: every twin figure the docs quote, measured and written, never typed.

    python -m tasrobot.measurements --out docs/measurements [--only NAME[,NAME]]

Each topic runs the project's own library functions (the ones ``tasrobot info``,
``identify``, ``step``, ``design``, ``teach``/``compile``/``replay``, ``calibrate --check``
and ``bench`` call) and writes ``NAME.md`` and its twin ``NAME.json``, opening with a
stamp: UTC date, git commit (and whether the tree had changes), load average, cores,
Python and MuJoCo versions, the topic's wall time. Tables put the thesis's value beside
the twin's where the thesis has one (read from `thesis`). The topics follow the thesis:
the DC joints (§4.5, §5.2, Table 5.4-1), the §4.7 identification, the §5.5 step test,
chapter 5's designs and §5.6, the §7.2 teach-and-replay, the one calibration of the DC
joints, the performance figures and the test suite. A failing topic is reported and the
others still run (exit 1 naming it); every file is written whole or not at all
(`files.write_text`).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path

import thesis
from files import write_text
from records import Record
from tasrobot import (
    measure_calibration_time,
    measure_control,
    measure_coverage,
    measure_structures,
)
from tasrobot.bench import profiles

__all__ = [
    "TOPICS",
    "Section",
    "Stamp",
    "Topic",
    "main",
    "render_json",
    "render_markdown",
    "run",
    "slug",
    "stamp",
    "write_topic",
]

ROOT = Path(__file__).resolve().parents[1]
#: Where ``make measurements`` writes, relative to the repository.
DEFAULT_OUT = Path("docs") / "measurements"
JOINTS = thesis.DC_JOINTS


@dataclass
class Section(Record):
    """One heading of a measurement file: a sentence on what was measured, and a table."""

    title: str
    note: str
    columns: list[str]
    rows: list[list] = field(default_factory=list)

    @property
    def anchor(self) -> str:
        """The heading's GitHub/MkDocs anchor."""
        return slug(self.title)

    derived = ("anchor",)
    json_order = ("title", "anchor", "note", "columns", "rows")


@dataclass
class Stamp(Record):
    """When, where and on what a file was measured."""

    date_utc: str
    commit: str
    dirty: bool
    load_average: list[float]
    cores: int
    python: str
    mujoco: str
    wall_s: float = math.nan


@dataclass(frozen=True)
class Topic:
    """One measurement file: its name, title and the function that measures it."""

    name: str
    title: str
    measure: Callable[[], list[Section]]


def slug(title: str) -> str:
    """The anchor GitHub and MkDocs give a heading of ASCII words.

    Parameters
    ----------
    title
        The heading's text.

    Returns
    -------
    str
        Lower case, punctuation dropped, spaces as hyphens.
    """
    text = re.sub(r"[^\w\- ]", "", title.strip().lower())
    return text.replace(" ", "-")


def _git(*args: str) -> str:
    try:
        out = subprocess.run(
            ["git", *args], cwd=ROOT, capture_output=True, text=True, check=True, timeout=30
        )
    except (OSError, subprocess.SubprocessError):
        return ""
    return out.stdout.strip()


def stamp(wall_s: float = math.nan) -> Stamp:
    """The stamp of a measurement taken now, in this tree.

    Parameters
    ----------
    wall_s
        The measurement's wall time, s.

    Returns
    -------
    Stamp
        The commit is ``unknown`` outside a git tree; ``dirty`` is whether anything but
        `DEFAULT_OUT` differs from it.
    """
    status = _git("status", "--porcelain", "--", ".", f":!{DEFAULT_OUT.as_posix()}")
    try:
        mujoco_version = metadata.version("mujoco")
    except metadata.PackageNotFoundError:
        mujoco_version = "not installed"
    return Stamp(
        date_utc=datetime.now(UTC).replace(microsecond=0).isoformat(),
        commit=_git("rev-parse", "HEAD") or "unknown",
        dirty=bool(status),
        load_average=[round(x, 2) for x in os.getloadavg()],
        cores=os.cpu_count() or 1,
        python=platform.python_version(),
        mujoco=mujoco_version,
        wall_s=wall_s,
    )


def _cell(value) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value + 0.0:.4g}"  # no "-0"
    return str(value).replace("|", "\\|")


def _stamp_line(s: Stamp) -> str:
    load = " / ".join(f"{x:.2f}" for x in s.load_average)
    commit = s.commit + (" (dirty: the tree had uncommitted changes)" if s.dirty else "")
    return (
        f"Measured {s.date_utc} by `make measurements` at commit {commit}; load average "
        f"{load} (1 / 5 / 15 min) on {s.cores} cores; Python {s.python}, MuJoCo {s.mujoco}; "
        f"{s.wall_s:.0f} s wall. Generated: do not edit, regenerate."
    )


def render_markdown(topic: Topic, s: Stamp, sections: Sequence[Section]) -> str:
    """The Markdown file of one topic.

    Parameters
    ----------
    topic
        The topic (its title heads the file).
    s
        The measurement's stamp.
    sections
        The measured sections, each a heading, its note and a table.

    Returns
    -------
    str
        ``# title``, the stamp paragraph, then one ``##`` heading per section.
    """
    lines = [f"# {topic.title}", "", _stamp_line(s), ""]
    for sec in sections:
        lines += [f"## {sec.title}", "", sec.note, ""]
        if sec.columns:
            lines.append("| " + " | ".join(_cell(c) for c in sec.columns) + " |")
            lines.append("|" + "---|" * len(sec.columns))
            lines += ["| " + " | ".join(_cell(v) for v in row) + " |" for row in sec.rows]
            lines.append("")
    return "\n".join(lines)


def _plain(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def render_json(topic: Topic, s: Stamp, sections: Sequence[Section]) -> str:
    """The JSON twin of `render_markdown`: ``name``, ``title``, ``stamp``, ``sections``.

    Parameters
    ----------
    topic, s, sections
        As for `render_markdown`.

    Returns
    -------
    str
        Indented JSON; a non-finite number is ``null``.
    """
    doc = {
        "name": topic.name,
        "title": topic.title,
        "stamp": _plain_dict(s.to_dict()),
        "sections": [_plain_dict(sec.to_dict()) for sec in sections],
    }
    return json.dumps(doc, indent=1, allow_nan=False) + "\n"


def _plain_dict(d: dict) -> dict:
    return {k: _plain(v) for k, v in d.items()}


def write_topic(out: Path, topic: Topic, s: Stamp, sections: Sequence[Section]) -> list[Path]:
    """Write ``NAME.md`` and ``NAME.json`` into ``out``, both or neither.

    Parameters
    ----------
    out
        The folder (created if missing, and removed again when nothing is written).
    topic, s, sections
        As for `render_markdown`.

    Returns
    -------
    list of Path
        The two files written.
    """
    from contextlib import ExitStack

    from files import claim, commit_together

    texts = {"json": render_json(topic, s, sections), "md": render_markdown(topic, s, sections)}
    with ExitStack() as stack:  # both files or neither (a full disk keeps the old pair)
        targets = {
            ext: stack.enter_context(
                claim(
                    out / f"{topic.name}.{ext}", overwrite=True, what="measurement", together=True
                )
            )
            for ext in texts
        }
        written = [targets[ext].write_text(text) for ext, text in texts.items()]
        commit_together(targets.values())
    return written


def _pct(twin: float | None, ref: float | None) -> float | None:
    if twin is None or ref is None or ref == 0:
        return None
    return 100.0 * (twin - ref) / abs(ref)


def _beside(twin: float | None, ref: float | None) -> list:
    """The twin's value, the thesis's and how far the twin's is off it (%): three cells."""
    return [twin, ref, _pct(twin, ref)]


def _beside_columns(name: str, unit: str = "s") -> list[str]:
    """The headings of `_beside`'s three cells for the figure ``name`` in ``unit``."""
    return [f"{name} ({unit})", f"thesis {name}", f"{name} off (%)"]


# ------------------------------------------------------------------ the DC joints (tasrobot info)


def _joints() -> list[Section]:
    from lab.characterise import THESIS, measure_all
    from twin.arm import Arm

    res = {j: m.to_dict() for j, m in measure_all(Arm()).items()}
    rows = []
    for key, label, unit in (
        ("k", "velocity constant k", "V/s/V"),
        ("T3", "time constant T3", "s"),
        ("T4", "time constant T4", "s"),
        ("breakaway_v_max", "dead-space D (largest breakaway)", "V"),
        ("pot_v_per_deg", "feedback constant Kb", "V/deg"),
        ("pot_v_per_rad", "feedback constant", "V/rad"),
        ("ramp_slope_v_per_s", "ramp slope under Q", "V/s"),
        ("voltage_v", "step voltage Q", "V"),
        ("gravity_home_v", "gravity voltage at home (Vd)", "V"),
    ):
        row = [label, unit]
        for j in JOINTS:
            row += [res[j][key], THESIS[j].get(key)]
        rows.append(row)
    cols = ["quantity", "unit"] + [f"{j} {w}" for j in JOINTS for w in ("twin", "thesis")]
    bench = Section(
        "Bench characterisation",
        "`tasrobot info`: each DC joint on a fresh arm the thesis's way (§4.5 fixture, "
        "open-loop saturated ramp from 10 % of the range fitted by eq. 5.2-5's transient, "
        "slow breakaway ramps at 9 positions, the pot at both ends, gravity at home); "
        "thesis: eqs 5.2-9..11, Table 5.4-1 (D, Kb 20 V over the range).",
        cols,
        rows,
    )
    return [bench, _linear_section(), _t3_t4_section(res)]


def _linear_section() -> Section:
    from twin.modelling.true_linear import linear_model_fd

    rows = []
    for j in JOINTS:
        lp = linear_model_fd(None, j)
        k = lp.k / lp.identification_gain
        p = thesis.PLANTS[j]
        rows.append([j, *_beside(k, p.k), *_beside(lp.T3, p.t3_s), *_beside(lp.T4, p.t4_s)])
    return Section(
        "Linear motor model",
        "The frictionless MJCF's true linear model at home, fixture on "
        "(`twin.modelling.true_linear.linear_model_fd`), armature volts to pot volts, beside "
        "eqs 5.2-9..11.",
        ["joint", *_beside_columns("k", "V/s/V"), *_beside_columns("T3"), *_beside_columns("T4")],
        rows,
    )


def _t3_t4_section(res: dict) -> Section:
    rows = []
    for j in JOINTS:
        p = thesis.PLANTS[j]
        twin_sum = res[j]["T3"] + res[j]["T4"]
        ref = p.t3_s + p.t4_s
        rows.append([j, *_beside(twin_sum, ref)])
    return Section(
        "Step test against identification",
        "T3 + T4 as the step test above reads them (from rest, through the breakaway) "
        "against eqs 4.7-5's (the thesis's identified ones, carried into eqs 5.2-9..11).",
        ["joint", "step test T3+T4 (s)", "thesis T3+T4 (s)", "off (%)"],
        rows,
    )


# ------------------------------------------------------------------ §4.7 (tasrobot identify)


def _identify(joint: str, **kw) -> dict:
    from identification.workflow import identify_joint
    from twin.system import Twin

    return identify_joint(Twin(), joint, **kw).to_dict()


def _identification() -> list[Section]:
    from identification.experiment import thesis_settings
    from identification.prbs import PERIOD

    docs = {}
    for j in JOINTS:
        rotation = (thesis_settings(j).rotation + 2048) % PERIOD
        docs[j] = _identify(j, method="both", validation_rotation=rotation)
    rotated = {}
    for j in JOINTS:
        settings = replace(thesis_settings(j), rotation=1500)
        rotated[j] = _identify(j, settings=settings, method="thesis", step_test=False)
    return [
        _blackbox_section(docs),
        _greybox_section(docs),
        _residual_section(docs),
        _warning_section(docs),
        _rotated_section(rotated),
    ]


def _ci(u: dict | None, key: str) -> str | None:
    if not u or key not in u or u[key] is None:
        return None
    lo, hi = u[key]["ci95"]
    return f"{lo:.4g} … {hi:.4g}"


def _blackbox_section(docs: dict) -> Section:
    rows = []
    for j, d in docs.items():
        c, tl, th, u = d["continuous"], d["twin_linearised"], d["thesis"], d.get("uncertainty")
        val = d.get("validation") or {}
        for key in ("k", "T3", "T4"):
            rows.append(
                [
                    j,
                    key,
                    c[key],
                    _ci(u, key),
                    th[key],
                    _pct(c[key], th[key]),
                    tl[key],
                    _pct(c[key], tl[key]),
                ]
            )
        rows.append([j, "fit (%)", d["fit_percent"], None, None, None, None, None])
        rows.append([j, "fresh-data fit (%)", val.get("fit_percent"), None, None, None, None, None])
        rows.append([j, "samples", d["samples"], None, d["requested_samples"], None, None, None])
    return Section(
        "Black-box models",
        "`tasrobot identify --joint J` (SYSID1-4 at §4.7's settings, method both, fresh "
        "data from the PRBS rotated by 2048): the reported output-error model "
        "k/(s(T3 s+1)(T4 s+1)) (k per Lab Master DAC volt) with its 95 % interval, beside "
        "eqs 4.7-5 (converted with T = 0.05 s) and the twin's true linear model at the "
        "record's pose.",
        [
            "joint",
            "figure",
            "twin",
            "95 % interval",
            "thesis",
            "off thesis (%)",
            "twin linear",
            "off linear (%)",
        ],
        rows,
    )


def _greybox_section(docs: dict) -> Section:
    rows = []
    for j, d in docs.items():
        g = d.get("greybox")
        if not g:
            rows.append([j, "no grey-box", None, None, None, None])
            continue
        for name, p in g["parameters"].items():
            lo, hi = p["ci95"]
            rows.append([j, name, p["value"], f"{lo:.5g} … {hi:.5g}", None, None])
        tl = d["twin_linearised"]
        for key in ("k", "T3", "T4"):
            v = g["linear"][key]
            rows.append(
                [j, f"implied {key}", v, _ci(g.get("uncertainty"), key), tl[key], _pct(v, tl[key])]
            )
        rows.append([j, "fit (%)", g["fit_percent"], None, None, None])
        rows.append([j, "tight-spot share of samples", g["tight_spot"]["share"], None, None, None])
    return Section(
        "Grey-box models",
        "The friction-aware grey-box fitted to the same record (J kg m², b N m s/rad, "
        "L H, Coulomb level V), intervals the wider of the sandwich and the 5-block "
        "jackknife; the linear k, T3, T4 it implies against the twin's true linear model.",
        ["joint", "figure", "value", "95 % interval", "twin linear", "off (%)"],
        rows,
    )


def _residual_section(docs: dict) -> Section:
    rows = []
    for j, d in docs.items():
        r = d.get("residuals") or {}
        auto = max((abs(x) for x in r.get("autocorrelation", [])), default=None)
        cross = max((abs(x) for x in r.get("cross_correlation", [])), default=None)
        rows.append(
            [
                j,
                r.get("autocorrelation_ok"),
                auto,
                r.get("autocorrelation_bound"),
                r.get("cross_correlation_ok"),
                cross,
                r.get("cross_correlation_bound"),
            ]
        )
    return Section(
        "Residual tests",
        "The black-box model's residual tests (99 %): whitened autocorrelation and "
        "input-residual cross-correlation, each passed or failed, the largest abs(r) beside "
        "its bound (the grey-box's verdict is among the warnings below).",
        [
            "joint",
            "autocorrelation passes",
            "largest abs(r)",
            "bound",
            "cross-correlation passes",
            "largest abs(r)",
            "bound",
        ],
        rows,
    )


def _warning_section(docs: dict) -> Section:
    rows = [[j, w] for j, d in docs.items() for w in d["warnings"]]
    return Section(
        "Warnings",
        "Each joint's warnings as `tasrobot identify` prints them.",
        ["joint", "warning"],
        rows,
    )


def _rotated_section(rotated: dict) -> Section:
    rows = []
    for j, d in rotated.items():
        c, th = d["continuous"], d["thesis"]
        rows.append([j, d["samples"], *_beside(c["T3"], th["T3"]), *_beside(c["T4"], th["T4"])])
    return Section(
        "Rotated PRBS",
        "The thesis's method alone on a record with the PRBS rotated by 1500 (SYSID2's "
        "restart), beside eqs 4.7-5; the calibration fits the record as SYSID1 starts it.",
        ["joint", "samples", *_beside_columns("T3"), *_beside_columns("T4")],
        rows,
    )


# ------------------------------------------------------------------ §5.5 (tasrobot step)


def _step(joint: str, volts: float, **kw) -> dict:
    from lab.steptest import run_step_test
    from twin.system import Twin

    twin = Twin(analog_rate_hz=kw.pop("analog_rate_hz")) if "analog_rate_hz" in kw else Twin()
    return run_step_test(twin, joint=joint, volts=volts, **kw).to_dict()


_STEP_KEYS = (
    "overshoot_pct",
    "rise_time_s",
    "oscillation_time_s",
    "steady_state_error_deg",
    "ramp_slope_v_per_s",
    "velocity_constant",
    "settled",
)


def _steps() -> list[Section]:
    runs = {(j, v): _step(j, v) for j in JOINTS for v in (5.0, -5.0)}
    rows = []
    for (j, v), d in runs.items():
        t5, t6 = thesis.TABLE_5_5_5[j], thesis.TABLE_5_5_6[j]
        ref = v > 0
        rows.append(
            [j, f"{v:+.0f}"]
            + [d[k] for k in _STEP_KEYS]
            + [
                t5.overshoot_pct if ref else None,
                t6.overshoot_pct if ref else None,
                t5.rise_time_s if ref else None,
                t6.rise_time_s if ref else None,
            ]
        )
    compensated = Section(
        "Compensated steps",
        "`tasrobot step --joint J --volts ±5`: the step test through the host door, thesis "
        "gains and lag networks, normal orientation, 6 s, read by `lab.steptest.step_metrics`; "
        "the +5 V step beside Tables 5.5-5 (simulated) and 5.5-6 (measured).",
        [
            "joint",
            "V",
            "overshoot (%)",
            "rise (s)",
            "oscillation (s)",
            "steady-state error (deg)",
            "ramp slope (V/s)",
            "velocity constant",
            "settled",
            "Table 5.5-5 overshoot",
            "Table 5.5-6 overshoot",
            "Table 5.5-5 rise",
            "Table 5.5-6 rise",
        ],
        rows,
    )
    return [compensated, _short_run_section(runs), _board_rate_section(runs)]


def _short_run_section(runs: dict) -> Section:
    short = _step("body", 5.0, duration_s=1.0)
    rows = [
        [dur, d["settled"], d["final_change_pct"], d["overshoot_pct"], d["steady_state_error_deg"]]
        for dur, d in ((1.0, short), (6.0, runs[("body", 5.0)]))
    ]
    return Section(
        "A run too short to settle",
        "The body's +5 V step over 1 s against the default 6 s: `settled` needs the pot "
        "within 2 % of the step over the final 0.5 s; `tasrobot step` shows no overshoot "
        "or steady-state error for an unsettled run (the raw figures are shown here).",
        [
            "duration (s)",
            "settled",
            "final change (% of step)",
            "raw overshoot (%)",
            "raw steady-state error (deg)",
        ],
        rows,
    )


def _board_rate_section(runs: dict) -> Section:
    rows = []
    for j in JOINTS:
        base, fast = runs[(j, 5.0)], _step(j, 5.0, analog_rate_hz=1000.0)
        rows.append(
            [
                j,
                base["overshoot_pct"],
                fast["overshoot_pct"],
                fast["overshoot_pct"] - base["overshoot_pct"],
                base["rise_time_s"],
                fast["rise_time_s"],
                1e3 * (fast["rise_time_s"] - base["rise_time_s"]),
            ]
        )
    return Section(
        "Board rate",
        "The +5 V step with the analog board evaluated at 1 kHz against the default 500 Hz.",
        [
            "joint",
            "overshoot 500 Hz (%)",
            "overshoot 1 kHz (%)",
            "difference (points)",
            "rise 500 Hz (s)",
            "rise 1 kHz (s)",
            "difference (ms)",
        ],
        rows,
    )


# ------------------------------------------------------------------ ch. 5 (tasrobot design)


def _design() -> list[Section]:
    from controllers.compensation.design import design

    docs = {j: design(j).to_dict() for j in JOINTS}
    return [
        _margin_section(docs),
        _design_step_section(docs),
        _disturbance_section(),
        _band_section(),
        _inertia_section(),
    ]


def _margin_section(docs: dict) -> Section:
    from controllers.compensation.analysis import asymptotic_margins, joint_loop
    from controllers.compensation.plants import thesis_joint

    rows = []
    for j, d in docs.items():
        m, t2, t4 = d["margins"], thesis.TABLE_5_5_2_MARGINS[j], thesis.TABLE_5_5_4_MARGINS[j]
        un = asymptotic_margins(joint_loop(thesis_joint(j), gain=d["gain"], compensated=False))
        rows.append(
            [
                j,
                "uncompensated",
                m["uncompensated_gain_margin_db"],
                un.gain_margin_db,
                t2.gain_margin_db,
                m["uncompensated_phase_margin_deg"],
                un.phase_margin_deg,
                t2.phase_margin_deg,
            ]
        )
        rows.append(
            [
                j,
                "compensated",
                m["gain_margin_db"],
                m["asymptotic_gain_margin_db"],
                t4.gain_margin_db,
                m["phase_margin_deg"],
                m["asymptotic_phase_margin_deg"],
                t4.phase_margin_deg,
            ]
        )
    return Section(
        "Margins",
        "`tasrobot design --joint J` on the thesis's plants (eqs 5.2-9..11) at the thesis's "
        "gains and Table 5.5-4's lag networks: exact margins and those read off the Bode "
        "asymptotes, beside Tables 5.5-2 and 5.5-4 (— in a thesis column: printed unstable).",
        ["joint", "loop", *_margin_columns("GM", "dB"), *_margin_columns("PM", "deg")],
        rows,
    )


def _margin_columns(name: str, unit: str) -> list[str]:
    """The headings of one margin: exact, read off the asymptotes, the thesis's."""
    return [f"{name} ({unit})", f"asymptotic {name} ({unit})", f"thesis {name} ({unit})"]


def _design_step_section(docs: dict) -> Section:
    rows = []
    for j, d in docs.items():
        t5, t6 = thesis.TABLE_5_5_5[j], thesis.TABLE_5_5_6[j]
        for who, step, ref in (("model", d["model_step"], t5), ("twin", d["twin_step"], t6)):
            rows.append(
                [
                    j,
                    who,
                    step["overshoot_pct"],
                    ref.overshoot_pct,
                    step["rise_time_s"],
                    ref.rise_time_s,
                    step["oscillation_time_s"],
                    ref.oscillation_time_s,
                ]
            )
    return Section(
        "Model and twin steps",
        "The +5 V compensated step of the loop model (`controllers.compensation.loop_sim`, "
        "saturation before the lag network, Vd at its input) beside Table 5.5-5, and of the "
        "twin beside Table 5.5-6.",
        [
            "joint",
            "step",
            "overshoot (%)",
            "thesis overshoot",
            "rise (s)",
            "thesis rise",
            "oscillation (s)",
            "thesis oscillation",
        ],
        rows,
    )


def _model_step(joint: str, **options):
    from controllers.compensation.loop_sim import LoopOptions, simulate_step
    from controllers.compensation.plants import thesis_joint

    band = options.pop("band_pct", 0.2)
    r = simulate_step(thesis_joint(joint), options=LoopOptions(**options), band_pct=band)
    return r.characteristics


_TABLE_NAMES = {"TABLE_5_5_3": "Table 5.5-3", "TABLE_5_5_5": "Table 5.5-5"}


def _disturbance_section() -> Section:
    cases = (
        ("compensated, Vd before the lag network", {}, "TABLE_5_5_5"),
        ("compensated, Vd at the motor", {"disturbance_at": "motor_input"}, "TABLE_5_5_5"),
        ("compensated, no Vd", {"disturbance": False}, "TABLE_5_5_5"),
        ("uncompensated, with Vd", {"compensated": False}, "TABLE_5_5_3"),
        ("uncompensated, no Vd", {"compensated": False, "disturbance": False}, "TABLE_5_5_3"),
    )
    rows = []
    for j in ("shoulder", "elbow"):
        for label, options, table in cases:
            c, ref = _model_step(j, **options), getattr(thesis, table)[j]
            rows.append(
                [
                    j,
                    label,
                    c.overshoot_pct,
                    ref.overshoot_pct,
                    c.rise_time_s,
                    ref.rise_time_s,
                    _TABLE_NAMES[table],
                ]
            )
    return Section(
        "Disturbance placement",
        "The loop model's +5 V step with the gravity voltage Vd (Table 5.3-1) summed before "
        "the lag network, at the motor, or left out, and without the network.",
        ["joint", "loop", "overshoot (%)", "thesis overshoot", "rise (s)", "thesis rise", "table"],
        rows,
    )


def _band_section() -> Section:
    rows = []
    for j in JOINTS:
        for label, compensated, table in (
            ("compensated", True, thesis.TABLE_5_5_5),
            ("uncompensated", False, thesis.TABLE_5_5_3),
        ):
            narrow = _model_step(j, compensated=compensated, band_pct=0.2)
            wide = _model_step(j, compensated=compensated, band_pct=2.0)
            rows.append(
                [
                    j,
                    label,
                    narrow.oscillation_time_s,
                    wide.oscillation_time_s,
                    table[j].oscillation_time_s,
                ]
            )
    return Section(
        "Oscillation time band",
        "The loop model's transient oscillation time (first reaching of the target to the "
        "last exit from a band about the final value) at ±0.2 % and ±2 %, beside Tables "
        "5.5-5 (compensated) and 5.5-3 (uncompensated).",
        ["joint", "loop", "±0.2 % (s)", "±2 % (s)", "thesis (s)"],
        rows,
    )


def _inertia_section() -> Section:
    from controllers.compensation.inertia import inertia_comparison

    cmp = inertia_comparison()
    rows = []
    for which in ("compensated", "uncompensated"):
        v = cmp.variation(which)
        rows.append([which, v["rise_time_s"], 100.0 * v["rise_time_rel"], v["overshoot_pct"]])
    rows.append(["claim holds", cmp.compensator_reduces_variation, None, None])
    return Section(
        "Inertia variation",
        "§5.6: the body's +5 V step on the minimum- and maximum-inertia models (eqs 5.6-1, "
        "5.6-2), compensated and not; the change between the two.",
        [
            "loop",
            "rise-time change (s)",
            "relative rise-time change (%)",
            "overshoot change (points)",
        ],
        rows,
    )


# ------------------------------------------------------------------ §7.2 (teach, compile, replay)


def _replay() -> list[Section]:
    from controllers.trajectory.compiler import section_overshoots
    from controllers.trajectory.replay import compile_recording, replay, teach

    session = ROOT / "examples" / "pick_and_place.session"
    with tempfile.TemporaryDirectory(prefix="tasrobot-measurements-") as tmp:
        recording = Path(tmp) / "PICK.DAT"  # OPFILE's NAME.JOB and BUFFER.JOB go beside it
        teach(session, recording)
        job, _report, _ = compile_recording(recording, wrist_mode="K")
    main_run = replay(job, cycles=5)[0].summary.to_dict()
    scan = {d: replay(job, cycles=6, dwell_s=d)[0].summary.to_dict() for d in _DWELLS}
    return [
        _compile_section(job, section_overshoots(job)),
        _replay_section(main_run),
        _dwell_section(scan),
    ]


_DWELLS = (0.0, 1.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0)


def _compile_section(job, overshoots) -> Section:
    rows = []
    for k, (sec, o) in enumerate(zip(job.sections, overshoots, strict=True), start=1):
        codes = [round(float(c), 2) for c in o.overshoot_codes]  # as compile prints them
        rows.append([k, sec.n_points, float(sec.times_ms.sum()) / 1000.0, *codes])
    return Section(
        "Compile",
        "The example session (`examples/pick_and_place.session`) taught with LEARN and "
        "compiled with TRIM and SMOOTH (`tasrobot compile --wrist K`): each section's time "
        "and its spline's largest overshoot past its end points, per DC joint.",
        [
            "section",
            "points",
            "time (s)",
            "body overshoot (codes)",
            "shoulder overshoot (codes)",
            "elbow overshoot (codes)",
        ],
        rows,
    )


def _replay_section(s: dict) -> Section:
    rows = [
        [f, *s[k]]
        for f, k in (
            ("goal error, max (deg)", "goal_error_deg"),
            ("repeatability, cycles 2..N (deg RMS)", "repeatability_rms_deg"),
            ("first cycle against the steady ones (deg RMS)", "first_cycle_rms_deg"),
            ("tracking error, max (deg)", "max_tracking_error_deg"),
        )
    ]
    rows.append(["command sets", s["n_commands"], None, None])
    rows.append(["command sets per second of wall time", s["command_sets_per_s"], None, None])
    rows.append(["simulated over wall time", s["realtime_factor"], None, None])
    rows.append(["wrist and gripper as taught", s["wrist_ok"] and s["gripper_ok"], None, None])
    return Section(
        "Replay",
        "`tasrobot replay BUFFER.JOB --cycles 5` (GO with its default dwell at goal "
        "points, docs/decisions.md#go-dwell-scan); the wall-time figures depend on the "
        "machine and its load (stamp).",
        ["figure", "body", "shoulder", "elbow"],
        rows,
    )


def _dwell_section(scan: dict) -> Section:
    rows = [[d, *s["goal_error_deg"], *s["repeatability_rms_deg"]] for d, s in scan.items()]
    return Section(
        "Dwell scan",
        "GO's wait at each goal point (`tasrobot replay --dwell D --cycles 6`): the largest "
        "goal error and the repeatability (RMS spread of cycles 2..6) per joint; dwell 0 is "
        "the listing's GO.",
        [
            "dwell (s)",
            "body goal error (deg)",
            "shoulder goal error (deg)",
            "elbow goal error (deg)",
            "body repeatability (deg)",
            "shoulder repeatability (deg)",
            "elbow repeatability (deg)",
        ],
        rows,
    )


# ------------------------------------------------------------------ the calibration's figures


_FAMILIES = (
    (
        "Fitted figures",
        (
            "k.",
            "T3.",
            "T4.",
            "D.",
            "Vd.",
            "overshoot.",
            "rise.",
            "oscillation.",
            "limit_cycle.",
            "steady_state.",
            "goal_error.",
            "repeatability.",
        ),
    ),
    ("Estimator figures", ("rls.", "refinement.", "record.")),
    (
        "Direction figures",
        (
            "step_k.",
            "k_asymmetry.",
            "slope.",
            "step_overshoot.",
            "gravity_slope.",
            "vd.",
            "simulated_",
        ),
    ),
)


def _calibration() -> list[Section]:
    from calibration.fit import check

    t0 = time.perf_counter()
    cal = check()
    wall = time.perf_counter() - t0
    figures = [f.to_dict() for f in cal.figures]
    inside = sum(1 for f in figures if f["within_band"])
    head = Section(
        "Objective",
        "`tasrobot calibrate --check`: every figure of the committed MJCF, each in units of "
        "its band (docs: the calibration's objective).",
        ["figures", "within their band", "outside", "objective", "wall time (s)"],
        [[len(figures), inside, len(figures) - inside, cal.objective, wall]],
    )
    sections = [head]
    for title, prefixes in _FAMILIES:
        rows = [_figure_row(f) for f in figures if f["key"].startswith(prefixes)]
        sections.append(
            Section(
                title,
                "figure × source × thesis × twin; the residual is (twin − thesis)/band (±1 on the "
                "band; a bound only counts past it); weight 0: reported, not fitted.",
                ["figure", "source", "unit", "thesis", "twin", "residual", "weight", "in band"],
                rows,
            )
        )
    sections.insert(2, _by_joint_section(figures, _FAMILIES[0][1]))
    return sections


def _by_joint_section(figures: list[dict], prefixes: tuple[str, ...]) -> Section:
    table: dict[tuple[str, str, str], dict[str, dict]] = {}
    for f in figures:
        if f["joint"] in JOINTS and f["key"].startswith(prefixes):
            name = ".".join(p for p in f["key"].split(".") if p != f["joint"])
            table.setdefault((name, f["source"], f["unit"]), {})[f["joint"]] = f
    rows = []
    for (name, source, unit), by_joint in table.items():
        row = [name, source, unit]
        for j in JOINTS:
            f = by_joint.get(j)
            row += [None, None] if f is None else [f["thesis"], f["twin"]]
        rows.append(row)
    return Section(
        "Fitted figures by joint",
        "The fitted figures above, one row per figure and the joints side by side (the "
        "thesis's value is a bound where the figure above says so).",
        ["figure", "source", "unit"] + [f"{j} {w}" for j in JOINTS for w in ("thesis", "twin")],
        rows,
    )


def _figure_row(f: dict) -> list:
    bound = "≤ " if f["bound_only"] else ""
    return [
        f["key"],
        f["source"],
        f["unit"],
        f"{bound}{f['thesis']:.4g}",
        f["twin"],
        f["residual"],
        f["weight"],
        f["within_band"],
    ]


# ------------------------------------------------------------------ make bench's figures


def _bench() -> list[Section]:
    from tasrobot.commands.bench import measure

    groups = ("physical", "full", "identification", "trajectory", "cli", "realtime")
    figures, verdicts = measure(groups)
    rows = []
    for name, value in figures.items():
        v = verdicts.get(name)
        said = None if v is None else v["verdict"] + (f" ({v['reason']})" if v["reason"] else "")
        rows.append([name, value, None if v is None else v["target"], said])
    return [
        Section(
            "Figures and targets",
            f"`tasrobot bench --only {','.join(groups)}`: each figure, its target and its "
            "verdict, measured under the load in the stamp (the sweep group needs two free "
            "cores and is not run here). `machine.<group>.*` are the machine around each "
            "group: its load, free cores, and around the wall-time groups bare `mj_step`'s "
            "real-time factor alone and as two processes at once; `*_at_reference_speed` is "
            "a wall-time figure scaled to the speed the targets were set at "
            "([how](../decisions.md#bench-machine-speed)).",
            ["figure", "value", "target", "verdict"],
            rows,
        )
    ]


# ------------------------------------------------------------------ the test suite


def _collected() -> tuple[int, int]:
    out = subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=900,
    )
    m = re.search(r"(\d+)(?:/(\d+))? tests? collected", out.stdout)
    if m is None:
        raise RuntimeError(f"pytest --collect-only gave no count: {out.stdout[-300:]!r}")
    selected = int(m.group(1))
    return selected, int(m.group(2) or selected)


def _suite() -> list[Section]:
    default, total = _collected()
    return [
        Section(
            "Test count",
            "Tests `pytest --collect-only` finds: `make test`'s default selection (not slow) "
            "and the slow studies (`pytest -m slow`) it leaves out.",
            ["selection", "tests"],
            [["default (make test)", default], ["slow (-m slow)", total - default], ["all", total]],
        )
    ]


def _fidelity() -> list[Section]:
    from tasrobot.fidelity import measure_sections

    return measure_sections()


TOPICS: tuple[Topic, ...] = (
    Topic("joints", "DC joints measured the thesis's way", _joints),
    Topic("identification", "The §4.7 identification of the DC joints", _identification),
    Topic("steps", "The §5.5 step test through the host door", _steps),
    Topic("design", "Chapter 5's designs and the loop model", _design),
    Topic("replay", "Teach, compile and replay the example job", _replay),
    Topic("calibration", "The calibration's figures of the committed MJCF", _calibration),
    Topic("bench", "Performance figures (make bench)", _bench),
    Topic("suite", "The test suite", _suite),
    Topic("control", "The §8.2b digital laws against the lag networks", measure_control.measure),
    Topic(
        "fresh_fit",
        "Fits on fresh records",
        lambda: __import__("tasrobot.measure_fresh_fit", fromlist=["measure"]).measure(),
    ),  # noqa: E501
    Topic("profiles", "Where the waits go: profiles against bare MuJoCo", profiles.sections),
    Topic("fidelity", "The thesis reproduced: chs 3-7 item by item", _fidelity),
    Topic("coverage", "Identification on altered plants: coverage", measure_coverage.measure),
    Topic("structures", "Structures chosen on the frictionless joints", measure_structures.measure),
    Topic("calibration_time", "Where calibrate's time goes", measure_calibration_time.measure),
)


def _index(topics: Sequence[Topic]) -> str:
    lines = [
        "# Measurements",
        "",
        "Every twin figure the documentation quotes, written by `make measurements` "
        "(`python -m tasrobot.measurements`), never typed; each file is stamped with "
        "its date, commit and machine load. Regenerate one with `--only NAME`.",
        "",
    ]
    lines += [f"- [{t.title}]({t.name}.md) (`{t.name}.json`)" for t in topics]
    return "\n".join(lines) + "\n"


def _measure_one(topic: Topic, out: Path) -> float:
    t0 = time.perf_counter()
    sections = topic.measure()
    wall = time.perf_counter() - t0
    write_topic(out, topic, stamp(wall), sections)
    return wall


def run(out: Path, only: Sequence[str] | None = None, topics: Sequence[Topic] = TOPICS) -> int:
    """Measure each topic (or those named in ``only``) and write its files into ``out``.

    Parameters
    ----------
    out
        The folder to write into.
    only
        Topic names to run (default: all).
    topics
        The topics to choose from (default `TOPICS`).

    Returns
    -------
    int
        0 when every topic was written; 1 when one failed (named on stderr; its old files
        are left as they were, the others are written).
    """
    chosen = [t for t in topics if only is None or t.name in only]
    failed = []
    write_text(out / "README.md", _index(topics), overwrite=True, what="measurement index")
    for i, topic in enumerate(chosen, start=1):
        print(f"measurements [{i}/{len(chosen)}] {topic.name} ...", file=sys.stderr, flush=True)
        try:
            wall = _measure_one(topic, out)
        except Exception as exc:  # keep going: name it and exit non-zero at the end
            failed.append(topic.name)
            print(
                f"measurements: {topic.name} FAILED: {type(exc).__name__}: {exc}",
                file=sys.stderr,
                flush=True,
            )
            continue
        print(
            f"measurements [{i}/{len(chosen)}] {topic.name} written ({wall:.0f} s)",
            file=sys.stderr,
            flush=True,
        )
    if failed:
        print(f"measurements: failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m tasrobot.measurements``: parse the options and `run`.

    Parameters
    ----------
    argv
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0 done, 1 a topic failed, 2 a bad option.
    """
    names = [t.name for t in TOPICS]
    p = argparse.ArgumentParser(
        prog="python -m tasrobot.measurements",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--out", type=Path, default=DEFAULT_OUT, help="folder (default docs/measurements)"
    )
    p.add_argument(
        "--only",
        default=None,
        metavar="NAME[,NAME]",
        help=f"regenerate only these files, of {','.join(names)}",
    )
    args = p.parse_args(argv)
    only = None
    if args.only is not None:
        only = [n.strip() for n in args.only.split(",") if n.strip()]
        bad = [n for n in only if n not in names]
        if bad or not only:
            p.error(f"--only must name some of {','.join(names)}, got {args.only!r}")
    return run(args.out, only)


if __name__ == "__main__":
    sys.exit(main())

"""The ``control`` measurement: the §8.2b digital laws against the lag networks.

Written by ``make measurements`` into ``docs/measurements/control.md``.

Runs :func:`controllers.digital.compare.compare` on the 1987 host (every law, every
scenario, the example job taught and compiled as ``tasrobot control compare`` does) and
the loop rates on both host models, and tabulates them for ``docs/measurements/control.md``.
The inertia section's verdict is the one §5.6 asks of a compensator: which laws keep the
body's overshoot within :data:`INERTIA_TOLERANCE_PP` percentage points of their nominal
value at every extreme, and whether the lag network moves more.
"""

from __future__ import annotations

import math

__all__ = ["INERTIA_TOLERANCE_PP", "inertia_verdict", "measure", "verdict_text"]

INERTIA_TOLERANCE_PP = 2.0


def _r(x, n: int = 3):
    return None if x is None or not math.isfinite(x) else round(float(x), n)


def inertia_verdict(rows) -> dict[str, float]:
    """Per law, the largest |overshoot − nominal overshoot| over the inertia cases (pp).

    Parameters
    ----------
    rows
        :class:`controllers.digital.compare.LawRun` rows (the ``inertia-*`` ones are used).

    Returns
    -------
    dict
        Law name to its largest deviation (NaN if a run was stopped or undefined).
    """
    out: dict[str, float] = {}
    by_law: dict[str, dict[str, float]] = {}
    for r in rows:
        if r.scenario.startswith("inertia-"):
            by_law.setdefault(r.law, {})[r.scenario] = r.overshoot_pct
    for law, cases in by_law.items():
        nominal = cases.get("inertia-nominal", math.nan)
        others = [abs(v - nominal) for k, v in cases.items() if k != "inertia-nominal"]
        out[law] = max(others) if others and all(map(math.isfinite, others)) else math.nan
    return out


def _rates_section(section_cls):
    from controllers.digital.host_time import HOST_1987, MODERN, loop_timing
    from controllers.digital.laws import LAW_NAMES, LawSetup, build_law

    rows = []
    for name in LAW_NAMES:
        old = build_law(name, ("shoulder",), LawSetup(host=HOST_1987))
        new = build_law(name, ("shoulder",), LawSetup(host=MODERN))
        t_old, t_new = loop_timing(old, HOST_1987), loop_timing(new, MODERN)
        rows.append(
            [
                name,
                _r(t_old.sample_s * 1e3),
                _r(1.0 / old.period_s, 1),
                _r(t_new.sample_s * 1e6),
                _r(1.0 / new.period_s, 1),
            ]
        )
    return section_cls(
        "Loop rate per law",
        "One sample's host time (three ADIN, the law's arithmetic at §6.5's 8087 prices, "
        "its DAOUT or POSITN; `controllers.digital.host_time`) and the loop rate the "
        "comparison runs at (5 ms, or the shortest whole millisecond the host keeps), on the "
        "1987 IBM PC and on a modern PC.",
        ["law", "1987 sample (ms)", "1987 rate (Hz)", "modern sample (µs)", "modern rate (Hz)"],
        rows,
    )


_COLUMNS = [
    "law", "scenario", "joint", "start (V)", "step (V)", "overshoot (%)", "rise (s)",
    "settling (s)", "ss error (deg)", "tracking RMS (deg)", "goal error (deg)",
    "drive RMS (V)", "saturated (%)", "loop rate (Hz)", "stopped",
]  # fmt: skip


def _table_rows(rows):
    return [
        [
            r.law,
            r.scenario,
            r.joint,
            _r(r.start_v, 2),
            _r(r.step_v, 2),
            _r(r.overshoot_pct, 2),
            _r(r.rise_time_s),
            _r(r.settling_time_s),
            _r(r.steady_state_error_deg),
            _r(r.tracking_rms_deg),
            _r(r.goal_error_deg),
            _r(r.drive_rms_v, 2),
            _r(r.saturated_pct, 1),
            _r(r.loop_rate_hz, 1),
            r.stopped or "",
        ]
        for r in rows
    ]


def verdict_text(dev: dict[str, float]) -> str:
    """The sentence the inertia section states, from each law's largest change (pp)."""
    lag = dev.get("lag", math.nan)
    tol = INERTIA_TOLERANCE_PP
    within = [k for k, v in dev.items() if math.isfinite(v) and v <= tol]
    if math.isfinite(lag) and lag <= tol:
        return (
            f"the lag network itself moves {_r(lag, 2)} pp, within {tol:g} pp, so no law has "
            "to hold better than it here; within the tolerance: " + (", ".join(within) or "none")
        )
    holds = [k for k in within if k != "lag"]
    return f"the lag network moves {_r(lag, 2)} pp; within {tol:g} pp where it moves more: " + (
        ", ".join(holds) or "none"
    )


def _inertia_section(section_cls, rows):
    dev = inertia_verdict(rows)
    table = [
        [law, _r(v, 2), math.isfinite(v) and v <= INERTIA_TOLERANCE_PP] for law, v in dev.items()
    ]
    note = (
        "+5 V body steps at the shoulder/elbow poses of least and most body inertia and "
        "with a payload (the elbow's links twice as heavy): each law's largest change of "
        f"overshoot from its nominal value (percentage points); {verdict_text(dev)}. A run "
        "stopped at a joint's limit gives no figure."
    )
    return section_cls(
        "Inertia extremes", note, ["law", "largest change (pp)", "within 2 pp"], table
    )


def measure():
    """The control topic's sections (see the module docstring)."""
    from controllers.digital.compare import ALTERED, compare
    from tasrobot.commands.control import example_job
    from tasrobot.measurements import Section

    rows = compare(job=example_job())
    steps = [r for r in rows if r.scenario == "step"]
    others = [r for r in rows if r.scenario in ("altered", "replay")]
    inertia = [r for r in rows if r.scenario.startswith("inertia-")]
    return [
        _rates_section(Section),
        Section(
            "Steps",
            "`tasrobot control compare` on the 1987 host: ±5 V steps from -3, 0 and +3 V on "
            "each DC joint (`controllers.digital.compare`), every law at the digital seat.",
            _COLUMNS,
            _table_rows(steps),
        ),
        _inertia_section(Section, rows),
        Section(
            "Inertia runs", "The runs behind the verdict above.", _COLUMNS, _table_rows(inertia)
        ),
        Section(
            "Replay and altered plant",
            "One cycle of the example pick-and-place job's DC-joint path (shoulder and elbow "
            f"seated, the body on its lag loop), and ±5 V shoulder steps on {ALTERED} (no law "
            "was tuned on it).",
            _COLUMNS,
            _table_rows(others),
        ),
    ]

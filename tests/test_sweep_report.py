"""Tests of sweep.report: statistics against numpy, one PNG per figure."""

import math

import numpy as np
import pytest

from sweep.report import plot, summarise
from sweep.runs import ResultRow
from sweep.spec import parse_spec

SPEC = {
    "sweep": {"name": "syn", "experiment": "step", "figures": ["overshoot_pct", "rise_time_s"]},
    "axes": {"volts": [1.0, 2.0], "network": ["thesis", "none"]},
    "settings": {"joint": "elbow"},
}


def _rows(spec):
    rng = np.random.default_rng(0)
    out = []
    for r in spec.rows():
        figs = {"overshoot_pct": float(rng.normal(10, 2)), "rise_time_s": float(r.param("volts"))}
        error = "ValueError: boom" if r.index == 3 else None
        out.append(
            ResultRow(
                r.index,
                r.key,
                r.seed,
                "step",
                dict(r.params),
                {} if error else figs,
                error,
                0.1,
                "0.1.0",
            )
        )
    return out


def test_summary_matches_numpy_per_axis_value_and_skips_failed_runs():
    spec = parse_spec(SPEC)
    rows = _rows(spec)
    summary = {(s.figure, s.axis, s.value): s for s in summarise(rows, spec)}
    for value in (1.0, 2.0):
        ys = [
            r.figures["overshoot_pct"] for r in rows if not r.error and r.params["volts"] == value
        ]
        s = summary[("overshoot_pct", "volts", value)]
        assert s.n == len(ys)
        assert s.mean == pytest.approx(np.mean(ys)) and s.std == pytest.approx(
            np.std(ys, ddof=1) if len(ys) > 1 else math.nan, nan_ok=True
        )
        assert (s.min, s.max) == (min(ys), max(ys))
    one = summary[("rise_time_s", "network", "none")]  # run 3 (volts 2, none) failed
    assert one.n == 1 and math.isnan(one.std) and one.mean == 1.0


def test_plot_writes_one_png_per_figure(tmp_path):
    spec = parse_spec(SPEC)
    files = plot(_rows(spec), spec, tmp_path)
    assert [f.name for f in files] == ["overshoot_pct.png", "rise_time_s.png"]
    assert all(f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for f in files)

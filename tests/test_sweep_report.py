"""Tests of sweep.report: statistics against numpy, one PNG per figure."""

import dataclasses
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


def _flag(rows, indices):
    return [
        dataclasses.replace(r, warnings=["black-box k unreliable"]) if r.index in indices else r
        for r in rows
    ]


def test_the_summary_counts_the_flagged_runs_per_axis_value():
    spec = parse_spec(SPEC)
    rows = _flag(_rows(spec), {0, 2})  # volts 1 (thesis), volts 2 (thesis)
    summary = {(s.figure, s.axis, s.value): s for s in summarise(rows, spec)}
    assert summary[("overshoot_pct", "volts", 1.0)].flagged == 1
    assert summary[("overshoot_pct", "network", "thesis")].flagged == 2
    assert summary[("overshoot_pct", "network", "none")].flagged == 0
    plain = {(s.figure, s.axis, s.value): s for s in summarise(_rows(spec), spec)}
    assert all(s.flagged == 0 for s in plain.values())


def test_the_plot_rings_the_flagged_runs(tmp_path, monkeypatch):
    import matplotlib.axes

    rings = []
    real = matplotlib.axes.Axes.plot

    def spy(self, *args, **kwargs):
        if kwargs.get("mec") == "red":
            rings.append(list(args[0]))
        return real(self, *args, **kwargs)

    monkeypatch.setattr(matplotlib.axes.Axes, "plot", spy)
    spec = parse_spec(SPEC)
    plot(_flag(_rows(spec), {2}), spec, tmp_path)
    assert rings == [[2.0], [2.0]]  # run 2 (volts 2), once per figure's panel
    rings.clear()
    plot(_rows(spec), spec, tmp_path)
    assert rings == []

"""Tests of tasrobot.fidelity.dwell: the scan's rows, its section, and the decision it holds
(docs/decisions.md#go-dwell-scan)."""

from __future__ import annotations

import tempfile
from pathlib import Path
from types import SimpleNamespace

import pytest

from controllers.trajectory.programs.go_program import DEFAULT_DWELL_S
from tasrobot.fidelity import dwell


def test_cycle_time_is_the_mean_gap_between_steady_cycle_starts() -> None:
    fake = SimpleNamespace(cycle_starts=lambda: [1.0, 10.0, 22.0, 34.0])
    assert dwell._cycle_time_s(fake) == pytest.approx(12.0)  # cycles 2..4, not 1..2


def test_the_section_has_a_row_per_job_and_dwell() -> None:
    rows = [
        dwell.DwellRow("example", d, 4, [0.1, 0.2, 0.3], [0.001, 0.002, 0.003], 7.0 + d, "done")
        for d in (0.0, 2.0)
    ]
    sec = dwell.dwell_section(rows)
    assert sec.title == "GO's dwell scan" and sec.anchor == "gos-dwell-scan"
    assert sec.rows[1] == ["example", 2.0, 0.1, 0.2, 0.3, 0.003, 9.0]


def test_the_default_dwell_is_one_of_the_scanned() -> None:
    assert DEFAULT_DWELL_S in dwell.DWELLS_S and DEFAULT_DWELL_S > 0


@pytest.mark.slow
def test_the_two_point_job_misses_without_a_dwell_and_meets_1_deg_at_the_default() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        job = dwell.compiled_job("two-point", Path(tmp))
    none, default = dwell.scan_job("two-point", job, (0.0, DEFAULT_DWELL_S), cycles=3)
    assert max(none.goal_error_deg) > 1.0
    assert max(default.goal_error_deg) <= 1.0
    assert default.cycle_time_s > none.cycle_time_s

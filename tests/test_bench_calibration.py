"""The calibration's bench figures (tasrobot/bench/calibration.py)."""

import pytest

from calibration import fit
from tasrobot.bench.calibration import bench_calibration


def test_both_waits_are_timed_on_the_workers_asked_for(monkeypatch):
    seen = []

    def fake(name, figures):
        def run(*args, workers, **kw):
            seen.append((name, workers))
            return fit.Calibration("", (), figures)

        return run

    monkeypatch.setattr(fit, "check", fake("check", (1, 2, 3)))
    monkeypatch.setattr(fit, "calibrate", fake("calibrate", (1,)))
    out = bench_calibration(workers=3)
    assert seen == [("check", 3), ("calibrate", 3)]
    assert out["calibrate_check_figures"] == 3 and out["calibrate_figures"] == 1
    assert 0 <= out["calibrate_check_wall_s"] < 5 and 0 <= out["calibrate_wall_s"] < 5


@pytest.mark.slow
def test_the_check_on_two_workers_is_the_check_on_one():
    """`tasrobot calibrate --check`'s figures, bit for bit, however many workers ran them."""
    import json

    def figures(workers):  # as JSON text: a NaN figure equals itself there
        return json.dumps([f.to_dict() for f in fit.check(("elbow",), workers=workers).figures])

    assert figures(2) == figures(1)

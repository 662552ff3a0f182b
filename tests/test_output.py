"""Tests of tasrobot.output: strict JSON, whatever the result holds."""

import io
import json
import math
from types import SimpleNamespace

import numpy as np

from tasrobot.output import json_ready, print_json, progress_enabled


def test_non_finite_and_numpy_values_become_plain_json():
    obj = {
        "a": math.inf,
        "b": [1.0, math.nan, (2, -math.inf)],
        "c": np.float64(0.25),
        "d": np.array([[1, 2], [3, 4]]),
        "e": np.int32(7),
        "f": None,
        3: "key",
    }
    assert json_ready(obj) == {
        "a": None,
        "b": [1.0, None, [2, None]],
        "c": 0.25,
        "d": [[1, 2], [3, 4]],
        "e": 7,
        "f": None,
        "3": "key",
    }
    buf = io.StringIO()
    print_json(obj, stream=buf)
    assert json.loads(buf.getvalue())["c"] == 0.25
    assert "NaN" not in buf.getvalue() and "Infinity" not in buf.getvalue()


def test_progress_is_shown_unless_json_goes_to_a_script(monkeypatch):
    assert progress_enabled(SimpleNamespace(json=False))
    monkeypatch.setattr("sys.stderr", io.StringIO())
    assert not progress_enabled(SimpleNamespace(json=True))

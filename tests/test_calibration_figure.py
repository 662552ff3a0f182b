"""The calibration's figure record: residuals, bounds, the objective and its JSON form."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from calibration.figure import Figure, Weights, objective


def _fig(twin: float, **kw) -> Figure:
    base = dict(
        key="k.body.up",
        source="Table 5.2-2",
        joint="body",
        direction="up",
        unit="1/s",
        thesis=1.0,
        twin=twin,
        scale=0.05,
    )
    base.update(kw)
    return Figure(**base)


def test_residual_is_the_difference_in_units_of_the_band() -> None:
    assert _fig(1.05).residual == pytest.approx(1.0)
    assert _fig(0.9).residual == pytest.approx(-2.0)
    assert _fig(1.05).within_band and not _fig(1.051).within_band


def test_measured_numbers_of_any_numeric_type_are_held_as_python_floats() -> None:
    f = _fig(np.float64(1.05), thesis=1, scale=np.float32(0.05))
    assert [type(v) for v in (f.thesis, f.twin, f.scale)] == [float, float, float]
    assert f.thesis == 1.0 and f.twin == 1.05 and f.scale == pytest.approx(0.05)
    assert json.loads(json.dumps(f.to_dict()))["twin"] == 1.05


def test_a_bound_only_figure_counts_only_past_its_bound() -> None:
    under = _fig(0.5, bound_only=True, thesis=3.8, scale=0.38)
    assert under.residual == 0.0 and under.within_band
    over = _fig(4.56, bound_only=True, thesis=3.8, scale=0.38)
    assert over.residual == pytest.approx(2.0)


def test_objective_weighs_squares_and_charges_a_failed_measurement() -> None:
    figs = [_fig(1.1), _fig(1.05, weight=3.0), _fig(math.nan, key="x")]
    assert objective(figs) == pytest.approx(4.0 + 3.0 + 100.0)
    assert objective([_fig(1.0, weight=0.0)]) == 0.0


@pytest.mark.parametrize("bad", [dict(scale=0.0), dict(scale=math.inf), dict(weight=-1.0)])
def test_bad_scale_or_weight_is_refused(bad: dict) -> None:
    with pytest.raises(ValueError, match="k.body.up"):
        _fig(1.0, **bad)


def test_json_form_names_the_residual_and_has_no_nan() -> None:
    d = _fig(math.nan).to_dict()
    assert d["twin"] is None and d["key"] == "k.body.up" and "within_band" in d
    json.dumps(d, allow_nan=False)


def test_a_bound_only_figure_is_within_its_band_only_at_or_below_the_bound() -> None:
    assert _fig(3.8, bound_only=True, thesis=3.8, scale=0.38).within_band
    assert not _fig(3.9, bound_only=True, thesis=3.8, scale=0.38).within_band


def test_a_band_may_differ_below_the_thesis_value() -> None:
    rise = _fig(0.8, thesis=2.0, scale=0.4, scale_below=1.2)
    assert rise.residual == pytest.approx(-1.0) and rise.within_band
    assert _fig(2.4, thesis=2.0, scale=0.4, scale_below=1.2).residual == pytest.approx(1.0)
    assert not _fig(0.7, thesis=2.0, scale=0.4, scale_below=1.2).within_band
    with pytest.raises(ValueError, match="scale_below"):
        _fig(1.0, scale_below=0.0)


def test_an_unmeasured_bound_only_figure_has_no_residual_and_is_out_of_band() -> None:
    f = _fig(math.nan, bound_only=True)
    assert math.isnan(f.residual) and not f.within_band
    assert objective([f]) == pytest.approx(100.0)


def test_weights_are_a_read_only_mapping_changed_only_in_kinds_they_have() -> None:
    w = Weights(k=1.0, vd=0.5)
    assert dict(w) == {"k": 1.0, "vd": 0.5} and w["vd"] == 0.5
    changed = w.replace(vd=2.0)
    assert dict(changed) == {"k": 1.0, "vd": 2.0} and w["vd"] == 0.5
    with pytest.raises(ValueError, match="no figure kind slope"):
        w.replace(slope=1.0)
    with pytest.raises(TypeError):
        w["k"] = 2.0  # type: ignore[index]


@pytest.mark.parametrize("bad", [-1.0, math.nan, True, "1"])
def test_a_weight_must_be_a_non_negative_number(bad) -> None:
    with pytest.raises(ValueError, match="weight of k"):
        Weights(k=bad)
    assert Weights(k=0.0)["k"] == 0.0

"""The Bode figure as a Rerun recording: read back, the values are the curves' own."""

import numpy as np
import pytest
import rerun.blueprint as rrb
from rerun.chunk import RrdReader

from viz.bode import (
    TIMELINE,
    BodeCurve,
    BodePoints,
    bode_blueprint,
    frequency_index,
    save_bode,
)


def _column(store, entity):
    """(log_frequency, value) of one scalar series, in frequency order."""
    idx, vals = [], []
    for chunk in store.stream().filter(content=entity, components=["Scalars:scalars"]):
        rb = chunk.to_record_batch()
        names = rb.schema.names
        if TIMELINE not in names:
            continue
        idx += rb.column(names.index(TIMELINE)).cast("int64").to_pylist()
        vals += [v[0] for v in rb.column(names.index("Scalars:scalars")).to_pylist()]
    order = np.argsort(idx)
    return np.asarray(idx)[order], np.asarray(vals)[order]


@pytest.fixture(scope="module")
def figure(tmp_path_factory):
    f = np.logspace(-1, 1, 30)
    g = 2.0 / (2j * np.pi * f * (1 + 0.05j * 2 * np.pi * f))
    mag = np.column_stack([0.9 * abs(g), 1.1 * abs(g)])
    phase = np.column_stack([np.angle(g) - 0.1, np.angle(g) + 0.1])
    curve = BodeCurve("model", f, g, mag, phase, (255, 127, 14))
    pts = BodePoints("sines", f[[3, 20]], g[[3, 20]], (240, 240, 240))
    path = tmp_path_factory.mktemp("bode") / "b.rrd"
    save_bode(path, "test figure", [curve], [pts])
    return f, g, path


def test_curves_bands_and_points_read_back_in_db_and_degrees(figure):
    f, g, path = figure
    store = RrdReader(path).store()
    idx, mag = _column(store, "/bode/magnitude/curve0")
    np.testing.assert_array_equal(idx, np.round(1000 * np.log10(f)))
    np.testing.assert_allclose(mag, 20 * np.log10(abs(g)), rtol=1e-12)
    _, phase = _column(store, "/bode/phase/curve0")
    np.testing.assert_allclose(phase, np.degrees(np.unwrap(np.angle(g))), rtol=1e-12)
    _, high = _column(store, "/bode/magnitude/curve0_band/high")
    np.testing.assert_allclose(high - mag, 20 * np.log10(1.1), rtol=1e-9)
    _, low = _column(store, "/bode/phase/curve0_band/low")
    np.testing.assert_allclose(phase - low, np.degrees(0.1), rtol=1e-9)
    idx_p, mag_p = _column(store, "/bode/magnitude/points0")
    np.testing.assert_allclose(mag_p, 20 * np.log10(abs(g[[3, 20]])), rtol=1e-12)
    assert len(RrdReader(path).blueprints()) == 1


def test_the_file_policy_and_bad_frequencies(figure):
    f, g, path = figure
    curve = BodeCurve("model", f, g, None, None, (1, 2, 3))
    with pytest.raises(FileExistsError):
        save_bode(path, "again", [curve])
    with pytest.raises(ValueError, match="frequencies > 0"):
        frequency_index(np.array([0.0, 1.0]))
    with pytest.raises(ValueError, match="at least one frequency"):
        save_bode(path.with_name("empty.rrd"), "empty", [])
    assert frequency_index(np.array([0.1, 1.0, 10.0])).tolist() == [-1000, 0, 1000]


def _legend_names(path, view: str) -> dict[str, set[str]]:
    """Each logged series of one view (``magnitude`` or ``phase``): entity → its names."""
    store = RrdReader(path).store()
    found: dict[str, set[str]] = {}
    for comp in ("SeriesLines:names", "SeriesPoints:names"):
        for chunk in store.stream().filter(content=f"/bode/{view}/**", components=[comp]):
            rb = chunk.to_record_batch()
            values = rb.column(rb.schema.names.index(comp)).to_pylist()
            found.setdefault(str(chunk.entity_path), set()).update(n for row in values for n in row)
    return found


def test_each_legend_holds_one_entry_per_curve_its_band_under_its_name(tmp_path):
    """Seven curves with bands and a set of points: the viewer's legend merges series of
    one name, so every band edge carries its curve's name and each view's legend has
    eight entries, the curves' and the points' own; the note sits beside the plots."""
    f = np.logspace(-1, 1, 12)
    g = 1.0 / (1j * f)
    band = np.column_stack([0.9 * abs(g), 1.1 * abs(g)])
    phase = np.column_stack([np.angle(g) - 0.1, np.angle(g) + 0.1])
    curves = [BodeCurve(f"class {i}", f, g * (1 + i), band, phase, (i, 2, 3)) for i in range(7)]
    path = tmp_path / "seven.rrd"
    save_bode(path, "seven", curves, [BodePoints("sines", f[:3], g[:3], (9, 9, 9))])
    for view in ("magnitude", "phase"):
        found = _legend_names(path, view)
        assert len(found) == 7 * 3 + 1  # each curve, its two edges, the points
        assert {n for names in found.values() for n in names} == {
            *(c.name for c in curves),
            "sines",
        }
        for i, curve in enumerate(curves):
            for entity in (f"curve{i}", f"curve{i}_band/low", f"curve{i}_band/high"):
                assert found[f"/bode/{view}/{entity}"] == {curve.name}
    layout = bode_blueprint("seven", (-1000, 1000)).root_container
    assert isinstance(layout, rrb.Horizontal)
    plots, note = layout.contents
    assert isinstance(note, rrb.TextDocumentView) and isinstance(plots, rrb.Vertical)

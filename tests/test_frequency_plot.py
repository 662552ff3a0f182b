"""The Bode PNG of ``tasrobot frequency``: drawn from a study, through the file policy."""

import dataclasses

import numpy as np
import pytest

from identification import frequency_response as fr
from identification.frequency_study import FrequencyStudy, SinePoint
from tasrobot.frequency_plot import write_png


def _study():
    f = np.linspace(0.1, 10.0, 40)
    g = 3.0 / (2j * np.pi * f * (1 + 0.1j * f))
    spectral = fr.FrequencyEstimate(f, g, np.full(f.size, 0.99), 0.05 * np.abs(g), 15)
    lines = f[[3, 10, 30]]
    gl = g[[3, 10, 30]]
    band = fr.ModelBand(
        lines,
        gl,
        np.column_stack([0.98 * abs(gl), 1.02 * abs(gl)]),
        np.column_stack([np.angle(gl) - 0.02, np.angle(gl) + 0.02]),
    )
    sines = [
        SinePoint(float(x), float(abs(v)), float(np.degrees(np.angle(v))), 1e-3, True, True)
        for x, v in zip(lines, gl, strict=True)
    ]
    return FrequencyStudy("body", 0.05, spectral, band, 3.0, 0.02, 0.05, sines)


def test_the_png_is_written_once_and_refused_over_an_existing_file(tmp_path):
    path = write_png(_study(), tmp_path / "bode.png")
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    with pytest.raises(FileExistsError):
        write_png(_study(), path)
    assert path.read_bytes() == data


def test_the_rerun_figure_holds_the_three_responses(tmp_path):
    from rerun.chunk import RrdReader

    from tasrobot.frequency_plot import bode_parts, write_rrd

    study = _study()
    curves, points = bode_parts(study)
    assert [c.name.split()[0] for c in curves] == ["spectral", "thesis"]
    np.testing.assert_allclose(points[0].response, study.model.response, rtol=1e-9)
    # the spectral region's phase band: ± asin(r/|G|) about G
    half = np.arcsin(0.05)
    np.testing.assert_allclose(np.diff(curves[0].phase_band_rad, axis=1).ravel(), 2 * half)
    path = write_rrd(study, tmp_path / "bode.rrd")
    schema = str(RrdReader(path).store().schema())
    for entity in ("bode/magnitude/curve0", "bode/phase/curve1_band/high", "points0"):
        assert entity in schema


def _with_classes():
    """The study with the six classes of ``tasrobot structures``, each band ±(5 + i) %."""
    from identification.frequency_study import ClassCurve

    study = _study()
    f, g = study.spectral.frequency_hz, study.spectral.response
    names = ["oe", "thesis", "n4sid", "arx", "bj", "armax"]
    classes = [
        ClassCurve(
            name,
            "nb=3, nf=3, nk=1",
            99.0 - i,
            fr.ModelBand(
                f,
                g * (1 + 0.01 * i),
                np.column_stack([(0.95 - 0.01 * i) * abs(g), (1.05 + 0.01 * i) * abs(g)]),
                np.column_stack([np.angle(g) - 0.05, np.angle(g) + 0.05]),
            ),
        )
        for i, name in enumerate(names)
    ]
    return dataclasses.replace(study, classes=classes)


def test_every_fitted_class_is_a_named_coloured_curve_with_its_band(tmp_path):
    from rerun.chunk import RrdReader

    from tasrobot.frequency_plot import bode_parts, write_rrd
    from viz.layout import CLASS_COLOURS

    study = _with_classes()
    curves, _ = bode_parts(study)
    assert [c.name.split("(")[0].split()[0] for c in curves[1:]] == [
        "thesis", "ARX", "ARMAX", "OE", "BJ", "N4SID"
    ]  # fmt: skip
    for curve, key in zip(curves[1:], CLASS_COLOURS, strict=True):
        colour_name, rgb = CLASS_COLOURS[key]
        assert f"[{colour_name}]" in curve.name and curve.colour == rgb
        source = next(c for c in study.classes if c.name == key)
        np.testing.assert_allclose(curve.magnitude_band, source.band.magnitude_band)
    assert len({c.colour for c in curves}) == len(curves)
    path = write_rrd(study, tmp_path / "six.rrd")
    schema = str(RrdReader(path).store().schema())
    assert all(f"bode/magnitude/curve{i}_band/low" in schema for i in range(7))
    png = write_png(study, tmp_path / "six.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

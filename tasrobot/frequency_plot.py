"""The pictures of ``tasrobot frequency``: a joint's Bode plot three ways (§4.4, §4.7).

Magnitude and phase of the spectral estimate with its 95 % region, each fitted class's
response (the classes ``tasrobot structures`` fits: ARX, ARMAX, OE, BJ, N4SID and the
thesis class) with its light 95 % band, and the stepped sines as points: drawn with
matplotlib (headless, the Agg backend) into a PNG (:func:`write_png`), or as a Rerun
recording (:func:`write_rrd`, :mod:`viz.bode`); each class's colour is the views' palette's
(``viz/colours.toml``, :data:`viz.layout.CLASS_COLOURS`), the same in both.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from viz.layout import CLASS_COLOURS

__all__ = ["bode_parts", "model_curves", "write_png", "write_rrd"]

#: The band's opacity in the PNG: light enough for six to overlap.
BAND_ALPHA = 0.12


def model_curves(study) -> list[tuple[str, str, object]]:
    """Each fitted class of ``study``, in :data:`CLASS_COLOURS`' order.

    Parameters
    ----------
    study : identification.frequency_study.FrequencyStudy
        With the classes ``tasrobot structures`` fits, or without (an older record).

    Returns
    -------
    list of (str, str, identification.frequency_response.ModelBand)
        ``(legend label, class key, band)``: the classes of ``tasrobot structures``, or
        the thesis class alone for a study without them.
    """
    if not study.classes:
        band = study.model_curve if study.model_curve is not None else study.model
        return [("thesis class k/(s(T3 s+1)(T4 s+1)) [orange]", "thesis", band)]
    rank = {key: i for i, key in enumerate(CLASS_COLOURS)}
    rows = sorted(study.classes, key=lambda c: rank.get(c.name, len(rank)))
    return [(_label(c), c.name, c.band) for c in rows]


def _rgb(key: str) -> tuple[int, int, int]:
    return CLASS_COLOURS.get(key, ("grey", (128, 128, 128)))[1]


def _label(curve) -> str:
    name = "thesis class k/(s(T3 s+1)(T4 s+1))" if curve.name == "thesis" else curve.name.upper()
    orders = "" if curve.name == "thesis" else f"({curve.orders})"
    colour = CLASS_COLOURS.get(curve.name, ("grey", None))[0]
    return f"{name}{orders} [{colour}], fit {curve.validation_fit_percent:.1f} %"


def _axes(study):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (mag, phase) = plt.subplots(2, 1, sharex=True, figsize=(9, 8))
    est = study.spectral
    amp = np.abs(est.response)
    mag.fill_between(
        est.frequency_hz,
        np.maximum(amp - est.radius95, 1e-6),
        amp + est.radius95,
        color="tab:blue",
        alpha=0.2,
        label="spectral estimate [blue], 95 % region",
    )
    mag.loglog(est.frequency_hz, amp, color="tab:blue", lw=1)
    ph = np.degrees(np.unwrap(np.angle(est.response)))
    phase.semilogx(est.frequency_hz, ph, color="tab:blue", lw=1)
    return fig, mag, phase, plt


def _draw_model(mag, phase, label: str, key: str, band) -> None:
    """One model's response and its light 95 % band on both axes."""
    colour = tuple(c / 255 for c in _rgb(key))
    f = band.frequency_hz
    mag.fill_between(f, *band.magnitude_band.T, color=colour, alpha=BAND_ALPHA, lw=0)
    mag.loglog(f, np.abs(band.response), color=colour, lw=1.2, label=label)
    centre = np.unwrap(np.angle(band.response))
    shift = centre - np.angle(band.response)
    edges = np.degrees(band.phase_band_rad + shift[:, None])
    phase.fill_between(f, *edges.T, color=colour, alpha=BAND_ALPHA, lw=0)
    phase.semilogx(f, np.degrees(centre), color=colour, lw=1.2)


def write_png(study, path: str | Path, *, overwrite: bool = False) -> Path:
    """Draw ``study`` (:class:`identification.frequency_study.FrequencyStudy`) into the PNG
    ``path`` through the file policy of :mod:`files` (``overwrite`` to replace a file);
    returns the path written."""
    import io

    from files import write_bytes

    fig, mag, phase, plt = _axes(study)
    for label, key, band in model_curves(study):
        _draw_model(mag, phase, label, key, band)
    sf = [p.frequency_hz for p in study.sines]
    mag.loglog(sf, [p.magnitude for p in study.sines], "k^", label="stepped sines [black]")
    phase.semilogx(sf, np.degrees(np.unwrap(np.radians([p.phase_deg for p in study.sines]))), "k^")
    mag.set_ylabel("|G| (ADC code per DAC code)")
    phase.set_ylabel("phase (deg)")
    phase.set_xlabel("frequency (Hz)")
    mag.set_title(f"{study.joint}: spectral estimate, stepped sines, fitted models (95 % bands)")
    mag.legend(loc="lower left", fontsize=7)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return write_bytes(path, buf.getvalue(), overwrite=overwrite, what="PNG")


def _spectral_phase_band(est) -> np.ndarray:
    """The spectral region's phase band (rad): ± asin(radius/|G|), a half turn where the
    region holds the origin."""
    amp = np.abs(est.response)
    half = np.where(
        est.radius95 < amp,
        np.arcsin(np.minimum(est.radius95 / np.maximum(amp, 1e-300), 1.0)),
        np.pi,
    )
    centre = np.angle(est.response)
    return np.column_stack([centre - half, centre + half])


def bode_parts(study):
    """The study's curves and points as :mod:`viz.bode` records.

    Parameters
    ----------
    study
        A :class:`identification.frequency_study.FrequencyStudy`.

    Returns
    -------
    tuple of list of viz.bode.BodeCurve and list of viz.bode.BodePoints
        The spectral estimate (without its DC line) and each fitted class
        (:func:`model_curves`), each with its 95 % band; the stepped sines.
    """
    from viz.bode import BodeCurve, BodePoints

    est = study.spectral
    keep = est.frequency_hz > 0
    amp = np.abs(est.response)
    region = np.column_stack([np.maximum(amp - est.radius95, 1e-12), amp + est.radius95])
    spectral = BodeCurve(
        "spectral estimate [blue]",
        est.frequency_hz[keep],
        est.response[keep],
        region[keep],
        _spectral_phase_band(est)[keep],
        (31, 119, 180),
    )
    models = [
        BodeCurve(
            _short(key),
            band.frequency_hz,
            band.response,
            band.magnitude_band,
            band.phase_band_rad,
            _rgb(key),
        )
        for label, key, band in model_curves(study)
    ]
    sines = study.sines
    g = np.array([p.magnitude * np.exp(1j * np.radians(p.phase_deg)) for p in sines])
    points = BodePoints(
        "stepped sines [white]", np.array([p.frequency_hz for p in sines]), g, (240, 240, 240)
    )
    return [spectral, *models], [points]


def _short(key: str) -> str:
    """A class's name in the Rerun legend: the class and its colour (the figure's note
    has its orders and fit, :func:`_label`)."""
    name = "thesis class" if key == "thesis" else key.upper()
    return f"{name} [{CLASS_COLOURS.get(key, ('grey', None))[0]}]"


def write_rrd(study, path: str | Path, *, overwrite: bool = False) -> Path:
    """The Bode figure of ``study`` as a Rerun recording at ``path`` (:func:`viz.bode.
    save_bode`, through :mod:`files`; ``overwrite`` to replace a file); returns the path."""
    from viz.bode import save_bode

    curves, points = bode_parts(study)
    title = f"{study.joint}: Bode, spectral estimate, stepped sines and fitted models"
    notes = [label for label, _, _ in model_curves(study)]
    return save_bode(path, title, curves, points, notes=notes, overwrite=overwrite)

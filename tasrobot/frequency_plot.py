"""The pictures of ``tasrobot frequency``: a joint's Bode plot three ways (§4.4, §4.7).

Magnitude and phase of the spectral estimate with its 95 % region, the thesis-class
model's response with its 95 % band, and the stepped sines as points: drawn with
matplotlib (headless, the Agg backend) into a PNG (:func:`write_png`), or as a Rerun
recording (:func:`write_rrd`, :mod:`viz.bode`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["bode_parts", "write_png", "write_rrd"]


def _axes(study):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (mag, phase) = plt.subplots(2, 1, sharex=True, figsize=(8, 6.5))
    est = study.spectral
    amp = np.abs(est.response)
    mag.fill_between(
        est.frequency_hz,
        np.maximum(amp - est.radius95, 1e-6),
        amp + est.radius95,
        color="tab:blue",
        alpha=0.2,
        label="spectral estimate, 95 % region",
    )
    mag.loglog(est.frequency_hz, amp, color="tab:blue", lw=1)
    ph = np.degrees(np.unwrap(np.angle(est.response)))
    phase.semilogx(est.frequency_hz, ph, color="tab:blue", lw=1)
    return fig, mag, phase, plt


def write_png(study, path: str | Path, *, overwrite: bool = False) -> Path:
    """Draw ``study`` (:class:`identification.frequency_study.FrequencyStudy`) into the PNG
    ``path`` through the file policy of :mod:`files` (``overwrite`` to replace a file);
    returns the path written."""
    import io

    from files import write_bytes

    fig, mag, phase, plt = _axes(study)
    band = study.model
    f = band.frequency_hz
    mag.fill_between(
        f,
        band.magnitude_band[:, 0],
        band.magnitude_band[:, 1],
        color="tab:orange",
        alpha=0.3,
        label="thesis-class model, 95 % band",
    )
    mag.loglog(f, np.abs(band.response), "o-", color="tab:orange", ms=3)
    phase.semilogx(
        f, np.degrees(np.unwrap(np.angle(band.response))), "o-", color="tab:orange", ms=3
    )
    sf = [p.frequency_hz for p in study.sines]
    mag.loglog(sf, [p.magnitude for p in study.sines], "k^", label="stepped sines")
    phase.semilogx(sf, np.degrees(np.unwrap(np.radians([p.phase_deg for p in study.sines]))), "k^")
    mag.set_ylabel("|G| (ADC code per DAC code)")
    phase.set_ylabel("phase (deg)")
    phase.set_xlabel("frequency (Hz)")
    mag.set_title(f"{study.joint}: spectral estimate, stepped sines, thesis-class model")
    mag.legend(loc="lower left")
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
        The spectral estimate (without its DC line) and the thesis-class model, each with
        its 95 % band; the stepped sines.
    """
    from viz.bode import BodeCurve, BodePoints

    est = study.spectral
    keep = est.frequency_hz > 0
    amp = np.abs(est.response)
    region = np.column_stack([np.maximum(amp - est.radius95, 1e-12), amp + est.radius95])
    spectral = BodeCurve(
        f"spectral estimate ({est.segments} segments)",
        est.frequency_hz[keep],
        est.response[keep],
        region[keep],
        _spectral_phase_band(est)[keep],
        (31, 119, 180),
    )
    band = study.model_curve if study.model_curve is not None else study.model
    model = BodeCurve(
        "thesis-class model k/(s(T3 s+1)(T4 s+1))",
        band.frequency_hz,
        band.response,
        band.magnitude_band,
        band.phase_band_rad,
        (255, 127, 14),
    )
    sines = study.sines
    g = np.array([p.magnitude * np.exp(1j * np.radians(p.phase_deg)) for p in sines])
    points = BodePoints(
        "stepped sines", np.array([p.frequency_hz for p in sines]), g, (240, 240, 240)
    )
    return [spectral, model], [points]


def write_rrd(study, path: str | Path, *, overwrite: bool = False) -> Path:
    """The Bode figure of ``study`` as a Rerun recording at ``path`` (:func:`viz.bode.
    save_bode`, through :mod:`files`; ``overwrite`` to replace a file); returns the path."""
    from viz.bode import save_bode

    curves, points = bode_parts(study)
    title = f"{study.joint}: Bode, three ways"
    return save_bode(path, title, curves, points, overwrite=overwrite)

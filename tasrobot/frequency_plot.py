"""The picture of ``tasrobot frequency``: a joint's Bode plot three ways (§4.4, §4.7).

Magnitude and phase of the spectral estimate with its 95 % region, the thesis-class
model's response with its 95 % band, and the stepped sines as points, drawn with
matplotlib (headless, the Agg backend) into a PNG.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["write_png"]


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

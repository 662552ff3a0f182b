"""Loop models, stability margins and plots (thesis §5.5, Tables 5.5-2 and 5.5-4).

The open loop of a DC joint (Fig. 4.1-1, the non-linearities removed) is::

    L(s) = A · Gc(s) · G(s),   Gc(s) = (T1 s + 1)/(T2 s + 1),   G(s) = k/(s(Ta s+1)(Tb s+1))

built as a ``control.TransferFunction`` by :func:`loop_tf`.

Two sets of margins are given:

* :func:`exact_margins` — from the exact frequency response: the gain crossover (|L| = 1)
  and phase crossover (arg L = -180°) are found by root bracketing on a log-spaced grid and
  refined with ``scipy.optimize.brentq``; tested against ``control.margin``.
* :func:`asymptotic_margins` — **the thesis's method** (Tables 5.5-2/5.5-4 were read off
  hand-drawn Bode plots): the magnitude is the straight-line asymptote (each factor
  (T s + 1) taken as 1 below its corner 1/T and T·ω above; the integrator as 1/ω), the
  phase is the exact phase.  Crossovers are then read where the asymptote crosses 0 dB
  and where the phase crosses -180°.  This reproduces the printed margins where the exact
  ones do not (the figures: docs/thesis-errata.md#asymptotic-margins; test_analysis
  asserts them).

:func:`settling_time_s` reads the ±2 % settling time of a step.  Plot helpers
(:func:`bode_plot`, with the margins written on it, and :func:`step_plot`) import matplotlib
lazily, so the module works without it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import control
import numpy as np
from scipy.optimize import brentq

from controllers.compensation.plants import JointData, lag_tf, plant_tf
from records import Record

__all__ = [
    "Margins",
    "loop_tf",
    "joint_loop",
    "exact_margins",
    "asymptotic_margins",
    "asymptotic_magnitude",
    "bode_plot",
    "step_plot",
]


@dataclass(frozen=True)
class Margins(Record):
    """Gain and phase margins with their crossover frequencies (rad/s).

    ``gain_margin_db`` is ``inf`` when the phase never reaches -180°; ``phase_margin_deg`` is
    ``nan`` when |L| never crosses 1.  ``method`` is "exact" or "asymptotic (thesis's method)".
    """

    gain_margin_db: float
    phase_margin_deg: float
    phase_crossover_rad_s: float
    gain_crossover_rad_s: float
    method: str

    @property
    def warning(self) -> str | None:
        """A line naming negative margins (the closed loop is unstable), or None.

        Returns
        -------
        str or None
            The warning, or None when neither margin is negative.
        """
        negative = [
            f"{name} {value:.3g} {unit}"
            for name, value, unit in (
                ("gain margin", self.gain_margin_db, "dB"),
                ("phase margin", self.phase_margin_deg, "deg"),
            )
            if math.isfinite(value) and value < 0
        ]
        if not negative:
            return None
        return (
            f"negative {self.method} margins ({', '.join(negative)}): the closed loop is "
            "unstable; a step beside them is not a design (lower the gain or lengthen the lag)"
        )

    @property
    def stable(self) -> bool:
        """Both margins positive (minimum-phase loop with one integrator)."""
        return self.gain_margin_db > 0 and self.phase_margin_deg > 0

    derived = ("stable",)


def loop_tf(
    gain: float, k: float, ta_s: float, tb_s: float, t1_s: float = 0.0, t2_s: float = 0.0
) -> control.TransferFunction:
    """L(s) = A (T1 s + 1)/(T2 s + 1) · k/(s(Ta s+1)(Tb s+1)); T1 = T2 = 0: uncompensated."""
    if not gain > 0:
        raise ValueError(f"gain must be > 0, got {gain}")
    return gain * lag_tf(t1_s, t2_s) * plant_tf(k, ta_s, tb_s)


def joint_loop(
    joint: JointData,
    *,
    gain: float | None = None,
    lag: tuple[float, float] | None = None,
    compensated: bool = True,
) -> control.TransferFunction:
    """The joint's loop; ``gain``/``lag`` override the joint's, ``compensated=False`` drops Gc."""
    a = joint.gain if gain is None else gain
    if not a > 0:
        raise ValueError(f"gain must be > 0, got {a}")
    t1, t2 = (joint.t1_s, joint.t2_s) if lag is None else lag
    if not compensated:
        t1 = t2 = 0.0
    return a * lag_tf(t1, t2) * joint.plant()


def _freq(sys: control.TransferFunction, w: np.ndarray) -> np.ndarray:
    num = np.asarray(sys.num[0][0], dtype=float)
    den = np.asarray(sys.den[0][0], dtype=float)
    s = 1j * np.asarray(w, dtype=float)
    return np.polyval(num, s) / np.polyval(den, s)


def _unwrapped_phase_deg(sys: control.TransferFunction, w: np.ndarray) -> np.ndarray:
    return np.degrees(np.unwrap(np.angle(_freq(sys, w))))


def _grid(sys: control.TransferFunction) -> np.ndarray:
    roots = np.concatenate([np.roots(sys.num[0][0]), np.roots(sys.den[0][0])])
    mags = np.abs(roots[np.abs(roots) > 0])
    lo = 1e-3 if mags.size == 0 else min(1e-3, mags.min() / 100)
    hi = 1e4 if mags.size == 0 else max(1e4, mags.max() * 100)
    return np.logspace(math.log10(lo), math.log10(hi), 4000)


def _first_root(f, w: np.ndarray) -> float:
    vals = f(w)
    idx = np.nonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) <= 0)[0]
    if idx.size == 0:
        return float("nan")
    i = int(idx[0])
    if vals[i] == 0:
        return float(w[i])
    return float(brentq(lambda x: float(f(np.array([x]))[0]), w[i], w[i + 1], xtol=1e-12))


def _check_siso(sys: control.TransferFunction) -> None:
    if not isinstance(sys, control.TransferFunction) or sys.ninputs != 1 or sys.noutputs != 1:
        raise ValueError("sys must be a SISO control.TransferFunction")
    if sys.dt not in (0, None):
        raise ValueError("sys must be continuous-time (dt = 0)")


def _phase_fn(sys: control.TransferFunction, grid: np.ndarray):
    ref = _unwrapped_phase_deg(sys, grid)

    def phase(w: np.ndarray) -> np.ndarray:
        p = np.degrees(np.angle(_freq(sys, w)))
        # align with the unwrapped reference at the nearest grid point
        j = np.clip(np.searchsorted(grid, w), 0, grid.size - 1)
        return p + 360.0 * np.round((ref[j] - p) / 360.0)

    return phase


def exact_margins(sys: control.TransferFunction) -> Margins:
    """Exact gain/phase margins and crossovers of a continuous SISO loop."""
    _check_siso(sys)
    grid = _grid(sys)
    phase = _phase_fn(sys, grid)
    wg = _first_root(lambda w: np.log10(np.abs(_freq(sys, w))), grid)
    wp = _first_root(lambda w: phase(w) + 180.0, grid)
    pm = float(180.0 + phase(np.array([wg]))[0]) if math.isfinite(wg) else float("nan")
    if math.isfinite(wp):
        gm = float(-20.0 * math.log10(abs(_freq(sys, np.array([wp]))[0])))
    else:
        gm = float("inf")
    return Margins(gm, pm, wp, wg, "exact")


def _factors(sys: control.TransferFunction) -> tuple[float, int, list[float], list[float]]:
    """Bode form: K, number of integrators, zero corners, pole corners (rad/s)."""
    num = np.trim_zeros(np.asarray(sys.num[0][0], dtype=float), "f")
    den = np.trim_zeros(np.asarray(sys.den[0][0], dtype=float), "f")
    zr, pr = np.roots(num), np.roots(den)
    n_int = int(np.sum(np.abs(pr) < 1e-12)) - int(np.sum(np.abs(zr) < 1e-12))
    zc = [float(abs(z)) for z in zr if abs(z) >= 1e-12]
    pc = [float(abs(p)) for p in pr if abs(p) >= 1e-12]
    # Bode gain: low-frequency behaviour K / s^n_int
    nz = np.trim_zeros(num, "b")
    nd = np.trim_zeros(den, "b")
    k = float(nz[-1] / nd[-1])
    return k, n_int, zc, pc


def asymptotic_magnitude(sys: control.TransferFunction, w: np.ndarray) -> np.ndarray:
    """Straight-line Bode magnitude (absolute, not dB) of ``sys`` at ``w`` rad/s."""
    _check_siso(sys)
    k, n_int, zc, pc = _factors(sys)
    w = np.asarray(w, dtype=float)
    logm = math.log10(abs(k)) - n_int * np.log10(w)
    for c in zc:
        logm = logm + np.maximum(0.0, np.log10(w / c))
    for c in pc:
        logm = logm - np.maximum(0.0, np.log10(w / c))
    return 10.0**logm


def asymptotic_margins(sys: control.TransferFunction) -> Margins:
    """Margins as the thesis read them: straight-line magnitude, exact phase (module doc)."""
    _check_siso(sys)
    grid = _grid(sys)
    phase = _phase_fn(sys, grid)
    wg = _first_root(lambda w: np.log10(asymptotic_magnitude(sys, w)), grid)
    wp = _first_root(lambda w: phase(w) + 180.0, grid)
    pm = float(180.0 + phase(np.array([wg]))[0]) if math.isfinite(wg) else float("nan")
    if math.isfinite(wp):
        gm = float(-20.0 * math.log10(asymptotic_magnitude(sys, np.array([wp]))[0]))
    else:
        gm = float("inf")
    return Margins(gm, pm, wp, wg, "asymptotic (thesis's method)")


def bode_plot(
    sys: control.TransferFunction,
    *,
    ax_mag: Any = None,
    ax_phase: Any = None,
    asymptotes: bool = True,
    label: str | None = None,
) -> tuple[Any, Any]:
    """Bode plot of a loop with its straight-line asymptote and margin markers; returns axes."""
    import matplotlib.pyplot as plt

    if ax_mag is None or ax_phase is None:
        _, (ax_mag, ax_phase) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    grid = _grid(sys)
    w = grid[(grid > 1e-2) & (grid < 1e3)]
    mag_db = 20 * np.log10(np.abs(_freq(sys, w)))
    ph = _unwrapped_phase_deg(sys, w)
    ax_mag.semilogx(w, mag_db, label=label or "exact")
    if asymptotes:
        ax_mag.semilogx(
            w, 20 * np.log10(asymptotic_magnitude(sys, w)), "--", label="asymptote (thesis)"
        )
    ax_phase.semilogx(w, ph)
    ax_mag.axhline(0, color="k", lw=0.5)
    ax_phase.axhline(-180, color="k", lw=0.5)
    m = exact_margins(sys)
    _annotate_margins(sys, m, ax_mag, ax_phase)
    ax_mag.set_ylabel("|L| (dB)")
    ax_phase.set_ylabel("arg L (°)")
    ax_phase.set_xlabel("ω (rad/s)")
    ax_mag.legend(loc="lower left", fontsize="small")
    return ax_mag, ax_phase


def _annotate_margins(sys, m: Margins, ax_mag: Any, ax_phase: Any) -> None:
    """The exact margins drawn where they are read: a bar at each crossover, its value."""
    wc, wp = m.gain_crossover_rad_s, m.phase_crossover_rad_s
    if math.isfinite(wc):
        ph_c = float(_unwrapped_phase_deg(sys, np.array([wc]))[0])
        text = f"PM {m.phase_margin_deg:.1f}°\nat {wc:.3g} rad/s"
        _mark_crossover((ax_mag, ax_phase), ax_phase, wc, (-180.0, ph_c), text, "tab:green", -1)
    if math.isfinite(wp):
        mag_p = float(20 * np.log10(np.abs(_freq(sys, np.array([wp])))[0]))
        text = f"GM {m.gain_margin_db:.1f} dB\nat {wp:.3g} rad/s"
        _mark_crossover((ax_mag, ax_phase), ax_mag, wp, (mag_p, 0.0), text, "tab:red", 1)


def _mark_crossover(axes, ax, w: float, span: tuple[float, float], text: str, colour, side):
    """A dotted line at ``w`` (rad/s) on ``axes``, a bar over ``span`` on ``ax`` and its
    value beside it (``side`` +1: to the right, -1: to the left)."""
    for a in axes:
        a.axvline(w, color=colour, lw=0.6, ls=":")
    ax.plot([w, w], list(span), color=colour, lw=2.5)
    ax.annotate(
        text,
        (w, (span[0] + span[1]) / 2.0),
        xytext=(8 * side, 0),
        textcoords="offset points",
        ha="left" if side > 0 else "right",
        va="center",
        fontsize="small",
        color=colour,
        bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "0.7", "alpha": 0.9},
    )


def settling_time_s(t: Any, c: Any, final: float | None = None, band: float = 0.02) -> float:
    """Time after which ``c`` stays within ±``band`` of ``final`` (its last value if None).

    The band is relative to the step's size ``|final - c[0]|`` (the ±2 % criterion).
    ``nan`` when the response never enters the band or the step has no size; 0 when it
    starts inside it and stays there.
    """
    t = np.asarray(t, dtype=float)
    c = np.asarray(c, dtype=float)
    if t.shape != c.shape or t.size < 2:
        raise ValueError(
            f"t and c must be equal 1-D arrays of >= 2 samples, got {t.shape}, {c.shape}"
        )
    if not 0.0 < band < 1.0:
        raise ValueError(f"band must be in (0, 1), got {band}")
    final = float(c[-1]) if final is None else float(final)
    size = abs(final - c[0])
    if not size > 0.0:
        return math.nan
    outside = np.flatnonzero(np.abs(c - final) > band * size)
    if outside.size == 0:
        return float(t[0])
    last = outside[-1]
    if last == c.size - 1:
        return math.nan
    # linear interpolation of the last entry into the band
    lim = band * size
    e0, e1 = abs(c[last] - final), abs(c[last + 1] - final)
    frac = (e0 - lim) / (e0 - e1) if e0 != e1 else 1.0
    return float(t[last] + frac * (t[last + 1] - t[last]))


def step_plot(responses: dict[str, Any], *, ax: Any = None, kb_v_per_deg: float | None = None):
    """Plot step responses: ``{label: StepResponse or (t, c)}``; degrees if ``kb_v_per_deg``."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3.5))
    scale = 1.0 / kb_v_per_deg if kb_v_per_deg else 1.0
    for label, resp in responses.items():
        t, c = (resp.t, resp.c) if hasattr(resp, "t") else resp
        ax.plot(t, np.asarray(c) * scale, label=label)
        if hasattr(resp, "r"):
            ax.plot(resp.t, resp.r * scale, "k:", lw=0.7)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("c (deg)" if kb_v_per_deg else "c (V)")
    ax.legend(fontsize="small")
    return ax

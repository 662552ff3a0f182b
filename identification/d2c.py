"""Discrete-to-continuous conversion under a zero-order hold (thesis §4.6, Appendix C).

Given ``G(z)`` that is the ZOH sampling (eq. 4.3-1) of some ``G(s)``, recover ``G(s)``:

* :func:`d2c` — any order: realise ``G(z)`` as (Ad, Bd, Cd, Dd) and take the principal
  matrix logarithm ``log [[Ad, Bd], [0, I]] = T·[[A, B], [0, 0]]``; then ``C = Cd``,
  ``D = Dd``. A real pre-image exists only when no eigenvalue of Ad is zero or on the
  negative real axis; otherwise :class:`ValueError`.
* :func:`appendix_c` — the four closed forms of Appendix C for a third-order
  ``G(z) = (B1 z⁻¹ + B2 z⁻² + B3 z⁻³)/(1 − A1 z⁻¹ − A2 z⁻² − A3 z⁻³)`` (C-1), with the
  corrections of docs/thesis-errata.md#appendix-c: numerators are ``b2 s² + b1 s + b0``
  (C-4, C-8, C-13, C-17), the factors are ``(s + a_i)`` with ``a_i = −ln(c_i)/T``, case 1's
  ``b2`` has the opposite sign, case 2's ``b2 = F1/T − a2F2 − a3F3``, case 3's
  ``F3 = (B3 + C2C3F0 + C2F1)/C3`` and its quadratic factor is ``z² − C1z + C2``
  (C-10/C-11 printed ``− C2 z⁻²`` and ``+ C3``). Case 4 is as printed.

Both take ``integrator=True`` to treat the real pole nearest ``z = 1`` as exactly 1 (an
exact integrator), keeping the numerator unchanged, as the thesis did when it applied
case 2 (C-7, C-9) to poles at 0.99995, 0.99986 and 0.99907 (§4.7). The result then has
an exact pole at ``s = 0`` and :func:`thesis_form` gives eq. 5.1-1,
``k(b2 s² + b1 s + 1)/(s(T3 s + 1)(T4 s + 1))``, with ``T3 ≤ T4`` (the thesis's order in
4.7-5a..c). The gain is ``k = F1/T``: the thesis's printed k equal ``F1`` without the
``1/T`` (docs/thesis-errata.md#identified-k-1-over-t); this module keeps the ZOH-correct value.

:func:`eq_4_3_4` is the thesis's forward map (eqs 4.3-4, 4.3-5) from
``K/(s(s² + a s + b))`` (eq. 4.2-1, complex poles) to the ideal discrete parameters,
with the correction ``D = K(a² − b − aσ)/(b² w)``: the printed
``D = K(a − b − σ)/(b² w)`` does not reproduce an exact ZOH discretisation, the
corrected one does to ~1e-15 (tested against ``control.sample_system``).

Each conversion is computed on coefficient arrays (:func:`zoh_inverse`,
:func:`appendix_c_coefficients`, :func:`thesis_form_of`); :func:`d2c`, :func:`appendix_c`
and :func:`thesis_form` are the same arithmetic on ``control.TransferFunction`` s in and
out, python-control imported where one is made or read
(docs/decisions.md#control-where-a-model-leaves).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from records import Record

if TYPE_CHECKING:
    import control

__all__ = [
    "ThesisForm",
    "check_integrator_pole",
    "d2c",
    "zoh_inverse",
    "continuous_tf",
    "appendix_c",
    "appendix_c_coefficients",
    "appendix_c_case1",
    "appendix_c_case2",
    "appendix_c_case3",
    "appendix_c_case4",
    "thesis_form",
    "thesis_form_of",
    "snap_integrator",
    "eq_4_3_4",
]

_REAL_TOL = 1e-9  # imaginary part below which a pole counts as real (relative to |z|)


@dataclass(frozen=True)
class ThesisForm(Record):
    """Eq. 5.1-1: ``k(b2 s² + b1 s + 1)/(s(T3 s + 1)(T4 s + 1))``.

    With a complex pole pair, ``T3``/``T4`` are ``None`` and the denominator is
    ``s(s²/wn² + 2ζ s/wn + 1)``.
    """

    k: float
    b2: float
    b1: float
    T3: float | None
    T4: float | None
    wn: float | None = None
    zeta: float | None = None

    def __str__(self) -> str:
        num = f"{self.k:.5g}*({self.b2:.4g} s^2 {self.b1:+.4g} s + 1)"
        if self.T3 is not None:
            return f"{num} / (s ({self.T3:.5g} s + 1)({self.T4:.5g} s + 1))"
        return f"{num} / (s (s^2/{self.wn:.5g}^2 + 2*{self.zeta:.4g} s/{self.wn:.5g} + 1))"


def continuous_tf(num: np.ndarray, den: np.ndarray) -> control.TransferFunction:
    """The continuous transfer function of a conversion's coefficients, as :func:`d2c` and
    :func:`appendix_c` return it (python-control imported here, where one is made).

    Parameters
    ----------
    num, den
        Numerator and denominator in descending powers of s (s in 1/s).

    Returns
    -------
    control.TransferFunction
        ``control.tf(num, den)``.
    """
    import control

    return control.tf(num, den)


def _coeffs(g: control.TransferFunction) -> tuple[np.ndarray, np.ndarray, float]:
    """A discrete SISO transfer function's :func:`_normalised` coefficients and dt."""
    import control

    if not isinstance(g, control.TransferFunction):
        raise ValueError("the model must be a control.TransferFunction")
    if g.ninputs != 1 or g.noutputs != 1:
        raise ValueError("the model must be single-input single-output")
    return _normalised(g.num[0][0], g.den[0][0], g.dt)


def _normalised(num, den, dt) -> tuple[np.ndarray, np.ndarray, float]:
    """Discrete coefficients (highest power first) checked, leading zeros trimmed and
    scaled to a monic denominator, and the sampling time (s)."""
    if dt is None or dt is True or dt is False or not float(dt) > 0:
        raise ValueError(f"the model must be discrete with a sampling time dt > 0, got {dt!r}")
    num = np.atleast_1d(np.asarray(num, dtype=float))
    den = np.atleast_1d(np.asarray(den, dtype=float))
    num = np.trim_zeros(num, "f") if np.any(num) else np.zeros(1)
    den = np.trim_zeros(den, "f")
    if den.size == 0:
        raise ValueError("the denominator is zero")
    if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
        raise ValueError("the model's coefficients must be finite")
    if num.size > den.size:
        raise ValueError("the discrete model must be proper (numerator degree <= denominator's)")
    scale = den[0]
    return num / scale, den / scale, float(dt)


def snap_integrator(den: np.ndarray) -> np.ndarray:
    """Replace the real pole nearest z = 1 by exactly 1 (monic ``den`` in, monic out)."""
    poles = np.roots(den)
    if poles.size == 0:
        raise ValueError("integrator=True needs a model with at least one pole")
    i = int(np.argmin(np.abs(poles - 1.0)))
    if abs(poles[i].imag) > _REAL_TOL * max(1.0, abs(poles[i])):
        raise ValueError(f"integrator=True: the pole nearest z = 1 ({poles[i]:.6g}) is not real")
    rest = np.delete(poles, i)
    return np.real(np.poly(np.concatenate([[1.0], rest])))


def _check_pre_image(poles: np.ndarray) -> None:
    for p in poles:
        if abs(p) < 1e-12:
            raise ValueError(
                "no real ZOH pre-image: a pole at z = 0 (a pure delay) has no logarithm"
            )
        if abs(p.imag) <= _REAL_TOL * abs(p) and p.real < 0:
            raise ValueError(
                f"no real ZOH pre-image: pole {p.real:.6g} lies on the negative real axis"
            )


def d2c(g: control.TransferFunction, *, integrator: bool = False) -> control.TransferFunction:
    """ZOH inverse of a discrete SISO transfer function of any order (matrix logarithm).

    Parameters
    ----------
    g
        Discrete model with ``dt > 0``.
    integrator
        Treat the real pole nearest z = 1 as exactly 1 (the result then has ``s = 0``).

    Returns
    -------
    control.TransferFunction
        Continuous model (``dt = 0``), numerator and denominator highest power first.
    """
    return continuous_tf(*_zoh_inverse(*_coeffs(g), integrator))


def zoh_inverse(
    num: np.ndarray, den: np.ndarray, dt: float, *, integrator: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`d2c` on coefficients: the continuous model's numerator and denominator.

    Parameters
    ----------
    num, den
        The discrete model's coefficients, highest power of z first (an ARX model's
        ``filter_coefficients()``: the same arrays in powers of z⁻¹).
    dt
        Sampling time, s (> 0).
    integrator
        As :func:`d2c`.

    Returns
    -------
    tuple of numpy.ndarray
        Numerator and denominator in descending powers of s (s in 1/s): the coefficients
        of the transfer function :func:`d2c` returns for ``control.tf(num, den, dt)``.
    """
    return _zoh_inverse(*_normalised(num, den, dt), integrator)


def _zoh_inverse(
    num: np.ndarray, den: np.ndarray, dt: float, integrator: bool
) -> tuple[np.ndarray, np.ndarray]:
    """The matrix-logarithm pre-image of :func:`_normalised` coefficients."""
    if integrator:
        den = snap_integrator(den)
    n = den.size - 1
    if n == 0:
        return num / den[0], np.array([1.0])
    _check_pre_image(np.roots(den))
    num_full = np.concatenate([np.zeros(n + 1 - num.size), num])
    d_term = num_full[0]
    # Controllable canonical form: G(z) = Dd + Cd (zI − Ad)⁻¹ Bd.
    ad = np.zeros((n, n))
    ad[0, :] = -den[1:]
    ad[1:, :-1] = np.eye(n - 1)
    bd = np.zeros((n, 1))
    bd[0, 0] = 1.0
    cd = (num_full[1:] - d_term * den[1:]).reshape(1, n)
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n] = ad
    aug[:n, n:] = bd
    aug[n, n] = 1.0
    # Balance first (aug = T·bal·T⁻¹) so the logarithm of a companion matrix stays accurate.
    balanced, tmat = scipy.linalg.matrix_balance(aug)
    log_bal = scipy.linalg.logm(balanced)
    if np.iscomplexobj(log_bal):
        if np.max(np.abs(log_bal.imag)) > 1e-9 * max(1.0, np.max(np.abs(log_bal.real))):
            raise ValueError("no real ZOH pre-image: the matrix logarithm is complex")
        log_bal = log_bal.real
    log_aug = tmat @ log_bal @ np.linalg.inv(tmat)
    a = log_aug[:n, :n] / dt
    b = log_aug[:n, n:] / dt
    den_c = np.real(np.poly(a))
    num_c = np.real(np.poly(a - b @ cd)) + (d_term - 1.0) * den_c
    if integrator:
        den_c[-1] = 0.0
    num_c[0] = d_term  # exact: the leading coefficients of the two monic polys cancel
    return _trim(_trim_negligible(num_c, np.pi / dt)), _trim(den_c)


def _trim(num: np.ndarray) -> np.ndarray:
    out = np.trim_zeros(num, "f")
    return out if out.size else np.zeros(1)


def _trim_negligible(num: np.ndarray, omega: float, rel: float = 1e-10) -> np.ndarray:
    """Drop leading numerator terms whose size at the Nyquist frequency is below ``rel``.

    The logarithm leaves round-off (~1e-14) where an exact pre-image has a zero leading
    coefficient; a term ``c_k s^k`` with ``|c_k| ω^k < rel · max_j |c_j| ω^j`` (ω = π/T)
    changes the response below Nyquist by less than ``rel`` and is removed.
    """
    num = _trim(np.asarray(num, dtype=float))
    powers = np.arange(num.size - 1, -1, -1)
    size = np.abs(num) * omega**powers
    top = size.max()
    if top == 0.0:
        return np.zeros(1)
    start = 0
    while start < num.size - 1 and size[start] < rel * top:
        start += 1
    return num[start:]


def _third_order(
    num: np.ndarray, den: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray, float]:
    """C-1's B1, B2, B3, the monic denominator and dt of :func:`_normalised` coefficients."""
    if den.size != 4:
        raise ValueError(f"Appendix C needs a third-order denominator, got order {den.size - 1}")
    num = np.concatenate([np.zeros(4 - num.size), num])
    if num[0] != 0.0:
        raise ValueError("Appendix C needs B0 = 0 (a strictly proper G(z), eq. 4.3-4)")
    return num[1:], den, dt


def _result(b2: float, b1: float, b0: float, den: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A case's ``b2 s² + b1 s + b0`` (leading zeros trimmed) and its denominator."""
    return _trim(np.array([b2, b1, b0], dtype=float)), den


def appendix_c_case1(
    b: np.ndarray, c1: float, c2: float, c3: float, dt: float
) -> control.TransferFunction:
    """Case 1 (C-2..C-5): three distinct real poles, none at 1."""
    return continuous_tf(*_case1(b, c1, c2, c3, dt))


def _case1(b, c1: float, c2: float, c3: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`appendix_c_case1`'s numerator and denominator."""
    b1_, b2_, b3_ = b
    cs = (c1, c2, c3)
    f0 = (b1_ + b2_ + b3_) / ((1 - c1) * (1 - c2) * (1 - c3))
    fs = []
    for i, ci in enumerate(cs):
        others = [cs[j] for j in range(3) if j != i]
        fs.append((b1_ * ci**2 + b2_ * ci + b3_) / ((ci - 1) * (ci - others[0]) * (ci - others[1])))
    f1, f2, f3 = fs
    a1, a2, a3 = (-np.log(c) / dt for c in cs)
    n0 = a1 * a2 * a3 * f0
    n1 = (a1 * a2 + a2 * a3 + a3 * a1) * f0 + a2 * a3 * f1 + a1 * a3 * f2 + a1 * a2 * f3
    n2 = (a1 + a2 + a3) * f0 + (a2 + a3) * f1 + (a1 + a3) * f2 + (a1 + a2) * f3
    return _result(n2, n1, n0, np.poly([-a1, -a2, -a3]))


def appendix_c_case2(b: np.ndarray, c2: float, c3: float, dt: float) -> control.TransferFunction:
    """Case 2 (C-6..C-9): one pole at 1 (an integrator) and two real poles."""
    return continuous_tf(*_case2(b, c2, c3, dt))


def _case2(b, c2: float, c3: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`appendix_c_case2`'s numerator and denominator."""
    b1_, b2_, b3_ = b
    f1 = (b1_ + b2_ + b3_) / ((1 - c2) * (1 - c3))
    f2 = (b1_ * c2**2 + b2_ * c2 + b3_) / ((c2 - 1) ** 2 * (c2 - c3))
    f3 = (b1_ * c3**2 + b2_ * c3 + b3_) / ((c3 - 1) ** 2 * (c3 - c2))
    a2 = -np.log(c2) / dt
    a3 = -np.log(c3) / dt
    n0 = a2 * a3 * f1 / dt
    n1 = (a2 + a3) * f1 / dt - a2 * a3 * f2 - a2 * a3 * f3
    n2 = f1 / dt - a2 * f2 - a3 * f3
    den = np.array([1.0, a2 + a3, a2 * a3, 0.0])
    return _result(n2, n1, n0, den)


def _pair(c1q: float, c2q: float, dt: float) -> tuple[float, float]:
    a = -np.log(c2q) / (2 * dt)
    w = np.arccos(c1q / (2 * np.sqrt(c2q))) / dt
    return a, w


def appendix_c_case3(
    b: np.ndarray, c1q: float, c2q: float, c3: float, dt: float
) -> control.TransferFunction:
    """Case 3 (C-10..C-14): a complex pair (factor z² − C1 z + C2) and a real pole C3 ≠ 1."""
    return continuous_tf(*_case3(b, c1q, c2q, c3, dt))


def _case3(b, c1q: float, c2q: float, c3: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`appendix_c_case3`'s numerator and denominator."""
    b1_, b2_, b3_ = b
    f0 = (b1_ + b2_ + b3_) / ((1 - c3) * (1 - c1q + c2q))
    f1 = (b1_ * c3**2 + b2_ * c3 + b3_) / ((c3 - 1) * (c3**2 - c1q * c3 + c2q))
    f2 = -f0 - f1
    f3 = (b3_ + c2q * c3 * f0 + c2q * f1) / c3
    a3 = -np.log(c3) / dt
    a, w = _pair(c1q, c2q, dt)
    kk = (f3 + f2 * np.exp(-a * dt) * np.cos(w * dt)) / (np.exp(-a * dt) * np.sin(w * dt))
    q = a * a + w * w
    n0 = a3 * q * f0
    n1 = (q + 2 * a * a3) * f0 + q * f1 + a * a3 * f2 + a3 * w * kk
    n2 = (2 * a + a3) * f0 + 2 * a * f1 + (a + a3) * f2 + w * kk
    den = np.polymul([1.0, a3], [1.0, 2 * a, q])
    return _result(n2, n1, n0, den)


def appendix_c_case4(b: np.ndarray, c1q: float, c2q: float, dt: float) -> control.TransferFunction:
    """Case 4 (C-15..C-18): a complex pair and a pole at 1 (as printed)."""
    return continuous_tf(*_case4(b, c1q, c2q, dt))


def _case4(b, c1q: float, c2q: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`appendix_c_case4`'s numerator and denominator."""
    b1_, b2_, b3_ = b
    d = 1 - c1q + c2q
    f1 = (b1_ + b2_ + b3_) / d
    f2 = (b1_ * (c1q - 2 * c2q) + b2_ * (1 - c2q) + b3_ * (2 - c1q)) / d**2
    f3 = (b1_ * (c2q - 1) * c2q + b2_ * (c1q - 2) * c2q + b3_ * (1 + c1q**2 - 2 * c1q - c2q)) / d**2
    a, w = _pair(c1q, c2q, dt)
    kk = (f3 + f2 * np.exp(-a * dt) * np.cos(w * dt)) / (np.exp(-a * dt) * np.sin(w * dt))
    q = a * a + w * w
    n0 = q * f1 / dt
    n1 = 2 * a * f1 / dt - q * f2
    n2 = f1 / dt - a * f2 + w * kk
    den = np.array([1.0, 2 * a, q, 0.0])
    return _result(n2, n1, n0, den)


def appendix_c(
    g: control.TransferFunction, *, integrator: bool = False
) -> control.TransferFunction:
    """Dispatch a third-order ``G(z)`` (C-1) to the Appendix C case its poles call for.

    Case 2 or 4 is used when a pole is exactly 1 or ``integrator=True`` (the real pole
    nearest 1 taken as 1); case 1 or 3 otherwise. Poles on the negative real axis or at 0,
    and repeated real poles (which none of the four cases covers), raise ValueError.
    """
    return continuous_tf(*_appendix_c(*_third_order(*_coeffs(g)), integrator))


def appendix_c_coefficients(
    num: np.ndarray, den: np.ndarray, dt: float, *, integrator: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`appendix_c` on coefficients, as :func:`zoh_inverse` is :func:`d2c` on them.

    Parameters
    ----------
    num, den, dt, integrator
        As :func:`zoh_inverse` (s), for a third-order ``den``.

    Returns
    -------
    tuple of numpy.ndarray
        :func:`appendix_c`'s numerator and denominator, descending powers of s (s in 1/s).
    """
    return _appendix_c(*_third_order(*_normalised(num, den, dt)), integrator)


def _appendix_c(
    b: np.ndarray, den: np.ndarray, dt: float, integrator: bool
) -> tuple[np.ndarray, np.ndarray]:
    """The case of C-1's ``b`` over ``den`` its poles call for (:func:`appendix_c`)."""
    if integrator:
        den = snap_integrator(den)
    poles = np.roots(den)
    _check_pre_image(poles)
    real = np.abs(poles.imag) <= _REAL_TOL * np.abs(poles)
    if np.all(real):
        c = np.sort(poles.real)[::-1]
        unit = np.isclose(c, 1.0, rtol=0.0, atol=1e-12)
        if np.any(unit):
            rest = c[~unit]
            if rest.size != 2 or np.isclose(rest[0], rest[1], rtol=1e-9):
                raise ValueError("Appendix C needs distinct poles (repeated poles found)")
            return _case2(b, rest[0], rest[1], dt)
        if len(set(np.round(c, 12))) < 3:
            raise ValueError("Appendix C needs distinct poles (repeated poles found)")
        return _case1(b, *c, dt)
    pair = poles[~real]
    c3 = float(poles[real][0].real)
    c1q = float(2 * pair[0].real)
    c2q = float(abs(pair[0]) ** 2)
    if np.isclose(c3, 1.0, rtol=0.0, atol=1e-12):
        return _case4(b, c1q, c2q, dt)
    return _case3(b, c1q, c2q, c3, dt)


def thesis_form(g: control.TransferFunction, *, zero_tol: float = 1e-9) -> ThesisForm:
    """Eq. 5.1-1 for a continuous third-order model with one pole at ``s = 0``.

    Raises ValueError if the model is not third order with exactly one integrator
    (a denominator constant term below ``zero_tol`` times its largest coefficient).
    """
    import control

    if not isinstance(g, control.TransferFunction) or not control.isctime(g, strict=True):
        raise ValueError("thesis_form needs a continuous control.TransferFunction")
    return thesis_form_of(g.num[0][0], g.den[0][0], zero_tol=zero_tol)


def thesis_form_of(num: np.ndarray, den: np.ndarray, *, zero_tol: float = 1e-9) -> ThesisForm:
    """:func:`thesis_form` on coefficients (those :func:`zoh_inverse` returns).

    Parameters
    ----------
    num, den
        A continuous model's numerator and denominator, descending powers of s (s in 1/s).
    zero_tol
        As :func:`thesis_form`.

    Returns
    -------
    ThesisForm
        Eq. 5.1-1's k (output per input per second), b2 (s²), b1 (s), T3, T4 (s) or wn
        (rad/s) and ζ.
    """
    num = np.trim_zeros(np.asarray(num, dtype=float), "f")
    den = np.trim_zeros(np.asarray(den, dtype=float), "f")
    if den.size != 4 or num.size > 3 or num.size == 0:
        raise ValueError(
            "thesis_form needs a third-order denominator and a numerator of degree <= 2"
        )
    num = num / den[0]
    den = den / den[0]
    if abs(den[3]) > zero_tol * np.max(np.abs(den)):
        raise ValueError("thesis_form needs an integrator (a pole at s = 0)")
    num3 = np.concatenate([np.zeros(3 - num.size), num])
    if num3[2] == 0 or den[2] == 0:
        raise ValueError("thesis_form needs non-zero velocity constant and non-zero poles")
    k = num3[2] / den[2]
    b2 = num3[0] / num3[2]
    b1 = num3[1] / num3[2]
    # s² + d1 s + d2 = d2 (T3 s + 1)(T4 s + 1)
    d1, d2 = den[1], den[2]
    roots = np.roots([1.0, d1, d2])
    if np.all(np.abs(roots.imag) <= _REAL_TOL * np.abs(roots)):
        t = np.sort(-1.0 / roots.real)
        return ThesisForm(k=float(k), b2=float(b2), b1=float(b1), T3=float(t[0]), T4=float(t[1]))
    wn = float(np.sqrt(d2))
    return ThesisForm(
        k=float(k), b2=float(b2), b1=float(b1), T3=None, T4=None, wn=wn, zeta=float(d1 / (2 * wn))
    )


def eq_4_3_4(
    k: float, a: float, b: float, dt: float, *, printed_d: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Eqs 4.3-4/4.3-5: ``(B*, A*)`` of the ZOH-sampled ``K/(s(s² + a s + b))``.

    Returns ``B = [B1, B2, B3]`` and ``A = [A1, A2, A3]`` in eq. 4.3-3's convention
    (denominator ``1 − A1 z⁻¹ − A2 z⁻² − A3 z⁻³``). Needs complex poles, ``b > a²/4``.
    ``printed_d=True`` uses the thesis's printed D (wrong, kept to show it).
    """
    sigma = a / 2.0
    if not (dt > 0 and b > sigma**2):
        raise ValueError(f"eq. 4.3-4 needs dt > 0 and b > a²/4 (complex poles), got {a}, {b}")
    w = np.sqrt(b - sigma**2)
    alpha = np.exp(-sigma * dt) * np.cos(w * dt)
    beta = np.exp(-2 * sigma * dt)
    eps = np.exp(-sigma * dt) * np.sin(w * dt)
    if printed_d:
        d = k * (a - b - sigma) / (b**2 * w)
    else:
        d = k * (a * a - b - a * sigma) / (b**2 * w)
    b1 = -k * a * (1 - alpha) / b**2 + k * dt / b + d * eps
    b2 = -k * a * (beta - 1) / b**2 - 2 * alpha * k * dt / b - 2 * d * eps
    b3 = -k * a * (alpha - beta) / b**2 + beta * k * dt / b + d * eps
    return np.array([b1, b2, b3]), np.array([2 * alpha + 1, -(2 * alpha + beta), beta])


def check_integrator_pole(den, tol: float) -> complex:
    """The pole nearest z = 1 of ``den``, or ValueError if it is not real or not within ``tol``."""
    if not 0.0 < tol < 1.0:
        raise ValueError(f"--integrator-tol must be in (0, 1), got {tol}")
    poles = np.roots(np.asarray(den, dtype=float))
    if poles.size == 0:
        raise ValueError("--integrator needs a model with at least one pole")
    p = poles[int(np.argmin(np.abs(poles - 1.0)))]
    if abs(p.imag) > 1e-9 * max(1.0, abs(p)):
        raise ValueError(f"--integrator: the pole nearest z = 1 ({p:.6g}) is not real")
    if abs(p.real - 1.0) > tol:
        raise ValueError(
            f"--integrator: the real pole nearest z = 1 is z = {p.real:.6g}, "
            f"|z - 1| = {abs(p.real - 1.0):.3g} > {tol:g} (--integrator-tol); it is not an "
            "integrator, convert without --integrator"
        )
    return complex(p)

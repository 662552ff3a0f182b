"""Discrete-to-continuous conversion beside the thesis's ZOH (§4.6, §5.6): Tustin, matched,
and the ZOH of higher order where no real ZOH pre-image of the model's own order exists.

The thesis converts its identified pulse transfer functions under a zero-order hold
(§4.6, Appendix C) and its designed compensators with the bilinear transformation (§5.6).
A discrete model with a pole on the negative real axis, as eq. 5.6-1 has, has no real
ZOH pre-image of its own order (:func:`identification.d2c.d2c` refuses it). This module
gives the three answers a control toolbox gives, each the exact inverse of the
corresponding forward conversion of python-control's ``sample_system``:

* :func:`d2c_zoh` — the ZOH pre-image, with the model order raised by one for each
  simple pole ``λ < 0``: that mode is doubled into a block ``λ·I₂``, whose real logarithm
  ``ln|λ|·I₂ + π·[[0, −1], [1, 0]]`` is a complex pole pair ``(ln|λ| ± iπ)/T`` on the
  Nyquist line. The added mode is neither controllable nor observable in discrete time,
  so the ZOH sampling of the result is the model again after one pole-zero cancellation
  at ``z = λ``. This is what MATLAB's ``d2c`` does ("The model order was increased to
  handle real negative poles", the Control System Toolbox's d2c documentation);
  see docs/decisions.md#d2c-methods.
* :func:`d2c_tustin` — the bilinear map ``z = (1 + sT/2)/(1 − sT/2)`` substituted into
  G(z); no pre-image exists only for a pole at ``z = −1``.
* :func:`d2c_matched` — poles and zeros mapped by ``s = ln(z)/T``, the gain matched at DC
  as python-control's matched discretisation does; refused for a pole or zero at
  ``z ≤ 0`` on the real axis (no real logarithm) and for a pole at ``z = 1`` (no finite
  DC gain to match).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg
from numpy.polynomial import polynomial as P

from identification import d2c as zoh
from records import Record

__all__ = [
    "METHODS",
    "Conversion",
    "MethodResult",
    "conversion",
    "convert",
    "d2c_matched",
    "d2c_tustin",
    "d2c_zoh",
]

#: The conversion methods, in the order the command lists them.
METHODS: tuple[str, ...] = ("zoh", "tustin", "matched")

_REAL_TOL = 1e-9  # |Im z| / |z| below which a pole counts as real


@dataclass(frozen=True)
class MethodResult(Record):
    """A continuous model from one method: G(s) and how many poles the method added."""

    method: str
    num: list[float]
    den: list[float]
    added_order: int


def _negative_real(poles: np.ndarray) -> np.ndarray:
    """Which of ``poles`` lie on the negative real axis."""
    return (np.abs(poles.imag) <= _REAL_TOL * np.abs(poles)) & (poles.real < 0)


def _split_negative(ad: np.ndarray) -> tuple[np.ndarray, int]:
    """A real similarity ``Q`` with ``Q⁻¹·ad·Q = diag(A₁, A₂)``, the negative real
    eigenvalues in ``A₂``, and the size of ``A₁`` (ordered real Schur, then Sylvester)."""
    n = ad.shape[0]
    t, z, sdim = scipy.linalg.schur(
        ad, output="real", sort=lambda re, im: not (abs(im) <= _REAL_TOL * abs(re) and re < 0)
    )
    x = scipy.linalg.solve_sylvester(t[:sdim, :sdim], -t[sdim:, sdim:], -t[:sdim, sdim:])
    s = np.eye(n)
    s[:sdim, sdim:] = x
    return z @ s, sdim


def _negative_modes(a2: np.ndarray, b2: np.ndarray, c2: np.ndarray):
    """Each negative real eigenvalue of ``a2`` with its input and output weights."""
    lam, v = np.linalg.eig(a2)
    if np.iscomplexobj(lam):
        lam, v = lam.real, v.real
    if np.unique(np.round(lam, 12)).size < lam.size:
        raise ValueError("no ZOH pre-image: a repeated pole on the negative real axis")
    w = np.linalg.inv(v)
    return [(lam[i], float(w[i] @ b2[:, 0]), float(c2[0] @ v[:, i])) for i in range(lam.size)]


def _doubled_mode(lam: float, b: float, c: float, dt: float) -> control.StateSpace:
    """The continuous pre-image of ``c·b/(z − λ)``, λ < 0, as a complex pair (order 2)."""
    log_block = np.log(-lam) * np.eye(2) + np.pi * np.array([[0.0, -1.0], [1.0, 0.0]])
    b_aug = np.array([[b], [0.0]])
    a = log_block / dt
    b_c = log_block @ b_aug / ((lam - 1.0) * dt)
    return control.ss(a, b_c, np.array([[c, 0.0]]), 0.0)


def d2c_zoh(
    g: control.TransferFunction, *, integrator: bool = False
) -> tuple[control.TransferFunction, int]:
    """The ZOH pre-image of ``g``, with one added pole per simple negative real pole.

    Parameters
    ----------
    g
        Discrete SISO model (``dt > 0``), no pole at ``z = 0``.
    integrator
        Treat the real pole nearest z = 1 as exactly 1 (:func:`identification.d2c.d2c`).

    Returns
    -------
    tuple[control.TransferFunction, int]
        The continuous model (order of ``g`` plus the added poles) and the number of
        poles added (0 when ``g`` has a real pre-image of its own order).
    """
    num, den, dt = zoh._coeffs(g)
    if integrator:
        den = zoh.snap_integrator(den)
    poles = np.roots(den)
    if not np.any(_negative_real(poles)):
        return zoh.d2c(g, integrator=integrator), 0
    if np.any(np.abs(poles) < 1e-12):
        raise ValueError("no ZOH pre-image: a pole at z = 0 (a pure delay) has no logarithm")
    sys_d = control.ss(control.tf(num, den, dt))
    q, n1 = _split_negative(sys_d.A)
    q_inv = np.linalg.inv(q)
    a, b, c = q_inv @ sys_d.A @ q, q_inv @ sys_d.B, sys_d.C @ q
    parts = []
    if n1:
        rest = control.ss(a[:n1, :n1], b[:n1], c[:, :n1], sys_d.D, dt)
        parts.append(control.ss(zoh.d2c(control.tf(rest))))
    else:
        parts.append(control.ss([], [], [], sys_d.D))
    for lam, b_i, c_i in _negative_modes(a[n1:, n1:], b[n1:], c[:, n1:]):
        parts.append(_doubled_mode(lam, b_i, c_i, dt))
    total = parts[0]
    for part in parts[1:]:
        total = control.parallel(total, part)
    return control.tf(total), len(parts) - 1


def _bilinear_powers(n: int, dt: float) -> np.ndarray:
    """Row ``i``: ``z**(n − i)·(1 − sT/2)**n`` with ``z = (1 + sT/2)/(1 − sT/2)``, as a
    polynomial in s (descending powers, length ``n + 1``)."""
    rows = np.zeros((n + 1, n + 1))
    for i in range(n + 1):
        power = n - i
        ascending = P.polymul(P.polypow([1.0, dt / 2.0], power), P.polypow([1.0, -dt / 2.0], i))
        rows[i, n + 1 - ascending.size :] = ascending[::-1]
    return rows


def d2c_tustin(g: control.TransferFunction) -> control.TransferFunction:
    """The bilinear (Tustin) pre-image of ``g``: ``z = (1 + sT/2)/(1 − sT/2)`` substituted.

    Parameters
    ----------
    g
        Discrete SISO model (``dt > 0``), no pole at ``z = −1``.

    Returns
    -------
    control.TransferFunction
        The continuous model of the same order.
    """
    num, den, dt = zoh._coeffs(g)
    if np.any(np.abs(np.roots(den) + 1.0) < 1e-12):
        raise ValueError("no Tustin pre-image: a pole at z = -1 maps to s = infinity")
    n = den.size - 1
    terms = _bilinear_powers(n, dt)
    num_s = np.concatenate([np.zeros(n + 1 - num.size), num]) @ terms
    den_s = den @ terms
    lead = np.flatnonzero(np.abs(den_s) > 1e-14 * np.max(np.abs(den_s)))[0]
    return control.tf(zoh._trim(num_s / den_s[lead]), den_s[lead:] / den_s[lead])


def _log_map(roots: np.ndarray, dt: float, what: str) -> np.ndarray:
    """``ln(z)/T`` of each root, refused where a root has no real-coefficient logarithm."""
    bad = _negative_real(roots) | (np.abs(roots) < 1e-12)
    if np.any(bad):
        raise ValueError(
            f"no matched pre-image: the {what} at z = {roots[bad][0].real:.6g} "
            "has no logarithm on the real axis"
        )
    return np.log(roots.astype(complex)) / dt


def d2c_matched(g: control.TransferFunction) -> control.TransferFunction:
    """The matched pole-zero pre-image of ``g`` (gain matched at DC).

    Parameters
    ----------
    g
        Discrete SISO model (``dt > 0``) with no pole at ``z = 1`` and no pole or zero at
        ``z ≤ 0`` on the real axis.

    Returns
    -------
    control.TransferFunction
        The continuous model with one pole ``ln(p)/T`` per pole ``p`` and one zero per
        finite zero of ``g``, and the same DC gain.
    """
    num, den, dt = zoh._coeffs(g)
    poles, zeros = np.roots(den), np.roots(zoh._trim(num))
    if np.any(np.abs(poles - 1.0) < 1e-12):
        raise ValueError("no matched pre-image: a pole at z = 1 leaves no DC gain to match")
    s_poles, s_zeros = _log_map(poles, dt, "pole"), _log_map(zeros, dt, "zero")
    den_s = np.real(np.poly(s_poles))
    num_s = np.real(np.poly(s_zeros))
    dc_z = np.polyval(num, 1.0) / np.polyval(den, 1.0)
    gain = dc_z * den_s[-1] / num_s[-1]
    return control.tf(gain * num_s, den_s)


def _snapped(g: control.TransferFunction) -> control.TransferFunction:
    """``g`` with its real pole nearest z = 1 moved to exactly 1."""
    num, den, dt = zoh._coeffs(g)
    return control.tf(num, zoh.snap_integrator(den), dt)


def convert(g: control.TransferFunction, method: str, *, integrator: bool = False) -> MethodResult:
    """``g`` converted to continuous time by ``method`` (one of :data:`METHODS`).

    Parameters
    ----------
    g
        Discrete SISO model (``dt > 0``).
    method
        ``"zoh"`` (order raised where needed), ``"tustin"`` or ``"matched"``.
    integrator
        Treat the real pole nearest z = 1 as exactly 1 first; the result then has an
        exact pole at s = 0 (refused by ``"matched"``: no DC gain to match).

    Returns
    -------
    MethodResult
        G(s) in descending powers of s and the number of poles the method added.
    """
    if method not in METHODS:
        raise ValueError(f"unknown conversion method {method!r}; choose one of {METHODS}")
    added = 0
    if method == "zoh":
        gc, added = d2c_zoh(g, integrator=integrator)
    else:
        g = _snapped(g) if integrator else g
    if method == "tustin":
        gc = d2c_tustin(g)
    elif method == "matched":
        gc = d2c_matched(g)
    num, den = (np.asarray(p[0][0], dtype=float).tolist() for p in (gc.num, gc.den))
    return MethodResult(method, num, den, added)


@dataclass(frozen=True)
class Conversion(Record):
    """A discrete model converted to continuous time (``tasrobot d2c``'s result): G(s) in
    descending powers of s, the method, the poles it added and, when G(s) is third order
    with a pole at s = 0, its thesis form (eq. 5.1-1)."""

    dt: float
    integrator: bool
    num: list[float]
    den: list[float]
    thesis_form: zoh.ThesisForm | None = None
    method: str = "zoh"
    added_order: int = 0

    json_omit_none = ("thesis_form",)


def conversion(
    num, den, dt: float, *, integrator: bool, integrator_tol: float, method: str = "zoh"
) -> Conversion:
    """G(z) = ``num``/``den`` (descending powers of z, sampled every ``dt`` s) in continuous
    time by ``method`` (:func:`convert`).

    Parameters
    ----------
    num, den
        Coefficients of G(z), descending powers of z.
    dt
        Sampling interval T (s, > 0).
    integrator
        Snap the real pole nearest z = 1 to exactly 1 first, refused
        (:func:`identification.d2c.check_integrator_pole`) when it is farther than
        ``integrator_tol``.
    integrator_tol
        Largest ``|z − 1|`` of the pole ``integrator`` may snap.
    method
        One of :data:`METHODS`.

    Returns
    -------
    Conversion
        G(s), the method, the poles it added and the thesis form where it applies.
    """
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"--dt must be a sampling interval > 0 s, got {dt}")
    if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
        raise ValueError("--num and --den must be finite numbers")
    if integrator:
        zoh.check_integrator_pole(den, integrator_tol)
    res = convert(control.tf(list(num), list(den), dt), method, integrator=integrator)
    num_s, den_s = res.num, res.den
    if integrator and method != "zoh":
        den_s = [*den_s[:-1], 0.0]  # the snapped pole's image, exactly s = 0
    try:
        form = zoh.thesis_form(control.tf(num_s, den_s))
    except ValueError:
        form = None
    return Conversion(dt, integrator, num_s, den_s, form, method, res.added_order)

"""Prediction-error estimates of the polynomial model classes beside ARX: OE, ARMAX and
Box–Jenkins (the classes MATLAB's ``oe``, ``armax`` and ``bj`` fit; §4.3 fits ARX only).

The general polynomial model is

    A(q) y_t = B(q)/F(q) u_{t−nk} + C(q)/D(q) e_t,

with monic ``A, C, D, F`` in q⁻¹ and e white. ARMAX is ``F = D = 1``, OE is
``A = C = D = 1``, BJ is ``A = 1``. The one-step predictor's error is
``ε(θ) = D/C·(A y − B/F u_{t−nk})``; :func:`estimate` minimises ``Σ ε²`` over θ (the
prediction-error method, Ljung, *System Identification*, 2nd ed., ch. 7) with
``scipy.optimize.least_squares`` from a start taken from least squares: ARX for the
dynamics (ARX, ARMAX) or Steiglitz–McBride's prefiltered least squares (OE, BJ),
zero noise polynomials, and the exact gradient of ε (:func:`_gradient`). The covariance
of θ is Ljung's asymptotic covariance with the errors' own autocovariance
(:func:`asymptotic_covariance`): ``λ·(ΨᵀΨ)⁻¹`` when they are white, wider when an
output-error model leaves coloured errors; 95 % intervals are ±1.96 standard
deviations. A fitted ``C`` with a root on or outside
the unit circle, or an ``F`` with one beyond :data:`F_RADIUS_MAX`, is refused (the
predictor would diverge).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
import scipy.optimize
import scipy.signal

from identification import arx
from records import Record

__all__ = ["CLASSES", "PolynomialModel", "asymptotic_covariance", "estimate", "lag_window"]

#: The classes :func:`estimate` fits: which polynomials each frees (A, B, C, D, F).
CLASSES: dict[str, tuple[str, ...]] = {
    "arx": ("a", "b"),
    "armax": ("a", "b", "c"),
    "oe": ("b", "f"),
    "bj": ("b", "c", "d", "f"),
}

_Z95 = 1.959963984540054  # the standard normal's 97.5 % point


@dataclass(frozen=True)
class PolynomialModel(Record):
    """A fitted polynomial model: coefficients after the leading 1 (``a``, ``c``, ``d``,
    ``f``) and ``b`` from q^-nk, in the ``1 + c1 q⁻¹ + …`` sign convention; θ's order is
    a, b, c, d, f; ``offset`` the constant added to the input from the record's start
    (in the input's units) when it was estimated, else None."""

    kind: str
    a: list[float]
    b: list[float]
    c: list[float]
    d: list[float]
    f: list[float]
    nk: int
    dt: float
    covariance: list[list[float]]
    loss: float
    equations: int
    offset: float | None = None

    json_omit_none = ("offset",)

    @property
    def theta(self) -> np.ndarray:
        """θ: the free coefficients, in the order a, b, c, d, f, and the input offset
        when it was estimated."""
        extra = [] if self.offset is None else [self.offset]
        return np.concatenate([self.a, self.b, self.c, self.d, self.f, extra])

    @property
    def std(self) -> np.ndarray:
        """The standard deviation of each element of :attr:`theta`."""
        return np.sqrt(np.maximum(np.diag(np.asarray(self.covariance)), 0.0))

    def intervals(self) -> np.ndarray:
        """95 % intervals of θ, shape ``(p, 2)``."""
        theta, half = self.theta, _Z95 * self.std
        return np.column_stack([theta - half, theta + half])

    def response(self, theta: np.ndarray, z: np.ndarray) -> np.ndarray:
        """``G = z^−nk·B/(A·F)`` at the points ``z`` with the coefficients ``theta`` in
        place of the estimate's (the parameter draws of an uncertainty band).

        Parameters
        ----------
        theta
            Coefficients in :attr:`theta`'s order and sizes.
        z
            Complex points (``e^(jωT)`` for a frequency response).

        Returns
        -------
        numpy.ndarray
            The complex response at each point.
        """
        sizes = np.cumsum([len(getattr(self, p)) for p in "abcdf"])
        a, b, _, _, f, _ = np.split(np.asarray(theta, dtype=float), sizes)
        zi = 1.0 / np.asarray(z)
        den = np.polyval(_monic(a)[::-1], zi) * np.polyval(_monic(f)[::-1], zi)
        return zi**self.nk * np.polyval(b[::-1], zi) / den

    def tf(self) -> control.TransferFunction:
        """The input-output model ``G(z) = B/(A·F)·z^−nk`` (positive powers of z)."""
        num = np.r_[np.zeros(self.nk), self.b]
        den = np.polymul(np.r_[1.0, self.a], np.r_[1.0, self.f])
        size = max(num.size, den.size)
        num, den = (np.r_[p, np.zeros(size - p.size)] for p in (num, den))
        return control.tf(num, den, self.dt)


class _Layout:
    """Where each polynomial's coefficients sit in θ."""

    def __init__(self, orders: dict[str, int], offset: bool = False) -> None:
        self.orders = orders
        self.slices, start = {}, 0
        for name in ("a", "b", "c", "d", "f"):
            self.slices[name] = slice(start, start + orders[name])
            start += orders[name]
        self.offset = offset
        self.size = start + int(offset)

    def input(self, theta: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The input the model is driven by: ``u``, plus the offset when estimated."""
        return u + theta[-1] if self.offset else u

    def split(self, theta: np.ndarray) -> dict[str, np.ndarray]:
        return {name: theta[s] for name, s in self.slices.items()}


def _monic(coeffs: np.ndarray) -> np.ndarray:
    return np.r_[1.0, coeffs]


def _signals(theta, layout: _Layout, u, y, nk: int) -> dict[str, np.ndarray]:
    """The predictor's signals at θ: ``w = B/F u_{t−nk}``, ``v = A y − w``, ``ε = D/C v``."""
    p = layout.split(theta)
    w = scipy.signal.lfilter(np.r_[np.zeros(nk), p["b"]], _monic(p["f"]), layout.input(theta, u))
    v = scipy.signal.lfilter(_monic(p["a"]), [1.0], y) - w
    e = scipy.signal.lfilter(_monic(p["d"]), _monic(p["c"]), v)
    return {"polys": p, "w": w, "v": v, "e": e}


def _prediction_error(theta, layout: _Layout, u, y, nk: int) -> np.ndarray:
    """ε(θ) = D/C·(A y − B/F u_{t−nk}), the first ``nk + nb`` samples dropped."""
    return _signals(theta, layout, u, y, nk)["e"][layout.orders["b"] + nk :]


def _delayed(x: np.ndarray, lag: int) -> np.ndarray:
    return np.r_[np.zeros(lag), x[: x.size - lag]]


def _gradient(theta, layout: _Layout, u, y, nk: int) -> np.ndarray:
    """∂ε/∂θ, exact, by filtering (Ljung, §10.3): ``D/C·q⁻ⁱy`` for aᵢ, ``−D/(CF)·q^−(nk+j)u``
    for bⱼ, ``−q⁻ⁱε/C`` for cᵢ, ``q⁻ⁱv/C`` for dᵢ, ``D/(CF)·q⁻ⁱw`` for fᵢ (u with its
    offset, and ``−D/(CF)·B q^−nk 1`` for the offset, when it is estimated). Finite
    differences are no substitute: near the integrator's pole at z = 1 the error bends
    sharply in F, and a difference step of 10⁻⁶ understates the gradient's spread."""
    s = _signals(theta, layout, u, y, nk)
    p = s["polys"]
    c, d, f = (_monic(p[k]) for k in "cdf")
    drive = layout.input(theta, u)
    base = {
        "a": scipy.signal.lfilter(d, c, y),
        "b": -scipy.signal.lfilter(d, np.polymul(c, f), drive),
        "c": -scipy.signal.lfilter([1.0], c, s["e"]),
        "d": scipy.signal.lfilter([1.0], c, s["v"]),
        "f": scipy.signal.lfilter(d, np.polymul(c, f), s["w"]),
    }
    first = {"a": 1, "b": nk, "c": 1, "d": 1, "f": 1}
    cols = [
        _delayed(base[name], first[name] + i)
        for name in "abcdf"
        for i in range(layout.orders[name])
    ]
    if layout.offset:  # ∂ε/∂o = −D/(CF)·B q^−nk 1
        step = scipy.signal.lfilter(np.r_[np.zeros(nk), p["b"]], [1.0], np.ones(u.size))
        cols.append(-scipy.signal.lfilter(d, np.polymul(c, f), step))
    return np.column_stack(cols)[layout.orders["b"] + nk :]


#: Steiglitz–McBride iterations of the OE/BJ start.
SM_ITERATIONS = 20


def _steiglitz_mcbride(layout: _Layout, u, y, nk: int, dt: float) -> np.ndarray:
    """B and F by Steiglitz–McBride: ARX least squares on u, y prefiltered by 1/F of the
    previous pass (Steiglitz & McBride, IEEE Trans. Autom. Control 10, 1965); stops at
    the last stable F. The ARX start alone sits in a local minimum of the OE loss when a
    pole is fast against the sampling (a negative real root of F)."""
    nf, nb = layout.orders["f"], layout.orders["b"]
    f = np.zeros(nf)
    best = None
    for _ in range(SM_ITERATIONS):
        uf, yf, one = (scipy.signal.lfilter([1.0], _monic(f), v) for v in (u, y, np.ones(u.size)))
        b, a, level = _arx_pass(uf, yf, one if layout.offset else None, nf, nb, nk)
        if np.max(np.abs(np.roots(_monic(-a)))) > F_RADIUS_MAX:
            break
        f, best = -a, (b, level)
    if best is None:  # not one stable pass: the plain ARX start
        b, a, level = _arx_pass(u, y, np.ones(u.size) if layout.offset else None, nf, nb, nk)
        best = (b, level)
    b, level = best
    offset = [level / np.sum(b)] if layout.offset and np.sum(b) != 0 else [0.0] * layout.offset
    return np.r_[b, f, offset]


def _arx_pass(u, y, one, na: int, nb: int, nk: int):
    """One least-squares pass ``y = A·y_past + B·u_{t−nk} [+ c·one_{t−nk}]`` (eq. 4.3-14's
    regressors, :func:`identification.arx.regressors`): B, A ("+A y" sign) and c (0
    without ``one``, the offset's column)."""
    h, target = arx.regressors(u, y, na, nb, nk)
    if one is not None:
        n = u.size - target.size
        h = np.column_stack([h, one[n - nk : one.size - nk]])
    coef, *_ = np.linalg.lstsq(h, target, rcond=None)
    level = float(coef[-1]) if one is not None else 0.0
    return coef[:nb], coef[nb : nb + na], level


def _start(kind: str, layout: _Layout, u, y, nk: int, dt: float) -> np.ndarray:
    """The start of the search: ARX least squares for A and B (ARX, ARMAX), Steiglitz–
    McBride for B and F (OE, BJ); the noise polynomials at zero."""
    orders = layout.orders
    theta = np.zeros(layout.size)
    if kind in ("arx", "armax"):
        model = arx.least_squares(u, y, dt, na=orders["a"], nb=orders["b"], nk=nk)
        theta[layout.slices["a"]] = -model.a
        theta[layout.slices["b"]] = model.b
        return theta
    bf = _steiglitz_mcbride(layout, u, y, nk, dt)
    theta[layout.slices["b"]] = bf[: orders["b"]]
    theta[layout.slices["f"]] = bf[orders["b"] : orders["b"] + orders["f"]]
    if layout.offset:
        theta[-1] = bf[-1]
    return theta


#: Largest root radius of F accepted: an integrating plant's pole sits at z = 1 (§4.7's
#: identified poles lie within 1e-4 of it), a root beyond this is a divergent model.
F_RADIUS_MAX = 1.001


def _check_stable(model_polys: dict[str, np.ndarray]) -> None:
    """C must be strictly stable (the predictor inverts it); F at most marginally."""
    for name, limit in (("c", 1.0), ("f", F_RADIUS_MAX)):
        coeffs = model_polys[name]
        if coeffs.size and np.max(np.abs(np.roots(_monic(coeffs)))) >= limit:
            raise ValueError(
                f"the fitted {name.upper()} polynomial has a root outside the unit circle: "
                "the predictor is unstable (try other orders or more data)"
            )


def lag_window(n: int) -> int:
    """The Bartlett window's last lag of :func:`asymptotic_covariance`.

    Parameters
    ----------
    n
        The number of prediction errors.

    Returns
    -------
    int
        ``M = ⌊√n⌋`` (samples): M → ∞ and M/n → 0 as n grows, so the estimate is
        consistent.
    """
    return int(math.isqrt(max(n, 1)))


def asymptotic_covariance(psi: np.ndarray, e: np.ndarray, *, lags: int | None = None) -> np.ndarray:
    """Cov θ̂ of a prediction-error estimate whose errors may be coloured (Ljung, *System
    Identification*, 2nd ed., §9.3: ``P = R⁻¹ Q R⁻¹/N`` with ``R = Ē ψψᵀ`` and
    ``Q = Σ_τ R_ε(τ) Ē ψ_t ψ_{t−τ}ᵀ``).

    ``R_ε`` is the errors' sample autocovariance, the sum over |τ| ≤ M under a Bartlett
    window. With white errors only τ = 0 remains and ``P = λ(ΨᵀΨ)⁻¹``, the textbook
    figure; when the model's noise description is wrong (an OE model of a record whose
    disturbance is coloured) the classical figure understates the spread and this does not.
    Ψ's columns are scaled to unit norm and the sums taken in the basis of its singular
    vectors: the columns of B and F differ by orders of magnitude and ΨᵀΨ of an
    integrating plant is too ill-conditioned to invert directly.

    Parameters
    ----------
    psi
        ∂ε/∂θ at the estimate, ``(N, p)``.
    e
        The prediction errors ε at the estimate, ``(N,)``.
    lags
        The window's last lag M (default :func:`lag_window`).

    Returns
    -------
    numpy.ndarray
        The ``(p, p)`` covariance of θ̂.
    """
    n, p = psi.shape
    if n <= p:
        raise ValueError(f"need more errors than parameters, got {n} for {p}")
    m = lag_window(n) if lags is None else int(lags)
    scale = np.linalg.norm(psi, axis=0)
    scale[scale == 0] = 1.0
    # Ψ = U S Vᵀ: the sums over U, so ΨᵀΨ (its condition squared) is never inverted
    basis, sing, vt = np.linalg.svd(psi / scale, full_matrices=False)
    r = np.array([e[: n - t] @ e[t:] for t in range(m + 1)]) / (n - p)
    q = r[0] * (basis.T @ basis)
    for t in range(1, m + 1):
        cross = basis[t:].T @ basis[:-t]
        q += (1.0 - t / (m + 1.0)) * r[t] * (cross + cross.T)
    inv = np.where(sing > sing[0] * 1e-13, 1.0 / np.maximum(sing, 1e-300), 0.0)
    half = vt.T * inv
    return half @ q @ half.T / np.outer(scale, scale)


def estimate(
    kind: str,
    u: np.ndarray,
    y: np.ndarray,
    dt: float,
    *,
    nk: int = 1,
    offset: bool = False,
    **orders: int,
) -> PolynomialModel:
    """Fit one polynomial model class by the prediction-error method.

    Parameters
    ----------
    kind
        ``"arx"``, ``"armax"``, ``"oe"`` or ``"bj"`` (:data:`CLASSES`).
    u, y
        Input and output records (equal length; codes or volts).
    dt
        Sampling interval (s).
    nk
        Input delay (samples, ≥ 1).
    offset
        Also estimate a constant added to the input from the record's start (a load
        torque on a joint is a drive offset, docs/decisions.md#greybox-load-offset).
    **orders
        ``na``, ``nb``, ``nc``, ``nd``, ``nf``: the orders of the polynomials ``kind``
        frees (others are ignored).

    Returns
    -------
    PolynomialModel
        The estimate with its covariance, the loss ``mean(ε²)`` and the equation count.
    """
    if kind not in CLASSES:
        raise ValueError(f"unknown model class {kind!r}; choose one of {tuple(CLASSES)}")
    u, y = arx.checked_records(u, y)
    free = CLASSES[kind]
    layout = _Layout({p: int(orders.get(f"n{p}", 0)) if p in free else 0 for p in "abcdf"}, offset)
    if layout.orders["b"] < 1 or any(layout.orders[p] < 1 for p in free):
        raise ValueError(f"{kind} needs every order of {free} ≥ 1, got {layout.orders}")
    theta0 = _start(kind, layout, u, y, nk, dt)
    args = (layout, u, y, nk)
    fit = scipy.optimize.least_squares(
        _prediction_error, theta0, jac=_gradient, args=args, method="lm", x_scale="jac"
    )
    polys = layout.split(fit.x)
    _check_stable(polys)
    e, n = fit.fun, fit.fun.size
    cov = asymptotic_covariance(_gradient(fit.x, *args), e)
    coefficients = {p: polys[p].tolist() for p in "abcdf"}
    return PolynomialModel(
        kind=kind,
        nk=nk,
        dt=float(dt),
        covariance=cov.tolist(),
        loss=float(np.mean(e * e)),
        equations=n,
        offset=float(fit.x[-1]) if offset else None,
        **coefficients,
    )

"""How far to trust the reported black-box model of §4.7 (eq. 5.2-5's class).

The reported model (:mod:`identification.workflow`) is the output-error fit of
``k/(s(T3 s+1)(T4 s+1))`` on the sampled increments. :func:`assess_blackbox` gives it

* the covariance of ``(k, ln T3, ln T4)`` from the Jacobian of the increment residual
  (central differences of the exact ZOH model) and the residuals
  (:func:`identification.uncertainty.covariance`), and the 95 % intervals of k, T3, T4,
  T3 + T4 and T3·T4;
* the residual tests of MATLAB's ``resid``: whiteness of the increment residual whitened
  by the noise model of the ADC's quantisation, and the input–residual cross-correlation
  of the increment residual itself (a whitening filter near an integrator would smear a
  short record's PRBS structure into a spurious spike: lag 14 on the frictionless body).
  The noise model, derived (docs/decisions.md#frictionless-body-resid): the position
  codes are ``y_k = round(s_k)``, so on a plant the model describes the increment residual
  is ``Δq_k`` with ``q_k = round(s_k) − s_k`` — white in increments it is not (lag 1
  −0.5), and white in position it is not either when the joint moves at a steady speed:
  for a position whose fraction of a code is equidistributed along the record,
  ``E[q(z) q(z+δ)] = ½ B₂(frac δ) = ½(f² − f + 1/6)`` (B₂ the Bernoulli polynomial), so
  a ramp of 0.3 codes per sample has lag-1 correlation 1 − 6·0.3·0.7 = −0.26. The test
  therefore (1) undoes the differencing with a fitted first-order moving average
  ``e_k = v_k − c·v_{k−1}`` (c in [0, 0.999], ≈ 1 when quantisation dominates), (2)
  whitens ``v`` with the order-25 autoregressive innovations filter (Levinson) of the
  covariance ``c_q(τ) = mean_k ½ B₂(frac(ŷ_{k+τ} − ŷ_k))`` predicted from the model's own
  output ŷ in codes, plus white noise of the variance of ``v`` beyond ``c_q(0)`` (a sensor
  noise or a model error, which the filter must not whiten away), and (3) tests the
  result with the usual 99 % bound. Under the null hypothesis the filtered residual is
  the innovation of a process whose covariance the filter matches, hence white; a model
  error (dry friction) or coloured noise adds variance the white share absorbs, so the
  filter nears the identity and their colour shows;
* whether the pole pair is better described as complex (the same fit with a free
  denominator ``a2 s² + a1 s + 1``, started from the reported one, lands on
  ``a1² < 4 a2`` with a smaller cost). The warnings these findings give are
  :mod:`identification.findings`'.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize
import scipy.signal

from identification import refinement, validate
from identification import uncertainty as unc
from identification.second_order import zoh_model

#: Order of the quantisation noise model's autoregressive whitening filter: the residual
#: tests' lags (``uncertainty.RESID_LAGS``), so every tested lag's predicted covariance is in it.
QUANTISER_ORDER = unc.RESID_LAGS

__all__ = [
    "BlackboxAssessment",
    "assess_blackbox",
    "increment_residual",
    "quantiser_covariance",
    "quantiser_order",
    "whiten_ma1",
    "whiten_quantised",
]


@dataclass(frozen=True)
class BlackboxAssessment:
    """Uncertainty and residual tests of one reported model."""

    uncertainty: unc.ModelUncertainty
    residuals: unc.ResidualAnalysis
    #: The fitted moving-average coefficient c of the increment residual (≈ 1: quantisation).
    noise_ma1: float
    complex_better: bool


def model_output(x: np.ndarray, dt: float, theta: np.ndarray) -> np.ndarray:
    """ŷ of ``k/(s(T3 s+1)(T4 s+1))`` at ``theta = (k, ln T3, ln T4)`` from rest."""
    m = refinement.zoh_integrator_model(theta[0], np.exp(theta[1]), np.exp(theta[2]), dt)
    return validate.simulate(m, x, initial="zero")


def increment_residual(x: np.ndarray, y: np.ndarray, dt: float, theta: np.ndarray) -> np.ndarray:
    """``Δy − Δŷ`` of ``k/(s(T3 s+1)(T4 s+1))`` at ``theta = (k, ln T3, ln T4)``, ŷ from rest."""
    return np.diff(y) - np.diff(model_output(x, dt, theta))


def whiten_ma1(e: np.ndarray) -> tuple[np.ndarray, float]:
    """``w`` with ``e_k = w_k − c·w_{k−1}``, c in [0, 0.999] minimising ``var(w)``."""
    e = np.asarray(e, dtype=float)

    def filt(c: float) -> np.ndarray:
        return scipy.signal.lfilter([1.0], [1.0, -c], e)

    best = scipy.optimize.minimize_scalar(
        lambda c: float(np.var(filt(c))), bounds=(0.0, 0.999), method="bounded"
    )
    return filt(float(best.x)), float(best.x)


def quantiser_covariance(y_codes: np.ndarray, lags: int) -> np.ndarray:
    """``c_q(τ)``, τ = 0..lags: the covariance of the rounding error of a signal that follows
    ``y_codes`` (the model's output, in ADC codes) from an equidistributed fraction of a
    code, ``mean_k ½ B₂(frac(y_{k+τ} − y_k))`` (module docstring); ``c_q(0) = 1/12``."""
    y = np.asarray(y_codes, dtype=float)
    out = np.empty(lags + 1)
    for tau in range(lags + 1):
        f = y[tau:] - y[: y.size - tau]
        f = f - np.floor(f)
        out[tau] = 0.5 * float(np.mean(f * f - f + 1.0 / 6.0))
    return out


def quantiser_order(n: int) -> int:
    """The whitening filter's order for ``n`` residuals: ``QUANTISER_ORDER``, or less on a
    short record, so that the ``n − order`` samples left still exceed twice the tested lags
    (0, no quantisation filter, on a record of the workflow's minimum length)."""
    return max(0, min(QUANTISER_ORDER, n - 2 * unc.RESID_LAGS - 1))


def whiten_quantised(
    v: np.ndarray, y_codes: np.ndarray, order: int = QUANTISER_ORDER
) -> np.ndarray:
    """``v`` (a position-domain residual) through the innovations filter of the
    quantisation's covariance plus white noise of ``v``'s excess variance; the first
    ``order`` samples (the filter's start) are dropped."""
    v = np.asarray(v, dtype=float) - np.mean(v)
    if order < 1:
        return v
    cov = quantiser_covariance(y_codes, order)
    excess = float(v @ v) / v.size - cov[0]
    cov[0] += max(excess, 1e-3 * cov[0])
    a = scipy.linalg.solve_toeplitz(cov[:order], cov[1 : order + 1])
    return scipy.signal.lfilter(np.r_[1.0, -a], [1.0], v)[order:]


def _complex_better(
    x: np.ndarray, y: np.ndarray, dt: float, k: float, t3: float, t4: float
) -> bool:
    """Does a free denominator fit better with complex poles (module docstring)?"""
    dy = np.diff(y)

    def res(p: np.ndarray) -> np.ndarray:
        m = zoh_model(p[0], np.exp(p[1]), np.exp(p[2]), dt)
        with np.errstate(all="ignore"):
            return np.nan_to_num(dy - np.diff(validate.simulate(m, x, initial="zero")), nan=1e6)

    p0 = np.array([k, np.log(t3 + t4), np.log(t3 * t4)])
    sol = scipy.optimize.least_squares(res, p0, method="trf", x_scale="jac", max_nfev=60)
    a1, a2 = np.exp(sol.x[1]), np.exp(sol.x[2])
    cost0 = 0.5 * float(res(p0) @ res(p0))
    return bool(a1 * a1 < 4.0 * a2 and sol.cost < cost0 * (1 - 1e-6))


def assess_blackbox(
    x: np.ndarray, y: np.ndarray, dt: float, k: float, t3: float | None, t4: float | None
) -> BlackboxAssessment | None:
    """The assessment of the reported model on its record, or None without real T3, T4."""
    if t3 is None or t4 is None:
        return None
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    theta = np.array([k, np.log(t3), np.log(t4)])

    def res(p: np.ndarray) -> np.ndarray:
        return increment_residual(x, y, dt, p)

    e = res(theta)
    jac = unc.jacobian_fd(res, theta)
    cov = unc.covariance(jac, e)
    u = unc.model_uncertainty(k, t3, t4, cov, e.size)
    v, c = whiten_ma1(e)
    order = quantiser_order(e.size)
    w = whiten_quantised(v, model_output(x, dt, theta), order)
    ra = unc.residual_analysis(w, x[order:-1], cross_residual=e[order:])
    cplx = _complex_better(x, y, dt, k, t3, t4)
    return BlackboxAssessment(u, ra, c, cplx)

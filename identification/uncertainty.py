"""How sure an output-error fit can be: covariance, intervals, residual tests (§4.7, §4.3).

The thesis reports its models without uncertainty (eqs 4.7-1..5). This module adds what a
user of MATLAB's System Identification Toolbox expects (``present``/``getcov``,
``resid``), for any least-squares output-error fit ``min Σ e_k(θ)²``:

* :func:`covariance` — the parameter covariance from the Jacobian ``J = ∂e/∂θ`` at the
  optimum and the residual variance ``s² = e·e/(n − p)``: ``s²(JᵀJ)⁻¹`` (white residuals),
  or, when the residuals are coloured, the Newey–West sandwich
  ``(JᵀJ)⁻¹ (Σ_|l|≤L w_l Σ_k J_kᵀ e_k e_{k+l} J_{k+l}) (JᵀJ)⁻¹`` (Bartlett weights
  ``w_l = 1 − |l|/(L+1)``). The output-error estimate stays consistent under coloured
  noise but ``s²(JᵀJ)⁻¹`` then understates its spread; the sandwich does not (Ljung,
  *System Identification*, 2nd ed., §9.3, the asymptotic covariance of a prediction-error
  estimate with a mis-specified noise model). Decision: the sandwich is always used, with
  ``L = 4·(n/100)^(2/9)`` lags; on white residuals it equals the classical figure within
  its own sampling error.
* :func:`block_jackknife_covariance` — the covariance that also holds a model
  discrepancy: the record cut into B contiguous blocks (default 5), the estimate
  re-solved without each block (one Gauss–Newton step from the optimum, exact for a
  linear model), the delete-one-block jackknife variance with the Student-t quantile of
  B − 1 degrees of freedom ("fixed-b" inference, Kiefer & Vogelsang 2005). An error the
  model leaves in the residuals that drifts over seconds (a friction it does not model,
  the pose it sweeps) is correlated far beyond the sandwich's lags, and the sandwich
  then understates the spread; a block 12 s long holds that correlation inside it.
  On white residuals it agrees with the sandwich in expectation and is wider only by
  the t quantile (2.78 against 1.96 for B = 5). :func:`wider` takes, key by key, the
  hull of two sets of intervals: the grey-box reports the wider of the two.
  docs/decisions.md#identification-discrepancy.
* :func:`model_uncertainty` — the 95 % intervals of k, T3, T4 and of the well-conditioned
  combinations T3 + T4 and T3·T4 (the denominator ``T3T4 s² + (T3+T4) s + 1``), by the
  delta method from the covariance of ``(k, ln T3, ln T4)``, with the Student-t quantile.
* ``CORRELATION_LIMIT`` — the correlation of ln T3 and ln T4 beyond which the data fix
  only their sum and product (:mod:`identification.findings` warns of the split).
* :func:`residual_analysis` — MATLAB's ``resid``: the normalised autocorrelation of the
  residuals at lags 1..M and the input–residual cross-correlation at lags −M..M
  (M = 25), each with the 99 % bound ``2.58/√n``; a test passes when at most
  ``⌈0.01·(number of lags)⌉ + 1`` of its lags are outside the bound (under whiteness each
  lag is outside with probability 1 %) and none is outside the family-wise 99 % bound
  (Bonferroni over the lags, ``z(1 − 0.005/m)/√n``): one large spike fails as surely as
  many small ones.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.stats

from records import Record

__all__ = [
    "Interval",
    "ModelUncertainty",
    "ResidualAnalysis",
    "covariance",
    "block_jackknife_covariance",
    "jacobian_fd",
    "wider",
    "model_uncertainty",
    "residual_analysis",
    "Z99",
    "RESID_LAGS",
]

#: Two-sided 99 % normal quantile (MATLAB resid's default confidence).
Z99 = float(scipy.stats.norm.ppf(0.995))
RESID_LAGS = 25
#: |corr(ln T3, ln T4)| beyond which only T3 + T4 and T3·T4 are determined.
CORRELATION_LIMIT = 0.98


@dataclass(frozen=True)
class Interval(Record):
    """A value, its standard deviation and its 95 % interval."""

    value: float
    std: float
    ci95: tuple[float, float]

    def contains(self, x: float) -> bool:
        return self.ci95[0] <= x <= self.ci95[1]

    json_lists = ("ci95",)


def jacobian_fd(
    residual: Callable[[np.ndarray], np.ndarray], theta: np.ndarray, rel_step: float = 1e-6
) -> np.ndarray:
    """Central finite-difference Jacobian of ``residual`` at ``theta`` (n × p)."""
    theta = np.asarray(theta, dtype=float)
    cols = []
    for i in range(theta.size):
        h = rel_step * max(abs(theta[i]), 1.0)
        up, dn = theta.copy(), theta.copy()
        up[i] += h
        dn[i] -= h
        cols.append((residual(up) - residual(dn)) / (2 * h))
    return np.column_stack(cols)


def covariance(jac: np.ndarray, resid: np.ndarray, *, lags: int | None = None) -> np.ndarray:
    """Newey–West sandwich covariance of a least-squares estimate (module docstring)."""
    jac = np.asarray(jac, dtype=float)
    e = np.asarray(resid, dtype=float)
    n, p = jac.shape
    if n <= p:
        raise ValueError(f"need more residuals than parameters, got {n} for {p}")
    if lags is None:
        lags = int(math.floor(4.0 * (n / 100.0) ** (2.0 / 9.0)))
    bread = np.linalg.pinv(jac.T @ jac)
    g = jac * e[:, None]
    meat = g.T @ g
    for lag in range(1, lags + 1):
        w = 1.0 - lag / (lags + 1.0)
        c = g[lag:].T @ g[:-lag]
        meat += w * (c + c.T)
    meat *= n / (n - p)
    return bread @ meat @ bread


#: Blocks of the jackknife (5 × 240 samples of the §4.7 body record, 12 s each).
JACKKNIFE_BLOCKS = 5


def block_jackknife_covariance(
    jac: np.ndarray, resid: np.ndarray, *, blocks: int = JACKKNIFE_BLOCKS
) -> np.ndarray:
    """Delete-one-block jackknife covariance of a least-squares optimum (module docstring).

    ``jac = ∂e/∂θ`` and ``resid = e`` at the optimum; each block's deletion moves the
    estimate by the Gauss–Newton step ``−(J₋ᵦᵀJ₋ᵦ)⁻¹ J₋ᵦᵀ e₋ᵦ``. Use with ``blocks − 1``
    degrees of freedom.
    """
    jac = np.asarray(jac, dtype=float)
    e = np.asarray(resid, dtype=float)
    n, p = jac.shape
    if blocks < 2 or n < blocks * (p + 1):
        raise ValueError(f"need at least {p + 1} residuals in each of {blocks} blocks, got {n}")
    keep = np.ones(n, dtype=bool)
    steps = []
    for block in np.array_split(np.arange(n), blocks):
        keep[:] = True
        keep[block] = False
        steps.append(np.linalg.lstsq(jac[keep], -e[keep], rcond=None)[0])
    d = np.array(steps)
    d -= d.mean(axis=0)
    return (blocks - 1) / blocks * (d.T @ d)


@dataclass(frozen=True)
class ModelUncertainty(Record):
    """Intervals of ``k/(s(T3 s+1)(T4 s+1))`` and the correlation of ln T3, ln T4."""

    k: Interval
    T3: Interval
    T4: Interval
    T3_plus_T4: Interval
    T3_times_T4: Interval
    log_t_correlation: float
    dof: int
    #: The covariance of ``(k, ln T3, ln T4)`` the intervals come from (a model file keeps it).
    covariance: tuple[tuple[float, ...], ...] | None = None

    json_omit = ("log_t_correlation", "dof", "covariance")


def _interval(value: float, grad: np.ndarray, cov: np.ndarray, t: float) -> Interval:
    var = float(grad @ cov @ grad)
    std = math.sqrt(max(var, 0.0))
    return Interval(float(value), std, (float(value - t * std), float(value + t * std)))


def _log_interval(value: float, log_std: float, t: float) -> Interval:
    """An interval symmetric in the logarithm (a time constant stays positive)."""
    spread = min(t * log_std, 700.0)  # a merged pair can have a huge log spread
    lo, hi = value * math.exp(-spread), value * math.exp(spread)
    return Interval(float(value), float(value * log_std), (float(lo), float(hi)))


def model_uncertainty(
    k: float, t3: float, t4: float, cov_log: np.ndarray, n: int, *, dof: int | None = None
) -> ModelUncertainty:
    """Intervals from the covariance of ``(k, ln T3, ln T4)`` estimated on ``n`` residuals
    (Student-t with ``dof`` degrees of freedom, default ``n − 3``).

    T3 and T4 get intervals symmetric in their logarithm; k, T3+T4 and T3·T4 by the
    delta method (the product's in its logarithm too).
    """
    cov = np.asarray(cov_log, dtype=float)
    dof = max(n - 3, 1) if dof is None else max(int(dof), 1)
    t = float(scipy.stats.t.ppf(0.975, dof))
    sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    corr = float(cov[1, 2] / (sd[1] * sd[2])) if sd[1] > 0 and sd[2] > 0 else 0.0
    k_i = _interval(k, np.array([1.0, 0.0, 0.0]), cov, t)
    s_i = _interval(t3 + t4, np.array([0.0, t3, t4]), cov, t)
    log_p_sd = math.sqrt(max(float(np.array([0, 1, 1]) @ cov @ np.array([0, 1, 1])), 0.0))
    return ModelUncertainty(
        k=k_i,
        T3=_log_interval(t3, float(sd[1]), t),
        T4=_log_interval(t4, float(sd[2]), t),
        T3_plus_T4=s_i,
        T3_times_T4=_log_interval(t3 * t4, log_p_sd, t),
        log_t_correlation=corr,
        dof=dof,
        covariance=tuple(tuple(float(v) for v in row) for row in cov),
    )


def _hull(a: Interval, b: Interval) -> Interval:
    return Interval(
        a.value, max(a.std, b.std), (min(a.ci95[0], b.ci95[0]), max(a.ci95[1], b.ci95[1]))
    )


def wider(a: ModelUncertainty, b: ModelUncertainty) -> ModelUncertainty:
    """Key by key the hull of ``a``'s and ``b``'s intervals (values, correlation: ``a``'s;
    covariance: the one of larger determinant, the wider of the two in volume)."""
    keys = ("k", "T3", "T4", "T3_plus_T4", "T3_times_T4")
    hulls = {key: _hull(getattr(a, key), getattr(b, key)) for key in keys}
    cov = a.covariance
    if b.covariance is not None and (
        cov is None or np.linalg.det(np.asarray(b.covariance)) > np.linalg.det(np.asarray(cov))
    ):
        cov = b.covariance
    return ModelUncertainty(
        **hulls, log_t_correlation=a.log_t_correlation, dof=min(a.dof, b.dof), covariance=cov
    )


@dataclass(frozen=True)
class ResidualAnalysis(Record):
    """MATLAB ``resid``: correlations with their 99 % bounds and the two tests."""

    lags: np.ndarray
    autocorrelation: np.ndarray
    cross_lags: np.ndarray
    cross_correlation: np.ndarray
    bound: float
    autocorrelation_ok: bool
    cross_correlation_ok: bool

    #: JSON: the tests first, each correlation with its bound (the one bound twice).
    json_lists = ("lags", "autocorrelation", "cross_lags", "cross_correlation")
    json_rename = {"bound": "autocorrelation_bound"}
    json_from = {"cross_correlation_bound": "bound"}
    json_order = ("autocorrelation_ok", "cross_correlation_ok", "lags", "autocorrelation",
                  "autocorrelation_bound", "cross_lags", "cross_correlation")  # fmt: skip


def _passes(values: np.ndarray, bound: float) -> bool:
    allowed = math.ceil(0.01 * values.size) + 1
    family = float(scipy.stats.norm.ppf(1.0 - 0.005 / values.size)) / Z99 * bound
    mags = np.abs(values)
    return int(np.sum(mags > bound)) <= allowed and bool(np.all(mags <= family))


def residual_analysis(
    e: np.ndarray,
    u: np.ndarray,
    *,
    lags: int = RESID_LAGS,
    cross_residual: np.ndarray | None = None,
) -> ResidualAnalysis:
    """Whiteness of ``e`` and the independence of the input ``u`` (equal lengths) from
    ``cross_residual`` (default ``e``; the unwhitened residual when ``e`` was whitened)."""
    e = np.asarray(e, dtype=float) - np.mean(e)
    u = np.asarray(u, dtype=float) - np.mean(u)
    ec = e if cross_residual is None else np.asarray(cross_residual, dtype=float)
    ec = ec - np.mean(ec)
    n = e.size
    if u.size != n:
        raise ValueError(f"e and u must have equal lengths, got {n} and {u.size}")
    if n <= 2 * lags:
        raise ValueError(f"too few samples for {lags} lags: {n}")
    ree0 = float(e @ e) / n
    ruu0 = float(u @ u) / n
    if ree0 == 0.0 or ruu0 == 0.0:
        raise ValueError("residual analysis needs a varying residual and input")
    tau = np.arange(1, lags + 1)
    auto = np.array([float(e[t:] @ e[:-t]) / n / ree0 for t in tau])
    cl = np.arange(-lags, lags + 1)
    # r_eu(τ) = E[e(t+τ) u(t)]: τ > 0 is the input's effect on later residuals.
    if ec.size != n:
        raise ValueError(f"cross_residual must have {n} samples, got {ec.size}")
    rcc0 = float(ec @ ec) / n
    cross = np.array(
        [(float(ec[t:] @ u[: n - t]) if t >= 0 else float(ec[: n + t] @ u[-t:])) / n for t in cl]
    ) / math.sqrt(rcc0 * ruu0)
    bound = Z99 / math.sqrt(n)
    # in the field order: lags, autocorrelation, cross lags and correlation, bound, verdicts
    return ResidualAnalysis(
        tau, auto, cl, cross, bound, _passes(auto, bound), _passes(cross, bound)
    )

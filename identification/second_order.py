"""The second-order form of an identified joint, real whatever its poles (eqs 4.2-1, 5.1-1).

The thesis's model ``k/(s(T3 s + 1)(T4 s + 1))`` has the denominator
``T3T4 s² + (T3 + T4) s + 1``; its two coefficients ``a1 = T3 + T4`` and ``a2 = T3·T4``
are what a record determines well, and they exist (and are real) whether the poles are
two real time constants or a complex pair. :class:`SecondOrder` reports them for one
model (the black-box or the grey-box) with their 95 % intervals, and the poles: two real
time constants ``T3 ≤ T4`` with their intervals when ``a1² ≥ 4 a2``, else the complex
pair's natural frequency ``wn = 1/√a2`` and damping ``ζ = a1/(2√a2)`` with theirs.

* :func:`from_covariance` — the form from ``(k, a1, a2)`` and their covariance, by the
  delta method (Student-t quantile); several covariances give, key by key, the hull of
  their intervals (the grey-box's sandwich and jackknife, :mod:`identification.greybox`).
  ``k`` and ``a1`` get intervals symmetric in the value; ``a2``, ``T3``, ``T4`` and
  ``wn`` symmetric in the logarithm (they stay positive).
* :func:`from_uncertainty` — the form of a real-pole model whose intervals
  :func:`identification.uncertainty.model_uncertainty` already gave.
* :func:`greybox_second_order` — the grey-box's: ``a1 = (L B + R J)/(R B + N²K²)`` and
  ``a2 = L J/(R B + N²K²)`` from its physical parameters
  (:func:`identification.dc_motor.forward`), with the covariances of its parameters the
  fit took at its optimum (the sandwich's and the jackknife's).
* :func:`blackbox_second_order` — the black-box's, from its assessment's intervals.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.signal
import scipy.stats

from identification import uncertainty as unc
from identification.arx import ArxModel
from records import Record

if TYPE_CHECKING:
    from identification.assess import BlackboxAssessment
    from identification.d2c import ThesisForm
    from identification.greybox import GreyboxResult
    from twin.modelling.joint_parameters import JointParameters

__all__ = [
    "SecondOrder",
    "from_covariance",
    "from_uncertainty",
    "greybox_second_order",
    "blackbox_second_order",
    "split_of",
    "physical_coefficients",
    "zoh_model",
]

_KEYS = ("k", "T3_plus_T4", "T3_times_T4", "T3", "T4", "wn", "zeta")


@dataclass(frozen=True)
class SecondOrder(Record):
    """``k/(s(a2 s² + a1 s + 1))`` of one model: values, poles and 95 % intervals.

    ``k`` in pot V/s per DAC V, ``T3_plus_T4`` (s), ``T3_times_T4`` (s²); ``T3 ≤ T4`` (s)
    for real poles, else ``wn`` (rad/s) and ``zeta``; each interval None when the model
    has no covariance.
    """

    model: str
    k: float
    T3_plus_T4: float
    T3_times_T4: float
    complex_poles: bool
    T3: float | None
    T4: float | None
    wn: float | None
    zeta: float | None
    intervals: dict[str, unc.Interval] | None

    json_omit_none = ("T3", "T4", "wn", "zeta")

    def interval(self, key: str) -> unc.Interval | None:
        """The 95 % interval of ``key`` (one of ``k``, ``T3_plus_T4``, ``T3_times_T4``,
        ``T3``, ``T4``, ``wn``, ``zeta``), or None."""
        return None if self.intervals is None else self.intervals.get(key)


def split_of(a1: float, a2: float) -> tuple[float | None, float | None, float | None, float | None]:
    """``(T3, T4, wn, zeta)`` of ``a2 s² + a1 s + 1``: the time constants (T3 ≤ T4, s) when
    the poles are real, else the natural frequency (rad/s) and damping.

    Parameters
    ----------
    a1 : float
        T3 + T4 (s).
    a2 : float
        T3·T4 (s²).

    Returns
    -------
    tuple
        ``(T3, T4, None, None)`` or ``(None, None, wn, zeta)``.
    """
    disc = a1 * a1 - 4.0 * a2
    if disc >= 0.0:
        r = math.sqrt(disc)
        return 0.5 * (a1 - r), 0.5 * (a1 + r), None, None
    return None, None, 1.0 / math.sqrt(a2), a1 / (2.0 * math.sqrt(a2))


def _gradients(k: float, a1: float, a2: float) -> dict[str, tuple[float, np.ndarray, bool]]:
    """Each key's value, its gradient in ``(k, a1, a2)`` and whether its interval is
    symmetric in the logarithm."""
    t3, t4, wn, zeta = split_of(a1, a2)
    out = {
        "k": (k, np.array([1.0, 0.0, 0.0]), False),
        "T3_plus_T4": (a1, np.array([0.0, 1.0, 0.0]), False),
        "T3_times_T4": (a2, np.array([0.0, 0.0, 1.0]), True),
    }
    if t3 is not None:
        r = max(t4 - t3, 1e-300)
        out["T3"] = (t3, np.array([0.0, 0.5 * (1.0 - a1 / r), 1.0 / r]), True)
        out["T4"] = (t4, np.array([0.0, 0.5 * (1.0 + a1 / r), -1.0 / r]), True)
    else:
        out["wn"] = (wn, np.array([0.0, 0.0, -0.5 * a2**-1.5]), True)
        out["zeta"] = (zeta, np.array([0.0, 0.5 / math.sqrt(a2), -0.25 * a1 * a2**-1.5]), False)
    return out


def _interval(value: float, grad: np.ndarray, cov: np.ndarray, t: float, log: bool) -> unc.Interval:
    std = math.sqrt(max(float(grad @ cov @ grad), 0.0))
    if log and value > 0:
        spread = min(t * std / value, 700.0)
        ci = (value * math.exp(-spread), value * math.exp(spread))
    else:
        ci = (value - t * std, value + t * std)
    return unc.Interval(float(value), std, (float(ci[0]), float(ci[1])))


def _hull(a: unc.Interval, b: unc.Interval) -> unc.Interval:
    lo, hi = min(a.ci95[0], b.ci95[0]), max(a.ci95[1], b.ci95[1])
    return unc.Interval(a.value, max(a.std, b.std), (lo, hi))


def from_covariance(
    model: str,
    k: float,
    a1: float,
    a2: float,
    covariances: list[tuple[np.ndarray, int]] | None,
) -> SecondOrder:
    """The form of ``k/(s(a2 s² + a1 s + 1))`` with intervals by the delta method.

    Parameters
    ----------
    model : str
        ``"black-box"`` or ``"grey-box"`` (named in the warnings).
    k : float
        Velocity constant (pot V/s per DAC V).
    a1, a2 : float
        T3 + T4 (s) and T3·T4 (s²), both > 0.
    covariances : list of (ndarray, int), optional
        Covariances of ``(k, a1, a2)`` (3 × 3) with their degrees of freedom; the
        intervals are the hull over them; None for no intervals.

    Returns
    -------
    SecondOrder
        Values, poles and intervals.
    """
    if not (a1 > 0 and a2 > 0):
        raise ValueError(f"T3+T4 and T3*T4 must be > 0, got {a1!r} and {a2!r}")
    t3, t4, wn, zeta = split_of(a1, a2)
    grads = _gradients(k, a1, a2)
    intervals = None
    for cov, dof in covariances or []:
        t = float(scipy.stats.t.ppf(0.975, max(int(dof), 1)))
        these = {
            key: _interval(v, g, np.asarray(cov), t, log) for key, (v, g, log) in grads.items()
        }
        intervals = (
            these
            if intervals is None
            else {key: _hull(intervals[key], these[key]) for key in these}
        )
    return SecondOrder(model, k, a1, a2, t3 is None, t3, t4, wn, zeta, intervals)


def from_uncertainty(model: str, u: unc.ModelUncertainty) -> SecondOrder:
    """The form of a real-pole model whose intervals ``u`` holds (k, T3, T4, T3 + T4,
    T3·T4 as :func:`identification.uncertainty.model_uncertainty` gives them).

    Parameters
    ----------
    model : str
        ``"black-box"`` or ``"grey-box"``.
    u : ModelUncertainty
        The model's intervals.

    Returns
    -------
    SecondOrder
        Values from ``u``, real poles, ``u``'s intervals.
    """
    t3, t4 = sorted((u.T3.value, u.T4.value))
    ivs = {"k": u.k, "T3_plus_T4": u.T3_plus_T4, "T3_times_T4": u.T3_times_T4}
    lo, hi = (u.T3, u.T4) if u.T3.value <= u.T4.value else (u.T4, u.T3)
    ivs.update(T3=lo, T4=hi)
    return SecondOrder(
        model, u.k.value, u.T3_plus_T4.value, u.T3_times_T4.value, False, t3, t4, None, None, ivs
    )


def zoh_model(k: float, a1: float, a2: float, dt: float) -> ArxModel:
    """ZOH sampling of ``k/(s(a2 s² + a1 s + 1))`` as an ARX(3,3,1) model (App. C).

    Parameters
    ----------
    k : float
        Velocity constant (output/s per input).
    a1, a2 : float
        T3 + T4 (s) and T3·T4 (s²).
    dt : float
        Sample interval (s).

    Returns
    -------
    ArxModel
        The sampled model, real or complex poles alike.
    """
    num, den, _ = scipy.signal.cont2discrete(([k], [a2, a1, 1.0, 0.0]), dt, method="zoh")
    num = np.atleast_1d(np.squeeze(num))
    num = np.r_[np.zeros(4 - num.size), num] / den[0]
    return ArxModel(b=num[1:].copy(), a=-(den[1:] / den[0]).copy(), dt=dt)


def blackbox_second_order(form: ThesisForm, assessment: BlackboxAssessment | None) -> SecondOrder:
    """The black-box's form: its assessment's intervals, or the values alone (a reported
    model whose poles are complex has no assessment).

    Parameters
    ----------
    form : ThesisForm
        The reported model's thesis form (eq. 5.1-1).
    assessment : BlackboxAssessment or None
        Its assessment (:func:`identification.assess.assess_blackbox`).

    Returns
    -------
    SecondOrder
        The black-box's second-order form.
    """
    if assessment is not None:
        return from_uncertainty("black-box", assessment.uncertainty)
    if form.T3 is not None:
        return from_covariance("black-box", form.k, form.T3 + form.T4, form.T3 * form.T4, None)
    a2 = 1.0 / form.wn**2
    return from_covariance("black-box", form.k, 2.0 * form.zeta / form.wn, a2, None)


def physical_coefficients(p: JointParameters) -> np.ndarray:
    """``(k, a1, a2)`` of physical parameters (eq. 4.2-1).

    Parameters
    ----------
    p : JointParameters
        A joint's parameters (a grey-box fit's ``fitted``).

    Returns
    -------
    numpy.ndarray
        ``k`` (pot V/s per DAC V), ``a1 = T3 + T4`` (s), ``a2 = T3·T4`` (s²).
    """
    from identification.greybox import linear_form

    lin = linear_form(p)
    quad = lin.denominator
    return np.array([lin.k, quad[1] / quad[2], quad[0] / quad[2]])


def greybox_second_order(gb: GreyboxResult) -> SecondOrder:
    """The grey-box's form from its physical parameters, real whatever its poles.

    With real poles the grey-box's own intervals are used
    (``gb.linear_uncertainty``); with a complex pair the covariances of its parameters at
    the optimum (``gb.covariances``) are carried to ``(k, a1, a2)`` by the delta method
    (central differences of eq. 4.2-1).

    Parameters
    ----------
    gb : GreyboxResult
        The fit.

    Returns
    -------
    SecondOrder
        The grey-box's second-order form.
    """
    from identification.greybox import grey_values, values_of, vector_of
    from twin.modelling.single_joint import with_values

    if gb.linear_uncertainty is not None:
        return from_uncertainty("grey-box", gb.linear_uncertainty)
    k, a1, a2 = physical_coefficients(gb.fitted)
    phi = vector_of(grey_values(gb.fitted))

    def g(p: np.ndarray) -> np.ndarray:
        return physical_coefficients(with_values(gb.fitted, values_of(p)))

    h = 1e-6
    grad = np.column_stack([(g(phi + h * e) - g(phi - h * e)) / (2 * h) for e in np.eye(phi.size)])
    covs = [(grad @ c @ grad.T, dof) for c, dof in gb.covariances]
    return from_covariance("grey-box", float(k), float(a1), float(a2), covs)

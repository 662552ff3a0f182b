"""Output-error refinement of an identified model (thesis §4.7, eq. 4.7-4; eq. 5.2-5).

* :func:`refine_output_error` — minimises the sum of squared output errors
  (:func:`identification.validate.output_error`) from the least-squares estimate (the
  thesis used steepest descent and found a ~2% change; here
  ``scipy.optimize.least_squares``, trust-region reflective) and reports how far each
  parameter moved.
* :func:`refine_integrator_model` — the same output-error fit inside the thesis's model
  class (eq. 5.2-5): ``G(s) = k/(s(T3 s + 1)(T4 s + 1))`` sampled with a zero-order hold
  (:func:`zoh_integrator_model`), so the result always has a real ZOH pre-image. Used
  when the free ARX fit lands on poles with none (friction and quantisation can put a
  fast pole on the negative real axis). Option ``coulomb=True`` adds a Coulomb-friction
  nuisance parameter (see below).
  Option ``error="increments"`` fits the output error of the sampled increments
  ``Δy_k = y_{k+1} − y_k`` instead (see below).
* :func:`motion_sign` — the sign of the joint's motion over each hold interval, from the
  measured output.

Decision (the increment output error, ``error="increments"``): for an integrating plant
the position-domain output error of eq. 4.7-4 adds up every small error in the joint's
speed — a gain slightly off, the dead-space's loss of drive at each reversal — into a
drift that grows over the record, and the fit then bends the poorly determined split
between T3 and T4 to follow that drift. The output error of the increments,
``Δy − Δŷ`` with ``ŷ`` simulated from rest on the input alone, is the same model's output
error for the joint's sampled velocity: a speed error costs what it costs where it
happens and is not carried on. The record must start at rest (the experiment waits for
that, :mod:`identification.experiment`).

Decision (the Coulomb nuisance term, a standard grey-box practice): dry friction acts on
the moving joint as a drive offset of constant size opposing the motion, so the model
becomes ``y = G(z)·(x − f·s)`` with ``s_k = sign(y_{k+1} − y_k)`` (the direction moved
while ``x_k`` was held; 0 when the sampled output did not change, i.e. the joint was
stuck) and ``f`` (input codes) fitted with k, T3, T4. Without it the fit explains the
friction's drive loss at every PRBS reversal by the dynamics, and the fast time constant
absorbs it. ``s`` is computed from the measured output, so the fit is output error in k,
T3, T4 with a measured nuisance regressor, not a pure output-error model; ``f`` is
reported.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.optimize

from identification.arx import ArxModel
from identification.validate import check_initial, fit_percent, output_error, simulate
from records import Record

__all__ = [
    "OutputErrorRefinement",
    "refine_output_error",
    "zoh_integrator_model",
    "refine_integrator_model",
    "motion_sign",
]


@dataclass
class OutputErrorRefinement(Record):
    """Result of :func:`refine_output_error`.

    ``change_percent[i]`` is ``100·(θ_i,OE − θ_i,LS)/|θ_i,LS|``; ``max_change_percent``
    is the largest magnitude; ``norm_change_percent`` is ``100·‖Δθ‖/‖θ_LS‖``.
    """

    start: ArxModel
    model: ArxModel
    fit_before_percent: float
    fit_after_percent: float
    change_percent: np.ndarray
    max_change_percent: float
    norm_change_percent: float
    evaluations: int
    converged: bool
    structure: str = "arx"
    coulomb_codes: float | None = None
    increment_fit_percent: float | None = None

    json_omit = ("start",)
    json_lists = ("change_percent",)
    json_order = (
        "structure",
        "coulomb_codes",
        "increment_fit_percent",
        "fit_before_percent",
        "fit_after_percent",
        "change_percent",
        "max_change_percent",
        "norm_change_percent",
        "evaluations",
        "converged",
        "model",
    )


def refine_output_error(
    model: ArxModel,
    x: np.ndarray,
    y: np.ndarray,
    *,
    initial: str = "record",
    max_evaluations: int = 200,
) -> OutputErrorRefinement:
    """Minimise ``Σ (y − ŷ(θ))²`` starting from ``model`` (normally the LS estimate).

    Parameters
    ----------
    model : ArxModel
        The start (input and output in the record's units, codes here).
    x, y, initial
        As for :func:`identification.validate.output_error`.
    max_evaluations : int
        Most residual evaluations the solver may make.

    Returns
    -------
    OutputErrorRefinement
        The refined model, the fits before and after (%) and each parameter's change (%).
    """
    check_initial(initial)
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    nb = len(model.b)
    theta0 = model.theta
    scale = np.where(theta0 != 0.0, np.abs(theta0), 1.0)
    big = 1e6 * (np.abs(y).max() + 1.0)

    def make(theta: np.ndarray) -> ArxModel:
        return ArxModel(b=theta[:nb].copy(), a=theta[nb:].copy(), dt=model.dt, nk=model.nk)

    def residual(u: np.ndarray) -> np.ndarray:
        with np.errstate(all="ignore"):
            err = output_error(make(u * scale), x, y, initial=initial)
        return _bounded(err, big)

    sol = scipy.optimize.least_squares(
        residual, theta0 / scale, method="trf", x_scale="jac", max_nfev=max_evaluations
    )
    refined = make(sol.x * scale)
    return _refinement(model, refined, (x, x, y), initial=initial, sol=sol)


def _bounded(err: np.ndarray, big: float) -> np.ndarray:
    """``err`` with non-finite values and magnitudes beyond ``big`` replaced by ``±big``: an
    unstable trial model costs much but keeps the least-squares solver's arithmetic finite.
    A vector already within ±big (no NaN passes the test) is returned as it is: what the
    replacement would return, without its copies."""
    if err.size and np.abs(err).max() <= big:
        return err
    return np.clip(np.nan_to_num(err, nan=big, posinf=big, neginf=-big), -big, big)


def _refinement(
    start: ArxModel,
    refined: ArxModel,
    record: tuple[np.ndarray, np.ndarray, np.ndarray],
    *,
    initial: str,
    sol: scipy.optimize.OptimizeResult,
    **extra,
) -> OutputErrorRefinement:
    """The report of a refinement from ``start`` to ``refined``: how far each parameter moved
    (per cent of its start value, of 1 where that is 0) and how the fit changed.

    ``record`` is ``(x, x_refined, y)``: the input ``start`` is simulated with, the input
    ``refined`` is simulated with (the same unless the fit changed the drive) and the
    measured output; ``initial`` the simulations' start (:func:`simulate`)."""
    x, x_refined, y = record
    fit_before_percent = fit_percent(y, simulate(start, x, y, initial=initial))
    fit_after_percent = fit_percent(y, simulate(refined, x_refined, y, initial=initial))
    theta0 = start.theta
    scale = np.where(theta0 != 0.0, np.abs(theta0), 1.0)
    change = 100.0 * (refined.theta - theta0) / scale
    return OutputErrorRefinement(
        start=start,
        model=refined,
        fit_before_percent=fit_before_percent,
        fit_after_percent=fit_after_percent,
        change_percent=change,
        max_change_percent=float(np.max(np.abs(change))),
        norm_change_percent=float(
            100.0 * np.linalg.norm(refined.theta - theta0) / np.linalg.norm(theta0)
        ),
        evaluations=int(sol.nfev),
        converged=bool(sol.success),
        **extra,
    )


def zoh_integrator_model(k: float, t3: float, t4: float, dt: float) -> ArxModel:
    """ZOH sampling of ``k/(s(T3 s + 1)(T4 s + 1))`` as an ARX(3,3,1) model (exact).

    From the step response ``y(t) = k[t − (T3+T4) + (T3² e^{−t/T3} − T4² e^{−t/T4})/(T3−T4)]``:
    ``G(z) = k[T/(z−1) − (T3+T4) + (T3²(z−1)/(z−c3) − T4²(z−1)/(z−c4))/(T3−T4)]`` with
    ``c_i = e^{−T/T_i}``. Equal time constants are separated by 1e-7 relative.

    Parameters
    ----------
    k : float
        Velocity constant (output units per input unit per second).
    t3, t4 : float
        Time constants (s), > 0.
    dt : float
        Sample interval (s), > 0.

    Returns
    -------
    ArxModel
        The sampled model, ``nk = 1``.
    """
    if not (t3 > 0 and t4 > 0 and dt > 0):
        raise ValueError(f"T3, T4 and dt must be > 0, got {t3}, {t4}, {dt}")
    if abs(t3 - t4) < 1e-7 * max(t3, t4):
        t4 = t3 * (1 + 1e-7)
    c3, c4 = np.exp(-dt / t3), np.exp(-dt / t4)
    # The products (z − c3)(z − c4), (z − 1)(z − c3)(z − c4) and (z − 1)²(z − c_i) written
    # out term by term: each coefficient the sum np.polymul forms (from +0, hence + 0.0).
    p34 = np.array([1.0, -c4 - c3, c3 * c4]) + 0.0
    den = np.array([1.0, p34[1] - 1.0, p34[2] - p34[1], -p34[2]]) + 0.0
    q4 = np.array([1.0, -c4 - 2.0, 2.0 * c4 + 1.0, -c4]) + 0.0
    q3 = np.array([1.0, -c3 - 2.0, 2.0 * c3 + 1.0, -c3]) + 0.0
    num = np.r_[0.0, dt * p34] - (t3 + t4) * den
    num = num + t3**2 / (t3 - t4) * q4
    num = k * (num - t4**2 / (t3 - t4) * q3)
    return ArxModel(b=num[1:].copy(), a=-den[1:].copy(), dt=dt)


def refine_integrator_model(
    x: np.ndarray,
    y: np.ndarray,
    dt: float,
    *,
    start: tuple[float, float, float],
    initial: str = "record",
    reference: ArxModel | None = None,
    max_evaluations: int = 200,
    coulomb: bool = False,
    error: str = "output",
) -> OutputErrorRefinement:
    """Output-error fit of ``k/(s(T3 s+1)(T4 s+1))`` (ZOH-sampled) from ``start``.

    Parameters
    ----------
    x, y : numpy.ndarray
        The record's input and measured output.
    dt : float
        Sample interval (s).
    start : tuple of float
        Initial ``(k, T3, T4)``, k in output units per input unit per second, T3, T4 in s.
    initial : str
        The simulation's start, as :func:`identification.validate.simulate`.
    reference : ArxModel, optional
        The model the change is measured from (normally the LS estimate); default the start.
    max_evaluations : int
        Most residual evaluations the solver may make.
    coulomb : bool
        Fit the drive as ``x − f·motion_sign(y)`` with the Coulomb level ``f`` (input
        codes, started at 0) as a nuisance parameter; reported as ``coulomb_codes``.
    error : str
        ``"output"``: the output error ``y − ŷ`` (eq. 4.7-4, ``initial`` as given);
        ``"increments"``: the output error of the increments ``Δy − Δŷ``, ``ŷ`` simulated
        from rest (module docstring). ``fit_after_percent`` is the position-domain fit
        either way; ``increment_fit_percent`` is reported beside it.

    Returns
    -------
    OutputErrorRefinement
        The fit (an ARX(3,3,1) with a real ZOH pre-image), its fits and change (%).
    """
    check_initial(initial)
    x, y = _integrator_record(x, y, error)
    dy = np.diff(y)
    sgn = motion_sign(y) if coulomb else np.zeros_like(x)
    p0 = _integrator_start(start, coulomb)
    big = 1e6 * (np.abs(y).max() + 1.0)

    def make(p: np.ndarray) -> ArxModel:
        return zoh_integrator_model(p[0], np.exp(p[1]), np.exp(p[2]), dt)

    def drive(p: np.ndarray) -> np.ndarray:
        return x - p[3] * sgn if coulomb else x

    def residual(p: np.ndarray) -> np.ndarray:
        with np.errstate(all="ignore"):
            if error == "increments":
                err = dy - np.diff(simulate(make(p), drive(p), initial="zero"))
            else:
                err = output_error(make(p), drive(p), y, initial=initial)
        return _bounded(err, big)

    sol = scipy.optimize.least_squares(
        residual, p0, method="trf", x_scale="jac", max_nfev=max_evaluations
    )
    refined = make(sol.x)
    u_fit = drive(sol.x)
    ref = reference if reference is not None else make(p0)
    return _refinement(
        ref,
        refined,
        (x, u_fit, y),
        initial=initial,
        sol=sol,
        structure=("zoh-integrator+coulomb" if coulomb else "zoh-integrator")
        + ("/increments" if error == "increments" else ""),
        coulomb_codes=float(sol.x[3]) if coulomb else None,
        increment_fit_percent=fit_percent(dy, np.diff(simulate(refined, u_fit, initial="zero"))),
    )


def _integrator_record(x: np.ndarray, y: np.ndarray, error: str) -> tuple[np.ndarray, np.ndarray]:
    """The record as floats, refused for an unknown ``error`` or too short an increment fit."""
    if error not in ("output", "increments"):
        raise ValueError(f"error must be 'output' or 'increments', got {error!r}")
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if error == "increments" and x.size < 8:
        raise ValueError(f"too few samples for an increment fit: {x.size} given, need 8")
    return x, y


def _integrator_start(start: tuple[float, float, float], coulomb: bool) -> np.ndarray:
    """The fit's parameter vector ``[k, ln T3, ln T4(, f = 0)]`` at ``start``."""
    k0, t30, t40 = (float(v) for v in start)
    if not (t30 > 0 and t40 > 0 and np.isfinite(k0)):
        raise ValueError(f"start must be (k, T3 > 0, T4 > 0), got {start!r}")
    return np.array([k0, np.log(t30), np.log(t40)] + ([0.0] if coulomb else []))


def motion_sign(y: np.ndarray) -> np.ndarray:
    """``s_k = sign(y_{k+1} − y_k)``, the direction moved while input ``k`` was held.

    0 where the sampled output did not change (the joint stuck) and for the last sample.

    Parameters
    ----------
    y : numpy.ndarray
        The measured output, at least 2 samples.

    Returns
    -------
    numpy.ndarray
        −1, 0 or +1 per sample.
    """
    y = np.asarray(y, dtype=float)
    if y.ndim != 1 or y.size < 2:
        raise ValueError(f"y must be a 1-D record of at least 2 samples, got shape {y.shape}")
    return np.r_[np.sign(np.diff(y)), 0.0]

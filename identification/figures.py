"""One joint's identification as Rerun entities, as Figs 4.7-1 and 4.7-2 show it (thesis §4.7).

The excitation, the measured and modelled outputs, the errors (eq. 4.7-4), the RLS
parameter and covariance histories (Fig. 4.7-1), the residual tests and, when given, the
grey-box's output and the arm's motion, logged to a :class:`viz.recording.Recording`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from identification.result import IdentificationResult
from identification.uncertainty import ResidualAnalysis
from twin.labmaster import CODES_PER_VOLT

if TYPE_CHECKING:
    from viz.recording import Recording

__all__ = ["log_to_recording"]


def log_to_recording(
    result: IdentificationResult, rec: Recording, prefix: str | None = None, model=None
) -> None:
    """Log a result to a :class:`viz.recording.Recording` (as Figs 4.7-1 and 4.7-2 show it).

    Entities under ``identification/<joint>/``: ``excitation_v``, ``measured_v``,
    ``modelled_v`` (refined model) and ``modelled_rls_v``, ``equation_error_v`` (RLS
    a-priori), ``output_error_v``, ``theta/<name>`` (the RLS histories, Fig. 4.7-1) and
    ``p_diag/<name>`` (log10 of P's diagonal); with an assessment the residual tests as
    ``residuals/autocorrelation``, ``residuals/autocorrelation_bound``,
    ``residuals/cross_correlation`` and ``residuals/cross_correlation_bound`` against the
    lag in seconds (lag × T on the time axis: the Recording's one timeline); with a
    grey-box fit ``modelled_greybox_v``; with the result's ``motion`` and the twin's
    ``model`` (a MuJoCo ``MjModel``, from the caller) the 3D arm in the §4.5 fixture as
    ``arm`` (without ``model`` the motion is not drawn).

    Parameters
    ----------
    result : IdentificationResult
        One joint's identification.
    rec : Recording
        Where to log (anything with the Recording's ``series`` and ``log_arm``).
    prefix : str, optional
        The entities' root; default ``identification/<joint>``.
    model : mujoco.MjModel, optional
        The twin's model, to draw the arm's motion.

    Returns
    -------
    None
        Values in V (codes / :data:`twin.labmaster.CODES_PER_VOLT`) against time in s.
    """
    base = prefix or f"identification/{result.joint}"
    record = result.record
    t = record.times_s
    scale = 1.0 / CODES_PER_VOLT
    rec.series(f"{base}/excitation_v", t, record.input_v)
    rec.series(f"{base}/measured_v", t, record.output_v)
    rec.series(f"{base}/modelled_v", t, result.validation.simulated * scale)
    rec.series(f"{base}/modelled_rls_v", t, result.validation_rls.simulated * scale)
    rec.series(f"{base}/equation_error_v", t, result.rls.equation_error * scale)
    rec.series(f"{base}/output_error_v", t, result.validation.output_error * scale)
    names = ["B1", "B2", "B3", "A1", "A2", "A3"]
    th_t = result.rls.sample_index * record.sample_interval_s
    for i, name in enumerate(names):
        rec.series(f"{base}/theta/{name}", th_t, result.rls.theta_history[:, i])
        pd = np.log10(np.maximum(result.rls.p_diag_history[:, i], 1e-300))
        rec.series(f"{base}/p_diag/{name}", th_t, pd, name=f"log10 P[{name}]")
    if result.greybox is not None:
        rec.series(f"{base}/modelled_greybox_v", t, result.greybox.simulated * scale)
    if result.assessment is not None:
        _log_residuals(rec, f"{base}/residuals", result.assessment.residuals, result.dt)
    if result.motion is not None and model is not None:
        rec.log_arm(model, result.motion.times_s, result.motion.qpos, entity=f"{base}/arm")


def _log_residuals(rec: Recording, base: str, r: ResidualAnalysis, dt: float) -> None:
    """MATLAB ``resid``'s two plots as series against lag × T (s), with the 99 % bounds."""
    lag_s, cross_s = r.lags * dt, r.cross_lags * dt
    rec.series(f"{base}/autocorrelation", lag_s, r.autocorrelation, points=True)
    rec.series(f"{base}/autocorrelation_bound", lag_s, np.full(lag_s.size, r.bound))
    rec.series(f"{base}/cross_correlation", cross_s, r.cross_correlation, points=True)
    rec.series(f"{base}/cross_correlation_bound", cross_s, np.full(cross_s.size, r.bound))

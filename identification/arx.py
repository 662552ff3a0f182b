"""ARX(3,3,1) estimation in the thesis's parametrisation (thesis §4.3, SYSID3 in App. D).

The model is eq. 4.3-8,

    y_k = B1 x_{k−1} + B2 x_{k−2} + B3 x_{k−3} + A1 y_{k−1} + A2 y_{k−2} + A3 y_{k−3} + e_k,

that is ``G(z) = (B1 z⁻¹ + B2 z⁻² + B3 z⁻³)/(1 − A1 z⁻¹ − A2 z⁻² − A3 z⁻³)`` (eq. 4.6-1),
with θ = [B1, B2, B3, A1, A2, A3] and regressor ``H_k = [x_{k−1}, x_{k−2}, x_{k−3},
y_{k−1}, y_{k−2}, y_{k−3}]`` (eqs 4.3-9, 4.3-18). Orders ``na``, ``nb`` and the delay
``nk`` may be changed; the thesis's (3, 3, 1) is the default.

* :func:`least_squares` solves eq. 4.3-14 (θ = (HᵀH)⁻¹HᵀY) with an orthogonal solver.
* :func:`recursive_least_squares` is SYSID3's loop: ``K = P Hᵀ/(δ + H P Hᵀ)``,
  ``P ← (P − K H P)/δ``, ``e = y − H θ`` (the a-priori equation error SYSID3 stores in
  ``C(M)``), ``θ ← θ + K e``, from θ0 (a scalar for every element, as SYSID3's
  ``THETA0``, or a vector) and ``P0 = p·I``; the window factor δ (0 < δ ≤ 1) is
  SYSID3's ``DELTA`` (δ = 1: ordinary RLS, eqs 4.3-15..17). Histories of θ and of
  P's diagonal and every equation error are kept. By default the identical sequence
  θ_k, P_k is computed in information form (``P_k⁻¹ = δ P_{k−1}⁻¹ + H_kᵀH_k``, the
  Sherman–Morrison equivalent of SYSID3's update) vectorised over the record; the
  literal loop is ``method="covariance"``. Decision and evidence: on a 4095-sample
  PRBS record the information form agrees with batch least squares (δ = 1) and with
  exponentially weighted least squares solved directly (δ = 0.98) to round-off, while the
  literal loop drifts away from them at δ < 1 (round-off growing as δ⁻ᵏ in weakly
  excited directions); it is also faster (the bench times both).

Decisions: the regressors are built from samples ``k = n..N−1`` (0-based; ``n = max(na,
nb+nk−1)``), as SYSID3's ``DO 80 M=4,N``. Bad data raise :class:`ValueError`: fewer than
twice as many equations as parameters, non-finite samples, or regressors whose
column-scaled condition number exceeds 1e10 (an input that does not excite the plant,
e.g. a constant, gives identical input columns).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from records import Record

if TYPE_CHECKING:
    import control

__all__ = [
    "ArxModel",
    "RlsResult",
    "checked_records",
    "regressors",
    "least_squares",
    "recursive_least_squares",
    "rls_step",
    "MAX_CONDITION",
]

#: Largest column-scaled condition number of the regressor matrix accepted as exciting.
MAX_CONDITION = 1e10


@dataclass(frozen=True)
class ArxModel(Record):
    """An ARX model in the thesis's sign convention.

    Attributes
    ----------
    b
        Numerator parameters B1..B_nb (input x_{k−nk}..x_{k−nk−nb+1}).
    a
        Denominator parameters A1..A_na (the model adds ``+A_i y_{k−i}``).
    dt
        Sampling interval, s.
    nk
        Input delay in samples (≥ 1).
    """

    b: np.ndarray
    a: np.ndarray
    dt: float
    nk: int = 1

    @property
    def theta(self) -> np.ndarray:
        """θ = [B1..B_nb, A1..A_na] (eq. 4.3-8)."""
        return np.concatenate([self.b, self.a])

    @property
    def order(self) -> int:
        """Number of past samples the model needs, ``max(na, nb + nk − 1)``."""
        return max(len(self.a), len(self.b) + self.nk - 1)

    def filter_coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """``(num, den)`` in powers of z⁻¹ (for ``scipy.signal.lfilter``)."""
        n = self.order
        num = np.zeros(n + 1)
        num[self.nk : self.nk + len(self.b)] = self.b
        den = np.zeros(n + 1)
        den[0] = 1.0
        den[1 : 1 + len(self.a)] = -self.a
        return num, den

    def tf(self) -> control.TransferFunction:
        """The model as a discrete ``control.TransferFunction`` (positive powers of z).

        python-control is imported here, where a transfer function is made: the
        identification's own arithmetic runs on :meth:`filter_coefficients`
        (docs/decisions.md#control-where-a-model-leaves).
        """
        import control

        num, den = self.filter_coefficients()
        # Multiplying by z**n turns the z⁻¹ coefficients into descending powers of z.
        return control.tf(num, den, self.dt)

    @property
    def num(self) -> np.ndarray:
        """Numerator in descending powers of z (:meth:`filter_coefficients`)."""
        return self.filter_coefficients()[0]

    @property
    def den(self) -> np.ndarray:
        """Denominator in descending powers of z (:meth:`filter_coefficients`)."""
        return self.filter_coefficients()[1]

    #: JSON: θ as B and A, then num/den in descending powers of z.
    json_rename = {"b": "B", "a": "A"}
    json_lists = ("b", "a")
    json_order = ("dt", "nk", "B", "A")
    derived = ("num", "den")


@dataclass
class RlsResult(Record):
    """The outcome of :func:`recursive_least_squares`.

    Attributes
    ----------
    model
        The final estimate.
    theta_history
        θ after each update, shape ``(n_updates, n_params)``.
    p_diag_history
        P's diagonal after each update, same shape.
    equation_error
        A-priori equation error ``y_k − H_k θ_{k−1}`` for every sample; the first
        ``order`` entries are zero, as SYSID3 sets ``C(1..3) = 0``.
    p_final
        The final P matrix.
    sample_index
        Index (0-based) into the record of the sample used by each update.
    window
        δ used.
    """

    model: ArxModel
    theta_history: np.ndarray
    p_diag_history: np.ndarray
    equation_error: np.ndarray
    p_final: np.ndarray
    sample_index: np.ndarray
    window: float
    extra: dict = field(default_factory=dict)

    @property
    def updates(self) -> int:
        """Number of updates made."""
        return int(self.theta_history.shape[0])

    @property
    def p_diag_final(self) -> np.ndarray:
        """The final P's diagonal."""
        return np.diag(self.p_final)

    #: JSON: the final values, not the histories.
    json_omit = ("theta_history", "p_diag_history", "equation_error", "p_final",
                 "sample_index", "extra")  # fmt: skip
    derived = ("updates", "p_diag_final")


def _check_orders(na: int, nb: int, nk: int) -> None:
    for name, value, low in (("na", na, 0), ("nb", nb, 1), ("nk", nk, 1)):
        if isinstance(value, bool) or int(value) != value or value < low:
            raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")


def checked_records(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """An input and an output record as float arrays, refused unless 1-D, of equal
    length and finite (every estimator's first check).

    Parameters
    ----------
    x, y
        Input and output records (codes or volts).

    Returns
    -------
    tuple of numpy.ndarray
        ``x`` and ``y`` as float arrays, in their units.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.ndim != 1 or y.ndim != 1:
        raise ValueError("the input and output records must be 1-D arrays")
    if x.shape != y.shape:
        raise ValueError(
            f"the input and output records must be of equal length, got {x.size} and {y.size}"
        )
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        bad = int(np.count_nonzero(~np.isfinite(x)) + np.count_nonzero(~np.isfinite(y)))
        raise ValueError(f"the input and output records must be finite; {bad} samples are not")
    return x, y


def regressors(
    x: np.ndarray, y: np.ndarray, na: int = 3, nb: int = 3, nk: int = 1
) -> tuple[np.ndarray, np.ndarray]:
    """The regressor matrix H and target vector Y of eq. 4.3-9.

    Row ``j`` is ``[x_{k−nk}..x_{k−nk−nb+1}, y_{k−1}..y_{k−na}]`` for ``k = n + j``.
    """
    _check_orders(na, nb, nk)
    x, y = checked_records(x, y)
    n = max(na, nb + nk - 1)
    rows = x.size - n
    params = na + nb
    if rows < 2 * params:
        raise ValueError(
            f"too few samples: {x.size} given, at least {n + 2 * params} needed for "
            f"ARX({na},{nb},{nk}) (twice as many equations as parameters)"
        )
    cols = [x[n - nk - i : x.size - nk - i] for i in range(nb)]
    cols += [y[n - 1 - i : y.size - 1 - i] for i in range(na)]
    return np.column_stack(cols), y[n:].copy()


def _check_excitation(h: np.ndarray) -> None:
    norms = np.linalg.norm(h, axis=0)
    if np.any(norms == 0.0):
        raise ValueError(
            "regressors are rank-deficient: a column is identically zero "
            "(the input does not excite the plant or the output never moves)"
        )
    # Singular values of the column-scaled H from its small R factor (QR is cheaper than
    # an SVD of the tall matrix and equally accurate).
    r_factor = np.linalg.qr(h / norms, mode="r")
    sv = np.linalg.svd(r_factor, compute_uv=False)
    cond = sv[0] / sv[-1] if sv[-1] > 0 else np.inf
    if not cond <= MAX_CONDITION:
        raise ValueError(
            f"regressors are rank-deficient (scaled condition number {cond:.3g} > "
            f"{MAX_CONDITION:.0e}): the input does not excite the plant persistently"
        )


def _check_dt(dt: float) -> float:
    dt = float(dt)
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a finite sampling interval > 0 s, got {dt!r}")
    return dt


def least_squares(
    x: np.ndarray, y: np.ndarray, dt: float, na: int = 3, nb: int = 3, nk: int = 1
) -> ArxModel:
    """Batch least-squares ARX estimate, eq. 4.3-14.

    Parameters
    ----------
    x, y
        Input and output records (equal length; codes or volts).
    dt
        Sampling interval, s.
    """
    dt = _check_dt(dt)
    h, target = regressors(x, y, na, nb, nk)
    _check_excitation(h)
    norms = np.linalg.norm(h, axis=0)
    theta, *_ = np.linalg.lstsq(h / norms, target, rcond=None)
    theta = theta / norms
    return ArxModel(b=theta[:nb].copy(), a=theta[nb:].copy(), dt=dt, nk=nk)


class _RlsInputs(NamedTuple):
    """One recursive least-squares run: regressors, targets, window δ, θ0, P0 = p0·I and
    the progress callback."""

    h: np.ndarray
    y: np.ndarray
    window: float
    theta0: np.ndarray
    p0: float
    progress: Callable[[float, float], None] | None


def _rls_information(run: _RlsInputs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """θ_k and diag(P_k) for every k from the information form, in blocks.

    Within a block starting at ``s`` with carried ``M_{s−1}``:
    ``M_j = δ^{j−s} [δ M_{s−1} + Σ_{i=s..j} δ^{−(i−s)} h_i h_iᵀ]`` (and likewise r_j),
    so a cumulative sum gives every M_j; blocks keep ``δ^{−(i−s)}`` below e^200.
    Columns are scaled by their norms so the 6×6 solves are well conditioned.
    """
    h, y, window, theta0, p0, progress = run
    rows, params = h.shape
    norms = np.linalg.norm(h, axis=0)
    hs = h / norms
    m_prev = np.eye(params) / p0 / np.outer(norms, norms)
    r_prev = theta0 / p0 / norms
    m_all = np.empty((rows, params, params))
    r_all = np.empty((rows, params))
    log_inv = -np.log(window)
    block = rows if log_inv == 0.0 else max(1, int(200.0 / log_inv))
    for s in range(0, rows, block):
        e = min(rows, s + block)
        hb = hs[s:e]
        idx = np.arange(e - s)
        grow = np.exp(idx * log_inv)
        cm = np.cumsum(hb[:, :, None] * hb[:, None, :] * grow[:, None, None], axis=0)
        cr = np.cumsum(hb * (y[s:e] * grow)[:, None], axis=0)
        shrink = np.exp(-idx * log_inv)
        m_all[s:e] = (window * m_prev + cm) * shrink[:, None, None]
        r_all[s:e] = (window * r_prev + cr) * shrink[:, None]
        m_prev = m_all[e - 1]
        r_prev = r_all[e - 1]
        if progress is not None:
            progress(e, rows)
    try:
        # M = L Lᵀ; L⁻¹ by batched forward substitution (6 vector steps), then
        # P = L⁻ᵀ L⁻¹ and θ = L⁻ᵀ (L⁻¹ r): several times faster than batched inv/solve.
        low = np.linalg.cholesky(m_all)
        linv = np.zeros_like(low)
        eye = np.eye(params)
        for i in range(params):
            acc = eye[i] - np.einsum("nk,nkj->nj", low[:, i, :i], linv[:, :i, :])
            linv[:, i, :] = acc / low[:, i, i][:, None]
        u = np.einsum("nij,nj->ni", linv, r_all)
        theta = np.einsum("nij,ni->nj", linv, u) / norms
        pdiag = np.einsum("nij,nij->nj", linv, linv) / norms**2
        p_last = linv[-1].T @ linv[-1]
    except np.linalg.LinAlgError:
        theta = np.linalg.solve(m_all, r_all[:, :, None])[:, :, 0] / norms
        p_scaled = np.linalg.inv(m_all)
        pdiag = np.diagonal(p_scaled, axis1=1, axis2=2) / norms**2
        p_last = p_scaled[-1]
    p_final = p_last / np.outer(norms, norms)
    return theta, pdiag, p_final


def _rls_covariance(run: _RlsInputs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """SYSID3's loop: K = P hᵀ/(δ + h P hᵀ), P ← (P − K h P)/δ, θ ← θ + K e."""
    h, y, window, theta0, p0, progress = run
    rows, params = h.shape
    p = np.eye(params) * p0
    th = theta0.astype(float).copy()
    theta_hist = np.empty((rows, params))
    pdiag_hist = np.empty((rows, params))
    inv_window = 1.0 / window
    for j in range(rows):
        rls_step(th, p, h[j], float(y[j]), window, inv_window)
        theta_hist[j] = th
        pdiag_hist[j] = np.diagonal(p)
        if progress is not None and (j + 1) % 512 == 0:
            progress(j + 1, rows)
    if progress is not None:
        progress(rows, rows)
    return theta_hist, pdiag_hist, p


def rls_step(
    theta: np.ndarray,
    p: np.ndarray,
    h: np.ndarray,
    y: float,
    window: float = 1.0,
    inv_window: float | None = None,
) -> float:
    """One update of SYSID3's loop, in place: ``K = P hᵀ/(δ + h P hᵀ)``, ``P ← (P − K h P)/δ``,
    ``θ ← θ + K e`` (eqs 4.3-15..17 with the window factor δ).

    Parameters
    ----------
    theta, p
        The estimate and its P matrix, updated in place.
    h, y
        The regressor row and the new sample.
    window, inv_window
        δ (0 < δ ≤ 1) and 1/δ (computed when None).

    Returns
    -------
    float
        The a-priori equation error ``e = y − h θ``.
    """
    ph = p @ h
    k = ph / (window + h @ ph)
    e = y - h @ theta
    p -= np.outer(k, ph)  # H P = (P H)ᵀ for the symmetric P
    if window != 1.0:
        p *= inv_window if inv_window is not None else 1.0 / window
    theta += k * e
    return float(e)


def recursive_least_squares(
    x: np.ndarray,
    y: np.ndarray,
    dt: float,
    *,
    window: float = 1.0,
    theta0: float | np.ndarray = 0.0,
    p0: float = 100.0,
    na: int = 3,
    nb: int = 3,
    nk: int = 1,
    method: str = "information",
    progress: Callable[[float, float], None] | None = None,
) -> RlsResult:
    """SYSID3's recursive least squares with window factor δ.

    Parameters
    ----------
    x, y
        Input and output records.
    dt
        Sampling interval, s.
    window
        δ, 0 < δ ≤ 1 (1: no forgetting).
    theta0
        Initial θ: a scalar used for every element (SYSID3) or a vector of ``na + nb``.
    p0
        Initial P = p0·I, p0 > 0 (thesis §4.7: 100).
    method
        ``"information"`` (default): the same estimates computed in information form,
        ``M_k = δ M_{k−1} + H_kᵀH_k``, ``θ_k = M_k⁻¹ r_k``, vectorised over the record;
        ``"covariance"``: SYSID3's loop literally (covariance form, one update per
        sample). Both give θ_k and P_k = M_k⁻¹ for every k; the information form has no
        loop in Python over the samples and does not drift when δ < 1 (the covariance
        form's round-off grows as δ⁻ᵏ in weakly excited directions).
    progress
        Optional ``progress(done, total)`` callback.
    """
    dt = _check_dt(dt)
    window = float(window)
    if not (np.isfinite(window) and 0.0 < window <= 1.0):
        raise ValueError(f"window must satisfy 0 < window <= 1, got {window!r}")
    p0 = float(p0)
    if not (np.isfinite(p0) and p0 > 0.0):
        raise ValueError(f"p0 must be a finite number > 0, got {p0!r}")
    h_all, target = regressors(x, y, na, nb, nk)
    _check_excitation(h_all)
    params = na + nb
    theta_init = np.broadcast_to(np.asarray(theta0, dtype=float), (params,)).copy()
    if not np.all(np.isfinite(theta_init)):
        raise ValueError("theta0 must be finite")
    n = max(na, nb + nk - 1)
    solvers = {"information": _rls_information, "covariance": _rls_covariance}
    if method not in solvers:
        raise ValueError(f"method must be 'information' or 'covariance', got {method!r}")
    run = _RlsInputs(h_all, target, window, theta_init, p0, progress)
    theta_hist, pdiag_hist, p_final = solvers[method](run)
    previous = np.vstack([theta_init[None, :], theta_hist[:-1]])
    errors = np.zeros(np.size(x))
    errors[n:] = target - np.einsum("ij,ij->i", h_all, previous)
    th = theta_hist[-1]
    theta = np.asarray(th)
    if not np.all(np.isfinite(theta)):
        raise ValueError("recursive least squares diverged (non-finite parameters)")
    model = ArxModel(b=theta[:nb].copy(), a=theta[nb:].copy(), dt=dt, nk=nk)
    return RlsResult(
        model=model,
        theta_history=theta_hist,
        p_diag_history=pdiag_hist,
        equation_error=errors,
        p_final=p_final,
        sample_index=np.arange(n, n + h_all.shape[0]),
        window=window,
    )

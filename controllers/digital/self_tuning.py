"""A self-tuning regulator: the project's RLS on line, pole placement every sample (§8.2b).

Åström & Wittenmark, *Adaptive Control* (2nd ed., 1995), §3.3 (indirect STR, algorithm
3.2) and *Computer-Controlled Systems* (1997), §10.3 (the RST law) and §9.4 (anti-windup
through the observer polynomial). Per sample ``k``, on one joint:

1. Estimate the ARX model of eq. 4.3-8 (armature volts in, pot volts out) with one update
   of SYSID3's recursive least squares (:func:`identification.arx.rls_step`, window δ):
   ``A(z) = z³ − A1 z² − A2 z − A3``, ``B(z) = B1 z² + B2 z + B3``.
2. Solve the Diophantine equation ``A R + B S = Am Ao`` for ``R = z² + r1 z + r2`` and
   ``S = s0 z² + s1 z + s2`` (a 5×5 Sylvester system); ``T = t0 Ao``, ``t0 = Am(1)/B(1)``
   (unit gain). ``Am``: the closed loop's poles, ``(ω, ζ)`` and ``2ω``, mapped by
   ``z = e^{sT}``; ``Ao``: a double observer pole at ``4ω``.
3. ``Ao v = T r − S y + (Ao − R) u``, ``u = clip(v, −Q, +Q)``: unsaturated this is
   ``R u = T r − S y``, saturated the controller's state follows the applied drive.

The estimator's safeguards (each counted in :attr:`SelfTuningLaw.skipped`): no update
while the a-priori error is below a dead zone of half an ADC code (quantisation is not
information) or the regressor brings nothing new (``h P hᵀ`` ≈ 0); ``P``'s trace held
below its starting value (forgetting cannot blow it up); the last good controller kept
when the new model is not plausible (``B(1)`` of the wrong sign or more
than a factor :data:`GAIN_RANGE` from the prior's ``B(1)``, a pole outside ``|z| ≤ 1.02``, a
Sylvester matrix with a condition number above 1e8, anything non-finite).
"""

from __future__ import annotations

import numpy as np

from controllers.digital.law import Arithmetic, Law
from identification.arx import rls_step
from twin.labmaster import CODES_PER_VOLT

__all__ = ["SelfTuningLaw", "rst_design", "arx_prior", "design_polynomials", "GAIN_RANGE"]

#: A model whose B(1) = B1 + B2 + B3 (the gain per sample of the integrating plant) leaves
#: [prior/GAIN_RANGE, prior·GAIN_RANGE] is not used.
GAIN_RANGE = 5.0
DEAD_ZONE_V = 0.5 / CODES_PER_VOLT


def _poly_from_poles(poles: list[complex]) -> np.ndarray:
    return np.real(np.poly(poles))


def design_polynomials(period_s: float, wn_rad_s: float, zeta: float):
    """``Am`` (degree 3) and ``Ao`` (degree 2) for the sample period (monic, z)."""
    s_pair = wn_rad_s * (-zeta + 1j * np.sqrt(max(0.0, 1.0 - zeta**2)))
    if zeta >= 1.0:
        root = np.sqrt(zeta**2 - 1.0)
        s_poles = [-wn_rad_s * (zeta - root), -wn_rad_s * (zeta + root)]
    else:
        s_poles = [s_pair, np.conj(s_pair)]
    am = _poly_from_poles([np.exp(s * period_s) for s in [*s_poles, -2.0 * wn_rad_s]])
    ao = _poly_from_poles([np.exp(-4.0 * wn_rad_s * period_s)] * 2)
    return am, ao


def arx_prior(plant, period_s: float) -> np.ndarray:
    """θ = [B1, B2, B3, A1, A2, A3] of a continuous plant sampled with a zero-order hold.

    Parameters
    ----------
    plant
        ``control.TransferFunction`` of order 3 (armature V to pot V).
    period_s
        Sample period (s).

    Returns
    -------
    numpy.ndarray
        The ARX parameters of eq. 4.3-8.
    """
    import control

    pd = control.c2d(plant, period_s, "zoh")
    den = np.asarray(pd.den[0][0], dtype=float)
    num = np.asarray(pd.num[0][0], dtype=float) / den[0]
    den = den / den[0]
    if den.size != 4:
        raise ValueError(f"the plant must be of order 3, got {den.size - 1}")
    b = np.r_[np.zeros(3 - num.size + 1), num][-3:] if num.size <= 4 else num[-3:]
    return np.r_[b, -den[1:]]


def rst_design(theta: np.ndarray, am: np.ndarray, ao: np.ndarray):
    """R, S, t0 of the pole placement for the ARX θ = [B1, B2, B3, A1, A2, A3].

    Parameters
    ----------
    theta
        The ARX parameters (eq. 4.3-8).
    am, ao
        Monic ``Am`` (degree 3) and ``Ao`` (degree 2), highest power first.

    Returns
    -------
    tuple
        ``(R, S, t0, condition)``: ``R = [1, r1, r2]``, ``S = [s0, s1, s2]``, the gain
        and the Sylvester matrix's condition number.
    """
    b1, b2, b3, a1, a2, a3 = theta[0], theta[1], theta[2], -theta[3], -theta[4], -theta[5]
    m = np.array(
        [
            [1.0, 0.0, b1, 0.0, 0.0],
            [a1, 1.0, b2, b1, 0.0],
            [a2, a1, b3, b2, b1],
            [a3, a2, 0.0, b3, b2],
            [0.0, a3, 0.0, 0.0, b3],
        ]
    )
    acl = np.polymul(am, ao)
    rhs = acl[1:] - np.array([a1, a2, a3, 0.0, 0.0])
    cond = float(np.linalg.cond(m))
    x = np.linalg.solve(m, rhs)
    b_one = b1 + b2 + b3
    t0 = float(np.sum(am)) / b_one
    return np.array([1.0, x[0], x[1]]), x[2:].copy(), t0, cond


class SelfTuningLaw(Law):
    """The indirect self-tuning regulator on one joint.

    Parameters
    ----------
    joint
        The DC joint it drives.
    period_s
        Sample period (s).
    prior
        θ0 = [B1, B2, B3, A1, A2, A3] (e.g. the identified plant sampled at ``period_s``).
    wn_rad_s, zeta
        The closed loop's pole pair (rad/s, damping).
    window
        The RLS window factor δ (0 < δ ≤ 1).
    p0
        P's starting diagonal.
    adapt
        Update the estimate on line (False: a fixed pole-placement law on ``prior``).
    """

    name = "self_tuning"

    def __init__(
        self,
        joint: str,
        period_s: float,
        prior: np.ndarray,
        *,
        wn_rad_s: float,
        zeta: float = 0.9,
        window: float = 0.995,
        p0: float = 1e-3,
        adapt: bool = True,
    ):
        super().__init__((joint,), period_s)
        if not 0.0 < window <= 1.0:
            raise ValueError(f"window must satisfy 0 < window <= 1, got {window}")
        self.prior = np.asarray(prior, dtype=float).copy()
        self.am, self.ao = design_polynomials(self.period_s, wn_rad_s, zeta)
        self.window, self.p0, self.adapt = float(window), float(p0), bool(adapt)
        self.skipped = {"dead_zone": 0, "no_excitation": 0, "implausible": 0}
        self.updates = 0
        self._controller(self.prior)
        if self.rst is None:
            raise ValueError("the prior model admits no pole placement")
        self.reset(np.zeros(3), np.zeros(3))

    def _controller(self, theta: np.ndarray) -> bool:
        """Design R, S, t0 for ``theta``; keep the last ones when it is not plausible."""
        b_one, b_prior = float(np.sum(theta[:3])), float(np.sum(self.prior[:3]))
        ok = np.all(np.isfinite(theta)) and b_one * b_prior > 0
        ok = ok and 1.0 / GAIN_RANGE <= b_one / b_prior <= GAIN_RANGE
        ok = ok and np.all(np.abs(np.roots(np.r_[1.0, -theta[3:]])) <= 1.02)
        design = rst_design(theta, self.am, self.ao) if ok else None
        if design is None or not design[3] < 1e8 or not np.all(np.isfinite(design[1])):
            if not hasattr(self, "rst"):
                self.rst = None
            return False
        self.rst = design
        self.theta_used = theta.copy()
        return True

    def reset(self, pots_v: np.ndarray, references_v: np.ndarray) -> None:
        """Estimator back to the prior; the controller's memories at rest at the pot."""
        i = self.indices[0]
        self.theta = self.prior.copy()
        self.p = np.eye(6) * self.p0
        self._controller(self.theta)
        y0, r0 = float(pots_v[i]), float(references_v[i])
        self.u_hist = [0.0, 0.0, 0.0]
        self.v_hist = [0.0, 0.0]
        self.y_hist = [y0, y0, y0]
        self.r_hist = [r0, r0]

    def _estimate(self, y: float) -> None:
        h = np.array([*self.u_hist, *self.y_hist])
        e = y - float(h @ self.theta)
        if abs(e) < DEAD_ZONE_V:
            self.skipped["dead_zone"] += 1
            return
        if float(h @ self.p @ h) < 1e-12:
            self.skipped["no_excitation"] += 1
            return
        theta, p = self.theta.copy(), self.p.copy()
        rls_step(theta, p, h, y, self.window)
        trace = float(np.trace(p))
        if trace > 6.0 * self.p0:
            p *= 6.0 * self.p0 / trace
        if not (np.all(np.isfinite(theta)) and self._controller(theta)):
            self.skipped["implausible"] += 1
            return
        self.theta, self.p = theta, p
        self.updates += 1

    def update(self, references_v: np.ndarray, pots_v: np.ndarray) -> np.ndarray:
        """One sample: estimate, design, the RST law with anti-windup (V in, V out)."""
        i = self.indices[0]
        y, r = float(pots_v[i]), float(references_v[i])
        if self.adapt:
            self._estimate(y)
        rr, ss, t0, _ = self.rst
        ao = self.ao
        v = (
            t0 * (r + ao[1] * self.r_hist[0] + ao[2] * self.r_hist[1])
            - (ss[0] * y + ss[1] * self.y_hist[0] + ss[2] * self.y_hist[1])
            + (ao[1] - rr[1]) * self.u_hist[0]
            + (ao[2] - rr[2]) * self.u_hist[1]
            - ao[1] * self.v_hist[0]
            - ao[2] * self.v_hist[1]
        )
        u = self.clip(v, i)
        self.u_hist = [u, *self.u_hist[:2]]
        self.v_hist = [v, self.v_hist[0]]
        self.y_hist = [y, *self.y_hist[:2]]
        self.r_hist = [r, self.r_hist[0]]
        out = np.zeros(3)
        out[i] = u
        return out

    def arithmetic(self) -> Arithmetic:
        """RLS (P h, h P h, K, e, P and θ: 130 multiplications, 90 additions), the 5×5
        Sylvester solve and its set-up (70, 60), the plausibility checks (cubic roots by
        a few Newton steps: 30, 30), the RST law (11, 10)."""
        return Arithmetic(additions=190, multiplications=241)

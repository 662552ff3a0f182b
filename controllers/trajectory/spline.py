"""Joint-space trajectory planning between goal points (thesis ch. 6; SMOOTH/SPLINE, App. B).

A *section* joins two goal points through zero or more intermediate points. Each joint's
path is a chain of polynomial segments in a parametric variable ``alpha``:

* a two-point section is one quintic (6.2c-1..8) with zero velocity and acceleration at
  both ends;
* a section of ``n >= 5`` points has a quartic first segment (6.2b-2..8), cubic
  intermediate segments (6.2a-1..3) and a quartic last segment (6.2b-12..17); the
  intermediate knot velocities ``X'_2 .. X'_{n-1}`` solve the tridiagonal system 6.2b-19,
  by the thesis's elimination 6.2b-22..26 (``u_k = a_k v_{k-1} + b_k``,
  ``v_k = -c_k/u_k``, ``w_k = (d_k - a_k w_{k-1})/u_k``, back substitution
  ``z_k = v_k z_{k+1} + w_k``), one ``u, v`` sweep shared by all joints;
* ``alpha_{k+1} = ||X_{k+1} - X_k||`` over all planned joints (6.2a-4);
* one time scale ``S`` per section (6.3): ``t = S alpha``; ``S`` is the largest of the
  velocity factors ``S_v1, S_v2`` (positive and negative velocity limits), the
  acceleration factors ``S_a1, S_a2`` (acceleration and retardation limits, square
  roots, 6.3-7) and the wrist time factor ``S_T`` (6.3-8 per segment in wrist mode
  ``"K"``, 6.3-9 over the whole section in mode ``"A"``).

Units: positions are in whatever unit the points are given in (SMOOTH plans in the
thesis's 12-bit joint codes, so :data:`SMOOTH_LIMITS` are in codes/s and codes/s^2);
time is in seconds.

Decisions where the thesis is ambiguous (evidence in brackets):

1. The tridiagonal rows are taken from the SPLINE listing, not the printed 6.2b-19,
   whose first/last rows and right-hand sides are garbled (docs/thesis-errata.md#appendix-c). First
   row: ``(2 a_2 + 3 a_3) X'_2 + a_2 X'_3 = 3/(a_2 a_3) [a_2^2 (X_3-X_2) + 2 a_3^2 (X_2-X_1)]``;
   last row: ``a_n X'_{n-2} + (3 a_{n-1} + 2 a_n) X'_{n-1}
   = 3/(a_{n-1} a_n) [2 a_{n-1}^2 (X_n-X_{n-1}) + a_n^2 (X_{n-1}-X_{n-2})]``; both follow
   from acceleration continuity (re-derived; tested by continuity to 1e-9).
2. Extrema: Table 6.4-1 gives one stationary point per segment type, and the SORT
   listing evaluates only that point (the quintic only at ``0.788675 alpha``). With
   asymmetric limits both signed extrema matter, so every segment is evaluated at its
   end points and at every stationary point the Table's formulas give (for the quintic
   both ``(1 -+ 1/sqrt 3) alpha / 2``; for the last quartic both roots of ``x''``,
   ``alpha_n`` and ``B3/(6 B5 alpha_n)``), clipped into the segment. Dense sampling in
   the tests confirms these are the maxima.
3. Wrist time: SMOOTH divides the *signed* sum ``(dPitch + dRoll)/20`` by alpha, which
   is zero when pitch and roll move by opposite amounts. The wrist turns one axis at a
   time at about 20 steps/s (§2.2b, §2.3), so the time used is
   ``(|dPitch| + |dRoll|) / wrist_steps_per_s``.
4. A section of 3 or 4 points is refused (the thesis requires 2 or >= 5 and TRIM inserts
   points, §6.2, §7.2c); a zero-length step (``alpha = 0``) is refused as SPLINE's
   "dummy data".
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

import thesis
from records import Record

__all__ = [
    "Limits",
    "SMOOTH_LIMITS",
    "Section",
    "plan_section",
    "solve_tridiagonal",
    "segment_extrema",
    "WRIST_MODES",
]

#: Wrist modes of SMOOTH: K keeps every wrist point, A only the grip (goal) points.
WRIST_MODES = ("K", "A")


@dataclass(frozen=True)
class Limits(Record):
    """Asymmetric joint limits (6.3): velocity max/min and acceleration max/min.

    Arrays have one entry per planned joint; ``*_max > 0`` and ``*_min < 0``, in the
    position unit of the points per second (and per second squared).
    """

    v_max: tuple[float, ...]
    v_min: tuple[float, ...]
    a_max: tuple[float, ...]
    a_min: tuple[float, ...]
    wrist_steps_per_s: float = 20.0

    def __post_init__(self) -> None:
        m = len(self.v_max)
        for name in ("v_min", "a_max", "a_min"):
            if len(getattr(self, name)) != m:
                raise ValueError(f"limits.{name} must have {m} entries like v_max")
        if not all(v > 0 for v in self.v_max) or not all(v > 0 for v in self.a_max):
            raise ValueError("limits.v_max and limits.a_max must be > 0")
        if not all(v < 0 for v in self.v_min) or not all(v < 0 for v in self.a_min):
            raise ValueError("limits.v_min and limits.a_min must be < 0")
        if not self.wrist_steps_per_s > 0:
            raise ValueError("limits.wrist_steps_per_s must be > 0")

    @property
    def n_joints(self) -> int:
        """Number of planned joints."""
        return len(self.v_max)

    json_lists = ("v_max", "v_min", "a_max", "a_min")


#: The limits set in SMOOTH and SELFADJ (App. B), body/shoulder/elbow, in joint codes/s
#: and codes/s^2; the wrist rate 20 steps/s of SMOOTH's time constraint.
SMOOTH_LIMITS = Limits(
    v_max=thesis.SMOOTH_LIMITS.v_max,
    v_min=thesis.SMOOTH_LIMITS.v_min,
    a_max=thesis.SMOOTH_LIMITS.a_max,
    a_min=thesis.SMOOTH_LIMITS.a_min,
    wrist_steps_per_s=thesis.SMOOTH_LIMITS.wrist_steps_per_s,
)

_SQRT3 = np.sqrt(3.0)


def solve_tridiagonal(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Solve a tridiagonal system by the elimination 6.2b-22..26.

    Row ``k``: ``a_k z_{k-1} + b_k z_k + c_k z_{k+1} = d_k`` (``a_1`` and ``c_n``
    unused). ``d`` may be ``(n,)`` or ``(n, m)``: the ``u, v`` sweep is shared by all
    right-hand sides (§6.2b, last paragraph); only ``w`` is renewed per column.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    c = np.asarray(c, dtype=float)
    d = np.asarray(d, dtype=float)
    n = b.shape[0]
    if not (a.shape[0] == c.shape[0] == d.shape[0] == n) or n < 1:
        raise ValueError("a, b, c and d must have the same (>= 1) number of rows")
    u = np.empty(n)
    v = np.empty(n)
    w = np.empty(d.shape)
    v_prev = 0.0
    w_prev = np.zeros(d.shape[1:])
    for k in range(n):
        a_k = a[k] if k > 0 else 0.0
        u[k] = a_k * v_prev + b[k]
        if u[k] == 0.0:
            raise ValueError(f"tridiagonal elimination broke down at row {k + 1} (u = 0)")
        v[k] = -c[k] / u[k] if k < n - 1 else 0.0
        w[k] = (d[k] - a_k * w_prev) / u[k]
        v_prev, w_prev = v[k], w[k]
    z = np.empty(d.shape)
    z[n - 1] = w[n - 1]
    for k in range(n - 2, -1, -1):
        z[k] = v[k] * z[k + 1] + w[k]
    return z


def _poly_derivs(coef: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Value, first and second derivative of ``sum coef[..., i] x^i`` (degree 5), broadcast."""
    c0, c1, c2, c3, c4, c5 = (coef[..., i, None] for i in range(6))
    pos = c0 + x * (c1 + x * (c2 + x * (c3 + x * (c4 + x * c5))))
    vel = c1 + x * (2 * c2 + x * (3 * c3 + x * (4 * c4 + x * 5 * c5)))
    acc = 2 * c2 + x * (6 * c3 + x * (12 * c4 + x * 20 * c5))
    return pos, vel, acc


def segment_extrema(coef: np.ndarray, alpha: np.ndarray, kinds: Sequence[str]) -> np.ndarray:
    """Candidate parameters (Table 6.4-1) where each segment's velocity/acceleration peak.

    Parameters
    ----------
    coef
        ``(n_seg, m, 6)`` polynomial coefficients ``B1..B6`` in ``alpha``.
    alpha
        ``(n_seg,)`` segment lengths.
    kinds
        Per segment ``"quintic"``, ``"first"``, ``"cubic"`` or ``"last"``.

    Returns
    -------
    ``(n_seg, m, 5)`` parameters in ``[0, alpha]``: both ends and the stationary points
    of velocity and acceleration for that segment type (decision 2 of the module doc).
    """
    n_seg, m, _ = coef.shape
    cand = np.zeros((n_seg, m, 5))
    cand[:, :, 1] = alpha[:, None]
    B3, B4, B5 = coef[:, :, 2], coef[:, :, 3], coef[:, :, 4]
    al = np.broadcast_to(alpha[:, None], (n_seg, m))
    with np.errstate(divide="ignore", invalid="ignore"):
        for s, kind in enumerate(kinds):
            if kind == "quintic":
                cand[s, :, 2] = al[s] / 2
                cand[s, :, 3] = 0.5 * (1 - 1 / _SQRT3) * al[s]
                cand[s, :, 4] = 0.5 * (1 + 1 / _SQRT3) * al[s]
            elif kind == "first":
                cand[s, :, 2] = -B4[s] / (2 * B5[s])
                cand[s, :, 3] = -B4[s] / (4 * B5[s])
            elif kind == "cubic":
                cand[s, :, 2] = -B3[s] / (3 * B4[s])
            elif kind == "last":
                cand[s, :, 2] = B3[s] / (6 * B5[s] * al[s])
                cand[s, :, 3] = -B4[s] / (4 * B5[s])
            else:
                raise ValueError(f"kinds[{s}] must be quintic, first, cubic or last; got {kind!r}")
    cand = np.where(np.isfinite(cand), cand, 0.0)
    return np.clip(cand, 0.0, al[:, :, None])


@dataclass
class Section(Record):
    """A planned section: polynomial segments in ``alpha`` and their time scale.

    Attributes
    ----------
    points
        ``(n, m)`` joint positions, goal points first and last.
    alpha
        ``(n-1,)`` segment parameters (6.2a-4).
    knot_velocities
        ``(n, m)`` ``dx/dalpha`` at the points (zero at the goal points).
    coef
        ``(n-1, m, 6)`` coefficients ``B1..B6`` of ``x(alpha)`` per segment and joint.
    kinds
        Segment types, ``"quintic"`` or ``"first"/"cubic"/"last"``.
    scale_s
        Time scale ``S`` (s per unit of alpha), 6.3-10.
    factors
        The five candidates ``S_v1, S_v2, S_a1, S_a2, S_T`` (s per unit alpha).
    binding
        Name of the factor that set ``S``.
    wrist
        ``(n, 2)`` wrist codes (pitch, roll) at the points, or ``None``.
    wrist_mode
        ``"K"`` or ``"A"``.
    peaks
        ``{"v_max","v_min","a_max","a_min"}`` -> ``(m,)`` extreme ``x'``/``x''`` in alpha.
    """

    points: np.ndarray
    alpha: np.ndarray
    knot_velocities: np.ndarray
    coef: np.ndarray
    kinds: tuple[str, ...]
    scale_s: float
    factors: dict[str, float]
    binding: str
    wrist: np.ndarray | None
    wrist_mode: str
    peaks: dict[str, np.ndarray]
    limits: Limits
    _t_knots: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._t_knots = np.concatenate([[0.0], np.cumsum(self.alpha * self.scale_s)])

    @property
    def n_points(self) -> int:
        """Number of points in the section."""
        return self.points.shape[0]

    @property
    def durations_s(self) -> np.ndarray:
        """Real time of each segment (s)."""
        return self.alpha * self.scale_s

    @property
    def knot_times_s(self) -> np.ndarray:
        """Time (s) at which each point is reached, from the section start."""
        return self._t_knots

    @property
    def duration_s(self) -> float:
        """Total section time (s)."""
        return float(self._t_knots[-1])

    def real_time_coef(self) -> np.ndarray:
        """``(n-1, m, 6)`` coefficients ``C_i = B_i / S^(i-1)`` of ``x(t)`` (6.3-2, 6.3-3)."""
        powers = self.scale_s ** -np.arange(6.0)
        return self.coef * powers

    def evaluate(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity (per s) and acceleration (per s^2) at section times ``t`` (s).

        ``t`` is clipped into ``[0, duration_s]``. Returns arrays of shape ``(len(t), m)``.
        """
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration_s)
        seg = np.clip(np.searchsorted(self._t_knots, t, side="right") - 1, 0, len(self.alpha) - 1)
        x = (t - self._t_knots[seg]) / self.scale_s
        coef = self.coef[seg]  # (T, m, 6)
        pos, vel, acc = _poly_derivs(coef, x[:, None, None])
        S = self.scale_s
        return pos[..., 0], vel[..., 0] / S, acc[..., 0] / S**2

    def position(self, t: np.ndarray | float) -> np.ndarray:
        """Position at section times ``t`` (s), ``(len(t), m)``."""
        return self.evaluate(t)[0]

    def wrist_time_s(self) -> np.ndarray:
        """Minimum wrist time per segment (K) or for the section (A), s (decision 3)."""
        if self.wrist is None:
            return np.zeros(len(self.alpha) if self.wrist_mode == "K" else 1)
        rate = self.limits.wrist_steps_per_s
        if self.wrist_mode == "K":
            return np.abs(np.diff(self.wrist, axis=0)).sum(axis=1) / rate
        return np.array([np.abs(self.wrist[-1] - self.wrist[0]).sum() / rate])

    #: JSON: a summary (no points, coefficients or limits).
    json_omit = ("points", "knot_velocities", "coef", "wrist", "peaks", "limits", "_t_knots")
    json_lists = ("kinds", "alpha")
    derived = ("n_points", "durations_s", "duration_s")
    json_order = ("n_points", "kinds", "alpha", "scale_s", "durations_s", "duration_s")


def _check_points(points: np.ndarray | Sequence, limits: Limits) -> np.ndarray:
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != limits.n_joints:
        raise ValueError(
            f"points must be an (n, {limits.n_joints}) array of joint positions; got shape "
            f"{pts.shape}"
        )
    n = pts.shape[0]
    if n != 2 and n < 5:
        raise ValueError(
            f"a section needs 2 or at least 5 points (§6.2; TRIM inserts points), got {n}"
        )
    if not np.all(np.isfinite(pts)):
        raise ValueError("points must be finite")
    return pts


def plan_section(
    points: np.ndarray | Sequence,
    wrist: np.ndarray | Sequence | None = None,
    *,
    limits: Limits = SMOOTH_LIMITS,
    wrist_mode: str = "K",
) -> Section:
    """Plan one section through ``points`` (SPLINE, SORT and RENEW of SMOOTH).

    Parameters
    ----------
    points
        ``(n, m)`` joint positions, ``n == 2`` or ``n >= 5``, ``m == limits.n_joints``.
    wrist
        Optional ``(n, 2)`` wrist codes (pitch, roll) at the points for the wrist time
        constraint.
    limits
        Velocity and acceleration limits and the wrist step rate.
    wrist_mode
        ``"K"`` (every wrist point: 6.3-8) or ``"A"`` (only the section's end: 6.3-9).

    Returns
    -------
    Section
    """
    if wrist_mode not in WRIST_MODES:
        raise ValueError(f"wrist_mode must be 'K' or 'A', got {wrist_mode!r}")
    pts = _check_points(points, limits)
    w = _check_wrist(wrist, pts.shape[0])
    step = np.diff(pts, axis=0)
    alpha = _alphas(step)
    if pts.shape[0] == 2:
        coef, vel, kinds = _quintic(pts, step, alpha)
    else:
        coef, vel, kinds = _spline(pts, step, alpha)
    peaks = _peaks(coef, alpha, kinds)
    factors = _scale_factors(peaks, limits, w, alpha, wrist_mode)
    binding = max(factors, key=factors.__getitem__)
    scale = factors[binding]
    if not scale > 0:
        raise ValueError("section has no motion to scale (all factors are zero)")
    return Section(
        points=pts,
        alpha=alpha,
        knot_velocities=vel,
        coef=coef,
        kinds=kinds,
        scale_s=scale,
        factors=factors,
        binding=binding,
        wrist=None if w is None else w.copy(),
        wrist_mode=wrist_mode,
        peaks=peaks,
        limits=limits,
    )


def _check_wrist(wrist, n: int) -> np.ndarray | None:
    if wrist is None:
        return None
    w = np.asarray(wrist, dtype=float)
    if w.shape != (n, 2):
        raise ValueError(f"wrist must have shape ({n}, 2) like points; got {w.shape}")
    return w


def _alphas(step: np.ndarray) -> np.ndarray:
    """Segment parameters: the Euclidean norm of each step (6.2a-4), none zero."""
    alpha = np.sqrt((step**2).sum(axis=1))
    zero = np.flatnonzero(alpha == 0.0)
    if zero.size:
        k = int(zero[0])
        raise ValueError(
            f"points {k + 1} and {k + 2} are identical (alpha = 0, SPLINE's dummy data); "
            "run TRIM first"
        )
    return alpha


def _quintic(pts: np.ndarray, step: np.ndarray, alpha: np.ndarray):
    """A two-point section: one quintic from rest to rest (6.2c)."""
    m = pts.shape[1]
    coef = np.zeros((1, m, 6))
    a2, dx = alpha[0], step[0]
    coef[0, :, 0] = pts[0]
    coef[0, :, 3] = 10 * dx / a2**3  # 6.2c-6
    coef[0, :, 4] = -15 * dx / a2**4  # 6.2c-7
    coef[0, :, 5] = 6 * dx / a2**5  # 6.2c-8
    return coef, np.zeros((2, m)), ("quintic",)


def _knot_velocities(step: np.ndarray, T: np.ndarray) -> np.ndarray:
    """The tridiagonal system for X'_2..X'_{n-1} (rows of the SPLINE listing), solved."""
    n2, m = T.size - 1, step.shape[1]
    n = n2 + 2
    sub, diag, sup = np.empty(n2), np.empty(n2), np.empty(n2)
    rhs = np.empty((n2, m))
    diag[0] = 2 * T[0] + 3 * T[1]
    sup[0] = T[0]
    sub[0] = 0.0
    rhs[0] = 3 * (T[0] ** 2 * step[1] + 2 * T[1] ** 2 * step[0]) / (T[0] * T[1])
    if n2 > 2:
        i = np.arange(1, n2 - 1)  # rows 2..N2-1 (1-based): segments i, i+1
        sub[i] = T[i + 1]
        diag[i] = 2 * (T[i] + T[i + 1])
        sup[i] = T[i]
        rhs[i] = (
            3
            * (T[i, None] ** 2 * step[i + 1] + T[i + 1, None] ** 2 * step[i])
            / (T[i] * T[i + 1])[:, None]
        )
    sub[n2 - 1] = T[n - 2]
    diag[n2 - 1] = 3 * T[n - 3] + 2 * T[n - 2]
    sup[n2 - 1] = 0.0
    rhs[n2 - 1] = (
        3 * (2 * T[n - 3] ** 2 * step[n - 2] + T[n - 2] ** 2 * step[n - 3]) / (T[n - 3] * T[n - 2])
    )
    return solve_tridiagonal(sub, diag, sup, rhs)


def _spline(pts: np.ndarray, step: np.ndarray, T: np.ndarray):
    """A section of n >= 5 points: quartic first and last segments, cubics between (6.2b)."""
    n, m = pts.shape
    coef = np.zeros((n - 1, m, 6))
    vel = np.zeros((n, m))
    vel[1:-1] = _knot_velocities(step, T)
    # First segment (6.2b-4..8).
    a2, v2 = T[0], vel[1]
    coef[0, :, 0] = pts[0]
    coef[0, :, 3] = 4 * step[0] / a2**3 - v2 / a2**2
    coef[0, :, 4] = -3 * step[0] / a2**4 + v2 / a2**3
    # Cubic segments (6.2a-3), segments 1..n-3 (0-based).
    s = np.arange(1, n - 2)
    al = T[s][:, None]
    vk, vk1 = vel[s], vel[s + 1]
    coef[s, :, 0] = pts[s]
    coef[s, :, 1] = vk
    coef[s, :, 2] = (3 * step[s] / al - 2 * vk - vk1) / al
    coef[s, :, 3] = (-2 * step[s] / al + vk + vk1) / al**2
    # Last segment (6.2b-13..17).
    an, vn1, dn = T[-1], vel[-2], step[-1]
    coef[-1, :, 0] = pts[-2]
    coef[-1, :, 1] = vn1
    coef[-1, :, 2] = (6 * dn - 3 * vn1 * an) / an**2
    coef[-1, :, 3] = (-8 * dn + 3 * vn1 * an) / an**3
    coef[-1, :, 4] = (3 * dn - vn1 * an) / an**4
    kinds: tuple[str, ...] = ("first",) + ("cubic",) * (n - 3) + ("last",)
    return coef, vel, kinds


def _peaks(coef: np.ndarray, alpha: np.ndarray, kinds) -> dict[str, np.ndarray]:
    """Signed velocity and acceleration extrema (Table 6.4-1 with both extrema, decision 2)."""
    cand = segment_extrema(coef, alpha, kinds)
    _, v_c, a_c = _poly_derivs(coef, cand)
    return {
        "v_max": np.maximum(v_c.max(axis=(0, 2)), 0.0),
        "v_min": np.minimum(v_c.min(axis=(0, 2)), 0.0),
        "a_max": np.maximum(a_c.max(axis=(0, 2)), 0.0),
        "a_min": np.minimum(a_c.min(axis=(0, 2)), 0.0),
    }


def _scale_factors(peaks, limits: Limits, w, alpha: np.ndarray, wrist_mode: str):
    """The time-scale factors of §6.3: velocity, acceleration and wrist time."""
    factors = {
        "S_v1": float(np.max(peaks["v_max"] / np.asarray(limits.v_max))),
        "S_v2": float(np.max(peaks["v_min"] / np.asarray(limits.v_min))),
        "S_a1": float(np.sqrt(np.max(peaks["a_max"] / np.asarray(limits.a_max)))),
        "S_a2": float(np.sqrt(np.max(peaks["a_min"] / np.asarray(limits.a_min)))),
        "S_T": 0.0,
    }
    if w is not None:
        rate = limits.wrist_steps_per_s
        if wrist_mode == "K":  # 6.3-8
            factors["S_T"] = float(np.max(np.abs(np.diff(w, axis=0)).sum(axis=1) / rate / alpha))
        else:  # 6.3-9
            factors["S_T"] = float(np.abs(w[-1] - w[0]).sum() / rate / alpha.sum())
    return factors

"""Tests of controllers.trajectory.spline (thesis ch. 6): continuity, end conditions, limits,
minimal S.

Random point sets are seeded numpy draws (hypothesis is not in the project's venv).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.linalg import solve_banded

from controllers.trajectory.spline import (
    SMOOTH_LIMITS,
    Limits,
    _poly_derivs,
    plan_section,
    solve_tridiagonal,
)

REL = 1e-9
N_DENSE = 4000  # samples per segment


def random_points(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Joint codes as a random walk inside +-2047, wrist codes inside 0..300."""
    steps = rng.uniform(-400, 400, (n, 3))
    steps[rng.random((n, 3)) < 0.15] = 0.0  # some joints rest on some steps
    steps[:, 0] += np.where(np.abs(steps).sum(axis=1) == 0, 50.0, 0.0)
    pts = np.clip(np.cumsum(steps, axis=0) + rng.uniform(-500, 500, 3), -2047, 2047)
    # guarantee no zero-length step after clipping
    for k in range(1, n):
        if np.all(pts[k] == pts[k - 1]):
            pts[k, 0] += 7.0 if pts[k, 0] < 0 else -7.0
    wrist = np.cumsum(rng.integers(-15, 16, (n, 2)), axis=0) + np.array([100, 150])
    return pts, np.clip(wrist, 0, 300)


#: Random sections of 2 to 50 points; those of more than 20 points (the same claims on
#: longer sections, the costliest cases) run in ``-m slow``.
CASES = [
    pytest.param(seed, n, marks=[pytest.mark.slow] if n > 20 else [])
    for seed, n in enumerate([2, 2, 2, 5, 5, 6, 7, 8, 10, 13, 17, 24, 31, 40, 50])
]


def dense(section, per_seg: int = N_DENSE):
    """Sample every segment densely (including its ends); real-time values."""
    t = np.concatenate(
        [
            np.linspace(t0, t1, per_seg)
            for t0, t1 in zip(section.knot_times_s[:-1], section.knot_times_s[1:], strict=True)
        ]
    )
    return section.evaluate(t)


def _seg_ends(section):
    """Left/right values (x, x', x'') in alpha at each interior knot."""
    left, right = [], []
    for k in range(len(section.alpha) - 1):
        left.append(np.array(_poly_derivs(section.coef[k], np.full((3, 1), section.alpha[k]))))
        right.append(np.array(_poly_derivs(section.coef[k + 1], np.zeros((3, 1)))))
    return np.array(left)[..., 0], np.array(right)[..., 0]


@pytest.mark.parametrize("seed,n", CASES)
@pytest.mark.parametrize("mode", ["K", "A"])
def test_random_sections(seed: int, n: int, mode: str) -> None:
    rng = np.random.default_rng(1000 + seed)
    pts, wrist = random_points(rng, n)
    sec = plan_section(pts, wrist, wrist_mode=mode)
    # passes through every point
    knots = sec.position(sec.knot_times_s)
    np.testing.assert_allclose(knots, pts, rtol=0, atol=1e-9 * np.abs(pts).max())
    # continuity of x, x', x'' at interior knots, 1e-9 relative to each quantity's scale
    if n > 2:
        left, right = _seg_ends(sec)
        for q in range(3):
            scale = max(np.abs(left[:, q]).max(), np.abs(right[:, q]).max(), 1e-300)
            assert np.abs(left[:, q] - right[:, q]).max() <= REL * scale
    # zero velocity and acceleration at the goal points
    _, v, a = sec.evaluate([0.0, sec.duration_s])
    p_, v_all, a_all = dense(sec, 200)
    assert np.abs(v).max() <= REL * np.abs(v_all).max()
    assert np.abs(a).max() <= REL * np.abs(a_all).max()
    # no limit exceeded on a dense sampling
    _, v_d, a_d = dense(sec)
    lim = SMOOTH_LIMITS
    assert np.all(v_d <= np.array(lim.v_max) * (1 + REL))
    assert np.all(v_d >= np.array(lim.v_min) * (1 + REL))
    assert np.all(a_d <= np.array(lim.a_max) * (1 + REL))
    assert np.all(a_d >= np.array(lim.a_min) * (1 + REL))
    # the wrist has time: per segment (K) or over the section (A)
    wt = sec.wrist_time_s()
    if mode == "K":
        assert np.all(sec.durations_s >= wt * (1 - REL))
    else:
        assert sec.duration_s >= wt[0] * (1 - REL)
    # minimal: 1 % less violates a limit or the wrist time
    fast = dataclasses.replace(sec, scale_s=0.99 * sec.scale_s)
    _, v_f, a_f = dense(fast)
    violated = (
        np.any(v_f > np.array(lim.v_max))
        or np.any(v_f < np.array(lim.v_min))
        or np.any(a_f > np.array(lim.a_max))
        or np.any(a_f < np.array(lim.a_min))
        or (mode == "K" and np.any(fast.durations_s < wt))
        or (mode == "A" and fast.duration_s < wt[0])
    )
    assert violated


@pytest.mark.parametrize("seed,n", CASES)
def test_table_extrema_match_dense_sampling(seed: int, n: int) -> None:
    """The Table 6.4-1 candidates find the same peaks as dense sampling (to 1e-6)."""
    rng = np.random.default_rng(2000 + seed)
    pts, _ = random_points(rng, n)
    sec = plan_section(pts)
    _, v_d, a_d = dense(sec, 20000)
    S = sec.scale_s
    span_v = np.abs(v_d).max()
    span_a = np.abs(a_d).max()
    np.testing.assert_allclose(
        sec.peaks["v_max"] / S, np.maximum(v_d.max(0), 0), atol=1e-6 * span_v
    )
    np.testing.assert_allclose(
        sec.peaks["v_min"] / S, np.minimum(v_d.min(0), 0), atol=1e-6 * span_v
    )
    np.testing.assert_allclose(
        sec.peaks["a_max"] / S**2, np.maximum(a_d.max(0), 0), atol=1e-5 * span_a
    )
    np.testing.assert_allclose(
        sec.peaks["a_min"] / S**2, np.minimum(a_d.min(0), 0), atol=1e-5 * span_a
    )


def test_quintic_two_point_analytic() -> None:
    """6.2c: B4..B6 = 10, -15, 6 times dX/a^n; peaks 15/8 dX/a and 10/sqrt(3) dX/a^2."""
    p0 = np.array([100.0, -200.0, 300.0])
    p1 = np.array([400.0, 200.0, 300.0])
    sec = plan_section([p0, p1])
    d = p1 - p0
    a = np.linalg.norm(d)
    assert a == pytest.approx(500.0, rel=1e-15)
    np.testing.assert_allclose(sec.coef[0, :, 3], 10 * d / a**3, rtol=1e-14)
    np.testing.assert_allclose(sec.coef[0, :, 4], -15 * d / a**4, rtol=1e-14)
    np.testing.assert_allclose(sec.coef[0, :, 5], 6 * d / a**5, rtol=1e-14)
    np.testing.assert_allclose(sec.peaks["v_max"], 1.875 * np.maximum(d, 0) / a, rtol=1e-12)
    acc = 10 / np.sqrt(3) * np.abs(d) / a**2
    np.testing.assert_allclose(sec.peaks["a_max"], acc, rtol=1e-12)
    np.testing.assert_allclose(sec.peaks["a_min"], -acc, rtol=1e-12)
    # expected S: largest of the factors with SMOOTH's asymmetric limits
    lim = SMOOTH_LIMITS
    s_v = max(1.875 * d[j] / a / lim.v_max[j] for j in range(3) if d[j] > 0)
    s_a = max(
        max(np.sqrt(acc[j] / lim.a_max[j]), np.sqrt(acc[j] / -lim.a_min[j]))
        for j in range(3)
        if d[j] != 0
    )
    assert sec.scale_s == pytest.approx(max(s_v, s_a), rel=1e-12)


def test_shoulder_asymmetric_acceleration_binds() -> None:
    """A positive shoulder quintic is limited by +8497 (the smaller), not -11015."""
    sec = plan_section([[0.0, 0.0, 0.0], [0.0, 60.0, 0.0]])
    acc = 10 / np.sqrt(3) * 60.0 / 60.0**2
    assert sec.binding == "S_a1"
    assert sec.scale_s == pytest.approx(np.sqrt(acc / 8497.0), rel=1e-12)


def test_elimination_matches_scipy() -> None:
    rng = np.random.default_rng(7)
    for n in (1, 2, 3, 10, 48):
        sub = rng.uniform(0.1, 1, n)
        sup = rng.uniform(0.1, 1, n)
        diag = sub + sup + rng.uniform(0.5, 2, n)
        d = rng.normal(size=(n, 3))
        ab = np.zeros((3, n))
        ab[0, 1:] = sup[:-1]
        ab[1] = diag
        ab[2, :-1] = sub[1:]
        np.testing.assert_allclose(
            solve_tridiagonal(sub, diag, sup, d), solve_banded((1, 1), ab, d), rtol=1e-12
        )


def test_wrist_time_binds_in_both_modes() -> None:
    pts = np.array([[0, 0, 0], [10, 0, 0], [20, 0, 0], [30, 0, 0], [40, 0, 0]], dtype=float)
    wrist = np.array([[100, 150], [100, 150], [140, 110], [140, 110], [140, 110]])
    k = plan_section(pts, wrist, wrist_mode="K")
    a = plan_section(pts, wrist, wrist_mode="A")
    assert k.binding == "S_T" and a.binding == "S_T"
    # K: segment 2 turns 40 + 40 steps at 20 steps/s in its own alpha = 10 -> 4 s
    assert k.durations_s[1] == pytest.approx(4.0, rel=1e-12)
    # A: the whole section needs 80 steps / 20 = 4 s over sum(alpha) = 40
    assert a.duration_s == pytest.approx(4.0, rel=1e-12)
    assert k.duration_s > a.duration_s


@pytest.mark.parametrize(
    "points,match",
    [
        (np.zeros((3, 3)), "2 or at least 5"),
        (np.zeros((4, 3)), "2 or at least 5"),
        (np.zeros((2, 2)), r"\(n, 3\)"),
        (np.array([[0, 0, 0], [0, 0, 0.0]]), "identical"),
        (np.array([[0, 0, 0], [1, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0.0]]), "points 2 and 3"),
    ],
)
def test_bad_points(points, match) -> None:
    with pytest.raises(ValueError, match=match):
        plan_section(points)


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="wrist_mode"):
        plan_section(np.eye(2, 3), wrist_mode="X")
    with pytest.raises(ValueError, match="wrist must have shape"):
        plan_section(np.eye(2, 3), np.zeros((3, 2)))
    with pytest.raises(ValueError, match="v_min"):
        Limits((1.0,), (1.0,), (1.0,), (-1.0,))


def test_plan_a_50_point_section() -> None:
    """The bench's section size (its planning time is ``plan_50_points_ms`` of ``tasrobot
    bench``): 49 segments through the 50 points, every coefficient finite."""
    rng = np.random.default_rng(3)
    pts, wrist = random_points(rng, 50)
    sec = plan_section(pts, wrist)
    assert len(sec.durations_s) == 49 and np.all(sec.durations_s > 0)
    assert np.all(np.isfinite(sec.coef))
    np.testing.assert_allclose(sec.position(sec.knot_times_s), pts, atol=1e-6)

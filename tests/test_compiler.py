"""Tests of controllers.trajectory.compiler: TRIM (with INSERT) and SMOOTH, against the App. B
listings."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.trajectory.compiler import (
    PathRangeError,
    check_path_range,
    section_bounds,
    section_overshoots,
    segment_extremes,
    smooth,
    smooth_sets,
    trim,
    trim_sets,
)
from controllers.trajectory.jobfile import LearnRecording, read_job, read_recording, write_recording


def s(b, sh, e, p=100, r=150, g=0):
    return [b, sh, e, p, r, g]


def test_duplicates_keep_the_later_set() -> None:
    """TRIM compares body/shoulder/elbow only and keeps the newer of equal neighbours."""
    sets = np.array([s(0, 0, 0), s(10, 0, 0, p=120), s(10, 0, 0, p=130, g=500), s(20, 0, 0, g=500)])
    out, rep = trim_sets(sets)
    assert rep.n_deleted == 1
    assert rep.n_original == 4
    np.testing.assert_array_equal(out[1], s(10, 0, 0, p=130, g=500))


@pytest.mark.parametrize(
    "group,inserted,n_section",
    [(1, 0, 2), (2, 2, 5), (3, 1, 5), (4, 0, 5), (6, 0, 7)],
)
def test_sections_get_2_or_at_least_5_points(group, inserted, n_section) -> None:
    closed = [s(100 * k, 10 * k, -20 * k) for k in range(group)]
    goal = [s(100 * group, 10 * group, -20 * group, g=700)]
    out, rep = trim_sets(np.array(closed + goal))
    assert rep.n_inserted == inserted
    bounds = section_bounds(out[:, 5])
    assert [b - a + 1 for a, b in bounds] == [n_section]


def test_insert_positions_and_fortran_halves() -> None:
    """IDATA = 2: midpoints after set 1 and set 2; IDATA = 3: one after set 2; (a+b)/2 -> 0."""
    sets = np.array([s(-3, 0, 0), s(0, 7, 0), s(11, 7, -5, g=9)])
    out, _ = trim_sets(sets)
    np.testing.assert_array_equal(
        out[:, :3], [[-3, 0, 0], [-1, 3, 0], [0, 7, 0], [5, 7, -2], [11, 7, -5]]
    )
    assert list(out[:, 5]) == [0, 0, 0, 0, 9]
    sets = np.array([s(0, 0, 0), s(10, 0, 0), s(20, 0, 0), s(31, 0, 0, g=9)])
    out, _ = trim_sets(sets)
    np.testing.assert_array_equal(out[:, 0], [0, 10, 15, 20, 31])


def test_cyclic_flag_and_counts(tmp_path) -> None:
    sets = np.array(
        [
            s(0, 0, 0),
            s(0, 0, 0),
            s(50, 50, 50),
            s(80, 20, 0, g=600),
            s(90, 20, 0, g=600),
            s(0, 0, 0),
        ]
    )
    path = tmp_path / "JOB1.DAT"
    write_recording(path, LearnRecording(sets))
    out_path = tmp_path / "JOB1.TRM"
    rep = trim(path, out_path)
    assert rep.cyclic is True
    assert (rep.n_original, rep.n_deleted) == (6, 1)
    rec = read_recording(out_path)
    assert rec.cyclic is True and len(rec) == rep.n_sets
    # a trimmed file trims to itself
    rep2 = trim(out_path, tmp_path / "AGAIN.TRM")
    assert rep2.n_deleted == 0 and rep2.n_inserted == 0
    np.testing.assert_array_equal(read_recording(tmp_path / "AGAIN.TRM").sets, rec.sets)


def test_smooth_sections_and_gripper(tmp_path) -> None:
    sets = np.array(
        [
            s(-200, 300, -100),
            s(0, 100, 0, p=110),
            s(250, -50, 120, p=120, r=160),
            s(250, -50, 120, p=120, r=160, g=812),
            s(300, 0, 200, p=120, r=160, g=812),
            s(300, 0, 200, p=120, r=160),
            s(-200, 300, -100),
        ]
    )
    path = tmp_path / "PICK.DAT"
    write_recording(path, LearnRecording(sets))
    trim(path, tmp_path / "PICK.TRM")
    job = smooth(tmp_path / "PICK.TRM", tmp_path / "BUFFER.JOB", wrist_mode="K")
    assert job.cyclic
    assert [sec.gripper for sec in job.sections] == [0, 812, 0]
    assert [sec.n_points for sec in job.sections] == [5, 2, 2]
    back = read_job(tmp_path / "BUFFER.JOB")
    assert back.source == "PICK.TRM"
    # every section starts where the previous one ends
    for a, b in zip(back.sections[:-1], back.sections[1:], strict=True):
        np.testing.assert_allclose(a.goal_points()[1], b.goal_points()[0], atol=1e-6)
    # wrist targets: K keeps N-1 per section; A keeps one
    assert [sec.wrist.shape[0] for sec in back.sections] == [4, 1, 1]
    job_a = smooth(tmp_path / "PICK.TRM", tmp_path / "A.JOB", wrist_mode="A")
    assert [sec.wrist.shape[0] for sec in job_a.sections] == [1, 1, 1]
    assert job_a.duration_s <= job.duration_s + 1e-12


def test_smooth_refuses_untrimmed_and_bad_sections(tmp_path) -> None:
    path = tmp_path / "RAW.DAT"
    write_recording(
        path, LearnRecording(np.array([s(0, 0, 0), s(1, 0, 0), s(2, 0, 0), s(3, 0, 0, g=5)]))
    )
    with pytest.raises(ValueError, match="run TRIM"):
        smooth(path)
    with pytest.raises(ValueError, match="section 1 .*2 or at least 5"):
        smooth_sets(np.array([s(0, 0, 0), s(1, 0, 0), s(2, 0, 0, g=5)]), cyclic=False)
    with pytest.raises(ValueError, match="wrist_mode"):
        smooth_sets(np.array([s(0, 0, 0), s(1, 0, 0)]), cyclic=False, wrist_mode="Z")
    with pytest.raises(ValueError, match="at least 2"):
        trim_sets(np.array([s(0, 0, 0)]))


def _dense_extremes(coef, duration_ms, n=20001):
    t = np.linspace(0.0, duration_ms, n)
    x = np.polynomial.polynomial.polyval(t, coef)
    return x.min(), x.max()


def test_segment_extremes_match_dense_sampling_on_random_sections() -> None:
    rng = np.random.default_rng(7)
    pairs = overshooting = 0
    for _ in range(40):
        n = int(rng.integers(5, 9))
        pts = np.zeros((n, 6), dtype=np.int64)
        pts[:, :3] = rng.integers(-1500, 1500, (n, 3))
        pts[:, 3:5] = (100, 150)
        job, _ = smooth_sets(pts, cyclic=False)
        for sec in job.sections:
            for s in range(sec.coef.shape[0]):
                for j in range(3):
                    e = segment_extremes(sec.coef[s, j], sec.times_ms[s])
                    lo, hi = _dense_extremes(sec.coef[s, j], sec.times_ms[s])
                    assert e.low == pytest.approx(lo, abs=1e-3)
                    assert e.high == pytest.approx(hi, abs=1e-3)
                    pairs += 1
                    overshooting += e.overshoot > 0.5
    # the quartic-cubic-quartic splines overshoot often between points (§6.2b): measured
    # here, about half of the segment-joint pairs of random sections of 5..8 points
    assert 0.2 < overshooting / pairs < 0.8


def test_a_joint_held_between_moves_swings_and_compile_reports_it() -> None:
    # the shoulder is taught at 100 codes through the middle points, the others move
    pts = np.array(
        [
            [0, 0, 0, 100, 150, 0],
            [500, 100, 0, 100, 150, 0],
            [1000, 100, 300, 100, 150, 0],
            [1500, 100, -300, 100, 150, 0],
            [0, 0, 0, 100, 150, 0],
        ]
    )
    job, _ = smooth_sets(pts, cyclic=True)
    (report,) = section_overshoots(job)
    lo, hi = _dense_extremes(job.sections[0].coef[1, 1], job.sections[0].times_ms[1])
    assert report.overshoot_codes[1] == pytest.approx(hi - 100.0, abs=1e-3)
    assert report.overshoot_codes[1] > 10.0  # the hold at 100 is not a hold
    assert report.overshoot_pct_of_step[1] is None  # no step in that segment
    assert check_path_range(job) == [report]  # inside the range: reported, not refused


def test_a_planned_path_past_the_stop_is_refused_naming_section_and_joint() -> None:
    body = [-2040, -2040, -2040, -1900, -2040, -2040]
    pts = np.array([[b, 0, 300 * min(k, 5 - k), 100, 150, 0] for k, b in enumerate(body)])
    job, _ = smooth_sets(pts, cyclic=True)
    assert all(min(s.knot_positions()[:, 0]) >= -2048 for s in job.sections)  # points inside
    with pytest.raises(PathRangeError, match=r"section 1, body: .* -20[5-9]\d\.\d codes"):
        check_path_range(job)


# -- hazards: motion a joint cannot follow, a cyclic job that jumps ------------------------


def _quintic_job(delta_body: float, t_ms: float, *, cyclic: bool = False):
    """A one-section job moving the body ``delta_body`` codes in ``t_ms`` ms (minimum jerk:
    ``x = d (10 s^3 - 15 s^4 + 6 s^5)``, peak speed ``1.875 d / T``)."""
    from controllers.trajectory.jobfile import Job, JobSection

    coef = np.zeros((1, 3, 6))
    coef[0, 0, 3:] = delta_body * np.array([10.0, -15.0, 6.0]) / t_ms ** np.array([3.0, 4.0, 5.0])
    section = JobSection(0, np.array([[100, 150]]), coef, np.array([t_ms]))
    return Job("T.DAT", False, cyclic, np.array([0, 0, 0, 100, 150]), 0, [section])


def test_peak_speed_matches_the_exact_minimum_jerk_peak_and_finite_differences() -> None:
    from controllers.trajectory.compiler import peak_speed_codes_per_s

    job = _quintic_job(-600.0, 2000.0)
    c = job.sections[0].coef[0, 0]
    up, down = peak_speed_codes_per_s(c, 2000.0)
    assert up == pytest.approx(0.0, abs=1e-9)
    assert down == pytest.approx(1.875 * 600.0 / 2000.0 * 1000.0, rel=1e-12)
    t = np.linspace(0.0, 2000.0, 20001)
    x = np.polynomial.Polynomial(c)(t)
    assert down == pytest.approx(-np.diff(x).min() / np.diff(t)[0] * 1000.0, rel=1e-4)


def test_follow_speed_is_the_saturated_speed_or_smooths_limit() -> None:
    import thesis
    from controllers.trajectory.compiler import follow_speed_codes_per_s

    for j, name in enumerate(thesis.DC_JOINTS):
        sat = thesis.PLANTS[name].k * thesis.SATURATION_V[name].pos * 204.8
        assert follow_speed_codes_per_s(name, +1) == pytest.approx(
            max(sat, thesis.SMOOTH_LIMITS.v_max[j])
        )


def test_a_job_faster_than_a_joint_can_follow_is_named_and_a_compiled_one_is_not() -> None:
    from controllers.trajectory.compiler import motion_hazards

    fast = motion_hazards(_quintic_job(2000.0, 0.001))
    assert len(fast) == 1 and fast[0].startswith("section 1 segment 1, body: the path moves at")
    assert "beyond the" in fast[0] and "can follow" in fast[0]
    assert motion_hazards(_quintic_job(200.0, 2000.0)) == []  # 188 codes/s: followed
    trimmed, rep = trim_sets(
        np.array([s(0, 0, 0), s(300, 200, -100), s(-200, 400, 300, g=500), s(0, 0, 0)])
    )
    job, _ = smooth_sets(trimmed, cyclic=rep.cyclic, source="T.DAT", wrist_mode="K")
    assert job.cyclic and motion_hazards(job) == []  # SMOOTH's own plan, closed cycle


def test_a_cyclic_job_whose_end_is_not_its_start_is_named() -> None:
    from controllers.trajectory.compiler import motion_hazards

    jump = motion_hazards(_quintic_job(200.0, 2000.0, cyclic=True))
    assert jump == [
        "cyclic job, body: the last point is 200.0 codes from the first; every cycle "
        "jumps back at the joint's full speed"
    ]
    assert motion_hazards(_quintic_job(200.0, 2000.0, cyclic=False)) == []


def test_a_path_at_half_a_code_past_a_stop_is_refused_as_go_rounds_it() -> None:
    from controllers.trajectory.compiler import PathRangeError, check_path_range

    job = _quintic_job(0.0, 1000.0)
    job.sections[0].coef[0, 0, 0] = -2048.5  # NINT(-2048.5) = -2049: past the stop
    with pytest.raises(PathRangeError, match=r"reaches -2048\.5 codes"):
        check_path_range(job)
    job.sections[0].coef[0, 0, 0] = -2048.49
    check_path_range(job)

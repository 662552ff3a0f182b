"""Tests of controllers.trajectory.programs: ALIGN, OPFILE, LEARN, SELFADJ, GO on the twin (App.
B)."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.trajectory.compiler import smooth_sets, trim_sets
from controllers.trajectory.jobfile import read_recording
from controllers.trajectory.operator import LabAssistant, Operator, attach, parse_session
from controllers.trajectory.programs import (
    MAX_SETS,
    Console,
    WristDeadBand,
    align,
    apply_end_point,
    go,
    learn,
    opfile,
    selfadj,
    wrist_codes,
)
from controllers.trajectory.spline import plan_section
from twin.interface_board import LATCH_GRIPPER
from twin.system import Twin


def test_the_package_exports_each_program_modules_names() -> None:
    """The package's ``__all__`` is its modules' own, each name importable from it."""
    import controllers.trajectory.programs as programs
    from controllers.trajectory.programs import go_program, learn_program

    assert {*go_program.__all__, *learn_program.__all__} <= set(programs.__all__)
    assert len(programs.__all__) == len(set(programs.__all__))
    missing = [n for n in programs.__all__ if not hasattr(programs, n)]
    assert missing == []


@pytest.mark.parametrize(
    "pots,codes",
    [
        ((-218, -647), (100, 150)),  # the teach arm at the ALIGN reference
        ((-1242, -1856), (0, 0)),
        ((-2048, -2048), (0, 0)),  # clamped at 0
        ((1235, 561), (242, 300)),  # Table 7.2a-1 maxima
        ((-1242 + 5, -1856 + 4), (0, 0)),  # 0.49 / 0.496 round down
        ((-1242 + 6, -1856 + 5), (1, 1)),  # 0.586 / 0.62 round up
    ],
)
def test_wrist_code_conversion(pots, codes) -> None:
    """WP = NINT((WPPOT+1242)/10.23724), WR = NINT((WRPOT+1856)/8.06333), >= 0."""
    assert wrist_codes(*pots) == codes


def test_dead_band() -> None:
    """A code changes only when it moves by 2 or more from the last one sent."""
    band = WristDeadBand()
    seq = [(100, 150), (101, 151), (102, 149), (103, 153), (101, 152), (99, 151)]
    out = [tuple(band(c)) for c in seq]
    assert out == [(100, 150), (100, 150), (102, 150), (102, 153), (102, 153), (99, 151)]


S = np.array(
    [
        [0, 0, 0, 100, 150, 0],
        [10, 20, 30, 101, 150, 0],
        [40, 50, 60, 102, 151, 300],
        [70, 80, 90, 103, 152, 300],
    ]
)


@pytest.mark.parametrize(
    "option,expected",
    [
        ("ignore", S),
        ("replace", np.vstack([S[:3], [[0, 0, 0, 100, 150, 300]]])),
        ("append", np.vstack([S, [[72, 82, 92, 105, 154, 0], [0, 0, 0, 100, 150, 0]]])),
        (
            "reverse",
            np.vstack(
                [
                    S[:3],
                    [
                        [70, 80, 90, 103, 152, 0],
                        [40, 50, 60, 102, 151, 0],
                        [10, 20, 30, 101, 150, 0],
                        [0, 0, 0, 100, 150, 0],
                    ],
                ]
            ),
        ),
    ],
)
def test_end_point_options(option, expected) -> None:
    """Listing labels 310, 260, 270 and 290 of LEARN."""
    np.testing.assert_array_equal(apply_end_point(S, option), expected)


def test_reverse_doubles_50_to_99() -> None:
    sets = np.column_stack([np.arange(50) * 3, np.zeros((50, 4), int), np.zeros(50, int)])
    assert apply_end_point(sets, "reverse").shape == (99, 6)
    with pytest.raises(ValueError, match="option"):
        apply_end_point(sets, "teleport")


def test_opfile_never_overwrites_without_consent(tmp_path) -> None:
    path = opfile("TASK.DAT", tmp_path)
    assert (tmp_path / "NAME.JOB").read_text() == "TASK.DAT\n"
    path.write_text("keep me")
    with pytest.raises(FileExistsError, match="TASK.DAT"):
        opfile("TASK.DAT", tmp_path)
    # a "yes" from the session never stands in for --overwrite
    with pytest.raises(FileExistsError, match="--overwrite"):
        opfile("TASK.DAT", tmp_path, consent=lambda p: True)
    # with --overwrite, OPFILE's answer still decides
    with pytest.raises(FileExistsError, match="answered no"):
        opfile("TASK.DAT", tmp_path, consent=lambda p: False, overwrite=True)
    assert path.read_text() == "keep me"
    assert opfile("TASK.DAT", tmp_path, consent=lambda p: True, overwrite=True) == path
    # NAME.JOB naming another recording is OPFILE's file too: not replaced without the flag
    with pytest.raises(FileExistsError, match="NAME.JOB"):
        opfile("OTHER.DAT", tmp_path)
    assert (tmp_path / "NAME.JOB").read_text() == "TASK.DAT\n"


def test_align_power_check_and_preset() -> None:
    twin = Twin(powered=False, aligned=False)
    lab = LabAssistant(twin)
    result = align(twin.host, Console(on_pause=lab.on_pause))
    assert twin.unit.digital.counters == [100, 150]
    assert result.codes == (100, 150) and not result.waited_for_power
    pitch, roll = twin.wrist_angles_of(100, 150)
    angles = twin.arm.joint_angles()
    assert angles[3] == pytest.approx(pitch, abs=1e-9) and angles[4] == pytest.approx(
        roll, abs=1e-9
    )
    # nobody switches the power on: ALIGN reports it and gives up after its timeout
    twin = Twin(powered=False, aligned=False)
    con = Console()
    with pytest.raises(TimeoutError, match="no power"):
        align(twin.host, con, timeout_s=0.5)
    assert "NO POWER IS DETECTED. PLEASE CHECK POWER SUPPLY." in con.transcript


def _open_fully(twin) -> None:
    h = twin.host
    h.digout(1, LATCH_GRIPPER)
    h.wait(3.0)
    h.digout(0, LATCH_GRIPPER)


def test_selfadj_closes_the_gripper_before_moving() -> None:
    twin = Twin()
    h = twin.host
    h.stport()
    _open_fully(twin)
    assert h.adin(5) > 100
    seen = []
    result = selfadj(
        h,
        [400, 300, -300, 100, 150],
        on_command=lambda t, c: seen.append((t, twin.arm.gripper_pot_voltage())),
    )
    assert result.closed_gripper and result.moved
    assert seen[0][1] * 204.8 < 0.5  # closed before the first POSITN
    # the move lasts as the quintic with SMOOTH's limits says (start from the arm pots)
    plan = plan_section(
        [result.start[:3], [400, 300, -300]], [result.start[3:], [100, 150]], wrist_mode="A"
    )
    assert result.duration_s == pytest.approx(plan.duration_s, abs=0.01)
    h.wait(3.0)
    pots = np.array([h.adin(c) for c in (6, 7, 8)])
    deg = np.abs(pots - [400, 300, -300]) / (4096 / np.array([270, 90, 90]))
    assert np.all(deg < 1.0)
    assert not twin.arm.damaged


def test_large_move_with_open_gripper_damages() -> None:
    """§2.1c: what SELFADJ and GO prevent - a big move with the gripper open."""
    twin = Twin()
    h = twin.host
    h.stport()
    _open_fully(twin)
    h.positn([0, 1500, -1500])
    h.wait(3.0)
    assert twin.arm.damaged


def _learn(tmp_path, text, answers=None, progress=None, overwrite=False):
    twin = Twin()
    ses = parse_session(text)
    handle = attach(Operator(ses), twin)
    lab = LabAssistant(twin, handle)
    con = Console({**ses.answers, **(answers or {})}, on_pause=lab.on_pause)
    path = tmp_path / "T.DAT"
    try:
        result = learn(twin.host, path, con, progress=progress, overwrite=overwrite)
    finally:
        handle.detach()
    return result, twin, path


POSE0 = "0.0 pose body=0 shoulder=0 elbow=0 pitch=60 roll=90\n"


def test_learn_records_mem_and_grip(tmp_path) -> None:
    text = POSE0 + (
        "0.5 mem 0.3\n1.0 move 1.0 body=20 pitch=63\n2.5 mem 0.3\n3.0 grip 0.6\n"
        "4.0 grip 0.2\n4.5 move 1.0 body=0 pitch=60\n6.0 mem 0.3\n6.8 esc\n"
    )
    result, twin, path = _learn(tmp_path, text)
    assert result.status == "done" and result.n_taught == 5
    sets = read_recording(path).sets
    np.testing.assert_array_equal(sets, result.sets)
    body_code = round(20 * 20 / 270 * 204.8)
    assert abs(sets[1, 0] - body_code) <= 1
    # 63 deg = 105 steps, but the +-1 dead-band passed 102 and 104 and holds 104
    assert sets[1, 3] == 104
    assert sets[2, 5] > 50  # GRIP opened: how far is recorded
    assert sets[3, 5] == 0  # GRIP again: closed
    assert np.array_equal(sets[0, :5], sets[4, :5])  # back to the start: no option asked
    assert twin.host.adin(5) <= 0  # closed at the end
    assert (
        path.read_text().splitlines()[0]
        == "    1         0         0         0       100       150    0"
    )


def test_learn_full_at_50_with_warning_at_45(tmp_path) -> None:
    events = "".join(f"{0.5 + 0.45 * k:.2f} mem 0.2\n" for k in range(55))
    result, twin, path = _learn(tmp_path, POSE0 + events + "30 esc\n")
    assert result.status == "full" and result.n_taught == MAX_SETS
    assert len(read_recording(path)) == MAX_SETS
    assert result.warnings == ["WARNING: ONLY 5 MORE MEMORIES LEFT."]
    durations = sorted({round(d, 3) for _, d in twin.beeps})
    assert durations == [0.1, 0.5, 1.0]  # BEEP(1) per set, BEEP(5) at 45, BEEP(10) at 50


def test_interrupted_learn_keeps_every_set(tmp_path) -> None:
    events = "".join(f"{0.5 + 0.5 * k:.2f} mem 0.2\n" for k in range(6))

    def stop(n, _total):
        if n == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _learn(tmp_path, POSE0 + events + "9 esc\n", progress=stop)
    assert len(read_recording(tmp_path / "T.DAT")) == 3


@pytest.mark.parametrize("stop_at", [1, 2])
def test_ctrl_c_under_overwrite_replaces_the_old_recording_only_with_two_sets(
    tmp_path, stop_at
) -> None:
    old = tmp_path / "T.DAT"
    old.write_bytes(b"the old recording\n")
    events = "".join(f"{0.5 + 0.5 * k:.2f} mem 0.2\n" for k in range(4))

    def stop(n, _total):
        if n == stop_at:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _learn(tmp_path, POSE0 + events + "9 esc\n", progress=stop, overwrite=True)
    if stop_at < 2:
        assert old.read_bytes() == b"the old recording\n"
    else:
        assert len(read_recording(old)) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["T.DAT"]


def test_learn_end_point_reverse(tmp_path) -> None:
    text = (
        POSE0
        + "0.5 mem 0.3\n1.0 move 1.0 body=20\n2.5 mem 0.3\n3.0 move 1 body=30\n4.5 mem\n5 esc\n"
    )
    result, _, path = _learn(tmp_path, text, {"end_point": "reverse"})
    assert result.end_point == "reverse" and result.n_records == 5
    sets = read_recording(path).sets
    np.testing.assert_array_equal(sets[3:, :5], sets[1::-1, :5])


def test_go_emergency_stop_and_gripper_closed_at_end() -> None:
    sets = np.array(
        [
            [0, 0, 0, 100, 150, 0],
            [600, 300, -300, 100, 150, 0],
            [600, 300, -300, 100, 150, 300],
            [600, 400, -300, 100, 150, 0],
            [0, 0, 0, 100, 150, 0],
        ]
    )
    trimmed, rep = trim_sets(sets)
    job, _ = smooth_sets(trimmed, cyclic=rep.cyclic, source="T")
    twin = Twin()
    handle = attach(Operator(parse_session(POSE0 + "1.0 esc\n")), twin)

    def on_pause(text):
        if "READY TO GO" in text:
            handle.start()

    result = go(twin.host, job, Console(on_pause=on_pause), cycles=3)
    handle.detach()
    assert result.status == "emergency_stop" and result.cycles == 0
    t_esc = handle.operator.t0 + 1.0
    assert t_esc <= result.log.stopped_s <= t_esc + 0.06  # within one 50 ms ESC poll
    assert (
        result.log.stopped_s
        < result.log.segments[0].t_start_s + job.sections[0].times_ms.sum() / 1e3
    )
    assert twin.host.adin(5) <= 0


def test_go_realigns_the_wrist_and_repeats() -> None:
    """GO's re-alignment option presets 100/150 with the wrist at its reference lines."""
    sets = np.array([[0, 0, 0, 100, 150, 0], [300, 200, -100, 104, 150, 0], [0, 0, 0, 100, 150, 0]])
    trimmed, rep = trim_sets(sets)
    job, _ = smooth_sets(trimmed, cyclic=rep.cyclic, source="T")
    twin = Twin(aligned=False)  # counters arbitrary: the wrist is not absolute
    assert twin.unit.digital.counters != [100, 150]
    lab = LabAssistant(twin)
    result = go(twin.host, job, Console(on_pause=lab.on_pause), cycles=2, realign=True, dwell_s=1)
    assert [a for _, a in lab.actions][:2] == ["wrist to reference", "power cycled with ALIGN on"]
    assert result.status == "done" and result.cycles == 2
    assert len(result.log.goals) == 2 * len(job.sections)
    assert twin.unit.digital.counters == [100, 150]
    pitch, _ = twin.wrist_angles_of(100, 150)
    assert twin.arm.joint_angles()[3] == pytest.approx(pitch, abs=np.radians(0.61))


class _StreamHost:
    """GO's inner-loop routines only: TIMRR reads -1 ms and then ``step_ms`` more at each
    call; POSITN keeps the command sets; ESC is never pressed."""

    def __init__(self, step_ms: float):
        self.ms, self.step_ms, self.sent = -1.0, step_ms, []

    def timrr(self, timer):
        self.ms += self.step_ms
        return self.ms

    def positn(self, cmd):
        self.sent.append(list(cmd))

    def esc(self):
        return False


def _nint_of_horner(polys: list[list[float]], t: float) -> list[int]:
    """The reference: Horner's rule over each polynomial's own terms, then Fortran NINT."""
    from controllers.trajectory.programs.common import _nint

    values = []
    for p in polys:
        acc = 0.0
        for c in p:
            acc = acc * t + c
        values.append(_nint(acc))
    return values


def test_stream_segment_sends_nint_of_the_horner_values():
    """GO's written-out inner loop against Horner's rule and ``_nint`` (Fortran NINT, halves
    away from zero) per joint: the same command sets, the end point sent once its time is
    up, on polynomials that land on halves, negatives and large values."""
    from controllers.trajectory.programs import stream_segment

    polys = [[0.5, 2.5], [-0.25, 1.0, -2.5], [1e-3, -0.2, 3.0, 1500.5]]  # Horner order
    host = _StreamHost(0.5)
    n, stopped = stream_segment(host, polys, 40.2)
    expected = [_nint_of_horner(polys, min(-0.5 + 0.5 * k, 40.2)) for k in range(n)]
    assert not stopped and n == 83 and host.sent == expected
    assert expected[1] == [3, -3, 1501]  # t = 0: the halves round away from zero


def test_stream_segment_evaluates_every_length_of_polynomial_as_horners_rule():
    """Polynomials of one to six terms (a quintic's C1..C6 at most), with coefficients of
    the job files' sizes, give NINT of Horner's rule over their own terms at every clock
    reading; a seventh term is refused naming the joint."""
    from controllers.trajectory.programs import stream_segment

    rng = np.random.default_rng(3)
    scale = [1.0, 1e-1, 1e-3, 1e-5, 1e-8, 1e-11]  # C1..C6 of a segment, t in ms
    for terms in range(1, 7):
        polys = [list(rng.uniform(-2, 2, terms) * scale[:terms][::-1] * 1e3) for _ in range(3)]
        host = _StreamHost(0.75)
        n, _ = stream_segment(host, polys, 300.0)
        for k, sent in enumerate(host.sent):
            assert sent == _nint_of_horner(polys, min(-0.25 + 0.75 * k, 300.0)), (terms, k)
        assert n == len(host.sent) > 300
    with pytest.raises(ValueError, match=r"polys\[1\] has 7 terms"):
        stream_segment(_StreamHost(1.0), [[1.0], [0.0] * 7, [1.0]], 10.0)

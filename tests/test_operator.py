"""Tests of controllers.trajectory.operator: the session format and the scripted teach-arm
operator."""

from __future__ import annotations

import math

import pytest
from conftest import refused_at_line

from controllers.trajectory.operator import (
    LabAssistant,
    Operator,
    SessionError,
    attach,
    parse_session,
    read_session,
)
from controllers.trajectory.replay import EXAMPLE_SESSION

BASIC = """
units deg
answer end_point reverse
0.0 pose body=0 shoulder=0 elbow=0 pitch=60 roll=90
1.0 move 2.0 body=30 shoulder=10
3.5 mem 0.3
4.0 grip 1.2
6.0 esc
"""


def test_parse_basic() -> None:
    s = parse_session(BASIC)
    assert [e.kind for e in s.events] == ["pose", "move", "mem", "grip", "esc"]
    assert s.end_point == "reverse"
    assert s.events[1].duration_s == 2.0
    assert s.events[1].targets_rad == ((0, math.radians(30)), (1, math.radians(10)))
    assert s.duration_s == pytest.approx(6.0)
    assert (s.n_mem, s.n_grip) == (1, 1)


def test_pose_interpolation_and_switches() -> None:
    op = Operator(parse_session(BASIC), t0=10.0)
    assert op.pose_at(10.5)[0] == 0.0
    # smoothstep: half-way in time is half-way in angle
    assert op.pose_at(12.0)[0] == pytest.approx(math.radians(15), rel=1e-12)
    assert op.pose_at(11.5)[0] == pytest.approx(math.radians(30) * (0.25**2 * (3 - 0.5)))
    assert op.pose_at(20.0)[:3] == pytest.approx([math.radians(30), math.radians(10), 0.0])
    assert op.pose_at(12.0)[3] == pytest.approx(math.radians(60))
    assert op.switches_at(13.6) == (False, True)
    assert op.switches_at(14.5) == (True, False)
    assert op.switches_at(15.3) == (False, False)
    assert not op.esc_pressed(15.9)
    assert op.esc_pressed(16.0)
    assert not op.esc_pressed(16.5)  # taken once


#: A first event the later ones follow (all five joints at 0), as the bad sessions below
#: start.
POSE = "0.0 pose body=0 shoulder=0 elbow=0 pitch=0 roll=0\n"


@pytest.mark.parametrize(
    "text,line,problem",
    [
        ("0.0 mem", 1, "first event must be a pose"),
        ("0.0 pose body=0", 1, "all five"),
        (POSE + "-1 esc", 2, ">= 0"),
        (POSE + "2 esc\n1 esc", 3, "not decrease"),
        (POSE + "1 jump", 2, "event must be"),
        (POSE + "1 move 2 wrist=3", 2, "joint must"),
        (POSE + "1 move 2 body=x", 2, "not a number"),
        (POSE + "1 move 2 body=1\n2 move 1 body=2", 3, "overlaps"),
        (POSE + "1 mem -1", 2, "> 0 s"),
        ("answer end_point sideways", 1, "must be one of"),
        ("units grad", 1, "units"),
        ("# nothing", 1, "no events"),
    ],
)
def test_session_errors(tmp_path, text, line, problem) -> None:
    refused_at_line(read_session, tmp_path / "bad.session", text, SessionError, problem, line)


def test_example_session() -> None:
    s = read_session(EXAMPLE_SESSION)
    assert (s.n_mem, s.n_grip) == (6, 2)
    assert s.end_point == "replace"


def test_attach_moves_the_teach_arm_as_time_passes() -> None:
    from twin.system import Twin

    twin = Twin()
    handle = attach(Operator(parse_session(BASIC)), twin)
    lab = LabAssistant(twin, handle)
    lab.on_pause("THE ROBOT IS READY TO BE TAUGHT.")
    host = twin.host
    host.stport()
    body0 = host.adin(0)
    host.wait(3.2)  # the move has ended
    body1 = host.adin(0)
    # 30 degrees on the body pot: 20 V over 270 degrees, 204.8 codes/V
    assert body1 - body0 == pytest.approx(30 * 20 / 270 * 204.8, abs=1.0)
    host.wait(0.35)  # inside the MEM hold (3.5..3.8 s)
    assert host.distat(1) == 1 and host.distat(0) == 0
    host.wait(0.6)  # inside the GRIP hold
    assert host.distat(0) == 1
    host.wait(2.0)
    assert host.esc() is True
    assert host.esc() is False
    handle.detach()
    assert "advance" not in twin.__dict__

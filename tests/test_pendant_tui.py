"""`tasrobot pendant` in a real terminal: tmux runs it, send-keys types, capture-pane reads.

Skipped where tmux is not installed (CI installs it in its setup step).
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import time
import uuid
from pathlib import Path

import numpy as np
import pytest

from controllers.trajectory.jobfile import read_recording
from controllers.trajectory.replay import compile_recording, replay
from twin.mjcf.code_ranges import model_codes

TMUX = shutil.which("tmux")
pytestmark = pytest.mark.skipif(TMUX is None, reason="tmux is not installed (apt install tmux)")
TASROBOT = str(Path(sys.executable).with_name("tasrobot"))


class Pane:
    """One tmux session on a private socket, running one command."""

    def __init__(self, command: str, cols: int = 100, rows: int = 30):
        self.socket = f"tasrobot-test-{uuid.uuid4().hex[:8]}"
        self._tmux("new-session", "-d", "-s", "p", "-x", str(cols), "-y", str(rows), command)

    def _tmux(self, *args: str) -> str:
        out = subprocess.run(
            [TMUX, "-L", self.socket, *args], capture_output=True, text=True, timeout=20
        )
        return out.stdout

    def keys(self, *keys: str) -> None:
        self._tmux("send-keys", "-t", "p", *keys)

    def screen(self) -> str:
        return self._tmux("capture-pane", "-p", "-J", "-t", "p")

    def wait_for(self, pattern: str, timeout_s: float = 40.0) -> str:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            text = self.screen()
            if re.search(pattern, text):
                return text
            time.sleep(0.1)
        raise AssertionError(f"no {pattern!r} on the screen within {timeout_s} s:\n{self.screen()}")

    def code(self, joint: str) -> int:
        m = re.search(rf"^{joint}\s+-?[\d.]+\s+(-?\d+)", self.screen(), re.M)
        assert m, self.screen()
        return int(m.group(1))

    def close(self) -> None:
        self._tmux("kill-server")


@pytest.fixture
def pane_factory():
    panes: list[Pane] = []

    def make(command: str, **kw) -> Pane:
        panes.append(Pane(command, **kw))
        return panes[-1]

    yield make
    for p in panes:
        p.close()


def _pendant(out: Path, *extra: str) -> str:
    args = " ".join([TASROBOT, "pendant", "--out", str(out), "--realtime", "2", *extra])
    return f"{args}; echo EXIT=$?; sleep 120"


def _jog(pane: Pane, key: str, joint: str, times: int) -> None:
    for _ in range(times):
        before = pane.code(joint)
        pane.keys(key)
        deadline = time.monotonic() + 10
        while pane.code(joint) == before and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.3)  # the jog (0.25 s simulated at x2) has finished


def _mem(pane: Pane, n_after: int, key: str = "m") -> None:
    pane.keys(key)
    pane.wait_for(rf"SETS\s+{n_after}/50")


def test_pendant_teaches_a_job_that_replays_within_a_degree(tmp_path, pane_factory):
    """Two joints moved, five MEM sets and one GRIP set (LEARN records a set per GRIP press,
    §7.2b), ESC, the end-point question answered; the file holds those sets and replays."""
    out = tmp_path / "KEYS.DAT"
    pane = pane_factory(_pendant(out))
    pane.wait_for("TEACHING")
    pane.keys("x")  # a bad key: ignored, with a hint
    pane.wait_for("'x' does nothing")
    _jog(pane, "q", "body", 2)
    _mem(pane, 1)
    _jog(pane, "w", "shoulder", 2)
    _mem(pane, 2)
    pane.keys("o")  # GRIP: the gripper opens, LEARN records the opening
    pane.wait_for(r"SETS\s+3/50\s+gripper OPEN")
    _mem(pane, 4, key="Space")
    _jog(pane, "a", "body", 1)
    _mem(pane, 5)
    _jog(pane, "s", "shoulder", 1)
    _mem(pane, 6)
    shown = pane.screen()
    pane.keys("Escape")
    pane.wait_for("END-POINT")
    pane.keys("i")
    text = pane.wait_for("EXIT=0")
    assert "sets taught    6" in text

    sets = read_recording(out).sets
    assert sets.shape == (6, 6)
    body, shoulder = sets[:, 0], sets[:, 1]
    jog_body = 1.25 * model_codes().codes_per_deg[0]  # one jog: 0.25 s at 5 °/s
    jog_shoulder = 1.25 * model_codes().codes_per_deg[1]
    np.testing.assert_allclose(body, np.array([2, 2, 2, 2, 1, 1]) * jog_body, atol=2)
    np.testing.assert_allclose(shoulder, np.array([0, 2, 2, 2, 2, 1]) * jog_shoulder, atol=2)
    assert sets[-1, 0] == int(re.search(r"^body\s+\S+\s+(-?\d+)", shown, re.M).group(1))
    assert sets[0, 5] == 0 and sets[1, 5] == 0  # closed until GRIP
    assert (sets[2:, 5] > 0).all()  # the opening is kept in every later set
    assert (sets[:, 2:5] == sets[0, 2:5]).all()  # elbow, pitch and roll untouched

    _, _, job_path = compile_recording(out)
    result, _ = replay(job_path, cycles=1)
    s = result.summary
    assert max(s.goal_error_deg) < 1.0, s.goal_error_deg
    assert s.gripper_ok and s.wrist_ok and not s.damage


def test_ctrl_c_keeps_the_sets_and_exits_130(tmp_path, pane_factory):
    out = tmp_path / "CUT.DAT"
    pane = pane_factory(_pendant(out, "--end-point", "ignore"))
    pane.wait_for("TEACHING")
    _mem(pane, 1)
    _jog(pane, "e", "elbow", 1)
    _mem(pane, 2)
    pane.keys("C-c")
    text = pane.wait_for("EXIT=130")
    assert "status         done (Ctrl-C)" in text
    sets = read_recording(out).sets
    assert sets.shape == (2, 6)
    assert sets[1, 2] - sets[0, 2] == pytest.approx(1.25 * model_codes().codes_per_deg[2], abs=2)


def test_a_terminal_too_small_says_so(tmp_path, pane_factory):
    pane = pane_factory(_pendant(tmp_path / "X.DAT"), cols=60, rows=15)
    text = pane.wait_for("EXIT=2")
    assert "the terminal is 60x15; the pendant needs at least 72x22" in text
    assert "Traceback" not in text
    assert not (tmp_path / "X.DAT").exists()


def test_an_existing_recording_is_refused_without_overwrite(tmp_path, pane_factory):
    out = tmp_path / "OLD.DAT"
    out.write_text("keep me\n")
    pane = pane_factory(_pendant(out))
    text = pane.wait_for("EXIT=2")
    assert "exists; pass --overwrite to replace it" in text
    assert "Traceback" not in text
    assert out.read_text() == "keep me\n"


def test_an_existing_recording_is_kept_when_opfile_is_answered_no(tmp_path, pane_factory):
    out = tmp_path / "OLD.DAT"
    out.write_text("keep me\n")
    pane = pane_factory(_pendant(out, "--overwrite"))
    pane.wait_for("OLD.DAT EXISTS. OVERWRITE IT")
    pane.keys("n")
    text = pane.wait_for("EXIT=2")
    assert "answered no; give another name" in text
    assert out.read_text() == "keep me\n"


def test_shrinking_the_terminal_mid_session_shows_a_notice_and_keys_still_work(
    tmp_path, pane_factory
):
    out = tmp_path / "SMALL.DAT"
    pane = pane_factory(_pendant(out, "--end-point", "ignore"))
    pane.wait_for("TEACHING")
    pane._tmux("resize-window", "-t", "p", "-x", "50", "-y", "12")
    pane.wait_for("TERMINAL TOO SMALL: 50x12")
    pane.keys("m")  # MEM still records while the notice is up
    pane._tmux("resize-window", "-t", "p", "-x", "100", "-y", "30")
    pane.wait_for(r"SETS\s+1/50")
    pane.keys("Escape")
    text = pane.wait_for("EXIT=1")  # one set is not enough for a job (LEARN says so)
    assert "DATA RECORDED WILL NOT BE ENOUGH" in text or "not_enough" in text
    assert read_recording(out).sets.shape == (1, 6)


@pytest.mark.slow
def test_overwrite_answered_yes_replaces_the_recording(tmp_path, pane_factory):
    out = tmp_path / "OLD.DAT"
    out.write_text("keep me\n")
    pane = pane_factory(_pendant(out, "--overwrite", "--end-point", "ignore"))
    pane.wait_for("OLD.DAT EXISTS. OVERWRITE IT")
    pane.keys("y")
    pane.wait_for("TEACHING")
    _mem(pane, 1)
    _jog(pane, "e", "elbow", 1)
    _mem(pane, 2)
    pane.keys("Escape")
    pane.wait_for("EXIT=0")
    assert read_recording(out).sets.shape == (2, 6)
    assert (tmp_path / "NAME.JOB").read_text() == "OLD.DAT\n"


@pytest.mark.slow
def test_ctrl_c_before_the_first_mem_under_overwrite_keeps_the_old_recording(
    tmp_path, pane_factory
):
    out = tmp_path / "OLD.DAT"
    out.write_text("keep me\n")
    pane = pane_factory(_pendant(out, "--overwrite"))
    pane.wait_for("OLD.DAT EXISTS. OVERWRITE IT")
    pane.keys("y")
    pane.wait_for("TEACHING")
    pane.keys("C-c")
    text = pane.wait_for("EXIT=130")
    assert "interrupted; the existing recording is kept" in text
    assert out.read_text() == "keep me\n" and not (tmp_path / "NAME.JOB").exists()


def _gripper_z(pane: Pane) -> float:
    m = re.search(r"gripper mm\s+teach arm x\s*-?[\d.]+ y\s*-?[\d.]+ z\s*(-?[\d.]+)", pane.screen())
    assert m, pane.screen()
    return float(m.group(1))


@pytest.mark.slow
def test_cartesian_jogging_shows_its_mode_the_gripper_and_the_reach(tmp_path, pane_factory):
    out = tmp_path / "CART.DAT"
    pane = pane_factory(_pendant(out, "--end-point", "ignore", "--speed", "4"))
    pane.wait_for("TEACHING")
    assert "JOINT jog 20 deg/s" in pane.screen()
    pane.keys("c")
    pane.wait_for("CARTESIAN jog 40 mm/s")
    assert "q/a x  w/s y  e/d z" in pane.screen()
    z0 = _gripper_z(pane)
    _mem(pane, 1)
    pane.keys("e")  # +z: one jog, 10 mm
    deadline = time.monotonic() + 10
    while _gripper_z(pane) < z0 + 9.9 and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _gripper_z(pane) == pytest.approx(z0 + 10.0, abs=0.1)
    _mem(pane, 2)
    for _ in range(16):  # +z on, into the singular pose at the elbow's end
        pane.keys("e")
        time.sleep(0.15)
    pane.wait_for(r"Cartesian jog stopped: near a singular pose \(\+z\)")
    pane.keys("Escape")
    text = pane.wait_for("EXIT=0")
    assert "sets taught    2" in text

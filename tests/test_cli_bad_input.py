"""Every ``tasrobot`` command on a bad input, in a folder of files.

Each run must exit 2 with one ``tasrobot CMD: error: ...`` line, print no traceback,
and leave every file that was there byte-identical with none added (no temporary, no
lock). The default suite runs each command through ``main`` in this process; ``-m slow``
runs each as a user does, a subprocess of its own. Then the things only a real process
shows: two runs that want the same recording (the second is refused at its start,
naming ``--overwrite`` or the lock, and the first one's file survives), and Ctrl-C while
the command is still loading (exit 130).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from controllers.trajectory.jobfile import LearnRecording, write_recording
from files import lock_name

EXE = [sys.executable, "-c", "import sys; from tasrobot.cli import main; sys.exit(main())"]
SESSION = """answer overwrite yes
0.0 pose body=0 shoulder=0 elbow=0 pitch=60 roll=90
0.5 mem 0.3
1.0 move 1.0 body=15
2.3 mem 0.3
2.8 esc
"""

#: command -> (argv after "tasrobot", what the error line must contain)
BAD_RUNS = {
    "demo": (["demo", "--stages", "exercise", "--out", "MINE.rrd"], "--overwrite"),
    "info": (["info", "--positions", "1"], "--positions"),
    "step": (["step", "--joint", "body", "--rrd", "MINE.rrd"], "--overwrite"),
    "identify": (["identify", "--joint", "body", "--record", "REC.npz"], "--overwrite"),
    "d2c": (["d2c", "--num", "1", "--den", "1", "-2", "--dt", "0.1", "--integrator"], "z = 2"),
    "design": (["design", "--joint", "body", "--gain", "-5", "--no-twin"], "gain"),
    "teach": (["teach", "yes.session", "--out", "PICK.DAT"], "--overwrite"),
    "compile": (["compile", "PICK.DAT", "--out", "PICK.DAT", "--overwrite"], "being read"),
    "replay": (["replay", "BUFFER.JOB", "--rrd", "MINE.rrd"], "--overwrite"),
    "bench": (["bench", "--only", "nothing"], "--only"),
    "pendant": (["pendant", "--out", "PICK.DAT"], "needs a terminal"),
    "sweep": (["sweep", "bad.sweep.toml"], "unknown table 'experiment'"),
    "calibrate": (["calibrate", "--write", "--out", "MINE.rrd"], "--overwrite"),
    "control": (["control", "step", "--law", "fuzzy"], "--law must be one of"),
    "structures": (["structures", "--joint", "body", "--criterion", "bic"], "--criterion"),
    "frequency": (["frequency", "--joint", "body", "--png", "MINE.rrd"], "--overwrite"),
    "validate": (["validate", "PICK.DAT", "--from", "PICK.DAT"], "not JSON"),
    "fidelity": (["fidelity", "--only", "9"], "--only"),
}


def _folder(tmp_path: Path) -> Path:
    work = tmp_path / "lab"
    work.mkdir()
    sets = np.array([[0, 0, 0, 100, 150, 0], [200, 100, 0, 100, 150, 0], [0, 0, 0, 100, 150, 0]])
    write_recording(work / "PICK.DAT", LearnRecording(sets))
    (work / "yes.session").write_text(SESSION)
    (work / "bad.sweep.toml").write_text('experiment = "identify"\n')  # not in a table
    (work / "MINE.rrd").write_bytes(b"a recording the user keeps")
    (work / "REC.npz").write_bytes(b"an identification record")
    (work / "NAME.JOB").write_text("PICK.DAT\n")
    from controllers.trajectory.replay import compile_recording

    compile_recording(work / "PICK.DAT")
    return work


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def _run(argv, cwd, timeout=120) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    return subprocess.run(
        [*EXE, *argv], cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env
    )


def test_every_command_has_a_bad_run() -> None:
    from tasrobot.cli import COMMANDS

    assert set(BAD_RUNS) == set(COMMANDS)


def _refused(command: str, code: int, out: str, err: str) -> None:
    """The run exited 2 with one ``tasrobot COMMAND: error:`` line naming the bad input."""
    assert code == 2, err
    assert "Traceback" not in err + out
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"tasrobot {command}: error: ") and BAD_RUNS[command][1] in last, last


@pytest.fixture(scope="module")
def lab(tmp_path_factory) -> Path:
    """The folder of files, built once: each in-process run checks it leaves it unchanged."""
    return _folder(tmp_path_factory.mktemp("cli"))


@pytest.mark.parametrize("command", sorted(BAD_RUNS))
def test_bad_input_in_process_exits_2_and_changes_no_file(lab, command, capsys, monkeypatch):
    from tasrobot.cli import main

    monkeypatch.chdir(lab)
    before = _snapshot(lab)
    try:
        code = main(BAD_RUNS[command][0])
    except SystemExit as exc:  # argparse's own refusals
        code = exc.code
    out, err = capsys.readouterr()
    _refused(command, code, out, err)
    assert _snapshot(lab) == before


@pytest.fixture(scope="module")
def bad_runs(tmp_path_factory):
    """Every bad run at once (they are independent), the folder before and after them."""
    lab = _folder(tmp_path_factory.mktemp("cli"))
    before = _snapshot(lab)
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    procs = {
        name: subprocess.Popen(
            [*EXE, *argv],
            cwd=lab,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )  # fmt: skip
        for name, (argv, _) in BAD_RUNS.items()
    }
    done = {name: (p.wait(timeout=300), *p.communicate()) for name, p in procs.items()}
    return done, before, _snapshot(lab)


@pytest.mark.slow
@pytest.mark.parametrize("command", sorted(BAD_RUNS))
def test_bad_input_exits_2_without_traceback_and_changes_no_file(bad_runs, command) -> None:
    done, before, after = bad_runs
    _refused(command, *done[command])
    assert after == before


def test_two_runs_writing_one_recording_cannot_both_succeed(tmp_path) -> None:
    argv = ["step", "--joint", "elbow", "--duration", "60", "--rrd", "SAME.rrd", "--json"]
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    first = subprocess.Popen([*EXE, *argv], cwd=tmp_path, env=env, stdout=subprocess.DEVNULL)
    lock = tmp_path / lock_name((tmp_path / "SAME.rrd").resolve())
    t0 = time.monotonic()
    while not lock.exists() and first.poll() is None and time.monotonic() - t0 < 60:
        time.sleep(0.05)
    assert lock.exists(), "the first run never claimed its recording"
    second = _run([*argv, "--overwrite"], tmp_path)
    still_running = first.poll() is None
    assert first.wait(timeout=120) == 0
    assert second.returncode == 2 and "being written by another run" in second.stderr
    assert "Traceback" not in second.stderr
    # refused at its start, while the first still runs, printing no result of its own
    assert still_running and second.stdout == ""
    assert (tmp_path / "SAME.rrd").stat().st_size > 1000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["SAME.rrd"]


def test_ctrl_c_while_loading_exits_130_without_traceback(tmp_path) -> None:
    """The signal comes once the command has started (its progress line is out: the
    command's own handler is in place) and the twin is loading or running."""
    import select

    env = dict(os.environ, PYTHONWARNINGS="ignore")
    proc = subprocess.Popen(
        # the longest step the command takes, far longer than it takes to start
        [*EXE, "step", "--joint", "body", "--duration", "60"],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    started = b""
    deadline = time.monotonic() + 120
    while b"step test" not in started and proc.poll() is None and time.monotonic() < deadline:
        if select.select([proc.stderr], [], [], 1.0)[0]:
            started += os.read(proc.stderr.fileno(), 4096)
    assert b"step test" in started, started
    proc.send_signal(signal.SIGINT)
    _, rest = proc.communicate(timeout=60)
    err = (started + rest).decode(errors="replace")
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "interrupted" in err

"""Tests of the one write policy (:mod:`files`) and its text reader."""

from __future__ import annotations

import argparse
import contextlib
import errno
import fcntl
import os
import re
import shutil
import stat
import subprocess
import sys
import tempfile
from pathlib import Path

import hypothesis
import numpy as np
import pytest

from files import (
    DiskFullError,
    FileRefusedError,
    TargetExistsError,
    check_input,
    check_output_path,
    claim,
    claim_folder,
    commit_together,
    folder_file,
    lock_name,
    read_text,
    write_bytes,
    write_text,
)


def _listing(folder) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def test_new_file_is_written_whole_and_leaves_nothing_beside_it(tmp_path) -> None:
    path = write_text(tmp_path / "A.DAT", "one\ntwo\n")
    assert path.read_text() == "one\ntwo\n"
    assert _listing(tmp_path) == ["A.DAT"]
    mask = os.umask(0)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask  # not mkstemp's 0600


def test_existing_file_needs_overwrite_and_the_message_names_the_flag(tmp_path) -> None:
    path = tmp_path / "A.DAT"
    path.write_bytes(b"keep")
    with pytest.raises(TargetExistsError, match="--overwrite") as exc:
        write_text(path, "new")
    assert isinstance(exc.value, FileExistsError) and isinstance(exc.value, ValueError)
    assert "overwrite=True" not in str(exc.value)
    assert path.read_bytes() == b"keep"
    write_text(path, "new", overwrite=True)
    assert path.read_text() == "new" and _listing(tmp_path) == ["A.DAT"]


def test_an_error_while_writing_leaves_the_old_file_and_no_temporary(tmp_path) -> None:
    path = tmp_path / "A.JOB"
    path.write_bytes(b"old job")

    def half_then_fail(tmp):
        tmp.write_text("half a job")
        raise KeyboardInterrupt

    with claim(path, overwrite=True) as target, pytest.raises(KeyboardInterrupt):
        target.write_with(half_then_fail)
    assert path.read_bytes() == b"old job"
    assert _listing(tmp_path) == ["A.JOB"]


@pytest.mark.parametrize("bad", ["", "   ", None])
@pytest.mark.parametrize("check", [check_output_path, claim_folder, check_input, read_text])
def test_empty_path_is_refused(bad, check) -> None:
    with pytest.raises(FileRefusedError, match="the path is empty"):
        check(bad)


def test_directory_and_file_as_folder_are_refused(tmp_path) -> None:
    with pytest.raises(FileRefusedError, match="is a directory"):
        claim(tmp_path)
    with pytest.raises(FileRefusedError, match="names a directory"):
        claim(str(tmp_path / "new") + "/")
    (tmp_path / "plain").write_text("x")
    with pytest.raises(FileRefusedError, match="is not a directory"):
        claim(tmp_path / "plain" / "A.DAT")


def test_the_file_being_read_is_refused_even_with_overwrite(tmp_path) -> None:
    src = tmp_path / "SELF.DAT"
    src.write_bytes(b"the recording")
    with pytest.raises(FileRefusedError, match="being read"):
        claim(tmp_path / "." / "SELF.DAT", overwrite=True, reads=[src])
    assert src.read_bytes() == b"the recording"


def test_a_second_claim_is_refused_while_another_process_holds_the_lock(tmp_path) -> None:
    path = tmp_path / "SAME.rrd"
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; from files import claim; "
            f"t = claim({str(path)!r}); print('held', flush=True); time.sleep(30)",
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(FileRefusedError, match=f"process {holder.pid}"):
            claim(path, overwrite=True)
    finally:
        holder.kill()
        holder.wait()
    # the holder died without releasing: the kernel dropped its lock, the file is free
    with claim(path) as t:
        t.write_bytes(b"mine")
    assert path.read_bytes() == b"mine" and _listing(tmp_path) == ["SAME.rrd"]


def test_nested_claim_in_one_process_shares_the_lock(tmp_path) -> None:
    path = tmp_path / "B.JOB"
    with claim(path) as outer:
        write_text(outer.path, "from a library writer")  # no self-deadlock
        assert (tmp_path / lock_name(path.resolve())).exists()
    assert path.read_text() == "from a library writer"
    assert _listing(tmp_path) == ["B.JOB"]


def test_a_file_appearing_meanwhile_is_not_clobbered(tmp_path) -> None:
    path = tmp_path / "C.npz"
    with claim(path) as target:
        path.write_bytes(b"someone else's")  # behind the lock's back
        with pytest.raises(TargetExistsError):
            target.write_bytes(b"mine")
    assert path.read_bytes() == b"someone else's"
    write_bytes(path, b"mine", overwrite=True)
    assert path.read_bytes() == b"mine"


def test_read_text_names_the_file_in_every_error(tmp_path) -> None:
    with pytest.raises(FileNotFoundError, match="MISSING.DAT"):
        read_text(tmp_path / "MISSING.DAT")
    with pytest.raises(FileRefusedError, match="is a directory"):
        read_text(tmp_path)
    wide = tmp_path / "WIDE.DAT"
    wide.write_bytes("    1\n".encode("utf-16"))
    with pytest.raises(FileRefusedError, match=r"WIDE.DAT, line 1: not a text file"):
        read_text(wide)
    latin = tmp_path / "LATIN.DAT"
    latin.write_bytes(b"ok\nr\xe9\n")
    with pytest.raises(FileRefusedError, match=r"LATIN.DAT, line 2: not UTF-8"):
        read_text(latin)
    bom = tmp_path / "BOM.DAT"
    bom.write_bytes(b"\xef\xbb\xbf    T\n")
    assert read_text(bom) == "    T\n"


def test_missing_folders_are_made_and_removed_again_if_nothing_was_written(tmp_path) -> None:
    deep = tmp_path / "a" / "b" / "REC.rrd"
    with claim(deep):
        assert (tmp_path / "a" / "b").is_dir()
    assert _listing(tmp_path) == []
    write_text(deep, "x")
    assert deep.read_text() == "x" and _listing(deep.parent) == ["REC.rrd"]


# -- targets that are not files ---------------------------------------------------------


def test_a_fifo_a_device_and_links_to_them_are_never_replaced(tmp_path) -> None:
    fifo = tmp_path / "PIPE.rrd"
    os.mkfifo(fifo)
    to_null = tmp_path / "NULL.rrd"
    to_null.symlink_to("/dev/null")
    dangling = tmp_path / "GONE.npz"
    dangling.symlink_to(tmp_path / "nowhere.npz")
    for target, problem in (
        (fifo, "is a FIFO, not a regular file"),
        ("/dev/null", "is a character device"),
        (to_null, "is a character device"),
        (dangling, "a link to nothing"),
    ):
        with pytest.raises(FileRefusedError, match=problem):
            write_bytes(target, b"x", overwrite=True)
    assert fifo.is_fifo() and to_null.is_symlink() and dangling.is_symlink()
    assert sorted(_listing(tmp_path)) == ["GONE.npz", "NULL.rrd", "PIPE.rrd"]


def test_a_path_ending_in_a_separator_names_a_folder(tmp_path) -> None:
    for path in (f"{tmp_path}/NEW/", f"{tmp_path}/jobs/"):
        with pytest.raises(FileRefusedError, match="ends with a separator"):
            claim(path)
    assert _listing(tmp_path) == []


def test_a_link_to_a_file_is_written_through_and_shares_its_lock(tmp_path) -> None:
    real = tmp_path / "REAL.JOB"
    real.write_bytes(b"old")
    link = tmp_path / "LINK.JOB"
    link.symlink_to(real.name)
    with claim(link, overwrite=True) as first:
        # the second name of the same file: the same lock, taken by another open file
        fd = os.open(tmp_path / lock_name(real.resolve()), os.O_RDWR)
        try:
            with pytest.raises(BlockingIOError):
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        finally:
            os.close(fd)
        first.write_bytes(b"new")
    assert link.is_symlink() and real.read_bytes() == b"new"
    assert _listing(tmp_path) == ["LINK.JOB", "REAL.JOB"]


@pytest.mark.parametrize("plant", ["symlink", "hardlink"])
def test_a_link_planted_as_the_lock_is_refused_and_its_target_kept(tmp_path, plant) -> None:
    precious = tmp_path / "precious.txt"
    precious.write_bytes(b"the user's notes\n")
    target = tmp_path / "S.npz"
    lock = tmp_path / lock_name(target.resolve())
    (lock.symlink_to if plant == "symlink" else lock.hardlink_to)(precious)
    with pytest.raises(FileRefusedError, match="lock"):
        write_bytes(target, b"record")
    assert precious.read_bytes() == b"the user's notes\n" and not target.exists()


def test_a_legal_name_of_255_bytes_fits_with_its_lock_and_temporary(tmp_path) -> None:
    path = tmp_path / ("R" * 251 + ".npz")
    write_bytes(path, b"ok")
    assert path.read_bytes() == b"ok" and _listing(tmp_path) == [path.name]


def test_a_full_disk_is_one_error_naming_the_file_and_keeps_the_old_file(
    tmp_path, monkeypatch
) -> None:
    path = tmp_path / "A.npz"
    path.write_bytes(b"old record")

    def full(_tmp):
        raise OSError(errno.ENOSPC, "No space left on device")

    with (
        claim(path, overwrite=True) as t,
        pytest.raises(DiskFullError, match="A.npz.*disk is full"),
    ):
        t.write_with(full)
    assert path.read_bytes() == b"old record" and _listing(tmp_path) == ["A.npz"]


def test_together_claims_replace_every_file_or_none(tmp_path) -> None:
    a, b = tmp_path / "A.npz", tmp_path / "B.rrd"
    a.write_bytes(b"old a")
    b.write_bytes(b"old b")
    with contextlib.ExitStack() as stack:
        ta = stack.enter_context(claim(a, overwrite=True, together=True))
        stack.enter_context(claim(b, overwrite=True, together=True))
        write_bytes(a, b"new a", overwrite=True)  # a library writer: waits
        assert a.read_bytes() == b"old a"
        with pytest.raises(DiskFullError):
            with claim(b, overwrite=True) as inner:
                inner.write_with(lambda _t: (_ for _ in ()).throw(OSError(errno.ENOSPC, "full")))
    assert a.read_bytes() == b"old a" and b.read_bytes() == b"old b"
    assert _listing(tmp_path) == ["A.npz", "B.rrd"] and ta._pending == []
    with (
        claim(a, overwrite=True, together=True) as ta,
        claim(b, overwrite=True, together=True) as tb,
    ):
        write_bytes(a, b"new a", overwrite=True)
        write_bytes(b, b"new b", overwrite=True)
        commit_together([ta, tb])
    assert a.read_bytes() == b"new a" and b.read_bytes() == b"new b"
    assert _listing(tmp_path) == ["A.npz", "B.rrd"]


# -- readers ----------------------------------------------------------------------------


def test_read_text_reads_only_regular_files_no_larger_than_the_limit(tmp_path) -> None:
    fifo = tmp_path / "PIPE.DAT"
    os.mkfifo(fifo)
    with pytest.raises(FileRefusedError, match="PIPE.DAT.*is a FIFO"):
        read_text(fifo)
    with pytest.raises(FileRefusedError, match="/dev/zero.*character device"):
        read_text("/dev/zero")
    big = tmp_path / "BIG.DAT"
    big.write_bytes(b"x" * 101)
    with pytest.raises(FileRefusedError, match="BIG.DAT.* is 101 bytes; .* at most 100"):
        read_text(big, "recording", max_bytes=100)
    assert read_text(big, max_bytes=101) == "x" * 101
    with pytest.raises(FileRefusedError, match="FIFO"):
        check_input(fifo, "record")


# -- folders ----------------------------------------------------------------------------


def test_a_folder_has_one_writer_and_no_name_leaves_it(tmp_path) -> None:
    out = tmp_path / "sweep-x"
    with claim_folder(out):
        with pytest.raises(FileRefusedError, match="being written by another run"):
            claim_folder(tmp_path / "." / "sweep-x")
    with claim_folder(out):
        pass  # released: free again
    for bad in ("../escaped", "a/b", "..", ".", "", "x" * 256):
        with pytest.raises(FileRefusedError, match="not a plain file name"):
            folder_file(out, bad)
    assert folder_file(out, "rows.json") == out / "rows.json"
    (tmp_path / "plain").write_text("x")
    with pytest.raises(FileRefusedError, match="is not a directory"):
        claim_folder(tmp_path / "plain")
    assert _listing(tmp_path) == ["plain"]  # the folder the claims made, empty, is gone


# -- the property -----------------------------------------------------------------------

_KINDS = ("missing", "regular", "fifo", "dir", "link_regular", "link_dev", "dangling")


def _make(path, kind) -> None:
    if kind == "regular":
        path.write_bytes(b"old")
    elif kind == "fifo":
        os.mkfifo(path)
    elif kind == "dir":
        path.mkdir()
    elif kind == "link_regular":
        (path.parent / "other.dat").write_bytes(b"other")
        path.symlink_to("other.dat")
    elif kind == "link_dev":
        path.symlink_to("/dev/null")
    elif kind == "dangling":
        path.symlink_to("nowhere.dat")


def _tree(root) -> dict[str, tuple[int, bytes | None]]:
    out = {}
    for p in sorted(root.rglob("*")):
        st = os.lstat(p)
        data = p.read_bytes() if stat.S_ISREG(st.st_mode) else None
        out[str(p.relative_to(root))] = (stat.S_IFMT(st.st_mode), data)
    return out


@hypothesis.settings(max_examples=40, deadline=None)
@hypothesis.given(
    kind=hypothesis.strategies.sampled_from(_KINDS),
    name=hypothesis.strategies.text(
        hypothesis.strategies.characters(blacklist_characters="/\x00", codec="utf-8"),
        min_size=1,
        max_size=40,
    ),
    trailing=hypothesis.strategies.booleans(),
    overwrite=hypothesis.strategies.booleans(),
)
def test_the_policy_never_replaces_a_non_regular_file_nor_writes_outside_the_folder(
    kind, name, trailing, overwrite
) -> None:
    hypothesis.assume(name not in (".", ".."))
    with tempfile.TemporaryDirectory() as top:
        root = Path(top)
        (root / "outside.txt").write_bytes(b"outside")
        folder = root / "work"
        folder.mkdir()
        path = folder / name
        _make(path, kind)
        before = _tree(root)
        try:
            write_bytes(str(path) + ("/" if trailing else ""), b"new", overwrite=overwrite)
            wrote = True
        except FileRefusedError:
            wrote = False
        after = _tree(root)
        changed = {k for k in set(before) | set(after) if before.get(k) != after.get(k)}
        if not wrote:
            assert changed == set()
            return
        assert not trailing and kind in ("missing", "regular", "link_regular")
        assert kind == "missing" or overwrite
        written = "work/other.dat" if kind == "link_regular" else f"work/{name}"
        assert changed == {written} and after[written] == (stat.S_IFREG, b"new")


# -- a full disk ------------------------------------------------------------------------


@pytest.fixture
def full_disk(tmp_path):
    """A 64 KiB tmpfs (made here: needs root), handed over empty; ``fill()`` fills it."""
    if os.geteuid() != 0:
        pytest.skip("a full disk is a 64 KiB tmpfs, and mounting one needs root")
    disk = tmp_path / "disk"
    disk.mkdir()
    made = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(disk)],
        capture_output=True,
        text=True,
    )
    if made.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {made.stderr.strip()}")

    def fill() -> None:
        fd = os.open(disk / "filler", os.O_WRONLY | os.O_CREAT)
        try:
            for size in (4096, 512, 1):  # to the last byte tmpfs gives
                with contextlib.suppress(OSError):
                    while True:
                        os.write(fd, b"\0" * size)
        finally:
            os.close(fd)

    try:
        yield disk, fill
    finally:
        subprocess.run(["umount", "-l", str(disk)], check=False)


def _disk_files(disk) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(disk.iterdir()) if p.name != "filler"}


def _full_disk_run(argv, disk, capsys) -> str:
    """Run ``tasrobot argv`` in process; exit 2 with one line naming a file on ``disk``."""
    from tasrobot.cli import main

    code = main(argv)
    lines = capsys.readouterr().err.strip().splitlines()
    progress = re.compile(r'^(\{"label"|\S+ \[)')  # --json progress, fidelity's chapters
    err = [line for line in lines if not progress.match(line)]
    assert code == 2, err
    assert len(err) == 1 and "disk is full" in err[0] and str(disk) in err[0], err
    return err[0]


def _recording(path) -> None:
    from controllers.trajectory.jobfile import LearnRecording, write_recording

    sets = [[0, 0, 0, 100, 150, 0], [300, 200, -100, 100, 150, 0], [0, 0, 0, 100, 150, 0]]
    write_recording(path, LearnRecording(np.array(sets)))


def test_compile_on_a_full_disk_is_one_line_and_leaves_the_old_files(full_disk, capsys) -> None:
    disk, fill = full_disk
    _recording(disk / "TASK.DAT")
    (disk / "TASK.TRM").write_bytes(b"old trim\n")
    (disk / "BUFFER.JOB").write_bytes(b"old job\n")
    fill()
    before = _disk_files(disk)
    _full_disk_run(["compile", str(disk / "TASK.DAT"), "--overwrite"], disk, capsys)
    assert _disk_files(disk) == before


#: The options through which a command writes a file or a folder.
OUTPUT_OPTIONS = ("--out", "--rrd", "--record", "--save", "--mat", "--png", "--write")


def _full_disk_runs(disk: Path, work: Path) -> dict[str, list[str]]:
    """Each writing command (but ``compile``, above, and ``pendant``, below) as it writes
    onto ``disk``: every output option of it at once, over an old file where one may be."""
    rec = str(work / "REC.npz")
    quiet = ["--overwrite", "--json"]
    return {
        "teach": ["teach", str(work / "two.session"), "--out", str(disk / "OLD.DAT"), *quiet],
        "replay": ["replay", str(work / "BUFFER.JOB"), "--cycles", "1",
                   "--rrd", str(disk / "old.rrd"), *quiet],
        "identify": ["identify", "--joint", "elbow", "--from", rec,
                     "--record", str(disk / "old.npz"), "--rrd", str(disk / "id.rrd"),
                     "--save", str(disk / "model.json"), "--mat", str(disk / "model.mat"),
                     *quiet],
        "step": ["step", "--joint", "elbow", "--duration", "1", "--rrd", str(disk / "step.rrd"),
                 *quiet],
        "design": ["design", "--joint", "elbow", "--no-twin", "--rrd", str(disk / "design.rrd"),
                   *quiet],
        "frequency": ["frequency", "--joint", "elbow", "--png", str(disk / "bode.png"), *quiet],
        "control": ["control", "step", "--joint", "elbow", "--duration", "1",
                    "--rrd", str(disk / "control.rrd"), *quiet],
        "calibrate": ["calibrate", "--joint", "elbow", "--rounds", "0", "--passes", "1",
                      "--workers", "1", "--write", "--out", str(disk / "cal.xml"), *quiet],
        "sweep": ["sweep", str(work / "s.sweep.toml"), "--out", str(disk / "sweep"), "--json"],
        "fidelity": ["fidelity", "--only", "3", "--out", str(disk / "fidelity")],
        "demo": ["demo", "--stages", "exercise", "--quick", "--out", str(disk / "demo.rrd"),
                 *quiet],
    }  # fmt: skip


def _writers() -> set[str]:
    """The commands with an output option (their parsers, read: a new one is not missed)."""
    from tasrobot.cli import build_parser

    def options(parser) -> set[str]:
        found = set()
        for action in parser._actions:
            found.update(action.option_strings)
            if isinstance(action, argparse._SubParsersAction):
                for sub in action.choices.values():
                    found |= options(sub)
        return found

    commands = build_parser()._subparsers._group_actions[0].choices
    return {name for name, p in commands.items() if options(p) & set(OUTPUT_OPTIONS)}


def test_the_full_disk_runs_cover_every_writing_command(tmp_path) -> None:
    covered = set(_full_disk_runs(tmp_path, tmp_path)) | {"compile", "pendant"}
    assert _writers() == covered


def _full_disk_inputs(work: Path, capsys) -> None:
    from controllers.trajectory.replay import compile_recording
    from tasrobot.cli import main

    work.mkdir()
    _recording(work / "TASK.DAT")
    compile_recording(work / "TASK.DAT")
    (work / "two.session").write_text(
        "0.0 pose body=0 shoulder=0 elbow=0 pitch=60 roll=90\n0.5 mem 0.3\n"
        "1.0 move 1.0 body=15\n2.3 mem 0.3\n2.8 esc\n"
    )
    record = ["identify", "--joint", "elbow", "--samples", "200", "--no-validation"]
    assert main([*record, "--record", str(work / "REC.npz"), "--json"]) == 0
    capsys.readouterr()
    (work / "s.sweep.toml").write_text('[sweep]\nexperiment = "step"\n[axes]\nvolts = [1.0, 2.0]\n')


@pytest.mark.slow
def test_every_writing_command_on_a_full_disk_exits_2_and_keeps_the_old_files(
    full_disk, tmp_path, capsys
) -> None:
    disk, fill = full_disk
    work = tmp_path / "inputs"
    _full_disk_inputs(work, capsys)
    old = ("OLD.DAT", "old.rrd", "old.npz", "id.rrd", "step.rrd", "design.rrd", "model.json",
           "model.mat", "bode.png", "control.rrd", "cal.xml", "demo.rrd")  # fmt: skip
    for name in old:
        (disk / name).write_bytes(f"old {name}\n".encode())
    fill()
    before = _disk_files(disk)
    for command, argv in _full_disk_runs(disk, work).items():
        _full_disk_run(argv, disk, capsys)
        assert _disk_files(disk) == before, command


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("tmux") is None, reason="tmux is not installed")
def test_the_pendant_on_a_full_disk_says_so_and_keeps_the_old_recording(full_disk) -> None:
    from test_pendant_tui import TASROBOT, Pane

    disk, fill = full_disk
    out = disk / "OLD.DAT"
    _recording(out)
    fill()
    before = _disk_files(disk)
    pane = Pane(f"{TASROBOT} pendant --out {out} --overwrite; echo EXIT=$?; sleep 120")
    try:
        pane.wait_for("OVERWRITE IT")
        pane.keys("y")
        pane.wait_for("TEACHING")
        pane.keys("m")  # LEARN writes each set as it is recorded: the first finds the disk full
        text = pane.wait_for("EXIT=2")
    finally:
        pane.close()
    assert "disk is full" in text and str(out) in " ".join(text.split()), text
    assert "Traceback" not in text
    assert _disk_files(disk) == before

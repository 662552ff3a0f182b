"""Tests of the one write policy (:mod:`files`) and its text reader."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from files import (
    FileRefusedError,
    TargetExistsError,
    check_output_path,
    claim,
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


@pytest.mark.parametrize("bad", ["", "   "])
def test_empty_path_is_refused(bad) -> None:
    with pytest.raises(FileRefusedError, match="empty"):
        check_output_path(bad)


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
        assert (tmp_path / ".B.JOB.lock").exists()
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

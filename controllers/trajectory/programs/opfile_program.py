"""OPFILE (§7.2b, App. B): name the recording, never replacing one without consent."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from files import TargetExistsError, check_output_path, write_text

__all__ = ["opfile"]


def opfile(
    filename: str | os.PathLike,
    workdir: str | os.PathLike = ".",
    *,
    consent: Callable[[Path], bool] | None = None,
    overwrite: bool = False,
) -> Path:
    """OPFILE: name the recording; writes ``NAME.JOB`` in ``workdir`` holding the name.

    An existing recording is replaced only when ``overwrite`` (the command line's
    ``--overwrite``) is given *and* OPFILE's question is answered yes (``consent(path)``);
    without ``overwrite`` it is refused before the question is asked
    (:class:`files.TargetExistsError`), and a "no" refuses it too
    (:class:`FileExistsError`; the listing asks for another name). ``NAME.JOB`` follows
    the same rule unless it already names this recording. Nothing is written when a check
    fails.
    """
    workdir = Path(workdir)
    path = Path(filename)
    if not path.is_absolute():
        path = workdir / path
    check_output_path(path, "recording")
    if path.exists():
        if not overwrite:
            raise TargetExistsError(
                f"recording {str(path)!r} exists; pass --overwrite to replace it"
            )
        if consent is None or not consent(path):
            raise FileExistsError(
                f"recording {str(path)!r} exists and OPFILE's question to replace it was "
                "answered no; give another name"
            )
    name_job = workdir / "NAME.JOB"
    text = f"{path.name}\n"
    if not (name_job.is_file() and name_job.read_bytes() == text.encode()):
        write_text(name_job, text, overwrite=overwrite, what="OPFILE's name file")
    return path

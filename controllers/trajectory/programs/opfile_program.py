"""OPFILE (§7.2b, App. B): name the recording, never replacing one without consent."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from files import TargetExistsError, check_output_path, write_text

__all__ = ["opfile", "write_name_file"]


def opfile(
    filename: str | os.PathLike,
    workdir: str | os.PathLike = ".",
    *,
    consent: Callable[[Path], bool] | None = None,
    overwrite: bool = False,
    name_file: bool = True,
) -> Path:
    """OPFILE: name the recording; writes ``NAME.JOB`` in ``workdir`` holding the name.

    An existing recording is replaced only when ``overwrite`` (the command line's
    ``--overwrite``) is given *and* OPFILE's question is answered yes (``consent(path)``);
    without ``overwrite`` it is refused before the question is asked
    (:class:`files.TargetExistsError`), and a "no" refuses it too
    (:class:`FileExistsError`; the listing asks for another name). ``NAME.JOB`` follows
    the same rule unless it already names this recording. Nothing is written when a check
    fails. With ``name_file=False`` ``NAME.JOB`` is only checked; the caller writes it with
    :func:`write_name_file` once the recording is written (so a session that ends in an
    error leaves it as it was).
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
    if name_file:
        write_name_file(path, workdir, overwrite=overwrite)
    else:
        _name_file_needed(path, workdir, overwrite)
    return path


def _name_file_needed(path: Path, workdir: Path, overwrite: bool) -> Path | None:
    """``NAME.JOB``'s path if it must be (re)written to name ``path``; refusals first."""
    name_job = workdir / "NAME.JOB"
    check_output_path(name_job, "OPFILE's name file")
    if name_job.is_file() and name_job.read_bytes() == f"{path.name}\n".encode():
        return None
    if name_job.exists() and not overwrite:
        raise TargetExistsError(
            f"OPFILE's name file {str(name_job)!r} exists; pass --overwrite to replace it"
        )
    return name_job


def write_name_file(
    path: str | os.PathLike, workdir: str | os.PathLike = ".", *, overwrite: bool = False
) -> None:
    """Write OPFILE's ``NAME.JOB`` in ``workdir`` naming the recording ``path``.

    Parameters
    ----------
    path : str or PathLike
        The recording.
    workdir : str or PathLike
        The folder of ``NAME.JOB``.
    overwrite : bool
        Whether an existing ``NAME.JOB`` naming another recording may be replaced.
    """
    path, workdir = Path(path), Path(workdir)
    name_job = _name_file_needed(path, workdir, overwrite)
    if name_job is not None:
        write_text(name_job, f"{path.name}\n", overwrite=overwrite, what="OPFILE's name file")

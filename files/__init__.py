"""One policy for every file the project reads or writes (recordings, jobs, records, .rrd, sweeps).

The thesis's programs opened their output files ``STATUS='NEW'`` (SYSID2) or asked
before replacing one (OPFILE, §7.2b); the twin keeps that rule for every writer, and
adds what a modern tool owes its user:

1. **validate first** - the path is checked when it is *claimed*, before any work
   starts: not empty, not ending in a separator (that names a folder), not a directory,
   its folder not a file, and, if it exists, a regular file (a link is followed to
   what it names, which must be a regular file: a FIFO, a device such as ``/dev/null``,
   a socket or a dangling link is refused, with or without ``--overwrite``);
2. **never overwrite without the flag** - an existing target is refused unless
   ``overwrite`` is true (the message names the command-line flag, ``--overwrite``);
3. **never write onto a file being read** - a target that is one of ``reads`` (the
   command's inputs, the files a model scene includes among them) is refused, with or
   without the flag;
4. **no clash between runs** - a claim takes a lock in the resolved target's folder, an
   exclusive ``flock`` on ``.tasrobot-HASH.lock`` (HASH from the resolved path, so two
   names of one file share one lock and a name of any legal length fits), created
   ``O_EXCL | O_NOFOLLOW`` and opened only if it is a plain file with one link (a link
   planted under the lock's name is refused, never followed or truncated). A second run
   that wants the same file is refused at its start; the kernel drops the lock when its
   process ends, however it ends (POSIX);
5. **all or nothing** - the content goes to a temporary file beside the target, which is
   renamed into place (``os.replace``, or a hard link when replacing is not allowed, so a
   file that appeared meanwhile is never clobbered); an error, a full disk or Ctrl-C
   leaves the old file, byte for byte, and no temporary behind. A command with several
   outputs claims them with ``together=True``: the library writers' files then wait as
   temporaries until :func:`commit_together` renames them all, so an error on the way
   replaces none;
6. **a full disk is one line** - a write that runs out of space (``ENOSPC``,
   ``EDQUOT``, ``EFBIG``) is a :class:`DiskFullError` naming the file.

Readers use :func:`read_text` (or :func:`check_input` before a binary reader), which
names the file in every error and reads only regular files no larger than the format
can be: a missing file, a directory, a FIFO or device (``/dev/zero``), a file too large,
binary or UTF-16 content (a NUL byte), bytes that are not UTF-8.

A sweep's output folder is claimed with :func:`claim_folder` (made if missing, locked
for one writer) and its files named by :func:`folder_file` (a plain name, never one
that leaves the folder), written with ``follow_links=False``.

Every refusal is a :class:`FileRefusedError` (a ``ValueError``; the existing-target case
is also a ``FileExistsError``), so the command line turns it into one line and exit 2.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import os
import stat
import tempfile
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Self

__all__ = [
    "FileRefusedError",
    "TargetExistsError",
    "DiskFullError",
    "Target",
    "FolderClaim",
    "claim",
    "claim_folder",
    "commit_together",
    "check_output_path",
    "check_input",
    "folder_file",
    "full_disk_error",
    "lock_name",
    "read_text",
    "write_text",
    "write_bytes",
    "DEFAULT_MAX_BYTES",
]

#: Locks held by this process: resolved target -> the claim that took the lock.
_HELD: dict[Path, Target] = {}

#: The largest text file :func:`read_text` reads unless its caller gives a limit (bytes).
DEFAULT_MAX_BYTES = 16 * 1024 * 1024

#: The errors a write that runs out of room gives.
_FULL = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)


class FileRefusedError(ValueError):
    """A file the policy refuses to read or write; the message names the file and why."""


class TargetExistsError(FileRefusedError, FileExistsError):
    """The target exists and overwriting was not asked for."""


class DiskFullError(FileRefusedError):
    """A write ran out of room; the message names the file (the old one is kept)."""


def _describe(path: Path, what: str) -> str:
    return f"{what} {str(path)!r}" if what else repr(str(path))


def _kind(mode: int) -> str:
    """What a non-regular file is, in words."""
    for test, name in (
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
        (stat.S_ISDIR, "a directory"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def _check_existing(p: Path, what: str, follow_links: bool) -> None:
    """An existing ``p`` must be a regular file (a link: one to a regular file)."""
    try:
        lst = os.lstat(p)
    except FileNotFoundError:
        return
    if stat.S_ISLNK(lst.st_mode):
        if not follow_links:
            raise FileRefusedError(f"{_describe(p, what)} is a symbolic link; refused here")
        try:
            st = os.stat(p)
        except OSError:
            raise FileRefusedError(
                f"{_describe(p, what)} is a link to nothing ({os.readlink(p)!r})"
            ) from None
    else:
        st = lst
    if stat.S_ISDIR(st.st_mode):
        raise FileRefusedError(f"{_describe(p, what)} is a directory, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise FileRefusedError(
            f"{_describe(p, what)} is {_kind(st.st_mode)}, not a regular file; "
            "choose a file to write"
        )


def _given(path: str | os.PathLike | None, what: str) -> Path:
    """``path`` as a Path, refused if it is missing or blank."""
    if path is None or str(path).strip() == "":
        raise FileRefusedError(f"{what}: the path is empty")
    return Path(path)


def check_output_path(
    path: str | os.PathLike, what: str = "output file", *, follow_links: bool = True
) -> Path:
    """``path`` as a Path if it can name a file to write, else :class:`FileRefusedError`.

    Parameters
    ----------
    path : str or PathLike
        The path as the user gave it (a trailing separator is refused: it names a folder).
    what : str
        What the file is, for the messages.
    follow_links : bool
        Whether an existing link may name the file (else a link is refused).

    Returns
    -------
    Path
        The path.
    """
    p = _given(path, what)
    text = os.fspath(path)
    if p.is_dir():
        raise FileRefusedError(f"{_describe(p, what)} is a directory, not a file")
    if text.endswith(("/", os.sep)) or (os.altsep and text.endswith(os.altsep)):
        raise FileRefusedError(
            f"{what} {text!r} ends with a separator: it names a directory, not a file"
        )
    for parent in p.absolute().parents:
        if parent.exists():
            if not parent.is_dir():
                raise FileRefusedError(f"{_describe(p, what)}: {parent} is not a directory")
            break
    _check_existing(p, what, follow_links)
    return p


def _resolved(p: Path) -> Path:
    return Path(os.path.realpath(p.absolute()))


def _same_file(a: Path, b: Path) -> bool:
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
    except OSError:
        pass
    return _resolved(a) == _resolved(b)


def _file_mode(path: Path) -> int:
    """The mode a new file gets from the umask, or the replaced file's mode."""
    try:
        return path.stat().st_mode & 0o777
    except OSError:
        mask = os.umask(0)
        os.umask(mask)
        return 0o666 & ~mask


def lock_name(resolved: Path) -> str:
    """The lock's file name for a resolved target: short whatever the target's name.

    Parameters
    ----------
    resolved : Path
        The target with every link resolved.

    Returns
    -------
    str
        ``.tasrobot-HASH.lock`` (HASH: 20 hex digits of the path's SHA-256).
    """
    digest = hashlib.sha256(os.fsencode(resolved)).hexdigest()[:20]
    return f".tasrobot-{digest}.lock"


def _holder(fd: int) -> str:
    try:
        pid = os.pread(fd, 32, 0).decode(errors="replace").strip()
    except OSError:
        pid = ""
    return f"process {pid}" if pid else "another process"


def _open_lock(lock: Path, target: Path, what: str) -> int:
    """The lock file's fd: created exclusively, or an existing plain file; never a link."""
    flags = os.O_RDWR | os.O_NOFOLLOW | os.O_CLOEXEC
    try:
        return os.open(lock, flags | os.O_CREAT | os.O_EXCL, 0o644)
    except FileExistsError:
        pass
    try:
        fd = os.open(lock, flags)
    except OSError as exc:
        if exc.errno == errno.ENOENT:
            return -1  # removed meanwhile: try again
        raise FileRefusedError(
            f"{_describe(target, what)}: its lock {str(lock)!r} is a link or cannot be "
            f"opened ({exc.strerror}); remove it"
        ) from None
    st = os.fstat(fd)
    if not stat.S_ISREG(st.st_mode) or st.st_nlink != 1:
        os.close(fd)
        raise FileRefusedError(
            f"{_describe(target, what)}: its lock {str(lock)!r} is not a plain file "
            "(a link to another file?); remove it"
        )
    return fd


def _take_lock(lock: Path, target: Path, what: str) -> int:
    """Lock ``lock`` (an exclusive ``flock`` on it, created if needed); returns its fd.

    The kernel drops a ``flock`` when its process ends, however it ends, so a crashed
    run leaves no stale lock to take over. After locking, the file is checked to still be
    the one at ``lock`` (another run may have released and removed it meanwhile).
    """
    while True:
        fd = _open_lock(lock, target, what)
        if fd < 0:
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = _holder(fd)
            os.close(fd)
            raise FileRefusedError(
                f"{_describe(target, what)} is being written by another run "
                f"({holder}, lock {lock.name}); wait for it or choose another file"
            ) from None
        try:
            same = os.stat(lock, follow_symlinks=False).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            with contextlib.suppress(OSError):  # the id is for the message; a full disk
                os.ftruncate(fd, 0)  # still leaves an (empty) lock that locks
                os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
            return fd
        os.close(fd)  # the lock file was removed and maybe recreated: try again


class _Claim:
    """The lock a file claim and a folder claim hold, and their context manager.

    A subclass has the fields ``_lock`` (the lock file or None), ``_lock_fd`` and
    ``_made_dirs`` (the folders the claim made, deepest first), and a ``release`` that
    drops them (called on exit, and by :meth:`_take` when the lock is refused).
    """

    _lock: Path | None
    _lock_fd: int | None
    _made_dirs: list[Path]

    def _take(self, lock: Path, shown: Path, what: str) -> None:
        """Take ``lock``; if it is refused, release what the claim made and raise."""
        try:
            self._lock_fd = _take_lock(lock, shown, what)
        except BaseException:
            self.release()
            raise
        self._lock = lock

    def _unlock(self) -> None:
        """Remove the lock file while still locked, then close it (which unlocks)."""
        if self._lock is not None:
            with contextlib.suppress(FileNotFoundError):
                self._lock.unlink()
        if self._lock_fd is not None:
            os.close(self._lock_fd)
        self._lock, self._lock_fd = None, None

    def _remove_made(self, really: bool = True) -> None:
        """Forget the folders the claim made, removing them first if ``really`` (rmdir
        leaves a folder with files)."""
        for folder in self._made_dirs if really else ():
            with contextlib.suppress(OSError):
                folder.rmdir()
        self._made_dirs = []

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def _short_suffix(path: Path) -> str:
    suffix = path.suffix
    return suffix if 0 < len(suffix) <= 16 else ""


def full_disk_error(exc: OSError, path: str | os.PathLike, what: str = "output file"):
    """The :class:`DiskFullError` naming ``path`` if ``exc`` is a full disk, else None.

    For a writer that fills a claim's temporary itself (LEARN appends set by set).

    Parameters
    ----------
    exc : OSError
        The error the write raised.
    path : str or PathLike
        The target, as the user gave it.
    what : str
        What the file is, for the message.

    Returns
    -------
    DiskFullError or None
        The error to raise instead, or None when ``exc`` is not a full disk.
    """
    return _full(exc, Path(path), what) if exc.errno in _FULL else None


def _full(exc: OSError, path: Path, what: str) -> DiskFullError:
    return DiskFullError(
        f"{_describe(path, what)}: the disk is full ({exc.strerror}); nothing was written "
        "and any old file is kept"
    )


@dataclass
class Target(_Claim):
    """A claimed output file: checked, locked, written all at once by :meth:`commit`.

    Use :func:`claim` to make one; use it as a context manager (the lock is released and
    any temporary removed on exit). ``path`` is the path as given, ``real`` the file
    written (every link resolved).
    """

    path: Path
    overwrite: bool = False
    flag: str = "--overwrite"
    what: str = "output file"
    real: Path | None = None
    together: bool = False
    follow_links: bool = True
    _outer: Target | None = field(default=None, repr=False)
    _pending: list[Path] = field(default_factory=list, repr=False)
    _lock: Path | None = field(default=None, repr=False)
    _lock_fd: int | None = field(default=None, repr=False)
    _temps: list[Path] = field(default_factory=list, repr=False)
    _made_dirs: list[Path] = field(default_factory=list, repr=False)
    committed: bool = False

    def __post_init__(self) -> None:
        if self.real is None:
            self.real = _resolved(self.path)

    # -- writing ------------------------------------------------------------------------
    def temp_path(self) -> Path:
        """A fresh temporary file beside the target (same folder, same short suffix)."""
        try:
            self.real.parent.mkdir(parents=True, exist_ok=True)
            fd, name = tempfile.mkstemp(
                dir=self.real.parent,
                prefix=".tasrobot-",
                suffix=f".partial{_short_suffix(self.real)}",
            )
        except OSError as exc:
            if exc.errno in _FULL:
                raise _full(exc, self.path, self.what) from None
            raise
        os.close(fd)
        tmp = Path(name)
        os.chmod(tmp, _file_mode(self.real))
        self._temps.append(tmp)
        return tmp

    def commit(self, tmp: Path) -> Path:
        """Move the finished temporary ``tmp`` into place; returns the target path.

        Inside an outer claim made with ``together=True`` the file waits (as its
        temporary) for :func:`commit_together`.
        """
        outer = self._outer
        if outer is not None and outer.together and not outer.committed:
            if tmp in self._temps:
                self._temps.remove(tmp)
            outer._temps.append(tmp)
            outer._pending.append(tmp)
            return self.path
        _check_existing(self.real, self.what, True)  # not swapped for a FIFO meanwhile
        try:
            self._move(tmp)
        except OSError as exc:
            if exc.errno in _FULL:
                raise _full(exc, self.path, self.what) from None
            raise
        if tmp in self._temps:
            self._temps.remove(tmp)
        self.committed = True
        return self.path

    def _move(self, tmp: Path) -> None:
        if self.overwrite:
            os.replace(tmp, self.real)
            return
        try:
            os.link(tmp, self.real)
        except FileExistsError:
            raise TargetExistsError(self._exists_message()) from None
        except OSError as exc:  # a file system without hard links
            if exc.errno in _FULL:
                raise
            if self.real.exists():
                raise TargetExistsError(self._exists_message()) from None
            os.replace(tmp, self.real)
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()

    def write_with(self, writer: Callable[[Path], object]) -> Path:
        """Let ``writer(tmp)`` fill a temporary file, then move it into place."""
        tmp = self.temp_path()
        try:
            writer(tmp)
        except OSError as exc:
            self.discard(tmp)
            if exc.errno in _FULL:
                raise _full(exc, self.path, self.what) from None
            raise
        except BaseException:
            self.discard(tmp)
            raise
        return self.commit(tmp)

    def write_bytes(self, data: bytes) -> Path:
        """Write ``data`` to the target, all at once."""
        return self.write_with(lambda tmp: _write_fully(tmp, data))

    def write_text(self, text: str) -> Path:
        """Write ``text`` (UTF-8) to the target, all at once."""
        return self.write_bytes(text.encode("utf-8"))

    def discard(self, tmp: Path | None = None) -> None:
        """Remove ``tmp`` (or every temporary of this claim)."""
        for t in [tmp] if tmp is not None else list(self._temps):
            with contextlib.suppress(FileNotFoundError):
                t.unlink()
            if t in self._temps:
                self._temps.remove(t)
            if t in self._pending:
                self._pending.remove(t)

    # -- the claim ----------------------------------------------------------------------
    def _exists_message(self) -> str:
        return f"{_describe(self.path, self.what)} exists; pass {self.flag} to replace it"

    def release(self) -> None:
        """Drop temporaries and the lock (if this claim took it), and any folder it made
        for a file that was never written."""
        self.discard()
        if self._lock is not None:
            _HELD.pop(self.real, None)
            self._unlock()
        self._remove_made(not self.committed)


def _write_fully(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` and flush it to the disk (a full disk raises here)."""
    with open(path, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())


def commit_together(targets: Iterable[Target]) -> None:
    """Rename every file the library writers left waiting under ``together`` claims.

    Parameters
    ----------
    targets : iterable of Target
        Claims made with ``together=True``; each holds at most one waiting file.
    """
    waiting = [(t, t._pending[-1]) for t in targets if t._pending]
    for t, tmp in waiting:
        t._pending.clear()
        t.together = False
        t.commit(tmp)


def claim(
    path: str | os.PathLike,
    *,
    overwrite: bool = False,
    reads: Iterable[str | os.PathLike] = (),
    flag: str = "--overwrite",
    what: str = "output file",
    together: bool = False,
    follow_links: bool = True,
) -> Target:
    """Check and lock ``path`` for writing (rules 1-4 of the module docstring).

    A second claim of a path this process already holds shares the first claim's lock
    (a library writer called by a command that claimed the file up front).

    Parameters
    ----------
    path : str or PathLike
        The file to write, as the user gave it.
    overwrite : bool
        Whether an existing file may be replaced.
    reads : iterable of paths
        The files the command reads; none may be the target.
    flag : str
        The command-line flag that asks for ``overwrite``, for the message.
    what : str
        What the file is, for the messages.
    together : bool
        Hold the library writers' files until :func:`commit_together`.
    follow_links : bool
        Whether an existing link may name the file.

    Returns
    -------
    Target
        The claim (a context manager).
    """
    p = check_output_path(path, what, follow_links=follow_links)
    real = _resolved(p)
    for r in reads:
        if r is not None and _same_file(real, Path(r)):
            raise FileRefusedError(
                f"{_describe(p, what)} is the file being read; choose another output file"
            )
    outer = _HELD.get(real)
    if outer is not None:
        return Target(
            p, overwrite=overwrite or outer.overwrite, flag=flag, what=what, real=real, _outer=outer
        )
    if real.exists() and not overwrite:
        raise TargetExistsError(f"{_describe(p, what)} exists; pass {flag} to replace it")
    target = Target(p, overwrite, flag, what, real, together, follow_links)
    target._made_dirs = [d for d in real.parents if not d.exists()]
    real.parent.mkdir(parents=True, exist_ok=True)
    target._take(real.parent / lock_name(real), p, what)
    _HELD[real] = target
    return target


def write_text(path: str | os.PathLike, text: str, *, overwrite: bool = False, **kw) -> Path:
    """Claim ``path`` and write ``text`` to it all at once."""
    with claim(path, overwrite=overwrite, **kw) as t:
        return t.write_text(text)


def write_bytes(path: str | os.PathLike, data: bytes, *, overwrite: bool = False, **kw) -> Path:
    """Claim ``path`` and write ``data`` to it all at once."""
    with claim(path, overwrite=overwrite, **kw) as t:
        return t.write_bytes(data)


@dataclass
class FolderClaim(_Claim):
    """A claimed output folder (:func:`claim_folder`): made if missing, locked for one run."""

    path: Path
    what: str = "output folder"
    _lock: Path | None = field(default=None, repr=False)
    _lock_fd: int | None = field(default=None, repr=False)
    _made_dirs: list[Path] = field(default_factory=list, repr=False)

    def release(self) -> None:
        """Drop the folder's lock, and the folders the claim made if they stayed empty."""
        self._unlock()
        self._remove_made()


def claim_folder(path: str | os.PathLike, what: str = "output folder") -> FolderClaim:
    """Make (if missing) and lock a folder a run writes many files into.

    Parameters
    ----------
    path : str or PathLike
        The folder (a link to a folder is followed).
    what : str
        What the folder is, for the messages.

    Returns
    -------
    FolderClaim
        The claim (a context manager); a second claim of the folder, by any process, is
        refused while it is held.
    """
    p = _given(path, what)
    real = _resolved(p)
    for parent in [real, *real.parents]:
        if parent.exists():
            if not parent.is_dir():
                raise FileRefusedError(f"{_describe(p, what)}: {parent} is not a directory")
            break
    folder = FolderClaim(p, what)
    folder._made_dirs = [d for d in [real, *real.parents] if not d.exists()]
    real.mkdir(parents=True, exist_ok=True)
    folder._take(real / lock_name(real), p, what)
    return folder


def folder_file(folder: str | os.PathLike, name: str, what: str = "file name") -> Path:
    """``folder / name`` for a plain file name, refusing any name that leaves the folder.

    Parameters
    ----------
    folder : str or PathLike
        The folder.
    name : str
        One path component: not empty, no separator, not ``.`` or ``..``, no NUL, at
        most 255 bytes.
    what : str
        What the name is, for the message.

    Returns
    -------
    Path
        The file's path in the folder.
    """
    text = str(name)
    bad = (
        not text.strip()
        or text in (".", "..")
        or "/" in text
        or os.sep in text
        or (os.altsep is not None and os.altsep in text)
        or "\x00" in text
        or len(os.fsencode(text)) > 255
    )
    if bad:
        raise FileRefusedError(
            f"{what} {text!r} is not a plain file name (it must stay inside {str(folder)!r})"
        )
    return Path(folder) / text


def check_input(
    path: str | os.PathLike, what: str = "file", max_bytes: int = DEFAULT_MAX_BYTES
) -> Path:
    """``path`` if it is a regular file of at most ``max_bytes``, else an error naming it.

    Parameters
    ----------
    path : str or PathLike
        The file to read (a link is followed).
    what : str
        What the file is, for the messages.
    max_bytes : int
        The largest file its format can give (bytes).

    Returns
    -------
    Path
        The path.
    """
    p = _given(path, what)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise FileNotFoundError(f"{_describe(p, what)} does not exist") from None
    if stat.S_ISDIR(st.st_mode):
        raise FileRefusedError(f"{_describe(p, what)} is a directory, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise FileRefusedError(
            f"{_describe(p, what)} is {_kind(st.st_mode)}, not a regular file; only files are read"
        )
    if st.st_size > max_bytes:
        raise FileRefusedError(
            f"{_describe(p, what)} is {st.st_size} bytes; a {what} is at most {max_bytes} bytes"
        )
    return p


def _read_bounded(p: Path, max_bytes: int, what: str) -> bytes:
    """At most ``max_bytes`` of a regular file (one that grew since its check is refused)."""
    fd = os.open(p, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    with os.fdopen(fd, "rb") as fh:
        if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):
            raise FileRefusedError(
                f"{_describe(p, what)} is not a regular file; only files are read"
            )
        data = fh.read(max_bytes + 1)
    if len(data) > max_bytes:
        raise FileRefusedError(f"{_describe(p, what)} is larger than {max_bytes} bytes")
    return data


def read_text(
    path: str | os.PathLike, what: str = "file", max_bytes: int = DEFAULT_MAX_BYTES
) -> str:
    """The text of ``path``, or an error naming it (:func:`check_input`; binary, not UTF-8).

    Parameters
    ----------
    path, what, max_bytes
        The file, what it is and its largest size, as :func:`check_input` takes them.

    Returns
    -------
    str
        The text (a UTF-8 byte-order mark dropped).
    """
    p = check_input(path, what, max_bytes)
    data = _read_bounded(p, max_bytes, what)
    nul = data.find(b"\x00")
    if nul >= 0:
        line = data.count(b"\n", 0, nul) + 1
        raise FileRefusedError(
            f"{p}, line {line}: not a text file (a NUL byte at offset {nul}: binary or UTF-16?)"
        )
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise FileRefusedError(
            f"{p}, line {line}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})"
        ) from None

"""One policy for every file the project reads as text or writes (recordings, jobs, records, .rrd).

The thesis's programs opened their output files ``STATUS='NEW'`` (SYSID2) or asked
before replacing one (OPFILE, §7.2b); the twin keeps that rule for every writer, and
adds what a modern tool owes its user:

1. **validate first** - the path is checked (not empty, not a directory, its folder not a
   file) when it is *claimed*, before any work starts;
2. **never overwrite without the flag** - an existing target is refused unless
   ``overwrite`` is true (the message names the command-line flag, ``--overwrite``);
3. **never write onto the file being read** - a target that is one of ``reads`` is
   refused, with or without the flag;
4. **no clash between runs** - a claim takes a lock beside the target (an exclusive
   ``flock`` on ``.NAME.lock``, which holds the process id), so a second run that wants
   the same file is refused at its start, not after its work; the kernel drops the lock
   when its process ends, however it ends (POSIX);
5. **all or nothing** - the content goes to a temporary file beside the target, which is
   renamed into place (``os.replace``, or a hard link when replacing is not allowed, so a
   file that appeared meanwhile is never clobbered); an error or Ctrl-C leaves the old
   file, byte for byte, and no temporary behind.

Readers use :func:`read_text`, which names the file in every error: a missing file, a
directory, binary or UTF-16 content (a NUL byte), bytes that are not UTF-8.

Every refusal is a :class:`FileRefusedError` (a ``ValueError``; the existing-target case
is also a ``FileExistsError``), so the command line turns it into one line and exit 2.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import tempfile
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

__all__ = [
    "FileRefusedError",
    "TargetExistsError",
    "Target",
    "claim",
    "check_output_path",
    "read_text",
    "write_text",
    "write_bytes",
]

#: Locks held by this process: resolved target -> the claim that took the lock.
_HELD: dict[Path, Target] = {}


class FileRefusedError(ValueError):
    """A file the policy refuses to read or write; the message names the file and why."""


class TargetExistsError(FileRefusedError, FileExistsError):
    """The target exists and overwriting was not asked for."""


def _describe(path: Path, what: str) -> str:
    return f"{what} {str(path)!r}" if what else repr(str(path))


def _file_path(path: str | os.PathLike, what: str) -> Path:
    """``path`` as a Path unless empty or an existing directory (:class:`FileRefusedError`)."""
    if path is None or str(path).strip() == "":
        raise FileRefusedError(f"{what}: the path is empty")
    p = Path(path)
    if p.is_dir():
        raise FileRefusedError(f"{_describe(p, what)} is a directory, not a file")
    return p


def check_output_path(path: str | os.PathLike, what: str = "output file") -> Path:
    """``path`` as a Path if it can name a file to write, else :class:`FileRefusedError`."""
    p = _file_path(path, what)
    if str(path).endswith(("/", os.sep)):
        raise FileRefusedError(f"{_describe(p, what)} names a directory, not a file")
    for parent in p.absolute().parents:
        if parent.exists():
            if not parent.is_dir():
                raise FileRefusedError(f"{_describe(p, what)}: {parent} is not a directory")
            break
    return p


def _same_file(a: Path, b: Path) -> bool:
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
    except OSError:
        pass
    return a.absolute().resolve() == b.absolute().resolve()


def _file_mode(path: Path) -> int:
    """The mode a new file gets from the umask, or the replaced file's mode."""
    try:
        return path.stat().st_mode & 0o777
    except OSError:
        mask = os.umask(0)
        os.umask(mask)
        return 0o666 & ~mask


def _lock_path(path: Path) -> Path:
    return path.with_name(f".{path.name}.lock")


def _holder(lock: Path) -> str:
    try:
        pid = lock.read_text().strip()
    except OSError:
        pid = ""
    return f"process {pid}" if pid else "another process"


def _take_lock(lock: Path, target: Path, what: str) -> int:
    """Lock ``lock`` (an exclusive ``flock`` on it, created if needed); returns its fd.

    The kernel drops a ``flock`` when its process ends, however it ends, so a crashed
    run leaves no stale lock to take over. After locking, the file is checked to still be
    the one at ``lock`` (another run may have released and removed it meanwhile).
    """
    lock.parent.mkdir(parents=True, exist_ok=True)
    while True:
        fd = os.open(lock, os.O_CREAT | os.O_RDWR, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            raise FileRefusedError(
                f"{_describe(target, what)} is being written by another run "
                f"({_holder(lock)}, lock {lock.name}); wait for it or choose another file"
            ) from None
        try:
            same = os.stat(lock).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
            return fd
        os.close(fd)  # the lock file was removed and maybe recreated: try again


@dataclass
class Target:
    """A claimed output file: checked, locked, written all at once by :meth:`commit`.

    Use :func:`claim` to make one; use it as a context manager (the lock is released and
    any temporary removed on exit).
    """

    path: Path
    overwrite: bool = False
    flag: str = "--overwrite"
    what: str = "output file"
    _lock: Path | None = field(default=None, repr=False)
    _lock_fd: int | None = field(default=None, repr=False)
    _temps: list[Path] = field(default_factory=list, repr=False)
    _made_dirs: list[Path] = field(default_factory=list, repr=False)
    committed: bool = False

    # -- writing ------------------------------------------------------------------------
    def temp_path(self) -> Path:
        """A fresh temporary file beside the target (same folder, same suffix)."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(
            dir=self.path.parent, prefix=f".{self.path.name}.", suffix=f".partial{self.path.suffix}"
        )
        os.close(fd)
        tmp = Path(name)
        os.chmod(tmp, _file_mode(self.path))
        self._temps.append(tmp)
        return tmp

    def commit(self, tmp: Path) -> Path:
        """Move the finished temporary ``tmp`` into place; returns the target path."""
        if self.overwrite:
            os.replace(tmp, self.path)
        else:
            try:
                os.link(tmp, self.path)
            except FileExistsError:
                raise TargetExistsError(self._exists_message()) from None
            except OSError:  # a file system without hard links
                if self.path.exists():
                    raise TargetExistsError(self._exists_message()) from None
                os.replace(tmp, self.path)
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()
        if tmp in self._temps:
            self._temps.remove(tmp)
        self.committed = True
        return self.path

    def write_with(self, writer: Callable[[Path], object]) -> Path:
        """Let ``writer(tmp)`` fill a temporary file, then move it into place."""
        tmp = self.temp_path()
        try:
            writer(tmp)
        except BaseException:
            self.discard(tmp)
            raise
        return self.commit(tmp)

    def write_bytes(self, data: bytes) -> Path:
        """Write ``data`` to the target, all at once."""
        return self.write_with(lambda tmp: tmp.write_bytes(data))

    def write_text(self, text: str) -> Path:
        """Write ``text`` (UTF-8) to the target, all at once."""
        return self.write_with(lambda tmp: tmp.write_text(text, encoding="utf-8"))

    def discard(self, tmp: Path | None = None) -> None:
        """Remove ``tmp`` (or every temporary of this claim)."""
        for t in [tmp] if tmp is not None else list(self._temps):
            with contextlib.suppress(FileNotFoundError):
                t.unlink()
            if t in self._temps:
                self._temps.remove(t)

    # -- the claim ----------------------------------------------------------------------
    def _exists_message(self) -> str:
        return f"{_describe(self.path, self.what)} exists; pass {self.flag} to replace it"

    def release(self) -> None:
        """Drop temporaries and the lock (if this claim took it), and any folder it made
        for a file that was never written."""
        self.discard()
        if self._lock is not None:
            _HELD.pop(self.path.absolute().resolve(), None)
            with contextlib.suppress(FileNotFoundError):
                self._lock.unlink()  # removed while still locked, then unlocked
            if self._lock_fd is not None:
                os.close(self._lock_fd)
            self._lock, self._lock_fd = None, None
        if not self.committed:
            for folder in self._made_dirs:  # deepest first
                with contextlib.suppress(OSError):
                    folder.rmdir()
        self._made_dirs = []

    def __enter__(self) -> Target:
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def claim(
    path: str | os.PathLike,
    *,
    overwrite: bool = False,
    reads: Iterable[str | os.PathLike] = (),
    flag: str = "--overwrite",
    what: str = "output file",
) -> Target:
    """Check and lock ``path`` for writing (rules 1-4 of the module docstring).

    A second claim of a path this process already holds shares the first claim's lock
    (a library writer called by a command that claimed the file up front).
    """
    p = check_output_path(path, what)
    for r in reads:
        if r is not None and _same_file(p, Path(r)):
            raise FileRefusedError(
                f"{_describe(p, what)} is the file being read; choose another output file"
            )
    key = p.absolute().resolve()
    outer = _HELD.get(key)
    if outer is not None:
        return Target(p, overwrite=overwrite or outer.overwrite, flag=flag, what=what)
    if p.exists() and not overwrite:
        raise TargetExistsError(f"{_describe(p, what)} exists; pass {flag} to replace it")
    target = Target(p, overwrite=overwrite, flag=flag, what=what)
    target._made_dirs = [d for d in p.absolute().parents if not d.exists()]
    lock = _lock_path(p)
    target._lock_fd = _take_lock(lock, p, what)
    target._lock = lock
    _HELD[key] = target
    return target


def write_text(path: str | os.PathLike, text: str, *, overwrite: bool = False, **kw) -> Path:
    """Claim ``path`` and write ``text`` to it all at once."""
    with claim(path, overwrite=overwrite, **kw) as t:
        return t.write_text(text)


def write_bytes(path: str | os.PathLike, data: bytes, *, overwrite: bool = False, **kw) -> Path:
    """Claim ``path`` and write ``data`` to it all at once."""
    with claim(path, overwrite=overwrite, **kw) as t:
        return t.write_bytes(data)


def read_text(path: str | os.PathLike, what: str = "file") -> str:
    """The text of ``path``, or an error naming it: missing, a directory, binary, not UTF-8."""
    p = _file_path(path, what)
    if not p.exists():
        raise FileNotFoundError(f"{_describe(p, what)} does not exist")
    data = p.read_bytes()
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

"""LEARN (§7.2b, App. B): the arm follows the teach arm; MEM and GRIP record data sets."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from controllers.trajectory.jobfile import (
    MAX_SESSION_S,
    append_learn_record,
    format_learn_record,
)
from controllers.trajectory.programs.common import (
    GRIP_OFF,
    GRIP_OPEN,
    MAX_SETS,
    WARN_SETS,
    WristDeadBand,
    _close_if_open,
    _sample,
    gripper_close,
    wrist_codes,
)
from controllers.trajectory.programs.console import Console
from controllers.trajectory.programs.selfadj_program import selfadj
from controllers.trajectory.spline import SMOOTH_LIMITS, Limits
from files import claim, full_disk_error
from records import Record
from twin.interface_board import LATCH_GRIPPER

__all__ = ["KEPT_OLD", "LearnResult", "apply_end_point", "learn"]


def apply_end_point(sets: np.ndarray, option: str) -> np.ndarray:
    """LEARN's end-point options (§7.2b; listing labels 260, 270, 290, 310).

    ``ignore`` keeps the sets; ``replace`` gives the last set the first set's joints
    (its gripper kept); ``append`` adds the first set (gripper 0) after the last, with a
    set 2 codes beyond the last one (gripper 0) in between when the gripper is open at
    the end; ``reverse`` follows the same route back (sets M-1 .. 1 appended and the
    whole return with gripper 0, so 50 sets become 99).
    """
    s = np.array(sets, dtype=np.int64)
    if s.ndim != 2 or s.shape[1] != 6 or s.shape[0] < 2:
        raise ValueError(f"sets must be a (k >= 2, 6) array; got shape {s.shape}")
    if option == "ignore" or np.array_equal(s[0, :5], s[-1, :5]):
        return s
    if option == "replace":
        s[-1, :5] = s[0, :5]
        return s
    if option == "append":
        out = [*s]
        if s[-1, 5] != 0:
            out.append(np.concatenate([s[-1, :5] + 2, [0]]))
        out.append(np.concatenate([s[0, :5], [0]]))
        return np.array(out)
    if option == "reverse":
        back = s[::-1].copy()
        back[:, 5] = 0
        return np.vstack([s[:-1], back])
    raise ValueError(f"option must be one of ignore, replace, append, reverse; got {option!r}")


@dataclass
class LearnResult(Record):
    """What LEARN recorded."""

    path: str
    status: str  # "done", "full", "not_enough"
    n_taught: int
    n_records: int
    end_point: str
    sets: np.ndarray
    warnings: list[str] = field(default_factory=list)
    loop_iterations: int = 0
    duration_s: float = 0.0

    json_lists = ("sets",)


def learn(
    host,
    path: str | os.PathLike,
    console: Console,
    *,
    limits: Limits = SMOOTH_LIMITS,
    timeout_s: float = MAX_SESSION_S,
    progress: Callable[[int, int], None] | None = None,
    overwrite: bool = False,
) -> LearnResult:
    """LEARN (§7.2b): the arm follows the teach arm; MEM and GRIP record data sets to ``path``.

    ``path`` is claimed first (:func:`files.claim`: an existing file needs
    ``overwrite``, which OPFILE has checked). The sets go to a temporary file beside it
    as they are recorded (decision 1) and the finished recording is renamed into place,
    so an error leaves an existing file as it was; Ctrl-C (``KeyboardInterrupt``) keeps
    the sets recorded so far in ``path``. A session of fewer than two sets (no job can
    be made of it, finished or interrupted) never replaces an existing recording: the
    old file stays and the result's warnings say so
    (docs/decisions.md#short-session-keeps-the-old-file). ``progress(n_sets, 50)`` is
    called after every recorded set.
    """
    with claim(path, overwrite=overwrite, what="recording") as target:
        tmp = target.temp_path()
        try:
            result = _learn(host, tmp, console, limits, timeout_s, progress, target.path.name)
        except KeyboardInterrupt:
            _keep_or_discard(target, tmp, _records_in(tmp))
            raise
        except OSError as exc:  # a full disk while the sets go to the temporary
            full = full_disk_error(exc, target.path, "recording")
            if full is None:
                raise
            raise full from None
        if result.status == "discarded":
            target.discard(tmp)
        elif not _keep_or_discard(target, tmp, result.n_taught):
            result.warnings.append(f"{KEPT_OLD} {target.path} was kept as it was")
        result.path = str(target.path)
        return result


def _records_in(path: Path) -> int:
    """How many records the temporary recording holds so far."""
    try:
        return sum(1 for line in Path(path).read_text().splitlines() if line.strip())
    except OSError:
        return 0


def _keep_or_discard(target, tmp: Path, n_sets: int) -> bool:
    """Commit the recording unless it has fewer than 2 sets and a file would be replaced;
    True if committed."""
    if n_sets < 2 and target.real.exists():
        target.discard(tmp)
        return False
    target.commit(tmp)
    return True


#: The start of the warning that says a short session left the existing recording.
KEPT_OLD = "fewer than 2 sets: the existing recording"

_TEACH_CHANNELS = [0, 1, 2, 3, 4]  # the teach arm's pots, body..roll


@dataclass
class _Teaching:
    """LEARN's state while it teaches: the listing's JOINT array, DATRAY and switch flags."""

    host: object
    path: Path
    t0: float
    timeout_s: float
    progress: Callable[[int, int], None] | None
    dead_band: WristDeadBand = field(default_factory=WristDeadBand)
    sets: list[list[int]] = field(default_factory=list)
    datray: list[int] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    grip_open: bool = False
    gpot: int = 0
    mem_held: bool = False
    iterations: int = 0

    def result(self, status: str, option: str, sets: np.ndarray, n_records: int) -> LearnResult:
        return LearnResult(
            str(self.path),
            status,
            len(self.sets),
            n_records,
            option,
            sets,
            self.warnings,
            self.iterations,
            self.host.now - self.t0,
        )


def _learn(
    host,
    path: Path,
    console: Console,
    limits: Limits,
    timeout_s: float,
    progress: Callable[[int, int], None] | None,
    name: str,
) -> LearnResult:
    """LEARN's body, recording into ``path`` (the claim's temporary file) named ``name``."""
    path = Path(path)
    _get_ready(host, path, console, limits)
    st = _Teaching(host, path, host.now, timeout_s, progress)
    try:
        status = _teach(st, console)
    finally:
        host.digout(GRIP_OFF, LATCH_GRIPPER)
    return _finish(st, console, status, name)


def _get_ready(host, path: Path, console: Console, limits: Limits) -> None:
    """Set up the ports and the 1 kHz clock, SELFADJ to the teach arm, start the file."""
    host.init()
    host.introff()
    host.stport()
    host.sttimeb(2000)
    data = _sample(host, _TEACH_CHANNELS)
    start = data[:3] + list(wrist_codes(data[3], data[4]))
    selfadj(host, start, limits=limits)
    path.write_text("")
    console.pause("THE ROBOT IS READY TO BE TAUGHT.")
    console.say("ROBOT IS NOW BEING TAUGHT. PRESS ESC-BUTTON WHEN FINISH TEACHING PROCESS.")


def _teach(st: _Teaching, console: Console) -> str:
    """The teaching loop until ESC or 50 sets: ``"done"`` or ``"full"``."""
    host = st.host
    while not host.esc():
        if host.now - st.t0 > st.timeout_s:
            raise TimeoutError(f"LEARN: no ESC within {st.timeout_s} s of teaching")
        st.iterations += 1
        if not _follow_and_read_switches(st):
            continue
        _record_set(st)
        if len(st.sets) >= MAX_SETS:
            host.beep(10)
            console.say("MEMORY FULL! LEARN PROCESS TERMINATED.")
            return "full"
        if len(st.sets) == WARN_SETS:
            host.beep(5)
            msg = "WARNING: ONLY 5 MORE MEMORIES LEFT."
            console.say(msg)
            st.warnings.append(msg)
    return "done"


def _follow_and_read_switches(st: _Teaching) -> bool:
    """Sample the teach arm, send it with ARMOUT, act on GRIP; True if a set is to be recorded.

    GRIP records at every press; MEM records once per press (held is not pressed again).
    """
    host = st.host
    data = _sample(host, _TEACH_CHANNELS)
    st.datray = data[:3] + st.dead_band(wrist_codes(data[3], data[4]))
    grip = host.distat(0)
    memory = host.distat(1)
    host.armout(st.datray)
    if grip:
        _toggle_gripper(st)
        return True
    if memory:
        return not st.mem_held
    st.mem_held = False
    return False


def _toggle_gripper(st: _Teaching) -> None:
    """GRIP: open a closed gripper while the switch is held (and note how far); else close."""
    host = st.host
    if st.grip_open:
        gripper_close(host)
        st.gpot = 0
        st.grip_open = False
        return
    host.digout(GRIP_OPEN, LATCH_GRIPPER)
    while host.distat(0) == 1:
        if host.now - st.t0 > st.timeout_s:
            raise TimeoutError("LEARN: GRIP held past the time limit")
    host.digout(GRIP_OFF, LATCH_GRIPPER)
    st.gpot = host.adin(5)
    st.grip_open = True


def _record_set(st: _Teaching) -> None:
    """BEEP(1), keep the set, append it to the file, report progress."""
    st.mem_held = True
    st.host.beep(1)
    st.sets.append(st.datray + [int(st.gpot)])
    append_learn_record(st.path, len(st.sets), st.sets[-1])
    if st.progress is not None:
        st.progress(len(st.sets), MAX_SETS)


def _finish(st: _Teaching, console: Console, status: str, name: str) -> LearnResult:
    """After teaching: too few sets, keep or discard a full memory, the end-point option,
    the final file, the gripper closed."""
    m = len(st.sets)
    console.say(f"LEARN PROCESS TERMINATED. NO. OF POINTS RECORDED = {m}")
    option = "ignore"
    sets = np.array(st.sets, dtype=np.int64).reshape(-1, 6)
    if m < 2:
        console.say("DATA RECORDED WILL NOT BE ENOUGH FOR A JOB.")
        status = "not_enough"
    else:
        if status == "full" and _discard_full(console, name):
            _close_if_open(st.host)
            return st.result("discarded", option, sets, 0)
        sets, option = _end_point(sets, console)
        text = "".join(format_learn_record(i + 1, s) + "\n" for i, s in enumerate(sets))
        st.path.write_text(text)
        console.say(
            f"ALL JOINT DATA ARE STORED IN THE FILE:- {name} TOTAL NO. OF RECORD = {len(sets)}"
        )
    _close_if_open(st.host)
    return st.result(status, option, sets, int(sets.shape[0]))


def _discard_full(console: Console, name: str) -> bool:
    """The question at a full memory: True if the data are not kept."""
    if console.ask("keep_full", "DO YOU WANT TO KEEP THE DATA ?", "yes") != "no":
        return False
    console.say(f"THE FILE {name} IS DISCARDED.")
    return True


def _end_point(sets: np.ndarray, console: Console) -> tuple[np.ndarray, str]:
    """The end-point option, asked only when the last set is not the first."""
    if np.array_equal(sets[0, :5], sets[-1, :5]):
        return sets, "ignore"
    console.say("THE FINAL POSITION DOES NOT MATCH WITH THE INITIAL.")
    option = console.ask("end_point", "END-POINT OPTION (ignore/replace/append/reverse)", "ignore")
    return apply_end_point(sets, option), option

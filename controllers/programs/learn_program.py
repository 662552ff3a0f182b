"""LEARN (§7.2b, App. B): the arm follows the teach arm; MEM and GRIP record data sets."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from controllers.jobfile import append_learn_record, format_learn_record
from controllers.programs.common import (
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
from controllers.programs.console import Console
from controllers.programs.selfadj_program import selfadj
from controllers.trajectory import SMOOTH_LIMITS, Limits
from twin.files import claim
from twin.interface_board import LATCH_GRIPPER

__all__ = ["LearnResult", "apply_end_point", "learn"]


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
class LearnResult:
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

    def to_dict(self) -> dict:
        """JSON-ready form."""
        d = dict(self.__dict__)
        d["sets"] = self.sets.tolist()
        return d


def learn(
    host,
    path: str | os.PathLike,
    console: Console,
    *,
    limits: Limits = SMOOTH_LIMITS,
    timeout_s: float = 3600.0,
    progress: Callable[[int, int], None] | None = None,
    overwrite: bool = False,
) -> LearnResult:
    """LEARN (§7.2b): the arm follows the teach arm; MEM and GRIP record data sets to ``path``.

    ``path`` is claimed first (:func:`twin.files.claim`: an existing file needs
    ``overwrite``, which OPFILE has checked). The sets go to a temporary file beside it
    as they are recorded (decision 1) and the finished recording is renamed into place,
    so an error leaves an existing file as it was; Ctrl-C (``KeyboardInterrupt``) keeps
    the sets recorded so far in ``path``. ``progress(n_sets, 50)`` is called after every
    recorded set.
    """
    with claim(path, overwrite=overwrite, what="recording") as target:
        tmp = target.temp_path()
        try:
            result = _learn(host, tmp, console, limits, timeout_s, progress, target.path.name)
        except KeyboardInterrupt:
            target.commit(tmp)
            raise
        if result.status == "discarded":
            target.discard(tmp)
        else:
            target.commit(tmp)
        result.path = str(target.path)
        return result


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
    host.init()
    host.introff()
    host.stport()
    host.sttimeb(2000)
    teach = [0, 1, 2, 3, 4]
    data = _sample(host, teach)
    start = data[:3] + list(wrist_codes(data[3], data[4]))
    selfadj(host, start, limits=limits)
    path.write_text("")
    console.pause("THE ROBOT IS READY TO BE TAUGHT.")
    console.say("ROBOT IS NOW BEING TAUGHT. PRESS ESC-BUTTON WHEN FINISH TEACHING PROCESS.")
    t0 = host.now
    dead_band = WristDeadBand()
    joint: list[list[int]] = []
    warnings: list[str] = []
    grip_open = False
    gpot = 0
    mem_held = False
    status = "done"
    iterations = 0
    try:
        while True:
            if host.esc():
                break
            if host.now - t0 > timeout_s:
                raise TimeoutError(f"LEARN: no ESC within {timeout_s} s of teaching")
            iterations += 1
            data = _sample(host, teach)
            datray = data[:3] + dead_band(wrist_codes(data[3], data[4]))
            grip = host.distat(0)
            memory = host.distat(1)
            host.armout(datray)
            record = False
            if grip:
                if not grip_open:
                    host.digout(GRIP_OPEN, LATCH_GRIPPER)
                    while host.distat(0) == 1:
                        if host.now - t0 > timeout_s:
                            raise TimeoutError("LEARN: GRIP held past the time limit")
                    host.digout(GRIP_OFF, LATCH_GRIPPER)
                    gpot = host.adin(5)
                    grip_open = True
                else:
                    gripper_close(host)
                    gpot = 0
                    grip_open = False
                record = True
            elif memory:
                if not mem_held:
                    record = True
            else:
                mem_held = False
            if not record:
                continue
            mem_held = True
            host.beep(1)
            joint.append(datray + [int(gpot)])
            append_learn_record(path, len(joint), joint[-1])
            if progress is not None:
                progress(len(joint), MAX_SETS)
            if len(joint) >= MAX_SETS:
                host.beep(10)
                console.say("MEMORY FULL! LEARN PROCESS TERMINATED.")
                status = "full"
                break
            if len(joint) == WARN_SETS:
                host.beep(5)
                msg = "WARNING: ONLY 5 MORE MEMORIES LEFT."
                console.say(msg)
                warnings.append(msg)
    finally:
        host.digout(GRIP_OFF, LATCH_GRIPPER)
    m = len(joint)
    console.say(f"LEARN PROCESS TERMINATED. NO. OF POINTS RECORDED = {m}")
    option = "ignore"
    if m < 2:
        console.say("DATA RECORDED WILL NOT BE ENOUGH FOR A JOB.")
        status = "not_enough"
        sets = np.array(joint, dtype=np.int64).reshape(-1, 6)
    else:
        sets = np.array(joint, dtype=np.int64)
        if (
            status == "full"
            and console.ask("keep_full", "DO YOU WANT TO KEEP THE DATA ?", "yes") == "no"
        ):
            console.say(f"THE FILE {name} IS DISCARDED.")
            _close_if_open(host)
            return LearnResult(
                str(path), "discarded", m, 0, option, sets, warnings, iterations, host.now - t0
            )
        if not np.array_equal(sets[0, :5], sets[-1, :5]):
            console.say("THE FINAL POSITION DOES NOT MATCH WITH THE INITIAL.")
            option = console.ask(
                "end_point", "END-POINT OPTION (ignore/replace/append/reverse)", "ignore"
            )
            sets = apply_end_point(sets, option)
        path.write_text("".join(format_learn_record(i + 1, s) + "\n" for i, s in enumerate(sets)))
        console.say(
            f"ALL JOINT DATA ARE STORED IN THE FILE:- {name} TOTAL NO. OF RECORD = {len(sets)}"
        )
    _close_if_open(host)
    return LearnResult(
        str(path), status, m, int(sets.shape[0]), option, sets, warnings, iterations, host.now - t0
    )

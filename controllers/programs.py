"""Host programs of ch. 7 on the twin: ALIGN, OPFILE, LEARN, GO, SELFADJ (§7.1-7.2, App. B).

Every program reaches the arm only through :class:`twin.host.Host` (STPORT, DIGOUT,
POSITN, WRIST, ARMOUT, ADIN, ADSWST, DISTAT, TIMST/TIMRR, BEEP, ESC) and talks to the
person at the keyboard through a :class:`Console` (its PAUSE prompts, Y/N questions and
messages). Lab-side answers - a scripted operator, the lab assistant who flips the power
and ALIGN switches - are plugged into the console; no program touches the twin itself.
TRIM and SMOOTH, which need no arm, are in :mod:`controllers.compiler`.

Programs and the listing details they keep:

* :func:`selfadj` - sample the arm pots (6, 7, 8), the teach arm's wrist pots (3, 4) and
  the gripper pot (5); close the gripper first if it is open (DIGOUT(2,5) until ADIN(5)
  <= 0); if body, shoulder and elbow already match send only the wrist; else send the
  wrist, then the two-point quintic (6.2c) timed with SMOOTH's limits, POSITN against
  TIMST/TIMRR.
* :func:`align` - the operator brings the wrist to its reference lines, sets the ALIGN
  switch and switches the power on; DISTAT bit 7 is polled until the +5 V rail is seen
  (``NO POWER IS DETECTED``), then DIGOUT(100, 3) and DIGOUT(150, 1) preset pitch and
  roll (facts item 1: the listing's latches), then the switch goes back to OPERATE.
* :func:`opfile` - writes NAME.JOB holding the recording's name; an existing recording is
  never overwritten unless the console consents.
* :func:`learn` - SELFADJ to the teach arm, then the loop: ESC ends; sample the five
  teach pots (ADSWST, 1 kHz clock STTIMEB(2000)), convert the wrist pots to step codes
  ``NINT((WPPOT+1242)/10.23724)``, ``NINT((WRPOT+1856)/8.06333)`` clamped at 0 and
  changed only when they move by 2 or more (the ±1 dead-band), DISTAT GRIP and MEM,
  ARMOUT; GRIP with the gripper closed opens it for as long as the switch is held
  (DIGOUT(1,5)) and records the pot reading, GRIP with it open closes it (DIGOUT(2,5)
  until ADIN(5) <= 0) and records 0; MEM records one set per press; every set is
  acknowledged by BEEP(1); at most 50 sets; the end-point options when the first and
  last sets differ; the gripper closed before the program ends.
* :func:`go` - SELFADJ to the start, the optional wrist re-alignment (WRIST(100, 150)
  with the ALIGN switch on), the repeat count for cyclic jobs (0 = until ESC), the
  sections evaluated against TIMST/TIMRR and sent with POSITN as fast as the host
  allows, the wrist target sent at each segment start (mode K) or each section start
  (mode A), the gripper opened (GOPEN) or closed (GCLOSE) between sections, ESC as the
  emergency stop, the gripper closed at the end.

Decisions (evidence in brackets):

1. LEARN writes each set as it is recorded, flushed, in its own ``(I5,5I10,I5)`` layout,
   and rewrites the file at the end with the end-point option applied (the listing keeps
   the sets in memory and writes them only at ESC, so an interrupted session lost
   everything; the final file is the listing's, byte for byte). The file written is a
   temporary beside the recording (:mod:`twin.files`), renamed onto it at the end or on
   Ctrl-C, so an error leaves an existing recording as it was and an interrupted
   session keeps its sets.
2. The 45-set warning comes after the 45th set (§7.2b "when 45 sets of data are
   recorded", and the message "ONLY 5 MORE MEMORIES LEFT"; the listing's ``M.NE.45``
   test fires one set early). At the 50th set teaching stops (BEEP(10)).
3. LEARN with fewer than 2 sets ends with ``status="not_enough"`` instead of restarting
   (a scripted operator cannot be asked again); the sets are kept in the file.
4. GO checks ESC at every segment start (the listing) and every 50 ms of motion (so a
   two-point section of several seconds can be stopped); ESC stops the job where it
   is (the last command is held) and GO then closes the gripper as at its normal end.
5. GO sends the section's wrist target at the start of a two-point section in both
   modes (the listing sends it only in mode K, so in mode A a two-point section never
   turned the wrist). Between sections the gripper is set to the next section's value
   (opened to it, or closed), rather than toggled (see :mod:`controllers.compiler`).
6. SELFADJ and GO send the segment's end point once when its time is up (the listings
   stop at the last clock reading before it; the ends are flat, so this changes the
   last command by less than one code and removes the rounding doubt).
7. Loops that wait for the arm (gripper closing, power) give up after ``timeout_s`` of
   simulated time with ``RuntimeError``/``TimeoutError`` instead of hanging.
8. GO dwells ``dwell_s`` (default 6 s) at every goal point before any gripper action
   or the next section; the listing goes straight on. The position servo lags its
   moving command (no velocity control, §2.2b): on the twin, arriving without a dwell
   leaves the elbow several degrees short of the goal point when the next section
   starts, and opening the gripper before the arm has arrived is a move with an open
   gripper (§2.1c). The dwell also sets how alike the cycles start: the lag networks
   (time constants 1-2.2 s, Table 5.5-6) keep part of the drive of the last move, and
   a joint resting in its dead-space starts the next move earlier or later with it.
   Measured on the example (6 cycles, RMS spread of cycles 2..6 of the shoulder, the
   worst joint): dwell 1 s 0.73°, 3 s 0.69°, 4 s 0.49°, 5 s 0.013°, 6 s 0.007°, 8 s
   0.016°, 10 s 0.02°; a threshold wait (:func:`settle`, whose exit instant changes
   from cycle to cycle) 1-3°. 6 s is 2.7 times the slowest lag time constant (the
   shoulder's 2.2 s), which leaves about 7 % of the last move's drive.
   ``dwell_s=None`` selects :func:`settle` (poll the arm pots until within
   ``settle_tol_deg`` of the goal, or still for 3 s, or ``settle_timeout_s``); ``0``
   is the listing. Pot codes per degree come from the
   joint ranges of §2.1a (20 V over 270°, 90°, 90°: ``4096/range`` codes/°).
9. GOPEN stops driving when the gripper pot stops rising (see :func:`gripper_open_to`).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from controllers.jobfile import Job, append_learn_record, format_learn_record
from controllers.trajectory import SMOOTH_LIMITS, Limits, plan_section
from twin.files import TargetExistsError, check_output_path, claim, write_text
from twin.interface_board import LATCH_GRIPPER, LATCH_PITCH, LATCH_ROLL

__all__ = [
    "Console",
    "wrist_codes",
    "WristDeadBand",
    "gripper_close",
    "gripper_open_to",
    "SelfAdjResult",
    "selfadj",
    "AlignResult",
    "align",
    "opfile",
    "LearnResult",
    "learn",
    "apply_end_point",
    "GoResult",
    "GoLog",
    "go",
    "prepare_segments",
    "stream_segment",
    "MAX_SETS",
    "WARN_SETS",
    "REFERENCE_CODES",
    "CODES_PER_DEG",
    "settle",
]

MAX_SETS = 50
WARN_SETS = 45
#: Joint ranges of body, shoulder and elbow (§2.1a), degrees; the pots span 20 V over them.
JOINT_RANGE_DEG = (270.0, 90.0, 90.0)
#: Pot (and DAC) codes per degree of each DC joint: 20 V = 4096 codes over the range.
CODES_PER_DEG = tuple(4096.0 / r for r in JOINT_RANGE_DEG)
#: ALIGN's preset codes for pitch and roll (§7.2a, Table 7.2a-1).
REFERENCE_CODES = (100, 150)
GRIP_OFF, GRIP_OPEN, GRIP_CLOSE = 0, 1, 2
_ESC_EVERY_MS = 50.0


# --------------------------------------------------------------------------- console ---


class Console:
    """The host's screen and keyboard as the programs see them.

    Parameters
    ----------
    answers
        Replies to questions by key (``"overwrite"``, ``"end_point"``, ``"keep_full"``,
        ``"resume"``); a missing key takes the question's default.
    on_pause
        Called with the text of every PAUSE prompt; the lab acts there (switches, poses).
    on_message
        Called with every line the program prints.
    """

    def __init__(
        self,
        answers: dict[str, str] | None = None,
        on_pause: Callable[[str], None] | None = None,
        on_message: Callable[[str], None] | None = None,
    ):
        self.answers = dict(answers or {})
        self.on_pause = on_pause
        self.on_message = on_message
        self.transcript: list[str] = []

    def say(self, text: str) -> None:
        """Print a message."""
        self.transcript.append(text)
        if self.on_message is not None:
            self.on_message(text)

    def pause(self, text: str) -> None:
        """PAUSE: show ``text`` and wait for the operator (who may act on the lab meanwhile)."""
        self.say(text)
        if self.on_pause is not None:
            self.on_pause(text)

    def ask(self, key: str, question: str, default: str) -> str:
        """A question; the answer for ``key`` or ``default``."""
        answer = self.answers.get(key, default)
        self.say(f"{question} -> {answer}")
        return answer


# --------------------------------------------------------------------------- helpers ---


def wrist_codes(pitch_pot: int, roll_pot: int) -> tuple[int, int]:
    """Teach-arm wrist pot codes to step codes (7.2b-1/2 as in LEARN/SELFADJ), clamped at 0."""
    p = _nint((pitch_pot + 1242) / 10.23724)
    r = _nint((roll_pot + 1856) / 8.06333)
    return max(p, 0), max(r, 0)


def _nint(x: float) -> int:
    """Fortran NINT: nearest integer, halves away from zero."""
    return math.floor(x + 0.5) if x >= 0 else -math.floor(0.5 - x)


class WristDeadBand:
    """LEARN's ±1 dead-band: a wrist code changes only when it moves by 2 or more."""

    def __init__(self) -> None:
        self.held = [0, 0]  # DATA4, DATA5 start at 0

    def __call__(self, codes: Sequence[int]) -> list[int]:
        out = []
        for i, c in enumerate(codes):
            if abs(c - self.held[i]) < 2:
                out.append(self.held[i])
            else:
                self.held[i] = int(c)
                out.append(int(c))
        return out


def gripper_close(host, timeout_s: float = 20.0) -> float:
    """GCLOSE: drive closing until the gripper pot reads <= 0; returns the time taken (s)."""
    t0 = host.now
    host.digout(GRIP_CLOSE, LATCH_GRIPPER)
    while host.adin(5) > 0:
        if host.now - t0 > timeout_s:
            host.digout(GRIP_OFF, LATCH_GRIPPER)
            raise RuntimeError(f"the gripper did not close within {timeout_s} s")
    host.digout(GRIP_OFF, LATCH_GRIPPER)
    return host.now - t0


def gripper_open_to(
    host, pot_code: int, timeout_s: float = 20.0, stall_s: float = 0.3
) -> tuple[float, int]:
    """GOPEN(IGPOT): drive opening until the gripper pot reads >= ``pot_code``.

    Decision 9: the listing drives until the pot reaches the recorded opening, however
    long; if the jaws are already at their stop (the string path, and so the opening a
    pot reading means, depends on the arm's configuration, §2.1c) that only pulls the
    string harder. Here the drive stops when the pot has not risen for ``stall_s``.
    Returns the time taken (s) and the last pot code.
    """
    t0 = host.now
    host.digout(GRIP_OPEN, LATCH_GRIPPER)
    best = host.adin(5)
    t_rise = host.now
    code = best
    while code < pot_code:
        if host.now - t0 > timeout_s:
            host.digout(GRIP_OFF, LATCH_GRIPPER)
            raise RuntimeError(f"the gripper did not open to pot code {pot_code} in {timeout_s} s")
        code = host.adin(5)
        if code > best:
            best, t_rise = code, host.now
        elif host.now - t_rise > stall_s:
            break
    host.digout(GRIP_OFF, LATCH_GRIPPER)
    return host.now - t0, code


def settle(
    host,
    goal: Sequence[float],
    *,
    tol_deg: float = 0.8,
    still_s: float = 3.0,
    timeout_s: float = 10.0,
    poll_s: float = 0.01,
) -> tuple[float, list[int]]:
    """Wait until the arm pots are within ``tol_deg`` of ``goal`` codes or stop moving.

    Returns the time waited (s) and the last pot codes (decision 8).
    """
    t0 = host.now
    tol = [tol_deg * c for c in CODES_PER_DEG]
    last = [host.adin(6), host.adin(7), host.adin(8)]
    t_still = host.now
    while True:
        if all(abs(last[j] - goal[j]) <= tol[j] for j in range(3)):
            break
        if host.now - t0 >= timeout_s or host.now - t_still >= still_s:
            break
        host.wait(poll_s)
        now = [host.adin(6), host.adin(7), host.adin(8)]
        if any(abs(now[j] - last[j]) > 1 for j in range(3)):
            t_still = host.now
            last = now
    return host.now - t0, last


def _sample(host, channels: list[int]) -> list[int]:
    host.intron()
    data = host.adswst(channels + [999], 1, len(channels))
    host.introff()
    return [int(v) for v in data]


# --------------------------------------------------------------------------- SELFADJ ---


@dataclass
class SelfAdjResult:
    """What SELFADJ did."""

    start: list[int]
    target: list[int]
    closed_gripper: bool
    moved: bool
    duration_s: float
    n_commands: int

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return dict(self.__dict__)


def selfadj(
    host,
    target: Sequence[int],
    *,
    limits: Limits = SMOOTH_LIMITS,
    timeout_s: float = 20.0,
    on_command: Callable[[float, list[int]], None] | None = None,
) -> SelfAdjResult:
    """SELFADJ(F2): bring the arm to ``target`` (body, shoulder, elbow, pitch, roll codes).

    The gripper is closed before any motion. ``on_command(t, codes)`` sees every POSITN.
    """
    f2 = [int(v) for v in target]
    if len(f2) != 5:
        raise ValueError(f"target must hold 5 codes (body..roll), got {len(f2)}")
    f1 = _sample(host, [6, 7, 8, 3, 4, 5])
    closed = False
    if f1[5] != 0:
        gripper_close(host, timeout_s)
        closed = True
    p1, r1 = wrist_codes(f1[3], f1[4])
    t_start = host.now
    if f1[:3] == f2[:3]:
        host.wrist(f2[3:5])
        return SelfAdjResult(f1[:3] + [p1, r1], f2, closed, False, 0.0, 0)
    plan = plan_section([f1[:3], f2[:3]], [[p1, r1], f2[3:5]], limits=limits, wrist_mode="A")
    coef = plan.real_time_coef()[0] * 1000.0 ** -np.arange(6.0)  # t in ms
    b1, b4, b5, b6 = coef[:, 0], coef[:, 3], coef[:, 4], coef[:, 5]
    tout = plan.duration_s * 1000.0
    host.wrist(f2[3:5])
    host.timst(0)
    n = 0
    while True:
        t = host.timrr(0)
        if t > tout:
            break
        t3 = t**3
        cmd = [_nint(b1[j] + b4[j] * t3 + b5[j] * t3 * t + b6[j] * t3 * t * t) for j in range(3)]
        host.positn(cmd)
        n += 1
        if on_command is not None:
            on_command(host.now, cmd)
    host.positn(f2[:3])
    if on_command is not None:
        on_command(host.now, f2[:3])
    return SelfAdjResult(f1[:3] + [p1, r1], f2, closed, True, host.now - t_start, n + 1)


# --------------------------------------------------------------------------- ALIGN ---


@dataclass
class AlignResult:
    """What ALIGN did."""

    waited_for_power: bool
    codes: tuple[int, int]
    time_s: float

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {
            "waited_for_power": self.waited_for_power,
            "codes": list(self.codes),
            "time_s": self.time_s,
        }


def align(host, console: Console, *, timeout_s: float = 600.0, poll_s: float = 0.01) -> AlignResult:
    """ALIGN (§7.2a): set the wrist reference and preset the counters to 100 and 150."""
    host.init()
    host.introff()
    host.stport()
    console.say("PLEASE FOLLOW THE INSTRUCTIONS EXACTLY.")
    console.pause("BRING THE GRIPPERS TO THEIR REFERENCE POSITIONS.")
    console.pause("SWITCH THE ALIGN SWITCH TO ON POSITION.")
    console.pause("SWITCH ON THE POWER SUPPLY OF THE ARMS.")
    waited = False
    t0 = host.now
    if host.distat(7) == 0:
        console.say("NO POWER IS DETECTED. PLEASE CHECK POWER SUPPLY.")
        waited = True
        while host.distat(7) == 0:
            if host.now - t0 > timeout_s:
                raise TimeoutError(f"ALIGN: no power detected within {timeout_s} s")
            host.wait(poll_s)
    host.digout(REFERENCE_CODES[0], LATCH_PITCH)
    host.digout(REFERENCE_CODES[1], LATCH_ROLL)
    console.pause("SWITCH THE ALIGN SWITCH BACK TO OPERATE POSITION.")
    console.say("ALIGNMENT PROCESS FINISHED.")
    return AlignResult(waited, REFERENCE_CODES, host.now)


# --------------------------------------------------------------------------- OPFILE ---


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
    (:class:`twin.files.TargetExistsError`), and a "no" refuses it too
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


# --------------------------------------------------------------------------- LEARN ---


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


def _close_if_open(host) -> None:
    if host.adin(5) > 0:
        gripper_close(host)


# --------------------------------------------------------------------------- GO ---


@dataclass
class GoLog:
    """What GO sent, for comparing planned with executed motion (times are simulated s).

    ``segments`` rows: ``(cycle, section, segment, t_start_s, duration_s)``; the segment's
    coefficients are those of the job. ``goals``: ``(cycle, section, t_arrive_s,
    t_leave_s)`` at every section end. ``gripper``: ``(t_s, "open"/"close", pot_code)``.
    ``wrist``: ``(t_s, pitch, roll)`` for every WRIST command. ``stopped_s``: when ESC
    stopped the job (None if it ran to the end).
    """

    segments: list[tuple[int, int, int, float, float]] = field(default_factory=list)
    goals: list[tuple[int, int, float, float]] = field(default_factory=list)
    gripper: list[tuple[float, str, int]] = field(default_factory=list)
    wrist: list[tuple[float, int, int]] = field(default_factory=list)
    cycle_starts: list[float] = field(default_factory=list)
    stopped_s: float | None = None


@dataclass
class GoResult:
    """What GO did."""

    status: str  # "done" or "emergency_stop"
    cycles: int
    n_commands: int
    wall_s: float
    sim_s: float
    log: GoLog
    selfadj: SelfAdjResult | None = None

    def to_dict(self) -> dict:
        """JSON-ready summary (without the log)."""
        return {
            "status": self.status,
            "cycles": self.cycles,
            "n_commands": self.n_commands,
            "wall_s": self.wall_s,
            "sim_s": self.sim_s,
        }


def _set_gripper(host, current: int, wanted: int, log: GoLog) -> int:
    if wanted == current:
        return current
    if current != 0:
        gripper_close(host)
        log.gripper.append((host.now, "close", 0))
    if wanted != 0:
        _, reached = gripper_open_to(host, wanted)
        log.gripper.append((host.now, "open", int(reached)))
    return wanted


def prepare_segments(section) -> list[tuple[list[list[float]], float]]:
    """A job section's segments as Horner coefficient lists (t in ms) and end times (ms)."""
    segs = []
    for s in range(section.coef.shape[0]):
        c = section.coef[s]
        deg = int(np.max(np.nonzero(np.any(c != 0.0, axis=0))[0], initial=0))
        polys = [list(map(float, c[j, : deg + 1]))[::-1] for j in range(3)]
        segs.append((polys, float(section.times_ms[s])))
    return segs


def stream_segment(host, polys: list[list[float]], tout_ms: float) -> tuple[int, bool]:
    """GO's inner loop for one segment: read TIMRR, evaluate, POSITN, until ``tout_ms``.

    The clock was started (TIMST) by the caller. The segment's end point is sent once its
    time is up (decision 6); ESC is polled every 50 ms of segment time (decision 4).
    Returns the number of command sets sent and whether ESC stopped the segment.
    """
    positn, timrr = host.positn, host.timrr
    n = 0
    next_esc = _ESC_EVERY_MS
    while True:
        t = timrr(0)
        if t > tout_ms:
            t = tout_ms
        cmd = []
        for p in polys:
            acc = 0.0
            for c in p:
                acc = acc * t + c
            cmd.append(_nint(acc))
        positn(cmd)
        n += 1
        if t >= tout_ms:
            return n, False
        if t >= next_esc:
            next_esc += _ESC_EVERY_MS
            if host.esc():
                return n, True


def go(
    host,
    job: Job,
    console: Console,
    *,
    cycles: int = 1,
    realign: bool = False,
    limits: Limits = SMOOTH_LIMITS,
    max_cycles: int = 1000,
    settle_tol_deg: float = 0.8,
    settle_timeout_s: float = 10.0,
    dwell_s: float | None = 6.0,
    progress: Callable[[int, int], None] | None = None,
) -> GoResult:
    """GO (§7.2d): execute a compiled job ``cycles`` times (cyclic jobs; 0 = until ESC).

    ``max_cycles`` bounds ``cycles = 0`` on a twin nobody stops. ``dwell_s`` (or, with
    ``dwell_s=None``, ``settle_tol_deg`` and ``settle_timeout_s``) sets the wait at goal
    points (decision 8). ``progress(done,
    total)`` is called after every cycle (``total`` = 0 when unbounded).
    """
    import time as _time

    if isinstance(cycles, bool) or int(cycles) != cycles or cycles < 0:
        raise ValueError(f"cycles must be an integer >= 0 (0 = until stopped), got {cycles!r}")
    wall0 = _time.perf_counter()
    host.init()
    host.introff()
    host.stport()
    console.say(f"JOB DATA IS FROM:- {job.source}")
    if realign:
        console.pause(
            "RESET THE WRIST: POWER OFF, WRIST TO THE REFERENCE LINES, ALIGN ON, POWER ON."
        )
        host.wrist(list(REFERENCE_CODES))
        console.pause("WRIST REFERENCE POSITION SET. SWITCH ALIGNMENT SWITCH BACK TO OP. POSITION.")
    n_times = int(cycles) if job.cyclic else 1
    limit = n_times if n_times > 0 else max_cycles
    sa = selfadj(host, [int(v) for v in job.start], limits=limits)
    console.pause("THE ROBOT IS READY TO GO.")
    console.say("ROBOT IS IN OPERATION. PRESS ESC-BUTTON FOR EMERGENCY STOP.")
    t_sim0 = host.now
    log = GoLog()
    grip = 0
    n_cmd = 0
    status = "done"
    done_cycles = 0
    timst = host.timst
    # real-time coefficient lists per section / segment / joint (t in ms)
    prepared = [prepare_segments(sec) for sec in job.sections]
    stop = False
    for cycle in range(limit):
        log.cycle_starts.append(host.now)
        for k, sec in enumerate(job.sections):
            grip = _set_gripper(host, grip, sec.gripper, log)
            for s, (polys, tout) in enumerate(prepared[k]):
                if host.esc():
                    stop = True
                    break
                if job.fast:
                    if s == 0:
                        w = [int(v) for v in sec.wrist[0]]
                        host.wrist(w)
                        log.wrist.append((host.now, *w))
                else:
                    w = [int(v) for v in sec.wrist[s]]
                    host.wrist(w)
                    log.wrist.append((host.now, *w))
                timst(0)
                t_seg0 = host.now
                sent, stop = stream_segment(host, polys, tout)
                n_cmd += sent
                log.segments.append((cycle, k, s, t_seg0, tout / 1000.0))
                if stop:
                    break
            if stop:
                break
            t_arrive = host.now
            if dwell_s is None:
                settle(
                    host, sec.goal_points()[1], tol_deg=settle_tol_deg, timeout_s=settle_timeout_s
                )
            elif dwell_s > 0:
                host.wait(dwell_s)
            log.goals.append((cycle, k, t_arrive, t_arrive))
        if stop:
            status = "emergency_stop"
            log.stopped_s = host.now
            console.say("EMERGENCY STOP.")
            break
        done_cycles += 1
        if progress is not None:
            progress(done_cycles, n_times)
    # the time each goal point is left: the next section's first command (after gripper action)
    goals = log.goals
    seg_starts = {(c, k): t for c, k, s, t, _ in log.segments if s == 0}
    for i, (c, k, ta, _) in enumerate(goals):
        nxt = (c, k + 1) if k + 1 < len(job.sections) else (c + 1, 0)
        goals[i] = (c, k, ta, seg_starts.get(nxt, ta))
    if host.adin(5) > 0:
        gripper_close(host)
        log.gripper.append((host.now, "close", 0))
    if goals and goals[-1][3] == goals[-1][2]:
        c, k, ta, _ = goals[-1]
        goals[-1] = (c, k, ta, host.now)
    return GoResult(
        status, done_cycles, n_cmd, _time.perf_counter() - wall0, host.now - t_sim0, log, sa
    )

"""A scripted teach-arm operator: timed poses and switch presses that drive LEARN (§2.4, §7.2b).

The operator is lab-side: it moves the twin's teach arm (:attr:`twin.Twin.teach_arm`),
presses its GRIP and MEM switches and the host keyboard's ESC key, and answers LEARN's
and OPFILE's questions. Host programs never see it; they read the teach arm through the
Lab Master like the 1987 host did.

Session file (plain text, one item per line, ``#`` starts a comment)::

    # directives (no time)
    units    deg                 # angles in degrees (default) or rad
    answer   end_point reverse   # LEARN's end-point option: ignore|replace|append|reverse
    answer   overwrite no        # OPFILE: may an existing recording be overwritten? yes|no
    answer   keep_full yes       # LEARN at 50 sets: keep the data? yes|no
    # timed events: TIME EVENT ARGS; TIME in s from the start of teaching, non-decreasing
    0.0  pose  body=0 shoulder=0 elbow=0 pitch=0 roll=0   # set the pose at once
    0.5  move  2.0 body=30 shoulder=10                    # glide there in 2.0 s
    3.0  mem   0.3                                        # hold MEM 0.3 s
    4.0  grip  1.2                                        # hold GRIP 1.2 s (opens that long)
    9.0  esc                                              # press ESC: end of teaching

Angles are the manipulator's joint coordinates (body, shoulder, elbow, pitch, roll), as
:meth:`twin.teach_arm.TeachArm.set_pose` takes them. A ``move`` keeps the joints it does
not name, eases with ``3s^2 - 2s^3`` (a hand starts and stops gently) and must not
overlap another ``move`` or ``pose``. The first timed event must be a ``pose``.

Errors name the file, the line and the problem (:class:`SessionError`).
"""

from __future__ import annotations

import math
import os
from bisect import bisect_right
from dataclasses import dataclass, field
from pathlib import Path

from files import read_text
from thesis import JOINTS, LEARN_END_POINT_OPTIONS

__all__ = [
    "JOINTS",
    "SessionError",
    "Event",
    "Session",
    "parse_session",
    "read_session",
    "Operator",
    "attach",
    "LabAssistant",
]

#: LEARN's end-point options (§7.2b): keep as is, replace the last set by the first,
#: append the first set (an arbitrary route back), return by the same route reversed.
_ANSWERS = {
    "end_point": LEARN_END_POINT_OPTIONS,
    "overwrite": ("yes", "no"),
    "keep_full": ("yes", "no"),
}
_EVENTS = ("pose", "move", "mem", "grip", "esc")


class SessionError(ValueError):
    """A session file that does not follow the format (names file, line, problem)."""

    def __init__(self, path: str, line: int, problem: str):
        self.path, self.line, self.problem = path, line, problem
        super().__init__(f"{path}, line {line}: {problem}")


@dataclass(frozen=True)
class Event:
    """One timed operator action."""

    time_s: float
    kind: str
    duration_s: float = 0.0
    targets_rad: tuple[tuple[int, float], ...] = ()
    line: int = 0


@dataclass
class Session:
    """A parsed session: timed events and the answers to the programs' questions."""

    events: list[Event]
    answers: dict[str, str] = field(default_factory=dict)
    source: str = "<string>"

    @property
    def duration_s(self) -> float:
        """Time of the last event's end (s)."""
        return max(e.time_s + e.duration_s for e in self.events)

    @property
    def end_point(self) -> str:
        """LEARN's end-point option (default ``ignore``)."""
        return self.answers.get("end_point", "ignore")

    def answer(self, key: str, default: str) -> str:
        """The session's answer to ``key`` or ``default``."""
        return self.answers.get(key, default)

    @property
    def n_mem(self) -> int:
        """Number of MEM presses."""
        return sum(e.kind == "mem" for e in self.events)

    @property
    def n_grip(self) -> int:
        """Number of GRIP presses."""
        return sum(e.kind == "grip" for e in self.events)


def _float(text: str, path: str, line: int, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise SessionError(path, line, f"{what} is not a number: {text!r}") from None
    if not math.isfinite(value):
        raise SessionError(path, line, f"{what} must be finite, got {text!r}")
    return value


def parse_session(text: str, source: str = "<string>") -> Session:
    """Parse a session file's text (format in the module docstring).

    Parameters
    ----------
    text
        The file's text.
    source
        Its name, for the errors.

    Returns
    -------
    Session
        Its events (angles in rad, times in s) and answers.

    Raises
    ------
    SessionError
        The first line that cannot be used, with the file and line.
    """
    scale = math.pi / 180.0
    events: list[Event] = []
    answers: dict[str, str] = {}
    last_t = -math.inf
    busy_until = -math.inf
    for ln, raw in enumerate(text.splitlines(), start=1):
        words = raw.split("#", 1)[0].split()
        if not words:
            continue
        head = words[0].lower()
        if head == "units":
            scale = _parse_units(words, source, ln, bool(events))
            continue
        if head == "answer":
            key, value = _parse_answer(words, source, ln)
            answers[key] = value
            continue
        event = _parse_event(words, source, ln, scale, events, last_t, busy_until)
        if event.kind in ("pose", "move"):
            busy_until = event.time_s + event.duration_s
        events.append(event)
        last_t = event.time_s
    if not events:
        raise SessionError(source, max(1, len(text.splitlines())), "no events in the session")
    return Session(events, answers, source)


def _parse_units(words: list[str], source: str, ln: int, after_events: bool) -> float:
    """A ``units deg|rad`` line: radians per unit."""
    if len(words) != 2 or words[1].lower() not in ("deg", "rad"):
        raise SessionError(source, ln, "units must be 'deg' or 'rad'")
    if after_events:
        raise SessionError(source, ln, "units must come before the first event")
    return math.pi / 180.0 if words[1].lower() == "deg" else 1.0


def _parse_answer(words: list[str], source: str, ln: int) -> tuple[str, str]:
    """An ``answer KEY VALUE`` line: the key and its (lower-case) value."""
    if len(words) != 3 or words[1] not in _ANSWERS:
        raise SessionError(source, ln, f"answer needs a key of {sorted(_ANSWERS)} and a value")
    if words[2].lower() not in _ANSWERS[words[1]]:
        raise SessionError(
            source,
            ln,
            f"answer {words[1]} must be one of {', '.join(_ANSWERS[words[1]])}, got {words[2]!r}",
        )
    return words[1], words[2].lower()


def _parse_event(words, source, ln, scale, events, last_t, busy_until) -> Event:
    """A ``TIME EVENT [DURATION] [JOINT=ANGLE ...]`` line (see the module docstring)."""
    t = _float(words[0], source, ln, "event time")
    if t < 0:
        raise SessionError(source, ln, f"event time must be >= 0 s, got {t}")
    if t < last_t:
        raise SessionError(source, ln, f"event times must not decrease ({t} after {last_t})")
    if len(words) < 2 or words[1].lower() not in _EVENTS:
        got = repr(words[1]) if len(words) > 1 else "none"
        raise SessionError(source, ln, f"event must be one of {', '.join(_EVENTS)}, got {got}")
    kind = words[1].lower()
    duration, args = _parse_duration(kind, words[2:], source, ln)
    targets: list[tuple[int, float]] = []
    if kind in ("pose", "move"):
        targets = _parse_targets(kind, args, source, ln, scale, first=not events)
        if t < busy_until - 1e-12:
            raise SessionError(source, ln, f"{kind} at {t} s overlaps the move before it")
    elif args:
        raise SessionError(source, ln, f"unexpected arguments for {kind}: {' '.join(args)}")
    if not events and kind != "pose":
        raise SessionError(source, ln, "the first event must be a pose")
    return Event(t, kind, duration, tuple(targets), ln)


def _parse_duration(kind: str, args: list[str], source: str, ln: int):
    """A move's, mem's or grip's duration (s; mem and grip have defaults) and the rest."""
    if kind not in ("move", "mem", "grip"):
        return 0.0, args
    default = {"mem": "0.3", "grip": "0.5"}.get(kind)
    if not args and default is None:
        raise SessionError(source, ln, "move needs a duration in s")
    dtext = args[0] if args and "=" not in args[0] else default
    if dtext is None:
        raise SessionError(source, ln, "move needs a duration in s before the joints")
    if args and "=" not in args[0]:
        args = args[1:]
    duration = _float(dtext, source, ln, f"{kind} duration")
    if not duration > 0:
        raise SessionError(source, ln, f"{kind} duration must be > 0 s, got {duration}")
    return duration, args


def _parse_targets(kind, args, source, ln, scale, *, first: bool) -> list[tuple[int, float]]:
    """A pose's or move's ``JOINT=ANGLE`` words: (joint index, angle in rad)."""
    targets: list[tuple[int, float]] = []
    for a in args:
        if "=" not in a:
            raise SessionError(source, ln, f"expected JOINT=ANGLE, got {a!r}")
        name, val = a.split("=", 1)
        if name not in JOINTS:
            raise SessionError(
                source, ln, f"joint must be one of {', '.join(JOINTS)}, got {name!r}"
            )
        targets.append((JOINTS.index(name), _float(val, source, ln, name) * scale))
    if kind == "pose" and len({j for j, _ in targets}) != 5 and first:
        raise SessionError(source, ln, "the first pose must give all five joints")
    if not targets:
        raise SessionError(source, ln, f"{kind} names no joint")
    return targets


def read_session(path: str | os.PathLike) -> Session:
    """Read and parse a session file."""
    path = Path(path)
    return parse_session(read_text(path, "session"), str(path))


class Operator:
    """Plays a :class:`Session` on a teach arm as simulated time passes.

    Parameters
    ----------
    session
        The parsed session.
    t0
        Simulated time (s) that session time 0 corresponds to; set by :meth:`start`.
    """

    def __init__(self, session: Session, t0: float = 0.0):
        self.session = session
        self.t0 = float(t0)
        self._motion = [e for e in session.events if e.kind in ("pose", "move")]
        self._motion_t = [e.time_s for e in self._motion]
        # pose at the start of every motion event (the end of the previous one)
        poses = []
        pose = [0.0] * 5
        for e in self._motion:
            start = list(pose)
            for j, v in e.targets_rad:
                pose[j] = v
            poses.append((start, list(pose)))
        self._poses = poses
        self._holds = [e for e in session.events if e.kind in ("mem", "grip")]
        self._esc_times = sorted(e.time_s for e in session.events if e.kind == "esc")
        self._esc_taken = 0

    def start(self, t0: float) -> None:
        """Make simulated time ``t0`` the session's time 0 (teaching starts)."""
        self.t0 = float(t0)
        self._esc_taken = 0

    def pose_at(self, t: float) -> list[float]:
        """Teach-arm pose (rad) at simulated time ``t``."""
        ts = t - self.t0
        i = bisect_right(self._motion_t, ts) - 1
        if i < 0:
            return list(self._poses[0][1])
        e = self._motion[i]
        start, end = self._poses[i]
        if e.kind == "pose" or ts >= e.time_s + e.duration_s:
            return list(end)
        s = (ts - e.time_s) / e.duration_s
        w = s * s * (3.0 - 2.0 * s)
        return [a + (b - a) * w for a, b in zip(start, end, strict=True)]

    def switches_at(self, t: float) -> tuple[bool, bool]:
        """``(grip, mem)`` pressed at simulated time ``t``."""
        ts = t - self.t0
        grip = mem = False
        for e in self._holds:
            if e.time_s <= ts < e.time_s + e.duration_s:
                if e.kind == "grip":
                    grip = True
                else:
                    mem = True
        return grip, mem

    def esc_pressed(self, t: float) -> bool:
        """Whether an ESC press is waiting at simulated time ``t`` (taken by reading it)."""
        ts = t - self.t0
        if self._esc_taken < len(self._esc_times) and self._esc_times[self._esc_taken] <= ts:
            self._esc_taken += 1
            return True
        return False

    def finished(self, t: float) -> bool:
        """Whether the whole session has been played at simulated time ``t``."""
        return t - self.t0 >= self.session.duration_s

    def apply(self, teach_arm, t: float) -> None:
        """Set ``teach_arm``'s pose and switches for simulated time ``t``."""
        teach_arm.set_pose(self.pose_at(t))
        grip, mem = self.switches_at(t)
        teach_arm.set_switches(grip=grip, mem=mem)


class _Attachment:
    """The operator as a lab process of a twin (see :func:`attach`).

    It acts at every switch and ESC instant of the session and, in between, every
    ``pose_period_s`` so that the teach arm follows the scripted pose.
    """

    def __init__(self, operator: Operator, twin, pose_period_s: float = 0.002):
        if not pose_period_s > 0.0:
            raise ValueError(f"pose_period_s must be > 0 s, got {pose_period_s}")
        self.operator = operator
        self.twin = twin
        self.pose_period_s = float(pose_period_s)
        self.playing = False
        self._edges: list[float] = []

    def _make_edges(self) -> None:
        op = self.operator
        times = [op.t0 + e.time_s for e in op.session.events]
        times += [op.t0 + e.time_s + e.duration_s for e in op.session.events if e.duration_s]
        times.append(op.t0 + op.session.duration_s)  # the final pose is applied too
        self._edges = sorted(set(times))

    # the lab-process protocol of twin.system.Twin
    def next_time(self, t: float) -> float:
        if not self.playing:
            return math.inf
        if self.operator.finished(t):
            return math.inf
        i = bisect_right(self._edges, t)
        edge = self._edges[i] if i < len(self._edges) else math.inf
        return min(edge, t + self.pose_period_s)

    def act(self, t: float) -> None:
        self.sync(t)

    def start(self) -> None:
        """Session time 0 is now: the operator starts playing."""
        self.operator.start(self.twin.time)
        self._make_edges()
        self.playing = True
        self.sync(self.twin.time)
        self.twin.remove_lab_process(self)
        self.twin.add_lab_process(self)

    def detach(self) -> None:
        """Stop playing and leave the twin."""
        self.playing = False
        self.twin.remove_lab_process(self)

    def sync(self, t: float | None = None) -> None:
        twin, op = self.twin, self.operator
        t = twin.time if t is None else t
        op.apply(twin.teach_arm, t)
        if op.esc_pressed(t):
            twin.press_esc()


def attach(operator: Operator, twin, pose_period_s: float = 0.002) -> _Attachment:
    """Let ``operator`` act on ``twin`` as its simulated time passes.

    The operator becomes a lab process of the twin (``Twin.add_lab_process``): the
    scheduler serves it at the session's switch and ESC instants and every
    ``pose_period_s`` in between, when it sets the teach arm's pose and switches. It plays
    once ``start()`` is called on the returned handle (LEARN's "READY TO BE TAUGHT"
    prompt); ``detach()`` takes it off the twin.
    """
    att = _Attachment(operator, twin, pose_period_s)
    operator.apply(twin.teach_arm, twin.time)  # the pose before teaching starts
    twin.add_lab_process(att)
    return att


class LabAssistant:
    """The person in the lab who answers the programs' PAUSE prompts on the twin.

    Handles ALIGN's and GO's prompts (wrist to the reference lines, ALIGN switch, power)
    and LEARN's "READY TO BE TAUGHT" (starts the attached operator). Pass
    :meth:`on_pause` as a :class:`controllers.trajectory.programs.Console`'s ``on_pause``.
    """

    def __init__(
        self,
        twin,
        attachment: _Attachment | None = None,
        reference_codes: tuple[int, int] | None = None,
    ):
        self.twin = twin
        self.attachment = attachment
        self.reference_codes = (
            twin.arm.wrist_reference_codes() if reference_codes is None else reference_codes
        )
        self.actions: list[tuple[float, str]] = []

    def _act(self, what: str) -> None:
        self.actions.append((self.twin.time, what))

    def wrist_to_reference(self) -> None:
        """Turn the wrist by hand to its reference lines (the model's ``wrist_reference``)."""
        p, r = self.twin.wrist_angles_of(*self.reference_codes)
        self.twin.arm.set_joint_angles({"pitch": p, "roll": r})
        self._act("wrist to reference")

    def on_pause(self, text: str) -> None:
        """Do what the prompt ``text`` asks."""
        t = text.upper()
        twin = self.twin
        if "RESET THE WRIST" in t:
            twin.power_off()
            self.wrist_to_reference()
            twin.set_align_switch(True)
            twin.power_on()
            self._act("power cycled with ALIGN on")
        elif "REFERENCE POSITIONS" in t:
            self.wrist_to_reference()
        elif "ALIGN SWITCH TO ON" in t:
            twin.set_align_switch(True)
            self._act("ALIGN switch on")
        elif "POWER SUPPLY" in t:
            if not twin.unit.powered:
                twin.power_on()
            self._act("power on")
        elif "BACK TO OP" in t:
            twin.set_align_switch(False)
            self._act("ALIGN switch to OPERATE")
        elif "READY TO BE TAUGHT" in t and self.attachment is not None:
            self.attachment.start()
            self._act("teaching starts")

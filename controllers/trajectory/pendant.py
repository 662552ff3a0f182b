"""The keyboard as the teach arm: keys jog its joints and press MEM, GRIP and ESC (§2.4, §7.2b).

In the thesis the operator carries the teach arm through the task while LEARN makes
the manipulator follow it, pressing MEM to record a set and GRIP to open or close the
gripper (§7.2b). Here a keyboard stands in for the teach arm: :class:`KeyboardTeachArm`
is a lab process of the twin (``Twin.add_lab_process``) that turns key presses into the
teach arm's pose and switch levels, which LEARN (:func:`controllers.trajectory.programs.learn`)
reads through the host door as it would read the real pots and micro-switches. It
knows nothing about terminals (:mod:`tasrobot.pendant_tui` draws the screen).

Keys (one press = one jog; a held key repeats):

- ``q``/``a`` body, ``w``/``s`` shoulder, ``e``/``d`` elbow, ``r``/``f`` pitch,
  ``t``/``g`` roll, + / -;
- ``c``: joint or Cartesian jogging; in Cartesian jogging ``q``/``a``, ``w``/``s``,
  ``e``/``d`` move the gripper centre along x, y, z, + / - (the world frame: z up, x
  from the body axis towards the arm at body 0), the wrist keys still jog the wrist
  (:mod:`controllers.trajectory.cartesian_jog`: one sample of resolved rate per update,
  stopped with a notice at a joint limit, near a singular pose or out of reach);
- ``1``-``4`` jog speed 2, 5, 10, 20 °/s, or 5, 10, 20, 40 mm/s in Cartesian jogging
  (a press moves for 0.25 s at it);
- ``m`` or space: MEM; ``o``: GRIP (opens a closed gripper while held, closes an open
  one); ESC (through :meth:`KeyboardTeachArm.esc`): LEARN ends.

Decisions (with their evidence in docs/decisions.md#pendant-keyboard-teach-arm and
#pendant-switch-holds):

1. A jog press moves the joint ``speed × 0.25 s`` at ``speed``; a press while the joint
   is still moving adds to its target but never more than one jog ahead of where it is,
   so a held key (the terminal's auto-repeat) moves the joint steadily and it stops
   within one jog of the key's release. Targets stop at the joint ranges (§2.1a for the
   DC joints, the wrist from its code-0 angle up).
2. MEM is held until LEARN has recorded the set (at most 2 s), so a set is not lost
   to a moment when LEARN is busy (BEEP, the gripper); LEARN records one set per press
   (§7.2b), however long it is held. A press that LEARN first sees while it still
   counts the previous one as held (MEM pressed during the 45-set warning's BEEP) is
   released for 30 ms after 0.5 s and pressed again. A MEM or GRIP press while the last
   one is not yet taken is refused with a hint.
3. GRIP with the gripper closed is held for 0.25 s per press (a held key keeps it held:
   the jaws open for as long as the operator holds it, §7.2b), counted from when the
   jaws start to open; GRIP with the gripper open is held until LEARN has closed it
   and recorded the set. Whether the gripper is open is what LEARN last recorded
   (each GRIP set toggles it), not a guess from the pot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from controllers.trajectory.cartesian_jog import CartesianJog
from controllers.trajectory.programs import wrist_codes
from thesis import JOINTS
from twin.labmaster import CODES_PER_VOLT

__all__ = [
    "JOINTS",
    "JOG_KEYS",
    "MODE_KEYS",
    "SPEEDS_DEG_S",
    "SPEEDS_MM_S",
    "JOG_S",
    "KeyboardTeachArm",
    "PendantState",
]

#: key -> (joint index, direction)
JOG_KEYS = {
    "q": (0, 1), "a": (0, -1),
    "w": (1, 1), "s": (1, -1),
    "e": (2, 1), "d": (2, -1),
    "r": (3, 1), "f": (3, -1),
    "t": (4, 1), "g": (4, -1),
}  # fmt: skip
SPEED_KEYS = {"1": 0, "2": 1, "3": 2, "4": 3}
SPEEDS_DEG_S = (2.0, 5.0, 10.0, 20.0)
#: The same keys' speeds in Cartesian jogging (mm/s).
SPEEDS_MM_S = (5.0, 10.0, 20.0, 40.0)
#: Switches between joint and Cartesian jogging.
MODE_KEYS = ("c",)
#: Time one jog press moves a joint at the chosen speed (s).
JOG_S = 0.25
MEM_KEYS = ("m", " ")
GRIP_KEYS = ("o",)
GRIP_OPEN_HOLD_S = 0.25
#: Longest a switch is held waiting for LEARN to see it (s).
HOLD_LIMIT_S = 2.0
#: MEM not taken after this long is released for MEM_GAP_S and pressed again (s).
MEM_RETRY_S, MEM_GAP_S = 0.5, 0.03


@dataclass(frozen=True)
class PendantState:
    """What the pendant screen shows (angles in degrees, codes as LEARN reads them)."""

    time_s: float
    teaching: bool
    angles_deg: tuple[float, ...]
    codes: tuple[int, ...]  # body, shoulder, elbow pot codes; pitch, roll step codes
    arm_deg: tuple[float, ...]  # the manipulator's own joints, following
    speed_deg_s: float
    mem: bool
    grip: bool
    gripper_open: bool
    gripper_code: int
    n_sets: int
    cartesian: bool = False  # Cartesian jogging (else joint jogging)
    speed_mm_s: float = 0.0  # the Cartesian jog speed
    gripper_mm: tuple[float, ...] = ()  # the teach arm's gripper centre, x, y, z
    arm_gripper_mm: tuple[float, ...] = ()  # the manipulator's, from its joint angles
    notice: str = ""  # why the last Cartesian jog stopped


class KeyboardTeachArm:
    """Key presses to the twin's teach arm (a lab process; see the module docstring).

    Parameters
    ----------
    twin
        The twin whose ``teach_arm`` is driven.
    speed_index
        Initial jog speed, an index into :data:`SPEEDS_DEG_S`.
    period_s
        Simulated time between updates of the pose (s).
    poll
        Called with the simulated time at every update, before the pose moves (the
        terminal reads its keys there and calls :meth:`press`).
    """

    def __init__(self, twin, *, speed_index: int = 1, period_s: float = 0.01, poll=None):
        if not 0 <= speed_index < len(SPEEDS_DEG_S):
            raise ValueError(f"speed_index must be 0..{len(SPEEDS_DEG_S) - 1}")
        self.twin = twin
        self.speed_index = int(speed_index)
        self.period_s = float(period_s)
        self.poll = poll
        arm = twin.teach_arm
        self.pose = list(arm.pose_rad)
        self.target = list(arm.pose_rad)
        self.ranges = [tuple(r) for r in arm.ranges_rad]
        self.ranges += [twin.arm.joint_range("pitch"), twin.arm.joint_range("roll")]
        self.teaching = False
        self.n_sets = 0
        self.gripper_open = False
        self._mem_until = -math.inf
        self._mem_waits_for: int | None = None
        self._mem_down_at = -math.inf
        self._grip_until = -math.inf
        self._grip_closing_for: int | None = None
        self._grip_pending = False  # GRIP held, the jaws not yet moving
        self._opening = False  # an opening GRIP not yet recorded by LEARN
        self._last_t = twin.time
        self.esc_presses = 0
        self.cartesian = False
        self.notice = ""
        self._cartesian_jog: CartesianJog | None = None  # built at first use

    # ----------------------------------------------------------------- keys
    @property
    def speed_deg_s(self) -> float:
        """The jog speed (°/s)."""
        return SPEEDS_DEG_S[self.speed_index]

    @property
    def speed_mm_s(self) -> float:
        """The Cartesian jog speed (mm/s)."""
        return SPEEDS_MM_S[self.speed_index]

    @property
    def cartesian_jog(self) -> CartesianJog:
        """The Cartesian jog of the DC joints (its arm model compiled at first use)."""
        if self._cartesian_jog is None:
            self._cartesian_jog = CartesianJog(self.ranges[:3])
        return self._cartesian_jog

    def press(self, key: str) -> str | None:
        """A key pressed now; returns a hint when the key does nothing (else ``None``)."""
        t = self.twin.time
        if key in SPEED_KEYS:
            self.speed_index = SPEED_KEYS[key]
            return None
        if key in MODE_KEYS:
            return self._switch_mode()
        if key in JOG_KEYS or key in MEM_KEYS or key in GRIP_KEYS:
            if not self.teaching:
                return "wait: the arm is still moving to the teach arm (SELFADJ)"
            if key in JOG_KEYS:
                joint, direction = JOG_KEYS[key]
                if self.cartesian and joint < 3:
                    self.notice = ""
                    step = self.speed_mm_s * JOG_S / 1000.0
                    self.cartesian_jog.push(self.pose, joint, direction, step)
                else:
                    self._jog(joint, direction)
                return None
            return self._mem(t) if key in MEM_KEYS else self._grip(t)
        shown = repr(key) if key.isprintable() and len(key) == 1 else "that key"
        return (
            f"{shown} does nothing: q/a w/s e/d r/f t/g jog, c mode, 1-4 speed, m MEM, "
            "o GRIP, ESC ends"
        )

    def _switch_mode(self) -> str:
        """Joint jogging to Cartesian or back; a jog under way ends where it is."""
        self.cartesian = not self.cartesian
        self.target = list(self.pose)
        self.cartesian_jog.stop()
        self.notice = ""
        if self.cartesian:
            return "Cartesian jogging: q/a x, w/s y, e/d z (the gripper centre), c back"
        return "joint jogging: q/a body, w/s shoulder, e/d elbow, c back to Cartesian"

    def esc(self) -> None:
        """ESC on the host keyboard."""
        self.esc_presses += 1
        self.twin.press_esc()

    def _jog(self, joint: int, direction: int) -> None:
        step = math.radians(self.speed_deg_s * JOG_S)
        here = self.pose[joint]
        want = self.target[joint] + direction * step
        want = min(max(want, here - step), here + step)
        lo, hi = self.ranges[joint]
        self.target[joint] = min(max(want, lo), hi)

    def _busy(self, t: float) -> bool:
        return t < self._mem_until or t < self._grip_until or self._opening

    def _mem(self, t: float) -> str | None:
        if self._busy(t):
            return "wait: LEARN has not taken the last switch yet"
        self._mem_until = t + HOLD_LIMIT_S
        self._mem_down_at = t
        self._mem_waits_for = self.n_sets + 1
        return None

    def _grip(self, t: float) -> str | None:
        if self.gripper_open:
            if self._busy(t):
                return "wait: LEARN has not taken the last switch yet"
            self._grip_until = t + HOLD_LIMIT_S
            self._grip_closing_for = self.n_sets + 1
            return None
        if self._opening and not self._grip_pending and t < self._grip_until:
            self._grip_until = max(self._grip_until, t + GRIP_OPEN_HOLD_S)  # held: wider
            return None
        if self._busy(t):
            return "wait: LEARN has not taken the last switch yet"
        self._grip_pending = True  # the hold is counted from when the jaws start to open
        self._opening = True
        self._grip_until = t + HOLD_LIMIT_S
        return None

    # ----------------------------------------------------------------- LEARN's side
    def start(self) -> None:
        """LEARN is ready to be taught (its PAUSE prompt): the keys now act."""
        self.teaching = True

    def sets_recorded(self, n: int) -> None:
        """LEARN has recorded ``n`` sets (its progress callback)."""
        if n <= self.n_sets:
            return
        self.n_sets = n
        if self._mem_waits_for is not None and n >= self._mem_waits_for:
            self._mem_until = -math.inf
            self._mem_waits_for = None
        if self._grip_closing_for is not None and n >= self._grip_closing_for:
            self._grip_until = -math.inf
            self._grip_closing_for = None
            self.gripper_open = False
        elif self._opening:
            self._opening = self._grip_pending = False
            self._grip_until = -math.inf
            self.gripper_open = True

    # ----------------------------------------------------------------- lab process
    def attach(self) -> KeyboardTeachArm:
        """Start serving the twin (``Twin.add_lab_process``)."""
        self.twin.add_lab_process(self)
        return self

    def detach(self) -> None:
        """Stop serving the twin."""
        self.twin.remove_lab_process(self)

    def next_time(self, t: float) -> float:
        return t + self.period_s

    def act(self, t: float) -> None:
        if self.poll is not None:
            self.poll(t)
        dt = max(0.0, t - self._last_t)
        self._last_t = t
        self._move(dt)
        self._switches(t)

    def _move(self, dt: float) -> None:
        step = math.radians(self.speed_deg_s) * dt
        for j in range(5):
            gap = self.target[j] - self.pose[j]
            self.pose[j] += max(-step, min(step, gap))
        if self.cartesian and self.cartesian_jog.moving:
            done = self.cartesian_jog.move(self.pose, dt, self.speed_mm_s / 1000.0)
            self.pose[:3] = [float(a) for a in done.angles]
            self.target[:3] = list(self.pose[:3])
            if done.stopped is not None:
                self.notice = done.stopped
        self.twin.teach_arm.set_pose(self.pose)

    def _switches(self, t: float) -> None:
        if self._grip_pending:
            if self.twin.arm.gripper_pot_voltage() > 0.5 / CODES_PER_VOLT:
                self._grip_pending = False  # the jaws are opening: hold from now on
                self._grip_until = t + GRIP_OPEN_HOLD_S
            elif t >= self._grip_until:  # LEARN never took it
                self._grip_pending = self._opening = False
        grip = t < self._grip_until
        mem = t < self._mem_until
        if mem and t - self._mem_down_at >= MEM_RETRY_S:
            # LEARN was busy when MEM went down and took it for the last press still
            # held: let go for a moment and press again
            mem = t - self._mem_down_at < MEM_RETRY_S + MEM_GAP_S
            if not mem and t - self._mem_down_at >= MEM_RETRY_S + 2 * MEM_GAP_S:
                self._mem_down_at = t
                mem = True
        self.twin.teach_arm.set_switches(grip=grip, mem=mem)

    # ----------------------------------------------------------------- display
    def state(self) -> PendantState:
        """The pendant's readings now."""
        arm = self.twin.teach_arm
        volts = [arm.pot_voltage(i) for i in range(5)]
        codes = [int(round(v * CODES_PER_VOLT)) for v in volts]
        pitch, roll = wrist_codes(codes[3], codes[4])
        jog = self.cartesian_jog
        arm_pose = list(self.twin.arm.joint_angles())
        return PendantState(
            time_s=self.twin.time,
            teaching=self.teaching,
            angles_deg=tuple(math.degrees(a) for a in arm.pose_rad),
            codes=(codes[0], codes[1], codes[2], pitch, roll),
            arm_deg=tuple(math.degrees(a) for a in self.twin.arm.joint_angles()),
            speed_deg_s=self.speed_deg_s,
            mem=arm.mem,
            grip=arm.grip,
            gripper_open=self.gripper_open,
            gripper_code=int(round(self.twin.arm.gripper_pot_voltage() * CODES_PER_VOLT)),
            n_sets=self.n_sets,
            cartesian=self.cartesian,
            speed_mm_s=self.speed_mm_s,
            gripper_mm=tuple(1000.0 * float(x) for x in jog.position(arm.pose_rad)),
            arm_gripper_mm=tuple(1000.0 * float(x) for x in jog.position(arm_pose)),
            notice=self.notice,
        )

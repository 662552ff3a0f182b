"""The host's only door to the arm: the thesis's I/O routines (thesis §7.1, App. B, App. D).

:class:`Host` is what host software (identification experiments, host programs, step
tests) calls. Each method does what its routine did on the IBM PC - the assembly
routines STPORT, DIGOUT, POSITN, WRIST, ARMOUT, BEEP (App. B) as 8255 byte writes, the
Lab-pac calls INIT, ADIN, ADSWST, DASWST, ADSWAB, DAOUT, STTIMEB, INTRON, INTROFF,
DISTAT, TIMST, TIMRD, TIMRR (App. D, the LEARN/GO listings), and the keyboard's ESC -
and then advances simulated time by a modelled host cost (:class:`HostCosts`), so the
command rate matters as it did on the 8088/8087.

Routines and their words (listings):

* ``stport``: ``OUT 071FH, 090H`` (port A input, ports B and C output).
* ``digout(cmd, latch)``: the word ``(cmd & 0x0FFF) | latch << 12`` written with G1 low,
  with G1 high, with G1 low (§3.3a); CMD is masked to 12 bits exactly as ``OR AX,0F000H``
  / ``AND AX,DX`` do, so two's complement codes -2048..-1 are accepted.
* ``positn([b, s, e])``: latches 0, 2, 4. ``wrist([pitch, roll])``: latches 3, 1.
  ``armout([b, s, e, p, r])``: 0, 2, 4, 3, 1.
* ``beep(delay)``: the speaker sounds for ``delay`` × 0.1 s (§7.1d) and the host waits.

Costs (decision): §6.5 gives the time for computing one three-joint command set on the
8088/8087 (``thesis.SECTION_6_5_COMMAND_SET_S``); the default charges that to a POSITN
call (a third per latch write, so DIGOUT one third, WRIST two, ARMOUT five), 50 µs to a
conversion or a port read, 20 µs to a mode or timer call. All are settable.

Bad input raises ``ValueError`` naming the argument and its allowed range: a command
outside -2048..4095 (12 bits, signed or raw), a latch outside 0..7, an ADC channel that
does not exist (0..15 on the installed board), a wait that is not a number of seconds
>= 0. Latches 6 and 7 decode to Y6/Y7, which clock no register: they load nothing, as
on the board.

Hazards (twin-side, the twin says what the real arm would only show by moving): a
command the hardware accepts but that would hurt the arm is carried out as the board
would, and recorded in :attr:`Host.hazards` (one :class:`Hazard` per kind and joint, with
a count) and as a :class:`HazardWarning`:

* ``positn_wrap`` - a DC joint code 2048..4095: the 12-bit register keeps the bits, so
  the DAC reads it as code - 4096 (2048 becomes -2048, a full-range jump of the joint);
* ``wrist_stall`` - a pitch or roll target past the joint's stop (codes beyond the
  range the model's joint allows, 0..242 / 0..450): the real steppers would stall
  against the stop and lose steps, so the wrist register and the joint disagree from
  then on (as the twin shows for string damage, the damage is reported, not hidden).
"""

from __future__ import annotations

import math
import numbers
import warnings
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from operator import attrgetter

import thesis
from records import Record
from thesis import DC_JOINTS
from twin import compiled, host_loop
from twin.interface_board import (
    LATCH_BODY,
    LATCH_ELBOW,
    LATCH_PITCH,
    LATCH_ROLL,
    LATCH_SHOULDER,
    PPI_COMMAND,
    PPI_PORT_A,
    STPORT_MODE_WORD,
)
from twin.labmaster import check_code

__all__ = [
    "HostCosts",
    "Host",
    "Hazard",
    "HazardWarning",
    "POSITN_LATCHES",
    "WRIST_LATCHES",
    "ARMOUT_LATCHES",
]

POSITN_LATCHES = (LATCH_BODY, LATCH_SHOULDER, LATCH_ELBOW)
WRIST_LATCHES = (LATCH_PITCH, LATCH_ROLL)
ARMOUT_LATCHES = POSITN_LATCHES + WRIST_LATCHES
_POSITN_SHIFTS = tuple(n << 12 for n in POSITN_LATCHES)
_WRIST_SHIFTS = tuple(n << 12 for n in WRIST_LATCHES)
_ARMOUT_SHIFTS = tuple(n << 12 for n in ARMOUT_LATCHES)
#: The routines the compiled host loops call (a host replacing one takes the Python loops).
_LOOP_ROUTINES = frozenset({"timrr", "positn", "esc", "adin"})
INIT_MODE_WORD = 0x92  # Lab-pac INIT: ports A and B input, port C output (decision)


class HazardWarning(UserWarning):
    """A command the arm would suffer from (see :class:`Hazard`)."""


@dataclass
class Hazard(Record):
    """A hazardous command the host sent: what, to which joint, first when, how often."""

    kind: str  # "positn_wrap" or "wrist_stall"
    joint: str
    first_t_s: float
    first_code: int
    message: str
    count: int = 1


@dataclass
class HostCosts:
    """Modelled host computing time per call (s)."""

    latch_write_s: float = thesis.SECTION_6_5_COMMAND_SET_S / 3.0
    adc_s: float = 50e-6
    port_read_s: float = 50e-6
    dac_s: float = 50e-6
    call_s: float = 20e-6

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if not (value >= 0.0 and math.isfinite(value)):
                raise ValueError(f"{name} must be a finite number >= 0 s, got {value}")

    @property
    def positn_s(self) -> float:
        """Cost of one POSITN (three latch writes)."""
        return 3 * self.latch_write_s


def _check_int(name: str, value, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not hasattr(value, "__index__"):
        raise ValueError(f"{name} must be an integer in {lo}..{hi}, got {value!r}")
    value = int(value)
    if not lo <= value <= hi:
        raise ValueError(f"{name} must be in {lo}..{hi}, got {value}")
    return value


class Host:
    """The IBM PC's routines, bound to a :class:`twin.system.Twin`.

    Parameters
    ----------
    twin
        The twin whose Lab Master this host drives.
    costs
        Modelled computing times; defaults to :class:`HostCosts`.
    """

    def __init__(self, twin, costs: HostCosts | None = None):
        self._twin = twin
        self.costs = costs if costs is not None else HostCosts()
        self._ppi = twin.labmaster.ppi
        self._lab = twin.labmaster
        self.hazards: list[Hazard] = []
        self._wrist_max: tuple[int, int] | None = None
        self._door = None

    def compiled_loops(self):
        """The compiled host loops over this door (:mod:`twin.host_loop`), or None.

        None when ``TASROBOT_GO=python`` selects the Python loops, or when a routine the
        loops call has been replaced on this host (a subclass's, or one set on the
        instance): the Python loops then call it.

        Returns
        -------
        twin._host_loop.Door or None
            ``stream``, ``close_poll``, ``open_poll`` (see :func:`twin.host_loop.build_door`).

        Raises
        ------
        twin.host_loop.HostLoopBuildError
            The compiled module is missing or stale.
        """
        reference = compiled.environment_selects(host_loop.REFERENCE_ENV, "python")
        if reference or type(self) is not Host:
            return None
        if not _LOOP_ROUTINES.isdisjoint(vars(self)):
            return None
        if self._door is None:
            self._door = host_loop.build_door(self)
        return self._door

    # Simulated time (s): the twin's host clock, read directly (GO and the gripper's
    # loops poll it; a C getter, no Python frame per read).
    now = property(attrgetter("_twin._t"), doc="Simulated time (s), the twin's host clock.")

    def wait(self, seconds: float) -> None:
        """Let simulated time pass (the host busy-waits or computes).

        Parameters
        ----------
        seconds
            Time to pass (s), finite and >= 0.
        """
        # a float in range takes no type checks: the step tests' polls wait this way
        if type(seconds) is not float or not 0.0 <= seconds < math.inf:
            if (
                isinstance(seconds, bool)
                or not isinstance(seconds, numbers.Real)
                or not (math.isfinite(seconds) and seconds >= 0)
            ):
                raise ValueError(f"seconds must be a finite number >= 0, got {seconds!r}")
        self._twin.advance(seconds)

    # --- hazards ----------------------------------------------------------------------
    def _hazard(self, kind: str, joint: str, code: int, message: str) -> None:
        for h in self.hazards:
            if h.kind == kind and h.joint == joint:
                h.count += 1
                return
        self.hazards.append(Hazard(kind, joint, self.now, int(code), message))
        warnings.warn(message, HazardWarning, stacklevel=5)

    def _wrist_limits(self) -> tuple[int, int]:
        if self._wrist_max is None:
            arm = self._twin.arm
            hi = (arm.joint_range("pitch")[1], arm.joint_range("roll")[1])
            self._wrist_max = tuple(int(c) for c in self._twin.wrist_codes_of(*hi))
        return self._wrist_max

    def _check_hazards(self, cmds: Sequence[int], latches: tuple[int, ...]) -> None:
        for c, latch in zip(cmds, latches, strict=True):
            if latch in POSITN_LATCHES and c > 2047:
                name = DC_JOINTS[POSITN_LATCHES.index(latch)]
                message = (
                    f"{name} code {c} is past 2047: the 12-bit register reads it as "
                    f"{c - 4096}, a jump of the joint to the other end of its range"
                )
                self._hazard("positn_wrap", name, c, message)
            elif latch in WRIST_LATCHES:
                k = WRIST_LATCHES.index(latch)
                top = self._wrist_limits()[k]
                name = ("pitch", "roll")[k]
                code = c - 4096 if c > 2047 else c
                if not 0 <= code <= top:
                    message = (
                        f"{name} target {code} is past the stop (0..{top}): the stepper would "
                        "stall against it and lose steps; the wrist register no longer "
                        "matches the joint"
                    )
                    self._hazard("wrist_stall", name, code, message)

    # --- App. B assembly routines -----------------------------------------------------
    def init(self) -> None:
        """Lab-pac INIT: the 8255 as 16 inputs (ports A, B) and 8 outputs (port C)."""
        self._ppi.write(PPI_COMMAND, INIT_MODE_WORD)
        self._twin.advance(self.costs.call_s)

    def stport(self) -> None:
        """STPORT: 8255 mode word 0x90 (port A input, ports B and C output)."""
        self._ppi.write(PPI_COMMAND, STPORT_MODE_WORD)
        self._twin.advance(self.costs.call_s)

    def _latch(self, cmd: int, latch: int) -> None:
        word = (cmd & 0x0FFF) | (latch << 12)
        self._ppi.load_latches((word & 0x7FFF,))

    def digout(self, cmd: int, latch: int) -> None:
        """DIGOUT(CMD, LATCH): one 12-bit command to one register (§7.1b).

        Parameters
        ----------
        cmd
            Command code, -2048..4095 (masked to 12 bits).
        latch
            Register 0..7 (6 and 7 load nothing).
        """
        cmd = check_code("cmd", cmd)
        latch = _check_int("latch", latch, 0, 7)
        self._latch(cmd, latch)
        self._twin.advance(self.costs.latch_write_s)

    def _out_array(self, name: str, cmds: Sequence[int], shifts: tuple[int, ...]) -> None:
        """Write ``cmds`` to the latches ``shifts`` (latch << 12), three words each."""
        if len(cmds) != len(shifts):
            raise ValueError(f"{name} must hold {len(shifts)} codes, got {len(cmds)}")
        words = []
        for i, c in enumerate(cmds):  # every code checked before any is written
            if type(c) is not int or not -2048 <= c <= 4095:
                c = check_code(f"{name}[{i}]", c)
            words.append((c & 0xFFF) | shifts[i])
        if shifts is not _POSITN_SHIFTS or max(cmds) > 2047:  # POSITN's hot path: one max
            self._check_hazards([int(c) for c in cmds], tuple(s >> 12 for s in shifts))
        self._ppi.load_latches(words)
        self._twin.advance(len(shifts) * self.costs.latch_write_s)

    def positn(self, cmdp: Sequence[int]) -> None:
        """POSITN(CMDP): body, shoulder, elbow codes to latches 0, 2, 4.

        GO sends one every few hundred microseconds (§6.5): three in-range ``int`` codes
        (-2048..2047, no hazard to check) go straight to the board's three DAC latches,
        anything else through the general path of WRIST and ARMOUT.

        Parameters
        ----------
        cmdp
            Three codes, -2048..4095 (10 V per 2048 codes at the joint DACs).
        """
        if len(cmdp) == 3:
            b, s, e = cmdp
            ints = type(b) is int and type(s) is int and type(e) is int
            # -2048 <= code <= 2047 for all three: code + 2048 has no bit outside 0..4095
            if ints and not (b + 2048 | s + 2048 | e + 2048) & -4096:
                self._ppi.load_joint_dacs(b & 0xFFF, s & 0xFFF, e & 0xFFF)
                self._twin.advance(3 * self.costs.latch_write_s)
                return
        self._out_array("cmdp", cmdp, _POSITN_SHIFTS)

    def wrist(self, cmdp: Sequence[int]) -> None:
        """WRIST(CMDP): pitch, roll codes to latches 3, 1.

        Parameters
        ----------
        cmdp
            Two wrist codes (steps of the step angle above each joint's lower stop).
        """
        self._out_array("cmdp", cmdp, _WRIST_SHIFTS)

    def armout(self, cmdp: Sequence[int]) -> None:
        """ARMOUT(CMDP): body, shoulder, elbow, pitch, roll to latches 0, 2, 4, 3, 1.

        Parameters
        ----------
        cmdp
            Five codes, as :meth:`positn` and :meth:`wrist` take them.
        """
        self._out_array("cmdp", cmdp, _ARMOUT_SHIFTS)

    def beep(self, delay: int) -> None:
        """BEEP(DELAY): the speaker sounds; the host waits meanwhile.

        Parameters
        ----------
        delay
            Duration in tenths of a second, 1..32767.
        """
        delay = _check_int("delay", delay, 1, 32767)
        self._twin.beeps.append((self._twin.time, 0.1 * delay))
        self._twin.advance(0.1 * delay)

    def esc(self) -> bool:
        """ESC(PRESSED): True once for each ESC key press (the keyboard buffer is read).

        Returns
        -------
        bool
            Whether an ESC press was pending.
        """
        pressed = self._twin.esc_pending
        self._twin.esc_pending = False
        self._twin.advance(self.costs.port_read_s)
        return pressed

    # --- Lab-pac --------------------------------------------------------------------------
    def adin(self, channel: int) -> int:
        """ADIN(CHANNEL, VALUE): one conversion.

        Parameters
        ----------
        channel
            ADC channel 0..15 (0-4 teach arm, 5 gripper pot, 6-8 arm pots).

        Returns
        -------
        int
            Signed code -2048..2047 (±10 V, 204.8 codes per volt).
        """
        code = self._lab.adc(channel)
        self._twin.advance(self.costs.adc_s)
        return code

    def daout(self, channel: int, code: int) -> None:
        """DAOUT(CHANNEL, CODE): a Lab Master DAC.

        Parameters
        ----------
        channel, code
            As :meth:`twin.labmaster.LabMaster.daout`: DAC 0 or 1, a code -2048..4095
            (12 bits, the joint DACs' scale).
        """
        self._lab.daout(channel, code)
        self._twin.advance(self.costs.dac_s)

    def distat(self, bit: int | None = None, port: int = 0) -> int:
        """DISTAT(PORT, BIT, VALUE): port A's byte, or one bit of it.

        Port A bits: 0 GRIP switch, 1 MEM switch, 7 the controller's +5 V rail.

        Parameters
        ----------
        bit
            Bit 0..7, or None for the whole byte.
        port
            Must be 0 (port A, the only input port).

        Returns
        -------
        int
            The byte (0..255), or the bit (0 or 1).
        """
        if port != 0:
            raise ValueError(f"port must be 0 (8255 port A, the only input port), got {port}")
        byte = self._ppi.read(PPI_PORT_A)
        self._twin.advance(self.costs.port_read_s)
        if bit is None:
            return byte
        bit = _check_int("bit", bit, 0, 7)
        return (byte >> bit) & 1

    def sttimeb(self, clock_us: int) -> None:
        """STTIMEB(CLOCK): the interrupt clock's period.

        Parameters
        ----------
        clock_us
            Period (µs), 1,000..32,767.
        """
        self._lab.set_clock(clock_us, self._twin.time)
        self._twin.advance(self.costs.call_s)

    def intron(self) -> None:
        """INTRON: enable the Lab Master's timer interrupts."""
        self._lab.intron(self._twin.time)
        self._twin.advance(self.costs.call_s)

    def introff(self) -> None:
        """INTROFF: disable the timer interrupts (sweeps pause)."""
        self._lab.introff(self._twin.time)
        self._twin.advance(self.costs.call_s)

    def adswst(
        self, channels: Sequence[int], interval: int, n: int, wait: bool = True
    ) -> list[int] | None:
        """ADSWST(CHANNELS, INTVAL, BUFFER, N, MODE): an A/D sweep of ``n`` samples.

        One conversion every ``interval`` clocks, cycling through ``channels`` (a trailing
        999, the listings' end marker, is accepted). With ``wait`` (MODE 1) the call
        returns the filled buffer; otherwise it returns None at once and the sweep runs in
        the background (poll :meth:`adswab`, read :meth:`ad_buffer`). Waiting needs the
        interrupts enabled (:meth:`intron`), or it would never return.

        Parameters
        ----------
        channels
            ADC channels 0..15, converted in turn.
        interval
            Clocks between conversions, 1..32,767.
        n
            Samples to take.
        wait
            Return only when the buffer is full (MODE 1).

        Returns
        -------
        list of int or None
            The buffer's codes (-2048..2047) with ``wait``, else None.
        """
        lab = self._lab
        lab.start_ad_sweep(channels, interval, n, self._twin.time)
        self._twin.advance(self.costs.call_s)
        if not wait:
            return None
        if not lab.interrupts:
            raise ValueError("adswst(wait=True) needs interrupts enabled: call intron() first")
        while not lab.ad_sweep_done():
            self._twin.advance_through(lab.next_event_time())
        return list(lab.ad_sweep.buffer)

    def daswst(
        self, channel: int, interval: int, codes: Sequence[int], cyclic: bool = False
    ) -> None:
        """DASWST(CHANNEL, INTVAL, ARRAY, N, ...): a D/A sweep, one code every ``interval`` clocks.

        Parameters
        ----------
        channel, interval, codes, cyclic
            As :meth:`twin.labmaster.LabMaster.start_da_sweep` (codes -2048..4095).
        """
        self._lab.start_da_sweep(channel, interval, codes, self._twin.time, cyclic=cyclic)
        self._twin.advance(self.costs.call_s)

    def adswab(self, abort: int = 0) -> int:
        """ADSWAB(MODE, N): the A/D sweep's count, or abort it.

        Parameters
        ----------
        abort
            0: report the samples taken so far; 1: abort the sweep.

        Returns
        -------
        int
            Samples taken.
        """
        if type(abort) is not int or not 0 <= abort <= 1:  # a plain 0 or 1 is as checked
            abort = _check_int("abort", abort, 0, 1)
        if abort:
            self._lab.abort_ad_sweep()
        count = self._lab.ad_sweep_count()
        self._twin.advance(self.costs.call_s)
        return count

    def ad_buffer(self, start: int = 0, stop: int | None = None) -> list[int]:
        """The A/D sweep's buffer as filled so far (the Fortran array; no time passes).

        Parameters
        ----------
        start, stop
            The samples wanted, as a slice ``[start:stop]`` of the buffer (default all):
            a host polling the sweep reads its new samples without copying the rest.

        Returns
        -------
        list of int
            Codes, -2048..2047.
        """
        sweep = self._lab.ad_sweep
        return [] if sweep is None else sweep.buffer[start:stop]

    def timst(self, timer: int = 0) -> None:
        """TIMST(TIMER): reset and start a millisecond real-time clock.

        Parameters
        ----------
        timer
            Timer number.
        """
        self._lab.timst(timer, self._twin.time)
        self._twin.advance(self.costs.call_s)

    def timrd(self, timer: int = 0) -> int:
        """TIMRD(TIMER, MS): elapsed time as a 16-bit signed integer.

        Parameters
        ----------
        timer
            Timer number.

        Returns
        -------
        int
            Milliseconds, wrapped to -32768..32767.
        """
        value = self._lab.timrd(timer, self._twin.time)
        self._twin.advance(self.costs.call_s)
        return value

    def timrr(self, timer: int = 0) -> float:
        """TIMRR(TIMER, MS): elapsed time as a real (no 16-bit wrap).

        Parameters
        ----------
        timer
            As `timrd`.

        Returns
        -------
        float
            Milliseconds, unwrapped.
        """
        value = self._lab.timrr(timer, self._twin._t)
        self._twin.advance(self.costs.call_s)
        return value

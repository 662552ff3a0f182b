"""The digital control board: wrist position registers and control logic (thesis §3.2, §2.2b).

Blocks and ports
----------------
Inputs: the pitch and roll command registers (interface latches 3 and 1), the front-panel
ALIGN switch, the board power. Outputs: STEP and the direction levels DIRL/DIRR to the two
SAA1027 stepper drivers (delivered as one call ``on_step(dir_left, dir_right)`` per STEP
low-to-high edge, each direction +1 or -1), and the two 12-bit position registers
(``counters``).

Per wrist axis (index 0 pitch, 1 roll): a 12-bit up/down counter (3×74LS191, §3.2b) and a
12-bit magnitude comparator (3×74C85, §3.2a) of command against counter. Comparator
outputs: ``E0``/``E1`` equal; ``D0`` pitch counter above command (count down, pitch
anticlockwise), ``D1`` pitch counter below command (count up, pitch clockwise), ``D2``
roll counter above command (count down), ``D3`` roll counter below command (count up).

Control logic unit (§3.2d), gate equations exactly as printed:

* clock (3.2d(i)-1): a symmetric astable, ``f = 1/(1.386·R3·C)``, R3 = 22 kΩ, C = 1.5 µF
  (21.86 Hz, "about 22 Hz"); high for the first half of each period.
* pulse generator (3.2d(ii)-1..3): ``P0 = E0 + CLK``, ``P1 = ¬E0 + E1 + CLK``,
  ``STEP = E0·E1 + CLK``. The counters count on the low-to-high edge of their clock input
  (``P0``, ``P1``) and the SAA1027s step on STEP's low-to-high edge (§3.2c).
* direction generator (3.2d(iii)-1..4): ``DIRL = D0 + ¬D1·D2``, ``DIRR = D0 + D3·¬D1``,
  ``U0 = ¬D1``, ``U1 = ¬D3`` (74LS191 D/U: 0 counts up, 1 counts down).

Direction levels to shaft motion (Table 3.2d(iii)-2): a driver with DIR = 0 turns its
shaft in the +1 direction, DIR = 1 in -1; both shafts +1 is pitch "clockwise", the
direction the pitch counter counts up. With the equations, D3 (roll counter counts up)
gives DIRL = 0, DIRR = 1, i.e. shafts (+1, -1), so the twin's positive roll is the
direction of count-up. Table 3.2d(iii)-3's remarks call the D2 row "roll clockwise" while
its DIRL/DIRR values (1, 0) are "roll anticlockwise" in Table 3.2d(iii)-2; the levels and
the equations agree, the remark column is taken as swapped for the roll rows. Decided
(docs/thesis-errata.md#digital-truth-table): the second ``0 0 1 1`` row of Table
3.2d(iii)-3 is ``0 0 1 0`` (D1 alone, pitch clockwise), which is what the equations give;
``D0·D1`` and ``D2·D3`` cannot occur (a comparator cannot report both above and below).

Timing is event-driven and exact at the gate level. Nothing happens at a clock edge
while both axes are at their commands (every output is held high), so an idle board
costs nothing; otherwise each rising clock edge produces one step and one count, so N
pitch and M roll steps take N + M clock periods, pitch first. Command changes between
edges are evaluated with the clock level at that instant, so the printed equations'
hazards are reproduced: with the clock low, a command write that changes ``E0`` while
roll is moving raises ``P1`` (one roll count without a step), and a pitch command made
equal to a moving pitch counter raises ``P0`` and STEP. The thesis's programs write
wrist commands mainly while the wrist is at rest (GO, SELFADJ, ALIGN); the GO option to
re-align the wrist (§7.2d) fits registers that could drift. This is kept by default;
``hazards=False`` gives the idealised synchronous board (edges only from the clock) for
studies that want the wrist registers exact whatever the command timing.

ALIGN (§2.2b, §7.2a): with the front-panel switch at ALIGN the counters' parallel load is
asserted, so each counter follows its command register (load instead of command) and
nothing steps; switching back to OPERATE leaves counter = command. After a power cycle
the counters hold arbitrary values (seeded random generator), so the wrist is absolute
only after ALIGN.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable

__all__ = [
    "R3_OHM",
    "C_FARAD",
    "clock_frequency_hz",
    "pulse_generator",
    "direction_generator",
    "comparator",
    "DigitalBoard",
]

R3_OHM = 22e3
C_FARAD = 1.5e-6


def clock_frequency_hz(r3_ohm: float = R3_OHM, c_farad: float = C_FARAD) -> float:
    """Clock generator frequency, eq. 3.2d(i)-1.

    Parameters
    ----------
    r3_ohm, c_farad
        R3 (Ω) and C (F), both > 0.

    Returns
    -------
    float
        ``1/(1.386·R3·C)`` (Hz).
    """
    if not (r3_ohm > 0 and c_farad > 0):
        raise ValueError(f"r3_ohm and c_farad must be > 0, got {r3_ohm}, {c_farad}")
    return 1.0 / (1.386 * r3_ohm * c_farad)


def pulse_generator(e0: int, e1: int, clk: int) -> tuple[int, int, int]:
    """The pulse generator, eqs. 3.2d(ii)-1..3.

    Parameters
    ----------
    e0, e1
        Comparator equal outputs of pitch and roll (0 or 1).
    clk
        Clock level (0 or 1).

    Returns
    -------
    tuple of int
        ``(P0, P1, STEP)``.
    """
    p0 = e0 | clk
    p1 = (1 - e0) | e1 | clk
    step = (e0 & e1) | clk
    return p0, p1, step


def direction_generator(d0: int, d1: int, d2: int, d3: int) -> tuple[int, int, int, int]:
    """The direction generator, eqs. 3.2d(iii)-1..4.

    Parameters
    ----------
    d0, d1, d2, d3
        Comparator outputs (0 or 1).

    Returns
    -------
    tuple of int
        ``(DIRL, DIRR, U0, U1)``.
    """
    nd1 = 1 - d1
    dirl = d0 | (nd1 & d2)
    dirr = d0 | (d3 & nd1)
    return dirl, dirr, nd1, 1 - d3


def comparator(command: int, counter: int) -> tuple[int, int, int]:
    """A 12-bit magnitude comparator of command against counter.

    Parameters
    ----------
    command, counter
        12-bit codes.

    Returns
    -------
    tuple of int
        ``(equal, counter_above, counter_below)``, each 0 or 1.
    """
    return (
        int(command == counter),
        int(counter > command),
        int(counter < command),
    )


class DigitalBoard:
    """Wrist stepper control (§3.2), event-driven.

    Parameters
    ----------
    on_step
        Called ``on_step(dir_left, dir_right)`` at each STEP low-to-high edge.
    r3_ohm, c_farad
        Clock generator components.
    seed
        Seed of the generator for the counters' contents after power-up.
    hazards
        Evaluate command writes at the gate level (True, the printed equations' hazards
        included) or let only clock edges act (False).
    """

    def __init__(
        self,
        on_step: Callable[[int, int], None] | None = None,
        *,
        r3_ohm: float = R3_OHM,
        c_farad: float = C_FARAD,
        seed: int | None = 0,
        hazards: bool = True,
    ):
        self.on_step = on_step
        self.hazards = bool(hazards)
        self._rng = random.Random(seed)
        self.set_clock_components(r3_ohm, c_farad)
        self.powered = False
        self.align = False
        self.commands = [0, 0]
        self.counters = [0, 0]
        self.clock_origin_s = 0.0
        self.steps_taken = 0
        self.counts = [0, 0]
        self.spurious_counts = 0

    def set_clock_components(self, r3_ohm: float, c_farad: float) -> None:
        """Change R3 and C of the clock generator.

        Parameters
        ----------
        r3_ohm, c_farad
            R3 (Ω) and C (F), both > 0.
        """
        self.frequency_hz = clock_frequency_hz(r3_ohm, c_farad)
        self.period_s = 1.0 / self.frequency_hz
        self.r3_ohm, self.c_farad = r3_ohm, c_farad

    # --- signals -------------------------------------------------------------------
    def clock_level(self, t: float) -> int:
        """CLK: high in the first half of each period from the power-up.

        Parameters
        ----------
        t
            Time (s).

        Returns
        -------
        int
            0 or 1.
        """
        phase = (t - self.clock_origin_s) / self.period_s
        return 1 if phase - math.floor(phase) < 0.5 else 0

    def comparator_outputs(self) -> tuple[int, int, int, int, int, int]:
        """The two comparators' outputs.

        Returns
        -------
        tuple of int
            ``(E0, E1, D0, D1, D2, D3)``.
        """
        e0, d0, d1 = comparator(self.commands[0], self.counters[0])
        e1, d2, d3 = comparator(self.commands[1], self.counters[1])
        return e0, e1, d0, d1, d2, d3

    def outputs(self, clk: int) -> tuple[int, int, int]:
        """The pulse generator's outputs for the present comparator state.

        Parameters
        ----------
        clk
            As `pulse_generator`.

        Returns
        -------
        tuple of int
            As `pulse_generator`.
        """
        e0, e1, *_ = self.comparator_outputs()
        return pulse_generator(e0, e1, clk)

    @property
    def idle(self) -> bool:
        """Both axes at their commands (no edge can do anything)."""
        return self.commands[0] == self.counters[0] and self.commands[1] == self.counters[1]

    # --- events --------------------------------------------------------------------
    def next_event_time(self, t: float) -> float:
        """Time of the next rising clock edge strictly after ``t`` that can act.

        Parameters
        ----------
        t
            As `clock_level`.

        Returns
        -------
        float
            Time (s), ``math.inf`` while off, at ALIGN or idle.
        """
        if not self.powered or self.align or self.idle:
            return math.inf
        k = math.floor((t - self.clock_origin_s) / self.period_s + 1e-9) + 1
        return self.clock_origin_s + k * self.period_s

    def _fire(self, before: tuple[int, int, int], after: tuple[int, int, int]) -> None:
        """Apply the rising edges between two output states (before the counters move)."""
        e0, e1, d0, d1, d2, d3 = self.comparator_outputs()
        dirl, dirr, u0, u1 = direction_generator(d0, d1, d2, d3)
        if not before[2] and after[2]:
            self.steps_taken += 1
            if self.on_step is not None:
                self.on_step(1 - 2 * dirl, 1 - 2 * dirr)
        for axis, u in ((0, u0), (1, u1)):
            if not before[axis] and after[axis]:
                self.counters[axis] = (self.counters[axis] + (1 if u == 0 else -1)) & 0xFFF
                self.counts[axis] += 1

    def clock_edge(self, t: float) -> None:
        """Process the rising clock edge at ``t`` (from :meth:`next_event_time`).

        Parameters
        ----------
        t
            Time (s) of the edge.
        """
        if not self.powered or self.align:
            return
        before = self.outputs(0)
        self._fire(before, (1, 1, 1))

    def set_command(self, axis: int, code: int, t: float) -> None:
        """A command register loaded.

        Parameters
        ----------
        axis
            0 pitch, 1 roll.
        code
            12-bit code (bits above 11 are ignored).
        t
            Time (s) of the load.
        """
        if axis not in (0, 1):
            raise ValueError(f"axis must be 0 (pitch) or 1 (roll), got {axis}")
        code &= 0xFFF
        if not self.powered:
            return
        clk = self.clock_level(t)
        before = self.outputs(clk)
        self.commands[axis] = code
        if self.align:
            self.counters[axis] = code
            return
        if not self.hazards:
            return
        after = self.outputs(clk)
        counters_before = list(self.counters)
        # a hazard edge acts with the comparator state of the instant after the write
        self._fire(before, after)
        if self.counters != counters_before:
            self.spurious_counts += 1

    def set_align(self, on: bool) -> None:
        """The front-panel ALIGN switch.

        Parameters
        ----------
        on
            True = load (counters follow commands), False = operate.
        """
        self.align = bool(on)
        if self.align and self.powered:
            self.counters = list(self.commands)

    def power_on(self, t: float, commands: tuple[int, int] = (0, 0)) -> None:
        """Energise: the clock starts, counters arbitrary unless ALIGN is on.

        Parameters
        ----------
        t
            Time (s) of the power-up (the clock's origin).
        commands
            The command registers' contents (12-bit codes).
        """
        self.powered = True
        self.clock_origin_s = t
        self.commands = [commands[0] & 0xFFF, commands[1] & 0xFFF]
        if self.align:
            self.counters = list(self.commands)
        else:
            self.counters = [self._rng.randrange(4096), self._rng.randrange(4096)]

    def power_off(self) -> None:
        """De-energise: counters and commands lost, no steps."""
        self.powered = False
        self.commands = [0, 0]
        self.counters = [0, 0]

    def preset(self, counters: tuple[int, int]) -> None:
        """Set the counters directly (the twin's 'ALIGN already done' at construction).

        Parameters
        ----------
        counters
            (pitch, roll) 12-bit codes.
        """
        self.counters = [counters[0] & 0xFFF, counters[1] & 0xFFF]

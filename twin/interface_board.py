"""The interface circuit board and the Lab Master's 8255 PPI (thesis §3.3, §7.1a-b, App. B).

Blocks and ports
----------------
``PPI8255``
    The Lab Master's 8255 programmable parallel interface at 0x71C-0x71F (§3.3).
    Inputs: byte writes to the data ports and to the command register 0x71F; port A pins
    (a callable returning the byte on them). Output: the 16-bit word on the port B (bits
    0-7) and port C (bits 8-15) pins, delivered to a listener on every change.
``InterfaceBoard``
    The 74LS138 decoder and the six 12-bit 74LS174 registers (§3.3a) plus the three
    AD7541 joint DACs (§3.3b). Input: the 16-bit word. Outputs: register contents
    (``registers``), the three DAC voltages (``dac_voltage``), and a load listener called
    with ``(latch, code)`` each time a register is clocked.

Equations and behaviour
-----------------------
Output word: bits 0-11 data, bits 12-14 the decoder select (A = bit 12, B = bit 13,
C = bit 14), bit 15 the enable G1 (G2A, G2B held low; Table 3.3a-1). Decoder output
``Y_n`` is low exactly when G1 is high and the select equals ``n``. Each 74LS174 register
is clocked by the rising edge of its ``Y_n``, so it loads the data bits present at the
moment ``Y_n`` returns high: that happens when G1 falls (the third step of §3.3a) or when
the select changes while G1 is high (the transient §3.3a's sequence exists to avoid; the
board model reproduces it because it follows the gates, not the intent). A word written
with G1 low never loads anything. Outputs ``Y_6`` and ``Y_7`` drive no register (unused).

Register/latch assignment (Table 3.3a-2, decided by the listings:
docs/thesis-errata.md#wrist-latches): 0 body DAC, 1 wrist roll command, 2 shoulder DAC, 3 wrist
pitch
command, 4 elbow DAC, 5 gripper 2-bit drive. Evidence: ALIGN sends pitch's reference 100 to latch 3
and roll's 150 to latch 1, and WRIST sends its first element (pitch) with ``AND AX,03FFFH`` (latch
3) and its second (roll) with ``AND AX,01FFFH`` (latch 1); the host programs that ran the arm
are the better witness than Table 7.1b-1.

AD7541 DAC with the MSB inverted (eqs. 3.3b-3/4): ``F = (code XOR 0x800) / 4096`` and
``V = (1 - 2F)·Vref`` with ``Vref = -10 V``, so the 12-bit two's complement code ``c``
gives ``V = 10·c/2048`` (Table 3.3b-2: 0x7FF → +9.99512 V, 0x001 → +4.883 mV, 0x000 → 0,
0xC00 → -5 V, 0x800 → -10 V).

8255 (Intel data sheet behaviour used): a command byte with bit 7 set is a mode word
(mode 0 only is modelled; bit 4 port A input, bit 3 port C upper input, bit 1 port B
input, bit 0 port C lower input) and resets every output latch to 0; bit 7 clear is the
port C bit set/reset command. STPORT writes 0x90: A input, B and C outputs (§7.1a). A
16-bit ``OUT DX,AX`` to 0x71D is two byte cycles, low byte to port B then high byte to
port C, so the board sees the intermediate word (it matters only if G1 and the select
sit in the same byte as changing data, which they do not: both are in port C). Pins of a
port programmed as input are not driven; TTL inputs on the interface board then read
high (decision: floating LS-TTL inputs float high). After a hardware reset all ports
are inputs (data sheet).

Power: the interface board is part of the controller unit. Unpowered, it neither decodes
nor holds data; on power-up every 74LS174 register is cleared (decision: the thesis warns
only about the wrist counters being arbitrary after power-up, §2.2b, so the joint
registers must come up in a known state; the 74LS174 has a master reset, taken to be
tied to the power-on reset), giving 0 V references and a de-energised gripper.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

__all__ = [
    "PPI_BASE",
    "PPI_PORT_A",
    "PPI_PORT_B",
    "PPI_PORT_C",
    "PPI_COMMAND",
    "STPORT_MODE_WORD",
    "LATCH_BODY",
    "LATCH_ROLL",
    "LATCH_SHOULDER",
    "LATCH_PITCH",
    "LATCH_ELBOW",
    "LATCH_GRIPPER",
    "DAC_LATCHES",
    "N_REGISTERS",
    "PPI8255",
    "InterfaceBoard",
    "dac_code_to_volts",
    "to_twos_complement",
    "DAC_VOLTS",
]

PPI_BASE = 0x71C
PPI_PORT_A = 0x71C
PPI_PORT_B = 0x71D
PPI_PORT_C = 0x71E
PPI_COMMAND = 0x71F
STPORT_MODE_WORD = 0x90

LATCH_BODY = 0
LATCH_ROLL = 1
LATCH_SHOULDER = 2
LATCH_PITCH = 3
LATCH_ELBOW = 4
LATCH_GRIPPER = 5
N_REGISTERS = 6
DAC_LATCHES = (LATCH_BODY, LATCH_SHOULDER, LATCH_ELBOW)

DAC_VREF_V = -10.0


def to_twos_complement(code: int) -> int:
    """Signed value of a 12-bit word.

    Parameters
    ----------
    code
        The word (bits above 11 are ignored).

    Returns
    -------
    int
        -2048..2047.
    """
    code &= 0xFFF
    return code - 4096 if code & 0x800 else code


def dac_code_to_volts(code: int, vref: float = DAC_VREF_V) -> float:
    """AD7541 output for a 12-bit two's complement code with the MSB inverted (eq. 3.3b-3).

    Parameters
    ----------
    code
        12-bit code (bits above 11 are ignored).
    vref
        Reference voltage (V), -10 V on the board.

    Returns
    -------
    float
        Output (V), ``10·c/2048`` for signed code ``c`` at the board's reference.
    """
    f = ((code & 0xFFF) ^ 0x800) / 4096.0
    return (1.0 - 2.0 * f) * vref


#: The joint DACs' output (V) for every 12-bit code, as :func:`dac_code_to_volts` gives it.
DAC_VOLTS: tuple[float, ...] = tuple(dac_code_to_volts(c) for c in range(4096))
#: The joint (0 body, 1 shoulder, 2 elbow) whose DAC each latch feeds, -1 for none.
_DAC_JOINT = tuple(DAC_LATCHES.index(n) if n in DAC_LATCHES else -1 for n in range(8))


def _mode_bit(mask: int, doc: str) -> property:
    """A read-only direction flag of the 8255: set where the mode word has ``mask``."""
    return property(lambda self: bool(self.mode_word & mask), doc=doc)


class PPI8255:
    """The 8255 parallel port of the Lab Master (mode 0).

    Parameters
    ----------
    port_a_pins
        Callable returning the byte on port A's pins (the switches and the +5 V rail).
    on_output
        Called with the 16-bit word on the port B/C pins whenever it changes.
    """

    def __init__(
        self,
        port_a_pins: Callable[[], int],
        on_output: Callable[[int], None] | None = None,
    ):
        self._port_a_pins = port_a_pins
        self._on_output = on_output
        self._board = _board_behind(on_output)
        self.reset()

    def reset(self) -> None:
        """Hardware reset: every port an input, output latches cleared."""
        self._a = self._b = self._c = 0
        self._last_word: int | None = None
        self._set_mode(0x9B)
        self._emit()

    def _set_mode(self, mode_word: int) -> None:
        self.mode_word = mode_word
        floating = 0
        if mode_word & 0x02:
            floating |= 0x00FF
        if mode_word & 0x01:
            floating |= 0x0F00
        if mode_word & 0x08:
            floating |= 0xF000
        self._floating = floating
        self._driven = 0xFFFF & ~floating

    # direction of each port from the mode word
    port_a_input = _mode_bit(0x10, "Port A is an input.")
    port_b_input = _mode_bit(0x02, "Port B is an input.")
    port_c_upper_input = _mode_bit(0x08, "Port C's upper half is an input.")
    port_c_lower_input = _mode_bit(0x01, "Port C's lower half is an input.")

    def output_word(self) -> int:
        """The word on the port B (low byte) and port C (high byte) pins.

        Returns
        -------
        int
            16 bits; the pins of a port programmed as input read high.
        """
        return (((self._c << 8) | self._b) & self._driven) | self._floating

    def _emit(self) -> None:
        word = (((self._c << 8) | self._b) & self._driven) | self._floating
        if word != self._last_word:
            self._last_word = word
            if self._on_output is not None:
                self._on_output(word)

    def write(self, address: int, byte: int) -> None:
        """An ``OUT`` byte cycle.

        Parameters
        ----------
        address
            0x71C..0x71F (ports A, B, C, command register).
        byte
            0..255.
        """
        if not 0 <= byte <= 0xFF:
            raise ValueError(f"byte must be in 0..255, got {byte}")
        if address == PPI_COMMAND:
            if byte & 0x80:
                if byte & 0x64:
                    raise ValueError(
                        f"mode word 0x{byte:02X} selects mode 1 or 2; only mode 0 is modelled"
                    )
                self._a = self._b = self._c = 0
                self._set_mode(byte)
            else:
                bit = (byte >> 1) & 0x7
                if byte & 1:
                    self._c |= 1 << bit
                else:
                    self._c &= ~(1 << bit) & 0xFF
        elif address == PPI_PORT_A:
            self._a = byte
        elif address == PPI_PORT_B:
            self._b = byte
        elif address == PPI_PORT_C:
            self._c = byte
        else:
            raise ValueError(
                f"address must be one of 0x71C..0x71F (8255 on the Lab Master), got 0x{address:X}"
            )
        self._emit()

    def write_word(self, address: int, word: int) -> None:
        """A 16-bit ``OUT DX,AX``: low byte to ``address``, then high byte to ``address+1``.

        Parameters
        ----------
        address
            The low byte's port address (0x71C..0x71E).
        word
            0..0xFFFF.
        """
        if not 0 <= word <= 0xFFFF:
            raise ValueError(f"word must be in 0..0xFFFF, got {word}")
        if address == PPI_PORT_B:  # the routines' case, two byte cycles without the checks
            low, high = word & 0xFF, word >> 8
            if low != self._b:
                self._b = low
                self._emit()
            if high != self._c:
                self._c = high
                self._emit()
            return
        self.write(address, word & 0xFF)
        self.write(address + 1, word >> 8)

    def read(self, address: int) -> int:
        """An ``IN`` byte cycle: input ports read their pins, output ports their latch.

        Parameters
        ----------
        address
            0x71C..0x71E (ports A, B, C).

        Returns
        -------
        int
            The byte, 0..255.
        """
        if address == PPI_PORT_A:
            return (self._port_a_pins() & 0xFF) if self.port_a_input else self._a
        if address == PPI_PORT_B:
            return 0xFF if self.port_b_input else self._b
        if address == PPI_PORT_C:
            return self.output_word() >> 8
        raise ValueError(f"address must be one of 0x71C..0x71E to read, got 0x{address:X}")

    # --- the routines' writes (§3.3a, App. B) ------------------------------------------
    def write_port_b_words(self, words: Sequence[int]) -> None:
        """``write_word(PPI_PORT_B, w)`` for each word in turn (two byte cycles each).

        Parameters
        ----------
        words
            16-bit words (0..0xFFFF); a bad one raises ``ValueError`` after the words
            before it are written, as the same ``write_word`` calls would.
        """
        for w in words:
            self.write_word(PPI_PORT_B, w)

    def _in_routine_state(self) -> bool:
        """The state every routine leaves behind (STPORT's mode 0, ports B and C outputs,
        the board's last word on the pins with G1 low), in which a load's outcome is known."""
        board = self._board
        return (
            board is not None
            and self._driven == 0xFFFF
            and board.word == self._last_word
            and not self._last_word & 0x8000
        )

    def _hold_pins(self, word: int) -> None:
        """Ports B and C left holding ``word`` (G1 low) and the board following it."""
        self._b, self._c = word & 0xFF, word >> 8
        self._last_word = word
        self._board.apply_word(word)  # G1 low before and after: nothing can load

    def load_latches(self, words: Sequence[int]) -> None:
        """Each word (G1 low) written as the routines do: low, with G1 high, low again (§3.3a).

        Exactly ``write_port_b_words([w, w | 0x8000, w, ...])``. In the state every routine
        leaves behind - the 8255 in mode 0 with ports B and C outputs (STPORT), the board's
        last word with G1 low - the outcome of one triple is known without the byte cycles:
        the first word's bytes reach the board with G1 low (no ``Y`` is low, nothing loads),
        G1 rising loads nothing either, and G1 falling clocks the register the word selects
        with its data bits (:meth:`InterfaceBoard.clock_register`), leaving the word on the
        pins. Anything else (another mode, G1 left high, a word with G1 set) goes through
        :meth:`write_port_b_words`.

        Parameters
        ----------
        words
            Words ``latch << 12 | code`` with G1 (bit 15) low, latch 0..7, code 0..0xFFF.
        """
        if not self._in_routine_state() or not (words and min(words) >= 0 and max(words) < 0x8000):
            self.write_port_b_words([x for w in words for x in (w, w | 0x8000, w)])
            return
        board = self._board
        for w in words:
            self._hold_pins(w)
            latch = w >> 12
            if board.powered and latch < N_REGISTERS:
                board.clock_register(latch, w & 0xFFF)

    def joint_dacs_ready(self) -> bool:
        """Whether POSITN's three loads take :meth:`load_joint_dacs`'s short path: the
        routine state of :meth:`load_latches` with the board powered and its DAC loads
        quiet (read from :attr:`InterfaceBoard.dac_volts`, no listener call).

        Returns
        -------
        bool
            True in that state; each short-path load leaves it so.
        """
        board = self._board
        last = self._last_word
        return not (
            board is None
            or self._driven != 0xFFFF
            or last & 0x8000
            or board._word != last
            or board.report_dac_loads
            or not board.powered
        )

    def load_joint_dacs(self, body: int, shoulder: int, elbow: int, sets: int = 1) -> None:
        """POSITN's three loads: exactly ``load_latches((body, 0x2000 | shoulder, 0x4000 |
        elbow))``, the words of latches 0, 2 and 4 (§3.3a, §7.1b).

        In the state :meth:`joint_dacs_ready` names, the three triples load the three
        registers and DACs and leave the elbow's word on the pins, and nothing can see the
        pins in between; anything else goes through :meth:`load_latches`.

        Parameters
        ----------
        body, shoulder, elbow
            12-bit codes, 0..0xFFF (two's complement of the joint reference, Table 3.3b-2).
        sets
            POSITNs this call stands for, the last of them with these codes: a compiled
            host loop (:mod:`twin.host_loop`) hands over only the last of the command sets
            it sent in that state since it last handed control to Python (nothing can read
            the registers in between; the board counts every load). More than 1 needs the
            state of :meth:`joint_dacs_ready`.
        """
        if not self.joint_dacs_ready() or (body | shoulder | elbow) & -4096:
            if sets != 1:  # not the short path's state: the earlier sets were not its loads
                raise ValueError(f"sets={sets} needs joint_dacs_ready() and 12-bit codes")
            words = (body, shoulder | LATCH_SHOULDER << 12, elbow | LATCH_ELBOW << 12)
            self.load_latches(words)
            return
        w = elbow | LATCH_ELBOW << 12
        self._b, self._c = w & 0xFF, w >> 8
        self._last_word = w
        board = self._board
        if sets != 1:
            board.loads += 3 * (sets - 1)
        board.clock_joint_dacs(body, shoulder, elbow)


class InterfaceBoard:
    """Decoder, six 12-bit registers and three joint DACs (§3.3).

    Parameters
    ----------
    on_load
        Called with ``(latch, code)`` when a register is clocked.
    report_dac_loads
        Also call ``on_load`` for the three DAC latches. A twin that reads the DACs'
        outputs from :attr:`dac_volts` passes False (no call per servo reference load).

    Attributes
    ----------
    dac_volts
        The three joint DACs' outputs (body, shoulder, elbow), V: written when a DAC latch
        loads, 0 V while the board is off or just powered. The list is never replaced, so
        a reader may hold it.
    """

    def __init__(
        self,
        on_load: Callable[[int, int], None] | None = None,
        *,
        report_dac_loads: bool = True,
    ):
        self.on_load = on_load
        self.report_dac_loads = bool(report_dac_loads)
        self.dac_volts: list[float] = [0.0, 0.0, 0.0]
        self.powered = False
        self.registers = [0] * N_REGISTERS
        self._word = 0xFFFF
        self.loads = 0

    # decoder
    @staticmethod
    def decoder_outputs(word: int) -> tuple[int, ...]:
        """Levels of the 74LS138's outputs for a word (Table 3.3a-1).

        Parameters
        ----------
        word
            16-bit word on the board's input lines.

        Returns
        -------
        tuple of int
            Y0..Y7, 1 = high.
        """
        if not word & 0x8000:
            return (1,) * 8
        sel = (word >> 12) & 0x7
        return tuple(0 if n == sel else 1 for n in range(8))

    def power_on(self) -> None:
        """Energise the board: registers cleared (see module docstring)."""
        self.powered = True
        self.registers = [0] * N_REGISTERS
        self.dac_volts[:] = (0.0, 0.0, 0.0)

    def power_off(self) -> None:
        """De-energise: registers lose their contents, DACs give 0 V."""
        self.powered = False
        self.registers = [0] * N_REGISTERS
        self.dac_volts[:] = (0.0, 0.0, 0.0)

    def apply_word(self, word: int) -> None:
        """New level on the 16 input lines; clocks a register on its ``Y`` rising edge.

        Parameters
        ----------
        word
            16-bit word (bits 0-11 data, 12-14 select, 15 G1).
        """
        old = self._word
        self._word = word
        if not self.powered:
            return
        if not old & 0x8000:
            return  # every Y was high: no Y can rise
        sel_old = (old >> 12) & 0x7
        if word & 0x8000 and ((word >> 12) & 0x7) == sel_old:
            return  # the same Y stays low
        if sel_old < N_REGISTERS:
            self.clock_register(sel_old, word & 0xFFF)

    def clock_register(self, latch: int, code: int) -> None:
        """Register ``latch``'s ``Y`` rose: it loads ``code``; its DAC or the load listener follows.

        The one latch write of the board (§3.3a-b): :meth:`apply_word` calls it when the
        decoder clocks a register, and the 8255's routine-state paths
        (:meth:`PPI8255.load_latches`, :meth:`PPI8255.load_joint_dacs`) when they know the
        outcome of a G1 pulse without its byte cycles. The caller has checked that the board
        is powered.

        Parameters
        ----------
        latch
            Register 0..5 (Table 3.3a-2).
        code
            The 12 data bits, 0..0xFFF.
        """
        self.registers[latch] = code
        self.loads += 1
        joint = _DAC_JOINT[latch]
        if joint >= 0:
            self.dac_volts[joint] = DAC_VOLTS[code]
            if not self.report_dac_loads:
                return
        if self.on_load is not None:
            self.on_load(latch, code)

    def clock_joint_dacs(self, body: int, shoulder: int, elbow: int) -> None:
        """POSITN's three G1 pulses in the routine state, DAC loads quiet: exactly
        ``clock_register`` of latches 0, 2 and 4 in turn, the lines left at the elbow's
        word (G1 low).

        The hot path of GO (a command set every few hundred microseconds, §6.5), so the
        three loads are unrolled here rather than three calls; with ``report_dac_loads``
        False :meth:`clock_register` would call no listener for them either.
        ``tests/test_interface_board.py`` holds it to the byte-by-byte path. The caller
        (:meth:`PPI8255.load_joint_dacs`) has checked the routine state, the power and the
        quiet DAC loads.

        Parameters
        ----------
        body, shoulder, elbow
            12-bit codes, 0..0xFFF.
        """
        registers, volts = self.registers, self.dac_volts
        registers[LATCH_BODY] = body
        registers[LATCH_SHOULDER] = shoulder
        registers[LATCH_ELBOW] = elbow
        self.loads += 3
        volts[0] = DAC_VOLTS[body]
        volts[1] = DAC_VOLTS[shoulder]
        volts[2] = DAC_VOLTS[elbow]
        self._word = elbow | LATCH_ELBOW << 12

    @property
    def word(self) -> int:
        """The 16-bit word currently on the board's input lines."""
        return self._word

    def dac_voltage(self, joint: int) -> float:
        """Output of a joint DAC.

        Parameters
        ----------
        joint
            0 body, 1 shoulder, 2 elbow.

        Returns
        -------
        float
            Output (V), 0 V while the board is off.
        """
        if not 0 <= joint <= 2:
            raise ValueError(f"joint must be 0, 1 or 2 (body, shoulder, elbow), got {joint}")
        if not self.powered:
            return 0.0
        return dac_code_to_volts(self.registers[DAC_LATCHES[joint]])


def _board_behind(on_output: Callable[[int], None] | None) -> InterfaceBoard | None:
    """The board behind the pins when the 8255's listener is an InterfaceBoard's
    ``apply_word`` (the routine-state paths of :class:`PPI8255` then load its registers)."""
    board = getattr(on_output, "__self__", None)
    func = getattr(on_output, "__func__", None)
    if isinstance(board, InterfaceBoard) and func is InterfaceBoard.apply_word:
        return board
    return None

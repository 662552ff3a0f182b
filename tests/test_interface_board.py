"""Interface board and 8255 (thesis §3.3, Tables 3.3a-1, 3.3b-1/2, DIGOUT/STPORT listings)."""

import pytest

from twin.interface_board import (
    PPI8255,
    PPI_COMMAND,
    PPI_PORT_A,
    PPI_PORT_B,
    PPI_PORT_C,
    STPORT_MODE_WORD,
    InterfaceBoard,
    dac_code_to_volts,
    to_twos_complement,
)

# Table 3.3b-2 (two's complement, Vref = -10 V): code -> volts
TABLE_3_3B_2 = [(0x7FF, 9.99512), (0x001, 4.883e-3), (0x000, 0.0), (0xC00, -5.0), (0x800, -10.0)]
# Table 3.3b-1 (offset binary, no MSB inversion): code -> multiple of Vref
TABLE_3_3B_1 = [(0xFFF, -0.999512), (0x801, -0.000488), (0x800, 0.0), (0x400, 0.5), (0x000, 1.0)]


@pytest.mark.parametrize(("code", "volts"), TABLE_3_3B_2)
def test_dac_two_complement_table(code, volts):
    assert dac_code_to_volts(code) == pytest.approx(volts, abs=6e-6)


@pytest.mark.parametrize(("code", "fraction"), TABLE_3_3B_1)
def test_dac_offset_binary_table_without_inversion(code, fraction):
    # eq. 3.3b-1: V = (1 - 2D) Vref with D from the raw code; the board inverts the MSB
    d = code / 4096
    assert (1 - 2 * d) == pytest.approx(fraction, abs=1e-6)
    assert dac_code_to_volts(code ^ 0x800, vref=1.0) == pytest.approx(fraction, abs=1e-6)


def test_dac_is_linear_in_signed_code():
    for raw in range(4096):
        expected = 10.0 * to_twos_complement(raw) / 2048
        assert dac_code_to_volts(raw) == pytest.approx(expected, abs=1e-12)


def test_decoder_truth_table_3_3a_1():
    assert InterfaceBoard.decoder_outputs(0x0000) == (1,) * 8
    assert InterfaceBoard.decoder_outputs(0x7FFF) == (1,) * 8  # G1 low: all high
    for sel in range(8):
        outs = InterfaceBoard.decoder_outputs(0x8000 | sel << 12)
        assert outs == tuple(0 if n == sel else 1 for n in range(8))


def _board():
    loads = []
    board = InterfaceBoard(on_load=lambda latch, code: loads.append((latch, code)))
    board.power_on()
    return board, loads


def _three_step(board, cmd, latch):
    word = (cmd & 0xFFF) | latch << 12
    board.apply_word(word)
    board.apply_word(word | 0x8000)
    board.apply_word(word)


def test_three_step_sequence_loads_each_register():
    board, loads = _board()
    for latch, cmd in [(0, 0x123), (1, 0x456), (2, 0x789), (3, 0xABC), (4, 0xDEF), (5, 0x002)]:
        _three_step(board, cmd, latch)
    assert board.registers == [0x123, 0x456, 0x789, 0xABC, 0xDEF, 0x002]
    assert loads == [(0, 0x123), (1, 0x456), (2, 0x789), (3, 0xABC), (4, 0xDEF), (5, 0x002)]


def test_word_written_other_ways_does_not_load():
    board, loads = _board()
    board.apply_word(0x2555)  # G1 low only
    board.apply_word(0x2AAA)
    assert loads == []
    board.apply_word(0xA555)  # G1 high, never brought low again
    assert loads == []
    board.apply_word(0xA777)  # data change with G1 high, same select: Y2 stays low
    assert loads == []
    board.apply_word(0x2777)  # now G1 falls: Y2 rises, loads the data present
    assert loads == [(2, 0x777)]


def test_select_change_with_g1_high_clocks_old_register():
    # the transient the three-step sequence avoids (§3.3a)
    board, loads = _board()
    board.apply_word(0x0000)
    board.apply_word(0x8000 | 0x111)  # Y0 low
    board.apply_word(0x8000 | 4 << 12 | 0x222)  # select 0 -> 4 while enabled: Y0 rises
    assert loads == [(0, 0x222)]


@pytest.mark.parametrize("latch", [6, 7])
def test_unused_latches_load_nothing(latch):
    board, loads = _board()
    _three_step(board, 0xFFF, latch)
    assert loads == [] and board.registers == [0] * 6


def test_unpowered_board_ignores_words_and_reads_zero():
    loads = []
    board = InterfaceBoard(on_load=lambda *a: loads.append(a))
    _three_step(board, 0x3FF, 0)
    assert loads == [] and board.dac_voltage(0) == 0.0
    board.power_on()
    assert board.registers == [0] * 6
    _three_step(board, 0x3FF, 2)
    assert board.dac_voltage(1) == pytest.approx(10.0 * 0x3FF / 2048, abs=1e-12)
    board.power_off()
    assert board.dac_voltage(1) == 0.0 and board.registers == [0] * 6


def test_dac_voltage_rejects_bad_joint():
    board, _ = _board()
    with pytest.raises(ValueError, match="joint"):
        board.dac_voltage(3)


def test_ppi_stport_mode_and_output_order():
    words = []
    ppi = PPI8255(lambda: 0x83, words.append)
    assert ppi.output_word() == 0xFFFF  # after reset every port is an input: lines float high
    ppi.write(PPI_COMMAND, STPORT_MODE_WORD)
    assert ppi.port_a_input and not ppi.port_b_input
    assert not ppi.port_c_lower_input and not ppi.port_c_upper_input
    assert ppi.output_word() == 0x0000  # mode word clears the output latches
    words.clear()
    ppi.write_word(PPI_PORT_B, 0xA5C3)
    assert words == [0x00C3, 0xA5C3]  # low byte (port B) first, then port C
    assert ppi.read(PPI_PORT_A) == 0x83
    assert ppi.read(PPI_PORT_C) == 0xA5


def test_ppi_lab_pac_init_mode_leaves_port_b_floating():
    ppi = PPI8255(lambda: 0)
    ppi.write(PPI_COMMAND, 0x92)  # A, B input; C output
    ppi.write(PPI_PORT_B, 0x12)
    ppi.write(PPI_PORT_C, 0x34)
    assert ppi.output_word() == 0x34FF


def test_ppi_bit_set_reset_on_port_c():
    ppi = PPI8255(lambda: 0)
    ppi.write(PPI_COMMAND, STPORT_MODE_WORD)
    ppi.write(PPI_COMMAND, 0x0F)  # set PC7 -> bit 15 (G1)
    assert ppi.output_word() == 0x8000
    ppi.write(PPI_COMMAND, 0x0E)  # reset PC7
    assert ppi.output_word() == 0x0000


def test_ppi_bad_input():
    ppi = PPI8255(lambda: 0)
    with pytest.raises(ValueError, match="address"):
        ppi.write(0x710, 0)
    with pytest.raises(ValueError, match="byte"):
        ppi.write(PPI_PORT_B, 256)
    with pytest.raises(ValueError, match="mode"):
        ppi.write(PPI_COMMAND, 0xA0)


def _pair(powered=True, mode=0x90):
    """Two identical PPI + board pairs recording every load."""
    out = []
    for _ in range(2):
        loads = []
        board = InterfaceBoard(on_load=lambda latch, code, loads=loads: loads.append((latch, code)))
        if powered:
            board.power_on()
        ppi = PPI8255(lambda: 0xFF, board.apply_word)
        ppi.write(0x71F, mode)
        out.append((ppi, board, loads))
    return out


def _state(ppi, board, loads):
    # the port latches as well as the pins: in mode 0x92 port B's latch is not on the pins
    latches = (ppi._b, ppi._c)
    return (latches, ppi.output_word(), board.word, list(board.registers), board.loads, list(loads))


@pytest.mark.parametrize("powered", [True, False])
@pytest.mark.parametrize("mode", [0x90, 0x92, 0x80])
def test_fast_word_writes_match_the_byte_by_byte_path(powered, mode):
    """PPI8255.write_port_b_words and load_latches give the state and loads of write_word calls."""
    import random

    rng = random.Random(16)
    (p1, b1, l1), (p2, b2, l2) = _pair(powered, mode)
    for _ in range(300):
        kind = rng.random()
        if kind < 0.4:  # arbitrary words: G1 left high, select changed while high
            words = [rng.randrange(0x10000) for _ in range(rng.randrange(1, 6))]
            for w in words:
                p1.write_word(0x71D, w)
            p2.write_port_b_words(words)
        else:  # the routines' triples (G1 low, high, low)
            words = [rng.randrange(0x1000) | (rng.randrange(8) << 12) for _ in range(3)]
            for w in words:
                for x in (w, w | 0x8000, w):
                    p1.write_word(0x71D, x)
            p2.load_latches(words)
        assert _state(p1, b1, l1) == _state(p2, b2, l2)
    assert powered == (len(l1) > 0)


def test_fast_writes_refuse_a_bad_word_like_write_word():
    (p1, b1, l1), (p2, b2, l2) = _pair()
    with pytest.raises(ValueError, match="0..0xFFFF"):
        p2.write_port_b_words([0x1234, 0x10000])
    p1.write_word(0x71D, 0x1234)
    assert _state(p1, b1, l1) == _state(p2, b2, l2)


def test_dac_volts_are_the_volts_the_load_listener_would_have_been_given():
    """A DAC load writes its volts into ``dac_volts``; with ``report_dac_loads=False`` only
    the other latches call the listener."""
    import random

    rng = random.Random(3)
    (p1, b1, l1), (p2, b2, l2) = _pair()
    b2.report_dac_loads = False
    refs = b2.dac_volts
    for _ in range(200):
        words = [rng.randrange(0x1000) | (rng.randrange(8) << 12) for _ in range(3)]
        for w in words:
            for x in (w, w | 0x8000, w):
                p1.write_word(0x71D, x)
        p2.load_latches(words)
        seen1 = (p1.output_word(), b1.word, b1.registers, b1.loads)
        assert seen1 == (p2.output_word(), b2.word, b2.registers, b2.loads)
        assert refs == [dac_code_to_volts(b1.registers[n]) for n in (0, 2, 4)]
        assert b1.dac_volts == refs and refs is b2.dac_volts
        assert refs == [b1.dac_voltage(j) for j in range(3)]
        assert [x for x in l1 if x[0] not in (0, 2, 4)] == l2
    b2.power_off()
    assert b2.dac_volts == [0.0, 0.0, 0.0] and refs is b2.dac_volts


@pytest.mark.parametrize("powered", [True, False])
@pytest.mark.parametrize("mode", [0x90, 0x92])
@pytest.mark.parametrize("quiet", [True, False])
def test_positn_loads_match_load_latches_and_the_byte_by_byte_path(powered, mode, quiet):
    """PPI8255.load_joint_dacs gives the state, loads and listener calls of the three triples
    written byte by byte, from states the routines leave and from ones they do not (G1
    left high, another mode, unpowered, DAC loads reported or quiet)."""
    import random

    rng = random.Random(7)
    (p1, b1, l1), (p2, b2, l2) = _pair(powered, mode)
    b1.report_dac_loads = b2.report_dac_loads = not quiet
    for i in range(300):
        if i % 7 == 3:  # leave G1 high on the pins (the routines never do)
            w = rng.randrange(0x8000, 0x10000)
            p1.write_word(0x71D, w)
            p2.write_word(0x71D, w)
        codes = [rng.randrange(0x1000) for _ in range(3)]
        for latch, code in zip((0, 2, 4), codes, strict=True):
            w = (latch << 12) | code
            for x in (w, w | 0x8000, w):
                p1.write_word(0x71D, x)
        p2.load_joint_dacs(*codes)
        assert _state(p1, b1, l1) == _state(p2, b2, l2)
        assert b1.dac_volts == b2.dac_volts
    if powered:
        assert b2.dac_volts == [dac_code_to_volts(b2.registers[n]) for n in (0, 2, 4)]


def test_clock_joint_dacs_is_clock_register_of_the_three_dac_latches():
    """The board's unrolled POSITN loads against the one latch write, latch by latch."""
    import random

    rng = random.Random(5)
    general, fast = InterfaceBoard(report_dac_loads=False), InterfaceBoard(report_dac_loads=False)
    for b in (general, fast):
        b.power_on()
    for _ in range(300):
        codes = [rng.randrange(0x1000) for _ in range(3)]
        for latch, code in zip((0, 2, 4), codes, strict=True):
            general.clock_register(latch, code)
        general.apply_word(0x4000 | codes[2])  # the elbow's word, G1 low: loads nothing more
        fast.clock_joint_dacs(*codes)
        assert (general.registers, general.dac_volts, general.loads, general.word) == (
            fast.registers,
            fast.dac_volts,
            fast.loads,
            fast.word,
        )


def test_load_joint_dacs_of_several_sets_is_that_many_loads_ending_with_its_codes():
    """``sets=k``: the state of k POSITN loads whose last has the codes given (registers,
    DAC volts, pins, load count); refused outside :meth:`PPI8255.joint_dacs_ready`'s state,
    where one set still goes through the general path."""
    import random

    rng = random.Random(9)
    pairs = []
    for _ in range(2):
        board = InterfaceBoard(report_dac_loads=False)
        board.power_on()
        ppi = PPI8255(lambda: 0xFF, board.apply_word)
        ppi.write(0x71F, 0x90)
        pairs.append((ppi, board))
    (p1, b1), (p2, b2) = pairs
    assert p1.joint_dacs_ready()
    for _ in range(50):
        sets = [[rng.randrange(0x1000) for _ in range(3)] for _ in range(rng.randrange(1, 5))]
        for codes in sets:
            p1.load_joint_dacs(*codes)
        p2.load_joint_dacs(*sets[-1], len(sets))
        assert _state(p1, b1, []) == _state(p2, b2, []) and list(b1.dac_volts) == b2.dac_volts
    b2.report_dac_loads = True  # a listener to call: not the short path's state
    assert not p2.joint_dacs_ready()
    with pytest.raises(ValueError, match="sets=2 needs joint_dacs_ready"):
        p2.load_joint_dacs(1, 2, 3, 2)
    p2.load_joint_dacs(1, 2, 3)
    assert b2.registers[0:5:2] == [1, 2, 3]

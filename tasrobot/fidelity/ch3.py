"""Chapter 3's items: the controller unit's tables and equations on the twin's boards.

The gripper's 2-bit drive (Table 3.1b-1), eq. 3.1a-1's differential stage, the wrist's
levels (§3.2), the clock (eq. 3.2d(i)-1), the pulse generator (Table 3.2d(ii)-1), the
direction generator (Table 3.2d(iii)-3), the decoder's registers (Table 3.3a-2) and the
DAC (Table 3.3b-2), each evaluated on the twin's own board models
(`twin.analog_board`, `twin.digital_board`, `twin.interface_board`).
"""

from __future__ import annotations

import math

import thesis
from tasrobot.fidelity.item import Band, Item, item

__all__ = ["PARTS", "latch_item", "latch_names"]

_EXACT = Band("equal", 0.0, "logic", "a truth table or a map is met exactly or not at all")
_LOGIC = "python -c 'import twin.digital_board'  # the board's gate equations"
_CMD_INFO = "tasrobot fidelity --only 3"


def _gripper() -> list[Item]:
    from twin.analog_board import GripperDrive

    drive, out = GripperDrive(), []
    for bits in thesis.TABLE_3_1B_1_GRIPPER:
        v = drive.voltage(int(bits[0]) + 2 * int(bits[1]))
        action = "open" if v > 0 else ("close" if v < 0 else "none")
        out.append(
            item(
                f"ch3.table-3-1b-1.{bits}",
                f"gripper action for BIT0 BIT1 = {bits[0]} {bits[1]}",
                "Table 3.1b-1",
                "",
                f"TABLE_3_1B_1_GRIPPER.{bits}",
                action,
                _EXACT,
                _CMD_INFO,
                errata="thesis-errata.md#gripper-bits",
            )
        )
    return out


def _stage_gain() -> list[Item]:
    from twin.analog_board import AnalogBoard

    board, out = AnalogBoard(), []
    for i, j in enumerate(thesis.DC_JOINTS):
        ch = board.channels[i]
        ch.reset(0.0, 0.0)
        ch.update(0.01, 0.0, 0.0)
        stage = ch.amplified_v / (0.01 * thesis.AMPLIFIER_GAIN[j])
        out.append(
            item(
                f"ch3.eq-3-1a-1.{j}",
                f"{j}: differential stage's gain 1 + 2/A at Table 5.5-1's A (twin: its error "
                "stage, the gain A applied once)",
                "eq. 3.1a-1",
                "V/V",
                f"EQ_3_1A_1_STAGE_GAIN.{j}",
                stage,
                Band(
                    "rel",
                    0.05,
                    "project",
                    "the stage is within 4 % of unity at the thesis's gains; the twin lumps "
                    "the whole loop gain into A (Fig. 3.1a-1's blocks in one)",
                ),
                _CMD_INFO,
            )
        )
    return out


def _wrist_levels() -> list[Item]:
    from twin.arm import Arm

    step_deg = math.degrees(Arm().step_angle_rad)
    levels = round(360.0 / step_deg)
    band = Band("equal", 0.0, "thesis", "a count")
    return [
        item(
            "ch3.s3-2.step-angle",
            "stepper step angle at the wrist",
            "§3.2",
            "deg",
            "SECTION_3_2_WRIST_LEVELS.step_deg",
            round(step_deg, 6),
            Band("abs", 1e-6, "MJCF", "the model's wrist_step_rad read back"),
            "tasrobot info",
        ),
        item(
            "ch3.s3-2.levels",
            "discrete levels of one turn at that step",
            "§3.2",
            "",
            "SECTION_3_2_WRIST_LEVELS.levels_per_turn",
            levels,
            band,
            _CMD_INFO,
        ),
        item(
            "ch3.s3-2.decoder-bits",
            "bits needed for them",
            "§3.2",
            "",
            "SECTION_3_2_WRIST_LEVELS.decoder_bits",
            math.ceil(math.log2(levels)),
            band,
            _CMD_INFO,
        ),
    ]


def _clock() -> list[Item]:
    from twin.digital_board import clock_frequency_hz

    f = clock_frequency_hz(thesis.CLOCK_3_2D_I.r3_ohm, thesis.CLOCK_3_2D_I.c_farad)
    about = "the text's 'about': its own rounding, to a tenth"
    return [
        item(
            "ch3.eq-3-2d-i-1.frequency",
            "clock generator's frequency at R3 = 22 kΩ, C = 1.5 µF",
            "eq. 3.2d(i)-1",
            "Hz",
            "CLOCK_3_2D_I.about_hz",
            f,
            Band("rel", 0.05, "project", about),
            _LOGIC,
        ),
        item(
            "ch3.s3-2d.working-clock",
            "the wrist's clocking frequency for the motors' working torque",
            "§3.2d",
            "Hz",
            "CLOCK_3_2D_I.working_hz",
            f,
            Band("rel", 0.10, "project", about + " (20 Hz 'about', 22 Hz by eq. 3.2d(i)-1)"),
            _LOGIC,
        ),
    ]


def _pulse_generator() -> list[Item]:
    from twin.digital_board import pulse_generator

    out = []
    for row in thesis.TABLE_3_2D_II_1:
        e0, e1, clk = (int(c) for c in row)
        out.append(
            item(
                f"ch3.table-3-2d-ii-1.{row}",
                f"pulse generator P0 P1 STEP at E0 E1 CLK = {e0} {e1} {clk}",
                "Table 3.2d(ii)-1",
                "",
                f"TABLE_3_2D_II_1.{row}",
                pulse_generator(e0, e1, clk),
                _EXACT,
                _LOGIC,
            )
        )
    return out


def _direction_generator() -> list[Item]:
    from twin.digital_board import direction_generator

    out = []
    for row in thesis.TABLE_3_2D_III_3:
        d3, d2, d1, d0 = (int(c) for c in row)
        out.append(
            item(
                f"ch3.table-3-2d-iii-3.{row}",
                f"direction generator DIRL DIRR at D3 D2 D1 D0 = {d3} {d2} {d1} {d0}",
                "Table 3.2d(iii)-3",
                "",
                f"TABLE_3_2D_III_3.{row}",
                direction_generator(d0, d1, d2, d3)[:2],
                _EXACT,
                _LOGIC,
                errata="thesis-errata.md#digital-truth-table" if row == "0010" else None,
            )
        )
    return out


def latch_names() -> dict[int, str]:
    """The twin's register of each decoder output (select code), from its latch numbers.

    Returns
    -------
    dict
        Select code 0..5 -> joint or ``gripper``.
    """
    from twin import interface_board as ib

    return {
        ib.LATCH_BODY: "body",
        ib.LATCH_SHOULDER: "shoulder",
        ib.LATCH_ELBOW: "elbow",
        ib.LATCH_PITCH: "pitch",
        ib.LATCH_ROLL: "roll",
        ib.LATCH_GRIPPER: "gripper",
    }


def latch_item(
    key: str, label: str, section: str, ref: str, latch: int, band: Band, command: str
) -> Item:
    """One row of a latch map (Tables 3.3a-2, 7.1b-1): the register the twin's ``latch``
    enables beside the one the thesis's row names; rows 1 and 3 are the wrist's latches,
    which the thesis swaps (``thesis-errata.md#wrist-latches``).

    Parameters
    ----------
    key, label, section, band, command
        As `tasrobot.fidelity.item.item`'s.
    ref
        The row's dotted path in `thesis`, ending in its select code.
    latch
        The twin's latch (decoder output) the row's select code drives.

    Returns
    -------
    Item
        The row's item.
    """
    code = int(ref.rsplit(".", 1)[1])
    errata = "thesis-errata.md#wrist-latches" if code in (1, 3) else None
    name = latch_names().get(latch)
    return item(key, label, section, "", ref, name, band, command, errata=errata)


def _decoder() -> list[Item]:
    from twin.interface_board import InterfaceBoard

    out = []
    for n in thesis.TABLE_3_3A_2_REGISTERS:
        low = InterfaceBoard.decoder_outputs((1 << 15) | (n << 12)).index(0)
        label = f"register enabled by select code {n:03b} (decoder output Y{low})"
        ref = f"TABLE_3_3A_2_REGISTERS.{n}"
        key = f"ch3.table-3-3a-2.{n}"
        out.append(latch_item(key, label, "Table 3.3a-2", ref, low, _EXACT, _CMD_INFO))
    return out


def _dac() -> list[Item]:
    from twin.interface_board import dac_code_to_volts

    out = []
    for code in thesis.TABLE_3_3B_2_DAC_V:
        out.append(
            item(
                f"ch3.table-3-3b-2.{code:03x}",
                f"DAC output for code {code:012b}",
                "Table 3.3b-2",
                "V",
                f"TABLE_3_3B_2_DAC_V.{code}",
                dac_code_to_volts(code),
                Band("abs", 5e-6, "thesis", "half the last digit the table prints (10 µV)"),
                _CMD_INFO,
            )
        )
    return out


#: The chapter's item groups in its order (`tasrobot.fidelity.chapter_items` runs them).
PARTS = (
    _gripper,
    _stage_gain,
    _wrist_levels,
    _clock,
    _pulse_generator,
    _direction_generator,
    _decoder,
    _dac,
)

"""The twin's signal path as one table (twin/wiring.py), walked and checked against the twin."""

import pytest

from twin.wiring import CONNECTIONS, PASSAGES, Port, path, port, sources_of


def _names(walk):
    return [str(p) for p in walk]


def test_a_lab_master_dac_code_walks_to_the_motor():
    """The identification drive of §4.6: DAC code -> DAC volts -> servo channel -> motor."""
    assert _names(path("labmaster.dac_0_code", "arm.motor_elbow")) == [
        "labmaster.dac_0_code",
        "labmaster.dac_0",
        "analog.identification_0",
        "analog.armature_elbow",
        "arm.motor_elbow",
    ]


def test_the_host_word_walks_to_the_motors_the_wrist_and_the_gripper():
    assert _names(path("labmaster.ppi_word", "arm.motor_body")) == [
        "labmaster.ppi_word",
        "interface.word",
        "interface.dac_body",
        "analog.reference_body",
        "analog.armature_body",
        "arm.motor_body",
    ]
    assert _names(path("labmaster.ppi_word", "arm.steppers"))[2:] == [
        "interface.latch_pitch",
        "digital.pitch_command",
        "digital.step",
        "arm.steppers",
    ]
    assert _names(path("interface.latch_gripper", "labmaster.adc_code")) == [
        "interface.latch_gripper",
        "analog.gripper_register",
        "analog.gripper_drive",
        "arm.gripper_motor",
        "arm.gripper_pot",
        "labmaster.adc_5",
        "labmaster.adc_code",
    ]


@pytest.mark.parametrize("joint,channel", [("body", 6), ("shoulder", 7), ("elbow", 8)])
def test_a_pot_walks_to_its_adc_code_and_back_into_its_servo_channel(joint, channel):
    assert _names(path(f"arm.pot_{joint}", "labmaster.adc_code")) == [
        f"arm.pot_{joint}",
        f"labmaster.adc_{channel}",
        "labmaster.adc_code",
    ]
    assert sources_of(f"analog.pot_{joint}") == (Port("arm", f"pot_{joint}"),)
    # the loop closes through the servo channel and the arm, and nothing else
    assert path(f"arm.pot_{joint}", f"arm.motor_{joint}")[1] == port(f"analog.pot_{joint}")


def test_no_walk_where_no_wire_runs():
    assert path("arm.pot_body", "arm.steppers") == ()
    assert path("labmaster.adc_code", "arm.motor_body") == ()


def test_every_sink_has_one_source_except_port_a_and_names_are_well_formed():
    sinks = [c.sink for c in CONNECTIONS]
    repeated = {s for s in sinks if sinks.count(s) > 1}
    assert repeated == {Port("labmaster", "port_a")}
    for p in [c.source for c in CONNECTIONS] + sinks + [x.input for x in PASSAGES]:
        assert port(str(p)) == p
    with pytest.raises(ValueError, match="block.port"):
        port("arm")


def test_the_twin_wires_its_adc_from_the_table():
    """Each ADC channel reads the output the table wires to it (teach pots 0-4, gripper pot
    5, arm pots 6-8), as the Lab Master converts it."""
    from twin.system import Twin

    tw = Twin()
    tw.teach_arm.set_pose([0.3, -0.2, 0.1, 0.05, -0.04])
    expected = [tw.teach_arm.pot_voltage(i) for i in range(5)]
    expected += [tw.arm.gripper_pot_voltage()] + [tw.arm.pot_voltage(i) for i in range(3)]
    assert [tw.labmaster.input_voltage(ch) for ch in range(9)] == expected
    assert [sources_of(f"labmaster.adc_{ch}")[0].block for ch in range(9)] == (
        ["teach_arm"] * 5 + ["arm"] * 4
    )

"""The twin's signal path, declared once: which block's port feeds which (thesis ch. 2-3).

:data:`CONNECTIONS` is the wiring of Tasrobot0, its controller unit, the Lab Master and
the teach arm, as named connections ``source block.port -> sink block.port``; the twin
(:class:`twin.system.Twin`) builds its wiring from it. :data:`PASSAGES` says, for each
block, which of its inputs determine which of its outputs (the block's own equations:
the Lab Master's DAC, the analog board's servo channels, the arm's physics). Together they
let a reader or a tool walk a signal (:func:`path`): from a Lab Master DAC code through
the analog board to a motor (the identification drive of §4.6), from the 8255's word
through the interface board's latches to the DAC references, the wrist steppers and the
gripper motor (§3.3), and from a pot to its ADC code (§2.2a).

Blocks: ``labmaster`` (§2.2a, App. D), ``interface`` (§3.3), ``analog`` (§3.1),
``digital`` (§3.2), ``arm`` (§2.1, ch. 4), ``teach_arm`` (§2.4), ``unit`` (the controller
unit's +5 V rail).
"""

from __future__ import annotations

from collections import deque
from typing import NamedTuple

from thesis import DC_JOINTS

__all__ = [
    "CONNECTIONS",
    "PASSAGES",
    "Connection",
    "Passage",
    "Port",
    "path",
    "port",
    "sources_of",
]


class Port(NamedTuple):
    """One port of a block."""

    block: str
    name: str

    def __str__(self) -> str:
        return f"{self.block}.{self.name}"


class Connection(NamedTuple):
    """A wire: ``source`` feeds ``sink``; ``signal`` says what flows (with its unit)."""

    source: Port
    sink: Port
    signal: str


class Passage(NamedTuple):
    """Inside a block: ``input`` determines ``output`` by the equations ``via`` names."""

    input: Port
    output: Port
    via: str


def port(text: str) -> Port:
    """The :class:`Port` named ``"block.port"``.

    Parameters
    ----------
    text
        ``"block.port"``, e.g. ``"arm.pot_body"``.

    Returns
    -------
    Port
    """
    block, _, name = text.partition(".")
    if not block or not name:
        raise ValueError(f"a port is named 'block.port', got {text!r}")
    return Port(block, name)


def _wire(source: str, sink: str, signal: str) -> Connection:
    return Connection(port(source), port(sink), signal)


def _through(inp: str, out: str, via: str) -> Passage:
    return Passage(port(inp), port(out), via)


_ADC_INPUTS = (
    [(f"teach_arm.pot_{i}", f"labmaster.adc_{i}") for i in range(5)]
    + [("arm.gripper_pot", "labmaster.adc_5")]
    + [(f"arm.pot_{j}", f"labmaster.adc_{6 + i}") for i, j in enumerate(DC_JOINTS)]
)

#: Every wire of the twin (see the module docstring).
CONNECTIONS: tuple[Connection, ...] = (
    _wire("labmaster.ppi_word", "interface.word", "8255 ports B and C, 16 bits (§3.3a)"),
    *(_wire(f"interface.dac_{j}", f"analog.reference_{j}", "joint DAC, V") for j in DC_JOINTS),
    *(
        _wire(f"labmaster.dac_{d}", f"analog.identification_{d}", "Lab Master DAC, V")
        for d in (0, 1)
    ),
    *(_wire(f"arm.pot_{j}", f"analog.pot_{j}", "joint pot, V") for j in DC_JOINTS),
    *(_wire(f"analog.armature_{j}", f"arm.motor_{j}", "armature, V") for j in DC_JOINTS),
    _wire("interface.latch_pitch", "digital.pitch_command", "12-bit wrist code (latch 3)"),
    _wire("interface.latch_roll", "digital.roll_command", "12-bit wrist code (latch 1)"),
    _wire("interface.latch_gripper", "analog.gripper_register", "2-bit drive (latch 5)"),
    _wire("analog.gripper_drive", "arm.gripper_motor", "gripper motor, V"),
    _wire("digital.step", "arm.steppers", "STEP with DIRL/DIRR, one step per edge (§3.2c)"),
    *(_wire(src, sink, "pot, V") for src, sink in _ADC_INPUTS),
    _wire("teach_arm.switches", "labmaster.port_a", "GRIP, MEM: port A bits 0, 1 (§2.4)"),
    _wire("unit.power_rail", "labmaster.port_a", "+5 V rail: port A bit 7"),
)

#: Inside each block, which inputs determine which outputs (see the module docstring).
PASSAGES: tuple[Passage, ...] = (
    *(_through(f"labmaster.dac_{d}_code", f"labmaster.dac_{d}", "DAOUT, §2.2a") for d in (0, 1)),
    *(_through(f"labmaster.adc_{c}", "labmaster.adc_code", "ADIN, §2.2a") for c in range(9)),
    *(
        _through("interface.word", f"interface.dac_{j}", "decoder, register, AD7541, §3.3")
        for j in DC_JOINTS
    ),
    *(
        _through("interface.word", f"interface.latch_{w}", "decoder, register, §3.3a")
        for w in ("pitch", "roll", "gripper")
    ),
    *(
        _through(f"analog.reference_{j}", f"analog.armature_{j}", "servo channel, §3.1")
        for j in DC_JOINTS
    ),
    *(
        _through(f"analog.pot_{j}", f"analog.armature_{j}", "servo channel, §3.1")
        for j in DC_JOINTS
    ),
    *(
        _through(f"analog.identification_{d}", f"analog.armature_{j}", "identification drive, §4.6")
        for d in (0, 1)
        for j in DC_JOINTS
    ),
    _through("analog.gripper_register", "analog.gripper_drive", "gripper drive, §3.1"),
    *(_through(f"arm.motor_{j}", f"arm.pot_{j}", "motor and joint, ch. 4") for j in DC_JOINTS),
    _through("arm.gripper_motor", "arm.gripper_pot", "gripper spool, §2.1c"),
    _through("digital.pitch_command", "digital.step", "comparator, control logic, §3.2"),
    _through("digital.roll_command", "digital.step", "comparator, control logic, §3.2"),
)


def sources_of(sink: Port | str) -> tuple[Port, ...]:
    """The ports wired to ``sink``, in table order.

    Parameters
    ----------
    sink
        A :class:`Port` or its name ``"block.port"``.

    Returns
    -------
    tuple of Port
        Every connection's source whose sink is ``sink`` (empty if none).
    """
    sink = port(sink) if isinstance(sink, str) else sink
    return tuple(c.source for c in CONNECTIONS if c.sink == sink)


def path(start: Port | str, goal: Port | str) -> tuple[Port, ...]:
    """The shortest walk from ``start`` to ``goal`` along wires and through blocks.

    Parameters
    ----------
    start, goal
        :class:`Port` s or their names ``"block.port"``.

    Returns
    -------
    tuple of Port
        ``start``, every port passed, ``goal``; empty if ``goal`` cannot be reached.
        Among walks of one length, the first in table order.
    """
    start = port(start) if isinstance(start, str) else start
    goal = port(goal) if isinstance(goal, str) else goal
    onward: dict[Port, list[Port]] = {}
    for a, b in [(c.source, c.sink) for c in CONNECTIONS] + [(p.input, p.output) for p in PASSAGES]:
        onward.setdefault(a, []).append(b)
    came: dict[Port, Port | None] = {start: None}
    queue = deque([start])
    while queue:
        here = queue.popleft()
        if here == goal:
            walk = [here]
            while came[walk[-1]] is not None:
                walk.append(came[walk[-1]])
            return tuple(reversed(walk))
        for nxt in onward.get(here, ()):
            if nxt not in came:
                came[nxt] = here
                queue.append(nxt)
    return ()

"""The whole twin: arm, controller unit, Lab Master, teach arm, one scheduler (thesis ch. 2-3).

:class:`Twin` builds the physical arm (:class:`twin.arm.Arm`), the controller unit
(interface, analog and digital boards, §3.1-3.3), the Lab Master (§2.2a) and the teach arm
(§2.4), wires their ports together, and owns the only clock: simulated time. Host software
reaches it through :attr:`Twin.host` (:class:`twin.host.Host`); lab actions that are
physical (power switch, ALIGN switch, fixture, board components, teach-arm pose) are
methods of the twin.

Wiring: the twin wires itself from the one table of named connections,
:data:`twin.wiring.CONNECTIONS` (walk it with :func:`twin.wiring.path`)::

    Lab Master 8255 ports B/C ──word──▶ interface board ──latches──▶ DAC volts (0, 2, 4)
                                                        ├─ latch 3/1 ─▶ digital board ─▶ steppers
                                                        └─ latch 5 ───▶ gripper drive ─▶ motor
    DAC volts, arm pot volts ──▶ analog board (every k physics steps) ──▶ armature volts
    arm pots 6-8, gripper pot 5, teach pots 0-4 ──▶ Lab Master ADC
    GRIP, MEM, +5 V rail ──▶ 8255 port A bits 0, 1, 7

Scheduler. Time advances in whole physics steps (``Arm.dt``); the host's own clock
(:attr:`Twin.time`) keeps the exact sum of its modelled costs, and the physics follows it
to the last whole step. Events come from five sources (:attr:`Twin.event_sources`), each
answering through the protocol :class:`twin.events.EventSource`, each with its own rate or
timetable: the analog board every ``k = round(1/(analog_rate_hz·dt))`` physics steps
(the physics is stepped with ``nstep`` up to the next event, so Python does no
per-physics-step work), the digital board's clock edges only while a wrist axis is
away from its command (event-driven; an idle 22 Hz clock costs nothing), the Lab Master
timer only while a sweep runs, the optional trace, and lab-side processes such as the
teach-arm operator (:meth:`Twin.add_lab_process`). Events between two physics steps
are served at the next step (at most ``dt`` late). Register loads act at the host's
instant.

Board rate (decision): 500 Hz by default, i.e. the analog board every 2 physics steps at
dt = 1 ms, the armature voltage held in between (zero-order hold, as the board's lag
network is discretised for). The loop is unaffected: the slowest plant pole is
1/T3 of eq. 5.2-11 and the crossover a few rad/s, so a 1-2 ms hold adds well under 1° of
phase (docs/decisions.md#board-rate; tests/test_system.py compares the elbow's rise at
both rates).

ALIGN at construction (``aligned=True``): the twin starts as the lab left it after the
ALIGN program of §7.2a: power on with the ALIGN switch at ALIGN, the wrist codes of the
present wrist pose (100/150 at the reference pose) written through the 8255 and the
interface board, the switch back at OPERATE. Wrist code ``c`` is ``c`` steps of 0.6°
above the joint's lower limit (decision: pitch 0..242 and roll 0..450 codes then cover
the MJCF ranges, Table 7.2a-1 and §7.2a; the reference pose is pitch 100, roll 150).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from functools import partial
from pathlib import Path

from thesis import DC_JOINTS
from twin import events, sweep_loop
from twin.analog_board import AnalogBoard
from twin.digital_board import DigitalBoard
from twin.interface_board import (
    LATCH_GRIPPER,
    LATCH_PITCH,
    LATCH_ROLL,
    PPI_COMMAND,
    PPI_PORT_B,
    STPORT_MODE_WORD,
    InterfaceBoard,
)
from twin.labmaster import LabMaster
from twin.teach_arm import TeachArm
from twin.wiring import CONNECTIONS, Port, port, sources_of

__all__ = [
    "ControllerUnit",
    "Twin",
    "DEFAULT_ANALOG_RATE_HZ",
]

#: The analog board's default evaluation rate (Hz), see "Board rate" above.
DEFAULT_ANALOG_RATE_HZ = 500.0
_INF = math.inf
#: The latches whose loads the twin receives (the joint DACs' are read from the board).
_LATCH_NAMES = ((LATCH_PITCH, "pitch"), (LATCH_ROLL, "roll"), (LATCH_GRIPPER, "gripper"))
#: The wires the boards' own code carries (the servo board event, the gripper drive, the
#: port A pins): sink -> source, checked against the table when a twin is wired.
_FIXED_WIRES = {
    **{f"analog.pot_{j}": f"arm.pot_{j}" for j in DC_JOINTS},
    **{f"arm.motor_{j}": f"analog.armature_{j}" for j in DC_JOINTS},
    "arm.gripper_motor": "analog.gripper_drive",
}


def _check_fixed_wires() -> None:
    """Refuse a table whose fixed wires (:data:`_FIXED_WIRES`, port A) differ from the code's."""
    for sink, source in _FIXED_WIRES.items():
        if sources_of(sink) != (port(source),):
            raise ValueError(
                f"twin.wiring must wire {source} to {sink} (the boards' own code does)"
            )
    if set(sources_of("labmaster.port_a")) != {port("teach_arm.switches"), port("unit.power_rail")}:
        raise ValueError("twin.wiring must wire the teach-arm switches and the +5 V rail to port A")


def _live_buffer(buffers: dict[Port, tuple[list[float], int]], sinks: Sequence[str]) -> list[float]:
    """The one live buffer whose elements 0, 1, ... the table wires to ``sinks`` in order."""
    held = [buffers[src] for sink in sinks for src in sources_of(sink)]
    if len(held) != len(sinks) or any(h != (held[0][0], i) for i, h in enumerate(held)):
        raise ValueError(f"{', '.join(sinks)} must be wired to one DAC buffer's outputs in order")
    return held[0][0]


class ControllerUnit:
    """The three boards of the controller unit (ch. 3) and its power switch state."""

    def __init__(self, interface: InterfaceBoard, analog: AnalogBoard, digital: DigitalBoard):
        self.interface = interface
        self.analog = analog
        self.digital = digital
        self.powered = False


class Twin:
    """Tasrobot0 with its controller unit, Lab Master and teach arm.

    Parameters
    ----------
    model_path
        MJCF scene; ``None`` for the default (``Arm``'s default).
    fixture
        Identification fixture of §4.5 (``Arm.set_fixture``), or None.
    analog_rate_hz
        Analog board evaluation rate (Hz); rounded to a whole number of physics steps.
    seed
        Seed for the wrist counters' contents after a power-up.
    powered
        Start with the controller unit switched on.
    aligned
        Start as if ALIGN had been run at the present wrist pose (needs ``powered``).
    host_costs
        :class:`twin.host.HostCosts` for the host's modelled computing time.
    wrist_hazards
        Digital board evaluated at the gate level with the printed equations' hazards
        (True) or as an idealised synchronous board (False); see :mod:`twin.digital_board`.
    model
        A compiled ``MjModel`` to use instead of compiling ``model_path`` (for example a
        variant of :func:`twin.modelling.variants.build_twin`), with the drive hold of
        :func:`twin.arm.add_drive_delay`; ``model_path`` then names the MJCF it came from.
        The twin owns and edits it.
    """

    def __init__(
        self,
        model_path: str | Path | None = None,
        *,
        fixture: str | None = None,
        analog_rate_hz: float = DEFAULT_ANALOG_RATE_HZ,
        seed: int | None = 0,
        powered: bool = True,
        aligned: bool = True,
        host_costs=None,
        wrist_hazards: bool = True,
        model=None,
    ):
        from twin.arm import Arm
        from twin.host import Host

        if aligned and not powered:
            raise ValueError("aligned=True needs powered=True (ALIGN is done with power on)")
        self.arm = Arm(model_path, fixture=fixture, model=model)
        self.dt = float(self.arm.dt)
        self._t0 = float(self.arm.time)
        self._n = 0  # physics steps since construction
        self._t = self._t0  # host time (s)
        self._t_wake = self._wake_time()  # below it, an advance crosses no physics step
        self._build_blocks(analog_rate_hz, seed, wrist_hazards)
        self._wire()
        self._build_scheduler(analog_rate_hz)
        self.esc_pending = False
        self.beeps: list[tuple[float, float]] = []
        self.host = Host(self, costs=host_costs)
        if powered:
            self.power_on(aligned=aligned)

    # --- construction ----------------------------------------------------------------
    def _build_blocks(self, analog_rate_hz: float, seed: int | None, wrist_hazards: bool) -> None:
        """The controller unit's boards and the teach arm (the Lab Master comes with the wires)."""
        jrange = self.arm.joint_range
        self.joint_ranges_rad = [jrange(n) for n in DC_JOINTS]
        self.wrist_code0_rad = (jrange("pitch")[0], jrange("roll")[0])
        self.unit = ControllerUnit(
            InterfaceBoard(on_load=self._on_load, report_dac_loads=False),
            AnalogBoard(rate_hz=analog_rate_hz),
            DigitalBoard(seed=seed, hazards=wrist_hazards),
        )
        self.teach_arm = TeachArm(
            self.joint_ranges_rad,
            self.wrist_code0_rad,
            step_rad=self.arm.step_angle_rad,
            pot_span_v=self.arm.pot_span_v,
            reference_codes=self.arm.wrist_reference_codes(),
        )

    def _wire(self) -> None:
        """Connect the blocks as :data:`twin.wiring.CONNECTIONS` declares.

        The wires whose receiver is called when the source changes (the 8255's word, the
        wrist and gripper latches, the STEP line) get the receiver :meth:`_receivers`
        names for their sink; the ADC's inputs get the output each wire names; the servo
        channels read the live DAC buffers the table wires to them. The wires the boards'
        own code carries (pots into the servo channels, armatures out, the gripper drive,
        port A) are checked against the table.
        """
        _check_fixed_wires()
        receivers = self._receivers()

        def receiver(source: str):
            (sink,) = [c.sink for c in CONNECTIONS if c.source == port(source)]
            return receivers[sink]

        self._adc_wired = self._adc_sources()
        self.labmaster = LabMaster(
            sources={ch: source for ch, (source, _) in self._adc_wired.items()},
            port_a_pins=self._port_a_pins,
            on_ppi_output=receiver("labmaster.ppi_word"),
        )
        self._latch_receivers = {
            latch: receiver(f"interface.latch_{name}") for latch, name in _LATCH_NAMES
        }
        self.unit.digital.on_step = receiver("digital.step")
        buffers = self._live_outputs()
        self._servo = self.unit.analog.servo_function(
            _live_buffer(buffers, [f"analog.reference_{j}" for j in DC_JOINTS]),
            _live_buffer(buffers, ["analog.identification_0", "analog.identification_1"]),
        )

    def _receivers(self) -> dict:
        """The inputs driven when their source changes: sink port -> receiver."""
        return {
            port("interface.word"): self.unit.interface.apply_word,
            port("digital.pitch_command"): partial(self._command_wrist, 0),
            port("digital.roll_command"): partial(self._command_wrist, 1),
            port("analog.gripper_register"): self._drive_gripper,
            port("arm.steppers"): self.arm.step_steppers,
        }

    def _adc_sources(self) -> dict[int, tuple[Callable[[], float], int | None]]:
        """The Lab Master ADC's inputs: channel -> the output (V) the table wires to it,
        and its kind for the compiled sweeps (`twin.sweep_loop`; None: a Python source)."""
        arm, teach = self.arm, self.teach_arm
        outputs = {
            **{port(f"teach_arm.pot_{i}"): (partial(teach.pot_voltage, i), None) for i in range(5)},
            port("arm.gripper_pot"): (arm.gripper_pot_voltage, sweep_loop.GRIPPER_POT),
            **{
                port(f"arm.pot_{j}"): (partial(arm.pot_voltage, i), i)
                for i, j in enumerate(DC_JOINTS)
            },
        }
        sources = {}
        for c in CONNECTIONS:
            if c.sink.block == "labmaster" and c.sink.name.startswith("adc_"):
                sources[int(c.sink.name[4:])] = outputs[c.source]
        return sources

    def _live_outputs(self) -> dict:
        """The outputs held in a live buffer a reader may keep: port -> (buffer, index)."""
        dacs, lab = self.unit.interface.dac_volts, self.labmaster.dac_volts
        return {
            **{port(f"interface.dac_{j}"): (dacs, i) for i, j in enumerate(DC_JOINTS)},
            port("labmaster.dac_0"): (lab, 0),
            port("labmaster.dac_1"): (lab, 1),
        }

    def _build_scheduler(self, analog_rate_hz: float) -> None:
        """The clock and the event sources, in the order their events at one step are served."""
        self._clock = clock = events.StepClock(self._t0, self.dt)
        self._lab_procs = events.LabProcesses(clock)
        self._wrist = events.WristClock(self.unit.digital, clock)
        self._timer = events.LabMasterTimer(self.labmaster, clock)
        self._board = events.ServoBoard(self.unit.analog, self.arm, self._servo, clock)
        self._board.configure(analog_rate_hz, self._n)
        compilable = {ch: w for ch, w in self._adc_wired.items() if w[1] is not None}
        self._sweeps = sweep_loop.CompiledSweeps(
            self.labmaster, self._board, self._timer, clock, compilable, self.arm.gripper_pot
        )
        self.labmaster.on_timetable_change = self._timetable_changed
        self._tracer = events.TraceSampler(clock, self._trace_row)
        self.trace = None
        #: Every event source, in serving order (each satisfies :class:`twin.events.EventSource`).
        self.event_sources: tuple[events.EventSource, ...] = (
            self._lab_procs,
            self._wrist,
            self._timer,
            self._board,
            self._tracer,
        )
        self._others = tuple(s for s in self.event_sources if s is not self._board)

    def _timetable_changed(self) -> None:
        """The Lab Master's timetable or inputs changed: the timer's next event, and the
        compiled sweeps' plan made again when due."""
        self._timer.reschedule()
        self._sweeps.invalidate()

    # --- configuration -------------------------------------------------------------
    @property
    def board_steps(self) -> int:
        """Physics steps per analog board evaluation."""
        return self._board.steps

    def set_analog_rate(self, rate_hz: float) -> None:
        """Set the analog board's rate to ``rate_hz`` (Hz, 10 Hz up to one evaluation per
        physics step), rounded to a whole number of physics steps."""
        if not 10.0 <= float(rate_hz) <= 1.0 / self.dt + 1e-9:
            raise ValueError(f"rate_hz must be in 10..{1.0 / self.dt:g} Hz, got {rate_hz}")
        self._board.configure(rate_hz, self._n)

    @property
    def interface(self) -> InterfaceBoard:
        return self.unit.interface

    @property
    def analog(self) -> AnalogBoard:
        return self.unit.analog

    @property
    def digital(self) -> DigitalBoard:
        return self.unit.digital

    @property
    def time(self) -> float:
        """Simulated time (s) as the host sees it."""
        return self._t

    @property
    def physics_time(self) -> float:
        """Time of the physics state (s), at most one step behind :attr:`time`."""
        return self._t0 + self._n * self.dt

    # --- the receivers of the wires ------------------------------------------------
    def _on_load(self, latch: int, code: int) -> None:
        """A wrist or gripper latch loaded (the joint DACs' loads do not call here: the
        servo channels read the interface board's own ``dac_volts``)."""
        receive = self._latch_receivers.get(latch)
        if receive is not None:
            receive(code)

    def _command_wrist(self, axis: int, code: int) -> None:
        """A wrist command register loaded at the host's instant (axis 0 pitch, 1 roll)."""
        self.unit.digital.set_command(axis, code, self._t)
        self._wrist.reschedule(self._t)

    def _drive_gripper(self, code: int) -> None:
        """The gripper register loaded: the drive's voltage on the gripper motor."""
        self.arm.set_gripper_voltage(self.unit.analog.gripper_voltage(code))

    def _port_a_pins(self) -> int:
        """The byte on the 8255's port A pins: the teach arm's switches and the +5 V rail."""
        return self.teach_arm.switch_bits() | (0x80 if self.unit.powered else 0)

    # --- lab actions -----------------------------------------------------------------
    def power_on(self, aligned: bool = False) -> None:
        """Switch the controller unit on (registers cleared, wrist counters arbitrary).

        Parameters
        ----------
        aligned
            Carry out the ALIGN procedure of §7.2a at the present wrist pose (ALIGN switch
            on, codes written through the 8255, switch back to OPERATE).
        """
        unit = self.unit
        unit.powered = True
        unit.interface.power_on()
        unit.analog.power_on()
        if aligned:
            unit.digital.set_align(True)
        unit.digital.power_on(self._t)
        self.arm.set_gripper_voltage(0.0)
        self._board.restart(self._n)
        if aligned:
            angles = self.arm.joint_angles()
            codes = self.wrist_codes_of(float(angles[3]), float(angles[4]))
            ppi = self.labmaster.ppi
            ppi.write(PPI_COMMAND, STPORT_MODE_WORD)
            for latch, code in ((LATCH_PITCH, codes[0]), (LATCH_ROLL, codes[1])):
                word = (latch << 12) | code
                ppi.write_word(PPI_PORT_B, word)
                ppi.write_word(PPI_PORT_B, word | 0x8000)
                ppi.write_word(PPI_PORT_B, word)
            unit.digital.set_align(False)
        self._wrist.reschedule(self._t)

    def power_off(self) -> None:
        """Switch the controller unit off: no drive, registers and counters lost."""
        unit = self.unit
        unit.powered = False
        unit.interface.power_off()
        unit.analog.power_off()
        unit.digital.power_off()
        self.arm.set_armature_voltages(0.0, 0.0, 0.0)
        self.arm.set_gripper_voltage(0.0)
        self._wrist.stop()

    def set_align_switch(self, on: bool) -> None:
        """The front-panel ALIGN switch.

        Parameters
        ----------
        on
            True = ALIGN (the counters load their commands), False = OPERATE.
        """
        self.unit.digital.set_align(on)
        self._wrist.reschedule(self._t)

    def set_fixture(self, joint: str | None) -> None:
        """Mount or remove the identification fixture of §4.5.

        Parameters
        ----------
        joint
            A DC joint's name to mount it on, or None to remove it.
        """
        self.arm.set_fixture(joint)

    def press_esc(self) -> None:
        """The operator presses ESC on the host keyboard (read by ``Host.esc``)."""
        self.esc_pending = True

    def wrist_codes_of(self, pitch_rad: float, roll_rad: float) -> tuple[int, int]:
        """Wrist codes of wrist joint angles.

        Parameters
        ----------
        pitch_rad, roll_rad
            Joint angles (rad).

        Returns
        -------
        tuple of int
            (pitch, roll) codes, steps of the step angle above each joint's lower limit.
        """
        return self.arm.wrist_code("pitch", pitch_rad), self.arm.wrist_code("roll", roll_rad)

    def wrist_angles_of(self, pitch_code: int, roll_code: int) -> tuple[float, float]:
        """Wrist joint angles at wrist codes.

        Parameters
        ----------
        pitch_code, roll_code
            Codes (steps above each joint's lower limit).

        Returns
        -------
        tuple of float
            (pitch, roll) angles (rad).
        """
        return self.arm.wrist_angle("pitch", pitch_code), self.arm.wrist_angle("roll", roll_code)

    # --- trace ---------------------------------------------------------------------------
    def trace_names(self) -> list[str]:
        """Column names of the trace.

        Returns
        -------
        list of str
            qpos, then each DC joint's reference, pot and armature (V), the gripper's
            armature and pot (V), the six registers, the two wrist counters and the string
            tension (N).
        """
        from twin.trace import qpos_names

        names = qpos_names(self.arm.model)
        for j in DC_JOINTS:
            names += [f"{j}/reference_v", f"{j}/pot_v", f"{j}/armature_v"]
        names += ["gripper/armature_v", "gripper/pot_v"]
        names += [f"register[{i}]" for i in range(6)]
        names += ["wrist/pitch_counter", "wrist/roll_counter", "string_tension_n"]
        return names

    def _trace_row(self) -> list[float]:
        arm = self.arm
        row = arm.data.qpos.tolist()  # the same doubles as float() of each
        channels = self.unit.analog.channels
        refs = self.unit.interface.dac_volts
        for i, pot in enumerate(arm.dc_pot_voltages()):
            row += (refs[i], pot, channels[i].armature_v)
        row += (arm.gripper_voltage, arm.gripper_pot_voltage())
        row += map(float, self.unit.interface.registers)
        row += map(float, self.unit.digital.counters)
        row.append(float(arm.string_tension))
        return row

    def start_trace(self, rate_hz: float = 100.0, capacity: int = 4096):
        """Record a :class:`twin.trace.Trace` from the present step.

        Parameters
        ----------
        rate_hz
            Row rate (Hz), rounded to a whole number of physics steps per row.
        capacity
            Rows allocated at first (the trace grows as needed).

        Returns
        -------
        twin.trace.Trace
            The trace being filled (also :attr:`trace`).
        """

        from twin.trace import Trace

        if not 0.0 < float(rate_hz) <= 1.0 / self.dt + 1e-9:
            raise ValueError(f"rate_hz must be in (0, {1.0 / self.dt:g}] Hz, got {rate_hz}")
        self.trace = Trace(self.trace_names(), capacity)
        self._tracer.start(self.trace, max(1, round(1.0 / (float(rate_hz) * self.dt))), self._n)
        return self.trace

    def stop_trace(self):
        """Stop recording.

        Returns
        -------
        twin.trace.Trace or None
            The trace (kept in :attr:`trace`).
        """
        self._tracer.stop()
        return self.trace

    # --- lab-side processes ---------------------------------------------------------------
    def add_lab_process(self, process) -> None:
        """Let a lab-side process act on the twin as simulated time passes.

        A lab process is whatever acts on the twin from outside the host's door: the
        operator at the teach arm, a person pressing ESC. It is one more event source of the
        scheduler, with its own timetable: ``process.next_time(t)`` returns the next instant
        (s) after ``t`` at which it wants to act (``math.inf`` for none), and
        ``process.act(t)`` acts (sets the teach arm's pose and switches, presses a key).
        Like the boards' events it is served at the first physics step at or after its
        instant (at most ``dt`` late). It is asked for its first instant at once.

        Parameters
        ----------
        process
            An object with ``next_time(t)`` and ``act(t)`` (times in s).
        """
        self._lab_procs.add(process, self._t)

    def remove_lab_process(self, process) -> None:
        """Stop serving ``process`` (a no-op if it is not attached).

        Parameters
        ----------
        process
            A process given to :meth:`add_lab_process`.
        """
        self._lab_procs.remove(process)

    # --- the scheduler -------------------------------------------------------------------
    def advance(self, seconds: float) -> None:
        """Advance simulated time by ``seconds``, serving every event due meanwhile.

        Each pass steps the physics to the first due event and serves every source due
        at that step, in the order of :attr:`event_sources`. Where only the analog board
        is due up to the next other event (or the target), its stretch goes through
        :meth:`twin.events.ServoBoard.serve_stretch` at once (the passes would serve
        exactly those events); where the board and the Lab Master's timer are, the
        compiled sweeps serve them (:meth:`twin.sweep_loop.CompiledSweeps.serve`, which
        declines what Python must serve).

        Parameters
        ----------
        seconds
            Simulated time to let pass (s), finite and >= 0.
        """
        if type(seconds) is not float:
            seconds = float(seconds)
        if not 0.0 <= seconds < _INF:  # also refuses NaN
            raise ValueError(f"seconds must be a finite number >= 0, got {seconds}")
        t = self._t + seconds
        self._t = t
        if t < self._t_wake:
            return  # before the next physics step: every due event has been served
        n_target = int((t - self._t0) / self.dt + 1e-6)
        if n_target <= self._n:
            return
        board, analog, arm = self._board, self.unit.analog, self.arm
        # the sources other than the board, read as attributes: the check below runs at
        # every advance that crosses a step (the differential test in tests/test_system.py
        # holds it to the general pass)
        lab, wrist, timer, tracer = self._others
        while True:
            n = self._n
            if timer.next_step <= n_target and analog.powered:
                # the timer's and the board's events up to another source's in the C
                # (twin.sweep_loop); None where Python serves them
                reached = self._sweeps.serve(
                    n, min(lab.next_step, wrist.next_step, tracer.next_step, n_target + 1)
                )
                if reached is not None:
                    self._n = reached
                    continue
            nb = board.next_step
            first = min(lab.next_step, wrist.next_step, timer.next_step, tracer.next_step)
            if first > n_target and nb > n and analog.powered:
                # only the board is due up to the target: its stretch, then the steps left
                if nb <= n_target:
                    n = self._n = board.serve_stretch(n, n_target + 1)
                if n < n_target:
                    arm.step(n_target - n)
                    self._n = n_target
                break
            stop = first if first < n_target else n_target
            if n <= nb < stop and analog.powered:
                self._n = board.serve_stretch(n, stop)
                continue
            n_next = nb if nb < stop else stop
            if n_next > n:
                arm.step(n_next - n)
                self._n = n = n_next
            if self._serve_due(n) and n >= n_target:
                break
        # _wake_time() written out (a call fewer per advance that steps); after an
        # error it stays below: safe
        self._t_wake = self._t0 + (self._n + 1 - 2e-6) * self.dt

    @property
    def wake_time(self) -> float:
        """The host time (s) below which :meth:`advance` crosses no physics step and serves
        nothing: an advance that ends before it only moves the host clock."""
        return self._t_wake

    def lease(self) -> tuple[float, float, int, int, int, int, float, float]:
        """What a compiled host loop may serve itself until it hands the clock back.

        Up to the first step at which a source other than the analog board is due, an
        advance that crosses steps is :meth:`advance`'s board-only stretch:
        :meth:`twin.events.ServoBoard.serve_stretch` through the target's step, then
        ``Arm.step`` for the steps left. A compiled host loop (:mod:`twin.host_loop`) calls
        those two itself there, in the same order with the same arguments, and hands the
        clock back (:meth:`advance_from`) at the first advance that reaches that step and
        before any other Python runs.

        Returns
        -------
        tuple
            :attr:`time` and :attr:`wake_time` (s), the physics step, the first step at
            which another source is due (the present step if the board is off: nothing is
            lent), the board's next event step and its period (steps), the time of
            step 0 and the timestep (s).
        """
        board = self._board
        lab, wrist, timer, tracer = self._others
        if self.unit.analog.powered:
            free = min(lab.next_step, wrist.next_step, timer.next_step, tracer.next_step)
        else:
            free = self._n
        return (
            self._t,
            self._t_wake,
            self._n,
            free,
            board.next_step,
            board.steps,
            self._t0,
            self.dt,
        )

    def lent_stepping(self):
        """The two calls of a lent board-only stretch (see :meth:`lease`).

        Returns
        -------
        tuple
            ``ServoBoard.serve_stretch(n, stop) -> step`` and ``Arm.step(n)``.
        """
        return self._board.serve_stretch, self.arm.step

    def advance_from(
        self, t_host: float, seconds: float, n: int | None = None
    ) -> tuple[float, float, int, int, int, int, float, float]:
        """:meth:`advance` by ``seconds`` from host time ``t_host``, which a compiled host
        loop reached by advances that each ended before :attr:`wake_time`.

        A compiled host loop (:mod:`twin.host_loop`) sums its routines' costs onto the
        host clock as :meth:`advance` does (``t + seconds``, one cost at a time) for as
        long as the sum stays below :attr:`wake_time` - those advances would only have
        moved the clock - or, past it, serves the board-only stretches :meth:`lease` lends
        it; it hands the clock it reached here with the next cost. This method is then
        the clock's one writer, as :meth:`advance` is.

        Parameters
        ----------
        t_host
            The host clock the loop reached (s): at least :attr:`time`, below the wake
            time of step ``n``.
        seconds
            The next advance (s), finite and >= 0 (0 hands the clock over alone).
        n
            The physics step the loop's lent stretches reached (None: none served).

        Returns
        -------
        tuple
            :meth:`lease` afterwards.
        """
        self._take_steps(n)
        if type(t_host) is not float or not self._t <= t_host < self._t_wake:
            raise ValueError(
                f"t_host must be a float in [{self._t}, {self._t_wake}) s (the host clock "
                f"up to the next physics step), got {t_host!r}"
            )
        self._t = t_host
        self.advance(seconds)
        return self.lease()

    def return_lease(self, t_host: float, n: int, wake: float) -> None:
        """The clock, step and wake time a compiled host loop had when an error stopped
        its lent stretch: as :meth:`advance` leaves them when a step raises (the wake time
        of the last advance that ended, at or below step ``n``'s: safe).

        Parameters
        ----------
        t_host
            The host clock (s), at least :attr:`time`.
        n
            The physics step reached.
        wake
            The loop's wake time (s), at most step ``n``'s.
        """
        if type(t_host) is not float or not t_host >= self._t:
            raise ValueError(f"t_host must be a float >= {self._t} s, got {t_host!r}")
        self._take_steps(n)
        if not wake <= self._t_wake:
            raise ValueError(f"wake must be at most {self._t_wake} s, got {wake!r}")
        self._t, self._t_wake = t_host, float(wake)

    def _take_steps(self, n: int | None) -> None:
        """Take back the step a lent stretch reached (``n``, None for none)."""
        if n is None:
            return
        if type(n) is not int or n < self._n:
            raise ValueError(f"n must be a physics step >= {self._n}, got {n!r}")
        self._n = n
        self._t_wake = self._wake_time()

    def _wake_time(self) -> float:
        """A time (s) below which an advance crosses no physics step: ``(t - t0)/dt +
        1e-6`` stays under ``n + 1`` there by a margin of 1e-6 steps, far above the
        rounding of the division, so the early return agrees with the exact test."""
        return self._t0 + (self._n + 1 - 2e-6) * self.dt

    def _serve_due(self, n: int) -> bool:
        """Serve every source due at step ``n`` (as due when the pass began), in order.

        Returns
        -------
        bool
            Whether the advance may stop at ``n``: nothing served can have made an
            event due at ``n`` (only a source with ``reschedules_others`` can; the board's
            and the trace's next events are a whole period away), or nothing is due.
        """
        due = [s for s in self.event_sources if s.next_step <= n]
        rescheduled = False
        for source in due:
            source.fire(n)
            rescheduled = rescheduled or source.reschedules_others
        return not rescheduled or min([s.next_step for s in self.event_sources]) > n

    def advance_through(self, t: float) -> None:
        """Advance until the events due at time ``t`` have been served.

        Parameters
        ----------
        t
            Time (s), finite; the advance ends at the first physics step at or after it.
        """
        if not math.isfinite(t):
            raise ValueError(f"t must be a finite time (s), got {t}")
        t_step = self._t0 + self._clock.step_of(t) * self.dt
        self.advance(max(0.0, t_step - self._t) + 1e-12)

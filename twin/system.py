"""The whole twin: arm, controller unit, Lab Master, teach arm, one scheduler (thesis ch. 2-3).

:class:`Twin` builds the physical arm (:class:`twin.arm.Arm`), the controller unit
(interface, analog and digital boards, §3.1-3.3), the Lab Master (§2.2a) and the teach arm
(§2.4), wires their ports together, and owns the only clock: simulated time. Host software
reaches it through :attr:`Twin.host` (:class:`twin.host.Host`); lab actions that are
physical (power switch, ALIGN switch, fixture, board components, teach-arm pose) are
methods of the twin.

Wiring::

    Lab Master 8255 ports B/C ──word──▶ interface board ──latches──▶ DAC volts (0, 2, 4)
                                                        ├─ latch 3/1 ─▶ digital board ─▶ steppers
                                                        └─ latch 5 ───▶ gripper drive ─▶ motor
    DAC volts, arm pot volts ──▶ analog board (every k physics steps) ──▶ armature volts
    arm pots 6-8, gripper pot 5, teach pots 0-4 ──▶ Lab Master ADC
    GRIP, MEM, +5 V rail ──▶ 8255 port A bits 0, 1, 7

Scheduler. Time advances in whole physics steps (``Arm.dt``); the host's own clock
(:attr:`Twin.time`) keeps the exact sum of its modelled costs, and the physics follows it
to the last whole step. Events come from five sources, each with its own rate or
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
phase (docs/thesis-notes.md#board-rate; tests/test_system.py compares the elbow's rise at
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
from collections.abc import Callable
from pathlib import Path

from thesis import DC_JOINTS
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

__all__ = [
    "ControllerUnit",
    "Twin",
    "DEFAULT_ANALOG_RATE_HZ",
]

#: The analog board's default evaluation rate (Hz), see "Board rate" above.
DEFAULT_ANALOG_RATE_HZ = 500.0
_NEVER = 1 << 62
_INF = math.inf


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

        self.arm = Arm(model_path, fixture=fixture, model=model)
        self.dt = float(self.arm.dt)
        self._t0 = float(self.arm.time)
        self._n = 0  # physics steps since construction
        self._t = self._t0  # host time (s)

        jrange = self.arm.joint_range
        self.joint_ranges_rad = [jrange(n) for n in DC_JOINTS]
        self.wrist_code0_rad = (jrange("pitch")[0], jrange("roll")[0])

        self.unit = ControllerUnit(
            InterfaceBoard(on_load=self._on_load, report_dac_loads=False),
            AnalogBoard(rate_hz=analog_rate_hz),
            DigitalBoard(on_step=self._on_step, seed=seed, hazards=wrist_hazards),
        )
        self.teach_arm = TeachArm(
            self.joint_ranges_rad,
            self.wrist_code0_rad,
            step_rad=self.arm.step_angle_rad,
            pot_span_v=self.arm.pot_span_v,
            reference_codes=self.arm.wrist_reference_codes(),
        )
        arm = self.arm
        self.labmaster = LabMaster(
            sources={
                0: lambda: self.teach_arm.pot_voltage(0),
                1: lambda: self.teach_arm.pot_voltage(1),
                2: lambda: self.teach_arm.pot_voltage(2),
                3: lambda: self.teach_arm.pot_voltage(3),
                4: lambda: self.teach_arm.pot_voltage(4),
                5: arm.gripper_pot_voltage,
                6: lambda: arm.pot_voltage(0),
                7: lambda: arm.pot_voltage(1),
                8: lambda: arm.pot_voltage(2),
            },
            port_a_pins=self._port_a_pins,
            on_ppi_output=self.unit.interface.apply_word,
            on_timetable_change=self._lab_timetable_changed,
        )
        # what a board event uses, fetched once (none of these objects is ever replaced)
        self._servo = self.unit.analog.servo_function(
            self.unit.interface.dac_volts, self.labmaster.dac_volts
        )
        self._servo_run = self.arm.servo_stepper(self._servo)  # Arm.step_servo, bound
        self._configure_board_rate(analog_rate_hz)
        self._nd = self._nl = _NEVER
        self._dig_time = self._lab_time = math.inf
        self.trace = None
        self._trace_every = 0
        self._trace_next = _NEVER  # the physics step of the next trace row (none: not tracing)
        self._trace_fn: Callable[[], list[float]] | None = None
        self.esc_pending = False
        self.beeps: list[tuple[float, float]] = []
        self._lab_procs: list[list] = []  # [physics-step index of next act, process]
        self._nh = _NEVER
        self.host = Host(self, costs=host_costs)
        if powered:
            self.power_on(aligned=aligned)
        elif aligned:
            raise ValueError("aligned=True needs powered=True (ALIGN is done with power on)")

    # --- event times (kept with their physics-step index) ---------------------------
    @property
    def _dig_t(self) -> float:
        return self._dig_time

    @_dig_t.setter
    def _dig_t(self, t: float) -> None:
        self._dig_time = t
        self._nd = self._step_of(t)

    @property
    def _lab_t(self) -> float:
        return self._lab_time

    @_lab_t.setter
    def _lab_t(self, t: float) -> None:
        self._lab_time = t
        self._nl = self._step_of(t)

    # --- configuration -------------------------------------------------------------
    def _configure_board_rate(self, rate_hz: float) -> None:
        k = max(1, round(1.0 / (float(rate_hz) * self.dt)))
        self.board_steps = k
        self.unit.analog.set_rate(1.0 / (k * self.dt))
        self._board_next = self._n + k

    def set_analog_rate(self, rate_hz: float) -> None:
        """Analog board rate (Hz), rounded to a whole number of physics steps."""
        if not 10.0 <= float(rate_hz) <= 1.0 / self.dt + 1e-9:
            raise ValueError(f"rate_hz must be in 10..{1.0 / self.dt:g} Hz, got {rate_hz}")
        self._configure_board_rate(rate_hz)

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

    # --- wiring callbacks ----------------------------------------------------------
    def _on_load(self, latch: int, code: int) -> None:
        # the joint DACs' loads do not call here: the analog board's references are the
        # interface board's own ``dac_volts``
        if latch == LATCH_PITCH:
            self.unit.digital.set_command(0, code, self._t)
            self._dig_t = self.unit.digital.next_event_time(self._t)
        elif latch == LATCH_ROLL:
            self.unit.digital.set_command(1, code, self._t)
            self._dig_t = self.unit.digital.next_event_time(self._t)
        elif latch == LATCH_GRIPPER:
            self.arm.set_gripper_voltage(self.unit.analog.gripper_voltage(code))

    def _on_step(self, dir_left: int, dir_right: int) -> None:
        self.arm.step_steppers(dir_left, dir_right)

    def _port_a_pins(self) -> int:
        return self.teach_arm.switch_bits() | (0x80 if self.unit.powered else 0)

    def _lab_timetable_changed(self) -> None:
        """The Lab Master's timetable moved (it says so itself): ask it for its next event."""
        self._lab_t = self.labmaster.next_event_time()

    # --- lab actions -----------------------------------------------------------------
    def power_on(self, aligned: bool = False) -> None:
        """Switch the controller unit on (registers cleared, wrist counters arbitrary).

        With ``aligned`` the ALIGN procedure of §7.2a is carried out at the present wrist
        pose (ALIGN switch on, codes written through the 8255, switch back to OPERATE).
        """
        unit = self.unit
        unit.powered = True
        unit.interface.power_on()
        unit.analog.power_on()
        if aligned:
            unit.digital.set_align(True)
        unit.digital.power_on(self._t)
        self.arm.set_gripper_voltage(0.0)
        self._board_next = self._n + self.board_steps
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
        self._dig_t = unit.digital.next_event_time(self._t)

    def power_off(self) -> None:
        """Switch the controller unit off: no drive, registers and counters lost."""
        unit = self.unit
        unit.powered = False
        unit.interface.power_off()
        unit.analog.power_off()
        unit.digital.power_off()
        self.arm.set_armature_voltages(0.0, 0.0, 0.0)
        self.arm.set_gripper_voltage(0.0)
        self._dig_t = math.inf

    def set_align_switch(self, on: bool) -> None:
        """The front-panel ALIGN switch: True = ALIGN (load), False = OPERATE."""
        self.unit.digital.set_align(on)
        self._dig_t = self.unit.digital.next_event_time(self._t)

    def set_fixture(self, joint: str | None) -> None:
        """Mount (joint name) or remove (None) the identification fixture of §4.5."""
        self.arm.set_fixture(joint)

    def press_esc(self) -> None:
        """The operator presses ESC on the host keyboard (read by ``Host.esc``)."""
        self.esc_pending = True

    def wrist_codes_of(self, pitch_rad: float, roll_rad: float) -> tuple[int, int]:
        """Wrist codes (pitch, roll) of wrist joint angles (rad)."""
        return self.arm.wrist_code("pitch", pitch_rad), self.arm.wrist_code("roll", roll_rad)

    def wrist_angles_of(self, pitch_code: int, roll_code: int) -> tuple[float, float]:
        """Wrist joint angles (rad) at codes (pitch, roll)."""
        return self.arm.wrist_angle("pitch", pitch_code), self.arm.wrist_angle("roll", roll_code)

    # --- trace ---------------------------------------------------------------------------
    def trace_names(self) -> list[str]:
        """Column names of the trace: qpos, references, pots, armatures, registers, tension."""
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
        row = [float(x) for x in arm.data.qpos]
        analog = self.unit.analog
        refs = self.unit.interface.dac_volts
        for i in range(3):
            row += [refs[i], arm.pot_voltage(i), analog.channels[i].armature_v]
        row += [arm.gripper_voltage, arm.gripper_pot_voltage()]
        row += [float(r) for r in self.unit.interface.registers]
        row += [float(c) for c in self.unit.digital.counters]
        row.append(float(arm.string_tension))
        return row

    def start_trace(self, rate_hz: float = 100.0, capacity: int = 4096):
        """Record a :class:`twin.trace.Trace` at ``rate_hz`` (rounded to whole steps)."""

        from twin.trace import Trace

        if not 0.0 < float(rate_hz) <= 1.0 / self.dt + 1e-9:
            raise ValueError(f"rate_hz must be in (0, {1.0 / self.dt:g}] Hz, got {rate_hz}")
        self.trace = Trace(self.trace_names(), capacity)
        self._trace_every = max(1, round(1.0 / (float(rate_hz) * self.dt)))
        self._trace_next = self._n
        return self.trace

    def stop_trace(self):
        """Stop recording; returns the trace (kept in :attr:`trace`)."""
        self._trace_every = 0
        self._trace_next = _NEVER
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
        """
        if not (
            callable(getattr(process, "next_time", None))
            and callable(getattr(process, "act", None))
        ):
            raise ValueError("a lab process needs next_time(t) and act(t) methods")
        self._lab_procs.append([self._step_of(process.next_time(self._t)), process])
        self._nh = min(p[0] for p in self._lab_procs)

    def remove_lab_process(self, process) -> None:
        """Stop serving ``process`` (a no-op if it is not attached)."""
        self._lab_procs = [p for p in self._lab_procs if p[1] is not process]
        self._nh = min((p[0] for p in self._lab_procs), default=_NEVER)

    def _serve_lab(self, n: int) -> None:
        t = self._t0 + n * self.dt
        for entry in list(self._lab_procs):
            if entry[0] <= n:
                proc = entry[1]
                proc.act(t)
                # never twice in one step: the next act is at least one step later
                entry[0] = max(n + 1, self._step_of(proc.next_time(t)))
        self._nh = min((p[0] for p in self._lab_procs), default=_NEVER)

    # --- the scheduler -------------------------------------------------------------------
    def _step_of(self, t: float) -> int:
        if t == math.inf:
            return _NEVER
        return math.ceil((t - self._t0) / self.dt - 1e-6)

    def advance(self, seconds: float) -> None:
        """Advance simulated time by ``seconds`` (>= 0), serving every board event."""
        if type(seconds) is not float:
            seconds = float(seconds)
        if not 0.0 <= seconds < _INF:  # also refuses NaN
            raise ValueError(f"seconds must be a finite number >= 0, got {seconds}")
        t = self._t + seconds
        self._t = t
        n_target = int((t - self._t0) / self.dt + 1e-6)
        if n_target <= self._n:
            return  # within the present physics step: every due event has been served
        arm = self.arm
        analog = self.unit.analog
        while True:
            n = self._n
            nb = self._board_next
            nd = self._nd
            nl = self._nl
            nt = self._trace_next
            nh = self._nh
            others = min(nd, nl, nt, nh)
            if others > n_target and nb > n and analog.powered:
                # only the board is due up to the target, at nb, nb + k, ... (a general
                # pass per event would serve exactly these): its stretch, then the steps
                # left to the target, where nothing is due
                if nb <= n_target:
                    self._serve_board_stretch(n, nb, n_target + 1)
                    n = self._n
                if n < n_target:
                    arm.step(n_target - n)
                    self._n = n_target
                return
            stop = others if others < n_target else n_target
            if n <= nb < stop and analog.powered:
                self._serve_board_stretch(n, nb, stop)
                continue
            n_next = nb if nb < stop else stop
            if n_next > n:
                arm.step(n_next - n)
                self._n = n = n_next
            served = False  # a lab process, wrist clock edge or Lab Master timer event
            if nh <= n:
                self._serve_lab(n)
                served = True
            if nd <= n:
                digital = self.unit.digital
                t_e = self._dig_time
                digital.clock_edge(t_e)
                self._dig_t = digital.next_event_time(t_e)
                served = True
            if nl <= n:
                labmaster = self.labmaster
                labmaster.timer_event(self._lab_time)
                self._lab_t = labmaster.next_event_time()
                served = True
            if nb <= n:
                if analog.powered:
                    arm.set_armature_voltages(*self._servo(*arm.dc_pot_voltages()))
                self._board_next = nb + self.board_steps
            if nt <= n:
                self.trace.append(self._t0 + n * self.dt, self._trace_row())
                self._trace_next = nt + self._trace_every
            if n >= n_target:
                # what the next pass would find: an event made due at this step by one
                # just served is served there; otherwise the advance is done. Only a lab
                # process, a clock edge or a timer event can make one due (the board's and
                # the trace's next events are a whole period away and they reschedule
                # nothing else), so after those alone there is nothing to look for.
                if not served:
                    break
                due = min(self._board_next, self._nd, self._nl, self._trace_next, self._nh)
                if due > n:
                    break

    def _serve_board_stretch(self, n: int, nb: int, stop: int) -> None:
        """Serve the board events at steps ``nb, nb + k, ...`` before step ``stop``.

        Nothing else is due before ``stop`` and a board event reschedules only the board,
        so the general pass of :meth:`advance` would serve exactly these, one per pass:
        `Arm.step_servo` (bound once, `Arm.servo_stepper`) does the same steps, pot
        readings and drive settings in one call.
        """
        k = self.board_steps
        count = (stop - 1 - nb) // k + 1
        self._servo_run(nb - n, k, count)
        last = nb + (count - 1) * k
        self._n = last
        self._board_next = last + k

    def advance_through(self, t: float) -> None:
        """Advance until the events due at time ``t`` (s, finite) have been served."""
        if not math.isfinite(t):
            raise ValueError(f"t must be a finite time (s), got {t}")
        t_step = self._t0 + self._step_of(t) * self.dt
        self.advance(max(0.0, t_step - self._t) + 1e-12)

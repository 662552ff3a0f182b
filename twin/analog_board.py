"""The analog control board: three joint servo channels and the gripper drive (thesis §3.1, ch. 5).

Blocks and ports (per DC joint, :class:`ServoChannel`)
-------------------------------------------------------
Inputs: reference voltage ``r`` (the joint DAC, §3.3b) and the joint pot voltage ``c``.
Output: the armature voltage ``v_a`` to the joint motor. Stages, in the order that
reproduces Table 5.5-5 (docs/thesis-errata.md#saturation-before-lag; eq. 5.2-2 and Fig. 5.2-1
put the saturation at the amplifier)::

    e = r - c                                   (5.2-1)
    u = clip(A·e, -Q_neg, +Q_pos)               (5.2-2)  instrumentation amp + saturation
    w = Gc(s)·u,  Gc(s) = (T1·s + 1)/(T2·s + 1)  (3.1a-2)  lag network (the two inversions
                                                           of 3.1a-1 and 3.1a-2 cancel)
    v_a = clip(w, -Q_neg, +Q_pos)               type-165 power stage, unity gain

Defaults, read from :mod:`thesis`: A of Table 5.5-1, Q of Table 5.2-2, (T1, T2) of Table
5.5-4. All are settable, like changing components on the board. Because |Gc| <= 1 with a
monotone step response for T1 <= T2, the final clip only acts for a lead network.

Discretisation: the board is evaluated at its own rate ``1/h`` by the scheduler, which
holds ``r`` and ``c`` over each interval and holds ``v_a`` until the next evaluation. The
lag network is discretised exactly for that piecewise-constant input (zero-order hold,
not bilinear): writing ``Gc = T1/T2 + (1 - T1/T2)/(T2·s + 1)`` with state ``x``,
``x[k+1] = a·x[k] + (1 - a)·u[k]``, ``a = exp(-h/T2)``, ``w[k] = (T1/T2)·u[k] +
(1 - T1/T2)·x[k]``.

Identification mode (§4.2, §4.5): the feedback path is opened and the lag network
bypassed; the drive comes from a Lab Master DAC channel through a settable gain G_id
into the saturating power stage, ``v_a = clip(G_id·v_dac, -Q_neg, +Q_pos)``. The default
G_id = 16 is an inference from the identified models' gains against the step-test
velocity constants (docs/thesis-errata.md#identification-gain-16).

Gripper drive (§3.1b, Table 3.1b-1): the 2-bit register drives the gripper motor through
two gain-10 amplifiers pulled to the rails, so the motor sees ``+V_rail``, ``-V_rail`` or
nothing. Decided by the listings (docs/thesis-errata.md#gripper-bits): value 1 (BIT0)
opens and value 2 (BIT1) closes, because GOPEN writes 1 and GCLOSE writes 2, LEARN opens
with ``DIGOUT(1,5)`` and closes with ``DIGOUT(2,5)``, and SELFADJ closes with
``DIGOUT(2,5)``: three programs that ran the arm agree, so Table 3.1b-1's column headings
are taken as swapped. 00 and 11 give no drive. Opening is positive armature voltage (the
arm's gripper pot rises as it opens).
The rail voltage defaults to 12 V (the measured op-amp saturation level, Table 5.2-2).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import thesis
from thesis import DC_JOINTS

__all__ = [
    "DC_JOINTS",
    "DEFAULT_GAINS",
    "DEFAULT_SATURATION_V",
    "DEFAULT_LAG_S",
    "DEFAULT_IDENTIFICATION_GAIN",
    "BoardServo",
    "ServoChannel",
    "GripperDrive",
    "AnalogBoard",
]

#: Table 5.5-1's gains A, body/shoulder/elbow.
DEFAULT_GAINS = tuple(thesis.AMPLIFIER_GAIN[j] for j in DC_JOINTS)
#: Table 5.2-2's saturations (+Q, |-Q|), V.
DEFAULT_SATURATION_V = tuple(
    (thesis.SATURATION_V[j].pos, thesis.SATURATION_V[j].neg) for j in DC_JOINTS
)
#: Table 5.5-4's lag networks (T1, T2), s.
DEFAULT_LAG_S = tuple((thesis.LAG_NETWORKS[j].t1_s, thesis.LAG_NETWORKS[j].t2_s) for j in DC_JOINTS)
#: The inferred identification gain G_id (docs/thesis-errata.md#identification-gain-16).
DEFAULT_IDENTIFICATION_GAIN = thesis.IDENTIFICATION_GAIN
DEFAULT_GRIPPER_RAIL_V = 12.0


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not value > 0.0 or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number > 0, got {value}")
    return value


@dataclass(slots=True)  # slots: the scheduler reads and writes these every board period
class ServoChannel:
    """One DC joint's closed-loop controller (Fig. 3.1a-1).

    Attributes are the board's components; change them with the setters so the
    discretisation is recomputed.
    """

    gain: float
    sat_pos_v: float
    sat_neg_v: float
    lag_zero_s: float
    lag_pole_s: float
    identification: bool = False
    identification_gain: float = DEFAULT_IDENTIFICATION_GAIN
    identification_dac: int = 0
    # state and signals (volts)
    lag_state_v: float = 0.0
    error_v: float = 0.0
    amplified_v: float = 0.0  # output of the saturating amplifier (after the clip)
    armature_v: float = 0.0
    _a: float = 0.0
    _r: float = 0.0
    _h: float = 0.0
    _a1: float = 1.0  # 1 - _a
    _r1: float = 1.0  # 1 - _r
    _qn: float = 0.0  # -sat_neg_v, the lower clip

    def __post_init__(self) -> None:
        self._qn = -self.sat_neg_v

    def configure_rate(self, h: float) -> None:
        """Recompute the exact discretisation for a board period.

        Parameters
        ----------
        h
            Board period (s), > 0.
        """
        self._h = _positive("board period", h)
        self._a = math.exp(-h / self.lag_pole_s)
        self._r = self.lag_zero_s / self.lag_pole_s
        self._a1 = 1.0 - self._a
        self._r1 = 1.0 - self._r

    def set_gain(self, gain: float) -> None:
        """Set the amplifier gain.

        Parameters
        ----------
        gain
            A (V/V), > 0.
        """
        self.gain = _positive("gain", gain)

    def set_lag(self, zero_s: float, pole_s: float) -> None:
        """Set the lag network (T1·s + 1)/(T2·s + 1): T1 = RC1 = ``zero_s`` and T2 = RC2 =
        ``pole_s`` (s, both > 0)."""
        self.lag_zero_s = _positive("lag zero time constant T1", zero_s)
        self.lag_pole_s = _positive("lag pole time constant T2", pole_s)
        if self._h > 0.0:
            self.configure_rate(self._h)

    def set_saturation(self, positive_v: float, negative_v: float) -> None:
        """Set the saturation magnitudes of the amplifier/power stage: Q_pos = ``positive_v``
        and Q_neg = ``negative_v`` (V, both > 0)."""
        self.sat_pos_v = _positive("positive saturation", positive_v)
        self.sat_neg_v = _positive("negative saturation magnitude", negative_v)
        self._qn = -self.sat_neg_v

    def reset(self, reference_v: float = 0.0, pot_v: float = 0.0) -> None:
        """Discharge the lag capacitor to its steady state for the given signals.

        Parameters
        ----------
        reference_v, pot_v
            Reference and pot voltages (V) held from now on.
        """
        u = min(max(self.gain * (reference_v - pot_v), -self.sat_neg_v), self.sat_pos_v)
        self.lag_state_v = u if not self.identification else 0.0
        self.armature_v = 0.0

    def update(self, reference_v: float, pot_v: float, id_dac_v: float) -> float:
        """Advance one board period.

        Parameters
        ----------
        reference_v, pot_v
            Reference and pot voltages (V), held over the period.
        id_dac_v
            The Lab Master DAC's output (V), used in identification mode.

        Returns
        -------
        float
            The armature voltage to hold (V).
        """
        qp = self.sat_pos_v
        qn = self._qn
        if self.identification:
            u = self.identification_gain * id_dac_v
            v = qp if u > qp else (qn if u < qn else u)
            self.error_v = 0.0
            self.amplified_v = v
            self.armature_v = v
            return v
        e = reference_v - pot_v
        u = self.gain * e
        u = qp if u > qp else (qn if u < qn else u)
        x = self.lag_state_v
        w = self._r * u + self._r1 * x
        self.lag_state_v = self._a * x + self._a1 * u
        v = qp if w > qp else (qn if w < qn else w)
        self.error_v = e
        self.amplified_v = u
        self.armature_v = v
        return v


class GripperDrive:
    """The gripper motor's 2-bit drive (Fig. 3.1b-1, Table 3.1b-1).

    Which bit opens: docs/thesis-errata.md#gripper-bits.
    """

    def __init__(self, rail_v: float = DEFAULT_GRIPPER_RAIL_V):
        self.rail_v = _positive("gripper rail voltage", rail_v)

    def voltage(self, register: int) -> float:
        """Motor voltage for the register's two low bits: 1 opens (+rail), 2 closes (-rail).

        Parameters
        ----------
        register
            The gripper register (latch 5); bits above 1 are ignored.

        Returns
        -------
        float
            +rail, -rail or 0 (V).
        """
        bits = register & 0x3
        if bits == 1:
            return self.rail_v
        if bits == 2:
            return -self.rail_v
        return 0.0


class BoardServo:
    """The powered board's three channel updates as one callable (`AnalogBoard.servo_function`).

    ``servo(p0, p1, p2)`` returns the three armature voltages (V) for the pot voltages
    (V), reading the references and Lab Master DAC volts from the live sequences at each
    call. `compiled_inputs` hands the same channels and sequences to the compiled loop
    (`twin.servo_loop`, docs/decisions.md#compiled-servo), which does the same arithmetic.

    Parameters
    ----------
    channels
        The board's three :class:`ServoChannel` s.
    references_v, lab_dac_v
        The joint DACs' (three) and the Lab Master DACs' (two) outputs, V: live sequences.
    """

    __slots__ = ("channels", "references_v", "lab_dac_v", "_servo")

    def __init__(
        self,
        channels: tuple[ServoChannel, ServoChannel, ServoChannel],
        references_v: Sequence[float],
        lab_dac_v: Sequence[float],
    ):
        self.channels = channels
        self.references_v = references_v
        self.lab_dac_v = lab_dac_v
        c0, c1, c2 = channels
        u0, u1, u2 = c0.update, c1.update, c2.update
        refs, dac = references_v, lab_dac_v

        def servo(p0: float, p1: float, p2: float) -> tuple[float, float, float]:
            return (
                u0(refs[0], p0, dac[c0.identification_dac]),
                u1(refs[1], p1, dac[c1.identification_dac]),
                u2(refs[2], p2, dac[c2.identification_dac]),
            )

        self._servo = servo

    def __call__(self, p0: float, p1: float, p2: float) -> tuple[float, float, float]:
        return self._servo(p0, p1, p2)

    @property
    def python(self) -> Callable[[float, float, float], tuple[float, float, float]]:
        """The Python evaluation itself (the reference loop calls it directly)."""
        return self._servo

    @property
    def compiled_inputs(self):
        """``(channels, references_v, lab_dac_v)`` for the compiled loop, or ``None``.

        ``None`` when a channel is not a plain :class:`ServoChannel` (a subclass may
        change ``update``, which the compiled loop does not model): such a board runs
        on the Python loop.
        """
        if any(type(ch) is not ServoChannel for ch in self.channels):
            return None
        return self.channels, self.references_v, self.lab_dac_v


class AnalogBoard:
    """Three :class:`ServoChannel` s and the :class:`GripperDrive`.

    Parameters
    ----------
    rate_hz
        Board evaluation rate (Hz); the scheduler calls :meth:`update` at this rate.
    """

    def __init__(self, rate_hz: float = 500.0):
        self.channels = [
            ServoChannel(
                gain=DEFAULT_GAINS[i],
                sat_pos_v=DEFAULT_SATURATION_V[i][0],
                sat_neg_v=DEFAULT_SATURATION_V[i][1],
                lag_zero_s=DEFAULT_LAG_S[i][0],
                lag_pole_s=DEFAULT_LAG_S[i][1],
            )
            for i in range(3)
        ]
        self.gripper = GripperDrive()
        self.powered = False
        self.set_rate(rate_hz)

    def set_rate(self, rate_hz: float) -> None:
        """Set the board's evaluation rate.

        Parameters
        ----------
        rate_hz
            Rate (Hz), 10..100000.
        """
        rate_hz = float(rate_hz)
        if not 10.0 <= rate_hz <= 1e5:
            raise ValueError(f"rate_hz must be in 10..100000 Hz, got {rate_hz}")
        self.rate_hz = rate_hz
        self.period_s = 1.0 / rate_hz
        for ch in self.channels:
            ch.configure_rate(self.period_s)

    def channel(self, joint: int | str) -> ServoChannel:
        """The servo channel of a joint.

        Parameters
        ----------
        joint
            Index 0..2 or name body/shoulder/elbow.

        Returns
        -------
        ServoChannel
        """
        return self.channels[_joint_index(joint)]

    def set_gain(self, joint: int | str, gain: float) -> None:
        """Change a joint's amplifier gain A.

        Parameters
        ----------
        joint
            Index 0..2 or name.
        gain
            A (V/V), > 0.
        """
        self.channel(joint).set_gain(gain)

    def set_lag(self, joint: int | str, zero_s: float, pole_s: float) -> None:
        """Change a joint's lag network (T1·s + 1)/(T2·s + 1).

        Parameters
        ----------
        joint
            Index 0..2 or name.
        zero_s, pole_s
            T1 and T2 (s), both > 0.
        """
        self.channel(joint).set_lag(zero_s, pole_s)

    def set_identification(
        self,
        joint: int | str,
        enabled: bool = True,
        *,
        dac_channel: int = 0,
        gain: float = DEFAULT_IDENTIFICATION_GAIN,
    ) -> None:
        """Open a joint's feedback path and drive it from a Lab Master DAC (§4.2, §4.5).

        Parameters
        ----------
        joint
            Index 0..2 or name.
        enabled
            Identification mode on (True) or the servo loop closed again (False).
        dac_channel
            Lab Master DAC 0 or 1.
        gain
            G_id (V/V), > 0.
        """
        if dac_channel not in (0, 1):
            raise ValueError(f"dac_channel must be 0 or 1 (Lab Master DACs), got {dac_channel}")
        ch = self.channel(joint)
        ch.identification = bool(enabled)
        ch.identification_dac = dac_channel
        ch.identification_gain = _positive("identification gain", gain)
        ch.lag_state_v = 0.0

    def power_on(self) -> None:
        """Energise the board (lag capacitors discharged)."""
        self.powered = True
        for ch in self.channels:
            ch.lag_state_v = 0.0
            ch.armature_v = 0.0

    def power_off(self) -> None:
        """De-energise: no armature voltage."""
        self.powered = False
        for ch in self.channels:
            ch.armature_v = 0.0
            ch.lag_state_v = 0.0

    def update(
        self,
        references_v: tuple[float, float, float],
        pots_v: tuple[float, float, float],
        lab_dac_v: tuple[float, float],
    ) -> tuple[float, float, float]:
        """One board period for the three joints.

        Parameters
        ----------
        references_v, pots_v
            The three joints' reference and pot voltages (V).
        lab_dac_v
            The Lab Master DACs' outputs (V).

        Returns
        -------
        tuple of float
            Armature voltages (V), zeros while the board is off.
        """
        if not self.powered:
            return (0.0, 0.0, 0.0)
        c0, c1, c2 = self.channels
        return (
            c0.update(references_v[0], pots_v[0], lab_dac_v[c0.identification_dac]),
            c1.update(references_v[1], pots_v[1], lab_dac_v[c1.identification_dac]),
            c2.update(references_v[2], pots_v[2], lab_dac_v[c2.identification_dac]),
        )

    def servo_function(
        self, references_v: Sequence[float], lab_dac_v: Sequence[float]
    ) -> BoardServo:
        """`update` of a powered board as one function of the three pot voltages.

        ``references_v`` and ``lab_dac_v`` are the live sequences the board reads (the
        interface board's joint DAC volts, the Lab Master's DAC volts), looked up at each
        call; the channels' bound ``update`` methods are fetched once (the channels are
        never replaced). For the scheduler, which calls it every board period, and for
        the compiled loop, which reads the same channels and buffers (`BoardServo`).

        Parameters
        ----------
        references_v
            The joint DACs' outputs (V), a live sequence of three.
        lab_dac_v
            The Lab Master DACs' outputs (V), a live sequence of two.

        Returns
        -------
        BoardServo
            ``servo(body, shoulder, elbow pot volts) -> armature volts`` (V), exactly
            :meth:`update` of a powered board on the buffers' present values.
        """
        return BoardServo(tuple(self.channels), references_v, lab_dac_v)

    def gripper_voltage(self, register: int) -> float:
        """Gripper motor voltage for the 2-bit register.

        Parameters
        ----------
        register
            The gripper register (latch 5).

        Returns
        -------
        float
            Volts (0 when unpowered).
        """
        return self.gripper.voltage(register) if self.powered else 0.0


def _joint_index(joint: int | str) -> int:
    if isinstance(joint, str):
        try:
            return DC_JOINTS.index(joint)
        except ValueError:
            raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}") from None
    if not 0 <= int(joint) <= 2:
        raise ValueError(f"joint must be 0..2 or one of {DC_JOINTS}, got {joint}")
    return int(joint)

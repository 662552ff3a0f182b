"""The thesis's numbers, once: R. H. Y. Lam's 1987 tables and equation constants as data.

Plain frozen data (frozen dataclasses in read-only mappings keyed by joint name), with
the section, table or equation each value comes from in its name or docstring. The rows
of the tables are written in ``thesis/tables.toml`` (one table of rows per constant,
read once at import); this module declares each table's record type and its name, and
holds the single values. It imports nothing from the project, so every layer reads it:
the analog board's defaults, the identification settings of §4.7, the reference columns
of ``tasrobot info``/``step``/``design``/``identify`` and the tests' oracles.

What the thesis prints is kept as printed; where a printed value is wrong or ambiguous
the decision is in ``docs/thesis-errata.md`` (anchors cited beside the value), and the
corrected value sits beside the printed one, named as such. Model constants that the
MJCF holds (joint ranges, pot span, the reference codes 100/150, the 0.6° wrist step)
are not here: they are read from the compiled model through ``twin.arm.Arm``. Values
that are the project's inferences rather than the thesis's are marked *inference*.
"""

from __future__ import annotations

import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

__all__ = [
    "LEARN_END_POINT_OPTIONS",
    "ADC_CHANNELS",
    "ARM_POT_CHANNELS",
    "DC_JOINTS",
    "WRIST_JOINTS",
    "JOINTS",
    "DATA_SET_FIELDS",
    "Plant",
    "PLANTS",
    "Directional",
    "SATURATION_V",
    "TABLE_5_2_1_SLOPES",
    "TABLE_5_2_1_OVERSHOOT_PCT",
    "TABLE_5_2_2_K",
    "TABLE_5_2_3_SLOPES",
    "TABLE_5_2_3_OVERSHOOT_PCT",
    "DISTURBANCE_V",
    "TABLE_5_3_1_SLOPES",
    "DeadSpace",
    "DEAD_SPACE",
    "TABLE_5_4_1_MIN_GAIN",
    "AMPLIFIER_GAIN",
    "SteadyStateError",
    "TABLE_5_5_1_ERRORS_DEG",
    "LagNetwork",
    "LAG_NETWORKS",
    "Margins",
    "TABLE_5_5_2_MARGINS",
    "TABLE_5_5_4_MARGINS",
    "SimulatedStep",
    "TABLE_5_5_3",
    "TABLE_5_5_5",
    "MeasuredStep",
    "TABLE_5_5_6",
    "PulseTF",
    "EQ_5_6_BODY_INERTIA",
    "SECTION_5_6_SAMPLE_TIME_S",
    "IdentificationSettings",
    "SECTION_4_7_SETTINGS",
    "SYSID_MAX_SAMPLES",
    "EQ_4_7_DISCRETE",
    "ContinuousModel",
    "EQ_4_7_5_CONTINUOUS",
    "EQ_4_7_CONVERSION_DT_S",
    "IDENTIFICATION_GAIN",
    "SECTION_4_7_P_DIAG_RANGE",
    "SECTION_4_7_REFINEMENT_CHANGE",
    "SECTION_4_7_LIMIT_STOPPED",
    "SmoothLimits",
    "SMOOTH_LIMITS",
    "WristPotConversion",
    "EQ_7_2B_1_PITCH",
    "EQ_7_2B_2_ROLL",
    "EQ_7_2B_2_ROLL_TEXT_CODES_PER_STEP",
    "TABLE_7_2A_1_WRIST_CODES",
    "SECTION_6_5_COMMAND_SET_S",
    "SECTION_6_5_ADD_S",
    "SECTION_6_5_MUL_S",
    "TABLE_3_1B_1_GRIPPER",
    "TABLE_3_2D_II_1",
    "TABLE_3_2D_III_2",
    "TABLE_3_2D_III_3",
    "CLOCK_3_2D_I",
    "SECTION_3_2_WRIST_LEVELS",
    "TABLE_3_3A_2_REGISTERS",
    "TABLE_7_1B_1_LATCHES",
    "TABLE_3_3B_2_DAC_V",
    "EQ_3_1A_1_STAGE_GAIN",
    "TABLE_5_2_2_MODELLED_K",
    "EQ_4_7_5A_B1_PRINTED",
    "SECTION_4_4_PRBS",
    "SECTION_4_5_AVERAGE_INERTIA_POSE",
    "FIG_4_7_1_NUMERATOR_VARIES_MORE",
    "FIG_4_7_2_DRIFT",
    "SECTION_5_1_ZEROS_SMALL",
    "SECTION_5_3_SLOPE_ACCURACY",
    "SECTION_5_3_ERROR_TOLERANCE_DEG",
    "SECTION_5_3_MIN_GAIN",
    "SECTION_5_5_NEGATIVE_STEPS_STABLE",
    "SECTION_5_5_ACTUAL_AGAINST_SIMULATED",
    "SECTION_5_6_COMPENSATOR_REDUCES_VARIATION",
    "SECTION_5_6_ELBOW_VARIATION_NEGLIGIBLE",
    "SECTION_6_2_END_CONDITIONS",
    "TABLE_6_4_1_TWO_POINT",
    "SECTION_6_5_COMMAND_COUNT",
    "SECTION_7_2A_WRIST",
    "SECTION_7_2B_LEARN",
]


def _frozen(d: dict):
    return MappingProxyType(d)


#: The rows of the thesis's tables, by constant name, then by joint (or key).
_TABLES = tomllib.loads(Path(__file__).with_name("tables.toml").read_text(encoding="utf-8"))


def _tuples(value):
    """A row read from the data file with its arrays (nested ones too) as tuples."""
    return tuple(_tuples(v) for v in value) if isinstance(value, list) else value


def _rows(name: str) -> dict:
    """The rows of table ``name`` of ``thesis/tables.toml``, by key, each a tuple.

    Parameters
    ----------
    name
        The table's constant name (``"PLANTS"``).

    Returns
    -------
    dict
        Each key's row (the record's fields in order; arrays as tuples).
    """
    return {key: _tuples(row) for key, row in _TABLES[name].items()}


def _table(name: str, make: Callable) -> MappingProxyType:
    """Table ``name`` as a read-only mapping, each row made into ``make(*row)``.

    Parameters
    ----------
    name
        As `_rows`.
    make
        The record type of the table's rows (or a function of the row's values).

    Returns
    -------
    types.MappingProxyType
        Key to record.
    """
    return _frozen({key: make(*row) for key, row in _rows(name).items()})


#: The three DC joints, in the latch/channel order of the listings (Table 7.1b-1).
DC_JOINTS: tuple[str, ...] = ("body", "shoulder", "elbow")
#: The two wrist axes driven by the steppers (§2.1b).
WRIST_JOINTS: tuple[str, ...] = ("pitch", "roll")
#: The five axes (§2.1), in the order of a LEARN data set (§7.2b).
JOINTS: tuple[str, ...] = DC_JOINTS + WRIST_JOINTS
#: The six fields of a LEARN data set: the five joints' codes and the gripper pot (§7.2b).
DATA_SET_FIELDS: tuple[str, ...] = JOINTS + ("gripper",)
#: The Lab Master's ADC channels as the listings read them (App. B's channel map).
ADC_CHANNELS = _frozen(
    {
        0: "teach body pot",
        1: "teach shoulder pot",
        2: "teach elbow pot",
        3: "teach pitch pot",
        4: "teach roll pot",
        5: "gripper motor pot",
        6: "arm body pot",
        7: "arm shoulder pot",
        8: "arm elbow pot",
    }
)
#: The manipulator's pot channel of each DC joint (App. B's channel map).
ARM_POT_CHANNELS = _frozen({"body": 6, "shoulder": 7, "elbow": 8})


# ------------------------------------------------------------------ ch. 5: the DC joints


@dataclass(frozen=True)
class Plant:
    """G(s) = k / (s (T3 s + 1)(T4 s + 1)), armature V -> pot V (eqs 5.2-9..5.2-11).

    ``k`` is the velocity constant (V/s per V, Table 5.2-2), ``t3_s``/``t4_s`` the time
    constants taken from the identified models 4.7-5a..c.
    """

    k: float
    t3_s: float
    t4_s: float


#: Eqs 5.2-9 (body), 5.2-10 (shoulder), 5.2-11 (elbow).
PLANTS = _table("PLANTS", Plant)


@dataclass(frozen=True)
class Directional:
    """One figure of a +5 V and of a -5 V step, as the tables of §5.2 and §5.3 print the
    pair (its unit in the table's name or beside it)."""

    pos: float
    neg: float


#: Table 5.2-2, "saturation voltage": +Q and the magnitude of -Q, V.
SATURATION_V = _table("SATURATION_V", Directional)

#: Table 5.2-1's linear-portion slopes, V/s.
TABLE_5_2_1_SLOPES = _table("TABLE_5_2_1_SLOPES", Directional)

#: Table 5.2-1's measured overshoots, % (the body's "- 0 %" read as 0).
TABLE_5_2_1_OVERSHOOT_PCT = _table("TABLE_5_2_1_OVERSHOOT_PCT", Directional)

#: Table 5.2-2's velocity constant of each direction, V/s per V (k = slope / Q; the
#: "average" column is the k of eqs 5.2-9..11, `PLANTS`).
TABLE_5_2_2_K = _table("TABLE_5_2_2_K", Directional)

#: Table 5.2-3 (TUTSIM simulation of eqs 5.2-9..11 with the saturations): the simulated
#: steps' linear-region slopes, V/s.
TABLE_5_2_3_SLOPES = _table("TABLE_5_2_3_SLOPES", Directional)

#: Table 5.2-3's simulated overshoots, %.
TABLE_5_2_3_OVERSHOOT_PCT = _table("TABLE_5_2_3_OVERSHOOT_PCT", Directional)

#: Table 5.3-1: gravity's equivalent disturbance voltage Vd, V (the body's axis is
#: vertical: no disturbance).
DISTURBANCE_V = _table("DISTURBANCE_V", Directional)

#: Table 5.3-1's slopes in the normal orientation, V/s, from which its Vd are "effective
#: input minus saturation" (k of eqs 5.2-10/5.2-11).
TABLE_5_3_1_SLOPES = _table("TABLE_5_3_1_SLOPES", Directional)


@dataclass(frozen=True)
class DeadSpace:
    """Table 5.4-1: dead-space voltage D, the feedback voltage over the range of motion,
    and the feedback constant Kb as printed (V/deg).

    The body's printed Kb 0.07274 is not 20/270 = 0.07407 (docs/thesis-errata.md#kb-body).
    """

    deadspace_v: float
    feedback_v: float
    range_deg: float
    kb_printed_v_per_deg: float

    @property
    def kb_v_per_deg(self) -> float:
        """Kb = feedback voltage / range of motion, V/deg (the corrected value)."""
        return self.feedback_v / self.range_deg


#: Table 5.4-1.
DEAD_SPACE = _table("DEAD_SPACE", DeadSpace)

#: Table 5.4-1's printed minimum gains for a 1° dead-space error (shoulder and elbow
#: should read 36: docs/thesis-errata.md#min-gain-36).
TABLE_5_4_1_MIN_GAIN = _frozen({"body": 62.0, "shoulder": 18.0, "elbow": 18.0})

#: Table 5.5-1: the chosen amplifier gains A.
AMPLIFIER_GAIN = _frozen({"body": 124.0, "shoulder": 70.0, "elbow": 54.0})


@dataclass(frozen=True)
class SteadyStateError:
    """Table 5.5-1's printed steady-state errors at the chosen gains, degrees."""

    deadspace_error_deg: float
    disturbance_error_deg: float
    total_error_deg: float


#: Table 5.5-1.
TABLE_5_5_1_ERRORS_DEG = _table("TABLE_5_5_1_ERRORS_DEG", SteadyStateError)


@dataclass(frozen=True)
class LagNetwork:
    """Gc(s) = (T1 s + 1)/(T2 s + 1), Table 5.5-4 (the circuit of eq. 3.1a-2)."""

    t1_s: float
    t2_s: float


#: Table 5.5-4.
LAG_NETWORKS = _table("LAG_NETWORKS", LagNetwork)


@dataclass(frozen=True)
class Margins:
    """Phase and gain margins as the thesis read them off Bode asymptotes (None: "unstable")."""

    phase_margin_deg: float | None
    gain_margin_db: float | None


def _margins(*row: float | str) -> Margins:
    """Margins from a printed row, its "unstable" entries as None."""
    return Margins(*(None if v == "unstable" else v for v in row))


#: Table 5.5-2, uncompensated, at the gains of Table 5.5-1.
TABLE_5_5_2_MARGINS = _table("TABLE_5_5_2_MARGINS", _margins)

#: Table 5.5-4, compensated.
TABLE_5_5_4_MARGINS = _table("TABLE_5_5_4_MARGINS", Margins)


@dataclass(frozen=True)
class SimulatedStep:
    """A +5 V step the thesis simulated (°/s², °/s, %, s; "%/SEC" read as °/s)."""

    acceleration_deg_s2: float
    retardation_deg_s2: float
    peak_velocity_deg_s: float
    overshoot_pct: float
    rise_time_s: float
    oscillation_time_s: float


#: Table 5.5-3, uncompensated (">" entries kept as the bound).
TABLE_5_5_3 = _table("TABLE_5_5_3", SimulatedStep)

#: Table 5.5-5, compensated.
TABLE_5_5_5 = _table("TABLE_5_5_5", SimulatedStep)


@dataclass(frozen=True)
class MeasuredStep:
    """A compensated step measured on the arm (%, s)."""

    overshoot_pct: float
    rise_time_s: float
    oscillation_time_s: float


#: Table 5.5-6.
TABLE_5_5_6 = _table("TABLE_5_5_6", MeasuredStep)


@dataclass(frozen=True)
class PulseTF:
    """A pulse transfer function: numerator and denominator in descending powers of z."""

    num: tuple[float, ...]
    den: tuple[float, ...]


#: §5.6, eqs 5.6-1 (minimum inertia) and 5.6-2 (maximum): the body, identified open loop.
EQ_5_6_BODY_INERTIA = _table("EQ_5_6_BODY_INERTIA", PulseTF)

#: Sample time of eqs 5.6-1/5.6-2 (the body's §4.7 clock).
SECTION_5_6_SAMPLE_TIME_S: float = 0.05


# ------------------------------------------------------------- ch. 4: identification


@dataclass(frozen=True)
class IdentificationSettings:
    """One §4.7 experiment: PRBS level (V), clock period (s) and the samples kept."""

    level_v: float
    clock_s: float
    samples: int


#: App. B, SYSID2: the record's arrays are ``DIMENSION PRBS(4095),Y(4095)`` and ``N=4095``,
#: one period of the 12-stage PRBS (§4.4): the most samples one experiment takes.
SYSID_MAX_SAMPLES: int = 4095

#: §4.7 (the elbow's 0.02 s clock: docs/thesis-errata.md#elbow-clock).
SECTION_4_7_SETTINGS = _table("SECTION_4_7_SETTINGS", IdentificationSettings)


@dataclass(frozen=True)
class DiscreteModel:
    """Eqs 4.7-1..3: G(z)'s numerator (z², z, 1) and its three poles."""

    num: tuple[float, float, float]
    poles: tuple[float, float, float]


#: Eqs 4.7-1 (body), 4.7-2 (shoulder), 4.7-3 (elbow).
EQ_4_7_DISCRETE = _table("EQ_4_7_DISCRETE", DiscreteModel)

#: The interval with which eqs 4.7-1..3 give eqs 4.7-5a..c, for all three joints
#: (docs/thesis-errata.md#elbow-clock).
EQ_4_7_CONVERSION_DT_S: float = 0.05


@dataclass(frozen=True)
class ContinuousModel:
    """Eqs 4.7-5a..c: (b2 s² + b1 s + b0)/(s (T3 s + 1)(T4 s + 1)) as converted.

    ``b1`` with the sign Appendix C gives (the body's printed "+" is a typo,
    docs/thesis-errata.md#appendix-c); ``k_printed`` is the printed gain, ``k_zoh`` the
    gain a ZOH-correct conversion gives (docs/thesis-errata.md#identified-k-1-over-t).
    """

    b2: float
    b1: float
    t3_s: float
    t4_s: float
    k_printed: float
    k_zoh: float


#: Eqs 4.7-5a..c (T3, T4 are those of eqs 5.2-9..11).
EQ_4_7_5_CONTINUOUS = _frozen(
    {
        j: ContinuousModel(b2, b1, PLANTS[j].t3_s, PLANTS[j].t4_s, kp, kz)
        for j, (b2, b1, kp, kz) in _rows("EQ_4_7_5_CONTINUOUS").items()
    }
)

#: *Inference*, not printed: the gain between the Lab Master DAC and the power stage in
#: the open-loop experiments of §4.2/§4.5 (``k_zoh / k`` ≈ 16 for all three joints,
#: docs/thesis-errata.md#identification-gain-16).
IDENTIFICATION_GAIN: float = 16.0

#: §4.7: "the final values of the diagonal elements of the P matrix are in the order of
#: 10^-9 to 10^-5" (body; the shoulder's and elbow's "in the same order"), in codes.
SECTION_4_7_P_DIAG_RANGE: tuple[float, float] = (1e-9, 1e-5)

#: §4.7: the steepest-descent refinement's optimum "differ[s] only by about 2 %" from the
#: least-squares estimate.
SECTION_4_7_REFINEMENT_CHANGE: float = 0.02

#: §4.7: whether the record stopped at the output limit. The elbow's was "terminated for
#: tendency to exceed its limits"; the body's ran the whole 4095; the shoulder's 3133
#: is not explained (taken as a limit stop: fewer than the 4095 requested).
SECTION_4_7_LIMIT_STOPPED = _frozen({"body": False, "shoulder": True, "elbow": True})


# ------------------------------------------------------- ch. 6, 7: trajectories and LEARN


@dataclass(frozen=True)
class SmoothLimits:
    """SMOOTH's and SELFADJ's limits (App. B), body/shoulder/elbow, joint codes/s and
    codes/s², and the wrist rate of SMOOTH's time constraint (steps/s, §6.3)."""

    v_max: tuple[float, float, float]
    v_min: tuple[float, float, float]
    a_max: tuple[float, float, float]
    a_min: tuple[float, float, float]
    wrist_steps_per_s: float


#: App. B, SMOOTH and SELFADJ.
SMOOTH_LIMITS = SmoothLimits(
    v_max=(574.0, 1140.0, 1200.0),
    v_min=(-574.0, -3280.0, -1800.0),
    a_max=(2332.0, 8497.0, 7596.0),
    a_min=(-2332.0, -11015.0, -7452.0),
    wrist_steps_per_s=20.0,
)


@dataclass(frozen=True)
class WristPotConversion:
    """Teach-arm wrist pot code -> step code, ``NINT((pot + offset) / per_step)``."""

    offset_codes: float
    codes_per_step: float


#: Eq. 7.2b-1 as LEARN and SELFADJ compute it (App. B).
EQ_7_2B_1_PITCH = WristPotConversion(offset_codes=1242.0, codes_per_step=10.23724)
#: Eq. 7.2b-2 as LEARN and SELFADJ compute it (App. B); the text prints 8.066
#: (docs/thesis-errata.md#roll-8-066).
EQ_7_2B_2_ROLL = WristPotConversion(offset_codes=1856.0, codes_per_step=8.06333)
#: Eq. 7.2b-2's divisor as the text prints it (the listings' value is used).
EQ_7_2B_2_ROLL_TEXT_CODES_PER_STEP: float = 8.066

#: §7.2b: LEARN's end-point options when the last set is not the first: keep the route
#: as taught, replace the last set by the first, append the first, or return by the same
#: route reversed.
LEARN_END_POINT_OPTIONS: tuple[str, ...] = ("ignore", "replace", "append", "reverse")

#: Table 7.2a-1: (minimum, reference, maximum) wrist codes as printed. The twin's ranges
#: come from the MJCF; roll's printed maximum 300 is not enforced
#: (docs/thesis-errata.md#wrist-ranges, #roll-max-300).
TABLE_7_2A_1_WRIST_CODES = _frozen({"pitch": (0, 100, 242), "roll": (0, 150, 300)})

#: §6.5: the 8088/8087 host's time to compute one three-joint command set, s.
SECTION_6_5_COMMAND_SET_S: float = 549e-6
#: §6.5: the 8087's time for one floating-point addition and one multiplication, s.
SECTION_6_5_ADD_S: float = 21e-6
SECTION_6_5_MUL_S: float = 24e-6


# ------------------------------------------------------- ch. 3: the controller unit

#: Table 3.1b-1: the gripper's action for each (BIT0, BIT1) as printed ("open", "close",
#: "none"); the listings drive the other way round (docs/thesis-errata.md#gripper-bits).
TABLE_3_1B_1_GRIPPER = _frozen({"00": "none", "01": "open", "10": "close", "11": "none"})

#: Table 3.2d(ii)-1: the pulse generator's (P0, P1, STEP) for each (E0, E1, CLK).
TABLE_3_2D_II_1 = _frozen(_rows("TABLE_3_2D_II_1"))

#: Table 3.2d(iii)-2: the wrist motion for each (DIRL, DIRR).
TABLE_3_2D_III_2 = _frozen(
    {
        "00": "pitch clockwise",
        "01": "roll clockwise",
        "10": "roll anticlockwise",
        "11": "pitch anticlockwise",
    }
)

#: Table 3.2d(iii)-3's defined rows, as printed: (D3 D2 D1 D0) -> (DIRL, DIRR). The row
#: ``0 0 1 1`` is printed twice, the first time for ``0 0 1 0``
#: (docs/thesis-errata.md#digital-truth-table): the data file keeps it under the key it
#: must have.
TABLE_3_2D_III_3 = _frozen(_rows("TABLE_3_2D_III_3"))


@dataclass(frozen=True)
class ClockGenerator:
    """§3.2d(i): eq. 3.2d(i)-1's components and the frequency the text gives, and §3.2d's
    clocking frequency "about 20 Hz" for the motors' working torque."""

    r3_ohm: float
    c_farad: float
    about_hz: float
    working_hz: float


#: §3.2d(i) (R3 = 22k, C = 1.5 µF, "about 22Hz"), §3.2d ("about 20Hz").
CLOCK_3_2D_I = ClockGenerator(22e3, 1.5e-6, 22.0, 20.0)


@dataclass(frozen=True)
class WristLevels:
    """§3.2: the stepper's step angle (deg) and the discrete levels a full turn needs."""

    step_deg: float
    levels_per_turn: int
    decoder_bits: int


#: §3.2: "a step angle ... 0.6°, a minimum of 600 discrete levels or a 10-bit decoder".
SECTION_3_2_WRIST_LEVELS = WristLevels(0.6, 600, 10)

#: Table 3.3a-2: the data register each decoder output (the select code C B A) enables.
TABLE_3_3A_2_REGISTERS = _frozen(
    {0: "body", 1: "pitch", 2: "shoulder", 3: "roll", 4: "elbow", 5: "gripper"}
)

#: Table 7.1b-1: the joint each latch number energises (the same map as Table 3.3a-2;
#: the listings swap pitch and roll: docs/thesis-errata.md#wrist-latches).
TABLE_7_1B_1_LATCHES = TABLE_3_3A_2_REGISTERS

#: Table 3.3b-2: two's complement code -> nominal output, V (V_REF = -10 V).
TABLE_3_3B_2_DAC_V = _frozen(
    {0x7FF: 9.99512, 0x001: 4.883e-3, 0x000: 0.0, 0xC00: -5.0, 0x800: -10.0}
)

#: Eq. 3.1a-1 evaluated: the instrumentation amplifier's gain (1 + 2/A) with R6 = A R,
#: at Table 5.5-1's A (computed from the printed equation and gains, not printed).
EQ_3_1A_1_STAGE_GAIN = _frozen({j: 1.0 + 2.0 / AMPLIFIER_GAIN[j] for j in DC_JOINTS})


# ------------------------------------------------------- chs 4, 5: printed columns and claims

#: Table 5.2-2's "modelled velocity constant, K" column (eqs 4.7-5's gains; the body's
#: 0.149 against eq. 4.7-5a's 0.141: docs/thesis-errata.md#identified-body-k).
TABLE_5_2_2_MODELLED_K = _frozen({"body": 0.149, "shoulder": 0.493, "elbow": 0.692})

#: Eq. 4.7-5a's b1 as printed (+0.01055; Appendix C gives it negative, the value kept in
#: `EQ_4_7_5_CONTINUOUS`: docs/thesis-errata.md#appendix-c).
EQ_4_7_5A_B1_PRINTED: float = 0.01055


@dataclass(frozen=True)
class PrbsFacts:
    """§4.4: a 12-stage maximal-length PRBS, its period in bits."""

    stages: int
    period: int


#: §4.4 / App. D (SYSID1): 12 stages, 2^12 - 1 bits a period.
SECTION_4_4_PRBS = PrbsFacts(12, SYSID_MAX_SAMPLES)

#: §4.5: "the links are configured so that the moment of inertia of a joint system is set
#: approximately to the average value of any likely values" (a claim: True).
SECTION_4_5_AVERAGE_INERTIA_POSE: bool = True

#: §4.7, Fig. 4.7-1: "the percentage variations of the numerator coefficients are larger
#: than that of the denominator coefficients" (the body).
FIG_4_7_1_NUMERATOR_VARIES_MORE: bool = True

#: §4.7, Fig. 4.7-2: "significant drifts in the body- and shoulder-joint cases" (the
#: elbow's none).
FIG_4_7_2_DRIFT = _frozen({"body": True, "shoulder": True, "elbow": False})

#: §5.1: eqs 5.1-2a/b do not hold exactly, so b2 and b1 "do not normally vanish" but are
#: "small" (a claim: True).
SECTION_5_1_ZEROS_SMALL: bool = True

#: §5.3 (Fig. 5.3-3): "the slopes predicted are accurate to within 8%".
SECTION_5_3_SLOPE_ACCURACY: float = 0.08

#: §5.3: "the error tolerance is selected to be about 1 degree".
SECTION_5_3_ERROR_TOLERANCE_DEG: float = 1.0

#: §5.3: the minimum gains from eq. 5.3-1 for the shoulder and the elbow.
SECTION_5_3_MIN_GAIN = _frozen({"shoulder": 13.0, "elbow": 10.0})

#: §5.5: "the actual systems are also stable in negative step responses".
SECTION_5_5_NEGATIVE_STEPS_STABLE: bool = True


@dataclass(frozen=True)
class ActualAgainstSimulated:
    """§5.5: "overall actual responses exhibit slightly less overshoots, less transient
    time, and faster response" than the simulated (Table 5.5-6 against 5.5-5)."""

    less_overshoot: bool
    less_transient_time: bool
    faster: bool


#: §5.5, after Table 5.5-6.
SECTION_5_5_ACTUAL_AGAINST_SIMULATED = ActualAgainstSimulated(True, True, True)

#: §5.6 (Figs 5.6-1, 5.6-2): for the body and the shoulder the effects of the inertia
#: variation "have been significantly reduced by the designed compensators".
SECTION_5_6_COMPENSATOR_REDUCES_VARIATION = _frozen({"body": True, "shoulder": True})

#: §5.6: the elbow's inertia variation "can be neglected".
SECTION_5_6_ELBOW_VARIATION_NEGLIGIBLE: bool = True


# ------------------------------------------------------- chs 6, 7: printed counts and claims

#: §6.2: a section's end points have zero velocity and acceleration (a claim: True).
SECTION_6_2_END_CONDITIONS: bool = True


@dataclass(frozen=True)
class TwoPointPeaks:
    """Table 6.4-1, two-point section: where its speed and acceleration peak, as a
    fraction of the section's time t2 (t2/2 and (1 - 1/sqrt(3))/2)."""

    t_vmax_fraction: float
    t_amax_fraction: float


#: Table 6.4-1's two-point column.
TABLE_6_4_1_TWO_POINT = TwoPointPeaks(0.5, 0.5 * (1.0 - 3.0**-0.5))


@dataclass(frozen=True)
class CommandCount:
    """§6.5: the operations of one three-joint command set, their 8087 times, the set's
    time, and a 30 s job's "more than 163,000" values."""

    additions: int
    multiplications: int
    addition_s: float
    multiplication_s: float
    set_s: float
    job_s: float
    values_more_than: int


#: §6.5.
SECTION_6_5_COMMAND_COUNT = CommandCount(
    9, 15, 21e-6, 24e-6, SECTION_6_5_COMMAND_SET_S, 30.0, 163000
)


@dataclass(frozen=True)
class WristFacts:
    """§7.2a: the pitch's and roll's ranges (deg) and their levels at the 0.6° step."""

    pitch_range_deg: float
    roll_range_deg: float
    pitch_levels: int
    roll_levels: int


#: §7.2a: 140° and 270°, "234 levels" and "450 levels".
SECTION_7_2A_WRIST = WristFacts(140.0, 270.0, 234, 450)


@dataclass(frozen=True)
class LearnFacts:
    """§7.2b: LEARN's data sets (the most, and the warning), and its two beeps (s)."""

    max_sets: int
    warning_sets: int
    warning_beep_s: float
    full_beep_s: float


#: §7.2b: 50 sets, a warning at 45, beeps of "about 5 seconds" and "about 10 seconds".
SECTION_7_2B_LEARN = LearnFacts(50, 45, 5.0, 10.0)

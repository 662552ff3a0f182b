"""The thesis's joint models and loop data, as labelled reference data (thesis ch. 5, §4.1-4.2).

Everything in this module is *the thesis's* data, kept in one place and labelled as such, plus
a way to build the same record from an identified model. Nothing here is computed from the
twin; :func:`joint_from_identified` takes numbers from an identification result.

Contents (thesis references; the numbers themselves are in :mod:`thesis`):

* Plants (eqs 5.2-9..5.2-11), armature voltage -> pot voltage::

      G(s) = k / (s (Ta s + 1)(Tb s + 1))

* Amplifier saturation, Table 5.2-2 (+Q / -Q), and the per-direction velocity constants
  estimated from the step tests (Table 5.2-2, columns "from +ve step", "from -ve step",
  "average") with the linear-portion slopes of Table 5.2-1.
* Dead-space voltage D, Table 5.4-1, and the feedback constant Kb = 20 V over the range of
  motion. :attr:`JointData.kb_v_per_deg` is computed from the total feedback voltage and
  range; the printed value (wrong for the body, docs/thesis-errata.md#kb-body) is kept
  beside it as :attr:`JointData.kb_printed_v_per_deg`.
* Disturbance voltage Vd, Table 5.3-1 (the body's axis is vertical: 0 V).
* Amplifier gains A, Table 5.5-1.
* Lag networks, Table 5.5-4: Gc(s) = (T1 s + 1)/(T2 s + 1). The circuit (eq 3.1a-2) is
  -(s R C1 + 1)/(s R C2 + 1); the sign inversion is absorbed by the loop wiring, so the
  models here use the non-inverting form.
* §5.6: the body's pulse transfer functions at minimum and maximum inertia (eqs 5.6-1, 5.6-2),
  identified with the same technique as ch. 4 (sample time of §4.7).

Decision (§5.6 plant scale): the §5.6 pulse transfer functions come from open-loop
identification, like 4.7-1, whose velocity constant is about 16 times the step-test value
(docs/thesis-errata.md#identification-gain-16). The §5.6 models are therefore scaled by
1/16 (:data:`IDENTIFICATION_GAIN`) before they are used as armature-voltage plants.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

import thesis
from records import Record
from thesis import DC_JOINTS

if TYPE_CHECKING:  # imported where a transfer function is made: it is slow to load
    import control

__all__ = [
    "DC_JOINTS",
    "IDENTIFICATION_GAIN",
    "SECTION_5_6_SAMPLE_TIME_S",
    "JointData",
    "thesis_joint",
    "joint_from_identified",
    "plant_tf",
    "lag_tf",
    "body_inertia_pulse_tf",
    "thesis_table_5_5_5",
    "thesis_table_5_5_6",
    "thesis_table_5_5_3",
    "thesis_table_5_5_2",
    "thesis_table_5_5_4_margins",
    "thesis_table_5_5_1",
    "thesis_table_5_4_1_min_gain",
]

#: Amplifier gain of the open-loop identification experiments (an inference, §4.2,
#: docs/thesis-errata.md#identification-gain-16).
IDENTIFICATION_GAIN: float = thesis.IDENTIFICATION_GAIN

#: Sample time of the body identification experiments (§4.7, reused for §5.6).
SECTION_5_6_SAMPLE_TIME_S: float = thesis.SECTION_5_6_SAMPLE_TIME_S


@dataclass(frozen=True)
class JointData(Record):
    """One DC joint's loop data.

    Attributes
    ----------
    name : joint name (body, shoulder, elbow).
    k : velocity constant of G(s), (V/s) per V.
    ta_s, tb_s : plant time constants, s.
    sat_pos_v, sat_neg_v : amplifier saturation, V (sat_neg_v < 0).
    deadspace_v : dead-space half-width D, V.
    vd_pos_v, vd_neg_v : disturbance voltage for positive / negative steps, V.
    feedback_v, range_deg : total feedback voltage and range of motion.
    kb_printed_v_per_deg : the feedback constant as printed in Table 5.4-1.
    gain : amplifier gain A.
    t1_s, t2_s : lag network zero and pole time constants, s.
    source : where the numbers came from ("thesis" or a description of the identification).
    wn_rad_s, zeta : set (both) for an identified plant whose two poles are complex:
        G(s) = k / (s (s²/wn² + 2 zeta s/wn + 1)); ta_s and tb_s are then NaN.
    """

    name: str
    k: float
    ta_s: float
    tb_s: float
    sat_pos_v: float
    sat_neg_v: float
    deadspace_v: float
    vd_pos_v: float
    vd_neg_v: float
    feedback_v: float
    range_deg: float
    kb_printed_v_per_deg: float
    gain: float
    t1_s: float
    t2_s: float
    source: str = "thesis"
    wn_rad_s: float | None = None
    zeta: float | None = None

    def quadratic(self) -> tuple[float, float]:
        """(p, q) of the plant's denominator s (p s² + q s + 1)."""
        if self.wn_rad_s is not None and self.zeta is not None:
            return 1.0 / self.wn_rad_s**2, 2.0 * self.zeta / self.wn_rad_s
        return self.ta_s * self.tb_s, self.ta_s + self.tb_s

    @property
    def kb_v_per_deg(self) -> float:
        """Feedback constant Kb = total feedback voltage / range of motion, V/deg."""
        return self.feedback_v / self.range_deg

    def plant(self) -> control.TransferFunction:
        """G(s) = k / (s (Ta s + 1)(Tb s + 1)) (or the complex-pole form), armature V -> pot V."""
        import control

        p, q = self.quadratic()
        if not (self.k > 0 and p >= 0 and q > 0):
            raise ValueError(f"plant needs k > 0 and stable poles, got k={self.k}, p={p}, q={q}")
        return control.tf([self.k], [p, q, 1.0, 0.0])

    def lag(self) -> control.TransferFunction:
        """Gc(s) = (T1 s + 1) / (T2 s + 1)."""
        return lag_tf(self.t1_s, self.t2_s)

    def with_(self, **changes: Any) -> JointData:
        """A copy with fields replaced (e.g. ``gain=100``)."""
        return replace(self, **changes)

    derived = ("kb_v_per_deg",)


def _thesis_joint_data(joint: str) -> JointData:
    plant, sat = thesis.PLANTS[joint], thesis.SATURATION_V[joint]
    vd, ds, lag = thesis.DISTURBANCE_V[joint], thesis.DEAD_SPACE[joint], thesis.LAG_NETWORKS[joint]
    return JointData(
        name=joint,
        k=plant.k,
        ta_s=plant.t3_s,
        tb_s=plant.t4_s,
        sat_pos_v=sat.pos,
        sat_neg_v=-sat.neg,
        deadspace_v=ds.deadspace_v,
        vd_pos_v=vd.pos,
        vd_neg_v=vd.neg,
        feedback_v=ds.feedback_v,
        range_deg=ds.range_deg,
        kb_printed_v_per_deg=ds.kb_printed_v_per_deg,
        gain=thesis.AMPLIFIER_GAIN[joint],
        t1_s=lag.t1_s,
        t2_s=lag.t2_s,
    )


_THESIS: dict[str, JointData] = {j: _thesis_joint_data(j) for j in DC_JOINTS}


def _check_joint(joint: str) -> str:
    if joint not in _THESIS:
        raise ValueError(f"joint must be one of {DC_JOINTS}, got {joint!r}")
    return joint


def thesis_joint(joint: str) -> JointData:
    """The thesis's data for ``joint`` (eqs 5.2-9..11, Tables 5.2-2, 5.3-1, 5.4-1, 5.5-1, 5.5-4)."""
    return _THESIS[_check_joint(joint)]


def plant_tf(k: float, ta_s: float, tb_s: float) -> control.TransferFunction:
    """k / (s (Ta s + 1)(Tb s + 1)) as a python-control transfer function."""
    if not k > 0:
        raise ValueError(f"k must be > 0, got {k}")
    if ta_s < 0 or tb_s < 0:
        raise ValueError(f"ta_s and tb_s must be >= 0, got {ta_s}, {tb_s}")
    den = np.polymul(np.polymul([ta_s, 1.0], [tb_s, 1.0]), [1.0, 0.0])
    import control

    return control.tf([k], den)


def lag_tf(t1_s: float, t2_s: float) -> control.TransferFunction:
    """(T1 s + 1)/(T2 s + 1); T1 = T2 = 0 gives the uncompensated unity network."""
    if t1_s < 0 or t2_s < 0:
        raise ValueError(f"T1 and T2 must be >= 0, got T1={t1_s}, T2={t2_s}")
    import control

    return control.tf([t1_s, 1.0], [t2_s, 1.0])


def joint_from_identified(
    joint: str,
    k: float,
    ta_s: float = float("nan"),
    tb_s: float = float("nan"),
    *,
    wn_rad_s: float | None = None,
    zeta: float | None = None,
    source: str = "identified",
    **overrides: float,
) -> JointData:
    """The same record built from an identified plant k/(s(Ta s+1)(Tb s+1)), or, with
    ``wn_rad_s`` and ``zeta``, k/(s(s²/wn² + 2 zeta s/wn + 1)).

    The non-linear data (saturation, dead-space, disturbance), the feedback constant, the gain
    and the lag network default to the thesis's and can be overridden by keyword (any
    :class:`JointData` field).
    """
    base = thesis_joint(joint)
    if (wn_rad_s is None) != (zeta is None):
        raise ValueError("give both wn_rad_s and zeta, or neither")
    if wn_rad_s is None:
        plant_tf(k, ta_s, tb_s)  # validates
    elif not (wn_rad_s > 0 and zeta > 0):
        raise ValueError(f"wn_rad_s and zeta must be > 0, got {wn_rad_s}, {zeta}")
    out = replace(
        base,
        k=float(k),
        ta_s=float(ta_s),
        tb_s=float(tb_s),
        source=source,
        wn_rad_s=None if wn_rad_s is None else float(wn_rad_s),
        zeta=None if zeta is None else float(zeta),
        **overrides,
    )
    out.plant()  # validates
    return out


def body_inertia_pulse_tf(which: str, *, scaled: bool = True) -> control.TransferFunction:
    """The body's §5.6 pulse transfer function at ``which`` = "min" or "max" inertia.

    With ``scaled`` (default) the identification amplifier gain is divided out (see the module
    docstring), giving an armature-voltage -> pot-voltage plant comparable with eq 5.2-9.
    """
    if which not in thesis.EQ_5_6_BODY_INERTIA:
        raise ValueError(f"which must be 'min' or 'max', got {which!r}")
    z = thesis.EQ_5_6_BODY_INERTIA[which]
    scale = 1.0 / IDENTIFICATION_GAIN if scaled else 1.0
    import control

    return control.tf(np.asarray(z.num) * scale, list(z.den), SECTION_5_6_SAMPLE_TIME_S)


# ---------------------------------------------------------------- reference tables (thesis's)


def _table(rows) -> dict[str, dict]:
    return {j: asdict(row) for j, row in rows.items()}


def thesis_table_5_5_5() -> dict[str, dict[str, float]]:
    """Table 5.5-5, the thesis's simulated compensated +5 V steps (°/s, °/s², %, s)."""
    return _table(thesis.TABLE_5_5_5)


def thesis_table_5_5_6() -> dict[str, dict[str, float]]:
    """Table 5.5-6, the thesis's measured compensated steps."""
    return _table(thesis.TABLE_5_5_6)


def thesis_table_5_5_3() -> dict[str, dict[str, float]]:
    """Table 5.5-3, the thesis's simulated uncompensated +5 V steps (">" entries as bounds)."""
    return _table(thesis.TABLE_5_5_3)


def thesis_table_5_5_2() -> dict[str, dict[str, float | None]]:
    """Table 5.5-2, uncompensated margins read by the thesis (shoulder: "unstable", None)."""
    return _table(thesis.TABLE_5_5_2_MARGINS)


def thesis_table_5_5_4_margins() -> dict[str, dict[str, float]]:
    """Table 5.5-4, compensated margins read by the thesis."""
    return _table(thesis.TABLE_5_5_4_MARGINS)


def thesis_table_5_5_1() -> dict[str, dict[str, float]]:
    """Table 5.5-1, the printed steady-state errors in degrees at the chosen gains."""
    return _table(thesis.TABLE_5_5_1_ERRORS_DEG)


def thesis_table_5_4_1_min_gain() -> dict[str, float]:
    """Table 5.4-1's printed minimum gains for 1 degree (docs/thesis-errata.md#min-gain-36)."""
    return dict(thesis.TABLE_5_4_1_MIN_GAIN)

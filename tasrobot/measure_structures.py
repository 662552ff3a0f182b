"""Measurement topic ``structures``: the OE grid's choice on the twin's frictionless joints
(§4.3, §4.7).

For each DC joint, :data:`ROTATIONS` runs of SYSID2 at a :data:`CLOCK_S` clock and
:data:`SAMPLES` samples on its frictionless MJCF (each PRBS rotation validated on the
next, as ``tasrobot structures --grid oe`` does; the shoulder with ``--offset``,
docs/decisions.md#zoh-order-selection): how often the grid of ZOH structures chooses
the true OE(3,3,1) and three poles, and what decides it (docs/decisions.md#oe-increments):
the t-ratio of ZOH sampling's first numerator term b1 in OE(3,3,1)'s fit, the MDL gap
by which OE(3,3,2) trails OE(3,3,1) on the increments, and the ratio of OE(3,3,1)'s
validation simulation error's mean square to its estimation loss (the drift the
increments remove). Run by ``make measurements ONLY=structures``.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import scipy.signal

__all__ = ["CLOCK_S", "COLUMNS", "ROTATIONS", "SAMPLES", "joint_row", "measure", "twin_records"]

ROTATIONS = 10
CLOCK_S = 0.01
SAMPLES = 4000
#: The joints fitted with a constant input offset (gravity's torque about the axis).
OFFSET_JOINTS = ("shoulder",)
COLUMNS = [
    "joint",
    "input offset",
    "rotations",
    "OE(3,3,1) chosen",
    "three poles chosen",
    "least b1/σ(b1)",
    "least MDL(3,3,2) − MDL(3,3,1)",
    "largest simulation mean square / estimation loss",
]


def twin_records(joint: str, rotations: int = ROTATIONS) -> list[tuple[np.ndarray, np.ndarray]]:
    """SYSID2's records of ``joint`` on its frictionless MJCF, one per PRBS rotation.

    Parameters
    ----------
    joint
        A DC joint.
    rotations
        How many records (rotations 0, 400, 800, … of the PRBS).

    Returns
    -------
    list of (numpy.ndarray, numpy.ndarray)
        Each record's input and output (DAC and ADC codes), :data:`CLOCK_S` apart.
    """
    from identification.experiment import run_experiment, thesis_settings
    from twin.modelling.altered import PlantChanges, write_altered_model
    from twin.system import Twin

    with tempfile.TemporaryDirectory() as tmp:
        path = write_altered_model(PlantChanges(joint=joint, friction=False), Path(tmp) / "f.xml")
        records = [
            run_experiment(
                Twin(model_path=path),
                thesis_settings(joint, clock_s=CLOCK_S, samples=SAMPLES, rotation=400 * i),
            )
            for i in range(rotations)
        ]
    return [(r.input_codes.astype(float), r.output_codes.astype(float)) for r in records]


def joint_row(joint: str, codes, dt: float, offset: bool) -> list:
    """The topic's row of one joint: record ``i`` fitted, record ``i + 1`` validating.

    Parameters
    ----------
    joint
        The joint's name (the row's first cell).
    codes
        Its records, ``(input, output)`` in codes, each starting at rest.
    dt
        Sampling interval (s).
    offset
        Fit each structure with a constant input offset.

    Returns
    -------
    list
        The cells of :data:`COLUMNS`.
    """
    from identification import pem, structures

    exact = poles = 0
    t_b1, gaps, drift = [], [], []
    for i, est in enumerate(codes):
        val = codes[(i + 1) % len(codes)]
        rows = structures.oe_grid(est, val, dt, offset=offset)
        best = structures.select(rows)
        exact += (best.na, best.nb, best.nk) == (3, 3, 1)
        poles += best.na == 3
        mdl = {(r.na, r.nk): r.mdl for r in rows}
        gaps.append(mdl.get((3, 2), np.inf) - mdl.get((3, 1), np.inf))
        m = pem.estimate("oe", *est, dt, nk=1, nb=3, nf=3, offset=offset)
        t_b1.append(abs(m.b[0]) / m.std[0])
        y_hat = scipy.signal.lfilter(np.r_[0.0, m.b], np.r_[1.0, m.f], val[0] + (m.offset or 0.0))
        drift.append(float(np.mean((val[1] - y_hat)[4:] ** 2)) / m.loss)
    return [
        joint,
        offset,
        len(codes),
        exact,
        poles,
        round(float(min(t_b1)), 1),
        round(float(min(gaps)), 1),
        round(max(drift), 1),
    ]


def measure(records: Callable[[str], list] = twin_records) -> list:
    """The topic's section (:class:`tasrobot.measurements.Section`).

    Parameters
    ----------
    records
        Gives a joint's records (:func:`twin_records`; a test passes its own).

    Returns
    -------
    list of tasrobot.measurements.Section
    """
    from tasrobot.measurements import Section
    from thesis import DC_JOINTS

    rows = [joint_row(j, records(j), CLOCK_S, j in OFFSET_JOINTS) for j in DC_JOINTS]
    note = (
        f"`tasrobot structures --grid oe --clock {CLOCK_S} --samples {SAMPLES}` on each "
        f"joint's frictionless MJCF, {ROTATIONS} PRBS rotations each validated on the next "
        "(the shoulder with `--offset`), MDL on the increments of the validation error "
        "([why](../decisions.md#oe-increments)): the counts of the true OE(3,3,1) and of "
        "three poles; over the rotations, OE(3,3,1)'s least b1 t-ratio, the least MDL gap "
        "to OE(3,3,2), and the largest ratio of its validation simulation error's mean "
        "square to its estimation loss."
    )
    return [Section("OE grid on the frictionless joints", note, COLUMNS, rows)]

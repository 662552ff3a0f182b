"""``tasrobot info``: each DC joint of the twin measured the thesis's way, beside the thesis.

    tasrobot info [--positions N] [--json]

Runs the bench experiments of `lab.characterise` on a fresh `twin.arm.Arm` (§4.5 fixture,
open-loop step test with the Table 5.2-2 saturation voltage, slow breakaway ramps at
``--positions`` points, pot at both ends of the range) and prints per joint the velocity
constant k, the time constants T3, T4 of the modified plant (eqs 5.2-9..11), the largest
breakaway voltage (Table 5.4-1's D), the feedback constant and the gravity disturbance
voltage at home, each beside the thesis's figure (labelled ``thesis``). A note under
the table names every figure more than 10 % from the thesis's and every row that is not
the thesis's quantity (``notes`` in ``--json``).
"""

from __future__ import annotations

from tasrobot.commands.options import add_json, check_range
from tasrobot.output import print_json

__all__ = ["HELP", "MISMATCH_REL", "add_arguments", "mismatch_notes", "run"]

_ROWS = (
    # key, label, unit, format, thesis key
    ("k", "velocity constant k", "V/s/V", "{:.4f}", "k"),
    ("T3", "time constant T3", "s", "{:.5f}", "T3"),
    ("T4", "time constant T4", "s", "{:.5f}", "T4"),
    ("breakaway_v_max", "dead-space D (max breakaway)", "V", "{:.2f}", "breakaway_v_max"),
    ("pot_v_per_deg", "feedback constant", "V/deg", "{:.5f}", "pot_v_per_deg"),
    ("pot_v_per_rad", "feedback constant", "V/rad", "{:.4f}", None),
    ("ramp_slope_v_per_s", "ramp slope under Q", "V/s", "{:.3f}", None),
    ("voltage_v", "step voltage Q", "V", "{:.2f}", None),
    ("gravity_home_v", "gravity at home (Vd)", "V", "{:+.2f}", None),
)


#: Why a row's twin figure is not the thesis's quantity, printed under the table.
_NOT_LIKE_FOR_LIKE = {
    "T3": "T3, T4 (twin) are the open-loop step's transient fit (eq. 5.2-5, from rest "
    "through the breakaway); the thesis's are identified (§4.7, eqs 4.7-5): like for "
    "like is `tasrobot identify --joint J`. Their sum, the step's lag, is compared below.",
    "gravity_home_v": "gravity at home has no thesis figure: Table 5.3-1's Vd are read in "
    "the ±5 V steps (`tasrobot calibrate --check`, `tasrobot fidelity --only 5`).",
}
#: A twin figure this far from the thesis's (relative) gets a note naming the difference.
MISMATCH_REL = 0.10


def mismatch_notes(out: dict) -> list[str]:
    """A note for every printed figure that differs from the thesis's by more than
    `MISMATCH_REL`, and for the rows that are not the thesis's quantity.

    Parameters
    ----------
    out
        Joint -> the characterisation's figures with their ``thesis`` block.

    Returns
    -------
    list of str
        The notes, in the table's order.
    """
    notes = [_NOT_LIKE_FOR_LIKE["T3"]]
    for joint, d in out.items():
        th = d["thesis"]
        for key, label, _unit, _fmt, tkey in _ROWS:
            t, v = th.get(tkey) if tkey else None, d.get(key)
            if t is None or v is None or t == 0 or abs(v - t) <= MISMATCH_REL * abs(t):
                continue
            line = (
                f"{joint} {label}: twin {v:.4g} against thesis {t:.4g} ({100 * (v - t) / t:+.0f} %)"
            )
            if key in ("T3", "T4"):
                line += (
                    f"; T3 + T4 twin {d['T3'] + d['T4']:.4g} s against thesis "
                    f"{th['T3'] + th['T4']:.4g} s"
                )
            notes.append(line)
    notes.append(_NOT_LIKE_FOR_LIKE["gravity_home_v"])
    return notes


#: The command's line in ``tasrobot --help``.
HELP = "measure each DC joint of the twin the thesis's way, beside the thesis"


def add_arguments(p) -> None:
    p.add_argument(
        "--positions",
        type=int,
        default=9,
        metavar="N",
        help="breakaway positions per joint (2..200, default 9)",
    )
    add_json(p)


def run(args) -> int:
    from lab.characterise import THESIS, measure_all
    from tasrobot.progress import Progress
    from twin.arm import DC_JOINTS, Arm

    check_range("--positions", args.positions, 2, 200)
    arm = Arm()
    total = len(DC_JOINTS) * (args.positions + 1)
    with Progress(total, "measuring joints", enabled=not args.json) as bar:
        res = measure_all(arm, positions=args.positions, progress=bar.update)
    out = {}
    for joint, m in res.items():
        d = m.to_dict()
        d["thesis"] = dict(THESIS[joint])
        out[joint] = d
    notes = mismatch_notes(out)
    if args.json:
        doc = {"timestep_s": arm.dt, **out, "notes": notes}
        print_json(doc)
        return 0
    print(f"Tasrobot0 twin, DC joints measured the thesis's way (timestep {arm.dt * 1e3:g} ms)")
    head = f"{'quantity':<30}{'unit':<8}" + "".join(
        f"{j + ' twin':>14}{j + ' thesis':>16}" for j in res
    )
    print(head)
    print("-" * len(head))
    for key, label, unit, fmt, tkey in _ROWS:
        line = f"{label:<30}{unit:<8}"
        for joint in res:
            v = out[joint][key]
            line += f"{fmt.format(v) if v is not None else '-':>14}"
            tv = out[joint]["thesis"].get(tkey) if tkey else None
            line += f"{fmt.format(tv) if tv is not None else '':>16}"
        print(line)
    for note in notes:
        print(f"note: {note}")
    return 0

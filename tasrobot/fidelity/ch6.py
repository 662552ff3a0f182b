"""Chapter 6's items: the planned sections and the command count (§6.2-§6.5, Table 6.4-1).

A section's zero end velocities and accelerations (§6.2) on a two-point and a seven-point
section planned by `controllers.trajectory.spline.plan_section`, Table 6.4-1's two-point
peaks, the example job's peaks against SMOOTH's limits (§6.3), and §6.5's arithmetic
(549 µs a command set, more than 163,000 values in a 30 s job) with the twin host's
modelled cost of one POSITN (`twin.host.HostCosts`).
"""

from __future__ import annotations

import numpy as np

import thesis
from tasrobot.fidelity import sources
from tasrobot.fidelity.item import Band, Item, item

__all__ = ["end_rates", "PARTS", "job_peaks", "two_point_peaks"]

_CLAIM = Band("equal", 0.0, "thesis", "a claim holds or not")
_CMD = "tasrobot fidelity --only 6"


def _section(n_points: int):
    from controllers.trajectory.spline import plan_section

    t = np.linspace(0.0, 1.0, n_points)
    pts = np.stack([200 + 300 * t, -100 + 250 * t**2, 50 - 400 * np.sin(2 * t)], axis=1)
    return plan_section(np.round(pts), None)


def _derivs(coef: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    p = np.polynomial.polynomial
    return p.polyval(x, p.polyder(coef)), p.polyval(x, p.polyder(coef, 2))


def end_rates(n_points: int) -> float:
    """The largest speed or acceleration at a planned section's two ends, relative to the
    section's largest.

    Parameters
    ----------
    n_points
        The section's points (2, or 5 and more).

    Returns
    -------
    float
        max(abs(v), abs(a)) at the ends over the same inside, 0 for exact end conditions.
    """
    sec = _section(n_points)
    coef = sec.real_time_coef()  # (segments, joints, 6), t in s
    dur = sec.durations_s
    ends, inside = [], []
    for k in (0, len(dur) - 1):
        x = np.array([0.0]) if k == 0 else np.array([dur[k]])
        for j in range(coef.shape[1]):
            v, a = _derivs(coef[k, j], x)
            ends += [abs(v[0]), abs(a[0])]
    for k in range(len(dur)):
        x = np.linspace(0.0, dur[k], 201)
        for j in range(coef.shape[1]):
            v, a = _derivs(coef[k, j], x)
            inside += [np.abs(v).max(), np.abs(a).max()]
    return float(max(ends) / max(inside))


def two_point_peaks() -> tuple[float, float]:
    """Where a two-point section's speed and acceleration peak, fractions of its time.

    Returns
    -------
    tuple of float
        (t_vmax / t2, t_amax / t2), the acceleration's first peak.
    """
    sec = _section(2)
    coef, t2 = sec.real_time_coef()[0, 0], float(sec.durations_s[0])
    x = np.linspace(0.0, t2, 200001)
    v, a = _derivs(coef, x)
    half = x <= 0.5 * t2
    return float(x[np.argmax(np.abs(v))] / t2), float(x[half][np.argmax(np.abs(a[half]))] / t2)


def job_peaks(job) -> np.ndarray:
    """The extreme speeds and accelerations of each DC joint over a compiled job.

    Parameters
    ----------
    job
        A compiled `controllers.trajectory.jobfile.Job`.

    Returns
    -------
    numpy.ndarray
        (3, 4): per joint the largest and the smallest speed (codes/s), the largest and
        the smallest acceleration (codes/s²).
    """
    out = np.zeros((3, 4))
    for sec in job.sections:
        for k, t_ms in enumerate(sec.times_ms):
            x = np.linspace(0.0, t_ms, 401)
            for j in range(3):
                v, a = _derivs(sec.coef[k, j], x)
                v, a = 1e3 * v, 1e6 * a
                out[j] = np.maximum(out[j], [v.max(), -v.min(), a.max(), -a.min()])
    out[:, 1] *= -1
    out[:, 3] *= -1
    return out


def _spline_items() -> list[Item]:
    tv, ta = two_point_peaks()
    band = Band("abs", 1e-4, "project", "the peak's time found on a 200,000-step grid")
    out = [
        item(
            f"ch6.s6-2.end-conditions.{n}-points",
            f"a {n}-point section starts and ends at rest (end speed and acceleration "
            f"{end_rates(n):.1e} of the section's largest)",
            "§6.2",
            "",
            "SECTION_6_2_END_CONDITIONS",
            end_rates(n) < 1e-9,
            _CLAIM,
            _CMD,
        )
        for n in (2, 7)
    ]
    out += [
        item(
            "ch6.table-6-4-1.t-vmax",
            "two-point section: time of the largest speed over the section's time",
            "Table 6.4-1",
            "",
            "TABLE_6_4_1_TWO_POINT.t_vmax_fraction",
            tv,
            band,
            _CMD,
        ),
        item(
            "ch6.table-6-4-1.t-amax",
            "two-point section: time of the largest acceleration over the section's time",
            "Table 6.4-1",
            "",
            "TABLE_6_4_1_TWO_POINT.t_amax_fraction",
            ta,
            band,
            _CMD,
        ),
    ]
    return out


def _limit_items() -> list[Item]:
    peaks, out = job_peaks(sources.example_job()), []
    band = Band("max", 1e-6, "thesis", "eq. 6.3-10 keeps every joint within its limits")
    low = Band("min", 1e-6, "thesis", "eq. 6.3-10 keeps every joint within its limits")
    for j, name in enumerate(thesis.DC_JOINTS):
        for col, field, label, unit in (
            (0, "v_max", "largest speed", "codes/s"),
            (1, "v_min", "largest speed the other way", "codes/s"),
            (2, "a_max", "largest acceleration", "codes/s²"),
            (3, "a_min", "largest retardation", "codes/s²"),
        ):
            out.append(
                item(
                    f"ch6.s6-3.{field}.{name}",
                    f"{name}: the example job's {label} within SMOOTH's limit",
                    "§6.3",
                    unit,
                    f"SMOOTH_LIMITS.{field}.{j}",
                    float(peaks[j, col]),
                    band if col in (0, 2) else low,
                    "tasrobot compile PICK.DAT --wrist K",
                )
            )
    return out


def _count_items() -> list[Item]:
    from twin.host import HostCosts

    c = thesis.SECTION_6_5_COMMAND_COUNT
    set_s = c.additions * c.addition_s + c.multiplications * c.multiplication_s
    exact = Band("abs", 1e-7, "thesis", "µs sums")
    return [
        item(
            "ch6.s6-5.set-time",
            "one command set's time from its 9 additions and 15 multiplications",
            "§6.5",
            "s",
            "SECTION_6_5_COMMAND_COUNT.set_s",
            set_s,
            exact,
            _CMD,
        ),
        item(
            "ch6.s6-5.values-in-30-s",
            "values a 30 s job computes at one three-joint set per 549 µs",
            "§6.5",
            "values",
            "SECTION_6_5_COMMAND_COUNT.values_more_than",
            3 * int(c.job_s / c.set_s),
            Band("min", 0.0, "thesis", "'more than 163,000'"),
            _CMD,
        ),
        item(
            "ch6.s6-5.twin-positn",
            "the twin host's modelled time of one three-joint POSITN",
            "§6.5",
            "s",
            "SECTION_6_5_COMMAND_SET_S",
            HostCosts().positn_s,
            exact,
            "tasrobot replay BUFFER.JOB",
        ),
    ]


#: The chapter's item groups in its order (`tasrobot.fidelity.chapter_items` runs them).
PARTS = (
    _spline_items,
    _limit_items,
    _count_items,
)

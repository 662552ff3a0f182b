"""The compiling stage: TRIM and SMOOTH (thesis §7.2c, App. B listings TRIM, INSERT, SMOOTH).

TRIM makes a recording plannable:

1. consecutive data sets with equal body, shoulder and elbow codes are reduced to the
   later one (the listing keeps the newer set, so a GRIP set taught at the position of
   the MEM set before it survives with its gripper value);
2. the cyclic flag is set when the first and last sets agree on all five joints;
3. the sets are grouped by gripper value; a group of ``g`` sets forms a section of
   ``g + 1`` points (the group and the first set after it); sections of 3 points get two
   midpoints (INSERT between the 1st/2nd and 2nd/3rd points) and sections of 4 points one
   (between the 2nd and 3rd), so every section has 2 or at least 5 points. Midpoints are
   Fortran integer halves, ``(a + b) / 2`` truncated toward zero, with the group's
   gripper value.

SMOOTH splits the trimmed sets into sections where the gripper value changes, plans each
with :func:`controllers.trajectory.spline.plan_section` (SPLINE, SORT, RENEW) and assembles the
:class:`controllers.trajectory.jobfile.Job` that BUFFER.JOB holds.

Decision: SMOOTH's listing splits on *open versus closed* (``GRIPER .NE. 0``) while TRIM
groups on the *exact* gripper value. LEARN records one opening per GRIP press, so the
two agree on every recording LEARN can make; here both split on the exact value, so a
hand-edited file with two different openings in a row gives two sections, each carrying
its own opening (GO then re-opens to the new value instead of toggling).
"""

from __future__ import annotations

import itertools
import os
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from controllers.trajectory.jobfile import (
    Job,
    JobSection,
    LearnRecording,
    read_recording,
    write_job,
    write_recording,
)
from controllers.trajectory.spline import (
    SMOOTH_LIMITS,
    WRIST_MODES,
    Limits,
    Section,
    plan_section,
)
from records import Record
from thesis import DC_JOINTS, PLANTS, SATURATION_V
from twin.labmaster import CODES_PER_VOLT
from twin.mjcf.code_ranges import code_ranges

__all__ = [
    "TrimReport",
    "trim_sets",
    "trim",
    "section_bounds",
    "smooth_sets",
    "smooth",
    "SegmentExtremes",
    "SectionOvershoot",
    "segment_extremes",
    "section_overshoots",
    "PathRangeError",
    "check_path_range",
    "follow_speed_codes_per_s",
    "peak_speed_codes_per_s",
    "motion_hazards",
]


@dataclass
class TrimReport(Record):
    """What TRIM did (its closing message)."""

    n_original: int
    n_deleted: int
    n_inserted: int
    cyclic: bool
    n_sets: int


def _fortran_half(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    s = a + b
    return np.sign(s) * (np.abs(s) // 2)


def trim_sets(sets: np.ndarray) -> tuple[np.ndarray, TrimReport]:
    """TRIM applied to ``(k, 6)`` data sets (§7.2c).

    Parameters
    ----------
    sets
        ``(k, 6)`` data sets as LEARN recorded them (codes).

    Returns
    -------
    sets, report
        The trimmed sets (repeats of a DC position removed, short sections filled with
        midpoints) and the :class:`TrimReport`.
    """
    sets = np.asarray(sets, dtype=np.int64)
    if sets.ndim != 2 or sets.shape[1] != 6:
        raise ValueError(f"sets must be a (k, 6) array; got shape {sets.shape}")
    if sets.shape[0] < 2:
        raise ValueError(f"a job needs at least 2 data sets, got {sets.shape[0]}")
    td = _drop_repeats(sets)
    n_trim = td.shape[0]
    cyclic = bool(np.array_equal(td[0, :5], td[-1, :5]))
    if n_trim < 2:
        raise ValueError("after removing repeated sets fewer than 2 remain; reteach the task")
    out, inserted = _fill_sections(td)
    result = np.array(out, dtype=np.int64)
    report = TrimReport(
        n_original=int(sets.shape[0]),
        n_deleted=int(sets.shape[0] - n_trim),
        n_inserted=inserted,
        cyclic=cyclic,
        n_sets=int(result.shape[0]),
    )
    return result, report


def _drop_repeats(sets: np.ndarray) -> np.ndarray:
    """Of each run of sets at one DC position, the last (TRIM's first pass)."""
    kept = []
    old = sets[0]
    for data in sets[1:]:
        if np.array_equal(old[:3], data[:3]):
            old = data
            continue
        kept.append(old)
        old = data
    kept.append(old)
    return np.array(kept)


def _fill_sections(td: np.ndarray) -> tuple[list[np.ndarray], int]:
    """TRIM's second pass: each section (a run at one gripper value) with at least four
    points, midpoints inserted where it has two or three; the sets and how many went in."""
    out: list[np.ndarray] = []
    inserted = 0
    last_i = td.shape[0] - 1
    j = 0
    while True:
        jbase = j
        grip = td[j, 5]
        idata = 1
        last = False
        while True:
            if td[j + 1, 5] != grip:
                break
            j += 1
            if j == last_i:
                last = True
                break
            idata += 1
        rows, added = _section_points(td, jbase, idata)
        out += rows
        inserted += added
        if last:
            break
        j += 1
        if j == last_i:
            break
    out.append(td[last_i])
    return out, inserted


def _section_points(td: np.ndarray, jbase: int, idata: int) -> tuple[list[np.ndarray], int]:
    """The sets of one section of ``idata`` points from ``jbase`` (without its end point)
    and how many midpoints were inserted."""

    def insert(j: int) -> np.ndarray:
        mid = _fortran_half(td[j, :5], td[j + 1, :5])
        return np.concatenate([mid, td[j, 5:6]])

    rows = [td[jbase]]
    if idata >= 4:
        rows.extend(td[jbase + 1 : jbase + idata])
        return rows, 0
    if idata == 3:
        return rows + [td[jbase + 1], insert(jbase + 1), td[jbase + 2]], 1
    if idata == 2:
        return rows + [insert(jbase), td[jbase + 1], insert(jbase + 1)], 2
    return rows, 0


def trim(
    path: str | os.PathLike, out: str | os.PathLike | None = None, *, overwrite: bool = False
) -> TrimReport:
    """TRIM a recording file; writes TRIM's layout to ``out`` (default: back to ``path``,
    as the listing did, which needs ``overwrite=True``)."""
    rec = read_recording(path)
    sets, report = trim_sets(rec.sets)
    target = out if out is not None else path
    write_recording(target, LearnRecording(sets, report.cyclic), overwrite=overwrite)
    return report


def section_bounds(gripper: np.ndarray) -> list[tuple[int, int]]:
    """``(first, last)`` set indices (inclusive) of each section: split at gripper changes."""
    g = np.asarray(gripper)
    bounds = []
    start = 0
    for k in range(1, g.shape[0]):
        if g[k] != g[start]:
            bounds.append((start, k))
            start = k
    if start < g.shape[0] - 1:
        bounds.append((start, g.shape[0] - 1))
    return bounds


def smooth_sets(
    sets: np.ndarray,
    *,
    cyclic: bool,
    source: str = "",
    wrist_mode: str = "K",
    limits: Limits = SMOOTH_LIMITS,
) -> tuple[Job, list[Section]]:
    """SMOOTH applied to trimmed ``(k, 6)`` sets; returns the job and the planned sections."""
    if wrist_mode not in WRIST_MODES:
        raise ValueError(f"wrist_mode must be 'K' or 'A', got {wrist_mode!r}")
    sets = np.asarray(sets, dtype=np.int64)
    if sets.ndim != 2 or sets.shape[1] != 6 or sets.shape[0] < 2:
        raise ValueError(f"sets must be a (k >= 2, 6) array; got shape {sets.shape}")
    sections: list[Section] = []
    job_sections: list[JobSection] = []
    for k, (a, b) in enumerate(section_bounds(sets[:, 5])):
        pts = sets[a : b + 1]
        try:
            plan = plan_section(pts[:, :3], pts[:, 3:5], limits=limits, wrist_mode=wrist_mode)
        except ValueError as exc:
            raise ValueError(f"section {k + 1} (sets {a + 1}..{b + 1}): {exc}") from None
        sections.append(plan)
        coef_ms = plan.real_time_coef() * 1000.0 ** -np.arange(6.0)
        wrist = pts[1:, 3:5] if wrist_mode == "K" else pts[-1:, 3:5]
        job_sections.append(
            JobSection(
                gripper=int(pts[0, 5]),
                wrist=np.array(wrist, dtype=np.int64),
                coef=coef_ms,
                times_ms=plan.durations_s * 1000.0,
            )
        )
    job = Job(
        source=source,
        fast=wrist_mode == "A",
        cyclic=bool(cyclic),
        start=sets[0, :5].copy(),
        start_grip=int(sets[0, 5] != 0),
        sections=job_sections,
    )
    return job, sections


def smooth(
    path: str | os.PathLike,
    out: str | os.PathLike | None = None,
    *,
    wrist_mode: str = "K",
    precision: str = "full",
    limits: Limits = SMOOTH_LIMITS,
    overwrite: bool = False,
) -> Job:
    """SMOOTH a TRIMmed recording file into ``out`` (default ``BUFFER.JOB`` beside it)."""
    path = Path(path)
    rec = read_recording(path)
    if rec.cyclic is None:
        raise ValueError(f"{path} has no TRIM flag line; run TRIM on it first")
    job, _ = smooth_sets(
        rec.sets, cyclic=rec.cyclic, source=path.name, wrist_mode=wrist_mode, limits=limits
    )
    target = out if out is not None else path.with_name("BUFFER.JOB")
    write_job(target, job, precision=precision, overwrite=overwrite)
    return job


class SegmentExtremes(NamedTuple):
    """The extreme positions of one joint over one planned segment (codes)."""

    low: float
    high: float
    overshoot: float  # farthest excursion beyond the segment's two end points (>= 0)
    step: float  # |end - start|


@dataclass(frozen=True)
class SectionOvershoot(Record):
    """A section's largest spline overshoot per DC joint and where its path goes."""

    section: int  # 1-based
    overshoot_codes: tuple[float, float, float]
    overshoot_pct_of_step: tuple[float | None, float | None, float | None]
    low_codes: tuple[float, float, float]
    high_codes: tuple[float, float, float]


def segment_extremes(coef: np.ndarray, duration_ms: float) -> SegmentExtremes:
    """Extremes of ``x(t) = sum coef[i] t^i`` on ``0 <= t <= duration_ms`` (exact: roots of x')."""
    c = np.trim_zeros(np.asarray(coef, dtype=float), "b")
    if c.size == 0:
        return SegmentExtremes(0.0, 0.0, 0.0, 0.0)
    poly = np.polynomial.Polynomial(c)
    ts = [0.0, float(duration_ms)]
    if c.size > 2:
        for r in poly.deriv().roots():
            if abs(r.imag) <= 1e-9 * max(1.0, abs(r.real)) and 0.0 < r.real < duration_ms:
                ts.append(float(r.real))
    xs = poly(np.array(ts))
    a, b = float(xs[0]), float(xs[1])
    lo, hi = float(xs.min()), float(xs.max())
    over = max(0.0, hi - max(a, b), min(a, b) - lo)
    return SegmentExtremes(lo, hi, over, abs(b - a))


def section_overshoots(job: Job) -> list[SectionOvershoot]:
    """Per section and DC joint, the largest overshoot of the planned splines (§6.2b).

    The quartic-cubic-quartic splines pass through every point but may swing past the
    points between them; the overshoot of a segment is how far its path goes beyond both
    of its end points, in codes and as a percentage of the segment's step (None for a
    joint that does not move in that segment).
    """
    out = []
    for k, sec in enumerate(job.sections, start=1):
        over = np.zeros(3)
        pct: list[float | None] = [None, None, None]
        low = np.full(3, np.inf)
        high = np.full(3, -np.inf)
        for s in range(sec.coef.shape[0]):
            for j in range(3):
                e = segment_extremes(sec.coef[s, j], float(sec.times_ms[s]))
                low[j], high[j] = min(low[j], e.low), max(high[j], e.high)
                if e.overshoot > over[j]:
                    over[j] = e.overshoot
                    pct[j] = 100.0 * e.overshoot / e.step if e.step > 0.5 else None
        out.append(
            SectionOvershoot(
                k, tuple(over.tolist()), tuple(pct), tuple(low.tolist()), tuple(high.tolist())
            )
        )
    return out


class PathRangeError(ValueError):
    """A planned path that leaves a joint's range (names the section and the joint)."""


def check_path_range(job: Job) -> list[SectionOvershoot]:
    """The sections' overshoots, or :class:`PathRangeError` if a path leaves a joint's range.

    The ranges are the model's (:func:`twin.mjcf.code_ranges.code_ranges`); the path is what GO
    sends with POSITN, so a code past the range would drive the joint into its stop.
    """
    ranges = code_ranges()
    report = section_overshoots(job)
    for r in report:
        for j, name in enumerate(DC_JOINTS):
            lo, hi = ranges.of(name)
            # GO sends NINT(x): a path at lo - 0.5 already rounds past the stop
            if r.low_codes[j] <= lo - 0.5 or r.high_codes[j] >= hi + 0.5:
                reach = r.low_codes[j] if r.low_codes[j] <= lo - 0.5 else r.high_codes[j]
                raise PathRangeError(
                    f"section {r.section}, {name}: the planned path reaches {reach:.1f} codes, "
                    f"outside the joint's range {lo}..{hi} (spline overshoot "
                    f"{r.overshoot_codes[j]:.1f} codes); teach points farther from the stop"
                )
    return report


def follow_speed_codes_per_s(joint: str, direction: int) -> float:
    """The fastest a DC joint can be asked to move and still follow, codes/s.

    The joint's saturated speed, ``k * Q`` (eqs 5.2-9..11's ``k`` times Table 5.2-2's
    saturation voltage in that direction: the pot's V/s with the amplifier saturated),
    in codes; or SMOOTH's own velocity limit (§6.3) where the thesis planned faster, so
    a job SMOOTH planned is never named.

    Parameters
    ----------
    joint : str
        ``body``, ``shoulder`` or ``elbow``.
    direction : int
        +1 (codes increasing) or -1.

    Returns
    -------
    float
        The speed, codes/s (> 0).
    """
    j = DC_JOINTS.index(joint)
    sat = SATURATION_V[joint].pos if direction > 0 else SATURATION_V[joint].neg
    smooth = SMOOTH_LIMITS.v_max[j] if direction > 0 else -SMOOTH_LIMITS.v_min[j]
    return max(PLANTS[joint].k * sat * CODES_PER_VOLT, smooth)


def peak_speed_codes_per_s(coef: np.ndarray, duration_ms: float) -> tuple[float, float]:
    """The largest rising and falling speed of ``x(t) = sum coef[i] t^i`` (t in ms), codes/s.

    Parameters
    ----------
    coef : ndarray
        The segment's coefficients ``C1..C6`` (codes, t in ms).
    duration_ms : float
        The segment's time, ms.

    Returns
    -------
    rising, falling : float
        The largest ``dx/dt`` and the largest ``-dx/dt`` over the segment (>= 0), codes/s.
    """
    c = np.trim_zeros(np.asarray(coef, dtype=float), "b")
    if c.size < 2:
        return 0.0, 0.0
    v = np.polynomial.Polynomial(c).deriv()
    ts = [0.0, float(duration_ms)]
    if c.size > 2:
        ts += [
            float(r.real)
            for r in v.deriv().roots()
            if abs(r.imag) <= 1e-9 * max(1.0, abs(r.real)) and 0.0 < r.real < duration_ms
        ]
    speeds = v(np.array(ts)) * 1000.0
    return max(0.0, float(speeds.max())), max(0.0, float(-speeds.min()))


#: SMOOTH plans a segment right at its velocity limit: a speed is "beyond" a limit only
#: past this relative margin (rounding of the planned coefficients, not motion).
_SPEED_TOLERANCE = 1e-3


def _too_fast(k: int, s: int, name: str, coef: np.ndarray, duration_ms: float) -> list[str]:
    """The speed hazards of one joint over one segment (section ``k``, segment ``s``)."""
    up, down = peak_speed_codes_per_s(coef, duration_ms)
    out = []
    for speed, sign in ((up, 1), (down, -1)):
        limit = follow_speed_codes_per_s(name, sign)
        if speed > limit * (1.0 + _SPEED_TOLERANCE):
            out.append(
                f"section {k} segment {s + 1}, {name}: the path moves at {speed:.4g} codes/s, "
                f"beyond the {limit:.0f} codes/s the joint can follow (saturated); the arm "
                "lags behind it"
            )
    return out


def motion_hazards(job: Job) -> list[str]:
    """What a job commands that the arm cannot do, in words (an empty list: nothing).

    * a segment whose planned speed exceeds :func:`follow_speed_codes_per_s` (the arm
      lags behind the command and arrives late, or never, at its goal);
    * a cyclic job whose last point is not its first: every cycle the path jumps from
      the end back to the start at the joint's full speed.

    Parameters
    ----------
    job : Job
        The job.

    Returns
    -------
    list of str
        One line per hazard, naming the section, segment and joint.
    """
    out = []
    for k, sec in enumerate(job.sections, start=1):
        for s, j in itertools.product(range(sec.coef.shape[0]), range(len(DC_JOINTS))):
            out += _too_fast(k, s, DC_JOINTS[j], sec.coef[s, j], float(sec.times_ms[s]))
    if job.cyclic:
        start = job.sections[0].knot_positions()[0]
        end = job.sections[-1].goal_points()[1]
        for j, name in enumerate(DC_JOINTS):
            if abs(end[j] - start[j]) >= 0.5:  # GO's NINT sends another code
                out.append(
                    f"cyclic job, {name}: the last point is {abs(end[j] - start[j]):.1f} codes "
                    "from the first; every cycle jumps back at the joint's full speed"
                )
    return out

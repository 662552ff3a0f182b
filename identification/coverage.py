"""Do the intervals hold the truth? A coverage study over PRBS rotations (§4.7).

For each plant (an MJCF path and the joint it alters, :data:`PLANTS`: body, shoulder and
elbow; motor, gear, pot span and zero, friction, payload and drive offset) and each PRBS
rotation: SYSID2 on a fresh twin of the plant at the thesis's settings for that joint,
the black-box and (optionally) the grey-box fits, and whether their 95 % intervals of k,
T3 + T4 and T3·T4 (their second-order forms, :mod:`identification.second_order`, real or
complex poles alike) hold the plant's true linear model
(:func:`twin.modelling.true_linear.linear_model_fd`, independent of any estimator: its
poles give T3 + T4 and T3·T4 whatever they are) at the pose the record was taken in (a
heavy arm sags on its servos, so the truth at ``home`` is not the truth of the record,
docs/decisions.md#identification-pose). Each run also records which black-box figures
are more than 10 % off the truth and which its warnings name
(:func:`named_figures`).
Reported per plant and overall, over all runs and over the runs whose grey-box residual
tests passed (a run they flag carries a warning), with the median relative half-width
of the intervals, so that a coverage bought with a useless width shows. Slow (a grey-box
fit per run): the measurement topic ``coverage`` (:mod:`tasrobot.measure_coverage`,
``make measurements ONLY=coverage``) keeps the study's runs; ``tests/test_coverage.py``
(marked ``slow`` and ``study``) or by hand, the runs spread over worker processes::

    .venv/bin/python -m identification.coverage --rotations 10 --workers 2 --out cov.jsonl
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from identification.experiment import thesis_settings
from identification.greybox import TIGHT_SPOT_SHARE
from identification.workflow import identify_joint
from twin.modelling.altered import PlantChanges, write_altered_model
from twin.modelling.true_linear import linear_model_fd

__all__ = [
    "PLANTS",
    "ALTERED_BODIES",
    "named_figures",
    "CoverageRun",
    "coverage_run",
    "rotations",
    "summarise",
    "summary_table",
    "Claims",
    "claims",
    "read_runs",
    "STUDY_ROTATIONS",
    "main",
]

#: Four altered bodies whose true T3 or T4 move by 30 % or more from the thesis's
#: (tests/test_coverage.py checks the move): R × 1.5 (T3), link mass × 20 (T4), rotor
#: armature × 2 (T4), and a plant with another friction — damping × 2, armature × 1.5
#: (T4) with the Coulomb level × 1.5 and the static level × 0.5 (a lower static/Coulomb
#: ratio), on which the method was not tuned.
ALTERED_BODIES = (
    PlantChanges(joint="body", resistance=1.5),
    PlantChanges(joint="body", link_mass=20.0),
    PlantChanges(joint="body", armature=2.0),
    PlantChanges(joint="body", damping=2.0, armature=1.5, coulomb=1.5, static=0.5),
)
#: The study's plants over the three DC joints, each a change nobody tuned the method
#: to: the motor (R, K), the gear, the pot's span and zero, the friction, a payload in
#: the gripper and a drive offset (:mod:`twin.drive_offset`).
PLANTS = (
    ("body R x 1.5", PlantChanges(joint="body", resistance=1.5)),
    (
        "body other friction",
        PlantChanges(joint="body", damping=2.0, armature=1.5, coulomb=1.5, static=0.5),
    ),
    ("shoulder gear x 1.3", PlantChanges(joint="shoulder", gear=1.3)),
    (
        "shoulder pot span x 0.8, zero +0.1 rad",
        PlantChanges(joint="shoulder", pot_span=0.8, pot_zero_rad=0.1),
    ),
    ("shoulder payload 0.3 kg", PlantChanges(joint="shoulder", payload_kg=0.3)),
    ("elbow K x 1.3", PlantChanges(joint="elbow", motor_constant=1.3)),
    ("body drive offset 0.2 V", PlantChanges(joint="body", drive_offset_v=0.2)),
)
PLANT_NAMES = tuple(name for name, _ in PLANTS)
KEYS = ("k", "T3_plus_T4", "T3_times_T4")
METHODS = ("blackbox", "greybox", "greybox_noise_only")
#: A black-box figure this far (relative) off the truth must be named by a warning.
WARN_BEYOND = 0.10
#: PRBS rotations per plant in the study (:func:`rotations`).
STUDY_ROTATIONS = 10


def named_figures(warnings: list[str]) -> set[str]:
    """The black-box figures (``k``, ``T3``, ``T4``, ``T3_plus_T4``, ``T3_times_T4``) the
    warnings name: "black-box k, T3+T4 unreliable: ...", "black-box k, T3, T4, T3+T4,
    T3*T4 may carry a bias ...", "black-box k low from the clipped PRBS drive ...".

    Parameters
    ----------
    warnings : list of str
        An identification's warnings.

    Returns
    -------
    set of str
        The keys named.
    """
    keys = {"k": "k", "T3": "T3", "T4": "T4", "T3+T4": "T3_plus_T4", "T3*T4": "T3_times_T4"}
    out: set[str] = set()
    for w in warnings:
        m = re.match(r"black-box ([\w+*, ]+?) (?:unreliable|may carry|low)", w)
        if m:
            out |= {keys[n] for n in m.group(1).split(", ") if n in keys}
    return out


@dataclass(frozen=True)
class CoverageRun:
    """One run: which truths each method's 95 % intervals hold, their relative
    half-widths, the relative errors, whether the grey-box residual tests flagged it,
    and the black-box figures more than ``WARN_BEYOND`` off and those its warnings name."""

    plant: int
    rotation: int
    joint_angles_rad: list
    truth: dict
    blackbox_holds: dict | None
    greybox_holds: dict | None
    greybox_noise_only_holds: dict | None
    blackbox_halfwidth: dict | None
    greybox_halfwidth: dict | None
    greybox_noise_only_halfwidth: dict | None
    blackbox_error: dict | None
    greybox_error: dict | None
    greybox_flagged: bool | None
    warnings: list
    #: Share of the record's samples in the static friction's tight spot (greybox.tight_spot).
    tight_spot_share: float | None = None
    #: Why the identification gave no model (a miss for both methods), else None.
    error: str | None = None
    joint: str = "body"
    #: Black-box figures more than ``WARN_BEYOND`` off the truth.
    blackbox_off: list = field(default_factory=list)
    #: Of those, the ones no warning names.
    blackbox_off_unwarned: list = field(default_factory=list)
    #: Each method's k, T3+T4, T3·T4 and 95 % intervals ``[value, low, high]`` (None
    #: without intervals), so that a run can be scored again against another truth.
    estimates: dict = field(default_factory=dict)


def rotations(count: int) -> list[int]:
    """The PRBS rotations of a study of ``count`` runs: 1 + 197·j."""
    return [1 + 197 * j for j in range(count)]


def _holds(so, truth: dict) -> dict | None:
    """Which truths a second-order form's (or ModelUncertainty's) intervals hold."""
    est = _estimates(so)
    if est is None or any(lo is None for _, lo, _ in est.values()):
        return None
    return {k: bool(lo <= truth[k] <= hi) for k, (_, lo, hi) in est.items()}


def _halfwidths(so) -> dict | None:
    """Relative half-widths of the 95 % intervals of :func:`_estimates`."""
    est = _estimates(so)
    if est is None or any(lo is None for _, lo, _ in est.values()):
        return None
    return {k: (hi - lo) / 2 / abs(value) for k, (value, lo, hi) in est.items()}


def _estimates(so) -> dict | None:
    """``{key: [value, low, high]}`` of a second-order form (or ModelUncertainty)."""
    if so is None:
        return None
    get = so.interval if hasattr(so, "interval") else lambda k: getattr(so, k)
    out = {}
    for k in KEYS:
        iv = get(k)
        value = getattr(so, k) if hasattr(so, "interval") else getattr(iv, "value", None)
        bounds = (None, None) if iv is None else tuple(map(float, iv.ci95))
        out[k] = [None if value is None else float(value), *bounds]
    return out


def _errors(so, truth: dict) -> dict | None:
    """Relative errors of a second-order form's k, T3+T4, T3·T4 against the truth."""
    if so is None:
        return None
    return {k: getattr(so, k) / truth[k] - 1.0 for k in KEYS}


def truth_of(model_path: str, joint: str, angles: list | None) -> dict:
    """The plant's true k, T3 + T4 and T3·T4 at a pose, from the poles of
    :func:`twin.modelling.true_linear.linear_model_fd` (real or complex).

    Parameters
    ----------
    model_path : str
        The plant's MJCF scene.
    joint : str
        The DC joint.
    angles : list of float or None
        The pose (rad, body..roll); None for the MJCF's.

    Returns
    -------
    dict
        ``k`` (pot V/s per DAC V), ``T3_plus_T4`` (s), ``T3_times_T4`` (s²), ``T3``,
        ``T4`` (s, None when complex).
    """
    lp = linear_model_fd(model_path, joint, joint_angles_rad=angles)
    p1, p2 = lp.poles
    return {
        "k": lp.k,
        "T3": lp.T3,
        "T4": lp.T4,
        "T3_plus_T4": float(np.real(-(1.0 / p1 + 1.0 / p2))),
        "T3_times_T4": float(np.real(1.0 / (p1 * p2))),
    }


def _unwarned(r, truth: dict) -> tuple[list, list]:
    """The black-box figures more than ``WARN_BEYOND`` off, and those no warning names."""
    bb = r.second_order["blackbox"]
    off = [k for k in KEYS if abs(getattr(bb, k) / truth[k] - 1.0) > WARN_BEYOND]
    named = named_figures(r.warnings())
    return off, [k for k in off if k not in named]


def coverage_run(
    model_path: str, plant: int, rotation: int, greybox: bool, joint: str = "body"
) -> CoverageRun:
    """Identify ``joint`` of ``model_path`` with PRBS rotation ``rotation``.

    Parameters
    ----------
    model_path : str
        The plant's MJCF scene.
    plant : int
        The plant's index (for the report).
    rotation : int
        The PRBS rotation (samples, 0..4094).
    greybox : bool
        Also fit the grey-box (``method="both"``).
    joint : str
        The DC joint identified.

    Returns
    -------
    CoverageRun
        Which truths each method's intervals hold and how wide they are; a refused
        record gives a run that holds nothing.
    """
    from identification.findings import greybox_residuals
    from twin.system import Twin

    settings = thesis_settings(joint, rotation=rotation)
    try:
        r = identify_joint(
            Twin(model_path=model_path),
            joint,
            settings=settings,
            step_test=False,
            method="both" if greybox else "thesis",
        )
    except ValueError as exc:  # the workflow's refusal (e.g. no real ZOH pre-image)
        return _failed_run(plant, rotation, greybox, str(exc), joint)
    angles = [float(q) for q in r.record.twin_parameters["joint_angles_rad"]]
    truth = truth_of(model_path, joint, angles)
    bb, gb = r.second_order["blackbox"], r.second_order.get("greybox")
    g = r.greybox
    forms = {"blackbox": bb, "greybox": gb, "greybox_noise_only": g and g.noise_uncertainty}
    off, unwarned = _unwarned(r, truth)
    return CoverageRun(
        plant,
        rotation,
        angles,
        truth,
        **{f"{m}_holds": _holds(so, truth) for m, so in forms.items()},
        **{f"{m}_halfwidth": _halfwidths(so) for m, so in forms.items()},
        blackbox_error=_errors(bb, truth),
        greybox_error=_errors(gb, truth),
        greybox_flagged=None if g is None else not greybox_residuals(r),
        warnings=r.warnings(),
        tight_spot_share=None if g is None or g.tight_spot is None else g.tight_spot.share,
        joint=joint,
        blackbox_off=off,
        blackbox_off_unwarned=unwarned,
        estimates={m: _estimates(so) for m, so in forms.items()},
    )


def _ran(run: dict, method: str) -> bool:
    """Did ``method`` run (a grey-box run always has its residual verdict)?"""
    return method == "blackbox" or run.get("greybox_flagged") is not None


def _failed_run(
    plant: int, rotation: int, greybox: bool, why: str, joint: str = "body"
) -> CoverageRun:
    """A run whose identification refused the record: no model, so it holds nothing
    (the grey-box counted as run and flagged, so that it is a miss there too)."""
    return CoverageRun(
        plant=plant,
        rotation=rotation,
        joint_angles_rad=[],
        truth={},
        blackbox_holds=None,
        greybox_holds=None,
        greybox_noise_only_holds=None,
        blackbox_halfwidth=None,
        greybox_halfwidth=None,
        greybox_noise_only_halfwidth=None,
        blackbox_error=None,
        greybox_error=None,
        greybox_flagged=True if greybox else None,
        warnings=[why],
        error=why,
        joint=joint,
    )


def _cover(runs: list[dict], method: str) -> dict | None:
    """Coverage over the runs ``method`` ran in; a run whose model has no intervals (its
    fit landed on complex poles) holds nothing and is counted as ``no_interval``."""
    rows = [r for r in runs if _ran(r, method)]
    if not rows:
        return None
    with_iv = [r for r in rows if r.get(f"{method}_holds")]
    out: dict = {"runs": len(rows), "no_interval": len(rows) - len(with_iv)}
    for k in KEYS:
        out[k] = sum(r[f"{method}_holds"][k] for r in with_iv) / len(rows)
        widths = [r[f"{method}_halfwidth"][k] for r in with_iv]
        out[f"{k}_median_halfwidth"] = statistics.median(widths) if widths else None
    return out


def _block(runs: list[dict]) -> dict:
    out: dict = {m: _cover(runs, m) for m in METHODS}
    out["blackbox_off"] = sum(len(r.get("blackbox_off") or []) for r in runs)
    out["blackbox_off_unwarned"] = sum(len(r.get("blackbox_off_unwarned") or []) for r in runs)
    clean = [r for r in runs if r.get("greybox_flagged") is False]
    out["greybox_unflagged"] = _cover(clean, "greybox")
    clear = [r for r in runs if (r.get("tight_spot_share") or 0.0) <= TIGHT_SPOT_SHARE]
    out["greybox_clear_of_tight_spot"] = _cover(clear, "greybox")
    return {k: v for k, v in out.items() if v is not None}


def summarise(runs: list[dict]) -> dict:
    """Coverage per method (fraction of runs whose intervals hold each truth) and the
    median relative half-width, overall and per plant; the grey-box also over the runs
    its residual tests did not flag (``greybox_unflagged``) and over the records that
    stayed out of the static friction's tight spot, which the grey-box leaves out
    (``greybox_clear_of_tight_spot``: the runs without the tight-spot warning)."""
    plants = sorted({r["plant"] for r in runs})
    out = _block(runs)
    out["per_plant"] = {p: _block([r for r in runs if r["plant"] == p]) for p in plants}
    return out


@dataclass(frozen=True)
class Claims:
    """The study's claims over a set of runs: the share of (run, figure) cases whose
    grey-box 95 % interval holds the truth (a run without intervals misses all three),
    the largest grey-box error per figure (relative), the black-box figures more than
    ``WARN_BEYOND`` off and those of them no warning names."""

    runs: int
    cases_held: float
    worst_greybox_error: dict
    blackbox_off: int
    blackbox_off_unwarned: int


def claims(runs: list[dict]) -> Claims:
    """:class:`Claims` of ``runs`` (each a :class:`CoverageRun` as a dict).

    Parameters
    ----------
    runs : list of dict
        The runs.

    Returns
    -------
    Claims
        Coverage over the (run, figure) cases, worst errors and the unwarned figures.
    """
    held = sum(sum((r.get("greybox_holds") or dict.fromkeys(KEYS, False)).values()) for r in runs)
    worst = {
        k: max((abs(r["greybox_error"][k]) for r in runs if r.get("greybox_error")), default=None)
        for k in KEYS
    }
    return Claims(
        runs=len(runs),
        cases_held=held / (len(KEYS) * len(runs)) if runs else 0.0,
        worst_greybox_error=worst,
        blackbox_off=sum(len(r.get("blackbox_off") or []) for r in runs),
        blackbox_off_unwarned=sum(len(r.get("blackbox_off_unwarned") or []) for r in runs),
    )


def summary_table(summary: dict) -> str:
    """A Markdown table of :func:`summarise`'s figures (coverage %, median half-width %)."""
    head = (
        "| plant | runs | black-box held k / T3+T4 / T3·T4 | grey-box held (all runs) | "
        "grey-box held (runs not flagged) | grey-box held (clear of the tight spot) | "
        "grey-box median ± (%) | noise-only held |\n"
        "|---|---|---|---|---|---|---|---|"
    )

    def pct(c: dict | None) -> str:
        if c is None:
            return "-"
        none = f", {c['no_interval']} without intervals" if c.get("no_interval") else ""
        return " / ".join(f"{100 * c[k]:.0f}" for k in KEYS) + f" ({c['runs']}{none})"

    def width(c: dict | None) -> str:
        if c is None or c["k_median_halfwidth"] is None:
            return "-"
        return " / ".join(f"{100 * c[f'{k}_median_halfwidth']:.2g}" for k in KEYS)

    rows = [head]
    blocks = [(PLANT_NAMES[p], b) for p, b in summary["per_plant"].items()]
    for name, b in [*blocks, ("all", summary)]:
        runs = b["blackbox"]["runs"]
        rows.append(
            f"| {name} | {runs} | {pct(b.get('blackbox'))} | {pct(b.get('greybox'))} | "
            f"{pct(b.get('greybox_unflagged'))} | {pct(b.get('greybox_clear_of_tight_spot'))} | "
            f"{width(b.get('greybox'))} | "
            f"{pct(b.get('greybox_noise_only'))} |"
        )
    return "\n".join(rows)


def _job(args: tuple[str, int, int, bool, str]) -> dict:
    return asdict(coverage_run(*args))


def read_runs(path: Path) -> list[dict]:
    """The runs of a study's JSON-lines file (ValueError naming the line of a bad one)."""
    runs = []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        if not line.strip():
            continue
        try:
            run = json.loads(line)
        except json.JSONDecodeError as exc:
            raise ValueError(f"{path}:{number}: not a coverage run ({exc.msg})") from None
        if not isinstance(run, dict) or not {"plant", "rotation"} <= run.keys():
            raise ValueError(f"{path}:{number}: not a coverage run (no plant and rotation)")
        runs.append(run)
    return runs


def run_study(
    paths: list[str],
    plants: list[int],
    count: int,
    *,
    greybox: bool,
    workers: int,
    out: Path,
    joints: list[str] | None = None,
):
    """Every (plant, rotation) run not already in ``out``, ``workers`` at a time; each
    appended to ``out`` as it finishes (so a study cut short resumes where it stopped).

    Parameters
    ----------
    paths : list of str
        The plants' MJCF scenes, by plant index.
    plants : list of int
        The plants to run.
    count : int
        PRBS rotations per plant (:func:`rotations`).
    greybox : bool
        Also fit the grey-box.
    workers : int
        Processes at a time.
    out : Path
        The JSON-lines file of runs (appended to, read to resume).
    joints : list of str, optional
        The joint each plant alters (default the body for all).

    Returns
    -------
    list of dict
        The runs of ``out`` for ``plants`` (each a :class:`CoverageRun` as a dict), earlier ones
        included.
    """
    done = read_runs(out) if out.exists() else []
    have = {(r["plant"], r["rotation"]) for r in done}
    joints = joints or ["body"] * len(paths)
    # rotation by rotation, so that a study cut short has covered every plant alike
    jobs = [(paths[i], i, rot, greybox, joints[i]) for rot in rotations(count) for i in plants]
    jobs = [j for j in jobs if (j[1], j[2]) not in have]
    runs = [r for r in done if r["plant"] in plants]
    done_here = list(runs)
    with ProcessPoolExecutor(max_workers=max(1, workers)) as pool:
        futures = [pool.submit(_job, j) for j in jobs]
        for fut in as_completed(futures):
            try:
                run = fut.result()
            except BaseException:
                # Stop at once: leaving the pool would otherwise wait for every other job.
                pool.shutdown(wait=False, cancel_futures=True)
                raise
            runs.append(run)
            with open(out, "a") as fh:
                fh.write(json.dumps(run) + "\n")
            print(
                len(runs) - len(done_here),
                "/",
                len(jobs),
                run["plant"],
                run["rotation"],
                run["greybox_holds"],
                run["greybox_flagged"],
                file=sys.stderr,
            )
    return runs


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rotations", type=int, default=20)
    ap.add_argument("--no-greybox", action="store_true")
    ap.add_argument("--plant-index", type=int, action="append", help="only these plants")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--summarise", action="store_true", help="only summarise --out")
    args = ap.parse_args(argv)
    try:
        return _study(args)
    except (OSError, ValueError) as exc:
        print(f"identification.coverage: {exc}", file=sys.stderr)
        return 2


def _check_args(args: argparse.Namespace) -> None:
    if args.rotations < 1 or args.workers < 1:
        raise ValueError("--rotations and --workers must be at least 1")
    bad = [i for i in args.plant_index or [] if not 0 <= i < len(PLANTS)]
    if bad:
        raise ValueError(f"--plant-index must be 0..{len(PLANTS) - 1}, got {bad}")


def _study(args: argparse.Namespace) -> int:
    _check_args(args)
    if args.summarise:
        runs = read_runs(args.out)
    else:
        plants = args.plant_index or list(range(len(PLANTS)))
        with tempfile.TemporaryDirectory() as tmp:
            paths = [
                str(write_altered_model(ch, Path(tmp) / f"plant{i}.xml"))
                for i, (_, ch) in enumerate(PLANTS)
            ]
            runs = run_study(
                paths,
                plants,
                args.rotations,
                greybox=not args.no_greybox,
                workers=args.workers,
                out=args.out,
                joints=[ch.joint for _, ch in PLANTS],
            )
    summary = summarise(runs)
    print(json.dumps(summary, indent=2))
    print(summary_table(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())

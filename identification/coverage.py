"""Do the intervals hold the truth? A coverage study over PRBS rotations (§4.7).

For each plant (an MJCF path) and each PRBS rotation: SYSID2 on a fresh twin of the
plant at the thesis's settings, the black-box and (optionally) the grey-box fits, and
whether their 95 % intervals of k, T3 + T4 and T3·T4 hold the plant's true linear model
(:func:`twin.modelling.true_linear.linear_model_fd`, independent of any estimator) at the pose the
record was taken in (a heavy arm sags on its servos, so the truth at ``home`` is not the
truth of the record, docs/decisions.md#identification-pose).
Reported per plant and overall, over all runs and over the runs whose grey-box residual
tests passed (a run they flag carries a warning), with the median relative half-width
of the intervals, so that a coverage bought with a useless width shows. Slow (a grey-box
fit per run): run by ``tests/test_coverage.py`` (marked ``slow``) or by hand, the runs
spread over worker processes::

    .venv/bin/python -m identification.coverage --rotations 20 --workers 2 --out cov.jsonl
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from pathlib import Path

from identification.experiment import thesis_settings
from identification.greybox import TIGHT_SPOT_SHARE
from identification.workflow import identify_joint
from twin.modelling.altered import PlantChanges, write_altered_model
from twin.modelling.true_linear import linear_model_fd

__all__ = [
    "ALTERED_BODIES",
    "CoverageRun",
    "coverage_run",
    "rotations",
    "summarise",
    "summary_table",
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
PLANT_NAMES = ("R x 1.5", "link mass x 20", "armature x 2", "other friction")
KEYS = ("k", "T3_plus_T4", "T3_times_T4")
METHODS = ("blackbox", "greybox", "greybox_noise_only")


@dataclass(frozen=True)
class CoverageRun:
    """One run: which truths each method's 95 % intervals hold, their relative
    half-widths, the relative errors and whether the grey-box residual tests flagged it."""

    plant: int
    rotation: int
    joint_angles_rad: list
    truth: dict
    blackbox_holds: dict
    greybox_holds: dict | None
    greybox_noise_only_holds: dict | None
    blackbox_halfwidth: dict
    greybox_halfwidth: dict | None
    greybox_noise_only_halfwidth: dict | None
    blackbox_error: dict
    greybox_error: dict | None
    greybox_flagged: bool | None
    warnings: list
    #: Share of the record's samples in the static friction's tight spot (greybox.tight_spot).
    tight_spot_share: float | None = None
    #: Why the identification gave no model (a miss for both methods), else None.
    error: str | None = None


def rotations(count: int) -> list[int]:
    """The PRBS rotations of a study of ``count`` runs: 1 + 197·j."""
    return [1 + 197 * j for j in range(count)]


def _holds(u, truth: dict) -> dict | None:
    if u is None:
        return None
    return {k: bool(getattr(u, k).contains(truth[k])) for k in KEYS}


def _halfwidths(u) -> dict | None:
    if u is None:
        return None
    out = {}
    for k in KEYS:
        iv = getattr(u, k)
        out[k] = (iv.ci95[1] - iv.ci95[0]) / 2 / abs(iv.value)
    return out


def _errors(k, t3, t4, truth: dict) -> dict:
    if t3 is None:
        return {"k": k / truth["k"] - 1.0, "T3": None, "T4": None}
    return {"k": k / truth["k"] - 1, "T3": t3 / truth["T3"] - 1, "T4": t4 / truth["T4"] - 1}


def _truth(model_path: str, angles: list) -> dict:
    lp = linear_model_fd(model_path, "body", joint_angles_rad=angles)
    return {
        "k": lp.k,
        "T3": lp.T3,
        "T4": lp.T4,
        "T3_plus_T4": lp.T3 + lp.T4,
        "T3_times_T4": lp.T3 * lp.T4,
    }


def coverage_run(model_path: str, plant: int, rotation: int, greybox: bool) -> CoverageRun:
    """Identify the body of ``model_path`` with PRBS rotation ``rotation``.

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

    Returns
    -------
    CoverageRun
        Which truths each method's intervals hold and how wide they are; a refused
        record gives a run that holds nothing.
    """
    from twin.system import Twin

    settings = thesis_settings("body", rotation=rotation)
    try:
        r = identify_joint(
            Twin(model_path=model_path),
            "body",
            settings=settings,
            step_test=False,
            method="both" if greybox else "thesis",
        )
    except ValueError as exc:  # the workflow's refusal (e.g. no real ZOH pre-image)
        return _failed_run(plant, rotation, greybox, str(exc))
    angles = [float(q) for q in r.record.twin_parameters["joint_angles_rad"]]
    truth = _truth(model_path, angles)
    bu = None if r.assessment is None else r.assessment.uncertainty  # None: complex poles
    g = r.greybox
    gu = None if g is None else g.linear_uncertainty
    nu = None if g is None else g.noise_uncertainty
    return CoverageRun(
        plant=plant,
        rotation=rotation,
        joint_angles_rad=angles,
        truth=truth,
        blackbox_holds=_holds(bu, truth),
        greybox_holds=_holds(gu, truth),
        greybox_noise_only_holds=_holds(nu, truth),
        blackbox_halfwidth=_halfwidths(bu),
        greybox_halfwidth=_halfwidths(gu),
        greybox_noise_only_halfwidth=_halfwidths(nu),
        blackbox_error=_errors(r.form.k, r.form.T3, r.form.T4, truth),
        greybox_error=None if g is None else _errors(g.linear_k, g.linear_T3, g.linear_T4, truth),
        greybox_flagged=None if g is None else not g.residuals_white,
        warnings=r.warnings(),
        tight_spot_share=None if g is None or g.tight_spot is None else g.tight_spot.share,
    )


def _ran(run: dict, method: str) -> bool:
    """Did ``method`` run (a grey-box run always has its residual verdict)?"""
    return method == "blackbox" or run.get("greybox_flagged") is not None


def _failed_run(plant: int, rotation: int, greybox: bool, why: str) -> CoverageRun:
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
    out = {m: _cover(runs, m) for m in METHODS}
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


def _job(args: tuple[str, int, int, bool]) -> dict:
    return asdict(coverage_run(*args))


def _read_runs(path: Path) -> list[dict]:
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
    paths: list[str], plants: list[int], count: int, *, greybox: bool, workers: int, out: Path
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

    Returns
    -------
    list of dict
        The runs of ``out`` for ``plants`` (each a :class:`CoverageRun` as a dict), earlier ones
        included.
    """
    done = _read_runs(out) if out.exists() else []
    have = {(r["plant"], r["rotation"]) for r in done}
    jobs = [(paths[i], i, rot, greybox) for i in plants for rot in rotations(count)]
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
    bad = [i for i in args.plant_index or [] if not 0 <= i < len(ALTERED_BODIES)]
    if bad:
        raise ValueError(f"--plant-index must be 0..{len(ALTERED_BODIES) - 1}, got {bad}")


def _study(args: argparse.Namespace) -> int:
    _check_args(args)
    if args.summarise:
        runs = _read_runs(args.out)
    else:
        plants = args.plant_index or list(range(len(ALTERED_BODIES)))
        with tempfile.TemporaryDirectory() as tmp:
            paths = [
                str(write_altered_model(ch, Path(tmp) / f"plant{i}.xml"))
                for i, ch in enumerate(ALTERED_BODIES)
            ]
            runs = run_study(
                paths,
                plants,
                args.rotations,
                greybox=not args.no_greybox,
                workers=args.workers,
                out=args.out,
            )
    summary = summarise(runs)
    print(json.dumps(summary, indent=2))
    print(summary_table(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())

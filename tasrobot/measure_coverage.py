"""Measurement topic ``coverage``: do the identification's intervals hold the truth (§4.7)?

The study of :mod:`identification.coverage` over every plant of
:data:`identification.coverage.PLANTS` (body, shoulder and elbow; motor, gear, pot span
and zero, friction, payload, drive offset) and
:data:`identification.coverage.STUDY_ROTATIONS` PRBS rotations each, the truth the
plant's own linear model at each record's pose. The runs are kept in
:data:`RUNS` (one JSON line a run): the topic runs the ones the file lacks (all of them
when it is deleted, two worker processes; resumed where a cut-short study stopped) and
summarises the file. Run by ``make measurements ONLY=coverage``.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

__all__ = ["RUNS", "measure"]

#: The study's runs, committed beside the topic's files.
RUNS = Path(__file__).resolve().parents[1] / "docs" / "measurements" / "coverage-runs.jsonl"
#: Worker processes of a study that runs.
WORKERS = 2


def _runs(out: Path = RUNS) -> list[dict]:
    """Every run of the study, the missing ones run first (appended to ``out``)."""
    from identification.coverage import PLANTS, STUDY_ROTATIONS, read_runs, rotations, run_study
    from twin.modelling.altered import write_altered_model

    need = {(i, rot) for i in range(len(PLANTS)) for rot in rotations(STUDY_ROTATIONS)}
    done = read_runs(out) if out.exists() else []
    if need <= {(r["plant"], r["rotation"]) for r in done}:
        return [r for r in done if (r["plant"], r["rotation"]) in need]

    with tempfile.TemporaryDirectory() as tmp:
        paths = [
            str(write_altered_model(ch, Path(tmp) / f"plant{i}.xml"))
            for i, (_, ch) in enumerate(PLANTS)
        ]
        return run_study(
            paths,
            list(range(len(PLANTS))),
            STUDY_ROTATIONS,
            greybox=True,
            workers=WORKERS,
            out=out,
            joints=[ch.joint for _, ch in PLANTS],
        )


def _pct(value: float | None) -> float | None:
    return None if value is None else round(100 * value, 2)


def _plant_row(name: str, joint: str, runs: list[dict]) -> list:
    from identification.coverage import KEYS, claims, summarise

    c = claims(runs)
    g = summarise(runs)["greybox"]
    return [
        name,
        joint,
        c.runs,
        *(_pct(g[k]) for k in KEYS),
        g["no_interval"],
        *(_pct(g[f"{k}_median_halfwidth"]) for k in KEYS),
        *(_pct(c.worst_greybox_error[k]) for k in KEYS),
        c.blackbox_off,
        c.blackbox_off_unwarned,
    ]


def measure(out: Path = RUNS) -> list:
    """The topic's sections (:class:`tasrobot.measurements.Section`).

    Parameters
    ----------
    out : Path
        The study's runs (read, and appended to with the runs it lacks).

    Returns
    -------
    list of Section
        Per plant and joint: the grey-box's coverage, widths and worst errors, the
        black-box figures off and unwarned; then the study's claims over every run.
    """
    from identification.coverage import PLANTS, STUDY_ROTATIONS, WARN_BEYOND, claims
    from tasrobot.measurements import Section

    runs = _runs(out)
    figures = ("k", "T3+T4", "T3·T4")
    cols = ["plant", "joint", "runs"]
    cols += [f"grey-box interval holds {f} (%)" for f in figures] + ["runs without intervals"]
    cols += [f"grey-box median ± {f} (%)" for f in figures]
    cols += [f"grey-box worst error {f} (%)" for f in figures]
    cols += [f"black-box figures > {100 * WARN_BEYOND:.0f} % off", "of them unwarned"]
    rows = [
        _plant_row(name, ch.joint, [r for r in runs if r["plant"] == i])
        for i, (name, ch) in enumerate(PLANTS)
    ]
    per_plant = Section(
        "Per plant and joint",
        f"Up to {STUDY_ROTATIONS} PRBS rotations (1 + 197·j samples; `runs` says how many "
        "the file holds) of SYSID2 at the thesis's settings on each altered plant, both "
        "methods; the truth the plant's linear model "
        "from finite differences of its MJCF at the record's pose. Coverage: the share of "
        "runs whose grey-box 95 % interval holds the truth (a run without intervals holds "
        "nothing); ±: the interval's median relative half-width; errors relative to the "
        f"truth; a black-box figure more than {100 * WARN_BEYOND:.0f} % off must be named "
        f"by a warning. The runs: `docs/measurements/{out.name}`.",
        cols,
        rows,
    )
    c = claims(runs)
    worst = max(v for v in c.worst_greybox_error.values() if v is not None)
    total = Section(
        "The claims over every run",
        "Grey-box: the share of (run, figure) cases whose interval holds the truth "
        "(target ≥ 90 %) and its largest error over every run and figure (target ≤ 10 %); "
        "black-box: its figures more than 10 % off, and how many no warning names "
        "(target 0).",
        ["runs", "cases held (%)", "grey-box worst error (%)", "black-box off", "unwarned"],
        [[c.runs, _pct(c.cases_held), _pct(worst), c.blackbox_off, c.blackbox_off_unwarned]],
    )
    return [per_plant, total]

"""``tasrobot sweep``: many runs of one experiment over a grid or random draws, on Dask.

    tasrobot sweep SPEC [--workers N] [--scheduler ADDRESS] [--out DIR] [--max-runs N]
                   [--no-plots] [--json]

SPEC is a TOML file (see ``examples/*.sweep.toml`` and :mod:`sweep.spec`). The runs go to
an embedded Dask ``LocalCluster`` (``--workers``, default the core count) or to an
existing scheduler (``--scheduler tcp://host:8786``). ``--out`` (default ``sweep-NAME`` in
the current folder) receives ``results.parquet`` (one row per run), one PNG per figure and
the finished rows; the same command again computes only the rows missing there, so an
interrupted sweep loses nothing that finished. The folder is locked while the sweep runs
(a second sweep into it is refused), and the spec's ``name`` must be a plain file name (it
names the default folder). A spec of more runs than ``--max-runs`` (default
1000) is refused before anything runs. Prints the summary: mean, spread, min and max of
each figure at each axis value.
"""

from __future__ import annotations

import math
from pathlib import Path

from tasrobot.commands.options import add_json
from tasrobot.output import print_json, progress_enabled

__all__ = ["HELP", "add_arguments", "run"]


#: The command's line in ``tasrobot --help``.
HELP = "run an experiment over a grid of settings and twin parameters on Dask"


def add_arguments(p) -> None:
    p.add_argument("spec", help="sweep spec (TOML)")
    p.add_argument("--workers", type=int, default=None, help="local workers (default: cores)")
    p.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler")
    p.add_argument("--out", default=None, help="output folder (default: ./sweep-NAME)")
    p.add_argument(
        "--max-runs",
        type=int,
        default=None,
        help="refuse a spec of more runs than this (default 1000, sweep.spec's DEFAULT_MAX_RUNS)",
    )
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    add_json(p)


def _fmt(x) -> str:
    if isinstance(x, float):
        return "-" if not math.isfinite(x) else f"{x:.4g}"
    return str(x)


def _print_summary(outcome, summary, out: Path, plots: list[Path]) -> None:
    print(
        f"{outcome.n_runs} runs: {outcome.n_computed} computed, {outcome.n_reused} reused, "
        f"{outcome.n_failed} failed; {outcome.workers} workers, {outcome.wall_s:.1f} s"
    )
    header = f"{'figure':<24}{'axis':<15}{'value':>10}{'n':>5}{'mean':>12}{'spread':>12}"
    print(header + f"{'min':>12}{'max':>12}{'flagged':>9}")
    widths = (10, 5, 12, 12, 12, 12, 9)
    for s in summary:
        cells = (_fmt(s.value), s.n, _fmt(s.mean), _fmt(s.std), _fmt(s.min), _fmt(s.max))
        cells += (s.flagged,)
        print(
            f"{s.figure:<23} {s.axis:<14} "
            + "".join(f"{c:>{w}}" for c, w in zip(cells, widths, strict=True))
        )
    for r in outcome.rows:
        if r.error:
            print(f"run {r.index} failed: {r.error}")
    print(f"table          {out / 'results.parquet'}")
    for p in plots:
        print(f"plot           {p}")


def run(args) -> int:
    from sweep.engine import prepare_folder, run_sweep
    from sweep.report import plot, summarise
    from sweep.spec import DEFAULT_MAX_RUNS, MAX_RUNS_CAP, load_spec
    from tasrobot.progress import Progress

    max_runs = DEFAULT_MAX_RUNS if args.max_runs is None else args.max_runs
    if not 1 <= max_runs <= MAX_RUNS_CAP:
        raise ValueError(f"--max-runs must be in 1..{MAX_RUNS_CAP}, got {max_runs}")
    spec = load_spec(args.spec, max_runs=max_runs)  # every key checked before any run
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    if args.scheduler is not None:
        from parallel.cluster import check_scheduler_address

        check_scheduler_address(args.scheduler)  # before the folder is made
    out = Path(args.out) if args.out else Path(f"sweep-{spec.name}")
    with prepare_folder(out, spec) as folder:  # locked: a second sweep into it is refused
        with Progress(spec.n_runs, "sweep", enabled=progress_enabled(args)) as bar:
            outcome = run_sweep(
                spec,
                out,
                workers=args.workers,
                scheduler=args.scheduler,
                progress=bar,
                folder=folder,
            )
        summary = summarise(outcome.rows, spec)
        plots = [] if args.no_plots else plot(outcome.rows, spec, out)
    if args.json:
        print_json(
            {
                "spec": spec.name,
                "experiment": spec.experiment,
                "out": str(out),
                "n_runs": outcome.n_runs,
                "n_computed": outcome.n_computed,
                "n_reused": outcome.n_reused,
                "n_failed": outcome.n_failed,
                "workers": outcome.workers,
                "wall_s": outcome.wall_s,
                "summary": [s.to_dict() for s in summary],
                "plots": [str(p) for p in plots],
            }
        )
    else:
        _print_summary(outcome, summary, out, plots)
    return 0

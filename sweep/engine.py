"""The sweep engine: a spec's runs on Dask, each finished row kept at once (resumable).

:func:`run_sweep` sends every run of a :class:`sweep.spec.SweepSpec` that the output
folder does not hold yet to a ``dask.distributed`` cluster - an embedded
``LocalCluster`` (one process per worker, one thread each: the twin's boards are Python
and hold the GIL; :mod:`parallel.cluster`, shared with the calibration) or an existing
scheduler - and writes each result as it arrives
(``distributed.as_completed``) to ``rows/<key>.json`` in the folder, atomically. The
table (:mod:`sweep.table`) is rebuilt from those files at the end, and also when the
sweep is interrupted (Ctrl-C, a lost worker): what finished is kept, and the same command
again computes only the missing rows.

Folder layout: ``spec.json`` (the spec, to refuse resuming a different sweep),
``rows/`` (one JSON per finished run), ``results.parquet`` (the table). The folder goes
through :mod:`files`: claimed and locked for one sweep at a time (a second sweep into it
is refused at its start), every file in it written whole through the write policy,
never through a link and never under a name that leaves the folder.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import parallel.cluster as cluster_module
from files import (
    FileRefusedError,
    FolderClaim,
    claim_folder,
    folder_file,
    read_text,
    write_text,
)
from sweep.runs import ResultRow, run_row
from sweep.spec import RunRow, SweepSpec
from sweep.table import TABLE_FILE, write_table

__all__ = ["SweepOutcome", "prepare_folder", "run_sweep", "read_rows", "SPEC_FILE", "ROWS_DIR"]

SPEC_FILE = "spec.json"
ROWS_DIR = "rows"
#: The largest row file read back (bytes): a row's parameters, figures and error text.
_MAX_ROW_BYTES = 1024 * 1024


@dataclass(frozen=True)
class SweepOutcome:
    """What a sweep did: its rows (all finished ones, sorted) and the engine's figures."""

    rows: list[ResultRow]
    n_runs: int
    n_computed: int
    n_reused: int
    n_failed: int
    workers: int
    wall_s: float
    runs_wall_s: float
    complete: bool

    @property
    def overhead_pct(self) -> float:
        """The engine's own cost: wall time beyond the computed runs' time per worker (%)."""
        if self.n_computed == 0 or self.runs_wall_s <= 0:
            return float("nan")
        ideal = self.runs_wall_s / max(1, min(self.workers, self.n_computed))
        return 100.0 * (self.wall_s - ideal) / ideal


def _spec_record(spec: SweepSpec) -> dict:
    return {"name": spec.name, "experiment": spec.experiment, "source": spec.source}


def prepare_folder(out: str | Path, spec: SweepSpec) -> FolderClaim:
    """Claim a sweep folder (made if missing, locked for this run) and check its spec.

    Through :mod:`files`: the folder is locked (a second sweep into it is refused at its
    start), its ``rows/`` must be a real folder in it (not a link out of it), and a folder
    that holds another spec's rows is refused. Returns the claim (a context manager);
    release it when the sweep is done.
    """
    folder = claim_folder(out, "sweep folder")
    try:
        out = Path(out)
        rows = folder_file(out, ROWS_DIR)
        if rows.is_symlink() or (rows.exists() and not rows.is_dir()):
            raise FileRefusedError(f"sweep folder {str(out)!r}: {ROWS_DIR} is not a folder in it")
        if not rows.exists():
            rows.mkdir()
            folder._made_dirs.insert(0, rows)  # removed again if the sweep writes nothing
        _check_spec_file(out, spec)
    except BaseException:
        folder.release()
        raise
    return folder


def _check_spec_file(out: Path, spec: SweepSpec) -> None:
    """Write ``spec.json``, or refuse a folder whose ``spec.json`` is another sweep's."""
    record = _spec_record(spec)
    path = folder_file(out, SPEC_FILE)
    if path.exists() or path.is_symlink():
        try:
            old = json.loads(read_text(path, "sweep spec record", _MAX_ROW_BYTES * 64))
        except json.JSONDecodeError:
            old = {}
        if not isinstance(old, dict) or old.get("source") != record["source"]:
            name = old.get("name") if isinstance(old, dict) else None
            raise FileExistsError(
                f"{out} holds another sweep ({name!r}); give another --out or remove the folder"
            )
        return
    _write_atomic(path, json.dumps(record, indent=2, default=str))


def _write_atomic(path: Path, text: str) -> None:
    write_text(path, text, overwrite=True, follow_links=False, what="sweep file")


def _save_row(out: Path, row: ResultRow) -> None:
    text = json.dumps(asdict(row), allow_nan=True, sort_keys=True)
    _write_atomic(folder_file(out / ROWS_DIR, f"{row.key}.json", "row name"), text)


def read_rows(out: str | Path) -> dict[str, ResultRow]:
    """The finished rows in a sweep folder, by key (files cut short by a crash are skipped,
    as are temporaries and anything that is not a plain file)."""
    found = {}
    for path in sorted((Path(out) / ROWS_DIR).glob("*.json")):
        if path.name.startswith(".") or path.is_symlink() or not path.is_file():
            continue
        try:
            found[path.stem] = ResultRow(**json.loads(read_text(path, "row", _MAX_ROW_BYTES)))
        except (json.JSONDecodeError, TypeError, ValueError):
            continue
    return found


#: The embedded cluster's worker start method (:data:`parallel.cluster.WORKER_START_METHOD`).
WORKER_START_METHOD = cluster_module.WORKER_START_METHOD


def _client(workers: int, scheduler: str | None):
    """:func:`parallel.cluster.start_client`: ``(client, cluster or None)``."""
    return cluster_module.start_client(workers, scheduler)


def _compute(client, todo: list[RunRow], out: Path, done: Callable[[ResultRow], None]) -> None:
    from distributed import as_completed

    futures = [
        client.submit(run_row, row, key=f"tasrobot-run-{row.key}", pure=False) for row in todo
    ]
    try:
        for future in as_completed(futures):
            if future.status != "finished":
                continue  # a lost worker's run after Dask's retries: left for the next rerun
            row = future.result()
            _save_row(out, row)
            done(row)
    finally:
        client.cancel(futures)


def _run_on_dask(n_workers: int, scheduler: str | None, todo: list[RunRow], out: Path, done) -> int:
    """Compute ``todo`` on a cluster; returns the number of workers it had."""
    client, cluster = _client(n_workers, scheduler)
    try:
        if scheduler:
            n_workers = max(1, len(client.scheduler_info().get("workers", {})))
        _compute(client, todo, out, done)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return n_workers


def run_sweep(
    spec: SweepSpec,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Callable[[int, int], None] | None = None,
    folder: FolderClaim | None = None,
) -> SweepOutcome:
    """Run the rows of ``spec`` missing from folder ``out``; returns every finished row.

    ``workers`` (default: the core count) sizes the embedded cluster; ``scheduler``
    (``tcp://host:port``) uses an existing one instead. ``progress(done, total)`` is
    called as rows finish (reused rows count as done from the start). Interrupting
    (``KeyboardInterrupt``) keeps what finished and re-raises. ``folder`` is the claim
    :func:`prepare_folder` returned (claimed here, for the run, when None).
    """
    out = Path(out)
    own = folder is None
    folder = prepare_folder(out, spec) if own else folder
    try:
        return _sweep(spec, out, workers, scheduler, progress)
    finally:
        if own:
            folder.release()


def _sweep(spec: SweepSpec, out: Path, workers, scheduler, progress) -> SweepOutcome:
    """:func:`run_sweep`'s body, in a claimed folder."""
    rows = spec.rows()
    have = read_rows(out)
    todo = [r for r in rows if r.key not in have]
    n_workers = int(workers) if workers else (os.cpu_count() or 1)
    if n_workers < 1:
        raise ValueError(f"--workers must be >= 1, got {workers}")
    computed: list[ResultRow] = []
    total = len(rows)
    if progress is not None:
        progress(total - len(todo), total)
    t0 = time.perf_counter()

    def done(row: ResultRow) -> None:
        computed.append(row)
        if progress is not None:
            progress(total - len(todo) + len(computed), total)

    try:
        if todo:
            n_workers = _run_on_dask(n_workers, scheduler, todo, out, done)
    finally:  # interrupted or not, the table holds every finished row
        keys = {r.key for r in rows}
        kept = [r for k, r in read_rows(out).items() if k in keys]
        finished = sorted(kept, key=lambda r: r.index)
        write_table(finished, spec, out / TABLE_FILE)
    wall = time.perf_counter() - t0
    return SweepOutcome(
        rows=finished,
        n_runs=total,
        n_computed=len(computed),
        n_reused=total - len(todo),
        n_failed=sum(1 for r in finished if r.error),
        workers=n_workers,
        wall_s=wall,
        runs_wall_s=sum(r.wall_s for r in computed),
        complete=len(finished) == total,
    )

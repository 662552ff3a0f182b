"""Tests of sweep.engine on Dask: same spec same table, resumable, an external cluster."""

import json

import pyarrow.parquet as pq
import pytest

from sweep.engine import ROWS_DIR, read_rows, run_sweep
from sweep.spec import parse_spec
from sweep.table import TABLE_FILE

SPEC = {
    "sweep": {"name": "tiny", "experiment": "identify", "seed": 11, "figures": ["k", "T3_s"]},
    "settings": {"joint": "elbow", "samples": 64, "clock": 0.02},
    "axes": {"level": [0.5, 1.0], "friction": [0.5, 1.5]},
}


def _table(folder):
    """The table without the wall times (the only column that is not a result)."""
    return pq.read_table(folder / TABLE_FILE).drop_columns(["wall_s"])


@pytest.fixture(scope="module")
def reference(tmp_path_factory, dask_scheduler):
    out = tmp_path_factory.mktemp("ref")
    outcome = run_sweep(parse_spec(SPEC), out, scheduler=dask_scheduler)
    return out, outcome


def test_a_sweep_gives_one_row_per_run_with_spec_version_and_seed(reference):
    out, outcome = reference
    assert outcome.complete and outcome.n_computed == 4 and outcome.n_failed == 0
    table = pq.read_table(out / TABLE_FILE)
    assert table.num_rows == 4
    assert {"index", "seed", "version", "error", "level", "friction", "k", "T3_s"} <= set(
        table.column_names
    )
    assert json.loads(table.schema.metadata[b"tasrobot.sweep.spec"]) == SPEC
    cols = table.to_pydict()
    assert cols["index"] == [0, 1, 2, 3] and all(e is None for e in cols["error"])
    # the identified elbow time constant is the twin's order of magnitude (T3 ~ 10 ms)
    assert all(0.003 < t < 0.03 for t in cols["T3_s"])


def test_the_same_spec_twice_gives_identical_tables(reference, tmp_path, dask_scheduler):
    out, _ = reference
    again = run_sweep(parse_spec(SPEC), tmp_path, scheduler=dask_scheduler)
    assert again.n_computed == 4
    assert _table(tmp_path).equals(_table(out))


def test_an_interrupted_sweep_keeps_its_rows_and_the_rerun_computes_only_the_rest(
    reference, tmp_path, dask_scheduler
):
    out, _ = reference
    seen = []

    def interrupt_after_two(done, total):
        seen.append(done)
        if done >= 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(
            parse_spec(SPEC), tmp_path, scheduler=dask_scheduler, progress=interrupt_after_two
        )
    kept = read_rows(tmp_path)
    assert 2 <= len(kept) < 4
    assert pq.read_table(tmp_path / TABLE_FILE).num_rows == len(kept)  # kept in the table too
    rerun = run_sweep(parse_spec(SPEC), tmp_path, scheduler=dask_scheduler)
    assert rerun.n_reused == len(kept) and rerun.n_computed == 4 - len(kept)
    assert _table(tmp_path).equals(_table(out))
    nothing = run_sweep(parse_spec(SPEC), tmp_path, scheduler=dask_scheduler)
    assert nothing.n_computed == 0 and nothing.n_reused == 4


def test_a_folder_of_another_sweep_is_refused(reference):
    out, _ = reference
    other = {**SPEC, "axes": {"level": [0.25]}}
    with pytest.raises(FileExistsError, match="another sweep"):
        run_sweep(parse_spec(other), out, workers=1)


def test_a_failing_run_is_a_row_with_its_error(tmp_path, dask_scheduler):
    spec = parse_spec(
        {
            "sweep": {"name": "bad", "experiment": "step"},
            "settings": {"joint": "elbow", "duration": 0.5},
            "axes": {"shoulder_code": [0, 100]},
        }
    )
    outcome = run_sweep(spec, tmp_path, scheduler=dask_scheduler)
    assert outcome.complete and outcome.n_failed == 2
    assert all("joint must be body" in r.error for r in outcome.rows)
    assert len(list((tmp_path / ROWS_DIR).glob("*.json"))) == 2


def test_a_sweep_runs_on_a_separately_started_local_cluster(tmp_path, capsys, dask_scheduler):
    """``--scheduler`` runs the rows on a cluster this process did not start (the test
    run's shared one) and reports that cluster's worker count."""
    from distributed import Client

    from tasrobot.cli import main

    spec_file = tmp_path / "tiny.toml"
    spec_file.write_text(
        '[sweep]\nname = "ext"\nexperiment = "identify"\nseed = 2\nfigures = ["k"]\n'
        '[settings]\njoint = "elbow"\nsamples = 64\nclock = 0.02\n'
        "[axes]\nlevel = [0.5, 1.0]\n"
    )
    code = main(
        [
            "sweep",
            str(spec_file),
            "--scheduler",
            dask_scheduler,
            "--out",
            str(tmp_path / "o"),
            "--json",
            "--no-plots",
        ]
    )
    assert code == 0
    report = json.loads(capsys.readouterr().out)
    with Client(dask_scheduler, timeout="10s") as client:
        workers = len(client.scheduler_info()["workers"])
    assert report["n_computed"] == 2 and report["n_failed"] == 0 and report["workers"] == workers
    assert pq.read_table(tmp_path / "o" / TABLE_FILE).num_rows == 2


def test_the_embedded_clusters_workers_are_forked_from_a_fork_server():
    """Each worker process is a child of the fork server, not of this process (spawned
    workers are this process's children), and the cluster closes (how long that takes is
    ``sweep_cluster_close_s`` of ``tasrobot bench``)."""
    import os

    from distributed.core import Status

    from sweep.engine import _client

    client, cluster = _client(1, None)
    try:
        parents = set(client.run(os.getppid).values())
        pids = set(client.run(os.getpid).values())
    finally:
        client.close()
        cluster.close()
    assert os.getpid() not in parents and not parents & pids
    assert cluster.status == Status.closed


def test_a_second_sweep_into_a_held_folder_is_refused_and_no_link_leads_out(tmp_path):
    from files import FileRefusedError
    from sweep.engine import prepare_folder

    spec = parse_spec(SPEC)
    out = tmp_path / "sweep-tiny"
    with prepare_folder(out, spec):
        with pytest.raises(FileRefusedError, match="being written by another run"):
            run_sweep(spec, out)  # refused at its start: nothing computed
    assert sorted(p.name for p in out.iterdir()) == ["spec.json"]  # no row, no rows/
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    planted = tmp_path / "planted"
    planted.mkdir()
    (planted / ROWS_DIR).symlink_to(elsewhere)
    with pytest.raises(FileRefusedError, match="rows is not a folder in it"):
        prepare_folder(planted, spec)
    assert list(elsewhere.iterdir()) == []


@pytest.mark.slow
def test_a_worker_killed_mid_sweep_on_a_real_cluster_loses_and_repeats_no_row(tmp_path):
    """``dask scheduler`` and two ``dask worker`` processes on loopback; one worker is
    killed (SIGKILL) once the first row is in: every row is in the table exactly once."""
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    dask_cli = Path(sys.executable).with_name("dask")
    info = tmp_path / "scheduler.json"
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    common = {"env": env, "stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    procs = [
        subprocess.Popen(
            [
                str(dask_cli),
                "scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                "0",
                "--no-dashboard",
                "--scheduler-file",
                str(info),
            ],
            **common,
        )
    ]
    try:
        t0 = time.monotonic()
        while not info.exists() and time.monotonic() - t0 < 120:
            time.sleep(0.2)
        address = json.loads(info.read_text())["address"]
        for k in range(2):
            procs.append(
                subprocess.Popen(
                    [
                        str(dask_cli),
                        "worker",
                        address,
                        "--nthreads",
                        "1",
                        "--no-nanny",
                        "--name",
                        f"w{k}",
                        "--no-dashboard",
                    ],
                    **common,
                )
            )
        from distributed import Client

        with Client(address, timeout="60s") as client:
            client.wait_for_workers(2, timeout=120)
        spec = parse_spec({**SPEC, "axes": {"level": [0.25, 0.5, 1.0], "friction": [0.5, 1.5]}})
        killed = []

        def kill_one(done, _total):
            if done >= 1 and not killed:
                procs[1].send_signal(signal.SIGKILL)  # a worker dies holding a run
                killed.append(done)

        outcome = run_sweep(spec, tmp_path / "out", scheduler=address, progress=kill_one)
    finally:
        for p in procs:
            p.kill()
            p.wait(timeout=30)
    assert killed and procs[1].returncode == -signal.SIGKILL
    assert outcome.complete and outcome.n_computed == spec.n_runs == 6
    index = pq.read_table(tmp_path / "out" / TABLE_FILE).column("index").to_pylist()
    assert index == list(range(6))  # every row once: none lost, none repeated
    assert len(list((tmp_path / "out" / ROWS_DIR).glob("*.json"))) == 6

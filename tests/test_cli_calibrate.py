"""``tasrobot calibrate`` as a user runs it: the JSON keys, bad input, the write policy."""

from __future__ import annotations

import json

import pytest

from tasrobot.cli import main


def test_check_json_is_the_document_of_the_check_it_ran(monkeypatch, capsys) -> None:
    """``--check --json`` on a check whose figures are given (the measuring is the slow test
    below's and test_calibration_fit's): the joints and workers asked for, each figure with
    its thesis, twin, residual and band (an unmeasured twin value as null), the objective,
    nothing written."""
    from calibration import check as checks
    from calibration import fit
    from calibration.figure import Figure

    figures = (
        Figure("k.elbow.up", "Table 5.2-2", "elbow", "up", "V/s/V", 2.0, 2.1, 0.2),
        Figure("goal_error.elbow", "7.2", "elbow", None, "deg", 1.0, float("nan"), 0.5),
    )
    seen = []

    def check(joints, *, workers, progress=None, **kw):
        seen.append((joints, workers))
        return fit.Calibration("", (), figures)

    monkeypatch.setattr(checks, "check", check)
    argv = ["calibrate", "--check", "--joint", "elbow", "--workers", "1", "--json"]
    assert main(argv) == 0
    doc = json.loads(capsys.readouterr().out)
    assert seen == [(("elbow",), 1)] and doc["written"] is None
    assert [f["key"] for f in doc["figures"]] == ["k.elbow.up", "goal_error.elbow"]
    measured, missing = doc["figures"]
    assert measured["residual"] == pytest.approx(0.5) and measured["within_band"] is True
    assert missing["twin"] is None and missing["within_band"] is False
    assert doc["objective"] == pytest.approx(fit.Calibration("", (), figures).objective)


#: The measuring form of the test above: every figure of the committed elbow's check.
@pytest.mark.slow
def test_check_json_gives_every_figure_with_thesis_twin_and_residual(capsys) -> None:
    # one worker: the experiments run here, not on a cluster of the command's own (the
    # suite's one cluster is the shared fixture's; calibration.plan's dask map is tested
    # against the serial one in test_calibration_plan.py)
    argv = ["calibrate", "--check", "--joint", "elbow", "--workers", "1", "--json"]
    assert main(argv) == 0
    doc = json.loads(capsys.readouterr().out)
    assert {"objective", "figures", "joints", "wall_s", "written"} <= set(doc)
    assert doc["written"] is None and doc["objective"] >= 0
    keys = {f["key"] for f in doc["figures"]}
    for key in (
        "k.elbow.up",
        "k.elbow.down",
        "T3.elbow",
        "T4.elbow",
        "D.elbow",
        "Vd.elbow.up",
        "overshoot.elbow.up",
        "rise.elbow.up",
        "oscillation.elbow.up",
        "overshoot.elbow.down",
        "steady_state.elbow.down",
        "limit_cycle.elbow.down.+0.0V",
        "goal_error.elbow",
        "repeatability.elbow",
    ):
        assert key in keys, key  # fmt: skip
    for f in doc["figures"]:
        assert {"source", "thesis", "twin", "residual", "weight", "within_band"} <= set(f)


@pytest.mark.parametrize(
    "argv, says",
    [
        (["--rounds", "9"], "--rounds"),
        (["--workers", "0"], "--workers"),
        (["--passes", "0"], "--passes"),
        (["--check", "--write"], "--check"),
        (["--check", "--from-scratch"], "--from-scratch"),
        (["--overwrite"], "--write"),
    ],
)
def test_bad_options_are_one_line_and_exit_2(argv, says, capsys) -> None:
    assert main(["calibrate", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and says in err[0] and err[0].startswith("tasrobot calibrate: error:")


@pytest.mark.parametrize("flag, from_scratch", [([], False), (["--from-scratch"], True)])
def test_the_fit_starts_from_the_model_unless_from_scratch(monkeypatch, flag, from_scratch):
    """The command hands ``--from-scratch`` to the fit (the fit itself: test_calibration_fit)."""
    from calibration import fit

    seen = []

    def calibrate(joints, **kw):
        seen.append(kw["from_scratch"])
        return fit.Calibration("", (), ())

    monkeypatch.setattr(fit, "calibrate", calibrate)
    assert main(["calibrate", "--joint", "elbow", "--json", *flag]) == 0
    assert seen == [from_scratch]


def test_unknown_joint_exits_2(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["calibrate", "--joint", "wrist"])
    assert exc.value.code == 2
    assert "invalid choice: 'wrist'" in capsys.readouterr().err


def test_write_without_overwrite_is_refused_before_any_work(tmp_path, capsys) -> None:
    out = tmp_path / "arm.xml"
    out.write_text("mine")
    assert main(["calibrate", "--write", "--out", str(out)]) == 2
    assert "--overwrite" in capsys.readouterr().err and out.read_text() == "mine"


def _fake_cluster(monkeypatch, fail: bool = False):
    """``parallel.cluster``'s start faked: it records which thread started the cluster
    and when each side closed; ``fail`` makes the start raise."""
    import threading

    from parallel import cluster

    seen: list = []

    class Closes:
        def __init__(self, name):
            self.name = name

        def close(self):
            seen.append(f"{self.name} closed")

    def start_client(workers, preload=()):
        seen.append(("started", workers, threading.current_thread().name, preload))
        if fail:
            raise OSError("no ports")
        return Closes("client"), Closes("cluster")

    monkeypatch.setattr(cluster, "start_fork_server", lambda preload: seen.append("fork server"))
    monkeypatch.setattr(cluster, "start_client", start_client)
    return seen


def test_the_cluster_starts_beside_the_commands_own_work_and_closes_after(monkeypatch):
    """The fork server asked for on this thread, the cluster started on another while
    this one goes on; ``take()`` gives the client; both sides closed on leaving, also
    when the work before ``take()`` raised; a start that failed raises at ``take()``."""
    from calibration import WORKER_MODULES
    from tasrobot.commands.calibrate import _cluster

    seen = _fake_cluster(monkeypatch)
    with _cluster(2) as take:
        assert take().name == "client"
    assert seen[0] == "fork server" and seen[1][:2] == ("started", 2)
    assert seen[1][2].startswith("cluster-start") and seen[1][3] == WORKER_MODULES
    assert seen[2:] == ["client closed", "cluster closed"]

    seen.clear()
    with pytest.raises(KeyError), _cluster(2):
        raise KeyError("before the client was taken")
    assert seen[-2:] == ["client closed", "cluster closed"]

    seen = _fake_cluster(monkeypatch, fail=True)
    with pytest.raises(OSError, match="no ports"), _cluster(3) as take:
        take()
    assert "client closed" not in seen
    with _cluster(1) as take:
        assert take() is None

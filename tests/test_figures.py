"""One joint's identification as Rerun entities (thesis §4.7, Figs 4.7-1 and 4.7-2)."""

import pytest

from identification import figures, workflow


@pytest.fixture(scope="module")
def result(linear_record):
    """The analysis of a 500-sample friction-free body record."""
    return workflow.analyse_record(linear_record(500), step_test=False)


class _FakeRecording:
    def __init__(self):
        self.paths = {}

    def series(self, path, times, values, name=None, **kw):
        assert len(times) == len(values)
        self.paths[path] = len(values)


def test_log_to_recording(result):
    rec = _FakeRecording()
    figures.log_to_recording(result, rec)
    base = "identification/body/"
    names = ("excitation_v", "measured_v", "modelled_v", "equation_error_v", "output_error_v")
    for name in names + ("theta/B1", "theta/A3", "p_diag/A1"):
        assert base + name in rec.paths
    assert rec.paths[base + "measured_v"] == 500
    assert rec.paths[base + "theta/B1"] == 497
    for name in ("autocorrelation", "autocorrelation_bound"):
        assert rec.paths[base + "residuals/" + name] == 25
    for name in ("cross_correlation", "cross_correlation_bound"):
        assert rec.paths[base + "residuals/" + name] == 51
    assert base + "modelled_greybox_v" not in rec.paths  # no grey-box fit
    assert workflow.log_to_recording is figures.log_to_recording  # the entry point's


def test_a_prefix_moves_every_entity(result):
    rec = _FakeRecording()
    figures.log_to_recording(result, rec, prefix="run/3")
    assert rec.paths and all(p.startswith("run/3/") for p in rec.paths)


def test_rerun_recording_reads_back(result, tmp_path):
    from rerun.chunk import RrdReader

    from viz.recording import Recording

    rec = Recording()
    figures.log_to_recording(result, rec)
    path = rec.save(tmp_path / "id.rrd")
    schema = " ".join(str(c) for c in RrdReader(path).store().schema())
    names = ("excitation_v", "measured_v", "modelled_v", "equation_error_v", "output_error_v")
    for name in names + ("theta/A1", "p_diag/B3"):
        assert f"/identification/body/{name}:Scalars:scalars" in schema

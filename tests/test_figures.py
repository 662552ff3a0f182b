"""One joint's identification as Rerun entities (thesis §4.7, Figs 4.7-1 and 4.7-2)."""

import numpy as np
import pytest

from identification import figures, prbs, refinement, validate, workflow
from identification.record_file import ExperimentRecord

PARAMS = {
    "gear": 500.0,
    "motor_constant_nm_per_a": 0.0375572,
    "resistance_ohm": 20.0,
    "inductance_h": 0.303816,
    "inertia_kg_m2": 1.2,
    "damping_nms_per_rad": 1.25,
    "pot_v_per_rad": 20 / np.radians(270),
    "identification_gain": 16.0,
}


@pytest.fixture(scope="module")
def result():
    """The analysis of a 500-sample friction-free body record."""
    lin = workflow.linearised_model(PARAMS)
    truth = refinement.zoh_integrator_model(lin.k, lin.T3, lin.T4, 0.05)
    x = prbs.prbs_codes(0.5, 500)
    y = np.round(validate.simulate(truth, x.astype(float), initial="zero"))
    rec = ExperimentRecord(
        "body", x, y.astype(int), 25000, 2, 0.5, requested_samples=500, twin_parameters=PARAMS
    )
    return workflow.analyse_record(rec, step_test=False)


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

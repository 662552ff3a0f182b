"""The identification run's excitation options: each kind played through the run, its
spectrum printed, a bad value refused in one line naming its option (exit 2)."""

import argparse
import json

import numpy as np
import pytest

from identification import experiment, input_design
from identification.record_file import ExperimentRecord
from tasrobot.cli import main
from tasrobot.excitation_options import (
    add_excitation_arguments,
    excitation_from_args,
    spectrum_lines,
)


def _args(*argv):
    p = argparse.ArgumentParser()
    add_excitation_arguments(p)
    return p.parse_args(list(argv))


SETTINGS = experiment.thesis_settings("body", samples=1000, clock_s=0.01)


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["--excitation", "prbs", "--stages", "7", "--prbs-hold", "3"],
         input_design.prbs(0.5, 1000, stages=7, hold=3)),
        (["--excitation", "multisine", "--band", "0.5", "8"],
         input_design.multisine(0.5, 1000, 0.01, 0.5, 8.0)),
        (["--excitation", "chirp", "--band", "0.2", "20"],
         input_design.chirp(0.5, 1000, 0.01, 0.2, 20.0)),
    ],
)  # fmt: skip
def test_each_kind_is_input_designs_signal(argv, expected):
    exc = excitation_from_args(_args(*argv), SETTINGS)
    assert np.array_equal(exc.codes, expected.codes) and exc.kind == expected.kind
    assert excitation_from_args(_args(), SETTINGS) is None  # SYSID1's PRBS


@pytest.mark.parametrize(
    ("argv", "flag"),
    [
        (["--excitation", "prbs", "--stages", "2"], "--stages"),
        (["--excitation", "prbs", "--prbs-hold", "0"], "--prbs-hold"),
        (["--excitation", "multisine", "--band", "0.001", "0.002"], "--band"),
        (["--excitation", "chirp", "--band", "1", "80"], "--band"),
        (["--stages", "5"], "--stages"),
        (["--excitation", "prbs", "--band", "1", "2"], "--band"),
    ],
)
def test_bad_values_name_their_option(argv, flag):
    with pytest.raises(ValueError, match=f"^{flag}"):
        excitation_from_args(_args(*argv), SETTINGS)


def test_identify_refuses_a_bad_excitation_in_one_line_before_any_run(capsys):
    argv = ["identify", "--joint", "body", "--excitation", "prbs", "--stages", "99"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("tasrobot identify: error: --stages")
    assert main(["identify", "--joint", "body", "--from", "x.npz", "--excitation", "chirp"]) == 2
    assert "--excitation" in capsys.readouterr().err


def test_the_spectrum_lines_show_where_the_power_lies():
    slow = input_design.prbs(0.5, 65535, stages=12, hold=8)
    s = input_design.spectrum_summary(slow, 0.01)
    # a PRBS clocked every 8 samples: its sinc² falls 3 dB at 0.443/(8 T), within a line
    assert s.band_hz[1] == pytest.approx(0.443 / 0.08, abs=100 / 256)
    assert s.rms_v == pytest.approx(0.5, rel=0.01)
    lines = spectrum_lines(slow, 0.01)
    assert "12 stages" in lines[0] and "within 3 dB" in lines[1]
    flat = input_design.spectrum_summary(input_design.prbs(0.5, 4000), 0.01)
    assert flat.band_hz[1] > 40.0  # a one-sample clock: flat to Nyquist


@pytest.mark.slow
def test_identify_plays_the_excitation_and_refuses_bad_values(capsys, monkeypatch):
    from conftest import BODY_PARAMS

    from identification import refinement, validate, workflow

    lin = workflow.linearised_model(BODY_PARAMS)
    truth = refinement.zoh_integrator_model(lin.k, lin.T3, lin.T4, 0.01)
    played = []

    def linear_joint(_twin, settings, *, excitation=None, **_kw):
        played.append(excitation)
        x = np.asarray(excitation)
        y = np.round(validate.simulate(truth, x.astype(float), initial="zero")).astype(int)
        return ExperimentRecord(
            settings.joint, x, y, 10000, 1, settings.level_v,
            requested_samples=settings.samples, twin_parameters=dict(BODY_PARAMS),
        )  # fmt: skip

    monkeypatch.setattr(experiment, "run_experiment", linear_joint)
    monkeypatch.setattr(workflow, "run_experiment", linear_joint)
    argv = ["identify", "--joint", "body", "--model", "models/scene.xml", "--samples", "600",
            "--clock", "0.01", "--method", "thesis", "--excitation", "multisine"]  # fmt: skip
    assert main([*argv, "--band", "0.5", "10", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    expected = input_design.multisine(0.5, 600, 0.01, 0.5, 10.0).codes
    assert np.array_equal(played[0], expected)
    assert np.array_equal(played[1], np.roll(expected, 300))  # the validation run
    assert out["excitation"]["kind"] == "multisine"
    assert len(out["excitation"]["spectrum"]["psd_v2_per_hz"]) > 10
    bad = (([*argv, "--band", "0", "1"], "--band"), ([*argv, "--stages", "5"], "--stages"))
    for args, flag in bad:
        assert main(args) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(f"tasrobot identify: error: {flag}")
    assert len(played) == 2  # refused before any run

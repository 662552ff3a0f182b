"""Excitations beside SYSID1's PRBS (§4.4): maximal-length registers of every length,
multisines, chirps, sines, their spectra, and playing one through the Lab Master."""

import dataclasses

import numpy as np
import pytest

from identification import experiment, input_design, prbs


@pytest.mark.parametrize("stages", sorted(input_design.MAXIMAL_TAPS))
def test_every_register_is_maximal_length(stages):
    period = 2**stages - 1
    seq = input_design.prbs(1.0, min(2 * period, 65535), stages=stages).codes
    rest = seq.size - period
    assert np.array_equal(seq[:rest], seq[period:])
    assert np.sum(seq[:period] > 0) == 2 ** (stages - 1)  # every non-zero state once
    for p in (d for d in range(1, period) if period % d == 0):
        assert not np.array_equal(np.roll(seq[:period], p), seq[:period])  # no shorter period


def test_twelve_stages_is_sysid1_and_hold_stretches_the_clock():
    assert np.array_equal(input_design.prbs(0.5, 4095).codes, prbs.prbs_codes(0.5, 4095))
    held = input_design.prbs(0.5, 60, stages=5, hold=3).codes
    assert np.array_equal(held[::3], input_design.prbs(0.5, 20, stages=5).codes)
    assert np.all(held[0::3] == held[1::3])


def test_multisine_puts_its_power_on_the_band_and_peaks_at_the_level():
    dt, n = 0.05, 2000
    exc = input_design.multisine(1.0, n, dt, 0.5, 2.0)
    assert np.max(np.abs(exc.codes)) == pytest.approx(204.8, abs=1)
    spec = np.abs(np.fft.rfft(exc.codes)) ** 2
    f = np.fft.rfftfreq(n, dt)
    inside = (f >= 0.5) & (f <= 2.0)
    assert spec[inside].sum() > 0.99 * spec.sum()
    lines = np.nonzero(spec > 1e-3 * spec.max())[0]
    assert f[lines].min() >= 0.5 and f[lines].max() <= 2.0


def test_chirp_sine_and_spectrum():
    dt = 0.05
    ch = input_design.chirp(0.5, 1000, dt, 0.2, 4.0)
    assert np.max(np.abs(ch.codes)) <= 103
    f, psd = input_design.spectrum(ch, dt)
    band = (f > 0.3) & (f < 3.5)
    assert psd[band].mean() > 20 * psd[f > 6.0].mean()
    s = input_design.sine(0.5, 400, dt, 1.0)
    assert s.codes[0] == 0 and s.codes[5] == pytest.approx(102.4, abs=1)  # a quarter period


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: input_design.prbs(0.0, 10), "level"),
        (lambda: input_design.prbs(1.0, 10, stages=2), "stages"),
        (lambda: input_design.prbs(1.0, 10, hold=0), "hold"),
        (lambda: input_design.multisine(1.0, 100, 0.05, 3.0, 12.0), "Nyquist"),
        (lambda: input_design.multisine(1.0, 10, 0.05, 0.1, 0.12), "no DFT line"),
        (lambda: input_design.chirp(1.0, 100, 0.05, 0.0, 2.0), "Nyquist"),
        (lambda: input_design.sine(1.0, 0, 0.05, 1.0), "samples"),
    ],
)
def test_bad_designs_are_refused(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_an_excitation_plays_out_of_the_lab_master_as_the_prbs_does():
    from twin.system import Twin

    settings = dataclasses.replace(experiment.thesis_settings("elbow"), samples=40, settle_s=0.2)
    exc = input_design.multisine(0.5, 40, settings.clock_s, 1.0, 5.0)
    rec = experiment.run_experiment(Twin(), settings, excitation=exc.codes)
    assert np.array_equal(rec.input_codes, exc.codes)
    with pytest.raises(ValueError, match="40 integer DAC codes"):
        experiment.run_experiment(Twin(), settings, excitation=exc.codes[:-1])

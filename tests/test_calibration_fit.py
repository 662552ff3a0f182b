"""The one calibration: the fixed-point step, the registry of sources, a fit end to end."""

from __future__ import annotations

import pytest

import thesis
from calibration import fit, measured
from calibration.figure import Figure
from calibration.parameters import params_of_model
from twin.arm import DC_JOINTS, Arm


def _fig(key: str, th: float, tw: float) -> Figure:
    return Figure(key, "test", "shoulder", None, "-", th, tw, 0.1 * abs(th))


def test_correct_scales_each_inverted_parameter_by_its_figure() -> None:
    d = fit.start_design("shoulder")
    plant = thesis.PLANTS["shoulder"]
    figures = [
        _fig("k.shoulder.up", 0.65, 0.60), _fig("k.shoulder.down", 0.665, 0.615),
        _fig("T3.shoulder", plant.t3_s, 2.0 * plant.t3_s),  # far off: clipped to the band
        _fig("T4.shoulder", plant.t4_s, 1.1 * plant.t4_s),
        _fig("D.shoulder", 8.0, 10.0),
        _fig("Vd.shoulder.up", -1.73, -0.865), _fig("Vd.shoulder.down", -2.98, -1.49),
    ]  # fmt: skip
    new = fit.correct(d, figures)
    assert new.k == pytest.approx(d.k * (0.65 + 0.665) / (0.60 + 0.615))
    assert new.t3_s == pytest.approx(plant.t3_s * (1 - fit.POLE_BAND))
    assert new.t4_s == pytest.approx(d.t4_s / 1.1)
    assert new.friction.peak_v == pytest.approx(d.friction.peak_v * 0.8)
    assert new.r_ohm == pytest.approx(min(2.0 * d.r_ohm, 40.0))
    assert new.friction.static_v == d.friction.static_v  # fitted, not inverted


def test_correct_ignores_a_failed_measurement() -> None:
    d = fit.start_design("elbow")
    new = fit.correct(d, [_fig("T3.elbow", 0.01, float("nan"))])
    assert new.t3_s == d.t3_s


def test_every_source_has_the_registry_signature() -> None:
    for source in fit.FIT_SOURCES + fit.REPORT_SOURCES:
        assert callable(source) and source.__module__.startswith("calibration.")
    assert measured.step_figures in fit.FIT_SOURCES


def test_a_small_fit_runs_end_to_end_and_renders_the_joint(monkeypatch) -> None:
    """Two experiment sets on the elbow (rounds 0): the fit's plumbing, not its result."""
    monkeypatch.setattr(fit, "FIT_SOURCES", (measured.ramp_figures, measured.deadspace_figures))
    cal = fit.calibrate(("elbow",), workers=1, rounds=0, budget=1, report_sources=())
    (elbow,) = cal.fits
    assert elbow.evaluations == 2 and {f.key for f in elbow.figures} == {
        "k.elbow.up",
        "k.elbow.down",
        "D.elbow",
    }
    assert cal.objective == pytest.approx(elbow.objective)
    assert '<dcmotor name="elbow"' in cal.text
    assert (
        cal.text.split('<dcmotor name="body"')[1].split("/>")[0]
        == (fit.model_text().split('<dcmotor name="body"')[1].split("/>")[0])
    )


#: Figures outside their band on the committed model too (docs/thesis-notes.md#elbow-t4-pull,
#: #elbow-gravity-table-5-3-1).
KNOWN_OUT = {"T4.elbow", "Vd.elbow.down"}


@pytest.mark.slow
def test_a_calibration_from_scratch_reproduces_the_committed_mjcf() -> None:
    """The whole fit (about 3-8 minutes). Measured on a re-run from the committed model:
    the motor numbers within 4 %, every figure in its band but the two known ones; the
    dry friction's split between its levels and the Stribeck velocity is not pinned down
    by the figures (the shoulder's levels moved 23 %, the Stribeck velocities up to 86 %:
    docs/thesis-notes.md#calibration-reproducibility)."""
    cal = fit.calibrate(DC_JOINTS, workers=2, report_sources=())
    committed = Arm().model
    for joint_fit in cal.fits:
        q, again = params_of_model(committed, joint_fit.joint), joint_fit.params
        for name in ("r_ohm", "k_nm_per_a", "inductance_h", "armature", "damping"):
            assert getattr(again, name) == pytest.approx(getattr(q, name), rel=0.05), name
        assert again.profile == pytest.approx(q.profile, rel=0.05)
        out = {f.key for f in joint_fit.figures if not f.within_band}
        assert out <= KNOWN_OUT | {f"oscillation.{joint_fit.joint}.up"}, out

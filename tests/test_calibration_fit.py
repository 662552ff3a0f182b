"""The one calibration: the fixed-point step, the registry of sources, a fit end to end."""

from __future__ import annotations

import pytest

import thesis
from calibration import fit, measured
from calibration.figure import Figure
from calibration.parameters import params_of_model, recover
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


def test_a_step_is_settled_within_a_fifth_of_its_figures_band() -> None:
    """k's figures have a 10 % band here: a 1.5 % step of k is settled, a 2.5 % one is
    not; a parameter no figure reads (T3 here) is settled whatever it moves."""
    from dataclasses import replace

    d = fit.start_design("shoulder")
    figures = [_fig("k.shoulder.up", 0.65, 0.64), _fig("k.shoulder.down", 0.665, 0.66)]
    assert fit.settled(d, replace(d, k=d.k * 1.015, t3_s=2 * d.t3_s), figures)
    assert not fit.settled(d, replace(d, k=d.k * 1.025), figures)
    assert not fit.settled(d, replace(d, k=d.k / 1.025), figures)


class _Parabola:
    """A stand-in evaluator: the objective is ``scale`` (static level - 2.3 V)², no
    experiment."""

    def __init__(self, scale: float):
        self.scale = scale
        self.values: list[float] = []

    def __call__(self, designs):
        out = []
        for d in designs:
            v = d.friction.static_v
            self.values.append(round(v, 6))
            out.append(fit._Scored(self.scale * (v - 2.3) ** 2, d, None, []))
        return out


@pytest.mark.parametrize(
    "scale, start, visited, found",
    [
        (1e4, 2.3, [2.28, 2.32], 2.3),  # at its minimum: both neighbours, side by side
        (1e4, 2.0, [1.98, 2.02, 2.06, 2.14, 2.3, 2.62], 2.3),  # walks, doubling, past it
        (1e3, 2.32, [2.30, 2.34], 2.32),  # a neighbour lower by less than PROBE_GAIN: stays
    ],
)
def test_the_probe_walks_the_fitted_level_while_the_objective_falls(scale, start, visited, found):
    evaluate = _Parabola(scale)
    d = fit._with_fitted(fit.start_design("elbow"), start)
    best = fit._probe(evaluate, evaluate([d])[0], budget=8)
    assert evaluate.values[1:] == pytest.approx(visited)
    assert best.design.friction.static_v == pytest.approx(found)


def test_the_fit_of_a_calibrated_model_keeps_its_numbers_byte_for_byte(monkeypatch) -> None:
    """The fit from the model's own numbers (cheap sources: the ramps, the dead-space and
    gravity): one evaluation, its step settled, the MJCF text as it was (its numbers
    read back, not derived again: a derived elbow differs in the sixth digit)."""
    sources = (measured.ramp_figures, measured.deadspace_figures, measured.gravity_figures)
    monkeypatch.setattr(fit, "FIT_SOURCES", sources)
    cal = fit.calibrate(("shoulder",), workers=1, report_sources=())
    assert cal.fits[0].evaluations == 1
    assert cal.text == fit.model_text()


def test_the_progress_count_is_the_fits_evaluations() -> None:
    """From scratch the largest count (three rounds of a step and 8 searches, the last
    two); from the model's numbers a calibrated model's: one set, the elbow's two
    neighbours more (the slow test below runs it)."""
    assert fit.evaluations_per_joint(3, 8, 1) == 29
    assert fit.evaluations_per_joint(3, 8, 2) == 58
    assert [fit.evaluations_per_joint(3, 8, 1, j) for j in DC_JOINTS] == [1, 1, 3]


def test_correct_ignores_a_failed_measurement() -> None:
    d = fit.start_design("elbow")
    new = fit.correct(d, [_fig("T3.elbow", 0.01, float("nan"))])
    assert new.t3_s == d.t3_s


def test_every_source_has_the_registry_signature() -> None:
    for source in fit.FIT_SOURCES + fit.REPORT_SOURCES:
        assert callable(source.function) and source.name.startswith("calibration.")
    assert measured.step_figures in fit.FIT_SOURCES


def test_a_small_fit_runs_end_to_end_and_renders_the_joint(monkeypatch) -> None:
    """Two experiment sets on the elbow from scratch (rounds 0): the fit's plumbing, not
    its result."""
    monkeypatch.setattr(fit, "FIT_SOURCES", (measured.ramp_figures, measured.deadspace_figures))
    cal = fit.calibrate(
        ("elbow",), workers=1, rounds=0, budget=1, report_sources=(), from_scratch=True
    )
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


def test_a_model_text_measured_before_is_not_measured_again(monkeypatch, tmp_path) -> None:
    """The fit's memo: the same design's figures come back without a run; another
    design's are measured."""
    from calibration import plan as plans

    monkeypatch.setattr(fit, "FIT_SOURCES", (measured.gravity_figures,))
    runs = []

    def run(calls):
        runs.append(len(calls))
        return plans.serial_map(calls)

    design, text, seen = fit.start_design("elbow"), fit.model_text(), {}
    constants = fit.joint_constants("elbow")
    first = fit._measure(design, text, constants, tmp_path, run, seen)
    again = fit._measure(design, text, constants, tmp_path, run, seen)
    assert runs == [1] and again == first and {f.key for f in first} >= {"Vd.elbow.up"}
    other = fit.correct(design, [_fig("Vd.elbow.up", 2.0, 1.0)])
    fit._measure(other, text, constants, tmp_path, run, seen)
    assert runs == [1, 1] and len(seen) == 2


def test_a_fixed_point_steps_evaluation_leaves_out_the_objective_only_sources(
    monkeypatch, tmp_path
) -> None:
    """Measured for a fixed-point step, a design runs only the sources `fit.correct` reads;
    measured whole, all of them; asked for the step again, the whole measurement serves."""
    from calibration import plan as plans

    monkeypatch.setattr(fit, "FIT_SOURCES", (measured.gravity_figures, measured.ramp_figures))
    monkeypatch.setattr(fit, "OBJECTIVE_ONLY", (measured.ramp_figures,))
    runs = []

    def run(calls):
        runs.append([fn for fn, _ in calls])
        return plans.serial_map(calls)

    design, text, seen = fit.start_design("elbow"), fit.model_text(), {}
    constants = fit.joint_constants("elbow")
    step = fit._measure(design, text, constants, tmp_path, run, seen, inverted_only=True)
    assert runs == [[measured.gravity_figures]] and {f.key[:3] for f in step} == {"Vd."}
    whole = fit._measure(design, text, constants, tmp_path, run, seen)
    assert runs[1] == [measured.gravity_figures, measured.ramp_figures]
    assert [f for f in whole if f.key.startswith("Vd.")] == step
    again = fit._measure(design, text, constants, tmp_path, run, seen, inverted_only=True)
    assert len(runs) == 2 and again == whole


#: Figures outside their band on the committed model too
#: (docs/decisions.md#elbow-gravity-table-5-3-1).
KNOWN_OUT = {"Vd.elbow.down"}
#: How close a rebuild must come to the committed MJCF's numbers
#: (docs/decisions.md#calibration-reproducibility): the search resolves the base static level to
#: 0.02 V of
#: 1.5..3 V, and each fixed-point step leaves a residual of about 1 %.
REBUILD_REL = 0.03


def _committed_design(joint: str):
    j_link, kp, _ = fit.joint_constants(joint)
    return recover(joint, params_of_model(Arm().model, joint), j_link=j_link, pot_v_per_rad=kp)


def test_the_committed_elbow_is_a_fixed_point_of_its_inversion(tmp_path) -> None:
    """One experiment set on the committed elbow (about 5 s): its figures, measured, move
    no inverted parameter by more than 2 % (the fit ends on a fixed-point step), every
    fitted figure is in its band but the known one, and the parameters held fixed are
    `fit.START`'s."""
    design = _committed_design("elbow")
    constants = fit.joint_constants("elbow")
    figures = fit._measure(design, fit.model_text(), constants, tmp_path, fit.plans.serial_map)
    again = fit.correct(design, figures)
    for name in ("k", "t3_s", "t4_s", "r_ohm"):
        assert getattr(again, name) == pytest.approx(getattr(design, name), rel=0.02), name
    assert again.friction.peak_v == pytest.approx(design.friction.peak_v, rel=0.02)
    start = fit.START["elbow"]
    assert design.friction.ratio == pytest.approx(start["ratio"], rel=1e-4)
    assert design.friction.stribeck_rad_s == pytest.approx(start["stribeck_rad_s"], rel=1e-4)
    assert design.viscous_per_s == pytest.approx(start["viscous_per_s"], rel=1e-4)
    out = {f.key for f in figures if f.weight > 0 and not f.within_band}
    assert out <= KNOWN_OUT | {"oscillation.elbow.up"}, out


@pytest.mark.parametrize("joint", [j for j in DC_JOINTS if not fit.FITTED[j]])
def test_a_joint_without_a_fitted_parameter_holds_starts_friction(joint) -> None:
    """The body's and shoulder's base static levels are held (their figures are flat over
    half a volt and more): the committed MJCF holds `fit.START`'s, with its ratio and
    Stribeck velocity."""
    f = _committed_design(joint).friction
    start = fit.START[joint]
    assert f.static_v == pytest.approx(start["static_v"], rel=1e-4)
    assert f.ratio == pytest.approx(start["ratio"], rel=1e-4)
    assert f.stribeck_rad_s == pytest.approx(start["stribeck_rad_s"], rel=1e-4)


@pytest.mark.slow
def test_a_calibration_from_scratch_reproduces_the_committed_mjcf() -> None:
    """The whole fit from `fit.START` (about 3-6 minutes on two cores), one pass with the
    other joints at the committed numbers: every MJCF number of every DC joint within
    `REBUILD_REL` of the committed one, every figure in its band but the known ones."""
    cal = fit.calibrate(DC_JOINTS, workers=2, passes=1, report_sources=(), from_scratch=True)
    committed = Arm().model
    for joint_fit in cal.fits:
        q, again = params_of_model(committed, joint_fit.joint), joint_fit.params
        for name in ("r_ohm", "k_nm_per_a", "inductance_h", "armature", "damping"):
            assert getattr(again, name) == pytest.approx(getattr(q, name), rel=REBUILD_REL), name
        assert again.lugre == pytest.approx(q.lugre, rel=REBUILD_REL)
        assert again.profile == pytest.approx(q.profile, rel=REBUILD_REL)
        out = {f.key for f in joint_fit.figures if not f.within_band}
        assert out <= KNOWN_OUT | {f"oscillation.{joint_fit.joint}.up"}, out


@pytest.mark.slow
def test_the_committed_calibration_is_its_own_fit() -> None:
    """`tasrobot calibrate` at its defaults on the committed MJCF (two workers): every
    joint's step settled and the elbow's neighbours no better by `fit.PROBE_GAIN`, so the
    text comes back byte for byte, from one evaluation per joint and the elbow's two."""
    cal = fit.calibrate(DC_JOINTS, workers=2, report_sources=())
    assert [f.evaluations for f in cal.fits] == [1, 1, 3]
    assert cal.text == fit.model_text()

"""The calibration's figure sources on the committed MJCF, held to the thesis's bounds.

The bands are the issue's: +5 V overshoot at most the larger of Tables 5.5-5 and 5.5-6
plus 1 pp, rise time between 0.8 × and 1.2 × the two tables; −5 V overshoot at most
15 %; §8.1 steady state within 1°; no limit cycle (the last 10 s of a 30 s step within
±1° of the target) from three points along the range, both directions, every DC joint.
"""

from __future__ import annotations

import math
import subprocess
import sys

import pytest

import thesis
from calibration import measured
from twin.arm import DC_JOINTS

#: The issue's bands (body / shoulder / elbow), an oracle independent of the formulas.
ISSUE_OVERSHOOT_MAX = {"body": 3.8, "shoulder": 4.9, "elbow": 10.7}
ISSUE_RISE_BAND = {"body": (2.0, 3.5), "shoulder": (1.0, 1.6), "elbow": (0.8, 2.4)}


@pytest.mark.parametrize("joint", DC_JOINTS)
def test_bands_are_those_between_tables_5_5_5_and_5_5_6(joint) -> None:
    assert measured.overshoot_bound_pct(joint) == pytest.approx(ISSUE_OVERSHOOT_MAX[joint])
    lo, hi = measured.rise_band_s(joint)
    assert (lo, hi) == pytest.approx(ISSUE_RISE_BAND[joint], abs=1e-9)


#: The step claims hold on every DC joint: the body's steps in the default suite, the
#: shoulder's and the elbow's in ``-m slow``.
STEP_JOINTS = [j if j == "body" else pytest.param(j, marks=pytest.mark.slow) for j in DC_JOINTS]


@pytest.fixture(scope="module")
def steps():
    """``steps(joint)``: the joint's step figures, measured on its first use in the module."""
    cache: dict = {}

    def get(joint: str) -> list:
        if joint not in cache:
            cache[joint] = measured.step_figures(None, (joint,))
        return cache[joint]

    return get


@pytest.mark.parametrize("joint", STEP_JOINTS)
def test_no_limit_cycle_from_three_points_both_directions(joint, steps) -> None:
    tails = [f for f in steps(joint) if f.key.startswith("limit_cycle.")]
    assert len(tails) == 2 * len(measured.LIMIT_CYCLE_STARTS_V)
    assert {f.direction for f in tails} == {"up", "down"}
    for f in tails:
        assert f.twin <= 1.0, f"{f.key}: the last 10 s leave the target by {f.twin:.2f} deg"


@pytest.mark.parametrize("joint", STEP_JOINTS)
def test_compensated_steps_within_the_thesis_bands(joint, steps) -> None:
    by_key = {f.key: f for f in steps(joint)}
    up, down = by_key[f"overshoot.{joint}.up"], by_key[f"overshoot.{joint}.down"]
    assert up.twin <= ISSUE_OVERSHOOT_MAX[joint]
    assert down.twin <= 15.0
    lo, hi = ISSUE_RISE_BAND[joint]
    assert lo <= by_key[f"rise.{joint}.up"].twin <= hi
    for direction in ("up", "down"):
        assert by_key[f"steady_state.{joint}.{direction}"].twin <= 1.0  # §8.1
    assert math.isfinite(by_key[f"oscillation.{joint}.up"].twin)
    assert all(f.within_band for f in (up, down, by_key[f"rise.{joint}.up"]))


def test_ramp_deadspace_and_gravity_figures_on_the_committed_model() -> None:
    figs = (measured.ramp_figures(None, DC_JOINTS) + measured.deadspace_figures(None, DC_JOINTS)
            + measured.gravity_figures(None, DC_JOINTS))  # fmt: skip
    by_key = {f.key: f for f in figs}
    assert len(by_key) == len(figs)  # unique keys
    for joint in DC_JOINTS:
        k = thesis.TABLE_5_2_2_K[joint]
        assert by_key[f"k.{joint}.up"].twin == pytest.approx(k.pos, rel=0.05)
        assert by_key[f"k.{joint}.down"].twin == pytest.approx(k.neg, rel=0.05)
        d = thesis.DEAD_SPACE[joint].deadspace_v
        assert by_key[f"D.{joint}"].twin == pytest.approx(d, rel=0.15)
    assert "Vd.body.up" not in by_key  # the body's axis is vertical: no figure
    for direction, th in (("up", -1.73), ("down", -2.98)):
        assert by_key[f"Vd.shoulder.{direction}"].twin == pytest.approx(th, rel=0.15)
    # the twin's forearm is level at mid-range, so its gravity voltage is the same at
    # ±5 V; Table 5.3-1's −0.34 / −2.26 V are not both reachable (models/README.md)
    up, down = by_key["Vd.elbow.up"].twin, by_key["Vd.elbow.down"].twin
    assert up == pytest.approx(down, rel=0.02) and -2.26 < up < -0.34


def test_identification_figures_are_eqs_4_7_5() -> None:
    """T3 and T4 within their 10 % bands, the elbow's T4 too (its former pull against the
    −5 V overshoot: docs/decisions.md#elbow-t4-pull), and to the bit the T3, T4 the §4.7
    identification reports of the same record."""
    from identification.experiment import thesis_settings
    from identification.workflow import analyse_record

    record = measured.identification_record(None, "elbow")
    t3, t4 = measured.identification_record_figures(record)
    assert (t3.key, t4.key) == ("T3.elbow", "T4.elbow") and t3.source == "eqs 4.7-5"
    assert t3.within_band and t4.within_band
    assert t4.twin == pytest.approx(t4.thesis, rel=0.10)
    form = analyse_record(record, settings=thesis_settings("elbow"), step_test=False).form
    assert (t3.twin, t4.twin) == (form.T3, form.T4)


#: The check's analyses run on a record of the body's linear model, then the workflow
#: imported; each step prints which of python-control and matplotlib are loaded.
_ANALYSES_IMPORTS = """
import sys
import numpy as np
from calibration import directional, estimator_checks, measured
from identification import prbs, refinement, validate
from identification.record_file import ExperimentRecord

def loaded():
    print(sorted(m for m in ("control", "matplotlib") if m in sys.modules))

truth = refinement.zoh_integrator_model(3.4, 0.023, 0.041, 0.05)
x = prbs.prbs_codes(0.5, 400)
y = np.round(validate.simulate(truth, x.astype(float), initial="zero")).astype(int)
record = ExperimentRecord("body", x, y, 25000, 2, 0.5, requested_samples=400)
measured.identification_record_figures(record)
estimator_checks.record_figures(record)
directional._simulated_step("body", 5.0)
loaded()
import identification.workflow
loaded()
"""


def test_the_checks_analyses_run_without_python_control() -> None:
    """A worker's analyses of the check (the T3, T4 figures, the estimator's checks,
    Table 5.2-3's simulation) load neither python-control nor the matplotlib it pulls
    (docs/decisions.md#control-where-a-model-leaves); the identification's entry point,
    whose results carry transfer functions, loads both."""
    run = subprocess.run(
        [sys.executable, "-c", _ANALYSES_IMPORTS], capture_output=True, text=True, timeout=300
    )
    assert run.returncode == 0, run.stderr
    assert run.stdout.splitlines() == ["[]", "['control', 'matplotlib']"]


def test_a_model_text_is_compiled_once_per_process_and_each_twin_gets_its_copy(tmp_path):
    """`measured.compiled_model`: the same text twice is one compile, two models of their
    own, equal to a fresh compile; another text written to the same place compiles anew."""
    import numpy as np

    from calibration.write import candidate_scene, model_text
    from twin.arm import compile_arm_model

    measured._compiled.cache_clear()
    scene = candidate_scene(model_text(), tmp_path)
    a, b = measured.compiled_model(scene), measured.compiled_model(scene)
    assert measured._compiled.cache_info().misses == 1 and a is not b
    fresh = compile_arm_model(scene)
    assert np.array_equal(a.actuator_gainprm, fresh.actuator_gainprm)
    assert np.array_equal(a.body_mass, fresh.body_mass) and a.nq == fresh.nq
    a.actuator_gainprm[:] = 0.0
    assert np.array_equal(b.actuator_gainprm, fresh.actuator_gainprm)  # its own copy
    candidate_scene(model_text().replace('resistance="8.14595"', 'resistance="9"'), tmp_path)
    other = measured.compiled_model(scene)
    assert measured._compiled.cache_info().misses == 2
    assert not np.array_equal(other.actuator_gainprm, fresh.actuator_gainprm)


def test_a_scene_of_one_file_is_compiled_and_keyed_by_its_own_text(tmp_path):
    """A scene written as one file (no ``tasrobot0.xml`` beside it, e.g. ``MjSpec.to_xml``
    of the project's scene) compiles; a change to its text compiles anew."""
    import mujoco

    from twin.mjcf.paths import scene_path

    path = tmp_path / "flat.xml"
    path.write_text(mujoco.MjSpec.from_file(str(scene_path())).to_xml())
    measured._compiled.cache_clear()
    a = measured.compiled_model(path)
    assert measured.compiled_model(path).nq == a.nq
    assert measured._compiled.cache_info().misses == 1
    path.write_text(path.read_text() + "\n")
    measured.compiled_model(path)
    assert measured._compiled.cache_info().misses == 2


def test_the_example_job_is_taught_once_per_process_and_each_replay_gets_its_copy(tmp_path):
    """`measured.example_job`: one teaching per process, each caller a copy of its own,
    equal to the job a fresh teaching compiles and loads."""
    import numpy as np

    from controllers.trajectory.replay import EXAMPLE_SESSION, compile_recording, load_job, teach

    measured._example_job.cache_clear()
    a, b = measured.example_job(), measured.example_job()
    assert measured._example_job.cache_info().misses == 1 and a is not b
    teach(EXAMPLE_SESSION, tmp_path / "PICK.DAT", overwrite=True, twin=measured.fresh_twin(None))
    fresh = load_job(compile_recording(tmp_path / "PICK.DAT")[2])
    assert a.to_dict() == fresh.to_dict()
    a.start[:] = -1.0
    assert np.array_equal(b.start, fresh.start) and measured.example_job().to_dict() == b.to_dict()


@pytest.mark.parametrize("start_v, rest_s", [(0.0, 0.5), (4.5, 1.0)])
def test_a_step_runs_samples_do_not_depend_on_how_often_the_host_polls(start_v, rest_s) -> None:
    """The calibration's step runs poll their sweep every `measured.STEP_POLL_S`: the same
    samples and characteristics, to the bit, as the step test's own 20 ms polling (a short
    step here; the calibration's are 30 s)."""
    from lab.steptest import run_step_test

    lag = thesis.LAG_NETWORKS["shoulder"]

    def run(poll_s: float):
        return run_step_test(
            measured.fresh_twin(None),
            joint="shoulder",
            volts=-5.0,
            start_v=start_v,
            duration_s=2.0,
            gain=thesis.AMPLIFIER_GAIN["shoulder"],
            lag_s=(lag.t1_s, lag.t2_s),
            rest_s=rest_s,
            poll_s=poll_s,
        )

    often, seldom = run(0.02), run(measured.STEP_POLL_S)
    assert measured.STEP_POLL_S >= 10 * 0.02
    assert seldom.times_s == often.times_s and seldom.pot_v == often.pot_v
    assert len(often.pot_v) == round(2.0 / often.sample_period_s)
    for name in ("overshoot_pct", "rise_time_s", "steady_state_error_deg", "step_time_s"):
        assert getattr(seldom, name) == getattr(often, name), name

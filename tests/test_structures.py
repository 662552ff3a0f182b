"""ARX structure selection (arxstruc/selstruc): the true orders of simulated ARX systems."""

import numpy as np
import pytest
import scipy.signal

from identification import structures

DT = 0.05
#: (A's coefficients in the "+A_i y" sign of eq. 4.3-8, B, nk) of three ARX systems.
SYSTEMS = {
    "arx221": ([1.5, -0.7], [1.0, 0.5], 1),
    "arx322": ([0.9, 0.2, -0.3], [0.6, -0.4], 2),
    "arx131": ([0.8], [0.3, 0.5, 0.2], 1),
}


def simulate_arx(a, b, nk, n, seed, noise=0.1):
    """u: a random ±1 sequence; y: the ARX system with white equation noise."""
    rng = np.random.default_rng(seed)
    u = rng.choice([-1.0, 1.0], n)
    e = noise * rng.standard_normal(n)
    den = np.r_[1.0, -np.asarray(a)]
    y = scipy.signal.lfilter(np.r_[np.zeros(nk), b], den, u) + scipy.signal.lfilter([1.0], den, e)
    return u, y


@pytest.mark.parametrize("name", sorted(SYSTEMS))
def test_mdl_selects_the_true_orders_in_nine_of_ten_seeds(name):
    a, b, nk = SYSTEMS[name]
    hits = 0
    for seed in range(10):
        u, y = simulate_arx(a, b, nk, 1200, seed)
        rows = structures.arx_grid((u[:600], y[:600]), (u[600:], y[600:]), DT)
        chosen = structures.select(rows)
        hits += (chosen.na, chosen.nb, chosen.nk) == (len(a), len(b), nk)
    assert hits >= 9


def test_scores_follow_their_definitions():
    u, y = simulate_arx(*SYSTEMS["arx221"], 800, 3)
    (row,) = structures.arx_grid((u[:400], y[:400]), (u[400:], y[400:]), DT, na=[2], nb=[2], nk=[1])
    n, d, v = row.equations, row.params, row.loss
    assert d == 4 and n == 400 - 2
    assert row.aic == pytest.approx(n * np.log(v) + 2 * d)
    assert row.fpe == pytest.approx(v * (1 + d / n) / (1 - d / n))
    assert row.mdl == pytest.approx(n * np.log(v) + d * np.log(n))
    assert v == pytest.approx(0.01, rel=0.25)  # the equation noise's variance


def test_bad_criterion_and_an_unfittable_grid_are_refused():
    u, y = simulate_arx(*SYSTEMS["arx221"], 100, 0)
    with pytest.raises(ValueError, match="criterion"):
        structures.select(structures.arx_grid((u, y), (u, y), DT), "bic")
    with pytest.raises(ValueError, match="no structure"):
        structures.arx_grid((u[:20], y[:20]), (u, y), DT, na=[9], nb=[9], nk=[1])


def _quantised_joint(truth, rotation, n):
    """SYSID1's PRBS (rotated) through a ZOH-sampled k/(s(T3 s+1)(T4 s+1)), from rest,
    the output rounded to whole ADC codes (the twin's only noise on a frictionless joint)."""
    from identification import prbs, validate

    x = prbs.prbs_codes(0.5, 4095, rotation)[:n].astype(float)
    return x, np.round(validate.simulate(truth, x, initial="zero"))


def test_the_oe_grid_of_zoh_structures_finds_three_poles_at_ten_ms():
    """A 10 ms record of the body's linear model, quantised: OE(3,3,1) on the grid of ZOH
    structures (the Steiglitz–McBride start finds it where the ARX start stalls), its
    poles within 5 % of the truth's. The twin's own joints: the slow test."""
    from conftest import BODY_PARAMS

    from identification import pem, refinement, workflow

    lin = workflow.linearised_model(BODY_PARAMS)
    dt = 0.01
    truth = refinement.zoh_integrator_model(lin.k, lin.T3, lin.T4, dt)
    est, val = (_quantised_joint(truth, r, 1200) for r in (0, 2048))
    rows = structures.oe_grid(est, val, dt, orders=(2, 3, 4), nk=(1,))
    chosen = structures.select(rows)
    assert (chosen.na, chosen.nb, chosen.nk) == (3, 3, 1)
    assert {(r.na, r.nb) for r in rows} <= {(2, 2), (3, 3), (4, 4)}
    m = pem.estimate("oe", *est, dt, nk=1, nb=3, nf=3)
    poles = np.sort(np.roots(np.r_[1.0, m.f]).real)
    np.testing.assert_allclose(poles, np.sort(np.roots(np.r_[1.0, -truth.a]).real), rtol=0.05)
    assert m.loss == pytest.approx(1 / 12, rel=0.15)  # the rounding's variance


def test_the_oe_grid_scores_increments_so_a_load_that_differs_between_records_drifts_nothing():
    """The body's quantised linear model with a constant load (a drive offset) of −0.5
    code on the estimation record and +0.5 on the validation record: simulated with the
    estimation's offset the validation error drifts (a ramp through the integrator, its
    mean square many times the rounding's 1/12); its increments are the rounding's, whose
    variance is 2/12, and the grid finds OE(3,3,1) (docs/decisions.md#oe-increments)."""
    from conftest import BODY_PARAMS

    from identification import pem, prbs, refinement, validate, workflow

    lin = workflow.linearised_model(BODY_PARAMS)
    dt = 0.01
    truth = refinement.zoh_integrator_model(lin.k, lin.T3, lin.T4, dt)

    def record(rotation, load):
        x = prbs.prbs_codes(0.5, 4095, rotation)[:1200].astype(float)
        return x, np.round(validate.simulate(truth, x + load, initial="zero"))

    est, val = record(0, -0.5), record(2048, 0.5)
    rows = structures.oe_grid(est, val, dt, orders=(2, 3, 4), nk=(1, 2), offset=True)
    best = structures.select(rows)
    assert (best.na, best.nb, best.nk) == (3, 3, 1)
    assert best.loss == pytest.approx(2 / 12, rel=0.15)
    m = pem.estimate("oe", *est, dt, nk=1, nb=3, nf=3, offset=True)
    drift = val[1] - scipy.signal.lfilter(np.r_[0.0, m.b], np.r_[1.0, m.f], val[0] + m.offset)
    assert np.mean(drift[4:] ** 2) > 10 / 12


def test_on_a_simulated_oe_system_the_oe_grid_finds_the_true_order_in_nine_of_ten_seeds():
    """A ZOH-sampled 1/((0.05 s + 1)(0.2 s + 1)) at 10 ms (OE(2,2,1), no integrator), white
    output noise, ten seeds: scored on the increments the grid still finds its order."""
    dt = 0.01
    num, den, _ = scipy.signal.cont2discrete(([1.0], np.polymul([0.05, 1], [0.2, 1])), dt)
    hits = 0
    for seed in range(10):
        rng = np.random.default_rng(seed)
        u = rng.choice([-1.0, 1.0], 1600)
        y = scipy.signal.lfilter(np.ravel(num), den, u) + 0.01 * rng.standard_normal(u.size)
        est, val = (u[:800], y[:800]), (u[800:], y[800:])
        best = structures.select(structures.oe_grid(est, val, dt, orders=(1, 2, 3)))
        hits += (best.na, best.nb, best.nk) == (2, 2, 1)
    assert hits >= 9


@pytest.mark.slow
@pytest.mark.parametrize("joint", ["body", "elbow"])
def test_on_the_twins_frictionless_joint_the_oe_grid_finds_the_true_order(tmp_path, joint):
    """SYSID2 at a 10 ms clock (4000 samples), ten PRBS rotations on the frictionless
    twin, each validated on the next: OE(3,3,1) in at least 9 of 10, its time constants
    within 5 % of the MJCF's finite-difference truth (docs/decisions.md#zoh-order-selection),
    and OE(3,3,1)'s 95 % intervals holding the true F (its poles 1, e^(−T/T3), e^(−T/T4))
    in at least 9 of the 10 (docs/decisions.md#pem-covariance)."""
    from identification.experiment import run_experiment, thesis_settings
    from twin.modelling.altered import PlantChanges, write_altered_model
    from twin.modelling.true_linear import linear_model_fd
    from twin.system import Twin

    path = write_altered_model(PlantChanges(joint=joint, friction=False), tmp_path / "f.xml")
    dt = 0.01
    records = [
        run_experiment(
            Twin(model_path=path),
            thesis_settings(joint, clock_s=dt, samples=4000, rotation=400 * seed),
        )
        for seed in range(10)
    ]
    pose = records[0].twin_parameters["joint_angles_rad"]
    truth = linear_model_fd(path, joint, joint_angles_rad=pose)
    codes = [(r.input_codes.astype(float), r.output_codes.astype(float)) for r in records]
    hits = 0
    for seed in range(10):
        rows = structures.oe_grid(codes[seed], codes[(seed + 1) % 10], dt)
        best = structures.select(rows)
        hits += (best.na, best.nb, best.nk) == (3, 3, 1)
    assert hits >= 9
    from identification import pem

    true_f = np.poly([1.0, np.exp(-dt / truth.T3), np.exp(-dt / truth.T4)])[1:]
    held = 0
    for seed in range(10):
        m = pem.estimate("oe", *codes[seed], dt, nk=1, nb=3, nf=3)
        ci = m.intervals()[3:]
        held += bool(np.all((ci[:, 0] <= true_f) & (true_f <= ci[:, 1])))
    assert held >= 9
    poles = np.sort(np.roots(np.r_[1.0, m.f]).real)[:2]
    np.testing.assert_allclose(sorted(-dt / np.log(poles)), [truth.T3, truth.T4], rtol=0.05)


@pytest.mark.slow
def test_on_the_twins_frictionless_shoulder_an_input_offset_gives_the_true_order(tmp_path):
    """The shoulder carries gravity's torque about its axis (the body's sag tilts it off
    the fixture's gravity): a drive offset that ramps the output, and a load that differs
    between rotations. With the offset estimated and the validation error's increments
    scored, the OE grid finds OE(3,3,1) in at least 9 of ten rotations and the true F lies
    within OE(3,3,1)'s intervals in at least 9 (docs/decisions.md#zoh-order-selection,
    docs/decisions.md#oe-increments)."""
    from identification import pem
    from identification.experiment import run_experiment, thesis_settings
    from twin.modelling.altered import PlantChanges, write_altered_model
    from twin.modelling.true_linear import linear_model_fd
    from twin.system import Twin

    path = write_altered_model(PlantChanges(joint="shoulder", friction=False), tmp_path / "f.xml")
    dt = 0.01
    records = [
        run_experiment(
            Twin(model_path=path),
            thesis_settings("shoulder", clock_s=dt, samples=4000, rotation=400 * seed),
        )
        for seed in range(10)
    ]
    truth = linear_model_fd(
        path, "shoulder", joint_angles_rad=records[0].twin_parameters["joint_angles_rad"]
    )
    true_f = np.poly([1.0, np.exp(-dt / truth.T3), np.exp(-dt / truth.T4)])[1:]
    codes = [(r.input_codes.astype(float), r.output_codes.astype(float)) for r in records]
    hits = held = 0
    for seed in range(10):
        rows = structures.oe_grid(codes[seed], codes[(seed + 1) % 10], dt, offset=True)
        best = structures.select(rows)
        hits += (best.na, best.nb, best.nk) == (3, 3, 1)
        ci = pem.estimate("oe", *codes[seed], dt, nb=3, nf=3, offset=True).intervals()[3:6]
        held += bool(np.all((ci[:, 0] <= true_f) & (true_f <= ci[:, 1])))
    assert hits >= 9 and held >= 9

"""Bench figures of the identification workbench for ``tasrobot bench`` (thesis §4.7).

* :func:`rls_bench` — RLS (SYSID3, window 1, P0 = 100·I) over a 4,095-sample record:
  ``rls_4095_ms`` (target ≤ 50 ms), beside the 204.75 s of real time the record spans at
  T = 0.05 s, and the literal covariance-form loop's time for comparison.
* :func:`identification_bench` — the three-joint §4.7 programme (experiments on fresh
  twins, estimation, refinement, conversion, comparison) with the thesis's settings, on
  two worker processes, run `REPEATS` times: ``identification_wall_s`` (the median
  repeat's wall; target ≤ 30 s on two cores), beside the simulated seconds;
  ``identification_cost_ratio``, the median over the repeats of each one's wall over
  bare ``mj_step``'s wall for the summed simulated time of its experiments on one core,
  the bare runs interleaved with the repeats (`twin.cost.paired_cost`: each repeat
  against the mean of the bare runs on either side), so a drift of the machine's speed
  meets both (target ≤ 1.2: the identification on two cores within a fifth of bare
  physics on one), with the repeats' spread ``identification_cost_spread_pct``; and the
  project's acceptance figures on the first repeat (time constants within 10 % of the
  twin's linearised model and of eqs 4.7-5; gain within 20 % of G_id × the step-test k).
* :func:`greybox_bench` — the friction-aware grey-box stage of ``identify``
  (:mod:`identification.greybox`, its starts as the workflow runs them) on the body's
  record at the thesis's settings (4,095 samples, 204.75 s simulated), the experiment
  excluded: ``identification_greybox_wall_s`` (target ≤ 30 s, judged on one free core)
  and the same wait as ``greybox_joint_wall_s`` (target ≤ 5 s, judged on two free
  cores), beside its CPU seconds (any rollout threads included),
  evaluations, rollouts, the simulated seconds they stepped and the physics floor (bare
  ``mj_step`` of the one-joint model for the same steps, CPU seconds and half of them:
  the wall time on two cores), and the compiled rollout's own CPU seconds for those
  steps (the fit's rollouts are stepped in C, ``twin.joint_plant``).
* :func:`identify_bench` — the default ``tasrobot identify --joint body`` on a fresh twin
  (:func:`identification.workflow.identify_joint` as the command calls it: the
  experiment, the fresh validation record, the step test, the black-box, the grey-box
  (the second start when the first fit's residual tests fail and it left its start
  behind), and the validation):
  ``identify_joint_wall_s`` (target ≤ 15 s on two free cores) and its CPU seconds.
"""

from __future__ import annotations

import resource
import time
from collections.abc import Callable

import numpy as np

from identification import arx, prbs, refinement, validate
from identification.workflow import identify_joint, identify_joints

__all__ = [
    "rls_bench",
    "identification_bench",
    "greybox_bench",
    "identify_bench",
    "acceptance",
    "run_bench",
    "cpu_seconds",
]


def cpu_seconds() -> float:
    """CPU seconds of this process so far, every thread's (the rollouts' too), user and
    system (``resource.getrusage``)."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def rls_bench(repeats: int = 5) -> dict:
    """Best-of-``repeats`` time of RLS over 4,095 samples (a body-like record)."""
    x = prbs.prbs_codes(0.5).astype(float)
    model = refinement.zoh_integrator_model(3.0, 0.0215, 0.0519, 0.05)
    y = np.round(validate.simulate(model, x, initial="zero"))
    best = best_loop = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        arx.recursive_least_squares(x, y, 0.05, p0=100.0)
        best = min(best, time.perf_counter() - t0)
    t0 = time.perf_counter()
    arx.recursive_least_squares(x, y, 0.05, p0=100.0, method="covariance")
    best_loop = time.perf_counter() - t0
    return {
        "rls_4095_ms": 1e3 * best,
        "rls_4095_simulated_s": len(x) * 0.05,
        "rls_4095_covariance_loop_ms": 1e3 * best_loop,
    }


def acceptance(results: dict[str, dict]) -> dict:
    """The acceptance checks on :func:`identify_joints` results: errors and pass flags."""
    out: dict = {}
    for joint, r in results.items():
        errs = r["time_constant_errors"]
        gain = r["gain"]
        t_errs = [abs(v) if v is not None else np.inf for v in errs.values()]
        ratio = gain.get("identified_over_gid_step_k")
        out[joint] = {
            **{k: v for k, v in errs.items()},
            "gain_over_gid_step_k": ratio,
            "time_constants_within_10pct": bool(max(t_errs) <= 0.10),
            "gain_within_20pct": bool(ratio is not None and abs(ratio - 1.0) <= 0.20),
        }
    return out


#: Repeats of the three-joint identification behind its figures (odd: the median is one).
REPEATS = 3


def identification_bench(
    workers: int = 2,
    overrides: dict | None = None,
    progress: Callable[[str], None] | None = None,
    repeats: int = REPEATS,
) -> dict:
    """Wall time of the three-joint §4.7 identification against bare ``mj_step``'s, with
    the acceptance figures (module docstring).

    The bare reference's twin is made first (so every repeat forks its workers from a
    process that has compiled the model); then the first repeat, and a bare run after
    each repeat, stepping the simulated seconds of the repeats' experiments (the same in
    every repeat: fresh twins, the same settings), all on the wall clock. Each repeat
    after the first is set against the mean of the bare runs on either side, the first
    against the one after it.

    Parameters
    ----------
    workers
        Worker processes of each repeat.
    overrides
        `identification.experiment.thesis_settings` overrides for every joint.
    progress
        ``progress(joint)`` as each joint of a repeat finishes.
    repeats
        Repeats, >= 1.

    Returns
    -------
    dict
        ``identification_wall_s`` (the median repeat's, s), ``identification_cost_ratio``
        (the median repeat's wall over the bare runs' around it), its spread and each
        repeat's ratio, the simulated seconds, the per-joint walls and the acceptance
        figures of the first repeat, and its results.
    """
    import statistics

    from twin.cost import BareReference, paired_cost
    from twin.system import Twin

    bare = BareReference(twin := Twin())
    runs: list[tuple[float, dict]] = []

    def run() -> None:
        t0 = time.perf_counter()
        results = identify_joints(workers=workers, overrides=overrides, progress=progress)
        runs.append((time.perf_counter() - t0, results))

    run()  # the first repeat: its experiments' simulated seconds size the bare runs
    simulated = float(sum(r["simulated_s"] for r in runs[0][1].values()))
    nsteps = round(simulated / twin.dt)
    bares = [bare.seconds(nsteps, time.perf_counter)]
    for _ in range(repeats - 1):
        run()
        bares.append(bare.seconds(nsteps, time.perf_counter))
    around = [bares[0]] + [0.5 * (a + b) for a, b in zip(bares[:-1], bares[1:], strict=True)]
    walls = [w for w, _ in runs]
    pairs = iter(zip(walls, around, strict=True))
    cost = paired_cost(lambda clock: next(pairs), repeats, clock=time.perf_counter)
    results = runs[0][1]
    return {
        "identification_wall_s": statistics.median(w for w, _ in runs),
        "identification_simulated_s": simulated,
        "identification_cost_ratio": cost.cost_ratio,
        "identification_cost_spread_pct": cost.pair_spread_pct,
        "identification_cost_ratios": [w / b for w, b in zip(walls, around, strict=True)],
        "identification_bare_wall_s": cost.bare_cpu_s,
        "identification_repeats": repeats,
        "workers": workers,
        "per_joint_wall_s": {j: r["wall_s"] for j, r in results.items()},
        "acceptance": acceptance(results),
        "results": results,
    }


def greybox_bench() -> dict:
    """Wall and CPU time of the grey-box stage of ``identify`` on the body's §4.7 record
    (:func:`identification.greybox.fit_greybox_from_blackbox`: from the model's values,
    then from the black-box's when the residual tests fail and the fit left its start
    behind), with its evaluations, the rollouts of every start's fit, the simulated
    seconds they stepped and the physics floor: bare ``mj_step`` of the one-joint model
    for those steps, measured in the same run (CPU seconds, and half of them: over two
    cores), beside the compiled rollout's own CPU seconds for the same steps
    (:mod:`twin.joint_plant`) and the engine the fit stepped with (``compiled``, or
    ``mujoco`` under ``TASROBOT_GREYBOX=mujoco``)."""
    from identification.experiment import run_experiment, thesis_settings
    from identification.greybox import fit_greybox_from_blackbox
    from identification.workflow import analyse_record
    from twin.modelling.joint_parameters import JointParameters
    from twin.modelling.single_joint import JointPlant
    from twin.system import Twin

    record = run_experiment(Twin(), thesis_settings("body"))
    form = analyse_record(record, step_test=False).form
    t0, c0 = time.perf_counter(), cpu_seconds()
    g = fit_greybox_from_blackbox(record, None, None, k=form.k, t3=form.T3, t4=form.T4)
    wall, cpu = time.perf_counter() - t0, cpu_seconds() - c0
    simulated = record.samples * record.sample_interval_s
    plant = JointPlant(JointParameters.from_dict(record.twin_parameters))
    steps = round(g.rollouts * simulated / plant.params.physics_dt_s)
    bare = steps * plant.bare_cpu_per_step()
    return {
        "identification_greybox_engine": plant.engine,
        "identification_greybox_compiled_cpu_s": steps * plant.bare_cpu_per_step(engine="compiled"),
        "identification_greybox_wall_s": wall,
        "greybox_joint_wall_s": wall,
        # On a loaded machine the wall time is inflated, the CPU time much less.
        "identification_greybox_cpu_s": cpu,
        "identification_greybox_evaluations": g.evaluations,
        "identification_greybox_rollouts": g.rollouts,
        "identification_greybox_simulated_s": simulated,
        "identification_greybox_rollout_simulated_s": g.rollouts * simulated,
        "identification_greybox_bare_cpu_s": bare,
        "identification_greybox_floor_wall_s": bare / 2,
    }


def identify_bench(
    joint: str = "body",
    *,
    progress: Callable[[float, float], None] | None = None,
    stage: Callable[[str], None] | None = None,
    evaluation: Callable[[object], None] | None = None,
) -> dict:
    """Wall and CPU time of the default ``tasrobot identify --joint JOINT`` on a fresh twin.

    Parameters
    ----------
    joint
        The DC joint.
    progress, stage, evaluation
        Optional: :func:`identification.workflow.identify_joint`'s ``progress``,
        ``stage`` and each grey-box evaluation (``greybox_progress``), as the command
        shows them.

    Returns
    -------
    dict
        ``identify_joint_wall_s``, ``identify_joint_cpu_s`` (s) and the grey-box's
        evaluations over every start it ran.
    """
    from identification.experiment import thesis_settings
    from identification.prbs import PERIOD
    from twin.system import Twin

    settings = thesis_settings(joint)
    t0, c0 = time.perf_counter(), cpu_seconds()
    evaluations = [0]

    def count(it) -> None:
        evaluations[0] += 1
        if evaluation is not None:
            evaluation(it)

    identify_joint(
        Twin(),
        joint,
        settings=settings,
        method="both",
        validation_rotation=(settings.rotation + 2048) % PERIOD,
        step_test=True,
        greybox_progress=count,
        progress=progress,
        stage=stage,
    )
    return {
        "identify_joint_wall_s": time.perf_counter() - t0,
        "identify_joint_cpu_s": cpu_seconds() - c0,
        "identify_joint_greybox_evaluations": evaluations[0],
    }


def run_bench(progress: Callable[[str], None] | None = None) -> dict:
    """Flat ``name: value`` figures for ``tasrobot bench``."""
    rls = rls_bench()
    ident = identification_bench(progress=progress)
    return {
        **greybox_bench(),
        **identify_bench(),
        "rls_4095_ms": rls["rls_4095_ms"],
        "rls_4095_simulated_s": rls["rls_4095_simulated_s"],
        "identification_wall_s": ident["identification_wall_s"],
        "identification_cost_ratio": ident["identification_cost_ratio"],
        "identification_cost_spread_pct": ident["identification_cost_spread_pct"],
        "identification_simulated_s": ident["identification_simulated_s"],
    }

"""Measurement topic ``fresh_fit``: MATLAB ``compare``'s fits on fresh records (thesis §4.7).

What the generalisation verdict of :mod:`identification.findings` is calibrated on
(docs/decisions.md#identification-fresh-fit): on the committed MJCF at the thesis's
settings, four PRBS rotations of each joint (the first, + 2048, + 4096, + 6144 samples,
one twin after the other as ``tasrobot identify`` runs them), the black-box identified on
each of the first two and its simulation (initial state estimated) and ``k``-step
prediction fits on all four; and a model of the committed MJCF's joint on a record of
an altered plant of the same joint (:data:`identification.coverage.PLANTS`). Run by
``make measurements`` (``python -m tasrobot.measurements --only fresh_fit``).
"""

from __future__ import annotations

from dataclasses import replace

__all__ = ["HORIZONS", "measure"]

#: The prediction horizons measured (samples).
HORIZONS = (1, 5, 10, 20)


def _fits(model, rec) -> list[float]:
    from identification.validate import fit_percent, predict, simulate_estimated_start

    x, y = rec.input_codes.astype(float), rec.output_codes.astype(float)
    sim = fit_percent(y, simulate_estimated_start(model, x, y))
    return [sim] + [fit_percent(y, predict(model, x, y, h)) for h in HORIZONS]


def _same_plant(joint: str) -> list[list]:
    """Rows of one joint: each model on its own record and on the fresh ones."""
    from identification.experiment import run_experiment, thesis_settings
    from identification.prbs import PERIOD
    from identification.workflow import analyse_record
    from twin.system import Twin

    s = thesis_settings(joint)
    twin = Twin()
    recs = [
        run_experiment(twin, replace(s, rotation=(s.rotation + 2048 * j) % PERIOD))
        for j in range(4)
    ]
    rows = []
    for i in range(2):
        model = analyse_record(recs[i], settings=s, step_test=False).refinement.model
        for j, rec in enumerate(recs):
            rows.append([joint, i, j, "own" if i == j else "fresh", *_fits(model, rec)])
    return rows


def _other_plant(index: int) -> list:
    """A model of the committed MJCF's joint on its own record and on an altered plant's."""
    import tempfile
    from pathlib import Path

    from identification.coverage import PLANTS
    from identification.experiment import run_experiment, thesis_settings
    from identification.workflow import analyse_record
    from twin.modelling.altered import write_altered_model
    from twin.system import Twin

    name, ch = PLANTS[index]
    s = thesis_settings(ch.joint)
    with tempfile.TemporaryDirectory() as tmp:
        path = write_altered_model(ch, Path(tmp) / "plant.xml")
        other = run_experiment(Twin(model_path=str(path)), s)
    own = run_experiment(Twin(), s)
    model = analyse_record(own, settings=s, step_test=False).refinement.model
    return [name, *_fits(model, own)[3:4], *_fits(model, other)[3:4]]


def measure() -> list:
    """The topic's sections (:class:`tasrobot.measurements.Section`).

    Returns
    -------
    list of Section
        The same-plant fits per joint, model and record; the other-plant fits.
    """
    from tasrobot.measurements import Section

    cols = ["joint", "model (record)", "record", "", "simulation fit (%)"]
    cols += [f"{h}-step prediction fit (%)" for h in HORIZONS]
    rows = [r for joint in ("body", "shoulder", "elbow") for r in _same_plant(joint)]
    same = Section(
        "Same plant: own and fresh records",
        "The committed MJCF at the thesis's settings: the black-box identified on record 0 "
        "or 1 of four PRBS rotations (the first, then + 2048 samples each, on one twin), "
        "its MATLAB compare fits on every record (NRMSE, %; simulation with the initial "
        "state estimated). Records 0 and 2 are one sample apart in the PRBS.",
        cols,
        rows,
    )
    other = Section(
        "Another plant's record",
        "The black-box of the committed MJCF's joint: its 10-step prediction fit on its own "
        "record and on the record of an altered plant of that joint (%).",
        ["plant", "own record", "altered plant's record"],
        [_other_plant(i) for i in (0, 2, 4, 5)],
    )
    return [same, other]

"""A saved experiment, ready for :func:`identification.workflow.analyse_record` (thesis §4.7).

A record written by ``tasrobot identify --record`` or a bench CSV
(:mod:`identification.record_file`), with the model's joint parameters it is compared
against and an optional second record for the fit on fresh data; the experiment
settings a saved record was taken with; and its provenance: the plant (MJCF) it names,
and whether another MJCF is that plant (:func:`same_model`).
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

from identification.estimation import MIN_SAMPLES
from identification.experiment import ExperimentSettings
from identification.record_file import ExperimentRecord
from thesis import SYSID_MAX_SAMPLES
from twin.analog_board import DEFAULT_IDENTIFICATION_GAIN

__all__ = ["SavedExperiment", "load_saved", "record_settings", "record_plant", "same_model"]


class SavedExperiment(NamedTuple):
    """A saved experiment ready for :func:`analyse_record` (:func:`load_saved`)."""

    record: ExperimentRecord
    #: The model's joint parameters
    #: (:meth:`twin.modelling.joint_parameters.JointParameters.to_dict`), or None
    #: to use the record's own.
    model_parameters: dict | None
    #: A second experiment on the same joint, for the fit on fresh data, or None.
    validation_record: ExperimentRecord | None
    #: The MJCF ``model`` named (``--model``), or None.
    model_path: str | None = None


def record_plant(rec: ExperimentRecord) -> str | None:
    """The MJCF a record names: its ``twin_parameters``' ``model_path``, the project's
    scene for a record of the default twin (which names none), None for a record without
    the twin's parameters (a bench CSV).

    Parameters
    ----------
    rec : ExperimentRecord
        A record from the twin or a file.

    Returns
    -------
    str or None
        The path.
    """
    from twin.mjcf.paths import scene_path

    params = rec.twin_parameters or {}
    if not params:
        return None
    path = params.get("model_path")
    return str(path) if path else str(scene_path())


def same_model(a: str | Path | None, b: str | Path | None) -> bool | None:
    """Do two MJCF paths name the same plant: the same file, or two files of the same
    bytes? None when either is None or cannot be read (a record from another machine).

    Parameters
    ----------
    a, b : str or Path or None
        The paths.

    Returns
    -------
    bool or None
        The verdict, or None when it cannot be made.
    """
    if a is None or b is None:
        return None
    pa, pb = Path(a), Path(b)
    try:
        if pa.resolve() == pb.resolve():
            return True
        return pa.read_bytes() == pb.read_bytes()
    except OSError:
        return None


def load_saved(path, joint: str, *, model=None, validation_path=None) -> SavedExperiment:
    """A record (``.npz`` or CSV, :func:`identification.record_file.load_any`) to analyse: at
    least :data:`~identification.estimation.MIN_SAMPLES` samples; the joint's parameters
    from ``model`` (an MJCF scene; at the record's own pose when it names one) when given,
    or from the project's scene when the record carries none (a bench CSV), which the
    record then takes as its ``twin_parameters``. A record of the twin keeps its own
    parameters (the plant it was taken on) for the linear column and the dead-space.

    Parameters
    ----------
    path : str or Path
        The record's file.
    joint : str
        ``body``, ``shoulder`` or ``elbow``.
    model : str or Path, optional
        An MJCF scene whose joint parameters the record is compared against.
    validation_path : str or Path, optional
        A second record of the joint, for the fit on fresh data.

    Returns
    -------
    SavedExperiment
        The record, the model's parameters (None to use the record's) and the second
        record (or None).
    """
    from identification.record_file import check_twin_parameters, load_any
    from twin.mjcf.paths import scene_path
    from twin.modelling.joint_parameters import model_joint_parameters

    record = load_any(path, joint)
    if record.samples < MIN_SAMPLES:
        raise ValueError(
            f"{path} has {record.samples} samples; identification needs at least {MIN_SAMPLES}"
        )
    check_twin_parameters(path, record.twin_parameters, joint, complete=True)
    params = None
    if model is not None or not record.twin_parameters:
        # the model's parameters at the record's own pose, when the record has one
        pose = (record.twin_parameters or {}).get("joint_angles_rad") or None
        params = model_joint_parameters(
            model or scene_path(), joint, joint_angles_rad=pose
        ).to_dict()
        if not record.twin_parameters:
            record.twin_parameters = params
    fresh = load_any(validation_path, joint) if validation_path is not None else None
    if fresh is not None:
        check_twin_parameters(validation_path, fresh.twin_parameters, joint, complete=True)
    return SavedExperiment(record, params, fresh, None if model is None else str(model))


def record_settings(record: ExperimentRecord) -> ExperimentSettings:
    """The settings a saved record was taken with.

    Parameters
    ----------
    record : ExperimentRecord
        A record, from the twin or from a file.

    Returns
    -------
    ExperimentSettings
        Its joint, level (V), clock (s), sample count, rotation, limit, channel, gain and
        analog board rate.
    """
    return ExperimentSettings(
        joint=record.joint,
        level_v=record.level_v,
        clock_s=record.sample_interval_s,
        samples=max(1, min(SYSID_MAX_SAMPLES, record.requested_samples or record.samples)),
        rotation=record.rotation,
        output_limit_code=record.output_limit_code,
        dac_channel=record.dac_channel,
        identification_gain=record.twin_parameters.get(
            "identification_gain", DEFAULT_IDENTIFICATION_GAIN
        ),
        analog_rate_hz=record.twin_parameters.get("analog_rate_hz"),
    )

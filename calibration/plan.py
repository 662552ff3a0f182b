"""The calibration's experiments as independent tasks, run one by one or on Dask (§4.7, §5.2-5.5).

Every figure source (`calibration.measured.Source`) measures each joint on fresh twins of
one MJCF, so its experiments do not depend on each other: a source's figures for several
joints are its figures for each joint in turn, and `calibration.measured.step_figures`
splits further into its six ±5 V steps (`calibration.measured.step_grid`). :func:`plan`
turns sources and joints into those independent calls (:class:`Part`: the calls of one
source and joint, and how their results become figures), :func:`measure` runs them
through a *map* (``map(calls) -> results``, in order) and joins the figures in the order
the sources would have given them. :func:`serial_map` runs the calls here;
:func:`dask_map` runs them as tasks on a Dask client (:mod:`parallel.cluster`), so the
figures are the same either way, only sooner on two cores.

The whole-arm sources (`WHOLE_ARM`: the teach-and-replay moves every joint at once) are
one call for all joints. The sources that read one joint's §4.7 record (`ON_RECORD`: the
identification figures and the estimator's checks) are each a call on an :class:`Of`
argument, the record's experiment: a map runs an :class:`Of` once however many calls
take it (on Dask, a task the others depend on), so a plan of both sources runs the §4.7
experiment once per joint.

On Dask the tasks are handed out longest first (`LONGEST_FIRST`): a free worker takes
the longest waiting experiment, so the short ones fill the end and both workers finish
together (docs/decisions.md#calibration-in-a-minute).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from calibration import directional, estimator_checks, measured
from calibration.figure import Figure

__all__ = [
    "LONGEST_FIRST",
    "ON_RECORD",
    "WHOLE_ARM",
    "Call",
    "Of",
    "Part",
    "plan",
    "measure",
    "measure_each",
    "serial_map",
    "serial_runs",
    "dask_map",
    "priority",
]

#: A call: a picklable function and its arguments (any of them an :class:`Of`).
Call = tuple[Callable, tuple]
#: Sources measured once for all the joints (the whole arm moves in one experiment).
WHOLE_ARM: tuple[measured.Source, ...] = (measured.replay_figures,)
#: Sources whose figures of a joint come from its §4.7 record alone: source -> the
#: function of the record (`calibration.measured.identification_record`) giving them.
ON_RECORD: dict[measured.Source, Callable] = {
    measured.identification_figures: measured.identification_record_figures,
    estimator_checks.measure_figures: estimator_checks.record_figures,
}

#: The experiments' functions from the longest to the shortest, as each runs alone
#: (docs/measurements/profiles.md, "Calibration check"); the §4.7 experiment first, since
#: its analyses wait for it. A function not listed comes after them all.
LONGEST_FIRST: tuple[Callable, ...] = (
    measured.identification_record,
    measured.replay_figures,
    directional.measure_figures,
    measured.step_run,
    estimator_checks.record_figures,
    measured.identification_record_figures,
    measured.deadspace_figures,
    measured.ramp_figures,
    measured.gravity_figures,
)


def priority(fn: Callable) -> int:
    """``fn``'s Dask priority by `LONGEST_FIRST` (higher runs first; 0 unlisted).

    Parameters
    ----------
    fn
        An experiment's function (a wrapper of one: its ``__wrapped__``).

    Returns
    -------
    int
        From ``len(LONGEST_FIRST)`` (the longest) down to 1; 0 for a function not listed.
    """
    fn = getattr(fn, "__wrapped__", fn)
    return len(LONGEST_FIRST) - LONGEST_FIRST.index(fn) if fn in LONGEST_FIRST else 0


@dataclass(frozen=True)
class Of:
    """A call's argument that is the result of the call ``fn(*args)`` (``args`` plain
    values), run once per map however many calls take it (equal :class:`Of` s are one)."""

    fn: Callable
    args: tuple


@dataclass(frozen=True)
class Part:
    """One source's independent calls for one joint (or all, for a whole-arm source).

    Attributes
    ----------
    calls
        The calls, each an independent experiment.
    join
        ``join(results) -> list[Figure]``: the source's figures from the calls' results
        (in the calls' order).
    """

    calls: tuple[Call, ...]
    join: Callable[[list], list[Figure]]


def _first(results: list) -> list[Figure]:
    return results[0]


class _StepJoin:
    """`calibration.measured.step_join` bound to a model and joint (picklable, comparable)."""

    def __init__(self, model_path: Path | None, joint: str):
        self.model_path, self.joint = model_path, joint

    def __call__(self, results: list) -> list[Figure]:
        return measured.step_join(self.model_path, self.joint, results)


def plan(
    sources: Sequence[measured.Source], model_path: Path | None, joints: tuple[str, ...]
) -> list[Part]:
    """The independent calls of ``sources`` on ``joints``, in the order of their figures.

    Parameters
    ----------
    sources
        Figure sources, ``source(model_path, joints) -> list[Figure]``.
    model_path
        MJCF scene, None for the project's.
    joints
        DC joints, in order.

    Returns
    -------
    list of Part
        Per source, one part per joint (one for a `WHOLE_ARM` source).
    """
    parts = []
    for source in sources:
        if source in WHOLE_ARM:
            parts.append(Part(((source, (model_path, tuple(joints))),), _first))
        elif source in ON_RECORD:
            parts.extend(
                Part(
                    ((ON_RECORD[source], (Of(measured.identification_record, (model_path, j)),)),),
                    _first,
                )
                for j in joints
            )
        elif source is measured.step_figures:
            for joint in joints:
                calls = tuple(
                    (measured.step_run, (model_path, joint, start, volts))
                    for start, volts in measured.step_grid()
                )
                parts.append(Part(calls, _StepJoin(model_path, joint)))
        else:
            parts.extend(Part(((source, (model_path, (j,))),), _first) for j in joints)
    return parts


def measure(parts: Sequence[Part], run: Callable[[list[Call]], list]) -> list[Figure]:
    """Run every call of ``parts`` through ``run`` at once and join their figures.

    Parameters
    ----------
    parts
        From :func:`plan` (the parts of several plans may be concatenated).
    run
        ``run(calls) -> results`` in the calls' order (:func:`serial_map`, :func:`dask_map`).

    Returns
    -------
    list of Figure
        The parts' figures, in the parts' order.
    """
    return measure_each([parts], run)[0]


def measure_each(
    groups: Sequence[Sequence[Part]], run: Callable[[list[Call]], list]
) -> list[list[Figure]]:
    """:func:`measure` of several plans through one ``run`` (on a cluster, side by side).

    Parameters
    ----------
    groups
        Plans (each a sequence of :class:`Part`).
    run
        ``run(calls) -> results`` in the calls' order.

    Returns
    -------
    list of list of Figure
        Each plan's figures, in the plans' order.
    """
    calls = [c for parts in groups for p in parts for c in p.calls]
    results = run(calls)
    out: list[list[Figure]] = []
    i = 0
    for parts in groups:
        figures: list[Figure] = []
        for p in parts:
            figures.extend(p.join(results[i : i + len(p.calls)]))
            i += len(p.calls)
        out.append(figures)
    return out


def _call(fn: Callable, args: tuple):
    return fn(*args)


def _resolved(args: tuple, value: Callable[[Of], object]) -> tuple:
    """``args`` with each :class:`Of` replaced by ``value(of)``."""
    return tuple(value(a) if isinstance(a, Of) else a for a in args)


def serial_runs(calls: list[Call]) -> Iterator[tuple[Callable, tuple, object, bool]]:
    """Run ``calls`` here one by one, each :class:`Of` argument once, before its first
    taker (an :class:`Of`'s own arguments are plain values).

    Parameters
    ----------
    calls
        The calls.

    Yields
    ------
    tuple
        ``(fn, args, result, is_of)`` as each call (or :class:`Of`, ``is_of`` True) has
        run, in the order run: the time between two yields is that one run's.
    """
    memo: dict[Of, object] = {}
    for fn, args in calls:
        for of in dict.fromkeys(a for a in args if isinstance(a, Of) and a not in memo):
            memo[of] = of.fn(*of.args)
            yield of.fn, of.args, memo[of], True
        yield fn, args, fn(*_resolved(args, memo.__getitem__)), False


def serial_map(calls: list[Call], done: Callable[[int], None] | None = None) -> list:
    """Each call in turn, here (:func:`serial_runs`).

    Parameters
    ----------
    calls
        The calls.
    done
        ``done(1)`` after each call, or None.

    Returns
    -------
    list
        Their results, in order.
    """
    out = []
    for _, _, result, is_of in serial_runs(calls):
        if not is_of:
            out.append(result)
            if done is not None:
                done(1)
    return out


def dask_map(client, done: Callable[[int], None] | None = None) -> Callable[[list[Call]], list]:
    """A map running each call as a task on ``client``'s cluster, longest first
    (:func:`priority`; an :class:`Of`'s task by its own function).

    Parameters
    ----------
    client
        A ``distributed.Client`` (:func:`parallel.cluster.embedded_client`).
    done
        ``done(1)`` as each task finishes, or None.

    Returns
    -------
    callable
        ``run(calls) -> results``, in the calls' order.
    """
    from parallel.cluster import map_ordered

    def run(calls: list[Call]) -> list:
        memo: dict = {}  # Of -> its task's future, which the calls taking it wait for

        def future(of: Of):
            if of not in memo:
                memo[of] = client.submit(
                    _call, of.fn, of.args, pure=False, priority=priority(of.fn)
                )
            return memo[of]

        tasks = [(fn, _resolved(args, future)) for fn, args in calls]
        ranks = [priority(fn) for fn, _ in calls]
        return map_ordered(client, _call, tasks, done=done, priorities=ranks)

    return run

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
together (docs/decisions.md#calibration-in-a-minute). A joint's six steps are six
:class:`Of` arguments of one call, their join (:func:`step_join`), so that on Dask the
join runs where the steps ran and only the figures come back.

The experiments are named, not imported (:class:`Task`, :data:`MEASURED`): the process
that plans and hands out the tasks imports none of the modules that run them, only the
workers do (docs/decisions.md#calibration-start-up).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from calibration.figure import Figure

__all__ = [
    "JOIN",
    "LONGEST_FIRST",
    "MEASURED",
    "RUN",
    "ON_RECORD",
    "WHOLE_ARM",
    "Call",
    "Of",
    "Part",
    "Task",
    "Tasks",
    "plan",
    "measure",
    "measure_each",
    "runs_of",
    "serial_map",
    "serial_runs",
    "dask_map",
    "priority",
    "step_join",
]


class Task:
    """A module's function by its name (``"module:function"``), imported where it is
    first called: on a worker, not in the process that plans and hands out the tasks.

    Pickled as its name; equal to another `Task` of the name and to the function itself
    (so ``measured.step_run in (Task("calibration.measured:step_run"),)`` holds).
    """

    __slots__ = ("name", "_fn")

    def __init__(self, name: str):
        if ":" not in name:
            raise ValueError(f"a task is named 'module:function', got {name!r}")
        self.name, self._fn = name, None

    @property
    def function(self) -> Callable:
        """The named function (its module imported at the first use)."""
        if self._fn is None:
            module, _, attr = self.name.partition(":")
            self._fn = getattr(importlib.import_module(module), attr)
        return self._fn

    def __call__(self, *args):
        return self.function(*args)

    def __reduce__(self):
        return Task, (self.name,)

    def __eq__(self, other) -> bool:
        if isinstance(other, Task):
            return other.name == self.name
        module, qualname = getattr(other, "__module__", None), getattr(other, "__qualname__", None)
        if module is None or qualname is None:
            return NotImplemented
        return f"{module}:{qualname}" == self.name

    def __hash__(self) -> int:
        return hash(self.name)

    def __repr__(self) -> str:
        return f"Task({self.name!r})"


class Tasks:
    """A module's functions as :class:`Task` s, by attribute (``Tasks("m").f`` is
    ``Task("m:f")``), without importing the module."""

    def __init__(self, module: str):
        self._module = module

    def __getattr__(self, name: str) -> Task:
        if name.startswith("_"):
            raise AttributeError(name)
        return Task(f"{self._module}:{name}")


#: `calibration.measured`'s experiments and analyses, by name.
MEASURED = Tasks("calibration.measured")
_ESTIMATOR = Tasks("calibration.estimator_checks")
_DIRECTIONAL = Tasks("calibration.directional")

#: The names of the calibration's tasks on Dask (its groups): the experiments, and the
#: calls on their results (:func:`dask_map`).
RUN, JOIN = "calibration_run", "calibration_join"
#: A figure source, ``source(model_path, joints) -> list[Figure]`` (a function or its `Task`).
Source = Callable[[Path | None, tuple[str, ...]], list[Figure]]
#: A call: a picklable function and its arguments (any of them an :class:`Of`).
Call = tuple[Callable, tuple]
#: Sources measured once for all the joints (the whole arm moves in one experiment).
WHOLE_ARM: tuple[Source, ...] = (MEASURED.replay_figures,)
#: Sources whose figures of a joint come from its §4.7 record alone: source -> the
#: function of the record (`calibration.measured.identification_record`) giving them.
ON_RECORD: dict[Source, Callable] = {
    MEASURED.identification_figures: MEASURED.identification_record_figures,
    _ESTIMATOR.measure_figures: _ESTIMATOR.record_figures,
}

#: The experiments' functions from the longest to the shortest, as each runs alone
#: (docs/measurements/profiles.md, "Calibration check"); the §4.7 experiment first, since
#: its analyses wait for it. A function not listed comes after them all.
LONGEST_FIRST: tuple[Callable, ...] = (
    MEASURED.identification_record,
    MEASURED.replay_figures,
    _DIRECTIONAL.measure_figures,
    MEASURED.step_run,
    _ESTIMATOR.record_figures,
    MEASURED.identification_record_figures,
    MEASURED.deadspace_figures,
    MEASURED.ramp_figures,
    MEASURED.gravity_figures,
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


def step_join(model_path: Path | None, joint: str, *runs) -> list[Figure]:
    """`calibration.measured.step_join` of one joint's `calibration.measured.step_grid`
    runs, given one argument each (each an :class:`Of`: on Dask, the join's inputs).

    Parameters
    ----------
    model_path, joint
        The MJCF scene (None: the project's) and the DC joint.
    *runs
        Its step tests' results, in the grid's order.

    Returns
    -------
    list of Figure
        `calibration.measured.step_figures`'s figures of the joint.
    """
    return MEASURED.step_join(model_path, joint, list(runs))


def plan(sources: Sequence[Source], model_path: Path | None, joints: tuple[str, ...]) -> list[Part]:
    """The independent calls of ``sources`` on ``joints``, in the order of their figures.

    Parameters
    ----------
    sources
        Figure sources, ``source(model_path, joints) -> list[Figure]`` (functions or
        their :class:`Task` s).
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
        on_record = [fn for s, fn in ON_RECORD.items() if source == s]
        if source in WHOLE_ARM:  # a Task equals its function (Task.__eq__)
            parts.append(Part(((source, (model_path, tuple(joints))),), _first))
        elif on_record:
            for j in joints:
                record = Of(MEASURED.identification_record, (model_path, j))
                parts.append(Part(((on_record[0], (record,)),), _first))
        elif source == MEASURED.step_figures:
            for joint in joints:
                runs = tuple(
                    Of(MEASURED.step_run, (model_path, joint, start, volts))
                    for start, volts in _step_grid()
                )
                parts.append(Part(((step_join, (model_path, joint, *runs)),), _first))
        else:
            parts.extend(Part(((source, (model_path, (j,))),), _first) for j in joints)
    return parts


def _step_grid() -> tuple[tuple[float, float], ...]:
    """`calibration.measured.step_grid`, without importing the experiments here."""
    from calibration.measured import step_grid

    return step_grid()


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


class Held:
    """An :class:`Of`'s result on Dask, held on its worker for the calls taking it: Dask
    tells the client the type of every result it holds (unpickling it there), and this
    type's module is one the client has imported, unlike the experiments' records."""

    def __init__(self, value):
        self.value = value


def _held(fn: Callable, args: tuple) -> Held:
    return Held(fn(*args))


def _call(fn: Callable, args: tuple):
    return fn(*(a.value if isinstance(a, Held) else a for a in args))


def _function(fn: Callable) -> Callable:
    """The function a :class:`Task` names (imported here); any other callable itself."""
    return fn.function if isinstance(fn, Task) else fn


def _resolved(args: tuple, value: Callable[[Of], object]) -> tuple:
    """``args`` with each :class:`Of` replaced by ``value(of)``."""
    return tuple(value(a) if isinstance(a, Of) else a for a in args)


def runs_of(calls: Sequence[Call]) -> int:
    """The runs of ``calls``: each call and each distinct :class:`Of` once (what a map's
    ``done`` counts).

    Parameters
    ----------
    calls
        The calls.

    Returns
    -------
    int
        The number of runs.
    """
    ofs = {a for _, args in calls for a in args if isinstance(a, Of)}
    return len(calls) + len(ofs)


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
        run, in the order run (``fn`` the function itself, a :class:`Task`'s imported):
        the time between two yields is that one run's.
    """
    memo: dict[Of, object] = {}
    for fn, args in calls:
        for of in dict.fromkeys(a for a in args if isinstance(a, Of) and a not in memo):
            memo[of] = of.fn(*of.args)
            yield _function(of.fn), of.args, memo[of], True
        yield _function(fn), args, fn(*_resolved(args, memo.__getitem__)), False


def serial_map(calls: list[Call], done: Callable[[int], None] | None = None) -> list:
    """Each call in turn, here (:func:`serial_runs`).

    Parameters
    ----------
    calls
        The calls.
    done
        ``done(1)`` after each run (a call or an :class:`Of`: :func:`runs_of` in all), or None.

    Returns
    -------
    list
        The calls' results, in order.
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
    (:func:`priority`; an :class:`Of`'s task by its own function), each :class:`Of` a
    task of its own that the calls taking it wait for, on the worker.

    The experiments (the :class:`Of` s and the calls that take none) are one group of
    tasks (`RUN`), the calls on :class:`Of` s another (`JOIN`): Dask queues the first's
    tasks on the scheduler and hands each free worker the longest waiting one, and
    sends a join to a worker once its inputs are done (preferring one holding them).

    Parameters
    ----------
    client
        A ``distributed.Client`` (:func:`parallel.cluster.embedded_client`).
    done
        ``done(1)`` as each task finishes (a call's or an :class:`Of`'s: :func:`runs_of`
        in all), or None.

    Returns
    -------
    callable
        ``run(calls) -> results``, in the calls' order.
    """
    from parallel.cluster import map_ordered, task_key

    def run(calls: list[Call]) -> list:
        ofs = dict.fromkeys(a for _, args in calls for a in args if isinstance(a, Of))
        memo = {  # Of -> its task's future, which the calls taking it wait for
            of: client.submit(
                _held, of.fn, of.args, pure=False, priority=priority(of.fn), key=task_key(RUN)
            )
            for of in sorted(ofs, key=lambda of: -priority(of.fn))
        }
        tasks = [(fn, _resolved(args, memo.__getitem__)) for fn, args in calls]
        names = [JOIN if any(isinstance(a, Of) for a in args) else RUN for _, args in calls]
        return map_ordered(
            client,
            _call,
            tasks,
            done=done,
            priorities=[priority(fn) for fn, _ in calls],
            inputs=list(memo.values()),
            names=names,
        )

    return run

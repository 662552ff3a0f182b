"""Sampled signals of a run, kept for plots and Rerun recordings.

A :class:`Trace` is a growable table of float columns against simulated time. The
scheduler appends one row at its trace rate; nothing here knows about MuJoCo or Rerun.
The 3D arm is recomputed from logged ``qpos`` columns (see :func:`qpos_names`), so a
trace need not carry body poses.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["ArmMotion", "Trace", "qpos_names", "qpos_of"]


def qpos_names(model) -> list[str]:
    """Column names for a MuJoCo model's generalised positions.

    Parameters
    ----------
    model
        A compiled ``MjModel``.

    Returns
    -------
    list of str
        ``qpos[0]`` .. ``qpos[nq-1]``.
    """
    return [f"qpos[{i}]" for i in range(model.nq)]


def qpos_of(trace: Trace, nq: int) -> np.ndarray:
    """The generalised positions recorded in ``trace``.

    Parameters
    ----------
    trace
        A trace with the ``qpos[i]`` columns.
    nq
        The model's number of generalised positions.

    Returns
    -------
    numpy.ndarray
        Shape ``(T, nq)``.
    """
    return np.column_stack([trace.column(f"qpos[{i}]") for i in range(nq)])


@dataclass(frozen=True)
class ArmMotion:
    """The arm's generalised positions during a run, on the run's own clock.

    Plain arrays only, so that it crosses a process boundary (an identification run in a
    worker) and is drawn later with :meth:`viz.recording.Recording.log_arm`.
    """

    #: Sample times (s) from the run's start.
    times_s: np.ndarray
    #: ``(T, nq)`` generalised positions at those times.
    qpos: np.ndarray

    @classmethod
    def from_trace(cls, trace: Trace, start_s: float, stop_s: float) -> ArmMotion:
        """The ``qpos`` rows of ``trace`` between two times, their times counted from the first.

        Parameters
        ----------
        trace
            A trace with the ``qpos[i]`` columns.
        start_s, stop_s
            The window (s, inclusive).

        Returns
        -------
        ArmMotion
        """
        nq = sum(name.startswith("qpos[") for name in trace.names)
        t = trace.times
        keep = (t >= start_s - 1e-9) & (t <= stop_s + 1e-9)
        return cls(t[keep] - start_s, qpos_of(trace, nq)[keep])


class Trace:
    """A table of float signals sampled against simulated time (s).

    Parameters
    ----------
    names
        Column names, unique.
    capacity
        Initial number of rows; the table doubles when full, so nothing is lost.
    """

    def __init__(self, names: Sequence[str], capacity: int = 1024):
        names = list(names)
        if len(set(names)) != len(names):
            raise ValueError("trace column names must be unique")
        if capacity < 1:
            raise ValueError(f"capacity must be >= 1, got {capacity}")
        self.names = names
        self._index = {name: i for i, name in enumerate(names)}
        self._times = np.empty(capacity)
        self._data = np.empty((capacity, len(names)))
        self._n = 0

    def __len__(self) -> int:
        return self._n

    def append(self, t: float, values: Iterable[float]) -> None:
        """Add one row.

        Parameters
        ----------
        t
            Simulated time (s).
        values
            One value per column, in column order.
        """
        if self._n == self._times.shape[0]:
            self._grow()
        row = self._data[self._n]
        row[:] = values
        self._times[self._n] = t
        self._n += 1

    def _grow(self) -> None:
        cap = 2 * self._times.shape[0]
        times = np.empty(cap)
        times[: self._n] = self._times[: self._n]
        data = np.empty((cap, len(self.names)))
        data[: self._n] = self._data[: self._n]
        self._times, self._data = times, data

    @property
    def times(self) -> np.ndarray:
        """Sample times (s), a view of the recorded rows."""
        return self._times[: self._n]

    def column(self, name: str) -> np.ndarray:
        """One signal's samples.

        Parameters
        ----------
        name
            A column name.

        Returns
        -------
        numpy.ndarray
            A view of the samples so far.
        """
        try:
            return self._data[: self._n, self._index[name]]
        except KeyError:
            raise KeyError(f"no trace column {name!r}; columns are {self.names}") from None

    def rows(self, start: int, stop: int | None = None) -> Trace:
        """A new trace holding copies of rows ``start:stop`` (for streaming a run in pieces).

        Parameters
        ----------
        start
            First row.
        stop
            Row after the last; None for the end.

        Returns
        -------
        Trace
        """
        stop = self._n if stop is None else min(int(stop), self._n)
        start = max(0, min(int(start), stop))
        out = Trace(self.names, max(1, stop - start))
        out._times[: stop - start] = self._times[start:stop]
        out._data[: stop - start] = self._data[start:stop]
        out._n = stop - start
        return out

    def as_dict(self) -> dict[str, np.ndarray]:
        """All columns (copies) keyed by name, plus ``"time"``.

        Returns
        -------
        dict of str to numpy.ndarray
        """
        out = {"time": self.times.copy()}
        for name in self.names:
            out[name] = self.column(name).copy()
        return out

"""What a sweep shows: per figure and axis value, mean, spread, min, max; and PNG plots.

:func:`summarise` groups the runs that worked by each axis value in turn and gives, for
every figure, the count, mean, sample standard deviation (the spread; NaN for one run),
min and max of its finite values, and how many of those runs gave a warning
(``flagged``). :func:`plot` draws one PNG per figure beside the table: one panel per
numeric axis, every run as a dot (a flagged run ringed in red), the mean ± one standard
deviation as a line and band; the values of another axis (a text axis first, such as the
lag network, or else the next numeric one, if it has at most 8 values) are separate
lines, so a figure's dependence on one axis can be read for each value of the other (for
example T3 against the PRBS level at each friction scale).
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from files import folder_file, write_bytes
from records import Record
from sweep.runs import ResultRow
from sweep.spec import SweepSpec

__all__ = ["SummaryRow", "summarise", "plot"]


@dataclass(frozen=True)
class SummaryRow(Record):
    """One figure's statistics over the runs at one value of one axis."""

    figure: str
    axis: str
    value: object
    n: int
    mean: float
    std: float
    min: float
    max: float
    #: Runs in the group that gave a warning.
    flagged: int = 0


def _stats(values: list[float]) -> tuple[int, float, float, float, float]:
    v = np.asarray([x for x in values if math.isfinite(x)], dtype=float)
    if v.size == 0:
        return 0, math.nan, math.nan, math.nan, math.nan
    std = float(v.std(ddof=1)) if v.size > 1 else math.nan
    return int(v.size), float(v.mean()), std, float(v.min()), float(v.max())


def summarise(rows: list[ResultRow], spec: SweepSpec) -> list[SummaryRow]:
    """Statistics of every figure at every value of every axis (all runs without axes).

    Parameters
    ----------
    rows : list of ResultRow
        The runs (those with an error are left out).
    spec : SweepSpec
        The sweep (its axes and figures).

    Returns
    -------
    list of SummaryRow
        One per figure, axis and axis value, in the spec's order.
    """
    ok = [r for r in rows if not r.error]
    axes = spec.axes or {"(all runs)": ["all"]}
    out = []
    for figure in spec.figures:
        for axis, values in axes.items():
            for value in values:
                group = [r for r in ok if axis not in spec.axes or r.params.get(axis) == value]
                n, mean, std, lo, hi = _stats([r.figures.get(figure, math.nan) for r in group])
                flagged = sum(1 for r in group if r.flagged)
                out.append(SummaryRow(figure, axis, value, n, mean, std, lo, hi, flagged))
    return out


#: The legend entry of a flagged run's ring.
_FLAG_LABEL = "gave a warning"


def _panel(
    ax, rows: list[ResultRow], figure: str, axis: str, other: str | None, spec: SweepSpec
) -> None:
    groups = spec.axes[other] if other else [None]
    for g in groups:
        sel = [r for r in rows if other is None or r.params.get(other) == g]
        xs = [float(r.params[axis]) for r in sel]
        ys = [r.figures.get(figure, math.nan) for r in sel]
        label = (
            None
            if other is None
            else f"{other} = {g:g}"
            if isinstance(g, float)
            else f"{other} = {g}"
        )
        dots = ax.plot(xs, ys, "o", alpha=0.45, ms=4, label=label)
        flagged = [(x, y) for x, y, r in zip(xs, ys, sel, strict=True) if r.flagged]
        if flagged:
            fx, fy = zip(*flagged, strict=True)
            ax.plot(fx, fy, "o", mfc="none", mec="red", ms=8, mew=1.2, label=_FLAG_LABEL)
        line = []
        for v in spec.axes[axis]:
            _, mean, std, _, _ = _stats([y for x, y in zip(xs, ys, strict=True) if x == v])
            line.append((float(v), mean, 0.0 if math.isnan(std) else std))
        line.sort()
        x, m, s = (np.array(c) for c in zip(*line, strict=True))
        ax.plot(x, m, "-", color=dots[0].get_color())
        ax.fill_between(x, m - s, m + s, color=dots[0].get_color(), alpha=0.15)
    ax.set_xlabel(axis)
    ax.set_ylabel(figure)
    ax.grid(True, alpha=0.3)
    handles, labels = ax.get_legend_handles_labels()
    keep = {}
    for h, lab in zip(handles, labels, strict=True):
        keep.setdefault(lab, h)  # one "flagged" entry however many lines have one
    if other is not None or _FLAG_LABEL in keep:
        ax.legend(list(keep.values()), list(keep), fontsize=7)


def _group_axis(spec: SweepSpec, axis: str) -> str | None:
    """The axis whose values are separate lines in ``axis``'s panel: a text axis first."""
    others = sorted((a for a in spec.axes if a != axis), key=lambda a: a not in _text_axes(spec))
    return others[0] if others and len(spec.axes[others[0]]) <= 8 else None


def _text_axes(spec: SweepSpec) -> list[str]:
    return [a for a, v in spec.axes.items() if not all(isinstance(x, int | float) for x in v)]


def plot(rows: list[ResultRow], spec: SweepSpec, out: str | Path) -> list[Path]:
    """One PNG per figure in folder ``out`` (numeric axes only).

    Parameters
    ----------
    rows : list of ResultRow
        The runs (those with an error are left out).
    spec : SweepSpec
        The sweep (its name, axes and figures).
    out : str or Path
        The folder the PNGs go to.

    Returns
    -------
    list of Path
        The files written (none without a run that worked or a numeric axis).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if not r.error]
    numeric = [a for a in spec.axes if a not in _text_axes(spec)]
    if not ok or not numeric:
        return []
    files = []
    for figure in spec.figures:
        fig, axs = plt.subplots(1, len(numeric), figsize=(4.8 * len(numeric), 3.6), squeeze=False)
        for ax, axis in zip(axs[0], numeric, strict=True):
            _panel(ax, ok, figure, axis, _group_axis(spec, axis), spec)
        fig.suptitle(f"{spec.name}: {figure} ({len(ok)} runs)")
        fig.tight_layout()
        path = folder_file(out, f"{figure}.png", "plot name")
        buf = io.BytesIO()
        fig.savefig(buf, dpi=100, format="png")
        plt.close(fig)
        files.append(write_bytes(path, buf.getvalue(), overwrite=True, follow_links=False))
    return files

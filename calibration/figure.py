"""One measured figure of the thesis beside the twin's (the calibration objective's unit).

A `Figure` names where the thesis gives the value (table, equation or section), the
joint and direction it belongs to, the thesis's value and the twin's, and how the one
objective weighs their difference: the residual is ``(twin - thesis) / scale``, where
``scale`` is the tolerance the figure is held to (a relative band times the thesis's
value, or an absolute band such as 1°), so a residual of ±1 sits on the bound and the
objective is the weighted sum of squared residuals. A module of figures holds the weight
of each kind of figure it reports in one `Weights`.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import ClassVar

from records import Record

__all__ = ["Figure", "Weights", "objective"]


@dataclass(frozen=True)
class Figure(Record):
    """One figure: the thesis's value, the twin's, and its place in the objective.

    ``key`` is unique within a report (for instance ``"k.body.up"``); ``source`` is the
    thesis's table, equation or section (``"Table 5.2-2"``); ``joint`` and ``direction``
    (``"up"``/``"down"``/``None``) place it; ``scale`` is the band in the figure's
    ``unit`` that a residual of 1 stands for; ``weight`` its weight in the objective (0:
    reported only). ``bound_only`` figures count only when they pass their bound (an
    overshoot "at most", a steady-state error "within"). ``scale_below`` (optional) is
    the band below the thesis's value where it differs from the band above (a rise time
    within 0.8..2.4 s about 2.0 s); None: the band is symmetric. ``thesis``, ``twin`` and
    ``scale`` are held as Python floats whatever numeric type they are given in (numpy
    scalars included).
    """

    key: str
    source: str
    joint: str | None
    direction: str | None
    unit: str
    thesis: float
    twin: float
    scale: float
    weight: float = 1.0
    bound_only: bool = False
    scale_below: float | None = None

    derived: ClassVar[tuple[str, ...]] = ("residual", "within_band")
    json_none_for_nan: ClassVar[bool] = True

    def __post_init__(self) -> None:
        for name in ("thesis", "twin", "scale"):
            object.__setattr__(self, name, float(getattr(self, name)))
        if not (math.isfinite(self.scale) and self.scale > 0):
            raise ValueError(f"figure {self.key}: scale must be a positive number")
        if not (math.isfinite(self.weight) and self.weight >= 0):
            raise ValueError(f"figure {self.key}: weight must be a non-negative number")
        below = self.scale_below
        if below is not None and not (math.isfinite(below) and below > 0):
            raise ValueError(f"figure {self.key}: scale_below must be a positive number")

    @property
    def residual(self) -> float:
        """``(twin - thesis) / scale``; for a ``bound_only`` figure 0 inside the bound; NaN
        when the twin could not measure the figure (`objective` charges it 10)."""
        if not math.isfinite(self.twin):
            return math.nan
        diff = self.twin - self.thesis
        scale = self.scale_below if diff < 0 and self.scale_below is not None else self.scale
        r = diff / scale
        if self.bound_only:
            return max(0.0, r)
        return r

    @property
    def within_band(self) -> bool:
        """Whether the twin's value lies within the figure's band (|residual| <= 1); a
        ``bound_only`` figure's band is its bound (the twin at or below it)."""
        if not math.isfinite(self.twin):
            return False
        if self.bound_only:
            return self.residual <= 1e-9
        return abs(self.residual) <= 1.0 + 1e-9


def objective(figures: list[Figure] | tuple[Figure, ...]) -> float:
    """The weighted sum of squared residuals; a figure the twin could not measure
    (non-finite) counts as a residual of 10 (a failed experiment is far off, not free)."""
    total = 0.0
    for f in figures:
        r = f.residual if math.isfinite(f.twin) else 10.0
        total += f.weight * r * r
    return total


class Weights(Mapping[str, float]):
    """The weight of each kind of figure a module reports, in the one objective.

    A read-only mapping from the kind's name (``"k"``, ``"vd"``, ``"pole"``, ...) to its
    weight (a non-negative number; 0: reported only); :meth:`replace` gives the weights
    with some changed.

    Parameters
    ----------
    **weights : float
        Each kind's weight.
    """

    def __init__(self, **weights: float) -> None:
        for kind, w in weights.items():
            number = isinstance(w, int | float) and not isinstance(w, bool)
            if not (number and math.isfinite(w) and w >= 0):
                raise ValueError(f"the weight of {kind} must be a non-negative number, got {w!r}")
        self._weights = {kind: float(w) for kind, w in weights.items()}

    def __getitem__(self, kind: str) -> float:
        return self._weights[kind]

    def __iter__(self) -> Iterator[str]:
        return iter(self._weights)

    def __len__(self) -> int:
        return len(self._weights)

    def __repr__(self) -> str:
        return f"Weights({', '.join(f'{k}={w!r}' for k, w in self._weights.items())})"

    def replace(self, **changes: float) -> Weights:
        """These weights with ``changes`` (kinds these weights have only).

        Parameters
        ----------
        **changes : float
            New weights by kind.

        Returns
        -------
        Weights
            The changed weights.
        """
        unknown = sorted(changes.keys() - self._weights.keys())
        if unknown:
            raise ValueError(f"no figure kind {', '.join(unknown)}; the kinds: {', '.join(self)}")
        return Weights(**{**self._weights, **changes})

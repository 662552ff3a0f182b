"""A Bode figure as a Rerun recording: curves with their bands, and measured points (§4.4).

Rerun plots scalars against a timeline, so frequency is one: the ``log_frequency``
sequence timeline counts milli-decades from 1 Hz (``round(1000·log10(f/Hz))``: −1000 is
0.1 Hz, 0 is 1 Hz, 1000 is 10 Hz), which makes the plot's horizontal axis logarithmic in
frequency. Each :class:`BodeCurve` is logged as its magnitude (dB) and phase (degrees),
with its band's two edges as thinner lines of the same colour; each :class:`BodePoints`
(e.g. stepped sines) as markers. The blueprint stacks a magnitude view over a phase view,
both on that timeline, beside a Markdown note that says how to read the axis and lists
what its caller adds; a band's edges carry their curve's name, so each legend holds one
entry per curve.

The records are plain arrays, so any layer above may fill them (``tasrobot frequency
--rrd`` does, from :mod:`identification.frequency_study`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from rerun.encodings import TimeRange

__all__ = ["BodeCurve", "BodePoints", "TIMELINE", "bode_blueprint", "frequency_index", "save_bode"]

#: The timeline the figure's frequency axis is (milli-decades from 1 Hz).
TIMELINE = "log_frequency"


@dataclass(frozen=True)
class BodeCurve:
    """One response: frequencies (Hz), complex values, and its 95 % band (magnitude in
    the response's units, phase in rad), ``(n, 2)`` each or None; an RGB colour."""

    name: str
    frequency_hz: np.ndarray
    response: np.ndarray
    magnitude_band: np.ndarray | None
    phase_band_rad: np.ndarray | None
    colour: tuple[int, int, int]


@dataclass(frozen=True)
class BodePoints:
    """Measured points: frequencies (Hz) and complex values; an RGB colour."""

    name: str
    frequency_hz: np.ndarray
    response: np.ndarray
    colour: tuple[int, int, int]


def frequency_index(frequency_hz: np.ndarray) -> np.ndarray:
    """The ``log_frequency`` sequence of each frequency (milli-decades from 1 Hz).

    Parameters
    ----------
    frequency_hz
        Frequencies (Hz), > 0.

    Returns
    -------
    numpy.ndarray
        ``round(1000·log10(f))`` as int64.
    """
    f = np.asarray(frequency_hz, dtype=float)
    if f.size and not np.all(np.isfinite(f) & (f > 0)):
        raise ValueError("a Bode figure needs finite frequencies > 0 Hz")
    return np.round(1000.0 * np.log10(f)).astype(np.int64)


def _db(values: np.ndarray) -> np.ndarray:
    return 20.0 * np.log10(np.maximum(np.abs(values), 1e-12))


def _phase_deg(response: np.ndarray) -> np.ndarray:
    return np.degrees(np.unwrap(np.angle(response)))


def _send(stream, path: str, idx: np.ndarray, values: np.ndarray) -> None:
    stream.send_columns(
        path,
        indexes=[rr.TimeColumn(TIMELINE, sequence=idx)],
        columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)),
    )


def _log_curve(stream, curve: BodeCurve, key: str) -> None:
    idx = frequency_index(curve.frequency_hz)
    mag, phase = _db(curve.response), _phase_deg(curve.response)
    for view, values in (("magnitude", mag), ("phase", phase)):
        path = f"bode/{view}/{key}"
        stream.log(
            path, rr.SeriesLines(colors=[curve.colour], names=curve.name, widths=2), static=True
        )
        _send(stream, path, idx, values)
    if curve.magnitude_band is not None:
        band = np.asarray(curve.magnitude_band, dtype=float)
        edges = (_db(band[:, 0]), _db(band[:, 1]))
        _log_edges(stream, f"bode/magnitude/{key}_band", curve, idx, edges)
    if curve.phase_band_rad is not None:
        band = np.degrees(np.asarray(curve.phase_band_rad, dtype=float))
        # the band about the nominal's unwrapped phase, as the curve is drawn
        shift = phase - np.degrees(np.angle(curve.response))
        edges = (band[:, 0] + shift, band[:, 1] + shift)
        _log_edges(stream, f"bode/phase/{key}_band", curve, idx, edges)


#: The band edges' opacity (of 255): light beside their curve.
BAND_ALPHA = 110


def _log_edges(stream, root: str, curve: BodeCurve, idx, edges) -> None:
    """The band's two edges, named as their curve: the legend holds one entry per curve
    (the viewer merges series of one name), which shows or hides the curve and its band."""
    for side, values in zip(("low", "high"), edges, strict=True):
        colour = (*curve.colour, BAND_ALPHA)
        stream.log(
            f"{root}/{side}",
            rr.SeriesLines(colors=[colour], names=curve.name, widths=0.75),
            static=True,
        )
        _send(stream, f"{root}/{side}", idx, values)


def _log_points(stream, points: BodePoints, key: str) -> None:
    idx = frequency_index(points.frequency_hz)
    for view, values in (
        ("magnitude", _db(points.response)),
        ("phase", _phase_deg(points.response)),
    ):
        path = f"bode/{view}/{key}"
        stream.log(
            path,
            rr.SeriesPoints(
                colors=[points.colour], names=points.name, markers="diamond", marker_sizes=6
            ),
            static=True,
        )
        _send(stream, path, idx, values)


def _frequency_axis(lo: int, hi: int):
    """The plot's horizontal axis over ``lo..hi`` (milli-decades), locked there."""
    start = rr.TimeRangeBoundary.absolute(seq=lo)
    end = rr.TimeRangeBoundary.absolute(seq=hi)
    return rrb.archetypes.TimeAxis(view_range=TimeRange(start=start, end=end))


#: The plots' and the note's widths: the note beside the plots, so each plot keeps the
#: window's half height for a legend of every curve.
COLUMN_SHARES = (3, 1)


def bode_blueprint(title: str, span: tuple[int, int]) -> rrb.Blueprint:
    """The figure's layout: magnitude over phase on the ``log_frequency`` timeline, the
    note beside them.

    Parameters
    ----------
    title
        The figure's title (its tab and note).
    span
        The lowest and highest ``log_frequency`` logged (milli-decades).

    Returns
    -------
    rerun.blueprint.Blueprint
    """
    axis = _frequency_axis(*span)
    plots = rrb.Vertical(
        rrb.TimeSeriesView(origin="bode/magnitude", name="magnitude (dB)", axis_x=axis),
        rrb.TimeSeriesView(origin="bode/phase", name="phase (deg)", axis_x=axis),
    )
    views = rrb.Horizontal(
        plots,
        rrb.TextDocumentView(origin="bode/note", name=title),
        column_shares=list(COLUMN_SHARES),
        name=title,
    )
    panels = (
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        # following: the cursor at the last line, every curve drawn in full
        rrb.TimePanel(state="collapsed", timeline=TIMELINE, play_state="Following"),
    )
    return rrb.Blueprint(views, *panels)


def save_bode(
    path: str | Path,
    title: str,
    curves: Sequence[BodeCurve],
    points: Sequence[BodePoints] = (),
    *,
    notes: Sequence[str] = (),
    overwrite: bool = False,
) -> Path:
    """Write the Bode figure of ``curves`` and ``points`` to the recording ``path``.

    Through :mod:`files` (an existing file needs ``overwrite``), its blueprint active.

    Parameters
    ----------
    path
        The ``.rrd`` to write.
    title
        The figure's title.
    curves, points
        What it shows; each curve's band edges beside it.
    notes
        Lines added to the figure's note (Markdown list items), e.g. each curve's model.
    overwrite
        Replace an existing file.

    Returns
    -------
    pathlib.Path
        The path written.
    """
    from files import claim

    stream = rr.RecordingStream("tasrobot", recording_id=f"bode-{title}")
    sink = stream.binary_stream()
    idx = [frequency_index(c.frequency_hz) for c in (*curves, *points)]
    idx = [i for i in idx if i.size]
    if not idx:
        raise ValueError("a Bode figure needs at least one frequency")
    span = (int(min(i.min() for i in idx)), int(max(i.max() for i in idx)))
    stream.send_blueprint(bode_blueprint(title, span), make_active=True)
    note = (
        f"Horizontal axis: `{TIMELINE}`, milli-decades from 1 Hz (#-1000 = 0.1 Hz, "
        "#0 = 1 Hz, #1000 = 10 Hz). Thin light lines: each curve's 95 % band; markers: "
        "measured." + "".join(f"\n- {line}" for line in notes)
    )
    stream.log("bode/note", rr.TextDocument(note, media_type="text/markdown"), static=True)
    for i, curve in enumerate(curves):
        _log_curve(stream, curve, f"curve{i}")
    for i, pts in enumerate(points):
        _log_points(stream, pts, f"points{i}")
    stream.flush()
    data = sink.read(flush=True) or b""
    stream.disconnect()
    with claim(path, overwrite=overwrite, what="recording") as target:
        return target.write_bytes(bytes(data))

"""The digital control seat: the host closes a joint's loop through the Lab Master (§8.2b).

Where the digital drive enters (docs/decisions.md#digital-seat): the identification path
SYSID2 uses (§4.2, §4.5, App. D) - the joint's feedback opened, its lag network bypassed,
a Lab Master DAC driving the power stage through the identification gain G_id
(:meth:`twin.analog_board.AnalogBoard.set_identification`). What stays analog: the power
stage and its saturation, the pots, the ADC's input; and every joint the law does not
drive keeps its lag loop holding its POSITN reference. The Lab Master has two DACs, so at
most two joints are seated at once. A law that writes references (resolved rate) uses
POSITN and leaves the servo loops closed.

One sample, every period ``T`` on the host's clock (the host waits out the rest):
ADIN of the three arm pots (channels 6-8), the law, its arithmetic's time
(:mod:`controllers.digital.host_time`), then DAOUT ``round(v_a / G_id · 204.8)`` per
seated joint, or POSITN. SYSID2's guard stops a run: when a seated joint's pot passes
``limit_v`` the DACs go to 0 and the run ends, reported in :attr:`SeatRun.stopped`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from controllers.digital.host_time import HOST_1987, HostTimeModel, check_keepable
from controllers.digital.law import Law
from records import Record
from thesis import DC_JOINTS
from twin.labmaster import ARM_POT_CHANNELS, CODES_PER_VOLT

__all__ = ["SeatRun", "run_law", "LAB_MASTER_DACS"]

LAB_MASTER_DACS = 2


@dataclass
class SeatRun(Record):
    """One run of a law on the twin (times from the law's start, s; volts)."""

    law: str
    host: str
    host_note: str
    period_s: float
    sample_s: float
    loop_rate_hz: float
    references_v: list[float]
    times_s: list[float] = field(repr=False)
    pots_v: list[list[float]] = field(repr=False)
    drive_v: list[list[float]] = field(repr=False)
    #: The power stages' outputs as a meter on the board reads them (twin-side, V).
    armature_v: list[list[float]] = field(repr=False, default_factory=list)
    stopped: str = ""

    json_lists = ("references_v",)
    SERIES = ("times_s", "pots_v", "drive_v", "armature_v")


def _dac_code(volts: float, gain: float) -> int:
    code = round(volts / gain * CODES_PER_VOLT)
    return -2048 if code < -2048 else (2047 if code > 2047 else code)


def _seat(twin, law: Law) -> dict[int, int]:
    """Open the seated joints' loops onto the DACs; {joint index: DAC channel}."""
    if law.writes_references:
        return {}
    if len(law.indices) > LAB_MASTER_DACS:
        raise ValueError(
            f"{law.name} drives {len(law.indices)} joints; "
            f"the Lab Master has {LAB_MASTER_DACS} DACs"
        )
    seated = {}
    for d, i in enumerate(law.indices):
        twin.host.daout(d, 0)
        twin.analog.set_identification(i, True, dac_channel=d)
        seated[i] = d
    return seated


def _constant(references_v) -> Callable[[float], np.ndarray]:
    refs = np.asarray(references_v, dtype=float)
    if refs.shape != (3,) or not np.all(np.isfinite(refs)):
        raise ValueError(f"references_v must be three finite volts, got {references_v!r}")
    return lambda _t: refs


class _Loop:
    """The host's sampled loop: read, compute, write, wait out the period."""

    def __init__(self, twin, law: Law, seated: dict[int, int], reference, compute_s, extra_s):
        self.door, self.law, self.seated, self.reference = twin.host, law, seated, reference
        self.channels = twin.analog.channels
        self.gain = {i: twin.analog.channel(i).identification_gain for i in seated}
        self.compute_s, self.extra_s = max(0.0, compute_s), extra_s

    def _write(self, v: np.ndarray, t: float) -> None:
        door = self.door
        if self.law.writes_references:
            door.positn(_codes(v))
        elif self.extra_s:
            door.positn(_codes(self.reference(t)))
        for i, d in self.seated.items():
            door.daout(d, _dac_code(float(v[i]), self.gain[i]))

    def run(self, duration_s: float, limit_v: float) -> tuple[tuple[list, ...], str]:
        """Samples for ``duration_s``; the series (times, pots, drives, meters) and why
        the run stopped early ('' if it did not)."""
        door, law = self.door, self.law
        series: tuple[list, ...] = ([], [], [], [])
        watched = tuple(self.seated) or law.indices
        t0 = door.now
        for k in range(int(round(duration_s / law.period_s))):
            t = k * law.period_s
            door.wait(max(0.0, t0 + t - door.now))
            y = _read(door)
            series[3].append([ch.armature_v for ch in self.channels])
            v = law.update(self.reference(t), y)
            door.wait(self.compute_s)
            self._write(v, t)
            series[0].append(t)
            series[1].append(y.tolist())
            series[2].append(v.tolist())
            out = [DC_JOINTS[i] for i in watched if abs(y[i]) > limit_v]
            if out:
                return (
                    series,
                    f"{', '.join(out)} passed ±{limit_v:g} V at t = {t:.3f} s: drive stopped",
                )
        return series, ""


def _codes(volts) -> list[int]:
    return [int(np.clip(round(x * CODES_PER_VOLT), -2048, 2047)) for x in volts]


def _read(host) -> np.ndarray:
    return np.array([host.adin(ARM_POT_CHANNELS[j]) for j in DC_JOINTS]) / CODES_PER_VOLT


def run_law(
    twin,
    law: Law,
    references_v: tuple[float, float, float] | Callable[[float], np.ndarray],
    duration_s: float,
    *,
    host: HostTimeModel = HOST_1987,
    start_codes: tuple[int, int, int] | None = None,
    rest_s: float = 0.5,
    limit_v: float = 9.5,
    positn_others: bool = False,
) -> SeatRun:
    """Hold the arm at ``start_codes`` on the analog loops, then run ``law`` in the seat for
    ``duration_s`` (docs/decisions.md#digital-seat: the drive enters on SYSID2's path).

    Parameters
    ----------
    twin
        The :class:`twin.system.Twin` (reached only through ``twin.host`` and its lab
        actions: the identification switch).
    law
        The law to run.
    references_v
        The three joints' references during the run (V, the joint DACs' scale), or a
        function of the time since the start (s) giving them.
    duration_s
        Length of the run (s), > 0.
    host
        The host time model (its I/O costs are put on the host door).
    start_codes
        POSITN codes held before the run (default 0: mid-range).
    rest_s
        Time at rest before the run (s).
    limit_v
        A seated pot past ±limit_v stops the run (SYSID2's guard), 0..10 V.
    positn_others
        Also write the references with POSITN every sample, so the joints on their lag
        loops follow them too (its time is charged and must fit in the period).

    Returns
    -------
    SeatRun
    """
    if not duration_s > 0:
        raise ValueError(f"duration_s must be > 0, got {duration_s}")
    if not 0.0 < limit_v <= 10.0:
        raise ValueError(f"limit_v must be in (0, 10] V, got {limit_v}")
    timing = check_keepable(law, host)
    extra_s = host.positn_s if positn_others and not law.writes_references else 0.0
    if timing.sample_s + extra_s > law.period_s:
        raise ValueError(
            f"period {law.period_s * 1e3:g} ms is shorter than the "
            f"{(timing.sample_s + extra_s) * 1e3:.2f} ms the {host.name} host needs for "
            f"{law.name} and a POSITN"
        )
    door = twin.host
    door.costs = host.costs()
    door.stport()
    start = list(start_codes or (0, 0, 0))
    door.positn(start)
    door.wait(rest_s)
    reference = references_v if callable(references_v) else _constant(references_v)
    seated = _seat(twin, law)
    io_s = 3 * host.adc_s + (host.positn_s if law.writes_references else len(seated) * host.dac_s)
    law.reset(_read(door), np.asarray(start, dtype=float) / CODES_PER_VOLT)
    loop = _Loop(twin, law, seated, reference, timing.sample_s - io_s, extra_s)
    series, stopped = loop.run(duration_s, limit_v)
    for i, d in seated.items():
        door.daout(d, 0)
        twin.analog.set_identification(i, False)
    return SeatRun(
        law=law.name,
        host=host.name,
        host_note=host.describe(),
        period_s=law.period_s,
        sample_s=timing.sample_s,
        loop_rate_hz=1.0 / law.period_s,
        references_v=reference(0.0).tolist(),
        times_s=series[0],
        pots_v=series[1],
        drive_v=series[2],
        armature_v=series[3],
        stopped=stopped,
    )

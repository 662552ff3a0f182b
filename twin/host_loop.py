"""The door's hot routines compiled, with the host loops that poll them: the Python side
(thesis §7.1, App. B/D; §7.2d GO's inner loop; App. B GCLOSE/GOPEN).

`twin._host_loop` (C, ``twin/_host_loop.c``, built at install by ``setup.py``) runs GO's
``stream_segment`` (TIMRR, Horner's rule, NINT, POSITN, ESC) and the ADIN waits of
GCLOSE and GOPEN in one call each, doing what :class:`twin.host.Host`'s routines do on
the same values in the same order; the twin stays the one writer of its clock
(:meth:`twin.system.Twin.advance_from`, docs/decisions.md#compiled-host-loop). This
module loads it, refuses a missing build or one made from another source than the
``_host_loop.c`` beside it (one clear line naming the rebuild, not a silent fall-back to
the slower Python), and builds a `twin._host_loop.Door` over a host.

``TASROBOT_GO=python`` in the environment selects the Python loops (the reference) for
every call made afterwards.
"""

from __future__ import annotations

import functools
from pathlib import Path
from types import ModuleType

from twin import compiled
from twin.interface_board import DAC_VOLTS

__all__ = [
    "REFERENCE_ENV",
    "SOURCE",
    "HostLoopBuildError",
    "build_door",
    "compiled_module",
]

#: The C source the compiled module is built from.
SOURCE = Path(__file__).with_name("_host_loop.c")
#: Environment variable: ``python`` selects the Python reference loops
#: (``twin.compiled.environment_selects(REFERENCE_ENV, "python")``).
REFERENCE_ENV = "TASROBOT_GO"


class HostLoopBuildError(RuntimeError):
    """The compiled host loops are missing or were built from another source."""


@functools.cache
def compiled_module() -> ModuleType:
    """The built `twin._host_loop`, checked against `SOURCE` (:func:`twin.compiled.checked_module`).

    Returns
    -------
    module
        `twin._host_loop`.
    """
    return compiled.checked_module("twin._host_loop", SOURCE, HostLoopBuildError)


def build_door(host):
    """The compiled loops over ``host``'s twin (its routines, clock, PPI and Lab Master).

    Parameters
    ----------
    host
        A :class:`twin.host.Host`.

    Returns
    -------
    twin._host_loop.Door
        ``stream(coefficients, tout_ms, esc_every_ms)``, ``close_poll(channel, t0,
        timeout_s)`` and ``open_poll(channel, t0, pot_code, timeout_s, stall_s)`` (times
        in s, the segment's in ms).
    """
    twin, lab = host._twin, host._lab
    serve, step = twin.lent_stepping()
    return compiled_module().Door(
        host,
        lab.timer_starts,
        twin.advance_from,
        twin.lease,
        twin.return_lease,
        serve,
        step,
        host.timrr,
        host.positn,
        host.esc,
        lab.adc,
        lab.ppi.joint_dacs_ready,
        lab.ppi.load_joint_dacs,
        twin.interface.dac_volts,
        DAC_VOLTS,
    )

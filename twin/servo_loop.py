"""The analog board's servo loop compiled: its Python side (thesis §3.1, ch. 5, §4.2).

`twin._servo_loop` (C, ``twin/_servo_loop.c``, built at install by ``setup.py``) runs a
stretch of board events - the three servo channels' evaluations, the drive clamp, the
static-friction grid updates, the damage latch and the ``mj_step`` calls - in one call, on
the mjModel/mjData the Python bindings hold (docs/decisions.md#compiled-servo). This
module loads it, refuses a missing build or one made from another source than the
``_servo_loop.c`` beside it (one clear line naming the rebuild, not a silent fall-back to
the slower Python), finds libmujoco's ``mj_step`` in the wheel through `ctypes`, and
builds a `twin._servo_loop.Loop` from the tables `twin.arm.Arm` hands it.

A loop built without channels is the arm's own: `twin.arm.Arm.step` and
`twin.arm.Arm.set_armature_voltages` (docs/decisions.md#compiled-arm-step).
``TASROBOT_SERVO=python`` in the environment selects the Python reference
(`twin.arm.Arm.servo_stepper`'s own loop) for every arm bound afterwards, and the Python
`step` and drives for every arm made afterwards.
"""

from __future__ import annotations

import ctypes
import functools
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType

import mujoco
import numpy as np

from twin import compiled

__all__ = [
    "REFERENCE_ENV",
    "SOURCE",
    "ServoLoopBuildError",
    "build_loop",
    "compiled_module",
    "python_reference_selected",
]

#: The C source the compiled module is built from.
SOURCE = Path(__file__).with_name("_servo_loop.c")
#: Environment variable: ``python`` selects the Python reference loop.
REFERENCE_ENV = "TASROBOT_SERVO"
#: libmujoco's entry points the loop calls: the step and the thread-local log handler
#: the bindings themselves install around each call.
_ENTRY_POINTS = ("mj_step", "_mjPRIVATE_setTlsLogHandler", "_mjPRIVATE_getGlobalLogHandler")


class ServoLoopBuildError(RuntimeError):
    """The compiled servo loop is missing or was built from another source."""


def python_reference_selected() -> bool:
    """Whether the environment selects the Python reference loop.

    Returns
    -------
    bool
        True when ``TASROBOT_SERVO`` is ``python``.
    """
    return compiled.environment_selects(REFERENCE_ENV, "python")


@functools.cache
def compiled_module() -> ModuleType:
    """The built `twin._servo_loop`, checked against `SOURCE`.

    Returns
    -------
    module
        `twin._servo_loop`.

    Raises
    ------
    ServoLoopBuildError
        Not built, built from a source whose SHA-256 differs from `SOURCE`'s, or for
        another MuJoCo's error log level.
    """
    _servo_loop = compiled.checked_module("twin._servo_loop", SOURCE, ServoLoopBuildError)
    if _servo_loop.LOG_ERROR != int(mujoco.mjtLogLevel.mjLOG_ERROR):
        raise ServoLoopBuildError(
            f"twin._servo_loop catches MuJoCo errors at log level {_servo_loop.LOG_ERROR}, "
            f"this MuJoCo ({mujoco.__version__}) logs them at "
            f"{int(mujoco.mjtLogLevel.mjLOG_ERROR)}: update twin/_servo_loop.c"
        )
    return _servo_loop


def _libmujoco() -> Path:
    """The MuJoCo library of the wheel the bindings load (``libmujoco.so.<version>``)."""
    folder = Path(mujoco.__file__).parent
    found = sorted(folder.glob("libmujoco.so*")) + sorted(folder.glob("libmujoco*.dylib"))
    if not found:
        raise ServoLoopBuildError(f"no libmujoco library in {folder}")
    return found[0]


@functools.cache
def mujoco_entry_points() -> tuple[int, ...]:
    """Addresses of libmujoco's ``mj_step`` and the log-handler functions the loop calls.

    Returns
    -------
    tuple of int
        ``mj_step``, ``_mjPRIVATE_setTlsLogHandler``, ``_mjPRIVATE_getGlobalLogHandler``
        (the library the bindings have loaded: the same file, so the same instance).
    """
    lib = ctypes.CDLL(str(_libmujoco()))
    return tuple(ctypes.cast(getattr(lib, name), ctypes.c_void_p).value for name in _ENTRY_POINTS)


def _address(array: np.ndarray) -> int:
    """The data pointer of a float64 view of MuJoCo's own buffer."""
    if array.dtype != np.float64 or not array.flags.c_contiguous:
        raise ValueError("the loop reads MuJoCo's own contiguous float64 buffers")
    return int(array.ctypes.data)


def build_loop(
    arm,
    channels: Sequence,
    references_v: Sequence[float],
    lab_dac_v: Sequence[float],
    indices: Sequence[int],
    values: Sequence[float],
):
    """The compiled stretch over ``arm``'s model and data.

    Parameters
    ----------
    arm
        The `twin.arm.Arm` (its ``_static_left``, ``_damaged`` and ``damage_threshold_n``
        are read and written at each stretch).
    channels
        The analog board's three `twin.analog_board.ServoChannel` s, or none: the arm's
        own loop (`twin.arm.Arm.step`, `twin.arm.Arm.set_armature_voltages`:
        ``loop.step(n)``, ``loop.set_drives(body, shoulder, elbow)``), whose ``run``
        refuses.
    references_v, lab_dac_v
        The live sequences of the joint DACs' and Lab Master DACs' volts (V; empty for
        the arm's own loop).
    indices
        ``qpos`` addresses of the DC joints, their ``ctrl`` addresses, the tension
        sensor's address, the static-friction interval (timesteps), then each DC joint's
        ``qpos``, static-level and Coulomb-level address in ``actuator_biasprm``.
    values
        The pots' mid-range angles (rad) and gains (V/rad), the drive limits (V, low then
        high), then each joint's static-friction row (base N·m, centre rad, edge rad,
        1/flank 1/rad, rise N·m, Coulomb-to-static ratio).

    Returns
    -------
    twin._servo_loop.Loop
        ``loop.run(first, period, count)``, as `twin.arm.Arm.servo_stepper`'s (timesteps).
    """
    module = compiled_module()
    m, d = arm.model, arm.data
    step, set_tls, get_global = mujoco_entry_points()
    pointers = (
        m._address,
        d._address,
        step,
        set_tls,
        get_global,
        _address(d.qpos),
        _address(d.ctrl),
        _address(d.sensordata),
        _address(m.actuator_biasprm),
    )
    return module.Loop(
        arm,
        m,
        d,
        tuple(channels),
        references_v,
        lab_dac_v,
        mujoco.FatalError,
        pointers,
        tuple(int(i) for i in indices),
        tuple(float(v) for v in values),
    )

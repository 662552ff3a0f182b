"""The build of the twin's compiled modules: `twin._servo_loop` (twin/_servo_loop.c) and
`twin._host_loop` (twin/_host_loop.c).

Everything else is in pyproject.toml. Each module carries the SHA-256 of the source it was
built from, so `twin.servo_loop` and `twin.host_loop` can refuse a build older than the
source beside it. The flags keep the C's floating point the Python reference's: ``-O2
-ffp-contract=off`` (no fused multiply-adds) and no ``-ffast-math``.
"""

import hashlib
from pathlib import Path

from setuptools import Extension, setup

FLAGS = ["-O2", "-ffp-contract=off", "-fno-fast-math", "-std=c11"]


def _extension(name: str, macro: str) -> Extension:
    """``twin.<name>`` from ``twin/<name>.c``, its source's SHA-256 in ``macro``."""
    source = f"twin/{name}.c"
    digest = hashlib.sha256((Path(__file__).parent / source).read_bytes()).hexdigest()
    return Extension(
        f"twin.{name}", [source], define_macros=[(macro, f'"{digest}"')], extra_compile_args=FLAGS
    )


setup(
    ext_modules=[
        _extension("_servo_loop", "SERVO_LOOP_SHA256"),
        _extension("_host_loop", "HOST_LOOP_SHA256"),
    ]
)

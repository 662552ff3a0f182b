"""The build of the twin's one compiled module, `twin._servo_loop` (twin/_servo_loop.c).

Everything else is in pyproject.toml. The module carries the SHA-256 of the source it was
built from, so `twin.servo_loop` can refuse a build older than the source beside it. The
flags keep the C's floating point the Python reference's: ``-O2 -ffp-contract=off`` (no
fused multiply-adds) and no ``-ffast-math``.
"""

import hashlib
from pathlib import Path

from setuptools import Extension, setup

SOURCE = "twin/_servo_loop.c"
DIGEST = hashlib.sha256((Path(__file__).parent / SOURCE).read_bytes()).hexdigest()

setup(
    ext_modules=[
        Extension(
            "twin._servo_loop",
            [SOURCE],
            define_macros=[("SERVO_LOOP_SHA256", f'"{DIGEST}"')],
            extra_compile_args=["-O2", "-ffp-contract=off", "-fno-fast-math", "-std=c11"],
        )
    ]
)

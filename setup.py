"""The build of the twin's compiled modules: `twin._servo_loop` (twin/_servo_loop.c),
`twin._joint_plant` (twin/_joint_plant.c) and `twin._host_loop` (twin/_host_loop.c).

Everything else is in pyproject.toml. Each module carries the SHA-256 of the source it was
built from, so `twin.compiled` can refuse a build older than the source beside it. The
flags keep the C's floating point the reference's: ``-O2 -ffp-contract=off`` (no fused
multiply-adds) and no ``-ffast-math``.
"""

import hashlib
from pathlib import Path

from setuptools import Extension, setup

FLAGS = ["-O2", "-ffp-contract=off", "-fno-fast-math", "-std=c11"]


def extension(name: str, macro: str) -> Extension:
    """The extension ``twin.<name>`` built from ``twin/<name>.c``, its SHA-256 in ``macro``."""
    source = f"twin/{name}.c"
    digest = hashlib.sha256((Path(__file__).parent / source).read_bytes()).hexdigest()
    return Extension(
        f"twin.{name}",
        [source],
        define_macros=[(macro, f'"{digest}"')],
        extra_compile_args=FLAGS,
    )


setup(
    ext_modules=[
        extension("_servo_loop", "SERVO_LOOP_SHA256"),
        extension("_joint_plant", "JOINT_PLANT_SHA256"),
        extension("_host_loop", "HOST_LOOP_SHA256"),
    ]
)

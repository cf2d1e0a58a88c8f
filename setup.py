"""The native episode engine (sim/native/*.c) as a C extension; everything else is in pyproject.toml.

It links numpy's own random distributions (libnpyrandom, shipped with numpy for extensions like this) so
that noise draws are numpy's to the bit, and reads numpy's ufunc structs from its headers. The flags keep
the compiler from fusing or reordering floating-point arithmetic: the engine must give the reference's
numbers exactly (sim/native/engine.h). Without a C compiler the build fails; EVONAV_NO_NATIVE=1 skips the
extension and evonav runs on the reference engine alone.
"""

import os
from pathlib import Path

import numpy as np
from setuptools import Extension, setup

# No fusing (-ffp-contract=off) and no reordering (no -ffast-math); errno and FP traps are never observed, so
# the compiler may vectorise sqrt and speculate arithmetic, which changes no result.
FLAGS = ["-O3", "-std=c11", "-ffp-contract=off", "-fno-fast-math", "-fno-math-errno", "-fno-trapping-math", "-Wall"]
SOURCES = [
    "module.c",
    "episode.c",
    "exp.c",
    "geometry.c",
    "navigation.c",
    "pcg64.c",
    "physics.c",
    "policies.c",
    "policy_gradient.c",
    "sectors.c",
]

extensions = []
if os.environ.get("EVONAV_NO_NATIVE") != "1":
    extensions.append(
        Extension(
            "sim.native._engine",
            sources=[f"sim/native/{name}" for name in SOURCES],
            depends=["sim/native/engine.h", "sim/native/exp_table.h"],
            include_dirs=[np.get_include()],
            library_dirs=[str(Path(np.__file__).parent / "random" / "lib")],
            libraries=["npyrandom", "m"],
            extra_compile_args=FLAGS,
        )
    )

setup(ext_modules=extensions)

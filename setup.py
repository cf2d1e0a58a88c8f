"""The native episode engine (sim/native/*.c) as a C extension; everything else is in pyproject.toml.

It links numpy's own random distributions (libnpyrandom, shipped with numpy for extensions like this) so
that noise draws are numpy's to the bit, and reads numpy's ufunc structs from its headers. The flags keep
the compiler from fusing or reordering floating-point arithmetic: the engine must give the reference's
numbers exactly (sim/native/engine.h). On x86-64 the sources are built twice, for the baseline and with AVX2 and
FMA; sim/native/build.py loads the one the CPU runs. Without a C compiler the build fails; EVONAV_NO_NATIVE=1
skips the extension and evonav runs on the reference engine alone.
"""

import os
import platform
from pathlib import Path

import numpy as np
from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

# No fusing (-ffp-contract=off) and no reordering (no -ffast-math); errno and FP traps are never observed, so
# the compiler may vectorise sqrt and speculate arithmetic, which changes no result.
FLAGS = ["-O3", "-std=c11", "-ffp-contract=off", "-fno-fast-math", "-fno-math-errno", "-fno-trapping-math", "-Wall"]
SOURCES = [
    "module.c",
    "contract.c",
    "episode.c",
    "exp.c",
    "geometry.c",
    "navigation.c",
    "pcg64.c",
    "physics.c",
    "policies.c",
    "policy_spec.c",
    "policy_gradient.c",
    "sectors.c",
    "testing.c",
]


def engine(name: str, build: str, macros: list[tuple[str, str]]) -> Extension:
    return Extension(
        f"sim.native.{name}",
        sources=[f"sim/native/{source}" for source in SOURCES],
        depends=["sim/native/engine.h", "sim/native/face.h", "sim/native/exp_table.h"],
        include_dirs=[np.get_include()],
        library_dirs=[str(Path(np.__file__).parent / "random" / "lib")],
        libraries=["npyrandom", "m"],
        # engine.h: the build's name, its module's name and init function, and for the AVX2 build ENGINE_AVX2.
        define_macros=[
            ("ENGINE_BUILD", f'"{build}"'),
            ("ENGINE_BUILD_NAME", f'"{name}"'),
            ("ENGINE_INIT", f"PyInit_{name}"),
            *macros,
        ],
        extra_compile_args=FLAGS,
    )


class BuildEachApart(build_ext):
    """Each extension's objects in a directory of its own: the two builds compile the same sources."""

    def build_extension(self, ext: Extension) -> None:
        build_temp = self.build_temp
        self.build_temp = os.path.join(build_temp, ext.name)
        try:
            super().build_extension(ext)
        finally:
            self.build_temp = build_temp


# The baseline build runs on any CPU; on x86-64, a second build for CPUs with AVX2 and FMA, which
# sim/native/build.py loads where the CPU has them (sim/native/engine.h: the two give the same numbers).
extensions = []
if os.environ.get("EVONAV_NO_NATIVE") != "1":
    extensions.append(engine("_engine", "baseline", []))
    if platform.machine().lower() in ("x86_64", "amd64"):
        extensions.append(engine("_engine_avx2", "avx2", [("ENGINE_AVX2", "1")]))

setup(ext_modules=extensions, cmdclass={"build_ext": BuildEachApart})

"""Which build of the native engine a process loads: the AVX2 one where the CPU runs it, else the baseline.

setup.py builds the engine's C sources twice on x86-64 (sim/native/engine.h): `_engine` for any x86-64 and
`_engine_avx2`, whose vector loops are compiled for AVX2 and FMA. The two give the same numbers,
so the choice is one of speed; the baseline build asks the CPU whether it has AVX2 and FMA. An older CPU, or a
virtual machine that shows a plain CPU model (QEMU's default `qemu64`), loads the baseline and runs, where an
AVX2 build would stop at its first illegal instruction. EVONAV_NATIVE_BUILD picks a build by name instead (the
tests that hold the baseline to the reference on a machine with AVX2, and benchmarks).
"""

from __future__ import annotations

import importlib
import os
from types import ModuleType

ENV = "EVONAV_NATIVE_BUILD"
BUILDS = {"avx2": "_engine_avx2", "baseline": "_engine"}


def wanted() -> str | None:
    """The build EVONAV_NATIVE_BUILD names, or None for the fastest this CPU runs."""
    value = os.environ.get(ENV, "")
    if value and value not in BUILDS:
        raise ValueError(f"{ENV}={value!r} is not a build of the native engine: allowed: {', '.join(BUILDS)}, "
                         "or unset for the fastest this CPU runs")  # fmt: skip
    return value or None


def load() -> ModuleType:
    """The build's module. ImportError when the engine was not built (EVONAV_NO_NATIVE=1: the reference engine
    runs); ValueError when EVONAV_NATIVE_BUILD asks for a build this machine cannot run."""
    want = wanted()
    baseline = importlib.import_module(f"sim.native.{BUILDS['baseline']}")
    features = baseline.cpu_features()
    runs_avx2 = features["avx2"] and features["fma"]
    if want == "baseline" or (want is None and not runs_avx2):
        return baseline
    if not runs_avx2:
        raise ValueError(f"{ENV}=avx2, but this CPU lacks AVX2 or FMA ({features}): unset it for the build this "
                         "CPU runs")  # fmt: skip
    try:
        return importlib.import_module(f"sim.native.{BUILDS['avx2']}")
    except ImportError as e:
        if want == "avx2":
            raise ValueError(f"{ENV}=avx2, but the AVX2 build was not built here ({e})") from e
        return baseline  # built without it (a CPU other than x86-64's)

"""The native engine on x86-64 CPUs without AVX2: the baseline build loads, and its episodes are the reference's.

setup.py builds the engine twice on x86-64, for the baseline and with AVX2 and FMA, and sim/native/build.py
loads the AVX2 build only where the CPU has both (sim/native/engine.h: the builds give the same numbers). These
tests compare native with reference episodes (tests/emulated_cpu_episodes.py) with the baseline build on this
machine, and under QEMU's user-mode emulator as older CPUs, where the choice is the loader's own. Before the two
builds, the engine stopped at an illegal instruction on such a CPU.

The emulated ones need qemu-x86_64 (Debian's qemu-user); without it they skip, unless EVONAV_REQUIRE_QEMU=1 (set
by .ci/setup.d).
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from sim import native

QEMU = shutil.which("qemu-x86_64")
SCRIPT = Path(__file__).with_name("emulated_cpu_episodes.py")
ROOT = SCRIPT.parent.parent
# Nehalem: SSE4.2, no AVX, no FMA. A Haswell without AVX2: AVX and FMA (as AMD's Piledriver has), where the
# reference's numba kernels fuse and the baseline build fuses with the C library's fma().
CPUS = {"Nehalem": False, "Haswell,-avx2": True}

if os.environ.get("EVONAV_REQUIRE_QEMU") == "1" and not QEMU:
    raise pytest.UsageError("EVONAV_REQUIRE_QEMU=1 but there is no qemu-x86_64 (Debian: apt-get install qemu-user)")

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(platform.machine() != "x86_64", reason="the two builds are x86-64's"),
    pytest.mark.skipif(not native.available(), reason=f"native engine not built: {native.unavailable_reason()}"),
]
needs_qemu = pytest.mark.skipif(not QEMU, reason="needs qemu-x86_64 (Debian's qemu-user) to emulate older CPUs")


def report(proc: subprocess.Popen, what: str) -> dict:
    stdout, stderr = proc.communicate(timeout=900)
    assert proc.returncode == 0, (what, stderr[-3000:])
    return json.loads(stdout.strip().splitlines()[-1])


def start(command: list[str], **env: str) -> subprocess.Popen:
    return subprocess.Popen(command + [sys.executable, str(SCRIPT)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=ROOT, env={**os.environ, **env})  # fmt: skip


@pytest.fixture(scope="module")
def emulated() -> dict[str, dict]:
    """Each emulated CPU's report, the emulators run side by side: a minute each, most of it numba compiling its
    kernels for that CPU (numba's cache keeps them per CPU, so a second run takes a third of that)."""
    procs = {cpu: start([QEMU, "-cpu", cpu]) for cpu in CPUS}
    return {cpu: report(proc, cpu) for cpu, proc in procs.items()}


@needs_qemu
def test_asking_for_the_avx2_build_on_a_cpu_without_avx2_is_refused_with_the_reason() -> None:
    asked = start([QEMU, "-cpu", "Nehalem"], EVONAV_NATIVE_BUILD="avx2")
    _, stderr = asked.communicate(timeout=300)
    assert asked.returncode != 0
    assert "EVONAV_NATIVE_BUILD=avx2, but this CPU lacks AVX2 or FMA ({'avx2': False, 'fma': False})" in stderr


def test_the_fastest_build_this_cpu_runs_is_loaded_and_a_build_can_be_named() -> None:
    features = native.compiled().cpu_features()
    assert native.build_name() == ("avx2" if features["avx2"] and features["fma"] else "baseline")
    named = start([], EVONAV_NATIVE_BUILD="avx2x")
    _, stderr = named.communicate(timeout=120)
    assert named.returncode != 0 and "EVONAV_NATIVE_BUILD='avx2x' is not a build" in stderr
    assert "allowed: avx2, baseline" in stderr


def test_the_baseline_build_gives_the_reference_episodes_here() -> None:
    here = report(start([], EVONAV_NATIVE_BUILD="baseline"), "baseline")
    assert here["build"] == "baseline" and here["exp_mode"].startswith("vectorised")
    assert here["compared"] == 18 and here["differed"] == []


@needs_qemu
@pytest.mark.parametrize("cpu", CPUS)
def test_without_avx2_the_baseline_build_loads_and_gives_the_reference_episodes(emulated: dict, cpu: str) -> None:
    there = emulated[cpu]
    assert there["build"] == "baseline" and there["cpu"] == {"avx2": False, "fma": CPUS[cpu]}
    # The network's exp still matches the C library's with a vector form (fused or not: the library's choice
    # for that CPU) rather than calling it path by path.
    assert there["exp_mode"] in {"vectorised, fused", "vectorised, unfused"}
    assert there["compared"] == 18 and there["differed"] == []

"""The native engine on x86-64 CPUs without AVX2: the baseline build loads, and its episodes are the reference's.

setup.py builds the engine twice on x86-64, for the baseline and with AVX2 and FMA, and sim/native/build.py
loads the AVX2 build only where the CPU has both (sim/native/engine.h: the builds give the same numbers). These
tests compare native with reference episodes (tests/emulated_cpu_episodes.py) with the baseline build on this
machine, and under QEMU's user-mode emulator as older CPUs, where the choice is the loader's own. Before the two
builds, the engine stopped at an illegal instruction on such a CPU.

The emulated CPUs are ones that evonav's dependencies run on (numpy's own floor is x86-64-v2, docs/deploy.md):
the test is of evonav's loader and baseline build, not of numpy's. When the emulated interpreter cannot start
at all, the test says whose floor that is instead of failing on a return code.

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
from sim.native import testing

QEMU = shutil.which("qemu-x86_64")
SCRIPT = Path(__file__).with_name("emulated_cpu_episodes.py")
ROOT = SCRIPT.parent.parent
# CPUs without AVX2 that the dependencies run on (numpy's baseline is x86-64-v2; docs/deploy.md, "The CPU"),
# each with whether it has FMA. A Sandy Bridge: AVX, no FMA. A Haswell without AVX2 (and without TSX, which
# QEMU's TCG does not emulate): AVX and FMA, as AMD's Piledriver has, where the reference's numba kernels fuse
# and the baseline build fuses through its FMA clones.
CPUS = {"SandyBridge": False, "Haswell-noTSX,-avx2": True}
# Variables that force OpenBLAS's kernels for one CPU whatever the CPU says: set for the real processor (some
# machines set them because older OpenBLAS builds misjudge it), they describe the host, not an emulated CPU.
OPENBLAS_FORCING = ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")
PROBE = "import numpy, numba, pymunk, pydantic; print(numpy.__version__)"

if os.environ.get("EVONAV_REQUIRE_QEMU") == "1" and not QEMU:
    raise pytest.UsageError("EVONAV_REQUIRE_QEMU=1 but there is no qemu-x86_64 (Debian: apt-get install qemu-user)")

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(platform.machine() != "x86_64", reason="the two builds are x86-64's"),
    pytest.mark.skipif(not native.available(), reason=f"native engine not built: {native.unavailable_reason()}"),
]
needs_qemu = pytest.mark.skipif(not QEMU, reason="needs qemu-x86_64 (Debian's qemu-user) to emulate older CPUs")


def start(command: list[str], **env: str) -> subprocess.Popen:
    return subprocess.Popen(command + [sys.executable, str(SCRIPT)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=ROOT, env={**os.environ, **env})  # fmt: skip


def report(proc: subprocess.Popen, cpu: str | None) -> dict:
    """The script's report. When it failed on an emulated `cpu`, first whether the dependencies start there at all
    (`dependencies_start`): if not, the cause is theirs, and said as such."""
    stdout, stderr = proc.communicate(timeout=900)
    if proc.returncode != 0 and cpu is not None:
        dependencies_start(cpu)
    assert proc.returncode == 0, (cpu or "this CPU", stderr[-3000:])
    return json.loads(stdout.strip().splitlines()[-1])


def dependencies_start(cpu: str) -> None:
    """Return when this Python and evonav's dependencies start on an emulated `cpu`; otherwise skip or fail with
    the cause: that is a floor of theirs, or of this machine's settings, which evonav's loader cannot mend."""
    probe = subprocess.run([QEMU, "-cpu", cpu, sys.executable, "-c", PROBE], capture_output=True, text=True,
                           timeout=300, cwd=ROOT)  # fmt: skip
    if probe.returncode == 0:
        return
    said = (probe.stderr.strip().splitlines() or [f"exit status {probe.returncode}"])[-1]
    forced = {name: os.environ[name] for name in OPENBLAS_FORCING if os.environ.get(name)}
    if forced:
        pytest.skip(
            f"the dependencies do not start on an emulated {cpu} here ({said}): this environment sets {forced}, "
            "which makes numpy's OpenBLAS use that core type's kernels whatever the CPU, and an emulated "
            f"{cpu} lacks their instructions. The test cannot run here without changing that setting."
        )
    pytest.fail(
        f"the dependencies (numpy, numba, pymunk, pydantic) do not start on an emulated {cpu} ({said}), and "
        f"nothing forces OpenBLAS's kernels: their CPU floor is above {cpu}'s. Choose CPUs for CPUS that they run "
        f"on and that lack AVX2, and update docs/deploy.md's CPU floor. Its stderr:\n{probe.stderr[-2000:]}"
    )


@pytest.fixture(scope="module")
def emulated() -> dict[str, dict]:
    """Each emulated CPU's report, the emulators run side by side: a minute each, most of it numba compiling its
    kernels for that CPU (numba's cache keeps them per CPU, so a second run takes a third of that)."""
    procs = {cpu: start([QEMU, "-cpu", cpu]) for cpu in CPUS}
    return {cpu: report(proc, cpu) for cpu, proc in procs.items()}


@needs_qemu
def test_asking_for_the_avx2_build_on_a_cpu_without_avx2_is_refused_with_the_reason() -> None:
    asked = start([QEMU, "-cpu", "SandyBridge"], EVONAV_NATIVE_BUILD="avx2")
    _, stderr = asked.communicate(timeout=300)
    if "EVONAV_NATIVE_BUILD" not in stderr:
        dependencies_start("SandyBridge")  # it died before evonav's loader said anything: whose floor is it?
    assert asked.returncode != 0
    assert "EVONAV_NATIVE_BUILD=avx2, but this CPU lacks AVX2 or FMA ({'avx2': False, 'fma': False})" in stderr


def test_the_fastest_build_this_cpu_runs_is_loaded_and_a_build_can_be_named() -> None:
    features = testing.cpu_features()
    assert native.build_name() == ("avx2" if features["avx2"] and features["fma"] else "baseline")
    named = start([], EVONAV_NATIVE_BUILD="avx2x")
    _, stderr = named.communicate(timeout=120)
    assert named.returncode != 0 and "EVONAV_NATIVE_BUILD='avx2x' is not a build" in stderr
    assert "allowed: avx2, baseline" in stderr


def test_the_baseline_build_gives_the_reference_episodes_here() -> None:
    here = report(start([], EVONAV_NATIVE_BUILD="baseline"), None)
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

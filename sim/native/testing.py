"""The native engine's parts one by one, for the tests that pin each to the reference and the benchmarks that
time the engine without its shortcuts: not for production, which drives whole episodes (NativeEngine.run).

Each function takes the NativeEngine of a simulator (`Simulator.native_engine`) and asks its C engine through
the extension's `testing` module (sim/native/testing.c).
"""

from __future__ import annotations

from types import ModuleType

import numpy as np

from sim import native
from sim.native import NativeEngine
from sim.native.policies import NativeSpec
from sim.policy import PathState


def _hooks() -> ModuleType:
    engine = native.loaded()
    if engine is None:
        raise RuntimeError(f"the native engine was not built ({native.unavailable_reason()})")
    return engine.testing


def without_shortcuts(engine: NativeEngine) -> None:
    """From now on, none of the engine's shortcuts (the network's and the rule-based argmax by bounds, the random
    driver's inline PCG64, the arrival test by the C library's hypot, the policy gradient's step laid out by
    hidden units): every number computed as the reference computes it."""
    _hooks().set_plain(engine.core, True)


def sonar(engine: NativeEngine, x: float, y: float, heading: float) -> list[float]:
    """sim.sonar.FastSonar.read at this pose."""
    return _hooks().sonar(engine.core, x, y, heading)


def nearest(engine: NativeEngine, x: float, y: float) -> tuple[float, int, float]:
    """sim.sonar.ClearanceQuery.nearest of this world."""
    return _hooks().nearest(engine.core, x, y)


def path_state(
    engine: NativeEngine, readings: np.ndarray, estimate: tuple[float, float, float], state: PathState
) -> None:
    """sim.state.PathStateBuilder.update's distance and heading_diff, into `state`."""
    readings = np.ascontiguousarray(readings, dtype=np.float64)
    _hooks().path_state(engine.core, readings, *estimate, state.distance, state.heading_diff)


def choose(
    engine: NativeEngine,
    spec: NativeSpec,
    state: PathState | None = None,
    qualities: np.ndarray | None = None,
    *,
    readings: np.ndarray | None = None,
    estimate: tuple[float, float, float] | None = None,
    plain: bool = False,
) -> tuple[int, float]:
    """The policy's choose_path, on `state` (any arrays: a network evaluates all 360 paths, as the reference
    does), or on the state of `readings` at the `estimate`d pose, as an episode chooses (a network finds the
    argmax by bounds, the rule-based navigator from a few paths a sonar sector, sim/native/policies.c); `plain`:
    none of the shortcuts."""
    if (state is None) == (readings is None):
        raise TypeError("choose: a state, or readings and an estimate")
    if state is not None:
        arrays: tuple = (state.distance, state.heading_diff)
    else:
        arrays = (np.ascontiguousarray(readings, dtype=np.float64), *estimate)
    return _hooks().choose(engine.core, spec, arrays, qualities, plain)


def draws_inline(engine: NativeEngine, rng: np.random.Generator) -> bool:
    """Whether the random driver draws from `rng` inline (sim/native/pcg64.c)."""
    return _hooks().draws_inline(engine.core, rng.bit_generator.capsule)


def sector_shortcut(engine: NativeEngine, exponent: float) -> bool:
    """Whether the rule-based navigator with this direct_exponent may take sectors.c's shortcut here."""
    return _hooks().sector_shortcut(engine.core, exponent)


def sector_counts() -> tuple[int, int]:
    """sectors.c's (answered, declined) since the last call."""
    return _hooks().sector_counts(True)


def arrived(hypot, dx: float, dy: float, goal_radius: float) -> bool:
    """episode.c's arrival test, asking `hypot` (math.hypot's stand-in) when the C library's cannot settle it."""
    return _hooks().arrived(hypot, dx, dy, goal_radius)


def exp(x: np.ndarray, out: np.ndarray) -> None:
    """exp.c's exp over an array, into `out`."""
    _hooks().exp(x, out)


def exp_mode() -> str:
    """How the float64 network's exp is computed here (sim/native/exp.c)."""
    return _hooks().exp_mode()


def cpu_features() -> dict[str, bool]:
    """This CPU's AVX2 and FMA, as the loaded build sees them."""
    engine = native.loaded()
    if engine is None:
        raise RuntimeError(f"the native engine was not built ({native.unavailable_reason()})")
    return engine.cpu_features()

"""Shared test helpers: scripted policies, small hand-made scenarios, and the gate that holds runs in flight."""

from __future__ import annotations

import atexit
import os
import shutil
import sys
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from gates import ENV, Gate

from sim import N_PATHS, PathQualityPolicy, PathState, Scenario


class ScriptedPolicy(PathQualityPolicy):
    """Picks the path and quality `script(step)` gives, step counted from 0 each episode.

    Every other path gets quality -1, so the scripted path is the argmax even when its quality is 0.
    """

    def __init__(self, script: Callable[[int], tuple[int, float]]) -> None:
        self.script = script
        self.step = 0
        self._q = np.empty(N_PATHS)

    def begin_episode(self) -> None:
        self.step = 0

    def path_quality(self, state: PathState) -> np.ndarray:
        path, quality = self.script(self.step)
        self.step += 1
        self._q.fill(-1.0)
        self._q[path] = quality
        return self._q


def fixed_path(path: int, quality: float = 1.0) -> ScriptedPolicy:
    return ScriptedPolicy(lambda _step: (path, quality))


def open_scenario(
    start: tuple[float, float, float],
    destination: tuple[float, float],
    **fields: Any,
) -> Scenario:
    """A 5 x 5 m arena (unless `fields` says otherwise) with one fixed start pose (x, y, heading_deg)."""
    x, y, heading = start
    data = {
        "destination": {"x": destination[0], "y": destination[1]},
        "starts": {"poses": [{"label": "S", "x": x, "y": y, "heading_deg": heading}]},
        **fields,
    }
    return Scenario.model_validate(data)


def _recorded_run(kind: str, episodes: int = 10) -> tuple[Any, dict[int, Any], dict[int, Any]]:
    """A run of `kind` trained on dense-noise with every episode recorded: (spec, results, replays) by episode."""
    from learners.running.training import Run, RunSpec
    from sim.presets import load_preset

    spec = RunSpec(learner=kind, scenario=load_preset("dense-noise"), episodes=episodes, seed=5, eval_every=0)
    run = Run(spec)
    results, replays = {}, {}
    while not run.done:
        run.step(record=True)
        results[run.last_replay.episode] = run.last_result
        replays[run.last_replay.episode] = run.last_replay
    return spec, results, replays


@pytest.fixture
def recorded_run() -> Callable[..., tuple[Any, dict[int, Any], dict[int, Any]]]:
    """_recorded_run: train a run of a kind with every episode recorded."""
    return _recorded_run


@pytest.fixture
def scripted() -> type[ScriptedPolicy]:
    return ScriptedPolicy


@pytest.fixture
def fixed() -> Callable[..., ScriptedPolicy]:
    return fixed_path


@pytest.fixture
def open_world() -> Callable[..., Scenario]:
    return open_scenario


# Executors made inside the test process (tests/server/test_local_executor.py, tests/live/test_executor_watch.py) fork
# their workers from a forkserver that keeps the environment it started with, so their gate is set for the whole
# session, before any forkserver starts; the tests hold runs there with `process_gate`.
_SESSION_GATE = Gate(Path(tempfile.mkdtemp(prefix="evonav-test-gate.")))
os.environ[ENV] = str(_SESSION_GATE.directory)
atexit.register(shutil.rmtree, _SESSION_GATE.directory, ignore_errors=True)


@pytest.fixture
def process_gate() -> Iterator[Gate]:
    """The gate of the runs this test process trains itself (its executors' workers), released at the end."""
    yield _SESSION_GATE
    _SESSION_GATE.release()


@pytest.fixture(scope="module")
def module_gate(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Gate]:
    """A gate for a module's shared server, passed when it starts (`test_gate_dir=module_gate.directory`); each test
    holds with `with module_gate.holding(K):`, so that no hold outlives it."""
    g = Gate(tmp_path_factory.mktemp("gate"))
    yield g
    g.release()


@pytest.fixture
def gate(tmp_path: Path) -> Iterator[Gate]:
    """A gate of the test's own (tests/gates.py), every hold released at the end so no run is left waiting."""
    g = Gate(tmp_path / "gate")
    yield g
    g.release()


@pytest.fixture(scope="session")
def browser() -> Iterator[Any]:
    """One headless Chromium (Debian's, tests/server/browser.py) for every browser test of the session, tests/web's
    and tests/live's: Playwright's sync API runs an event loop in its thread, so a second instance started while
    one is open fails. Skipped where it cannot start, unless EVONAV_REQUIRE_BROWSER=1 (CI), which fails instead."""
    sys.path.insert(0, str(Path(__file__).parent / "server"))
    from browser import browser_missing, launch

    missing = browser_missing()
    if missing is not None:
        if os.environ.get("EVONAV_REQUIRE_BROWSER") == "1":
            pytest.fail(f"EVONAV_REQUIRE_BROWSER=1 but the browser tests cannot run: {missing}")
        pytest.skip(missing)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = launch(p)
        yield b
        b.close()

"""The live view's tests use the service's real-server harness (tests/server/server_harness.py)."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

sys.path.insert(0, str(Path(__file__).parent.parent / "server"))

from server_harness import LiveServer, server_factory  # noqa: E402


@pytest.fixture
def live_server(tmp_path: Path) -> Iterator[Callable[..., LiveServer]]:
    """A factory: live_server(**settings) starts a server on its own data directory under tmp_path."""
    with server_factory(tmp_path, None) as make:
        yield make


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[LiveServer, dict[str, Any]]]:
    """One server with a finished experiment (every learner kind, 1 run of 8 episodes on dense-noise)."""
    server = LiveServer(tmp_path_factory.mktemp("live"))
    server.start()
    body = {
        "name": "live: every learner",
        "scenario": {"preset": "dense-noise"},
        "learners": [{"kind": k} for k in ("neuroevolution", "policy-gradient", "random", "rule-based")],
        "episodes": 8,
        "runs": 1,
        "seed": 11,
        "eval_every": 0,
    }
    exp = server.create(body)
    done = server.wait_status(exp["id"], {"done", "failed"}, timeout=180)
    assert done["status"] == "done", [(r["status"], r["error"], r["incidents"]) for r in server.runs(exp["id"])]
    yield server, done
    server.kill_group()

"""Beyond one machine: PostgreSQL, Ray, Docker. These tests reuse the live-server harness of tests/server."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

# tests/server's helpers (server_harness, databases) are imported by module name, as the tests there do.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "server"))

from server_harness import LiveServer, server_factory  # noqa: E402


@pytest.fixture
def live_server(tmp_path: Path) -> Iterator[Callable[..., LiveServer]]:
    """A factory: live_server(**settings) starts a server on its own data directory; all are ended afterwards."""
    with server_factory(tmp_path, None) as make:
        yield make

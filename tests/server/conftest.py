"""Fixtures: a live server per test (a factory) or per module; the machinery is in server_harness.py."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from server_harness import LiveServer


@pytest.fixture
def live_server(tmp_path: Path) -> Iterator[Callable[..., LiveServer]]:
    """A factory: live_server(**settings) starts a server on its own data directory under tmp_path."""
    servers: list[LiveServer] = []

    def make(data_dir: Path | None = None, **settings: Any) -> LiveServer:
        server = LiveServer(data_dir or tmp_path / f"data{len(servers)}", **settings)
        servers.append(server)
        return server.start()

    yield make
    for server in servers:
        server.kill_group()


@pytest.fixture(scope="module")
def shared_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    """One server for the tests of a module that do not stop it."""
    server = LiveServer(tmp_path_factory.mktemp("shared"))
    server.start()
    yield server
    server.kill_group()

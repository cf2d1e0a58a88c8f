"""`evonav serve` at start-up: a taken port is refused before anything starts, and the log names the dashboard."""

from __future__ import annotations

import os
import re
import socket
import subprocess
import sys
from pathlib import Path

import httpx
from server_harness import TEST_SETTINGS, wait_until


def serve(data_dir: Path, *args: str, **env: str) -> subprocess.Popen[str]:
    clean = {k: v for k, v in os.environ.items() if not k.startswith("EVONAV_")}
    return subprocess.Popen(
        [sys.executable, "-m", "server.cli", "serve", "--data-dir", str(data_dir), *args],
        env=clean | TEST_SETTINGS | env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )


def test_a_taken_port_is_refused_before_anything_starts_saying_how_to_choose_another(tmp_path: Path) -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        process = serve(tmp_path / "data", "--port", str(port))
        out, err = process.communicate(timeout=120)
    assert process.returncode == 2, (out, err)
    assert f"port {port} on 127.0.0.1 is already in use" in err
    assert "--port" in err and "EVONAV_PORT" in err
    assert not (tmp_path / "data" / "evonav.db").exists(), "the database was migrated before the port was checked"
    assert "startup complete" not in out + err


def test_an_address_not_of_this_machine_names_the_host_setting(tmp_path: Path) -> None:
    process = serve(tmp_path / "data", "--host", "192.0.2.1")  # TEST-NET-1: never a local address
    out, err = process.communicate(timeout=120)
    assert process.returncode == 2, (out, err)
    assert "192.0.2.1 is not an address of this machine" in err and "EVONAV_HOST" in err


def test_the_log_names_the_dashboards_url_and_not_the_live_views_internal_port(tmp_path: Path) -> None:
    process = serve(tmp_path / "data", "--log-level", "info", EVONAV_PORT="0")  # a free port, shown in the log
    try:
        assert process.stdout is not None
        first = process.stdout.readline()
        found = re.search(r"the dashboard is at (http://127\.0\.0\.1:(\d+)/)", first)
        assert found, first
        url, port = found.group(1), found.group(2)
        wait_until(lambda: _answers(f"{url}api/health"), 120, f"the server at {url}")
        assert "<title>" in httpx.get(url, timeout=10).text
    finally:
        process.terminate()
        out, err = process.communicate(timeout=60)
    log = first + out + err
    # Only the dashboard's port appears: viser's banner and its websocket server's "listening" line would name
    # the live view's internal port, which a newcomer opens by mistake.
    # (The access log's client addresses are no URLs and name the clients' own ports.)
    ports = set(re.findall(r"(?:https?|wss?)://[^/\s]+:(\d+)", log))
    assert ports == {port}, log
    assert "viser" not in log.lower() and "listening on" not in log, log


def _answers(url: str) -> bool:
    try:
        return httpx.get(url, timeout=2).status_code == 200
    except httpx.HTTPError:
        return False

"""A real service for the tests: `evonav serve` in a subprocess on a loopback port, a real SQLite file.

`LiveServer` starts the service with EVONAV_* settings, waits until /api/health answers, and can be stopped
gracefully (SIGTERM), killed (SIGKILL) and started again on the same data directory. Every process it starts
runs in its own session, so teardown can end exactly those processes (the server and its workers) by group.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TypeVar

import httpx
from gates import pid_alive  # noqa: F401 (the tests of live servers import it from here)

T = TypeVar("T")

# Small but real: few episodes per curve event and frequent checkpoints, so tests see progress quickly.
TEST_SETTINGS = {
    "EVONAV_WORKERS": "2",
    "EVONAV_CHECKPOINT_EVERY": "20",
    "EVONAV_CURVE_BATCH": "5",
    "EVONAV_CANCEL_GRACE_S": "3",
    # Full priority: on a shared test machine, niced workers would wait behind everyone else's processes.
    "EVONAV_WORKER_NICE": "0",
}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_until(probe: Callable[[], T], timeout: float, what: str, interval: float = 0.1) -> T:
    """Call `probe` until it returns something truthy; fail naming `what` after `timeout` seconds."""
    deadline = time.monotonic() + timeout
    last: T | None = None
    while time.monotonic() < deadline:
        last = probe()
        if last:
            return last
        time.sleep(interval)
    raise AssertionError(f"timed out after {timeout} s waiting for {what} (last: {last!r})")


class LiveServer:
    def __init__(self, data_dir: Path, **settings: Any) -> None:
        self.data_dir = data_dir
        self.settings = {**TEST_SETTINGS, **{f"EVONAV_{k.upper()}": str(v) for k, v in settings.items()}}
        self.process: subprocess.Popen[bytes] | None = None
        self.url = ""
        self.starts = 0

    @property
    def log_path(self) -> Path:
        return self.data_dir / f"server-{self.starts}.log"

    def start(self, timeout: float = 60.0) -> LiveServer:
        self.data_dir.mkdir(parents=True, exist_ok=True)
        self.starts += 1
        port = free_port()
        self.url = f"http://127.0.0.1:{port}"
        env = {k: v for k, v in os.environ.items() if not k.startswith("EVONAV_")}
        env |= {"EVONAV_DATA_DIR": str(self.data_dir), **self.settings}
        with self.log_path.open("wb") as log:
            self.process = subprocess.Popen(
                [sys.executable, "-m", "server.cli", "serve", "--port", str(port), "--log-level", "warning"],
                env=env,
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        wait_until(self._healthy, timeout, f"the server at {self.url} to answer (log: {self.log_path})")
        return self

    def _healthy(self) -> bool:
        assert self.process is not None
        if self.process.poll() is not None:
            raise AssertionError(f"the server exited with {self.process.returncode}:\n{self.log_path.read_text()}")
        try:
            return httpx.get(f"{self.url}/api/health", timeout=2).status_code == 200
        except httpx.HTTPError:
            return False

    def stop(self, sig: signal.Signals = signal.SIGTERM, timeout: float = 30.0) -> int:
        """Send `sig` to the server process (not its workers) and wait for it to end."""
        assert self.process is not None
        self.process.send_signal(sig)
        return self.process.wait(timeout)

    def kill_group(self) -> None:
        """End every process this server started (its workers included); they share its session's group."""
        if self.process is None:
            return
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            with contextlib.suppress(subprocess.TimeoutExpired):
                self.process.wait(20)
        with contextlib.suppress(ProcessLookupError):
            os.killpg(self.process.pid, signal.SIGKILL)
        self.process.wait(10)

    # -- HTTP --------------------------------------------------------------------------------------------------

    def request(self, method: str, path: str, **kwargs: Any) -> httpx.Response:
        return httpx.request(method, f"{self.url}{path}", timeout=30, **kwargs)

    def get(self, path: str, **kwargs: Any) -> httpx.Response:
        return self.request("GET", path, **kwargs)

    def post(self, path: str, **kwargs: Any) -> httpx.Response:
        return self.request("POST", path, **kwargs)

    def delete(self, path: str, **kwargs: Any) -> httpx.Response:
        return self.request("DELETE", path, **kwargs)

    def create(self, body: dict[str, Any], **kwargs: Any) -> dict[str, Any]:
        r = self.post("/api/experiments", json=body, **kwargs)
        assert r.status_code == 201, r.text
        return r.json()

    def experiment(self, experiment_id: int) -> dict[str, Any]:
        r = self.get(f"/api/experiments/{experiment_id}")
        assert r.status_code == 200, r.text
        return r.json()

    def runs(self, experiment_id: int) -> list[dict[str, Any]]:
        r = self.get(f"/api/experiments/{experiment_id}/runs")
        assert r.status_code == 200, r.text
        return r.json()

    def wait_status(self, experiment_id: int, statuses: set[str], timeout: float) -> dict[str, Any]:
        def probe() -> dict[str, Any] | None:
            exp = self.experiment(experiment_id)
            return exp if exp["status"] in statuses else None

        return wait_until(probe, timeout, f"experiment {experiment_id} to be {statuses}", interval=0.2)


@contextlib.contextmanager
def server_factory(root: Path, database_url: str | None = None) -> Iterator[Callable[..., LiveServer]]:
    """make(**settings) starts a server on its own data directory under `root` (on `database_url` when given);
    every server made is ended afterwards. The `live_server` fixtures of the test folders are this."""
    servers: list[LiveServer] = []

    def make(data_dir: Path | None = None, **settings: Any) -> LiveServer:
        if database_url is not None:
            settings.setdefault("database_url", database_url)
        server = LiveServer(data_dir or root / f"data{len(servers)}", **settings)
        servers.append(server)
        return server.start()

    try:
        yield make
    finally:
        for server in servers:
            server.kill_group()


def experiment_body(**fields: Any) -> dict[str, Any]:
    body: dict[str, Any] = {
        "name": "test",
        "scenario": {"preset": "no-obstacles"},
        "learners": [{"kind": "neuroevolution"}, {"kind": "rule-based"}],
        "episodes": 20,
        "runs": 2,
        "seed": 7,
        "eval_every": 10,
        "eval_starts": 2,
    }
    body.update(fields)
    return body

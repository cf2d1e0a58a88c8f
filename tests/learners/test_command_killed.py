"""A killed `evonav train` or `evonav study` takes its worker processes with it, however it is killed.

Real commands, real workers (the service's executor, which the command drives): a worker forked by the forkserver
is a child of the forkserver, not of the command, so it must notice by itself that the command has gone (a SIGTERM
stops it cooperatively, a SIGKILL leaves it to its watch of the parent sentinel). The command runs in a session
of its own, so every process it started, whoever their parent is now, is found by its session id.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from gates import Gate


def session_members(sid: int) -> set[int]:
    members = set()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        with contextlib.suppress(OSError, IndexError, ValueError):
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            if int(fields[3]) == sid and fields[0] != "Z":  # the session id; a zombie has ended
                members.add(int(entry.name))
    return members


def wait_for(condition, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.1)
    return condition()


COMMANDS = {  # fmt: skip
    "train": ["train", "--scenario", "dense", "--learners", "random", "--episodes", "100", "--runs", "4"],
    "study": [
        "study",
        "--scenario",
        "density",
        "--learners",
        "random",
        "--axis",
        "scenario.parameters.obstacles=0,5",
        "--episodes",
        "100",
        "--runs",
        "2",
    ],
}
HOLD = 30  # the gate (tests/gates.py) holds every run here until the command is killed


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads process sessions from /proc (Linux)")
@pytest.mark.parametrize(
    ("command", "start", "sig"),
    [
        ("train", "forkserver", signal.SIGTERM),
        ("train", "spawn", signal.SIGKILL),
        ("study", "forkserver", signal.SIGKILL),
    ],
)
def test_the_workers_of_a_killed_command_exit_with_it(tmp_path, gate: Gate, command, start, sig) -> None:
    args = [*COMMANDS[command], "--workers", "2", "--out", str(tmp_path / "out"), "--quiet"]
    p = subprocess.Popen(
        [sys.executable, "-m", "server.cli", *args],
        env={**os.environ, "EVONAV_WORKER_START": start, **gate.hold(HOLD).env},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    try:
        # both workers in the middle of a run; beside them (forkserver) the forkserver, or (spawn) the resource tracker
        workers = gate.wait_held(HOLD, count=2, timeout=60)
        assert p.poll() is None, p.stderr.read().decode() if p.stderr else ""
        started = session_members(p.pid) - {p.pid}
        assert set(workers) < started and len(started) >= 3
        p.send_signal(sig)
        p.wait(10)
        assert wait_for(lambda: not session_members(p.pid), 15), f"still running: {session_members(p.pid)}"
    finally:
        if p.poll() is None:
            p.kill()
        with contextlib.suppress(ProcessLookupError):
            os.killpg(p.pid, signal.SIGKILL)
        p.wait(10)

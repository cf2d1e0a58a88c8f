"""`evonav train --out DIR` trains through the service's machinery into DIR/evonav.db, which `evonav serve` serves.

Real commands in subprocesses, real workers, a real server on the command's store. What the dashboard shows of
the command's experiment is what the command wrote, and both are the runs of learners.running.training.execute run
directly. A command stopped mid-run (held there by the gate, tests/gates.py), however it is stopped, resumes when
run again on the same DIR: every episode once, from the run's checkpoint.
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import signal
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest
from gates import Gate
from server_harness import LiveServer, wait_until
from test_durability import direct_objectives

TRAIN = ["train", "--scenario", "no-obstacles", "--learners", "neuroevolution", "--episodes", "30", "--runs", "2",
         "--workers", "2", "--seed", "5", "--eval-every", "10", "--quiet"]  # fmt: skip
CHECKPOINT_EVERY = 10
HOLD = 25  # after the checkpoint at 20: a killed run resumes from 20, a stopped one from 25


def evonav(out: Path, env: dict[str, str] | None = None) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "server.cli", *TRAIN, "--out", str(out)],
        env={**os.environ, "EVONAV_CHECKPOINT_EVERY": str(CHECKPOINT_EVERY), **(env or {})},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )


def finish(p: subprocess.Popen[str], timeout: float = 180) -> None:
    out, err = p.communicate(timeout=timeout)
    assert p.returncode == 0, err


def stored_episodes(out: Path) -> list[int]:
    with contextlib.closing(sqlite3.connect(out / "evonav.db")) as c:
        return [n for (n,) in c.execute("SELECT episodes_done FROM runs ORDER BY id")]


def curves_csv(out: Path) -> dict[tuple[str, int], list[float]]:
    runs: dict[tuple[str, int], list[float]] = {}
    for row in csv.DictReader((out / "curves.csv").open()):
        values = runs.setdefault((row["learner"], int(row["run"])), [])
        assert int(row["episode"]) == len(values)  # every episode once, in order
        values.append(float(row["objective"]))
    return runs


def test_a_trained_store_is_served_and_its_curves_are_the_commands_and_executes(tmp_path: Path) -> None:
    out = tmp_path / "out"
    finish(evonav(out))
    summary = json.loads((out / "summary.json").read_text())
    written = curves_csv(out)
    server = LiveServer(out).start()
    try:
        [exp] = server.get("/api/experiments").json()["items"]
        assert exp["status"] == "done"
        detail = server.experiment(exp["id"])
        body = server.get(f"/api/experiments/{exp['id']}/curves", params={"runs": "true"}).json()
        served = {(c["learner"], rv["index"]): rv["values"] for c in body["learners"] for rv in c["run_values"]}
        assert served == written
        for (label, index), values in served.items():
            assert values == direct_objectives(detail["config"], label, index)
        finals = {r["index"]: r["final_performance"] for r in server.runs(exp["id"])}
        assert [finals[i] for i in range(2)] == summary["learners"]["neuroevolution"]["final_performance_runs"]
        networks = server.get("/api/networks", params={"experiment": exp["id"]}).json()["items"]
        assert len(networks) == 2 == len(list((out / "networks").iterdir()))
    finally:
        server.kill_group()


@pytest.mark.parametrize(("sig", "resumed_from"), [(signal.SIGKILL, 20), (signal.SIGTERM, HOLD)])
def test_a_command_stopped_mid_run_resumes_when_run_again(
    tmp_path: Path, gate: Gate, sig: signal.Signals, resumed_from: int
) -> None:
    out = tmp_path / "out"
    p = evonav(out, gate.hold(HOLD).env)
    try:
        gate.wait_held(HOLD, count=2, timeout=60)
        wait_until(lambda: stored_episodes(out) == [HOLD, HOLD], 30, "the held runs' episodes stored")
        p.send_signal(sig)
        p.wait(30)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(p.pid, signal.SIGKILL)  # whatever of it is left (its workers leave by themselves)
    assert not (out / "summary.json").exists()
    gate.release(HOLD)
    finish(evonav(out))
    with contextlib.closing(sqlite3.connect(out / "evonav.db")) as c:
        assert c.execute("SELECT count(*) FROM experiments").fetchone() == (1,)
        assert c.execute("SELECT DISTINCT status, resumed_from FROM runs").fetchall() == [("done", resumed_from)]
    written = curves_csv(out)
    fresh = tmp_path / "fresh"
    finish(evonav(fresh))
    assert written == curves_csv(fresh) and len(written) == 2 and all(len(v) == 30 for v in written.values())

"""Faults beyond killed processes, made for real: a full disk, a database file removed or replaced under a running
server, a PostgreSQL server stopped and started again, a checkpoint that cannot be used.

Each test asserts what must hold after the fault: the experiment (and the study) finished, every run has every
episode once, the curves are those of an undisturbed run (learners.running.training.execute, run directly), and while
the fault lasted the server said what was wrong (/api/health, the experiment's progress, its log, once).

The full disk is a tmpfs mounted by the test, filled and then grown; mounting needs root (CI runs as root), so
as any other user those tests skip and say why. The PostgreSQL test starts a PostgreSQL server of its own (the
binaries .ci/setup.d/20-postgres.sh installs), so that stopping it disturbs no other test.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import os
import shutil
import signal
import sqlite3
import subprocess
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from databases import _unavailable, require_postgres_driver
from gates import Gate
from server_harness import LiveServer, experiment_body, free_port, wait_until
from test_durability import direct_objectives

EPISODES = 300
# The fault lands mid-run: the runs are held there by the test's gate (tests/gates.py), and released once it is made.
HOLD = 100
LEARNERS = [{"kind": "neuroevolution"}, {"kind": "rule-based"}]


# -- helpers ----------------------------------------------------------------------------------------------------


@contextlib.contextmanager
def tmpfs(path: Path, size: str) -> Iterator[Path]:
    if os.geteuid() != 0:
        pytest.skip("a full disk is made with a tmpfs the test mounts, which needs root (CI runs as root)")
    path.mkdir(parents=True, exist_ok=True)
    subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size},mode=0755", "tmpfs", str(path)], check=True)
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", str(path)], check=False)


def fill(disk: Path) -> Path:
    """Take every free byte of `disk` (a file of its own), as another program filling the disk would."""
    filler = disk / "filler"
    chunk = b"\0" * 65536
    with filler.open("wb", buffering=0) as f:
        while True:
            try:
                f.write(chunk)
            except OSError as e:
                if e.errno != errno.ENOSPC:
                    raise
                chunk = chunk[: len(chunk) // 2]
                if not chunk:
                    break
    return filler


def grow(disk: Path, size: str) -> None:
    subprocess.run(["mount", "-o", f"remount,size={size}", str(disk)], check=True)


def assert_every_episode_once_and_undisturbed(server: LiveServer, experiment_id: int) -> None:
    detail = server.experiment(experiment_id)
    assert detail["status"] == "done", server.runs(experiment_id)
    body = server.get(f"/api/experiments/{experiment_id}/curves", params={"runs": "true"}).json()
    episodes = detail["config"]["episodes"]
    for curve in body["learners"]:
        runs = detail["config"]["runs"]
        assert curve["episode"] == list(range(episodes)) and curve["n"] == [runs] * episodes, curve["learner"]
        for run in curve["run_values"]:
            assert run["values"] == direct_objectives(detail["config"], curve["learner"], run["index"])


def log_lines(server: LiveServer, phrase: str) -> list[str]:
    lines = []
    for i in range(1, server.starts + 1):
        log = server.data_dir / f"server-{i}.log"
        if log.exists():
            lines += [line for line in log.read_text().splitlines() if phrase in line]
    return lines


# -- a full disk --------------------------------------------------------------------------------------------------


def test_a_full_disk_pauses_training_says_why_and_then_finishes_everything_without_a_loss(
    live_server: Callable[..., LiveServer], tmp_path: Path, gate: Gate
) -> None:
    with tmpfs(tmp_path / "disk", "8m") as disk:
        server = live_server(database_url=f"sqlite:///{disk / 'evonav.db'}", test_gate_dir=gate.hold(HOLD).directory)
        exp = server.create(experiment_body(learners=LEARNERS, runs=2, episodes=EPISODES, eval_every=50))
        study = server.post("/api/studies", json={
            "name": "sweep", "axes": [{"path": "learners.ne.params.epsilon", "values": [0.1, 0.3]}],
            "base": {**experiment_body(episodes=EPISODES, runs=1, eval_every=50),
                     "learners": [{"kind": "neuroevolution", "label": "ne"}]}})  # fmt: skip
        assert study.status_code == 201, study.text
        study_id = study.json()["id"]
        gate.wait_held(HOLD, count=2)  # two runs (of the experiment or the study: they share the workers)

        def stored() -> int:
            return sum(server.get(path).json()["progress"]["episodes_done"]
                       for path in (f"/api/experiments/{exp['id']}", f"/api/studies/{study_id}"))  # fmt: skip

        wait_until(lambda: stored() == 2 * HOLD, 30, "the held runs' points to be stored")

        filler = fill(disk)
        gate.release(HOLD)  # the runs go on, and what they report cannot be written
        health = wait_until(lambda: (r := server.get("/api/health")).status_code == 503 and r.json(), 30, "a 503")
        assert health["status"] == "degraded" and health["database"] == "disk full", health
        assert "database or disk is full" in health["problem"] and "paused" in health["problem"]
        stalled = server.experiment(exp["id"])["progress"]
        assert "disk full" in stalled["stalled"] and stalled["eta_s"] is None
        assert "disk full" in server.get(f"/api/studies/{study_id}").json()["progress"]["stalled"]
        waiting = [e for e in server.get("/api/experiments").json()["items"] if e["status"] in ("queued", "running")]
        assert exp["id"] in [e["id"] for e in waiting] and all("disk full" in e["progress"]["stalled"] for e in waiting)
        # Back-pressure: nothing moves while nothing can be written, and nothing is lost meanwhile.
        time.sleep(2)
        held = server.experiment(exp["id"])["progress"]["episodes_done"]
        time.sleep(2)
        assert server.experiment(exp["id"])["progress"]["episodes_done"] == held < 4 * EPISODES
        # A write the API is asked for cannot be made either: a clear 503 that changes nothing, never a 500.
        refused = server.post("/api/experiments", json=experiment_body())
        assert refused.status_code == 503 and "disk full" in refused.json()["detail"], refused.text

        grow(disk, "64m")  # room again: it carries on by itself, no restart
        filler.unlink()
        wait_until(lambda: server.get("/api/health").status_code == 200, 30, "health to be ok again")
        server.wait_status(exp["id"], {"done", "failed"}, timeout=120)
        wait_until(lambda: server.get(f"/api/studies/{study_id}").json()["status"] == "done", 120, "the study")
        assert_every_episode_once_and_undisturbed(server, exp["id"])
        for point in server.get(f"/api/studies/{study_id}").json()["points"]:
            assert_every_episode_once_and_undisturbed(server, point["experiment_id"])
        assert server.experiment(exp["id"])["progress"]["stalled"] is None
        assert all(r["deaths"] == 0 for r in server.runs(exp["id"]))
        # Said once per change of state, not once per retry.
        assert len(log_lines(server, "the database cannot write (disk full")) == 1, log_lines(server, "cannot")
        assert len(log_lines(server, "the database writes again")) == 1
        server.kill_group()


# -- the database file removed or replaced ----------------------------------------------------------------------


@pytest.mark.parametrize("fault", ["removed", "replaced"])
def test_a_database_file_removed_or_replaced_stops_the_server_cleanly_writing_nothing_more(
    live_server: Callable[..., LiveServer], gate: Gate, fault: str
) -> None:
    server = live_server(test_gate_dir=gate.hold(HOLD).directory)
    database = server.data_dir / "evonav.db"
    server.create(experiment_body(learners=LEARNERS, runs=2, episodes=EPISODES))
    gate.wait_held(HOLD, count=2)
    if fault == "removed":
        for suffix in ("", "-wal", "-shm"):
            Path(f"{database}{suffix}").unlink(missing_ok=True)
    else:
        other = server.data_dir / "other.db"
        source, copy = sqlite3.connect(database), sqlite3.connect(other)
        source.backup(copy)  # another database where this one was: a restored backup, say
        source.close()
        copy.close()
        os.replace(other, database)
        before = hashlib.sha256(database.read_bytes()).hexdigest()
    gate.release(HOLD)  # the runs go on, and have something to write
    assert server.process is not None
    code = server.process.wait(30)  # it stops by itself
    log = server.log_path.read_text()
    assert code == 1, log
    assert f"the database file {database} was {fault} while the server ran" in log
    assert "the server stopped without writing anything more" in log
    assert "Traceback" not in log
    if fault == "removed":
        assert not database.exists()  # nothing made a new, empty database in its place
    else:
        assert hashlib.sha256(database.read_bytes()).hexdigest() == before  # not one byte written to the new file


# -- a corrupt checkpoint -----------------------------------------------------------------------------------------


def test_a_run_whose_checkpoint_is_cut_short_starts_over_says_so_and_ends_as_an_undisturbed_run(
    live_server: Callable[..., LiveServer], gate: Gate
) -> None:
    server = live_server(workers=1, test_gate_dir=gate.hold(50).directory)  # held past its checkpoint at 40
    exp = server.create(experiment_body(learners=[{"kind": "neuroevolution"}], runs=1, episodes=EPISODES))
    gate.wait_held(50)
    wait_until(lambda: server.runs(exp["id"])[0]["checkpoint_episode"] == 40, 30, "the checkpoint at 40")
    server.stop(signal.SIGKILL)
    gate.release(50)
    c = sqlite3.connect(server.data_dir / "evonav.db")  # a row cut short, as a full disk or a crash leaves it
    with c:
        c.execute("UPDATE checkpoints SET state = substr(state, 1, length(state) / 2)")
    c.close()
    server.start()
    server.wait_status(exp["id"], {"done", "failed"}, timeout=60)
    (run,) = server.runs(exp["id"])
    assert (run["status"], run["attempts"], run["deaths"]) == ("done", 2, 0), run
    (incident,) = run["incidents"]
    assert "could not be used: it is not readable JSON" in incident["what"]
    assert "started over from 0" in incident["what"]
    assert_every_episode_once_and_undisturbed(server, exp["id"])


# -- PostgreSQL lost and back -------------------------------------------------------------------------------------


def postgres_binaries() -> Path:
    require_postgres_driver()
    found = sorted(Path("/usr/lib/postgresql").glob("*/bin/initdb"))
    if not found:
        _unavailable("no PostgreSQL server binaries in /usr/lib/postgresql (.ci/setup.d/20-postgres.sh installs them)")
    return found[-1].parent


class PostgresServer:
    """A PostgreSQL server of the test's own, on loopback, that it may stop and start."""

    def __init__(self, directory: Path) -> None:
        self.bin = postgres_binaries()
        self.dir = directory
        self.port = free_port()
        self.dir.mkdir(parents=True, exist_ok=True)
        self._as = ["runuser", "-u", "postgres", "--"] if os.geteuid() == 0 else []
        if os.geteuid() == 0:
            if subprocess.run(["id", "postgres"], capture_output=True).returncode != 0:
                _unavailable("running PostgreSQL as root needs a `postgres` user (.ci/setup.d/20-postgres.sh adds it)")
            shutil.chown(self.dir, "postgres")
        self._run("initdb", "-D", str(self.dir / "data"), "-U", "evonav", "--auth=trust", "--no-instructions")
        self.start()
        self._run("createdb", "-h", "127.0.0.1", "-p", str(self.port), "-U", "evonav", "evonav")
        self.url = f"postgresql+psycopg://evonav@127.0.0.1:{self.port}/evonav"

    def _run(self, tool: str, *args: str) -> None:
        subprocess.run([*self._as, str(self.bin / tool), *args], check=True, capture_output=True)

    def start(self) -> None:
        options = f"-c listen_addresses=127.0.0.1 -p {self.port} -k {self.dir} -c fsync=off"
        self._run("pg_ctl", "-D", str(self.dir / "data"), "-l", str(self.dir / "log"), "-w", "-o", options, "start")

    def stop(self) -> None:
        self._run("pg_ctl", "-D", str(self.dir / "data"), "-m", "fast", "-w", "stop")


@pytest.fixture
def own_postgres() -> Iterator[PostgresServer]:
    # Not under pytest's tmp_path: its directories are root's alone, and PostgreSQL runs as `postgres` there.
    directory = Path(tempfile.mkdtemp(prefix="evonav-pg-faults."))
    try:
        server = PostgresServer(directory)
        yield server
        with contextlib.suppress(subprocess.CalledProcessError):
            server.stop()
    finally:
        shutil.rmtree(directory, ignore_errors=True)


def test_a_postgresql_server_stopped_and_started_again_is_waited_for_and_the_lock_taken_again(
    own_postgres: PostgresServer, live_server: Callable[..., LiveServer], gate: Gate
) -> None:  # own_postgres first: it outlives the servers, so their teardown sees no fault of its own
    server = live_server(database_url=own_postgres.url, test_gate_dir=gate.hold(HOLD).directory)
    exp = server.create(experiment_body(learners=LEARNERS, runs=2, episodes=EPISODES))
    gate.wait_held(HOLD, count=2)

    own_postgres.stop()
    gate.release(HOLD)  # the runs go on while the database is gone
    health = wait_until(lambda: (r := server.get("/api/health")).status_code == 503 and r.json(), 30, "a 503")
    assert health["database"] == "unreachable", health
    down = server.get(f"/api/experiments/{exp['id']}")
    assert down.status_code == 503 and "unreachable" in down.json()["detail"], down.text  # a clear answer, no 500
    time.sleep(3)
    own_postgres.start()

    wait_until(lambda: server.get("/api/health").status_code == 200, 60, "health to be ok again")
    server.wait_status(exp["id"], {"done", "failed"}, timeout=120)
    assert_every_episode_once_and_undisturbed(server, exp["id"])
    assert len(log_lines(server, "the database cannot write (unreachable")) == 1, log_lines(server, "cannot")
    assert len(log_lines(server, "the one-server lock is ours again")) == 1
    # The lock is this server's again: a second server on the database is refused.
    second = LiveServer(server.data_dir.parent / "second", database_url=own_postgres.url)
    with pytest.raises(AssertionError, match="another evonav server is using the database"):
        second.start(timeout=30)
    second.kill_group()

"""The Ray executor through a live server: EVONAV_EXECUTOR=ray trains every run as a Ray task.

Most tests use a Ray cluster the tests start on this machine (`ray start --head`, 2 CPUs, no dashboard, no usage
statistics), which the server joins through EVONAV_RAY_ADDRESS with evonav's code shipped in the job's runtime
environment, as on a real cluster; one test lets the server start a local Ray of its own (no address).

The same experiment as through local worker processes gives the same curves; a Ray worker process killed mid-run
(kill -9) is retried from the run's last checkpoint and gives the run it would have given; a cancel stops the
runs within seconds and keeps their points; a delete cancels the tasks by force, which ends their Ray worker
processes. Without Ray installed, the server says how to get it and exits non-zero.

These skip when Ray is not installed, unless EVONAV_REQUIRE_RAY=1 (CI sets it).
"""

from __future__ import annotations

import importlib.util
import os
import secrets
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from gates import Gate
from server_harness import LiveServer, experiment_body, free_port, pid_alive, wait_until
from test_durability import EPISODES, HOLD, assert_complete, direct_objectives, per_run_curves

# Not imported here: Ray reads its token settings when it is first imported, which must be after ray_token.
if importlib.util.find_spec("ray") is None:
    if os.environ.get("EVONAV_REQUIRE_RAY") == "1":
        raise ModuleNotFoundError("EVONAV_REQUIRE_RAY=1 but Ray is not installed: pip install -e '.[ray]'")
    pytest.skip("Ray is not installed: pip install -e '.[ray]' (or make test EXTRAS=test,ray)", allow_module_level=True)


@pytest.fixture(scope="module")
def ray_token() -> Iterator[str]:
    """Token authentication, as on a real cluster: every Ray process of these tests (the head, the servers, their
    workers) gets the same token through the environment."""
    token = secrets.token_hex(32)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("RAY_AUTH_MODE", "token")
        mp.setenv("RAY_AUTH_TOKEN", token)
        mp.setenv("RAY_USAGE_STATS_ENABLED", "0")
        yield token


@pytest.fixture(scope="module")
def ray_cluster(tmp_path_factory: pytest.TempPathFactory, ray_token: str) -> Iterator[str]:
    """A one-node Ray cluster (its head, with 2 CPUs), in a session of its own so teardown ends exactly it."""
    port = free_port()
    log = (tmp_path_factory.mktemp("ray-head") / "head.log").open("wb")
    ray_cli = str(Path(sys.executable).with_name("ray"))
    head = subprocess.Popen([ray_cli, "start", "--head", f"--port={port}", "--num-cpus=2", "--include-dashboard=false",
                             "--node-ip-address=127.0.0.1", "--disable-usage-stats", "--block"], stdout=log,
                            stderr=subprocess.STDOUT, start_new_session=True)  # fmt: skip
    address = f"127.0.0.1:{port}"
    try:
        wait_until(lambda: head.poll() is not None or cluster_answers(address), 120, f"the Ray head at {address}")
        assert head.poll() is None, f"ray start failed: {log.name}"
        yield address
    finally:
        os.killpg(head.pid, signal.SIGTERM)
        try:
            head.wait(5)  # a head drains for 30 s by default; nothing is left to drain
        except subprocess.TimeoutExpired:
            os.killpg(head.pid, signal.SIGKILL)
            head.wait(10)
        log.close()


def cluster_answers(address: str) -> bool:
    probe = f"import ray; ray.init(address={address!r}, logging_level='ERROR'); ray.shutdown()"
    return subprocess.run([sys.executable, "-c", probe], capture_output=True, timeout=60).returncode == 0


@pytest.fixture(scope="module")
def ray_server(tmp_path_factory: pytest.TempPathFactory, ray_cluster: str, module_gate: Gate) -> Iterator[LiveServer]:
    server = LiveServer(Path(tmp_path_factory.mktemp("ray")), executor="ray", ray_address=ray_cluster, workers=2,
                        test_gate_dir=module_gate.directory)  # fmt: skip
    server.start(timeout=120)  # joining Ray takes seconds
    yield server
    server.kill_group()


def test_an_experiment_on_ray_gives_the_runs_local_workers_give(ray_server: LiveServer) -> None:
    exp = ray_server.create(experiment_body(runs=2, episodes=30, eval_every=10))
    done = ray_server.wait_status(exp["id"], {"done", "failed"}, timeout=120)
    runs = ray_server.runs(exp["id"])
    assert done["status"] == "done", runs
    assert all(r["episodes_done"] == 30 and r["attempts"] == 1 and r["deaths"] == 0 for r in runs)
    curves = per_run_curves(ray_server, exp["id"])
    for label in ("neuroevolution", "rule-based"):
        for index in (0, 1):
            assert curves[(label, index)] == direct_objectives(done["config"], label, index), (label, index)
    evaluations = ray_server.get(f"/api/experiments/{exp['id']}/evaluations").json()
    assert {c["learner"]: c["episode"] for c in evaluations["learners"]}["neuroevolution"] == [10, 20, 30]
    nets = ray_server.get("/api/networks", params={"experiment": exp["id"]}).json()
    assert nets["total"] == 2  # neuro-evolution's converged networks came back through Ray
    # The runs trained in Ray's worker processes, not in children of the server.
    server_children = set(subprocess.run(["pgrep", "-P", str(ray_server.process.pid)], capture_output=True,
                                         text=True).stdout.split())  # fmt: skip
    assert not {str(r["worker_pid"]) for r in runs} & server_children


def test_a_killed_ray_worker_is_retried_from_the_last_checkpoint(ray_server: LiveServer, module_gate: Gate) -> None:
    with module_gate.holding(HOLD):
        exp = ray_server.create(experiment_body(scenario={"preset": "dense"}, learners=[{"kind": "neuroevolution"}],
                                                runs=1, episodes=EPISODES, eval_every=50))  # fmt: skip
        (victim,) = module_gate.wait_held(HOLD)
        wait_until(lambda: ray_server.runs(exp["id"])[0]["checkpoint_episode"] == 40, 30, "the checkpoint at 40")
        assert ray_server.runs(exp["id"])[0]["worker_pid"] == victim
        os.kill(victim, signal.SIGKILL)  # the Ray worker process that runs the task

    done = ray_server.wait_status(exp["id"], {"done", "failed"}, timeout=120)
    (run,) = ray_server.runs(exp["id"])
    assert done["status"] == "done", run
    assert (run["attempts"], run["deaths"], run["episodes_done"]) == (2, 1, EPISODES)
    assert run["worker_pid"] is None and run["error"] is None
    assert_complete(ray_server, exp["id"], runs=1)
    resumed = per_run_curves(ray_server, exp["id"])[("neuroevolution", 0)]
    assert resumed == direct_objectives(done["config"], "neuroevolution", 0)  # the same run, not just a run


def test_cancel_stops_ray_tasks_within_seconds_and_keeps_their_points(
    ray_server: LiveServer, module_gate: Gate
) -> None:
    def all_cancelled() -> list[dict] | None:
        rs = ray_server.runs(exp["id"])
        return rs if all(r["status"] == "cancelled" for r in rs) else None

    with module_gate.holding(10):  # the holds stand until the cancel is through: the runs cannot end first
        exp = ray_server.create(experiment_body(learners=[{"kind": "policy-gradient"}], runs=3, episodes=100))
        module_gate.wait_held(10, count=2)  # two runs held in flight; the third queued
        t0 = time.monotonic()
        assert ray_server.post(f"/api/experiments/{exp['id']}/cancel").status_code == 200
        runs = wait_until(all_cancelled, 15, "every run to be cancelled")
        assert time.monotonic() - t0 < 15
    trained = [r for r in runs if r["attempts"] == 1]
    assert len(trained) == 2 and all(r["episodes_done"] == 10 and r["deaths"] == 0 for r in trained)
    curve = ray_server.get(f"/api/experiments/{exp['id']}/curves").json()["learners"][0]
    assert curve["n"] == [2] * 10  # what was produced is kept, one point per episode and run
    # The slots are free again.
    nxt = ray_server.create(experiment_body(learners=[{"kind": "rule-based"}], runs=1, episodes=10))
    assert ray_server.wait_status(nxt["id"], {"done"}, timeout=60)["status"] == "done"


def test_delete_cancels_the_tasks_by_force(ray_server: LiveServer, module_gate: Gate) -> None:
    with module_gate.holding(10):
        exp = ray_server.create(experiment_body(learners=[{"kind": "policy-gradient"}], runs=2, episodes=100))
        pids = module_gate.wait_held(10, count=2)
        assert ray_server.delete(f"/api/experiments/{exp['id']}").status_code == 204
        # ray.cancel(force=True) ends the worker process that ran the task (Ray starts another when it needs one).
        wait_until(lambda: not any(pid_alive(p) for p in pids), 20, f"Ray workers {pids} to end")
    assert ray_server.get("/api/health").json()["runs_running"] == 0
    nxt = ray_server.create(experiment_body(learners=[{"kind": "rule-based"}], runs=2, episodes=10))
    assert ray_server.wait_status(nxt["id"], {"done"}, timeout=60)["status"] == "done"


def test_without_an_address_the_server_starts_a_local_ray(tmp_path: Path, ray_token: str) -> None:
    server = LiveServer(tmp_path, executor="ray", workers=2)
    try:
        server.start(timeout=120)
        exp = server.create(experiment_body(learners=[{"kind": "rule-based"}], runs=2, episodes=10))
        assert server.wait_status(exp["id"], {"done", "failed"}, timeout=120)["status"] == "done"
        server.stop()
        assert "Traceback" not in server.log_path.read_text()
    finally:
        server.kill_group()


def test_without_ray_the_server_says_how_to_install_it(tmp_path: Path) -> None:
    # `None` in sys.modules is Python's own way of making an import fail as if the package were not there.
    code = "import sys; sys.modules['ray'] = None; from server.cli import main; sys.exit(main(sys.argv[1:]))"
    env = {k: v for k, v in os.environ.items() if not k.startswith("EVONAV_")}
    env |= {"EVONAV_EXECUTOR": "ray", "EVONAV_DATA_DIR": str(tmp_path)}
    result = subprocess.run([sys.executable, "-c", code, "serve", "--port", str(free_port())], env=env,
                            capture_output=True, text=True, timeout=60)  # fmt: skip
    assert result.returncode == 2
    assert "pip install 'evonav[ray]'" in result.stderr and "Traceback" not in result.stderr


def test_frames_flow_from_ray_tasks_only_while_a_run_is_watched(
    ray_cluster: str, gate: Gate, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The executor's watch/frame contract (server/executor/local.py) through Ray: frames of a watched run, about
    one a second, the newest only; none once it is no longer watched; curve points never held back by them."""
    from learners.running.training import RunSpec
    from server.executor.events import CurveArrays, Frame
    from server.executor.ray_backend import RayExecutor
    from sim.presets import load_preset

    def collect(seconds: float, until: type | None = None) -> list:
        """Events for `seconds`, or (`until`) until the first of that type, within `seconds`."""
        events, deadline = [], time.monotonic() + seconds
        while time.monotonic() < deadline:
            events.extend(executor.poll(0.1))
            if until is not None and any(isinstance(e, until) for _, e in events):
                return events
        assert until is None, f"no {until.__name__} within {seconds} s: {[type(e).__name__ for _, e in events]}"
        return events

    def frames(events: list) -> list[Frame]:
        return [e for r, e in events if r == 1 and isinstance(e, Frame)]

    # Paced by the gate (tests/gates.py) at 10 ms an episode or more: the run trains throughout, and is stopped.
    for name, value in gate.pace(0.01).env.items():
        monkeypatch.setenv(name, value)
    spec = RunSpec(learner="neuroevolution", scenario=load_preset("dense"), episodes=10_000, seed=1, eval_every=0)
    executor = RayExecutor(address=ray_cluster, batch=5, grace_s=2.0)
    try:
        executor.submit(1, spec, None)
        # A Ray worker for the job's runtime environment starts first: seconds, more on a loaded machine.
        quiet = collect(120.0, until=CurveArrays)
        quiet += collect(4.0)  # training, unwatched
        assert not frames(quiet)
        executor.watch(1, True)
        watched = collect(5.0)
        got = frames(watched)
        assert 2 <= len(got) <= 7, len(got)
        for frame in got:
            tr = frame.trajectory
            assert tr.true_pose.shape == (frame.summary["steps"] + 1, 3) and tr.quality.shape[1] == 360
            assert frame.point.episode == frame.episode and frame.run_id == 1
        assert [f.episode for f in got] == sorted({f.episode for f in got})
        points = [p.episode for _, e in quiet + watched if isinstance(e, CurveArrays) for p in e.points]
        assert points == list(range(len(points)))  # one per episode, none skipped
        executor.watch(1, False)
        collect(1.5)  # a frame may have been on its way
        assert not frames(collect(3.0))
        executor.watch(99, True)  # a run this executor does not have: nothing happens
    finally:
        executor.shutdown(2.0)

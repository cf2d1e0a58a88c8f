"""The supervisor's bookkeeping on a real database (SQLite, PostgreSQL), event by event, without worker processes.

The live-server tests show the whole path works; these pin down each rule: a claim resumes from the latest
checkpoint and drops what came after it, a worker's exception fails its run, a death requeues it until the
retry limit, a stop is a cancel or a wait, events of runs that are gone change nothing, a restart requeues.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
from sqlalchemy import select, text, update

from learners.running.events import EpisodePoint
from server.db import curve_store, migrate
from server.db.engine import Database
from server.db.models import CheckpointRecord, EvaluationRecord, ExperimentRecord, NetworkRecord, RunRecord
from server.executor.events import (
    Checkpoint,
    ConvergedNetwork,
    CurvePoints,
    Done,
    EvaluationPoint,
    Exited,
    Failed,
    Started,
    Stopped,
)
from server.executor.recorder import CANCEL, SHUTDOWN, Recorder
from server.settings import Settings
from sim.presets import load_preset


@pytest.fixture
def db(db_url: str) -> Iterator[Database]:
    migrate.upgrade(db_url)
    database = Database(db_url)
    yield database
    database.dispose()


@pytest.fixture
def recorder(db: Database) -> Recorder:
    return Recorder(db, retry_limit=1)


def new_experiment(db: Database, runs: int = 1, episodes: int = 30) -> list[int]:
    from server.schemas.experiments import ExperimentCreate
    from server.services.experiments import create

    body = ExperimentCreate(name="unit", scenario={"preset": "no-obstacles"}, learners=[{"kind": "neuroevolution"}],
                            episodes=episodes, runs=runs)  # fmt: skip
    create(db, Settings(checkpoint_every=10), body)
    with db.read() as s:
        return list(s.scalars(select(RunRecord.id).order_by(RunRecord.id)))


def points(first: int, last: int, value: float = 1.0) -> CurvePoints:
    return CurvePoints(tuple(EpisodePoint(e, value + e, True, time_s=1.0, path_length_m=1.0, collision_time_s=0.0,
                                          noise_level=0.0) for e in range(first, last)), ())  # fmt: skip


def checkpoint_state(episode: int) -> dict:
    """A real checkpoint of new_experiment's learner (the recorder checks that it fits the run's learner)."""
    from learners.algorithms.registry import learner_params, make_learner
    from learners.running.training import learner_rng

    learner = make_learner("neuroevolution", learner_params("neuroevolution"), learner_rng(episode))
    return {"episode": episode, "learner": learner.state_dict()}


def run(db: Database, run_id: int) -> RunRecord:
    with db.read() as s:
        return s.get_one(RunRecord, run_id)


def test_a_claim_builds_the_run_spec_and_marks_the_run_running(db: Database, recorder: Recorder) -> None:
    (run_id,) = new_experiment(db)
    assert recorder.queued(5) == [run_id]
    a = recorder.claim(run_id)
    assert a is not None and a.checkpoint is None and a.start_episode == 0
    spec = a.spec
    assert spec.learner == "neuroevolution" and spec.episodes == 30 and spec.checkpoint_every == 10
    assert spec.scenario == load_preset("no-obstacles")
    r = run(db, run_id)
    assert (r.status, r.attempts) == ("running", 1)
    assert recorder.claim(run_id) is None  # not queued any more: nobody can start it twice
    assert recorder.queued(5) == []


def test_resuming_drops_what_came_after_the_checkpoint(db: Database, recorder: Recorder) -> None:
    (run_id,) = new_experiment(db)
    recorder.claim(run_id)
    state = checkpoint_state(10)
    recorder.apply([(run_id, Started(4242)), (run_id, points(0, 10)),
                    (run_id, EvaluationPoint(10, objective_mean=1.0, objective_std=0.0, reached_fraction=1.0)),
                    (run_id, Checkpoint(10, state)),
                    (run_id, points(10, 17)),
                    (run_id, EvaluationPoint(15, objective_mean=2.0, objective_std=0.0, reached_fraction=1.0))],
                   {})  # fmt: skip
    assert run(db, run_id).worker_pid == 4242 and run(db, run_id).episodes_done == 17
    recorder.apply([(run_id, Exited(finished=False, reason="killed by SIGKILL", exitcode=-9))], {})
    r = run(db, run_id)
    assert (r.status, r.deaths, r.worker_pid) == ("queued", 1, None) and "SIGKILL" in r.error

    a = recorder.claim(run_id)
    assert a is not None and a.start_episode == 10 and a.checkpoint == state  # exact ints (its generator's 128 bits)
    with db.read() as s:
        np.testing.assert_array_equal(curve_store.read_run(s, run_id), np.arange(10) + 1.0)
        assert s.scalars(select(EvaluationRecord.episode).where(EvaluationRecord.run_id == run_id)).all() == [10]
    assert run(db, run_id).episodes_done == 10 and run(db, run_id).attempts == 2


def test_done_stores_the_network_and_the_final_performance(db: Database, recorder: Recorder) -> None:
    (run_id,) = new_experiment(db)
    recorder.claim(run_id)
    network = ConvergedNetwork({"hidden": 2, "distance_scale_m": 4.0}, [0.5] * 9)
    recorder.apply([(run_id, points(0, 30, value=0.0)), (run_id, Done(30, network))], {})
    r = run(db, run_id)
    assert (r.status, r.episodes_done, r.error) == ("done", 30, None)
    assert r.final_performance == pytest.approx(np.mean([27, 28, 29]))  # the last 10% of episodes
    with db.read() as s:
        net = s.scalars(select(NetworkRecord)).one()
        assert net.run_id == run_id and net.params == [0.5] * 9 and net.provenance["seed"] == r.seed
        assert s.get_one(ExperimentRecord, r.experiment_id).status == "done"


def test_an_exception_in_the_worker_fails_the_run_with_its_traceback(db: Database, recorder: Recorder) -> None:
    run_ids = new_experiment(db, runs=2)
    for run_id in run_ids:
        recorder.claim(run_id)
    recorder.apply([(run_ids[0], Failed("Traceback ...\nZeroDivisionError: division by zero"))], {})
    assert run(db, run_ids[0]).status == "failed" and "ZeroDivisionError" in run(db, run_ids[0]).error
    with db.read() as s:
        assert s.get_one(ExperimentRecord, 1).status == "running"  # the other run still trains
    recorder.apply([(run_ids[1], points(0, 30)), (run_ids[1], Done(30, None))], {})
    with db.read() as s:
        assert s.get_one(ExperimentRecord, 1).status == "failed"


def test_deaths_beyond_the_retry_limit_fail_the_run(db: Database, recorder: Recorder) -> None:
    (run_id,) = new_experiment(db)
    for death in (1, 2):
        assert recorder.claim(run_id) is not None
        recorder.apply([(run_id, Exited(finished=False, reason="killed", exitcode=-9))], {})
        assert run(db, run_id).deaths == death
    r = run(db, run_id)
    assert r.status == "failed" and "2 times" in r.error and "retry limit 1" in r.error


def test_a_stop_is_a_cancel_or_a_wait_and_never_a_death(db: Database, recorder: Recorder) -> None:
    a, b = new_experiment(db, runs=2)
    recorder.claim(a)
    recorder.claim(b)
    recorder.apply([(a, Stopped()), (b, Exited(finished=False, reason="killed after its grace period", exitcode=-9))],
                   {a: CANCEL, b: SHUTDOWN})  # fmt: skip
    assert run(db, a).status == "cancelled" and run(db, b).status == "queued"
    assert run(db, a).deaths == run(db, b).deaths == 0


def test_events_of_deleted_or_cancelled_runs_change_nothing(db: Database, recorder: Recorder) -> None:
    (run_id,) = new_experiment(db)
    recorder.claim(run_id)
    with db.write.begin() as s:
        s.delete(s.get_one(ExperimentRecord, 1))
    recorder.apply([(run_id, points(0, 5)), (run_id, Checkpoint(5, {}))], {})
    with db.read() as s:
        assert s.scalars(select(CheckpointRecord)).all() == [] and curve_store.read_experiment(s, 1) == {}


def test_a_restart_requeues_running_runs_and_keeps_their_checkpoints(db: Database, recorder: Recorder) -> None:
    a, b = new_experiment(db, runs=2)
    recorder.claim(a)
    recorder.apply([(a, points(0, 10)), (a, Checkpoint(10, checkpoint_state(10)))], {})
    assert Recorder(db, retry_limit=1).recover() == 1
    assert run(db, a).status == "queued" and run(db, b).status == "queued"
    assert recorder.claim(a).start_episode == 10  # type: ignore[union-attr]


def test_a_run_done_with_episodes_missing_is_not_done_and_goes_on_from_before_them(
    db: Database, recorder: Recorder
) -> None:
    (run_id,) = new_experiment(db)
    recorder.claim(run_id)
    # Episodes 12-14 never arrived (events lost on the way), yet the run says it is done.
    recorder.apply([(run_id, points(0, 10)), (run_id, Checkpoint(10, checkpoint_state(10))),
                    (run_id, points(10, 12)), (run_id, points(15, 30)), (run_id, Done(30, None))], {})  # fmt: skip
    r = run(db, run_id)
    assert (r.status, r.deaths, r.final_performance) == ("queued", 1, None)
    assert r.incidents[-1]["episode"] == 12
    assert "3 of its episodes were not stored (the first: 12)" in r.incidents[-1]["what"]
    assert recorder.claim(run_id).start_episode == 10  # type: ignore[union-attr]  # its checkpoint is before them
    recorder.apply([(run_id, points(10, 30)), (run_id, Done(30, None))], {})
    assert run(db, run_id).status == "done"
    with db.read() as s:
        np.testing.assert_array_equal(curve_store.read_run(s, run_id), np.arange(30) + 1.0)


def test_missing_episodes_before_the_checkpoint_start_the_run_over(db: Database, recorder: Recorder) -> None:
    (run_id,) = new_experiment(db)
    recorder.claim(run_id)
    recorder.apply([(run_id, points(0, 4)), (run_id, points(5, 20)), (run_id, Checkpoint(20, checkpoint_state(20))),
                    (run_id, points(20, 30)), (run_id, Done(30, None))], {})  # fmt: skip
    assert run(db, run_id).status == "queued"
    assert recorder.claim(run_id).start_episode == 0  # type: ignore[union-attr]
    with db.read() as s:
        assert s.get(CheckpointRecord, run_id) is None


def test_a_run_that_keeps_ending_incomplete_fails_instead_of_looping(db: Database, recorder: Recorder) -> None:
    (run_id,) = new_experiment(db)
    for _ in range(2):  # retry limit 1: one restart, then it fails
        recorder.claim(run_id)
        recorder.apply([(run_id, points(0, 29)), (run_id, Done(30, None))], {})
    r = run(db, run_id)
    assert (r.status, r.deaths) == ("failed", 2) and "retry limit 1" in r.error and "episodes were not" in r.error


@pytest.mark.parametrize(
    "stored",
    [
        pytest.param("truncated", id="truncated"),
        pytest.param({"episode": 10, "learner": {"rng": {}, "weights": [0.0] * 21}}, id="another-learner"),
        pytest.param("shortened", id="population-cut-short"),
        pytest.param({"episode": 99, "learner": {}}, id="episode-beyond-the-run"),
    ],
)
def test_a_checkpoint_that_cannot_be_used_is_noted_and_the_run_starts_over_once(
    db: Database, recorder: Recorder, stored: object
) -> None:
    (run_id,) = new_experiment(db)
    recorder.claim(run_id)
    good = checkpoint_state(10)
    recorder.apply([(run_id, points(0, 10)), (run_id, Checkpoint(10, good))], {})
    recorder.apply([(run_id, Exited(finished=False, reason="killed by signal SIGKILL", exitcode=-9))], {})
    with db.write.begin() as s:
        if stored == "truncated" and db.dialect == "sqlite":
            s.execute(text("UPDATE checkpoints SET state = substr(state, 1, 200)"))
        elif stored == "truncated":  # PostgreSQL's json column takes no text that does not parse: a string, then
            s.execute(text("UPDATE checkpoints SET state = to_json(substr(state::text, 1, 200))"))
        else:
            if stored == "shortened":
                stored = {**good, "learner": {**good["learner"], "population": good["learner"]["population"][:3]}}
            s.execute(update(CheckpointRecord).values(state=stored))
    a = recorder.claim(run_id)
    assert a is not None and a.start_episode == 0 and a.checkpoint is None
    r = run(db, run_id)
    assert r.incidents[-1]["episode"] == 10 and "could not be used" in r.incidents[-1]["what"]
    assert "started over from 0" in r.incidents[-1]["what"] and r.episodes_done == 0
    with db.read() as s:
        assert s.get(CheckpointRecord, run_id) is None and curve_store.read_run(s, run_id).size == 0
    # Gone for good: the next claim has nothing to reject, and the run finishes as any other.
    recorder.apply([(run_id, Stopped()), (run_id, Exited(finished=True, reason="stopped"))], {run_id: SHUTDOWN})
    assert recorder.claim(run_id).checkpoint is None and len(run(db, run_id).incidents) == 2  # type: ignore[union-attr]


def test_a_run_whose_end_is_not_written_yet_does_not_count_as_running_for_the_fair_share(
    db: Database, recorder: Recorder
) -> None:
    a = new_experiment(db, runs=3)
    b = new_experiment(db, runs=2)[3:]
    for run_id in (a[0], a[1], b[0]):
        recorder.claim(run_id)
    assert recorder.queued(1) == [b[1]]  # a has two runs running, b one
    # a[0] has ended (its worker is free and given its next run) but its end is not written yet: one each, and a
    # was served least recently.
    assert recorder.queued(1, ending={a[0]}) == [a[2]]


def trained(episodes: int) -> list:
    """A real run's events as a service worker sends them (curve points as arrays, with their replays)."""
    from learners.running.training import RunSpec, execute
    from server.executor.outbox import as_arrays

    spec = RunSpec(learner="neuroevolution", scenario=load_preset("no-obstacles"), episodes=episodes, seed=3,
                   eval_every=5, eval_starts=1, checkpoint_every=10)  # fmt: skip
    events: list = []
    execute(spec, events.append, batch=4)
    return as_arrays([e for e in events if not isinstance(e, Done)])


def stored(db: Database, run_id: int, episodes: int) -> tuple:
    from server.db import replay_store

    with db.read() as s:
        curves = curve_store.read_run_metrics(s, run_id, ["objective", "time_s", "reached"])
        replays = [replay_store.read(s, run_id, e) for e in range(episodes)]
        evaluations = s.execute(
            select(EvaluationRecord.episode, EvaluationRecord.objective_mean)
            .where(EvaluationRecord.run_id == run_id)
            .order_by(EvaluationRecord.episode)
        ).all()
        checkpoint = s.get_one(CheckpointRecord, run_id)
        return (
            {k: v.tolist() for k, v in curves.items()},
            [(r.episode, list(r.network), r.rng) for r in replays],
            [tuple(e) for e in evaluations],
            (checkpoint.episode, checkpoint.state),
            s.get_one(RunRecord, run_id).episodes_done,
        )


def test_one_transaction_of_several_runs_stores_each_run_as_a_transaction_of_its_own_would(
    db: Database, recorder: Recorder
) -> None:
    events = trained(24)
    first, second, alone = new_experiment(db, runs=3, episodes=24)
    for run_id in (first, second, alone):
        recorder.claim(run_id)
    # Two runs' events interleaved in one transaction (as two workers' messages arrive)...
    recorder.apply([(r, e) for e in events for r in (first, second)], {})
    # ...store what one run's events alone do.
    recorder.apply([(alone, e) for e in events], {})
    kept = stored(db, first, 24)
    assert kept == stored(db, second, 24) == stored(db, alone, 24)
    assert kept[4] == 24 and len(kept[2]) == 5 and kept[3][0] == 20 and all(r[1] for r in kept[1])


def test_a_runs_progress_is_stored_before_its_end_and_nothing_after_it_in_the_same_transaction(
    db: Database, recorder: Recorder
) -> None:
    failing, finishing = new_experiment(db, runs=2, episodes=10)
    recorder.claim(failing)
    recorder.claim(finishing)
    network = ConvergedNetwork({"hidden": 2, "distance_scale_m": 4.0}, [0.5] * 9)
    recorder.apply([(failing, Started(11)), (finishing, points(0, 5)), (failing, points(0, 10)),
                    (finishing, points(5, 10)), (failing, Failed("boom")), (finishing, Done(10, network)),
                    (failing, points(10, 15))], {})  # fmt: skip
    f, d = run(db, failing), run(db, finishing)
    assert (f.status, f.worker_pid, f.error, f.episodes_done) == ("failed", None, "boom", 10)
    assert (d.status, d.episodes_done) == ("done", 10)  # Done found all its points stored
    assert d.final_performance == pytest.approx(10.0)  # the last 10% of episodes: episode 9's 1 + 9
    with db.read() as s:
        np.testing.assert_array_equal(curve_store.read_run(s, failing), np.arange(10) + 1.0)


def test_recording_searches_the_stored_tables_by_their_keys_and_scans_none(db: Database, recorder: Recorder) -> None:
    """The recorder writes every running run a few times a second: a statement that scans a whole table grows
    with everything the database holds (a reproduction's experiments), where a search stays a few lookups."""
    if db.dialect != "sqlite":
        pytest.skip("reads SQLite's query plans")
    from sqlalchemy import event

    events = trained(24)
    first, second = new_experiment(db, runs=2, episodes=24)
    for run_id in (first, second):
        recorder.claim(run_id)
    statements: list[tuple[str, object]] = []

    def seen(conn, cursor, statement, parameters, context, executemany) -> None:
        if statement.lstrip().upper().startswith(("SELECT", "DELETE", "UPDATE")):
            statements.append((statement, parameters[0] if executemany else parameters))

    event.listen(db.writer, "before_cursor_execute", seen)
    try:
        recorder.apply([(r, e) for e in events for r in (first, second)], {})
    finally:
        event.remove(db.writer, "before_cursor_execute", seen)
    assert any("curve_blocks" in st for st, _ in statements) and any("evaluation_points" in st for st, _ in statements)
    with db.writer.connect() as conn:
        raw = conn.connection.driver_connection
        for statement, parameters in statements:
            plan = [row[3] for row in raw.execute("EXPLAIN QUERY PLAN " + statement, parameters)]
            assert not [step for step in plan if step.startswith("SCAN")], (statement, plan)

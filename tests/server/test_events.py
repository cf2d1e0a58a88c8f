"""A run's events cross pipes and Ray pickled (server/executor/events.py): every one comes back equal, typed."""

from __future__ import annotations

import pickle

from learners.running.events import Checkpoint, CurvePoints, Done, TrainingEvent
from learners.running.training import RunSpec, execute
from server.executor.events import Exited, Failed, Frame, Started, Stopped
from sim.presets import load_preset


class RecordAll:
    def __init__(self) -> None:
        self.frames: list[Frame] = []

    def wants_episode(self) -> bool:
        return True

    def episode(self, point, result) -> None:
        self.frames.append(Frame.of(7, point, result))


def test_every_event_survives_pickling_equal_and_typed() -> None:
    spec = RunSpec(learner="policy-gradient", scenario=load_preset("dense-noise"), episodes=12, seed=2, eval_every=5,
                   checkpoint_every=5)  # fmt: skip
    events: list[TrainingEvent] = []
    watcher = RecordAll()
    execute(spec, events.append, batch=4, watcher=watcher)
    assert {type(e) for e in events} >= {CurvePoints, Checkpoint, Done} and len(watcher.frames) == 12
    others = [
        Started(12, "10.0.0.2"),
        Stopped(),
        Failed("Traceback ..."),
        Exited(False, "killed by signal SIGKILL", -9),
    ]
    for event in [*events, *others]:
        again = pickle.loads(pickle.dumps(event, protocol=pickle.HIGHEST_PROTOCOL))
        assert type(again) is type(event) and again == event
    frame = pickle.loads(pickle.dumps(watcher.frames[3]))
    assert frame.point == watcher.frames[3].point and frame.summary == watcher.frames[3].summary
    assert (frame.trajectory.true_pose == watcher.frames[3].trajectory.true_pose).all()

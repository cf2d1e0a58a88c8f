"""What every learner of the registry must do, whatever it learns: a new learner cannot escape these.

Each test runs for every kind in learners.algorithms.registry.LEARNERS: resuming from a checkpoint (through JSON, as the
service stores it) is exactly not stopping, also when a run is asked to stop mid-way; a greedy evaluation never
changes the training; any trained episode replays step for step from what training kept of it; and a learner
keeps a network per episode exactly when it says it uses one.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from learners.algorithms.registry import LEARNERS, learner_class
from learners.running.events import Checkpoint, CurvePoints, TrainingEvent
from learners.running.training import Run, RunSpec, execute
from sim.presets import load_preset

KINDS = list(LEARNERS)


@pytest.mark.parametrize("kind", KINDS)
def test_resume_from_a_checkpoint_equals_not_stopping(kind):
    spec = RunSpec(learner=kind, scenario=load_preset("dense"), episodes=40, seed=11, eval_every=10)
    straight = Run(spec)
    whole = [straight.step() for _ in range(40)]
    first = Run(spec)
    part = [first.step() for _ in range(17)]
    # a checkpoint goes through JSON on its way to the database: round-trip it the same way
    state = json.loads(json.dumps(first.checkpoint()))
    resumed = Run(spec, checkpoint=state)
    part += [resumed.step() for _ in range(23)]
    assert part == whole
    a, b = straight.learner.best_network(), resumed.learner.best_network()
    if a is not None:
        np.testing.assert_array_equal(a[1], b[1])


@pytest.mark.parametrize("kind", KINDS)
def test_a_run_asked_to_stop_checkpoints_where_it_stopped_and_resumes_from_there(kind):
    spec = RunSpec(learner=kind, scenario=load_preset("dense"), episodes=30, seed=5, eval_every=0,
                   checkpoint_every=10)  # fmt: skip
    whole: list[TrainingEvent] = []
    assert execute(spec, whole.append)
    events: list[TrainingEvent] = []
    asked = iter(range(1000))  # should_stop is asked before each episode: stop before the 15th
    assert not execute(spec, events.append, should_stop=lambda: next(asked) == 14)
    last = events[-1]
    assert isinstance(last, Checkpoint) and last.episode == 14
    rest: list[TrainingEvent] = []
    assert execute(spec, rest.append, checkpoint=json.loads(json.dumps(last.state)))

    def curve(evs: list[TrainingEvent]) -> list:
        return [p for e in evs if isinstance(e, CurvePoints) for p in e.points]

    assert curve(events) + curve(rest) == curve(whole)
    assert rest[-1] == whole[-1]  # the same converged network


@pytest.mark.parametrize("kind", KINDS)
def test_evaluation_does_not_disturb_training(kind):
    spec = RunSpec(learner=kind, scenario=load_preset("no-obstacles"), episodes=6, seed=3)
    plain, evaluated = Run(spec), Run(spec)
    a = [plain.step() for _ in range(6)]
    b = []
    for _ in range(6):
        b.append(evaluated.step())
        evaluated.evaluate()
    assert a == b


@pytest.mark.parametrize("kind", KINDS)
def test_a_replayed_episode_is_the_trained_one_step_for_step(kind: str, recorded_run) -> None:
    spec, results, replays = recorded_run(kind)
    for k in (0, 4, 9):
        again = Run(spec).replay_episode(replays[k])
        was = results[k]
        assert again.objective == was.objective
        for name in ("true_pose", "estimated_pose", "sonar", "quality", "path", "speed", "recovering", "contact"):
            assert np.array_equal(getattr(again.trajectory, name), getattr(was.trajectory, name), equal_nan=True), name
    # What drove each episode is kept as a network exactly for the learners that say they use one.
    uses_network = learner_class(kind).uses_network
    assert all((r.network is not None) == uses_network for r in replays.values())
    assert (Run(spec).learner.best_network() is not None) == uses_network

"""Any trained episode can be driven again exactly from what training kept of it (learners.running.training)."""

from __future__ import annotations

from dataclasses import asdict

import pytest

from learners.running.events import CurvePoints, EpisodePoint, TrainingEvent
from learners.running.training import Run, RunSpec, execute
from sim.episode import EpisodeResult
from sim.presets import load_preset

KINDS = ("neuroevolution", "policy-gradient", "random", "rule-based")


@pytest.mark.parametrize("kind", KINDS)
def test_what_each_kind_keeps_of_an_episode(kind: str, recorded_run) -> None:
    _, _, replays = recorded_run(kind)
    # A network learner keeps its 4H+1 numbers per episode; a policy that draws keeps its generator's state.
    network = kind in ("neuroevolution", "policy-gradient")
    assert all((r.network is not None) == network for r in replays.values())
    assert all(len(r.network) == 41 for r in replays.values() if r.network is not None)
    assert all((r.rng is not None) == (kind in ("policy-gradient", "random")) for r in replays.values())


def test_one_fresh_run_replays_episodes_in_any_order(recorded_run) -> None:
    spec, results, replays = recorded_run("policy-gradient")
    run = Run(spec)
    for k in (7, 2, 7, 0):
        assert run.replay_episode(replays[k]).objective == results[k].objective


def test_execute_sends_each_points_replay_and_hands_recorded_episodes_to_a_watcher() -> None:
    spec = RunSpec(learner="neuroevolution", scenario=load_preset("dense"), episodes=9, seed=2, eval_every=0)

    class EveryThird:
        def __init__(self) -> None:
            self.asked = 0
            self.got: list[tuple[EpisodePoint, EpisodeResult]] = []

        def wants_episode(self) -> bool:
            self.asked += 1
            return self.asked % 3 == 1

        def episode(self, point: EpisodePoint, result: EpisodeResult) -> None:
            self.got.append((point, result))

    events: list[TrainingEvent] = []
    watcher = EveryThird()
    assert execute(spec, events.append, batch=4, watcher=watcher)
    curve = [e for e in events if isinstance(e, CurvePoints)]
    points = [p for e in curve for p in e.points]
    replays = [r for e in curve for r in e.replays]
    assert [p.episode for p in points] == [r.episode for r in replays] == list(range(9))
    assert watcher.asked == 9 and [p.episode for p, _ in watcher.got] == [0, 3, 6]
    for point, result in watcher.got:
        assert result.trajectory is not None and result.trajectory.path.shape[0] == result.steps
        assert asdict(point)["objective"] == points[point.episode].objective
    # Watching changes nothing: the same run unwatched sends the same points.
    quiet: list[TrainingEvent] = []
    execute(spec, quiet.append, batch=4)
    assert [p for e in quiet if isinstance(e, CurvePoints) for p in e.points] == points

"""Staged runs (learners/running/stages.py): the world changes at a boundary, the learner carries on, a resume at any
episode (the boundary itself included) continues exactly, and every episode replays in its own stage's world."""

from __future__ import annotations

import numpy as np
import pytest

from learners.running.stages import RunStage
from learners.running.training import Run, RunSpec
from sim.presets import load_preset

SOURCE = load_preset("density", obstacles=3)
TARGET = load_preset("dense", {"platform": "pioneer-3dx"})  # another body, and 16 sonars instead of 8


def spec(kind: str = "neuroevolution", fitness: str = "re-evaluate", **params) -> RunSpec:
    stages = [RunStage(episodes=12, scenario=SOURCE), RunStage(episodes=10, scenario=TARGET, fitness=fitness)]
    return RunSpec(learner=kind, learner_params={"population": 4, **params} if kind == "neuroevolution" else params,
                   scenario=SOURCE, episodes=22, seed=5, eval_every=0, stages=stages)  # fmt: skip


def test_a_stage_changes_the_world_and_its_sonar_ring_and_episodes_are_numbered_across_stages() -> None:
    s = spec()
    run = Run(s)
    assert len(run.sim_for(11).platform.sonar.sonars) == 8 and run.sim_for(11).platform.name == "compact"
    assert len(run.sim_for(12).platform.sonar.sonars) == 16 and run.sim_for(12).platform.name == "pioneer-3dx"
    points = [run.step() for _ in range(22)]
    assert [p.episode for p in points] == list(range(22))
    assert (s.stage_of(11), s.stage_of(12), s.stage_firsts()) == (0, 1, [0, 12])
    assert run.done


@pytest.mark.parametrize("kind", ["neuroevolution", "policy-gradient"])
@pytest.mark.parametrize("fitness", ["keep", "reset", "re-evaluate"])
@pytest.mark.parametrize("resume_at", [12, 15])  # at the boundary (before entering stage 2), and inside stage 2
def test_a_resumed_staged_run_continues_exactly_as_an_unbroken_one(kind: str, fitness: str, resume_at: int) -> None:
    s = spec(kind, fitness)
    unbroken = Run(s)
    expected = [unbroken.step().objective for _ in range(22)]
    first = Run(s)
    for _ in range(resume_at):
        first.step()
    resumed = Run(s, first.checkpoint())
    assert expected[resume_at:] == [resumed.step().objective for _ in range(22 - resume_at)]
    assert unbroken.learner.state_dict() == resumed.learner.state_dict()


def test_fitness_on_transfer_keep_reset_and_re_evaluate_differ_as_documented() -> None:
    after_first = {}
    for fitness in ("keep", "reset", "re-evaluate"):
        run = Run(spec(fitness=fitness))
        for _ in range(12):
            run.step()
        before = run.learner.fitness.copy()
        run.step()  # the first episode of stage 2: the boundary, then one mutant replaces the worst network
        after_first[fitness] = (before, run.learner.fitness.copy(), run.learner.evaluated.copy())
    before, after, _ = after_first["keep"]
    assert np.sum(before != after) <= 2  # the replaced network and the parent credited, nothing else
    _, after, evaluated = after_first["reset"]
    assert evaluated.sum() == 1 and np.sum(after == -np.inf) == 3  # only the new mutant has a fitness
    before, after, evaluated = after_first["re-evaluate"]
    assert evaluated.all() and np.sum(before != after) == 4  # every network measured again, in the dense world


def test_the_policy_gradient_carries_its_weights_across() -> None:
    run = Run(spec("policy-gradient"))
    for _ in range(12):
        run.step()
    weights = run.learner.weights.copy()
    run.step()
    assert run.last_replay.episode == 12 and run.last_replay.network == weights.tolist()


def test_an_episode_of_either_stage_replays_exactly_in_its_own_world() -> None:
    s = spec()
    run = Run(s)
    points, replays = [], []
    for _ in range(22):
        points.append(run.step())
        replays.append(run.last_replay)
    for k in (3, 12, 20):
        again = Run(s).replay_episode(replays[k], record=False)
        assert again.objective == points[k].objective


def test_stages_must_agree_with_the_spec() -> None:
    with pytest.raises(ValueError, match="episodes"):
        RunSpec(learner="random", scenario=SOURCE, episodes=5, seed=0,
                stages=[RunStage(episodes=3, scenario=SOURCE), RunStage(episodes=3, scenario=TARGET)])  # fmt: skip
    with pytest.raises(ValueError, match="first stage"):
        RunSpec(learner="random", scenario=TARGET, episodes=6, seed=0,
                stages=[RunStage(episodes=3, scenario=SOURCE), RunStage(episodes=3, scenario=TARGET)])  # fmt: skip

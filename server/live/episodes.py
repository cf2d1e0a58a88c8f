"""Recorded episodes: what the viewer plays and the exports hold, and how a stored episode is driven again.

A `Recording` is one episode step by step (sim.trajectory.Trajectory) with what it was: which experiment,
learner, run and episode drove it, in which world, and how it ended. It comes from a watched run's worker
(a frame, live), from a stored episode (replayed exactly: the same network, start and noise), or from a
stored network driven on any preset and platform (the paper's transfer test, made visible).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pydantic import ValidationError
from sqlalchemy import select
from sqlalchemy.orm import Session

from learners.algorithms.mlp import MLPArchitecture, MLPPolicy
from learners.running.events import EpisodeReplay
from learners.running.training import Run, RunSpec, episode_rng
from server.db import replay_store
from server.db.models import ExperimentRecord, NetworkRecord, RunRecord
from server.errors import InvalidInput, NotFound
from server.executor.events import Frame
from server.executor.specs import run_spec
from server.live.targets import Target
from sim.episode import EpisodeResult, Simulator
from sim.objective import at_goal, episode_objective
from sim.platform import Platform
from sim.presets import load_preset
from sim.scenario import Scenario
from sim.trajectory import Trajectory

FORMAT = "evonav-episode/1"


@dataclass(frozen=True)
class Caption:
    """Who drove an episode: shown in the viewer's panel and kept in the exports."""

    source: str  # "live" (a watched run's worker), "episode" (a stored episode replayed), "network"
    experiment_id: int | None = None
    experiment: str | None = None
    learner: str | None = None
    kind: str | None = None
    run_id: int | None = None
    run_index: int | None = None
    episode: int | None = None
    network_id: int | None = None
    stage: str | None = None  # a staged run's: "2 of 2 (dense)"

    def lines(self) -> list[str]:
        out = []
        if self.experiment_id is not None:
            out.append(f"**Experiment** {self.experiment_id}: {self.experiment}")
        if self.learner is not None:
            out.append(f"**Learner** {self.learner} ({self.kind})")
        if self.run_id is not None:
            out.append(f"**Run** {self.run_index} (id {self.run_id})")
        if self.network_id is not None:
            out.append(f"**Network** {self.network_id}")
        if self.episode is not None:
            out.append(f"**Episode** {self.episode}")
        if self.stage is not None:
            out.append(f"**Stage** {self.stage}")
        return out


@dataclass(frozen=True)
class Recording:
    caption: Caption
    scenario: Scenario
    platform: Platform
    summary: dict[str, Any]
    trajectory: Trajectory
    replay: dict[str, Any] | None = None  # what drives it again: seed, noise level, network, generator state
    serial: int = field(default=0, compare=False)  # newer recordings of one source have larger serials

    @property
    def steps(self) -> int:
        return int(self.trajectory.path.shape[0])

    def as_json(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "caption": {k: v for k, v in self.caption.__dict__.items() if v is not None},
            "scenario": self.scenario.model_dump(mode="json"),
            "platform": self.platform.name,
            "result": self.summary,
            "replay": self.replay,
            "trajectory": self.trajectory.to_dict(),
        }


@dataclass(frozen=True)
class RunContext:
    experiment: ExperimentRecord
    run: RunRecord
    spec: RunSpec

    def caption(self, source: str, episode: int | None) -> Caption:
        exp, run = self.experiment, self.run
        stage = None if episode is None else stage_caption(exp, self.spec.stage_of(episode))
        return Caption(source, exp.id, exp.name, run.learner, run.kind, run.id, run.run_index, episode, stage=stage)


def stage_caption(exp: ExperimentRecord, index: int) -> str | None:
    """A staged experiment's stage as the viewer names it: "2 of 2 (dense, from episode 500)"."""
    if exp.stages is None:
        return None
    st = exp.stages[index]
    preset = st["scenario_request"].get("preset", "")
    return f"{index + 1} of {len(exp.stages)} ({preset}, from episode {st['first_episode']})"


def run_context(s: Session, run_id: int) -> RunContext:
    run = s.get(RunRecord, run_id)
    if run is None:
        raise NotFound(f"no run {run_id}")
    exp = run.experiment
    spec = run_spec(exp, run)
    return RunContext(exp, run, spec)


def stored_replay(s: Session, run_id: int, episode: int) -> EpisodeReplay:
    replay = replay_store.read(s, run_id, episode)
    if replay is None:
        last = replay_store.last_episode(s, run_id)
        have = "none yet" if last is None else f"episodes up to {last}"
        raise NotFound(f"run {run_id} has no stored episode {episode} ({have})")
    return replay


def last_stored_episode(s: Session, run_id: int) -> int | None:
    return replay_store.last_episode(s, run_id)


def replay_episode(ctx: RunContext, replay: EpisodeReplay, serial: int = 0) -> Recording:
    """Drive a stored episode again, exactly as it was trained (a second or so of CPU at most)."""
    run = Run(ctx.spec)
    result = run.replay_episode(replay)
    details = {
        "seed": ctx.spec.seed,
        "noise_level": result.noise_level,
        "network": replay.network,
        "rng": replay.rng,
    }
    scenario, sim = ctx.spec.scenario_at(replay.episode), run.sim_for(replay.episode)  # its stage's world
    return _recording(ctx.caption("episode", replay.episode), scenario, sim, result, details, serial)


def from_frame(ctx: RunContext, frame: Frame, serial: int) -> Recording:
    """A watched run's recorded episode, as its worker sent it."""
    scenario = ctx.spec.scenario_at(frame.episode)
    return Recording(
        ctx.caption("live", frame.episode),
        scenario,
        scenario.robot(),
        frame.summary,
        frame.trajectory,
        {"seed": ctx.spec.seed, "noise_level": frame.summary["noise_level"]},
        serial,
    )


def network_scenario(s: Session, record: NetworkRecord, target: Target) -> Scenario:
    """The world a network is replayed in: a preset, or by default the one it was trained in."""
    overrides = {"platform": target.platform} if target.platform else None
    try:
        if target.preset is not None:
            return load_preset(target.preset, overrides, **dict(target.parameters))
        exp = s.get(ExperimentRecord, record.experiment_id)
        if exp is None:
            raise NotFound(f"network {record.id}'s experiment is gone; name a preset to replay it in")
        return Scenario.model_validate({**exp.scenario, **(overrides or {})})
    except ValidationError as e:
        raise InvalidInput.from_pydantic(e, ("path", "scenario")) from None
    except ValueError as e:
        raise InvalidInput.at(("path", "scenario"), str(e)) from None


def replay_network(s: Session, target: Target, serial: int = 0) -> Recording:
    record = s.get(NetworkRecord, target.network_id)
    if record is None:
        raise NotFound(f"no network {target.network_id}")
    scenario = network_scenario(s, record, target)
    policy = MLPPolicy(MLPArchitecture(**record.architecture), np.asarray(record.params, dtype=np.float64))
    sim = Simulator(scenario)
    level = scenario.noise.level_at(0)
    result = sim.run_episode(policy, episode_rng(target.seed, 0), noise_level=level, record=True)
    exp = s.get(ExperimentRecord, record.experiment_id)
    run_index = s.scalar(select(RunRecord.run_index).where(RunRecord.id == record.run_id))
    caption = Caption(
        "network",
        record.experiment_id,
        exp.name if exp else None,
        record.learner,
        record.kind,
        record.run_id,
        run_index,
        None,
        record.id,
    )
    details = {"seed": target.seed, "noise_level": level, "network": list(record.params), "rng": None}
    return _recording(caption, scenario, sim, result, details, serial)


def _recording(
    caption: Caption, scenario: Scenario, sim: Simulator, result: EpisodeResult, details: dict, serial: int
) -> Recording:
    assert result.trajectory is not None
    return Recording(caption, scenario, sim.platform, result.summary(), result.trajectory, details, serial)


def objective_so_far(rec: Recording, j: int) -> dict[str, float]:
    """Time, path length, collision time and the objective as if the episode ended at pose j (0..T)."""
    tr = rec.trajectory
    dt = tr.dt
    xy = tr.true_pose[: j + 1, :2]
    length = float(np.hypot(*np.diff(xy, axis=0).T).sum()) if j > 0 else 0.0
    collided = float((tr.recovering[:j] | tr.contact[:j]).sum()) * dt
    sc = rec.scenario
    destination = (sc.destination.x, sc.destination.y)
    x, y = float(tr.true_pose[j, 0]), float(tr.true_pose[j, 1])
    terms = episode_objective(
        sc.objective,
        start=(float(tr.true_pose[0, 0]), float(tr.true_pose[0, 1])),
        end=(x, y),
        destination=destination,
        goal_radius_m=sc.goal_radius_m,
        reached=at_goal(x, y, destination, sc.goal_radius_m),
        path_length_m=length,
        time_s=j * dt,
        collision_time_s=collided,
        max_speed_mps=rec.platform.max_speed_mps,
    )
    speed = 0.0 if j == 0 else float(np.hypot(*(tr.true_pose[j, :2] - tr.true_pose[j - 1, :2]))) / dt
    return {
        "time_s": j * dt,
        "speed_mps": speed,
        "path_length_m": length,
        "collision_time_s": collided,
        "objective": terms.objective,
    }

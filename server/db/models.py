"""The stored state of the service: studies, experiments, their runs, and what the runs produced.

A study is a sweep: a base experiment and axes (a dotted path into the experiment's body and a list of values);
each of its points is one experiment, stored like any other, with `study_id` and `study_point` saying where it
belongs. Deleting a study deletes its experiments.

An experiment is a set of runs (learners x run indices); a run is one learner, one seed, N episodes. Runs
produce curve points (one per episode), greedy evaluation points, checkpoints (only the latest is kept: it is
what a restart resumes from) and, at the end, a network and its final metrics. Everything a run produced goes
with it (ON DELETE CASCADE), and deleting an experiment deletes its runs.

Curve points are stored in blocks of `CURVE_BLOCK` consecutive episodes, one float64 array per metric: a
point's (run, episode) fixes its block and its slot in the block, so a point can only ever exist once (a point
sent again overwrites its slot), and reading a 2000-episode curve is 2 rows, not 2000. See
server/db/curve_store.py. What drove each episode (its replay) is kept the same way, in blocks of `REPLAY_BLOCK`
(server/db/replay_store.py).
"""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import (
    JSON,
    BigInteger,
    CheckConstraint,
    Float,
    ForeignKey,
    Index,
    Integer,
    LargeBinary,
    String,
    Text,
)
from sqlalchemy.orm import Mapped, mapped_column, relationship

from server.db.base import Base, utcnow
from server.status import Status

CURVE_BLOCK = 1024  # episodes per stored curve block; part of the stored format (changing it needs a migration)
CURVE_METRICS = ("objective", "reached", "time_s", "path_length_m", "collision_time_s", "noise_level", "spl")
REPLAY_BLOCK = 256  # episodes per stored replay block; part of the stored format (changing it needs a migration)

# Row ids: INTEGER on SQLite (its rowid, which AUTOINCREMENT needs), BIGINT on PostgreSQL, so that every id the API
# accepts (up to 2**62) can be looked up there (PostgreSQL binds a parameter as its column's type: an INTEGER
# column would make a large id in a URL an out-of-range error instead of a 404).
ID = Integer().with_variant(BigInteger(), "postgresql")

_STATUS_CHECK = "status IN ({})".format(", ".join(f"'{s.value}'" for s in Status))


class StudyRecord(Base):
    __tablename__ = "studies"
    __table_args__ = (
        CheckConstraint(_STATUS_CHECK, name="status"),
        Index("ix_studies_status_id", "status", "id"),
        {"sqlite_autoincrement": True},
    )

    id: Mapped[int] = mapped_column(ID, primary_key=True)
    name: Mapped[str] = mapped_column(String(200))
    status: Mapped[str] = mapped_column(String(16), default=Status.queued)
    cancel_requested: Mapped[bool] = mapped_column(default=False)
    base: Mapped[dict[str, Any]] = mapped_column(JSON, doc="the base experiment as posted (POST /api/experiments)")
    axes: Mapped[list[dict[str, Any]]] = mapped_column(JSON, doc="[{path, values}]; the points are their product")
    points: Mapped[int] = mapped_column(doc="the number of points (experiments) of the study")
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    updated_at: Mapped[datetime] = mapped_column(default=utcnow)
    finished_at: Mapped[datetime | None]

    experiments: Mapped[list[ExperimentRecord]] = relationship(
        back_populates="study",
        cascade="all, delete-orphan",
        passive_deletes=True,
        order_by="ExperimentRecord.study_point",
    )


class ExperimentRecord(Base):
    __tablename__ = "experiments"
    __table_args__ = (
        CheckConstraint(_STATUS_CHECK, name="status"),
        Index("ix_experiments_status_id", "status", "id"),
        {"sqlite_autoincrement": True},  # ids are never reused: a deleted experiment's URL stays dead
    )

    id: Mapped[int] = mapped_column(ID, primary_key=True)
    name: Mapped[str] = mapped_column(String(200))
    status: Mapped[str] = mapped_column(String(16), default=Status.queued)
    cancel_requested: Mapped[bool] = mapped_column(default=False)
    scenario_request: Mapped[dict[str, Any]] = mapped_column(JSON, doc="the scenario as posted: preset + changes")
    scenario: Mapped[dict[str, Any]] = mapped_column(JSON, doc="the full scenario the runs use")
    learners: Mapped[list[dict[str, Any]]] = mapped_column(JSON, doc="[{label, kind, params (all fields)}]")
    episodes: Mapped[int]
    runs_per_learner: Mapped[int]
    seed: Mapped[int] = mapped_column(BigInteger)
    eval_every: Mapped[int]
    eval_starts: Mapped[int]
    checkpoint_every: Mapped[int]
    stages: Mapped[list[dict[str, Any]] | None] = mapped_column(
        JSON,
        doc="a staged experiment's stages, [{episodes, first_episode, fitness, scenario_request, scenario}]; "
        "NULL: one scenario. `scenario` and `scenario_request` are then the last stage's, `episodes` their sum",
    )
    start: Mapped[dict[str, Any] | None] = mapped_column(
        JSON, doc="the stored networks the first stage starts from, as posted: {network} or {experiment}"
    )
    study_id: Mapped[int | None] = mapped_column(
        ID, ForeignKey("studies.id", ondelete="CASCADE"), index=True, doc="the study this experiment is a point of"
    )
    study_point: Mapped[int | None] = mapped_column(doc="its point's index in the study (the axes' product order)")
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    updated_at: Mapped[datetime] = mapped_column(default=utcnow)
    finished_at: Mapped[datetime | None]

    study: Mapped[StudyRecord | None] = relationship(back_populates="experiments")
    runs: Mapped[list[RunRecord]] = relationship(
        back_populates="experiment", cascade="all, delete-orphan", passive_deletes=True, order_by="RunRecord.id"
    )


class RunRecord(Base):
    __tablename__ = "runs"
    __table_args__ = (
        CheckConstraint(_STATUS_CHECK, name="status"),
        Index("ix_runs_status_id", "status", "id"),
        {"sqlite_autoincrement": True},  # never reused, so a stale event can never land on a newer run
    )

    id: Mapped[int] = mapped_column(ID, primary_key=True)
    experiment_id: Mapped[int] = mapped_column(ID, ForeignKey("experiments.id", ondelete="CASCADE"), index=True)
    run_index: Mapped[int] = mapped_column(doc="run number r within its learner; run r of every learner shares a seed")
    learner: Mapped[str] = mapped_column(String(40), doc="the learner's label in its experiment")
    kind: Mapped[str] = mapped_column(String(40))
    seed: Mapped[int] = mapped_column(BigInteger)
    episodes: Mapped[int]
    status: Mapped[str] = mapped_column(String(16), default=Status.queued)
    attempts: Mapped[int] = mapped_column(default=0, doc="worker processes started for this run")
    deaths: Mapped[int] = mapped_column(default=0, doc="workers that died without finishing")
    episodes_done: Mapped[int] = mapped_column(default=0)
    resumed_from: Mapped[int] = mapped_column(default=0, doc="the episode the current attempt started at")
    worker_pid: Mapped[int | None]
    final_performance: Mapped[float | None] = mapped_column(Float)
    final_metrics: Mapped[dict[str, Any] | None] = mapped_column(
        JSON,
        doc="the run's final value of each per-episode metric and of the greedy evaluation "
        "(learners/analysis/finals.py)",
    )
    error: Mapped[str | None] = mapped_column(Text)
    initial_network: Mapped[dict[str, Any] | None] = mapped_column(
        JSON, doc="the network document this run starts from (copied at creation: the source may be deleted)"
    )
    incidents: Mapped[list[dict[str, Any]] | None] = mapped_column(
        JSON, doc="what happened to the run on the way, oldest first: [{at, episode, what}] (executor/recorder.py)"
    )
    started_at: Mapped[datetime | None] = mapped_column(doc="when the current attempt started")
    finished_at: Mapped[datetime | None]

    experiment: Mapped[ExperimentRecord] = relationship(back_populates="runs")


class CurveBlock(Base):
    """Episodes [block * CURVE_BLOCK, block * CURVE_BLOCK + count) of one run; NaN objective = no point."""

    __tablename__ = "curve_blocks"

    run_id: Mapped[int] = mapped_column(ID, ForeignKey("runs.id", ondelete="CASCADE"), primary_key=True)
    block: Mapped[int] = mapped_column(primary_key=True)
    count: Mapped[int] = mapped_column(doc="slots stored (the last filled slot + 1)")
    # The objective first: SQLite reads a row's columns in order, so the curves query never touches the rest.
    objective: Mapped[bytes] = mapped_column(LargeBinary)
    reached: Mapped[bytes] = mapped_column(LargeBinary)
    time_s: Mapped[bytes] = mapped_column(LargeBinary)
    path_length_m: Mapped[bytes] = mapped_column(LargeBinary)
    collision_time_s: Mapped[bytes] = mapped_column(LargeBinary)
    noise_level: Mapped[bytes] = mapped_column(LargeBinary)
    spl: Mapped[bytes | None] = mapped_column(LargeBinary, doc="NULL in blocks stored before SPL was recorded")


class EvaluationRecord(Base):
    """The run's best policy so far, driven greedily from the fixed evaluation starts after `episode` episodes."""

    __tablename__ = "evaluation_points"

    run_id: Mapped[int] = mapped_column(ID, ForeignKey("runs.id", ondelete="CASCADE"), primary_key=True)
    episode: Mapped[int] = mapped_column(primary_key=True)
    objective_mean: Mapped[float] = mapped_column(Float)
    objective_std: Mapped[float] = mapped_column(Float)
    reached_fraction: Mapped[float] = mapped_column(Float)


class CheckpointRecord(Base):
    """The latest checkpoint of a run: the learner's full state after `episode` episodes."""

    __tablename__ = "checkpoints"

    run_id: Mapped[int] = mapped_column(ID, ForeignKey("runs.id", ondelete="CASCADE"), primary_key=True)
    episode: Mapped[int]
    state: Mapped[dict[str, Any]] = mapped_column(JSON)
    created_at: Mapped[datetime] = mapped_column(default=utcnow)


class NetworkRecord(Base):
    """The converged network of a run (learners with a network only)."""

    __tablename__ = "networks"
    __table_args__ = ({"sqlite_autoincrement": True},)

    id: Mapped[int] = mapped_column(ID, primary_key=True)
    run_id: Mapped[int] = mapped_column(ID, ForeignKey("runs.id", ondelete="CASCADE"), unique=True)
    experiment_id: Mapped[int] = mapped_column(ID, ForeignKey("experiments.id", ondelete="CASCADE"), index=True)
    learner: Mapped[str] = mapped_column(String(40))
    kind: Mapped[str] = mapped_column(String(40))
    architecture: Mapped[dict[str, Any]] = mapped_column(JSON, doc="learners.algorithms.mlp.MLPArchitecture fields")
    params: Mapped[list[float]] = mapped_column(JSON, doc="the flat parameter vector of learners.algorithms.mlp")
    provenance: Mapped[dict[str, Any]] = mapped_column(JSON)
    created_at: Mapped[datetime] = mapped_column(default=utcnow)


class ReplayBlock(Base):
    """What drove episodes [block * REPLAY_BLOCK, block * REPLAY_BLOCK + count) of one run, beyond its spec and seed.

    Per episode (learners.running.events.EpisodeReplay): the network that drove it and, when the policy drew from the
    learner's generator while driving, the generator's state at the episode's start. With the run's seed (start
    and noise: episode_rng(seed, episode)) that is enough to drive the episode again exactly. The format is
    server/db/replay_store.py's.
    """

    __tablename__ = "replay_blocks"

    run_id: Mapped[int] = mapped_column(ID, ForeignKey("runs.id", ondelete="CASCADE"), primary_key=True)
    block: Mapped[int] = mapped_column(primary_key=True)
    count: Mapped[int] = mapped_column(doc="slots stored (the last filled slot + 1)")
    flags: Mapped[bytes] = mapped_column(LargeBinary, doc="a byte per slot: stored, has a network, has a generator")
    network_size: Mapped[int | None] = mapped_column(doc="parameters per network; NULL: no slot has one")
    networks: Mapped[bytes | None] = mapped_column(
        LargeBinary, doc="count x network_size little-endian float64 (learners.algorithms.mlp's flat parameters)"
    )
    rngs: Mapped[bytes | None] = mapped_column(
        LargeBinary, doc="count x 40 bytes: a PCG64 state each (replay_store.RNG_DTYPE); NULL: no slot has one"
    )

"""Staged experiments on the service's side: each stage's world checked and resolved as one experiment's scenario
is, and the stored networks a first stage starts from found and copied (learners/running/stages.py is the training)."""

from __future__ import annotations

from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from learners.algorithms.registry import learner_class
from server.db.models import ExperimentRecord, NetworkRecord, RunRecord
from server.errors import InvalidInput, NotFound
from server.schemas.experiments import ExperimentCreate
from server.services.scenarios import resolve_scenario

Problems = list[dict[str, Any]]


def resolve_stages(request: ExperimentCreate) -> tuple[list[dict[str, Any]], Problems]:
    """Each stage as stored: {episodes, first_episode, fitness, scenario_request, scenario}; or the problems,
    each located at its stage (`["body", "stages", i, "scenario", ...]`)."""
    assert request.stages is not None
    stages: list[dict[str, Any]] = []
    problems: Problems = []
    first = 0
    for i, stage in enumerate(request.stages):
        scenario, bad = resolve_scenario(stage.scenario, ("body", "stages", i, "scenario"))
        problems += bad
        if i > 0 and stage.start is not None:
            problems += InvalidInput.at(
                ("body", "stages", i, "start"),
                "only the first stage may start from stored networks; a later stage starts from where the one "
                "before it ended",
            ).problems
        stages.append(
            {"episodes": stage.episodes, "first_episode": first, "fitness": stage.fitness,
             "scenario_request": stage.scenario.model_dump(mode="json"), "scenario": scenario}
        )  # fmt: skip
        first += stage.episodes
    start = request.stages[0].start
    if start is not None:
        for j, choice in enumerate(request.learners):
            if choice.params.get("initial_network") is not None:
                problems += InvalidInput.at(
                    ("body", "learners", j, "params", "initial_network"),
                    "this learner has an initial network and stages[0].start names stored networks too; give one",
                ).problems
    return stages, problems


def start_networks(s: Session, start: dict[str, Any] | None, learners: list[dict[str, Any]], runs: int) -> dict:
    """{label: [the network document run r starts from, for every r]} for the learners with a network, from a
    first stage's `start`; raises NotFound (no such network or experiment) or InvalidInput (kinds that differ,
    a run without a converged network)."""
    if start is None:
        return {}
    from server.services.networks import network_file

    where: tuple[str | int, ...] = ("body", "stages", 0, "start")
    with_network = [le for le in learners if learner_class(le["kind"]).uses_network]
    if not with_network:
        kinds = ", ".join(sorted({le["kind"] for le in learners}))
        raise InvalidInput.at(where, f"none of the learners ({kinds}) drives with a network; nothing can start "
                              "from stored networks")  # fmt: skip
    if start.get("network") is not None:
        record = s.get(NetworkRecord, start["network"])
        if record is None:
            raise NotFound(f"no network {start['network']}")
        for le in with_network:
            _same_kind(where + ("network",), f"network {record.id}", record.kind, le)
        document = network_file(record).model_dump(mode="json")
        return {le["label"]: [document] * runs for le in with_network}
    source = s.get(ExperimentRecord, start["experiment"])
    if source is None:
        raise NotFound(f"no experiment {start['experiment']}")
    where += ("experiment",)
    out: dict[str, list[dict[str, Any]]] = {}
    for le in with_network:
        theirs = next((x for x in source.learners if x["label"] == le["label"]), None)
        if theirs is None:
            labels = ", ".join(x["label"] for x in source.learners)
            raise InvalidInput.at(
                where,
                f"experiment {source.id} has no learner labelled {le['label']!r} (it has {labels}); a learner "
                "starts from the networks of the learner of its label",
            )
        _same_kind(where, f"experiment {source.id}'s learner {theirs['label']!r}", theirs["kind"], le)
        rows = s.execute(
            select(RunRecord.run_index, NetworkRecord)
            .join(NetworkRecord, NetworkRecord.run_id == RunRecord.id)
            .where(RunRecord.experiment_id == source.id, RunRecord.learner == le["label"])
        ).all()
        by_run = {index: record for index, record in rows}
        missing = [r for r in range(runs) if r not in by_run]
        if missing:
            have = f"runs {sorted(by_run)}" if by_run else "none yet"
            raise InvalidInput.at(where, f"experiment {source.id}'s learner {le['label']!r} has no converged network "
                                  f"for run {missing[0]} (it has {have}); run r starts from its run r, so ask for "
                                  "as many runs as it has finished, or wait until it has")  # fmt: skip
        out[le["label"]] = [network_file(by_run[r]).model_dump(mode="json") for r in range(runs)]
    return out


def _same_kind(where: tuple[str | int, ...], what: str, kind: str, learner: dict[str, Any]) -> None:
    if kind != learner["kind"]:
        raise InvalidInput.at(
            where,
            f"{what} is a {kind} network and learner {learner['label']!r} is a {learner['kind']} learner; a "
            "learner starts only from networks of its own kind",
        )

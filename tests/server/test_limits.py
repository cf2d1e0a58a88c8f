"""This server's limits live in one place (server/limits.py): each request model's bounded fields, the stages'
sum and a study's points read the limits bound for the app serving the request, so every way a run count or an
episode count arrives gets the same 422, and each app of a process documents its own limits."""

from __future__ import annotations

from typing import Any

import pytest
from pydantic import BaseModel, ValidationError

from server import limits
from server.app import create_app
from server.errors import InvalidInput
from server.schemas.experiments import ExperimentCreate, TransferCreate
from server.schemas.studies import StudyCreate
from server.services import experiments, study_checks
from server.settings import Settings

TIGHT = limits.Limits(episodes=50, runs=3, study_points=2)
STAGES = [{"episodes": 30, "scenario": {"preset": "no-obstacles"}}, {"episodes": 30, "scenario": {"preset": "dense"}}]


def body(**fields: Any) -> dict[str, Any]:
    return {"name": "t", "scenario": {"preset": "no-obstacles"}, "learners": [{"kind": "random"}], "episodes": 10,
            "runs": 1, **fields}  # fmt: skip


def problems(model: type[BaseModel], data: dict[str, Any]) -> dict[tuple, tuple[str, str]]:
    with pytest.raises(ValidationError) as e:
        model.model_validate(data)
    return {p["loc"]: (p["type"], p["msg"]) for p in e.value.errors()}


OVER = ("less_than_equal", "Input should be less than or equal to 3")


def test_a_run_count_over_the_limit_is_the_same_422_wherever_it_arrives() -> None:
    transfer = {**body(runs=4), "scenario": None, "episodes": None, "stages": STAGES}
    with limits.bound(TIGHT):
        assert problems(ExperimentCreate, body(runs=4)) == {("runs",): OVER}
        assert problems(TransferCreate, transfer) == {("runs",): OVER}
        assert problems(
            StudyCreate, {"name": "s", "base": body(runs=4), "axes": [{"path": "seed", "values": [1]}]}
        ) == {("base", "runs"): OVER}
        # A value an axis sets is checked by the same field, as the study's point would be.
        study = StudyCreate.model_validate({"name": "s", "base": body(), "axes": [{"path": "runs", "values": [4]}]})
        with pytest.raises(InvalidInput) as e:
            study_checks.resolve(study)
        assert [(p["loc"], p["type"], p["msg"]) for p in e.value.problems] == [
            (["body", "axes", 0, "values", 0], *OVER)
        ]


def test_outside_a_request_the_limits_are_the_most_the_settings_allow() -> None:
    assert limits.current() == limits.CEILING == limits.Limits(1_000_000, 10_000, 100_000)
    ExperimentCreate.model_validate(body(runs=10_000, episodes=1_000_000))
    assert problems(ExperimentCreate, body(runs=10_001)) == {
        ("runs",): ("less_than_equal", "Input should be less than or equal to 10000")
    }


def test_the_stages_together_and_a_study_s_points_are_held_to_the_same_limits() -> None:
    with limits.bound(TIGHT):
        staged = ExperimentCreate.model_validate({**body(), "scenario": None, "episodes": None, "stages": STAGES})
        prepared, found = experiments.prepare(staged)
        assert prepared is None and [(p["loc"], p["type"]) for p in found] == [(["body", "stages"], "less_than_equal")]
        assert "at most 50 episodes per run" in found[0]["msg"]
        study = StudyCreate.model_validate(
            {"name": "s", "base": body(), "axes": [{"path": "seed", "values": [1, 2, 3]}]}
        )
        with pytest.raises(InvalidInput) as e:
            study_checks.resolve(study)
        assert "at most 2 points per study" in e.value.problems[0]["msg"]


def test_each_app_of_a_process_documents_its_own_limits() -> None:
    small = create_app(Settings(max_episodes=50, max_runs=3, max_study_points=2)).openapi()["components"]["schemas"]
    large = create_app(Settings(max_episodes=900, max_runs=40, max_study_points=70)).openapi()["components"]["schemas"]
    for schemas, (episodes, runs, points) in ((small, (50, 3, 2)), (large, (900, 40, 70))):
        for name in ("ExperimentCreate", "StudyBase", "TransferCreate"):
            fields = schemas[name]["properties"]
            assert fields["runs"]["maximum"] == runs and fields["episodes"]["anyOf"][0]["maximum"] == episodes, name
        assert f"at most {points} points" in schemas["StudyCreate"]["description"]
    assert limits.current() == limits.CEILING  # making a document binds its limits only while it is made

"""Schemathesis against the app's own OpenAPI document, calling the live server: no 500, no schema violation.

Every operation gets generated requests, valid and invalid; each response must be documented (status code,
content type, headers) and match its schema. The limits are tight so generated experiments stay tiny.

The document is built in-process from create_app (schemathesis's lazy `from_fixture` loader does not work
with pytest 9), and a test checks it is the very document the live server serves. tests/scale/test_postgres_api.py
runs the same `schema` (and so the same checks) against a server on PostgreSQL.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from schemathesis.config import SchemathesisConfig
from schemathesis.specs.openapi.checks import positive_data_acceptance
from server_harness import LiveServer

from server.app import create_app
from server.settings import Settings

LIMITS = {"workers": 1, "max_episodes": 3, "max_runs": 2, "max_queued_runs": 50, "max_request_bytes": 65_536,
          "max_study_points": 4}  # fmt: skip
OPENAPI = create_app(Settings(**LIMITS)).openapi()
# A body over the size limit is refused with 413 before anything reads it (server/limits.py), and the document
# says so for every operation that takes a body. That is as much a refusal of an invalid body as a 422: a
# generated body that breaks maxItems can be that large (some of schemathesis's draws are over 160 kB), and
# schemathesis's list of refusals has no 413. Every other status still counts as accepting invalid data.
REFUSALS = [*SchemathesisConfig().projects.default.checks.negative_data_rejection.expected_statuses, "413"]
CONFIG = SchemathesisConfig.from_dict({"checks": {"negative_data_rejection": {"expected-statuses": REFUSALS}}})
schema = schemathesis.openapi.from_dict(OPENAPI, config=CONFIG)


@pytest.fixture(scope="module")
def api(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    server = LiveServer(tmp_path_factory.mktemp("schemathesis"), **LIMITS)
    server.start()
    yield server
    server.kill_group()


def test_the_live_server_serves_this_document(api: LiveServer) -> None:
    assert api.get("/openapi.json").json() == OPENAPI


@schema.parametrize()
@settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck))
def test_no_input_breaks_the_api(case: schemathesis.Case, api: LiveServer) -> None:
    excluded = []
    if (case.method, case.path) in (
        ("POST", "/api/experiments"),
        ("POST", "/api/scenario-preview"),
        ("POST", "/api/studies"),
        ("POST", "/api/study-estimate"),
        ("POST", "/api/transfers"),
    ):
        # A scenario's cross-field rules (the destination inside the arena, room for the robot at the starts) and
        # a learner's (a warm-start network that fits) are beyond JSON schema, and so is a study's axis (its path
        # must lead into the base, its values fit the field there), and so are an experiment's two forms (a
        # scenario and episodes, or stages: exactly one) and a transfer's two or more stages, its scratch episodes
        # at least the target stage's: a schema-valid body may rightly be a 422. Its
        # body is still checked against the documented 422 schema, like every other response.
        excluded.append(positive_data_acceptance)
    if (case.method, case.path) == ("GET", "/api/networks/{network_id}/replay"):
        # Likewise: `obstacles` belongs to the density preset only, and a platform may not fit a preset's starts.
        excluded.append(positive_data_acceptance)
    case.call_and_validate(base_url=api.url, excluded_checks=excluded)


@pytest.fixture(scope="module")
def small_api(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    server = LiveServer(tmp_path_factory.mktemp("schemathesis-small"), **{**LIMITS, "max_request_bytes": 1024})
    server.start()
    yield server
    server.kill_group()


@pytest.mark.parametrize("path", ["/api/studies", "/api/study-estimate"])
def test_an_invalid_body_too_large_for_the_server_is_refused_with_413(path: str, small_api: LiveServer) -> None:
    # What the big draws above hit only now and then, every time: a server that takes at most 1 kB, so that many
    # generated invalid studies are over its limit. The checks are those of test_no_input_breaks_the_api.
    statuses: list[int] = []

    @given(schema[path]["POST"].as_strategy(generation_mode=schemathesis.GenerationMode.NEGATIVE))
    @settings(max_examples=30, deadline=None, suppress_health_check=list(HealthCheck), database=None)
    def refused(case: schemathesis.Case) -> None:
        response = case.call_and_validate(base_url=small_api.url, excluded_checks=[positive_data_acceptance])
        statuses.append(response.status_code)

    refused()
    assert 413 in statuses, statuses  # the limit was met, and each time the check took it as a refusal

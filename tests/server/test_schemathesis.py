"""Schemathesis against the app's own OpenAPI document, calling the live server: no 500, no schema violation.

Every operation gets generated requests, valid and invalid; each response must be documented (status code,
content type, headers) and match its schema. The limits are tight so generated experiments stay tiny.

The document is built in-process from create_app (schemathesis's lazy `from_fixture` loader does not work
with pytest 9), and a test checks it is the very document the live server serves.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest
import schemathesis
from hypothesis import HealthCheck, settings
from schemathesis.specs.openapi.checks import positive_data_acceptance
from server_harness import LiveServer

from server.app import create_app
from server.settings import Settings

LIMITS = {"workers": 1, "max_episodes": 3, "max_runs": 2, "max_queued_runs": 50, "max_request_bytes": 65_536,
          "max_study_points": 4}  # fmt: skip
OPENAPI = create_app(Settings(**LIMITS)).openapi()
schema = schemathesis.openapi.from_dict(OPENAPI)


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
    ):
        # A scenario's cross-field rules (the destination inside the arena, room for the robot at the starts) and
        # a learner's (a warm-start network that fits) are beyond JSON schema, and so is a study's axis (its path
        # must lead into the base, its values fit the field there): a schema-valid body may rightly be a 422. Its
        # body is still checked against the documented 422 schema, like every other response.
        excluded.append(positive_data_acceptance)
    if (case.method, case.path) == ("GET", "/api/networks/{network_id}/replay"):
        # Likewise: `obstacles` belongs to the density preset only, and a platform may not fit a preset's starts.
        excluded.append(positive_data_acceptance)
    case.call_and_validate(base_url=api.url, excluded_checks=excluded)

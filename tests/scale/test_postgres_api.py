"""Schemathesis against a live server on PostgreSQL: the generated requests of tests/server/test_schemathesis.py,
fewer of them. PostgreSQL rejects what SQLite takes (NUL characters in text, integers beyond a column's type),
so input that is harmless on SQLite could be a 500 here; none may be."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
import schemathesis
from databases import postgres_database
from hypothesis import HealthCheck, settings
from schemathesis.specs.openapi.checks import positive_data_acceptance
from server_harness import LiveServer
from test_schemathesis import LIMITS, schema


@pytest.fixture(scope="module")
def pg_api(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    with postgres_database() as url:
        server = LiveServer(Path(tmp_path_factory.mktemp("schemathesis-pg")), database_url=url, **LIMITS)
        server.start()
        yield server
        server.kill_group()


@schema.parametrize()
@settings(max_examples=15, deadline=None, suppress_health_check=list(HealthCheck))
def test_no_input_breaks_the_api_on_postgresql(case: schemathesis.Case, pg_api: LiveServer) -> None:
    excluded = []
    if (case.method, case.path) in (
        ("POST", "/api/experiments"),
        ("POST", "/api/scenario-preview"),
        ("POST", "/api/studies"),
        ("POST", "/api/study-estimate"),
        ("POST", "/api/transfers"),
        ("GET", "/api/networks/{network_id}/replay"),
    ):
        excluded.append(positive_data_acceptance)  # cross-field rules beyond JSON schema: see test_schemathesis.py
    case.call_and_validate(base_url=pg_api.url, excluded_checks=excluded)

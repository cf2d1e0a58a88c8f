"""Safe by default: loopback only, and with a token configured, changes need `Authorization: Bearer`."""

from __future__ import annotations

from collections.abc import Callable

from server_harness import LiveServer, experiment_body

from server.settings import Settings

TOKEN = "correct horse battery staple"


def test_defaults_bind_to_loopback_and_need_no_token(monkeypatch) -> None:
    for key in ("EVONAV_HOST", "EVONAV_API_TOKEN"):
        monkeypatch.delenv(key, raising=False)
    s = Settings()
    assert s.host == "127.0.0.1" and s.token() is None
    assert s.database_url.startswith("sqlite:///") and s.database_url.endswith("data/evonav.db")
    monkeypatch.setenv("EVONAV_API_TOKEN", "")
    assert Settings().token() is None  # an empty token is no token, not a token anyone can send
    monkeypatch.setenv("EVONAV_WORKERS", "3")
    monkeypatch.setenv("EVONAV_MAX_EPISODES", "77")
    assert (Settings().workers, Settings().max_episodes) == (3, 77)


def test_with_a_token_every_change_needs_it(live_server: Callable[..., LiveServer]) -> None:
    server = live_server(api_token=TOKEN)
    good = {"Authorization": f"Bearer {TOKEN}"}
    bad = {"Authorization": "Bearer guess"}
    body = experiment_body(learners=[{"kind": "rule-based"}], runs=1, episodes=5)

    for headers in ({}, bad, {"Authorization": TOKEN}):
        r = server.post("/api/experiments", json=body, headers=headers)
        assert r.status_code == 401 and r.headers["www-authenticate"] == "Bearer" and r.json()["detail"]
    exp = server.create(body, headers=good)
    for method, path in (("POST", f"/api/experiments/{exp['id']}/cancel"), ("DELETE", f"/api/experiments/{exp['id']}")):
        assert server.request(method, path).status_code == 401
        assert server.request(method, path, headers=bad).status_code == 401

    # Reading stays open.
    for path in ("/api/health", "/api/experiments", f"/api/experiments/{exp['id']}", "/api/networks", "/api/presets"):
        assert server.get(path).status_code == 200, path
    assert server.delete(f"/api/experiments/{exp['id']}", headers=good).status_code == 204

    # The OpenAPI document says which operations need the token.
    spec = server.get("/openapi.json").json()
    assert spec["paths"]["/api/experiments"]["post"]["security"] and "security" not in spec["paths"][
        "/api/experiments"]["get"]  # fmt: skip

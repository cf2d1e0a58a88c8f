"""Bad requests get 4xx with {"detail": ...}: 422s name each bad field and what is allowed; limits hold."""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path

import pytest
from gates import Gate
from server_harness import LiveServer, experiment_body

from learners.algorithms.registry import LEARNERS
from sim.presets import PRESETS


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory, module_gate: Gate) -> Iterator[LiveServer]:
    # Tight limits, and one worker, which an experiment held by the gate keeps busy, so later ones stay queued.
    s = LiveServer(tmp_path_factory.mktemp("validation"), workers=1, max_episodes=5000, max_runs=5,
                   max_queued_runs=12, max_request_bytes=20_000, test_gate_dir=module_gate.directory)  # fmt: skip
    s.start()
    yield s
    s.kill_group()


def problems(r) -> dict[str, str]:
    assert r.status_code == 422, r.text
    detail = r.json()["detail"]
    assert isinstance(detail, list) and detail
    return {".".join(map(str, p["loc"])): p["msg"] for p in detail}


@pytest.mark.parametrize(
    ("change", "field", "allowed"),
    [
        ({"scenario": {"preset": "maze"}}, "body.scenario.preset", "'dense'"),
        ({"learners": [{"kind": "q-learning"}]}, "body.learners.0.kind", "'neuroevolution'"),
        ({"learners": [{"kind": "neuroevolution", "params": {"epsilon": 1.5}}]}, "body.learners.0.params.epsilon",
         "less than or equal to 1"),
        ({"learners": [{"kind": "neuroevolution", "params": {"flavour": 1}}]}, "body.learners.0.params.flavour",
         "not permitted"),
        ({"scenario": {"preset": "density", "parameters": {"obstacles": 21}}}, "body.scenario.parameters.obstacles",
         "allowed: 0 to 20"),
        ({"scenario": {"preset": "dense", "parameters": {"obstacles": 3}}}, "body.scenario.parameters",
         "allowed: none"),
        ({"scenario": {"preset": "dense", "destination": {"x": 9, "y": 1}}}, "body.scenario.destination",
         "allowed: 0 < x < 5"),
        ({"scenario": {"preset": "dense", "platform": "hovercraft"}}, "body.scenario.platform", "allowed:"),
        ({"scenario": {"preset": "dense", "episode": {"duration_s": -1}}}, "body.scenario.episode.duration_s",
         "greater than 0"),
        ({"episodes": 0}, "body.episodes", "greater than or equal to 1"),
        ({"episodes": 5001}, "body.episodes", "less than or equal to 5000"),  # this server's limits
        ({"runs": 6}, "body.runs", "less than or equal to 5"),
        ({"seed": -1}, "body.seed", "greater than or equal to 0"),
        ({"name": ""}, "body.name", "at least 1 character"),
        ({"learners": []}, "body.learners", "at least 1 item"),
        ({"learners": [{"kind": "random"}, {"kind": "random"}]}, "body.learners.1.label", "used twice"),
        ({"colour": "red"}, "body.colour", "not permitted"),
        ({"learners": [{"kind": "neuroevolution", "params": {"initial_network": {"format": "x"}}}]},
         "body.learners.0.params.initial_network.architecture", "Field required"),
    ],
)  # fmt: skip
def test_an_invalid_experiment_is_a_422_naming_the_field(server: LiveServer, change, field, allowed) -> None:
    found = problems(server.post("/api/experiments", json=experiment_body(**change)))
    assert field in found, found
    assert allowed in found[field], found[field]


def test_every_problem_is_reported_at_once(server: LiveServer) -> None:
    shape = problems(server.post("/api/experiments", json=experiment_body(name="", episodes=0, runs=99)))
    assert {"body.name", "body.episodes", "body.runs"} <= set(shape)
    body = experiment_body(
        scenario={"preset": "density", "parameters": {"obstacles": 99}},
        learners=[{"kind": "policy-gradient", "params": {"temperature": -1}}, {"kind": "random", "label": "x"},
                  {"kind": "rule-based", "label": "x"}],
    )  # fmt: skip
    found = problems(server.post("/api/experiments", json=body))
    assert {"body.scenario.parameters.obstacles", "body.learners.0.params.temperature", "body.learners.2.label"} <= set(
        found
    )


def test_not_json_and_wrong_types(server: LiveServer) -> None:
    r = server.post("/api/experiments", content=b"{not json", headers={"content-type": "application/json"})
    assert r.status_code == 422 and r.json()["detail"][0]["type"] == "json_invalid"
    assert "body.episodes" in problems(server.post("/api/experiments", json=experiment_body(episodes="many")))
    assert "body" in problems(server.post("/api/experiments", json=[1, 2]))


def test_a_body_over_the_size_limit_is_413(server: LiveServer) -> None:
    r = server.post("/api/experiments", json=experiment_body(name="x" * 30_000))
    assert r.status_code == 413 and "at most 20000" in r.json()["detail"]

    def chunks():  # no Content-Length: counted as it arrives
        yield b'{"name": "'
        for _ in range(30):
            yield b"x" * 1000
        yield b'"}'

    r = server.post("/api/experiments", content=chunks(), headers={"content-type": "application/json"})
    assert r.status_code == 413 and "detail" in r.json()


def test_a_warm_start_network_from_a_download_is_accepted(server: LiveServer) -> None:
    import numpy as np

    from learners.algorithms.mlp import MLPArchitecture
    from learners.algorithms.network_file import Network

    doc = Network.from_params(MLPArchitecture(hidden=3), np.zeros(13)).model_dump(mode="json")
    body = experiment_body(learners=[{"kind": "neuroevolution", "params": {"initial_network": doc}}], episodes=1,
                           runs=1)  # fmt: skip
    created = server.create(body)
    assert created["config"]["learners"][0]["params"]["initial_network"]["architecture"]["layers"][0]["units"] == 3
    server.delete(f"/api/experiments/{created['id']}")


def test_a_method_a_path_does_not_have_is_405_naming_the_ones_it_has(server: LiveServer) -> None:
    r = server.request("PUT", "/api/experiments")
    assert r.status_code == 405 and set(r.headers["allow"].split(", ")) == {"GET", "POST"}
    r = server.request("PATCH", "/api/experiments/1")
    assert r.status_code == 405 and set(r.headers["allow"].split(", ")) == {"GET", "DELETE"}


def test_unknown_ids_are_404(server: LiveServer) -> None:
    for method, path in [("GET", "/api/experiments/999"), ("GET", "/api/experiments/999/runs"),
                         ("GET", "/api/experiments/999/curves"), ("GET", "/api/experiments/999/evaluations"),
                         ("POST", "/api/experiments/999/cancel"), ("DELETE", "/api/experiments/999"),
                         ("GET", "/api/networks/999"), ("GET", "/api/networks/999/download")]:  # fmt: skip
        r = server.request(method, path)
        assert r.status_code == 404, (method, path, r.text)
        assert "999" in r.json()["detail"]
    assert server.get("/api/experiments/0").status_code == 422
    assert "query.format" in problems(server.get("/api/networks/1/download", params={"format": "h5"}))
    assert "query.points" in problems(server.get("/api/experiments/1/curves", params={"points": 1}))
    assert "query.status" in problems(server.get("/api/experiments", params={"status": "paused"}))


def test_the_queue_limit_is_429(server: LiveServer, module_gate: Gate) -> None:
    with module_gate.holding(20):  # the one worker's run is held in flight, so what comes after it stays queued
        busy = server.create(experiment_body(learners=[{"kind": "policy-gradient"}], runs=1, episodes=100))
        module_gate.wait_held(20)
        small = experiment_body(learners=[{"kind": "random"}, {"kind": "rule-based"}], runs=5, episodes=10)
        server.create(small)  # 10 queued
        r = server.post("/api/experiments", json=small)
        assert r.status_code == 429 and "queue is full" in r.json()["detail"] and r.headers["retry-after"]
        for e in server.get("/api/experiments").json()["items"]:
            server.delete(f"/api/experiments/{e['id']}")
    assert server.get(f"/api/experiments/{busy['id']}").status_code == 404


def test_catalog(server: LiveServer) -> None:
    presets = server.get("/api/presets").json()
    assert [p["name"] for p in presets] == list(PRESETS)
    density = next(p for p in presets if p["name"] == "density")
    assert density["parameters"] == ["obstacles"] and len(density["scenario"]["obstacles"]) == 15
    for p in presets:
        assert {"arena", "destination", "starts", "platform", "episode", "objective", "noise"} <= set(p["scenario"])
    learners = server.get("/api/learners").json()
    assert [le["kind"] for le in learners] == list(LEARNERS)
    ne = next(le for le in learners if le["kind"] == "neuroevolution")
    assert ne["uses_network"] and ne["parameters"]["properties"]["epsilon"]["default"] == 0.1
    assert "properties" in server.get("/api/scenario-schema").json()
    assert "/api/experiments" in server.get("/openapi.json").json()["paths"]
    # The API docs work offline: nothing on the page comes from another host, and what it loads is served here.
    docs = server.get("/docs")
    assert docs.status_code == 200
    loaded = re.findall(r'(?:src|href)="([^"]+)"', docs.text)
    assert loaded and all(url.startswith("/") for url in loaded), loaded
    assert "https://" not in docs.text and "http://" not in docs.text
    for url in loaded:
        assert server.get(url).status_code == 200, url
    assert server.get("/redoc").status_code == 404


def test_listing_is_newest_first_filtered_and_paginated(server: LiveServer, tmp_path: Path) -> None:
    ids = [server.create(experiment_body(name=f"list {i}", learners=[{"kind": "random"}], runs=1, episodes=3))["id"]
           for i in range(3)]  # fmt: skip
    page = server.get("/api/experiments", params={"limit": 2}).json()
    assert [e["id"] for e in page["items"]] == ids[::-1][:2] and page["total"] >= 3 and page["limit"] == 2
    page2 = server.get("/api/experiments", params={"limit": 2, "offset": 2}).json()
    assert ids[0] in [e["id"] for e in page2["items"]]
    for status in ("queued", "done"):
        listed = server.get("/api/experiments", params={"status": status}).json()["items"]
        assert all(e["status"] == status for e in listed)
    finished = server.wait_status(ids[-1], {"done"}, timeout=60)
    r = server.post(f"/api/experiments/{ids[-1]}/cancel")  # an ended experiment is left as it is
    assert r.status_code == 200 and r.json()["status"] == "done"
    assert r.json()["finished_at"] == finished["finished_at"] and r.json()["progress"] == finished["progress"]


def test_a_run_count_over_the_limit_is_the_same_422_for_experiments_studies_and_transfers(server: LiveServer) -> None:
    # One rule (server/limits.py): the same field problem however the runs arrive.
    stages = [{"episodes": 5, "scenario": {"preset": "no-obstacles"}}, {"episodes": 5, "scenario": {"preset": "dense"}}]
    staged = {k: v for k, v in experiment_body(runs=6, stages=stages).items() if k not in ("scenario", "episodes")}
    study = {"name": "s", "base": experiment_body(runs=6), "axes": [{"path": "seed", "values": [1]}]}
    for path, body, field in (("/api/experiments", experiment_body(runs=6), "body.runs"),
                              ("/api/transfers", staged, "body.runs"),
                              ("/api/studies", study, "body.base.runs")):  # fmt: skip
        assert problems(server.post(path, json=body)) == {field: "Input should be less than or equal to 5"}, path

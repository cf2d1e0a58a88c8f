"""What the dashboard asks of the API beyond experiments and curves: comparing experiments, previewing a
scenario, the presets' parameter schema and the platforms' names. Against a live server, real workers."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
from gates import Gate
from server_harness import LiveServer, experiment_body

from sim.platform import PLATFORMS
from sim.presets import load_preset
from sim.presets.density import MAX_OBSTACLES


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory, module_gate: Gate) -> Iterator[LiveServer]:
    s = LiveServer(tmp_path_factory.mktemp("dashboard-api"), test_gate_dir=module_gate.directory)
    s.start()
    yield s
    s.kill_group()


def _density(server: LiveServer, obstacles: int, noise: float) -> int:
    body = experiment_body(
        name=f"density {obstacles}",
        scenario={"preset": "density", "parameters": {"obstacles": obstacles}, "noise": {"level": noise}},
        learners=[{"kind": "random"}, {"kind": "rule-based", "params": {"safe_min_m": 0.25}}],
        episodes=10,
        runs=2,
    )
    return server.create(body)["id"]


def test_compare_names_what_differs_and_each_learners_final_performance(server: LiveServer) -> None:
    a, b = _density(server, 5, 0.0), _density(server, 10, 0.05)
    for i in (a, b):
        server.wait_status(i, {"done"}, timeout=120)
    r = server.get("/api/compare", params={"experiments": [b, a]})
    assert r.status_code == 200, r.text
    out = r.json()
    assert [e["id"] for e in out["experiments"]] == [b, a]  # in the order asked
    assert out["differing"] == ["obstacles.count", "noise.level"]
    assert out["numeric"] == ["obstacles.count", "noise.level"]
    first = out["experiments"][0]
    assert first["parameters"]["obstacles.count"] == 10 and first["parameters"]["noise.level"] == 0.05
    assert first["parameters"]["learners.rule-based.safe_min_m"] == 0.25
    assert first["parameters"]["preset"] == "density" and first["parameters"]["platform"] == "compact"
    # Final performance per learner: the mean and the sample sd (n - 1) of the runs' own final performance.
    runs = server.runs(b)
    for f in first["final"]:
        mine = [r["final_performance"] for r in runs if r["learner"] == f["learner"]]
        assert f["runs"] == f["n"] == 2
        assert f["mean"] == pytest.approx(np.mean(mine)) and f["std"] == pytest.approx(np.std(mine, ddof=1))
        assert f["min"] == min(mine) and f["max"] == max(mine)
        # and the 95% confidence interval of the mean over the runs (Student's t, 1 degree of freedom here)
        half = 12.7062 * np.std(mine, ddof=1) / np.sqrt(2)
        assert (f["ci95_low"], f["ci95_high"]) == pytest.approx((np.mean(mine) - half, np.mean(mine) + half), rel=1e-4)
    assert "last 10%" in out["final_performance"]


def test_compare_while_runs_train_and_bad_requests(server: LiveServer, module_gate: Gate) -> None:
    body = experiment_body(learners=[{"kind": "policy-gradient"}], episodes=100, runs=1)
    with module_gate.holding(0):  # the run is held before its first episode: in flight, with nothing to compare
        busy = server.create(body)["id"]
        module_gate.wait_held(0)
        out = server.get("/api/compare", params={"experiments": [busy]}).json()
        assert out["differing"] == [] and out["experiments"][0]["final"][0] | {"runs": 1} == {
            "learner": "policy-gradient", "kind": "policy-gradient", "runs": 1, "n": 0,
            "mean": None, "std": None, "min": None, "max": None, "ci95_low": None, "ci95_high": None,
        }  # fmt: skip
        assert server.experiment(busy)["status"] == "running"
        server.delete(f"/api/experiments/{busy}")
    missing = server.get("/api/compare", params={"experiments": [busy]})
    assert missing.status_code == 404 and f"no experiment {busy}" in missing.json()["detail"]
    assert server.get("/api/compare").status_code == 422
    too_many = server.get("/api/compare", params={"experiments": list(range(1, 52))})
    assert too_many.status_code == 422 and too_many.json()["detail"][0]["loc"] == ["query", "experiments"]


def test_scenario_preview_is_what_an_experiment_would_run(server: LiveServer) -> None:
    choice = {"preset": "density", "parameters": {"obstacles": 3}, "noise": {"level": 0.1}}
    r = server.post("/api/scenario-preview", json=choice)
    assert r.status_code == 200, r.text
    expected = load_preset("density", {"noise": {"level": 0.1}}, obstacles=3).model_dump(mode="json")
    assert r.json() == expected and len(r.json()["obstacles"]) == 3
    before = server.get("/api/experiments").json()["total"]
    # The same checks as POST /api/experiments, located under body rather than body.scenario.
    bad = server.post("/api/scenario-preview", json={"preset": "density", "parameters": {"obstacles": 21}})
    assert bad.status_code == 422
    assert bad.json()["detail"][0]["loc"] == ["body", "parameters", "obstacles"]
    assert f"allowed: 0 to {MAX_OBSTACLES}" in bad.json()["detail"][0]["msg"]
    outside = server.post("/api/scenario-preview", json={"preset": "dense", "destination": {"x": 6, "y": 1}})
    assert outside.status_code == 422 and outside.json()["detail"][0]["loc"] == ["body", "destination"]
    assert server.post("/api/scenario-preview", json={"preset": "maze"}).status_code == 422
    assert server.get("/api/experiments").json()["total"] == before  # a preview creates nothing


def test_presets_publish_their_parameters_and_the_schema_its_platforms(server: LiveServer) -> None:
    presets = {p["name"]: p for p in server.get("/api/presets").json()}
    obstacles = presets["density"]["parameter_schema"]["properties"]["obstacles"]
    assert obstacles | {"description": ""} == {
        "type": "integer", "minimum": 0, "maximum": MAX_OBSTACLES, "default": 15, "description": ""
    }  # fmt: skip
    assert presets["dense"]["parameter_schema"]["properties"] == {}
    platform = server.get("/api/scenario-schema").json()["properties"]["platform"]
    assert platform["enum"] == list(PLATFORMS) and platform["default"] in PLATFORMS

"""A small experiment through the real service: POST to done, then its curves, runs and network files."""

from __future__ import annotations

import csv
import io
import math

import numpy as np
import pytest
from server_harness import LiveServer, experiment_body

from learners.algorithms.network_file import FORMATS, loads
from learners.analysis.experiment import run_seed
from learners.running.events import CurvePoints, TrainingEvent
from learners.running.training import RunSpec, execute
from sim.scenario import Scenario

EPISODES = 20
RUNS = 2


@pytest.fixture(scope="module")
def finished(shared_server: LiveServer) -> dict:
    created = shared_server.create(experiment_body(name="lifecycle: NE vs rule-based", episodes=EPISODES, runs=RUNS))
    assert created["status"] in {"queued", "running"}
    assert created["progress"]["runs_total"] == 4 and created["progress"]["episodes_total"] == 4 * EPISODES
    return shared_server.wait_status(created["id"], {"done", "failed"}, timeout=90)


def test_the_experiment_finishes_with_every_run_done(shared_server: LiveServer, finished: dict) -> None:
    assert finished["status"] == "done", shared_server.runs(finished["id"])
    p = finished["progress"]
    assert (p["runs_done"], p["runs_total"], p["episodes_done"], p["episodes_total"]) == (4, 4, 80, 80)
    assert p["fraction"] == 1.0 and p["eta_s"] is None
    assert finished["finished_at"] is not None
    config = finished["config"]
    assert config["scenario"]["name"] == "no-obstacles" and "arena" in config["scenario"]
    ne = next(le for le in config["learners"] if le["kind"] == "neuroevolution")
    assert ne["params"]["population"] == 20  # every parameter stored, defaults included

    runs = shared_server.runs(finished["id"])
    assert len(runs) == 4
    for r in runs:
        assert r["status"] == "done" and r["episodes_done"] == EPISODES and r["attempts"] == 1 and r["deaths"] == 0
        assert r["seed"] == run_seed(7, r["index"])  # run r of every learner shares a seed
        assert math.isfinite(r["final_performance"])
        assert (r["network_id"] is not None) == (r["kind"] == "neuroevolution")

    listed = shared_server.get("/api/experiments", params={"status": "done"}).json()
    assert finished["id"] in [e["id"] for e in listed["items"]]


def test_curves_have_one_point_per_episode_and_run_matching_a_direct_run(shared_server: LiveServer, finished: dict):
    body = shared_server.get(f"/api/experiments/{finished['id']}/curves", params={"runs": "true"}).json()
    assert body["episodes"] == EPISODES and body["points"] is None
    assert [c["learner"] for c in body["learners"]] == ["neuroevolution", "rule-based"]
    for curve in body["learners"]:
        assert curve["episode"] == list(range(EPISODES)) and curve["n"] == [RUNS] * EPISODES
        values = np.array([rv["values"] for rv in curve["run_values"]])
        assert values.shape == (RUNS, EPISODES)
        np.testing.assert_allclose(curve["mean"], values.mean(axis=0))
        np.testing.assert_allclose(curve["std"], values.std(axis=0, ddof=1), atol=1e-9)  # the sample's
        np.testing.assert_allclose(curve["min"], values.min(axis=0))
        np.testing.assert_allclose(curve["max"], values.max(axis=0))

    # The service adds nothing and loses nothing: run 1 of neuro-evolution is exactly what execute() gives.
    config = finished["config"]
    ne = next(c for c in body["learners"] if c["learner"] == "neuroevolution")
    run1 = next(rv for rv in ne["run_values"] if rv["index"] == 1)
    spec = RunSpec(
        learner="neuroevolution",
        learner_params=config["learners"][0]["params"],
        scenario=Scenario.model_validate(config["scenario"]),
        episodes=EPISODES,
        seed=run_seed(7, 1),
        eval_every=config["eval_every"],
        eval_starts=config["eval_starts"],
    )
    events: list[TrainingEvent] = []
    execute(spec, events.append)
    direct = [p.objective for e in events if isinstance(e, CurvePoints) for p in e.points]
    assert run1["values"] == direct


def test_downsampled_curves_keep_each_buckets_extremes(shared_server: LiveServer, finished: dict) -> None:
    url = f"/api/experiments/{finished['id']}/curves"
    full = shared_server.get(url, params={"runs": "true"}).json()["learners"][0]
    down = shared_server.get(url, params={"points": 4}).json()["learners"][0]
    assert down["episode"] == [0, 5, 10, 15] and down["episode_last"] == [4, 9, 14, 19]
    per_run = np.array([rv["values"] for rv in full["run_values"]])
    for b, first in enumerate(down["episode"]):
        window = per_run[:, first : first + 5]
        assert down["min"][b] == window.min() and down["max"][b] == window.max()
        assert down["mean_min"][b] == min(full["mean"][first : first + 5])
        assert down["mean_max"][b] == max(full["mean"][first : first + 5])
        assert down["mean"][b] == pytest.approx(window.mean())


def test_curves_as_csv(shared_server: LiveServer, finished: dict) -> None:
    r = shared_server.get(f"/api/experiments/{finished['id']}/curves", params={"format": "csv", "runs": "true"})
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/csv")
    rows = list(csv.DictReader(io.StringIO(r.text)))
    assert len(rows) == 2 * EPISODES
    assert set(rows[0]) >= {"learner", "episode", "mean", "std", "min", "max", "n", "run_0", "run_1"}
    js = shared_server.get(f"/api/experiments/{finished['id']}/curves").json()["learners"]
    for row in rows:
        curve = next(c for c in js if c["learner"] == row["learner"])
        e = int(row["episode"])
        assert float(row["mean"]) == curve["mean"][e] and int(row["n"]) == RUNS
        assert min(float(row["run_0"]), float(row["run_1"])) == curve["min"][e]


def test_evaluation_curves(shared_server: LiveServer, finished: dict) -> None:
    body = shared_server.get(f"/api/experiments/{finished['id']}/evaluations").json()
    assert body["eval_every"] == 10
    for curve in body["learners"]:
        assert curve["episode"] == [10, 20] and curve["n"] == [RUNS, RUNS]
        assert all(0 <= f <= 1 for f in curve["reached_fraction"])
        assert all(lo <= m <= hi for lo, m, hi in zip(curve["min"], curve["mean"], curve["max"], strict=True))
    text = shared_server.get(f"/api/experiments/{finished['id']}/evaluations", params={"format": "csv"}).text
    assert text.splitlines()[0].startswith("learner,kind,episode,mean")
    assert len(text.splitlines()) == 1 + 2 * 2


@pytest.mark.parametrize("fmt", FORMATS)
def test_each_network_format_downloads_and_loads(shared_server: LiveServer, finished: dict, fmt: str) -> None:
    listed = shared_server.get("/api/networks", params={"experiment": finished["id"], "learner": "neuroevolution"})
    networks = listed.json()["items"]
    assert len(networks) == RUNS and listed.json()["total"] == RUNS
    meta = networks[0]
    assert shared_server.get(f"/api/networks/{meta['id']}").json() == meta
    assert meta["provenance"]["learner"] == "neuroevolution" and meta["provenance"]["scenario"] == "no-obstacles"
    assert meta["n_params"] == 4 * meta["architecture"]["hidden"] + 1

    r = shared_server.get(meta["downloads"][fmt])
    assert r.status_code == 200
    disposition = r.headers["content-disposition"]
    assert disposition.startswith("attachment;") and disposition.endswith(f'network{meta["id"]}.{fmt}"')
    net = loads(r.content, fmt)
    arch, params = net.to_mlp()
    assert arch.hidden == meta["architecture"]["hidden"] and params.size == meta["n_params"]
    assert net.provenance is not None and net.provenance.seed == run_seed(7, meta["run_index"])
    exact = loads(shared_server.get(meta["downloads"]["json"]).content, "json").to_mlp()[1]
    np.testing.assert_allclose(params, exact, rtol=1e-6 if fmt == "onnx" else 0)  # ONNX is float32

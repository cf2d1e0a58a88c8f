"""A study at the issue's scale: 5 points x 3 learners x 40 runs x 2000 episodes (600 runs), while it trains.

1. Stores a finished study of that size the way the supervisor would (600 runs with their final metrics and
   1.2 million curve points in blocks), so the results have 40 runs per point and learner to aggregate.
2. Starts `evonav serve` with the default limits and 2 workers, posts a second study of the same size (it must be
   accepted: 201) and lets it train.
3. Posts a small experiment behind the 600 queued runs and measures how long it waits for a worker (fair
   queueing: it should start when one of the study's running runs ends, not after the whole study).
4. Measures, one request at a time while both workers train, GET detail, results (JSON and CSV), compare and the
   small multiples' curves, of the finished study and of the training one (median and p90 of `--repeats`).
5. Opens the finished study's page in headless Chromium (Debian's) and measures the time until its chart and its
   small multiples are drawn, with a warm cache.

Target: results and page answer in under 200 ms (median) while the study trains. Prints, never asserts.

    .venv/bin/python benchmarks/study_scale.py [--repeats 30] [--page-repeats 7] [--data DIR]
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

import httpx
import numpy as np
from service_common import Server, stats_ms

from learners.analysis.experiment import run_seed
from learners.analysis.finals import final_metrics
from learners.analysis.study import Axis, point_name, point_values
from learners.running.events import EpisodePoint
from server.db import curve_store, migrate
from server.db.base import utcnow
from server.db.engine import Database
from server.db.models import EvaluationRecord, ExperimentRecord, RunRecord, StudyRecord
from server.status import Status
from sim.presets import load_preset

LEARNERS = ("random", "rule-based", "neuroevolution")
OBSTACLES = [0, 5, 10, 15, 20]
RUNS, EPISODES = 40, 2000


def study_body(name: str) -> dict:
    return {
        "name": name,
        "base": {
            "scenario": {"preset": "density"},
            "learners": [{"kind": k} for k in LEARNERS],
            "episodes": EPISODES,
            "runs": RUNS,
            "seed": 0,
        },  # fmt: skip
        "axes": [{"path": "scenario.parameters.obstacles", "values": OBSTACLES}],
    }


def populate(data_dir: Path, seed: int = 0) -> float:
    """Store a finished 5 x 3 x 40 x 2000 study (the rows and blobs a real one leaves); returns the seconds taken."""
    url = f"sqlite:///{(data_dir / 'evonav.db').resolve()}"
    data_dir.mkdir(parents=True, exist_ok=True)
    migrate.upgrade(url)
    db = Database(url)
    rng = np.random.default_rng(seed)
    body = study_body("synthetic figure 10: 5 x 3 x 40 x 2000")
    axes = [Axis(a["path"], a["values"]) for a in body["axes"]]
    t0 = time.perf_counter()
    with db.write.begin() as s:
        now = utcnow()
        study = StudyRecord(name=body["name"], status=Status.done, cancel_requested=False, base=body["base"],
                            axes=body["axes"], points=len(OBSTACLES), created_at=now, updated_at=now,
                            finished_at=now)  # fmt: skip
        s.add(study)
        for k, values in enumerate(point_values(axes)):
            scenario = load_preset("density", obstacles=values["scenario.parameters.obstacles"])
            exp = ExperimentRecord(name=point_name(body["name"], values), status=Status.done,
                                   scenario_request={"preset": "density", "parameters": {"obstacles": OBSTACLES[k]}},
                                   scenario=scenario.model_dump(mode="json"),
                                   learners=[{"label": le, "kind": le, "params": {}} for le in LEARNERS],
                                   episodes=EPISODES, runs_per_learner=RUNS, seed=0, eval_every=50, eval_starts=10,
                                   checkpoint_every=100, study=study, study_point=k, finished_at=now)  # fmt: skip
            exp.runs = [RunRecord(run_index=r, learner=le, kind=le, seed=run_seed(0, r), episodes=EPISODES,
                                  status=Status.done, episodes_done=EPISODES, attempts=1, started_at=now,
                                  finished_at=now)
                        for r in range(RUNS) for le in LEARNERS]  # fmt: skip
            s.add(exp)
        s.flush()
        runs = [(run.id, exp.study_point, run.learner) for exp in study.experiments for run in exp.runs]
    e = np.arange(EPISODES)
    for run_id, k, learner in runs:
        final = -2.0 - 3.0 * LEARNERS.index(learner) - 0.8 * k + rng.normal(0, 1.5)
        rate = rng.uniform(200, 800)
        objective = final + (-60.0 - final) * np.exp(-e / rate) + rng.normal(0, 6.0, EPISODES)
        reached = (rng.random(EPISODES) < 1 / (1 + np.exp(-(e - rate) / 100))).astype(float)
        curves = {"objective": objective, "reached": reached, "time_s": np.full(EPISODES, 20.0),
                  "path_length_m": np.full(EPISODES, 5.0), "collision_time_s": rng.exponential(0.5, EPISODES),
                  "noise_level": np.zeros(EPISODES), "spl": reached * 0.8}  # fmt: skip
        for start in range(0, EPISODES, 500):
            points = [EpisodePoint(j, **{m: float(v[j]) for m, v in curves.items()})
                      for j in range(start, min(EPISODES, start + 500))]  # fmt: skip
            with db.write.begin() as s:
                curve_store.write_points(s, run_id, points)
        with db.write.begin() as s:
            for j in range(50, EPISODES + 1, 50):
                s.add(EvaluationRecord(run_id=run_id, episode=j, objective_mean=float(objective[j - 1]),
                                       objective_std=1.0, reached_fraction=float(reached[j - 1])))  # fmt: skip
            run = s.get_one(RunRecord, run_id)
            run.final_metrics = final_metrics(curves, (float(objective[-1]), float(reached[-1])))
            run.final_performance = run.final_metrics["final_performance"]
    elapsed = time.perf_counter() - t0
    db.dispose()
    return elapsed


def measure(client: httpx.Client, path: str, params: dict, repeats: int) -> tuple[list[float], list[float], int]:
    at_client, in_server = [], []
    size = 0
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = client.get(path, params=params)
        at_client.append(time.perf_counter() - t0)
        assert r.status_code == 200, r.text
        in_server.append(float(r.headers["server-timing"].split("dur=")[1]) / 1000)
        size = len(r.content)
    return at_client, in_server, size


def page_times(url: str, study_id: int, repeats: int) -> list[float] | None:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "server"))
    from browser import browser_missing, launch

    if browser_missing():
        print(f"page: skipped ({browser_missing()})")
        return None
    from playwright.sync_api import sync_playwright

    drawn = ("() => document.getElementById('study-chart')?.dataset.draws >= 1 && "
             "document.querySelectorAll('#small-multiples figure').length === 5")  # fmt: skip
    times = []
    parts: dict[str, list[float]] = {
        "plotly.js loaded": [],
        "API responses in": [],
        "results chart drawn": [],
        "small multiples drawn": [],
    }
    with sync_playwright() as p:
        browser = launch(p)
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        page.goto(f"{url}/studies/{study_id}")  # the first visit fills the cache (plotly.js)
        page.wait_for_function(drawn, timeout=60_000)
        for _ in range(repeats):
            page.goto(f"{url}/studies/{study_id}")
            page.wait_for_function(drawn, timeout=60_000)
            chart, multiples = page.evaluate(
                "() => ['study-chart', 'small-multiples'].map(i => Number(document.getElementById(i).dataset.drawnAt))"
            )
            parts["results chart drawn"].append(chart / 1000)
            parts["small multiples drawn"].append(multiples / 1000)
            times.append(max(chart, multiples) / 1000)
            entries = page.evaluate(
                "() => performance.getEntriesByType('resource').map(e => [e.name, e.startTime, e.responseEnd])"
            )
            # the requests the first drawing waited for (not the polls after it)
            first = [end for name, start, end in entries if "/api/" in name and start < max(chart, multiples)]
            parts["API responses in"].append(max(first) / 1000)
            parts["plotly.js loaded"].append(max(end for name, _, end in entries if "plotly" in name) / 1000)
        browser.close()
    for name, values in parts.items():
        print(f"  page: {name:<20} {stats_ms(values)} (from navigation start)")
    return times


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=30)
    p.add_argument("--page-repeats", type=int, default=7)
    p.add_argument("--data", type=Path, help="keep the database here (made once, reused by the next run)")
    args = p.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        template = args.data or Path(tmp) / "template"
        if not (template / "evonav.db").exists():  # made aside and moved in whole: a failed run leaves none
            making = Path(tmp) / "making"
            print(f"storing a finished 5 x 3 x 40 x 2000 study: {populate(making):.1f} s")
            template.mkdir(parents=True, exist_ok=True)
            shutil.move(making / "evonav.db", template / "evonav.db")
        data = Path(tmp) / "server"  # a copy, so every run starts from the finished study alone
        data.mkdir()
        shutil.copy(template / "evonav.db", data / "evonav.db")
        server = Server(data, workers=2)
        try:
            with httpx.Client(base_url=server.url, timeout=60) as c:
                t0 = time.perf_counter()
                r = c.post("/api/studies", json=study_body("figure 10, training"))
                created = time.perf_counter() - t0
                queued = r.json().get("progress", {}).get("runs_total")
                print(f"POST /api/studies, 5 points x 3 learners x 40 runs x 2000 episodes: {r.status_code} in "
                      f"{created * 1000:.0f} ms ({queued} runs queued)")  # fmt: skip
                live = r.json()["id"]
                while c.get("/api/health").json()["runs_running"] < 2:
                    time.sleep(0.2)
                small = c.post("/api/experiments", json={"name": "small, posted behind the study",
                                                         "scenario": {"preset": "dense"},
                                                         "learners": [{"kind": "rule-based"}], "episodes": 50,
                                                         "runs": 1}).json()  # fmt: skip
                t0 = time.perf_counter()
                while c.get(f"/api/experiments/{small['id']}").json()["status"] == "queued":
                    time.sleep(0.1)
                waited = time.perf_counter() - t0
                queued = c.get(f"/api/studies/{live}").json()["progress"]["runs_queued"]
                print(f"a small experiment posted behind it started after {waited:.1f} s, with {queued} of the "
                      "study's runs still queued")  # fmt: skip
                time.sleep(2.0)
                requests = [
                    ("detail", "/api/studies/{id}", {}),
                    ("results (JSON)", "/api/studies/{id}/results", {}),
                    ("results (CSV)", "/api/studies/{id}/results", {"format": "csv"}),
                    ("results, success rate", "/api/studies/{id}/results", {"metric": "success_rate"}),
                    ("compare", "/api/studies/{id}/compare", {"a": "neuroevolution", "b": "rule-based"}),
                    ("small multiples (curves, 60 points)", "/api/studies/{id}/curves", {"points": 60}),
                ]
                for label, study_id in (("finished study (40 runs per point and learner)", 1),
                                        ("training study", live)):  # fmt: skip
                    print(f"{label}, while 2 workers train (at the client; in the server):")
                    for name, path, params in requests:
                        client, inside, size = measure(c, path.format(id=study_id), params, args.repeats)
                        print(f"  {name:<36} {stats_ms(client)};  server {np.median(inside) * 1000:6.1f} ms;  "
                              f"{size / 1000:7.1f} kB")  # fmt: skip
                progress = c.get(f"/api/studies/{live}").json()["progress"]
                print(f"meanwhile the training study did {progress['episodes_done']} episodes, "
                      f"{progress['runs_done']} runs")  # fmt: skip
            times = page_times(server.url, 1, args.page_repeats)
            if times:
                print(f"study page (finished study), warm cache, navigation to chart and small multiples drawn: "
                      f"{stats_ms(times)}")  # fmt: skip
        finally:
            server.close()


if __name__ == "__main__":
    main()

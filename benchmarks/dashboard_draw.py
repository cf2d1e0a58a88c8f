"""How fast the dashboard draws a 4 learners x 40 runs x 2000 episodes experiment, and how it holds up while
live updates arrive (target: drawn in under a second, responsive while it trains). Prints, never asserts.

1. Stores a finished synthetic experiment of that size (benchmarks/service_common.populate: the ORM models and
   the curve store, curves shaped like real ones), starts `evonav serve` on it, and opens its page in headless
   Chromium (Debian's, through Playwright): time from navigation to the learning curves drawn, with an empty
   cache (plotly.js fetched and compiled) and a warm one; then the time to switch on every run's line, and to
   switch to the greedy-evaluation view.
2. Live: a second experiment of the same size whose 160 runs are "running"; a feeder in this process writes 10
   more episodes to every run each 0.5 s, through the same curve store the supervisor uses, while the page
   polls and redraws. Measured in the page: every redraw's plotly time, the main thread's long tasks (> 50 ms),
   and the lag of a 16 ms timer (what a click or a scroll would wait).

    .venv/bin/python benchmarks/dashboard_draw.py [--repeats 7] [--live-seconds 20] [--data DIR]

With --data the stored experiment is kept in DIR and reused by the next run (storing it takes about 45 s).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
from service_common import LEARNERS, Server, populate
from sqlalchemy import update

from learners.analysis.experiment import run_seed
from learners.running.events import EpisodePoint
from server.db import curve_store
from server.db.base import utcnow
from server.db.engine import Database
from server.db.models import ExperimentRecord, RunRecord
from server.status import Status
from sim.presets import load_preset

CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]  # fmt: skip
DRAWN = "() => Number(document.getElementById('curves-chart')?.dataset.draws ?? 0) > 0"
TOGGLE = """async (selector) => {
  const chart = document.getElementById("curves-chart");
  const t0 = performance.now();
  const drawn = new Promise((resolve) => chart.addEventListener("drawn", resolve, { once: true }));
  document.querySelector(selector).click();
  await drawn;
  return [performance.now() - t0, Number(chart.dataset.drawMs)];
}"""
WATCH = """() => {
  window.bench = { lags: [], longTasks: [], draws: [] };
  let last = performance.now();
  setInterval(() => { const now = performance.now(); window.bench.lags.push(now - last - 16); last = now; }, 16);
  new PerformanceObserver((list) => { for (const e of list.getEntries()) window.bench.longTasks.push(e.duration); })
    .observe({ type: "longtask" });
  const chart = document.getElementById("curves-chart");
  chart.addEventListener("drawn", () => window.bench.draws.push(Number(chart.dataset.drawMs)));
}"""


def live_experiment(db: Database, runs: int, episodes: int, done: int) -> tuple[int, list[int]]:
    """A running experiment whose runs each have `done` episodes stored; returns its id and its run ids."""
    with db.write.begin() as s:
        exp = ExperimentRecord(
            name="live 4 x 40 x 2000", status=Status.running, scenario_request={"preset": "dense"},
            scenario=load_preset("dense").model_dump(mode="json"),
            learners=[{"label": k, "kind": k, "params": {}} for k in LEARNERS], episodes=episodes,
            runs_per_learner=runs, seed=1, eval_every=50, eval_starts=10, checkpoint_every=100,
        )  # fmt: skip
        exp.runs = [
            RunRecord(run_index=r, learner=k, kind=k, seed=run_seed(1, r), episodes=episodes, status=Status.running,
                episodes_done=0, attempts=1, started_at=utcnow())
            for r in range(runs) for k in LEARNERS
        ]  # fmt: skip
        s.add(exp)
        s.flush()
        ids = [r.id for r in exp.runs]
        exp_id = exp.id
    feed(db, ids, 0, done)
    return exp_id, ids


def feed(db: Database, run_ids: list[int], start: int, stop: int) -> None:
    rng = np.random.default_rng(start)
    e = np.arange(start, stop)
    with db.write.begin() as s:
        for i, run_id in enumerate(run_ids):
            objective = -2.0 - 4.0 * (i % 4) - 58.0 * np.exp(-e / 400) + rng.normal(0, 6.0, e.size)
            points = [EpisodePoint(int(k), float(v), bool(v > -20), time_s=20.0, path_length_m=5.0,
                                   collision_time_s=0.5, noise_level=0.0)
                      for k, v in zip(e, objective, strict=True)]  # fmt: skip
            curve_store.write_points(s, run_id, points)
        s.execute(update(RunRecord).where(RunRecord.id.in_(run_ids)).values(episodes_done=stop))


def ms(values: list[float]) -> str:
    if not values:
        return "none"
    a = np.asarray(values)
    return f"median {np.median(a):6.1f} ms  p90 {np.percentile(a, 90):6.1f} ms  max {a.max():6.1f} ms  n={a.size}"


def main() -> None:
    from playwright.sync_api import sync_playwright

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=40)
    p.add_argument("--episodes", type=int, default=2000)
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument("--live-seconds", type=float, default=20)
    p.add_argument("--data", type=Path, help="keep the stored experiment here and reuse it")
    args = p.parse_args()

    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as pw:
        data = args.data or Path(tmp)
        if not (data / "evonav.db").exists():
            took = populate(data, runs=args.runs, episodes=args.episodes)
            print(f"stored 4 x {args.runs} x {args.episodes} episodes in {took:.1f} s")
        server = Server(data, workers=1)
        browser = pw.chromium.launch(executable_path="/usr/bin/chromium", args=CHROMIUM_ARGS)
        try:
            url = f"{server.url}/experiments/1"
            cold, warm, runs_on, evaluation = [], [], [], []
            for _ in range(args.repeats):
                context = browser.new_context(viewport={"width": 1280, "height": 900})
                page = context.new_page()
                for target in (cold, warm):  # a new context has an empty cache; its reload has a warm one
                    page.goto(url) if target is cold else page.reload()
                    page.wait_for_function(DRAWN, timeout=30_000)
                    target.append(float(page.evaluate("() => document.getElementById('curves-chart').dataset.drawnAt")))
                runs_on.append(page.evaluate(TOGGLE, "#per-run"))
                evaluation.append(page.evaluate(TOGGLE, "input[value=evaluation]"))
                context.close()
            print(f"time to drawn, empty cache (plotly.js fetched): {ms(cold)}")
            print(f"time to drawn, warm cache:                      {ms(warm)}")
            print(f"show each run (160 runs), click to drawn:       {ms([t for t, _ in runs_on])}"
                  f"  (plotly {statistics.median([d for _, d in runs_on]):.0f} ms)")  # fmt: skip
            print(f"greedy evaluation view, click to drawn:         {ms([t for t, _ in evaluation])}"
                  f"  (plotly {statistics.median([d for _, d in evaluation]):.0f} ms)")  # fmt: skip

            db = Database(f"sqlite:///{(data / 'evonav.db').resolve()}")
            start = args.episodes // 2
            live_id, run_ids = live_experiment(db, args.runs, args.episodes, start)
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            page.goto(f"{server.url}/experiments/{live_id}")
            page.wait_for_function(DRAWN, timeout=30_000)
            page.evaluate(WATCH)
            stop = threading.Event()

            def feeder() -> None:
                done = start
                while not stop.is_set() and done < args.episodes:
                    feed(db, run_ids, done, min(args.episodes, done + 10))
                    done += 10
                    stop.wait(0.5)

            thread = threading.Thread(target=feeder)
            thread.start()
            half = args.live_seconds / 2
            time.sleep(half)
            page.locator("#per-run").check()  # the heavier view for the second half
            time.sleep(half)
            stop.set()
            thread.join()
            bench = page.evaluate("() => window.bench")
            shown = page.evaluate("() => document.querySelector('section[aria-labelledby=progress-h] progress').value")
            # Cancelled, so a server started on a kept --data directory does not queue its runs for training.
            with db.write.begin() as s:
                s.execute(update(RunRecord).where(RunRecord.id.in_(run_ids)).values(status=Status.cancelled))
                s.execute(
                    update(ExperimentRecord).where(ExperimentRecord.id == live_id).values(status=Status.cancelled)
                )
            print(f"live, {args.live_seconds:.0f} s of updates (10 episodes x 160 runs each 0.5 s; per-run lines "
                  f"for the second half), progress bar at {shown:.0%}:")  # fmt: skip
            print(f"  redraws (plotly time):          {ms(bench['draws'])}")
            print(f"  long tasks (> 50 ms):           {ms(bench['longTasks'])}, "
                  f"{sum(bench['longTasks']) / args.live_seconds / 10:.1f}% of the time")  # fmt: skip
            print(f"  16 ms timer lag (input delay):  {ms([max(0.0, v) for v in bench['lags']])}")
            db.dispose()
        finally:
            browser.close()
            server.close()


if __name__ == "__main__":
    main()

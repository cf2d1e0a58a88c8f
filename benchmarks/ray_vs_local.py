"""The same experiments through the local executor and through Ray on this machine, 2 workers each (target: Ray's
throughput within 10% of local).

Two experiments, each through `evonav serve` with EVONAV_EXECUTOR=local and then =ray (a local Ray with as many
CPUs as workers, started by the server):
- overhead per run: many tiny runs (1 episode of the rule-based policy each), so nearly all the time is the
  executor's: starting a run, carrying its events, ending it. Reported as wall seconds x workers / runs.
- throughput: real training (neuro-evolution and rule-based on the dense world), episodes per second over the
  experiment's created_at -> finished_at as the server measured it.
Also the server's start (to a healthy /api/health), where Ray starts its processes. The order alternates over
the repeats (local first, then Ray first) and the best of each is compared; prints, never asserts.

    .venv/bin/python benchmarks/ray_vs_local.py [--workers 2] [--tiny-runs 40] [--runs 4] [--episodes 300]
        [--scenario dense] [--repeats 2]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from datetime import datetime
from pathlib import Path

import httpx
from service_common import Server


def run_experiment(server: Server, body: dict) -> tuple[float, int]:
    exp = httpx.post(f"{server.url}/api/experiments", json=body, timeout=30).json()
    while (detail := httpx.get(f"{server.url}/api/experiments/{exp['id']}", timeout=30).json())["status"] in {
        "queued", "running"
    }:  # fmt: skip
        time.sleep(0.25)
    assert detail["status"] == "done", detail
    seconds = datetime.fromisoformat(detail["finished_at"]) - datetime.fromisoformat(detail["created_at"])
    return seconds.total_seconds(), detail["progress"]["episodes_done"]


def measure(executor: str, args: argparse.Namespace, data: Path) -> dict[str, float]:
    t0 = time.perf_counter()
    server = Server(data, executor=executor, workers=args.workers, worker_nice=0)
    start_s = time.perf_counter() - t0
    try:
        tiny = {"name": "tiny", "scenario": {"preset": "no-obstacles"}, "learners": [{"kind": "rule-based"}],
                "episodes": 1, "runs": args.tiny_runs, "seed": 1, "eval_every": 0, "eval_starts": 1}  # fmt: skip
        run_experiment(server, {**tiny, "runs": args.workers})  # warm up: the workers have imported everything
        tiny_s, _ = run_experiment(server, tiny)
        real = {"name": "real", "scenario": {"preset": args.scenario},
                "learners": [{"kind": "neuroevolution"}, {"kind": "rule-based"}], "episodes": args.episodes,
                "runs": args.runs, "seed": 1, "eval_every": 50, "eval_starts": 10}  # fmt: skip
        real_s, episodes = run_experiment(server, real)
    finally:
        server.close()
    return {"start_s": start_s, "per_run_s": tiny_s * args.workers / args.tiny_runs, "real_s": real_s,
            "episodes_per_s": episodes / real_s}  # fmt: skip


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--tiny-runs", type=int, default=40)
    p.add_argument("--runs", type=int, default=4, help="runs per learner of the training experiment")
    p.add_argument("--episodes", type=int, default=300)
    p.add_argument("--scenario", default="dense")
    p.add_argument("--repeats", type=int, default=2)
    args = p.parse_args()
    print(f"{args.workers} workers; overhead: {args.tiny_runs} runs x 1 episode; throughput: neuroevolution + "
          f"rule-based x {args.runs} runs x {args.episodes} episodes on {args.scenario}")  # fmt: skip
    results: dict[str, list[dict[str, float]]] = {"local": [], "ray": []}
    for repeat in range(args.repeats):
        order = ("local", "ray") if repeat % 2 == 0 else ("ray", "local")
        for executor in order:
            with tempfile.TemporaryDirectory() as tmp:
                r = measure(executor, args, Path(tmp))
            results[executor].append(r)
            print(f"  {executor:5s}  start {r['start_s']:5.1f} s   per run {1000 * r['per_run_s']:6.0f} ms   "
                  f"training {r['real_s']:6.1f} s = {r['episodes_per_s']:6.1f} episodes/s")  # fmt: skip
    best = {k: {m: (max if m == "episodes_per_s" else min)(r[m] for r in rs) for m in rs[0]} for k, rs in
            results.items()}  # fmt: skip
    local, ray = best["local"], best["ray"]
    ratio = ray["episodes_per_s"] / local["episodes_per_s"]
    print(f"best of {args.repeats}: per-run overhead local {1000 * local['per_run_s']:.0f} ms, Ray "
          f"{1000 * ray['per_run_s']:.0f} ms; throughput Ray / local = {ratio:.3f} ({100 * (ratio - 1):+.1f}%); "
          f"server start local "
          f"{local['start_s']:.1f} s, Ray {ray['start_s']:.1f} s")  # fmt: skip


if __name__ == "__main__":
    main()

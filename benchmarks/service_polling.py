"""List, detail and curves latency with 20 clients polling while an experiment trains (target: < 50 ms median).

Starts `evonav serve` (2 workers) on a database that already holds a finished 4 x 40 x 2000 experiment
(service_common.populate), starts a real experiment so both workers train, and lets 20 clients poll like
dashboards: each, every `--interval` seconds, asks for the list, the training experiment's detail and its
curves, and every other time the big experiment's curves (downsampled, as a chart would). Every client has its
own connection. Latencies are measured at the client, so they include its share of this machine's 2 cores.
Prints, never asserts.

    .venv/bin/python benchmarks/service_polling.py [--clients 20] [--seconds 30] [--interval 0.5]
"""

from __future__ import annotations

import argparse
import tempfile
import threading
import time
from collections import defaultdict
from pathlib import Path

import httpx
from service_common import Server, populate, stats_ms


def client(url: str, live_id: int, stop: threading.Event, interval: float, out: dict, server: dict) -> None:
    requests = [
        ("list", "/api/experiments", {}),
        ("detail", f"/api/experiments/{live_id}", {}),
        ("curves (training experiment)", f"/api/experiments/{live_id}/curves", {}),
        ("curves (4x40x2000, points=500)", "/api/experiments/1/curves", {"points": 500}),
    ]
    turn = 0
    with httpx.Client(base_url=url, timeout=30) as c:
        while not stop.is_set():
            t_turn = time.perf_counter()
            for name, path, params in requests if turn % 2 else requests[:3]:
                t0 = time.perf_counter()
                r = c.get(path, params=params)
                out[name].append(time.perf_counter() - t0)
                assert r.status_code == 200, r.text
                server[name].append(float(r.headers["server-timing"].split("dur=")[1]) / 1000)
            turn += 1
            stop.wait(max(0.0, interval - (time.perf_counter() - t_turn)))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--clients", type=int, default=20)
    p.add_argument("--seconds", type=float, default=30)
    p.add_argument("--interval", type=float, default=0.5, help="seconds between one client's polls (0: no pause)")
    args = p.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp)
        populate(data)
        server = Server(data, workers=2)
        try:
            body = {"name": "training while polled", "scenario": {"preset": "dense"},
                    "learners": [{"kind": "neuroevolution"}, {"kind": "rule-based"}], "episodes": 2000, "runs": 4,
                    "seed": 3}  # fmt: skip
            live = httpx.post(f"{server.url}/api/experiments", json=body, timeout=30).json()
            while httpx.get(f"{server.url}/api/experiments/{live['id']}", timeout=30).json()["status"] != "running":
                time.sleep(0.2)
            time.sleep(2.0)  # both workers busy
            out: dict[str, list[float]] = defaultdict(list)
            inside: dict[str, list[float]] = defaultdict(list)
            stop = threading.Event()
            threads = [threading.Thread(target=client, args=(server.url, live["id"], stop, args.interval, out, inside))
                       for _ in range(args.clients)]  # fmt: skip
            for t in threads:
                t.start()
            time.sleep(args.seconds)
            stop.set()
            for t in threads:
                t.join()
            detail = httpx.get(f"{server.url}/api/experiments/{live['id']}", timeout=30).json()
            print(f"{args.clients} clients, {args.seconds:.0f} s, a poll every {args.interval} s per client; "
                  f"meanwhile the experiment trained {detail['progress']['episodes_done']} episodes "
                  f"({detail['progress']['runs_running']} runs running)")  # fmt: skip
            total = sum(len(v) for v in out.values())
            print(f"{total} requests, {total / args.seconds:.0f} per second")
            print("at the client (what a user waits for):")
            for name, times in out.items():
                print(f"  {name:<32} {stats_ms(times)}")
            print("in the server (Server-Timing: from request to response start):")
            for name, times in inside.items():
                print(f"  {name:<32} {stats_ms(times)}")
        finally:
            server.close()


if __name__ == "__main__":
    main()

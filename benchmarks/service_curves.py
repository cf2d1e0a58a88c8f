"""How fast /api/experiments/{id}/curves answers for 4 learners x 40 runs x 2000 episodes (target: < 100 ms median).

Stores a synthetic experiment of that size (see service_common.populate), starts `evonav serve` on it, and
times the endpoint over HTTP, one request at a time, for the variants a dashboard asks for. Also times the
same work in-process (query + aggregation + JSON) to show where the time goes. Prints, never asserts.

    .venv/bin/python benchmarks/service_curves.py [--runs 40] [--episodes 2000] [--requests 30]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import httpx
import orjson
from service_common import Server, populate, stats_ms

from server.db.engine import Database
from server.services import curves, experiments

VARIANTS = {
    "every episode (8000 points)": {},
    "points=500": {"points": 500},
    "points=500, per-run values": {"points": 500, "runs": "true"},
    "every episode, CSV": {"format": "csv"},
    "evaluations": None,
}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=40)
    p.add_argument("--episodes", type=int, default=2000)
    p.add_argument("--requests", type=int, default=30)
    args = p.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp)
        took = populate(data, runs=args.runs, episodes=args.episodes)
        points = 4 * args.runs * args.episodes
        size = (data / "evonav.db").stat().st_size / 1e6
        print(f"stored {points} curve points in {took:.1f} s ({points / took:,.0f} points/s), database {size:.1f} MB")

        db = Database(f"sqlite:///{(data / 'evonav.db').resolve()}")
        times = []
        for _ in range(args.requests):
            t0 = time.perf_counter()
            with db.read() as s:
                result = curves.learning_curves(s, experiments.get(s, 1), "objective", None, False)
                orjson.dumps(result, option=orjson.OPT_SERIALIZE_NUMPY)
            times.append(time.perf_counter() - t0)
        print(f"in-process, every episode:        {stats_ms(times)}")
        db.dispose()

        server = Server(data, workers=1)
        try:
            with httpx.Client(base_url=server.url, timeout=30) as client:
                for name, params in VARIANTS.items():
                    path = "/api/experiments/1/evaluations" if params is None else "/api/experiments/1/curves"
                    client.get(path, params=params or {})  # warm
                    times = []
                    for _ in range(args.requests):
                        t0 = time.perf_counter()
                        r = client.get(path, params=params or {})
                        times.append(time.perf_counter() - t0)
                        assert r.status_code == 200, r.text
                    print(f"HTTP {name:<30} {stats_ms(times)}   {len(r.content) / 1e3:,.0f} kB")
        finally:
            server.close()


if __name__ == "__main__":
    main()

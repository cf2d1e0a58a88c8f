"""What an episode export costs: the JSON trajectory and the self-contained HTML replay, size and time.

In-process, no server: a neuro-evolution run trains a few episodes on `dense-noise`, and its longest one is
exported both ways (the same code the download routes run).

    .venv/bin/python benchmarks/live_export.py --episodes 20 --repeats 5
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

from learners.running.training import Run, RunSpec
from server.live.episodes import Caption, Recording
from server.live.exports import Exporter
from sim.presets import load_preset


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    spec = RunSpec(learner="neuroevolution", scenario=load_preset("dense-noise"), episodes=args.episodes, seed=0)
    run = Run(spec)
    longest = None
    while not run.done:
        run.step(record=True)
        if longest is None or run.last_result.steps > longest.steps:
            longest = run.last_result
    rec = Recording(Caption("episode", 1, "bench", "neuroevolution", "neuroevolution", 1, 0, 0),
                    spec.scenario, run.sim.platform, longest.summary(), longest.trajectory)  # fmt: skip
    exporter = Exporter()
    try:
        html_s, json_s = [], []
        for _ in range(args.repeats):
            t = time.perf_counter()
            page = exporter.html(rec)
            html_s.append(time.perf_counter() - t)
            t = time.perf_counter()
            body = json.dumps(rec.as_json(), separators=(",", ":"))
            json_s.append(time.perf_counter() - t)
    finally:
        exporter.stop()
    print(f"episode of {rec.steps} steps ({rec.steps * rec.trajectory.dt:.0f} s)")
    print(f"HTML replay: {len(page) / 1e6:.2f} MB, median {1000 * statistics.median(html_s):.0f} ms")
    print(f"JSON trajectory: {len(body) / 1e6:.2f} MB, median {1000 * statistics.median(json_s):.0f} ms")


if __name__ == "__main__":
    main()

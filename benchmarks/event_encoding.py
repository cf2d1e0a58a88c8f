"""What a run's events cost on their way to the server: pickling the typed events against the dicts they replaced.

Every event a worker sends crosses a pipe (or Ray) pickled. The events were plain dicts; they are typed
dataclasses now (server/executor/events.py). This trains a real run, collects its events, and times pickle
dumps + loads of every one of them, typed and as the dicts of before (the same content: asdict of each point
and replay), per episode of training; and sets that against the time an episode takes to train. Targets, set
before measuring: the encoding stays under 1% of the training time, and the typed events cost no more than the
dicts did (ratio <= 1.1). Medians of --repeats. Prints, never asserts. (CurvePoints pickles its points as
tuples, learners/running/events.py: as slotted dataclasses they cost 8x the dicts.)

    .venv/bin/python benchmarks/event_encoding.py [--learner neuroevolution] [--episodes 300] [--repeats 7]
"""

from __future__ import annotations

import argparse
import pickle
import statistics
import time
from dataclasses import asdict

from learners.running.events import Checkpoint, CurvePoints, Done, EvaluationPoint, TrainingEvent
from learners.running.training import RunSpec, execute
from sim.presets import load_preset


def as_dict(event: TrainingEvent) -> dict:
    """The dict an event was before it had a type (learners/running/training.py before the typed events)."""
    if isinstance(event, CurvePoints):
        replays = [{"episode": r.episode, "network": r.network, "rng": r.rng} for r in event.replays]
        return {"type": "curve", "points": [asdict(p) for p in event.points], "replays": replays}
    if isinstance(event, EvaluationPoint):
        return {"type": "evaluation", **asdict(event)}
    if isinstance(event, Checkpoint):
        return {"type": "checkpoint", "episode": event.episode, "state": event.state}
    assert isinstance(event, Done)
    network = None if event.network is None else {"architecture": event.network.architecture,
                                                  "params": event.network.params}  # fmt: skip
    return {"type": "done", "episodes": event.episodes, "network": network}


def round_trip_s(events: list) -> float:
    t = time.perf_counter()
    for e in events:
        pickle.loads(pickle.dumps(e, protocol=pickle.HIGHEST_PROTOCOL))
    return time.perf_counter() - t


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--learner", default="neuroevolution")
    p.add_argument("--episodes", type=int, default=300)
    p.add_argument("--repeats", type=int, default=7)
    args = p.parse_args()

    spec = RunSpec(learner=args.learner, scenario=load_preset("dense"), episodes=args.episodes, seed=0)
    typed: list[TrainingEvent] = []
    t = time.perf_counter()
    execute(spec, typed.append)
    train_s = time.perf_counter() - t
    dicts = [as_dict(e) for e in typed]
    typed_s = statistics.median(round_trip_s(typed) for _ in range(args.repeats))
    dict_s = statistics.median(round_trip_s(dicts) for _ in range(args.repeats))
    size = sum(len(pickle.dumps(e, protocol=pickle.HIGHEST_PROTOCOL)) for e in typed)
    size_dicts = sum(len(pickle.dumps(e, protocol=pickle.HIGHEST_PROTOCOL)) for e in dicts)
    n = args.episodes
    print(f"{args.learner} on dense, {n} episodes ({len(typed)} events), median of {args.repeats} round trips")
    print(f"  training          {train_s / n * 1e3:8.3f} ms per episode")
    print(f"  typed events      {typed_s / n * 1e6:8.1f} us per episode   {size / n:7.0f} bytes per episode")
    print(f"  dicts (before)    {dict_s / n * 1e6:8.1f} us per episode   {size_dicts / n:7.0f} bytes per episode")
    print(f"  typed / dicts     {typed_s / dict_s:8.3f}   share of the training time: {typed_s / train_s:.3%}")


if __name__ == "__main__":
    main()

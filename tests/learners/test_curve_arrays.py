"""Curve points as arrays (learners/running/curve_arrays.py): exactly what execute reported, for every learner."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from learners.running.curve_arrays import RNG_DTYPE, CurveArrays, pack_rng, unpack_rng
from learners.running.events import CurvePoints, EpisodePoint, EpisodeReplay
from learners.running.training import RunSpec, execute
from sim.presets import load_preset


def reported(kind: str) -> list[CurvePoints]:
    spec = RunSpec(learner=kind, scenario=load_preset("dense"), episodes=40, seed=5, eval_every=0)
    events: list = []
    execute(spec, events.append, batch=7)
    return [e for e in events if isinstance(e, CurvePoints)]


@pytest.mark.parametrize("kind", ["random", "rule-based", "neuroevolution", "policy-gradient"])
def test_arrays_give_back_every_point_and_replay_exactly(kind: str) -> None:
    batches = reported(kind)
    arrays = pickle.loads(pickle.dumps(CurveArrays.of(batches)))  # as they travel
    points = [p for b in batches for p in b.points]
    replays = [r for b in batches for r in b.replays]
    assert repr(arrays.points) == repr(tuple(points))  # repr: NaN (no SPL) equals NaN, floats to the last bit
    assert arrays.replays == tuple(replays)
    assert arrays.episodes.tolist() == list(range(40))
    halves = CurveArrays.concat([CurveArrays.of(batches[:2]), CurveArrays.of(batches[2:])])
    assert repr(halves.points) == repr(tuple(points)) and halves.replays == tuple(replays)


def test_a_generator_state_packs_into_40_bytes_and_back_exactly() -> None:
    for seed in range(20):
        g = np.random.default_rng(seed)
        g.integers(0, 10, size=seed, dtype=np.uint32)  # odd counts leave a cached 32-bit half
        state = g.bit_generator.state
        record = np.array([pack_rng(state)], dtype=RNG_DTYPE)
        assert record.itemsize == 40 and unpack_rng(record[0]) == state


def test_concatenating_parts_with_and_without_networks_and_generators_keeps_each_row() -> None:
    def part(first: int, network: bool, rng: bool) -> CurveArrays:
        pts = tuple(EpisodePoint(e, 1.0, True, 1.0, 1.0, 0.0, 0.0) for e in range(first, first + 3))
        reps = tuple(
            EpisodeReplay(e, [float(e)] * 4 if network else None,
                          np.random.default_rng(e).bit_generator.state if rng else None)
            for e in range(first, first + 3)
        )  # fmt: skip
        return CurveArrays.of([CurvePoints(pts, reps)])

    parts = [part(0, True, False), part(3, False, True), part(6, False, False)]
    whole = CurveArrays.concat(parts)
    assert whole.replays == tuple(r for p in parts for r in p.replays)


def test_replays_of_other_episodes_are_refused() -> None:
    pts = (EpisodePoint(0, 1.0, True, 1.0, 1.0, 0.0, 0.0),)
    with pytest.raises(ValueError, match="replays must be of its points' episodes"):
        CurveArrays.of([CurvePoints(pts, (EpisodeReplay(1, None, None),))])

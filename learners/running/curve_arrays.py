"""Curve points and their replays as arrays: the form the service's workers send them in and the server stores.

`execute` reports a `CurvePoints` (learners/running/events.py) of plain objects every 25 episodes, which suits whoever
reads them one by one. The server only ever stores them, as arrays (server/db/curve_store.py, replay_store.py),
and building an object per episode on its side, only to take it apart again, was a tenth of its CPU. So the
service's workers turn a run of consecutive `CurvePoints` into one `CurveArrays` before sending it.

A replay's generator state (numpy's PCG64, every learner's `default_rng`) packs into 40 bytes, `RNG_DTYPE`: its
128-bit state and increment as two little-endian 64-bit halves each, low half first, then `has_uint32` and
`uinteger`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields
from operator import attrgetter
from typing import Any

import numpy as np

from learners.running.events import CurvePoints, EpisodePoint, EpisodeReplay

POINT_FIELDS = tuple(f.name for f in fields(EpisodePoint))  # "episode", then the curve's metrics
_POINT = attrgetter(*POINT_FIELDS)

STORED, HAS_NETWORK, HAS_RNG = 1, 2, 4  # a replay's flag bits
RNG_DTYPE = np.dtype([("state", "<u8", (2,)), ("inc", "<u8", (2,)), ("has_uint32", "<u4"), ("uinteger", "<u4")])
BIT_GENERATOR = "PCG64"
_LOW = (1 << 64) - 1


def pack_rng(state: dict[str, Any]) -> tuple[Any, ...]:
    """A PCG64 state dict (`Generator.bit_generator.state`) as one RNG_DTYPE record."""
    if state.get("bit_generator") != BIT_GENERATOR:
        raise ValueError(f"cannot store a {state.get('bit_generator')!r} generator's state; only {BIT_GENERATOR}")
    s, inc = state["state"]["state"], state["state"]["inc"]
    return (s & _LOW, s >> 64), (inc & _LOW, inc >> 64), state["has_uint32"], state["uinteger"]


def unpack_rng(record: np.void) -> dict[str, Any]:
    state = (int(record["state"][1]) << 64) | int(record["state"][0])
    inc = (int(record["inc"][1]) << 64) | int(record["inc"][0])
    return {
        "bit_generator": BIT_GENERATOR,
        "state": {"state": state, "inc": inc},
        "has_uint32": int(record["has_uint32"]),
        "uinteger": int(record["uinteger"]),
    }


@dataclass(frozen=True, slots=True)
class CurveArrays:
    """Curve points and the replays of the same episodes, a row each.

    `values`: (n, len(POINT_FIELDS)) float64 in POINT_FIELDS' order (`reached` as 0 or 1). `flags`: a replay's
    STORED | HAS_NETWORK | HAS_RNG (0: the point came without a replay). `networks`: (n, parameters) float64,
    zeros where a replay has none (None: no replay has one); `rngs`: RNG_DTYPE, zeros where a replay has none
    (None: no replay has one).

    `points` and `replays` give them back as `CurvePoints` holds them, for a reader that wants objects.
    """

    values: np.ndarray
    flags: np.ndarray
    networks: np.ndarray | None
    rngs: np.ndarray | None

    @property
    def episodes(self) -> np.ndarray:
        return self.values[:, 0].astype(np.int64)

    @classmethod
    def of(cls, batches: Sequence[CurvePoints]) -> CurveArrays:
        """The points and replays of `batches`, a row per point (a point without a replay: flags 0)."""
        points = [p for b in batches for p in b.points]
        values = np.array([_POINT(p) for p in points], dtype=np.float64).reshape(-1, len(POINT_FIELDS))
        replays = [r for b in batches for r in b.replays]
        if len(replays) == len(points) and all(r.episode == p.episode for r, p in zip(replays, points, strict=True)):
            return cls(values, *replay_arrays(replays))  # what execute sends: a replay for every point, in order
        rows = {p.episode: i for i, p in enumerate(points)}
        if any(r.episode not in rows for r in replays):
            raise ValueError("a CurvePoints' replays must be of its points' episodes")
        at = [rows[r.episode] for r in replays]
        return cls(values, *(_spread(a, at, len(points)) for a in replay_arrays(replays)))

    @classmethod
    def concat(cls, parts: Sequence[CurveArrays]) -> CurveArrays:
        if len(parts) == 1:
            return parts[0]
        n = [len(p.flags) for p in parts]
        sizes = {p.networks.shape[1] for p in parts if p.networks is not None}
        if len(sizes) > 1:
            raise ValueError(f"a run's networks must all have as many parameters; these have {sorted(sizes)}")
        networks = None
        if sizes:
            (size,) = sizes
            networks = np.concatenate(
                [np.zeros((k, size)) if p.networks is None else p.networks for p, k in zip(parts, n, strict=True)]
            )
        rngs = None
        if any(p.rngs is not None for p in parts):
            rngs = np.concatenate(
                [np.zeros(k, RNG_DTYPE) if p.rngs is None else p.rngs for p, k in zip(parts, n, strict=True)]
            )
        return cls(np.concatenate([p.values for p in parts]), np.concatenate([p.flags for p in parts]), networks, rngs)

    @property
    def points(self) -> tuple[EpisodePoint, ...]:
        return tuple(
            EpisodePoint(int(episode), objective, bool(reached), *rest)
            for episode, objective, reached, *rest in self.values.tolist()
        )

    @property
    def replays(self) -> tuple[EpisodeReplay, ...]:
        rows = np.flatnonzero(self.flags & STORED).tolist()
        episodes = self.episodes
        return tuple(replay_at(int(episodes[i]), self.flags, self.networks, self.rngs, i) for i in rows)


def replay_arrays(replays: Sequence[EpisodeReplay]) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """The flags, networks and generator states of `replays`, a row each (see CurveArrays)."""
    flags = np.array(
        [
            STORED | (HAS_NETWORK if r.network is not None else 0) | (HAS_RNG if r.rng is not None else 0)
            for r in replays
        ],
        dtype=np.uint8,
    )
    networks = None
    with_network = [(i, r.network) for i, r in enumerate(replays) if r.network is not None]
    if with_network:
        if len(sizes := {len(n) for _, n in with_network}) > 1:
            raise ValueError(f"a run's networks must all have as many parameters; these have {sorted(sizes)}")
        networks = np.zeros((len(replays), sizes.pop()))
        networks[[i for i, _ in with_network]] = [n for _, n in with_network]
    rngs = None
    with_rng = [(i, pack_rng(r.rng)) for i, r in enumerate(replays) if r.rng is not None]
    if with_rng:
        rngs = np.zeros(len(replays), RNG_DTYPE)
        rngs[[i for i, _ in with_rng]] = np.array([p for _, p in with_rng], dtype=RNG_DTYPE)
    return flags, networks, rngs


def latest_rows(episodes: np.ndarray) -> np.ndarray:
    """The rows to keep of `episodes` when a later row of an episode replaces an earlier one: each episode's last,
    in episode order."""
    _, last = np.unique(episodes[::-1], return_index=True)  # np.unique finds each one's first in reverse
    return len(episodes) - 1 - last


def _spread(rows: np.ndarray | None, at: list[int], n: int) -> np.ndarray | None:
    """`rows` placed at rows `at` of n, zeros elsewhere (None stays None)."""
    if rows is None:
        return None
    out = np.zeros((n, *rows.shape[1:]), rows.dtype)
    out[at] = rows
    return out


def replay_at(
    episode: int, flags: np.ndarray, networks: np.ndarray | None, rngs: np.ndarray | None, i: int
) -> EpisodeReplay:
    """Row `i`'s replay, as `execute` reported it."""
    flag = int(flags[i])
    network = networks[i].tolist() if flag & HAS_NETWORK and networks is not None else None
    rng = unpack_rng(rngs[i]) if flag & HAS_RNG and rngs is not None else None
    return EpisodeReplay(episode, network, rng)

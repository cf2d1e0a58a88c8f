"""REST for replays and exports: any stored episode, or a stored network on any preset and platform.

    GET /api/runs/{run}/episodes/{k}                 what drove episode k (seed, noise, network) and links
    GET /api/runs/{run}/episodes/{k}/trajectory.json the episode step by step (JSON download)
    GET /api/runs/{run}/episodes/{k}/replay.html     a self-contained HTML replay (download)
    GET /api/networks/{id}/replay?preset=&platform=&obstacles=&seed=&format=json|html
    GET /api/live                                    viewers, watched runs, frames offered and dropped

The viewer pages are /viser/run/{run}/episode/{k}/ and /viser/network/{id}/preset/{p}/... (targets.py).
"""

from __future__ import annotations

import json
import re
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Path, Query, Request, Response
from pydantic import BaseModel, Field, create_model

from server.deps import DatabaseDep
from server.errors import InvalidInput
from server.live import episodes
from server.live.episodes import Recording
from server.live.targets import BadTarget, Target, preset_parameters_of
from server.schemas.common import INVALID, NOT_FOUND
from sim.platform import PLATFORMS
from sim.presets import PRESETS, preset_parameters

router = APIRouter(tags=["live"], responses={**NOT_FOUND, **INVALID})

RunId = Annotated[int, Path(ge=1, le=2**62, description="the run's id")]
Episode = Annotated[int, Path(ge=0, le=1_000_000, description="the episode, from 0")]
NetworkId = Annotated[int, Path(ge=1, le=2**62, description="the network's id")]
FILE = {200: {"description": "the file, as an attachment", "content": {"application/json": {}, "text/html": {}}}}


def _preset_query() -> type[BaseModel]:
    """Every preset parameter as an optional query parameter, typed and bounded by the preset that takes it."""
    fields: dict[str, Any] = {}
    for name, presets in preset_parameters().items():
        field = presets[0].Parameters.model_fields[name]
        takes = ", ".join(p.name for p in presets)
        typed = Annotated[field.annotation, *field.metadata] if len(presets) == 1 else field.annotation
        fields[name] = (typed | None, Field(None, description=f"{field.description} (the {takes} preset)"))
    return create_model("PresetParametersQuery", **fields)


PresetQuery = _preset_query()


def _episode(db: DatabaseDep, run_id: int, episode: int) -> Recording:
    with db.read() as s:
        ctx = episodes.run_context(s, run_id)
        replay = episodes.stored_replay(s, run_id, episode)
    return episodes.replay_episode(ctx, replay)


def _stem(rec: Recording) -> str:
    c = rec.caption
    name = re.sub(r"[^a-z0-9]+", "-", (c.experiment or "episode").lower()).strip("-")[:40] or "episode"
    if c.network_id is not None:
        return f"{name}-network{c.network_id}-{rec.scenario.name}-{rec.platform.name}"
    return f"{name}-{c.learner}-run{c.run_index or 0:02d}-episode{c.episode}"


def _file(request: Request, rec: Recording, fmt: str) -> Response:
    if fmt == "html":
        body, media, ext = request.app.state.exporter.html(rec).encode(), "text/html; charset=utf-8", "html"
    else:
        # The standard library's encoder: a generator state holds 128-bit integers, beyond orjson's 64.
        body, media, ext = json.dumps(rec.as_json(), separators=(",", ":")).encode(), "application/json", "json"
    return Response(
        body, media_type=media, headers={"Content-Disposition": f'attachment; filename="{_stem(rec)}.{ext}"'}
    )


@router.get("/runs/{run_id}/episodes/{episode}", summary="A stored episode")
def episode_info(run_id: RunId, episode: Episode, db: DatabaseDep) -> dict[str, Any]:
    """What drove an episode beyond its run's seed, and where to watch or download it. Every learner's episodes
    are stored as they train: the network that drove each (41 numbers for a 2-10-1 network) and, for policies
    that draw while driving, the generator's state, so the start, the noise and every choice come out the same.
    """
    with db.read() as s:
        ctx = episodes.run_context(s, run_id)
        replay = episodes.stored_replay(s, run_id, episode)
    base = f"/api/runs/{run_id}/episodes/{episode}"
    return {
        "run_id": run_id,
        "experiment_id": ctx.experiment.id,
        "learner": ctx.run.learner,
        "run_index": ctx.run.run_index,
        "episode": episode,
        "seed": ctx.spec.seed,
        "noise_level": ctx.spec.noise_level_at(episode),
        "stage": ctx.spec.stage_of(episode) if ctx.spec.stages is not None else None,
        "network": replay.network,
        "stochastic": replay.rng is not None,
        "viewer": f"/viser/run/{run_id}/episode/{episode}/",
        "downloads": {"json": f"{base}/trajectory.json", "html": f"{base}/replay.html"},
    }


@router.get("/runs/{run_id}/episodes/{episode}/trajectory.json", summary="Download an episode (JSON)", responses=FILE)
def episode_json(run_id: RunId, episode: Episode, db: DatabaseDep, request: Request) -> Response:
    """The episode replayed exactly, step by step: true and estimated poses, sonar as measured, the 360 path
    qualities, the chosen path and speed, recovery and contact; with its world and its result."""
    return _file(request, _episode(db, run_id, episode), "json")


@router.get(
    "/runs/{run_id}/episodes/{episode}/replay.html", summary="Download an episode (HTML replay)", responses=FILE
)
def episode_html(run_id: RunId, episode: Episode, db: DatabaseDep, request: Request) -> Response:
    """A single HTML file that replays the episode in 3D in any browser, offline (viser's own player)."""
    return _file(request, _episode(db, run_id, episode), "html")


@router.get("/networks/{network_id}/replay", summary="Drive a network on any preset and platform", responses=FILE)
def network_replay(
    network_id: NetworkId,
    db: DatabaseDep,
    request: Request,
    own: Annotated[PresetQuery, Query()],  # type: ignore[valid-type]
    preset: Annotated[Literal[tuple(PRESETS)] | None, Query(description="default: the world it was trained in")] = None,  # type: ignore[valid-type]
    platform: Annotated[Literal[tuple(sorted(PLATFORMS))] | None, Query(description="default: the world's own")] = None,  # type: ignore[valid-type]
    seed: Annotated[int, Query(ge=0, lt=2**32, description="draws the start and the noise")] = 0,
    fmt: Annotated[Literal["json", "html"], Query(alias="format")] = "json",
) -> Response:
    """One episode of a stored network, greedily, from a start drawn with `seed`: a network trained on
    `compact` driving `pioneer-3dx` in `lab` is the paper's transfer test. A preset's own parameters (GET
    /api/presets) go beside it, e.g. `preset=density&obstacles=10`."""
    given = own.model_dump(exclude_none=True)
    try:
        parameters = preset_parameters_of(preset, given)
    except BadTarget as e:
        name = str(e).split(":", 1)[0]
        raise InvalidInput.at(("query", name), str(e)) from None
    target = Target(
        "network", network_id=network_id, preset=preset, platform=platform, parameters=parameters, seed=seed
    )
    with db.read() as s:
        rec = episodes.replay_network(s, target)
    return _file(request, rec, fmt)


@router.get("/live", summary="The live view's state")
def live_state(request: Request) -> dict[str, Any]:
    """How many viewers are connected, which runs are watched, and how many frames arrived and were dropped
    (a newer episode replaced one no viewer had taken yet: watching never makes training wait)."""
    live, hub = request.app.state.live, request.app.state.frames
    return {
        "viewers": live.sessions,
        "watched_runs": sorted(hub.watched),
        "frames": hub.offered,
        "dropped": hub.dropped,
    }

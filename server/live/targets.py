"""What a viewer watches, named by the path after /viser/ (the page) or /viser (its websocket).

The viser client connects to its own page's address, so the page `/viser/run/5/` talks to the websocket
`/viser/run/5`: the path is how a browser says what it wants, and it survives a reload. Pairs of segments:

    (nothing)                                     the newest run that is training, or waits for one
    run/<run id>                                  watch a run: live while it trains, its last episode after
    run/<run id>/episode/<k>                      replay episode k of a run exactly (network, start, noise)
    network/<id>[/preset/<p>][/platform/<q>][/obstacles/<n>][/seed/<s>]
                                                  drive a stored network on any preset and platform
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from sim.platform import PLATFORMS
from sim.presets import MAX_DENSITY, PRESETS

MAX_ID = 2**62

Kind = Literal["latest", "run", "episode", "network"]


class BadTarget(ValueError):
    """A path that names nothing watchable; the message says what is allowed."""


@dataclass(frozen=True)
class Target:
    kind: Kind
    run_id: int | None = None
    episode: int | None = None
    network_id: int | None = None
    preset: str | None = None
    platform: str | None = None
    obstacles: int | None = None
    seed: int = 0

    def path(self) -> str:
        """The canonical path (no leading or trailing slash)."""
        if self.kind == "latest":
            return ""
        if self.kind == "run":
            return f"run/{self.run_id}"
        if self.kind == "episode":
            return f"run/{self.run_id}/episode/{self.episode}"
        parts = [f"network/{self.network_id}"]
        for key in ("preset", "platform", "obstacles"):
            value = getattr(self, key)
            if value is not None:
                parts.append(f"{key}/{value}")
        parts.append(f"seed/{self.seed}")
        return "/".join(parts)


def _int(key: str, text: str, low: int = 0, high: int = MAX_ID) -> int:
    if not text.isdigit() or not low <= int(text) <= high:
        raise BadTarget(f"{key}: {text!r} is not an integer from {low} to {high}")
    return int(text)


def parse(path: str) -> Target:
    """The target a path names; BadTarget (with what is allowed) for anything else."""
    segments = [s for s in path.split("?", 1)[0].split("/") if s]
    if not segments:
        return Target("latest")
    if len(segments) % 2:
        raise BadTarget(f"{'/'.join(segments)!r}: expected pairs of name/value segments (e.g. run/5/episode/12)")
    pairs = list(zip(segments[::2], segments[1::2], strict=True))
    keys = [k for k, _ in pairs]
    values = dict(pairs)
    if len(set(keys)) != len(keys):
        raise BadTarget(f"{'/'.join(segments)!r}: a name appears twice")
    if keys[0] == "run":
        allowed = {"run", "episode"}
        if set(keys) - allowed:
            raise BadTarget(f"run: unknown {sorted(set(keys) - allowed)}; allowed after run: episode")
        run_id = _int("run", values["run"], 1)
        if "episode" in values:
            return Target("episode", run_id=run_id, episode=_int("episode", values["episode"], 0, 1_000_000))
        return Target("run", run_id=run_id)
    if keys[0] == "network":
        allowed = {"network", "preset", "platform", "obstacles", "seed"}
        if set(keys) - allowed:
            raise BadTarget(
                f"network: unknown {sorted(set(keys) - allowed)}; allowed: preset, platform, obstacles, seed"
            )
        preset = values.get("preset")
        if preset is not None and preset not in PRESETS:
            raise BadTarget(f"preset: unknown preset {preset!r}; allowed: {', '.join(PRESETS)}")
        platform = values.get("platform")
        if platform is not None and platform not in PLATFORMS:
            raise BadTarget(f"platform: unknown platform {platform!r}; allowed: {', '.join(sorted(PLATFORMS))}")
        obstacles = None
        if "obstacles" in values:
            if preset != "density":
                raise BadTarget("obstacles: only the density preset takes a number of obstacles")
            obstacles = _int("obstacles", values["obstacles"], 0, MAX_DENSITY)
        return Target(
            "network",
            network_id=_int("network", values["network"], 1),
            preset=preset,
            platform=platform,
            obstacles=obstacles,
            seed=_int("seed", values.get("seed", "0"), 0, 2**32 - 1),
        )
    raise BadTarget(f"{keys[0]!r}: a live view watches run/<id>[/episode/<k>] or network/<id>[/preset/<name>...]")

"""What a viewer watches, named by the path after /viser/ (the page) or /viser (its websocket).

The viser client connects to its own page's address, so the page `/viser/run/5/` talks to the websocket
`/viser/run/5`: the path is how a browser says what it wants, and it survives a reload. Pairs of segments:

    (nothing)                                     the newest run that is training, or waits for one
    run/<run id>                                  watch a run: live while it trains, its last episode after
    run/<run id>/episode/<k>                      replay episode k of a run exactly (network, start, noise)
    network/<id>[/preset/<p>[/<parameter>/<value>...]][/platform/<q>][/seed/<s>]
                                                  drive a stored network on any preset and platform; a preset's
                                                  own parameters follow it (density: obstacles/<n>)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

from sim.platform import PLATFORMS
from sim.presets import PRESETS, PresetParameterError, preset_parameters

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
    parameters: tuple[tuple[str, Any], ...] = ()  # the preset's own, in its parameter model's order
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
        if self.preset is not None:
            parts.append(f"preset/{self.preset}")
        parts += [f"{name}/{value}" for name, value in self.parameters]
        if self.platform is not None:
            parts.append(f"platform/{self.platform}")
        parts.append(f"seed/{self.seed}")
        return "/".join(parts)


def _int(key: str, text: str, low: int = 0, high: int = MAX_ID) -> int:
    if not text.isdigit() or not low <= int(text) <= high:
        raise BadTarget(f"{key}: {text!r} is not an integer from {low} to {high}")
    return int(text)


def preset_parameters_of(preset: str | None, given: dict[str, Any]) -> tuple[tuple[str, Any], ...]:
    """The preset's own parameters from a path or a query, checked by its parameter model (BadTarget if not)."""
    takers = preset_parameters()
    for name in given:
        if preset is None or name not in PRESETS[preset].Parameters.model_fields:
            names = ", ".join(p.name for p in takers[name])
            raise BadTarget(f"{name}: only the {names} preset takes {name}")
    if preset is None:
        return ()
    p = PRESETS[preset]
    try:
        checked = p.parameters(given)
    except PresetParameterError as e:
        name = e.problems[0][0] or ""
        raise BadTarget(f"{name}: {given.get(name)!r} is not {p.Parameters.describe(name)}") from None
    return tuple((name, getattr(checked, name)) for name in p.Parameters.model_fields if name in given)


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
        own = {"network", "preset", "platform", "seed"}
        allowed = own | set(preset_parameters())
        if set(keys) - allowed:
            takes = ", ".join(f"{name} ({'/'.join(p.name for p in ps)})" for name, ps in preset_parameters().items())
            raise BadTarget(
                f"network: unknown {sorted(set(keys) - allowed)}; allowed: preset, platform, seed"
                + (f" and a preset's own: {takes}" if takes else "")
            )
        preset = values.get("preset")
        if preset is not None and preset not in PRESETS:
            raise BadTarget(f"preset: unknown preset {preset!r}; allowed: {', '.join(PRESETS)}")
        platform = values.get("platform")
        if platform is not None and platform not in PLATFORMS:
            raise BadTarget(f"platform: unknown platform {platform!r}; allowed: {', '.join(sorted(PLATFORMS))}")
        return Target(
            "network",
            network_id=_int("network", values["network"], 1),
            preset=preset,
            platform=platform,
            parameters=preset_parameters_of(preset, {k: v for k, v in values.items() if k not in own}),
            seed=_int("seed", values.get("seed", "0"), 0, 2**32 - 1),
        )
    raise BadTarget(f"{keys[0]!r}: a live view watches run/<id>[/episode/<k>] or network/<id>[/preset/<name>...]")

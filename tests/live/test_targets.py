"""What a viewer's path names: every kind of target, and clear errors for anything else."""

from __future__ import annotations

import pytest

from server.live.targets import BadTarget, Target, parse


@pytest.mark.parametrize(
    ("path", "target"),
    [
        ("", Target("latest")),
        ("/", Target("latest")),
        ("run/5", Target("run", run_id=5)),
        ("run/5/", Target("run", run_id=5)),
        ("run/5/episode/0", Target("episode", run_id=5, episode=0)),
        ("network/3", Target("network", network_id=3)),
        (
            "network/3/preset/lab/platform/pioneer-3dx/seed/9",
            Target("network", network_id=3, preset="lab", platform="pioneer-3dx", seed=9),
        ),
        (
            "network/3/preset/density/obstacles/4",
            Target("network", network_id=3, preset="density", parameters=(("obstacles", 4),)),
        ),
    ],
)
def test_paths_name_targets_and_round_trip(path: str, target: Target) -> None:
    assert parse(path) == target
    assert parse(target.path()) == target


@pytest.mark.parametrize(
    ("path", "says"),
    [
        ("run", "pairs"),
        ("run/x", "not an integer"),
        ("run/0", "from 1"),
        ("run/5/episode/-1", "not an integer"),
        ("run/5/seed/3", "allowed after run: episode"),
        ("network/3/preset/moon", "allowed: no-obstacles"),
        ("network/3/platform/tank", "allowed: compact, pioneer-3dx"),
        ("network/3/obstacles/4", "only the density preset"),
        ("network/3/preset/density/obstacles/21", "from 0 to 20"),
        ("run/1/run/2", "appears twice"),
        ("experiment/1", "watches run/<id>"),
    ],
)
def test_anything_else_is_refused_with_what_is_allowed(path: str, says: str) -> None:
    with pytest.raises(BadTarget, match=says):
        parse(path)

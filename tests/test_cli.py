"""The `evonav` command line: `scenarios` and `simulate`, their JSON, and clean errors."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from server.cli import main
from sim import PRESETS

# The paper's experiments come first, in the paper's order; a preset added later follows them.
PRESET_NAMES = ["no-obstacles", "fence", "dense", "dense-noise", "density", "lab"]


def evonav(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "server.cli", *args], capture_output=True, text=True, timeout=120, check=False
    )


def test_simulate_json_is_one_object_with_the_episode_result() -> None:
    out = evonav("simulate", "--scenario", "dense", "--seed", "3", "--json")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.strip().splitlines()
    assert len(lines) == 1
    s = json.loads(lines[0])
    assert isinstance(s, dict)
    assert s["scenario"] == "dense" and s["seed"] == 3 and s["platform"] == "compact"
    assert isinstance(s["reached"], bool)
    for key in ("time_s", "path_length_m", "collision_time_s", "objective", "d_best_m", "t_best_s"):
        assert isinstance(s[key], float | int) and not isinstance(s[key], bool), key
        assert math.isfinite(s[key]), key
    assert isinstance(s["steps"], int)
    assert 0 < s["time_s"] <= 60.0
    assert s["time_s"] == pytest.approx(s["steps"] * 0.1)
    if not s["reached"]:
        assert s["steps"] == 600
    assert s["path_length_m"] >= 0.0
    assert 0.0 <= s["collision_time_s"] <= s["time_s"]
    assert s["objective"] <= 0.0
    # the start lies in dense's start region, and d_best is its distance to the goal circle (2.5, 4.55), r 0.25
    st = s["start"]
    assert 0.4 <= st["x"] <= 4.6 and 0.3 <= st["y"] <= 0.75
    assert s["d_best_m"] == pytest.approx(math.hypot(st["x"] - 2.5, st["y"] - 4.55) - 0.25)


def test_simulate_is_reproducible_across_processes_and_seeded() -> None:
    a = evonav("simulate", "--scenario", "fence", "--seed", "5", "--json")
    b = evonav("simulate", "--scenario", "fence", "--seed", "5", "--json")
    assert a.returncode == b.returncode == 0
    assert a.stdout == b.stdout
    assert json.loads(a.stdout)["seed"] == 5


def test_simulate_seeds_differ(capsys) -> None:
    starts = []
    for seed in ("1", "2"):
        assert main(["simulate", "--scenario", "dense", "--seed", seed, "--json"]) == 0
        starts.append(json.loads(capsys.readouterr().out)["start"])
    assert starts[0] != starts[1]


def test_simulate_text_output(capsys) -> None:
    assert main(["simulate", "--scenario", "no-obstacles", "--policy", "goal-seeking", "--seed", "0"]) == 0
    text = capsys.readouterr().out
    for word in ("no-obstacles", "compact", "goal-seeking", "reached", "path length", "collision", "objective"):
        assert word in text


def test_simulate_platform_and_obstacle_options(capsys) -> None:
    assert main(["simulate", "--scenario", "density", "--obstacles", "5", "--platform", "pioneer-3dx", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["scenario"] == "density"
    assert s["platform"] == "pioneer-3dx"


def test_simulate_noise_option_is_used(capsys) -> None:
    assert main(["simulate", "--scenario", "dense", "--seed", "2", "--noise", "0.1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["noise_level"] == 0.1
    assert main(["simulate", "--scenario", "dense-noise", "--seed", "2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["noise_level"] == 0.05  # the preset's schedule at episode 0


def test_scenarios_json_lists_every_preset() -> None:
    out = evonav("scenarios", "--json")
    assert out.returncode == 0, out.stderr
    rows = json.loads(out.stdout)
    assert isinstance(rows, list)
    names = [r["name"] for r in rows]
    assert names == list(PRESETS) and names[: len(PRESET_NAMES)] == PRESET_NAMES
    assert all(isinstance(r["summary"], str) and r["summary"] for r in rows)


def test_scenarios_text_lists_every_preset(capsys) -> None:
    assert main(["scenarios"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert [line.split()[0] for line in lines] == list(PRESETS)


def assert_clean_error(out: subprocess.CompletedProcess[str], *needles: str) -> None:
    assert out.returncode != 0
    assert out.stdout == ""
    assert "Traceback" not in out.stderr
    for needle in needles:
        assert needle in out.stderr, out.stderr


def test_an_obstacle_count_out_of_range_is_a_clean_error() -> None:
    out = evonav("simulate", "--scenario", "density", "--obstacles", "99")
    assert_clean_error(out, "evonav: error", "obstacles", "99", "0 to 20")


def test_obstacles_on_a_preset_without_them_is_a_clean_error() -> None:
    out = evonav("simulate", "--scenario", "dense", "--obstacles", "5", "--json")
    assert_clean_error(out, "evonav: error", "obstacles")


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["simulate", "--scenario", "maze"], "invalid choice"),
        (["simulate"], "--scenario"),
        (["simulate", "--scenario", "dense", "--seed", "x"], "invalid int"),
        (["simulate", "--scenario", "dense", "--platform", "roomba"], "invalid choice"),
    ],
)
def test_argument_errors_exit_non_zero_without_a_traceback(args: list[str], needle: str, capsys) -> None:
    with pytest.raises(SystemExit) as err:
        main(args)
    assert err.value.code != 0
    captured = capsys.readouterr()
    assert needle in captured.err
    assert "Traceback" not in captured.err


@pytest.mark.parametrize("level", ["-0.5", "1.5"])
def test_a_noise_level_outside_0_to_1_is_rejected(level: str, capsys) -> None:
    # A scenario's noise level must lie in [0, 1]; the command-line override should obey the same bound
    # rather than run (and report) a negative or >100% noise level.
    try:
        code = main(["simulate", "--scenario", "dense", "--noise", level, "--json"])
    except SystemExit as e:  # argparse rejecting it is fine too
        code = e.code
    captured = capsys.readouterr()
    assert code != 0, f"--noise {level} was accepted: {captured.out[:200]}"
    assert "noise" in captured.err

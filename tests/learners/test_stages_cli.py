"""`evonav train --stage ...`, `--stages FILE` and `evonav transfer`, through real worker processes."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import pytest

from server.cli import main


def _evonav(*args: str, timeout: float = 240) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "server.cli", *args], capture_output=True, text=True, timeout=timeout)


def test_train_in_stages_writes_each_episodes_stage_and_a_stages_file_is_the_same(tmp_path):
    stages = ["--stage", "episodes=8,preset=density,obstacles=3", "--stage",
              "episodes=6,preset=dense,platform=pioneer-3dx,fitness=reset"]  # fmt: skip
    common = ["--learners", "neuroevolution", "--runs", "2", "--workers", "2", "--seed", "3", "--quiet"]
    p = _evonav("train", *stages, *common, "--out", str(tmp_path / "flags"))
    assert p.returncode == 0, p.stderr
    assert "8 episodes in density then 6 episodes in dense" in p.stdout
    rows = list(csv.DictReader((tmp_path / "flags" / "curves.csv").open()))
    assert [int(r["stage"]) for r in rows if r["run"] == "0"] == [0] * 8 + [1] * 6
    summary = json.loads((tmp_path / "flags" / "summary.json").read_text())
    assert [s["first_episode"] for s in summary["stages"]] == [0, 8] and summary["episodes"] == 14
    assert summary["stages"][1]["scenario"]["platform"] == "pioneer-3dx" and summary["stages"][1]["fitness"] == "reset"

    file = tmp_path / "stages.json"
    file.write_text(json.dumps([
        {"episodes": 8, "scenario": {"preset": "density", "parameters": {"obstacles": 3}}},
        {"episodes": 6, "scenario": {"preset": "dense", "platform": "pioneer-3dx"}, "fitness": "reset"},
    ]))  # fmt: skip
    p = _evonav("train", "--stages", str(file), *common, "--out", str(tmp_path / "file"))
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "file" / "curves.csv").read_text() == (tmp_path / "flags" / "curves.csv").read_text()


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["--stage", "episodes=5,preset=density,obstacles=50"], "stage 1: scenario.parameters.obstacles"),
        (["--stage", "episodes=5,preset=maze"], "stage 1: scenario.preset"),
        (
            ["--stage", "episodes=5,preset=dense", "--stage", "preset=dense"],
            "--stage 2 ('preset=dense') has no episodes",
        ),
        (
            ["--stage", "episodes=5,preset=dense", "--stage", "episodes=5,preset=dense,fitness=forget"],
            "stage 2: fitness",
        ),
        (["--stage", "episodes,preset=dense"], "is not KEY=VALUE"),
        (["--stage", "episodes=5,preset=dense", "--scenario", "dense"], "replace --scenario and --episodes"),
        ([], "give --scenario NAME"),
    ],
)
def test_bad_stages_are_clean_errors_naming_the_stage(tmp_path, capsys, args, says):
    # In-process: every one of these is refused before a worker starts (main prints the error, returns 2).
    assert main(["train", *args, "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("evonav: error:") and says in err, err
    assert not (tmp_path / "x").exists()


def test_transfer_reports_staged_against_from_scratch(tmp_path):
    stages = ["--stage", "episodes=10,preset=no-obstacles", "--stage", "episodes=20,preset=dense"]
    p = _evonav("transfer", *stages, "--scratch-episodes", "20", "--runs", "2", "--workers", "2", "--quiet",
                "--out", str(tmp_path))  # fmt: skip
    assert p.returncode == 0, p.stderr
    report = json.loads((tmp_path / "report.json").read_text())["learners"]["neuroevolution"]
    assert (report["target_episodes"], report["scratch_episodes"], report["source_episodes"]) == (20, 20, 10)
    staged = list(csv.DictReader((tmp_path / "staged" / "curves.csv").open()))
    finals = [float(r["objective"]) for r in staged if int(r["episode"]) >= 28]  # the last 10% of the target 20
    assert report["final_performance"]["staged"]["mean"] == pytest.approx(sum(finals) / len(finals))
    # At 2 runs of 20 episodes learning from scratch may or may not be shown; the report says which it is.
    if report["threshold"]["meaningful"]:
        assert "episodes to threshold, staged" in p.stdout
    else:
        assert "episodes to threshold: not meaningful: learning from scratch is not shown" in p.stdout
    both = ["--preset", "noise", "--stage", "episodes=3,preset=dense"]
    assert main(["transfer", *both, "--out", str(tmp_path / "y")]) == 2

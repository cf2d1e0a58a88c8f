"""`evonav study`: a sweep without the service, through real worker processes: results.csv, summary.json and the
figures; resumable after a kill, to exactly the runs an uninterrupted study makes; bad studies refused."""

from __future__ import annotations

import contextlib
import csv
import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
from gates import Gate

from server.cli.study import parse_values

STUDY = ["study", "--scenario", "density", "--learners", "rule-based,ne=neuroevolution", "--seed", "1",
         "--eval-every", "10", "--workers", "2", "--quiet"]  # fmt: skip


def _evonav(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "server.cli", *args], capture_output=True, text=True, timeout=timeout)


def test_a_study_writes_results_summary_and_figures(tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    args = [*STUDY, "--axis", "scenario.parameters.obstacles=0,5", "--runs", "2", "--episodes", "20", "--out", str(out)]
    p = _evonav(*args)
    assert p.returncode == 0, p.stderr
    assert "2 points, 8 runs" in p.stdout and "95% CI" in p.stdout

    rows = list(csv.DictReader((out / "results.csv").open()))
    assert [(r["scenario.parameters.obstacles"], r["learner"]) for r in rows] == [
        ("0", "rule-based"), ("0", "ne"), ("5", "rule-based"), ("5", "ne")
    ]  # fmt: skip
    for r in rows:
        assert r["n"] == r["runs"] == "2" and r["experiment_id"] == ""
        assert float(r["ci95_low"]) <= float(r["mean"]) <= float(r["ci95_high"])
        assert r["mean"] == r["final_performance_mean"] and r["greedy_success_rate_n"] == "2"

    summary = json.loads((out / "summary.json").read_text())
    assert summary["runs"] == 8 and summary["episodes"] == 160
    assert [p["values"] for p in summary["points"]] == [
        {"scenario.parameters.obstacles": 0},
        {"scenario.parameters.obstacles": 5},
    ]
    (comparison,) = summary["comparisons"]
    assert (comparison["a"], comparison["b"]) == ("rule-based", "ne") and sum(comparison["counts"].values()) == 2
    for stem in ("final_performance", "success_rate", "collision_time_s", "spl", "curves"):
        for ext in (".png", ".svg"):
            assert (out / f"{stem}{ext}").stat().st_size > 1000, stem + ext
    # every run kept whole, with its final metrics computed by the same rule as the service's
    records = sorted((out / "runs").glob("*.json"))
    assert len(records) == 8 and not list((out / "runs").glob("*.partial.json"))
    record = json.loads(records[0].read_text())
    assert len(record["points"]) == 20 and "spl" in record["points"][0]
    objectives = [pt["objective"] for pt in record["points"]]
    assert record["finals"]["final_performance"] == pytest.approx(sum(objectives[-2:]) / 2)

    # Run again: nothing is trained again, and the results are the same.
    again = _evonav(*args)
    assert again.returncode == 0, again.stderr
    assert list(csv.DictReader((out / "results.csv").open())) == rows

    # More runs add to the finished ones (run r is seeded by r alone): only the new runs train; fewer read the
    # first ones. The store keeps one study whose first runs are the ones trained first, untouched.
    three = list(args)
    three[three.index("--runs") + 1] = "3"
    more = _evonav(*three)
    assert more.returncode == 0, more.stderr
    with contextlib.closing(sqlite3.connect(out / "evonav.db")) as c:
        assert c.execute("SELECT count(*) FROM studies").fetchone() == (1,)
        attempts = dict(((i, learner, point), a) for i, learner, point, a in c.execute(
            "SELECT r.run_index, r.learner, e.study_point, r.attempts FROM runs r JOIN experiments e"
            " ON e.id = r.experiment_id"))  # fmt: skip
    assert len(attempts) == 2 * 2 * 3 and set(attempts.values()) == {1}, attempts  # each run trained once
    grown = list(csv.DictReader((out / "results.csv").open()))
    assert [r["runs"] for r in grown] == ["3"] * 4
    fewer = _evonav(*args)  # back to 2 runs: the first two of the three, as at first
    assert fewer.returncode == 0, fewer.stderr
    assert list(csv.DictReader((out / "results.csv").open())) == rows


def checkpoints(out: Path) -> list[int]:
    """The episodes of the store's checkpoints (none while the command has not made its store yet)."""
    if not (out / "evonav.db").exists():
        return []
    with contextlib.closing(sqlite3.connect(out / "evonav.db")) as c:
        try:
            return sorted(e for (e,) in c.execute("SELECT episode FROM checkpoints"))
        except sqlite3.OperationalError:  # not migrated yet
            return []


def test_a_killed_study_resumes_to_the_same_runs(tmp_path: Path, gate: Gate) -> None:
    # One learner with real state to checkpoint (neuro-evolution), two points; checkpoints every 100 episodes. The
    # killed command's runs are held mid-run by the test's gate (tests/gates.py), past their checkpoint at 100.
    args = ["study", "--scenario", "no-obstacles", "--learners", "ne=neuroevolution", "--seed", "1",
            "--eval-every", "40", "--eval-starts", "2", "--workers", "2", "--quiet",
            "--axis", "learners.ne.params.epsilon=0.1,0.3", "--runs", "1", "--episodes", "300"]  # fmt: skip
    killed = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "server.cli", *args, "--out", str(killed)],
                            env={**os.environ, **gate.hold(150).env}, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, start_new_session=True)  # fmt: skip
    gate.wait_held(150, count=2, timeout=240)
    assert proc.poll() is None, proc.stderr.read().decode() if proc.stderr else ""
    deadline = time.monotonic() + 30  # each run's checkpoint at 100, stored by the command as it came
    while checkpoints(killed) != [100, 100]:
        assert time.monotonic() < deadline, "the runs' checkpoints were never stored"
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # the command and its workers, mid-run
    proc.wait(30)
    assert not list((killed / "runs").glob("p*-r000.json"))  # neither run had finished

    resumed = _evonav(*args, "--out", str(killed))
    assert resumed.returncode == 0, resumed.stderr
    with contextlib.closing(sqlite3.connect(killed / "evonav.db")) as c:
        assert c.execute("SELECT DISTINCT resumed_from FROM runs").fetchall() == [(100,)]  # not from scratch
    straight = _evonav(*args, "--out", str(tmp_path / "straight"))
    assert straight.returncode == 0, straight.stderr
    for record in sorted((tmp_path / "straight" / "runs").glob("*.json")):
        mine = json.loads((killed / "runs" / record.name).read_text())
        theirs = json.loads(record.read_text())
        assert [p["episode"] for p in mine["points"]] == list(range(300)), record.name  # every episode once
        assert mine["points"] == theirs["points"] and mine["evaluations"] == theirs["evaluations"], record.name
        assert mine["finals"] == theirs["finals"]
    assert (killed / "results.csv").read_text() == (tmp_path / "straight" / "results.csv").read_text()


def test_bad_studies_are_refused_in_command_line_words(tmp_path: Path) -> None:
    out = tmp_path / "bad"
    p = _evonav(*STUDY, "--axis", "scenario.parameters.obstacles=0,25", "--axis", "learners.nope.params.epsilon=0.1",
                "--runs", "1", "--episodes", "5", "--out", str(out))  # fmt: skip
    assert p.returncode == 2
    assert (
        "--axis scenario.parameters.obstacles value 25: obstacles: 25 is not an integer from 0 to 20; allowed: 0 to 20"
        in p.stderr
    )
    assert (
        "--axis learners.nope.params.epsilon: " in p.stderr and "allowed: learners.rule-based, learners.ne" in p.stderr
    )
    assert not out.exists()  # nothing is made
    p = _evonav(*STUDY, "--axis", "seed", "--out", str(out))
    assert p.returncode == 2 and "expected PATH=VALUES" in p.stderr

    first = _evonav(*STUDY, "--axis", "seed=1,2", "--runs", "1", "--episodes", "3", "--out", str(out))
    assert first.returncode == 0, first.stderr
    other = _evonav(*STUDY, "--axis", "seed=1,2,3", "--runs", "1", "--episodes", "3", "--out", str(out))
    assert other.returncode == 2 and "holds another study" in other.stderr


def test_axis_values_from_lists_and_ranges() -> None:
    assert parse_values("0,5,10") == [0, 5, 10]
    assert parse_values("0:20:5") == [0, 5, 10, 15, 20]
    assert parse_values("0:0.3:0.05") == [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3]  # no float noise
    assert parse_values("compact, pioneer-3dx") == ["compact", "pioneer-3dx"]
    assert parse_values('[{"level": 0.1}, null]') == [{"level": 0.1}, None]
    assert parse_values("true,false") == [True, False]
    with pytest.raises(ValueError, match="positive step"):
        parse_values("0:10:0")

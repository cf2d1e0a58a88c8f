"""`evonav train` and `evonav evaluate` write and print what they promise, through real worker processes."""

from __future__ import annotations

import csv
import json
import os
import statistics
import subprocess
import sys

import pytest

from learners.algorithms.network_file import load


def _evonav(*args: str, timeout: float = 240, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "server.cli", *args], capture_output=True, text=True, timeout=timeout, env=env
    )


def test_train_writes_curves_summary_networks_and_figure(tmp_path):
    out = tmp_path / "exp"
    p = _evonav(
        "train", "--scenario", "no-obstacles", "--learners", "rule-based,neuroevolution,literal=neuroevolution",
        "--set", "literal.parent_credit=false", "--episodes", "30", "--runs", "2", "--workers", "2", "--seed", "4",
        "--eval-every", "10", "--out", str(out), "--quiet",
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    rows = list(csv.DictReader((out / "curves.csv").open()))
    assert {"learner", "run", "episode", "objective"} <= set(rows[0])
    keys = {(r["learner"], r["run"], r["episode"]) for r in rows}
    assert len(keys) == len(rows) == 3 * 2 * 30  # one row per learner, run and episode
    summary = json.loads((out / "summary.json").read_text())
    for kind in ("rule-based", "neuroevolution"):
        s = summary["learners"][kind]
        assert s["runs"] == 2 and isinstance(s["final_performance_mean"], float)
        # the sample sd over the runs (ddof = 1), as every summary over runs reports it
        assert s["final_performance_std"] == pytest.approx(statistics.stdev(s["final_performance_runs"]), rel=1e-12)
    assert summary["scenario"]["name"] == "no-obstacles" and summary["episodes"] == 30
    assert summary["learners"]["literal"] == {**summary["learners"]["literal"], "kind": "neuroevolution",
                                              "params": {"parent_credit": False}}  # fmt: skip
    # the two settings of one learner really differ (same seeds, same starts)
    ne = [r["objective"] for r in rows if r["learner"] == "neuroevolution"]
    assert ne != [r["objective"] for r in rows if r["learner"] == "literal"]
    nets = sorted((out / "networks").iterdir())
    assert [n.name for n in nets] == [
        "literal-run00.json", "literal-run01.json", "neuroevolution-run00.json", "neuroevolution-run01.json"
    ]  # fmt: skip
    nets = nets[2:]
    net = load(nets[0])
    assert net.provenance.learner == "neuroevolution" and net.provenance.episodes == 30
    assert (out / "curves.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    # the trained network drives in `evaluate`, per start position, as JSON
    p = _evonav("evaluate", str(nets[0]), "--scenario", "lab", "--platform", "pioneer-3dx", "--trials", "2", "--json")
    assert p.returncode == 0, p.stderr
    table = json.loads(p.stdout)
    assert [r["start"] for r in table["starts"]] == ["A", "B", "C", "D", "E"]
    assert all(r["trials"] == 2 and r["objective_mean"] <= 0 for r in table["starts"])


def test_train_identical_seeds_give_identical_curves_whichever_way_workers_start(tmp_path):
    # The same seed, the same curves: twice with workers forked from a forkserver, and once spawned.
    for name, start in (("a", "forkserver"), ("b", "forkserver"), ("spawn", "spawn")):
        p = _evonav("train", "--scenario", "dense", "--learners", "neuroevolution", "--episodes", "15", "--runs",
                    "2", "--workers", "2", "--seed", "9", "--out", str(tmp_path / name), "--quiet",
                    env={**os.environ, "EVONAV_WORKER_START": start})  # fmt: skip
        assert p.returncode == 0, p.stderr
    curves = {name: (tmp_path / name / "curves.csv").read_text() for name in ("a", "b", "spawn")}
    assert curves["a"] == curves["b"] == curves["spawn"]
    bad = _evonav("train", "--scenario", "dense", "--episodes", "2", "--out", str(tmp_path / "bad"),
                  env={**os.environ, "EVONAV_WORKER_START": "fork"})  # fmt: skip
    assert bad.returncode == 2 and "unknown worker start method 'fork'" in bad.stderr


def test_bad_arguments_are_refused_with_what_is_allowed(tmp_path):
    p = _evonav("train", "--scenario", "dense", "--learners", "annealing", "--out", str(tmp_path / "x"))
    assert p.returncode == 2 and "allowed: random, rule-based" in p.stderr and "Traceback" not in p.stderr
    p = _evonav("train", "--scenario", "dense", "--set", "nobody.epsilon=1", "--out", str(tmp_path / "x"))
    assert p.returncode == 2 and "LABEL one of" in p.stderr
    p = _evonav("train", "--scenario", "dense", "--set", "neuroevolution.epsilon=7", "--out", str(tmp_path / "x"))
    assert p.returncode == 2 and "epsilon" in p.stderr and "Traceback" not in p.stderr
    p = _evonav("evaluate", "--scenario", "lab")
    assert p.returncode == 2 and "NETWORK_FILE or --policy" in p.stderr
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "something else"}')
    p = _evonav("evaluate", str(bad), "--scenario", "lab")
    assert p.returncode == 2 and "Traceback" not in p.stderr and p.stderr.strip()


def test_evaluate_rule_based_policy_prints_a_table():
    p = _evonav("evaluate", "--policy", "rule-based", "--scenario", "lab", "--trials", "1")
    assert p.returncode == 0, p.stderr
    assert "start" in p.stdout and "\n  E " in p.stdout

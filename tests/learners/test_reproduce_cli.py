"""`evonav reproduce` through real worker processes at a small scale: the items listed, a figure's study trained
and reported (results.md, results.json, figures), a re-run that keeps the finished runs, more runs added to the
same directory, and bad input refused in command-line words with nothing made."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from learners.analysis.reproduction.findings import FINDINGS
from learners.analysis.reproduction.items import ITEMS


def _evonav(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "server.cli", *args], capture_output=True, text=True, timeout=timeout)


def test_list_names_every_item_and_what_it_trains() -> None:
    p = _evonav("reproduce", "--list")
    assert p.returncode == 0, p.stderr
    for name in ITEMS:
        assert f"\n{name} " in "\n" + p.stdout, name
    assert "reads fig8's runs" in p.stdout and "scenario.parameters.obstacles = [0, 5, 10, 15, 20]" in p.stdout


def test_a_small_figure_10_is_trained_judged_drawn_and_resumed(tmp_path: Path) -> None:
    out = tmp_path / "repro"
    small = ["reproduce", "--only", "fig10", "--runs", "2", "--episodes", "30", "--workers", "2", "--quiet"]
    p = _evonav(*small, "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert "[1/1] fig10 trained" in p.stdout and "all trained" in p.stdout

    results = json.loads((out / "results.json").read_text())
    assert [f["id"] for f in results["findings"]] == [f.id for f in FINDINGS]
    by_id = {f["id"]: f for f in results["findings"]}
    for fid in ("F10a", "F10b", "F10c", "F11"):  # fig10's own findings are judged (at this scale, any verdict)
        assert by_id[fid]["verdict"] in ("reproduced", "partly", "not"), by_id[fid]
    assert by_id["F8b"]["verdict"] == "not run" and "fig" in by_id["F8b"]["measured"]
    assert results["runs"]["fig10"] == {"random": 2, "rule-based": 2, "neuroevolution": 2}
    assert {"fig10.png", "fig11.png"} <= set(results["figures"])
    for stem in ("fig10", "fig11"):
        for ext in ("png", "svg"):
            assert (out / "figures" / f"{stem}.{ext}").stat().st_size > 1000
    md = (out / "results.md").read_text()
    assert "evonav reproduce --runs 2 --episodes 30" in md and "![fig10](figures/fig10.png)" in md
    assert "| F10a |" in md and "not run" in md

    runs = sorted((out / "fig10" / "runs").glob("*.json"))
    assert len(runs) == 5 * 3 * 2
    stamps = {f.name: f.stat().st_mtime_ns for f in runs}
    again = _evonav(*small, "--out", str(out))  # everything is there: nothing is trained again
    assert again.returncode == 0, again.stderr
    assert {f.name: f.stat().st_mtime_ns for f in sorted((out / "fig10" / "runs").glob("*.json"))} == stamps

    more = _evonav(*small[:-1], "--item-runs", "fig10=3", "--quiet", "--out", str(out))  # a run added to each
    assert more.returncode == 0, more.stderr
    assert len(list((out / "fig10" / "runs").glob("*.json"))) == 5 * 3 * 3
    assert {f.name: f.stat().st_mtime_ns for f in runs} == stamps
    assert json.loads((out / "results.json").read_text())["runs"]["fig10"]["neuroevolution"] == 3


def test_bad_input_is_refused_in_command_line_words_and_nothing_is_made(tmp_path: Path) -> None:
    out = tmp_path / "never"
    cases = [
        (["--runs", "1"], "--runs 1: a confidence interval needs at least 2 runs"),
        (["--only", "fig99"], "unknown item(s) fig99; allowed: fig6, fig7, fig8"),
        (["--item-runs", "fig9=3"], "expected ITEM=N with a trained item"),
        (["--workers", "0"], "--workers 0 is out of range; allowed: 1 to 256"),
        (["--episodes", "0"], "--episodes 0 is out of range"),
    ]
    for extra, message in cases:
        p = _evonav("reproduce", "--only", "fig6", *extra, "--out", str(out))
        assert p.returncode == 2 and message in p.stderr, (extra, p.stderr)
    assert not out.exists()
    p = _evonav("reproduce", "--only", "fig6")
    assert p.returncode == 2 and "--out DIR is required" in p.stderr

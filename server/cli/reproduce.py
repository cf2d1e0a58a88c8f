"""`evonav reproduce`: the paper's figures and table 1 from one command, each finding judged, resumable.

    evonav reproduce --runs 40 --episodes 2000 --workers 2 --seed 0 --out DIR
    evonav reproduce --list
    evonav reproduce --only fig10 --runs 2 --episodes 30 --out DIR

Each trained item is a study (learners/analysis/reproduction/items.py), checked as POST /api/studies checks it and run
into DIR/<item>/ as `evonav study` trains one (its store DIR/<item>/evonav.db, its runs and results beside it);
killed and run again with the same DIR, it resumes. Then
DIR/results.md, DIR/results.json and DIR/figures/ are written from every item that has runs
(learners/analysis/reproduction/report.py).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path
from typing import Any

from learners.analysis.reproduction.items import ITEMS, PAPER_EPISODES, PAPER_RUNS, item_names, trained_items
from learners.analysis.reproduction.sensitivity import SENSITIVITIES
from learners.analysis.study_runner import progress_of
from server.cli.study import check, plan_of, run_study_body


def add_parser(sub) -> None:
    p = sub.add_parser(
        "reproduce",
        help="reproduce the paper's figures and table 1: every item a study, every finding judged; resumable",
    )
    p.add_argument("--list", action="store_true", help="list the items and what each trains, then stop")
    p.add_argument("--only", metavar="ITEM,...", help="only these items (see --list); a derived item trains its "
                   "source (fig9 and table1 read fig8's runs, fig11 fig10's)")  # fmt: skip
    p.add_argument("--runs", type=int, default=PAPER_RUNS, help=f"runs per learner and point (the paper: {PAPER_RUNS})")
    p.add_argument(
        "--episodes", type=int, default=PAPER_EPISODES, help=f"episodes per run (the paper: {PAPER_EPISODES})"
    )
    p.add_argument(
        "--item-runs",
        metavar="ITEM=N,...",
        default="",
        help="another number of runs for some items "
        "(fig10=20,fig14=10: the sweeps cost the most); run again with more to add runs to those done",
    )
    p.add_argument(
        "--sensitivity-runs",
        type=int,
        metavar="N",
        help="runs of each sensitivity study (a choice the "
        "paper does not make, varied); default 10 for the whole reproduction, 0 (none) with --only",
    )
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, metavar="DIR", help="where items, results and figures go; again to resume")
    p.add_argument("--quiet", action="store_true", help="no progress bars (a line per item still)")
    p.set_defaults(run=run)


def parse_item_runs(text: str) -> dict[str, int]:
    """`fig10=20,fig14=10` -> {"fig10": 20, "fig14": 10}; ValueError naming what is wrong."""
    out: dict[str, int] = {}
    for part in filter(None, (p.strip() for p in text.split(","))):
        name, eq, n = part.partition("=")
        if not eq or name not in ITEMS or ITEMS[name].body is None or not n.isdigit():
            trained = ", ".join(k for k, v in ITEMS.items() if v.body is not None)
            raise ValueError(f"--item-runs {part!r}: expected ITEM=N with a trained item ({trained}) and a number")
        out[name] = int(n)
    return out


def study_bodies(
    names: list[str], runs: int, episodes: int, seed: int, item_runs: dict[str, int] | None = None
) -> dict[str, dict[str, Any]]:
    """The study of every item these names need trained, at this scale, each checked (ValueError if not valid)."""
    for what, n in {"--runs": runs, **{f"--item-runs {k}": v for k, v in (item_runs or {}).items()}}.items():
        if n < 2:
            raise ValueError(f"{what} {n}: a confidence interval needs at least 2 runs; allowed: 2 to 10000")
    if not 1 <= episodes <= 1_000_000:
        raise ValueError(f"--episodes {episodes} is out of range; allowed: 1 to 1000000")
    bodies = {}
    for name in trained_items(names):
        body = ITEMS[name].study((item_runs or {}).get(name, runs), episodes, seed)
        assert body is not None
        check(body)
        bodies[name] = body
    return bodies


def sensitivity_bodies(runs: int, episodes: int, seed: int) -> dict[str, dict[str, Any]]:
    """The sensitivity studies, trained into DIR/sensitivity/<name>/ after the items."""
    if runs < 2:
        raise ValueError(f"--sensitivity-runs {runs}: at least 2 runs (or 0 for none)")
    bodies = {}
    for name, s in SENSITIVITIES.items():
        body = s.study(runs, episodes, seed)
        check(body)
        bodies[f"sensitivity/{name}"] = body
    return bodies


def train(bodies: dict[str, dict[str, Any]], out: Path, *, workers: int, quiet: bool) -> float:
    """Train (or resume) every study; a line per item with the whole reproduction's progress and ETA."""
    plans = {name: plan_of(check(body)) for name, body in bodies.items()}
    total = sum(progress_of(plan, out / name)[1] for name, plan in plans.items())
    started = time.perf_counter()
    before = sum(progress_of(plan, out / name)[0] for name, plan in plans.items())
    for k, (name, body) in enumerate(bodies.items(), 1):
        run_study_body(body, out / name, workers=workers, show_progress=not quiet)
        done = sum(progress_of(plan, out / n)[0] for n, plan in plans.items())
        elapsed = time.perf_counter() - started
        rate = (done - before) / elapsed if elapsed > 0 else 0.0
        eta = f"ETA {(total - done) / rate / 60:.1f} min" if rate > 0 and done < total else "ETA unknown"
        if done >= total:
            eta = "all trained"
        print(f"[{k}/{len(bodies)}] {name} trained; the reproduction: {done:,} of {total:,} episodes "
              f"({done / total:.0%}), {elapsed / 60:.1f} min so far, {eta}", flush=True)  # fmt: skip
    return time.perf_counter() - started


def list_items() -> None:
    for name, item in ITEMS.items():
        what = f"reads {item.source}'s runs" if item.body is None else _describe(item.body)
        print(f"{name:<7} {item.title}\n        {what}")


def _describe(body: dict[str, Any]) -> str:
    learners = ", ".join(le["kind"] for le in body["base"]["learners"])
    axis = body["axes"][0]
    scenario = json.dumps(body["base"]["scenario"], separators=(",", ":"))
    return f"study: {scenario}, {axis['path']} = {axis['values']}; {learners}"


def run(args: argparse.Namespace) -> int:
    if args.list:
        list_items()
        return 0
    if args.out is None:
        raise ValueError("--out DIR is required (where the items, results and figures go); --list needs none")
    if not 1 <= args.workers <= 256:
        raise ValueError(f"--workers {args.workers} is out of range; allowed: 1 to 256")
    names = item_names(args.only)
    item_runs = parse_item_runs(args.item_runs)
    bodies = study_bodies(names, args.runs, args.episodes, args.seed, item_runs)
    sensitivity_runs = args.sensitivity_runs if args.sensitivity_runs is not None else 0 if args.only else 10
    if sensitivity_runs:
        bodies |= sensitivity_bodies(sensitivity_runs, args.episodes, args.seed)
    elapsed = train(bodies, args.out, workers=args.workers, quiet=args.quiet)
    from learners.analysis.reproduction.report import write_report  # matplotlib and the statistics: after training

    meta = {
        "runs": args.runs,
        "item_runs": item_runs,
        "episodes": args.episodes,
        "seed": args.seed,
        "workers": args.workers,
        "sensitivity_runs": sensitivity_runs,
        "training_s_this_call": round(elapsed, 1),
        "trained_this_call": elapsed > 5.0,
    }
    summary = write_report(args.out, names, meta)
    print(f"{args.out}/results.md: " + ", ".join(f"{v} {k}" for k, v in summary["verdicts"].items()))
    return 0

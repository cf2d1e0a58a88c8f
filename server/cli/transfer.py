"""`evonav transfer`: a staged learner against the same learner from scratch in the target world, headless.

Two experiments with the same learners, runs and seed: the stages (a preset of learners/analysis/transfer_presets.py,
or --stage ... --stage ..., the last the target) and the target world alone for --scratch-episodes. Writes
`report.json` (learners/analysis/transfer.py's report per learner), `report.txt` (the same as text) and each side's
experiment outputs (curves.csv, summary.json, networks) under `staged/` and `scratch/`. Both experiments are
trained by the service's machinery into DIR/evonav.db (server/cli/runner.py), which `evonav serve --data-dir DIR`
serves; run again on the same DIR, it resumes what is unfinished.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

from learners.analysis.experiment import ExperimentSpec, RunOutcome, write_outputs
from learners.analysis.transfer import DEFAULT_THRESHOLD, Side, compare, describe
from learners.analysis.transfer_presets import TRANSFERS, transfer_stages
from learners.running.stages import FITNESS_ON_TRANSFER
from server.cli import runner
from server.cli.stages import check_stages, parse_stage
from server.cli.stored_outcomes import stored_outcomes
from server.cli.train import learner_choices, parse_learners


def add_parser(sub) -> None:
    p = sub.add_parser("transfer", help="staged training against training from scratch in the target world")
    p.add_argument("--preset", choices=list(TRANSFERS), help="one of the follow-up's transfers: " +
                   "; ".join(f"{k}: {v['description']}" for k, v in TRANSFERS.items()))  # fmt: skip
    p.add_argument("--stage", action="append", default=[], metavar="KEY=VALUE,...",
                   help="instead of --preset: the stages, as `evonav train --stage` takes them; the last is the "
                   "target world")  # fmt: skip
    p.add_argument("--source-episodes", type=int, default=500, help="with --preset (default 500)")
    p.add_argument("--target-episodes", type=int, default=1500, help="with --preset (default 1500)")
    p.add_argument("--scratch-episodes", type=int, help="episodes from scratch (default: the stages' sum)")
    p.add_argument("--fitness", choices=FITNESS_ON_TRANSFER, default="re-evaluate", help="with --preset")
    p.add_argument("--threshold", type=float, default=DEFAULT_THRESHOLD,
                   help="the fraction of the way from scratch's start to its final (default 0.9)")  # fmt: skip
    p.add_argument("--learners", default="neuroevolution", help="comma-separated kinds (default neuroevolution)")
    p.add_argument("--set", action="append", default=[], metavar="LABEL.PARAM=VALUE", help="as for train")
    p.add_argument("--runs", type=int, default=10)
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, required=True, metavar="DIR")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if (args.preset is None) == (not args.stage):
        raise ValueError("give --preset NAME or the stages (--stage ... --stage ...), one of the two")
    if not 0 < args.threshold <= 1:
        raise ValueError(f"--threshold {args.threshold}: a fraction in (0, 1]")
    raw = (transfer_stages(args.preset, args.source_episodes, args.target_episodes, args.fitness)
           if args.preset else [parse_stage(t, i) for i, t in enumerate(args.stage)])  # fmt: skip
    stages = check_stages(raw)
    if len(stages) < 2:
        raise ValueError("a transfer needs two or more stages: the source world(s), then the target")
    total = sum(st.episodes for st in stages)
    scratch_episodes = total if args.scratch_episodes is None else args.scratch_episodes
    if scratch_episodes < stages[-1].episodes:
        raise ValueError(f"--scratch-episodes {scratch_episodes}: at least the target stage's {stages[-1].episodes}, "
                         "so the two compare at equal episodes in the target world")  # fmt: skip
    entries = parse_learners(args.learners, args.set)
    common = {"learners": entries, "runs": args.runs, "seed": args.seed, "workers": args.workers}
    configs = {
        "staged": ExperimentSpec.staged(stages, **common),
        "scratch": ExperimentSpec(scenario=stages[-1].scenario, episodes=scratch_episodes, **common),
    }
    body = {"learners": learner_choices(entries), "runs": args.runs, "seed": args.seed}
    bodies = {"staged": {**body, "stages": raw}, "scratch": {**body, "scenario": raw[-1]["scenario"],
                                                             "episodes": scratch_episodes}}  # fmt: skip
    settings = runner.store_settings(args.out, args.workers)
    outcomes, elapsed = {}, {}
    with runner.opened(settings) as machinery:
        for name, cfg in configs.items():
            request = runner.request_of({"name": f"evonav transfer: {name}", **bodies[name]}, settings)
            t0 = time.perf_counter()
            exp_id = runner.train(machinery, settings, request, quiet=args.quiet)
            with machinery.db.read() as s:
                outcomes[name] = stored_outcomes(s, exp_id)
            elapsed[name] = time.perf_counter() - t0
            write_outputs(cfg, outcomes[name], args.out / name, elapsed[name])
    source = total - stages[-1].episodes
    reports = {}
    for e in entries:
        staged = side([o for o in outcomes["staged"] if o.learner == e.label], source)
        scratch = side([o for o in outcomes["scratch"] if o.learner == e.label], 0)
        reports[e.label] = compare(staged, scratch, args.threshold)
    body = {"stages": [st.model_dump(mode="json") for st in stages], "preset": args.preset,
            "scratch_episodes": scratch_episodes, "runs": args.runs, "seed": args.seed,
            "elapsed_s": elapsed, "learners": reports}  # fmt: skip
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "report.json").write_text(json.dumps(body, indent=2) + "\n")
    text = []
    for label, report in reports.items():
        text += [f"{label}:", *(f"  {line}" for line in describe(report))]
    (args.out / "report.txt").write_text("\n".join(text) + "\n")
    print("\n".join(text))
    return 0


def side(outcomes: list[RunOutcome], source: int) -> Side:
    """One side's runs from their outcomes: the target world's episodes from `source` on."""
    outcomes = sorted(outcomes, key=lambda o: o.run)
    obj = np.array([[p.objective for p in o.points] for o in outcomes], dtype=np.float64)
    dur = np.array([[p.time_s for p in o.points] for o in outcomes], dtype=np.float64)
    wall = np.array([np.nan if o.wall_s is None else o.wall_s / dur[i].sum() for i, o in enumerate(outcomes)])
    return Side(obj[:, source:], dur[:, source:], source, dur[:, :source].sum(axis=1), wall)

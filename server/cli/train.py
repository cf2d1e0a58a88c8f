"""`evonav train`: a whole experiment headless, trained by the service's machinery into DIR/evonav.db (the store
`evonav serve --data-dir DIR` serves; server/cli/runner.py), its results written beside it. Run again on the same
DIR, it resumes what is unfinished."""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path
from typing import Any

from learners.algorithms.registry import LEARNERS, learner_params
from learners.analysis.experiment import ExperimentSpec, LearnerEntry, write_outputs
from server.cli import runner
from server.cli.policies import PRESET_FLAG, add_scenario_arguments, scenario_from
from server.cli.stages import check_stages, load_stages_file, parse_stage
from server.cli.stored_outcomes import stored_outcomes


def add_parser(sub) -> None:
    p = sub.add_parser("train", help="run an experiment: learners x runs x episodes, write curves and networks")
    add_scenario_arguments(p, required=False)
    p.add_argument(
        "--stage",
        action="append",
        default=[],
        metavar="KEY=VALUE,...",
        help="instead of --scenario and --episodes: one stage of a staged training, repeatable, in order: "
        "'episodes=500,preset=density,obstacles=5' (episodes, preset, fitness=keep|reset|re-evaluate; dotted "
        "keys or scenario fields change the scenario: platform=pioneer-3dx, noise.level=0.1; other keys are the "
        "preset's parameters)",
    )
    p.add_argument(
        "--stages",
        type=Path,
        metavar="FILE",
        help="instead of --stage: a JSON list of stages as POST /api/experiments takes them",
    )
    p.add_argument(
        "--learners",
        default="random,rule-based,neuroevolution,policy-gradient",
        help=f"comma-separated kinds, from: {', '.join(LEARNERS)}; LABEL=KIND runs a kind under another "
        "label (to compare two settings of one learner)",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="LABEL.PARAM=VALUE",
        help="a learner parameter, VALUE as JSON (e.g. --set neuroevolution.epsilon=0.2); repeatable",
    )
    p.add_argument("--episodes", type=int, help="episodes per run (default 2000; with --scenario)")
    p.add_argument("--runs", type=int, default=10)
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--eval-every", type=int, default=50, help="greedy evaluation period, episodes (0: off)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    entries = parse_learners(args.learners, args.set)
    staged = bool(args.stage) or args.stages is not None
    if args.stage and args.stages is not None:
        raise ValueError("give the stages with --stage (repeated) or with --stages FILE, not both")
    if staged and (args.scenario is not None or args.episodes is not None):
        raise ValueError("--stage/--stages replace --scenario and --episodes: each stage has its own preset and "
                         "episodes ('episodes=500,preset=density,obstacles=5')")  # fmt: skip
    if not staged and args.scenario is None:
        raise ValueError("give --scenario NAME (and --episodes), or the stages of a staged training (--stage ...)")
    episodes = 2000 if args.episodes is None else args.episodes
    for name, value, low, high in (("episodes", episodes, 1, 1_000_000), ("runs", args.runs, 1, 1000),
                                   ("workers", args.workers, 1, 256)):  # fmt: skip
        if not low <= value <= high:
            raise ValueError(f"--{name} {value} is out of range; allowed: {low} to {high}")
    common = {"learners": entries, "runs": args.runs, "seed": args.seed, "workers": args.workers,
              "eval_every": args.eval_every}  # fmt: skip
    body: dict[str, Any] = {"learners": learner_choices(entries), "runs": args.runs, "seed": args.seed,
                            "eval_every": args.eval_every}  # fmt: skip
    if staged:
        raw = load_stages_file(args.stages) if args.stages is not None else [
            parse_stage(text, i) for i, text in enumerate(args.stage)
        ]  # fmt: skip
        config = ExperimentSpec.staged(check_stages(raw), **common)
        what = " then ".join(f"{st.episodes} episodes in {st.scenario.name}" for st in config.stages or [])
        what = f"{args.runs} runs x ({what})"
        body["stages"] = raw
    else:
        scenario = scenario_from(args)
        if args.noise is not None:
            scenario = scenario.model_copy(update={"noise": scenario.noise.model_copy(update={"level": args.noise})})
        config = ExperimentSpec(scenario=scenario, episodes=episodes, **common)
        what = f"{scenario.name}: {args.runs} runs x {episodes} episodes"
        body |= {"scenario": scenario_choice(args), "episodes": episodes}
    settings = runner.store_settings(args.out, args.workers)
    request = runner.request_of({"name": f"evonav train: {what}"[:200], **body}, settings)
    t0 = time.perf_counter()
    with runner.opened(settings) as machinery:
        exp_id = runner.train(machinery, settings, request, quiet=args.quiet)
        with machinery.db.read() as s:
            outcomes = stored_outcomes(s, exp_id)
    elapsed = time.perf_counter() - t0
    summary = write_outputs(config, outcomes, args.out, elapsed)
    print(f"{what} in {elapsed:.1f} s -> {args.out}")
    for kind, s in summary["learners"].items():
        sd = "" if s["final_performance_std"] is None else f" +- {s['final_performance_std']:.2f}"  # one run: no sd
        print(f"  {kind:<16} final {s['final_performance_mean']:8.2f}{sd}")
    return 0


def parse_learners(spec: str, settings: list[str], *, check: bool = True) -> list[LearnerEntry]:
    """`a,b,label=kind` and `--set label.param=value` to learner entries (validated unless `check` is False:
    `evonav study` checks them as the service does)."""
    pairs = []
    for item in (s.strip() for s in spec.split(",")):
        if item:
            label, _, kind = item.partition("=") if "=" in item else (item, "", item)
            pairs.append((label.strip(), kind.strip()))
    labels = [label for label, _ in pairs]
    if not pairs or len(set(labels)) != len(labels):
        raise ValueError(f"--learners {spec!r}: give one or more distinct labels")
    params: dict[str, dict] = {label: {} for label in labels}
    for s in settings:
        key, eq, raw = s.partition("=")
        label, dot, name = key.partition(".")
        if not eq or not dot or label not in params:
            raise ValueError(f"--set {s!r}: expected LABEL.PARAM=VALUE with LABEL one of {', '.join(labels)}")
        params[label][name] = json_or_text(raw)
    entries = [LearnerEntry(label, kind, params[label]) for label, kind in pairs]
    for e in entries if check else ():
        learner_params(e.kind, e.params)  # fails early, naming the field and what is allowed
    return entries


def learner_choices(entries: list[LearnerEntry]) -> list[dict[str, Any]]:
    """The learners as POST /api/experiments takes them."""
    return [{"kind": e.kind, "label": e.label, "params": e.params} for e in entries]


def scenario_choice(args: argparse.Namespace) -> dict[str, Any]:
    """--scenario and its flags as POST /api/experiments takes a scenario (each flag's text read as JSON when it
    parses, as `--stage` reads its values)."""
    params = {k.removeprefix(PRESET_FLAG): v for k, v in vars(args).items() if k.startswith(PRESET_FLAG)}
    given = {k: json_or_text(v) for k, v in params.items() if v is not None}
    choice: dict[str, Any] = {"preset": args.scenario, "parameters": given}
    if args.platform:
        choice["platform"] = args.platform
    if args.noise is not None:
        choice["noise"] = {"level": args.noise}
    return choice


def json_or_text(raw: str) -> Any:
    try:
        return json.loads(raw)
    except json.JSONDecodeError:
        return raw

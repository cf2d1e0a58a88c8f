"""`evonav study`: a sweep over any setting, trained by the service's machinery into DIR/evonav.db (the store
`evonav serve --data-dir DIR` serves; server/cli/runner.py), resumable, with results and figures on disk.

    evonav study --scenario density --learners rule-based,neuroevolution \
        --axis scenario.parameters.obstacles=0,5,10,15,20 --runs 40 --episodes 2000 --workers 2 --seed 0 --out DIR

The study is checked exactly as POST /api/studies checks it (server/services/study_checks.py) and created by the
service's create; its finished runs, results and figures are then written into DIR (learners/analysis/
study_runner.py). `run_study_body` is the same for a study given as the REST body (the reproduction
runs the paper's figures as named studies through it).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from learners.algorithms.registry import LEARNERS
from learners.analysis import study as model
from learners.analysis.study_runner import PlanLearner, PlanPoint, StudyPlan, prepare_directory, write_outputs
from server.cli import runner
from server.cli.policies import PRESET_FLAG, add_scenario_arguments
from server.cli.stored_study import write_study_runs
from server.cli.train import parse_learners
from server.errors import InvalidInput
from server.schemas.studies import StudyCreate
from server.services.study_checks import Resolved, resolve
from sim.presets import get_preset


def add_parser(sub) -> None:
    p = sub.add_parser(
        "study",
        help="run a study: a sweep over any setting (axes), every point an experiment; resumable, results with "
        "confidence intervals",
    )
    add_scenario_arguments(p)
    p.add_argument(
        "--learners",
        default="rule-based,neuroevolution",
        help=f"comma-separated kinds, from: {', '.join(LEARNERS)}; LABEL=KIND runs a kind under another label",
    )
    p.add_argument("--set", action="append", default=[], metavar="LABEL.PARAM=VALUE",
                   help="a learner parameter of the base experiment, VALUE as JSON; repeatable")  # fmt: skip
    p.add_argument(
        "--axis",
        action="append",
        required=True,
        metavar="PATH=VALUES",
        help="an axis: a dotted path into the experiment (scenario.parameters.obstacles, scenario.noise.level, "
        "scenario.platform, learners.LABEL.params.PARAM, episodes, seed, ...) and its values: V1,V2,... (each "
        "JSON, else text), FROM:TO:STEP for numbers (0:20:5), or a JSON list; repeatable (the points are the product)",
    )
    p.add_argument("--episodes", type=int, default=2000)
    p.add_argument("--runs", type=int, default=10, help="runs per learner and point")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    p.add_argument(
        "--seed", type=int, default=0, help="every point uses it: point k of two studies meets the same starts"
    )
    p.add_argument("--eval-every", type=int, default=50, help="greedy evaluation period, episodes (0: off)")
    p.add_argument("--eval-starts", type=int, default=10)
    p.add_argument("--name", help="the study's name (default: the preset and the axes)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="where runs, results and figures go; "
                   "run again with the same DIR to resume")  # fmt: skip
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=run)


def parse_values(text: str) -> list[Any]:
    """`0,5,10`, `0:20:5` (numbers, both ends included) or a JSON list; each item JSON when it parses, else text."""
    text = text.strip()
    if text.startswith("["):
        try:
            values = json.loads(text)
        except json.JSONDecodeError as e:
            raise ValueError(f"{text!r} is not a JSON list: {e}") from None
        return values
    if text.count(":") == 2 and "," not in text:
        start, stop, step = (json.loads(x) for x in text.split(":"))
        if not all(isinstance(x, int | float) and not isinstance(x, bool) for x in (start, stop, step)) or step <= 0:
            raise ValueError(f"{text!r}: FROM:TO:STEP takes numbers and a positive step")
        n = int(math.floor((stop - start) / step + 1e-9)) + 1
        values = [start + i * step for i in range(max(0, n))]
        if all(isinstance(x, int) for x in (start, stop, step)):
            return values
        digits = max(len(str(x).partition(".")[2]) for x in (start, step))
        return [round(v, digits) for v in values]
    out = []
    for item in text.split(","):
        item = item.strip()
        try:
            out.append(json.loads(item))
        except json.JSONDecodeError:
            out.append(item)
    return out


def parse_axis(text: str) -> dict[str, Any]:
    path, eq, values = text.partition("=")
    if not eq or not path.strip() or not values.strip():
        raise ValueError(f"--axis {text!r}: expected PATH=VALUES, e.g. scenario.parameters.obstacles=0,5,10")
    return {"path": path.strip(), "values": parse_values(values)}


def body_from(args: argparse.Namespace) -> dict[str, Any]:
    """The study as POST /api/studies takes it."""
    scenario: dict[str, Any] = {"preset": args.scenario}
    given = {
        k.removeprefix(PRESET_FLAG): v for k, v in vars(args).items() if k.startswith(PRESET_FLAG) and v is not None
    }
    if given:  # flags are text: the preset's parameter model reads them, as `evonav train` does
        parameters = get_preset(args.scenario).parameters(given, strict=False)
        scenario["parameters"] = parameters.model_dump(mode="json", include=set(given))
    if args.platform:
        scenario["platform"] = args.platform
    if args.noise is not None:
        scenario["noise"] = {"level": args.noise}
    learners = []
    for entry in parse_learners(args.learners, args.set, check=False):
        choice: dict[str, Any] = {"kind": entry.kind, "params": entry.params}
        if entry.label != entry.kind:
            choice["label"] = entry.label
        learners.append(choice)
    axes = [parse_axis(a) for a in args.axis]
    name = args.name or f"{args.scenario}: " + " x ".join(model.short_path(a["path"]) for a in axes)
    base = {"scenario": scenario, "learners": learners, "episodes": args.episodes, "runs": args.runs,
            "seed": args.seed, "eval_every": args.eval_every, "eval_starts": args.eval_starts}  # fmt: skip
    return {"name": name, "base": base, "axes": axes}


def check(body: dict[str, Any]) -> Resolved:
    """Check a study as the service would (with the most the settings allow, server/limits.py, for its limits);
    ValueError listing every problem."""
    try:
        return resolve(StudyCreate.model_validate(body))
    except ValidationError as e:
        problems = InvalidInput.from_pydantic(e, ("body",)).problems
    except InvalidInput as e:
        problems = e.problems
    raise ValueError(
        "the study is not valid:\n" + "\n".join(f"  {_where(body, p['loc'])}: {p['msg']}" for p in problems)
    )


def _where(body: dict[str, Any], loc: list[Any]) -> str:
    """A problem's place in command-line words: --axis PATH value V, --episodes, ..."""
    loc = loc[1:] if loc[:1] == ["body"] else loc
    axes = body.get("axes", [])
    if loc[:1] == ["axes"] and len(loc) >= 2 and isinstance(loc[1], int) and loc[1] < len(axes):
        axis = axes[loc[1]]
        if loc[2:3] == ["values"] and len(loc) == 4 and loc[3] < len(axis["values"]):
            return f"--axis {axis['path']} value {model.format_value(axis['values'][loc[3]])}"
        return f"--axis {axis['path']}"
    if loc[:1] == ["base"] and len(loc) >= 2:
        if loc[1] == "learners" and len(loc) >= 5 and loc[3] == "params":
            learner = body["base"]["learners"][loc[2]]
            return f"--set {model.learner_label(learner)}.{loc[4]}"
        if loc[1] in ("episodes", "runs", "seed", "eval_every", "eval_starts"):
            return "--" + str(loc[1]).replace("_", "-")
        return ".".join(map(str, loc[1:]))
    return ".".join(map(str, loc)) or "the study"


def plan_of(resolved: Resolved) -> StudyPlan:
    points = []
    for p in resolved.points:
        r = p.prepared.request
        if p.prepared.stages is not None:
            # A headless study's plan has one scenario per point; staged points train with the service (or
            # `evonav transfer` for the staged-against-from-scratch comparison).
            raise ValueError(f"point {p.index} is a staged experiment; `evonav study` runs experiments of one "
                             "scenario (staged ones run with the service, or with evonav train --stage)")  # fmt: skip
        learners = [PlanLearner(le["label"], le["kind"], le["params"]) for le in p.prepared.learners]
        points.append(
            PlanPoint(
                index=p.index,
                name=p.name,
                values=p.values,
                scenario=p.prepared.scenario,
                learners=learners,
                episodes=r.episodes,
                runs=r.runs,
                seed=r.seed,
                eval_every=r.eval_every,
                eval_starts=r.eval_starts,
            )  # fmt: skip
        )
    axes = [{"path": a.path, "values": list(a.values)} for a in resolved.axes]
    return StudyPlan(name=resolved.name, axes=axes, points=points, base=resolved.base)


def run_study_body(body: dict[str, Any], out: Path, *, workers: int = 1, show_progress: bool = True) -> dict[str, Any]:
    """Check a study given as the REST body, train it into `out`'s store (resuming what is there) and write its
    runs, results and figures; its summary."""
    if not 1 <= workers <= 256:
        raise ValueError(f"--workers {workers} is out of range; allowed: 1 to 256")
    plan = plan_of(check(body))
    runs_dir = prepare_directory(plan, out)
    settings = runner.store_settings(out, workers)
    started = time.perf_counter()
    request = StudyCreate.model_validate(body)
    with runner.opened(settings) as machinery:
        try:
            runner.train_study(machinery, settings, request, quiet=not show_progress)
        finally:
            # Interrupted too: the runs it finished are written, so a report made before it resumes reads them
            # (the reproduction's report is made from whatever its directories hold).
            with machinery.db.read() as s:
                stored = runner.stored_study(s, settings, request)
                if stored is not None:
                    write_study_runs(s, stored.id, plan, runs_dir)
    return write_outputs(plan, out, time.perf_counter() - started)


def run(args: argparse.Namespace) -> int:
    body = body_from(args)
    summary = run_study_body(body, args.out, workers=args.workers, show_progress=not args.quiet)
    print(f"{summary['name']}: {len(summary['points'])} points, {summary['runs']} runs in {summary['elapsed_s']} s "
          f"-> {args.out}")  # fmt: skip
    paths = [a["path"] for a in summary["axes"]]
    for row in summary["results"]:
        values = ", ".join(f"{model.short_path(p)}={model.format_value(row['values'][p])}" for p in paths)
        if row["mean"] is None:
            stats = "no finished run"
        elif row["ci95_low"] is None:
            stats = f"{row['mean']:8.2f} (1 run)"
        else:
            stats = f"{row['mean']:8.2f}  95% CI [{row['ci95_low']:.2f}, {row['ci95_high']:.2f}]  n={row['n']}"
        print(f"  {values:<28} {row['learner']:<16} final {stats}")
    for c in summary["comparisons"]:
        counts = ", ".join(f"{k} {v}" for k, v in c["counts"].items() if v)
        print(f"  {c['a']} vs {c['b']}: {counts} (points by verdict)")
    return 0

"""Compare experiments: flatten each one's settings, find those that differ, and each learner's final performance
over runs (learners/analysis/statistics.py: the sample sd and the t interval of the mean).

This is what the paper's figures 10 and 14 plot: the final performance of each learner against a parameter
(obstacle count, noise level) that changes from one experiment to the next.
"""

from __future__ import annotations

from collections import defaultdict
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from learners.analysis.finals import FINAL_PERFORMANCE
from learners.analysis.statistics import over_runs, small_sample_warning
from server.db.models import ExperimentRecord, RunRecord
from server.services import experiments


def flatten(value: Any, prefix: str = "") -> dict[str, Any]:
    """Scalars by dotted path; a list by its length (`obstacles.count`), since its items have no stable name."""
    if isinstance(value, dict):
        out: dict[str, Any] = {}
        for k, v in value.items():
            out |= flatten(v, f"{prefix}{k}.")
        return out
    if isinstance(value, list):
        return {f"{prefix}count": len(value)}
    return {prefix.rstrip("."): value}


def parameters(exp: ExperimentRecord) -> dict[str, Any]:
    scenario = {k: v for k, v in exp.scenario.items() if k not in ("name", "description")}
    flat = {"preset": exp.scenario_request.get("preset", ""), **flatten(scenario)}
    for learner in exp.learners:
        for k, v in learner["params"].items():
            if not isinstance(v, dict | list):  # a warm-start network is not a parameter one plots against
                flat[f"learners.{learner['label']}.{k}"] = v
    return flat | {"episodes": exp.episodes, "runs": exp.runs_per_learner, "seed": exp.seed}


def _final(s: Session, exp: ExperimentRecord) -> list[dict[str, Any]]:
    values: dict[str, list[float]] = defaultdict(list)
    runs: dict[str, int] = defaultdict(int)
    for learner, final in s.execute(
        select(RunRecord.learner, RunRecord.final_performance).where(RunRecord.experiment_id == exp.id)
    ):
        runs[learner] += 1
        if final is not None:
            values[learner].append(final)
    out = []
    for learner in exp.learners:
        label = learner["label"]
        v = values[label]
        s = over_runs(v)
        stats = {"mean": s.mean, "std": s.sd, "min": min(v, default=None), "max": max(v, default=None),
                 "ci95_low": s.ci95_low, "ci95_high": s.ci95_high}  # fmt: skip
        out.append({"learner": label, "kind": learner["kind"], "runs": runs[label], "n": s.n, **stats})
    return out


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def compare(s: Session, experiment_ids: list[int]) -> dict[str, Any]:
    """Experiments in the order asked; a missing one is a 404 naming it."""
    exps = [experiments.get(s, i) for i in dict.fromkeys(experiment_ids)]
    flat = [parameters(e) for e in exps]
    keys = list(dict.fromkeys(k for f in flat for k in f))
    differing = [k for k in keys if len({repr(f.get(k)) for f in flat}) > 1]
    numeric = [k for k in differing if all(_is_number(f.get(k)) for f in flat)]
    finals = [_final(s, e) for e in exps]
    return {
        "differing": differing,
        "numeric": numeric,
        "final_performance": FINAL_PERFORMANCE,
        "experiments": [
            {"id": e.id, "name": e.name, "status": e.status, "episodes": e.episodes, "parameters": f} | {"final": final}
            for e, f, final in zip(exps, flat, finals, strict=True)
        ],
        "warnings": [
            w
            for e, final in zip(exps, finals, strict=True)
            for row in final
            if (w := small_sample_warning(f"{e.name} (#{e.id}), {row['learner']}", row["n"]))
        ],
    }

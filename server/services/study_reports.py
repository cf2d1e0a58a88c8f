"""A study's results (a row per point and learner, with confidence intervals) and the comparison of two of its
learners per point, as the API answers them; the statistics are learners/analysis/study_statistics.py's."""

from __future__ import annotations

from sqlalchemy.orm import Session

from learners.analysis.finals import DESCRIPTIONS
from learners.analysis.latex_table import results_latex
from learners.analysis.statistics import small_sample_warning
from learners.analysis.study_statistics import (
    compare_rows,
    metric_descriptions,
    results_csv,
    results_rows,
    verdict_counts,
)
from server.db.models import StudyRecord
from server.errors import InvalidInput
from server.schemas.studies import CompareOut, FinalMetric, ResultsOut
from server.services import study_results


def results(s: Session, study: StudyRecord, metric: FinalMetric) -> ResultsOut:
    rows = results_rows(study_results.point_runs(s, study), metric)
    return ResultsOut(
        study_id=study.id,
        metric=metric,
        definition=study_results.DEFINITION,
        metrics=metric_descriptions(),
        axes=[a["path"] for a in study.axes],
        rows=rows,
        warnings=[w for r in rows if (w := small_sample_warning(f"point {r['point']}, {r['learner']}", r["n"]))],
    )


def results_table(s: Session, study: StudyRecord, metric: FinalMetric) -> str:
    """The results as CSV: a column per axis path, and `<metric>_<stat>` for every metric."""
    rows = results_rows(study_results.point_runs(s, study), metric)
    return results_csv(rows, [a["path"] for a in study.axes])


def results_latex_table(s: Session, study: StudyRecord, metric: FinalMetric) -> str:
    """The results as a booktabs LaTeX table: a row per point and learner, `metric`'s mean [95% CI] and n."""
    rows = results_rows(study_results.point_runs(s, study), metric)
    caption = f"{study.name}: {DESCRIPTIONS[metric].label}, mean over runs with its 95% confidence interval"
    return results_latex(rows, [a["path"] for a in study.axes], metric, caption)


def compare(s: Session, study: StudyRecord, a: str, b: str, metric: FinalMetric) -> CompareOut:
    """Learner `a` against `b` per point; a 422 at the query parameter naming a learner the study does not have."""
    points = study_results.point_runs(s, study)
    known = study_results.all_labels(points)
    problems = []
    for name, label in (("a", a), ("b", b)):
        if label not in known:
            problems += InvalidInput.at(
                ("query", name), f"no learner {label!r} in this study; allowed: {', '.join(known)}"
            ).problems
    if a == b and not problems:
        problems += InvalidInput.at(("query", "b"), "compare two different learners").problems
    if problems:
        raise InvalidInput(problems)
    rows = compare_rows(points, a, b, metric)
    return CompareOut(
        study_id=study.id,
        metric=metric,
        higher_is_better=DESCRIPTIONS[metric].higher_is_better,
        a=a,
        b=b,
        counts=verdict_counts(rows),
        rows=rows,
        warnings=[
            w
            for r in rows
            for label, n in ((a, r["n_a"]), (b, r["n_b"]))
            if (w := small_sample_warning(f"point {r['point']}, {label}", n))
        ],
    )

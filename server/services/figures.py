"""Figures for a paper, drawn on the server from the same data, smoothing and palette as the dashboard's charts.

SVG with its text as paths (it opens the same in Inkscape, a browser or LaTeX without the fonts), PDF with its
fonts embedded as TrueType (Type 42, which journals accept where Type 3 is refused), and PNG at 200 dpi. The
files carry no creation date, so the same chart gives the same bytes.
"""

from __future__ import annotations

import io
import threading
from typing import Any, Literal, NamedTuple

import numpy as np
from sqlalchemy.orm import Session

from learners.analysis.palette import learner_colours
from learners.analysis.statistics import default_smoothing
from learners.analysis.study_plots import results_figure
from learners.analysis.study_statistics import results_rows
from server.errors import InvalidInput
from server.services import curves, experiments, studies, study_results

Format = Literal["svg", "pdf", "png"]
Band = Literal["sd", "ci95", "both", "none"]
MEDIA_TYPES = {"svg": "image/svg+xml", "pdf": "application/pdf", "png": "image/png"}
METRIC_LABELS = {
    "objective": "performance (equation 1)",
    "reached": "success (1: reached the destination)",
    "collision_time_s": "collision time (s)",
    "path_length_m": "path length (m)",
    "time_s": "episode time (s)",
    "noise_level": "noise level",
    "spl": "SPL (success weighted by path length)",
}
RC = {
    "svg.fonttype": "path",
    "pdf.fonttype": 42,
    "svg.hashsalt": "evonav",  # ids inside the SVG from a fixed salt, not a random one
    "font.size": 9,
    "axes.spines.top": False,
    "axes.spines.right": False,
}
METADATA = {"svg": {"Date": None}, "pdf": {"CreationDate": None}, "png": {}}
# matplotlib's rcParams are one global per process; the API's handlers run on a thread pool
_DRAWING = threading.Lock()
# The dashboard's curves are drawn at this many buckets per learner (web/panels/curves.js POINTS)
POINTS = 400


class Figure(NamedTuple):
    body: bytes
    filename: str


def experiment_curves_figure(
    s: Session,
    experiment_id: int,
    fmt: Format,
    *,
    metric: str,
    smooth: int | None,
    ema: float | None = None,
    band: Band,
    learners: str | None,
    title: str,
) -> Figure:
    """The experiment page's learning-curve chart as a file, for the same query as the page's URL: the learners
    named (comma-separated labels; all when None), smoothed over `smooth` episodes (2% of the run when None)."""
    exp = experiments.get(s, experiment_id)
    labels = [learner["label"] for learner in exp.learners]
    shown = None
    if learners is not None:
        shown = {label.strip() for label in learners.split(",") if label.strip()}
        unknown = sorted(shown - set(labels))
        if unknown or not shown:
            raise InvalidInput.at(
                ("query", "learners"),
                f"{', '.join(unknown) or 'nothing'} is not a learner of experiment {exp.id}; allowed: "
                f"{', '.join(labels)}",
            )
    if ema is not None:
        curves.one_smoothing(smooth or 1, ema)
    window = smooth if smooth is not None else (1 if ema is not None else default_smoothing(exp.episodes))
    data = curves.learning_curves(s, exp, metric, min(POINTS, exp.episodes), False, window, ema)
    body = curves_figure(data, band=band, shown=shown, title=title, fmt=fmt)
    return Figure(body, f"experiment-{exp.id}-{metric}.{fmt}")


def fitted_limits(means: list[np.ndarray]) -> tuple[float, float] | None:
    """The y-limits that fit the means, padded by 8% (the dashboard's rule): a band is clipped, not fitted."""
    values = np.concatenate([m[np.isfinite(m)] for m in means]) if means else np.empty(0)
    if values.size == 0:
        return None
    lo, hi = float(values.min()), float(values.max())
    pad = 0.08 * (hi - lo) if hi > lo else max(1.0, abs(hi) * 0.1)
    return lo - pad, hi + pad


def curves_figure(curves: dict[str, Any], *, band: Band, shown: set[str] | None, title: str, fmt: Format) -> bytes:
    """An experiment's learning curves (services/curves.learning_curves' result): per learner shown, the mean
    over runs with its band, stage boundaries dotted."""
    from matplotlib import rc_context
    from matplotlib.figure import Figure

    learners = [c for c in curves["learners"] if shown is None or c["learner"] in shown]
    with _DRAWING, rc_context(RC):
        fig = Figure(figsize=(6.4, 3.6), layout="constrained")
        ax = fig.add_subplot()
        means = []
        colours = learner_colours([(c["learner"], c["kind"]) for c in curves["learners"]])
        for c in learners:
            x = (np.asarray(c["episode"], float) + np.asarray(c["episode_last"], float)) / 2 + 1
            mean = np.asarray(c["mean"], float)
            colour = colours[c["learner"]]
            if band in ("sd", "both"):
                sd = np.nan_to_num(np.asarray(c["std"], float))
                ax.fill_between(x, mean - sd, mean + sd, color=colour, alpha=0.15, lw=0)
            if band in ("ci95", "both"):
                half = np.nan_to_num(np.asarray(c["ci95"], float))
                ax.fill_between(x, mean - half, mean + half, color=colour, alpha=0.3, lw=0)
            ax.plot(x, mean, color=colour, lw=1.4, label=f"{c['learner']} ({c['runs']} run{'s' * (c['runs'] != 1)})")
            means.append(mean)
        for stage in (curves.get("stages") or [])[1:]:
            ax.axvline(stage["first_episode"] + 0.5, color="#555555", ls=":", lw=1)
        limits = fitted_limits(means)
        if limits:
            ax.set_ylim(*limits)
        ax.set_xlim(1, max(1, curves["episodes"]))
        ax.set_xlabel("episode")
        ax.set_ylabel(METRIC_LABELS.get(curves["metric"], curves["metric"]))
        if title:
            ax.set_title(title, fontsize=10)
        if learners:
            ax.legend(frameon=False, fontsize=8)
        ax.grid(alpha=0.25, lw=0.5)
        return _encode(fig, fmt)


def _encode(fig: Any, fmt: Format) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format=fmt, dpi=200 if fmt == "png" else None, metadata=METADATA[fmt])
    return buffer.getvalue()


def study_results_figure(s: Session, study_id: int, fmt: Format, *, metric: str) -> Figure:
    """The study page's results chart as a file: `metric` against the study's first axis, a line per learner
    (and value of any other axis), 95% confidence intervals as error bars."""
    from matplotlib import rc_context

    from learners.analysis.figure_files import pyplot

    study = studies.get(s, study_id)
    rows = results_rows(study_results.point_runs(s, study), metric)
    with _DRAWING, rc_context(RC):
        fig = results_figure(rows, study.axes, metric)
        try:
            body = _encode(fig, fmt)
        finally:
            pyplot().close(fig)
    return Figure(body, f"study-{study.id}-{metric}.{fmt}")

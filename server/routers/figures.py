"""Figures for a paper: /api/experiments/{id}/figures/curves.{svg,pdf,png}, an experiment's learning curves, and
/api/studies/{id}/figures/results.{svg,pdf,png}, a study's result against its axis with 95% CI bars."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path, Query, Response

from server.deps import SessionDep
from server.schemas.common import INVALID, NOT_FOUND
from server.schemas.curves import Metric
from server.schemas.studies import FinalMetric
from server.services import figures

router = APIRouter(tags=["figures"], responses={**INVALID, **NOT_FOUND})

ExperimentId = Annotated[int, Path(ge=1, le=2**62, description="the experiment's id")]
StudyId = Annotated[int, Path(ge=1, le=2**62, description="the study's id")]
FigureFormat = Annotated[figures.Format, Path(description="svg (text as paths), pdf (fonts embedded) or png (200 dpi)")]
FIGURE = {media: {"schema": {"type": "string", "format": "binary"}} for media in figures.MEDIA_TYPES.values()}


@router.get(
    "/experiments/{experiment_id}/figures/curves.{fmt}",
    summary="Learning curves as a figure (SVG, PDF or PNG)",
    responses={200: {"content": FIGURE, "description": "the figure file"}},
    response_class=Response,
)
def curves_figure(
    experiment_id: ExperimentId,
    fmt: FigureFormat,
    session: SessionDep,
    metric: Annotated[Metric, Query(description="which per-episode value")] = "objective",
    smooth: Annotated[
        int | None,
        Query(ge=1, le=100_000, description="moving-average window in episodes (default: 2% of the run, as the page)"),
    ] = None,
    ema: Annotated[
        float | None,
        Query(ge=0, lt=1, description="instead of smooth: TensorBoard's exponential average with this weight"),
    ] = None,
    band: Annotated[figures.Band, Query(description="sd, ci95 (the mean's 95% interval), both or none")] = "sd",
    learners: Annotated[
        str | None, Query(max_length=2000, description="comma-separated learner labels to draw (default: all)")
    ] = None,
    title: Annotated[str, Query(max_length=200, description="a title above the chart (default: none)")] = "",
) -> Response:
    """The chart of the experiment page, with the same query parameters as its URL, drawn by the server from the
    same data and palette: for a paper or a slide. The file's name says the experiment and the metric."""
    figure = figures.experiment_curves_figure(
        session, experiment_id, fmt, metric=metric, smooth=smooth, ema=ema, band=band, learners=learners, title=title
    )
    return _download(figure, fmt)


@router.get(
    "/studies/{study_id}/figures/results.{fmt}",
    summary="A study's results as a figure (SVG, PDF or PNG)",
    responses={200: {"content": FIGURE, "description": "the figure file"}},
    response_class=Response,
)
def results_figure(
    study_id: StudyId,
    fmt: FigureFormat,
    session: SessionDep,
    metric: Annotated[FinalMetric, Query(description="which final metric (default: the final performance)")] = (
        "final_performance"
    ),
) -> Response:
    """The study page's results chart drawn by the server: `metric`'s mean over runs against the study's first
    axis, a line per learner (and per value of any other axis), with 95% confidence intervals (Student's t)."""
    figure = figures.study_results_figure(session, study_id, fmt, metric=metric)
    return _download(figure, fmt)


def _download(figure: figures.Figure, fmt: figures.Format) -> Response:
    headers = {"Content-Disposition": f'attachment; filename="{figure.filename}"'}
    return Response(figure.body, media_type=figures.MEDIA_TYPES[fmt], headers=headers)

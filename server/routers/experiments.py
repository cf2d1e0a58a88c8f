"""/api/experiments: create, list, read, cancel, delete, and each experiment's runs."""

# No `from __future__ import annotations`: the request body's class is made per app (it carries the server's
# limits), and FastAPI can only see such a class when annotations are evaluated where the route is defined.
from typing import Annotated, Any

from fastapi import APIRouter, Path, Query, Response, status
from fastapi.params import Depends

from learners.study import Axis, point_at
from server.db.models import ExperimentRecord
from server.deps import DatabaseDep, SessionDep, SettingsDep, SupervisorDep
from server.schemas.common import INVALID, NOT_FOUND, Page, error
from server.schemas.experiments import (
    ExperimentConfig,
    ExperimentDetail,
    ExperimentSummary,
    LearnerConfig,
    Progress,
    RunOut,
    StageOut,
    StudyRef,
    limited,
)
from server.services import experiments as service
from server.settings import Settings
from server.status import Status

ExperimentId = Annotated[int, Path(ge=1, le=2**62, description="the experiment's id")]
WRITE_ERRORS: dict[int | str, dict[str, Any]] = {
    400: error("the body is not readable JSON"),
    413: error("the request body is larger than this server accepts"),
}


def _study(exp: ExperimentRecord) -> StudyRef | None:
    study = exp.study
    if study is None or exp.study_point is None:
        return None
    values = point_at([Axis(a["path"], a["values"]) for a in study.axes], exp.study_point)
    return StudyRef(id=study.id, name=study.name, point=exp.study_point, values=values)


def _summary(exp: ExperimentRecord, progress: Progress) -> dict[str, Any]:
    return {
        "id": exp.id,
        "name": exp.name,
        "status": exp.status,
        "preset": exp.scenario_request.get("preset", ""),
        "learners": [le["label"] for le in exp.learners],
        "episodes": exp.episodes,
        "runs": exp.runs_per_learner,
        "created_at": exp.created_at,
        "updated_at": exp.updated_at,
        "finished_at": exp.finished_at,
        "progress": progress,
        "study": _study(exp),
    }


def _detail(exp: ExperimentRecord, progress: Progress) -> ExperimentDetail:
    config = ExperimentConfig(
        scenario_request=exp.scenario_request,
        scenario=exp.scenario,
        learners=[LearnerConfig(**le) for le in exp.learners],
        episodes=exp.episodes,
        runs=exp.runs_per_learner,
        seed=exp.seed,
        eval_every=exp.eval_every,
        eval_starts=exp.eval_starts,
        checkpoint_every=exp.checkpoint_every,
        stages=None if exp.stages is None else [StageOut(index=i, **st) for i, st in enumerate(exp.stages)],
        start=exp.start,
    )
    return ExperimentDetail(**_summary(exp, progress), config=config)


def build(guard: list[Depends], settings: Settings) -> APIRouter:
    router = APIRouter(prefix="/experiments", tags=["experiments"], responses=INVALID)
    # The guarded operations document their 401 only when there is a guard.
    auth = {401: error("this server has a token: send 'Authorization: Bearer <token>'")} if guard else {}
    ExperimentCreate = limited(settings.max_episodes, settings.max_runs)  # noqa: N806 - a class

    @router.post(
        "",
        status_code=status.HTTP_201_CREATED,
        summary="Create an experiment",
        dependencies=guard,
        responses={
            **WRITE_ERRORS,
            **auth,
            429: error("the server's queue is full; the Retry-After header says when to try again"),
        },
    )
    def create(
        body: ExperimentCreate, db: DatabaseDep, settings: SettingsDep, supervisor: SupervisorDep, response: Response
    ) -> ExperimentDetail:
        """Queue an experiment: every learner x `runs` runs of `episodes` episodes on one scenario, or of
        `stages`: a staged training, each stage a scenario and its episodes, the learner carried from one stage
        to the next (a first stage may start from stored networks: `stages[0].start`).

        The scenario is a preset with optional changes; each learner a kind with optional parameters. Anything
        invalid (an unknown preset or learner kind, a parameter out of its range, more episodes or runs than this
        server allows) is a 422 that names each bad field and what is allowed. Run r of every learner gets the
        same seed, derived from the experiment's seed, so all learners meet the same episode starts.
        """
        experiment_id = service.create(db, settings, body)
        supervisor.wake()
        response.headers["Location"] = f"/api/experiments/{experiment_id}"
        with db.read() as s:
            exp = service.get(s, experiment_id)
            return _detail(exp, service.progress(s, [exp])[exp.id])

    @router.get("", summary="List experiments")
    def list_experiments(
        session: SessionDep,
        status_: Annotated[Status | None, Query(alias="status", description="only experiments in this status")] = None,
        study: Annotated[int | None, Query(ge=1, le=2**62, description="only the points of this study")] = None,
        standalone: Annotated[
            bool | None, Query(description="true: only experiments of no study; false: only points")
        ] = None,
        limit: Annotated[int, Query(ge=1, le=200)] = 50,
        offset: Annotated[int, Query(ge=0, le=2**62)] = 0,
    ) -> Page[ExperimentSummary]:
        """Newest first, with each experiment's status and progress (and the study it is a point of, if any)."""
        items, total = service.page(session, status_, limit, offset, study=study, standalone=standalone)
        progress = service.progress(session, items)
        return Page[ExperimentSummary](
            items=[ExperimentSummary(**_summary(e, progress[e.id])) for e in items],
            total=total,
            limit=limit,
            offset=offset,
        )

    @router.get("/{experiment_id}", summary="One experiment", responses=NOT_FOUND)
    def get_experiment(experiment_id: ExperimentId, session: SessionDep) -> ExperimentDetail:
        """Its configuration (the full scenario, every learner parameter), status and progress: runs and
        episodes done of total, the current rate (episodes per second) and the estimated time to go."""
        exp = service.get(session, experiment_id)
        return _detail(exp, service.progress(session, [exp])[exp.id])

    @router.post(
        "/{experiment_id}/cancel",
        summary="Cancel an experiment",
        dependencies=guard,
        responses={**NOT_FOUND, **auth, 409: error("the experiment is a point of a study: cancel the study")},
    )
    def cancel(experiment_id: ExperimentId, db: DatabaseDep, supervisor: SupervisorDep) -> ExperimentDetail:
        """Queued runs are cancelled at once; running runs stop within seconds and keep every curve point they
        produced. The answer is the experiment as it is then (`cancelled`).

        Cancelling an experiment that has already ended (`done`, `failed` or `cancelled`) changes nothing and
        answers 200 with it as it is, its status saying how it ended: a cancel asks that nothing of it runs any
        more, which holds, and a cancel that crosses the last run's end is not an error to handle."""
        service.cancel(db, supervisor, experiment_id)
        with db.read() as s:
            exp = service.get(s, experiment_id)
            return _detail(exp, service.progress(s, [exp])[exp.id])

    @router.delete(
        "/{experiment_id}",
        status_code=status.HTTP_204_NO_CONTENT,
        summary="Delete an experiment",
        dependencies=guard,
        responses={**NOT_FOUND, **auth},
    )
    def delete(experiment_id: ExperimentId, db: DatabaseDep, supervisor: SupervisorDep) -> Response:
        """Delete the experiment with its runs, curves, checkpoints and networks; running workers are killed."""
        service.delete(db, supervisor, experiment_id)
        return Response(status_code=status.HTTP_204_NO_CONTENT)

    @router.get("/{experiment_id}/runs", summary="An experiment's runs", responses=NOT_FOUND)
    def runs(experiment_id: ExperimentId, session: SessionDep) -> list[RunOut]:
        """Every run: learner, seed, status, episodes done, restarts, final performance, network and error."""
        return [RunOut(**r) for r in service.runs(session, experiment_id)]

    return router

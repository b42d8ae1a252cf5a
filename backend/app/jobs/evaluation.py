"""The evaluation kind: given designs on a scenario list or a robustness matrix, every metric per design
per scenario, and optionally their sensitivity (wheelchair.evaluate), from the batched kernel in seconds."""

from typing import Any

from sqlalchemy import String
from sqlalchemy.orm import Mapped, Session, mapped_column

from backend.app import crud
from backend.app.api.convert import check_evaluation
from backend.app.core.config import Settings
from backend.app.jobs.registry import JobKind, JobRun, register, reuse_identical
from backend.app.models import Base, JobMixin
from backend.app.schemas import EvaluationCreate, EvaluationPublic, EvaluationsPublic
from wheelchair.evaluate import EvaluationRequest, evaluate


class Evaluation(JobMixin, Base):
    """Designs evaluated on scenarios: the request, and when done every metric (and sensitivity)."""

    __tablename__ = "evaluations"

    request: Mapped[dict[str, Any]]
    label: Mapped[str | None] = mapped_column(String(200))
    result: Mapped[dict[str, Any] | None]


def columns(body: EvaluationCreate, settings: Settings) -> dict[str, Any]:
    """The new row's request, checked against the service's limits (422 otherwise); each design's values in name
    order, so that one design is one request whatever the order it was sent in (see `reuse`)."""
    request = check_evaluation(body, settings)
    request["designs"] = [dict(sorted(design.items())) for design in request["designs"]]
    return {"request": request, "label": body.label}


def to_public(job: Evaluation) -> EvaluationPublic:
    return EvaluationPublic.model_validate({
        "id": job.id, "status": job.status, "error": job.error, "label": job.label, "request": job.request,
        "result": job.result, "created_at": crud.as_utc(job.created_at), "started_at": crud.as_utc(job.started_at),
        "finished_at": crud.as_utc(job.finished_at),
    })


def run(job: Evaluation, run: JobRun) -> dict[str, Any]:
    """Evaluate the designs; a cancel requested meanwhile ends it cancelled (with its result)."""
    result = evaluate(EvaluationRequest.model_validate(job.request)).to_dict()
    return {"result": result, "stopped": run.should_stop()}


def store(_session: Session, job: Evaluation, outcome: dict[str, Any]) -> bool:
    job.result = crud.to_jsonable(outcome["result"])
    return bool(outcome.get("stopped"))


KIND = register(JobKind(
    name="evaluation",
    path="evaluations",
    table=Evaluation,
    create_model=EvaluationCreate,
    public_model=EvaluationPublic,
    page_model=EvaluationsPublic,
    columns=columns,
    to_public=to_public,
    limit_setting="MAX_ACTIVE_EVALUATIONS_PER_KEY",
    task="wheelchair.run_evaluation",
    queue="simulations",  # a few seconds each, beside the single simulations
    runner=run,
    store=store,
    event_exclude=frozenset({"result"}),
    id_param="evaluation_id",
    reuse=reuse_identical(Evaluation),
))

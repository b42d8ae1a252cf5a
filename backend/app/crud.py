"""Persistence: every read and write of jobs, progress, fronts and simulations (API and worker)."""

import math
from collections.abc import Mapping, Sequence
from datetime import datetime, timedelta, timezone
from typing import Any, TypeVar, cast

from sqlalchemy import CursorResult, Update, delete, func, or_, select, update
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from backend.app.models import (
    TERMINAL,
    JobStatus,
    Optimisation,
    OptimisationProgress,
    ParetoSolution,
    Simulation,
    new_id,
    utcnow,
)


def to_jsonable(value: Any) -> Any:
    """Plain JSON types: numpy arrays and scalars converted, NaN and inf replaced by None."""
    if isinstance(value, Mapping):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        return to_jsonable(value.tolist())
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, bool) or value is None or isinstance(value, (str, int)):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if hasattr(value, "item"):
        return to_jsonable(value.item())
    return value


def _finite_or_none(value: Any) -> float | None:
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


Job = Optimisation | Simulation
J = TypeVar("J", Optimisation, Simulation)  # one kind of job, the same in and out
ACTIVE = (JobStatus.queued.value, JobStatus.running.value)
TERMINAL_VALUES = frozenset(s.value for s in TERMINAL)


def _rows_changed(session: Session, statement: Update) -> int:
    """Rows an UPDATE changed (Session.execute is typed as returning a Result, which has no rowcount)."""
    return cast(CursorResult, session.execute(statement)).rowcount


def _owned(job: J | None, owner: str | None) -> J | None:
    return job if job is not None and (owner is None or job.owner == owner) else None


def _page(session: Session, model: type[Job], owner: str | None, status: str | None, skip: int, limit: int):
    query = select(model)
    count = select(func.count()).select_from(model)
    for condition in (
        model.owner == owner if owner is not None else None,
        model.status == status if status is not None else None,
    ):
        if condition is not None:
            query, count = query.where(condition), count.where(condition)
    rows = session.scalars(query.order_by(model.created_at.desc()).offset(skip).limit(limit)).all()
    return rows, session.scalar(count) or 0


def count_active(session: Session, model: type[Job], owner: str) -> int:
    """Queued and running jobs of one owner."""
    return session.scalar(select(func.count()).select_from(model).where(model.owner == owner, model.status.in_(ACTIVE))) or 0


def mark_unsent(session: Session, model: type[Job], job_id: str) -> None:
    """The task could not be sent: the recovery sweep sends it at its next pass."""
    session.execute(update(model).where(model.id == job_id).values(enqueued_at=None))
    session.commit()


# --- optimisations: API side ------------------------------------------------------------------


def create_optimisation(
    session: Session, *, spec: dict[str, Any], n_gen: int, name: str | None, owner: str = ""
) -> Optimisation:
    """Insert a queued optimisation."""
    job_id = new_id()  # also the Celery task id
    job = Optimisation(
        id=job_id, task_id=job_id, owner=owner, spec=to_jsonable(spec), n_gen=n_gen, name=name,
        status=JobStatus.queued.value, enqueued_at=utcnow(),
    )
    session.add(job)
    session.commit()
    return job


def get_optimisation(session: Session, job_id: str, owner: str | None = None) -> Optimisation | None:
    """One optimisation by id (None if it belongs to another owner; owner None = any)."""
    return _owned(session.get(Optimisation, job_id), owner)


def list_optimisations(
    session: Session, *, owner: str | None = None, status: str | None = None, skip: int = 0, limit: int = 100
) -> tuple[Sequence[Optimisation], int]:
    """A page of one owner's optimisations, newest first, and the total count for the filter."""
    return _page(session, Optimisation, owner, status, skip, limit)


def list_progress(session: Session, job_id: str, after: int = -1) -> Sequence[OptimisationProgress]:
    """Progress rows of a job with generation > after, in order."""
    query = (
        select(OptimisationProgress)
        .where(OptimisationProgress.optimisation_id == job_id, OptimisationProgress.generation > after)
        .order_by(OptimisationProgress.generation)
    )
    return session.scalars(query).all()


def list_solutions(session: Session, job_id: str) -> Sequence[ParetoSolution]:
    """The stored Pareto set of a job, in order."""
    query = select(ParetoSolution).where(ParetoSolution.optimisation_id == job_id).order_by(ParetoSolution.position)
    return session.scalars(query).all()


def request_cancel(session: Session, job: Optimisation) -> Optimisation:
    """Cancel: a queued job becomes cancelled at once, a running one stops at its next generation."""
    if job.status in TERMINAL_VALUES:
        return job
    job.cancel_requested = True
    if job.status == JobStatus.queued.value:
        job.status = JobStatus.cancelled.value
        job.finished_at = utcnow()
    session.commit()
    return job


def delete_optimisation(session: Session, job: Optimisation) -> None:
    """Delete a job with its progress and front (a running worker notices and stops)."""
    session.execute(delete(OptimisationProgress).where(OptimisationProgress.optimisation_id == job.id))
    session.execute(delete(ParetoSolution).where(ParetoSolution.optimisation_id == job.id))
    session.delete(job)
    session.commit()


# --- leases: a worker claims a job, keeps it alive, and loses it to a newer claim ----------------


def claim_job(session: Session, model: type[J], job_id: str, *, stale_after: float, max_attempts: int) -> J | None:
    """Start (or restart) a job for this worker: its `attempts`, incremented here, is the claim.

    None, leaving the job alone, if it is gone, finished, or running with a fresh heartbeat (a
    duplicate message: another worker holds it). A job already started max_attempts times fails
    with that reason. The conditional UPDATE on `attempts` lets one claim win a race.
    """
    job = session.get(model, job_id)
    if job is None or job.status in TERMINAL_VALUES:
        session.rollback()
        return None
    now = utcnow()
    if getattr(job, "cancel_requested", False):
        _finish(job, JobStatus.cancelled)
        session.commit()
        return None
    heartbeat = as_utc(job.heartbeat_at)
    if job.status == JobStatus.running.value and heartbeat is not None and heartbeat > now - timedelta(seconds=stale_after):
        session.rollback()
        return None
    if job.attempts >= max_attempts:
        job.error = (
            f"given up after {job.attempts} starts (MAX_JOB_ATTEMPTS={max_attempts}): its worker was lost each time"
            + (f"; last error: {job.error}" if job.error else "")
        )
        _finish(job, JobStatus.failed)
        session.commit()
        return None
    claimed = _rows_changed(
        session,
        update(model)
        .where(model.id == job_id, model.attempts == job.attempts, model.status.in_(ACTIVE))
        .values(
            status=JobStatus.running.value,
            attempts=job.attempts + 1,
            heartbeat_at=now,
            started_at=func.coalesce(model.started_at, now),
            updated_at=now,
        ),
    )
    session.commit()
    if claimed != 1:
        return None
    session.refresh(job)
    return job


def _held(model: type[Job], job_id: str, attempt: int):
    return (model.id == job_id, model.attempts == attempt, model.status == JobStatus.running.value)


def heartbeat(session: Session, model: type[Job], job_id: str, attempt: int) -> bool:
    """Refresh the lease of claim `attempt`; False once the claim is lost (requeued, reclaimed, deleted)."""
    held = _rows_changed(session, update(model).where(*_held(model, job_id, attempt)).values(heartbeat_at=utcnow()))
    session.commit()
    return held == 1


def requeue_stale(session: Session, model: type[Job], *, stale_after: float) -> list[str]:
    """Running jobs whose heartbeat is older than stale_after s go back to queued; returns their ids."""
    now = utcnow()
    stale = (
        model.status == JobStatus.running.value,
        or_(model.heartbeat_at.is_(None), model.heartbeat_at < now - timedelta(seconds=stale_after)),
    )
    requeued = []
    for job_id, attempts in session.execute(select(model.id, model.attempts).where(*stale)).all():
        values = dict(status=JobStatus.queued.value, enqueued_at=now)
        if _rows_changed(session, update(model).where(model.id == job_id, model.attempts == attempts, *stale).values(**values)):
            requeued.append(job_id)
    session.commit()
    return requeued


def due_for_resend(session: Session, model: type[Job], *, requeue_after: float) -> list[str]:
    """Queued jobs whose message was sent more than requeue_after s ago (or never); marks them sent now."""
    now = utcnow()
    due = (
        model.status == JobStatus.queued.value,
        or_(model.enqueued_at.is_(None), model.enqueued_at < now - timedelta(seconds=requeue_after)),
    )
    resend = []
    for job_id in session.scalars(select(model.id).where(*due)).all():
        if _rows_changed(session, update(model).where(model.id == job_id, *due).values(enqueued_at=now)):
            resend.append(job_id)
    session.commit()
    return resend


# --- optimisations: worker side ---------------------------------------------------------------


def start_optimisation(
    session: Session, job_id: str, *, stale_after: float = 60.0, max_attempts: int = 5
) -> Optimisation | None:
    """Claim an optimisation (see claim_job); None if this worker must not run it."""
    return claim_job(session, Optimisation, job_id, stale_after=stale_after, max_attempts=max_attempts)


def record_progress(
    session: Session,
    job_id: str,
    *,
    attempt: int | None = None,
    generation: int,
    n_gen: int,
    n_eval: int,
    elapsed: float,
    eta: float | None,
    hypervolume: float | None,
    X: Any = None,
    F: Any = None,
    checkpoint: bytes | None = None,
) -> bool:
    """Store one generation's progress (see record_generations)."""
    row = dict(generation=generation, n_gen=n_gen, n_eval=n_eval, elapsed=elapsed, eta=eta, hypervolume=hypervolume,
               n_front=0 if F is None else len(F))
    return record_generations(session, job_id, [row], attempt=attempt, X=X, F=F, checkpoint=checkpoint)


def record_generations(
    session: Session,
    job_id: str,
    rows: Sequence[dict[str, Any]],
    *,
    attempt: int | None = None,
    X: Any = None,
    F: Any = None,
    checkpoint: bytes | None = None,
) -> bool:
    """Store the progress of consecutive generations, the current front and the checkpoint of the last one.

    One transaction, so that a resumed run starts right after the last stored checkpoint. Each
    row has generation, n_gen, n_eval, elapsed, eta, hypervolume and n_front. With `attempt`,
    only while that claim holds; returns False (nothing written) once it is lost.
    """
    last = rows[-1]
    eta, hypervolume = _finite_or_none(last["eta"]), _finite_or_none(last["hypervolume"])
    condition = _held(Optimisation, job_id, attempt) if attempt is not None else (Optimisation.id == job_id,)
    now = utcnow()
    values: dict[str, Any] = dict(
        generation=int(last["generation"]), n_eval=int(last["n_eval"]), elapsed=float(last["elapsed"]), eta=eta,
        hypervolume=hypervolume, updated_at=now, heartbeat_at=now,
    )
    if X is not None and F is not None:  # otherwise the stored live front stays as it is
        values["live_front"] = to_jsonable({"X": X, "F": F})
    if checkpoint is not None:
        values.update(checkpoint=bytes(checkpoint), checkpoint_generation=int(last["generation"]))
    if _rows_changed(session, update(Optimisation).where(*condition).values(**values)) != 1:
        session.rollback()
        return False
    generations = [int(r["generation"]) for r in rows]
    existing = {
        row.generation: row
        for row in session.scalars(
            select(OptimisationProgress).where(
                OptimisationProgress.optimisation_id == job_id, OptimisationProgress.generation.in_(generations)
            )
        )
    }
    for r in rows:
        row_values = dict(
            n_gen=int(r["n_gen"]), n_eval=int(r["n_eval"]), elapsed=float(r["elapsed"]),
            eta=_finite_or_none(r["eta"]), hypervolume=_finite_or_none(r["hypervolume"]), n_front=int(r["n_front"]),
        )
        row = existing.get(int(r["generation"]))
        if row is None:
            session.add(OptimisationProgress(optimisation_id=job_id, generation=int(r["generation"]), **row_values))
        else:  # the same generation again after a resume from an older checkpoint
            for key, value in row_values.items():
                setattr(row, key, value)
    try:
        session.commit()
    except IntegrityError:  # deleted meanwhile
        session.rollback()
        return False
    return True


def save_checkpoint(session: Session, job_id: str, state: bytes) -> None:
    """Keep the optimiser state of the latest generation."""
    session.execute(
        update(Optimisation).where(Optimisation.id == job_id).values(checkpoint=bytes(state), updated_at=utcnow())
    )
    session.commit()


def load_checkpoint(session: Session, job_id: str) -> bytes | None:
    """The stored optimiser state, or None."""
    return session.scalar(select(Optimisation.checkpoint).where(Optimisation.id == job_id))


def should_stop(session: Session, job_id: str, attempt: int | None = None) -> bool:
    """True once a cancel was requested, the job was deleted or (with attempt) the claim was lost."""
    row = session.execute(
        select(Optimisation.cancel_requested, Optimisation.attempts, Optimisation.status).where(Optimisation.id == job_id)
    ).first()
    if row is None or row.cancel_requested:
        return True
    return attempt is not None and (row.attempts != attempt or row.status != JobStatus.running.value)


def _running_claim(session: Session, model: type[J], job_id: str, attempt: int | None) -> J | None:
    """The job if claim `attempt` still holds it (attempt None: if it exists)."""
    job = session.get(model, job_id)
    if job is None or (attempt is not None and (job.attempts != attempt or job.status != JobStatus.running.value)):
        return None
    return job


def finish_optimisation(session: Session, job_id: str, result: dict[str, Any], attempt: int | None = None) -> bool:
    """Store the final result and its Pareto set (cancelled if stopped on request); False if the claim was lost."""
    job = _running_claim(session, Optimisation, job_id, attempt)
    if job is None:
        session.rollback()
        return False
    result = to_jsonable(result)
    X, F = result.pop("X", []) or [], result.pop("F", []) or []
    session.execute(delete(ParetoSolution).where(ParetoSolution.optimisation_id == job_id))
    session.add_all(
        ParetoSolution(optimisation_id=job_id, position=i, x=list(x), f=list(f)) for i, (x, f) in enumerate(zip(X, F))
    )
    job.result = result
    job.n_eval = int(result.get("n_eval") or job.n_eval)
    job.generation = int(result.get("n_gen") or job.generation)
    job.eta = 0.0
    stopped = bool(result.get("stopped"))
    _finish(job, JobStatus.cancelled if stopped and job.cancel_requested else JobStatus.succeeded)
    session.commit()
    return True


def fail_optimisation(session: Session, job_id: str, error: str, attempt: int | None = None) -> bool:
    """Record a failure and its reason; False if the claim was lost."""
    return _fail(session, Optimisation, job_id, error, attempt)


def _fail(session: Session, model: type[J], job_id: str, error: str, attempt: int | None) -> bool:
    job = _running_claim(session, model, job_id, attempt)
    if job is None:
        session.rollback()
        return False
    job.error = error
    _finish(job, JobStatus.failed)
    session.commit()
    return True


def _finish(job: Job, status: JobStatus) -> None:
    job.status = status.value
    job.finished_at = utcnow()


# --- simulations ------------------------------------------------------------------------------


def create_simulation(session: Session, request: dict[str, Any], owner: str = "") -> Simulation:
    """Insert a queued simulation."""
    sim_id = new_id()  # also the Celery task id
    sim = Simulation(
        id=sim_id, task_id=sim_id, owner=owner, request=to_jsonable(request), status=JobStatus.queued.value,
        enqueued_at=utcnow(),
    )
    session.add(sim)
    session.commit()
    return sim


def get_simulation(session: Session, sim_id: str, owner: str | None = None) -> Simulation | None:
    """One simulation by id (None if it belongs to another owner; owner None = any)."""
    return _owned(session.get(Simulation, sim_id), owner)


def list_simulations(
    session: Session, *, owner: str | None = None, status: str | None = None, skip: int = 0, limit: int = 100
) -> tuple[Sequence[Simulation], int]:
    """A page of one owner's simulations, newest first, and the total count for the filter."""
    return _page(session, Simulation, owner, status, skip, limit)


def delete_simulation(session: Session, sim: Simulation) -> None:
    """Delete a simulation."""
    session.delete(sim)
    session.commit()


def start_simulation(
    session: Session, sim_id: str, *, stale_after: float = 60.0, max_attempts: int = 5
) -> Simulation | None:
    """Claim a simulation (see claim_job); None if this worker must not run it."""
    return claim_job(session, Simulation, sim_id, stale_after=stale_after, max_attempts=max_attempts)


def finish_simulation(
    session: Session, sim_id: str, summary: dict[str, Any], histories: dict[str, Any], attempt: int | None = None
) -> bool:
    """Store a simulation's summary and histories; False if the claim was lost."""
    sim = _running_claim(session, Simulation, sim_id, attempt)
    if sim is None:
        session.rollback()
        return False
    sim.summary = to_jsonable(summary)
    sim.histories = to_jsonable(histories)
    _finish(sim, JobStatus.succeeded)
    session.commit()
    return True


def fail_simulation(session: Session, sim_id: str, error: str, attempt: int | None = None) -> bool:
    """Record a simulation failure and its reason; False if the claim was lost."""
    return _fail(session, Simulation, sim_id, error, attempt)


def as_utc(value: datetime | None) -> datetime | None:
    """SQLite returns naive datetimes; they are stored in UTC."""
    if value is None or value.tzinfo is not None:
        return value
    return value.replace(tzinfo=timezone.utc)

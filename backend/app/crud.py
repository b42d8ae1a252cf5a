"""Persistence: every read and write of jobs, progress, fronts and simulations (API and worker)."""

import math
from collections.abc import Mapping, Sequence
from datetime import datetime, timezone
from typing import Any

from sqlalchemy import delete, func, select, update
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


# --- optimisations: API side ------------------------------------------------------------------


def create_optimisation(session: Session, *, spec: dict[str, Any], n_gen: int, name: str | None) -> Optimisation:
    """Insert a queued optimisation."""
    job_id = new_id()  # also the Celery task id
    job = Optimisation(id=job_id, task_id=job_id, spec=to_jsonable(spec), n_gen=n_gen, name=name, status=JobStatus.queued.value)
    session.add(job)
    session.commit()
    return job


def get_optimisation(session: Session, job_id: str) -> Optimisation | None:
    """One optimisation by id."""
    return session.get(Optimisation, job_id)


def list_optimisations(
    session: Session, *, status: str | None = None, skip: int = 0, limit: int = 100
) -> tuple[Sequence[Optimisation], int]:
    """A page of optimisations, newest first, and the total count for the filter."""
    query = select(Optimisation)
    count = select(func.count()).select_from(Optimisation)
    if status is not None:
        query = query.where(Optimisation.status == status)
        count = count.where(Optimisation.status == status)
    rows = session.scalars(query.order_by(Optimisation.created_at.desc()).offset(skip).limit(limit)).all()
    return rows, session.scalar(count) or 0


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
    if job.status in {s.value for s in TERMINAL}:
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


# --- optimisations: worker side ---------------------------------------------------------------


def start_optimisation(session: Session, job_id: str) -> Optimisation | None:
    """Mark a job running (again, after a redelivery); None if it is gone, finished or cancelled."""
    job = session.get(Optimisation, job_id, with_for_update=True)
    if job is None or job.status in {s.value for s in TERMINAL}:
        session.rollback()
        return None
    if job.cancel_requested:
        _finish(job, JobStatus.cancelled)
        session.commit()
        return None
    job.status = JobStatus.running.value
    job.attempts += 1
    job.started_at = job.started_at or utcnow()
    job.error = None
    session.commit()
    return job


def record_progress(
    session: Session,
    job_id: str,
    *,
    generation: int,
    n_gen: int,
    n_eval: int,
    elapsed: float,
    eta: float | None,
    hypervolume: float | None,
    X: Any = None,
    F: Any = None,
    checkpointed: bool = False,
) -> None:
    """Store one generation's progress (idempotent per generation) and the current front.

    `checkpointed`: the checkpoint saved last belongs to this generation.
    """
    values = dict(
        n_gen=int(n_gen),
        n_eval=int(n_eval),
        elapsed=float(elapsed),
        eta=_finite_or_none(eta),
        hypervolume=_finite_or_none(hypervolume),
        n_front=0 if F is None else len(F),
    )
    live_front = None if X is None or F is None else to_jsonable({"X": X, "F": F})
    for _ in range(2):
        row = session.scalar(
            select(OptimisationProgress).where(
                OptimisationProgress.optimisation_id == job_id, OptimisationProgress.generation == generation
            )
        )
        if row is None:
            session.add(OptimisationProgress(optimisation_id=job_id, generation=int(generation), **values))
        else:
            for key, value in values.items():
                setattr(row, key, value)
        session.execute(
            update(Optimisation)
            .where(Optimisation.id == job_id)
            .values(
                generation=int(generation),
                n_eval=int(n_eval),
                elapsed=float(elapsed),
                eta=_finite_or_none(eta),
                hypervolume=values["hypervolume"],
                live_front=live_front,
                checkpoint_generation=int(generation) if checkpointed else Optimisation.checkpoint_generation,
                updated_at=utcnow(),
            )
        )
        try:
            session.commit()
            return
        except IntegrityError:  # the same generation written concurrently, or the job was deleted
            session.rollback()
            if session.get(Optimisation, job_id) is None:
                return


def save_checkpoint(session: Session, job_id: str, state: bytes) -> None:
    """Keep the optimiser state of the latest generation."""
    session.execute(
        update(Optimisation).where(Optimisation.id == job_id).values(checkpoint=bytes(state), updated_at=utcnow())
    )
    session.commit()


def load_checkpoint(session: Session, job_id: str) -> bytes | None:
    """The stored optimiser state, or None."""
    return session.scalar(select(Optimisation.checkpoint).where(Optimisation.id == job_id))


def should_stop(session: Session, job_id: str) -> bool:
    """True once a cancel was requested or the job was deleted."""
    flag = session.scalar(select(Optimisation.cancel_requested).where(Optimisation.id == job_id))
    return flag is None or bool(flag)


def finish_optimisation(session: Session, job_id: str, result: dict[str, Any]) -> None:
    """Store the final result and its Pareto set; cancelled if the run was stopped on request."""
    job = session.get(Optimisation, job_id)
    if job is None:
        return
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


def fail_optimisation(session: Session, job_id: str, error: str) -> None:
    """Record a failure and its reason."""
    job = session.get(Optimisation, job_id)
    if job is not None:
        job.error = error
        _finish(job, JobStatus.failed)
        session.commit()


def _finish(job: Optimisation | Simulation, status: JobStatus) -> None:
    job.status = status.value
    job.finished_at = utcnow()


# --- simulations ------------------------------------------------------------------------------


def create_simulation(session: Session, request: dict[str, Any]) -> Simulation:
    """Insert a queued simulation."""
    sim_id = new_id()  # also the Celery task id
    sim = Simulation(id=sim_id, task_id=sim_id, request=to_jsonable(request), status=JobStatus.queued.value)
    session.add(sim)
    session.commit()
    return sim


def get_simulation(session: Session, sim_id: str) -> Simulation | None:
    """One simulation by id."""
    return session.get(Simulation, sim_id)


def list_simulations(
    session: Session, *, status: str | None = None, skip: int = 0, limit: int = 100
) -> tuple[Sequence[Simulation], int]:
    """A page of simulations, newest first, and the total count for the filter."""
    query = select(Simulation)
    count = select(func.count()).select_from(Simulation)
    if status is not None:
        query = query.where(Simulation.status == status)
        count = count.where(Simulation.status == status)
    rows = session.scalars(query.order_by(Simulation.created_at.desc()).offset(skip).limit(limit)).all()
    return rows, session.scalar(count) or 0


def delete_simulation(session: Session, sim: Simulation) -> None:
    """Delete a simulation."""
    session.delete(sim)
    session.commit()


def start_simulation(session: Session, sim_id: str) -> Simulation | None:
    """Mark a simulation running; None if it is gone or already finished."""
    sim = session.get(Simulation, sim_id)
    if sim is None or sim.status in {s.value for s in TERMINAL}:
        session.rollback()
        return None
    sim.status = JobStatus.running.value
    sim.started_at = utcnow()
    session.commit()
    return sim


def finish_simulation(session: Session, sim_id: str, summary: dict[str, Any], histories: dict[str, Any]) -> None:
    """Store a simulation's summary and histories."""
    sim = session.get(Simulation, sim_id)
    if sim is not None:
        sim.summary = to_jsonable(summary)
        sim.histories = to_jsonable(histories)
        _finish(sim, JobStatus.succeeded)
        session.commit()


def fail_simulation(session: Session, sim_id: str, error: str) -> None:
    """Record a simulation failure and its reason."""
    sim = session.get(Simulation, sim_id)
    if sim is not None:
        sim.error = error
        _finish(sim, JobStatus.failed)
        session.commit()


def as_utc(value: datetime | None) -> datetime | None:
    """SQLite returns naive datetimes; they are stored in UTC."""
    if value is None or value.tzinfo is not None:
        return value
    return value.replace(tzinfo=timezone.utc)

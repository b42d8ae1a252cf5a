"""Reads and writes of a study's own rows: progress batches, checkpoint, live front, result and Pareto set."""

from collections.abc import Sequence
from typing import Any, TypeVar

from sqlalchemy import delete, inspect, select, update
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session
from sqlalchemy.orm.exc import ObjectDeletedError

from backend.app.crud import finite_or_none, rows_changed, to_jsonable
from backend.app.jobs.optimisation.tables import Optimisation, OptimisationProgress, ParetoSolution
from backend.app.jobs.protocol import held
from wheelchair.front import Front
from backend.app.models import utcnow

StoredFront = TypeVar("StoredFront", bound=Front)


def record_progress(session: Session, job_id: str, *, attempt: int | None = None, generation: int, n_gen: int,
                    n_eval: int, elapsed: float, eta: float | None, hypervolume: float | None,
                    X: Any = None, F: Any = None, checkpoint: bytes | None = None) -> bool:
    """Store one generation's progress (see record_generations)."""
    row = dict(generation=generation, n_gen=n_gen, n_eval=n_eval, elapsed=elapsed, eta=eta, hypervolume=hypervolume,
               n_front=0 if F is None else len(F))
    return record_generations(session, job_id, [row], attempt=attempt, X=X, F=F, checkpoint=checkpoint)


def record_generations(session: Session, job_id: str, rows: Sequence[dict[str, Any]], *, attempt: int | None = None,
                       X: Any = None, F: Any = None, feasible: Any = None, checkpoint: bytes | None = None) -> bool:
    """Store the progress of consecutive generations, the current front and the checkpoint of the last one.

    One transaction, so that a resumed run starts right after the last stored checkpoint. Each
    row has generation, n_gen, n_eval, elapsed, eta, hypervolume and n_front. With `attempt`,
    only while that claim holds; returns False (nothing written) once it is lost.
    """
    last = rows[-1]
    condition = held(Optimisation, job_id, attempt) if attempt is not None else (Optimisation.id == job_id,)
    now = utcnow()
    values: dict[str, Any] = dict(
        generation=int(last["generation"]), n_eval=int(last["n_eval"]), elapsed=float(last["elapsed"]),
        eta=finite_or_none(last["eta"]), hypervolume=finite_or_none(last["hypervolume"]), updated_at=now,
        heartbeat_at=now,
    )
    if X is not None and F is not None:  # otherwise the stored live front stays as it is
        # feasible per design, so that a running study's views mark its infeasible designs too (JSON: no migration)
        live = {"X": X, "F": F} | ({} if feasible is None else {"feasible": [bool(v) for v in feasible]})
        values["live_front"] = to_jsonable(live)
    if checkpoint is not None:
        values.update(checkpoint=bytes(checkpoint), checkpoint_generation=int(last["generation"]))
    if rows_changed(session, update(Optimisation).where(*condition).values(**values)) != 1:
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
            eta=finite_or_none(r["eta"]), hypervolume=finite_or_none(r["hypervolume"]), n_front=int(r["n_front"]),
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


def store_result(session: Session, job: Optimisation, front: Front) -> bool:
    """Keep the final front: its designs one row each, the rest as the job's result; True if it was cancelled."""
    session.execute(delete(ParetoSolution).where(ParetoSolution.optimisation_id == job.id))
    session.add_all(ParetoSolution(optimisation_id=job.id, position=i, **row) for i, row in enumerate(_front_rows(front)))
    job.result = front.model_dump(mode="json", exclude=set(Front.DESIGN_COLUMNS))
    job.n_eval = front.n_eval
    job.generation = front.n_gen
    job.eta = 0.0
    job.stop_reason = front.termination_reason
    return front.stopped


def _front_rows(front: Front) -> list[dict[str, Any]]:
    """One dict of columns per design: x, f, g, feasible and metrics ({scenario: {metric: value}})."""
    return [{"x": x, "f": f, "g": g, "feasible": ok,
             "metrics": {scenario: {name: values[i] for name, values in by_metric.items()}
                         for scenario, by_metric in front.metrics.items()}}
            for i, (x, f, g, ok) in enumerate(zip(front.X, front.F, front.G, front.feasible))]


def stored_front(session: Session, job: Optimisation, model: type[StoredFront] = Front,  # type: ignore[assignment]
                 **fields: Any) -> StoredFront:
    """The final front of a finished job (one with a result), as `model` (a Front) with `fields` besides."""
    solutions, result = list_solutions(session, job.id), job.result or {}
    if not solutions and result.get("compromise") is not None:  # its rows went with a DELETE since the job was read
        raise ObjectDeletedError(inspect(job))  # a 404 (core/errors.py)
    return model.model_validate(result | fields | {
        "X": [s.x for s in solutions], "F": [s.f for s in solutions], "G": [s.g for s in solutions],
        "feasible": [s.feasible for s in solutions], "metrics": _metric_columns(result, solutions)})


def _metric_columns(result: dict[str, Any], solutions: Sequence[ParetoSolution]) -> dict[str, dict[str, list]]:
    """{scenario: {metric: [value per design]}} from the rows (an empty front has no metric)."""
    if not solutions:
        return {scenario["name"]: {} for scenario in result["scenarios"]}
    first = solutions[0].metrics
    return {scenario: {name: [s.metrics[scenario][name] for s in solutions] for name in by_metric}
            for scenario, by_metric in first.items()}

"""The optimisation kind: an NSGA-II study, followed live, with its Pareto front (tables, store, runner, routes)."""

from typing import Any

from backend.app.api.convert import build_spec
from backend.app.core.config import Settings
from backend.app.jobs.optimisation import runner, store
from backend.app.jobs.optimisation.routes import progress_events, router, to_public
from backend.app.jobs.optimisation.tables import Optimisation, OptimisationProgress, ParetoSolution
from backend.app.jobs.registry import JobKind, register
from backend.app.schemas import OptimisationCreate, OptimisationPublic, OptimisationsPublic

__all__ = ["KIND", "Optimisation", "OptimisationProgress", "ParetoSolution"]


def columns(body: OptimisationCreate, settings: Settings) -> dict[str, Any]:
    """The new row's spec, generations and name (422 if the science rejects the study or it exceeds a limit)."""
    spec = build_spec(body, settings)
    return {"spec": spec.to_dict(), "n_gen": spec.n_gen, "name": body.name}


KIND = register(JobKind(
    name="optimisation",
    path="optimisations",
    table=Optimisation,
    create_model=OptimisationCreate,
    public_model=OptimisationPublic,
    page_model=OptimisationsPublic,
    columns=columns,
    to_public=to_public,
    limit_setting="MAX_ACTIVE_STUDIES_PER_KEY",
    task="wheelchair.run_optimisation",
    queue="optimisations",
    runner=runner.run,
    store=store.store_result,
    progress=progress_events,
    event_exclude=frozenset({"spec"}),
    routes=router,
))

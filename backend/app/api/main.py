"""The v1 router: health, defaults and every registered job kind; all but health need an API key (when keys are set)."""

from collections.abc import Iterable

from fastapi import APIRouter, Depends

from backend.app.api.deps import get_owner
from backend.app.api.routes import defaults, health
from backend.app.jobs import KINDS, JobKind
from backend.app.jobs.optimisation import compare
from backend.app.jobs.routes import job_router


def api_router(kinds: Iterable[JobKind] | None = None) -> APIRouter:
    """The v1 routes, with the generic and own routes of each kind in `kinds` (all registered)."""
    router = APIRouter()
    router.include_router(health.router)
    router.include_router(defaults.router, dependencies=[Depends(get_owner)])
    if kinds is None or any(kind.name == "optimisation" for kind in kinds):  # before /optimisations/{job_id}
        router.include_router(compare.router, dependencies=[Depends(get_owner)])
    for kind in list(KINDS.values()) if kinds is None else kinds:
        router.include_router(job_router(kind), dependencies=[Depends(get_owner)])
    return router

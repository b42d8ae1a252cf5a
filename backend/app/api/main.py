"""The v1 router: one sub-router per resource; all but health need an API key (when keys are set)."""

from fastapi import APIRouter, Depends

from backend.app.api.deps import get_owner
from backend.app.api.routes import defaults, health, optimisations, simulations

api_router = APIRouter()
api_router.include_router(health.router)
for resource in (defaults, simulations, optimisations):
    api_router.include_router(resource.router, dependencies=[Depends(get_owner)])

"""The v1 router: one sub-router per resource."""

from fastapi import APIRouter

from backend.app.api.routes import defaults, health, optimisations, simulations

api_router = APIRouter()
api_router.include_router(health.router)
api_router.include_router(defaults.router)
api_router.include_router(simulations.router)
api_router.include_router(optimisations.router)

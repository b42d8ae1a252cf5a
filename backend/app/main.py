"""The FastAPI application: `uvicorn backend.app.main:app`."""

import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import FastAPI, Request
from fastapi.encoders import jsonable_encoder
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from fastapi.staticfiles import StaticFiles
from sqlalchemy.orm import sessionmaker

from backend.app import crud
from backend.app.api.main import api_router
from backend.app.core.config import Settings, ensure_sqlite_dirs, get_settings
from backend.app.core.db import create_db_engine
from backend.app.core.migrate import check_or_migrate
from backend.app.core.queue import create_celery, prepare_broker
from backend.app.vendor import router as vendor_router

logger = logging.getLogger(__name__)


async def validation_error_handler(_request: Request, exc: RequestValidationError) -> JSONResponse:
    """422 with the errors made JSON-safe (a rejected NaN or inf is echoed back as null)."""
    return JSONResponse(status_code=422, content={"detail": crud.to_jsonable(jsonable_encoder(exc.errors()))})


def create_app(settings: Settings | None = None) -> FastAPI:
    """An app for `settings`: at start-up the schema is migrated to head or the start is refused."""
    settings = settings or get_settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        ensure_sqlite_dirs(settings)
        engine = create_db_engine(settings.DATABASE_URL)
        revision = check_or_migrate(engine, settings.DATABASE_URL, settings.AUTO_MIGRATE)
        logger.info("database at revision %s", revision)
        app.state.settings = settings
        app.state.engine = engine
        app.state.sessionmaker = sessionmaker(bind=engine, expire_on_commit=False)
        app.state.celery = create_celery(settings)
        prepare_broker(app.state.celery, settings)
        try:
            yield
        finally:
            engine.dispose()

    app = FastAPI(
        title=settings.PROJECT_NAME,
        openapi_url=f"{settings.API_V1_STR}/openapi.json",
        docs_url="/docs",
        lifespan=lifespan,
    )
    app.add_exception_handler(RequestValidationError, validation_error_handler)
    app.include_router(api_router, prefix=settings.API_V1_STR)
    if settings.FRONTEND_DIR.is_dir():
        app.include_router(vendor_router)  # /vendor/plotly.min.js, before the catch-all static mount
        app.mount("/", StaticFiles(directory=settings.FRONTEND_DIR, html=True), name="frontend")
    return app


app = create_app()

"""The FastAPI application: `uvicorn backend.app.main:app`."""

import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

import anyio
from fastapi import Depends, FastAPI, Request
from fastapi.encoders import jsonable_encoder
from fastapi.exceptions import RequestValidationError
from fastapi.middleware.cors import CORSMiddleware
from fastapi.openapi.docs import get_swagger_ui_html
from fastapi.responses import HTMLResponse, JSONResponse
from fastapi.staticfiles import StaticFiles
from sqlalchemy.orm import sessionmaker

from backend.app import crud
from backend.app.api.deps import get_owner
from backend.app.api.main import api_router
from backend.app.core.config import Settings, ensure_sqlite_dirs, get_settings
from backend.app.core.db import create_db_engine
from backend.app.core.errors import GONE, UNAVAILABLE, database_unavailable, gone_meanwhile
from backend.app.core.limits import BodySizeLimit, HeaderSizeLimit
from backend.app.core.migrate import check_or_migrate
from backend.app.core.queue import create_celery, prepare_broker
from backend.app.core.security import parse_api_keys
from backend.app.core.streams import StreamSlots
from backend.app.recovery import run_sweeps
from backend.app.vendor import router as vendor_router
from wheelchair.parameters import MODELS
from wheelchair.simulate import SimulationRequest

logger = logging.getLogger(__name__)


def _encodable(value: Any) -> Any:
    """Strings with lone UTF-16 surrogates (valid JSON escapes, not UTF-8) spelled as escapes."""
    if isinstance(value, str):
        return value.encode("utf-8", "backslashreplace").decode("utf-8")
    if isinstance(value, dict):
        return {_encodable(k): _encodable(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_encodable(v) for v in value]
    return value


async def validation_error_handler(_request: Request, exc: RequestValidationError) -> JSONResponse:
    """422 with the errors made JSON-safe: a rejected NaN or inf is echoed back as null, a lone
    surrogate as its escape (UTF-8 cannot carry it)."""
    detail = crud.to_jsonable(jsonable_encoder(exc.errors()))
    return JSONResponse(status_code=422, content={"detail": _encodable(detail)})


def warm_validation() -> None:
    """A submission's validation solves its chair's static equilibria with numba-compiled residuals: load them
    (0.25 s from numba's cache, about 2 s compiling after an install) at start-up, in a thread, rather than in
    the first request."""
    try:
        for model in MODELS:
            SimulationRequest(model=model)
    except Exception:  # a warm-up that fails must not stop the API: the first request pays instead
        logger.exception("warming the validation's static solvers failed")


def create_app(settings: Settings | None = None) -> FastAPI:
    """An app for `settings`: at start-up the schema is migrated to head or the start is refused."""
    settings = settings or get_settings()
    api_keys = parse_api_keys(settings.API_KEYS.get_secret_value())

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        ensure_sqlite_dirs(settings)
        engine = create_db_engine(settings.DATABASE_URL)
        revision = check_or_migrate(engine, settings.DATABASE_URL, settings.AUTO_MIGRATE)
        logger.info("database at revision %s", revision)
        app.state.settings = settings
        app.state.engine = engine
        app.state.sessionmaker = sessionmaker(bind=engine, expire_on_commit=False)
        app.state.history_reads = anyio.CapacityLimiter(settings.MAX_HISTORY_READS)  # backend/app/jobs/simulation.py
        app.state.celery = create_celery(settings)
        prepare_broker(app.state.celery, settings)
        if api_keys:
            logger.info("access: API keys required (%d keys: %s)", len(api_keys), ", ".join(api_keys))
        else:
            logger.warning(
                "OPEN LOCAL MODE: API_KEYS is empty, so every client has full access to every job. "
                "Set API_KEYS before exposing this service beyond this machine."
            )
        async with anyio.create_task_group() as background:
            background.start_soon(run_sweeps, app.state.sessionmaker, app.state.celery, settings)
            background.start_soon(anyio.to_thread.run_sync, warm_validation)
            try:
                yield
            finally:
                background.cancel_scope.cancel()
                engine.dispose()

    app = FastAPI(title=settings.PROJECT_NAME, openapi_url=None, docs_url=None, lifespan=lifespan)
    app.state.api_keys = api_keys
    app.state.streams = StreamSlots(settings.MAX_EVENT_STREAMS_PER_KEY, settings.MAX_EVENT_STREAMS)
    app.add_exception_handler(RequestValidationError, validation_error_handler)  # type: ignore[arg-type]  # Starlette types handlers for any Exception
    for gone in GONE:
        app.add_exception_handler(gone, gone_meanwhile)
    for unavailable in UNAVAILABLE:
        app.add_exception_handler(unavailable, database_unavailable)
    app.include_router(api_router(), prefix=settings.API_V1_STR)

    openapi_path = f"{settings.API_V1_STR}/openapi.json"
    docs_auth = [] if settings.DOCS_PUBLIC else [Depends(get_owner)]

    @app.get(openapi_path, include_in_schema=False, dependencies=docs_auth)
    def read_openapi() -> JSONResponse:
        """The OpenAPI schema (public unless DOCS_PUBLIC=false)."""
        return JSONResponse(app.openapi())

    @app.get("/docs", include_in_schema=False, dependencies=docs_auth)
    def read_docs() -> HTMLResponse:
        """Swagger UI (public unless DOCS_PUBLIC=false)."""
        return get_swagger_ui_html(openapi_url=openapi_path, title=f"{settings.PROJECT_NAME} - docs")

    app.add_middleware(BodySizeLimit, max_bytes=settings.MAX_BODY_BYTES)
    app.add_middleware(HeaderSizeLimit, max_bytes=settings.MAX_HEADER_BYTES)
    if settings.cors_origins:  # outermost, so that refusals carry CORS headers too
        app.add_middleware(
            CORSMiddleware,
            allow_origins=settings.cors_origins,
            allow_methods=["GET", "POST", "DELETE"],
            allow_headers=["Authorization", "Content-Type", "Last-Event-ID"],
            expose_headers=["Location"],
        )
    if settings.FRONTEND_DIR.is_dir():
        app.include_router(vendor_router)  # /vendor/plotly.min.js, before the catch-all static mount
        app.mount("/", StaticFiles(directory=settings.FRONTEND_DIR, html=True), name="frontend")
    return app


app = create_app()

"""Dependencies shared by the routes: DB session, settings, Celery client, the caller's key; the route class.

A request's database connection goes back to the pool as soon as its route function returns, in the
route's own thread (SessionRoute). FastAPI validates and encodes the response afterwards, for a sync
route in the same 40-thread pool: a session held until then (the request's end) made connection
holders wait for threads while threads waited for connections, and 80 concurrent requests gave 40 x
500 after the pool's 30 s timeout (issue 22). The dependencies without I/O are async, so they take no
thread at all.
"""

import functools
import hmac
import inspect
from collections.abc import Callable, Iterator
from typing import Annotated, Any

from celery import Celery
from fastapi import Depends, HTTPException, Request, status
from fastapi.routing import APIRoute
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from sqlalchemy.orm import Session

from backend.app.core.config import Settings
from backend.app.core.security import OPEN_OWNER, owner_of

bearer = HTTPBearer(auto_error=False, description="an API key from API_KEYS (not needed in open local mode)")


def get_db(request: Request) -> Iterator[Session]:
    """A session for one request."""
    with request.app.state.sessionmaker() as session:
        yield session


async def get_app_settings(request: Request) -> Settings:
    """The settings the app was built with."""
    return request.app.state.settings


async def get_celery(request: Request) -> Celery:
    """The Celery client used to send tasks by name."""
    return request.app.state.celery


async def get_owner(
    request: Request, credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)]
) -> str:
    """The owner name of the caller's API key (401 without a valid one); OPEN_OWNER in open mode."""
    keys: dict[str, str] = request.app.state.api_keys
    if not keys:
        return OPEN_OWNER
    owner = owner_of(keys, credentials.credentials) if credentials is not None else None
    if owner is None:
        raise HTTPException(
            status_code=status.HTTP_401_UNAUTHORIZED,
            detail="missing or invalid API key: send the header `Authorization: Bearer <key>`",
            headers={"WWW-Authenticate": "Bearer"},
        )
    return owner


async def require_operator(
    request: Request, credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)]
) -> None:
    """The OPERATOR_KEY, for /health/details: 401 without a valid key, 403 for an API key that is not the operator's.

    Without OPERATOR_KEY the details are open in open local mode (no API_KEYS) and closed to every API key otherwise.
    """
    operator = request.app.state.settings.OPERATOR_KEY.get_secret_value()
    keys: dict[str, str] = request.app.state.api_keys
    if not operator and not keys:
        return
    presented = credentials.credentials if credentials is not None else None
    if operator and presented is not None and hmac.compare_digest(presented.encode(), operator.encode()):
        return
    if presented is not None and owner_of(keys, presented) is not None:
        raise HTTPException(status_code=status.HTTP_403_FORBIDDEN,
                            detail="the health details need the operator's key (OPERATOR_KEY), not an API key")
    raise HTTPException(
        status_code=status.HTTP_401_UNAUTHORIZED,
        detail="missing or invalid operator key (OPERATOR_KEY): send the header `Authorization: Bearer <key>`",
        headers={"WWW-Authenticate": "Bearer"},
    )


SessionDep = Annotated[Session, Depends(get_db)]
SettingsDep = Annotated[Settings, Depends(get_app_settings)]
CeleryDep = Annotated[Celery, Depends(get_celery)]
OwnerDep = Annotated[str, Depends(get_owner)]


def releasing_sessions(endpoint: Callable[..., Any]) -> Callable[..., Any]:
    """A sync route function that closes its Session arguments when it returns (or raises), in its own thread.

    What it returns must then be loaded already: the route builds its response model inside.
    """
    if inspect.iscoroutinefunction(endpoint) or getattr(endpoint, "releases_sessions", False):
        return endpoint

    @functools.wraps(endpoint)
    def run(*args: Any, **kwargs: Any) -> Any:
        try:
            return endpoint(*args, **kwargs)
        finally:
            for value in kwargs.values():
                if isinstance(value, Session):
                    value.close()

    run.releases_sessions = True  # type: ignore[attr-defined]
    return run


class SessionRoute(APIRoute):
    """The route class of every router: its function gives its database connection back before FastAPI
    validates the response (see the module's docstring)."""

    def __init__(self, path: str, endpoint: Callable[..., Any], **kwargs: Any) -> None:
        super().__init__(path, releasing_sessions(endpoint), **kwargs)

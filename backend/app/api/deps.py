"""Dependencies shared by the routes: DB session, settings, Celery client, the caller's key."""

from collections.abc import Iterator
from typing import Annotated

from celery import Celery
from fastapi import Depends, HTTPException, Request, status
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from sqlalchemy.orm import Session

from backend.app.core.config import Settings
from backend.app.core.security import OPEN_OWNER, owner_of

bearer = HTTPBearer(auto_error=False, description="an API key from API_KEYS (not needed in open local mode)")


def get_db(request: Request) -> Iterator[Session]:
    """A session for one request."""
    with request.app.state.sessionmaker() as session:
        yield session


def get_app_settings(request: Request) -> Settings:
    """The settings the app was built with."""
    return request.app.state.settings


def get_celery(request: Request) -> Celery:
    """The Celery client used to send tasks by name."""
    return request.app.state.celery


def get_owner(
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


SessionDep = Annotated[Session, Depends(get_db)]
SettingsDep = Annotated[Settings, Depends(get_app_settings)]
CeleryDep = Annotated[Celery, Depends(get_celery)]
OwnerDep = Annotated[str, Depends(get_owner)]

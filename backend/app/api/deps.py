"""Dependencies shared by the routes: DB session, settings, Celery client."""

from collections.abc import Iterator
from typing import Annotated

from celery import Celery
from fastapi import Depends, Request
from sqlalchemy.orm import Session

from backend.app.core.config import Settings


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


SessionDep = Annotated[Session, Depends(get_db)]
SettingsDep = Annotated[Settings, Depends(get_app_settings)]
CeleryDep = Annotated[Celery, Depends(get_celery)]

"""The job mechanism is generic: a kind declared in this test gets routes, routing, recovery and the task body.

The kind ("echo") has its own table on its own declarative base (so the migrations' models stay
as they are), its own request and response models, queue and runner; nothing else is written for it.
"""

from dataclasses import replace
from typing import Any

import pytest
from fastapi.testclient import TestClient
from pydantic import BaseModel, ConfigDict, Field
from sqlalchemy import create_engine, text, update
from sqlalchemy.orm import DeclarativeBase, Mapped, Session

from backend.app import crud
from backend.app.core.db import create_db_engine
from backend.app.core.migrate import upgrade
from backend.app.jobs import KINDS, JobKind, JobRun, protocol
from backend.app.jobs.routes import job_router
from backend.app.main import create_app
from backend.app.models import JobMixin
from backend.app.recovery import sweep
from worker.job import run_job

API = "/api/v1"


class EchoBase(DeclarativeBase):
    """Not the service's Base: the echo table is created by this test, not by a migration."""


class Echo(JobMixin, EchoBase):
    __tablename__ = "echoes"

    text: Mapped[str]
    answer: Mapped[str | None]


class EchoCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")
    text: str = Field(max_length=50)


class EchoPublic(BaseModel):
    id: str
    status: str
    text: str
    answer: str | None
    attempts: int


class EchoesPublic(BaseModel):
    data: list[EchoPublic]
    count: int


def shout(echo: Echo, job: JobRun) -> dict[str, Any]:
    """The runner: "cancel me" gets a cancel request while it runs (as if its owner clicked cancel)."""
    if echo.text == "cancel me":
        with job.sessions() as session:
            protocol.request_cancel(session, session.get(Echo, job.job_id))
    return {"answer": echo.text.upper(), "stopped": job.should_stop()}


def keep(_session: Session, echo: Echo, outcome: dict[str, Any]) -> bool:
    echo.answer = outcome["answer"]
    return outcome["stopped"]


ECHO = JobKind(
    name="echo", path="echoes", table=Echo, create_model=EchoCreate, public_model=EchoPublic, page_model=EchoesPublic,
    columns=lambda body, _settings: {"text": body.text},
    to_public=lambda echo: EchoPublic.model_validate(echo, from_attributes=True),
    limit_setting="MAX_ACTIVE_SIMULATIONS_PER_KEY", task="tests.run_echo", queue="echoes", runner=shout, store=keep,
)


@pytest.fixture
def echo_app(monkeypatch, make_settings, tmp_path):
    """An app with the echo kind registered, on a migrated SQLite database that also has the echo table."""
    monkeypatch.setitem(KINDS, ECHO.name, ECHO)
    url = f"sqlite:///{tmp_path / 'echo.db'}"
    upgrade(url)
    engine = create_db_engine(url)
    EchoBase.metadata.create_all(engine)
    engine.dispose()
    settings = make_settings(url, MAX_ACTIVE_SIMULATIONS_PER_KEY=2, RECOVERY_INTERVAL=3600)  # this test sweeps
    with TestClient(create_app(settings)) as client:
        yield client, settings


def _queued_messages(settings, queue: str) -> int:
    engine = create_engine(settings.broker_url.removeprefix("sqla+"))
    try:
        with engine.connect() as conn:
            return conn.execute(
                text("SELECT count(*) FROM kombu_message m JOIN kombu_queue q ON m.queue_id = q.id "
                     "WHERE q.name = :queue AND m.visible"), {"queue": queue}
            ).scalar()
    finally:
        engine.dispose()


def test_a_registered_kind_gets_routes_task_and_recovery(echo_app):
    client, settings = echo_app
    r = client.post(f"{API}/echoes/", json={"text": "hi"})
    assert r.status_code == 202, r.text
    echo = r.json()
    assert echo["status"] == "queued" and r.headers["location"] == f"{API}/echoes/{echo['id']}"
    assert _queued_messages(settings, "echoes") == 1  # routed to its kind's queue
    assert client.post(f"{API}/echoes/", json={"text": "hi", "x": 1}).status_code == 422  # its request model
    assert client.get(f"{API}/echoes/").json()["count"] == 1

    assert run_job(ECHO, echo["id"], settings) == "done"  # the worker's one task body
    done = client.get(f"{API}/echoes/{echo['id']}").json()
    assert done["status"] == "succeeded" and done["answer"] == "HI" and done["attempts"] == 1
    assert run_job(ECHO, echo["id"], settings) == "skipped"  # a late duplicate message
    assert client.post(f"{API}/echoes/{echo['id']}/cancel").status_code == 409

    stopped = client.post(f"{API}/echoes/", json={"text": "cancel me"}).json()
    assert run_job(ECHO, stopped["id"], settings) == "done"
    stopped = client.get(f"{API}/echoes/{stopped['id']}").json()
    assert stopped["status"] == "cancelled" and stopped["answer"] == "CANCEL ME"  # keeps what it has

    lost = client.post(f"{API}/echoes/", json={"text": "lost"}).json()
    with client.app.state.sessionmaker() as s:  # its message was sent long ago: the sweep sends it again
        s.execute(update(Echo).where(Echo.id == lost["id"]).values(enqueued_at=None))
        s.commit()
    assert sweep(client.app.state.sessionmaker, client.app.state.celery, settings)["resent"] == [lost["id"]]

    client.post(f"{API}/echoes/", json={"text": "second"})
    r = client.post(f"{API}/echoes/", json={"text": "third"})
    assert r.status_code == 429 and "MAX_ACTIVE_SIMULATIONS_PER_KEY=2" in r.json()["detail"]
    assert client.post(f"{API}/echoes/{lost['id']}/cancel").json()["status"] == "cancelled"
    events = client.get(f"{API}/echoes/{lost['id']}/events").text
    assert "event: status" in events and "event: end" in events

    assert client.delete(f"{API}/echoes/{lost['id']}").status_code == 204
    r = client.get(f"{API}/echoes/{lost['id']}")
    assert r.status_code == 404 and r.json()["detail"] == f"echo {lost['id']} not found"
    with client.app.state.sessionmaker() as s:
        assert crud.get_job(s, Echo, lost["id"]) is None


def test_a_kind_without_cancel_has_no_cancel_route():
    paths = {route.path for route in job_router(replace(ECHO, cancels=False)).routes}
    assert paths == {"/echoes/", "/echoes/{job_id}", "/echoes/{job_id}/events"}
    assert "/echoes/{job_id}/cancel" in {route.path for route in job_router(ECHO).routes}

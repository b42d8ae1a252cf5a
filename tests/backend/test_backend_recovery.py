"""Leases and the recovery sweep on both databases, sending to the real embedded broker."""

import time
from datetime import timedelta

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import create_engine, inspect, text, update
from sqlalchemy.orm import sessionmaker

from backend.app import crud
from backend.app.core.db import create_db_engine
from backend.app.core.migrate import upgrade
from backend.app.core.queue import create_celery, prepare_broker
from backend.app.jobs import protocol
from backend.app.jobs.optimisation import Optimisation
from backend.app.jobs.optimisation import store as study
from backend.app.jobs.simulation import Simulation
from backend.app.main import create_app
from backend.app.models import utcnow
from backend.app.recovery import sweep

API = "/api/v1"
STALE = 30.0


@pytest.fixture
def env(db_url, make_settings, tmp_path):
    """Sessions on a migrated database, settings and a Celery client on an embedded broker in tmp_path."""
    upgrade(db_url)
    settings = make_settings(db_url, HEARTBEAT_TIMEOUT=STALE, REQUEUE_AFTER=60.0, MAX_JOB_ATTEMPTS=3)
    celery = create_celery(settings)
    prepare_broker(celery, settings)
    engine = create_db_engine(db_url)
    yield sessionmaker(bind=engine, expire_on_commit=False), settings, celery
    engine.dispose()


def _age(sessions, model, job_id, **columns):
    """Move timestamps into the past (the worker "died" that long ago)."""
    values = {name: utcnow() - timedelta(seconds=seconds) for name, seconds in columns.items()}
    with sessions() as s:
        s.execute(update(model).where(model.id == job_id).values(**values))
        s.commit()


def _messages(settings) -> int:
    engine = create_engine(settings.broker_url.removeprefix("sqla+"))
    try:
        if "kombu_message" not in inspect(engine).get_table_names():
            return 0
        with engine.connect() as conn:
            return conn.execute(text("SELECT count(*) FROM kombu_message WHERE visible")).scalar()
    finally:
        engine.dispose()


def _claim(s, model, job_id, settings):
    return protocol.claim(s, model, job_id, stale_after=settings.HEARTBEAT_TIMEOUT, max_attempts=settings.MAX_JOB_ATTEMPTS)


def test_one_claim_at_a_time_and_a_stale_runner_loses_its_writes(env, tiny_front):
    sessions, settings, _ = env
    with sessions() as s:
        job = crud.create_job(s, Optimisation, spec={}, n_gen=5, name=None)
        first = _claim(s, Optimisation, job.id, settings)
        assert first.attempts == 1 and first.status == "running"
        assert _claim(s, Optimisation, job.id, settings) is None  # duplicate message: fresh heartbeat
        assert protocol.heartbeat(s, Optimisation, job.id, 1)
    _age(sessions, Optimisation, job.id, heartbeat_at=STALE + 1)
    with sessions() as s:
        assert _claim(s, Optimisation, job.id, settings).attempts == 2
        # the first runner wakes up: every write of claim 1 is refused
        assert not protocol.heartbeat(s, Optimisation, job.id, 1)
        assert not study.record_progress(s, job.id, attempt=1, generation=1, n_gen=5, n_eval=8, elapsed=1, eta=1, hypervolume=0)
        assert protocol.should_stop(s, Optimisation, job.id, 1) and not protocol.should_stop(s, Optimisation, job.id, 2)
        assert not protocol.finish(s, Optimisation, job.id, tiny_front, study.store_result, attempt=1)
        assert study.record_progress(s, job.id, attempt=2, generation=1, n_gen=5, n_eval=8, elapsed=1, eta=1, hypervolume=0)
        assert [p.generation for p in study.list_progress(s, job.id)] == [1]
        assert protocol.finish(s, Optimisation, job.id, tiny_front, study.store_result, attempt=2)
        assert crud.get_job(s, Optimisation, job.id).status == "succeeded"


def test_sweep_requeues_stale_runs_and_resends_old_queued_jobs(env):
    sessions, settings, celery = env
    with sessions() as s:
        running = crud.create_job(s, Optimisation, spec={}, n_gen=5, name=None)
        _claim(s, Optimisation, running.id, settings)
        fresh = crud.create_job(s, Optimisation, spec={}, n_gen=5, name=None)
        lost = crud.create_job(s, Simulation, request={"scenario": {}})
        alive = crud.create_job(s, Simulation, request={"scenario": {}})
        _claim(s, Simulation, alive.id, settings)
    before = _messages(settings)
    assert sweep(sessions, celery, settings) == {"requeued": [], "resent": []}
    _age(sessions, Optimisation, running.id, heartbeat_at=STALE + 1)
    _age(sessions, Simulation, lost.id, enqueued_at=61)
    done = sweep(sessions, celery, settings)
    assert done == {"requeued": [running.id], "resent": [lost.id]}
    assert _messages(settings) == before + 2
    with sessions() as s:
        assert crud.get_job(s, Optimisation, running.id).status == "queued"
        assert crud.get_job(s, Optimisation, fresh.id).status == "queued"
        assert crud.get_job(s, Simulation, alive.id).status == "running"
    assert sweep(sessions, celery, settings) == {"requeued": [], "resent": []}  # sent once per period


def test_a_job_whose_worker_keeps_dying_fails_with_its_reason(env):
    sessions, settings, celery = env
    with sessions() as s:
        job = crud.create_job(s, Optimisation, spec={}, n_gen=5, name=None)
    for attempt in range(1, settings.MAX_JOB_ATTEMPTS + 1):
        with sessions() as s:
            assert _claim(s, Optimisation, job.id, settings).attempts == attempt
        _age(sessions, Optimisation, job.id, heartbeat_at=STALE + 1)  # ... and its worker is killed
        assert sweep(sessions, celery, settings)["requeued"] == [job.id]
    with sessions() as s:
        assert _claim(s, Optimisation, job.id, settings) is None
        job = crud.get_job(s, Optimisation, job.id)
    assert job.status == "failed" and job.finished_at is not None
    assert "MAX_JOB_ATTEMPTS=3" in job.error and "3 starts" in job.error


def test_a_submission_while_the_broker_is_down_is_kept_and_sent_later(make_settings, tmp_path):
    settings = make_settings(f"sqlite:///{tmp_path / 'down.db'}", CELERY_BROKER_URL="redis://127.0.0.1:1/0")
    with TestClient(create_app(settings)) as client:
        t0 = time.monotonic()
        r = client.post(f"{API}/simulations/", json={"scenario": {"kind": "step", "duration": 0.5}})
        assert r.status_code == 202, r.text
        assert time.monotonic() - t0 < 10
        sim = r.json()
        assert client.get(f"{API}/simulations/{sim['id']}").json()["status"] == "queued"
        with client.app.state.sessionmaker() as s:
            assert crud.get_job(s, Simulation, sim["id"]).enqueued_at is None  # the next sweep sends it

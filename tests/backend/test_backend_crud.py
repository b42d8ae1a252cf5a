"""Persistence on both databases: progress is unique per generation, results land in rows."""

import numpy as np

from backend.app import crud
from backend.app.core.db import create_db_engine
from backend.app.core.migrate import upgrade
from backend.app.models import OptimisationProgress
from sqlalchemy import func, select
from sqlalchemy.orm import sessionmaker


def _sessions(db_url):
    upgrade(db_url)
    return sessionmaker(bind=create_db_engine(db_url), expire_on_commit=False)


def test_progress_is_stored_once_per_generation(db_url):
    sessions = _sessions(db_url)
    with sessions() as s:
        job = crud.create_optimisation(s, spec={"n_gen": 5}, n_gen=5, name=None)
        assert crud.start_optimisation(s, job.id) is not None
        X, F = np.array([[1.0, 2.0]]), np.array([[np.float64(0.5), np.nan]])
        for _ in range(2):  # a redelivered task reports generation 1 again
            crud.record_progress(s, job.id, generation=1, n_gen=5, n_eval=24, elapsed=1.0, eta=4.0,
                                 hypervolume=np.float64(0.3), X=X, F=F, checkpoint=b"gen1")
        crud.record_progress(s, job.id, generation=2, n_gen=5, n_eval=36, elapsed=2.0, eta=float("inf"),
                             hypervolume=float("nan"))
        count = s.scalar(select(func.count()).select_from(OptimisationProgress))
        assert count == 2
        rows = crud.list_progress(s, job.id)
        assert [r.generation for r in rows] == [1, 2]
        assert rows[1].eta is None and rows[1].hypervolume is None
        s.expire_all()
        job = crud.get_optimisation(s, job.id)
        assert job.generation == 2 and job.n_eval == 36 and job.checkpoint_generation == 1 and job.checkpoint == b"gen1"
        assert job.attempts == 1 and job.status == "running"


def test_result_and_front_rows(db_url):
    sessions = _sessions(db_url)
    with sessions() as s:
        job = crud.create_optimisation(s, spec={}, n_gen=3, name="x")
        crud.start_optimisation(s, job.id)
        crud.save_checkpoint(s, job.id, b"\x00state")
        assert crud.load_checkpoint(s, job.id) == b"\x00state"
        result = {"X": np.array([[1.0, 2.0], [3.0, 4.0]]), "F": np.array([[0.1, 0.2], [0.2, 0.1]]),
                  "n_gen": 3, "n_eval": 36, "stopped": False, "hypervolume": [0.1, np.inf]}
        crud.finish_optimisation(s, job.id, result)
        s.expire_all()
        job = crud.get_optimisation(s, job.id)
        assert job.status == "succeeded" and "X" not in job.result
        assert job.result["hypervolume"] == [0.1, None]
        assert [(r.x, r.f) for r in crud.list_solutions(s, job.id)] == [([1.0, 2.0], [0.1, 0.2]), ([3.0, 4.0], [0.2, 0.1])]
        assert crud.start_optimisation(s, job.id) is None  # a late redelivery does nothing


def test_stopped_on_request_is_cancelled_and_failure_keeps_reason(db_url):
    sessions = _sessions(db_url)
    with sessions() as s:
        job = crud.create_optimisation(s, spec={}, n_gen=3, name=None)
        crud.start_optimisation(s, job.id)
        assert not crud.should_stop(s, job.id)
        crud.request_cancel(s, crud.get_optimisation(s, job.id))
        assert crud.should_stop(s, job.id)
        crud.finish_optimisation(s, job.id, {"X": [], "F": [], "n_gen": 1, "n_eval": 12, "stopped": True})
        assert crud.get_optimisation(s, job.id).status == "cancelled"

        other = crud.create_optimisation(s, spec={}, n_gen=3, name=None)
        crud.fail_optimisation(s, other.id, "ValueError: boom")
        s.expire_all()
        other = crud.get_optimisation(s, other.id)
        assert other.status == "failed" and other.error == "ValueError: boom" and other.finished_at is not None
        crud.delete_optimisation(s, other)
        assert crud.should_stop(s, other.id)  # gone: a running worker stops
